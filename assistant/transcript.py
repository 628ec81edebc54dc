"""Transcripts: dialogues that are replayed, and checked against their expected replies.

The format is plain text::

    # A comment.
    @scenario ../encodings/scenarios/paper.lp   (optional; relative to the transcript)
    @as vp3                                       (optional; the speaker)
    > Which agents are covered by UATM 1?
    UATM 1 covers agents 1, 2, 4 and 5.

A line starting with ``>`` is the manager's sentence; the lines after it, up to
the next sentence, blank line or comment, are the assistant's expected reply
(compared with white space folded).  A sentence with no reply lines is replayed
but not checked.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError
from .reply import Reply


@dataclass(frozen=True)
class Exchange:
    """One sentence of a transcript and the reply it expects."""

    line: int
    sentence: str
    expected: str | None


@dataclass(frozen=True)
class Transcript:
    """A dialogue read from a file."""

    path: Path
    scenario: Path | None
    speaker: int | None
    exchanges: tuple[Exchange, ...]


@dataclass(frozen=True)
class Outcome:
    """A replayed exchange: what was said, what came back, whether it matched."""

    exchange: Exchange
    reply: Reply

    @property
    def matches(self) -> bool:
        expected = self.exchange.expected
        return expected is None or fold(expected) == fold(self.reply.text)

    def diff(self) -> str:
        """A readable diff between the expected and the actual reply."""
        expected = (self.exchange.expected or "").splitlines()
        actual = self.reply.text.splitlines()
        lines = difflib.unified_diff(
            expected, actual, "expected", "actual", lineterm="", n=0
        )
        return f"line {self.exchange.line}: > {self.exchange.sentence}\n" + "\n".join(lines)


def fold(text: str) -> str:
    """Text with runs of white space folded to one space."""
    return " ".join(text.split())


def parse_speaker(value: str) -> int:
    """``vp3``, ``vp 3``, ``vertiport 3`` or ``3`` as a vertiport id."""
    match = re.fullmatch(r"\s*(?:vp|vertiport)?\s*(\d{1,9})\s*", value, re.IGNORECASE)
    if not match:
        raise InputError(f"not a vertiport: {value!r}", suggestion="vp3")
    return int(match.group(1))


def read_transcript(path: Path) -> Transcript:
    """Read a transcript file; a malformed one raises ``InputError`` naming the line."""
    scenario: Path | None = None
    speaker: int | None = None
    exchanges: list[Exchange] = []
    current: tuple[int, str] | None = None
    reply: list[str] = []

    def close() -> None:
        nonlocal current, reply
        if current is not None:
            line, sentence = current
            exchanges.append(Exchange(line, sentence, "\n".join(reply) if reply else None))
        current, reply = None, []

    for number, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = raw.rstrip()
        if line.startswith(">"):
            close()
            current = (number, line[1:].strip())
        elif not line.strip() or line.lstrip().startswith("#"):
            if current is not None and reply:
                close()
        elif line.startswith("@") and current is None:
            key, _, value = line[1:].partition(" ")
            if key == "scenario":
                scenario = (path.parent / value.strip()).resolve()
            elif key == "as":
                speaker = parse_speaker(value)
            else:
                raise InputError(f"{path}:{number}: unknown directive @{key}", suggestion="@as vp3")
        elif current is not None:
            reply.append(line.strip())
        else:
            raise InputError(
                f"{path}:{number}: a reply with no sentence before it",
                suggestion="start the sentence with '> '",
            )
    close()
    return Transcript(path, scenario, speaker, tuple(exchanges))


def replay(transcript: Transcript, handle: Callable[[str], Reply]) -> Iterator[Outcome]:
    """Say each sentence in order and yield what came back."""
    for exchange in transcript.exchanges:
        yield Outcome(exchange, handle(exchange.sentence))
