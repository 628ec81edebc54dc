"""The encodings as the grounder is given them, and what is known of them before grounding.

``ENCODINGS`` are the files of ``encodings/``, in order.  ``grounding_text``
is the text of one as the grounder is given it: the same statements, with every
anonymous variable of a body literal made explicit (``_grounding``).
``encodings()`` reads them once (kept on disk: ``assistant.core.cache``) into
``Encodings``: their statements by part, and the rules of the order and step
parts, each a part of its own, with the predicates their positive bodies need
and the head they give (``OrderRule``, ``StepRule``), so that a ground call
takes only the rules that can have an instance (``Encodings.alive``,
``Reasoner._step_parts``).  ``carry_plan()`` is what a new window of steps
must be given of the one before it (``Carry``).
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache, cached_property
from typing import Any

import clingo
from clingo import SymbolType, ast

from assistant.core.cache import kept
from assistant.core.resources import encoding_path
from assistant.world.rules import PART, Const, Lit, Op, Rule, Var, guard_part, load_program

ENCODINGS: tuple[str, ...] = (
    "domain.lp",
    "network.lp",
    "movement.lp",
    "orders.lp",
    "messages.lp",
    "authority.lp",
    "questions.lp",
)


@cache
def encoding_text(name: str) -> str:
    """The text of one encoding file."""
    return encoding_path(name).read_text(encoding="utf-8")


#: The prefix of the names ``grounding_text`` gives anonymous variables.
_NAMED = "_Any"


class _Named(ast.Transformer):
    """Names every anonymous variable of the terms it visits (``_Any1``, ...)."""

    def __init__(self) -> None:
        self.count = 0

    def visit_Variable(self, node: ast.AST) -> ast.AST:  # noqa: N802 (clingo's visitor names)
        if node.name != "_":
            return node
        self.count += 1
        return node.update(name=f"{_NAMED}{self.count}")


#: The prefix of the predicates ``grounding_text`` adds for negative literals;
#: the model leaves them out (``Model.atoms_but``).
PROJECTED = "_none"


def grounding_text(name: str) -> str:
    """The text of one encoding file as the grounder is given it (``_grounding``),
    the encodings' kept on disk (``core.cache``)."""
    if name in ENCODINGS:
        return _grounding_texts()[name]
    return _grounding(name)


@cache
def _grounding_texts() -> dict[str, str]:
    """``_grounding`` of every encoding, once per process (``kept_grounding``)."""
    return kept_grounding()


def kept_grounding() -> dict[str, str]:
    """``_grounding`` of every encoding, kept on disk (``core.cache``)."""
    return kept("grounding", lambda: {name: _grounding(name) for name in ENCODINGS})


