"""``Why?``: what it says of each kind of reply (``WhyOf``), and the handlers of
the why questions (``Why was agent 3 rerouted?``, ``Why?``), each explained from
the model's own supports (``Session.explainer``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from clingo import Number, Symbol

from assistant.core.errors import InputError
from assistant.core.values import ANY, Atom
from assistant.dialogue.reply import EXPLANATION, Reply
from assistant.dialogue.world import CommittedOrder
from assistant.explain.explainer import Explainer, Explanation, numbered, tree_lines
from assistant.language.clauses import (
    Clause,
    Utterance,
    WhyCovered,
    WhyDelivered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from assistant.world.facts import Origin, fn
from assistant.world.model import Model

if TYPE_CHECKING:
    from assistant.dialogue.session import Session


#: What the lead sentence of a why or why-not states: ``fact`` (``rerouted``,
#: ``covered``, ``relayed``, ``reached``) and its ``agent``, ``uatm``, ``order``
#: or ``step`` (``explained`` adds ``holds``).
Claim = dict[str, int | str]


#: The facts of the order clauses that can give agents new routes.
_ROUTING = ("congested", "detour_via", "detour_route", "reroute_agent")


#: What ``Why?`` says of a reply: a function of the session that makes its
#: explanation (the lead line and the steps; it may raise ``InputError`` to say
#: in one line that there is nothing to explain), or that line itself. (The
#: function is given the session rather than holding it: no cycle keeps a
#: session and its controls alive.)
WhyOf = Callable[["Session"], tuple[str, Explanation]] | str


def why_messages(t: int) -> WhyOf:
    """``Why?`` of ``Show the messages of step T.``: why each was sent."""

    def why(session: Session) -> tuple[str, Explanation]:
        sent = [m for m in session.state_model().of("message", 4) if m.arguments[3] == Number(t)]
        if not sent:
            raise InputError(f"No messages were sent at step {t}, so there is nothing to explain.")
        return f"Messages of step {t}:", session.explainer().why(*sorted(sent))

    return why


def why_fact(lead: str, atoms: Sequence[Symbol], holds: bool, instead: str) -> WhyOf:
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


def why_asked(form: Symbol, origin: Origin, lead: str, answered: Answered) -> WhyOf:
    """``Why?`` of an answer: the question asked again (so that its facts are in
    the control as it stands) and its answer explained; ``lead``: the answer,
    the line before the steps."""

    def why(session: Session) -> tuple[str, Explanation]:
        q, model = session._query(form, origin)
        atoms, holds = answered(model, q, session.now)
        ex = session.explainer()
        return lead, ex.why(*atoms) if holds else ex.why_not(*atoms)

    return why


NO_ANSWER = "No agent answered that question, so there is nothing to explain."


def answers_of(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
    """The agents a coverage question found (none: nothing to explain)."""
    atoms: list[Atom] = [("answer", *r) for r in model.rows("answer", 2) if r[0] == q]
    if not atoms:
        raise InputError(NO_ANSWER)
    return atoms, True


def position_of(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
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


def plan_of(model: Model, q: int, now: int) -> tuple[list[Atom], bool]:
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


def shown_by(name: str, all_of: Sequence[int], none: str = "") -> Answered:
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


def reached_by(through: int) -> Answered:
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
            path = relay_path(model, through, m)
            atoms += [("next_hop", x, m, y) for x, y in zip(path, path[1:])]
        return atoms, True

    return answered


def relay_path(model: Model, frm: int, to: int) -> tuple[int, ...]:
    """The UATMs a message from ``frm`` to ``to`` passes (``next_hop/3``), both ends included."""
    nxt = {x: y for (x, m, y) in model.rows("next_hop", 3) if m == to}
    path = [frm]
    while path[-1] != to and path[-1] in nxt and len(path) <= len(nxt) + 1:
        path.append(nxt[path[-1]])
    return tuple(path)


def explained(
    session: Session,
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
        session._commit_turn()
    extra: dict[str, object] = {
        "steps": expl.to_json(),
        "roots": list(expl.roots),
        "others": expl.others,
    }
    if claim is not None:
        extra["claim"] = {**claim, "holds": bool(holds)}
    return Reply(utterance.text, True, EXPLANATION, text, extra=extra)


def _orders_about(session: Session, agent: int) -> list[CommittedOrder]:
    return [o for o in session.orders if agent in o.decision.concerned]


def answer_why(session: Session, utterance: Utterance, clause: Clause) -> Reply:
    if isinstance(clause, WhyLast):
        return why_last(session, utterance, clause)
    model = session.state_model()
    ex = session.explainer()
    if isinstance(clause, WhyCovered):
        atom = fn("covers", clause.uatm, clause.agent, session.now)
        a, m = clause.agent, clause.uatm
        claim: Claim = {"fact": "covered", "agent": a, "uatm": m, "step": session.now}
        if atom in model:
            lead = (
                f"Agent {a} is covered by UATM {m}:"
                if not clause.negated
                else (f"Agent {a} is in fact covered by UATM {m}:")
            )
            return explained(session, utterance, clause, ex.why(atom), lead, claim, True)
        lead = (
            f"Agent {a} is not covered by UATM {m}:"
            if clause.negated
            else (f"Agent {a} is in fact not covered by UATM {m}:")
        )
        return explained(session, utterance, clause, ex.why_not(atom), lead, claim, False)
    if not session.orders:
        raise InputError("No order is in force yet, so I have made no decision.")
    if isinstance(clause, WhyDelivered):
        return why_delivered(session, utterance, clause, model, ex)
    if isinstance(clause, WhyRerouted):
        return why_rerouted(session, utterance, clause, ex)
    if isinstance(clause, (WhyRelayed, WhyReached)):
        return _why_sent(session, utterance, clause, model, ex)
    raise InputError("I cannot explain that")


def _decided_about(session: Session, agent: int) -> CommittedOrder:
    """The order a why or why-not about ``agent`` cites when no order rerouted
    it: the last that concerned it, else the last that could give routes
    (a report or a detour), else the last order."""
    about = _orders_about(session, agent)
    if about:
        return about[-1]
    routing = [o for o in session.orders if any(f.atom[0] in _ROUTING for f in o.facts)]
    return (routing or session.orders)[-1]


def why_rerouted(
    session: Session, utterance: Utterance, clause: WhyRerouted, ex: Explainer
) -> Reply:
    """``Why was agent A [not] rerouted?``: whatever the polarity asked, the
    reply states the same fact (the last order that rerouted the agent, or
    that no order did) and explains it."""
    a = clause.agent
    rerouted = [o for o in session.orders if any(r.agent == a for r in o.decision.reroutes)]
    if rerouted:
        o = rerouted[-1]
        claim: Claim = {"fact": "rerouted", "agent": a, "order": o.number}
        atom = fn("rerouted", o.number, a)
        lead = f"Agent {a} was rerouted by order {o.number} (turn {o.turn}):"
        if clause.negated:
            lead = f"Agent {a} was in fact rerouted by order {o.number} (turn {o.turn}):"
        return explained(session, utterance, clause, ex.why(atom), lead, claim, True)
    o = _decided_about(session, a)
    claim = {"fact": "rerouted", "agent": a, "order": o.number}
    atom = fn("rerouted", o.number, a)
    fact = "" if clause.negated else "in fact "
    others = " or any other order" if len(session.orders) > 1 else ""
    lead = f"Agent {a} was {fact}not rerouted by order {o.number} (turn {o.turn}){others}:"
    return explained(session, utterance, clause, ex.why_not(atom), lead, claim, False)


def _why_sent(
    session: Session,
    utterance: Utterance,
    clause: WhyRelayed | WhyReached,
    model: Model,
    ex: Explainer,
) -> Reply:
    """``Why did UATM M relay the new route to agent A?``, ``Why did UATM M
    [not] reach agent A?``, about the order that rerouted the agent last (or
    that concerned it last). What is said is read from the order's decision,
    as its reply lists it: M *reached* A when M sent A the new route (the
    last UATM of its ``via``), and *relayed* it when M is a relaying UATM
    that did (not the speaker's UATM)."""
    a, m = clause.agent, clause.uatm
    relay = isinstance(clause, WhyRelayed)
    rerouted = [o for o in session.orders if any(r.agent == a for r in o.decision.reroutes)]
    o = rerouted[-1] if rerouted else _decided_about(session, a)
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
        return explained(session, utterance, clause, ex.why(atom), lead, claim, True)
    lead = f"UATM {m} did not {'relay the new route to' if relay else 'reach'} agent {a} in order {o.number}"
    if sent:  # the speaker's UATM sent the route itself: nothing was relayed
        lead += ": it sent it directly:"
        return explained(session, utterance, clause, ex.why(atom), lead, claim, False)
    if atom in model:
        # M could send it a route (it covers the agent), but the order gives
        # it none it can fly: what is explained is why it was not rerouted.
        lead += f", which does not reroute agent {a}:"
        expl = ex.why_not(fn("rerouted", o.number, a))
        return explained(session, utterance, clause, expl, lead, claim, False)
    return explained(session, utterance, clause, ex.why_not(atom), lead + ":", claim, False)


def why_delivered(
    session: Session, utterance: Utterance, clause: WhyDelivered, model: Model, ex: Explainer
) -> Reply:
    """Why a route held for an agent reached it when it did (or not at that step)."""
    a = clause.agent
    if clause.step is not None and clause.step > session.now:
        raise InputError(
            f"step {clause.step} has not come yet: this is step {session.now}",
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
        return explained(session, utterance, clause, ex.why(fn("delivered_late", r, a, t)), lead)
    held = [o for o in session.orders if a in o.decision.pending]
    if not held:
        raise InputError(
            f"no order held a route for agent {a}: "
            + (
                "it was reached when the order was given"
                if _orders_about(session, a)
                else "no order concerned it"
            ),
            suggestion=f"Why was agent {a} rerouted?",
        )
    o = held[-1]
    t = clause.step if clause.step is not None else session.now
    lead = f"Order {o.number}'s route, held for agent {a}, did not reach it at step {t}:"
    return explained(
        session, utterance, clause, ex.why_not(fn("delivered_late", o.number, a, t)), lead
    )


def why_last(session: Session, utterance: Utterance, clause: WhyLast) -> Reply:
    """``Why?``: the explanation of the last reply, whatever it was (the
    readback, while one waits), or one line saying it has none."""
    waiting = session.pending is not None and session._readback is not None
    why = session._readback[1] if session._readback is not None and waiting else session._last_why
    if why is None:
        raise InputError(
            "There is no reply to explain yet.", suggestion="Why was agent 3 rerouted?"
        )
    try:
        if isinstance(why, str):
            raise InputError(why)
        lead, expl = why(session)
    except InputError as nothing:
        if waiting:  # nothing to explain of the readback: it still waits all the same
            nothing.message += " The readback waits: correct or negative?"
        raise
    reply = explained(session, utterance, clause, expl, lead, turn=not waiting)
    if waiting:  # a question about the readback: it still waits
        reply = replace(reply, text=reply.text + "\nThe readback waits: correct or negative?")
    return reply
