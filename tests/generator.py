"""A seeded generator of small scenarios in the paper's vocabulary.

``generate(seed)`` builds a small corridor network (a ring with chords, some
corridors one way, some both ways, some with no waypoints), UATM coverage that
overlaps and leaves gaps, and agents flying simple-path plans, some of them idle.
``GeneratedScenario.to_asp()`` writes it in the vocabulary of
``encodings/scenarios/paper.lp``, mixing the paper's rule style (``covered_wp(...)
:- lo <= P, P <= hi, edge_range(...)``) with plain facts.  ``paper()`` is the
paper's own scenario.

All the data are plain Python, so that ``tests/reference.py`` can answer questions
about a scenario without clingo.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import pairwise

Corridor = tuple[int, int]

#: The step of every ``loc`` and initial ``plan`` fact written by the generator.
FIRST_STEP = 1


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
      from ``style_seed``) or ``"paper"`` (as ``paper.lp`` does).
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

    # --- Look-ups ----------------------------------------------------------

    def waypoints(self, u: int, v: int) -> int:
        """The number of waypoints of corridor ``u -> v`` (KeyError if none)."""
        for a, b, n in self.edges:
            if (a, b) == (u, v):
                return n
        raise KeyError((u, v))

    def corridors(self) -> set[Corridor]:
        return {(u, v) for u, v, _ in self.edges}

    def position(self, agent: int) -> tuple[int, int, int] | None:
        for a, u, v, p in self.locs:
            if a == agent:
                return (u, v, p)
        return None

    def plan(self, agent: int) -> tuple[int, ...] | None:
        for a, route in self.plans:
            if a == agent:
                return route
        return None

    def covers_waypoint(self, u: int, v: int, uatm: int, p: int) -> bool:
        return any((a, b, m) == (u, v, uatm) and lo <= p <= hi for a, b, m, lo, hi in self.covered)

    def uatms_covering_vp(self, vp: int) -> list[int]:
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
        paper_style = self.style == "paper"
        rng = random.Random(self.style_seed * 7919 + 17)
        lines: list[str] = ["% generated scenario (tests/generator.py)"]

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
                lines.append(
                    f"covered_wp({u}, {v}, {m}, P) :- {lo} <= P, P <= {hi}, "
                    f"edge_range({u}, {v}, P)."
                )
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
    style: str = "mixed",
    style_seed: int = 0,
) -> GeneratedScenario:
    """A scenario from plain dicts (for hand-made tests).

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
        style=style,
        style_seed=style_seed,
    )


def paper() -> GeneratedScenario:
    """The paper's scenario (``encodings/scenarios/paper.lp``), same data."""
    return make_scenario(
        vertiports=range(1, 8),
        uatms=range(1, 4),
        agents=range(1, 21),
        edges={(1, 2): 20, (2, 3): 13, (2, 7): 22, (7, 3): 0},
        cover=[(1, 1), (1, 3), (2, 2), (3, 7)],
        covered={
            (1, 2, 1): (1, 15),
            (1, 2, 2): (7, 20),
            (2, 3, 1): (9, 13),
            (2, 3, 2): (1, 8),
            (2, 7, 2): (1, 7),
            (2, 7, 3): (20, 22),
        },
        locs={
            1: (1, 2, 3),
            2: (1, 2, 7),
            3: (1, 2, 17),
            4: (1, 2, 12),
            5: (1, 2, 15),
            6: (1, 2, 19),
        },
        plans={a: (1, 2, 3) for a in range(1, 7)},
        style="paper",
    )


# --- The generator -----------------------------------------------------------


