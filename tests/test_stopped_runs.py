"""A long run of time stopped by Ctrl-C or a limit stands at the last step it
completed and says so (``Stopped at step 9 of 200: interrupted.``): the state,
the reply's ``step`` / ``timeline`` and the journal are those of a run to that
step, and a resume of the journal gives that state again. Stopped before its
first step, it changes nothing.

The interrupt is injected into the reasoner's ground calls of step ``k``: before
the step is grounded, between its parts (the control then holds half a step),
or just after its last part (the reasoner holds the step, the session not yet)."""

from __future__ import annotations

import argparse
import io
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from unittest import mock

import pytest
from clingo import Number, Symbol
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assistant.audit import journal
from assistant.core.errors import InputError
from assistant.core.resources import default_scenario
from assistant.dialogue.session import Session
from assistant.interfaces import cli, repl
from assistant.interfaces.render import console
from assistant.world.reason import Reasoner
from assistant.world.scenario import Scenario, load_scenario

CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."
TARGET = 9
#: Where in step k the interrupt comes: the part being grounded when it does.
PLACES = ("settle", "step", "after")
LIMIT = "reasoning took longer than 10 s"


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


@contextmanager
def interrupted_at(k: int, place: str, error: BaseException) -> Iterator[None]:
    """``error`` is raised in the ground calls of step ``k`` (once)."""
    real = Reasoner._ground
    fired: list[bool] = []

    def ground(
        self: Reasoner,
        parts: list[tuple[str, list[Symbol]]],
        facts: Any = (),
        ctl: Any = None,
    ) -> None:
        name, args = parts[0]
        when = {
            "settle": ("settle", [Number(k - 1)]),
            "step": ("step", [Number(k)]),
        }
        if not fired and place in when and (name, args) == when[place]:
            fired.append(True)
            raise error
        real(self, parts, facts, ctl)
        if not fired and place == "after" and (name, args) == ("step", [Number(k)]):
            fired.append(True)
            raise error

    with mock.patch.object(Reasoner, "_ground", ground):
        yield
    assert fired, "the interrupt was never raised"


def journaled(scenario: Scenario, path: Path) -> Session:
    session = Session(scenario, speaker=3)
    journal.attach(session, argparse.Namespace(journal=path, command="chat"))
    return session


def state(session: Session) -> tuple[Any, ...]:
    atoms = session.state_model().atoms_but(("query", "part", "asked_at"))
    return journal.state_of(session), atoms


def turns(path: Path) -> list[dict[str, Any]]:
    lines = [json.loads(x) for x in path.read_text(encoding="utf-8").splitlines()]
    return [r for r in lines if r["type"] == "turn"]


def limit() -> InputError:
    return InputError("Unable: " + LIMIT)


