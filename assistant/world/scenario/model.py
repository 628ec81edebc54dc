"""A checked scenario (``Scenario``): its program, its unique model, and views on it.

Asking clingo for the model's atoms costs about 10 microseconds an atom in
Python, more than grounding them, so the atoms of a predicate that only fact
lines give are read from those lines instead (``reading._FactLines``): the views
(vertiports, agents, corridors, waypoints, first step) and ``atoms_of``.  When
every statement is such a fact line, clingo's atoms are not read at all.
Explanations read the atoms of every predicate as plain values
(``Scenario.rows_of``): those of the predicates rules give are read once when
loading, from clingo's text of the whole model (``_model_rows``: one call).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import groupby
from operator import itemgetter
from pathlib import Path
from typing import Any

import clingo
from clingo import Symbol, SymbolType

from assistant.core.values import Atom, atom_of, native
from assistant.world.scenario.reading import _FactLines
from assistant.world.scenario.sources import _SourceIndex
from assistant.world.scenario.vocabulary import VOCABULARY, FactRows, Location, Row, Signature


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
