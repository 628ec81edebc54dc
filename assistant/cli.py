"""The ``uatm`` command: ``chat``, ``ask`` and ``replay``.

Exit status: 0 when every sentence was ok, 1 otherwise, 2 for a bad scenario or usage.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import InputError, ScenarioError
from .render import console, show_exchange, show_reply
from .resources import default_scenario
from .scenario import Scenario, load_scenario
from .session import Session
from .transcript import parse_speaker, read_transcript, replay


class UsageError(Exception):
    """Bad command-line usage: exit status 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="uatm", description="Talk to UAM Air Traffic Management in controlled English.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--scenario", type=Path, help="a scenario file (default: the paper's)")
        p.add_argument("--as", dest="speaker", metavar="vpN", help="the vertiport you manage")
        p.add_argument("--time-limit", type=float, default=10.0, help="seconds per reasoning call")

    chat = sub.add_parser("chat", help="the interactive chat")
    common(chat)
    ask = sub.add_parser("ask", help="say sentences, in order, in one session")
    common(ask)
    ask.add_argument("--json", action="store_true", help="one JSON object per sentence")
    ask.add_argument("sentences", nargs="+", metavar="SENTENCE")
    rep = sub.add_parser("replay", help="replay a transcript")
    rep.add_argument("file", type=Path)
    rep.add_argument("--check", action="store_true", help="exit 1 when a reply differs")
    rep.add_argument("--json", action="store_true", help="one JSON object per sentence")
    rep.add_argument("--scenario", type=Path, help="overrides the transcript's @scenario")
    return parser


def open_session(scenario: Path | None, speaker: str | None, time_limit: float = 10.0) -> Session:
    loaded: Scenario = load_scenario(scenario or default_scenario())
    for warning in loaded.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    vp = parse_speaker(speaker) if speaker else None
    return Session(loaded, speaker=vp, time_limit=time_limit)


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        if args.command == "replay":
            return run_replay(args)
        session = open_session(args.scenario, args.speaker, args.time_limit)
    except UsageError as error:
        print(f"uatm: {error}", file=sys.stderr)
        return 2
    except (ScenarioError, InputError, OSError) as error:
        print(f"uatm: {error if not isinstance(error, InputError) else error.one_line()}", file=sys.stderr)
        return 2
    if args.command == "chat":
        from .repl import run_chat

        return run_chat(session)
    return run_ask(session, args.sentences, args.json)


def run_ask(session: Session, sentences: Sequence[str], as_json: bool) -> int:
    out = console()
    ok = True
    for sentence in sentences:
        reply = session.handle(sentence)
        ok = ok and reply.ok
        if as_json:
            print(json.dumps(reply.to_json()), flush=True)
        else:
            show_reply(out, reply)
    return 0 if ok else 1


def run_replay(args: argparse.Namespace) -> int:
    transcript = read_transcript(args.file)
    scenario = args.scenario or transcript.scenario
    session = open_session(scenario, str(transcript.speaker) if transcript.speaker else None)
    out = console()
    failed = 0
    for outcome in replay(transcript, session.handle):
        if args.json:
            data = outcome.reply.to_json()
            data["expected"] = outcome.exchange.expected
            data["matches"] = outcome.matches
            print(json.dumps(data), flush=True)
        else:
            show_exchange(out, outcome, args.check)
        failed += not outcome.matches
    if args.check:
        if failed:
            print(f"{failed} of {len(transcript.exchanges)} replies differ", file=sys.stderr)
            return 1
        print(f"all {len(transcript.exchanges)} replies match", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
