"""The encodings as data: their rules (for explanations) and their doc comments.

``load_program()`` reads ``encodings/*.lp`` with clingo's AST into ``Rule``
objects, and the doc comment above each predicate into a ``Doc``:

    % covers(M, A, T): at step T, UATM M covers the waypoint where agent A is.
    %   text: UATM {M} covers agent {A}'s waypoint at step {T}
    %   not: UATM {M} does not cover agent {A}'s waypoint at step {T}
    %   hide

``text`` and ``not`` are the English templates of the predicate when it holds
and when it does not; ``none`` (optional, several allowed) when it does not hold
for any value of the arguments a why-not leaves open (the template that names
the most of the known arguments, and no unknown one, is used); ``range`` (optional) names the values of the
last argument for which a given fact does hold, compressed (``1-15``); ``hide`` marks a step of bookkeeping that an
explanation passes through without showing.  A ``not`` or ``none`` template
states the negation of the atom, which is weaker than the opposite claim of
something else ("order 1 does not route agent 3 directly", not "UATM 1 does
not cover agent 3"), and a ``none`` one must be true for every value of the
arguments it leaves out: ``tests/test_templates.py`` reads every negative
sentence of generated explanations back and checks it against the answer
set (a template it has no reading for fails).  Explanations only support the
subset of ASP the encodings use: normal rules whose bodies hold atoms, negated
atoms and comparisons, with arithmetic in terms.  Anything else is refused when
the program is read, so the encodings cannot drift out of what can be explained.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache, cached_property
from pathlib import Path

import clingo.ast as ast
from clingo import Function, SymbolType

from assistant.core.cache import kept
from assistant.core.resources import encoding_path
from assistant.core.values import Value, native

# ---------------------------------------------------------------- terms


@dataclass(frozen=True)
class Var:
    """A variable; every ``_`` gets a name of its own."""

    name: str


@dataclass(frozen=True)
class Const:
    """A constant (a plain Python value, see ``assistant.core.values``)."""

    value: Value


@dataclass(frozen=True)
class Fn:
    """A function term or an atom: ``name(args)``; tuples have the name ``""``."""

    name: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class Op:
    """An arithmetic operation ``left op right`` (``op`` one of + - * / \\)."""

    op: str
    left: Term
    right: Term


Term = Var | Const | Fn | Op


@dataclass(frozen=True)
class Lit:
    """A body literal: an atom, negated when ``negated``; ``names``: its variables."""

    atom: Fn
    negated: bool
    names: frozenset[str] = field(default=frozenset(), compare=False)


@dataclass(frozen=True)
class Cmp:
    """A comparison ``left op right`` (``op`` one of = != < <= > >=); ``names``: its variables."""

    op: str
    left: Term
    right: Term
    names: frozenset[str] = field(default=frozenset(), compare=False)


Body = Lit | Cmp


@dataclass(frozen=True)
class Rule:
    """One normal rule of an encoding: ``head :- body.``"""

    head: Fn
    body: tuple[Body, ...]
    file: str
    line: int
    text: str

    @cached_property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class Doc:
    """The doc comment of one predicate."""

    name: str
    params: tuple[str, ...]
    meaning: str
    text: str | None = None
    negative: str | None = None
    range: str | None = None
    none: tuple[str, ...] = ()
    hide: bool = False


@dataclass(frozen=True)
class Program:
    """The rules, the input predicates and the docs of the encodings."""

    rules: tuple[Rule, ...]
    inputs: frozenset[tuple[str, int]]
    docs: Mapping[tuple[str, int], Doc]
    by_head: Mapping[tuple[str, int], tuple[Rule, ...]] = field(default_factory=dict)

    def rules_for(self, name: str, arity: int) -> tuple[Rule, ...]:
        return self.by_head.get((name, arity), ())

    def is_input(self, name: str, arity: int) -> bool:
        return (name, arity) in self.inputs

    def doc(self, name: str, arity: int) -> Doc | None:
        return self.docs.get((name, arity))


class UnsupportedRule(Exception):
    """A rule outside the subset explanations support."""


# ------------------------------------------------------------ reading

_BINOPS = {
    ast.BinaryOperator.Plus: "+",
    ast.BinaryOperator.Minus: "-",
    ast.BinaryOperator.Multiplication: "*",
    ast.BinaryOperator.Division: "/",
    ast.BinaryOperator.Modulo: "\\",
}
_CMPS = {
    ast.ComparisonOperator.Equal: "=",
    ast.ComparisonOperator.NotEqual: "!=",
    ast.ComparisonOperator.LessThan: "<",
    ast.ComparisonOperator.LessEqual: "<=",
    ast.ComparisonOperator.GreaterThan: ">",
    ast.ComparisonOperator.GreaterEqual: ">=",
}


class _Reader:
    def __init__(self, file: str, lines: list[str]) -> None:
        self.file = file
        self.lines = lines
        self.anon = 0
        self.rules: list[Rule] = []
        self.inputs: set[tuple[str, int]] = set()
        #: The parameters of the current ``#program`` part: each stands for a
        #: variable of the same name in upper case (``r`` in ``order(r)`` is ``R``).
        self.params: set[str] = set()
        #: The guard of the rules of the current part (None in ``base``).
        self.part: Lit | None = None

    def statement(self, stmt: ast.AST) -> None:
        kind = stmt.ast_type
        if kind == ast.ASTType.Defined:
            self.inputs.add((stmt.name, stmt.arity))
        elif kind == ast.ASTType.Rule:
            line = stmt.location.begin.line
            where = f"{self.file}:{line}"
            head = stmt.head
            if (
                head.ast_type != ast.ASTType.Literal
                or head.atom.ast_type != ast.ASTType.SymbolicAtom
            ):
                raise UnsupportedRule(f"{where}: only normal rules can be explained")
            self.anon = 0
            atom = self.term(head.atom.symbol, where)
            if not isinstance(atom, Fn):
                raise UnsupportedRule(f"{where}: the head is not an atom")
            body = tuple(self.literal(lit, where) for lit in stmt.body)
            if self.part is not None:
                body = (self.part, *body)
            text = self.lines[line - 1].strip() if line - 1 < len(self.lines) else ""
            self.rules.append(Rule(atom, body, self.file, line, text))
        elif kind == ast.ASTType.Program:
            self.params = {p.name for p in stmt.parameters}
            self.part = None
            if stmt.parameters:
                # The rules of a part hold for the instances grounded, no others:
                # part(Name, Args...) is given for each (assistant/world/reason.py).
                names = [p.name for p in stmt.parameters]
                name = guard_part(stmt.name)
                guard = Fn(PART, (Const(native(Function(name))), *(Var(n.upper()) for n in names)))
                self.part = Lit(guard, False, _names(guard))
                self.inputs.add((PART, 1 + len(names)))
        elif kind not in (
            ast.ASTType.ShowSignature,
            ast.ASTType.ShowTerm,
            ast.ASTType.Comment,
        ):
            raise UnsupportedRule(f"{self.file}:{stmt.location.begin.line}: unsupported statement")

    def literal(self, lit: ast.AST, where: str) -> Body:
        if lit.ast_type != ast.ASTType.Literal:
            raise UnsupportedRule(f"{where}: only atoms and comparisons in bodies")
        atom = lit.atom
        if atom.ast_type == ast.ASTType.SymbolicAtom:
            term = self.term(atom.symbol, where)
            if not isinstance(term, Fn) or lit.sign == ast.Sign.DoubleNegation:
                raise UnsupportedRule(f"{where}: unsupported literal {lit}")
            return Lit(term, lit.sign == ast.Sign.Negation, _names(term))
        if atom.ast_type == ast.ASTType.Comparison and len(atom.guards) == 1 and lit.sign == 0:
            guard = atom.guards[0]
            left, right = self.term(atom.term, where), self.term(guard.term, where)
            return Cmp(_CMPS[guard.comparison], left, right, _names(left) | _names(right))
        raise UnsupportedRule(f"{where}: unsupported literal {lit}")

    def term(self, t: ast.AST, where: str) -> Term:
        kind = t.ast_type
        if kind == ast.ASTType.Variable:
            if t.name == "_":
                self.anon += 1
                return Var(f"_{self.anon}")
            return Var(t.name)
        if kind == ast.ASTType.SymbolicTerm:
            symbol = t.symbol
            if (
                symbol.type == SymbolType.Function
                and not symbol.arguments
                and symbol.name in self.params
            ):
                return Var(symbol.name.upper())
            return Const(native(symbol))
        if kind == ast.ASTType.Function and not t.external:
            if not t.arguments and t.name in self.params:
                return Var(t.name.upper())
            return Fn(t.name, tuple(self.term(a, where) for a in t.arguments))
        if kind == ast.ASTType.BinaryOperation and t.operator_type in _BINOPS:
            return Op(_BINOPS[t.operator_type], self.term(t.left, where), self.term(t.right, where))
        if kind == ast.ASTType.UnaryOperation and t.operator_type == ast.UnaryOperator.Minus:
            return Op("-", Const(0), self.term(t.argument, where))
        raise UnsupportedRule(f"{where}: unsupported term {t}")


def _names(term: Term) -> frozenset[str]:
    """The variables of a term."""
    if isinstance(term, Var):
        return frozenset({term.name})
    if isinstance(term, Fn):
        return frozenset().union(*(_names(a) for a in term.args))
    if isinstance(term, Op):
        return _names(term.left) | _names(term.right)
    return frozenset()


#: The predicate of the program parts grounded: ``part(Name, Args...)``.
PART = "part"
#: The part of the questions, ``query(q)``; the rules of each question form F
#: are in a part of their own, ``query_F(q)``, grounded with it when a question
#: of that form is asked (encodings/questions.lp).
QUERY = "query"


def guard_part(name: str) -> str:
    """The part whose ``part(Name, Args...)`` guards the rules of part ``name``:
    ``query`` for a question form's part (grounded only with it), else itself."""
    return QUERY if name.startswith(QUERY + "_") else name


