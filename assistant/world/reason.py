"""The reason stage: clingo over ``encodings/`` with a scenario and the session's facts.

The encodings are stratified: every call has exactly one answer set, which is
returned whole as a ``Model`` (a set of symbols with an index by predicate), so
that answers and explanations are read from the same atoms.

A long session is grounded in *windows* of steps: gringo instantiates a rule by
scanning the whole domain of each predicate its body reads, and the domains of
the per-step predicates (``pos/5``, ``flies/3``, ...) grow with every step, so
one control would ground each step a little slower than the one before. When
a control has grown to twice what it held when it was opened, the next step
opens a new control seeded with the scenario, the session's facts and every
atom the rules can still read (the last steps and the orders' atoms); the old
controls stay, read-only, for the answers and explanations about the past
(docs/semantics.md, "Windows").
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import re
import resource
import time
import weakref
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cache, cached_property
from itertools import chain, islice
from typing import Any, TypeVar

import clingo
from clingo import Number, Symbol, SymbolType, ast

from assistant.core.cache import kept
from assistant.core.errors import InputError
from assistant.core.limits import MEMORY_SLACK, size_text
from assistant.core.limits import resident_bytes as resident_bytes
from assistant.core.resources import encoding_path
from assistant.core.values import natives
from assistant.world.facts import InputFact
from assistant.world.rules import PART, QUERY, Const, Lit, Op, Rule, Var, guard_part, load_program
from assistant.world.scenario import Scenario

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
T = TypeVar("T")
#: Whether an order's ground calls take only the rules that can hold for it
#: (``Encodings.alive``), and a step's only the rules whose body predicates have
#: atoms (``Reasoner._step_parts``); off, every rule of the order and step parts
#: (the tests compare).
PRUNE = True
#: Whether a control is given a part's statements when it first grounds the part
#: (``Encodings.parts``); off, all of them when it is opened (the tests compare).
LAZY = True
#: Whether a control opened again for the same facts (a rebuild, a new window) is
#: given, as facts, the atoms the opening parts derived in an earlier control,
#: instead of grounding those parts again (``Reasoner._open``); off, every control
#: grounds them (the tests compare).
CARRY = True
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


class Model:
    """The answer set of the session's controls, read where it is.

    Every part of the encodings is stratified over the parts grounded before it,
    so the grounder derives the whole answer set as facts: membership is a
    look-up in the grounder's symbol table and the atoms of one predicate are
    read only when asked for. No Python work is spent on predicates nobody reads.
    The view is live: it sees what later ground calls (and windows) add. A
    session's controls are its windows, oldest first; an atom carried into a
    newer window is read once.
    """

    def __init__(self, ctls: clingo.Control | list[clingo.Control]) -> None:
        self._ctls = ctls if isinstance(ctls, list) else [ctls]

    def __contains__(self, atom: object) -> bool:
        if not isinstance(atom, Symbol):
            return False
        for ctl in reversed(self._ctls):
            found = ctl.symbolic_atoms[atom]
            if found is not None and found.is_fact:
                return True
        return False

    @property
    def size(self) -> int:
        """The number of atoms of the controls (a few calls into clingo)."""
        return sum(len(ctl.symbolic_atoms) for ctl in self._ctls)

    @property
    def atoms(self) -> frozenset[Symbol]:
        """Every atom that holds (reads the whole symbol table: for tests and small models)."""
        return self.atoms_but(())

    def atoms_but(self, names: Collection[str]) -> frozenset[Symbol]:
        """Every atom that holds but those of the predicates called ``names``:
        read in one pass over each control's symbol table through clingo's C API
        (``_c_every_handle``), those of ``names`` read by signature and taken
        out; else a signature at a time, as ``of`` reads them."""
        every: set[int] = set()
        for ctl in self._ctls:
            handles = _c_every_handle(ctl)
            if handles is None:
                return self._atoms_by_signature(names)
            every.update(handles)
        for ctl in self._ctls:
            atoms = ctl.symbolic_atoms
            for name, arity, positive in atoms.signatures:
                if name in names or name.startswith(PROJECTED):
                    every.difference_update(
                        a.symbol._rep for a in atoms.by_signature(name, arity, positive)
                    )
        return frozenset(map(Symbol, every))

    def _atoms_by_signature(self, names: Collection[str]) -> frozenset[Symbol]:
        """``atoms_but``, a signature at a time."""
        found: set[Symbol] = set()
        for ctl in self._ctls:
            atoms = ctl.symbolic_atoms
            for name, arity, positive in atoms.signatures:
                if name in names or name.startswith(PROJECTED):
                    continue
                if positive:
                    found.update(_facts_of(ctl, name, arity))
                else:  # classically negated: -p(...)
                    found.update(
                        a.symbol for a in atoms.by_signature(name, arity, False) if a.is_fact
                    )
        return frozenset(found)

    def of(self, name: str, arity: int) -> list[Symbol]:
        """The atoms of ``name/arity``, in the grounder's (deterministic) order."""
        if len(self._ctls) == 1:
            return _facts_of(self._ctls[0], name, arity)
        seen: set[Symbol] = set()
        out: list[Symbol] = []
        for ctl in self._ctls:
            for symbol in _facts_of(ctl, name, arity):
                if symbol not in seen:
                    seen.add(symbol)
                    out.append(symbol)
        return out

    def few(self, name: str, arity: int, most: int) -> list[Symbol] | None:
        """``of(name, arity)`` when it has at most ``most`` atoms, else ``None``
        (reading no more than ``most + 1`` of them from each control)."""
        seen: dict[Symbol, None] = {}
        for ctl in self._ctls:
            found = _facts_of(ctl, name, arity, most + 1)
            seen.update(dict.fromkeys(found))
            if len(found) > most or len(seen) > most:
                return None
        return list(seen)

    def rows(self, name: str, arity: int) -> Iterator[tuple[int, ...]]:
        """The integer arguments of the ``name/arity`` atoms (0 for a non-number),
        read from clingo in bulk."""
        values = natives(self.of(name, arity))
        rows = [value[1:] for value in values if type(value) is tuple]
        if set(map(type, chain.from_iterable(rows))) <= {int}:
            return iter(rows)  # numbers only (the common case): the arguments as they are
        return iter([tuple(v if isinstance(v, int) else 0 for v in row) for row in rows])


