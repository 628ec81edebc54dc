"""Every sentence a why-not says is true: the negative templates, read back.

The English of a step that does not hold is its predicate's ``not:`` or ``none:``
template (encodings/*.lp doc comments). Saying "not" is easy to get wrong: a
negative template must state the negation of the atom, which is weaker than the
opposite claim of something else ("order 1 does not route agent 3 directly",
not "UATM 1 does not cover agent 3"). This test reads each rendered negative
sentence back into a claim it can check against the answer set, without the
template's own predicate to lean on:

- a template that is the plain negation of its predicate's positive template
  (one verb negated: ``covers`` -> ``does not cover``, ``has a`` -> ``has no``,
  ...; ``negations``) claims that no atom of the predicate holds with the
  arguments it names: an argument the words leave out may be anything (so
  "order 1 does not concern agent 3", said of clause 2 while clause 1 concerns
  it, is false);
- any other negative template must have a reading here, in ``MEANINGS``: what
  its words claim does not hold, as an ASP body over the answer set;
- a template with no reading, or "no case where ..." (a ``none:`` missing),
  fails.

The claims of every negative step of every explanation over the paper's
scenario, the trip and generated scenarios are grounded together with the
answer set; a claim found to hold is a sentence that lies.
"""

from __future__ import annotations

import re
from typing import Any

import clingo
import pytest
from clingo import Symbol
from support import OPEN, step_atom
from test_support import asked_sessions, questions

from assistant.core.resources import default_scenario
from assistant.dialogue.session import Session
from assistant.explain.explainer import _FIELD
from assistant.world.encodings import ENCODINGS
from assistant.world.rules import Doc, load_program
from assistant.world.scenario import load_scenario

PROGRAM = load_program(ENCODINGS)

#: One verb of a positive template, and its negation.
VERBS = {
    "covers": "does not cover",
    "concerns": "does not concern",
    "reroutes": "does not reroute",
    "relays": "does not relay",
    "goes": "does not go",
    "uses": "does not use",
    "passes": "does not pass",
    "reaches": "does not reach",
    "flies": "does not fly",
    "sends": "does not send",
    "acknowledges": "does not acknowledge",
    "answers": "does not answer",
    "starts": "does not start",
    "ends": "does not end",
    "touches": "does not touch",
    "receives": "does not receive",
    "is": "is not",
    "are": "are not",
    "can": "cannot",
    "was": "was not",
    "gave": "did not give",
    "reported": "did not report",
    "ordered": "did not order",
    "cleared": "did not clear",
    "told": "did not tell",
    "holds": "does not hold",
    "needs": "does not need",
    "takes": "does not take",
    "asks": "does not ask",
    "waits": "does not wait",
    "lies": "does not lie",
    "exists": "does not exist",
    "changes": "does not change",
    "decides": "does not decide",
    "gives": "does not give",
    "has": "does not have",
}
#: Words whose negation is a word: ``has a new route`` -> ``has no new route``.
DETERMINERS = {"a": "no", "some": "no"}


def negations(positive: str) -> set[str]:
    """The plain negations of a positive template: one verb negated, or one
    determiner turned into "no"."""
    words = positive.split(" ")
    out = set()
    for i, word in enumerate(words):
        for table in (VERBS, DETERMINERS):
            if word in table:
                out.add(" ".join([*words[:i], table[word], *words[i + 1 :]]))
    return out


