"""Interchangeable agents (assistant/explain/symmetry.py) and ``Explainer.why_each``.

The arguments that hold agents are read from the rules; they must be exactly
the parameters the doc comments call ``A``.  ``why_each`` gives an agent the
explanation of an interchangeable one, renamed: it must be the explanation
``why`` finds for that agent, on generated scenarios and on a scaled paper
scenario where most agents share one.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from clingo import Symbol
from test_explain import generated_session

from assistant.core.resources import default_scenario
from assistant.core.values import Atom
from assistant.dialogue.session import Session
from assistant.explain import explainer as explain
from assistant.explain.explainer import Explainer, Explanation
from assistant.explain.symmetry import BLANK, AgentSlots, Signatures, agent_slots
from assistant.world.encodings import ENCODINGS
from assistant.world.rules import load_program, read_program
from assistant.world.scenario import load_scenario


def slots_of(tmp_path: Path, text: str) -> AgentSlots | None:
    path = tmp_path / "p.lp"
    path.write_text("#defined agent/1.\n#defined at/2.\n" + text)
    return agent_slots(read_program([path]).rules)


def test_the_rules_and_the_docs_agree_where_agents_are() -> None:
    program = load_program(ENCODINGS)
    slots = agent_slots(program.rules)
    assert slots is not None and not slots.fixed
    for (name, arity), doc in program.docs.items():
        named = {i for i, p in enumerate(doc.params) if re.fullmatch(r"A\d*", p)}
        top = {path[0] for path in slots.of(name, arity) if len(path) == 1}
        assert top == named, (name, doc.params)
    # and inside terms: message(agent(A), ...), query(Q, where(A))
    assert (0, "agent", 1, 0) in slots.of("message", 4)
    assert (1, "where", 1, 0) in slots.of("query", 2)


def test_rules_that_compute_with_or_order_agents_share_nothing(tmp_path: Path) -> None:
    assert slots_of(tmp_path, "next(A, A+1) :- agent(A).\nok(B) :- next(_, B).") is None
    assert slots_of(tmp_path, "first(A) :- agent(A), agent(B), A < B.") is None
    named = slots_of(
        tmp_path, "special(A) :- agent(A), A = 3.\nnear(A) :- agent(A), at(A, P), P < 4."
    )
    assert named is not None and named.fixed == frozenset({3})
    assert named.of("at", 2) == ((0,),) and named.of("near", 1) == ((0,),)


def test_signatures_blank_the_agent_and_set_apart_tangled_ones() -> None:
    slots = agent_slots(load_program(ENCODINGS).rules)
    assert slots is not None
    facts: dict[tuple[str, int], list[Atom]] = {
        ("loc", 5): [("loc", a, 1, 1, 2, p) for a, p in ((1, 5), (2, 5), (3, 6), (4, 5))],
        ("agent", 1): [("agent", a) for a in (1, 2, 3, 4)],
        ("reroute_agent", 3): [("reroute_agent", 1, 1, 4)],
    }
    sigs = Signatures(slots, facts, lambda n, a: facts[(n, a)])
    assert sigs.of(1) == sigs.of(2) == frozenset({("loc", BLANK, 1, 1, 2, 5), ("agent", BLANK)})
    assert sigs.of(3) != sigs.of(1)
    assert sigs.of(4) != sigs.of(1)  # the order names agent 4
    assert slots.rename(("message", ("agent", 1), ("uatm", 2), "x", 1), 1, 2) == (
        "message",
        ("agent", 2),
        ("uatm", 2),
        "x",
        1,
    )


def test_a_clause_and_an_agent_with_the_same_number_are_not_confused(tmp_path: Path) -> None:
    """Agent 2's new route ends at vp5 and clause 2 of the order gives a route to
    vp3: the order is not refused for a route that ends elsewhere than its target
    (the two ends were once one predicate)."""
    path = tmp_path / "clash.lp"
    path.write_text(
        "uatm(1..3). agent(1..3). vp(1..7).\n"
        "edge(1, 2). edge(2, 3). edge(2, 7). edge(7, 3). edge(3, 5). edge(2, 6). edge(6, 5).\n"
        "loc(1, 1, 1, 2, 3). loc(2, 1, 1, 2, 7). loc(3, 1, 1, 2, 12).\n"
        "cover(1, 1). cover(1, 3). cover(2, 2). cover(3, 7).\n"
        "edge_range(1, 2, 1..20). edge_range(2, 3, 1..13). edge_range(2, 7, 1..22).\n"
        "edge_range(3, 5, 1..5). edge_range(2, 6, 1..5). edge_range(6, 5, 1..5).\n"
        "covered_wp(1, 2, 1, P) :- edge_range(1, 2, P).\n"
        "plan(A, 1, 1, 2) :- agent(A). plan(A, 1, 2, 3) :- agent(A). plan(2, 1, 3, 5).\n"
    )
    session = Session(load_scenario(path), speaker=3)
    reply = session.handle(
        "UATM 1, the corridor from vp2 to vp3 is congested; "
        "detour all agents heading to vp3 via vp1, vp2, vp7, vp3."
    )
    assert reply.ok, reply.text
    routes = {r.agent: r.route for r in reply.reroutes or ()}
    assert routes[2][-1] == 5 and routes[1][-1] == routes[3][-1] == 3, reply.text


def rerouted(session: Session) -> list[Symbol]:
    return list(session.state_model().of("rerouted", 2))


def fresh(session: Session) -> Explainer:
    session._explainer = None
    return session.explainer()


def assert_each_is_why(
    session: Session, goals: list[Symbol], monkeypatch: pytest.MonkeyPatch
) -> Explainer:
    """``why_each`` gives each goal ``why``'s explanation, and ``why`` of all the
    goals at once gives the same graph sharing derivations as not."""
    ex = fresh(session)
    each: list[Explanation] = list(ex.why_each(goals))
    alone = fresh(session)
    for goal, expl in zip(goals, each, strict=True):
        assert expl == alone.why(goal), goal
    if goals:
        monkeypatch.setattr(explain, "SHARE_FROM", 2)
        sharing = fresh(session)
        shared = sharing.why(*goals)
        assert sharing._shapes  # it did share
        monkeypatch.setattr(explain, "SHARE_FROM", 1 << 30)
        assert shared == fresh(session).why(*goals)
    return ex


@pytest.mark.parametrize("seed", range(16))
def test_why_each_is_why_on_generated_scenarios(
    seed: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    session = generated_session(seed, tmp_path)
    model = session.state_model()
    goals = [*rerouted(session), *model.of("covers", 3)[:20], *model.of("delivered", 2)]
    assert_each_is_why(session, goals, monkeypatch)


def scaled_paper(tmp_path: Path, agents: int) -> Path:
    """The paper scenario with ``agents`` agents on corridor vp1 -> vp2, at the
    waypoints of the paper's six in turn."""
    text = default_scenario().read_text(encoding="utf-8")
    waypoints = [3, 7, 17, 12, 15, 19]
    locs = "".join(f"loc({a}, 1, 1, 2, {waypoints[(a - 1) % 6]}).\n" for a in range(1, agents + 1))
    text = re.sub(r"^loc\(.*\)\.\n", "", text, flags=re.MULTILINE)
    text = text.replace("agent(1..20).", f"agent(1..{agents}).")
    text = text.replace("A <= 6", f"A <= {agents}").replace("cover(1, 1).", locs + "cover(1, 1).")
    path = tmp_path / "scaled.lp"
    path.write_text(text)
    return path


def test_why_each_searches_once_per_kind_of_agent(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    session = Session(load_scenario(scaled_paper(tmp_path, 48)), speaker=3)
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    session.handle("Agent 7, change your route to vp1, vp2, vp7, vp3.")
    goals = rerouted(session)
    assert len(goals) >= 40
    ex = assert_each_is_why(session, goals, monkeypatch)
    # one search for each of the six waypoints, and two for agent 7: the second
    # order names it, so no other agent is interchangeable with it
    assert len(ex._shapes) == 8, len(ex._shapes)
