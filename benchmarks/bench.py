"""Benchmark of issue 8 ("Scale"): the assistant's cost on tiers of generated scenarios.

Run as ``make bench`` (or ``.venv/bin/python benchmarks/bench.py --out
BENCHMARKS.md``; ``--tiers paper,S --runs 1`` for a smoke run).  For each tier
(``tiers.py``: paper, S, M, L, XL) it measures, as median and min-max of ``--runs``
runs (fewer where a measurement's time budget runs out), wall time and peak RSS,
each in a child process of its own (``common.run_child``): loading the scenario;
a coverage question on a fresh session and again on that session; the congestion
report end to end (``Session.handle``), fresh and on a warm session; the first
``Why was agent N rerouted?`` after it, a further one and one per rerouted agent.
Beside them: bare clingo doing the session's recorded ground calls
(``common.BareCalls``), xclingo 2 on the program the session grounded
(``xclingo_support.py``, its own virtual environment: ``--xclingo``) and the
plain-Python reference (``FastReference`` of ``tiers.py``, checked against
``tests/reference.py`` on the paper and S tiers).  Then a log-log fit of time and
peak RSS against agents over S..XL, the issue's targets, and a cProfile of each
missed one (``profiles.py``).  ``benchmarks/README.md`` says more.

``--out`` gets the tables (Markdown) between ``<!-- bench.py: begin -->`` and
``<!-- bench.py: end -->``; the rest of the file, written by hand, is kept (without
the markers, the generated part is the text up to the first section heading this
script does not write).  A summary goes to standard output.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import json
import os
import platform
import re
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import tiers  # noqa: E402
from common import (  # noqa: E402
    ROOT,
    Calls,
    Children,
    Runs,
    bare_child,
    loaded_scenario,
    recorder,
    run_child,
    run_children,
    runs_within,
    save_calls,
)
from figures import (  # noqa: E402
    crossing,
    loglog_fit,
    mb,
    md_table,
    median,
    merged,
    reaching,
    seconds,
    spread,
    times_of,
    verdict,
)
from profiles import bound, profile_lines, split  # noqa: E402
from tiers import FITTED, TIERS, WORK, Tier, report_sentence, scenario_file  # noqa: E402
from xclingo_support import child_plain, run_xclingo, session_program  # noqa: E402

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

#: Where ``--out`` holds what this script writes; the rest of the file is kept.
BEGIN, END = "<!-- bench.py: begin -->", "<!-- bench.py: end -->"
#: The section headings this script writes (any other one is written by hand).
GENERATED = re.compile(r"## (Tiers|Tier \S+|Growth|Targets|What bounds the missed targets)\s*$")


# ============================================================== child processes


def warm_calls(path: str) -> str:
    """Where the calls of the report on a warm session go, beside the report's."""
    return path.replace("report-calls", "warm-calls")


def _loaded(scenario: str) -> Any:
    return loaded_scenario(scenario, COVERAGE, 3600)


def _session(loaded: Any, speaker: int) -> Any:
    from assistant.dialogue.session import Session

    return Session(loaded, speaker=speaker, time_limit=3600)


def child_load(scenario: str, runs: int, budget: float) -> dict[str, Any]:
    from assistant.world.scenario import load_scenario

    out = Runs("times")

    def once(_: int) -> None:
        loaded = out.time("times", load_scenario, scenario, time_budget=3600)
        out.facts.update(agents=len(loaded.agents), vertiports=len(loaded.vertiports))
        out.facts.update(corridors=len(loaded.edges), uatms=len(loaded.uatms))

    runs_within(runs, budget, once)
    return out.result()


