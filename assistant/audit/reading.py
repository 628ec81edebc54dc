"""Reading and checking a journal (``uatm audit``): ``read_journal``, ``verify``.

A journal is read line by line against its format (``assistant.audit.chain``):
each line's own hash, its ``prev`` and ``seq``, the keyed hash when the key is
at hand, and the seal; the first line that breaks one of them is named, with
what is wrong (``Problem``), and a file that is no journal at all is refused
(``JournalError``, exit status 2).  Nothing here needs the session's stages, so
that ``uatm audit verify`` starts without loading the grammar, the encodings and
the reasoner.
"""

from __future__ import annotations

import errno
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from assistant.audit.chain import (
    _MAC_TAIL,
    _MAC_TAIL_LENGTH,
    _SHA_TAIL,
    _SHA_TAIL_LENGTH,
    FORMAT,
    HEADER,
    MAC,
    RESUME,
    SEAL,
    TURN,
    VERSION,
    key_id,
    key_path,
    line_mac,
    line_sha256,
    load_key,
)
from assistant.core.limits import JOURNAL_LIMIT, read_bounded


class JournalError(Exception):
    """A file that cannot be read as a journal at all (exit status 2)."""

    def __init__(self, message: str, line: int = 0) -> None:
        super().__init__(message)
        self.message = message
        self.line = line


@dataclass(frozen=True)
class Problem:
    """Something wrong with one line: ``broken`` (not a JSON object), ``incomplete``
    (cut short), ``changed``, ``removed`` (lines missing before it), ``reordered``."""

    line: int
    kind: str
    message: str

    @property
    def syntax(self) -> bool:
        """Whether the line cannot be read at all (as opposed to a broken chain)."""
        return self.kind in ("broken", "incomplete")

    def to_json(self) -> dict[str, Any]:
        return {"line": self.line, "kind": self.kind, "message": self.message}


@dataclass
class Line:
    """One line of a journal file: its number (from 1), bytes, and record if readable."""

    number: int
    raw: bytes
    record: dict[str, Any] | None
    complete: bool = True


@dataclass
class JournalFile:
    """A journal read and checked."""

    path: Path
    lines: list[Line]
    problems: list[Problem] = field(default_factory=list)
    #: The seal, the last line of the file (not among ``lines``), if there is one.
    seal: Line | None = None
    #: The checks made, as ``verify`` lists them ("keyed chain (HMAC-SHA256, key ...)").
    checked: list[str] = field(default_factory=list)
    #: What could not be checked, and why ("the key ... is not available here").
    unchecked: list[str] = field(default_factory=list)
    #: Whether the journal cannot be trusted even when no line is marked: it
    #: has no keyed chain or no seal (an older uatm, or a forger who took them out).
    unverifiable: bool = False

    @property
    def header(self) -> dict[str, Any]:
        record = self.lines[0].record
        assert record is not None
        return record

    @property
    def intact(self) -> bool:
        return not self.problems

    def marked(self, number: int) -> list[Problem]:
        """The problems of line ``number``."""
        return [p for p in self.problems if p.line == number]

    def turns(self) -> list[Line]:
        """The readable turn lines, in file order."""
        return [ln for ln in self.lines if ln.record is not None and ln.record.get("type") == TURN]


def read_journal(path: Path, key: bytes | None | bool = True) -> JournalFile:
    """Read and check a journal; raise ``JournalError`` when it is not one at all
    (missing, empty, no header, an unknown version, larger than ``JOURNAL_LIMIT``,
    not a regular file).  Lines that cannot be read, breaks in the chain, keyed
    hashes that do not match and a missing or older seal are ``problems``, in
    line order.  ``key``: the journal key (``True``: the user's, ``load_key``)."""
    try:
        data = read_bounded(path, JOURNAL_LIMIT, "journal")
    except FileNotFoundError:
        raise JournalError(f"{path}: no such journal") from None
    except OSError as error:
        if error.errno == errno.EISDIR:
            raise JournalError(f"{path}: is a folder, not a journal") from None
        raise JournalError(f"{path}: cannot be read ({error.strerror or error})") from None
    if not data:
        raise JournalError(f"{path}: the file is empty, not a journal")
    chunks = data.split(b"\n")
    ends_complete = chunks[-1] == b""
    if ends_complete:
        chunks.pop()
    lines: list[Line] = []
    problems: list[Problem] = []
    for i, raw in enumerate(chunks, start=1):
        complete = ends_complete or i < len(chunks)
        record, why = _parse_line(raw)
        if record is None:
            if not complete:
                problems.append(
                    Problem(i, "incomplete", f"line {i} is incomplete (its write was cut short)")
                )
            else:
                problems.append(Problem(i, "broken", f"line {i} is not a JSON object: {why}"))
        elif not complete and record.get("type") != SEAL:  # no line break: cut short
            problems.append(
                Problem(i, "incomplete", f"line {i} is incomplete (its write was cut short)")
            )
        lines.append(Line(i, raw, record, complete))
    first = lines[0].record
    if first is None:
        raise JournalError(f"{path}:1: not a journal: {problems[0].message}", 1)
    if first.get("type") != HEADER or first.get("format") != FORMAT:
        if first.get("type") in (TURN, RESUME, SEAL) and "seq" in first:
            raise JournalError(
                f"{path}:1: the header is missing: line 1 is entry {first.get('seq')} "
                "(the first line was removed or moved)",
                1,
            )
        raise JournalError(f"{path}:1: not a uatm journal (no {FORMAT} header)", 1)
    version = first.get("version")
    if version != VERSION:
        raise JournalError(
            f"{path}:1: journal version {version!r} is unknown (this uatm reads version {VERSION})",
            1,
        )
    problems.extend(_chain_problems(lines))
    jf = JournalFile(path, lines, problems)
    jf.checked.append("plain chain (SHA-256)")
    seal = lines[-1] if len(lines) > 1 and _is_seal(lines[-1]) else None
    if seal is not None:
        jf.seal = seal
        jf.lines = lines[:-1]
    _keyed_problems(jf, lines, load_key() if key is True else (key or None))
    _seal_problems(jf)
    problems.sort(key=lambda p: (p.line, p.syntax is False))
    return jf