def _facts_of(ctl: clingo.Control, name: str, arity: int, most: int | None = None) -> list[Symbol]:
    """The atoms of ``name/arity`` that are facts, in the grounder's order (the
    first ``most`` of them, when given): through clingo's C API directly where
    its binding is as expected (``_c_facts_of``), else through the Python API."""
    global _C_API
    if _C_API:
        try:
            return _c_facts_of(ctl, name, arity, most)
        except (AttributeError, TypeError, ImportError):  # the binding changed: use the API
            _C_API = False
    return _api_facts_of(ctl, name, arity, most)


def _api_facts_of(
    ctl: clingo.Control, name: str, arity: int, most: int | None = None
) -> list[Symbol]:
    facts = (a.symbol for a in ctl.symbolic_atoms.by_signature(name, arity) if a.is_fact)
    return list(facts if most is None else islice(facts, most))


#: Whether ``_facts_of`` goes through clingo's C API (until its binding is not as expected).
_C_API = True


def _c_facts_of(
    ctl: clingo.Control, name: str, arity: int, most: int | None = None
) -> list[Symbol]:
    """``_api_facts_of`` with the C functions the Python API wraps (clingo.h's
    ``clingo_symbolic_atoms_*``), called through clingo's own cffi binding with
    the result buffers made once: the Python API makes an object and a buffer
    per call and per atom, and an order at 10,000 agents reads 60,000 atoms
    (3.6 us each that way, 1.2 us this one; ``tests/test_reason.py`` compares
    the two). A C function that reports an error gives way to the Python API,
    which raises it."""
    found = _c_walk(ctl, (name, arity), most, Symbol)
    return _api_facts_of(ctl, name, arity, most) if found is None else found


def _c_walk(
    ctl: clingo.Control, signature: Signature | None, most: int | None, made: Callable[[int], T]
) -> list[T] | None:
    """The atoms of ``signature`` in ``ctl`` that are facts (of every predicate
    when it is ``None``, in one pass over the symbol table), in the grounder's
    order, the first ``most`` of them when given: ``made`` of each one's symbol
    (clingo's handle of it). ``None`` when a C function reports an error."""
    from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

    rep = ctl.symbolic_atoms._rep
    it = _ffi.new("clingo_symbolic_atom_iterator_t*")
    valid, fact, symbol = _ffi.new("bool*"), _ffi.new("bool*"), _ffi.new("clingo_symbol_t*")
    sig = _ffi.NULL
    if signature is not None:
        sig = _ffi.new("clingo_signature_t*")
        if not _lib.clingo_signature_create(signature[0].encode(), signature[1], True, sig):
            return None
    if not _lib.clingo_symbolic_atoms_begin(rep, sig, it):
        return None
    is_valid, is_fact = _lib.clingo_symbolic_atoms_is_valid, _lib.clingo_symbolic_atoms_is_fact
    symbol_of, step = _lib.clingo_symbolic_atoms_symbol, _lib.clingo_symbolic_atoms_next
    out: list[T] = []
    at = it[0]
    while most is None or len(out) < most:
        if not is_valid(rep, at, valid):
            return None
        if not valid[0]:
            return out
        if not is_fact(rep, at, fact):
            return None
        if fact[0]:
            if not symbol_of(rep, at, symbol):
                return None
            out.append(made(symbol[0]))
        if not step(rep, at, it):
            return None
        at = it[0]
    return out


