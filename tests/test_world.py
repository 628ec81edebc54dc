"""Several conversations on one world (issue 19): ``World`` is the network's
state, shared; a ``Session`` on it is one manager's side (who speaks, given to
it; the readback waiting; the last reply).

- What one conversation commits, every other one sees at once; what it only
  reads back, no other one sees (one truth: a readback is nobody's fact yet).
- A readback made stale by another conversation (an order, a step) gives
  nothing on ``correct`` and says why; one that another's question only
  interrupted is given as read back.
- The identity of a conversation given at its opening cannot be changed by a
  sentence, and a manager cannot undo another's order.
- Sentences of conversations in threads never interleave: each reply is the
  one the same sentence gets alone.
"""

from __future__ import annotations

import threading

import pytest

from assistant.core.resources import default_scenario
from assistant.dialogue.session import Session
from assistant.dialogue.world import World
from assistant.world.scenario import Scenario, load_scenario

CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."
ASK = "Is the corridor from vp2 to vp3 still congested?"


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


def test_a_commit_is_seen_by_all_and_a_readback_by_nobody_else(paper: Scenario) -> None:
    world = World(paper)
    one, two = Session.on(world, 3), Session.on(world, 3)
    assert two.handle(ASK).extra["closed"] is False
    read = one.handle(CONGESTED, confirm=True)
    assert read.ok and one.pending is not None
    # another conversation's question does not see the order read back
    assert two.handle(ASK).extra["closed"] is False
    where = two.handle("What is the route of agent 3?").text
    assert "vp7" not in where
    # ... and the readback, interrupted, is still given as read back
    why = one.handle("Why?")
    assert why.ok, why.text
    given = one.handle("correct")
    assert given.ok and len(world.orders) == 1 and one.orders is two.orders
    assert two.handle(ASK).extra["closed"] is True
    assert "vp7" in two.handle("What is the route of agent 3?").text
    assert one.now == two.now == world.now


def test_a_readback_made_stale_by_another_gives_nothing(paper: Scenario) -> None:
    world = World(paper)
    one, two = Session.on(world, 3), Session.on(world, 3)
    assert one.handle(CONGESTED, confirm=True).ok
    assert two.handle("Next step.").ok
    late = one.handle("correct")
    assert not late.ok
    assert "read back before the network changed" in late.text
    assert world.orders == [] and one.pending is None
    assert two.handle(ASK).extra["closed"] is False
    # said again, it is read back on the world as it is now, and given
    assert one.handle(CONGESTED, confirm=True).ok
    assert one.handle("correct").ok and len(world.orders) == 1


def test_the_identity_given_stays_and_nobody_undoes_another_managers_order(
    paper: Scenario,
) -> None:
    world = World(paper)
    three, two = Session.on(world, 3), Session.on(world, 2)
    refused = two.handle("This is the manager of vp3.")
    assert not refused.ok and two.speaker == 2
    assert two.handle("This is the manager of vp2.").ok
    assert three.handle(CONGESTED).ok
    undo = two.handle("Undo.")
    assert not undo.ok and "only they can undo it" in undo.text and len(world.orders) == 1
    assert three.handle("Undo.").ok and world.orders == []


def test_turns_are_counted_on_the_world(paper: Scenario) -> None:
    world = World(paper)
    one, two = Session.on(world, 3), Session.on(world, 2)
    one.handle("Where is agent 3?")
    two.handle("Where is agent 4?")
    one.handle(CONGESTED)
    assert world.turn == one.turn == two.turn == 3
    assert world.orders[0].turn == 3 and world.orders[0].by == 3


def test_sentences_in_threads_never_interleave(paper: Scenario) -> None:
    questions = [
        "Where is agent 3?",
        "Which agents are covered by UATM 1?",
        "What is the route of agent 5?",
        ASK,
        "Which UATMs can reach agent 6?",
    ]
    alone = {q: Session(paper, speaker=3).handle(q).text for q in questions}
    world = World(paper)
    sessions = [Session.on(world, 3) for _ in range(4)]
    got: list[tuple[str, str]] = []
    failed: list[BaseException] = []

    def talk(session: Session) -> None:
        try:
            for q in questions * 2:
                got.append((q, session.handle(q).text))
        except BaseException as error:  # noqa: BLE001 (reported below)
            failed.append(error)

    threads = [threading.Thread(target=talk, args=(s,)) for s in sessions]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not failed and len(got) == 4 * 2 * len(questions)
    for q, text in got:
        assert text == alone[q], q


def test_a_session_alone_has_a_world_of_its_own(paper: Scenario) -> None:
    one, two = Session(paper, speaker=3), Session(paper, speaker=3)
    assert one.world is not two.world
    one.handle(CONGESTED)
    assert len(one.orders) == 1 and two.orders == []
    with pytest.raises(ValueError):
        Session(load_scenario(default_scenario()), world=one.world)


def test_grounded_again_the_world_holds_exactly_the_orders_kept(paper: Scenario) -> None:
    """``World.grounded`` after an order undone (``take_back``), a readback
    dropped and an order that was refused: the answer set of a world given only
    the orders kept, at the same step, grounded once (a second call grounds
    nothing); ``keep`` and ``take_back`` count as changes (``version``)."""
    alone = World(paper)
    two = Session.on(alone, 3)
    assert two.handle(CONGESTED).ok
    assert two.handle("Next step.").ok
    expected = alone.grounded().model().atoms

    world = World(paper)
    one = Session.on(world, 3)
    assert one.handle(CONGESTED).ok
    assert one.handle("Next step.").ok
    changes = world.version

    def holds_the_orders_kept() -> bool:
        atoms = world.grounded().model().atoms
        grounded = world.reasoner.version
        world.grounded()
        return world.reasoner.version == grounded and atoms == expected

    assert one.handle("Agent 3, hold.").ok
    assert world.version == changes + 1 and len(world.orders) == 2
    assert one.handle("Undo").ok
    assert world.version == changes + 2 and len(world.orders) == 1
    assert holds_the_orders_kept()
    assert one.handle("Agent 3, hold.", confirm=True).ok
    assert one.handle("negative").ok
    assert holds_the_orders_kept()
    refused = one.handle("UATM 1, the corridor from vp2 to vp7 is congested.")
    assert not refused.ok, refused.text
    assert holds_the_orders_kept()
    assert world.version == changes + 2 and world.now == alone.now
