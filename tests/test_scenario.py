"""Loading and checking scenarios (assistant/world/scenario/, encodings/check.lp)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import clingo
import pytest
from clingo import Function, Number

from assistant.core.errors import ScenarioError
from assistant.core.resources import default_scenario, encoding_path
from assistant.world.scenario import VOCABULARY, Location, Scenario, load_scenario

BAD = Path(__file__).parent / "scenarios" / "bad"


def atom(name: str, *args: int) -> clingo.Symbol:
    return Function(name, [Number(a) for a in args])


def paper_line(text: str) -> int:
    """The 1-based line of paper.lp that starts with ``text``."""
    lines = default_scenario().read_text().splitlines()
    return next(i for i, line in enumerate(lines, 1) if line.startswith(text))


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(default_scenario())


# ------------------------------------------------------------------ paper


def test_paper_loads(paper: Scenario) -> None:
    assert paper.vertiports == frozenset(range(1, 8))
    assert paper.edges == {(1, 2), (2, 3), (2, 7), (7, 3)}
    assert paper.agents == frozenset(range(1, 21))
    assert paper.uatms == {1, 2, 3}
    assert paper.first_step == 1
    assert paper.program == default_scenario().read_text()


def test_paper_has_one_warning_about_vp7_vp3(paper: Scenario) -> None:
    assert len(paper.warnings) == 1
    (warning,) = paper.warnings
    assert "vp7 to vp3" in warning
    assert "0 waypoints" in warning
    assert f"paper.lp:{paper_line('edge(7, 3).')}:" in warning


def test_paper_locs(paper: Scenario) -> None:
    expected = {
        atom("loc", 1, 1, 1, 2, 3),
        atom("loc", 2, 1, 1, 2, 7),
        atom("loc", 3, 1, 1, 2, 17),
        atom("loc", 4, 1, 1, 2, 12),
        atom("loc", 5, 1, 1, 2, 15),
        atom("loc", 6, 1, 1, 2, 19),
    }
    locs = paper.atoms_of("loc", 5)
    assert set(locs) == expected
    assert list(locs) == sorted(expected)
    assert paper.atoms_of("loc", 5) is locs  # cached


def test_paper_atoms_and_plans(paper: Scenario) -> None:
    plans = {atom("plan", a, 1, u, v) for a in range(1, 7) for u, v in ((1, 2), (2, 3))}
    assert set(paper.atoms_of("plan", 4)) == plans
    assert plans <= paper.atoms
    assert atom("covered_wp", 1, 2, 1, 15) in paper.atoms
    assert atom("covered_wp", 1, 2, 1, 16) not in paper.atoms
    assert paper.atoms_of("speed", 2) == ()


def test_paper_edge_lengths(paper: Scenario) -> None:
    assert paper.edge_length(1, 2) == 20
    assert paper.edge_length(2, 3) == 13
    assert paper.edge_length(2, 7) == 22
    assert paper.edge_length(7, 3) == 0
    assert paper.waypoints(2, 3) == tuple(range(1, 14))
    assert paper.waypoints(7, 3) == ()


def test_source_of_a_fact(paper: Scenario) -> None:
    where = paper.source_of(atom("loc", 1, 1, 1, 2, 3))
    assert where == Location(str(default_scenario()), 15, "loc(1, 1, 1, 2, 3).")
    assert paper_line("loc(1, 1, 1, 2, 3).") == 15


def test_source_of_interval_facts(paper: Scenario) -> None:
    where = paper.source_of(atom("edge_range", 2, 7, 5))
    assert where is not None
    assert where.line == paper_line("edge_range(2, 7, 1..22).")
    where = paper.source_of(atom("agent", 13))
    assert where is not None and where.line == paper_line("agent(1..20).")


def test_source_of_rules(paper: Scenario) -> None:
    first = paper.source_of(atom("covered_wp", 1, 2, 1, 8))
    assert first is not None
    assert first.line == paper_line("covered_wp(1, 2, 1, P)")
    assert first.text.startswith("covered_wp(1, 2, 1, P) :- 1 <= P")
    second = paper.source_of(atom("covered_wp", 1, 2, 2, 8))
    assert second is not None and second.line == paper_line("covered_wp(1, 2, 2, P)")
    plan = paper.source_of(atom("plan", 4, 1, 2, 3))
    assert plan is not None and plan.line == paper_line("plan(A, 1, 2, 3)")


def test_source_of_missing_atom(paper: Scenario) -> None:
    assert paper.source_of(atom("loc", 9, 9, 9, 9, 9)) is None
    assert paper.source_of(atom("covered_wp", 1, 3, 1, 8)) is None


def test_source_of_prefers_the_rule_whose_body_holds(tmp_path: Path) -> None:
    path = tmp_path / "two_rules.lp"
    path.write_text(
        "vp(1..2).\nedge(1, 2).\nuatm(1).\nedge_range(1, 2, 1..6).\n"
        "covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P <= 2.\n"
        "covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P >= 4.\n"
    )
    scenario = load_scenario(path)
    low = scenario.source_of(atom("covered_wp", 1, 2, 1, 1))
    high = scenario.source_of(atom("covered_wp", 1, 2, 1, 5))
    assert low is not None and low.line == 5
    assert high is not None and high.line == 6


@pytest.mark.parametrize("name", ["paper.lp", "trip.lp", "two_rules", "pool"])
def test_source_of_a_plain_value_is_source_of_its_symbol(name: str, tmp_path: Path) -> None:
    """``source_of_value`` (no symbol made when one rule alone gives the atom)
    names the statement ``source_of`` does, for every atom of the model and for
    atoms no statement gives."""
    from assistant.core.values import native

    if name.endswith(".lp"):
        path = encoding_path(f"scenarios/{name}")
    else:
        path = tmp_path / f"{name}.lp"
        rules = {
            "two_rules": "covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P <= 2.\n"
            "covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P >= 2.\n",
            "pool": "covered_wp(1, 2, (1; 2), P) :- edge_range(1, 2, P), P <= 3.\n"
            "covered_wp(1, 2, 1, P+1) :- edge_range(1, 2, P), P >= 4, P < 6.\n",
        }[name]
        path.write_text("vp(1..2).\nedge(1, 2).\nuatm(1..2).\nedge_range(1, 2, 1..6).\n" + rules)
    scenario = load_scenario(path)
    symbols = sorted(scenario.atoms)
    symbols += [atom("covered_wp", 1, 2, 1, 9), atom("plan", 99, 1, 1, 2), atom("loc", 1)]
    for symbol in symbols:
        value = native(symbol)
        assert isinstance(value, tuple)
        assert scenario.source_of_value(value) == scenario.source_of(symbol), symbol


def _rows_atoms(scenario: Scenario, name: str, arity: int) -> set[tuple[object, ...]]:
    """The atoms of ``Scenario.rows_of``, intervals spelt out."""
    from assistant.explain.tables import Table

    rows = scenario.rows_of(name, arity)
    assert rows is not None, (name, arity)
    return Table(rows.name, rows.rows, rows.lines, rows.plain).atoms()


@pytest.mark.parametrize(
    "text",
    [
        "",  # the paper
        # Rules and fact lines of one predicate; a rule split over lines.
        "vp(1..3).\nedge(1, 2).\nedge(2, 3).\nedge_range(1, 2, 1..5).\n"
        "edge_range(2, 3, 1..5).\nuatm(1).\ncover(1, 1).\nagent(1..3).\n"
        "loc(1, 1, 1, 2, 1).\nloc(A, 1, 1, 2, 2) :- agent(A), A > 1.\n"
        "plan(A, 1, 1, 2) :- agent(A).\nplan(3, 1, 2, 3).\nplan(1,\n 1, 2, 3) :- agent(1).\n",
        # A block comment over a fact line: the whole file is read by clingo.
        "vp(1..2).\nedge(1, 2).\n%* a comment\nvp(3).\n*%\nvp(X + 1) :- vp(X), X < 2.\n",
    ],
)
def test_rows_of_are_the_models_atoms(text: str, tmp_path: Path) -> None:
    """``rows_of`` gives every predicate of the vocabulary exactly the model's
    atoms, whether fact lines or rules give them (read from clingo when loading)."""
    path = tmp_path / "rows.lp"
    path.write_text(text)
    scenario = load_scenario(path if text else default_scenario())
    if "%*" in text:
        assert scenario.fact_rows("vp", 1) is None  # no fact line was read apart
    for name, arity in VOCABULARY:
        expected = {
            (s.name, *(a.number for a in s.arguments)) for s in scenario.atoms_of(name, arity)
        }
        assert _rows_atoms(scenario, name, arity) == expected, (name, arity)
    assert scenario.rows_of("proposal", 4) is None


def test_model_rows_of_atoms_apart_or_not_integers() -> None:
    """Atoms of a predicate apart from each other in clingo's text, and arguments
    that are not integers (read one by one)."""
    from assistant.world.scenario.model import _model_rows

    texts = ["plan(1,1,1,2)", "loc(1,1,1,2,3)", "plan(2,1,1,2)", "speed(a,1)", "plan(3,-1,2,3)"]
    rows = _model_rows(
        [clingo.parse_term(t) for t in texts], [("plan", 4), ("speed", 2), ("vp", 1)], {}
    )
    assert rows[("plan", 4)].rows == ((1, 1, 1, 2), (2, 1, 1, 2), (3, -1, 2, 3))
    assert rows[("speed", 2)].rows == ((("a",), 1),)
    assert rows[("vp", 1)].rows == ()
    assert all(r.lines is None and r.plain == len(r.rows) for r in rows.values())
    texts = ["loc(1,1,1,2,3)", 'speed(1,"x")']  # a string: every atom read one by one
    rows = _model_rows([clingo.parse_term(t) for t in texts], [("loc", 5), ("speed", 2)], {})
    assert rows[("loc", 5)].rows == ((1, 1, 1, 2, 3),)
    assert rows[("speed", 2)].rows == ((1, "x"),)


def test_model_rows_as_ranges() -> None:
    """Atoms that differ by consecutive integers at the argument the rules vary
    (four or more) as one row with a range there, after the others."""
    from assistant.world.scenario.model import _model_rows

    agents = [1, 2, 3, 4, 5, 7, 9, 10, 11, 12]
    texts = [f"plan({a},1,1,2)" for a in agents] + ["plan(1,1,2,3)", "plan(2,1,2,3)"]
    symbols = [clingo.parse_term(t) for t in texts]
    rows = _model_rows(symbols, [("plan", 4)], {("plan", 4): 0})[("plan", 4)]
    assert rows.rows == (
        (7, 1, 1, 2),
        (1, 1, 2, 3),
        (2, 1, 2, 3),
        (range(1, 6), 1, 1, 2),
        (range(9, 13), 1, 1, 2),
    )
    assert rows.plain == 3
    texts = ["vp(3)", "vp(1)", "vp(2)", "vp(4)", "vp(6)"]
    symbols = [clingo.parse_term(t) for t in texts]
    rows = _model_rows(symbols, [("vp", 1)], {("vp", 1): 0})[("vp", 1)]
    assert rows.rows == ((6,), (range(1, 5),)) and rows.plain == 1
    texts = ["speed(1,1)", "speed(a,2)", "speed(2,1)", "speed(3,1)", "speed(4,1)"]
    symbols = [clingo.parse_term(t) for t in texts]
    rows = _model_rows(symbols, [("speed", 2)], {("speed", 2): 1})[("speed", 2)]
    assert len(rows.rows) == rows.plain == 5  # integers and names: left as they are


def test_rule_heads_tell_the_ranged_argument(tmp_path: Path) -> None:
    path = tmp_path / "ranged.lp"
    path.write_text(
        "vp(1..3).\nedge(1, 2).\nedge(2, 3).\nedge_range(1, 2, 1..9).\nuatm(1).\n"
        "cover(1, 1).\nagent(1..9).\nplan(A, 1, 1, 2) :- agent(A).\n"
        "covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P < 5.\n"
        "covered_wp(1, 2, M, 9) :- uatm(M).\n"
    )
    scenario = load_scenario(path)
    plan = scenario.rows_of("plan", 4)
    assert plan is not None and plan.rows == ((range(1, 10), 1, 1, 2),) and plan.plain == 0
    covered = scenario.rows_of("covered_wp", 4)  # two arguments vary: no range
    assert covered is not None and covered.plain == len(covered.rows) == 5


def test_vocabulary_table() -> None:
    paper = {"vp", "edge", "uatm", "agent", "cover", "edge_range", "covered_wp", "loc"}
    assert {name for name, _ in VOCABULARY} >= paper | {"plan", "step"}
    assert ("speed", 2) in VOCABULARY and ("ready", 3) in VOCABULARY
    assert ("uatm_link", 2) in VOCABULARY


def test_optional_predicates_are_accepted(tmp_path: Path) -> None:
    path = tmp_path / "optional.lp"
    path.write_text(
        "vp(1..2).\nagent(1).\nuatm(1..2).\nspeed(1, 2).\nready(1, 1, 2).\nuatm_link(1, 2).\n"
    )
    scenario = load_scenario(path)
    assert scenario.atoms_of("speed", 2) == (atom("speed", 1, 2),)
    assert scenario.atoms_of("uatm_link", 2) == (atom("uatm_link", 1, 2),)


def test_first_step_without_locs(tmp_path: Path) -> None:
    path = tmp_path / "steps.lp"
    path.write_text("vp(1).\nstep(4..6).\n")
    assert load_scenario(path).first_step == 4
    path.write_text("vp(1).\n")
    assert load_scenario(path).first_step == 1
    path.write_text("vp(1..2).\nedge(1, 2).\nagent(1).\nstep(1..9).\nloc(1, 3, 1, 2, 7).\n")
    assert load_scenario(path).first_step == 3


# ----------------------------------------------------- refused statements


def refused(path: Path, budget: float = 10.0) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path, time_budget=budget)
    error = caught.value
    assert error.file == str(path)
    return error


def test_script_is_refused(capfd: pytest.CaptureFixture[str]) -> None:
    error = refused(BAD / "script.lp")
    assert error.line == 3
    assert "#script" in error.message and "only facts and rules" in error.message
    out, err = capfd.readouterr()
    assert "never run" not in out + err


def test_include_is_refused_without_reading_the_file(capfd: pytest.CaptureFixture[str]) -> None:
    error = refused(BAD / "include.lp")
    assert error.line == 3
    assert "#include" in error.message
    out, err = capfd.readouterr()
    assert out == err == ""  # clingo printed nothing (it did not read /etc/passwd)


def test_builtin_include_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "incmode.lp"
    path.write_text("vp(1).\n#include <incmode>.\n")
    assert refused(path).line == 2


def test_include_in_a_comment_is_fine(tmp_path: Path) -> None:
    path = tmp_path / "comment.lp"
    path.write_text('% #include "x.lp".\nvp(1).\n%* #include "y.lp".\n#script *%\nvp(2).\n')
    assert load_scenario(path).vertiports == {1, 2}


def test_unknown_predicate_in_a_fact() -> None:
    error = refused(BAD / "unknown.lp")
    assert error.line == 4
    assert "unknown predicate foo/2" in error.message
    assert "vp/1, edge/2" in error.message


def test_unknown_predicate_in_a_body() -> None:
    error = refused(BAD / "unknown_body.lp")
    assert error.line == 3
    assert "unknown predicate vp/2" in error.message


def test_syntax_error(capfd: pytest.CaptureFixture[str]) -> None:
    error = refused(BAD / "syntax.lp")
    assert error.line == 3
    assert "syntax error" in error.message
    out, err = capfd.readouterr()
    assert out == err == ""


def test_syntax_error_at_the_end(tmp_path: Path) -> None:
    path = tmp_path / "eof.lp"
    path.write_text("vp(1).\nvp(2\n\n")
    error = refused(path)
    assert error.line == 2
    assert "unexpected EOF" in error.message


@pytest.mark.parametrize(
    ("statement", "what"),
    [
        ("#external vp(3).", "#external"),
        ("#program step(t).", "#program"),
        ("#show vp/1.", "#show"),
        ("#minimize { 1, V : vp(V) }.", "optimization"),
        (":~ vp(V). [1, V]", "optimization"),
        ("&diff { 1 - 2 } <= 3.", "theory atoms"),
        ("#heuristic vp(1). [1, true]", "#heuristic"),
        ("#defined vp/1.", "#defined"),
        ("vp(@f(1)).", "#script"),
    ],
)
def test_directives_are_refused(tmp_path: Path, statement: str, what: str) -> None:
    path = tmp_path / "directive.lp"
    path.write_text(f"vp(1..2).\nedge(1, 2).\n{statement}\n")
    error = refused(path)
    assert error.line == 3
    assert what in error.message
    assert "only facts and rules" in error.message


def test_program_base_is_fine(tmp_path: Path) -> None:
    path = tmp_path / "base.lp"
    path.write_text("#program base.\nvp(1..3).\n")
    assert load_scenario(path).vertiports == {1, 2, 3}


def test_const_is_refused(tmp_path: Path) -> None:
    """A scenario is data: a ``#const`` could rewrite the encodings (issue 17)."""
    path = tmp_path / "const.lp"
    path.write_text("#program base.\n#const n = 3.\nvp(1..n).\n")
    error = refused(path)
    assert error.line == 2 and "#const n is not allowed" in error.message