def _grounding(name: str) -> str:
    """The text of one encoding file as the grounder is given it: the same
    statements, with every anonymous variable of a body literal made explicit
    (no comments).

    gringo turns a body literal with an anonymous variable into a projection
    whose auxiliary rule belongs to no program part, so every later ground call
    of the control, and every backend block, grounds it again, whichever parts
    it is given. On the paper's network that was most of the fixed cost of a
    ground call (0.45 ms, against 0.06 ms without; BENCHMARKS.md, "Ground calls").
    So:

    - in a positive literal, each ``_`` is named (``_Any1``, ...): a variable
      that occurs once there means what ``_`` means;
    - a negative literal ``not p(X, _)`` of a rule of part ``P(r)`` becomes
      ``not _none_F1(r, X)`` (F the file), with ``_none_F1(r, X) :- I, p(X, _Any1).`` in the same
      part, where ``I`` are the rule's positive literals of input predicates
      (facts given, never derived: they bind the variables, and cannot depend
      on the rule). Where the rule's body holds, ``_none_F1(r, X)`` holds exactly
      when some ``p(X, _)`` does, and the part is grounded in one call with the
      rule, so the answer set is the same but for the ``_none`` atoms, which
      the model leaves out.

    ``tests/test_reason.py`` checks that no ``_`` is left and that the answer set
    is the same over sessions that ground every kind of part."""
    inputs = load_program(ENCODINGS).inputs
    stem = name.removesuffix(".lp")
    out: list[str] = []
    params: list[str] = []
    made = 0  # the file's auxiliary predicates so far

    def statement(stm: ast.AST) -> None:
        nonlocal params, made
        if stm.ast_type == ast.ASTType.Comment:
            return
        if stm.ast_type == ast.ASTType.Program:
            params = [p.name for p in stm.parameters]
        if stm.ast_type != ast.ASTType.Rule:
            out.append(str(stm))
            return
        named = _Named()
        taken = {str(v) for v in _variables(stm)} | {str(f) for f in _functions(stm)}
        if any(v.startswith((_NAMED, PROJECTED)) for v in taken):
            raise ValueError(f"{name}: the names {_NAMED}... and {PROJECTED}... are the grounder's")
        given = [
            lit
            for lit in stm.body
            if _symbolic(lit) and lit.sign == ast.Sign.NoSign and _signature(lit) in inputs
        ]
        body: list[str] = []
        for lit in stm.body:
            if not _symbolic(lit):
                body.append(str(lit))
            elif lit.sign == ast.Sign.NoSign:
                body.append(str(named.visit(lit)))
            elif lit.sign == ast.Sign.Negation and any(str(v) == "_" for v in _variables(lit)):
                kept = list(dict.fromkeys(str(v) for v in _variables(lit) if str(v) != "_"))
                made += 1
                head = f"{PROJECTED}_{stem}{made}({', '.join([*params, *kept])})"
                own = _Named()  # the auxiliary rule's own names
                aux = [str(own.visit(x)) for x in given] + [str(own.visit(lit.atom))]
                out.append(f"{head} :- {'; '.join(aux)}.")
                body.append(f"not {head}")
            else:
                body.append(str(lit))
        out.append(f"{stm.head} :- {'; '.join(body)}." if body else str(stm))

    ast.parse_string(encoding_text(name), statement)
    return "\n".join(out) + "\n"


#: The parts grounded with an order, their first parameter its number: each of
#: their rules is also a part of its own (``order__5(r)``), so that a ground call
#: takes only the rules that can hold for the order (``Encodings.alive``).
ORDER_PARTS = frozenset({"order", "send", "decide", "sent"})
#: The parts of a step. Each of their rules with a head atom is also a part of its
#: own (``step__3(t)``), so that a ground call takes only the rules each of whose
#: positive body literals has a predicate with an atom (``Reasoner._step_parts``).
STEP_PARTS = frozenset({"step", "settle"})

Signature = tuple[str, int]


#: In ``Encodings.elsewhere``: a rule whose head is not read there (all are kept).
ANY: Signature = ("", -1)


@dataclass(frozen=True)
class OrderRule:
    """A rule of an order part, grounded as a part of its own."""

    #: Its own part (``order__5``) and the order part it is a rule of.
    part: str
    of: str
    #: The predicates of its positive body literals whose first argument is the
    #: order's number (``congested(r, K, U, V)``): without an atom of each for
    #: the order, the rule has no instance.
    needs: frozenset[Signature]
    #: Its head's predicate when the head's first argument is the order's number.
    gives: Signature | None


@dataclass(frozen=True)
class StepRule:
    """A rule of a step part (``STEP_PARTS``), grounded as a part of its own."""

    #: Its own part (``step__3``) and the step part it is a rule of.
    part: str
    of: str
    #: The predicates of its positive body literals: while one of them has no
    #: atom in the control, and no rule grounded with it gives one, the rule has
    #: no instance (a rule is instantiated only at the ground call of its part,
    #: from the atoms there are then).
    needs: frozenset[Signature]
    #: Its head's predicate.
    gives: Signature


_NOWHERE = ast.Position("<encodings>", 1, 1)
_BASE = ast.Program(ast.Location(_NOWHERE, _NOWHERE), "base", [])


