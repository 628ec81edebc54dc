"""The paper's four Results, from English sentences, against its own programs.

The paper's query programs (Code 3, 5, 6, 7) are run verbatim with its Common
Setting (``tests/paper/``, copied from the paper); the assistant is asked in
English on the built-in paper scenario; both must give the same atoms.
"""

from __future__ import annotations

from pathlib import Path

import clingo
import pytest
from clingo import Function, Number, Symbol

from assistant.core.resources import default_scenario
from assistant.dialogue.session import Session
from assistant.world.scenario import load_scenario

PAPER = Path(__file__).parent / "paper"

#: Sentences a manager of vp3 may use for the paper's detour; each must give
#: Results 5 and 7.
DETOURS = [
    "UATM 1, the corridor from vp2 to vp3 is congested.",
    "UATM 1, detour all agents heading to vp3 via vp7.",
    "UATM 1, detour all agents heading to vp3 via vp1, vp2, vp7, vp3.",
    "UATM 1, the corridor from vp2 to vp3 is congested; detour all agents heading to vp3 via vp1, vp2, vp7, vp3.",
]


def paper_atoms(program: str, names: set[str]) -> set[Symbol]:
    """The atoms of ``names`` in the answer set of a paper program with the Common Setting."""
    ctl = clingo.Control(["--warn=none"])
    ctl.load(str(PAPER / "common_setting.lp"))
    ctl.load(str(PAPER / program))
    ctl.ground([("base", [])])
    found: list[set[Symbol]] = []
    result = ctl.solve(on_model=lambda m: found.append(set(m.symbols(atoms=True))))
    assert result.satisfiable and len(found) == 1
    return {s for s in found[0] if s.name in names}


def atoms(name: str, *rows: tuple[int, ...]) -> set[Symbol]:
    return {Function(name, [Number(x) for x in row]) for row in rows}


@pytest.fixture
def session() -> Session:
    return Session(load_scenario(default_scenario()), speaker=3)


def test_result_3_covered_by_uatm1(session: Session) -> None:
    expected = paper_atoms("code3_covered_by_uatm1.lp", {"covered_by_uatm1"})
    reply = session.handle("Which agents are covered by UATM 1?")
    assert reply.ok and reply.agents is not None
    assert atoms("covered_by_uatm1", *[(a,) for a in reply.agents]) == expected
    assert expected == atoms("covered_by_uatm1", (1,), (2,), (4,), (5,))


def test_result_6_uncovered_by_uatm1(session: Session) -> None:
    expected = paper_atoms("code6_uncovered_by_uatm1.lp", {"uncovered_by_uatm1"})
    reply = session.handle("Which agents heading to vp3 are not covered by UATM 1?")
    assert reply.ok and reply.agents is not None
    assert atoms("uncovered_by_uatm1", *[(a,) for a in reply.agents]) == expected
    assert expected == atoms("uncovered_by_uatm1", (3,), (6,))


def model_atoms(session: Session, names: set[str]) -> set[Symbol]:
    """The paper's ``detour_request(A, T)`` and ``change_route(A, T)``, from the
    encodings' ``detour_request(R, A, T)`` and ``change_route(R, A, T)``."""
    assert session.last_model is not None
    return {
        Function(s.name, s.arguments[1:])
        for s in session.last_model.atoms
        if s.name in names and len(s.arguments) == 3
    }


@pytest.mark.parametrize("sentence", DETOURS)
def test_result_5_change_route_covered(session: Session, sentence: str) -> None:
    names = {"detour_request", "change_route"}
    expected = paper_atoms("code5_change_route_covered.lp", names)
    reply = session.handle(sentence)
    assert reply.ok and reply.reroutes is not None
    direct = [r for r in reply.reroutes if r.via == (1,)]
    got = atoms("detour_request", *[(r.agent, r.step) for r in direct])
    got |= atoms("change_route", *[(r.agent, r.step) for r in direct])
    assert got == expected
    assert expected == atoms("detour_request", (1, 2), (2, 2), (4, 2), (5, 2)) | atoms(
        "change_route", (1, 2), (2, 2), (4, 2), (5, 2)
    )


@pytest.mark.parametrize("sentence", DETOURS)
def test_result_7_change_route_all(session: Session, sentence: str) -> None:
    names = {"detour_request", "change_route"}
    expected = paper_atoms("code7_change_route_all.lp", names)
    reply = session.handle(sentence)
    assert reply.ok and reply.reroutes is not None
    # The encodings derive the paper's own atoms ...
    assert model_atoms(session, names) == expected
    # ... and the reply says the same.
    got = atoms("detour_request", *[(r.agent, r.step) for r in reply.reroutes])
    got |= atoms("change_route", *[(r.agent, r.step) for r in reply.reroutes])
    assert got == expected
    relayed = {r.agent for r in reply.reroutes if r.via != (1,)}
    uncovered = paper_atoms("code7_change_route_all.lp", {"uncovered_by_uatm1"})
    assert atoms("uncovered_by_uatm1", *[(a,) for a in sorted(relayed)]) == uncovered
    assert {r.via for r in reply.reroutes if r.agent in relayed} == {(1, 2)}
    assert {r.route for r in reply.reroutes} == {(1, 2, 7, 3)}
    assert reply.unreachable == () and reply.unable == ()


def test_paper_results_in_the_transcript() -> None:
    """transcripts/paper.txt holds the Results, replayed and checked."""
    from assistant.interfaces.transcript import read_transcript, replay

    path = Path(__file__).parent.parent / "transcripts" / "paper.txt"
    transcript = read_transcript(path)
    session = Session(load_scenario(default_scenario()), speaker=transcript.speaker)
    outcomes = list(replay(transcript, session.handle))
    assert outcomes and all(o.matches for o in outcomes), [
        o.diff() for o in outcomes if not o.matches
    ]
    covered = next(
        o.reply for o in outcomes if o.exchange.sentence.startswith("Which agents are covered")
    )
    assert covered.agents == (1, 2, 4, 5)
    order = next(o.reply for o in outcomes if o.reply.reroutes)
    assert order.reroutes is not None
    assert sorted(r.agent for r in order.reroutes if r.via == (1,)) == [1, 2, 4, 5]
    assert sorted(r.agent for r in order.reroutes) == [1, 2, 3, 4, 5, 6]