def child_coverage(
    scenario: str, speaker: int, runs: int, budget: float, calls_out: str
) -> dict[str, Any]:
    log = recorder()
    loaded = _loaded(scenario)
    out = Runs("first", "second")
    calls: Calls = []

    def once(_: int) -> None:
        session = _session(loaded, speaker)
        log.clear()
        reply = out.time("first", session.handle, COVERAGE)
        calls[:] = log
        again = out.time("second", session.handle, COVERAGE)
        assert reply.ok and again.ok, reply.text
        out.facts["agents"] = sorted(reply.agents or ())

    runs_within(runs, budget, once)
    save_calls(calls_out, scenario, calls, ["answer"])
    return out.result()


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
    out = Runs("times", "warm")
    calls: Calls = []
    warmed: Calls = []
    before = [0]

    def once(_: int) -> None:
        session = _session(loaded, speaker)
        log.clear()
        reply = out.time("times", session.handle, sentence)
        if not reply.ok or not reply.reroutes:
            raise RuntimeError(f"the report rerouted nobody: {reply.text[:300]}")
        calls[:] = log
        out.facts.update(_reroutes(reply))
        # The same report on a session that has answered a question: the scenario
        # and the encodings' first parts are grounded already.
        session = _session(loaded, speaker)
        log.clear()
        session.handle(COVERAGE)
        before[0] = len(log)
        again = out.time("warm", session.handle, sentence)
        warmed[:] = log
        assert len(again.reroutes or ()) == len(reply.reroutes or ()), again.text

    runs_within(runs, budget, once)
    read = ["rerouted", "direct", "relay", "unreachable"]
    save_calls(calls_out, scenario, calls, read)
    save_calls(warm_calls(calls_out), scenario, warmed, read, before[0])
    return out.result()


def child_explain(
    scenario: str, speaker: int, sentence: str, runs: int, budget: float
) -> dict[str, Any]:
    loaded = _loaded(scenario)
    out = Runs("first", "further", "every")

    def why(session: Any, agent: int, name: str | None = None) -> float:
        t0 = time.perf_counter()
        reply = session.handle(f"Why was agent {agent} rerouted?")
        took = time.perf_counter() - t0
        if not reply.ok:
            raise RuntimeError(f"Why was agent {agent} rerouted? {reply.text[:200]}")
        out.facts.setdefault("steps", len(reply.extra.get("steps") or ()))
        if name:
            out.times[name].append(took)
        return took

    def once(_: int) -> None:
        session = _session(loaded, speaker)
        reply = session.handle(sentence)
        rerouted = [r.agent for r in reply.reroutes or ()]
        relayed = [r.agent for r in reply.reroutes or () if len(r.via) >= 2]
        if not rerouted:
            raise RuntimeError(f"the report rerouted nobody: {reply.text[:200]}")
        order = relayed + [a for a in rerouted if a not in relayed]
        out.facts.update(agent=order[0], relayed=bool(relayed), rerouted=len(rerouted))
        gc.collect()
        total = why(session, order[0], "first")
        if len(order) > 1:
            total += why(session, order[1], "further")
        done = min(2, len(order))
        began = time.perf_counter()
        for a in order[2:]:
            total += why(session, a)
            done += 1
            if time.perf_counter() - began > EVERY_CAP:
                break
        out.facts["every_done"] = done
        out.times["every"].append(total * len(order) / done)  # projected when stopped

    runs_within(runs, budget, once)
    return out.result()


def child_bare_load(scenario: str, runs: int, budget: float) -> dict[str, Any]:
    """clingo alone on what loading grounds: the scenario and ``check.lp``."""
    import clingo

    from assistant.core.resources import encoding_path

    text = Path(scenario).read_text(encoding="utf-8")
    check = encoding_path("check.lp").read_text(encoding="utf-8")
    out = Runs("times")

    def solved() -> clingo.Control:
        ctl = clingo.Control(["--warn=none", "--models=2"])
        ctl.add("base", [], text)
        ctl.add("check", [], check)
        ctl.ground([("base", []), ("check", [])])
        ctl.solve()
        return ctl

    def once(_: int) -> None:
        out.facts["atoms"] = len(out.time("times", solved).symbolic_atoms)

    runs_within(runs, budget, once)
    return out.result()


