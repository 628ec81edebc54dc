"""An independent oracle for explanations: clingo's own ground rule instances.

``Support(model)`` rewrites the encodings with ``clingo.ast``: every rule
``H :- B.`` becomes ``support("file:line", H, (P...), (N...)) :- G, B.``, where
``P`` are the atoms of its positive body literals, ``N`` those of its negated
ones without an anonymous variable, and ``G`` the guard ``part(name, X...)`` of
a rule of a ``#program name(x...)`` part, whose parameters become the variables
``X...`` (a session grounds ``part(name, x...).`` with each instance of a part
it grounds: assistant/world/reason.py). Grounded with the answer set's atoms as facts,
each ``support`` atom is a ground instance of a rule whose body is true. It
reads nothing of ``assistant`` but the encodings' files, and ``check`` compares
an explanation's steps with it:

- a step that holds is in the model; a given fact (a leaf) is not derived by a
  rule instance the step would have to cite; a derived one names its rule, and
  that rule has a ground instance with the step's atom as head whose positive
  body is exactly the premises that hold and whose negated body (the atoms
  without anonymous variables) exactly the premises that do not;
- a step that does not hold is not in the model (``_``, an argument a why-not
  leaves open, matches anything), no ground instance derives it, and for each
  rule whose head can be the atom one of the step's premises is a body literal
  of that rule, under a binding of the head to the atom, that is false: a
  positive literal's atom that does not hold, a negated literal's that does (a
  recursive literal that is the step's own atom says the rule needs the atom
  itself: it counts). A why-not step below the depth the explanation goes to
  has no premises: only a root, or one with premises, is held to this.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from functools import cache
from itertools import count
from typing import Any, NamedTuple

import clingo
import clingo.ast as ast
from clingo import Function, Symbol, SymbolType, parse_term

from assistant.core.resources import encoding_path
from assistant.world.encodings import ENCODINGS

#: An argument a why-not leaves open (written ``_`` in a step's atom).
OPEN = Function("any__")


#: A value: an int, a str (a string), a tuple ``(name, *args)`` (a function);
#: a term of a rule: a value, ``Var(name)``, or ``Op(op, left, right)``.
Value = Any


class Var(NamedTuple):
    name: str


class Op(NamedTuple):
    op: str
    left: Any
    right: Any


class Fn(NamedTuple):
    name: str
    args: tuple[Any, ...]


class _Rule(NamedTuple):
    """A rule as the oracle sees it: where, head, body literals (``(negated, atom)``)."""

    where: str
    head: Fn
    body: list[tuple[bool, Fn]]


def value(s: Symbol) -> Value:
    """A symbol as a plain value."""
    if s.type == SymbolType.Number:
        return s.number
    if s.type == SymbolType.String:
        return s.string
    return (s.name, *map(value, s.arguments))


def _term(t: ast.AST) -> Any:
    """An AST term as a rule term (``_`` is a variable of its own)."""
    kind = t.ast_type
    if kind == ast.ASTType.Variable:
        return Var(t.name)
    if kind == ast.ASTType.SymbolicTerm:
        return value(t.symbol)
    if kind == ast.ASTType.Function:
        return Fn(t.name, tuple(map(_term, t.arguments)))
    if kind == ast.ASTType.UnaryOperation:
        return Op("-", 0, _term(t.argument))
    ops = {ast.BinaryOperator.Plus: "+", ast.BinaryOperator.Minus: "-"}
    return Op(ops.get(t.operator_type, "?"), _term(t.left), _term(t.right))


class _Rewriter(ast.Transformer):
    """Rewrites one encoding's rules into support rules (``_rewrite``): a part's
    parameter ``p`` becomes the variable ``X_p``, and ``_`` in a positive literal
    a variable of its own (``_`` stays in a negated one: clingo projects it)."""

    def __init__(self, file: str, out: list[str], rules: list[_Rule]) -> None:
        self.file, self.out, self.rules = file, out, rules
        self.part, self.params = "", list[str]()
        self.fresh = count()

    def visit_SymbolicTerm(self, t: ast.AST) -> ast.AST:
        s = t.symbol
        if s.type == SymbolType.Function and not s.arguments and s.name in self.params:
            return ast.Variable(t.location, f"X_{s.name}")
        return t

    def visit_Variable(self, v: ast.AST) -> ast.AST:
        return ast.Variable(v.location, f"Anon_{next(self.fresh)}") if v.name == "_" else v

    def statement(self, stmt: ast.AST) -> None:
        if stmt.ast_type == ast.ASTType.Program:
            self.part, self.params = stmt.name, [p.name for p in stmt.parameters]
            return
        if stmt.ast_type != ast.ASTType.Rule:
            return
        where = f"{self.file}:{stmt.location.begin.line}"
        head = _Params(self.params)(stmt.head.atom.symbol)
        body: list[tuple[bool, Fn]] = []
        pos, neg, conds = [], [], []
        for lit in stmt.body:
            negated = lit.sign != ast.Sign.NoSign
            lit = _Params(self.params)(lit) if negated else self(lit)
            conds.append(str(lit))
            if lit.atom.ast_type != ast.ASTType.SymbolicAtom:
                continue  # a comparison: a condition, not a premise
            atom = lit.atom.symbol
            body.append((negated, _term(atom)))
            if not negated:
                pos.append(str(atom))
            elif not re.search(r"(?<![A-Za-z0-9_])_(?![A-Za-z0-9_])", str(atom)):
                neg.append(str(atom))
        if self.params:
            # A question form's part, query_F(q), is grounded only with query(q),
            # whose guard its rules share (encodings/questions.lp).
            part = "query" if self.part.startswith("query_") else self.part
            guard = f"part({part}, {', '.join(f'X_{p}' for p in self.params)})"
            conds.insert(0, guard)
            pos.insert(0, guard)
            body.insert(0, (False, _term(parse_atom(guard))))
        self.rules.append(_Rule(where, _term(head), body))
        self.out.append(
            f'support("{where}", {head}, {_tuple(pos)}, {_tuple(neg)}) :- {", ".join(conds)}.'
        )


class _Params(ast.Transformer):
    """A part's parameter ``p`` -> the variable ``X_p``."""

    def __init__(self, params: list[str]) -> None:
        self.params = params

    def visit_SymbolicTerm(self, t: ast.AST) -> ast.AST:
        s = t.symbol
        if s.type == SymbolType.Function and not s.arguments and s.name in self.params:
            return ast.Variable(t.location, f"X_{s.name}")
        return t


