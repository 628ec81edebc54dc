"""Loading and checking a scenario: an ASP file in the paper's vocabulary.

``load_scenario`` reads the file, lets clingo's parser decide what every statement
is (only facts and rules over ``VOCABULARY`` pass), grounds and solves the
scenario alone (it must have exactly one model, within a time budget), runs
``encodings/check.lp`` over that model and refuses the scenario, at the offending
fact's file and line, when the check derives an ``err/2``.

Why this path and not clingo alone (``benchmarks/loading.py``, BENCHMARKS.md
"Scenario loading"): from the S to the L tier it loads in 0.66-0.78x the time
clingo takes to ground the file with ``check.lp`` and read the vocabulary in bulk,
although it also checks every statement and keeps the lines explanations cite.

Speed: a scenario of 300,000 facts must load in a few seconds, and clingo's
Python AST costs about 10 microseconds a statement.  So a line that is exactly one
fact with integer arguments (``loc(1, 1, 1, 2, 3).``) is recognised by a regular
expression and blanked before the rest is given to clingo's parser; blanking
cannot hide a directive (such a line holds no ``#``, ``%*``, ``*%`` or ``"``), and
when a statement of the rest spans a blanked line (a rule split over lines, a
block comment) the whole file is parsed by clingo instead.  ``#include`` is
renamed before parsing, so that clingo's parser reports it (as an unknown
directive) instead of reading the included file.

Asking clingo for the model's atoms costs about 10 microseconds an atom in
Python, more than grounding them, so the atoms of a predicate that only fact lines
give (no rule or other statement has it in its head) are read from those lines
instead (``_FactLines``): the views (vertiports, agents, corridors, waypoints,
first step) and ``atoms_of``.  When every statement is such a fact line, clingo's
atoms are not read at all, and the scenario and ``check.lp`` are grounded in one
call and solved once.  Explanations read the atoms of every predicate as plain
values (``Scenario.rows_of``): those of the predicates rules give are read once
when loading, from clingo's text of the whole model (``_model_rows``: one call).

Grounding cannot be interrupted in clingo, so the time budget works in two tiers.
A program that is provably small (no recursion, normal rules whose variables are
all bound by positive body atoms, at most ``_STATIC_LIMIT`` facts and rule
instances by an upper-bound estimate, or what the budget grounds at
``_SECONDS_PER_ATOM``) is grounded, solved and checked here directly: that takes
seconds at most.  Any other program is first grounded, solved and checked in a
child Python process that is killed when the budget runs out (its address space
is capped too); only when that succeeded is it grounded here again, to get the
model's atoms.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from itertools import groupby, permutations, product
from operator import itemgetter
from pathlib import Path
from typing import Any

import clingo
import clingo.ast as cast
from clingo import Symbol, SymbolType

from assistant.core.errors import ScenarioError
from assistant.core.limits import (
    MEMORY_SLACK,
    SCENARIO_LIMIT,
    read_text_bounded,
    resident_bytes,
    size_text,
)
from assistant.core.resources import data_dir, encoding_path
from assistant.core.values import Atom, Value, atom_of, native, to_symbol
from assistant.core.values import text as written

Signature = tuple[str, int]
#: The arguments of an atom, as plain values (``FactRows``).
Row = tuple[Any, ...]

# --------------------------------------------------------------- vocabulary

#: Every predicate a scenario may use, with its meaning: the one place to extend
#: the vocabulary (``docs/semantics.md`` explains the paper's ten).
VOCABULARY: Mapping[Signature, str] = {
    ("vp", 1): "vp(V): vertiport V exists",
    ("edge", 2): "edge(U, V): a corridor from U to V",
    ("uatm", 1): "uatm(M): UATM M exists",
    ("agent", 1): "agent(A): agent A exists",
    ("cover", 2): "cover(M, V): UATM M covers vertiport V",
    ("edge_range", 3): "edge_range(U, V, P): waypoint P lies on corridor U -> V",
    ("covered_wp", 4): "covered_wp(U, V, M, P): UATM M covers waypoint P of corridor U -> V",
    ("loc", 5): "loc(A, T, U, V, P): at step T agent A is at waypoint P of corridor U -> V",
    ("plan", 4): "plan(A, T, U, V): at step T agent A's plan uses corridor U -> V",
    ("step", 1): "step(T): step T is known",
    # Optional, used by later issues.
    ("speed", 2): "speed(A, S): agent A flies S waypoints a step (optional)",
    (
        "ready",
        3,
    ): "ready(A, V, T): agent A waits at vertiport V and asks for take-off from step T (optional)",
    ("uatm_link", 2): "uatm_link(M, N): UATM M can talk to UATM N (optional)",
}

_VOCABULARY_TEXT = ", ".join(f"{n}/{a}" for n, a in VOCABULARY)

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

_ONLY = "only facts and rules in the scenario vocabulary are allowed"

# A line that is exactly one fact of the vocabulary with integer (or integer
# interval) arguments, and maybe a line comment without "*".  Such a line holds no
# "#", "%*", "*%" or quote, so blanking it cannot change how clingo reads the rest.
_INT = r"(?:0|-?[1-9][0-9]*)"
_ARG = rf"[ \t]*{_INT}(?:[ \t]*\.\.[ \t]*{_INT})?[ \t]*"
_END = r"\)[ \t]*\.[ \t]*(?:%[^*\r\n]*)?\r?$"


def _fact_line(name: str, arity: int) -> str:
    """A pattern for a fact line of name/arity; group 1 is its arguments."""
    return rf"^[ \t]*{name}\(({','.join([_ARG] * arity)}){_END}"


_SIG_LINES = {sig: re.compile(_fact_line(*sig), re.MULTILINE) for sig in VOCABULARY}
# Any such line: group 1 is the name, group 2 the arguments (the name and the number
# of arguments tell whether it is one of the vocabulary's, as _SIG_LINES would).
_ANY_FACT_LINE = re.compile(
    rf"^[ \t]*([a-z_][A-Za-z0-9_']*)\(({_ARG}(?:,{_ARG})*){_END}", re.MULTILINE
)
_LINE_NAME = re.compile(r"[ \t]*([a-z_][A-Za-z0-9_']*)\(")
_INTERVAL = re.compile(rf"({_INT})[ \t]*\.\.[ \t]*({_INT})")
_ARITY = {name: arity for name, arity in VOCABULARY}
_MESSAGE = re.compile(r"^[^\n]*?:(\d+):(\d+)(?:-\d+(?::\d+)?)?: (?:error|warning|info): (.*)$")
_CLINGO_PLACE = re.compile(r"<\w+>:\d+:\d+(?:-\d+(?::\d+)?)?: ")
_INCLUDE = "#include"
_INCLUDE_RENAMED = "#inclXde"  # same length: columns stay right

# ------------------------------------------------------------------- public


@dataclass(frozen=True)
class Location:
    """Where a statement stands: the path as given, the 1-based line, its text."""

    file: str
    line: int
    text: str


@dataclass(frozen=True, eq=False)
class FactRows:
    """The atoms of one predicate of the scenario's model, as plain values.

    For a predicate only fact lines give (``Scenario.fact_rows``): one row of
    arguments per fact line, an interval (``plan(1..5, 1, 3, 4).``) as a
    ``range`` (every value of it; an empty one gives no atom), and the 1-based
    line of each row (``lines[i]`` is the line of ``rows[i]``).  The first
    ``plain`` rows have no interval, the others have one; each group is in the
    file's order.  An atom may be given by several rows.

    For a predicate rules give (``Scenario.rows_of``): the atoms of the model
    (values as ``assistant.core.values`` has them), one row each, but those that
    differ only by consecutive integers at the argument the rules vary, one row
    with a ``range`` there (after the ``plain`` rows: ``_ranged``); and no
    ``lines`` (``Scenario.source_of`` finds the statement of each atom)."""

    name: str
    rows: tuple[Row, ...]
    lines: tuple[int, ...] | None
    plain: int


@dataclass(frozen=True, eq=False)
class Scenario:
    """A checked scenario: its program text, its unique model and a few views on it."""

    path: Path
    program: str
    warnings: tuple[str, ...]
    vertiports: frozenset[int]
    agents: frozenset[int]
    uatms: frozenset[int]
    edges: frozenset[tuple[int, int]]
    first_step: int
    _model: _Model = field(repr=False)
    _groups: dict[Signature, list[Symbol]] = field(repr=False)  # model atoms, by predicate
    _sorted: dict[Signature, tuple[Symbol, ...]] = field(repr=False)
    _waypoints: Mapping[tuple[int, int], tuple[int, ...]] = field(repr=False)
    _sources: _SourceIndex = field(repr=False)
    _lines: _FactLines = field(repr=False)
    #: The rows of the predicates of the vocabulary that fact lines alone do not give.
    _derived: Mapping[Signature, FactRows] = field(repr=False)
    _members: _Members = field(repr=False)

    @property
    def atoms(self) -> frozenset[Symbol]:
        """The ground atoms of the scenario's unique model."""
        return self._model.atoms()

    def edge_length(self, u: int, v: int) -> int:
        """The number of ``edge_range`` waypoints of corridor u -> v (0 if none)."""
        return len(self._waypoints.get((u, v), ()))

    def waypoints(self, u: int, v: int) -> tuple[int, ...]:
        """The ``edge_range`` waypoints of corridor u -> v, sorted."""
        return self._waypoints.get((u, v), ())

    def atoms_of(self, name: str, arity: int) -> tuple[Symbol, ...]:
        """The model's atoms of predicate name/arity, sorted (cached)."""
        sig = (name, arity)
        found = self._sorted.get(sig)
        if found is None:
            if sig in self._lines.sole:  # only fact lines give it: read them
                found = self._lines.symbols(sig)
            elif self._model.whole:  # every atom is of a fact line: none of this one
                found = ()
            else:
                if sig not in self._groups and _ALL not in self._groups:
                    self._group_all()  # once, for the predicates not grouped when loading
                found = tuple(sorted(self._groups.get(sig, ())))
            self._sorted[sig] = found
        return found

    def fact_rows(self, name: str, arity: int) -> FactRows | None:
        """The atoms of predicate name/arity as the fact lines give them, read when
        loading (no clingo symbol is made): for a predicate of the vocabulary that
        only fact lines give (no rule, no fact clingo's parser read), else None.
        The model's atoms of the predicate are exactly those of the rows, and the
        first row (by line) that gives an atom, preferring a row without an
        interval, is the line ``source_of`` names."""
        return self._lines.given.get((name, arity))

    def rows_of(self, name: str, arity: int) -> FactRows | None:
        """The model's atoms of predicate name/arity of the vocabulary as plain
        values, read when loading (None for another predicate): ``fact_rows``
        when only fact lines give it, else every atom of the model, read from
        clingo in bulk when loading (``_model_rows``)."""
        sig = (name, arity)
        given = self._lines.given.get(sig)
        return given if given is not None else self._derived.get(sig)

    def source_of(self, atom: Symbol) -> Location | None:
        """The statement (fact or rule) that gives ``atom``, or None."""
        return self._sources.lookup(atom, self._members)

    def source_of_value(self, atom: Atom) -> Location | None:
        """``source_of`` an atom given as a plain value (``assistant.core.values``)."""
        return self._sources.lookup_value(atom, self._members)

    def _group_all(self) -> None:
        # Names are unique in the vocabulary, so the name alone tells the signature.
        groups: dict[str, list[Symbol]] = {}
        for sym in self._model.symbols:
            groups.setdefault(sym.name, []).append(sym)
        for name, syms in groups.items():
            self._groups.setdefault((name, len(syms[0].arguments)), syms)
        self._groups[_ALL] = []