def test_unbounded_grounding_comes_back_within_the_budget() -> None:
    start = time.monotonic()
    error = refused(BAD / "unbounded.lp", budget=1.0)
    assert time.monotonic() - start < 5.0
    assert error.line == 4
    assert "more than 1 s" in error.message


def test_huge_interval_comes_back_within_the_budget(tmp_path: Path) -> None:
    path = tmp_path / "huge.lp"
    path.write_text("vp(1..2).\nstep(1..1000000000).\n")
    start = time.monotonic()
    error = refused(path, budget=1.0)
    assert time.monotonic() - start < 5.0
    assert error.line == 2


def test_recursive_but_bounded_rules_load(tmp_path: Path) -> None:
    # Recursion is grounded in a child process first; this one is small.
    path = tmp_path / "recursive.lp"
    path.write_text("vp(1..3).\nstep(1).\nstep(T + 1) :- step(T), T < 5.\n")
    scenario = load_scenario(path, time_budget=5.0)
    assert set(scenario.atoms_of("step", 1)) == {atom("step", t) for t in range(1, 6)}
    where = scenario.source_of(atom("step", 4))
    assert where is not None and where.line == 3


def test_unsafe_rule(tmp_path: Path) -> None:
    path = tmp_path / "unsafe.lp"
    path.write_text("vp(1).\nvp(X) :- step(1).\n")
    error = refused(path)
    assert error.line == 2
    assert "unsafe" in error.message