@cache
def _rewrite() -> tuple[str, list[_Rule]]:
    """The support program, and the rules (their heads and body literals)."""
    out: list[str] = []
    rules: list[_Rule] = []
    for name in ENCODINGS:
        rewriter = _Rewriter(name, out, rules)
        ast.parse_string(encoding_path(name).read_text(encoding="utf-8"), rewriter.statement)
    return "\n".join(out), rules


def parse_atom(text: str) -> ast.AST:
    found: list[ast.AST] = []
    ast.parse_string(f"{text}.", lambda s: found.append(s))
    symbol: ast.AST = found[-1].head.atom.symbol
    return symbol


def _tuple(items: Sequence[str]) -> str:
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


class Support:
    """The ground support instances of the encodings' rules over a model."""

    def __init__(self, atoms: Iterable[Symbol]) -> None:
        program, rules = _rewrite()
        symbols = list(atoms)
        self.atoms = set(map(value, symbols))
        self.by_name: dict[tuple[str, int], list[Value]] = {}
        for a in self.atoms:
            self.by_name.setdefault((a[0], len(a)), []).append(a)
        self.rules: dict[tuple[str, int], list[_Rule]] = {}
        for r in rules:
            self.rules.setdefault((r.head.name, len(r.head.args) + 1), []).append(r)
        ctl = clingo.Control(["--warn=none"])
        with ctl.backend() as backend:
            for a in symbols:
                backend.add_rule([backend.add_atom(a)])
        ctl.add("base", [], program)
        ctl.ground([("base", [])])
        #: (rule, head) -> the (positive, negated) bodies of its ground instances
        self.instances: dict[tuple[str, Value], list[tuple[set[Value], set[Value]]]] = {}
        self.heads: dict[tuple[str, int], set[Value]] = {}
        for s in ctl.symbolic_atoms.by_signature("support", 4):
            where, head, pos, neg = value(s.symbol)[1:]
            body = (set(pos[1:]), set(neg[1:]))
            self.instances.setdefault((where, head), []).append(body)
            self.heads.setdefault((head[0], len(head)), set()).add(head)
        self._parsed: dict[str, Value] = {}

    def holds(self, atom: Value) -> bool:
        if OPEN not in atom:
            return atom in self.atoms
        return any(_fits(atom, a) for a in self.by_name.get((atom[0], len(atom)), []))

    def atom(self, text: str) -> Value:
        found = self._parsed.get(text)
        if found is None:
            found = self._parsed[text] = value(step_atom(text))
        return found

    def check(self, steps: Sequence[Mapping[str, Any]], roots: Iterable[int] = ()) -> int:
        """Check an explanation's steps (as JSON); the number checked. A why-not
        step below the depth an explanation goes to has no premises; a root, or
        one with premises, names a failed condition of every rule."""
        roots = set(roots)
        by_id = {s["id"]: s for s in steps}
        for s in steps:
            atom = self.atom(s["atom"])
            premises = [(self.atom(by_id[p]["atom"]), by_id[p]["holds"]) for p in s["premises"]]
            assert self.holds(atom) == s["holds"], ("truth", s)
            heads = self.heads.get((atom[0], len(atom)), set())
            if s["holds"] and s["leaf"]:
                assert atom not in heads, ("a derived atom given as a fact", s)
            elif s["holds"]:
                positive = {p for p, h in premises if h}
                negative = {p for p, h in premises if not h}
                bodies = self.instances.get((s["rule"], atom), [])
                assert (positive, negative) in bodies, ("no ground instance has these premises", s)
            elif not s["leaf"]:
                assert not any(_fits(atom, h) for h in heads), ("derived", s)
                if not premises and s["id"] not in roots:
                    continue
                for rule in self.rules.get((atom[0], len(atom)), []):
                    assert any(_fails(rule, atom, p, h) for p, h in premises), (
                        "no failed condition named for a rule",
                        rule.where,
                        s,
                    )
        return len(steps)


