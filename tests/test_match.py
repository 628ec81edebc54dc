"""The evaluator's parts, each against a plain reference: ``Table`` (the given
atoms, indexed) against a scan of every atom, and the compiled rules
(``plans.plan``) against ``plans.solve``, the interpreter they stand for."""

from __future__ import annotations

import random
from itertools import product
from pathlib import Path
from typing import Any, cast

import pytest

from assistant.core.resources import default_scenario
from assistant.core.values import Atom, atoms_of
from assistant.dialogue.session import Session
from assistant.explain import plans, tables, unify
from assistant.explain.match import ANY, Evaluator
from assistant.explain.plans import _Compiler, solve
from assistant.explain.tables import Table
from assistant.explain.unify import unify_head
from assistant.world.encodings import ENCODINGS
from assistant.world.rules import load_program
from assistant.world.scenario import load_scenario

PROGRAM = load_program(ENCODINGS)


# ------------------------------------------------------------ tables


def expand(name: str, rows: list[tuple[Any, ...]]) -> set[Atom]:
    """Every atom of rows with ranges, by brute force."""
    out: set[Atom] = set()
    for row in rows:
        choices = [x if isinstance(x, range) else (x,) for x in row]
        out.update((name, *values) for values in product(*choices))
    return out


def fits(pattern: Atom, atom: Atom) -> bool:
    return len(pattern) == len(atom) and all(p in (ANY, a) for p, a in zip(pattern, atom))


