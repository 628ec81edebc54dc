"""Plain Python values for clingo terms, used wherever speed matters.

An ``int``; a ``str`` for a string; a tuple ``(name, *args)`` for a function
term or an atom (a constant ``c`` is ``("c",)``, a tuple ``(a, b)`` is
``("", a, b)``).
"""

from __future__ import annotations

import re
from typing import Any

from clingo import Function, Number, String, Symbol, SymbolType

Value = int | str | tuple[Any, ...]
Atom = tuple[Any, ...]

#: An argument a why-not leaves open, as in ``rules(1,_,8)``.
ANY: Atom = ("_",)


_FLAT = re.compile(r"([a-z_][A-Za-z0-9_']*)\((-?\d+(?:,-?\d+)*)\)")


def native(symbol: Symbol) -> Value:
    """A clingo symbol as a plain Python value.

    Reading a symbol's parts costs a call into clingo each; most atoms are a
    name and integers, which one call (its text) gives faster.
    """
    flat = _FLAT.fullmatch(str(symbol))
    if flat:
        return (flat.group(1), *map(int, flat.group(2).split(",")))
    return _native(symbol)


def _native(symbol: Symbol) -> Value:
    kind = symbol.type
    if kind == SymbolType.Number:
        return symbol.number
    if kind == SymbolType.String:
        return symbol.string
    if kind == SymbolType.Function:
        return (symbol.name, *(_native(a) for a in symbol.arguments))
    return ("#sup",) if kind == SymbolType.Supremum else ("#inf",)


def to_symbol(value: Value) -> Symbol:
    """A plain Python value as a clingo symbol."""
    if isinstance(value, int):
        return Number(value)
    if isinstance(value, str):
        return String(value)
    return Function(value[0], [to_symbol(v) for v in value[1:]])


def text(value: Value) -> str:
    """A value written as clingo writes it."""
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    name: str = value[0]
    args = value[1:]
    if not args:
        return name
    inner = ",".join(text(a) for a in args)
    if not name and len(args) == 1:
        inner += ","
    return f"{name}({inner})"


def atom_of(symbol: Symbol) -> Atom:
    """An atom (a function symbol) as a plain tuple."""
    value = native(symbol)
    if not isinstance(value, tuple):
        raise ValueError(f"not an atom: {symbol}")
    return value
