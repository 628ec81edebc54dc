% orders.lp -- what an order concerns, the new routes, their delivery.
%
% An order is one sentence of the manager (its clauses K = 1, 2, ...). It is
% evaluated against the plans in force before it (after order R-1) and takes
% effect at the step after the one it was given at. See docs/semantics.md.

% ----------------------------------------------------------------- Input
% order_by(R, S): order R was given by the manager of vertiport S.
%   text: the manager of vp{S} gave order {R}
#defined order_by/2.
% congested(R, K, U, V): clause K of order R reports the corridor U->V congested.
%   text: the manager reported the corridor from vp{U} to vp{V} congested
%   not: no report closes the corridor from vp{U} to vp{V}
#defined congested/4.
% detour_via(R, K, G, W): clause K of order R: detour all agents heading to G via W.
%   text: the manager ordered all agents heading to vp{G} detoured via vp{W}
#defined detour_via/4.
% detour_route(R, K, G): clause K of order R: detour all agents heading to G along the route of the clause.
%   text: the manager ordered all agents heading to vp{G} detoured along a given route
#defined detour_route/3.
% reroute_agent(R, K, A): clause K of order R: agent A, change your route to the route of the clause.
%   text: the manager ordered agent {A} to change its route
#defined reroute_agent/3.
% route(R, K, I, X): the I-th vertiport of the route given in clause K of order R is X.
%   text: stop {I} of the route given in order {R} is vp{X}
#defined route/4.
% proposal(R, A, X, Y): the route planner's new route for agent A in order R goes from X to Y.
%   text: the route planner's shortest route for agent {A} goes from vp{X} to vp{Y}
#defined proposal/4.
% no_proposal(R, A): the route planner found no route for agent A in order R.
%   text: the route planner found no route for agent {A} that avoids the closed corridors
#defined no_proposal/2.

% ---------------------------------------------------------------- Define

% closed(R, U, V): when order R is given, the corridor U->V is closed to new routes.
%   text: the corridor from vp{U} to vp{V} is closed
%   not: the corridor from vp{U} to vp{V} is open
closed(R, U, V) :- order(R), congested(R0, _, U, V), R0 <= R.

% report_clause(R, K): clause K of order R is a congestion report.
%   hide
report_clause(R, K) :- congested(R, K, _, _).
% detour_clause(R, K): clause K of order R names the agents and the way to reroute them.
%   hide
detour_clause(R, K) :- detour_via(R, K, _, _).
detour_clause(R, K) :- route_clause(R, K).
% route_clause(R, K): clause K of order R gives the route itself.
%   hide
route_clause(R, K) :- detour_route(R, K, _).
route_clause(R, K) :- reroute_agent(R, K, _).

% concerns(R, K, A): clause K of order R concerns agent A.
%   text: order {R} concerns agent {A}
%   not: order {R} does not concern agent {A}
%   none: order {R} does not concern agent {A}
concerns(R, K, A) :- congested(R, K, U, V), ahead(R, A, U, V), not inside(R, A, U, V).
concerns(R, K, A) :- detour_via(R, K, G, W), heading(R, A, G), not passes(R, A, W).
concerns(R, K, A) :- detour_route(R, K, G), heading(R, A, G).
concerns(R, K, A) :- reroute_agent(R, K, A), positioned(R, A).

% by_detour(R, A): a detour clause of order R concerns agent A.
%   hide
by_detour(R, A) :- concerns(R, K, A), detour_clause(R, K).
% earlier(R, K, A): an earlier clause of the same kind than K already rules agent A.
%   hide
earlier(R, K, A) :- concerns(R, K, A), detour_clause(R, K), concerns(R, K0, A), detour_clause(R, K0), K0 < K.
earlier(R, K, A) :- concerns(R, K, A), report_clause(R, K), concerns(R, K0, A), report_clause(R, K0), K0 < K.

% rules(R, K, A): clause K of order R decides agent A's new route.
%   text: clause {K} of order {R} decides agent {A}'s new route
%   hide
rules(R, K, A) :- concerns(R, K, A), detour_clause(R, K), not earlier(R, K, A).
rules(R, K, A) :- concerns(R, K, A), report_clause(R, K), not by_detour(R, A), not earlier(R, K, A).

