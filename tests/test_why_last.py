"""``Why?`` explains the last reply, whatever its kind: a coverage answer, a
position, a route, an order (kept, refused, or read back and waiting), a step of
time, the messages of a step; a reply no reasoning made (``Help``, who is
speaking, an explanation, an order cancelled or undone, an error) gets one line
saying there is nothing to explain. It never explains an earlier reply."""

from __future__ import annotations

import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assistant.core.resources import default_scenario, encoding_path
from assistant.dialogue.reply import Reply
from assistant.dialogue.session import Session
from assistant.world.scenario import Scenario, load_scenario

CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."
REFUSED = "Agent 3, change your route to vp1, vp2, vp3."


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


def roots(reply: Reply) -> list[tuple[str, list[str]]]:
    """The atoms an explanation explains: (name, arguments as text)."""
    out = []
    for i in reply.extra["roots"]:
        atom = reply.extra["steps"][i - 1]["atom"]
        match = re.fullmatch(r"(\w+)\((.*)\)", atom)
        assert match, atom
        out.append((match.group(1), match.group(2).split(",")))
    return out


def check_why(last: Reply, why: Reply, session: Session) -> None:
    """``why`` (the reply to ``Why?``) is about ``last`` and nothing earlier."""
    lines = why.text.splitlines()
    if why.kind == "error":
        assert len(lines) == 1, why.text  # one line: nothing to explain
    if last.kind == "error":
        assert why.text.startswith("The last reply was an error"), why.text
        return
    if last.kind == "explanation":
        assert why.text.startswith("The last reply was an explanation"), why.text
        return
    first = last.text.splitlines()[0]
    if last.kind == "answer" and last.agents is not None:  # coverage
        if not last.agents:
            assert why.text.startswith("No agent answered"), why.text
            return
        assert lines[0] == last.text
        assert {r[0] for r in roots(why)} == {"answer"}
        assert sorted(int(args[1]) for _, args in roots(why)) == sorted(last.agents)
        return
    if last.kind == "answer" and "position" in last.extra:
        agent = int(re.match(r"Agent (\d+)", first).group(1))  # type: ignore[union-attr]
        assert lines[0] == last.text
        [(name, args)] = roots(why)
        if last.extra["position"] is not None:
            assert name == "position" and int(args[1]) == agent
            assert [int(a) for a in args[2:]] == [
                *last.extra["position"]["corridor"],
                last.extra["position"]["waypoint"],
            ]
        elif last.extra.get("ground"):
            assert name == last.extra["ground"]["state"] and int(args[0]) == agent
        else:
            assert (name, int(args[0])) == ("flying", agent)
            assert not why.extra["steps"][why.extra["roots"][0] - 1]["holds"]
        return
    if last.kind == "answer" and "route" in last.extra:
        agent = int(re.match(r"Agent (\d+)", first).group(1))  # type: ignore[union-attr]
        assert lines[0] == last.text
        found = roots(why)
        assert {(n, int(args[1])) for n, args in found} == {("current_plan", agent)}
        stops = last.extra["route"]
        if stops:
            legs = {(int(a[2]), int(a[3])) for _, a in found}
            assert legs == set(zip(stops, stops[1:]))
        return
    if last.kind == "answer" and "messages" in last.extra:
        step = int(re.search(r"step (\d+)", first).group(1))  # type: ignore[union-attr]
        if not last.extra["messages"]:
            assert why.kind == "error" and f"at step {step}" in why.text
            return
        assert lines[0] == f"Messages of step {step}:"
        assert all(n == "message" and args[-1] == str(step) for n, args in roots(why))
        assert len(roots(why)) == len(last.extra["messages"])
        return
    if last.kind == "answer":  # Help, who is speaking: no reasoning
        assert why.kind == "error" and "nothing to explain" in why.text, why.text
        return
    if last.kind == "order":
        if "undone" in last.extra:
            assert why.kind == "error" and f"Order {last.extra['undone']} was undone" in why.text
            return
        if last.text.startswith("Order cancelled"):
            assert why.kind == "error" and "cancelled" in why.text
            return
        number = last.extra.get("order")
        if why.kind == "error":
            assert "concerned no agent" in why.text and not last.reroutes
            return
        found = roots(why)
        assert lines[0] == f"Order {number}:" if number else lines[0].startswith("Order ")
        assert {n for n, _ in found} <= {"rerouted", "unable", "refused"}
        n = int(found[0][1][0])
        assert all(int(args[0]) == n for _, args in found)
        rerouted = sorted(int(args[1]) for name, args in found if name == "rerouted")
        assert rerouted == sorted(r.agent for r in last.reroutes or ())
        if last.extra.get("refused"):
            assert {nm for nm, _ in found} & {"refused", "unable"}
        return
    if last.kind == "step":
        step = last.extra["step"]
        assert lines[0] == f"Step {step}:"
        found = roots(why)
        for name, args in found:
            at = args[2] if name in ("delivered_late", "lapsed") else args[1]
            assert at == str(step), (name, args)
        return
    raise AssertionError(f"a reply of an unknown kind: {last}")