@settings(
    max_examples=10,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    k=st.integers(2, TARGET),
    place=st.sampled_from(PLACES),
    by=st.sampled_from(["interrupt", "limit"]),
)
def test_a_stopped_run_stands_at_its_last_step(
    paper: Scenario, tmp_path_factory: pytest.TempPathFactory, k: int, place: str, by: str
) -> None:
    folder = tmp_path_factory.mktemp("run")
    stopped = journaled(paper, folder / "stopped.jsonl")
    straight = journaled(paper, folder / "straight.jsonl")
    for s in (stopped, straight):
        assert s.handle(CONGESTED).ok
    error: BaseException = KeyboardInterrupt() if by == "interrupt" else limit()
    with interrupted_at(k, place, error):
        if k == 2:  # no step done: nothing changes, the interrupt (or the limit) goes on
            if by == "interrupt":
                with pytest.raises(KeyboardInterrupt):
                    stopped.handle(f"Run to step {TARGET}.")
            else:
                reply = stopped.handle(f"Run to step {TARGET}.")
                assert reply.kind == "error" and reply.text == "Unable: " + LIMIT
        else:
            reply = stopped.handle(f"Run to step {TARGET}.")
    if k > 2:
        reason = "interrupted" if by == "interrupt" else LIMIT
        assert not reply.ok and reply.kind == "step"
        assert reply.text.splitlines()[-1] == f"Stopped at step {k - 1} of {TARGET}: {reason}."
        assert reply.extra["step"] == k - 1 == stopped.now
        assert [r["step"] for r in reply.extra["timeline"]] == list(range(2, k))
        assert reply.extra["stopped"] == {
            "step": k - 1,
            "target": TARGET,
            "by": by,
            "reason": reason,
        }
        expected = straight.handle(f"Run to step {k - 1}.")
        assert reply.extra["timeline"] == expected.extra["timeline"]
        assert reply.extra["messages"] == expected.extra["messages"]
    assert stopped.now == straight.now
    assert state(stopped) == state(straight)
    # the journal holds what stands: the same state after every turn
    a, b = turns(folder / "stopped.jsonl"), turns(folder / "straight.jsonl")
    assert [t["state"] for t in a] == [t["state"] for t in b]
    assert [t["step"] for t in a] == [t["step"] for t in b]
    # and what follows is what follows a run to that step
    for sentence in ("Next step.", "Where is agent 3?", "Why?"):
        one, two = stopped.handle(sentence), straight.handle(sentence)
        assert (one.text, one.extra.get("timeline")) == (two.text, two.extra.get("timeline"))
    # a resume of the journal gives that state again, and goes on alike
    again = Session(paper)
    journal.rebuild(again, folder / "stopped.jsonl")
    assert state(again) == state(stopped)
    assert again.handle("Next step.").text == stopped.handle("Next step.").text


def test_stop_after_replays_a_stopped_run(paper: Scenario) -> None:
    session = Session(paper, speaker=3)
    session.stop_after = (4, "interrupt", "interrupted")
    reply = session.handle("Run to step 20.")
    assert session.now == 4 and session.stop_after is None
    assert reply.text.endswith("Stopped at step 4 of 20: interrupted.")
    assert session.handle("Run to step 6.").ok and session.now == 6  # used once


def test_run_until_a_landing_stopped(tmp_path: Path) -> None:
    from assistant.core.resources import encoding_path

    session = Session(load_scenario(encoding_path("scenarios/trip.lp")), speaker=1)
    assert session.handle("Agent 5, cleared for take-off.").ok
    with interrupted_at(4, "step", KeyboardInterrupt()):
        reply = session.handle("Run until agent 5 lands.")
    assert reply.text.splitlines()[-1] == "Stopped at step 3, before agent 5 landed: interrupted."
    assert session.now == 3


def test_the_commands_say_where_a_run_stopped_and_exit_130(
    paper: Scenario, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    with interrupted_at(5, "step", KeyboardInterrupt()):
        code = cli.main(["ask", "--as", "vp3", "Run to step 9.", "Next step."])
    out = capsys.readouterr().out
    assert code == 130
    assert out.splitlines()[-1] == "Stopped at step 4 of 9: interrupted."
    assert "> Next step." not in out  # interrupted: the command ends there

    buffer = io.StringIO()
    session = Session(paper, speaker=3)
    with interrupted_at(5, "step", KeyboardInterrupt()):
        code = repl._run_lines(session, ["Run to step 9.\n", "Next step.\n"], console(buffer))
    assert code == 130 and session.now == 4
    assert buffer.getvalue().splitlines()[-1] == "Stopped at step 4 of 9: interrupted."


def test_a_run_with_no_step_done_changes_nothing_and_is_not_journaled(
    paper: Scenario, tmp_path: Path
) -> None:
    path = tmp_path / "j.jsonl"
    session = journaled(paper, path)
    before = state(session)
    with interrupted_at(2, "after", KeyboardInterrupt()), pytest.raises(KeyboardInterrupt):
        session.handle("Run to step 5.")
    assert state(session) == before and turns(path) == []
    assert session.handle("Next step.").ok and session.now == 2
