"""The parse stage: sentences to the dataclasses of ``assistant.language``."""

from __future__ import annotations

import dataclasses
import logging
import re
import time
from collections.abc import Callable

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lark import Lark

from assistant.errors import InputError
from assistant.language import (
    Addressee,
    AgentRef,
    AskCovered,
    AskRoute,
    AskWhere,
    ChangeRoute,
    Clause,
    DetourRoute,
    DetourVia,
    Identify,
    ReportCongested,
    Span,
    UatmRef,
    Utterance,
    WhyCovered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from assistant.parse import EXAMPLES, MAX_ID, build_parser, parse, parser, words_for

S = Span(0, 0)  # spans are checked on their own; the meaning tests ignore them


def _meaning(utterance: Utterance) -> tuple[Addressee | None, tuple[Clause, ...]]:
    clauses = tuple(dataclasses.replace(c, span=S) for c in utterance.clauses)
    return utterance.addressee, clauses


U1, U2, A3 = UatmRef(1), UatmRef(2), AgentRef(3)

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
    ("Why?", None, (WhyLast(False, S),)),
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
    ("Where is drone 3?", 10, {"agent"}, 'say "agent 3"'),
    ("Where is drone3?", 10, {"agent"}, 'say "agent 3"'),
    ("Which drones are covered by UATM 1?", 7, {"agents"}, 'say "agents"'),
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
    ("Where is agent 99999999999?", 16, {"a number"}, "too large"),
    ("Where is agent 2147483648?", 16, {"a number"}, "too large"),
    ("UATM 1, detour all agents heading to vp3 via vp0.", 48, {"a number"}, "ids start at 1"),
    ("Where is agent 0?", 16, {"a number"}, "ids start at 1"),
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
        ("Where is drone 3?", "Where is agent 3?"),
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
    ],
)
def test_suggestion(text: str, suggestion: str) -> None:
    with pytest.raises(InputError) as caught:
        parse(text)
    assert caught.value.suggestion == suggestion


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
        if terminal.name in ("WORD", "WS"):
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


def test_one_example_per_form() -> None:
    kinds = {type(clause) for example in EXAMPLES for clause in parse(example).clauses}
    assert kinds == {
        Identify,
        AskCovered,
        AskWhere,
        AskRoute,
        ReportCongested,
        DetourVia,
        DetourRoute,
        ChangeRoute,
        WhyRerouted,
        WhyCovered,
        WhyRelayed,
        WhyReached,
        WhyLast,
    }
    assert len(set(EXAMPLES)) == len(EXAMPLES)


def test_the_parser_is_built_once_and_is_lalr() -> None:
    assert parser() is parser()
    assert parser().options.parser == "lalr"
    interactive = parser().parse_interactive("Where is")
    interactive.exhaust_lexer()
    assert "AGENT" in interactive.accepts()


def test_lalr_grammar_has_no_conflicts(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG, logger="lark")
    build_parser(debug=True)
    conflicts = [r.getMessage() for r in caplog.records if "conflict" in r.getMessage().lower()]
    assert conflicts == []


def test_a_conflict_would_be_seen(caplog: pytest.LogCaptureFixture) -> None:
    """The check above can fail: a grammar with a shift/reduce conflict is logged."""
    caplog.set_level(logging.DEBUG, logger="lark")
    Lark('start: e\ne: e "+" e | "1"\n', parser="lalr", debug=True)
    assert any("conflict" in r.getMessage().lower() for r in caplog.records)
