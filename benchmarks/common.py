"""Shared parts of the benchmarks: scaled paper scenarios, child processes, tables.

The paper's network scaled to N agents (``paper_scenario(n)``): the Common
Setting of ``encodings/scenarios/paper.lp`` with agents ``1..N``, each at a
random waypoint 1..20 of corridor vp1 -> vp2 (seeded), all flying vp1 -> vp2 ->
vp3 (the paper's Code 5 rules, bounds ``1 <= A, A <= N``), the paper's coverage
rules.  ``xclingo_program(n, atom)`` is the paper's own Code 7
(``tests/paper/code7_change_route_all.lp``) over the same Common Setting, its
bounds ``1 <= A, A <= 6`` changed to ``N``, with xclingo 2 trace annotations.

Every measurement runs in a child process (``run_child``, of ``explain.py`` or of
another benchmark script), so that its peak resident set size
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``) is its own.  ``loglog_fit`` is
the least-squares power law through measurements, ``crossing`` where it reaches
a limit (``bench.py``).
"""

from __future__ import annotations

import json
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PAPER_SCENARIO = ROOT / "encodings" / "scenarios" / "paper.lp"
PAPER_PROGRAMS = ROOT / "tests" / "paper"
#: The relayed agents' waypoints on vp1 -> vp2: UATM 1 covers 1..15, UATM 2 7..20.
RELAYED_WAYPOINTS = range(16, 21)


# --- Scenarios ------------------------------------------------------------------


def positions(n: int, seed: int = 1) -> list[int]:
    """The waypoint on vp1 -> vp2 of agents 1..n (the paper's own for n = 6)."""
    if n == 6:
        return [3, 7, 17, 12, 15, 19]
    rng = random.Random(seed)
    return [rng.randint(1, 20) for _ in range(n)]


def _common_setting(n: int, text: str) -> str:
    """The Common Setting with agents 1..n at ``positions(n)``."""
    locs = "".join(f"loc({a}, 1, 1, 2, {p}).\n" for a, p in enumerate(positions(n), start=1))
    text = re.sub(r"^loc\(.*\)\.\n", "", text, flags=re.MULTILINE)
    text = text.replace("agent(1..20).", f"agent(1..{max(n, 20)}).")
    return text.replace("cover(1, 1).", locs + "\ncover(1, 1).", 1)


def paper_scenario(n: int) -> str:
    """The assistant's scenario: ``paper.lp`` scaled to n agents (verbatim for 6)."""
    text = PAPER_SCENARIO.read_text(encoding="utf-8")
    if n == 6:
        return text
    text = _common_setting(n, text)
    return text.replace("1 <= A, A <= 6", f"1 <= A, A <= {n}")


#: xclingo labels for the rules of Code 7, by the head they derive.
_TRACES = {
    "plan(A, 1, 1, 2)": '"agent % plans vp1 -> vp2", A',
    "plan(A, 1, 2, 3)": '"agent % plans vp2 -> vp3", A',
    "source(A, U)": '"agent % starts at vp%", A, U',
    "target(A, V)": '"agent % heads to vp%", A, V',
    "plan(A, T+1, U, V)": '"agent % keeps vp% -> vp%", A, U, V',
    "plan(A, T+1, U1, V1)": '"agent % gets vp% -> vp%", A, U1, V1',
    "covered_agent(A, TM)": '"UATM % covers agent %", TM, A',
    "covered_by_uatm1(A)": '"agent % is covered by UATM 1", A',
    "uncovered_by_uatm1(A)": '"agent % is not covered by UATM 1 and flies to vp3", A',
    "covered(A, T, TM)": '"UATM % covers agent % at step %", TM, A, T',
    "detour_request(A, T+1)": '"agent % gets a detour request", A',
    "change_route(A, T)": '"agent % changes its route at step %", A, T',
}


