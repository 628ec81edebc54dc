% movement.lp -- agents on the ground and in the air, step by step.
%
% Instance: the scenario (loc/5 at the session's first step, plan/4, speed/2,
% ready/3) and the session's orders (take-off and landing clearances, holds).
% See docs/semantics.md, "Time".
%
% Program parts, grounded by assistant/world/reason.py: step(t) for the first step;
% then, each time the manager advances time from step t - 1 to t, settle(t - 1)
% (the state after every order of step t - 1) and step(t) (the move into t and
% what holds at t). An order given at step t - 1 takes effect in the move into t.

% ----------------------------------------------------------------- Input
#program base.
% speed(A, S): agent A flies S waypoints a step.
%   text: agent {A} flies {S} waypoints a step
#defined speed/2.
% ready(A, V, T): agent A waits at vertiport V and asks for take-off from step T.
%   text: agent {A} waits at vp{V} and asks for take-off from step {T}
%   not: agent {A} does not wait at vp{V} to ask for take-off from step {T}
%   none: agent {A} does not wait on the ground for take-off
#defined ready/3.
% takeoff(R, A): order R clears agent A for take-off.
%   text: the manager cleared agent {A} for take-off
%   not: order {R} does not clear agent {A} for take-off
%   none: no order cleared agent {A} for take-off
#defined takeoff/2.
% land(R, A, V): order R clears agent A to land at vertiport V.
%   text: the manager cleared agent {A} to land at vp{V}
%   not: order {R} does not clear agent {A} to land at vp{V}
%   none: no order cleared agent {A} to land at vp{V}
%   none: order {R} does not clear agent {A} to land
%   none: no order cleared agent {A} to land
#defined land/3.
% hold(R, A): order R tells agent A to hold where it is.
%   text: the manager told agent {A} to hold
%   not: order {R} does not tell agent {A} to hold
%   none: no order told agent {A} to hold
#defined hold/2.
% hold_at(R, A, P): order R tells agent A to hold at waypoint P of its corridor.
%   text: the manager told agent {A} to hold at waypoint {P}
%   not: order {R} does not tell agent {A} to hold at waypoint {P}
%   none: order {R} does not tell agent {A} to hold at a waypoint
%   none: no order told agent {A} to hold at waypoint {P}
%   none: no order told agent {A} to hold at a waypoint
#defined hold_at/3.
% resume(R, A): order R tells agent A to resume its route.
%   text: the manager told agent {A} to resume
%   not: order {R} does not tell agent {A} to resume
%   none: no order told agent {A} to resume
#defined resume/2.

% ---------------------------------------------------------------- Define

% wp(U, V, P): P is a waypoint of corridor U->V (a corridor without edge_range
% has one, waypoint 1: crossing it takes one step).
%   text: waypoint {P} lies on the corridor from vp{U} to vp{V}
%   not: the corridor from vp{U} to vp{V} has no waypoint {P}
%   hide
wp(U, V, P) :- edge_range(U, V, P).
wp(U, V, 1) :- edge(U, V), not has_range(U, V).

% has_range(U, V): corridor U->V has edge_range waypoints.
%   hide
has_range(U, V) :- edge_range(U, V, _).

% first_wp(U, V, P): P is the first waypoint of corridor U->V.
%   text: waypoint {P} is the first of the corridor from vp{U} to vp{V}
%   hide
first_wp(U, V, P) :- wp(U, V, P), not wp(U, V, P-1).

% speed_of(A, S): agent A flies S waypoints a step (1 unless the scenario says).
%   text: agent {A} flies {S} waypoint(s) a step
speed_of(A, S) :- speed(A, S).
speed_of(A, 1) :- agent(A), not has_speed(A).
% has_speed(A): the scenario gives agent A's speed.
%   hide
has_speed(A) :- speed(A, _).

% has_plan(A): agent A has a plan at the start.
%   hide
has_plan(A) :- leg(0, A, _, _).

