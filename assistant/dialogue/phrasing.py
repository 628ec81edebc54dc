"""What the assistant says back of an order: the addressee's callsign, the
instruction, the readback; the names and corridors a clause speaks of; and an
order's ``Decision`` read from the model.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from assistant.dialogue.reply import Reroute, Unable
from assistant.dialogue.world import Decision
from assistant.language import english as en
from assistant.language.clauses import (
    AgentRef,
    AskAgents,
    AskCorridor,
    AskCovered,
    AskCovering,
    AskCoveringPlace,
    AskReach,
    AskRoute,
    AskWhen,
    AskWhere,
    ChangeRoute,
    Clause,
    ClearedLanding,
    ClearedTakeoff,
    DetourRoute,
    DetourVia,
    FollowUp,
    Hold,
    Identify,
    Order,
    ReportClear,
    ReportCongested,
    Resume,
    RunUntilLands,
    UatmRef,
    Utterance,
    WhatIfCongested,
    WhatIfRerouted,
    WhyCovered,
    WhyDelivered,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from assistant.world.model import Model

if TYPE_CHECKING:
    pass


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
        inside=inside(model, number),
    )


def inside(model: Model, number: int) -> tuple[tuple[int, int, tuple[int, ...]], ...]:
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
