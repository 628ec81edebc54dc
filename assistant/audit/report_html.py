"""The HTML audit report: ``uatm audit report JOURNAL -o report.html``.

One self-contained file: inline CSS and SVG, no script or font or picture
fetched from anywhere (the one inline script only opens the collapsed trees
before printing).  It shows the session, a picture of the network (vertiports
in layers by breadth-first search from the smallest one, corridors as arrows
with their waypoint counts, each UATM's coverage as coloured bands over the
waypoints it covers and rings around the vertiports, agents as dots where they
were, six rows of them beside a corridor and a count of the others, rerouted
agents and their new routes highlighted), the timeline of turns,
each order with its readback, decision, justification (numbered, and as a
collapsible tree), message sequence chart and acknowledgements, an index by
agent, and the orders pending or never acknowledged.  A broken chain gets a
banner and a mark on every line concerned.

Elements tests and scripts can rely on: ``svg#network``, ``section#order-L``
(``L``: the journal line of the order), ``details#why-L-agent-A`` (class
``justification``, ``data-agent``; for a group of agents that share a shape,
the first one's, with ``data-agents`` and a ``span#why-L-agent-A`` inside it for
each other agent), ``section#agent-A``, ``svg#messages-L``,
``section#pending``, ``div#chain-broken``, and ``data-broken="true"`` on
every marked element.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from html import escape
from typing import Any

from assistant.audit.model import (
    agent_ranges,
    agents,
    delivery,
    explanation_of,
    others_of,
    party,
    readback,
    route,
    short,
    vp,
    who,
)
from assistant.explain.explainer import Explanation, Step

#: One colour per UATM (colour-blind safe, then greys), by rank.
PALETTE = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666")
NEW_ROUTE = "#2563eb"
#: Rows of agents' dots beside a corridor; the agents past them are counted (``+N``).
DOT_ROWS = 6
CLOSED = "#dc2626"

CSS = """
:root { --ink: #1f2328; --muted: #59636e; --line: #d1d9e0; --soft: #f6f8fa;
  --new: #2563eb; --bad: #dc2626; }
* { box-sizing: border-box; }
body { font: 15px/1.5 "DejaVu Sans", "Liberation Sans", Arial, sans-serif; color: var(--ink);
  margin: 0; background: #fff; }
main { max-width: 1180px; margin: 0 auto; padding: 24px 32px 48px; }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 20px; margin: 36px 0 10px; padding-bottom: 4px; border-bottom: 1px solid var(--line); }
h3 { font-size: 17px; margin: 24px 0 8px; }
h4 { font-size: 15px; margin: 16px 0 6px; }
p.lead { color: var(--muted); margin: 0 0 16px; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 4px 16px; margin: 0; }
dl.facts dt { font-weight: bold; color: var(--muted); }
dl.facts dd { margin: 0; }
code, .mono { font-family: "DejaVu Sans Mono", "Liberation Mono", monospace; font-size: 13px; }
table { border-collapse: collapse; width: 100%; margin: 6px 0 12px; font-size: 14px; }
th, td { border: 1px solid var(--line); padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: var(--soft); }
td.num { text-align: right; white-space: nowrap; }
tr.order-row td { background: #eef4ff; }
.badge { display: inline-block; padding: 0 6px; border-radius: 8px; font-size: 12px;
  background: var(--soft); border: 1px solid var(--line); white-space: nowrap; }
.badge.order { background: #dbe7ff; border-color: #9bb8f5; }
.badge.undone { background: #fff3cd; border-color: #e5c96b; }
.badge.broken, .broken-mark { background: #fde2e2; border-color: var(--bad); color: #8b0000; }
.banner { border: 2px solid var(--bad); background: #fde2e2; padding: 12px 16px; margin: 16px 0;
  border-radius: 6px; }
.banner strong { color: #8b0000; }
[data-broken="true"] { outline: 2px solid var(--bad); outline-offset: 2px; }
.banner[data-broken="true"] { outline: none; }
section.order { border: 1px solid var(--line); border-radius: 8px; padding: 4px 18px 12px;
  margin: 18px 0; break-inside: avoid-page; }
blockquote.words { margin: 6px 0; padding: 6px 12px; border-left: 4px solid var(--new);
  background: var(--soft); font-size: 16px; }
.readback { font-style: italic; }
details { margin: 6px 0; }
details > summary { cursor: pointer; font-weight: bold; }
details.justification { border-left: 3px solid var(--new); padding-left: 10px; }
details.tree { font-weight: normal; }
details.tree > summary { font-weight: normal; color: var(--muted); }
ol.steps { margin: 6px 0; padding-left: 28px; }
ol.steps li { margin: 2px 0; }
ul.tree, ul.tree ul { list-style: none; padding-left: 18px; margin: 2px 0;
  border-left: 1px dotted var(--line); }
ul.tree li { margin: 2px 0; }
ul.tree .src { color: var(--muted); font-size: 13px; }
ul.tree .not { color: #8b0000; font-weight: bold; }
.figure { overflow-x: auto; border: 1px solid var(--line); border-radius: 8px; padding: 8px;
  background: #fff; }
.figure svg { display: block; margin: 0 auto; max-width: 100%; height: auto; }
figcaption { color: var(--muted); font-size: 13px; margin-top: 6px; }
.muted { color: var(--muted); }
.agent-index section { margin: 10px 0; }
@media print {
  main { max-width: none; padding: 0; }
  body { font-size: 11pt; }
  h2 { break-after: avoid-page; }
  .figure, tr, li { break-inside: avoid-page; }
  .figure { overflow: visible; border: none; }
  a { color: inherit; text-decoration: none; }
}
"""

SCRIPT = (
    "window.addEventListener('beforeprint',function(){"
    "document.querySelectorAll('details').forEach(function(d){d.open=true;});});"
)


def e(value: Any) -> str:
    """Text for HTML, escaped."""
    return escape("" if value is None else str(value), quote=True)


def html_report(data: dict[str, Any]) -> str:
    """The whole report as one HTML document."""
    j = data["journal"]
    name = j["path"].replace("\\", "/").rsplit("/", 1)[-1]
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>Audit report: {e(name)}</title>",
        f"<style>{CSS}</style>",
        f"<script>{SCRIPT}</script>",
        "</head><body><main>",
        f"<h1>Audit report: {e(name)}</h1>",
        '<p class="lead">Every order of the session traced to the manager\'s words, from the '
        "journal of the session.</p>",
    ]
    if not j["intact"]:
        items = "".join(
            f'<li><a href="#line-{p["line"]}">line {p["line"]}</a>: {e(p["message"])}</li>'
            for p in j["problems"]
        )
        parts.append(
            '<div id="chain-broken" class="banner" role="alert" data-broken="true">'
            "<strong>The journal's chain is broken.</strong> What the lines marked below say "
            f"cannot be trusted; everything else is shown as journaled.<ul>{items}</ul></div>"
        )
    parts += [
        _session(data),
        _network_section(data),
        _timeline(data),
        _orders(data),
        _agents(data),
        _open(data),
        _integrity(data),
        "</main></body></html>",
    ]
    return "\n".join(parts) + "\n"


def _broken(problems: list[dict[str, Any]]) -> str:
    return ' data-broken="true"' if problems else ""


def _marks(problems: list[dict[str, Any]]) -> str:
    return "".join(
        f' <span class="badge broken" title="{e(p["message"])}">line {p["line"]}: {e(p["kind"])}</span>'
        for p in problems
    )


# ------------------------------------------------------------------ the session


def _session(data: dict[str, Any]) -> str:
    sc = data["scenario"]
    state = {
        "unchanged": "unchanged since the journal was written",
        "changed": "changed since the journal was written",
        "missing": "missing now",
    }.get(sc["file"], sc["file"])
    command = data.get("command") or "session"
    if data.get("transcript"):
        command += f" {data['transcript']}"
    spoke = "; ".join(
        f"{e(who(s['speaker']))} (turns {e(_numbers(s['turns']))})" for s in data["speakers"]
    )
    n_turns = sum(1 for t in data["turns"] if t["type"] == "turn")
    rows = [
        (
            "Journal",
            f"<code>{e(data['journal']['path'])}</code> ({data['journal']['lines']} lines)",
        ),
        (
            "Scenario",
            f"<code>{e(sc['path'])}</code> &mdash; {e(state)}<br>"
            f'<span class="mono muted">SHA-256 {e(sc["sha256"])}</span>',
        ),
        ("Program", f"{e(data['program'])}, <code>uatm {e(command)}</code>"),
        ("Started", f"{e(data['started'])}, at step {e(data['start'])}"),
        ("Who spoke", spoke or "nobody said who they are"),
        ("Turns", f"{n_turns}; orders committed: {len(data['orders'])}"),
    ]
    body = "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in rows)
    return f'<section id="session"><h2>The session</h2><dl class="facts">{body}</dl></section>'


def _numbers(values: list[int]) -> str:
    runs: list[list[int]] = []
    for v in sorted(set(values)):
        if runs and v == runs[-1][1] + 1:
            runs[-1][1] = v
        else:
            runs.append([v, v])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in runs)


# ------------------------------------------------------------------ the network


@dataclass(frozen=True)
class Pt:
    x: float
    y: float


def layout(vertiports: list[int], corridors: list[tuple[int, int]]) -> dict[int, Pt]:
    """Vertiport positions: each connected group in columns by breadth-first search
    from its smallest vertiport (so every corridor joins the same or neighbouring
    columns), groups side by side; vertiports without corridors in a row below."""
    col_w, row_h, margin = 370.0, 200.0, 80.0
    near: dict[int, set[int]] = {v: set() for v in vertiports}
    for u, v in corridors:
        near.setdefault(u, set()).add(v)
        near.setdefault(v, set()).add(u)
    seen: set[int] = set()
    groups: list[list[list[int]]] = []
    for start in sorted(near):
        if start in seen or not near[start] - {start}:
            continue
        layers: list[list[int]] = [[start]]
        seen.add(start)
        depth = {start: 0}
        queue = deque([start])
        while queue:
            u = queue.popleft()
            for w in sorted(near[u]):
                if w not in seen:
                    seen.add(w)
                    depth[w] = depth[u] + 1
                    if depth[w] == len(layers):
                        layers.append([])
                    layers[depth[w]].append(w)
                    queue.append(w)
        groups.append(layers)
    # order within a column by the mean row of the neighbours in the column before
    for layers in groups:
        rank = {v: float(i) for i, v in enumerate(layers[0])}
        for k in range(1, len(layers)):
            keys: dict[int, tuple[float, int]] = {}
            for v in layers[k]:
                before = [rank[w] for w in near[v] if w in layers[k - 1]]
                keys[v] = (sum(before) / len(before) if before else 0.0, v)
            layers[k].sort(key=keys.__getitem__)
            rank.update({v: float(i) for i, v in enumerate(layers[k])})
    tallest = max((len(layer) for layers in groups for layer in layers), default=1)
    pos: dict[int, Pt] = {}
    column = 0
    for layers in groups:
        for k, layer in enumerate(layers):
            top = margin + (tallest - len(layer)) * row_h / 2
            for i, v in enumerate(layer):
                pos[v] = Pt(margin + (column + k) * col_w, top + i * row_h)
        column += len(layers)
    alone = [v for v in sorted(vertiports) if v not in pos]
    y = margin + (tallest - 1) * row_h + (row_h * 0.8 if pos else 0)
    per_row = max(4, column * 3)
    for i, v in enumerate(alone):
        pos[v] = Pt(margin + (i % per_row) * 90.0, y + (i // per_row) * 80.0)
    return pos


class Edge:
    """A corridor drawn as a straight line between the rims of its vertiports."""

    def __init__(self, a: Pt, b: Pt, trim_a: float, trim_b: float, bend: float = 0.0) -> None:
        dx, dy = b.x - a.x, b.y - a.y
        length = math.hypot(dx, dy) or 1.0
        self.ux, self.uy = dx / length, dy / length
        # normal to the left of the direction of travel (screen coordinates)
        self.nx, self.ny = self.uy, -self.ux
        sx, sy = a.x + self.nx * bend, a.y + self.ny * bend
        self.a = Pt(sx + self.ux * trim_a, sy + self.uy * trim_a)
        self.b = Pt(sx + dx - self.ux * trim_b, sy + dy - self.uy * trim_b)
        self.length = math.hypot(self.b.x - self.a.x, self.b.y - self.a.y)

    def at(self, t: float, offset: float = 0.0) -> Pt:
        """The point a fraction ``t`` along, ``offset`` to the left."""
        return Pt(
            self.a.x + (self.b.x - self.a.x) * t + self.nx * offset,
            self.a.y + (self.b.y - self.a.y) * t + self.ny * offset,
        )


def _f(x: float) -> str:
    return f"{x:.1f}"


def network_svg(data: dict[str, Any]) -> str:
    """The network as an inline SVG picture."""
    net = data["network"]
    uatms: list[int] = net.get("uatms", [])
    colour = {m: PALETTE[i % len(PALETTE)] for i, m in enumerate(uatms)}
    corridors = [(c["from"], c["to"]) for c in net["corridors"]]
    pos = layout(net["vertiports"], corridors)
    rings: dict[int, list[int]] = {}
    for c in net["covers"]:
        rings.setdefault(c["vertiport"], []).append(c["uatm"])
    radius = 21.0

    def rim(v: int) -> float:
        return radius + 7.0 * len(rings.get(v, [])) + 6.0

    live = [o for o in data["orders"] if o["status"] == "in force"]
    closed = {tuple(c): o for o in live for c in o["closed"]}
    rerouted: dict[int, dict[str, Any]] = {}
    new_legs: set[tuple[int, int]] = set()
    for o in live:
        for r in o["reroutes"]:
            rerouted[r["agent"]] = {"order": o, "route": r["route"]}
            new_legs.update(zip(r["route"], r["route"][1:]))
    edges: dict[tuple[int, int], Edge] = {}
    pairs = set(corridors)
    for u, v in corridors:
        if u not in pos or v not in pos:
            continue
        bend = 9.0 if (v, u) in pairs else 0.0
        edges[(u, v)] = Edge(pos[u], pos[v], rim(u), rim(v) + 3.0, bend)
    coverage: dict[tuple[int, int], list[tuple[int, list[list[int]]]]] = {}
    for c in net["coverage"]:
        coverage.setdefault((c["from"], c["to"]), []).append((c["uatm"], c["ranges"]))
    info = {(c["from"], c["to"]): c for c in net["corridors"]}
    band = {m: 9.0 + 8.0 * i for i, m in enumerate(uatms)}
    linked = [pos[v] for c in corridors for v in c if v in pos]
    centre = (
        Pt(sum(p.x for p in linked) / len(linked), sum(p.y for p in linked) / len(linked))
        if linked
        else Pt(0.0, 0.0)
    )
    label_offset = 9.0 + 8.0 * len(uatms) + 12.0

    far_right = max(p.x for p in pos.values()) + 70.0 if pos else 400.0
    height = max(p.y for p in pos.values()) + 80.0 if pos else 200.0
    legend_y = height + 10.0
    height = legend_y + 58.0
    out = [
        "<defs>"
        '<marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" markerHeight="7" '
        'orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#444"/></marker>'
        f'<marker id="arrow-new" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="6" '
        f'markerHeight="6" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="{NEW_ROUTE}"/></marker>'
        "</defs>",
        '<rect x="0" y="0" width="100%" height="100%" fill="#ffffff"/>',
    ]
    # new routes under everything
    for (u, v), edge in edges.items():
        if (u, v) in new_legs:
            out.append(
                f'<line class="new-route" data-from="{u}" data-to="{v}" x1="{_f(edge.a.x)}" '
                f'y1="{_f(edge.a.y)}" x2="{_f(edge.b.x)}" y2="{_f(edge.b.y)}" stroke="{NEW_ROUTE}" '
                'stroke-opacity="0.28" stroke-width="16" stroke-linecap="round"/>'
            )
    # coverage bands
    for (u, v), edge in edges.items():
        c = info[(u, v)]
        first, last = c.get("first"), c.get("last")
        if first is None or last is None:
            continue
        span = last - first + 1
        for m, runs in coverage.get((u, v), []):
            for lo, hi in runs:
                t0 = (lo - first) / span
                t1 = (hi - first + 1) / span
                p, q = edge.at(t0, band[m]), edge.at(t1, band[m])
                out.append(
                    f'<line class="coverage" data-uatm="{m}" data-from="{u}" data-to="{v}" '
                    f'data-waypoints="{lo}-{hi}" x1="{_f(p.x)}" y1="{_f(p.y)}" x2="{_f(q.x)}" '
                    f'y2="{_f(q.y)}" stroke="{colour[m]}" stroke-width="6" stroke-opacity="0.8">'
                    f"<title>UATM {m} covers waypoints {lo}-{hi} of {vp(u)} -&gt; {vp(v)}</title></line>"
                )
    # corridors
    for (u, v), edge in edges.items():
        c = info[(u, v)]
        is_closed = (u, v) in closed
        stroke = CLOSED if is_closed else "#444"
        dash = ' stroke-dasharray="7 5"' if is_closed or not c["waypoints"] else ""
        out.append(
            f'<line class="corridor" data-from="{u}" data-to="{v}" data-waypoints="{c["waypoints"]}" '
            f'x1="{_f(edge.a.x)}" y1="{_f(edge.a.y)}" x2="{_f(edge.b.x)}" y2="{_f(edge.b.y)}" '
            f'stroke="{stroke}" stroke-width="2.5"{dash} marker-end="url(#arrow)">'
            f"<title>{vp(u)} -&gt; {vp(v)}: {c['waypoints']} waypoints</title></line>"
        )
        words = f"{c['waypoints']} wp" if c["waypoints"] else "0 wp (no waypoints)"
        text = f"{vp(u)}\u2192{vp(v)} \u00b7 {words}"
        if is_closed:
            o = closed[(u, v)]
            text += f" \u00b7 closed by order {o['order']} (turn {o['turn']})"
            x = edge.at(0.5)
            out.append(
                f'<g class="closed" data-from="{u}" data-to="{v}">'
                f'<circle cx="{_f(x.x)}" cy="{_f(x.y)}" r="10" fill="#fff" stroke="{CLOSED}" stroke-width="2.5"/>'
                f'<path d="M{_f(x.x - 4.5)},{_f(x.y - 4.5)} L{_f(x.x + 4.5)},{_f(x.y + 4.5)} '
                f'M{_f(x.x + 4.5)},{_f(x.y - 4.5)} L{_f(x.x - 4.5)},{_f(x.y + 4.5)}" '
                f'stroke="{CLOSED}" stroke-width="2.5"/></g>'
            )
        label, right = _edge_label(
            edge, label_offset, text, CLOSED if is_closed else "#333", centre
        )
        out.append(label)
        far_right = max(far_right, right)
    # agents, where they were (at the order that concerned them, else at the first step)
    where: dict[int, dict[str, Any]] = {s["agent"]: s for s in net.get("positions", [])}
    for o in data["orders"]:
        for spot in o.get("positions", []):
            where[spot["agent"]] = spot
    by_edge: dict[tuple[int, int], list[tuple[float, int]]] = {}
    for a, spot in where.items():
        key = (spot["from"], spot["to"])
        c = info.get(key)
        if key not in edges or c is None or c.get("first") is None:
            continue
        span = c["last"] - c["first"] + 1
        by_edge.setdefault(key, []).append(((spot["waypoint"] - c["first"] + 0.5) / span, a))
    for key, dots in by_edge.items():
        edge = edges[key]
        ends: list[float] = []  # the last dot of each row (the dots come in order)
        more: dict[int, tuple[float, list[int]]] = {}  # past the last row, by waypoint
        for t, a in sorted(dots):
            row = next((r for r, s in enumerate(ends) if (t - s) * edge.length >= 26), len(ends))
            if row >= DOT_ROWS:
                more.setdefault(where[a]["waypoint"], (t, []))[1].append(a)
                continue
            if row == len(ends):
                ends.append(t)
            ends[row] = t
            p = edge.at(t, -(16.0 + 24.0 * row))
            info_a = rerouted.get(a)
            hit = info_a is not None
            fill = NEW_ROUTE if hit else "#333"
            tip = f"agent {a} at waypoint {where[a]['waypoint']} of {vp(key[0])} -&gt; {vp(key[1])}"
            if info_a is not None:
                tip += (
                    f"; rerouted by order {info_a['order']['order']}: {e(route(info_a['route']))}"
                )
            ring = (
                f'<circle cx="{_f(p.x)}" cy="{_f(p.y)}" r="12" fill="none" stroke="{NEW_ROUTE}" '
                'stroke-width="2"/>'
                if hit
                else ""
            )
            out.append(
                f'<g class="agent-dot" data-agent="{a}" data-rerouted="{"true" if hit else "false"}">'
                f"<title>{tip}</title>{ring}"
                f'<circle cx="{_f(p.x)}" cy="{_f(p.y)}" r="9" fill="{fill}"/>'
                f'<text x="{_f(p.x)}" y="{_f(p.y + 3.6)}" font-size="10" font-weight="bold" '
                f'text-anchor="middle" fill="#fff">{a}</text></g>'
            )
        for waypoint, (t, extra) in sorted(more.items()):
            p = edge.at(t, -(16.0 + 24.0 * DOT_ROWS))
            hits = sum(1 for a in extra if a in rerouted)
            out.append(
                f'<g class="agent-more" data-agents="{len(extra)}" data-rerouted="{hits}">'
                f"<title>{len(extra)} more agents at waypoint {waypoint} of {vp(key[0])} -&gt; "
                f"{vp(key[1])} ({hits} rerouted): {e(agent_ranges(extra))}</title>"
                f'<text x="{_f(p.x)}" y="{_f(p.y + 3.6)}" font-size="11" font-weight="bold" '
                f'text-anchor="middle" fill="{NEW_ROUTE if hits else "#333"}">+{len(extra)}</text></g>'
            )
    # vertiports on top
    for v, p in sorted(pos.items()):
        circles = []
        for k, m in enumerate(sorted(rings.get(v, []))):
            circles.append(
                f'<circle class="coverage-ring" data-uatm="{m}" cx="{_f(p.x)}" cy="{_f(p.y)}" '
                f'r="{_f(radius + 5.0 + 7.0 * k)}" fill="none" stroke="{colour.get(m, "#999")}" '
                f'stroke-width="4"><title>UATM {m} covers {vp(v)}</title></circle>'
            )
        out.append(
            f'<g class="vertiport" data-vertiport="{v}">{"".join(circles)}'
            f'<circle cx="{_f(p.x)}" cy="{_f(p.y)}" r="{_f(radius)}" fill="#fff" stroke="#222" '
            f'stroke-width="2"/><text x="{_f(p.x)}" y="{_f(p.y + 5)}" font-size="14" '
            f'font-weight="bold" text-anchor="middle" fill="#111">{vp(v)}</text></g>'
        )
    alone = [v for v in net["vertiports"] if not any(v in c for c in corridors)]
    if alone:
        y = min(pos[v].y for v in alone) - 34.0
        out.append(
            _label(
                Pt(pos[alone[0]].x - 20, y),
                "vertiports without corridors:",
                12,
                "#59636e",
                "alone-label",
                "start",
            )
        )
    out.append(_legend(uatms, colour, legend_y, bool(rerouted), bool(closed)))
    out.append("</svg>")
    width = max(far_right + 20.0, 780.0)
    out.insert(
        0,
        f'<svg id="network" data-figure="network" xmlns="http://www.w3.org/2000/svg" '
        f'viewBox="0 0 {_f(width)} {_f(height)}" width="{_f(width)}" height="{_f(height)}" '
        f'role="img" aria-label="The network: vertiports, corridors, coverage and agents" '
        f'data-vertiports="{len(net["vertiports"])}" data-corridors="{len(corridors)}" '
        'font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif">',
    )
    return "\n".join(out)


def _edge_label(edge: Edge, offset: float, text: str, fill: str, centre: Pt) -> tuple[str, float]:
    """A corridor's label beside its middle: on the side of the coverage bands
    unless the other side faces away from the middle of the picture (then beyond
    the agents' dots), anchored so that the text runs away from the corridor."""
    side = 1.0
    if _dist(edge.at(0.5, -34.0), centre) > _dist(edge.at(0.5, offset), centre) + 5.0:
        side = -1.0
    nx = edge.nx * side
    anchor = "start" if nx > 0.15 else ("end" if nx < -0.15 else "middle")
    base = offset if side > 0 else 34.0
    if anchor == "middle":  # clear the corridor with the whole width of the text
        half = len(text) * 3.7
        p = edge.at(0.5, side * (base + half * abs(edge.nx) + 7.0 * abs(edge.ny) - 7.0))
    else:
        p = edge.at(0.5, side * base * 0.7)
    size = len(text) * 7.4
    right = p.x + (size if anchor == "start" else (0.0 if anchor == "end" else size / 2))
    return _label(p, text, 13, fill, "corridor-label", anchor), right


def _dist(a: Pt, b: Pt) -> float:
    return math.hypot(a.x - b.x, a.y - b.y)


def _label(p: Pt, text: str, size: int, fill: str, cls: str, anchor: str = "middle") -> str:
    return (
        f'<text class="{cls}" x="{_f(p.x)}" y="{_f(p.y + size / 3)}" font-size="{size}" '
        f'text-anchor="{anchor}" fill="{fill}" stroke="#fff" stroke-width="4" '
        f'paint-order="stroke" stroke-linejoin="round">{e(text)}</text>'
    )


def _legend(
    uatms: list[int], colour: dict[int, str], y: float, rerouted: bool, closed: bool
) -> str:
    out = [f'<g class="legend" transform="translate(20,{_f(y)})">']
    x = 0.0
    for m in uatms:
        out.append(
            f'<line x1="{_f(x)}" y1="8" x2="{_f(x + 26)}" y2="8" stroke="{colour[m]}" stroke-width="6"/>'
            f'<circle cx="{_f(x + 13)}" cy="30" r="8" fill="none" stroke="{colour[m]}" stroke-width="4"/>'
            f'<text x="{_f(x + 32)}" y="12" font-size="12">UATM {m}</text>'
            f'<text x="{_f(x + 32)}" y="34" font-size="11" fill="#59636e">coverage</text>'
        )
        x += 100.0
    out.append(
        f'<circle cx="{_f(x + 9)}" cy="9" r="8" fill="#333"/>'
        f'<text x="{_f(x + 22)}" y="13" font-size="12">agent</text>'
    )
    if rerouted:
        out.append(
            f'<circle cx="{_f(x + 9)}" cy="31" r="8" fill="{NEW_ROUTE}"/>'
            f'<circle cx="{_f(x + 9)}" cy="31" r="11" fill="none" stroke="{NEW_ROUTE}" stroke-width="2"/>'
            f'<text x="{_f(x + 22)}" y="35" font-size="12">rerouted agent</text>'
        )
    x += 130.0
    if rerouted:
        out.append(
            f'<line x1="{_f(x)}" y1="8" x2="{_f(x + 30)}" y2="8" stroke="{NEW_ROUTE}" '
            'stroke-opacity="0.28" stroke-width="14" stroke-linecap="round"/>'
            f'<text x="{_f(x + 40)}" y="12" font-size="12">new route</text>'
        )
    if closed:
        out.append(
            f'<line x1="{_f(x)}" y1="31" x2="{_f(x + 30)}" y2="31" stroke="{CLOSED}" '
            'stroke-width="2.5" stroke-dasharray="7 5"/>'
            f'<text x="{_f(x + 40)}" y="35" font-size="12">closed corridor</text>'
        )
    x += 140.0
    out.append(
        f'<line x1="{_f(x)}" y1="8" x2="{_f(x + 30)}" y2="8" stroke="#444" stroke-width="2.5" '
        'marker-end="url(#arrow)"/>'
        f'<text x="{_f(x + 40)}" y="12" font-size="12">corridor, with its waypoints (wp)</text>'
    )
    out.append("</g>")
    return "".join(out)


def _network_section(data: dict[str, Any]) -> str:
    net = data["network"]
    if not net:
        return '<section id="network-section"><h2>The network</h2><p>Not journaled.</p></section>'
    live = [o for o in data["orders"] if o["status"] == "in force"]
    routes: dict[tuple[int, ...], list[int]] = {}
    for o in live:
        for r in o["reroutes"]:
            routes.setdefault(tuple(r["route"]), []).append(r["agent"])
    said = "; ".join(f"{agents(ids)}: {route(stops)}" for stops, ids in routes.items())
    caption = (
        f"Agents are shown where they were when an order concerned them, else at step "
        f"{net.get('step')}. Bands beside a corridor are the waypoints each UATM covers; rings "
        "around a vertiport, the UATMs that cover it."
    )
    if said:
        caption += f" New routes in force: {said}."
    return (
        '<section id="network-section"><h2>The network</h2><figure class="figure">'
        f"{network_svg(data)}<figcaption>{e(caption)}</figcaption></figure></section>"
    )


# ------------------------------------------------------------------ the timeline

#: How a reply cut short ends in the timeline.
_ELLIPSIS = "\u2026"


def _timeline(data: dict[str, Any]) -> str:
    rows = []
    for t in data["turns"]:
        broken = _broken(t["problems"])
        anchor = f'id="line-{t["line"]}"'
        if t["type"] != "turn":
            text = "an unreadable line" if t["type"] == "unreadable" else t["text"]
            rows.append(
                f'<tr {anchor}{broken}><td class="num">{t["line"]}</td><td></td><td></td><td></td>'
                f'<td colspan="2" class="muted">({e(text)}){_marks(t["problems"])}</td></tr>'
            )
            continue
        badge = ""
        cls = ""
        if t.get("order"):
            badge = f'<a class="badge order" href="#{t["order"]}">order</a> '
            cls = ' class="order-row"'
        elif t.get("awaiting"):
            badge = '<span class="badge">read back</span> '
        elif t["kind"] == "error":
            badge = '<span class="badge">not understood</span> '
        speaker = vp(t["speaker"]) if t["speaker"] is not None else "?"
        rows.append(
            f'<tr {anchor}{cls}{broken} data-turn="{e(t["turn"])}"><td class="num">{t["line"]}</td>'
            f'<td class="num">{e(t["turn"])}</td><td class="num">{e(t["step"])}</td>'
            f"<td>{e(speaker)}</td><td>&ldquo;{e(t['input'])}&rdquo;</td>"
            f"<td>{badge}{e(short(t['text'], 160, _ELLIPSIS))}{_marks(t['problems'])}</td></tr>"
        )
    return (
        '<section id="timeline"><h2>Timeline</h2><table><thead><tr><th>line</th><th>turn</th>'
        "<th>step</th><th>by</th><th>said</th><th>reply</th></tr></thead><tbody>"
        + "".join(rows)
        + "</tbody></table></section>"
    )


# ------------------------------------------------------------------ orders


def _orders(data: dict[str, Any]) -> str:
    out = ['<section id="orders"><h2>Orders and reports</h2>']
    if not data["orders"]:
        out.append("<p>No order was committed.</p>")
    for o in data["orders"]:
        out.append(_order(data, o))
    if data["attempts"]:
        items = "".join(
            f"<li>{e(a['status'])}: &ldquo;{e(a['words'])}&rdquo;, {e(who(a['speaker']))}, turn "
            f'{e(a["turn"])} (<a href="#line-{a["line"]}">line {a["line"]}</a>)'
            + (f": {e(a['reply'])}" if a.get("reply") else "")
            + "</li>"
            for a in data["attempts"]
        )
        out.append(f"<h3>Orders not committed</h3><ul>{items}</ul>")
    out.append("</section>")
    return "\n".join(out)


def _order(data: dict[str, Any], o: dict[str, Any]) -> str:
    line = o["line"]
    said = o.get("said")
    status = (
        f'<span class="badge undone">undone at turn {e(o["undone"]["turn"])}</span>'
        if o["status"] == "undone"
        else '<span class="badge order">in force</span>'
    )
    asked = (
        f"{e(who(o['speaker']))}, through UATM {e(o['through'])}, at step {e(o['given_at'])}, "
        f'turn {e(o["turn"])} (<a href="#line-{line}">journal line {line}</a>)'
    )
    if said:
        asked = (
            f"{e(who(said['speaker']))}, through UATM {e(o['through'])}, at step {e(o['given_at'])}: "
            f'said at turn {e(said["turn"])} (<a href="#line-{said["line"]}">line {said["line"]}</a>), '
            f"confirmed with &ldquo;{e(o['confirmed_by'])}&rdquo; at turn {e(o['turn'])} "
            f'(<a href="#line-{line}">line {line}</a>)'
        )
    parts = [
        f'<section id="{o["id"]}" class="order" data-order="{e(o["order"])}" data-line="{line}"'
        f"{_broken(o['problems'])}>",
        f"<h3>Order {e(o['order'])} {status}{_marks(o['problems'])}</h3>",
        f"<p>Asked by {asked}:</p>",
        f'<blockquote class="words">&ldquo;{e(o["words"])}&rdquo;</blockquote>',
        f"<p><strong>Reply:</strong> {e(o['reply'])}</p>",
        f'<p><strong>Readback:</strong> <span class="readback">{e(readback(o["readback"]))}</span></p>',
        "<h4>Decision</h4><ul>",
    ]
    for c in o["closed"]:
        parts.append(f"<li>{e(route(c))} closed to new routes.</li>")
    relayed = ", ".join(
        f"agent {r['agent']} by {', '.join(f'UATM {m}' for m in r['via'][1:])}"
        for r in o["relayed"]
    )
    if o["reroutes"]:
        parts.append(
            f"<li>Rerouted at step {e(o['step'])}: {e(agents(r['agent'] for r in o['reroutes']))}; "
            f"directly from UATM {e(o['through'])}: {e(agents(o['direct']))}; relayed: "
            f"{e(relayed or 'none')}.</li>"
        )
    else:
        parts.append("<li>No agent rerouted.</li>")
    parts.append(
        f"<li>Not reached: {e(agents(o['unreachable']) if o['unreachable'] else 'none')}.</li>"
    )
    for u in o["unable"]:
        parts.append(f"<li>Unable: agent {e(u['agent'])}: {e(u['reason'])}.</li>")
    parts.append("</ul>")
    if o["reroutes"]:
        rows = "".join(
            f'<tr data-agent="{r["agent"]}"><td class="num"><a href="#agent-{r["agent"]}">{r["agent"]}</a></td>'
            f"<td>{e(route(o['old_routes'].get(str(r['agent']), [])) or '-')}</td>"
            f'<td><strong>{e(route(r["route"]))}</strong></td><td class="num">{e(r["step"])}</td>'
            f"<td>{e(delivery(r['via']))}</td>"
            f'<td><a href="#why-{line}-agent-{r["agent"]}">why</a></td></tr>'
            for r in o["reroutes"]
        )
        parts.append(
            "<table><thead><tr><th>agent</th><th>old route</th><th>new route</th>"
            f"<th>from step</th><th>delivered</th><th></th></tr></thead><tbody>{rows}</tbody></table>"
        )
    parts.append("<h4>Justification</h4>")
    j = o["justification"]
    if j["error"]:
        parts.append(f"<p>The justification could not be made: {e(j['error'])}</p>")
    grouped = {a: g for g in j.get("groups", []) for a in g["agents"]}
    for r in o["reroutes"]:
        group = grouped.get(r["agent"])
        if group is not None and group["first"] != r["agent"]:
            continue  # written with its group's first agent
        others = others_of(group) if group is not None else []
        parts.append(_justification(o, r["agent"], j["agents"].get(str(r["agent"])), others))
    if not o["reroutes"]:
        parts.append("<p>No agent was rerouted, so there is nothing to justify.</p>")
    parts.append("<h4>Messages</h4>")
    if o["messages"]:
        derived = any(m.get("derived") for m in o["messages"])
        note = (
            '<p class="muted">Derived from each reroute\'s delivery path (the UATMs from the '
            "speaker's to the one that delivers).</p>"
            if derived
            else '<p class="muted">The message atoms of the order\'s step (message/4).</p>'
        )
        parts.append(f'<div class="figure">{sequence_svg(o)}</div>{note}')
    else:
        parts.append("<p>No message was sent.</p>")
    acks = [a for a in data["acks"] if a.get("order") == o["order"]]
    if acks:
        items = "".join(f"<li>step {e(a['step'])}: {e(a['text'])}</li>" for a in acks)
        parts.append(f'<h4>Acknowledgements</h4><ul class="acks">{items}</ul>')
    else:
        parts.append(f"<h4>Acknowledgements</h4><p>{e(data['acks_note'])}</p>")
    parts.append("</section>")
    return "\n".join(parts)


def _justification(
    o: dict[str, Any], agent: int, part: dict[str, Any] | None, others: list[int]
) -> str:
    """One agent's explanation, or a group's: its first agent's, with an anchor
    ``why-L-agent-A`` for each other agent it applies to (``data-agents``: all)."""
    ident = f"why-{o['line']}-agent-{agent}"
    if others:
        n = len(others)
        anchors = "".join(f'<span id="why-{o["line"]}-agent-{a}"></span>' for a in others)
        head = (
            f'<details id="{ident}" class="justification" data-agent="{agent}" '
            f'data-agents="{" ".join(str(a) for a in [agent, *others])}" '
            f'data-order="{e(o["order"])}" open><summary>Why agent {agent} and {n:,} '
            f"other{'s' if n > 1 else ''} were rerouted</summary>{anchors}"
            f"<p>The same steps explain the reroute of {e(agent_ranges(others))}: each with its "
            f"own number in place of {agent}'s and the lines of its own given facts "
            '(<code>uatm audit why JOURNAL "agent N"</code> writes them out).</p>'
        )
    else:
        head = (
            f'<details id="{ident}" class="justification" data-agent="{agent}" '
            f'data-order="{e(o["order"])}" open><summary>Why agent {agent} was rerouted</summary>'
        )
    if part is None:
        return head + "<p>No justification was journaled.</p></details>"
    steps = "".join(f"<li>{e(_unnumber(s))}</li>" for s in part["numbered"] if _unnumber(s))
    expl = explanation_of(part)
    tree = _tree(expl)
    return (
        head
        + f'<ol class="steps">{steps}</ol>'
        + '<details class="tree"><summary>As a tree (conclusion first)</summary>'
        + tree
        + "</details></details>"
    )


def _unnumber(line: str) -> str:
    number, dot, rest = line.partition(". ")
    return rest if dot and number.isdigit() else line


def _tree(expl: Explanation) -> str:
    done: set[int] = set()

    def node(s: Step, depth: int) -> str:
        mark = "" if s.holds else '<span class="not">not:</span> '
        where = ""
        if s.leaf and s.source:
            where = f' <span class="src">({e(s.source)})</span>'
        elif s.rule and s.holds:
            where = f' <span class="src">[{e(s.rule)}]</span>'
        text = f"{mark}{e(s.text)}{where}"
        if s.id in done:
            return f'<li>{text} <span class="src">(see above)</span></li>'
        done.add(s.id)
        kids = expl.shown_premises(s)
        if not kids or depth > 40:
            return f"<li>{text}</li>"
        inner = "".join(node(k, depth + 1) for k in kids)
        return f"<li><details open><summary>{text}</summary><ul>{inner}</ul></details></li>"

    return '<ul class="tree">' + "".join(node(expl.step(r), 0) for r in expl.roots) + "</ul>"


def sequence_svg(o: dict[str, Any]) -> str:
    """The order's messages as a sequence chart: a lifeline for the manager, each
    UATM and each agent, an arrow for each message, in order."""
    msgs = o["messages"]
    names = list(dict.fromkeys(n for m in msgs for n in (m["from"], m["to"])))
    rank = {"manager": 0, "network": 1, "uatm": 1, "agent": 2}

    def key(n: str) -> tuple[int, int]:
        kind, _, ident = n.partition(":")
        return (rank.get(kind, 3), int(ident) if ident.isdigit() else 0)

    names.sort(key=key)
    col, top, row = 104.0, 58.0, 36.0
    left = 70.0
    x = {n: left + col * i for i, n in enumerate(names)}
    width = left + col * (len(names) - 1) + 70.0
    height = top + row * (len(msgs) + 1) + 10.0
    out = [
        f'<svg id="messages-{o["line"]}" class="sequence" xmlns="http://www.w3.org/2000/svg" '
        f'viewBox="0 0 {_f(width)} {_f(height)}" width="{_f(width)}" height="{_f(height)}" '
        f'role="img" aria-label="Messages of order {e(o["order"])}" '
        f'data-messages="{len(msgs)}" font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif">',
        f'<defs><marker id="seq-arrow-{o["line"]}" viewBox="0 0 10 10" refX="9" refY="5" '
        'markerWidth="7" markerHeight="7" orient="auto"><path d="M0,0 L10,5 L0,10 z" '
        'fill="#333"/></marker></defs>',
    ]
    for n in names:
        kind = n.partition(":")[0]
        fill = {"manager": "#fff3cd", "uatm": "#e6f4ea", "agent": "#e8eefc"}.get(kind, "#eee")
        label = party(n).replace("manager of ", "manager ")
        out.append(
            f'<g class="lifeline" data-party="{e(n)}"><rect x="{_f(x[n] - 48)}" y="8" width="96" '
            f'height="30" rx="5" fill="{fill}" stroke="#888"/><text x="{_f(x[n])}" y="28" '
            f'font-size="12" text-anchor="middle">{e(label)}</text>'
            f'<line x1="{_f(x[n])}" y1="38" x2="{_f(x[n])}" y2="{_f(height - 6)}" stroke="#999" '
            'stroke-dasharray="4 4"/></g>'
        )
    for k, m in enumerate(msgs):
        y = top + row * k + 18.0
        a, b = x[m["from"]], x[m["to"]]
        colour = {"order": "#8a6d00", "relay": "#d95f02", "route": NEW_ROUTE}.get(m["kind"], "#333")
        label = {
            "order": f"order {o['order']}",
            "relay": f"relay: agent {m['agent']}",
            "route": "new route",
        }.get(m["kind"], m["kind"])
        end = b - 4 if b > a else b + 4
        out.append(
            f'<g class="message" data-kind="{e(m["kind"])}" data-from="{e(m["from"])}" '
            f'data-to="{e(m["to"])}"><title>{e(party(m["from"]))} -&gt; {e(party(m["to"]))}: '
            f'{e(m["text"])}</title><line x1="{_f(a)}" y1="{_f(y)}" x2="{_f(end)}" y2="{_f(y)}" '
            f'stroke="{colour}" stroke-width="2" marker-end="url(#seq-arrow-{o["line"]})"/>'
            f'<text x="{_f((a + b) / 2)}" y="{_f(y - 6)}" font-size="11" text-anchor="middle" '
            f'fill="{colour}" stroke="#fff" stroke-width="3" paint-order="stroke">{e(label)}</text>'
            f'<text x="6" y="{_f(y + 4)}" font-size="10" fill="#59636e">step {e(m["step"])}</text></g>'
        )
    out.append("</svg>")
    return "".join(out)


# ------------------------------------------------------------------ agents, pending


def _agents(data: dict[str, Any]) -> str:
    out = [
        '<section id="agents" class="agent-index"><h2>Agents: every plan change and its cause</h2>'
    ]
    if not data["agents"]:
        out.append("<p>No agent's plan changed.</p>")
    for entry in data["agents"]:
        a = entry["agent"]
        hit = any(ev["change"] for ev in entry["events"])
        items = []
        for ev in entry["events"]:
            undone = ' <span class="badge undone">undone</span>' if ev["status"] == "undone" else ""
            if ev["change"]:
                was = route(ev["old_route"]) if ev.get("old_route") else "its plan"
                items.append(
                    f"<li>Step {e(ev['step'])}: {e(was)} became <strong>{e(route(ev['route']))}</strong>, "
                    f"{e(ev['delivery'])}{undone}. Cause: "
                    f'<a href="#{ev["order_id"]}">order {e(ev["order"])}</a> (line {ev["line"]}, '
                    f"turn {e(ev['turn'])}), {e(who(ev['speaker']))}: &ldquo;{e(ev['words'])}&rdquo; "
                    f'&mdash; <a href="#{ev["why"]}">why</a></li>'
                )
            else:
                items.append(
                    f'<li><a href="#{ev["order_id"]}">Order {e(ev["order"])}</a> (line {ev["line"]}, '
                    f"turn {e(ev['turn'])}): {e(ev['reason'])}{undone}.</li>"
                )
        out.append(
            f'<section id="agent-{a}" class="agent" data-agent="{a}" '
            f'data-rerouted="{"true" if hit else "false"}"><h3>Agent {a}</h3><ul>{"".join(items)}</ul></section>'
        )
    out.append("</section>")
    return "\n".join(out)


def _open(data: dict[str, Any]) -> str:
    items = []
    for o in data["open"]:
        if o["status"] == "awaiting readback":
            items.append(
                f'<li data-status="pending">Awaiting readback: &ldquo;{e(o["words"])}&rdquo;, '
                f'{e(who(o["speaker"]))}, turn {e(o["turn"])} (<a href="#line-{o["line"]}">line '
                f"{o['line']}</a>): {e(o.get('readback') or '')}</li>"
            )
        else:
            items.append(
                f'<li data-status="unacknowledged"><a href="#{o["order_id"]}">Order {e(o["order"])}</a> '
                f"(line {o['line']}, turn {e(o['turn'])}), {e(who(o['speaker']))}: "
                f"&ldquo;{e(o['words'])}&rdquo;: {e(o['status'])}.</li>"
            )
    body = f"<ul>{''.join(items)}</ul>" if items else "<p>None.</p>"
    return (
        '<section id="pending"><h2>Orders pending or never acknowledged</h2>'
        f'{body}<p class="muted">{e(data["acks_note"])}</p></section>'
    )


def _integrity(data: dict[str, Any]) -> str:
    j = data["journal"]
    if j["intact"]:
        text = (
            f"<p>Intact: each of the {j['lines']} lines matches its own SHA-256 and the hash the "
            "next line holds of it, and no entry is missing or out of order.</p>"
        )
    else:
        items = "".join(
            f'<li data-broken="true">line {p["line"]} ({e(p["kind"])}): {e(p["message"])}</li>'
            for p in j["problems"]
        )
        text = f"<p>Broken ({len(j['problems'])} lines marked):</p><ul>{items}</ul>"
    return f'<section id="chain"><h2>The journal\'s chain</h2>{text}</section>'