def _is_seal(line: Line) -> bool:
    return line.record is not None and line.record.get("type") == SEAL


def _keyed_problems(jf: JournalFile, lines: list[Line], key: bytes | None) -> None:
    """Check every line's ``mac`` when the journal was written with ``key``."""
    info = jf.header.get("key")
    if "key" not in jf.header or not isinstance(info, dict):
        jf.unverifiable = True
        why = "written without a key" if "key" in jf.header else "written by an older uatm"
        jf.unchecked.append(
            f"keyed chain: the journal has none ({why}), so an edit with the hashes "
            "recomputed cannot be told"
        )
        return
    wanted = info.get("id")
    if key is None or key_id(key) != wanted:
        where = "is not available here" if key is None else "is not this user's key"
        jf.unchecked.append(f"keyed chain: the key {wanted} {where} ({key_path()})")
        return
    jf.checked.append(f"keyed chain ({MAC}, key {wanted})")
    for line in lines:
        if line.record is None:
            continue
        n = line.number
        found = _MAC_TAIL.search(line.raw)
        if found is None:
            message = f"line {n} was changed: it has no keyed hash (it was written without the key)"
        elif line_mac(key, line.raw[:-_MAC_TAIL_LENGTH] + b"}") != found.group(1).decode():
            message = f"line {n} was changed: its keyed hash does not match (key {wanted})"
        else:
            continue
        if not jf.marked(n):
            jf.problems.append(Problem(n, "changed", message))


def _seal_problems(jf: JournalFile) -> None:
    """The seal must be the last line and count the lines before it."""
    for line in jf.lines[1:]:
        if (
            line.record is not None
            and line.record.get("type") == SEAL
            and not jf.marked(line.number)
        ):
            jf.problems.append(
                Problem(
                    line.number,
                    "changed",
                    f"line {line.number} is a seal older than the last line "
                    "(lines were added after it, or moved)",
                )
            )
    if not jf.header.get("sealed"):
        jf.unverifiable = True
        jf.unchecked.append(
            "seal: the journal has none (written by an older uatm), so removed last lines "
            "cannot be told"
        )
        return
    last = jf.lines[-1]
    n = last.number
    if jf.seal is None:
        if last.complete and last.record is not None:  # (one cut short is named so)
            jf.problems.append(
                Problem(
                    n,
                    "truncated",
                    f"truncated after line {n}: the journal's seal is missing "
                    "(its last lines were removed)",
                )
            )
        return
    record = jf.seal.record
    assert record is not None
    count = record.get("lines")
    if count != len(jf.lines) or record.get("seq") != len(jf.lines):
        jf.problems.append(
            Problem(
                jf.seal.number,
                "truncated",
                f"truncated after line {n}: the seal counts {count!r} lines before it, "
                f"the journal has {len(jf.lines)}",
            )
        )
        return
    jf.checked.append(f"seal ({count} lines)")


def _parse_line(raw: bytes) -> tuple[dict[str, Any] | None, str]:
    if not raw.strip():
        return None, "the line is empty"
    try:
        value = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as error:
        return None, f"byte {error.start + 1} is not UTF-8"
    except json.JSONDecodeError as error:
        return None, f"{error.msg} at character {error.pos + 1}"
    if not isinstance(value, dict):
        return None, f"a JSON {type(value).__name__}, not an object"
    return value, ""