def _with_atoms(ctl: clingo.Control, signatures: Iterable[Signature]) -> set[Signature]:
    """Those of ``signatures`` that ``ctl`` has an atom of (a fact or not): through
    the C functions ``_c_walk`` calls, with the buffers made once, else through
    the API (a step asks about some twenty predicates: ``Reasoner._step_parts``
    takes 0.09 ms a call this way, 0.18 ms through the API)."""
    global _C_API
    asked = list(signatures)
    if _C_API and asked:
        try:
            from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

            rep = ctl.symbolic_atoms._rep
            sig = _ffi.new("clingo_signature_t*")
            it = _ffi.new("clingo_symbolic_atom_iterator_t*")
            valid = _ffi.new("bool*")
            found: set[Signature] = set()
            for name, arity in asked:
                if not (
                    _lib.clingo_signature_create(name.encode(), arity, True, sig)
                    and _lib.clingo_symbolic_atoms_begin(rep, sig, it)
                    and _lib.clingo_symbolic_atoms_is_valid(rep, it[0], valid)
                ):
                    raise TypeError("clingo_symbolic_atoms_begin")
                if valid[0]:
                    found.add((name, arity))
            return found
        except (AttributeError, TypeError, ImportError):
            _C_API = False
    return {
        (name, arity)
        for name, arity in asked
        if next(iter(ctl.symbolic_atoms.by_signature(name, arity)), None) is not None
    }


def _c_every_handle(ctl: clingo.Control) -> list[int] | None:
    """The atoms of ``ctl`` that are facts, as clingo's handles of their symbols
    (equal symbols have equal handles), in one pass over the whole symbol table
    (``_c_walk``): about a quarter of the time of reading it a signature at a
    time. ``None`` when the C API is off or reports an error (then ``_C_API``
    is off)."""
    global _C_API
    if not _C_API:
        return None
    try:
        found = _c_walk(ctl, None, None, int)
    except (AttributeError, TypeError, ImportError):
        found = None
    if found is None:
        _C_API = False
    return found


def _every_fact(ctl: clingo.Control) -> list[Symbol] | None:
    """Every atom of ``ctl``, predicate by predicate in the grounder's order
    (``_facts_of``); ``None`` when one is not a fact."""
    atoms = ctl.symbolic_atoms
    found: list[Symbol] = []
    for name, arity, positive in atoms.signatures:
        if positive:
            found.extend(_facts_of(ctl, name, arity))
        else:  # classically negated: -p(...)
            found.extend(a.symbol for a in atoms.by_signature(name, arity, False) if a.is_fact)
    return found if len(found) == len(atoms) else None


def _symbol_array(symbols: Sequence[Symbol]) -> Any | None:
    """``symbols`` as a C array of clingo symbols, for ``_c_add_facts``; ``None``
    when the C API is off or its binding is not as expected."""
    if not (_C_API and symbols):
        return None
    try:
        from clingo._internal import _ffi  # type: ignore[attr-defined]

        return _ffi.new("clingo_symbol_t[]", [symbol._rep for symbol in symbols])
    except (AttributeError, TypeError, ImportError):
        return None


def _c_add_facts(ctl: clingo.Control, symbols: Any, count: int) -> bool:
    """Give ``ctl`` the ``count`` symbols of the C array ``symbols`` as facts,
    through clingo's C API (a rule and an atom an atom, as ``Backend`` does, at a
    third of its cost); ``False`` when the binding is not as expected (then
    ``_C_API`` is off)."""
    global _C_API
    if not _C_API:
        return False
    try:
        from clingo._internal import _ffi, _lib  # type: ignore[attr-defined]

        with ctl.backend() as backend:
            rep = backend._rep
            atom = _ffi.new("clingo_atom_t*")
            add, rule, none = _lib.clingo_backend_add_atom, _lib.clingo_backend_rule, _ffi.NULL
            for i in range(count):
                if not (add(rep, symbols + i, atom) and rule(rep, False, atom, 1, none, 0)):
                    _C_API = False
                    return False
    except (AttributeError, TypeError, ImportError):
        _C_API = False
        return False
    return True


def _add_facts(ctl: clingo.Control, symbols: Sequence[Symbol]) -> None:
    """Give ``ctl`` the ``symbols`` as facts: through clingo's C API
    (``_c_add_facts``) where its binding is as expected, else through ``Backend``."""
    array = _symbol_array(symbols)
    if array is not None and _c_add_facts(ctl, array, len(symbols)):
        return
    with ctl.backend() as backend:  # (a fact given twice is the same fact)
        for symbol in symbols:
            backend.add_rule([backend.add_atom(symbol)])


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