def generate(
    seed: int,
    *,
    vertiports: int | None = None,
    agents: int | None = None,
    uatms: int | None = None,
) -> GeneratedScenario:
    """A small scenario, deterministic per ``seed``.

    Sizes not given are drawn from the seed: 5..8 vertiports, 6..10 agents,
    2..4 UATMs.
    """
    rng = random.Random(seed)
    n_vp = vertiports if vertiports is not None else rng.randint(5, 8)
    n_ag = agents if agents is not None else rng.randint(6, 10)
    n_m = uatms if uatms is not None else rng.randint(2, 4)
    if n_vp < 3 or n_ag < 1 or n_m < 1:
        raise ValueError("need at least 3 vertiports, 1 agent and 1 UATM")
    vps = list(range(1, n_vp + 1))
    uatm_ids = list(range(1, n_m + 1))

    # Network: a ring in shuffled order (strongly connected), some ring corridors
    # both ways, plus chords (one way or both ways).  ~15% have no waypoints.
    edges: dict[Corridor, int] = {}

    def add(u: int, v: int) -> None:
        if u != v and (u, v) not in edges:
            edges[(u, v)] = 0 if rng.random() < 0.15 else rng.randint(3, 20)

    ring = vps[:]
    rng.shuffle(ring)
    for i in range(n_vp):
        u, v = ring[i], ring[(i + 1) % n_vp]
        add(u, v)
        if rng.random() < 0.5:
            add(v, u)
    for _ in range(n_vp // 2 + 2):
        u, v = rng.sample(vps, 2)
        if (u, v) in edges or (v, u) in edges:
            continue
        add(u, v)
        if rng.random() < 0.5:
            add(v, u)

    # Alternatives: every vertiport gets at least two ways in and two ways out.
    for v in vps:
        for _ in range(5):
            if sum(1 for (_, b) in edges if b == v) >= 2:
                break
            add(rng.choice([u for u in vps if u != v]), v)
        for _ in range(5):
            if sum(1 for (a, _) in edges if a == v) >= 2:
                break
            add(v, rng.choice([u for u in vps if u != v]))

    # Coverage of vertiports: most covered by one UATM, some by two, some by none.
    cover: set[tuple[int, int]] = set()
    for v in vps:
        r = rng.random()
        if r < 0.75:
            cover.add((rng.choice(uatm_ids), v))
        if r < 0.2:
            cover.add((rng.choice(uatm_ids), v))
    for m in uatm_ids:
        if not any(c == m for c, _ in cover):
            cover.add((m, rng.choice(vps)))

    # Coverage of waypoints: a UATM covering an end of a corridor covers a stretch
    # from that end (as in the paper); others sometimes cover a random stretch.
    covered: dict[tuple[int, int, int], tuple[int, int]] = {}
    for (u, v), n in sorted(edges.items()):
        if n == 0:
            continue
        for m in uatm_ids:
            if (m, u) in cover and rng.random() < 0.9:
                covered[(u, v, m)] = (1, rng.randint(max(1, n // 3), n))
            elif (m, v) in cover and rng.random() < 0.9:
                covered[(u, v, m)] = (rng.randint(1, max(1, 2 * n // 3)), n)
            elif rng.random() < 0.35:
                lo = rng.randint(1, n)
                covered[(u, v, m)] = (lo, rng.randint(lo, n))

    def backward_path(target: int, length: int) -> list[int]:
        path = [target]
        while len(path) - 1 < length:
            preds = sorted(u for (u, v) in edges if v == path[0] and u not in path)
            if not preds:
                break
            path.insert(0, rng.choice(preds))
        return path

    def random_plan(target: int) -> list[int]:
        for _ in range(30):
            path = backward_path(target, rng.randint(2, 4))
            if any(edges[(a, b)] > 0 for a, b in pairwise(path)):
                return path
            target = rng.choice(vps)
        # Fall back to any corridor with waypoints.
        (a, b) = rng.choice(sorted(c for c, n in edges.items() if n > 0))
        return [a, b]

    popular = rng.sample(vps, 2)
    flows = [
        random_plan(popular[i % 2] if rng.random() < 0.8 else rng.choice(vps))
        for i in range(rng.randint(2, 3))
    ]

    n_idle = rng.randint(1, max(1, n_ag // 4)) if n_ag > 1 else 0
    assignments: list[list[int] | None] = []
    for _ in range(n_ag - n_idle):
        if rng.random() < 0.75:
            assignments.append(rng.choice(flows))
        else:
            assignments.append(random_plan(rng.choice(popular + vps)))
    if rng.random() < 0.5:
        assignments.sort(key=lambda p: flows.index(p) if p in flows else len(flows))
    idle: list[list[int] | None] = [None] * n_idle
    if rng.random() < 0.5:
        assignments += idle
    else:
        for x in idle:
            assignments.insert(rng.randint(0, len(assignments)), x)

    locs: dict[int, tuple[int, int, int]] = {}
    plans: dict[int, Sequence[int]] = {}
    for agent, route in enumerate(assignments, start=1):
        if route is None:
            continue
        choices = [(a, b) for a, b in pairwise(route) if edges[(a, b)] > 0]
        u, v = choices[0] if rng.random() < 0.5 else rng.choice(choices)
        locs[agent] = (u, v, rng.randint(1, edges[(u, v)]))
        plans[agent] = tuple(route)

    return make_scenario(
        vertiports=vps,
        uatms=uatm_ids,
        agents=range(1, n_ag + 1),
        edges=edges,
        cover=cover,
        covered=covered,
        locs=locs,
        plans=plans,
        style="mixed",
        style_seed=seed,
    )
