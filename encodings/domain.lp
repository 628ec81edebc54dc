% domain.lp -- positions, coverage and plans, before and after each order.
%
% Instance: a scenario in the paper's vocabulary (encodings/scenarios/*.lp) and
% the session's facts (made by assistant/world/facts.py from the manager's sentences).
% No number of the paper's scenario appears here.
%
% Each predicate has a doc comment: its meaning, then English templates used by
% explanations ("text:" when it holds, "not:" when it does not).

% ----------------------------------------------------------------- Input
#program base.

% Scenario (see docs/semantics.md).
% vp(V): vertiport V exists.
%   text: vertiport vp{V} exists
#defined vp/1.
% edge(U, V): there is a corridor from U to V.
%   text: there is a corridor from vp{U} to vp{V}
%   not: there is no corridor from vp{U} to vp{V}
#defined edge/2.
% uatm(M): UATM M exists.
%   text: UATM {M} exists
#defined uatm/1.
% agent(A): agent A exists.
%   text: agent {A} exists
%   hide
#defined agent/1.
% cover(M, V): UATM M covers vertiport V.
%   text: UATM {M} covers vp{V}
%   not: UATM {M} does not cover vp{V}
#defined cover/2.
% edge_range(U, V, P): waypoint P lies on the corridor from U to V.
%   text: waypoint {P} lies on the corridor from vp{U} to vp{V}
%   range: the corridor from vp{U} to vp{V} has waypoints {P}
#defined edge_range/3.
% covered_wp(U, V, M, P): UATM M covers waypoint P of the corridor from U to V.
%   text: UATM {M} covers waypoint {P} of the corridor from vp{U} to vp{V}
%   not: UATM {M} does not cover waypoint {P} of the corridor from vp{U} to vp{V}
%   range: UATM {M} covers waypoints {P} of it
%   none: no UATM covers waypoint {P} of the corridor from vp{U} to vp{V}
%   none: UATM {M} covers no waypoint of the corridor from vp{U} to vp{V}
#defined covered_wp/4.
% loc(A, T, U, V, P): at step T, agent A is at waypoint P of the corridor from U to V.
%   text: at step {T}, agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
%   not: at step {T}, agent {A} is not at waypoint {P} of the corridor from vp{U} to vp{V}
%   none: at step {T}, agent {A} is not on the corridor from vp{U} to vp{V}
%   none: at step {T}, agent {A} is not on a corridor to vp{V}
%   none: at step {T}, agent {A} has no position
#defined loc/5.
% plan(A, T, U, V): at step T, agent A's plan uses the corridor from U to V.
%   text: at step {T}, agent {A}'s plan uses the corridor from vp{U} to vp{V}
%   not: at step {T}, agent {A}'s plan does not use the corridor from vp{U} to vp{V}
%   none: at step {T}, agent {A}'s plan has no corridor from vp{U} to vp{V}
%   none: at step {T}, agent {A}'s plan has no corridor from vp{U}
%   none: at step {T}, agent {A}'s plan has no corridor to vp{V}
%   none: at step {T}, agent {A} has no plan
#defined plan/4.
% step(T): step T is known.
%   text: step {T} is known
#defined step/1.
% Session.
% start(T): the session started at step T.
%   text: the session started at step {T}
%   hide
#defined start/1.
% order(R): the manager gave order R (R = 1, 2, ...).
%   text: the manager gave order {R}
%   not: the manager did not give order {R}
%   hide
#defined order/1.
% order_at(R, T): order R was given at step T.
%   text: order {R} was given at step {T}
%   not: order {R} was not given at step {T}
%   none: order {R} was given at no step
%   none: no order was given at step {T}
%   hide
#defined order_at/2.

% ---------------------------------------------------------------- Define
%
% Program parts, grounded in this order by assistant/world/reason.py: base, the
% network layers (network.lp), state(0) and step(T0) for the first step T0;
% then for each order r given at step T: order(r) with send(r, T), then
% decide(r), state(r) and sent(r, T); when time advances to step T + 1:
% settle(T), step(T + 1), and send(r', T + 1), sent(r', T + 1) for every order
% r' that still awaits an agent; and query(q) with query_F(q) of its form F for
% each question. A part only refers to atoms of parts grounded before it, so the
% grounder evaluates every part completely (every atom is a fact).