% leg(R, A, U, V): the route of order R for agent A (0: its plan at the start) uses corridor U->V.
%   text: the route of order {R} for agent {A} uses the corridor from vp{U} to vp{V}
%   not: the route of order {R} for agent {A} does not use the corridor from vp{U} to vp{V}
%   none: the route of order {R} for agent {A} has no corridor from vp{U}
%   none: the route of order {R} for agent {A} has no corridor to vp{V}
%   hide
leg(0, A, U, V) :- start(T), plan(A, T, U, V).

% leg_from(R, A, V): the route of order R for agent A goes on from vertiport V.
%   text: agent {A}'s route goes on from vp{V}
%   not: agent {A}'s route ends at vp{V}
leg_from(R, A, V) :- leg(R, A, V, _).

% leg_to(R, A, V): the route of order R for agent A enters vertiport V.
%   text: agent {A}'s route enters vp{V}
%   not: no corridor of agent {A}'s route enters vp{V}
%   hide
leg_to(R, A, V) :- leg(R, A, _, V).

% route_end(R, A, G): the route of order R for agent A ends at vertiport G.
%   text: agent {A}'s route ends at vp{G}
%   not: agent {A}'s route does not end at vp{G}
%   hide
route_end(R, A, G) :- leg(R, A, _, G), not leg_from(R, A, G).

% route_start(R, A, X): the route of order R for agent A starts at vertiport X.
%   text: agent {A}'s route starts at vp{X}
%   not: agent {A}'s route does not start at vp{X}
%   hide
route_start(R, A, X) :- leg(R, A, X, _), not leg_to(R, A, X).


#program decide(r).
leg(r, A, X, Y) :- new_leg(r, A, X, Y).
leg_from(r, A, X) :- new_leg(r, A, X, _).
leg_to(r, A, Y) :- new_leg(r, A, _, Y).
route_end(r, A, G) :- new_leg(r, A, _, G), not leg_from(r, A, G).
route_start(r, A, X) :- new_leg(r, A, X, _), not leg_to(r, A, X).


#program step(t).

% pos(A, T, U, V, P): at step T, agent A flies at waypoint P of the corridor from U to V.
%   text: at step {T}, agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
%   not: at step {T}, agent {A} is not at waypoint {P} of the corridor from vp{U} to vp{V}
%   none: at step {T}, agent {A} is not on the corridor from vp{U} to vp{V}
%   none: at step {T}, agent {A} is not on a corridor from vp{U}
%   none: at step {T}, agent {A} is not on a corridor to vp{V}
%   none: at step {T}, agent {A} is not flying
%   hide
pos(A, t, U, V, P) :- start(t), loc(A, t, U, V, P).
pos(A, t, U, V, P) :- moving(A, t, S, U, V, P), speed_of(A, S).
pos(A, t, U, V, P) :-
    moving(A, t, F, U, V, P), speed_of(A, S), F < S, stop_at(A, t-1, U, V, P).
pos(A, t, U, V, P) :- pos(A, t-1, U, V, P), halted(A, t-1).
pos(A, t, V, W, P) :- departs(A, t, V, W, P).

% moving(A, T, F, U, V, P): in the move into step T, agent A has flown F
% waypoints and is at waypoint P of the corridor from U to V.
%   text: on its way to step {T}, agent {A} passes waypoint {P} of the corridor from vp{U} to vp{V}
%   not: on its way to step {T}, agent {A} does not pass waypoint {P} of the corridor from vp{U} to vp{V}
%   none: on its way to step {T}, agent {A} passes no waypoint of the corridor from vp{U} to vp{V}
%   none: on its way to step {T}, agent {A} passes no waypoint of a corridor to vp{V}
%   none: on its way to step {T}, agent {A} passes no waypoint
%   hide
moving(A, t, 0, U, V, P) :- pos(A, t-1, U, V, P), not halted(A, t-1).
moving(A, t, F+1, U, V, P+1) :-
    moving(A, t, F, U, V, P), F >= 0, speed_of(A, S), F < S, wp(U, V, P+1),
    not stop_at(A, t-1, U, V, P).
