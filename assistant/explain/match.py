"""Top-down evaluation of the encodings over the given facts, for explanations.

The encodings are stratified, so the answer set clingo computes is also what a
top-down evaluation with tabling derives from the same facts.  Explanations use
that: given an atom, ``instances`` finds the ground instances of a rule whose
head is that atom and whose body holds; given an atom that does not hold,
``failures`` finds, for each way the rule could have derived it, the first body
condition that fails.  Only the atoms an explanation touches are ever derived,
and everything is plain Python values (no clingo symbols on the hot path), so
an explanation costs microseconds per step whatever the size of the scenario.
The tests check, on generated scenarios, that every step agrees with clingo.

The given atoms of an input predicate are a ``Table``: rows of arguments,
where a row may hold a ``range`` for every value of an interval (a scenario's
``plan(1..5, 1, 3, 4).`` is one row), indexed on first use by the argument a
look-up binds that tells rows apart best.  A call without unbound arguments of
a derived predicate is answered by the oracle (the solver's answer set) when
there is one, so that nothing is derived again over the history of a session;
and a derived predicate called again and again with unbound arguments (every
reroute of a large order explained) is read from the answer set once, as a
``Table``, when the evaluator is given a way to read it (``derived``).

A rule is evaluated for a shape of call (which head arguments are unbound) by
a ``_Plan``: through ``solve`` at first, compiled to Python once it is used
often (``_Compiler``), with the same literals in the same order
(``tests/test_match.py`` checks that both find the same, in the same order).

Values: an ``int``; a ``str`` for a string; a tuple ``(name, *args)`` for a
function term or an atom (a constant ``c`` is ``("c",)``, a tuple ``(a, b)``
is ``("", a, b)``).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache, lru_cache
from itertools import product
from operator import itemgetter
from types import CodeType
from typing import Any

from assistant.core.values import ANY, Atom, Value, native, text, to_symbol
from assistant.world.rules import Body, Cmp, Const, Fn, Lit, Program, Rule, Term, Var

Binding = dict[str, Value]

__all__ = ["ANY", "Atom", "Value", "native", "text", "to_symbol", "Evaluator", "Table"]


# ------------------------------------------------------------ values


def _rank(value: Value) -> tuple[int, Any]:
    """Clingo's order of values: numbers, then functions, then strings."""
    if isinstance(value, int):
        return (1, value)
    if isinstance(value, str):
        return (3, value)
    return (2, (len(value), value[0], tuple(_rank(v) for v in value[1:])))


def compare(op: str, x: Value, y: Value) -> bool:
    if op == "=":
        return x == y
    if op == "!=":
        return x != y
    a, b = _rank(x), _rank(y)
    if op == "<":
        return a < b
    if op == "<=":
        return a <= b
    if op == ">":
        return a > b
    return a >= b


def const(term: Const) -> Value:
    return term.value


def evaluate(term: Term, b: Mapping[str, Value]) -> Value | None:
    """The value of ``term`` under ``b``; ``None`` while a variable is unbound."""
    if isinstance(term, Var):
        return b.get(term.name)
    if isinstance(term, Const):
        return const(term)
    if isinstance(term, Fn):
        args = []
        for a in term.args:
            v = evaluate(a, b)
            if v is None:
                return None
            args.append(v)
        return (term.name, *args)
    left, right = evaluate(term.left, b), evaluate(term.right, b)
    if not isinstance(left, int) or not isinstance(right, int):
        return None
    return _arithmetic(term.op, left, right)


def _arithmetic(op: str, left: int, right: int) -> int | None:
    """``left op right`` as clingo computes it (``None``: a division by zero)."""
    if op == "+":
        return left + right
    if op == "-":
        return left - right
    if op == "*":
        return left * right
    if right == 0:
        return None
    quotient = abs(left) // abs(right) * (1 if (left >= 0) == (right >= 0) else -1)
    return quotient if op == "/" else left - right * quotient


@cache
def variables(term: Term | Body) -> frozenset[str]:
    """The names of the variables in a term or literal (terms are immutable: cached)."""
    if isinstance(term, Var):
        return frozenset({term.name})
    if isinstance(term, Const):
        return frozenset()
    if isinstance(term, Fn):
        return frozenset().union(*(variables(a) for a in term.args))
    if isinstance(term, (Lit, Cmp)):
        return term.names
    return variables(term.left) | variables(term.right)


