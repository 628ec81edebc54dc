"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
read where it is, as a ``Model`` (``assistant.world.model``), so
that answers and explanations are read from the same atoms.

A long session is grounded in *windows* of steps: gringo instantiates a rule by
scanning the whole domain of each predicate its body reads, and the domains of
the per-step predicates (``pos/5``, ``flies/3``, ...) grow with every step, so
one control would ground each step a little slower than the one before. When
a control has grown to twice what it held when it was opened, the next step
opens a new control seeded with the scenario, the session's facts and every
atom the rules can still read (the last steps and the orders' atoms); the old
controls stay, read-only, for the answers and explanations about the past
(docs/semantics.md, "Windows").

What the encodings are as the grounder is given them, and which rules a ground
call takes: ``assistant.world.encodings``; reading the answer set:
``assistant.world.model``.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import resource
import time
import weakref
from collections.abc import Iterable
from dataclasses import dataclass
from itertools import chain
from typing import Any

import clingo
from clingo import Number, Symbol, SymbolType, ast

from assistant.core.errors import InputError
from assistant.core.limits import MEMORY_SLACK, size_text
from assistant.core.limits import resident_bytes as resident_bytes
from assistant.core.values import natives
from assistant.world.encodings import (
    ANY,
    ENCODINGS,
    STEP_PARTS,
    Encodings,
    Signature,
    _form_parts,
    carry_plan,
    encodings,
)
from assistant.world.facts import InputFact
from assistant.world.model import (
    Model,
    _add_facts,
    _c_add_facts,
    _every_fact,
    _facts_of,
    _symbol_array,
    _with_atoms,
)
from assistant.world.rules import QUERY, load_program
from assistant.world.scenario import Scenario

#: Whether an order's ground calls take only the rules that can hold for it
#: (``Encodings.alive``), and a step's only the rules whose body predicates have
#: atoms (``Reasoner._step_parts``); off, every rule of the order and step parts
#: (the tests compare).
PRUNE = True
#: Whether a control is given a part's statements when it first grounds the part
#: (``Encodings.parts``); off, all of them when it is opened (the tests compare).
LAZY = True
#: Whether a control opened again for the same facts (a rebuild, a new window) is
#: given, as facts, the atoms the opening parts derived in an earlier control,
#: instead of grounding those parts again (``Reasoner._open``); off, every control
#: grounds them (the tests compare).
CARRY = True


@dataclass(frozen=True)
class _Seed:
    """What a window was opened with: the step it opened after (``settle(step)``
    was grounded before it), the session's facts given before it and the atoms
    carried into it, by predicate."""

    step: int
    inputs: list[InputFact]
    carried: dict[tuple[str, int], list[Symbol]]


@dataclass(frozen=True)
class _Opening:
    """The atoms the opening parts derived (``Reasoner._open``) for the facts
    ``key``: ``count`` clingo symbols in a C array (8 bytes an atom; clingo
    keeps every symbol for the life of the process, so they stay valid)."""

    key: tuple[Symbol, ...]
    symbols: Any
    count: int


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


#: The messages an order sends: read from the model after it (``Reasoner.fresh``).
MESSAGE = ("message", 4)


class _Fresh(clingo.Observer):
    """A ground-program observer that keeps the event atoms of the ground calls
    it is switched on for: what one step added, without reading older steps.

    clingo calls it back once for every shown atom of every ground call of the
    control it is registered on, switched on or not, so it is registered on a
    control only when a step is first grounded there (``Reasoner._watch``): an
    order's parts, which show tens of thousands of atoms for a large network,
    are not observed until then (its messages are told apart from those there
    before instead: ``Reasoner.order``/``decide``)."""

    def __init__(self) -> None:
        self.on = False
        self.atoms: list[Symbol] = []

    def output_atom(self, symbol: Symbol, atom: int) -> None:
        if self.on and symbol.name in EVENTS:
            self.atoms.append(symbol)


def _release_memory() -> None:
    """Give the memory freed back to the system where the C library can (glibc)."""
    gc.collect()
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6").malloc_trim(0)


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
    ``rewind`` starts again from the newest window opened before it (``reset``
    from the start, when there is none).

    Time is grounded in windows (see the module's doc): ``window`` is the
    factor by which a control may grow before the next step opens a new one
    (0: one control for the whole session).
    """

    #: The default ``window``: a control twice the size it was opened with is the
    #: last of its window. A new window costs about what the opening parts and
    #: the carried atoms cost to ground; a control grown by as many atoms again
    #: makes each step pay about as much in the grounder's scans.
    WINDOW = 2.0

    def __init__(
        self,
        scenario: Scenario,
        time_limit: float = 10.0,
        memory_limit: int = 2 << 30,
        window: float | None = None,
    ) -> None:
        self.scenario = scenario
        self.time_limit = time_limit
        self.memory_limit = memory_limit
        self.window = self.WINDOW if window is None else window
        #: ``time.monotonic()`` by which the current sentence must be answered.
        self.deadline: float | None = None
        #: The resident memory left after the last sentence refused for memory
        #: (0 before any): see ``_check_limits``.
        self._floor = 0
        #: The session's controls, oldest first: the last one is grounded on.
        self._ctls: list[clingo.Control] = []
        #: The parts whose statements each control was given (``Encodings.parts``).
        self._added: weakref.WeakKeyDictionary[clingo.Control, set[str]] = (
            weakref.WeakKeyDictionary()
        )
        #: The predicates each control was seen to have atoms of (``_step_parts``).
        self._present: weakref.WeakKeyDictionary[clingo.Control, set[Signature]] = (
            weakref.WeakKeyDictionary()
        )
        #: What each control was opened with (``None``: the first, by ``reset``).
        self._seeds: list[_Seed | None] = []
        self._fresh = _Fresh()
        #: Whether ``_fresh`` is registered on the newest control.
        self._watched = False
        #: The messages of the newest control before the order being grounded.
        self._sent: set[Symbol] = set()
        #: The session's facts given to ``reset``, and those given since.
        self._base: list[InputFact] = []
        self._inputs: list[InputFact] = []
        #: Symbolic atoms of the newest control when it was opened.
        self._opened = 0
        #: What the opening parts derived, once a control was opened again for
        #: the same facts (``_open``); how many were opened for ``_opening_key``.
        self._opening: _Opening | None = None
        self._opening_key: tuple[Symbol, ...] = ()
        self._opens = 0
        #: The parts grounded on the newest control since it was opened.
        self._grounded: set[str] = set()
        #: The order grounded last in this control: its number, the predicates of
        #: its facts, and those its rules grounded give (``_alive``, for ``decide``).
        self._order: tuple[int, set[Signature], set[Signature]] | None = None
        self._in_scenario: set[Signature] | None = None
        #: Increases at every ground call: a model is current while it is equal.
        self.version = 0
        #: The step grounded last (``step(t)``), None before ``reset``.
        self.now: int | None = None
        #: The step ``reset`` started at.
        self._start = 0

    @property
    def ready(self) -> bool:
        return bool(self._ctls)

    @property
    def window_start(self) -> int | None:
        """The first step of the newest window (None before ``reset``)."""
        if not self._seeds:
            return None
        seed = self._seeds[-1]
        return self._start if seed is None else seed.step + 1

    @property
    def controls(self) -> tuple[clingo.Control, ...]:
        """The session's controls (its windows of steps), oldest first."""
        return tuple(self._ctls)

    def reset(self, base: Iterable[InputFact], start: int) -> None:
        """Start again from the scenario and the session's facts, at step ``start``."""
        self._fresh = _Fresh()
        self._base = list(base)
        self._inputs = []
        self._grounded = set()
        self._order = None
        ctl = self._open()
        self._ctls = [ctl]
        self._seeds = [None]
        self._watched = False
        self._ground(self._step_parts([("step", [Number(start)])]), ())
        self._opened = len(ctl.symbolic_atoms)
        self.now = self._start = start
        self.solve()  # the scenario and the session's facts are consistent

    def _open(self) -> clingo.Control:
        """A new control with the scenario's own reasoning grounded: ``base`` and
        ``state(0)`` with the facts given to ``reset``, the network's layers.

        Opened again for the same facts (a rebuild after an order not kept, a
        new window), a control is given the atoms the opening parts derived the
        last time they were grounded, as facts, and ``base``'s directives, not
        its rules (``CARRY``): they are facts (the parts are stratified), and no
        rule of a later part is a rule of these, so later ground calls find the
        same atoms. On the paper's network a control then opens in a fifth of
        the time (``benchmarks/opens.py --compare carry``). They are read from the
        second control opened, so that a session that never opens one again does
        not pay the reading."""
        key = tuple(fact.symbol for fact in self._base)
        if key != self._opening_key:
            self._opening_key, self._opening, self._opens = key, None, 0
        self._opens += 1
        opening = self._opening
        if CARRY and opening is not None:
            ctl = clingo.Control(["--warn=none", "--models=1"])
            self._added[ctl] = {"base"}
            with ast.ProgramBuilder(ctl) as builder:
                for statement in self._encodings.directives:
                    builder.add(statement)
            if _c_add_facts(ctl, opening.symbols, opening.count):
                if not LAZY:
                    self._encodings.give(ctl, self._encodings.parts, self._added[ctl])
                self._check_limits()
                return ctl
            self._opening = None  # the binding is not as expected: ground them
        ctl = clingo.Control(["--warn=none", "--models=1"])
        ctl.add("base", [], self.scenario.program)
        if not LAZY:
            with ast.ProgramBuilder(ctl) as builder:
                for statement in self._encodings.statements:
                    builder.add(statement)
            self._added[ctl] = set(self._encodings.parts)
        self._ground([("base", []), ("state", [Number(0)])], self._base, ctl)
        d = 1
        while True:
            self._ground([("hop", [Number(d)])], (), ctl)
            if not any(
                a.symbol.arguments[2] == Number(d)
                for a in ctl.symbolic_atoms.by_signature("hops", 3)
            ):
                break
            self._ground([("near", [Number(d)])], (), ctl)
            d += 1
        self._ground([("lanes", [])], (), ctl)
        if CARRY and self._opens > 1:
            every = _every_fact(ctl)
            array = None if every is None else _symbol_array(every)
            if every is not None and array is not None:
                self._opening = _Opening(key, array, len(every))
        return ctl

    def _next_window(self) -> None:
        """Open a new control for the steps to come, seeded with what the rules
        can still read of the newest one (``carry_plan``); the old control keeps
        the past."""
        if self.now is None:
            raise RuntimeError("the reasoner was not reset")
        plan = carry_plan()
        old = self._control()
        atoms = old.symbolic_atoms
        carried: dict[tuple[str, int], list[Symbol]] = {}
        for name, arity, positive in atoms.signatures:
            sig = (name, arity)
            if not positive or sig in plan.reopened:
                continue
            at = plan.step_args.get(sig)
            if at is not None and sig not in plan.whole and not plan.lag.get(sig):
                continue  # never read at an earlier step
            if not plan.parts.get(sig, frozenset()) & self._grounded:
                # No rule for it was grounded in this window: what it was given.
                newest = self._seeds[-1]
                carried[sig] = newest.carried.get(sig, []) if newest else []
                continue
            symbols = _facts_of(old, name, arity)  # all of them (the parts are stratified)
            if at is not None and sig not in plan.whole:
                keep = self.now + 1 - plan.lag[sig]
                symbols = [
                    symbol
                    for symbol, value in zip(symbols, natives(symbols))
                    if not (
                        isinstance(value, tuple)
                        and isinstance(value[at + 1], int)
                        and value[at + 1] < keep
                    )
                ]
            carried[sig] = symbols
        self._seeded(_Seed(self.now, list(self._inputs), carried))

    def _seeded(self, seed: _Seed) -> None:
        """Open the window ``seed`` starts: the opening parts, the session's
        facts given before it and the atoms carried into it."""
        ctl = self._open()
        self._check_limits()
        given = [fact.symbol for fact in seed.inputs]
        given.extend(chain.from_iterable(seed.carried.values()))
        _add_facts(ctl, given)
        self._ctls.append(ctl)
        self._seeds.append(seed)
        self._watched = False
        self._inputs = list(seed.inputs)
        self._grounded = set()
        self._order = None
        self._opened = len(ctl.symbolic_atoms)
        self.version += 1

    def rewind(self, before: int) -> bool:
        """Take back everything grounded from step ``before`` on (an order not
        kept, a run of time taken back), down to the newest window opened before
        it: the windows after it are dropped, it is opened again from its seed
        and grounded up to its first step, which becomes ``now``; the caller
        gives again the orders from that step on. ``False`` when no window opened
        before ``before`` (then only ``reset`` starts again)."""
        kept = [k for k, seed in enumerate(self._seeds) if seed is not None and seed.step < before]
        if not kept:
            return False
        k = kept[-1]
        seed = self._seeds[k]
        assert seed is not None
        del self._ctls[k:]
        del self._seeds[k:]
        self._fresh.on = False
        self._seeded(seed)
        self.now = seed.step
        self._ground(self._step_parts([("step", [Number(seed.step + 1)])]), ())
        self._advance_sends(seed.step + 1)
        self.now = seed.step + 1
        return True

    @property
    def _encodings(self) -> Encodings:
        return encodings()

    def _alive(
        self, number: int, parts: list[tuple[str, list[Symbol]]], facts: list[InputFact]
    ) -> list[tuple[str, list[Symbol]]]:
        """``parts`` of order ``number``, with the parts of their rules that can
        have an instance for it (``Encodings.alive``): by the predicates of the
        order's facts given in this control, and the heads of its rules grounded
        before (by ``order``, for ``decide``)."""
        if not PRUNE:
            return self._whole(parts)
        given: set[Signature] = set()
        held: set[Signature] = set()
        if self._order is not None and self._order[0] == number:
            _, given, held = self._order
        # Read from each fact's plain tuple: a symbol's arguments are a call into
        # clingo each time they are asked for, and an order's facts are thousands.
        given = given | {
            (a[0], len(a) - 1) for a in (f.atom for f in facts) if len(a) > 1 and a[1] == number
        }
        names = {name for name, _ in parts}
        rules, gives = self._encodings.alive(names, given | self._scenario_given(), held)
        self._order = (number, given, gives)
        args = dict(parts)
        return parts + [(o.part, args[o.of]) for o in rules]

    def _whole(self, parts: list[tuple[str, list[Symbol]]]) -> list[tuple[str, list[Symbol]]]:
        """``parts`` (of one order or several) with the parts of all their rules
        (an order part's rules are parts of their own: ``Encodings``)."""
        rules = self._encodings.order_rules
        return parts + [(o.part, args) for name, args in parts for o in rules if o.of == name]

    def _scenario_given(self) -> set[Signature]:
        """The input predicates an order's facts give that the scenario gives too."""
        if self._in_scenario is None:
            inputs = load_program(ENCODINGS).inputs
            self._in_scenario = {
                sig
                for o in self._encodings.order_rules
                for sig in o.needs
                if sig in inputs and self.scenario.atoms_of(*sig)
            }
        return self._in_scenario

    def order(self, number: int, step: int, facts: Iterable[InputFact]) -> Model:
        """Ground order ``number`` (given at ``step``): whom it concerns, who can be reached."""
        r = Number(number)
        facts = list(facts)
        self._fresh.atoms = []
        if not self._watched:  # the messages there are already, to tell the new ones
            self._sent = set(_facts_of(self._control(), *MESSAGE))
        self._order = None
        parts = self._alive(number, [("order", [r]), ("send", [r, Number(step)])], facts)
        self._observed(parts, facts)
        return self.model()

    def decide(self, number: int, step: int, facts: Iterable[InputFact]) -> Model:
        """Ground the rest of order ``number`` with the planner's ``facts`` and solve;
        ``fresh`` then holds the messages the order sent."""
        r = Number(number)
        facts = list(facts)
        parts: list[tuple[str, list[Symbol]]] = [("decide", [r]), ("sent", [r, Number(step)])]
        if self._order is not None and self._order[0] == number:
            parts = self._alive(number, parts, facts)
        else:  # (its ``order`` was not grounded in this control: every rule)
            parts = self._whole(parts)
        self._observed([*parts, ("state", [r])], facts)
        if self._watched:
            self._fresh.atoms = [a for a in self._fresh.atoms if a.name == MESSAGE[0]]
        else:
            sent, self._sent = self._sent, set()
            self._fresh.atoms = [s for s in _facts_of(self._control(), *MESSAGE) if s not in sent]
        return self.model()

    def _observed(self, parts: list[tuple[str, list[Symbol]]], facts: Iterable[InputFact]) -> None:
        """``_ground``, with the observer switched on where it is registered (the
        event atoms it keeps are then the messages, as they are added)."""
        self._fresh.on = self._watched
        try:
            self._ground(parts, facts)
        finally:
            self._fresh.on = False

    def advance(self, checkpoint: bool = False) -> Model:
        """Ground the move to the next step, and the deliveries it makes possible;
        ``fresh`` then holds the event atoms of the new step. A ``checkpoint``
        opens a new window before the step whatever the size of the control (so
        that the orders of the new step can be taken back without grounding the
        steps before it again: ``Session._reasoner``)."""
        if self.now is None:
            raise RuntimeError("the reasoner was not reset")
        t = self.now + 1
        self._ground(self._step_parts([("settle", [Number(t - 1)])]), ())
        if self.window and (
            checkpoint or len(self._control().symbolic_atoms) >= self.window * self._opened
        ):
            self._next_window()
        self._watch()
        self._fresh.atoms = []
        self._fresh.on = True
        try:
            self._ground(self._step_parts([("step", [Number(t)])]), ())
            self._advance_sends(t)
        finally:
            self._fresh.on = False
        self.now = t
        return self.model()

    def _watch(self) -> None:
        """Register the observer on the newest control, if it is not yet."""
        if not self._watched:
            self._control().register_observer(self._fresh)
            self._watched = True

    @property
    def fresh(self) -> list[Symbol]:
        """The event atoms (``EVENTS``) of the last step ``advance`` grounded, or
        the messages (``message/4``) of the last order (``order`` and ``decide``):
        those its ground calls added."""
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
            self._ground(self._whole(parts), ())

    def query(self, number: int, facts: Iterable[InputFact]) -> Model:
        """Ground question ``number`` and solve: the part ``query(q)`` with the
        part of the question's form, ``query_F(q)`` (encodings/questions.lp),
        and no other form's rules."""
        facts = list(facts)
        q = Number(number)
        parts: list[tuple[str, list[Symbol]]] = [(QUERY, [q])]
        for fact in facts:
            symbol = fact.symbol
            if symbol.match(QUERY, 2) and symbol.arguments[0] == q:
                form = symbol.arguments[1]
                if form.type == SymbolType.Function and f"{QUERY}_{form.name}" in _form_parts():
                    parts.append((f"{QUERY}_{form.name}", [q]))
        self._ground(parts, facts)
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
        # What a refused sentence grounded is dropped (``forget``), but clingo keeps
        # every symbol it made for the life of the process: so after a refusal, a
        # sentence is refused only when it grows the memory further
        # (``MEMORY_SLACK`` over what the refused one left), not for what it left.
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        if peak > self.memory_limit:
            now = resident_bytes()
            if now > self.memory_limit and now > self._floor + MEMORY_SLACK:
                self.forget()
                raise InputError(
                    f"Unable: grounding needs more than {size_text(self.memory_limit)} of memory"
                )

    def forget(self) -> None:
        """Drop every control (and what was grounded on them): the next sentence
        finds the reasoner not ``ready`` and grounds the session again."""
        self._ctls = []
        self._seeds = []
        self._watched = False
        self._fresh = _Fresh()
        self.now = None
        _release_memory()
        self._floor = resident_bytes()

    def _ground(
        self,
        parts: list[tuple[str, list[Symbol]]],
        facts: Iterable[InputFact],
        ctl: clingo.Control | None = None,
    ) -> None:
        """Ground ``parts`` with ``facts`` on the newest control (or on ``ctl``,
        a window being opened, whose facts are the ones given to ``reset``)."""
        self._check_limits()
        facts = list(facts)
        if ctl is None:
            ctl = self._control()
            self._inputs.extend(facts)
            self._grounded.update(name for name, _ in parts)
        if facts:
            with ctl.backend() as backend:
                for fact in facts:
                    backend.add_rule([backend.add_atom(fact.symbol)])
        self._encodings.give(ctl, (name for name, _ in parts), self._added.setdefault(ctl, set()))
        ctl.ground(parts)
        self.version += 1
        self._check_limits()

    def _step_parts(self, parts: list[tuple[str, list[Symbol]]]) -> list[tuple[str, list[Symbol]]]:
        """``parts`` with the parts of the rules of the step parts among them
        (``StepRule``) that can have an instance when they are grounded on the
        newest control (with no facts, as a step is).

        A rule is left out when a predicate of one of its positive body literals
        has no atom in the control and is not the head of a rule kept (the least
        fixpoint). A rule is instantiated only at the ground call of its part,
        from the atoms there are then, so it would have had no instance: the
        ground program is the same. A predicate once seen
        with an atom in a control keeps it (``_present``). In a step of the
        paper's network about half the rules are left out, and each costs the
        grounder 20-40 us a call whether or not it has an instance."""
        steps = {name: args for name, args in parts if name in STEP_PARTS}
        if not steps:
            return parts
        enc = self._encodings
        rules, needs = enc.steps_of(frozenset(steps))
        if not PRUNE or ANY in enc.step_heads:
            return parts + [(r.part, steps[r.of]) for r in rules]
        ctl = self._control()
        seen = self._present.setdefault(ctl, set())
        seen.update(_with_atoms(ctl, needs - seen - enc.step_heads))
        have = seen | enc.step_heads
        kept: set[str] = set()
        left = list(rules)
        while True:
            now = [r for r in left if r.needs <= have]
            if not now:
                break
            kept.update(r.part for r in now)
            have.update(r.gives for r in now)
            left = [r for r in left if r.part not in kept]
        return parts + [(r.part, steps[r.of]) for r in rules if r.part in kept]

    def _control(self) -> clingo.Control:
        if not self._ctls:
            raise RuntimeError("the reasoner was not reset")
        return self._ctls[-1]

    def model(self) -> Model:
        """The answer set of everything grounded so far. The parts are stratified,
        so the grounder has decided every atom (each is a fact) and there is
        nothing left to search: the model is read where the grounder left it."""
        self._control()
        return Model(self._ctls)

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
        return Model(self._ctls)
