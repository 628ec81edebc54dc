"""The explain stage: justifications built from the reasoning itself.

A justification is a graph of ``Step``s.  A step is an atom that holds in the
answer set (or, for why-not, one that does not), the rule of the encodings that
derived it (file:line) and its premises: for an atom that holds, the atoms of a
ground instance of that rule whose body is true (negated atoms appear as steps
that do not hold); for an atom that does not hold, the condition that failed in
each way it could have been derived.  Leaves are given facts: the scenario's
(file:line) and those made from the manager's sentences (turn and words).

Derivations are found top-down in the model (``assistant.explain.match``): nothing is
grounded or solved again, so an explanation costs a few index look-ups per
step.  When an atom has several derivations, the one with fewest steps is
shown, and the explanation says that others exist.  Predicates whose doc
comment says ``hide`` are bookkeeping: their steps stay in the graph (so that
every step's premises are exactly a rule body) but are marked ``hidden``, and
renderings pass through them.
"""

from __future__ import annotations

import gc
import re
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from functools import cache
from itertools import repeat
from operator import attrgetter
from typing import Any, NamedTuple

from clingo import Symbol

from assistant.core.values import ANY, Atom, Value, native, text
from assistant.explain.match import Evaluator, Failure, Instance, failures, instances
from assistant.explain.symmetry import BLANK, AgentSlots, Signatures, agent_slots
from assistant.explain.tables import Table
from assistant.explain.unify import call_pattern
from assistant.language.english import ranges
from assistant.world.rules import Cmp, Doc, Program, Rule

INFINITY = 10**9
#: About how many atoms, steps and look-ups an explainer keeps from one
#: explanation for the next (``Explainer._begin``).
KEPT = 20_000
#: How many rules (for a shape of call) one explanation may compile to Python
#: (``plans._Plan``): compiling is paid once per process, spread over the first
#: explanations, so that none of them pays for all (about 0.3 ms a rule).
COMPILES = 6
#: ... and an explainer's first explanation none: it is the one the manager waits
#: for after an order (interpreting its rules costs less than compiling them
#: once); the next explanations compile them.
FIRST_COMPILES = 0
#: How many explanations ``why_each`` keeps to give again, renamed.
SHAPES = 256
#: ``why_each`` reads derived predicates this many times later than ``why`` (it
#: searches once per kind of agent: a few times, not once per agent).
DEFER_READS = 16
#: ``why`` of at least this many atoms shares derivations between interchangeable
#: agents (reading every agent's given facts costs about a search for a thousand).
SHARE_FROM = 16


class Step(NamedTuple):
    """One step of a justification (immutable; a named tuple, which is built
    several times faster than a frozen dataclass: an explanation has dozens)."""

    id: int
    atom: str
    holds: bool
    text: str
    source: str
    rule: str | None
    premises: tuple[int, ...]
    hidden: bool = False
    leaf: bool = False

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "atom": self.atom,
            "holds": self.holds,
            "text": self.text,
            "source": self.source,
            "rule": self.rule,
            "premises": list(self.premises),
            "hidden": self.hidden,
            "leaf": self.leaf,
        }


@dataclass(frozen=True)
class Explanation:
    """A justification graph, premises before conclusions; ``roots`` are the
    conclusions asked about (ids), the last step is the last of them."""

    steps: tuple[Step, ...]
    roots: tuple[int, ...]
    others: bool = False

    @property
    def conclusion(self) -> Step:
        return self.step(self.roots[-1])

    def step(self, id: int) -> Step:
        return self.steps[id - 1]

    def shown_premises(self, step: Step) -> list[Step]:
        """The premises of a step as shown: hidden steps passed through, and a
        premise left out when another shown premise already rests on it."""
        direct = self._visible(step.premises)
        below = self._ancestors([p.id for p in direct])
        return [p for p in direct if p.id not in below]

    def _visible(self, ids: Iterable[int]) -> list[Step]:
        out: list[Step] = []
        seen: set[int] = set()

        def walk(ids: Iterable[int]) -> None:
            for i in ids:
                if i in seen:
                    continue
                seen.add(i)
                s = self.step(i)
                if s.hidden:
                    walk(s.premises)
                else:
                    out.append(s)

        walk(ids)
        return out

    def _ancestors(self, ids: Iterable[int]) -> set[int]:
        """Every step one of the steps ``ids`` rests on, through any number of
        premises (one walk for them all)."""
        out: set[int] = set()
        todo = [i for id in ids for i in self.step(id).premises]
        while todo:
            i = todo.pop()
            if i not in out:
                out.add(i)
                todo.extend(self.step(i).premises)
        return out

    def leaves(self) -> list[Step]:
        """The given facts the explanation rests on."""
        return [s for s in self.steps if s.leaf and s.holds]

    def to_json(self) -> list[dict[str, Any]]:
        return [s.to_json() for s in self.steps]