def random_rows(rng: random.Random, count: int) -> tuple[list[tuple[Any, ...]], int]:
    """Rows of three arguments: plain rows first, then rows with ranges (short,
    long, empty), with repeated values and the odd term among the numbers."""
    plain = [
        (rng.randint(1, 30), rng.choice([1, 2, ("c",), ("f", 1)]), rng.randint(-3, 5))
        for _ in range(count)
    ]
    wide: list[tuple[Any, ...]] = []
    for _ in range(count // 2):
        low = rng.randint(-2, 40)
        kind = rng.random()
        span = range(low, low + rng.randint(0, 6)) if kind < 0.8 else range(low, low + 400)
        row: list[Any] = [rng.randint(1, 30), rng.randint(1, 3), rng.randint(-3, 5)]
        row[rng.randrange(3)] = span
        if rng.random() < 0.3:
            row[rng.randrange(3)] = range(1, rng.randint(1, 4))
        wide.append(tuple(row))
    return plain + wide, len(plain)


@pytest.mark.parametrize("seed", range(12))
def test_a_table_matches_what_a_scan_finds(seed: int) -> None:
    rng = random.Random(seed)
    rows, plain = random_rows(rng, rng.choice([3, 12, 200]))
    lines = list(range(1, len(rows) + 1))
    rng.shuffle(lines)
    table = Table("p", rows, lines, plain)
    if seed % 2:
        table.prepare()  # an index made before any look-up: the same answers
    every = expand("p", rows)
    assert table.atoms() == every
    # The scan, by position: the atoms with each value at each position.
    at: dict[tuple[int, Any], set[Atom]] = {}
    for a in every:
        for i, value in enumerate(a):
            at.setdefault((i, value), set()).add(a)
    values: list[Any] = [ANY, *range(-3, 45), ("c",), ("f", 1), 400, ("nothing",)]
    for k in range(300):
        pattern = ("p", *(rng.choice(values) for _ in range(3)))
        scan = set(every)
        for i, value in enumerate(pattern):
            if value != ANY:
                scan &= at.get((i, value), set())
        if k < 10:  # the scan by position is the scan atom by atom
            assert scan == {a for a in every if fits(pattern, a)}, pattern
        assert table.match(pattern) == scan, pattern
    # The line of an atom: the first row without a range that gives it, else
    # the first with one (what ``Scenario.source_of`` finds for fact lines).
    for atom in sorted(every, key=str)[:200]:
        exact = [
            line
            for row, line in zip(rows, lines)
            if not any(isinstance(x, range) for x in row) and expand("p", [row]) == {atom}
        ]
        ranged = [
            line
            for row, line in zip(rows, lines)
            if any(isinstance(x, range) for x in row) and atom in expand("p", [row])
        ]
        assert table.line_of(atom) == min(exact or ranged), atom
    assert table.line_of(("p", 999, 999, 999)) is None


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("grouped", [True, False])
def test_a_table_of_rows_in_runs_matches_what_a_scan_finds(seed: int, grouped: bool) -> None:
    """Rows without ranges whose values come in runs (an order's proposals, agent
    by agent: indexed by each value's first and last row) or not quite."""
    rng = random.Random(seed)
    rows = [
        (a, rng.randint(1, 4), rng.choice([1, 2, ("c",)]))
        for a in range(1, rng.choice([3, 30, 300]))
        for _ in range(rng.randint(1, 4))
    ]
    if not grouped:  # one row out of its run
        rows.append(rows[0])
    table = Table("p", rows)
    if seed % 2:
        table.prepare()
        assert table._index or len(rows) <= 8  # built now (a small table has none)
    every = expand("p", rows)
    values: list[Any] = [ANY, *range(0, 302), ("c",), ("nothing",)]
    for _ in range(300):
        pattern = ("p", *(rng.choice(values) for _ in range(3)))
        assert table.match(pattern) == {a for a in every if fits(pattern, a)}, pattern
    # ground look-ups: through the index first (``HAS_BY_INDEX``), then the set of rows
    for _ in range(3 * tables.HAS_BY_INDEX):
        atom = ("p", *(rng.choice(values[1:]) for _ in range(3)))
        assert table.has(atom) == (atom in every), atom
    assert table._rows is not None


def test_a_table_of_atoms() -> None:
    atoms = [("q", 1, 2), ("q", 1, 3), ("q", 2, 2), ("q", 1, 2)]
    table = Table.of_atoms("q", atoms)
    assert table.atoms() == set(atoms)
    assert table.match(("q", 1, ANY)) == {("q", 1, 2), ("q", 1, 3)}
    assert table.match(("q", ANY, 2)) == {("q", 1, 2), ("q", 2, 2)}
    assert table.match(("q", 3, ANY)) == set()
    assert Table.of_atoms("q", []).match(("q", 1, ANY)) == set()


FACT_LINES = """\
vp(1..4).
uatm(1..2).
agent(1..3).
agent(2).
edge(1, 2). edge(2, 3).
edge_range(1, 2, 1..10).
edge_range(2, 3, 1..10).
edge_range(2, 3, 4).
cover(1, 3). cover(2, 2).
covered_wp(1, 2, 1, 1..4).
covered_wp(1, 2, 2, 3..10).
covered_wp(1, 2, 2, 5).
covered_wp(2, 3, 1, 1..10).
covered_wp(2, 3, 1, 0..-1).
step(1..3).
loc(1, 1, 1, 2, 2).
loc(2, 1, 1, 2, 8).
loc(3, 1, 2, 3, 3).
plan(1..2, 1, 1, 2).
plan(1, 1, 2, 3).
plan(1..3, 1..2, 2, 3).
plan(2, 1, 2, 3).
"""


def scenario_paths(tmp_path: Path) -> list[Path]:
    """The shipped scenarios, one of fact lines with intervals that overlap, and
    generated ones (with rules)."""
    from generator import generate

    paths = sorted((Path(default_scenario()).parent).glob("*.lp"))
    lines = tmp_path / "lines.lp"
    lines.write_text(FACT_LINES)
    paths.append(lines)
    for seed in range(4):
        path = tmp_path / f"seed{seed}.lp"
        path.write_text(generate(seed).to_asp())
        paths.append(path)
    return paths


def test_fact_rows_are_the_scenarios_atoms_and_lines(tmp_path: Path) -> None:
    """``Scenario.fact_rows`` gives exactly the model's atoms of a predicate only
    fact lines give, and the line ``source_of`` names for each."""
    from assistant.core.values import to_symbol
    from assistant.world.scenario import VOCABULARY

    for path in scenario_paths(tmp_path):
        scenario = load_scenario(path)
        sole = 0
        for name, arity in VOCABULARY:
            rows = scenario.fact_rows(name, arity)
            if rows is None:
                continue
            sole += 1
            table = Table(rows.name, rows.rows, rows.lines, rows.plain)
            assert table.atoms() == set(atoms_of(scenario.atoms_of(name, arity))), (path, name)
            for atom in sorted(table.atoms(), key=str):
                where = scenario.source_of(to_symbol(atom))
                assert where is not None and table.line_of(atom) == where.line, (path, atom)
        assert sole, path


# ------------------------------------------------------------ compiled rules


def paper_evaluator() -> tuple[Evaluator, Session]:
    session = Session(load_scenario(default_scenario()), speaker=3)
    assert session.handle("UATM 1, the corridor from vp2 to vp3 is congested.").ok
    session.handle("Next step.")
    return session.explainer().ev, session


def test_compiled_rules_find_what_solve_finds_in_the_same_order() -> None:
    """Every rule, called with atoms of the model with some arguments left open
    (every shape up to four arguments, some of the others): the compiled code
    finds the same bindings as ``solve``, in the same order, and the same heads."""
    ev, session = paper_evaluator()
    model = session.state_model()
    rng = random.Random(7)
    compared = 0
    for rule in PROGRAM.rules:
        name, arity = rule.head.name, len(rule.head.args)
        atoms = atoms_of(model.of(name, arity))[:2]
        shapes = list(product([False, True], repeat=arity))
        if len(shapes) > 16:
            shapes = [shapes[0], shapes[-1], *rng.sample(shapes[1:-1], 14)]
        for atom in atoms:
            for shape in shapes:
                pattern = tuple([name, *(ANY if o else a for a, o in zip(atom[1:], shape))])
                run, source = _Compiler(PROGRAM, rule, tuple(shape)).compile()
                got: list[dict[str, Any]] = []

                def keep(b: dict[str, Any], got: list[dict[str, Any]] = got) -> bool:
                    got.append(b)
                    return False

                run(pattern, ev, None, keep)
                b: dict[str, Any] = {}
                want = (
                    [dict(full) for full in solve(list(rule.body), b, ev)]
                    if unify_head(rule.head, pattern, b)
                    else []
                )
                assert got == want, (rule.where, pattern, source)
                heads: set[Atom] = set()
                run(pattern, ev, heads, None)
                expected = {
                    h
                    for h in (unify.evaluate(rule.head, full) for full in want)
                    if isinstance(h, tuple) and unify._fits(pattern, h)
                }
                assert heads == expected, (rule.where, pattern, source)
                compared += 1
    assert compared > 1000


def test_compiled_premises_are_those_of_solve() -> None:
    """``_Plan.each`` compiled gives, for every rule and every atom of the model
    it derives (and a few it does not), the premises ``solve``'s bindings give,
    in the same order; and stops at its limit."""
    ev, session = paper_evaluator()
    model = session.state_model()
    compared = 0
    for rule in PROGRAM.rules:
        name, arity = rule.head.name, len(rule.head.args)
        atoms = atoms_of(model.of(name, arity))[:3]
        atoms += [(name, *(a + 1 if isinstance(a, int) else a for a in atom[1:])) for atom in atoms]
        shape = tuple(False for _ in range(arity))
        compiled, source = _Compiler(PROGRAM, rule, shape, premises=True).compile()
        run = cast(plans.Each, compiled)  # with ``premises``, the code is an ``Each``
        for atom in atoms:
            got: list[plans.Premises] = []
            run(atom, ev, got, 50)
            b: dict[str, Any] = {}
            want = (
                [
                    plans.premises(rule, full)
                    for full in solve(list(rule.body), b, ev)
                    if unify.evaluate(rule.head, full) == atom
                ]
                if unify_head(rule.head, atom, b)
                else []
            )
            assert got == want, (rule.where, atom, source)
            if len(want) > 1:
                one: list[plans.Premises] = []
                assert run(atom, ev, one, 1) and one == want[:1]
            compared += bool(want)
    assert compared > 100


def test_a_compiled_rule_stops_when_told() -> None:
    ev, session = paper_evaluator()
    rule = next(r for r in PROGRAM.rules if r.head.name == "covers")
    run, _ = _Compiler(PROGRAM, rule, (True, True, False)).compile()
    got: list[dict[str, Any]] = []

    def stop(b: dict[str, Any]) -> bool:  # keep the binding, then stop
        got.append(b)
        return True

    assert run(("covers", ANY, ANY, session.now), ev, None, stop)
    assert len(got) == 1


def test_plans_are_compiled_once_they_are_used() -> None:
    rule = PROGRAM.rules[0]
    shape = tuple(True for _ in rule.head.args)
    plan = plans.plan(PROGRAM, rule, shape)
    assert plan is plans.plan(PROGRAM, rule, shape)
    ev, _ = paper_evaluator()
    pattern = (rule.head.name, *(ANY for _ in rule.head.args))
    for _ in range(plans._HOT):
        plan.run(pattern, ev, set(), None)
    assert plan.source is not None and plan.source.startswith("def run(")
