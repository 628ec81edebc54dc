"""Explanation audit reports: ``uatm audit verify|report|why JOURNAL``.

An investigator who was not in the room opens one file and follows every
decision back to the manager's words.  ``audit_data`` reads a journal (checked
by ``assistant.journal.read_journal``) into one structure: the scenario and who
spoke, the network, the timeline of turns, each committed order with its
readback, decision, justification (per rerouted agent), messages and
acknowledgements, an index by agent of every plan change and its cause, the
orders pending or never acknowledged, and every line the chain marks as
broken.  The JSON report is that structure; ``assistant.report_md`` and
``assistant.report_html`` render it.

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
import os
import re
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .explain import Explanation, Step, numbered, tree_lines
from .journal import (
    RESUME,
    TURN,
    JournalError,
    JournalFile,
    Problem,
    file_sha256,
    read_journal,
    verify,
)
from .render import safe

AUDIT_FORMAT = "uatm-audit"
AUDIT_VERSION = 1
NO_ACKS = (
    "No acknowledgements are recorded: no agent has answered a new route yet "
    "(an agent acknowledges at the step after it receives one; time did not advance)."
)
ACKS_SEEN = (
    "{n} acknowledgements are recorded: each agent -> UATM message names the order "
    "whose route it now flies."
)


# ------------------------------------------------------------------ wording


def vp(v: Any) -> str:
    return f"vp{v}"


def route(stops: Iterable[Any]) -> str:
    """``vp1 -> vp2 -> vp3``."""
    return " -> ".join(vp(s) for s in stops)


def join(words: list[str]) -> str:
    if len(words) <= 1:
        return "".join(words)
    return ", ".join(words[:-1]) + " and " + words[-1]


def agents(ids: Iterable[int]) -> str:
    ids = sorted(ids)
    if not ids:
        return "no agent"
    if len(ids) == 1:
        return f"agent {ids[0]}"
    return "agents " + join([str(i) for i in ids])


def who(speaker: Any) -> str:
    """The speaker of a turn: ``the manager of vp3``, or a manager not yet identified."""
    return (
        f"the manager of vp{speaker}" if speaker is not None else "the manager (not yet identified)"
    )


def party(name: str) -> str:
    """A message's end: ``manager:3`` -> ``manager of vp3``, ``uatm:1`` -> ``UATM 1``."""
    kind, _, ident = name.partition(":")
    if kind == "manager":
        return f"manager of vp{ident}"
    if kind == "uatm":
        return f"UATM {ident}"
    if kind == "agent":
        return f"agent {ident}"
    if kind == "network":
        return "the UATM network"
    return name


def readback(text: str | None) -> str:
    """A journaled readback without its ``Readback:`` lead."""
    if not text:
        return "(none)"
    return text[len("Readback: ") :] if text.startswith("Readback: ") else text


def delivery(via: list[int]) -> str:
    """How a new route reached its agent."""
    if len(via) <= 1:
        return f"directly from UATM {via[0]}" if via else "directly"
    hops = ", ".join(f"UATM {m}" for m in via[1:])
    return f"relayed by {hops} (from UATM {via[0]})"


# ------------------------------------------------------------------ justifications


def explanation_of(justification: dict[str, Any]) -> Explanation:
    """An ``Explanation`` back from the journal's ``justification`` record."""
    steps = tuple(
        Step(
            id=int(s["id"]),
            atom=str(s["atom"]),
            holds=bool(s["holds"]),
            text=str(s["text"]),
            source=str(s.get("source") or ""),
            rule=s.get("rule"),
            premises=tuple(int(p) for p in s.get("premises", ())),
            hidden=bool(s.get("hidden", False)),
            leaf=bool(s.get("leaf", False)),
        )
        for s in justification.get("steps", [])
    )
    roots = tuple(int(r) for r in justification.get("roots", ()))
    return Explanation(steps, roots, bool(justification.get("others", False)))


