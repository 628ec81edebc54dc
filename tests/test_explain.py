"""Explanations: built from the reasoning, true to the answer set, readable.

The paper's checks name the atoms an explanation must rest on; the property
tests run over generated scenarios and check every step of every explanation
against the answer set and the cited rule, independently of how it was built.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from clingo import Function, Number, Symbol, SymbolType, parse_term
from generator import generate

from assistant.core.errors import ScenarioError
from assistant.core.resources import default_scenario
from assistant.core.values import atom_of, to_symbol
from assistant.dialogue.session import Session
from assistant.explain.explainer import Explanation, numbered
from assistant.explain.unify import evaluate, unify
from assistant.world.encodings import ENCODINGS
from assistant.world.model import Model
from assistant.world.rules import Cmp, Lit, Rule, load_program
from assistant.world.scenario import load_scenario

PROGRAM = load_program(ENCODINGS)
RULES: dict[str, Rule] = {r.where: r for r in PROGRAM.rules}


def paper_session() -> Session:
    session = Session(load_scenario(default_scenario()), speaker=3)
    reply = session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    assert reply.ok
    return session


def steps_of(data: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {s["atom"]: s for s in data["steps"]}


def test_why_agent_3_rerouted_names_what_the_paper_says() -> None:
    session = paper_session()
    reply = session.handle("Why was agent 3 rerouted?")
    data = reply.to_json()
    assert reply.ok and data["kind"] == "explanation"
    steps = steps_of(data)
    # its position, given by the scenario
    assert steps["loc(3,1,1,2,17)"]["holds"] and steps["loc(3,1,1,2,17)"]["leaf"]
    assert steps["loc(3,1,1,2,17)"]["source"].startswith("paper.lp:")
    # UATM 1 does not cover it, UATM 2 does
    assert steps["covered_wp(1,2,1,17)"]["holds"] is False
    assert steps["covers(2,3,1)"]["holds"] and steps["covered_wp(1,2,2,17)"]["holds"]
    # the congestion report, in the manager of vp3's own words
    report = steps["congested(1,1,2,3)"]
    assert report["leaf"] and "the corridor from vp2 to vp3 is congested" in report["source"]
    assert "manager of vp3" in report["text"]
    # its target, and the relay by UATM 2
    assert "target vp3" in steps["wants_route(1,3,1,2,3,3)"]["text"]
    assert steps["relay(1,3,2)"]["holds"]
    assert data["steps"][-1]["atom"] == "rerouted(1,3)"


def test_why_agent_1_rerouted_names_direct_delivery() -> None:
    session = paper_session()
    data = session.handle("Why was agent 1 rerouted?").to_json()
    steps = steps_of(data)
    assert steps["direct(1,1)"]["holds"]
    assert steps["speaks_through(1,1)"]["holds"]
    assert not any(a.startswith("relay(") for a in steps)


def test_agent_3_explanation_is_short_and_plain() -> None:
    session = paper_session()
    reply = session.handle("Why was agent 3 rerouted?")
    lines = [line for line in reply.text.splitlines() if re.match(r"^\d+\. ", line)]
    assert 0 < len(lines) <= 10
    assert "see step" in reply.text
    words = re.sub(r"\[[^\]]*\]|\([^)]*\.lp:\d+[^)]*\)", "", reply.text)
    assert "_" not in words and "{" not in words
    for name in ("rerouted(", "version(", "covers(", "wants_route", "concerns("):
        assert name not in words
    assert not re.search(r"\b[A-Z]\b(?! ->)", words.replace("UATM", ""))


def test_why_not_names_the_failed_condition() -> None:
    session = paper_session()
    reply = session.handle("Why is agent 3 not covered by UATM 1?")
    assert reply.ok
    assert "does not cover waypoint 17 of the corridor from vp1 to vp2" in reply.text
    assert "waypoints 1-15" in reply.text  # the range, compressed
    steps = steps_of(reply.to_json())
    assert steps["covers(1,3,1)"]["holds"] is False


def test_why_not_rerouted_inside_the_corridor(tmp_path: Path) -> None:
    """An agent already inside the congested corridor: the why-not says so."""
    text = default_scenario().read_text() + "\nloc(7, 1, 2, 3, 4).\nplan(7, 1, 2, 3).\n"
    path = tmp_path / "inside.lp"
    path.write_text(text)
    session = Session(load_scenario(path), speaker=3)
    assert session.handle("UATM 1, the corridor from vp2 to vp3 is congested.").ok
    reply = session.handle("Why was agent 7 not rerouted?")
    assert reply.ok, reply.text
    assert "agent 7 is already inside the corridor from vp2 to vp3" in reply.text.lower()
    steps = steps_of(reply.to_json())
    assert steps["inside(1,7,2,3)"]["holds"]


def test_bad_why_questions() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    assert not session.handle("Why was agent 3 rerouted?").ok  # no order yet
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    # Agent 7 is idle: no order concerned it, and both polarities say so alike.
    reply = session.handle("Why was agent 7 rerouted?")
    assert reply.ok and reply.text.startswith("Agent 7 was in fact not rerouted by order 1")
    other = session.handle("Why was agent 7 not rerouted?")
    assert other.extra["claim"] == reply.extra["claim"]
    assert reply.extra["claim"] == {"fact": "rerouted", "agent": 7, "order": 1, "holds": False}
    reply = session.handle("Why was agent 42 rerouted?")
    assert not reply.ok and "agent 42" in reply.text and "\n" not in reply.text


def test_why_last_answer() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    session.handle("Which agents are covered by UATM 1?")
    reply = session.handle("Why?")
    assert reply.ok
    data = reply.to_json()
    roots = [term(data["steps"][i - 1]["atom"]) for i in data["roots"]]
    assert all(r.name == "answer" for r in roots)
    assert sorted(r.arguments[1].number for r in roots) == [1, 2, 4, 5]


def test_why_after_an_order_that_was_not_kept() -> None:
    """``Why?`` after a refused order explains the refusal (its state is given up
    at the next sentence); after one cancelled at the readback, or undone, it
    says in one line that there is nothing to explain."""
    session = Session(load_scenario(default_scenario()), speaker=3)
    session.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    refused = session.handle("Agent 3, change your route to vp1, vp2, vp3.")
    assert refused.text.startswith("Unable: the order is refused")
    reply = session.handle("Why?")
    assert reply.ok, reply.text
    roots = [term(reply.to_json()["steps"][i - 1]["atom"]) for i in reply.to_json()["roots"]]
    assert {r.name for r in roots} == {"refused", "unable"}
    assert all(r.arguments[0] == Number(2) for r in roots)

    session.handle("Undo")
    reply = session.handle("Why?")
    assert not reply.ok and "Order 1 was undone" in reply.text and "\n" not in reply.text

    session = Session(load_scenario(default_scenario()), speaker=3)
    assert session.handle("UATM 1, the corridor from vp2 to vp3 is congested.", confirm=True).ok
    assert session.handle("negative").ok
    reply = session.handle("Why?")
    assert not reply.ok and "cancelled" in reply.text and "\n" not in reply.text


def test_detail_gives_a_tree() -> None:
    session = paper_session()
    reply = session.handle("Why was agent 3 rerouted in detail?")
    assert reply.ok
    assert reply.text.splitlines()[1].startswith("- order 1 reroutes agent 3")
    assert any(line.startswith("    - ") for line in reply.text.splitlines())


# ------------------------------------------------------------ properties


def term(text: str) -> Symbol:
    """A step's atom as a symbol; ``_`` (an argument a why-not leaves open) as ``ANY``."""
    parsed = parse_term(re.sub(r"(?<=[(,])_(?=[,)])", "any__", text))
    if parsed.type != SymbolType.Function:
        return parsed
    args = [OPEN if a == Function("any__") else a for a in parsed.arguments]
    return Function(parsed.name, args)


