"""Time: what one step of the simulation brought, and the messages exchanged.

The events of a step are read from the atoms its ground call added (the
reasoner's ``fresh`` atoms), so a step costs the same at step 50 as at step 5;
the messages of any step are read from ``message/4``. Both are plain data with
an English sentence each (one template per kind), for the reply and for
``--json``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any

from clingo import Symbol, SymbolType

from assistant.core.values import Value, natives, text
from assistant.language import english as en


def _ints(symbol: Symbol) -> tuple[int, ...]:
    return tuple(a.number if a.type == SymbolType.Number else 0 for a in symbol.arguments)


def _int_args(value: Value) -> tuple[int, ...]:
    """The arguments of a function term as ``_ints`` reads them (0: not a number)."""
    if not isinstance(value, tuple):
        return ()
    return tuple(v if isinstance(v, int) else 0 for v in value[1:])


def _rows(atoms: Iterable[Symbol]) -> list[tuple[str, tuple[int, ...]]]:
    """``(name, _ints(atom))`` of many atoms, read from clingo in bulk."""
    symbols = list(atoms)
    out: list[tuple[str, tuple[int, ...]]] = []
    for symbol, value in zip(symbols, natives(symbols)):
        if isinstance(value, tuple) and all(type(v) is int for v in value[1:]):
            out.append((value[0], value[1:]))
        else:
            out.append((symbol.name, _ints(symbol)))
    return out


@dataclass(frozen=True)
class Event:
    """Something that happened to one agent in one step."""

    step: int
    kind: str
    agent: int
    text: str
    data: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "kind": self.kind,
            "agent": self.agent,
            "text": self.text,
            **self.data,
        }


@dataclass(frozen=True)
class StepReport:
    """What one step brought: positions and events."""

    step: int
    positions: tuple[tuple[int, int, int, int], ...]  # agent, from, to, waypoint
    events: tuple[Event, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "positions": [
                {"agent": a, "corridor": [u, v], "waypoint": p} for a, u, v, p in self.positions
            ],
            "events": [e.to_json() for e in self.events],
        }

    def lines(self, shown: int = 12) -> list[str]:
        """The step in English: events first, then (some of) the positions."""
        out = [f"Step {self.step}:"]
        out += [f"- {en.capital(e.text)}." for e in self.events]
        if self.positions:
            said = [
                f"agent {a} at waypoint {p} of vp{u} -> vp{v}"
                for a, u, v, p in self.positions[:shown]
            ]
            more = len(self.positions) - shown
            tail = f"; and {more} more" if more > 0 else ""
            out.append(f"- Flying: {'; '.join(said)}{tail}.")
        else:
            out.append("- No agent is flying.")
        return out


#: The order in which a step's events are told.
_RANK = {
    "departs": 0,
    "enters": 1,
    "delivered_late": 2,
    "lapsed": 3,
    "acks": 4,
    "stale": 5,
    "halted": 6,
    "arrived": 7,
    "landed": 8,
    "requests_takeoff": 9,
    "requests_landing": 10,
}


def step_report(
    step: int, fresh: Iterable[Symbol], before: Mapping[str, set[tuple[int, ...]]]
) -> StepReport:
    """The report of ``step`` from the atoms its ground call added. ``before``:
    the (agent, ...) rows of ``arrived``, ``landed`` and ``halted`` at the step
    before, so that only what is new is told."""
    positions: list[tuple[int, int, int, int]] = []
    events: list[Event] = []
    for name, row in _rows(fresh):
        if name == "pos" and row[1] == step:
            a, _, u, v, p = row
            positions.append((a, u, v, p))
            continue
        if name == "departs" and row[1] == step:
            a, _, v, w, p = row
            events.append(
                Event(
                    step,
                    name,
                    a,
                    f"agent {a} takes off from vp{v} into {en.corridor(v, w)}",
                    {"vertiport": v},
                )
            )
        elif name == "enters" and row[1] == step:
            a, _, m = row
            events.append(
                Event(step, name, a, f"agent {a} comes into UATM {m}'s coverage", {"uatm": m})
            )
        elif name == "delivered_late" and row[2] == step:
            r, a, _ = row
            events.append(
                Event(
                    step,
                    name,
                    a,
                    f"order {r}'s route, held for agent {a}, is delivered now",
                    {"order": r},
                )
            )
        elif name == "lapsed" and row[2] == step:
            r, a, _ = row
            events.append(
                Event(
                    step,
                    name,
                    a,
                    f"order {r}'s route can no longer be given to agent {a}",
                    {"order": r},
                )
            )
        elif name == "acks" and row[1] == step:
            a, _, r = row
            events.append(
                Event(step, name, a, f"agent {a} acknowledges order {r}'s route", {"order": r})
            )
        elif name == "stale" and row[1] == step:
            a, _, r = row
            events.append(
                Event(
                    step,
                    name,
                    a,
                    f"agent {a}'s acknowledgement of order {r}'s route is stale: a later order replaced it",
                    {"order": r},
                )
            )
        elif (
            name == "arrived"
            and row[1] == step
            and (row[0], row[2]) not in before.get("arrived", set())
        ):
            a, _, g = row
            events.append(
                Event(step, name, a, f"agent {a} reaches vp{g} and asks to land", {"vertiport": g})
            )
        elif (
            name == "landed"
            and row[1] == step
            and (row[0], row[2]) not in before.get("landed", set())
        ):
            a, _, g = row
            events.append(Event(step, name, a, f"agent {a} lands at vp{g}", {"vertiport": g}))
        elif name == "requests_takeoff" and row[1] == step:
            a, _, v = row
            events.append(
                Event(step, name, a, f"agent {a} requests take-off at vp{v}", {"vertiport": v})
            )
        elif (
            name == "requests_landing"
            and row[1] == step
            and (row[0], row[2]) in before.get("arrived", set())
        ):
            a, _, g = row
            events.append(
                Event(
                    step,
                    name,
                    a,
                    f"agent {a} waits over vp{g} for landing clearance",
                    {"vertiport": g},
                )
            )
    events.sort(key=lambda e: (_RANK.get(e.kind, 99), e.agent))
    return StepReport(step, tuple(sorted(positions)), tuple(events))


def carried_rows(fresh: Iterable[Symbol], step: int) -> dict[str, set[tuple[int, ...]]]:
    """The (agent, vertiport) rows of ``arrived`` and ``landed`` at ``step``, from
    the atoms that step's ground call added (what ``step_report`` needs next)."""
    out: dict[str, set[tuple[int, ...]]] = {"arrived": set(), "landed": set()}
    for name, row in _rows(fresh):
        if name in out:
            a, t, g = row
            if t == step:
                out[name].add((a, g))
    return out


