"""Plain values for clingo terms (``assistant.core.values``): what is made or read in
bulk (``to_symbols``, ``natives``, their fast paths for atoms of names and
numbers) equals what is made or read one by one, and ``text`` writes a value
as clingo writes its symbol."""

from __future__ import annotations

from typing import Any

import clingo
from clingo import Function, Number, String
from hypothesis import given, settings
from hypothesis import strategies as st

from assistant.core.values import (
    Value,
    arithmetic,
    native,
    natives,
    text,
    to_symbol,
    to_symbols,
)

NAMES = st.sampled_from(["a", "proposal", "new_route", "uatm", "f_1", "b'"])
NUMBERS = st.integers(min_value=-50, max_value=10**6)
WORDS = st.text(alphabet='abc "\\', max_size=4)


def terms(depth: int, plain: bool = False) -> st.SearchStrategy[Any]:
    """Terms nested up to ``depth``: numbers, strings, constants, functions and
    tuples; ``plain``: names, numbers and constants only, what ``natives`` reads
    as JSON (a message's parties and content)."""
    leaf = st.one_of(NUMBERS, NAMES.map(lambda n: (n,)), *([] if plain else [WORDS]))
    if depth == 0:
        return leaf
    inner = terms(depth - 1, plain)
    functions = st.tuples(NAMES, st.lists(inner, min_size=1, max_size=3))
    if plain:
        return st.one_of(leaf, functions.map(lambda t: (t[0], *t[1])))
    return st.one_of(
        leaf,
        functions.map(lambda t: (t[0], *t[1])),
        st.lists(inner, min_size=2, max_size=3).map(lambda a: ("", *a)),
        inner.map(lambda a: ("", a)),  # a tuple of one
    )


#: Atoms of one name and numbers only: the fast paths' case.
FLAT = st.tuples(NAMES, st.lists(NUMBERS, min_size=1, max_size=5)).map(lambda t: (t[0], *t[1]))
NESTED = st.tuples(NAMES, st.lists(terms(2), min_size=1, max_size=3)).map(lambda t: (t[0], *t[1]))
ATOMS = st.one_of(FLAT, NESTED)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(FLAT, ATOMS), max_size=12))
def test_symbols_made_at_once_are_those_made_one_by_one(values: list[Value]) -> None:
    made = to_symbols(values)
    assert made == [to_symbol(v) for v in values]
    assert [str(s) for s in made] == [text(v) for v in values]


@settings(max_examples=300, deadline=None)
@given(st.lists(FLAT, min_size=2, max_size=12))
def test_flat_atoms_of_one_name_make_and_read_back(values: list[Value]) -> None:
    symbols = to_symbols(values)
    assert natives(symbols) == [native(s) for s in symbols] == values


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(FLAT, ATOMS), max_size=12))
def test_symbols_read_at_once_are_those_read_one_by_one(values: list[Value]) -> None:
    symbols = [to_symbol(v) for v in values]
    assert natives(symbols) == [native(s) for s in symbols] == values


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(NAMES, st.lists(terms(2, plain=True), min_size=1, max_size=4)), min_size=2)
)
def test_atoms_of_functions_read_at_once_are_those_read_one_by_one(
    parts: list[tuple[str, list[Any]]],
) -> None:
    values: list[Value] = [(name, *args) for name, args in parts]
    symbols = [to_symbol(v) for v in values]
    assert natives(symbols) == [native(s) for s in symbols] == values


def test_text_writes_what_clingo_writes() -> None:
    cases: list[tuple[Value, Any]] = [
        (3, Number(3)),
        ('a "b"', String('a "b"')),
        (("c",), Function("c")),
        (("", 1, 2), Function("", [Number(1), Number(2)])),
        (("", 1), Function("", [Number(1)])),
        (("f", -1, ("g", "x")), Function("f", [Number(-1), Function("g", [String("x")])])),
    ]
    for value, symbol in cases:
        assert text(value) == str(symbol)
        assert to_symbol(value) == symbol
        assert native(symbol) == value


def test_arithmetic_is_clingos() -> None:
    """``arithmetic`` against clingo's own, for every operator over small and large
    integers of both signs (results within clingo's 32 bits): the same value, or
    ``None`` where clingo derives nothing (a division by zero) and for a negative
    power (left unknown)."""
    operators = ["+", "-", "*", "/", "\\", "**", "&", "?", "^"]
    numbers = [*range(-7, 8), 2**15 + 3, -(2**15) - 5]  # products within 32 bits, as clingo
    cases = [(op, a, b) for op in operators for a in numbers for b in numbers]
    cases = [(op, a, b) for op, a, b in cases if op != "**" or abs(a) < 8 and abs(b) < 8]
    program = "".join(f"v({k}, ({a}){op}({b})).\n" for k, (op, a, b) in enumerate(cases))
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], program)
    ctl.ground([("base", [])])
    got = {a.symbol.arguments[0].number: a.symbol.arguments[1] for a in ctl.symbolic_atoms}
    for k, (op, a, b) in enumerate(cases):
        mine = arithmetic(op, a, b)
        if op == "**" and b < 0:
            assert mine is None
        elif k not in got:
            assert mine is None, (op, a, b)
        else:
            assert mine == got[k].number, (op, a, b, mine, str(got[k]))
