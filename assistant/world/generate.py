"""Generated scenarios in the paper's vocabulary: ``uatm scenario generate``.

``generate_scenario(seed, vertiports=N, agents=M, uatms=K, steps=S)`` builds a
scenario, deterministic per seed:

- the network is a perturbed grid: vertiports on a jittered square grid, joined
  to their grid neighbours and across some cells (one diagonal a cell at most, so
  the network stays planar), a few links left out where the rest stays connected;
  most corridors go both ways, the others one way, and enough one-way corridors
  are made two-way again that every vertiport can reach every other (strongly
  connected).  A corridor has about 12 waypoints per grid unit of its length;
- each UATM covers a disk: centres on a jittered lattice over the map, radii of
  about 0.6 lattice cells, so that neighbouring regions overlap and the corners
  between them are gaps.  A UATM covers the vertiports in its disk and, on each
  corridor, the waypoints in it (one range ``lo..hi`` per UATM and corridor, the
  disk cut by the segment);
- agents fly in flows: a flow is a shortest path in waypoints (a simple path)
  from an origin to a target a few corridors away, hub vertiports being more
  often origins and targets; flows have a heavy-tailed number of agents, which
  get consecutive ids, each at a random waypoint of a random corridor of its
  flow's path.  Every agent is flying at step 1, and its plan contains its
  corridor.

``GeneratedScenario`` is the scenario as plain Python data (also used by the
tests' small generator, ``tests/generator.py``), and ``to_asp()`` writes it:
``"compact"`` style (this command's) writes ranges, ``edge_range(U, V, 1..N).``,
``covered_wp(U, V, M, lo..hi).`` (or, with ``coverage="rules"``, the paper's
``covered_wp(U, V, M, P) :- lo <= P, P <= hi, edge_range(U, V, P).``) and one
``plan(lo..hi, 1, U, V).`` per flow corridor, so that the file stays small: one
line per agent (its ``loc``) and a few per corridor and per flow.
"""

from __future__ import annotations

import argparse
import heapq
import math
import random
import sys
import time
from bisect import bisect_right
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from itertools import accumulate, pairwise
from pathlib import Path
from typing import Any

Corridor = tuple[int, int]

#: The step of every ``loc`` and initial ``plan`` fact written by the generators.
FIRST_STEP = 1

#: How ``GeneratedScenario.to_asp`` writes a scenario.
STYLES = ("mixed", "paper", "compact")
#: How the compact style writes covered waypoints.
COVERAGE = ("ranges", "rules")


