"""The chat: ``uatm chat`` from a pipe, and the prompt_toolkit REPL driven in-process
with a pipe input and a dummy output."""

from __future__ import annotations

import io
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from conftest import Run, clean_env, uatm_command
from prompt_toolkit.history import FileHistory
from prompt_toolkit.input import create_pipe_input
from prompt_toolkit.output import DummyOutput

from assistant.core.resources import default_scenario
from assistant.dialogue.reply import Reply
from assistant.dialogue.session import Session
from assistant.interfaces import repl
from assistant.interfaces.render import console
from assistant.world.scenario import Scenario, load_scenario

COVERED = "Which agents are covered by UATM 1?"
COVERED_REPLY = "UATM 1 covers agents 1, 2, 4 and 5."
WHERE_REPLY = "Agent 3 is at waypoint 17 of the corridor from vp1 to vp2 at step 1."
CTRL_C, CTRL_D, UP, ENTER = "\x03", "\x04", "\x1b[A", "\r"


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


@pytest.fixture(autouse=True)
def state_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    return tmp_path / "state"


def chat(
    session: Session, *keys: str, later: Callable[[Callable[[str], None]], None] | None = None
) -> tuple[int, list[str]]:
    """Run the prompt_toolkit chat on ``keys``; ``later`` may send more keys from a thread."""
    buffer = io.StringIO()
    with create_pipe_input() as pipe:
        for key in keys:
            pipe.send_text(key)
        thread = threading.Thread(target=later, args=(pipe.send_text,)) if later else None
        if thread:
            thread.start()
        code = repl.run_chat(session, input=pipe, output=DummyOutput(), out=console(buffer))
        if thread:
            thread.join()
    return code, buffer.getvalue().splitlines()


def history(state: Path) -> list[str]:
    """The history, oldest first."""
    return list(
        reversed(
            list(FileHistory(str(state / "uatm-assistant" / "history")).load_history_strings())
        )
    )


# ---------------------------------------------------------------- from a pipe


def test_chat_from_a_pipe(uatm: Callable[..., Run]) -> None:
    run = uatm(
        "chat",
        input="This is the manager of vp3.\n"
        "\n"
        "Whre is agent 3?\n"
        "UATM 1, the corridor from vp2 to vp3 is congested.\n"
        "wilco\n"
        "   What is the route of agent 3?   \n",
    )
    assert run.code == 0
    lines = run.out.splitlines()
    assert lines[0::2] == [
        "> This is the manager of vp3.",
        "> Whre is agent 3?",
        "> UATM 1, the corridor from vp2 to vp3 is congested.",
        "> wilco",
        "> What is the route of agent 3?",
    ]
    assert lines[1] == "Roger, manager of vp3; your orders go through UATM 1."
    assert lines[3].startswith('column 1: I did not understand "Whre"')
    # read back with the callsign, as at the prompt; it takes effect on "wilco"
    assert lines[5].startswith("UATM 1, the corridor from vp2 to vp3 is congested. Readback: ")
    assert lines[5].endswith(" Correct?")
    assert "agents 1, 2, 3, 4, 5 and 6 get the route vp1 -> vp2 -> vp7 -> vp3" in lines[7]
    assert lines[9] == "Agent 3's route is vp1 -> vp2 -> vp7 -> vp3, since step 2."
    assert len(lines) == 10
    assert run.err.count("warning: ") == 1


def test_chat_from_a_pipe_quit_and_options(uatm: Callable[..., Run], tiny: Path) -> None:
    run = uatm(
        "chat",
        "--scenario",
        str(tiny),
        "--as",
        "vp3",
        input=f"{COVERED}\nQuit.\nWhere is agent 1?\n",
    )
    assert run.code == 0
    assert run.out.splitlines() == [f"> {COVERED}", "UATM 1 covers agent 1."]


def test_chat_bad_scenario_exits_2(uatm: Callable[..., Run], tmp_path: Path) -> None:
    run = uatm("chat", "--scenario", str(tmp_path / "none.lp"), input=f"{COVERED}\n")
    assert run.code == 2 and run.out == ""


def test_lines_in_process(paper: Scenario) -> None:
    buffer = io.StringIO()
    session = Session(paper)
    lines: Iterator[str] = iter([f"{COVERED}\n", "flibber\n", "exit\n", "never read\n"])
    assert repl._run_lines(session, lines, console(buffer)) == 0
    out = buffer.getvalue().splitlines()
    assert out[:2] == [f"> {COVERED}", COVERED_REPLY]
    assert out[2] == "> flibber" and out[3].startswith("column 1:")
    assert len(out) == 4
    assert next(lines) == "never read\n"


# --------------------------------------------------------------- prompt_toolkit