@dataclass(frozen=True)
class _Seed:
    """What a window was opened with: the step it opened after (``settle(step)``
    was grounded before it), the session's facts given before it and the atoms
    carried into it, by predicate."""

    step: int
    inputs: list[InputFact]
    carried: dict[tuple[str, int], list[Symbol]]


@dataclass(frozen=True)
class _Opening:
    """The atoms the opening parts derived (``Reasoner._open``) for the facts
    ``key``: ``count`` clingo symbols in a C array (8 bytes an atom; clingo
    keeps every symbol for the life of the process, so they stay valid)."""

    key: tuple[Symbol, ...]
    symbols: Any
    count: int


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


#: The predicates of what happens in one step, collected as ``advance`` grounds them.
EVENTS: frozenset[str] = frozenset(
    {
        "pos",
        "departs",
        "enters",
        "arrived",
        "landed",
        "requests_takeoff",
        "requests_landing",
        "delivered_late",
        "lapsed",
        "acks",
        "stale",
        "halted",
        "message",
    }
)


#: The messages an order sends: read from the model after it (``Reasoner.fresh``).
MESSAGE = ("message", 4)


class _Fresh(clingo.Observer):
    """A ground-program observer that keeps the event atoms of the ground calls
    it is switched on for: what one step added, without reading older steps.

    clingo calls it back once for every shown atom of every ground call of the
    control it is registered on, switched on or not, so it is registered on a
    control only when a step is first grounded there (``Reasoner._watch``): an
    order's parts, which show tens of thousands of atoms for a large network,
    are not observed until then (its messages are told apart from those there
    before instead: ``Reasoner.order``/``decide``)."""

    def __init__(self) -> None:
        self.on = False
        self.atoms: list[Symbol] = []

    def output_atom(self, symbol: Symbol, atom: int) -> None:
        if self.on and symbol.name in EVENTS:
            self.atoms.append(symbol)


def _release_memory() -> None:
    """Give the memory freed back to the system where the C library can (glibc)."""
    gc.collect()
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6").malloc_trim(0)


def ints(symbol: Symbol) -> int | None:
    """The number of a number symbol, else ``None``."""
    return symbol.number if symbol.type == SymbolType.Number else None


