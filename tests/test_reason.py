"""The reasoner's reading of atoms: through clingo's C API directly
(``reason._c_facts_of``) it finds exactly what clingo's Python API finds, for
every predicate of every control of a session, and where the binding is not as
expected it gives way to the Python API."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import clingo
import pytest
from clingo import ast

from assistant.core.resources import default_scenario, encoding_path
from assistant.dialogue.session import Session
from assistant.world import encodings, reason
from assistant.world import model as answer_set
from assistant.world.scenario import load_scenario


def grounded_controls() -> list[clingo.Control]:
    """The controls of a session after a report and a step (atoms of every kind:
    the scenario's, the orders', the messages', the steps')."""
    session = Session(load_scenario(default_scenario()), speaker=3)
    for sentence in ("UATM 1, the corridor from vp2 to vp3 is congested.", "Next step."):
        assert session.handle(sentence).ok, sentence
    return list(session.reasoner.controls)


def test_the_c_api_reads_what_the_python_api_reads() -> None:
    read = 0
    for ctl in grounded_controls():
        for name, arity, positive in ctl.symbolic_atoms.signatures:
            if not positive:
                continue
            found = answer_set._c_facts_of(ctl, name, arity)
            assert found == answer_set._api_facts_of(ctl, name, arity), (name, arity)
            read += len(found)
            for most in (0, 1, 3):  # the first few of them
                assert answer_set._c_facts_of(ctl, name, arity, most) == found[:most]
                assert answer_set._api_facts_of(ctl, name, arity, most) == found[:most]
        assert answer_set._c_facts_of(ctl, "no_such_predicate", 3) == []
    assert read > 500  # the session's atoms (813 here), not an empty table


def test_the_c_api_finds_what_the_python_api_finds() -> None:
    """``Model.__contains__`` through clingo's C API (``_c_holds``): every atom of
    every control's symbol table, and atoms it does not have (of its predicates,
    with other arguments, and of none), found as the Python API finds them."""
    found = 0
    for ctl in grounded_controls():
        table = [a.symbol for a in ctl.symbolic_atoms]
        others = [clingo.Function(s.name, [*s.arguments, clingo.Number(0)]) for s in table[:50]]
        others += [clingo.Function("no_such_predicate", [clingo.Number(1)])]
        for atom in table + others:
            held = ctl.symbolic_atoms[atom]
            looked_up = answer_set._c_holds(ctl, atom)
            assert looked_up == (held is not None and held.is_fact), atom
            found += looked_up is True
    assert found > 500


def test_a_look_up_not_as_expected_gives_way_to_the_python_api(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ctl = grounded_controls()[-1]
    model = answer_set.Model(ctl)
    atom = answer_set._api_facts_of(ctl, "rerouted", 2)[0]

    def changed(*_: Any) -> bool:
        raise AttributeError("_rep")

    monkeypatch.setattr(answer_set, "_c_holds", changed)
    monkeypatch.setattr(answer_set, "_C_API", True)
    assert atom in model
    assert answer_set._C_API is False
    assert clingo.Function("rerouted", [clingo.Number(99), clingo.Number(99)]) not in model


def test_few_atoms_are_read_and_many_are_not() -> None:
    session = Session(load_scenario(default_scenario()), speaker=3)
    assert session.handle("UATM 1, the corridor from vp2 to vp3 is congested.").ok
    model = session.state_model()
    for name, arity in (("rerouted", 2), ("agent", 1), ("moving", 6), ("no_such", 2)):
        atoms = model.of(name, arity)
        for most in (0, 2, len(atoms), len(atoms) + 1, 100):
            expected = atoms if len(atoms) <= most else None
            assert model.few(name, arity, most) == expected, (name, most)


def test_a_binding_not_as_expected_gives_way_to_the_python_api(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ctl = grounded_controls()[-1]
    expected = answer_set._api_facts_of(ctl, "rerouted", 2)
    assert expected

    def changed(*_: Any) -> list[clingo.Symbol]:
        raise AttributeError("_rep")

    monkeypatch.setattr(answer_set, "_c_facts_of", changed)
    monkeypatch.setattr(answer_set, "_C_API", True)
    assert answer_set._facts_of(ctl, "rerouted", 2) == expected
    assert answer_set._C_API is False  # and the Python API from then on
    assert answer_set._facts_of(ctl, "rerouted", 2) == expected


def test_without_the_c_api_controls_are_opened_and_seeded_the_same(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """With the C API off (``_C_API``: a binding not as expected), a control opened
    again grounds the opening parts and a window is given its atoms through
    ``Backend``: a session giving every order form (some refused: rebuilds) with
    windows replies the same and holds the same atoms."""
    monkeypatch.setattr(reason.Reasoner, "WINDOW", 1.05)  # a window at most steps
    path = encoding_path("scenarios/trip.lp")
    through_c = _orders_session(path, 1, 3)
    monkeypatch.setattr(answer_set, "_C_API", False)
    every = answer_set._every_fact(grounded_controls()[0])
    assert every and answer_set._symbol_array(every) is None  # so no opening is kept
    assert _orders_session(path, 1, 3) == through_c


def test_the_atoms_read_a_signature_at_a_time_are_the_symbol_table() -> None:
    """``Model.atoms`` (in one pass through the C API, or a signature at a time)
    is every fact of the symbol tables, classically negated atoms too;
    ``atoms_but`` leaves out exactly the predicates it is given."""
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], "p(1..3). -q(2). r(X) :- p(X), not -q(X). s(a).")
    ctl.ground([("base", [])])
    controls = [*grounded_controls(), ctl]
    for ctls in [[c] for c in controls] + [controls]:
        model = answer_set.Model(ctls)
        table = frozenset(a.symbol for c in ctls for a in c.symbolic_atoms if a.is_fact)
        assert model.atoms == table
        names = {a.name for a in table}
        for left_out in ({"q"}, {"r", "s"}, set(list(sorted(names))[:3])):
            kept = {a for a in table if a.name not in left_out}
            assert model.atoms_but(left_out) == kept
            # the reading a signature at a time (without the C API) is the same
            assert model._atoms_by_signature(left_out) == kept
    assert clingo.parse_term("-q(2)") in answer_set.Model([ctl]).atoms


def test_the_predicates_with_atoms_are_those_the_api_finds(monkeypatch: pytest.MonkeyPatch) -> None:
    """``_with_atoms`` (which predicates a control has an atom of: what a step's
    rules are kept by) through the C API is what the Python API finds, for the
    predicates declared without atoms and those never declared too."""
    for ctl in grounded_controls():
        signatures = [(n, a) for n, a, positive in ctl.symbolic_atoms.signatures if positive]
        asked = [*signatures, ("nothing", 3), ("pos", 4)]
        through_c = answer_set._with_atoms(ctl, asked)
        empty = set(signatures) - through_c
        assert through_c and empty  # (both kinds are asked about)
        monkeypatch.setattr(answer_set, "_C_API", False)
        assert answer_set._with_atoms(ctl, asked) == through_c
        monkeypatch.setattr(answer_set, "_C_API", True)
        assert all(not answer_set._facts_of(ctl, *sig) for sig in empty)


def test_each_question_form_has_its_part_and_only_its_rules() -> None:
    """A rule of questions.lp that reads a question of form F (``query(q, F...)``)
    is in the part ``query_F(q)``, and none is left in ``query(q)``: a question
    grounds ``query(q)`` with its form's part only (``Reasoner.query``), so a rule
    elsewhere would never be grounded for it."""
    from assistant.core.resources import encoding_path

    text = encoding_path("questions.lp").read_text(encoding="utf-8")
    parts = re.split(r"^#program ([a-z_]+)(?:\(([a-z_, ]*)\))?\.$", text, flags=re.M)
    read: dict[str, set[str]] = {}
    for name, _params, body in zip(parts[1::3], parts[2::3], parts[3::3], strict=True):
        rules = "\n".join(line for line in body.splitlines() if not line.startswith("%"))
        for asked in re.findall(r"query\(q, ([a-z_]+)", rules):
            read.setdefault(name, set()).add(asked)
    assert read, "no question read"
    for name, forms in read.items():
        assert forms == {name.removeprefix("query_")} and name.startswith("query_"), (name, forms)


# --- The encodings as the grounder is given them ---------------------------------------

#: Sentences that ground every kind of part: orders of each form, steps with
#: clearances, holds and landings, and questions.
TRIP = (
    "UATM 1, the corridor from vp2 to vp3 is congested.",
    "Next step.",
    "UATM 1, the corridor from vp2 to vp3 is clear.",
    "Agent 1, cleared for take-off.",
    "Which agents are covered by UATM 1?",
    "When will agent 5 land?",
    "Run until agent 1 lands.",
    "Where is agent 2?",
)
PAPER = (
    "UATM 1, the corridor from vp2 to vp3 is congested.",
    "UATM 1, the corridor from vp7 to vp3 is congested.",
    "UATM 1, the corridor from vp7 to vp3 is clear.",  # one of two closed reopened
    "UATM 1, detour all agents heading to vp3 via vp7.",
    "Next step.",
    "Why was agent 3 rerouted?",
    "Which agents are not covered by UATM 2?",
    "Next step.",
)


def _anonymous(text: str) -> list[str]:
    """The body literals of ``text``'s rules that hold an anonymous variable."""
    found: list[str] = []

    def statement(stm: clingo.ast.AST) -> None:
        if stm.ast_type != clingo.ast.ASTType.Rule:
            return
        for lit in stm.body:
            if lit.ast_type == clingo.ast.ASTType.Literal and any(
                str(v) == "_" for v in encodings._variables(lit)
            ):
                found.append(str(lit))

    clingo.ast.parse_string(text, statement)
    return found