_DOC_HEAD = re.compile(r"^%\s*([a-z_][A-Za-z0-9_]*)\(([^)]*)\):\s*(.*)$")
_DOC_BARE = re.compile(r"^%\s*([a-z_][A-Za-z0-9_]*):\s*(.*)$")
_DOC_LINE = re.compile(r"^%\s+(text|not|range|none):\s*(.*)$")


def read_docs(lines: Iterable[str]) -> dict[tuple[str, int], Doc]:
    """The doc comments of one encoding file."""
    docs: dict[tuple[str, int], Doc] = {}
    current: dict[str, object] | None = None

    def close() -> None:
        if current is not None:
            doc = Doc(**current)  # type: ignore[arg-type]
            docs.setdefault((doc.name, len(doc.params)), doc)

    for raw in lines:
        line = raw.rstrip()
        head = _DOC_HEAD.match(line)
        if head:
            close()
            params = tuple(p.strip() for p in head.group(2).split(",") if p.strip())
            current = {"name": head.group(1), "params": params, "meaning": head.group(3)}
            continue
        bare = _DOC_BARE.match(line)
        if (
            bare
            and not _DOC_LINE.match(line)
            and bare.group(1) not in ("text", "not", "range", "none")
        ):
            close()
            current = {"name": bare.group(1), "params": (), "meaning": bare.group(2)}
            continue
        if current is None:
            continue
        sub = _DOC_LINE.match(line)
        if sub:
            if sub.group(1) == "none":
                current["none"] = (*current.get("none", ()), sub.group(2))  # type: ignore[misc]
            else:
                key = {"text": "text", "not": "negative", "range": "range"}[sub.group(1)]
                current[key] = sub.group(2)
        elif re.match(r"^%\s+hide\s*$", line):
            current["hide"] = True
        elif not line.startswith("%"):
            close()
            current = None
    close()
    return docs


