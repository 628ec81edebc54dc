"""Smoke test of the explanation benchmark (``benchmarks/explain.py``, issue 3): the
paper tier, one run, no xclingo; its rows are there and the bare baseline, which
does the session's own ground calls again, finds the reroutes the assistant made.
No timing is checked."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

ROWS = (
    "bare clingo: ground+solve, decision atoms",
    "assistant end to end: handle(report)",
    "first call",
    "handle, in turns with bare clingo",
    "why, second call (another agent)",
    "every reroute explained (",
    "explanations' process (peak RSS)",
)


@pytest.mark.slow  # about 15 s: a few child processes, each loading clingo and the grammar
def test_explain_bench_paper_tier() -> None:
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "explain.py"),
            "--agents",
            "6",
            "--runs",
            "1",
            "--no-xclingo",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    out = done.stdout
    for row in ROWS:
        assert row in out, row
    found = re.search(r"(\d+) rerouted \((\d+) direct.*bare solve found (\d+) rerouted", out)
    assert found, out[:2000]
    assert int(found.group(1)) > 0 and found.group(1) == found.group(3)
    assert "send(1, 1)" in out  # the bare baseline grounds what the session grounded