#: What a negative template that is not a plain negation says does not hold:
#: ASP bodies (``|``: each of them), the template's fields as ``{P}`` (a field
#: left open by a why-not is any value), read from its words. A field the words
#: leave out is any value, but the order ``{R}`` of a sentence about the state
#: when an order is given: it is the order the explanation is about.
MEANINGS: dict[str, str] = {
    # the scenario's positions and plans
    # (a position, given or flown to, is one: a sentence about one is about both)
    "at step {T}, agent {A} is not on the corridor from vp{U} to vp{V}": "pos({A}, {T}, {U}, {V}, _)",
    "at step {T}, agent {A} has no position": "pos({A}, {T}, _, _, _)",
    "at step {T}, agent {A}'s plan has no corridor from vp{U} to vp{V}": "plan({A}, {T}, {U}, {V})",
    "at step {T}, agent {A}'s plan has no corridor from vp{U}": "plan({A}, {T}, {U}, _)",
    "at step {T}, agent {A}'s plan has no corridor to vp{V}": "plan({A}, {T}, _, {V})",
    "at step {T}, agent {A} has no plan": "plan({A}, {T}, _, _)",
    "order {R} was given at no step": "order_at({R}, _)",
    "no order was given at step {T}": "order_at(_, {T})",
    # an order's state: said of the order the explanation is about ({R})
    "agent {A} has no plan": "version({R}, {A}, O), leg(O, {A}, _, _)",
    "agent {A}'s plan has no end": "target({R}, {A}, _)",
    "order {R} considers no position of agent {A}": "at({R}, {A}, _, _, _)",
    "order {R} does not consider agent {A} on a corridor from vp{U}": "at({R}, {A}, {U}, _, _)",
    "order {R} does not consider agent {A} on a corridor to vp{V}": "at({R}, {A}, _, {V}, _)",
    "order {R} does not consider agent {A} on the corridor from vp{U} to vp{V}": (
        "at({R}, {A}, {U}, {V}, _)"
    ),
    "order {R} does not consider agent {A} at waypoint {P} of the corridor from vp{U} to vp{V}": (
        "at({R}, {A}, {U}, {V}, {P})"
    ),
    "no clause of order {R} decides agent {A}'s new route": "rules({R}, _, {A})",
    "agent {A} does not wait at vp{V} to ask for take-off from step {T}": "ready({A}, {V}, {T})",
    "agent {A} does not wait on the ground for take-off": "ready({A}, _, _)",
    "no UATM covers waypoint {P} of the corridor from vp{U} to vp{V}": "covered_wp({U}, {V}, _, {P})",
    "UATM {M} covers no waypoint of the corridor from vp{U} to vp{V}": "covered_wp({U}, {V}, {M}, _)",
    "order {R} considers no position of agent {A} (it is not flying, or the order is not about it)": (
        "positioned({R}, {A})"
    ),
    "agent {A} is not inside the corridor from vp{U} to vp{V}": "inside({R}, {A}, {U}, {V})",
    "agent {A}'s remaining route does not use the corridor from vp{U} to vp{V}": (
        "ahead({R}, {A}, {U}, {V})"
    ),
    "agent {A}'s remaining route has no corridor to vp{V}": "ahead({R}, {A}, _, {V})",
    "agent {A}'s remaining route has no corridor from vp{U}": "ahead({R}, {A}, {U}, _)",
    "agent {A} has no remaining route": "ahead({R}, {A}, _, _)",
    "agent {A}'s remaining route does not pass vp{W}": "passes({R}, {A}, {W})",
    "agent {A} has no route": "source({R}, {A}, _)",
    "agent {A}'s route neither starts nor ends at the speaker's vertiport": "answers_to({R}, {A})",
    # the network
    "the scenario names no link between UATMs, so every pair is linked": (
        "some_link | uatm(M), uatm(N), M != N, not link(M, N)"
    ),
    "UATM {M} cannot talk to UATM {N} directly": "link({M}, {N})",
    "UATM {N} cannot be reached from UATM {M} over the links": "hops({M}, {N}, _)",
    # the manager's words
    "order {R} does not clear agent {A} for take-off": "takeoff({R}, {A})",
    "no order cleared agent {A} for take-off": "takeoff(_, {A})",
    "order {R} does not clear agent {A} to land at vp{V}": "land({R}, {A}, {V})",
    "no order cleared agent {A} to land at vp{V}": "land(_, {A}, {V})",
    "order {R} does not clear agent {A} to land": "land({R}, {A}, _)",
    "no order cleared agent {A} to land": "land(_, {A}, _)",
    "order {R} does not tell agent {A} to hold": "hold({R}, {A})",
    "no order told agent {A} to hold": "hold(_, {A})",
    "order {R} does not tell agent {A} to hold at waypoint {P}": "hold_at({R}, {A}, {P})",
    "order {R} does not tell agent {A} to hold at a waypoint": "hold_at({R}, {A}, _)",
    "no order told agent {A} to hold at waypoint {P}": "hold_at(_, {A}, {P})",
    "no order told agent {A} to hold at a waypoint": "hold_at(_, {A}, _)",
    "order {R} does not tell agent {A} to resume": "resume({R}, {A})",
    "no order told agent {A} to resume": "resume(_, {A})",
    "clause {K} of order {R} does not report the corridor from vp{U} to vp{V} congested": (
        "congested({R}, {K}, {U}, {V})"
    ),
    "order {R} does not report the corridor from vp{U} to vp{V} congested": (
        "congested({R}, _, {U}, {V})"
    ),
    "order {R} reports no corridor congested": "congested({R}, _, _, _)",
    "clause {K} of order {R} does not report the corridor from vp{U} to vp{V} clear": (
        "reopen({R}, {K}, {U}, {V})"
    ),
    "order {R} does not report the corridor from vp{U} to vp{V} clear": "reopen({R}, _, {U}, {V})",
    "order {R} reports no corridor clear": "reopen({R}, _, _, _)",
    "clause {K} of order {R} does not detour the agents heading to vp{G} via vp{W}": (
        "detour_via({R}, {K}, {G}, {W})"
    ),
    "order {R} does not detour the agents heading to vp{G} via vp{W}": "detour_via({R}, _, {G}, {W})",
    "order {R} detours no agents heading to vp{G} via a vertiport": "detour_via({R}, _, {G}, _)",
    "order {R} orders no detour via a vertiport": "detour_via({R}, _, _, _)",
    "clause {K} of order {R} does not detour the agents heading to vp{G} along a given route": (
        "detour_route({R}, {K}, {G})"
    ),
    "order {R} does not detour the agents heading to vp{G} along a given route": (
        "detour_route({R}, _, {G})"
    ),
    "order {R} orders no detour along a given route": "detour_route({R}, _, _)",
    "clause {K} of order {R} does not order agent {A} to change its route": (
        "reroute_agent({R}, {K}, {A})"
    ),
    "order {R} does not order agent {A} to change its route": "reroute_agent({R}, _, {A})",
    "order {R} orders no agent to change its route": "reroute_agent({R}, _, _)",
    "stop {I} of the route given in clause {K} of order {R} is not vp{X}": "route({R}, {K}, {I}, {X})",
    "order {R} gives no route": "route({R}, _, _, _)",
    "the route planner's route for agent {A} in order {R} does not go from vp{X} to vp{Y}": (
        "proposal({R}, {A}, {X}, {Y})"
    ),
    "the route planner proposed no route for agent {A} in order {R}": "proposal({R}, {A}, _, _)",
    "the route planner did not report that it found no route for agent {A} in order {R}": (
        "no_proposal({R}, {A})"
    ),
    # time
    "the corridor from vp{U} to vp{V} has no waypoint {P}": "wp({U}, {V}, {P})",
    "the route of order {R} for agent {A} has no corridor from vp{U}": "leg({R}, {A}, {U}, _)",
    "the route of order {R} for agent {A} has no corridor to vp{V}": "leg({R}, {A}, _, {V})",
    "at step {T}, agent {A} is not on a corridor from vp{U}": "pos({A}, {T}, {U}, _, _)",
    "at step {T}, agent {A} is not on a corridor to vp{V}": "pos({A}, {T}, _, {V}, _)",
    "after step {T}, agent {A} is to hold at no waypoint": "stop_at({A}, {T}, _, _, _)",
    "at step {T}, no UATM can send order {R}'s new route to agent {A}": "sends({R}, {A}, {T}, _)",
    "order {R} reaches agent {A} through UATM {M} at no step": "relay_at({R}, {A}, _, {M})",
    "agent {A}'s route ends at vp{V}": "leg_from({R}, {A}, {V}) | not leg_to({R}, {A}, {V})",
    "no corridor of agent {A}'s route enters vp{V}": "leg_to({R}, {A}, {V})",
    "at step {T}, agent {A} is not flying": "pos({A}, {T}, _, _, _) | flying({A}, {T})",
    "agent {A} does not take off at step {T}": "departs({A}, {T}, _, _, _)",
    "at step {T}, agent {A} is not waiting at vp{V}": "waiting({A}, {T}, {V})",
    "at step {T}, agent {A} is not waiting on the ground": "waiting({A}, {T}, _)",
    "at step {T}, agent {A} is not waiting to land at vp{G}": "arrived({A}, {T}, {G})",
    "at step {T}, agent {A} is not waiting to land": "arrived({A}, {T}, _)",
    "at step {T}, agent {A} has not landed at vp{G}": "landed({A}, {T}, {G})",
    "at step {T}, agent {A} has not landed": "landed({A}, {T}, _)",
    "no UATM covers agent {A}'s waypoint at step {T}": "covers(_, {A}, {T})",
    "at step {T}, agent {A} has not asked for take-off": "requests_takeoff({A}, {T}, _)",
    "at step {T}, agent {A} is not asking to land": "requests_landing({A}, {T}, _)",
    "after step {T}, agent {A} has no plan on board": "flies({A}, {T}, _)",
    "after step {T}, agent {A} is not holding": "halted({A}, {T})",
    "on its way to step {T}, agent {A} passes no waypoint of the corridor from vp{U} to vp{V}": (
        "moving({A}, {T}, _, {U}, {V}, _)"
    ),
    "on its way to step {T}, agent {A} passes no waypoint of a corridor to vp{V}": (
        "moving({A}, {T}, _, _, {V}, _)"
    ),
    "on its way to step {T}, agent {A} passes no waypoint": "moving({A}, {T}, _, _, _, _)",
    # the order's decisions and its delivery
    "the corridor from vp{U} to vp{V} is open": "closed({R}, {U}, {V})",
    "at step {T}, order {R} does not reach agent {A} directly from the speaker's UATM": (
        "due({R}, {A}, {T}), speaks_through({R}, M), covers(M, {A}, {T})"
    ),
    "order {R} reaches agent {A} directly from the speaker's UATM at no step": (
        "due({R}, {A}, T), speaks_through({R}, M), covers(M, {A}, T)"
    ),
    "at step {T}, order {R} does not reach agent {A} through UATM {M}": "relay_at({R}, {A}, {T}, {M})",
    "at step {T}, order {R} reaches agent {A} through no relaying UATM": "relay_at({R}, {A}, {T}, _)",
    "order {R} reaches agent {A} through a relaying UATM at no step": "relay_at({R}, {A}, _, _)",
    "when order {R} is given, order {R} does not reach agent {A}": (
        "order_at({R}, T), direct_at({R}, {A}, T) | order_at({R}, T), relay_at({R}, {A}, T, _)"
    ),
    "at step {T}, agent {A} has left its new route": "on_course({R}, {A}, {T})",
    "at step {T}, no UATM sends order {R}'s new route to agent {A}": "transmit({R}, {A}, {T}, _)",
    "at step {T}, agent {A} receives no new route": "receives({A}, {T}, _)",
    "order {R}'s new route was not delivered to agent {A} at step {T}": "transmit({R}, {A}, {T}, _)",
    "at step {T}, order {R} holds no route for agent {A}": "awaits({R}, {A}, {T})",
    "agent {A} has no new route": "new_leg({R}, {A}, _, _)",
    "no UATM relays order {R}'s new route to agent {A}": "relay({R}, {A}, _)",
    "the program part {X0} was not grounded for these arguments": "part({X0}, {X1}) | part({X0}, {X1}, {X2})",
    # run until an agent lands
    "nothing keeps time from bringing agent {A} down": "no_landing({Q}, {A}, _, _)",
    "no order of this step clears agent {A} for take-off": "cleared_now({Q}, {A})",
}


