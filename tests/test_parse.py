"""The parse stage: sentences to the dataclasses of ``assistant.language.clauses``.

Besides the meaning of each form and its variants, the errors and their
suggestions: the grammar's own examples (``//?`` comments) parse into their rule,
the grammar's LALR(1) table has no conflict (so no sentence has two trees), every
sentence of ``transcripts/`` parses (or fails where its reply
says), and the corpus of ``tests/corpus/`` (valid sentences and near-misses)
gives the meaning or the error it lists.
"""

from __future__ import annotations

import dataclasses
import re
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lark import Lark, Token, Tree
from lark.parsers.lalr_analysis import LALR_Analyzer

from assistant.core.errors import InputError
from assistant.core.resources import grammar_path
from assistant.language import clauses as language
from assistant.language import grammar, repair
from assistant.language.clauses import (
    Acknowledge,
    Addressee,
    AgentRef,
    AskAgents,
    AskClosed,
    AskCorridor,
    AskCovered,
    AskCovering,
    AskCoveringPlace,
    AskOrders,
    AskReach,
    AskRoute,
    AskStep,
    AskWhen,
    AskWhere,
    ChangeRoute,
    Clause,
    ClearedLanding,
    ClearedTakeoff,
    Confirm,
    DetourRoute,
    DetourVia,
    DirectTo,
    DoIt,
    Expect,
    FollowUp,
    Help,
    Hold,
    Identify,
    NextStep,
    ReportClear,
    ReportCongested,
    Resume,
    RunTo,
    RunUntilLands,
    SayAgain,
    ShowMessages,
    Span,
    UatmRef,
    Undo,
    Utterance,
    WhatIfCongested,
    WhatIfRerouted,
    WhyCovered,
    WhyDelivered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from assistant.language.parse import (
    EXAMPLES,
    MAX_ID,
    Form,
    Names,
    accepted,
    advance,
    build_parser,
    forms,
    initial_state,
    parse,
    parser,
    read_forms,
    words_for,
)

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "corpus"

S = Span(0, 0)  # spans are checked on their own; the meaning tests ignore them


def _meaning(utterance: Utterance) -> tuple[Addressee | None, tuple[Clause, ...]]:
    clauses = tuple(dataclasses.replace(c, span=S) for c in utterance.clauses)
    return utterance.addressee, clauses


U1, U2, A3 = UatmRef(1), UatmRef(2), AgentRef(3)
A2, A4, A5 = AgentRef(2), AgentRef(4), AgentRef(5)

# (sentence, addressee, clauses): each base form of the language.
BASE: list[tuple[str, Addressee | None, tuple[Clause, ...]]] = [
    ("This is the manager of vp3.", None, (Identify(3, S),)),
    ("Which agents are covered by UATM 1?", None, (AskCovered(1, False, None, S),)),
    ("Which agents are not covered by UATM 1?", None, (AskCovered(1, True, None, S),)),
    ("Which agents heading to vp3 are covered by UATM 2?", None, (AskCovered(2, False, 3, S),)),
    (
        "Which agents heading to vp3 are not covered by UATM 1?",
        None,
        (AskCovered(1, True, 3, S),),
    ),
    ("Where is agent 3?", None, (AskWhere(3, S),)),
    ("What is the route of agent 3?", None, (AskRoute(3, S),)),
    ("What is agent 3's route?", None, (AskRoute(3, S),)),
    ("UATM 1, the corridor from vp2 to vp3 is congested.", U1, (ReportCongested(2, 3, S),)),
    ("UATM 1, detour all agents heading to vp3 via vp7.", U1, (DetourVia(3, 7, S),)),
    (
        "UATM 1, detour all agents heading to vp3 via vp1, vp2, vp7, vp3.",
        U1,
        (DetourRoute(3, (1, 2, 7, 3), S),),
    ),
    (
        "UATM 1, the corridor from vp2 to vp3 is congested; "
        "detour all agents heading to vp3 via vp7.",
        U1,
        (ReportCongested(2, 3, S), DetourVia(3, 7, S)),
    ),
    (
        "Agent 3, change your route to vp1, vp2, vp7, vp3.",
        A3,
        (ChangeRoute((1, 2, 7, 3), S),),
    ),
    ("Why was agent 3 rerouted?", None, (WhyRerouted(3, False, False, S),)),
    ("Why was agent 8 not rerouted?", None, (WhyRerouted(8, True, False, S),)),
    ("Why is agent 2 covered by UATM 1?", None, (WhyCovered(2, 1, False, False, S),)),
    ("Why is agent 3 not covered by UATM 1?", None, (WhyCovered(3, 1, True, False, S),)),
    ("Why did UATM 2 relay the new route to agent 3?", None, (WhyRelayed(2, 3, False, S),)),
    ("Why did UATM 1 reach agent 1?", None, (WhyReached(1, 1, False, False, S),)),
    ("Why did UATM 1 not reach agent 10?", None, (WhyReached(1, 10, True, False, S),)),
    (
        "Why was the route of agent 4 delivered only at step 5?",
        None,
        (WhyDelivered(4, 5, False, S),),
    ),
    ("Why was the new route of agent 4 delivered?", None, (WhyDelivered(4, None, False, S),)),
    ("Why?", None, (WhyLast(False, S),)),
    ("UATM 1, the corridor from vp2 to vp3 is clear.", U1, (ReportClear(2, 3, S),)),
    ("Agent 5, cleared for take-off.", A5, (ClearedTakeoff(S),)),
    ("Agent 2, cleared to land at vp3.", A2, (ClearedLanding(3, S),)),
    ("Agent 4, hold.", A4, (Hold(None, S),)),
    ("Agent 4, hold at waypoint 9.", A4, (Hold(9, S),)),
    ("Agent 4, resume.", A4, (Resume(S),)),
    ("Next step.", None, (NextStep(S),)),
    ("Run to step 8.", None, (RunTo(8, S),)),
    ("Run until agent 5 lands.", None, (RunUntilLands(5, S),)),
    ("Show the messages of step 2.", None, (ShowMessages(2, S),)),
    ("Show the messages.", None, (ShowMessages(None, S),)),
    ("Say again.", None, (SayAgain(S),)),
    ("Undo.", None, (Undo(S),)),
    ("Help.", None, (Help(S),)),
    ("Correct.", None, (Confirm(True, S),)),
    ("Negative.", None, (Confirm(False, S),)),
    ("And agent 4?", None, (FollowUp(4, None, None, S),)),
    ("What about UATM 2?", None, (FollowUp(None, 2, None, S),)),
    ("And vp5?", None, (FollowUp(None, None, 5, S),)),
]

# Sentences that say the same as a base form in other words.
OTHER_WORDS: list[tuple[str, Addressee | None, tuple[Clause, ...]]] = [
    ("Why did UATM 2 relay to agent 3?", None, (WhyRelayed(2, 3, False, S),)),
    ("Why was agent 3 rerouted in detail?", None, (WhyRerouted(3, False, True, S),)),
    ("Why was agent 8 not rerouted in detail?", None, (WhyRerouted(8, True, True, S),)),
    ("Why is agent 3 not covered by UATM 1 in detail?", None, (WhyCovered(3, 1, True, True, S),)),
    (
        "Why did UATM 2 relay the new route to agent 3 in detail?",
        None,
        (WhyRelayed(2, 3, True, S),),
    ),
    ("Why did UATM 1 not reach agent 10 in detail?", None, (WhyReached(1, 10, True, True, S),)),
    ("Why in detail?", None, (WhyLast(True, S),)),
    ("Where's agent 3?", None, (AskWhere(3, S),)),
    ("What's the route of agent 3?", None, (AskRoute(3, S),)),
    ("What is agent 3\u2019s route?", None, (AskRoute(3, S),)),
    ("UATM 1, reroute all agents heading to vp3 via vp7.", U1, (DetourVia(3, 7, S),)),
    (
        "UATM 1, change the route of all agents heading to vp3 via vp7.",
        U1,
        (DetourVia(3, 7, S),),
    ),
    (
        "UATM 1, reroute all agents heading to vp3 via vp1, vp2, vp7, vp3.",
        U1,
        (DetourRoute(3, (1, 2, 7, 3), S),),
    ),
    ("UATM 1 detour all agents heading to vp3 via vp7.", U1, (DetourVia(3, 7, S),)),
    ("UATM 1 the corridor from vp2 to vp3 is congested", U1, (ReportCongested(2, 3, S),)),
    ("Agent 3 change your route to vp1, vp2.", A3, (ChangeRoute((1, 2), S),)),
    ("Agent 3, reroute via vp1, vp2, vp7, vp3.", A3, (ChangeRoute((1, 2, 7, 3), S),)),
    ("Agent 3, detour via vp1, vp2, vp7, vp3.", A3, (ChangeRoute((1, 2, 7, 3), S),)),
    ("Agent 3, detour via vp1,vp2,vp7,vp3", A3, (ChangeRoute((1, 2, 7, 3), S),)),
    (
        "UATM 1, the corridor from vp2 to vp3 is congested, and "
        "detour all agents heading to vp3 via vp1, vp2, vp7, vp3.",
        U1,
        (ReportCongested(2, 3, S), DetourRoute(3, (1, 2, 7, 3), S)),
    ),
    (
        "UATM 1, the corridor from vp2 to vp3 is congested and "
        "detour all agents heading to vp3 via vp7",
        U1,
        (ReportCongested(2, 3, S), DetourVia(3, 7, S)),
    ),
    (
        "UATM 2, detour all agents heading to vp3 via vp1, vp2, and "
        "the corridor from vp2 to vp3 is congested; and reroute all agents heading to vp4 via vp5.",
        U2,
        (DetourRoute(3, (1, 2), S), ReportCongested(2, 3, S), DetourVia(4, 5, S)),
    ),
    (
        "UATM 1, please detour all agents heading to vp3 via vp7.",
        U1,
        (DetourVia(3, 7, S),),
    ),
    (
        "Please, UATM 1, please, detour all agents heading to vp3 via vp1, vp2, please!",
        U1,
        (DetourRoute(3, (1, 2), S),),
    ),
    ("Where is agent 3, please?", None, (AskWhere(3, S),)),
    ("Please where is agent 3 please", None, (AskWhere(3, S),)),
    ("Why?!", None, (WhyLast(False, S),)),
    ("Where is agent 003?", None, (AskWhere(3, S),)),
    (f"Where is agent {MAX_ID}?", None, (AskWhere(MAX_ID, S),)),
    ("  Where\tis\nagent\u00a03  ?  ", None, (AskWhere(3, S),)),
    ("Agent 5, cleared for takeoff.", A5, (ClearedTakeoff(S),)),
    ("Agent 5, cleared for take off.", A5, (ClearedTakeoff(S),)),
    ("Agent 5, cleared for TAKE-OFF!", A5, (ClearedTakeoff(S),)),
    ("Agent 4, resume your route.", A4, (Resume(S),)),
    ("Agent 4, hold at waypoint 0.", A4, (Hold(0, S),)),
    ("Agent 4, hold at waypoint 9; resume.", A4, (Hold(9, S), Resume(S))),
    ("Agent 2, cleared to land at vertiport 3, please.", A2, (ClearedLanding(3, S),)),
    ("Run until agent 5 has landed.", None, (RunUntilLands(5, S),)),
    ("Run to step 0.", None, (RunTo(0, S),)),
    ("Show messages for step 3.", None, (ShowMessages(3, S),)),
    ("Show the messages at step 1", None, (ShowMessages(1, S),)),
    ("Say again?", None, (SayAgain(S),)),
    ("Affirm", None, (Confirm(True, S),)),
    ("yes!", None, (Confirm(True, S),)),
    ("Cancel.", None, (Confirm(False, S),)),
    ("No.", None, (Confirm(False, S),)),
    ("How about agent 7?", None, (FollowUp(7, None, None, S),)),
    ("and vertiport 5", None, (FollowUp(None, None, 5, S),)),
    ("Please, what about UATM 3?", None, (FollowUp(None, 3, None, S),)),
    (
        "UATM 1, the corridor from vp2 to vp3 is clear and "
        "the corridor from vp2 to vp7 is congested.",
        U1,
        (ReportClear(2, 3, S), ReportCongested(2, 7, S)),
    ),
]


def _vp_spelling(spelling: str) -> Callable[[str], str]:
    return lambda text: re.sub(r"vp(\d+)", spelling + r"\1", text)


# Ways of writing any sentence that do not change what it means.
VARIANTS: dict[str, Callable[[str], str]] = {
    "lower": str.lower,
    "upper": str.upper,
    "spaces": lambda text: text.replace(" ", "   "),
    "no stop": lambda text: text.rstrip(".?!"),
    "bang": lambda text: text.rstrip(".?!") + "!",
    "please first": lambda text: "Please " + text,
    "please last": lambda text: text.rstrip(".?!") + ", please" + text[-1],
    "vp 3": _vp_spelling("vp "),
    "VP3": _vp_spelling("VP"),
    "vertiport 3": _vp_spelling("vertiport "),
    "vertiport3": _vp_spelling("vertiport"),
    "UATM1": lambda text: re.sub(r"UATM (\d+)", r"UATM\1", text),
    "uatm 1": lambda text: text.replace("UATM", "uatm"),
    "Agent3": lambda text: re.sub(r"[Aa]gent (\d+)", r"Agent\1", text),
}

CASES = [pytest.param(text, addressee, clauses, id=text) for text, addressee, clauses in BASE]
CASES += [pytest.param(*case, id=case[0]) for case in OTHER_WORDS]
CASES += [
    pytest.param(variant(text), addressee, clauses, id=f"{name}: {variant(text)}")
    for text, addressee, clauses in BASE
    for name, variant in VARIANTS.items()
    if variant(text) != text
]


def test_there_are_enough_cases() -> None:
    assert len(CASES) >= 80


@pytest.mark.parametrize(("text", "addressee", "clauses"), CASES)
def test_meaning(text: str, addressee: Addressee | None, clauses: tuple[Clause, ...]) -> None:
    utterance = parse(text)
    assert utterance.text == text
    assert _meaning(utterance) == (addressee, clauses)


@pytest.mark.parametrize(("text", "addressee", "clauses"), CASES)
def test_spans_cover_words_of_the_clause(
    text: str, addressee: Addressee | None, clauses: tuple[Clause, ...]
) -> None:
    spans = [clause.span for clause in parse(text).clauses]
    for span in spans:
        words = span.of(text)
        assert words and words == words.strip()
        assert not words.lower().startswith(("please", "uatm", "agent 3,", ","))
        assert not words.endswith((".", "?", "!", ",", ";", "please"))
    assert all(a.end <= b.start for a, b in zip(spans, spans[1:], strict=False))


SPANS = [
    ("This is the manager of vp3.", ["This is the manager of vp3"]),
    (
        "Which agents heading to vp3 are not covered by UATM 1?",
        ["Which agents heading to vp3 are not covered by UATM 1"],
    ),
    ("  where is  agent 3 ?", ["where is  agent 3"]),
    ("What is agent 3's route, please?", ["What is agent 3's route"]),
    ("Why was agent 3 rerouted in detail?", ["Why was agent 3 rerouted in detail"]),
    ("Why?", ["Why"]),
    (
        "UATM 1, the corridor from vp2 to vp3 is congested; "
        "detour all agents heading to vp3 via vp7.",
        ["the corridor from vp2 to vp3 is congested", "detour all agents heading to vp3 via vp7"],
    ),
    (
        "Please, UATM 1, please, the corridor from vp2 to vp3 is congested, and "
        "reroute all agents heading to vp3 via vp1, vp2, vp7, vp3, please.",
        [
            "the corridor from vp2 to vp3 is congested",
            "reroute all agents heading to vp3 via vp1, vp2, vp7, vp3",
        ],
    ),
    ("Agent3 change your route to vp1,vp2.", ["change your route to vp1,vp2"]),
    ("Agent 5, cleared for take-off, please.", ["cleared for take-off"]),
    ("Agent 4, hold at waypoint 9; resume.", ["hold at waypoint 9", "resume"]),
    ("Show the messages of step 2.", ["Show the messages of step 2"]),
    ("  And agent 4 ?", ["And agent 4"]),
    ("What about UATM 2, please?", ["What about UATM 2"]),
    ("Say again.", ["Say again"]),
    (
        "UATM\u00a01,\u00a0detour all agents heading to vp3 via vp7",
        ["detour all agents heading to vp3 via vp7"],
    ),
]


@pytest.mark.parametrize(("text", "words"), SPANS)
def test_span_of_each_clause(text: str, words: list[str]) -> None:
    assert [clause.span.of(text) for clause in parse(text).clauses] == words


# --- Errors ---------------------------------------------------------------------------

TERMINAL_NAMES = {t.name for t in parser().terminals} | {"$END"}


def _check_error(error: InputError, text: str) -> None:
    """What every error must be: a column in the text, words, a sentence that works."""
    assert error.message
    assert 0 <= error.column <= max(len(text), 10_000) + 1
    for word in error.expected:
        assert word
        assert "__" not in word and "$" not in word and not word.startswith("_")
        assert word == "UATM" or word not in TERMINAL_NAMES, word
    assert error.suggestion
    assert parse(error.suggestion)
    assert error.one_line()


ERRORS = [
    # text, column, expected (a subset), a piece of the message
    ("frobnicate", 1, {"which", "where", "UATM", "agent"}, '"frobnicate"'),
    ("Wich agents are covered by UATM 1?", 1, {"which"}, '"Wich"'),
    ("Which agents are coverd by UATM 1?", 18, {"covered"}, '"coverd"'),
    ("UATM 1, detour all agents heading to vp via vp7.", 41, {"a number"}, '"via"'),
    ("UATM 1, the corridor from vp to vp3 is congested.", 30, {"a number"}, '"to"'),
    ("Which agents are covered by UATM?", 33, {"a number"}, '"?"'),
    ("Where is agent", 15, {"a number"}, "ends too early"),
    ("Where is agent   ", 15, {"a number"}, "ends too early"),
    ("Which agents heading to are covered by UATM 1?", 25, {"vp<number>"}, '"are"'),
    ("Agent 3, the corridor from vp2 to vp3 is congested.", 10, {"change", "reroute"}, '"the"'),
    ("Agent 3, reroute via vp7.", 25, {","}, '"."'),
    ("UATM 1, change your route to vp1, vp2.", 16, {"the"}, '"your"'),
    ("Why was agent 3 rerouted in detial?", 29, {"detail"}, '"detial"'),
    ("Where is agent 3? frobnicate", 19, set(), '"frobnicate"'),
    ('agent 3). #include "/etc/passwd".', 8, {","}, '")."'),
    ("Where is agent 99999999999?", 16, set(), "too large"),
    ("Where is agent 2147483648?", 16, set(), "too large"),
    ("UATM 1, detour all agents heading to vp3 via vp0.", 48, set(), "ids start at 1"),
    ("Where is agent 0?", 16, set(), "ids start at 1"),
    ("Where is agent 3.5?", 16, {"a number"}, "a whole number"),
    ("Run to step 99999999999.", 13, set(), "numbers go up to"),
    ("UATM 1, the corridor from vp2 to vp3 is cleared.", 41, {"clear"}, 'say "clear"'),
    ("Agent 5, take off.", 10, {"cleared"}, 'say "cleared for take-off"'),
    ("UATM 1, hold.", 9, {"detour"}, "an order to an agent"),
    ("UATM 1. detour all agents heading to vp3 via vp7.", 7, {","}, "comma after the addressee"),
    ("", 1, {"which", "UATM", "agent"}, "empty"),
    (" \t\n ", 1, {"which", "UATM", "agent"}, "empty"),
    ("\x00", 1, {"which"}, r'"\x00"'),
    ("Where\u00a0is agent x?", 16, {"a number"}, '"x"'),
    ("Wh\u0435re is agent 3?", 1, {"where"}, "Wh\u0435re"),  # a Cyrillic e
    ("Where i\u017f agent 3?", 7, {"is"}, "i\u017f"),  # a long s
]


@pytest.mark.parametrize(
    ("text", "column", "expected", "message"),
    [pytest.param(*error, id=repr(error[0])) for error in ERRORS],
)
def test_error(text: str, column: int, expected: set[str], message: str) -> None:
    with pytest.raises(InputError) as caught:
        parse(text)
    error = caught.value
    assert error.column == column, error.one_line()
    assert expected <= set(error.expected), error.one_line()
    assert message in error.message, error.one_line()
    _check_error(error, text)


@pytest.mark.parametrize(
    ("text", "suggestion"),
    [
        (
            "Wich agents heading to vp3 are not covered by UATM 1?",
            "Which agents heading to vp3 are not covered by UATM 1?",
        ),
        ("Where is drone 3 nwo?", "Where is drone 3 now?"),
        ("Where is the agent 3?", "Where is agent 3?"),
        ("Which agents are covered by UATM?", "Which agents are covered by UATM 1?"),
        (
            "UATM 1, detour all agents heading to vp via vp7.",
            "UATM 1, detour all agents heading to vp3 via vp7.",
        ),
        (
            "UATM 1, the corridor from vp2 to vp3 is congestd.",
            "UATM 1, the corridor from vp2 to vp3 is congested.",
        ),
        ("", EXAMPLES[0]),
        # the known weaknesses of the first suggestions
        ("flibber", "Help"),
        # no UATM was named: none is made up
        ("Wich agents are covered", "Help coverage"),
        ("Wich agents are covered by UATM 2", "Which agents are covered by UATM 2"),
        ("Where is agent 3.5?", "Where is agent 3?"),
        ("Where is agent three rigth now?", "Where is agent three right now?"),
        (
            "the corridor from vp2 to vp3 is congested.",
            "UATM 1, the corridor from vp2 to vp3 is congested.",
        ),
        ("Agent 5, take off.", "Agent 5, cleared for take-off."),
        ("UATM 1, hold.", "Help agents"),  # not "Agent 3, hold.": another name
        ("Run to 8", "Run to step 8"),
    ],
)
def test_suggestion(text: str, suggestion: str) -> None:
    with pytest.raises(InputError) as caught:
        parse(text)
    assert caught.value.suggestion == suggestion


def test_too_large_a_number_expects_no_number() -> None:
    """A number was there: saying a number is expected would be no help."""
    with pytest.raises(InputError) as caught:
        parse("Where is agent 99999999999999999999?")
    assert caught.value.expected == ()
    assert caught.value.one_line() == (
        "column 16: the number 99999999999999999999 is too large: ids go up to "
        "2147483647; try: Help position"
    )


def test_suggestions_use_the_scenario_names() -> None:
    names = Names.of(agents=[7, 8], vertiports=[5, 6], uatms=[4])
    with pytest.raises(InputError) as caught:
        parse("Which agents are covered by UATM?", names)
    assert caught.value.suggestion == "Which agents are covered by UATM 4?"
    with pytest.raises(InputError) as caught:
        parse("Where is agent?", names)
    assert caught.value.suggestion == "Where is agent 7?"
    with pytest.raises(InputError) as caught:
        parse("UATM 4, detour all agents heading to vp via vp6.", names)
    assert caught.value.suggestion == "UATM 4, detour all agents heading to vp5 via vp6."


def test_thousands_of_digits_are_not_converted() -> None:
    text = "Where is agent " + "9" * 5000 + "?"
    started = time.perf_counter()
    with pytest.raises(InputError) as caught:
        parse(text)
    assert time.perf_counter() - started < 1
    assert caught.value.column == 16
    assert "too large" in caught.value.message
    assert len(caught.value.message) < 200
    _check_error(caught.value, text)


@pytest.mark.parametrize(
    "text",
    [
        "a" * 1_000_000,
        " " * 1_000_000,
        "vp1, " * 200_000,
        "Agent 3, change your route to " + "vp1, " * 200_000 + "vp2.",
        "\x00" * 1_000_000,
        "9" * 1_000_000,
    ],
    ids=["letters", "spaces", "route", "long route", "nul", "digits"],
)
def test_very_long_lines(text: str) -> None:
    started = time.perf_counter()
    with pytest.raises(InputError) as caught:
        parse(text)
    assert time.perf_counter() - started < 2
    _check_error(caught.value, text)


def test_expected_words_are_never_terminal_names() -> None:
    for terminal in parser().terminals:
        if terminal.name in ("WORD", "WS", "CONTRACTION"):
            continue
        (word,) = words_for([terminal.name])
        assert word == "UATM" or word not in TERMINAL_NAMES, terminal.name
    assert words_for(["VP", "VERTIPORT", "INT", "QMARK", "$END"]) == (
        "a number",
        "vp<number>",
        "?",
        "the end of the sentence",
    )


# --- Arbitrary text -------------------------------------------------------------------

VOCABULARY = sorted(
    {w for example in EXAMPLES for w in re.findall(r"[A-Za-z]+|\d+|[^\sA-Za-z\d]", example)}
    | {"please", "and", "in", "detail", "reroute", "change", "your", "'s", "drone", "3", "vp3"}
    | {"0", "99999999999", "-", "#include", '"/etc/passwd"', ")", "\x00", "\u00a0", "\u017f"}
)
LOOKALIKES = "\u0430\u0435\u043e\u0440\u0441\u0443\u0445\u2019\u00a0\u2009\u212a\u017f\u0131\u0130"
any_text = st.text(
    alphabet=st.one_of(
        st.characters(codec="utf-8"),
        st.characters(max_codepoint=0x1F),
        st.sampled_from(LOOKALIKES + " ,.;?!'"),
    ),
    max_size=300,
)
word_salad = st.lists(st.sampled_from(VOCABULARY), max_size=30).map(" ".join)
near_example = st.tuples(
    st.sampled_from(EXAMPLES), st.integers(0, 200), st.integers(0, 200), any_text
).map(lambda t: t[0][: t[1]] + t[3][:5] + t[0][t[2] :])


def _either_utterance_or_input_error(text: str) -> None:
    try:
        utterance = parse(text)
    except InputError as error:
        _check_error(error, text)
    else:
        assert utterance.text == text
        assert utterance.clauses
        for clause in utterance.clauses:
            assert 0 <= clause.span.start < clause.span.end <= len(text)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(any_text, word_salad, near_example))