@dataclass(frozen=True)
class GeneratedScenario:
    """One scenario.  Every collection is a sorted tuple, so that it is hashable.

    - ``edges``: ``(U, V, n)``: a corridor ``U -> V`` with waypoints ``1..n`` (``n``
      may be 0: no ``edge_range``);
    - ``cover``: ``(M, V)``: UATM ``M`` covers vertiport ``V``;
    - ``covered``: ``(U, V, M, lo, hi)``: UATM ``M`` covers waypoints ``lo..hi`` of
      ``U -> V``;
    - ``locs``: ``(A, U, V, P)``: at step 1 agent ``A`` is at waypoint ``P`` of
      ``U -> V``;
    - ``plans``: ``(A, (V1, ..., Vk))``: at step 1 agent ``A``'s plan is the simple
      path ``V1 -> ... -> Vk``;
    - ``style``: how ``to_asp`` writes it: ``"mixed"`` (rules and facts, chosen
      from ``style_seed``), ``"paper"`` (as ``paper.lp`` does) or ``"compact"``
      (ranges and interval facts, for large scenarios);
    - ``coverage``: for the compact style, ``covered_wp`` as ``"ranges"`` or as
      the paper's ``"rules"``;
    - ``header``: comment lines written first (without the ``%``).
    """

    vertiports: tuple[int, ...]
    uatms: tuple[int, ...]
    agents: tuple[int, ...]
    edges: tuple[tuple[int, int, int], ...]
    cover: tuple[tuple[int, int], ...]
    covered: tuple[tuple[int, int, int, int, int], ...]
    locs: tuple[tuple[int, int, int, int], ...]
    plans: tuple[tuple[int, tuple[int, ...]], ...]
    steps: tuple[int, ...] = (1, 2, 3)
    style: str = "mixed"
    style_seed: int = 0
    coverage: str = "ranges"
    header: tuple[str, ...] = field(default=("generated scenario (tests/generator.py)",))

    # --- Look-ups ----------------------------------------------------------

    @cached_property
    def _lengths(self) -> dict[Corridor, int]:
        return {(u, v): n for u, v, n in self.edges}

    @cached_property
    def _positions(self) -> dict[int, tuple[int, int, int]]:
        return {a: (u, v, p) for a, u, v, p in self.locs}

    @cached_property
    def _plans(self) -> dict[int, tuple[int, ...]]:
        return dict(self.plans)

    def waypoints(self, u: int, v: int) -> int:
        """The number of waypoints of corridor ``u -> v`` (KeyError if none)."""
        return self._lengths[(u, v)]

    def corridors(self) -> set[Corridor]:
        """Every corridor ``(U, V)``."""
        return set(self._lengths)

    def position(self, agent: int) -> tuple[int, int, int] | None:
        """``(U, V, P)`` of the agent at step 1, if it is flying."""
        return self._positions.get(agent)

    def plan(self, agent: int) -> tuple[int, ...] | None:
        """The agent's plan as a vertiport sequence, if it has one."""
        return self._plans.get(agent)

    def covers_waypoint(self, u: int, v: int, uatm: int, p: int) -> bool:
        """Whether UATM ``uatm`` covers waypoint ``p`` of ``u -> v``."""
        return any((a, b, m) == (u, v, uatm) and lo <= p <= hi for a, b, m, lo, hi in self.covered)

    def uatms_covering_vp(self, vp: int) -> list[int]:
        """The UATMs covering vertiport ``vp``, smallest first."""
        return sorted(m for m, v in self.cover if v == vp)

    def speaker_candidates(self) -> list[int]:
        """Vertiports some UATM covers (a manager of one of them has a UATM)."""
        return sorted({v for _, v in self.cover})

    # --- Output ------------------------------------------------------------

    def atoms(self) -> set[str]:
        """The ground atoms ``to_asp()`` must denote, spelled as clingo prints them."""
        out: set[str] = set()
        out |= {f"vp({v})" for v in self.vertiports}
        out |= {f"uatm({m})" for m in self.uatms}
        out |= {f"agent({a})" for a in self.agents}
        out |= {f"step({t})" for t in self.steps}
        for u, v, n in self.edges:
            out.add(f"edge({u},{v})")
            out |= {f"edge_range({u},{v},{p})" for p in range(1, n + 1)}
        out |= {f"cover({m},{v})" for m, v in self.cover}
        for u, v, m, lo, hi in self.covered:
            out |= {f"covered_wp({u},{v},{m},{p})" for p in range(lo, hi + 1)}
        out |= {f"loc({a},{FIRST_STEP},{u},{v},{p})" for a, u, v, p in self.locs}
        for a, route in self.plans:
            out |= {f"plan({a},{FIRST_STEP},{u},{v})" for u, v in pairwise(route)}
        return out

    def to_asp(self) -> str:
        """The scenario in the paper's vocabulary, as an ASP program."""
        if self.style not in STYLES:
            raise ValueError(f"unknown style {self.style!r} (one of {', '.join(STYLES)})")
        if self.style == "compact":
            return self._compact()
        paper_style = self.style == "paper"
        rng = random.Random(self.style_seed * 7919 + 17)
        lines: list[str] = [f"% {h}" for h in self.header]

        lines += _set_facts("uatm", self.uatms)
        lines += _set_facts("agent", self.agents)
        lines += [f"edge({u}, {v})." for u, v, _ in self.edges]
        lines += _set_facts("vp", self.vertiports)
        lines += [f"loc({a}, {FIRST_STEP}, {u}, {v}, {p})." for a, u, v, p in self.locs]
        lines += [f"cover({m}, {v})." for m, v in self.cover]

        for u, v, n in self.edges:
            if n == 0:
                continue
            if paper_style or rng.random() < 0.7:
                lines.append(f"edge_range({u}, {v}, 1..{n}).")
            else:
                lines += [f"edge_range({u}, {v}, {p})." for p in range(1, n + 1)]

        styles = [
            "rule_le" if paper_style else rng.choice(["rule_le", "rule_lt", "range", "facts"])
            for _ in self.covered
        ]
        if not paper_style and len(styles) >= 2:
            if not any(s.startswith("rule") for s in styles):
                styles[0] = "rule_lt"
            if not any(s in ("range", "facts") for s in styles):
                styles[-1] = "facts"
        for (u, v, m, lo, hi), s in zip(self.covered, styles, strict=True):
            if s == "rule_le":
                lines.append(_coverage_rule(u, v, m, lo, hi))
            elif s == "rule_lt":
                lines.append(
                    f"covered_wp({u}, {v}, {m}, P) :- {lo} <= P, P < {hi + 1}, "
                    f"edge_range({u}, {v}, P)."
                )
            elif s == "range":
                lines.append(f"covered_wp({u}, {v}, {m}, {lo}..{hi}).")
            else:
                lines += [f"covered_wp({u}, {v}, {m}, {p})." for p in range(lo, hi + 1)]

        lines += _set_facts("step", self.steps)

        # Plans: runs of consecutive agents with the same plan may be written as
        # the paper's Code 5 does (``plan(A, 1, U, V) :- agent(A), lo <= A, A <= hi.``).
        for lo, hi, route in _plan_runs(self.plans):
            pairs = list(pairwise(route))
            if hi > lo and (paper_style or rng.random() < 0.6):
                lines += [
                    f"plan(A, {FIRST_STEP}, {u}, {v}) :- agent(A), {lo} <= A, A <= {hi}."
                    for u, v in pairs
                ]
            else:
                lines += [
                    f"plan({a}, {FIRST_STEP}, {u}, {v})."
                    for a in range(lo, hi + 1)
                    for u, v in pairs
                ]
        return "\n".join(lines) + "\n"

    def _compact(self) -> str:
        """The compact style: ranges and interval facts, one fact a line."""
        if self.coverage not in COVERAGE:
            raise ValueError(f"unknown coverage {self.coverage!r} (one of {', '.join(COVERAGE)})")
        out: list[str] = [f"% {h}" for h in self.header]
        out += _set_facts("vp", self.vertiports)
        out += _set_facts("uatm", self.uatms)
        out += _set_facts("agent", self.agents)
        out += _set_facts("step", self.steps)
        out.append("")
        out += [f"edge({u}, {v})." for u, v, _ in self.edges]
        out.append("")
        out += [f"edge_range({u}, {v}, 1..{n})." for u, v, n in self.edges if n > 0]
        out.append("")
        out += [f"cover({m}, {v})." for m, v in self.cover]
        out.append("")
        if self.coverage == "rules":
            out += [_coverage_rule(u, v, m, lo, hi) for u, v, m, lo, hi in self.covered]
        else:
            out += [
                f"covered_wp({u}, {v}, {m}, {lo}..{hi})."
                if hi > lo
                else f"covered_wp({u}, {v}, {m}, {lo})."
                for u, v, m, lo, hi in self.covered
            ]
        out.append("")
        for lo, hi, route in _plan_runs(self.plans):
            who = f"{lo}..{hi}" if hi > lo else f"{lo}"
            out += [f"plan({who}, {FIRST_STEP}, {u}, {v})." for u, v in pairwise(route)]
        out.append("")
        out += [f"loc({a}, {FIRST_STEP}, {u}, {v}, {p})." for a, u, v, p in self.locs]
        return "\n".join(out) + "\n"


