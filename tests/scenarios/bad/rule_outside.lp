% A rule gives covered waypoints beyond the corridor's edge_range.
vp(1..2).
edge(1, 2).
uatm(1).
edge_range(1, 2, 1..5).
covered_wp(1, 2, 1, P + 3) :- edge_range(1, 2, P).
