% Agent 1's plan at step 1 goes round in a circle: vp1 -> vp2 -> vp1.
vp(1..2).
edge(1, 2).
edge(2, 1).
edge_range(1, 2, 1..4).
edge_range(2, 1, 1..4).
agent(1).
loc(1, 1, 1, 2, 2).
plan(1, 1, 1, 2).
plan(1, 1, 2, 1).
