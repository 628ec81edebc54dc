"""Time and memory limits of one sentence's reasoning: on expiry the reply is
Unable, the session goes on, and its state is as before the sentence."""

from __future__ import annotations

import pytest

from assistant.resources import encoding_path
from assistant.scenario import load_scenario
from assistant.session import Session

TRIP = encoding_path("scenarios/trip.lp")


def snapshot(s: Session) -> tuple[object, ...]:
    atoms = frozenset(a for a in s.state_model().atoms if a.name not in ("query", "part"))
    return (s.now, s.turn, len(s.orders), s.speaker, atoms)


def test_a_run_past_the_time_limit_stops_at_the_last_step_it_did() -> None:
    """A run of time past the limit stands at the last step it completed and
    says so, its state that of a run to that step; with no step done it is
    Unable and changes nothing. The session goes on."""
    s = Session(load_scenario(TRIP), speaker=3)
    assert s.handle("Next step.").ok
    s.reasoner.time_limit = 0.05
    before = snapshot(s)
    reply = s.handle("Run to step 200.")
    assert not reply.ok
    s.reasoner.time_limit = 10.0
    if reply.kind == "error":
        assert reply.text == "Unable: reasoning took longer than 0.05 s"
        assert snapshot(s) == before
    else:
        k = s.now
        assert 2 < k < 200
        assert reply.text.splitlines()[-1] == (
            f"Stopped at step {k} of 200: reasoning took longer than 0.05 s."
        )
        assert reply.extra["step"] == k
        assert [r["step"] for r in reply.extra["timeline"]] == list(range(3, k + 1))
        assert reply.extra["stopped"] == {
            "step": k,
            "target": 200,
            "by": "limit",
            "reason": "reasoning took longer than 0.05 s",
        }
        straight = Session(load_scenario(TRIP), speaker=3)
        assert straight.handle("Next step.").ok
        assert straight.handle(f"Run to step {k}.").ok
        assert snapshot(s) == snapshot(straight)
    now = s.now
    assert s.handle("Next step.").ok and s.now == now + 1  # the session goes on


def test_an_order_past_the_memory_limit_is_unable_and_changes_nothing() -> None:
    s = Session(load_scenario(TRIP), speaker=3)
    assert s.handle("Next step.").ok
    before = snapshot(s)
    s.reasoner.memory_limit = 1  # any ground call is over it
    reply = s.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    assert not reply.ok and reply.text.startswith("Unable: grounding needs more than")
    s.reasoner.memory_limit = 2 << 30
    assert snapshot(s) == before
    assert s.handle("UATM 1, the corridor from vp2 to vp3 is congested.").ok


@pytest.mark.parametrize(
    "value, ok", [("2G", True), ("512M", True), ("10M", False), ("lots", False)]
)
def test_memory_limit_option(value: str, ok: bool) -> None:
    import argparse

    from assistant.cli import memory_limit

    if ok:
        assert memory_limit(value) >= 64 << 20
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            memory_limit(value)


@pytest.mark.parametrize(
    "sentences",
    [
        ["UATM 1, the corridor from vp2 to vp3 is congested.", "Why?"],
        # refused, and changing nothing: not kept, explained when given
        [
            "UATM 1, the corridor from vp2 to vp3 is congested.",
            "Agent 3, change your route to vp1, vp2, vp3.",
            "Why?",
        ],
        [
            "UATM 1, the corridor from vp2 to vp3 is congested.",
            "UATM 1, detour all agents heading to vp3 via vp7.",
        ],
        ["UATM 1, the corridor from vp2 to vp3 is congested.", "Next step.", "Undo"],
    ],
)
def test_a_dropped_session_frees_its_controls(sentences: list[str]) -> None:
    """Nothing outlives a session that holds its clingo controls (a cache keyed
    by one of its answer sets once kept every refused order's control alive: a
    gigabyte over the differential test, and the memory limit then tripped)."""
    import gc

    import clingo

    scenario = load_scenario(encoding_path("scenarios/paper.lp"))

    def alive() -> int:
        gc.collect()
        return sum(1 for o in gc.get_objects() if isinstance(o, clingo.Control))

    before = alive()
    session = Session(scenario, speaker=3)
    for sentence in sentences:
        session.handle(sentence)
    assert alive() > before
    del session
    assert alive() == before
