"""Differential test: the assistant against the plain-Python reference.

For each seed, a scenario from ``tests/generator.py`` is written to a file and
loaded by the assistant; a session asks every question form (every UATM, some
targets), gives orders (a congestion report on a corridor some agents use, a via
order or a report and a via order in one sentence, a full-route order, a change of
route), and asks the questions again.  Every reply is compared with
``tests/reference.py``.

The reference is run under the reading ``docs/semantics.md`` documents
(``Interpretation()``, its defaults): any disagreement fails.  A failure names the seed:
``generate(seed).to_asp()`` rebuilds the scenario.

``test_differential_in_time`` grows it to the issues after (``docs/semantics.md``,
"Time"): 300 scenarios (the paper's size to 200 agents) with speeds, agents
waiting to take off and sparse UATM links (``motion(seed)``); the session is
driven through steps, clearances, holds and orders given as time runs, from
managers who may and may not give them, and after every step the agents'
positions are compared with the reference's simulation.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import pytest
from generator import GeneratedScenario, generate
from reference import Clause, Interpretation, Motion, OrderResult, Reference, pairs

#: The documented reading; the reference can also run the others, for exploring.
READINGS: tuple[Interpretation, ...] = (Interpretation(),)

session_mod = pytest.importorskip("assistant.session")
scenario_mod = pytest.importorskip("assistant.scenario")

SEEDS = [pytest.param(s) for s in range(50)] + [
    pytest.param(s, marks=pytest.mark.slow) for s in range(50, 100)
]


# --- Sentences -------------------------------------------------------------------


def vps(route: Sequence[int]) -> str:
    return ", ".join(f"vp{v}" for v in route)


def clause_text(clause: Clause) -> str:
    kind = clause[0]
    if kind == "congested":
        return f"the corridor from vp{clause[1]} to vp{clause[2]} is congested"
    if kind == "via":
        return f"detour all agents heading to vp{clause[1]} via vp{clause[2]}"
    if kind == "route":
        return f"detour all agents heading to vp{clause[1]} via {vps(clause[2])}"
    raise ValueError(clause)


def order_sentence(uatm: int, clauses: Sequence[Clause]) -> str:
    if clauses[0][0] == "change":
        return f"Agent {clauses[0][1]}, change your route to {vps(clauses[0][2])}."
    return f"UATM {uatm}, " + "; ".join(clause_text(c) for c in clauses) + "."


# --- Comparable views ----------------------------------------------------------------


def expected_order(result: OrderResult) -> dict[str, Any]:
    if result.refused is not None:
        return {"ok": False, "reroutes": []}
    return {
        "kind": "order",
        "ok": result.ok,
        "reroutes": sorted(
            (r["agent"], r["step"], tuple(r["route"]), tuple(r["via"])) for r in result.reroutes
        ),
        "unreachable": sorted(result.unreachable),
        "unable": sorted(u["agent"] for u in result.unable),
    }


def got_order(data: dict[str, Any], refused: bool) -> dict[str, Any]:
    reroutes = sorted(
        (int(r["agent"]), int(r["step"]), tuple(r["route"]), tuple(r["via"]))
        for r in data.get("reroutes") or []
    )
    if refused:
        return {"ok": bool(data.get("ok")), "reroutes": reroutes}
    return {
        "kind": data.get("kind"),
        "ok": bool(data.get("ok")),
        "reroutes": reroutes,
        "unreachable": sorted(data.get("unreachable") or []),
        "unable": sorted(int(u["agent"]) for u in data.get("unable") or []),
    }


# --- The driver ----------------------------------------------------------------------


class Differential:
    """One session of the assistant, shadowed by the reference under every reading."""

    def __init__(
        self, seed: int, scenario: GeneratedScenario, path: Path, motion: Motion | None = None
    ) -> None:
        self.seed = seed
        self.scenario = scenario
        self.path = path
        self.rng = random.Random(seed * 31 + 5)
        self.refs: dict[Interpretation, Reference] = {
            i: Reference(scenario, i, motion) for i in READINGS
        }
        self.transcript: list[str] = []
        self.speaker = self.rng.choice(scenario.speaker_candidates())
        self.uatm = self.ref.speaker_uatm(self.speaker)
        loaded = scenario_mod.load_scenario(path)
        if seed % 2:
            self.session = session_mod.Session(loaded, speaker=None)
            data = self.handle(f"This is the manager of vp{self.speaker}.")
            if not data.get("ok"):
                self.fail("identifying the speaker failed", data, "ok")
        else:
            self.session = session_mod.Session(loaded, speaker=self.speaker)

    @property
    def ref(self) -> Reference:
        """The reference under the first reading still in agreement."""
        return next(iter(self.refs.values()))

    def fail(self, sentence: str, data: dict[str, Any], expected: object) -> None:
        pytest.fail(
            f"seed {self.seed}: {sentence!r} (speaker vp{self.speaker})\n"
            f"  assistant: {data}\n"
            f"  reference: {expected}\n"
            f"  readings left before it: {list(self.refs)}\n"
            f"  earlier sentences: {self.transcript}\n"
            f"  scenario: tests.generator.generate({self.seed}).to_asp(), written to {self.path}",
            pytrace=False,
        )

    def handle(self, sentence: str) -> dict[str, Any]:
        try:
            data: dict[str, Any] = self.session.handle(sentence).to_json()
        except Exception as exc:  # a crash is a difference too
            self.fail(sentence, {"exception": repr(exc)}, "a reply")
            raise
        self.transcript.append(sentence)
        return data

    def keep(
        self,
        sentence: str,
        data: dict[str, Any],
        views: dict[Interpretation, Any],
        got: Callable[[Any], Any],
    ) -> None:
        agreeing = {i: r for i, r in self.refs.items() if got(views[i]) == views[i]}
        if not agreeing:
            distinct = {repr(v): v for v in views.values()}
            self.fail(sentence, data, " | ".join(distinct))
        self.refs = agreeing

    def ask(self, sentence: str, question: Callable[[Reference], set[int]]) -> None:
        data = self.handle(sentence)
        views = {i: ("answer", sorted(question(r))) for i, r in self.refs.items()}
        self.keep(
            sentence, data, views, lambda _: (data.get("kind"), sorted(data.get("agents") or []))
        )

    def speak_as(self, speaker: int) -> None:
        if speaker != self.speaker:
            self.speaker = speaker
            self.uatm = self.ref.speaker_uatm(speaker)
            data = self.handle(f"This is the manager of vp{speaker}.")
            if not data.get("ok"):
                self.fail("identifying the speaker failed", data, "ok")

    def clear(self, kind: str, agent: int, where: int, allowed: Sequence[int]) -> None:
        """A clearance, a hold or a resume, mostly from a manager who may give it."""
        candidates = self.scenario.speaker_candidates()
        allowed = [v for v in allowed if v in candidates]
        if allowed and self.rng.random() < 0.9:
            self.speak_as(self.speaker if self.speaker in allowed else self.rng.choice(allowed))
        else:
            self.speak_as(self.rng.choice(candidates))
        sentence = {
            "takeoff": f"Agent {agent}, cleared for take-off.",
            "land": f"Agent {agent}, cleared to land at vp{where}.",
            "hold": f"Agent {agent}, hold.",
            "resume": f"Agent {agent}, resume.",
        }[kind]
        data = self.handle(sentence)
        views = {i: r.clearance(self.speaker, kind, agent, where) for i, r in self.refs.items()}
        self.keep(sentence, data, views, lambda _: bool(data.get("ok")))

    def step(self) -> None:
        data = self.handle("Next step.")
        views: dict[Interpretation, Any] = {}
        for i, r in self.refs.items():
            r.advance()
            views[i] = sorted((a, u, v, p) for a, (u, v, p) in r.positions.items())
        timeline = data.get("timeline") or [{}]
        got = sorted(
            (x["agent"], *x["corridor"], x["waypoint"]) for x in timeline[-1].get("positions", [])
        )
        self.keep("Next step.", data, views, lambda _: got)

    def run_in_time(self, steps: int) -> None:
        self.order([self.congestion()])
        for k in range(steps):
            ref, rng = self.ref, self.rng
            for a, v in sorted(ref.waiting.items()):
                if ref.asks_from[a] <= ref.now and rng.random() < 0.6:
                    self.clear("takeoff", a, v, [v])
            for a, g in sorted(ref.arrived.items()):
                if rng.random() < 0.6:
                    self.clear("land", a, g, [g])
            flying = ref.active()
            if flying and rng.random() < 0.3:
                a = rng.choice(flying)
                self.clear("hold", a, 0, self.ends(a))
            for a in sorted(ref.halted & set(flying)):
                if rng.random() < 0.5:
                    self.clear("resume", a, 0, self.ends(a))
            if k in (2, 5) and ref.active():
                self.order([self.congestion()])
            self.step()

    def ends(self, agent: int) -> list[int]:
        plan = self.ref.plans.get(agent) or []
        return [plan[0], plan[-1]] if plan else []

    def order(self, clauses: Sequence[Clause]) -> None:
        # Mostly from a manager who may give the order (encodings/authority.lp);
        # now and then from one who may not, which must be refused.
        allowed = [
            v for v in self.scenario.speaker_candidates() if self.ref.denied(v, clauses) is None
        ]
        if allowed and self.rng.random() < 0.85:
            speaker = self.speaker if self.speaker in allowed else self.rng.choice(allowed)
        else:
            speaker = self.rng.choice(self.scenario.speaker_candidates())
        if speaker != self.speaker:
            self.speaker = speaker
            self.uatm = self.ref.speaker_uatm(speaker)
            data = self.handle(f"This is the manager of vp{speaker}.")
            if not data.get("ok"):
                self.fail("identifying the speaker failed", data, "ok")
        sentence = order_sentence(self.uatm, clauses)
        data = self.handle(sentence)
        views = {i: expected_order(r.order(self.speaker, clauses)) for i, r in self.refs.items()}
        self.keep(sentence, data, views, lambda v: got_order(data, "kind" not in v))

    # --- What to say --------------------------------------------------------------

    def questions(self) -> None:
        ref = self.ref
        targets = sorted({t for a in ref.active() if (t := ref.target(a)) is not None})
        targets = self.rng.sample(targets, min(2, len(targets)))
        for m in self.scenario.uatms:
            self.ask(f"Which agents are covered by UATM {m}?", partial(Reference.covered, uatm=m))
            self.ask(
                f"Which agents are not covered by UATM {m}?", partial(Reference.not_covered, uatm=m)
            )
            for g in targets:
                self.ask(
                    f"Which agents heading to vp{g} are covered by UATM {m}?",
                    partial(Reference.heading, uatm=m, target=g, negated=False),
                )
                self.ask(
                    f"Which agents heading to vp{g} are not covered by UATM {m}?",
                    partial(Reference.heading, uatm=m, target=g, negated=True),
                )

    def congestion(self) -> Clause:
        ref = self.ref
        used = sorted({c for a in ref.active() for c in pairs(ref.remaining(a))[1:]} - ref.closed)
        x, y = self.rng.choice(used or sorted(ref.wp))
        return ("congested", x, y)

    def via(self) -> Clause:
        """A via order concerning some agents; mostly one that reroutes some of them."""
        ref = self.ref
        concerning: list[Clause] = []
        routed: list[Clause] = []
        for g in sorted({ref.remaining(a)[-1] for a in ref.active()}):
            for w in self.scenario.vertiports:
                clause = ("via", g, w)
                agents = [a for a in ref.active() if w != g and ref.concerns(clause, a)]
                if agents:
                    concerning.append(clause)
                if any(ref.new_route(clause, a, ref.closed)[0] is not None for a in agents):
                    routed.append(clause)
        if routed and self.rng.random() < 0.8:
            return self.rng.choice(routed)
        if concerning:
            return self.rng.choice(concerning)
        g = ref.remaining(ref.active()[0])[-1]
        return ("via", g, min(w for w in self.scenario.vertiports if w != g))

    def given_route(self, agent: int) -> tuple[int, ...] | None:
        """A route for the agent: some corridors before U, U -> V, a path to its target;
        sometimes one the assistant must refuse, or that misses U -> V."""
        ref = self.ref
        rem = ref.remaining(agent)
        u, v, g = rem[0], rem[1], rem[-1]
        prefix = [u]
        for _ in range(self.rng.randint(0, 2)):
            preds = sorted(a for (a, b) in ref.wp if b == prefix[0] and a not in prefix and a != v)
            if not preds:
                break
            prefix.insert(0, self.rng.choice(preds))
        tails = ref.simple_paths(v, g, ref.closed, set(prefix))
        if not tails:
            return None
        route = [*prefix, *self.rng.choice(tails)]
        fault = self.rng.random()
        if fault < 0.08 and len(route) > 2:
            return tuple(route[:-1])  # does not end at the target
        if fault < 0.16:
            missing = [w for w in self.scenario.vertiports if (route[-2], w) not in ref.wp]
            missing = [w for w in missing if w not in route]
            if missing:
                return (*route[:-1], self.rng.choice(missing), route[-1])  # not a path
        if fault < 0.24 and len(route) > 2:
            return tuple(route[1:]) if route[0] == u else tuple(route)  # may miss U -> V
        return tuple(route)

    def full_route(self, change: bool) -> Clause | None:
        ref = self.ref
        agents = ref.active()
        self.rng.shuffle(agents)
        for a in agents:
            route = self.given_route(a)
            if route is not None:
                return ("change", a, route) if change else ("route", ref.remaining(a)[-1], route)
        return None

    def run(self) -> None:
        self.questions()
        self.order([self.congestion()])
        if self.seed % 3 == 1:
            self.order([self.congestion(), self.via()])
        else:
            self.order([self.via()])
        for change in (False, True):
            clause = self.full_route(change)
            if clause is not None:
                self.order([clause])
        self.questions()


@pytest.mark.parametrize("seed", SEEDS)
def test_differential(seed: int, tmp_path: Path) -> None:
    scenario = generate(seed)
    path = tmp_path / f"seed{seed}.lp"
    path.write_text(scenario.to_asp())
    diff = Differential(seed, scenario, path)
    diff.run()
    print(f"seed {seed}: {len(diff.transcript)} sentences agree; readings left: {list(diff.refs)}")


def motion(seed: int, scenario: GeneratedScenario) -> Motion:
    """Speeds, agents waiting to take off, and UATM links, drawn from the seed."""
    rng = random.Random(seed * 7 + 3)
    located = {a for (a, _, _, _) in scenario.locs}
    speeds = {a: rng.randint(2, 4) for a in sorted(located) if rng.random() < 0.35}
    ready = tuple(
        (a, path[0], rng.randint(1, 3))
        for a, path in scenario.plans
        if a not in located and len(path) > 1 and rng.random() < 0.7
    )
    uatms = list(scenario.uatms)
    links: tuple[tuple[int, int], ...] | None = None
    if len(uatms) > 2 and rng.random() < 0.5:
        rng.shuffle(uatms)
        links = tuple(zip(uatms, uatms[1:]))  # a chain: relays over several links
    return Motion(speeds, ready, links)


def sized(seed: int) -> GeneratedScenario:
    """Mostly the paper's size (6-10 agents); every tenth 20-60 agents; every
    fiftieth 100-200 agents."""
    if seed % 50 == 49:
        n = 200 - (seed // 50) * 20
    elif seed % 10 == 9:
        n = 20 + (seed * 37) % 41
    else:
        return generate(seed)
    return generate(seed, vertiports=8 + n // 25, agents=n, uatms=3 + seed % 3)


@pytest.mark.parametrize("seed", range(300))
def test_differential_in_time(seed: int, tmp_path: Path) -> None:
    scenario = sized(seed)
    moves = motion(seed, scenario)
    path = tmp_path / f"time{seed}.lp"
    path.write_text(scenario.to_asp() + "\n" + moves.asp())
    diff = Differential(seed, scenario, path, moves)
    n = len(scenario.agents)
    diff.run_in_time(steps=3 if n > 90 else 5 if n > 15 else 7)
    print(f"seed {seed}: {len(diff.transcript)} sentences agree")
