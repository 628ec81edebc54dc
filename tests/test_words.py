"""Words a manager uses that the scenario has to finish (issue 18): a corridor
named ``between`` two vertiports, ``proceed direct vpN``, and ``expect ...``.

- ``between vpA and vpB``: when the scenario has one corridor between the two,
  every sentence means just what it means with that corridor named from/to (the
  same reply, the same readback); with two, the manager is asked which, and with
  none told so, and nothing changes either way.
- ``Agent A, proceed direct vpW.``: read back as the route itself, which is the
  reference's detour of that agent via W (``tests/reference.py``), and given only
  on ``correct``.
- ``expect ...`` is advice: it never changes anything, and a suggestion never
  makes it an order.
"""

from __future__ import annotations

import random
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_shift import generated, state

from assistant.core.errors import InputError
from assistant.core.resources import default_scenario
from assistant.dialogue.session import Session
from assistant.language.parse import features, parse
from assistant.world.scenario import load_scenario

few = settings(
    max_examples=5,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def _unquoted(said: Any) -> Any:
    """A reply's text or JSON without the manager's own words it quotes."""
    if isinstance(said, str):
        return re.sub(r'turn \d+: "[^"]*"', "turn", said)
    if isinstance(said, dict):
        return {k: _unquoted(v) for k, v in said.items()}
    if isinstance(said, (list, tuple)):
        return [_unquoted(v) for v in said]
    return said


def _forms(a: int, b: int, uatm: int) -> list[tuple[str, str]]:
    """Each sentence with the corridor between vpA and vpB, and the same with
    ``{frm}`` / ``{to}`` for the corridor named from/to."""
    return [
        (
            f"Is the corridor between vp{a} and vp{b} still congested?",
            "Is the corridor from vp{frm} to vp{to} still congested?",
        ),
        (
            f"Which agents are in the corridor between vp{a} and vp{b}?",
            "Which agents are in the corridor from vp{frm} to vp{to}?",
        ),
        (
            f"UATM {uatm}, the corridor between vp{a} and vp{b} is congested.",
            f"UATM {uatm}, the corridor from vp{{frm}} to vp{{to}} is congested.",
        ),
        (
            f"What if the corridor between vp{a} and vp{b} is congested?",
            "What if the corridor from vp{frm} to vp{to} is congested?",
        ),
    ]


@few
@given(seed=st.integers(1, 400))
def test_between_is_the_one_corridor_or_is_asked_back(seed: int, tmp_path: Path) -> None:
    session, _, _ = generated(seed, tmp_path)
    edges = session.scenario.edges
    uatm = session.uatm_of(session.speaker or 0) or 1
    vps = sorted(session.scenario.vertiports)
    seen = {"one": 0, "two": 0, "none": 0}
    pairs: dict[int, list[tuple[int, int]]] = {0: [], 1: [], 2: []}
    for a in vps:
        for b in vps:
            if a != b:
                pairs[((a, b) in edges) + ((b, a) in edges)].append((a, b))
    rng = random.Random(seed)
    chosen = [p for ways in pairs.values() for p in rng.sample(ways, min(2, len(ways)))]
    for a, b in chosen:
        ways = [(x, y) for (x, y) in ((a, b), (b, a)) if (x, y) in edges]
        for between, named in _forms(a, b, uatm):
            before = state(session)
            reply = session.handle(between, confirm=True)
            if len(ways) == 1:
                seen["one"] += 1
                frm, to = ways[0]
                if session.pending is not None:
                    assert session.handle("negative").ok
                again = session.handle(named.format(frm=frm, to=to), confirm=True)
                if session.pending is not None:
                    assert session.handle("negative").ok
                assert (reply.ok, _unquoted(reply.text), _unquoted(reply.extra)) == (
                    again.ok,
                    _unquoted(again.text),
                    _unquoted(again.extra),
                ), between
            elif len(ways) == 2:
                seen["two"] += 1
                assert not reply.ok, (between, reply.text)
                assert f"from vp{a} to vp{b}" in reply.text
                assert f"from vp{b} to vp{a}" in reply.text
            else:
                seen["none"] += 1
                assert not reply.ok and f"no corridor between vp{a} and vp{b}" in reply.text
            assert session.pending is None
            assert state(session) == before, between
    # Every kind the scenario has was tried (a dense one may have no pair without a corridor).
    for kind, ways in (("none", 0), ("one", 1), ("two", 2)):
        assert seen[kind] or not pairs[ways], kind


def test_between_in_the_paper_reads_back_the_corridor_from_to() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    reply = session.handle("UATM 1, the corridor between vp3 and vp2 is congested.", confirm=True)
    assert reply.text.startswith("UATM 1, the corridor from vp2 to vp3 is congested. Readback:")
    assert session.handle("correct").ok
    asked = session.handle("Is the corridor between vp2 and vp3 still closed?")
    assert asked.extra["closed"] is True


@few
@given(seed=st.integers(1, 400))
def test_proceed_direct_is_read_back_as_the_reference_route(seed: int, tmp_path: Path) -> None:
    session, ref, _ = generated(seed, tmp_path)
    for a in sorted(ref.positions):
        target = ref.target(a)
        if target is None:
            continue
        for w in sorted(session.scenario.vertiports):
            before = state(session)
            reply = session.handle(f"Agent {a}, proceed direct vp{w}.", confirm=True)
            expected, _ = ref.new_route(("via", target, w), a, set())
            if w == target:
                rem = ref.remaining(a)
                path = ref.shortest(rem[1], target, set(), {rem[0]})
                expected = None if path is None else [rem[0], *path]
            if expected is None:
                assert not reply.ok or session.pending is None, reply.text
                assert state(session) == before
                continue
            route = ", ".join(f"vp{x}" for x in expected)
            said = f"Agent {a}, change your route to {route}."
            if session.pending is None:  # refused: by authority, as the route itself is
                again = session.handle(said, confirm=True)
                assert session.pending is None
                assert _unquoted(again.text) == _unquoted(reply.text), (reply.text, again.text)
                continue
            assert reply.text.startswith(said + " Readback:"), (reply.text, said)
            assert session.handle("negative").ok
            assert state(session) == before


def test_proceed_direct_in_the_paper_is_given_on_correct_only() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    reply = session.handle("Agent 3, proceed direct vp7.", confirm=True)
    assert reply.text.startswith("Agent 3, change your route to vp1, vp2, vp7, vp3.")
    assert session.pending is not None and not session.orders  # waits for the readback
    assert session.handle("correct").ok
    assert [o.text for o in session.orders] == ["Agent 3, proceed direct vp7."]
    route = session.handle("What is the route of agent 3?")
    assert "vp7" in route.text


@pytest.mark.parametrize(
    "advice",
    [
        "Agent {a}, expect landing at vp{v}.",
        "Agent {a}, expect landing.",
        "Agent {a}, expect take-off.",
        "Agent {a}, expect a new route.",
        "Agent {a}, expect further clearance.",
        "Expect landing at vp{v}, agent {a}.",
    ],
)
def test_expect_changes_nothing(advice: str) -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    for a in sorted(session.scenario.agents):
        for v in sorted(session.scenario.vertiports)[:3]:
            before = state(session)
            reply = session.handle(advice.format(a=a, v=v), confirm=True)
            assert reply.ok and reply.extra["sent"] is False, reply.text
            assert reply.text.startswith("Nothing sent: ")
            assert state(session) == before


def test_expect_with_an_order_gives_the_order_alone() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    both = session.handle("Agent 4, hold; expect further clearance.", confirm=True)
    session.handle("negative")
    alone = session.handle("Agent 4, hold.", confirm=True)
    assert both.text.startswith(alone.text)
    assert "clears nothing" in both.text


@pytest.mark.parametrize(
    "typed",
    [
        "Agent 2, expct landing at vp3.",
        "Agent 2, exepct landing at vp3.",
        "Agent 5, expect take-of.",
        "Agent 4, expcet further clearance.",
    ],
)
def test_a_suggestion_never_makes_advice_a_clearance(typed: str) -> None:
    with pytest.raises(InputError) as caught:
        parse(typed)
    suggestion = caught.value.suggestion
    assert suggestion.startswith("Help") or "expect" in features(suggestion).acts, suggestion
    if not suggestion.startswith("Help"):
        assert "cleared" not in suggestion
