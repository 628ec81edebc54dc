% orders.lp -- what an order concerns, the new routes, their delivery.
%
% An order is one sentence of the manager (its clauses K = 1, 2, ...). It is
% evaluated against the plans in force before it (after order R-1) and takes
% effect at the step after the one it was given at. See docs/semantics.md.

% ----------------------------------------------------------------- Input
#program base.
% order_by(R, S): order R was given by the manager of vertiport S.
%   text: the manager of vp{S} gave order {R}
#defined order_by/2.
% congested(R, K, U, V): clause K of order R reports the corridor U->V congested.
%   text: the manager reported the corridor from vp{U} to vp{V} congested
%   not: clause {K} of order {R} does not report the corridor from vp{U} to vp{V} congested
%   none: order {R} does not report the corridor from vp{U} to vp{V} congested
%   none: order {R} reports no corridor congested
#defined congested/4.
% detour_via(R, K, G, W): clause K of order R: detour all agents heading to G via W.
%   text: the manager ordered all agents heading to vp{G} detoured via vp{W}
%   not: clause {K} of order {R} does not detour the agents heading to vp{G} via vp{W}
%   none: order {R} does not detour the agents heading to vp{G} via vp{W}
%   none: order {R} detours no agents heading to vp{G} via a vertiport
%   none: order {R} orders no detour via a vertiport
#defined detour_via/4.
% detour_route(R, K, G): clause K of order R: detour all agents heading to G along the route of the clause.
%   text: the manager ordered all agents heading to vp{G} detoured along a given route
%   not: clause {K} of order {R} does not detour the agents heading to vp{G} along a given route
%   none: order {R} does not detour the agents heading to vp{G} along a given route
%   none: order {R} orders no detour along a given route
#defined detour_route/3.
% reroute_agent(R, K, A): clause K of order R: agent A, change your route to the route of the clause.
%   text: the manager ordered agent {A} to change its route
%   not: clause {K} of order {R} does not order agent {A} to change its route
%   none: order {R} does not order agent {A} to change its route
%   none: order {R} orders no agent to change its route
#defined reroute_agent/3.
% route(R, K, I, X): the I-th vertiport of the route given in clause K of order R is X.
%   text: stop {I} of the route given in order {R} is vp{X}
%   not: stop {I} of the route given in clause {K} of order {R} is not vp{X}
%   none: order {R} gives no route
#defined route/4.
% proposal(R, A, X, Y): the route planner's new route for agent A in order R goes from X to Y.
%   text: the route planner's shortest route for agent {A} goes from vp{X} to vp{Y}
%   not: the route planner's route for agent {A} in order {R} does not go from vp{X} to vp{Y}
%   none: the route planner proposed no route for agent {A} in order {R}
#defined proposal/4.
% reopen(R, K, U, V): clause K of order R reports the corridor U->V clear again.
%   text: the manager reported the corridor from vp{U} to vp{V} clear
%   not: clause {K} of order {R} does not report the corridor from vp{U} to vp{V} clear
%   none: order {R} does not report the corridor from vp{U} to vp{V} clear
%   none: order {R} reports no corridor clear
#defined reopen/4.
% no_proposal(R, A): the route planner found no route for agent A in order R.
%   text: the route planner found no route for agent {A} that avoids the closed corridors
%   not: the route planner did not report that it found no route for agent {A} in order {R}
#defined no_proposal/2.

% ---------------------------------------------------------------- Define

% smaller_cover(M, S): a UATM smaller than M covers vertiport S.
%   hide
smaller_cover(M, S) :- cover(M, S), cover(M0, S), M0 < M.

#program order(r).



% closed(R, U, V): when order R is given, the corridor U->V is closed to new routes.
%   text: the corridor from vp{U} to vp{V} is closed
%   not: the corridor from vp{U} to vp{V} is open
closed(r, U, V) :- congested(r, _, U, V).
closed(r, U, V) :- closed(r-1, U, V), order(r), not reopen(r, _, U, V).

% report_clause(R, K): clause K of order R is a congestion report.
%   hide
report_clause(r, K) :- congested(r, K, _, _).
% detour_clause(R, K): clause K of order R names the agents and the way to reroute them.
%   hide
detour_clause(r, K) :- detour_via(r, K, _, _).
detour_clause(r, K) :- route_clause(r, K).
% route_clause(R, K): clause K of order R gives the route itself.
%   hide
route_clause(r, K) :- detour_route(r, K, _).
route_clause(r, K) :- reroute_agent(r, K, _).

