"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
returned whole as a ``Model`` (a set of symbols with an index by predicate), so
that answers and explanations are read from the same atoms.
"""

from __future__ import annotations

import os
import re
import resource
import time
from collections.abc import Iterable, Iterator
from functools import cache

import clingo
from clingo import Number, Symbol, SymbolType

from .errors import InputError
from .facts import InputFact
from .resources import encoding_path
from .rules import PART
from .scenario import Scenario

ENCODINGS: tuple[str, ...] = (
    "domain.lp",
    "network.lp",
    "movement.lp",
    "orders.lp",
    "messages.lp",
    "authority.lp",
    "questions.lp",
)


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


@cache
def parameterized_parts() -> tuple[tuple[str, tuple[str, ...]], ...]:
    """The ``#program name(params).`` parts of the encodings that have parameters."""
    found: dict[str, tuple[str, ...]] = {}
    for name in ENCODINGS:
        for m in re.finditer(r"^#program\s+(\w+)\s*\(([^)]*)\)\s*\.", encoding_text(name), re.M):
            found.setdefault(m.group(1), tuple(p.strip() for p in m.group(2).split(",")))
    return tuple(sorted(found.items()))


#: The predicates of what happens in one step, collected as ``advance`` grounds them.
EVENTS: frozenset[str] = frozenset(
    {
        "pos",
        "departs",
        "enters",
        "arrived",
        "landed",
        "requests_takeoff",
        "requests_landing",
        "delivered_late",
        "lapsed",
        "acks",
        "stale",
        "halted",
        "message",
    }
)


class _Fresh(clingo.Observer):
    """A ground-program observer that keeps the event atoms of the ground calls
    it is switched on for: what one step added, without reading older steps."""

    def __init__(self) -> None:
        self.on = False
        self.atoms: list[Symbol] = []

    def output_atom(self, symbol: Symbol, atom: int) -> None:
        if self.on and symbol.name in EVENTS:
            self.atoms.append(symbol)