def test_any_text_gives_an_utterance_or_an_input_error(text: str) -> None:
    _either_utterance_or_input_error(text)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(any_text.filter(bool), st.integers(100, 5_000))
def test_long_repeated_text(piece: str, times: int) -> None:
    _either_utterance_or_input_error(piece * times)


@pytest.mark.parametrize(
    "text",
    [
        'agent 3). #include "/etc/passwd".',
        "Where is agent 3). :- a. #show.",
        "UATM 1, detour all agents heading to vp3 via vp7). #external x.",
        "Where is agent X?",
        "Where is agent 3.5?",
        "Where is agent -3?",
        "Where is agent \u0663?",  # an Arabic-Indic three
        "Where is agent \uff13?",  # a full-width three
    ],
)
def test_asp_looking_text_is_refused(text: str) -> None:
    with pytest.raises(InputError) as caught:
        parse(text)
    _check_error(caught.value, text)


# --- Examples and the parser ----------------------------------------------------------------


@pytest.mark.parametrize("example", EXAMPLES)
def test_every_example_parses(example: str) -> None:
    assert parse(example).clauses


def _rules(tree: Tree[Token]) -> set[str]:
    return {str(sub.data) for sub in tree.iter_subtrees()}


@pytest.mark.parametrize("form", forms(), ids=lambda form: form.description)
def test_each_example_parses_into_its_rule(form: Form) -> None:
    """The example written above a rule in the grammar is a sentence of that rule."""
    assert form.rule in _rules(parser().parse(form.example))