def _coverage_rule(u: int, v: int, m: int, lo: int, hi: int) -> str:
    """The paper's way of writing covered waypoints ``lo..hi``."""
    return f"covered_wp({u}, {v}, {m}, P) :- {lo} <= P, P <= {hi}, edge_range({u}, {v}, P)."


def _set_facts(name: str, ids: Sequence[int]) -> list[str]:
    """``name(1..n).`` when ``ids`` is ``1..n``, one fact each otherwise."""
    ids = sorted(ids)
    if ids and ids == list(range(ids[0], ids[0] + len(ids))) and len(ids) > 1:
        return [f"{name}({ids[0]}..{ids[-1]})."]
    return [f"{name}({i})." for i in ids]


def _plan_runs(
    plans: Iterable[tuple[int, tuple[int, ...]]],
) -> list[tuple[int, int, tuple[int, ...]]]:
    """Maximal runs ``lo..hi`` of consecutive agent ids with the same plan."""
    runs: list[tuple[int, int, tuple[int, ...]]] = []
    for a, route in sorted(plans):
        if runs and runs[-1][1] == a - 1 and runs[-1][2] == route:
            runs[-1] = (runs[-1][0], a, route)
        else:
            runs.append((a, a, route))
    return runs


def make_scenario(
    *,
    vertiports: Iterable[int],
    edges: dict[Corridor, int],
    cover: Iterable[tuple[int, int]],
    covered: dict[tuple[int, int, int], tuple[int, int]],
    locs: dict[int, tuple[int, int, int]],
    plans: dict[int, Sequence[int]],
    uatms: Iterable[int] | None = None,
    agents: Iterable[int] | None = None,
    steps: Iterable[int] = (1, 2, 3),
    style: str = "mixed",
    style_seed: int = 0,
    coverage: str = "ranges",
    header: Sequence[str] = ("generated scenario (tests/generator.py)",),
) -> GeneratedScenario:
    """A scenario from plain dicts.

    ``covered`` maps ``(U, V, M)`` to the inclusive range ``(lo, hi)``; ``locs`` maps
    an agent to ``(U, V, P)``; ``plans`` maps an agent to its vertiport sequence.
    ``uatms`` and ``agents`` default to the ones mentioned.
    """
    cover = sorted(set(cover))
    uatm_ids = sorted(set(uatms) if uatms is not None else {m for m, _ in cover})
    agent_ids = sorted(set(agents) if agents is not None else set(locs) | set(plans))
    return GeneratedScenario(
        vertiports=tuple(sorted(set(vertiports))),
        uatms=tuple(uatm_ids),
        agents=tuple(agent_ids),
        edges=tuple(sorted((u, v, n) for (u, v), n in edges.items())),
        cover=tuple(cover),
        covered=tuple(sorted((u, v, m, lo, hi) for (u, v, m), (lo, hi) in covered.items())),
        locs=tuple(sorted((a, u, v, p) for a, (u, v, p) in locs.items())),
        plans=tuple(sorted((a, tuple(r)) for a, r in plans.items())),
        steps=tuple(sorted(set(steps))),
        style=style,
        style_seed=style_seed,
        coverage=coverage,
        header=tuple(header),
    )