def sub_explanation(expl: Explanation, atom: str) -> Explanation | None:
    """The part of ``expl`` that justifies one of its roots (by atom), renumbered."""
    root = next((s for s in expl.steps if s.atom == atom and s.holds), None)
    if root is None:
        return None
    order: list[int] = []
    placed: set[int] = set()

    def place(i: int) -> None:  # premises first, in their order: as ``Explainer`` numbers
        if i in placed:
            return
        placed.add(i)
        for p in expl.step(i).premises:
            place(p)
        order.append(i)

    place(root.id)
    ids = {old: new for new, old in enumerate(order, start=1)}
    steps = tuple(
        Step(
            ids[s.id],
            s.atom,
            s.holds,
            s.text,
            s.source,
            s.rule,
            tuple(ids[p] for p in s.premises if p in ids),
            s.hidden,
            s.leaf,
        )
        for s in (expl.step(i) for i in order)
    )
    return Explanation(steps, (ids[root.id],), expl.others)


# ------------------------------------------------------------------ the data


def _problems(jf: JournalFile, *numbers: int) -> list[dict[str, Any]]:
    return [p.to_json() for n in numbers for p in jf.marked(n)]


def _display_path(path: str) -> str:
    """A path relative to the current folder when it lies inside it."""
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return path
    return path if rel.startswith("..") else rel


