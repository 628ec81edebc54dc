"""The handlers of the questions: coverage, where and route, corridors, the
shift questions (agents, places, reach, steps, when, orders, closures), and an
order or time command said as a question, answered instead. A question never acts.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from clingo import Function, Symbol

from assistant.core.errors import InputError
from assistant.dialogue.kinds import CORRIDOR_CLAUSES, ORDER_CLAUSES, TIME_CLAUSES, Shift
from assistant.dialogue.phrasing import chain
from assistant.dialogue.reply import ANSWER, Reply
from assistant.dialogue.why import (
    NO_ANSWER,
    Answered,
    answers_of,
    plan_of,
    position_of,
    reached_by,
    relay_path,
    shown_by,
    why_asked,
    why_fact,
)
from assistant.language import english as en
from assistant.language.clauses import (
    AskAgents,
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
    Confirm,
    DoIt,
    Identify,
    ReportCongested,
    Undo,
    Utterance,
)
from assistant.language.parse import statement_of
from assistant.world.facts import Origin, fn, query_form
from assistant.world.model import Model

if TYPE_CHECKING:
    from assistant.dialogue.session import Session


#: How an ``AskAgents`` question says its state or place.
_AGENT_STATES = {
    "holding": "holding",
    "waiting_takeoff": "waiting for take-off",
    "waiting_landing": "waiting to land",
    "in_corridor": "in the corridor from vp{} to vp{}",
    "heading": "heading to vp{}",
    "at": "at vp{}",
}


_NO_CLOSURE = "No order has been given, so no corridor is closed: there is nothing to explain."


def ask_covered(session: Session, utterance: Utterance, clause: AskCovered) -> Reply:
    origin = Origin(session.turn + 1, utterance.text, clause.span)
    form = query_form(clause)
    q, model = session._query(form, origin)
    ids = tuple(sorted(a for (n, a) in model.rows("answer", 2) if n == q))
    session._commit_turn()
    m, group = clause.uatm, ""
    if clause.heading_to is not None:
        group = f" heading to vp{clause.heading_to}"
    if not ids and (clause.negated or group) and not _any_flying(session, model, clause.heading_to):
        # Nobody to cover or not: say so, not "every flying agent is covered".
        text = f"No flying agent is heading to vp{clause.heading_to}."
        if clause.heading_to is None:
            text = f"No agent is flying at step {session.now}."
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
    session._why_next = why_asked(form, origin, text, answers_of) if ids else NO_ANSWER
    return Reply(input=utterance.text, ok=True, kind=ANSWER, text=text, agents=ids)


def _any_flying(session: Session, model: Model, heading_to: int | None) -> bool:
    """Whether some agent flies now (heading to ``heading_to``, when given)."""
    last = len(session.orders)
    return any(
        fn("flying", a, session.now) in model
        and (heading_to is None or fn("target", last, a, heading_to) in model)
        for a in session.scenario.agents
    )


def ask_where(session: Session, utterance: Utterance, clause: AskWhere) -> Reply:
    """``Where is agent A?``; ``Why?`` then asks it again (``why_asked``)."""
    reply = _where(session, utterance, clause)
    origin = Origin(session.turn, utterance.text, clause.span)
    session._why_next = why_asked(fn("where", clause.agent), origin, reply.text, position_of)
    return reply


def _where(session: Session, utterance: Utterance, clause: AskWhere) -> Reply:
    a = clause.agent
    origin = Origin(session.turn + 1, utterance.text, clause.span)
    q, model = session._query(fn("where", a), origin)
    session._commit_turn()
    rows = [r[1:] for r in model.rows("position", 5) if r[0] == q]
    if not rows:
        t = session.now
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
        text = f"Agent {a} is not flying: it has no position at step {session.now}."
        return Reply(utterance.text, True, ANSWER, text, extra={"position": None})
    _, u, v, p = rows[0]
    text = f"Agent {a} is at waypoint {p} of {en.corridor(u, v)} at step {session.now}."
    position = {"agent": a, "step": session.now, "corridor": [u, v], "waypoint": p}
    return Reply(utterance.text, True, ANSWER, text, extra={"position": position})


def ask_route(session: Session, utterance: Utterance, clause: AskRoute) -> Reply:
    """``What is agent A's route?``; ``Why?`` then asks it again (``why_asked``)."""
    reply = _route(session, utterance, clause)
    origin = Origin(session.turn, utterance.text, clause.span)
    session._why_next = why_asked(fn("route", clause.agent), origin, reply.text, plan_of)
    return reply