def reading(doc: Doc, template: str) -> str | None:
    """The claim a negative template denies, as an ASP body (``None``: none)."""
    if template in MEANINGS:
        return MEANINGS[template]
    if doc.text is None and template == f"it is not so that {doc.meaning}":
        return (
            f"{doc.name}({', '.join(f'{{{p}}}' for p in doc.params)})" if doc.params else doc.name
        )
    if doc.text is not None and (
        template in negations(doc.text) or template == f"it is not so that {doc.text}"
    ):
        said = set(_FIELD.findall(doc.text))
        args = [f"{{{p}}}" if p in said else "_" for p in doc.params]
        return f"{doc.name}({', '.join(args)})" if args else doc.name
    return None


def negative_templates(doc: Doc) -> list[str]:
    """The templates a step of ``doc``'s predicate that does not hold may be said with."""
    out = [t for t in (doc.negative, *doc.none) if t]
    if doc.negative is None:
        out.append(f"it is not so that {doc.text or doc.meaning}")
    return out


def _pattern(template: str) -> re.Pattern[str]:
    parts = _FIELD.split(template)
    regex = ""
    seen: set[str] = set()
    for i, part in enumerate(parts):
        if i % 2 == 0:
            regex += re.escape(part)
        else:
            regex += f"(?P={part})" if part in seen else f"(?P<{part}>.+?)"
            seen.add(part)
    return re.compile(regex + r"( \(.*\))?")