def audit_data(jf: JournalFile) -> dict[str, Any]:
    """Everything a report shows, from a journal read by ``read_journal``."""
    h = jf.header
    info = h.get("scenario") or {}
    scenario_path = str(info.get("path", ""))
    try:
        now_sha: str | None = file_sha256(Path(scenario_path))
    except OSError:
        now_sha = None
    file_state = (
        "missing"
        if now_sha is None
        else ("unchanged" if now_sha == info.get("sha256") else "changed")
    )
    turns: list[dict[str, Any]] = []
    orders: list[dict[str, Any]] = []
    in_force: list[dict[str, Any]] = []
    acks: list[dict[str, Any]] = []
    attempts: list[dict[str, Any]] = []
    pending: dict[str, Any] | None = None
    speakers: dict[int, list[int]] = {}
    for line in jf.lines:
        rec = line.record
        if rec is None:
            turns.append(
                {
                    "line": line.number,
                    "type": "unreadable",
                    "problems": _problems(jf, line.number),
                }
            )
            continue
        kind = rec.get("type")
        if kind == RESUME:
            turns.append(
                {
                    "line": line.number,
                    "type": RESUME,
                    "time": rec.get("time"),
                    "text": f"the session was resumed ({rec.get('turns')} turns replayed)",
                    "problems": _problems(jf, line.number),
                }
            )
            continue
        if kind != TURN:
            continue
        for ack in rec.get("acks") or []:
            if isinstance(ack, dict):
                acks.append({**ack, "line": line.number})
        reply = rec.get("reply") or {}
        clauses = rec.get("clauses") or []
        first = clauses[0].get("kind") if clauses and isinstance(clauses[0], dict) else None
        entry: dict[str, Any] = {
            "line": line.number,
            "type": TURN,
            "turn": rec.get("turn"),
            "time": rec.get("time"),
            "step": rec.get("step"),
            "speaker": rec.get("speaker"),
            "input": rec.get("input"),
            "kind": reply.get("kind"),
            "ok": reply.get("ok"),
            "text": reply.get("text", ""),
            "order": None,
            "problems": _problems(jf, line.number),
        }
        turns.append(entry)
        spoke = rec.get("speaker")
        if spoke is None:
            spoke = (rec.get("state") or {}).get("speaker") if first == "Identify" else None
        if isinstance(spoke, int) and isinstance(rec.get("turn"), int):
            speakers.setdefault(spoke, []).append(rec["turn"])
        if pending is not None and reply.get("not_given"):  # not confirmed: not given
            attempts.append({**pending, "status": "cancelled", "resolved": line.number})
            pending = None
        if rec.get("confirm"):
            if first != "SayAgain":  # a readback said again is the same readback
                pending = {
                    "line": line.number,
                    "turn": rec.get("turn"),
                    "time": rec.get("time"),
                    "speaker": rec.get("speaker"),
                    "words": rec.get("input"),
                    "readback": reply.get("readback"),
                }
            entry["awaiting"] = True
            continue
        if first in ("Confirm", "Undo") and pending is not None and not rec.get("decision"):
            attempts.append({**pending, "status": "cancelled", "resolved": line.number})
            pending = None
            continue
        undone = reply.get("undone")
        if undone is not None and in_force:
            gone = in_force.pop()
            gone["status"] = "undone"
            gone["undone"] = {"line": line.number, "turn": rec.get("turn"), "time": rec.get("time")}
            continue
        decision = rec.get("decision")
        if decision:
            said = pending if pending is not None and decision.get("confirmed") else None
            pending = None
            order = _order_entry(jf, line.number, rec, decision, said)
            entry["order"] = order["id"]
            orders.append(order)
            in_force.append(order)
            continue
        if reply.get("kind") == "order":
            attempts.append(
                {
                    "line": line.number,
                    "turn": rec.get("turn"),
                    "time": rec.get("time"),
                    "speaker": rec.get("speaker"),
                    "words": rec.get("input"),
                    "status": "refused" if reply.get("refused") else "not committed",
                    "reply": reply.get("text"),
                }
            )
    by_agent: dict[int, list[dict[str, Any]]] = {}
    for order in orders:

        def about(agent: int, order: dict[str, Any] = order, **fields: Any) -> None:
            """One entry of the index by agent: the order's own fields, then these."""
            entry = {
                "order": order["order"],
                "order_id": order["id"],
                "line": order["line"],
                "turn": order["turn"],
                "step": order["step"],
                "words": order["words"],
                "status": order["status"],
                **fields,
            }
            by_agent.setdefault(agent, []).append(entry)

        for r in order["reroutes"]:
            about(
                r["agent"],
                step=r["step"],
                change=True,
                route=r["route"],
                old_route=order["old_routes"].get(str(r["agent"])),
                via=r["via"],
                delivery=delivery(r["via"]),
                speaker=order["speaker"],
                why=f"why-{order['line']}-agent-{r['agent']}",
            )
        for a in order["unreachable"]:
            about(a, change=False, reason="not reached: no UATM covers it; plan unchanged")
        for u in order["unable"]:
            about(u["agent"], change=False, reason=f"unable: {u['reason']}; plan unchanged")
    open_orders: list[dict[str, Any]] = []
    if pending is not None:
        open_orders.append({**pending, "status": "awaiting readback", "order_id": None})
    for order in orders:
        agents = sorted(r["agent"] for r in order["reroutes"])
        acked = sorted(
            {
                a["agent"]
                for a in acks
                if a.get("order") == order["order"] and a.get("agent") is not None
            }
        )
        order["acknowledged"] = acked
        if order["status"] == "in force" and set(agents) <= set(acked):
            continue  # every agent it rerouted acknowledged its route (or it rerouted none)
        waiting = [a for a in agents if a not in acked]
        if order["status"] == "in force":
            status = (
                "never acknowledged"
                if not acked
                else f"not yet acknowledged by agent{'s' if len(waiting) > 1 else ''} "
                + ", ".join(map(str, waiting))
            )
        else:
            status = f"undone at turn {order['undone']['turn']}, never acknowledged"
        open_orders.append(
            {
                "order_id": order["id"],
                "order": order["order"],
                "line": order["line"],
                "turn": order["turn"],
                "words": order["words"],
                "speaker": order["speaker"],
                "status": status,
            }
        )
    return {
        "format": AUDIT_FORMAT,
        "version": AUDIT_VERSION,
        "journal": {
            "path": str(jf.path),
            "lines": len(jf.lines),
            "intact": jf.intact,
            "problems": [p.to_json() for p in jf.problems],
        },
        "program": h.get("program"),
        "command": h.get("command"),
        "transcript": h.get("transcript"),
        "started": h.get("started"),
        "scenario": {
            "path": _display_path(scenario_path),
            "name": info.get("name"),
            "sha256": info.get("sha256"),
            "file": file_state,
        },
        "speaker": h.get("speaker"),
        "speakers": [{"speaker": s, "turns": ts} for s, ts in sorted(speakers.items())],
        "start": h.get("start"),
        "network": h.get("network") or {},
        "turns": turns,
        "orders": orders,
        "attempts": attempts,
        "agents": [{"agent": a, "events": evs} for a, evs in sorted(by_agent.items())],
        "open": open_orders,
        "acks": acks,
        "acks_note": NO_ACKS if not acks else ACKS_SEEN.format(n=len(acks)),
    }