def _rules(text: str) -> int:
    rules: list[clingo.ast.AST] = []
    clingo.ast.parse_string(
        text, lambda s: rules.append(s) if s.ast_type == clingo.ast.ASTType.Rule else None
    )
    return len(rules)


def test_the_grounder_gets_every_rule_with_no_anonymous_variable() -> None:
    made = 0
    for name in encodings.ENCODINGS:
        written, given = encodings.encoding_text(name), encodings.grounding_text(name)
        negative = [x for x in _anonymous(written) if x.startswith("not ")]
        # every rule, and one more for each negative literal with an anonymous variable
        assert _rules(given) == _rules(written) + len(negative), name
        assert _anonymous(given) == [], name
        assert given.count(f"not {encodings.PROJECTED}_") == len(negative), name
        made += len(_anonymous(written))
    assert made > 50  # the encodings' literals with "_" (113 here)


def _session_atoms(scenario: str, speaker: int, sentences: tuple[str, ...]) -> frozenset[str]:
    path = default_scenario() if scenario == "paper" else encoding_path(f"scenarios/{scenario}.lp")
    session = Session(load_scenario(path), speaker=speaker)
    for sentence in sentences:
        reply = session.handle(sentence)
        assert reply.kind != "error", (sentence, reply.text)
        if session.pending is not None:
            session.handle("Affirm.")
    atoms: set[str] = set()
    for ctl in session.reasoner.controls:
        atoms.update(str(a.symbol) for a in ctl.symbolic_atoms if a.is_fact)
    model = session.state_model().atoms
    assert not any(a.name.startswith(encodings.PROJECTED) for a in model)  # left out of the model
    return frozenset(a for a in atoms if not a.startswith(encodings.PROJECTED))


