"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
returned whole as a ``Model`` (a set of symbols with an index by predicate), so
that answers and explanations are read from the same atoms.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from functools import cache

import clingo
from clingo import Number, Symbol, SymbolType

from .errors import InputError
from .facts import InputFact
from .resources import encoding_path
from .scenario import Scenario

ENCODINGS: tuple[str, ...] = ("domain.lp", "orders.lp", "questions.lp")


@cache
def encoding_text(name: str) -> str:
    """The text of one encoding file."""
    return encoding_path(name).read_text(encoding="utf-8")


class Model:
    """The answer set of the session's control, read where it is.

    Every part of the encodings is stratified over the parts grounded before it,
    so the grounder derives the whole answer set as facts: membership is a
    look-up in the grounder's symbol table and the atoms of one predicate are
    read only when asked for. No Python work is spent on predicates nobody reads.
    The view is live: it sees what later ground calls add.
    """

    def __init__(self, ctl: clingo.Control) -> None:
        self._ctl = ctl
        self._index: dict[tuple[str, int], list[Symbol]] = {}
        self._version = -1

    def __contains__(self, atom: object) -> bool:
        if not isinstance(atom, Symbol):
            return False
        found = self._ctl.symbolic_atoms[atom]
        return found is not None and found.is_fact

    @property
    def atoms(self) -> frozenset[Symbol]:
        """Every atom that holds (reads the whole symbol table: for tests and small models)."""
        return frozenset(a.symbol for a in self._ctl.symbolic_atoms if a.is_fact)

    def of(self, name: str, arity: int) -> list[Symbol]:
        """The atoms of ``name/arity``, in the grounder's (deterministic) order."""
        return [a.symbol for a in self._ctl.symbolic_atoms.by_signature(name, arity) if a.is_fact]

    def rows(self, name: str, arity: int) -> Iterator[tuple[int, ...]]:
        """The integer arguments of the ``name/arity`` atoms (0 for a non-number)."""
        for atom in self.of(name, arity):
            yield tuple(a.number if a.type == SymbolType.Number else 0 for a in atom.arguments)


def ints(symbol: Symbol) -> int | None:
    """The number of a number symbol, else ``None``."""
    return symbol.number if symbol.type == SymbolType.Number else None


class Reasoner:
    """One clingo control for a whole session, grounded part by part.

    ``base`` and ``state(0)`` first; then for each order ``r``: ``order(r)`` (whom it
    concerns, who can be reached), ``decide(r)`` with the route planner's
    proposals (valid routes, reroutes, the plans after it) and ``state(r)``; and
    ``query(q)`` for each question. Each part only reads atoms of parts grounded
    before it, so the grounder evaluates it completely and nothing grounded is
    ever grounded again. An order that is not kept (refused, dropped, undone)
    leaves parts behind: ``reset`` starts again from the orders that are kept.
    """

    def __init__(self, scenario: Scenario, time_limit: float = 10.0) -> None:
        self.scenario = scenario
        self.time_limit = time_limit
        self._ctl: clingo.Control | None = None
        #: Increases at every ground call: a model is current while it is equal.
        self.version = 0

    @property
    def ready(self) -> bool:
        return self._ctl is not None

    def reset(
        self, base: Iterable[InputFact], orders: Iterable[tuple[int, Iterable[InputFact]]] = ()
    ) -> None:
        """Start again: the scenario, the session's facts, and the kept orders."""
        ctl = clingo.Control(["--warn=none", "--models=1"])
        ctl.add("base", [], self.scenario.program)
        for name in ENCODINGS:
            ctl.add("base", [], encoding_text(name))
        self._ctl = ctl
        self._ground([("base", []), ("state", [Number(0)])], base)
        for number, facts in orders:
            # Two calls, as when the order was given: grounded together, order(r)
            # and decide(r) would put plan_in(r - 1) and plan_in(r) in one
            # component, and the grounder could not evaluate it completely.
            r = Number(number)
            self._ground([("order", [r])], facts)
            self._ground([("decide", [r]), ("state", [r])], ())

    def order(self, number: int, facts: Iterable[InputFact]) -> Model:
        """Ground order ``number``'s first part and solve."""
        self._ground([("order", [Number(number)])], facts)
        return self.solve()

    def decide(self, number: int, facts: Iterable[InputFact]) -> Model:
        """Ground the rest of order ``number`` with the planner's ``facts`` and solve."""
        r = Number(number)
        self._ground([("decide", [r]), ("state", [r])], facts)
        return self.solve()

    def query(self, number: int, facts: Iterable[InputFact]) -> Model:
        """Ground question ``number`` and solve."""
        self._ground([("query", [Number(number)])], facts)
        return self.solve()

    def _ground(self, parts: list[tuple[str, list[Symbol]]], facts: Iterable[InputFact]) -> None:
        ctl = self._control()
        with ctl.backend() as backend:
            for fact in facts:
                backend.add_rule([backend.add_atom(fact.symbol)])
        ctl.ground(parts)
        self.version += 1

    def _control(self) -> clingo.Control:
        if self._ctl is None:
            raise RuntimeError("the reasoner was not reset")
        return self._ctl

    def solve(self) -> Model:
        """The answer set of everything grounded so far (within the time limit)."""
        ctl = self._control()
        with ctl.solve(async_=True) as handle:
            if not handle.wait(self.time_limit):
                handle.cancel()
                raise InputError(f"Unable: reasoning took longer than {self.time_limit:g} s")
            result = handle.get()
        if not result.satisfiable:
            raise InputError("Unable: the facts of this session contradict each other")
        return Model(ctl)