moving(A, t, F+1, V, W, Q) :-
    moving(A, t, F, U, V, P), F >= 0, speed_of(A, S), F < S, not wp(U, V, P+1),
    not stop_at(A, t-1, U, V, P), flies(A, t-1, R), leg(R, A, V, W), first_wp(V, W, Q).

% departs(A, T, V, W, P): agent A, cleared for take-off at step T - 1, leaves vertiport V
% and is at the first waypoint P of the corridor from V to W at step T.
%   text: agent {A} takes off from vp{V} into the corridor from vp{V} to vp{W} at step {T}
%   not: agent {A} does not take off from vp{V} into the corridor from vp{V} to vp{W} at step {T}
%   none: agent {A} does not take off at step {T}
departs(A, t, V, W, P) :-
    waiting(A, t-1, V), takes_off(A, t-1), flies(A, t-1, R), leg(R, A, V, W), first_wp(V, W, P).

% waiting(A, T, V): at step T, agent A is on the ground at vertiport V, not yet cleared for take-off.
%   text: at step {T}, agent {A} waits on the ground at vp{V}
%   not: at step {T}, agent {A} is not waiting at vp{V}
%   none: at step {T}, agent {A} is not waiting on the ground
waiting(A, t, V) :- start(t), ready(A, V, _), not loc(A, t, _, _, _).
waiting(A, t, V) :- waiting(A, t-1, V), not takes_off(A, t-1).

% arrived(A, T, G): at step T, agent A has reached vertiport G, the end of its plan,
% and waits for a landing clearance.
%   text: at step {T}, agent {A} has reached vp{G} and waits to land
%   not: at step {T}, agent {A} is not waiting to land at vp{G}
%   none: at step {T}, agent {A} is not waiting to land
arrived(A, t, V) :-
    moving(A, t, F, U, V, P), speed_of(A, S), F < S, not wp(U, V, P+1),
    not stop_at(A, t-1, U, V, P), flies(A, t-1, R), not leg_from(R, A, V).
arrived(A, t, G) :- arrived(A, t-1, G), not lands(A, t-1).

% landed(A, T, G): at step T, agent A has landed at vertiport G.
%   text: at step {T}, agent {A} has landed at vp{G}
%   not: at step {T}, agent {A} has not landed at vp{G}
%   none: at step {T}, agent {A} has not landed
landed(A, t, G) :- arrived(A, t-1, G), lands(A, t-1).
landed(A, t, G) :- landed(A, t-1, G).

% flying(A, T): at step T, agent A is in the air on a corridor.
%   text: at step {T}, agent {A} is flying
%   not: at step {T}, agent {A} is not flying
flying(A, t) :- pos(A, t, _, _, _).

% covers(M, A, T): at step T, UATM M covers the waypoint where agent A is.
%   text: UATM {M} covers agent {A}'s waypoint at step {T}
%   not: UATM {M} does not cover agent {A}'s waypoint at step {T}
%   none: no UATM covers agent {A}'s waypoint at step {T}
covers(M, A, t) :- pos(A, t, U, V, P), covered_wp(U, V, M, P).

% covered(A, T): at step T, some UATM covers agent A.
%   text: some UATM covers agent {A} at step {T}
%   not: no UATM covers agent {A}'s waypoint at step {T}
covered(A, t) :- covers(_, A, t).

% enters(A, T, M): at step T, agent A comes into UATM M's coverage.
%   text: agent {A} comes into UATM {M}'s coverage at step {T}
enters(A, t, M) :- covers(M, A, t), flying(A, t-1), not covers(M, A, t-1).
enters(A, t, M) :- covers(M, A, t), departs(A, t, _, _, _).

