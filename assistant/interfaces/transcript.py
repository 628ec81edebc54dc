"""Transcripts: dialogues that are replayed, and checked against their expected replies.

The format is plain text::

    # A comment.
    @scenario ../encodings/scenarios/paper.lp   (optional; relative to the transcript)
    @as vp3                                       (optional; the speaker)
    @readback                                     (optional; orders wait for "correct")
    > Which agents are covered by UATM 1?
    UATM 1 covers agents 1, 2, 4 and 5.

A line starting with ``>`` is the manager's sentence; the lines after it, up to
the next sentence, blank line or comment, are the assistant's expected reply
(compared with white space folded).  A sentence with no reply lines is replayed
but not checked.  Directives (``@scenario``, ``@as``, ``@readback``) come
before the first sentence.

Without ``@readback`` an order takes effect at once (the transcript is the
confirmation) and its readback is only in the ``--json`` reply; with it, the
dialogue is the one a person types: an order is read back and waits for
``correct`` / ``wilco`` in the next sentence, as in ``uatm chat``.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from assistant.core.errors import InputError
from assistant.core.limits import TRANSCRIPT_LIMIT, read_text_bounded
from assistant.dialogue.reply import Reply


@dataclass(frozen=True)
class Exchange:
    """One sentence of a transcript and the reply it expects.

    ``line`` is the sentence's line in the file; ``reply_lines`` the lines of
    the expected reply, in order (empty when the sentence has no reply).
    """

    line: int
    sentence: str
    expected: str | None
    reply_lines: tuple[int, ...] = ()
    #: ``@interrupt at step N`` before the sentence: its run of time is
    #: interrupted once step N is done, as Ctrl-C would (replayed the same way
    #: every time, which a real Ctrl-C is not).
    interrupt: int | None = None


@dataclass(frozen=True)
class Transcript:
    """A dialogue read from a file."""

    path: Path
    scenario: Path | None
    speaker: int | None
    exchanges: tuple[Exchange, ...]
    #: ``@readback``: orders are read back and wait for a confirmation.
    confirm: bool = False


@dataclass(frozen=True)
class Outcome:
    """A replayed exchange: what was said, what came back, whether it matched."""

    exchange: Exchange
    reply: Reply

    @property
    def checked(self) -> bool:
        """Whether the transcript gives a reply to compare with."""
        return self.exchange.expected is not None

    @property
    def matches(self) -> bool:
        expected = self.exchange.expected
        return expected is None or fold(expected) == fold(self.reply.text)

    def diff(self, path: Path | str | None = None) -> str:
        """A readable diff between the expected and the actual reply.

        The first line names the sentence's place (``FILE:LINE``, or ``line N``
        without a path); then ``-`` lines are the expected reply (each with its
        line in the transcript), ``+`` lines what the assistant replied, and
        ``?`` lines point at the characters that differ.
        """
        where = f"{path}:{self.exchange.line}" if path is not None else f"line {self.exchange.line}"
        head = f"{where}: > {self.exchange.sentence}"
        expected = [fold(line) for line in (self.exchange.expected or "").splitlines()]
        actual = [fold(line) for line in self.reply.text.splitlines()] or [""]
        if self.matches:
            return head + "\n  (the reply matches)"
        numbers = self.exchange.reply_lines
        width = max([len("+ replied: "), *(len(f"- line {n}: ") for n in numbers)])
        out = [head]
        index = 0  # position in ``expected``, to name the transcript line of a - line
        for line in difflib.ndiff(expected, actual):
            tag, text = line[:2], line[2:]
            if tag == "  ":
                index += 1
            elif tag == "- ":
                label = f"- line {numbers[index]}: " if index < len(numbers) else "- expected: "
                out.append(label.ljust(width) + text)
                index += 1
            elif tag == "+ ":
                out.append("+ replied: ".ljust(width) + text)
            elif tag == "? ":
                # ndiff's hint line, shifted under the text of the line above it.
                out.append(("?" + " " * (width - 1) + text).rstrip())
        return "\n".join(out)


def fold(text: str) -> str:
    """Text with runs of white space folded to one space."""
    return " ".join(text.split())


def parse_speaker(value: str) -> int:
    """``vp3``, ``vp 3``, ``vertiport 3`` or ``3`` as a vertiport id."""
    match = re.fullmatch(r"\s*(?:vp|vertiport)?\s*(\d{1,9})\s*", value, re.IGNORECASE)
    if not match or int(match.group(1)) == 0:
        shown = " ".join(value.split()) or "nothing"
        raise InputError(f'"{shown}" is not a vertiport', suggestion="vp3")
    return int(match.group(1))


def read_transcript(path: Path) -> Transcript:
    """Read a transcript file; a malformed one raises ``InputError`` naming the line.

    An unreadable file raises ``OSError``; a file that is not UTF-8 text raises
    ``InputError``.
    """
    try:
        text = read_text_bounded(path, TRANSCRIPT_LIMIT, "transcript")
    except UnicodeDecodeError as error:
        raise InputError(f"{path}: not UTF-8 text (byte {error.start + 1})") from None
    scenario: Path | None = None
    speaker: int | None = None
    confirm = False
    exchanges: list[Exchange] = []
    current: tuple[int, str] | None = None
    reply: list[str] = []
    reply_lines: list[int] = []
    interrupt: int | None = None  # for the next sentence
    interrupted: int | None = None  # of the sentence being read

    def close() -> None:
        nonlocal current, reply, reply_lines
        if current is not None:
            line, sentence = current
            expected = "\n".join(reply) if reply else None
            exchanges.append(Exchange(line, sentence, expected, tuple(reply_lines), interrupted))
        current, reply, reply_lines = None, [], []

    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip()
        if line.startswith(">"):
            close()
            current = (number, line[1:].strip())
            interrupted, interrupt = interrupt, None
        elif line.startswith("@interrupt") and (current is None or not reply):
            close()
            step = re.fullmatch(r"@interrupt\s+at\s+step\s+(\d{1,9})\s*", line)
            if step is None:
                raise InputError(
                    f"{path}:{number}: @interrupt needs the step it comes after",
                    suggestion="@interrupt at step 4",
                )
            interrupt = int(step.group(1))
        elif not line.strip() or line.lstrip().startswith("#"):
            if current is not None and reply:
                close()
        elif line.startswith("@") and current is None:
            key, _, value = line[1:].partition(" ")
            value = value.strip()
            if exchanges:
                raise InputError(
                    f"{path}:{number}: @{key} after the first sentence; "
                    "directives come before the dialogue",
                )
            if key == "scenario":
                if not value:
                    raise InputError(
                        f"{path}:{number}: @scenario needs a file",
                        suggestion="@scenario ../encodings/scenarios/paper.lp",
                    )
                scenario = (path.parent / value).resolve()
            elif key == "as":
                try:
                    speaker = parse_speaker(value)
                except InputError as error:
                    raise InputError(
                        f"{path}:{number}: @as: {error.message}", suggestion="@as vp3"
                    ) from None
            elif key == "readback":
                if value:
                    raise InputError(
                        f"{path}:{number}: @readback takes nothing after it",
                        suggestion="@readback",
                    )
                confirm = True
            else:
                raise InputError(
                    f"{path}:{number}: unknown directive @{key}",
                    suggestion="@scenario FILE, @as vp3, @readback or @interrupt at step N",
                )
        elif current is not None:
            reply.append(line.strip())
            reply_lines.append(number)
        else:
            raise InputError(
                f"{path}:{number}: a reply with no sentence before it",
                suggestion="start the sentence with '> '",
            )
    close()
    if interrupt is not None:
        raise InputError(f"{path}: @interrupt at the end, with no sentence after it")
    return Transcript(path, scenario, speaker, tuple(exchanges), confirm)


def rewrite(path: Path, outcomes: Iterable[Outcome]) -> str:
    """The transcript's text with every expected reply replaced by the reply
    given now (inserted after its sentence where there was none): what
    ``uatm replay --update`` writes. Comments, directives and spacing stay."""
    lines = read_text_bounded(path, TRANSCRIPT_LIMIT, "transcript").splitlines()
    new: dict[int, list[str]] = {}  # first line of a reply (or the sentence's line) -> lines
    drop: set[int] = set()
    after: dict[int, list[str]] = {}
    for outcome in outcomes:
        said = outcome.reply.text.splitlines() or [""]
        numbers = outcome.exchange.reply_lines
        if numbers:
            new[numbers[0]] = said
            drop.update(numbers[1:])
        else:
            after[outcome.exchange.line] = said
    out: list[str] = []
    for number, line in enumerate(lines, start=1):
        if number in drop:
            continue
        if number in new:
            out.extend(new[number])
            continue
        out.append(line)
        out.extend(after.get(number, []))
    return "\n".join(out) + "\n"


def replay(
    transcript: Transcript,
    handle: Callable[[str], Reply],
    interrupt: Callable[[int], None] | None = None,
) -> Iterator[Outcome]:
    """Say each sentence in order and yield what came back; ``interrupt`` is
    told the step of an ``@interrupt`` before its sentence is said."""
    for exchange in transcript.exchanges:
        if exchange.interrupt is not None and interrupt is not None:
            interrupt(exchange.interrupt)
        yield Outcome(exchange, handle(exchange.sentence))
