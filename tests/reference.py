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


def pairs(route: Sequence[int]) -> list[Corridor]:
    """The corridors of a vertiport sequence."""
    return list(pairwise(route))


class Reference:
    """The assistant's answers over one scenario, with the state orders change."""

    def __init__(
        self, scenario: GeneratedScenario, interpretation: Interpretation | None = None
    ) -> None:
        self.scenario = scenario
        self.interpretation = interpretation or Interpretation()
        self.wp: dict[Corridor, int] = {(u, v): n for u, v, n in scenario.edges}
        # Every loc of a generated scenario is at step 1: now is the earliest loc step.
        self.now = 1
        self.positions: dict[int, tuple[int, int, int]] = {
            a: (u, v, p) for a, u, v, p in scenario.locs
        }
        self.plans: dict[int, list[int]] = {a: list(r) for a, r in scenario.plans}
        self.closed: set[Corridor] = set()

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
        u, _, _ = self.positions[agent]
        plan = self.plans[agent]
        return plan[plan.index(u) :]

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

    def order(self, speaker_vp: int, clauses: Sequence[Clause]) -> OrderResult:
        """One sentence's order, from the manager of ``speaker_vp``; updates the state."""
        s = self.speaker_uatm(speaker_vp)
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
            cov = self.coverers(a)
            if s in cov:
                via = [s]
            elif cov:
                via = [s, min(cov)]
            else:
                result.unreachable.append(a)
                continue
            result.reroutes.append({"agent": a, "step": self.now + 1, "route": route, "via": via})
            new_plans[a] = route

        self.closed = closed
        self.plans.update(new_plans)
        if result.reroutes:
            result.ok = True
        elif self.interpretation.ok_mode == "strict":
            result.ok = bool(reports) and not detours and not concerned_any
        else:
            result.ok = any(not x for x in report_concerned)
        return result