% requests_takeoff(A, T, V): at step T, agent A waits at V and asks for take-off.
%   text: at step {T}, agent {A} asks for take-off at vp{V}
%   not: at step {T}, agent {A} has not asked for take-off
%   none: at step {T}, agent {A} has not asked for take-off
requests_takeoff(A, t, V) :- waiting(A, t, V), ready(A, V, T0), T0 <= t.

% requests_landing(A, T, G): at step T, agent A asks to land at G.
%   text: at step {T}, agent {A} asks to land at vp{G}
%   none: at step {T}, agent {A} is not asking to land
requests_landing(A, t, G) :- arrived(A, t, G).


#program settle(t).

% received(A, T): agent A received a new route at step T.
%   hide
received(A, t) :- receives(A, t, _).
% newer(A, T, R): agent A received a route of an order later than R at step T.
%   hide
newer(A, t, R) :- receives(A, t, R), receives(A, t, R2), R < R2.

% flies(A, T, R): after the orders of step T, agent A flies the route of order R
% (0: its plan at the start); the route's corridors are leg(R, A, U, V).
%   text: after step {T}, agent {A} flies the route of order {R}
%   not: after step {T}, agent {A} does not fly the route of order {R}
%   none: after step {T}, agent {A} has no plan on board
flies(A, t, 0) :- start(t), has_plan(A), not received(A, t).
flies(A, t, R) :- flies(A, t-1, R), not received(A, t), not landed(A, t).
flies(A, t, R) :- receives(A, t, R), not newer(A, t, R).

% takes_off(A, T): agent A was cleared for take-off at step T.
%   text: agent {A} was cleared for take-off at step {T}
%   not: agent {A} was not cleared for take-off at step {T}
takes_off(A, t) :- takeoff(R, A), order_at(R, t).

% lands(A, T): agent A was cleared to land at step T.
%   text: agent {A} was cleared to land at step {T}
%   not: agent {A} was not cleared to land at step {T}
lands(A, t) :- land(R, A, _), order_at(R, t).

% resumed(A, T): agent A was told to resume at step T.
%   text: agent {A} was told to resume at step {T}
%   not: agent {A} was not told to resume at step {T}
resumed(A, t) :- resume(R, A), order_at(R, t).

% resumed_after(A, T, R): after hold order R, agent A was told to resume at step T.
%   hide
resumed_after(A, t, R) :- hold(R, A), resume(R2, A), order_at(R2, t), R < R2.

% halted(A, T): after the orders of step T, agent A holds where it is.
%   text: after step {T}, agent {A} holds where it is
%   not: after step {T}, agent {A} is not holding
halted(A, t) :- hold(R, A), order_at(R, t), not resumed_after(A, t, R).
halted(A, t) :- halted(A, t-1), not resumed(A, t), flying(A, t).
halted(A, t) :- stop_at(A, t-1, U, V, P), pos(A, t, U, V, P), not resumed(A, t).

% stop_at(A, T, U, V, P): after the orders of step T, agent A is to hold when it
% reaches waypoint P of the corridor from U to V.
%   text: after step {T}, agent {A} is to hold at waypoint {P} of the corridor from vp{U} to vp{V}
%   none: after step {T}, agent {A} is to hold at no waypoint
%   hide
stop_at(A, t, U, V, P) :- hold_at(R, A, P), order_at(R, t), pos(A, t, U, V, Q), Q < P.
stop_at(A, t, U, V, P) :- stop_at(A, t-1, U, V, P), not pos(A, t, U, V, P), not resumed(A, t).
halted(A, t) :- hold_at(R, A, P), order_at(R, t), pos(A, t, _, _, P).

#program base.
% ---------------------------------------------------------------- Display
#show pos/5.
#show arrived/3.
#show landed/3.
#show enters/3.
#show requests_takeoff/3.
#show requests_landing/3.
#show halted/2.
#show departs/5.
