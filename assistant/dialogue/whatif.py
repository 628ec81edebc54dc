"""What-if questions and ``Do it.``: the order a what-if reasons about, decided
and given back (nothing kept), and the same order given.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from assistant.core.errors import InputError
from assistant.dialogue.kinds import ORDER_CLAUSES
from assistant.dialogue.phrasing import instruction
from assistant.dialogue.reply import ANSWER, Reply
from assistant.language import english as en
from assistant.language.clauses import (
    ChangeRoute,
    ReportCongested,
    Utterance,
    WhatIfCongested,
    WhatIfRerouted,
)
from assistant.language.parse import parse
from assistant.world.routes import plan_route

if TYPE_CHECKING:
    from assistant.dialogue.session import Session


def _what_if_order(session: Session, clause: WhatIfCongested | WhatIfRerouted) -> str:
    """The order a what-if asks about, as the statement that gives it: the
    report to the speaker's UATM, or the agent's new route via the vertiport
    (its corridor, the shortest path on to the vertiport, then to its
    target, avoiding the corridors closed: as a detour via a vertiport)."""
    if session.speaker is None:
        raise InputError(
            "I do not know who is speaking, so I cannot say what your order would do",
            suggestion="This is the manager of vp3.",
        )
    through = session._speakers_uatm()
    if isinstance(clause, WhatIfCongested):
        return (
            f"UATM {through}, {instruction(ReportCongested(clause.frm, clause.to, clause.span))}."
        )
    change = ChangeRoute(route_via(session, clause.agent, clause.via), clause.span)
    return f"Agent {clause.agent}, {instruction(change)}."


def route_via(session: Session, a: int, w: int) -> tuple[int, ...]:
    """Agent ``a``'s new route via vertiport ``w``: its corridor, the shortest
    path on to ``w``, then on to its target, avoiding the corridors closed (as
    a detour via a vertiport plans it)."""
    model = session.state_model()
    where = [r for r in model.rows("pos", 5) if r[0] == a and r[1] == session.now]
    if not where:
        raise InputError(f"agent {a} is not flying, so it cannot be rerouted")
    _, _, u, v, _ = where[0]
    target = target_of(session, a)
    if target is None:
        raise InputError(f"agent {a} has no plan, so it cannot be rerouted")
    last = len(session.orders)
    closed = frozenset((x, y) for (r, x, y) in model.rows("closed", 3) if r == last)
    route = plan_route(session.network, (u, v), target, closed, None if w == target else w)
    if route is None:
        raise InputError(
            f"Unable: no route for agent {a} from {en.corridor(u, v)} via vp{w} to vp{target}"
            " avoids the closed corridors"
        )
    return route


def target_of(session: Session, a: int) -> int | None:
    """Where agent ``a``'s plan in force ends (``target/3``), if it has one."""
    last = len(session.orders)
    rows = session.state_model().rows("target", 3)
    return next((g for (r, b, g) in rows if (r, b) == (last, a)), None)


def what_if_reply(
    session: Session, utterance: Utterance, clause: WhatIfCongested | WhatIfRerouted
) -> Reply:
    """``What if ...?``: the order reasoned as a readback would (``_order``,
    which decides without committing), then given up: nothing changes.
    ``Why?`` explains the decision; ``Do it.`` gives the order."""
    statement = _what_if_order(session, clause)
    hypothetical = parse(statement)
    order_clauses = [c for c in hypothetical.clauses if isinstance(c, ORDER_CLAUSES)]
    session._check_names(hypothetical)
    confirming, session._confirming = session._confirming, True
    try:
        reply = session._order(hypothetical, order_clauses)
    finally:
        session._confirming = confirming
    why = session._why_next
    lead = f"If you said {statement!r}:"
    # Explained now, while the control holds the order; it is then given up.
    if callable(why):
        try:
            said, expl = why(session)
            session._why_next = lambda _: (f"{lead} {said}", expl)
        except InputError as error:
            session._why_next = error.message
    if session.pending is not None:
        decided = session.pending[1]
        session.pending = session._readback = None
    else:  # refused, or it would change nothing: not kept either
        decided = reply
    session._dirty = True
    session._what_if = statement if decided.ok else None
    session._commit_turn()
    then = " Say Do it. to give it." if decided.ok else ""
    text = f"{lead} {decided.text}\nNothing was done.{then}"
    extra = {**decided.extra, "what_if": statement, "asked": True, "pending": False}
    return replace(decided, input=utterance.text, kind=ANSWER, text=text, extra=extra)


def do_it(session: Session, utterance: Utterance) -> Reply:
    """``Do it.``: the order of the last what-if, given as if said as a
    statement: read back first where a person types (``confirm``: the chat,
    ``uatm ask --confirm``), committed with its readback shown otherwise."""
    if session._what_if is None:
        raise InputError(
            "there is no what-if to do: ask one first",
            suggestion="What if the corridor from vp2 to vp3 is congested?",
        )
    statement, session._what_if = session._what_if, None
    order = parse(statement)
    clauses = [c for c in order.clauses if isinstance(c, ORDER_CLAUSES)]
    reply = session._order(order, clauses)
    return replace(reply, input=utterance.text)
