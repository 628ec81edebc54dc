"""Readback before commit wherever a person types: the prompt, a pipe into
``uatm chat``, ``uatm ask --confirm`` and ``@readback`` transcripts behave the
same. An order is read back with its addressee's callsign and takes effect only
on ``correct`` / ``affirm`` / ``yes`` / ``wilco``; ``say again`` repeats the
readback and ``Why?`` explains it (it still waits); ``negative`` / ``cancel`` /
``undo`` drop it; any other sentence drops it too, saying so first, and is then
handled as it would be without the readback."""

from __future__ import annotations

import argparse
import io
import json
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, Run
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from prompt_toolkit.input import create_pipe_input
from prompt_toolkit.output import DummyOutput

from assistant.audit import chain, journal
from assistant.core.resources import default_scenario
from assistant.dialogue.phrasing import said_back
from assistant.dialogue.reply import Reply
from assistant.dialogue.session import Session
from assistant.interfaces import cli, repl
from assistant.interfaces.render import console
from assistant.interfaces.transcript import read_transcript
from assistant.language.clauses import (
    AgentRef,
    ChangeRoute,
    Clause,
    ClearedLanding,
    ClearedTakeoff,
    Confirm,
    DetourRoute,
    DetourVia,
    Hold,
    Order,
    ReportClear,
    ReportCongested,
    Resume,
    Span,
    UatmRef,
    Utterance,
)
from assistant.language.parse import parse
from assistant.world.scenario import Scenario, load_scenario

READBACK = ROOT / "transcripts" / "readback.txt"
CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."
ENTER, CTRL_D = "\r", "\x04"

ORDERS = [
    CONGESTED,
    "UATM 1, the corridor from vp2 to vp3 is clear.",
    "UATM 1, detour all agents heading to vp3 via vp7.",
    "Agent 3, hold.",
    "Agent 3, resume.",
    "Agent 3, change your route to vp1, vp2, vp7, vp3.",
]
YES = ["correct", "Affirm.", "yes", "Wilco.", "WILCO"]
NO = ["negative", "Cancel.", "Undo."]
AGAIN = ["Say again.", "say again"]
OTHER = [
    "Where is agent 3?",
    "What is the route of agent 1?",
    "Next step.",
    "Corect.",
    "Help.",
    "This is the manager of vp3.",
]


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


@pytest.fixture(autouse=True)
def state_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    return tmp_path / "state"


def recorded(session: Session) -> list[Reply]:
    """The replies the session gives from now on, in order."""
    replies: list[Reply] = []
    session.observers.append(lambda _s, reply, _u: replies.append(reply))
    return replies


def committed(session: Session) -> list[tuple[int, int, str, Any]]:
    return [(o.number, o.turn, o.text, o.decision) for o in session.orders]


# ------------------------------------------------------------- the words


def test_wilco_confirms() -> None:
    [clause] = parse("Wilco.").clauses
    assert isinstance(clause, Confirm) and clause.yes is True


def _meaning(clause: Clause) -> tuple[object, ...]:
    return (type(clause).__name__,) + tuple(
        getattr(clause, f.name) for f in fields(clause) if f.name != "span"
    )


vps = st.integers(1, 99)
S = Span(0, 0)
uatm_clauses = st.one_of(
    st.builds(ReportCongested, vps, vps, st.just(S)),
    st.builds(ReportClear, vps, vps, st.just(S)),
    st.builds(DetourVia, vps, vps, st.just(S)),
    st.builds(DetourRoute, vps, st.lists(vps, min_size=2, max_size=5).map(tuple), st.just(S)),
)
agent_clauses = st.one_of(
    st.lists(vps, min_size=2, max_size=5).map(lambda r: ChangeRoute(tuple(r), S)),
    st.just(ClearedTakeoff(S)),
    st.builds(ClearedLanding, vps, st.just(S)),
    st.builds(Hold, st.none() | st.integers(1, 99), st.just(S)),
    st.just(Resume(S)),
)
orders = st.one_of(
    st.tuples(
        st.builds(UatmRef, st.integers(1, 9)), st.lists(uatm_clauses, min_size=1, max_size=3)
    ),
    st.tuples(st.builds(AgentRef, st.integers(1, 99)), agent_clauses.map(lambda c: [c])),
)


