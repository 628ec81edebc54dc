"""``make fuzz`` (issues 7 and 17): the bad-input generators of the property tests, time-boxed.

Run as ``.venv/bin/python benchmarks/fuzz.py [--seconds N] [--seed S] [--jobs J]``.
Draws inputs from the generators of ``tests/fuzz_support.py`` (random text,
mutated valid sentences, sentences derived from the grammar's rules, ASP
look-alikes, 1 MB lines) with a ``random.Random`` for N seconds (60 by
default), says each to one journaled session (``fuzz_support.Harness``, renewed
as it grows); now and then it loads a hostile scenario file (directives,
``#const``) or verifies a damaged journal (``fuzz_support.FILE_CHECKS``).  J
processes (one a core by default) fuzz side by side, each with a seed of its
own.  Prints: inputs tried, errors given, crashes (target 0), state changes
after an error (target 0), files read, other bad replies, known defects seen (a
known crash counts among the crashes), and inputs tried per second.  The first
few failures are printed with their input.  Exits 1 when a crash, a state
change, a file read or a bad reply happened.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import random
import shutil
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fuzz_support import FILE_CHECKS, GENERATORS, WHY_NOT, Failure, Harness  # noqa: E402

SHOWN = 5  # failures printed in full


@dataclass
class Tally:
    """What one process found."""

    tried: int = 0
    errors: int = 0
    answers: int = 0
    by_generator: Counter[str] = field(default_factory=Counter)
    failures: Counter[str] = field(default_factory=Counter)
    known: Counter[str] = field(default_factory=Counter)
    shown: list[tuple[str, str, str]] = field(default_factory=list)

    def add(self, other: Tally) -> None:
        self.tried += other.tried
        self.errors += other.errors
        self.answers += other.answers
        self.by_generator.update(other.by_generator)
        self.failures.update(other.failures)
        self.known.update(other.known)
        self.shown.extend(other.shown[: max(0, SHOWN - len(self.shown))])


def fuzz(seconds: float, seed: int) -> Tally:
    """Fuzz for ``seconds`` from ``seed``, in this process."""
    # The journal key and journals of the harness go to a folder of its own.
    state = tempfile.mkdtemp(prefix="uatm-fuzz-state-")
    os.environ["XDG_STATE_HOME"] = state
    rng = random.Random(seed)
    names = list(GENERATORS) + list(FILE_CHECKS)
    weights = [GENERATORS[n][1] for n in GENERATORS] + [FILE_CHECKS[n][1] for n in FILE_CHECKS]
    harness = Harness()
    tally = Tally()
    began = time.perf_counter()
    try:
        while time.perf_counter() - began < seconds:
            name = rng.choices(names, weights)[0]
            tally.by_generator[name] += 1
            try:
                if name in FILE_CHECKS:
                    FILE_CHECKS[name][0](rng, harness)
                else:
                    harness.check(GENERATORS[name][0](rng))
            except Failure as failure:
                tally.failures[failure.kind] += 1
                if len(tally.shown) < SHOWN:
                    tally.shown.append((failure.kind, failure.text[:300], failure.detail))
    finally:
        shutil.rmtree(harness.folder, ignore_errors=True)
        shutil.rmtree(state, ignore_errors=True)
    tally.tried, tally.errors, tally.answers = harness.tried, harness.errors, harness.answers
    tally.known.update(harness.known)
    return tally


def _job(args: tuple[float, int]) -> Tally:
    return fuzz(*args)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="time box (default 60)")
    ap.add_argument("--seed", type=int, default=None, help="random seed (default: the time)")
    ap.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="processes (default: one a core)"
    )
    args = ap.parse_args(argv)
    seed = args.seed if args.seed is not None else time.time_ns() % 2**32
    jobs = max(1, args.jobs)
    began = time.perf_counter()
    if jobs == 1:
        tallies = [fuzz(args.seconds, seed)]
    else:
        with multiprocessing.get_context("spawn").Pool(jobs) as pool:
            tallies = pool.map(_job, [(args.seconds, seed + k) for k in range(jobs)])
    spent = time.perf_counter() - began
    total = Tally()
    for tally in tallies:
        total.add(tally)

    print(f"make fuzz: {spent:.0f} s, seed {seed}, {jobs} process{'es' if jobs > 1 else ''}")
    print(f"  inputs tried:                    {total.tried}")
    for name in [*GENERATORS, *FILE_CHECKS]:
        print(f"    {name + ':':<31}{total.by_generator[name]}")
    print(f"  errors given:                    {total.errors}")
    print(f"  answers given:                   {total.answers}")
    crashes = total.failures["crash"] + total.known.get(WHY_NOT, 0)
    print(f"  crashes (target 0):              {crashes}")
    print(f"  state changes after an error:    {total.failures['state change']} (target 0)")
    print(f"  files read (target 0):           {total.failures['file read']}")
    print(f"  other bad replies (target 0):    {total.failures['bad reply']}")
    for what, count in sorted(total.known.items()):
        print(f"  known defect, {what}: {count}")
    print(f"  inputs tried per second:         {total.tried / spent:.0f}")
    for kind, text, detail in total.shown:
        print(f"\n{kind}: {text!r}\n{detail}")
    return 1 if crashes or sum(total.failures.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
