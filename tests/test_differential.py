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

``test_consistency_matrix`` checks that every reply about one fact agrees with
every other in the same state ("one truth"): after every order of a generated
session (hypothesis draws the scenario, the speakers, the orders and the steps
of time between them) it asks, for every agent, why and why not it was
rerouted, covered by every UATM, relayed to and reached by every UATM, where it
is and its route, and compares the facts the replies state (the JSON ``claim``
of a why) with the orders' reroute / unreachable / unable lists, the coverage
answers, the reference and the audit report of the session's journal.  It
prints how many replies it compared, and fails on any contradiction.
"""

from __future__ import annotations

import argparse
import random
import re
import tempfile
from collections.abc import Callable, Sequence
from functools import cache, partial
from pathlib import Path
from typing import Any

import pytest
from generator import GeneratedScenario, generate, paper
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from reference import Clause, Interpretation, Motion, OrderResult, Reference, pairs

#: The documented reading; the reference can also run the others, for exploring.
READINGS: tuple[Interpretation, ...] = (Interpretation(),)

session_mod = pytest.importorskip("assistant.dialogue.session")
scenario_mod = pytest.importorskip("assistant.world.scenario")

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


# --- The consistency matrix (one truth) ------------------------------------------------
#
# Every reply about one fact agrees with every other reply about it in the same state:
# an order's reroute / unreachable / unable lists, the coverage answers, the why and
# why-not of rerouting, coverage, relay and reach (their ``claim``: the fact the lead
# sentence states), where and route, and the audit report of the session's journal.
# Scenarios are generated; orders come from speakers at every vertiport some UATM
# covers, about corridors inside and outside their authority (the agents' current
# corridors too), with detours and one-agent route changes; after every order every
# question is asked about every agent.  Structured replies only (``Reply.to_json``).


class Matrix:
    """A ``Differential`` session, asked every question about every agent after
    every order; ``contradictions`` lists what disagreed, ``checked`` counts the
    replies compared."""

    def __init__(self, diff: Differential) -> None:
        self.diff = diff
        self.checked = 0
        self.contradictions: list[str] = []
        #: The UATM each kept order went through.
        self.through: dict[int, int] = {}
        #: The coverage answers of the state being asked about, and its step.
        self.covered: dict[int, set[int]] = {}
        self.now = 0
        #: Sentences of explanations about coverage that the coverage answers
        #: contradict (the English of the templates, counted apart).
        self.said: list[str] = []
        self.sentences = 0
        #: How many claims of each fact held and did not (that both were seen).
        self.seen: dict[tuple[str, bool], int] = {}
        #: The kept orders' replies by number, with the step each was given at.
        self.kept: dict[int, tuple[int, dict[str, Any]]] = {}

    def bad(self, sentence: str, what: str) -> None:
        self.contradictions.append(f"seed {self.diff.seed}: {sentence!r}: {what}")

    def ask(self, sentence: str) -> dict[str, Any]:
        self.checked += 1
        return self.diff.handle(sentence)

    # --- Orders -----------------------------------------------------------------

    def order(self, speaker: int, clauses: Sequence[Clause]) -> None:
        diff = self.diff
        allowed = [
            v for v in diff.scenario.speaker_candidates() if diff.ref.denied(v, clauses) is None
        ]
        if speaker not in allowed and allowed and diff.rng.random() < 0.7:
            speaker = diff.rng.choice(allowed)  # mostly one who may give it
        diff.speak_as(speaker)
        sentence = order_sentence(diff.uatm, clauses)
        before = len(diff.session.orders)
        now = diff.session.now
        data = diff.handle(sentence)
        views = {i: expected_order(r.order(diff.speaker, clauses)) for i, r in diff.refs.items()}
        diff.keep(sentence, data, views, lambda v: got_order(data, "kind" not in v))
        self.checked += 1
        if len(diff.session.orders) > before:
            self.kept[int(data["order"])] = (now, data)
            self.through[int(data["order"])] = diff.uatm
            for key in ("reroutes", "unreachable", "unable"):
                self.seen[(key, True)] = self.seen.get((key, True), 0) + len(data.get(key) or [])
        lists = [
            {int(r["agent"]) for r in data.get("reroutes") or []},
            set(data.get("unreachable") or []),
            {int(u["agent"]) for u in data.get("unable") or []},
        ]
        if any(x & y for i, x in enumerate(lists) for y in lists[i + 1 :]):
            self.bad(sentence, f"an agent in two of reroutes/unreachable/unable: {lists}")
        if not set(data.get("held") or []) <= lists[1]:
            self.bad(sentence, f"held {data.get('held')}, not all unreachable: {lists[1]}")
        for inside in data.get("inside") or []:
            u, v = inside["corridor"]
            truly = {a for a, (x, y, _) in diff.ref.positions.items() if (x, y) == (u, v)}
            if set(inside["agents"]) != truly:
                self.bad(sentence, f"inside {u}->{v}: {inside['agents']}, positions: {truly}")

    # --- What the orders say, by agent -----------------------------------------------

    def rerouted_by(self, agent: int) -> int | None:
        """The last kept order whose reply rerouted the agent."""
        found = [n for n, (_, d) in self.kept.items() if agent in _agents(d["reroutes"])]
        return max(found, default=None)

    def concerned_by(self, agent: int) -> int | None:
        """The last kept order whose reply names the agent in a list."""
        found = [
            n
            for n, (_, d) in self.kept.items()
            if agent in _agents(d["reroutes"]) | set(d["unreachable"]) | _agents(d["unable"])
        ]
        return max(found, default=None)

    def sender(self, order: int, agent: int) -> list[int] | None:
        """The ``via`` of the agent in the order's reroutes, or None."""
        for r in self.kept[order][1]["reroutes"]:
            if int(r["agent"]) == agent:
                return [int(m) for m in r["via"]]
        return None

    # --- The matrix -------------------------------------------------------------------

    def claim(self, sentence: str, data: dict[str, Any], fact: str) -> dict[str, Any] | None:
        claim = data.get("claim")
        if data.get("kind") != "explanation" or not isinstance(claim, dict):
            self.bad(sentence, f"no explanation stating a fact: {data.get('text')!r}")
            return None
        if claim.get("fact") != fact:
            self.bad(sentence, f"states {claim} instead of a {fact} fact")
            return None
        key = (fact, bool(claim.get("holds")))
        self.seen[key] = self.seen.get(key, 0) + 1
        self.steps_agree(sentence, data)
        lead = str(data.get("text", "")).split("\n")[0]
        if bool(re.search(r"\bnot\b", lead)) == claim["holds"]:
            self.bad(sentence, f"the lead {lead!r} does not say what it claims: {claim}")
        return claim

    def steps_agree(self, sentence: str, data: dict[str, Any]) -> None:
        """Every step of the explanation about coverage now agrees with the coverage
        answers: as an atom (``covers/3``), and in its English (counted apart)."""
        for step in data.get("steps") or []:
            atom = COVERS.fullmatch(str(step["atom"]))
            if atom is not None:
                m, a, t = map(int, atom.groups())
                if t == self.now and step["holds"] != (a in self.covered.get(m, set())):
                    self.bad(sentence, f"step {step['atom']} {step['holds']}: {self.covered}")
            if step["hidden"]:
                continue
            for problem in self.coverage_sentence(str(step["atom"]), str(step["text"])):
                self.said.append(f"seed {self.diff.seed}: {sentence!r}: {problem}")
            self.sentences += 1

    def coverage_sentence(self, atom: str, text: str) -> list[str]:
        """What an explanation's sentence says of coverage now that is not so."""
        out: list[str] = []
        order = ORDER_OF.match(atom)
        through = self.through.get(int(order.group(1))) if order else None
        for pattern, negated in SAYS_COVERS:
            for found in pattern.finditer(text):
                a, t = int(found.group("a")), int(found.group("t"))
                if t != self.now:
                    continue
                if found.group("m") is not None:
                    ms = [int(found.group("m"))]
                elif found.group("s") is not None:
                    if through is None:
                        continue
                    ms = [through]
                else:  # "no UATM (the speaker's UATM can reach) covers": none does
                    ms, negated = sorted(self.covered), True
                covers = any(a in self.covered.get(m, set()) for m in ms)
                if covers == negated:
                    out.append(f"{atom}: {text!r}, but coverage: {self.covered}")
        return out

    def root(self, data: dict[str, Any]) -> dict[str, Any]:
        steps, roots = data.get("steps") or [], data.get("roots") or []
        return dict(steps[roots[-1] - 1]) if steps and roots else {}

    def questions(self) -> None:
        diff, ref = self.diff, self.diff.ref
        sc = diff.scenario
        now = diff.session.now
        flying = set(ref.active())
        covered: dict[int, set[int]] = {}
        for m in sc.uatms:
            s1 = f"Which agents are covered by UATM {m}?"
            yes = set(self.ask(s1).get("agents") or [])
            s2 = f"Which agents are not covered by UATM {m}?"
            no = set(self.ask(s2).get("agents") or [])
            if yes & no or (yes | no) != flying:
                self.bad(s1, f"covered {sorted(yes)}, not covered {sorted(no)}, flying {flying}")
            covered[m] = yes
        self.covered, self.now = covered, now
        heads = {a: ref.target(a) for a in flying}
        targets = sorted({g for g in heads.values() if g is not None})[:2]
        targets += [v for v in sc.vertiports if v not in heads.values()][:1]
        for m in sc.uatms:
            for g in targets:
                group = {a for a, h in heads.items() if h == g}
                for neg, want in (("", covered[m] & group), ("not ", group - covered[m])):
                    s = f"Which agents heading to vp{g} are {neg}covered by UATM {m}?"
                    got = set(self.ask(s).get("agents") or [])
                    if got != want:
                        self.bad(s, f"{sorted(got)}; covered {sorted(covered[m])}, heading {group}")
            # The shift questions (issue 18) about the same facts.
            s = f"Which agents are heading to vp{g}?"
            got = set(self.ask(s).get("agents") or [])
            if got != {a for a, h in heads.items() if h == g}:
                self.bad(s, f"{sorted(got)}; heading {heads}")
        for a in sorted(sc.agents):
            s = f"Which UATMs can reach agent {a}?"
            reach = self.ask(s).get("uatms") or []
            if any(a not in covered[m] for m in reach):
                self.bad(s, f"{reach}, but coverage: {covered}")
        closed = {tuple(c) for c in self.ask("Which corridors are closed?").get("closed") or []}
        for u, v in sorted(sc.corridors())[:6]:
            s = f"Is the corridor from vp{u} to vp{v} still congested?"
            if self.ask(s).get("closed") != ((u, v) in closed):
                self.bad(s, f"the corridors closed: {sorted(closed)}")
        for a in sorted(sc.agents):
            self.about(a, covered, now)

    def about(self, a: int, covered: dict[int, set[int]], now: int) -> None:
        diff, ref = self.diff, self.diff.ref
        uatms = sorted(diff.scenario.uatms)
        # Coverage: both polarities state the answer's fact, and so does the root.
        for m in uatms:
            for neg in ("", "not "):
                s = f"Why is agent {a} {neg}covered by UATM {m}?"
                data = self.ask(s)
                c = self.claim(s, data, "covered")
                if c is None:
                    continue
                if c["holds"] != (a in covered[m]) or (c["agent"], c["uatm"]) != (a, m):
                    self.bad(s, f"claims {c}, the coverage answer: {sorted(covered[m])}")
                root = self.root(data)
                if root.get("atom") != f"covers({m},{a},{now})" or root["holds"] != c["holds"]:
                    self.bad(s, f"claims {c}, explains {root.get('atom')} {root.get('holds')}")
        # Rerouting: both polarities state the same fact, the one the orders' lists say.
        last = self.rerouted_by(a)
        about = self.concerned_by(a)
        said: list[dict[str, Any]] = []
        for neg in ("", "not "):
            s = f"Why was agent {a} {neg}rerouted?"
            data = self.ask(s)
            c = self.claim(s, data, "rerouted")
            if c is None:
                continue
            said.append(c)
            if c["order"] not in self.kept:
                self.bad(s, f"cites order {c['order']}, not an order in force ({list(self.kept)})")
            elif c["holds"] != (last is not None) or (last is not None and c["order"] != last):
                self.bad(s, f"claims {c}; the orders' replies: last rerouted by {last}")
            elif last is None and about is not None and c["order"] != about:
                self.bad(s, f"cites order {c['order']}; the last concerning it is {about}")
            root = self.root(data)
            if root.get("atom") != f"rerouted({c['order']},{a})" or root["holds"] != c["holds"]:
                self.bad(s, f"claims {c}, explains {root.get('atom')} {root.get('holds')}")
        if len(said) == 2 and said[0] != said[1]:
            self.bad(f"Why was agent {a} [not] rerouted?", f"the polarities disagree: {said}")
        order = said[0]["order"] if said and said[0]["order"] in self.kept else None
        # Relay and reach, about the same order.
        for m in uatms:
            for s, fact in (
                (f"Why did UATM {m} relay the new route to agent {a}?", "relayed"),
                (f"Why did UATM {m} reach agent {a}?", "reached"),
                (f"Why did UATM {m} not reach agent {a}?", "reached"),
            ):
                data = self.ask(s)
                c = self.claim(s, data, fact)
                if c is None or order is None:
                    continue
                via = self.sender(order, a)
                holds = via is not None and via[-1] == m and (fact == "reached" or len(via) > 1)
                if c["order"] != order or c["holds"] != holds:
                    self.bad(s, f"claims {c}; order {order}'s reply: via {via}")
                root = self.root(data)
                sent = root.get("atom") in (f"direct({order},{a})", f"relay({order},{a},{m})")
                if sent and root["holds"] != c["holds"] and not (fact == "relayed" and via == [m]):
                    self.bad(s, f"claims {c}, explains {root['atom']} {root['holds']}")
                given_at = self.kept[order][0]
                if holds and given_at == now and a not in covered[m]:
                    self.bad(s, f"claims {c}, but UATM {m} does not cover agent {a}")
        # What the orders' lists say of coverage, at the step they were given.
        for n, (given_at, d) in self.kept.items():
            if given_at != now:
                continue
            via = self.sender(n, a)
            if via is not None and len(via) > 1 and a in covered[via[0]]:
                self.bad(f"order {n}", f"relayed agent {a} though UATM {via[0]} covers it")
            if a in set(d["unreachable"]) and any(a in covered[m] for m in uatms):
                self.bad(f"order {n}", f"agent {a} unreachable but covered: {covered}")
        # Where and route: the reference's, and the last reroute's route.
        s = f"Where is agent {a}?"
        pos = self.ask(s).get("position")
        want = ref.position(a)
        got = None if pos is None else (*pos["corridor"], pos["waypoint"])
        if got != want:
            self.bad(s, f"{got}, the reference: {want}")
        s = f"What is the route of agent {a}?"
        route = self.ask(s).get("route") or []
        if route != (ref.route(a) or []):
            self.bad(s, f"{route}, the reference: {ref.route(a)}")
        held = [n for n, (_, d) in self.kept.items() if a in set(d["unreachable"])]
        if last is not None and not [n for n in held if n > last]:
            routes = [r["route"] for r in self.kept[last][1]["reroutes"] if r["agent"] == a]
            if routes and list(routes[0]) != route[len(route) - len(routes[0]) :]:
                self.bad(s, f"{route}, but order {last} gave it {routes[0]}")

    # --- The audit report ---------------------------------------------------------------

    def audit(self, journal: Path) -> None:
        from assistant.audit.commands import audit_data
        from assistant.audit.reading import read_journal

        data = audit_data(read_journal(journal))
        orders = {int(o["order"]): o for o in data["orders"]}
        if set(orders) != set(self.kept):
            self.bad("audit", f"orders {sorted(orders)}, in force: {sorted(self.kept)}")
        for n, (_, d) in self.kept.items():
            o = orders.get(n)
            self.checked += 1
            if o is None:
                continue
            for key in ("reroutes", "unreachable", "unable"):
                if o[key] != d[key]:
                    self.bad(f"audit order {n}", f"{key}: {o[key]}, the reply: {d[key]}")
        changes = {
            (int(e["order"]), int(x["agent"]))
            for x in data["agents"]
            for e in x["events"]
            if e.get("change")
        }
        said = {(n, int(r["agent"])) for n, (_, d) in self.kept.items() for r in d["reroutes"]}
        self.checked += 1
        if changes != said:
            self.bad("audit", f"route changes by agent {sorted(changes)}, replies: {sorted(said)}")


