"""Time and memory limits of one sentence's reasoning: on expiry the reply is
Unable, the session goes on, and its state is as before the sentence."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest

from assistant.core.errors import ScenarioError
from assistant.core.limits import MEMORY_SLACK
from assistant.core.resources import encoding_path
from assistant.dialogue.session import Session
from assistant.world.scenario import load_scenario

TRIP = encoding_path("scenarios/trip.lp")
BAD = Path(__file__).resolve().parent / "scenarios" / "bad"


def snapshot(s: Session) -> tuple[object, ...]:
    atoms = s.state_model().atoms_but(("query", "part"))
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

    from assistant.interfaces.cli import memory_limit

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
def test_a_dropped_session_frees_its_controls(
    sentences: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Nothing outlives a session that holds its clingo controls (a cache keyed
    by one of its answer sets once kept every refused order's control alive: a
    gigabyte over the differential test, and the memory limit then tripped):
    every control made while the session speaks is gone once it is dropped.
    (Each control is followed by a weak reference, made as it is: counting the
    process's controls would read every object of a worker that ran thousands
    of tests, three times.)"""
    import gc
    import weakref

    import clingo

    scenario = load_scenario(encoding_path("scenarios/paper.lp"))
    made: list[weakref.ref[clingo.Control]] = []
    init = clingo.Control.__init__

    def followed(ctl: clingo.Control, *args: Any, **kwargs: Any) -> None:
        init(ctl, *args, **kwargs)
        made.append(weakref.ref(ctl))

    monkeypatch.setattr(clingo.Control, "__init__", followed)
    session = Session(scenario, speaker=3)
    for sentence in sentences:
        session.handle(sentence)
    assert session.reasoner.controls and all(ref() is not None for ref in made[-1:])
    del session
    gc.collect()
    assert made and [ref for ref in made if ref() is not None] == []


# --- issue 17: limits at load, many errors, a refusal for memory that sticks, inf


def test_a_check_deriving_many_errors_reads_only_the_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import assistant.world.scenario.grounding as grounding
    import assistant.world.scenario.sources as module

    looked: list[object] = []
    real = module._SourceIndex.lookup

    def lookup(self: Any, atom: Any, holds: Any) -> Any:
        looked.append(atom)
        return real(self, atom, holds)

    monkeypatch.setattr(module._SourceIndex, "lookup", lookup)
    path = tmp_path / "many.lp"
    path.write_text(
        "vp(1..2).\nedge(1, 2).\nuatm(1).\nagent(1).\nedge_range(1, 2, 1..5).\nstep(1).\n"
        "loc(2..50001, 1, 1, 2, 1).\n",
        encoding="utf-8",
    )
    began = time.monotonic()
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert time.monotonic() - began < 20
    assert caught.value.line == 7 and "is unknown" in caught.value.message
    assert caught.value.message.endswith("... and 49999 more problems")
    assert 0 < len(looked) <= grounding._LOOKED_UP


def test_many_warnings_are_counted(tmp_path: Path) -> None:
    path = tmp_path / "warn.lp"
    path.write_text(
        "vp(1..2).\nuatm(1).\nagent(1).\nstep(1).\nedge(1, 2).\n"
        + "".join(f"edge(1, {v}).\nvp({v}).\n" for v in range(3, 60)),
        encoding="utf-8",
    )
    warnings = load_scenario(path).warnings
    assert len(warnings) == 20 + 1
    assert warnings[-1] == f"{path}: ... and {58 - 20} more warnings"


def test_the_time_limit_holds_at_load(uatm: Any) -> None:
    began = time.monotonic()
    run = uatm("ask", "--time-limit", "1.5", "--scenario", str(BAD / "unbounded.lp"), "x")
    assert run.code == 2 and "takes more than 1.5 s" in run.err
    assert time.monotonic() - began < 10


def test_the_memory_limit_holds_at_load(uatm: Any, tmp_path: Path) -> None:
    path = tmp_path / "big.lp"
    path.write_text("vp(1..2).\nedge(1, 2).\nstep(X) :- X = 1..5000000.\n", encoding="utf-8")
    run = uatm("ask", "--memory-limit", "100M", "--scenario", str(path), "x")
    assert run.code == 2, run.err
    assert f"{path}:3: grounding and solving the scenario needs more than 100 MB" in run.err


def test_after_a_refusal_for_memory_the_session_goes_on(monkeypatch: pytest.MonkeyPatch) -> None:
    """What the refused sentence grounded is dropped; what clingo keeps for the
    life of the process is not held against the next sentences."""
    import assistant.world.reason as reason

    s = Session(load_scenario(TRIP), speaker=3)
    assert s.handle("Next step.").ok
    before = snapshot(s)
    s.reasoner.memory_limit = 1
    reply = s.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    assert reply.text == "Unable: grounding needs more than 1 byte of memory"
    assert snapshot(s) == before
    # the limit still 1 byte: a sentence that adds little is answered
    for sentence in ("Where is agent 3?", "Which agents are covered by UATM 1?"):
        reply = s.handle(sentence)
        assert reply.ok, reply.text
    # one that grows the memory again is refused again
    floor = s.reasoner._floor
    monkeypatch.setattr(reason, "resident_bytes", lambda: floor + 2 * MEMORY_SLACK)
    assert not s.handle("Where is agent 2?").ok
    monkeypatch.undo()
    s.reasoner.memory_limit = 2 << 30
    assert s.handle("UATM 1, the corridor from vp2 to vp3 is congested.").ok


def test_the_message_names_the_memory_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    import assistant.world.reason as reason

    s = Session(load_scenario(TRIP), speaker=3, memory_limit=3 << 19)  # below any peak
    monkeypatch.setattr(reason, "resident_bytes", lambda: 3 << 30)
    reply = s.handle("Where is agent 3?")
    assert reply.text == "Unable: grounding needs more than 1.5 MB of memory"


@pytest.mark.parametrize(
    "value, message",
    [
        ("inf", "must be a finite number of seconds"),
        ("1e400", "must be a finite number of seconds"),
        ("nan", "is not a number of seconds"),
        ("0", "must be above 0"),
        ("-1", "must be above 0"),
    ],
)
def test_time_limit_option(value: str, message: str) -> None:
    import argparse

    from assistant.interfaces.cli import time_limit

    with pytest.raises(argparse.ArgumentTypeError, match=message):
        time_limit(value)
    assert time_limit("0.5") == 0.5 and time_limit("86400") == 86400
