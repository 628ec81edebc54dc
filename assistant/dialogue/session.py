"""One conversation between a vertiport manager and UATM: its state and its turns.

A ``Session`` holds the scenario, who is speaking, the step, and the orders
given so far (each as the facts made from the manager's words plus the route
planner's proposals).  ``handle`` takes one sentence and returns one ``Reply``;
a sentence that fails changes nothing.

This module keeps what every sentence goes through: the turn, the readback, the
dispatch to the handler of the sentence's kind (``_HANDLERS``), the reasoner
grounded with the orders kept, orders given, committed, dropped and undone, and
the explainer.  The handlers are in modules of their own: ``questions`` (and a
sentence that would act, said as a question), ``steps`` (time and messages),
``why`` (the why questions and what ``Why?`` says of each reply), ``whatif``
(what-if and ``Do it.``) and ``orders`` (the reply to an order); ``kinds`` tells
the clauses apart and ``phrasing`` says orders back.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Generic, TypeVar, overload

from clingo import Number, Symbol

from assistant.core.errors import InputError
from assistant.dialogue import explaining, orders, questions, steps, whatif, why
from assistant.dialogue.conversation import QUESTIONS, follow_up, help_lines
from assistant.dialogue.kinds import (
    ACTING_CLAUSES,
    ORDER_CLAUSES,
    SHIFT_CLAUSES,
    TIME_CLAUSES,
    WHY_CLAUSES,
)
from assistant.dialogue.phrasing import corridors, names, read_decision, readback, said_back
from assistant.dialogue.reply import ANSWER, EXPLANATION, ORDER, Reply, Reroute, error_reply
from assistant.dialogue.why import WhyOf
from assistant.dialogue.world import CommittedOrder, World
from assistant.explain.explainer import Explainer, Explanation
from assistant.language import english as en
from assistant.language.clauses import (
    Acknowledge,
    AgentRef,
    AskAgents,
    AskCorridor,
    AskCovered,
    AskCovering,
    AskRoute,
    AskWhere,
    ChangeRoute,
    Clause,
    Confirm,
    DetourRoute,
    DetourVia,
    DirectTo,
    DoIt,
    Expect,
    FollowUp,
    Help,
    Identify,
    Order,
    ReportClear,
    ReportCongested,
    SayAgain,
    ShowMessages,
    Span,
    UatmRef,
    Undo,
    Utterance,
    WhatIfCongested,
    WhatIfRerouted,
    WhyLast,
)
from assistant.language.parse import help_for, parse
from assistant.world.facts import InputFact, Origin, fn, order_facts
from assistant.world.model import Model
from assistant.world.reason import Reasoner
from assistant.world.routes import Network
from assistant.world.scenario import Scenario
from assistant.world.timeline import messages


def _order_atoms(number: int, model: Model, reroutes: Iterable[Reroute]) -> list[Symbol]:
    """What ``Why?`` after an order explains: its reroutes, the agents it could
    not reroute and why it was refused."""
    atoms = [fn("rerouted", number, r.agent) for r in reroutes]
    atoms += [a for a in model.of("unable", 3) if a.arguments[0].number == number]
    atoms += [a for a in model.of("refused", 2) if a.arguments[0].number == number]
    return atoms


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
            return questions.asked(self, utterance)
        if isinstance(first, (Confirm, SayAgain, Acknowledge)):
            return _HANDLERS[type(first)](self, utterance)
        if self.pending is not None:
            if isinstance(first, Undo):
                return self.drop(utterance.text)  # the order just read back, not the one before
            if isinstance(first, WhyLast):
                return why.why_last(self, utterance, first)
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
        return whatif.what_if_reply(self, utterance, first)

    def _on_time(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, TIME_CLAUSES)
        if len(utterance.clauses) != 1:
            raise InputError("one step of time at a time, please")
        return steps.advance(self, utterance, first)

    def _on_messages(self, utterance: Utterance) -> Reply:
        first = utterance.clauses[0]
        assert isinstance(first, ShowMessages)
        return steps.show_messages(self, utterance, first)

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
        return questions.ask_covered(self, utterance, clause)

    def _on_ask_where(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskWhere)
        return questions.ask_where(self, utterance, clause)

    def _on_ask_route(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskRoute)
        return questions.ask_route(self, utterance, clause)

    def _on_ask_corridor(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskCorridor)
        return questions.ask_corridor(self, utterance, clause)

    def _on_ask_covering(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, AskCovering)
        return questions.ask_covering(self, utterance, clause)

    def _on_shift(self, utterance: Utterance) -> Reply:
        clause = self._single(utterance)
        assert isinstance(clause, SHIFT_CLAUSES)
        return questions.ask_shift(self, utterance, clause)

    def _on_why(self, utterance: Utterance) -> Reply:
        return why.answer_why(self, utterance, self._single(utterance))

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
            vp = advice.vp if advice.vp is not None else whatif.target_of(self, a)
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

    # ------------------------------------------------------------- reasoning

    def _reasoner(self) -> Reasoner:
        """The reasoner, grounded with exactly the orders kept (``World.grounded``)."""
        return self.world_.grounded()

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

    def _resolve(self, utterance: Utterance) -> Utterance:
        """What the scenario decides of the manager's words, before anything is
        done: a corridor named ``between`` two vertiports is the one corridor
        between them (with two, the manager is asked which; with none, told so),
        and ``proceed direct vp7`` the ``ChangeRoute`` it makes (``whatif.route_via``),
        which is what the readback says."""
        clauses: list[Clause] = []
        for c in utterance.clauses:
            if getattr(c, "either_way", False):
                c = self._one_way(c)
            if isinstance(c, DirectTo) and isinstance(utterance.addressee, AgentRef):
                c = ChangeRoute(whatif.route_via(self, utterance.addressee.id, c.vp), c.span)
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

    # ----------------------------------------------------------- orders kept

    def _outcomes(self) -> dict[int, tuple[tuple[int, ...], tuple[int, ...]]]:
        """The agents each kept order rerouted and holds a route for."""
        return {
            o.number: (tuple(r.agent for r in o.decision.reroutes), o.decision.pending)
            for o in self.orders
        }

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
        return explaining.explainer_of(self, pending)

    # ----------------------------------------------------------------- orders

    def _order(self, utterance: Utterance, clauses: list[Order]) -> Reply:
        through = self._speakers_uatm("I cannot send an order", "no order can be sent from it")
        assert self.speaker is not None  # (a sentence without one was refused just above)
        agent = orders.order_addressee(self, utterance, clauses, through)
        self._addressed = agent
        number = len(self.orders) + 1
        turn = self.turn + 1
        origins = [Origin(turn, utterance.text, c.span) for c in clauses]
        facts = order_facts(number, self.now, self.speaker, clauses, origins, agent)
        reasoner = self._reasoner()
        self._dirty = True  # until the order is kept
        model = reasoner.order(number, self.now, facts)
        proposals, routes = orders.proposals(
            self, model, number, Origin(turn, utterance.text, Span(0, len(utterance.text)))
        )
        model = reasoner.decide(number, self.now, proposals)
        self.last_model = model
        given = {
            k: c.route
            for k, c in enumerate(clauses, start=1)
            if isinstance(c, (DetourRoute, ChangeRoute))
        }
        decision = read_decision(model, number, routes, given)
        reply = orders.order_reply(self, utterance, clauses, decision, through)
        outcome = {
            number: (tuple(r.agent for r in decision.reroutes), decision.pending),
            **self._outcomes(),
        }
        said = messages(reasoner.fresh, self.now, outcome)  # the order's messages
        reply = replace(reply, extra={**reply.extra, "messages": [m.to_json() for m in said]})
        given_facts = [*facts, *proposals]
        if decision.refused:
            reply = orders.unable(self, reply, model, number, given_facts)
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
        self.world_.keep(order)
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
        self.world_.keep(order, confirmed_by=self)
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
        order = self.world_.take_back()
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


#: The handler of each sentence kind (given the session and the utterance: a method
#: of ``Session``, which passes the clause on to the function of its kind's module,
#: or that function itself), by the type of the sentence's first clause;
#: ``Session._dispatch`` chooses.
_HANDLERS: dict[type, Callable[[Session, Utterance], Reply]] = {
    Confirm: Session._on_confirm,
    SayAgain: Session._on_say_again,
    Acknowledge: Session._on_acknowledge,
    Undo: Session._on_undo,
    Help: Session._on_help,
    FollowUp: Session._on_follow_up,
    DoIt: whatif.do_it,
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
