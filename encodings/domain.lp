% domain.lp -- positions, coverage and plans, before and after each order.
%
% Instance: a scenario in the paper's vocabulary (encodings/scenarios/*.lp) and
% the session's facts (made by assistant/facts.py from the manager's sentences).
% No number of the paper's scenario appears here.
%
% Each predicate has a doc comment: its meaning, then English templates used by
% explanations ("text:" when it holds, "not:" when it does not).

% ----------------------------------------------------------------- Input
% Scenario (see docs/semantics.md).
#defined vp/1.
#defined edge/2.
#defined uatm/1.
#defined agent/1.
#defined cover/2.
#defined edge_range/3.
#defined covered_wp/4.
#defined loc/5.
#defined plan/4.
#defined step/1.
% Session.
% start(T): the session started at step T.
%   text: the session started at step {T}
#defined start/1.
% now(T): the session is at step T.
%   text: it is step {T}
#defined now/1.
% last(L): L orders have been given (the plans in force are those after order L).
%   text: {L} orders have been given
#defined last/1.
% order(R): the manager gave order R (R = 1, 2, ...).
%   text: the manager gave order {R}
#defined order/1.
% order_at(R, T): order R was given at step T.
%   text: order {R} was given at step {T}
#defined order_at/2.

% ---------------------------------------------------------------- Define

% at(R, A, U, V, P): when order R is given, agent A is at waypoint P of corridor U->V.
%   text: agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
%   not: agent {A} has no position when order {R} is given
at(R, A, U, V, P) :- order_at(R, T), loc(A, T, U, V, P).

% positioned(R, A): agent A has a position when order R is given.
%   text: agent {A} has a position
%   not: agent {A} has no position (it is not flying)
positioned(R, A) :- at(R, A, _, _, _).

% inside(R, A, U, V): when order R is given, agent A is already inside corridor U->V.
%   text: agent {A} is already inside the corridor from vp{U} to vp{V}
%   not: agent {A} is not inside the corridor from vp{U} to vp{V}
inside(R, A, U, V) :- at(R, A, U, V, _).

% covers(M, A, T): at step T, UATM M covers the waypoint where agent A is.
%   text: UATM {M} covers agent {A}'s waypoint at step {T}
%   not: UATM {M} does not cover agent {A}'s waypoint at step {T}
covers(M, A, T) :- loc(A, T, U, V, P), covered_wp(U, V, M, P).

% covered(A, T): at step T, some UATM covers agent A.
%   text: some UATM covers agent {A} at step {T}
%   not: no UATM covers agent {A}'s waypoint at step {T}
covered(A, T) :- covers(_, A, T).

% plan_in(R, A, U, V): after order R (0: before any order), agent A's plan uses corridor U->V.
%   text: agent {A}'s plan uses the corridor from vp{U} to vp{V}
%   not: agent {A}'s plan does not use the corridor from vp{U} to vp{V}
plan_in(0, A, U, V) :- start(T), plan(A, T, U, V).
plan_in(R, A, U, V) :- order(R), plan_in(R-1, A, U, V), not rerouted(R, A).
plan_in(R, A, U, V) :- rerouted(R, A), new_leg(R, A, U, V).

% plan_leaves(R, A, U): after order R, agent A's plan has a corridor leaving vertiport U.
%   text: agent {A}'s plan goes on from vp{U}
%   not: agent {A}'s plan ends at vp{U}
plan_leaves(R, A, U) :- plan_in(R, A, U, _).

% target(R, A, G): after order R, agent A's plan ends at vertiport G.
%   text: agent {A}'s plan ends at vp{G}
%   not: agent {A}'s plan does not end at vp{G}
target(R, A, G) :- plan_in(R, A, _, G), not plan_leaves(R, A, G).

% ahead(R, A, U, V): before order R, corridor U->V is on agent A's remaining route
% (its current corridor, and every plan corridor after it).
%   text: the corridor from vp{U} to vp{V} is on agent {A}'s remaining route
%   not: agent {A}'s remaining route does not use the corridor from vp{U} to vp{V}
ahead(R, A, U, V) :- at(R, A, U, V, _), plan_in(R-1, A, U, V).
ahead(R, A, V, W) :- ahead(R, A, U, V), plan_in(R-1, A, V, W).

% passes(R, A, W): before order R, agent A's remaining route passes vertiport W.
%   text: agent {A}'s remaining route already passes vp{W}
%   not: agent {A}'s remaining route does not pass vp{W}
passes(R, A, W) :- ahead(R, A, _, W).

% heading(R, A, G): when order R is given, agent A is flying and heading to vertiport G.
%   text: agent {A} is heading to vp{G}
%   not: agent {A} is not heading to vp{G}
heading(R, A, G) :- positioned(R, A), target(R-1, A, G).

% ---------------------------------------------------------------- Display
#show at/5.
#show covers/3.
#show plan_in/4.
#show target/3.
