"""Benchmark of issue 8 ("Scale"): the assistant's cost on tiers of generated scenarios.

Run as ``make bench`` (or ``.venv/bin/python benchmarks/bench.py --out
BENCHMARKS.md``; ``--tiers paper,S --runs 1`` for a smoke run).  For each tier
(paper: ``encodings/scenarios/paper.lp``; S, M, L, XL: ``uatm scenario generate``,
seed 1, 3 steps, written to ``build/bench/``) it measures, as median and min-max of
``--runs`` runs (fewer where a measurement's time budget runs out, and then the
table says how many), wall time and peak RSS of:

- loading the scenario (``load_scenario``);
- a coverage question, ``Which agents are covered by UATM 1?``, on a fresh
  session (the first sentence: it grounds the scenario with the encodings), and the
  same question again on that session (it grounds only the new question);
- a congestion report with its reroutes, end to end from the English sentence to
  the reply (``Session.handle``; a fresh session of the manager of a vertiport,
  addressed to that manager's UATM, about the corridor most agents have ahead);
- one ``Why was agent N rerouted?`` for a relayed agent right after the report
  (the first, which builds the explainer), a further one for another agent, and
  every reroute explained (one ``Why`` sentence per rerouted agent);

and, as baselines in the same run: (a) bare clingo: a fresh ``Control`` doing the
ground calls the session's reasoner did, with the same facts (recorded from the
assistant's own run), then one solve, reading only the answer's atoms; (b) xclingo
2 explaining the same ``rerouted`` atom, and every one, on the same program
(the encodings' parts instantiated as the session grounded them, with the
scenario and the session's facts, a trace annotation per rule), in its own
virtual environment (``--xclingo``), stopped after 120 s; (c) the plain-Python
reference of ``tests/reference.py`` (its shortest paths by Dijkstra and its
coverage by an index: ``FastReference``; both checked against the original on the
paper and S tiers), whose answers are also compared with the assistant's.

Every measurement runs in a child process of its own (``common.run_child``), so
that its peak RSS is its own.  Then: a log-log least-squares fit of time and peak
RSS against agents over S..XL (the exponent), the issue's targets with ``met`` or
``missed by N x``, and for a missed target a cProfile of the measurement split
into clingo grounding, clingo solving, clingo parsing and Python.  Everything goes
to ``--out`` (Markdown) and a summary to standard output.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import heapq
import io
import json
import os
import platform
import pstats
import re
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import (  # noqa: E402
    ROOT,
    BareCalls,
    Calls,
    Outcome,
    children_peak_rss_mb,
    crossing,
    loglog_fit,
    median,
    peak_rss_mb,
    recorder,
    run_child,
    save_calls,
    seconds,
    verdict,
)
from explain import _short, child_plain  # noqa: E402

sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

# ======================================================================== tiers


@dataclass(frozen=True)
class Tier:
    """One size of scenario (``vertiports == 0``: the paper's own)."""

    name: str
    vertiports: int
    agents: int
    uatms: int
    steps: int = 3
    seed: int = 1

    @property
    def generated(self) -> bool:
        return self.vertiports > 0

    def command(self, output: Path) -> list[str]:
        return [
            "scenario",
            "generate",
            "--vertiports",
            str(self.vertiports),
            "--agents",
            str(self.agents),
            "--uatms",
            str(self.uatms),
            "--steps",
            str(self.steps),
            "--seed",
            str(self.seed),
            "-o",
            str(output),
        ]


TIERS = (
    Tier("paper", 0, 6, 3),
    Tier("S", 20, 100, 4),
    Tier("M", 100, 1_000, 8),
    Tier("L", 1_000, 10_000, 40),
    Tier("XL", 5_000, 100_000, 200),
)
#: The tiers of the fit (the paper's is not generated).
FITTED = ("S", "M", "L", "XL")
PAPER_SCENARIO = ROOT / "encodings" / "scenarios" / "paper.lp"
WORK = ROOT / "build" / "bench"

COVERAGE = "Which agents are covered by UATM 1?"
#: Each measurement stops repeating after this many seconds (at least one run).
BUDGET = 300.0
#: "Every reroute explained" stops after this many seconds (the rest projected).
EVERY_CAP = 300.0
#: xclingo runs are stopped after this many seconds, and their memory capped.
XCLINGO_TIMEOUT = 120.0
XCLINGO_MEMORY = 8 << 30
#: The original reference (exhaustive simple paths) is stopped after this long.
REFERENCE_TIMEOUT = 120.0

#: The issue's targets.
REPORT_RATIO = 1.5  # the report end to end on L: at most 1.5x bare clingo
REPORT_SECONDS = 2.0  # ... and under 2 s
REPORT_MEMORY = 1024.0  # ... and peak RSS under 1 GB
ONE_EXPLANATION = 0.020  # one explanation after solving: under 20 ms, tiers up to L
ALL_RATIO = 2.0  # all reroutes of L explained in under 2x the solve time
XCLINGO_SPEEDUP = 10.0  # the explanation path at least 10x faster than xclingo on L
EXPONENT = 1.1  # growth S..XL, time and memory
SECOND_RATIO = 0.10  # the second coverage question on L: under 10% of the first


def scenario_file(tier: Tier, work: Path) -> Path:
    """The tier's scenario file, generated by ``uatm scenario generate`` if missing."""
    if not tier.generated:
        return PAPER_SCENARIO
    path = work / f"{tier.name}.lp"
    wanted = " ".join(tier.command(path)[:-2])
    if path.exists():
        with path.open(encoding="utf-8") as f:
            if wanted in f.readline():
                return path
    work.mkdir(parents=True, exist_ok=True)
    uatm = Path(sys.executable).with_name("uatm")
    cmd = [str(uatm)] if uatm.exists() else [sys.executable, "-m", "assistant.interfaces.cli"]
    subprocess.run([*cmd, *tier.command(path)], check=True, cwd=ROOT, capture_output=True)
    return path


def tier_data(name: str) -> Any:
    """The tier's scenario as plain data (``GeneratedScenario``), for the reference."""
    from generator import generate_scenario, paper

    tier = next(t for t in TIERS if t.name == name)
    if not tier.generated:
        return paper()
    return generate_scenario(
        tier.seed,
        vertiports=tier.vertiports,
        agents=tier.agents,
        uatms=tier.uatms,
        steps=tier.steps,
    )


# ==================================================================== reference


def fast_reference_class() -> Any:
    """``FastReference``: ``tests/reference.py``'s ``Reference`` with the same
    answers and two plain-Python indexes instead of brute force: the UATMs
    covering each corridor's waypoints, and shortest paths by Dijkstra (from the
    target backwards, then the smallest next vertiport on a shortest path: fewest
    waypoints, then the smallest vertiport sequence), memoised.  Corridors with 0
    waypoints admit zero-length cycles, so there the original search is kept."""
    from reference import Reference

    class FastReference(Reference):
        def __init__(self, scenario: Any, interpretation: Any = None) -> None:
            super().__init__(scenario, interpretation)
            self._cover: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
            for u, v, m, lo, hi in scenario.covered:
                self._cover.setdefault((u, v), []).append((m, lo, hi))
            self._positive = all(n > 0 for n in self.wp.values())
            self._memo: dict[Any, dict[int, int]] = {}

        def coverers(self, agent: int) -> list[int]:
            u, v, p = self.positions[agent]
            return sorted({m for m, lo, hi in self._cover.get((u, v), ()) if lo <= p <= hi})

        def _distances(
            self, dst: int, closed: frozenset[tuple[int, int]], forbidden: frozenset[int]
        ) -> dict[int, int]:
            key = (dst, closed, forbidden)
            found = self._memo.get(key)
            if found is not None:
                return found
            back: dict[int, list[tuple[int, int]]] = {}
            for (a, b), n in self.wp.items():
                if (a, b) not in closed and a not in forbidden and b not in forbidden:
                    back.setdefault(b, []).append((a, n))
            dist = {dst: 0}
            queue = [(0, dst)]
            while queue:
                d, x = heapq.heappop(queue)
                if d > dist[x]:
                    continue
                for y, n in back.get(x, ()):
                    if d + n < dist.get(y, 1 << 60):
                        dist[y] = d + n
                        heapq.heappush(queue, (d + n, y))
            self._memo[key] = dist
            return dist

        def shortest(
            self,
            src: int,
            dst: int,
            closed: set[tuple[int, int]],
            forbidden: set[int] | None = None,
            through: int | None = None,
        ) -> list[int] | None:
            forbidden = forbidden or set()
            if through is not None or not self._positive:
                result: list[int] | None = super().shortest(src, dst, closed, forbidden, through)
                return result
            if src in forbidden or dst in forbidden:
                return None
            dist = self._distances(dst, frozenset(closed), frozenset(forbidden))
            if src not in dist:
                return None
            path = [src]
            while path[-1] != dst:
                x = path[-1]
                path.append(
                    min(
                        y
                        for (a, y), n in self.wp.items()
                        if a == x
                        and (a, y) not in closed
                        and y not in forbidden
                        and y in dist
                        and dist[y] + n == dist[x]
                    )
                )
            return path

    return FastReference


def plan_tier(name: str) -> dict[str, Any]:
    """The speaker, its UATM and the congested corridor of a tier's report.

    A manager may report only on a corridor that touches their vertiport
    (``encodings/authority.lp``), so the speaker is one end of the corridor, and
    speaks through the smallest UATM covering it.  Among the 50 corridors most
    agents have ahead (after their current one), the first, by most agents, that
    has an end some UATM covers and an agent another UATM than the speaker's
    covers (so that some are relayed); else the busiest with a covered end."""
    if name == "paper":
        return {"speaker": 3, "uatm": 1, "corridor": [2, 3], "flying": 6}
    data = tier_data(name)
    ref = fast_reference_class()(data)
    ahead: dict[tuple[int, int], list[int]] = {}
    for a in ref.active():
        for c in list(pairwise(ref.remaining(a)))[1:]:
            ahead.setdefault(c, []).append(a)
    speakers = set(data.speaker_candidates())
    best: tuple[tuple[bool, int, int, int], int, int, tuple[int, int]] | None = None
    for corridor in sorted(ahead, key=lambda c: (-len(ahead[c]), c))[:50]:
        covers = [ref.coverers(a) for a in ahead[corridor]]
        for vp in corridor:
            if vp not in speakers:
                continue
            m = ref.speaker_uatm(vp)
            direct = sum(1 for ms in covers if m in ms)
            relayed = sum(1 for ms in covers if ms and m not in ms)
            score = (relayed > 0, len(covers), direct, -vp)
            if best is None or score > best[0]:
                best = (score, vp, m, corridor)
    if best is None:
        raise RuntimeError("no corridor with agents ahead has an end a UATM covers")
    _, vp, m, corridor = best
    return {"speaker": vp, "uatm": m, "corridor": list(corridor), "flying": len(ref.active())}


def first_relayed(report: dict[str, Any]) -> int:
    """The first relayed agent of a report's reroutes (else the first rerouted)."""
    relayed = [r[0] for r in report["reroutes"] if len(r[3]) >= 2]
    return int((relayed or [r[0] for r in report["reroutes"]])[0])


def report_sentence(plan: dict[str, Any]) -> str:
    x, y = plan["corridor"]
    return f"UATM {plan['uatm']}, the corridor from vp{x} to vp{y} is congested."


# ============================================================== child processes


def _rss_now_mb() -> float:
    with open("/proc/self/statm", encoding="ascii") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / (1 << 20)


def warm_calls(path: str) -> str:
    """Where the calls of the report on a warm session go, beside the report's."""
    return path.replace("report-calls", "warm-calls")


def _loaded(scenario: str) -> Any:
    from assistant.language.parse import parse
    from assistant.world.scenario import load_scenario

    loaded = load_scenario(scenario, time_budget=3600)
    parse(COVERAGE)  # the grammar is built once per process
    try:  # and the encodings' rules for explanations (cached once per process)
        from assistant.world.reason import ENCODINGS
        from assistant.world.rules import load_program

        load_program(ENCODINGS)
    except (ImportError, TypeError):
        pass
    return loaded


def _session(loaded: Any, speaker: int) -> Any:
    from assistant.dialogue.session import Session

    return Session(loaded, speaker=speaker, time_limit=3600)


def _runs(runs: int, budget: float, once: Callable[[int], None]) -> int:
    """Call ``once(i)`` for i = 0, 1, ... until ``runs`` calls or ``budget`` seconds
    (at least one); the number of calls."""
    began = time.perf_counter()
    done = 0
    while done < runs and (done == 0 or time.perf_counter() - began < budget):
        gc.collect()
        once(done)
        done += 1
    return done


def child_load(scenario: str, runs: int, budget: float) -> dict[str, Any]:
    from assistant.world.scenario import load_scenario

    start = _rss_now_mb()
    times: list[float] = []
    facts: dict[str, int] = {}

    def once(_: int) -> None:
        t0 = time.perf_counter()
        loaded = load_scenario(scenario, time_budget=3600)
        times.append(time.perf_counter() - t0)
        facts["agents"] = len(loaded.agents)
        facts["vertiports"] = len(loaded.vertiports)
        facts["corridors"] = len(loaded.edges)
        facts["uatms"] = len(loaded.uatms)

    _runs(runs, budget, once)
    return {"times": times, "rss": peak_rss_mb(), "start_rss": start, **facts}


def child_coverage(
    scenario: str, speaker: int, runs: int, budget: float, calls_out: str
) -> dict[str, Any]:
    log = recorder()
    loaded = _loaded(scenario)
    start = _rss_now_mb()
    first: list[float] = []
    second: list[float] = []
    answer: list[int] = []
    calls: Calls = []

    def once(_: int) -> None:
        session = _session(loaded, speaker)
        log.clear()
        t0 = time.perf_counter()
        reply = session.handle(COVERAGE)
        first.append(time.perf_counter() - t0)
        calls[:] = log
        t0 = time.perf_counter()
        again = session.handle(COVERAGE)
        second.append(time.perf_counter() - t0)
        assert reply.ok and again.ok, reply.text
        answer[:] = sorted(reply.agents or ())

    _runs(runs, budget, once)
    save_calls(calls_out, scenario, calls, ["answer"])
    return {
        "first": first,
        "second": second,
        "rss": peak_rss_mb(),
        "start_rss": start,
        "agents": answer,
    }


def _reroutes(reply: Any) -> dict[str, Any]:
    data = reply.to_json()
    return {
        "ok": bool(data.get("ok")),
        "text": str(data.get("text", ""))[:300],
        "reroutes": [
            [r["agent"], r["step"], list(r["route"]), list(r["via"])]
            for r in data.get("reroutes") or []
        ],
        "unreachable": sorted(data.get("unreachable") or []),
        "unable": sorted(u["agent"] for u in data.get("unable") or []),
    }


def child_report(
    scenario: str, speaker: int, sentence: str, runs: int, budget: float, calls_out: str
) -> dict[str, Any]:
    log = recorder()
    loaded = _loaded(scenario)
    start = _rss_now_mb()
    times: list[float] = []
    warm: list[float] = []
    got: dict[str, Any] = {}
    calls: Calls = []
    warmed: Calls = []
    before = [0]

    def once(_: int) -> None:
        session = _session(loaded, speaker)
        log.clear()
        t0 = time.perf_counter()
        reply = session.handle(sentence)
        times.append(time.perf_counter() - t0)
        if not reply.ok or not reply.reroutes:
            raise RuntimeError(f"the report rerouted nobody: {reply.text[:300]}")
        calls[:] = log
        got.update(_reroutes(reply))
        # The same report on a session that has answered a question: the scenario
        # and the encodings' first parts are grounded already.
        session = _session(loaded, speaker)
        log.clear()
        session.handle(COVERAGE)
        before[0] = len(log)
        t0 = time.perf_counter()
        again = session.handle(sentence)
        warm.append(time.perf_counter() - t0)
        warmed[:] = log
        assert len(again.reroutes or ()) == len(reply.reroutes or ()), again.text

    _runs(runs, budget, once)
    read = ["rerouted", "direct", "relay", "unreachable"]
    save_calls(calls_out, scenario, calls, read)
    save_calls(warm_calls(calls_out), scenario, warmed, read, before[0])
    return {"times": times, "warm": warm, "rss": peak_rss_mb(), "start_rss": start, **got}


def child_explain(
    scenario: str, speaker: int, sentence: str, runs: int, budget: float
) -> dict[str, Any]:
    loaded = _loaded(scenario)
    start = _rss_now_mb()
    first: list[float] = []
    further: list[float] = []
    every: list[float] = []
    facts: dict[str, Any] = {}

    def why(session: Any, agent: int) -> float:
        t0 = time.perf_counter()
        reply = session.handle(f"Why was agent {agent} rerouted?")
        took = time.perf_counter() - t0
        if not reply.ok:
            raise RuntimeError(f"Why was agent {agent} rerouted? {reply.text[:200]}")
        facts.setdefault("steps", len(reply.extra.get("steps") or ()))
        return took

    def once(_: int) -> None:
        session = _session(loaded, speaker)
        reply = session.handle(sentence)
        rerouted = [r.agent for r in reply.reroutes or ()]
        relayed = [r.agent for r in reply.reroutes or () if len(r.via) >= 2]
        if not rerouted:
            raise RuntimeError(f"the report rerouted nobody: {reply.text[:200]}")
        order = relayed + [a for a in rerouted if a not in relayed]
        facts.update(agent=order[0], relayed=bool(relayed), rerouted=len(rerouted))
        gc.collect()
        total = why(session, order[0])
        first.append(total)
        if len(order) > 1:
            took = why(session, order[1])
            further.append(took)
            total += took
        done = min(2, len(order))
        began = time.perf_counter()
        for a in order[2:]:
            total += why(session, a)
            done += 1
            if time.perf_counter() - began > EVERY_CAP:
                break
        facts["every_done"] = done
        every.append(total * len(order) / done)  # projected when stopped

    _runs(runs, budget, once)
    return {
        "first": first,
        "further": further,
        "every": every,
        "rss": peak_rss_mb(),
        "start_rss": start,
        **facts,
    }


def child_bare(calls_file: str, runs: int, budget: float) -> dict[str, Any]:
    """The recorded ground calls again on a fresh control, one solve, the answer's
    atoms read (no parsing, no explanation support, no Python in between)."""
    bare = BareCalls(calls_file)
    if not bare.calls:
        return {"error": "no ground call was recorded"}
    start = _rss_now_mb()
    times: list[float] = []
    _runs(runs, budget, lambda _: times.append(bare.once()))
    return {
        "times": times,
        "rss": peak_rss_mb(),
        "start_rss": start,
        "counts": bare.counts,
        "atoms": bare.size,
        "calls": len(bare.calls) - bare.timed_from,
        "parts": bare.parts(),
    }


def child_bare_load(scenario: str, runs: int, budget: float) -> dict[str, Any]:
    """clingo alone on what loading grounds: the scenario and ``check.lp``."""
    import clingo

    from assistant.core.resources import encoding_path

    text = Path(scenario).read_text(encoding="utf-8")
    check = encoding_path("check.lp").read_text(encoding="utf-8")
    times: list[float] = []
    size = [0]

    def once(_: int) -> None:
        t0 = time.perf_counter()
        ctl = clingo.Control(["--warn=none", "--models=2"])
        ctl.add("base", [], text)
        ctl.add("check", [], check)
        ctl.ground([("base", []), ("check", [])])
        ctl.solve()
        times.append(time.perf_counter() - t0)
        size[0] = len(ctl.symbolic_atoms)

    _runs(runs, budget, once)
    return {"times": times, "rss": peak_rss_mb(), "atoms": size[0]}


def child_reference(
    name: str, speaker: int, x: int, y: int, runs: int, budget: float, original: bool
) -> dict[str, Any]:
    """The plain-Python reference: the coverage question and the report."""
    from reference import Reference

    Ref: Any = Reference if original else fast_reference_class()
    data = tier_data(name)
    start = _rss_now_mb()
    coverage: list[float] = []
    report: list[float] = []
    got: dict[str, Any] = {}

    def once(_: int) -> None:
        ref = Ref(data)
        t0 = time.perf_counter()
        covered = ref.covered(1)
        coverage.append(time.perf_counter() - t0)
        ref = Ref(data)
        t0 = time.perf_counter()
        result = ref.order(speaker, [("congested", x, y)])
        report.append(time.perf_counter() - t0)
        got.update(
            agents=sorted(covered),
            ok=result.ok,
            reroutes=[[r["agent"], r["step"], r["route"], r["via"]] for r in result.reroutes],
            unreachable=sorted(result.unreachable),
            unable=sorted(u["agent"] for u in result.unable),
        )

    _runs(runs, budget, once)
    return {"coverage": coverage, "report": report, "rss": peak_rss_mb(), "start_rss": start, **got}


def child_xclingo(exe: str, program: str, runs: int, budget: float) -> dict[str, Any]:
    """xclingo 2 on ``program`` (its own virtual environment), each run stopped after
    ``XCLINGO_TIMEOUT`` s; peak RSS is the largest of its runs'."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (XCLINGO_MEMORY, XCLINGO_MEMORY))

    times: list[float] = []
    lines = 0
    while len(times) < runs and (not times or sum(times) < budget):
        t0 = time.perf_counter()
        try:
            done = subprocess.run(
                [exe, "-n", "1", "1", program],
                capture_output=True,
                text=True,
                timeout=XCLINGO_TIMEOUT,
                check=False,
                preexec_fn=limit,
            )
        except subprocess.TimeoutExpired:
            return {"timeout": True, "rss": children_peak_rss_mb(), "times": times}
        times.append(time.perf_counter() - t0)
        if done.returncode != 0 or "ERROR" in done.stdout:
            tail = (done.stdout + done.stderr).strip().splitlines()[-1:]
            return {"error": tail or [f"exit {done.returncode}"], "rss": children_peak_rss_mb()}
        lines = sum(1 for line in done.stdout.splitlines() if "|__" in line)
    return {"times": times, "rss": children_peak_rss_mb(), "tree_lines": lines}


def child_profile(
    kind: str, scenario: str, speaker: int, sentence: str, agent: int
) -> dict[str, Any]:
    """A cProfile of one measurement, split into clingo grounding (less the Python
    callbacks clingo makes while grounding), clingo solving, clingo parsing and
    the rest (Python); and the five functions with most time of their own."""
    from assistant.world.scenario import load_scenario

    profiler = cProfile.Profile()
    if kind == "load":
        profiler.enable()
        load_scenario(scenario, time_budget=3600)
        profiler.disable()
    else:
        loaded = _loaded(scenario)
        session = _session(loaded, speaker)
        if kind == "report":
            profiler.enable()
            session.handle(sentence)
            profiler.disable()
        elif kind == "second":
            session.handle(COVERAGE)
            profiler.enable()
            session.handle(COVERAGE)
            profiler.disable()
        else:
            reply = session.handle(sentence)
            agents = [r.agent for r in reply.reroutes or ()]
            targets = [agent] if kind == "why" else agents
            profiler.enable()
            for a in targets:
                session.handle(f"Why was agent {a} rerouted?")
            profiler.disable()
    stats = pstats.Stats(profiler, stream=io.StringIO())
    table: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    total = sum(row[2] for row in table.values())

    def cumulative(test: Callable[[str, str], bool]) -> float:
        return float(sum(row[3] for (file, _, name), row in table.items() if test(file, name)))

    def clingo_method(*names: str) -> Callable[[str, str], bool]:
        return lambda file, name: name in names and "clingo" in file

    ground = cumulative(clingo_method("ground"))
    callbacks = cumulative(lambda file, name: name in ("output_atom", "output_term", "rule"))
    solve = cumulative(clingo_method("solve", "wait", "get")) if kind != "load" else 0.0
    if kind == "load":
        solve = cumulative(clingo_method("solve"))
    add = cumulative(clingo_method("add"))

    def in_clingo_api(file: str, name: str) -> bool:
        # clingo's Python wrapper and the C calls it makes through cffi
        return f"{os.sep}clingo{os.sep}" in file or "_clingo." in name or "_cffi_backend" in name

    api_own = float(sum(row[2] for (f, _, n), row in table.items() if in_clingo_api(f, n)))
    # what clingo's Python API took besides grounding, solving and parsing: reading
    # atoms and symbols one by one
    api = max(0.0, api_own - (ground - callbacks) - solve - add)
    rows = sorted(table.items(), key=lambda kv: -kv[1][2])
    top = []
    for (file, line, name), (_cc, calls, tottime, cumtime, _callers) in rows[:5]:
        where = f"{_short(file)}:{line}" if line else "built-in"
        top.append(
            f"`{name}` ({where}): {tottime:.2f} s own, {cumtime:.2f} s with callees, {calls} calls"
        )
    return {
        "total": total,
        "ground": ground - callbacks,
        "callbacks": callbacks,
        "solve": solve,
        "add": add,
        "api": api,
        "python": max(0.0, total - (ground - callbacks) - solve - add - api),
        "top": top,
    }


def run_as_child(argv: list[str]) -> int:
    kind, *a = argv
    if kind == "load":
        out = child_load(a[0], int(a[1]), float(a[2]))
    elif kind == "coverage":
        out = child_coverage(a[0], int(a[1]), int(a[2]), float(a[3]), a[4])
    elif kind == "report":
        out = child_report(a[0], int(a[1]), a[2], int(a[3]), float(a[4]), a[5])
    elif kind == "explain":
        out = child_explain(a[0], int(a[1]), a[2], int(a[3]), float(a[4]))
    elif kind == "bare":
        out = child_bare(a[0], int(a[1]), float(a[2]))
    elif kind == "bare_load":
        out = child_bare_load(a[0], int(a[1]), float(a[2]))
    elif kind == "reference":
        out = child_reference(
            a[0], int(a[1]), int(a[2]), int(a[3]), int(a[4]), float(a[5]), a[6] == "original"
        )
    elif kind == "xclingo":
        out = child_xclingo(a[0], a[1], int(a[2]), float(a[3]))
    elif kind == "plain":
        out = child_plain(a[0], int(a[1]))
    elif kind == "profile":
        out = child_profile(a[0], a[1], int(a[2]), a[3], int(a[4]))
    elif kind == "plan":
        out = plan_tier(a[0])
    else:
        raise SystemExit(f"unknown child {kind}")
    print(json.dumps(out))
    return 0


# ====================================================== xclingo's program


def xclingo_program(calls_file: str, show: str) -> str:
    """The program the session grounded, as one ``#program base``: the scenario,
    each part of the encodings instantiated as the recorded ground calls did (a
    part grounded twice with the same arguments once), the facts those calls
    added, a ``%!trace_rule`` label per rule (its head) and a ``%!trace`` per
    scenario predicate; ``show`` is the atom of ``%!show_trace``.  Anonymous
    variables of positive body literals are named (xclingo 2's support rules would
    be unsafe), directives left out."""
    import clingo
    import clingo.ast as cast

    from assistant.world.reason import ENCODINGS, encoding_text
    from assistant.world.scenario import VOCABULARY

    spec = json.loads(Path(calls_file).read_text(encoding="utf-8"))
    parts: dict[str, tuple[list[str], list[Any]]] = {}
    for name in ENCODINGS:
        current = ["base"]

        def take(node: Any, current: list[str] = current) -> None:
            if node.ast_type == cast.ASTType.Program:
                current[0] = node.name
                parts.setdefault(node.name, ([p.name for p in node.parameters], []))
            elif node.ast_type == cast.ASTType.Rule:
                parts.setdefault(current[0], ([], []))[1].append(node)

        cast.parse_string(encoding_text(name), take)

    class Instantiate(cast.Transformer):
        def __init__(self, values: dict[str, clingo.Symbol]) -> None:
            self.values = values

        def visit_Function(self, node: Any) -> Any:
            if not node.arguments and node.name in self.values:
                return cast.SymbolicTerm(node.location, self.values[node.name])
            return node.update(**self.visit_children(node))

        def visit_SymbolicTerm(self, node: Any) -> Any:
            sym = node.symbol
            if (
                sym.type == clingo.SymbolType.Function
                and not sym.arguments
                and sym.name in self.values
            ):
                return cast.SymbolicTerm(node.location, self.values[sym.name])
            return node

    class Anonymous(cast.Transformer):
        count = 0

        def visit_Variable(self, node: Any) -> Any:
            if node.name != "_":
                return node
            Anonymous.count += 1
            return cast.Variable(node.location, f"Anon{Anonymous.count}")

    variable = re.compile(r"\b([A-Z][A-Za-z0-9_']*)")
    lines = [Path(spec["scenario"]).read_text(encoding="utf-8"), "% the session's facts"]
    done: set[tuple[str, tuple[str, ...]]] = set()
    signatures: set[tuple[str, int]] = set(VOCABULARY)
    for called, facts in spec["calls"]:
        for fact in facts:
            lines.append(f"{fact}.")
            symbol = clingo.parse_term(fact)
            signatures.add((symbol.name, len(symbol.arguments)))
        for name, args in called:
            if (name, tuple(args)) in done or name not in parts:
                continue
            done.add((name, tuple(args)))
            params, rules = parts[name]
            values = {p: clingo.parse_term(v) for p, v in zip(params, args)}
            lines.append(f"% part {name}({', '.join(args)})")
            for rule in rules:
                rule = Instantiate(values)(rule)
                body = [
                    Anonymous()(lit)
                    if lit.ast_type == cast.ASTType.Literal and lit.sign == cast.Sign.NoSign
                    else lit
                    for lit in rule.body
                ]
                rule = rule.update(body=body)
                head = str(rule.head)
                if rule.body and head != "#false":
                    # A label names only variables that a positive body atom has
                    # as an argument (xclingo 2 carries no others: ``I`` of
                    # ``route(r, K, I+1, _)`` would make its label rule unsafe).
                    plain = _plain_variables(rule.body)
                    names = [n for n in variable.findall(head) if n in plain]
                    label = "".join(
                        ("%" if piece in plain else "_") if i % 2 else piece
                        for i, piece in enumerate(variable.split(head))
                    ).replace('"', "'")
                    lines.append(
                        "%!trace_rule {" + f'"{label}"' + "".join(f", {n}" for n in names) + "}."
                    )
                lines.append(f"{rule}")
    for name, arity in sorted(signatures):
        args = [f"X{i}" for i in range(arity)]
        atom = f"{name}({', '.join(args)})" if args else name
        label = f"{name}({','.join(['%'] * arity)})" if arity else name
        lines.append("%!trace {" + f'{atom}, "{label}"' + "".join(f", {a}" for a in args) + "}.")
    lines.append(f"%!show_trace {{{show}}}.")
    return "\n".join(lines) + "\n"


def _plain_variables(body: Sequence[Any]) -> set[str]:
    """The variables that are arguments (maybe inside a function term) of the
    positive body atoms of a rule."""
    import clingo.ast as cast

    found: set[str] = set()

    def walk(term: Any) -> None:
        if term.ast_type == cast.ASTType.Variable:
            found.add(term.name)
        elif term.ast_type == cast.ASTType.Function:
            for arg in term.arguments:
                walk(arg)

    for lit in body:
        if lit.ast_type == cast.ASTType.Literal and lit.sign == cast.Sign.NoSign:
            atom = lit.atom
            if atom.ast_type == cast.ASTType.SymbolicAtom:
                walk(atom.symbol)
    return found


# ================================================================== the parent


def versions(xclingo: str | None) -> str:
    """The machine and the versions measured."""
    import importlib.metadata as md

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            cpu = next(
                (ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), cpu
            )
        with open("/proc/meminfo", encoding="ascii") as f:
            memory = f"{int(f.readline().split()[1]) / (1 << 20):.0f} GB of memory"
    except OSError:
        memory = "memory unknown"
    x = "not run"
    if xclingo:

        def ask(cmd: list[str]) -> str:
            done = subprocess.run(cmd, capture_output=True, text=True, check=False)
            return (done.stdout.strip() or done.stderr.strip()).splitlines()[-1:][0]

        python = str(Path(xclingo).with_name("python"))
        inner = ask([python, "-c", "import clingo; print(clingo.__version__)"])
        x = f"{ask([xclingo, '--version'])} (with clingo {inner}, in `{Path(xclingo).parent.parent.name}`)"
    return (
        f"Python {platform.python_version()}, clingo {md.version('clingo')}, xclingo {x}; "
        f"{os.cpu_count()} CPUs ({cpu}), {memory}"
    )


@dataclass
class TierResult:
    """What one tier measured (each a child's JSON, or an error).  ``saved``: the
    measurements of an earlier run, reused (``--reuse``) except those asked for
    again (``--remeasure``)."""

    tier: Tier
    plan: dict[str, Any] = field(default_factory=dict)
    data: dict[str, dict[str, Any]] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    profiles: dict[str, dict[str, Any]] = field(default_factory=dict)
    saved: dict[str, Any] | None = None
    measured: str = ""  # when

    def get(self, kind: str) -> dict[str, Any] | None:
        return self.data.get(kind)

    def save(self, path: Path) -> None:
        """The measurements as JSON, to write the tables again without measuring."""
        keep: dict[str, Any] = {"plan": self.plan, "data": self.data, "errors": self.errors}
        keep["measured"] = self.measured or time.strftime("%Y-%m-%d %H:%M")
        path.write_text(json.dumps(keep, indent=1), encoding="utf-8")


def saved_result(path: Path) -> dict[str, Any] | None:
    try:
        found: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return found


def _child(
    result: TierResult, kind: str, args: Sequence[str], timeout: float | None = None
) -> dict[str, Any] | None:
    saved = result.saved
    if saved is not None and kind not in saved.get("remeasure", ()):
        if kind in saved["errors"]:
            result.errors[kind] = saved["errors"][kind]
        if kind not in saved["data"]:
            return None
        result.data[kind] = saved["data"][kind]
        return result.data[kind]
    began = time.perf_counter()
    print(f"  {result.tier.name}: {kind} ...", end="", flush=True, file=sys.stderr)
    got: Outcome = run_child([*args], timeout=timeout, script="bench.py")
    if got.data is None or "error" in got.data and kind not in ("xclingo", "xclingo_all"):
        message = got.error or str((got.data or {}).get("error"))
        result.errors[kind] = message
        print(f" failed ({message})", file=sys.stderr)
        return None
    result.data[kind] = got.data
    print(f" {time.perf_counter() - began:.0f} s", file=sys.stderr)
    return got.data


def bench_tier(tier: Tier, opts: argparse.Namespace, xclingo_exe: str | None) -> TierResult:
    """Every measurement of one tier."""
    result = TierResult(tier)
    work: Path = opts.work
    work.mkdir(parents=True, exist_ok=True)
    store = work / f"{tier.name}.results.json"
    if tier.name in opts.reuse:
        result.saved = saved_result(store)
        if result.saved is None:
            print(f"  {tier.name}: nothing saved in {store}: measuring", file=sys.stderr)
        else:
            result.saved["remeasure"] = opts.remeasure
            result.measured = str(result.saved.get("measured", ""))
            if "machine" in result.saved["data"] and "machine" not in opts.remeasure:
                result.data["machine"] = result.saved["data"]["machine"]
    began = os.getloadavg()[0]
    try:
        return _bench_tier(result, tier, opts, xclingo_exe, work)
    finally:
        if "machine" not in result.data:
            result.data["machine"] = {"load_start": began, "load_end": os.getloadavg()[0]}
        result.save(store)


def _bench_tier(
    result: TierResult, tier: Tier, opts: argparse.Namespace, xclingo_exe: str | None, work: Path
) -> TierResult:
    path = scenario_file(tier, work)
    runs, budget = str(opts.runs), str(opts.budget)
    plan = _child(result, "plan", ["plan", tier.name])
    if plan is None:
        return result
    result.plan = plan
    speaker = str(plan["speaker"])
    sentence = report_sentence(plan)
    x, y = plan["corridor"]
    stem = work / f"{tier.name}"
    _child(result, "load", ["load", str(path), runs, budget])
    _child(result, "bare_load", ["bare_load", str(path), runs, budget])
    cov_calls, rep_calls = f"{stem}.coverage-calls.json", f"{stem}.report-calls.json"
    if _child(result, "coverage", ["coverage", str(path), speaker, runs, budget, cov_calls]):
        _child(result, "bare_coverage", ["bare", cov_calls, runs, budget])
    report = _child(
        result, "report", ["report", str(path), speaker, sentence, runs, budget, rep_calls]
    )
    if report:
        _child(result, "bare", ["bare", rep_calls, runs, budget])
        _child(result, "bare_warm", ["bare", warm_calls(rep_calls), runs, budget])
    _child(result, "explain", ["explain", str(path), speaker, sentence, runs, budget])
    ref_args = [tier.name, speaker, str(x), str(y), runs, budget]
    _child(result, "reference", ["reference", *ref_args, "fast"])
    if tier.name in opts.original_reference:
        _child(
            result,
            "reference_original",
            ["reference", *ref_args[:4], "1", budget, "original"],
            timeout=REFERENCE_TIMEOUT,
        )
    if report and report.get("reroutes"):
        agent = first_relayed(report)
        result.plan["agent"] = agent
        one = work / f"{tier.name}.xclingo-one.lp"
        every = work / f"{tier.name}.xclingo-all.lp"
        one.write_text(xclingo_program(rep_calls, f"rerouted(1,{agent})"), encoding="utf-8")
        every.write_text(xclingo_program(rep_calls, "rerouted(1,A)"), encoding="utf-8")
        _child(result, "plain", ["plain", str(one), runs])
        if xclingo_exe is None:
            result.notes.append("xclingo 2 was not run (`--no-xclingo` or not installed)")
        elif opts.xclingo_skip:
            result.notes.append(
                f"xclingo 2 skipped: it exceeded {XCLINGO_TIMEOUT:.0f} s on the tier "
                f"{opts.xclingo_skip}"
            )
        else:
            x_runs = runs if tier.agents <= 1000 else "1"
            timeout = XCLINGO_TIMEOUT * (int(x_runs) + 1) + 30
            for kind, program in (("xclingo", one), ("xclingo_all", every)):
                got = _child(
                    result, kind, ["xclingo", xclingo_exe, str(program), x_runs, "120"], timeout
                )
                if got is None or got.get("timeout"):
                    opts.xclingo_skip = opts.xclingo_skip or tier.name
                    if got is None:
                        result.data[kind] = {"timeout": True, "rss": None, "times": []}
    return result


# --- figures ------------------------------------------------------------------


def _k(d: dict[str, Any] | None, key: str) -> Any:
    """``d[key]``, or None without ``d``."""
    return d.get(key) if d else None


def _t(d: dict[str, Any] | None, key: str) -> float | None:
    if not d or not d.get(key):
        return None
    return float(median(d[key]))


def cell(times: Sequence[float] | None) -> str:
    """``median (min-max, n runs)``; ``n runs`` said only when fewer than asked."""
    if not times:
        return "-"
    if len(times) == 1:
        return f"{seconds(times[0])} (1 run)"
    return (
        f"{seconds(median(times))} ({seconds(min(times))}-{seconds(max(times))}, {len(times)} runs)"
    )


def mb(x: float | None) -> str:
    return "-" if x is None else f"{x:,.0f} MB"


def x_of(value: float | None, base: float | None) -> str:
    if value is None or not base:
        return "-"
    r = value / base
    return f"{r:.2f}x" if r < 100 else f"{r:,.0f}x"


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return out


def xclingo_cell(x: dict[str, Any] | None, skipped: str | None) -> tuple[str, float | None]:
    if x is None:
        return (skipped or "not run", None)
    if x.get("error"):
        return (f"failed: {' '.join(x['error'])[:80]}", None)
    if x.get("timeout"):
        return (f"skipped: > {XCLINGO_TIMEOUT:.0f} s", None)
    return (cell(x["times"]), float(median(x["times"])))


def measurement_rows(r: TierResult, opts: argparse.Namespace) -> list[list[str]]:
    """The rows of a tier's table: measurement, time, peak RSS, vs bare, vs xclingo,
    vs reference."""
    d = r.data
    bare, bare_load, bare_cov = d.get("bare"), d.get("bare_load"), d.get("bare_coverage")
    ref = d.get("reference")
    x_one, x_all = d.get("xclingo"), d.get("xclingo_all")
    skipped = next((n for n in r.notes if n.startswith("xclingo")), None)
    _, x1 = xclingo_cell(x_one, skipped)
    _, xa = xclingo_cell(x_all, skipped)
    rows: list[list[str]] = []

    def row(
        what: str,
        times: Sequence[float] | None,
        rss: float | None,
        base: float | None = None,
        xc: float | None = None,
        rf: float | None = None,
        failed: str | None = None,
    ) -> None:
        t = float(median(times)) if times else None
        if failed is not None and not times:
            rows.append([what, f"failed: {failed[:100]}", "-", "-", "-", "-"])
            return
        rows.append([what, cell(times), mb(rss), x_of(t, base), x_of(t, xc), x_of(t, rf)])

    load, cov, rep, ex = d.get("load"), d.get("coverage"), d.get("report"), d.get("explain")
    row(
        "load the scenario",
        _k(load, "times"),
        _k(load, "rss"),
        _t(bare_load, "times"),
        failed=r.errors.get("load"),
    )
    row(
        f"coverage: `{COVERAGE}` (fresh session)",
        _k(cov, "first"),
        _k(cov, "rss"),
        _t(bare_cov, "times"),
        rf=_t(ref, "coverage"),
        failed=r.errors.get("coverage"),
    )
    row("coverage again (same session)", _k(cov, "second"), None, _t(bare_cov, "times"))
    row(
        f"report end to end: `{report_sentence(r.plan)}`" if r.plan else "report end to end",
        _k(rep, "times"),
        _k(rep, "rss"),
        _t(bare, "times"),
        rf=_t(ref, "report"),
        failed=r.errors.get("report"),
    )
    row(
        "the report on a warm session (after the coverage question)",
        _k(rep, "warm"),
        None,
        _t(d.get("bare_warm"), "times"),
        rf=_t(ref, "report"),
    )
    who = (
        f"agent {ex['agent']}" + (" (relayed)" if ex.get("relayed") else " (direct)") if ex else "N"
    )
    row(
        f"`Why was {who} rerouted?` (first)",
        _k(ex, "first"),
        _k(ex, "rss"),
        _t(bare, "times"),
        x1,
        failed=r.errors.get("explain"),
    )
    row("a further `Why` (another agent)", _k(ex, "further"), None, _t(bare, "times"))
    n = ex["rerouted"] if ex else 0
    label = f"all {n} reroutes explained"
    if ex and ex.get("every_done", n) < n:
        label += f" (projected from {ex['every_done']})"
    row(label, _k(ex, "every"), None, _t(bare, "times"), xa)
    row(
        "bare clingo: the session's ground calls, one solve (report)",
        _k(bare, "times"),
        _k(bare, "rss"),
        _t(bare, "times"),
        failed=r.errors.get("bare"),
    )
    warm = d.get("bare_warm")
    row(
        "bare clingo: the report's ground calls on a warm control, one solve",
        _k(warm, "times"),
        None,
        _t(warm, "times"),
    )
    row(
        "bare clingo: the coverage question",
        _k(bare_cov, "times"),
        _k(bare_cov, "rss"),
        _t(bare_cov, "times"),
    )
    row(
        "bare clingo: scenario + check.lp (load)",
        _k(bare_load, "times"),
        _k(bare_load, "rss"),
        _t(bare_load, "times"),
    )
    c1, _ = xclingo_cell(x_one, skipped)
    ca, _ = xclingo_cell(x_all, skipped)
    agent = ex["agent"] if ex else "N"
    for label, c, x in (
        (f"xclingo 2: `rerouted(1,{agent})`", c1, x_one),
        ("xclingo 2: every `rerouted(1,A)`", ca, x_all),
    ):
        rss = x.get("rss") if x and not x.get("timeout") and not x.get("error") else None
        t = _t(x, "times") if x else None
        rows.append(
            [
                label,
                c,
                mb(rss),
                x_of(t, _t(bare, "times")),
                x_of(t, x1) if "every" not in label else x_of(t, xa),
                "-",
            ]
        )
    plain = d.get("plain")
    row(
        "clingo alone on xclingo's program",
        _k(plain, "times"),
        _k(plain, "rss"),
        _t(bare, "times"),
    )
    if ref:
        rows.append(
            [
                "reference (Python): coverage question",
                cell(ref["coverage"]),
                mb(ref["rss"]),
                x_of(_t(ref, "coverage"), _t(bare_cov, "times")),
                "-",
                "1.00x",
            ]
        )
        rows.append(
            [
                "reference (Python): report",
                cell(ref["report"]),
                "",
                x_of(_t(ref, "report"), _t(bare, "times")),
                "-",
                "1.00x",
            ]
        )
    orig = d.get("reference_original")
    if orig:
        rows.append(
            [
                "tests/reference.py as it is: report",
                cell(orig["report"]),
                mb(orig["rss"]),
                x_of(_t(orig, "report"), _t(bare, "times")),
                "-",
                x_of(_t(orig, "report"), _t(ref, "report")),
            ]
        )
    elif r.errors.get("reference_original"):
        rows.append(
            [
                "tests/reference.py as it is: report",
                f"failed or > {REFERENCE_TIMEOUT:.0f} s",
                "-",
                "-",
                "-",
                "-",
            ]
        )
    return rows


def agreement(r: TierResult) -> list[str]:
    """Do the assistant's answers equal the reference's?"""
    out: list[str] = []
    ref, cov, rep = r.get("reference"), r.get("coverage"), r.get("report")
    if ref and cov:
        same = ref["agents"] == cov["agents"]
        out.append(
            f"coverage of UATM 1: {len(cov['agents'])} agents; "
            + (
                "the same as the reference's"
                if same
                else f"the reference says {len(ref['agents'])} (they differ)"
            )
        )
    if ref and rep:
        mine = sorted(map(json.dumps, rep["reroutes"]))
        theirs = sorted(map(json.dumps, ref["reroutes"]))
        direct = sum(1 for x in rep["reroutes"] if len(x[3]) == 1)
        out.append(
            f"report: {len(rep['reroutes'])} rerouted ({direct} direct, "
            f"{len(rep['reroutes']) - direct} relayed), {len(rep['unreachable'])} unreachable, "
            f"{len(rep['unable'])} unable; "
            + (
                "reroutes, routes and relays the same as the reference's"
                if mine == theirs and rep["unreachable"] == ref["unreachable"]
                else f"the reference: {len(ref['reroutes'])} rerouted, {len(ref['unreachable'])} unreachable (they differ)"
            )
        )
    orig = r.get("reference_original")
    if ref and orig:
        same = orig["agents"] == ref["agents"] and orig["reroutes"] == ref["reroutes"]
        out.append(
            "FastReference and tests/reference.py: "
            + ("the same answers" if same else "DIFFERENT answers")
        )
    return out


@dataclass
class Fit:
    """A power law through one measurement over the fitted tiers."""

    label: str
    time: tuple[float, float] | None  # (k, c) of seconds = c * agents^k
    rss: tuple[float, float] | None  # (k, c) of MB = c * agents^k
    tiers: str

    @property
    def k_time(self) -> float | None:
        return self.time[0] if self.time else None

    @property
    def k_rss(self) -> float | None:
        return self.rss[0] if self.rss else None


def fits(results: Sequence[TierResult]) -> list[Fit]:
    """The log-log least-squares fits of time and peak RSS against agents over the
    fitted tiers (S..XL) that measured it."""
    fitted = [r for r in results if r.tier.name in FITTED]
    series: list[tuple[str, str, str, str | None]] = [
        ("load the scenario", "load", "times", "rss"),
        ("coverage (fresh session)", "coverage", "first", "rss"),
        ("coverage again", "coverage", "second", None),
        ("report end to end", "report", "times", "rss"),
        ("report on a warm session", "report", "warm", None),
        ("one `Why` (first)", "explain", "first", "rss"),
        ("a further `Why`", "explain", "further", None),
        ("all reroutes explained", "explain", "every", None),
        ("bare clingo (report)", "bare", "times", "rss"),
        ("reference (report)", "reference", "report", None),
    ]
    out = []
    for label, kind, key, rss_key in series:
        xs, ts, ms = [], [], []
        for r in fitted:
            d = r.get(kind)
            if d and d.get(key):
                xs.append(float(r.tier.agents))
                ts.append(float(median(d[key])))
                ms.append(float(d[rss_key]) if rss_key and d.get(rss_key) else 0.0)
        names = ", ".join(r.tier.name for r in fitted if (r.get(kind) or {}).get(key))
        time_fit = loglog_fit(xs, ts) if len(xs) >= 2 else None
        rss_fit = loglog_fit(xs, ms) if rss_key and len(xs) >= 2 else None
        out.append(Fit(label, time_fit, rss_fit, names))
    return out


def limits(fitted: Sequence[Fit]) -> list[str]:
    """Where the fits reach the issue's limits: the agents one machine serves."""
    by = {f.label: f for f in fitted}
    checks = [
        ("report end to end", "time", REPORT_SECONDS, "the report takes 2 s"),
        ("report end to end", "rss", REPORT_MEMORY, "its peak RSS reaches 1 GB"),
        (
            "report on a warm session",
            "time",
            REPORT_SECONDS,
            "the report on a warm session takes 2 s",
        ),
        ("one `Why` (first)", "time", ONE_EXPLANATION, "one explanation takes 20 ms"),
        ("all reroutes explained", "time", 60.0, "explaining every reroute takes a minute"),
    ]
    lines = []
    for label, which, limit, what in checks:
        f = by.get(label)
        law = (f.time if which == "time" else f.rss) if f else None
        n = crossing(law, limit)
        if law is None:
            continue
        k, c = law
        unit = "s" if which == "time" else "MB"
        if n is None:
            where = "never (it does not grow)"
        elif n < 100:
            where = "already on the smallest tier (S, 100 agents)"
        elif n > 1e9:
            where = "beyond a billion agents"
        else:
            where = f"at about {n:,.0f} agents"
        lines.append(f"- {what} {where} ({label}: {c:.3g} {unit} x agents^{k:.2f})")
    if lines:
        lines.insert(0, "Where the fitted laws reach the issue's limits on this machine:")
        lines.insert(1, "")
    return lines


def exponent_cell(k: float | None) -> str:
    return "-" if k is None else f"{k:.2f}"


@dataclass
class Target:
    """One of the issue's targets: what, measured, limit, verdict, profile kind."""

    what: str
    measured: str
    verdict: str
    profile: tuple[str, str] | None = None  # (tier, kind) to profile when missed


def targets(results: Sequence[TierResult], fitted: Sequence[Fit]) -> list[Target]:
    by = {r.tier.name: r for r in results}
    out: list[Target] = []
    big = by.get("L")
    if big:
        rep, bare, ex, cov = (
            big.get("report"),
            big.get("bare"),
            big.get("explain"),
            big.get("coverage"),
        )
        t, b = _t(rep, "times"), _t(bare, "times")
        out.append(
            Target(
                "L: report end to end at most 1.5x bare clingo",
                x_of(t, b),
                verdict(t / b if t and b else None, REPORT_RATIO),
                ("L", "report"),
            )
        )
        out.append(
            Target(
                "L: report end to end under 2 s",
                seconds(t),
                verdict(t, REPORT_SECONDS),
                ("L", "report"),
            )
        )
        rss = rep["rss"] if rep else None
        out.append(Target("L: report peak RSS under 1 GB", mb(rss), verdict(rss, REPORT_MEMORY)))
    for name in ("paper", "S", "M", "L"):
        r = by.get(name)
        if r is None:
            continue
        ex = r.get("explain")
        t = _t(ex, "first")
        f = _t(ex, "further")
        out.append(
            Target(
                f"{name}: one explanation after solving under 20 ms (the first `Why` after the report)",
                seconds(t) + (f"; a further one {seconds(f)}" if f is not None else ""),
                verdict(t, ONE_EXPLANATION),
                (name, "why"),
            )
        )
    if big:
        ex, bare = big.get("explain"), big.get("bare")
        e, b = _t(ex, "every"), _t(bare, "times")
        out.append(
            Target(
                "L: all reroutes explained in under 2x the solve time (bare clingo)",
                f"{seconds(e)} = {x_of(e, b)}",
                verdict(e / b if e and b else None, ALL_RATIO),
                ("L", "all"),
            )
        )
        x = big.get("xclingo")
        rep = big.get("report")
        path = (_t(rep, "times") or 0) + (_t(ex, "first") or 0) if rep and ex else None
        if x and not x.get("timeout") and not x.get("error") and path:
            speed = float(median(x["times"])) / path
            out.append(
                Target(
                    "L: the explanation path (report + one `Why`) at least 10x faster than xclingo 2",
                    f"{speed:.1f}x faster",
                    "met"
                    if speed >= XCLINGO_SPEEDUP
                    else f"missed by {XCLINGO_SPEEDUP / speed:.2f} x",
                )
            )
        elif path:
            lower = XCLINGO_TIMEOUT / path
            out.append(
                Target(
                    "L: the explanation path (report + one `Why`) at least 10x faster than xclingo 2",
                    f"xclingo > {XCLINGO_TIMEOUT:.0f} s (stopped): more than {lower:.0f}x faster",
                    "met" if lower >= XCLINGO_SPEEDUP else "not measured (xclingo stopped early)",
                )
            )
    growth = {
        "load the scenario": "load",
        "coverage (fresh session)": None,
        "report end to end": "report",
        "all reroutes explained": "all",
    }
    for fit in fitted:
        label, k_t, k_m, names = fit.label, fit.k_time, fit.k_rss, fit.tiers
        if label not in growth:
            continue
        kind = growth[label]
        out.append(
            Target(
                f"growth of {label}, time, S..XL: exponent at most 1.1",
                f"{exponent_cell(k_t)} ({names})",
                verdict(k_t, EXPONENT),
                ("XL", kind) if kind else None,
            )
        )
        if k_m is not None:
            out.append(
                Target(
                    f"growth of {label}, peak RSS, S..XL: exponent at most 1.1",
                    f"{exponent_cell(k_m)} ({names})",
                    verdict(k_m, EXPONENT),
                )
            )
    if big:
        cov = big.get("coverage")
        f, s = _t(cov, "first"), _t(cov, "second")
        out.append(
            Target(
                "L: the second coverage question under 10% of the first",
                f"{seconds(s)} / {seconds(f)} = {100 * s / f:.1f}%" if f and s else "-",
                verdict(s / f if f and s else None, SECOND_RATIO),
                ("L", "second"),
            )
        )
    return out


def profile_lines(p: dict[str, Any], what: str) -> list[str]:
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
    """What bounds a measurement, from its profile."""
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


def write_markdown(
    results: Sequence[TierResult], opts: argparse.Namespace, began: float, out: Path
) -> list[Target]:
    lines: list[str] = [
        "# Benchmarks",
        "",
        'Written by `make bench` (`benchmarks/bench.py`; issue 8, "Scale"): figures, not '
        "timed tests. Times are wall clock, median (min-max) of the runs; a cell says how "
        "many runs when it is not the number asked for. Peak RSS is that of the child "
        "process that made the measurement (its Python, clingo and the loaded scenario "
        "included). Ratios are of medians; `vs bare` is against bare clingo doing the same "
        "ground calls with the same facts (for a `Why`, against the report's bare solve), "
        "`vs xclingo` against xclingo 2 explaining the same atom(s), `vs reference` against "
        "the plain-Python reference of the same answer.",
        "",
        f"- Machine: {versions(opts.xclingo_exe)}; {time.strftime('%Y-%m-%d %H:%M')}; "
        f"{opts.runs} runs a measurement, each measurement stopped after {opts.budget:.0f} s "
        "(then fewer runs); other work may share the machine, so ratios mean more than times.",
        f"- Command: `benchmarks/bench.py {' '.join(sys.argv[1:])}`; total {time.perf_counter() - began:.0f} s.",
        "",
        "## Tiers",
        "",
    ]
    rows = []
    for r in results:
        t = r.tier
        load = r.get("load") or {}
        rep = r.get("report") or {}
        bare = r.get("bare") or {}
        direct = sum(1 for x in rep.get("reroutes", []) if len(x[3]) == 1)
        nrr = len(rep.get("reroutes", []))
        gen = (
            "`" + " ".join(["uatm", *t.command(Path(f"build/bench/{t.name}.lp"))]) + "`"
            if t.generated
            else "`encodings/scenarios/paper.lp`"
        )
        rows.append(
            [
                t.name,
                f"{load.get('agents', t.agents):,}",
                f"{load.get('vertiports', '-'):,}" if load else "-",
                f"{load.get('corridors', '-'):,}" if load else "-",
                str(load.get("uatms", "-")),
                f"vp{r.plan.get('speaker')} (UATM {r.plan.get('uatm')}), vp{r.plan['corridor'][0]} -> vp{r.plan['corridor'][1]}"
                if r.plan
                else "-",
                f"{nrr} ({direct} direct, {nrr - direct} relayed), {len(rep.get('unreachable', []))} unreachable"
                if rep
                else "-",
                f"{bare.get('atoms', 0):,}" if bare else "-",
                gen,
            ]
        )
    lines += md_table(
        [
            "tier",
            "agents",
            "vertiports",
            "corridors",
            "UATMs",
            "speaker, congested corridor",
            "rerouted",
            "ground atoms (report)",
            "scenario",
        ],
        rows,
    )
    lines += [""]
    for r in results:
        lines += [f"## Tier {r.tier.name}", ""]
        lines += md_table(
            ["measurement", "time", "peak RSS", "vs bare", "vs xclingo", "vs reference"],
            measurement_rows(r, opts),
        )
        lines.append("")
        notes = agreement(r) + r.notes
        machine = r.get("machine")
        if machine:
            notes.append(
                f"load average (1 minute) when the tier began and ended: "
                f"{machine['load_start']:.1f}, {machine['load_end']:.1f} on {os.cpu_count()} "
                "CPUs (above 1, other work shared the machine)"
            )
        if r.saved is not None:
            again = ", ".join(r.saved.get("remeasure", ())) or "nothing"
            notes.append(f"measured on {r.measured} (reused; measured again: {again})")
        bare_run = r.get("bare")
        if bare_run:
            notes.append(
                f"bare clingo makes the session's {bare_run['calls']} ground calls (of the parts "
                f"{', '.join(dict.fromkeys(bare_run['parts']))}), then one solve"
            )
        explained = r.get("explain")
        if explained:
            notes.append(
                f"the explanation of agent {explained['agent']} has "
                f"{explained.get('steps', '?')} steps"
            )
        covered = r.get("coverage")
        if covered:
            notes.append(f"process RSS after loading, before measuring: {mb(covered['start_rss'])}")
        for kind, message in r.errors.items():
            notes.append(f"{kind} failed: {message[:300]}")
        lines += [f"- {n}" for n in notes]
        lines.append("")
    fitted = fits(results)
    lines += [
        "## Growth",
        "",
        "Least-squares fit of log(median time) and log(peak RSS) against log(agents) over "
        "the tiers S..XL: the exponent k of cost ~ agents^k (1: linear; 0: constant). Peak "
        "RSS includes the interpreter, clingo and the grammar (about 40-60 MB), which "
        "flattens the small tiers.",
        "",
    ]
    lines += md_table(
        ["measurement", "time exponent", "peak RSS exponent", "tiers"],
        [[f.label, exponent_cell(f.k_time), exponent_cell(f.k_rss), f.tiers] for f in fitted],
    )
    lines += ["", *limits(fitted), ""]
    goals = targets(results, fitted)
    lines += ["## Targets", ""]
    lines += md_table(
        ["target", "measured", ""],
        [[g.what, g.measured, g.verdict] for g in goals],
    )
    lines.append("")
    profiled: set[tuple[str, str]] = set()
    missed = [g for g in goals if g.verdict.startswith("missed") and g.profile]
    if missed:
        lines += ["## What bounds the missed targets", ""]
    for g in missed:
        assert g.profile is not None
        tier_name, kind = g.profile
        found = next((x for x in results if x.tier.name == tier_name), None)
        if found is None or not found.plan:
            continue
        r = found
        if (tier_name, kind) not in profiled and not opts.no_profile:
            profiled.add((tier_name, kind))
            got = run_child(
                [
                    "profile",
                    kind,
                    str(scenario_file(r.tier, opts.work)),
                    str(r.plan["speaker"]),
                    report_sentence(r.plan),
                    str((r.get("explain") or {}).get("agent", 1)),
                ],
                script="bench.py",
            )
            if got.data is not None:
                r.profiles[kind] = got.data
            else:
                r.errors[f"profile {kind}"] = got.error or "failed"
        p = r.profiles.get(kind)
        lines += [f"### {g.what}: {g.verdict}", ""]
        if p is None:
            lines += ["(not profiled)", ""]
            continue
        what = {
            "report": f"the report on {tier_name}",
            "why": f"the first `Why` on {tier_name}",
            "all": f"every reroute explained on {tier_name}",
            "second": f"the second coverage question on {tier_name}",
            "load": f"loading {tier_name}",
        }[kind]
        lines += [bound(p) + ".", ""] + profile_lines(p, what) + [""]
    out.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    return goals


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--child"]:
        return run_as_child(args[1:])
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--tiers", default=",".join(t.name for t in TIERS), help="paper,S,M,L,XL")
    parser.add_argument("--runs", type=int, default=5, help="runs a measurement (5)")
    parser.add_argument("--budget", type=float, default=BUDGET, help="seconds a measurement (300)")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "BENCHMARKS.md", help="the Markdown file"
    )
    parser.add_argument("--work", type=Path, default=WORK, help="generated scenarios (build/bench)")
    parser.add_argument(
        "--xclingo",
        default=str(ROOT / ".venv-xclingo" / "bin" / "xclingo"),
        help="xclingo 2's executable",
    )
    parser.add_argument("--no-xclingo", action="store_true", help="leave xclingo 2 out")
    parser.add_argument("--no-profile", action="store_true", help="no profile of a missed target")
    parser.add_argument(
        "--reuse",
        default="",
        help="tiers whose measurements saved in --work (TIER.results.json) are reused",
    )
    parser.add_argument(
        "--remeasure",
        default="",
        help="with --reuse: measurements made again (load, coverage, report, explain, "
        "bare, bare_warm, bare_coverage, bare_load, reference, plain, xclingo, xclingo_all)",
    )
    parser.add_argument(
        "--original-reference",
        default="paper,S",
        help="tiers on which tests/reference.py itself runs too (paper,S)",
    )
    opts = parser.parse_args(args)
    names = [n.strip() for n in opts.tiers.split(",") if n.strip()]
    unknown = [n for n in names if n not in {t.name for t in TIERS}]
    if unknown:
        parser.error(f"unknown tier {', '.join(unknown)} (paper, S, M, L, XL)")
    opts.original_reference = set(opts.original_reference.split(","))
    opts.reuse = {n.strip() for n in opts.reuse.split(",") if n.strip()}
    opts.remeasure = [k.strip() for k in opts.remeasure.split(",") if k.strip()]
    opts.xclingo_skip = None
    xclingo = None if opts.no_xclingo or not Path(opts.xclingo).exists() else opts.xclingo
    opts.xclingo_exe = xclingo
    began = time.perf_counter()
    results = []
    for tier in TIERS:
        if tier.name in names:
            results.append(bench_tier(tier, opts, xclingo))
    goals = write_markdown(results, opts, began, opts.out)
    print(f"wrote {opts.out} in {time.perf_counter() - began:.0f} s")
    for g in goals:
        print(f"  {g.what}: {g.measured}: {g.verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
