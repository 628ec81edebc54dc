"""Attacks on the assistant (issue 17), each written as the attack, each refused.

A hostile scenario file (``#const`` rewriting the encodings, ``/dev/zero``), a
hostile journal (cut short, edited with the plain chain recomputed, reordered),
a second writer of the same journal, numbers beyond what clingo holds, and
control characters meant for the terminal.
"""

from __future__ import annotations

import argparse
import json
import os
import stat
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, clean_env, uatm_command, uatm_here

from assistant.audit import chain, journal, reading
from assistant.core.errors import InputError, ScenarioError
from assistant.core.resources import default_scenario, encoding_path
from assistant.dialogue.reply import ERROR
from assistant.dialogue.session import Session
from assistant.interfaces import render
from assistant.world.scenario import load_scenario

VP1_CLOSES = "UATM 1, the corridor from vp2 to vp3 is congested."
VP3_CLOSES = VP1_CLOSES  # the same order, from the manager of vp3: allowed
TRIP = encoding_path("scenarios/trip.lp")


def _paper_with(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "hostile.lp"
    text = default_scenario().read_text(encoding="utf-8")
    path.write_text(text.rstrip("\n") + "\n" + extra, encoding="utf-8")
    return path


# ------------------------------------------------------------------ #const


def test_vp1_may_not_close_a_corridor_of_vp2_and_vp3() -> None:
    """The order the ``#const r=99.`` attack wants through is refused without it."""
    session = Session(load_scenario(default_scenario()), speaker=1)
    reply = session.handle(VP1_CLOSES)
    assert not reply.ok and not session.orders, reply.text


@pytest.mark.parametrize("const", ["r=99", "s=1", "t=3", "not_integer=foo", "n = 3"])
def test_a_scenario_may_not_set_a_constant(tmp_path: Path, const: str) -> None:
    path = _paper_with(tmp_path, f"#const {const}.\n")
    line = len(path.read_text(encoding="utf-8").splitlines())
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert caught.value.line == line and caught.value.file == str(path)
    name = const.split("=")[0].strip()
    assert f"#const {name} is not allowed" in caught.value.message


def test_a_constant_among_facts_is_refused_at_its_line(tmp_path: Path) -> None:
    path = tmp_path / "c.lp"
    path.write_text("vp(a).\n#const not_integer=foo.\nvp(1).\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="#const not_integer is not allowed") as caught:
        load_scenario(path)
    assert caught.value.line == 2


def test_the_constant_attack_as_a_session_would_meet_it(tmp_path: Path) -> None:
    """Were the scenario loaded, vp1's order would go through: it must not load."""
    path = _paper_with(tmp_path, "#const r=99.\n")
    with pytest.raises(ScenarioError, match="parameter of the encodings"):
        Session(load_scenario(path), speaker=1).handle(VP1_CLOSES)


# ------------------------------------------------------------------ the journal


def _journal(path: Path) -> Path:
    """A journal of five lines: the header, three turns (one an order), the seal."""
    s = Session(load_scenario(default_scenario()), speaker=3)
    journal.attach(s, argparse.Namespace(journal=path, command="chat"))
    for sentence in ("Where is agent 3?", VP3_CLOSES, "Why was agent 3 rerouted?"):
        assert s.handle(sentence).ok
    journal.release(s)
    return path


def _lines(path: Path) -> list[bytes]:
    return path.read_bytes().splitlines()


def _write(path: Path, lines: list[bytes]) -> None:
    path.write_bytes(b"".join(x + b"\n" for x in lines))


def _forge(path: Path, records: list[dict[str, Any]], key: bytes | None = None) -> None:
    """Write ``records`` again with their plain chain recomputed (their seq and
    prev renumbered), as a forger without the key (or with it) would."""
    out: list[bytes] = []
    prev: str | None = None
    for k, rec in enumerate(records):
        body = {n: v for n, v in rec.items() if n not in {"seq", "prev", "sha", "mac"}}
        line = chain.encode_line(k, prev, body, key)
        out.append(line)
        prev = chain.line_sha256(line)
    _write(path, out)


def test_an_intact_journal_says_what_was_checked(tmp_path: Path) -> None:
    path = _journal(tmp_path / "j.jsonl")
    verdict = reading.verify(path)
    assert verdict.code == 0, verdict.message
    assert "keyed chain (HMAC-SHA256, key " in verdict.message
    assert "seal (4 lines)" in verdict.message and "not checked" not in verdict.message


@pytest.mark.parametrize("cut", [1, 2, 3, 4])
def test_truncation_is_named(tmp_path: Path, cut: int) -> None:
    path = _journal(tmp_path / "j.jsonl")
    lines = _lines(path)
    _write(path, lines[:-cut])
    left = len(lines) - cut
    verdict = reading.verify(path)
    assert verdict.code == 1
    assert f"{path}:{left}: truncated after line {left}" in verdict.message
    with pytest.raises(InputError, match=f"truncated after line {left}"):
        journal.rebuild(Session(load_scenario(default_scenario())), path)


def test_truncation_with_the_seal_put_back_is_named(tmp_path: Path) -> None:
    """The last three lines removed and the seal kept: it counts more lines."""
    path = _journal(tmp_path / "j.jsonl")
    lines = _lines(path)
    _write(path, lines[:-4] + lines[-1:])
    verdict = reading.verify(path)
    assert verdict.code == 1 and "chain broken" in verdict.message


def test_an_edit_with_the_plain_chain_recomputed_is_named(tmp_path: Path) -> None:
    path = _journal(tmp_path / "j.jsonl")
    records = [json.loads(x) for x in _lines(path)]
    records[1]["reply"]["text"] = "Agent 3 is at vp9."
    _forge(path, records)
    verdict = reading.verify(path)
    assert verdict.code == 1 and "line 1 was changed: it has no keyed hash" in verdict.message
    # nor does it help to write the header as unkeyed and unsealed
    for name in ("key", "sealed"):
        records[0].pop(name)
    _forge(path, records[:-1])
    verdict = reading.verify(path)
    assert verdict.code == 1 and "cannot be verified" in verdict.message
    assert "keyed chain: the journal has none" in verdict.message


def test_a_mac_from_another_key_is_named(tmp_path: Path) -> None:
    path = _journal(tmp_path / "j.jsonl")
    records = [json.loads(x) for x in _lines(path)]
    records[2]["input"] = "UATM 1, the corridor from vp1 to vp2 is congested."
    _forge(path, records, key=b"\x01" * 32)
    verdict = reading.verify(path)
    assert verdict.code == 1 and "its keyed hash does not match" in verdict.message


def test_reordered_lines_are_named(tmp_path: Path) -> None:
    path = _journal(tmp_path / "j.jsonl")
    lines = _lines(path)
    lines[1], lines[2] = lines[2], lines[1]
    _write(path, lines)
    verdict = reading.verify(path)
    assert verdict.code == 1 and ":2: chain broken: line 2 is out of order" in verdict.message


def test_without_the_key_verify_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = _journal(tmp_path / "j.jsonl")
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "elsewhere"))
    verdict = reading.verify(path)
    assert verdict.code == 0
    assert "not checked: keyed chain: the key " in verdict.message
    assert "is not available here" in verdict.message