def test_prompt_chat(paper: Scenario, state_home: Path) -> None:
    session = Session(paper)
    code, out = chat(
        session,
        "This is the manager of vp3.",
        ENTER,
        "Whre is agent 3?",
        ENTER,  # an error does not end the chat
        "Where is ag",
        CTRL_C,  # Ctrl-C drops the line
        "Where is agent 3?",
        ENTER,
        "   ",
        ENTER,  # an empty line is skipped
        CTRL_D,
        COVERED,
        ENTER,  # after Ctrl-D: never read
    )
    assert code == 0
    assert out[0] == repl.GREETING
    assert out[1] == "Roger, manager of vp3; your orders go through UATM 1."
    # an error at the prompt: the sentence, a caret under the word, expected, a suggestion
    assert out[2:4] == ["  Whre is agent 3?", '  ^^^^ I did not understand "Whre" here']
    assert out[4].startswith('  expected "affirm", "agent", ')
    assert out[5] == "  did you mean: Where is agent 3?"
    assert out[6] == WHERE_REPLY
    assert len(out) == 7
    assert session.speaker == 3
    assert history(state_home) == [
        "This is the manager of vp3.",
        "Whre is agent 3?",
        "Where is agent 3?",
    ]
    assert repl.history_path() == state_home / "uatm-assistant" / "history"


def test_prompt_quit_words(paper: Scenario) -> None:
    code, out = chat(Session(paper), COVERED, ENTER, "BYE", ENTER, COVERED, ENTER, CTRL_D)
    assert code == 0
    assert out[1:] == [COVERED_REPLY]


def test_prompt_history_recall(paper: Scenario, state_home: Path) -> None:
    chat(Session(paper), COVERED, ENTER, CTRL_D)
    assert history(state_home) == [COVERED]

    def up_then_enter(send: Callable[[str], None]) -> None:
        time.sleep(0.5)  # the history loads in the background
        send(UP)
        time.sleep(0.3)
        send(ENTER + CTRL_D)

    # a new chat: the history file of the last one is read back
    code, out = chat(Session(paper), later=up_then_enter)
    assert code == 0
    assert out[1:] == [COVERED_REPLY]
    assert history(state_home) == [COVERED]  # prompt_toolkit keeps no repeated entry


def test_prompt_prompt_names_the_speaker(paper: Scenario) -> None:
    session = Session(paper)
    assert repl.prompt_of(session) == "manager> "
    session.handle("This is the manager of vp3.")
    assert repl.prompt_of(session) == "vp3> "


def test_prompt_without_a_history_file(
    paper: Scenario,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("", encoding="utf-8")
    monkeypatch.setenv("XDG_STATE_HOME", str(blocker))  # a file: no folder can be made there
    code, out = chat(Session(paper), COVERED, ENTER, CTRL_D)
    assert code == 0 and out[1:] == [COVERED_REPLY]
    err = capsys.readouterr().err
    assert err.startswith("uatm: no history (") and err.count("\n") == 1


def test_prompt_survives_interrupted_reasoning_and_bugs(
    paper: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    session = Session(paper)
    real = Session.handle
    calls: list[str] = []

    def flaky(self: Session, text: str, confirm: bool = False) -> Reply:
        calls.append(text)
        assert confirm  # the prompt reads orders back before they take effect
        if text == "slow":
            raise KeyboardInterrupt  # Ctrl-C while reasoning
        if text == "buggy":
            raise ValueError("oops")
        return real(self, text, confirm=confirm)

    monkeypatch.setattr(Session, "handle", flaky)
    code, out = chat(session, "slow", ENTER, "buggy", ENTER, COVERED, ENTER, CTRL_D)
    assert code == 0
    assert calls == ["slow", "buggy", COVERED]
    assert out[1] == "(interrupted)"
    assert out[2] == "internal error (ValueError: oops); please report it"  # no column: no caret
    assert out[3] == COVERED_REPLY


def test_is_quit() -> None:
    assert all(repl.is_quit(w) for w in ("quit", "Exit.", " BYE! "))
    assert not any(repl.is_quit(w) for w in ("quitting", "Where is agent 3?", ""))


def test_chat_from_a_pipe_with_bad_bytes(tmp_path: Path) -> None:
    done = subprocess.run(
        [*uatm_command(), "chat"],
        input=b"Where is agent 3?\n\xff\xfe oops\nWhere is agent 1?\n",
        capture_output=True,
        env=clean_env(tmp_path),
        timeout=120,
    )
    assert done.returncode == 0
    out = done.stdout.decode("utf-8").splitlines()  # what was printed is UTF-8
    assert out[2] == "> \ufffd\ufffd oops"
    assert out[3].startswith("column 1: ")
    assert out[5] == "Agent 1 is at waypoint 3 of the corridor from vp1 to vp2 at step 1."
    assert b"Traceback" not in done.stderr
