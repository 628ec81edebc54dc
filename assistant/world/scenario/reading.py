"""Reading a scenario's text: the fact lines by a regular expression, the rest by clingo.

Speed: a scenario of 300,000 facts must load in a few seconds, and clingo's
Python AST costs about 10 microseconds a statement.  So a line that is exactly one
fact with integer arguments (``loc(1, 1, 1, 2, 3).``) is recognised by a regular
expression and blanked before the rest is given to clingo's parser; blanking
cannot hide a directive (such a line holds no ``#``, ``%*``, ``*%`` or ``"``), and
when a statement of the rest spans a blanked line (a rule split over lines, a
block comment) the whole file is parsed by clingo instead.  ``#include`` is
renamed before parsing, so that clingo's parser reports it (as an unknown
directive) instead of reading the included file.

What the fact lines say is kept (``_FactLines``): the atoms of a predicate that
only fact lines give (no rule or other statement has it in its head) are read
from those lines, not asked of clingo, which costs about 10 microseconds an atom.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product

import clingo
import clingo.ast as cast
from clingo import Symbol

from assistant.core.errors import ScenarioError
from assistant.world.scenario.statements import _COMMENT, _Reader, _Stmt
from assistant.world.scenario.vocabulary import (
    _ARITY,
    _CORE,
    _ONLY,
    VOCABULARY,
    FactRows,
    Signature,
)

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
_INTERVAL = re.compile(rf"({_INT})[ \t]*\.\.[ \t]*({_INT})")
#: A message of clingo's: the line, the column and what it says (``_clingo_problem``).
_MESSAGE = re.compile(r"^[^\n]*?:(\d+):(\d+)(?:-\d+(?::\d+)?)?: (?:error|warning|info): (.*)$")
_CLINGO_PLACE = re.compile(r"<\w+>:\d+:\d+(?:-\d+(?::\d+)?)?: ")
_INCLUDE = "#include"
_INCLUDE_RENAMED = "#inclXde"  # same length: columns stay right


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


def _more(count: int) -> str:
    if count <= 0:
        return ""
    return f" ... and {count} more problem{'s' if count > 1 else ''}"