@dataclass(frozen=True)
class Encodings:
    """What every control is given after the scenario (``statements``), and what
    the reasoner reads of the order parts' rules to ground only those that can
    hold for an order."""

    statements: tuple[ast.AST, ...]
    order_rules: tuple[OrderRule, ...]
    #: The heads of the rules outside the order parts (any of their atoms may
    #: have the order's number first).
    elsewhere: frozenset[Signature]
    #: The rules of the step parts grounded as parts of their own, and the heads
    #: of the rules left in a step part (``ANY`` among them: a head not read, so
    #: every rule of a step is grounded).
    step_rules: tuple[StepRule, ...]
    step_heads: frozenset[Signature]

    @cached_property
    def parts(self) -> Mapping[str, tuple[ast.AST, ...]]:
        """``statements`` by the part they belong to, each run of them after its
        ``#program`` statement: a control is given a part's statements when it
        first grounds it (``Reasoner._ground``), since clingo prepares every
        statement it holds at the next ground call, grounded or not."""
        runs: dict[str, list[ast.AST]] = {}
        part = _BASE
        last: dict[str, ast.AST] = {}
        for stm in self.statements:
            if stm.ast_type == ast.ASTType.Program:
                part = stm
                continue
            run = runs.setdefault(part.name, [])
            if last.get(part.name) is not part:
                run.append(part)
                last[part.name] = part
            run.append(stm)
        return {name: tuple(run) for name, run in runs.items()}

    @cached_property
    def directives(self) -> tuple[ast.AST, ...]:
        """The statements of ``base`` that are not rules (``#show``, ``#defined``):
        what a control given the opening parts' atoms instead of their rules
        (``Reasoner._open``) is given of ``base``, since a ``#show`` holds for
        every ground call (the observer sees only the atoms it shows)."""
        return tuple(s for s in self.parts.get("base", ()) if s.ast_type != ast.ASTType.Rule)

    def give(self, ctl: clingo.Control, names: Iterable[str], given: set[str]) -> None:
        """Give ``ctl`` the statements of the parts ``names`` it was not ``given``
        yet (``parts``), before a ground call of them; ``given`` then has them."""
        missing = [name for name in dict.fromkeys(names) if name not in given]
        if not missing:
            return
        with ast.ProgramBuilder(ctl) as builder:
            for name in missing:
                for statement in self.parts.get(name, ()):
                    builder.add(statement)
        given.update(missing)

    def alive(
        self, parts: Collection[str], given: Collection[Signature], held: Collection[Signature]
    ) -> tuple[list[OrderRule], set[Signature]]:
        """The rules of the order ``parts`` that can have an instance for an order
        whose facts have the predicates ``given``, when rules grounded before for
        it give ``held``; and what the heads of those give, with ``held``.

        A rule is left out only when one of its ``needs`` is neither ``given``
        nor the head of a rule elsewhere nor of a rule kept (the least fixpoint):
        then no atom of that predicate with the order's number exists, and the
        rule would have no instance; so the ground program is the same. (Kept
        by its arguments: an order of each form asks with the same ones.)"""
        key = (frozenset(parts), frozenset(given), frozenset(held))
        found = self._alive_kept.get(key)
        if found is None:
            found = self._alive_kept[key] = self._alive(*key)
        return list(found[0]), set(found[1])

    def steps_of(self, parts: frozenset[str]) -> tuple[tuple[StepRule, ...], frozenset[Signature]]:
        """The rules of the step parts ``parts``, and the predicates they read
        (kept: a step asks with the same parts each time)."""
        found = self._steps_kept.get(parts)
        if found is None:
            rules = tuple(r for r in self.step_rules if r.of in parts)
            found = self._steps_kept[parts] = (rules, frozenset(s for r in rules for s in r.needs))
        return found

    @cached_property
    def _steps_kept(
        self,
    ) -> dict[frozenset[str], tuple[tuple[StepRule, ...], frozenset[Signature]]]:
        return {}

    @cached_property
    def _alive_kept(self) -> dict[Any, tuple[list[OrderRule], set[Signature]]]:
        return {}

    def _alive(
        self, parts: Collection[str], given: Collection[Signature], held: Collection[Signature]
    ) -> tuple[list[OrderRule], set[Signature]]:
        """``alive``, worked out."""
        have = set(given) | set(held) | self.elsewhere
        gives = set(held)
        rules = [r for r in self.order_rules if r.of in parts]
        if ANY in self.elsewhere:
            return rules, gives | {r.gives for r in rules if r.gives is not None}
        kept: list[OrderRule] = []
        left = rules
        while True:
            now = [r for r in left if r.needs <= have]
            if not now:
                return kept, gives
            kept += now
            left = [r for r in left if not r.needs <= have]
            for r in now:
                if r.gives is not None:
                    have.add(r.gives)
                    gives.add(r.gives)