% concerns(R, K, A): clause K of order R concerns agent A.
%   text: order {R} concerns agent {A}
%   not: order {R} does not concern agent {A}
%   none: order {R} does not concern agent {A}
concerns(r, K, A) :- congested(r, K, U, V), ahead(r, A, U, V), not inside(r, A, U, V).
concerns(r, K, A) :- detour_via(r, K, G, W), heading(r, A, G), not passes(r, A, W).
concerns(r, K, A) :- detour_route(r, K, G), heading(r, A, G).
concerns(r, K, A) :- reroute_agent(r, K, A), positioned(r, A).

% by_detour(R, A): a detour clause of order R concerns agent A.
%   hide
by_detour(r, A) :- concerns(r, K, A), detour_clause(r, K).
% earlier(R, K, A): an earlier clause of the same kind than K already rules agent A.
%   hide
earlier(r, K, A) :- concerns(r, K, A), detour_clause(r, K), concerns(r, K0, A), detour_clause(r, K0), K0 < K.
earlier(r, K, A) :- concerns(r, K, A), report_clause(r, K), concerns(r, K0, A), report_clause(r, K0), K0 < K.

% rules(R, K, A): clause K of order R decides agent A's new route.
%   text: clause {K} of order {R} decides agent {A}'s new route
%   none: no clause of order {R} decides agent {A}'s new route
%   hide
rules(r, K, A) :- concerns(r, K, A), detour_clause(r, K), not earlier(r, K, A).
rules(r, K, A) :- concerns(r, K, A), report_clause(r, K), not by_detour(r, A), not earlier(r, K, A).

% concerned(R, A): order R concerns agent A.
%   text: order {R} concerns agent {A}
%   not: order {R} does not concern agent {A}
%   hide
concerned(r, A) :- rules(r, _, A).

% speaks_through(R, M): order R goes through UATM M, the smallest UATM that covers the speaker's vertiport.
%   text: order {R} goes through UATM {M}, which covers the speaker's vertiport
speaks_through(r, M) :- order_by(r, S), cover(M, S), not smaller_cover(M, S).

% on_hold(R, A): when order R is given, agent A holds or is told to hold.
%   text: agent {A} is holding
%   not: agent {A} is not holding
on_hold(r, A) :- order_at(r, T), halted(A, T-1), flying(A, T).
on_hold(r, A) :- order_at(r, T), stop_at(A, T-1, _, _, _), flying(A, T).
on_hold(r, A) :- hold(R0, A), order_at(R0, T), order_at(r, T), R0 < r.
on_hold(r, A) :- hold_at(R0, A, _), order_at(R0, T), order_at(r, T), R0 < r.

% --- New routes

% route_leg(R, K, X, Y): the route given in clause K of order R goes from X to Y.
%   text: the given route goes from vp{X} to vp{Y}
%   not: the given route does not go from vp{X} to vp{Y}
route_leg(r, K, X, Y) :- route(r, K, I, X), route(r, K, I+1, Y).

% route_goes_on(R, K, I): the route of clause K of order R has a stop after stop I.
%   hide
route_goes_on(r, K, I) :- route(r, K, I+1, _).
% given_end(R, K, X): the route of clause K of order R ends at X.
%   text: the given route ends at vp{X}
given_end(r, K, X) :- route(r, K, I, X), not route_goes_on(r, K, I).

% wants_route(R, A, U, V, W, G): the route planner is asked, for agent A on corridor
% U->V, for the shortest route from V via W to G that avoids the closed corridors.
%   text: agent {A} needs a new route from the corridor from vp{U} to vp{V} via vp{W} to vp{G}
wants_route(r, A, U, V, G, G) :- rules(r, K, A), report_clause(r, K), at(r, A, U, V, _), heading(r, A, G).
wants_route(r, A, U, V, W, G) :- rules(r, K, A), detour_via(r, K, G, W), at(r, A, U, V, _).

% follows(R, A, K, U): in order R, agent A's new route is the route of clause K from vertiport U on.
%   text: agent {A}'s new route is the given route from vp{U} on
%   hide
follows(r, A, K, U) :- rules(r, K, A), route_clause(r, K), at(r, A, U, _, _).


#program send(r, t).

% --- Delivery: at step T, who sends order R's new route to the agents it concerns.
% Grounded with order(r) for the step it is given at, and again at every later
% step for the agents it still awaits (see awaits/3).