# ------------------------------------------------------------------ messages


@dataclass(frozen=True, slots=True)
class Message:
    """One message of the protocol (a report may send thousands: slots keep them small)."""

    step: int
    sender: str
    receiver: str
    content: str
    text: str
    order: int | None = None
    #: ``manager:3``, ``uatm:1``, ``agent:5``, ``network``: the parties as the journal names them.
    sender_id: str = ""
    receiver_id: str = ""

    @property
    def kind(self) -> str:
        """The content's name: ``report``, ``relay``, ``new_route``, ``ack``, ..."""
        return self.content.split("(")[0]

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "from": self.sender,
            "to": self.receiver,
            "content": self.content,
            "text": self.text,
            "order": self.order,
            "kind": self.kind,
            "from_id": self.sender_id,
            "to_id": self.receiver_id,
        }


def party_id(value: Value) -> str:
    """``manager:3``, ``uatm:1``, ``agent:5`` or ``network``."""
    if isinstance(value, tuple) and len(value) > 1:
        return f"{value[0]}:{text(value[1])}"
    return text(value)


def party(value: Value) -> str:
    """``the manager of vp3``, ``UATM 1``, ``agent 5``, ``the UATM network``."""
    if isinstance(value, tuple) and len(value) > 1:
        n = value[1] if isinstance(value[1], int) else 0
        if value[0] == "manager":
            return f"the manager of vp{n}"
        if value[0] == "uatm":
            return f"UATM {n}"
        if value[0] == "agent":
            return f"agent {n}"
    if value == ("network",):
        return "the UATM network"
    return text(value)


