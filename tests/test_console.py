"""The console a vertiport manager uses: the prompt_toolkit chat driven through a pipe
input, with what it prints checked; completion and grey hints; errors with a caret;
readback before commit; ``Help`` and follow-up questions (``assistant.dialogue.conversation``).

Tests that need the screen (the completion list, colours) render the prompt on a
VT100 output written into a string, as a terminal would receive it.
"""

from __future__ import annotations

import io
import re
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from prompt_toolkit.buffer import Buffer
from prompt_toolkit.completion import CompleteEvent
from prompt_toolkit.data_structures import Size
from prompt_toolkit.document import Document
from prompt_toolkit.input import create_pipe_input
from prompt_toolkit.output import ColorDepth, DummyOutput, Output
from prompt_toolkit.output.vt100 import Vt100_Output

from assistant.core.errors import InputError
from assistant.core.resources import default_scenario, grammar_path
from assistant.dialogue.conversation import follow_up, forms_table, help_lines, readme_with_forms
from assistant.dialogue.session import Session
from assistant.interfaces import repl
from assistant.interfaces.render import console
from assistant.language.clauses import (
    AskAgents,
    AskCovered,
    AskCoveringPlace,
    AskReach,
    AskRoute,
    AskWhen,
    AskWhere,
    FollowUp,
    Help,
    Span,
    WhyDelivered,
    WhyRelayed,
    WhyRerouted,
)
from assistant.language.complete import (
    LISTED_NAMES,
    NextWordsSuggest,
    SentenceCompleter,
    candidates,
    hint,
)
from assistant.language.parse import EXAMPLES, Names, forms, parse, parser, topics
from assistant.world.scenario import Scenario, load_scenario

CTRL_C, CTRL_D, ENTER, TAB, RIGHT = "\x03", "\x04", "\r", "\t", "\x1b[C"
COVERED = "Which agents are covered by UATM 1?"
COVERED_REPLY = "UATM 1 covers agents 1, 2, 4 and 5."
CONGESTED = "UATM 1, the corridor from vp2 to vp3 is congested."
S = Span(0, 0)  # spans are compared on their own
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b\][^\x07]*\x07|\x1b[=>]")


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


@pytest.fixture(autouse=True)
def state_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    monkeypatch.delenv("NO_COLOR", raising=False)
    return tmp_path / "state"


class Screen:
    """A terminal of 100 columns whose output is kept as text."""

    def __init__(self) -> None:
        self.file = io.StringIO()
        self.output = Vt100_Output(self.file, lambda: Size(rows=30, columns=100), term="xterm")

    @property
    def raw(self) -> str:
        return self.file.getvalue()

    @property
    def lines(self) -> list[str]:
        """What was written, without escape sequences, one item per line."""
        return [line.rstrip() for line in ANSI.sub("", self.raw).replace("\r", "\n").split("\n")]


def chat(
    session: Session,
    *keys: str,
    output: Output | None = None,
    later: Callable[[Callable[[str], None]], None] | None = None,
) -> tuple[int, list[str]]:
    """Run the chat on ``keys`` (``later`` sends more keys from a thread); the exit
    status and the lines printed as replies."""
    buffer = io.StringIO()
    with create_pipe_input() as pipe:
        for key in keys:
            pipe.send_text(key)
        thread = threading.Thread(target=later, args=(pipe.send_text,)) if later else None
        if thread:
            thread.start()
        code = repl.run_chat(
            session, input=pipe, output=output or DummyOutput(), out=console(buffer)
        )
        if thread:
            thread.join()
    return code, buffer.getvalue().splitlines()


def slowly(*keys: str, pause: float = 0.3) -> Callable[[Callable[[str], None]], None]:
    """Send each key after a pause: the grey hint is computed between keystrokes."""

    def send_all(send: Callable[[str], None]) -> None:
        for key in keys:
            time.sleep(pause)
            send(key)

    return send_all


# ------------------------------------------------------------------- completion


def test_completion_list_on_the_screen_is_the_scenario_uatms(paper: Scenario) -> None:
    screen = Screen()
    code, out = chat(
        Session(paper),
        "Which agents are covered by UATM ",
        TAB,
        CTRL_C,
        CTRL_D,
        output=screen.output,
    )
    assert code == 0 and out == [repl.GREETING]
    listed = [line.split() for line in screen.lines if re.fullmatch(r"[\d ]+", line.strip())]
    assert ["1", "2", "3"] in listed  # listed below the line, as readline does