_ALL: Signature = ("", -1)  # in Scenario._groups: the whole model is grouped
_Ranges = list[tuple[int, tuple[tuple[int, int, int], ...]]]


class _Model:
    """The model's atoms: a tuple from clingo, a frozenset when first asked for.

    When every atom is of a fact line (``lines.whole``), clingo's atoms are not
    read at all: the tuple is built from the fact lines when first asked for.
    """

    def __init__(self, symbols: Sequence[Symbol] | None, lines: _FactLines) -> None:
        self.whole = symbols is None
        self._symbols = None if symbols is None else tuple(symbols)
        self._lines = lines
        self._set: frozenset[Symbol] | None = None

    @property
    def symbols(self) -> tuple[Symbol, ...]:
        if self._symbols is None:
            self._symbols = tuple(atom for sig in VOCABULARY for atom in self._lines.symbols(sig))
        return self._symbols

    def atoms(self) -> frozenset[Symbol]:
        if self._set is None:
            self._set = frozenset(self.symbols)
        return self._set


#: An atom of one name in clingo's text of flat atoms (``_flat_rows``): its
#: arguments.  It starts with a literal, which the search looks for quickly.
_FLAT_ATOM = r",{name}\(([^()]*)\)"


def _model_rows(
    symbols: Sequence[Symbol], sigs: Iterable[Signature], ranged: Mapping[Signature, int]
) -> dict[Signature, FactRows]:
    """The model's atoms (``symbols``) of each predicate of ``sigs``, as plain rows;
    for a predicate of ``ranged``, the atoms that differ only by consecutive
    integers at that argument as one row with a ``range`` there (``_ranged``).

    Reading symbols one by one costs calls into clingo for each (a scenario's
    rules give tens of thousands of atoms); here clingo writes them all as the
    text of one tuple (one call), read by ``_flat_rows`` when every atom is a
    name and integers; else (strings, constants, terms) the symbols are read
    one by one.
    """
    out: dict[Signature, FactRows] = {}
    written = "," + str(clingo.Function("", symbols))[1:-1] if len(symbols) > 1 else ""
    # Every atom of the model is of the vocabulary, with arguments: as many "("
    # as atoms means that none has a term inside another.
    flat = '"' not in written and "#" not in written and written.count("(") == len(symbols)
    for name, arity in sorted(sigs):
        read = _flat_rows(written, name) if written and flat else None
        if read is not None and set(map(len, read)) <= {arity}:
            rows: list[Row] = list(map(tuple, read))
        else:
            rows = [
                atom_of(sym)[1:]
                for sym in symbols
                if sym.type == SymbolType.Function
                and sym.positive
                and sym.name == name
                and len(sym.arguments) == arity
            ]
        pos = ranged.get((name, arity))
        plain, wide = _ranged(rows, pos) if pos is not None else (rows, [])
        out[(name, arity)] = FactRows(name, (*plain, *wide), None, len(plain))
    return out


#: Consecutive integers at least this many become one row with a range (``_ranged``).
_RUN = 4


def _ranged(rows: Sequence[Row], pos: int) -> tuple[list[Row], list[Row]]:
    """``rows`` with those that differ only by ``_RUN`` or more consecutive integers
    at argument ``pos`` as one row with a ``range`` there: the rows left as
    they are, then those with a range.  A scenario's rules give an atom per
    agent or per waypoint (``plan(A, 1, 1, 2) :- agent(A), ...``): a few rows
    instead of tens of thousands, which explanations look through at once.

    The rows are sorted and grouped with built-ins (``itemgetter``); a group
    whose values at ``pos`` are one run (most) is taken whole."""
    if not rows or set(map(type, map(itemgetter(pos), rows))) != {int}:
        return list(rows), []  # a value at ``pos`` that is not an integer
    others = [i for i in range(len(rows[0])) if i != pos]
    try:
        ordered = sorted(rows, key=itemgetter(*others, pos))
    except TypeError:  # values of several kinds (integers, names) in another argument
        return list(rows), []
    runs: Iterable[tuple[object, Iterable[Row]]] = (
        groupby(ordered, itemgetter(*others)) if others else [((), ordered)]
    )
    plain: list[Row] = []
    wide: list[Row] = []
    for _, run in runs:
        group = list(run)
        values = list(map(itemgetter(pos), group))
        if values[-1] - values[0] == len(values) - 1 and len(values) >= _RUN:
            row = group[0]
            wide.append((*row[:pos], range(values[0], values[-1] + 1), *row[pos + 1 :]))
            continue
        start = 0
        for i in range(1, len(values) + 1):
            if i < len(values) and values[i] == values[i - 1] + 1:
                continue
            if i - start >= _RUN:
                row = group[start]
                wide.append((*row[:pos], range(values[start], values[i - 1] + 1), *row[pos + 1 :]))
            else:
                plain.extend(group[start:i])
            start = i
    return plain, wide


