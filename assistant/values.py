"""Plain Python values for clingo terms, used wherever speed matters.

An ``int``; a ``str`` for a string; a tuple ``(name, *args)`` for a function
term or an atom (a constant ``c`` is ``("c",)``, a tuple ``(a, b)`` is
``("", a, b)``).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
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


#: Identifiers (names of functions and constants) in clingo's text.
_NAME = re.compile(r"([a-z_][A-Za-z0-9_']*)(\()?")
#: The start of a function term in clingo's text: its name and "(".
_OPENING = re.compile(r"([a-z_][A-Za-z0-9_']*)\(")
#: What is left of flat atoms of one name once the name is taken out.
_FLAT_ROWS = re.compile(r"[\d,\-\[\]]*")


def natives(symbols: Sequence[Symbol]) -> list[Value]:
    """``[native(s) for s in symbols]``, for many symbols at once.

    Reading symbols one by one costs calls into clingo for each; here clingo
    writes them all as the text of one tuple (one call), which is then read as
    JSON.  Symbols with strings, tuples or ``#sup``/``#inf`` are read one by one.
    """
    if len(symbols) < 2:
        return [native(s) for s in symbols]
    written = str(Function("", list(symbols)))[1:-1]
    if '"' in written or "#" in written:
        return [native(s) for s in symbols]
    opening = written.find("(")
    if opening > 0:
        # Atoms of one name with numbers only (the common case): one list each.
        first = written[:opening]
        flat = written.replace(first + "(", "[").replace(")", "]")
        if flat.count("[") == len(symbols) and _FLAT_ROWS.fullmatch(flat):
            rows = _json_rows(flat, len(symbols))
            # One "[" per symbol and a list per symbol: no list inside another.
            if rows is not None and all(type(row) is list for row in rows):
                return [(first, *row) for row in rows]
    if written.count("(") == len(symbols) == written.count(")"):
        # Atoms of several names, each a name and numbers (``name(1,2)``): one
        # list each, each name replaced where it follows a comma (the text's
        # own replace: a regular expression would call back into Python).
        flat = "," + written
        for name in set(_OPENING.findall(written)):
            flat = flat.replace(f",{name}(", f',["{name}",')
        # One "[" per symbol (no term inside another), and JSON (numbers only).
        if flat.count("[") == len(symbols):
            rows = _json_rows(flat[1:].replace(")", "]"), len(symbols))
            if rows is not None and all(type(row) is list for row in rows):
                return list(map(tuple, rows))
    body = _NAME.sub(_json_name, written)
    if "(" not in body:  # else a tuple: read one by one
        rows = _json_rows(body.replace(")", "]"), len(symbols))
        if rows is not None:
            try:
                return [_from_json(row) for row in rows]
            except ValueError:
                pass
    return [native(s) for s in symbols]


def atoms_of(symbols: Sequence[Symbol]) -> list[Atom]:
    """``[atom_of(s) for s in symbols]``, read in bulk (``natives``)."""
    out: list[Atom] = []
    for value in natives(symbols):
        if not isinstance(value, tuple):
            raise ValueError(f"not an atom: {text(value)}")
        out.append(value)
    return out


def _json_name(found: re.Match[str]) -> str:
    """A name in clingo's text as the start of a JSON list (a constant: the whole list)."""
    return f'["{found.group(1)}",' if found.group(2) else f'["{found.group(1)}"]'


def _json_rows(body: str, count: int) -> list[Any] | None:
    try:
        rows = json.loads("[" + body + "]")
    except ValueError:
        return None
    return rows if isinstance(rows, list) and len(rows) == count else None


def _from_json(row: Any) -> Value:
    if type(row) is int:
        return row
    if type(row) is list and row and type(row[0]) is str:
        if all(type(v) is int for v in row[1:]):
            return tuple(row)
        return (row[0], *(_from_json(v) for v in row[1:]))
    raise ValueError(row)


def _native(symbol: Symbol) -> Value:
    kind = symbol.type
    if kind == SymbolType.Number:
        return symbol.number
    if kind == SymbolType.String:
        return symbol.string
    if kind == SymbolType.Function:
        return (symbol.name, *(_native(a) for a in symbol.arguments))
    return ("#sup",) if kind == SymbolType.Supremum else ("#inf",)


#: Number symbols made so far (making one is a call into clingo), up to ``_NUMBERS_KEPT``.
_NUMBERS: dict[int, Symbol] = {}
_NUMBERS_KEPT = 1 << 16


def to_symbol(value: Value) -> Symbol:
    """A plain Python value as a clingo symbol."""
    if type(value) is int:
        found = _NUMBERS.get(value)
        if found is None:
            found = Number(value)
            if len(_NUMBERS) < _NUMBERS_KEPT:
                _NUMBERS[value] = found
        return found
    if isinstance(value, str):
        return String(value)
    if isinstance(value, int):
        return Number(value)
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
