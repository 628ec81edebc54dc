% A trip scenario: five vertiports, three UATMs that talk in a chain (1 - 2 - 3),
% agents in the air, one waiting for take-off, and a stretch no UATM covers.
% Used by transcripts/trip.txt (take-off, flight, a congestion report, relays
% over one and two links, a held route delivered later, landing).

vp(1..5).
uatm(1..3).
agent(1..6).

edge(1, 2).
edge(2, 3).
edge(2, 4).
edge(4, 3).
edge(5, 2).

edge_range(1, 2, 1..10).
edge_range(2, 3, 1..10).
edge_range(2, 4, 1..6).
edge_range(4, 3, 1..6).
edge_range(5, 2, 1..12).

cover(1, 1).
cover(1, 3).
cover(2, 2).
cover(3, 4).
cover(3, 5).

covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P <= 6.
covered_wp(1, 2, 2, P) :- edge_range(1, 2, P), P >= 5.
covered_wp(2, 3, 2, P) :- edge_range(2, 3, P), P <= 5.
covered_wp(2, 3, 1, P) :- edge_range(2, 3, P), P >= 6.
covered_wp(2, 4, 2, P) :- edge_range(2, 4, P), P <= 3.
covered_wp(2, 4, 3, P) :- edge_range(2, 4, P), P >= 3.
covered_wp(4, 3, 3, P) :- edge_range(4, 3, P), P <= 3.
covered_wp(4, 3, 1, P) :- edge_range(4, 3, P), P >= 4.
covered_wp(5, 2, 3, P) :- edge_range(5, 2, P), P <= 3.
covered_wp(5, 2, 2, P) :- edge_range(5, 2, P), P >= 10.

% UATM 1 and UATM 3 have no direct link: their messages go through UATM 2.
uatm_link(1, 2).
uatm_link(2, 3).

step(1..3).

loc(1, 1, 1, 2, 3).
loc(2, 1, 1, 2, 8).
loc(3, 1, 5, 2, 2).
loc(4, 1, 5, 2, 5).

speed(4, 2).

% Agent 5 waits at vp1 and asks for take-off at step 1. Agent 6 has no plan.
ready(5, 1, 1).

plan(A, 1, 1, 2) :- agent(A), A <= 2.
plan(A, 1, 2, 3) :- agent(A), A <= 2.
plan(A, 1, 5, 2) :- agent(A), 3 <= A, A <= 4.
plan(A, 1, 2, 3) :- agent(A), 3 <= A, A <= 4.
plan(5, 1, 1, 2).
plan(5, 1, 2, 3).