def unify(term: Term, value: Value, b: Binding) -> bool:
    """Extend ``b`` so that ``term`` equals ``value``; ``False`` if it cannot."""
    if isinstance(term, Var):
        bound = b.get(term.name)
        if bound is None:
            b[term.name] = value
            return True
        return bound == value
    if isinstance(term, Const):
        return const(term) == value
    if isinstance(term, Fn):
        if (
            not isinstance(value, tuple)
            or len(value) != len(term.args) + 1
            or value[0] != term.name
        ):
            return False
        return all(unify(t, v, b) for t, v in zip(term.args, value[1:]))
    known = evaluate(term, b)
    if known is not None:
        return known == value
    # Solve ``X + c = v``, ``X - c = v``, ``c + X = v``, ``c - X = v`` for one unbound X.
    if not isinstance(value, int) or term.op not in "+-":
        return False
    left, right = evaluate(term.left, b), evaluate(term.right, b)
    if left is None and isinstance(right, int):
        return unify(term.left, value - right if term.op == "+" else value + right, b)
    if right is None and isinstance(left, int):
        return unify(term.right, value - left if term.op == "+" else left - value, b)
    return False


def unify_head(head: Fn, atom: Atom, b: Binding) -> bool:
    """``unify`` for a rule's head, where an argument ``ANY`` binds nothing."""
    if len(atom) != len(head.args) + 1 or atom[0] != head.name:
        return False
    return all(v == ANY or unify(t, v, b) for t, v in zip(head.args, atom[1:]))


# ------------------------------------------------------------ given facts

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


# ------------------------------------------------------------ evaluation