def child_reference(
    name: str, speaker: int, x: int, y: int, runs: int, budget: float, original: bool
) -> dict[str, Any]:
    """The plain-Python reference: the coverage question and the report."""
    from reference import Reference

    Ref: Any = Reference if original else tiers.fast_reference_class()
    data = tiers.tier_data(name)
    out = Runs("coverage", "report")

    def once(_: int) -> None:
        covered = out.time("coverage", Ref(data).covered, 1)
        result = out.time("report", Ref(data).order, speaker, [("congested", x, y)])
        out.facts.update(
            agents=sorted(covered),
            ok=result.ok,
            reroutes=[[r["agent"], r["step"], r["route"], r["via"]] for r in result.reroutes],
            unreachable=sorted(result.unreachable),
            unable=sorted(u["agent"] for u in result.unable),
        )

    runs_within(runs, budget, once)
    return out.result()


def child_xclingo(exe: str, program: str, runs: int, budget: float) -> dict[str, Any]:
    """xclingo 2 on ``program`` (its own virtual environment), each run stopped after
    ``XCLINGO_TIMEOUT`` s and its memory capped; peak RSS is the largest of its runs'."""
    return run_xclingo(exe, program, runs, budget, XCLINGO_TIMEOUT, XCLINGO_MEMORY)


def child_profile(
    kind: str, scenario: str, speaker: int, sentence: str, agent: int
) -> dict[str, Any]:
    """A cProfile of one measurement, split by ``profiles.split``."""
    from assistant.world.scenario import load_scenario

    profiler = cProfile.Profile()
    if kind == "load":
        profiler.runcall(load_scenario, scenario, time_budget=3600)
    else:
        session = _session(_loaded(scenario), speaker)
        if kind == "report":
            profiler.runcall(session.handle, sentence)
        elif kind == "second":
            session.handle(COVERAGE)
            profiler.runcall(session.handle, COVERAGE)
        else:
            reply = session.handle(sentence)
            agents = [r.agent for r in reply.reroutes or ()]
            profiler.enable()
            for a in [agent] if kind == "why" else agents:
                session.handle(f"Why was agent {a} rerouted?")
            profiler.disable()
    return split(profiler, ("solve",) if kind == "load" else ("solve", "wait", "get"))


CHILDREN: Children = {
    "load": (child_load, (str, int, float)),
    "coverage": (child_coverage, (str, int, int, float, str)),
    "report": (child_report, (str, int, str, int, float, str)),
    "explain": (child_explain, (str, int, str, int, float)),
    "bare": (bare_child, (str, int, float)),
    "bare_load": (child_bare_load, (str, int, float)),
    "reference": (child_reference, (str, int, int, int, int, float, "original".__eq__)),
    "xclingo": (child_xclingo, (str, str, int, float)),
    "plain": (child_plain, (str, int)),
    "profile": (child_profile, (str, str, int, str, int)),
    "plan": (tiers.plan_tier, (str,)),
}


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
    got = run_child([*args], timeout=timeout, script="bench.py")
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
        try:
            result.saved = json.loads(store.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            result.saved = None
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
    result: TierResult,
    tier: Tier,
    opts: argparse.Namespace,
    xclingo_exe: str | None,
    work: Path,
) -> TierResult:
    path = str(scenario_file(tier, work))
    runs, budget = str(opts.runs), str(opts.budget)
    plan = _child(result, "plan", ["plan", tier.name])
    if plan is None:
        return result
    result.plan = plan
    speaker = str(plan["speaker"])
    sentence = report_sentence(plan)
    x, y = plan["corridor"]
    stem = work / f"{tier.name}"
    _child(result, "load", ["load", path, runs, budget])
    _child(result, "bare_load", ["bare_load", path, runs, budget])
    cov_calls, rep_calls = f"{stem}.coverage-calls.json", f"{stem}.report-calls.json"
    if _child(result, "coverage", ["coverage", path, speaker, runs, budget, cov_calls]):
        _child(result, "bare_coverage", ["bare", cov_calls, runs, budget])
    report = _child(result, "report", ["report", path, speaker, sentence, runs, budget, rep_calls])
    if report:
        _child(result, "bare", ["bare", rep_calls, runs, budget])
        _child(result, "bare_warm", ["bare", warm_calls(rep_calls), runs, budget])
    _child(result, "explain", ["explain", path, speaker, sentence, runs, budget])
    ref_args = [tier.name, speaker, str(x), str(y), runs, budget]
    _child(result, "reference", ["reference", *ref_args, "fast"])
    if tier.name in opts.original_reference:
        original = ["reference", *ref_args[:4], "1", budget, "original"]
        _child(result, "reference_original", original, timeout=REFERENCE_TIMEOUT)
    if not (report and report.get("reroutes")):
        return result
    agent = tiers.first_relayed(report)
    result.plan["agent"] = agent
    one = work / f"{tier.name}.xclingo-one.lp"
    every = work / f"{tier.name}.xclingo-all.lp"
    one.write_text(session_program(rep_calls, f"rerouted(1,{agent})"), encoding="utf-8")
    every.write_text(session_program(rep_calls, "rerouted(1,A)"), encoding="utf-8")
    _child(result, "plain", ["plain", str(one), runs])
    if xclingo_exe is None:
        result.notes.append("xclingo 2 was not run (`--no-xclingo` or not installed)")
        return result
    if opts.xclingo_skip:
        result.notes.append(
            f"xclingo 2 skipped: it exceeded {XCLINGO_TIMEOUT:.0f} s on the tier "
            f"{opts.xclingo_skip}"
        )
        return result
    x_runs = runs if tier.agents <= 1000 else "1"
    timeout = XCLINGO_TIMEOUT * (int(x_runs) + 1) + 30
    for kind, program in (("xclingo", one), ("xclingo_all", every)):
        got = _child(result, kind, ["xclingo", xclingo_exe, str(program), x_runs, "120"], timeout)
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
    """The median of ``d[key]``, or None without one."""
    if not d or not d.get(key):
        return None
    return float(median(d[key]))