@pytest.mark.parametrize(
    ("scenario", "speaker", "sentences"), [("paper", 3, PAPER), ("trip", 3, TRIP)]
)
def test_the_grounder_text_gives_the_same_answer_set(
    monkeypatch: pytest.MonkeyPatch, scenario: str, speaker: int, sentences: tuple[str, ...]
) -> None:
    """The encodings as the grounder is given them and as they are written give the
    same atoms that hold (the facts of every control), over a session that grounds
    every kind of part."""
    given = _session_atoms(scenario, speaker, sentences)
    monkeypatch.setattr(encodings, "grounding_text", encodings.encoding_text)
    written = _session_atoms(scenario, speaker, sentences)
    assert given == written
    assert len(given) > 500


# --- An order grounds only the rules that can hold for it (reason.PRUNE) ------------------


def _orders_session(path: Path, speaker: int, rounds: int) -> tuple[list[Any], frozenset[str]]:
    """A session that gives every order form ``forms`` finds (some refused, some
    kept, some read back and confirmed), then a step, ``rounds`` times: its
    structured replies, and the atoms of every control."""
    from test_authority import forms, sentence

    session = Session(load_scenario(path), speaker=speaker)
    replies: list[Any] = []
    for _ in range(rounds):
        for addressee, text, _allowed in list(forms(session))[:12]:
            reply = session.handle(sentence(session, addressee, text))
            replies.append(reply.to_json())
            if session.pending is not None:
                replies.append(session.handle("Affirm.").to_json())
        replies.append(session.handle("Next step.").to_json())
    replies.append(session.handle("Why?").to_json())
    atoms: set[str] = set()
    for ctl in session.reasoner.controls:
        atoms.update(str(a.symbol) for a in ctl.symbolic_atoms if a.is_fact)
    return replies, frozenset(atoms)


