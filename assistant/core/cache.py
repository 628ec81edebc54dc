"""What every process would otherwise work out again from the package's own files,
kept on disk: the grammar's parse tables, the encodings read as rules, the text
the grounder is given.

Worked out afresh these cost a new process about 1.6 s (the parse tables 0.5 s,
the rules 0.6 s, the grounder's text 0.6 s) before it reads a sentence, which is
most of what ``uatm ask`` takes for one question; read back they cost a few
milliseconds (BENCHMARKS.md, "Start-up").

A value is kept under a *digest* of every file it can depend on: the package's
code, ``grammar/`` and ``encodings/`` (wherever they are installed), and the
versions of Python, clingo and lark. So an edit of any of them, or another
installation, finds nothing kept and works the value out again; the files of
another digest are removed when a new one is written.

The folder is ``$UATM_CACHE_DIR``, else ``$XDG_CACHE_HOME/uatm-assistant``, else
``~/.cache/uatm-assistant``; ``UATM_CACHE_DIR=off`` keeps nothing. Values are
pickles, so a file is read only from a folder that is the user's own and that no
one else may write to (made ``0700``), and only when the user owns it; one
written is complete or absent (written aside, then renamed). Whatever goes wrong
reading or writing (no home, a full disk, a file cut short) only means the value
is worked out again.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import stat
import sys
import tempfile
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, BinaryIO, TypeVar

from assistant.core.resources import data_dir

T = TypeVar("T")

_PACKAGE = Path(__file__).resolve().parent.parent  # assistant/

#: The value of ``UATM_CACHE_DIR`` that keeps nothing.
OFF = "off"


def folder() -> Path | None:
    """The cache folder (not made yet), or None when caching is off."""
    given = os.environ.get("UATM_CACHE_DIR")
    if given is not None:
        return None if given.strip().lower() in {OFF, ""} else Path(given)
    base = os.environ.get("XDG_CACHE_HOME")
    if base:
        return Path(base) / "uatm-assistant"
    try:
        return Path.home() / ".cache" / "uatm-assistant"
    except RuntimeError:  # no home to be found
        return None


def roots() -> list[tuple[str, Path, str]]:
    """What the digest reads: (label, folder, pattern of the files)."""
    found = [("assistant", _PACKAGE, "*.py")]
    return found + [(name, data_dir(name), "*") for name in ("grammar", "encodings")]


def digest_of(folders: list[tuple[str, Path, str]]) -> str:
    """The digest of the versions the values depend on and of every file of
    ``folders`` (its name within the folder, and its bytes)."""
    import clingo
    import lark

    h = hashlib.sha256()
    h.update(f"{sys.version}|{clingo.__version__}|{lark.__version__}".encode())
    for label, root, pattern in folders:
        for path in sorted(p for p in root.rglob(pattern) if p.is_file()):
            h.update(f"{label}/{path.relative_to(root)}".encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()[:32]


@cache
def digest() -> str:
    """The digest of what the kept values depend on (read once per process: a
    few milliseconds)."""
    return digest_of(roots())


def _own_folder(path: Path) -> bool:
    """Whether ``path`` is a folder of this user's that no one else may write to."""
    try:
        info = path.lstat()
    except OSError:
        return False
    return (
        stat.S_ISDIR(info.st_mode)
        and info.st_uid == os.getuid()
        and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
    )


def path_of(kind: str, suffix: str = "pickle") -> Path | None:
    """Where the value ``kind`` of this digest is kept, the folder made if need
    be; None when caching is off or the folder cannot be trusted or made."""
    where = folder()
    if where is None:
        return None
    try:
        where.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError:
        return None
    if not _own_folder(where):
        return None
    return where / f"{kind}-{digest()}.{suffix}"


def readable(path: Path) -> bool:
    """Whether a kept file may be read: a regular file of this user's."""
    try:
        info = path.lstat()
    except OSError:
        return False
    return stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid()


def written(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write`` with a file aside of ``path``, then rename it to ``path``;
    the files of the same kind but another digest are removed. Errors are
    swallowed: nothing is kept then."""
    kind = path.name.rsplit("-", 1)[0]
    try:
        handle, aside = tempfile.mkstemp(dir=path.parent, prefix=f".{kind}-")
        os.close(handle)
        try:
            write(Path(aside))
            os.replace(aside, path)
        finally:
            if os.path.exists(aside):
                os.unlink(aside)
        for old in path.parent.glob(f"{kind}-*"):
            if old != path:
                old.unlink(missing_ok=True)
    except Exception:  # noqa: BLE001 (a cache that cannot be written only costs time)
        return


def _load_pickle(f: BinaryIO) -> Any:
    return pickle.load(f)


def _dump_pickle(value: Any, f: BinaryIO) -> None:
    pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)


def kept(
    kind: str,
    make: Callable[[], T],
    load: Callable[[BinaryIO], T] = _load_pickle,
    dump: Callable[[T, BinaryIO], None] = _dump_pickle,
    suffix: str = "pickle",
) -> T:
    """The value ``kind``: read back (``load``) when this digest kept it, else
    ``make()``, then kept (``dump``). ``make`` must give the same value in
    every process that has the same digest."""
    path = path_of(kind, suffix)
    if path is not None and readable(path):
        try:
            with path.open("rb") as f:
                return load(f)
        except Exception:  # noqa: BLE001 (a file cut short or of an old shape: made again)
            pass
    value = make()
    if path is not None:

        def write(aside: Path) -> None:
            with aside.open("wb") as f:
                dump(value, f)

        written(path, write)
    return value
