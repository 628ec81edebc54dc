"""xclingo 2 in the benchmarks: the programs it explains, and its runs.

``code7_program(n, atom)`` is the paper's own Code 7
(``tests/paper/code7_change_route_all.lp``) over the Common Setting scaled to n
agents (``common.paper_scenario``), its bounds ``1 <= A, A <= 6`` changed to ``N``,
with trace annotations (``explain.py``).  ``session_program(calls, atom)`` is
the program a session grounded, from its recorded ground calls
(``common.recorder``), with a trace annotation per rule (``bench.py``).
``run_xclingo`` runs xclingo 2 on one, each run stopped after a timeout;
``child_plain`` is clingo alone on the same program (its annotations are
comments).
"""

from __future__ import annotations

import gc
import json
import re
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from common import PAPER_PROGRAMS, children_peak_rss_mb, common_setting, peak_rss_mb, repeat

#: xclingo labels for the rules of Code 7, by the head they derive.
_TRACES = {
    "plan(A, 1, 1, 2)": '"agent % plans vp1 -> vp2", A',
    "plan(A, 1, 2, 3)": '"agent % plans vp2 -> vp3", A',
    "source(A, U)": '"agent % starts at vp%", A, U',
    "target(A, V)": '"agent % heads to vp%", A, V',
    "plan(A, T+1, U, V)": '"agent % keeps vp% -> vp%", A, U, V',
    "plan(A, T+1, U1, V1)": '"agent % gets vp% -> vp%", A, U1, V1',
    "covered_agent(A, TM)": '"UATM % covers agent %", TM, A',
    "covered_by_uatm1(A)": '"agent % is covered by UATM 1", A',
    "uncovered_by_uatm1(A)": '"agent % is not covered by UATM 1 and flies to vp3", A',
    "covered(A, T, TM)": '"UATM % covers agent % at step %", TM, A, T',
    "detour_request(A, T+1)": '"agent % gets a detour request", A',
    "change_route(A, T)": '"agent % changes its route at step %", A, T',
}


def code7_program(n: int, show: str) -> str:
    """Code 7 with the Common Setting scaled to n agents, traced for xclingo 2;
    ``show`` is the atom pattern of ``%!show_trace`` (``detour_request(3,2)``)."""
    setting = common_setting(n, (PAPER_PROGRAMS / "common_setting.lp").read_text("utf-8"))
    code7 = (PAPER_PROGRAMS / "code7_change_route_all.lp").read_text(encoding="utf-8")
    code7 = code7.replace("1 <= A, A <= 6", f"1 <= A, A <= {n}")
    # xclingo 2 cannot translate an anonymous variable in a positive body literal
    # (its support rules become unsafe): name the only one, which changes nothing.
    anonymous = "loc(A, T, 1, 2, _)"
    assert anonymous in code7
    code7 = code7.replace(anonymous, "loc(A, T, 1, 2, P0)")
    lines: list[str] = []
    for line in code7.splitlines():
        head = line.split(":-")[0].strip()
        if ":-" in line and head in _TRACES:
            lines.append(f"%!trace_rule {{{_TRACES[head]}}}.")
        lines.append(line)
    lines.append(
        '%!trace {loc(A, T, U, V, P), "agent % is at waypoint % of vp% -> vp%", A, P, U, V}.'
    )
    lines.append(f"%!show_trace {{{show}}}.")
    return setting + "\n" + "\n".join(lines) + "\n"