def test_the_key_is_the_owners_alone(tmp_path: Path) -> None:
    _journal(tmp_path / "j.jsonl")
    key = chain.key_path()
    assert key.exists() and stat.S_IMODE(key.stat().st_mode) == 0o600
    assert chain.key_id(key.read_bytes()) not in key.read_text()  # the id is no key


def test_a_session_killed_between_turns_verifies_and_resumes(tmp_path: Path) -> None:
    """What a kill leaves (the writes are fsync-ed; the process just stops)."""
    path = tmp_path / "j.jsonl"
    s = Session(load_scenario(default_scenario()), speaker=3)
    journal.attach(s, argparse.Namespace(journal=path, command="chat"))
    s.handle(VP3_CLOSES)
    journal.release(s)
    assert reading.verify(path).code == 0
    again = Session(load_scenario(default_scenario()))
    journal.attach(again, argparse.Namespace(journal=None, resume=path, command="chat"))
    assert len(again.orders) == 1 and again.handle("Why was agent 3 rerouted?").ok
    journal.release(again)
    assert reading.verify(path).code == 0


# ------------------------------------------------------------------ two writers


def _holding(path: Path, tmp_path: Path, *args: str) -> subprocess.Popen[str]:
    """A ``uatm chat`` writing ``path``, waiting for its input (holding the journal)."""
    proc = subprocess.Popen(
        [*uatm_command(), "chat", *args],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
        env=clean_env(tmp_path),
        text=True,
    )
    deadline = time.monotonic() + 120
    while not (path.exists() and path.read_bytes().count(b"\n") >= 2):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    return proc