def test_no_model(tmp_path: Path) -> None:
    path = tmp_path / "unsat.lp"
    path.write_text("vp(1).\n:- vp(1).\n")
    error = refused(path)
    assert error.line == 2
    assert "no model" in error.message


def test_several_models(tmp_path: Path) -> None:
    path = tmp_path / "choice.lp"
    path.write_text("vp(1).\n{ vp(2) }.\n")
    error = refused(path)
    assert error.line == 2
    assert "more than one model" in error.message


def test_missing_file(tmp_path: Path) -> None:
    error = refused(tmp_path / "nowhere.lp")
    assert "cannot read" in error.message


def test_rule_over_several_lines(tmp_path: Path) -> None:
    # A fact-looking line that continues a rule is not a fact (clingo reads it all).
    path = tmp_path / "multiline.lp"
    path.write_text("vp(1..2).\nagent(1..2).\nvp(3) :-\n  agent(1),\n  agent(2).\n")
    scenario = load_scenario(path)
    assert scenario.vertiports == {1, 2, 3}
    where = scenario.source_of(atom("vp", 3))
    assert where == Location(str(path), 3, "vp(3) :- agent(1), agent(2).")
    assert scenario.source_of(atom("agent", 2)) == Location(str(path), 2, "agent(1..2).")


