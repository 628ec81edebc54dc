% questions.lp -- the answers to the manager's questions, at the current step.
%
% A question Q is given as query(Q, Form) with asked_after(Q, L) (L orders had
% been given); answer(Q, A) lists the agents that answer it.

% ----------------------------------------------------------------- Input
#program base.
% query(Q, F): question Q asks for the agents of form F: covered(M), not_covered(M),
% covered_heading(M, G), not_covered_heading(M, G), holding, waiting_takeoff,
% waiting_landing, in_corridor(U, V), heading(G), at(V); or about one agent:
% where(A), route(A); or the shift questions: covers_vp(V), covers_wp(U, V, P),
% reach(S, A) (S: the speaker's UATM), step, orders, closed, when(A, V); or whether
% a run of time until agent A lands can end: lands(A).
%   text: the manager asked this
#defined query/2.
% asked_after(Q, L): question Q was asked when L orders had been given.
%   text: question {Q} was asked after {L} orders
%   hide
#defined asked_after/2.
% asked_at(Q, T): question Q was asked at step T.
%   text: question {Q} was asked at step {T}
%   hide
#defined asked_at/2.

% ---------------------------------------------------------------- Define

% last_wp(U, V, P): P is the last waypoint of corridor U->V.
%   text: waypoint {P} is the last of the corridor from vp{U} to vp{V}
%   hide
last_wp(U, V, P) :- wp(U, V, P), not wp(U, V, P+1).

#program query(q).
% The rules of each question form F are in a part of their own, query_F(q),
% grounded with query(q) when a question of that form is asked (clingo
% instantiates every rule of a part at each ground call, asked or not). Their
% rules are guarded like this part's: part(query, Q).

#program query_where(q).
% position(Q, A, U, V, P): for question Q, agent A is now at waypoint P of corridor U->V.
%   text: agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
position(q, A, U, V, P) :- query(q, where(A)), asked_at(q, T), pos(A, T, U, V, P).

#program query_route(q).
% current_plan(Q, A, U, V): for question Q, agent A's plan in force uses corridor U->V.
%   text: agent {A}'s plan uses the corridor from vp{U} to vp{V}
current_plan(q, A, U, V) :- query(q, route(A)), asked_after(q, L), version(L, A, O), leg(O, A, U, V).

#program query_covered(q).
% answer(Q, A): agent A answers question Q.
%   text: agent {A} answers the question
%   not: agent {A} does not answer the question
answer(q, A) :- query(q, covered(M)), asked_at(q, T), covers(M, A, T).
#program query_not_covered(q).
answer(q, A) :- query(q, not_covered(M)), asked_at(q, T), flying(A, T), not covers(M, A, T).
#program query_covered_heading(q).
answer(q, A) :- query(q, covered_heading(M, G)), asked_after(q, L), asked_at(q, T), flying(A, T), target(L, A, G), covers(M, A, T).
#program query_not_covered_heading(q).
answer(q, A) :- query(q, not_covered_heading(M, G)), asked_after(q, L), asked_at(q, T), flying(A, T), target(L, A, G), not covers(M, A, T).

#program query_holding(q).
% --- Shift questions: the agents in one state or place (answer/2), and the rest.
% An agent is holding at step T when it held where it was in the move into T;
% waiting for take-off, waiting to land and "at vpV" are the states the answer
% to "Where is agent A?" reads (waiting/3, arrived/3, landed/3).
answer(q, A) :- query(q, holding), asked_at(q, T), halted(A, T-1), flying(A, T).
#program query_waiting_takeoff(q).
answer(q, A) :- query(q, waiting_takeoff), asked_at(q, T), waiting(A, T, _).
#program query_waiting_landing(q).
answer(q, A) :- query(q, waiting_landing), asked_at(q, T), arrived(A, T, _).
#program query_in_corridor(q).
answer(q, A) :- query(q, in_corridor(U, V)), asked_at(q, T), pos(A, T, U, V, _).
#program query_heading(q).
answer(q, A) :- query(q, heading(G)), asked_after(q, L), asked_at(q, T), flying(A, T), target(L, A, G).
#program query_at(q).
answer(q, A) :- query(q, at(V)), asked_at(q, T), waiting(A, T, V).
answer(q, A) :- query(q, at(V)), asked_at(q, T), arrived(A, T, V).
answer(q, A) :- query(q, at(V)), asked_at(q, T), landed(A, T, V).

#program query_covers_vp(q).
% covering(Q, M): for question Q, UATM M covers the vertiport or the waypoint asked about.
%   text: UATM {M} covers the place asked about
%   not: UATM {M} does not cover the place asked about
covering(q, M) :- query(q, covers_vp(V)), cover(M, V).
#program query_covers_wp(q).
covering(q, M) :- query(q, covers_wp(U, V, P)), covered_wp(U, V, M, P).

#program query_reach(q).
% reaches(Q, M): for question Q, UATM M covers the agent asked about and the
% speaker's UATM can reach M over the links.
%   text: UATM {M} can reach the agent asked about for the speaker's UATM
%   not: UATM {M} cannot reach the agent asked about for the speaker's UATM
reaches(q, M) :- query(q, reach(S, A)), asked_at(q, T), covers(M, A, T), hops(S, M, _).

#program query_step(q).
% current_step(Q, T): question Q was asked at step T, the step it is.
%   text: it is step {T}
current_step(q, T) :- query(q, step), asked_at(q, T).

#program query_orders(q).
% standing(Q, R, T): for question Q, order R, given at step T, stands (it is kept).
%   text: order {R}, given at step {T}, stands
standing(q, R, T) :- query(q, orders), asked_after(q, L), order_at(R, T), R <= L.

#program query_closed(q).
% closed_now(Q, U, V): for question Q, the orders in force close corridor U->V.
%   text: the orders in force close the corridor from vp{U} to vp{V}
closed_now(q, U, V) :- query(q, closed), asked_after(q, L), closed(L, U, V).

#program query_when(q).
% --- When will agent A land / reach vpV: a prediction, from the plan in force
% and the agent's speed, if nothing holds it; time does not move.
% togo(Q, A, V, D): for question Q, agent A, flying its plan in force, passes
% vertiport V after D waypoint moves (from the last waypoint of a corridor, one
% move leads into the next corridor, or past the plan's end).
%   text: flying its plan, agent {A} reaches vp{V} after {D} waypoint move(s)
%   not: flying its plan, agent {A} does not reach vp{V} after {D} waypoint move(s)
togo(q, A, V, D) :-
    query(q, when(A, _)), asked_at(q, T), asked_after(q, L), pos(A, T, U, V, P),
    version(L, A, O), leg(O, A, U, V), last_wp(U, V, E), D = E - P + 1.
togo(q, A, W, D) :-
    togo(q, A, V, C), asked_after(q, L), version(L, A, O), leg(O, A, V, W),
    first_wp(V, W, F), last_wp(V, W, E), D = C + E - F + 1.

% eta(Q, A, V, T): for question Q, agent A, flying its plan in force at its
% speed and held by nothing, reaches vertiport V at step T.
%   text: flying its plan at its speed, agent {A} reaches vp{V} at step {T}
%   not: flying its plan at its speed, agent {A} does not reach vp{V} at step {T}
eta(q, A, V, E) :-
    query(q, when(A, V)), asked_at(q, T), togo(q, A, V, D), speed_of(A, S),
    E = T + (D + S - 1) / S.

#program query_lands(q).
% --- Run until agent A lands: whether time alone can bring it down. A run
% stops at the step the agent has landed or waits over its vertiport for the
% landing clearance (run_ends/4, from landed/3 and arrived/3 of movement.lp,
% asked after every step); it cannot start when either holds already, when the
% agent waits on the ground and no order of this step cleared it for take-off,
% or when it is neither flying nor waiting.
% cleared_now(Q, A): for question Q, an order given at this step clears agent A for take-off.
%   text: an order of this step clears agent {A} for take-off
%   not: no order of this step clears agent {A} for take-off
cleared_now(q, A) :- query(q, lands(A)), asked_at(q, T), takeoff(R, A), order_at(R, T).
% no_landing(Q, A, R, V): for question Q, time alone does not bring agent A down,
% for reason R: landed (it has landed at vp V), arrived (it waits over vp V for
% the landing clearance), grounded (it waits at vp V, not cleared for take-off)
% or not_flying (V is 0: it is neither flying nor waiting).
%   text: time alone does not bring agent {A} down ({R}, vp{V})
%   not: nothing keeps time from bringing agent {A} down
% run_ends(Q, A, R, V): for question Q, a run of time until agent A lands ends
% at the step Q was asked at, for reason R: landed (it has landed at vp V) or
% arrived (it waits over vp V for the landing clearance).
%   text: a run until agent {A} lands ends at this step ({R}, vp{V})
%   not: a run until agent {A} lands does not end at this step ({R}, vp{V})
run_ends(q, A, landed, V) :- query(q, lands(A)), asked_at(q, T), landed(A, T, V).
run_ends(q, A, arrived, V) :- query(q, lands(A)), asked_at(q, T), arrived(A, T, V).
no_landing(q, A, R, V) :- run_ends(q, A, R, V).
no_landing(q, A, grounded, V) :-
    query(q, lands(A)), asked_at(q, T), waiting(A, T, V), not cleared_now(q, A).
no_landing(q, A, not_flying, 0) :-
    query(q, lands(A)), asked_at(q, T), not flying(A, T), not waiting(A, T, _),
    not landed(A, T, _), not arrived(A, T, _).

#program base.
% ---------------------------------------------------------------- Display
#show answer/2.
#show position/5.
#show current_plan/4.
#show covering/2.
#show reaches/2.
#show current_step/2.
#show standing/3.
#show closed_now/3.
#show eta/4.
#show no_landing/4.
#show run_ends/4.