def _flat_rows(written: str, name: str) -> list[Any] | None:
    """The arguments of the atoms of ``name`` in ``written``, clingo's text of flat
    atoms (no term inside another) with a comma before each, as JSON reads them
    (None unless they are integers).

    Each ``,name(`` starts an atom of that name (a classically negated one is
    ``,-name(``), and its arguments end at the next ")".  Clingo writes the
    atoms of a predicate together: when the text from the first such atom to
    the end of the last holds only atoms of the name (as many "(" as
    ``,name(``), it is read as it is, with the text's own replace; else the
    atoms are found one by one (``_FLAT_ATOM``).
    """
    opening = f",{name}("
    first = written.find(opening)
    if first < 0:
        return []
    run = written[first : written.find(")", written.rfind(opening)) + 1]
    if run.count("(") == run.count(opening):
        text = run.replace(opening, ",[").replace(")", "]")
    else:
        text = ",[" + "],[".join(re.findall(_FLAT_ATOM.format(name=re.escape(name)), written)) + "]"
    try:
        read: list[Any] = json.loads("[" + text[1:] + "]")
    except ValueError:
        return None
    return read


class _Members:
    """Whether an atom is in the model, from the plain rows of its predicate
    (``Scenario.rows_of``), without asking clingo: a set of the rows without an
    interval, made when first asked about the predicate, and the others."""

    def __init__(
        self, given: Mapping[Signature, FactRows], derived: Mapping[Signature, FactRows]
    ) -> None:
        self._rows = {**derived, **given}
        self._sets: dict[Signature, tuple[frozenset[tuple[Any, ...]], tuple[Row, ...]]] = {}

    def __call__(self, atom: Symbol) -> bool:
        value = native(atom)
        if not isinstance(value, tuple) or atom.negative:
            return False
        sig = (value[0], len(value) - 1)
        rows = self._rows.get(sig)
        if rows is None:
            return False
        found = self._sets.get(sig)
        if found is None:
            found = self._sets[sig] = (frozenset(rows.rows[: rows.plain]), rows.rows[rows.plain :])
        plain, wide = found
        args = value[1:]
        return args in plain or any(
            all(v in x if type(x) is range else v == x for x, v in zip(row, args)) for row in wide
        )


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


# ------------------------------------------------------------ term patterns


@dataclass(frozen=True)
class _Const:
    value: Symbol


@dataclass(frozen=True)
class _Var:
    name: str


@dataclass(frozen=True)
class _Interval:
    low: int
    high: int


@dataclass(frozen=True)
class _Fun:
    name: str
    args: tuple[_Term, ...]


@dataclass(frozen=True)
class _Pool:
    alternatives: tuple[_Term, ...]


@dataclass(frozen=True)
class _Op:
    op: str  # "+", "-", "*", "/", "\\", "**", "&", "?", "^", "neg", "abs", "~"
    args: tuple[_Term, ...]


@dataclass(frozen=True)
class _Any:
    pass


_Term = _Const | _Var | _Interval | _Fun | _Pool | _Op | _Any
_Binding = dict[str, Symbol]

_BINARY = {
    cast.BinaryOperator.Plus: "+",
    cast.BinaryOperator.Minus: "-",
    cast.BinaryOperator.Multiplication: "*",
    cast.BinaryOperator.Division: "/",
    cast.BinaryOperator.Modulo: "\\",
    cast.BinaryOperator.Power: "**",
    cast.BinaryOperator.And: "&",
    cast.BinaryOperator.Or: "?",
    cast.BinaryOperator.XOr: "^",
}
_UNARY = {
    cast.UnaryOperator.Minus: "neg",
    cast.UnaryOperator.Absolute: "abs",
    cast.UnaryOperator.Negation: "~",
}
_COMPARE: dict[Any, Callable[[Symbol, Symbol], bool]] = {
    cast.ComparisonOperator.Equal: lambda a, b: a == b,
    cast.ComparisonOperator.NotEqual: lambda a, b: a != b,
    cast.ComparisonOperator.LessThan: lambda a, b: a < b,
    cast.ComparisonOperator.LessEqual: lambda a, b: a <= b,
    cast.ComparisonOperator.GreaterThan: lambda a, b: a > b,
    cast.ComparisonOperator.GreaterEqual: lambda a, b: a >= b,
}


def _term(node: Any) -> _Term:
    """A pattern for an AST term."""
    kind = node.ast_type
    if kind == cast.ASTType.Variable:
        return _Any() if node.name == "_" else _Var(node.name)
    if kind == cast.ASTType.SymbolicTerm:
        return _Const(node.symbol)
    if kind == cast.ASTType.Function:
        if node.external:
            return _Any()
        return _Fun(node.name, tuple(_term(a) for a in node.arguments))
    if kind == cast.ASTType.Interval:
        low, high = _term(node.left), _term(node.right)
        if _is_number(low) and _is_number(high):
            assert isinstance(low, _Const) and isinstance(high, _Const)
            return _Interval(low.value.number, high.value.number)
        return _Any()
    if kind == cast.ASTType.Pool:
        return _Pool(tuple(_term(a) for a in node.arguments))
    if kind == cast.ASTType.BinaryOperation:
        op = _BINARY.get(node.operator_type)
        if op is None:
            return _Any()
        return _Op(op, (_term(node.left), _term(node.right)))
    if kind == cast.ASTType.UnaryOperation:
        op = _UNARY.get(node.operator_type)
        if op is None:
            return _Any()
        return _Op(op, (_term(node.argument),))
    return _Any()


def _is_number(term: _Term) -> bool:
    return isinstance(term, _Const) and term.value.type == SymbolType.Number


def _arith(op: str, xs: Sequence[int]) -> int | None:
    a = xs[0]
    if op == "neg":
        return -a
    if op == "abs":
        return abs(a)
    if op == "~":
        return ~a
    b = xs[1]
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op in ("/", "\\"):
        if b == 0:
            return None
        quotient = abs(a) // abs(b) * (1 if (a >= 0) == (b >= 0) else -1)
        return quotient if op == "/" else a - b * quotient
    if op == "**":
        return a**b if b >= 0 else None
    if op == "&":
        return a & b
    if op == "?":
        return a | b
    return a ^ b


def _eval(term: _Term, binding: _Binding) -> Symbol | None:
    """The value of a pattern under ``binding``, None when it is not one value."""
    if isinstance(term, _Const):
        return term.value
    if isinstance(term, _Var):
        return binding.get(term.name)
    if isinstance(term, _Fun):
        args = [_eval(a, binding) for a in term.args]
        if any(a is None for a in args):
            return None
        values = [a for a in args if a is not None]
        return clingo.Tuple_(values) if term.name == "" else clingo.Function(term.name, values)
    if isinstance(term, _Op):
        vals = [_eval(a, binding) for a in term.args]
        if any(v is None or v.type != SymbolType.Number for v in vals):
            return None
        result = _arith(term.op, [v.number for v in vals if v is not None])
        return None if result is None else clingo.Number(result)
    return None


def _match(term: _Term, sym: Symbol, binding: _Binding) -> bool:
    """Does ``sym`` match the pattern (binding variables consistently)?"""
    if isinstance(term, _Any):
        return True
    if isinstance(term, _Const):
        return term.value == sym
    if isinstance(term, _Var):
        bound = binding.get(term.name)
        if bound is None:
            binding[term.name] = sym
            return True
        return bound == sym
    if isinstance(term, _Interval):
        return sym.type == SymbolType.Number and term.low <= sym.number <= term.high
    if isinstance(term, _Fun):
        if sym.type != SymbolType.Function or sym.name != term.name:
            return False
        args = sym.arguments
        return len(args) == len(term.args) and all(
            _match(t, a, binding) for t, a in zip(term.args, args, strict=True)
        )
    if isinstance(term, _Pool):
        for alternative in term.alternatives:
            trial = dict(binding)
            if _match(alternative, sym, trial):
                binding.update(trial)
                return True
        return False
    value = _eval(term, binding)  # _Op: compare when it can be computed
    return value is None or value == sym