def resident_bytes() -> int:
    """The resident set size of this process now (0 where /proc is missing)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def ints(symbol: Symbol) -> int | None:
    """The number of a number symbol, else ``None``."""
    return symbol.number if symbol.type == SymbolType.Number else None


class Reasoner:
    """One clingo control for a whole session, grounded part by part.

    ``base``, ``state(0)``, the UATM network's layers (``hop(d)``, ``near(d)``,
    ``lanes``) and ``step(t0)`` for the first step; then for each order ``r``
    given at step ``t``: ``order(r)`` with ``send(r, t)`` (whom it concerns, who
    can be reached), ``decide(r)``, ``state(r)`` and ``sent(r, t)`` with the
    route planner's proposals (valid routes, reroutes, the plans after it, the
    messages); each step of time: ``settle(t)`` (the state after the step's
    orders), ``step(t + 1)`` (the move) and ``send``/``sent`` for the orders
    that still hold a route for an agent; and ``query(q)`` for each question.
    Each part only reads atoms of parts grounded before it, so the grounder
    evaluates it completely and nothing grounded is ever grounded again. An
    order that is not kept (refused, dropped, undone) leaves parts behind:
    ``reset`` starts again from what is kept.
    """

    def __init__(
        self, scenario: Scenario, time_limit: float = 10.0, memory_limit: int = 2 << 30
    ) -> None:
        self.scenario = scenario
        self.time_limit = time_limit
        self.memory_limit = memory_limit
        #: ``time.monotonic()`` by which the current sentence must be answered.
        self.deadline: float | None = None
        self._ctl: clingo.Control | None = None
        self._fresh = _Fresh()
        #: Increases at every ground call: a model is current while it is equal.
        self.version = 0
        #: The step grounded last (``step(t)``), None before ``reset``.
        self.now: int | None = None

    @property
    def ready(self) -> bool:
        return self._ctl is not None

    def reset(self, base: Iterable[InputFact], start: int) -> None:
        """Start again from the scenario and the session's facts, at step ``start``."""
        ctl = clingo.Control(["--warn=none", "--models=1"])
        self._fresh = _Fresh()
        ctl.register_observer(self._fresh)
        ctl.add("base", [], self.scenario.program)
        for name in ENCODINGS:
            ctl.add("base", [], encoding_text(name))
        for name, params in parameterized_parts():
            # Each part instance grounded says so: the guard the explainer puts
            # on the part's rules (assistant/rules.py).
            ctl.add(name, list(params), f"{PART}({name}, {', '.join(params)}).")
        self._ctl = ctl
        self._ground([("base", []), ("state", [Number(0)])], base)
        d = 1
        while True:
            self._ground([("hop", [Number(d)])], ())
            if not any(
                a.symbol.arguments[2] == Number(d)
                for a in ctl.symbolic_atoms.by_signature("hops", 3)
            ):
                break
            self._ground([("near", [Number(d)])], ())
            d += 1
        self._ground([("lanes", []), ("step", [Number(start)])], ())
        self.now = start
        self.solve()  # the scenario and the session's facts are consistent

    def order(self, number: int, step: int, facts: Iterable[InputFact]) -> Model:
        """Ground order ``number`` (given at ``step``): whom it concerns, who can be reached."""
        r = Number(number)
        self._fresh.atoms = []
        self._fresh.on = True
        try:
            self._ground([("order", [r]), ("send", [r, Number(step)])], facts)
        finally:
            self._fresh.on = False
        return self.model()

    def decide(self, number: int, step: int, facts: Iterable[InputFact]) -> Model:
        """Ground the rest of order ``number`` with the planner's ``facts`` and solve."""
        r = Number(number)
        self._fresh.on = True
        try:
            self._ground([("decide", [r]), ("state", [r]), ("sent", [r, Number(step)])], facts)
        finally:
            self._fresh.on = False
        return self.model()

    def advance(self) -> Model:
        """Ground the move to the next step, and the deliveries it makes possible;
        ``fresh`` then holds the event atoms of the new step."""
        if self.now is None:
            raise RuntimeError("the reasoner was not reset")
        t = self.now + 1
        self._ground([("settle", [Number(t - 1)])], ())
        self._fresh.atoms = []
        self._fresh.on = True
        try:
            self._ground([("step", [Number(t)])], ())
            self._advance_sends(t)
        finally:
            self._fresh.on = False
        self.now = t
        return self.model()

    @property
    def fresh(self) -> list[Symbol]:
        """The event atoms (``EVENTS``) of the last step ``advance`` grounded, or
        of the last order (``order`` and ``decide``)."""
        return list(self._fresh.atoms)

    def _advance_sends(self, t: int) -> None:
        waiting = sorted(
            {
                a.symbol.arguments[0].number
                for a in self._control().symbolic_atoms.by_signature("awaits", 3)
                if a.symbol.arguments[2] == Number(t)
            }
        )
        if waiting:
            parts: list[tuple[str, list[Symbol]]] = []
            for r in waiting:
                parts += [("send", [Number(r), Number(t)]), ("sent", [Number(r), Number(t)])]
            self._ground(parts, ())

    def query(self, number: int, facts: Iterable[InputFact]) -> Model:
        """Ground question ``number`` and solve."""
        self._ground([("query", [Number(number)])], facts)
        return self.model()

    def begin(self) -> None:
        """A new sentence: its reasoning gets ``time_limit`` seconds from now."""
        self.deadline = time.monotonic() + self.time_limit

    def _check_limits(self) -> None:
        """Between ground calls (a call itself cannot be interrupted): stop a
        sentence past its time limit, or when the process holds more memory than
        ``memory_limit``."""
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise InputError(f"Unable: reasoning took longer than {self.time_limit:g} s")
        # The peak so far is cheap to read; only past the limit is the size now read.
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        if peak > self.memory_limit and resident_bytes() > self.memory_limit:
            raise InputError(
                f"Unable: grounding needs more than {self.memory_limit / (1 << 30):g} GB of memory"
            )

    def _ground(self, parts: list[tuple[str, list[Symbol]]], facts: Iterable[InputFact]) -> None:
        self._check_limits()
        ctl = self._control()
        facts = list(facts)
        if facts:
            with ctl.backend() as backend:
                for fact in facts:
                    backend.add_rule([backend.add_atom(fact.symbol)])
        ctl.ground(parts)
        self.version += 1
        self._check_limits()

    def _control(self) -> clingo.Control:
        if self._ctl is None:
            raise RuntimeError("the reasoner was not reset")
        return self._ctl

    def model(self) -> Model:
        """The answer set of everything grounded so far. The parts are stratified,
        so the grounder has decided every atom (each is a fact) and there is
        nothing left to search: the model is read where the grounder left it."""
        return Model(self._control())

    def solve(self) -> Model:
        """The answer set of everything grounded so far, found by the solver
        (within the time limit): for a check that the facts are consistent."""
        ctl = self._control()
        left = self.time_limit
        if self.deadline is not None:
            left = max(0.0, self.deadline - time.monotonic())
        with ctl.solve(async_=True) as handle:
            if not handle.wait(left):
                handle.cancel()
                raise InputError(f"Unable: reasoning took longer than {self.time_limit:g} s")
            result = handle.get()
        if not result.satisfiable:
            raise InputError("Unable: the facts of this session contradict each other")
        return Model(ctl)
