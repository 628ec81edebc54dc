"""Figures of the benchmarks: medians, durations, ratios, verdicts, tables, fits.

``spread`` is a measurement's cell (median and min-max of its runs), ``verdict``
sets a figure against a target (``met`` or ``missed by N x``), ``table`` is a
plain-text table (printed), ``md_table`` a Markdown one (``BENCHMARKS.md``).
``loglog_fit`` is the least-squares power law through measurements, ``crossing``
where it reaches a limit and ``reaching`` says so (``bench.py``).  ``merged`` puts
the part of a Markdown file that a script writes between two markers, keeping the
rest, written by hand.
"""

from __future__ import annotations

import math
import re
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any


def median(times: Sequence[float]) -> float:
    return statistics.median(times)


def median_of(fn: Callable[[], Any], times: int) -> float:
    """The median seconds of ``times`` calls of ``fn``."""
    taken = []
    for _ in range(times):
        t = time.perf_counter()
        fn()
        taken.append(time.perf_counter() - t)
    return median(taken)


def alternated(
    names: Sequence[str],
    ways: tuple[str, str],
    runs: int,
    measure: Callable[[str, str], dict[str, float]],
) -> list[list[str]]:
    """A/B rows: ``measure(name, way)`` (figures in seconds, by what is measured)
    for each of ``names``, the two ``ways`` alternated run by run in this process
    so that the machine's drift falls on both; a row per name and figure: the
    name, the figure, each way's median in ms, and the second's ratio to the first."""
    rows = []
    for name in names:
        got: dict[str, list[dict[str, float]]] = {way: [] for way in ways}
        for k in range(runs):
            for way in ways if k % 2 == 0 else ways[::-1]:
                got[way].append(measure(name, way))
        for what in got[ways[1]][0]:
            a, b = (median([r[what] for r in got[way]]) for way in ways)
            rows.append([name, what, f"{1e3 * a:.3f}", f"{1e3 * b:.3f}", f"{b / a:.2f}x"])
    return rows


def seconds(t: float | None) -> str:
    """A duration, to 3 significant figures, in ms below a second."""
    if t is None:
        return "-"
    if t < 1:
        return f"{t * 1000:.3g} ms"
    return f"{t:.3g} s"


def spread(times: Sequence[float] | None) -> str:
    """``median (min-max, n runs)``."""
    if not times:
        return "-"
    if len(times) == 1:
        return f"{seconds(times[0])} (1 run)"
    return (
        f"{seconds(median(times))} ({seconds(min(times))}-{seconds(max(times))}, {len(times)} runs)"
    )


def ratio(x: float | None, base: float | None) -> str:
    """``x / base`` to two decimals (``-`` without both)."""
    if x is None or not base:
        return "-"
    return f"{x / base:.2f}x"


def times_of(value: float | None, base: float | None) -> str:
    """``value / base`` as ``ratio`` does, with no decimals from 100x on."""
    if value is None or not base:
        return "-"
    r = value / base
    return f"{r:.2f}x" if r < 100 else f"{r:,.0f}x"


def mb(x: float | None) -> str:
    """Megabytes (``-`` without a figure)."""
    return "-" if x is None else f"{x:,.0f} MB"


def verdict(value: float | None, limit: float) -> str:
    """``met`` when ``value <= limit``, else ``missed by N x`` (value / limit)."""
    if value is None:
        return "not measured"
    if value <= limit:
        return "met"
    times = value / limit
    return f"missed by {times:.2f} x" if times < 10 else f"missed by {times:.0f} x"


def loglog_fit(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float] | None:
    """The least-squares line through (log x, log y): (k, c) of y = c * x^k (None
    with fewer than two points or a non-positive value)."""
    points = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(points) < 2 or len(points) < len(xs):
        return None
    mx = sum(p[0] for p in points) / len(points)
    my = sum(p[1] for p in points) / len(points)
    sxx = sum((p[0] - mx) ** 2 for p in points)
    if sxx == 0:
        return None
    k = sum((p[0] - mx) * (p[1] - my) for p in points) / sxx
    return k, math.exp(my - k * mx)


def crossing(fit: tuple[float, float] | None, y: float) -> float | None:
    """Where y = c * x^k reaches ``y`` (None if it never grows)."""
    if fit is None or fit[0] <= 0:
        return None
    k, c = fit
    return float((y / c) ** (1 / k))


def reaching(n: float | None) -> str:
    """Where a law reaches a limit, ``n`` agents by ``crossing``, in words."""
    if n is None:
        return "never (it does not grow)"
    if n < 100:
        return "already on the smallest tier (S, 100 agents)"
    if n > 1e9:
        return "beyond a billion agents"
    return f"at about {n:,.0f} agents"


def table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> list[str]:
    """A plain-text table, columns padded."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(r: Sequence[str]) -> str:
        return "  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip()

    return [line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)]


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return out


def merged(old: str | None, generated: str, begin: str, end: str, written: re.Pattern[str]) -> str:
    """The Markdown file ``old`` with its generated part replaced by ``generated``
    (both markers kept around it): the text between ``begin`` and ``end``, or
    without both, the text up to the first section heading (``## ...``) that
    ``written`` does not match, the generator's own.  The rest, written by hand, is
    kept; without ``old`` there is nothing else."""
    block = f"{begin}\n{generated.rstrip()}\n\n{end}"
    if not old:
        return block + "\n"
    first, last = old.find(begin), old.find(end)
    if 0 <= first < last:
        return old[:first] + block + old[last + len(end) :]
    headings = re.finditer(r"^## .*$", old, re.MULTILINE)
    hand = next((m.start() for m in headings if not written.match(m[0])), None)
    return block + "\n" if hand is None else f"{block}\n\n{old[hand:]}"
