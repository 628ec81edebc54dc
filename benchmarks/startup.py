"""A new process's start (``assistant/core/cache.py``): ``uatm ask`` of one question
on the built-in scenario, with the cache on disk and without it
(``UATM_CACHE_DIR=off``), alternated run by run so that the machine's drift
falls on both; and what the cache saves: the parse tables, the rules, the
grounder's text and the order parts' rules (with the statements every control
is given, parsed) worked out against read back, each in a new process of its
own (in one process, what one leaves in memory made the next one's figure a
read-back).

    .venv/bin/python benchmarks/startup.py [--runs 7]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from figures import median, seconds, spread, table  # noqa: E402

QUESTION = "Which agents are covered by UATM 1?"


def ask(cache: str) -> float:
    """Seconds of one ``uatm ask`` in a child process."""
    uatm = Path(sys.executable).parent / "uatm"
    env = {**os.environ, "UATM_CACHE_DIR": cache}
    start = time.perf_counter()
    done = subprocess.run(
        [str(uatm), "ask", QUESTION], env=env, capture_output=True, text=True, check=False
    )
    taken = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(done.stderr)
    return taken


#: The values the cache keeps, each worked out (and written) then read back.
VALUES = ("parse tables", "rules", "grounder's text", "order parts' rules")


def one_value(name: str) -> tuple[float, float]:
    """(seconds worked out and written, seconds read back) of the kept value
    ``name``, in this process, which has worked out nothing before: what one
    value leaves in a process's own caches (the encodings' text read and
    parsed) must not make another's first figure a read-back."""
    from assistant.language import parse
    from assistant.world import encodings, rules

    values: dict[str, Callable[[], object]] = {
        "parse tables": parse.kept_parser,
        "rules": lambda: rules.kept_program(encodings.ENCODINGS),
        "grounder's text": encodings.kept_grounding,
        "order parts' rules": lambda: encodings.kept_encodings(
            tuple(encodings.grounding_text(n) for n in encodings.ENCODINGS)
        ),
    }
    get = values[name]
    if name == "order parts' rules":  # its input, the grounder's text, not timed
        tuple(encodings.grounding_text(n) for n in encodings.ENCODINGS)
    taken = []
    for _ in range(2):  # worked out (and written), then read back
        start = time.perf_counter()
        get()
        taken.append(time.perf_counter() - start)
    return taken[0], taken[1]


def in_process(folder: str) -> dict[str, tuple[float, float]]:
    """Each kept value: (seconds worked out and written, seconds read back),
    each in a child process of its own with an empty cache."""
    out = {}
    for k, name in enumerate(VALUES):
        env = {**os.environ, "UATM_CACHE_DIR": str(Path(folder) / str(k))}
        done = subprocess.run(
            [sys.executable, __file__, "--value", name],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        if done.returncode != 0:
            raise SystemExit(done.stderr)
        worked, read = json.loads(done.stdout)
        out[name] = (worked, read)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--value", choices=VALUES, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.value:  # a child of ``in_process``
        print(json.dumps(one_value(args.value)))
        return
    with tempfile.TemporaryDirectory() as folder:
        ask(folder)  # the first run writes the cache
        runs: dict[str, list[float]] = {"off": [], "on": []}
        for _ in range(args.runs):
            runs["off"].append(ask("off"))
            runs["on"].append(ask(folder))
    with tempfile.TemporaryDirectory() as folder:
        kept = in_process(folder)
    ratio = median(runs["off"]) / median(runs["on"])
    print(
        "\n".join(
            table(
                [
                    ["uatm ask, no cache", spread(runs["off"])],
                    ["uatm ask, cache kept", spread(runs["on"])],
                    ["ratio", f"{ratio:.2f} x"],
                ],
                ["one question in a new process", "time"],
            )
        )
    )
    print()
    rows = [[n, seconds(a), seconds(b), f"{a / b:.0f} x"] for n, (a, b) in kept.items()]
    print("\n".join(table(rows, ["value", "worked out", "read back", "ratio"])))


if __name__ == "__main__":
    main()
