"""The statements clingo's parser reads from a scenario, as the loader sees them.

``_Reader`` is the callback of ``clingo.ast.parse_string``: it refuses every
statement that is not a fact or a rule over the vocabulary (a directive,
``#const``, a part, a theory atom, an external function, an unknown predicate),
at its line, and makes of each rule a ``_Stmt`` (``_analyse_rule``): its head
and body patterns, its body predicates, and whether its size can be bounded.

clingo's Python AST reads every attribute through a C call, and a rule is looked
at several times, so each node is read into Python once (``_Node``), through
clingo's C API directly where its binding is as expected (``_Node.read``:
BENCHMARKS.md, "A scenario's rules read through clingo's C API").
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache
from typing import Any

import clingo.ast as cast
from clingo import Symbol, SymbolType

from assistant.core.resources import data_dir
from assistant.world.scenario.terms import _closed, _Const, _Term, _term
from assistant.world.scenario.vocabulary import _ONLY, _VOCABULARY_TEXT, VOCABULARY, Signature


@dataclass(frozen=True)
class _AtomPat:
    name: str
    args: tuple[_Term, ...]

    @property
    def sig(self) -> Signature:
        return (self.name, len(self.args))


@dataclass(frozen=True)
class _Lit:
    """A body literal that can be checked once its variables are bound."""

    positive: bool
    atom: _AtomPat | None = None
    compare: tuple[Any, _Term, _Term] | None = None


@dataclass
class _Stmt:
    """A rule (or a fact clingo's parser had to read) of the scenario."""

    line: int
    end_line: int
    heads: tuple[_AtomPat, ...]
    body: tuple[_Lit, ...]
    body_sigs: frozenset[Signature]
    normal: bool  # one head atom (or none), only atoms and comparisons in the body
    bounded: bool  # normal, every variable bound by a body atom, no body pools/intervals
    head_factor: int  # atoms per instance (head intervals and pools)
    pos_body: tuple[tuple[Signature, frozenset[str]], ...]  # (signature, its variables)
    ground_key: str | None  # a fact whose atom prints as this string


#: The (children, attributes) names of each type of clingo AST node.
_KEYS: dict[Any, tuple[list[str], list[str]]] = {}


class _Node:
    """A statement's clingo AST node read once into Python: its type, its
    attributes (locations left out) and its children, the same names as the
    node's. clingo's Python AST reads every attribute through a C call (several
    microseconds each), and a rule is looked at several times (its predicates,
    variables, patterns); this way each attribute is read from clingo once."""

    __slots__ = ("_source", "ast_type", "child_keys", "_attrs")

    def __init__(self, node: Any) -> None:
        self._source = node
        kind = self.ast_type = node.ast_type
        keys = _KEYS.get(kind)
        if keys is None:  # the same for every node of a type
            names = node.keys()  # noqa: SIM118 (a clingo AST node is not iterable)
            keys = _KEYS[kind] = (node.child_keys, [k for k in names if k != "location"])
        self.child_keys: list[str] = keys[0]
        attrs: dict[str, Any] = {}
        for key in keys[1]:
            value = getattr(node, key)
            if isinstance(value, cast.AST):
                value = _Node(value)
            elif isinstance(value, cast.ASTSequence):
                value = [_Node(item) for item in value]
            attrs[key] = value
        self._attrs = attrs

    def __getattr__(self, key: str) -> Any:
        try:
            return self._attrs[key]
        except KeyError:
            raise AttributeError(key) from None

    def __str__(self) -> str:
        return str(self._source)

    @staticmethod
    def read(node: Any) -> _Node:
        """``_Node(node)``, its attributes read through clingo's C API directly
        (``clingo.ast``'s functions, called as its ``AST.__getattr__`` calls them,
        without the three calls and buffers a read costs there): a third of the
        time. Where the binding is not as expected, ``_Node(node)``."""
        global _C_AST
        if _C_AST:
            try:
                return _CReader().node(node)
            except (AttributeError, TypeError, ImportError, KeyError, RuntimeError):
                _C_AST = False
        return _Node(node)


#: The node a C pointer got from clingo points to (clingo's ``AST`` owns it).
_wrap: Callable[[Any], Any] = cast.AST

#: Whether ``_Node.read`` reads through clingo's C API (until its binding is not as expected).
_C_AST = True


class _CReader:
    """``_Node.read``'s reading of a node and its children, with the result
    buffers made once."""

    #: Of each type of node: (name, attribute id, attribute type) of its attributes.
    kinds: dict[int, tuple[Any, list[tuple[str, int, int]], list[str]]] = {}

    def __init__(self) -> None:
        from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

        self.ffi, self.lib = _ffi, _lib
        self.number = _ffi.new("int*")
        self.kind = _ffi.new("clingo_ast_type_t*")
        self.string = _ffi.new("char**")
        self.symbol = _ffi.new("clingo_symbol_t*")
        self.child = _ffi.new("clingo_ast_t**")
        self.size = _ffi.new("size_t*")
        self.type = _ffi.new("clingo_ast_attribute_type_t*")

    def _kind(self, node: Any) -> tuple[Any, list[tuple[str, int, int]], list[str]]:
        lib = self.lib
        if not lib.clingo_ast_get_type(node._rep, self.kind):
            raise RuntimeError("clingo_ast_get_type")
        found = self.kinds.get(self.kind[0])
        if found is None:
            names = node.keys()  # noqa: SIM118 (a clingo AST node is not iterable)
            attrs = []
            for name in names:
                if name == "location":
                    continue
                attr = cast._attribute_names[name]
                if not lib.clingo_ast_attribute_type(node._rep, attr, self.type):
                    raise RuntimeError("clingo_ast_attribute_type")
                attrs.append((name, attr, self.type[0]))
            found = self.kinds[self.kind[0]] = (node.ast_type, attrs, node.child_keys)
        return found

    def node(self, node: Any) -> _Node:
        lib, ffi, rep, wrap = self.lib, self.ffi, node._rep, _wrap
        kind, attrs, child_keys = self._kind(node)
        values: dict[str, Any] = {}
        for name, attr, type_ in attrs:
            if type_ == lib.clingo_ast_attribute_type_number:
                ok = lib.clingo_ast_attribute_get_number(rep, attr, self.number)
                value: Any = self.number[0]
            elif type_ == lib.clingo_ast_attribute_type_string:
                ok = lib.clingo_ast_attribute_get_string(rep, attr, self.string)
                value = ffi.string(self.string[0]).decode()
            elif type_ == lib.clingo_ast_attribute_type_symbol:
                ok = lib.clingo_ast_attribute_get_symbol(rep, attr, self.symbol)
                value = Symbol(self.symbol[0])  # type: ignore[no-untyped-call]
            elif type_ == lib.clingo_ast_attribute_type_ast:
                ok = lib.clingo_ast_attribute_get_ast(rep, attr, self.child)
                value = self.node(wrap(self.child[0])) if ok else None
            elif type_ == lib.clingo_ast_attribute_type_optional_ast:
                ok = lib.clingo_ast_attribute_get_optional_ast(rep, attr, self.child)
                child = self.child[0]  # (only when ``ok``: else what an earlier read left)
                value = None if not ok or child == ffi.NULL else self.node(wrap(child))
            elif type_ == lib.clingo_ast_attribute_type_ast_array:
                ok = lib.clingo_ast_attribute_size_ast_array(rep, attr, self.size)
                value = []
                for i in range(self.size[0] if ok else 0):
                    if not lib.clingo_ast_attribute_get_ast_at(rep, attr, i, self.child):
                        raise RuntimeError("clingo_ast_attribute_get_ast_at")
                    value.append(self.node(wrap(self.child[0])))
            else:  # a string array (no rule has one): as clingo reads it
                ok, value = True, getattr(node, name)
            if not ok:
                raise RuntimeError(f"reading {name}")
            values[name] = value
        out = object.__new__(_Node)
        out._source = node
        out.ast_type = kind
        out.child_keys = child_keys
        out._attrs = values
        return out


def _children(node: _Node) -> Iterator[_Node]:
    for key in node.child_keys:
        value = getattr(node, key)
        if value is None:
            continue
        if isinstance(value, _Node):
            yield value
        else:
            yield from value


def _walk(node: Any) -> Iterator[Any]:
    stack = [node]
    while stack:
        current = stack.pop()
        yield current
        stack.extend(_children(current))


def _atom_sigs(symbol: Any) -> Iterator[tuple[str, int, Any]]:
    """(name, arity, Function node) of a SymbolicAtom's term; name "-p" if negated."""
    kind = symbol.ast_type
    if kind == cast.ASTType.Pool:
        for alternative in symbol.arguments:
            yield from _atom_sigs(alternative)
    elif kind == cast.ASTType.UnaryOperation:
        for name, arity, fun in _atom_sigs(symbol.argument):
            yield "-" + name, arity, fun
    elif kind == cast.ASTType.Function:
        yield symbol.name, len(symbol.arguments), symbol
    elif kind == cast.ASTType.SymbolicTerm and symbol.symbol.type == SymbolType.Function:
        yield symbol.symbol.name, len(symbol.symbol.arguments), None
    else:
        yield "?", 0, None


def _variables(node: Any) -> set[str]:
    return {n.name for n in _walk(node) if n.ast_type == cast.ASTType.Variable and n.name != "_"}


def _binding_vars(node: Any) -> set[str]:
    """Variables a positive body atom binds: reached through function arguments only."""
    found: set[str] = set()
    stack = [node]
    while stack:
        current = stack.pop()
        kind = current.ast_type
        if kind == cast.ASTType.Variable:
            found.add(current.name)
        elif kind == cast.ASTType.Function and not current.external:
            stack.extend(current.arguments)
    return found


def _expansion(node: Any) -> int | None:
    """How many atoms a head term stands for (intervals, pools); None if unknown."""
    total = 1
    for sub in _walk(node):
        if sub.ast_type == cast.ASTType.Interval:
            low, high = _term(sub.left), _term(sub.right)
            if not (isinstance(low, _Const) and isinstance(high, _Const)):
                return None
            if low.value.type != SymbolType.Number or high.value.type != SymbolType.Number:
                return None
            total *= max(0, high.value.number - low.value.number + 1)
        elif sub.ast_type == cast.ASTType.Pool:
            total *= len(sub.arguments)
    return total


# clingo 5.8 reports comments as statements (5.7 does not: a fact line inside a
# block comment is then taken for a fact by the index, never by clingo).
_COMMENT = getattr(cast.ASTType, "Comment", None)

_DIRECTIVES = {
    cast.ASTType.Script: "#script",
    cast.ASTType.External: "#external",
    cast.ASTType.ShowSignature: "#show",
    cast.ASTType.ShowTerm: "#show",
    cast.ASTType.Minimize: "an optimization statement",
    cast.ASTType.Edge: "#edge",
    cast.ASTType.Heuristic: "#heuristic",
    cast.ASTType.ProjectAtom: "#project",
    cast.ASTType.ProjectSignature: "#project",
    cast.ASTType.Defined: "#defined",
    cast.ASTType.TheoryDefinition: "#theory",
}


@cache
def _encoding_parameters() -> frozenset[str]:
    """The parameters of the encodings' program parts (``r`` of ``#program order(r).``)."""
    found: set[str] = set()
    for path in sorted(data_dir("encodings").glob("*.lp")):
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"^#program\s+\w+\s*\(([^)]*)\)\s*\.", text, re.M):
            found.update(p.strip() for p in m.group(1).split(",") if p.strip())
    return frozenset(found)


