"""Shared parts of the benchmarks: scaled paper scenarios, the bare baseline, child processes.

The paper's network scaled to N agents (``paper_scenario(n)``): the Common
Setting of ``encodings/scenarios/paper.lp`` with agents ``1..N``, each at a
random waypoint 1..20 of corridor vp1 -> vp2 (seeded), all flying vp1 -> vp2 ->
vp3 (the paper's Code 5 rules, bounds ``1 <= A, A <= N``), the paper's coverage
rules (xclingo's Code 7 over the same setting: ``xclingo_support.py``).

The bare baseline (``explain.py``, ``bench.py``): ``recorder`` records the ground
calls of a session's reasoner, ``save_calls`` writes them, ``BareCalls`` makes
them again with clingo alone (``bare_child``).

Every measurement runs in a child process (``run_child`` of ``explain.py`` or of
another benchmark script, whose ``--child`` goes to ``run_children``), so that
its peak resident set size (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) is its
own.  Figures and tables: ``figures.py``.
"""

from __future__ import annotations

import gc
import json
import os
import random
import re
import signal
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


def common_setting(n: int, text: str) -> str:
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
    text = common_setting(n, text)
    return text.replace("1 <= A, A <= 6", f"1 <= A, A <= {n}")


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
    on a fresh ``Control`` (the scenario and the encodings as program text, as the
    reasoner gives them to the grounder: ``encodings.encodings()``, each rule of an
    order part a part of its own, a part's statements given before the call that
    first grounds it; each call's facts through the backend, then its parts
    grounded), one solve, and the atoms of the predicates ``read`` counted
    (``counts``)."""

    def __init__(self, calls_file: str) -> None:
        import clingo

        from assistant.world.encodings import encodings

        spec = json.loads(Path(calls_file).read_text(encoding="utf-8"))
        self.spec = spec
        self.program = Path(spec["scenario"]).read_text(encoding="utf-8")
        self.encodings = encodings()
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
        added: set[str] = set()
        for i, (parts, facts) in enumerate(self.calls):
            if i == self.timed_from and i > 0:  # what came before the measured sentence
                ctl.solve()
                t0 = time.perf_counter()
            if facts:
                with ctl.backend() as backend:
                    for symbol in facts:
                        backend.add_rule([backend.add_atom(symbol)])
            self.encodings.give(ctl, (n for n, _ in parts), added)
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
        """The parts of the timed calls, as ``name(args)``; an order part's rules,
        each a part of its own (``order__5``: ``encodings.Encodings``), are not named."""
        return [
            f"{n}({', '.join(a)})" if a else n
            for parts, _ in self.spec["calls"][self.timed_from :]
            for n, a in parts
            if "__" not in n
        ]


def bare_child(calls_file: str, runs: int, budget: float = float("inf")) -> dict[str, Any]:
    """The child of a bare baseline: the recorded ground calls again on a fresh
    control, one solve, the answer's atoms read (no parsing, no explanation
    support, no Python in between), ``runs`` times or for ``budget`` seconds."""
    bare = BareCalls(calls_file)
    if not bare.calls:
        return {"error": "no ground call was recorded"}
    start = rss_now_mb()
    times: list[float] = []
    runs_within(runs, budget, lambda _: times.append(bare.once()))
    return {
        "times": times,
        "rss": peak_rss_mb(),
        "start_rss": start,
        "counts": bare.counts,
        "atoms": bare.size,
        "calls": len(bare.calls) - bare.timed_from,
        "parts": bare.parts(),
    }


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


class Runs:
    """A child's measurements: lists of seconds by name (``time``) and facts; the
    resident set size when it was made and at peak go in its ``result``."""

    def __init__(self, *names: str) -> None:
        self.start = rss_now_mb()
        self.times: dict[str, list[float]] = {name: [] for name in names}
        self.facts: dict[str, Any] = {}

    def time(self, name: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """``fn(*args, **kwargs)``, its wall time added to ``name``'s."""
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        self.times[name].append(time.perf_counter() - t0)
        return out

    def result(self) -> dict[str, Any]:
        return {**self.times, "rss": peak_rss_mb(), "start_rss": self.start, **self.facts}


def runs_within(runs: int, budget: float, once: Callable[[int], None]) -> int:
    """Call ``once(i)`` for i = 0, 1, ... until ``runs`` calls or ``budget`` seconds
    (at least one), each after a garbage collection; the number of calls."""
    began = time.perf_counter()
    done = 0
    while done < runs and (done == 0 or time.perf_counter() - began < budget):
        gc.collect()
        once(done)
        done += 1
    return done


def rss_now_mb() -> float:
    """The current resident set size, in MB (Linux)."""
    with open("/proc/self/statm", encoding="ascii") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / (1 << 20)


#: A benchmark's children: kind -> (function, a converter of each argument).
Children = dict[str, tuple[Callable[..., Any], Sequence[Callable[[str], Any]]]]


def run_children(children: Children, argv: Sequence[str]) -> int:
    """``--child KIND ARG...``: the function of ``KIND`` on the arguments (extra ones
    ignored, missing ones left to its defaults); its JSON on standard output."""
    kind, *args = argv
    if kind not in children:
        raise SystemExit(f"unknown child {kind}")
    fn, types = children[kind]
    print(json.dumps(fn(*(convert(a) for convert, a in zip(types, args)))))
    return 0


def loaded_scenario(scenario: str, sentence: str, time_budget: float) -> Any:
    """``load_scenario``, with the grammar built (by parsing ``sentence``) and the
    encodings' rules for explanations read, as they are once per process, before
    any clock starts."""
    from assistant.language.parse import parse
    from assistant.world.scenario import load_scenario

    loaded = load_scenario(scenario, time_budget=time_budget)
    parse(sentence)
    from assistant.language import parse as parsing

    kept = getattr(parsing._understand, "cache_clear", None)
    if kept is not None:  # the timed sentence is parsed, as a sentence said the first time
        kept()
    try:  # (the package before ``load_program`` has none)
        try:
            from assistant.world.encodings import ENCODINGS
        except ImportError:  # (before the encodings had a module of their own)
            from assistant.world.reason import ENCODINGS  # type: ignore[attr-defined,no-redef]
        from assistant.world.rules import load_program

        load_program(ENCODINGS)
    except (ImportError, TypeError):
        pass
    return loaded
