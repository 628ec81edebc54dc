% foo/2 is not in the vocabulary.
vp(1..2).
edge(1, 2).
foo(1, 2).