class _Node:
    """A step under construction, keyed by (atom, holds) (a plain class with
    slots: an explanation makes dozens, ``_finish`` reads each once)."""

    __slots__ = (
        "key",
        "atom",
        "holds",
        "text",
        "source",
        "rule",
        "leaf",
        "premises",
        "many",
        "budget",
    )

    def __init__(
        self, key: Key, text: str, source: str, rule: str | None, leaf: bool = False
    ) -> None:
        self.key = key
        self.atom, self.holds = key
        self.text = text
        self.source = source
        self.rule = rule
        self.leaf = leaf
        self.premises: list[Key] = []
        #: For a replay (``Explainer._replay``): whether the atom has other
        #: derivations, and how many levels deeper a why-not went from it.
        self.many = False
        self.budget = 0


Key = tuple[Atom, bool]
_KEY = attrgetter("key")


class _Template:
    """The derivation of an atom about one agent, to be given again for agents
    interchangeable with it (``Explainer.why_each``, and ``why`` of many atoms):
    its nodes in the order of their steps; for each whose atom names the agent,
    how to write it for another (``_Renaming``); ``named``: the other agents its
    atoms name.  It is ``usable`` unless an atom that does not name the agent
    rests on one that does: the search finds that atom's derivation again as it
    is, not renamed."""

    __slots__ = (
        "order",
        "root",
        "others",
        "agent",
        "renamed",
        "by_key",
        "nodes",
        "named",
        "usable",
        "quick",
        "slow",
        "_expl",
    )

    def __init__(
        self,
        order: list[_Node],
        root: Atom,
        others: bool,
        agent: Value,
        ex: Explainer,
        expl: Explanation | None = None,
    ) -> None:
        self.order = order
        self.root = root
        self.others = others
        self.agent = agent
        self._expl = expl
        self.renamed: list[_Renaming] = []
        self.nodes = {n.key: n for n in order}
        self.named: set[Value] = set()
        slots = ex._symmetry()
        for i, node in enumerate(order):
            agents = slots.agents(node.atom)
            if agent in agents:
                self.renamed.append(_Renaming(i, node.atom, node.holds, agent, slots, ex))
            self.named |= agents - {agent}
        self.by_key = {(r.atom, r.holds): r for r in self.renamed}
        #: ``Explainer._renamed``: the steps whose clingo text and English are
        #: the template's with the agent's name put in (their index, and the
        #: two cut at the agent), and the others (a given fact's source is its
        #: own, English from a hook is asked again).
        self.quick: list[tuple[int, tuple[str, ...], tuple[str, ...]]] = []
        self.slow: list[_Renaming] = []
        for r in self.renamed:
            node = order[r.index]
            if r.at is not None and r.said is not None and not (node.leaf and node.holds):
                self.quick.append((r.index, r.written, r.said))
            else:
                self.slow.append(r)
        resting = set(self.by_key)  # the nodes that rest on one naming the agent
        grew = True
        while grew:
            grew = False
            for node in order:
                if node.key not in resting and any(p in resting for p in node.premises):
                    resting.add(node.key)
                    grew = True
        self.usable = resting <= set(self.by_key)

    def expl(self, ex: Explainer) -> Explanation:
        """The explanation of the template's own atom."""
        if self._expl is None:
            self._expl = ex._finish(self.order, [(self.root, True)], self.others)
        return self._expl


#: Stands for the agent's word while a step's text is cut at it (``_Renaming``).
_CUT = "\x00"