def session_program(calls_file: str, show: str) -> str:
    """The program the session grounded, as one ``#program base``: the scenario,
    each part of the encodings instantiated as the recorded ground calls did (a
    part grounded twice with the same arguments once), the facts those calls
    added, a ``%!trace_rule`` label per rule (its head) and a ``%!trace`` per
    scenario predicate; ``show`` is the atom of ``%!show_trace``.  Anonymous
    variables of positive body literals are named (xclingo 2's support rules would
    be unsafe), directives left out."""
    import clingo
    import clingo.ast as cast

    from assistant.world.encodings import ENCODINGS, encoding_text
    from assistant.world.scenario import VOCABULARY

    spec = json.loads(Path(calls_file).read_text(encoding="utf-8"))
    parts: dict[str, tuple[list[str], list[Any]]] = {}
    for name in ENCODINGS:
        current = ["base"]

        def take(node: Any, current: list[str] = current) -> None:
            if node.ast_type == cast.ASTType.Program:
                current[0] = node.name
                parts.setdefault(node.name, ([p.name for p in node.parameters], []))
            elif node.ast_type == cast.ASTType.Rule:
                parts.setdefault(current[0], ([], []))[1].append(node)

        cast.parse_string(encoding_text(name), take)

    class Instantiate(cast.Transformer):
        def __init__(self, values: dict[str, clingo.Symbol]) -> None:
            self.values = values

        def visit_Function(self, node: Any) -> Any:
            if not node.arguments and node.name in self.values:
                return cast.SymbolicTerm(node.location, self.values[node.name])
            return node.update(**self.visit_children(node))

        def visit_SymbolicTerm(self, node: Any) -> Any:
            sym = node.symbol
            if (
                sym.type == clingo.SymbolType.Function
                and not sym.arguments
                and sym.name in self.values
            ):
                return cast.SymbolicTerm(node.location, self.values[sym.name])
            return node

    class Anonymous(cast.Transformer):
        count = 0

        def visit_Variable(self, node: Any) -> Any:
            if node.name != "_":
                return node
            Anonymous.count += 1
            return cast.Variable(node.location, f"Anon{Anonymous.count}")

    variable = re.compile(r"\b([A-Z][A-Za-z0-9_']*)")
    lines = [Path(spec["scenario"]).read_text(encoding="utf-8"), "% the session's facts"]
    done: set[tuple[str, tuple[str, ...]]] = set()
    signatures: set[tuple[str, int]] = set(VOCABULARY)
    for called, facts in spec["calls"]:
        for fact in facts:
            lines.append(f"{fact}.")
            symbol = clingo.parse_term(fact)
            signatures.add((symbol.name, len(symbol.arguments)))
        for name, args in called:
            if (name, tuple(args)) in done or name not in parts:
                continue
            done.add((name, tuple(args)))
            params, rules = parts[name]
            values = {p: clingo.parse_term(v) for p, v in zip(params, args)}
            lines.append(f"% part {name}({', '.join(args)})")
            for rule in rules:
                rule = Instantiate(values)(rule)
                body = [
                    Anonymous()(lit)
                    if lit.ast_type == cast.ASTType.Literal and lit.sign == cast.Sign.NoSign
                    else lit
                    for lit in rule.body
                ]
                rule = rule.update(body=body)
                head = str(rule.head)
                if rule.body and head != "#false":
                    # A label names only variables that a positive body atom has
                    # as an argument (xclingo 2 carries no others: ``I`` of
                    # ``route(r, K, I+1, _)`` would make its label rule unsafe).
                    plain = _plain_variables(rule.body)
                    names = [n for n in variable.findall(head) if n in plain]
                    label = "".join(
                        ("%" if piece in plain else "_") if i % 2 else piece
                        for i, piece in enumerate(variable.split(head))
                    ).replace('"', "'")
                    lines.append(
                        "%!trace_rule {" + f'"{label}"' + "".join(f", {n}" for n in names) + "}."
                    )
                lines.append(f"{rule}")
    for name, arity in sorted(signatures):
        args = [f"X{i}" for i in range(arity)]
        atom = f"{name}({', '.join(args)})" if args else name
        label = f"{name}({','.join(['%'] * arity)})" if arity else name
        lines.append("%!trace {" + f'{atom}, "{label}"' + "".join(f", {a}" for a in args) + "}.")
    lines.append(f"%!show_trace {{{show}}}.")
    return "\n".join(lines) + "\n"


def _plain_variables(body: Sequence[Any]) -> set[str]:
    """The variables that are arguments (maybe inside a function term) of the
    positive body atoms of a rule."""
    import clingo.ast as cast

    found: set[str] = set()

    def walk(term: Any) -> None:
        if term.ast_type == cast.ASTType.Variable:
            found.add(term.name)
        elif term.ast_type == cast.ASTType.Function:
            for arg in term.arguments:
                walk(arg)

    for lit in body:
        if lit.ast_type == cast.ASTType.Literal and lit.sign == cast.Sign.NoSign:
            atom = lit.atom
            if atom.ast_type == cast.ASTType.SymbolicAtom:
                walk(atom.symbol)
    return found


def run_xclingo(
    exe: str, program: str, runs: int, budget: float, timeout: float, memory: int | None = None
) -> dict[str, Any]:
    """xclingo 2 (the executable ``exe``) on ``program``: runs until ``runs`` or
    ``budget`` seconds (at least one), each stopped after ``timeout`` seconds, its
    address space capped at ``memory`` bytes if given; peak RSS is the largest of
    its runs'."""
    import resource

    def limit() -> None:
        assert memory is not None
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    times: list[float] = []
    lines = 0
    while len(times) < runs and (not times or sum(times) < budget):
        t0 = time.perf_counter()
        try:
            done = subprocess.run(
                [exe, "-n", "1", "1", program],
                capture_output=True,
                text=True,
                timeout=timeout,
                check=False,
                preexec_fn=None if memory is None else limit,
            )
        except subprocess.TimeoutExpired:
            return {"timeout": True, "rss": children_peak_rss_mb(), "times": times}
        times.append(time.perf_counter() - t0)
        if done.returncode != 0 or "ERROR" in done.stdout:
            tail = (done.stdout + done.stderr).strip().splitlines()[-1:]
            return {"error": tail or [f"exit {done.returncode}"], "rss": children_peak_rss_mb()}
        lines = sum(1 for line in done.stdout.splitlines() if "|__" in line)
    return {"times": times, "rss": children_peak_rss_mb(), "tree_lines": lines}


def child_plain(program: str, runs: int) -> dict[str, Any]:
    """clingo alone on a program file (xclingo's, whose annotations are comments)."""
    import clingo

    text = Path(program).read_text(encoding="utf-8")

    def read(model: clingo.Model) -> None:
        model.symbols(shown=True)

    def once() -> None:
        ctl = clingo.Control(["--warn=none", "--models=1"])
        ctl.add("base", [], text)
        ctl.ground([("base", [])])
        ctl.solve(on_model=read)

    times: list[float] = []
    for _ in range(runs):
        gc.collect()
        times += repeat(once, 1)
    return {"times": times, "rss": peak_rss_mb()}