def content_text(
    value: Value,
    routes: Mapping[tuple[int, int], Sequence[int]],
    outcome: Mapping[int, tuple[Sequence[int], Sequence[int]]],
) -> tuple[str, int | None]:
    """The English of a message's content, and the order it belongs to.
    ``routes``: the new route of (order, agent); ``outcome``: the agents each
    order rerouted and holds a route for."""
    name = value[0] if isinstance(value, tuple) else ""
    args = _int_args(value)
    if name == "report":
        return f"{en.corridor(*args)} is congested", None
    if name == "clear":
        return f"{en.corridor(*args)} is clear", None
    if name == "detour" and len(args) == 2:
        return f"detour all agents heading to vp{args[0]} via vp{args[1]}", None
    if name == "detour":
        return f"detour all agents heading to vp{args[0]} along the given route", None
    if name == "route_for":
        return f"a new route for agent {args[0]}", None
    if name == "cleared_takeoff":
        return f"cleared for take-off from vp{args[0]}", None
    if name == "cleared_landing":
        return f"cleared to land at vp{args[0]}", None
    if name == "hold" and not args:
        return "hold where you are", None
    if name == "hold_at":
        return f"hold at waypoint {args[0]}", None
    if name == "resume":
        return "resume your route", None
    if name == "who_covers":
        return f"who covers agent {args[0]}?", None
    if name == "relay":
        r, a = args
        return f"please relay order {r}'s route to agent {a}", r
    if name == "new_route":
        r = args[0]
        return f"new route (version: order {r})", r
    if name == "ack":
        return f"acknowledged, plan updated to the route of order {args[0]}", args[0]
    if name == "delivered":
        r, a = args
        return f"order {r}'s route delivered to agent {a}", r
    if name == "lapsed":
        r, a = args
        return f"order {r}'s route could not be given to agent {a}: it left the route", r
    if name == "done":
        r = args[0]
        rerouted, held = outcome.get(r, ((), ()))
        said = f"done: {en.agents(rerouted, 'no agent')} rerouted"
        if held:
            said += f"; {en.agents(held)} not yet reached"
        return said, r
    if name == "request_takeoff":
        return f"request take-off at vp{args[0]}", None
    if name == "request_landing":
        return f"request landing at vp{args[0]}", None
    return text(value), None


_KIND_RANK = {
    "ack": 0,
    "delivered": 1,
    "request_takeoff": 2,
    "request_landing": 2,
    "report": 3,
    "clear": 3,
    "detour": 3,
    "route_for": 3,
    "cleared_takeoff": 3,
    "cleared_landing": 3,
    "hold": 3,
    "hold_at": 3,
    "resume": 3,
    "who_covers": 4,
    "relay": 5,
    "new_route": 6,
    "lapsed": 7,
    "done": 8,
}


def messages(
    atoms: Iterable[Symbol],
    step: int,
    outcome: Mapping[int, tuple[Sequence[int], Sequence[int]]] | None = None,
) -> list[Message]:
    """The messages of ``step``, in the order of the protocol."""
    outcome = outcome or {}
    out: list[tuple[tuple[tuple[int, ...], str, str], Message]] = []
    symbols = list(atoms)
    # A report may send thousands of messages, of a few contents and parties:
    # each is put in words once.
    contents: dict[Value, tuple[tuple[int, ...], str, str, int | None]] = {}
    parties: dict[Value, tuple[str, str, str]] = {}
    for atom in natives(symbols):  # read in bulk
        if not isinstance(atom, tuple) or len(atom) != 5:
            continue
        _, sender, receiver, content, t = atom
        if t != step:
            continue
        said = contents.get(content)
        if said is None:
            words, order = content_text(content, {}, outcome)
            kind = content[0] if isinstance(content, tuple) else ""
            rank = (_KIND_RANK.get(kind, 9), order or 0, *_int_args(content))
            stop = "" if words.endswith("?") else "."
            said = contents[content] = (rank, text(content), words + stop, order)
        frm = parties.get(sender)
        if frm is None:
            said_by = party(sender)
            frm = parties[sender] = (said_by, party_id(sender), en.capital(said_by))
        to = parties.get(receiver)
        if to is None:
            said_to = party(receiver)
            to = parties[receiver] = (said_to, party_id(receiver), en.capital(said_to))
        rank, written, words, order = said
        message = Message(
            step,
            frm[0],
            to[0],
            written,
            f"{frm[2]} -> {to[0]}: {words}",
            order,
            frm[1],
            to[1],
        )
        out.append((((*rank, len(frm[0]), len(to[0])), frm[0], to[0]), message))
    out.sort(key=itemgetter(0))
    return [m for _, m in out]
