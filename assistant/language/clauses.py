"""The meaning of the manager's sentences: frozen dataclasses built by the parser.

This module is the contract between the parse stage (``assistant.language.parse``) and
the stages after it (``assistant.world.facts``, ``assistant.dialogue.session``).  Every clause
carries the span of the words it was built from, so that a fact made from a
sentence can always be traced back to the manager's own words.

Identifiers are plain ``int`` (vertiport 3 is ``3``, UATM 1 is ``1``); whether
they exist in the scenario is checked later, against the scenario.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Span:
    """Character offsets ``[start, end)`` of some words in the sentence."""

    start: int
    end: int

    def of(self, text: str) -> str:
        """The words this span covers in ``text``."""
        return text[self.start : self.end]


@dataclass(frozen=True)
class UatmRef:
    """An addressee or subject that is a UATM: ``UATM 1``."""

    id: int


@dataclass(frozen=True)
class AgentRef:
    """An addressee or subject that is an agent: ``Agent 3``."""

    id: int


Addressee = UatmRef | AgentRef


# --- Statements -------------------------------------------------------------


@dataclass(frozen=True)
class Identify:
    """``This is the manager of vp3.``: the speaker says who they are."""

    vp: int
    span: Span


# --- Questions ---------------------------------------------------------------


@dataclass(frozen=True)
class AskCovered:
    """``Which agents [heading to vpG] are [not] covered by UATM n?``"""

    uatm: int
    negated: bool
    heading_to: int | None
    span: Span


@dataclass(frozen=True)
class AskWhere:
    """``Where is agent 3?``"""

    agent: int
    span: Span


@dataclass(frozen=True)
class AskRoute:
    """``What is the route of agent 3?``"""

    agent: int
    span: Span


@dataclass(frozen=True)
class AskCovering:
    """``Which UATM covers agent 3?``: the UATMs that cover an agent now."""

    agent: int
    span: Span


@dataclass(frozen=True)
class AskCorridor:
    """``Is the corridor from vp2 to vp3 (still) congested?`` (``closed`` True:
    asked whether it is closed, said ``congested`` or ``closed``; False: whether
    it is open, said ``clear`` or ``open``). Answered from the orders kept."""

    frm: int
    to: int
    closed: bool
    span: Span
    #: said ``between vp2 and vp3``: which way is the scenario's (the session decides)
    either_way: bool = False


# --- Shift questions (answered by encodings/questions.lp) --------------------


@dataclass(frozen=True)
class AskAgents:
    """``Which agents are holding?``, ``How many agents are waiting to land?``:
    the agents in one state or place now. ``state``: ``holding``,
    ``waiting_takeoff``, ``waiting_landing``, ``in_corridor`` (``vps``: the
    corridor's two ends), ``heading`` or ``at`` (``vps``: the vertiport);
    ``count``: asked how many."""

    state: str
    vps: tuple[int, ...]
    count: bool
    span: Span
    #: said ``between vp2 and vp3``: which way is the scenario's (the session decides)
    either_way: bool = False


@dataclass(frozen=True)
class AskCoveringPlace:
    """``Which UATM covers vp3?`` (``corridor`` None) or ``Which UATM covers
    waypoint 9 of the corridor from vp2 to vp3?`` (``vp`` is then the
    waypoint, ``corridor`` its corridor)."""

    vp: int | None
    waypoint: int | None
    corridor: tuple[int, int] | None
    span: Span


@dataclass(frozen=True)
class AskReach:
    """``Which UATMs can reach agent 3?``: the UATMs covering it that the
    speaker's UATM can reach over the links, each with its relay path."""

    agent: int
    span: Span


@dataclass(frozen=True)
class AskStep:
    """``What step is it?``"""

    span: Span


@dataclass(frozen=True)
class AskWhen:
    """``When will agent 3 land?`` (``vp`` None: at the end of its plan) /
    ``When will agent 3 reach vp2?``: a prediction from its plan and speed."""

    agent: int
    vp: int | None
    span: Span


@dataclass(frozen=True)
class AskOrders:
    """``What orders stand?``: the orders kept, numbered, with their turn."""

    span: Span


@dataclass(frozen=True)
class AskClosed:
    """``Which corridors are closed?`` / ``... congested?``: the corridors the
    orders in force close (the truth ``Is the corridor ... congested?`` reads)."""

    span: Span


@dataclass(frozen=True)
class WhatIfCongested:
    """``What if the corridor from vp2 to vp3 is congested?``: what the report
    would do, reasoned and not committed."""

    frm: int
    to: int
    span: Span
    #: said ``between vp2 and vp3``: which way is the scenario's (the session decides)
    either_way: bool = False


@dataclass(frozen=True)
class WhatIfRerouted:
    """``What if agent 3 is rerouted via vp7?``: what a new route via vp7 would
    do for that agent, reasoned and not committed."""

    agent: int
    via: int
    span: Span


@dataclass(frozen=True)
class DoIt:
    """``Do it.``: give the order the last what-if asked about (read back first)."""

    span: Span


# --- Reports and orders (addressed to a UATM or an agent) --------------------


@dataclass(frozen=True)
class ReportCongested:
    """``the corridor from vp2 to vp3 is congested``: closes the corridor and
    reroutes every agent whose remaining route uses it."""

    frm: int
    to: int
    span: Span
    #: said ``between vp2 and vp3``: which way is the scenario's (the session decides)
    either_way: bool = False


@dataclass(frozen=True)
class DetourVia:
    """``detour all agents heading to vp3 via vp7``."""

    target: int
    via: int
    span: Span


@dataclass(frozen=True)
class DetourRoute:
    """``detour all agents heading to vp3 via vp1, vp2, vp7, vp3``: a full route
    (two or more vertiports)."""

    target: int
    route: tuple[int, ...]
    span: Span


@dataclass(frozen=True)
class DirectTo:
    """``Agent 3, proceed direct vp7.``: a new route from the agent's corridor
    straight to vp7 and on to where it is heading; the session turns it into the
    ``ChangeRoute`` it reads back."""

    vp: int
    span: Span


@dataclass(frozen=True)
class Expect:
    """``Agent 2, expect landing at vp3.``: advice in ATC phraseology, which
    clears nothing. ``what``: ``landing`` (``vp`` where, if said), ``takeoff``,
    ``route`` or ``clearance``."""

    what: str
    vp: int | None
    span: Span


@dataclass(frozen=True)
class ChangeRoute:
    """``change your route to vp1, vp2, vp7, vp3`` (addressed to one agent)."""

    route: tuple[int, ...]
    span: Span


# --- Explanations (answered by assistant.explain.explainer) ----------------------------


@dataclass(frozen=True)
class WhyRerouted:
    """``Why was agent 3 [not] rerouted?``"""

    agent: int
    negated: bool
    detail: bool
    span: Span


@dataclass(frozen=True)
class WhyCovered:
    """``Why is agent 3 [not] covered by UATM 1?``"""

    agent: int
    uatm: int
    negated: bool
    detail: bool
    span: Span


@dataclass(frozen=True)
class WhyRelayed:
    """``Why did UATM 2 relay the new route to agent 3?``"""

    uatm: int
    agent: int
    detail: bool
    span: Span


@dataclass(frozen=True)
class WhyDelivered:
    """``Why was the route of agent 4 delivered only at step 5?`` (``step`` None: the last delivery)"""

    agent: int
    step: int | None
    detail: bool
    span: Span


@dataclass(frozen=True)
class WhyReached:
    """``Why did UATM 1 [not] reach agent 10?``"""

    uatm: int
    agent: int
    negated: bool
    detail: bool
    span: Span


@dataclass(frozen=True)
class WhyLast:
    """``Why?`` right after an answer: explain the last answer."""

    detail: bool
    span: Span


# --- Movement and the trip (addressed to an agent or a UATM) ------------------


@dataclass(frozen=True)
class ClearedTakeoff:
    """``Agent 5, cleared for take-off.``"""

    span: Span


@dataclass(frozen=True)
class ClearedLanding:
    """``Agent 2, cleared to land at vp3.``"""

    vp: int
    span: Span


@dataclass(frozen=True)
class Hold:
    """``Agent 4, hold.`` / ``Agent 4, hold at waypoint 9.``"""

    waypoint: int | None
    span: Span


@dataclass(frozen=True)
class Resume:
    """``Agent 4, resume.``"""

    span: Span


@dataclass(frozen=True)
class ReportClear:
    """``UATM 1, the corridor from vp2 to vp3 is clear.``: opens a closed corridor."""

    frm: int
    to: int
    span: Span
    #: said ``between vp2 and vp3``: which way is the scenario's (the session decides)
    either_way: bool = False


# --- Time --------------------------------------------------------------------


@dataclass(frozen=True)
class NextStep:
    """``Next step.``"""

    span: Span


@dataclass(frozen=True)
class RunTo:
    """``Run to step 8.``"""

    step: int
    span: Span


@dataclass(frozen=True)
class RunUntilLands:
    """``Run until agent 5 lands.``"""

    agent: int
    span: Span


@dataclass(frozen=True)
class ShowMessages:
    """``Show the messages of step 2.`` (``step`` None: ``Show the messages.``)"""

    step: int | None
    span: Span


# --- Conversation ------------------------------------------------------------


@dataclass(frozen=True)
class SayAgain:
    """``Say again``: repeat the last reply."""

    span: Span


@dataclass(frozen=True)
class Undo:
    """``Undo``: take back the last committed order."""

    span: Span


@dataclass(frozen=True)
class Help:
    """``Help``: the sentence forms; ``Help why``: those of one topic."""

    span: Span
    topic: str | None = None


@dataclass(frozen=True)
class Confirm:
    """``correct`` / ``affirm`` / ``yes`` (``yes=True``), ``negative`` / ``cancel`` (False)."""

    yes: bool
    span: Span


@dataclass(frozen=True)
class Acknowledge:
    """``Roger`` (heard) or ``Standby`` (wait; ``waiting=True``): commits nothing,
    and a readback waiting still waits."""

    waiting: bool
    span: Span


@dataclass(frozen=True)
class FollowUp:
    """``And agent 4?`` / ``What about UATM 2?`` / ``And vp5?``: the last question
    again with a new subject (exactly one of the three is set)."""

    agent: int | None
    uatm: int | None
    vp: int | None
    span: Span


ShiftQuestion = AskAgents | AskCoveringPlace | AskReach | AskStep | AskWhen | AskOrders | AskClosed
Question = AskCovered | AskWhere | AskRoute | AskCovering | AskCorridor | ShiftQuestion
Clearance = ClearedTakeoff | ClearedLanding | Hold | Resume | ReportClear
Order = ReportCongested | DetourVia | DetourRoute | ChangeRoute | Clearance
Time = NextStep | RunTo | RunUntilLands | ShowMessages
Conversation = SayAgain | Undo | Help | Confirm | FollowUp | Acknowledge | DoIt | Expect
Why = WhyRerouted | WhyCovered | WhyRelayed | WhyReached | WhyDelivered | WhyLast
Clause = Identify | Question | Order | DirectTo | Why | Clearance | Time | Conversation


@dataclass(frozen=True)
class Utterance:
    """One sentence of the manager: an optional addressee and its clauses.

    ``UATM 1, the corridor from vp2 to vp3 is congested; detour all agents
    heading to vp3 via vp7.`` has addressee ``UatmRef(1)`` and two clauses.
    Questions and statements have no addressee.

    ``asked``: the sentence ends in ``?`` or opens with ``what if``, ``can`` or
    ``will``: it is a question whatever its clauses, and nothing it says
    is done (``UATM 1, the corridor from vp2 to vp3 is congested?``).
    """

    text: str
    addressee: Addressee | None
    clauses: tuple[Clause, ...]
    asked: bool = False
    #: said after ``correction,``: it replaces the order read back.
    correction: bool = False