@pytest.mark.parametrize("second", [["--resume"], ["--journal"]])
def test_a_second_writer_is_refused(tmp_path: Path, second: list[str]) -> None:
    path = tmp_path / "j.jsonl"
    first = _holding(path, tmp_path, "--journal", str(path))
    try:
        done = subprocess.run(
            [*uatm_command(), "chat", *second, str(path)],
            input="Where is agent 3?\n",
            capture_output=True,
            text=True,
            cwd=ROOT,
            env=clean_env(tmp_path),
            timeout=120,
        )
        assert done.returncode == 2
        [line] = [x for x in done.stderr.splitlines() if not x.startswith("warning:")]
        expected = "another uatm is writing" if second == ["--resume"] else "already holds"
        assert expected in line, done.stderr
        assert first.poll() is None
        first.communicate("Where is agent 5?\n", timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.communicate()
    assert first.returncode == 0
    assert reading.verify(path).code == 0
    [turn] = [r for r in map(json.loads, _lines(path)) if r["type"] == "turn"]
    assert turn["input"] == "Where is agent 5?"


def test_two_writers_of_a_new_file_in_one_process(tmp_path: Path) -> None:
    """The lock is taken before the file is read: the second is refused whoever wins."""
    path = tmp_path / "j.jsonl"
    fd = chain.lock(path, create=True)
    try:
        s = Session(load_scenario(default_scenario()))
        with pytest.raises(InputError, match="another uatm is writing this journal"):
            journal.attach(s, argparse.Namespace(journal=None, resume=path, command="chat"))
        with pytest.raises(InputError, match="another uatm is writing this journal"):
            chain.Writer.create(path, {"type": "header"})
    finally:
        os.close(fd)


# ------------------------------------------------------------------ unbounded reads


@pytest.mark.parametrize("hostile", ["/dev/zero", "/dev/urandom", "folder", "fifo"])
def test_a_scenario_that_is_no_file_is_refused_unread(
    uatm: Any, tmp_path: Path, hostile: str
) -> None:
    path = Path(hostile) if hostile.startswith("/") else tmp_path / hostile
    if hostile == "folder":
        path.mkdir()
    elif hostile == "fifo":
        os.mkfifo(path)
    began = time.monotonic()
    run = uatm("ask", "--scenario", str(path), "Where is agent 3?")
    assert run.code == 2 and time.monotonic() - began < 30
    [line] = run.err.splitlines()
    assert f"{path}: cannot read the scenario: is " in line and "not a scenario file" in line
    transcript = tmp_path / "t.txt"
    transcript.write_text(f"@scenario {path}\n> Where is agent 3?\n", encoding="utf-8")
    run = uatm("replay", str(transcript))
    assert run.code == 2 and "not a scenario file" in run.err
    for args in (["replay", str(path)], ["audit", "verify", str(path)]):
        run = uatm(*args)
        assert run.code == 2 and "not a" in run.err, (args, run.err)


def test_a_scenario_too_large_is_refused_unread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import assistant.world.scenario.loading as module

    path = tmp_path / "big.lp"
    path.write_text("vp(1).\n" * 1000, encoding="utf-8")
    monkeypatch.setattr(module, "SCENARIO_LIMIT", 6999)
    with pytest.raises(ScenarioError, match="the scenario is 7000 bytes, more than the 6999"):
        load_scenario(path)
    monkeypatch.setattr(module, "SCENARIO_LIMIT", 7000)
    assert load_scenario(path).vertiports == {1}


def test_a_journal_too_large_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import assistant.audit.reading as module

    path = _journal(tmp_path / "j.jsonl")
    monkeypatch.setattr(module, "JOURNAL_LIMIT", path.stat().st_size - 1)
    verdict = reading.verify(path)
    assert verdict.code == 2 and "more than the" in verdict.message


# ------------------------------------------------------------------ numbers


@pytest.mark.parametrize("step", ["2147483648", "9" * 40, "99999999999"])
def test_a_step_beyond_clingo_is_a_clear_error(step: str) -> None:
    session = Session(load_scenario(TRIP), speaker=3)
    for sentence in (VP3_CLOSES, "Run to step 4."):
        assert session.handle(sentence).ok
    reply = session.handle(f"Why was the route of agent 4 delivered only at step {step}?")
    assert reply.kind == ERROR and "too large" in reply.text and "2147483647" in reply.text


def test_a_step_to_come_is_a_clear_error() -> None:
    session = Session(load_scenario(TRIP), speaker=3)
    for sentence in (VP3_CLOSES, "Run to step 4."):
        assert session.handle(sentence).ok
    reply = session.handle("Why was the route of agent 4 delivered only at step 2147483647?")
    assert reply.kind == ERROR and "step 2147483647 has not come yet" in reply.text
    assert session.handle("Why was the route of agent 4 delivered only at step 4?").ok


# ------------------------------------------------------------------ the terminal


@pytest.mark.parametrize(
    "control", ["\x1b[2J", "\x00", "\x07", "\x9b31m", "\u202e", "\x1b]0;x\x07"]
)
def test_control_characters_reach_the_terminal_escaped(tmp_path: Path, control: str) -> None:
    sentence = f"Where is agent {control}3?"
    runs = [uatm_here(tmp_path, "chat", input=sentence + "\n")]
    if "\x00" not in control:  # no NUL in a command line
        runs.append(uatm_here(tmp_path, "ask", sentence))
    for run in runs:
        shown = run.out + run.err
        assert control not in shown
        assert all(c == "\n" or c.isprintable() for c in shown), repr(shown)
        assert render.safe(control) in shown


def test_safe_keeps_what_prints() -> None:
    text = "Agent 3 is at vp1 -> vp2.\n[bold]é 日本"
    assert render.safe(text) == text
    assert render.safe("a\x1bb\x00c\u202ed") == "a\\x1bb\\x00c\\u202ed"


def test_a_cut_inside_a_line_is_never_intact(tmp_path: Path) -> None:
    """A last line without its line break is a write cut short (SECURITY.md: not
    told from a cut made there on purpose), never intact."""
    path = _journal(tmp_path / "j.jsonl")
    lines = _lines(path)
    path.write_bytes(b"".join(x + b"\n" for x in lines[:-2]) + lines[-2])  # no seal, no "\n"
    verdict = reading.verify(path)
    assert verdict.code == 2 and f"line {len(lines) - 1} is incomplete" in verdict.message
    path.write_bytes(b"".join(x + b"\n" for x in lines[:-1]) + lines[-1])  # the seal's "\n" only
    assert reading.verify(path).code == 0