def xclingo_program(n: int, show: str) -> str:
    """Code 7 with the Common Setting scaled to n agents, traced for xclingo 2;
    ``show`` is the atom pattern of ``%!show_trace`` (``detour_request(3,2)``)."""
    setting = _common_setting(n, (PAPER_PROGRAMS / "common_setting.lp").read_text("utf-8"))
    code7 = (PAPER_PROGRAMS / "code7_change_route_all.lp").read_text(encoding="utf-8")
    code7 = code7.replace("1 <= A, A <= 6", f"1 <= A, A <= {n}")
    # xclingo 2 cannot translate an anonymous variable in a positive body literal
    # (its support rules become unsafe): name the only one, which changes nothing.
    anonymous = "loc(A, T, 1, 2, _)"
    assert anonymous in code7
    code7 = code7.replace(anonymous, "loc(A, T, 1, 2, P0)")
    lines: list[str] = []
    for line in code7.splitlines():
        head = line.split(":-")[0].strip()
        if ":-" in line and head in _TRACES:
            lines.append(f"%!trace_rule {{{_TRACES[head]}}}.")
        lines.append(line)
    lines.append(
        '%!trace {loc(A, T, U, V, P), "agent % is at waypoint % of vp% -> vp%", A, P, U, V}.'
    )
    lines.append(f"%!show_trace {{{show}}}.")
    return setting + "\n" + "\n".join(lines) + "\n"


# --- The bare baseline: the session's own ground calls, recorded ---------------

#: Recorded ground calls: for each, its parts (name, arguments) and its facts, as
#: clingo symbols (``save_calls`` writes them as text).
Calls = list[tuple[list[tuple[str, list[Any]]], list[Any]]]


def recorder() -> Calls:
    """Record every ground call of the session's reasoner (its parts and facts):
    what the bare baseline does again, and the program xclingo gets."""
    from assistant.world import reason

    log: Calls = []
    original = reason.Reasoner._ground

    opening = reason.Reasoner._next_window
    windows: list[bool] = []

    def recording(self: Any, parts: Any, facts: Iterable[Any], ctl: Any = None) -> Any:
        given = list(facts)
        if not windows:  # (a new window's opening repeats what one control has)
            # The symbols themselves: they are written as text by ``save_calls``,
            # after the clock stops (writing tens of thousands costs a tenth of a second).
            log.append(([(n, list(args)) for n, args in parts], [f.symbol for f in given]))
        return original(self, parts, given, ctl)

    def window(self: Any) -> None:
        windows.append(True)
        try:
            opening(self)
        finally:
            windows.pop()

    reason.Reasoner._ground = recording  # type: ignore[method-assign]
    reason.Reasoner._next_window = window  # type: ignore[method-assign]
    return log


def save_calls(
    path: str, scenario: str, calls: Calls, read: Sequence[str], timed_from: int = 0
) -> None:
    """The recorded calls for the bare baseline, which times them from ``timed_from``
    on (the calls before it were made before the measured sentence)."""
    written = [
        ([(str(n), [str(a) for a in args]) for n, args in parts], [str(f) for f in facts])
        for parts, facts in calls
    ]
    spec = {"scenario": scenario, "calls": written, "read": list(read), "timed_from": timed_from}
    Path(path).write_text(json.dumps(spec), encoding="utf-8")


class BareCalls:
    """The bare baseline: the calls ``save_calls`` wrote, done again by clingo alone
    on a fresh ``Control`` (the scenario and the encodings as program text, each
    call's facts through the backend, then its parts grounded), one solve, and
    the atoms of the predicates ``read`` counted (``counts``)."""

    def __init__(self, calls_file: str) -> None:
        import clingo

        from assistant.world.reason import ENCODINGS, encoding_text

        spec = json.loads(Path(calls_file).read_text(encoding="utf-8"))
        self.spec = spec
        self.program = Path(spec["scenario"]).read_text(encoding="utf-8")
        self.encodings = [encoding_text(name) for name in ENCODINGS]
        self.calls = [
            (
                [(name, [clingo.parse_term(a) for a in args]) for name, args in parts],
                [clingo.parse_term(f) for f in facts],
            )
            for parts, facts in spec["calls"]
        ]
        self.read = frozenset(spec["read"])
        self.timed_from = int(spec.get("timed_from", 0))
        self.counts: dict[str, int] = {}
        self.size = 0

    def once(self) -> float:
        """One run; its seconds, from the call ``timed_from`` on."""
        import clingo

        t0 = time.perf_counter()
        ctl = clingo.Control(["--warn=none", "--models=1"])
        ctl.add("base", [], self.program)
        for text in self.encodings:
            ctl.add("base", [], text)
        for i, (parts, facts) in enumerate(self.calls):
            if i == self.timed_from and i > 0:  # what came before the measured sentence
                ctl.solve()
                t0 = time.perf_counter()
            if facts:
                with ctl.backend() as backend:
                    for symbol in facts:
                        backend.add_rule([backend.add_atom(symbol)])
            ctl.ground(parts)
        ctl.solve()
        self.counts = {}
        for sig in ctl.symbolic_atoms.signatures:
            if sig[0] in self.read:
                self.counts[sig[0]] = self.counts.get(sig[0], 0) + sum(
                    1 for a in ctl.symbolic_atoms.by_signature(*sig) if a.is_fact
                )
        elapsed = time.perf_counter() - t0
        self.size = len(ctl.symbolic_atoms)
        return elapsed

    def parts(self) -> list[str]:
        """The parts of the timed calls, as ``name(args)``."""
        return [
            f"{n}({', '.join(a)})" if a else n
            for parts, _ in self.spec["calls"][self.timed_from :]
            for n, a in parts
        ]


