"""Windows of steps: a session grounded in several controls answers as one.

``Reasoner`` opens a new control when the newest has doubled (``WINDOW``),
seeded with what the rules can still read (``carry_plan``). Each check runs the
same sentences with windows forced to be short and with one control for the
whole session, and compares the answer sets (every atom, the past included),
the replies and the explanations.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from clingo import Symbol
from conftest import ROOT
from test_movement import extended

from assistant.core.resources import encoding_path
from assistant.dialogue.session import Session
from assistant.interfaces.transcript import read_transcript, replay
from assistant.world.encodings import carry_plan
from assistant.world.reason import Reasoner
from assistant.world.scenario import load_scenario

TRIP = encoding_path("scenarios/trip.lp")


def sentences_for(session: Session, rng: random.Random, step: int) -> list[str]:
    """What a manager says at ``step``, chosen from the state (as tests/test_movement.py's drive)."""
    model = session.state_model()
    corridors = sorted(session.scenario.edges)
    out: list[str] = []
    speaker = session.speaker
    uatm = session.uatm_of(speaker) if speaker is not None else 1
    if step in (0, 4) and corridors:
        u, v = rng.choice(corridors)
        out.append(f"UATM {uatm}, the corridor from vp{u} to vp{v} is congested.")
    if step == 7 and corridors:
        u, v = rng.choice(corridors)
        out.append(f"UATM {uatm}, the corridor from vp{u} to vp{v} is clear.")
    if step in (5, 9) and corridors:
        # an order taken back, and one refused: the session starts again from a window
        u, v = rng.choice(corridors)
        out += [f"UATM {uatm}, the corridor from vp{u} to vp{v} is congested.", "Undo"]
        out.append(f"Agent {rng.choice(sorted(session.scenario.agents))}, resume.")
    for a, t, v in sorted(model.rows("requests_takeoff", 3)):
        if t == session.now and rng.random() < 0.6:
            out += [f"This is the manager of vp{v}.", f"Agent {a}, cleared for take-off."]
    for a, t, g in sorted(model.rows("arrived", 3)):
        if t == session.now and rng.random() < 0.5:
            out.append(f"Agent {a}, cleared to land at vp{g}.")
    flying = sorted({a for (a, t, *_rest) in model.rows("pos", 5) if t == session.now})
    if flying and rng.random() < 0.3:
        out.append(f"Agent {rng.choice(flying)}, hold.")
    out += [f"This is the manager of vp{speaker}.", "Next step."]
    return out


def run(path: Path, seed: int, window: float, steps: int) -> tuple[Session, list[str]]:
    """The session after ``steps`` steps of a seeded dialogue, and every reply's text."""
    scenario = load_scenario(path)
    speaker = min(a.arguments[1].number for a in scenario.atoms_of("cover", 2))
    session = Session(scenario, speaker=speaker)
    session.reasoner.window = window
    rng = random.Random(seed)
    said: list[str] = []
    for step in range(steps):
        for sentence in sentences_for(session, rng, step):
            said.append(session.handle(sentence).text)
    model = session.state_model()
    rerouted = sorted({a for (_r, a) in model.rows("rerouted", 2)})
    for agent in rerouted[:2]:
        said.append(session.handle(f"Why was agent {agent} rerouted?").text)
    said.append(session.handle("Show the messages of step 2.").text)
    return session, said


def atoms(session: Session) -> frozenset[Symbol]:
    return session.state_model().atoms


@pytest.mark.parametrize("seed", range(6))
def test_windows_answer_as_one_control(seed: int, tmp_path: Path) -> None:
    path = tmp_path / f"moving{seed}.lp"
    path.write_text(extended(seed))
    short, short_said = run(path, seed, window=1.15, steps=12)
    one, one_said = run(path, seed, window=0, steps=12)
    assert len(short.reasoner.controls) > 2
    assert len(one.reasoner.controls) == 1
    assert short_said == one_said
    assert atoms(short) == atoms(one)


def test_an_order_not_kept_starts_again_from_a_window(tmp_path: Path) -> None:
    """After a refusal the session is rebuilt from its newest window, not from
    the start: the first control stays, and the answer set is the one a single
    control rebuilt from the start has."""
    path = tmp_path / "moving.lp"
    path.write_text(extended(3))
    sessions = []
    for window in (1.15, 0):
        scenario = load_scenario(path)
        speaker = min(a.arguments[1].number for a in scenario.atoms_of("cover", 2))
        session = Session(scenario, speaker=speaker)
        session.reasoner.window = window
        session.handle("Run to step 12.")
        first = session.reasoner.controls[0]
        refused = session.handle(f"Agent {min(scenario.agents)}, resume.")
        assert refused.ok is False or "Unable" in refused.text
        session.handle("Next step.")
        # windows: rebuilt from the newest; one control: from the start
        assert (session.reasoner.controls[0] is first) == (window > 0)
        sessions.append(session)
    short, one = sessions
    assert len(short.reasoner.controls) > 2
    assert atoms(short) == atoms(one)


def test_a_long_replay_leaves_a_window_at_its_step(tmp_path: Path) -> None:
    """A rebuild that grounds many steps again opens a window before the step it
    ends at: a second order refused at that step grounds no earlier step again.
    A short replay opens none. The answer set is the one of a single control."""
    path = tmp_path / "moving.lp"
    path.write_text(extended(3))
    scenario = load_scenario(path)
    speaker = min(a.arguments[1].number for a in scenario.atoms_of("cover", 2))
    refusal = f"Agent {min(scenario.agents)}, resume."
    ends = {}
    for window in (Reasoner.WINDOW, 0):
        session = Session(scenario, speaker=speaker)
        session.reasoner.window = window
        session.handle("Run to step 12.")
        assert session.reasoner.window_start == scenario.first_step  # one window so far
        assert not session.handle(refusal).ok
        session.handle("Where is agent 1?")  # rebuilt from the start: 12 steps again
        assert session.reasoner.window_start == (session.now if window else scenario.first_step)
        older = session.reasoner.controls[:-1]
        assert not session.handle(refusal).ok
        session.handle("Where is agent 1?")
        if window:
            # the checkpoint window opened again from its seed, the older ones kept
            kept = session.reasoner.controls[:-1]
            assert len(kept) == len(older) and all(a is b for a, b in zip(kept, older))
            assert session.reasoner.window_start == session.now
        ends[window] = atoms(session)
    assert ends[Reasoner.WINDOW] == ends[0]
    session = Session(scenario, speaker=speaker)
    session.handle("Run to step 2.")
    assert not session.handle(refusal).ok
    session.handle("Where is agent 1?")
    assert session.reasoner.window_start == scenario.first_step  # a short replay: no window


def test_time_taken_back_starts_again_before_it() -> None:
    """A run that cannot end is taken back to the step it started from, with the
    windows it opened: orders given then are grounded before that step settles."""
    sessions = []
    for window in (1.0001, 0):
        session = Session(load_scenario(TRIP), speaker=1)
        session.reasoner.window = window
        # 200 steps in one sentence: not the sentence time limit on a busy machine
        session.reasoner.time_limit = 600.0
        for sentence in (
            "Next step.",
            "Next step.",
            "This is the manager of vp1.",
            "Agent 2, hold.",
        ):
            assert session.handle(sentence).ok
        stuck = session.handle("Run until agent 2 lands.")
        assert not stuck.ok and "time stays at step 3" in stuck.text, stuck.text
        assert session.now == 3
        for sentence in ("Agent 2, resume.", "Next step.", "Next step."):
            assert session.handle(sentence).ok, sentence
        sessions.append(session)
    short, one = sessions
    assert len(short.reasoner.controls) > 1
    assert atoms(short) == atoms(one)


def test_the_trip_in_short_windows(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(Reasoner, "WINDOW", 1.1)
    transcript = read_transcript(ROOT / "transcripts" / "trip.txt")
    assert transcript.scenario is not None
    session = Session(load_scenario(transcript.scenario), speaker=transcript.speaker)
    outcomes = list(replay(transcript, session.handle))
    assert len(session.reasoner.controls) > 3
    assert [o.exchange.line for o in outcomes if o.checked and not o.matches] == []


def test_the_carry_plan_reads_the_rules() -> None:
    plan = carry_plan()
    # Positions are read one step back (the move), plans on board too.
    assert plan.step_args[("pos", 5)] == 1
    assert plan.lag[("pos", 5)] == 1
    assert plan.lag[("flies", 3)] == 1
    # The moves within a step are never read again once the step is grounded.
    assert plan.lag[("moving", 6)] == 0
    # The scenario's own reasoning is derived again by a new window.
    assert {("wp", 3), ("link", 2), ("edge", 2)} <= plan.reopened
    assert ("pos", 5) not in plan.reopened
    assert "decide" in plan.parts[("leg", 4)] and "base" in plan.parts[("leg", 4)]
