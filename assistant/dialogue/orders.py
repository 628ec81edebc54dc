"""The reply to an order: whom it is addressed to, the route planner's proposals,
the reply's lists and texts, and the why of an order refused.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from clingo import Number

from assistant.core.errors import InputError
from assistant.core.values import Atom
from assistant.dialogue.kinds import AGENT_CLAUSES, ROUTE_CLAUSES
from assistant.dialogue.phrasing import relayed
from assistant.dialogue.reply import ORDER, Reply, Reroute
from assistant.dialogue.world import Decision
from assistant.language import english as en
from assistant.language.clauses import (
    AgentRef,
    ChangeRoute,
    ClearedLanding,
    ClearedTakeoff,
    DetourRoute,
    DetourVia,
    Hold,
    Order,
    ReportClear,
    ReportCongested,
    Resume,
    UatmRef,
    Utterance,
)
from assistant.world.facts import InputFact, Origin
from assistant.world.model import Model
from assistant.world.routes import plan_route

if TYPE_CHECKING:
    from assistant.dialogue.session import Session


def order_addressee(
    session: Session, utterance: Utterance, clauses: list[Order], through: int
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
    if session.speaker is not None and addressee.id != through:
        covering = {
            s.arguments[0].number
            for s in session.scenario.atoms_of("cover", 2)
            if s.arguments[1] == Number(session.speaker)
        }
        if addressee.id not in covering:
            raise InputError(
                f"UATM {addressee.id} does not cover vp{session.speaker}; your orders go through UATM {through}",
                column=utterance.text.lower().find("uatm") + 1,
                suggestion=f"UATM {through}, ...",
            )
    return None


def proposals(
    session: Session, model: Model, number: int, origin: Origin
) -> tuple[list[InputFact], dict[int, tuple[int, ...]]]:
    """The route planner's answers to ``wants_route/6`` for this order, as
    facts and as routes by agent."""
    routes: dict[int, tuple[int, ...]] = {}
    closed = frozenset((u, v) for (r, u, v) in model.rows("closed", 3) if r == number)
    out: list[Atom] = []
    for r, a, u, v, w, g in model.rows("wants_route", 6):
        if r != number:
            continue
        route = plan_route(session.network, (u, v), g, closed, None if w == g else w)
        if route is None:
            out.append(("no_proposal", number, a))
            continue
        routes[a] = route
        for x, y in zip(route, route[1:]):
            out.append(("proposal", number, a, x, y))
    return InputFact.of_atoms(out, origin), routes


def order_reply(
    session: Session, utterance: Utterance, clauses: list[Order], d: Decision, through: int
) -> Reply:
    parts: list[str] = []
    if d.refused:
        text = "Unable: the order is refused: " + "; ".join(d.refused) + ". Nothing changes."
        if d.denied:
            text = "Unable: " + "; ".join(d.refused) + ". Nothing changes."
        if all(isinstance(c, AGENT_CLAUSES) and not isinstance(c, ChangeRoute) for c in clauses):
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
    parts.extend(_clearance_texts(session, clauses, d, through))
    reasons: dict[str, list[int]] = {}
    for u in d.unable:
        reasons.setdefault(u.reason, []).append(u.agent)
    for why, ids in reasons.items():
        parts.append(f"Unable: {en.agents(ids)}: {why}.")
    if not d.concerned and any(isinstance(c, ROUTE_CLAUSES) for c in clauses):
        parts.append(nobody(clauses, d))
    only_reports = all(not isinstance(c, (DetourVia, DetourRoute, ChangeRoute)) for c in clauses)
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
                {"inside": [{"corridor": [u, v], "agents": list(ids)} for (u, v, ids) in d.inside]}
                if d.inside
                else {}
            ),
        },
    )


def unable(
    session: Session, reply: Reply, model: Model, number: int, pending: Sequence[InputFact]
) -> Reply:
    """A refusal with the given facts that together make the order impossible:
    the leaves of the shortest derivation of each reason."""
    atoms = [a for a in model.of("refused", 2) if a.arguments[0].number == number]
    expl = session.explainer(pending).why(*atoms)
    facts = [s for s in expl.leaves() if not s.hidden]
    said = list(dict.fromkeys(f"{s.text} ({s.source})" for s in facts))
    because = "; ".join(said)
    text = f"{reply.text} Because: {because}." if facts else reply.text
    extra = {**reply.extra, "because": [s.to_json() for s in facts], "steps": expl.to_json()}
    return replace(reply, text=text, extra=extra)


def _clearance_texts(
    session: Session, clauses: list[Order], d: Decision, through: int
) -> list[str]:
    """What an order about a corridor, a clearance or a hold says it did."""
    out: list[str] = []
    agent = session._addressed
    for c in clauses:
        if isinstance(c, ReportClear):
            out.append(f"UATM {through}: {en.corridor(c.frm, c.to)} is open again for new routes.")
        elif isinstance(c, ClearedTakeoff):
            out.append(f"Agent {agent}, cleared for take-off: it leaves at step {d.step}.")
        elif isinstance(c, ClearedLanding):
            out.append(f"Agent {agent}, cleared to land at vp{c.vp}: it lands at step {d.step}.")
        elif isinstance(c, Hold):
            where = f" at waypoint {c.waypoint}" if c.waypoint is not None else ""
            out.append(f"Agent {agent} holds{where} from step {d.step}.")
        elif isinstance(c, Resume):
            out.append(f"Agent {agent} resumes its route at step {d.step}.")
    return out


def nobody(clauses: list[Order], d: Decision) -> str:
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