# --------------------------------------------------------------- statements


@dataclass(frozen=True)
class _AtomPat:
    name: str
    args: tuple[_Term, ...]

    @property
    def sig(self) -> Signature:
        return (self.name, len(self.args))


@dataclass(frozen=True)
class _Lit:
    """A body literal that can be checked once its variables are bound."""

    positive: bool
    atom: _AtomPat | None = None
    compare: tuple[Any, _Term, _Term] | None = None


@dataclass
class _Stmt:
    """A rule (or a fact clingo's parser had to read) of the scenario."""

    line: int
    end_line: int
    heads: tuple[_AtomPat, ...]
    body: tuple[_Lit, ...]
    body_sigs: frozenset[Signature]
    normal: bool  # one head atom (or none), only atoms and comparisons in the body
    bounded: bool  # normal, every variable bound by a body atom, no body pools/intervals
    head_factor: int  # atoms per instance (head intervals and pools)
    pos_body: tuple[tuple[Signature, frozenset[str]], ...]  # (signature, its variables)
    ground_key: str | None  # a fact whose atom prints as this string


class _FactLines:
    """What the fact lines of the text say (the lines read by the regular
    expression, not by clingo), for the predicates only they give.

    ``sole`` are the predicates whose atoms are exactly those of their fact lines:
    the lines were read by the regular expression and no statement clingo's parser
    read has one in its head (as an atom or a classically negated one).  The atoms
    of such a predicate are in the unique model (facts are in every model) and
    nothing else gives one, so they are read from the text here, without asking
    clingo for its atoms one by one (about 10 microseconds each).  ``whole``: every
    predicate is such, every atom of the model is of a fact line.

    ``args`` holds the argument text of each fact line of a predicate of ``_CORE``,
    for the views built when loading; ``release`` drops them.  Other predicates'
    lines are found again in the text when asked for (``_SIG_LINES``).  ``given``
    holds the atoms of each predicate of ``sole`` as plain values with their
    lines (``FactRows``), read once when loading.
    """

    def __init__(
        self,
        text: str,
        sole: frozenset[Signature],
        whole: bool,
        args: dict[Signature, list[str]],
        given: Mapping[Signature, FactRows] | None = None,
        mixed: Mapping[Signature, tuple[Sequence[str], Sequence[int]]] | None = None,
    ) -> None:
        self.text = text
        self.sole = sole
        self.whole = whole
        self.args = args
        #: The rows of each predicate of ``sole`` (kept: explanations read them).
        self.given: Mapping[Signature, FactRows] = given or {}
        #: The argument texts and lines of the fact lines of each other predicate
        #: (kept: ``_SourceIndex`` reads them instead of scanning the text again).
        self.mixed: Mapping[Signature, tuple[Sequence[str], Sequence[int]]] = mixed or {}

    def release(self) -> None:
        self.args = {}

    def _lines(self, sig: Signature) -> Iterable[str]:
        if sig in self.args:
            return self.args[sig]
        pattern = _SIG_LINES.get(sig)
        if pattern is None:
            return ()
        return (found.group(1) for found in pattern.finditer(self.text))

    def rows(self, sig: Signature) -> dict[tuple[int, ...], None]:
        """The atoms of ``sig`` the fact lines give, as tuples of their arguments,
        in the order of the file (the keys of the dictionary)."""
        out: dict[tuple[int, ...], None] = {}
        for args in self._lines(sig):
            if ".." in args:
                out.update(dict.fromkeys(product(*(_values(a) for a in args.split(",")))))
            else:
                out[tuple(map(int, args.split(",")))] = None
        return out

    def ints(self, sig: Signature) -> set[int]:
        """The arguments of the fact lines of a predicate of arity 1."""
        out: set[int] = set()
        for args in self._lines(sig):
            if ".." in args:
                out.update(_values(args))
            else:
                out.add(int(args))
        return out

    def least(self, sig: Signature, index: int) -> int | None:
        """The least argument ``index`` of the atoms of ``sig`` the fact lines give."""
        best: int | None = None
        for args in self._lines(sig):
            parts = args.split(",")
            if ".." in args:
                ranges = [_values(a) for a in parts]
                if not all(ranges):  # an empty interval: the line gives no atom
                    continue
                value = ranges[index][0]
            else:
                value = int(parts[index])
            if best is None or value < best:
                best = value
        return best

    def waypoints(self) -> dict[tuple[int, int], set[int]]:
        """The ``edge_range`` waypoints of each corridor the fact lines give."""
        out: dict[tuple[int, int], set[int]] = {}
        for args in self._lines(("edge_range", 3)):
            if ".." in args:
                us, vs, ps = (_values(a) for a in args.split(","))
                for u in us:
                    for v in vs:
                        out.setdefault((u, v), set()).update(ps)
            else:
                u, v, p = map(int, args.split(","))
                out.setdefault((u, v), set()).add(p)
        return out

    def symbols(self, sig: Signature, in_order: bool = False) -> tuple[Symbol, ...]:
        """The atoms of ``sig`` the fact lines give, as symbols, sorted as clingo
        sorts them (by their integer arguments, in order); ``in_order``: in the
        order of the file instead."""
        numbers: dict[int, Symbol] = {}

        def number(x: int) -> Symbol:
            found = numbers.get(x)
            if found is None:
                found = numbers[x] = clingo.Number(x)
            return found

        name = sig[0]
        rows = self.rows(sig)
        return tuple(
            clingo.Function(name, [number(x) for x in row])
            for row in (rows if in_order else sorted(rows))
        )


def _values(arg: str) -> range:
    """The integers an argument of a fact line stands for (``3``, ``1..20``)."""
    if ".." in arg:
        low, high = arg.split("..")
        return range(int(low), int(high) + 1)
    value = int(arg)
    return range(value, value + 1)


@dataclass
class _Parsed:
    text: str
    fast: bool  # fact lines were read by the regular expression, not by clingo
    stmts: list[_Stmt]  # what clingo's parser read
    interval_atoms: dict[Signature, int]  # atoms that intervals on fact lines add
    largest_fact: tuple[int, int]  # (atoms, line) of the fact line with most atoms
    lines: _FactLines
    _counts: dict[Signature, int] = field(default_factory=dict)

    def fact_atoms(self, sig: Signature) -> int:
        """An upper bound of the atoms of ``sig`` that fact lines give."""
        if not self.fast:
            return 0
        if sig not in self._counts:
            starts = re.compile(rf"^[ \t]*{re.escape(sig[0])}\(", re.MULTILINE)
            lines = len(starts.findall(self.text))
            self._counts[sig] = lines + self.interval_atoms.get(sig, 0)
        return self._counts[sig]

    def all_fact_atoms(self) -> int:
        """An upper bound of the atoms all fact lines give."""
        if not self.fast:
            return 0
        return self.text.count("\n") + 1 + sum(self.interval_atoms.values())


#: The (children, attributes) names of each type of clingo AST node.
_KEYS: dict[Any, tuple[list[str], list[str]]] = {}


class _Node:
    """A statement's clingo AST node read once into Python: its type, its
    attributes (locations left out) and its children, the same names as the
    node's. clingo's Python AST reads every attribute through a C call (several
    microseconds each), and a rule is looked at several times (its predicates,
    variables, patterns); this way each attribute is read from clingo once."""

    __slots__ = ("_source", "ast_type", "child_keys", "_attrs")

    def __init__(self, node: Any) -> None:
        self._source = node
        kind = self.ast_type = node.ast_type
        keys = _KEYS.get(kind)
        if keys is None:  # the same for every node of a type
            names = node.keys()  # noqa: SIM118 (a clingo AST node is not iterable)
            keys = _KEYS[kind] = (node.child_keys, [k for k in names if k != "location"])
        self.child_keys: list[str] = keys[0]
        attrs: dict[str, Any] = {}
        for key in keys[1]:
            value = getattr(node, key)
            if isinstance(value, cast.AST):
                value = _Node(value)
            elif isinstance(value, cast.ASTSequence):
                value = [_Node(item) for item in value]
            attrs[key] = value
        self._attrs = attrs

    def __getattr__(self, key: str) -> Any:
        try:
            return self._attrs[key]
        except KeyError:
            raise AttributeError(key) from None

    def __str__(self) -> str:
        return str(self._source)

    @staticmethod
    def read(node: Any) -> _Node:
        """``_Node(node)``, its attributes read through clingo's C API directly
        (``clingo.ast``'s functions, called as its ``AST.__getattr__`` calls them,
        without the three calls and buffers a read costs there): a third of the
        time. Where the binding is not as expected, ``_Node(node)``."""
        global _C_AST
        if _C_AST:
            try:
                return _CReader().node(node)
            except (AttributeError, TypeError, ImportError, KeyError, RuntimeError):
                _C_AST = False
        return _Node(node)


