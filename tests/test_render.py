"""The render layer: replies on a rich console, colour or not, and only render.py imports rich."""

from __future__ import annotations

import ast
import io
import re
from pathlib import Path

import pytest
from rich.console import Console

from assistant.core.errors import InputError
from assistant.core.resources import default_scenario
from assistant.dialogue.reply import Reply, error_reply
from assistant.dialogue.session import Session
from assistant.interfaces import render
from assistant.interfaces.transcript import Exchange, Outcome
from assistant.world.scenario import load_scenario

PACKAGE = Path(render.__file__).resolve().parent

ANSWER = Reply(
    input="Which agents are covered by UATM 1?",
    ok=True,
    kind="answer",
    text="UATM 1 covers agents 1, 2, 4 and 5.",
    agents=(1, 2, 4, 5),
)
ERROR = error_reply(
    "Whre is agent 3?",
    InputError('I did not understand "Whre" here', 1, ("where",), "Where is agent 3?"),
)


def plain() -> Console:
    return Console(record=True, width=80, color_system=None)


def coloured(file: io.StringIO) -> Console:
    return Console(file=file, record=True, width=80, color_system="standard", force_terminal=True)


def test_answer() -> None:
    out = plain()
    render.show_reply(out, ANSWER)
    assert out.export_text() == "UATM 1 covers agents 1, 2, 4 and 5.\n"


def test_error_red_in_colour_plain_without() -> None:
    assert render.reply_text(ERROR).style == "bold red"
    out = plain()
    render.show_reply(out, ERROR)
    text = out.export_text()
    assert " ".join(text.split()) == ERROR.text  # wrapped at 80 columns
    assert "\x1b" not in out.export_text(styles=False)
    file = io.StringIO()
    render.show_reply(coloured(file), ERROR)
    assert "\x1b[1;31m" in file.getvalue()  # bold red
    assert file.getvalue().count("column 1:") == 1


def test_refusal_is_yellow() -> None:
    refused = Reply("x", False, "order", "Unable: the order is refused.", reroutes=())
    assert render.reply_text(refused).style == "yellow"
    assert render.reply_text(ANSWER).style == ""


def test_explanation_has_numbered_lines() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    reply = session.handle("Why was agent 3 rerouted?")
    assert reply.kind == "explanation" and reply.ok
    out = Console(record=True, width=80, color_system=None, soft_wrap=True)
    render.show_reply(out, reply)
    lines = out.export_text().splitlines()
    assert lines[0] == "Agent 3 was rerouted by order 1 (turn 1):"
    steps = lines[1:]
    assert len(steps) >= 3
    numbers = [re.match(r"(\d+)\. ", line) for line in steps]
    assert [int(m.group(1)) if m else None for m in numbers] == list(range(1, len(steps) + 1))
    styled = render.reply_text(reply)
    assert styled.spans and styled.spans[0].style == "bold"  # the lead line
    assert styled.spans[0].end == len(lines[0])


def test_explanation_wraps_at_width_but_keeps_the_words() -> None:
    text = "Lead:\n1. " + "word " * 40 + "\n2. end"
    out = plain()
    render.show_reply(out, Reply("Why?", True, "explanation", text))
    exported = out.export_text()
    assert all(len(line) <= 80 for line in exported.splitlines())
    assert " ".join(exported.split()) == " ".join(text.split())


def test_markup_in_text_is_shown_as_typed() -> None:
    out = plain()
    render.show_echo(out, "[bold]x[/bad] :smile:")
    render.show_reply(out, Reply("x", True, "answer", "[red]not markup[/red]"))
    assert out.export_text() == "> [bold]x[/bad] :smile:\n[red]not markup[/red]\n"


