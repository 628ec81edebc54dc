"""Never do what the manager did not mean (issue 16, parts 1, 2 and 7).

1. A question never changes anything: an order, a time command or a statement
   said as a question (a final ``?``, an opening ``what if`` / ``can``) is
   answered, never done; ``Is the corridor from vp2 to vp3 still congested?`` is
   a question of its own, answered from the orders in force and explained by
   ``Why?``.
2. A suggestion keeps the meaning: every suggestion the corpus and a fuzz run
   of mutated sentences give parses, and has the features of the sentence said
   (``assistant.language.parse.features``), checked again here by a coarser reading of
   the words of this file's own (``_names``, ``_polarity``), so that a fault in
   ``features`` itself is seen too.
7. A corridor the scenario lacks is named as missing before any rule of
   authority is consulted, and nothing changes.

The property tests run over the paper's scenario and generated ones
(``tests/generator.py``).
"""

from __future__ import annotations

import os
import random
import re
from collections import Counter
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest
from clingo import Symbol
from generator import generate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assistant.core.errors import InputError
from assistant.core.resources import encoding_path
from assistant.dialogue.kinds import ACTING_CLAUSES, TIME_CLAUSES
from assistant.dialogue.reply import ANSWER, ERROR, EXPLANATION, ORDER
from assistant.dialogue.session import Session
from assistant.language.clauses import (
    AskCorridor,
    AskCovered,
    AskCovering,
    AskWhere,
    Confirm,
    Help,
    Utterance,
    WhyRerouted,
)
from assistant.language.parse import EXAMPLES, MAX_ID, features, help_for, keeps_meaning, parse
from assistant.world.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent
PAPER = encoding_path("scenarios/paper.lp")