#: An argument a why-not leaves open.
OPEN = Function("_")


def holds_in(model: Model, atom: Symbol) -> bool:
    """Whether an atom (possibly with ``_`` arguments) holds in the model."""
    if OPEN not in atom.arguments:
        return atom in model
    return any(
        all(p in (OPEN, q) for p, q in zip(atom.arguments, other.arguments))
        for other in model.of(atom.name, len(atom.arguments))
    )


def check_graph(expl: Explanation, model: Model) -> None:
    """Every step true (or false) in the model, premises first, derived steps'
    premises exactly a body of a ground instance of the cited rule, leaves given."""
    for step in expl.steps:
        atom = term(step.atom)
        assert holds_in(model, atom) == step.holds, step
        assert all(p < step.id for p in step.premises), step
        if not step.holds:
            continue
        if step.leaf:
            assert PROGRAM.is_input(atom.name, len(atom.arguments)), step
            continue
        assert step.rule in RULES, step
        check_instance(RULES[step.rule], atom, [expl.step(p) for p in step.premises], model)


def check_instance(rule: Rule, symbol: Symbol, premises: list[Any], model: Model) -> None:
    """The premises are the body of the instance of ``rule`` with head ``atom``."""
    atom = atom_of(symbol)
    positive = [atom_of(term(p.atom)) for p in premises if p.holds]
    negative = {atom_of(term(p.atom)) for p in premises if not p.holds}
    b: dict[str, Any] = {}
    assert unify(rule.head, atom, b), (rule.where, atom)
    body_pos = [lit for lit in rule.body if isinstance(lit, Lit) and not lit.negated]
    assert len(body_pos) == len(positive), (rule.where, atom, positive)
    pending = list(positive)
    for lit in body_pos:  # each positive literal matches one premise
        match = next((p for p in pending if unify(lit.atom, p, dict(b))), None)
        assert match is not None, (rule.where, lit, pending)
        unify(lit.atom, match, b)
        pending.remove(match)
    for cond in rule.body:
        if isinstance(cond, Cmp):
            left, right = evaluate(cond.left, b), evaluate(cond.right, b)
            if left is None and cond.op == "=" and right is not None:
                unify(cond.left, right, b)
                continue
            assert isinstance(left, int) and isinstance(right, int), (rule.where, cond)
            ok = {
                "=": left == right,
                "!=": left != right,
                "<": left < right,
                "<=": left <= right,
                ">": left > right,
                ">=": left >= right,
            }[cond.op]
            assert ok, (rule.where, cond, b)
    for cond in rule.body:
        if isinstance(cond, Lit) and cond.negated:
            value = evaluate(cond.atom, b)
            if value is None:
                continue  # anonymous variables: checked by holds_in below
            assert isinstance(value, tuple)
            assert to_symbol(value) not in model, (rule.where, value)
            assert value in negative, (rule.where, value, negative)
    for p in positive:
        assert to_symbol(p) in model


