"""Ground instances of a rule against an answer set, found top-down and on demand.

This is what makes explanations cheap: nothing extra is grounded or solved.
Given an atom that holds, ``instances`` finds the ground instances of a rule
whose head is that atom and whose body holds in the model; given one that does
not, ``failures`` finds, for each way the rule could have derived it, the first
body condition that fails.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

from clingo import Function, Number, Symbol, SymbolType

from .reason import Model
from .rules import Body, Cmp, Const, Fn, Lit, Rule, Term, Var

Binding = dict[str, Symbol]


# ------------------------------------------------------------ evaluation


def evaluate(term: Term, b: Mapping[str, Symbol]) -> Symbol | None:
    """The value of ``term`` under ``b``; ``None`` while a variable is unbound."""
    if isinstance(term, Const):
        return term.value
    if isinstance(term, Var):
        return b.get(term.name)
    if isinstance(term, Fn):
        args = [evaluate(a, b) for a in term.args]
        if any(a is None for a in args):
            return None
        return Function(term.name, args)  # type: ignore[arg-type]
    left, right = evaluate(term.left, b), evaluate(term.right, b)
    if left is None or right is None:
        return None
    if left.type != SymbolType.Number or right.type != SymbolType.Number:
        return None
    x, y = left.number, right.number
    if term.op == "+":
        return Number(x + y)
    if term.op == "-":
        return Number(x - y)
    if term.op == "*":
        return Number(x * y)
    if y == 0:
        return None
    if term.op == "/":
        return Number(int(x / y))
    return Number(x - y * int(x / y))


def variables(term: Term | Body) -> set[str]:
    """The names of the variables in a term or literal."""
    if isinstance(term, Var):
        return {term.name}
    if isinstance(term, Const):
        return set()
    if isinstance(term, Fn):
        return set().union(*(variables(a) for a in term.args)) if term.args else set()
    if isinstance(term, Lit):
        return variables(term.atom)
    return variables(term.left) | variables(term.right)


def unify(term: Term, value: Symbol, b: Binding) -> bool:
    """Extend ``b`` so that ``term`` equals ``value``; ``False`` if it cannot."""
    if isinstance(term, Var):
        bound = b.get(term.name)
        if bound is None:
            b[term.name] = value
            return True
        return bound == value
    if isinstance(term, Const):
        return term.value == value
    if isinstance(term, Fn):
        if value.type != SymbolType.Function or value.name != term.name:
            return False
        if len(value.arguments) != len(term.args):
            return False
        return all(unify(t, v, b) for t, v in zip(term.args, value.arguments))
    known = evaluate(term, b)
    if known is not None:
        return known == value
    # Solve ``X + c = v`` / ``X - c = v`` / ``c + X = v`` for one unbound X.
    if value.type != SymbolType.Number or term.op not in "+-":
        return False
    left, right = evaluate(term.left, b), evaluate(term.right, b)
    if left is None and right is not None and right.type == SymbolType.Number:
        x = value.number - right.number if term.op == "+" else value.number + right.number
        return unify(term.left, Number(x), b)
    if right is None and left is not None and left.type == SymbolType.Number:
        x = value.number - left.number if term.op == "+" else left.number - value.number
        return unify(term.right, Number(x), b)
    return False


def compare(op: str, x: Symbol, y: Symbol) -> bool:
    """Clingo's comparison of two symbols (a total order)."""
    if op == "=":
        return x == y
    if op == "!=":
        return x != y
    if op == "<":
        return x < y
    if op == "<=":
        return x <= y
    if op == ">":
        return x > y
    return x >= y


# ------------------------------------------------------------ the model index


class Index:
    """Atoms of a model by predicate and by the value of one argument."""

    def __init__(self, model: Model) -> None:
        self.model = model
        self._by_arg: dict[tuple[str, int, int], dict[Symbol, list[Symbol]]] = {}

    def holds(self, atom: Symbol) -> bool:
        return atom in self.model.atoms

    def candidates(self, pattern: Fn, b: Binding) -> list[Symbol]:
        """Atoms that may match ``pattern``: narrowed by its most selective bound argument."""
        arity = len(pattern.args)
        best: list[Symbol] | None = None
        for pos, arg in enumerate(pattern.args):
            value = evaluate(arg, b)
            if value is None:
                continue
            key = (pattern.name, arity, pos)
            table = self._by_arg.get(key)
            if table is None:
                table = {}
                for atom in self.model.of(pattern.name, arity):
                    table.setdefault(atom.arguments[pos], []).append(atom)
                self._by_arg[key] = table
            found = table.get(value, [])
            if best is None or len(found) < len(best):
                best = found
            if not best:
                return []
        return self.model.of(pattern.name, arity) if best is None else best


# ------------------------------------------------------------ matching


def _ready(lit: Body, b: Binding) -> int:
    """How eager we are to take ``lit`` next (higher first; -1: not yet)."""
    if isinstance(lit, Cmp):
        unbound = (variables(lit.left) | variables(lit.right)) - b.keys()
        if not unbound:
            return 100
        if lit.op == "=" and isinstance(lit.left, Var) and not variables(lit.right) - b.keys():
            return 90
        if lit.op == "=" and isinstance(lit.right, Var) and not variables(lit.left) - b.keys():
            return 90
        return -1
    free = variables(lit) - b.keys()
    if lit.negated:
        named = {v for v in free if not v.startswith("_")}
        return 80 if not named else -1
    return 50 - len(free)


