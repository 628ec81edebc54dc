"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
returned whole as a ``Model`` (a set of symbols with an index by predicate), so
that answers and explanations are read from the same atoms.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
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
        def by_signature(name: str, arity: int) -> Iterator[Symbol]:
            # The closure keeps ``ctl`` alive as long as the model is.
            for atom in ctl.symbolic_atoms.by_signature(name, arity):
                yield atom.symbol

        return Model(found[-1], by_signature)