COVERS = re.compile(r"covers\((\d+),(\d+),(\d+)\)")
ORDER_OF = re.compile(r"[a-z_]+\((\d+),")
#: Sentences of the explanations about coverage: who (a UATM's number, "speaker"
#: for the speaker's UATM, "any" for no UATM), the agent, the step; and whether
#: the sentence says it does not cover.
_WHO = r"(?:UATM (?P<m>\d+)|the speaker's UATM(?P<s>)|no UATM(?P<n>)(?: the speaker's UATM can reach)?)"
SAYS_COVERS: tuple[tuple[re.Pattern[str], bool], ...] = tuple(
    (re.compile(p, re.IGNORECASE), negated)
    for p, negated in (
        (
            _WHO + r" covers agent (?P<a>\d+)(?:'s waypoint)?(?: [a-z ]+?)? at step (?P<t>\d+)",
            False,
        ),
        (_WHO + r" does not cover agent (?P<a>\d+)(?:'s waypoint)? at step (?P<t>\d+)", True),
    )
)


def _agents(rows: Sequence[dict[str, Any]]) -> set[int]:
    return {int(r["agent"]) for r in rows}


def matrix_order(diff: Differential, draw: Callable[..., Any]) -> tuple[int, list[Clause]] | None:
    """An order drawn for the session as it stands: a speaker at any vertiport
    some UATM covers, and a report on a corridor (mostly one some agent's route
    has ahead; or one agents are already in; or any), touching the speaker's
    vertiport or not, a via detour, a report and a via detour, a full route or a
    change of route."""
    sc, ref = diff.scenario, diff.ref
    speaker = draw(st.sampled_from(sc.speaker_candidates()))
    kind = draw(st.sampled_from(["report", "report", "via", "both", "route", "change"]))
    ahead = sorted({c for a in ref.active() for c in pairs(ref.remaining(a))[1:]} - ref.closed)
    current = sorted({(u, v) for (u, v, _) in ref.positions.values()})
    corridors = sorted(ref.wp)
    pool = draw(st.sampled_from([ahead, ahead, ahead, current, corridors])) or corridors
    own = [c for c in pool if speaker in c]
    if own and draw(st.booleans()):
        pool = own  # one the speaker may report on
    report: Clause = ("congested", *draw(st.sampled_from(pool)))
    if kind == "report":
        return speaker, [report]
    if kind in ("via", "both"):
        if draw(st.booleans()):
            via: Clause = diff.via()  # one that concerns some agents
        else:
            target = speaker if draw(st.integers(0, 4)) else draw(st.sampled_from(sc.vertiports))
            via = ("via", target, draw(st.sampled_from([v for v in sc.vertiports if v != target])))
        return speaker, [report, via] if kind == "both" else [via]
    clause = diff.full_route(kind == "change")
    return None if clause is None else (speaker, [clause])


