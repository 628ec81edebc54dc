"""``uatm scenario generate``: generated scenarios of any size in the paper's vocabulary.

Checked here: the same seed gives the same file (byte for byte, from the API and
from the command line); the file loads with the assistant's own loader, with no
error or warning, and has the sizes asked for; the network is strongly connected;
every plan is a simple shortest path (in waypoints) through the agent's corridor;
coverage overlaps and leaves gaps, so that a congestion report on a busy corridor
gets direct, relayed and unreachable agents; the file stays small.
"""

from __future__ import annotations

import heapq
from collections import Counter
from itertools import pairwise
from pathlib import Path

import pytest

from assistant.dialogue.session import Session
from assistant.interfaces.cli import main
from assistant.world.generate import GeneratedScenario, generate_scenario
from assistant.world.scenario import load_scenario

SIZES = [
    # vertiports, agents, uatms, steps
    (2, 1, 1, 1),
    (7, 6, 3, 3),
    (20, 100, 4, 3),
    (37, 250, 5, 3),
    (100, 1000, 8, 50),
]


def write(tmp_path: Path, scenario: GeneratedScenario, name: str = "s.lp") -> Path:
    path = tmp_path / name
    path.write_text(scenario.to_asp(), encoding="utf-8")
    return path


def shortest(scenario: GeneratedScenario, source: int, target: int) -> int:
    """Dijkstra in waypoints over the scenario's corridors."""
    succ: dict[int, list[tuple[int, int]]] = {}
    for u, v, n in scenario.edges:
        succ.setdefault(u, []).append((v, n))
    dist = {source: 0}
    heap = [(0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == target:
            return d
        if d > dist[u]:
            continue
        for v, n in succ.get(u, []):
            if d + n < dist.get(v, d + n + 1):
                dist[v] = d + n
                heapq.heappush(heap, (d + n, v))
    raise AssertionError(f"no path from vp{source} to vp{target}")


def reachable(start: int, pairs: set[tuple[int, int]]) -> set[int]:
    seen, todo = {start}, [start]
    while todo:
        u = todo.pop()
        for a, b in pairs:
            if a == u and b not in seen:
                seen.add(b)
                todo.append(b)
    return seen


# --- Determinism -----------------------------------------------------------------


def test_same_seed_same_file(tmp_path: Path) -> None:
    first = generate_scenario(7, vertiports=30, agents=200, uatms=4).to_asp()
    again = generate_scenario(7, vertiports=30, agents=200, uatms=4).to_asp()
    other = generate_scenario(8, vertiports=30, agents=200, uatms=4).to_asp()
    assert first == again
    assert first != other

    args = ["scenario", "generate", "--vertiports", "30", "--agents", "200"]
    args += ["--uatms", "4", "--steps", "3", "--seed", "7"]
    a, b = tmp_path / "a.lp", tmp_path / "b.lp"
    assert main([*args, "-o", str(a)]) == 0
    assert main([*args, "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes() == first.encode("utf-8")


def test_standard_output_and_usage_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "generate", "--vertiports", "5", "--agents", "4"]) == 0
    out = capsys.readouterr().out
    assert out == generate_scenario(0, vertiports=5, agents=4).to_asp()
    assert main(["scenario", "generate", "--vertiports", "1"]) == 2
    assert "at least 2" in capsys.readouterr().err
    assert main(["scenario", "generate", "--agents", "many"]) == 2
    assert main(["scenario"]) == 2


# --- Loading, sizes --------------------------------------------------------------


@pytest.mark.parametrize("coverage", ["ranges", "rules"])
@pytest.mark.parametrize(("n_vp", "n_agents", "n_uatms", "n_steps"), SIZES)
def test_loads_with_the_sizes_asked(
    tmp_path: Path, n_vp: int, n_agents: int, n_uatms: int, n_steps: int, coverage: str
) -> None:
    g = generate_scenario(
        1, vertiports=n_vp, agents=n_agents, uatms=n_uatms, steps=n_steps, coverage_as=coverage
    )
    # The sizes, not the speed: a budget a loaded machine cannot miss (the default
    # budget has a test of its own, test_the_generated_xl_tier_fits_the_default_budget).
    sc = load_scenario(write(tmp_path, g), time_budget=60.0)
    assert sc.warnings == ()
    assert sc.vertiports == frozenset(range(1, n_vp + 1))
    assert sc.agents == frozenset(range(1, n_agents + 1))
    assert sc.uatms == frozenset(range(1, n_uatms + 1))
    assert {s.arguments[0].number for s in sc.atoms_of("step", 1)} == set(range(1, n_steps + 1))
    assert sc.edges == g.corridors()
    # Every agent is flying at step 1 and the file denotes exactly the data.
    assert len(sc.atoms_of("loc", 5)) == n_agents
    assert {str(a) for a in sc.atoms} == g.atoms()


# --- The network and the plans ---------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_network_is_strongly_connected_with_two_way_and_one_way_corridors(seed: int) -> None:
    g = generate_scenario(seed, vertiports=60, agents=50, uatms=4)
    pairs = g.corridors()
    everyone = set(g.vertiports)
    assert reachable(1, pairs) == everyone
    assert reachable(1, {(v, u) for u, v in pairs}) == everyone
    both = {(u, v) for u, v in pairs if (v, u) in pairs}
    assert both and len(both) < len(pairs)
    assert all(n >= 3 for _, _, n in g.edges)


@pytest.mark.parametrize("seed", range(4))
def test_plans_are_shortest_simple_paths_through_the_agents_corridor(seed: int) -> None:
    g = generate_scenario(seed, vertiports=50, agents=400, uatms=5)
    corridors = g.corridors()
    for a in g.agents:
        plan, where = g.plan(a), g.position(a)
        assert plan is not None and where is not None
        u, v, p = where
        legs = list(pairwise(plan))
        assert len(set(plan)) == len(plan), f"agent {a}: {plan} repeats a vertiport"
        assert set(legs) <= corridors
        assert (u, v) in legs
        assert 1 <= p <= g.waypoints(u, v)
        length = sum(g.waypoints(x, y) for x, y in legs)
        assert length == shortest(g, plan[0], plan[-1]), f"agent {a}: {plan} is not shortest"
    # Most plans have at least two corridors, as the paper's.
    assert sum(1 for _, plan in g.plans if len(plan) >= 3) > len(g.plans) / 2


# --- Coverage and delivery --------------------------------------------------------


def test_coverage_overlaps_and_leaves_gaps() -> None:
    g = generate_scenario(2, vertiports=100, agents=100, uatms=6)
    by_waypoint: Counter[tuple[int, int, int]] = Counter()
    for u, v, _m, lo, hi in g.covered:
        assert 1 <= lo <= hi <= g.waypoints(u, v)
        for p in range(lo, hi + 1):
            by_waypoint[(u, v, p)] += 1
    every = [(u, v, p) for u, v, n in g.edges for p in range(1, n + 1)]
    assert any(by_waypoint[w] >= 2 for w in every)
    assert any(by_waypoint[w] == 0 for w in every)
    assert any(by_waypoint[w] == 1 for w in every)
    assert {m for m, _ in g.cover} == set(g.uatms)
    assert len(g.speaker_candidates()) < len(g.vertiports)


def busiest(g: GeneratedScenario) -> tuple[tuple[int, int], int]:
    """The corridor most agents have ahead of their own (the semantics' 'concerns')."""
    count: Counter[tuple[int, int]] = Counter()
    for a, plan in g.plans:
        where = g.position(a)
        assert where is not None
        legs = list(pairwise(plan))
        count.update(legs[legs.index(where[:2]) + 1 :])
    return count.most_common(1)[0]


def test_direct_relayed_and_unreachable_deliveries_occur(tmp_path: Path) -> None:
    kinds: list[tuple[int, int, int]] = []
    for seed in range(6):
        g = generate_scenario(seed, vertiports=30, agents=300, uatms=4)
        session_scenario = load_scenario(write(tmp_path, g, f"s{seed}.lp"))
        (x, y), n = busiest(g)
        assert n >= 10
        speaker = next(v for v in (x, y, *g.speaker_candidates()) if g.uatms_covering_vp(v))
        session = Session(session_scenario, speaker=speaker)
        uatm = g.uatms_covering_vp(speaker)[0]
        reply = session.handle(f"UATM {uatm}, the corridor from vp{x} to vp{y} is congested.")
        assert reply.ok and reply.reroutes is not None and reply.unreachable is not None
        direct = sum(1 for r in reply.reroutes if r.via == (uatm,))
        relayed = sum(1 for r in reply.reroutes if len(r.via) == 2)
        kinds.append((direct, relayed, len(reply.unreachable)))
    assert any(all(k > 0 for k in ks) for ks in kinds), kinds
    assert all(sum(ks) > 0 for ks in kinds), kinds


# --- Scale -------------------------------------------------------------------------


def test_the_file_stays_small() -> None:
    g = generate_scenario(0, vertiports=1000, agents=10_000, uatms=20)
    text = g.to_asp()
    lines = text.count("\n")
    # One loc a line per agent; a few lines per corridor and per flow.
    assert lines < 10_000 + 12 * len(g.edges)
    assert len(text) < 40 * lines
    assert len(g.agents) == 10_000 and len(g.vertiports) == 1000 and len(g.uatms) == 20


@pytest.mark.slow
def test_extra_large_tier() -> None:
    g = generate_scenario(0, vertiports=5000, agents=100_000, uatms=50)
    text = g.to_asp()
    assert len(g.agents) == 100_000 and len(g.vertiports) == 5000
    assert text.count("\n") < 100_000 + 12 * len(g.edges)
