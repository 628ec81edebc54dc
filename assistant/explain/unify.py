"""The terms of the encodings' rules over plain values: order, arithmetic, unification.

Values: an ``int``; a ``str`` for a string; a tuple ``(name, *args)`` for a
function term or an atom (a constant ``c`` is ``("c",)``, a tuple ``(a, b)``
is ``("", a, b)``).  ``compare`` orders them as clingo does (numbers, then
functions, then strings), ``evaluate`` computes a term under a binding
(clingo's integer arithmetic), ``unify`` binds a term's variables to a value.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from typing import Any

from assistant.core.values import ANY, Atom, Value, arithmetic
from assistant.world.rules import Body, Cmp, Const, Fn, Lit, Term, Var

Binding = dict[str, Value]


def _rank(value: Value) -> tuple[int, Any]:
    """Clingo's order of values: numbers, then functions, then strings."""
    if isinstance(value, int):
        return (1, value)
    if isinstance(value, str):
        return (3, value)
    return (2, (len(value), value[0], tuple(_rank(v) for v in value[1:])))


def compare(op: str, x: Value, y: Value) -> bool:
    if op == "=":
        return x == y
    if op == "!=":
        return x != y
    a, b = _rank(x), _rank(y)
    if op == "<":
        return a < b
    if op == "<=":
        return a <= b
    if op == ">":
        return a > b
    return a >= b


def const(term: Const) -> Value:
    return term.value


def evaluate(term: Term, b: Mapping[str, Value]) -> Value | None:
    """The value of ``term`` under ``b``; ``None`` while a variable is unbound."""
    if isinstance(term, Var):
        return b.get(term.name)
    if isinstance(term, Const):
        return const(term)
    if isinstance(term, Fn):
        args = []
        for a in term.args:
            v = evaluate(a, b)
            if v is None:
                return None
            args.append(v)
        return (term.name, *args)
    left, right = evaluate(term.left, b), evaluate(term.right, b)
    if not isinstance(left, int) or not isinstance(right, int):
        return None
    return arithmetic(term.op, left, right)


@cache
def variables(term: Term | Body) -> frozenset[str]:
    """The names of the variables in a term or literal (terms are immutable: cached)."""
    if isinstance(term, Var):
        return frozenset({term.name})
    if isinstance(term, Const):
        return frozenset()
    if isinstance(term, Fn):
        return frozenset().union(*(variables(a) for a in term.args))
    if isinstance(term, (Lit, Cmp)):
        return term.names
    return variables(term.left) | variables(term.right)


def unify(term: Term, value: Value, b: Binding) -> bool:
    """Extend ``b`` so that ``term`` equals ``value``; ``False`` if it cannot."""
    if isinstance(term, Var):
        bound = b.get(term.name)
        if bound is None:
            b[term.name] = value
            return True
        return bound == value
    if isinstance(term, Const):
        return const(term) == value
    if isinstance(term, Fn):
        if (
            not isinstance(value, tuple)
            or len(value) != len(term.args) + 1
            or value[0] != term.name
        ):
            return False
        return all(unify(t, v, b) for t, v in zip(term.args, value[1:]))
    known = evaluate(term, b)
    if known is not None:
        return known == value
    # Solve ``X + c = v``, ``X - c = v``, ``c + X = v``, ``c - X = v`` for one unbound X.
    if not isinstance(value, int) or term.op not in "+-":
        return False
    left, right = evaluate(term.left, b), evaluate(term.right, b)
    if left is None and isinstance(right, int):
        return unify(term.left, value - right if term.op == "+" else value + right, b)
    if right is None and isinstance(left, int):
        return unify(term.right, value - left if term.op == "+" else left - value, b)
    return False


def unify_head(head: Fn, atom: Atom, b: Binding) -> bool:
    """``unify`` for a rule's head, where an argument ``ANY`` binds nothing."""
    if len(atom) != len(head.args) + 1 or atom[0] != head.name:
        return False
    return all(v == ANY or unify(t, v, b) for t, v in zip(head.args, atom[1:]))


def _fits(pattern: Atom, atom: Atom) -> bool:
    return len(pattern) == len(atom) and all(p in (ANY, a) for p, a in zip(pattern, atom))


def call_pattern(atom: Fn, b: Mapping[str, Value]) -> Atom:
    """The call pattern of a body atom under ``b``: unbound arguments are ``ANY``."""
    args: list[Value] = []
    for a in atom.args:
        v = evaluate(a, b)
        args.append(ANY if v is None else v)
    return (atom.name, *args)


def _ready(lit: Body, b: Mapping[str, Value]) -> int:
    """How eager we are to take ``lit`` next (higher first; -1: not yet)."""
    if isinstance(lit, Cmp):
        unbound = lit.names - b.keys()
        if not unbound:
            return 100
        if lit.op == "=" and (
            (isinstance(lit.left, Var) and not variables(lit.right) - b.keys())
            or (isinstance(lit.right, Var) and not variables(lit.left) - b.keys())
        ):
            return 90
        return -1
    free = lit.names - b.keys()
    if lit.negated:
        # Negated atoms last: the positive ones bind the domain first, which
        # also keeps a recursion through negation (version(R) -> assigned(R)
        # -> ... -> version(R-1)) from descending below the first order.
        return 1 if not {v for v in free if not v.startswith("_")} else -1
    return 50 - len(free)


def ground(term: Fn, b: Mapping[str, Value]) -> Atom:
    value = evaluate(term, b)
    if not isinstance(value, tuple):
        raise ValueError(f"unbound variable in {term}")
    return value
