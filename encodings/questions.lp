% questions.lp -- the answers to the manager's questions, at the current step.
%
% A question Q is given as query(Q, Form) with asked_after(Q, L) (L orders had
% been given); answer(Q, A) lists the agents that answer it.

% ----------------------------------------------------------------- Input
#program base.
% query(Q, F): question Q asks for the agents of form F: covered(M), not_covered(M),
% covered_heading(M, G), not_covered_heading(M, G); or about one agent: where(A), route(A).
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

#program query(q).

% position(Q, A, U, V, P): for question Q, agent A is now at waypoint P of corridor U->V.
%   text: agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
position(q, A, U, V, P) :- query(q, where(A)), asked_at(q, T), pos(A, T, U, V, P).

% current_plan(Q, A, U, V): for question Q, agent A's plan in force uses corridor U->V.
%   text: agent {A}'s plan uses the corridor from vp{U} to vp{V}
current_plan(q, A, U, V) :- query(q, route(A)), asked_after(q, L), version(L, A, O), leg(O, A, U, V).

% answer(Q, A): agent A answers question Q.
%   text: agent {A} answers the question
%   not: agent {A} does not answer the question
answer(q, A) :- query(q, covered(M)), asked_at(q, T), covers(M, A, T).
answer(q, A) :- query(q, not_covered(M)), asked_at(q, T), flying(A, T), not covers(M, A, T).
answer(q, A) :- query(q, covered_heading(M, G)), asked_after(q, L), asked_at(q, T), flying(A, T), target(L, A, G), covers(M, A, T).
answer(q, A) :- query(q, not_covered_heading(M, G)), asked_after(q, L), asked_at(q, T), flying(A, T), target(L, A, G), not covers(M, A, T).

#program base.
% ---------------------------------------------------------------- Display
#show answer/2.
#show position/5.
#show current_plan/4.
