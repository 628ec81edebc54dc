"""The session journal: every turn, append-only, each line chained to the last.

A journal is a file of JSON Lines.  The first line is a header (``format``
``uatm-journal``, ``version`` 1, the program, the scenario's path and SHA-256,
the speaker, the start step, and a summary of the network for reports); then
one line per sentence (``type`` ``turn``): who said it and what, the clauses
parsed, the facts an order added, the reply (``Reply.to_json()``), for a
committed order its decision with the justification graph of its reroutes (when
agents share the shape of their explanation, ``assistant.explain.shapes``, the graph of
one agent of each shape and the list of the others: ``grouped_record``), the
messages sent, and the step.  A ``resume`` line marks where ``uatm chat
--resume`` went on with the session.

Every line is one JSON object written as ``{"seq": N, "prev": H, ...,
"sha": S, "mac": M}``: ``seq`` counts the lines from 0, ``prev`` is the SHA-256
of the previous line's bytes (``null`` for the header), ``sha`` the SHA-256 of
the line itself up to ``,"sha"`` (closed by ``}``), and ``mac`` the
HMAC-SHA256, under the journal key, of the line up to ``,"mac"`` (closed by
``}``).  So a changed line no longer matches its own hash or the next line's
``prev``, a removed line leaves a gap in ``seq``, and a moved line comes out of
order: ``read_journal`` names the first such line.  The plain chain guards
against accidents and naive edits; the keyed one against a forger who
recomputes the hashes: without the key (``key_path``:
``$XDG_STATE_HOME/uatm-assistant/journal.key``, made ``0600`` when first
needed; the header names it by ``key_id``) no line can be made that verifies.

The last line is the seal (``type`` ``seal``): a keyed line whose ``seq`` and
``lines`` count the lines before it and whose ``prev`` is the hash of the last
of them.  Each write puts the new line where the seal was and a new seal after
it, in one write, then ``fsync``: so a journal whose session was killed between
turns ends with its seal (it verifies, and resumes), one killed inside a write
ends with a line cut short (named as such; ``--resume`` drops it), and one whose
last lines were removed has no seal, or a seal older than its last line
(``verify``: "truncated after line N").

One process writes a journal: the writer holds an advisory lock
(``fcntl.flock``) on it for the whole session, and a second writer is refused.
A turn is written, flushed and ``fsync``-ed by the session's observer, before
its reply is shown.  ``attach`` is what the command line calls after it opened
the session; ``rebuild`` replays a journal into a session (for ``--resume``).
"""

from __future__ import annotations

import argparse
import errno
import hashlib
import hmac
import inspect
import json
import os
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from assistant import __version__
from assistant.core.errors import InputError, ScenarioError
from assistant.core.limits import JOURNAL_LIMIT, KEY_LIMIT, SCENARIO_LIMIT, read_bounded
from assistant.dialogue.reply import ERROR, ORDER, STEP

# Reading and checking a journal (``read_journal``, ``verify``: ``uatm audit``)
# needs none of the session's stages; only writing and resuming one does, and
# those import them where they are used, so that ``uatm audit verify`` starts
# without loading the grammar, the encodings and the reasoner.
if TYPE_CHECKING:
    from assistant.dialogue.reply import Reply
    from assistant.dialogue.session import Session
    from assistant.dialogue.world import CommittedOrder
    from assistant.explain.explainer import Explanation
    from assistant.language.clauses import Utterance
    from assistant.world.scenario import Scenario

FORMAT = "uatm-journal"
VERSION = 1
PROGRAM = f"uatm-assistant {__version__}"

HEADER = "header"
TURN = "turn"
RESUME = "resume"
SEAL = "seal"
#: The keyed hash of the lines (the header's ``key`` says which key).
MAC = "HMAC-SHA256"

_SHA_TAIL = re.compile(rb',"sha":"([0-9a-f]{64})"\}$')
_SHA_TAIL_LENGTH = len(',"sha":"') + 64 + len('"}')
_MAC_TAIL = re.compile(rb',"mac":"([0-9a-f]{64})"\}$')
_MAC_TAIL_LENGTH = len(',"mac":"') + 64 + len('"}')