# --- Child processes ---------------------------------------------------------------


@dataclass
class Outcome:
    """What a child reported: its JSON, or why it has none."""

    data: dict[str, Any] | None
    wall: float
    error: str | None = None


def run_child(
    args: Sequence[str], timeout: float | None = None, script: str = "explain.py"
) -> Outcome:
    """Run ``python benchmarks/<script> --child ...`` (``explain.py`` unless told) in
    its own process group; its last standard-output line is JSON.  On timeout the
    whole group is killed."""
    began = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name(script)), "--child", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        cwd=ROOT,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return Outcome(None, time.perf_counter() - began, "timeout")
    wall = time.perf_counter() - began
    if proc.returncode != 0:
        tail = " ".join(err.strip().splitlines()[-1:]) or f"exit {proc.returncode}"
        return Outcome(None, wall, tail)
    last = out.strip().splitlines()[-1] if out.strip() else "{}"
    return Outcome(json.loads(last), wall)


def peak_rss_mb() -> float:
    """This process's peak resident set size so far, in MB."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def children_peak_rss_mb() -> float:
    """The largest peak RSS of the waited-for children of this process, in MB."""
    import resource

    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def repeat(fn: Callable[[], object], runs: int, budget: float = 60.0) -> list[float]:
    """Wall times of ``runs`` calls of ``fn`` (fewer when ``budget`` seconds are spent;
    at least one)."""
    times: list[float] = []
    spent = 0.0
    while len(times) < runs and (not times or spent < budget):
        began = time.perf_counter()
        fn()
        times.append(time.perf_counter() - began)
        spent += times[-1]
    return times


# --- Figures ------------------------------------------------------------------------


def median(times: Sequence[float]) -> float:
    return statistics.median(times)


def seconds(t: float | None) -> str:
    """A duration, to 3 significant figures, in ms below a second."""
    if t is None:
        return "-"
    if t < 1:
        return f"{t * 1000:.3g} ms"
    return f"{t:.3g} s"


def spread(times: Sequence[float]) -> str:
    """``median (min-max, n runs)``."""
    if not times:
        return "-"
    if len(times) == 1:
        return f"{seconds(times[0])} (1 run)"
    return (
        f"{seconds(median(times))} ({seconds(min(times))}-{seconds(max(times))}, {len(times)} runs)"
    )


def ratio(x: float | None, base: float | None) -> str:
    if x is None or not base:
        return "-"
    return f"{x / base:.2f}x"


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
    import math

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


def loglog_slope(xs: Sequence[float], ys: Sequence[float]) -> float | None:
    """The exponent k of y ~ x^k by ``loglog_fit``."""
    fit = loglog_fit(xs, ys)
    return None if fit is None else fit[0]


def crossing(fit: tuple[float, float] | None, y: float) -> float | None:
    """Where y = c * x^k reaches ``y`` (None if it never grows)."""
    if fit is None or fit[0] <= 0:
        return None
    k, c = fit
    return float((y / c) ** (1 / k))


def table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> list[str]:
    """A plain-text table, columns padded."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(r: Sequence[str]) -> str:
        return "  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip()

    return [line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)]