@given(orders)
def test_the_readback_says_the_order_as_it_was_understood(order: tuple[Any, list[Order]]) -> None:
    """The readback's first sentence (callsign, then the clauses) parses back into
    the very addressee and clauses it reads back."""
    addressee, clauses = order
    text = said_back(Utterance("", addressee, tuple(clauses)), clauses)
    callsign = f"UATM {addressee.id}" if isinstance(addressee, UatmRef) else f"Agent {addressee.id}"
    assert text.startswith(callsign + ", ")
    again = parse(text)
    assert again.addressee == addressee
    assert [_meaning(c) for c in again.clauses] == [_meaning(c) for c in clauses]


# ------------------------------------------------------------- the protocol


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    st.lists(
        st.tuples(
            st.sampled_from(ORDERS),
            st.lists(st.sampled_from(YES + NO + AGAIN + OTHER + ORDERS + ["Why?"]), max_size=2),
        ),
        max_size=4,
    )
)
def test_an_order_takes_effect_only_when_its_readback_is_confirmed(
    paper: Scenario, turns: list[tuple[str, list[str]]]
) -> None:
    """Orders, each followed by what the manager says next (anything)."""
    sentences = [s for order, answers in turns for s in (order, *answers)]
    session = Session(paper, speaker=3)
    for sentence in sentences:
        waiting = session.pending
        readback = session._readback[0] if session._readback is not None else None
        before = committed(session)
        reply = session.handle(sentence, confirm=True)
        after = committed(session)
        words = [c.__class__.__name__ for c in parse(sentence).clauses] if _parses(sentence) else []
        if sentence in YES and waiting is not None:
            # exactly the order read back takes effect, with the reply it had
            assert after == [*before, (*committed_of(waiting), waiting[0].decision)]
            assert reply.text == waiting[1].text and reply.extra["pending"] is False
        else:
            # nothing else commits an order; "undo" while waiting takes back none
            assert len(after) <= len(before)
            if waiting is not None:
                assert after == before
        if waiting is None:
            assert "not_given" not in reply.extra
            continue
        assert readback is not None
        if sentence in AGAIN:
            assert reply.text == readback.text and session.pending is waiting
        elif sentence == "Why?":
            assert session.pending is waiting, "a question about the readback keeps it"
            assert reply.text.endswith("The readback waits: correct or negative?")
        elif sentence in NO:
            assert session.pending is None and reply.text.startswith("Order cancelled: ")
        elif sentence not in YES:
            note = f"Order not given: {waiting[0].text!r} was read back and not confirmed."
            assert reply.text.splitlines()[0] == note
            assert reply.extra["not_given"] == note
            assert session.pending is None or session.pending is not waiting
            assert words != ["Confirm"]
        if reply.extra.get("pending") is True:  # a new readback: callsign first
            assert reply.text.splitlines()[-1].startswith(("UATM 1, ", "Agent 3, "))
            assert reply.text.endswith(" Correct?")


def committed_of(waiting: Any) -> tuple[int, int, str]:
    order = waiting[0]
    return order.number, order.turn, order.text


def _parses(sentence: str) -> bool:
    try:
        parse(sentence)
    except Exception:
        return False
    return True


