"""From the meaning of a sentence to clingo facts, built as symbols.

User text never becomes ASP source: every fact is a ``clingo.Symbol`` made with
``Function`` and ``Number`` from the dataclasses of ``assistant.language.clauses``.  Each
fact keeps its ``Origin`` (the turn and the words it was made from), so that an
explanation can end in the manager's own words.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

from clingo import Function, Symbol

from assistant.core.values import Atom, atom_of, to_symbol, to_symbols
from assistant.language.clauses import (
    AskCovered,
    ChangeRoute,
    ClearedLanding,
    ClearedTakeoff,
    DetourRoute,
    DetourVia,
    Hold,
    Order,
    ReportClear,
    ReportCongested,
    Resume,
    Span,
)


@dataclass(frozen=True)
class Origin:
    """Where a fact comes from: turn ``turn`` of the session, these words."""

    turn: int
    text: str
    span: Span

    @property
    def words(self) -> str:
        """The manager's words this fact was made from."""
        return self.span.of(self.text)


@dataclass(frozen=True)
class InputFact:
    """A fact given to the reasoner, with where it came from (``None``: the session)."""

    symbol: Symbol
    origin: Origin | None = None

    @cached_property
    def atom(self) -> Atom:
        """The fact as a plain tuple (read from clingo once)."""
        return atom_of(self.symbol)

    @classmethod
    def of_atom(cls, atom: Atom, origin: Origin | None = None) -> InputFact:
        """The fact of a plain tuple: its ``atom`` is known without reading clingo."""
        fact = cls(to_symbol(atom), origin)
        fact.__dict__["atom"] = atom
        return fact

    @classmethod
    def of_atoms(cls, atoms: Sequence[Atom], origin: Origin | None = None) -> list[InputFact]:
        """``[of_atom(a, origin) for a in atoms]``, the symbols made at once (``to_symbols``)."""
        facts = []
        for atom, symbol in zip(atoms, to_symbols(atoms)):
            fact = cls(symbol, origin)
            fact.__dict__["atom"] = atom
            facts.append(fact)
        return facts


def fn(name: str, *args: int | Symbol) -> Symbol:
    """``name(args...)`` as a symbol; ints become numbers."""
    return Function(name, [to_symbol(a) if isinstance(a, int) else a for a in args])


def session_facts(start: int) -> list[InputFact]:
    """The facts that say where the session stands: the step it started at."""
    return [InputFact(fn("start", start))]


def order_facts(
    order: int,
    step: int,
    speaker: int,
    clauses: Sequence[Order],
    origins: Sequence[Origin],
    agent: int | None = None,
) -> list[InputFact]:
    """The facts of order ``order``: who gave it, when, and one group per clause.
    ``agent`` is the addressee when the order is addressed to an agent."""
    first = origins[0] if origins else None
    facts = [
        InputFact(fn("order", order), first),
        InputFact(fn("order_at", order, step), first),
        InputFact(fn("order_by", order, speaker), first),
    ]
    for k, (clause, origin) in enumerate(zip(clauses, origins), start=1):
        facts.extend(InputFact(s, origin) for s in clause_symbols(order, k, clause, agent))
    return facts


def clause_symbols(order: int, k: int, clause: Order, agent: int | None = None) -> list[Symbol]:
    """The symbols of clause ``k`` of an order (``agent``: the addressed agent)."""
    if isinstance(clause, ReportCongested):
        return [fn("congested", order, k, clause.frm, clause.to)]
    if isinstance(clause, DetourVia):
        return [fn("detour_via", order, k, clause.target, clause.via)]
    if isinstance(clause, DetourRoute):
        head = fn("detour_route", order, k, clause.target)
        return [head, *route_symbols(order, k, clause.route)]
    if isinstance(clause, ChangeRoute):
        if agent is None:
            raise ValueError("a change of route is addressed to an agent")
        return [fn("reroute_agent", order, k, agent), *route_symbols(order, k, clause.route)]
    if isinstance(clause, ReportClear):
        return [fn("reopen", order, k, clause.frm, clause.to)]
    if isinstance(clause, (ClearedTakeoff, ClearedLanding, Hold, Resume)):
        if agent is None:
            raise ValueError("a clearance or a hold is addressed to an agent")
        if isinstance(clause, ClearedTakeoff):
            return [fn("takeoff", order, agent)]
        if isinstance(clause, ClearedLanding):
            return [fn("land", order, agent, clause.vp)]
        if isinstance(clause, Hold):
            if clause.waypoint is None:
                return [fn("hold", order, agent)]
            return [fn("hold_at", order, agent, clause.waypoint)]
        return [fn("resume", order, agent)]
    raise TypeError(f"not an order: {clause!r}")


def route_symbols(order: int, k: int, route: Sequence[int]) -> list[Symbol]:
    """``route(R, K, I, X)`` for every stop of a given route."""
    return [fn("route", order, k, i, x) for i, x in enumerate(route, start=1)]


def query_form(question: AskCovered) -> Symbol:
    """The form of a coverage question, as in ``query(Q, Form)``."""
    negated = "not_" if question.negated else ""
    if question.heading_to is None:
        return fn(f"{negated}covered", question.uatm)
    return fn(f"{negated}covered_heading", question.uatm, question.heading_to)