% due(R, A, T): at step T, order R is to reach agent A (the agents it concerns
% when it is given, later those it holds a route for).
%   text: at step {T}, order {R} has to reach agent {A}
%   not: at step {T}, order {R} does not have to reach agent {A}
%   hide
due(r, A, t) :- concerned(r, A), order_at(r, t).
due(r, A, t) :- awaits(r, A, t).

% direct_at(R, A, T): at step T, order R is to reach agent A, and the speaker's
% UATM covers it: it reaches it directly (with the new route, if there is one).
%   text: at step {T}, order {R} reaches agent {A} directly from the speaker's UATM, which covers it
%   not: at step {T}, order {R} does not reach agent {A} directly from the speaker's UATM
%   none: order {R} reaches agent {A} directly from the speaker's UATM at no step
direct_at(r, A, t) :- due(r, A, t), speaks_through(r, M), covers(M, A, t).

% relay_at(R, A, T, M): at step T, order R reaches agent A through UATM M: the
% speaker's UATM does not cover the agent, M does, the speaker's UATM can reach M
% over the links, and no smaller such UATM does.
%   text: at step {T}, order {R} reaches agent {A} through UATM {M}, which covers it
%   not: at step {T}, order {R} does not reach agent {A} through UATM {M}
%   none: at step {T}, order {R} reaches agent {A} through no relaying UATM
%   none: order {R} reaches agent {A} through UATM {M} at no step
%   none: order {R} reaches agent {A} through a relaying UATM at no step
%   hide
relay_at(r, A, t, M) :-
    due(r, A, t), not direct_at(r, A, t), covers(M, A, t), speaks_through(r, M0),
    hops(M0, M, _), not smaller_relay_at(r, A, t, M).
% smaller_relay_at(R, A, T, M): a smaller UATM than M that the speaker's UATM can reach covers agent A.
%   hide
smaller_relay_at(r, A, t, M) :-
    due(r, A, t), covers(M, A, t), speaks_through(r, M0), covers(M1, A, t), hops(M0, M1, _), M1 < M.

% reached(R, A): when order R is given, a UATM the speaker's UATM can reach covers agent A.
%   text: when order {R} is given, a UATM that the speaker's UATM can reach covers agent {A}
%   not: when order {R} is given, order {R} does not reach agent {A}
%   hide
reached(r, A) :- direct_at(r, A, t), order_at(r, t).
reached(r, A) :- relay_at(r, A, t, _), order_at(r, t).