class Reasoner:
    """One clingo control for a whole session, grounded part by part.

    ``base``, ``state(0)``, the UATM network's layers (``hop(d)``, ``near(d)``,
    ``lanes``) and ``step(t0)`` for the first step; then for each order ``r``
    given at step ``t``: ``order(r)`` with ``send(r, t)`` (whom it concerns, who
    can be reached), ``decide(r)``, ``state(r)`` and ``sent(r, t)`` with the
    route planner's proposals (valid routes, reroutes, the plans after it, the
    messages); each step of time: ``settle(t)`` (the state after the step's
    orders), ``step(t + 1)`` (the move) and ``send``/``sent`` for the orders
    that still hold a route for an agent; and ``query(q)`` for each question.
    Each part only reads atoms of parts grounded before it, so the grounder
    evaluates it completely and nothing grounded is ever grounded again. An
    order that is not kept (refused, dropped, undone) leaves parts behind:
    ``rewind`` starts again from the newest window opened before it (``reset``
    from the start, when there is none).

    Time is grounded in windows (see the module's doc): ``window`` is the
    factor by which a control may grow before the next step opens a new one
    (0: one control for the whole session).
    """

    #: The default ``window``: a control twice the size it was opened with is the
    #: last of its window. A new window costs about what the opening parts and
    #: the carried atoms cost to ground; a control grown by as many atoms again
    #: makes each step pay about as much in the grounder's scans.
    WINDOW = 2.0

    def __init__(
        self,
        scenario: Scenario,
        time_limit: float = 10.0,
        memory_limit: int = 2 << 30,
        window: float | None = None,
    ) -> None:
        self.scenario = scenario
        self.time_limit = time_limit
        self.memory_limit = memory_limit
        self.window = self.WINDOW if window is None else window
        #: ``time.monotonic()`` by which the current sentence must be answered.
        self.deadline: float | None = None
        #: The resident memory left after the last sentence refused for memory
        #: (0 before any): see ``_check_limits``.
        self._floor = 0
        #: The session's controls, oldest first: the last one is grounded on.
        self._ctls: list[clingo.Control] = []
        #: The parts whose statements each control was given (``Encodings.parts``).
        self._added: weakref.WeakKeyDictionary[clingo.Control, set[str]] = (
            weakref.WeakKeyDictionary()
        )
        #: The predicates each control was seen to have atoms of (``_step_parts``).
        self._present: weakref.WeakKeyDictionary[clingo.Control, set[Signature]] = (
            weakref.WeakKeyDictionary()
        )
        #: What each control was opened with (``None``: the first, by ``reset``).
        self._seeds: list[_Seed | None] = []
        self._fresh = _Fresh()
        #: Whether ``_fresh`` is registered on the newest control.
        self._watched = False
        #: The messages of the newest control before the order being grounded.
        self._sent: set[Symbol] = set()
        #: The session's facts given to ``reset``, and those given since.
        self._base: list[InputFact] = []
        self._inputs: list[InputFact] = []
        #: Symbolic atoms of the newest control when it was opened.
        self._opened = 0
        #: What the opening parts derived, once a control was opened again for
        #: the same facts (``_open``); how many were opened for ``_opening_key``.
        self._opening: _Opening | None = None
        self._opening_key: tuple[Symbol, ...] = ()
        self._opens = 0
        #: The parts grounded on the newest control since it was opened.
        self._grounded: set[str] = set()
        #: The order grounded last in this control: its number, the predicates of
        #: its facts, and those its rules grounded give (``_alive``, for ``decide``).
        self._order: tuple[int, set[Signature], set[Signature]] | None = None
        self._in_scenario: set[Signature] | None = None
        #: Increases at every ground call: a model is current while it is equal.
        self.version = 0
        #: The step grounded last (``step(t)``), None before ``reset``.
        self.now: int | None = None
        #: The step ``reset`` started at.
        self._start = 0

    @property
    def ready(self) -> bool:
        return bool(self._ctls)

    @property
    def window_start(self) -> int | None:
        """The first step of the newest window (None before ``reset``)."""
        if not self._seeds:
            return None
        seed = self._seeds[-1]
        return self._start if seed is None else seed.step + 1

    @property
    def controls(self) -> tuple[clingo.Control, ...]:
        """The session's controls (its windows of steps), oldest first."""
        return tuple(self._ctls)

    def reset(self, base: Iterable[InputFact], start: int) -> None:
        """Start again from the scenario and the session's facts, at step ``start``."""
        self._fresh = _Fresh()
        self._base = list(base)
        self._inputs = []
        self._grounded = set()
        self._order = None
        ctl = self._open()
        self._ctls = [ctl]
        self._seeds = [None]
        self._watched = False
        self._ground(self._step_parts([("step", [Number(start)])]), ())
        self._opened = len(ctl.symbolic_atoms)
        self.now = self._start = start
        self.solve()  # the scenario and the session's facts are consistent

    def _open(self) -> clingo.Control:
        """A new control with the scenario's own reasoning grounded: ``base`` and
        ``state(0)`` with the facts given to ``reset``, the network's layers.

        Opened again for the same facts (a rebuild after an order not kept, a
        new window), a control is given the atoms the opening parts derived the
        last time they were grounded, as facts, and ``base``'s directives, not
        its rules (``CARRY``): they are facts (the parts are stratified), and no
        rule of a later part is a rule of these, so later ground calls find the
        same atoms. On the paper's network a control then opens in a fifth of
        the time (``benchmarks/opens.py --compare carry``). They are read from the
        second control opened, so that a session that never opens one again does
        not pay the reading."""
        key = tuple(fact.symbol for fact in self._base)
        if key != self._opening_key:
            self._opening_key, self._opening, self._opens = key, None, 0
        self._opens += 1
        opening = self._opening
        if CARRY and opening is not None:
            ctl = clingo.Control(["--warn=none", "--models=1"])
            self._added[ctl] = {"base"}
            with ast.ProgramBuilder(ctl) as builder:
                for statement in self._encodings.directives:
                    builder.add(statement)
            if _c_add_facts(ctl, opening.symbols, opening.count):
                if not LAZY:
                    self._encodings.give(ctl, self._encodings.parts, self._added[ctl])
                self._check_limits()
                return ctl
            self._opening = None  # the binding is not as expected: ground them
        ctl = clingo.Control(["--warn=none", "--models=1"])
        ctl.add("base", [], self.scenario.program)
        if not LAZY:
            with ast.ProgramBuilder(ctl) as builder:
                for statement in self._encodings.statements:
                    builder.add(statement)
            self._added[ctl] = set(self._encodings.parts)
        self._ground([("base", []), ("state", [Number(0)])], self._base, ctl)
        d = 1
        while True:
            self._ground([("hop", [Number(d)])], (), ctl)
            if not any(
                a.symbol.arguments[2] == Number(d)
                for a in ctl.symbolic_atoms.by_signature("hops", 3)
            ):
                break
            self._ground([("near", [Number(d)])], (), ctl)
            d += 1
        self._ground([("lanes", [])], (), ctl)
        if CARRY and self._opens > 1:
            every = _every_fact(ctl)
            array = None if every is None else _symbol_array(every)
            if every is not None and array is not None:
                self._opening = _Opening(key, array, len(every))
        return ctl

    def _next_window(self) -> None:
        """Open a new control for the steps to come, seeded with what the rules
        can still read of the newest one (``carry_plan``); the old control keeps
        the past."""
        if self.now is None:
            raise RuntimeError("the reasoner was not reset")
        plan = carry_plan()
        old = self._control()
        atoms = old.symbolic_atoms
        carried: dict[tuple[str, int], list[Symbol]] = {}
        for name, arity, positive in atoms.signatures:
            sig = (name, arity)
            if not positive or sig in plan.reopened:
                continue
            at = plan.step_args.get(sig)
            if at is not None and sig not in plan.whole and not plan.lag.get(sig):
                continue  # never read at an earlier step
            if not plan.parts.get(sig, frozenset()) & self._grounded:
                # No rule for it was grounded in this window: what it was given.
                newest = self._seeds[-1]
                carried[sig] = newest.carried.get(sig, []) if newest else []
                continue
            symbols = _facts_of(old, name, arity)  # all of them (the parts are stratified)
            if at is not None and sig not in plan.whole:
                keep = self.now + 1 - plan.lag[sig]
                symbols = [
                    symbol
                    for symbol, value in zip(symbols, natives(symbols))
                    if not (
                        isinstance(value, tuple)
                        and isinstance(value[at + 1], int)
                        and value[at + 1] < keep
                    )
                ]
            carried[sig] = symbols
        self._seeded(_Seed(self.now, list(self._inputs), carried))

    def _seeded(self, seed: _Seed) -> None:
        """Open the window ``seed`` starts: the opening parts, the session's
        facts given before it and the atoms carried into it."""
        ctl = self._open()
        self._check_limits()
        given = [fact.symbol for fact in seed.inputs]
        given.extend(chain.from_iterable(seed.carried.values()))
        _add_facts(ctl, given)
        self._ctls.append(ctl)
        self._seeds.append(seed)
        self._watched = False
        self._inputs = list(seed.inputs)
        self._grounded = set()
        self._order = None
        self._opened = len(ctl.symbolic_atoms)
        self.version += 1

    def rewind(self, before: int) -> bool:
        """Take back everything grounded from step ``before`` on (an order not
        kept, a run of time taken back), down to the newest window opened before
        it: the windows after it are dropped, it is opened again from its seed
        and grounded up to its first step, which becomes ``now``; the caller
        gives again the orders from that step on. ``False`` when no window opened
        before ``before`` (then only ``reset`` starts again)."""
        kept = [k for k, seed in enumerate(self._seeds) if seed is not None and seed.step < before]
        if not kept:
            return False
        k = kept[-1]
        seed = self._seeds[k]
        assert seed is not None
        del self._ctls[k:]
        del self._seeds[k:]
        self._fresh.on = False
        self._seeded(seed)
        self.now = seed.step
        self._ground(self._step_parts([("step", [Number(seed.step + 1)])]), ())
        self._advance_sends(seed.step + 1)
        self.now = seed.step + 1
        return True

    @property
    def _encodings(self) -> Encodings:
        return encodings()

    def _alive(
        self, number: int, parts: list[tuple[str, list[Symbol]]], facts: list[InputFact]
    ) -> list[tuple[str, list[Symbol]]]:
        """``parts`` of order ``number``, with the parts of their rules that can
        have an instance for it (``Encodings.alive``): by the predicates of the
        order's facts given in this control, and the heads of its rules grounded
        before (by ``order``, for ``decide``)."""
        if not PRUNE:
            return self._whole(parts)
        r = Number(number)
        given: set[Signature] = set()
        held: set[Signature] = set()
        if self._order is not None and self._order[0] == number:
            _, given, held = self._order
        given = given | {
            (f.symbol.name, len(f.symbol.arguments))
            for f in facts
            if f.symbol.type == SymbolType.Function
            and f.symbol.arguments
            and f.symbol.arguments[0] == r
        }
        names = {name for name, _ in parts}
        rules, gives = self._encodings.alive(names, given | self._scenario_given(), held)
        self._order = (number, given, gives)
        args = dict(parts)
        return parts + [(o.part, args[o.of]) for o in rules]

    def _whole(self, parts: list[tuple[str, list[Symbol]]]) -> list[tuple[str, list[Symbol]]]:
        """``parts`` (of one order or several) with the parts of all their rules
        (an order part's rules are parts of their own: ``Encodings``)."""
        rules = self._encodings.order_rules
        return parts + [(o.part, args) for name, args in parts for o in rules if o.of == name]

    def _scenario_given(self) -> set[Signature]:
        """The input predicates an order's facts give that the scenario gives too."""
        if self._in_scenario is None:
            inputs = load_program(ENCODINGS).inputs
            self._in_scenario = {
                sig
                for o in self._encodings.order_rules
                for sig in o.needs
                if sig in inputs and self.scenario.atoms_of(*sig)
            }
        return self._in_scenario

    def order(self, number: int, step: int, facts: Iterable[InputFact]) -> Model:
        """Ground order ``number`` (given at ``step``): whom it concerns, who can be reached."""
        r = Number(number)
        facts = list(facts)
        self._fresh.atoms = []
        if not self._watched:  # the messages there are already, to tell the new ones
            self._sent = set(_facts_of(self._control(), *MESSAGE))
        self._order = None
        parts = self._alive(number, [("order", [r]), ("send", [r, Number(step)])], facts)
        self._observed(parts, facts)
        return self.model()

    def decide(self, number: int, step: int, facts: Iterable[InputFact]) -> Model:
        """Ground the rest of order ``number`` with the planner's ``facts`` and solve;
        ``fresh`` then holds the messages the order sent."""
        r = Number(number)
        facts = list(facts)
        parts: list[tuple[str, list[Symbol]]] = [("decide", [r]), ("sent", [r, Number(step)])]
        if self._order is not None and self._order[0] == number:
            parts = self._alive(number, parts, facts)
        else:  # (its ``order`` was not grounded in this control: every rule)
            parts = self._whole(parts)
        self._observed([*parts, ("state", [r])], facts)
        if self._watched:
            self._fresh.atoms = [a for a in self._fresh.atoms if a.name == MESSAGE[0]]
        else:
            sent, self._sent = self._sent, set()
            self._fresh.atoms = [s for s in _facts_of(self._control(), *MESSAGE) if s not in sent]
        return self.model()

    def _observed(self, parts: list[tuple[str, list[Symbol]]], facts: Iterable[InputFact]) -> None:
        """``_ground``, with the observer switched on where it is registered (the
        event atoms it keeps are then the messages, as they are added)."""
        self._fresh.on = self._watched
        try:
            self._ground(parts, facts)
        finally:
            self._fresh.on = False

    def advance(self, checkpoint: bool = False) -> Model:
        """Ground the move to the next step, and the deliveries it makes possible;
        ``fresh`` then holds the event atoms of the new step. A ``checkpoint``
        opens a new window before the step whatever the size of the control (so
        that the orders of the new step can be taken back without grounding the
        steps before it again: ``Session._reasoner``)."""
        if self.now is None:
            raise RuntimeError("the reasoner was not reset")
        t = self.now + 1
        self._ground(self._step_parts([("settle", [Number(t - 1)])]), ())
        if self.window and (
            checkpoint or len(self._control().symbolic_atoms) >= self.window * self._opened
        ):
            self._next_window()
        self._watch()
        self._fresh.atoms = []
        self._fresh.on = True
        try:
            self._ground(self._step_parts([("step", [Number(t)])]), ())
            self._advance_sends(t)
        finally:
            self._fresh.on = False
        self.now = t
        return self.model()

    def _watch(self) -> None:
        """Register the observer on the newest control, if it is not yet."""
        if not self._watched:
            self._control().register_observer(self._fresh)
            self._watched = True

    @property
    def fresh(self) -> list[Symbol]:
        """The event atoms (``EVENTS``) of the last step ``advance`` grounded, or
        the messages (``message/4``) of the last order (``order`` and ``decide``):
        those its ground calls added."""
        return list(self._fresh.atoms)

    def _advance_sends(self, t: int) -> None:
        waiting = sorted(
            {
                a.symbol.arguments[0].number
                for a in self._control().symbolic_atoms.by_signature("awaits", 3)
                if a.symbol.arguments[2] == Number(t)
            }
        )
        if waiting:
            parts: list[tuple[str, list[Symbol]]] = []
            for r in waiting:
                parts += [("send", [Number(r), Number(t)]), ("sent", [Number(r), Number(t)])]
            self._ground(self._whole(parts), ())

    def query(self, number: int, facts: Iterable[InputFact]) -> Model:
        """Ground question ``number`` and solve: the part ``query(q)`` with the
        part of the question's form, ``query_F(q)`` (encodings/questions.lp),
        and no other form's rules."""
        facts = list(facts)
        q = Number(number)
        parts: list[tuple[str, list[Symbol]]] = [(QUERY, [q])]
        for fact in facts:
            symbol = fact.symbol
            if symbol.match(QUERY, 2) and symbol.arguments[0] == q:
                form = symbol.arguments[1]
                if form.type == SymbolType.Function and f"{QUERY}_{form.name}" in _form_parts():
                    parts.append((f"{QUERY}_{form.name}", [q]))
        self._ground(parts, facts)
        return self.model()

    def begin(self) -> None:
        """A new sentence: its reasoning gets ``time_limit`` seconds from now."""
        self.deadline = time.monotonic() + self.time_limit

    def _check_limits(self) -> None:
        """Between ground calls (a call itself cannot be interrupted): stop a
        sentence past its time limit, or when the process holds more memory than
        ``memory_limit``."""
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise InputError(f"Unable: reasoning took longer than {self.time_limit:g} s")
        # The peak so far is cheap to read; only past the limit is the size now read.
        # What a refused sentence grounded is dropped (``forget``), but clingo keeps
        # every symbol it made for the life of the process: so after a refusal, a
        # sentence is refused only when it grows the memory further
        # (``MEMORY_SLACK`` over what the refused one left), not for what it left.
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        if peak > self.memory_limit:
            now = resident_bytes()
            if now > self.memory_limit and now > self._floor + MEMORY_SLACK:
                self.forget()
                raise InputError(
                    f"Unable: grounding needs more than {size_text(self.memory_limit)} of memory"
                )

    def forget(self) -> None:
        """Drop every control (and what was grounded on them): the next sentence
        finds the reasoner not ``ready`` and grounds the session again."""
        self._ctls = []
        self._seeds = []
        self._watched = False
        self._fresh = _Fresh()
        self.now = None
        _release_memory()
        self._floor = resident_bytes()

    def _ground(
        self,
        parts: list[tuple[str, list[Symbol]]],
        facts: Iterable[InputFact],
        ctl: clingo.Control | None = None,
    ) -> None:
        """Ground ``parts`` with ``facts`` on the newest control (or on ``ctl``,
        a window being opened, whose facts are the ones given to ``reset``)."""
        self._check_limits()
        facts = list(facts)
        if ctl is None:
            ctl = self._control()
            self._inputs.extend(facts)
            self._grounded.update(name for name, _ in parts)
        if facts:
            with ctl.backend() as backend:
                for fact in facts:
                    backend.add_rule([backend.add_atom(fact.symbol)])
        self._encodings.give(ctl, (name for name, _ in parts), self._added.setdefault(ctl, set()))
        ctl.ground(parts)
        self.version += 1
        self._check_limits()

    def _step_parts(self, parts: list[tuple[str, list[Symbol]]]) -> list[tuple[str, list[Symbol]]]:
        """``parts`` with the parts of the rules of the step parts among them
        (``StepRule``) that can have an instance when they are grounded on the
        newest control (with no facts, as a step is).

        A rule is left out when a predicate of one of its positive body literals
        has no atom in the control and is not the head of a rule kept (the least
        fixpoint). A rule is instantiated only at the ground call of its part,
        from the atoms there are then, so it would have had no instance: the
        ground program is the same. A predicate once seen
        with an atom in a control keeps it (``_present``). In a step of the
        paper's network about half the rules are left out, and each costs the
        grounder 20-40 us a call whether or not it has an instance."""
        steps = {name: args for name, args in parts if name in STEP_PARTS}
        if not steps:
            return parts
        enc = self._encodings
        rules, needs = enc.steps_of(frozenset(steps))
        if not PRUNE or ANY in enc.step_heads:
            return parts + [(r.part, steps[r.of]) for r in rules]
        ctl = self._control()
        seen = self._present.setdefault(ctl, set())
        seen.update(_with_atoms(ctl, needs - seen - enc.step_heads))
        have = seen | enc.step_heads
        kept: set[str] = set()
        left = list(rules)
        while True:
            now = [r for r in left if r.needs <= have]
            if not now:
                break
            kept.update(r.part for r in now)
            have.update(r.gives for r in now)
            left = [r for r in left if r.part not in kept]
        return parts + [(r.part, steps[r.of]) for r in rules if r.part in kept]

    def _control(self) -> clingo.Control:
        if not self._ctls:
            raise RuntimeError("the reasoner was not reset")
        return self._ctls[-1]

    def model(self) -> Model:
        """The answer set of everything grounded so far. The parts are stratified,
        so the grounder has decided every atom (each is a fact) and there is
        nothing left to search: the model is read where the grounder left it."""
        self._control()
        return Model(self._ctls)

    def solve(self) -> Model:
        """The answer set of everything grounded so far, found by the solver
        (within the time limit): for a check that the facts are consistent."""
        ctl = self._control()
        left = self.time_limit
        if self.deadline is not None:
            left = max(0.0, self.deadline - time.monotonic())
        with ctl.solve(async_=True) as handle:
            if not handle.wait(left):
                handle.cancel()
                raise InputError(f"Unable: reasoning took longer than {self.time_limit:g} s")
            result = handle.get()
        if not result.satisfiable:
            raise InputError("Unable: the facts of this session contradict each other")
        return Model(self._ctls)