def encodings() -> Encodings:
    """What every control is given after the scenario (``_encodings`` of the
    encodings as the grounder is given them)."""
    return _encodings(tuple(map(grounding_text, ENCODINGS)))


def _first_is(term: ast.AST, param: str) -> bool:
    """Whether an atom's first argument is the part's parameter ``param``."""
    if term.ast_type != ast.ASTType.SymbolicAtom:
        return False
    symbol = term.symbol
    if symbol.ast_type != ast.ASTType.Function or not symbol.arguments:
        return False
    first = symbol.arguments[0]
    return bool(
        first.ast_type == ast.ASTType.SymbolicTerm
        and first.symbol.type == SymbolType.Function
        and first.symbol.name == param
        and not first.symbol.arguments
    )


def _positive(rule: ast.AST) -> Iterator[ast.AST]:
    """The atoms of a rule's positive body literals, comparisons among them (not
    those in its aggregates or conditional literals)."""
    for lit in rule.body:
        if lit.ast_type == ast.ASTType.Literal and lit.sign == ast.Sign.NoSign:
            yield lit.atom


def _atom_signature(term: ast.AST) -> Signature:
    symbol = term.symbol
    return (str(symbol.name), len(symbol.arguments))


@cache
def _encodings(texts: tuple[str, ...]) -> Encodings:
    """``kept_encodings``, once per process."""
    return kept_encodings(texts)


def kept_encodings(texts: tuple[str, ...]) -> Encodings:
    """The statements every control is given after the scenario, parsed (a new
    control is given them as they are, not as text to parse again: about 4 ms
    less a control on the paper's network), and what the reasoner reads of the
    order parts (``_split``: kept on disk for the encodings' ``texts`` as the
    grounder is given them, since reading it takes a new process about 0.15 s)."""
    if texts == tuple(_grounding_texts()[name] for name in ENCODINGS):
        text, order_rules, elsewhere, step_rules, step_heads = kept(
            "encodings", lambda: _split(texts)
        )
    else:
        text, order_rules, elsewhere, step_rules, step_heads = _split(texts)
    statements: list[ast.AST] = []
    ast.parse_string(text, statements.append)
    return Encodings(tuple(statements), order_rules, elsewhere, step_rules, step_heads)