def solve(body: list[Body], b: Binding, index: Index) -> Iterator[Binding]:
    """Every extension of ``b`` under which all of ``body`` holds in the model."""
    if not body:
        yield b
        return
    order = sorted(range(len(body)), key=lambda i: -_ready(body[i], b))
    i = order[0]
    lit = body[i]
    if _ready(lit, b) < 0:
        return
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                yield from solve(rest, b, index)
            return
        nb = dict(b)
        if (
            left is None
            and right is not None
            and unify(lit.left, right, nb)
            or right is None
            and left is not None
            and unify(lit.right, left, nb)
        ):
            yield from solve(rest, nb, index)
        return
    if lit.negated:
        if not any(True for _ in matches(lit.atom, b, index)):
            yield from solve(rest, b, index)
        return
    for nb in matches(lit.atom, b, index):
        yield from solve(rest, nb, index)


def matches(pattern: Fn, b: Binding, index: Index) -> Iterator[Binding]:
    """Extensions of ``b`` that make ``pattern`` an atom of the model."""
    for atom in index.candidates(pattern, b):
        nb = dict(b)
        if unify(pattern, atom, nb):
            yield nb


def ground(term: Fn, b: Mapping[str, Symbol]) -> Symbol:
    """The atom ``term`` under a complete binding."""
    value = evaluate(term, b)
    if value is None:
        raise ValueError(f"unbound variable in {term}")
    return value


@dataclass(frozen=True)
class Instance:
    """A ground instance of a rule whose body holds."""

    rule: Rule
    binding: Mapping[str, Symbol]
    positive: tuple[Symbol, ...]
    negative: tuple[Symbol, ...]


def instances(rule: Rule, atom: Symbol, index: Index, limit: int = 50) -> Iterator[Instance]:
    """Ground instances of ``rule`` with head ``atom`` whose bodies hold (at most ``limit``)."""
    b: Binding = {}
    if not unify(rule.head, atom, b):
        return
    count = 0
    pending = list(rule.body)
    for full in solve(pending, b, index):
        if evaluate(rule.head, full) != atom:
            continue
        pos = tuple(
            ground(lit.atom, full) for lit in rule.body if isinstance(lit, Lit) and not lit.negated
        )
        neg = tuple(
            ground(lit.atom, full)
            for lit in rule.body
            if isinstance(lit, Lit)
            and lit.negated
            and not any(v.startswith("_") for v in variables(lit))
        )
        yield Instance(rule, dict(full), pos, neg)
        count += 1
        if count >= limit:
            return


@dataclass(frozen=True)
class Failure:
    """Why one way of deriving an atom did not work: the rule, the bindings that
    held so far, and the first body condition that failed under them."""

    rule: Rule
    binding: Mapping[str, Symbol]
    held: tuple[Symbol, ...]
    failed: Body


#: Stands for an argument that is not known in a pattern such as ``rules(1,_,8)``.
ANY = Function("_")


def unify_pattern(head: Fn, atom: Symbol, b: Binding) -> bool:
    """Like ``unify`` for the head of a rule, where an argument ``ANY`` binds nothing."""
    if atom.type != SymbolType.Function or atom.name != head.name:
        return False
    if len(atom.arguments) != len(head.args):
        return False
    return all(v == ANY or unify(t, v, b) for t, v in zip(head.args, atom.arguments))


def failures(rule: Rule, atom: Symbol, index: Index, limit: int = 8) -> Iterator[Failure]:
    """For ``atom`` (which does not hold; it may hold ``ANY``), where each attempt
    of ``rule`` stops."""
    b: Binding = {}
    if not unify_pattern(rule.head, atom, b):
        return
    found: list[Failure] = []
    _fail(list(rule.body), b, (), rule, index, found, limit)
    yield from found


def _fail(
    body: list[Body],
    b: Binding,
    held: tuple[Symbol, ...],
    rule: Rule,
    index: Index,
    out: list[Failure],
    limit: int,
) -> None:
    if len(out) >= limit or not body:
        return
    # Take literals in the order written, except that a literal that cannot be
    # evaluated yet waits for one that binds its variables.
    i = next((k for k, candidate in enumerate(body) if _ready(candidate, b) >= 0), None)
    if i is None:
        out.append(Failure(rule, dict(b), held, body[0]))
        return
    lit = body[i]
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                _fail(rest, b, held, rule, index, out, limit)
            else:
                out.append(Failure(rule, dict(b), held, lit))
            return
        nb = dict(b)
        ok = (left is None and right is not None and unify(lit.left, right, nb)) or (
            right is None and left is not None and unify(lit.right, left, nb)
        )
        if ok:
            _fail(rest, nb, held, rule, index, out, limit)
        else:
            out.append(Failure(rule, dict(b), held, lit))
        return
    if lit.negated:
        if any(True for _ in matches(lit.atom, b, index)):
            out.append(Failure(rule, dict(b), held, lit))
        else:
            _fail(rest, b, held, rule, index, out, limit)
        return
    extended = list(matches(lit.atom, b, index))
    if not extended:
        out.append(Failure(rule, dict(b), held, lit))
        return
    for nb in extended:
        _fail(rest, nb, (*held, ground(lit.atom, nb)), rule, index, out, limit)
        if len(out) >= limit:
            return
