"""The render layer: replies on a terminal, with rich. The only module that imports rich.

Nothing a person typed or a reply says is read as rich markup: every piece is
printed as ``Text``, so ``[bold]`` or ``:smile:`` in a sentence stay as typed.
"""

from __future__ import annotations

import os
import sys
from typing import TextIO

from rich.console import Console
from rich.text import Text

from .reply import ERROR, EXPLANATION, Reply
from .transcript import Outcome

__all__ = [
    "Console",
    "colour_off",
    "console",
    "reply_text",
    "show_echo",
    "show_exchange",
    "show_note",
    "show_reply",
]


def colour_off() -> bool:
    """Whether ``NO_COLOR`` asks for no colour (set and not empty, as no-color.org says)."""
    return bool(os.environ.get("NO_COLOR"))


def console(file: TextIO | None = None) -> Console:
    """A console on ``file`` (standard output by default) that honours ``NO_COLOR``.

    Colour and styles are used only on a terminal; long replies are not wrapped
    (``soft_wrap``), so a reply can be copied whole.
    """
    return Console(
        file=sys.stdout if file is None else file,
        highlight=False,
        emoji=False,
        markup=False,
        no_color=colour_off(),
        soft_wrap=True,
    )


def reply_text(reply: Reply) -> Text:
    """A reply as styled text: errors in red, refusals and unable lines in yellow;
    in an explanation the lead line is bold and the numbered steps plain."""
    if reply.kind == ERROR:
        return Text(reply.text, style="bold red")
    if reply.kind == EXPLANATION and reply.ok:
        lead, newline, steps = reply.text.partition("\n")
        text = Text()
        text.append(lead, style="bold")
        if newline:
            text.append("\n" + steps)
        return text
    return Text(reply.text, style="" if reply.ok else "yellow")


def show_reply(out: Console, reply: Reply) -> None:
    """Print one reply."""
    out.print(reply_text(reply))


def show_echo(out: Console, sentence: str) -> None:
    """Print the manager's sentence, as a chat from a pipe shows it: ``> sentence``."""
    out.print(Text("> " + sentence, style="bold cyan"))


def show_note(out: Console, note: str) -> None:
    """Print a remark of the program itself (a greeting, a hint), dimmed."""
    out.print(Text(note, style="dim"))


def show_exchange(out: Console, outcome: Outcome, check: bool, path: object = None) -> None:
    """One replayed exchange: the sentence, the reply, and the diff when checked and different."""
    show_echo(out, outcome.exchange.sentence)
    show_reply(out, outcome.reply)
    if check and not outcome.matches:
        out.print(Text(outcome.diff(None if path is None else str(path)), style="magenta"))
    out.print()
