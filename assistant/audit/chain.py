"""The journal's lines, chained: their format, their hashes, the key, and the one writer.

A journal is a file of JSON Lines (what each line holds: ``assistant.audit.journal``).
Every line is one JSON object written as ``{"seq": N, "prev": H, ...,
"sha": S, "mac": M}``: ``seq`` counts the lines from 0, ``prev`` is the SHA-256
of the previous line's bytes (``null`` for the header), ``sha`` the SHA-256 of
the line itself up to ``,"sha"`` (closed by ``}``), and ``mac`` the
HMAC-SHA256, under the journal key, of the line up to ``,"mac"`` (closed by
``}``).  So a changed line no longer matches its own hash or the next line's
``prev``, a removed line leaves a gap in ``seq``, and a moved line comes out of
order: ``reading.read_journal`` names the first such line.  The plain chain guards
against accidents and naive edits; the keyed one against a forger who
recomputes the hashes: without the key (``key_path``:
``$XDG_STATE_HOME/uatm-assistant/journal.key``, made ``0600`` when first
needed; the header names it by ``key_id``) no line can be made that verifies.

The last line is the seal (``type`` ``seal``): a keyed line whose ``seq`` and
``lines`` count the lines before it and whose ``prev`` is the hash of the last
of them.  Each write puts the new line where the seal was and a new seal after
it, in one write, then ``fsync`` (``Writer``): so a journal whose session was
killed between turns ends with its seal (it verifies, and resumes), one killed
inside a write ends with a line cut short (named as such; ``--resume`` drops it),
and one whose last lines were removed has no seal, or a seal older than its last
line (``verify``: "truncated after line N").

One process writes a journal: the writer holds an advisory lock
(``fcntl.flock``, ``lock``) on it for the whole session, and a second writer is
refused.
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import json
import os
import re
import time
from pathlib import Path
from typing import Any

from assistant import __version__
from assistant.core.errors import InputError
from assistant.core.limits import KEY_LIMIT, SCENARIO_LIMIT, read_bounded

FORMAT = "uatm-journal"
VERSION = 1
PROGRAM = f"uatm-assistant {__version__}"

HEADER = "header"
TURN = "turn"
RESUME = "resume"
SEAL = "seal"
#: The keyed hash of the lines (the header's ``key`` says which key).
MAC = "HMAC-SHA256"

_SHA_TAIL = re.compile(rb',"sha":"([0-9a-f]{64})"\}$')
_SHA_TAIL_LENGTH = len(',"sha":"') + 64 + len('"}')
_MAC_TAIL = re.compile(rb',"mac":"([0-9a-f]{64})"\}$')
_MAC_TAIL_LENGTH = len(',"mac":"') + 64 + len('"}')

try:
    import fcntl
except ImportError:  # not on Windows: no lock there
    fcntl = None  # type: ignore[assignment]


def state_dir() -> Path:
    """``$XDG_STATE_HOME/uatm-assistant`` (default ``~/.local/state/uatm-assistant``)."""
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "uatm-assistant"


def default_path() -> Path:
    """A new journal's place when no ``--journal`` is given:
    ``journals/<time>-<pid>.jsonl`` (``-2``, ``-3``... when one session of the same
    process started in the same second)."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    folder = state_dir() / "journals"
    path = folder / f"{stamp}-{os.getpid()}.jsonl"
    k = 1
    while path.exists():
        k += 1
        path = folder / f"{stamp}-{os.getpid()}-{k}.jsonl"
    return path


def now_iso() -> str:
    """The current time, UTC, to the millisecond: ``2025-01-31T12:00:00.123Z``."""
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"


def file_sha256(path: Path) -> str:
    """The SHA-256 of a scenario file's bytes, in hex (a regular file of bounded size)."""
    return hashlib.sha256(read_bounded(path, SCENARIO_LIMIT, "scenario")).hexdigest()


def key_path() -> Path:
    """Where the journal key is kept: ``$XDG_STATE_HOME/uatm-assistant/journal.key``."""
    return state_dir() / "journal.key"


def load_key(create: bool = False) -> bytes | None:
    """The journal key (32 random bytes, kept in hex), or None when there is none
    (or it cannot be read).  ``create`` makes one, readable by its owner only
    (``0600``), when the file is missing."""
    path = key_path()
    if create and not path.exists():
        try:
            path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            pass  # another process made it first: read it
        except OSError:
            return None
        else:
            try:
                os.write(fd, os.urandom(32).hex().encode("ascii") + b"\n")
                os.fsync(fd)
            finally:
                os.close(fd)
    try:
        text = read_bounded(path, KEY_LIMIT, "key").decode("ascii").strip()
        key = bytes.fromhex(text)
    except (OSError, ValueError):
        return None
    return key if len(key) >= 16 else None


