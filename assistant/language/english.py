"""English wording of replies: lists of agents, routes, and the reasons the
encodings derive (one template per reason term)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from clingo import Symbol, SymbolType


def join(words: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    if not words:
        return ""
    if len(words) == 1:
        return words[0]
    return ", ".join(words[:-1]) + " and " + words[-1]


def agents(ids: Iterable[int], none: str = "no agent") -> str:
    """``agent 3``, ``agents 1, 2 and 4``, or ``none``."""
    ids = sorted(ids)
    if not ids:
        return none
    if len(ids) == 1:
        return f"agent {ids[0]}"
    return "agents " + join([str(i) for i in ids])


def vp(v: int) -> str:
    return f"vp{v}"


def route(stops: Iterable[int]) -> str:
    """``vp1 -> vp2 -> vp3``."""
    return " -> ".join(vp(s) for s in stops)


def corridor(u: int, v: int) -> str:
    return f"the corridor from {vp(u)} to {vp(v)}"


def uatms(ids: Sequence[int]) -> str:
    if len(ids) == 1:
        return f"UATM {ids[0]}"
    return "UATMs " + join([str(i) for i in ids])


def _args(term: Symbol) -> list[int]:
    return [a.number if a.type == SymbolType.Number else 0 for a in term.arguments]


REASONS: dict[str, str] = {
    "off_route": "its current corridor, from vp{0} to vp{1}, is not on the route",
    "no_route": "no route from vp{0} via vp{1} to vp{2} avoids the closed corridors",
    "no_corridor": "there is no corridor from vp{0} to vp{1}",
    "closed": "the corridor from vp{0} to vp{1} is closed",
    "wrong_end": "the route ends at vp{0}, not at the target vp{1}",
    "not_flying": "it is not flying",
    "repeats": "the route passes vp{0} twice",
    "not_asked": "agent {0} has not asked for take-off",
    "not_waiting_to_land": "agent {0} is not waiting to land at vp{1}",
    "not_in_air": "agent {0} is not flying",
    "passed": "agent {0} is already past waypoint {1}",
    "no_waypoint": "the corridor from vp{0} to vp{1} has no waypoint {2}",
    "not_holding": "agent {0} is not holding",
    "not_closed": "the corridor from vp{0} to vp{1} is not closed",
    "may_not_report": "the manager of vp{0} may not report on the corridor from vp{1} to vp{2}, "
    "which does not touch vp{0}",
    "may_not_detour": "the manager of vp{0} may not detour the agents heading to vp{1}",
    "may_not_reroute": "the manager of vp{0} may not reroute agent {1}, whose route neither "
    "starts nor ends at vp{0}",
    "may_not_order": "the manager of vp{0} may not give orders to agent {1}, whose route "
    "neither starts nor ends at vp{0}",
    "may_not_clear_takeoff": "the manager of vp{0} may not clear agent {1} for take-off from vp{2}",
    "may_not_clear_landing": "the manager of vp{0} may not clear agent {1} to land at vp{2}",
}

#: The reasons of ``refused/2`` that come from ``encodings/authority.lp``.
AUTHORITY = frozenset(k for k in REASONS if k.startswith("may_not_"))


def reason(term: Symbol) -> str:
    """The English of a reason term derived by ``unable/3`` or ``refused/2``."""
    args = _args(term)
    if term.name == "no_route" and len(args) == 3 and args[1] == args[2]:
        return f"no route from vp{args[0]} to vp{args[2]} avoids the closed corridors"
    template = REASONS.get(term.name)
    if template is None:
        return str(term)
    return template.format(*args)


def ranges(ids: Iterable[int]) -> str:
    """``1-6, 9, 11-12``: a set of ids with runs compressed."""
    out: list[str] = []
    run: list[int] = []
    for i in sorted(set(ids)):
        if run and i == run[-1] + 1:
            run.append(i)
            continue
        if run:
            out.append(str(run[0]) if len(run) == 1 else f"{run[0]}-{run[-1]}")
        run = [i]
    if run:
        out.append(str(run[0]) if len(run) == 1 else f"{run[0]}-{run[-1]}")
    return ", ".join(out)


def capital(text: str) -> str:
    """The text with its first letter in upper case."""
    return text[:1].upper() + text[1:]
