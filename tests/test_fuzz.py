"""Bad input and numbers (issue 7): property tests of ``Session.handle``.

Over random text, mutated valid sentences, ASP look-alikes and 1 MB lines, the
reply is always a ``Reply`` (an error of the project's own, one line, or an
answer), never an exception; no file outside the project and Python is opened
while a sentence is handled; and after an error the session's state and its
journal are as before, but for the one turn record of the error
(``fuzz_support.Harness``).  Ids beyond the scenario get an error naming them;
ids beyond clingo's integers, or thousands of digits long, a quick clear error.

The budget is small for ``make test``; ``UATM_FUZZ_EXAMPLES=N`` gives each
property test N examples (``make fuzz`` runs the same generators much longer).
"""

from __future__ import annotations

import atexit
import os
import random
import shutil
import tempfile
import time
from collections.abc import Iterator

import pytest
from fuzz_support import ASP, SEEDS, Harness, asp_input, huge_line, mutate, random_text
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from assistant.core.resources import default_scenario
from assistant.dialogue.reply import ERROR, Reply
from assistant.dialogue.session import Session
from assistant.language.parse import MAX_ID
from assistant.world.scenario import load_scenario

EXAMPLES = int(os.environ.get("UATM_FUZZ_EXAMPLES", "150"))

fuzz = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)


@pytest.fixture(scope="module")
def harness() -> Iterator[Harness]:
    """One journaled session for the module, renewed when it grows."""
    h = Harness()
    yield h
    for path in h.folder.glob("*"):
        path.unlink()
    h.folder.rmdir()


# --- Bad input ----------------------------------------------------------------------


@fuzz
@given(text=st.text(max_size=300))
def test_any_text(harness: Harness, text: str) -> None:
    harness.check(text)


@fuzz
@given(rng=st.randoms(use_true_random=False))
def test_random_characters(harness: Harness, rng: random.Random) -> None:
    harness.check(random_text(rng))


@fuzz
@given(sentence=st.sampled_from(SEEDS), rng=st.randoms(use_true_random=False))
def test_mutated_sentences(harness: Harness, sentence: str, rng: random.Random) -> None:
    harness.check(mutate(rng, sentence))


@fuzz
@given(rng=st.randoms(use_true_random=False))
def test_asp_lookalikes_in_sentences(harness: Harness, rng: random.Random) -> None:
    harness.check(asp_input(rng))


@pytest.mark.parametrize("fragment", ASP)
def test_asp_lookalikes(harness: Harness, fragment: str) -> None:
    for text in (fragment, f"Where is agent 3? {fragment}", f"Where is agent {fragment}?"):
        reply = harness.check(text)
        assert reply.kind == ERROR, (text, reply.text)


def test_seeds_are_answered(harness: Harness) -> None:
    """The sentences mutated are checked unmutated too."""
    for sentence in SEEDS:
        harness.check(sentence)


@pytest.mark.parametrize("seed", range(4))
def test_one_megabyte_lines(harness: Harness, seed: int) -> None:
    text = huge_line(random.Random(seed))
    assert len(text) >= 1_000_000
    began = time.perf_counter()
    reply = harness.check(text)
    assert reply.kind == ERROR
    assert time.perf_counter() - began < 2


@pytest.mark.parametrize(
    "text",
    ["Where is agent 42\n?", "Where is agent 99999999999999999999\r?", "Where is\x0cagent thre?"],
)
def test_error_with_line_break_is_one_line(harness: Harness, text: str) -> None:
    reply = harness.session.handle(text)
    assert reply.kind == ERROR
    assert len(reply.text.splitlines()) == 1, reply.text


# --- Numbers -------------------------------------------------------------------------


def _forms(n: str) -> dict[str, str]:
    """Sentences naming ``n`` as an agent, a vertiport and a UATM, by kind."""
    return {
        "agent": f"Where is agent {n}?",
        "agent route": f"What is the route of agent {n}?",
        "agent why": f"Why was agent {n} rerouted?",
        "agent addressee": f"Agent {n}, change your route to vp1, vp2, vp7, vp3.",
        "UATM": f"Which agents are covered by UATM {n}?",
        "UATM addressee": f"UATM {n}, the corridor from vp2 to vp3 is congested.",
        "vertiport": f"UATM 1, the corridor from vp2 to vp{n} is congested.",
    }


def _pool(harness: Harness, kind: str) -> frozenset[int]:
    sc = harness.scenario
    word = kind.split()[0]
    return {"agent": sc.agents, "UATM": sc.uatms, "vertiport": sc.vertiports}[word]


def test_agent_99_is_named(harness: Harness) -> None:
    reply = harness.check("Where is agent 99?")
    assert reply.kind == ERROR
    assert "no agent 99" in reply.text


@fuzz
@given(data=st.data(), kind=st.sampled_from(sorted(_forms("1"))))
def test_ids_beyond_the_scenario(harness: Harness, data: st.DataObject, kind: str) -> None:
    pool = _pool(harness, kind)
    n = data.draw(st.integers(max(pool) + 1, MAX_ID), label="id")
    reply = harness.check(_forms(str(n))[kind])
    assert reply.kind == ERROR
    word = kind.split()[0]
    assert f"no {word} {n} " in reply.text, reply.text