def claims(steps: list[dict[str, Any]]) -> list[tuple[str, str, str]]:
    """(sentence, template, ASP body it denies) of each negative step."""
    out = []
    for s in steps:
        if s["holds"]:
            continue
        atom = step_atom(s["atom"])
        doc = PROGRAM.doc(atom.name, len(atom.arguments))
        if doc is None:
            continue
        fitting = [t for t in negative_templates(doc) if _pattern(t).fullmatch(s["text"])]
        assert fitting, ("a negative step in words of no template", s)
        values = {p: _value(a) for p, a in zip(doc.params, atom.arguments)}
        for template in fitting:
            body = reading(doc, template)
            assert body is not None, ("a negative template with no reading", doc.name, template)
            for alternative in body.split(" | "):
                out.append((s["text"], template, _filled(alternative, values)))
    return out


def _filled(body: str, values: dict[str, str]) -> str:
    """An ASP body with its fields filled (an unknown one: any value)."""
    return re.sub(r"\{(\w+)\}", lambda m: values.get(m.group(1), "_"), body)


def _value(arg: Symbol) -> str:
    return "_" if arg == OPEN else str(arg)


def holding(model_atoms: frozenset[Symbol], bodies: set[str]) -> set[str]:
    """The ASP ``bodies`` that hold in the answer set ``model_atoms``."""
    ordered = sorted(bodies)
    ctl = clingo.Control(["--warn=none"])
    with ctl.backend() as backend:
        for a in model_atoms:
            backend.add_rule([backend.add_atom(a)])
    ctl.add("base", [], "\n".join(f"claim({i}) :- {b}." for i, b in enumerate(ordered)))
    ctl.ground([("base", [])])
    return {
        ordered[a.symbol.arguments[0].number] for a in ctl.symbolic_atoms.by_signature("claim", 1)
    }