try:
    import fcntl
except ImportError:  # not on Windows: no lock there
    fcntl = None  # type: ignore[assignment]


# ------------------------------------------------------------------ places


def state_dir() -> Path:
    """``$XDG_STATE_HOME/uatm-assistant`` (default ``~/.local/state/uatm-assistant``)."""
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "uatm-assistant"


def default_path() -> Path:
    """A new journal's place when no ``--journal`` is given:
    ``journals/<time>-<pid>.jsonl`` (``-2``, ``-3``... when one session of the same
    process started in the same second)."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    folder = state_dir() / "journals"
    path = folder / f"{stamp}-{os.getpid()}.jsonl"
    k = 1
    while path.exists():
        k += 1
        path = folder / f"{stamp}-{os.getpid()}-{k}.jsonl"
    return path


def now_iso() -> str:
    """The current time, UTC, to the millisecond: ``2025-01-31T12:00:00.123Z``."""
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"


def file_sha256(path: Path) -> str:
    """The SHA-256 of a scenario file's bytes, in hex (a regular file of bounded size)."""
    return hashlib.sha256(read_bounded(path, SCENARIO_LIMIT, "scenario")).hexdigest()


# ------------------------------------------------------------------ the key


def key_path() -> Path:
    """Where the journal key is kept: ``$XDG_STATE_HOME/uatm-assistant/journal.key``."""
    return state_dir() / "journal.key"


def load_key(create: bool = False) -> bytes | None:
    """The journal key (32 random bytes, kept in hex), or None when there is none
    (or it cannot be read).  ``create`` makes one, readable by its owner only
    (``0600``), when the file is missing."""
    path = key_path()
    if create and not path.exists():
        try:
            path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            pass  # another process made it first: read it
        except OSError:
            return None
        else:
            try:
                os.write(fd, os.urandom(32).hex().encode("ascii") + b"\n")
                os.fsync(fd)
            finally:
                os.close(fd)
    try:
        text = read_bounded(path, KEY_LIMIT, "key").decode("ascii").strip()
        key = bytes.fromhex(text)
    except (OSError, ValueError):
        return None
    return key if len(key) >= 16 else None


def key_id(key: bytes) -> str:
    """The key's name in a journal header: the start of its SHA-256 (not the key)."""
    return hashlib.sha256(b"uatm-journal-key:" + key).hexdigest()[:16]


def line_mac(key: bytes, body: bytes) -> str:
    """The keyed hash of a line's bytes up to ``,"mac"`` (closed by ``}``)."""
    return hmac.new(key, body, hashlib.sha256).hexdigest()


def line_sha256(raw: bytes) -> str:
    """The SHA-256 of one journal line (without its line break), in hex."""
    return hashlib.sha256(raw).hexdigest()


# ------------------------------------------------------------------ writing


def encode_line(
    seq: int, prev: str | None, record: dict[str, Any], key: bytes | None = None
) -> bytes:
    """One journal line (without the line break): ``seq``, ``prev``, the record,
    ``sha``, and with a ``key`` its ``mac``."""
    body = {"seq": seq, "prev": prev, **record}
    text = json.dumps(body, ensure_ascii=True, separators=(",", ":"), default=_plain)
    sha = line_sha256(text.encode("ascii"))
    line = (text[:-1] + f',"sha":"{sha}"' + "}").encode("ascii")
    if key is None:
        return line
    return line[:-1] + f',"mac":"{line_mac(key, line)}"'.encode("ascii") + b"}"


def seal_record(lines: int) -> dict[str, Any]:
    """The last line of a journal: how many lines come before it."""
    return {"type": SEAL, "lines": lines, "time": now_iso()}


def _plain(value: object) -> object:
    """What ``json`` cannot write, written plainly (never an error in a journal)."""
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=str)
    return str(value)