def test_fact_lines_in_a_block_comment(tmp_path: Path) -> None:
    path = tmp_path / "block.lp"
    path.write_text("vp(1..2).\n%* old:\nvp(9).\nfoo(1).\n*%\nvp(3).\n")
    scenario = load_scenario(path)
    assert scenario.vertiports == {1, 2, 3}
    assert scenario.source_of(atom("vp", 3)) == Location(str(path), 6, "vp(3).")


# ------------------------------------------------------------ check errors

BASE = """\
vp(1..4).
edge(1, 2).
edge(2, 3).
edge(1, 3).
edge(3, 1).
edge(3, 4).
uatm(1).
agent(1..2).
edge_range(1, 2, 1..5).
edge_range(2, 3, 1..5).
edge_range(1, 3, 1..5).
edge_range(3, 4, 1..5).
cover(1, 1).
covered_wp(1, 2, 1, P) :- edge_range(1, 2, P), P <= 3.
step(1..2).
loc(1, 1, 1, 2, 3).
plan(1, 1, 1, 2).
plan(1, 1, 2, 3).
"""
NEXT = BASE.count("\n") + 1  # the line of the first appended statement


def load_with(tmp_path: Path, *lines: str) -> Scenario:
    path = tmp_path / "scenario.lp"
    path.write_text(BASE + "".join(line + "\n" for line in lines))
    return load_scenario(path)


def test_base_scenario_is_fine(tmp_path: Path) -> None:
    scenario = load_with(tmp_path)
    assert len(scenario.warnings) == 1
    assert "scenario.lp:5: the corridor from vp3 to vp1" in scenario.warnings[0]