def test_the_rest_of_a_sentence_is_handled_after_the_order_is_dropped(paper: Scenario) -> None:
    """The sentence said instead of a confirmation gets the reply it gets without
    a readback waiting, after one line saying the order is not given."""
    plain = Session(paper, speaker=3)
    waiting = Session(paper, speaker=3)
    assert waiting.handle(CONGESTED, confirm=True).extra["pending"] is True
    for sentence in ("Where is agent 3?", "What is the route of agent 3?", "Next step.", "flibber"):
        expected = plain.handle(sentence, confirm=True)
        got = waiting.handle(sentence, confirm=True)
        lines = got.text.splitlines() if got is not expected else []
        if sentence == "Where is agent 3?":
            assert lines[0].startswith("Order not given: ")
            lines = lines[1:]
        assert "\n".join(lines) == expected.text
        assert (got.ok, got.kind) == (expected.ok, expected.kind)
    assert waiting.orders == [] and waiting.now == plain.now


def test_a_wrong_confirmation_suggests_the_order_again(paper: Scenario) -> None:
    session = Session(paper, speaker=3)
    session.handle(CONGESTED, confirm=True)
    reply = session.handle("Corect.", confirm=True)
    assert reply.kind == "error" and session.pending is None
    assert reply.error is not None and reply.error.suggestion == CONGESTED


# ------------------------------------------------- the prompt and the pipe alike


def dialogue() -> list[str]:
    return [e.sentence for e in read_transcript(READBACK).exchanges]


def test_a_pipe_commits_what_the_prompt_commits(
    paper: Scenario, uatm: Callable[..., Run], tmp_path: Path
) -> None:
    """The readback transcript's dialogue typed at the prompt (prompt_toolkit on
    a pipe input), read from a pipe in process, and piped into ``uatm chat``:
    the same replies, the same orders committed, the same state."""
    sentences = dialogue()
    assert {"Correct.", "Wilco.", "Say again.", "Negative.", "Undo."} <= set(sentences)

    tty = Session(paper, speaker=3)
    tty_replies = recorded(tty)
    buffer = io.StringIO()
    with create_pipe_input() as pipe:
        for sentence in sentences:
            pipe.send_text(sentence + ENTER)
        pipe.send_text(CTRL_D)
        assert repl.run_chat(tty, input=pipe, output=DummyOutput(), out=console(buffer)) == 0

    piped = Session(paper, speaker=3)
    piped_replies = recorded(piped)
    lines = io.StringIO()
    assert repl._run_lines(piped, [s + "\n" for s in sentences], console(lines)) == 0

    assert [(r.text, r.ok, r.kind) for r in piped_replies] == [
        (r.text, r.ok, r.kind) for r in tty_replies
    ]
    assert len(tty.orders) == 2  # the congestion report and the hold, confirmed
    assert committed(piped) == committed(tty)
    assert (piped.now, piped.turn, piped.pending) == (tty.now, tty.turn, tty.pending)

    # and the real command, from a pipe, journaled: the same orders committed
    path = tmp_path / "piped.jsonl"
    run = uatm("chat", "--as", "vp3", "--journal", str(path), input="\n".join(sentences) + "\n")
    assert run.code == 0, run.err
    assert run.out.count("Correct?") == sum("Correct?" in r.text for r in tty_replies)
    lines = [json.loads(x) for x in path.read_text(encoding="utf-8").splitlines()][1:]
    turns = [t for t in lines if t.get("type") != chain.SEAL]  # the seal counts the lines
    decisions = [t["decision"] for t in turns if t.get("decision")]
    assert [(d["order"], d["words"]) for d in decisions] == [(o.number, o.text) for o in tty.orders]
    assert turns[-1]["state"] == journal.state_of(tty)
    again = Session(paper)
    journal.rebuild(again, path)
    assert committed(again) == committed(tty) and again.now == tty.now


def test_input_ending_while_a_readback_waits(uatm: Callable[..., Run]) -> None:
    run = uatm("chat", "--as", "vp3", input=CONGESTED + "\n")
    assert run.code == 0
    assert run.out.splitlines()[-1] == (
        f"Order not given: {CONGESTED!r} was read back and never confirmed."
    )


# ------------------------------------------------------------------- uatm ask


def run_main(capsys: pytest.CaptureFixture[str], *argv: str) -> Run:
    code = cli.main(list(argv))
    captured = capsys.readouterr()
    return Run(code, captured.out, captured.err)