@pytest.mark.parametrize(
    ("scenario", "speaker", "rounds"), [("paper", 3, 3), ("trip", 1, 4), ("trip", 3, 3)]
)
def test_an_order_grounds_fewer_rules_and_the_same_atoms(
    monkeypatch: pytest.MonkeyPatch, scenario: str, speaker: int, rounds: int
) -> None:
    """With ``PRUNE`` (only the rules of the order parts that can have an instance
    for the order, and of the step parts whose body predicates have atoms), ``LAZY`` (a control given a part's statements when it first
    grounds it) and ``CARRY`` (a control opened again given the opening parts'
    atoms), and without any (all rules, all statements when a control is opened,
    the opening parts grounded in each), sessions giving every order form reply
    the same and ground the same atoms."""
    path = default_scenario() if scenario == "paper" else encoding_path(f"scenarios/{scenario}.lp")
    grounded: list[list[tuple[str, list[clingo.Symbol]]]] = []
    original = reason.Reasoner._ground

    def recording(self: Any, parts: Any, facts: Any, ctl: Any = None) -> None:
        grounded.append(list(parts))
        original(self, parts, facts, ctl)

    monkeypatch.setattr(reason.Reasoner, "_ground", recording)
    steps: list[int] = []  # the rules of step parts each ground call takes
    rules = {r.part for r in encodings.encodings().step_rules}
    step_parts = reason.Reasoner._step_parts

    def counting(self: Any, parts: Any) -> Any:
        taken = step_parts(self, parts)
        steps.append(sum(name in rules for name, _ in taken))
        return taken

    monkeypatch.setattr(reason.Reasoner, "_step_parts", counting)
    pruned = _orders_session(path, speaker, rounds)
    parts_pruned = sum(len(p) for p in grounded)
    steps_pruned = sum(steps)
    grounded.clear()
    steps.clear()
    monkeypatch.setattr(reason, "PRUNE", False)
    monkeypatch.setattr(reason, "LAZY", False)
    monkeypatch.setattr(reason, "CARRY", False)
    whole = _orders_session(path, speaker, rounds)
    assert pruned[0] == whole[0]
    assert pruned[1] == whole[1]
    assert len(pruned[1]) > 500
    assert parts_pruned < 0.8 * sum(len(p) for p in grounded)  # rules were left out
    # and of the steps' rules too
    assert 0 < steps_pruned < 0.8 * sum(steps)