def _route(session: Session, utterance: Utterance, clause: AskRoute) -> Reply:
    a = clause.agent
    origin = Origin(session.turn + 1, utterance.text, clause.span)
    q, model = session._query(fn("route", a), origin)
    session._commit_turn()
    legs = {(u, v) for (n, b, u, v) in model.rows("current_plan", 4) if n == q and b == a}
    stops = chain(legs)
    if not stops:
        return Reply(utterance.text, True, ANSWER, f"Agent {a} has no route.", extra={"route": []})
    changed = [
        o.decision.step for o in session.orders if any(r.agent == a for r in o.decision.reroutes)
    ]
    since = f", since step {changed[-1]}" if changed else ""
    text = f"Agent {a}'s route is {en.route(stops)}{since}."
    return Reply(utterance.text, True, ANSWER, text, extra={"route": list(stops)})


def _corridor_state(session: Session, frm: int, to: int) -> tuple[bool, Symbol | None, str]:
    """Whether the corridor ``frm -> to`` is closed by the orders in force, the
    atom that says so (``closed/3`` of the last order kept; None before any
    order), and a sentence saying it."""
    said = en.capital(en.corridor(frm, to))
    if not session.orders:
        return False, None, f"{said} is open; no order has been given"
    atom = fn("closed", session.orders[-1].number, frm, to)
    if atom not in session.state_model():
        return False, atom, f"{said} is open; no order in force closes it"
    since = session.orders[-1]
    for o in reversed(session.orders):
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


def ask_corridor(session: Session, utterance: Utterance, clause: AskCorridor) -> Reply:
    """``Is the corridor from vp2 to vp3 still congested?``: whether an order in
    force closes it (a report of congestion not cleared since)."""
    closed, atom, said = _corridor_state(session, clause.frm, clause.to)
    session._commit_turn()
    answer = "Yes" if closed == clause.closed else "No"
    reply = Reply(
        utterance.text,
        True,
        ANSWER,
        f"{answer}: {said[0].lower()}{said[1:]}.",
        extra={"corridor": [clause.frm, clause.to], "closed": closed},
    )
    session._why_next = why_fact(
        reply.text, (atom,) if atom is not None else (), closed, _NO_CLOSURE
    )
    return reply


def ask_covering(session: Session, utterance: Utterance, clause: AskCovering) -> Reply:
    """``Which UATM covers agent 3?``: the UATMs covering it now (``covers/3``,
    the atom every coverage answer reads)."""
    a, t = clause.agent, session.now
    model = session.state_model()
    ids = sorted(m for (m, b, u) in model.rows("covers", 3) if b == a and u == t)
    session._commit_turn()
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
    session._why_next = why_fact(reply.text, atoms, bool(ids), "")
    return reply


def ask_shift(
    session: Session,
    utterance: Utterance,
    clause: Shift,
) -> Reply:
    """The shift questions: each asked as ``query(Q, Form)`` of
    encodings/questions.lp, answered from its atoms and explained by ``Why?``
    from them (``why_asked``: the question asked again)."""
    origin = Origin(session.turn + 1, utterance.text, clause.span)
    form, answered = _shift_form(session, clause)
    q, model = session._query(form, origin)
    text, extra, agents = _shift_answer(session, clause, q, model)
    session._commit_turn()
    session._why_next = why_asked(form, origin, text, answered)
    return Reply(utterance.text, True, ANSWER, text, agents=agents, extra=extra)


def _shift_form(session: Session, clause: Shift) -> tuple[Symbol, Answered]:
    """The form of a shift question's ``query/2`` and what its ``Why?`` explains."""
    if isinstance(clause, AskAgents):
        return fn(clause.state, *clause.vps), answers_of
    if isinstance(clause, AskCoveringPlace):
        if clause.corridor is not None:
            u, v = clause.corridor
            _waypoint_exists(session, u, v, clause.waypoint or 0)
            form = fn("covers_wp", u, v, clause.waypoint or 0)
        else:
            form = fn("covers_vp", clause.vp or 0)
        return form, shown_by("covering", [], "No UATM covers it, so there is nothing to explain.")
    if isinstance(clause, AskReach):
        through = session._speakers_uatm()
        return fn("reach", through, clause.agent), reached_by(through)
    if isinstance(clause, AskStep):
        return Function("step"), shown_by("current_step", [])
    if isinstance(clause, AskWhen):
        return fn("when", clause.agent, _when_to(session, clause)), shown_by(
            "eta", [], "I made no prediction, so there is nothing to explain."
        )
    if isinstance(clause, AskOrders):
        return Function("orders"), shown_by(
            "standing", [], "No order stands, so there is nothing to explain."
        )
    return Function("closed"), shown_by(
        "closed_now", [], "No corridor is closed, so there is nothing to explain."
    )


def _when_to(session: Session, clause: AskWhen) -> int:
    """The vertiport ``When will agent A ...?`` asks about: the one named, or
    the end of its plan in force (0 when it has none)."""
    if clause.vp is not None:
        return clause.vp
    last = len(session.orders)
    ends = [
        g for (r, a, g) in session.state_model().rows("target", 3) if (r, a) == (last, clause.agent)
    ]
    return ends[0] if ends else 0


