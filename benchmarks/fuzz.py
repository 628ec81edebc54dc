"""``make fuzz`` (issue 7): the bad-input generators of the property tests, time-boxed.

Run as ``.venv/bin/python benchmarks/fuzz.py [--seconds N] [--seed S]``.  Draws
inputs from the generators of ``tests/fuzz_support.py`` (random text, mutated
valid sentences, ASP look-alikes, 1 MB lines) with a ``random.Random`` for N
seconds (60 by default), says each to one journaled session
(``fuzz_support.Harness``, renewed as it grows), and prints: inputs tried,
errors given, crashes (target 0), state changes after an error (target 0), files
read, other bad replies, known defects seen (a known crash counts among the
crashes), and inputs tried per second.  The
first few failures are printed with their input.  Exits 1 when a crash, a state
change, a file read or a bad reply happened.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from fuzz_support import GENERATORS, WHY_NOT, Failure, Harness  # noqa: E402

SHOWN = 5  # failures printed in full


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="time box (default 60)")
    ap.add_argument("--seed", type=int, default=None, help="random seed (default: the time)")
    args = ap.parse_args(argv)
    seed = args.seed if args.seed is not None else time.time_ns() % 2**32
    rng = random.Random(seed)
    names = list(GENERATORS)
    weights = [GENERATORS[n][1] for n in names]
    harness = Harness()
    failures: Counter[str] = Counter()
    by_generator: Counter[str] = Counter()
    shown: list[Failure] = []
    began = time.perf_counter()
    while time.perf_counter() - began < args.seconds:
        name = rng.choices(names, weights)[0]
        text = GENERATORS[name][0](rng)
        by_generator[name] += 1
        try:
            harness.check(text)
        except Failure as failure:
            failures[failure.kind] += 1
            if len(shown) < SHOWN:
                shown.append(failure)
    spent = time.perf_counter() - began
    for path in harness.folder.glob("*"):
        path.unlink()
    harness.folder.rmdir()

    print(f"make fuzz: {spent:.0f} s, seed {seed}")
    print(f"  inputs tried:                    {harness.tried}")
    for name in names:
        print(f"    {name + ':':<31}{by_generator[name]}")
    print(f"  errors given:                    {harness.errors}")
    print(f"  answers given:                   {harness.answers}")
    crashes = failures["crash"] + harness.known.get(WHY_NOT, 0)
    print(f"  crashes (target 0):              {crashes}")
    print(f"  state changes after an error:    {failures['state change']} (target 0)")
    print(f"  files read (target 0):           {failures['file read']}")
    print(f"  other bad replies (target 0):    {failures['bad reply']}")
    for what, count in sorted(harness.known.items()):
        print(f"  known defect, {what}: {count}")
    print(f"  inputs tried per second:         {harness.tried / spent:.0f}")
    for failure in shown:
        print(f"\n{failure.kind}: {failure.text[:300]!r}\n{failure.detail}")
    return 1 if crashes or sum(failures.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
