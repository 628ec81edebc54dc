"""``load_scenario``: a scenario file read, checked and made a ``Scenario``.

The file is read within its size limit, its text parsed (``reading``), its
grounding bounded (``grounding``), then the scenario is grounded and solved
alone (it must have exactly one model) and ``encodings/check.lp`` is run over
that model; the first ``err/2`` it derives refuses the scenario at the
offending fact's file and line (``messages``).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path

import clingo
from clingo import Symbol

from assistant.core.errors import ScenarioError
from assistant.core.limits import (
    MEMORY_SLACK,
    SCENARIO_LIMIT,
    read_text_bounded,
    resident_bytes,
)
from assistant.core.resources import encoding_path
from assistant.world.scenario.grounding import (
    _COUNTS,
    DEFAULT_BUDGET,
    _check_models,
    _Checked,
    _in_process_limit,
    _read_check,
    _static_size,
    _too_much_memory,
    _try_in_child,
)
from assistant.world.scenario.messages import _ERRORS, _describe
from assistant.world.scenario.model import Scenario, _Members, _Model, _model_rows
from assistant.world.scenario.reading import (
    _clingo_problem,
    _FactLines,
    _messages,
    _more,
    _parse,
    _Parsed,
)
from assistant.world.scenario.sources import _SourceIndex
from assistant.world.scenario.terms import _Const
from assistant.world.scenario.vocabulary import _CORE, VOCABULARY, Signature


def load_scenario(
    path: str | Path, *, time_budget: float = DEFAULT_BUDGET, memory_limit: int | None = None
) -> Scenario:
    """Load, check and return the scenario at ``path``; raise ``ScenarioError``.

    The file must be a regular file of at most ``SCENARIO_LIMIT`` bytes; loading
    takes at most ``time_budget`` seconds and, when ``memory_limit`` is given,
    the grounding at most that much memory (``--time-limit``, ``--memory-limit``)."""
    file = str(path)
    try:
        text = read_text_bounded(path, SCENARIO_LIMIT, "scenario")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ScenarioError(f"cannot read the scenario: {reason}", file, 0) from None
    return _load_text(text, file, Path(path), time_budget, memory_limit)


def _load_text(
    text: str, file: str, path: Path, budget: float, memory: int | None = None
) -> Scenario:
    parsed = _parse(text, file)
    in_process = _in_process_limit(budget)
    if memory is not None:  # about a kilobyte an atom: a larger program goes to the child
        in_process = min(in_process, max(memory // 1024, 1000))
    size, blame = _static_size(parsed, in_process)
    checked = None if size is not None else _try_in_child(text, file, budget, blame, memory)
    began = resident_bytes() if memory is not None else 0
    lines = parsed.lines
    # Only fact lines: the check is stratified over the scenario, so grounded
    # together they have as many models as the scenario alone.
    together = lines.whole and checked is None
    check = encoding_path("check.lp").read_text(encoding="utf-8") + _COUNTS

    messages, logger = _messages()
    ctl = clingo.Control(["--warn=none", "--models=2"], logger=logger)
    try:
        ctl.add("base", [], text)
        if together:
            ctl.add("check", [], check)
        ctl.ground([("base", []), ("check", [])] if together else [("base", [])])
    except RuntimeError as exc:
        line, message = _clingo_problem(messages, str(exc), text)
        raise ScenarioError(message, file, line) from None
    symbols: list[Symbol] | None = None
    groups: dict[Signature, list[Symbol]] = {}
    models = 0
    with ctl.solve(yield_=True) as handle:
        for found in handle:
            models += 1
            if models > 1:
                break
            if together:
                checked = _read_check(ctl, found)
            if not lines.whole:
                symbols = found.symbols(atoms=True)
            for name, arity in _CORE:
                if (name, arity) not in lines.sole:
                    groups[(name, arity)] = [
                        a.symbol
                        for a in ctl.symbolic_atoms.by_signature(name, arity)
                        if a.is_fact or found.contains(a.symbol)
                    ]
    _check_models(models, file, _first_line(parsed))
    if memory is not None:
        now = resident_bytes()
        if now > memory and now > began + MEMORY_SLACK:
            raise ScenarioError(_too_much_memory(memory), file, _first_line(parsed))
    model = _Model(symbols, lines)
    sources = _SourceIndex(file, text, parsed)
    derived = (
        {}
        if model.whole
        else _model_rows(model.symbols, set(VOCABULARY) - lines.sole, _ranged_args(parsed))
    )
    members = _Members(lines.given, derived)

    if checked is None:  # the check has not run in a child process: run it here
        checked = _Checked([], 0, [], 0)
        ctl.add("check", [], check)
        ctl.ground([("check", [])])
        with ctl.solve(yield_=True) as handle:
            for found in handle:
                checked = _read_check(ctl, found)
                break
    del ctl
    said = _Views(groups, lines)
    # Finding the line of an atom costs a lookup, so only the first
    # ``_LOOKED_UP`` errors (by kind, then atom) are looked up, and as many
    # warnings: a hostile check deriving 600,000 errors loads in a second.
    if checked.errors:
        # Raise on the first by line of those looked up; only its message is
        # written (a message may look through all atoms of a predicate).
        errors: list[tuple[int, int, Symbol]] = []  # (line, rank of the kind, atom)
        for sym in checked.errors:
            kind, atom = sym.arguments
            where = sources.lookup(atom, members)
            errors.append((where.line if where is not None else 0, _ERRORS.index(kind.name), atom))
        first = min(errors, key=lambda e: (e[0], e[1], str(e[2])))
        message = _describe(_ERRORS[first[1]], first[2], said)
        count = max(checked.error_count, len(errors))
        raise ScenarioError(message + _more(count - 1), file, first[0])
    warnings: list[tuple[int, str]] = []
    for sym in checked.warnings:
        kind, atom = sym.arguments
        where = sources.lookup(atom, members)
        warnings.append((where.line if where is not None else 0, _describe(kind.name, atom, said)))

    def ints(sig: Signature) -> frozenset[int]:
        return frozenset(lines.ints(sig)) if sig in lines.sole else _ints(groups[sig])

    if ("edge_range", 3) in lines.sole:
        waypoints = lines.waypoints()
    else:
        waypoints = {}
        for sym in groups[("edge_range", 3)]:
            u, v, p = (a.number for a in sym.arguments)
            waypoints.setdefault((u, v), set()).add(p)
    if ("edge", 2) in lines.sole:
        edges = frozenset((u, v) for u, v in lines.rows(("edge", 2)))
    else:
        edges = frozenset(
            (s.arguments[0].number, s.arguments[1].number) for s in groups[("edge", 2)]
        )
    first_step = _least_step(lines, groups)
    told: set[str] = set()
    shown: list[str] = []
    for line, message in sorted(warnings):
        if message not in told:  # one warning per agent without a loc
            told.add(message)
            shown.append(f"{file}:{line}: {message}")
    if checked.warning_count > len(checked.warnings):
        more = checked.warning_count - len(checked.warnings)
        shown.append(f"{file}: ... and {more} more warning{'s' if more > 1 else ''}")
    scenario = Scenario(
        path=path,
        program=text,
        warnings=tuple(shown),
        vertiports=ints(("vp", 1)),
        agents=ints(("agent", 1)),
        uatms=ints(("uatm", 1)),
        edges=edges,
        first_step=first_step,
        _model=model,
        _groups=groups,
        _sorted={},
        _waypoints={edge: tuple(sorted(ps)) for edge, ps in waypoints.items()},
        _sources=sources,
        _lines=lines,
        _derived=derived,
        _members=members,
    )
    lines.release()
    return scenario


def _ranged_args(parsed: _Parsed) -> dict[Signature, int]:
    """The predicates whose rules' heads have one argument that is not a constant
    (the same in each, ``plan(A, 1, 1, 2)``): that argument (``_ranged``)."""
    found: dict[Signature, set[int]] = {}
    for stmt in parsed.stmts:
        for head in stmt.heads:
            varying = {i for i, term in enumerate(head.args) if not isinstance(term, _Const)}
            found.setdefault(head.sig, set()).update(varying)
    return {sig: min(args) for sig, args in found.items() if len(args) == 1}


def _least_step(lines: _FactLines, groups: Mapping[Signature, Sequence[Symbol]]) -> int:
    """The first step: the least step of a ``loc``, else the least ``step``, else 1."""
    loc, step = ("loc", 5), ("step", 1)
    if loc in lines.sole:
        least = lines.least(loc, 1)
    else:
        least = min((s.arguments[1].number for s in groups[loc]), default=None)
    if least is None:
        if step in lines.sole:
            least = lines.least(step, 0)
        else:
            least = min((s.arguments[0].number for s in groups[step]), default=None)
    return least if least is not None else 1


class _Views(Mapping[Signature, Sequence[Symbol]]):
    """The model's atoms of a predicate, for messages: as grouped when loading, or
    read from the fact lines (when only they give the predicate)."""

    def __init__(self, groups: Mapping[Signature, Sequence[Symbol]], lines: _FactLines) -> None:
        self._groups = groups
        self._lines = lines
        self._read: dict[Signature, Sequence[Symbol]] = {}

    def __getitem__(self, sig: Signature) -> Sequence[Symbol]:
        if sig in self._groups:
            return self._groups[sig]
        if sig not in self._lines.sole:
            raise KeyError(sig)
        if sig not in self._read:
            self._read[sig] = self._lines.symbols(sig, in_order=True)
        return self._read[sig]

    def __iter__(self) -> Iterator[Signature]:
        return iter({*self._groups, *self._lines.sole})

    def __len__(self) -> int:
        return len({*self._groups, *self._lines.sole})


def _ints(atoms: Iterable[Symbol]) -> frozenset[int]:
    return frozenset(a.arguments[0].number for a in atoms)


def _first_line(parsed: _Parsed) -> int:
    """The line to blame for a scenario without exactly one model."""
    for stmt in parsed.stmts:
        if not stmt.normal or not stmt.heads:
            return stmt.line
    return 0