def generated_session(seed: int, folder: Path) -> Session:
    """A session on generated scenario ``seed`` after congestion reports on the
    corridors its agents' plans use most."""
    scenario = generate(seed)
    path = folder / f"seed{seed}.lp"
    path.write_text(scenario.to_asp())
    speakers = scenario.speaker_candidates()
    session = Session(load_scenario(path), speaker=speakers[seed % len(speakers)])
    uatm = session.uatm_of(speakers[seed % len(speakers)])
    used: dict[tuple[int, int], int] = {}
    for _, stops in scenario.plans:
        for corridor in zip(stops, stops[1:]):
            used[corridor] = used.get(corridor, 0) + 1
    for (u, v), _ in sorted(used.items(), key=lambda kv: -kv[1])[:2]:
        session.handle(f"UATM {uatm}, the corridor from vp{u} to vp{v} is congested.")
    return session


@pytest.mark.parametrize("seed", range(30))
def test_explanations_are_true_to_the_reasoning(seed: int, tmp_path: Path) -> None:
    session = generated_session(seed, tmp_path)
    model = session.state_model()
    ex = session.explainer()
    rerouted = model.of("rerouted", 2)
    for atom in rerouted[:6]:
        check_graph(ex.why(atom), model)
    covered = model.of("covers", 3)
    for atom in covered[:4]:
        check_graph(ex.why(atom), model)
    orders = {a.arguments[0] for a in model.of("order", 1)}
    agents = sorted(session.scenario.agents)
    for r in sorted(orders)[:1]:
        for a in agents[:8]:
            atom = Function("rerouted", [r, Number(a)])
            if atom not in model:
                expl = ex.why_not(atom)
                assert not expl.conclusion.holds
                check_graph(expl, model)
                assert numbered(expl)


