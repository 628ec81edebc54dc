"""Grounding a scenario within its time budget, and what ``check.lp`` derived.

Grounding cannot be interrupted in clingo, so the time budget works in two tiers.
A program that is provably small (no recursion, normal rules whose variables are
all bound by positive body atoms, at most ``_STATIC_LIMIT`` facts and rule
instances by an upper-bound estimate, or what the budget grounds at
``_SECONDS_PER_ATOM``) is grounded, solved and checked in this process directly:
that takes seconds at most.  Any other program is first grounded, solved and
checked in a child Python process that is killed when the budget runs out (its
address space is capped too); only when that succeeded is it grounded in this
process again, to get the model's atoms.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import permutations
from pathlib import Path

import clingo
from clingo import Symbol

from assistant.core.errors import ScenarioError
from assistant.core.limits import (
    resident_bytes,
    size_text,
)
from assistant.core.resources import encoding_path
from assistant.world.scenario.reading import _clingo_problem, _Parsed
from assistant.world.scenario.statements import _Stmt
from assistant.world.scenario.vocabulary import Signature

#: Default time budget (seconds) for grounding and solving a scenario.
DEFAULT_BUDGET = 10.0
#: A program whose estimated grounding size (facts plus rule instances) stays
#: below this is grounded in this process without a time limit.
_STATIC_LIMIT = 1_000_000
#: What grounding, solving and checking a scenario cost per atom of that estimate
#: (measured: 9 s for the 1.13 million atoms of the generated XL tier, 100,000
#: agents, on a 2-core machine): a larger budget lets a larger program be grounded
#: in this process, up to ``_IN_PROCESS_MAX`` (about 1 GB of memory a million).
_SECONDS_PER_ATOM = 8e-6
_IN_PROCESS_MAX = 2_000_000
#: Address-space cap of the child process that tries an unbounded-looking program.
_CHILD_MEMORY = 4 << 30


#: How many of the errors (and of the warnings) the check derived are read, looked
#: up in the file and turned into messages (issue 17: a check deriving 600,000
#: errors spent half a minute there); the others are only counted, by clingo.
_LOOKED_UP = 20
#: Added to ``check.lp``: how many errors and warnings it derived.
_COUNTS = """
check_count(err, N) :- N = #count { K, X : err(K, X) }.
check_count(warn, N) :- N = #count { K, X : warn(K, X) }.
"""


@dataclass(frozen=True)
class _Checked:
    """What ``check.lp`` derived: the first ``_LOOKED_UP`` ``err/2`` and ``warn/2``
    atoms (in clingo's order) and how many of each there are."""

    errors: list[Symbol]
    error_count: int
    warnings: list[Symbol]
    warning_count: int


def _read_check(ctl: clingo.Control, model: clingo.Model) -> _Checked:
    """The ``_Checked`` of the model found (while the solve handle is open)."""

    def first(name: str) -> list[Symbol]:
        out: list[Symbol] = []
        for atom in ctl.symbolic_atoms.by_signature(name, 2):
            if atom.is_fact or model.contains(atom.symbol):
                out.append(atom.symbol)
                if len(out) >= _LOOKED_UP:
                    break
        return out

    counts: dict[str, int] = {}
    for atom in ctl.symbolic_atoms.by_signature("check_count", 2):
        if atom.is_fact or model.contains(atom.symbol):
            kind, number = atom.symbol.arguments
            counts[kind.name] = number.number
    return _Checked(first("err"), counts.get("err", 0), first("warn"), counts.get("warn", 0))


def _in_process_limit(budget: float) -> int:
    """The estimated size up to which a program is grounded in this process:
    ``_STATIC_LIMIT``, or what ``budget`` seconds ground (at most ``_IN_PROCESS_MAX``)."""
    return max(_STATIC_LIMIT, min(_IN_PROCESS_MAX, int(budget / _SECONDS_PER_ATOM)))


def _static_size(parsed: _Parsed, limit: int = _STATIC_LIMIT) -> tuple[int | None, int]:
    """An upper bound of the grounding's size, or None and the line to blame.

    Sound for what it accepts: without recursion (through positive or negative
    literals), and with every variable of a rule bound by its positive body
    atoms, a rule has at most the product of its body predicates' sizes as
    instances (a ground body atom counts 1), and the grounder decides everything,
    so solving is trivial.
    """
    if parsed.largest_fact[0] > limit:
        return None, parsed.largest_fact[1]
    rules = sorted(parsed.stmts, key=lambda stmt: stmt.line)
    for stmt in rules:
        if not stmt.bounded:
            return None, stmt.line
    defined: dict[Signature, list[_Stmt]] = {}
    for stmt in rules:
        for head in stmt.heads:
            defined.setdefault(head.sig, []).append(stmt)
    cyclic = _cyclic(defined)
    for stmt in rules:
        if any(head.sig in cyclic for head in stmt.heads):
            return None, stmt.line

    sizes: dict[Signature, int] = {}
    total = parsed.all_fact_atoms()

    def instances(stmt: _Stmt) -> int:
        # Joining the body atoms in some order, an atom that brings new variables
        # multiplies the bindings by at most its size; one that brings none is a
        # test.  Every order gives an upper bound: take the best of them.
        atoms = stmt.pos_body
        if len(atoms) <= 6:
            orders: Iterable[Sequence[tuple[Signature, frozenset[str]]]] = permutations(atoms)
        else:
            orders = [sorted(atoms, key=lambda a: (-len(a[1]), size(a[0])))]
        best: int | None = None
        for order in orders:
            count, bound = 1, set[str]()
            for body_sig, names in order:
                if not names <= bound:
                    count *= size(body_sig)
                    bound |= names
            best = count if best is None else min(best, count)
        return 1 if best is None else best

    def size(sig: Signature) -> int:  # no recursion: the predicates form a DAG
        nonlocal total
        if sig not in sizes:
            count = parsed.fact_atoms(sig)
            for stmt in defined.get(sig, ()):
                atoms = instances(stmt) * stmt.head_factor
                count += atoms
                total += atoms
            sizes[sig] = count
        return sizes[sig]

    for stmt in rules:
        if stmt.heads:
            for head in stmt.heads:
                size(head.sig)
        else:  # a constraint
            total += instances(stmt)
        if total > limit:
            return None, stmt.line
    if total > limit:
        return None, parsed.largest_fact[1]
    return total, 0


def _cyclic(defined: Mapping[Signature, Sequence[_Stmt]]) -> set[Signature]:
    """The predicates that depend on themselves (through any body literal)."""
    edges = {
        sig: {dep for stmt in stmts for dep in stmt.body_sigs if dep in defined}
        for sig, stmts in defined.items()
    }
    cyclic: set[Signature] = set()
    for start in edges:  # few predicates: a search from each is fine
        seen: set[Signature] = set()
        stack = list(edges[start])
        while stack:
            sig = stack.pop()
            if sig == start:
                cyclic.add(start)
                break
            if sig not in seen:
                seen.add(sig)
                stack.extend(edges.get(sig, ()))
    return cyclic


# The child: ground and solve the scenario (stdin), then, when it has exactly one
# model, the check encoding (argv[2]) over it; print the number of models and the
# err/warn atoms as JSON.
_CHILD = r"""
import json, sys
try:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (int(sys.argv[1]), int(sys.argv[1])))
except Exception:
    pass
import clingo
messages = []
try:
    ctl = clingo.Control(["--warn=none", "--models=2"],
                         logger=lambda code, msg: messages.append(msg))
    ctl.add("base", [], sys.stdin.read())
    ctl.ground([("base", [])])
    models = 0
    with ctl.solve(yield_=True) as handle:
        for _ in handle:
            models += 1
    found = {"err": [], "warn": []}
    counts = {}
    if models == 1:
        with open(sys.argv[2], encoding="utf-8") as check:
            ctl.add("check", [], check.read() + sys.argv[3])
        ctl.ground([("check", [])])
        with ctl.solve(yield_=True) as handle:
            for model in handle:
                for name, out in found.items():
                    for atom in ctl.symbolic_atoms.by_signature(name, 2):
                        if atom.is_fact or model.contains(atom.symbol):
                            out.append(str(atom.symbol))
                            if len(out) >= int(sys.argv[4]):
                                break
                for atom in ctl.symbolic_atoms.by_signature("check_count", 2):
                    if atom.is_fact or model.contains(atom.symbol):
                        kind, number = atom.symbol.arguments
                        counts[kind.name] = number.number
                break
    print(json.dumps({"models": models, "found": found, "counts": counts}))
except (RuntimeError, MemoryError) as exc:
    print(json.dumps({"error": messages or [str(exc) or "out of memory"]}))
"""


def _too_much_memory(memory: int) -> str:
    return f"grounding and solving the scenario needs more than {size_text(memory)} of memory"


def _try_in_child(
    text: str, file: str, budget: float, line: int, memory: int | None = None
) -> _Checked:
    """Ground, solve and check in a child process within ``budget`` seconds, or raise.

    Returns what the check derived (``_Checked``).
    """
    too_long = (
        f"grounding and solving the scenario takes more than {budget:g} s; "
        "is a rule unbounded (like step(T+1) :- step(T)) or an interval too large?"
    )
    if not sys.executable:
        raise ScenarioError("cannot ground the scenario: no Python to run clingo in", file, line)
    clingo_dir = str(Path(clingo.__file__).resolve().parent.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (clingo_dir, env.get("PYTHONPATH")) if p)
    command = [
        sys.executable,
        "-c",
        _CHILD,
        str(_CHILD_MEMORY),
        str(encoding_path("check.lp")),
        _COUNTS,
        str(_LOOKED_UP),
    ]
    try:
        child = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            encoding="utf-8",
            env=env,
        )
    except OSError as exc:
        raise ScenarioError(f"cannot ground the scenario: {exc}", file, line) from None
    # Wait for the child in slices, reading its resident size between them: it
    # is killed past the time budget, or past ``memory`` (the address-space cap
    # of the child counts the libraries too, so it cannot be the memory limit).
    deadline = time.monotonic() + budget
    given: str | None = text
    stdout = ""
    with child:
        while True:
            left = deadline - time.monotonic()
            try:
                stdout, _ = child.communicate(given, timeout=max(0.0, min(0.05, left)))
                break
            except subprocess.TimeoutExpired:
                given = None
            problem = None
            if time.monotonic() >= deadline:
                problem = too_long
            elif memory is not None and resident_bytes(child.pid) > memory:
                problem = _too_much_memory(memory)
            if problem is not None:
                child.kill()
                child.communicate()
                raise ScenarioError(problem, file, line)
    try:
        report = json.loads(stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        raise ScenarioError(
            "grounding the scenario failed (out of memory?); is a rule unbounded?", file, line
        ) from None
    if "error" in report:
        at, message = _clingo_problem(report["error"], str(report["error"][0]).strip(), text)
        raise ScenarioError(message, file, at or line)
    _check_models(int(report["models"]), file, line)
    found, counts = report["found"], report["counts"]
    return _Checked(
        [clingo.parse_term(atom) for atom in found["err"]],
        int(counts.get("err", 0)),
        [clingo.parse_term(atom) for atom in found["warn"]],
        int(counts.get("warn", 0)),
    )


def _check_models(models: int, file: str, line: int) -> None:
    if models == 0:
        raise ScenarioError("the scenario has no model (a constraint fails)", file, line)
    if models > 1:
        raise ScenarioError(
            "the scenario has more than one model; it must describe one situation", file, line
        )
