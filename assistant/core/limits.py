"""Bounds on what the assistant reads and holds (issue 17).

Every file the assistant reads (a scenario, a transcript, a journal, the journal
key) is read through ``read_bounded``: a regular file only (``/dev/zero``, a FIFO
or a folder are refused before a byte is read) and no larger than its kind's
limit, so a hostile path cannot make the process grow without end.  The size of
the process itself is read with ``resident_bytes`` (``--memory-limit``).
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

#: The largest file of each kind that is read (a scenario of a million facts
#: takes about 30 MB; a journal grows by a few kilobytes a turn).
SCENARIO_LIMIT = 256 << 20
TRANSCRIPT_LIMIT = 16 << 20
JOURNAL_LIMIT = 1 << 30
KEY_LIMIT = 4096

#: How much a sentence may grow the memory once the process is past
#: ``--memory-limit`` by what earlier sentences left (``Reasoner._check_limits``).
MEMORY_SLACK = 32 << 20


def size_text(size: int) -> str:
    """A size as a person reads it: ``2 GB``, ``64 MB``, ``1.5 GB``, ``4096 bytes``."""
    if size >= 1 << 30:
        return f"{size / (1 << 30):g} GB"
    if size >= 1 << 20:
        return f"{size / (1 << 20):g} MB"
    return f"{size} byte{'' if size == 1 else 's'}"


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_bounded(path: Path | str, limit: int, what: str) -> bytes:
    """The bytes of the regular file at ``path``, at most ``limit`` of them.

    Raises ``OSError`` whose ``strerror`` says what is wrong on one line: the
    file is missing, is not a regular file (``/dev/zero``, a pipe, a folder), or
    is larger than ``limit`` (the ``what`` names the kind of file: "scenario")."""
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer.
        flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
        fd = os.open(path, flags)
    except IsADirectoryError:
        raise OSError(errno.EISDIR, f"is a folder, not a {what} file", str(path)) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise OSError(errno.EINVAL, f"is {_kind(info.st_mode)}, not a {what} file", str(path))
        if info.st_size > limit:
            raise OSError(errno.EFBIG, _too_large(info.st_size, limit, what), str(path))
        chunks: list[bytes] = []
        left = limit + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        data = b"".join(chunks)
        if len(data) > limit:  # it grew while it was read
            raise OSError(errno.EFBIG, _too_large(len(data), limit, what), str(path))
        return data
    finally:
        os.close(fd)


def _too_large(size: int, limit: int, what: str) -> str:
    return f"the {what} is {size_text(size)}, more than the {size_text(limit)} a {what} may have"


def read_text_bounded(path: Path | str, limit: int, what: str) -> str:
    """``read_bounded`` decoded as UTF-8 (``UnicodeDecodeError`` when it is not),
    its line breaks read as ``Path.read_text`` reads them (``\\r\\n`` and ``\\r`` as ``\\n``)."""
    text = read_bounded(path, limit, what).decode("utf-8")
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text


def resident_bytes(pid: int | None = None) -> int:
    """The resident set size of this process (or of ``pid``) now (0 where /proc is missing)."""
    name = "/proc/self/statm" if pid is None else f"/proc/{pid}/statm"
    try:
        with open(name, encoding="ascii") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0
