% check.lp -- is a scenario consistent?
%
% Instance: the atoms of a scenario's (unique) model, in the paper's vocabulary
% (docs/semantics.md). assistant/world/scenario.py runs this encoding over them.
%
% Output, in the style of asprilo's checker: err(Kind, Atom) for every scenario
% atom Atom that makes no sense (the scenario is refused, at Atom's file and
% line), and warn(Kind, Atom) for what is odd but allowed. The message for each
% Kind is written in assistant/world/scenario.py.

% ----------------------------------------------------------------- Input
% vp(V): vertiport V exists.
#defined vp/1.
% edge(U, V): a corridor from U to V.
#defined edge/2.
% uatm(M): UATM M exists.
#defined uatm/1.
% agent(A): agent A exists.
#defined agent/1.
% cover(M, V): UATM M covers vertiport V.
#defined cover/2.
% edge_range(U, V, P): waypoint P lies on corridor U -> V.
#defined edge_range/3.
% covered_wp(U, V, M, P): UATM M covers waypoint P of corridor U -> V.
#defined covered_wp/4.
% loc(A, T, U, V, P): at step T agent A is at waypoint P of corridor U -> V.
#defined loc/5.
% plan(A, T, U, V): at step T agent A's plan uses corridor U -> V.
#defined plan/4.
% step(T): step T is known.
#defined step/1.
% speed(A, S): agent A flies S waypoints a step.
#defined speed/2.
% ready(A, V, T): agent A waits at vertiport V and asks for take-off from step T.
#defined ready/3.
% uatm_link(M, N): UATMs M and N can talk to each other.
#defined uatm_link/2.

% ---------------------------------------------------------------- Define

% value(X): an argument that must be an integer and that no other check below
% would catch otherwise (a cover, covered_wp or plan naming a non-integer UATM,
% vertiport or agent already names an unknown one).
value(V) :- vp(V).
value(U; V) :- edge(U, V).
value(M) :- uatm(M).
value(A) :- agent(A).
value(U; V; P) :- edge_range(U, V, P).
value(T; P) :- loc(_, T, _, _, P).
value(T) :- plan(_, T, _, _).
value(T) :- step(T).
value(S) :- speed(_, S).
value(T) :- ready(_, _, T).

% int(X): argument X is an integer (X + 0 is undefined for any other term).
int(X) :- value(X), X = X + 0.

% has_range(U, V): corridor U -> V has at least one edge_range waypoint.
has_range(U, V) :- edge_range(U, V, _).

% has_loc(A): agent A has a loc at some step, or waits for take-off.
has_loc(A) :- loc(A, _, _, _, _).
has_loc(A) :- ready(A, _, _).

% first_loc(A, T, L): L = (U, V, P) is the smallest loc of the known agent A at step T
% (a loc of an unknown agent is an error of its own; an aggregate for each of them
% made a scenario of 600,000 such locs take seconds to check).
first_loc(A, T, L) :- known_loc(A, T), L = #min { (U, V, P) : loc(A, T, U, V, P), agent(A) }.

% known_loc(A, T): the known agent A has a loc at step T.
known_loc(A, T) :- loc(A, T, _, _, _), agent(A).

% first_plan(A, P): P = (T, U, V) is the smallest plan atom plan(A, T, U, V) of agent A.
first_plan(A, P) :- plan(A, _, _, _), P = #min { (T, U, V) : plan(A, T, U, V) }.

% plan_enters(A, T, V): agent A's plan at step T enters vp V.
plan_enters(A, T, V) :- plan(A, T, U, V).

% plan_start(A, T, U): vp U starts agent A's plan at step T (a plan edge leaves
% U, none enters it).
plan_start(A, T, U) :- plan(A, T, U, V), not plan_enters(A, T, U).

% plan_reach(A, T, V): vp V is reachable by plan edges from a start of agent A's
% plan at step T.
plan_reach(A, T, U) :- plan_start(A, T, U).
plan_reach(A, T, V) :- plan_reach(A, T, U), plan(A, T, U, V).

% ---------------------------------------------------------------- Errors

% err(Kind, Atom): scenario atom Atom is wrong, for the reason Kind.

% Identifiers, steps and waypoints are integers.
err(not_integer, vp(V)) :- vp(V), not int(V).
err(not_integer, edge(U, V)) :- edge(U, V), not int(U; V).
err(not_integer, uatm(M)) :- uatm(M), not int(M).
err(not_integer, agent(A)) :- agent(A), not int(A).
err(not_integer, edge_range(U, V, P)) :- edge_range(U, V, P), not int(U; V; P).
err(not_integer, loc(A, T, U, V, P)) :- loc(A, T, U, V, P), not int(T; P).
err(not_integer, plan(A, T, U, V)) :- plan(A, T, U, V), not int(T).
err(not_integer, step(T)) :- step(T), not int(T).

% A corridor joins a vertiport that does not exist.
err(edge_unknown_vp, edge(U, V)) :- edge(U, V), not vp(U).
err(edge_unknown_vp, edge(U, V)) :- edge(U, V), not vp(V).