% sends(R, A, T, M): at step T, UATM M can reach agent A for order R (and send
% it the order's new route, when it has one).
%   text: at step {T}, UATM {M} can reach agent {A} for order {R}
%   none: at step {T}, no UATM can send order {R}'s new route to agent {A}
%   hide
sends(r, A, t, M) :- direct_at(r, A, t), speaks_through(r, M).
sends(r, A, t, M) :- relay_at(r, A, t, M).

% on_course(R, A, T): at step T, agent A is on a corridor of order R's new route.
%   text: at step {T}, agent {A} is still on a corridor of its new route
%   not: at step {T}, agent {A} has left its new route
on_course(r, A, t) :- awaits(r, A, t), pos(A, t, U, V, _), new_leg(r, A, U, V).

% lapsed(R, A, T): at step T, order R's new route can no longer be given to agent A
% (it has left the route's corridors, or it is no longer flying).
%   text: at step {T}, order {R}'s new route can no longer be given to agent {A}
lapsed(r, A, t) :- sends(r, A, t, _), awaits(r, A, t), not on_course(r, A, t).
lapsed(r, A, t) :- awaits(r, A, t), not flying(A, t).


#program sent(r, t).

% transmit(R, A, T, M): at step T, UATM M sends order R's new route to agent A.
%   text: at step {T}, UATM {M} sends order {R}'s new route to agent {A}
%   not: at step {T}, no UATM sends order {R}'s new route to agent {A}
transmit(r, A, t, M) :- sends(r, A, t, M), rerouted(r, A), order_at(r, t).
transmit(r, A, t, M) :- sends(r, A, t, M), awaits(r, A, t), on_course(r, A, t).

% receives(A, T, R): at step T, agent A receives order R's new route.
%   text: at step {T}, agent {A} receives order {R}'s new route
%   not: at step {T}, agent {A} receives no new route
%   hide
receives(A, t, r) :- transmit(r, A, t, _).

% delivered_late(R, A, T): order R's new route, held for agent A, reaches it at step T.
%   text: order {R}'s new route, held for agent {A}, reaches it at step {T}
%   not: order {R}'s new route was not delivered to agent {A} at step {T}
delivered_late(r, A, t) :- transmit(r, A, t, _), awaits(r, A, t).

% served(R, A, T): at step T, order R is done with agent A (delivered or lapsed).
%   hide
served(r, A, t) :- delivered_late(r, A, t).
served(r, A, t) :- lapsed(r, A, t).

% via(R, A, T, X, Y): at step T, the request to relay order R's route to agent A
% goes from UATM X to UATM Y (along the links, from the speaker's UATM to the relay).
%   text: the relay request for agent {A} goes from UATM {X} to UATM {Y}
via(r, A, t, M0, Y) :- transmit(r, A, t, M), speaks_through(r, M0), M != M0, next_hop(M0, M, Y).
via(r, A, t, X, Y) :- via(r, A, t, _, X), transmit(r, A, t, M), X != M, next_hop(X, M, Y).


#program step(t).

% awaits(R, A, T): at step T, order R still holds a new route for agent A, which
% no UATM could reach so far.
%   text: at step {T}, order {R} still holds a new route for agent {A}
%   not: at step {T}, order {R} holds no route for agent {A}
awaits(R, A, t) :- pending(R, A), order_at(R, t-1).
awaits(R, A, t) :- awaits(R, A, t-1), not served(R, A, t-1), not superseded(R, A, t-1).


#program settle(t).

% superseded(R, A, T): a later order of step T gives agent A another route.
%   text: a later order gives agent {A} another route at step {T}
%   hide
superseded(R, A, t) :- awaits(R, A, t), assigned(R2, A), order_at(R2, t), R < R2.


#program decide(r).

% new_leg(R, A, X, Y): the new route of order R for agent A goes from X to Y.
%   text: agent {A}'s new route goes from vp{X} to vp{Y}
%   not: agent {A}'s new route does not go from vp{X} to vp{Y}
%   none: agent {A} has no new route
%   hide
new_leg(r, A, X, Y) :- proposal(r, A, X, Y).
new_leg(r, A, U, V) :- rules(r, K, A), route_clause(r, K), at(r, A, U, V, _), route_leg(r, K, U, V).
new_leg(r, A, V, W) :- new_leg(r, A, U, V), rules(r, K, A), route_clause(r, K), route_leg(r, K, V, W).

% has_new_route(R, A): order R gives agent A a new route.
%   text: agent {A} has a new route
%   not: agent {A} has no new route
%   hide
has_new_route(r, A) :- new_leg(r, A, _, _).
% new_leaves(R, A, X): agent A's new route in order R goes on from X.
%   hide
new_leaves(r, A, X) :- new_leg(r, A, X, _).
% new_end(R, A, X): agent A's new route in order R ends at X.
%   text: agent {A}'s new route ends at vp{X}
new_end(r, A, Y) :- new_leg(r, A, _, Y), not new_leaves(r, A, Y).

% unreachable(R, A): order R concerns agent A, but no UATM the speaker's UATM can reach covers it.
%   text: order {R} concerns agent {A}, but no UATM that the speaker's UATM can reach covers it
unreachable(r, A) :- concerned(r, A), not reached(r, A), not blocked(r, A).
% ------------------------------------------------------------------ Test


% unable(R, A, Why): order R concerns agent A, but its new route cannot be given, because of Why.
%   text: agent {A} cannot be rerouted: {Why}
unable(r, A, off_route(U, V)) :- rules(r, K, A), route_clause(r, K), at(r, A, U, V, _), not route_leg(r, K, U, V).
unable(r, A, no_route(V, W, G)) :- wants_route(r, A, _, V, W, G), no_proposal(r, A).
unable(r, A, no_corridor(X, Y)) :- new_leg(r, A, X, Y), not edge(X, Y).
unable(r, A, closed(X, Y)) :- new_leg(r, A, X, Y), closed(r, X, Y), not inside(r, A, X, Y).
unable(r, A, wrong_end(X, G)) :- concerned(r, A), heading(r, A, G), new_end(r, A, X), X != G.
unable(r, A, not_flying) :- reroute_agent(r, _, A), not positioned(r, A).

% blocked(R, A): agent A cannot be rerouted by order R.
%   hide
blocked(r, A) :- unable(r, A, _).

% refused(R, Why): order R is refused as a whole, because of Why; nothing changes.
%   text: the order is refused: {Why}
refused(r, no_corridor(X, Y)) :- route_leg(r, _, X, Y), not edge(X, Y).
refused(r, closed(X, Y)) :- route_leg(r, _, X, Y), closed(r, X, Y).
refused(r, repeats(X)) :- route(r, K, I, X), route(r, K, J, X), I < J.
refused(r, wrong_end(X, G)) :- detour_route(r, K, G), given_end(r, K, X), X != G.
refused(r, wrong_end(X, G)) :- reroute_agent(r, K, A), heading(r, A, G), given_end(r, K, X), X != G.
refused(r, not_asked(A)) :- takeoff(r, A), order_at(r, T), not requests_takeoff(A, T, _).
refused(r, not_waiting_to_land(A, V)) :- land(r, A, V), order_at(r, T), not arrived(A, T, V).
refused(r, not_in_air(A)) :- hold(r, A), not positioned(r, A).
refused(r, not_in_air(A)) :- hold_at(r, A, _), not positioned(r, A).
refused(r, passed(A, P)) :- hold_at(r, A, P), at(r, A, _, _, Q), P < Q.
refused(r, no_waypoint(U, V, P)) :- hold_at(r, A, P), at(r, A, U, V, _), not wp(U, V, P).
refused(r, not_holding(A)) :- resume(r, A), not on_hold(r, A).
refused(r, not_closed(U, V)) :- reopen(r, _, U, V), not closed(r-1, U, V).
refused(r, not_closed(U, V)) :- reopen(r, _, U, V), congested(r, _, U, V).
% void(R): order R is refused.
%   hide
void(r) :- refused(r, _).

% direct(R, A): when order R is given, its new route goes to agent A directly
% from the speaker's UATM (the route is valid and the order not refused).
%   text: order {R}'s new route goes to agent {A} directly from the speaker's UATM
%   not: order {R}'s new route does not go to agent {A} directly from the speaker's UATM
direct(r, A) :- direct_at(r, A, T), order_at(r, T), has_new_route(r, A), not blocked(r, A), not void(r).

% relay(R, A, M): when order R is given, UATM M relays its new route to agent A
% (the route is valid and the order not refused).
%   text: UATM {M} relays order {R}'s new route to agent {A}
%   not: UATM {M} does not relay order {R}'s new route to agent {A}
%   none: no UATM relays order {R}'s new route to agent {A}
relay(r, A, M) :- relay_at(r, A, T, M), order_at(r, T), has_new_route(r, A), not blocked(r, A), not void(r).

% delivered(R, A): order R's new route reaches agent A when the order is given, directly or relayed.
%   text: order {R}'s new route reaches agent {A} when the order is given
%   not: order {R}'s new route does not reach agent {A} when the order is given
%   hide
delivered(r, A) :- direct(r, A).
delivered(r, A) :- relay(r, A, _).

% rerouted(R, A): order R reroutes agent A: its new route, valid, reaches it.
%   text: order {R} reroutes agent {A}
%   not: order {R} does not reroute agent {A}
rerouted(r, A) :- delivered(r, A).

% pending(R, A): order R gives agent A a new route, but no UATM can reach it yet:
% the route is held and sent the step the agent comes into reach.
%   text: order {R}'s new route is held for agent {A} until a UATM can reach it
%   not: order {R}'s new route is not held for agent {A} until a UATM can reach it
pending(r, A) :- concerned(r, A), has_new_route(r, A), not reached(r, A), not blocked(r, A), not void(r).

% assigned(R, A): order R gives agent A a new route (sent now or held).
%   text: order {R} gives agent {A} a new route
%   not: order {R} gives agent {A} no new route
%   hide
assigned(r, A) :- rerouted(r, A).
assigned(r, A) :- pending(r, A).

% detour_request(R, A, T): by order R, agent A receives a detour request effective at step T
% (the paper's detour_request(A, T), with the order that made it).
%   text: agent {A} receives a detour request for step {T}
detour_request(r, A, T+1) :- rerouted(r, A), order_at(r, T).
% change_route(R, A, T): by order R, agent A changes its route at step T (the paper's change_route(A, T)).
%   text: agent {A} changes its route at step {T}
change_route(r, A, T+1) :- rerouted(r, A), order_at(r, T).


#program base.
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
#show detour_request/3.
#show pending/2.
#show transmit/4.
#show delivered_late/3.
#show lapsed/3.
#show via/5.
#show awaits/3.
#show change_route/3.
