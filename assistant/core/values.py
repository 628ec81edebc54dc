"""Plain Python values for clingo terms, used wherever speed matters.

An ``int``; a ``str`` for a string; a tuple ``(name, *args)`` for a function
term or an atom (a constant ``c`` is ``("c",)``, a tuple ``(a, b)`` is
``("", a, b)``).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from itertools import chain
from operator import itemgetter
from typing import Any

from clingo import Function, Number, String, Symbol, SymbolType, parse_term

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


#: The name of a function term in ``_json_body``'s text before it is quoted.
_OPENING = re.compile(r",([a-z_][A-Za-z0-9_']*)\",")
#: A constant in ``_json_body``'s text once the names of function terms are
#: quoted: after a comma, before a comma or ")".
_CONSTANT = re.compile(r",([a-z_][A-Za-z0-9_']*)(?=[,)])")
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
    body = _json_body(written)
    if body is not None:
        rows = _json_rows(body, len(symbols))
        if rows is not None:
            if set(map(type, rows)) == {list}:
                # Every "[" a row's or one of the lists in a row (a message's
                # parties and content): no list deeper, so each list in a row
                # is a tuple of plain values (counted with built-ins).
                inner = list(map(type, chain.from_iterable(rows))).count(list)
                if body.count("[") == len(rows) + inner:
                    return [tuple([tuple(v) if type(v) is list else v for v in r]) for r in rows]
            return [_tuples(row) if type(row) is list else row for row in rows]
    return [native(s) for s in symbols]


def _json_body(written: str) -> str | None:
    """clingo's text of terms (no strings, no ``#sup``/``#inf``) as the body of a
    JSON list: ``name(a,b)`` as ``["name",a,b]``, a constant ``c`` as ``["c"]``;
    ``None`` for a tuple.

    With every "(" written ``",``, each name of a function term follows a comma
    and is followed by ``",``: it is replaced there by the text's own replace
    (a regular expression would call back into Python for each), again where a
    term of a name is the first argument of one of the same name (a replace
    does not see its own output). A "(" that opens no function term (a tuple)
    leaves fewer terms than "(".
    """
    flat = "," + written.replace("(", '",') + ","
    found = _OPENING.search(flat)
    while found:  # one search per name: the names before it are quoted
        name = found.group(1)
        while f',{name}",' in flat:
            flat = flat.replace(f',{name}",', f',["{name}",')
        found = _OPENING.search(flat, found.start())
    if flat.count('["') != written.count("("):
        return None
    if _CONSTANT.search(flat):
        flat = _CONSTANT.sub(_json_constant, flat)
    return flat[1:-1].replace(")", "]")


def atoms_of(symbols: Sequence[Symbol]) -> list[Atom]:
    """``[atom_of(s) for s in symbols]``, read in bulk (``natives``)."""
    out: list[Atom] = []
    for value in natives(symbols):
        if not isinstance(value, tuple):
            raise ValueError(f"not an atom: {text(value)}")
        out.append(value)
    return out


def _json_constant(found: re.Match[str]) -> str:
    """A constant in ``_json_body``'s text (with the comma before it) as a JSON list."""
    return f',["{found.group(1)}"]'


def _json_rows(body: str, count: int) -> list[Any] | None:
    try:
        rows = json.loads("[" + body + "]")
    except ValueError:
        return None
    return rows if isinstance(rows, list) and len(rows) == count else None


def _tuples(row: list[Any]) -> Atom:
    """A JSON list of ``_json_body`` (a name, then numbers and lists) as a tuple;
    the lists in it of numbers only (the common case) without a call each."""
    return tuple(
        [
            (tuple(v) if list not in map(type, v) else _tuples(v)) if type(v) is list else v
            for v in row
        ]
    )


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


def to_symbols(values: Sequence[Value]) -> list[Symbol]:
    """``[to_symbol(v) for v in values]``, made by clingo at once.

    Making symbols one by one costs calls into clingo for each term; here
    clingo reads the text of one tuple of them all (one call), its elements
    being the symbols. Values with strings are made one by one.
    """
    if len(values) < 2:
        return [to_symbol(v) for v in values]
    written = ",".join(_flat_texts(values) or map(text, values))
    if '"' in written:
        return [to_symbol(v) for v in values]
    return list(parse_term(f"({written})").arguments)


def _flat_texts(values: Sequence[Value]) -> list[str] | None:
    """The texts of atoms of names and numbers only (an order's proposals), each
    written without ``text``'s checks per argument; ``None`` for any other values
    (told apart with built-ins: the values' types, their names, their lengths)."""
    if set(map(type, values)) != {tuple}:
        return None
    atoms: Sequence[tuple[Any, ...]] = values  # type: ignore[assignment]
    if min(map(len, atoms)) < 2 or "" in set(map(itemgetter(0), atoms)):
        return None
    if set(map(type, chain.from_iterable(map(itemgetter(slice(1, None)), atoms)))) != {int}:
        return None
    return [f"{atom[0]}({','.join(map(str, atom[1:]))})" for atom in atoms]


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
    inner = ",".join([str(a) if type(a) is int else text(a) for a in args])
    if not name and len(args) == 1:
        inner += ","
    return f"{name}({inner})"


def atom_of(symbol: Symbol) -> Atom:
    """An atom (a function symbol) as a plain tuple."""
    value = native(symbol)
    if not isinstance(value, tuple):
        raise ValueError(f"not an atom: {symbol}")
    return value


def arithmetic(op: str, left: int, right: int) -> int | None:
    """``left op right`` on integers as clingo computes it, for ``+``, ``-``, ``*``,
    ``/`` and ``\\`` (both truncate toward zero), ``**``, ``&``, ``?`` (or) and
    ``^`` (xor). ``None`` for a division by zero, where clingo derives nothing,
    and for a negative power, whose 0 in clingo is left unknown here (a caller
    takes ``None`` for a term that is not one value)."""
    if op == "+":
        return left + right
    if op == "-":
        return left - right
    if op == "*":
        return left * right
    if op in ("/", "\\"):
        if right == 0:
            return None
        quotient = abs(left) // abs(right) * (1 if (left >= 0) == (right >= 0) else -1)
        return quotient if op == "/" else left - right * quotient
    if op == "**":
        return left**right if right >= 0 else None
    if op == "&":
        return left & right
    if op == "?":
        return left | right
    if op == "^":
        return left ^ right
    raise ValueError(f"not an arithmetic operator: {op!r}")