% concerned(R, A): order R concerns agent A.
%   text: order {R} concerns agent {A}
%   not: order {R} does not concern agent {A}
%   hide
concerned(R, A) :- rules(R, _, A).

% --- Delivery

% speaks_through(R, M): order R goes through UATM M, the smallest UATM that covers the speaker's vertiport.
%   text: order {R} goes through UATM {M}, which covers the speaker's vertiport
speaks_through(R, M) :- order_by(R, S), cover(M, S), not smaller_cover(M, S).
% smaller_cover(M, S): a UATM smaller than M covers vertiport S.
%   hide
smaller_cover(M, S) :- cover(M, S), cover(M0, S), M0 < M.

% direct(R, A): the speaker's UATM covers agent A and sends it order R's new route itself.
%   text: the speaker's UATM covers agent {A} and sends it the new route directly
%   not: the new route does not go to agent {A} directly
direct(R, A) :- concerned(R, A), order_at(R, T), speaks_through(R, M), covers(M, A, T).

% relay(R, A, M): UATM M relays order R's new route to agent A: the speaker's UATM
%   none: no UATM relays the new route to agent {A}
% does not cover the agent, M does, and no smaller UATM does.
%   text: UATM {M} covers agent {A} and relays the new route to it
%   not: UATM {M} does not relay the new route to agent {A}
relay(R, A, M) :- concerned(R, A), order_at(R, T), not direct(R, A), covers(M, A, T), not smaller_relay(R, A, M).
% smaller_relay(R, A, M): a UATM smaller than M covers agent A.
%   hide
smaller_relay(R, A, M) :- concerned(R, A), order_at(R, T), covers(M, A, T), covers(M0, A, T), M0 < M.

% delivered(R, A): order R's new route reaches agent A, directly or relayed.
%   text: the new route reaches agent {A}
%   not: the new route does not reach agent {A}
%   hide
delivered(R, A) :- direct(R, A).
delivered(R, A) :- relay(R, A, _).

% unreachable(R, A): order R concerns agent A, which could follow a new route, but no UATM covers it.
%   text: no UATM covers agent {A}, so the new route cannot reach it
unreachable(R, A) :- concerned(R, A), order_at(R, T), not covered(A, T), not blocked(R, A).

% --- New routes

% route_leg(R, K, X, Y): the route given in clause K of order R goes from X to Y.
%   text: the given route goes from vp{X} to vp{Y}
%   not: the given route does not go from vp{X} to vp{Y}
route_leg(R, K, X, Y) :- route(R, K, I, X), route(R, K, I+1, Y).

% route_goes_on(R, K, I): the route of clause K of order R has a stop after stop I.
%   hide
route_goes_on(R, K, I) :- route(R, K, I+1, _).
% route_end(R, K, X): the route of clause K of order R ends at X.
%   text: the given route ends at vp{X}
route_end(R, K, X) :- route(R, K, I, X), not route_goes_on(R, K, I).

% wants_route(R, A, U, V, W, G): the route planner is asked, for agent A on corridor
% U->V, for the shortest route from V via W to G that avoids the closed corridors.
%   text: agent {A} needs a new route from the corridor from vp{U} to vp{V} via vp{W} to vp{G}
wants_route(R, A, U, V, G, G) :- rules(R, K, A), report_clause(R, K), at(R, A, U, V, _), heading(R, A, G).
wants_route(R, A, U, V, W, G) :- rules(R, K, A), detour_via(R, K, G, W), at(R, A, U, V, _).

% new_leg(R, A, X, Y): the new route of order R for agent A goes from X to Y.
%   text: agent {A}'s new route goes from vp{X} to vp{Y}
%   not: agent {A}'s new route does not go from vp{X} to vp{Y}
%   none: agent {A} has no new route
%   hide
new_leg(R, A, X, Y) :- proposal(R, A, X, Y).
new_leg(R, A, U, V) :- rules(R, K, A), route_clause(R, K), at(R, A, U, V, _), route_leg(R, K, U, V).
new_leg(R, A, V, W) :- new_leg(R, A, U, V), rules(R, K, A), route_clause(R, K), route_leg(R, K, V, W).

