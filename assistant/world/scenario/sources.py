"""Which statement of the scenario gives an atom (``Scenario.source_of``).

An explanation cites the fact or rule behind each atom of the scenario it rests
on.  ``_SourceIndex`` finds it per predicate, on first use: the fact lines read
when loading (``reading._FactLines``), the facts and rules clingo's parser read
(``statements._Stmt``), the first by line; a rule gives an atom when its head
pattern matches it and its body holds in the model (``_body_holds``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

import clingo
from clingo import Symbol, SymbolType

from assistant.core.values import Atom, Value, native, to_symbol
from assistant.core.values import text as written
from assistant.world.scenario.reading import _INTERVAL, _SIG_LINES, _Parsed
from assistant.world.scenario.statements import _AtomPat, _Stmt
from assistant.world.scenario.terms import (
    _COMPARE,
    _Any,
    _Binding,
    _Const,
    _eval,
    _Fun,
    _Interval,
    _match,
    _Term,
    _Var,
)
from assistant.world.scenario.vocabulary import Location, Signature

_Ranges = list[tuple[int, tuple[tuple[int, int, int], ...]]]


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
