"""The world that conversations share (issue 19): one UATM network's state.

``World`` holds the scenario, the orders standing, time, the sentence count
(turns), the reasoner with what it has grounded, and the caches of its answer
set: everything a reply about the network reads.  A ``Session`` is one
manager's conversation on a world: who speaks, the readback waiting, the last
reply; several sessions can share one world (``Session.on``).

It takes what changes it: ``keep`` an order confirmed, ``take_back`` the last
one, a step (``assistant.dialogue.steps``); ``grounded`` gives the reasoner with
exactly the orders kept, grounding it again after an order not kept.

One writer at a time: a session holds ``lock`` for the whole of a sentence, so
the sentences of two conversations never interleave.  A readback waiting in one
conversation is grounded in the reasoner (so that ``Why?`` can explain it):
when another conversation speaks meanwhile, the reasoner is grounded again
without it (``take_turn``), and the order, if it is then confirmed, is grounded
again with the orders kept.  A readback is only confirmed on the world it was
read back on: when an order was given, undone or time moved since
(``version``), ``correct`` gives nothing and says so.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from itertools import groupby
from operator import itemgetter

from assistant.core.values import Atom, atoms_of
from assistant.dialogue.reply import Reroute, Unable
from assistant.explain.explainer import Explainer
from assistant.explain.tables import Table
from assistant.world.facts import InputFact, Origin, session_facts
from assistant.world.model import Model
from assistant.world.reason import Reasoner
from assistant.world.routes import Network
from assistant.world.scenario import Scenario

__all__ = ["CommittedOrder", "Decision", "World"]


def _atoms(facts: Sequence[InputFact]) -> list[Atom]:
    """The atoms of ``facts``: ``InputFact.atom``, those not read yet read in bulk
    (``atoms_of``) and kept where ``InputFact.atom`` (a cached property) keeps
    its value, so that each fact is read once."""
    unread = [f for f in facts if "atom" not in f.__dict__]
    for f, atom in zip(unread, atoms_of([f.symbol for f in unread])):
        f.__dict__["atom"] = atom
    return [f.atom for f in facts]


#: The session's facts by predicate (name and arity), each in the order given.
Told = dict[tuple[str, int], list[Atom]]
#: A replay of at least this many steps of its window opens a new window before
#: the step it ends at (``World._replay_step``): a window costs about what grounding
#: the opening parts and a few steps costs, so a replay shorter than that is left
#: as it is.
CHECKPOINT_STEPS = 4

#: The predicates of the route planner's facts: their source is the planner.
_PLANNER = ("proposal", "no_proposal")


def _told(facts: Sequence[InputFact], atoms: Sequence[Atom]) -> tuple[Told, dict[Atom, Origin]]:
    """The atoms of ``facts`` (``atoms[i]`` is that of ``facts[i]``) by predicate,
    and the origin of each, but the route planner's (``_PLANNER``).

    A session has tens of thousands of facts, mostly the planner's proposals,
    and the facts of a predicate mostly come together (an order's proposals):
    each run of atoms of one name is taken whole, with built-ins."""
    told: Told = {}
    origins: dict[Atom, Origin] = {}
    end = 0
    for name, run in groupby(map(itemgetter(0), atoms)):
        start, end = end, end + len(list(run))
        group = atoms[start:end]
        sizes = set(map(len, group))
        if len(sizes) == 1:
            told.setdefault((name, sizes.pop() - 1), []).extend(group)
        else:
            for atom in group:
                told.setdefault((name, len(atom) - 1), []).append(atom)
        if name not in _PLANNER:
            origins.update(
                (a, f.origin) for a, f in zip(group, facts[start:end]) if f.origin is not None
            )
    return told, origins


@dataclass(frozen=True)
class Decision:
    """What one order did, read from the answer set."""

    order: int
    step: int
    closed: tuple[tuple[int, int], ...]
    concerned: tuple[int, ...]
    reroutes: tuple[Reroute, ...]
    unreachable: tuple[int, ...]
    unable: tuple[Unable, ...]
    refused: tuple[str, ...]
    #: Agents whose new route is held until a UATM can reach them.
    pending: tuple[int, ...] = ()
    #: Whether a refusal is (also) a matter of authority (encodings/authority.lp).
    denied: bool = False
    #: For each corridor the order reports congested: the agents already inside
    #: it when the order is given (a closure does not concern them).
    inside: tuple[tuple[int, int, tuple[int, ...]], ...] = ()


@dataclass
class CommittedOrder:
    """An order the session keeps: its facts (with origins) and its decision."""

    number: int
    turn: int
    text: str
    facts: list[InputFact]
    decision: Decision
    #: The vertiport of the manager who gave it (None: not known, as in a journal
    #: written before it was kept).
    by: int | None = None

    @property
    def at(self) -> int:
        """The step the order was given at."""
        return self.decision.step - 1

    @cached_property
    def told(self) -> tuple[Told, dict[Atom, Origin]]:
        """The order's atoms by predicate and their origins (``_told``), for explainers."""
        return _told(self.facts, _atoms(self.facts))

    @cached_property
    def tables(self) -> dict[tuple[str, int], Table]:
        """``told`` as tables: what an explainer looks up when no other order gave
        atoms of the predicate. Made when the order is (``Session._order``), so
        that the explanations' first question does not pay for them (a large
        order's proposals are tens of thousands)."""
        tables = {sig: Table.of_atoms(sig[0], atoms) for sig, atoms in self.told[0].items()}
        for table in tables.values():
            table.prepare()  # (their index too: an agent's proposals, by agent)
        return tables


@dataclass(eq=False)
class World:
    """The state of one UATM network, shared by the conversations on it."""

    scenario: Scenario
    time_limit: float = 10.0
    memory_limit: int = 2 << 30
    #: Sentences handled so far, by any conversation (an origin's ``turn N``).
    turn: int = 0
    orders: list[CommittedOrder] = field(default_factory=list)
    #: The answer set the last question read.
    last_model: Model | None = None
    #: Counts every change of what stands: an order given or undone, a step.
    version: int = 0
    #: The conversation whose readback the reasoner holds, not yet given.
    holder: object | None = None
    lock: threading.RLock = field(default_factory=threading.RLock, repr=False)
    # The reasoner's state and the caches of its answer set (``Session``'s).
    state: tuple[int, Model] | None = None
    queries: int = 0
    query_facts: list[InputFact] = field(default_factory=list)
    #: Questions the assistant asked itself before a sentence acts (``Run until
    #: agent A lands``: can it end?), kept apart from the manager's questions
    #: because a refused sentence keeps them (they are in the reasoner).
    probes: list[InputFact] = field(default_factory=list)
    dirty: bool = True
    explainer: tuple[int, Explainer] | None = None
    carry: tuple[int, dict[str, set[tuple[int, ...]]]] | None = None

    def __post_init__(self) -> None:
        self.reasoner = Reasoner(self.scenario, self.time_limit, self.memory_limit)
        self.network = Network(
            {(u, v): self.scenario.edge_length(u, v) for u, v in self.scenario.edges}
        )
        self.start = self.scenario.first_step
        self.now = self.start

    def take_turn(self, conversation: object) -> bool:
        """``conversation`` speaks next: what the reasoner holds of another's
        readback is dropped (it is grounded again from the orders kept). Whether
        the reasoner still holds this conversation's own readback."""
        if self.holder is not None and self.holder is not conversation:
            self.holder = None
            self.dirty = True
        return self.holder is conversation

    def grounded(self) -> Reasoner:
        """The reasoner, grounded with exactly the orders kept, up to step ``now``:
        when what it holds is not that (``dirty``: an order not kept, a readback
        dropped, time taken back), the history is replayed in order (the orders
        of a step, then the move to the next one) from the newest window opened
        before ``now``, or from the start."""
        reasoner = self.reasoner
        if self.dirty or not reasoner.ready:
            # What changed is at step ``now`` or later: start again from the
            # newest window opened before it.
            kept = self.orders
            if reasoner.ready and reasoner.rewind(self.now):
                kept = [o for o in self.orders if reasoner.now is not None and o.at >= reasoner.now]
            else:
                reasoner.reset(session_facts(self.start), self.start)
            self.carry = None
            for o in kept:
                while reasoner.now is not None and reasoner.now < o.at:
                    self._replay_step()
                reasoner.order(o.number, o.at, o.facts)
                reasoner.decide(o.number, o.at, ())
            while reasoner.now is not None and reasoner.now < self.now:
                self._replay_step()
            self.dirty = False
            self.state = None
            self.explainer = None  # of the control before: its version may come again
        return reasoner

    def _replay_step(self) -> None:
        """One step of a replay. The step into ``now`` is a checkpoint when the
        replay went through ``CHECKPOINT_STEPS`` steps or more of its window: an
        order not kept, or undone, at ``now`` then takes back only that step."""
        reasoner = self.reasoner
        assert reasoner.now is not None and reasoner.window_start is not None
        last = reasoner.now + 1 == self.now
        replayed = reasoner.now - reasoner.window_start
        reasoner.advance(checkpoint=last and replayed >= CHECKPOINT_STEPS)

    def keep(self, order: CommittedOrder, confirmed_by: object | None = None) -> None:
        """``order`` takes effect: given, and grounded just now as it stands; or
        ``confirmed_by`` a conversation after its readback, when the reasoner
        holds it only if no other conversation's sentence dropped it meanwhile
        (``take_turn``): else it is grounded with it at the next sentence."""
        self.orders.append(order)
        self.version += 1
        if confirmed_by is None:
            self.dirty = False
            return
        if self.holder is not confirmed_by:
            self.dirty = True
        self.holder = None

    def take_back(self) -> CommittedOrder:
        """Undo the last order kept: the state is as before it (grounded again
        without it at the next sentence)."""
        order = self.orders.pop()
        self.dirty = True
        self.version += 1
        return order
