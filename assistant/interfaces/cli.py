"""The ``uatm`` command: ``chat``, ``ask`` and ``replay``.

Exit status: 0 when every sentence was ok, 1 otherwise (for ``replay --check``:
when a reply differs), 2 for a bad scenario, transcript or usage, 130 when
interrupted.  Whatever the input, the command prints one-line errors, never a
traceback; the scenario's warnings go to standard error, once.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from assistant import __version__
from assistant.core.errors import InputError, ScenarioError
from assistant.core.text import safe

# The stages are imported where a command needs them: ``uatm audit`` and
# ``uatm scenario`` start without the grammar, the encodings and the reasoner.
if TYPE_CHECKING:
    from assistant.dialogue.reply import Reply
    from assistant.dialogue.session import Session
    from assistant.interfaces.transcript import Outcome, Transcript


class UsageError(Exception):
    """Bad command-line usage: exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser that raises ``UsageError`` instead of exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


#: The largest ``--time-limit`` (a day): larger ones overflow the timers below.
MAX_TIME_LIMIT = 86400.0


def time_limit(value: str) -> float:
    """A positive number of seconds."""
    try:
        seconds = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f'"{value}" is not a number of seconds') from None
    if math.isnan(seconds):
        raise argparse.ArgumentTypeError(f'"{value}" is not a number of seconds')
    if seconds > MAX_TIME_LIMIT:  # "inf" too: no "no limit", a sentence must come back
        raise argparse.ArgumentTypeError(
            f'"{value}": the time limit must be a finite number of seconds, '
            f"at most {MAX_TIME_LIMIT:g} (10 by default)"
        )
    if not seconds > 0:
        raise argparse.ArgumentTypeError(f'"{value}": the time limit must be above 0 seconds')
    return seconds


def memory_limit(value: str) -> int:
    """A size in bytes: ``2G``, ``512M``, ``1500000000``."""
    match = re.fullmatch(r"\s*(\d{1,15})\s*([kKmMgG]?)[bB]?\s*", value)
    if not match:
        raise argparse.ArgumentTypeError(f'"{value}" is not a size (try 2G or 512M)')
    size = (
        int(match.group(1))
        * {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30}[match.group(2).lower()]
    )
    if size < 64 << 20:
        raise argparse.ArgumentTypeError(f'"{value}": the memory limit must be at least 64M')
    return size


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``uatm``'s command line."""
    parser = Parser(
        prog="uatm", description="Talk to UAM Air Traffic Management in controlled English."
    )
    parser.add_argument("--version", action="version", version=f"uatm {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="{chat,ask,replay,audit,scenario}"
    )

    def common(p: argparse.ArgumentParser, speaker: bool = True) -> None:
        p.add_argument("--scenario", type=Path, help="a scenario file (default: the paper's)")
        if speaker:
            p.add_argument("--as", dest="speaker", metavar="vpN", help="the vertiport you manage")
        p.add_argument(
            "--time-limit", type=time_limit, default=10.0, help="seconds per sentence's reasoning"
        )
        p.add_argument(
            "--memory-limit",
            type=memory_limit,
            default=2 << 30,
            metavar="SIZE",
            help="most memory the reasoning may hold, e.g. 2G or 512M (2G)",
        )

    chat = sub.add_parser("chat", help="the interactive chat")
    common(chat)
    ask = sub.add_parser("ask", help="say sentences, in order, in one session")
    common(ask)
    ask.add_argument("--json", action="store_true", help="one JSON object per sentence")
    ask.add_argument("sentences", nargs="+", metavar="SENTENCE")
    rep = sub.add_parser("replay", help="replay a transcript")
    rep.add_argument("file", type=Path, metavar="FILE")
    rep.add_argument("--check", action="store_true", help="exit 1 when a reply differs")
    rep.add_argument("--json", action="store_true", help="one JSON object per sentence")
    rep.add_argument(
        "--update",
        action="store_true",
        help="write the replies given now into the transcript, in place",
    )
    common(rep, speaker=False)
    ask.add_argument(
        "--confirm",
        action="store_true",
        help="read orders back and wait for 'correct' (from the terminal, or standard input)",
    )
    for p in (chat, ask, rep):
        p.add_argument(
            "--journal", type=Path, metavar="FILE", help="where the session journal goes"
        )
    chat.add_argument(
        "--resume", type=Path, metavar="JOURNAL", help="go on with a journaled session"
    )
    # Commands that live in their own modules add themselves here.
    from assistant.audit import commands as audit
    from assistant.world import generate

    for module in (audit, generate):
        module.register(sub)
    return parser