def read_program(paths: Iterable[Path]) -> Program:
    """Read encodings into a ``Program``; raises ``UnsupportedRule``."""
    rules: list[Rule] = []
    inputs: set[tuple[str, int]] = set()
    docs: dict[tuple[str, int], Doc] = {}
    for path in paths:
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        reader = _Reader(path.name, lines)
        ast.parse_string(text, reader.statement)
        rules.extend(reader.rules)
        inputs |= reader.inputs
        for key, doc in read_docs(lines).items():
            docs.setdefault(key, doc)
    for name, arity in inputs:
        if name == PART:
            args = tuple(f"X{i}" for i in range(arity))
            docs.setdefault(
                (name, arity),
                Doc(
                    name,
                    args,
                    "the program part was grounded",
                    text="the program part {X0} was grounded for these arguments",
                    negative="the program part {X0} was not grounded for these arguments",
                    hide=True,
                ),
            )
    by_head: dict[tuple[str, int], list[Rule]] = {}
    for rule in rules:
        by_head.setdefault((rule.head.name, len(rule.head.args)), []).append(rule)
    return Program(
        tuple(rules),
        frozenset(inputs),
        docs,
        {k: tuple(v) for k, v in by_head.items()},
    )


@cache
def load_program(names: tuple[str, ...]) -> Program:
    """The program of the named encoding files (once per process: ``kept_program``)."""
    return kept_program(names)


def kept_program(names: tuple[str, ...]) -> Program:
    """``read_program`` of the named encoding files, kept on disk (``core.cache``)."""
    kind = "program_" + "_".join(n.removesuffix(".lp") for n in names)
    return kept(kind, lambda: read_program(encoding_path(n) for n in names))