class Writer:
    """Writes one journal file: chained lines, each followed by the seal.

    It holds the file open and locked (``fcntl.flock``, exclusive) until the
    process ends or ``close``: a second writer is refused (``lock``)."""

    def __init__(
        self,
        path: Path,
        seq: int,
        prev: str | None,
        key: bytes | None = None,
        fd: int | None = None,
        end: int | None = None,
    ) -> None:
        self.path = path
        self.seq = seq
        self.prev = prev
        self.key = key
        self.fd = fd if fd is not None else lock(path)
        #: Where the seal begins (the size of the file without it).
        self.end = end if end is not None else os.fstat(self.fd).st_size

    @classmethod
    def create(cls, path: Path, header: dict[str, Any], key: bytes | None = None) -> Writer:
        """A new journal at ``path`` (which must not hold one yet), its header written."""
        if path.is_dir():
            raise InputError(f"{path}: is a folder, not a journal file")
        if path.exists() and path.stat().st_size > 0:
            raise InputError(_already(path))
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = lock(path, create=True)
        if os.fstat(fd).st_size > 0:  # another writer began it since
            os.close(fd)
            raise InputError(_already(path))
        _sync_dir(path.parent)
        writer = cls(path, 0, None, key, fd, 0)
        writer.write(header)
        return writer

    def write(self, record: dict[str, Any]) -> None:
        """Write one record as a line where the seal was, and the seal after it,
        flushed to the disk before returning."""
        line = encode_line(self.seq, self.prev, record, self.key)
        sha = line_sha256(line)
        seal = encode_line(self.seq + 1, sha, seal_record(self.seq + 1), self.key)
        data = line + b"\n" + seal + b"\n"
        view = memoryview(data)
        at = self.end
        while view:
            written = _write_at(self.fd, view, at)
            view = view[written:]
            at += written
        os.ftruncate(self.fd, at)
        os.fsync(self.fd)
        self.end += len(line) + 1
        self.seq += 1
        self.prev = sha

    def close(self) -> None:
        """Let go of the file (and of its lock)."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def __del__(self) -> None:
        self.close()


def _write_at(fd: int, data: memoryview, offset: int) -> int:
    """``os.pwrite`` where there is one (not on Windows: a seek, then a write)."""
    if hasattr(os, "pwrite"):
        return os.pwrite(fd, data, offset)
    os.lseek(fd, offset, os.SEEK_SET)
    return os.write(fd, data)


def _already(path: Path) -> str:
    return (
        f"{path}: already holds a journal; give another file, or go on with it: "
        f"uatm chat --resume {path}"
    )


def lock(path: Path, create: bool = False) -> int:
    """Open ``path`` for writing and take its lock; raise ``InputError`` when
    another process holds it (one journal, one writer)."""
    flags = os.O_RDWR | (os.O_CREAT if create else 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags, 0o644)
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            os.close(fd)
            if error.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise InputError(
                    f"{path}: another uatm is writing this journal; one journal has one "
                    "writer: wait for that session to end, or give another file"
                ) from None
            raise
    return fd


def _sync_dir(folder: Path) -> None:
    """Make a new file's name durable (where the system allows it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# ------------------------------------------------------------------ records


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


# ------------------------------------------------------------------ reading


class JournalError(Exception):
    """A file that cannot be read as a journal at all (exit status 2)."""

    def __init__(self, message: str, line: int = 0) -> None:
        super().__init__(message)
        self.message = message
        self.line = line


@dataclass(frozen=True)
class Problem:
    """Something wrong with one line: ``broken`` (not a JSON object), ``incomplete``
    (cut short), ``changed``, ``removed`` (lines missing before it), ``reordered``."""

    line: int
    kind: str
    message: str

    @property
    def syntax(self) -> bool:
        """Whether the line cannot be read at all (as opposed to a broken chain)."""
        return self.kind in ("broken", "incomplete")

    def to_json(self) -> dict[str, Any]:
        return {"line": self.line, "kind": self.kind, "message": self.message}


@dataclass
class Line:
    """One line of a journal file: its number (from 1), bytes, and record if readable."""

    number: int
    raw: bytes
    record: dict[str, Any] | None
    complete: bool = True