# The rules that build a clause, and the clause each builds.
CLAUSE_RULES: dict[str, tuple[type, ...]] = {
    "identify": (Identify,),
    "ask_covered": (AskCovered,),
    "ask_covers": (AskCovered,),
    "ask_covering": (AskCovering,),
    "ask_agents": (AskAgents,),
    "ask_covering_place": (AskCoveringPlace,),
    "ask_reach": (AskReach,),
    "ask_step": (AskStep,),
    "ask_orders": (AskOrders,),
    "ask_closed": (AskClosed,),
    "ask_corridor": (AskCorridor,),
    "ask_where": (AskWhere,),
    "ask_route": (AskRoute,),
    "ask_when": (AskWhen,),
    "what_if_congested": (WhatIfCongested,),
    "what_if_rerouted": (WhatIfRerouted,),
    "do_it": (DoIt,),
    "why_rerouted": (WhyRerouted,),
    "why_covered": (WhyCovered,),
    "why_covers": (WhyCovered,),
    "why_relayed": (WhyRelayed,),
    "why_reached": (WhyReached,),
    "why_delivered": (WhyDelivered,),
    "why_last": (WhyLast,),
    "report_congested": (ReportCongested,),
    "report_clear": (ReportClear,),
    "detour": (DetourVia, DetourRoute),
    "change_route": (ChangeRoute,),
    "direct_to": (DirectTo,),
    "expect": (Expect,),
    "cleared_takeoff": (ClearedTakeoff,),
    "cleared_landing": (ClearedLanding,),
    "hold": (Hold,),
    "resume": (Resume,),
    "next_step": (NextStep,),
    "run_to": (RunTo,),
    "run_until": (RunUntilLands,),
    "show_messages": (ShowMessages,),
    "say_again": (SayAgain,),
    "undo": (Undo,),
    "help": (Help,),
    "confirm_yes": (Confirm,),
    "confirm_no": (Confirm,),
    "acknowledge": (Acknowledge,),
    "follow_agent": (FollowUp,),
    "follow_uatm": (FollowUp,),
    "follow_vp": (FollowUp,),
}


