"""``benchmarks/bench.py --out FILE`` replaces only the part of FILE it writes: the
sections written by hand (in ``BENCHMARKS.md``: language, fuzzing, the audit
report, ...) are kept, with the markers around the generated part or without them.

No measurement runs: the paper tier's plan is reused from a saved result
(``--reuse``), so every other measurement is missing and its cells say so."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- bench.py: begin -->", "<!-- bench.py: end -->"

HAND = """## Language at 10,000 agents (benchmarks/parse.py)

Written by hand: p99 1.009 ms.

## Fuzzing (issue 17: `make fuzz`)

| generator | inputs |
|---|---|
| random text | 1234 |
"""
OLD = """# Benchmarks

Figures of an earlier run: 999 ms.

## Tier paper

| load the scenario | 999 ms (1 run) |

## Targets

| old target | 999 ms | met |
"""


def run_bench(tmp_path: Path, text: str) -> str:
    out = tmp_path / "BENCHMARKS.md"
    out.write_text(text, encoding="utf-8")
    work = tmp_path / "work"
    work.mkdir()
    plan = {"speaker": 3, "uatm": 1, "corridor": [2, 3], "flying": 6}
    saved = {"plan": plan, "data": {"plan": plan}, "errors": {}, "measured": "earlier"}
    (work / "paper.results.json").write_text(json.dumps(saved), encoding="utf-8")
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "bench.py"),
            *("--tiers", "paper", "--reuse", "paper", "--runs", "1"),
            *("--out", str(out), "--work", str(work), "--no-xclingo", "--no-profile"),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return out.read_text(encoding="utf-8")


@pytest.mark.parametrize(
    "before",
    [
        f"A preface written by hand.\n\n{BEGIN}\n{OLD}\n{END}\n\n{HAND}",  # the markers
        f"{OLD}\n{HAND}",  # none: the generated part ends at the first hand-written heading
    ],
    ids=["markers", "no-markers"],
)
def test_out_keeps_the_sections_written_by_hand(tmp_path: Path, before: str) -> None:
    text = run_bench(tmp_path, before)
    assert text.endswith(f"\n{END}\n\n{HAND}"), text[-1000:]
    assert "999 ms" not in text and "old target" not in text  # the old figures are gone
    generated = text[text.index(BEGIN) : text.index(END)]
    for heading in ("# Benchmarks", "## Tiers", "## Tier paper", "## Growth", "## Targets"):
        assert f"\n{heading}\n" in generated, heading
    assert text.count("## Tier paper") == 1
    assert text.startswith("A preface written by hand.\n\n" if BEGIN in before else BEGIN)
    assert text.count(BEGIN) == text.count(END) == 1
