"""The ``uatm`` command: ``ask --json`` fields, exit statuses, scenarios, no tracebacks.

Most tests call ``assistant.interfaces.cli.main`` in this process (its output captured); a
few run the real ``uatm`` console script in a child process.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from conftest import Run, clean_env, uatm_command

from assistant.core.resources import default_scenario
from assistant.dialogue.session import Session
from assistant.interfaces import cli

COVERED = "Which agents are covered by UATM 1?"
CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."


def run_main(capsys: pytest.CaptureFixture[str], *argv: str) -> Run:
    """``uatm ARGV`` in this process."""
    code = cli.main(list(argv))
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return Run(code, captured.out, captured.err)


def ask_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, list[dict[str, Any]]]:
    run = run_main(capsys, "ask", "--json", *argv)
    return run.code, run.json()


def check_types(reply: dict[str, Any]) -> None:
    """The fields every reply has, with their types."""
    assert isinstance(reply["input"], str)
    assert isinstance(reply["ok"], bool)
    assert reply["kind"] in {"answer", "order", "explanation", "error"}
    assert isinstance(reply["text"], str) and reply["text"]
    assert "\n" not in reply["text"] or reply["kind"] == "explanation"


# ------------------------------------------------------------------ ask --json


def test_ask_json_covered(capsys: pytest.CaptureFixture[str]) -> None:
    code, replies = ask_json(capsys, COVERED)
    assert code == 0
    [reply] = replies
    check_types(reply)
    assert reply["input"] == COVERED
    assert reply["ok"] is True
    assert reply["kind"] == "answer"
    assert reply["agents"] == [1, 2, 4, 5]
    assert all(type(a) is int for a in reply["agents"])
    assert "error" not in reply


def test_ask_json_congestion_report(capsys: pytest.CaptureFixture[str]) -> None:
    code, [reply] = ask_json(capsys, "--as", "vp3", CONGESTED)
    assert code == 0
    check_types(reply)
    assert reply["ok"] is True and reply["kind"] == "order"
    reroutes = {r["agent"]: r for r in reply["reroutes"]}
    assert sorted(reroutes) == [1, 2, 3, 4, 5, 6]
    for agent, r in reroutes.items():
        assert set(r) == {"agent", "step", "route", "via"}
        assert r["step"] == 2
        assert r["route"] == [1, 2, 7, 3]
        assert r["via"] == ([1] if agent in {1, 2, 4, 5} else [1, 2])
    assert reply["unreachable"] == []
    assert reply["unable"] == []


def test_ask_sentences_in_order_in_one_session(capsys: pytest.CaptureFixture[str]) -> None:
    code, replies = ask_json(
        capsys, "This is the manager of vp3.", CONGESTED, "What is the route of agent 3?"
    )
    assert code == 0
    assert [r["input"] for r in replies] == [
        "This is the manager of vp3.",
        CONGESTED,
        "What is the route of agent 3?",
    ]
    assert [r["kind"] for r in replies] == ["answer", "order", "answer"]
    assert len(replies[1]["reroutes"]) == 6  # the session knew the speaker
    assert "vp1 -> vp2 -> vp7 -> vp3" in replies[2]["text"]  # and kept the order


def test_bad_sentence_among_good_ones(capsys: pytest.CaptureFixture[str]) -> None:
    sentences = [COVERED, "Whre is agent 3?", "Where is agent 3?"]
    code, replies = ask_json(capsys, *sentences)
    assert code == 1
    assert [r["input"] for r in replies] == sentences
    assert [r["ok"] for r in replies] == [True, False, True]
    assert [r["kind"] for r in replies] == ["answer", "error", "answer"]
    for reply in replies:
        check_types(reply)
    error = replies[1]["error"]
    assert error["column"] == 1
    assert isinstance(error["expected"], list) and "where" in error["expected"]
    assert all(isinstance(word, str) for word in error["expected"])
    assert error["suggestion"] == "Where is agent 3?"
    assert isinstance(error["message"], str)
    assert replies[2]["position"]["waypoint"] == 17


@pytest.mark.parametrize(
    ("sentence", "column"),
    [("Where is agent 42?", 16), ("Where is agent 99999999999999999999?", 16)],
)
def test_unknown_and_too_large_ids(
    capsys: pytest.CaptureFixture[str], sentence: str, column: int
) -> None:
    code, [reply] = ask_json(capsys, sentence)
    assert code == 1
    assert reply["kind"] == "error" and reply["ok"] is False
    assert reply["error"]["column"] == column
    assert reply["text"].startswith(f"column {column}: ")


def test_order_without_speaker_is_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, [reply] = ask_json(capsys, CONGESTED)
    assert code == 1
    assert reply["kind"] == "error" and reply["ok"] is False
    assert "reroutes" not in reply
    assert reply["error"]["suggestion"] == "This is the manager of vp3."


def test_ask_plain_text(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "ask", COVERED)
    assert run.code == 0
    assert run.out == "UATM 1 covers agents 1, 2, 4 and 5.\n"
    run = run_main(capsys, "ask", COVERED, "Whre is agent 3?")
    assert run.code == 1
    lines = run.out.splitlines()
    assert lines[0] == f"> {COVERED}"
    assert lines[2] == "> Whre is agent 3?"
    assert lines[3].startswith('column 1: I did not understand "Whre"')
    assert len(lines) == 4  # the error is one line


def test_internal_error_is_a_one_line_reply(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(self: Session, text: str) -> Any:
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(Session, "handle", broken)
    code, [reply] = ask_json(capsys, COVERED)
    assert code == 1
    assert reply["kind"] == "error" and reply["ok"] is False
    assert "internal error (RuntimeError: boom second line)" in reply["text"]


# --------------------------------------------------------------- exit status 2


def test_missing_scenario(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    missing = tmp_path / "missing.lp"
    run = run_main(capsys, "ask", "--scenario", str(missing), COVERED)
    assert run.code == 2
    assert run.out == ""
    assert run.err == f"uatm: {missing}: cannot read the scenario: No such file or directory\n"


def test_bad_scenario(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.lp"
    bad.write_text("vp(1..2).\nedge(1, 2).\nedge(2, 9).\n", encoding="utf-8")
    run = run_main(capsys, "ask", "--json", "--scenario", str(bad), COVERED)
    assert run.code == 2
    assert run.out == ""
    [line] = run.err.splitlines()
    assert line.startswith(f"uatm: {bad}:3: ")
    assert "vp9" in line


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ask"], "uatm ask: the following arguments are required: SENTENCE"),
        (["ask", "--json"], "uatm ask: the following arguments are required: SENTENCE"),
        ([], "uatm: the following arguments are required"),
        (
            ["speak", "hello"],
            "uatm: argument {chat,ask,replay,audit,scenario}: invalid choice: 'speak'",
        ),
        (
            ["ask", "--time-limit", "soon", COVERED],
            'uatm ask: argument --time-limit: "soon" is not',
        ),
        (["ask", "--time-limit", "0", COVERED], 'uatm ask: argument --time-limit: "0": the time'),
        (["ask", "--as", "vpx", COVERED], 'uatm: --as: "vpx" is not a vertiport; try: --as vp3'),
        (["ask", "--as", "vp9", COVERED], "uatm: there is no vertiport 9 in this scenario"),
        (["replay"], "uatm replay: the following arguments are required: FILE"),
    ],
)
def test_usage_errors(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    run = run_main(capsys, *argv)
    assert run.code == 2
    assert run.out == ""
    lines = [line for line in run.err.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1, run.err
    assert lines[0].startswith(message), lines[0]


def test_bad_speaker_is_refused_before_the_scenario_loads(
    capsys: pytest.CaptureFixture[str],
) -> None:
    run = run_main(capsys, "ask", "--as", "vp", COVERED)
    assert run.code == 2
    assert "warning:" not in run.err  # the scenario was not even read


def test_help_and_version(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "--help")
    assert run.code == 0 and "chat" in run.out and "replay" in run.out
    run = run_main(capsys, "--version")
    assert run.code == 0 and run.out.startswith("uatm ")


# ------------------------------------------------------------- own scenario


def test_own_scenario(capsys: pytest.CaptureFixture[str], tiny: Path) -> None:
    code, replies = ask_json(
        capsys,
        "--scenario",
        str(tiny),
        "--as",
        "vp3",
        COVERED,
        "Which agents heading to vp3 are not covered by UATM 1?",
        "Where is agent 2?",
        CONGESTED,
        "What is the route of agent 2?",
    )
    assert code == 0
    covered, uncovered, where, order, route = replies
    assert covered["agents"] == [1]
    assert uncovered["agents"] == [2, 3]
    assert where["position"] == {"agent": 2, "step": 1, "corridor": [1, 2], "waypoint": 8}
    assert order["reroutes"] == [
        {"agent": 1, "step": 2, "route": [1, 2, 4, 3], "via": [1]},
        {"agent": 2, "step": 2, "route": [1, 2, 4, 3], "via": [1, 2]},
    ]
    assert "vp1 -> vp2 -> vp4 -> vp3" in route["text"]


def test_own_scenario_names(capsys: pytest.CaptureFixture[str], tiny: Path) -> None:
    code, [reply] = ask_json(capsys, "--scenario", str(tiny), "Where is agent 4?")
    assert code == 1
    assert reply["kind"] == "error"
    assert "1-3" in reply["error"]["message"]  # the scenario's agents, not the paper's
    assert reply["error"]["suggestion"] == ""  # never another agent than the one named


def test_scenario_warnings_once_on_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "ask", COVERED, "Where is agent 3?")
    warnings = [line for line in run.err.splitlines() if line.startswith("warning: ")]
    assert len(warnings) == 1
    assert f"{default_scenario()}:11:" in warnings[0]  # the edge(7, 3) without waypoints
    assert "warning" not in run.out


def test_no_warning_for_a_clean_scenario(capsys: pytest.CaptureFixture[str], tiny: Path) -> None:
    run = run_main(capsys, "ask", "--scenario", str(tiny), COVERED)
    assert run.code == 0 and run.err == ""


# ------------------------------------------------------------------ real runs


def test_console_script_ask_json(uatm: Callable[..., Run]) -> None:
    run = uatm("ask", "--json", COVERED)
    assert run.code == 0
    assert run.json()[0]["agents"] == [1, 2, 4, 5]
    assert run.err.count("warning: ") == 1


def test_console_script_congestion(uatm: Callable[..., Run]) -> None:
    run = uatm("ask", "--json", "--as", "vp3", CONGESTED)
    assert run.code == 0
    [reply] = run.json()
    assert [(r["agent"], r["via"]) for r in reply["reroutes"]] == [
        (1, [1]),
        (2, [1]),
        (3, [1, 2]),
        (4, [1]),
        (5, [1]),
        (6, [1, 2]),
    ]


def test_console_script_exit_codes(uatm: Callable[..., Run], tmp_path: Path) -> None:
    run = uatm("ask", "--json", COVERED, "flibber", "Where is agent 3?")
    assert run.code == 1
    assert [r["ok"] for r in run.json()] == [True, False, True]
    bad = tmp_path / "bad.lp"
    bad.write_text("vp(1).\nedge(1, 5).\n", encoding="utf-8")
    run = uatm("ask", "--scenario", str(bad), COVERED)
    assert run.code == 2 and run.out == ""
    assert run.err.startswith(f"uatm: {bad}:2: ")
    run = uatm("ask")
    assert run.code == 2
    run = uatm("ask", "--as", "vp0", COVERED)
    assert run.code == 2


def test_module_entry_point(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "assistant.interfaces.cli", "ask", "--json", COVERED],
        capture_output=True,
        text=True,
        env=clean_env(tmp_path),
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["agents"] == [1, 2, 4, 5]


def test_broken_pipe_is_quiet(tmp_path: Path) -> None:
    """``uatm ask --json ... | head -1``: no traceback when the reader goes away."""
    proc = subprocess.Popen(
        [*uatm_command(), "ask", "--json", *[COVERED] * 30],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=clean_env(tmp_path),
    )
    assert proc.stdout is not None and proc.stderr is not None
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert json.loads(first)["agents"] == [1, 2, 4, 5]
    assert "Traceback" not in err and "Exception ignored" not in err


def test_bytes_that_are_not_utf8(capsys: pytest.CaptureFixture[str]) -> None:
    """A sentence with bytes that are not UTF-8 (Python keeps them as lone surrogates)."""
    run = run_main(capsys, "ask", "--json", "Where is agent \udcff?", "\ud800")
    assert run.code == 1
    first, second = run.json()
    assert first["input"] == "Where is agent \ufffd?"
    assert first["kind"] == "error" and first["error"]["column"] == 16
    assert second["kind"] == "error"
    run = run_main(capsys, "ask", "Where is agent 3?", "Where is agent \udcff?")
    assert "> Where is agent \ufffd?" in run.out.splitlines()


def test_last_resort_is_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: Any) -> int:
        raise UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte")

    monkeypatch.setattr(cli, "run_ask", broken)
    run = run_main(capsys, "ask", COVERED)
    assert run.code == 1
    lines = [line for line in run.err.splitlines() if not line.startswith("warning: ")]
    assert lines == [
        "uatm: internal error (UnicodeDecodeError: 'utf-8' codec can't decode byte 0xff "
        "in position 0: invalid start byte); please report it"
    ]