@pytest.mark.parametrize(
    ("lines", "bad", "says"),
    [
        (["edge(3, 9)."], 0, "unknown vertiport (vp9"),
        (["cover(5, 1)."], 0, "UATM 5 is unknown"),
        (["cover(1, 9)."], 0, "vertiport 9 is unknown"),
        (["covered_wp(4, 1, 1, 1)."], 0, "from vp4 to vp1 does not exist"),
        (["covered_wp(1, 2, 1, 6)."], 0, "waypoint 6 is not on the corridor from vp1 to vp2"),
        (["covered_wp(3, 1, 1, 2)."], 0, "it has no edge_range"),
        (["covered_wp(1, 2, 4, 1)."], 0, "UATM 4 is unknown"),
        (["edge_range(4, 1, 1)."], 0, "from vp4 to vp1 does not exist"),
        (["loc(7, 1, 1, 2, 1)."], 0, "agent 7 is unknown"),
        (["loc(2, 1, 4, 1, 1)."], 0, "from vp4 to vp1 does not exist"),
        (["loc(2, 1, 1, 2, 6)."], 0, "(its edge_range is 1..5)"),
        (["loc(1, 1, 1, 2, 4)."], 0, "agent 1 is in two places at step 1"),
        (["plan(7, 1, 1, 2)."], 0, "agent 7 is unknown"),
        (["plan(2, 1, 4, 1)."], 0, "from vp4 to vp1 does not exist"),
        (["plan(2, 1, 1, 2).", "plan(2, 1, 1, 3)."], 1, "leaves vp1 by two corridors"),
        (["plan(2, 1, 1, 3).", "plan(2, 1, 2, 3)."], 1, "enters vp3 by two corridors"),
        (["plan(2, 1, 1, 2).", "plan(2, 1, 3, 4)."], 1, "two starts"),
        (["plan(2, 1, 1, 3).", "plan(2, 1, 3, 1)."], 0, "cycle"),
        (["loc(1, 2, 1, 3, 1).", "plan(1, 2, 1, 2)."], 0, "not in its plan at step 2"),
        (["vp(a)."], 0, "must be integers"),
        (["loc(1, 2, 1, 2, x)."], 0, "must be integers"),
    ],
)
def test_check_errors(tmp_path: Path, lines: list[str], bad: int, says: str) -> None:
    with pytest.raises(ScenarioError) as caught:
        load_with(tmp_path, *lines)
    error = caught.value
    assert error.line == NEXT + bad, error
    assert says in error.message, error
    assert lines[bad].rstrip(".") in error.message  # it names the offending fact
    assert str(error).startswith(f"{tmp_path / 'scenario.lp'}:{NEXT + bad}: ")


def test_plan_shapes_are_not_simple_paths(tmp_path: Path) -> None:
    triangle = ["plan(2, 1, 1, 2).", "plan(2, 1, 2, 3).", "plan(2, 1, 3, 1)."]
    for lines in (["plan(2, 1, 1, 3).", "plan(2, 1, 3, 1)."], triangle):
        with pytest.raises(ScenarioError) as caught:
            load_with(tmp_path, *lines)
        assert "is not a simple path" in caught.value.message
        assert caught.value.message.endswith(
            f"and {len(lines) - 1} more problem" + "s" * (len(lines) > 2)
        )


def test_a_loc_on_a_corridor_without_waypoints_is_fine(tmp_path: Path) -> None:
    scenario = load_with(tmp_path, "loc(2, 1, 3, 1, 42).")
    assert atom("loc", 2, 1, 3, 1, 42) in scenario.atoms


def test_a_plan_without_a_loc_is_a_warning(tmp_path: Path) -> None:
    scenario = load_with(tmp_path, "plan(2, 1, 1, 3).", "plan(2, 2, 1, 3).")
    assert len(scenario.warnings) == 2
    (about_agent,) = [w for w in scenario.warnings if "agent 2" in w]
    assert f"scenario.lp:{NEXT}: agent 2 has a plan but no loc" in about_agent


