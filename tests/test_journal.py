"""The session journal: what each line holds, the chain, and ``uatm chat --resume``.

The resume test runs the real ``uatm chat --journal J`` in a child process,
kills it with SIGKILL once a given turn is journaled, resumes from J, and
compares the state and the next answers with a run that was not interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, clean_env, uatm_command

from assistant.audit import chain, journal
from assistant.audit.chain import encode_line, line_sha256
from assistant.audit.commands import explanation_of
from assistant.audit.journal import comparable, rebuild
from assistant.audit.reading import read_journal, verify
from assistant.core.errors import InputError
from assistant.core.resources import default_scenario
from assistant.dialogue.reply import Reply
from assistant.dialogue.session import Session
from assistant.explain.explainer import numbered
from assistant.interfaces import cli
from assistant.world.scenario import load_scenario

CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."
DETOUR = "UATM 1, detour all agents heading to vp3 via vp7."

#: The dialogue of the resume test; the first ``KILL_AFTER`` sentences are said
#: before the kill, the others after the resume.
#: A chat from a pipe: every order is read back and confirmed.
DIALOGUE = [
    "This is the manager of vp3.",
    "Which agents are covered by UATM 1?",
    CONGESTED,
    "Correct.",
    "What is the route of agent 3?",
    "Why was agent 3 rerouted?",
    "Undo",
    "Where is agent 3?",
    DETOUR,
    "Wilco.",
    "Why was agent 6 rerouted?",
    "Why was agent 8 not rerouted?",
]
KILL_AFTER = 5


def records(path: Path) -> list[dict[str, Any]]:
    """The records of a journal but its seal (the last line)."""
    out = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    assert out[-1]["type"] == "seal"
    return out[:-1]


def unsealed(path: Path) -> bytes:
    """The journal's bytes without its seal (as a write cut short leaves them)."""
    data = path.read_bytes()
    return data[: data.rstrip(b"\n").rfind(b"\n") + 1]


def session(speaker: int | None = None) -> Session:
    return Session(load_scenario(default_scenario()), speaker=speaker)


def journaled(path: Path, speaker: int | None = None, command: str = "chat") -> Session:
    s = session(speaker)
    journal.attach(s, argparse.Namespace(journal=path, command=command))
    return s


def stable(record: dict[str, Any]) -> dict[str, Any]:
    """A turn without what may differ from run to run: the time, the place in the
    file, and the steps an explanation passes through (see ``journal.comparable``)."""
    out = {k: v for k, v in record.items() if k not in {"time", "seq", "prev", "sha", "mac"}}
    out["reply"] = comparable(record["reply"])
    if record.get("decision"):
        d = dict(record["decision"])
        d["justification"] = numbered(explanation_of(d["justification"]))
        out["decision"] = d
    return out


def rewrite(path: Path, lines: list[dict[str, Any]], key: bytes | None = None) -> None:
    """Write records as a journal with a valid plain chain (a clever forger; with
    ``key``, one who holds the journal key)."""
    out: list[bytes] = []
    prev: str | None = None
    for k, rec in enumerate(lines):
        body = {n: v for n, v in rec.items() if n not in {"seq", "prev", "sha", "mac"}}
        line = encode_line(k, prev, body, key)
        out.append(line)
        prev = line_sha256(line)
    path.write_bytes(b"".join(x + b"\n" for x in out))


# ------------------------------------------------------------------ what a line holds