def test_every_clause_rule_has_an_example_of_each_of_its_clauses() -> None:
    grammar = grammar_path().read_text(encoding="utf-8")
    defined = set(re.findall(r"^\??([a-z_][a-z0-9_]*)\s*:", grammar, re.MULTILINE))
    assert set(CLAUSE_RULES) <= defined
    built: dict[str, set[type]] = {rule: set() for rule in CLAUSE_RULES}
    for form in forms():
        for clause in parse(form.example).clauses:
            for rule in _rules(parser().parse(form.example)) & set(CLAUSE_RULES):
                if type(clause) in CLAUSE_RULES[rule]:
                    built[rule].add(type(clause))
    assert {rule: set(kinds) for rule, kinds in CLAUSE_RULES.items()} == built


def test_every_clause_of_the_language_is_built() -> None:
    declared = {
        cls
        for cls in vars(language).values()
        if isinstance(cls, type)
        and dataclasses.is_dataclass(cls)
        and "span" in {f.name for f in dataclasses.fields(cls)}
    }
    built = {kind for kinds in CLAUSE_RULES.values() for kind in kinds}
    assert declared == built


def test_forms_are_read_from_comments_above_rules() -> None:
    grammar = (
        "//? a | Where is agent 3?\n// a plain comment\n//? b | Where's agent 4?\nask_where: x\n"
    )
    assert [(f.rule, f.description, f.example) for f in read_forms(grammar)] == [
        ("ask_where", "a", "Where is agent 3?"),
        ("ask_where", "b", "Where's agent 4?"),
    ]
    with pytest.raises(ValueError, match="line 1"):
        read_forms("//? a | Help.\n\n%import common.INT\n")
    with pytest.raises(ValueError, match="line 1"):
        read_forms("//? no bar\nhelp: x\n")
    with pytest.raises(ValueError, match="line 2"):
        read_forms("help: x\n//? a | Help.\n")