class _Renaming:
    """One step of a ``_Template`` that names its agent: its atom, where the
    agent is in it (``at``: arguments, when it is not inside a function term),
    and its text as clingo writes it and its English, each cut where the agent
    is named (``None``: the English is not the doc's template filled in)."""

    __slots__ = ("index", "atom", "holds", "agent", "slots", "at", "written", "said")

    def __init__(
        self, index: int, atom: Atom, holds: bool, agent: Value, slots: AgentSlots, ex: Explainer
    ) -> None:
        self.index = index
        self.atom = atom
        self.agent = agent
        self.holds = holds
        self.slots = slots
        paths = slots.of(atom[0], len(atom) - 1)
        self.at: tuple[int, ...] | None = None
        self.written: tuple[str, ...] = ()
        self.said: tuple[str, ...] | None = None
        if not all(len(p) == 1 for p in paths):
            return
        at = tuple(p[0] + 1 for p in paths if atom[p[0] + 1] == agent)
        args = [_CUT if i + 1 in at else text(v) for i, v in enumerate(atom[1:])]
        written = f"{atom[0]}({','.join(args)})"
        if written.count(_CUT) != len(at):
            return
        self.at = at
        self.written = tuple(written.split(_CUT))
        plan = ex._wording_plan(atom, holds)
        if plan is not None:
            parts, fields, words = plan
            words = [_CUT if i + 1 in at else w for i, w in enumerate(words)]
            said = _filled(parts, fields, words)
            if said.count(_CUT) == sum(1 for f in fields if f + 1 in at):
                self.said = tuple(said.split(_CUT))

    def atom_for(self, agent: Value) -> Atom:
        """The atom for ``agent`` (swapped with the template's)."""
        at = self.at
        if at is None:
            return self.slots.rename(self.atom, self.agent, agent)
        atom = self.atom
        if len(at) == 1:
            i = at[0]
            return (*atom[:i], agent, *atom[i + 1 :])
        parts = list(atom)
        for i in at:
            parts[i] = agent
        return tuple(parts)

    def words_for(self, atom: Atom, words: tuple[str, str], ex: Explainer) -> tuple[str, str]:
        """The atom for an agent (``atom_for``) as clingo writes it and in English
        (``words``: the agent so written and in English)."""
        if self.at is None:
            return text(atom), ex._said_of(atom, self.holds)
        cut = self.said
        said = ex._said_of(atom, self.holds) if cut is None else words[1].join(cut)
        return words[0].join(self.written), said

    def step(self, step: Step, agent: Value, words: tuple[str, str], ex: Explainer) -> Step:
        """The step for ``agent`` (see ``words_for``)."""
        atom = self.atom_for(agent)
        shown, said = self.words_for(atom, words, ex)
        source = ex._source_of(atom) if step.leaf and step.holds else step.source
        return tuple.__new__(
            Step,
            (
                step.id,
                shown,
                step.holds,
                said,
                source,
                step.rule,
                step.premises,
                step.hidden,
                step.leaf,
            ),
        )


#: ``map(ids.get, premises, _NEVER)``: a premise not placed gets an id after every step.
_NEVER = repeat(INFINITY)
Describe = Callable[[Atom, bool], str | None]
Source = Callable[[Atom], str | None]
Premises = Callable[[Atom], list[Atom]]