MATRIX_EXAMPLES = 8
#: Orders drawn per scenario (refused ones and those that change nothing included).
MATRIX_ORDERS = 3
#: The fewest replies one scenario's matrix compares (two orders' states at least
#: once in the run; a scenario has 6-10 agents and 2-4 UATMs).
MATRIX_MINIMUM = 1000


@cache
def paper_matrix() -> Matrix:
    """The paper's scenario: a report on the corridor every agent is already in,
    from vp1 (the closure concerns none of them, and every reply says so), then
    the paper's report from vp3, and a detour from vp3; every question after each.
    Made once for the two tests that read it (one worker runs both: their group)."""
    journal_mod = pytest.importorskip("assistant.audit.journal")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "paper.lp"
        scenario = paper()
        path.write_text(scenario.to_asp())
        diff = Differential(0, scenario, path)
        journal = Path(tmp) / "journal.jsonl"
        journal_mod.attach(diff.session, argparse.Namespace(journal=journal, command="ask"))
        matrix = Matrix(diff)
        matrix.order(1, [("congested", 1, 2)])
        [(_, first)] = matrix.kept.values()
        assert first["inside"] == [{"corridor": [1, 2], "agents": [1, 2, 3, 4, 5, 6]}]
        assert not first["reroutes"] and "No agent's" not in first["text"]
        matrix.questions()
        matrix.order(3, [("congested", 2, 3)])
        matrix.order(3, [("via", 3, 7)])
        matrix.questions()
        matrix.audit(journal)
    return matrix


