"""The render layer: replies on a terminal, with rich. The only module that imports rich."""

from __future__ import annotations

import os
import sys

from rich.console import Console
from rich.text import Text

from .reply import ERROR, Reply
from .transcript import Outcome


def console(file: object = None) -> Console:
    """A console that honours ``NO_COLOR`` and plain output when not a terminal."""
    out = sys.stdout if file is None else file
    return Console(
        file=out,  # type: ignore[arg-type]
        highlight=False,
        no_color=bool(os.environ.get("NO_COLOR")),
        soft_wrap=True,
    )


def reply_text(reply: Reply) -> Text:
    """A reply as styled text: errors in red, refusals and unable lines in yellow."""
    if reply.kind == ERROR:
        return Text(reply.text, style="bold red")
    style = "" if reply.ok else "yellow"
    return Text(reply.text, style=style)


def show_reply(out: Console, reply: Reply) -> None:
    out.print(reply_text(reply))


def show_exchange(out: Console, outcome: Outcome, check: bool) -> None:
    """One replayed exchange: the sentence, the reply, and a mark when checked."""
    out.print(Text("> " + outcome.exchange.sentence, style="bold cyan"))
    show_reply(out, outcome.reply)
    if check and not outcome.matches:
        out.print(Text(outcome.diff(), style="magenta"))
    out.print()