class Explainer:
    """Explains atoms of one model of one program."""

    def __init__(
        self,
        program: Program,
        facts: Callable[[str, int], Iterable[Atom] | Table],
        source: Source,
        describe: Describe | None = None,
        computed: Premises | None = None,
        max_depth: int = 14,
        oracle: Callable[[Atom], bool] | None = None,
        derived: Callable[[str, int], Iterable[Atom]] | None = None,
        read_after: int = 1,
        few: Callable[[str, int], Iterable[Atom] | None] | None = None,
    ) -> None:
        self.program = program
        self.ev = Evaluator(program, facts, oracle, derived, read_after, few)
        self.source = source
        self.describe_hook = describe
        self.computed = computed
        self.max_depth = max_depth
        self._best: dict[Atom, tuple[int, Instance | None, int]] = {}
        #: The English of steps (``describe``) and the sources of given facts,
        #: as found, for the next explanations (``_begin`` bounds them).
        self._said: dict[Key, str] = {}
        self._where: dict[Atom, str] = {}
        self._written: dict[Atom, str] = {}  # atoms as clingo writes them
        self._fails: dict[Atom, list[Key]] = {}  # ``_failed_premises``
        self._leaf: dict[tuple[str, int], bool] = {}
        self._hide: dict[tuple[str, int], bool] = {}
        self._stack: set[Atom] = set()
        self._compiles = FIRST_COMPILES
        #: ``why_each``: each agent's given facts, and explanations to give again.
        self._signatures: Signatures | None = None
        self._unshared = False  # the rules do not leave a renaming of agents as it is
        self._shapes: dict[tuple[Atom, frozenset[Atom]], _Template] = {}
        #: How many explanations ``why_each`` has searched for, and given renamed.
        self.searched = 0
        self.renamed = 0

    def holds(self, atom: Atom) -> bool:
        """Whether an atom holds (derived top-down from the facts)."""
        return self.ev.holds(atom)

    # ------------------------------------------------------------ wording

    def describe(self, atom: Atom, holds: bool) -> str:
        """The English of an atom, from its predicate's templates."""
        if self.describe_hook is not None:
            hooked = self.describe_hook(atom, holds)
            if hooked is not None:
                return hooked
        said = self._wording(atom, holds)
        if isinstance(said, str):
            return said
        template, doc, extra = said
        return fill(template, doc, atom[1:]) + extra

    def _wording(self, atom: Atom, holds: bool) -> str | tuple[str, Doc, str]:
        """``describe`` without the hook: the text, or (template, doc, what
        follows it) when it is the doc's template filled with the arguments."""
        doc = self.program.doc(atom[0], len(atom) - 1)
        if doc is None:
            return text(atom) if holds else f"not {text(atom)}"
        if holds:
            return doc.text or doc.meaning, doc, ""
        args = atom[1:]
        unknown = {p for p, a in zip(doc.params, args) if a == ANY}
        template = doc.negative or f"it is not so that {doc.text or doc.meaning}"
        if unknown and set(_FIELD.findall(template)) & unknown:
            fitting = [t for t in doc.none if not set(_FIELD.findall(t)) & unknown]
            fitting.sort(key=lambda t: -len(set(_FIELD.findall(t))))
            template = fitting[0] if fitting else f"no case where {doc.text or doc.meaning}"
        extra = ""
        if doc.range and self.is_leaf(atom) and not unknown:
            values = self.siblings(atom)
            if values:
                compressed = {doc.params[-1]: ranges(values)}
                extra = " (" + fill(doc.range, doc, args, compressed) + ")"
        return template, doc, extra

    def _wording_plan(
        self, atom: Atom, holds: bool
    ) -> tuple[tuple[str, ...], tuple[int, ...], list[str]] | None:
        """How ``describe`` words an atom when its text is the doc's template
        filled with its arguments and nothing else: (the text around the fields,
        the argument of each field, the words of the arguments); else ``None``."""
        if self.describe_hook is not None and self.describe_hook(atom, holds) is not None:
            return None
        said = self._wording(atom, holds)
        if isinstance(said, str) or said[2]:
            return None
        template, doc, _ = said
        parts, slots = _pieces(template, doc.params)
        return parts, slots, [_word(v) for v in atom[1:]]

    def siblings(self, atom: Atom) -> list[int]:
        """Values of the last argument for which the atom, otherwise equal, holds."""
        found = self.ev.answers((*atom[:-1], ANY))
        return sorted(a[-1] for a in found if isinstance(a[-1], int))

    def hidden(self, atom: Atom) -> bool:
        sig = (atom[0], len(atom) - 1)
        found = self._hide.get(sig)
        if found is None:
            doc = self.program.doc(*sig)
            found = self._hide[sig] = doc is not None and doc.hide
        return found

    def is_leaf(self, atom: Atom) -> bool:
        sig = (atom[0], len(atom) - 1)
        found = self._leaf.get(sig)
        if found is None:
            found = self._leaf[sig] = self.program.is_input(*sig)
        return found

    def _said_of(self, atom: Atom, holds: bool) -> str:
        """``describe``, once per step while the explainer is kept."""
        key = (atom, holds)
        said = self._said.get(key)
        if said is None:
            said = self._said[key] = self.describe(atom, holds)
        return said

    def _source_of(self, atom: Atom) -> str:
        """Where a given fact that holds comes from (``given`` when unknown)."""
        where = self._where.get(atom)
        if where is None:
            where = self._where[atom] = self.source(atom) or "given"
        return where

    def _begin(self) -> None:
        """Before an explanation: allow it ``COMPILES`` compiled rules (the
        first one ``FIRST_COMPILES``), and forget what was found for earlier
        explanations when it has grown past ``KEPT`` entries: an explanation's
        own atoms are mostly its own (an agent's position, route, coverage), so
        keeping every one would grow the memory with each explanation; what
        several share is found again."""
        kept: tuple[dict[Any, Any], ...] = (
            self._best,
            self._said,
            self._where,
            self._written,
            self._fails,
        )
        if sum(len(d) for d in kept) > KEPT:
            for d in kept:
                d.clear()
        self.ev.trim(KEPT)
        self.ev.allow_compiles(self._compiles)
        self._compiles = COMPILES

    # ------------------------------------------------------------ why

    def best(self, atom: Atom) -> tuple[int, Instance | None, int]:
        """(size, instance, number of derivations) of the smallest derivation of
        ``atom`` (one that does not rest on an atom it is deriving already)."""
        stack = self._stack
        if self.is_leaf(atom):
            extra = self.computed(atom) if self.computed else []
            todo = [p for p in extra if p not in stack]
            if not todo:
                return (1, None, 1)
            stack.add(atom)
            try:
                return (1 + sum(self.best(p)[0] for p in todo), None, 1)
            finally:
                stack.discard(atom)
        cached = self._best.get(atom)
        if cached is not None:
            return cached
        if atom in stack or len(stack) > 80:
            return (INFINITY, None, 0)
        best: tuple[int, Instance | None] = (INFINITY, None)
        count = 0
        stack.add(atom)
        try:
            for rule in self.program.rules_for(atom[0], len(atom) - 1):
                for inst in instances(rule, atom, self.ev):
                    count += 1
                    size = 1 + len(inst.negative)
                    for p in inst.positive:
                        size += self.best(p)[0]
                        if size >= best[0]:
                            break
                    if size < best[0]:
                        best = (size, inst)
        finally:
            stack.discard(atom)
        result = (best[0], best[1], count)
        if best[0] < INFINITY:
            self._best[atom] = result
        return result

    def why(self, *atoms: Atom | Symbol) -> Explanation:
        """The shortest justification of atoms that hold (one graph)."""
        return self._why([_atom(a) for a in atoms])[0]

    def _why(self, goals: list[Atom]) -> tuple[Explanation, list[_Node]]:
        """``why``, and its steps' nodes in the order of the steps.  Of many
        atoms (``SHARE_FROM``), one about an agent interchangeable with the agent
        of one explained before (``assistant.explain.symmetry``) gets the derivation of
        that one, renamed (``_replay``), not searched for."""
        self._begin()
        nodes: dict[Key, _Node] = {}
        order: list[_Node] = []
        others = False
        share = len(goals) >= SHARE_FROM
        with _uncollected() if share else nullcontext():
            for atom in goals:
                if not self.ev.holds(atom):
                    raise ValueError(f"{text(atom)} does not hold")
                template = self._template_for(atom) if share else None
                if template is None:
                    others |= self._true(atom, nodes, order)
                    continue
                t, agent = template
                words = (text(agent), _word(agent))
                others |= self._replay(t, (t.root, True), None, agent, words, {}, nodes, order)
            return self._finish(order, [(a, True) for a in goals], others), order

    def _template_for(self, atom: Atom) -> tuple[_Template, Value] | None:
        """The template an atom's derivation can be made from, and the atom's
        agent (``None``: its own search); a new one is found on its own (in
        another graph) the first time its shape comes."""
        shape = self._shape(atom)
        if shape is None:
            return None
        key, agent = shape
        found = self._shapes.get(key)
        if found is None:
            if len(self._shapes) >= SHAPES:
                return None
            nodes: dict[Key, _Node] = {}
            order: list[_Node] = []
            with self.ev.reads_deferred(DEFER_READS):
                others = self._true(atom, nodes, order)
            found = self._shapes[key] = _Template(order, atom, others, agent, self)
        if not found.usable or agent in found.named:
            return None
        return found, agent

    def _replay(
        self,
        t: _Template,
        key: Key,
        budget: int | None,
        agent: Value,
        words: tuple[str, str],
        mapped: dict[Key, Key],
        nodes: dict[Key, _Node],
        order: list[_Node],
    ) -> bool:
        """``_true`` (``budget`` None) or ``_false`` (``budget``: its limit less
        its depth) of the template's node ``key`` renamed for ``agent``, to
        ``nodes`` and ``order`` as they would place it: a node already placed is
        not placed again, and a why-not reached with another budget than the
        template's is searched for (``mapped``: the keys renamed so far)."""
        renaming = t.by_key.get(key)
        new_key = key if renaming is None else mapped.get(key)
        if new_key is None:
            assert renaming is not None
            new_key = mapped[key] = (renaming.atom_for(agent), key[1])
        if new_key in nodes:
            return False
        node = t.nodes[key]
        if (
            budget is not None
            and not node.leaf
            and budget != node.budget
            and (budget > 0 or node.budget > 0)
        ):
            self._false(new_key[0], nodes, order, 0, budget)
            return False
        if renaming is None:
            new = nodes[key] = node  # names no agent, nor does anything below it
        else:
            atom = new_key[0]
            shown, said = renaming.words_for(atom, words, self)
            source = self._source_of(atom) if node.leaf and node.holds else node.source
            new = nodes[new_key] = _Node(new_key, said, source, node.rule, node.leaf)
            new.many, new.budget = node.many, node.budget
            self._written[atom] = shown
        others = node.many
        by_key = t.by_key
        for p in node.premises:
            if p in by_key:
                q = mapped.get(p)
                if q is not None and q in nodes:
                    continue
            elif p in nodes:
                continue
            if p[1]:
                others |= self._replay(t, p, None, agent, words, mapped, nodes, order)
            else:
                below = (0 if self.hidden(p[0]) else 2) if node.holds else node.budget - 1
                self._replay(t, p, below, agent, words, mapped, nodes, order)
        if renaming is not None:
            new.premises = [mapped.get(p, p) for p in node.premises]
        order.append(new)
        return others

    def why_each(self, atoms: Iterable[Atom | Symbol]) -> Iterator[Explanation]:
        """``why(atom)`` for each atom, in turn.  An atom about one agent that is
        interchangeable with the agent of an atom explained before
        (``assistant.explain.symmetry``) gets that explanation with the agents swapped,
        instead of a search: its English, sources and atoms are its own, the
        steps and their order the other's.  Among derivations of the same size
        this may take another one than ``why`` would."""
        for atom in map(_atom, atoms):
            shape = self._shape(atom)
            if shape is None:
                self.searched += 1
                yield self.why(atom)
                continue
            key, agent = shape
            found = self._shapes.get(key)
            if found is not None and found.usable and agent not in found.named:
                self.renamed += 1
                yield self._renamed(found, atom, agent)
                continue
            self.searched += 1
            with self.ev.reads_deferred(DEFER_READS):
                expl, order = self._why([atom])
            if found is None and len(self._shapes) < SHAPES:
                self._shapes[key] = _Template(order, atom, expl.others, agent, self, expl)
            yield expl

    def _symmetry(self) -> AgentSlots:
        """Where agents are (known once ``_shape`` has found the atom's agent)."""
        assert self._signatures is not None
        return self._signatures.slots

    def _shape(self, atom: Atom) -> tuple[tuple[Atom, frozenset[Atom]], Value] | None:
        """What an atom's explanation depends on but its agent's name: the atom
        with its agent blanked out and the agent's signature (``None`` when
        explanations of it cannot be shared)."""
        if self._signatures is None:
            slots = None if self._unshared else agent_slots(self.program.rules)
            if slots is None:
                self._unshared = True  # asked once, not again for every atom
                return None
            self._signatures = Signatures(slots, self.program.inputs, self.ev.facts)
        slots = self._signatures.slots
        agents = slots.agents(atom)
        if len(agents) != 1:
            return None
        (agent,) = agents
        signature = self._signatures.of(agent)
        if signature is None:
            return None
        return (slots.rename(atom, agent, BLANK), signature), agent

    def _renamed(self, template: _Template, atom: Atom, agent: Value) -> Explanation:
        """The template's explanation with its agent and ``agent`` swapped."""
        self._begin()
        if not self.ev.holds(atom):
            raise ValueError(f"{text(atom)} does not hold")
        words = written, spoken = (text(agent), _word(agent))
        expl = template.expl(self)
        steps = list(expl.steps)
        make = tuple.__new__
        for i, shown, said in template.quick:
            s = steps[i]
            steps[i] = make(
                Step,
                (s[0], written.join(shown), s[2], spoken.join(said), s[4], s[5], s[6], s[7], s[8]),
            )
        for r in template.slow:
            steps[r.index] = r.step(steps[r.index], agent, words, self)
        return Explanation(tuple(steps), expl.roots, expl.others)

    def _true(self, atom: Atom, nodes: dict[Key, _Node], order: list[_Node]) -> bool:
        """Add the derivation of ``atom`` (to ``nodes``, and to ``order`` after its
        premises); ``True`` when it has others."""
        key = (atom, True)
        if key in nodes:
            return False
        if self.is_leaf(atom):
            node = nodes[key] = _Node(
                key, self._said_of(atom, True), self._source_of(atom), None, True
            )
            others = False
            for p in self.computed(atom) if self.computed else []:
                if self.ev.holds(p):
                    others |= self._true(p, nodes, order)
                    node.premises.append((p, True))
            order.append(node)
            return others
        _, inst, count = self.best(atom)
        if inst is None:
            node = nodes[key] = _Node(key, self._said_of(atom, True), "no derivation found", None)
            order.append(node)
            return False
        where = inst.rule.where
        node = nodes[key] = _Node(key, self._said_of(atom, True), where, where)
        others = node.many = count > 1 and not self.hidden(atom)
        premises = node.premises
        for p in inst.positive:
            others |= self._true(p, nodes, order)
            premises.append((p, True))
        for n in inst.negative:
            self._false(n, nodes, order, 0, 0 if self.hidden(n) else 2)
            premises.append((n, False))
        order.append(node)
        return others

    # ------------------------------------------------------------ why not

    def why_not(self, *atoms: Atom | Symbol) -> Explanation:
        """For atoms that do not hold: each way they could have been derived and
        the condition that failed."""
        self._begin()
        nodes: dict[Key, _Node] = {}
        order: list[_Node] = []
        goals = [_atom(a) for a in atoms]
        for atom in goals:
            if self.ev.holds(atom):
                raise ValueError(f"{text(atom)} holds")
            self._false(atom, nodes, order, 0, self.max_depth)
        return self._finish(order, [(a, False) for a in goals], False)

    def _false(
        self, atom: Atom, nodes: dict[Key, _Node], order: list[_Node], depth: int, limit: int
    ) -> None:
        key = (atom, False)
        if key in nodes:
            return
        if self.is_leaf(atom):
            node = nodes[key] = _Node(key, self._said_of(atom, False), "not given", None, True)
            order.append(node)
            return
        rules = self.program.rules_for(atom[0], len(atom) - 1)
        where = ", ".join(r.where for r in rules) or None
        node = nodes[key] = _Node(
            key, self._said_of(atom, False), where or "no rule derives it", where
        )
        node.budget = limit - depth
        if depth < limit:
            for premise in self._failed_premises(atom, rules):
                if premise[1]:
                    self._true(premise[0], nodes, order)
                else:
                    self._false(premise[0], nodes, order, depth + 1, limit)
                if premise not in node.premises:
                    node.premises.append(premise)
        order.append(node)

    def _failed_premises(self, atom: Atom, rules: Iterable[Rule]) -> list[Key]:
        """For each way ``rules`` could have derived ``atom``, the step that stands
        for the condition that failed (once per atom while the explainer is kept):
        every rule has one, unless what failed in it is ``atom`` itself (a
        recursive rule asked the same again) or a comparison."""
        found = self._fails.get(atom)
        if found is None:
            found = self._fails[atom] = []
            for rule in rules:
                for fail in failures(rule, atom, self.ev):
                    premise = self._failed(fail, atom)
                    if premise is not None and premise not in found:
                        found.append(premise)
        return found

    def _failed(self, fail: Failure, asked: Atom) -> Key | None:
        """The step that stands for the condition that failed (``None``: it is
        a comparison, or ``asked`` itself)."""
        lit = fail.failed
        if isinstance(lit, Cmp):
            return None
        if lit.negated:
            found = self.ev.answers(call_pattern(lit.atom, fail.binding))
            return (min(found, key=text), True) if found else None
        atom = call_pattern(lit.atom, fail.binding)
        if _within(atom, asked):
            return None  # a recursive rule asked the same again: the atom itself failed
        return (atom, False)

    # ------------------------------------------------------------ output

    def _finish(self, order: list[_Node], roots: list[Key], others: bool) -> Explanation:
        """Number the steps in ``order``: each was placed after its premises (a
        premise it rests on through itself comes later and is not cited)."""
        ids = dict(zip(map(_KEY, order), range(1, len(order) + 1)))
        root_keys = set(roots)
        steps = []
        written, hidden, get = self._written, self.hidden, ids.get
        make = tuple.__new__  # ``Step(...)``, without its Python-level ``__new__``
        for i, n in enumerate(order, start=1):
            cited = tuple(map(get, n.premises, _NEVER))
            if cited and max(cited) >= i:  # a premise placed after (or not): not cited
                cited = tuple([j for j in cited if j < i])
            atom = written.get(n.atom)
            if atom is None:
                atom = written[n.atom] = text(n.atom)
            steps.append(
                make(
                    Step,
                    (
                        i,
                        atom,
                        n.holds,
                        n.text,
                        n.source,
                        n.rule,
                        cited,
                        hidden(n.atom) and n.key not in root_keys,
                        n.leaf,
                    ),
                )
            )
        return Explanation(tuple(steps), tuple(ids[r] for r in roots), others)


