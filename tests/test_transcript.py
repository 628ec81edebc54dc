"""Transcripts: the reader, ``uatm replay`` and ``--check``, and the two transcripts shipped."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import ROOT, Run

from assistant.core.errors import InputError
from assistant.dialogue.reply import Reply
from assistant.dialogue.session import Session
from assistant.interfaces import cli
from assistant.interfaces.transcript import (
    Exchange,
    Outcome,
    parse_speaker,
    read_transcript,
    replay,
)
from assistant.world.scenario import load_scenario

PAPER = ROOT / "transcripts" / "paper.txt"
ERRORS = ROOT / "transcripts" / "errors.txt"


def run_main(capsys: pytest.CaptureFixture[str], *argv: str) -> Run:
    code = cli.main(list(argv))
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return Run(code, captured.out, captured.err)


def answer(text: str, sentence: str = "?") -> Reply:
    return Reply(input=sentence, ok=True, kind="answer", text=text)


# ---------------------------------------------------------------------- reader


def test_reader(tmp_path: Path) -> None:
    path = tmp_path / "t.txt"
    path.write_text(
        "# comment\n"
        "@as vp3\n"
        "\n"
        "> Which agents are covered by UATM 1?\n"
        "UATM 1 covers agents\n"
        "   1, 2, 4 and 5.\n"
        "\n"
        "> Where is agent 3?\n"
        "> Where is agent 1?\n"
        "# a comment between the sentence and its reply\n"
        "Agent 1 is somewhere.\n",
        encoding="utf-8",
    )
    transcript = read_transcript(path)
    assert transcript.speaker == 3
    assert transcript.scenario is None
    assert transcript.exchanges == (
        Exchange(
            4, "Which agents are covered by UATM 1?", "UATM 1 covers agents\n1, 2, 4 and 5.", (5, 6)
        ),
        Exchange(8, "Where is agent 3?", None, ()),
        Exchange(9, "Where is agent 1?", "Agent 1 is somewhere.", (11,)),
    )


def test_scenario_directive_is_relative_to_the_transcript(tmp_path: Path, tiny: Path) -> None:
    sub = tmp_path / "sub"
    sub.mkdir()
    path = sub / "t.txt"
    path.write_text("@scenario ../tiny.lp\n> Where is agent 1?\n", encoding="utf-8")
    assert read_transcript(path).scenario == tiny.resolve()


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("UATM 1 covers agents 1, 2, 4 and 5.\n", 1, "a reply with no sentence before it"),
        ("# ok\n\n@speaker vp3\n", 3, "unknown directive @speaker"),
        ("@as vpx\n", 1, '@as: "vpx" is not a vertiport'),
        ("@scenario\n", 1, "@scenario needs a file"),
        ("> Where is agent 3?\nAgent 3 is there.\n\n@as vp3\n", 4, "@as after the first sentence"),
        ("> Next step.\n\n@interrupt at 4\n> Run to step 9.\n", 3, "@interrupt needs the step"),
    ],
)
def test_reader_errors(tmp_path: Path, text: str, line: int, message: str) -> None:
    path = tmp_path / "t.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as raised:
        read_transcript(path)
    assert raised.value.message.startswith(f"{path}:{line}: {message}")


@pytest.mark.parametrize(
    ("text", "line"),
    [("Roger.\n> This is the manager of vp3.\n", 1), ("@bogus x\n> Where is agent 3?\n", 1)],
)
def test_replay_reader_errors_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, line: int
) -> None:
    path = tmp_path / "t.txt"
    path.write_text(text, encoding="utf-8")
    run = run_main(capsys, "replay", str(path), "--check")
    assert run.code == 2
    assert run.out == ""
    [message] = run.err.splitlines()  # one line, and the scenario not even loaded
    assert message.startswith(f"uatm: {path}:{line}: ")


def test_replay_unreadable_transcripts(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    run = run_main(capsys, "replay", str(tmp_path / "missing.txt"))
    assert (run.code, run.err) == (
        2,
        f"uatm: {tmp_path / 'missing.txt'}: No such file or directory\n",
    )
    binary = tmp_path / "binary.txt"
    binary.write_bytes(b"> Where is agent 3?\n\xff\xfe\n")
    run = run_main(capsys, "replay", str(binary))
    assert run.code == 2
    assert run.err == f"uatm: {binary}: not UTF-8 text (byte 21)\n"


def test_parse_speaker() -> None:
    assert [parse_speaker(s) for s in ("vp3", "VP 3", "vertiport 12", " 7 ")] == [3, 3, 12, 7]
    for bad in ("vp", "vp0", "three", "vp3x", ""):
        with pytest.raises(InputError):
            parse_speaker(bad)


# ------------------------------------------------------------------------ diff


def test_outcome_matches_with_white_space_folded() -> None:
    exchange = Exchange(4, "Q?", "UATM 1 covers\n  agents 1 and 2.", (5, 6))
    assert Outcome(exchange, answer("UATM 1 covers agents 1 and 2.")).matches
    assert not Outcome(exchange, answer("UATM 1 covers agents 1 and 3.")).matches
    assert Outcome(Exchange(1, "Q?", None), answer("anything")).matches


def test_diff_names_the_lines_and_points_at_the_change() -> None:
    exchange = Exchange(
        12, "Which agents are covered by UATM 1?", "UATM 1 covers agents 1, 2, 4 and 6.", (13,)
    )
    diff = Outcome(exchange, answer("UATM 1 covers agents 1, 2, 4 and 5.")).diff("t.txt")
    lines = diff.splitlines()
    assert lines[0] == "t.txt:12: > Which agents are covered by UATM 1?"
    assert lines[1] == "- line 13: UATM 1 covers agents 1, 2, 4 and 6."
    assert lines[3] == "+ replied: UATM 1 covers agents 1, 2, 4 and 5."
    # the ? lines point at the differing character, under it
    assert lines[2].index("^") == lines[1].index("6")
    assert lines[4].index("^") == lines[3].index("5")


def test_diff_of_a_longer_reply() -> None:
    exchange = Exchange(3, "Why?", "Lead:\n1. One.\n2. Two.", (4, 5, 6))
    diff = Outcome(exchange, answer("Lead:\n1. One.\n2. Three.\n3. Four.")).diff()
    assert diff.splitlines()[0] == "line 3: > Why?"
    assert "- line 6:  2. Two." in diff
    assert "+ replied: 2. Three." in diff
    assert "+ replied: 3. Four." in diff
    assert "One." not in diff  # unchanged lines are left out


# ---------------------------------------------------------------------- replay


def test_replay_paper_check(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "replay", str(PAPER), "--check")
    assert run.code == 0, run.out
    assert run.out == ""  # nothing differs, nothing to show
    count = len(read_transcript(PAPER).exchanges)
    assert count >= 9
    assert run.err.splitlines()[-1] == f"all {count} replies match"
    assert sum(line.startswith("warning: ") for line in run.err.splitlines()) == 1


def test_replay_shows_the_dialogue(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "replay", str(PAPER))
    assert run.code == 0
    lines = run.out.splitlines()
    assert lines[0] == "> This is the manager of vp3."
    assert lines[1] == "Roger, manager of vp3; your orders go through UATM 1."
    assert "> Why was agent 3 rerouted?" in lines


def test_replay_json(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "replay", str(PAPER), "--json")
    replies = run.json()
    assert len(replies) == len(read_transcript(PAPER).exchanges)
    assert all(r["matches"] is True for r in replies)
    assert replies[1]["agents"] == [1, 2, 4, 5]
    assert replies[1]["line"] == 13
    assert replies[4]["kind"] == "order" and len(replies[4]["reroutes"]) == 6
    assert [r["kind"] for r in replies[6:9]] == ["explanation"] * 3
    # "Why was agent 7 rerouted?": it was not (no order concerned it)
    assert replies[9]["kind"] == "explanation" and replies[9]["claim"]["holds"] is False


def changed_copy(tmp_path: Path) -> tuple[Path, int]:
    """A copy of the paper transcript with agent 5 turned into agent 6 in one reply."""
    lines = PAPER.read_text(encoding="utf-8").splitlines()
    number = lines.index("UATM 1 covers agents 1, 2, 4 and 5.") + 1
    lines[number - 1] = "UATM 1 covers agents 1, 2, 4 and 6."
    copy = tmp_path / "changed.txt"
    copy.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return copy, number


def test_replay_check_finds_a_changed_reply(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    copy, number = changed_copy(tmp_path)
    run = run_main(capsys, "replay", str(copy), "--check")
    assert run.code == 1
    out = run.out.splitlines()
    assert out[0] == f"{copy}:{number - 1}: > Which agents are covered by UATM 1?"
    assert out[1] == f"- line {number}: UATM 1 covers agents 1, 2, 4 and 6."
    assert any(
        line.endswith("UATM 1 covers agents 1, 2, 4 and 5.") and line.startswith("+")
        for line in out
    )
    total = len(read_transcript(PAPER).exchanges)
    assert run.err.splitlines()[-1] == f"1 of {total} replies differ: {copy}:{number - 1}"
    # the other replies are not shown
    assert "Roger" not in run.out


def test_replay_check_counts_unchecked_sentences(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "t.txt"
    path.write_text(
        "> Where is agent 3?\n\n> Which agents are covered by UATM 1?\nUATM 1 covers agents 1, 2, 4 and 5.\n"
    )
    run = run_main(capsys, "replay", str(path), "--check")
    assert run.code == 0
    assert run.err.splitlines()[-1] == "all 1 replies match (1 sentences without a reply to check)"


def test_replay_with_own_scenario(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, tiny: Path
) -> None:
    path = tmp_path / "tiny.txt"
    path.write_text(
        "@scenario tiny.lp\n@as vp3\n"
        "> Which agents are covered by UATM 1?\nUATM 1 covers agent 1.\n\n"
        "> UATM 1, the corridor from vp2 to vp3 is congested.\n",
        encoding="utf-8",
    )
    run = run_main(capsys, "replay", str(path), "--check", "--json")
    assert run.code == 0
    covered, order = run.json()
    assert covered["agents"] == [1] and covered["matches"] is True
    assert [r["route"] for r in order["reroutes"]] == [[1, 2, 4, 3]] * 2  # @as vp3 was used
    # --scenario overrides the transcript's @scenario
    run = run_main(
        capsys,
        "replay",
        str(path),
        "--check",
        "--scenario",
        str(ROOT / "encodings/scenarios/paper.lp"),
    )
    assert run.code == 1


def test_replay_console_script(uatm: Callable[..., Run], tmp_path: Path) -> None:
    run = uatm("replay", "transcripts/paper.txt", "--check")
    assert run.code == 0
    assert run.err.count("warning: ") == 1
    copy, number = changed_copy(tmp_path)
    run = uatm("replay", str(copy), "--check")
    assert run.code == 1
    assert f"{copy}:{number - 1}: > Which agents are covered by UATM 1?" in run.out
    assert run.err.count("warning: ") == 1


# ------------------------------------------------------------- errors.txt


def test_errors_transcript_check(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "replay", str(ERRORS), "--check")
    assert run.code == 0, run.out
    assert run.out == ""


def test_errors_transcript_replies(capsys: pytest.CaptureFixture[str]) -> None:
    """Structured: the careless sentences are error replies, each one line with a
    column (when tied to a place) and a suggestion, and none changed the session."""
    replies = run_main(capsys, "replay", str(ERRORS), "--json").json()
    assert all(r["matches"] for r in replies)
    by_input = {r["input"]: r for r in replies}
    errors = [r for r in replies if r["kind"] == "error"]
    assert len(errors) == len(replies) - 2  # all but "This is ..." and the last question
    for reply in errors:
        assert reply["ok"] is False
        assert "\n" not in reply["text"]
        # nothing that looks like Python: a repr, an escape, an exception's name
        python = r"Traceback|Error\b|\\[xu][0-9a-f]{2}|\('|'\)|\[\]|None\b| object at "
        assert not re.search(python, reply["text"]), reply["text"]
    assert by_input["Where is agent 42?"]["error"]["column"] == 16
    assert by_input["Where is agent 99999999999999999999?"]["error"]["column"] == 16
    assert by_input["Whre is agent 3?"]["error"]["suggestion"] == "Where is agent 3?"
    assert "covered" in by_input["Which agents are coverd by UATM 1?"]["error"]["expected"]
    first = by_input["UATM 1, the corridor from vp2 to vp3 is congested."]
    assert first["kind"] == "error" and "reroutes" not in first
    assert replies[-1]["agents"] == [1, 2, 4, 5]


@pytest.mark.parametrize("path", sorted((ROOT / "transcripts").glob("*.txt")), ids=lambda p: p.name)
def test_every_shipped_transcript_replays(capsys: pytest.CaptureFixture[str], path: Path) -> None:
    """Every transcript in ``transcripts/`` replays with every reply as written."""
    run = run_main(capsys, "replay", str(path), "--check")
    assert run.code == 0, run.out
    assert run.err.splitlines()[-1].startswith("all ")


def test_update_writes_the_replies_given_now(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``--update`` fills in missing replies and rewrites changed ones; the
    result replays clean with ``--check``."""
    path = tmp_path / "t.txt"
    path.write_text(
        "# a comment stays\n\n> Where is agent 3?\nAgent 3 is somewhere else.\n\n"
        "> Which agents are covered by UATM 1?\n"
    )
    assert run_main(capsys, "replay", str(path), "--check").code == 1
    assert run_main(capsys, "replay", str(path), "--update").code == 0
    text = path.read_text()
    assert text.startswith("# a comment stays\n")
    assert "Agent 3 is at waypoint 17 of the corridor from vp1 to vp2 at step 1." in text
    assert "UATM 1 covers agents 1, 2, 4 and 5." in text
    assert run_main(capsys, "replay", str(path), "--check").code == 0


def test_interrupt_directive_stops_the_next_run_only(tmp_path: Path, tiny: Path) -> None:
    """``@interrupt at step N`` stops the run of the sentence after it once step
    N is done, as Ctrl-C would; the runs after it are not stopped."""
    path = tmp_path / "t.txt"
    path.write_text(
        f"@scenario {tiny}\n> Next step.\n\n@interrupt at step 3\n> Run to step 6.\n\n"
        "> Run to step 7.\n",
        encoding="utf-8",
    )
    transcript = read_transcript(path)
    assert [e.interrupt for e in transcript.exchanges] == [None, 3, None]
    session = Session(load_scenario(tiny))
    told: list[int] = []

    def interrupt(step: int) -> None:
        told.append(step)
        session.stop_after = (step, "interrupt", "interrupted")

    replies = [o.reply for o in replay(transcript, session.handle, interrupt)]
    assert told == [3]
    assert replies[1].extra["stopped"] == {
        "step": 3,
        "target": 6,
        "by": "interrupt",
        "reason": "interrupted",
    }
    assert not replies[1].ok and replies[2].ok and replies[2].extra["step"] == 7