class Evaluator:
    """Derives the atoms of a stratified program top-down from its facts, with
    tabling: each call pattern is answered once (recursive calls are iterated
    to a fixpoint)."""

    def __init__(
        self,
        program: Program,
        facts: Callable[[str, int], Iterable[Atom] | Table],
        oracle: Callable[[Atom], bool] | None = None,
        derived: Callable[[str, int], Iterable[Atom]] | None = None,
        read_after: int = 1,
        few: Callable[[str, int], Iterable[Atom] | None] | None = None,
    ) -> None:
        """``facts(name, arity)`` gives the given atoms of an input predicate (or a
        ``Table`` of them); it is asked once per predicate, when an explanation
        first needs it. ``oracle``, when given, says whether a ground atom holds
        (the solver's answer set): a call without unbound arguments is then
        answered by it. ``derived(name, arity)``, when given, gives every atom of
        a derived predicate in that answer set: once a predicate has been called
        with unbound arguments ``read_after`` times, or asked about a ground atom
        ``GROUND_READS`` times as often (``ground_holds``), it is read (a
        ``Table``) and answers every later call, instead of its rules
        (``answers``) and of the oracle.  ``few(name, arity)``, when given, gives
        them when there are only a few (else ``None``): a predicate is then read
        when first asked about (deriving even none of its atoms top-down can take
        many calls: a recursive rule tried again and again)."""
        self.program = program
        self._oracle = oracle
        self._source = facts
        self._tables: dict[tuple[str, int], Table] = {}
        self._derived = derived
        self._read_after = read_after
        self._few = few
        #: The derived predicates read from the answer set, and how often each
        #: of the others has been called with unbound arguments.
        self._answered: dict[tuple[str, int], Table] = {}
        self._asked: dict[tuple[str, int], int] = {}
        self._ground_asked: dict[tuple[str, int], int] = {}
        self._few_asked: set[tuple[str, int]] = set()
        self._given: dict[Atom, set[Atom]] = {}
        self._known: dict[Atom, bool] = {}
        #: The rules for a predicate and shape of call (``plan``).
        self._runs: dict[tuple[str, tuple[bool, ...]], list[_Plan]] = {}
        self._done: dict[Atom, set[Atom]] = {}
        self._partial: dict[Atom, set[Atom]] = {}
        self._stack: list[Atom] = []
        self._depth: dict[Atom, int] = {}
        self._incomplete: set[Atom] = set()
        self._reentered: set[Atom] = set()
        self._compiles = 1 << 30  # unbounded unless told (``allow_compiles``)

    def is_input(self, name: str, arity: int) -> bool:
        return self.program.is_input(name, arity)

    @contextmanager
    def reads_deferred(self, factor: int) -> Iterator[None]:
        """Read derived predicates ``factor`` times later than told, for a while
        (a few searches: reading a predicate of 10,000 agents costs as much as
        dozens of searches)."""
        was = self._read_after
        self._read_after = was * factor
        try:
            yield
        finally:
            self._read_after = was

    def allow_compiles(self, count: int) -> None:
        """Let the next calls compile ``count`` more plans (``_Plan``): the rest
        are evaluated through ``solve`` until allowed again."""
        self._compiles = count

    def may_compile(self) -> bool:
        """Whether a plan may be compiled now (and one fewer may, if so)."""
        if self._compiles <= 0:
            return False
        self._compiles -= 1
        return True

    def trim(self, kept: int) -> None:
        """Forget the answers found so far when there are more than ``kept``
        (between top-level calls only: not while a call is being answered)."""
        if self._stack:
            return
        if len(self._given) + len(self._known) + len(self._done) > kept:
            self._given.clear()
            self._known.clear()
            self._done.clear()

    def table(self, name: str, arity: int) -> Table:
        """The given atoms of an input predicate, as a ``Table`` (read once)."""
        key = (name, arity)
        found = self._tables.get(key)
        if found is None:
            given = self._source(name, arity)
            found = given if isinstance(given, Table) else Table.of_atoms(name, given)
            self._tables[key] = found
        return found

    def facts(self, name: str, arity: int) -> set[Atom]:
        """The given atoms of an input predicate."""
        return self.table(name, arity).atoms()

    def holds(self, atom: Atom) -> bool:
        """Whether ``atom`` (possibly with ``ANY`` arguments) holds."""
        return bool(self.answers(atom))

    def ground_holds(self, atom: Atom) -> bool:
        """Whether a derived atom without ``ANY`` arguments holds: the oracle's
        answer (asked once per atom), else ``holds``."""
        if self._oracle is None:
            return bool(self.answers(atom))
        known = self._known.get(atom)
        if known is None:
            sig = (atom[0], len(atom) - 1)
            read = self._answered.get(sig)
            if read is None and sig not in self._ground_asked:
                read = self._read_few(sig)
            if read is None and self._derived is not None:
                asked = self._ground_asked[sig] = self._ground_asked.get(sig, 0) + 1
                if asked >= self._read_after * GROUND_READS:
                    read = self._answered[sig] = Table.of_atoms(sig[0], self._derived(*sig))
            known = self._oracle(atom) if read is None else read.has(atom)
            self._known[atom] = known
        return known

    def answers(self, pattern: Atom) -> set[Atom]:
        """Every atom that holds and matches ``pattern`` (``ANY`` matches anything).

        A call that meets itself again gets the answers found so far, and every
        call in between is marked incomplete (recomputed when asked again); the
        first call repeats its rules until no answer is added."""
        name, arity = pattern[0], len(pattern) - 1
        if self.program.is_input(name, arity):
            return self._lookup(pattern)
        if self._oracle is not None and ANY not in pattern[1:]:
            return {pattern} if self.ground_holds(pattern) else set()
        done = self._done.get(pattern)
        if done is not None:
            return done
        if self._derived is not None:
            read = self._read(name, arity)
            if read is not None:
                found = self._done[pattern] = read.match(pattern)
                return found
        depth = self._depth.get(pattern)
        if depth is not None:
            self._incomplete.update(self._stack[depth + 1 :])
            self._reentered.add(pattern)
            return self._partial[pattern]
        self._depth[pattern] = len(self._stack)
        self._stack.append(pattern)
        found = self._partial[pattern] = set()
        shape = tuple([a == ANY for a in pattern[1:]])
        runs = self._runs.get((name, shape))
        if runs is None:
            rules = self.program.rules_for(name, arity)
            runs = self._runs[(name, shape)] = [plan(self.program, r, shape) for r in rules]
        while True:
            before = len(found)
            for each in runs:  # as ``solve`` over each rule's body
                each.run(pattern, self, found, None)
            if len(found) == before or pattern not in self._reentered:
                break
            self._reentered.discard(pattern)
        self._stack.pop()
        del self._depth[pattern]
        del self._partial[pattern]
        self._reentered.discard(pattern)
        if pattern in self._incomplete:
            self._incomplete.discard(pattern)
        else:
            self._done[pattern] = found
        return found

    def _read(self, name: str, arity: int) -> Table | None:
        """The atoms of a derived predicate in the answer set, once it has been
        called ``read_after`` times with unbound arguments (``None`` before)."""
        sig = (name, arity)
        read = self._answered.get(sig)
        if read is None and sig not in self._asked:
            read = self._read_few(sig)
        if read is None and self._derived is not None:
            asked = self._asked[sig] = self._asked.get(sig, 0) + 1
            if asked >= self._read_after:
                read = self._answered[sig] = Table.of_atoms(name, self._derived(name, arity))
        return read

    def _read_few(self, sig: tuple[str, int]) -> Table | None:
        """The atoms of a derived predicate that has only a few (``few``), read
        when first asked about (once: ``None`` after)."""
        if self._few is None or sig in self._few_asked:
            return None
        self._few_asked.add(sig)
        found = self._few(*sig)
        if found is None:
            return None
        read = self._answered[sig] = Table.of_atoms(sig[0], found)
        return read

    def _lookup(self, pattern: Atom) -> set[Atom]:
        """The given atoms that match ``pattern`` (each pattern looked up once)."""
        found = self._given.get(pattern)
        if found is None:
            table = self.table(pattern[0], len(pattern) - 1)
            if ANY in pattern:
                found = table.match(pattern)
            else:
                found = {pattern} if table.has(pattern) else set()
            self._given[pattern] = found
        return found


