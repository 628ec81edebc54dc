"""The parse tree made the frozen dataclasses of ``assistant.language.clauses``.

``_Build`` is lark's ``Transformer`` (``@v_args(inline=True, meta=True)``), one
method per rule of the grammar.  Every clause carries the ``Span`` of its own
words: offsets into the original text.  A number out of range
(``grammar.MAX_ID``) is refused at its word (``_BadNumber``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from lark import Token, Transformer, v_args
from lark.tree import Meta

from assistant.language.clauses import (
    Acknowledge,
    Addressee,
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
from assistant.language.grammar import _NUMBER_WORDS, MAX_ID


class _BadNumber(Exception):
    """A number that is no id; raised inside the transformer."""

    def __init__(self, token: Token, message: str, kind: str) -> None:
        super().__init__(message)
        self.token = token
        self.message = message
        self.kind = kind


def _span(meta: Meta) -> Span:
    return Span(meta.start_pos, meta.end_pos)


def _number(token: Token, kind: str, least: int = 1) -> int:
    """The number a token spells; checks its size before converting it."""
    digits = str(token).lstrip("0")
    if len(digits) > len(str(MAX_ID)) or (digits and int(digits) > MAX_ID):
        shown = str(token) if len(token) <= 20 else f"{token[:12]}... ({len(token)} digits)"
        what = "ids go" if least else "numbers go"
        raise _BadNumber(token, f"the number {shown} is too large: {what} up to {MAX_ID}", kind)
    if not digits and least:
        raise _BadNumber(token, f"{token} is not an id: ids start at 1", kind)
    return int(digits or "0")


@dataclass(frozen=True)
class _Between:
    """``between vp2 and vp3``: a corridor named without its direction."""

    one: int
    other: int


#: The state or place of ``AskAgents``: its name, its vertiports, and whether its
#: corridor was named ``between`` two vertiports.
_Place = tuple[str, tuple[int, ...], bool]


def _corridor_of(parts: tuple[Any, ...]) -> tuple[tuple[int, int, bool], tuple[Any, ...]]:
    """The corridor that opens ``parts`` (two vertiports, or a ``_Between``):
    from, to, and whether it was named either way; then the parts after it."""
    if isinstance(parts[0], _Between):
        return (parts[0].one, parts[0].other, True), parts[1:]
    return (parts[0], parts[1], False), parts[2:]


def _negated(children: tuple[Any, ...]) -> tuple[tuple[int, ...], bool]:
    """The ids among a rule's children, in order, and whether a NOT is among them
    (before or after its subject: ``_agent_not`` in the grammar)."""
    ids = tuple(c for c in children if isinstance(c, int))
    return ids, any(isinstance(c, Token) and c.type == "NOT" for c in children)


@dataclass(frozen=True)
class _Asked:
    """A sentence said as a question (the rule ``asked``), while it is built."""

    sentence: Any


@dataclass(frozen=True)
class _Corrected:
    """An order said after ``correction,`` (the rule ``correction``), while it is built."""

    sentence: Any


def _spoken_value(words: Iterable[str]) -> str:
    """The digits a spoken number says: ``one zero`` 10, ``niner`` 9, ``twelve`` 12
    (a word for more than nine stands alone or ends the number)."""
    return "".join(str(_NUMBER_WORDS[w.lower()]) for w in words)


@v_args(inline=True, meta=True)
class _Build(Transformer[Token, Utterance]):
    """Parse tree to ``Utterance``: one method per rule of the grammar."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text

    def start(self, meta: Meta, sentence: Any) -> Utterance:
        corrected = isinstance(sentence, _Corrected)
        if corrected:
            sentence = sentence.sentence
        asked = isinstance(sentence, _Asked)
        if asked:
            sentence = sentence.sentence
        if isinstance(sentence, tuple):
            addressee, clauses = sentence
            return Utterance(self.text, addressee, clauses, asked, corrected)
        return Utterance(self.text, None, (sentence,), asked, corrected)

    def asked(self, meta: Meta, sentence: Any) -> _Asked:
        return _Asked(sentence)

    def correction(self, meta: Meta, sentence: Any) -> _Corrected:
        return _Corrected(sentence)

    def spoken(self, meta: Meta, *words: Token) -> Token:
        first, last = words[0], words[-1]
        return Token("INT", _spoken_value(words), first.start_pos, end_pos=last.end_pos)

    # names and numbers
    def agent(self, meta: Meta, number: Token) -> int:
        return _number(number, "agent")

    def uatm(self, meta: Meta, number: Token) -> int:
        return _number(number, "uatm")

    def vp(self, meta: Meta, number: Token) -> int:
        return _number(number, "vp")

    def heading(self, meta: Meta, vp: int) -> int:
        return vp

    def detail(self, meta: Meta) -> bool:
        return True

    def route(self, meta: Meta, *vps: int) -> tuple[int, ...]:
        return vps

    # statements and questions
    def identify(self, meta: Meta, vp: int) -> Identify:
        return Identify(vp, _span(meta))

    def ask_covered(
        self, meta: Meta, heading_to: int | None, negation: Token | None, uatm: int
    ) -> AskCovered:
        return AskCovered(uatm, negation is not None, heading_to, _span(meta))

    def ask_covers(self, meta: Meta, heading_to: int | None, *rest: Any) -> AskCovered:
        (uatm,), negated = _negated(rest)
        return AskCovered(uatm, negated, heading_to, _span(meta))

    def ask_covering(self, meta: Meta, agent: int) -> AskCovering:
        return AskCovering(agent, _span(meta))

    def between(self, meta: Meta, one: int, other: int) -> _Between:
        return _Between(one, other)

    def ask_corridor(self, meta: Meta, *parts: Any) -> AskCorridor:
        (frm, to, either), (closed,) = _corridor_of(parts)
        return AskCorridor(frm, to, closed, _span(meta), either)

    def closed_word(self, meta: Meta) -> bool:
        return True

    def open_word(self, meta: Meta) -> bool:
        return False

    def ask_where(self, meta: Meta, agent: int) -> AskWhere:
        return AskWhere(agent, _span(meta))

    def ask_route(self, meta: Meta, agent: int) -> AskRoute:
        return AskRoute(agent, _span(meta))

    # shift questions
    def ask_agents(self, meta: Meta, *parts: Any) -> AskAgents:
        count = any(p is True for p in parts)
        state, vps, either = next(p for p in parts if isinstance(p, tuple))
        return AskAgents(state, vps, count, _span(meta), either)

    def how_many(self, meta: Meta) -> bool:
        return True

    def holding(self, meta: Meta) -> _Place:
        return "holding", (), False

    def waiting_takeoff(self, meta: Meta) -> _Place:
        return "waiting_takeoff", (), False

    def waiting_landing(self, meta: Meta) -> _Place:
        return "waiting_landing", (), False

    def in_corridor(self, meta: Meta, *parts: Any) -> _Place:
        (frm, to, either), _ = _corridor_of(parts)
        return "in_corridor", (frm, to), either

    def heading_to(self, meta: Meta, vp: int) -> _Place:
        return "heading", (vp,), False

    def at_vp(self, meta: Meta, vp: int) -> _Place:
        return "at", (vp,), False

    def ask_covering_place(self, meta: Meta, *parts: Any) -> AskCoveringPlace:
        if len(parts) == 1:
            return AskCoveringPlace(parts[0], None, None, _span(meta))
        waypoint, frm, to = parts
        at = _number(waypoint, "waypoint", least=0)
        return AskCoveringPlace(None, at, (frm, to), _span(meta))

    def ask_reach(self, meta: Meta, agent: int) -> AskReach:
        return AskReach(agent, _span(meta))

    def ask_step(self, meta: Meta) -> AskStep:
        return AskStep(_span(meta))

    def ask_when(self, meta: Meta, agent: int, vp: int | None = None) -> AskWhen:
        return AskWhen(agent, vp, _span(meta))

    def what_if(self, meta: Meta, clause: Clause) -> Clause:
        return clause

    def what_if_congested(self, meta: Meta, *parts: Any) -> WhatIfCongested:
        (frm, to, either), _ = _corridor_of(parts)
        return WhatIfCongested(frm, to, _span(meta), either)

    def what_if_rerouted(self, meta: Meta, agent: int, via: int) -> WhatIfRerouted:
        return WhatIfRerouted(agent, via, _span(meta))

    def do_it(self, meta: Meta) -> DoIt:
        return DoIt(_span(meta))

    def ask_orders(self, meta: Meta) -> AskOrders:
        return AskOrders(_span(meta))

    def ask_closed(self, meta: Meta, closed: bool) -> AskClosed:
        return AskClosed(_span(meta))

    # why questions
    def why_rerouted(self, meta: Meta, *rest: Any) -> WhyRerouted:
        (agent,), negated = _negated(rest[:-1])
        return WhyRerouted(agent, negated, bool(rest[-1]), _span(meta))

    def why_covered(self, meta: Meta, *rest: Any) -> WhyCovered:
        (agent, uatm), negated = _negated(rest[:-1])
        return WhyCovered(agent, uatm, negated, bool(rest[-1]), _span(meta))

    def why_covers(self, meta: Meta, *rest: Any) -> WhyCovered:
        (uatm, agent), negated = _negated(rest[:-1])
        return WhyCovered(agent, uatm, negated, bool(rest[-1]), _span(meta))

    def why_relayed(self, meta: Meta, uatm: int, agent: int, detail: bool | None) -> WhyRelayed:
        return WhyRelayed(uatm, agent, bool(detail), _span(meta))

    def why_reached(self, meta: Meta, *rest: Any) -> WhyReached:
        (uatm, agent), negated = _negated(rest[:-1])
        return WhyReached(uatm, agent, negated, bool(rest[-1]), _span(meta))

    def why_delivered(
        self, meta: Meta, agent: int, step: Token | None, detail: bool | None
    ) -> WhyDelivered:
        return WhyDelivered(
            agent,
            _number(step, "step", least=0) if step is not None else None,
            bool(detail),
            _span(meta),
        )

    def why_last(self, meta: Meta, detail: bool | None) -> WhyLast:
        return WhyLast(bool(detail), _span(meta))

    # reports and orders
    # the callsign first or last: the one id among the clauses
    def to_uatm(self, meta: Meta, *children: Any) -> tuple[Addressee, tuple[Clause, ...]]:
        (uatm,) = (c for c in children if isinstance(c, int))
        return UatmRef(uatm), tuple(c for c in children if not isinstance(c, int))

    def to_agent(self, meta: Meta, *children: Any) -> tuple[Addressee, tuple[Clause, ...]]:
        (agent,) = (c for c in children if isinstance(c, int))
        return AgentRef(agent), tuple(c for c in children if not isinstance(c, int))

    def report_congested(self, meta: Meta, *parts: Any) -> ReportCongested:
        (frm, to, either), _ = _corridor_of(parts)
        return ReportCongested(frm, to, _span(meta), either)

    def report_clear(self, meta: Meta, *parts: Any) -> ReportClear:
        (frm, to, either), _ = _corridor_of(parts)
        return ReportClear(frm, to, _span(meta), either)

    def detour(self, meta: Meta, target: int, via: int, *more: int) -> DetourVia | DetourRoute:
        if more:
            return DetourRoute(target, (via, *more), _span(meta))
        return DetourVia(target, via, _span(meta))

    def change_route(self, meta: Meta, route: tuple[int, ...]) -> ChangeRoute:
        return ChangeRoute(route, _span(meta))

    def direct_to(self, meta: Meta, vp: int) -> DirectTo:
        return DirectTo(vp, _span(meta))

    def expect(self, meta: Meta, what: tuple[str, int | None]) -> Expect:
        return Expect(what[0], what[1], _span(meta))

    def expect_landing(self, meta: Meta, vp: int | None) -> tuple[str, int | None]:
        return "landing", vp

    def expect_takeoff(self, meta: Meta) -> tuple[str, int | None]:
        return "takeoff", None

    def expect_route(self, meta: Meta) -> tuple[str, int | None]:
        return "route", None

    def expect_clearance(self, meta: Meta) -> tuple[str, int | None]:
        return "clearance", None

    def cleared_takeoff(self, meta: Meta) -> ClearedTakeoff:
        return ClearedTakeoff(_span(meta))

    def cleared_landing(self, meta: Meta, vp: int) -> ClearedLanding:
        return ClearedLanding(vp, _span(meta))

    def hold(self, meta: Meta, *rest: Token | None) -> Hold:
        waypoint = rest[0] if rest else None
        at = None if waypoint is None else _number(waypoint, "waypoint", least=0)
        return Hold(at, _span(meta))

    def resume(self, meta: Meta) -> Resume:
        return Resume(_span(meta))

    # time
    def next_step(self, meta: Meta) -> NextStep:
        return NextStep(_span(meta))

    def run_to(self, meta: Meta, step: Token) -> RunTo:
        return RunTo(_number(step, "step", least=0), _span(meta))

    def run_until(self, meta: Meta, agent: int) -> RunUntilLands:
        return RunUntilLands(agent, _span(meta))

    def show_messages(self, meta: Meta, step: Token | None) -> ShowMessages:
        at = None if step is None else _number(step, "step", least=0)
        return ShowMessages(at, _span(meta))

    # the conversation
    def say_again(self, meta: Meta) -> SayAgain:
        return SayAgain(_span(meta))

    def undo(self, meta: Meta) -> Undo:
        return Undo(_span(meta))

    def help(self, meta: Meta, topic: str | None) -> Help:
        return Help(_span(meta), topic)

    def topic(self, meta: Meta) -> str:
        return self.text[meta.start_pos : meta.end_pos].lower()

    def confirm_yes(self, meta: Meta) -> Confirm:
        return Confirm(True, _span(meta))

    def confirm_no(self, meta: Meta) -> Confirm:
        return Confirm(False, _span(meta))

    def acknowledge(self, meta: Meta) -> Acknowledge:
        said = self.text[meta.start_pos : meta.end_pos].lower()
        return Acknowledge(said.startswith("stand"), _span(meta))

    def follow_agent(self, meta: Meta, agent: int) -> FollowUp:
        return FollowUp(agent, None, None, _span(meta))

    def follow_uatm(self, meta: Meta, uatm: int) -> FollowUp:
        return FollowUp(None, uatm, None, _span(meta))

    def follow_vp(self, meta: Meta, vp: int) -> FollowUp:
        return FollowUp(None, None, vp, _span(meta))
