"""The given atoms of an input predicate, as a ``Table`` the evaluator looks up.

A ``Table`` holds rows of arguments, where a row may hold a ``range`` for every
value of an interval (a scenario's ``plan(1..5, 1, 3, 4).`` is one row),
indexed on first use by the argument a look-up binds that tells rows apart best
(``_Index``).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Iterable, Sequence
from itertools import product
from operator import itemgetter
from typing import Any

from assistant.core.values import ANY, Atom

#: A row of a ``Table``: the arguments of an atom, a ``range`` standing for each
#: of its values (an interval of a fact line).
Row = tuple[Any, ...]

#: Rows sampled to tell how well an argument tells rows apart.
_SAMPLE = 64
#: Ranges longer than this are not kept in order for a look-up: they are tried
#: one by one (few rows have them: ``agent(1..10000).``).
_LONG = 256


class _Index:
    """The rows of a ``Table`` by their value of one argument.

    ``single`` and ``several``: a value -> the row with it, or the rows with it;
    ``first``/``last``: a value -> the first and last of its rows, when the rows
    of each value come one after another (an order's proposals, agent by agent),
    in place of ``several``; ``starts``/``spans``: the rows with a short range
    there, by where the range starts (``reach``: the longest), so that those
    containing a value are found by bisection; ``long``: the rows with a long
    range there.
    """

    __slots__ = ("single", "several", "first", "last", "starts", "spans", "reach", "long")

    def __init__(self, rows: Sequence[Row], plain: int, pos: int) -> None:
        # Column by column with built-ins (``map``, ``zip``, ``sorted``): a
        # scenario's table has tens of thousands of rows.
        get = itemgetter(pos)
        column = list(map(get, rows))
        self.single: dict[Any, int] = {}
        self.several: dict[Any, list[int]] = {}
        self.first: dict[Any, int] = {}
        self.last: dict[Any, int] = {}
        self.starts: list[int] = []
        self.spans: list[int] = []
        self.reach = 0
        self.long: list[int] = []
        kinds = set(map(type, column[plain:]))
        if range not in kinds:  # a value in every row
            self._values(column, range(len(column)))
            return
        self._values(column[:plain], range(plain), runs=False)
        if kinds == {range}:
            wide = column[plain:]
            lengths = list(map(len, wide))
            if max(lengths) <= _LONG:
                starts = [x.start for x in wide]
                order = sorted(range(len(wide)), key=starts.__getitem__)
                self.starts = [starts[k] for k in order]
                self.spans = [plain + k for k in order]
                self.reach = max(lengths)
                return
        spans: list[tuple[int, int]] = []
        for i in range(plain, len(column)):
            x = column[i]
            if type(x) is not range:
                self._add(x, i)
            elif len(x) > _LONG:
                self.long.append(i)
            else:
                spans.append((x.start, i))
                self.reach = max(self.reach, len(x))
        spans.sort()
        self.starts = [start for start, _ in spans]
        self.spans = [i for _, i in spans]

    def _values(self, column: Sequence[Any], indices: range, runs: bool = True) -> None:
        """Index rows ``indices``, whose values at the argument are ``column``
        (``runs``: as runs where they are; not when rows are added after)."""
        single = dict(zip(column, indices))
        if len(single) == len(column):  # each value on one row
            self.single = single
            return
        # Each value's rows in one run: its first and last row, found with
        # built-ins (a value's rows fill the rows from its first to its last,
        # for every value, exactly when those spans add up to the rows).
        if runs:
            first = dict(zip(reversed(column), reversed(indices)))
            if sum(single.values()) - sum(first.values()) + len(single) == len(column):
                self.first, self.last = first, single
                return
        several = self.several
        for i, x in zip(indices, column):
            found = several.get(x)
            if found is None:
                several[x] = [i]
            else:
                found.append(i)

    def _add(self, value: Any, i: int) -> None:
        """Row ``i`` has ``value`` at the argument."""
        single, several = self.single, self.several
        if value in single:
            several[value] = [single.pop(value), i]
        elif value in several:
            several[value].append(i)
        else:
            single[value] = i

    def rows(self, value: Any, rows: Sequence[Row], pos: int) -> list[int]:
        """The indices of the rows that may have ``value`` at the argument."""
        one = self.single.get(value)
        if one is not None:
            found = [one]
        elif self.first:
            start = self.first.get(value)
            found = [] if start is None else list(range(start, self.last[value] + 1))
        else:
            found = list(self.several.get(value, ()))
        if type(value) is int:
            if self.starts:
                low = bisect_left(self.starts, value - self.reach + 1)
                high = bisect_right(self.starts, value, low)
                found += [i for i in self.spans[low:high] if value in rows[i][pos]]
            found += [i for i in self.long if value in rows[i][pos]]
        return found


class Table:
    """The given atoms of one input predicate, indexed for look-ups.

    ``rows`` are argument tuples; an argument may be a ``range``, for an atom per
    value (an empty range gives none); the first ``plain`` rows have no range
    (all of them when ``plain`` is None).  ``lines``, when given, is the line
    of each row (``line_of``).  A look-up binds some arguments (the others are
    ``ANY``); the rows it may concern are found in an index on one bound
    argument (``_Index``), built the first time a look-up uses it: the argument
    that, in a sample of rows, tells rows apart best.
    """

    __slots__ = ("name", "rows", "plain", "lines", "_index", "_share", "_all", "_rows", "_has")

    def __init__(
        self,
        name: str,
        rows: Sequence[Row],
        lines: Sequence[int] | None = None,
        plain: int | None = None,
    ) -> None:
        self.name = name
        self.rows = rows
        self.plain = len(rows) if plain is None else plain
        self.lines = lines
        self._index: dict[int, _Index] = {}
        self._share: dict[int, float] = {}
        self._all: set[Atom] | None = None
        self._rows: set[Row] | None = None  # ``has``: the rows (when none has a range)
        self._has = 0  # ``has``: look-ups before ``_rows`` was made

    @classmethod
    def of_atoms(cls, name: str, atoms: Iterable[Atom]) -> Table:
        """A table of atoms (``(name, *args)`` tuples, no ranges)."""
        return cls(name, [a[1:] for a in dict.fromkeys(atoms)])

    def __len__(self) -> int:
        return len(self.rows)

    def atoms(self) -> set[Atom]:
        """Every atom of the table (built once)."""
        if self._all is None:
            self._all = self._expand(range(len(self.rows)), None)
        return self._all

    def match(self, pattern: Atom) -> set[Atom]:
        """The atoms that match ``pattern`` (``ANY`` matches anything)."""
        args = pattern[1:]
        bound = [i for i, v in enumerate(args) if v != ANY]
        if not bound:
            return self.atoms()
        return self._expand(self._candidates(args, bound), args)

    def line_of(self, atom: Atom) -> int | None:
        """The line of the first row without a range that gives ``atom``, else of
        the first row with one (``None`` without ``lines`` or such a row)."""
        if self.lines is None:
            return None
        args = atom[1:]
        exact: int | None = None
        ranged: int | None = None
        for i in self._candidates(args, list(range(len(args)))):
            row = self.rows[i]
            if not _row_fits(row, args):
                continue
            line = self.lines[i]
            if i >= self.plain and any(type(x) is range for x in row):
                ranged = line if ranged is None else min(ranged, line)
            else:
                exact = line if exact is None else min(exact, line)
        return exact if exact is not None else ranged

    def _candidates(self, args: Sequence[Any], bound: list[int]) -> Sequence[int]:
        """Indices of the rows that may match ``args`` on the bound arguments."""
        rows = self.rows
        if not rows or len(args) != len(rows[0]):
            return ()
        if len(rows) <= 8:
            return range(len(rows))
        pos = bound[0] if len(bound) == 1 else min(bound, key=self._share_of)
        index = self._index.get(pos)
        if index is None:
            index = self._index[pos] = _Index(rows, self.plain, pos)
        return index.rows(args[pos], rows, pos)

    def has(self, atom: Atom) -> bool:
        """Whether the table gives ``atom`` (no ``ANY``): a look-up in the set of
        the rows (made once) when no row has a range, else ``match``; the first
        ``HAS_BY_INDEX`` look-ups of a table with an index go through it (making
        the set of many rows costs a millisecond)."""
        if self.plain < len(self.rows):
            return bool(self.match(atom))
        rows = self._rows
        if rows is None:
            self._has += 1
            if self._has <= HAS_BY_INDEX and self._index:
                return bool(self.match(atom))
            rows = self._rows = set(self.rows)
        return atom[1:] in rows

    def prepare(self) -> None:
        """Build now the index that every look-up binding the argument which tells
        rows apart best will use (``_candidates``), instead of at the first one."""
        rows = self.rows
        if len(rows) > 8:
            pos = min(range(len(rows[0])), key=self._share_of)
            if pos not in self._index:
                self._index[pos] = _Index(rows, self.plain, pos)

    def _share_of(self, pos: int) -> float:
        """About which share of the rows a look-up on argument ``pos`` meets, from a
        sample of rows: those with the value looked up (one in as many as there
        are distinct values), and every row with a range there."""
        share = self._share.get(pos)
        if share is None:
            rows = self.rows
            column = [row[pos] for row in rows[:: max(1, len(rows) // _SAMPLE)]]
            values = [x for x in column if type(x) is not range]
            share = (len(values) / max(1, len(set(values))) + len(column) - len(values)) / len(
                column
            )
            self._share[pos] = share
        return share

    def _expand(self, indices: Iterable[int], args: Sequence[Any] | None) -> set[Atom]:
        """The atoms of the rows at ``indices`` that match ``args`` (None: all)."""
        name, rows, plain = self.name, self.rows, self.plain
        out: set[Atom] = set()
        for i in indices:
            row = rows[i]
            if args is not None and not _row_fits(row, args):
                continue
            if i < plain or not any(type(x) is range for x in row):
                out.add((name, *row))
                continue
            choices = [
                (x if args is None or args[k] == ANY else (args[k],)) if type(x) is range else (x,)
                for k, x in enumerate(row)
            ]
            out.update((name, *values) for values in product(*choices))
        return out


def _row_fits(row: Row, args: Sequence[Any]) -> bool:
    """Whether a row gives an atom with the bound ``args`` (``ANY`` matches anything)."""
    for x, v in zip(row, args):
        if v == ANY:
            continue
        if type(x) is range:
            if type(v) is not int or v not in x:
                return False
        elif x != v:
            return False
    return True


#: ``Table.has`` looks up this many atoms in an index the table has before it
#: makes the set of its rows.
HAS_BY_INDEX = 32