@dataclass
class JournalFile:
    """A journal read and checked."""

    path: Path
    lines: list[Line]
    problems: list[Problem] = field(default_factory=list)
    #: The seal, the last line of the file (not among ``lines``), if there is one.
    seal: Line | None = None
    #: The checks made, as ``verify`` lists them ("keyed chain (HMAC-SHA256, key ...)").
    checked: list[str] = field(default_factory=list)
    #: What could not be checked, and why ("the key ... is not available here").
    unchecked: list[str] = field(default_factory=list)
    #: Whether the journal cannot be trusted even when no line is marked: it
    #: has no keyed chain or no seal (an older uatm, or a forger who took them out).
    unverifiable: bool = False

    @property
    def header(self) -> dict[str, Any]:
        record = self.lines[0].record
        assert record is not None
        return record

    @property
    def intact(self) -> bool:
        return not self.problems

    def marked(self, number: int) -> list[Problem]:
        """The problems of line ``number``."""
        return [p for p in self.problems if p.line == number]

    def turns(self) -> list[Line]:
        """The readable turn lines, in file order."""
        return [ln for ln in self.lines if ln.record is not None and ln.record.get("type") == TURN]


def read_journal(path: Path, key: bytes | None | bool = True) -> JournalFile:
    """Read and check a journal; raise ``JournalError`` when it is not one at all
    (missing, empty, no header, an unknown version, larger than ``JOURNAL_LIMIT``,
    not a regular file).  Lines that cannot be read, breaks in the chain, keyed
    hashes that do not match and a missing or older seal are ``problems``, in
    line order.  ``key``: the journal key (``True``: the user's, ``load_key``)."""
    try:
        data = read_bounded(path, JOURNAL_LIMIT, "journal")
    except FileNotFoundError:
        raise JournalError(f"{path}: no such journal") from None
    except OSError as error:
        if error.errno == errno.EISDIR:
            raise JournalError(f"{path}: is a folder, not a journal") from None
        raise JournalError(f"{path}: cannot be read ({error.strerror or error})") from None
    if not data:
        raise JournalError(f"{path}: the file is empty, not a journal")
    chunks = data.split(b"\n")
    ends_complete = chunks[-1] == b""
    if ends_complete:
        chunks.pop()
    lines: list[Line] = []
    problems: list[Problem] = []
    for i, raw in enumerate(chunks, start=1):
        complete = ends_complete or i < len(chunks)
        record, why = _parse_line(raw)
        if record is None:
            if not complete:
                problems.append(
                    Problem(i, "incomplete", f"line {i} is incomplete (its write was cut short)")
                )
            else:
                problems.append(Problem(i, "broken", f"line {i} is not a JSON object: {why}"))
        elif not complete and record.get("type") != SEAL:  # no line break: cut short
            problems.append(
                Problem(i, "incomplete", f"line {i} is incomplete (its write was cut short)")
            )
        lines.append(Line(i, raw, record, complete))
    first = lines[0].record
    if first is None:
        raise JournalError(f"{path}:1: not a journal: {problems[0].message}", 1)
    if first.get("type") != HEADER or first.get("format") != FORMAT:
        if first.get("type") in (TURN, RESUME, SEAL) and "seq" in first:
            raise JournalError(
                f"{path}:1: the header is missing: line 1 is entry {first.get('seq')} "
                "(the first line was removed or moved)",
                1,
            )
        raise JournalError(f"{path}:1: not a uatm journal (no {FORMAT} header)", 1)
    version = first.get("version")
    if version != VERSION:
        raise JournalError(
            f"{path}:1: journal version {version!r} is unknown (this uatm reads version {VERSION})",
            1,
        )
    problems.extend(_chain_problems(lines))
    jf = JournalFile(path, lines, problems)
    jf.checked.append("plain chain (SHA-256)")
    seal = lines[-1] if len(lines) > 1 and _is_seal(lines[-1]) else None
    if seal is not None:
        jf.seal = seal
        jf.lines = lines[:-1]
    _keyed_problems(jf, lines, load_key() if key is True else (key or None))
    _seal_problems(jf)
    problems.sort(key=lambda p: (p.line, p.syntax is False))
    return jf


def _is_seal(line: Line) -> bool:
    return line.record is not None and line.record.get("type") == SEAL