% follows(R, A, K, U): in order R, agent A's new route is the route of clause K from vertiport U on.
%   text: agent {A}'s new route is the given route from vp{U} on
%   hide
follows(R, A, K, U) :- rules(R, K, A), route_clause(R, K), at(R, A, U, _, _).

% has_new_route(R, A): order R gives agent A a new route.
%   text: agent {A} has a new route
%   not: agent {A} has no new route
%   hide
has_new_route(R, A) :- new_leg(R, A, _, _).
% new_leaves(R, A, X): agent A's new route in order R goes on from X.
%   hide
new_leaves(R, A, X) :- new_leg(R, A, X, _).
% new_end(R, A, X): agent A's new route in order R ends at X.
%   text: agent {A}'s new route ends at vp{X}
new_end(R, A, Y) :- new_leg(R, A, _, Y), not new_leaves(R, A, Y).

% ------------------------------------------------------------------ Test

% unable(R, A, Why): order R concerns agent A, but its new route cannot be given, because of Why.
%   text: agent {A} cannot be rerouted: {Why}
unable(R, A, off_route(U, V)) :- rules(R, K, A), route_clause(R, K), at(R, A, U, V, _), not route_leg(R, K, U, V).
unable(R, A, no_route(V, W, G)) :- wants_route(R, A, _, V, W, G), no_proposal(R, A).
unable(R, A, no_corridor(X, Y)) :- new_leg(R, A, X, Y), not edge(X, Y).
unable(R, A, closed(X, Y)) :- new_leg(R, A, X, Y), closed(R, X, Y), not inside(R, A, X, Y).
unable(R, A, wrong_end(X, G)) :- concerned(R, A), heading(R, A, G), new_end(R, A, X), X != G.
unable(R, A, not_flying) :- reroute_agent(R, _, A), not positioned(R, A).

% blocked(R, A): agent A cannot be rerouted by order R.
%   hide
blocked(R, A) :- unable(R, A, _).

% refused(R, Why): order R is refused as a whole, because of Why; nothing changes.
%   text: the order is refused: {Why}
refused(R, no_corridor(X, Y)) :- route_leg(R, _, X, Y), not edge(X, Y).
refused(R, closed(X, Y)) :- route_leg(R, _, X, Y), closed(R, X, Y).
refused(R, repeats(X)) :- route(R, K, I, X), route(R, K, J, X), I < J.
refused(R, wrong_end(X, G)) :- detour_route(R, K, G), route_end(R, K, X), X != G.
refused(R, wrong_end(X, G)) :- reroute_agent(R, K, A), heading(R, A, G), route_end(R, K, X), X != G.
% void(R): order R is refused.
%   hide
void(R) :- refused(R, _).

% rerouted(R, A): order R reroutes agent A: its new route reaches it and is valid.
%   text: order {R} reroutes agent {A}
%   not: order {R} does not reroute agent {A}
rerouted(R, A) :- delivered(R, A), has_new_route(R, A), not blocked(R, A), not void(R).

% detour_request(A, T): agent A receives a detour request effective at step T (the paper's atom).
%   text: agent {A} receives a detour request for step {T}
detour_request(A, T+1) :- rerouted(R, A), order_at(R, T).
% change_route(A, T): agent A changes its route at step T (the paper's atom).
%   text: agent {A} changes its route at step {T}
change_route(A, T+1) :- rerouted(R, A), order_at(R, T).

% ---------------------------------------------------------------- Display
#show concerned/2.
#show direct/2.
#show relay/3.
#show unreachable/2.
#show wants_route/6.
#show new_leg/4.
#show follows/4.
#show unable/3.
#show refused/2.
#show rerouted/2.
#show closed/3.
#show speaks_through/2.
#show detour_request/2.
#show change_route/2.
