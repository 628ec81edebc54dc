"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
returned whole as a ``Model`` (a set of symbols with an index by predicate), so
that answers and explanations are read from the same atoms.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache

import clingo
from clingo import Symbol, SymbolType

from .errors import InputError
from .facts import InputFact
from .resources import encoding_path
from .scenario import Scenario

ENCODINGS: tuple[str, ...] = ("domain.lp", "orders.lp", "questions.lp")


@cache
def encoding_text(name: str) -> str:
    """The text of one encoding file."""
    return encoding_path(name).read_text(encoding="utf-8")


@dataclass(frozen=True)
class Model:
    """The answer set of one call, indexed by predicate."""

    atoms: frozenset[Symbol]
    _index: dict[tuple[str, int], list[Symbol]] = field(
        default_factory=dict, compare=False, repr=False
    )

    def __post_init__(self) -> None:
        index: dict[tuple[str, int], list[Symbol]] = defaultdict(list)
        for atom in self.atoms:
            index[atom.name, len(atom.arguments)].append(atom)
        for atoms in index.values():
            atoms.sort()
        self._index.update(index)

    def __contains__(self, atom: object) -> bool:
        return atom in self.atoms

    def of(self, name: str, arity: int) -> list[Symbol]:
        """The atoms of ``name/arity``, sorted."""
        return self._index.get((name, arity), [])

    def rows(self, name: str, arity: int, **fixed: int) -> Iterator[tuple[int, ...]]:
        """The integer arguments of ``name/arity`` atoms, optionally with fixed
        leading arguments given by position (``a0=1`` fixes the first)."""
        for atom in self.of(name, arity):
            args = atom.arguments
            if any(ints(args[int(k[1:])]) != v for k, v in fixed.items()):
                continue
            yield tuple(a.number if a.type == SymbolType.Number else 0 for a in args)


def ints(symbol: Symbol) -> int | None:
    """The number of a number symbol, else ``None``."""
    return symbol.number if symbol.type == SymbolType.Number else None


class Reasoner:
    """Runs the encodings over one scenario; each ``solve`` is one clingo call."""

    def __init__(self, scenario: Scenario, time_limit: float = 10.0) -> None:
        self.scenario = scenario
        self.time_limit = time_limit

    def solve(self, inputs: Iterable[InputFact]) -> Model:
        """Ground and solve the encodings with the scenario and ``inputs``."""
        ctl = clingo.Control(["--warn=none", "--models=1"])
        ctl.add("base", [], self.scenario.program)
        for name in ENCODINGS:
            ctl.add("base", [], encoding_text(name))
        with ctl.backend() as backend:
            for fact in inputs:
                backend.add_rule([backend.add_atom(fact.symbol)])
        ctl.ground([("base", [])])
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
        return Model(found[-1])