def _fits(pattern: Atom, atom: Atom) -> bool:
    return len(pattern) == len(atom) and all(p in (ANY, a) for p, a in zip(pattern, atom))


def call_pattern(atom: Fn, b: Mapping[str, Value]) -> Atom:
    """The call pattern of a body atom under ``b``: unbound arguments are ``ANY``."""
    args: list[Value] = []
    for a in atom.args:
        v = evaluate(a, b)
        args.append(ANY if v is None else v)
    return (atom.name, *args)


def _ready(lit: Body, b: Mapping[str, Value]) -> int:
    """How eager we are to take ``lit`` next (higher first; -1: not yet)."""
    if isinstance(lit, Cmp):
        unbound = lit.names - b.keys()
        if not unbound:
            return 100
        if lit.op == "=" and (
            (isinstance(lit.left, Var) and not variables(lit.right) - b.keys())
            or (isinstance(lit.right, Var) and not variables(lit.left) - b.keys())
        ):
            return 90
        return -1
    free = lit.names - b.keys()
    if lit.negated:
        # Negated atoms last: the positive ones bind the domain first, which
        # also keeps a recursion through negation (version(R) -> assigned(R)
        # -> ... -> version(R-1)) from descending below the first order.
        return 1 if not {v for v in free if not v.startswith("_")} else -1
    return 50 - len(free)


def solve(body: list[Body], b: Binding, ev: Evaluator) -> Iterator[Binding]:
    """Every extension of ``b`` under which all of ``body`` holds."""
    if not body:
        yield b
        return
    i = max(range(len(body)), key=lambda k: _ready(body[k], b))
    lit = body[i]
    if _ready(lit, b) < 0:
        return
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                yield from solve(rest, b, ev)
            return
        nb = dict(b)
        if (left is None and right is not None and unify(lit.left, right, nb)) or (
            right is None and left is not None and unify(lit.right, left, nb)
        ):
            yield from solve(rest, nb, ev)
        return
    call = call_pattern(lit.atom, b)
    if lit.negated:
        if not ev.holds(call):
            yield from solve(rest, b, ev)
        return
    for atom in list(ev.answers(call)):
        nb = dict(b)
        if unify(lit.atom, atom, nb):
            yield from solve(rest, nb, ev)


# ------------------------------------------------------------ compiled rules

#: ``run(pattern, evaluator, found, emit)`` of a compiled rule: see ``_Plan``.
Run = Callable[[Atom, "Evaluator", "set[Atom] | None", "Callable[[Binding], bool] | None"], bool]
#: A ground instance's premises: the atoms of its positive body literals and of
#: its negated ones whose variables are all bound, each in the order written.
Premises = tuple[tuple[Atom, ...], tuple[Atom, ...]]
#: ``each(pattern, evaluator, out, limit)`` of a rule: see ``_Plan``.
Each = Callable[[Atom, "Evaluator", "list[Premises]", int], bool]


