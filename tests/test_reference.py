"""Checks of the plain-Python reference (tests/reference.py) and the generator.

The reference is checked against the paper's results and against tiny hand-made
scenarios, one rule of docs/semantics.md at a time.
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import clingo
import pytest
from generator import GeneratedScenario, generate, make_scenario, paper
from reference import Interpretation, OrderResult, Reference

ROOT = Path(__file__).resolve().parent.parent
SEEDS = range(50)


@pytest.fixture(autouse=True)
def any_speaker(monkeypatch: pytest.MonkeyPatch) -> None:
    """These tests are about the rerouting rules: any manager may give any order."""
    monkeypatch.setattr(Reference, "authority", False)


def test_authority_of_the_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(Reference, "authority", True)
    ref = Reference(paper())
    assert ref.denied(3, [("congested", 2, 3)]) is None
    assert ref.denied(1, [("congested", 2, 3)]) is not None
    assert ref.denied(7, [("via", 3, 7)]) is not None
    assert ref.denied(1, [("change", 3, (1, 2, 7, 3))]) is None  # its route starts at vp1
    assert ref.denied(2, [("change", 3, (1, 2, 7, 3))]) is not None
    assert ref.order(2, [("change", 3, (1, 2, 7, 3))]).refused is not None


def ground_atoms(program: str) -> set[str]:
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], program)
    ctl.ground([("base", [])])
    return {str(s.symbol) for s in ctl.symbolic_atoms}


def rerouted(result: OrderResult) -> dict[int, tuple[list[int], list[int]]]:
    return {r["agent"]: (r["route"], r["via"]) for r in result.reroutes}


def unable(result: OrderResult) -> list[int]:
    return [u["agent"] for u in result.unable]


# --- The paper ---------------------------------------------------------------


def test_paper_scenario_is_paper_lp() -> None:
    text = (ROOT / "encodings" / "scenarios" / "paper.lp").read_text()
    assert ground_atoms(paper().to_asp()) == ground_atoms(text)
    assert ground_atoms(text) == paper().atoms()


def test_paper_questions() -> None:
    ref = Reference(paper())
    assert ref.covered(1) == {1, 2, 4, 5}
    assert ref.covered(2) == {2, 3, 4, 5, 6}
    assert ref.covered(3) == set()
    assert ref.not_covered(1) == {3, 6}
    assert ref.not_covered_heading(1, 3) == {3, 6}
    assert ref.covered_heading(1, 3) == {1, 2, 4, 5}
    assert ref.not_covered_heading(1, 7) == set()
    assert ref.position(3) == (1, 2, 17)
    assert ref.position(7) is None  # idle
    assert ref.route(3) == [1, 2, 3]
    assert ref.route(7) is None


def test_paper_congestion_report() -> None:
    ref = Reference(paper())
    result = ref.order(3, [("congested", 2, 3)])
    assert result.ok and result.refused is None
    assert result.unreachable == [] and result.unable == []
    assert {r["step"] for r in result.reroutes} == {2}
    assert rerouted(result) == {
        1: ([1, 2, 7, 3], [1]),
        2: ([1, 2, 7, 3], [1]),
        3: ([1, 2, 7, 3], [1, 2]),
        4: ([1, 2, 7, 3], [1]),
        5: ([1, 2, 7, 3], [1]),
        6: ([1, 2, 7, 3], [1, 2]),
    }
    assert ref.route(3) == [1, 2, 7, 3]
    # Plans changed: the questions follow them.
    assert ref.not_covered_heading(1, 3) == {3, 6}
    # The corridor stays closed: a route through it is refused, nothing changes.
    refused = ref.order(3, [("change", 3, (1, 2, 3))])
    assert refused.refused is not None and not refused.ok and refused.reroutes == []
    assert ref.route(3) == [1, 2, 7, 3]
    # Nobody uses 2 -> 3 any more: a second report concerns nobody, and is ok.
    again = ref.order(3, [("congested", 2, 3)])
    assert again.ok and again.reroutes == []


def test_paper_detours() -> None:
    via = Reference(paper()).order(3, [("via", 3, 7)])
    assert set(rerouted(via)) == {1, 2, 3, 4, 5, 6}
    assert {tuple(r) for r, _ in rerouted(via).values()} == {(1, 2, 7, 3)}
    full = Reference(paper()).order(3, [("route", 3, (1, 2, 7, 3))])
    assert rerouted(full) == rerouted(via)
    change = Reference(paper()).order(3, [("change", 3, (1, 2, 7, 3))])
    assert rerouted(change) == {3: ([1, 2, 7, 3], [1, 2])}
    # The route does not end at the target: refused.
    ref = Reference(paper())
    assert ref.order(3, [("route", 3, (1, 2, 7))]).refused is not None
    assert ref.order(3, [("change", 3, (1, 2, 7))]).refused is not None
    assert ref.route(3) == [1, 2, 3]


# --- Tiny scenarios, one rule at a time -----------------------------------------


def diamond(**overrides: object) -> GeneratedScenario:
    """1 -> 2 -> 3, with 2 -> 4 -> 3 (shorter) and 2 -> 5 -> 3; 3 -> 6, 4 -> 6.

    UATM 1 covers vp1 and vp3 and every waypoint; agents 1..3 fly from vp1.
    """
    edges = {
        (1, 2): 10,
        (2, 3): 2,
        (2, 4): 3,
        (4, 3): 3,
        (2, 5): 5,
        (5, 3): 5,
        (3, 6): 4,
        (4, 6): 20,
    }
    args: dict[str, object] = {
        "vertiports": range(1, 7),
        "edges": edges,
        "cover": [(1, 1), (1, 3)],
        "covered": {(u, v, 1): (1, n) for (u, v), n in edges.items()},
        "locs": {1: (1, 2, 5), 2: (1, 2, 6), 3: (1, 2, 7)},
        "plans": {1: (1, 2, 3), 2: (1, 2, 3, 6), 3: (1, 2, 4, 6)},
    }
    args.update(overrides)
    return make_scenario(**args)  # type: ignore[arg-type]


def test_inside_the_closed_corridor_not_concerned() -> None:
    sc = diamond(locs={1: (1, 2, 5), 2: (2, 3, 1), 3: (1, 2, 7)})
    result = Reference(sc).order(1, [("congested", 2, 3)])
    assert set(rerouted(result)) == {1}  # 2 is inside 2 -> 3; 3 does not use it
    assert rerouted(result)[1] == ([1, 2, 4, 3], [1])


def test_report_route_is_shortest_in_waypoints() -> None:
    result = Reference(diamond()).order(3, [("congested", 2, 3)])
    assert rerouted(result) == {1: ([1, 2, 4, 3], [1]), 2: ([1, 2, 4, 3, 6], [1])}


def test_no_path_unable() -> None:
    sc = make_scenario(
        vertiports=[1, 2, 3],
        edges={(1, 2): 10, (2, 3): 10},
        cover=[(1, 1)],
        covered={(1, 2, 1): (1, 10)},
        locs={1: (1, 2, 5)},
        plans={1: (1, 2, 3)},
    )
    ref = Reference(sc)
    result = ref.order(1, [("congested", 2, 3)])
    assert unable(result) == [1] and result.reroutes == [] and not result.ok
    assert ref.route(1) == [1, 2, 3]
    assert (2, 3) in ref.closed


def test_nobody_covers_unreachable() -> None:
    sc = diamond(covered={(1, 2, 1): (1, 5)})  # agents 2 and 3 are in the gap
    ref = Reference(sc)
    result = ref.order(1, [("congested", 2, 3)])
    assert set(rerouted(result)) == {1}
    assert result.unreachable == [2]
    assert ref.route(2) == [1, 2, 4, 3, 6]  # held for it: the plan in force from now on


def test_smallest_relaying_uatm() -> None:
    sc = diamond(
        cover=[(1, 1), (2, 2), (3, 3)],
        covered={(1, 2, 1): (1, 5), (1, 2, 2): (6, 10), (1, 2, 3): (5, 10)},
    )
    result = Reference(sc).order(1, [("congested", 2, 3)])
    # agent 1 at 5: UATM 1 and 3 -> direct; agent 2 at 6: UATMs 2, 3 -> relayed by 2.
    assert rerouted(result) == {1: ([1, 2, 4, 3], [1]), 2: ([1, 2, 4, 3, 6], [1, 2])}


def test_speaker_uatm_is_smallest_covering_speaker() -> None:
    sc = diamond(
        cover=[(3, 1), (2, 1), (1, 6)],
        covered={(1, 2, 2): (1, 5), (1, 2, 3): (1, 10)},
    )
    result = Reference(sc).order(1, [("congested", 2, 3)])
    assert rerouted(result) == {1: ([1, 2, 4, 3], [2]), 2: ([1, 2, 4, 3, 6], [2, 3])}


def test_route_refused() -> None:
    ref = Reference(diamond())
    for clause in [
        ("route", 3, (1, 3)),  # no corridor 1 -> 3
        ("route", 3, (1, 2, 4)),  # does not end at the target
        ("change", 1, (1, 2, 4, 6)),  # agent 1's target is vp3
        ("change", 1, (1, 3)),
    ]:
        result = ref.order(1, [clause])
        assert result.refused is not None and not result.ok, clause
    # Closed corridor, closed by the same sentence: refused, and nothing changes.
    result = ref.order(1, [("congested", 2, 4), ("route", 3, (1, 2, 4, 3))])
    assert result.refused is not None
    assert ref.closed == set()
    ref.order(1, [("congested", 5, 3)])
    assert ref.order(1, [("route", 3, (1, 2, 5, 3))]).refused is not None
    assert ref.route(1) == [1, 2, 3]


def test_full_route_and_current_corridor_not_on_it() -> None:
    sc = diamond(locs={1: (1, 2, 5), 2: (2, 3, 1), 3: (1, 2, 7)})
    result = Reference(sc).order(1, [("route", 3, (2, 4, 3))])
    # agent 1 (heading to vp3) is on 1 -> 2, not on the route; 2 and 3 head to vp6.
    assert sorted(unable(result)) == [1] and result.reroutes == []
    result = Reference(sc).order(1, [("route", 3, (1, 2, 5, 3))])
    assert rerouted(result) == {1: ([1, 2, 5, 3], [1])}
    assert unable(result) == []
    sc2 = diamond(plans={1: (1, 2, 3), 2: (1, 2, 3), 3: (1, 2, 4, 6)})
    result = Reference(sc2).order(1, [("route", 3, (1, 2, 5, 3))])
    assert rerouted(result) == {1: ([1, 2, 5, 3], [1]), 2: ([1, 2, 5, 3], [1])}
    change = Reference(sc).order(1, [("change", 2, (1, 2, 3, 6))])
    assert rerouted(change) == {2: ([2, 3, 6], [1])}  # the part from U onwards


def test_via_skips_agents_passing_w() -> None:
    ref = Reference(diamond())
    result = ref.order(1, [("via", 6, 4)])
    # agent 3 already passes vp4; agent 2 is rerouted through it.
    assert rerouted(result) == {2: ([1, 2, 4, 3, 6], [1])}
    result = ref.order(1, [("via", 3, 5)])
    assert rerouted(result) == {1: ([1, 2, 5, 3], [1])}
    # Nobody heading to vp6 avoids vp4 now: concerned nobody, not ok.
    assert not ref.order(1, [("via", 6, 4)]).ok


def test_one_sentence_one_order() -> None:
    ref = Reference(diamond())
    result = ref.order(1, [("congested", 2, 3), ("via", 6, 3)])
    assert rerouted(result) == {
        1: ([1, 2, 4, 3], [1]),  # report only
        2: ([1, 2, 4, 3, 6], [1]),  # passes vp3 already: report only
        3: ([1, 2, 4, 3, 6], [1]),  # via vp3, avoiding 2 -> 3 closed first
    }
    assert len(result.reroutes) == 3
    # The first detour clause concerning an agent wins.
    sc = diamond(
        locs={1: (1, 2, 5), 4: (1, 2, 8)},
        plans={1: (1, 2, 3), 4: (1, 2, 5, 3)},
    )
    result = Reference(sc).order(1, [("via", 3, 5), ("via", 3, 4)])
    assert rerouted(result) == {1: ([1, 2, 5, 3], [1]), 4: ([1, 2, 4, 3], [1])}


def test_ties_smallest_sequence_and_zero_waypoints() -> None:
    sc = make_scenario(
        vertiports=range(1, 7),
        edges={(1, 2): 5, (2, 6): 10, (2, 5): 2, (5, 6): 2, (2, 4): 4, (4, 6): 0},
        cover=[(1, 1)],
        covered={(1, 2, 1): (1, 5)},
        locs={1: (1, 2, 1)},
        plans={1: (1, 2, 6)},
    )
    result = Reference(sc).order(1, [("congested", 2, 6)])
    assert rerouted(result) == {1: ([1, 2, 4, 6], [1])}  # 4 + 0 == 2 + 2, [2,4,6] < [2,5,6]


def test_interpretations_of_routes() -> None:
    # Agent on 1 -> 2 heading to 3; the only way from 2 avoiding 2 -> 3 goes back via 1.
    sc = make_scenario(
        vertiports=[1, 2, 3, 4],
        edges={(1, 2): 5, (2, 1): 5, (2, 3): 5, (1, 4): 1, (4, 3): 1},
        cover=[(1, 1)],
        covered={(1, 2, 1): (1, 5)},
        locs={1: (1, 2, 1)},
        plans={1: (1, 2, 3)},
    )
    simple = Reference(sc, Interpretation("simple")).order(1, [("congested", 2, 3)])
    assert unable(simple) == [1]
    literal = Reference(sc, Interpretation("literal")).order(1, [("congested", 2, 3)])
    assert rerouted(literal) == {1: ([1, 2, 1, 4, 3], [1])}


# --- The generator ---------------------------------------------------------------


def strongly_connected(sc: GeneratedScenario) -> bool:
    corridors = sc.corridors()
    for start in sc.vertiports:
        seen = {start}
        todo = [start]
        while todo:
            u = todo.pop()
            for a, b in corridors:
                if a == u and b not in seen:
                    seen.add(b)
                    todo.append(b)
        if seen != set(sc.vertiports):
            return False
    return True


def test_generator_deterministic_and_well_formed() -> None:
    zero, both, one_way, idle = False, False, False, False
    for seed in SEEDS:
        sc = generate(seed)
        assert sc == generate(seed)
        assert strongly_connected(sc), seed
        corridors = sc.corridors()
        zero |= any(n == 0 for _, _, n in sc.edges)
        both |= any((v, u) in corridors for u, v in corridors)
        one_way |= any((v, u) not in corridors for u, v in corridors)
        idle |= len(sc.locs) < len(sc.agents)
        for a, u, v, p in sc.locs:
            assert 1 <= p <= sc.waypoints(u, v), seed
            plan = sc.plan(a)
            assert plan is not None and len(set(plan)) == len(plan), seed
            assert (u, v) in pairwise(plan), seed
            assert all(c in corridors for c in pairwise(plan)), seed
        assert {a for a, *_ in sc.locs} == {a for a, _ in sc.plans}
        for u, v, _, lo, hi in sc.covered:
            assert 1 <= lo <= hi <= sc.waypoints(u, v)
        assert sc.speaker_candidates(), seed
    assert zero and both and one_way and idle
    assert generate(3, vertiports=6, agents=5, uatms=2).vertiports == tuple(range(1, 7))


def test_generator_to_asp_round_trip() -> None:
    rule, fact = False, False
    for seed in SEEDS:
        sc = generate(seed)
        text = sc.to_asp()
        assert ground_atoms(text) == sc.atoms(), seed
        lines = [x for x in text.splitlines() if x.startswith("covered_wp(")]
        rule |= any(":-" in x for x in lines)
        fact |= any(":-" not in x for x in lines)
        if len(sc.covered) >= 2:
            assert any(":-" in x for x in lines) and any(":-" not in x for x in lines)
    assert rule and fact


def test_generator_direct_relayed_unreachable_occur() -> None:
    kinds: set[str] = set()
    for seed in SEEDS:
        sc = generate(seed)
        ref = Reference(sc)
        s = ref.speaker_uatm(sc.speaker_candidates()[0])
        for a in ref.active():
            cov = ref.coverers(a)
            kinds.add("direct" if s in cov else "relayed" if cov else "unreachable")
    assert kinds == {"direct", "relayed", "unreachable"}