def test_first_error_by_line_and_how_many_more(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as caught:
        load_with(tmp_path, "cover(6, 1).", "cover(5, 1).", "edge(3, 9).")
    error = caught.value
    assert error.line == NEXT
    assert "cover(6, 1)" in error.message
    assert error.message.endswith("and 2 more problems")


def test_error_in_an_atom_of_a_rule() -> None:
    error = refused(BAD / "rule_outside.lp")
    assert error.line == 6
    assert "covered_wp(1, 2, 1, 6): waypoint 6 is not on the corridor" in error.message
    assert error.message.endswith("and 2 more problems")


def test_plan_cycle_file() -> None:
    error = refused(BAD / "plan_cycle.lp")
    assert error.line == 9
    assert "plan(1, 1, 1, 2)" in error.message and "cycle" in error.message


# ------------------------------------------------------- check.lp alone


def check_errors(instance: str) -> set[clingo.Symbol]:
    ctl = clingo.Control(["--warn=none"])
    ctl.load(str(encoding_path("check.lp")))
    ctl.add("base", [], instance)
    ctl.ground([("base", [])])
    shown: list[clingo.Symbol] = []
    with ctl.solve(yield_=True) as handle:
        for model in handle:
            shown = list(model.symbols(shown=True))
    return set(shown)


def err(kind: str, what: clingo.Symbol) -> clingo.Symbol:
    return Function("err", [Function(kind), what])


def warn(kind: str, what: clingo.Symbol) -> clingo.Symbol:
    return Function("warn", [Function(kind), what])


def test_check_encoding_alone() -> None:
    instance = """
        vp(1..3). edge(1, 2). edge(2, 3). edge(2, 9). edge(3, 1).
        uatm(1). agent(1..3).
        edge_range(1, 2, 1..3). edge_range(2, 3, 1..3). edge_range(5, 6, 1).
        cover(1, 1). cover(2, 1). cover(1, 8).
        covered_wp(1, 2, 1, 2). covered_wp(1, 2, 1, 4). covered_wp(1, 3, 1, 1).
        covered_wp(2, 3, 7, 1).
        loc(1, 1, 1, 2, 2). loc(1, 1, 2, 3, 1). loc(2, 1, 1, 2, 9). loc(4, 1, 1, 2, 1).
        loc(3, 1, 3, 1, 99). loc(3, 1, 1, 3, 1).
        plan(1, 1, 1, 2). plan(1, 1, 2, 3).
        plan(2, 1, 1, 2). plan(2, 1, 1, 3).
        plan(3, 1, 3, 1). plan(3, 1, 1, 2). plan(3, 1, 2, 3).
        plan(5, 1, 1, 2).
    """
    expected = {
        err("edge_unknown_vp", atom("edge", 2, 9)),
        err("cover_unknown_uatm", atom("cover", 2, 1)),
        err("cover_unknown_vp", atom("cover", 1, 8)),
        err("edge_range_no_edge", atom("edge_range", 5, 6, 1)),
        err("covered_wp_outside", atom("covered_wp", 1, 2, 1, 4)),
        err("covered_wp_no_edge", atom("covered_wp", 1, 3, 1, 1)),
        err("covered_wp_unknown_uatm", atom("covered_wp", 2, 3, 7, 1)),
        err("loc_twice", atom("loc", 1, 1, 2, 3, 1)),
        err("loc_outside", atom("loc", 2, 1, 1, 2, 9)),
        err("loc_unknown_agent", atom("loc", 4, 1, 1, 2, 1)),
        err("loc_no_edge", atom("loc", 3, 1, 1, 3, 1)),
        err("loc_twice", atom("loc", 3, 1, 3, 1, 99)),
        err("loc_off_plan", atom("loc", 3, 1, 1, 3, 1)),
        err("plan_no_edge", atom("plan", 2, 1, 1, 3)),
        err("plan_fork", atom("plan", 2, 1, 1, 3)),
        err("plan_cycle", atom("plan", 3, 1, 3, 1)),
        err("plan_cycle", atom("plan", 3, 1, 1, 2)),
        err("plan_cycle", atom("plan", 3, 1, 2, 3)),
        err("plan_unknown_agent", atom("plan", 5, 1, 1, 2)),
        warn("no_waypoints", atom("edge", 2, 9)),
        warn("no_waypoints", atom("edge", 3, 1)),
        warn("plan_without_loc", atom("plan", 5, 1, 1, 2)),
    }
    assert check_errors(instance) == expected


def test_check_encoding_accepts_the_paper() -> None:
    shown = check_errors(default_scenario().read_text())
    assert shown == {warn("no_waypoints", atom("edge", 7, 3))}


def test_check_encoding_integers() -> None:
    shown = check_errors('vp(1). vp(a). step("s"). agent(f(1)). uatm(1).')
    assert {s for s in shown if s.name == "err"} == {
        err("not_integer", Function("vp", [Function("a")])),
        err("not_integer", Function("step", [clingo.String("s")])),
        err("not_integer", Function("agent", [Function("f", [Number(1)])])),
    }


def test_errors_found_in_the_child_process(tmp_path: Path) -> None:
    # A recursive rule sends grounding and checking to the child process.
    path = tmp_path / "recursive_bad.lp"
    path.write_text(
        "vp(1..2).\nedge(1, 2).\nagent(1).\nstep(1).\nstep(T + 1) :- step(T), T < 3.\n"
        "loc(1, 1, 1, 9, 1).\nedge(2, 1).\n"
    )
    error = refused(path)
    assert error.line == 6
    assert "loc(1, 1, 1, 9, 1): the corridor from vp1 to vp9 does not exist" in error.message
    path.write_text(path.read_text().replace("loc(1, 1, 1, 9, 1)", "loc(1, 1, 1, 2, 1)"))
    scenario = load_scenario(path)
    assert [w.split(": ", 1)[1][:31] for w in scenario.warnings] == [
        "the corridor from vp1 to vp2 ha",
        "the corridor from vp2 to vp1 ha",
    ]


# ------------------------------------------------------------------ size


def write_large(path: Path, facts: int = 300_000, locs: int = 10_000) -> None:
    """A scenario of ``facts`` facts, ``locs`` of them loc facts (one line each)."""
    n = 300
    lines = [f"vp(1..{n}).", "uatm(1..50).", f"agent(1..{locs}).", "step(1..100)."]
    lines += [f"edge({u}, {u + 1})." for u in range(1, n)]
    lines += [f"edge_range({u}, {u + 1}, {p})." for u in range(1, n) for p in range(1, 31)]
    for a in range(1, locs + 1):
        u = a % (n - 1) + 1
        lines.append(f"loc({a}, 1, {u}, {u + 1}, {a % 30 + 1}).")
        lines.append(f"plan({a}, 1, {u}, {u + 1}).")
    i = 0
    while len(lines) < facts:
        u, m, p = i % (n - 1) + 1, i // (n - 1) % 50 + 1, i // ((n - 1) * 50) % 30 + 1
        lines.append(f"covered_wp({u}, {u + 1}, {m}, {p}).")
        i += 1
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.slow
def test_large_scenario_loads_in_seconds(tmp_path: Path) -> None:
    path = tmp_path / "large.lp"
    write_large(path)
    start = time.monotonic()
    scenario = load_scenario(path)
    took = time.monotonic() - start
    assert took < 30.0  # about 4 s on a laptop; clingo's own parsing is about half
    assert len(scenario.atoms_of("loc", 5)) == 10_000
    assert scenario.warnings == ()
    assert scenario.edge_length(1, 2) == 30
    start = time.monotonic()
    where = scenario.source_of(atom("loc", 7, 1, 8, 9, 8))
    assert time.monotonic() - start < 5.0
    assert where is not None
    assert path.read_text().splitlines()[where.line - 1] == "loc(7, 1, 8, 9, 8)."


# ------------------------------------------------------- read from the fact lines


def clingo_model(text: str) -> frozenset[clingo.Symbol]:
    """The unique model of ``text``, by clingo alone."""
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], text)
    ctl.ground([("base", [])])
    found: list[clingo.Symbol] = []
    ctl.solve(on_model=lambda m: found.extend(m.symbols(atoms=True)))
    return frozenset(found)