#: The node a C pointer got from clingo points to (clingo's ``AST`` owns it).
_wrap: Callable[[Any], Any] = cast.AST

#: Whether ``_Node.read`` reads through clingo's C API (until its binding is not as expected).
_C_AST = True


class _CReader:
    """``_Node.read``'s reading of a node and its children, with the result
    buffers made once."""

    #: Of each type of node: (name, attribute id, attribute type) of its attributes.
    kinds: dict[int, tuple[Any, list[tuple[str, int, int]], list[str]]] = {}

    def __init__(self) -> None:
        from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

        self.ffi, self.lib = _ffi, _lib
        self.number = _ffi.new("int*")
        self.kind = _ffi.new("clingo_ast_type_t*")
        self.string = _ffi.new("char**")
        self.symbol = _ffi.new("clingo_symbol_t*")
        self.child = _ffi.new("clingo_ast_t**")
        self.size = _ffi.new("size_t*")
        self.type = _ffi.new("clingo_ast_attribute_type_t*")

    def _kind(self, node: Any) -> tuple[Any, list[tuple[str, int, int]], list[str]]:
        lib = self.lib
        if not lib.clingo_ast_get_type(node._rep, self.kind):
            raise RuntimeError("clingo_ast_get_type")
        found = self.kinds.get(self.kind[0])
        if found is None:
            names = node.keys()  # noqa: SIM118 (a clingo AST node is not iterable)
            attrs = []
            for name in names:
                if name == "location":
                    continue
                attr = cast._attribute_names[name]
                if not lib.clingo_ast_attribute_type(node._rep, attr, self.type):
                    raise RuntimeError("clingo_ast_attribute_type")
                attrs.append((name, attr, self.type[0]))
            found = self.kinds[self.kind[0]] = (node.ast_type, attrs, node.child_keys)
        return found

    def node(self, node: Any) -> _Node:
        lib, ffi, rep, wrap = self.lib, self.ffi, node._rep, _wrap
        kind, attrs, child_keys = self._kind(node)
        values: dict[str, Any] = {}
        for name, attr, type_ in attrs:
            if type_ == lib.clingo_ast_attribute_type_number:
                ok = lib.clingo_ast_attribute_get_number(rep, attr, self.number)
                value: Any = self.number[0]
            elif type_ == lib.clingo_ast_attribute_type_string:
                ok = lib.clingo_ast_attribute_get_string(rep, attr, self.string)
                value = ffi.string(self.string[0]).decode()
            elif type_ == lib.clingo_ast_attribute_type_symbol:
                ok = lib.clingo_ast_attribute_get_symbol(rep, attr, self.symbol)
                value = Symbol(self.symbol[0])  # type: ignore[no-untyped-call]
            elif type_ == lib.clingo_ast_attribute_type_ast:
                ok = lib.clingo_ast_attribute_get_ast(rep, attr, self.child)
                value = self.node(wrap(self.child[0])) if ok else None
            elif type_ == lib.clingo_ast_attribute_type_optional_ast:
                ok = lib.clingo_ast_attribute_get_optional_ast(rep, attr, self.child)
                child = self.child[0]  # (only when ``ok``: else what an earlier read left)
                value = None if not ok or child == ffi.NULL else self.node(wrap(child))
            elif type_ == lib.clingo_ast_attribute_type_ast_array:
                ok = lib.clingo_ast_attribute_size_ast_array(rep, attr, self.size)
                value = []
                for i in range(self.size[0] if ok else 0):
                    if not lib.clingo_ast_attribute_get_ast_at(rep, attr, i, self.child):
                        raise RuntimeError("clingo_ast_attribute_get_ast_at")
                    value.append(self.node(wrap(self.child[0])))
            else:  # a string array (no rule has one): as clingo reads it
                ok, value = True, getattr(node, name)
            if not ok:
                raise RuntimeError(f"reading {name}")
            values[name] = value
        out = object.__new__(_Node)
        out._source = node
        out.ast_type = kind
        out.child_keys = child_keys
        out._attrs = values
        return out


def _children(node: _Node) -> Iterator[_Node]:
    for key in node.child_keys:
        value = getattr(node, key)
        if value is None:
            continue
        if isinstance(value, _Node):
            yield value
        else:
            yield from value


def _walk(node: Any) -> Iterator[Any]:
    stack = [node]
    while stack:
        current = stack.pop()
        yield current
        stack.extend(_children(current))


def _atom_sigs(symbol: Any) -> Iterator[tuple[str, int, Any]]:
    """(name, arity, Function node) of a SymbolicAtom's term; name "-p" if negated."""
    kind = symbol.ast_type
    if kind == cast.ASTType.Pool:
        for alternative in symbol.arguments:
            yield from _atom_sigs(alternative)
    elif kind == cast.ASTType.UnaryOperation:
        for name, arity, fun in _atom_sigs(symbol.argument):
            yield "-" + name, arity, fun
    elif kind == cast.ASTType.Function:
        yield symbol.name, len(symbol.arguments), symbol
    elif kind == cast.ASTType.SymbolicTerm and symbol.symbol.type == SymbolType.Function:
        yield symbol.symbol.name, len(symbol.symbol.arguments), None
    else:
        yield "?", 0, None


def _variables(node: Any) -> set[str]:
    return {n.name for n in _walk(node) if n.ast_type == cast.ASTType.Variable and n.name != "_"}


def _binding_vars(node: Any) -> set[str]:
    """Variables a positive body atom binds: reached through function arguments only."""
    found: set[str] = set()
    stack = [node]
    while stack:
        current = stack.pop()
        kind = current.ast_type
        if kind == cast.ASTType.Variable:
            found.add(current.name)
        elif kind == cast.ASTType.Function and not current.external:
            stack.extend(current.arguments)
    return found


def _expansion(node: Any) -> int | None:
    """How many atoms a head term stands for (intervals, pools); None if unknown."""
    total = 1
    for sub in _walk(node):
        if sub.ast_type == cast.ASTType.Interval:
            low, high = _term(sub.left), _term(sub.right)
            if not (isinstance(low, _Const) and isinstance(high, _Const)):
                return None
            if low.value.type != SymbolType.Number or high.value.type != SymbolType.Number:
                return None
            total *= max(0, high.value.number - low.value.number + 1)
        elif sub.ast_type == cast.ASTType.Pool:
            total *= len(sub.arguments)
    return total


# clingo 5.8 reports comments as statements (5.7 does not: a fact line inside a
# block comment is then taken for a fact by the index, never by clingo).
_COMMENT = getattr(cast.ASTType, "Comment", None)

_DIRECTIVES = {
    cast.ASTType.Script: "#script",
    cast.ASTType.External: "#external",
    cast.ASTType.ShowSignature: "#show",
    cast.ASTType.ShowTerm: "#show",
    cast.ASTType.Minimize: "an optimization statement",
    cast.ASTType.Edge: "#edge",
    cast.ASTType.Heuristic: "#heuristic",
    cast.ASTType.ProjectAtom: "#project",
    cast.ASTType.ProjectSignature: "#project",
    cast.ASTType.Defined: "#defined",
    cast.ASTType.TheoryDefinition: "#theory",
}


@cache
def _encoding_parameters() -> frozenset[str]:
    """The parameters of the encodings' program parts (``r`` of ``#program order(r).``)."""
    found: set[str] = set()
    for path in sorted(data_dir("encodings").glob("*.lp")):
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"^#program\s+\w+\s*\(([^)]*)\)\s*\.", text, re.M):
            found.update(p.strip() for p in m.group(1).split(",") if p.strip())
    return frozenset(found)