def test_console_honours_no_color(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FORCE_COLOR", "1")  # a terminal, as far as rich can tell
    monkeypatch.delenv("NO_COLOR", raising=False)
    file = io.StringIO()
    render.show_reply(render.console(file), ERROR)
    assert "31m" in file.getvalue()
    monkeypatch.setenv("NO_COLOR", "1")
    file = io.StringIO()
    out = render.console(file)
    assert out.no_color
    render.show_reply(out, ERROR)
    assert "31m" not in file.getvalue()
    assert re.sub(r"\x1b\[[0-9;]*m", "", file.getvalue()) == ERROR.text + "\n"
    monkeypatch.setenv("NO_COLOR", "")  # empty: as if unset (no-color.org)
    assert not render.console(io.StringIO()).no_color


def test_console_plain_when_not_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("FORCE_COLOR", raising=False)
    monkeypatch.delenv("NO_COLOR", raising=False)
    file = io.StringIO()
    render.show_reply(render.console(file), ERROR)
    assert file.getvalue() == ERROR.text + "\n"


def test_show_exchange_with_diff() -> None:
    exchange = Exchange(3, "Which agents are covered by UATM 1?", "UATM 1 covers agent 1.", (4,))
    out = plain()
    render.show_exchange(out, Outcome(exchange, ANSWER), check=True, path="t.txt")
    text = out.export_text()
    assert text.startswith(
        "> Which agents are covered by UATM 1?\nUATM 1 covers agents 1, 2, 4 and 5.\n"
    )
    assert "t.txt:3: > Which agents" in text
    assert "- line 4:" in text


def test_caret_under_the_word_not_understood() -> None:
    assert render.caret_line("Whre is agent 3?", 1) == "^^^^"
    assert render.caret_line("Which agents are coverd by UATM 1?", 18) == " " * 17 + "^" * 6
    assert render.caret_line("Where is agent", 15) == " " * 14 + "^"  # just after the end
    assert render.caret_line("Where\tis  x", 12) == " " * 11 + "^"  # a tab is one column
    assert render.caret_line("\u4f4d\u7f6e is x", 4) == " " * 5 + "^^"  # wide characters


def test_error_text_with_caret_expected_and_suggestion() -> None:
    error = InputError('I did not understand "coverd" here', 18, ("covered", "not"), "Which ...")
    out = plain()
    out.print(render.error_text("Which agents are coverd by UATM 1?", error))
    assert out.export_text().splitlines() == [
        "  Which agents are coverd by UATM 1?",
        '                   ^^^^^^ I did not understand "coverd" here',
        '  expected "covered" or "not"',
        "  did you mean: Which ...",
    ]
    styled = render.error_text("x", error)
    assert any(span.style == "bold red" for span in styled.spans)


def test_error_text_without_a_column() -> None:
    out = plain()
    out.print(render.error_text("UATM 1, hold.", InputError("I do not know who is speaking")))
    assert out.export_text() == "I do not know who is speaking\n"


def test_show_error_with_a_caret_and_other_replies_as_ever() -> None:
    assert ERROR.error is not None
    out = plain()
    render.show_error(out, "Whre is agent 3?", ERROR)
    lines = out.export_text().splitlines()
    assert lines[:2] == ["  Whre is agent 3?", "  ^^^^ " + ERROR.error.message]
    out = plain()
    render.show_error(out, "Which agents are covered by UATM 1?", ANSWER)
    assert out.export_text() == ANSWER.text + "\n"


def test_readback_waiting_is_cyan() -> None:
    waiting = Reply("x", True, "order", "Readback: ... Correct?", extra={"pending": True})
    assert render.reply_text(waiting).style == "cyan"
    done = Reply("x", True, "order", "UATM 1: ...", extra={"pending": False})
    assert render.reply_text(done).style == ""


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


def test_only_render_imports_rich() -> None:
    root = PACKAGE.parent  # assistant/
    modules = sorted(root.rglob("*.py"))
    assert PACKAGE / "render.py" in modules and len(modules) > 30
    importers = [
        p.relative_to(root).as_posix()
        for p in modules
        if any(m.split(".")[0] == "rich" for m in imports_of(p))
    ]
    assert importers == ["interfaces/render.py"]


def test_a_step_of_time_names_each_step_in_bold() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    reply = session.handle("Run to step 3.")
    out = plain()
    render.show_reply(out, reply)
    lines = out.export_text().splitlines()
    assert "Step 3:" in lines and any(
        x.startswith("- Flying: agent 1 at waypoint 5") for x in lines
    )
    styled = render.reply_text(reply)
    bold = [str(styled)[span.start : span.end] for span in styled.spans if span.style == "bold"]
    assert bold and bold[-1] == "Step 3:"
    assert bold == [x for x in reply.text.splitlines() if x.startswith("Step ")]
