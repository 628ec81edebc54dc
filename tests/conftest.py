"""Shared fixtures for the command-line tests: running ``uatm``, and a tiny scenario."""

from __future__ import annotations

import contextlib
import gc
import io
import itertools
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from unittest import mock

import pytest

ROOT = Path(__file__).resolve().parent.parent


#: How many collections of the middle generation the garbage collector waits for
#: before it may collect the oldest (Python's default is 10). A worker keeps what
#: its tests cache (sessions, answer sets, explanations: hundreds of megabytes),
#: and each collection of the oldest generation traverses all of it: with the
#: default, 35-40 of them took 7-9 s of each worker's run, with 100 about 10 of
#: them 2.5-3.5 s, for 10% more memory at the peak. The tests that need garbage
#: gone collect it themselves (``gc.collect``).
OLDEST_AFTER = 100


def pytest_configure(config: pytest.Config) -> None:
    """The garbage collector's pace (``OLDEST_AFTER``), in every worker. The cache
    on disk (``assistant/core/cache.py``) of this run is a folder of its own,
    shared by the workers and the ``uatm`` they start (they inherit the
    environment): a run never reads what another left in the user's cache, nor
    leaves there what a test made. ``UATM_CACHE_DIR`` set beforehand is kept."""
    young, middle, _ = gc.get_threshold()
    gc.set_threshold(young, middle, OLDEST_AFTER)
    if hasattr(config, "workerinput") or "UATM_CACHE_DIR" in os.environ:
        return
    folder = tempfile.mkdtemp(prefix="uatm-cache-")  # (made 0700)
    os.environ["UATM_CACHE_DIR"] = folder
    config.add_cleanup(lambda: shutil.rmtree(folder, ignore_errors=True))


#: A scenario of our own in the paper's vocabulary: vp1 -> vp2 -> vp3 with a detour
#: vp2 -> vp4 -> vp3.  UATM 1 covers vp3 and waypoints 1-4 of vp1 -> vp2; UATM 2
#: covers vp2, vp4 and the rest.  Agents 1 and 2 fly vp1 -> vp2 -> vp3 (agent 1 at
#: waypoint 2, agent 2 at waypoint 8); agent 3 flies vp2 -> vp4 -> vp3.
TINY = """\
vp(1..4).
uatm(1..2).
agent(1..3).
edge(1, 2). edge(2, 3). edge(2, 4). edge(4, 3).
cover(1, 3). cover(2, 2). cover(2, 4).
edge_range(1, 2, 1..10).
edge_range(2, 3, 1..10).
edge_range(2, 4, 1..5).
edge_range(4, 3, 1..5).
covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P <= 4.
covered_wp(1, 2, 2, P) :- edge_range(1, 2, P), P > 4.
covered_wp(2, 3, 1, P) :- edge_range(2, 3, P).
covered_wp(2, 4, 2, P) :- edge_range(2, 4, P).
covered_wp(4, 3, 2, P) :- edge_range(4, 3, P).
step(1..3).
loc(1, 1, 1, 2, 2).
loc(2, 1, 1, 2, 8).
loc(3, 1, 2, 4, 3).
plan(1, 1, 1, 2). plan(1, 1, 2, 3).
plan(2, 1, 1, 2). plan(2, 1, 2, 3).
plan(3, 1, 2, 4). plan(3, 1, 4, 3).
"""


@dataclass(frozen=True)
class Run:
    """What a run of ``uatm`` gave."""

    code: int
    out: str
    err: str

    def json(self) -> list[dict[str, Any]]:
        """The JSON objects printed, one a line."""
        return [json.loads(line) for line in self.out.splitlines() if line.strip()]


def uatm_command() -> list[str]:
    """The installed ``uatm`` console script beside this Python, else ``-m assistant.interfaces.cli``."""
    script = Path(sys.executable).parent / "uatm"
    return [str(script)] if script.exists() else [sys.executable, "-m", "assistant.interfaces.cli"]


def clean_env(tmp: Path) -> dict[str, str]:
    """The environment for a child ``uatm``: no forced colour, history under ``tmp``."""
    env = {k: v for k, v in os.environ.items() if k not in {"FORCE_COLOR", "NO_COLOR"}}
    env["XDG_STATE_HOME"] = str(tmp / "state")
    env["PYTHONIOENCODING"] = "utf-8"
    return env


def uatm_here(tmp: Path, *args: str, input: str = "", cwd: Path = ROOT) -> Run:
    """``uatm`` run in this process (``cli.main``), with the environment, the
    working folder and the standard streams a child gets from ``uatm``: for the
    tests of what a command does, where a child's start-up (about 0.4 s) would
    be most of the test. The console script, its start-up, signals and the
    memory limit are tested with children (``uatm``)."""
    from assistant.interfaces import cli

    out, err = io.StringIO(), io.StringIO()
    with (
        mock.patch.dict(os.environ, clean_env(tmp), clear=True),
        mock.patch.object(sys, "stdin", io.StringIO(input)),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        contextlib.chdir(cwd),
    ):
        code = cli.main(list(args))
    assert "Traceback" not in err.getvalue(), err.getvalue()
    return Run(code, out.getvalue(), err.getvalue())


@pytest.fixture
def uatm(tmp_path: Path) -> Callable[..., Run]:
    """Run the real ``uatm`` command in a child process: ``uatm("ask", "...", input=...)``."""

    def run(*args: str, input: str | None = None, cwd: Path | None = None) -> Run:
        done = subprocess.run(
            [*uatm_command(), *args],
            input=input if input is not None else "",
            capture_output=True,
            text=True,
            encoding="utf-8",
            cwd=cwd or ROOT,
            env=clean_env(tmp_path),
            timeout=120,
        )
        assert "Traceback" not in done.stderr, done.stderr
        return Run(done.returncode, done.stdout, done.stderr)

    return run


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    """The tiny scenario, written to a file."""
    path = tmp_path / "tiny.lp"
    path.write_text(TINY, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def _state_folders(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of the tests' own state folders, one a test (``_own_state_folder``)."""
    return tmp_path_factory.mktemp("states")


_STATE_FOLDERS = itertools.count()


@pytest.fixture(autouse=True)
def _own_state_folder(_state_folders: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Journals and history of in-process runs go to a folder of the test's own,
    never to the user's state folder. It is named by a counter and made by what
    writes there (``tmp_path_factory.mktemp`` reads the whole base folder to
    number a new one: a test's state folder that way cost a few milliseconds by
    the end of a worker's two thousand tests)."""
    monkeypatch.setenv("XDG_STATE_HOME", str(_state_folders / str(next(_STATE_FOLDERS))))