#: Fact lines only (the views and atoms are read from the text), with intervals,
#: an empty interval, negative numbers, repeated atoms and a commented line.
FACTS_ONLY = """\
vp(-1..4).
vp(2).
uatm(1..2).
agent(1..3). agent(3).
edge(1, 2).
edge(2, 3).
edge(-1, 4).
edge_range(1, 2, 1..5). % waypoints 1..5
edge_range(1, 2, 4..8).
edge_range(2, 3, 3).
edge_range(2, 3, 7..6).
cover(1, 1..2).
covered_wp(1, 2, 1..2, 2..3).
step(2..4).
loc(1, 2, 1, 2, 3).
loc(2, 3..2, 2, 3, 3).
loc(3, 3, 2, 3, 3).
plan(1..2, 2, 1, 2).
plan(3, 3, 2, 3).
"""


def test_fact_lines_give_what_clingo_gives(tmp_path: Path) -> None:
    path = tmp_path / "facts.lp"
    path.write_text(FACTS_ONLY)
    scenario = load_scenario(path)
    model = clingo_model(FACTS_ONLY)
    assert scenario.atoms == model
    for name, arity in VOCABULARY:
        expected = tuple(sorted(s for s in model if (s.name, len(s.arguments)) == (name, arity)))
        assert scenario.atoms_of(name, arity) == expected, name
    assert scenario.atoms_of("vp", 2) == ()
    assert scenario.vertiports == {-1, 0, 1, 2, 3, 4}
    assert scenario.agents == {1, 2, 3}
    assert scenario.uatms == {1, 2}
    assert scenario.edges == {(1, 2), (2, 3), (-1, 4)}
    assert scenario.waypoints(1, 2) == tuple(range(1, 9))
    assert scenario.waypoints(2, 3) == (3,)
    assert scenario.edge_length(-1, 4) == 0
    assert scenario.first_step == 2  # loc(2, 3..2, ...) gives no atom
    assert scenario.source_of(atom("edge_range", 1, 2, 6)) == Location(
        str(path), 9, "edge_range(1, 2, 4..8)."
    )
    assert scenario.source_of(atom("agent", 3)) == Location(str(path), 4, "agent(1..3). agent(3).")


def test_rules_over_the_views_are_read_from_clingo(tmp_path: Path) -> None:
    # The same scenario with the core predicates given (also) by rules: each view
    # comes from clingo's model, and must not change.
    rules = FACTS_ONLY + (
        "vp(V + 10) :- edge(_, V), V > 3.\n"
        "agent(A + 3) :- loc(A, 2, _, _, _).\n"
        "edge(4, 14) :- vp(14).\n"
        "edge_range(4, 14, 1..3) :- edge(4, 14).\n"
        "loc(4, 1, 4, 14, 2) :- agent(4).\n"
        "plan(4, 1, 4, 14) :- agent(4).\n"
        "cover(2, V) :- vp(V), V > 10.\n"
    )
    path = tmp_path / "rules.lp"
    path.write_text(rules)
    scenario = load_scenario(path)
    model = clingo_model(rules)
    assert scenario.atoms == model
    assert scenario.vertiports == {-1, 0, 1, 2, 3, 4, 14, 24}  # 24: edge(4, 14)
    assert scenario.agents == {1, 2, 3, 4}
    assert (4, 14) in scenario.edges
    assert scenario.waypoints(4, 14) == (1, 2, 3)
    assert scenario.first_step == 1
    for name, arity in VOCABULARY:
        expected = tuple(sorted(s for s in model if (s.name, len(s.arguments)) == (name, arity)))
        assert scenario.atoms_of(name, arity) == expected, name


def test_an_error_message_reads_the_fact_lines(tmp_path: Path) -> None:
    # Messages that look through a predicate's atoms (other places, edge ranges).
    path = tmp_path / "twice.lp"
    path.write_text(
        "vp(1..2).\nedge(1, 2).\nedge_range(1, 2, 1..3).\nedge_range(1, 2, 5..6).\n"
        "agent(1).\nloc(1, 1, 1, 2, 6).\nloc(1, 1, 1, 2, 2).\nloc(1, 1, 1, 2, 5).\n"
        "plan(1, 1, 1, 2).\nloc(1, 2, 1, 2, 4).\n"
    )
    error = refused(path)
    assert error.line == 6
    assert "(also loc(1, 1, 1, 2, 2), loc(1, 1, 1, 2, 5))" in error.message
    path.write_text(path.read_text().replace("loc(1, 1, 1, 2, 2).\nloc(1, 1, 1, 2, 5).\n", ""))
    error = refused(path)
    assert error.line == 8
    assert "waypoint 4 is not on the corridor from vp1 to vp2" in error.message
    assert "its edge_range is 1, 2, 3, 5, 6" in error.message


