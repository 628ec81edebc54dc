"""Benchmark of the audit report at scale (issue 19).

Run as ``.venv/bin/python benchmarks/audit.py [--agents 1000,10000] [--old-up-to 1000]``.
For the paper's network scaled to N agents on vp1 -> vp2 (``common.paper_scenario``)
a child process journals the congestion report of vp3's manager (``UATM 1, the
corridor from vp2 to vp3 is congested.``, through ``Session.handle`` with
``journal.attach``, as ``uatm chat --journal`` does); then, each in a child
process of its own, ``uatm audit report JOURNAL -o report.json`` (and ``.md``,
``.html``) is timed with its peak resident set size and the size it wrote.

The old path is the package as it was before explanations were grouped by shape
(``git archive`` of ``--base``, unpacked under ``--work``): it writes an old
journal too (every agent's part of the graph), which the new report reads as
well (grouping it when read).  The old report runs on the old journal for the
tiers up to ``--old-up-to`` agents (at 10,000 it took about 4 minutes and
2.3 GB, too long to be cheap).  Each report's time is ``run_report`` in its
child process (reading, the model, rendering, writing); the peak RSS is that
process's.
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import tarfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import ROOT, Children, paper_scenario, peak_rss_mb, run_child, run_children  # noqa: E402
from figures import seconds, table  # noqa: E402

SENTENCE = "UATM 1, the corridor from vp2 to vp3 is congested."
SPEAKER = 3
#: The commit whose report is the old path (before explanations were grouped).
OLD_BASE = "4f372c4"
#: The targets of the issue (10,000 agents, the JSON report).
TIME_LIMIT = 10.0
MEMORY_LIMIT_MB = 1024.0


def _package(old: str) -> tuple[Any, Any, Any, Any]:
    """The modules that journal (``attach``) and report (``run_report``), the
    ``Session`` class and ``load_scenario``: of the package in ``old`` when given
    (first on the path; the flat modules of the tree before the stage packages),
    else of this one."""
    if old:
        sys.path.insert(0, old)
    import importlib

    try:
        from assistant.audit import commands, journal
        from assistant.dialogue.session import Session
        from assistant.world.scenario import load_scenario
    except ImportError:  # one flat package: journal.py journals, audit.py reports
        commands = importlib.import_module("assistant.audit")
        journal = importlib.import_module("assistant.journal")
        Session = importlib.import_module("assistant.session").Session
        load_scenario = importlib.import_module("assistant.scenario").load_scenario
    assert not old or journal.__file__.startswith(old), journal.__file__
    return journal, commands, Session, load_scenario


def child_journal(n: int, scenario: str, journal: str, old: str = "") -> dict[str, Any]:
    """Write the scenario of ``n`` agents and the journal of the congestion report
    (``old``: by the old package, in that folder)."""
    jmod, _, Session, load_scenario = _package(old)
    Path(scenario).write_text(paper_scenario(n), encoding="utf-8")
    Path(journal).unlink(missing_ok=True)
    session = Session(load_scenario(Path(scenario), time_budget=600), speaker=SPEAKER)
    session.time_limit = 600
    jmod.attach(session, argparse.Namespace(journal=Path(journal), command="chat"))
    began = time.perf_counter()
    reply = session.handle(SENTENCE)
    took = time.perf_counter() - began
    assert reply.kind == "order", reply.text
    return {"seconds": took, "bytes": Path(journal).stat().st_size}


def child_report(journal: str, out: str, old: str = "") -> dict[str, Any]:
    """``uatm audit report JOURNAL -o OUT`` in this process (``old``: the old
    package's folder, first on the path)."""
    _, audit, _, _ = _package(old)
    args = argparse.Namespace(journal=Path(journal), output=Path(out))
    began = time.perf_counter()
    code = audit.run_report(args)
    took = time.perf_counter() - began
    return {
        "code": code,
        "seconds": took,
        "rss_mb": peak_rss_mb(),
        "bytes": Path(out).stat().st_size,
    }


CHILDREN: Children = {
    "journal": (child_journal, (int, str, str, str)),
    "report": (child_report, (str, str, str)),
}


def old_package(base: str, work: Path) -> Path:
    """The ``assistant`` package (and its data) of commit ``base``, unpacked in ``work``."""
    target = work / f"old-{base}"
    if not (target / "assistant").is_dir():
        data = subprocess.run(
            ["git", "archive", base, "assistant", "grammar", "encodings"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        ).stdout
        target.mkdir(parents=True, exist_ok=True)
        with tarfile.open(fileobj=io.BytesIO(data)) as tar:
            tar.extractall(target, filter="data")
    return target


def megabytes(n: float) -> str:
    return f"{n / 1e6:.3g} MB" if n >= 1e5 else f"{n / 1e3:.3g} kB"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--child", nargs=argparse.REMAINDER)
    parser.add_argument("--agents", default="1000,10000")
    parser.add_argument("--old-up-to", type=int, default=1000)
    parser.add_argument("--base", default=OLD_BASE)
    parser.add_argument("--formats", default="json,md,html")
    parser.add_argument("--work", type=Path, default=ROOT / "build" / "bench")
    args = parser.parse_args(argv)
    if args.child:
        return run_children(CHILDREN, args.child)
    work: Path = args.work
    work.mkdir(parents=True, exist_ok=True)
    rows: list[list[str]] = []
    rows_j: list[list[str]] = []
    old = str(old_package(args.base, work))
    for n in [int(x) for x in args.agents.split(",")]:
        scenario = work / f"audit-{n}.lp"
        journals = {}
        for name, package in (("new", ""), ("old", old)):
            journal = work / f"audit-{n}-{name}.jsonl"
            made = run_child(
                ["journal", str(n), str(scenario), str(journal), package], script="audit.py"
            )
            if made.data is None:
                print(f"{n} agents: the {name} journal could not be made: {made.error}")
                continue
            journals[name] = journal
            print(
                f"{n} agents: {name} journal {megabytes(made.data['bytes'])}, "
                f"the order handled and journaled in {seconds(made.data['seconds'])}",
                flush=True,
            )
            rows_j.append(
                [f"{n:,}", name, megabytes(made.data["bytes"]), seconds(made.data["seconds"])]
            )
        # (report, journal, package): the new report of a new journal and of an old one
        # (grouped when read), the old report of the old journal
        paths = [("new", "new", ""), ("new", "old", "")]
        if n <= args.old_up_to:
            paths.append(("old", "old", old))
        for fmt in args.formats.split(","):
            for report, made_by, package in paths:
                if made_by not in journals:
                    continue
                out = work / f"audit-{n}-{report}-of-{made_by}.{fmt}"
                got = run_child(
                    ["report", str(journals[made_by]), str(out), package], script="audit.py"
                )
                cells = [f"{n:,}", fmt, f"{report} report, {made_by} journal"]
                if got.data is None:
                    rows.append([*cells, got.error or "-", "-", "-"])
                    continue
                d = got.data
                rows.append(
                    [
                        *cells,
                        seconds(d["seconds"]),
                        f"{d['rss_mb']:.0f} MB",
                        megabytes(d["bytes"]),
                    ]
                )
                print("  ".join(rows[-1]), flush=True)
    print()
    print("\n".join(table(rows_j, ["agents", "journal", "size", "order handled and journaled"])))
    print()
    print("\n".join(table(rows, ["agents", "format", "path", "time", "peak RSS", "written"])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