def describe(error: BaseException) -> str:
    """An error the command reports, on one line and without Python's spelling
    (nor control characters: ``core.text.safe``)."""
    return safe(_describe(error))


def _describe(error: BaseException) -> str:
    if isinstance(error, InputError):
        return error.one_line()
    if isinstance(error, ScenarioError):
        if error.file and error.line:
            return f"{error.file}:{error.line}: {error.message}"
        return f"{error.file}: {error.message}" if error.file else error.message
    if isinstance(error, OSError) and error.strerror:
        return f"{error.filename}: {error.strerror}" if error.filename else error.strerror
    return " ".join(str(error).split())


def open_session(
    scenario: Path | None,
    speaker: str | int | None,
    time_limit: float = 10.0,
    memory_limit: int = 2 << 30,
) -> Session:
    """Load the scenario (its warnings to standard error, once) and start a session.

    A bad speaker is refused before the scenario is loaded; raises
    ``ScenarioError`` or ``InputError``.
    """
    from assistant.core.resources import default_scenario
    from assistant.dialogue.session import Session
    from assistant.interfaces.transcript import parse_speaker
    from assistant.world.scenario import load_scenario

    vp: int | None = speaker if not isinstance(speaker, str) else None
    if isinstance(speaker, str):
        try:
            vp = parse_speaker(speaker)
        except InputError as error:
            raise InputError(f"--as: {error.message}", suggestion="--as vp3") from None
    loaded = load_scenario(
        scenario or default_scenario(), time_budget=time_limit, memory_limit=memory_limit
    )
    for warning in loaded.warnings:
        print(f"warning: {safe(warning)}", file=sys.stderr)
    return Session(loaded, speaker=vp, time_limit=time_limit, memory_limit=memory_limit)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``uatm`` with ``argv`` (default: the command line); returns the exit status."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("uatm: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _quiet_stdout()
        return 1
    except Exception as exc:  # the last resort: a bug, said on one line
        print(
            f"uatm: internal error ({type(exc).__name__}: {describe(exc)}); please report it",
            file=sys.stderr,
        )
        return 1


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except UsageError as error:
        print(error, file=sys.stderr)
        return 2
    except SystemExit as done:  # --help, --version
        return done.code if isinstance(done.code, int) else 0
    if getattr(args, "run", None) is not None:
        code: int = args.run(args)
        return code
    from assistant.interfaces.repl import run_chat
    from assistant.interfaces.transcript import read_transcript

    try:
        if args.command == "replay":
            transcript = read_transcript(args.file)
            session = open_session(
                args.scenario or transcript.scenario,
                transcript.speaker,
                args.time_limit,
                args.memory_limit,
            )
        else:
            session = open_session(args.scenario, args.speaker, args.time_limit, args.memory_limit)
    except (ScenarioError, InputError, OSError) as error:
        print(f"uatm: {describe(error)}", file=sys.stderr)
        return 2
    from assistant.audit.journal import attach

    try:
        attach(session, args)
    except (InputError, OSError) as error:
        print(f"uatm: {describe(error)}", file=sys.stderr)
        return 2
    if args.command == "chat":
        return run_chat(session)
    if args.command == "replay":
        if args.update:
            return run_update(session, transcript)
        return run_replay(session, transcript, args.check, args.json)
    return run_ask(session, args.sentences, args.json, args.confirm)


def confirmations() -> Iterator[str]:
    """The answers to readbacks, one a line: typed at the terminal (after a
    prompt on standard error), or read from standard input when it is not one."""
    tty = sys.stdin.isatty()
    while True:
        if tty:
            print("(correct/negative)> ", end="", file=sys.stderr, flush=True)
        line = sys.stdin.readline()
        if not line:
            return
        if line.strip():
            yield line.strip()


