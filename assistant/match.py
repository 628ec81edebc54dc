"""Top-down evaluation of the encodings over the given facts, for explanations.

The encodings are stratified, so the answer set clingo computes is also what a
top-down evaluation with tabling derives from the same facts.  Explanations use
that: given an atom, ``instances`` finds the ground instances of a rule whose
head is that atom and whose body holds; given an atom that does not hold,
``failures`` finds, for each way the rule could have derived it, the first body
condition that fails.  Only the atoms an explanation touches are ever derived,
and everything is plain Python values (no clingo symbols on the hot path), so
an explanation costs microseconds per step whatever the size of the scenario.
The tests check, on generated scenarios, that every step agrees with clingo.

Values: an ``int``; a ``str`` for a string; a tuple ``(name, *args)`` for a
function term or an atom (a constant ``c`` is ``("c",)``, a tuple ``(a, b)``
is ``("", a, b)``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

from .rules import Body, Cmp, Const, Fn, Lit, Program, Rule, Term, Var
from .values import ANY, Atom, Value, native, text, to_symbol

Binding = dict[str, Value]

__all__ = ["ANY", "Atom", "Value", "native", "text", "to_symbol", "Evaluator"]


# ------------------------------------------------------------ values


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
    if term.op == "+":
        return left + right
    if term.op == "-":
        return left - right
    if term.op == "*":
        return left * right
    if right == 0:
        return None
    quotient = abs(left) // abs(right) * (1 if (left >= 0) == (right >= 0) else -1)
    return quotient if term.op == "/" else left - right * quotient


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


# ------------------------------------------------------------ evaluation


class Evaluator:
    """Derives the atoms of a stratified program top-down from its facts, with
    tabling: each call pattern is answered once (recursive calls are iterated
    to a fixpoint)."""

    def __init__(
        self,
        program: Program,
        facts: Callable[[str, int], Iterable[Atom]],
        oracle: Callable[[Atom], bool] | None = None,
    ) -> None:
        """``facts(name, arity)`` gives the given atoms of an input predicate; it is
        asked once per predicate, when an explanation first needs it. ``oracle``,
        when given, says whether a ground atom holds (the solver's answer set):
        a call without unbound arguments is then answered by it."""
        self.program = program
        self._oracle = oracle
        self._source = facts
        self._facts: dict[tuple[str, int], set[Atom]] = {}
        self._by_arg: dict[tuple[str, int, int], dict[Value, list[Atom]]] = {}
        self._done: dict[Atom, set[Atom]] = {}
        self._partial: dict[Atom, set[Atom]] = {}
        self._stack: list[Atom] = []
        self._depth: dict[Atom, int] = {}
        self._incomplete: set[Atom] = set()
        self._reentered: set[Atom] = set()

    def is_input(self, name: str, arity: int) -> bool:
        return self.program.is_input(name, arity)

    def facts(self, name: str, arity: int) -> set[Atom]:
        """The given atoms of an input predicate."""
        key = (name, arity)
        found = self._facts.get(key)
        if found is None:
            found = self._facts[key] = set(self._source(name, arity))
        return found

    def holds(self, atom: Atom) -> bool:
        """Whether ``atom`` (possibly with ``ANY`` arguments) holds."""
        return bool(self.answers(atom))

    def answers(self, pattern: Atom) -> set[Atom]:
        """Every atom that holds and matches ``pattern`` (``ANY`` matches anything).

        A call that meets itself again gets the answers found so far, and every
        call in between is marked incomplete (recomputed when asked again); the
        first call repeats its rules until no answer is added."""
        name, arity = pattern[0], len(pattern) - 1
        if self.program.is_input(name, arity):
            return self._lookup(pattern)
        if self._oracle is not None and ANY not in pattern[1:]:
            return {pattern} if self._oracle(pattern) else set()
        done = self._done.get(pattern)
        if done is not None:
            return done
        depth = self._depth.get(pattern)
        if depth is not None:
            self._incomplete.update(self._stack[depth + 1 :])
            self._reentered.add(pattern)
            return self._partial[pattern]
        self._depth[pattern] = len(self._stack)
        self._stack.append(pattern)
        found = self._partial[pattern] = set()
        rules = self.program.rules_for(name, arity)
        while True:
            before = len(found)
            for rule in rules:
                b: Binding = {}
                if not unify_head(rule.head, pattern, b):
                    continue
                for full in solve(list(rule.body), b, self):
                    head = evaluate(rule.head, full)
                    if isinstance(head, tuple) and _fits(pattern, head):
                        found.add(head)
            if len(found) == before or pattern not in self._reentered:
                break
            self._reentered.discard(pattern)
        self._stack.pop()
        del self._depth[pattern]
        del self._partial[pattern]
        self._reentered.discard(pattern)
        if pattern in self._incomplete:
            self._incomplete.discard(pattern)
        else:
            self._done[pattern] = found
        return found

    def _lookup(self, pattern: Atom) -> set[Atom]:
        name, arity = pattern[0], len(pattern) - 1
        facts = self.facts(name, arity)
        if not facts:
            return set()
        bound = [(i, v) for i, v in enumerate(pattern[1:]) if v != ANY]
        if len(bound) == arity:
            return {pattern} if pattern in facts else set()
        if not bound:
            return facts
        best: list[Atom] | None = None
        for pos, value in bound:
            key = (name, arity, pos)
            table = self._by_arg.get(key)
            if table is None:
                table = {}
                for atom in facts:
                    table.setdefault(atom[pos + 1], []).append(atom)
                self._by_arg[key] = table
            rows = table.get(value, [])
            if best is None or len(rows) < len(best):
                best = rows
        return {a for a in best or [] if _fits(pattern, a)}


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
        # also keeps a recursion through negation (plan_in(R) -> rerouted(R)
        # -> ... -> plan_in(R-1)) from descending below the first order.
        return 1 if not {v for v in free if not v.startswith("_")} else -1
    return 50 - len(free)


def solve(body: list[Body], b: Binding, ev: Evaluator) -> Iterator[Binding]:
    """Every extension of ``b`` under which all of ``body`` holds."""
    if not body:
        yield b
        return
    i = max(range(len(body)), key=lambda k: _ready(body[k], b))
    lit = body[i]
    if _ready(lit, b) < 0:
        return
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                yield from solve(rest, b, ev)
            return
        nb = dict(b)
        if (left is None and right is not None and unify(lit.left, right, nb)) or (
            right is None and left is not None and unify(lit.right, left, nb)
        ):
            yield from solve(rest, nb, ev)
        return
    call = call_pattern(lit.atom, b)
    if lit.negated:
        if not ev.holds(call):
            yield from solve(rest, b, ev)
        return
    for atom in list(ev.answers(call)):
        nb = dict(b)
        if unify(lit.atom, atom, nb):
            yield from solve(rest, nb, ev)


def ground(term: Fn, b: Mapping[str, Value]) -> Atom:
    value = evaluate(term, b)
    if not isinstance(value, tuple):
        raise ValueError(f"unbound variable in {term}")
    return value


@dataclass(frozen=True)
class Instance:
    """A ground instance of a rule whose body holds."""

    rule: Rule
    binding: Mapping[str, Value]
    positive: tuple[Atom, ...]
    negative: tuple[Atom, ...]


def instances(rule: Rule, atom: Atom, ev: Evaluator, limit: int = 50) -> list[Instance]:
    """Ground instances of ``rule`` with head ``atom`` whose bodies hold, in a
    fixed order (by their premises), whatever the hashing of this process."""
    b: Binding = {}
    if not unify_head(rule.head, atom, b):
        return []
    found: list[Instance] = []
    for full in solve(list(rule.body), b, ev):
        if evaluate(rule.head, full) != atom:
            continue
        pos = tuple(
            ground(lit.atom, full) for lit in rule.body if isinstance(lit, Lit) and not lit.negated
        )
        neg = tuple(
            ground(lit.atom, full)
            for lit in rule.body
            if isinstance(lit, Lit) and lit.negated and not variables(lit) - full.keys()
        )
        found.append(Instance(rule, dict(full), pos, neg))
        if len(found) >= limit:
            break
    found.sort(key=lambda i: [text(p) for p in i.positive + i.negative])
    return found


@dataclass(frozen=True)
class Failure:
    """Why one way of deriving an atom did not work: the rule, the bindings that
    held so far, and the first body condition that failed under them."""

    rule: Rule
    binding: Mapping[str, Value]
    held: tuple[Atom, ...]
    failed: Body


def failures(rule: Rule, atom: Atom, ev: Evaluator, limit: int = 8) -> list[Failure]:
    """For ``atom`` (which does not hold; it may hold ``ANY``), where each attempt
    of ``rule`` stops."""
    b: Binding = {}
    if not unify_head(rule.head, atom, b):
        return []
    found: list[Failure] = []
    _fail(list(rule.body), b, (), rule, ev, found, limit)
    found.sort(key=lambda f: [text(h) for h in f.held])
    return found


def _fail(
    body: list[Body],
    b: Binding,
    held: tuple[Atom, ...],
    rule: Rule,
    ev: Evaluator,
    out: list[Failure],
    limit: int,
) -> None:
    if len(out) >= limit or not body:
        return
    # Literals in the order written, except that one that cannot be evaluated
    # yet waits for one that binds its variables.
    i = next((k for k, candidate in enumerate(body) if _ready(candidate, b) >= 0), None)
    if i is None:
        out.append(Failure(rule, dict(b), held, body[0]))
        return
    lit = body[i]
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                _fail(rest, b, held, rule, ev, out, limit)
            else:
                out.append(Failure(rule, dict(b), held, lit))
            return
        nb = dict(b)
        ok = (left is None and right is not None and unify(lit.left, right, nb)) or (
            right is None and left is not None and unify(lit.right, left, nb)
        )
        if ok:
            _fail(rest, nb, held, rule, ev, out, limit)
        else:
            out.append(Failure(rule, dict(b), held, lit))
        return
    call = call_pattern(lit.atom, b)
    if lit.negated:
        if ev.holds(call):
            out.append(Failure(rule, dict(b), held, lit))
        else:
            _fail(rest, b, held, rule, ev, out, limit)
        return
    found = sorted(ev.answers(call), key=text)
    if not found:
        out.append(Failure(rule, dict(b), held, lit))
        return
    for atom in found:
        nb = dict(b)
        if unify(lit.atom, atom, nb):
            _fail(rest, nb, (*held, atom), rule, ev, out, limit)
        if len(out) >= limit:
            return