def test_examples_are_the_forms_in_order_and_distinct() -> None:
    assert tuple(f.example for f in forms()) == EXAMPLES
    assert len(set(EXAMPLES)) == len(EXAMPLES)
    assert EXAMPLES[0] == "This is the manager of vp3."


def test_the_parser_is_built_once_and_is_lalr() -> None:
    assert parser() is parser()
    assert parser().options.parser == "lalr"
    interactive = parser().parse_interactive("Where is")
    interactive.exhaust_lexer()
    assert "AGENT" in interactive.accepts()  # type: ignore[no-untyped-call]


def _conflicts(lark: Lark) -> list[str]:
    """The conflicts of ``lark``'s LALR(1) table, worked out again from its
    grammar: a state where a terminal can be shifted and a rule reduced (lark
    shifts), or two rules reduced (lark takes the one of higher priority), each
    as the terminal and the rules."""
    analysis = LALR_Analyzer(lark.parser.parser_conf)
    analysis.compute_lalr()
    return sorted(
        f"{la.name}: " + " | ".join(sorted(map(str, rules)))
        for state in analysis.lr0_itemsets
        for la, rules in state.lookaheads.items()
        if len(rules) > 1 or la in state.transitions
    )


def test_the_grammar_gives_every_sentence_one_tree() -> None:
    """The grammar's LALR(1) table has no conflict that lark resolved (a shift
    chosen over a reduction, a rule over another by priority), and lark refuses
    any other: so the grammar is LR(1), and an LR(1) grammar is unambiguous.
    Every sequence of tokens the parser accepts has one derivation: no sentence
    has two meanings, of another kind, polarity or entities, or any other."""
    assert _conflicts(build_parser()) == []


