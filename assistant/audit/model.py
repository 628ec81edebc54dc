"""The journal model: what an audit report shows, as plain data read from a journal.

``audit_data`` reads a journal (checked by ``assistant.audit.reading.read_journal``)
into one structure of dicts, lists and strings: the scenario and who spoke, the
network, the timeline of turns, each committed order with its readback,
decision, justification, messages and acknowledgements, an index by agent of
every plan change and its cause, the orders pending or never acknowledged, and
every line the chain marks as broken.  The JSON report is that structure;
``assistant.audit.report_md`` and ``assistant.audit.report_html`` render it, with the
wording helpers here (``route``, ``party``, ...).  This module imports neither
the reports nor the commands (``assistant.audit.commands``).

Justifications are grouped by shape (``shape_groups``): the journal keeps one
graph of an order's reroutes, and each rerouted agent's part of it is cut out.
Agents whose parts are equal but for the agent's own number and the sources of
their given facts (every step's atom, English, rule and other sources, cut
where the agent's number stands alone, ``cut``; the same premises) form a
group: its first agent's explanation is written once
(``justification.agents``), with the list of the agents it applies to and the
sources of their given facts (``justification.groups``); each other agent's
explanation is the first agent's with the number replaced and its own sources
(``agent_justification``), step for step what its own part of the graph says.
The report of an order is then as long as its kinds of agents, not its agents.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from assistant.audit.chain import RESUME, TURN, file_sha256
from assistant.audit.reading import JournalFile
from assistant.explain.explainer import Explanation, Step, numbered, tree_lines
from assistant.explain.shapes import placed, shape_groups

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


def short(text: str, limit: int, ellipsis: str) -> str:
    """The first line of a reply, cut at ``limit`` (ending in ``ellipsis``); an
    explanation says how many steps follow."""
    lines = (text or "").split("\n")
    first = " ".join(lines[0].split())
    if len(first) > limit:
        first = first[: limit - len(ellipsis)].rstrip() + ellipsis
    more = len([x for x in lines[1:] if x.strip()])
    return f"{first.rstrip(':')}, in {more} step{'s' if more > 1 else ''}" if more else first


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
    return part_of(expl, [root.id])


def part_of(expl: Explanation, roots: list[int]) -> Explanation:
    """The steps of ``expl`` that steps ``roots`` rest on, renumbered (premises first,
    in their order: as ``Explainer`` numbers them)."""
    order: list[int] = []
    placed: set[int] = set()
    steps_of = expl.steps

    def place(i: int) -> None:
        if i in placed:
            return
        placed.add(i)
        for p in steps_of[i - 1].premises:
            place(p)
        order.append(i)

    for r in roots:
        place(r)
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
        for s in (steps_of[i - 1] for i in order)
    )
    return Explanation(steps, tuple(ids[r] for r in roots), expl.others)


def _number(agent: int) -> re.Pattern[str]:
    """The agent's number where it stands alone (not inside a longer number)."""
    return re.compile(rf"(?<![0-9]){agent}(?![0-9])")


def _given(s: Step) -> bool:
    """A given fact: its source is where it was given (a line of the agent's own)."""
    return s.leaf and s.holds


def renamed(
    expl: Explanation, agent: int, other: int, given: list[str] | None = None
) -> Explanation:
    """``expl`` (of ``agent``) for ``other``: its number written wherever the agent's
    stands alone (the inverse of ``cut``), and ``given``: the sources
    of its given facts, in order (a group's ``sources``)."""
    number = _number(agent)
    word = str(other)
    where = iter(given or [])

    def put(text: str) -> str:
        return text if agent == other else number.sub(word, text)

    steps = tuple(
        s._replace(
            atom=put(s.atom),
            text=put(s.text),
            source=next(where, s.source) if given is not None and _given(s) else put(s.source),
            rule=None if s.rule is None else put(s.rule),
        )
        for s in expl.steps
    )
    return Explanation(steps, expl.roots, expl.others)


def justification_entry(part: Explanation) -> dict[str, Any]:
    """One agent's explanation as the report holds it."""
    return {
        "numbered": numbered(part),
        "tree": tree_lines(part),
        "steps": [s.to_json() for s in part.steps],
        "roots": list(part.roots),
        "others": part.others,
    }


