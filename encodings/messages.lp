% messages.lp -- every exchange between managers, UATMs and agents, as an atom.
%
% message(From, To, Content, T): at step T, From sends Content to To. From and
% To are manager(V) (the manager of vertiport V), uatm(M), agent(A), or network
% (every UATM). Each rule sits in the program part where its premises are known:
% the manager's words in order(r), the UATMs' work in decide(r) and sent(r, t),
% the agents' answers and requests in step(t).

% ----------------------------------------------------------------- Define
#program order(r).

% message(From, To, Content, T): at step T, From sends Content to To.
%   text: at step {T}, {From} sends {Content} to {To}
%   not: at step {T}, {From} does not send {Content} to {To}
message(manager(S), uatm(M), report(U, V), T) :-
    congested(r, _, U, V), order_by(r, S), speaks_through(r, M), order_at(r, T).
message(manager(S), uatm(M), clear(U, V), T) :-
    reopen(r, _, U, V), order_by(r, S), speaks_through(r, M), order_at(r, T).
message(manager(S), uatm(M), detour(G, W), T) :-
    detour_via(r, _, G, W), order_by(r, S), speaks_through(r, M), order_at(r, T).
message(manager(S), uatm(M), detour(G), T) :-
    detour_route(r, _, G), order_by(r, S), speaks_through(r, M), order_at(r, T).
message(manager(S), uatm(M), route_for(A), T) :-
    reroute_agent(r, _, A), order_by(r, S), speaks_through(r, M), order_at(r, T).
message(manager(S), agent(A), cleared_takeoff(V), T) :-
    takeoff(r, A), requests_takeoff(A, T, V), order_by(r, S), order_at(r, T).
message(manager(S), agent(A), cleared_landing(V), T) :-
    land(r, A, V), order_by(r, S), order_at(r, T).
message(manager(S), agent(A), hold, T) :- hold(r, A), order_by(r, S), order_at(r, T).
message(manager(S), agent(A), hold_at(P), T) :- hold_at(r, A, P), order_by(r, S), order_at(r, T).
message(manager(S), agent(A), resume, T) :- resume(r, A), order_by(r, S), order_at(r, T).


#program decide(r).

% The speaker's UATM asks the network who covers an agent it cannot reach, and
% tells the manager what the order did.
message(uatm(M), network, who_covers(A), T) :-
    pending(r, A), speaks_through(r, M), order_at(r, T).
message(uatm(M), manager(S), done(r), T) :-
    concerned(r, _), speaks_through(r, M), order_by(r, S), order_at(r, T), not void(r).


#program sent(r, t).

message(uatm(M0), network, who_covers(A), t) :-
    transmit(r, A, t, M), speaks_through(r, M0), M != M0.
message(uatm(X), uatm(Y), relay(r, A), t) :- via(r, A, t, X, Y).
message(uatm(M), agent(A), new_route(r), t) :- transmit(r, A, t, M).
message(uatm(M), manager(S), delivered(r, A), t) :-
    delivered_late(r, A, t), speaks_through(r, M), order_by(r, S).
message(uatm(M), manager(S), lapsed(r, A), t) :-
    lapsed(r, A, t), speaks_through(r, M), order_by(r, S).


#program step(t).

% acks(A, T, R): at step T, agent A acknowledges order R's route (plan updated).
%   text: at step {T}, agent {A} acknowledges order {R}'s route
%   not: at step {T}, agent {A} does not acknowledge order {R}'s route
acks(A, t, R) :- transmit(R, A, t-1, _).

% stale(A, T, R): agent A's acknowledgement at step T names order R's route, but a
% later order has given it another one since.
%   text: agent {A}'s acknowledgement of order {R}'s route at step {T} is stale
stale(A, t, R) :- acks(A, t, R), assigned(R2, A), order_at(R2, T2), T2 < t, R < R2.

message(agent(A), uatm(M), ack(R), t) :- transmit(R, A, t-1, M).
message(uatm(M), uatm(M0), delivered(R, A), t) :-
    transmit(R, A, t-1, M), speaks_through(R, M0), M != M0.
message(agent(A), manager(V), request_takeoff(V), t) :-
    requests_takeoff(A, t, V), not requests_takeoff(A, t-1, V).
message(agent(A), manager(G), request_landing(G), t) :-
    arrived(A, t, G), not arrived(A, t-1, G).

#program base.
% ---------------------------------------------------------------- Display
#show message/4.
#show acks/3.
#show stale/3.