@contextmanager
def _uncollected() -> Iterator[None]:
    """No collection of cycles while a graph of many atoms is built: it makes
    hundreds of thousands of objects and no cycles, and each full collection
    would walk all of them again (a third of the time at 10,000 agents)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _within(atom: Atom, pattern: Atom) -> bool:
    """Whether every atom ``atom`` stands for (``ANY``: any value) is one that
    ``pattern`` stands for."""
    return (
        len(atom) == len(pattern)
        and atom[0] == pattern[0]
        and all(p in (ANY, a) for a, p in zip(atom[1:], pattern[1:]))
    )


def _atom(atom: Atom | Symbol) -> Atom:
    if isinstance(atom, Symbol):
        value = native(atom)
        assert isinstance(value, tuple)
        return value
    return atom


_FIELD = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")


def fill(
    template: str, doc: Doc, args: Iterable[Value], override: Mapping[str, str] | None = None
) -> str:
    """A template with ``{Param}`` replaced by the atom's arguments (a name that
    is not a parameter by ``some``)."""
    words = [_word(value) for value in args]
    if override:
        named = dict(zip(doc.params, words))
        named.update(override)
        words = [named[p] for p in doc.params]
    parts, slots = _pieces(template, doc.params)
    return _filled(parts, slots, words)


def _filled(parts: tuple[str, ...], slots: tuple[int, ...], words: list[str]) -> str:
    """The text around a template's fields, with each field's word."""
    if not slots:
        return parts[0]
    out = [parts[0]]
    n = len(words)
    for slot, part in zip(slots, parts[1:]):
        out.append(words[slot] if 0 <= slot < n else "some")
        out.append(part)
    return "".join(out)


@cache
def _pieces(template: str, params: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """A template cut at its fields: the text around them, and for each field the
    index of its parameter (-1: not a parameter)."""
    parts = _FIELD.split(template)  # text, name, text, name, ..., text
    index = {name: i for i, name in enumerate(params)}
    return tuple(parts[0::2]), tuple(index.get(name, -1) for name in parts[1::2])


def _word(value: Value) -> str:
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return value
    if value == ANY:
        return "some"
    return text(value)


__all__ = ["Explainer", "Explanation", "Step"]


# ------------------------------------------------------------ narration


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def numbered(expl: Explanation) -> list[str]:
    """The explanation as numbered steps in English.

    Hidden steps are passed through; a given fact or a failed condition that only
    one step rests on is said inside that step, a premise several steps share gets
    a number of its own and is cited as "see step N".
    """
    shown = [s for s in expl.steps if not s.hidden]
    premises_of = {s.id: expl.shown_premises(s) for s in shown}
    uses: dict[int, int] = {}
    for s in shown:
        for p in premises_of[s.id]:
            uses[p.id] = uses.get(p.id, 0) + 1
    roots = set(expl.roots)

    def inline(s: Step) -> bool:
        return s.id not in roots and uses.get(s.id, 0) == 1 and (s.leaf or not s.holds)

    number: dict[int, int] = {}
    for s in shown:
        if not inline(s):
            number[s.id] = len(number) + 1

    def said(s: Step, depth: int = 0) -> str:
        text = s.text
        if s.leaf and s.holds:
            cited = [number[p.id] for p in premises_of[s.id] if p.id in number]
            where = [s.source] if s.source else []
            if cited:
                where.append(
                    ("from step " if len(cited) == 1 else "from steps ")
                    + ", ".join(map(str, cited))
                )
            if where:
                text += " (" + ", ".join(where) + ")"
        if not s.holds and not s.leaf and depth < 4:
            reasons = _unique(said(p, depth + 1) for p in premises_of[s.id] if inline(p))
            reasons = [r for r in reasons if r != text]
            if reasons:
                text += ", as " + " and ".join(reasons)
        return text

    lines = []
    for s in shown:
        if s.id not in number:
            continue
        premises = premises_of[s.id]
        cited = [number[p.id] for p in premises if p.id in number]
        parts = _unique(said(p) for p in premises if p.id not in number)
        failed = not s.holds and not s.leaf
        line = f"{number[s.id]}. {_capital(said(s) if s.leaf or failed else s.text)}"
        if cited:
            see = ("see step " if len(cited) == 1 else "see steps ") + ", ".join(map(str, cited))
            line += f" ({see})" if failed else ": " + "; ".join([see, *parts])
        elif parts and not failed:
            line += ": " + "; ".join(parts)
        lines.append(line + ".")
    if expl.others:
        lines.append("(Other derivations exist; this is the shortest.)")
    return lines


def tree_lines(expl: Explanation) -> list[str]:
    """The explanation as an indented tree, conclusion first (shared premises are
    expanded once and cited as "see above" after that). A step that does not
    hold is its negative template, which says so itself: no mark is added (a
    "not:" before it would say the opposite)."""
    out: list[str] = []
    done: set[int] = set()

    def walk(s: Step, depth: int) -> None:
        mark = ""
        where = (
            f" ({s.source})"
            if s.leaf and s.source
            else (f" [{s.rule}]" if s.rule and s.holds else "")
        )
        if s.id in done:
            out.append("  " * depth + f"- {mark}{s.text} (see above)")
            return
        done.add(s.id)
        out.append("  " * depth + f"- {mark}{s.text}{where}")
        for p in expl.shown_premises(s):
            walk(p, depth + 1)

    for r in expl.roots:
        walk(expl.step(r), 0)
    return out


def _unique(items: Iterable[str]) -> list[str]:
    out: list[str] = []
    for item in items:
        if item not in out:
            out.append(item)
    return out
