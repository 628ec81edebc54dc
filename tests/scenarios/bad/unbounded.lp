% Grounding never ends: every step has a next one.
vp(1..2).
step(1).
step(T + 1) :- step(T).
