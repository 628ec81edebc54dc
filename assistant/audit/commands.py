"""Explanation audit reports: ``uatm audit verify|report|why JOURNAL``.

An investigator who was not in the room opens one file and follows every
decision back to the manager's words.  ``assistant.audit.model.audit_data``
reads a journal into one structure of plain data (the journal model); the JSON
report is that structure, ``assistant.audit.report_md`` and ``assistant.audit.report_html``
render it.  They import the model only; this module, the commands, imports
them (nothing imports back).

Commands (each returns the exit status):

- ``verify JOURNAL``: 0 and a one-line summary; 1 naming the first line changed,
  removed or reordered; 2 for a file that is not a readable journal.
- ``report JOURNAL -o FILE``: HTML, Markdown or JSON by the extension of FILE.  A
  journal whose chain is broken still gets its report, with a banner and a mark
  on each line concerned; the status is then 1.
- ``why JOURNAL EVENT``: ``"agent 3 route change at step 2"`` prints the
  justification of that plan change, numbered, and ends with the manager's words.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

from assistant.audit.model import (  # noqa: F401 (explanation_of: for older callers)
    agent_justification,
    agents,
    audit_data,
    explanation_of,
    readback,
    route,
    same_as_line,
    who,
)
from assistant.audit.reading import JournalError, JournalFile, Problem, read_journal, verify
from assistant.audit.report_html import html_report
from assistant.audit.report_md import markdown_report
from assistant.core.text import safe

# ------------------------------------------------------------------ why


_AGENT = re.compile(r"\bagent\s*#?\s*(\d+)")
_STEP = re.compile(r"\bstep\s*#?\s*(\d+)")
_ORDER = re.compile(r"\border\s*#?\s*(\d+)")


def why_lines(data: dict[str, Any], event: str) -> tuple[int, list[str]]:
    """The chain back to the manager's words for an event such as ``agent 3 route
    change at step 2`` or ``order 1``: (exit status, lines)."""
    text = " ".join(event.lower().split())
    agent = _AGENT.search(text)
    step = _STEP.search(text)
    order_m = _ORDER.search(text)
    if agent is None and order_m is None:
        return 2, [
            f'cannot read the event "{event}": name an agent (and a step) or an order, '
            'as in "agent 3 route change at step 2" or "order 1"'
        ]
    orders = {o["id"]: o for o in data["orders"]}
    if agent is None:
        assert order_m is not None
        n = int(order_m.group(1))
        found = [o for o in data["orders"] if o["order"] == n]
        if not found:
            return 1, [f"no order {n} was committed in this journal"]
        o = found[-1]
        out = [f"Order {n} ({_place(o)}): {_decision_line(o)}"]
        whole = o["justification"]["whole"]
        out += whole["numbered"] if whole else ["(no justification was journaled for it)"]
        out += [
            same_as_line(g) for g in o["justification"].get("groups", []) if len(g["agents"]) > 1
        ]
        out += _words_lines(o)
        return (0 if not o["problems"] else 1), out
    a = int(agent.group(1))
    events: list[dict[str, Any]] = next(
        (x["events"] for x in data["agents"] if x["agent"] == a), []
    )
    changes = [e for e in events if e["change"]]
    if order_m is not None:
        changes = [e for e in changes if e["order"] == int(order_m.group(1))]
    if step is not None:
        changes = [e for e in changes if e["step"] == int(step.group(1))]
    if not changes:
        known = [e for e in events if e["change"]]
        said = (
            "; its plan changes: "
            + ", ".join(f"step {e['step']} (order {e['order']}, turn {e['turn']})" for e in known)
            if known
            else "; no order of this journal changed its plan"
        )
        at = f" at step {step.group(1)}" if step is not None else ""
        return 1, [f"no route change of agent {a}{at} is in the journal{said}"]
    live = [e for e in changes if e["status"] == "in force"]
    e = (live or changes)[-1]
    o = orders[e["order_id"]]
    was = f" (it was {route(e['old_route'])})" if e.get("old_route") else ""
    out = [
        f"Agent {a}'s route changed at step {e['step']}: {route(e['route'])}, "
        f"{e['delivery']}{was}.",
        f"Cause: order {o['order']}, {_place(o)}:",
    ]
    part = agent_justification(o, a)
    if part is not None:
        out += part["numbered"]
    elif o["justification"]["error"]:
        out.append(f"(the justification could not be made: {o['justification']['error']})")
    else:
        out.append("(no justification was journaled for it)")
    out += _words_lines(o)
    if o["status"] == "undone":
        u = o["undone"]
        out.append(f"Note: this order was undone at turn {u['turn']} (journal line {u['line']}).")
    for p in o["problems"]:
        out.append(f"WARNING: journal line {p['line']} is marked: {p['message']}.")
    return (0 if not o["problems"] else 1), out


def _place(o: dict[str, Any]) -> str:
    return f"journal line {o['line']}, turn {o['turn']}, given at step {o['given_at']}"


def _decision_line(o: dict[str, Any]) -> str:
    parts = [f"{route(c)} closed" for c in o["closed"]]
    for r in o["reroutes"]:
        parts.append(f"agent {r['agent']} gets {route(r['route'])} at step {r['step']}")
    if o["unreachable"]:
        parts.append(f"{agents(o['unreachable'])} not reached")
    return "; ".join(parts) or "no change"


def _words_lines(o: dict[str, Any]) -> list[str]:
    said = o.get("said")
    if said:
        return [
            f"The manager's words: {who(said['speaker'])}, turn {said['turn']} (journal line "
            f'{said["line"]}): "{o["words"]}"; read back as "{readback(said.get("readback"))}" and '
            f'confirmed with "{o["confirmed_by"]}" at turn {o["turn"]} (journal line {o["line"]}).'
        ]
    return [
        f"The manager's words: {who(o['speaker'])}, turn {o['turn']} (journal line {o['line']}): "
        f'"{o["words"]}"'
    ]


# ------------------------------------------------------------------ commands


def _read(path: Path) -> JournalFile | None:
    try:
        return read_journal(path)
    except JournalError as error:
        print(safe(f"uatm: {error.message}"), file=sys.stderr)
        return None


def _warn_broken(jf: JournalFile) -> None:
    if not jf.intact:
        first = jf.problems[0]
        print(
            f"uatm: warning: {jf.path}:{first.line}: the journal's chain is broken: "
            f"{first.message} ({len(jf.problems)} line{'s' if len(jf.problems) > 1 else ''} marked)",
            file=sys.stderr,
        )


def run_verify(args: argparse.Namespace) -> int:
    """``uatm audit verify JOURNAL``."""
    verdict = verify(args.journal)
    print(safe(verdict.message), file=sys.stdout if verdict.code == 0 else sys.stderr)
    return verdict.code


def render(data: dict[str, Any], suffix: str) -> str:
    """The report in the format of a file extension (``.html``, ``.md``, ``.json``)."""
    if suffix in (".html", ".htm"):
        return html_report(data)
    if suffix in (".md", ".markdown"):
        return markdown_report(data)
    return pretty_json(data) + "\n"


_ENCODE = json.JSONEncoder(ensure_ascii=False).encode
#: A list or object of at most this many members, lists of scalars among them, is one line.
_SHORT = 64


def _flat(value: Any) -> bool:
    """A scalar, a list or object of scalars, or a short one of scalars and lists of
    scalars (``_SHORT``): written on one line."""
    if isinstance(value, dict):
        members: Any = value.values()
    elif isinstance(value, list):
        members = value
    else:
        return True
    nested = False
    for m in members:
        if isinstance(m, dict):
            return False
        if isinstance(m, list):
            for x in m:
                if isinstance(x, (dict, list)):
                    return False
            nested = True
    return not nested or len(value) <= _SHORT


def pretty_json(value: Any, level: int = 0) -> str:
    """JSON indented by two spaces a level, as ``json.dumps(indent=2)`` but that a
    value ``_flat`` says is short is written on one line (a reroute, a message,
    a step): as readable, and mostly written by ``json``'s C encoder (a report
    of 10,000 agents has hundreds of thousands of such values)."""
    if _flat(value):
        return _ENCODE(value)
    pad = "\n" + "  " * (level + 1)
    if isinstance(value, dict):
        items = [f"{_ENCODE(str(k))}: {pretty_json(v, level + 1)}" for k, v in value.items()]
        return "{" + pad + ("," + pad).join(items) + "\n" + "  " * level + "}"
    items = [pretty_json(v, level + 1) for v in value]
    return "[" + pad + ("," + pad).join(items) + "\n" + "  " * level + "]"


def run_report(args: argparse.Namespace) -> int:
    """``uatm audit report JOURNAL -o FILE``."""
    out: Path = args.output
    suffix = out.suffix.lower()
    if suffix not in (".html", ".htm", ".md", ".markdown", ".json"):
        print(
            f"uatm: {out}: the report's format is told by its extension: .html, .md or .json",
            file=sys.stderr,
        )
        return 2
    jf = _read(args.journal)
    if jf is None:
        return 2
    text = render(audit_data(jf), suffix)
    try:
        if out.parent != Path(""):
            out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
    except OSError as error:
        print(f"uatm: {out}: {error.strerror or error}", file=sys.stderr)
        return 2
    if jf.intact:
        print(f"{out}: the report of {args.journal} ({len(jf.lines)} lines, chain intact)")
        return 0
    _warn_broken(jf)
    print(f"{out}: the report of {args.journal}, with the broken lines marked")
    return 1


def run_why(args: argparse.Namespace) -> int:
    """``uatm audit why JOURNAL EVENT``."""
    jf = _read(args.journal)
    if jf is None:
        return 2
    _warn_broken(jf)
    code, lines = why_lines(audit_data(jf), " ".join(args.event))
    stream = sys.stdout if code != 2 else sys.stderr
    if code == 2:
        lines = [f"uatm: {lines[0]}", *lines[1:]]
    print(safe("\n".join(lines)), file=stream)  # a journal's words, control characters escaped
    return code


def register(sub: Any) -> None:
    """Add ``uatm audit verify|report|why`` to the command line."""
    parser: argparse.ArgumentParser = sub.add_parser(
        "audit",
        help="check and report a session journal",
        description="Check a session journal, report it, or trace an event to its cause.",
    )
    audit = parser.add_subparsers(
        dest="audit_command", required=True, metavar="{verify,report,why}"
    )
    check = audit.add_parser("verify", help="check the journal's chain of hashes")
    check.add_argument("journal", type=Path, metavar="JOURNAL")
    check.set_defaults(run=run_verify)
    report = audit.add_parser("report", help="write the audit report (.html, .md or .json)")
    report.add_argument("journal", type=Path, metavar="JOURNAL")
    report.add_argument(
        "-o", "--output", type=Path, required=True, metavar="FILE", help="report.html, .md or .json"
    )
    report.set_defaults(run=run_report)
    why = audit.add_parser("why", help='what caused an event: "agent 3 route change at step 2"')
    why.add_argument("journal", type=Path, metavar="JOURNAL")
    why.add_argument("event", nargs="+", metavar="EVENT")
    why.set_defaults(run=run_why)


__all__ = ["Problem", "audit_data", "explanation_of", "register", "why_lines"]
