"""cProfile summaries of a measurement whose target was missed.

``top_functions``: the functions with most time of their own (``explain.py`` and
``bench.py``).  ``split``: where the time went, clingo grounding (less the Python
that clingo calls back while grounding), solving and parsing, clingo's Python API
and the rest (the assistant's own Python); ``profile_lines`` and ``bound`` write
it (``bench.py``).
"""

from __future__ import annotations

import cProfile
import io
import os
import pstats
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any


def short(file: str) -> str:
    """A source file as ``assistant/x.py``, ``clingo/x.py`` or its base name."""
    path = Path(file)
    for anchor in ("assistant", "clingo", "lark"):
        if anchor in path.parts:
            i = len(path.parts) - 1 - path.parts[::-1].index(anchor)
            return "/".join(path.parts[i:])
    return path.name


def stats_table(profiler: cProfile.Profile) -> dict[Any, Any]:
    """The profile's rows: (file, line, name) -> (cc, calls, own, cumulative, callers)."""
    stats = pstats.Stats(profiler, stream=io.StringIO())
    found: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    return found


def top_functions(table: dict[Any, Any], quoted: bool = False, n: int = 5) -> list[str]:
    """The ``n`` functions with most time of their own, one line each (``quoted``:
    the name as Markdown code)."""
    rows = sorted(table.items(), key=lambda kv: -kv[1][2])
    top = []
    for (file, line, name), (_cc, calls, tottime, cumtime, _callers) in rows[:n]:
        where = f"{short(file)}:{line}" if line else "built-in"
        shown = f"`{name}`" if quoted else name
        top.append(
            f"{shown} ({where}): {tottime:.2f} s own, {cumtime:.2f} s with callees, {calls} calls"
        )
    return top


def split(profiler: cProfile.Profile, solving: Sequence[str]) -> dict[str, Any]:
    """The profile split into clingo grounding (less the Python callbacks clingo makes
    while grounding), the callbacks, solving (the clingo methods ``solving``),
    parsing, clingo's Python API besides those and the rest (Python); and the five
    functions with most time of their own."""
    table = stats_table(profiler)
    total = sum(row[2] for row in table.values())

    def cumulative(test: Callable[[str, str], bool]) -> float:
        return float(sum(row[3] for (file, _, name), row in table.items() if test(file, name)))

    def clingo_method(*names: str) -> Callable[[str, str], bool]:
        return lambda file, name: name in names and "clingo" in file

    ground = cumulative(clingo_method("ground"))
    callbacks = cumulative(lambda file, name: name in ("output_atom", "output_term", "rule"))
    solve = cumulative(clingo_method(*solving))
    add = cumulative(clingo_method("add"))

    def in_clingo_api(file: str, name: str) -> bool:
        # clingo's Python wrapper and the C calls it makes through cffi
        return f"{os.sep}clingo{os.sep}" in file or "_clingo." in name or "_cffi_backend" in name

    api_own = float(sum(row[2] for (f, _, n), row in table.items() if in_clingo_api(f, n)))
    # what clingo's Python API took besides grounding, solving and parsing: reading
    # atoms and symbols one by one
    api = max(0.0, api_own - (ground - callbacks) - solve - add)
    return {
        "total": total,
        "ground": ground - callbacks,
        "callbacks": callbacks,
        "solve": solve,
        "add": add,
        "api": api,
        "python": max(0.0, total - (ground - callbacks) - solve - add - api),
        "top": top_functions(table, quoted=True),
    }


def profile_lines(p: dict[str, Any], what: str) -> list[str]:
    """A ``split`` profile of ``what`` as Markdown: the shares, then the top functions."""
    total = p["total"] or 1.0

    def share(x: float) -> str:
        return f"{x:.2f} s ({100 * x / total:.0f}%)"

    lines = [
        f"Profile of {what} (cProfile, {p['total']:.2f} s in all): clingo grounding "
        f"{share(p['ground'])}, Python called back while grounding "
        f"{share(p['callbacks'])}, clingo solving "
        f"{share(p['solve'])}, clingo parsing {share(p['add'])}, clingo's Python API "
        f"(reading atoms and symbols one at a time) {share(p.get('api', 0.0))}, the "
        f"assistant's own Python {share(p['python'])}. Most time of their own:",
        "",
    ]
    lines += [f"{i}. {line}" for i, line in enumerate(p["top"], start=1)]
    return lines


def bound(p: dict[str, Any]) -> str:
    """What bounds a measurement, from its ``split`` profile."""
    parts = {
        "grounding (the size of the ground program)": p["ground"],
        "Python called back while grounding": p["callbacks"],
        "solving": p["solve"],
        "clingo parsing the program text": p["add"],
        "Python overhead: reading atoms and symbols through clingo's Python API": p.get("api", 0.0),
        "Python overhead: the assistant's own Python": p["python"],
    }
    top = max(parts, key=lambda k: parts[k])
    return f"bounded by {top}: {100 * parts[top] / (p['total'] or 1):.0f}% of the profile"
