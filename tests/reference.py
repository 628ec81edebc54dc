"""A plain-Python reference of the assistant's answers, from ``docs/semantics.md`` only.

It knows nothing of the ASP encodings: it reads a ``GeneratedScenario`` and answers
by brute force (shortest paths by an exhaustive search over simple paths), so that
a differential test can compare it with the assistant.

Where ``docs/semantics.md`` can be read more than one way, the reading is a field
of ``Interpretation``; ``INTERPRETATIONS`` lists every combination, and the
differential test keeps the ones the assistant agrees with.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any, Literal

from generator import GeneratedScenario

Corridor = tuple[int, int]
#: ``("congested", X, Y)``, ``("via", G, W)``, ``("route", G, (R1, ..., Rn))``,
#: ``("change", A, (R1, ..., Rn))``.
Clause = tuple[Any, ...]

RouteMode = Literal["simple", "literal", "joint"]
OkMode = Literal["strict", "lenient"]


@dataclass(frozen=True)
class Interpretation:
    """Readings of the points ``docs/semantics.md`` leaves open.

    ``route_mode``, for the routes the assistant computes (report and via W):

    - ``"simple"`` (default): the new route ``U, V, ...`` is a simple path as a
      whole: the path from V avoids U, and for via W the path from W to G also
      avoids the vertiports of the path from V to W (each part still shortest,
      in order);
    - ``"literal"``: each shortest path is computed on its own (each simple, their
      join may repeat a vertiport, e.g. go back through U);
    - ``"joint"``: the shortest simple path ``U, V, ..., [W, ...,] G`` as a whole.

    ``ok_mode``, for a sentence with a report and a detour clause:

    - ``"strict"`` (default): ok when it rerouted an agent, or when every clause is
      a report and it concerned no agent;
    - ``"lenient"``: ok when it rerouted an agent, or when some report clause
      concerned no agent.
    """

    route_mode: RouteMode = "simple"
    ok_mode: OkMode = "strict"


INTERPRETATIONS: tuple[Interpretation, ...] = tuple(
    Interpretation(r, o) for r in ("simple", "literal", "joint") for o in ("strict", "lenient")
)


@dataclass
class OrderResult:
    """What an order did.  ``reroutes`` and ``unable`` are sorted by agent."""

    reroutes: list[dict[str, Any]] = field(default_factory=list)
    unreachable: list[int] = field(default_factory=list)
    unable: list[dict[str, Any]] = field(default_factory=list)
    refused: str | None = None
    ok: bool = False


@dataclass(frozen=True)
class Motion:
    """The optional vocabulary of time (``docs/semantics.md``, "Time"): speeds,
    agents waiting to take off ``(agent, vertiport, step)``, and the UATM links
    (None: every pair is linked)."""

    speeds: dict[int, int] = field(default_factory=dict)
    ready: tuple[tuple[int, int, int], ...] = ()
    links: tuple[tuple[int, int], ...] | None = None

    def asp(self) -> str:
        out = [f"speed({a}, {s})." for a, s in sorted(self.speeds.items())]
        out += [f"ready({a}, {v}, {t})." for a, v, t in self.ready]
        out += [f"uatm_link({m}, {n})." for m, n in self.links or ()]
        return "\n".join(out) + "\n"


def pairs(route: Sequence[int]) -> list[Corridor]:
    """The corridors of a vertiport sequence."""
    return list(pairwise(route))


class Reference:
    """The assistant's answers over one scenario, with the state orders change."""

    def __init__(
        self,
        scenario: GeneratedScenario,
        interpretation: Interpretation | None = None,
        motion: Motion | None = None,
    ) -> None:
        self.scenario = scenario
        self.interpretation = interpretation or Interpretation()
        self.motion = motion or Motion()
        self.wp: dict[Corridor, int] = {(u, v): n for u, v, n in scenario.edges}
        # Every loc of a generated scenario is at step 1: now is the earliest loc step.
        self.now = 1
        self.positions: dict[int, tuple[int, int, int]] = {
            a: (u, v, p) for a, u, v, p in scenario.locs
        }
        self.plans: dict[int, list[int]] = {a: list(r) for a, r in scenario.plans}
        self.closed: set[Corridor] = set()
        # --- Time: what each agent flies, where it is when not in the air.
        self.orders = 0  # orders committed
        self.flies: dict[int, tuple[int, list[int]]] = {a: (0, list(r)) for a, r in scenario.plans}
        self.waiting: dict[int, int] = {a: v for a, v, _ in self.motion.ready}
        self.asks_from: dict[int, int] = {a: t for a, _, t in self.motion.ready}
        self.arrived: dict[int, int] = {}
        self.landed: dict[int, int] = {}
        self.halted: set[int] = set()
        #: This step's orders: routes received, take-offs, landings, holds, resumes.
        self.received: dict[int, tuple[int, list[int]]] = {}
        self.cleared: set[int] = set()
        self.landing: set[int] = set()
        self.holds: set[int] = set()
        self.resumes: set[int] = set()
        #: (order, agent) -> (route, the speaker's UATM) of a route held for an agent.
        self.awaiting: dict[tuple[int, int], tuple[list[int], int]] = {}

    # --- Basic notions -----------------------------------------------------

    def active(self) -> list[int]:
        """Agents with a position (the others are idle)."""
        return sorted(self.positions)

    def coverers(self, agent: int) -> list[int]:
        """The UATMs covering the agent's position (sorted)."""
        u, v, p = self.positions[agent]
        return [m for m in self.scenario.uatms if self.scenario.covers_waypoint(u, v, m, p)]

    def target(self, agent: int) -> int | None:
        plan = self.plans.get(agent)
        return plan[-1] if plan else None

    def remaining(self, agent: int) -> list[int]:
        """The plan from the start U of the agent's current corridor U -> V."""
        u, v, _ = self.positions[agent]
        plan = self.plans[agent]
        if (u, v) not in pairs(plan):
            return []
        return plan[plan.index(u) :]

    # --- The UATM network --------------------------------------------------

    def linked(self) -> dict[int, set[int]]:
        """Who talks to whom (links are two-way; none given: every pair)."""
        uatms = list(self.scenario.uatms)
        if self.motion.links is None:
            return {m: set(uatms) - {m} for m in uatms}
        out: dict[int, set[int]] = {m: set() for m in uatms}
        for m, n in self.motion.links:
            if m != n:
                out[m].add(n)
                out[n].add(m)
        return out

    def distances(self, target: int) -> dict[int, int]:
        """Links from every UATM to ``target`` (breadth first)."""
        near = self.linked()
        dist, frontier = {target: 0}, [target]
        while frontier:
            nxt = []
            for x in frontier:
                for y in sorted(near[x]):
                    if y not in dist:
                        dist[y] = dist[x] + 1
                        nxt.append(y)
            frontier = nxt
        return dist

    def relay_path(self, s: int, m: int) -> list[int]:
        """From UATM s to UATM m over the fewest links, the smallest next UATM first."""
        dist, near = self.distances(m), self.linked()
        path = [s]
        while path[-1] != m:
            here = path[-1]
            path.append(min(y for y in near[here] if dist.get(y) == dist[here] - 1))
        return path

    def carrier(self, s: int, agent: int) -> list[int] | None:
        """The UATMs from s to the one that can send the agent a route now
        (``[s]`` directly), or None when none that s can reach covers it."""
        cov = self.coverers(agent)
        if s in cov:
            return [s]
        reach = self.distances(s)
        relays = [m for m in cov if m in reach]
        return self.relay_path(s, min(relays)) if relays else None

    def speed(self, agent: int) -> int:
        return self.motion.speeds.get(agent, 1)

    def speaker_uatm(self, speaker_vp: int) -> int:
        ms = self.scenario.uatms_covering_vp(speaker_vp)
        if not ms:
            raise ValueError(f"no UATM covers vp{speaker_vp}")
        return ms[0]

    # --- Questions ---------------------------------------------------------

    def covered(self, uatm: int) -> set[int]:
        """``Which agents are covered by UATM M?``"""
        return {a for a in self.active() if uatm in self.coverers(a)}

    def not_covered(self, uatm: int) -> set[int]:
        """``Which agents are not covered by UATM M?``"""
        return {a for a in self.active() if uatm not in self.coverers(a)}

    def heading(self, uatm: int, target: int, *, negated: bool) -> set[int]:
        """``Which agents heading to vpG are [not] covered by UATM M?``"""
        base = self.not_covered(uatm) if negated else self.covered(uatm)
        return {a for a in base if self.target(a) == target}

    def covered_heading(self, uatm: int, target: int) -> set[int]:
        return self.heading(uatm, target, negated=False)

    def not_covered_heading(self, uatm: int, target: int, negated: bool = True) -> set[int]:
        return self.heading(uatm, target, negated=negated)

    def position(self, agent: int) -> tuple[int, int, int] | None:
        """``Where is agent A?``: ``(U, V, P)``, or None when idle."""
        return self.positions.get(agent)

    def route(self, agent: int) -> list[int] | None:
        """``What is the route of agent A?``: its plan from the plan's source."""
        plan = self.plans.get(agent)
        return list(plan) if plan else None

    # --- Shortest paths ----------------------------------------------------

    def length(self, route: Sequence[int]) -> int:
        return sum(self.wp[c] for c in pairs(route))

    def simple_paths(
        self, src: int, dst: int, closed: set[Corridor], forbidden: set[int]
    ) -> list[list[int]]:
        """Every simple path src -> dst avoiding closed corridors and ``forbidden``."""
        found: list[list[int]] = []
        succ: dict[int, list[int]] = {}
        for u, v in self.wp:
            if (u, v) not in closed:
                succ.setdefault(u, []).append(v)

        def dfs(path: list[int]) -> None:
            here = path[-1]
            if here == dst:
                found.append(list(path))
                return
            for nxt in succ.get(here, []):
                if nxt not in path and nxt not in forbidden:
                    path.append(nxt)
                    dfs(path)
                    path.pop()

        if src not in forbidden:
            dfs([src])
        return found

    def shortest(
        self,
        src: int,
        dst: int,
        closed: set[Corridor],
        forbidden: set[int] | None = None,
        through: int | None = None,
    ) -> list[int] | None:
        """Fewest waypoints, then the smallest vertiport sequence; None if no path."""
        paths = self.simple_paths(src, dst, closed, forbidden or set())
        if through is not None:
            paths = [p for p in paths if through in p]
        if not paths:
            return None
        return min(paths, key=lambda p: (self.length(p), p))

    # --- Orders ------------------------------------------------------------

    def _route_problem(
        self, route: Sequence[int], target: int | None, closed: set[Corridor]
    ) -> str | None:
        """Why a route given by the manager is refused, or None."""
        if len(route) < 2:
            return "a route needs at least two vertiports"
        for c in pairs(route):
            if c not in self.wp:
                return f"there is no corridor from vp{c[0]} to vp{c[1]}"
            if c in closed:
                return f"the corridor from vp{c[0]} to vp{c[1]} is closed"
        if target is None or route[-1] != target:
            return f"the route does not end at the target vp{target}"
        return None

    def concerns(self, clause: Clause, agent: int) -> bool:
        rem = self.remaining(agent)
        kind = clause[0]
        if kind == "congested":
            # Uses X -> Y and is not inside it: a corridor after the current one.
            return (clause[1], clause[2]) in pairs(rem)[1:]
        if kind == "via":
            g, w = clause[1], clause[2]
            return rem[-1] == g and w not in rem[1:]
        if kind == "route":
            return bool(rem[-1] == clause[1])
        if kind == "change":
            return bool(agent == clause[1])
        raise ValueError(f"unknown clause {clause!r}")

    def new_route(
        self, clause: Clause, agent: int, closed: set[Corridor]
    ) -> tuple[list[int] | None, str]:
        """The new route of a concerned agent, or None and why it is unable."""
        rem = self.remaining(agent)
        u, v, g = rem[0], rem[1], rem[-1]
        mode = self.interpretation.route_mode
        kind = clause[0]
        if kind == "congested":
            path = self.shortest(v, g, closed, set() if mode == "literal" else {u})
            if path is None:
                return None, f"no route from vp{v} to vp{g} avoids the closed corridors"
            return [u, *path], ""
        if kind == "via":
            w = clause[2]
            why = f"no route from vp{v} via vp{w} to vp{g} avoids the closed corridors"
            if mode == "joint":
                path = self.shortest(v, g, closed, {u}, through=w)
                return (None, why) if path is None else ([u, *path], "")
            first = self.shortest(v, w, closed, set() if mode == "literal" else {u})
            if first is None:
                return None, why
            avoid = set() if mode == "literal" else ({u} | set(first)) - {w}
            second = self.shortest(w, g, closed, avoid)
            if second is None:
                return None, why
            return [u, *first, *second[1:]], ""
        route = list(clause[2])
        if (u, v) in pairs(route):
            return route[route.index(u) :], ""
        return None, "its current corridor is not on the route"

    #: Whether orders are checked against the speaker's authority (the unit tests
    #: of the rerouting rules turn it off to give any order from any vertiport).
    authority = True

    def denied(self, speaker_vp: int, clauses: Sequence[Clause]) -> str | None:
        """Why the manager of ``speaker_vp`` may not give this order, or None: they
        report only on corridors that touch their vertiport, detour only the agents
        heading to it, and reroute only agents whose route starts or ends there."""
        for c in clauses:
            if c[0] == "congested" and speaker_vp not in (c[1], c[2]):
                return f"may not report on vp{c[1]} -> vp{c[2]}"
            if c[0] in ("via", "route") and c[1] != speaker_vp:
                return f"may not detour the agents heading to vp{c[1]}"
            if c[0] == "change":
                plan = self.plans.get(int(c[1]))
                if not plan or speaker_vp not in (plan[0], plan[-1]):
                    return f"may not reroute agent {c[1]}"
        return None

    def order(self, speaker_vp: int, clauses: Sequence[Clause]) -> OrderResult:
        """One sentence's order, from the manager of ``speaker_vp``; updates the state."""
        s = self.speaker_uatm(speaker_vp)
        denied = self.denied(speaker_vp, clauses) if self.authority else None
        if denied is not None:
            return OrderResult(refused=denied, ok=False)
        closed = self.closed | {(c[1], c[2]) for c in clauses if c[0] == "congested"}
        for c in clauses:
            if c[0] == "route":
                problem = self._route_problem(c[2], c[1], closed)
            elif c[0] == "change":
                if c[1] not in self.positions:
                    problem = f"agent {c[1]} has no position"
                else:
                    problem = self._route_problem(c[2], self.target(c[1]), closed)
            else:
                continue
            if problem is not None:
                return OrderResult(refused=problem, ok=False)

        reports = [c for c in clauses if c[0] == "congested"]
        detours = [c for c in clauses if c[0] != "congested"]
        result = OrderResult()
        new_plans: dict[int, list[int]] = {}
        concerned_any = False
        report_concerned = [False] * len(reports)
        for a in self.active():
            chosen: Clause | None = next((c for c in detours if self.concerns(c, a)), None)
            for i, r in enumerate(reports):
                if self.concerns(r, a):
                    report_concerned[i] = True
                    if chosen is None:
                        chosen = r
            if chosen is None:
                continue
            concerned_any = True
            route, why = self.new_route(chosen, a, closed)
            if route is None:
                result.unable.append({"agent": a, "reason": why})
                continue
            via = self.carrier(s, a)
            if via is None:
                # No UATM can reach it now: the route is held for it (and is
                # its plan in force from now on), sent when it comes into reach.
                result.unreachable.append(a)
                new_plans[a] = route
                continue
            result.reroutes.append({"agent": a, "step": self.now + 1, "route": route, "via": via})
            new_plans[a] = route

        self.closed = closed
        self.plans.update(new_plans)
        if result.reroutes or result.unreachable or reports:
            self.orders += 1
            number = self.orders
            for a in new_plans:  # a later order's route replaces a held one
                self.awaiting = {k: x for k, x in self.awaiting.items() if k[1] != a}
            for given in result.reroutes:
                self.received[given["agent"]] = (number, list(given["route"]))
            for held in result.unreachable:
                self.awaiting[(number, held)] = (list(new_plans[held]), s)
        if result.reroutes or result.unreachable:
            result.ok = True
        elif self.interpretation.ok_mode == "strict":
            result.ok = bool(reports) and not detours and not concerned_any
        else:
            result.ok = any(not x for x in report_concerned)
        return result

    # --- Time ----------------------------------------------------------------

    def answers_to(self, speaker_vp: int, agent: int) -> bool:
        plan = self.plans.get(agent)
        return bool(plan) and speaker_vp in (plan[0], plan[-1])  # type: ignore[index]

    def clearance(self, speaker_vp: int, kind: str, agent: int, where: int = 0) -> bool:
        """``takeoff``, ``land`` (at ``where``), ``hold`` or ``resume``: whether the
        order is carried out (else it is refused and changes nothing)."""
        if kind == "takeoff":
            v = self.waiting.get(agent)
            ok = v is not None and self.asks_from[agent] <= self.now and speaker_vp == v
            if ok:
                self.cleared.add(agent)
        elif kind == "land":
            ok = self.arrived.get(agent) == where and speaker_vp == where
            if ok:
                self.landing.add(agent)
        elif kind == "hold":
            ok = agent in self.positions and self.answers_to(speaker_vp, agent)
            if ok:
                self.holds.add(agent)
                self.resumes.discard(agent)
        elif kind == "resume":
            holding = (agent in self.halted and agent in self.positions) or agent in self.holds
            ok = holding and self.answers_to(speaker_vp, agent)
            if ok:
                self.resumes.add(agent)
                self.holds.discard(agent)
        else:
            raise ValueError(kind)
        if ok:
            self.orders += 1
        return ok

    def size(self, corridor: Corridor) -> int:
        """The waypoints of a corridor (one, waypoint 1, when it has none)."""
        return max(self.wp[corridor], 1)

    def advance(self) -> None:
        """The move to the next step: what this step's orders did, then the
        agents fly, take off, land, and held routes are sent."""
        for a, got in self.received.items():
            self.flies[a] = got
        halted = {a for a in self.halted if a in self.positions and a not in self.resumes}
        halted |= self.holds
        moved: dict[int, tuple[int, int, int]] = {}
        for a, (u, v, p) in self.positions.items():
            if a in halted:
                moved[a] = (u, v, p)
                continue
            route = self.flies.get(a, (0, []))[1]
            where: tuple[int, int, int] | None = (u, v, p)
            for _ in range(self.speed(a)):
                assert where is not None
                u, v, p = where
                if p + 1 <= self.wp[(u, v)]:
                    where = (u, v, p + 1)
                elif v in route[:-1] and (v, route[route.index(v) + 1]) in self.wp:
                    where = (v, route[route.index(v) + 1], 1)
                else:
                    where = None
                    if a in self.flies:
                        self.arrived[a] = v
                    break
            if where is not None:
                moved[a] = where
        for a in sorted(self.cleared):
            v = self.waiting.pop(a)
            route = self.flies[a][1]
            moved[a] = (v, route[1], 1)
        for a in sorted(self.landing):
            self.landed[a] = self.arrived.pop(a)
        self.positions = moved
        self.halted = halted
        self.now += 1
        self.received, self.cleared, self.landing = {}, set(), set()
        self.holds, self.resumes = set(), set()
        for (r, a), (route, s) in sorted(self.awaiting.items()):
            if a not in self.positions:
                del self.awaiting[(r, a)]  # lapsed: no longer flying
                continue
            via = self.carrier(s, a)
            if via is None:
                continue
            del self.awaiting[(r, a)]
            u, v, _ = self.positions[a]
            if (u, v) in pairs(route):
                self.received[a] = (r, route)  # delivered now; flown from the next move

    # --- The shift questions (``Which agents are holding?``, ...) ------------------

    def agents_in(self, state: str, vps: Sequence[int] = ()) -> set[int]:
        """The agents of ``Which agents are <state>?`` now: ``holding`` (held
        where they were in the last move and still flying), ``waiting_takeoff``,
        ``waiting_landing``, ``in_corridor`` (U, V), ``heading`` (G: flying, plan
        ending there), ``at`` (V: waiting there, over it waiting to land, or
        landed there)."""
        if state == "holding":
            return self.halted & set(self.positions)
        if state == "waiting_takeoff":
            return set(self.waiting)
        if state == "waiting_landing":
            return set(self.arrived)
        if state == "in_corridor":
            return {a for a, (u, v, _) in self.positions.items() if (u, v) == tuple(vps)}
        if state == "heading":
            return {a for a in self.positions if self.target(a) == vps[0]}
        if state == "at":
            places = (self.waiting, self.arrived, self.landed)
            return {a for where in places for a, v in where.items() if v == vps[0]}
        raise ValueError(state)

    def covering_vp(self, vp: int) -> set[int]:
        """The UATMs that cover vertiport ``vp`` (``cover/2``)."""
        return {m for m, v in self.scenario.cover if v == vp}

    def covering_wp(self, u: int, v: int, p: int) -> set[int]:
        """The UATMs that cover waypoint ``p`` of corridor ``u -> v``."""
        return {m for m in self.scenario.uatms if self.scenario.covers_waypoint(u, v, m, p)}

    def reachers(self, s: int, agent: int) -> dict[int, list[int]]:
        """The UATMs covering ``agent`` that UATM ``s`` can reach, each with the
        relay path from ``s`` to it (``[s]`` for ``s`` itself)."""
        if agent not in self.positions:
            return {}
        reach = self.distances(s)
        return {m: self.relay_path(s, m) for m in self.coverers(agent) if m in reach}