def xclingo_cell(x: dict[str, Any] | None, skipped: str | None) -> tuple[str, float | None]:
    if x is None:
        return (skipped or "not run", None)
    if x.get("error"):
        return (f"failed: {' '.join(x['error'])[:80]}", None)
    if x.get("timeout"):
        return (f"skipped: > {XCLINGO_TIMEOUT:.0f} s", None)
    return (spread(x["times"]), float(median(x["times"])))


class Row(NamedTuple):
    """A row of a tier's table: its label (``{coverage}``, ``{report}``, ``{who}`` and
    ``{every}`` filled in), the measurement and its times, whether its peak RSS is
    shown, the bare run set against it, the xclingo run (``one``, ``all``) and the
    reference's times (``coverage``, ``report``) set against it, and whether a
    failure of the measurement fills the row."""

    label: str
    kind: str
    key: str = "times"
    rss: bool = True
    bare: str = "bare"
    xclingo: str | None = None
    reference: str | None = None
    fails: bool = False


ROWS = (
    Row("load the scenario", "load", bare="bare_load", fails=True),
    Row("{coverage}", "coverage", "first", True, "bare_coverage", None, "coverage", True),
    Row("coverage again (same session)", "coverage", "second", False, "bare_coverage"),
    Row("{report}", "report", reference="report", fails=True),
    Row("{warm}", "report", "warm", False, "bare_warm", reference="report"),
    Row("`Why was {who} rerouted?` (first)", "explain", "first", xclingo="one", fails=True),
    Row("a further `Why` (another agent)", "explain", "further", False),
    Row("{every}", "explain", "every", False, xclingo="all"),
    Row("bare clingo: the session's ground calls, one solve (report)", "bare", fails=True),
    Row("{bare_warm}", "bare_warm", rss=False, bare="bare_warm"),
    Row("bare clingo: the coverage question", "bare_coverage", bare="bare_coverage"),
    Row("bare clingo: scenario + check.lp (load)", "bare_load", bare="bare_load"),
)
#: The xclingo rows come after ``ROWS``, then this one.
PLAIN = Row("clingo alone on xclingo's program", "plain")
#: The labels of ``ROWS`` too long for a line.
LABELS = {
    "coverage": f"coverage: `{COVERAGE}` (fresh session)",
    "warm": "the report on a warm session (after the coverage question)",
    "bare_warm": "bare clingo: the report's ground calls on a warm control, one solve",
}