def _keyed_problems(jf: JournalFile, lines: list[Line], key: bytes | None) -> None:
    """Check every line's ``mac`` when the journal was written with ``key``."""
    info = jf.header.get("key")
    if "key" not in jf.header or not isinstance(info, dict):
        jf.unverifiable = True
        why = "written without a key" if "key" in jf.header else "written by an older uatm"
        jf.unchecked.append(
            f"keyed chain: the journal has none ({why}), so an edit with the hashes "
            "recomputed cannot be told"
        )
        return
    wanted = info.get("id")
    if key is None or key_id(key) != wanted:
        where = "is not available here" if key is None else "is not this user's key"
        jf.unchecked.append(f"keyed chain: the key {wanted} {where} ({key_path()})")
        return
    jf.checked.append(f"keyed chain ({MAC}, key {wanted})")
    for line in lines:
        if line.record is None:
            continue
        n = line.number
        found = _MAC_TAIL.search(line.raw)
        if found is None:
            message = f"line {n} was changed: it has no keyed hash (it was written without the key)"
        elif line_mac(key, line.raw[:-_MAC_TAIL_LENGTH] + b"}") != found.group(1).decode():
            message = f"line {n} was changed: its keyed hash does not match (key {wanted})"
        else:
            continue
        if not jf.marked(n):
            jf.problems.append(Problem(n, "changed", message))


def _seal_problems(jf: JournalFile) -> None:
    """The seal must be the last line and count the lines before it."""
    for line in jf.lines[1:]:
        if (
            line.record is not None
            and line.record.get("type") == SEAL
            and not jf.marked(line.number)
        ):
            jf.problems.append(
                Problem(
                    line.number,
                    "changed",
                    f"line {line.number} is a seal older than the last line "
                    "(lines were added after it, or moved)",
                )
            )
    if not jf.header.get("sealed"):
        jf.unverifiable = True
        jf.unchecked.append(
            "seal: the journal has none (written by an older uatm), so removed last lines "
            "cannot be told"
        )
        return
    last = jf.lines[-1]
    n = last.number
    if jf.seal is None:
        if last.complete and last.record is not None:  # (one cut short is named so)
            jf.problems.append(
                Problem(
                    n,
                    "truncated",
                    f"truncated after line {n}: the journal's seal is missing "
                    "(its last lines were removed)",
                )
            )
        return
    record = jf.seal.record
    assert record is not None
    count = record.get("lines")
    if count != len(jf.lines) or record.get("seq") != len(jf.lines):
        jf.problems.append(
            Problem(
                jf.seal.number,
                "truncated",
                f"truncated after line {n}: the seal counts {count!r} lines before it, "
                f"the journal has {len(jf.lines)}",
            )
        )
        return
    jf.checked.append(f"seal ({count} lines)")


def _parse_line(raw: bytes) -> tuple[dict[str, Any] | None, str]:
    if not raw.strip():
        return None, "the line is empty"
    try:
        value = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as error:
        return None, f"byte {error.start + 1} is not UTF-8"
    except json.JSONDecodeError as error:
        return None, f"{error.msg} at character {error.pos + 1}"
    if not isinstance(value, dict):
        return None, f"a JSON {type(value).__name__}, not an object"
    return value, ""


def _self_hash_ok(raw: bytes) -> bool:
    if _MAC_TAIL.search(raw) is not None:
        raw = raw[:-_MAC_TAIL_LENGTH] + b"}"
    match = _SHA_TAIL.search(raw)
    if match is None:
        return False
    body = raw[:-_SHA_TAIL_LENGTH] + b"}"
    return line_sha256(body) == match.group(1).decode("ascii")