def _self_hash_ok(raw: bytes) -> bool:
    if _MAC_TAIL.search(raw) is not None:
        raw = raw[:-_MAC_TAIL_LENGTH] + b"}"
    match = _SHA_TAIL.search(raw)
    if match is None:
        return False
    body = raw[:-_SHA_TAIL_LENGTH] + b"}"
    return line_sha256(body) == match.group(1).decode("ascii")


def _chain_problems(lines: list[Line]) -> list[Problem]:
    """The first break of each kind along the chain, line by line."""
    out: list[Problem] = []
    flagged: set[int] = set()
    seqs = [ln.record.get("seq") if ln.record is not None else None for ln in lines]
    expected = 0
    previous: Line | None = None
    previous_suspect = False  # the previous line's own bytes are known to be wrong

    def flag(number: int, kind: str, message: str) -> None:
        if number not in flagged:
            flagged.add(number)
            out.append(Problem(number, kind, message))

    for index, line in enumerate(lines):
        record = line.record
        if record is None:
            expected += 1
            previous, previous_suspect = line, True
            continue
        n = line.number
        seq = record.get("seq")
        own = _self_hash_ok(line.raw)
        if not own:
            flag(n, "changed", f"line {n} was changed: it no longer matches its own hash")
        elif not isinstance(seq, int) or isinstance(seq, bool):
            flag(n, "changed", f"line {n} was changed: it has no entry number")
        elif seq > expected:
            later = expected in seqs[index + 1 :]
            if later:
                flag(
                    n,
                    "reordered",
                    f"line {n} is out of order: it holds entry {seq}, entry {expected} comes later",
                )
            else:
                missing = (
                    f"entry {expected}" if seq == expected + 1 else f"entries {expected}-{seq - 1}"
                )
                flag(n, "removed", f"a line was removed before line {n} ({missing} missing)")
        elif seq < expected:
            flag(
                n,
                "reordered",
                f"line {n} is out of order: it holds entry {seq}, which belongs before line {n}",
            )
        elif previous is None:
            if record.get("prev") is not None:
                flag(n, "changed", f"line {n} was changed: the header has a previous hash")
        elif record.get("prev") != line_sha256(previous.raw) and not previous_suspect:
            flag(
                previous.number,
                "changed",
                f"line {previous.number} was changed: line {n} holds a different hash of it",
            )
        if isinstance(seq, int) and not isinstance(seq, bool):
            expected = seq + 1
        else:
            expected += 1
        previous, previous_suspect = line, not own
    return out


@dataclass(frozen=True)
class Verdict:
    """What ``uatm audit verify`` says: the exit status and one line."""

    code: int
    message: str


def verify(path: Path) -> Verdict:
    """Check a journal: 0 and a summary, 1 naming the first line changed,
    removed or reordered, or the line after which it was truncated (or when it
    has no keyed chain or no seal to check), 2 for a file that cannot be read as
    a journal.  Each message says which checks were made (``checks``)."""
    try:
        jf = read_journal(path)
    except JournalError as error:
        return Verdict(2, error.message)
    syntax = [p for p in jf.problems if p.syntax]
    if syntax:
        return Verdict(2, f"{path}:{syntax[0].line}: {syntax[0].message}; {checks(jf)}")
    if jf.problems:
        first = jf.problems[0]
        more = len(jf.problems) - 1
        also = f" ({more} more line{'s' if more > 1 else ''} marked)" if more else ""
        what = "chain broken: " if first.kind != "truncated" else ""
        return Verdict(1, f"{path}:{first.line}: {what}{first.message}{also}; {checks(jf)}")
    if jf.unverifiable:
        return Verdict(1, f"{path}: cannot be verified: {summary(jf)}; {checks(jf)}")
    return Verdict(0, f"{path}: {summary(jf)}; {checks(jf)}")


def checks(jf: JournalFile) -> str:
    """Which checks were made, and which could not be: ``checked: ...; not checked: ...``."""
    out = "checked: " + ", ".join(jf.checked)
    if jf.unchecked:
        out += "; not checked: " + "; ".join(jf.unchecked)
    return out


def summary(jf: JournalFile) -> str:
    """One line about an intact journal."""
    h = jf.header
    turns = jf.turns()
    orders = sum(1 for t in turns if t.record is not None and t.record.get("decision"))
    resumed = sum(1 for ln in jf.lines if ln.record is not None and ln.record.get("type") == RESUME)
    speaker = h.get("speaker")
    who = f", speaker vp{speaker}" if speaker is not None else ""
    again = f", resumed {resumed} time{'s' if resumed > 1 else ''}" if resumed else ""
    return (
        f"chain intact: {len(jf.lines)} lines, {len(turns)} turns, {orders} "
        f"order{'s' if orders != 1 else ''} committed; scenario "
        f"{h.get('scenario', {}).get('name')}{who}; started {h.get('started')}{again}"
    )