% version(R, A, O): after order R (0: before any order), agent A's plan is the
% route of order O (0: its plan at the start, empty for an agent without one),
% whose corridors are leg(O, A, U, V).
% An order copies one atom per agent, not the agent's whole route.
%   text: agent {A}'s plan is the route of order {O}
%   not: agent {A}'s plan is not the route of order {O}
%   none: agent {A} has no plan
%   hide
version(0, A, 0) :- agent(A).


#program state(s).

% target(R, A, G): after order R, agent A's plan ends at vertiport G.
%   text: agent {A}'s plan ends at vp{G}
%   not: agent {A}'s plan does not end at vp{G}
%   none: agent {A}'s plan has no end
%   hide
target(s, A, G) :- version(s, A, O), route_end(O, A, G).


#program order(r).

% at(R, A, U, V, P): when order R is given, agent A is at waypoint P of corridor U->V.
%   text: agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
%   not: order {R} does not consider agent {A} at waypoint {P} of the corridor from vp{U} to vp{V}
%   none: order {R} does not consider agent {A} on the corridor from vp{U} to vp{V}
%   none: order {R} does not consider agent {A} on a corridor from vp{U}
%   none: order {R} does not consider agent {A} on a corridor to vp{V}
%   none: order {R} considers no position of agent {A}
%   hide
at(r, A, U, V, P) :- order_at(r, T), fleet_order(r), pos(A, T, U, V, P).
at(r, A, U, V, P) :- order_at(r, T), addressed(r, A), pos(A, T, U, V, P).

% fleet_order(R): order R may concern any flying agent (a report or a detour).
%   text: order {R} may concern any flying agent
%   hide
fleet_order(r) :- congested(r, _, _, _).
fleet_order(r) :- detour_via(r, _, _, _).
fleet_order(r) :- detour_route(r, _, _).

% addressed(R, A): order R is addressed to agent A.
%   text: order {R} is addressed to agent {A}
%   hide
addressed(r, A) :- reroute_agent(r, _, A).
addressed(r, A) :- takeoff(r, A).
addressed(r, A) :- land(r, A, _).
addressed(r, A) :- hold(r, A).
addressed(r, A) :- hold_at(r, A, _).
addressed(r, A) :- resume(r, A).

% positioned(R, A): agent A has a position when order R is given.
%   text: agent {A} has a position
%   not: order {R} considers no position of agent {A} (it is not flying, or the order is not about it)
%   hide
positioned(r, A) :- at(r, A, _, _, _).

% inside(R, A, U, V): when order R is given, agent A is already inside corridor U->V.
%   text: agent {A} is already inside the corridor from vp{U} to vp{V}
%   not: agent {A} is not inside the corridor from vp{U} to vp{V}
inside(r, A, U, V) :- at(r, A, U, V, _).

% ahead(R, A, U, V): before order R, corridor U->V is on agent A's remaining route
%   none: agent {A}'s remaining route has no corridor to vp{V}
%   none: agent {A}'s remaining route has no corridor from vp{U}
%   none: agent {A} has no remaining route
% (its current corridor, and every plan corridor after it).
%   text: the corridor from vp{U} to vp{V} is on agent {A}'s remaining route
%   not: agent {A}'s remaining route does not use the corridor from vp{U} to vp{V}
ahead(r, A, U, V) :- at(r, A, U, V, _), version(r-1, A, O), leg(O, A, U, V).
ahead(r, A, V, W) :- ahead(r, A, U, V), version(r-1, A, O), leg(O, A, V, W).

% passes(R, A, W): before order R, agent A's remaining route passes vertiport W.
%   text: agent {A}'s remaining route already passes vp{W}
%   not: agent {A}'s remaining route does not pass vp{W}
passes(r, A, W) :- ahead(r, A, _, W).

% heading(R, A, G): when order R is given, agent A is flying and heading to vertiport G.
%   text: agent {A} is heading to vp{G}
%   not: agent {A} is not heading to vp{G}
%   hide
heading(r, A, G) :- positioned(r, A), target(r-1, A, G).


#program decide(r).

version(r, A, O) :- order(r), version(r-1, A, O), not assigned(r, A).
version(r, A, r) :- order(r), assigned(r, A).

#program base.
% ---------------------------------------------------------------- Display