# --- The network -------------------------------------------------------------

Point = tuple[float, float]

#: Waypoints per grid unit of a corridor's length.
WAYPOINTS_PER_UNIT = 12
#: Dijkstra settles at most this many vertiports when it looks for a flow's target.
_SEARCH = 200
#: A flow's path has at least 2 and at most this many corridors (when it can).
_MAX_HOPS = 10


@dataclass(frozen=True)
class Network:
    """A generated corridor network: positions, corridors and their waypoints."""

    points: tuple[Point, ...]  # index i: vertiport i + 1
    lengths: dict[Corridor, int]

    def successors(self) -> dict[int, list[tuple[int, int]]]:
        """``U -> [(V, waypoints), ...]``, sorted by ``V``."""
        out: dict[int, list[tuple[int, int]]] = {v: [] for v in range(1, len(self.points) + 1)}
        for (u, v), n in sorted(self.lengths.items()):
            out[u].append((v, n))
        return out


def grid_network(n: int, rng: random.Random) -> Network:
    """A perturbed grid of ``n`` vertiports, strongly connected (see the module doc)."""
    cols = max(1, math.ceil(math.sqrt(n)))
    points = tuple(
        (i % cols + rng.uniform(-0.3, 0.3), i // cols + rng.uniform(-0.3, 0.3)) for i in range(n)
    )
    links: list[tuple[int, int]] = []  # 0-based, undirected
    for i in range(n):
        col = i % cols
        if col + 1 < cols and i + 1 < n:
            links.append((i, i + 1))
        if i + cols < n:
            links.append((i, i + cols))
        # At most one diagonal per cell (i, i+1, i+cols, i+cols+1): planar.
        if col + 1 < cols and i + cols + 1 < n and rng.random() < 0.2:
            links.append((i, i + cols + 1) if rng.random() < 0.5 else (i + 1, i + cols))
    # Leave out some links, keeping the network connected.
    rng.shuffle(links)
    keep = [rng.random() >= 0.12 for _ in links]
    kept = [link for link, k in zip(links, keep) if k]
    dropped = [link for link, k in zip(links, keep) if not k]
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in kept:
        parent[find(a)] = find(b)
    for a, b in dropped:
        if find(a) != find(b):
            parent[find(a)] = find(b)
            kept.append((a, b))
    kept.sort()

    # Directions: most corridors both ways, the others one way.
    lengths: dict[Corridor, int] = {}
    one_way: list[tuple[int, int]] = []
    for a, b in kept:
        (xa, ya), (xb, yb) = points[a], points[b]
        length = max(3, round(math.hypot(xa - xb, ya - yb) * WAYPOINTS_PER_UNIT))
        length = max(3, length + rng.randint(-2, 2))
        u, v = (a + 1, b + 1) if rng.random() < 0.5 else (b + 1, a + 1)
        lengths[(u, v)] = length
        if rng.random() < 0.7:
            lengths[(v, u)] = length
        else:
            one_way.append((u, v))
    # Strongly connected: a one-way corridor between two components goes both ways.
    while True:
        component = _components(n, lengths)
        if len(set(component.values())) <= 1:
            break
        for u, v in one_way:
            if component[u] != component[v] and (v, u) not in lengths:
                lengths[(v, u)] = lengths[(u, v)]
    return Network(points, lengths)


def _components(n: int, lengths: dict[Corridor, int]) -> dict[int, int]:
    """Strongly connected components of vertiports ``1..n`` (Kosaraju, iterative)."""
    out: dict[int, list[int]] = {v: [] for v in range(1, n + 1)}
    into: dict[int, list[int]] = {v: [] for v in range(1, n + 1)}
    for u, v in sorted(lengths):
        out[u].append(v)
        into[v].append(u)
    order: list[int] = []
    seen: set[int] = set()
    for start in range(1, n + 1):
        if start in seen:
            continue
        seen.add(start)
        stack = [(start, iter(out[start]))]
        while stack:
            node, children = stack[-1]
            for child in children:
                if child not in seen:
                    seen.add(child)
                    stack.append((child, iter(out[child])))
                    break
            else:
                stack.pop()
                order.append(node)
    component: dict[int, int] = {}
    for start in reversed(order):
        if start in component:
            continue
        component[start] = start
        todo = [start]
        while todo:
            node = todo.pop()
            for pred in into[node]:
                if pred not in component:
                    component[pred] = start
                    todo.append(pred)
    return component


# --- Coverage ------------------------------------------------------------------


@dataclass(frozen=True)
class Region:
    """The disk a UATM covers."""

    uatm: int
    centre: Point
    radius: float


def regions(k: int, net: Network, rng: random.Random) -> list[Region]:
    """``k`` disks on a jittered lattice over the network's bounding box."""
    xs = [p[0] for p in net.points]
    ys = [p[1] for p in net.points]
    x0, y0 = min(xs), min(ys)
    width, height = max(xs) - x0 or 1.0, max(ys) - y0 or 1.0
    cols = max(1, round(math.sqrt(k * width / height)))
    rows = math.ceil(k / cols)
    cw, ch = width / cols, height / rows
    cells = [(c, r) for r in range(rows) for c in range(cols)]
    rng.shuffle(cells)
    out: list[Region] = []
    for m, (c, r) in enumerate(sorted(cells[:k], key=lambda cr: (cr[1], cr[0])), start=1):
        centre = (
            x0 + (c + 0.5 + rng.uniform(-0.2, 0.2)) * cw,
            y0 + (r + 0.5 + rng.uniform(-0.2, 0.2)) * ch,
        )
        out.append(Region(m, centre, 0.62 * max(cw, ch) * rng.uniform(0.85, 1.15)))
    return out


def _cut(a: Point, b: Point, region: Region) -> tuple[float, float] | None:
    """The part ``[t0, t1]`` of segment ``a + t (b - a)``, 0 <= t <= 1, in the disk."""
    (ax, ay), (bx, by), (cx, cy) = a, b, region.centre
    dx, dy = bx - ax, by - ay
    fx, fy = ax - cx, ay - cy
    qa = dx * dx + dy * dy
    qb = 2 * (fx * dx + fy * dy)
    qc = fx * fx + fy * fy - region.radius**2
    disc = qb * qb - 4 * qa * qc
    if qa == 0 or disc < 0:
        return None
    root = math.sqrt(disc)
    t0, t1 = (-qb - root) / (2 * qa), (-qb + root) / (2 * qa)
    t0, t1 = max(t0, 0.0), min(t1, 1.0)
    return (t0, t1) if t0 <= t1 else None


def coverage(
    net: Network, disks: Sequence[Region]
) -> tuple[set[tuple[int, int]], dict[tuple[int, int, int], tuple[int, int]]]:
    """``cover(M, V)`` pairs and covered waypoint ranges ``(U, V, M) -> (lo, hi)``."""
    reach = max((d.radius for d in disks), default=1.0)
    buckets: dict[tuple[int, int], list[Region]] = {}
    for d in disks:
        key = (math.floor(d.centre[0] / reach), math.floor(d.centre[1] / reach))
        buckets.setdefault(key, []).append(d)

    def near(p: Point, span: float) -> list[Region]:
        bx, by = math.floor(p[0] / reach), math.floor(p[1] / reach)
        steps = 1 + math.ceil(span / reach)
        found = [
            d
            for i in range(bx - steps, bx + steps + 1)
            for j in range(by - steps, by + steps + 1)
            for d in buckets.get((i, j), ())
        ]
        return sorted(found, key=lambda d: d.uatm)

    cover: set[tuple[int, int]] = set()
    for v, (x, y) in enumerate(net.points, start=1):
        for d in near((x, y), 0.0):
            if math.hypot(x - d.centre[0], y - d.centre[1]) <= d.radius:
                cover.add((d.uatm, v))
    covered: dict[tuple[int, int, int], tuple[int, int]] = {}
    for (u, v), n in sorted(net.lengths.items()):
        a, b = net.points[u - 1], net.points[v - 1]
        middle = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        for d in near(middle, math.hypot(a[0] - b[0], a[1] - b[1]) / 2):
            cut = _cut(a, b, d)
            if cut is None:
                continue
            # Waypoint p of n lies at t = p / (n + 1).
            lo = max(1, math.ceil(cut[0] * (n + 1)))
            hi = min(n, math.floor(cut[1] * (n + 1)))
            if lo <= hi:
                covered[(u, v, d.uatm)] = (lo, hi)
    return cover, covered


# --- Flows ---------------------------------------------------------------------


def _search(
    succ: dict[int, list[tuple[int, int]]], origin: int, limit: int
) -> dict[int, tuple[int, int, int]]:
    """Dijkstra by waypoints from ``origin``: ``V -> (distance, hops, previous)``
    for the first ``limit`` vertiports settled (each with a shortest path)."""
    settled: dict[int, tuple[int, int, int]] = {}
    heap: list[tuple[int, int, int, int]] = [(0, origin, 0, 0)]
    best = {origin: 0}
    while heap and len(settled) < limit:
        dist, node, hops, prev = heapq.heappop(heap)
        if node in settled:
            continue
        settled[node] = (dist, hops, prev)
        for nxt, n in succ[node]:
            d = dist + n
            if nxt not in settled and d < best.get(nxt, d + 1):
                best[nxt] = d
                heapq.heappush(heap, (d, nxt, hops + 1, node))
    return settled


def _path(tree: dict[int, tuple[int, int, int]], target: int) -> tuple[int, ...]:
    path = [target]
    while tree[path[-1]][1] > 0:
        path.append(tree[path[-1]][2])
    return tuple(reversed(path))


def flows(
    net: Network, count: int, rng: random.Random, hubs: frozenset[int]
) -> list[tuple[int, ...]]:
    """``count`` shortest paths (in waypoints) between vertiports a few corridors apart."""
    succ = net.successors()
    vps = list(range(1, len(net.points) + 1))
    weight = [5.0 if v in hubs else 1.0 for v in vps]
    cumulative = list(accumulate(weight))
    # Per origin: its search tree and the targets by hops (with cumulative weights).
    seen: dict[int, tuple[dict[int, tuple[int, int, int]], list[int], list[int], list[float]]] = {}
    out: list[tuple[int, ...]] = []
    for _ in range(count):
        path: tuple[int, ...] = ()
        for _try in range(10):
            origin = rng.choices(vps, cum_weights=cumulative)[0]
            if origin not in seen:
                tree = _search(succ, origin, _SEARCH)
                far = sorted((h, v) for v, (_, h, _) in tree.items() if 2 <= h <= _MAX_HOPS)
                near = sorted((h, v) for v, (_, h, _) in tree.items() if h == 1)
                targets = [v for _, v in far or near]
                sums = list(accumulate(weight[v - 1] for v in targets))
                seen[origin] = (tree, targets, [h for h, _ in far or near], sums)
            tree, targets, hops_of, sums = seen[origin]
            if not targets:
                continue
            # Targets at most a drawn number of corridors away (the nearest first).
            upto = bisect_right(hops_of, rng.randint(2, _MAX_HOPS)) or len(targets)
            pick = rng.choices(targets[:upto], cum_weights=sums[:upto])[0]
            path = _path(tree, pick)
            break
        if not path:  # a tiny network: any corridor
            u, v = rng.choice(sorted(net.lengths))
            path = (u, v)
        out.append(path)
    return out


def generate_scenario(
    seed: int,
    *,
    vertiports: int = 20,
    agents: int = 100,
    uatms: int = 4,
    steps: int = 3,
    coverage_as: str = "ranges",
) -> GeneratedScenario:
    """A scenario of the given size, deterministic per ``seed`` (see the module doc)."""
    if vertiports < 2 or agents < 1 or uatms < 1 or steps < 1:
        raise ValueError("need at least 2 vertiports, 1 agent, 1 UATM and 1 step")
    if coverage_as not in COVERAGE:
        raise ValueError(f"unknown coverage {coverage_as!r} (one of {', '.join(COVERAGE)})")
    rng = random.Random(f"uatm-scenario:{seed}")
    net = grid_network(vertiports, rng)
    disks = regions(uatms, net, rng)
    cover, covered = coverage(net, disks)

    hubs = frozenset(rng.sample(range(1, vertiports + 1), max(1, vertiports // 10)))
    n_flows = min(agents, max(vertiports // 2, math.ceil(agents / 10), 1))
    paths = flows(net, n_flows, rng, hubs)
    # Heavy-tailed flow sizes: every flow has an agent, the rest drawn by weight.
    weights = list(accumulate(rng.paretovariate(1.3) for _ in paths))
    extra = Counter(rng.choices(range(n_flows), cum_weights=weights, k=agents - n_flows))

    locs: dict[int, tuple[int, int, int]] = {}
    plans: dict[int, Sequence[int]] = {}
    agent = 0
    for i, path in enumerate(paths):
        legs = [(u, v) for u, v in pairwise(path)]
        for _ in range(1 + extra[i]):
            agent += 1
            u, v = rng.choice(legs)
            locs[agent] = (u, v, rng.randint(1, net.lengths[(u, v)]))
            plans[agent] = path

    command = (
        f"uatm scenario generate --vertiports {vertiports} --agents {agents} "
        f"--uatms {uatms} --steps {steps} --seed {seed}"
        + (" --coverage rules" if coverage_as == "rules" else "")
    )
    return make_scenario(
        vertiports=range(1, vertiports + 1),
        uatms=range(1, uatms + 1),
        agents=range(1, agents + 1),
        edges=net.lengths,
        cover=cover,
        covered=covered,
        locs=locs,
        plans=plans,
        steps=range(FIRST_STEP, FIRST_STEP + steps),
        style="compact",
        coverage=coverage_as,
        header=(
            f"generated by `{command}`",
            f"{vertiports} vertiports, {len(net.lengths)} corridors, {uatms} UATMs, "
            f"{agents} agents in {n_flows} flows, {steps} steps",
        ),
    )


# --- The command ---------------------------------------------------------------


def _count(least: int) -> Any:
    def parse(value: str) -> int:
        try:
            number = int(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f'"{value}" is not a whole number') from None
        if number < least:
            raise argparse.ArgumentTypeError(f"{number}: must be at least {least}")
        return number

    return parse


def run_generate(args: argparse.Namespace) -> int:
    """``uatm scenario generate``: write the scenario; the exit status."""
    began = time.perf_counter()
    scenario = generate_scenario(
        args.seed,
        vertiports=args.vertiports,
        agents=args.agents,
        uatms=args.uatms,
        steps=args.steps,
        coverage_as=args.coverage,
    )
    text = scenario.to_asp()
    try:
        if args.output in (None, "-"):
            sys.stdout.write(text)
            sys.stdout.flush()
        else:
            Path(args.output).write_text(text, encoding="utf-8")
    except OSError as error:
        print(f"uatm: {args.output}: {error.strerror or error}", file=sys.stderr)
        return 2
    if args.output not in (None, "-"):
        print(
            f"wrote {args.output}: {scenario.header[-1]}, {len(text):,} bytes "
            f"in {time.perf_counter() - began:.1f} s",
            file=sys.stderr,
        )
    return 0


def register(sub: Any) -> None:
    """Add ``uatm scenario generate`` to the command line."""
    parser: argparse.ArgumentParser = sub.add_parser("scenario", help="generate scenarios")
    commands = parser.add_subparsers(dest="scenario_command", required=True, metavar="{generate}")
    gen: argparse.ArgumentParser = commands.add_parser(
        "generate",
        help="write a generated scenario in the paper's vocabulary",
        description="Write a seeded scenario: a perturbed-grid corridor network, "
        "overlapping UATM regions with gaps, agents in flows along shortest paths. "
        "Same seed, same file.",
    )
    gen.add_argument(
        "--vertiports", type=_count(2), default=20, metavar="N", help="vertiports (20)"
    )
    gen.add_argument(
        "--agents", type=_count(1), default=100, metavar="M", help="agents, all flying (100)"
    )
    gen.add_argument("--uatms", type=_count(1), default=4, metavar="K", help="UATMs (4)")
    gen.add_argument("--steps", type=_count(1), default=3, metavar="S", help="steps 1..S (3)")
    gen.add_argument("--seed", type=int, default=0, metavar="X", help="the seed (0)")
    gen.add_argument(
        "--coverage",
        choices=COVERAGE,
        default="ranges",
        help="covered waypoints as interval facts (default) or as the paper's rules",
    )
    gen.add_argument(
        "-o", "--output", metavar="FILE", help="where to write it (default: standard output)"
    )
    gen.set_defaults(run=run_generate)
