"""Patterns of the terms of a scenario's rules, matched and evaluated in Python.

The scenario's own rules are looked at without grounding them twice: for the
grounding-size estimate (``grounding._static_size``), and for the statement
that gives an atom (``sources._SourceIndex``). A term of a rule becomes a
pattern (``_term``); ``_match`` binds a pattern's variables against a symbol,
``_eval`` computes one (clingo's integer arithmetic), and ``_Any`` stands for
what the pattern cannot check, which then matches everything.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import clingo
import clingo.ast as cast
from clingo import Symbol, SymbolType

from assistant.core.values import arithmetic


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
    return arithmetic(op, a, xs[1])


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


def _closed(term: _Term) -> bool:
    if isinstance(term, _Const):
        return True
    if isinstance(term, _Fun):
        return all(_closed(a) for a in term.args)
    return False