% A cover of a UATM or a vertiport that does not exist.
err(cover_unknown_uatm, cover(M, V)) :- cover(M, V), not uatm(M).
err(cover_unknown_vp, cover(M, V)) :- cover(M, V), not vp(V).

% A waypoint of a corridor that does not exist.
err(edge_range_no_edge, edge_range(U, V, P)) :- edge_range(U, V, P), not edge(U, V).

% A covered waypoint on no corridor, off its corridor, or of an unknown UATM.
err(covered_wp_no_edge, covered_wp(U, V, M, P)) :- covered_wp(U, V, M, P), not edge(U, V).
err(covered_wp_outside, covered_wp(U, V, M, P)) :-
    covered_wp(U, V, M, P), edge(U, V), not edge_range(U, V, P).
err(covered_wp_unknown_uatm, covered_wp(U, V, M, P)) :- covered_wp(U, V, M, P), not uatm(M).

% A position of an unknown agent, on no corridor, or off its corridor (a
% corridor without any edge_range accepts every waypoint).
err(loc_unknown_agent, loc(A, T, U, V, P)) :- loc(A, T, U, V, P), not agent(A).
err(loc_no_edge, loc(A, T, U, V, P)) :- loc(A, T, U, V, P), not edge(U, V).
err(loc_outside, loc(A, T, U, V, P)) :-
    loc(A, T, U, V, P), edge(U, V), has_range(U, V), not edge_range(U, V, P).

% Two positions of one agent at one step: every one but the smallest is wrong.
err(loc_twice, loc(A, T, U, V, P)) :- loc(A, T, U, V, P), first_loc(A, T, L), (U, V, P) != L.

% A plan of an unknown agent or on a corridor that does not exist.
err(plan_unknown_agent, plan(A, T, U, V)) :- plan(A, T, U, V), not agent(A).
err(plan_no_edge, plan(A, T, U, V)) :- plan(A, T, U, V), not edge(U, V).

% A plan (one agent, one step) that is not a simple path: a vertiport left by
% two plan corridors (fork) or entered by two (join), two starts (the plan is
% not connected), or plan corridors not reachable from the start (a cycle).
err(plan_fork, plan(A, T, U, V)) :- plan(A, T, U, V), plan(A, T, U, W), W < V.
err(plan_join, plan(A, T, U, V)) :- plan(A, T, U, V), plan(A, T, W, V), W < U.
err(plan_starts, plan(A, T, U, V)) :-
    plan(A, T, U, V), plan_start(A, T, U), plan_start(A, T, W), W < U.
err(plan_cycle, plan(A, T, U, V)) :- plan(A, T, U, V), not plan_reach(A, T, U).

% An agent whose current corridor is not in its plan at that step.
err(loc_off_plan, loc(A, T, U, V, P)) :-
    loc(A, T, U, V, P), not plan(A, T, U, V), plan(A, T, X, Y).

% A speed of an unknown agent, not a positive integer, or given twice.
err(speed_unknown_agent, speed(A, S)) :- speed(A, S), not agent(A).
err(speed_not_positive, speed(A, S)) :- speed(A, S), not int(S).
err(speed_not_positive, speed(A, S)) :- speed(A, S), int(S), S < 1.
err(speed_twice, speed(A, S)) :- speed(A, S), speed(A, S0), S0 < S.

% A take-off request of an unknown agent, at an unknown vertiport, of an agent
% that is already flying, or from a vertiport its plan does not start at.
err(ready_unknown_agent, ready(A, V, T)) :- ready(A, V, T), not agent(A).
err(ready_unknown_vp, ready(A, V, T)) :- ready(A, V, T), not vp(V).
err(not_integer, ready(A, V, T)) :- ready(A, V, T), not int(T).
err(ready_flying, ready(A, V, T)) :- ready(A, V, T), loc(A, _, _, _, _).
err(ready_twice, ready(A, V, T)) :- ready(A, V, T), ready(A, V0, T0), (V0, T0) < (V, T).
err(ready_off_plan, ready(A, V, T)) :- ready(A, V, T), plan(A, _, _, _), not plan_start(A, _, V).

% A link naming a UATM that does not exist.
err(uatm_link_unknown_uatm, uatm_link(M, N)) :- uatm_link(M, N), not uatm(M).
err(uatm_link_unknown_uatm, uatm_link(M, N)) :- uatm_link(M, N), not uatm(N).

% -------------------------------------------------------------- Warnings

% warn(Kind, Atom): odd but allowed.

% A corridor without waypoints: it counts as 0 waypoints for route lengths.
warn(no_waypoints, edge(U, V)) :- edge(U, V), not has_range(U, V).

% An agent with a plan but no position at any step (it stays idle): its
% smallest plan atom.
warn(plan_without_loc, plan(A, T, U, V)) :- first_plan(A, (T, U, V)), not has_loc(A).

% ----------------------------------------------------------------- Output
#show.
#show err/2.
#show warn/2.