class _Plan:
    """A rule made ready for one shape of call (which arguments of the head are
    ``ANY``).

    ``run(pattern, ev, found, emit)`` enumerates the ground instances of the
    rule's body with the head unified with ``pattern``; for each, it adds the
    head to ``found`` (when ``found`` is a set, and the head matches
    ``pattern``) or calls ``emit`` with the binding (which returns ``True`` to
    stop; ``run`` then returns ``True``).

    The first runs go through ``solve``.  A plan run ``_HOT`` times is compiled,
    when the evaluator allows it (``Evaluator.may_compile``: a few plans per
    explanation, so that no one explanation pays for compiling them all)
    (``_Compiler``): Python code that takes the body literals in the order
    ``solve`` takes them (by ``_ready``, which depends only on which variables
    are bound, which the shape fixes), each variable a local, and makes the
    same calls of the evaluator in the same order; ``source`` is that code.
    Compiling a rule costs about as much as a few runs through ``solve``; a
    compiled run is several times faster (no choice of literals, no copies of
    bindings, no generators).

    ``each(pattern, ev, out, limit)`` is what ``instances`` needs: for each
    ground instance (the head unified with ``pattern``, which it must equal), the
    instance's premises appended to ``out``, until there are ``limit``
    (``each`` then returns ``True``); compiled the same way once used often
    (``each_source``), building the premises from its locals.
    """

    __slots__ = (
        "program",
        "rule",
        "shape",
        "run",
        "source",
        "uses",
        "each",
        "each_source",
        "each_uses",
    )

    def __init__(self, program: Program, rule: Rule, shape: tuple[bool, ...]) -> None:
        self.program = program
        self.rule = rule
        self.shape = shape
        self.run: Run = self._solve
        self.source: str | None = None
        self.uses = 0
        self.each: Each = self._each
        self.each_source: str | None = None
        self.each_uses = 0

    def _each(self, pattern: Atom, ev: Evaluator, out: list[Premises], limit: int) -> bool:
        self.each_uses += 1
        if self.each_uses >= _HOT and ev.may_compile():
            compiler = _Compiler(self.program, self.rule, self.shape, premises=True)
            self.each, self.each_source = compiler.compile()  # type: ignore[assignment]
            return self.each(pattern, ev, out, limit)
        rule = self.rule

        def emit(full: Binding) -> bool:
            if evaluate(rule.head, full) != pattern:
                return False
            out.append(premises(rule, full))
            return len(out) >= limit

        return self._interpret(pattern, ev, None, emit)

    def _solve(
        self,
        pattern: Atom,
        ev: Evaluator,
        found: set[Atom] | None,
        emit: Callable[[Binding], bool] | None,
    ) -> bool:
        self.uses += 1
        if self.uses >= _HOT and ev.may_compile():
            self.run, self.source = _Compiler(self.program, self.rule, self.shape).compile()
            return self.run(pattern, ev, found, emit)
        return self._interpret(pattern, ev, found, emit)

    def _interpret(
        self,
        pattern: Atom,
        ev: Evaluator,
        found: set[Atom] | None,
        emit: Callable[[Binding], bool] | None,
    ) -> bool:
        """``run`` through ``solve``."""
        rule = self.rule
        b: Binding = {}
        if not unify_head(rule.head, pattern, b):
            return False
        for full in solve(list(rule.body), b, ev):
            if found is not None:
                head = evaluate(rule.head, full)
                if isinstance(head, tuple) and _fits(pattern, head):
                    found.add(head)
            elif emit is not None and emit(dict(full)):
                return True
        return False


#: A derived predicate is read from the answer set once it has been asked about
#: this many times as often with ground atoms as with unbound arguments
#: (``Evaluator.ground_holds``): a ground look-up of the oracle costs a few calls
#: into clingo, reading an atom about as much, a look-up in the table read far less.
GROUND_READS = 4

#: ``Table.has`` looks up this many atoms in an index the table has before it
#: makes the set of its rows.
HAS_BY_INDEX = 32

#: Runs of a plan after which it is compiled.
_HOT = 2

#: Plans by (program, rule, shape) identity (the objects are kept in the plan,
#: so that an id is not reused while it is cached).
_PLANS: dict[tuple[int, int, tuple[bool, ...]], _Plan] = {}


def plan(program: Program, rule: Rule, shape: tuple[bool, ...]) -> _Plan:
    """``rule`` of ``program`` for calls whose ``ANY`` arguments are those
    ``shape`` marks (one plan per process)."""
    key = (id(program), id(rule), shape)
    found = _PLANS.get(key)
    if found is None or found.rule is not rule or found.program is not program:
        found = _PLANS[key] = _Plan(program, rule, shape)
    return found


def _fn(name: str, *args: Value | None) -> Value | None:
    """A function term, ``None`` when an argument is."""
    return None if any(a is None for a in args) else (name, *args)


def _op(op: str, left: Value | None, right: Value | None) -> int | None:
    """Arithmetic as ``evaluate`` does it (``None`` unless both are integers)."""
    if not isinstance(left, int) or not isinstance(right, int):
        return None
    return _arithmetic(op, left, right)


def _any(value: Value | None) -> Value:
    return ANY if value is None else value


@lru_cache(maxsize=4096)
def _code(source: str, name: str) -> CodeType:
    """A plan's source compiled, once a process: every explainer of the same
    encodings makes the same plans (their constants are passed apart, ``_k``)."""
    return compile(source, name, "exec")