def _order_entry(
    jf: JournalFile,
    number: int,
    rec: dict[str, Any],
    decision: dict[str, Any],
    said: dict[str, Any] | None,
) -> dict[str, Any]:
    reroutes = decision.get("reroutes") or []
    justification = decision.get("justification")
    per_agent: dict[str, dict[str, Any]] = {}
    full: dict[str, Any] | None = None
    if isinstance(justification, dict) and "steps" in justification:
        expl = explanation_of(justification)
        full = {"numbered": numbered(expl), "tree": tree_lines(expl)}
        for r in reroutes:
            part = sub_explanation(expl, f"rerouted({decision['order']},{r['agent']})")
            if part is not None:
                per_agent[str(r["agent"])] = {
                    "numbered": numbered(part),
                    "tree": tree_lines(part),
                    "steps": [s.to_json() for s in part.steps],
                    "roots": list(part.roots),
                    "others": part.others,
                }
    error = justification.get("error") if isinstance(justification, dict) else None
    lines = [number] + ([said["line"]] if said else [])
    return {
        "id": f"order-{number}",
        "order": decision.get("order"),
        "line": number,
        "turn": rec.get("turn"),
        "time": rec.get("time"),
        "speaker": decision.get("speaker", rec.get("speaker")),
        "through": decision.get("through"),
        "words": decision.get("words"),
        "said": said,
        "confirmed_by": rec.get("input") if said else None,
        "readback": decision.get("readback"),
        "step": decision.get("step"),
        "given_at": rec.get("step"),
        "closed": decision.get("closed") or [],
        "concerned": decision.get("concerned") or [],
        "reroutes": reroutes,
        "direct": sorted(r["agent"] for r in reroutes if len(r["via"]) == 1),
        "relayed": [{"agent": r["agent"], "via": r["via"]} for r in reroutes if len(r["via"]) > 1],
        "unreachable": decision.get("unreachable") or [],
        "unable": decision.get("unable") or [],
        "positions": decision.get("positions") or [],
        "old_routes": decision.get("old_routes") or {},
        "facts": rec.get("facts") or [],
        "reply": (rec.get("reply") or {}).get("text"),
        "justification": {
            "atoms": (justification or {}).get("atoms", [])
            if isinstance(justification, dict)
            else [],
            "error": error,
            "whole": full,
            "agents": per_agent,
        },
        "messages": rec.get("messages") or [],
        "acks": rec.get("acks") or [],
        "status": "in force",
        "undone": None,
        "problems": _problems(jf, *lines),
    }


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
    part = o["justification"]["agents"].get(str(a))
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
        from .report_html import html_report

        return html_report(data)
    if suffix in (".md", ".markdown"):
        from .report_md import markdown_report

        return markdown_report(data)
    return json.dumps(data, indent=2, ensure_ascii=False) + "\n"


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


__all__ = ["Problem", "audit_data", "register", "why_lines"]
