"""One conversation between a vertiport manager and UATM: its state and its turns.

A ``Session`` holds the scenario, who is speaking, the step, and the orders
given so far (each as the facts made from the manager's words plus the route
planner's proposals).  ``handle`` takes one sentence and returns one ``Reply``;
a sentence that fails changes nothing.
"""

from __future__ import annotations

import re
import weakref
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path
from typing import Any, Generic, TypeVar, overload
from weakref import WeakKeyDictionary

from clingo import Function, Number, Symbol

from assistant.core.errors import InputError
from assistant.core.values import ANY, Atom, Value, atoms_of, to_symbol
from assistant.dialogue.conversation import QUESTIONS, follow_up, help_lines
from assistant.dialogue.reply import (
    ANSWER,
    EXPLANATION,
    ORDER,
    STEP,
    Reply,
    Reroute,
    Unable,
    error_reply,
)
from assistant.dialogue.world import _PLANNER, CommittedOrder, Decision, Told, World, _atoms, _told
from assistant.explain.explainer import Explainer, Explanation, numbered, tree_lines
from assistant.explain.match import Table
from assistant.language import english as en
from assistant.language.clauses import (
    Acknowledge,
    AgentRef,
    AskAgents,
    AskClosed,
    AskCorridor,
    AskCovered,
    AskCovering,
    AskCoveringPlace,
    AskOrders,
    AskReach,
    AskRoute,
    AskStep,
    AskWhen,
    AskWhere,
    ChangeRoute,
    Clause,
    ClearedLanding,
    ClearedTakeoff,
    Confirm,
    DetourRoute,
    DetourVia,
    DirectTo,
    DoIt,
    Expect,
    FollowUp,
    Help,
    Hold,
    Identify,
    NextStep,
    Order,
    ReportClear,
    ReportCongested,
    Resume,
    RunTo,
    RunUntilLands,
    SayAgain,
    ShowMessages,
    Span,
    UatmRef,
    Undo,
    Utterance,
    WhatIfCongested,
    WhatIfRerouted,
    WhyCovered,
    WhyDelivered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from assistant.language.parse import help_for, parse, statement_of
from assistant.world.facts import InputFact, Origin, fn, order_facts, query_form, session_facts
from assistant.world.reason import ENCODINGS, Model, Reasoner
from assistant.world.routes import Network, plan_route
from assistant.world.rules import PART, load_program
from assistant.world.scenario import FactRows, Scenario
from assistant.world.timeline import Message, StepReport, carried_rows, messages, step_report

#: The tables of a scenario's rows (``Scenario.rows_of``), shared by every
#: explainer of every session on the scenario (they never change, and their
#: indexes are built when first used): ``_table``.
_TABLES: WeakKeyDictionary[FactRows, Table] = WeakKeyDictionary()


def _table(rows: FactRows) -> Table:
    """The ``Table`` of a predicate's rows (one per scenario and predicate)."""
    found = _TABLES.get(rows)
    if found is None:
        found = _TABLES[rows] = Table(rows.name, rows.rows, rows.lines, rows.plain)
    return found


#: What the lead sentence of a why or why-not states: ``fact`` (``rerouted``,
#: ``covered``, ``relayed``, ``reached``) and its ``agent``, ``uatm``, ``order``
#: or ``step`` (``Session._explained`` adds ``holds``).
Claim = dict[str, int | str]
#: The facts of the order clauses that can give agents new routes.
_ROUTING = ("congested", "detour_via", "detour_route", "reroute_agent")


def _order_atoms(number: int, model: Model, reroutes: Iterable[Reroute]) -> list[Symbol]:
    """What ``Why?`` after an order explains: its reroutes, the agents it could
    not reroute and why it was refused."""
    atoms = [fn("rerouted", number, r.agent) for r in reroutes]
    atoms += [a for a in model.of("unable", 3) if a.arguments[0].number == number]
    atoms += [a for a in model.of("refused", 2) if a.arguments[0].number == number]
    return atoms


@cache
def _file_name(file: str) -> str:
    """The name of a scenario's file, as sources cite it."""
    return Path(file).name


def _merged(
    parts: Sequence[tuple[Told, dict[Atom, Origin], dict[tuple[str, int], Table] | None]],
) -> tuple[Told, dict[Atom, Origin], dict[tuple[str, int], Table]]:
    """The session's facts by predicate and their origins, from those of its
    parts (its own facts, each order kept, the questions and the sentence not yet
    committed), and the tables of the predicates only one part gives atoms of,
    where that part has them made (``CommittedOrder.tables``)."""
    told: Told = {}
    origins: dict[Atom, Origin] = {}
    tables: dict[tuple[str, int], Table] = {}
    for part_told, part_origins, part_tables in parts:
        for sig, atoms in part_told.items():
            if sig in told:
                told[sig] = told[sig] + atoms
                tables.pop(sig, None)
            else:
                told[sig] = atoms
                if part_tables is not None:
                    tables[sig] = part_tables[sig]
        origins.update(part_origins)
    return told, origins, tables


def _given_facts(
    scenario: Scenario,
    model: Model,
    told: Told,
    tables: dict[tuple[str, int], Table] | None = None,
) -> Callable[[str, int], Iterable[Atom] | Table]:
    """The given atoms of each input predicate of the encodings, for a session's
    explainer, equal to those of its controls (``tests/test_explain.py`` checks
    it): a predicate of the scenario's vocabulary is the scenario's
    (``Scenario.rows_of``: plain values, read when loading, from its fact lines
    or its model); ``part`` (the program parts grounded, the reasoner's) is read
    from the controls; any other from the session's facts (``told``: the atoms of
    the orders kept, the questions asked and the sentence not yet committed, all
    in the controls, by predicate)."""

    def facts(name: str, arity: int) -> Iterable[Atom] | Table:
        rows = scenario.rows_of(name, arity)
        if rows is not None:
            return _table(rows)
        if name != PART:
            table = tables.get((name, arity)) if tables else None
            return table if table is not None else told.get((name, arity), [])
        return atoms_of(model.of(name, arity))

    return facts


ORDER_CLAUSES = (
    ReportCongested,
    DetourVia,
    DetourRoute,
    ChangeRoute,
    ReportClear,
    ClearedTakeoff,
    ClearedLanding,
    Hold,
    Resume,
)
#: An explainer reads a derived predicate from the answer set when it has been
#: asked about it with unbound arguments this many times (``match.Evaluator``),
#: at once when the answer set has at most ``SMALL_MODEL`` atoms.
READ_AFTER = 64
SMALL_MODEL = 20_000
#: ... and one with at most ``FEW`` atoms when first asked about: 0, one with
#: none (no agent moving yet, no detour clause), which a derivation top-down can
#: take many rule calls to find out; reading a few atoms of every predicate
#: asked about costs about as much as it saves.
FEW = 0
#: A replay of at least this many steps of its window opens a new window before
#: the step it ends at (``_replay_step``): a window costs about what grounding the
#: opening parts and a few steps costs, so a replay shorter than that is left as it is.
CHECKPOINT_STEPS = 4
#: Orders that give agents new routes.
ROUTE_CLAUSES = (ReportCongested, DetourVia, DetourRoute, ChangeRoute)
#: Orders addressed to one agent.
AGENT_CLAUSES = (ChangeRoute, ClearedTakeoff, ClearedLanding, Hold, Resume)
#: Orders about a corridor, addressed to the speaker's UATM.
CORRIDOR_CLAUSES = (ReportCongested, ReportClear)
TIME_CLAUSES = (NextStep, RunTo, RunUntilLands)
#: The most steps one sentence may advance time by.
STEP_LIMIT = 200
#: The shift questions (``Session._ask_shift``), each a ``query/2`` of encodings/questions.lp.
SHIFT_CLAUSES = (AskAgents, AskCoveringPlace, AskReach, AskStep, AskWhen, AskOrders, AskClosed)
#: A shift question.
Shift = AskAgents | AskCoveringPlace | AskReach | AskStep | AskWhen | AskOrders | AskClosed
#: How an ``AskAgents`` question says its state or place.
_AGENT_STATES = {
    "holding": "holding",
    "waiting_takeoff": "waiting for take-off",
    "waiting_landing": "waiting to land",
    "in_corridor": "in the corridor from vp{} to vp{}",
    "heading": "heading to vp{}",
    "at": "at vp{}",
}
WHY_CLAUSES = (WhyRerouted, WhyCovered, WhyRelayed, WhyReached, WhyDelivered, WhyLast)
_NO_CLOSURE = "No order has been given, so no corridor is closed: there is nothing to explain."
#: Clauses that act: said as a question (``Utterance.asked``), they are answered instead.
ACTING_CLAUSES = (*ORDER_CLAUSES, *TIME_CLAUSES, DirectTo, Identify, Undo, Confirm, DoIt)


#: What ``Why?`` says of a reply: a function of the session that makes its
#: explanation (the lead line and the steps; it may raise ``InputError`` to say
#: in one line that there is nothing to explain), or that line itself. (The
#: function is given the session rather than holding it: no cycle keeps a
#: session and its controls alive.)
WhyOf = Callable[["Session"], tuple[str, Explanation]] | str


def _answers_readback(utterance: Utterance | None) -> bool:
    """Whether a sentence said while a readback waits deals with that readback:
    ``correct`` / ``negative`` (and ``undo``: take back what was just said),
    ``say again`` and ``Why?`` (about it). Any other sentence, or one not
    understood, means the readback was not confirmed."""
    if utterance is None or len(utterance.clauses) != 1:
        return False
    return isinstance(utterance.clauses[0], (Confirm, SayAgain, Undo, WhyLast, Acknowledge))


def _confirms(sentence: str) -> bool:
    """Whether ``sentence`` is ``correct`` (or another word that confirms a readback)."""
    try:
        clauses = parse(sentence).clauses if sentence else ()
    except InputError:
        return False
    return len(clauses) == 1 and isinstance(clauses[0], Confirm) and clauses[0].yes


def _after(note: str | None, reply: Reply) -> Reply:
    """``reply`` with ``note`` (an order not given) said first, on a line of its own."""
    if note is None:
        return reply
    return replace(reply, text=f"{note}\n{reply.text}", extra={**reply.extra, "not_given": note})


def _nothing_to_explain(reply: Reply) -> str:
    """What ``Why?`` says of a reply that no reasoning made: one line."""
    if reply.kind == EXPLANATION:
        return "The last reply was an explanation: each of its steps says what it follows from."
    lead = reply.text.splitlines()[0] if reply.text else ""
    return f'The last reply ("{lead}") comes from no reasoning: there is nothing to explain.'


def _step_atoms(report: StepReport, fresh: Sequence[Symbol]) -> list[Symbol]:
    """What ``Why?`` explains of a step: the atoms of the events its report
    tells, or, when it tells none, the agents' positions."""
    told = {(e.kind, e.agent) for e in report.events}
    late = ("delivered_late", "lapsed")  # (order, agent, step); the others (agent, step, ...)
    events = []
    for atom in fresh:
        args = atom.arguments
        if atom.name not in {kind for kind, _ in told} or len(args) < 3:
            continue
        agent, step = (args[1], args[2]) if atom.name in late else (args[0], args[1])
        if (atom.name, agent.number) in told and step == Number(report.step):
            events.append(atom)
    if events:
        return sorted(events)
    return sorted(a for a in fresh if a.name == "pos" and a.arguments[1] == Number(report.step))


def _why_messages(t: int) -> WhyOf:
    """``Why?`` of ``Show the messages of step T.``: why each was sent."""

    def why(session: Session) -> tuple[str, Explanation]:
        sent = [m for m in session.state_model().of("message", 4) if m.arguments[3] == Number(t)]
        if not sent:
            raise InputError(f"No messages were sent at step {t}, so there is nothing to explain.")
        return f"Messages of step {t}:", session.explainer().why(*sorted(sent))

    return why


def _why_fact(lead: str, atoms: Sequence[Symbol], holds: bool, instead: str) -> WhyOf:
    """``Why?`` of an answer about one fact (a corridor, an agent's coverage):
    the atoms it read, explained as holding or not; with none, ``instead``."""
    if not atoms:
        return instead
    found = tuple(atoms)

    def why(session: Session) -> tuple[str, Explanation]:
        ex = session.explainer()
        return lead, ex.why(*found) if holds else ex.why_not(*found)

    return why


#: What a question's answer is, in its answer set (the question's number):
#: the atoms, and whether they hold (else: what does not hold).
Answered = Callable[[Model, int, int], tuple[list[Atom], bool]]


def _why_asked(form: Symbol, origin: Origin, lead: str, answered: Answered) -> WhyOf:
    """``Why?`` of an answer: the question asked again (so that its facts are in
    the control as it stands) and its answer explained; ``lead``: the answer,
    the line before the steps."""

    def why(session: Session) -> tuple[str, Explanation]:
        q, model = session._query(form, origin)
        atoms, holds = answered(model, q, session.now)
        ex = session.explainer()
        return lead, ex.why(*atoms) if holds else ex.why_not(*atoms)

    return why


_NO_ANSWER = "No agent answered that question, so there is nothing to explain."


def _answers(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
    """The agents a coverage question found (none: nothing to explain)."""
    atoms: list[Atom] = [("answer", *r) for r in model.rows("answer", 2) if r[0] == q]
    if not atoms:
        raise InputError(_NO_ANSWER)
    return atoms, True


def _position(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
    """Where the agent of a ``where`` question is: in the air, on the ground,
    or why it is not flying (the reply says it is not)."""
    rows = [r for r in model.rows("position", 5) if r[0] == q]
    if rows:
        return [("position", *rows[0])], True
    agent = next(
        (
            f.arguments[1].arguments[0].number
            for f in model.of("query", 2)
            if f.arguments[0] == Number(q)
        ),
        0,
    )
    for name in ("waiting", "arrived", "landed"):
        for row in model.rows(name, 3):
            if row[0] == agent and row[1] == now:
                return [(name, *row)], True
    return [("flying", agent, now)], False  # "Agent A is not flying"


def _plan(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
    """The legs of the route a ``route`` question found, or why it found none."""
    rows = sorted(r for r in model.rows("current_plan", 4) if r[0] == q)
    if rows:
        return [("current_plan", *r) for r in rows], True
    agent = next(
        (
            f.arguments[1].arguments[0].number
            for f in model.of("query", 2)
            if f.arguments[0] == Number(q)
        ),
        0,
    )
    return [("current_plan", q, agent, ANY, ANY)], False


def _shown(name: str, all_of: Sequence[int], none: str = "") -> Answered:
    """What ``Why?`` explains of a shift question that reads ``name(Q, ...)``:
    its atoms; with none, why ``name(Q, M)`` fails for each of ``all_of`` (or,
    when that is empty, ``none``: one line)."""

    def answered(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
        arity = {"covering": 2, "current_step": 2, "standing": 3, "closed_now": 3, "eta": 4}[name]
        atoms: list[Atom] = [(name, *r) for r in model.rows(name, arity) if r[0] == q]
        if atoms:
            return sorted(atoms), True
        if not all_of:
            raise InputError(none or "There is nothing to explain.")
        return [(name, q, m) for m in all_of], False

    return answered


def _reached(through: int) -> Answered:
    """What ``Why?`` explains of ``Which UATMs can reach agent A?``: each
    ``reaches/2`` atom and the ``next_hop/3`` steps of its path (with none: one
    line)."""

    def answered(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
        ids = sorted(r[1] for r in model.rows("reaches", 2) if r[0] == q)
        if not ids:
            # (A why-not per UATM would need the question in its words: its
            # templates do not name it.)
            raise InputError("No UATM can reach the agent, so there is nothing to explain.")
        atoms: list[Atom] = [("reaches", q, m) for m in ids]
        for m in ids:
            path = _relay_path(model, through, m)
            atoms += [("next_hop", x, m, y) for x, y in zip(path, path[1:])]
        return atoms, True

    return answered


def _relay_path(model: Model, frm: int, to: int) -> tuple[int, ...]:
    """The UATMs a message from ``frm`` to ``to`` passes (``next_hop/3``), both ends included."""
    nxt = {x: y for (x, m, y) in model.rows("next_hop", 3) if m == to}
    path = [frm]
    while path[-1] != to and path[-1] in nxt and len(path) <= len(nxt) + 1:
        path.append(nxt[path[-1]])
    return tuple(path)


T = TypeVar("T")


class _Shared(Generic[T]):
    """An attribute of a ``Session`` that is its world's (``World``): the
    conversations on one world read and write the same value."""

    def __init__(self, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, session: None, owner: type) -> _Shared[T]: ...
    @overload
    def __get__(self, session: Session, owner: type) -> T: ...
    def __get__(self, session: Session | None, owner: type) -> T | _Shared[T]:
        if session is None:
            return self
        value: T = getattr(session.world_, self.name)
        return value

    def __set__(self, session: Session, value: T) -> None:
        setattr(session.world_, self.name, value)


@dataclass
class Session:
    """The state of one conversation."""

    scenario: Scenario
    speaker: int | None = None
    time_limit: float = 10.0
    memory_limit: int = 2 << 30
    #: The network this conversation is about, shared with other conversations
    #: (``Session.on``); a world of its own when none is given.
    world: World | None = None
    #: The speaker was given to the conversation (a manager signed in), so no
    #: sentence can change it (``This is the manager of vp4.`` is refused).
    identified: bool = False
    last_reply: Reply | None = None
    _last_question: Utterance | None = None
    pending: tuple[CommittedOrder, Reply] | None = None
    #: ``World.version`` when the order in ``pending`` was read back.
    _pending_version: int = 0
    #: Called after every sentence, before its reply is shown: (session, reply,
    #: the utterance, or None when it was not understood). The journal is one.
    observers: list[Callable[[Session, Reply, Utterance | None], None]] = field(
        default_factory=list
    )
    _confirming: bool = False
    _addressed: int | None = None
    #: The reply that reads back the order waiting in ``pending`` (what ``Say
    #: again`` repeats while it waits) and what ``Why?`` says of it.
    _readback: tuple[Reply, WhyOf] | None = None
    #: What ``Why?`` says of the last reply (``WhyOf``), set for every reply but
    #: ``Say again``'s; ``_why_next`` is what the sentence being handled set.
    _last_why: WhyOf | None = None
    _said_why: WhyOf | None = None
    _not_given_text: str = ""
    _why_next: WhyOf | None = None
    #: The order the last what-if reasoned about, as a statement: what ``Do it.`` gives.
    _what_if: str | None = None
    #: A run of time to stop after this step, for this reason (``interrupt`` or
    #: ``limit``, and the words): a journaled run that stopped, replayed as it
    #: stopped (``assistant.audit.journal.rebuild``). Used by the next run, then cleared.
    stop_after: tuple[int, str, str] | None = None

    # What the conversations on one world share: read and written on the world.
    turn = _Shared[int]("turn")
    orders = _Shared[list[CommittedOrder]]("orders")
    now = _Shared[int]("now")
    start = _Shared[int]("start")
    reasoner = _Shared[Reasoner]("reasoner")
    network = _Shared[Network]("network")
    last_model = _Shared["Model | None"]("last_model")
    _state = _Shared["tuple[int, Model] | None"]("state")
    _queries = _Shared[int]("queries")
    _query_facts = _Shared[list[InputFact]]("query_facts")
    _probes = _Shared[list[InputFact]]("probes")
    _dirty = _Shared[bool]("dirty")
    _explainer = _Shared["tuple[int, Explainer] | None"]("explainer")
    _carry = _Shared["tuple[int, dict[str, set[tuple[int, ...]]]] | None"]("carry")

    @classmethod
    def on(cls, world: World, speaker: int, **options: Any) -> Session:
        """A new conversation on ``world``, of the manager of vertiport ``speaker``:
        an identity given to it, which no sentence can change."""
        return cls(world.scenario, speaker=speaker, world=world, identified=True, **options)

    @property
    def world_(self) -> World:
        """The world (``world``, never None once the session is made)."""
        assert self.world is not None
        return self.world

    def __post_init__(self) -> None:
        if self.world is None:
            self.world = World(self.scenario, self.time_limit, self.memory_limit)
        elif self.world.scenario is not self.scenario:
            raise ValueError("a conversation is about its world's scenario")
        if self.speaker is not None and self.speaker not in self.scenario.vertiports:
            raise InputError(
                f"there is no vertiport {self.speaker} in this scenario",
                suggestion=f"--as vp{min(self.scenario.vertiports, default=1)}",
            )

    # ------------------------------------------------------------------ turns

    def handle(self, text: str, confirm: bool = False) -> Reply:
        """One sentence in, one reply out; on error the state is unchanged (but
        for a readback waiting, which an error does not confirm either).

        With ``confirm``, an order is only read back (with its addressee's
        callsign) and waits for ``correct`` / ``affirm`` / ``yes`` / ``wilco``
        (``commit``) or ``negative`` / ``cancel`` / ``undo`` (``drop``);
        otherwise it is committed at once and the readback is part of the reply.
        While a readback waits, ``Say again`` repeats it and ``Why?`` explains
        it; any other sentence means it was not confirmed: the order is not
        given, the reply says so first, and the sentence is then handled as it
        would be without the readback (a sentence not understood, too).
        """
        with self.world_.lock:
            return self._handle(text, confirm)

    def _handle(self, text: str, confirm: bool) -> Reply:
        """``handle``, with the world's lock held."""
        utterance: Utterance | None = None
        not_given: str | None = self._take_turn()
        self._why_next = None
        # What a refused sentence may have touched before it was refused: put back.
        asked, last_question = len(self._query_facts), self._last_question
        try:
            try:
                utterance = self._parse(text)
            finally:
                if self.pending is not None and not _answers_readback(utterance):
                    not_given = self._give_up(utterance is not None and utterance.correction)
            self._check_names(utterance)
            utterance = self._resolve(utterance)
            self._confirming = confirm
            self.reasoner.begin()
            reply = self._dispatch(utterance)
        except InputError as error:
            del self._query_facts[asked:]
            self._last_question = last_question
            if not_given is not None and _confirms(error.suggestion):
                # Not "correct" now: the order is not waiting any more; say it again.
                error = replace(error, suggestion=self._not_given_text)
            reply = _after(not_given, error_reply(text, error))
            self._last_why = (
                f"The last reply was an error, which gives its whole reason: {error.one_line()}"
            )
            for observe in self.observers:
                observe(self, reply, None)
            return reply
        except KeyboardInterrupt:
            if self.pending is None:  # what was grounded of the sentence is taken back
                self._dirty = True
            raise
        finally:
            self._confirming = False
            self.reasoner.deadline = None
        first = utterance.clauses[0]
        self._last_question = self._next_question(utterance)
        if isinstance(first, SayAgain):
            self._last_why = self._why_next  # what the reply said again was
        else:
            self.last_reply = reply  # (what ``Say again`` repeats: not the note)
            self._last_why = self._why_next or _nothing_to_explain(reply)
            self._said_why = self._last_why
        reply = _after(not_given, reply)
        for observe in self.observers:
            observe(self, reply, utterance)
        return reply

    def _take_turn(self) -> str | None:
        """This conversation speaks next on its world (``World.take_turn``). A
        readback waiting here that another conversation made stale (an order
        given or undone, a step, since it was read back) is given up, and said
        so; one whose grounding another's sentence dropped is grounded again."""
        world = self.world_
        held = world.take_turn(self)
        if self.pending is None:
            return None
        order = self.pending[0]
        if self._pending_version != world.version:
            self.pending = self._readback = None
            self._dirty = True
            world.holder = None
            return (
                f"Order not given: {order.text!r} was read back before the network changed "
                "(an order given or undone, or a step, in another conversation): say it again."
            )
        if not held:
            reasoner = self._reasoner()
            reasoner.order(order.number, order.at, order.facts)
            reasoner.decide(order.number, order.at, ())
            world.holder = self
        return None

    def _next_question(self, utterance: Utterance) -> Utterance | None:
        """The question ``And agent 4?`` asks again after ``utterance`` was
        answered: that question itself, the one a follow-up stood for, the last
        one still after ``Why?``, ``Help``, ``Say again``, ``Roger`` or a
        readback answer, and none after anything else (an order, time, a
        statement): a follow-up never reaches back past them to an older question."""
        clauses = utterance.clauses
        first = clauses[0]
        if isinstance(first, (FollowUp, WhyLast, Help, SayAgain, Acknowledge, Confirm)):
            return self._last_question  # (a follow-up's: the question it stood for)
        if utterance.addressee is None and len(clauses) == 1 and isinstance(first, QUESTIONS):
            return utterance
        return None

    def _give_up(self, corrected: bool = False) -> str:
        """The order read back was not confirmed: it is dropped, and said so
        (``corrected``: replaced by the order said after ``correction,``)."""
        assert self.pending is not None
        order = self._not_given_text = self.pending[0].text
        self.drop()
        self._why_next = None  # the sentence handled next says what it explains
        if corrected:
            return f"Order not given: {order!r} was read back and is replaced by the correction."
        return f"Order not given: {order!r} was read back and not confirmed."

    def _parse(self, text: str) -> Utterance:
        """``parse``, whose suggestion the session would take as it is: one that
        names what the scenario has and that the conversation allows now
        (``correct`` only while an order waits for its readback, ``Undo`` only
        after an order); else ``Help`` for the topic of ``text``."""
        try:
            return parse(text)
        except InputError as error:
            suggestion = error.suggestion
            if suggestion and not suggestion.startswith("Help") and not self._takes(suggestion):
                error.suggestion = help_for(f"{text} {suggestion}")
            raise

    def _takes(self, sentence: str) -> bool:
        """Whether the session would take ``sentence`` as it is, as far as can be
        known without acting on it."""
        try:
            utterance = parse(sentence)
            self._check_names(utterance)
            utterance = self._resolve(utterance)
        except InputError:
            return False
        first = utterance.clauses[0]
        if isinstance(first, Confirm):
            return self.pending is not None
        if isinstance(first, Undo):
            return bool(self.orders)
        # Any other sentence: a readback waiting is dropped by the error that
        # carries the suggestion, so it is taken as it would be without one.
        return True

    def _dispatch(self, utterance: Utterance) -> Reply:
        """The reply to one sentence: first what the conversation decides (a
        question that would act is answered, the words of a readback), then the
        handler of its kind, chosen from ``_HANDLERS`` by its first clause."""
        clauses = utterance.clauses
        first = clauses[0]
        if utterance.asked and any(isinstance(c, ACTING_CLAUSES) for c in clauses):
            return self._asked(utterance)
        if isinstance(first, (Confirm, SayAgain, Acknowledge)):
            return _HANDLERS[type(first)](self, utterance)
        if self.pending is not None:
            if isinstance(first, Undo):
                return self.drop(utterance.text)  # the order just read back, not the one before
            if isinstance(first, WhyLast):
                return self._why_last(utterance, first)
            raise InputError(
                "an order is waiting for your readback",
                suggestion="correct",
                expected=("correct", "negative"),
            )
        handler = _HANDLERS.get(type(first))
        if handler is None:
            raise InputError("I cannot act on that sentence")
        return handler(self, utterance)

    # ---------------------------------------------- the handlers, one a kind

    def _on_confirm(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, Confirm)
        return self.commit(utterance.text) if first.yes else self.drop(utterance.text)

    def _on_say_again(self, utterance: Utterance) -> Reply:
        if self._readback is not None and self.pending is not None:
            self._why_next = self._readback[1]
            return replace(self._readback[0], input=utterance.text)
        self._why_next = self._said_why
        if self.last_reply is None:
            raise InputError("I have said nothing yet")
        return replace(self.last_reply, input=utterance.text)

    def _on_acknowledge(self, utterance: Utterance) -> Reply:
        """Heard, or wait: nothing is confirmed or dropped."""
        first = utterance.clauses[0]
        assert isinstance(first, Acknowledge)
        text = "Standing by." if first.waiting else "Roger."
        if self.pending is not None and self._readback is not None:
            self._why_next = self._readback[1]
            number = self.pending[0].number
            text += f" Order {number} still waits for your readback: correct or negative?"
        else:
            self._why_next = "The last reply acknowledged you: there is nothing to explain."
        return Reply(utterance.text, True, ANSWER, text)

    def _on_undo(self, utterance: Utterance) -> Reply:
        return self.undo(utterance.text)

    def _on_help(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, Help)
        if first.topic is None:
            text = "You can say:\n" + "\n".join(help_lines())
        else:
            text = f"You can say, about {first.topic}:\n" + "\n".join(help_lines(first.topic))
        self._why_next = "The last reply listed the sentence forms: there is nothing to explain."
        return Reply(utterance.text, True, ANSWER, text)

    def _on_follow_up(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, FollowUp)
        again = follow_up(self._last_question, first)
        self._check_names(again)
        reply = self._dispatch(again)
        self._last_question = again  # a follow-up of this one asks it again
        return replace(reply, input=utterance.text)

    def _on_what_if(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, (WhatIfCongested, WhatIfRerouted))
        return self._what_if_reply(utterance, first)

    def _on_time(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, TIME_CLAUSES)
        if len(utterance.clauses) != 1:
            raise InputError("one step of time at a time, please")
        return self._advance(utterance, first)

    def _on_messages(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, ShowMessages)
        return self._messages(utterance, first)

    def _on_orders(self, utterance: Utterance) -> Reply:
        """Orders, with advice said along (``Agent 4, hold; expect ...``)."""
        clauses = utterance.clauses
        if any(isinstance(c, Expect) for c in clauses):
            return self._expect(utterance)
        if not all(isinstance(c, ORDER_CLAUSES) for c in clauses):
            raise InputError("one question or statement at a time, please")
        return self._order(utterance, [c for c in clauses if isinstance(c, ORDER_CLAUSES)])

    def _single(self, utterance: Utterance) -> Clause:
        """The one clause of a question or statement."""
        if len(utterance.clauses) != 1:
            raise InputError("one question or statement at a time, please")
        return utterance.clauses[0]

    def _on_identify(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, Identify)
        return self._identify(utterance, clause)

    def _on_ask_covered(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskCovered)
        return self._ask_covered(utterance, clause)

    def _on_ask_where(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskWhere)
        reply = self._ask_where(utterance, clause)
        origin = Origin(self.turn, utterance.text, clause.span)
        self._why_next = _why_asked(fn("where", clause.agent), origin, reply.text, _position)
        return reply

    def _on_ask_route(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskRoute)
        reply = self._ask_route(utterance, clause)
        origin = Origin(self.turn, utterance.text, clause.span)
        self._why_next = _why_asked(fn("route", clause.agent), origin, reply.text, _plan)
        return reply

    def _on_ask_corridor(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskCorridor)
        return self._ask_corridor(utterance, clause)

    def _on_ask_covering(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskCovering)
        return self._ask_covering(utterance, clause)

    def _on_shift(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, SHIFT_CLAUSES)
        return self._ask_shift(utterance, clause)

    def _on_why(self, utterance: Utterance) -> Reply:
        return self._why(utterance, self._single(utterance))

    def _expect(self, utterance: Utterance) -> Reply:
        """``Agent 2, expect landing at vp3.``: advice, which clears nothing and
        is sent to nobody; said so, with the sentence that would clear it. Said
        with orders (``Agent 4, hold; expect further clearance.``), the orders are
        given as they would be without it, and the reply says the same of it."""
        advice = [c for c in utterance.clauses if isinstance(c, Expect)]
        others = [c for c in utterance.clauses if not isinstance(c, Expect)]
        a = utterance.addressee.id if isinstance(utterance.addressee, AgentRef) else None
        said = en.join([f'"{utterance.text[c.span.start : c.span.end]}"' for c in advice])
        note = f"{said} is advice, which clears nothing"
        if others:
            if not all(isinstance(c, ORDER_CLAUSES) for c in others):
                raise InputError("one question or statement at a time, please")
            reply = self._order(utterance, [c for c in others if isinstance(c, ORDER_CLAUSES)])
            return replace(reply, text=f"{reply.text} ({note}: nothing is sent for it.)")
        ways = [self._clearing(a, c) for c in advice]
        self._why_next = (
            "The last reply said that advice clears nothing: there is nothing to explain."
        )
        text = " ".join([f"Nothing sent: {note}.", *(w for w in ways if w)])
        return Reply(utterance.text, True, ANSWER, text, extra={"sent": False})

    def _clearing(self, a: int | None, advice: Expect) -> str:
        """The sentence that gives what ``advice`` says to expect, if there is one."""
        if a is None:
            return ""
        if advice.what == "landing":
            vp = advice.vp if advice.vp is not None else self._target_of(a)
            return f"To clear it: Agent {a}, cleared to land at vp{vp}." if vp else ""
        if advice.what == "takeoff":
            return f"To clear it: Agent {a}, cleared for take-off."
        if advice.what == "route":
            return (
                f"To give it one: Agent {a}, change your route to ... (or: proceed direct vp...)."
            )
        return ""

    def _commit_turn(self) -> int:
        self.turn += 1
        return self.turn

    # ------------------------------------------------------------- statements

    def _identify(self, utterance: Utterance, clause: Identify) -> Reply:
        if self.identified and clause.vp != self.speaker:
            raise InputError(
                f"you speak as the manager of vp{self.speaker}, as this conversation was "
                "opened: no sentence changes that"
            )
        through = self.uatm_of(clause.vp)
        self.speaker = clause.vp
        self._commit_turn()
        via = (
            f"your orders go through UATM {through}" if through else f"no UATM covers vp{clause.vp}"
        )
        return Reply(
            input=utterance.text,
            ok=True,
            kind=ANSWER,
            text=f"Roger, manager of vp{clause.vp}; {via}.",
            extra={"speaker": clause.vp, "uatm": through},
        )

    def uatm_of(self, vertiport: int) -> int | None:
        """The UATM a manager of ``vertiport`` speaks through: the smallest covering it."""
        covering = [
            s.arguments[0].number
            for s in self.scenario.atoms_of("cover", 2)
            if s.arguments[1] == Number(vertiport)
        ]
        return min(covering, default=None)

    # -------------------------------------------------------------- questions

    def _facts(self) -> list[InputFact]:
        """The session's facts and those of the orders kept."""
        facts = session_facts(self.start)
        for order in self.orders:
            facts.extend(order.facts)
        return facts

    def _reasoner(self) -> Reasoner:
        """The reasoner, grounded with exactly the orders kept, up to step ``now``:
        the session's history replayed in order (orders of a step, then the move
        to the next one)."""
        reasoner = self.reasoner
        if self._dirty or not reasoner.ready:
            # What changed (an order not kept, time taken back) is at step ``now``
            # or later: start again from the newest window opened before it.
            kept = self.orders
            if reasoner.ready and reasoner.rewind(self.now):
                kept = [o for o in self.orders if reasoner.now is not None and o.at >= reasoner.now]
            else:
                reasoner.reset(session_facts(self.start), self.start)
            self._carry = None
            for o in kept:
                while reasoner.now is not None and reasoner.now < o.at:
                    self._replay_step(reasoner)
                reasoner.order(o.number, o.at, o.facts)
                reasoner.decide(o.number, o.at, ())
            while reasoner.now is not None and reasoner.now < self.now:
                self._replay_step(reasoner)
            self._dirty = False
            self._state = None
            self._explainer = None  # of the control before: its version may come again
        return reasoner

    def _replay_step(self, reasoner: Reasoner) -> None:
        """One step of a replay. The step into ``now`` is a checkpoint when the
        replay went through ``CHECKPOINT_STEPS`` steps or more of its window: an
        order not kept, or undone, at ``now`` then takes back only that step."""
        assert reasoner.now is not None and reasoner.window_start is not None
        last = reasoner.now + 1 == self.now
        replayed = reasoner.now - reasoner.window_start
        reasoner.advance(checkpoint=last and replayed >= CHECKPOINT_STEPS)

    def _query(self, form: Symbol, origin: Origin | None, probe: bool = False) -> tuple[int, Model]:
        """Ask clingo one question; returns its number and the answer set. A
        ``probe`` is a question the assistant asks itself before a sentence acts:
        its facts are kept apart (``World.probes``), as a refusal keeps them."""
        self._queries += 1
        q = self._queries
        facts = [
            InputFact(fn("query", q, form), origin),
            InputFact(fn("asked_after", q, len(self.orders)), origin),
            InputFact(fn("asked_at", q, self.now), origin),
        ]
        model = self._reasoner().query(q, facts)
        if probe:
            self._probes.extend(facts)
        else:
            self._query_facts.extend(facts)
            self.last_model = model
        return q, model

    def _ask_covered(self, utterance: Utterance, clause: AskCovered) -> Reply:
        origin = Origin(self.turn + 1, utterance.text, clause.span)
        form = query_form(clause)
        q, model = self._query(form, origin)
        ids = tuple(sorted(a for (n, a) in model.rows("answer", 2) if n == q))
        self._commit_turn()
        m, group = clause.uatm, ""
        if clause.heading_to is not None:
            group = f" heading to vp{clause.heading_to}"
        if not ids and (clause.negated or group) and not self._any_flying(model, clause.heading_to):
            # Nobody to cover or not: say so, not "every flying agent is covered".
            text = f"No flying agent is heading to vp{clause.heading_to}."
            if clause.heading_to is None:
                text = f"No agent is flying at step {self.now}."
        elif clause.negated:
            if ids:
                verb = "is" if len(ids) == 1 else "are"
                text = f"{en.capital(en.agents(ids))}{',' + group + ',' if group else ''} {verb} not covered by UATM {m}."
            else:
                text = f"Every flying agent{group} is covered by UATM {m}."
        elif group:
            text = f"Of the agents{group}, UATM {m} covers {en.agents(ids)}."
        else:
            text = f"UATM {m} covers {en.agents(ids)}."
        # No agent answered: nothing to explain, said without asking again.
        self._why_next = _why_asked(form, origin, text, _answers) if ids else _NO_ANSWER
        return Reply(input=utterance.text, ok=True, kind=ANSWER, text=text, agents=ids)

    def _any_flying(self, model: Model, heading_to: int | None) -> bool:
        """Whether some agent flies now (heading to ``heading_to``, when given)."""
        last = len(self.orders)
        return any(
            fn("flying", a, self.now) in model
            and (heading_to is None or fn("target", last, a, heading_to) in model)
            for a in self.scenario.agents
        )

    def _ask_where(self, utterance: Utterance, clause: AskWhere) -> Reply:
        a = clause.agent
        origin = Origin(self.turn + 1, utterance.text, clause.span)
        q, model = self._query(fn("where", a), origin)
        self._commit_turn()
        rows = [r[1:] for r in model.rows("position", 5) if r[0] == q]
        if not rows:
            t = self.now
            ground = [
                (name, row[2])
                for name in ("waiting", "arrived", "landed")
                for row in model.rows(name, 3)
                if row[0] == a and row[1] == t
            ]
            if ground:
                name, v = ground[0]
                said = {
                    "waiting": f"on the ground at vp{v}, waiting for take-off",
                    "arrived": f"over vp{v}, waiting to land",
                    "landed": f"landed at vp{v}",
                }[name]
                text = f"Agent {a} is {said} at step {t}."
                where = {"agent": a, "step": t, "state": name, "vertiport": v}
                return Reply(
                    utterance.text, True, ANSWER, text, extra={"position": None, "ground": where}
                )
            text = f"Agent {a} is not flying: it has no position at step {self.now}."
            return Reply(utterance.text, True, ANSWER, text, extra={"position": None})
        _, u, v, p = rows[0]
        text = f"Agent {a} is at waypoint {p} of {en.corridor(u, v)} at step {self.now}."
        position = {"agent": a, "step": self.now, "corridor": [u, v], "waypoint": p}
        return Reply(utterance.text, True, ANSWER, text, extra={"position": position})

    def _ask_route(self, utterance: Utterance, clause: AskRoute) -> Reply:
        a = clause.agent
        origin = Origin(self.turn + 1, utterance.text, clause.span)
        q, model = self._query(fn("route", a), origin)
        self._commit_turn()
        legs = {(u, v) for (n, b, u, v) in model.rows("current_plan", 4) if n == q and b == a}
        stops = chain(legs)
        if not stops:
            return Reply(
                utterance.text, True, ANSWER, f"Agent {a} has no route.", extra={"route": []}
            )
        changed = [
            o.decision.step for o in self.orders if any(r.agent == a for r in o.decision.reroutes)
        ]
        since = f", since step {changed[-1]}" if changed else ""
        text = f"Agent {a}'s route is {en.route(stops)}{since}."
        return Reply(utterance.text, True, ANSWER, text, extra={"route": list(stops)})

    def _corridor_state(self, frm: int, to: int) -> tuple[bool, Symbol | None, str]:
        """Whether the corridor ``frm -> to`` is closed by the orders in force, the
        atom that says so (``closed/3`` of the last order kept; None before any
        order), and a sentence saying it."""
        said = en.capital(en.corridor(frm, to))
        if not self.orders:
            return False, None, f"{said} is open; no order has been given"
        atom = fn("closed", self.orders[-1].number, frm, to)
        if atom not in self.state_model():
            return False, atom, f"{said} is open; no order in force closes it"
        since = self.orders[-1]
        for o in reversed(self.orders):
            if (frm, to) not in o.decision.closed:
                break
            since = o
        return (
            True,
            atom,
            (
                f"{said} is closed to new routes, since order {since.number} "
                f'(turn {since.turn}: "{since.text.strip()}")'
            ),
        )

    def _ask_corridor(self, utterance: Utterance, clause: AskCorridor) -> Reply:
        """``Is the corridor from vp2 to vp3 still congested?``: whether an order in
        force closes it (a report of congestion not cleared since)."""
        closed, atom, said = self._corridor_state(clause.frm, clause.to)
        self._commit_turn()
        answer = "Yes" if closed == clause.closed else "No"
        reply = Reply(
            utterance.text,
            True,
            ANSWER,
            f"{answer}: {said[0].lower()}{said[1:]}.",
            extra={"corridor": [clause.frm, clause.to], "closed": closed},
        )
        self._why_next = _why_fact(
            reply.text, (atom,) if atom is not None else (), closed, _NO_CLOSURE
        )
        return reply

    def _ask_covering(self, utterance: Utterance, clause: AskCovering) -> Reply:
        """``Which UATM covers agent 3?``: the UATMs covering it now (``covers/3``,
        the atom every coverage answer reads)."""
        a, t = clause.agent, self.now
        model = self.state_model()
        ids = sorted(m for (m, b, u) in model.rows("covers", 3) if b == a and u == t)
        self._commit_turn()
        if ids:
            verb = "covers" if len(ids) == 1 else "cover"
            text = f"{en.capital(en.uatms(ids))} {verb} agent {a} at step {t}."
        elif fn("flying", a, t) in model:
            text = f"No UATM covers agent {a} at step {t}."
        else:
            text = f"No UATM covers agent {a}: it is not flying at step {t}."
        reply = Reply(utterance.text, True, ANSWER, text, extra={"uatms": ids})
        if ids:
            atoms = tuple(fn("covers", m, a, t) for m in ids)
        elif fn("flying", a, t) in model:
            atoms = (fn("covered", a, t),)
        else:
            atoms = (fn("flying", a, t),)
        self._why_next = _why_fact(reply.text, atoms, bool(ids), "")
        return reply

    def _ask_shift(
        self,
        utterance: Utterance,
        clause: Shift,
    ) -> Reply:
        """The shift questions: each asked as ``query(Q, Form)`` of
        encodings/questions.lp, answered from its atoms and explained by ``Why?``
        from them (``_why_asked``: the question asked again)."""
        origin = Origin(self.turn + 1, utterance.text, clause.span)
        form, answered = self._shift_form(clause)
        q, model = self._query(form, origin)
        text, extra, agents = self._shift_answer(clause, q, model)
        self._commit_turn()
        self._why_next = _why_asked(form, origin, text, answered)
        return Reply(utterance.text, True, ANSWER, text, agents=agents, extra=extra)

    def _shift_form(self, clause: Shift) -> tuple[Symbol, Answered]:
        """The form of a shift question's ``query/2`` and what its ``Why?`` explains."""
        if isinstance(clause, AskAgents):
            return fn(clause.state, *clause.vps), _answers
        if isinstance(clause, AskCoveringPlace):
            if clause.corridor is not None:
                u, v = clause.corridor
                self._waypoint_exists(u, v, clause.waypoint or 0)
                form = fn("covers_wp", u, v, clause.waypoint or 0)
            else:
                form = fn("covers_vp", clause.vp or 0)
            return form, _shown(
                "covering", [], "No UATM covers it, so there is nothing to explain."
            )
        if isinstance(clause, AskReach):
            through = self._speakers_uatm()
            return fn("reach", through, clause.agent), _reached(through)
        if isinstance(clause, AskStep):
            return Function("step"), _shown("current_step", [])
        if isinstance(clause, AskWhen):
            return fn("when", clause.agent, self._when_to(clause)), _shown(
                "eta", [], "I made no prediction, so there is nothing to explain."
            )
        if isinstance(clause, AskOrders):
            return Function("orders"), _shown(
                "standing", [], "No order stands, so there is nothing to explain."
            )
        return Function("closed"), _shown(
            "closed_now", [], "No corridor is closed, so there is nothing to explain."
        )

    def _when_to(self, clause: AskWhen) -> int:
        """The vertiport ``When will agent A ...?`` asks about: the one named, or
        the end of its plan in force (0 when it has none)."""
        if clause.vp is not None:
            return clause.vp
        last = len(self.orders)
        ends = [
            g
            for (r, a, g) in self.state_model().rows("target", 3)
            if (r, a) == (last, clause.agent)
        ]
        return ends[0] if ends else 0

    def _when_answer(
        self, clause: AskWhen, etas: list[tuple[int, ...]], model: Model
    ) -> tuple[str, dict[str, Any], tuple[int, ...] | None]:
        """When agent A reaches a vertiport: a prediction (``eta/4``), or where
        it is when none can be made (on the ground, waiting to land, landed)."""
        a, t, v = clause.agent, self.now, self._when_to(clause)
        land = clause.vp is None
        extra: dict[str, Any] = {"agent": a, "vertiport": v or None, "step": None}
        state = self._agent_state(a, t)
        if state is not None:
            name, at = state
            said = {
                "landed": f"Agent {a} has landed at vp{at}",
                "arrived": f"Agent {a} is over vp{at}, waiting to land: it lands the step after it is cleared to land",
                "waiting": f"Agent {a} is on the ground at vp{at}, waiting for take-off: I can predict when it arrives only once it flies",
            }[name]
            return said + ".", extra, None
        if fn("flying", a, t) not in model:
            return f"Agent {a} is not flying at step {t}.", extra, None
        if not etas:
            return f"Vp{v} is not on agent {a}'s remaining plan.", extra, None
        step = etas[0][-1]
        extra["step"] = step
        speed = next((s for (b, s) in model.rows("speed_of", 2) if b == a), 1)
        pace = f"{speed} waypoint{'s' if speed != 1 else ''} a step"
        then = ", then waits there to be cleared to land" if land else ""
        if fn("halted", a, t - 1) in model:
            text = (
                f"Agent {a} is holding; {step - t} step{'s' if step - t != 1 else ''} after it "
                f"resumes, flying its plan at {pace}, it reaches vp{v}{then}."
            )
            extra["step"] = None
            extra["steps_after_resume"] = step - t
            return text, extra, None
        text = f"If nothing holds it, agent {a} reaches vp{v} at step {step}, flying its plan at {pace}{then}."
        return text, extra, None

    def _speakers_uatm(
        self,
        unknown: str = "I do not know which UATM reaches out",
        uncovered: str = "none reaches out from it",
    ) -> int:
        """The UATM the speaker's words go through; with none, an error whose
        words end in ``unknown`` (no speaker) or ``uncovered`` (no UATM covers
        the speaker's vertiport)."""
        if self.speaker is None:
            raise InputError(
                f"I do not know who is speaking, so {unknown}",
                suggestion="This is the manager of vp3.",
            )
        through = self.uatm_of(self.speaker)
        if through is None:
            raise InputError(f"no UATM covers vp{self.speaker}, so {uncovered}")
        return through

    def _waypoint_exists(self, u: int, v: int, p: int) -> None:
        """A waypoint asked about must be one of its corridor's (``wp/3``)."""
        points = sorted(r[2] for r in self.state_model().rows("wp", 3) if r[:2] == (u, v))
        if p not in points:
            raise InputError(
                f"the corridor from vp{u} to vp{v} has no waypoint {p} "
                f"(its waypoints: {en.ranges(points)})"
            )

    def _shift_answer(
        self,
        clause: Shift,
        q: int,
        model: Model,
    ) -> tuple[str, dict[str, Any], tuple[int, ...] | None]:
        """A shift question's answer: its text, its JSON fields and its agents."""
        t = self.now

        def of(name: str, arity: int) -> list[tuple[int, ...]]:
            return sorted(r[1:] for r in model.rows(name, arity) if r[0] == q)

        if isinstance(clause, AskAgents):
            ids = tuple(a for (a,) in of("answer", 2))
            where = _AGENT_STATES[clause.state].format(*clause.vps)
            verb = "is" if len(ids) == 1 else "are"
            if not ids:
                text = f"No agent is {where} at step {t}."
            elif clause.count:
                many = f"{len(ids)} agent{'s' if len(ids) != 1 else ''}"
                text = f"{many} {verb} {where} at step {t}: {en.agents(ids)}."
            else:
                text = f"{en.capital(en.agents(ids))} {verb} {where} at step {t}."
            return text, {"count": len(ids)}, ids
        if isinstance(clause, AskCoveringPlace):
            ids = tuple(m for (m,) in of("covering", 2))
            if clause.corridor is not None:
                place = f"waypoint {clause.waypoint} of {en.corridor(*clause.corridor)}"
            else:
                place = f"vp{clause.vp}"
            if ids:
                verb = "covers" if len(ids) == 1 else "cover"
                text = f"{en.capital(en.uatms(ids))} {verb} {place}."
            else:
                text = f"No UATM covers {place}."
            return text, {"uatms": list(ids)}, None
        if isinstance(clause, AskReach):
            return self._reach_answer(clause.agent, [m for (m,) in of("reaches", 2)], model)
        if isinstance(clause, AskStep):
            step = next((s for (s,) in of("current_step", 2)), t)
            return f"It is step {step}.", {"step": step}, None
        if isinstance(clause, AskWhen):
            return self._when_answer(clause, [r for r in of("eta", 4)], model)
        if isinstance(clause, AskOrders):
            standing: dict[int, int] = {r: t for (r, t) in of("standing", 3)}
            kept = [o for o in self.orders if o.number in standing]
            if not kept:
                return "No order stands.", {"orders": []}, None
            lines = [
                f"{o.number}. Turn {o.turn}, at step {standing[o.number]}: {o.text.strip()}"
                for o in kept
            ]
            many = "One order stands" if len(kept) == 1 else f"{len(kept)} orders stand"
            listed = [
                {"order": o.number, "turn": o.turn, "step": standing[o.number], "text": o.text}
                for o in kept
            ]
            return f"{many}:\n" + "\n".join(lines), {"orders": listed}, None
        corridors = of("closed_now", 3)
        if not corridors:
            why = "no order has been given" if not self.orders else "no order in force closes one"
            return f"No corridor is closed; {why}.", {"closed": []}, None
        lines = [self._corridor_state(u, v)[2] + "." for (u, v) in corridors]
        return "\n".join(lines), {"closed": [list(c) for c in corridors]}, None

    def _reach_answer(
        self, a: int, ids: list[int], model: Model
    ) -> tuple[str, dict[str, Any], tuple[int, ...] | None]:
        """Who can reach agent ``a`` now and through whom: each covering UATM the
        speaker's UATM reaches, with the path of ``next_hop/3`` to it."""
        t, through = self.now, self._speakers_uatm()
        paths = {m: _relay_path(model, through, m) for m in ids}
        if ids:
            ways = [
                f"UATM {m} directly"
                if m == through
                else f"UATM {m}, relayed " + " -> ".join(f"UATM {x}" for x in paths[m])
                for m in ids
            ]
            text = f"At step {t}, UATM {through} can reach agent {a}: {'; '.join(ways)}."
        elif fn("flying", a, t) in model:
            text = f"At step {t}, no UATM that UATM {through} can reach covers agent {a}."
        else:
            text = f"At step {t}, no UATM can reach agent {a}: it is not flying."
        extra = {"uatms": ids, "paths": [list(paths[m]) for m in ids]}
        return text, extra, None

    def _what_if_order(self, clause: WhatIfCongested | WhatIfRerouted) -> str:
        """The order a what-if asks about, as the statement that gives it: the
        report to the speaker's UATM, or the agent's new route via the vertiport
        (its corridor, the shortest path on to the vertiport, then to its
        target, avoiding the corridors closed: as a detour via a vertiport)."""
        if self.speaker is None:
            raise InputError(
                "I do not know who is speaking, so I cannot say what your order would do",
                suggestion="This is the manager of vp3.",
            )
        through = self._speakers_uatm()
        if isinstance(clause, WhatIfCongested):
            return f"UATM {through}, {instruction(ReportCongested(clause.frm, clause.to, clause.span))}."
        change = ChangeRoute(self._route_via(clause.agent, clause.via), clause.span)
        return f"Agent {clause.agent}, {instruction(change)}."

    def _route_via(self, a: int, w: int) -> tuple[int, ...]:
        """Agent ``a``'s new route via vertiport ``w``: its corridor, the shortest
        path on to ``w``, then on to its target, avoiding the corridors closed (as
        a detour via a vertiport plans it)."""
        model = self.state_model()
        where = [r for r in model.rows("pos", 5) if r[0] == a and r[1] == self.now]
        if not where:
            raise InputError(f"agent {a} is not flying, so it cannot be rerouted")
        _, _, u, v, _ = where[0]
        target = self._target_of(a)
        if target is None:
            raise InputError(f"agent {a} has no plan, so it cannot be rerouted")
        last = len(self.orders)
        closed = frozenset((x, y) for (r, x, y) in model.rows("closed", 3) if r == last)
        route = plan_route(self.network, (u, v), target, closed, None if w == target else w)
        if route is None:
            raise InputError(
                f"Unable: no route for agent {a} from {en.corridor(u, v)} via vp{w} to vp{target}"
                " avoids the closed corridors"
            )
        return route

    def _target_of(self, a: int) -> int | None:
        """Where agent ``a``'s plan in force ends (``target/3``), if it has one."""
        last = len(self.orders)
        rows = self.state_model().rows("target", 3)
        return next((g for (r, b, g) in rows if (r, b) == (last, a)), None)

    def _resolve(self, utterance: Utterance) -> Utterance:
        """What the scenario decides of the manager's words, before anything is
        done: a corridor named ``between`` two vertiports is the one corridor
        between them (with two, the manager is asked which; with none, told so),
        and ``proceed direct vp7`` the ``ChangeRoute`` it makes (``_route_via``),
        which is what the readback says."""
        clauses: list[Clause] = []
        for c in utterance.clauses:
            if getattr(c, "either_way", False):
                c = self._one_way(c)
            if isinstance(c, DirectTo) and isinstance(utterance.addressee, AgentRef):
                c = ChangeRoute(self._route_via(utterance.addressee.id, c.vp), c.span)
            clauses.append(c)
        if tuple(clauses) == utterance.clauses:
            return utterance
        return replace(utterance, clauses=tuple(clauses))

    def _one_way(self, clause: Clause) -> Clause:
        """The clause with its corridor named ``between`` two vertiports made the
        scenario's corridor between them."""
        if isinstance(clause, AskAgents):
            a, b = clause.vps
        elif isinstance(clause, (ReportCongested, ReportClear, AskCorridor, WhatIfCongested)):
            a, b = clause.frm, clause.to
        else:
            return clause
        edges = self.scenario.edges
        ways = [(x, y) for (x, y) in ((a, b), (b, a)) if (x, y) in edges]
        if not ways:
            raise InputError(f"There is no corridor between vp{a} and vp{b}.")
        if len(ways) == 2:
            raise InputError(
                f"There are two corridors between vp{a} and vp{b}: {en.corridor(a, b)} and "
                f"{en.corridor(b, a)}. Which one? Say it with from and to, as in "
                f'"{en.corridor(a, b)}".'
            )
        ((frm, to),) = ways
        if isinstance(clause, AskAgents):
            return replace(clause, vps=(frm, to), either_way=False)
        return replace(clause, frm=frm, to=to, either_way=False)

    def _what_if_reply(
        self, utterance: Utterance, clause: WhatIfCongested | WhatIfRerouted
    ) -> Reply:
        """``What if ...?``: the order reasoned as a readback would (``_order``,
        which decides without committing), then given up: nothing changes.
        ``Why?`` explains the decision; ``Do it.`` gives the order."""
        statement = self._what_if_order(clause)
        hypothetical = parse(statement)
        order_clauses = [c for c in hypothetical.clauses if isinstance(c, ORDER_CLAUSES)]
        self._check_names(hypothetical)
        confirming, self._confirming = self._confirming, True
        try:
            reply = self._order(hypothetical, order_clauses)
        finally:
            self._confirming = confirming
        why = self._why_next
        lead = f"If you said {statement!r}:"
        # Explained now, while the control holds the order; it is then given up.
        if callable(why):
            try:
                said, expl = why(self)
                self._why_next = lambda _: (f"{lead} {said}", expl)
            except InputError as error:
                self._why_next = error.message
        if self.pending is not None:
            decided = self.pending[1]
            self.pending = self._readback = None
        else:  # refused, or it would change nothing: not kept either
            decided = reply
        self._dirty = True
        self._what_if = statement if decided.ok else None
        self._commit_turn()
        then = " Say Do it. to give it." if decided.ok else ""
        text = f"{lead} {decided.text}\nNothing was done.{then}"
        extra = {**decided.extra, "what_if": statement, "asked": True, "pending": False}
        return replace(decided, input=utterance.text, kind=ANSWER, text=text, extra=extra)

    def _do_it(self, utterance: Utterance) -> Reply:
        """``Do it.``: the order of the last what-if, given as if said as a
        statement: read back first where a person types (``confirm``: the chat,
        ``uatm ask --confirm``), committed with its readback shown otherwise."""
        if self._what_if is None:
            raise InputError(
                "there is no what-if to do: ask one first",
                suggestion="What if the corridor from vp2 to vp3 is congested?",
            )
        statement, self._what_if = self._what_if, None
        order = parse(statement)
        clauses = [c for c in order.clauses if isinstance(c, ORDER_CLAUSES)]
        reply = self._order(order, clauses)
        return replace(reply, input=utterance.text)

    def _asked(self, utterance: Utterance) -> Reply:
        """An order, a time command or a statement said as a question
        (``Utterance.asked``): nothing is done; answered where it can be, with the
        sentence that would do it."""
        answers: list[str] = []
        corridors: list[dict[str, object]] = []
        for c in utterance.clauses:
            if isinstance(c, CORRIDOR_CLAUSES):
                closed, _, said = self._corridor_state(c.frm, c.to)
                answers.append(said)
                corridors.append({"corridor": [c.frm, c.to], "closed": closed})
            elif isinstance(c, TIME_CLAUSES):
                answers.append(f"It is step {self.now}")
            elif isinstance(c, Identify):
                who = f"vp{self.speaker}" if self.speaker is not None else None
                answers.append(
                    f"You speak as the manager of {who}" if who else "I do not know who is speaking"
                )
            elif isinstance(c, Confirm) and self.pending is not None:
                answers.append(f"Order {self.pending[0].number} waits for your readback")
            elif isinstance(c, Confirm):
                answers.append("No order waits for a readback")
            elif isinstance(c, DoIt):
                answers.append(
                    f"The last what-if was: {self._what_if}"
                    if self._what_if
                    else "No what-if has been asked"
                )
            elif isinstance(c, Undo):
                answers.append(
                    f"The last order kept is order {self.orders[-1].number}"
                    if self.orders
                    else "No order has been given"
                )
        first = utterance.clauses[0]
        if isinstance(first, CORRIDOR_CLAUSES) and len(utterance.clauses) == 1:
            verb = "congested" if isinstance(first, ReportCongested) else "clear"
            how = f"To report it {verb}"
        elif isinstance(first, ORDER_CLAUSES):
            how = "To give the order"
        elif isinstance(first, TIME_CLAUSES):
            how = "To move time"
        elif isinstance(first, Identify):
            how = "To say who you are"
        elif isinstance(first, Confirm):
            how = "To answer a readback"
        elif isinstance(first, DoIt):
            how = "To give the order asked about"
        else:
            how = "To take back the last order"
        said = "".join(f" {en.capital(a)}." for a in dict.fromkeys(answers))
        statement = statement_of(utterance.text)
        text = (
            f"I read that as a question, so nothing was done.{said} "
            f"{how}, say it as a statement: {statement}"
        )
        self._commit_turn()
        reply = Reply(
            utterance.text,
            True,
            ANSWER,
            text,
            extra={
                "asked": True,
                "statement": statement,
                **({"corridors": corridors} if corridors else {}),
            },
        )
        # ``Why?`` then explains the one corridor answered, or says why it cannot.
        corridor = [c for c in utterance.clauses if isinstance(c, CORRIDOR_CLAUSES)]
        if len(corridor) == 1 and self.orders:
            c = corridor[0]
            atom = fn("closed", self.orders[-1].number, c.frm, c.to)
            self._why_next = _why_fact(reply.text, (atom,), bool(corridors[0]["closed"]), "")
        else:
            instead = (
                _NO_CLOSURE if corridor else "Nothing was done, so there is nothing to explain."
            )
            self._why_next = instead
        return reply

    # ------------------------------------------------------------------- time

    def _advance(self, utterance: Utterance, clause: NextStep | RunTo | RunUntilLands) -> Reply:
        """``Next step.``, ``Run to step N.``, ``Run until agent A lands.``: the
        reasoner grounds one step at a time; a run that cannot end is refused
        and changes nothing.

        A run stopped by Ctrl-C (``KeyboardInterrupt``) or a limit of the
        reasoning stands at the last step it completed and says so (``Stopped
        at step 9 of 200: interrupted.``, ``extra["stopped"]``; ``ok`` false);
        stopped before its first step, it changes nothing and the interrupt or
        the limit's error goes on. ``stop_after`` replays a stopped run."""
        if self.pending is not None:
            raise InputError("an order is waiting for your readback", suggestion="correct")
        start = self.now
        if isinstance(clause, NextStep):
            target = start + 1
        elif isinstance(clause, RunTo):
            target = clause.step
            if target <= start:
                raise InputError(
                    f"it is already step {start}; time only runs forward",
                    suggestion=f"Run to step {start + 1}.",
                )
            if target - start > STEP_LIMIT:
                raise InputError(
                    f"Unable: at most {STEP_LIMIT} steps at a time (step {target} is "
                    f"{target - start} steps away)",
                    suggestion=f"Run to step {start + STEP_LIMIT}.",
                )
        else:
            target = start + STEP_LIMIT
            self._can_land(clause.agent)
        replayed, self.stop_after = self.stop_after, None
        reasoner = self._reasoner()
        #: Each step done: its report, its messages and its event atoms.
        done: list[tuple[StepReport, list[Message], list[Symbol]]] = []
        stop = ""
        stopped: tuple[str, str] | None = None  # (by, reason): the run did not end
        busy = False  # within a step: what the reasoner holds of it is not whole
        deadline = reasoner.deadline
        try:
            while self.now < target:
                if replayed is not None and self.now >= replayed[0]:
                    stopped = (replayed[1], replayed[2])
                    break
                # The limits are checked between steps, where the run can stop
                # cleanly; within a step, the reasoner's own checks allow it one
                # more time limit before they stop it (and the step is taken back).
                reasoner.deadline = deadline
                reasoner._check_limits()
                if deadline is not None:
                    reasoner.deadline = deadline + reasoner.time_limit
                busy = True
                t = self.now + 1
                before = self._carried(self.now)
                reasoner.advance()
                fresh = reasoner.fresh
                report = step_report(t, fresh, before)
                said = messages([a for a in fresh if a.name == "message"], t, self._outcomes())
                done.append((report, said, fresh))  # the step is done
                self.now = t
                self.world_.version += 1
                self._carry = (t, carried_rows(fresh, t))
                busy = False
                if isinstance(clause, RunUntilLands):
                    stop = self._landing_stop(clause.agent)
                    if stop:
                        break
        except (InputError, KeyboardInterrupt) as error:
            # What stands is the last step done: time stops there (before the
            # sentence, when no step was done), and what the reasoner grounded of
            # the step under way is taken back (the session is grounded again).
            self.now = start + len(done)
            if busy:
                self._dirty = True
            if not done:
                raise
            if isinstance(error, InputError):
                stopped = ("limit", error.message.removeprefix("Unable: "))
            else:
                stopped = ("interrupt", "interrupted")
        finally:
            reasoner.deadline = deadline
        if isinstance(clause, RunUntilLands) and not stop and stopped is None:
            self.now = start
            self._dirty = True
            raise InputError(
                f"Unable, due to: agent {clause.agent} does not land within {STEP_LIMIT} steps; "
                f"time stays at step {start}",
                suggestion=f"Where is agent {clause.agent}?",
            )
        self._commit_turn()
        self._state = None
        self._what_if = None  # time moved: a what-if asked before is asked again
        reports = [report for report, _, _ in done]
        lines: list[str] = []
        waits = ("requests_takeoff", "requests_landing")
        for report in reports[:-1]:  # a run: what happened at each step, positions at the end
            news = tuple(e for e in report.events if e.kind not in waits)
            if news:
                lines += replace(report, events=news).lines()[:-1]
        if reports:
            lines += reports[-1].lines()
        if stop:
            lines.append(stop)
        extra: dict[str, Any] = {
            "step": self.now,
            "timeline": [r.to_json() for r in reports],
            "messages": [m.to_json() for _, said, _ in done for m in said],
        }
        if stopped is not None:
            by, reason = stopped
            if isinstance(clause, RunUntilLands):
                lines.append(
                    f"Stopped at step {self.now}, before agent {clause.agent} landed: {reason}."
                )
            else:
                lines.append(f"Stopped at step {self.now} of {target}: {reason}.")
            extra["stopped"] = {"step": self.now, "target": target, "by": by, "reason": reason}
        if done:
            last, atoms = reports[-1].step, _step_atoms(reports[-1], done[-1][2])
            self._why_next = lambda session: (f"Step {last}:", session.explainer().why(*atoms))
        return Reply(utterance.text, stopped is None, STEP, "\n".join(lines), extra=extra)

    def _outcomes(self) -> dict[int, tuple[tuple[int, ...], tuple[int, ...]]]:
        """The agents each kept order rerouted and holds a route for."""
        return {
            o.number: (tuple(r.agent for r in o.decision.reroutes), o.decision.pending)
            for o in self.orders
        }

    def _carried(self, t: int) -> dict[str, set[tuple[int, ...]]]:
        """The (agent, vertiport) rows of ``arrived`` and ``landed`` at step ``t``
        (kept from the step's own atoms when time advanced to it in this control)."""
        if self._carry is not None and self._carry[0] == t and not self._dirty:
            return self._carry[1]
        model = self.reasoner.model()
        out: dict[str, set[tuple[int, ...]]] = {}
        for name in ("arrived", "landed"):
            out[name] = {(a, g) for (a, u, g) in model.rows(name, 3) if u == t}
        return out

    def _agent_state(self, a: int, t: int) -> tuple[str, int] | None:
        """Where agent ``a`` is at step ``t`` when not in the air: (state, vertiport)."""
        model = self.reasoner.model()
        for name in ("landed", "arrived", "waiting"):
            for row in model.rows(name, 3):
                if row[0] == a and row[1] == t:
                    return name, row[2]
        return None

    def _landing_reason(self, a: int, name: str) -> tuple[str, int] | None:
        """The first (reason, vertiport) of ``name/4`` of encodings/questions.lp
        (``no_landing``, ``run_ends``) for agent ``a`` now, asked as a question
        the assistant puts to itself (``World.probes``); None when none holds."""
        q, model = self._query(fn("lands", a), None, probe=True)
        found = sorted(
            (str(s.arguments[2]), s.arguments[3].number)
            for s in model.of(name, 4)
            if s.arguments[0].number == q and s.arguments[1].number == a
        )
        return found[0] if found else None

    def _can_land(self, a: int) -> None:
        """Refuse ``Run until agent A lands`` when time alone would not bring it
        down: what ``no_landing/4`` of encodings/questions.lp says."""
        found = self._landing_reason(a, "no_landing")
        if found is None:
            return
        reason, v = found
        if reason == "landed":
            raise InputError(f"agent {a} has already landed at vp{v}")
        if reason == "arrived":
            raise InputError(
                f"Unable, due to: agent {a} waits over vp{v} for your landing clearance",
                suggestion=f"Agent {a}, cleared to land at vp{v}.",
            )
        if reason == "grounded":
            raise InputError(
                f"Unable, due to: agent {a} waits at vp{v} and has not been cleared for take-off",
                suggestion=f"Agent {a}, cleared for take-off.",
            )
        raise InputError(
            f"Unable, due to: agent {a} is not flying and not waiting to take off, so it will never land"
        )

    def _landing_stop(self, a: int) -> str:
        """Why a run until agent ``a`` lands stops now ('' to go on): what
        ``run_ends/4`` of encodings/questions.lp says at this step."""
        found = self._landing_reason(a, "run_ends")
        if found is None:
            return ""
        reason, v = found
        if reason == "landed":
            return f"Agent {a} has landed at vp{v} (step {self.now})."
        return (
            f"Agent {a} waits over vp{v} for your landing clearance (step {self.now}): "
            f"say Agent {a}, cleared to land at vp{v}."
        )

    def _messages(self, utterance: Utterance, clause: ShowMessages) -> Reply:
        """``Show the messages of step N.``: every message of the protocol at that step."""
        t = self.now if clause.step is None else clause.step
        if t > self.now:
            raise InputError(f"step {t} has not happened yet (it is step {self.now})")
        model = self.state_model()
        found = messages(model.of("message", 4), t, self._outcomes())
        self._commit_turn()
        self._why_next = _why_messages(t)
        if not found:
            text = f"No messages at step {t}."
        else:
            text = f"Messages of step {t}:\n" + "\n".join(
                f"{i}. {m.text}" for i, m in enumerate(found, start=1)
            )
        return Reply(
            utterance.text, True, ANSWER, text, extra={"messages": [m.to_json() for m in found]}
        )

    # ------------------------------------------------------------ explanations

    def state_model(self) -> Model:
        """The answer set of the session as it stands (cached while nothing is grounded)."""
        reasoner = self._reasoner()
        if self._state is None or self._state[0] != reasoner.version:
            self._state = (reasoner.version, reasoner.model())
        return self._state[1]

    def explainer(self, pending: Sequence[InputFact] = ()) -> Explainer:
        """An explainer of the session as it stands, whose leaves name the
        scenario's lines and the manager's words (``pending``: the facts of a
        sentence not yet committed). It derives what it needs top-down from the
        scenario's and the session's facts. Without ``pending`` the explainer is
        kept while nothing is grounded, so that what it derived serves again.

        The given facts are plain values, not read from clingo where that can be
        avoided (reading a symbol costs microseconds, and a scenario has a
        hundred thousand): ``_given_facts``.  The explainer's callbacks do not
        hold the session (nor the explainer itself but weakly), so that a session
        and its controls are freed as soon as they are dropped, not at the next
        collection of cycles."""
        # A sentence not yet committed is grounded already: read the control as it is.
        model = self.reasoner.model() if pending else self.state_model()
        if (
            not pending
            and self._explainer is not None
            and self._explainer[0] == self.reasoner.version
        ):
            return self._explainer[1]
        # Questions asked before the control was last made again are not in it.
        asked = [f for f in (*self._query_facts, *self._probes) if f.symbol in model]
        start, rest = session_facts(self.start), [*asked, *pending]
        told, origins, tables = _merged(
            [
                (*_told(start, _atoms(start)), None),
                *[(*o.told, o.tables) for o in self.orders],
                (*_told(rest, _atoms(rest)), None),
            ]
        )
        speakers: dict[Value, Value] = {a[1]: a[2] for a in told.get(("order_by", 2), ())}
        facts = _given_facts(self.scenario, model, told, tables)
        scenario, network = self.scenario, self.network
        file_name = scenario.path.name
        made: list[weakref.ref[Explainer]] = []  # the explainer, once made

        def source(atom: Atom) -> str | None:
            if atom[0] in _PLANNER:
                return "the route planner"
            origin = origins.get(atom)
            if origin is not None:
                return f'turn {origin.turn}: "{origin.words}"'
            rows = scenario.fact_rows(atom[0], len(atom) - 1)
            if rows is not None:
                # The first fact line that gives it, as ``Scenario.source_of`` finds it.
                line = _table(rows).line_of(atom)
                return f"{file_name}:{line}" if line is not None else None
            where = scenario.source_of_value(atom)
            return f"{_file_name(where.file)}:{where.line}" if where else None

        def computed(atom: Atom) -> list[Atom]:
            explainer = made[0]() if made else None
            if atom[0] not in _PLANNER or explainer is None:
                return []
            return sorted(
                explainer.ev.answers(("wants_route", atom[1], atom[2], ANY, ANY, ANY, ANY))
            )

        def describe(atom: Atom, holds: bool) -> str | None:
            name, args = atom[0], atom[1:]
            explainer = made[0]() if made else None
            if name == "proposal" and holds and explainer is not None:
                # The corridors the planner proposed for the agent (looked up in
                # the explainer's table of proposals, not gathered beforehand).
                pattern = ("proposal", args[0], args[1], ANY, ANY)
                legs = explainer.ev.table(name, len(args)).match(pattern)
                stops = chain({(leg[3], leg[4]) for leg in legs})
                return (
                    f"the shortest route for agent {args[1]} around the closed corridors is "
                    f"{en.route(stops)} ({network.length(stops)} waypoints)"
                )
            if name == "wants_route" and holds and args[4] == args[5]:
                return (
                    f"agent {args[1]} needs a new route from {en.corridor(args[2], args[3])}"
                    f" to its target vp{args[5]}"
                )
            if name == "congested" and holds:
                who = (
                    f"the manager of vp{speakers[args[0]]}"
                    if args[0] in speakers
                    else "the manager"
                )
                return f"{who} reported {en.corridor(args[2], args[3])} congested"
            if name == "unable" and holds:
                return f"agent {args[1]} cannot be rerouted: {en.reason(to_symbol(args[2]))}"
            if name == "refused" and holds:
                return f"the order is refused: {en.reason(to_symbol(args[1]))}"
            return None

        def holds(atom: Atom) -> bool:
            return to_symbol(atom) in model

        def derived(name: str, arity: int) -> list[Atom]:
            return atoms_of(model.of(name, arity))

        def few(name: str, arity: int) -> list[Atom] | None:
            found = model.few(name, arity, FEW)
            return None if found is None else atoms_of(found)

        # A derived predicate asked about again and again (every reroute of a
        # large order explained) is read from the answer set once; on a small
        # one, reading it at once costs less than deriving any of it.
        small = model.size <= SMALL_MODEL
        explainer = Explainer(
            load_program(ENCODINGS),
            facts,
            source,
            describe,
            computed,
            oracle=holds,
            derived=derived,
            read_after=1 if small else READ_AFTER,
            few=None if small else few,
        )
        made.append(weakref.ref(explainer))
        if not pending:
            self._explainer = (self.reasoner.version, explainer)
        return explainer

    def _explained(
        self,
        utterance: Utterance,
        clause: Clause,
        expl: Explanation,
        lead: str,
        claim: Claim | None = None,
        holds: bool | None = None,
        turn: bool = True,
    ) -> Reply:
        """An explanation under its lead sentence. ``claim`` and ``holds``: the
        fact the lead states (the JSON field ``claim``: ``fact``, its agent,
        UATM, order or step, and ``holds``), for a why or why-not about one.
        ``turn``: it counts as a turn (not while a readback waits, whose order
        keeps the turn it was said at)."""
        detail = bool(getattr(clause, "detail", False))
        lines = tree_lines(expl) if detail else numbered(expl)
        text = lead + "\n" + "\n".join(lines)
        if turn:
            self._commit_turn()
        extra: dict[str, object] = {
            "steps": expl.to_json(),
            "roots": list(expl.roots),
            "others": expl.others,
        }
        if claim is not None:
            extra["claim"] = {**claim, "holds": bool(holds)}
        return Reply(utterance.text, True, EXPLANATION, text, extra=extra)

    def _orders_about(self, agent: int) -> list[CommittedOrder]:
        return [o for o in self.orders if agent in o.decision.concerned]

    def _why(self, utterance: Utterance, clause: Clause) -> Reply:
        if isinstance(clause, WhyLast):
            return self._why_last(utterance, clause)
        model = self.state_model()
        ex = self.explainer()
        if isinstance(clause, WhyCovered):
            atom = fn("covers", clause.uatm, clause.agent, self.now)
            a, m = clause.agent, clause.uatm
            claim: Claim = {"fact": "covered", "agent": a, "uatm": m, "step": self.now}
            if atom in model:
                lead = (
                    f"Agent {a} is covered by UATM {m}:"
                    if not clause.negated
                    else (f"Agent {a} is in fact covered by UATM {m}:")
                )
                return self._explained(utterance, clause, ex.why(atom), lead, claim, True)
            lead = (
                f"Agent {a} is not covered by UATM {m}:"
                if clause.negated
                else (f"Agent {a} is in fact not covered by UATM {m}:")
            )
            return self._explained(utterance, clause, ex.why_not(atom), lead, claim, False)
        if not self.orders:
            raise InputError("No order is in force yet, so I have made no decision.")
        if isinstance(clause, WhyDelivered):
            return self._why_delivered(utterance, clause, model, ex)
        if isinstance(clause, WhyRerouted):
            return self._why_rerouted(utterance, clause, ex)
        if isinstance(clause, (WhyRelayed, WhyReached)):
            return self._why_sent(utterance, clause, model, ex)
        raise InputError("I cannot explain that")

    def _decided_about(self, agent: int) -> CommittedOrder:
        """The order a why or why-not about ``agent`` cites when no order rerouted
        it: the last that concerned it, else the last that could give routes
        (a report or a detour), else the last order."""
        about = self._orders_about(agent)
        if about:
            return about[-1]
        routing = [o for o in self.orders if any(f.atom[0] in _ROUTING for f in o.facts)]
        return (routing or self.orders)[-1]

    def _why_rerouted(self, utterance: Utterance, clause: WhyRerouted, ex: Explainer) -> Reply:
        """``Why was agent A [not] rerouted?``: whatever the polarity asked, the
        reply states the same fact (the last order that rerouted the agent, or
        that no order did) and explains it."""
        a = clause.agent
        rerouted = [o for o in self.orders if any(r.agent == a for r in o.decision.reroutes)]
        if rerouted:
            o = rerouted[-1]
            claim: Claim = {"fact": "rerouted", "agent": a, "order": o.number}
            atom = fn("rerouted", o.number, a)
            lead = f"Agent {a} was rerouted by order {o.number} (turn {o.turn}):"
            if clause.negated:
                lead = f"Agent {a} was in fact rerouted by order {o.number} (turn {o.turn}):"
            return self._explained(utterance, clause, ex.why(atom), lead, claim, True)
        o = self._decided_about(a)
        claim = {"fact": "rerouted", "agent": a, "order": o.number}
        atom = fn("rerouted", o.number, a)
        fact = "" if clause.negated else "in fact "
        others = " or any other order" if len(self.orders) > 1 else ""
        lead = f"Agent {a} was {fact}not rerouted by order {o.number} (turn {o.turn}){others}:"
        return self._explained(utterance, clause, ex.why_not(atom), lead, claim, False)

    def _why_sent(
        self, utterance: Utterance, clause: WhyRelayed | WhyReached, model: Model, ex: Explainer
    ) -> Reply:
        """``Why did UATM M relay the new route to agent A?``, ``Why did UATM M
        [not] reach agent A?``, about the order that rerouted the agent last (or
        that concerned it last). What is said is read from the order's decision,
        as its reply lists it: M *reached* A when M sent A the new route (the
        last UATM of its ``via``), and *relayed* it when M is a relaying UATM
        that did (not the speaker's UATM)."""
        a, m = clause.agent, clause.uatm
        relay = isinstance(clause, WhyRelayed)
        rerouted = [o for o in self.orders if any(r.agent == a for r in o.decision.reroutes)]
        o = rerouted[-1] if rerouted else self._decided_about(a)
        given = next((r for r in o.decision.reroutes if r.agent == a), None)
        speaker = next((t for (r, t) in model.rows("speaks_through", 2) if r == o.number), None)
        sent = given is not None and given.via[-1] == m
        holds = sent and not (relay and m == speaker)
        claim: Claim = {"fact": "relayed" if relay else "reached", "agent": a, "uatm": m}
        claim["order"] = o.number
        atom = fn("direct", o.number, a) if m == speaker else fn("relay", o.number, a, m)
        verb = "relayed the new route to" if relay else "reached"
        negated = isinstance(clause, WhyReached) and clause.negated
        if holds:
            fact = "in fact " if negated else ""
            lead = f"UATM {m} {fact}{verb} agent {a} in order {o.number}:"
            return self._explained(utterance, clause, ex.why(atom), lead, claim, True)
        lead = f"UATM {m} did not {'relay the new route to' if relay else 'reach'} agent {a} in order {o.number}"
        if sent:  # the speaker's UATM sent the route itself: nothing was relayed
            lead += ": it sent it directly:"
            return self._explained(utterance, clause, ex.why(atom), lead, claim, False)
        if atom in model:
            # M could send it a route (it covers the agent), but the order gives
            # it none it can fly: what is explained is why it was not rerouted.
            lead += f", which does not reroute agent {a}:"
            expl = ex.why_not(fn("rerouted", o.number, a))
            return self._explained(utterance, clause, expl, lead, claim, False)
        return self._explained(utterance, clause, ex.why_not(atom), lead + ":", claim, False)

    def _why_delivered(
        self, utterance: Utterance, clause: WhyDelivered, model: Model, ex: Explainer
    ) -> Reply:
        """Why a route held for an agent reached it when it did (or not at that step)."""
        a = clause.agent
        if clause.step is not None and clause.step > self.now:
            raise InputError(
                f"step {clause.step} has not come yet: this is step {self.now}",
                suggestion=f"Why was the route of agent {a} delivered?",
            )
        late = [
            (t, r)
            for (r, b, t) in model.rows("delivered_late", 3)
            if b == a and (clause.step is None or t == clause.step)
        ]
        if late:
            t, r = max(late)
            lead = f"Order {r}'s route, held for agent {a}, reached it at step {t}:"
            return self._explained(utterance, clause, ex.why(fn("delivered_late", r, a, t)), lead)
        held = [o for o in self.orders if a in o.decision.pending]
        if not held:
            raise InputError(
                f"no order held a route for agent {a}: "
                + (
                    "it was reached when the order was given"
                    if self._orders_about(a)
                    else "no order concerned it"
                ),
                suggestion=f"Why was agent {a} rerouted?",
            )
        o = held[-1]
        t = clause.step if clause.step is not None else self.now
        lead = f"Order {o.number}'s route, held for agent {a}, did not reach it at step {t}:"
        return self._explained(
            utterance, clause, ex.why_not(fn("delivered_late", o.number, a, t)), lead
        )

    def _why_last(self, utterance: Utterance, clause: WhyLast) -> Reply:
        """``Why?``: the explanation of the last reply, whatever it was (the
        readback, while one waits), or one line saying it has none."""
        waiting = self.pending is not None and self._readback is not None
        why = self._readback[1] if self._readback is not None and waiting else self._last_why
        if why is None:
            raise InputError(
                "There is no reply to explain yet.", suggestion="Why was agent 3 rerouted?"
            )
        try:
            if isinstance(why, str):
                raise InputError(why)
            lead, expl = why(self)
        except InputError as nothing:
            if waiting:  # nothing to explain of the readback: it still waits all the same
                nothing.message += " The readback waits: correct or negative?"
            raise
        reply = self._explained(utterance, clause, expl, lead, turn=not waiting)
        if waiting:  # a question about the readback: it still waits
            reply = replace(reply, text=reply.text + "\nThe readback waits: correct or negative?")
        return reply

    # ----------------------------------------------------------------- orders

    def _order(self, utterance: Utterance, clauses: list[Order]) -> Reply:
        through = self._speakers_uatm("I cannot send an order", "no order can be sent from it")
        assert self.speaker is not None  # (a sentence without one was refused just above)
        agent = self._order_addressee(utterance, clauses, through)
        self._addressed = agent
        number = len(self.orders) + 1
        turn = self.turn + 1
        origins = [Origin(turn, utterance.text, c.span) for c in clauses]
        facts = order_facts(number, self.now, self.speaker, clauses, origins, agent)
        reasoner = self._reasoner()
        self._dirty = True  # until the order is kept
        model = reasoner.order(number, self.now, facts)
        proposals, routes = self._proposals(
            model, number, Origin(turn, utterance.text, Span(0, len(utterance.text)))
        )
        model = reasoner.decide(number, self.now, proposals)
        self.last_model = model
        given = {
            k: c.route
            for k, c in enumerate(clauses, start=1)
            if isinstance(c, (DetourRoute, ChangeRoute))
        }
        decision = read_decision(model, number, routes, given)
        reply = self._order_reply(utterance, clauses, decision, through)
        outcome = {
            number: (tuple(r.agent for r in decision.reroutes), decision.pending),
            **self._outcomes(),
        }
        said = messages(reasoner.fresh, self.now, outcome)  # the order's messages
        reply = replace(reply, extra={**reply.extra, "messages": [m.to_json() for m in said]})
        given_facts = [*facts, *proposals]
        if decision.refused:
            reply = self._unable(reply, model, number, given_facts)
        reply = replace(reply, extra={**reply.extra, "readback": readback(decision, clauses)})
        changes = (
            decision.reroutes
            or decision.pending
            or any(not isinstance(c, (DetourVia, DetourRoute, ChangeRoute)) for c in clauses)
        )
        atoms = _order_atoms(number, model, decision.reroutes)
        lead = f"Order {number}:"
        nothing = "That order concerned no agent, so there is nothing to explain."
        if decision.refused or not changes:
            # Not kept: the state it was decided in is given up at the next sentence,
            # so what ``Why?`` would explain of it is explained now.
            if atoms:
                expl = self.explainer(given_facts).why(*atoms)
                self._why_next = lambda _: (lead, expl)
            else:
                self._why_next = nothing
            return reply

        def why(session: Session) -> tuple[str, Explanation]:
            if not atoms:
                raise InputError(nothing)
            return lead, session.explainer(given_facts).why(*atoms)

        self._why_next = why
        order = CommittedOrder(number, turn, utterance.text, given_facts, decision, self.speaker)
        _ = order.tables  # made now, with the order (``CommittedOrder.tables``)
        if self._confirming:
            self.pending = (order, reply)
            self._pending_version = self.world_.version
            self.world_.holder = self  # the reasoner holds the order until it is answered
            self._dirty = False  # kept until dropped
            text = f"{said_back(utterance, clauses)} {reply.extra['readback']} Correct?"
            asked = replace(reply, text=text, extra={**reply.extra, "pending": True})
            self._readback = (asked, why)
            return asked
        self._commit_turn()
        self.orders.append(order)
        self.world_.version += 1
        self._dirty = False
        return reply

    # ------------------------------------------------------------ readback

    def commit(self, text: str = "correct") -> Reply:
        """The order read back is correct: it takes effect."""
        if self.pending is None or self._readback is None:
            raise InputError("there is no order waiting for a readback")
        order, reply = self.pending
        self._why_next = self._readback[1]
        self.pending = self._readback = None
        self._commit_turn()
        self.orders.append(order)
        world = self.world_
        if world.holder is not self:  # grounded again without it meanwhile: with it now
            self._dirty = True
        world.holder = None
        world.version += 1
        return replace(reply, input=text, extra={**reply.extra, "pending": False})

    def drop(self, text: str = "negative") -> Reply:
        """The order read back is wrong: it is dropped, nothing changes."""
        if self.pending is None:
            raise InputError("there is no order waiting for a readback")
        order, _ = self.pending
        self.pending = self._readback = None
        self._dirty = True
        if self.world_.holder is self:
            self.world_.holder = None
        self._why_next = "That order was cancelled, so it decided nothing there is to explain."
        return Reply(
            text,
            True,
            ORDER,
            f"Order cancelled: {order.text!r} was not sent.",
            reroutes=(),
            unreachable=(),
            unable=(),
        )

    def undo(self, text: str = "Undo") -> Reply:
        """Take back the last committed order: the state is as before it."""
        if not self.orders:
            raise InputError("there is no order to undo")
        if self.orders[-1].at != self.now:
            last = self.orders[-1]
            raise InputError(
                f"order {last.number} was given at step {last.at} and time has moved on to step "
                f"{self.now}: it cannot be taken back",
                suggestion="give a new order instead",
            )
        last = self.orders[-1]
        if self.identified and last.by is not None and last.by != self.speaker:
            raise InputError(
                f"order {last.number} was given by the manager of vp{last.by}: only they can undo it"
            )
        order = self.orders.pop()
        self._dirty = True
        self.world_.version += 1
        self._why_next = (
            f"Order {order.number} was undone, so it decided nothing there is to explain."
        )
        self._commit_turn()
        agents = en.agents(r.agent for r in order.decision.reroutes)
        closed = [en.corridor(u, v) for (u, v) in order.decision.closed]
        still = {c for o in self.orders for c in o.decision.closed}
        opened = [en.corridor(u, v) for (u, v) in order.decision.closed if (u, v) not in still]
        parts = [f"Undone: order {order.number} (turn {order.turn}: {order.text!r})."]
        if order.decision.reroutes:
            parts.append(f"{en.capital(agents)} keep their plans as before it.")
        if opened and closed:
            parts.append(f"{en.capital(en.join(opened))} open again.")
        return Reply(
            text,
            True,
            ORDER,
            " ".join(parts),
            reroutes=(),
            unreachable=(),
            unable=(),
            extra={"undone": order.number},
        )

    def _order_addressee(
        self, utterance: Utterance, clauses: list[Order], through: int
    ) -> int | None:
        addressee = utterance.addressee
        to_agent = [c for c in clauses if isinstance(c, AGENT_CLAUSES)]
        if to_agent:
            if not isinstance(addressee, AgentRef) or len(to_agent) != len(clauses):
                example = {
                    ClearedTakeoff: "Agent 5, cleared for take-off.",
                    ClearedLanding: "Agent 2, cleared to land at vp3.",
                    Hold: "Agent 4, hold.",
                    Resume: "Agent 4, resume.",
                }.get(type(to_agent[0]), "Agent 3, change your route to vp1, vp2, vp7, vp3.")
                raise InputError(
                    "this instruction is addressed to one agent, and alone in its sentence",
                    suggestion=example,
                )
            if len(clauses) != 1 and not all(isinstance(c, ChangeRoute) for c in clauses):
                raise InputError("one instruction per order, please")
            return addressee.id
        if not isinstance(addressee, UatmRef):
            raise InputError(
                "reports and detours are addressed to your UATM",
                suggestion=f"UATM {through}, {utterance.text.strip()}",
            )
        if self.speaker is not None and addressee.id != through:
            covering = {
                s.arguments[0].number
                for s in self.scenario.atoms_of("cover", 2)
                if s.arguments[1] == Number(self.speaker)
            }
            if addressee.id not in covering:
                raise InputError(
                    f"UATM {addressee.id} does not cover vp{self.speaker}; your orders go through UATM {through}",
                    column=utterance.text.lower().find("uatm") + 1,
                    suggestion=f"UATM {through}, ...",
                )
        return None

    def _proposals(
        self, model: Model, number: int, origin: Origin
    ) -> tuple[list[InputFact], dict[int, tuple[int, ...]]]:
        """The route planner's answers to ``wants_route/6`` for this order, as
        facts and as routes by agent."""
        routes: dict[int, tuple[int, ...]] = {}
        closed = frozenset((u, v) for (r, u, v) in model.rows("closed", 3) if r == number)
        out: list[Atom] = []
        for r, a, u, v, w, g in model.rows("wants_route", 6):
            if r != number:
                continue
            route = plan_route(self.network, (u, v), g, closed, None if w == g else w)
            if route is None:
                out.append(("no_proposal", number, a))
                continue
            routes[a] = route
            for x, y in zip(route, route[1:]):
                out.append(("proposal", number, a, x, y))
        return InputFact.of_atoms(out, origin), routes

    def _order_reply(
        self, utterance: Utterance, clauses: list[Order], d: Decision, through: int
    ) -> Reply:
        parts: list[str] = []
        if d.refused:
            text = "Unable: the order is refused: " + "; ".join(d.refused) + ". Nothing changes."
            if d.denied:
                text = "Unable: " + "; ".join(d.refused) + ". Nothing changes."
            if all(
                isinstance(c, AGENT_CLAUSES) and not isinstance(c, ChangeRoute) for c in clauses
            ):
                text = "Unable, due to: " + "; ".join(d.refused) + ". Nothing changes."
            return Reply(
                utterance.text,
                False,
                ORDER,
                text,
                reroutes=(),
                unreachable=(),
                unable=(),
                extra={"refused": list(d.refused)},
            )
        inside = {(u, v): ids for (u, v, ids) in d.inside}
        for c in clauses:
            if isinstance(c, ReportCongested):
                parts.append(f"UATM {through}: {en.corridor(c.frm, c.to)} is closed to new routes.")
                within = inside.get((c.frm, c.to), ())
                if within:
                    verb = "is" if len(within) == 1 else "are"
                    parts.append(
                        f"{en.capital(en.agents(within))} {verb} already in "
                        f"{en.corridor(c.frm, c.to)}: a closure changes only routes that "
                        "have yet to enter it."
                    )
        by_route: dict[tuple[int, ...], list[Reroute]] = {}
        for r in d.reroutes:
            by_route.setdefault(r.route, []).append(r)
        for stops, group in by_route.items():
            ways: dict[tuple[int, ...], list[int]] = {}
            for r in group:
                ways.setdefault(r.via, []).append(r.agent)
            hows = [
                f"{en.agents(ids)} directly from UATM {via[0]}"
                if len(via) == 1
                else f"{en.agents(ids)} relayed by {relayed(via)}"
                for via, ids in sorted(ways.items(), key=lambda kv: (len(kv[0]), kv[0]))
            ]
            who = en.agents(r.agent for r in group)
            verb = "gets" if len(group) == 1 else "get"
            parts.append(
                f"At step {d.step}, {who} {verb} the route {en.route(stops)}: {'; '.join(hows)}."
            )
        if d.pending:
            parts.append(
                f"Not yet reached: no UATM that UATM {through} can reach covers "
                f"{en.agents(d.pending)}; the new route is held and sent when "
                f"{'it comes' if len(d.pending) == 1 else 'they come'} into reach."
            )
        rest = sorted(set(d.unreachable) - set(d.pending))
        if rest:
            parts.append(f"Not reached: no UATM covers {en.agents(rest)}; plan unchanged.")
        parts.extend(self._clearance_texts(clauses, d, through))
        reasons: dict[str, list[int]] = {}
        for u in d.unable:
            reasons.setdefault(u.reason, []).append(u.agent)
        for why, ids in reasons.items():
            parts.append(f"Unable: {en.agents(ids)}: {why}.")
        if not d.concerned and any(isinstance(c, ROUTE_CLAUSES) for c in clauses):
            parts.append(self._nobody(clauses, d))
        only_reports = all(
            not isinstance(c, (DetourVia, DetourRoute, ChangeRoute)) for c in clauses
        )
        ok = bool(d.reroutes) or bool(d.pending) or (only_reports and not d.concerned)
        return Reply(
            utterance.text,
            ok,
            ORDER,
            " ".join(parts),
            reroutes=d.reroutes,
            unreachable=d.unreachable,
            unable=d.unable,
            extra={
                "order": d.order,
                "closed": [list(c) for c in d.closed],
                "held": list(d.pending),
                **(
                    {
                        "inside": [
                            {"corridor": [u, v], "agents": list(ids)} for (u, v, ids) in d.inside
                        ]
                    }
                    if d.inside
                    else {}
                ),
            },
        )

    def _unable(
        self, reply: Reply, model: Model, number: int, pending: Sequence[InputFact]
    ) -> Reply:
        """A refusal with the given facts that together make the order impossible:
        the leaves of the shortest derivation of each reason."""
        atoms = [a for a in model.of("refused", 2) if a.arguments[0].number == number]
        expl = self.explainer(pending).why(*atoms)
        facts = [s for s in expl.leaves() if not s.hidden]
        said = list(dict.fromkeys(f"{s.text} ({s.source})" for s in facts))
        because = "; ".join(said)
        text = f"{reply.text} Because: {because}." if facts else reply.text
        extra = {**reply.extra, "because": [s.to_json() for s in facts], "steps": expl.to_json()}
        return replace(reply, text=text, extra=extra)

    def _clearance_texts(self, clauses: list[Order], d: Decision, through: int) -> list[str]:
        """What an order about a corridor, a clearance or a hold says it did."""
        out: list[str] = []
        agent = self._addressed
        for c in clauses:
            if isinstance(c, ReportClear):
                out.append(
                    f"UATM {through}: {en.corridor(c.frm, c.to)} is open again for new routes."
                )
            elif isinstance(c, ClearedTakeoff):
                out.append(f"Agent {agent}, cleared for take-off: it leaves at step {d.step}.")
            elif isinstance(c, ClearedLanding):
                out.append(
                    f"Agent {agent}, cleared to land at vp{c.vp}: it lands at step {d.step}."
                )
            elif isinstance(c, Hold):
                where = f" at waypoint {c.waypoint}" if c.waypoint is not None else ""
                out.append(f"Agent {agent} holds{where} from step {d.step}.")
            elif isinstance(c, Resume):
                out.append(f"Agent {agent} resumes its route at step {d.step}.")
        return out

    @staticmethod
    def _nobody(clauses: list[Order], d: Decision) -> str:
        """What an order that concerns no agent says of its last clause."""
        c = clauses[-1]
        if isinstance(c, ReportCongested):
            if any(ids for (u, v, ids) in d.inside if (u, v) == (c.frm, c.to)):
                reports = sum(isinstance(k, ReportCongested) for k in clauses)
                it = "it" if reports == 1 else en.corridor(c.frm, c.to)
                return f"No other agent's remaining route uses {it}."
            return f"No agent's remaining route uses {en.corridor(c.frm, c.to)}."
        if isinstance(c, DetourVia):
            return f"No agent heading to vp{c.target} needs a detour via vp{c.via}."
        if isinstance(c, DetourRoute):
            return f"No agent is heading to vp{c.target}."
        return "The order concerns no agent."

    # ------------------------------------------------------------------ names

    def _check_names(self, utterance: Utterance) -> None:
        """Every agent, vertiport, UATM and corridor named must exist in the
        scenario; checked before anything else, so that what is missing is named
        as missing, not judged by a rule of authority."""
        text = utterance.text
        sc = self.scenario
        if isinstance(utterance.addressee, AgentRef):
            self._exists("agent", utterance.addressee.id, sc.agents, text)
        if isinstance(utterance.addressee, UatmRef):
            self._exists("UATM", utterance.addressee.id, sc.uatms, text)
        for c in utterance.clauses:
            for kind, value in names(c):
                pool = {"agent": sc.agents, "vertiport": sc.vertiports, "UATM": sc.uatms}[kind]
                self._exists(kind, value, pool, text)
        for c in utterance.clauses:
            for frm, to in corridors(c):
                self._corridor_exists(frm, to)

    def _corridor_exists(self, frm: int, to: int) -> None:
        """A corridor named (reported, asked about, a leg of a given route) must be
        one of the scenario's: else it is named as missing, with the corridors
        that do leave ``frm``, before any rule of authority is consulted."""
        edges = self.scenario.edges
        if (frm, to) in edges:
            return
        leaving = sorted(v for (u, v) in edges if u == frm)
        if leaving:
            known = f"corridors from vp{frm}: {en.join([f'vp{v}' for v in leaving])}"
        else:
            known = f"no corridor leaves vp{frm}"
        if (to, frm) in edges:
            known += f" ({en.corridor(to, frm)} goes the other way)"
        raise InputError(f"There is no corridor from vp{frm} to vp{to}; {known}.")

    @staticmethod
    def _exists(kind: str, value: int, pool: frozenset[int], text: str) -> None:
        """An agent, vertiport or UATM named must be the scenario's; else it is named
        as missing with those there are (no sentence with another one is
        suggested: a suggestion never changes a name the manager gave)."""
        if value in pool:
            return
        match = re.search(rf"(?<!\d){value}(?!\d)", text)
        plural = {"agent": "agents", "vertiport": "vertiports", "UATM": "UATMs"}[kind]
        known = f" ({plural} here: {en.ranges(pool)})" if pool else ""
        raise InputError(
            f"there is no {kind} {value} in this scenario{known}",
            column=match.start() + 1 if match else 0,
        )


#: The handler of each sentence kind (a method of ``Session``, given the utterance),
#: by the type of the sentence's first clause; ``Session._dispatch`` chooses.
_HANDLERS: dict[type, Callable[[Session, Utterance], Reply]] = {
    Confirm: Session._on_confirm,
    SayAgain: Session._on_say_again,
    Acknowledge: Session._on_acknowledge,
    Undo: Session._on_undo,
    Help: Session._on_help,
    FollowUp: Session._on_follow_up,
    DoIt: Session._do_it,
    WhatIfCongested: Session._on_what_if,
    WhatIfRerouted: Session._on_what_if,
    ShowMessages: Session._on_messages,
    Expect: Session._on_orders,
    Identify: Session._on_identify,
    AskCovered: Session._on_ask_covered,
    AskWhere: Session._on_ask_where,
    AskRoute: Session._on_ask_route,
    AskCorridor: Session._on_ask_corridor,
    AskCovering: Session._on_ask_covering,
    **{kind: Session._on_time for kind in TIME_CLAUSES},
    **{kind: Session._on_orders for kind in ORDER_CLAUSES},
    **{kind: Session._on_shift for kind in SHIFT_CLAUSES},
    **{kind: Session._on_why for kind in WHY_CLAUSES},
}


def callsign(addressee: AgentRef | UatmRef | None) -> str:
    """How an order's addressee is called: ``UATM 1``, ``Agent 3``."""
    if isinstance(addressee, AgentRef):
        return f"Agent {addressee.id}"
    if isinstance(addressee, UatmRef):
        return f"UATM {addressee.id}"
    return ""


def instruction(clause: Order) -> str:
    """One clause of an order in the words of the grammar, as it was understood
    (``said_back`` is a sentence that parses into the same clauses)."""
    if isinstance(clause, ReportCongested):
        return f"the corridor from vp{clause.frm} to vp{clause.to} is congested"
    if isinstance(clause, ReportClear):
        return f"the corridor from vp{clause.frm} to vp{clause.to} is clear"
    if isinstance(clause, DetourVia):
        return f"detour all agents heading to vp{clause.target} via vp{clause.via}"
    if isinstance(clause, DetourRoute):
        stops = ", ".join(f"vp{x}" for x in clause.route)
        return f"detour all agents heading to vp{clause.target} via {stops}"
    if isinstance(clause, ChangeRoute):
        return "change your route to " + ", ".join(f"vp{x}" for x in clause.route)
    if isinstance(clause, ClearedTakeoff):
        return "cleared for take-off"
    if isinstance(clause, ClearedLanding):
        return f"cleared to land at vp{clause.vp}"
    if isinstance(clause, Hold):
        return "hold" if clause.waypoint is None else f"hold at waypoint {clause.waypoint}"
    return "resume"


def said_back(utterance: Utterance, clauses: Sequence[Order]) -> str:
    """The order as it was understood, addressee's callsign first, as a
    readback says it: ``UATM 1, detour all agents heading to vp3 via vp7.``"""
    return f"{callsign(utterance.addressee)}, {'; '.join(map(instruction, clauses))}."


def readback(d: Decision, clauses: Sequence[Order]) -> str:
    """The order paraphrased as the facts it adds, for the manager to confirm."""
    parts: list[str] = []
    for c in clauses:
        if isinstance(c, ReportCongested):
            parts.append(f"{en.corridor(c.frm, c.to)} closed")
    by_route: dict[tuple[int, ...], dict[tuple[int, ...], list[int]]] = {}
    for r in d.reroutes:
        by_route.setdefault(r.route, {}).setdefault(r.via, []).append(r.agent)
    for stops, ways in by_route.items():
        hows = [
            f"{en.agents(ids)} directly"
            if len(via) == 1
            else f"{en.agents(ids)} through {en.uatms(via[1:])}"
            for via, ids in sorted(ways.items(), key=lambda kv: (len(kv[0]), kv[0]))
        ]
        get = "gets" if sum(map(len, ways.values())) == 1 else "get"
        parts.append(
            f"{en.join(hows)} {get} the route {en.route(stops)} at step {d.step}, "
            "rest of route unchanged"
        )
    if d.pending:
        them = "it" if len(d.pending) == 1 else "them"
        parts.append(f"route held for {en.agents(d.pending)} until a UATM can reach {them}")
    rest = sorted(set(d.unreachable) - set(d.pending))
    if rest:
        parts.append(f"{en.agents(rest)} not reached")
    for c in clauses:
        if isinstance(c, ReportClear):
            parts.append(f"{en.corridor(c.frm, c.to)} open")
        elif isinstance(c, ClearedTakeoff):
            parts.append(f"cleared for take-off, leaving at step {d.step}")
        elif isinstance(c, ClearedLanding):
            parts.append(f"cleared to land at vp{c.vp}, landing at step {d.step}")
        elif isinstance(c, Hold):
            where = f" at waypoint {c.waypoint}" if c.waypoint is not None else ""
            parts.append(f"hold{where} from step {d.step}")
        elif isinstance(c, Resume):
            parts.append(f"resume at step {d.step}")
    if d.unable:
        parts.append(f"{en.agents(u.agent for u in d.unable)} unable")
    if not parts:
        parts.append("no change")
    return "Readback: " + "; ".join(parts) + "."


def relayed(via: Sequence[int]) -> str:
    """``UATM 3`` or, over several links, ``UATM 3 (through UATM 2)``."""
    if len(via) <= 2:
        return en.uatms(via[1:])
    return f"UATM {via[-1]} (through {en.join([f'UATM {m}' for m in via[1:-1]])})"


def names(clause: Clause) -> list[tuple[str, int]]:
    """The (kind, id) of every agent, vertiport and UATM a clause names."""
    if isinstance(clause, Identify):
        return [("vertiport", clause.vp)]
    if isinstance(clause, AskCovered):
        out = [("UATM", clause.uatm)]
        return out + ([("vertiport", clause.heading_to)] if clause.heading_to is not None else [])
    if isinstance(clause, (AskWhere, AskRoute, WhyRerouted, WhyDelivered)):
        return [("agent", clause.agent)]
    if isinstance(clause, (WhyCovered, WhyRelayed, WhyReached)):
        return [("agent", clause.agent), ("UATM", clause.uatm)]
    if isinstance(clause, ReportCongested):
        return [("vertiport", clause.frm), ("vertiport", clause.to)]
    if isinstance(clause, DetourVia):
        return [("vertiport", clause.target), ("vertiport", clause.via)]
    if isinstance(clause, DetourRoute):
        return [("vertiport", clause.target), *(("vertiport", x) for x in clause.route)]
    if isinstance(clause, ChangeRoute):
        return [("vertiport", x) for x in clause.route]
    if isinstance(clause, ClearedLanding):
        return [("vertiport", clause.vp)]
    if isinstance(clause, (ReportClear, AskCorridor)):
        return [("vertiport", clause.frm), ("vertiport", clause.to)]
    if isinstance(clause, (RunUntilLands, AskCovering)):
        return [("agent", clause.agent)]
    if isinstance(clause, AskAgents):
        return [("vertiport", v) for v in clause.vps]
    if isinstance(clause, AskCoveringPlace):
        if clause.corridor is not None:
            return [("vertiport", v) for v in clause.corridor]
        return [("vertiport", clause.vp or 0)]
    if isinstance(clause, AskReach):
        return [("agent", clause.agent)]
    if isinstance(clause, AskWhen):
        return [("agent", clause.agent)] + ([("vertiport", clause.vp)] if clause.vp else [])
    if isinstance(clause, WhatIfCongested):
        return [("vertiport", clause.frm), ("vertiport", clause.to)]
    if isinstance(clause, WhatIfRerouted):
        return [("agent", clause.agent), ("vertiport", clause.via)]
    if isinstance(clause, FollowUp):
        if clause.agent is not None:
            return [("agent", clause.agent)]
        if clause.uatm is not None:
            return [("UATM", clause.uatm)]
        if clause.vp is not None:
            return [("vertiport", clause.vp)]
    return []


def corridors(clause: Clause) -> list[tuple[int, int]]:
    """The corridors a clause names: reported, asked about, or legs of a route given
    (not one named ``between`` two vertiports: ``Session._one_way`` finds it)."""
    if getattr(clause, "either_way", False):
        return []
    if isinstance(clause, (ReportCongested, ReportClear, AskCorridor)):
        return [(clause.frm, clause.to)]
    if isinstance(clause, (DetourRoute, ChangeRoute)):
        return list(zip(clause.route, clause.route[1:]))
    if isinstance(clause, WhatIfCongested):
        return [(clause.frm, clause.to)]
    if isinstance(clause, AskAgents) and clause.state == "in_corridor":
        return [(clause.vps[0], clause.vps[1])]
    if isinstance(clause, AskCoveringPlace) and clause.corridor is not None:
        return [clause.corridor]
    return []


def chain(legs: set[tuple[int, int]]) -> tuple[int, ...]:
    """The vertiport sequence of a simple path given as its corridors."""
    if not legs:
        return ()
    nxt = dict(legs)
    heads = set(nxt) - {v for _, v in legs}
    stop = min(heads) if heads else min(nxt)
    stops = [stop]
    while stop in nxt and len(stops) <= len(legs):
        stop = nxt[stop]
        stops.append(stop)
    return tuple(stops)


def read_decision(
    model: Model,
    number: int,
    routes: dict[int, tuple[int, ...]] | None = None,
    given: dict[int, tuple[int, ...]] | None = None,
) -> Decision:
    """The decision of order ``number``, from the answer set. ``routes``: the
    planner's routes by agent; ``given``: the routes of the order's clauses by
    clause number (a rerouted agent follows one of them from its corridor on)."""
    step = next((t for (r, t) in model.rows("order_at", 2) if r == number), 0)

    def of(name: str, arity: int) -> list[tuple[int, ...]]:
        return [row for row in model.rows(name, arity) if row[0] == number]

    concerned = tuple(sorted(a for _, a in of("concerned", 2)))
    through = {a: m for (_, a, m) in of("relay", 3)}
    hops: dict[int, dict[int, int]] = {}
    for _, a, t, x, y in of("via", 5):
        if t == step:
            hops.setdefault(a, {})[x] = y
    speaker = next((m for (_, m) in of("speaks_through", 2)), 0)
    follows = {a: (k, u) for (_, a, k, u) in of("follows", 4)}
    routes = routes or {}
    reroutes = []
    for _, a in sorted(of("rerouted", 2)):
        if a in routes:
            stops = routes[a]
        elif a in follows and given and follows[a][0] in given:
            k, u = follows[a]
            route = given[k]
            stops = route[route.index(u) :] if u in route else ()
        else:  # not from the planner nor a given route: read the legs
            stops = chain({(x, y) for (_, b, x, y) in of("new_leg", 4) if b == a})
        path = [speaker]
        while a in through and path[-1] != through[a] and len(path) <= len(hops.get(a, {})) + 1:
            path.append(hops.get(a, {}).get(path[-1], through[a]))
        reroutes.append(Reroute(a, step + 1, stops, tuple(path)))
    unable: dict[int, list[str]] = {}
    for atom in model.of("unable", 3):
        order, agent, why = atom.arguments
        if order.number == number:
            unable.setdefault(agent.number, []).append(en.reason(why))
    refused = sorted(
        {
            en.reason(atom.arguments[1])
            for atom in model.of("refused", 2)
            if atom.arguments[0].number == number
        }
    )
    return Decision(
        order=number,
        step=step + 1,
        closed=tuple(sorted((u, v) for (_, u, v) in of("closed", 3))),
        concerned=concerned,
        reroutes=tuple(reroutes),
        unreachable=tuple(sorted(a for _, a in of("unreachable", 2))),
        unable=tuple(Unable(a, "; ".join(sorted(set(w)))) for a, w in sorted(unable.items())),
        refused=tuple(refused),
        pending=tuple(sorted(a for _, a in of("pending", 2))),
        denied=any(
            atom.arguments[1].name in en.AUTHORITY
            for atom in model.of("refused", 2)
            if atom.arguments[0].number == number
        ),
        inside=_inside(model, number),
    )


def _inside(model: Model, number: int) -> tuple[tuple[int, int, tuple[int, ...]], ...]:
    """The corridors order ``number`` reports congested, each with the agents
    already inside it when the order is given (``inside/4``)."""
    reported = dict.fromkeys((u, v) for (r, _, u, v) in model.rows("congested", 4) if r == number)
    if not reported:
        return ()
    within: dict[tuple[int, int], set[int]] = {}
    for r, a, u, v in model.rows("inside", 4):
        if r == number and (u, v) in reported:
            within.setdefault((u, v), set()).add(a)
    return tuple((u, v, tuple(sorted(within.get((u, v), ())))) for (u, v) in reported)