class _Compiler:
    """Writes the code of a ``_Plan``."""

    def __init__(
        self, program: Program, rule: Rule, shape: tuple[bool, ...], premises: bool = False
    ) -> None:
        self.program = program
        self.rule = rule
        self.shape = shape
        #: Whether the code is ``_Plan.each`` (else ``_Plan.run``).
        self.premises = premises
        self.lines: list[str] = []
        self.depth = 1
        self.loops = 0  # loops open around the code being written
        self.consts: list[Any] = []
        self.local: dict[str, str] = {}  # variable -> its Python local
        self.order: list[str] = []  # variables in the order they are bound
        self.temp = 0

    # -------------------------------------------------------- writing

    def put(self, line: str) -> None:
        self.lines.append("    " * self.depth + line)

    def open(self, line: str) -> None:
        self.put(line)
        self.depth += 1

    def fresh(self, prefix: str) -> str:
        self.temp += 1
        return f"{prefix}{self.temp}"

    def const(self, value: Any) -> str:
        if type(value) is int:
            return repr(value)
        self.consts.append(value)
        return f"_k[{len(self.consts) - 1}]"

    def fail(self) -> str:
        """What a failed check does: the next candidate, or no instance at all."""
        return "continue" if self.loops else "return False"

    def bind(self, name: str) -> str:
        local = self.local[name] = f"v{len(self.local)}"
        self.order.append(name)
        return local

    # -------------------------------------------------------- terms

    def expr(self, term: Term) -> tuple[str, bool]:
        """Code for the value of a term whose variables are bound; and whether it
        may be ``None`` (arithmetic on something else than integers)."""
        if isinstance(term, Var):
            return self.local[term.name], False
        if isinstance(term, Const):
            return self.const(term.value), False
        if isinstance(term, Fn):
            parts = [self.expr(a) for a in term.args]
            codes = ", ".join(code for code, _ in parts)
            if any(maybe for _, maybe in parts):
                return f"_fn({term.name!r}, {codes})", True
            return f"({term.name!r}, {codes},)" if parts else f"({term.name!r},)", False
        left, _ = self.expr(term.left)
        right, _ = self.expr(term.right)
        return f"_op({term.op!r}, {left}, {right})", True

    def is_bound(self, term: Term | Body) -> bool:
        return variables(term) <= self.local.keys()

    def match(self, term: Term, value: str) -> None:
        """Unify ``term`` with the value in ``value`` (code), as ``unify`` does:
        bind its unbound variables, or fail."""
        if isinstance(term, Var) and term.name not in self.local:
            self.put(f"{self.bind(term.name)} = {value}")
        elif self.is_bound(term):
            code, _ = self.expr(term)
            self.put(f"if {value} != {code}: {self.fail()}")
        else:
            # A function or arithmetic with unbound variables: ``unify`` itself,
            # over the variables bound so far.
            known = ", ".join(f"{n!r}: {self.local[n]}" for n in self.order)
            scratch = self.fresh("_d")
            self.put(f"{scratch} = {{{known}}}")
            self.put(f"if not unify({self.const(term)}, {value}, {scratch}): {self.fail()}")
            for name in sorted(variables(term) - self.local.keys()):
                self.put(f"{self.bind(name)} = {scratch}[{name!r}]")

    # -------------------------------------------------------- the rule

    def compile(self) -> tuple[Run, str]:
        """The code of the plan, compiled; and its source."""
        rule = self.rule
        for k, (term, open_) in enumerate(zip(rule.head.args, self.shape)):
            if not open_:
                self.match(term, f"p[{k + 1}]")
        body = list(rule.body)
        while body:
            bound: dict[str, Value] = dict.fromkeys(self.local, 0)  # only the names count
            i = max(range(len(body)), key=lambda k: _ready(body[k], bound))
            lit = body.pop(i)
            if _ready(lit, bound) < 0:
                self.put("pass")
                break  # as ``solve``: no instance from here
            if isinstance(lit, Cmp):
                self.comparison(lit)
            elif lit.negated:
                self.negative(lit)
            else:
                self.positive(lit)
        else:
            self.leaf()
        self.depth = 1
        self.put("return False")
        namespace: dict[str, Any] = {
            "ANY": ANY,
            "unify": unify,
            "compare": compare,
            "_fits": _fits,
            "_fn": _fn,
            "_op": _op,
            "_any": _any,
            "_k": self.consts,
        }
        namespace["_must"] = _must
        head = "def run(p, ev, out, limit):" if self.premises else "def run(p, ev, found, emit):"
        source = head + "\n" + "\n".join(self.lines) + "\n"
        exec(_code(source, f"<plan {rule.where}>"), namespace)
        run: Run = namespace["run"]
        return run, source

    def comparison(self, lit: Cmp) -> None:
        if self.is_bound(lit):
            left, left_none = self.expr(lit.left)
            right, right_none = self.expr(lit.right)
            a, b = self.fresh("_l"), self.fresh("_r")
            self.put(f"{a} = {left}")
            self.put(f"{b} = {right}")
            guard = " and ".join(
                f"{x} is not None" for x, maybe in ((a, left_none), (b, right_none)) if maybe
            )
            if lit.op in ("=", "!="):
                test = f"{a} {'==' if lit.op == '=' else '!='} {b}"
            else:
                python = {"<": "<", "<=": "<=", ">": ">", ">=": ">="}[lit.op]
                test = (
                    f"({a} {python} {b} if type({a}) is int and type({b}) is int "
                    f"else compare({lit.op!r}, {a}, {b}))"
                )
            self.open(f"if {guard + ' and ' if guard else ''}{test}:")
            return
        # ``X = term`` with ``term`` bound (``_ready`` 90): binds X.
        if isinstance(lit.left, Var) and lit.left.name not in self.local:
            var, other = lit.left, lit.right
        else:
            assert isinstance(lit.right, Var)
            var, other = lit.right, lit.left
        code, maybe = self.expr(other)
        local = self.bind(var.name)
        self.put(f"{local} = {code}")
        if maybe:
            self.open(f"if {local} is not None:")

    def call(self, atom: Fn, negated: bool) -> tuple[str, list[int], bool]:
        """Code for the call pattern of a body atom; the positions it leaves
        ``ANY`` (its arguments with unbound variables); and whether another may
        be ``ANY`` too.  For a positive literal an argument that may be ``None``
        fails the literal (``unify`` cannot match it); for a negated one it is
        ``ANY`` (as ``call_pattern`` makes it)."""
        args: list[str] = []
        open_: list[int] = []
        maybe_any = False
        for k, term in enumerate(atom.args):
            if not self.is_bound(term):
                args.append("ANY")
                open_.append(k)
                continue
            code, maybe = self.expr(term)
            if maybe and negated:
                code = f"_any({code})"
                maybe_any = True
            elif maybe:
                value = self.fresh("_t")
                self.put(f"{value} = {code}")
                self.open(f"if {value} is not None:")
                code = value
            args.append(code)
        pattern = f"({atom.name!r}, {', '.join(args)},)" if args else f"({atom.name!r},)"
        return pattern, open_, maybe_any

    def negative(self, lit: Lit) -> None:
        pattern, open_, maybe_any = self.call(lit.atom, True)
        if self.program.is_input(lit.atom.name, len(lit.atom.args)):
            self.open(f"if not ev._lookup({pattern}):")
        elif not open_ and not maybe_any:
            self.open(f"if not ev.ground_holds({pattern}):")
        else:
            self.open(f"if not ev.holds({pattern}):")

    def positive(self, lit: Lit) -> None:
        pattern, open_, _ = self.call(lit.atom, False)
        given = self.program.is_input(lit.atom.name, len(lit.atom.args))
        if not open_:
            self.open(f"if ev.{'_lookup' if given else 'ground_holds'}({pattern}):")
            return
        answer = self.fresh("_a")
        if given:
            self.open(f"for {answer} in ev._lookup({pattern}):")
        else:
            self.open(f"for {answer} in list(ev.answers({pattern})):")
        self.loops += 1
        for k in open_:
            self.match(lit.atom.args[k], f"{answer}[{k + 1}]")

    def leaf(self) -> None:
        if self.premises:
            self.leaf_premises()
            return
        head = self.rule.head
        binding = ", ".join(f"{n!r}: {self.local[n]}" for n in self.order)
        if not self.is_bound(head):  # no head to add (``evaluate`` gives None)
            self.open(f"if found is None and emit({{{binding}}}):")
            self.put("return True")
            return
        code, maybe = self.expr(head)
        simple = all(isinstance(t, (Var, Const)) for t in head.args)
        self.open("if found is not None:")
        if simple:
            self.put(f"found.add({code})")
        else:
            self.put(f"_h = {code}")
            self.put(f"if {'_h is not None and ' if maybe else ''}_fits(p, _h): found.add(_h)")
        self.depth -= 1
        self.open(f"elif emit({{{binding}}}):")
        self.put("return True")
        self.depth -= 1

    def leaf_premises(self) -> None:
        """The end of ``_Plan.each``: the instance's premises, as ``premises``
        makes them (the head checked against the pattern where unifying it did
        not already make them equal)."""
        head = self.rule.head
        if not all(isinstance(t, (Var, Const)) for t in head.args):
            code, _ = self.expr(head)
            self.open(f"if {code} == p:")
        pos: list[str] = []
        neg: list[str] = []
        for lit in self.rule.body:
            if not isinstance(lit, Lit):
                continue
            if lit.negated and not self.is_bound(lit.atom):
                continue
            code, maybe = self.expr(lit.atom)
            (neg if lit.negated else pos).append(f"_must({code})" if maybe else code)
        self.put(
            f"out.append((({''.join(c + ', ' for c in pos)}), ({''.join(c + ', ' for c in neg)})))"
        )
        self.put("if len(out) >= limit: return True")


