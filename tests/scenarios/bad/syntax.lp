% A missing parenthesis.
vp(1..2).
edge(1, 2.
uatm(1).
