"""A seeded generator of small scenarios in the paper's vocabulary.

``generate(seed)`` builds a small corridor network (a ring with chords, some
corridors one way, some both ways, some with no waypoints), UATM coverage that
overlaps and leaves gaps, and agents flying simple-path plans, some of them idle.
``GeneratedScenario.to_asp()`` writes it in the vocabulary of
``encodings/scenarios/paper.lp``, mixing the paper's rule style (``covered_wp(...)
:- lo <= P, P <= hi, edge_range(...)``) with plain facts.  ``paper()`` is the
paper's own scenario.

``GeneratedScenario``, ``make_scenario`` and the ASP writer live in
``assistant/world/generate.py`` and are shared with the product's generator
(``generate_scenario``, behind ``uatm scenario generate``), which builds large
scenarios of the same kind; ``generate`` here builds the small, irregular ones
(idle agents, corridors without waypoints, plans that are not shortest) that the
differential and explanation tests run on.

All the data are plain Python, so that ``tests/reference.py`` can answer questions
about a scenario without clingo.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from itertools import pairwise

# The data model and the writer are the product's (``uatm scenario generate``);
# this module keeps the small generator whose scenarios the tests are tuned to.
from assistant.world.generate import (
    FIRST_STEP,
    Corridor,
    GeneratedScenario,
    generate_scenario,
    make_scenario,
)

__all__ = [
    "FIRST_STEP",
    "Corridor",
    "GeneratedScenario",
    "generate",
    "generate_scenario",
    "make_scenario",
    "paper",
]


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