def measurement_rows(r: TierResult) -> list[list[str]]:
    """The rows of a tier's table: measurement, time, peak RSS, vs bare, vs xclingo,
    vs reference."""
    d = r.data
    ref, ex = d.get("reference"), d.get("explain")
    skipped = next((n for n in r.notes if n.startswith("xclingo")), None)
    xclingo = {"one": d.get("xclingo"), "all": d.get("xclingo_all")}
    cells = {k: xclingo_cell(x, skipped) for k, x in xclingo.items()}
    n = ex["rerouted"] if ex else 0
    every = f"all {n} reroutes explained"
    if ex and ex.get("every_done", n) < n:
        every += f" (projected from {ex['every_done']})"
    who = (
        f"agent {ex['agent']}" + (" (relayed)" if ex.get("relayed") else " (direct)") if ex else "N"
    )
    report = f"report end to end: `{report_sentence(r.plan)}`" if r.plan else "report end to end"
    names = {**LABELS, "report": report, "who": who, "every": every}

    def row(spec: Row) -> list[str]:
        times = _k(d.get(spec.kind), spec.key)
        label = spec.label.format(**names)
        failed = r.errors.get(spec.kind) if spec.fails else None
        if failed is not None and not times:
            return [label, f"failed: {failed[:100]}", "-", "-", "-", "-"]
        t = float(median(times)) if times else None
        return [
            label,
            spread(times),
            mb(_k(d.get(spec.kind), "rss") if spec.rss else None),
            times_of(t, _t(d.get(spec.bare), "times")),
            times_of(t, cells[spec.xclingo][1] if spec.xclingo else None),
            times_of(t, _t(ref, spec.reference) if spec.reference else None),
        ]

    rows = [row(spec) for spec in ROWS]
    bare = _t(d.get("bare"), "times")
    agent = ex["agent"] if ex else "N"
    labels = {"one": f"xclingo 2: `rerouted(1,{agent})`", "all": "xclingo 2: every `rerouted(1,A)`"}
    for k, x in xclingo.items():
        rss = x.get("rss") if x and not x.get("timeout") and not x.get("error") else None
        t = _t(x, "times") if x else None
        rows.append(
            [labels[k], cells[k][0], mb(rss), times_of(t, bare), times_of(t, cells[k][1]), "-"]
        )
    rows.append(row(PLAIN))
    if ref:
        for what, key, base, rss in (
            ("coverage question", "coverage", "bare_coverage", mb(ref["rss"])),
            ("report", "report", "bare", ""),
        ):
            versus = times_of(_t(ref, key), _t(d.get(base), "times"))
            rows.append(
                [f"reference (Python): {what}", spread(ref[key]), rss, versus, "-", "1.00x"]
            )
    orig = d.get("reference_original")
    label = "tests/reference.py as it is: report"
    if orig:
        t = _t(orig, "report")
        against = [times_of(t, bare), "-", times_of(t, _t(ref, "report"))]
        rows.append([label, spread(orig["report"]), mb(orig["rss"]), *against])
    elif r.errors.get("reference_original"):
        rows.append([label, f"failed or > {REFERENCE_TIMEOUT:.0f} s", "-", "-", "-", "-"])
    return rows


def agreement(r: TierResult) -> list[str]:
    """Do the assistant's answers equal the reference's?"""
    out: list[str] = []
    ref, cov, rep = r.get("reference"), r.get("coverage"), r.get("report")
    if ref and cov:
        differ = f"the reference says {len(ref['agents'])} (they differ)"
        same = "the same as the reference's" if ref["agents"] == cov["agents"] else differ
        out.append(f"coverage of UATM 1: {len(cov['agents'])} agents; {same}")
    if ref and rep:
        mine, theirs = (sorted(map(json.dumps, x["reroutes"])) for x in (rep, ref))
        n, unreachable = len(rep["reroutes"]), len(rep["unreachable"])
        direct = sum(1 for x in rep["reroutes"] if len(x[3]) == 1)
        same = (
            "reroutes, routes and relays the same as the reference's"
            if mine == theirs and rep["unreachable"] == ref["unreachable"]
            else f"the reference: {len(ref['reroutes'])} rerouted, "
            f"{len(ref['unreachable'])} unreachable (they differ)"
        )
        out.append(
            f"report: {n} rerouted ({direct} direct, {n - direct} relayed), {unreachable} "
            f"unreachable, {len(rep['unable'])} unable; {same}"
        )
    orig = r.get("reference_original")
    if ref and orig:
        same = orig["agents"] == ref["agents"] and orig["reroutes"] == ref["reroutes"]
        answers = "the same answers" if same else "DIFFERENT answers"
        out.append(f"FastReference and tests/reference.py: {answers}")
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


