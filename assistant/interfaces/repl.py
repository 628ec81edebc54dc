"""The interactive chat: prompt_toolkit with history, or plain lines from a pipe.

An error never ends the session; Ctrl-C clears the line (or stops the
reasoning under way), Ctrl-D (or ``quit``) leaves.  The history is kept per
user at ``$XDG_STATE_HOME/uatm-assistant/history``.

At the prompt and from a pipe alike, an order is first read back with its
addressee's callsign (``session.handle(text, confirm=True)``) and takes effect
only on ``correct`` / ``affirm`` / ``yes`` / ``wilco``; ``negative`` /
``cancel`` drops it, ``say again`` repeats the readback, and any other sentence
drops it too, saying so (``Order not given: ...``), before it is handled; the
prompt says so while it waits.  Tab
completes the next word from the grammar and the scenario's own names (listed
below the line, as readline does), and the words that must come next are shown
in grey (Right arrow takes them).  An error is shown with a caret under the
first word not understood.  Colours are off with ``NO_COLOR`` or when the
output is not a terminal.

From a pipe, each line is a sentence, echoed before its reply, and errors are
one line, as in transcripts; a readback still waiting when the input ends is
not given, and the chat says so.  A run of time stopped by Ctrl-C says where it
stopped; from a pipe, the chat then ends (status 130).

``run_chat(session, input=..., output=...)`` takes prompt_toolkit's ``Input``
and ``Output`` (a pipe input and a ``DummyOutput`` in tests); without them it
uses the terminal, or reads plain lines when standard input is not a terminal.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from clingo import SymbolType

from assistant.core.errors import InputError
from assistant.dialogue.reply import Reply, error_reply
from assistant.dialogue.session import Session
from assistant.interfaces.render import (
    Console,
    colour_off,
    console,
    show_echo,
    show_error,
    show_note,
    show_reply,
)
from assistant.language.parse import Names

if TYPE_CHECKING:
    from prompt_toolkit.history import History
    from prompt_toolkit.input import Input
    from prompt_toolkit.output import ColorDepth, Output

    from assistant.language.complete import SentenceCompleter

QUIT = {"quit", "exit", "bye"}
GREETING = "uatm-assistant: type a sentence, 'quit' or Ctrl-D to leave."


def history_path() -> Path:
    """Where the chat history is kept: ``$XDG_STATE_HOME/uatm-assistant/history``."""
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "uatm-assistant" / "history"


def is_quit(text: str) -> bool:
    """``quit``, ``exit`` or ``bye``, in any case, with or without a full stop."""
    return text.strip().rstrip(".!").strip().lower() in QUIT


def readable(text: str) -> str:
    """Text with the bytes that were not UTF-8 (kept by Python as lone surrogates,
    from a pipe or the command line) shown as U+FFFD, so they print anywhere."""
    try:
        return text.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    except UnicodeEncodeError:  # a surrogate that stands for no byte
        return text.encode("utf-8", "replace").decode("utf-8")


def safe_handle(session: Session, text: str, confirm: bool = False) -> Reply:
    """``session.handle``, but an unexpected failure becomes a one-line error reply.

    The session's own errors are replies already; this catches the assistant's
    bugs, so that one bad sentence never ends a chat or prints a traceback.
    With ``confirm``, an order is read back and waits for ``correct``.
    """
    text = readable(text)
    try:
        return session.handle(text, confirm=True) if confirm else session.handle(text)
    except Exception as exc:  # a bug must not end the chat
        message = f"internal error ({type(exc).__name__}: {' '.join(str(exc).split())})"
        return error_reply(text, InputError(message + "; please report it"))


def prompt_of(session: Session) -> str:
    """The prompt: who is speaking (``vp3> ``), or ``manager> `` before they said;
    ``vp3 (correct/negative)> `` while a readback waits."""
    who = f"vp{session.speaker}" if session.speaker is not None else "manager"
    if getattr(session, "pending", None) is not None:
        return f"{who} (correct/negative)> "
    return f"{who}> "


def names_of(session: Session) -> Names:
    """The scenario's agents, vertiports, UATMs and steps, for completion."""
    scenario = session.scenario
    steps: set[int] = set()
    for atom in scenario.atoms_of("step", 1):
        argument = atom.arguments[0]
        if argument.type == SymbolType.Number:
            steps.add(argument.number)
    return Names.of(scenario.agents, scenario.vertiports, scenario.uatms, steps)