@pytest.mark.parametrize("seed", range(10))
def test_reading_derived_predicates_changes_no_explanation(
    seed: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An explainer that reads derived predicates from the answer set (at once, as
    on a small model, or only those with no atom, when first asked about) explains
    every atom as one that derives them top-down from the facts (never reading
    them): same steps, same text, same roots."""
    import assistant.dialogue.explaining as explaining

    session = generated_session(seed, tmp_path)
    model = session.state_model()
    agents = sorted(session.scenario.agents)[:10]
    asked: list[tuple[bool, Symbol]] = [(True, a) for a in model.of("rerouted", 2)[:8]]
    asked += [(True, a) for a in model.of("covers", 3)[:4]]
    for a in agents:
        for atom in (fn_atom("rerouted", 1, a), fn_atom("covers", 1, a, session.now)):
            if atom not in model:
                asked.append((False, atom))

    def explained(small: int, after: int, few: int = -1) -> tuple[list[Any], list[Any]]:
        monkeypatch.setattr(explaining, "SMALL_MODEL", small)
        monkeypatch.setattr(explaining, "READ_AFTER", after)
        monkeypatch.setattr(explaining, "FEW", few)
        session._explainer = None
        ex = session.explainer()
        out = []
        for holds, atom in asked:
            expl = ex.why(atom) if holds else ex.why_not(atom)
            out.append((expl.to_json(), expl.roots, expl.others, numbered(expl)))
        return out, sorted(ex.ev._answered)

    top_down, none_read = explained(-1, 1 << 30)
    read_at_once, read = explained(1 << 30, 1)
    empty_read, empty = explained(-1, 1 << 30, 0)  # those with no atom, when first asked
    assert none_read == [] and read and empty  # the explainers did work differently
    assert top_down == read_at_once == empty_read


def fn_atom(name: str, *args: int) -> Symbol:
    return Function(name, [Number(a) for a in args])


@pytest.mark.parametrize("seed", range(8))
def test_removing_a_leaf_breaks_or_changes_the_derivation(seed: int, tmp_path: Path) -> None:
    """Every scenario fact an explanation rests on is needed: without it the
    conclusion fails, or it has another derivation that does not use it."""
    session = generated_session(seed, tmp_path)
    model = session.state_model()
    ex = session.explainer()
    targets = model.of("rerouted", 2)[:2] or model.of("covers", 3)[:2]
    scenario_atoms = set(session.scenario.atoms)
    for conclusion in targets:
        expl = ex.why(conclusion)
        leaves = [parse_term(s.atom) for s in expl.leaves()]
        for leaf in [x for x in leaves if x in scenario_atoms][:6]:
            reduced = tmp_path / f"without-{len(list(tmp_path.iterdir()))}.lp"
            reduced.write_text("".join(f"{a}.\n" for a in sorted(scenario_atoms - {leaf})))
            try:
                scenario = load_scenario(reduced)
            except ScenarioError:
                continue  # the scenario no longer makes sense without it
            replay = Session(scenario, speaker=session.speaker)
            for order in session.orders:
                replay.handle(order.text)
            again = replay.state_model()
            if conclusion not in again:
                continue
            other = replay.explainer().why(conclusion)
            assert leaf not in {parse_term(s.atom) for s in other.leaves()}, (
                seed,
                conclusion,
                leaf,
            )


def test_numbers_are_general() -> None:
    """No number of the paper's scenario appears in the encodings: only 0 and 1
    (the state before any order, the next step, the next stop)."""
    numbers: set[int] = set()

    def walk(term: Any) -> None:
        from assistant.world.rules import Const, Fn, Op, Var

        if isinstance(term, Const) and isinstance(term.value, int):
            numbers.add(term.value)
        elif isinstance(term, Fn):
            for a in term.args:
                walk(a)
        elif isinstance(term, Op):
            walk(term.left)
            walk(term.right)
        elif isinstance(term, (Var,)):
            pass

    for rule in PROGRAM.rules:
        walk(rule.head)
        for lit in rule.body:
            if isinstance(lit, Lit):
                walk(lit.atom)
            else:
                walk(lit.left)
                walk(lit.right)
    assert numbers <= {0, 1}


def test_explanations_do_not_depend_on_hashing() -> None:
    """The same question gets the same justification graph in every process."""
    import subprocess
    import sys

    sentences = ["UATM 1, the corridor from vp2 to vp3 is congested.", "Why was agent 3 rerouted?"]
    outputs = set()
    for seed in ("1", "2", "3"):
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "assistant.interfaces.cli",
                "ask",
                "--as",
                "vp3",
                "--json",
                *sentences,
            ],
            capture_output=True,
            text=True,
            env={**__import__("os").environ, "PYTHONHASHSEED": seed},
            check=True,
        )
        outputs.add(done.stdout.splitlines()[-1])
    assert len(outputs) == 1


# ------------------------------------------------------------ given facts


def assert_facts_as_clingo(session: Session, where: str) -> None:
    """The explainer's given atoms of every input predicate are clingo's."""
    model = session.state_model()
    ex = session.explainer()
    for name, arity in sorted(PROGRAM.inputs):
        mine = ex.ev.table(name, arity).atoms()
        theirs = set(atoms_of_model(model, name, arity))
        assert mine == theirs, (where, name, arity, sorted(mine ^ theirs)[:5])


def atoms_of_model(model: Model, name: str, arity: int) -> list[tuple[Any, ...]]:
    return [atom_of(s) for s in model.of(name, arity)]


def test_given_facts_are_clingos_on_the_transcripts() -> None:
    """Over the shipped transcripts (orders, questions, movement over many steps
    and windows, refusals, errors), after every few sentences."""
    from assistant.interfaces.transcript import read_transcript

    root = Path(__file__).resolve().parent.parent / "transcripts"
    for name in ("paper.txt", "trip.txt", "errors.txt"):
        transcript = read_transcript(root / name)
        scenario = transcript.scenario or default_scenario()
        session = Session(load_scenario(scenario), speaker=transcript.speaker)
        for k, exchange in enumerate(transcript.exchanges):
            session.handle(exchange.sentence)
            if k % 3 == 2 or k == len(transcript.exchanges) - 1:
                assert_facts_as_clingo(session, f"{name}: {exchange.sentence}")


@pytest.mark.parametrize("seed", range(6))
def test_given_facts_are_clingos_on_generated_scenarios(seed: int, tmp_path: Path) -> None:
    """After reports, a question, steps, and an order taken back after a question
    (the control is made again: that question is no longer in it)."""
    session = generated_session(seed, tmp_path)
    assert_facts_as_clingo(session, "after the reports")
    session.handle(f"Which agents are covered by UATM {min(session.scenario.uatms)}?")
    session.handle("Why?")
    assert_facts_as_clingo(session, "after a question")
    for _ in range(2):
        session.handle("Next step.")
    assert_facts_as_clingo(session, "after two steps")
    uatm = session.uatm_of(session.speaker) if session.speaker is not None else None
    u, v = sorted(session.scenario.edges)[seed % len(session.scenario.edges)]
    session.handle(f"UATM {uatm}, the corridor from vp{u} to vp{v} is congested.")
    session.handle(f"Which agents are covered by UATM {max(session.scenario.uatms)}?")
    if session.orders and session.orders[-1].at == session.now:
        assert session.handle("Undo.").ok
    assert_facts_as_clingo(session, "after an undo")


@pytest.mark.parametrize("seed", range(30))
def test_relays_deliveries_and_acks_only_for_a_route(seed: int, tmp_path: Path) -> None:
    """A relay, a direct delivery, a route sent or acknowledged exists only for an
    agent the order gives a valid route (none for an agent the reply calls unable,
    nor for a refused order); after a few steps too."""
    session = generated_session(seed, tmp_path)
    for _ in range(2):
        session.handle("Next step.")
    model = session.state_model()
    routed = {(a.arguments[0], a.arguments[1]) for a in model.of("assigned", 2)}
    unable = {(a.arguments[0], a.arguments[1]) for a in model.of("unable", 3)}
    void = {a.arguments[0] for a in model.of("void", 1)}
    said = [
        *((a.arguments[0], a.arguments[1]) for a in model.of("direct", 2)),
        *((a.arguments[0], a.arguments[1]) for a in model.of("relay", 3)),
        *((a.arguments[0], a.arguments[1]) for a in model.of("delivered", 2)),
        *((a.arguments[0], a.arguments[1]) for a in model.of("transmit", 4)),
        *((a.arguments[2], a.arguments[0]) for a in model.of("acks", 3)),
    ]
    for order, agent in said:
        assert (order, agent) in routed and (order, agent) not in unable, (seed, order, agent)
        assert order not in void, (seed, order)


def test_no_relay_of_a_route_that_does_not_exist(tmp_path: Path) -> None:
    """An agent the order cannot reroute (no route avoids the closed corridors)
    that another UATM covers: no UATM relays it a route, and the why-not says
    the planner found none."""
    for seed in range(40):
        session = generated_session(seed, tmp_path)
        model = session.state_model()
        speaker = session.uatm_of(session.speaker) if session.speaker is not None else None
        for atom in model.of("unable", 3):
            r, a = atom.arguments[0], atom.arguments[1]
            covering = [c.arguments[0] for c in model.of("covers", 3) if c.arguments[1] == a]
            others = [m for m in covering if m.number != speaker]
            if atom.arguments[2].name != "no_route" or not others:
                continue
            assert not any(x.arguments[:2] == [r, a] for x in model.of("relay", 3))
            reply = session.handle(f"Why did UATM {others[0]} relay the new route to agent {a}?")
            assert reply.ok and "did not relay" in reply.text.splitlines()[0], reply.text
            assert "the route planner proposed no route" in reply.text, reply.text
            return
    pytest.skip("no generated scenario has an unable agent another UATM covers")
