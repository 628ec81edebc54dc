% An #include would read another file.
vp(1..2).
#include "/etc/passwd".