def _fails(rule: _Rule, atom: Value, premise: Value, holds: bool) -> bool:
    """Whether ``premise`` (true when ``holds``) is a false body literal of
    ``rule`` under a binding of its head to ``atom``."""
    for negated, lit in rule.body:
        b: dict[str, Value] = {}
        if not _unify(rule.head, atom, b):
            return False
        if not negated and lit.name == atom[0] and _fits(atom, _pattern(lit, b)):
            return True  # the rule asks for the atom itself again
        if negated == holds and _unify(lit, premise, b):
            return True
    return False


def step_atom(text: str) -> Symbol:
    """A step's atom as a symbol, ``_`` as ``OPEN``."""
    return parse_term(re.sub(r"(?<=[(,])_(?=[,)])", "any__", text))


#: ``OPEN`` as a value.
_OPEN = ("any__",)


def _fits(pattern: Value, atom: Value) -> bool:
    return len(pattern) == len(atom) and all(p in (_OPEN, a) for p, a in zip(pattern, atom))


def _unify(term: Any, v: Value, b: dict[str, Value]) -> bool:
    """Bind the variables of a rule term so that it equals ``v`` (``OPEN``
    matches anything; arithmetic with an unbound variable matches a number)."""
    if v == _OPEN:
        return True
    if isinstance(term, Var):
        if term.name == "_":
            return True
        if term.name in b:
            return bool(b[term.name] == v)
        b[term.name] = v
        return True
    if isinstance(term, Fn):
        return (
            isinstance(v, tuple)
            and v[0] == term.name
            and len(v) == len(term.args) + 1
            and all(_unify(t, x, b) for t, x in zip(term.args, v[1:]))
        )
    if isinstance(term, Op):
        known = _value(term, b)
        return isinstance(v, int) and (known is None or known == v)
    return bool(term == v)


def _pattern(term: Any, b: Mapping[str, Value]) -> Value:
    """A term under ``b``, an unbound variable as ``OPEN``."""
    if isinstance(term, Var):
        return b.get(term.name, _OPEN)
    if isinstance(term, Fn):
        return (term.name, *(_pattern(a, b) for a in term.args))
    if isinstance(term, Op):
        known = _value(term, b)
        return _OPEN if known is None else known
    return term


def _value(term: Any, b: Mapping[str, Value]) -> int | None:
    if isinstance(term, Var):
        v = b.get(term.name)
        return v if isinstance(v, int) else None
    if isinstance(term, Op):
        x, y = _value(term.left, b), _value(term.right, b)
        if x is None or y is None:
            return None
        return x + y if term.op == "+" else x - y if term.op == "-" else None
    return term if isinstance(term, int) else None


__all__ = ["OPEN", "Support", "step_atom"]
