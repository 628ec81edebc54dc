"""How a rule is evaluated for one shape of call: ``solve``, then compiled (``_Plan``).

A rule is evaluated for a shape of call (which head arguments are unbound) by
a ``_Plan``: through ``solve``, the interpreter of a rule's body, at first;
compiled to Python once it is used often (``_Compiler``, after ``_HOT`` runs),
with the same literals in the same order (``tests/test_match.py`` checks that
both find the same, in the same order).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from functools import lru_cache
from types import CodeType
from typing import TYPE_CHECKING, Any

from assistant.core.values import ANY, Atom, Value, arithmetic
from assistant.explain.unify import (
    Binding,
    _fits,
    _ready,
    call_pattern,
    compare,
    evaluate,
    ground,
    unify,
    unify_head,
    variables,
)
from assistant.world.rules import Body, Cmp, Const, Fn, Lit, Program, Rule, Term, Var

if TYPE_CHECKING:
    from assistant.explain.match import Evaluator


def solve(body: list[Body], b: Binding, ev: Evaluator) -> Iterator[Binding]:
    """Every extension of ``b`` under which all of ``body`` holds."""
    if not body:
        yield b
        return
    i = max(range(len(body)), key=lambda k: _ready(body[k], b))
    lit = body[i]
    if _ready(lit, b) < 0:
        return
    rest = body[:i] + body[i + 1 :]
    if isinstance(lit, Cmp):
        left, right = evaluate(lit.left, b), evaluate(lit.right, b)
        if left is not None and right is not None:
            if compare(lit.op, left, right):
                yield from solve(rest, b, ev)
            return
        nb = dict(b)
        if (left is None and right is not None and unify(lit.left, right, nb)) or (
            right is None and left is not None and unify(lit.right, left, nb)
        ):
            yield from solve(rest, nb, ev)
        return
    call = call_pattern(lit.atom, b)
    if lit.negated:
        if not ev.holds(call):
            yield from solve(rest, b, ev)
        return
    for atom in list(ev.answers(call)):
        nb = dict(b)
        if unify(lit.atom, atom, nb):
            yield from solve(rest, nb, ev)


#: ``run(pattern, evaluator, found, emit)`` of a compiled rule: see ``_Plan``.
Run = Callable[[Atom, "Evaluator", "set[Atom] | None", "Callable[[Binding], bool] | None"], bool]
#: A ground instance's premises: the atoms of its positive body literals and of
#: its negated ones whose variables are all bound, each in the order written.
Premises = tuple[tuple[Atom, ...], tuple[Atom, ...]]
#: ``each(pattern, evaluator, out, limit)`` of a rule: see ``_Plan``.
Each = Callable[[Atom, "Evaluator", "list[Premises]", int], bool]


class _Plan:
    """A rule made ready for one shape of call (which arguments of the head are
    ``ANY``).

    ``run(pattern, ev, found, emit)`` enumerates the ground instances of the
    rule's body with the head unified with ``pattern``; for each, it adds the
    head to ``found`` (when ``found`` is a set, and the head matches
    ``pattern``) or calls ``emit`` with the binding (which returns ``True`` to
    stop; ``run`` then returns ``True``).

    The first runs go through ``solve``.  A plan run ``_HOT`` times is compiled,
    when the evaluator allows it (``Evaluator.may_compile``: a few plans per
    explanation, so that no one explanation pays for compiling them all)
    (``_Compiler``): Python code that takes the body literals in the order
    ``solve`` takes them (by ``_ready``, which depends only on which variables
    are bound, which the shape fixes), each variable a local, and makes the
    same calls of the evaluator in the same order; ``source`` is that code.
    Compiling a rule costs about as much as a few runs through ``solve``; a
    compiled run is several times faster (no choice of literals, no copies of
    bindings, no generators).

    ``each(pattern, ev, out, limit)`` is what ``instances`` needs: for each
    ground instance (the head unified with ``pattern``, which it must equal), the
    instance's premises appended to ``out``, until there are ``limit``
    (``each`` then returns ``True``); compiled the same way once used often
    (``each_source``), building the premises from its locals.
    """

    __slots__ = (
        "program",
        "rule",
        "shape",
        "run",
        "source",
        "uses",
        "each",
        "each_source",
        "each_uses",
    )

    def __init__(self, program: Program, rule: Rule, shape: tuple[bool, ...]) -> None:
        self.program = program
        self.rule = rule
        self.shape = shape
        self.run: Run = self._solve
        self.source: str | None = None
        self.uses = 0
        self.each: Each = self._each
        self.each_source: str | None = None
        self.each_uses = 0

    def _each(self, pattern: Atom, ev: Evaluator, out: list[Premises], limit: int) -> bool:
        self.each_uses += 1
        if self.each_uses >= _HOT and ev.may_compile():
            compiler = _Compiler(self.program, self.rule, self.shape, premises=True)
            self.each, self.each_source = compiler.compile()  # type: ignore[assignment]
            return self.each(pattern, ev, out, limit)
        rule = self.rule

        def emit(full: Binding) -> bool:
            if evaluate(rule.head, full) != pattern:
                return False
            out.append(premises(rule, full))
            return len(out) >= limit

        return self._interpret(pattern, ev, None, emit)

    def _solve(
        self,
        pattern: Atom,
        ev: Evaluator,
        found: set[Atom] | None,
        emit: Callable[[Binding], bool] | None,
    ) -> bool:
        self.uses += 1
        if self.uses >= _HOT and ev.may_compile():
            self.run, self.source = _Compiler(self.program, self.rule, self.shape).compile()
            return self.run(pattern, ev, found, emit)
        return self._interpret(pattern, ev, found, emit)

    def _interpret(
        self,
        pattern: Atom,
        ev: Evaluator,
        found: set[Atom] | None,
        emit: Callable[[Binding], bool] | None,
    ) -> bool:
        """``run`` through ``solve``."""
        rule = self.rule
        b: Binding = {}
        if not unify_head(rule.head, pattern, b):
            return False
        for full in solve(list(rule.body), b, ev):
            if found is not None:
                head = evaluate(rule.head, full)
                if isinstance(head, tuple) and _fits(pattern, head):
                    found.add(head)
            elif emit is not None and emit(dict(full)):
                return True
        return False


#: A derived predicate is read from the answer set once it has been asked about
#: this many times as often with ground atoms as with unbound arguments
#: (``Evaluator.ground_holds``): a ground look-up of the oracle costs a few calls
#: into clingo, reading an atom about as much, a look-up in the table read far less.
GROUND_READS = 4


#: Runs of a plan after which it is compiled.
_HOT = 2

#: Plans by (program, rule, shape) identity (the objects are kept in the plan,
#: so that an id is not reused while it is cached).
_PLANS: dict[tuple[int, int, tuple[bool, ...]], _Plan] = {}


def plan(program: Program, rule: Rule, shape: tuple[bool, ...]) -> _Plan:
    """``rule`` of ``program`` for calls whose ``ANY`` arguments are those
    ``shape`` marks (one plan per process)."""
    key = (id(program), id(rule), shape)
    found = _PLANS.get(key)
    if found is None or found.rule is not rule or found.program is not program:
        found = _PLANS[key] = _Plan(program, rule, shape)
    return found


def _fn(name: str, *args: Value | None) -> Value | None:
    """A function term, ``None`` when an argument is."""
    return None if any(a is None for a in args) else (name, *args)


def _op(op: str, left: Value | None, right: Value | None) -> int | None:
    """Arithmetic as ``evaluate`` does it (``None`` unless both are integers)."""
    if not isinstance(left, int) or not isinstance(right, int):
        return None
    return arithmetic(op, left, right)


def _any(value: Value | None) -> Value:
    return ANY if value is None else value


@lru_cache(maxsize=4096)
def _code(source: str, name: str) -> CodeType:
    """A plan's source compiled, once a process: every explainer of the same
    encodings makes the same plans (their constants are passed apart, ``_k``)."""
    return compile(source, name, "exec")


class _Compiler:
    """Writes the code of a ``_Plan``."""

    def __init__(
        self, program: Program, rule: Rule, shape: tuple[bool, ...], premises: bool = False
    ) -> None:
        self.program = program
        self.rule = rule
        self.shape = shape
        #: Whether the code is ``_Plan.each`` (else ``_Plan.run``).
        self.premises = premises
        self.lines: list[str] = []
        self.depth = 1
        self.loops = 0  # loops open around the code being written
        self.consts: list[Any] = []
        self.local: dict[str, str] = {}  # variable -> its Python local
        self.order: list[str] = []  # variables in the order they are bound
        self.temp = 0

    # -------------------------------------------------------- writing

    def put(self, line: str) -> None:
        self.lines.append("    " * self.depth + line)

    def open(self, line: str) -> None:
        self.put(line)
        self.depth += 1

    def fresh(self, prefix: str) -> str:
        self.temp += 1
        return f"{prefix}{self.temp}"

    def const(self, value: Any) -> str:
        if type(value) is int:
            return repr(value)
        self.consts.append(value)
        return f"_k[{len(self.consts) - 1}]"

    def fail(self) -> str:
        """What a failed check does: the next candidate, or no instance at all."""
        return "continue" if self.loops else "return False"

    def bind(self, name: str) -> str:
        local = self.local[name] = f"v{len(self.local)}"
        self.order.append(name)
        return local

    # -------------------------------------------------------- terms

    def expr(self, term: Term) -> tuple[str, bool]:
        """Code for the value of a term whose variables are bound; and whether it
        may be ``None`` (arithmetic on something else than integers)."""
        if isinstance(term, Var):
            return self.local[term.name], False
        if isinstance(term, Const):
            return self.const(term.value), False
        if isinstance(term, Fn):
            parts = [self.expr(a) for a in term.args]
            codes = ", ".join(code for code, _ in parts)
            if any(maybe for _, maybe in parts):
                return f"_fn({term.name!r}, {codes})", True
            return f"({term.name!r}, {codes},)" if parts else f"({term.name!r},)", False
        left, _ = self.expr(term.left)
        right, _ = self.expr(term.right)
        return f"_op({term.op!r}, {left}, {right})", True

    def is_bound(self, term: Term | Body) -> bool:
        return variables(term) <= self.local.keys()

    def match(self, term: Term, value: str) -> None:
        """Unify ``term`` with the value in ``value`` (code), as ``unify`` does:
        bind its unbound variables, or fail."""
        if isinstance(term, Var) and term.name not in self.local:
            self.put(f"{self.bind(term.name)} = {value}")
        elif self.is_bound(term):
            code, _ = self.expr(term)
            self.put(f"if {value} != {code}: {self.fail()}")
        else:
            # A function or arithmetic with unbound variables: ``unify`` itself,
            # over the variables bound so far.
            known = ", ".join(f"{n!r}: {self.local[n]}" for n in self.order)
            scratch = self.fresh("_d")
            self.put(f"{scratch} = {{{known}}}")
            self.put(f"if not unify({self.const(term)}, {value}, {scratch}): {self.fail()}")
            for name in sorted(variables(term) - self.local.keys()):
                self.put(f"{self.bind(name)} = {scratch}[{name!r}]")

    # -------------------------------------------------------- the rule

    def compile(self) -> tuple[Run, str]:
        """The code of the plan, compiled; and its source."""
        rule = self.rule
        for k, (term, open_) in enumerate(zip(rule.head.args, self.shape)):
            if not open_:
                self.match(term, f"p[{k + 1}]")
        body = list(rule.body)
        while body:
            bound: dict[str, Value] = dict.fromkeys(self.local, 0)  # only the names count
            i = max(range(len(body)), key=lambda k: _ready(body[k], bound))
            lit = body.pop(i)
            if _ready(lit, bound) < 0:
                self.put("pass")
                break  # as ``solve``: no instance from here
            if isinstance(lit, Cmp):
                self.comparison(lit)
            elif lit.negated:
                self.negative(lit)
            else:
                self.positive(lit)
        else:
            self.leaf()
        self.depth = 1
        self.put("return False")
        namespace: dict[str, Any] = {
            "ANY": ANY,
            "unify": unify,
            "compare": compare,
            "_fits": _fits,
            "_fn": _fn,
            "_op": _op,
            "_any": _any,
            "_k": self.consts,
        }
        namespace["_must"] = _must
        head = "def run(p, ev, out, limit):" if self.premises else "def run(p, ev, found, emit):"
        source = head + "\n" + "\n".join(self.lines) + "\n"
        exec(_code(source, f"<plan {rule.where}>"), namespace)
        run: Run = namespace["run"]
        return run, source

    def comparison(self, lit: Cmp) -> None:
        if self.is_bound(lit):
            left, left_none = self.expr(lit.left)
            right, right_none = self.expr(lit.right)
            a, b = self.fresh("_l"), self.fresh("_r")
            self.put(f"{a} = {left}")
            self.put(f"{b} = {right}")
            guard = " and ".join(
                f"{x} is not None" for x, maybe in ((a, left_none), (b, right_none)) if maybe
            )
            if lit.op in ("=", "!="):
                test = f"{a} {'==' if lit.op == '=' else '!='} {b}"
            else:
                python = {"<": "<", "<=": "<=", ">": ">", ">=": ">="}[lit.op]
                test = (
                    f"({a} {python} {b} if type({a}) is int and type({b}) is int "
                    f"else compare({lit.op!r}, {a}, {b}))"
                )
            self.open(f"if {guard + ' and ' if guard else ''}{test}:")
            return
        # ``X = term`` with ``term`` bound (``_ready`` 90): binds X.
        if isinstance(lit.left, Var) and lit.left.name not in self.local:
            var, other = lit.left, lit.right
        else:
            assert isinstance(lit.right, Var)
            var, other = lit.right, lit.left
        code, maybe = self.expr(other)
        local = self.bind(var.name)
        self.put(f"{local} = {code}")
        if maybe:
            self.open(f"if {local} is not None:")

    def call(self, atom: Fn, negated: bool) -> tuple[str, list[int], bool]:
        """Code for the call pattern of a body atom; the positions it leaves
        ``ANY`` (its arguments with unbound variables); and whether another may
        be ``ANY`` too.  For a positive literal an argument that may be ``None``
        fails the literal (``unify`` cannot match it); for a negated one it is
        ``ANY`` (as ``call_pattern`` makes it)."""
        args: list[str] = []
        open_: list[int] = []
        maybe_any = False
        for k, term in enumerate(atom.args):
            if not self.is_bound(term):
                args.append("ANY")
                open_.append(k)
                continue
            code, maybe = self.expr(term)
            if maybe and negated:
                code = f"_any({code})"
                maybe_any = True
            elif maybe:
                value = self.fresh("_t")
                self.put(f"{value} = {code}")
                self.open(f"if {value} is not None:")
                code = value
            args.append(code)
        pattern = f"({atom.name!r}, {', '.join(args)},)" if args else f"({atom.name!r},)"
        return pattern, open_, maybe_any

    def negative(self, lit: Lit) -> None:
        pattern, open_, maybe_any = self.call(lit.atom, True)
        if self.program.is_input(lit.atom.name, len(lit.atom.args)):
            self.open(f"if not ev._lookup({pattern}):")
        elif not open_ and not maybe_any:
            self.open(f"if not ev.ground_holds({pattern}):")
        else:
            self.open(f"if not ev.holds({pattern}):")

    def positive(self, lit: Lit) -> None:
        pattern, open_, _ = self.call(lit.atom, False)
        given = self.program.is_input(lit.atom.name, len(lit.atom.args))
        if not open_:
            self.open(f"if ev.{'_lookup' if given else 'ground_holds'}({pattern}):")
            return
        answer = self.fresh("_a")
        if given:
            self.open(f"for {answer} in ev._lookup({pattern}):")
        else:
            self.open(f"for {answer} in list(ev.answers({pattern})):")
        self.loops += 1
        for k in open_:
            self.match(lit.atom.args[k], f"{answer}[{k + 1}]")

    def leaf(self) -> None:
        if self.premises:
            self.leaf_premises()
            return
        head = self.rule.head
        binding = ", ".join(f"{n!r}: {self.local[n]}" for n in self.order)
        if not self.is_bound(head):  # no head to add (``evaluate`` gives None)
            self.open(f"if found is None and emit({{{binding}}}):")
            self.put("return True")
            return
        code, maybe = self.expr(head)
        simple = all(isinstance(t, (Var, Const)) for t in head.args)
        self.open("if found is not None:")
        if simple:
            self.put(f"found.add({code})")
        else:
            self.put(f"_h = {code}")
            self.put(f"if {'_h is not None and ' if maybe else ''}_fits(p, _h): found.add(_h)")
        self.depth -= 1
        self.open(f"elif emit({{{binding}}}):")
        self.put("return True")
        self.depth -= 1

    def leaf_premises(self) -> None:
        """The end of ``_Plan.each``: the instance's premises, as ``premises``
        makes them (the head checked against the pattern where unifying it did
        not already make them equal)."""
        head = self.rule.head
        if not all(isinstance(t, (Var, Const)) for t in head.args):
            code, _ = self.expr(head)
            self.open(f"if {code} == p:")
        pos: list[str] = []
        neg: list[str] = []
        for lit in self.rule.body:
            if not isinstance(lit, Lit):
                continue
            if lit.negated and not self.is_bound(lit.atom):
                continue
            code, maybe = self.expr(lit.atom)
            (neg if lit.negated else pos).append(f"_must({code})" if maybe else code)
        self.put(
            f"out.append((({''.join(c + ', ' for c in pos)}), ({''.join(c + ', ' for c in neg)})))"
        )
        self.put("if len(out) >= limit: return True")


def _must(value: Value | None) -> Atom:
    """A premise's atom (``ground``'s error when an argument has no value)."""
    if not isinstance(value, tuple):
        raise ValueError("unbound variable in a premise")
    return value


def premises(rule: Rule, full: Mapping[str, Value]) -> Premises:
    """The premises of the instance of ``rule`` under ``full``: the atoms of its
    positive body literals, and of its negated ones whose variables ``full``
    binds, each in the order written."""
    pos = tuple(
        ground(lit.atom, full) for lit in rule.body if isinstance(lit, Lit) and not lit.negated
    )
    neg = tuple(
        ground(lit.atom, full)
        for lit in rule.body
        if isinstance(lit, Lit) and lit.negated and not variables(lit) - full.keys()
    )
    return pos, neg
