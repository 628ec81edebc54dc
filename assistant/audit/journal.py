"""The session journal: every turn, append-only, each line chained to the last.

A journal is a file of JSON Lines (their format, chain and seal:
``assistant.audit.chain``; reading and checking one: ``assistant.audit.reading``).
The first line is a header (``format`` ``uatm-journal``, ``version`` 1, the
program, the scenario's path and SHA-256, the speaker, the start step, and a
summary of the network for reports); then one line per sentence (``type``
``turn``): who said it and what, the clauses parsed, the facts an order added,
the reply (``Reply.to_json()``), for a committed order its decision with the
justification graph of its reroutes (when agents share the shape of their
explanation, ``assistant.explain.shapes``, the graph of one agent of each shape
and the list of the others: ``grouped_record``), the messages sent, and the
step.  A ``resume`` line marks where ``uatm chat --resume`` went on with the
session.

A turn is written, flushed and ``fsync``-ed by the session's observer
(``Recorder``), before its reply is shown.  ``attach`` is what the command line
calls after it opened the session; ``rebuild`` replays a journal into a session
(for ``--resume``).
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import re
import sys
from collections.abc import Callable
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from assistant.audit.chain import (
    FORMAT,
    HEADER,
    MAC,
    PROGRAM,
    RESUME,
    TURN,
    VERSION,
    Writer,
    default_path,
    file_sha256,
    json_default,
    key_id,
    key_path,
    line_sha256,
    load_key,
    lock,
    now_iso,
)
from assistant.audit.reading import JournalError, JournalFile, read_journal
from assistant.core.errors import InputError, ScenarioError
from assistant.dialogue.reply import ERROR, ORDER, STEP

# The session's stages are imported where they are used (only a session that
# writes or resumes a journal needs them).
if TYPE_CHECKING:
    from assistant.dialogue.reply import Reply
    from assistant.dialogue.session import Session
    from assistant.dialogue.world import CommittedOrder
    from assistant.explain.explainer import Explanation
    from assistant.language.clauses import Utterance
    from assistant.world.scenario import Scenario


def header_record(session: Session, command: str | None = None, **more: Any) -> dict[str, Any]:
    """The first line of a journal of ``session``."""
    path = session.scenario.path.resolve()
    return {
        "type": HEADER,
        "format": FORMAT,
        "version": VERSION,
        "program": PROGRAM,
        "started": now_iso(),
        "pid": os.getpid(),
        "command": command,
        **more,
        "scenario": {"path": str(path), "name": path.name, "sha256": file_sha256(path)},
        "speaker": session.speaker,
        "start": session.start,
        "now": session.now,
        "time_limit": session.time_limit,
        "network": network_of(session.scenario),
    }


def keyed_header(header: dict[str, Any], key: bytes | None) -> dict[str, Any]:
    """The header with what ``verify`` needs to know how it was written: the key
    (``key``: its algorithm and ``key_id``, or null when there was no key) and
    that the journal is sealed."""
    return {**header, "key": {"mac": MAC, "id": key_id(key)} if key else None, "sealed": True}


def network_of(scenario: Scenario) -> dict[str, Any]:
    """What a report draws: vertiports, corridors and their waypoints, coverage,
    and where the agents are and go at the first step."""
    from assistant.dialogue.phrasing import chain

    def ints(name: str, arity: int) -> list[tuple[int, ...]]:
        out = []
        for atom in scenario.atoms_of(name, arity):
            args = atom.arguments
            if all(a.type.name == "Number" for a in args):
                out.append(tuple(a.number for a in args))
        return out

    corridors = []
    for u, v in sorted(scenario.edges):
        wps = scenario.waypoints(u, v)
        corridors.append(
            {
                "from": u,
                "to": v,
                "waypoints": len(wps),
                "first": wps[0] if wps else None,
                "last": wps[-1] if wps else None,
            }
        )
    covered: dict[tuple[int, int, int], list[int]] = {}
    for u, v, m, p in ints("covered_wp", 4):
        covered.setdefault((m, u, v), []).append(p)
    coverage = [
        {"uatm": m, "from": u, "to": v, "ranges": _runs(ps)}
        for (m, u, v), ps in sorted(covered.items())
    ]
    start = scenario.first_step
    positions = [
        {"agent": a, "step": t, "from": u, "to": v, "waypoint": p}
        for a, t, u, v, p in ints("loc", 5)
        if t == start
    ]
    legs: dict[int, set[tuple[int, int]]] = {}
    for a, t, u, v in ints("plan", 4):
        if t == start:
            legs.setdefault(a, set()).add((u, v))
    return {
        "vertiports": sorted(scenario.vertiports),
        "uatms": sorted(scenario.uatms),
        "agents": sorted(scenario.agents),
        "corridors": corridors,
        "coverage": coverage,
        "covers": [{"uatm": m, "vertiport": v} for m, v in ints("cover", 2)],
        "step": start,
        "positions": sorted(positions, key=lambda p: p["agent"]),
        "plans": [{"agent": a, "route": list(chain(ls))} for a, ls in sorted(legs.items())],
    }


def _runs(values: list[int]) -> list[list[int]]:
    """Sorted runs of consecutive numbers: ``[[1, 15], [18, 20]]``."""
    out: list[list[int]] = []
    for p in sorted(set(values)):
        if out and p == out[-1][1] + 1:
            out[-1][1] = p
        else:
            out.append([p, p])
    return out


def readable(value: Any) -> Any:
    """A parsed clause (a frozen dataclass) as a small dict: its kind and fields."""
    from assistant.language.clauses import Span

    if isinstance(value, Span):
        return [value.start, value.end]
    if is_dataclass(value) and not isinstance(value, type):
        out: dict[str, Any] = {"kind": type(value).__name__}
        for f in fields(value):
            out[f.name] = readable(getattr(value, f.name))
        return out
    if isinstance(value, (tuple, list)):
        return [readable(v) for v in value]
    return value


def decision_record(session: Session, order: CommittedOrder, reply: Reply) -> dict[str, Any]:
    """A committed order: what it decided, why (the justification graph of its
    ``rerouted`` atoms in the session's answer set), where the agents were."""
    from assistant.dialogue.phrasing import chain
    from assistant.world.facts import fn

    d = order.decision
    out: dict[str, Any] = {
        "order": d.order,
        "turn": order.turn,
        "words": order.text,
        "speaker": _order_speaker(order),
        "through": _through(session, order),
        "step": d.step,
        "readback": reply.extra.get("readback"),
        "confirmed": reply.extra.get("pending") is False,
        "closed": [list(c) for c in d.closed],
        "concerned": list(d.concerned),
        "reroutes": [r.to_json() for r in d.reroutes],
        "unreachable": list(d.unreachable),
        "unable": [u.to_json() for u in d.unable],
    }
    try:
        model = session.state_model()
        concerned = set(d.concerned)
        out["positions"] = [
            {"agent": a, "from": u, "to": v, "waypoint": p}
            for r, a, u, v, p in model.rows("at", 5)
            if r == d.order and a in concerned
        ]
        versions = {
            a: o for r, a, o in model.rows("version", 3) if r == d.order - 1 and a in concerned
        }
        before: dict[int, set[tuple[int, int]]] = {}
        for o, a, u, v in model.rows("leg", 4):
            if versions.get(a) == o:
                before.setdefault(a, set()).add((u, v))
        out["old_routes"] = {str(a): list(chain(ls)) for a, ls in sorted(before.items())}
        atoms = [fn("rerouted", d.order, r.agent) for r in d.reroutes]
        if atoms:
            expl = explainer_of(session).why(*atoms)
            record = justification_record(expl, [str(a) for a in atoms])
            out["justification"] = grouped_record(record, d.order, [r.agent for r in d.reroutes])
        else:
            out["justification"] = None
    except Exception as error:  # the journal must be written whatever the explainer does
        out["justification"] = {"error": f"{type(error).__name__}: {error}"}
    return out


def explainer_of(session: Session) -> Any:
    """The session's explainer as it stands (``Session.explainer`` takes the
    answer set in some versions and nothing in others)."""
    make: Callable[..., Any] = session.explainer
    try:
        names = set(inspect.signature(make).parameters)
    except (TypeError, ValueError):
        names = set()
    if "model" in names:
        return make(session.state_model())
    return make()


def justification_record(expl: Explanation, atoms: list[str]) -> dict[str, Any]:
    """An explanation as the journal keeps it (``Explanation.to_json()`` and its roots)."""
    return {
        "atoms": atoms,
        "roots": list(expl.roots),
        "others": expl.others,
        "steps": expl.to_json(),
    }


def grouped_record(record: dict[str, Any], order: int, rerouted: list[int]) -> dict[str, Any]:
    """A justification record with its agents grouped by shape (``assistant.explain.shapes``)
    when some agents share one: ``steps`` and ``roots`` are then the graph of
    each group's first agent only, and ``groups`` lists, for each, its first
    agent, all its agents and the sources of the others' given facts; each
    other agent's explanation is its first agent's with its own number and
    sources (``assistant.audit.model.agent_justification``).  A record where no
    two agents share a shape is kept as it is, without ``groups``."""
    from assistant.explain.shapes import placed, shape_groups

    steps = record["steps"]
    firsts, groups = shape_groups(steps, order, rerouted)
    if all(len(g["agents"]) == 1 for g in groups):
        return record
    roots = [root for root, _ in firsts.values()]
    kept = placed(steps, roots)
    ids = {old: new for new, old in enumerate(kept, start=1)}
    graph = []
    for i in kept:
        s = dict(steps[i - 1])
        s["id"] = ids[i]
        s["premises"] = [ids[p] for p in s["premises"] if p in ids]
        graph.append(s)
    return {**record, "roots": [ids[r] for r in roots], "steps": graph, "groups": groups}


def _order_speaker(order: CommittedOrder) -> int | None:
    for f in order.facts:
        if f.symbol.name == "order_by" and len(f.symbol.arguments) == 2:
            return int(f.symbol.arguments[1].number)
    return None


def _through(session: Session, order: CommittedOrder) -> int | None:
    if order.decision.reroutes:
        return order.decision.reroutes[0].via[0]
    speaker = _order_speaker(order)
    return session.uatm_of(speaker) if speaker is not None else None


def derived_messages(decision: dict[str, Any]) -> list[dict[str, Any]]:
    """The messages an order sent, derived from each reroute's ``via``: the
    manager to its UATM, that UATM to the agents it reaches directly, and for
    the others a relay to the UATM that covers them, which sends them the route."""
    speaker, through = decision.get("speaker"), decision.get("through")
    if speaker is None or through is None:
        return []
    step = decision["step"]
    msgs: list[dict[str, Any]] = [
        {
            "from": f"manager:{speaker}",
            "to": f"uatm:{through}",
            "kind": "order",
            "agent": None,
            "route": None,
            "step": step - 1,
            "text": decision["words"],
        }
    ]
    reroutes = decision["reroutes"]
    for r in sorted(reroutes, key=lambda r: (len(r["via"]) > 1, r["agent"])):
        via, a, route = r["via"], r["agent"], r["route"]
        stops = " -> ".join(f"vp{x}" for x in route)
        if len(via) > 1:
            for x, y in zip(via, via[1:]):
                msgs.append(
                    {
                        "from": f"uatm:{x}",
                        "to": f"uatm:{y}",
                        "kind": "relay",
                        "agent": a,
                        "route": route,
                        "step": r["step"],
                        "text": f"relay to agent {a}: {stops}",
                    }
                )
        msgs.append(
            {
                "from": f"uatm:{via[-1]}",
                "to": f"agent:{a}",
                "kind": "route",
                "agent": a,
                "route": route,
                "step": r["step"],
                "text": f"new route from step {r['step']}: {stops}",
            }
        )
    for m in msgs:
        m["derived"] = True
    return msgs


def journal_messages(reply: Reply) -> list[dict[str, Any]]:
    """The messages of the protocol a reply reports (an order's, or the steps of
    time it advanced), as the journal keeps them: read from the answer set's
    ``message/4`` atoms, so ``derived`` is false."""
    out: list[dict[str, Any]] = []
    for m in reply.extra.get("messages") or []:
        content = str(m.get("content", ""))
        agent = None
        match = re.search(r"agent:(\d+)", f"{m.get('from_id')} {m.get('to_id')}")
        relayed = re.fullmatch(r"relay\(\d+,(\d+)\)", content)
        if match or relayed:
            agent = int((match or relayed).group(1))  # type: ignore[union-attr]
        out.append(
            {
                "from": m.get("from_id"),
                "to": m.get("to_id"),
                "kind": m.get("kind"),
                "agent": agent,
                "route": None,
                "step": m.get("step"),
                "order": m.get("order"),
                "content": content,
                "text": m.get("text"),
                "derived": False,
            }
        )
    return out


def state_of(session: Session) -> dict[str, Any]:
    """What a replay must reproduce after each turn."""
    return {
        "speaker": session.speaker,
        "turn": session.turn,
        "now": session.now,
        "orders": [o.decision.order for o in session.orders],
        "pending": session.pending is not None,
    }


class Recorder:
    """The session observer that journals every turn."""

    def __init__(self, writer: Writer, session: Session) -> None:
        self.writer = writer
        self.speaker = session.speaker
        self.turn = session.turn
        self.warned = False

    def __call__(self, session: Session, reply: Reply, utterance: Utterance | None) -> None:
        if reply.kind == ERROR and not reply.extra.get("not_given"):
            return  # an error changes nothing (but one that ends a readback), the journal included
        committed = (
            session.turn != self.turn
            and reply.kind == ORDER
            and "undone" not in reply.extra
            and bool(session.orders)
            and session.orders[-1].turn == session.turn
        )
        order = session.orders[-1] if committed else None
        decision = decision_record(session, order, reply) if order is not None else None
        said = journal_messages(reply) if reply.kind in (ORDER, STEP) else []
        if not said and decision is not None:
            said = derived_messages(decision)
        record: dict[str, Any] = {
            "type": TURN,
            "time": now_iso(),
            "turn": session.turn,
            "speaker": self.speaker,
            "input": utterance.text if utterance is not None else reply.input,
            "confirm": reply.extra.get("pending") is True,
            "addressee": readable(utterance.addressee) if utterance is not None else None,
            "clauses": readable(list(utterance.clauses)) if utterance is not None else [],
            "facts": [str(f.symbol) for f in order.facts] if order is not None else [],
            "reply": reply.to_json(),
            "decision": decision,
            "messages": said,
            "acks": [m for m in said if m["kind"] == "ack"],
            "step": session.now,
            "state": state_of(session),
        }
        self.speaker = session.speaker
        self.turn = session.turn
        try:
            self.writer.write(record)
        except OSError as error:
            print(
                f"uatm: the journal {self.writer.path} cannot be written "
                f"({error.strerror or error}); this turn is not journaled",
                file=sys.stderr,
            )


def rebuild(
    session: Session, path: Path, on_warning: Callable[[str], None] | None = None
) -> JournalFile:
    """Make ``session`` the journaled session: the scenario of the header (its file
    unchanged), its speaker and start, and every journaled sentence said again
    through ``session.handle`` (an order read back and confirmed the same way);
    each reply must equal the journaled one.  Raises ``InputError``.

    A last line cut short by a crash (its reply was never shown) is left out,
    with a warning; the caller truncates it before appending.
    """
    try:
        jf = read_journal(path)
    except JournalError as error:
        raise InputError(f"cannot resume: {error.message}") from None
    problems = [
        p
        for p in jf.problems
        if not (p.kind == "incomplete" and p.line == len(jf.lines) and p.line > 1)
    ]
    if problems:
        first = problems[0]
        raise InputError(
            f"cannot resume from {path}: line {first.line}: {first.message} "
            f"(see: uatm audit verify {path})"
        )
    if len(problems) != len(jf.problems) and on_warning is not None:
        on_warning(
            f"{path}:{len(jf.lines)}: the last line was cut short when it was written; "
            "leaving it out (its reply was never shown)"
        )
    from assistant.dialogue.session import Session

    h = jf.header
    scenario = _journal_scenario(session, h)
    fresh = Session(scenario, speaker=h.get("speaker"), time_limit=session.time_limit)
    observers = session.observers
    vars(session).update(vars(fresh))
    session.observers = observers
    if session.start != h.get("start"):
        raise InputError(
            f"cannot resume from {path}: the scenario starts at step {session.start}, "
            f"the journal at step {h.get('start')}"
        )
    for line in jf.turns():
        if not line.complete:
            continue
        record = line.record
        assert record is not None
        text = str(record.get("input", ""))
        stopped = (record.get("reply") or {}).get("stopped")
        if isinstance(stopped, dict):  # a run that stopped: it stops there again
            session.stop_after = (int(stopped["step"]), str(stopped["by"]), str(stopped["reason"]))
        reply = session.handle(text, confirm=bool(record.get("confirm")))
        got = json.loads(json.dumps(reply.to_json(), default=json_default))
        if comparable(got) != comparable(record.get("reply")) or state_of(session) != record.get(
            "state"
        ):
            program = h.get("program")
            note = (
                f" (the journal was written by {program}; this is {PROGRAM})"
                if program != PROGRAM
                else ""
            )
            raise InputError(
                f"cannot resume from {path}: line {line.number}: {text!r} now gets a different "
                f"reply than the journal holds{note}"
            )
    return jf


def comparable(reply: Any) -> Any:
    """A journaled reply as a replay must give it again: all of it, but of an
    explanation's graph (``steps``, ``roots``, ``because``) only the steps shown.
    Among derivations of the same size the explainer may take another one from
    run to run; the steps it passes through (``hidden``) and their numbers may
    differ, what it says may not."""
    if not isinstance(reply, dict):
        return reply
    out = {k: v for k, v in reply.items() if k not in ("steps", "roots", "because")}
    for key in ("steps", "because"):
        steps = reply.get(key)
        if isinstance(steps, list):
            out[key] = [
                (s.get("text"), s.get("holds"), s.get("source"))
                for s in steps
                if isinstance(s, dict) and not s.get("hidden")
            ]
    return out


def _journal_scenario(session: Session, header: dict[str, Any]) -> Scenario:
    from assistant.world.scenario import load_scenario

    info = header.get("scenario") or {}
    path = Path(str(info.get("path", "")))
    try:
        digest = file_sha256(path)
    except OSError as error:
        raise InputError(
            f"cannot resume: the journal's scenario {path} cannot be read "
            f"({error.strerror or error})"
        ) from None
    if digest != info.get("sha256"):
        raise InputError(
            f"cannot resume: the scenario {path} has changed since the journal was written "
            f"(SHA-256 {digest[:12]}..., the journal says {str(info.get('sha256'))[:12]}...)"
        )
    if session.scenario.path.resolve() == path.resolve():
        return session.scenario
    try:
        loaded = load_scenario(
            path,
            time_budget=session.time_limit,
            memory_limit=getattr(session, "memory_limit", None),
        )
    except ScenarioError as error:
        raise InputError(f"cannot resume: {error}") from None
    for warning in loaded.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    return loaded


def _appender(jf: JournalFile, fd: int) -> Writer:
    """A writer that goes on with the chain of ``jf`` on ``fd`` (its lock held):
    the seal and a cut-short last line are dropped, the next write seals again,
    with the key the journal was written with (refused when it is not this user's)."""
    info = jf.header.get("key")
    key: bytes | None = None
    if isinstance(info, dict):
        key = load_key()
        if key is None or key_id(key) != info.get("id"):
            raise InputError(
                f"cannot resume {jf.path}: it was written with the journal key {info.get('id')}, "
                f"which is not {'available here' if key is None else 'this user key'} "
                f"({key_path()}): its new lines could not be keyed"
            )
    lines = [ln for ln in jf.lines if ln.complete]
    size = sum(len(ln.raw) + 1 for ln in lines)
    os.ftruncate(fd, size)
    last = lines[-1]
    assert last.record is not None
    return Writer(jf.path, int(last.record["seq"]) + 1, line_sha256(last.raw), key, fd, size)


def release(session: Session) -> None:
    """Close the journals ``session`` writes (and let go of their locks)."""
    for observer in session.observers:
        if isinstance(observer, Recorder):
            observer.writer.close()


def attach(session: Session, args: argparse.Namespace) -> None:
    """Journal ``session`` as the command line asks (``--journal``, ``--resume``).

    Without ``--journal`` the journal goes to the state folder; when that cannot be
    written, the session goes on unjournaled, with a warning.  With ``--resume``
    the session is first rebuilt from the journal, which then goes on.
    Raises ``InputError`` (or ``OSError`` for an explicit ``--journal``).
    """
    journal: Path | None = getattr(args, "journal", None)
    resume: Path | None = getattr(args, "resume", None)
    if resume is not None:
        if journal is not None and journal.resolve() != resume.resolve():
            raise InputError(
                "--resume goes on writing the journal it resumes; leave out --journal",
                suggestion=f"uatm chat --resume {resume}",
            )
        if getattr(args, "scenario", None) is not None or getattr(args, "speaker", None):
            print(
                "uatm: warning: --resume takes the scenario and speaker from the journal",
                file=sys.stderr,
            )

        def warn(w: str) -> None:
            print(f"uatm: warning: {w}", file=sys.stderr)

        try:
            fd = lock(resume)  # before reading it: no other writer from here on
        except OSError:
            rebuild(session, resume, warn)  # says why it cannot be resumed
            raise
        try:
            jf = rebuild(session, resume, warn)
            writer = _appender(jf, fd)
        except BaseException:
            os.close(fd)
            raise
        writer.write(
            {
                "type": RESUME,
                "time": now_iso(),
                "program": PROGRAM,
                "pid": os.getpid(),
                "turns": len([ln for ln in jf.turns() if ln.complete]),
                "state": state_of(session),
            }
        )
        session.observers.append(Recorder(writer, session))
        return
    command = getattr(args, "command", None)
    more: dict[str, Any] = {}
    transcript = getattr(args, "file", None)
    if command == "replay" and transcript is not None:
        more["transcript"] = str(transcript)
    key = load_key(create=True)
    if key is None:
        print(
            f"uatm: warning: no journal key ({key_path()} cannot be made or read): "
            "the journal is not keyed",
            file=sys.stderr,
        )
    header = keyed_header(header_record(session, command, **more), key)
    if journal is not None:
        writer = Writer.create(journal, header, key)
    else:
        place = default_path()
        try:
            writer = Writer.create(place, header, key)
        except (OSError, InputError) as error:
            reason = error.strerror if isinstance(error, OSError) else str(error)
            print(f"uatm: warning: no journal ({place}: {reason})", file=sys.stderr)
            return
    session.observers.append(Recorder(writer, session))