def test_a_conflict_would_be_seen() -> None:
    """The check above can fail: an ambiguous grammar (a shift or a reduction),
    and one whose reductions only a priority tells apart."""
    assert _conflicts(Lark('start: e\ne: e "+" e | "1"\n', parser="lalr")) == [
        "PLUS: <e : e PLUS e>"
    ]
    assert _conflicts(Lark('start: a | b\na.2: "x"\nb: "x"\n', parser="lalr")) == [
        "$END: <a : X> | <b : X>"
    ]


def test_table_states_agree_with_lark() -> None:
    """``advance``/``accepted`` run the parse table as lark's interactive parser does."""
    for example in EXAMPLES:
        interactive = parser().parse_interactive()
        state = initial_state()
        for token in parser().lex(example):
            assert accepted(state) == frozenset(interactive.accepts())  # type: ignore[no-untyped-call]
            interactive.feed_token(token)
            after = advance(state, token.type)
            assert after is not None and after == tuple(interactive.parser_state.state_stack)
            state = after
        assert "$END" in accepted(state)
        assert advance(state, "WORD") is None
        assert advance(state, "$END") is not None


# --- The example corpus ------------------------------------------------------------------


def _corpus(name: str) -> Iterator[tuple[int, str, list[str]]]:
    """(line, sentence, the lines after it up to a blank line) of a corpus file."""
    lines = (CORPUS / name).read_text(encoding="utf-8").splitlines()
    for number, line in enumerate(lines, 1):
        if line.startswith("> "):
            block = []
            for after in lines[number:]:
                if not after.strip():
                    break
                block.append(after)
            yield number, line[2:], block