def _const_problem(name: str) -> str:
    """Why ``#const name=...`` is refused: a scenario is data, it may not change
    a constant of the encodings (a part parameter above all: ``#const r=99.``
    would make every order the 99th, and the authority rules look elsewhere)."""
    if name in _encoding_parameters():
        why = f"{name} is a parameter of the encodings' program parts"
    else:
        why = "a scenario is data and may not set the encodings' constants"
    return f"#const {name} is not allowed ({why}): {_ONLY}"


class _Reader:
    """The callback of ``clingo.ast.parse_string``: statements and problems."""

    def __init__(self) -> None:
        self.stmts: list[_Stmt] = []
        self.problems: list[tuple[int, str]] = []
        self.spans: list[tuple[int, int]] = []  # multi-line statements (and comments)

    def __call__(self, node: Any) -> None:
        begin, end = node.location.begin.line, node.location.end.line
        if end > begin:
            self.spans.append((begin, end))
        kind = node.ast_type
        if kind == _COMMENT:
            return
        if kind == cast.ASTType.Program:
            if node.name != "base" or len(node.parameters) > 0:
                self.problems.append((begin, f"#program {node.name} is not allowed: {_ONLY}"))
            return
        if kind == cast.ASTType.Definition:  # #const: it would rewrite the encodings
            self.problems.append((begin, _const_problem(str(node.name))))
            return
        if kind != cast.ASTType.Rule:
            what = _DIRECTIVES.get(kind, str(kind).rsplit(".", 1)[-1])
            self.problems.append((begin, f"{what} is not allowed: {_ONLY}"))
            return
        self._rule(node, begin, end)

    def _rule(self, node: Any, begin: int, end: int) -> None:
        node = _Node.read(node)
        for sub in _walk(node):
            kind = sub.ast_type
            if kind == cast.ASTType.TheoryAtom:
                self.problems.append((begin, f"theory atoms (&...) are not allowed: {_ONLY}"))
                return
            if kind == cast.ASTType.Function and sub.external:
                self.problems.append(
                    (begin, f"@{sub.name}(...) needs a #script, which is not allowed: {_ONLY}")
                )
                return
            if kind == cast.ASTType.SymbolicAtom:
                for name, arity, _ in _atom_sigs(sub.symbol):
                    if (name, arity) not in VOCABULARY:
                        shown = name if name != "?" else str(sub.symbol)
                        self.problems.append(
                            (
                                begin,
                                f"unknown predicate {shown}/{arity} "
                                f"(the vocabulary is {_VOCABULARY_TEXT})",
                            )
                        )
                        return
        self.stmts.append(_analyse_rule(node, begin, end))


