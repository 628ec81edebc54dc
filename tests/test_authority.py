"""Who may order what (encodings/authority.lp): a matrix over every manager and
every order form, on the paper scenario, the trip scenario and a generated one.

An order a manager may not give is refused with the rule that forbids it and
changes nothing; an order they may give is never refused for authority (it goes
through, or is refused for what the order itself says, as for anyone).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from clingo import Symbol
from generator import generate

from assistant.core.resources import encoding_path
from assistant.dialogue.session import Session
from assistant.world.scenario import Scenario, load_scenario

PAPER = encoding_path("scenarios/paper.lp")
TRIP = encoding_path("scenarios/trip.lp")


def state(session: Session) -> tuple[int, int, frozenset[Symbol]]:
    atoms = session.state_model().atoms_but(("query",))
    return (len(session.orders), session.now, atoms)


def plan_ends(scenario: Scenario) -> dict[int, tuple[int, int]]:
    """Each agent's plan: (source, target)."""
    legs: dict[int, set[tuple[int, int]]] = {}
    for atom in scenario.atoms_of("plan", 4):
        a, _, u, v = (x.number for x in atom.arguments)
        legs.setdefault(a, set()).add((u, v))
    out = {}
    for a, es in legs.items():
        starts = {u for u, _ in es} - {v for _, v in es}
        ends = {v for _, v in es} - {u for u, _ in es}
        if starts and ends:
            out[a] = (min(starts), min(ends))
    return out


def forms(session: Session) -> Iterator[tuple[str, str, set[int]]]:
    """(addressee, sentence, the vertiports whose manager may say it)."""
    sc = session.scenario
    model = session.state_model()
    ends = plan_ends(sc)
    flying = sorted({a for (a, t, *_r) in model.rows("pos", 5) if t == session.now})
    for u, v in sorted(sc.edges):
        yield "uatm", f"the corridor from vp{u} to vp{v} is congested.", {u, v}
    for g in sorted({t for (_, t) in ends.values()}):
        for w in sorted(sc.vertiports - {g})[:2]:
            yield "uatm", f"detour all agents heading to vp{g} via vp{w}.", {g}
    for a in flying:
        s, g = ends[a]
        u, v = next(
            (u, v) for (b, t, u, v, _) in model.rows("pos", 5) if b == a and t == session.now
        )
        yield f"agent {a}", f"Agent {a}, hold.", {s, g}
        route = [u, v] if v == g else None
        if route:
            yield f"agent {a}", f"Agent {a}, change your route to vp{u}, vp{v}.", {s, g}
    for a, t, v in model.rows("requests_takeoff", 3):
        if t == session.now:
            yield f"agent {a}", f"Agent {a}, cleared for take-off.", {v}
    for a, t, g in model.rows("arrived", 3):
        if t == session.now:
            yield f"agent {a}", f"Agent {a}, cleared to land at vp{g}.", {g}


def sentence(session: Session, addressee: str, text: str) -> str:
    if addressee == "uatm":
        return f"UATM {session.uatm_of(session.speaker or 0)}, {text}"
    return text


def check_matrix(path: Path, steps: int = 0) -> int:
    scenario = load_scenario(path)
    managers = sorted({a.arguments[1].number for a in scenario.atoms_of("cover", 2)})
    checked = 0
    for manager in managers:
        session = Session(scenario, speaker=manager)
        for _ in range(steps):
            session.handle("Next step.")
        for addressee, text, allowed in list(forms(session)):
            said = sentence(session, addressee, text)
            before = state(session)
            reply = session.handle(said)
            denied = "may not" in reply.text
            if manager in allowed:
                assert not denied, (manager, said, reply.text)
            else:
                assert denied and not reply.ok, (manager, said, reply.text)
                assert reply.text.startswith("Unable"), reply.text
                assert state(session) == before, (manager, said)
            if reply.ok and session.orders and session.orders[-1].text == said:
                session.handle("Undo")  # back to the same state for the next form
            checked += 1
    return checked


def test_paper_matrix() -> None:
    assert check_matrix(PAPER) >= 40


def test_trip_matrix_with_clearances() -> None:
    # at the start agent 5 asks for take-off at vp1
    assert check_matrix(TRIP) >= 30
    # at step 21 agents wait over vp3 to land
    assert check_matrix(TRIP, steps=20) >= 10


@pytest.mark.parametrize("seed", [3, 8])
def test_generated_matrix(seed: int, tmp_path: Path) -> None:
    path = tmp_path / f"g{seed}.lp"
    path.write_text(generate(seed).to_asp())
    assert check_matrix(path) > 0


def test_the_refusal_names_the_rule_and_the_words() -> None:
    session = Session(load_scenario(PAPER), speaker=2)
    reply = session.handle("Agent 3, change your route to vp1, vp2, vp7, vp3.")
    assert reply.text.startswith(
        "Unable: the manager of vp2 may not reroute agent 3, whose route neither starts "
        "nor ends at vp2."
    )
    steps = {s["atom"]: s for s in reply.to_json()["steps"]}
    assert steps["refused(1,may_not_reroute(2,3))"]["rule"].startswith("authority.lp:")
    assert steps["answers_to(1,3)"]["holds"] is False