#: Examples of the fuzz run of suggestions (``UATM_FUZZ_EXAMPLES=N`` for more).
FUZZ = int(os.environ.get("UATM_FUZZ_EXAMPLES", "300"))
few = settings(
    max_examples=8,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@cache
def _scenario(seed: int) -> Scenario:
    """The paper's scenario (seed 0) or a generated one, loaded once."""
    if seed == 0:
        return load_scenario(PAPER)
    path = Path(f"/tmp/uatm-meaning-{seed}.lp")
    path.write_text(generate(seed).to_asp(), encoding="utf-8")
    return load_scenario(path)


def _state(session: Session) -> tuple[object, ...]:
    """What a question must leave as it was (the turn counter aside)."""
    atoms = session.state_model().atoms_but(("query",))
    pending = session.pending[0].number if session.pending is not None else None
    orders = tuple((o.number, o.text) for o in session.orders)
    return (orders, session.now, session.speaker, pending, atoms)


# --- 1. A question never changes anything ----------------------------------------------


def test_an_order_said_as_a_question_is_answered_not_given() -> None:
    session = Session(_scenario(0), speaker=3)
    before = _state(session)
    reply = session.handle("UATM 1, the corridor from vp2 to vp3 is congested?")
    assert reply.ok and reply.kind == ANSWER, reply.text
    assert reply.text.startswith("I read that as a question, so nothing was done.")
    assert "The corridor from vp2 to vp3 is open" in reply.text
    statement = "UATM 1, the corridor from vp2 to vp3 is congested."
    assert reply.text.endswith(f"To report it congested, say it as a statement: {statement}")
    assert _state(session) == before
    # the statement it gives does what it says, and the question then says so
    order = session.handle(statement)
    assert order.kind == ORDER and order.ok and session.orders
    again = session.handle("UATM 1, the corridor from vp2 to vp3 is congested?")
    assert "is closed to new routes, since order 1" in again.text
    assert len(session.orders) == 1


@pytest.mark.parametrize(
    ("said", "statement"),
    [
        ("Run to step 8?", "Run to step 8."),
        ("Next step?", "Next step."),
        ("Agent 3, hold?", "Agent 3, hold."),
        ("Can agent 3 hold?", "Agent 3 hold."),
        (
            "What if UATM 1, detour all agents heading to vp3 via vp7?",
            "UATM 1, detour all agents heading to vp3 via vp7.",
        ),
        (
            "Will UATM 1 detour all agents heading to vp3 via vp7",
            "UATM 1 detour all agents heading to vp3 via vp7.",
        ),
        ("This is the manager of vp2?", "This is the manager of vp2."),
        ("Undo?", "Undo."),
        ("Correct?", "Correct."),
        ("Negative?", "Negative."),
    ],
)
def test_nothing_said_as_a_question_is_done(said: str, statement: str) -> None:
    session = Session(_scenario(0), speaker=3)
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    before = _state(session)
    reply = session.handle(said)
    assert reply.ok and reply.kind == ANSWER, reply.text
    assert reply.text.startswith("I read that as a question, so nothing was done."), reply.text
    assert reply.extra["statement"] == statement
    assert _state(session) == before


def test_a_readback_is_not_confirmed_by_a_question() -> None:
    session = Session(_scenario(0), speaker=3)
    read = session.handle("UATM 1, the corridor from vp2 to vp3 is congested.", confirm=True)
    assert read.extra.get("pending") and session.pending is not None
    for said in ("Correct?", "yes?", "Affirm?", "Negative?"):
        reply = session.handle(said)
        assert reply.kind == ANSWER and "Order 1 waits for your readback" in reply.text
        assert session.pending is not None and not session.orders
    assert session.handle("correct").ok and len(session.orders) == 1


def test_the_corridor_question_follows_the_orders_and_is_explained() -> None:
    session = Session(_scenario(0), speaker=3)
    asked = "Is the corridor vp2 to vp3 still congested?"
    first = session.handle(asked)
    assert first.kind == ANSWER and first.text.startswith(
        "No: the corridor from vp2 to vp3 is open"
    )
    assert first.extra == {"corridor": [2, 3], "closed": False}
    assert "no order has been given" in session.handle("Why?").text.lower()
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    closed = session.handle(asked)
    assert closed.text.startswith("Yes: the corridor from vp2 to vp3 is closed to new routes")
    why = session.handle("Why?")
    assert why.kind == EXPLANATION and "reported the corridor from vp2 to vp3 congested" in why.text
    assert session.handle("Is the corridor from vp2 to vp3 clear?").text.startswith("No:")
    # the truth is the answer set's: closed/3 of the last order kept
    atom = f"closed({session.orders[-1].number},2,3)"
    assert atom in {str(a) for a in session.state_model().atoms}
    session.handle("UATM 1, the corridor from vp2 to vp3 is clear.")
    assert session.handle(asked).text.startswith("No: the corridor from vp2 to vp3 is open")
    assert session.handle("Is the corridor from vp2 to vp3 open?").text.startswith("Yes:")
    why_not = session.handle("Why?")
    assert why_not.kind == EXPLANATION, why_not.text
    assert atom not in {str(a) for a in session.state_model().atoms if a.name == "closed"} or (
        session.orders[-1].number != 1
    )


def test_which_uatm_covers_an_agent_agrees_with_the_coverage_answers() -> None:
    session = Session(_scenario(0), speaker=3)
    for agent in range(1, 8):
        covering = session.handle(f"Which UATM covers agent {agent}?")
        assert covering.kind == ANSWER
        for m in sorted(_scenario(0).uatms):
            covered = session.handle(f"Which agents are covered by UATM {m}?")
            assert (m in covering.extra["uatms"]) == (agent in covered.agents), (agent, m)
    assert session.handle("Which UATM covers agent 3?").text == "UATM 2 covers agent 3 at step 1."
    assert session.handle("Why?").kind == EXPLANATION


def _acting_forms(session: Session) -> Iterator[str]:
    """Orders and time commands a manager may say in ``session``'s scenario."""
    sc = session.scenario
    through = session.uatm_of(session.speaker or 0)
    for u, v in sorted(sc.edges)[:4]:
        yield f"UATM {through}, the corridor from vp{u} to vp{v} is congested"
        yield f"UATM {through}, the corridor from vp{u} to vp{v} is clear"
    for g in sorted(sc.vertiports)[:2]:
        w = max(sc.vertiports - {g})
        yield f"UATM {through}, detour all agents heading to vp{g} via vp{w}"
    for a in sorted(sc.agents)[:3]:
        yield f"Agent {a}, hold"
        yield f"Agent {a}, resume"
        yield f"Agent {a}, cleared for take-off"
        yield f"Run until agent {a} lands"
    yield "Next step"
    yield f"Run to step {session.now + 3}"
    yield "Undo"
    yield f"This is the manager of vp{min(sc.vertiports)}"


@few
@given(
    seed=st.integers(0, 40), how=st.sampled_from(["{}?", "What if {}?", "Can {}?", "{}, please?"])
)
def test_no_question_changes_anything(seed: int, how: str) -> None:
    """Over generated scenarios: every order and time command, said as a question
    in any of these ways, is answered and changes nothing; said as a statement
    (after a first order, so that there is something to take back) it may act."""
    scenario = _scenario(seed)
    speaker = min(v for v in scenario.vertiports if Session(scenario).uatm_of(v) is not None)
    session = Session(scenario, speaker=speaker)
    session.handle("Next step.")
    checked = 0
    for form in _acting_forms(session):
        if how.startswith(("What if", "Can")) and form.startswith(("Undo", "This is")):
            continue  # "what if", "can": before an order or a time command only
        said = how.format(form)
        before = _state(session)
        reply = session.handle(said)
        utterance = parse(said)
        assert utterance.asked and any(isinstance(c, ACTING_CLAUSES) for c in utterance.clauses)
        assert reply.kind in (ANSWER, ERROR), (said, reply.text)
        assert reply.kind != ANSWER or "so nothing was done" in reply.text, (said, reply.text)
        assert _state(session) == before, said
        checked += 1
    assert checked >= 10


# --- 2. A suggestion keeps the meaning -----------------------------------------------------


def test_contractions_are_not() -> None:
    for contracted, plain in [
        ("Why wasn't agent 8 rerouted?", "Why was agent 8 not rerouted?"),
        ("Why wasnt agent 8 rerouted?", "Why was agent 8 not rerouted?"),
        ("Why isn't agent 3 covered by UATM 1?", "Why is agent 3 not covered by UATM 1?"),
        ("Why didn't UATM 1 reach agent 10?", "Why did UATM 1 not reach agent 10?"),
        ("Which agents aren't covered by UATM 1?", "Which agents are not covered by UATM 1?"),
    ]:
        a, b = parse(contracted), parse(plain)
        assert [_meaning(c) for c in a.clauses] == [_meaning(c) for c in b.clauses]
    assert parse("Why wasn't agent 8 rerouted?").clauses[0] == WhyRerouted(
        8, True, False, parse("Why wasn't agent 8 rerouted?").clauses[0].span
    )


def _meaning(clause: object) -> tuple[object, ...]:
    return tuple(v for k, v in vars(clause).items() if k != "span")


def test_the_examples_of_the_issue() -> None:
    covers = parse("Which agents does UATM 1 not cover?").clauses[0]
    assert isinstance(covers, AskCovered) and covers.negated and covers.uatm == 1
    covering = parse("Which UATM covers agent 3?").clauses[0]
    assert isinstance(covering, AskCovering) and covering.agent == 3
    corridor = parse("Is the corridor vp2 to vp3 still congested?").clauses[0]
    assert isinstance(corridor, AskCorridor) and (corridor.frm, corridor.to, corridor.closed) == (
        2,
        3,
        True,
    )
    assert isinstance(parse("cancel that").clauses[0], Confirm)
    # "report position" asks (ATC phraseology): it is the question, not an order,
    # and so is the suggestion for a typo of it
    said = parse("Agent 3, report position.")
    assert said.addressee is None and isinstance(said.clauses[0], AskWhere)
    assert _suggestion("Agent 3, report positon.") == "Agent 3, report position."
    # a question about the future is not made a time command
    when = parse("When will agent 3 land?")  # a question of its own (issue 18): a prediction
    assert when.asked and not any(isinstance(c, TIME_CLAUSES) for c in when.clauses)
    assert type(when.clauses[0]).__name__ == "AskWhen"
    # no "not" dropped
    assert _suggestion("Why not?") != "Why?"
    assert (
        _suggestion("Why is agent 3 uncovered by UATM 1?")
        == "Why is agent 3 not covered by UATM 1?"
    )
    assert (
        _suggestion("Which agents are not covred by UATM 1?")
        == "Which agents are not covered by UATM 1?"
    )
    # no name changed: the order of an agent given to a UATM gets no other addressee
    assert _suggestion("UATM 1, hold.") == "Help agents"


def test_cancel_that_with_nothing_to_cancel_says_so() -> None:
    session = Session(_scenario(0), speaker=3)
    reply = session.handle("cancel that")
    assert reply.kind == ERROR and "no order waiting" in reply.text
    # a suggestion the session would refuse now is not made
    reply = session.handle("cancel this")
    assert reply.kind == ERROR and reply.error.suggestion.startswith("Help")


def test_help_of_a_topic_lists_its_forms() -> None:
    session = Session(_scenario(0), speaker=3)
    why = session.handle("Help why")
    assert why.ok and "Why was agent 8 not rerouted?" in why.text and "Where is" not in why.text
    coverage = session.handle("Help coverage").text
    assert "Which UATM covers agent 3?" in coverage and "Why" not in coverage
    for text, topic in [
        ("Why was agnt rerouted twice", "why"),
        ("Wich agents are covered", "coverage"),
    ]:
        assert help_for(text) == f"Help {topic}"


def _suggestion(text: str) -> str:
    with pytest.raises(InputError) as caught:
        parse(text)
    return caught.value.suggestion


# The coarse reading of this test: its own, so that a fault of ``features`` is seen.
_KINDS = r"agents?|uatms?|vp|vertiports?|steps?|waypoints?|drones?|aircraft|vehicles?|uavs?|port"
# the grammar's lexicon: other words for an agent and a vertiport
_KIND_OF = {"drone": "agent", "aircraft": "agent", "vehicle": "agent", "uav": "agent"}
_KIND_OF |= {"vertiport": "vp", "port": "vp"}
_NAME = re.compile(rf"(?i)\b({_KINDS})\s*(\d+)")
_NEGATION = re.compile(
    r"(?i)\bnot\b|n't\b|\b(was|is|did|are|were|does|do)nt\b|\bnever\b"
    # "not" one letter off (but "now", "nor", "no"): a suggestion keeps it as "not"
    r"|\b(nt|n[a-z]ot|no[a-z]t|not[a-z]|n[a-z]t|nto)\b"
    r"|\bun-?(covered|rerouted|reached|clear|congested)"
)
_QUESTION = re.compile(
    r"(?i)^\s*(please,?\s*)?(which|where|what|why|when|who|how|is|are|was|did|does|can|will)\b"
)


def _names(text: str) -> Counter[tuple[str, int]]:
    out: Counter[tuple[str, int]] = Counter()
    for kind, number in _NAME.findall(text):
        k = kind.lower().rstrip("s")
        n = int(number) if len(number) <= 10 else MAX_ID + 1
        if 0 < n <= MAX_ID:
            out[(_KIND_OF.get(k, k), n)] += 1
    return out


def _polarity(text: str) -> int:
    return len(_NEGATION.findall(text))


def _check_suggestion(said: str) -> str | None:
    """The suggestion for ``said`` (None when it parses), checked to keep its meaning."""
    try:
        parse(said)
    except InputError as error:
        suggestion = error.suggestion
    else:
        return None
    assert "\n" not in suggestion
    suggested = parse(suggestion)  # it parses, whole
    if isinstance(suggested.clauses[0], Help) or said.strip() == "":
        return suggestion
    assert keeps_meaning(features(said), features(suggestion)), (said, suggestion)
    # the coarse reading: no "not" more or less, no name of another number
    assert _polarity(suggestion) == _polarity(said), (said, suggestion)
    named, kept = _names(said), _names(suggestion)
    numbers = set(re.findall(r"\d+", said))
    unnamed = _unnamed(said)
    for (kind, number), count in kept.items():
        assert (
            count <= named[(kind, number)]
            or str(number) in numbers
            or (kind in unnamed or kind == "uatm" and not any(k == "uatm" for k, _ in named))
        ), (said, suggestion)
    for name, count in named.items():
        assert kept[name] >= count, (said, suggestion)
    if _QUESTION.match(said) or "?" in said:  # a question is never made an order
        acting = any(isinstance(c, ACTING_CLAUSES) for c in suggested.clauses)
        assert suggested.asked or not acting, (said, suggestion)
    return suggestion


def _unnamed(text: str) -> set[str]:
    """The kinds of name ``text`` says without a number, or with one that can name
    nothing (0, or beyond clingo's integers)."""
    out = set()
    for kind, number in re.findall(rf"(?i)\b({_KINDS})(?![a-z])\s*(\d*)", text):
        k = kind.lower().rstrip("s")
        if not number or int(number[:12]) == 0 or int(number[:12]) > MAX_ID:
            out.add(_KIND_OF.get(k, k))
    return out


def _corpus_sentences() -> list[str]:
    found: list[str] = []
    for name in ("valid.txt", "near_misses.txt"):
        for line in (ROOT / "tests" / "corpus" / name).read_text(encoding="utf-8").splitlines():
            if line.startswith("> "):
                found.append(line[2:])
    return found


CORPUS = _corpus_sentences()
SEEDS = tuple(dict.fromkeys([*EXAMPLES, *CORPUS]))


def test_every_corpus_suggestion_keeps_the_meaning() -> None:
    suggested = [s for s in CORPUS if _check_suggestion(s) is not None]
    assert len(suggested) >= 60


def _mutated(rng: random.Random, sentence: str) -> str:
    """``sentence`` with a word dropped, two swapped, one misspelt, a ``not`` put
    in, a number changed, or its ``?`` taken away or put there."""
    words = sentence.split(" ")
    how = rng.randrange(7)
    i = rng.randrange(len(words))
    if how == 0 and len(words) > 1:
        del words[i]
    elif how == 1 and len(words) > 1:
        j = rng.randrange(len(words))
        words[i], words[j] = words[j], words[i]
    elif how == 2 and len(words[i]) > 2:
        w = words[i]
        k = rng.randrange(len(w) - 1)
        words[i] = rng.choice(
            [w[:k] + w[k + 1 :], w[:k] + w[k + 1] + w[k] + w[k + 2 :], w[:k] + "x" + w[k:]]
        )
    elif how == 3:
        words.insert(i, rng.choice(["not", "n't", "isn't", "wasn't"]))
    elif how == 4:
        text = " ".join(words)
        return re.sub(r"\d+", lambda m: str(rng.choice([0, 1, 2, 5, 9, 42])), text, count=1)
    elif how == 5:
        return " ".join(words).rstrip(".?!") + rng.choice(["?", "", " ?"])
    else:
        words.insert(i, rng.choice(["please", "the", "agent", "UATM", "vp", "step", "now"]))
    return " ".join(words)


@settings(max_examples=FUZZ, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    sentence=st.sampled_from(SEEDS), rng=st.randoms(use_true_random=False), times=st.integers(1, 2)
)
def test_every_fuzzed_suggestion_keeps_the_meaning(
    sentence: str, rng: random.Random, times: int
) -> None:
    for _ in range(times):
        sentence = _mutated(rng, sentence)
    _check_suggestion(sentence)


def test_the_check_sees_a_suggestion_that_drops_a_not() -> None:
    """The coarse reading would see what the issue saw (the test can fail)."""
    assert not keeps_meaning(
        features("Why was agent 8 not rerouted"), features("Why was agent 8 rerouted?")
    )
    assert _polarity("Why wasn't agent 8 rerouted?") != _polarity("Why was agent 8 rerouted?")
    assert not keeps_meaning(
        features("Which UATM covers agent 3?"), features("Which agents are covered by UATM 3?")
    )
    assert not keeps_meaning(features("Agent 3, report position."), features("Agent 3, hold."))
    assert not keeps_meaning(
        features("When will agent 3 land?"), features("Run until agent 3 lands?")
    )


@pytest.mark.parametrize("typed", ["nt", "nott", "nto", "noot", "NOtt"])
@pytest.mark.parametrize(
    "sentence",
    ["Why was agent 8 {} rerouted?", "Which agents are {} covered by UATM 1?"],
)
def test_a_mistyped_not_is_suggested_as_not(typed: str, sentence: str) -> None:
    """A "not" one letter off is read as the "not" it was meant to be: the
    suggestion keeps it (once it was dropped: "Why was agent 8 rerouted?")."""
    suggestion = _check_suggestion(sentence.format(typed))
    assert suggestion == sentence.format("not")


@pytest.mark.parametrize(
    "said",
    [
        "Why was agent8 nt rerouted in detail?",  # kept its "not"
        "Do ? it",  # was suggested as "Do it": a question made an order
        "Do ? it.",
        "not nUdo",  # was suggested as "undo", whose "un" was read as a negation
        "This is'nt is the manager of vp3.",  # was "This is the manager of vp3."
        "Why did UATM 1 nxot reach agent 10",
    ],
)
def test_what_the_fuzzer_found_keeps_its_meaning(said: str) -> None:
    """Mutated sentences the fuzz above once found a wrong suggestion for (none
    parses, so each gets a suggestion to check)."""
    assert _check_suggestion(said) is not None


def test_a_mistyped_do_it_is_still_suggested() -> None:
    """An order "Do it." with a typo in it (and no question mark) is repaired."""
    assert _check_suggestion("Do itt.") == "Do it."


def test_a_word_near_not_that_is_another_word_is_not_made_a_not() -> None:
    """The words "now", "no" and "nor" are one letter off "not" too, but mean others:
    they never become a negation."""
    for word in ("now", "nor", "no"):
        suggestion = _check_suggestion(f"Why was agent 8 {word} rerouted?")
        assert suggestion is not None and " not " not in f" {suggestion} "


# --- 7. What does not exist is named first ---------------------------------------------------


def _missing_corridors(scenario: Scenario) -> list[tuple[int, int]]:
    vps = sorted(scenario.vertiports)
    return [(u, v) for u in vps for v in vps if (u, v) not in scenario.edges]


@few
@given(seed=st.integers(0, 40), pick=st.randoms(use_true_random=False))
def test_a_corridor_the_scenario_lacks_is_named_before_authority(
    seed: int, pick: random.Random
) -> None:
    scenario = _scenario(seed)
    missing = _missing_corridors(scenario)
    assert missing
    session = Session(scenario, speaker=pick.choice(sorted(scenario.vertiports)))
    for u, v in pick.sample(missing, min(3, len(missing))):
        for speaker in (u, v):  # the manager of an end: authority would not refuse it
            session.speaker = speaker
            through = session.uatm_of(speaker) or 1
            agent = min(scenario.agents)
            leaving = sorted(y for (x, y) in scenario.edges if x == u)
            for said in (
                f"UATM {through}, the corridor from vp{u} to vp{v} is congested.",
                f"UATM {through}, the corridor from vp{u} to vp{v} is clear.",
                f"UATM {through}, the corridor from vp{u} to vp{v} is congested?",
                f"Is the corridor from vp{u} to vp{v} still congested?",
                f"Agent {agent}, change your route to vp{u}, vp{v}.",
                f"UATM {through}, detour all agents heading to vp{v} via vp{u}, vp{v}.",
            ):
                before = _state(session)
                reply = session.handle(said)
                assert reply.kind == ERROR and not reply.ok, (said, reply.text)
                assert reply.error is not None
                message = reply.error.message
                assert message.startswith(f"There is no corridor from vp{u} to vp{v}; "), message
                if leaving:
                    assert ", ".join(f"vp{y}" for y in leaving[:-1]) in message
                    assert f"vp{leaving[-1]}" in message
                else:
                    assert f"no corridor leaves vp{u}" in message
                assert "may not" not in message
                assert _state(session) == before, said


def test_the_corridors_of_the_issue() -> None:
    session = Session(_scenario(0), speaker=1)
    for (u, v), rest in [
        ((1, 3), "corridors from vp1: vp2."),
        ((3, 3), "no corridor leaves vp3."),
        ((3, 2), "no corridor leaves vp3 (the corridor from vp2 to vp3 goes the other way)."),
    ]:
        reply = session.handle(f"UATM 1, the corridor from vp{u} to vp{v} is congested.")
        assert reply.text == f"There is no corridor from vp{u} to vp{v}; {rest}", reply.text
    assert not session.orders


def test_a_name_the_scenario_lacks_gets_no_other_name_as_suggestion() -> None:
    session = Session(_scenario(0), speaker=3)
    reply = session.handle("Where is agent 42?")
    assert reply.kind == ERROR and "there is no agent 42" in reply.text
    assert reply.error is not None and reply.error.suggestion == "" and "try:" not in reply.text


def _symbols(session: Session) -> frozenset[Symbol]:
    return frozenset(session.state_model().atoms)


def test_a_question_utterance_is_marked_asked() -> None:
    for text, asked in [
        ("Where is agent 3", False),
        ("Where is agent 3?", True),
        ("Agent 3, hold.", False),
        ("Agent 3, hold?", True),
        ("Agent 3, hold, please?", True),
        ("Run to step 8!", False),
    ]:
        utterance: Utterance = parse(text)
        assert utterance.asked == asked, text


def test_which_uatm_covers_takes_a_follow_up() -> None:
    session = Session(_scenario(0), speaker=3)
    first = session.handle("Which UATM covers agent 3?")
    again = session.handle("And agent 1?")
    assert again.kind == ANSWER and again.text == session.handle("Which UATM covers agent 1?").text
    assert first.extra["uatms"] != again.extra["uatms"] or first.text != again.text


def test_why_after_a_question_shaped_order_explains_it_or_says_why_not() -> None:
    """``Why?`` after an order said as a question is about that reply, not an
    older answer."""
    session = Session(_scenario(0), speaker=3)
    session.handle("Which agents are covered by UATM 1?")
    session.handle("Run to step 8?")
    assert session.handle("Why?").text == "Nothing was done, so there is nothing to explain."
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested?")
    why = session.handle("Why?")
    assert why.kind == EXPLANATION and "reported the corridor from vp2 to vp3 congested" in why.text


def test_a_typo_while_a_readback_waits_drops_it_and_suggests_what_is_taken_then() -> None:
    """An error while a readback waits does not confirm it: the order is not
    given, and the suggestion is one the session takes once it is dropped (not
    ``correct``, which would confirm nothing, but the order's own words)."""
    order = "UATM 1, the corridor from vp2 to vp3 is congested."
    session = Session(_scenario(0), speaker=3)
    session.handle(order, confirm=True)
    typo = session.handle("Whre is agent 3?")
    assert session.pending is None and "not_given" in typo.extra
    assert typo.error is not None and typo.error.suggestion == "Where is agent 3?"
    session.handle(order, confirm=True)
    confirm = session.handle("corect")
    assert session.pending is None and not session.orders
    assert confirm.error is not None and confirm.error.suggestion == order