def completer_of(session: Session) -> SentenceCompleter:
    """Tab completion with the names of the session's scenario."""
    from assistant.language.complete import SentenceCompleter  # prompt_toolkit only for the prompt

    names = names_of(session)
    return SentenceCompleter(names.agents, names.vertiports, names.uatms, names.steps)


def colour_depth(output: Output | None) -> ColorDepth | None:
    """No colour at the prompt with ``NO_COLOR``, or when standard output is not
    a terminal (and no output was given); otherwise prompt_toolkit's choice."""
    from prompt_toolkit.output import ColorDepth

    if colour_off() or (output is None and not sys.stdout.isatty()):
        return ColorDepth.DEPTH_1_BIT
    return None


def run_chat(
    session: Session,
    input: Input | None = None,
    output: Output | None = None,
    out: Console | None = None,
) -> int:
    """Talk until the input ends; returns the exit status (0, or 130 when interrupted
    while reading a pipe).  Replies are printed on ``out`` (standard output)."""
    out = out or console()
    if input is None and output is None and not sys.stdin.isatty():
        reconfigure = getattr(sys.stdin, "reconfigure", None)
        if reconfigure is not None:  # bytes that are not text must not end the chat
            reconfigure(errors="surrogateescape")
        return _run_lines(session, sys.stdin, out)
    return _run_prompt(session, input, output, out)


def interrupted(reply: Reply) -> bool:
    """Whether the reply is that of a run of time stopped by Ctrl-C."""
    stopped = reply.extra.get("stopped")
    return isinstance(stopped, dict) and stopped.get("by") == "interrupt"


def not_confirmed(session: Session) -> str | None:
    """What to say when the input ends while a readback waits: the order is not given."""
    if session.pending is None:
        return None
    return f"Order not given: {session.pending[0].text!r} was read back and never confirmed."


def _run_lines(session: Session, lines: Iterable[str], out: Console) -> int:
    """The chat from a pipe: each non-empty line is a sentence, echoed before its
    reply; orders are read back and wait for the next line, as at the prompt."""
    try:
        for line in lines:
            text = line.strip()
            if not text:
                continue
            if is_quit(text):
                break
            show_echo(out, readable(text))
            reply = safe_handle(session, text, confirm=True)
            show_reply(out, reply)
            if interrupted(reply):
                return 130
    except KeyboardInterrupt:
        return 130
    note = not_confirmed(session)
    if note is not None:
        show_note(out, note)
    return 0


def _history() -> History:
    """The history file, or a history in memory when the file cannot be made.
    Blank lines are not kept."""
    from prompt_toolkit.history import FileHistory, InMemoryHistory

    class Sentences(FileHistory):
        def append_string(self, string: str) -> None:
            if string.strip():
                super().append_string(string)

    path = history_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch(exist_ok=True)
    except OSError as error:
        print(f"uatm: no history ({path}: {error.strerror})", file=sys.stderr)
        return InMemoryHistory()
    return Sentences(str(path))


def _run_prompt(session: Session, input: Input | None, output: Output | None, out: Console) -> int:
    from prompt_toolkit import PromptSession
    from prompt_toolkit.application import create_app_session
    from prompt_toolkit.shortcuts import CompleteStyle

    from assistant.language.complete import NextWordsSuggest

    with create_app_session(input=input, output=output):
        completer = completer_of(session)
        prompt: PromptSession[str] = PromptSession(
            history=_history(),
            completer=completer,
            auto_suggest=NextWordsSuggest.like(completer),
            complete_style=CompleteStyle.READLINE_LIKE,
            complete_while_typing=False,
            color_depth=colour_depth(output),
        )
        show_note(out, GREETING)
        while True:
            try:
                text = prompt.prompt(prompt_of(session)).strip()
            except KeyboardInterrupt:  # Ctrl-C: the line is dropped, ask again
                continue
            except EOFError:  # Ctrl-D on an empty line
                note = not_confirmed(session)
                if note is not None:
                    show_note(out, note)
                return 0
            if not text:
                continue
            if is_quit(text):
                note = not_confirmed(session)
                if note is not None:
                    show_note(out, note)
                return 0
            try:
                reply = safe_handle(session, text, confirm=True)
            except KeyboardInterrupt:
                show_note(out, "(interrupted)")
                continue
            show_error(out, readable(text), reply)