def false_claims(model_atoms: frozenset[Symbol], found: list[tuple[str, str, str]]) -> list[Any]:
    """The claims of ``found`` that the answer set makes true (sentences that lie)."""
    true = holding(model_atoms, {body for _, _, body in found})
    return [(text, template) for text, template, body in found if body in true]


def explained() -> list[tuple[frozenset[Symbol], list[dict[str, Any]]]]:
    """Each session of ``tests/test_support.py`` (asked once, for its test and
    these: their group), its answer set after its questions, and the replies to
    them that are explanations."""
    return [
        (asked.atoms, [r for r in asked.replies if r["ok"] and r["kind"] == "explanation"])
        for asked in asked_sessions()
    ]


@pytest.mark.xdist_group("asked_sessions")
def test_every_negative_sentence_is_true() -> None:
    checked = 0
    for atoms, replies in explained():
        found: list[tuple[str, str, str]] = []
        for reply in replies:
            found += claims(reply["steps"])
        checked += len(found)
        lies = false_claims(atoms, found)
        assert not lies, sorted(set(lies))[:10]
    print(f"negative sentences checked: {checked}")
    assert checked >= 1000


def test_every_negative_template_has_a_reading() -> None:
    missing = [
        (doc.name, t)
        for doc in PROGRAM.docs.values()
        for t in negative_templates(doc)
        if reading(doc, t) is None
    ]
    assert not missing, missing


