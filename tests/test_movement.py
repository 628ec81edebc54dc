"""Agents that move, clearances, holds, and the message protocol across steps.

Encoding-level checks compare sets of atoms of the session's answer set; the
property tests run generated scenarios (with speeds, agents waiting to take
off and sparse UATM links added) through reports, clearances and many steps,
and check the movement and protocol rules on every atom.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from clingo import Function, Number, Symbol
from generator import generate

from assistant.core.resources import encoding_path
from assistant.dialogue.session import Session
from assistant.world.scenario import load_scenario

TRIP = encoding_path("scenarios/trip.lp")


def trip(speaker: int | None = None) -> Session:
    return Session(load_scenario(TRIP), speaker=speaker)


def rows(session: Session, name: str, arity: int) -> set[tuple[int, ...]]:
    return set(session.state_model().rows(name, arity))


def sym(name: str, *args: int) -> Symbol:
    return Function(name, [Number(a) for a in args])


def say(session: Session, *sentences: str) -> None:
    for text in sentences:
        reply = session.handle(text)
        assert reply.ok, (text, reply.text)


# ------------------------------------------------------------------ the trip


def test_take_off_needs_a_request_and_a_clearance() -> None:
    s = trip(speaker=1)
    assert (5, 1, 1) in rows(s, "requests_takeoff", 3)
    say(s, "Next step.")
    assert (5, 2, 1) in rows(s, "waiting", 3)  # not cleared: it stays on the ground
    say(s, "Agent 5, cleared for take-off.", "Next step.")
    assert (5, 3, 1, 2, 1) in rows(s, "pos", 5)
    assert (5, 3, 1) not in rows(s, "waiting", 3)


def test_speed_is_waypoints_a_step_and_corridors_join() -> None:
    s = trip()
    say(s, "Run to step 4.")
    pos = rows(s, "pos", 5)
    # agent 4 flies 2 a step on vp5 -> vp2 (12 waypoints): 5, 7, 9, 11 ...
    assert {(4, t, 5, 2, p) for t, p in [(1, 5), (2, 7), (3, 9), (4, 11)]} <= pos
    say(s, "Next step.")
    # ... then from waypoint 12 onto the first waypoint of vp2 -> vp3
    assert (4, 5, 2, 3, 1) in rows(s, "pos", 5)


def test_a_corridor_without_waypoints_takes_one_step(tmp_path: Path) -> None:
    text = (
        encoding_path("scenarios/paper.lp").read_text()
        + "\nloc(7, 1, 2, 7, 22).\nplan(7, 1, 2, 7).\nplan(7, 1, 7, 3).\n"
    )
    path = tmp_path / "cross.lp"
    path.write_text(text)
    s = Session(load_scenario(path))
    say(s, "Next step.")
    assert (7, 2, 7, 3, 1) in rows(s, "pos", 5)
    say(s, "Next step.")
    assert (7, 3, 3) in rows(s, "arrived", 3)
    assert not any(r[0] == 7 and r[1] == 3 for r in rows(s, "pos", 5))


def test_landing_only_with_clearance_and_only_where_it_waits() -> None:
    s = trip(speaker=3)
    say(s, "Run until agent 4 lands.")
    assert s.last_reply is not None and "landing clearance" in s.last_reply.text
    t = s.now
    assert (4, t, 3) in rows(s, "arrived", 3)
    refused = s.handle("Agent 1, cleared to land at vp3.")
    assert not refused.ok and refused.text.startswith("Unable, due to")
    say(s, "Next step.")
    assert (4, t + 1, 3) in rows(s, "arrived", 3)  # still waiting: no clearance
    say(s, "Agent 4, cleared to land at vp3.", "Next step.")
    assert (4, t + 2, 3) in rows(s, "landed", 3)


def test_hold_and_resume() -> None:
    s = trip(speaker=1)
    say(s, "Agent 1, hold.", "Run to step 3.")
    assert {(1, 2, 1, 2, 3), (1, 3, 1, 2, 3)} <= rows(s, "pos", 5)
    say(s, "Agent 1, resume.", "Next step.")
    assert (1, 4, 1, 2, 4) in rows(s, "pos", 5)


def test_hold_at_a_waypoint_stops_there() -> None:
    s = trip(speaker=1)
    say(s, "Agent 1, hold at waypoint 5.", "Run to step 6.")
    pos = rows(s, "pos", 5)
    assert {(1, 3, 1, 2, 5), (1, 6, 1, 2, 5)} <= pos
    refused = s.handle("Agent 1, hold at waypoint 2.")
    assert not refused.ok and "past waypoint 2" in refused.text


def test_relay_over_two_links_and_a_held_route() -> None:
    s = trip(speaker=3)
    say(s, "Next step.", "UATM 1, the corridor from vp2 to vp3 is congested.")
    r = 1
    via = {(a, x, y) for (o, a, _, x, y) in rows(s, "via", 5) if o == r}
    assert {(3, 1, 2), (3, 2, 3)} <= via  # UATM 1 -> UATM 2 -> UATM 3 -> agent 3
    assert (r, 4) in rows(s, "pending", 2)
    say(s, "Run to step 4.")
    assert (r, 4, 4) in rows(s, "delivered_late", 3)
    say(s, "Next step.")
    assert (4, 5, r) in rows(s, "acks", 3)
    model = s.state_model()
    assert (
        Function(
            "message",
            [
                Function("agent", [Number(4)]),
                Function("uatm", [Number(2)]),
                Function("ack", [Number(r)]),
                Number(5),
            ],
        )
        in model
    )
    why = s.handle("Why was the route of agent 4 delivered only at step 4?")
    steps = {st["atom"]: st for st in why.to_json()["steps"]}
    assert steps["covers(2,4,4)"]["holds"]  # reachable at step 4 ...
    assert steps["covered_wp(5,2,2,11)"]["holds"]  # ... at waypoint 11 of vp5 -> vp2


def test_an_older_route_is_acknowledged_as_stale() -> None:
    s = trip(speaker=1)
    say(
        s,
        "Agent 1, change your route to vp1, vp2, vp4, vp3.",
        "Agent 1, change your route to vp1, vp2, vp3.",
        "Next step.",
    )
    assert {(1, 2, 1), (1, 2, 2)} <= rows(s, "acks", 3)
    assert rows(s, "stale", 3) == {(1, 2, 1)}
    assert (1, 1, 2) in rows(s, "flies", 3)  # the later route is the one it flies
    assert {(u, v) for (r, a, u, v) in rows(s, "leg", 4) if (r, a) == (2, 1)} == {(1, 2), (2, 3)}


def test_a_clear_corridor_is_open_again() -> None:
    s = trip(speaker=3)
    say(s, "UATM 1, the corridor from vp2 to vp3 is congested.")
    say(s, "UATM 1, the corridor from vp2 to vp3 is clear.")
    assert (2, 2, 3) not in rows(s, "closed", 3)
    again = s.handle("UATM 1, the corridor from vp2 to vp3 is clear.")
    assert not again.ok and "is not closed" in again.text


def _standing(s: Session) -> frozenset[object]:
    """The answer set but for the atoms of questions (the manager's, or the one
    the assistant asks itself before a run: can it end?)."""
    asked = {"query", "asked_after", "asked_at", "no_landing", "cleared_now", "run_ends"}
    return frozenset(
        a
        for a in s.state_model().atoms_but(asked)
        if not (a.name == "part" and str(a).startswith("part(query,"))
    )


@pytest.mark.parametrize(
    "sentence",
    [
        "Agent 5, cleared to land at vp3.",
        "Agent 1, cleared for take-off.",
        "Agent 1, resume.",
        "Agent 5, hold.",
        "Run until agent 6 lands.",
    ],
)
def test_refused_trip_orders_change_nothing(sentence: str) -> None:
    s = trip(speaker=1)
    say(s, "Next step.")
    before = (s.now, len(s.orders), _standing(s), len(s._query_facts))
    reply = s.handle(sentence)
    assert not reply.ok and "Unable" in reply.text
    assert (s.now, len(s.orders), _standing(s), len(s._query_facts)) == before


def test_a_link_to_an_unknown_uatm_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "links.lp"
    path.write_text(TRIP.read_text() + "\nuatm_link(3, 9).\n")
    from assistant.core.errors import ScenarioError

    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    assert ":" in str(error.value) and "uatm_link" in str(error.value)


def test_undo_is_refused_once_time_has_moved_on() -> None:
    s = trip(speaker=1)
    say(s, "Agent 1, hold.", "Next step.")
    reply = s.handle("Undo")
    assert not reply.ok and "time has moved on" in reply.text
    assert len(s.orders) == 1


def test_replay_from_scratch_gives_the_same_state() -> None:
    """A session rebuilt from its kept orders and steps (after a refused order)
    is the session it was."""
    s = trip(speaker=3)
    say(s, "Next step.", "UATM 1, the corridor from vp2 to vp3 is congested.", "Run to step 5.")
    before = s.state_model().atoms_but(("part",))
    assert not s.handle("Agent 1, resume.").ok  # refused: the control is rebuilt
    after = s.state_model().atoms_but(("part",))
    assert {str(a) for a in after if a.name not in ("query",)} >= {str(a) for a in before}
    assert {a for a in after if a.name == "pos"} == {a for a in before if a.name == "pos"}


# ---------------------------------------------------- properties over scenarios


def extended(seed: int) -> str:
    """A generated scenario with speeds, agents waiting to take off, and links."""
    sc = generate(seed)
    rng = random.Random(seed)
    extra: list[str] = []
    located = {a for (a, _, _, _) in sc.locs}
    for a in located:
        if rng.random() < 0.4:
            extra.append(f"speed({a}, {rng.randint(2, 4)}).")
    for a, path in sc.plans:
        if a not in located and len(path) > 1 and rng.random() < 0.7:
            extra.append(f"ready({a}, {path[0]}, {rng.randint(1, 3)}).")
    uatms = list(sc.uatms)
    if len(uatms) > 2 and rng.random() < 0.6:
        rng.shuffle(uatms)
        extra += [f"uatm_link({m}, {n})." for m, n in zip(uatms, uatms[1:])]
    return sc.to_asp() + "\n" + "\n".join(extra) + "\n"


def drive(seed: int, tmp_path: Path, steps: int = 10) -> Session:
    """Reports, clearances and steps, chosen by the seed."""
    path = tmp_path / f"moving{seed}.lp"
    path.write_text(extended(seed))
    scenario = load_scenario(path)
    rng = random.Random(seed)
    speaker = min(a.arguments[1].number for a in scenario.atoms_of("cover", 2))
    s = Session(scenario, speaker=speaker)
    uatm = s.uatm_of(speaker)
    corridors = sorted(scenario.edges)
    for step in range(steps):
        model = s.state_model()
        if step in (0, 3) and corridors:
            u, v = rng.choice(corridors)
            s.handle(f"UATM {uatm}, the corridor from vp{u} to vp{v} is congested.")
        if step == 6 and corridors:
            u, v = rng.choice(corridors)
            s.handle(f"UATM {uatm}, the corridor from vp{u} to vp{v} is clear.")
        for a, t, v in list(model.rows("requests_takeoff", 3)):
            if t == s.now and rng.random() < 0.6:
                s.handle(f"This is the manager of vp{v}.")
                s.handle(f"Agent {a}, cleared for take-off.")
        for a, t, g in list(model.rows("arrived", 3)):
            if t == s.now and rng.random() < 0.5:
                s.handle(f"Agent {a}, cleared to land at vp{g}.")
        flying = sorted({a for (a, t, *_rest) in model.rows("pos", 5) if t == s.now})
        if flying and rng.random() < 0.3:
            s.handle(f"Agent {rng.choice(flying)}, hold.")
        s.handle(f"This is the manager of vp{speaker}.")
        reply = s.handle("Next step.")
        assert reply.ok, reply.text
    return s


def lengths(session: Session) -> dict[tuple[int, int], int]:
    out: dict[tuple[int, int], int] = {}
    for u, v in session.scenario.edges:
        out[(u, v)] = max(session.scenario.waypoints(u, v), default=1)
    return out


@pytest.mark.parametrize("seed", range(12))
def test_movement_and_protocol_properties(seed: int, tmp_path: Path) -> None:
    s = drive(seed, tmp_path)
    m = s.state_model()
    pos = {(a, t): (u, v, p) for (a, t, u, v, p) in m.rows("pos", 5)}
    legs: dict[tuple[int, int], set[tuple[int, int]]] = {}
    for r, a, u, v in m.rows("leg", 4):
        legs.setdefault((r, a), set()).add((u, v))
    onboard = {(a, t): legs.get((r, a), set()) for (a, t, r) in m.rows("flies", 3)}
    speed = {a: sp for (a, sp) in m.rows("speed_of", 2)}
    size = lengths(s)
    for (a, t), (u, v, p) in pos.items():
        if (a, t - 1) not in pos:
            continue
        u0, v0, p0 = pos[(a, t - 1)]
        plan = onboard.get((a, t - 1), set())
        if (u, v) == (u0, v0):
            assert 0 <= p - p0 <= speed[a], (a, t)
            continue
        # a new corridor: it is in the plan on board, and the distance is within the speed
        assert (u, v) in plan, (a, t, (u, v), plan)
        flown, here = size[(u0, v0)] - p0, v0
        nxt = dict(plan)
        while here != u:
            w = nxt[here]
            flown += size[(here, w)]
            here = w
        assert flown + p <= speed[a], (a, t, flown + p)
    lands = {(a, t) for (a, t) in m.rows("lands", 2)}
    for a, t, g in m.rows("landed", 3):
        if (a, t - 1, g) in set(m.rows("arrived", 3)):
            assert (a, t - 1) in lands, (a, t)
    acks = set(m.rows("acks", 3))
    for r, a, t, _ in m.rows("transmit", 4):
        if t < s.now:
            assert (a, t + 1, r) in acks, (r, a, t)
    closed = set(m.rows("closed", 3))
    inside = set(m.rows("inside", 4))
    assigned = set(m.rows("assigned", 2))
    for r, a, x, y in m.rows("new_leg", 4):
        if (r, a) in assigned:
            assert (r, x, y) not in closed or (r, a, x, y) in inside, (r, a, x, y)


@pytest.mark.parametrize("seed", range(4))
def test_every_atom_is_a_fact(seed: int, tmp_path: Path) -> None:
    """The parts are stratified over the parts grounded before them: the
    grounder decides every atom (a cycle through negation inside one ground call
    would leave atoms the solver must guess, and answers read as facts would miss them)."""
    s = drive(seed, tmp_path, steps=6)
    s.state_model()
    controls = s.reasoner.controls
    assert controls
    undecided = [str(a.symbol) for ctl in controls for a in ctl.symbolic_atoms if not a.is_fact]
    assert undecided == []
