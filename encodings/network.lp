% network.lp -- which UATMs talk to each other, and the relay paths between them.
%
% Instance: the scenario's uatm/1 and optional uatm_link/2 facts. Links are
% two-way; a scenario with no uatm_link at all links every pair of UATMs.
%
% Program parts, grounded by assistant/world/reason.py: base; then hop(d) and near(d)
% for d = 1, 2, ... until a layer adds no hops(_, _, d); then lanes. Each layer
% only reads the layers before it, so every hop count is a fact.

% ----------------------------------------------------------------- Input
#program base.
% uatm_link(M, N): UATM M and UATM N can talk to each other.
%   text: UATM {M} and UATM {N} are linked
%   not: UATM {M} and UATM {N} are not linked
#defined uatm_link/2.

% ---------------------------------------------------------------- Define

% some_link: the scenario names the links between UATMs.
%   text: the scenario names the links between UATMs
%   not: the scenario names no link between UATMs, so every pair is linked
%   hide
some_link :- uatm_link(_, _).

% link(M, N): UATM M can send a message to UATM N.
%   text: UATM {M} can talk to UATM {N}
%   not: UATM {M} cannot talk to UATM {N} directly
link(M, N) :- uatm_link(M, N), M != N.
link(N, M) :- uatm_link(M, N), M != N.
link(M, N) :- uatm(M), uatm(N), M != N, not some_link.

% hops(M, N, D): UATM N is D links away from UATM M, and no fewer.
%   text: UATM {N} is {D} link(s) away from UATM {M}
%   none: UATM {N} cannot be reached from UATM {M} over the links
%   hide
hops(M, M, 0) :- uatm(M).

% near(M, N, D): UATM N is at most D links away from UATM M.
%   text: UATM {N} is at most {D} link(s) away from UATM {M}
%   hide
near(M, M, 0) :- uatm(M).


#program hop(d).
hops(M, N, d) :- hops(M, X, d-1), link(X, N), not near(M, N, d-1).


#program near(d).
near(M, N, d) :- near(M, N, d-1).
near(M, N, d) :- hops(M, N, d).


#program lanes.

% toward(X, M, Y): Y is a neighbour of UATM X one link closer to UATM M.
%   text: UATM {Y} is one link closer to UATM {M} than UATM {X}
%   hide
toward(X, M, Y) :- hops(X, M, D), link(X, Y), hops(Y, M, D-1), D > 0.

% lower_toward(X, M, Y): a smaller neighbour than Y is as close to M.
%   hide
lower_toward(X, M, Y) :- toward(X, M, Y), toward(X, M, Y0), Y0 < Y.

% next_hop(X, M, Y): a message from UATM X to UATM M goes to Y next
% (the smallest neighbour on a shortest path).
%   text: a message from UATM {X} to UATM {M} goes through UATM {Y} next
next_hop(X, M, Y) :- toward(X, M, Y), not lower_toward(X, M, Y).

#program base.
% ---------------------------------------------------------------- Display
#show link/2.
#show next_hop/3.
