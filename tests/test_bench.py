"""Smoke test of the scale benchmark (``benchmarks/bench.py``, issue 8): the paper
tier, one run, no xclingo, no profile; the table has its rows.  No timing is checked."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

ROWS = (
    "load the scenario",
    "coverage: `Which agents are covered by UATM 1?` (fresh session)",
    "coverage again (same session)",
    "report end to end: `UATM 1, the corridor from vp2 to vp3 is congested.`",
    "rerouted?` (first)",
    "a further `Why` (another agent)",
    "reroutes explained",
    "bare clingo: the session's ground calls, one solve (report)",
    "bare clingo: the coverage question",
    "bare clingo: scenario + check.lp (load)",
    "xclingo 2: `rerouted(1,",
    "xclingo 2: every `rerouted(1,A)`",
    "reference (Python): coverage question",
    "reference (Python): report",
    "tests/reference.py as it is: report",
)
#: Rows that must hold figures, not a failure.
MEASURED = ROWS[:4] + ROWS[7:10] + ROWS[12:14]


@pytest.mark.slow  # about 20 s: a dozen child processes, each loading clingo and the grammar
def test_bench_paper_tier(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    hand = "## Fuzzing (issue 17: `make fuzz`)\n\nWritten by hand.\n"
    out.write_text(f"# Benchmarks\n\nAn earlier run.\n\n{hand}", encoding="utf-8")
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "bench.py"),
            "--tiers",
            "paper",
            "--runs",
            "1",
            "--out",
            str(out),
            "--work",
            str(tmp_path / "work"),
            "--no-xclingo",
            "--no-profile",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    text = out.read_text(encoding="utf-8")
    for heading in ("# Benchmarks", "## Tiers", "## Tier paper", "## Growth", "## Targets"):
        assert f"\n{heading}\n" in f"\n{text}", heading
    rows = {
        cells[0]: cells
        for line in text.split("## Tier paper")[1].split("## Growth")[0].splitlines()
        if line.startswith("| ")
        for cells in [[c.strip() for c in line.strip("|").split(" | ")]]
    }
    for row in ROWS:
        assert any(row in name for name in rows), row
    for row in MEASURED:
        cells = next(cells for name, cells in rows.items() if row in name)
        assert cells[1].endswith("(1 run)"), cells  # a time, not "-" or "failed"
    assert "xclingo 2 was not run" in text
    assert "the same as the reference's" in text
    assert "one explanation after solving under 20 ms" in text
    assert "the second coverage question under 10% of the first" not in text  # L only
    assert "wrote" in done.stdout
    assert text.endswith(f"<!-- bench.py: end -->\n\n{hand}")  # kept (tests/test_bench_out.py)
    assert "An earlier run." not in text