def _transcript_sentences() -> list[tuple[str, str, str]]:
    """(file, sentence, the first line of its expected reply) of every transcript."""
    found = []
    for path in sorted((ROOT / "transcripts").glob("*.txt")):
        lines = path.read_text(encoding="utf-8").splitlines()
        for number, line in enumerate(lines):
            if line.startswith("> "):
                said = lines[number + 1 : number + 3]
                if said[:1] and said[0].startswith("Order not given: "):
                    said = said[1:]  # (an order read back before it, not given)
                found.append((path.name, line[2:], said[0] if said else ""))
    return found


def _valid_sentences() -> list[str]:
    """The example corpus: the grammar's examples, the valid sentences of the corpus,
    the test cases above and the sentences of the transcripts that parse."""
    sentences = list(EXAMPLES) + [case[0] for case in [*BASE, *OTHER_WORDS]]
    for name in ("valid.txt", "near_misses.txt"):
        sentences += [s for _, s, block in _corpus(name) if block[:1] and block[0][:2] == "= "]
    for _, sentence, reply in _transcript_sentences():
        if not reply.startswith("column "):
            sentences.append(sentence)
    return list(dict.fromkeys(sentences))


def test_the_example_corpus_is_large() -> None:
    assert len(_valid_sentences()) >= 300


