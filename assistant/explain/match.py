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

The given atoms of an input predicate are a ``Table`` (``tables``).  A call
without unbound arguments of
a derived predicate is answered by the oracle (the solver's answer set) when
there is one, so that nothing is derived again over the history of a session;
and a derived predicate called again and again with unbound arguments (every
reroute of a large order explained) is read from the answer set once, as a
``Table``, when the evaluator is given a way to read it (``derived``).

A rule is evaluated for a shape of call (which head arguments are unbound) by
a plan, interpreted, then compiled to Python once it is used often (``plans``).
Terms and values, and how they unify: ``unify``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

from assistant.core.values import ANY, Atom, Value, native, text, to_symbol
from assistant.explain.plans import GROUND_READS, Premises, _Plan, plan
from assistant.explain.tables import Table
from assistant.explain.unify import (
    Binding,
    _ready,
    call_pattern,
    compare,
    evaluate,
    unify,
    unify_head,
)
from assistant.world.rules import Body, Cmp, Program, Rule

__all__ = ["ANY", "Atom", "Value", "native", "text", "to_symbol", "Evaluator", "Table"]


class Evaluator:
    """Derives the atoms of a stratified program top-down from its facts, with
    tabling: each call pattern is answered once (recursive calls are iterated
    to a fixpoint)."""

    def __init__(
        self,
        program: Program,
        facts: Callable[[str, int], Iterable[Atom] | Table],
        oracle: Callable[[Atom], bool] | None = None,
        derived: Callable[[str, int], Iterable[Atom]] | None = None,
        read_after: int = 1,
        few: Callable[[str, int], Iterable[Atom] | None] | None = None,
    ) -> None:
        """``facts(name, arity)`` gives the given atoms of an input predicate (or a
        ``Table`` of them); it is asked once per predicate, when an explanation
        first needs it. ``oracle``, when given, says whether a ground atom holds
        (the solver's answer set): a call without unbound arguments is then
        answered by it. ``derived(name, arity)``, when given, gives every atom of
        a derived predicate in that answer set: once a predicate has been called
        with unbound arguments ``read_after`` times, or asked about a ground atom
        ``GROUND_READS`` times as often (``ground_holds``), it is read (a
        ``Table``) and answers every later call, instead of its rules
        (``answers``) and of the oracle.  ``few(name, arity)``, when given, gives
        them when there are only a few (else ``None``): a predicate is then read
        when first asked about (deriving even none of its atoms top-down can take
        many calls: a recursive rule tried again and again)."""
        self.program = program
        self._oracle = oracle
        self._source = facts
        self._tables: dict[tuple[str, int], Table] = {}
        self._derived = derived
        self._read_after = read_after
        self._few = few
        #: The derived predicates read from the answer set, and how often each
        #: of the others has been called with unbound arguments.
        self._answered: dict[tuple[str, int], Table] = {}
        self._asked: dict[tuple[str, int], int] = {}
        self._ground_asked: dict[tuple[str, int], int] = {}
        self._few_asked: set[tuple[str, int]] = set()
        self._given: dict[Atom, set[Atom]] = {}
        self._known: dict[Atom, bool] = {}
        #: The rules for a predicate and shape of call (``plan``).
        self._runs: dict[tuple[str, tuple[bool, ...]], list[_Plan]] = {}
        self._done: dict[Atom, set[Atom]] = {}
        self._partial: dict[Atom, set[Atom]] = {}
        self._stack: list[Atom] = []
        self._depth: dict[Atom, int] = {}
        self._incomplete: set[Atom] = set()
        self._reentered: set[Atom] = set()
        self._compiles = 1 << 30  # unbounded unless told (``allow_compiles``)

    def is_input(self, name: str, arity: int) -> bool:
        return self.program.is_input(name, arity)

    @contextmanager
    def reads_deferred(self, factor: int) -> Iterator[None]:
        """Read derived predicates ``factor`` times later than told, for a while
        (a few searches: reading a predicate of 10,000 agents costs as much as
        dozens of searches)."""
        was = self._read_after
        self._read_after = was * factor
        try:
            yield
        finally:
            self._read_after = was

    def allow_compiles(self, count: int) -> None:
        """Let the next calls compile ``count`` more plans (``_Plan``): the rest
        are evaluated through ``solve`` until allowed again."""
        self._compiles = count

    def may_compile(self) -> bool:
        """Whether a plan may be compiled now (and one fewer may, if so)."""
        if self._compiles <= 0:
            return False
        self._compiles -= 1
        return True

    def trim(self, kept: int) -> None:
        """Forget the answers found so far when there are more than ``kept``
        (between top-level calls only: not while a call is being answered)."""
        if self._stack:
            return
        if len(self._given) + len(self._known) + len(self._done) > kept:
            self._given.clear()
            self._known.clear()
            self._done.clear()

    def table(self, name: str, arity: int) -> Table:
        """The given atoms of an input predicate, as a ``Table`` (read once)."""
        key = (name, arity)
        found = self._tables.get(key)
        if found is None:
            given = self._source(name, arity)
            found = given if isinstance(given, Table) else Table.of_atoms(name, given)
            self._tables[key] = found
        return found

    def facts(self, name: str, arity: int) -> set[Atom]:
        """The given atoms of an input predicate."""
        return self.table(name, arity).atoms()

    def holds(self, atom: Atom) -> bool:
        """Whether ``atom`` (possibly with ``ANY`` arguments) holds."""
        return bool(self.answers(atom))

    def ground_holds(self, atom: Atom) -> bool:
        """Whether a derived atom without ``ANY`` arguments holds: the oracle's
        answer (asked once per atom), else ``holds``."""
        if self._oracle is None:
            return bool(self.answers(atom))
        known = self._known.get(atom)
        if known is None:
            sig = (atom[0], len(atom) - 1)
            read = self._answered.get(sig)
            if read is None and sig not in self._ground_asked:
                read = self._read_few(sig)
            if read is None and self._derived is not None:
                asked = self._ground_asked[sig] = self._ground_asked.get(sig, 0) + 1
                if asked >= self._read_after * GROUND_READS:
                    read = self._answered[sig] = Table.of_atoms(sig[0], self._derived(*sig))
            known = self._oracle(atom) if read is None else read.has(atom)
            self._known[atom] = known
        return known

    def answers(self, pattern: Atom) -> set[Atom]:
        """Every atom that holds and matches ``pattern`` (``ANY`` matches anything).

        A call that meets itself again gets the answers found so far, and every
        call in between is marked incomplete (recomputed when asked again); the
        first call repeats its rules until no answer is added."""
        name, arity = pattern[0], len(pattern) - 1
        if self.program.is_input(name, arity):
            return self._lookup(pattern)
        if self._oracle is not None and ANY not in pattern[1:]:
            return {pattern} if self.ground_holds(pattern) else set()
        done = self._done.get(pattern)
        if done is not None:
            return done
        if self._derived is not None:
            read = self._read(name, arity)
            if read is not None:
                found = self._done[pattern] = read.match(pattern)
                return found
        depth = self._depth.get(pattern)
        if depth is not None:
            self._incomplete.update(self._stack[depth + 1 :])
            self._reentered.add(pattern)
            return self._partial[pattern]
        self._depth[pattern] = len(self._stack)
        self._stack.append(pattern)
        found = self._partial[pattern] = set()
        shape = tuple([a == ANY for a in pattern[1:]])
        runs = self._runs.get((name, shape))
        if runs is None:
            rules = self.program.rules_for(name, arity)
            runs = self._runs[(name, shape)] = [plan(self.program, r, shape) for r in rules]
        while True:
            before = len(found)
            for each in runs:  # as ``solve`` over each rule's body
                each.run(pattern, self, found, None)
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

    def _read(self, name: str, arity: int) -> Table | None:
        """The atoms of a derived predicate in the answer set, once it has been
        called ``read_after`` times with unbound arguments (``None`` before)."""
        sig = (name, arity)
        read = self._answered.get(sig)
        if read is None and sig not in self._asked:
            read = self._read_few(sig)
        if read is None and self._derived is not None:
            asked = self._asked[sig] = self._asked.get(sig, 0) + 1
            if asked >= self._read_after:
                read = self._answered[sig] = Table.of_atoms(name, self._derived(name, arity))
        return read

    def _read_few(self, sig: tuple[str, int]) -> Table | None:
        """The atoms of a derived predicate that has only a few (``few``), read
        when first asked about (once: ``None`` after)."""
        if self._few is None or sig in self._few_asked:
            return None
        self._few_asked.add(sig)
        found = self._few(*sig)
        if found is None:
            return None
        read = self._answered[sig] = Table.of_atoms(sig[0], found)
        return read

    def _lookup(self, pattern: Atom) -> set[Atom]:
        """The given atoms that match ``pattern`` (each pattern looked up once)."""
        found = self._given.get(pattern)
        if found is None:
            table = self.table(pattern[0], len(pattern) - 1)
            if ANY in pattern:
                found = table.match(pattern)
            else:
                found = {pattern} if table.has(pattern) else set()
            self._given[pattern] = found
        return found


class Instance:
    """A ground instance of a rule whose body holds: the atoms of its positive
    body literals and of its negated ones (those with every variable bound)."""

    __slots__ = ("rule", "positive", "negative")

    def __init__(self, rule: Rule, positive: tuple[Atom, ...], negative: tuple[Atom, ...]) -> None:
        self.rule = rule
        self.positive = positive
        self.negative = negative


def instances(rule: Rule, atom: Atom, ev: Evaluator, limit: int = 50) -> list[Instance]:
    """Ground instances of ``rule`` with head ``atom`` whose bodies hold, in a
    fixed order (by their premises), whatever the hashing of this process."""
    if len(atom) != len(rule.head.args) + 1 or atom[0] != rule.head.name:
        return []
    out: list[Premises] = []
    # As ``solve`` over the body, from the head unified with ``atom``.
    plan(ev.program, rule, tuple([a == ANY for a in atom[1:]])).each(atom, ev, out, limit)
    if len(out) > 1:
        out.sort(key=lambda i: [text(p) for p in i[0] + i[1]])
    return [Instance(rule, pos, neg) for pos, neg in out]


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