def _split(
    texts: tuple[str, ...],
) -> tuple[
    str,
    tuple[OrderRule, ...],
    frozenset[Signature],
    tuple[StepRule, ...],
    frozenset[Signature],
]:
    """The text every control is given after the scenario: the encodings'
    ``texts`` (as the grounder is given them: ``grounding_text``), each rule
    of an order part preceded by a part of its own; then, for each part with
    parameters, ``part(Name, Params...)`` in that part. Each part instance
    grounded says so: the guard the explainer puts on the part's rules
    (assistant/world/rules.py). A question form's part is guarded by the
    question part's, grounded with it. With it, the order parts' rules
    (``OrderRule``) and the heads of the rules elsewhere; and the step parts'
    rules (``StepRule``: each preceded by a part of its own too) and the heads
    of those left in a step part."""
    given = [*texts]
    for name, params in parameterized_parts():
        if guard_part(name) == name:
            args = ", ".join(params)
            given.append(f"#program {name}({args}). {PART}({name}, {args}).")
    statements: list[ast.AST] = []
    order_rules: list[OrderRule] = []
    elsewhere: set[Signature] = set()
    step_rules: list[StepRule] = []
    step_heads: set[Signature] = set()
    part: ast.AST | None = None

    def head_of(stm: ast.AST) -> ast.AST | None:
        """A rule's head atom ``p(...)``, or None (another statement or head)."""
        if stm.ast_type != ast.ASTType.Rule or stm.head.ast_type != ast.ASTType.Literal:
            return None
        atom = stm.head.atom
        if atom.ast_type != ast.ASTType.SymbolicAtom:
            return None
        return atom if atom.symbol.ast_type == ast.ASTType.Function else None

    def add(stm: ast.AST) -> None:
        nonlocal part
        head = head_of(stm)
        if (
            stm.ast_type == ast.ASTType.Rule
            and head is None
            and stm.head.ast_type != ast.ASTType.BooleanConstant
        ):
            elsewhere.add(ANY)  # a head not read here: nothing is left out
        if stm.ast_type == ast.ASTType.Program:
            part = stm
        elif part is not None and part.name in ORDER_PARTS:
            if head is not None:
                param = part.parameters[0].name
                own = f"{part.name}__{len(order_rules) + 1}"
                needs = frozenset(
                    _atom_signature(atom) for atom in _positive(stm) if _first_is(atom, param)
                )
                gives = _atom_signature(head) if _first_is(head, param) else None
                order_rules.append(OrderRule(own, part.name, needs, gives))
                statements.append(part.update(name=own))
                statements.append(stm)
                return
            statements.append(part)  # (anything else stays in the order part)
        elif head is not None:
            elsewhere.add(_atom_signature(head))
        if part is not None and part.name in STEP_PARTS and stm.ast_type != ast.ASTType.Program:
            if head is not None:
                own = f"{part.name}__{len(step_rules) + 1}"
                needs = frozenset(
                    _atom_signature(atom)
                    for atom in _positive(stm)
                    if atom.ast_type == ast.ASTType.SymbolicAtom
                    and atom.symbol.ast_type == ast.ASTType.Function
                )
                step_rules.append(StepRule(own, part.name, needs, _atom_signature(head)))
                statements.append(part.update(name=own))
                statements.append(stm)
                return
            if stm.ast_type == ast.ASTType.External or (
                stm.ast_type == ast.ASTType.Rule
                and stm.head.ast_type != ast.ASTType.BooleanConstant
            ):
                step_heads.add(ANY)  # atoms not read here: every rule is grounded
            statements.append(part)  # (anything else stays in the step part)
        statements.append(stm)

    for text in given:
        ast.parse_string(text, add)
    return (
        "\n".join(map(str, statements)) + "\n",
        tuple(order_rules),
        frozenset(elsewhere),
        tuple(step_rules),
        frozenset(step_heads),
    )


def _symbolic(lit: ast.AST) -> bool:
    """Whether a body element is a literal of a predicate (not a comparison)."""
    return bool(
        lit.ast_type == ast.ASTType.Literal and lit.atom.ast_type == ast.ASTType.SymbolicAtom
    )


def _signature(lit: ast.AST) -> tuple[str, int]:
    term = lit.atom.symbol
    if term.ast_type == ast.ASTType.Function:
        return (str(term.name), len(term.arguments))
    return ("", -1)  # a classically negated atom, or another term: not an input


def _nodes(node: ast.AST) -> Iterator[ast.AST]:
    """A statement's nodes, depth first, in order."""
    yield node
    for key in node.child_keys:
        child = getattr(node, key)
        if isinstance(child, ast.AST):
            yield from _nodes(child)
        elif isinstance(child, Iterable) and not isinstance(child, str):
            for item in child:
                if isinstance(item, ast.AST):
                    yield from _nodes(item)


def _functions(node: ast.AST) -> Iterator[str]:
    """The function names of a statement (predicates and constants), in order."""
    return (str(n.name) for n in _nodes(node) if n.ast_type == ast.ASTType.Function)


def _variables(node: ast.AST) -> Iterator[ast.AST]:
    """The variables of a statement, in order."""
    return (n for n in _nodes(node) if n.ast_type == ast.ASTType.Variable)


@cache
def parameterized_parts() -> tuple[tuple[str, tuple[str, ...]], ...]:
    """The ``#program name(params).`` parts of the encodings that have parameters."""
    found: dict[str, tuple[str, ...]] = {}
    for name in ENCODINGS:
        for m in re.finditer(r"^#program\s+(\w+)\s*\(([^)]*)\)\s*\.", encoding_text(name), re.M):
            found.setdefault(m.group(1), tuple(p.strip() for p in m.group(2).split(",")))
    return tuple(sorted(found.items()))


