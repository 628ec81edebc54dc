"""The conversation around the sentences: ``Help`` and follow-up questions.

``help_lines()`` lists the sentence forms with one example each.  They are read
from the grammar itself (the ``//? description | example`` comment above each
rule of ``grammar/manager.lark``, see ``assistant.language.parse.forms``), and a test
parses every example into its rule, so the help cannot drift from what parses.

``forms_table()`` is the same list as a Markdown table, for README.md
(``readme_with_forms``; ``make readme`` writes it, a test compares it).

``follow_up(previous, follow)`` turns ``And agent 4?`` / ``What about UATM 2?``
/ ``And vp5?`` into the last question with its subject replaced: the agent of a
question about an agent, the UATM of a coverage question, the vertiport of
``heading to``, of ``at``, of ``Which UATM covers vp3?`` or of ``When will agent
3 reach vp5?``.  The question comes back as the sentence it stands for
(``Where is agent 4?``), parsed, so its spans are those of that sentence.
"""

from __future__ import annotations

from dataclasses import fields, replace

from lark import Token

from assistant.core.errors import InputError
from assistant.language.clauses import (
    AskAgents,
    AskCovered,
    AskCovering,
    AskCoveringPlace,
    AskReach,
    AskRoute,
    AskWhen,
    AskWhere,
    Clause,
    FollowUp,
    Utterance,
    WhyCovered,
    WhyDelivered,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from assistant.language.parse import forms, lex, normalized, parse

__all__ = ["follow_up", "forms_table", "help_lines", "readme_with_forms"]

#: The questions a follow-up can ask again.
QUESTIONS = (
    AskCovered,
    AskCovering,
    AskWhere,
    AskRoute,
    WhyRerouted,
    WhyCovered,
    WhyRelayed,
    WhyReached,
    WhyDelivered,
    AskReach,
    AskWhen,
    AskCoveringPlace,
    AskAgents,
)

# The field of a question that each kind of subject replaces, and the words before it.
_FIELD = {"agent": "agent", "uatm": "uatm", "vp": "heading_to"}
_LEADS: dict[str, tuple[tuple[str, ...], ...]] = {
    "agent": (("AGENT",),),
    "uatm": (("UATM",),),
    "vp": (("HEADING", "TO", "VP"), ("HEADING", "TO", "VERTIPORT"), ("VP",), ("VERTIPORT",)),
}
_NAMED = {"agent": "agent {}", "uatm": "UATM {}", "vp": "vp{}"}


def help_lines(topic: str | None = None) -> list[str]:
    """The sentence forms (of one topic: ``Help why``), one line each: ``what it
    is for: an example``."""
    return [
        f"{form.description}: {form.example}"
        for form in forms()
        if topic is None or form.topic == topic
    ]


#: The lines around the forms table in README.md, which ``readme_with_forms`` fills.
README_BEGIN = "<!-- forms: made from grammar/manager.lark by `make readme`; do not edit -->"
README_END = "<!-- end of forms -->"


def forms_table() -> list[str]:
    """The sentence forms as a Markdown table, by topic (``Help <topic>``), made from
    the grammar's ``//?`` comments like ``help_lines``."""
    lines = ["| topic | form | example |", "|---|---|---|"]
    shown = ""
    for form in forms():
        topic = f"`Help {form.topic}`" if form.topic and form.topic != shown else ""
        shown = form.topic
        lines.append(f"| {topic} | {form.description} | `{form.example}` |")
    return lines


def readme_with_forms(readme: str) -> str:
    """``readme`` with the lines between ``README_BEGIN`` and ``README_END`` made
    again (``forms_table``); ``ValueError`` when the markers are missing."""
    start, end = readme.find(README_BEGIN), readme.find(README_END)
    if start < 0 or end < start:
        raise ValueError("README.md has no forms table markers")
    table = "\n".join(forms_table())
    return f"{readme[: start + len(README_BEGIN)]}\n{table}\n{readme[end:]}"


def _subject(follow: FollowUp) -> tuple[str, int]:
    if follow.agent is not None:
        return "agent", follow.agent
    if follow.uatm is not None:
        return "uatm", follow.uatm
    if follow.vp is not None:
        return "vp", follow.vp
    raise InputError("a follow-up names an agent, a UATM or a vertiport", suggestion="And agent 4?")


def _field_of(clause: Clause, kind: str) -> str | None:
    """The field of ``clause`` that names its subject of ``kind``, or None: an
    agent's or a UATM's number; a vertiport's as ``heading_to``, as ``vp`` (which
    UATM covers it, when an agent reaches it) or as the place of ``AskAgents``
    (heading to it, at it)."""
    if kind == "vp":
        for name in ("heading_to", "vp"):
            if getattr(clause, name, None) is not None:
                return name
        if isinstance(clause, AskAgents) and clause.state in ("heading", "at"):
            return "vps"
        return None
    name = _FIELD[kind]
    return name if getattr(clause, name, None) is not None else None


def _instead(kind: str, number: int, clause: Clause | None) -> str:
    """A whole question about the new subject, when the last one cannot be reused
    (it names nothing the manager did not: no UATM is put in)."""
    if kind == "agent":
        return f"Where is agent {number}?"
    if kind == "uatm":
        return f"Which agents are covered by UATM {number}?"
    if isinstance(clause, AskCovered | WhyCovered):
        return f"Which agents heading to vp{number} are covered by UATM {clause.uatm}?"
    return f"Which agents are heading to vp{number}?"


def _rewritten(previous: Utterance, clause: Clause, kind: str, number: int) -> str | None:
    """The previous sentence with the number of its subject replaced, or None."""
    try:
        tokens: list[Token] = list(lex(normalized(previous.text)))
    except Exception:  # the text parsed before; never let a lexer surprise escape
        return None
    types = tuple(t.type for t in tokens)
    for i, token in enumerate(tokens):
        if (token.start_pos or 0) < clause.span.start:
            continue
        for lead in _LEADS[kind]:
            after = i + len(lead)
            if types[i:after] == lead and types[after : after + 1] == ("INT",):
                found = tokens[after]
                start, end = found.start_pos or 0, found.end_pos or 0
                return previous.text[:start] + str(number) + previous.text[end:]
    return None


def _meaning(clause: Clause) -> tuple[object, ...]:
    return tuple(getattr(clause, f.name) for f in fields(clause) if f.name != "span")


def follow_up(previous: Utterance | None, follow: FollowUp) -> Utterance:
    """The last question again, about the subject ``follow`` names.

    ``previous`` is the last question as it was understood (for a follow-up of a
    follow-up, the question the first one stood for).  ``InputError`` when there
    is no question, or when the question has no such subject.
    """
    kind, number = _subject(follow)
    named = _NAMED[kind].format(number)
    if previous is None or previous.addressee is not None or len(previous.clauses) != 1:
        raise InputError(
            f'there is no question to ask again about {named}: "And ...?" follows a question',
            suggestion=_instead(kind, number, None),
        )
    clause = previous.clauses[0]
    if not isinstance(clause, QUESTIONS):
        raise InputError(
            f"the last sentence was no question to ask again about {named}",
            suggestion=_instead(kind, number, clause),
        )
    name = _field_of(clause, kind)
    if name is None:
        about = {"agent": "an agent", "uatm": "a UATM", "vp": "a vertiport"}[kind]
        raise InputError(
            f'the last question, "{previous.text.strip()}", is not about {about}',
            suggestion=_instead(kind, number, clause),
        )
    value: object = (number,) if name == "vps" else number
    wanted: Clause = replace(clause, **{name: value})  # type: ignore[arg-type]
    text = _rewritten(previous, clause, kind, number)
    if text is not None:
        try:
            again = parse(text)
        except InputError:
            again = None
        if (
            again is not None
            and len(again.clauses) == 1
            and type(again.clauses[0]) is type(wanted)
            and _meaning(again.clauses[0]) == _meaning(wanted)
        ):
            return again
    return Utterance(previous.text, None, (wanted,))