def _const_problem(name: str) -> str:
    """Why ``#const name=...`` is refused: a scenario is data, it may not change
    a constant of the encodings (a part parameter above all: ``#const r=99.``
    would make every order the 99th, and the authority rules look elsewhere)."""
    if name in _encoding_parameters():
        why = f"{name} is a parameter of the encodings' program parts"
    else:
        why = "a scenario is data and may not set the encodings' constants"
    return f"#const {name} is not allowed ({why}): {_ONLY}"


class _Reader:
    """The callback of ``clingo.ast.parse_string``: statements and problems."""

    def __init__(self) -> None:
        self.stmts: list[_Stmt] = []
        self.problems: list[tuple[int, str]] = []
        self.spans: list[tuple[int, int]] = []  # multi-line statements (and comments)

    def __call__(self, node: Any) -> None:
        begin, end = node.location.begin.line, node.location.end.line
        if end > begin:
            self.spans.append((begin, end))
        kind = node.ast_type
        if kind == _COMMENT:
            return
        if kind == cast.ASTType.Program:
            if node.name != "base" or len(node.parameters) > 0:
                self.problems.append((begin, f"#program {node.name} is not allowed: {_ONLY}"))
            return
        if kind == cast.ASTType.Definition:  # #const: it would rewrite the encodings
            self.problems.append((begin, _const_problem(str(node.name))))
            return
        if kind != cast.ASTType.Rule:
            what = _DIRECTIVES.get(kind, str(kind).rsplit(".", 1)[-1])
            self.problems.append((begin, f"{what} is not allowed: {_ONLY}"))
            return
        self._rule(node, begin, end)

    def _rule(self, node: Any, begin: int, end: int) -> None:
        node = _Node.read(node)
        for sub in _walk(node):
            kind = sub.ast_type
            if kind == cast.ASTType.TheoryAtom:
                self.problems.append((begin, f"theory atoms (&...) are not allowed: {_ONLY}"))
                return
            if kind == cast.ASTType.Function and sub.external:
                self.problems.append(
                    (begin, f"@{sub.name}(...) needs a #script, which is not allowed: {_ONLY}")
                )
                return
            if kind == cast.ASTType.SymbolicAtom:
                for name, arity, _ in _atom_sigs(sub.symbol):
                    if (name, arity) not in VOCABULARY:
                        shown = name if name != "?" else str(sub.symbol)
                        self.problems.append(
                            (
                                begin,
                                f"unknown predicate {shown}/{arity} "
                                f"(the vocabulary is {_VOCABULARY_TEXT})",
                            )
                        )
                        return
        self.stmts.append(_analyse_rule(node, begin, end))


def _analyse_rule(node: Any, begin: int, end: int) -> _Stmt:
    head = node.head
    heads: list[_AtomPat] = []
    for sub in _walk(head):
        if sub.ast_type == cast.ASTType.SymbolicAtom:
            for name, _arity, fun in _atom_sigs(sub.symbol):
                args = tuple(_term(a) for a in fun.arguments) if fun is not None else ()
                heads.append(_AtomPat(name, args))
    plain_head = head.ast_type == cast.ASTType.Literal and head.sign == cast.Sign.NoSign
    constraint = plain_head and head.atom.ast_type == cast.ASTType.BooleanConstant
    normal = plain_head and (constraint or head.atom.ast_type == cast.ASTType.SymbolicAtom)

    body: list[_Lit] = []
    body_sigs: set[Signature] = set()
    pos_body: list[tuple[Signature, frozenset[str]]] = []
    bound: set[str] = set()
    simple_body = True
    for lit in node.body:
        for sub in _walk(lit):
            if sub.ast_type == cast.ASTType.SymbolicAtom:
                body_sigs.update((n, a) for n, a, _ in _atom_sigs(sub.symbol))
        if lit.ast_type != cast.ASTType.Literal:
            simple_body = False  # conditional literal
            continue
        atom = lit.atom
        positive = lit.sign != cast.Sign.Negation  # the literal holds when the atom does
        binds = lit.sign == cast.Sign.NoSign
        if any(s.ast_type in (cast.ASTType.Interval, cast.ASTType.Pool) for s in _walk(atom)):
            simple_body = False
        if atom.ast_type == cast.ASTType.SymbolicAtom:
            sigs = list(_atom_sigs(atom.symbol))
            if len(sigs) != 1 or sigs[0][2] is None or sigs[0][0].startswith("-"):
                simple_body = False
                continue
            name, arity, fun = sigs[0]
            pattern = _AtomPat(name, tuple(_term(a) for a in fun.arguments))
            body.append(_Lit(positive, atom=pattern))
            if binds:
                bound |= _binding_vars(fun)
                names = _variables(fun)
                if any(v.ast_type == cast.ASTType.Variable and v.name == "_" for v in _walk(fun)):
                    names.add(f"_{len(pos_body)}")  # anonymous: new at this atom
                pos_body.append(((name, arity), frozenset(names)))
        elif atom.ast_type == cast.ASTType.Comparison:
            if len(atom.guards) == 1:
                guard = atom.guards[0]
                compare = (guard.comparison, _term(atom.term), _term(guard.term))
                body.append(_Lit(positive, compare=compare))
        elif atom.ast_type != cast.ASTType.BooleanConstant:
            simple_body = False  # aggregate
    factor = _expansion(head) if normal and not constraint else 1
    bounded = normal and simple_body and factor is not None and _variables(node) <= bound
    ground_key: str | None = None
    fact = len(node.body) == 0 and normal and not constraint and len(heads) == 1
    if fact and all(_closed(a) for a in heads[0].args):
        ground_key = str(head.atom.symbol)
    return _Stmt(
        line=begin,
        end_line=end,
        heads=tuple(heads),
        body=tuple(body),
        body_sigs=frozenset(body_sigs),
        normal=normal,
        bounded=bounded,
        head_factor=factor if factor is not None else 1,
        pos_body=tuple(pos_body),
        ground_key=ground_key,
    )


def _closed(term: _Term) -> bool:
    if isinstance(term, _Const):
        return True
    if isinstance(term, _Fun):
        return all(_closed(a) for a in term.args)
    return False


# ------------------------------------------------------------------ parsing


def _messages() -> tuple[list[str], Callable[[clingo.MessageCode, str], None]]:
    messages: list[str] = []

    def logger(_code: clingo.MessageCode, message: str) -> None:
        messages.append(message)

    return messages, logger


def _clingo_problem(messages: Sequence[str], fallback: str, text: str = "") -> tuple[int, str]:
    """The line and text (on one line) of clingo's first error message."""
    for message in messages:
        lines = [line.strip() for line in message.strip().splitlines()]
        found = _MESSAGE.match(lines[0]) if lines else None
        if found is None:
            continue
        line = int(found.group(1))
        if _INCLUDE_RENAMED in message:
            return line, f"#include is not allowed: {_ONLY}"
        said = _CLINGO_PLACE.sub("", " ".join([found.group(3), *lines[1:]]))
        said = said.replace("[#inc_base];", "").replace("[#inc_base]", "")
        if "unexpected EOF" in said and text:  # blame the last statement, not the end
            line = len(text.rstrip().split("\n"))
        return line, said
    return 0, fallback