def test_header_and_turns(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    code = cli.main(
        ["ask", "--as", "vp3", "--journal", str(path), "Where is agent 3?", CONGESTED, "Bogus."]
    )
    capsys.readouterr()
    assert code == 1  # "Bogus." is not understood
    header, where, order = records(path)  # "Bogus." changed nothing: not journaled
    assert header["type"] == "header" and header["format"] == "uatm-journal"
    assert header["version"] == 1 and header["seq"] == 0 and header["prev"] is None
    assert header["program"].startswith("uatm-assistant ")
    assert header["command"] == "ask" and header["speaker"] == 3 and header["start"] == 1
    assert Path(header["scenario"]["path"]) == default_scenario().resolve()
    assert header["scenario"]["sha256"] == chain.file_sha256(default_scenario())
    net = header["network"]
    assert {"from": 1, "to": 2, "waypoints": 20, "first": 1, "last": 20} in net["corridors"]
    assert {"uatm": 1, "from": 1, "to": 2, "ranges": [[1, 15]]} in net["coverage"]

    assert where["type"] == "turn" and where["speaker"] == 3 and where["turn"] == 1
    assert where["input"] == "Where is agent 3?" and where["step"] == 1
    assert where["clauses"][0]["kind"] == "AskWhere" and where["clauses"][0]["agent"] == 3
    assert where["facts"] == [] and where["decision"] is None and where["messages"] == []

    assert order["input"] == CONGESTED
    assert order["addressee"] == {"kind": "UatmRef", "id": 1}
    assert order["clauses"][0]["kind"] == "ReportCongested"
    assert "congested(1,1,2,3)" in order["facts"] and "order_by(1,3)" in order["facts"]
    assert order["reply"]["kind"] == "order"
    assert order["reply"]["reroutes"][2] == {
        "agent": 3,
        "step": 2,
        "route": [1, 2, 7, 3],
        "via": [1, 2],
    }
    d = order["decision"]
    assert d["order"] == 1 and d["turn"] == 2 and d["words"] == CONGESTED and d["step"] == 2
    assert d["speaker"] == 3 and d["through"] == 1 and d["closed"] == [[2, 3]]
    assert d["old_routes"]["3"] == [1, 2, 3]
    j = d["justification"]
    assert j["atoms"] == [f"rerouted(1,{a})" for a in range(1, 7)]
    assert len(j["roots"]) == 6 and j["steps"][j["roots"][-1] - 1]["atom"] == "rerouted(1,6)"
    kinds = [(m["from"], m["to"], m["kind"]) for m in order["messages"]]
    # the message atoms of the order's step, in the order of the protocol
    assert kinds[0] == ("manager:3", "uatm:1", "report")
    assert ("uatm:1", "agent:1", "new_route") in kinds
    assert ("uatm:1", "uatm:2", "relay") in kinds and ("uatm:2", "agent:3", "new_route") in kinds
    assert ("uatm:1", "agent:3", "new_route") not in kinds
    assert kinds.count(("uatm:1", "network", "who_covers")) == 2
    assert kinds[-1] == ("uatm:1", "manager:3", "done")
    assert len(kinds) == 1 + 2 + 2 + 6 + 1
    assert not any(m["derived"] for m in order["messages"])
    assert order["acks"] == []  # acknowledgements come at the next step
    assert order["state"] == {"speaker": 3, "turn": 2, "now": 1, "orders": [1], "pending": False}

    assert verify(path).code == 0


def test_each_line_holds_the_hash_of_the_last(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    s.handle("Which agents are covered by UATM 1?")
    s.handle(CONGESTED)
    raw = path.read_bytes().splitlines()
    for before, line in zip(raw, raw[1:]):
        assert json.loads(line)["prev"] == line_sha256(before)
    for k, line in enumerate(raw):
        assert json.loads(line)["seq"] == k
    assert all(line.isascii() for line in raw)


def test_turn_is_on_disk_before_its_reply_is_shown(tmp_path: Path) -> None:
    """The observer runs before ``handle`` returns, so before any reply is printed."""
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    seen: list[int] = []

    def look(session: Session, reply: Reply, utterance: object) -> None:
        seen.append(len(path.read_bytes().splitlines()))

    s.observers.append(look)  # after the journal's observer
    s.handle("Where is agent 3?")
    s.handle(CONGESTED)
    assert seen == [3, 4]  # the header, the turns, the seal


def test_default_place(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    s = session(3)
    journal.attach(s, argparse.Namespace(journal=None, command="ask"))
    s.handle("Where is agent 3?")
    [found] = (tmp_path / "state" / "uatm-assistant" / "journals").glob("*.jsonl")
    assert found.name.endswith(f"-{os.getpid()}.jsonl")
    assert verify(found).code == 0 and len(records(found)) == 2
    other = session(3)  # a second session of this process in the same second
    journal.attach(other, argparse.Namespace(journal=None, command="ask"))
    assert len(list(found.parent.glob("*.jsonl"))) == 2


def test_default_place_unwritable_warns(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "state"
    blocker.write_text("a file where the folder should be")
    monkeypatch.setenv("XDG_STATE_HOME", str(blocker))
    s = session(3)
    journal.attach(s, argparse.Namespace(journal=None, command="ask"))
    assert "no journal" in capsys.readouterr().err
    assert s.observers == []
    assert s.handle("Where is agent 3?").ok


def test_existing_journal_is_not_overwritten(uatm: Any, tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    path.write_text("something\n")
    run = uatm("ask", "--journal", str(path), "Where is agent 3?")
    assert run.code == 2
    assert "already holds a journal" in run.err and "--resume" in run.err
    assert path.read_text() == "something\n"


def test_replay_and_ask_write_journals(uatm: Any, tmp_path: Path) -> None:
    path = tmp_path / "paper.jsonl"
    run = uatm("replay", "transcripts/paper.txt", "--journal", str(path))
    assert run.code == 0
    lines = records(path)
    assert lines[0]["command"] == "replay" and lines[0]["transcript"] == "transcripts/paper.txt"
    # ten sentences, each a reply ("Why was agent 7 rerouted?" explains that it
    # was not), each journaled
    assert len(lines) == 1 + 10
    assert sum(1 for r in lines if r.get("decision")) == 1


# ------------------------------------------------------------------ resuming


def test_kill_and_resume(tmp_path: Path) -> None:
    env = clean_env(tmp_path)
    killed = tmp_path / "killed.jsonl"
    proc = subprocess.Popen(
        [*uatm_command(), "chat", "--journal", str(killed)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
        env=env,
        text=True,
    )
    assert proc.stdin is not None
    try:
        for sentence in DIALOGUE[:KILL_AFTER]:
            proc.stdin.write(sentence + "\n")
        proc.stdin.flush()
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if killed.exists() and killed.read_bytes().count(b"\n") >= 2 + KILL_AFTER:
                break
            time.sleep(0.05)
        else:
            pytest.fail(f"turn {KILL_AFTER} was never journaled")
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
        for stream in (proc.stdin, proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
    assert proc.returncode == -signal.SIGKILL

    rest = "".join(s + "\n" for s in DIALOGUE[KILL_AFTER:])
    resumed = subprocess.run(
        [*uatm_command(), "chat", "--resume", str(killed)],
        input=rest,
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert "Traceback" not in resumed.stderr

    whole = tmp_path / "whole.jsonl"
    straight = subprocess.run(
        [*uatm_command(), "chat", "--journal", str(whole)],
        input="".join(s + "\n" for s in DIALOGUE),
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )
    assert straight.returncode == 0, straight.stderr

    # the answers after the resume are those of the run that went straight on
    first_after = "> " + DIALOGUE[KILL_AFTER] + "\n"
    assert first_after in straight.stdout
    assert resumed.stdout == straight.stdout[straight.stdout.index(first_after) :]

    # the journal goes on with its chain: one more line says where it resumed
    assert verify(killed).code == 0
    assert "resumed 1 time" in verify(killed).message
    a = [r for r in records(killed) if r["type"] == "turn"]
    b = [r for r in records(whole) if r["type"] == "turn"]
    assert [stable(r) for r in a] == [stable(r) for r in b]
    [resume] = [r for r in records(killed) if r["type"] == "resume"]
    assert resume["turns"] == KILL_AFTER

    # the state rebuilt from either journal is the same
    one, two = session(), session()
    rebuild(one, killed)
    rebuild(two, whole)
    assert [o.decision for o in one.orders] == [o.decision for o in two.orders]
    assert [(o.number, o.turn, o.text) for o in one.orders] == [
        (o.number, o.turn, o.text) for o in two.orders
    ]
    assert (one.now, one.speaker, one.turn) == (two.now, two.speaker, two.turn)
    assert one.speaker == 3 and len(one.orders) == 1


def test_resume_replays_readbacks_and_undo(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    pending = s.handle(CONGESTED, confirm=True)
    assert pending.extra["pending"] is True and not s.orders
    s.handle("correct")
    s.handle("Undo")
    s.handle(DETOUR, confirm=True)
    s.handle("correct")
    s.handle("Why was agent 3 rerouted?")
    turns = [r for r in records(path) if r["type"] == "turn"]
    assert [t["confirm"] for t in turns] == [True, False, False, True, False, False]
    assert turns[1]["decision"]["confirmed"] is True
    assert turns[1]["decision"]["words"] == CONGESTED

    again = session()
    rebuild(again, path)
    assert [o.decision for o in again.orders] == [o.decision for o in s.orders]
    assert (again.turn, again.speaker, again.now) == (s.turn, s.speaker, s.now)
    assert again.handle("What is the route of agent 3?") == s.handle(
        "What is the route of agent 3?"
    )


def test_resume_ends_with_a_pending_readback(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    s.handle(CONGESTED, confirm=True)
    again = session()
    rebuild(again, path)
    assert again.pending is not None and not again.orders
    assert again.handle("correct").ok and len(again.orders) == 1


def test_resume_continues_the_same_file(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    s.handle(CONGESTED)
    journal.release(s)
    again = session()
    journal.attach(again, argparse.Namespace(journal=None, resume=path, command="chat"))
    again.handle("Why was agent 3 rerouted?")
    kinds = [r["type"] for r in records(path)]
    assert kinds == ["header", "turn", "resume", "turn"]
    assert verify(path).code == 0


def test_resume_refuses_another_journal_file(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    journaled(path, 3).handle(CONGESTED)
    with pytest.raises(InputError, match="--resume"):
        journal.attach(session(), argparse.Namespace(journal=tmp_path / "other.jsonl", resume=path))


def test_resume_refuses_a_changed_scenario(uatm: Any, tmp_path: Path) -> None:
    scenario = tmp_path / "paper.lp"
    scenario.write_bytes(default_scenario().read_bytes())
    path = tmp_path / "j.jsonl"
    run = uatm("ask", "--scenario", str(scenario), "--as", "vp3", "--journal", str(path), CONGESTED)
    assert run.code == 0, run.err
    scenario.write_bytes(scenario.read_bytes() + b"\n% changed\n")
    run = uatm("chat", "--resume", str(path))
    assert run.code == 2
    assert "has changed since the journal was written" in run.err and str(scenario) in run.err
    scenario.unlink()
    run = uatm("chat", "--resume", str(path))
    assert run.code == 2 and "cannot be read" in run.err


def test_resume_uses_the_journal_scenario(uatm: Any, tmp_path: Path, tiny: Path) -> None:
    path = tmp_path / "j.jsonl"
    run = uatm(
        "ask", "--scenario", str(tiny), "--as", "vp3", "--journal", str(path), "Where is agent 2?"
    )
    assert run.code == 0, run.err
    run = uatm("chat", "--resume", str(path), input="Where is agent 2?\n")
    assert run.code == 0, run.err
    assert "waypoint 8 of the corridor from vp1 to vp2" in run.out


def test_resume_refuses_a_broken_chain(uatm: Any, tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    journaled(path, 3).handle(CONGESTED)
    lines = path.read_bytes().splitlines()
    lines[1] = lines[1].replace(b"vp2 to vp3", b"vp2 to vp7", 1)
    path.write_bytes(b"".join(x + b"\n" for x in lines))
    run = uatm("chat", "--resume", str(path))
    assert run.code == 2
    assert "line 2" in run.err and "changed" in run.err and "audit verify" in run.err


def test_resume_refuses_a_reply_that_differs(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    s.handle("Which agents are covered by UATM 1?")
    recs = [json.loads(line) for line in path.read_bytes().splitlines()]
    recs[1]["reply"]["text"] = "UATM 1 covers agent 9."
    # a forger without the key: the plain chain recomputed, seal included
    rewrite(path, recs)
    verdict = verify(path)
    assert verdict.code == 1 and "line 1 was changed: it has no keyed hash" in verdict.message
    with pytest.raises(InputError, match=r"cannot resume .* line 1: .* keyed hash"):
        rebuild(session(), path)
    # one with the key (SECURITY.md: not defended): the replay still sees it
    rewrite(path, recs, chain.load_key())
    assert verify(path).code == 0
    with pytest.raises(InputError, match=r"line 2: .* different reply"):
        rebuild(session(), path)


def test_resume_drops_a_last_line_cut_short(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    s.handle(CONGESTED)
    journal.release(s)
    whole = unsealed(path)
    # the process died inside a write: the next line begun where the seal was
    path.write_bytes(whole + b'{"seq":2,"prev":"ab')
    assert verify(path).code == 2
    assert "incomplete" in verify(path).message
    again = session()
    journal.attach(again, argparse.Namespace(journal=None, resume=path, command="chat"))
    assert "cut short" in capsys.readouterr().err
    assert path.read_bytes().startswith(whole)
    assert verify(path).code == 0
    assert len(again.orders) == 1


def test_read_journal_keeps_a_cut_short_line_as_a_problem(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    s = journaled(path, 3)
    s.handle(CONGESTED)
    journal.release(s)
    path.write_bytes(unsealed(path) + b'{"seq":2')
    jf = read_journal(path)
    assert [(p.line, p.kind) for p in jf.problems] == [(3, "incomplete")]
    assert not jf.lines[-1].complete