def _analyse_rule(node: Any, begin: int, end: int) -> _Stmt:
    head = node.head
    heads: list[_AtomPat] = []
    for sub in _walk(head):
        if sub.ast_type == cast.ASTType.SymbolicAtom:
            for name, _arity, fun in _atom_sigs(sub.symbol):
                args = tuple(_term(a) for a in fun.arguments) if fun is not None else ()
                heads.append(_AtomPat(name, args))
    plain_head = head.ast_type == cast.ASTType.Literal and head.sign == cast.Sign.NoSign
    constraint = plain_head and head.atom.ast_type == cast.ASTType.BooleanConstant
    normal = plain_head and (constraint or head.atom.ast_type == cast.ASTType.SymbolicAtom)

    body: list[_Lit] = []
    body_sigs: set[Signature] = set()
    pos_body: list[tuple[Signature, frozenset[str]]] = []
    bound: set[str] = set()
    simple_body = True
    for lit in node.body:
        for sub in _walk(lit):
            if sub.ast_type == cast.ASTType.SymbolicAtom:
                body_sigs.update((n, a) for n, a, _ in _atom_sigs(sub.symbol))
        if lit.ast_type != cast.ASTType.Literal:
            simple_body = False  # conditional literal
            continue
        atom = lit.atom
        positive = lit.sign != cast.Sign.Negation  # the literal holds when the atom does
        binds = lit.sign == cast.Sign.NoSign
        if any(s.ast_type in (cast.ASTType.Interval, cast.ASTType.Pool) for s in _walk(atom)):
            simple_body = False
        if atom.ast_type == cast.ASTType.SymbolicAtom:
            sigs = list(_atom_sigs(atom.symbol))
            if len(sigs) != 1 or sigs[0][2] is None or sigs[0][0].startswith("-"):
                simple_body = False
                continue
            name, arity, fun = sigs[0]
            pattern = _AtomPat(name, tuple(_term(a) for a in fun.arguments))
            body.append(_Lit(positive, atom=pattern))
            if binds:
                bound |= _binding_vars(fun)
                names = _variables(fun)
                if any(v.ast_type == cast.ASTType.Variable and v.name == "_" for v in _walk(fun)):
                    names.add(f"_{len(pos_body)}")  # anonymous: new at this atom
                pos_body.append(((name, arity), frozenset(names)))
        elif atom.ast_type == cast.ASTType.Comparison:
            if len(atom.guards) == 1:
                guard = atom.guards[0]
                compare = (guard.comparison, _term(atom.term), _term(guard.term))
                body.append(_Lit(positive, compare=compare))
        elif atom.ast_type != cast.ASTType.BooleanConstant:
            simple_body = False  # aggregate
    factor = _expansion(head) if normal and not constraint else 1
    bounded = normal and simple_body and factor is not None and _variables(node) <= bound
    ground_key: str | None = None
    fact = len(node.body) == 0 and normal and not constraint and len(heads) == 1
    if fact and all(_closed(a) for a in heads[0].args):
        ground_key = str(head.atom.symbol)
    return _Stmt(
        line=begin,
        end_line=end,
        heads=tuple(heads),
        body=tuple(body),
        body_sigs=frozenset(body_sigs),
        normal=normal,
        bounded=bounded,
        head_factor=factor if factor is not None else 1,
        pos_body=tuple(pos_body),
        ground_key=ground_key,
    )
