"""The parse stage: the manager's sentence in, an ``Utterance`` out.

``parse(text)`` reads one sentence of the controlled English in
``grammar/manager.lark`` with lark's LALR parser and builds the frozen
dataclasses of ``assistant.language.clauses``.  Anything it does not understand raises
an ``InputError`` (never another exception) that says where (the 1-based
column of the first word not understood), what could have come there, spelled
as a manager types it (``"agent"``, ``"UATM"``, ``"vp<number>"``, ``"a
number"``, ``"?"``), and a whole sentence that would have been understood: the
closest one found by a search over the parser's states (a word replaced by a
close keyword, a missing word put in, a stray word left out) that keeps the
meaning, or ``Help <topic>`` when none does.  A suggestion keeps the meaning
when it has the ``features`` of the sentence said (``keeps_meaning``): as many
negations (``not``, ``n't``, ``un-``), the same names (agents, vertiports,
UATMs, steps, waypoints; a number may only fill a name left without one), the
same mood (question, order, time command, conversation), asked as a question
or not alike, and no act the sentence did not name (``hold``, ``run``, ...).
``help_for(text)`` is the ``Help`` of the topic ``text`` seems to be about.
``parse(text, names=Names(...))`` fills the numbers of such a sentence with
names the scenario has.

The grammar is lenient: a lexicon of the ways managers say a thing (plain
English, ATC phraseology, corridors named every way, spoken numbers, the
callsign last), all alternatives of its rules, each building the dataclasses
of the README's form.  Those lenient words (``lenient_terminals()``) are
understood but never written: a suggestion, the words expected at an error
and completion keep to the canonical forms.  Keyword typos are measured with
rapidfuzz (Levenshtein, and Damerau-Levenshtein for a swap of two letters).
``Utterance.correction``: said after ``correction,`` (it replaces the order
read back).

An ``Utterance`` is ``asked`` when it ends in ``?`` or opens with ``what if``,
``can`` or ``will``: the session then does nothing it says
(``statement_of(text)`` is the statement that would).  ``wasn't`` and the like
are read as ``was`` and NOT (the terminal CONTRACTION, split after lexing).

The stage's modules, each importing only those before it: ``grammar`` (the
grammar, its parser, its states), ``build`` (the dataclasses), ``understand``
(a sentence understood, or its failure), ``meaning`` (``features``,
``keeps_meaning``, ``help_for``), ``repair`` (the suggestion); ``parse`` and the
names below are the stage's own.

``forms()`` reads the sentence forms from the grammar: each ``//? description |
example`` comment above a rule (``EXAMPLES`` holds their examples, in order),
under the topic of the ``//# topic`` line above it (``topics()``).
``parser()`` is the one LALR parser, built once; ``words_for()`` spells its
terminals as words.  ``initial_state()``, ``advance()`` and ``accepted()`` run
its parse table on states alone (no tree), cached, for completion and repairs.

Every clause carries the ``Span`` of its own words: offsets into the original
text.  Before lexing, a few look-alike characters are replaced one for one
(no-break and other Unicode spaces by a space, typographic apostrophes by
``'``), so offsets are those of the original text.  The column of an error is
the character offset plus one, counting a line break as one character.
"""

from __future__ import annotations

from assistant.core.errors import InputError
from assistant.language.clauses import (
    Utterance,
)
from assistant.language.grammar import (
    EXAMPLES,
    MAX_ID,
    MAX_LENGTH,
    NUMBER_KIND,
    Form,
    Names,
    State,
    accepted,
    advance,
    build_parser,
    default_number,
    forms,
    initial_state,
    kept_parser,
    lenient_terminals,
    lex,
    normalized,
    parser,
    read_forms,
    spelling,
    topics,
    words_for,
)
from assistant.language.meaning import (
    CONVERSATION,
    ORDER,
    QUESTION,
    TIME,
    Features,
    features,
    help_for,
    keeps_meaning,
)
from assistant.language.repair import _suggest
from assistant.language.understand import _Failure, _understand, statement_of

__all__ = [
    "CONVERSATION",
    "EXAMPLES",
    "MAX_ID",
    "ORDER",
    "QUESTION",
    "TIME",
    "Features",
    "MAX_LENGTH",
    "NUMBER_KIND",
    "Form",
    "Names",
    "State",
    "accepted",
    "advance",
    "build_parser",
    "default_number",
    "features",
    "forms",
    "help_for",
    "initial_state",
    "kept_parser",
    "keeps_meaning",
    "lenient_terminals",
    "lex",
    "normalized",
    "parse",
    "parser",
    "read_forms",
    "spelling",
    "statement_of",
    "topics",
    "words_for",
]


def parse(text: str, names: Names | None = None) -> Utterance:
    """The meaning of one sentence; ``InputError`` if it is not understood.

    ``names`` (the scenario's) only shape the suggested sentence of an error.
    """
    try:
        return _understand(text)
    except _Failure as failure:
        raise InputError(
            failure.message, failure.column, failure.expected, _suggest(text, failure, names)
        ) from None