#: The fitted measurements: label, measurement, its times, its peak RSS (or None).
SERIES: tuple[tuple[str, str, str, str | None], ...] = (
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
)


def fits(results: Sequence[TierResult]) -> list[Fit]:
    """The log-log least-squares fits of time and peak RSS against agents over the
    fitted tiers (S..XL) that measured it."""
    fitted = [r for r in results if r.tier.name in FITTED]
    out = []
    for label, kind, key, rss_key in SERIES:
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


#: Where a fitted law reaches one of the issue's limits: the fit, time or RSS, the
#: limit, what it then means.
LIMITS = (
    ("report end to end", "time", REPORT_SECONDS, "the report takes 2 s"),
    ("report end to end", "rss", REPORT_MEMORY, "its peak RSS reaches 1 GB"),
    ("report on a warm session", "time", REPORT_SECONDS, "the report on a warm session takes 2 s"),
    ("one `Why` (first)", "time", ONE_EXPLANATION, "one explanation takes 20 ms"),
    ("all reroutes explained", "time", 60.0, "explaining every reroute takes a minute"),
)


def limits(fitted: Sequence[Fit]) -> list[str]:
    """Where the fits reach the issue's limits: the agents one machine serves."""
    by = {f.label: f for f in fitted}
    lines = []
    for label, which, limit, what in LIMITS:
        f = by.get(label)
        law = (f.time if which == "time" else f.rss) if f else None
        if law is None:
            continue
        n = crossing(law, limit)
        k, c = law
        unit = "s" if which == "time" else "MB"
        lines.append(f"- {what} {reaching(n)} ({label}: {c:.3g} {unit} x agents^{k:.2f})")
    if lines:
        lines[:0] = ["Where the fitted laws reach the issue's limits on this machine:", ""]
    return lines


def exponent_cell(k: float | None) -> str:
    return "-" if k is None else f"{k:.2f}"


@dataclass
class Target:
    """One of the issue's targets: what, measured, verdict, profile kind."""

    what: str
    measured: str
    verdict: str
    profile: tuple[str, str] | None = None  # (tier, kind) to profile when missed


def _over(x: float | None, y: float | None) -> float | None:
    return x / y if x and y else None


#: The growth targets: the fit, and what to profile on XL when one is missed.
GROWTH = {
    "load the scenario": "load",
    "coverage (fresh session)": None,
    "report end to end": "report",
    "all reroutes explained": "all",
}


