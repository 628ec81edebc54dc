"""The questions a shift needs (issue 18): which agents are holding, waiting,
in a corridor, heading somewhere or at a vertiport, and how many; which UATM
covers a vertiport or a waypoint; which UATMs can reach an agent and through
whom; the step; the orders standing; the corridors closed.

Each answer is compared with an independent computation (``tests/reference.py``,
plain Python over the generated scenario) over generated scenarios, orders and
steps; none changes the state; ``Why?`` explains each; the corridors closed
agree with ``Is the corridor ... congested?`` for every corridor (one truth).
"""

from __future__ import annotations

from pathlib import Path

from generator import GeneratedScenario, generate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference import Reference

from assistant.core.resources import default_scenario, encoding_path
from assistant.dialogue.reply import ANSWER, ERROR, EXPLANATION, Reply
from assistant.dialogue.session import Session
from assistant.world.scenario import load_scenario

#: The predicates a question adds to the answer set, keyed by its number.
QUESTION_ATOMS = frozenset(
    {
        "query",
        "asked_after",
        "asked_at",
        "answer",
        "position",
        "current_plan",
        "covering",
        "reaches",
        "current_step",
        "standing",
        "closed_now",
        "togo",
        "eta",
    }
)
STATES = ("holding", "waiting_takeoff", "waiting_landing")
SAID = {
    "holding": "holding",
    "waiting_takeoff": "waiting for take-off",
    "waiting_landing": "waiting to land",
}
few = settings(
    max_examples=4,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def state(session: Session) -> tuple[object, ...]:
    """What a question must leave as it was: the orders, the step, the speaker,
    a readback waiting and the answer set but for the questions' own atoms."""
    model = session.state_model()
    asked = {a for a in model.of("part", 2) if str(a).startswith("part(query,")}
    atoms = model.atoms_but(QUESTION_ATOMS) - asked
    pending = session.pending[0].number if session.pending is not None else None
    orders = tuple((o.number, o.text) for o in session.orders)
    return (orders, session.now, session.speaker, pending, atoms)


def shift_questions(session: Session) -> list[str]:
    """Every shift question about the session's scenario (a few waypoints)."""
    sc = session.scenario
    out: list[str] = []
    for s in STATES:
        out += [f"Which agents are {SAID[s]}?", f"How many agents are {SAID[s]}?"]
    for u, v in sorted(sc.edges):
        out.append(f"Which agents are in the corridor from vp{u} to vp{v}?")
    for v in sorted(sc.vertiports):
        out += [
            f"Which agents are heading to vp{v}?",
            f"How many agents are at vp{v}?",
            f"Which UATM covers vp{v}?",
        ]
    for u, v in sorted(sc.edges)[:3]:
        for p in (1, 2, 5):
            if p <= max(sc.edge_length(u, v), 1):
                out.append(f"Which UATMs cover waypoint {p} of the corridor from vp{u} to vp{v}?")
    out += [f"Which UATMs can reach agent {a}?" for a in sorted(sc.agents)]
    out += [f"When will agent {a} land?" for a in sorted(sc.agents)[:4]]
    out += ["What step is it?", "What orders stand?", "Which corridors are closed?"]
    return out


def check_against_reference(session: Session, ref: Reference) -> int:
    """Ask every shift question and compare its answer with the reference's."""
    sc = session.scenario
    through = session.uatm_of(session.speaker or 0)
    checked = 0
    for q in shift_questions(session):
        reply = session.handle(q)
        assert reply.ok and reply.kind == ANSWER, (q, reply.text)
        words = q.rstrip("?").split()
        if words[:2] in (["Which", "agents"], ["How", "many"]):
            said = " ".join(words[words.index("are") + 1 :])
            kind = next((s for s in STATES if SAID[s] == said), None)
            if kind is not None:
                expected = ref.agents_in(kind)
            elif said.startswith("in the corridor"):
                expected = ref.agents_in("in_corridor", (int(words[-3][2:]), int(words[-1][2:])))
            elif said.startswith("heading"):
                expected = ref.agents_in("heading", (int(words[-1][2:]),))
            else:
                expected = ref.agents_in("at", (int(words[-1][2:]),))
            assert set(reply.agents or ()) == expected, (q, reply.text, expected)
            assert reply.extra["count"] == len(expected)
            if words[0] == "How" and expected:
                assert reply.text.startswith(f"{len(expected)} agent"), reply.text
        elif q.startswith(("Which UATM covers vp", "Which UATMs cover waypoint")):
            if "waypoint" in q:
                p, u, v = int(words[4]), int(words[9][2:]), int(words[11][2:])
                expected = ref.covering_wp(u, v, p)
            else:
                expected = ref.covering_vp(int(words[-1][2:]))
            assert set(reply.extra["uatms"]) == expected, (q, reply.text)
        elif q.startswith("Which UATMs can reach"):
            a = int(words[-1])
            want = ref.reachers(through or 0, a)
            got = dict(zip(reply.extra["uatms"], reply.extra["paths"]))
            assert got == want, (q, reply.text, want)
        elif q.startswith("When will"):
            continue  # test_when_agrees_with_time_run_on_and_moves_no_time
        elif q == "What step is it?":
            assert reply.extra["step"] == session.now == ref.now
        elif q == "What orders stand?":
            assert [o["order"] for o in reply.extra["orders"]] == [o.number for o in session.orders]
        else:
            closed = {tuple(c) for c in reply.extra["closed"]}
            assert closed == ref.closed, (reply.text, ref.closed)
            for u, v in sorted(sc.edges):  # one truth with the corridor question
                asked = session.handle(f"Is the corridor from vp{u} to vp{v} still congested?")
                assert asked.extra["closed"] == ((u, v) in closed), (u, v, asked.text)
        checked += 1
    return checked


def generated(seed: int, folder: Path) -> tuple[Session, Reference, GeneratedScenario]:
    scenario = generate(seed)
    path = folder / f"shift{seed}.lp"
    path.write_text(scenario.to_asp(), encoding="utf-8")
    speakers = scenario.speaker_candidates()
    session = Session(load_scenario(path), speaker=speakers[seed % len(speakers)])
    return session, Reference(scenario), scenario


@few
@given(seed=st.integers(1, 300))
def test_every_shift_answer_agrees_with_the_reference(seed: int, tmp_path: Path) -> None:
    """Over a generated scenario: a congestion report and a hold (each applied to
    the reference only when the session kept it), two steps; after each, every
    shift question against the reference."""
    session, ref, scenario = generated(seed, tmp_path)
    speaker = session.speaker or 0
    through = session.uatm_of(speaker)
    checked = check_against_reference(session, ref)
    touching = sorted((u, v) for u, v in session.scenario.edges if speaker in (u, v))
    if touching:
        u, v = touching[0]
        kept = len(session.orders)
        session.handle(f"UATM {through}, the corridor from vp{u} to vp{v} is congested.")
        if len(session.orders) > kept:
            ref.order(speaker, [("congested", u, v)])
    holdable = [a for a in sorted(ref.positions) if ref.answers_to(speaker, a)]
    if holdable:
        kept = len(session.orders)
        session.handle(f"Agent {holdable[0]}, hold.")
        assert (len(session.orders) > kept) == ref.clearance(speaker, "hold", holdable[0])
    checked += check_against_reference(session, ref)
    for _ in range(2):
        session.handle("Next step.")
        ref.advance()
        checked += check_against_reference(session, ref)
    assert checked >= 40


def _paper() -> Session:
    return Session(load_scenario(default_scenario()), speaker=3)


def _trip() -> Session:
    return Session(load_scenario(encoding_path("scenarios/trip.lp")), speaker=3)


def test_no_shift_question_changes_anything_and_why_explains_each() -> None:
    for session, orders in (
        (_paper(), ["UATM 1, the corridor from vp2 to vp3 is congested.", "Agent 4, hold."]),
        (_trip(), ["UATM 1, the corridor from vp2 to vp3 is congested.", "Next step."]),
    ):
        for order in orders:
            session.handle(order)
        explained = 0
        for q in shift_questions(session):
            before = state(session)
            reply = session.handle(q)
            assert reply.kind == ANSWER, (q, reply.text)
            assert state(session) == before, q
            why = session.handle("Why?")
            assert state(session) == before, (q, "Why?")
            if why.kind == EXPLANATION:
                assert why.text.startswith(reply.text), (q, why.text)
                explained += 1
            else:  # an empty answer: one line saying there is nothing to explain
                assert why.kind == ERROR and "nothing to explain" in why.text, (q, why.text)
                assert "\n" not in why.text.strip()
        assert explained >= 10


def test_shift_answers_on_the_paper_scenario() -> None:
    session = _paper()
    ask = session.handle
    assert ask("Which agents are in the corridor from vp1 to vp2?").agents == (1, 2, 3, 4, 5, 6)
    assert ask("How many agents are heading to vp3?").text.startswith("6 agents are heading")
    assert ask("Which agents are holding?").text == "No agent is holding at step 1."
    assert ask("Which UATM covers vp3?").text == "UATM 1 covers vp3."
    reach = ask("Which UATMs can reach agent 3?")
    assert reach.text == "At step 1, UATM 1 can reach agent 3: UATM 2, relayed UATM 1 -> UATM 2."
    assert ask("What step is it?").text == "It is step 1."
    assert ask("What orders stand?").text == "No order stands."
    assert ask("Which corridors are closed?").text.startswith("No corridor is closed")
    ask("UATM 1, the corridor from vp2 to vp3 is congested.")
    ask("Agent 4, hold.")
    ask("Next step.")
    held = ask("Which agents are holding?")
    assert held.agents == (4,), held.text
    why = ask("Why?")
    assert why.kind == EXPLANATION and "agent 4" in why.text.lower()
    orders = ask("What orders stand?")
    assert orders.text.splitlines()[1:] == [
        "1. Turn 9, at step 1: UATM 1, the corridor from vp2 to vp3 is congested.",
        "2. Turn 10, at step 1: Agent 4, hold.",
    ]
    closed = ask("Which corridors are closed?")
    assert closed.text.startswith("The corridor from vp2 to vp3 is closed to new routes")
    assert closed.extra["closed"] == [[2, 3]]
    assert ask("Is the corridor from vp2 to vp3 still congested?").text.startswith("Yes")
    assert ask("What step is it?").extra["step"] == 2


def test_shift_questions_name_what_the_scenario_lacks() -> None:
    session = _paper()
    for q, said in [
        ("Which agents are in the corridor from vp1 to vp3?", "There is no corridor from vp1"),
        ("Which UATM covers vp99?", "there is no vertiport 99"),
        ("Which UATMs can reach agent 99?", "there is no agent 99"),
        ("Which UATM covers waypoint 99 of the corridor from vp2 to vp3?", "no waypoint 99"),
    ]:
        before = state(session)
        reply = session.handle(q)
        assert reply.kind == ERROR and said in reply.text, (q, reply.text)
        assert state(session) == before


def test_relays_over_several_links_on_the_trip() -> None:
    """On trip.lp the UATMs are linked in a line: the path names every hop, as
    an order's relay does."""
    session = _trip()
    sc = session.scenario
    for a in sorted(sc.agents):
        reply = session.handle(f"Which UATMs can reach agent {a}?")
        for m, path in zip(reply.extra["uatms"], reply.extra["paths"]):
            assert path[0] == session.uatm_of(3) and path[-1] == m
            if len(path) > 2:
                assert " -> ".join(f"UATM {x}" for x in path) in reply.text


def _passes(ref: Reference, limit: int = 120) -> dict[tuple[int, int], int]:
    """Time run on in the reference: the first step each agent is past each
    vertiport of its plan (on a corridor leaving it, or arrived there)."""
    first: dict[tuple[int, int], int] = {}
    start = {a: ref.positions[a][:2] for a in ref.positions}
    for _ in range(limit):
        ref.advance()
        for a, (u, v, _) in ref.positions.items():
            if (u, v) != start.get(a):
                first.setdefault((a, u), ref.now)
        for a, g in ref.arrived.items():
            first.setdefault((a, g), ref.now)
    return first


@few
@given(seed=st.integers(1, 300))
def test_when_agrees_with_time_run_on_and_moves_no_time(seed: int, tmp_path: Path) -> None:
    """Over a generated scenario: ``When will agent A land / reach vpV?`` for
    every flying agent and every vertiport of its remaining plan, against the
    step the reference's own clock, run on, has it there; no question moves time."""
    session, ref, _ = generated(seed, tmp_path)
    first = _passes(Reference(ref.scenario))
    checked = 0
    for a in sorted(ref.positions):
        stops = ref.remaining(a)
        for v in [None, *stops[1:]]:
            q = f"When will agent {a} land?" if v is None else f"When will agent {a} reach vp{v}?"
            reply = session.handle(q)
            assert reply.ok and reply.kind == ANSWER, (q, reply.text)
            target = stops[-1] if v is None else v
            want = first.get((a, target))
            assert reply.extra["step"] == want, (q, reply.text, want)
            checked += 1
    assert session.now == ref.now and not session.orders  # time did not move
    assert checked >= 3


# --- What if ... ? ---------------------------------------------------------------


def _outcome(reply: Reply) -> tuple[object, ...]:
    """What an order decides, as its reply lists it."""
    return (
        tuple(r.to_json()["agent"] for r in reply.reroutes or ()),
        tuple(tuple(r.route) for r in reply.reroutes or ()),
        tuple(tuple(r.via) for r in reply.reroutes or ()),
        tuple(reply.unreachable or ()),
        tuple((u.agent, u.reason) for u in reply.unable or ()),
    )


def _what_ifs(session: Session) -> list[str]:
    sc, speaker = session.scenario, session.speaker or 0
    out = [
        f"What if the corridor from vp{u} to vp{v} is congested?"
        for u, v in sorted(sc.edges)
        if speaker in (u, v)
    ][:2]
    for a in sorted(sc.agents)[:3]:
        out += [f"What if agent {a} is rerouted via vp{w}?" for w in sorted(sc.vertiports)[:2]]
    return out


def check_what_ifs(session: Session, ref: Reference | None = None) -> int:
    """Each what-if changes nothing, is explained by ``Why?``, and says what the
    order ``Do it.`` then gives (read back, then confirmed) does; the order is
    then taken back, and the next what-if asked."""
    checked = 0
    for q in _what_ifs(session):
        before = state(session)
        asked = session.handle(q)
        assert state(session) == before, q
        if asked.kind == ERROR:
            assert "\n" not in asked.text.strip(), asked.text
            continue
        assert asked.kind == ANSWER and "Nothing was done." in asked.text, (q, asked.text)
        why = session.handle("Why?")
        assert state(session) == before, (q, "Why?")
        assert why.kind == EXPLANATION or "nothing to explain" in why.text, why.text
        if ref is not None and q.startswith("What if the corridor"):
            u, v = (int(w[2:]) for w in q.split() if w.startswith("vp"))
            speaker = session.speaker or 0
            result = Reference(ref.scenario).order(speaker, [("congested", u, v)])
            agents = tuple(r["agent"] for r in result.reroutes)
            assert _outcome(asked)[0] == agents, (q, asked.text, result)
            assert _outcome(asked)[1] == tuple(tuple(r["route"]) for r in result.reroutes)
        if not asked.ok:
            assert session.handle("Do it.").kind == ERROR  # nothing to do
            continue
        read = session.handle("Do it.", confirm=True)  # as in the chat: read back first
        assert read.extra.get("pending") and not session.orders, read.text
        assert read.text.endswith("Correct?"), read.text
        done = session.handle("correct")
        assert len(session.orders) == 1 and _outcome(done) == _outcome(asked), (q, done.text)
        session.handle("Undo.")
        assert state(session) == before
        checked += 1
    return checked


def test_what_if_on_the_paper_and_the_trip() -> None:
    session = _paper()
    before = state(session)
    no = session.handle("Do it.")
    assert no.kind == ERROR and "no what-if" in no.text and state(session) == before
    asked = session.handle("What if the corridor from vp2 to vp3 is congested?")
    assert asked.text.startswith(
        "If you said 'UATM 1, the corridor from vp2 to vp3 is congested.': UATM 1: the corridor"
    )
    assert [r.agent for r in asked.reroutes or ()] == [1, 2, 3, 4, 5, 6]
    assert state(session) == before
    why = session.handle("Why?")
    assert why.kind == EXPLANATION and "reroutes agent 3" in why.text
    assert session.handle("What orders stand?").text == "No order stands."
    assert check_what_ifs(_paper()) >= 3
    assert check_what_ifs(_trip()) >= 2
    # a what-if said with the order's addressee is the order asked about (issue 16)
    asked = session.handle("What if UATM 1, the corridor from vp2 to vp3 is congested?")
    assert asked.text.startswith("I read that as a question") and state(session) == before


@few
@given(seed=st.integers(1, 300))
def test_what_if_agrees_with_the_order_and_the_reference(seed: int, tmp_path: Path) -> None:
    session, ref, _ = generated(seed, tmp_path)
    check_what_ifs(session, ref)