def _must(value: Value | None) -> Atom:
    """A premise's atom (``ground``'s error when an argument has no value)."""
    if not isinstance(value, tuple):
        raise ValueError("unbound variable in a premise")
    return value


def premises(rule: Rule, full: Mapping[str, Value]) -> Premises:
    """The premises of the instance of ``rule`` under ``full``: the atoms of its
    positive body literals, and of its negated ones whose variables ``full``
    binds, each in the order written."""
    pos = tuple(
        ground(lit.atom, full) for lit in rule.body if isinstance(lit, Lit) and not lit.negated
    )
    neg = tuple(
        ground(lit.atom, full)
        for lit in rule.body
        if isinstance(lit, Lit) and lit.negated and not variables(lit) - full.keys()
    )
    return pos, neg


def ground(term: Fn, b: Mapping[str, Value]) -> Atom:
    value = evaluate(term, b)
    if not isinstance(value, tuple):
        raise ValueError(f"unbound variable in {term}")
    return value


class Instance:
    """A ground instance of a rule whose body holds: the atoms of its positive
    body literals and of its negated ones (those with every variable bound)."""

    __slots__ = ("rule", "positive", "negative")

    def __init__(self, rule: Rule, positive: tuple[Atom, ...], negative: tuple[Atom, ...]) -> None:
        self.rule = rule
        self.positive = positive
        self.negative = negative