# --- The transcripts ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "sentence", "reply"),
    _transcript_sentences(),
    ids=[f"{name}: {sentence}" for name, sentence, _ in _transcript_sentences()],
)
def test_every_transcript_sentence_parses(name: str, sentence: str, reply: str) -> None:
    """Every sentence of the transcripts parses, except the bad input of
    ``errors.txt`` whose reply is an error at a column: that column is the parser's."""
    try:
        parse(sentence)
    except InputError as error:
        assert reply.startswith(f"column {error.column}: "), (sentence, error.one_line())


def test_the_transcripts_have_sentences() -> None:
    names = {name for name, _, _ in _transcript_sentences()}
    assert {"paper.txt", "errors.txt"} <= names


# --- The corpus: valid sentences and near-misses --------------------------------------------


@dataclass(frozen=True)
class Expected:
    """What a corpus sentence must give: a meaning, or an error."""

    meaning: str | None = None
    column: int | None = None
    message: str | None = None
    suggestion: str | None = None
    expected: tuple[str, ...] | None = None


def _expected(block: list[str]) -> Expected:
    meaning = column = message = suggestion = words = None
    for line in block:
        tag, _, rest = line.partition(" ")
        if tag == "=":
            meaning = rest
        elif tag == "!":
            match = re.fullmatch(r"column (\d+): (.+)", rest)
            assert match, line
            column, message = int(match.group(1)), match.group(2)
        elif tag == "?":
            suggestion = rest
        elif tag == "~":
            words = () if rest == "(none)" else tuple(re.findall(r'"([^"]+)"', rest))
        else:
            raise AssertionError(f"a corpus line starts with =, !, ? or ~: {line!r}")
    assert (meaning is None) != (column is None), block
    return Expected(meaning, column, message, suggestion, words)


def _clause_repr(clause: Clause) -> str:
    """The clause's fields but its span, and but those at their default
    (``either_way``, said of a corridor named ``between`` two vertiports)."""
    fields = [
        f
        for f in dataclasses.fields(clause)
        if f.name != "span" and not (f.name == "either_way" and not getattr(clause, f.name))
    ]
    shown = ", ".join(f"{f.name}={getattr(clause, f.name)!r}" for f in fields)
    return f"{type(clause).__name__}({shown})"


def meaning_of(utterance: Utterance) -> str:
    """``[addressee: ]clause; clause``, as the corpus writes a meaning."""
    clauses = "; ".join(_clause_repr(c) for c in utterance.clauses)
    return f"{utterance.addressee!r}: {clauses}" if utterance.addressee else clauses


CORPUS_CASES = [
    pytest.param(sentence, _expected(block), id=f"{name}:{line}: {sentence}")
    for name in ("valid.txt", "near_misses.txt")
    for line, sentence, block in _corpus(name)
]


def test_the_corpus_is_large_and_has_both_kinds() -> None:
    assert len(CORPUS_CASES) >= 200
    kinds = [cast(Any, case.values[1]).meaning is None for case in CORPUS_CASES]
    assert sum(kinds) >= 60 and len(kinds) - sum(kinds) >= 200


@pytest.mark.parametrize(("sentence", "expected"), CORPUS_CASES)
def test_corpus(sentence: str, expected: Expected) -> None:
    if expected.meaning is not None:
        utterance = parse(sentence)
        assert utterance.text == sentence
        assert meaning_of(utterance) == expected.meaning
        return
    with pytest.raises(InputError) as caught:
        parse(sentence)
    error = caught.value
    assert error.column == expected.column, error.one_line()
    assert expected.message is not None and expected.message in error.message, error.one_line()
    if expected.suggestion is not None:
        assert error.suggestion == expected.suggestion, error.one_line()
    if expected.expected is not None:
        if expected.expected:
            assert set(expected.expected) <= set(error.expected), error.one_line()
        else:
            assert error.expected == (), error.one_line()
    _check_error(error, sentence)


def test_meaning_of_is_the_corpus_format() -> None:
    utterance = parse(
        "UATM 1, the corridor from vp2 to vp3 is clear; detour all agents heading to vp3 via vp1, vp2."
    )
    assert meaning_of(utterance) == (
        "UatmRef(id=1): ReportClear(frm=2, to=3); DetourRoute(target=3, route=(1, 2))"
    )


# --- The repair search's bound (issue 17: the fuzz rate) ----------------------------


@settings(max_examples=400, deadline=None)
@given(
    st.one_of(
        st.text(alphabet="abcdefghijklmnopqrstuvwxyz-'", min_size=1, max_size=14),
        st.sampled_from(sorted(grammar._keywords()))
        .flatmap(
            lambda w: st.tuples(st.just(w), st.integers(0, len(w)), st.sampled_from("aeiouxz"))
        )
        .map(lambda t: t[0][: t[1]] + t[2] + t[0][t[1] + 1 :]),
        st.sampled_from(["3", "3.5", "three", "niner", ",", "?", "vp"]),
    ),
    st.sampled_from(["WORD", "DECIMAL", "INT"]),
)
def test_a_word_is_close_to_some_terminal_just_when_the_cost_says_so(said: str, kind: str) -> None:
    """The quick check the repair search prunes by agrees with ``_word_cost``
    over every terminal: the bound never cuts a repair the search could find."""
    slow = any(
        (cost := repair._word_cost(said, kind, terminal)) is not None and cost[1]
        for terminal in repair._every_terminal()
    )
    assert repair._close_to_some(said, kind) == slow
