"""What a scenario may say, and the plain shapes it is read into.

``VOCABULARY`` is every predicate a scenario may use, with what its atoms mean;
a scenario is facts and rules over these and nothing else (``_ONLY``).
``Location`` is where a statement stands, ``FactRows`` the atoms of one
predicate as plain values (``Scenario.fact_rows``, ``Scenario.rows_of``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

Signature = tuple[str, int]
#: The arguments of an atom, as plain values (``FactRows``).
Row = tuple[Any, ...]


#: Every predicate a scenario may use, with its meaning: the one place to extend
#: the vocabulary (``docs/semantics.md`` explains the paper's ten).
VOCABULARY: Mapping[Signature, str] = {
    ("vp", 1): "vp(V): vertiport V exists",
    ("edge", 2): "edge(U, V): a corridor from U to V",
    ("uatm", 1): "uatm(M): UATM M exists",
    ("agent", 1): "agent(A): agent A exists",
    ("cover", 2): "cover(M, V): UATM M covers vertiport V",
    ("edge_range", 3): "edge_range(U, V, P): waypoint P lies on corridor U -> V",
    ("covered_wp", 4): "covered_wp(U, V, M, P): UATM M covers waypoint P of corridor U -> V",
    ("loc", 5): "loc(A, T, U, V, P): at step T agent A is at waypoint P of corridor U -> V",
    ("plan", 4): "plan(A, T, U, V): at step T agent A's plan uses corridor U -> V",
    ("step", 1): "step(T): step T is known",
    # Optional, used by later issues.
    ("speed", 2): "speed(A, S): agent A flies S waypoints a step (optional)",
    (
        "ready",
        3,
    ): "ready(A, V, T): agent A waits at vertiport V and asks for take-off from step T (optional)",
    ("uatm_link", 2): "uatm_link(M, N): UATM M can talk to UATM N (optional)",
}

_VOCABULARY_TEXT = ", ".join(f"{n}/{a}" for n, a in VOCABULARY)
_ARITY = {name: arity for name, arity in VOCABULARY}
#: Said with every statement refused.
_ONLY = "only facts and rules in the scenario vocabulary are allowed"


@dataclass(frozen=True)
class Location:
    """Where a statement stands: the path as given, the 1-based line, its text."""

    file: str
    line: int
    text: str


@dataclass(frozen=True, eq=False)
class FactRows:
    """The atoms of one predicate of the scenario's model, as plain values.

    For a predicate only fact lines give (``Scenario.fact_rows``): one row of
    arguments per fact line, an interval (``plan(1..5, 1, 3, 4).``) as a
    ``range`` (every value of it; an empty one gives no atom), and the 1-based
    line of each row (``lines[i]`` is the line of ``rows[i]``).  The first
    ``plain`` rows have no interval, the others have one; each group is in the
    file's order.  An atom may be given by several rows.

    For a predicate rules give (``Scenario.rows_of``): the atoms of the model
    (values as ``assistant.core.values`` has them), one row each, but those that
    differ only by consecutive integers at the argument the rules vary, one row
    with a ``range`` there (after the ``plain`` rows: ``_ranged``); and no
    ``lines`` (``Scenario.source_of`` finds the statement of each atom)."""

    name: str
    rows: tuple[Row, ...]
    lines: tuple[int, ...] | None
    plain: int


#: The predicates of the views a ``Scenario`` is made with (vertiports, agents,
#: UATMs, corridors, waypoints, first step), read when loading.
_CORE: tuple[Signature, ...] = (
    ("vp", 1),
    ("agent", 1),
    ("uatm", 1),
    ("edge", 2),
    ("edge_range", 3),
    ("loc", 5),
    ("step", 1),
)