def test_completer_offers_exactly_the_scenario_names(paper: Scenario, tiny: Path) -> None:
    def offered(completer: SentenceCompleter, text: str) -> list[str]:
        event = CompleteEvent(completion_requested=True)
        return [c.text for c in completer.get_completions(Document(text), event)]

    completer = repl.completer_of(Session(paper))
    assert offered(completer, "Which agents are covered by UATM ") == ["1", "2", "3"]
    assert offered(completer, "Where is agent 1") == ["1", *(str(n) for n in range(10, 20))]
    assert offered(completer, "This is the manager of ") == [
        "vertiport",
        *(f"vp{n}" for n in range(1, 8)),
    ]
    steps = sorted(atom.arguments[0].number for atom in paper.atoms_of("step", 1))
    assert offered(completer, "Run to step ") == [str(n) for n in steps] != []
    small = repl.completer_of(Session(load_scenario(tiny)))
    assert offered(small, "Which agents are covered by UATM ") == ["1", "2"]
    assert offered(small, "UATM 1, detour all agents heading to vp") == [
        f"vp{n}" for n in range(1, 5)
    ]


@pytest.mark.parametrize("typed", ["", "1", "12", "99", "7"])
def test_a_long_list_of_names_is_the_first_ones_that_fit(typed: str) -> None:
    """With 10,000 agents, after ``agent`` the completer lists the words that fit and
    the smallest ``LISTED_NAMES`` agent numbers that start with what is typed."""
    names = Names.of(range(1, 10_001), range(1, 8), range(1, 4), range(1, 10))
    _, found = candidates(f"Where is agent {typed}", names)
    fitting = [str(n) for n in range(1, 10_001) if str(n).startswith(typed)]
    assert [c.text for c in found] == fitting[:LISTED_NAMES]
    _, few = candidates("Which agents are covered by UATM ", names)
    assert [c.text for c in few] == ["1", "2", "3"]


def test_completion_spells_words_as_typed() -> None:
    names = Names.of(range(1, 4), range(1, 4), range(1, 3))
    partial, found = candidates("", names)
    words = [c.text for c in found]
    assert partial == "" and {"Which", "Where", "UATM", "Agent", "Help", "And"} <= set(words)
    assert not [w for w in words if w.startswith("_") or w.isupper() and w != "UATM"]
    assert [c.text for c in candidates("wh", names)[1]] == ["what", "when", "where", "which", "why"]
    assert [c.text for c in candidates("Wh", names)[1]] == ["What", "When", "Where", "Which", "Why"]
    assert [c.text for c in candidates("Agent 5, cleared for take-", names)[1]] == ["take-off"]
    assert [c.text for c in candidates("What'", names)[1]] == ["'s"]
    assert candidates("Where is agent 3? ", names)[1] == ()  # nothing comes after the end
    assert candidates("Whre is ", names)[1] == ()  # nothing after a word not understood
    assert candidates("Where is agent #", names)[1] == ()  # nor after a character unknown


def test_grey_hint_of_the_next_words() -> None:
    names = Names.of(range(1, 21), range(1, 8), range(1, 4))
    assert hint("Which", names) == ""  # "Which agents ..." or "Which UATM covers ..."
    assert hint("Whi", names) == "ch"
    assert hint("Which agents are not", names) == " covered by UATM"
    assert hint("Which agents are covered", names) == " by UATM"  # three UATMs: no number
    one = Names.of(range(1, 21), range(1, 8), [1])
    assert hint("Which agents are covered", one) == " by UATM 1"
    assert hint("UATM 1, detour all", names) == " agents heading to"
    assert hint("Agent 3, change your", names) == " route to"
    assert hint("Agent 3, change your route to vp1", names) == ""  # ",", or the next vp
    assert hint("Where is agent 3", names) == ""  # the sentence may end here
    assert hint("Agent 4, hold", names) == ""  # "hold" is a whole order
    assert hint("Wh", names) == ""  # four words start so
    suggest = NextWordsSuggest(names)
    found = suggest.get_suggestion(Buffer(), Document("Run to"))
    assert found is not None and found.text == " step"
    assert suggest.get_suggestion(Buffer(), Document("Run to", cursor_position=3)) is None


def test_tab_completes_a_word_in_the_chat(paper: Scenario) -> None:
    code, out = chat(Session(paper), "Which agents are cov", TAB, " by UATM 1?", ENTER, CTRL_D)
    assert code == 0
    assert out[1:] == [COVERED_REPLY]