def instances(rule: Rule, atom: Atom, ev: Evaluator, limit: int = 50) -> list[Instance]:
    """Ground instances of ``rule`` with head ``atom`` whose bodies hold, in a
    fixed order (by their premises), whatever the hashing of this process."""
    if len(atom) != len(rule.head.args) + 1 or atom[0] != rule.head.name:
        return []
    out: list[Premises] = []
    # As ``solve`` over the body, from the head unified with ``atom``.
    plan(ev.program, rule, tuple([a == ANY for a in atom[1:]])).each(atom, ev, out, limit)
    if len(out) > 1:
        out.sort(key=lambda i: [text(p) for p in i[0] + i[1]])
    return [Instance(rule, pos, neg) for pos, neg in out]


@dataclass(frozen=True)
class Failure:
    """Why one way of deriving an atom did not work: the rule, the bindings that
    held so far, and the first body condition that failed under them."""

    rule: Rule
    binding: Mapping[str, Value]
    held: tuple[Atom, ...]
    failed: Body


def failures(rule: Rule, atom: Atom, ev: Evaluator, limit: int = 8) -> list[Failure]:
    """For ``atom`` (which does not hold; it may hold ``ANY``), where each attempt
    of ``rule`` stops."""
    b: Binding = {}
    if not unify_head(rule.head, atom, b):
        return []
    found: list[Failure] = []
    _fail(list(rule.body), b, (), rule, ev, found, limit)
    found.sort(key=lambda f: [text(h) for h in f.held])
    return found


def _fail(
    body: list[Body],
    b: Binding,
    held: tuple[Atom, ...],
    rule: Rule,
    ev: Evaluator,
    out: list[Failure],
    limit: int,
) -> None:
    if len(out) >= limit or not body:
        return
    # Literals in the order written, except that one that cannot be evaluated
    # yet waits for one that binds its variables.
    i = next((k for k, candidate in enumerate(body) if _ready(candidate, b) >= 0), None)
    if i is None:
        out.append(Failure(rule, dict(b), held, body[0]))
        return
    lit = body[i]
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                _fail(rest, b, held, rule, ev, out, limit)
            else:
                out.append(Failure(rule, dict(b), held, lit))
            return
        nb = dict(b)
        ok = (left is None and right is not None and unify(lit.left, right, nb)) or (
            right is None and left is not None and unify(lit.right, left, nb)
        )
        if ok:
            _fail(rest, nb, held, rule, ev, out, limit)
        else:
            out.append(Failure(rule, dict(b), held, lit))
        return
    call = call_pattern(lit.atom, b)
    if lit.negated:
        if ev.holds(call):
            out.append(Failure(rule, dict(b), held, lit))
        else:
            _fail(rest, b, held, rule, ev, out, limit)
        return
    found = sorted(ev.answers(call), key=text)
    if not found:
        out.append(Failure(rule, dict(b), held, lit))
        return
    for atom in found:
        nb = dict(b)
        if unify(lit.atom, atom, nb):
            _fail(rest, nb, (*held, atom), rule, ev, out, limit)
        if len(out) >= limit:
            return
