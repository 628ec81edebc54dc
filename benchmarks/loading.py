"""Scenario loading (issue 19): the plain path against today's, on the bench tiers.

The plain path is what clingo alone does: load the file, ground it with
``encodings/check.lp``, solve, and read every predicate of the vocabulary by
signature from the symbolic atoms (``SymbolicAtoms.by_signature``), as plain
integer rows; or, "read in bulk", as the reasoner reads a predicate (clingo's C
functions a signature at a time, made plain values in one call).  Today's path is ``assistant.world.scenario.load_scenario``: it
reads the fact lines itself where they are plain facts, grounds only what they
are not, checks with ``check.lp`` and keeps the views the session reads (sorted
atoms, waypoints, the line of every atom for explanations and errors).

Each path runs in a child process of its own, per tier, ``--runs`` times; the
figures are the median wall time and the child's peak RSS.

    .venv/bin/python benchmarks/loading.py [--tiers paper,S,M,L] [--runs 3]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import peak_rss_mb, run_child  # noqa: E402
from figures import median, table  # noqa: E402
from tiers import TIERS, WORK, scenario_file  # noqa: E402

if TYPE_CHECKING:
    from assistant.world.scenario import Scenario


def _solved(path: Path) -> Any:
    """clingo alone: the file and ``check.lp`` loaded, grounded, solved once."""
    import clingo

    from assistant.core.resources import encoding_path

    ctl = clingo.Control(["--warn=none"])
    ctl.load(str(path))
    ctl.load(str(encoding_path("check.lp")))
    ctl.ground([("base", [])])
    with ctl.solve(yield_=True) as handle:
        for _ in handle:
            break
    return ctl


def plain(path: Path) -> int:
    """The plain path; the number of rows read."""
    from assistant.world.scenario import VOCABULARY

    ctl = _solved(path)
    rows = 0
    for name, arity in VOCABULARY:
        rows += len(
            [
                tuple(a.number for a in atom.symbol.arguments)
                for atom in ctl.symbolic_atoms.by_signature(name, arity)
            ]
        )
    errors = list(ctl.symbolic_atoms.by_signature("err", 2))
    assert not errors, errors[:3]
    return rows


def plain_bulk(path: Path) -> int:
    """The plain path, the atoms read as the reasoner reads them: a signature
    at a time through clingo's C functions (``model._facts_of``), made plain
    values in one call (``values.natives``)."""
    from assistant.core.values import natives
    from assistant.world.model import _facts_of
    from assistant.world.scenario import VOCABULARY

    ctl = _solved(path)
    rows = 0
    for name, arity in VOCABULARY:
        rows += len(natives(_facts_of(ctl, name, arity)))
    assert not _facts_of(ctl, "err", 2)
    return rows


def today(path: Path) -> Scenario:
    """Today's path: the loaded scenario (its atoms are counted after the clock
    stops: reading every atom as a symbol is no part of loading)."""
    from assistant.world.scenario import load_scenario

    return load_scenario(path)


def child(which: str, path: Path) -> None:
    # Every path's modules imported before the clock starts: what is timed is the loading.
    import clingo  # noqa: F401

    import assistant.core.values
    import assistant.world.reason
    import assistant.world.scenario  # noqa: F401

    began = time.perf_counter()
    done = {"plain": plain, "bulk": plain_bulk, "today": today}[which](path)
    wall = time.perf_counter() - began
    size = done if isinstance(done, int) else len(done.atoms)
    print(json.dumps({"wall": wall, "peak": peak_rss_mb(), "size": size}))


def measure(which: str, path: Path, runs: int) -> tuple[float, float, int]:
    walls, peaks, size = [], [], 0
    for _ in range(runs):
        got = run_child([which, str(path)], script="loading.py").data
        if got is None:
            raise SystemExit(f"the {which} path failed on {path}")
        walls.append(got["wall"])
        peaks.append(got["peak"])
        size = got["size"]
    return median(walls), max(peaks), size


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--tiers", default="paper,S,M,L")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--child", nargs=2, metavar=("PATH_KIND", "FILE"))
    args = ap.parse_args(argv)
    if args.child:
        child(args.child[0], Path(args.child[1]))
        return 0
    wanted = args.tiers.split(",")
    rows = []
    for tier in TIERS:
        if tier.name not in wanted:
            continue
        path = scenario_file(tier, WORK)
        p_wall, p_peak, p_rows = measure("plain", path, args.runs)
        b_wall, b_peak, b_rows = measure("bulk", path, args.runs)
        t_wall, t_peak, t_atoms = measure("today", path, args.runs)
        rows.append(
            [
                tier.name,
                f"{path.stat().st_size / 1e6:.2f} MB",
                f"{p_wall * 1000:.0f} ms, {p_peak:.0f} MB ({p_rows:,} rows)",
                f"{b_wall * 1000:.0f} ms, {b_peak:.0f} MB ({b_rows:,} rows)",
                f"{t_wall * 1000:.0f} ms, {t_peak:.0f} MB ({t_atoms:,} atoms)",
                f"{t_wall / p_wall:.2f}x",
                f"{t_wall / b_wall:.2f}x",
            ]
        )
        print(rows[-1], flush=True)
    header = [
        "tier",
        "file",
        "plain path",
        "plain, read in bulk",
        "today's path",
        "today / plain",
        "today / bulk",
    ]
    print("\n".join(table(rows, header)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