def _parse(text: str, file: str) -> _Parsed:
    """Statements of the scenario; raise on anything but facts and rules in the vocabulary."""
    # One pass over the fact lines: blank them, keep the arguments of those the
    # views need, count the atoms their intervals add.
    pieces: list[str] = []
    # The arguments of every fact line of each predicate, and its line: for the
    # views, and for the predicates' atoms as plain values (``Scenario.fact_rows``).
    args_of: dict[Signature, list[str]] = {sig: [] for sig in VOCABULARY}
    lines_of: dict[Signature, list[int]] = {sig: [] for sig in VOCABULARY}
    extra: dict[Signature, int] = {}
    largest = (0, -1)  # (atoms, offset) of the fact line with most atoms
    position = 0
    line_no, counted = 1, 0  # the line of offset ``counted``
    arities = _ARITY
    for found in _ANY_FACT_LINE.finditer(text):
        name, args = found.groups()
        arity = arities.get(name)
        if arity is None or args.count(",") + 1 != arity:
            continue  # not a fact of the vocabulary: clingo's parser reads it
        start, end = found.span()
        pieces.append(text[position:start])
        position = end
        sig = (name, arity)
        args_of[sig].append(args)
        line_no += text.count("\n", counted, start)
        counted = start
        lines_of[sig].append(line_no)
        if ".." in args or text.find("..", start, end) >= 0:
            size = 1
            for low, high in _INTERVAL.findall(args):
                size *= max(0, int(high) - int(low) + 1)
            extra[sig] = extra.get(sig, 0) + size - 1
            largest = max(largest, (size, start))
    pieces.append(text[position:])
    rest = "".join(pieces)
    reader: _Reader | None = None
    if len(rest) < len(text):
        reader, _ = _read(rest)
        if reader is not None and _spans_blanked(reader.spans, text, rest):
            reader = None
    fast = reader is not None
    if reader is None:
        reader, messages = _read(text)
        if reader is None:
            line_no, message = _clingo_problem(messages, "syntax error", text)
            raise ScenarioError(message, file, line_no)
        extra, largest = {}, (0, -1)
    if reader.problems:
        problems = sorted(reader.problems)
        line_no, message = problems[0]
        raise ScenarioError(message + _more(len(problems) - 1), file, line_no)
    line = text.count("\n", 0, largest[1]) + 1 if largest[1] >= 0 else 0
    return _Parsed(
        text,
        fast,
        reader.stmts,
        extra,
        (largest[0], line),
        _fact_lines(text, fast, reader.stmts, args_of, lines_of),
    )


def _fact_lines(
    text: str,
    fast: bool,
    stmts: Sequence[_Stmt],
    args: dict[Signature, list[str]],
    lines: Mapping[Signature, list[int]],
) -> _FactLines:
    """Which predicates only fact lines give (see ``_FactLines``), and their rows."""
    if not fast or (_COMMENT is None and "%*" in text):
        # Not read by the regular expression; or clingo 5.7, whose parser does not
        # report comments, so that a fact line inside a block comment would count.
        return _FactLines(text, frozenset(), False, {})
    # By name: names are unique in the vocabulary (and a head read as a constant
    # term has no argument patterns to count).
    headed = {head.name.lstrip("-") for stmt in stmts for head in stmt.heads}
    sole = frozenset(sig for sig in VOCABULARY if sig[0] not in headed)
    rows = {sig: _fact_rows(sig[0], args[sig], lines[sig]) for sig in sole}
    # The fact lines of the predicates rules give too, for ``_SourceIndex``.
    mixed = {sig: (args[sig], lines[sig]) for sig in VOCABULARY if sig not in sole}
    return _FactLines(text, sole, not stmts, {sig: args[sig] for sig in _CORE}, rows, mixed)


def _fact_rows(name: str, args: Sequence[str], lines: Sequence[int]) -> FactRows:
    """The rows of fact lines, from their argument texts (in the order of the file).

    The lines without an interval (most) are read as one JSON text, several
    times faster than splitting each; their arguments are integers as JSON
    writes them (``_INT``: no leading zero), with blanks around.
    """
    if not any(".." in a for a in args):
        read: list[list[int]] = json.loads("[[" + "],[".join(args) + "]]") if args else []
        return FactRows(name, tuple(map(tuple, read)), tuple(lines), len(args))
    plain = [i for i, a in enumerate(args) if ".." not in a]
    read = json.loads("[[" + "],[".join([args[i] for i in plain]) + "]]") if plain else []
    rows: list[tuple[int | range, ...]] = list(map(tuple, read))
    wide = [i for i, a in enumerate(args) if ".." in a]
    for i in wide:
        row: list[int | range] = []
        for arg in args[i].split(","):
            if ".." in arg:
                low, high = arg.split("..")
                row.append(range(int(low), int(high) + 1))
            else:
                row.append(int(arg))
        rows.append(tuple(row))
    order = plain + wide
    return FactRows(name, tuple(rows), tuple([lines[i] for i in order]), len(plain))


def _read(text: str) -> tuple[_Reader | None, list[str]]:
    """Parse ``text`` with clingo (``#include`` renamed); None on a syntax error."""
    reader = _Reader()
    messages, logger = _messages()
    try:
        cast.parse_string(text.replace(_INCLUDE, _INCLUDE_RENAMED), reader, logger=logger)
    except RuntimeError:
        return None, messages
    return reader, messages


def _spans_blanked(spans: Sequence[tuple[int, int]], text: str, rest: str) -> bool:
    """Does a statement (or comment) of ``rest`` run across a blanked fact line?"""
    if not spans:
        return False
    original, blanked = text.split("\n"), rest.split("\n")
    return any(
        blanked[index] == "" and original[index].strip() != ""
        for begin, end in spans
        for index in range(begin, end - 1)  # the lines strictly between, 0-based
    )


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


def _more(count: int) -> str:
    if count <= 0:
        return ""
    return f" ... and {count} more problem{'s' if count > 1 else ''}"


# --------------------------------------------------------------- grounding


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


# ------------------------------------------------------------------- sources


