% authority.lp -- who may order what.
%
% A manager speaks for one vertiport S (order_by(R, S)). They may report on, and
% clear, only corridors that touch S; detour only the agents heading to S; clear
% take-off from S and landing at S only; and give an agent a route, a hold or a
% resume only when its route starts or ends at S. An order that oversteps is
% refused as a whole (refused/2), like any other refusal, so it changes nothing
% and is explained from these rules. (A UATM relays only for agents it covers:
% relay_at/4 in orders.lp requires it.)

% ---------------------------------------------------------------- Define
#program state(s).

% source(R, A, X): after order R, agent A's plan starts at vertiport X.
%   text: agent {A}'s route starts at vp{X}
%   not: agent {A}'s route does not start at vp{X}
%   none: agent {A} has no route
source(s, A, X) :- version(s, A, O), route_start(O, A, X).


#program order(r).

% (Grounded with the order, before decide(r): there, the plans after the order
% are being decided, and these rules read the plans before it.)

% touches(R, U, V): the corridor from U to V touches the vertiport of order R's speaker.
%   text: the corridor from vp{U} to vp{V} touches the speaker's vertiport
%   not: the corridor from vp{U} to vp{V} does not touch the speaker's vertiport
touches(r, U, V) :- order_by(r, U), edge(U, V).
touches(r, U, V) :- order_by(r, V), edge(U, V).

% answers_to(R, A): agent A's route starts or ends at the vertiport of order R's speaker.
%   text: agent {A}'s route starts or ends at the speaker's vertiport
%   not: agent {A}'s route neither starts nor ends at the speaker's vertiport
answers_to(r, A) :- order_by(r, S), source(r-1, A, S).
answers_to(r, A) :- order_by(r, S), target(r-1, A, S).


#program decide(r).

% commands(R, A): order R gives agent A a hold or a resume.
%   hide
commands(r, A) :- hold(r, A).
commands(r, A) :- hold_at(r, A, _).
commands(r, A) :- resume(r, A).

refused(r, may_not_report(S, U, V)) :- congested(r, _, U, V), order_by(r, S), not touches(r, U, V).
refused(r, may_not_report(S, U, V)) :- reopen(r, _, U, V), order_by(r, S), not touches(r, U, V).
refused(r, may_not_detour(S, G)) :- detour_via(r, _, G, _), order_by(r, S), S != G.
refused(r, may_not_detour(S, G)) :- detour_route(r, _, G), order_by(r, S), S != G.
refused(r, may_not_reroute(S, A)) :- reroute_agent(r, _, A), order_by(r, S), not answers_to(r, A).
refused(r, may_not_order(S, A)) :- commands(r, A), order_by(r, S), not answers_to(r, A).
refused(r, may_not_clear_takeoff(S, A, V)) :-
    takeoff(r, A), order_at(r, T), requests_takeoff(A, T, V), order_by(r, S), S != V.
refused(r, may_not_clear_takeoff(S, A, V)) :-
    takeoff(r, A), order_at(r, T), waiting(A, T, V), order_by(r, S), S != V.
refused(r, may_not_clear_landing(S, A, V)) :- land(r, A, V), order_by(r, S), S != V.

#program base.
% ---------------------------------------------------------------- Display
