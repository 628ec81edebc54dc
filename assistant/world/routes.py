"""The route planner: shortest routes in waypoints around closed corridors.

The encodings decide who needs a new route (``wants_route/6``) and check every
route they are given; this module only proposes routes.  Shortest means fewest
waypoints; ties go to the smallest vertiport sequence, compared element by
element (docs/semantics.md).  Dijkstra over ``(length, path)`` keys gives exactly
that order: the first time a vertiport is popped, it is popped with its best key.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

Corridor = tuple[int, int]


@dataclass
class Network:
    """The corridor graph with each corridor's length in waypoints."""

    lengths: Mapping[Corridor, int]
    _out: dict[int, list[tuple[int, int]]] = field(init=False, repr=False)
    _cache: dict[tuple[int, int, frozenset[Corridor], frozenset[int]], tuple[int, ...] | None] = (
        field(init=False, repr=False, default_factory=dict)
    )

    def __post_init__(self) -> None:
        out: dict[int, list[tuple[int, int]]] = {}
        for (u, v), n in sorted(self.lengths.items()):
            out.setdefault(u, []).append((v, n))
        self._out = out

    def shortest(
        self,
        src: int,
        dst: int,
        closed: frozenset[Corridor] = frozenset(),
        avoid: frozenset[int] = frozenset(),
    ) -> tuple[int, ...] | None:
        """The shortest path ``src .. dst`` that uses no closed corridor and enters
        no vertiport of ``avoid``; ``None`` when there is none."""
        key = (src, dst, closed, avoid)
        if key not in self._cache:
            self._cache[key] = self._dijkstra(src, dst, closed, avoid)
        return self._cache[key]

    def _dijkstra(
        self, src: int, dst: int, closed: frozenset[Corridor], avoid: frozenset[int]
    ) -> tuple[int, ...] | None:
        heap: list[tuple[int, tuple[int, ...]]] = [(0, (src,))]
        done: set[int] = set()
        while heap:
            dist, path = heapq.heappop(heap)
            node = path[-1]
            if node in done:
                continue
            done.add(node)
            if node == dst:
                return path
            for nxt, n in self._out.get(node, ()):
                if nxt in done or nxt in avoid or (node, nxt) in closed:
                    continue
                heapq.heappush(heap, (dist + n, (*path, nxt)))
        return None

    def length(self, route: Iterable[int]) -> int:
        """The number of waypoints along a route."""
        stops = list(route)
        return sum(self.lengths.get((a, b), 0) for a, b in zip(stops, stops[1:]))


def plan_route(
    net: Network,
    corridor: Corridor,
    target: int,
    closed: frozenset[Corridor],
    via: int | None = None,
) -> tuple[int, ...] | None:
    """A new route for an agent on ``corridor``: the corridor, then the shortest way
    to ``target`` (through ``via`` first when given), never repeating a vertiport."""
    u, v = corridor
    if via is None or via == target:
        rest = net.shortest(v, target, closed, frozenset({u}))
        return None if rest is None else (u, *rest)
    first = net.shortest(v, via, closed, frozenset({u}))
    if first is None:
        return None
    second = net.shortest(via, target, closed, frozenset({u, *first[:-1]}))
    if second is None:
        return None
    return (u, *first, *second[1:])