class _SourceIndex:
    """Which statement gives an atom; built per predicate on first use.

    Fact lines (read by a regular expression when loading) of a predicate rules
    give too are kept when loading (``_FactLines.mixed``); those of another are
    found again by a scan of the text for the one predicate asked about.  The
    other statements are the rules and facts clingo's parser read.  A fact line with an interval
    (``plan(1..40, 1, 3, 4).``) is indexed by its other arguments, so that finding
    the line of an atom does not try every such line of its predicate.
    """

    def __init__(self, file: str, text: str, parsed: _Parsed) -> None:
        self._file = file
        self._text = text
        self._parsed = parsed
        self._lines: list[str] = []
        #: ``location``'s answers: an explanation of each agent cites the same lines.
        self._located: dict[tuple[int, int | None], Location] = {}
        #: ``lookup_value``: the rule heads as plain patterns (None: not all can be).
        self._plain_heads: dict[
            Signature, list[tuple[int, _Stmt | None, tuple[_Plain, ...]]] | None
        ] = {}
        self._facts: dict[Signature, dict[str, int]] = {}
        self._rules: dict[Signature, list[tuple[int, _AtomPat, _Stmt | None]]] = {}
        # Fact lines with intervals: by which arguments are intervals, then by the
        # other arguments: (line, ((position, low, high), ...)) in the file's order.
        self._ranges: dict[Signature, dict[tuple[bool, ...], dict[tuple[int, ...], _Ranges]]] = {}
        self._built: set[Signature] = set()  # predicates whose fact lines are indexed
        self._ready = False  # the parsed statements are indexed

    def _build_statements(self) -> None:
        for stmt in self._parsed.stmts:
            if stmt.ground_key is not None:
                sig = stmt.heads[0].sig
                facts = self._facts.setdefault(sig, {})
                if facts.get(stmt.ground_key, stmt.line) >= stmt.line:
                    facts[stmt.ground_key] = stmt.line
                continue
            for head in stmt.heads:
                self._rules.setdefault(head.sig, []).append((stmt.line, head, stmt))
        self._ready = True

    def _build_facts(self, sig: Signature) -> None:
        facts = self._facts.setdefault(sig, {})
        rules = self._rules.setdefault(sig, [])
        prefix = sig[0] + "("
        for line_no, args in self._fact_lines(sig):
            if ".." in args:
                terms = [_fact_arg(a) for a in args.split(",")]
                shape = tuple(isinstance(t, _Interval) for t in terms)
                others = tuple(t.value.number for t in terms if isinstance(t, _Const))
                bounds = tuple(
                    (i, t.low, t.high) for i, t in enumerate(terms) if isinstance(t, _Interval)
                )
                ranges = self._ranges.setdefault(sig, {}).setdefault(shape, {})
                ranges.setdefault(others, []).append((line_no, bounds))
            else:
                key = prefix + args.replace(" ", "").replace("\t", "") + ")"
                if facts.get(key, line_no) >= line_no:
                    facts[key] = line_no
        rules.sort(key=lambda entry: entry[0])
        self._built.add(sig)

    def _fact_lines(self, sig: Signature) -> Iterator[tuple[int, str]]:
        """The line and argument text of each fact line of ``sig``, in order: as
        read when loading for a predicate rules give too (``_FactLines.mixed``),
        else found again in the text."""
        pattern = _SIG_LINES.get(sig)
        if not self._parsed.fast or pattern is None:
            return
        known = self._parsed.lines.mixed.get(sig)
        if known is not None:
            args, lines = known
            yield from zip(lines, args)
            return
        text = self._text
        line_no, position = 1, 0
        for found in pattern.finditer(text):
            start = found.start()
            line_no += text.count("\n", position, start)
            position = start
            yield line_no, found.group(1)

    def lookup(self, atom: Symbol, holds: Callable[[Symbol], bool]) -> Location | None:
        """The location of the statement that gives ``atom`` (None if there is none);
        ``holds`` tells whether an atom is in the model (``_Members``)."""
        if atom.type != SymbolType.Function:
            return None
        if not self._ready:
            self._build_statements()
        args = atom.arguments
        sig = (atom.name, len(args))
        if sig not in self._built:
            self._build_facts(sig)
        line = self._facts[sig].get(str(atom))
        if line is not None:
            return self.location(line)
        first = self._first_range(sig, args)  # the first interval fact line giving it
        # The rules whose head gives it, before that line: the first whose body
        # holds, else the first of them.  When there is one rule and no such
        # line, it is that rule whatever its body (not checked: slow).
        matching: list[tuple[int, _Stmt | None, _Binding]] = []
        for line_no, head, stmt in self._rules[sig]:
            if first is not None and line_no > first:
                break
            binding: _Binding = {}
            if all(_match(t, a, binding) for t, a in zip(head.args, args, strict=True)):
                matching.append((line_no, stmt, binding))
        if len(matching) == 1 and first is None:
            return self._at(*matching[0][:2])
        for line_no, stmt, binding in matching:
            if stmt is None or _body_holds(stmt, binding, holds):
                return self._at(line_no, stmt)
        if first is not None:
            return self.location(first)
        return self._at(*matching[0][:2]) if matching else None

    def lookup_value(self, atom: Atom, holds: Callable[[Symbol], bool]) -> Location | None:
        """``lookup`` of an atom given as a plain value, without making its
        symbol when one rule alone can give it (most atoms a rule gives)."""
        if not self._ready:
            self._build_statements()
        sig = (atom[0], len(atom) - 1)
        if sig not in self._built:
            self._build_facts(sig)
        line = self._facts[sig].get(written(atom))
        if line is not None:
            return self.location(line)
        if sig not in self._plain_heads:
            heads: list[tuple[int, _Stmt | None, tuple[_Plain, ...]]] | None = []
            for line_no, head, stmt in self._rules[sig]:
                patterns = [_plain_pattern(t) for t in head.args]
                plain = [p for p in patterns if p is not None]
                if heads is not None and len(plain) == len(patterns):
                    heads.append((line_no, stmt, tuple(plain)))
                else:
                    heads = None
            self._plain_heads[sig] = heads
        heads = self._plain_heads[sig]
        if heads is None or self._ranges.get(sig):
            return self.lookup(to_symbol(atom), holds)
        args = atom[1:]
        found: tuple[int, _Stmt | None] | None = None
        for line_no, stmt, plain_args in heads:
            if _plain_matches(plain_args, args):
                if found is not None:  # two rules may give it: their bodies tell
                    return self.lookup(to_symbol(atom), holds)
                found = (line_no, stmt)
        return self._at(*found) if found is not None else None

    def _first_range(self, sig: Signature, args: Sequence[Symbol]) -> int | None:
        """The first line of a fact line with an interval that gives the atom."""
        shapes = self._ranges.get(sig)
        if not shapes:
            return None
        if any(a.type != SymbolType.Number for a in args):
            return None  # such lines give integer arguments only
        numbers = [a.number for a in args]
        best: int | None = None
        for shape, table in shapes.items():
            others = tuple(numbers[i] for i, interval in enumerate(shape) if not interval)
            for line_no, bounds in table.get(others, ()):
                if all(low <= numbers[i] <= high for i, low, high in bounds):
                    if best is None or line_no < best:
                        best = line_no
                    break
        return best

    def location(self, line: int, end_line: int | None = None) -> Location:
        """Line ``line`` (to ``end_line``) as one line of text; a fact without comment."""
        found = self._located.get((line, end_line))
        if found is not None:
            return found
        if not self._lines:
            self._lines = self._text.split("\n")
        last = end_line if end_line is not None else line
        parts = [part.strip() for part in self._lines[line - 1 : last]]
        text = " ".join(part for part in parts if part)
        if end_line is None and "%" in text:
            text = text.split("%", 1)[0].strip()
        found = self._located[(line, end_line)] = Location(self._file, line, text)
        return found

    def _at(self, line: int, stmt: _Stmt | None) -> Location:
        return self.location(line, stmt.end_line if stmt is not None else None)


def _fact_arg(text: str) -> _Term:
    found = _INTERVAL.search(text)
    if found:
        return _Interval(int(found.group(1)), int(found.group(2)))
    return _Const(clingo.Number(int(text.strip())))


#: A head argument for ``lookup_value``: ("c", value), ("v", name), ("i", low,
#: high), ("f", name, patterns), ("_",); ``None`` for one it cannot check.
_Plain = tuple[Any, ...]


def _plain_pattern(term: _Term) -> _Plain | None:
    if isinstance(term, _Any):
        return ("_",)
    if isinstance(term, _Const):
        return ("c", native(term.value))
    if isinstance(term, _Var):
        return ("v", term.name)
    if isinstance(term, _Interval):
        return ("i", term.low, term.high)
    if isinstance(term, _Fun):
        args = tuple(map(_plain_pattern, term.args))
        return None if any(a is None for a in args) else ("f", term.name, args)
    return None  # pools and arithmetic: the symbol's way


def _plain_matches(patterns: tuple[_Plain, ...], values: Sequence[Value]) -> bool:
    """Whether plain values match a head's arguments (``_plain_match`` each)."""
    binding: dict[str, Value] = {}
    for pattern, value in zip(patterns, values, strict=True):
        if not _plain_match(pattern, value, binding):
            return False
    return True


def _plain_match(pattern: _Plain, value: Value, binding: dict[str, Value]) -> bool:
    """``_match`` of a plain value (the pattern from ``_plain_pattern``)."""
    kind = pattern[0]
    if kind == "c":
        return bool(pattern[1] == value)
    if kind == "v":
        bound = binding.get(pattern[1])
        if bound is None:
            binding[pattern[1]] = value
            return True
        return bool(bound == value)
    if kind == "i":
        return type(value) is int and pattern[1] <= value <= pattern[2]
    if kind == "f":
        args = pattern[2]
        return (
            isinstance(value, tuple)
            and value[0] == pattern[1]
            and len(value) == len(args) + 1
            and all(_plain_match(p, v, binding) for p, v in zip(args, value[1:]))
        )
    return True


def _body_holds(stmt: _Stmt, binding: _Binding, holds: Callable[[Symbol], bool]) -> bool:
    """False when a body literal is known to fail under ``binding``."""
    for lit in stmt.body:
        if lit.compare is not None:
            op, left, right = lit.compare
            a, b = _eval(left, binding), _eval(right, binding)
            if a is not None and b is not None and _COMPARE[op](a, b) != lit.positive:
                return False
        elif lit.atom is not None:
            values = [_eval(t, binding) for t in lit.atom.args]
            if all(v is not None for v in values):
                ground = clingo.Function(lit.atom.name, [v for v in values if v is not None])
                if holds(ground) != lit.positive:
                    return False
    return True


# ------------------------------------------------------------------ loading

_CORE: tuple[Signature, ...] = (
    ("vp", 1),
    ("agent", 1),
    ("uatm", 1),
    ("edge", 2),
    ("edge_range", 3),
    ("loc", 5),
    ("step", 1),
)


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


# ------------------------------------------------------------------ messages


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