def _when_answer(
    session: Session, clause: AskWhen, etas: list[tuple[int, ...]], model: Model
) -> tuple[str, dict[str, Any], tuple[int, ...] | None]:
    """When agent A reaches a vertiport: a prediction (``eta/4``), or where
    it is when none can be made (on the ground, waiting to land, landed)."""
    a, t, v = clause.agent, session.now, _when_to(session, clause)
    land = clause.vp is None
    extra: dict[str, Any] = {"agent": a, "vertiport": v or None, "step": None}
    state = _agent_state(session, a, t)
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


def _waypoint_exists(session: Session, u: int, v: int, p: int) -> None:
    """A waypoint asked about must be one of its corridor's (``wp/3``)."""
    points = sorted(r[2] for r in session.state_model().rows("wp", 3) if r[:2] == (u, v))
    if p not in points:
        raise InputError(
            f"the corridor from vp{u} to vp{v} has no waypoint {p} "
            f"(its waypoints: {en.ranges(points)})"
        )


def _shift_answer(
    session: Session,
    clause: Shift,
    q: int,
    model: Model,
) -> tuple[str, dict[str, Any], tuple[int, ...] | None]:
    """A shift question's answer: its text, its JSON fields and its agents."""
    t = session.now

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
        return _reach_answer(session, clause.agent, [m for (m,) in of("reaches", 2)], model)
    if isinstance(clause, AskStep):
        step = next((s for (s,) in of("current_step", 2)), t)
        return f"It is step {step}.", {"step": step}, None
    if isinstance(clause, AskWhen):
        return _when_answer(session, clause, [r for r in of("eta", 4)], model)
    if isinstance(clause, AskOrders):
        standing: dict[int, int] = {r: t for (r, t) in of("standing", 3)}
        kept = [o for o in session.orders if o.number in standing]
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
        why = "no order has been given" if not session.orders else "no order in force closes one"
        return f"No corridor is closed; {why}.", {"closed": []}, None
    lines = [_corridor_state(session, u, v)[2] + "." for (u, v) in corridors]
    return "\n".join(lines), {"closed": [list(c) for c in corridors]}, None


def _reach_answer(
    session: Session, a: int, ids: list[int], model: Model
) -> tuple[str, dict[str, Any], tuple[int, ...] | None]:
    """Who can reach agent ``a`` now and through whom: each covering UATM the
    speaker's UATM reaches, with the path of ``next_hop/3`` to it."""
    t, through = session.now, session._speakers_uatm()
    paths = {m: relay_path(model, through, m) for m in ids}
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


def asked(session: Session, utterance: Utterance) -> Reply:
    """An order, a time command or a statement said as a question
    (``Utterance.asked``): nothing is done; answered where it can be, with the
    sentence that would do it."""
    answers: list[str] = []
    corridors: list[dict[str, object]] = []
    for c in utterance.clauses:
        if isinstance(c, CORRIDOR_CLAUSES):
            closed, _, said = _corridor_state(session, c.frm, c.to)
            answers.append(said)
            corridors.append({"corridor": [c.frm, c.to], "closed": closed})
        elif isinstance(c, TIME_CLAUSES):
            answers.append(f"It is step {session.now}")
        elif isinstance(c, Identify):
            who = f"vp{session.speaker}" if session.speaker is not None else None
            answers.append(
                f"You speak as the manager of {who}" if who else "I do not know who is speaking"
            )
        elif isinstance(c, Confirm) and session.pending is not None:
            answers.append(f"Order {session.pending[0].number} waits for your readback")
        elif isinstance(c, Confirm):
            answers.append("No order waits for a readback")
        elif isinstance(c, DoIt):
            answers.append(
                f"The last what-if was: {session._what_if}"
                if session._what_if
                else "No what-if has been asked"
            )
        elif isinstance(c, Undo):
            answers.append(
                f"The last order kept is order {session.orders[-1].number}"
                if session.orders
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
    session._commit_turn()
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
    if len(corridor) == 1 and session.orders:
        c = corridor[0]
        atom = fn("closed", session.orders[-1].number, c.frm, c.to)
        session._why_next = why_fact(reply.text, (atom,), bool(corridors[0]["closed"]), "")
    else:
        instead = _NO_CLOSURE if corridor else "Nothing was done, so there is nothing to explain."
        session._why_next = instead
    return reply


def _agent_state(session: Session, a: int, t: int) -> tuple[str, int] | None:
    """Where agent ``a`` is at step ``t`` when not in the air: (state, vertiport)."""
    model = session.reasoner.model()
    for name in ("landed", "arrived", "waiting"):
        for row in model.rows(name, 3):
            if row[0] == a and row[1] == t:
                return name, row[2]
    return None