def test_right_arrow_takes_the_grey_hint(paper: Scenario) -> None:
    code, out = chat(
        Session(paper),
        "Which agents are covered",
        later=slowly(RIGHT, " 1?", ENTER, CTRL_D),
    )
    assert code == 0
    assert out[1:] == [COVERED_REPLY]


def test_completion_is_fast() -> None:
    """Well under a millisecond a keystroke (``benchmarks/completion.py`` measures it)."""
    completer = SentenceCompleter(range(1, 21), range(1, 8), range(1, 4))
    suggest = NextWordsSuggest.like(completer)
    lines = [example[:i] for example in EXAMPLES for i in range(1, len(example) + 1)]
    parser()
    started = time.perf_counter()
    for line in lines:
        document = Document(line)
        list(completer.get_completions(document, CompleteEvent()))
        suggest.get_suggestion(Buffer(), document)
    per_keystroke = (time.perf_counter() - started) / len(lines)
    assert per_keystroke < 0.005


# ------------------------------------------------------------------------ errors


def test_error_with_a_caret_in_the_chat(paper: Scenario) -> None:
    code, out = chat(
        Session(paper),
        "Whre is agent 3?",
        ENTER,
        "Which agents are coverd by UATM 1?",
        ENTER,
        CTRL_D,
    )
    assert code == 0
    assert out[1:5] == [
        "  Whre is agent 3?",
        '  ^^^^ I did not understand "Whre" here',
        '  expected "affirm", "agent", "between", "can", "cancel", "change", "cleared", '
        '"correct", "corridor", "detour", "direct", "expect", "help", "hold", "how", "is", '
        '"negative", "next", "no", "proceed", "reroute", "resume", "route", "run", "say", '
        '"show", "the", "this", "UATM", "undo", '
        '"what", "when", "where", "which", "why", "wilco", "will", "yes", "your", "vp<number>", '
        '"and" or "please"',
        "  did you mean: Where is agent 3?",
    ]
    assert out[5:] == [
        "  Which agents are coverd by UATM 1?",
        '                   ^^^^^^ I did not understand "coverd" here',
        '  expected "at", "covered", "heading", "holding", "in", "not" or "waiting"',
        "  did you mean: Which agents are covered by UATM 1?",
    ]


def test_error_of_the_session_gets_a_caret_too(paper: Scenario) -> None:
    code, out = chat(Session(paper), "Where is agent 42?", ENTER, CTRL_D)
    assert code == 0
    assert out[1] == "  Where is agent 42?"
    assert out[2].startswith("                 ^^^ there is no agent 42 in this scenario")
    assert out[3:] == []  # no other agent is suggested: a suggestion never changes a name


# ---------------------------------------------------------------------- readback


def test_order_is_read_back_and_committed_on_correct(paper: Scenario) -> None:
    session = Session(paper)
    screen = Screen()
    code, out = chat(
        session,
        "This is the manager of vp3.",
        ENTER,
        CONGESTED,
        ENTER,
        "correct",
        ENTER,
        CTRL_D,
        output=screen.output,
    )
    assert code == 0
    assert out[2].startswith(
        "UATM 1, the corridor from vp2 to vp3 is congested. "
        "Readback: the corridor from vp2 to vp3 closed; "
    )
    assert out[2].endswith(" Correct?")
    assert out[3].startswith("UATM 1: the corridor from vp2 to vp3 is closed to new routes.")
    assert len(out) == 4
    assert len(session.orders) == 1 and session.pending is None
    assert any(line.startswith("vp3 (correct/negative)> correct") for line in screen.lines)


def test_order_is_dropped_on_negative(paper: Scenario) -> None:
    session = Session(paper)
    code, out = chat(
        session,
        "This is the manager of vp3.",
        ENTER,
        CONGESTED,
        ENTER,
        "negative",
        ENTER,
        "What is the route of agent 3?",
        ENTER,
        CTRL_D,
    )
    assert code == 0
    assert out[2].endswith(" Correct?")
    assert session.orders == [] and session.pending is None
    assert out[-1] == "Agent 3's route is vp1 -> vp2 -> vp3."


def test_prompt_waits_for_the_readback(paper: Scenario) -> None:
    session = Session(paper, speaker=3)
    assert repl.prompt_of(session) == "vp3> "
    reply = repl.safe_handle(session, CONGESTED, confirm=True)
    assert reply.extra["pending"] is True and session.orders == []
    assert repl.prompt_of(session) == "vp3 (correct/negative)> "
    repl.safe_handle(session, "Affirm.")
    assert repl.prompt_of(session) == "vp3> " and len(session.orders) == 1


# ----------------------------------------------------------------- the terminal


