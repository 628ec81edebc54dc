"""The render layer: replies on a terminal, with rich. The only module that imports rich.

Nothing a person typed or a reply says is read as rich markup: every piece is
printed as ``Text``, so ``[bold]`` or ``:smile:`` in a sentence stay as typed.
Nor does it reach the terminal as control characters: ESC, NUL, the other C0
and C1 controls and the bidirectional overrides are printed escaped, as ``\x1b``
or ``\u202e`` (``safe``), so a sentence cannot move the cursor, clear or
recolour the screen, or reorder what is shown.

In the interactive chat an error is shown as the sentence with a caret under the
first word not understood, then what was expected and a sentence to try
(``error_text``); a readback waiting for ``correct`` is shown in cyan.  Piped
chats, ``ask`` and ``replay`` keep the one-line error, as transcripts hold it.
"""

from __future__ import annotations

import os
import sys
from typing import TextIO

from rich.cells import cell_len
from rich.console import Console
from rich.text import Text

from assistant.core.errors import InputError
from assistant.core.text import safe
from assistant.dialogue.reply import ERROR, EXPLANATION, STEP, Reply
from assistant.interfaces.transcript import Outcome

__all__ = [
    "Console",
    "safe",
    "colour_off",
    "caret_line",
    "console",
    "error_text",
    "reply_text",
    "show_echo",
    "show_error",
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
        return Text(safe(reply.text), style="bold red")
    if reply.extra.get("pending"):
        return Text(safe(reply.text), style="cyan")
    if reply.kind == EXPLANATION and reply.ok:
        lead, newline, steps = safe(reply.text).partition("\n")
        text = Text()
        text.append(lead, style="bold")
        if newline:
            text.append("\n" + steps)
        return text
    if reply.kind == STEP and reply.ok:
        text = Text()
        for i, line in enumerate(safe(reply.text).splitlines()):
            text.append(
                ("\n" if i else "") + line, style="bold" if line.startswith("Step ") else ""
            )
        return text
    return Text(safe(reply.text), style="" if reply.ok else "yellow")


def show_reply(out: Console, reply: Reply) -> None:
    """Print one reply."""
    out.print(reply_text(reply))


def _shown(sentence: str) -> str:
    """The sentence on one line, each character that does not print as one space."""
    return "".join(c if c.isprintable() else " " for c in sentence)


def caret_line(sentence: str, column: int) -> str:
    """Spaces and carets: the carets under the word at ``column`` (1-based) of
    ``sentence``, or one caret just after its end; wide characters count double."""
    shown = _shown(sentence)
    start = min(max(column - 1, 0), len(shown))
    end = start
    while end < len(shown) and not shown[end].isspace():
        end += 1
    carets = max(1, cell_len(shown[start:end]))
    return " " * cell_len(shown[:start]) + "^" * carets


def _listed(words: tuple[str, ...]) -> str:
    quoted = [f'"{w}"' for w in words]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def error_text(sentence: str, error: InputError) -> Text:
    """An error as the interactive chat shows it: the sentence, a caret under the
    word not understood with the message beside it, the words expected there, and
    a sentence to try.  Without a column: the message, then the suggestion."""
    text = Text()
    indent = "  "
    if error.column and sentence.strip():
        text.append(indent + _shown(sentence) + "\n")
        text.append(indent + caret_line(sentence, error.column), style="bold red")
        text.append(" " + safe(error.message), style="bold red")
    else:
        text.append(safe(error.message), style="bold red")
    if error.expected:
        text.append("\n" + indent + "expected " + safe(_listed(error.expected)), style="yellow")
    if error.suggestion:
        text.append("\n" + indent + "did you mean: ")
        text.append(safe(error.suggestion), style="bold")
    return text


def show_error(out: Console, sentence: str, reply: Reply) -> None:
    """Print an error reply with a caret under ``sentence`` (other replies as ever)."""
    if reply.kind == ERROR and reply.error is not None:
        note = reply.extra.get("not_given")
        if note:  # the order read back before it, not given
            out.print(Text(str(note), style="yellow"))
        out.print(error_text(sentence, reply.error))
    else:
        show_reply(out, reply)


def show_echo(out: Console, sentence: str) -> None:
    """Print the manager's sentence, as a chat from a pipe shows it: ``> sentence``."""
    out.print(Text("> " + safe(sentence), style="bold cyan"))


def show_note(out: Console, note: str) -> None:
    """Print a remark of the program itself (a greeting, a hint), dimmed."""
    out.print(Text(safe(note), style="dim"))


def show_exchange(out: Console, outcome: Outcome, check: bool, path: object = None) -> None:
    """One replayed exchange: the sentence, the reply, and the diff when checked and different."""
    show_echo(out, outcome.exchange.sentence)
    show_reply(out, outcome.reply)
    if check and not outcome.matches:
        out.print(Text(safe(outcome.diff(None if path is None else str(path))), style="magenta"))
    out.print()