def test_ask_confirm_reads_the_answer_from_standard_input(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("say again\nwilco\n"))
    path = tmp_path / "j.jsonl"
    run = run_main(
        capsys,
        "ask",
        "--as",
        "vp3",
        "--confirm",
        "--journal",
        str(path),
        CONGESTED,
        "What is the route of agent 3?",
    )
    assert run.code == 0, run.err
    out = run.out.splitlines()
    assert out[0] == f"> {CONGESTED}"
    assert out[1].startswith("UATM 1, the corridor from vp2 to vp3 is congested. Readback: ")
    assert out[2:4] == ["> say again", out[1]]
    assert out[4] == "> wilco"
    assert out[5].startswith("UATM 1: the corridor from vp2 to vp3 is closed to new routes.")
    assert out[7] == "Agent 3's route is vp1 -> vp2 -> vp7 -> vp3, since step 2."
    lines = [json.loads(x) for x in path.read_text(encoding="utf-8").splitlines()][1:]
    turns = [t for t in lines if t.get("type") != chain.SEAL]
    assert [bool(t.get("decision")) for t in turns] == [False, False, True, False]


def test_ask_confirm_negative_and_the_end_of_input(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("negative\n"))
    run = run_main(capsys, "ask", "--as", "vp3", "--confirm", "--json", CONGESTED, CONGESTED)
    replies = [json.loads(x) for x in run.out.splitlines()]
    assert [r.get("pending") for r in replies] == [True, None, True]
    assert replies[1]["text"].startswith("Order cancelled: ")
    assert run.code == 1  # the second order was never confirmed: the input ended
    assert run.err.splitlines()[-1] == (
        f"uatm: Order not given: {CONGESTED!r} was read back and never confirmed."
    )


def test_ask_without_confirm_commits_at_once(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_main(capsys, "ask", "--as", "vp3", "--json", CONGESTED)
    [reply] = [json.loads(x) for x in run.out.splitlines()]
    assert run.code == 0 and "pending" not in reply
    assert reply["readback"].startswith("Readback: the corridor from vp2 to vp3 closed")


def test_readback_transcript_directive(tmp_path: Path) -> None:
    assert read_transcript(READBACK).confirm is True
    assert read_transcript(ROOT / "transcripts" / "paper.txt").confirm is False
    bad = tmp_path / "t.txt"
    bad.write_text("@readback yes\n> Help.\n", encoding="utf-8")
    with pytest.raises(Exception, match="@readback takes nothing"):
        read_transcript(bad)


def test_audit_sees_an_order_not_given(tmp_path: Path, paper: Scenario) -> None:
    """A readback answered by another sentence is journaled and reported as
    cancelled, not as still waiting; a readback said again is one readback."""
    from assistant.audit.commands import audit_data
    from assistant.audit.reading import read_journal

    path = tmp_path / "j.jsonl"
    session = Session(paper, speaker=3)
    journal.attach(session, argparse.Namespace(journal=path, command="chat"))
    for sentence in (CONGESTED, "Say again.", "Corect.", CONGESTED, "Correct."):
        session.handle(sentence, confirm=True)
    report = audit_data(read_journal(path))
    statuses = [a["status"] for a in report["attempts"]]
    assert statuses == ["cancelled"]
    assert [o["words"] for o in report["orders"]] == [CONGESTED]


def test_leaving_the_prompt_while_a_readback_waits(paper: Scenario) -> None:
    for leave in (CTRL_D, "quit" + ENTER):
        session = Session(paper, speaker=3)
        buffer = io.StringIO()
        with create_pipe_input() as pipe:
            pipe.send_text(CONGESTED + ENTER + leave)
            assert (
                repl.run_chat(session, input=pipe, output=DummyOutput(), out=console(buffer)) == 0
            )
        out = buffer.getvalue().splitlines()
        assert out[-1] == f"Order not given: {CONGESTED!r} was read back and never confirmed."
        assert session.orders == []