def run_ask(
    session: Session,
    sentences: Sequence[str],
    as_json: bool,
    confirm: bool = False,
    answers: Iterator[str] | None = None,
) -> int:
    """Say the sentences in order; 0 when every reply was ok, else 1 (130 when a
    run was stopped by Ctrl-C).  With ``confirm`` an order is read back and
    waits for the answer, read from ``answers`` (``confirmations()``); an order
    still waiting when they end is not given.  Without it the command line is
    the confirmation: an order takes effect at once."""
    from assistant.interfaces.render import console, show_echo, show_reply
    from assistant.interfaces.repl import interrupted, not_confirmed, readable, safe_handle

    out = console()
    ok = True

    def show(sentence: str, reply: Reply, echo: bool) -> None:
        if as_json:
            print(json.dumps(reply.to_json()), flush=True)
        else:
            if echo:
                show_echo(out, readable(sentence))
            show_reply(out, reply)

    for sentence in sentences:
        reply = safe_handle(session, sentence, confirm)
        ok = ok and reply.ok
        show(sentence, reply, len(sentences) > 1 or confirm)
        while confirm and session.pending is not None:
            if answers is None:
                answers = confirmations()
            answer = next(answers, None)
            if answer is None:
                note = not_confirmed(session) or ""
                print(f"uatm: {note}", file=sys.stderr)
                return 1
            reply = safe_handle(session, answer, True)
            ok = ok and reply.ok
            show(answer, reply, True)
        if interrupted(reply):
            return 130
    return 0 if ok else 1


def _replayed(session: Session, transcript: Transcript) -> Iterator[Outcome]:
    """The transcript said to the session; an ``@interrupt at step N`` stops the
    next run of time after step N, as Ctrl-C there would."""
    from assistant.interfaces.repl import safe_handle
    from assistant.interfaces.transcript import replay

    def interrupt(step: int) -> None:
        session.stop_after = (step, "interrupt", "interrupted")

    return replay(
        transcript, lambda text: safe_handle(session, text, transcript.confirm), interrupt
    )


def run_replay(session: Session, transcript: Transcript, check: bool, as_json: bool) -> int:
    """Replay a transcript: the dialogue, or with ``check`` only the replies that
    differ (as diffs) and a summary on standard error."""
    from assistant.interfaces.render import console, show_exchange

    out = console()
    differ: list[int] = []
    checked = 0
    for outcome in _replayed(session, transcript):
        checked += outcome.checked
        if not outcome.matches:
            differ.append(outcome.exchange.line)
        if as_json:
            data: dict[str, Any] = outcome.reply.to_json()
            data["line"] = outcome.exchange.line
            data["expected"] = outcome.exchange.expected
            data["matches"] = outcome.matches
            print(json.dumps(data), flush=True)
        elif not check:
            show_exchange(out, outcome, check=False)
        elif not outcome.matches:
            out.print(outcome.diff(transcript.path))
            out.print()
    if not check:
        return 0
    unchecked = len(transcript.exchanges) - checked
    note = f" ({unchecked} sentences without a reply to check)" if unchecked else ""
    if differ:
        lines = ", ".join(f"{transcript.path}:{n}" for n in differ)
        print(f"{len(differ)} of {checked} replies differ: {lines}{note}", file=sys.stderr)
        return 1
    print(f"all {checked} replies match{note}", file=sys.stderr)
    return 0


def run_update(session: Session, transcript: Transcript) -> int:
    """Replay a transcript and write the replies given now into it."""
    from assistant.interfaces.transcript import rewrite

    outcomes = list(_replayed(session, transcript))
    changed = sum(not o.matches or not o.checked for o in outcomes)
    transcript.path.write_text(rewrite(transcript.path, outcomes), encoding="utf-8")
    print(f"{transcript.path}: {changed} of {len(outcomes)} replies written", file=sys.stderr)
    return 0


def _quiet_stdout() -> None:
    """After a broken pipe (``uatm ... | head``): send what is left to /dev/null."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