def key_id(key: bytes) -> str:
    """The key's name in a journal header: the start of its SHA-256 (not the key)."""
    return hashlib.sha256(b"uatm-journal-key:" + key).hexdigest()[:16]


def line_mac(key: bytes, body: bytes) -> str:
    """The keyed hash of a line's bytes up to ``,"mac"`` (closed by ``}``)."""
    return hmac.new(key, body, hashlib.sha256).hexdigest()


def line_sha256(raw: bytes) -> str:
    """The SHA-256 of one journal line (without its line break), in hex."""
    return hashlib.sha256(raw).hexdigest()


def encode_line(
    seq: int, prev: str | None, record: dict[str, Any], key: bytes | None = None
) -> bytes:
    """One journal line (without the line break): ``seq``, ``prev``, the record,
    ``sha``, and with a ``key`` its ``mac``."""
    body = {"seq": seq, "prev": prev, **record}
    text = json.dumps(body, ensure_ascii=True, separators=(",", ":"), default=json_default)
    sha = line_sha256(text.encode("ascii"))
    line = (text[:-1] + f',"sha":"{sha}"' + "}").encode("ascii")
    if key is None:
        return line
    return line[:-1] + f',"mac":"{line_mac(key, line)}"'.encode("ascii") + b"}"


def seal_record(lines: int) -> dict[str, Any]:
    """The last line of a journal: how many lines come before it."""
    return {"type": SEAL, "lines": lines, "time": now_iso()}


def json_default(value: object) -> object:
    """What ``json`` cannot write, written plainly (never an error in a journal)."""
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=str)
    return str(value)


class Writer:
    """Writes one journal file: chained lines, each followed by the seal.

    It holds the file open and locked (``fcntl.flock``, exclusive) until the
    process ends or ``close``: a second writer is refused (``lock``)."""

    def __init__(
        self,
        path: Path,
        seq: int,
        prev: str | None,
        key: bytes | None = None,
        fd: int | None = None,
        end: int | None = None,
    ) -> None:
        self.path = path
        self.seq = seq
        self.prev = prev
        self.key = key
        self.fd = fd if fd is not None else lock(path)
        #: Where the seal begins (the size of the file without it).
        self.end = end if end is not None else os.fstat(self.fd).st_size

    @classmethod
    def create(cls, path: Path, header: dict[str, Any], key: bytes | None = None) -> Writer:
        """A new journal at ``path`` (which must not hold one yet), its header written."""
        if path.is_dir():
            raise InputError(f"{path}: is a folder, not a journal file")
        if path.exists() and path.stat().st_size > 0:
            raise InputError(_already(path))
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = lock(path, create=True)
        if os.fstat(fd).st_size > 0:  # another writer began it since
            os.close(fd)
            raise InputError(_already(path))
        _sync_dir(path.parent)
        writer = cls(path, 0, None, key, fd, 0)
        writer.write(header)
        return writer

    def write(self, record: dict[str, Any]) -> None:
        """Write one record as a line where the seal was, and the seal after it,
        flushed to the disk before returning."""
        line = encode_line(self.seq, self.prev, record, self.key)
        sha = line_sha256(line)
        seal = encode_line(self.seq + 1, sha, seal_record(self.seq + 1), self.key)
        data = line + b"\n" + seal + b"\n"
        view = memoryview(data)
        at = self.end
        while view:
            written = _write_at(self.fd, view, at)
            view = view[written:]
            at += written
        os.ftruncate(self.fd, at)
        os.fsync(self.fd)
        self.end += len(line) + 1
        self.seq += 1
        self.prev = sha

    def close(self) -> None:
        """Let go of the file (and of its lock)."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def __del__(self) -> None:
        self.close()


def _write_at(fd: int, data: memoryview, offset: int) -> int:
    """``os.pwrite`` where there is one (not on Windows: a seek, then a write)."""
    if hasattr(os, "pwrite"):
        return os.pwrite(fd, data, offset)
    os.lseek(fd, offset, os.SEEK_SET)
    return os.write(fd, data)


def _already(path: Path) -> str:
    return (
        f"{path}: already holds a journal; give another file, or go on with it: "
        f"uatm chat --resume {path}"
    )


def lock(path: Path, create: bool = False) -> int:
    """Open ``path`` for writing and take its lock; raise ``InputError`` when
    another process holds it (one journal, one writer)."""
    flags = os.O_RDWR | (os.O_CREAT if create else 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags, 0o644)
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            os.close(fd)
            if error.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise InputError(
                    f"{path}: another uatm is writing this journal; one journal has one "
                    "writer: wait for that session to end, or give another file"
                ) from None
            raise
    return fd


def _sync_dir(folder: Path) -> None:
    """Make a new file's name durable (where the system allows it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
