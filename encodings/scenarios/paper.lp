% The built-in default scenario: the Common Setting of Kim & Kim,
% "Agent 3, change your route" (appendix), verbatim, followed by the initial
% plans of agents 1..6 (vp1 -> vp2 -> vp3) as given in the paper's Code 5.

uatm(1..3).
agent(1..20).

edge(1, 2).
edge(2, 3).
edge(2, 7).
edge(7, 3).

vp(1..7).

loc(1, 1, 1, 2, 3).
loc(2, 1, 1, 2, 7).
loc(3, 1, 1, 2, 17).
loc(4, 1, 1, 2, 12).
loc(5, 1, 1, 2, 15).
loc(6, 1, 1, 2, 19).

cover(1, 1).
cover(1, 3).
cover(2, 2).
cover(3, 7).

edge_range(1, 2, 1..20).
edge_range(2, 3, 1..13).
edge_range(2, 7, 1..22).

covered_wp(1, 2, 1, P) :- 1 <= P, P < 16, edge_range(1, 2, P).
covered_wp(1, 2, 2, P) :- 7 <= P, P <= 20, edge_range(1, 2, P).
covered_wp(2, 3, 1, P) :- 9 <= P, P <= 13, edge_range(2, 3, P).
covered_wp(2, 3, 2, P) :- 1 <= P, P < 9, edge_range(2, 3, P).
covered_wp(2, 7, 2, P) :- 1 <= P, P < 8, edge_range(2, 7, P).
covered_wp(2, 7, 3, P) :- 20 <= P, P <= 22, edge_range(2, 7, P).

step(1..3).

% Initial plans (Code 5): agents 1..6 fly vp1 -> vp2 -> vp3.
plan(A, 1, 1, 2) :- agent(A), 1 <= A, A <= 6.
plan(A, 1, 2, 3) :- agent(A), 1 <= A, A <= 6.