def test_ctrl_c_clears_the_line_and_ctrl_d_leaves(paper: Scenario, state_home: Path) -> None:
    code, out = chat(Session(paper), "Where is ag", CTRL_C, COVERED, ENTER, CTRL_D, COVERED, ENTER)
    assert code == 0
    assert out == [repl.GREETING, COVERED_REPLY]
    history = (state_home / "uatm-assistant" / "history").read_text(encoding="utf-8")
    assert COVERED in history and "Where is ag\n" not in history


def _coloured(raw: str) -> bool:
    return bool(re.search(r"\x1b\[[0-9;]*(3[0-9]|9[0-7]|38;[25];[0-9;]+)m", raw))


def test_no_color_turns_the_prompt_colours_off(
    paper: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    keys = slowly("Run to", CTRL_C, CTRL_D)
    screen = Screen()
    chat(Session(paper), output=screen.output, later=keys)
    assert _coloured(screen.raw)  # the grey hint " step"
    assert "step" in "".join(screen.lines)
    monkeypatch.setenv("NO_COLOR", "1")
    screen = Screen()
    chat(Session(paper), output=screen.output, later=keys)
    assert "step" in "".join(screen.lines)
    assert not _coloured(screen.raw)


def test_colour_depth(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("NO_COLOR", "1")
    assert repl.colour_depth(DummyOutput()) == ColorDepth.DEPTH_1_BIT
    monkeypatch.delenv("NO_COLOR")
    assert repl.colour_depth(DummyOutput()) is None
    assert repl.colour_depth(None) == ColorDepth.DEPTH_1_BIT  # pytest's stdout: no terminal


# --------------------------------------------------------- Help and follow-ups


def test_the_readme_table_is_the_grammar_forms() -> None:
    """README.md's table of forms is made from the grammar (``make readme``)."""
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    assert readme_with_forms(readme) == readme, "README.md is stale: run make readme"
    table = forms_table()
    assert len(table) == 2 + len(forms())
    for line, form in zip(table[2:], forms(), strict=True):
        assert f"`{form.example}`" in line and form.description in line


def test_help_of_each_topic_is_its_forms() -> None:
    grammar = grammar_path().read_text(encoding="utf-8")
    rule = re.search(r"(?ms)^topic:(.*?)(?=^\S)", grammar)
    assert rule is not None
    assert set(re.findall(r'"([a-z]+)"i', rule.group(1))) == set(topics())
    for topic in topics():
        lines = help_lines(topic)
        assert lines and set(lines) < set(help_lines())
        assert lines == [f"{f.description}: {f.example}" for f in forms() if f.topic == topic]
        assert parse(f"Help {topic}").clauses[0] == Help(Span(0, 5 + len(topic)), topic)
    assert {f.topic for f in forms()} == set(topics())  # every form has a topic


def test_help_lines_are_the_grammar_forms() -> None:
    lines = help_lines()
    assert len(lines) == len(forms()) >= 30
    for line, form in zip(lines, forms(), strict=True):
        description, _, example = line.partition(": ")
        assert (description, example) == (form.description, form.example)
        assert form.rule in {str(t.data) for t in parser().parse(example).iter_subtrees()}
        assert parse(example).clauses
    assert "take-off clearance: Agent 5, cleared for take-off." in lines
    assert "these forms: Help." in lines


def _follow(text: str) -> FollowUp:
    (clause,) = parse(text).clauses
    assert isinstance(clause, FollowUp)
    return clause


@pytest.mark.parametrize(
    ("previous", "follow", "text", "clause"),
    [
        ("Where is agent 3?", "And agent 4?", "Where is agent 4?", AskWhere(4, S)),
        (
            "What is agent 3's route?",
            "How about agent 12",
            "What is agent 12's route?",
            AskRoute(12, S),
        ),
        (
            "Which agents heading to vp3 are not covered by UATM 1?",
            "What about UATM 2?",
            "Which agents heading to vp3 are not covered by UATM 2?",
            AskCovered(2, True, 3, S),
        ),
        (
            "Which agents heading to vertiport 3 are covered by UATM 1?",
            "And vp5?",
            "Which agents heading to vertiport 5 are covered by UATM 1?",
            AskCovered(1, False, 5, S),
        ),
        (
            "Why did UATM 2 relay the new route to agent 3 in detail?",
            "And agent 6?",
            "Why did UATM 2 relay the new route to agent 6 in detail?",
            WhyRelayed(2, 6, True, S),
        ),
        (
            "Why wasn't agent 8 rerouted?",
            "And agent 9?",
            "Why wasn't agent 9 rerouted?",
            WhyRerouted(9, True, False, S),
        ),
        (
            "Why was the route of agent 4 delivered only at step 5?",
            "And agent 3?",
            "Why was the route of agent 3 delivered only at step 5?",
            WhyDelivered(3, 5, False, S),
        ),
        (
            "Which UATMs can reach agent 3?",
            "And agent 4?",
            "Which UATMs can reach agent 4?",
            AskReach(4, S),
        ),
        ("When will agent 3 land?", "And agent 5?", "When will agent 5 land?", AskWhen(5, None, S)),
        (
            "When will agent 3 reach vp7?",
            "And vp5?",
            "When will agent 3 reach vp5?",
            AskWhen(3, 5, S),
        ),
        (
            "Which UATM covers vp3?",
            "And vp5?",
            "Which UATM covers vp5?",
            AskCoveringPlace(5, None, None, S),
        ),
        (
            "Which agents are heading to vp3?",
            "What about vp7?",
            "Which agents are heading to vp7?",
            AskAgents("heading", (7,), False, S),
        ),
        (
            "How many agents are at vp1?",
            "And vp2?",
            "How many agents are at vp2?",
            AskAgents("at", (2,), True, S),
        ),
    ],
)
def test_follow_up(previous: str, follow: str, text: str, clause: object) -> None:
    again = follow_up(parse(previous), _follow(follow))
    assert again.text == text and again.addressee is None
    (got,) = again.clauses
    assert type(got) is type(clause)
    assert {k: v for k, v in vars(got).items() if k != "span"} == {
        k: v for k, v in vars(clause).items() if k != "span"
    }
    assert got.span.of(again.text) == text.rstrip("?")


@pytest.mark.parametrize(
    ("previous", "follow", "message", "suggestion"),
    [
        (
            "Which agents are covered by UATM 1?",
            "And agent 5?",
            'the last question, "Which agents are covered by UATM 1?", is not about an agent',
            "Where is agent 5?",
        ),
        (
            "Which agents are covered by UATM 1?",
            "And vp5?",
            "is not about a vertiport",
            "Which agents heading to vp5 are covered by UATM 1?",
        ),
        (
            "Which agents are holding?",
            "And vp5?",
            "is not about a vertiport",
            "Which agents are heading to vp5?",
        ),
        ("Which agents are holding?", "And agent 2?", "is not about an agent", "Where is agent 2?"),
        ("Where is agent 3?", "What about UATM 2?", "is not about a UATM", None),
        ("Why?", "And agent 5?", "the last sentence was no question", "Where is agent 5?"),
        ("This is the manager of vp3.", "And vp4?", "was no question", None),
        (CONGESTED, "And agent 4?", "there is no question to ask again", "Where is agent 4?"),
        (None, "What about UATM 2?", "there is no question", None),
    ],
)
def test_follow_up_that_does_not_apply(
    previous: str | None, follow: str, message: str, suggestion: str | None
) -> None:
    with pytest.raises(InputError) as caught:
        follow_up(parse(previous) if previous else None, _follow(follow))
    assert message in caught.value.message
    assert caught.value.suggestion
    assert parse(caught.value.suggestion).clauses
    if suggestion is not None:
        assert caught.value.suggestion == suggestion


def test_a_follow_up_asks_the_last_question_and_never_an_older_one(paper: Scenario) -> None:
    """``And agent 4?`` asks again the question just answered (a why, a shift
    question), keeps it across ``Why?`` and ``Roger``, and after an order, a
    step or a statement has no question to ask again (never an older one)."""
    s = Session(paper, speaker=3)
    s.handle(CONGESTED)
    for question, subject in (
        ("Which UATM covers agent 3?", "UATM"),
        ("Why did UATM 1 not reach agent 10?", "reached agent 4"),
        ("Which UATMs can reach agent 3?", "can reach agent 4"),
        ("When will agent 3 land?", "agent 4 reaches"),
    ):
        assert s.handle(question).ok
        again = s.handle("And agent 4?")
        assert again.ok and subject in again.text, (question, again.text)
        s.handle("Why?")  # an explanation, or an error saying there is nothing to explain
        assert s.handle("Roger.").ok
        assert subject in s.handle("And agent 4?").text
    for other in ("Next step.", "This is the manager of vp3.", "Agent 4, hold."):
        assert s.handle("Where is agent 3?").ok
        assert s.handle(other).ok, other
        after = s.handle("And agent 5?")
        assert not after.ok and "no question to ask again" in after.text, (other, after.text)