@cache
def _form_parts() -> frozenset[str]:
    """The names of the question forms' parts (``query_F``)."""
    return frozenset(n for n, _ in parameterized_parts() if guard_part(n) != n)


#: The parameter that makes a program part a step of time (``step(t)``, ``send(r, t)``).
STEP_PARAMETER = "t"
#: The parts a new window grounds again from the scenario (``state(0)`` too).
OPENING_PARTS = frozenset({"base", "hop", "near", "lanes"})


@dataclass(frozen=True)
class Carry:
    """What a new window must be given from the window before it, read off the
    encodings' rules (``carry_plan``)."""

    #: Per-step predicates (a head argument is a part's step ``t``): which argument.
    step_args: Mapping[tuple[str, int], int]
    #: Per-step predicates that rules read: how many steps back from the step of
    #: the part reading them, at most (a predicate missing is never read back).
    lag: Mapping[tuple[str, int], int]
    #: Per-step predicates some rule reads at any step: carried whole.
    whole: frozenset[tuple[str, int]]
    #: Predicates the opening parts derive again (or given facts): not carried.
    reopened: frozenset[tuple[str, int]]
    #: The parts whose rules derive each predicate (``base`` for base and lanes).
    parts: Mapping[tuple[str, int], frozenset[str]]


def _guard(rule: Rule) -> str | None:
    """The name of the parameterized part a rule belongs to (``None``: base or lanes)."""
    first = rule.body[0] if rule.body else None
    if isinstance(first, Lit) and first.atom.name == PART:
        name = first.atom.args[0]
        if isinstance(name, Const) and isinstance(name.value, tuple):
            return str(name.value[0])
    return None


@cache
def carry_plan() -> Carry:
    """Read from the rules which atoms of a window the next one needs.

    A per-step atom is read by the rules of a step part at ``t - k`` and by the
    rules of an order or question part at the order's or question's step ``T``
    or ``T - k``, which is the present when the part is grounded. A window opens
    between ``settle(now)`` and ``step(now + 1)``: every part grounded later has
    a step after ``now``, so of a predicate read at most ``k`` steps back only
    the steps from ``now + 1 - k`` are read again; the others stay in their
    window. A step part that read a per-step predicate at another step would
    make it ``whole``."""
    program = load_program(ENCODINGS)
    params = dict(parameterized_parts())
    step_var = Var(STEP_PARAMETER.upper())
    step_args: dict[tuple[str, int], int] = {}
    heads_in: dict[tuple[str, int], set[str]] = {}
    for rule in program.rules:
        part = _guard(rule)
        sig = (rule.head.name, len(rule.head.args))
        heads_in.setdefault(sig, set()).add(part or "base")
        if part is not None and STEP_PARAMETER in params.get(part, ()):
            for i, arg in enumerate(rule.head.args):
                if arg == step_var:
                    step_args.setdefault(sig, i)
    lag: dict[tuple[str, int], int] = {}
    whole: set[tuple[str, int]] = set()
    for rule in program.rules:
        part = _guard(rule)
        stepped = part is not None and STEP_PARAMETER in params.get(part, ())
        for lit in rule.body:
            if not isinstance(lit, Lit):
                continue
            sig = (lit.atom.name, len(lit.atom.args))
            if sig not in step_args:
                continue
            arg = lit.atom.args[step_args[sig]]
            back: int | None = None
            if isinstance(arg, Var) and (not stepped or arg == step_var):
                back = 0
            elif (
                isinstance(arg, Op)
                and arg.op == "-"
                and isinstance(arg.left, Var)
                and (not stepped or arg.left == step_var)
                and isinstance(arg.right, Const)
                and isinstance(arg.right.value, int)
            ):
                back = arg.right.value
            if back is None:
                whole.add(sig)
            else:
                lag[sig] = max(lag.get(sig, 0), back)
    reopened = {sig for sig, parts in heads_in.items() if parts <= OPENING_PARTS}
    reopened |= {sig for sig in program.inputs if sig not in heads_in}
    return Carry(
        step_args,
        lag,
        frozenset(whole),
        frozenset(reopened),
        {sig: frozenset(parts) for sig, parts in heads_in.items()},
    )
