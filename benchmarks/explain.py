"""Benchmark of issue 3: the cost of explanations, against bare clingo and xclingo 2.

Run as ``.venv/bin/python benchmarks/explain.py`` (``--quick``: the paper and
1,000 agents, 3 runs).  For the paper scenario and the paper's network scaled to
1,000 and 10,000 agents (``benchmarks/common.py``) it prints, with medians of a
few runs:

- bare: clingo alone doing the ground calls the session's reasoner did for the
  report, recorded from the assistant's own run (``common.recorder``: the same
  parts with the same arguments, the same facts: the manager's and the route
  planner's proposals), on a fresh ``Control``, then one solve, reading only the
  decision atoms (``common.BareCalls``, as ``benchmarks/bench.py`` does);
- the assistant end to end: ``Session.handle("UATM 1, the corridor from vp2 to
  vp3 is congested.")`` from the manager of vp3 (a fresh session each run; the
  scenario is loaded and the grammar built before the clock starts);
- the two again, taken in turns in one process (``child_paired``): the
  support's ratio is the median of each handle's time over the bare run's just
  before it, so that the machine's speed drifting between processes does not
  move it;
- one explanation of a relayed agent's reroute after solving
  (``session.explainer(...).why(rerouted(1, A))``): the first call in the process
  (in as many processes as there are runs)
  (the session makes its explainer then; the encodings' rules are read before
  the clock starts, once per process, as the grammar is built), the second (the
  session's explainer, which it keeps while nothing is grounded, and another
  relayed agent: what the session's next ``Why`` question costs), and the second
  agent's again on the same explainer;
- every reroute explained: ``why_each`` over the rerouted agents on one
  explainer (an agent interchangeable with one explained before gets that
  explanation renamed, ``assistant/explain/symmetry.py``; the row says how many were
  searched for);
- xclingo 2 explaining ``detour_request(A, 2)`` of the same relayed agent, and
  every ``detour_request``, on the paper's Code 7 scaled the same way, with trace
  annotations (a subprocess, stopped after 120 s).

Peak memory is the peak resident set size of the process that did the
measurement (``resource.getrusage``: each measurement runs in its own child
process; for xclingo, the xclingo process); for explanations, the peak of their
own Python allocations (``tracemalloc``, a separate untimed run) is given too.
Ratios are against the bare solve of the same run.  Where a target of the issue
is missed, a cProfile of that measurement names the five functions with most time
of their own.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import inspect
import os
import platform
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (  # noqa: E402
    RELAYED_WAYPOINTS,
    ROOT,
    BareCalls,
    Children,
    Outcome,
    bare_child,
    loaded_scenario,
    paper_scenario,
    peak_rss_mb,
    positions,
    recorder,
    repeat,
    rss_now_mb,
    run_child,
    run_children,
    save_calls,
)
from figures import median, ratio, seconds, spread, table, verdict  # noqa: E402
from profiles import stats_table, top_functions  # noqa: E402
from xclingo_support import child_plain, code7_program, run_xclingo  # noqa: E402

SENTENCE = "UATM 1, the corridor from vp2 to vp3 is congested."
SPEAKER = 3
#: The atoms of the decision, read by the bare baseline.
DECISIONS = frozenset({"rerouted", "direct", "relay", "unreachable", "unable", "refused"})
#: Profiles of "every reroute explained" cover the first this many reroutes.
PROFILED = 500
#: "Every reroute explained" stops after this many seconds (the rest projected).
EVERY_CAP = 300.0
#: xclingo runs are stopped after this many seconds.
XCLINGO_TIMEOUT = 120.0

#: The issue's targets.
SUPPORT_RATIO = 1.5  # explanation support: at most 1.5x the plain solve
ONE_EXPLANATION = 0.020  # one explanation after solving: under 20 ms
ALL_AT_10000 = 3.0  # every reroute at 10,000 agents: under 3 s
MEMORY_RATIO = 2.0  # peak memory under 2x the plain solve's


# ============================================================== child processes


def _session(scenario: str) -> tuple[Any, Callable[[], Any]]:
    """The loaded scenario and a factory of sessions of the manager of vp3."""
    from assistant.dialogue.session import Session

    loaded = loaded_scenario(scenario, SENTENCE, 600)  # the grammar built, the rules read
    return loaded, lambda: Session(loaded, speaker=SPEAKER, time_limit=600)


def _explainer_factory(session: Any) -> Callable[[], Any]:
    """``session.explainer`` over the session's state, whichever its signature:
    ``explainer(model)`` (the model solved here, before any clock starts) or
    ``explainer()``."""
    params = inspect.signature(session.explainer).parameters
    if "model" in params:
        model = session.state_model()
        return lambda: session.explainer(model)
    return lambda: session.explainer()


def child_assistant(scenario: str, runs: int, calls_out: str) -> dict[str, Any]:
    """``Session.handle`` of the report, a fresh session per run; the ground
    calls of the last run are written to ``calls_out`` for the bare baseline."""
    began = time.perf_counter()
    _, new_session = _session(scenario)
    load = time.perf_counter() - began
    start_rss = rss_now_mb()
    times: list[float] = []
    reply: Any = None
    log = recorder()
    for _ in range(runs):
        session = None
        gc.collect()
        session = new_session()
        log.clear()
        t0 = time.perf_counter()
        reply = session.handle(SENTENCE)
        times.append(time.perf_counter() - t0)
    assert reply is not None and reply.ok, reply and reply.text
    save_calls(calls_out, scenario, list(log), sorted(DECISIONS))
    relayed = [r.agent for r in reply.reroutes if len(r.via) == 2]
    return {
        "times": times,
        "rss": peak_rss_mb(),
        "start_rss": start_rss,
        "load": load,
        "rerouted": len(reply.reroutes),
        "direct": len(reply.reroutes) - len(relayed),
        "relayed": relayed[:2],
        "n_relayed": len(relayed),
        "unreachable": len(reply.unreachable),
    }


def child_paired(scenario: str, calls: str, runs: int) -> dict[str, Any]:
    """Bare clingo and ``Session.handle`` taken in turns in one process, ``runs``
    of each: the ratio of a pair is not moved by the machine's speed drifting
    between the two measuring processes (on a shared VM it drifts by tens of
    per cent within minutes)."""
    _, new_session = _session(scenario)
    bare = BareCalls(calls)
    bare_times: list[float] = []
    handle_times: list[float] = []
    for _ in range(runs):
        gc.collect()
        bare_times.append(bare.once())
        session = new_session()
        gc.collect()
        t0 = time.perf_counter()
        reply = session.handle(SENTENCE)
        handle_times.append(time.perf_counter() - t0)
        assert reply.ok, reply.text
        session = None
    return {"bare": bare_times, "handle": handle_times}


def child_first(scenario: str) -> dict[str, Any]:
    """The first explanation of the process (a relayed agent's reroute), after
    the report: ``child_explain`` measures it once, this once more per process."""
    from clingo import Function, Number

    _, new_session = _session(scenario)
    session = new_session()
    reply = session.handle(SENTENCE)
    assert reply.ok
    relayed = [r.agent for r in reply.reroutes if len(r.via) == 2]
    factory = _explainer_factory(session)
    gc.collect()
    t0 = time.perf_counter()
    factory().why(Function("rerouted", [Number(1), Number(relayed[0])]))
    return {"first": time.perf_counter() - t0}


def child_explain(scenario: str, runs: int) -> dict[str, Any]:
    """Explanations after solving: first, second, every reroute."""
    from clingo import Function, Number

    _, new_session = _session(scenario)
    session = new_session()
    reply = session.handle(SENTENCE)
    assert reply.ok
    factory = _explainer_factory(session)
    relayed = [r.agent for r in reply.reroutes if len(r.via) == 2]
    rerouted = [r.agent for r in reply.reroutes]

    def atom(a: int) -> Any:
        return Function("rerouted", [Number(1), Number(a)])

    gc.collect()
    start_rss = rss_now_mb()
    t0 = time.perf_counter()
    expl = factory().why(atom(relayed[0]))
    first = time.perf_counter() - t0
    steps = len(expl.steps)
    second: list[float] = []
    same: list[float] = []
    ex = factory()
    ex.why(atom(relayed[0]))
    for i in range(runs):
        a = relayed[1 + i % (len(relayed) - 1)] if len(relayed) > 1 else relayed[0]
        t0 = time.perf_counter()
        factory().why(atom(a))
        second.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ex.why(atom(a))
        same.append(time.perf_counter() - t0)

    done = [len(rerouted)]

    searched = [0]

    def every() -> None:
        t0 = time.perf_counter()
        one = factory()
        for i, _ in enumerate(one.why_each(atom(a) for a in rerouted)):
            if time.perf_counter() - t0 > EVERY_CAP:
                done[0] = i + 1
                break
        searched[0] = one.searched

    gc.collect()
    every_times = repeat(every, runs, budget=60.0)
    if done[0] < len(rerouted):  # stopped: the time for all, projected
        every_times = [t * len(rerouted) / done[0] for t in every_times]
    rss = peak_rss_mb()
    # Python allocations of one explanation and of all of them (untimed).
    tracemalloc.start()
    factory().why(atom(relayed[0]))
    one_alloc = tracemalloc.get_traced_memory()[1] / (1 << 20)
    tracemalloc.reset_peak()
    all_alloc: float | None = None
    if median(every_times) < 20:
        every()
        all_alloc = tracemalloc.get_traced_memory()[1] / (1 << 20)
    tracemalloc.stop()
    return {
        "first": [first],
        "second": second,
        "same": same,
        "every": every_times,
        "every_done": done[0],
        "searched": searched[0],
        "steps": steps,
        "agent": relayed[0],
        "rerouted": len(rerouted),
        "rss": rss,
        "start_rss": start_rss,
        "one_alloc": one_alloc,
        "all_alloc": all_alloc,
    }


def child_xclingo(program: str, runs: int, budget: float) -> dict[str, Any]:
    """xclingo 2 (beside this Python) on ``program``: runs until ``runs`` or ``budget``
    seconds; each run is stopped after ``XCLINGO_TIMEOUT`` seconds."""
    exe = Path(sys.executable).with_name("xclingo")
    return run_xclingo(
        str(exe) if exe.exists() else "xclingo", program, runs, budget, XCLINGO_TIMEOUT
    )


def child_profile(kind: str, scenario: str) -> dict[str, Any]:
    """A cProfile of one measurement; the five functions with most time of their own."""
    from clingo import Function, Number

    _, new_session = _session(scenario)
    session = new_session()
    profiler = cProfile.Profile()
    if kind == "handle":
        profiler.enable()
        session.handle(SENTENCE)
        profiler.disable()
    else:
        reply = session.handle(SENTENCE)
        factory = _explainer_factory(session)
        relayed = [r.agent for r in reply.reroutes if len(r.via) == 2]
        rerouted = [r.agent for r in reply.reroutes]
        targets = {"first": relayed[:1], "second": relayed[-1:], "all": rerouted[:PROFILED]}
        if kind == "second":  # the process's first explanation is not profiled
            factory().why(Function("rerouted", [Number(1), Number(relayed[0])]))
        atoms = [Function("rerouted", [Number(1), Number(a)]) for a in targets[kind]]
        profiler.enable()
        ex = factory()
        if kind == "all":
            for _ in ex.why_each(atoms):
                pass
        else:
            for a in atoms:
                ex.why(a)
        profiler.disable()
    table = stats_table(profiler)
    return {"total": sum(row[2] for row in table.values()), "top": top_functions(table)}


CHILDREN: Children = {
    "bare": (bare_child, (str, int)),
    "assistant": (child_assistant, (str, int, str)),
    "explain": (child_explain, (str, int)),
    "first": (child_first, (str,)),
    "paired": (child_paired, (str, str, int)),
    "plain": (child_plain, (str, int)),
    "xclingo": (child_xclingo, (str, int, float)),
    "profile": (child_profile, (str, str)),
}


# ================================================================== the parent


def _versions() -> str:
    import importlib.metadata as md

    def version(name: str) -> str:
        try:
            return md.version(name)
        except md.PackageNotFoundError:
            return "not installed"

    return (
        f"Python {platform.python_version()}, clingo {version('clingo')}, "
        f"xclingo {version('xclingo')}, {os.cpu_count()} CPUs, {platform.machine()}"
    )


def _data(outcome: Outcome, what: str) -> dict[str, Any]:
    if outcome.data is None:
        raise SystemExit(f"{what} failed: {outcome.error}")
    return outcome.data


def _xclingo_cell(x: dict[str, Any] | None) -> tuple[str, float | None, str]:
    """(time cell, median, RSS cell) of an xclingo measurement."""
    if x is None:
        return ("skipped (not run)", None, "-")
    if x.get("error"):
        return (f"failed: {' '.join(x['error'])}", None, "-")
    if x.get("timeout"):
        return (f"skipped (> {XCLINGO_TIMEOUT:.0f} s)", None, f">= {x['rss']:.0f} MB")
    return (spread(x["times"]), median(x["times"]), f"{x['rss']:.0f} MB")


#: One line per tier: the targets, met or missed (printed at the end).
SUMMARY: list[str] = []


def bench_tier(name: str, n: int, runs: int, work: Path, xclingo: bool) -> list[str]:
    """Measure one tier; its printed lines (and a line of ``SUMMARY``)."""
    scenario = work / f"scenario{n}.lp"
    scenario.write_text(paper_scenario(n), encoding="utf-8")
    calls = work / f"calls{n}.json"

    a = _data(run_child(["assistant", str(scenario), str(runs), str(calls)]), "assistant")
    b = _data(run_child(["bare", str(calls), str(runs)]), "bare")
    pair = _data(run_child(["paired", str(scenario), str(calls), str(runs)]), "paired")
    e = _data(run_child(["explain", str(scenario), str(runs)]), "explain")
    for _ in range(runs - 1):  # the first explanation is once a process: more processes
        e["first"].append(_data(run_child(["first", str(scenario)]), "first")["first"])
    agent = e["agent"]
    assert positions(n)[agent - 1] in RELAYED_WAYPOINTS

    xc_one: dict[str, Any] | None = None
    xc_all: dict[str, Any] | None = None
    one = work / f"xclingo{n}_one.lp"
    one.write_text(code7_program(n, f"detour_request({agent},2)"), encoding="utf-8")
    plain = _data(run_child(["plain", str(one), str(runs)]), "plain clingo on Code 7")
    if xclingo:
        every = work / f"xclingo{n}_all.lp"
        every.write_text(code7_program(n, "detour_request(A,T)"), encoding="utf-8")
        x_runs = runs if n <= 1000 else 1
        for path, slot in ((one, "one"), (every, "all")):
            got = run_child(
                ["xclingo", str(path), str(x_runs), "60"], timeout=XCLINGO_TIMEOUT * (x_runs + 1)
            )
            result = got.data if got.data is not None else {"timeout": True, "rss": 0.0}
            if slot == "one":
                xc_one = result
            else:
                xc_all = result

    bare_t, bare_rss = median(b["times"]), b["rss"]
    with_t = median(a["times"])
    rows: list[list[str]] = []
    missed: list[str] = []

    def row(
        what: str,
        times: list[float] | None,
        rss: float | str | None,
        target: str,
        met: str,
        cell: str | None = None,
        value: float | None = None,
        versus: str | None = None,
    ) -> None:
        t = value if value is not None else (median(times) if times else None)
        rows.append(
            [
                what,
                cell if cell is not None else spread(times or []),
                versus if versus is not None else ratio(t, bare_t),
                f"{rss:.0f} MB" if isinstance(rss, float) else (rss or "-"),
                ratio(rss, bare_rss) if isinstance(rss, float) else "-",
                target,
                met,
            ]
        )

    row("bare clingo: ground+solve, decision atoms", b["times"], bare_rss, "(baseline)", "")
    # The support's verdict is that of the runs taken in turns with bare clingo
    # (each handle against the bare run just before it): see ``child_paired``.
    paired = median([h / b_ for h, b_ in zip(pair["handle"], pair["bare"])])
    support = verdict(paired, SUPPORT_RATIO)
    memory = verdict(a["rss"] / bare_rss, MEMORY_RATIO)
    row(
        "assistant end to end: handle(report)",
        a["times"],
        a["rss"],
        f"RSS < {MEMORY_RATIO:g}x",
        f"RSS {memory}",
    )
    row("  bare clingo, in turns with handle", pair["bare"], None, "", "", versus="(pairs)")
    row(
        "  handle, in turns with bare clingo",
        pair["handle"],
        None,
        f"<= {SUPPORT_RATIO}x bare",
        support,
        versus=f"{paired:.2f}x",  # the median of the pairs' ratios
    )
    if support != "met":
        missed.append("handle")
    first, second = median(e["first"]), median(e["second"])
    v_first, v_second = verdict(first, ONE_EXPLANATION), verdict(second, ONE_EXPLANATION)
    in_processes = spread(e["first"]).replace(" runs)", " processes)").replace("1 run", "1 process")
    row(
        f"why rerouted(1,{agent}): first call",
        e["first"],
        None,
        "< 20 ms",
        v_first,
        cell=in_processes,
    )
    row("why, second call (another agent)", e["second"], None, "< 20 ms", v_second)
    row("why, again on the same explainer", e["same"], None, "", "")
    if v_second != "met":
        missed.append("second")
    elif v_first != "met":
        missed.append("first")
    every_t = median(e["every"])
    target_all, v_all = "", ""
    if n >= 10_000:
        target_all, v_all = "< 3 s", verdict(every_t, ALL_AT_10000)
        if v_all != "met":
            missed.append("all")
    projected = e["every_done"] < e["rerouted"]
    label = f"every reroute explained ({e['rerouted']}; {e.get('searched', '?')} searched)"
    if projected:
        label += f", projected from {e['every_done']}"
    row(label, e["every"], None, target_all, v_all)
    row(
        "  explanations' process (peak RSS)",
        None,
        e["rss"],
        f"RSS < {MEMORY_RATIO:g}x",
        verdict(e["rss"] / bare_rss, MEMORY_RATIO),
        cell="",
    )
    row("clingo alone on Code 7 (xclingo's program)", plain["times"], plain["rss"], "", "")
    for label, x in (
        (f"xclingo 2: detour_request({agent},2)", xc_one),
        ("xclingo 2: every detour_request", xc_all),
    ):
        cell, t, rss_cell = _xclingo_cell(x)
        rss_val = x.get("rss") if x and not x.get("timeout") and not x.get("error") else rss_cell
        row(label, None, rss_val, "", "", cell=cell, value=t)

    out = [
        f"== {name}: {n:,} agents on vp1 -> vp2; {a['rerouted']} rerouted "
        f"({a['direct']} direct, {a['n_relayed']} relayed), {a['unreachable']} unreachable; "
        f"bare solve found {b['counts'].get('rerouted', 0)} rerouted",
        f"   (bare does the session's ground calls again, parts {', '.join(b['parts'])}, "
        "with the session's facts and the planner's proposals, then solves once)",
        f"   (load_scenario {seconds(a['load'])}, not in the figures; "
        f"process RSS before measuring: bare {b['start_rss']:.0f} MB, assistant "
        f"{a['start_rss']:.0f} MB, explanations {e['start_rss']:.0f} MB)",
        "",
    ]
    out += table(
        rows,
        ["measurement", "time: median (min-max)", "vs bare", "peak RSS", "vs bare", "target", ""],
    )
    alloc = f"{e['one_alloc']:.1f} MB for one"
    if e["all_alloc"] is not None:
        alloc += f", {e['all_alloc']:.1f} MB for every reroute"
    out.append(f"   explanation's own Python allocations at peak (tracemalloc): {alloc}")
    out.append(f"   explanation of agent {agent}: {e['steps']} steps")
    if xc_one and xc_one.get("tree_lines"):
        out.append(f"   xclingo's tree for agent {agent}: {xc_one['tree_lines']} lines")
    if xc_one and not xc_one.get("timeout") and not xc_one.get("error"):
        expl_path = with_t + second
        out.append(
            f"   xclingo one atom / (assistant handle + one explanation): "
            f"{median(xc_one['times']) / expl_path:.1f}x"
        )
    if xc_one and not xc_one.get("timeout") and not xc_one.get("error"):
        out.append(
            "   xclingo one atom / clingo alone on the same program: "
            f"{median(xc_one['times']) / median(plain['times']):.1f}x"
        )
    if xc_all and not xc_all.get("timeout") and not xc_all.get("error"):
        out.append(
            f"   xclingo every reroute / (assistant handle + every reroute explained): "
            f"{median(xc_all['times']) / (with_t + every_t):.1f}x"
        )
    v_memory = verdict(max(a["rss"], e["rss"]) / bare_rss, MEMORY_RATIO)
    SUMMARY.append(
        f"{n:>6,} agents: support <= {SUPPORT_RATIO}x: {support}; one explanation < 20 ms: "
        f"first {v_first}, second {v_second}"
        + (f"; every reroute < 3 s: {v_all}" if v_all else "")
        + f"; peak RSS < {MEMORY_RATIO:g}x: {v_memory}"
    )
    for kind in missed:
        prof = run_child(["profile", kind, str(scenario)])
        if prof.data is None:
            out.append(f"   profile of {kind}: failed ({prof.error})")
            continue
        what = {
            "handle": "handle(report)",
            "first": "the first explanation",
            "second": "the second explanation (another agent)",
            "all": f"every reroute explained (the first {PROFILED})",
        }[kind]
        out.append(f"   profile of {what} (cProfile, {prof.data['total']:.2f} s own time in all):")
        out += [f"     {i}. {line}" for i, line in enumerate(prof.data["top"], start=1)]
    return out + [""]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--child"]:
        return run_children(CHILDREN, args[1:])
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="paper and 1,000 agents, 3 runs")
    parser.add_argument("--runs", type=int, default=None, help="runs per measurement (5)")
    parser.add_argument("--no-xclingo", action="store_true", help="leave xclingo out")
    parser.add_argument(
        "--agents",
        default=None,
        help="the tiers, as numbers of agents (6: the paper's scenario); default 6,1000,10000",
    )
    opts = parser.parse_args(args)
    runs = opts.runs or (3 if opts.quick else 5)
    if opts.agents:
        counts = [int(x) for x in opts.agents.split(",")]
    else:
        counts = [6, 1000] + ([] if opts.quick else [10_000])
    tiers = [("paper" if n == 6 else "scaled", n) for n in counts]
    print("Explanations: the assistant against bare clingo and xclingo 2 (issue 3)")
    print(f"{_versions()}; {runs} runs a measurement; {time.strftime('%Y-%m-%d %H:%M')}")
    print(
        f'report: "{SENTENCE}" from the manager of vp{SPEAKER}; times are wall clock, '
        "peak RSS per measuring process"
    )
    print()
    began = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="uatm-bench-") as tmp:
        for name, n in tiers:
            for line in bench_tier(name, n, runs, Path(tmp), not opts.no_xclingo):
                print(line, flush=True)
    print("Targets (issue 3):")
    for line in SUMMARY:
        print(f"  {line}")
    print(f"total {time.perf_counter() - began:.0f} s (from {ROOT})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
