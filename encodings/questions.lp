% questions.lp -- the answers to the manager's questions, at the current step.
%
% A question Q is given as query(Q, Form); answer(Q, A) lists the agents that
% answer it. Positions and routes are read from position/5 and current_plan/3.

% ----------------------------------------------------------------- Input
% query(Q, F): question Q asks for the agents of form F: covered(M),
% not_covered(M), covered_heading(M, G) or not_covered_heading(M, G).
%   text: the manager asked question {Q}
#defined query/2.

% ---------------------------------------------------------------- Define

% position(A, U, V, P): now, agent A is at waypoint P of corridor U->V.
%   text: agent {A} is at waypoint {P} of the corridor from vp{U} to vp{V}
%   not: agent {A} has no position now
position(A, U, V, P) :- now(T), loc(A, T, U, V, P).

% flying(A): agent A has a position now.
%   text: agent {A} is flying
%   not: agent {A} is not flying
flying(A) :- position(A, _, _, _).

% current_plan(A, U, V): agent A's plan in force uses corridor U->V.
%   text: agent {A}'s plan uses the corridor from vp{U} to vp{V}
current_plan(A, U, V) :- last(L), plan_in(L, A, U, V).

% heads_to(A, G): agent A is flying and its plan in force ends at G.
%   text: agent {A} is heading to vp{G}
%   not: agent {A} is not heading to vp{G}
heads_to(A, G) :- flying(A), last(L), target(L, A, G).

% covers_now(M, A): UATM M covers agent A now.
%   text: UATM {M} covers agent {A}'s waypoint
%   not: UATM {M} does not cover agent {A}'s waypoint
%   hide
covers_now(M, A) :- now(T), covers(M, A, T).

% answer(Q, A): agent A answers question Q.
%   text: agent {A} answers the question
%   not: agent {A} does not answer the question
answer(Q, A) :- query(Q, covered(M)), covers_now(M, A).
answer(Q, A) :- query(Q, not_covered(M)), flying(A), not covers_now(M, A).
answer(Q, A) :- query(Q, covered_heading(M, G)), heads_to(A, G), covers_now(M, A).
answer(Q, A) :- query(Q, not_covered_heading(M, G)), heads_to(A, G), not covers_now(M, A).

% ---------------------------------------------------------------- Display
#show answer/2.
#show position/4.
#show current_plan/3.