SENTENCES = [
    "This is the manager of vp3.",
    "Which agents are covered by UATM 1?",
    "Which agents heading to vp3 are not covered by UATM 1?",
    "Which agents heading to vp7 are covered by UATM 3?",
    "Where is agent 3?",
    "Where is agent 8?",
    "What is the route of agent 3?",
    "What is the route of agent 9?",
    "And agent 4?",
    CONGESTED,
    REFUSED,
    "UATM 1, detour all agents heading to vp3 via vp7.",
    "Next step.",
    "Run to step 3.",
    "Show the messages.",
    "Show the messages of step 1.",
    "Help.",
    "flibber",
    "Why was agent 3 rerouted?",
    "Undo.",
    "Say again.",
]


@settings(
    max_examples=12,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(st.lists(st.sampled_from(SENTENCES), min_size=1, max_size=6))
def test_why_explains_the_last_reply(paper: Scenario, sentences: list[str]) -> None:
    session = Session(paper, speaker=3)
    for sentence in sentences:
        last = session.handle(sentence)  # (after "Say again": the reply said again)
        why = session.handle("Why?")
        check_why(last, why, session)


@pytest.mark.parametrize(
    "sentences",
    [
        # the cases: a route answer after a coverage answer
        ["Which agents are covered by UATM 1?", "What is the route of agent 3?"],
        ["Which agents are covered by UATM 1?", "Where is agent 3?"],
        ["Which agents are covered by UATM 1?", "Help."],
        ["Which agents are covered by UATM 1?", "flibber"],
        [CONGESTED, "Next step."],
        [CONGESTED, "Show the messages of step 1."],
        [CONGESTED, REFUSED],
        [CONGESTED, "Undo."],
        [CONGESTED, "Why was agent 3 rerouted?"],
        ["This is the manager of vp3."],
        ["Which agents are covered by UATM 1?", "Say again."],
    ],
)
def test_why_after(paper: Scenario, sentences: list[str]) -> None:
    session = Session(paper, speaker=3)
    replies = [session.handle(s) for s in sentences]
    last = replies[-1]
    if sentences[-1] == "Say again.":
        last = replies[-2]
    check_why(last, session.handle("Why?"), session)


def test_why_of_a_readback_waiting_explains_it_and_it_still_waits(paper: Scenario) -> None:
    session = Session(paper, speaker=3)
    waiting = session.handle(CONGESTED, confirm=True)
    why = session.handle("Why?", confirm=True)
    assert session.pending is not None and session.turn == 0
    assert why.text.endswith("The readback waits: correct or negative?")
    check_why(waiting, why, session)
    again = session.handle("Say again.", confirm=True)
    assert again.text == waiting.text
    check_why(waiting, session.handle("Why?", confirm=True), session)
    done = session.handle("correct", confirm=True)
    check_why(done, session.handle("Why?"), session)
    assert len(session.orders) == 1


def test_why_of_an_agent_on_the_ground() -> None:
    session = Session(load_scenario(encoding_path("scenarios/trip.lp")), speaker=1)
    last = session.handle("Where is agent 5?")
    assert last.extra["ground"]["state"] == "waiting"
    check_why(last, session.handle("Why?"), session)


def test_why_with_nothing_said() -> None:
    session = Session(load_scenario(default_scenario()))
    why = session.handle("Why?")
    assert why.kind == "error" and why.text.startswith("There is no reply to explain yet")
