% A rule whose body uses an unknown predicate (vp/2 has the wrong arity).
vp(1..2).
edge(U, V) :- vp(U, V).