def test_a_negation_that_says_the_opposite_claim_is_caught(monkeypatch: Any) -> None:
    """Mutation check: ``direct_at``'s negation worded as it once was, "the
    speaker's UATM does not cover agent N" (said also of agents it covers but
    the order does not concern), and read as what those words say: the test
    finds the sentences that lie."""
    from dataclasses import replace

    key = ("direct_at", 3)
    wrong = "the speaker's UATM does not cover agent {A}"
    doc = replace(PROGRAM.docs[key], negative=wrong, none=(wrong,))
    monkeypatch.setitem(PROGRAM.docs, key, doc)
    monkeypatch.setitem(MEANINGS, wrong, "speaks_through({R}, M), covers(M, {A}, _)")
    session = Session(load_scenario(default_scenario()), speaker=1)
    session.handle("UATM 1, the corridor from vp1 to vp2 is congested.")  # concerns no agent
    found = []
    for q in questions(session):
        reply = session.handle(q).to_json()
        if reply["ok"] and reply["kind"] == "explanation":
            found += claims(reply["steps"])
    assert any(template == wrong for _, template, _ in found)
    assert any(
        template == wrong for _, template in false_claims(session.state_model().atoms, found)
    )


#: Positive templates that say more than their atom ("..., which covers it"):
#: what their words claim, each part an ASP body that must hold.
CLAIMS: dict[str, tuple[str, ...]] = {
    "order {R} goes through UATM {M}, which covers the speaker's vertiport": (
        "speaks_through({R}, {M})",
        "order_by({R}, S), cover({M}, S)",
    ),
    "at step {T}, order {R} reaches agent {A} directly from the speaker's UATM, which covers it": (
        "direct_at({R}, {A}, {T})",
        "speaks_through({R}, M), covers(M, {A}, {T})",
    ),
    "at step {T}, order {R} reaches agent {A} through UATM {M}, which covers it": (
        "relay_at({R}, {A}, {T}, {M})",
        "covers({M}, {A}, {T})",
    ),
    "order {R} concerns agent {A}, but no UATM that the speaker's UATM can reach covers it": (
        "concerned({R}, {A})",
        "order_at({R}, T), speaks_through({R}, M0),"
        " #count { M: hops(M0, M, _), covers(M, {A}, T) } = 0",
    ),
    "at step {T}, agent {A} has reached vp{G} and waits to land": (
        "arrived({A}, {T}, {G})",
        "pos({A}, {T}, _, {G}, _)",
    ),
}


@pytest.mark.xdist_group("asked_sessions")
def test_every_compound_positive_sentence_is_true() -> None:
    """A positive template that says more than its atom ("which covers it",
    "but no UATM ... covers it") is checked part by part on every step said
    with it; every such template has its parts here."""
    compound = re.compile(r", which |, but | and ")
    for doc in PROGRAM.docs.values():
        if doc.text and compound.search(doc.text) and doc.name not in ("uatm_link", "ready"):
            assert doc.text in CLAIMS, ("a compound template with no parts", doc.name, doc.text)
    checked = 0
    for atoms, replies in explained():
        bodies: list[tuple[str, str]] = []
        for reply in replies:
            for s in reply["steps"]:
                atom = step_atom(s["atom"])
                said = PROGRAM.doc(atom.name, len(atom.arguments))
                if not s["holds"] or said is None or said.text not in CLAIMS:
                    continue
                if not _pattern(said.text).fullmatch(s["text"]):
                    continue  # worded by the session (a hook), not the template
                values = {p: _value(a) for p, a in zip(said.params, atom.arguments)}
                bodies += [(s["text"], _filled(b, values)) for b in CLAIMS[said.text]]
        checked += len(bodies)
        true = holding(atoms, {b for _, b in bodies})
        assert not [(text, b) for text, b in bodies if b not in true][:5]
    print(f"compound positive claims checked: {checked}")
    assert checked >= 100
