"""Interchangeable agents: when one agent's explanation is another's, renamed.

Two agents are interchangeable when renaming one into the other (and back)
maps the given facts onto themselves and leaves the rules as they are.  The
program's answer set is then mapped onto itself too (a stratified program has
one), and so is every derivation in it: the explanation of ``rerouted(1, 5)``
is that of ``rerouted(1, 3)`` with agent 3 renamed 5.  Explaining every
reroute of a large order then searches once per kind of agent, not once per
agent (``Explainer.why_each``).

The renaming is typed: it changes the arguments that hold agents, not a
waypoint or a step that happens to have the same number.  Which arguments
hold agents is read from the rules (``agent_slots``): the first argument of
``agent/1``, and every argument a rule's variable links to one of them.  The
rules leave a renaming of agents as they are unless they compute with agents
(``A + 1``), order them (``A < B``) or name one (``A != 3``): the first two
turn sharing off, the third leaves that agent out.  Agents are compared by
their given facts (``Signatures``): the facts that name an agent, with the
agent blanked out.  An agent named together with another agent in one fact
is interchangeable with none.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

from assistant.core.values import Atom, Value
from assistant.world.rules import PART, Cmp, Const, Fn, Lit, Op, Rule, Term, Var

#: Where the agents are first known to be: the argument of ``agent/1``.
SEED = ("agent", 1, 0)
#: An agent blanked out of a fact (``Signatures``): no value of the vocabulary.
BLANK: Atom = ("#agent",)

Node = tuple[object, ...]


#: Where an agent is in an atom: ``(i,)`` for argument ``i`` (0 is the first);
#: ``(i, f, n, j)`` for argument ``j`` of the term ``f/n`` that is argument ``i``;
#: and so on down.
Path = tuple[Any, ...]


@dataclass(frozen=True)
class AgentSlots:
    """The arguments that hold agents, for each predicate; ``fixed``: agents the
    rules name."""

    slots: Mapping[tuple[str, int], tuple[Path, ...]]
    fixed: frozenset[Value]

    def of(self, name: str, arity: int) -> tuple[Path, ...]:
        return self.slots.get((name, arity), ())

    def agents(self, atom: Atom) -> set[Value]:
        """The agents an atom names."""
        found: set[Value] = set()
        for path in self.of(atom[0], len(atom) - 1):
            _collect(atom, path, found)
        return found

    def rename(self, atom: Atom, a: Value, b: Value) -> Atom:
        """``atom`` with agents ``a`` and ``b`` swapped."""
        for path in self.of(atom[0], len(atom) - 1):
            atom = _swap(atom, path, a, b)
        return atom


def _collect(value: Any, path: Path, found: set[Value]) -> None:
    i = path[0] + 1
    if len(path) == 1:
        found.add(value[i])
        return
    inner = value[i]
    name, arity = path[1], path[2]
    if isinstance(inner, tuple) and inner[0] == name and len(inner) == arity + 1:
        _collect(inner, path[3:], found)


def _swap(value: Any, path: Path, a: Value, b: Value) -> Any:
    i = path[0] + 1
    inner = value[i]
    if len(path) == 1:
        new = b if inner == a else a if inner == b else inner
    else:
        name, arity = path[1], path[2]
        if not (isinstance(inner, tuple) and inner[0] == name and len(inner) == arity + 1):
            return value
        new = _swap(inner, path[3:], a, b)
    if new is inner:
        return value
    return (*value[:i], new, *value[i + 1 :])


class _Classes:
    """Union-find over argument positions and rule variables."""

    def __init__(self) -> None:
        self.parent: dict[Node, Node] = {}

    def find(self, x: Node) -> Node:
        parent = self.parent.setdefault(x, x)
        while parent != x:
            grand = self.parent.setdefault(parent, parent)
            self.parent[x] = grand
            x, parent = parent, grand
        return x

    def union(self, x: Node, y: Node) -> None:
        rx, ry = self.find(x), self.find(y)
        if rx != ry:
            self.parent[rx] = ry


class _Kinds:
    """What the rules tell of argument positions: which share values (a class of
    ``_Classes``), which are computed, compared by order, or named."""

    def __init__(self, rules: tuple[Rule, ...]) -> None:
        self.classes = _Classes()
        self.computed: set[Node] = set()  # variables in arithmetic, positions it gives
        self.ordered: set[Node] = set()  # variables compared by < <= > >=
        self.named: dict[Node, set[Value]] = {}  # constants at positions, or compared with
        for number, rule in enumerate(rules):
            self.rule = number
            self.atom(rule.head)
            for lit in rule.body:
                if isinstance(lit, Lit):
                    self.atom(lit.atom)
                else:
                    self.comparison(lit)

    def var(self, name: str) -> Node:
        return ("var", self.rule, name)

    def atom(self, fn: Fn) -> None:
        for i, arg in enumerate(fn.args):
            self.walk(arg, _position(fn, i))

    def walk(self, term: Term, at: Node) -> None:
        self.classes.find(at)
        if isinstance(term, Var):
            self.classes.union(self.var(term.name), at)
        elif isinstance(term, Const):
            self.named.setdefault(at, set()).add(term.value)
        elif isinstance(term, Fn):
            for j, arg in enumerate(term.args):
                self.walk(arg, (*at, term.name, len(term.args), j))
        else:
            self.computed.add(at)
            self.computed.update(self.var(name) for name in _variables(term))

    def comparison(self, lit: Cmp) -> None:
        left, right = lit.left, lit.right
        if lit.op in ("=", "!="):
            if isinstance(left, Var) and isinstance(right, Var):
                self.classes.union(self.var(left.name), self.var(right.name))
                return
            if isinstance(left, Var) and isinstance(right, Const):
                self.named.setdefault(self.var(left.name), set()).add(right.value)
                return
            if isinstance(left, Const) and isinstance(right, Var):
                self.named.setdefault(self.var(right.name), set()).add(left.value)
                return
        plain = isinstance(left, Var | Const) and isinstance(right, Var | Const)
        (self.ordered if plain else self.computed).update(self.var(n) for n in lit.names)


@cache
def agent_slots(rules: tuple[Rule, ...], seed: Node = SEED) -> AgentSlots | None:
    """The arguments that hold agents, or ``None`` when the rules do not leave a
    renaming of agents as it is (they compute with agents or order them)."""
    kinds = _Kinds(rules)
    classes, computed, ordered, named = kinds.classes, kinds.computed, kinds.ordered, kinds.named
    agent = classes.find(seed)
    members = [x for x in list(classes.parent) if classes.find(x) == agent]
    if any(x in computed or x in ordered for x in members):
        return None
    slots: dict[tuple[str, int], list[Path]] = {}
    fixed: set[Value] = set()
    for x in members:
        fixed |= named.get(x, set())
        if x[0] == "var":
            continue
        if x[0] == PART:
            return None  # a program part with an agent parameter: not supported
        name, arity = x[0], x[1]
        assert isinstance(name, str) and isinstance(arity, int)
        slots.setdefault((name, arity), []).append(x[2:])
    return AgentSlots({k: tuple(sorted(v)) for k, v in slots.items()}, frozenset(fixed))


def _position(fn: Fn, i: int) -> Node:
    """The node of argument ``i`` of an atom (a program part's by its name)."""
    if fn.name == PART and fn.args and isinstance(fn.args[0], Const):
        return (PART, len(fn.args), fn.args[0].value, i)
    return (fn.name, len(fn.args), i)


def _variables(term: Term) -> set[str]:
    if isinstance(term, Var):
        return {term.name}
    if isinstance(term, Fn):
        return set().union(*(_variables(a) for a in term.args))
    if isinstance(term, Op):
        return _variables(term.left) | _variables(term.right)
    return set()


class Signatures:
    """Each agent's given facts with the agent blanked out: agents with equal
    signatures are interchangeable (``None``: an agent no other is)."""

    def __init__(
        self,
        slots: AgentSlots,
        inputs: Iterable[tuple[str, int]],
        facts: Callable[[str, int], Iterable[Atom]],
    ) -> None:
        self.slots = slots
        found: dict[Value, list[Atom]] = {}
        tangled: set[Value] = set(slots.fixed)
        for name, arity in sorted(inputs):
            at = slots.of(name, arity)
            if not at:
                continue
            if len(at) == 1 and len(at[0]) == 1:  # one argument, not in a term: at once
                i = at[0][0] + 1
                for fact in facts(name, arity):
                    found.setdefault(fact[i], []).append((*fact[:i], BLANK, *fact[i + 1 :]))
                continue
            for fact in facts(name, arity):
                agents = slots.agents(fact)
                if len(agents) > 1:
                    tangled |= agents
                    continue
                if not agents:
                    continue
                (agent,) = agents
                found.setdefault(agent, []).append(slots.rename(fact, agent, BLANK))
        self._of: dict[Value, frozenset[Atom] | None] = {
            a: None if a in tangled else frozenset(fs) for a, fs in found.items()
        }
        for a in tangled:
            self._of[a] = None

    def of(self, agent: Value) -> frozenset[Atom] | None:
        """An agent's signature (an agent no fact names has the empty one)."""
        return self._of.get(agent, frozenset())


__all__ = ["AgentSlots", "Signatures", "agent_slots"]
