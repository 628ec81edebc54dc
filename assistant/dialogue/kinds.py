"""The kinds of clause, as the conversation tells them apart: which order, which
move time, which act (and are answered instead when said as a question).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from assistant.language.clauses import (
    AskAgents,
    AskClosed,
    AskCoveringPlace,
    AskOrders,
    AskReach,
    AskStep,
    AskWhen,
    ChangeRoute,
    ClearedLanding,
    ClearedTakeoff,
    Confirm,
    DetourRoute,
    DetourVia,
    DirectTo,
    DoIt,
    Hold,
    Identify,
    NextStep,
    ReportClear,
    ReportCongested,
    Resume,
    RunTo,
    RunUntilLands,
    Undo,
    WhyCovered,
    WhyDelivered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)

if TYPE_CHECKING:
    pass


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


#: Orders that give agents new routes.
ROUTE_CLAUSES = (ReportCongested, DetourVia, DetourRoute, ChangeRoute)


#: Orders addressed to one agent.
AGENT_CLAUSES = (ChangeRoute, ClearedTakeoff, ClearedLanding, Hold, Resume)


#: Orders about a corridor, addressed to the speaker's UATM.
CORRIDOR_CLAUSES = (ReportCongested, ReportClear)


TIME_CLAUSES = (NextStep, RunTo, RunUntilLands)


#: The shift questions (``questions.ask_shift``), each a ``query/2`` of encodings/questions.lp.
SHIFT_CLAUSES = (AskAgents, AskCoveringPlace, AskReach, AskStep, AskWhen, AskOrders, AskClosed)


#: A shift question.
Shift = AskAgents | AskCoveringPlace | AskReach | AskStep | AskWhen | AskOrders | AskClosed


WHY_CLAUSES = (WhyRerouted, WhyCovered, WhyRelayed, WhyReached, WhyDelivered, WhyLast)


#: Clauses that act: said as a question (``Utterance.asked``), they are answered instead.
ACTING_CLAUSES = (*ORDER_CLAUSES, *TIME_CLAUSES, DirectTo, Identify, Undo, Confirm, DoIt)