def targets(results: Sequence[TierResult], fitted: Sequence[Fit]) -> list[Target]:
    by = {r.tier.name: r for r in results}
    out: list[Target] = []
    big = by.get("L")
    if big:
        rep, ex, bare = big.get("report"), big.get("explain"), _t(big.get("bare"), "times")
        t, rss = _t(rep, "times"), _k(rep, "rss")
        what, profile = "L: report end to end", ("L", "report")
        ratio = verdict(_over(t, bare), REPORT_RATIO)
        out.append(Target(f"{what} at most 1.5x bare clingo", times_of(t, bare), ratio, profile))
        out.append(Target(f"{what} under 2 s", seconds(t), verdict(t, REPORT_SECONDS), profile))
        out.append(Target("L: report peak RSS under 1 GB", mb(rss), verdict(rss, REPORT_MEMORY)))
    for name in ("paper", "S", "M", "L"):
        if (r := by.get(name)) is None:
            continue
        t, f = _t(r.get("explain"), "first"), _t(r.get("explain"), "further")
        further = f"; a further one {seconds(f)}" if f is not None else ""
        what = (
            f"{name}: one explanation after solving under 20 ms (the first `Why` after the report)"
        )
        out.append(Target(what, seconds(t) + further, verdict(t, ONE_EXPLANATION), (name, "why")))
    if big:
        e = _t(ex, "every")
        what = "L: all reroutes explained in under 2x the solve time (bare clingo)"
        measured, met = f"{seconds(e)} = {times_of(e, bare)}", verdict(_over(e, bare), ALL_RATIO)
        out.append(Target(what, measured, met, ("L", "all")))
        what = "L: the explanation path (report + one `Why`) at least 10x faster than xclingo 2"
        x = big.get("xclingo")
        path = (_t(rep, "times") or 0) + (_t(ex, "first") or 0) if rep and ex else None
        if x and not x.get("timeout") and not x.get("error") and path:
            speed = float(median(x["times"])) / path
            met = (
                "met" if speed >= XCLINGO_SPEEDUP else f"missed by {XCLINGO_SPEEDUP / speed:.2f} x"
            )
            out.append(Target(what, f"{speed:.1f}x faster", met))
        elif path:
            lower = XCLINGO_TIMEOUT / path
            stopped = f"xclingo > {XCLINGO_TIMEOUT:.0f} s (stopped): more than {lower:.0f}x faster"
            met = "met" if lower >= XCLINGO_SPEEDUP else "not measured (xclingo stopped early)"
            out.append(Target(what, stopped, met))
    for fit in fitted:
        if fit.label not in GROWTH:
            continue
        kind = GROWTH[fit.label]
        for which, k in (("time", fit.k_time), ("peak RSS", fit.k_rss)):
            if which == "time" or k is not None:
                what = f"growth of {fit.label}, {which}, S..XL: exponent at most 1.1"
                on_xl = ("XL", kind) if kind and which == "time" else None
                measured = f"{exponent_cell(k)} ({fit.tiers})"
                out.append(Target(what, measured, verdict(k, EXPONENT), on_xl))
    if big:
        f, s = _t(big.get("coverage"), "first"), _t(big.get("coverage"), "second")
        what = "L: the second coverage question under 10% of the first"
        measured = f"{seconds(s)} / {seconds(f)} = {100 * s / f:.1f}%" if f and s else "-"
        out.append(Target(what, measured, verdict(_over(s, f), SECOND_RATIO), ("L", "second")))
    return out


def tier_row(r: TierResult) -> list[str]:
    """A tier's row of the table of tiers."""
    t, plan = r.tier, r.plan
    load, rep, bare = r.get("load") or {}, r.get("report") or {}, r.get("bare") or {}
    direct = sum(1 for x in rep.get("reroutes", []) if len(x[3]) == 1)
    nrr = len(rep.get("reroutes", []))
    gen = (
        "`" + " ".join(["uatm", *t.command(Path(f"build/bench/{t.name}.lp"))]) + "`"
        if t.generated
        else "`encodings/scenarios/paper.lp`"
    )
    x, y = plan["corridor"] if plan else ("", "")
    return [
        t.name,
        f"{load.get('agents', t.agents):,}",
        f"{load.get('vertiports', '-'):,}" if load else "-",
        f"{load.get('corridors', '-'):,}" if load else "-",
        str(load.get("uatms", "-")),
        f"vp{plan.get('speaker')} (UATM {plan.get('uatm')}), vp{x} -> vp{y}" if plan else "-",
        f"{nrr} ({direct} direct, {nrr - direct} relayed), {len(rep.get('unreachable', []))} unreachable"
        if rep
        else "-",
        f"{bare.get('atoms', 0):,}" if bare else "-",
        gen,
    ]


