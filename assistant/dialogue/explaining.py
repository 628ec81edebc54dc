"""The explainer of a session: the given facts, their sources and the English of
the atoms the route planner and the manager's words give (``Session.explainer``).

An explainer derives what it needs top-down from the scenario's and the
session's facts (``assistant.explain.match``). The given facts are plain values,
not read from clingo where that can be avoided (reading a symbol costs
microseconds, and a scenario has a hundred thousand): ``_given_facts``.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Iterable, Sequence
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING
from weakref import WeakKeyDictionary

from assistant.core.values import ANY, Atom, Value, atoms_of, to_symbol
from assistant.dialogue.phrasing import chain
from assistant.dialogue.world import _PLANNER, Told, _atoms, _told
from assistant.explain.explainer import Explainer
from assistant.explain.tables import Table
from assistant.language import english as en
from assistant.world.encodings import ENCODINGS
from assistant.world.facts import InputFact, Origin, session_facts
from assistant.world.model import Model
from assistant.world.rules import PART, load_program
from assistant.world.scenario import FactRows, Scenario

if TYPE_CHECKING:
    from assistant.dialogue.session import Session

#: The tables of a scenario's rows (``Scenario.rows_of``), shared by every
#: explainer of every session on the scenario (they never change, and their
#: indexes are built when first used): ``_table``.
_TABLES: WeakKeyDictionary[FactRows, Table] = WeakKeyDictionary()


def _table(rows: FactRows) -> Table:
    """The ``Table`` of a predicate's rows (one per scenario and predicate)."""
    found = _TABLES.get(rows)
    if found is None:
        found = _TABLES[rows] = Table(rows.name, rows.rows, rows.lines, rows.plain)
    return found


@cache
def _file_name(file: str) -> str:
    """The name of a scenario's file, as sources cite it."""
    return Path(file).name


def _merged(
    parts: Sequence[tuple[Told, dict[Atom, Origin], dict[tuple[str, int], Table] | None]],
) -> tuple[Told, dict[Atom, Origin], dict[tuple[str, int], Table]]:
    """The session's facts by predicate and their origins, from those of its
    parts (its own facts, each order kept, the questions and the sentence not yet
    committed), and the tables of the predicates only one part gives atoms of,
    where that part has them made (``CommittedOrder.tables``)."""
    told: Told = {}
    origins: dict[Atom, Origin] = {}
    tables: dict[tuple[str, int], Table] = {}
    for part_told, part_origins, part_tables in parts:
        for sig, atoms in part_told.items():
            if sig in told:
                told[sig] = told[sig] + atoms
                tables.pop(sig, None)
            else:
                told[sig] = atoms
                if part_tables is not None:
                    tables[sig] = part_tables[sig]
        origins.update(part_origins)
    return told, origins, tables


def _given_facts(
    scenario: Scenario,
    model: Model,
    told: Told,
    tables: dict[tuple[str, int], Table] | None = None,
) -> Callable[[str, int], Iterable[Atom] | Table]:
    """The given atoms of each input predicate of the encodings, for a session's
    explainer, equal to those of its controls (``tests/test_explain.py`` checks
    it): a predicate of the scenario's vocabulary is the scenario's
    (``Scenario.rows_of``: plain values, read when loading, from its fact lines
    or its model); ``part`` (the program parts grounded, the reasoner's) is read
    from the controls; any other from the session's facts (``told``: the atoms of
    the orders kept, the questions asked and the sentence not yet committed, all
    in the controls, by predicate)."""

    def facts(name: str, arity: int) -> Iterable[Atom] | Table:
        rows = scenario.rows_of(name, arity)
        if rows is not None:
            return _table(rows)
        if name != PART:
            table = tables.get((name, arity)) if tables else None
            return table if table is not None else told.get((name, arity), [])
        return atoms_of(model.of(name, arity))

    return facts


#: An explainer reads a derived predicate from the answer set when it has been
#: asked about it with unbound arguments this many times (``match.Evaluator``),
#: at once when the answer set has at most ``SMALL_MODEL`` atoms.
READ_AFTER = 64
SMALL_MODEL = 20_000
#: ... and one with at most ``FEW`` atoms when first asked about: 0, one with
#: none (no agent moving yet, no detour clause), which a derivation top-down can
#: take many rule calls to find out; reading a few atoms of every predicate
#: asked about costs about as much as it saves.
FEW = 0