@pytest.mark.xdist_group("paper_matrix")
def test_consistency_matrix_paper() -> None:
    matrix = paper_matrix()
    # No agent heads to vp5: not "every flying agent heading to vp5 is covered".
    for neg in ("", "not "):
        data = matrix.ask(f"Which agents heading to vp5 are {neg}covered by UATM 1?")
        assert data["agents"] == [] and data["text"] == "No flying agent is heading to vp5."
    print(f"paper: {matrix.checked} replies compared; claims: {sorted(matrix.seen.items())}")
    assert not matrix.contradictions, "\n".join(matrix.contradictions[:20])
    assert len(matrix.kept) >= 2 and matrix.checked >= 300


@pytest.mark.xdist_group("paper_matrix")
def test_explanations_agree_with_coverage() -> None:
    """What the explanations' sentences say of coverage now (``UATM 1 covers agent
    3's waypoint at step 1``, ``the speaker's UATM does not cover agent 1 at step
    1``) agrees with the coverage answers."""
    matrix = paper_matrix()
    print(f"paper: {len(matrix.said)} of {matrix.sentences} sentences contradict coverage")
    assert matrix.sentences >= 1000
    assert not matrix.said, "\n".join(matrix.said[:20])


def test_consistency_matrix() -> None:
    journal_mod = pytest.importorskip("assistant.audit.journal")
    tally = {"replies": 0, "states": 0, "scenarios": 0, "sentences": 0}
    said: list[str] = []
    seen: dict[tuple[str, bool], int] = {}
    found: list[str] = []

    @settings(
        max_examples=MATRIX_EXAMPLES,
        deadline=None,
        derandomize=True,
        phases=[Phase.explicit, Phase.generate],  # no shrinking: a failure names its seed
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(seed=st.integers(0, 10_000), data=st.data())
    def one(seed: int, data: st.DataObject) -> None:
        scenario = generate(seed)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"matrix{seed}.lp"
            path.write_text(scenario.to_asp())
            diff = Differential(seed, scenario, path)
            journal = Path(tmp) / "journal.jsonl"
            journal_mod.attach(diff.session, argparse.Namespace(journal=journal, command="ask"))
            matrix = Matrix(diff)
            for _ in range(MATRIX_ORDERS):
                if matrix.kept and data.draw(st.integers(0, 2)) == 0:
                    diff.step()  # time moves on: the orders' facts stay, coverage changes
                drawn = matrix_order(diff, data.draw)
                if drawn is None:
                    continue
                matrix.order(*drawn)
                if matrix.kept:
                    matrix.questions()
                    tally["states"] += 1
            matrix.audit(journal)
        tally["replies"] += matrix.checked
        tally["scenarios"] += 1
        found.extend(matrix.contradictions)
        said.extend(matrix.said)
        tally["sentences"] += matrix.sentences
        for key, n in matrix.seen.items():
            seen[key] = seen.get(key, 0) + n

    one()
    print(
        f"consistency matrix: {tally['replies']} replies compared in {tally['states']} states "
        f"of {tally['scenarios']} scenarios; {len(found)} contradictions; claims: "
        + ", ".join(f"{f} {'holds' if h else 'not'} {n}" for (f, h), n in sorted(seen.items()))
        + f"; {len(said)} of {tally['sentences']} explanation sentences contradict coverage"
        " (test_explanations_agree_with_coverage)"
    )
    assert not found, "\n".join(found[:20])
    assert tally["replies"] >= MATRIX_MINIMUM