def tier_notes(r: TierResult) -> list[str]:
    """The notes under a tier's table."""
    notes = agreement(r) + r.notes
    machine, bare, explained, covered = (
        r.get(k) for k in ("machine", "bare", "explain", "coverage")
    )
    if machine:
        notes.append(
            f"load average (1 minute) when the tier began and ended: "
            f"{machine['load_start']:.1f}, {machine['load_end']:.1f} on {os.cpu_count()} "
            "CPUs (above 1, other work shared the machine)"
        )
    if r.saved is not None:
        again = ", ".join(r.saved.get("remeasure", ())) or "nothing"
        notes.append(f"measured on {r.measured} (reused; measured again: {again})")
    if bare:
        notes.append(
            f"bare clingo makes the session's {bare['calls']} ground calls (of the parts "
            f"{', '.join(dict.fromkeys(bare['parts']))}; of an order's parts, the rules that "
            "can hold for it, as the reasoner grounds them; a part's statements given before "
            "the call that first grounds it, as the reasoner gives them), then one solve"
        )
    if explained:
        notes.append(
            f"the explanation of agent {explained['agent']} has {explained.get('steps', '?')} steps"
        )
    if covered:
        notes.append(f"process RSS after loading, before measuring: {mb(covered['start_rss'])}")
    notes += [f"{kind} failed: {message[:300]}" for kind, message in r.errors.items()]
    return [f"- {n}" for n in notes]


#: What each profile measured, by its kind.
PROFILED = {
    "report": "the report on {}",
    "why": "the first `Why` on {}",
    "all": "every reroute explained on {}",
    "second": "the second coverage question on {}",
    "load": "loading {}",
}


def missed_lines(
    goals: Sequence[Target], results: Sequence[TierResult], opts: argparse.Namespace
) -> list[str]:
    """A profile of each missed target's measurement, and what bounds it."""
    missed = [g for g in goals if g.verdict.startswith("missed") and g.profile]
    lines = ["## What bounds the missed targets", ""] if missed else []
    profiled: set[tuple[str, str]] = set()
    for g in missed:
        assert g.profile is not None
        tier_name, kind = g.profile
        r = next((x for x in results if x.tier.name == tier_name), None)
        if r is None or not r.plan:
            continue
        if (tier_name, kind) not in profiled and not opts.no_profile:
            profiled.add((tier_name, kind))
            scenario = str(scenario_file(r.tier, opts.work))
            agent = str((r.get("explain") or {}).get("agent", 1))
            speaker, sentence = str(r.plan["speaker"]), report_sentence(r.plan)
            got = run_child(
                ["profile", kind, scenario, speaker, sentence, agent], script="bench.py"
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
        lines += [bound(p) + ".", ""] + profile_lines(p, PROFILED[kind].format(tier_name)) + [""]
    return lines


def markdown(
    results: Sequence[TierResult], opts: argparse.Namespace, began: float
) -> tuple[str, list[Target]]:
    """What this script writes to ``--out``, and the targets."""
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
    header = ["tier", "agents", "vertiports", "corridors", "UATMs", "speaker, congested corridor"]
    header += ["rerouted", "ground atoms (report)", "scenario"]
    lines += md_table(header, [tier_row(r) for r in results]) + [""]
    for r in results:
        lines += [f"## Tier {r.tier.name}", ""]
        header = ["measurement", "time", "peak RSS", "vs bare", "vs xclingo", "vs reference"]
        lines += md_table(header, measurement_rows(r)) + [""]
        lines += tier_notes(r) + [""]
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
    lines += md_table(["target", "measured", ""], [[g.what, g.measured, g.verdict] for g in goals])
    lines += ["", *missed_lines(goals, results, opts)]
    return "\n".join(lines).rstrip() + "\n", goals


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--child"]:
        return run_children(CHILDREN, args[1:])
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--tiers", default=",".join(t.name for t in TIERS), help="paper,S,M,L,XL")
    parser.add_argument("--runs", type=int, default=5, help="runs a measurement (5)")
    parser.add_argument("--budget", type=float, default=BUDGET, help="seconds a measurement (300)")
    parser.add_argument(
        "--out",
        type=Path,
        default=ROOT / "BENCHMARKS.md",
        help="the Markdown file (only its part between the markers bench.py writes is replaced)",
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
    results = [bench_tier(tier, opts, xclingo) for tier in TIERS if tier.name in names]
    text, goals = markdown(results, opts, began)
    out: Path = opts.out
    old = out.read_text(encoding="utf-8") if out.exists() else None
    out.write_text(merged(old, text, BEGIN, END, GENERATED), encoding="utf-8")
    print(f"wrote {opts.out} in {time.perf_counter() - began:.0f} s")
    for g in goals:
        print(f"  {g.what}: {g.measured}: {g.verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