def _chain_problems(lines: list[Line]) -> list[Problem]:
    """The first break of each kind along the chain, line by line."""
    out: list[Problem] = []
    flagged: set[int] = set()
    seqs = [ln.record.get("seq") if ln.record is not None else None for ln in lines]
    expected = 0
    previous: Line | None = None
    previous_suspect = False  # the previous line's own bytes are known to be wrong

    def flag(number: int, kind: str, message: str) -> None:
        if number not in flagged:
            flagged.add(number)
            out.append(Problem(number, kind, message))

    for index, line in enumerate(lines):
        record = line.record
        if record is None:
            expected += 1
            previous, previous_suspect = line, True
            continue
        n = line.number
        seq = record.get("seq")
        own = _self_hash_ok(line.raw)
        if not own:
            flag(n, "changed", f"line {n} was changed: it no longer matches its own hash")
        elif not isinstance(seq, int) or isinstance(seq, bool):
            flag(n, "changed", f"line {n} was changed: it has no entry number")
        elif seq > expected:
            later = expected in seqs[index + 1 :]
            if later:
                flag(
                    n,
                    "reordered",
                    f"line {n} is out of order: it holds entry {seq}, entry {expected} comes later",
                )
            else:
                missing = (
                    f"entry {expected}" if seq == expected + 1 else f"entries {expected}-{seq - 1}"
                )
                flag(n, "removed", f"a line was removed before line {n} ({missing} missing)")
        elif seq < expected:
            flag(
                n,
                "reordered",
                f"line {n} is out of order: it holds entry {seq}, which belongs before line {n}",
            )
        elif previous is None:
            if record.get("prev") is not None:
                flag(n, "changed", f"line {n} was changed: the header has a previous hash")
        elif record.get("prev") != line_sha256(previous.raw) and not previous_suspect:
            flag(
                previous.number,
                "changed",
                f"line {previous.number} was changed: line {n} holds a different hash of it",
            )
        if isinstance(seq, int) and not isinstance(seq, bool):
            expected = seq + 1
        else:
            expected += 1
        previous, previous_suspect = line, not own
    return out


@dataclass(frozen=True)
class Verdict:
    """What ``uatm audit verify`` says: the exit status and one line."""

    code: int
    message: str


def verify(path: Path) -> Verdict:
    """Check a journal: 0 and a summary, 1 naming the first line changed,
    removed or reordered, or the line after which it was truncated (or when it
    has no keyed chain or no seal to check), 2 for a file that cannot be read as
    a journal.  Each message says which checks were made (``checks``)."""
    try:
        jf = read_journal(path)
    except JournalError as error:
        return Verdict(2, error.message)
    syntax = [p for p in jf.problems if p.syntax]
    if syntax:
        return Verdict(2, f"{path}:{syntax[0].line}: {syntax[0].message}; {checks(jf)}")
    if jf.problems:
        first = jf.problems[0]
        more = len(jf.problems) - 1
        also = f" ({more} more line{'s' if more > 1 else ''} marked)" if more else ""
        what = "chain broken: " if first.kind != "truncated" else ""
        return Verdict(1, f"{path}:{first.line}: {what}{first.message}{also}; {checks(jf)}")
    if jf.unverifiable:
        return Verdict(1, f"{path}: cannot be verified: {summary(jf)}; {checks(jf)}")
    return Verdict(0, f"{path}: {summary(jf)}; {checks(jf)}")


def checks(jf: JournalFile) -> str:
    """Which checks were made, and which could not be: ``checked: ...; not checked: ...``."""
    out = "checked: " + ", ".join(jf.checked)
    if jf.unchecked:
        out += "; not checked: " + "; ".join(jf.unchecked)
    return out


def summary(jf: JournalFile) -> str:
    """One line about an intact journal."""
    h = jf.header
    turns = jf.turns()
    orders = sum(1 for t in turns if t.record is not None and t.record.get("decision"))
    resumed = sum(1 for ln in jf.lines if ln.record is not None and ln.record.get("type") == RESUME)
    speaker = h.get("speaker")
    who = f", speaker vp{speaker}" if speaker is not None else ""
    again = f", resumed {resumed} time{'s' if resumed > 1 else ''}" if resumed else ""
    return (
        f"chain intact: {len(jf.lines)} lines, {len(turns)} turns, {orders} "
        f"order{'s' if orders != 1 else ''} committed; scenario "
        f"{h.get('scenario', {}).get('name')}{who}; started {h.get('started')}{again}"
    )


# ------------------------------------------------------------------ resuming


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
        got = json.loads(json.dumps(reply.to_json(), default=_plain))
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


# ------------------------------------------------------------------ the CLI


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