def explainer_of(session: Session, pending: Sequence[InputFact] = ()) -> Explainer:
    """``Session.explainer``: an explainer of ``session`` as it stands (``pending``:
    the facts of a sentence not yet committed), kept on the session while nothing
    is grounded when there is no ``pending``."""
    # A sentence not yet committed is grounded already: read the control as it is.
    model = session.reasoner.model() if pending else session.state_model()
    if (
        not pending
        and session._explainer is not None
        and session._explainer[0] == session.reasoner.version
    ):
        return session._explainer[1]
    # Questions asked before the control was last made again are not in it.
    asked = [f for f in (*session._query_facts, *session._probes) if f.symbol in model]
    start, rest = session_facts(session.start), [*asked, *pending]
    told, origins, tables = _merged(
        [
            (*_told(start, _atoms(start)), None),
            *[(*o.told, o.tables) for o in session.orders],
            (*_told(rest, _atoms(rest)), None),
        ]
    )
    speakers: dict[Value, Value] = {a[1]: a[2] for a in told.get(("order_by", 2), ())}
    facts = _given_facts(session.scenario, model, told, tables)
    scenario, network = session.scenario, session.network
    file_name = scenario.path.name
    made: list[weakref.ref[Explainer]] = []  # the explainer, once made

    def source(atom: Atom) -> str | None:
        if atom[0] in _PLANNER:
            return "the route planner"
        origin = origins.get(atom)
        if origin is not None:
            return f'turn {origin.turn}: "{origin.words}"'
        rows = scenario.fact_rows(atom[0], len(atom) - 1)
        if rows is not None:
            # The first fact line that gives it, as ``Scenario.source_of`` finds it.
            line = _table(rows).line_of(atom)
            return f"{file_name}:{line}" if line is not None else None
        where = scenario.source_of_value(atom)
        return f"{_file_name(where.file)}:{where.line}" if where else None

    def computed(atom: Atom) -> list[Atom]:
        explainer = made[0]() if made else None
        if atom[0] not in _PLANNER or explainer is None:
            return []
        return sorted(explainer.ev.answers(("wants_route", atom[1], atom[2], ANY, ANY, ANY, ANY)))

    def describe(atom: Atom, holds: bool) -> str | None:
        name, args = atom[0], atom[1:]
        explainer = made[0]() if made else None
        if name == "proposal" and holds and explainer is not None:
            # The corridors the planner proposed for the agent (looked up in
            # the explainer's table of proposals, not gathered beforehand).
            pattern = ("proposal", args[0], args[1], ANY, ANY)
            legs = explainer.ev.table(name, len(args)).match(pattern)
            stops = chain({(leg[3], leg[4]) for leg in legs})
            return (
                f"the shortest route for agent {args[1]} around the closed corridors is "
                f"{en.route(stops)} ({network.length(stops)} waypoints)"
            )
        if name == "wants_route" and holds and args[4] == args[5]:
            return (
                f"agent {args[1]} needs a new route from {en.corridor(args[2], args[3])}"
                f" to its target vp{args[5]}"
            )
        if name == "congested" and holds:
            who = f"the manager of vp{speakers[args[0]]}" if args[0] in speakers else "the manager"
            return f"{who} reported {en.corridor(args[2], args[3])} congested"
        if name == "unable" and holds:
            return f"agent {args[1]} cannot be rerouted: {en.reason(to_symbol(args[2]))}"
        if name == "refused" and holds:
            return f"the order is refused: {en.reason(to_symbol(args[1]))}"
        return None

    def holds(atom: Atom) -> bool:
        return to_symbol(atom) in model

    def derived(name: str, arity: int) -> list[Atom]:
        return atoms_of(model.of(name, arity))

    def few(name: str, arity: int) -> list[Atom] | None:
        found = model.few(name, arity, FEW)
        return None if found is None else atoms_of(found)

    # A derived predicate asked about again and again (every reroute of a
    # large order explained) is read from the answer set once; on a small
    # one, reading it at once costs less than deriving any of it.
    small = model.size <= SMALL_MODEL
    explainer = Explainer(
        load_program(ENCODINGS),
        facts,
        source,
        describe,
        computed,
        oracle=holds,
        derived=derived,
        read_after=1 if small else READ_AFTER,
        few=None if small else few,
    )
    made.append(weakref.ref(explainer))
    if not pending:
        session._explainer = (session.reasoner.version, explainer)
    return explainer
