"""The interactive chat: prompt_toolkit with history, or plain lines from a pipe.

An error never ends the session; Ctrl-C clears the line, Ctrl-D (or ``quit``) leaves.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .render import console, show_reply
from .session import Session

QUIT = {"quit", "exit", "bye"}


def history_path() -> Path:
    """Where the chat history is kept: ``$XDG_STATE_HOME/uatm-assistant/history``."""
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "uatm-assistant" / "history"


def run_chat(session: Session) -> int:
    """Talk until the input ends; returns the exit status (0)."""
    out = console()
    if not sys.stdin.isatty():
        for line in sys.stdin:
            text = line.strip()
            if not text:
                continue
            if text.lower() in QUIT:
                break
            out.print(f"> {text}", style="bold cyan")
            show_reply(out, session.handle(text))
        return 0

    from prompt_toolkit import PromptSession
    from prompt_toolkit.history import FileHistory

    path = history_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    prompt: PromptSession[str] = PromptSession(history=FileHistory(str(path)))
    who = f"vp{session.speaker}" if session.speaker is not None else "manager"
    out.print("uatm-assistant: type a sentence, 'quit' or Ctrl-D to leave.", style="dim")
    while True:
        try:
            text = prompt.prompt(f"{who}> ").strip()
        except KeyboardInterrupt:
            continue
        except EOFError:
            return 0
        if not text:
            continue
        if text.lower() in QUIT:
            return 0
        show_reply(out, session.handle(text))
        who = f"vp{session.speaker}" if session.speaker is not None else "manager"
