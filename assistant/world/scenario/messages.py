"""The English of what ``encodings/check.lp`` finds wrong with a scenario.

Each ``err/2`` and ``warn/2`` atom the check derives is said as one line, at
the line of the fact it concerns (``_describe``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import clingo
from clingo import Symbol, SymbolType

from assistant.world.scenario.vocabulary import Signature


def _show(atom: Symbol) -> str:
    """An atom as a scenario writes it: ``loc(1, 1, 1, 2, 3)``."""
    if atom.type == SymbolType.Function and atom.arguments:
        inner = ", ".join(_show(a) for a in atom.arguments)
        comma = "," if atom.name == "" and len(atom.arguments) == 1 else ""
        return f"{atom.name}({inner}{comma})"
    return str(atom)


def _describe(kind: str, atom: Symbol, groups: Mapping[Signature, Sequence[Symbol]]) -> str:
    """The message for ``err(kind, atom)`` or ``warn(kind, atom)`` of check.lp."""
    a = [str(x) for x in atom.arguments]
    name = _show(atom)

    def corridor(u: str, v: str) -> str:
        return f"the corridor from vp{u} to vp{v}"

    def no_edge(u: str, v: str) -> str:
        return f"{name}: {corridor(u, v)} does not exist (there is no edge({u}, {v}))"

    def unknown(what: str, pred: str, x: str) -> str:
        return f"{name}: {what} {x} is unknown (there is no {pred}({x}))"

    def outside(u: str, v: str, p: str) -> str:
        points = sorted(
            s.arguments[2].number
            for s in groups.get(("edge_range", 3), ())
            if str(s.arguments[0]) == u and str(s.arguments[1]) == v
        )
        if not points:
            where = "it has no edge_range"
        elif points[-1] - points[0] + 1 == len(points):
            where = f"its edge_range is {points[0]}..{points[-1]}"
        else:
            where = "its edge_range is " + ", ".join(map(str, points))
        return f"{name}: waypoint {p} is not on {corridor(u, v)} ({where})"

    if kind == "not_integer":
        return f"{name}: the arguments of {atom.name} must be integers"
    if kind == "edge_unknown_vp":
        known = set(groups.get(("vp", 1), ()))
        missing = [f"vp{x}" for x in atom.arguments if clingo.Function("vp", [x]) not in known]
        return (
            f"{name}: {corridor(a[0], a[1])} joins an unknown vertiport "
            f"({' and '.join(missing)} has no vp fact)"
        )
    if kind == "cover_unknown_uatm":
        return unknown("UATM", "uatm", a[0])
    if kind == "cover_unknown_vp":
        return unknown("vertiport", "vp", a[1])
    if kind == "edge_range_no_edge":
        return no_edge(a[0], a[1])
    if kind == "covered_wp_no_edge":
        return no_edge(a[0], a[1])
    if kind == "covered_wp_outside":
        return outside(a[0], a[1], a[3])
    if kind == "covered_wp_unknown_uatm":
        return unknown("UATM", "uatm", a[2])
    if kind in ("loc_unknown_agent", "plan_unknown_agent"):
        return unknown("agent", "agent", a[0])
    if kind in ("loc_no_edge", "plan_no_edge"):
        return no_edge(a[2], a[3])
    if kind == "loc_outside":
        return outside(a[2], a[3], a[4])
    if kind == "loc_twice":
        others = ", ".join(
            _show(s)
            for s in groups.get(("loc", 5), ())
            if s != atom and s.arguments[:2] == atom.arguments[:2]
        )
        return f"{name}: agent {a[0]} is in two places at step {a[1]} (also {others})"
    if kind in _PLAN_SHAPES:
        why = _PLAN_SHAPES[kind].format(u=a[2], v=a[3])
        return f"{name}: agent {a[0]}'s plan at step {a[1]} is not a simple path: {why}"
    if kind == "loc_off_plan":
        return (
            f"{name}: agent {a[0]} is on {corridor(a[2], a[3])} at step {a[1]}, "
            f"which is not in its plan at step {a[1]}"
        )
    if kind == "no_waypoints":
        return (
            f"{corridor(a[0], a[1])} has no waypoints (no edge_range); "
            "it counts as 0 waypoints for route lengths, and crossing it takes one step"
        )
    if kind in ("speed_unknown_agent", "ready_unknown_agent"):
        return unknown("agent", "agent", a[0])
    if kind == "speed_not_positive":
        return f"{name}: a speed is a whole number of waypoints a step, at least 1"
    if kind == "speed_twice":
        return f"{name}: agent {a[0]} has two speeds"
    if kind == "ready_unknown_vp":
        return unknown("vertiport", "vp", a[1])
    if kind == "ready_flying":
        return f"{name}: agent {a[0]} is flying (it has a loc), so it cannot wait for take-off"
    if kind == "ready_twice":
        return f"{name}: agent {a[0]} waits for take-off twice"
    if kind == "ready_off_plan":
        return f"{name}: agent {a[0]}'s plan does not start at vp{a[1]}, where it waits"
    if kind == "uatm_link_unknown_uatm":
        known = set(groups.get(("uatm", 1), ()))
        absent = [str(x) for x in atom.arguments if clingo.Function("uatm", [x]) not in known]
        return unknown("UATM", "uatm", absent[0] if absent else a[0])
    if kind == "plan_without_loc":
        return f"agent {a[0]} has a plan but no loc at any step (it stays idle)"
    return f"{name}: {kind}"


#: The kinds of err/2 that check.lp derives, the most basic first.
_ERRORS = (
    "not_integer",
    "edge_unknown_vp",
    "cover_unknown_uatm",
    "cover_unknown_vp",
    "edge_range_no_edge",
    "covered_wp_no_edge",
    "covered_wp_outside",
    "covered_wp_unknown_uatm",
    "loc_unknown_agent",
    "loc_no_edge",
    "loc_outside",
    "loc_twice",
    "plan_unknown_agent",
    "plan_no_edge",
    "plan_fork",
    "plan_join",
    "plan_starts",
    "plan_cycle",
    "loc_off_plan",
    "speed_unknown_agent",
    "speed_not_positive",
    "speed_twice",
    "ready_unknown_agent",
    "ready_unknown_vp",
    "ready_flying",
    "ready_twice",
    "ready_off_plan",
    "uatm_link_unknown_uatm",
)

_PLAN_SHAPES = {
    "plan_fork": "it leaves vp{u} by two corridors",
    "plan_join": "it enters vp{v} by two corridors",
    "plan_starts": "it has two starts (it is not connected)",
    "plan_cycle": "the corridor from vp{u} to vp{v} is on a cycle",
}