def _explanation(steps: list[dict[str, Any]], order: list[int], others: bool) -> Explanation:
    """The journaled steps ``order`` (``_placed``) as an explanation, renumbered."""
    ids = {old: new for new, old in enumerate(order, start=1)}
    made = []
    for i in order:
        s = steps[i - 1]
        made.append(
            Step(
                ids[i],
                str(s["atom"]),
                bool(s["holds"]),
                str(s["text"]),
                str(s.get("source") or ""),
                s.get("rule"),
                tuple(ids[p] for p in s.get("premises", ()) if p in ids),
                bool(s.get("hidden", False)),
                bool(s.get("leaf", False)),
            )
        )
    return Explanation(tuple(made), (ids[order[-1]],) if order else (), others)


def journaled_groups(
    justification: dict[str, Any], order: int, rerouted: list[int]
) -> tuple[dict[str, tuple[int, list[int]]], list[dict[str, Any]]]:
    """The groups of an order's justification: as the journal wrote them (its
    ``groups``, each first agent's part in its graph), else found in its graph
    (a journal that kept every agent's part: ``shape_groups``)."""
    steps = justification["steps"]
    written = justification.get("groups")
    if not isinstance(written, list):
        return shape_groups(steps, order, rerouted)
    index = {s["atom"]: s["id"] for s in steps if s["holds"]}
    firsts: dict[str, tuple[int, list[int]]] = {}
    for g in written:
        root = index.get(f"rerouted({order},{g['first']})")
        if root is not None:
            firsts[str(g["first"])] = (root, placed(steps, [root]))
    return firsts, [g for g in written if str(g["first"]) in firsts]


def agent_justification(order: dict[str, Any], agent: int) -> dict[str, Any] | None:
    """The explanation of one agent's reroute by an order of the model: its own
    entry (the first of its group), or its group's first agent's renamed."""
    j = order["justification"]
    entry = j["agents"].get(str(agent))
    if entry is not None:
        return dict(entry)
    group = next((g for g in j.get("groups", []) if agent in g["agents"]), None)
    if group is None:
        return None
    first = j["agents"].get(str(group["first"]))
    if first is None:
        return None
    given = group.get("sources", {}).get(str(agent))
    part = renamed(explanation_of(first), group["first"], agent, given)
    return {**justification_entry(part), "same_as": group["first"]}


def others_of(group: dict[str, Any]) -> list[int]:
    """The agents of a group but its first."""
    return [a for a in group["agents"] if a != group["first"]]


def agent_ranges(ids: Iterable[int]) -> str:
    """``agents 4, 7-12 and 15``: runs of consecutive numbers as ranges."""
    runs: list[list[int]] = []
    for a in sorted(ids):
        if runs and a == runs[-1][1] + 1:
            runs[-1][1] = a
        else:
            runs.append([a, a])
    if not runs:
        return "no agent"
    words = [str(a) if a == b else f"{a}-{b}" for a, b in runs]
    many = len(runs) > 1 or runs[0][0] != runs[0][1]
    return ("agents " if many else "agent ") + join(words)


def same_as_line(group: dict[str, Any]) -> str:
    """What a group's explanation says of the other agents it applies to."""
    others = others_of(group)
    return (
        f"The same steps explain the reroute of {agent_ranges(others)} ({len(others):,} "
        f"agent{'s' if len(others) != 1 else ''}), each with its own number in place of "
        f"{group['first']}'s and the lines of its own given facts."
    )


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
    groups: list[dict[str, Any]] = []
    full: dict[str, Any] | None = None
    if isinstance(justification, dict) and "steps" in justification:
        steps, others = justification["steps"], bool(justification.get("others", False))
        rerouted = [r["agent"] for r in reroutes]
        firsts, groups = journaled_groups(justification, decision["order"], rerouted)
        for a, (_, part) in firsts.items():
            per_agent[a] = justification_entry(_explanation(steps, part, others))
        if any(len(g["agents"]) > 1 for g in groups):
            # the graph of the groups' first agents: the others' are theirs, renamed
            roots = [root for root, _ in firsts.values()]
            expl = _explanation(steps, placed(steps, roots), others)
            ids = {s.atom: s.id for s in expl.steps if s.holds}
            expl = Explanation(
                expl.steps, tuple(ids[steps[r - 1]["atom"]] for r in roots), expl.others
            )
        else:
            expl = explanation_of(justification)
        full = {"numbered": numbered(expl), "tree": tree_lines(expl)}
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
            "groups": groups,
        },
        "messages": rec.get("messages") or [],
        "acks": rec.get("acks") or [],
        "status": "in force",
        "undone": None,
        "problems": _problems(jf, *lines),
    }