def test_a_large_static_program_within_the_budget_stays_in_this_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Above _STATIC_LIMIT a program without recursion is grounded here when the
    # budget covers its estimated size; otherwise (or when it recurses) in a child.
    import assistant.world.scenario.grounding as grounding
    import assistant.world.scenario.loading as module

    children: list[float] = []
    real = module._try_in_child

    def child(text: str, file: str, budget: float, line: int, memory: int | None = None) -> Any:
        # The budget asked for is recorded; the child itself gets time enough
        # that a loaded machine does not turn a path check into a time-out.
        children.append(budget)
        return real(text, file, max(budget, 30.0), line, memory)

    monkeypatch.setattr(module, "_try_in_child", child)
    monkeypatch.setattr(grounding, "_STATIC_LIMIT", 100)
    monkeypatch.setattr(grounding, "_SECONDS_PER_ATOM", 0.001)
    path = tmp_path / "static.lp"
    path.write_text("vp(1..2).\nedge(1, 2).\nedge_range(1, 2, 1..300).\n")
    assert load_scenario(path, time_budget=1.0).edge_length(1, 2) == 300  # limit 1,000
    assert children == []
    assert load_scenario(path, time_budget=0.2).edge_length(1, 2) == 300  # limit 200
    assert children == [0.2]
    path.write_text("vp(1..2).\nstep(1).\nstep(T + 1) :- step(T), T < 5.\n")
    assert load_scenario(path, time_budget=5.0).first_step == 1
    assert children == [0.2, 5.0]


def test_the_generated_xl_tier_fits_the_default_budget() -> None:
    # 100,000 agents (uatm scenario generate --vertiports 5000 --agents 100000
    # --uatms 200 --seed 1) estimate 1.13 million atoms: grounded in this process.
    import assistant.world.scenario.grounding as module

    assert module._in_process_limit(module.DEFAULT_BUDGET) >= 1_131_537
    assert module._in_process_limit(1.0) == module._STATIC_LIMIT


def test_source_of_picks_the_first_statement_among_interval_lines_and_rules(
    tmp_path: Path,
) -> None:
    path = tmp_path / "first.lp"
    path.write_text(
        "vp(1..3).\nedge(1, 2).\nedge(2, 3).\nagent(1..9).\n"  # lines 1-4
        "plan(A, 1, 2, 3) :- agent(A), A > 6.\n"  # 5: agents 7..9 (before the lines below)
        "plan(1..4, 1, 1, 2).\n"  # 6
        "plan(3..8, 1, 1, 2).\n"  # 7: agents 3, 4 also on line 6
        "plan(5..9, 1, 2, 3).\n"  # 8: agents 7..9 also by the rule on line 5
        "plan(A, 1, 1, 2) :- agent(A), A > 8.\n"  # 9: agent 9 (after line 7's interval)
        "plan(A, 1, 1, 2) :- agent(A), A = 20.\n"  # 10: its body never holds
    )
    scenario = load_scenario(path)
    assert scenario.source_of(atom("plan", 4, 1, 1, 2)).line == 6  # type: ignore[union-attr]
    assert scenario.source_of(atom("plan", 5, 1, 1, 2)).line == 7  # type: ignore[union-attr]
    assert scenario.source_of(atom("plan", 9, 1, 1, 2)).line == 9  # type: ignore[union-attr]
    assert scenario.source_of(atom("plan", 8, 1, 2, 3)).line == 5  # type: ignore[union-attr]
    assert scenario.source_of(atom("plan", 5, 1, 2, 3)).line == 8  # type: ignore[union-attr]
    assert scenario.source_of(atom("plan", 7, 2, 1, 2)) is None
    # Not in the model: the first rule whose head matches, though its body fails.
    assert scenario.source_of(atom("plan", 20, 1, 1, 2)).line == 9  # type: ignore[union-attr]


# --- A rule's nodes read through clingo's C API (scenario._Node.read) ------------------


def _nodes(text: str) -> list[Any]:
    found: list[Any] = []
    clingo.ast.parse_string(text, found.append)
    return found


def _shape(node: Any) -> Any:
    """A node read into Python, as plain values: its type, its attributes, its text."""
    from assistant.world.scenario.statements import _Node

    if isinstance(node, _Node):
        attrs = tuple((k, _shape(v)) for k, v in sorted(node._attrs.items()))
        return (node.ast_type, attrs, tuple(node.child_keys), str(node))
    if isinstance(node, list):
        return tuple(map(_shape, node))
    return node


def test_nodes_read_through_the_c_api_are_those_read_by_clingo_ast(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``_Node.read`` gives every statement of the shipped scenarios, of generated
    ones and of rules of every construct the same node, attribute for attribute,
    as ``_Node`` reading through ``clingo.ast``; where the binding is not as
    expected it gives way to ``_Node``."""
    from generator import generate

    from assistant.world.scenario import statements as module

    texts = [default_scenario().read_text(encoding="utf-8")]
    texts += [p.read_text(encoding="utf-8") for p in encoding_path("scenarios").glob("*.lp")]
    texts += [generate(seed).to_asp() for seed in range(5)]
    texts.append(
        'p(X) :- q(X, "a"), not r(X), X = 1..3, -s(X), |X| < 4, #count { Y : t(Y) } > 1.\n'
        "{ u(X) : q(X, _) } :- v(X; X + 1), w(@f(X)), X != (2, a).\n"
        "x(X) :- y(X) : z(X); #sum { A, B : q(A, B) } = S, S \\ 2 = 0, X = -S ** 2.\n"
    )
    nodes = [n for text in texts for n in _nodes(text)]
    assert len(nodes) > 300
    for node in nodes:
        assert _shape(module._Node.read(node)) == _shape(module._Node(node)), str(node)
    assert module._C_AST

    def changed(self: Any, node: Any) -> Any:
        raise AttributeError("_rep")

    monkeypatch.setattr(module, "_C_AST", True)  # (restored after the test)
    monkeypatch.setattr(module._CReader, "node", changed)
    assert _shape(module._Node.read(nodes[-1])) == _shape(module._Node(nodes[-1]))
    assert module._C_AST is False  # and clingo.ast from then on
