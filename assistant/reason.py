"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
returned whole as a ``Model`` (a set of symbols with an index by predicate), so
that answers and explanations are read from the same atoms.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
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
    """The answer set of one call.

    The atoms are kept as clingo symbols in a set (cheap); the atoms of one
    predicate are found through the grounder's symbol table when first asked
    for, so that no Python work is spent on predicates nobody reads.
    """

    def __init__(
        self,
        atoms: frozenset[Symbol],
        by_signature: Callable[[str, int], Iterable[Symbol]] | None = None,
    ) -> None:
        self.atoms = atoms
        self._by_signature = by_signature
        self._index: dict[tuple[str, int], list[Symbol]] = {}

    def __contains__(self, atom: object) -> bool:
        return atom in self.atoms

    def of(self, name: str, arity: int) -> list[Symbol]:
        """The atoms of ``name/arity``, in the grounder's (deterministic) order."""
        key = (name, arity)
        found = self._index.get(key)
        if found is None:
            if self._by_signature is None:
                found = [a for a in self.atoms if a.name == name and len(a.arguments) == arity]
            else:
                found = [a for a in self._by_signature(name, arity) if a in self.atoms]
            self._index[key] = found
        return found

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
            r = Number(number)
            self._ground([("order", [r]), ("decide", [r]), ("state", [r])], facts)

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
        """The answer set of everything grounded so far."""
        ctl = self._control()
        found: list[frozenset[Symbol]] = []
        with ctl.solve(
            on_model=lambda m: found.append(frozenset(m.symbols(atoms=True))), async_=True
        ) as handle:
            if not handle.wait(self.time_limit):
                handle.cancel()
                raise InputError(f"Unable: reasoning took longer than {self.time_limit:g} s")
            result = handle.get()
        if not result.satisfiable or not found:
            raise InputError("Unable: the facts of this session contradict each other")

        def by_signature(name: str, arity: int) -> Iterator[Symbol]:
            # The closure keeps ``ctl`` alive as long as the model is.
            for atom in ctl.symbolic_atoms.by_signature(name, arity):
                yield atom.symbol

        return Model(found[-1], by_signature)
