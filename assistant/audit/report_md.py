"""The Markdown audit report: ``uatm audit report JOURNAL -o report.md``.

It reads well as plain text in a terminal: no HTML, paragraphs and list items
wrapped at 100 columns, tables padded so that their columns line up.  It holds
what the HTML report holds, less the pictures (the network is described in
words and tables, messages are listed).  The input is the journal model,
``audit_model.audit_data``; the explanations of a group of agents that share a
shape are written once, with the list of the agents.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable
from typing import Any

from assistant.audit.model import (
    agent_ranges,
    agents,
    delivery,
    others_of,
    party,
    readback,
    route,
    short,
    vp,
    who,
)

WIDTH = 100


def wrap(text: str, first: str = "", rest: str | None = None) -> list[str]:
    """``text`` wrapped at ``WIDTH``, the first line after ``first``, the others after ``rest``."""
    rest = " " * len(first) if rest is None else rest
    return textwrap.wrap(
        " ".join(text.split()),
        WIDTH,
        initial_indent=first,
        subsequent_indent=rest,
        break_long_words=False,
        break_on_hyphens=False,
    ) or [first.rstrip()]


def item(text: str, bullet: str = "- ") -> list[str]:
    return wrap(text, bullet)


def table(head: list[str], rows: Iterable[list[str]]) -> list[str]:
    """A pipe table with its columns padded."""
    body = [[" ".join(c.split()).replace("|", "\\|") for c in row] for row in rows]
    widths = [max([len(h), *(len(r[i]) for r in body)]) for i, h in enumerate(head)]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"

    return [line(head), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(line, body)]


def ranges(pairs: list[list[int]]) -> str:
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in pairs)


def marks(problems: list[dict[str, Any]]) -> str:
    return "; ".join(f"(!) line {p['line']}: {p['message']}" for p in problems)


def markdown_report(data: dict[str, Any]) -> str:
    """The whole report as Markdown text."""
    out: list[str] = []
    j = data["journal"]
    name = j["path"].replace("\\", "/").rsplit("/", 1)[-1]
    out += [f"# Audit report: {name}", ""]
    if not j["intact"]:
        out += [
            "> **WARNING: the journal's chain is broken.** The lines below marked (!) were",
            ">",
        ]
        for p in j["problems"]:
            out += wrap(f"line {p['line']}: {p['message']}.", "> - ", ">   ")
        out += [
            ">",
            "> What they say cannot be trusted; everything else is shown as journaled.",
            "",
        ]
    out += _summary(data)
    out += _network(data)
    out += _timeline(data)
    out += _orders(data)
    out += _agents(data)
    out += _open(data)
    out += _integrity(data)
    while out and not out[-1]:
        out.pop()
    return "\n".join(out) + "\n"


def _summary(data: dict[str, Any]) -> list[str]:
    sc = data["scenario"]
    out = ["## The session", ""]
    out += item(f"Journal: {data['journal']['path']} ({data['journal']['lines']} lines).")
    state = {
        "unchanged": "unchanged since the journal was written",
        "changed": "CHANGED since the journal was written",
        "missing": "missing now",
    }.get(sc["file"], sc["file"])
    out += item(f"Scenario: {sc['path']} ({state}; SHA-256 {sc['sha256']}).")
    command = data.get("command") or "session"
    if data.get("transcript"):
        command += f" {data['transcript']}"
    out += item(f"Program: {data['program']}, command: uatm {command}.")
    out += item(f"Started: {data['started']}, at step {data['start']}.")
    spoke = [f"{who(s['speaker'])} (turns {_numbers(s['turns'])})" for s in data["speakers"]]
    out += item("Who spoke: " + ("; ".join(spoke) if spoke else "nobody said who they are") + ".")
    n = len(data["orders"])
    out += item(
        f"Turns: {sum(1 for t in data['turns'] if t['type'] == 'turn')}; orders committed: {n}."
    )
    return out + [""]


def _numbers(values: list[int]) -> str:
    return ranges(_runs(values))


def _runs(values: list[int]) -> list[list[int]]:
    out: list[list[int]] = []
    for v in sorted(set(values)):
        if out and v == out[-1][1] + 1:
            out[-1][1] = v
        else:
            out.append([v, v])
    return out


def _network(data: dict[str, Any]) -> list[str]:
    net = data["network"]
    if not net:
        return []
    uatms = net.get("uatms", [])
    out = ["## The network", ""]
    linked = {c["from"] for c in net["corridors"]} | {c["to"] for c in net["corridors"]}
    alone = [v for v in net["vertiports"] if v not in linked]
    text = f"Vertiports: {', '.join(vp(v) for v in net['vertiports'])}."
    if alone:
        text += f" Without corridors: {', '.join(vp(v) for v in alone)}."
    out += wrap(text) + [""]
    cov: dict[tuple[int, int, int], list[list[int]]] = {
        (c["uatm"], c["from"], c["to"]): c["ranges"] for c in net["coverage"]
    }
    closed = {tuple(c): o for o in data["orders"] for c in o["closed"] if o["status"] == "in force"}
    rows = []
    for c in net["corridors"]:
        u, v = c["from"], c["to"]
        state = f"closed by order {closed[(u, v)]['order']}" if (u, v) in closed else "open"
        rows.append(
            [
                f"{vp(u)} -> {vp(v)}",
                str(c["waypoints"]),
                *(ranges(cov.get((m, u, v), [])) or "-" for m in uatms),
                state,
            ]
        )
    out += table(["corridor", "waypoints", *(f"UATM {m} covers" for m in uatms), "state"], rows) + [
        ""
    ]
    covers: dict[int, list[int]] = {}
    for c in net["covers"]:
        covers.setdefault(c["uatm"], []).append(c["vertiport"])
    for m in uatms:
        vs = covers.get(m, [])
        out += item(
            f"UATM {m} covers {', '.join(vp(v) for v in sorted(vs)) if vs else 'no vertiport'}."
        )
    out.append("")
    plans = {p["agent"]: p["route"] for p in net.get("plans", [])}
    rows = [
        [
            str(p["agent"]),
            f"waypoint {p['waypoint']} of {vp(p['from'])} -> {vp(p['to'])}",
            route(plans.get(p["agent"], [])) or "-",
        ]
        for p in net["positions"]
    ]
    if rows:
        out += [f"Agents at step {net.get('step')}:", ""]
        out += table(["agent", "position", "plan"], rows) + [""]
    return out


def _timeline(data: dict[str, Any]) -> list[str]:
    out = ["## Timeline", ""]
    for t in data["turns"]:
        mark = "(!) " if t["problems"] else ""
        if t["type"] == "unreadable":
            out += item(f"{mark}Line {t['line']}: an unreadable line.")
        elif t["type"] == "resume":
            out += item(f"{mark}Line {t['line']}: {t['text']}.")
        else:
            by = vp(t["speaker"]) if t["speaker"] is not None else "a manager not yet identified"
            what = ""
            if t.get("order"):
                what = "[order committed] "
            elif t.get("awaiting"):
                what = "[read back, awaiting confirmation] "
            elif t["kind"] == "error":
                what = "[not understood] "
            out += item(
                f'{mark}Line {t["line"]}, turn {t["turn"]}, step {t["step"]}, {by}: "{t["input"]}" '
                f"-> {what}{short(t['text'], 90, '...')}"
            )
        if t["problems"]:
            out += wrap(marks(t["problems"]), "  ")
    return out + [""]


def _orders(data: dict[str, Any]) -> list[str]:
    out = ["## Orders and reports", ""]
    if not data["orders"]:
        out += ["No order was committed.", ""]
    for o in data["orders"]:
        out += _order(data, o)
    for a in data["attempts"]:
        out += item(
            f'Not committed ({a["status"]}): "{a["words"]}", {who(a["speaker"])}, turn '
            f"{a['turn']} (line {a['line']})" + (f": {a['reply']}" if a.get("reply") else ".")
        )
    if data["attempts"]:
        out.append("")
    return out


def _order(data: dict[str, Any], o: dict[str, Any]) -> list[str]:
    mark = " (!)" if o["problems"] else ""
    out = [f"### Order {o['order']}: journal line {o['line']}, turn {o['turn']}{mark}", ""]
    if o["problems"]:
        out += item(marks(o["problems"]))
    said = o.get("said")
    asked = f"{who(o['speaker'])}, through UATM {o['through']}, at step {o['given_at']}"
    if said:
        asked += f"; said at turn {said['turn']} (line {said['line']})"
    out += item(f"Asked by {asked}.")
    out += item(f'Words: "{o["words"]}"')
    out += item(
        f"Readback: {readback(o['readback'])}"
        + (
            f' Confirmed with "{o["confirmed_by"]}" at turn {o["turn"]}.'
            if o["confirmed_by"]
            else ""
        )
    )
    out += item(f"Reply: {o['reply']}")
    if o["status"] == "undone":
        out += item(f"Undone at turn {o['undone']['turn']} (line {o['undone']['line']}).")
    out.append("")
    out += ["Decision:", ""]
    for c in o["closed"]:
        out += item(f"{route(c)} closed to new routes.")
    if o["reroutes"]:
        out += item(
            f"Rerouted at step {o['step']}: {agents(r['agent'] for r in o['reroutes'])}"
            f"; directly: {agents(o['direct'])}; relayed: "
            + (
                ", ".join(
                    f"agent {r['agent']} by {', '.join(f'UATM {m}' for m in r['via'][1:])}"
                    for r in o["relayed"]
                )
                or "none"
            )
            + "."
        )
    else:
        out += item("No agent rerouted.")
    out += item(f"Not reached: {agents(o['unreachable']) if o['unreachable'] else 'none'}.")
    for u in o["unable"]:
        out += item(f"Unable: agent {u['agent']}: {u['reason']}.")
    out.append("")
    if o["reroutes"]:
        rows = [
            [
                str(r["agent"]),
                route(o["old_routes"].get(str(r["agent"]), [])) or "-",
                route(r["route"]),
                str(r["step"]),
                delivery(r["via"]),
            ]
            for r in o["reroutes"]
        ]
        out += table(["agent", "old route", "new route", "from step", "delivered"], rows) + [""]
    j = o["justification"]
    if j["error"]:
        out += item(f"The justification could not be made: {j['error']}") + [""]
    grouped = {a: g for g in j.get("groups", []) for a in g["agents"]}
    for r in o["reroutes"]:
        group = grouped.get(r["agent"])
        if group is not None and group["first"] != r["agent"]:
            continue  # written with its group's first agent
        part = j["agents"].get(str(r["agent"]))
        others = others_of(group) if group is not None else []
        if others:
            out += [
                f"#### Why agent {r['agent']} and {len(others):,} other"
                f"{'s' if len(others) > 1 else ''} were rerouted",
                "",
            ]
            out += wrap(
                f"The same steps explain the reroute of {agent_ranges(others)}: each with its "
                f"own number in place of {r['agent']}'s and the lines of its own given facts "
                '(uatm audit why JOURNAL "agent N" writes them out).'
            ) + [""]
        else:
            out += [f"#### Why agent {r['agent']} was rerouted", ""]
        if part is None:
            out += ["(no justification was journaled)", ""]
            continue
        for step in part["numbered"]:
            number, _, text = step.partition(". ")
            if number.isdigit():
                out += wrap(text, f"{number}. ", " " * (len(number) + 2))
            else:
                out += wrap(step)
        out.append("")
    out += ["#### Messages", ""]
    if o["messages"]:
        for k, m in enumerate(o["messages"], start=1):
            said = (
                f"{party(m['from'])} -> {party(m['to'])}: {m['kind']}, step {m['step']}: {m['text']}"
                if m.get("derived")
                else f"step {m['step']}: {m['text']}"
            )
            out += wrap(
                said,
                f"{k}. ",
                " " * (len(str(k)) + 2),
            )
        derived = any(m.get("derived") for m in o["messages"])
        out += [""]
        if derived:
            out += ["(Derived from each reroute's delivery path.)", ""]
    else:
        out += ["No message was sent.", ""]
    out += ["#### Acknowledgements", ""]
    acks = [a for a in data["acks"] if a.get("order") == o["order"]]
    if acks:
        for a in acks:
            out += wrap(f"- step {a['step']}: {a['text']}")
        out.append("")
    else:
        out += wrap(data["acks_note"]) + [""]
    return out


def _agents(data: dict[str, Any]) -> list[str]:
    out = ["## Agents: every plan change and its cause", ""]
    if not data["agents"]:
        return out + ["No agent's plan changed.", ""]
    for entry in data["agents"]:
        out += [f"### Agent {entry['agent']}", ""]
        for e in entry["events"]:
            undone = " (undone)" if e["status"] == "undone" else ""
            if e["change"]:
                was = route(e["old_route"]) if e.get("old_route") else "its plan"
                text = (
                    f"Step {e['step']}: {was} became {route(e['route'])}, {e['delivery']}{undone}. "
                    f"Cause: order {e['order']} (line {e['line']}, turn {e['turn']}), "
                    f'{who(e["speaker"])}: "{e["words"]}"'
                )
            else:
                text = f"Order {e['order']} (line {e['line']}, turn {e['turn']}): {e['reason']}{undone}."
            out += item(text)
        out.append("")
    return out


def _open(data: dict[str, Any]) -> list[str]:
    out = ["## Orders pending or never acknowledged", ""]
    if not data["open"]:
        return out + ["None.", ""]
    for o in data["open"]:
        if o["status"] == "awaiting readback":
            out += item(
                f'Awaiting readback: "{o["words"]}", {who(o["speaker"])}, turn {o["turn"]} '
                f"(line {o['line']}): {o.get('readback') or ''}"
            )
        else:
            out += item(
                f"Order {o['order']} (line {o['line']}, turn {o['turn']}), {who(o['speaker'])}: "
                f'"{o["words"]}": {o["status"]}.'
            )
    return out + [""]


def _integrity(data: dict[str, Any]) -> list[str]:
    j = data["journal"]
    out = ["## The journal's chain", ""]
    if j["intact"]:
        out += wrap(
            f"Intact: each of the {j['lines']} lines matches its own SHA-256 and the hash the next "
            "line holds of it, and no entry is missing or out of order."
        )
    else:
        out += wrap(f"Broken ({len(j['problems'])} lines marked):")
        for p in j["problems"]:
            out += item(f"line {p['line']} ({p['kind']}): {p['message']}.")
    return out + [""]