@fuzz
@given(
    data=st.data(),
    kind=st.sampled_from(sorted(_forms("1"))),
    digits=st.integers(len(str(MAX_ID)), 6000),
)
def test_ids_beyond_clingo(harness: Harness, data: st.DataObject, kind: str, digits: int) -> None:
    if digits == len(str(MAX_ID)):
        number = str(data.draw(st.integers(MAX_ID + 1, 10**10 - 1), label="id"))
    else:
        number = data.draw(st.sampled_from("123456789"), label="first") + "9" * (digits - 1)
    began = time.perf_counter()
    reply = harness.check(_forms(number)[kind])
    assert time.perf_counter() - began < 1
    assert reply.kind == ERROR
    assert "too large" in reply.text and str(MAX_ID) in reply.text, reply.text


def test_five_thousand_digits(harness: Harness) -> None:
    began = time.perf_counter()
    reply = harness.check("Where is agent " + "9" * 5000 + "?")
    assert time.perf_counter() - began < 1
    assert reply.kind == ERROR
    assert "too large: ids go up to 2147483647" in reply.text
    assert len(reply.text) < 400


def test_why_relay_after_an_order_doing_nothing() -> None:
    session = Session(load_scenario(default_scenario()))
    for sentence in (
        "This is the manager of vp3.",
        "UATM 1, the corridor from vp2 to vp3 is congested.",
        "UATM 1, detour all agents heading to vp3 via vp7.",
    ):
        session.handle(sentence)
    reply = session.handle("Why did UATM 2 relay the new route to agent 3?")
    assert isinstance(reply, Reply)


# --- Issue 17: the grammar's every form, hostile scenario files, damaged journals ------


def test_the_grammar_generator_takes_every_rule_and_says_valid_sentences() -> None:
    """Derived from the grammar's rules, not from a list: a form added to the
    grammar is generated too.  Every sentence (ids of the scenario) is understood.
    The derivations seek the rules not taken yet (about 200 sentences take all of
    them; at random it took 13,748)."""
    from fuzz_support import Grammar, scenario_ids

    from assistant.language.parse import parse

    grammar = Grammar(edge=0.0)
    ids = scenario_ids(load_scenario(default_scenario()))
    rng = random.Random(17)
    used: set[str] = set()
    every = grammar.all_rules()
    for _ in range(2_000):
        sentence = grammar.sentence(rng, ids, used, seek=True)
        parse(sentence)  # raises InputError if the generator strayed from the grammar
        if used == every:
            break
    assert used == every, sorted(every - used)


@fuzz
@given(rng=st.randoms(use_true_random=False))
def test_grammar_sentences(harness: Harness, rng: random.Random) -> None:
    from fuzz_support import grammar_sentence

    harness.check(grammar_sentence(rng))


@settings(
    max_examples=max(10, EXAMPLES // 10),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(rng=st.randoms(use_true_random=False))
def test_hostile_scenarios_are_refused_at_their_line(
    rng: random.Random, monkeypatch: pytest.MonkeyPatch
) -> None:
    from fuzz_support import check_hostile_scenario

    h = _FILES.harness(monkeypatch)
    check_hostile_scenario(rng, h)


@settings(
    max_examples=max(10, EXAMPLES // 5),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(rng=st.randoms(use_true_random=False))
def test_damaged_journals_are_never_intact(
    rng: random.Random, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With the key the journal was written with (without it, a changed keyed
    hash of the seal cannot be told, and ``verify`` says it did not check it)."""
    from fuzz_support import check_damaged_journal

    h = _FILES.harness(monkeypatch)
    if h.session.turn < 4:
        for sentence in ("Where is agent 3?", "Why?", "Next step."):
            h.check(sentence)
    check_damaged_journal(rng, h)


class _Files:
    """One journaled harness for the file checks (made when first needed), and
    the state folder of its journal key."""

    def __init__(self) -> None:
        self._harness: Harness | None = None
        self._state: str | None = None

    def harness(self, monkeypatch: pytest.MonkeyPatch) -> Harness:
        if self._state is None:
            self._state = tempfile.mkdtemp(prefix="uatm-fuzz-state-")
            atexit.register(shutil.rmtree, self._state, True)
        monkeypatch.setenv("XDG_STATE_HOME", self._state)
        if self._harness is None:
            self._harness = Harness()
        return self._harness


_FILES = _Files()


def test_a_refused_why_leaves_the_question_facts(monkeypatch: pytest.MonkeyPatch) -> None:
    """An explanation refused after its question was grounded (the fuzz found
    ``Why?`` growing the session's question facts) leaves them as they were."""
    from assistant.core.errors import InputError
    from assistant.dialogue import why

    session = Session(load_scenario(default_scenario()), speaker=3)
    assert session.handle("Which agents are covered by UATM 1?").ok
    before = (len(session._query_facts), session._last_question)

    def refuse(*_: object, **__: object) -> Reply:
        raise InputError("Unable: reasoning took longer than 10 s")

    monkeypatch.setattr(why, "explained", refuse)
    for sentence in ("Why?", "Why is agent 3 not covered by UATM 1?", "Where is agent 5?"):
        reply = session.handle(sentence)
        if reply.kind == ERROR:
            assert (len(session._query_facts), session._last_question) == before, sentence
