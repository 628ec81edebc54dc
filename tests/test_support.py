"""Every explanation step against clingo's own ground rule instances (tests/support.py).

Sessions on the paper's scenario, on encodings/scenarios/trip.lp (relays over
several links, a held route, time) and on generated scenarios ask every why
question about every agent and UATM (rerouted or not, covered or not, relayed,
reached, delivered late), ``Why?`` after the order, and some in detail; every
step of every explanation is checked by ``Support.check``.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from clingo import Symbol
from generator import generate
from support import Support

from assistant.core.resources import default_scenario, encoding_path
from assistant.dialogue.session import Session
from assistant.world.scenario import load_scenario


def questions(session: Session) -> list[str]:
    """Every why question about every agent and UATM of the session."""
    out = []
    uatms = sorted(session.scenario.uatms)
    for a in sorted(session.scenario.agents):
        out += [f"Why was agent {a} rerouted?", f"Why was agent {a} not rerouted?"]
        for m in uatms:
            out += [
                f"Why is agent {a} covered by UATM {m}?",
                f"Why is agent {a} not covered by UATM {m}?",
                f"Why did UATM {m} relay the new route to agent {a}?",
                f"Why did UATM {m} not reach agent {a}?",
            ]
        out.append(f"Why was the route of agent {a} delivered only at step {session.now}?")
    # The shift questions (issue 18), each followed by the Why? that explains its answer.
    sc = session.scenario
    asked = ["Which agents are holding?", "Which corridors are closed?", "What orders stand?"]
    asked += ["What step is it?", "How many agents are waiting to land?"]
    asked += [f"Which agents are in the corridor from vp{u} to vp{v}?" for u, v in sorted(sc.edges)]
    for v in sorted(sc.vertiports):
        asked += [f"Which agents are at vp{v}?", f"Which UATM covers vp{v}?"]
    for a in sorted(sc.agents):
        asked += [f"Which UATMs can reach agent {a}?", f"When will agent {a} land?"]
    for q in asked:
        out += [q, "Why?"]
    return out


@dataclass(frozen=True)
class Asked:
    """A session's replies: ``Why?`` after each of its orders, with the answer set
    it was asked in; then every why question (``questions``, the first ``detail``
    of them in detail), with the answer set after them (the questions only add
    their own atoms, tests/test_shift.py checks it: one grounding of it supports
    every reply)."""

    name: str
    after_orders: tuple[tuple[frozenset[Symbol], dict[str, Any]], ...]
    atoms: frozenset[Symbol]
    replies: tuple[dict[str, Any], ...]


def ask_session(name: str, session: Session, orders: list[str], detail: int = 3) -> Asked:
    """Give the orders, ask ``Why?`` after each, then every why question."""
    after: list[tuple[frozenset[Symbol], dict[str, Any]]] = []
    for order in orders:
        session.handle(order)
        # As the order left the model (one not kept is explained before it is given up).
        atoms = session.reasoner.model().atoms
        after.append((atoms, session.handle("Why?").to_json()))
    asked = []
    for k, q in enumerate(questions(session)):
        if k < detail:
            q = q[:-1] + " in detail?"
        asked.append(session.handle(q).to_json())
    return Asked(name, tuple(after), session.state_model().atoms, tuple(asked))


def check_session(asked: Asked) -> tuple[int, int]:
    """Check every explanation of ``asked``: (replies, steps) checked."""
    replies = [(Support(atoms), r) for atoms, r in asked.after_orders]
    support = Support(asked.atoms)
    replies += [(support, r) for r in asked.replies]
    explained = [(s, r) for s, r in replies if r["ok"] and r["kind"] == "explanation"]
    began = time.perf_counter()
    steps = sum(s.check(r["steps"], r["roots"]) for s, r in explained)
    CHECKING.append(time.perf_counter() - began)
    return len(explained), steps


@cache
def asked_sessions() -> tuple[Asked, ...]:
    """The sessions of the check, asked once: the paper's (two orders from vp3,
    one from vp1), the trip's (a report, then two steps), ten generated ones.
    ``tests/test_templates.py`` reads them too (one worker runs both: their
    group)."""
    cases: list[tuple[str, Session, list[str]]] = [
        (
            "paper",
            Session(load_scenario(default_scenario()), speaker=3),
            [
                "UATM 1, the corridor from vp2 to vp3 is congested.",
                "UATM 1, detour all agents heading to vp3 via vp7.",
            ],
        ),
        (
            "paper vp1",
            Session(load_scenario(default_scenario()), speaker=1),
            ["UATM 1, the corridor from vp1 to vp2 is congested."],
        ),
        (
            "trip",
            Session(load_scenario(encoding_path("scenarios/trip.lp")), speaker=3),
            ["UATM 1, the corridor from vp2 to vp3 is congested.", "Next step.", "Next step."],
        ),
    ]
    with tempfile.TemporaryDirectory() as folder:
        for seed in range(10):
            session, orders = generated(seed, Path(folder))
            cases.append((f"seed {seed}", session, orders))
        return tuple(ask_session(*case) for case in cases)


#: The time each ``check_session`` spent checking (not asking).
CHECKING: list[float] = []


def generated(seed: int, folder: Path) -> tuple[Session, list[str]]:
    scenario = generate(seed)
    path = folder / f"seed{seed}.lp"
    path.write_text(scenario.to_asp())
    speakers = scenario.speaker_candidates()
    speaker = speakers[seed % len(speakers)]
    session = Session(load_scenario(path), speaker=speaker)
    uatm = session.uatm_of(speaker)
    used: dict[tuple[int, int], int] = {}
    for _, stops in scenario.plans:
        for corridor in zip(stops, stops[1:]):
            used[corridor] = used.get(corridor, 0) + 1
    corridors = sorted(used, key=lambda c: -used[c])[:2]
    return session, [
        f"UATM {uatm}, the corridor from vp{u} to vp{v} is congested." for u, v in corridors
    ]


#: At least this many replies and steps are checked (the counts of this suite
#: when it was written, rounded down: a change that makes fewer explanations
#: is seen).
MINIMUM_REPLIES = 1000
MINIMUM_STEPS = 20_000


@pytest.mark.xdist_group("asked_sessions")
def test_every_step_is_a_ground_rule_instance() -> None:
    began = time.perf_counter()
    total_replies = total_steps = 0
    for asked in asked_sessions():
        replies, steps = check_session(asked)
        print(f"{asked.name}: {replies} explanations, {steps} steps")
        total_replies += replies
        total_steps += steps
    took = time.perf_counter() - began
    print(
        f"support check: {total_replies} explanations, {total_steps} steps checked in"
        f" {sum(CHECKING):.1f} s ({took:.1f} s with the sessions and the support groundings)"
    )
    assert total_replies >= MINIMUM_REPLIES and total_steps >= MINIMUM_STEPS


def test_the_oracle_can_fail() -> None:
    """A step with a premise left out, one with a false atom said to hold, and a
    why-not that names no failed condition of a rule: each is caught."""
    session = Session(load_scenario(default_scenario()), speaker=3)
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    support = Support(session.state_model().atoms)
    steps = session.handle("Why was agent 3 rerouted?").to_json()["steps"]
    assert support.check(steps, [len(steps)])
    root = dict(steps[-1])
    with pytest.raises(AssertionError):
        support.check([*steps[:-1], {**root, "premises": root["premises"][1:]}])
    with pytest.raises(AssertionError):
        support.check([*steps[:-1], {**root, "holds": False}])
    steps = session.handle("Why was agent 8 not rerouted?").to_json()["steps"]
    assert support.check(steps, [len(steps)])
    root = dict(steps[-1])
    with pytest.raises(AssertionError):
        support.check([*steps[:-1], {**root, "premises": root["premises"][1:]}], [len(steps)])