def _opened(r: reason.Reasoner, carry: bool) -> clingo.Control:
    """A control ``r`` opens for its facts, with ``CARRY`` on or off, and then
    grounds its first step on."""
    was, reason.CARRY = reason.CARRY, carry
    try:
        ctl = r._open()
    finally:
        reason.CARRY = was
    r._encodings.give(ctl, ["step"], r._added[ctl])
    ctl.ground([("step", [clingo.Number(0)])])
    return ctl


@pytest.mark.parametrize("scenario", ["paper", "trip"])
def test_a_control_opened_again_holds_the_same_atoms_in_the_same_order(scenario: str) -> None:
    """``CARRY``: a control opened again for the same facts, given the atoms the
    opening parts derived the last time, holds every atom of one that grounds
    them, predicate by predicate in the same order, after its first step too,
    and shows the same atoms (``base``'s ``#show``)."""
    path = default_scenario() if scenario == "paper" else encoding_path(f"scenarios/{scenario}.lp")
    r = Session(load_scenario(path), speaker=3).reasoner
    r.reset([], 0)  # the first open
    r._open()  # the second: it reads what the opening parts derived
    assert r._opening is not None and r._opening.count > 100
    carried, grounded = _opened(r, True), _opened(r, False)
    assert r._added[carried] == {"base", "step"}  # no rule of the opening parts was given

    def held(ctl: clingo.Control) -> list[tuple[str, int, bool]]:  # with an atom
        return sorted(
            s for s in ctl.symbolic_atoms.signatures if any(ctl.symbolic_atoms.by_signature(*s))
        )

    signatures = held(grounded)
    assert held(carried) == signatures
    for name, arity, positive in signatures:
        atoms = [a.symbol for a in grounded.symbolic_atoms.by_signature(name, arity, positive)]
        again = [a.symbol for a in carried.symbolic_atoms.by_signature(name, arity, positive)]
        assert again == atoms, (name, arity)
    shown: list[list[clingo.Symbol]] = []
    for ctl in (carried, grounded):
        ctl.solve(on_model=lambda m: shown.append(sorted(m.symbols(shown=True))))
    assert shown[0] == shown[1] and 0 < len(shown[0]) < len(carried.symbolic_atoms)


def test_the_parts_hold_every_statement_once_after_their_program() -> None:
    enc = encodings.encodings()
    runs = enc.parts
    assert {"base", "query", "order__1"} <= set(runs)
    assert {r.part for r in enc.step_rules} <= set(runs)
    assert {r.of for r in enc.step_rules} == encodings.STEP_PARTS
    program = ast.ASTType.Program
    for name, run in runs.items():
        assert run[0].ast_type == program and run[0].name == name
        assert all(s.name == name for s in run if s.ast_type == program)
    given = sorted(str(s) for run in runs.values() for s in run if s.ast_type != program)
    assert given == sorted(str(s) for s in enc.statements if s.ast_type != program)


def test_a_rule_is_left_out_only_when_a_literal_of_it_cannot_hold() -> None:
    enc = encodings.encodings()
    order = {"order", "send"}
    base = {("order", 1), ("order_at", 2), ("order_by", 2)}
    every = [r for r in enc.order_rules if r.of in order]
    for given in (base, base | {("congested", 4)}, base | {("takeoff", 2)}):
        kept, gives = enc.alive(order, given, set())
        assert 0 < len(kept) < len(every)
        have = given | gives | enc.elsewhere
        for rule in every:
            # kept exactly when each literal's predicate can have an atom for the order
            assert (rule in kept) == (rule.needs <= have), rule
        assert gives == {r.gives for r in kept if r.gives is not None}
    # what the order's rules gave is read by the decision's
    _, gives = enc.alive(order, base | {("congested", 4)}, set())
    decide = {"decide", "sent"}
    with_held, _ = enc.alive(decide, base | {("congested", 4)}, gives)
    without, _ = enc.alive(decide, base | {("congested", 4)}, set())
    assert len(without) < len(with_held)
