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

import heapq
import re
from collections import Counter
from collections.abc import Callable, Collection, Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, VisitError
from lark.lark import PostLex
from lark.lexer import LexerThread, PatternStr
from lark.parsers.lalr_analysis import Shift
from lark.tree import Meta
from rapidfuzz.distance import DamerauLevenshtein, Levenshtein

from assistant.core import cache as core_cache
from assistant.core.errors import InputError
from assistant.core.resources import grammar_path
from assistant.language.clauses import (
    Acknowledge,
    Addressee,
    AgentRef,
    AskAgents,
    AskClosed,
    AskCorridor,
    AskCovered,
    AskCovering,
    AskCoveringPlace,
    AskOrders,
    AskReach,
    AskRoute,
    AskStep,
    AskWhen,
    AskWhere,
    ChangeRoute,
    Clause,
    ClearedLanding,
    ClearedTakeoff,
    Confirm,
    DetourRoute,
    DetourVia,
    DirectTo,
    DoIt,
    Expect,
    FollowUp,
    Help,
    Hold,
    Identify,
    NextStep,
    ReportClear,
    ReportCongested,
    Resume,
    RunTo,
    RunUntilLands,
    SayAgain,
    ShowMessages,
    Span,
    UatmRef,
    Undo,
    Utterance,
    WhatIfCongested,
    WhatIfRerouted,
    WhyCovered,
    WhyDelivered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)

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
    "keeps_meaning",
    "lenient_terminals",
    "lex",
    "normalized",
    "parse",
    "parser",
    "postlex",
    "read_forms",
    "spelling",
    "statement_of",
    "topics",
    "words_for",
]

# --- The sentence forms, from the grammar's comments ------------------------------

_FORM_RE = re.compile(r"^//\?\s*(?P<description>[^|]+?)\s*\|\s*(?P<example>.+?)\s*$")
_TOPIC_RE = re.compile(r"^//#\s*(?P<topic>[a-z]+)\s*$")
_RULE_RE = re.compile(r"^\??(?P<rule>[a-z_][a-z0-9_]*)\s*(\.\d+)?\s*:")


@dataclass(frozen=True)
class Form:
    """One sentence form: the grammar rule it is an example of, what it is for, an
    example, and the topic of ``Help <topic>`` it is listed under."""

    rule: str
    description: str
    example: str
    topic: str = ""


def read_forms(grammar: str) -> tuple[Form, ...]:
    """The ``//? description | example`` comments of a grammar, each with the rule below it.

    A form comment must be followed (after more form comments or plain
    comments) by a rule definition; otherwise ``ValueError``.  A line
    ``//# topic`` gives the topic of the forms after it.
    """
    found: list[Form] = []
    waiting: list[tuple[str, str, int]] = []
    topic = ""
    for number, line in enumerate(grammar.splitlines(), 1):
        stripped = line.strip()
        named = _TOPIC_RE.match(stripped)
        if named is not None:
            topic = named["topic"]
            continue
        form = _FORM_RE.match(stripped)
        if form is not None:
            waiting.append((form["description"], form["example"], number))
            continue
        if stripped.startswith("//?"):
            raise ValueError(f"line {number}: a form is '//? description | example'")
        if not stripped or stripped.startswith("//"):
            continue
        rule = _RULE_RE.match(stripped)
        if waiting and rule is None:
            raise ValueError(f"line {waiting[0][2]}: a form comment must stand above a rule")
        if rule is not None:
            found += [Form(rule["rule"], d, e, topic) for d, e, _ in waiting]
        waiting = []
    if waiting:
        raise ValueError(f"line {waiting[0][2]}: a form comment must stand above a rule")
    return tuple(found)


@cache
def forms() -> tuple[Form, ...]:
    """The sentence forms of ``grammar/manager.lark``, in the order of the file."""
    return read_forms(grammar_path().read_text(encoding="utf-8"))


#: One sentence per sentence form, in the order a ``Help`` command shows them.
EXAMPLES: tuple[str, ...] = tuple(form.example for form in forms())


def topics() -> tuple[str, ...]:
    """The topics of ``Help <topic>``, in the order of the grammar."""
    return tuple(dict.fromkeys(form.topic for form in forms() if form.topic))


#: The largest id: clingo's integers are 32-bit.
MAX_ID = 2**31 - 1
#: Longer input is refused before lexing: a sentence is typed by a person.
MAX_LENGTH = 10_000

# Characters replaced one for one before lexing (the text keeps its length).
_LOOKALIKES = str.maketrans(
    {
        **{c: " " for c in "\u00a0\u1680\u2000\u2001\u2002\u2003\u2004\u2005\u2006"},
        **{c: " " for c in "\u2007\u2008\u2009\u200a\u202f\u205f\u3000"},
        **{c: "'" for c in "\u2018\u2019\u02bc\u2032"},
    }
)

# Words a manager may use for ours: (the word to say, why), by the terminal it stands for.
_SYNONYMS: dict[str, tuple[str, str]] = {
    "cleared": ("CLEAR", '"cleared" is only for take-off and landing'),
    "affirmative": ("AFFIRM", "the readback is confirmed with a word of ICAO phraseology"),
    "ok": ("CORRECT", "the readback is confirmed with a word of ICAO phraseology"),
    "okay": ("CORRECT", "the readback is confirmed with a word of ICAO phraseology"),
}
_NUMBER_WORDS = {
    w: n
    for n, w in enumerate(
        [
            "zero",
            "one",
            "two",
            "three",
            "four",
            "five",
            "six",
            "seven",
            "eight",
            "nine",
            "ten",
            "eleven",
            "twelve",
        ]
    )
} | {"niner": 9}

# Terminals spelled as words; string keywords are spelled by their own text.
_SPELLING = {
    "INT": "a number",
    "VP": "vp<number>",
    "VERTIPORT": "vp<number>",
    "PORT": "vp<number>",
    "_PLEASE": "please",
    "_AND": "and",
    "_CALLSIGN": ",",
    "_FOR_VP": "for",
    "SPOKEN": "a number",
    "$END": "the end of the sentence",
}
# Terminals written into a repaired sentence, when their pattern is no plain string.
_WRITTEN = {"_PLEASE": "please", "_AND": "and"}
_END_MARKS = (".", "?", "!", "the end of the sentence")
_END_RE = re.compile(r"[.?!\s]*$")  # the marks that end a sentence
_PUNCTUATION = {",", ";", ".", "?", "!", "'s"}
_SHOWN = 30  # characters of a word quoted in a message
_REPAIRABLE = 1_000  # longer sentences get no repaired suggestion
_REPAIRABLE_TOKENS = 80


@dataclass(frozen=True)
class Names:
    """The names a scenario has: its suggestions use only these numbers."""

    agents: frozenset[int] = field(default_factory=frozenset)
    vertiports: frozenset[int] = field(default_factory=frozenset)
    uatms: frozenset[int] = field(default_factory=frozenset)
    steps: frozenset[int] = field(default_factory=frozenset)

    @classmethod
    def of(
        cls,
        agents: Collection[int] = (),
        vertiports: Collection[int] = (),
        uatms: Collection[int] = (),
        steps: Collection[int] = (),
    ) -> Names:
        """Names from any collections of ints."""
        return cls(frozenset(agents), frozenset(vertiports), frozenset(uatms), frozenset(steps))

    def of_kind(self, kind: str) -> frozenset[int]:
        """The ids of one kind: ``agent``, ``uatm``, ``vp``, ``step`` (others: none)."""
        return {
            "agent": self.agents,
            "uatm": self.uatms,
            "vp": self.vertiports,
            "step": self.steps,
        }.get(kind, frozenset())


# The kind of a number, by the terminal just before it.
NUMBER_KIND = {
    "AGENT": "agent",
    "UATM": "uatm",
    "VP": "vp",
    "VERTIPORT": "vp",
    "PORT": "vp",
    "DRONE": "agent",
    "AIRCRAFT": "agent",
    "VEHICLE": "agent",
    "UAV": "agent",
    "STEP": "step",
    "WAYPOINT": "waypoint",
}
_DEFAULT_NUMBER = {"agent": 3, "uatm": 1, "vp": 3, "step": 2, "waypoint": 9}


def default_number(kind: str, names: Names | None = None) -> int:
    """A number for a sentence the manager did not finish: one the scenario has."""
    default = _DEFAULT_NUMBER.get(kind, 1)
    pool = names.of_kind(kind) if names is not None else frozenset()
    if pool and default not in pool:
        return min(pool)
    return default


def normalized(text: str) -> str:
    """``text`` with look-alike characters replaced one for one, as the lexer reads it."""
    return text.translate(_LOOKALIKES)


@cache
def _keywords() -> dict[str, str]:
    """Each keyword of the grammar, in lower case, and its terminal."""
    return {
        t.pattern.value.lower(): t.name
        for t in parser().terminals
        if isinstance(t.pattern, PatternStr) and t.pattern.value.isalpha()
    }


class _KeepWords(PostLex):
    """Keeps WORD and CONTRACTION in the lexer although no rule uses them, and
    splits a contraction into its word and NOT (see the grammar): ``wasn't`` is
    ``was`` (the keyword WAS, or a WORD) and ``n't`` (NOT)."""

    always_accept = ("WORD", "CONTRACTION")

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        for token in stream:
            if token.type != "CONTRACTION":
                yield token
                continue
            text = str(token)
            start = token.start_pos or 0
            size = 3 if text.lower().endswith("'t") else 2  # "wasn't", "wasnt"
            cut = start + len(text) - size
            kind = _keywords().get(text[:-size].lower(), "WORD")
            line, column = token.line, token.column
            yield Token(kind, text[:-size], start, line, column, line, column, cut)
            yield Token("NOT", text[-size:], cut, line, column, line, column, cut + size)


def postlex() -> PostLex:
    """What the parser does after lexing (``_KeepWords``), for another parser of
    the same grammar (the tests' Earley parser)."""
    return _KeepWords()


def build_parser(*, debug: bool = False) -> Lark:
    """A new LALR parser for ``grammar/manager.lark`` (``debug`` logs conflicts)."""
    return Lark(
        grammar_path().read_text(encoding="utf-8"),
        parser="lalr",
        lexer="basic",
        propagate_positions=True,
        maybe_placeholders=True,
        postlex=_KeepWords(),
        g_regex_flags=re.ASCII,
        debug=debug,
    )


@cache
def parser() -> Lark:
    """The parser, built once per process (``kept_parser``)."""
    return kept_parser()


def kept_parser() -> Lark:
    """A parser whose tables, what lark works out of the grammar, are kept on
    disk (``core.cache``: ``Lark.save``, read back by ``Lark.load``)."""
    return core_cache.kept(
        "parser", build_parser, load=Lark.load, dump=lambda p, f: p.save(f), suffix="lark"
    )


def lex(text: str) -> Iterator[Token]:
    """The tokens of ``text``, by the parser's own lexer (``Lark.lex`` would build a
    new lexer at each call); raises lark's ``UnexpectedCharacters``."""
    thread = LexerThread.from_text(parser().parser.lexer, text)
    tokens: Iterator[Token] = thread.lex(None)  # type: ignore[no-untyped-call]
    return tokens


@cache
def _terminal_text() -> dict[str, str]:
    """Each terminal as it is written in a sentence (keywords, punctuation)."""
    written = dict(_WRITTEN)
    for terminal in parser().terminals:
        if isinstance(terminal.pattern, PatternStr):
            written[terminal.name] = terminal.pattern.value
    written["VP"] = "vp"
    return written


def spelling(terminal: str) -> str | None:
    """How a terminal is written in a sentence (``"agent"``, ``","``, ``"vp"``),
    or None for a number, a free word or the end."""
    return _terminal_text().get(terminal)


def words_for(terminals: Iterable[str]) -> tuple[str, ...]:
    """The terminals spelled as a manager types them, without repeats, in order.

    Keywords first (alphabetically), then ``vp<number>`` and ``a number``, then
    punctuation, ``please`` and ``and``, and last the end of the sentence.
    """
    by_name = {t.name: t for t in parser().terminals}
    words: set[str] = set()
    for name in terminals:
        if name in _SPELLING:
            words.add(_SPELLING[name])
        elif name in by_name and isinstance(by_name[name].pattern, PatternStr):
            words.add(by_name[name].pattern.value)

    def rank(word: str) -> tuple[int, int, str]:
        if word in _END_MARKS:
            return (4, _END_MARKS.index(word), word)
        if word in ("please", "and"):
            return (3, 0, word)
        if word in ("vp<number>", "a number"):
            return (1, 0, word)
        if not word[0].isalpha():
            return (2, 0, word)
        return (0, 0, word.lower())

    return tuple(sorted(words, key=rank))


# --- The parse table, run on states alone ---------------------------------------------

#: A parser state: the LALR state stack.
State = tuple[int, ...]


@cache
def _table() -> tuple[dict[int, dict[str, tuple[Any, Any]]], int, int]:
    conf = parser().parse_interactive("").parser_state.parse_conf
    return conf.states, conf.start_state, conf.end_state


def initial_state() -> State:
    """The state before the first word."""
    return (_table()[1],)


@lru_cache(maxsize=65_536)
def advance(state: State, terminal: str) -> State | None:
    """The state after one more terminal (``$END`` for the end), or None if the
    parser would not take it there."""
    states, _, end = _table()
    stack = list(state)
    while True:
        action = states[stack[-1]].get(terminal)
        if action is None:
            return None
        kind, arg = action
        if kind is Shift:
            if terminal == "$END":
                return None
            stack.append(arg)
            return tuple(stack)
        size = len(arg.expansion)
        if size:
            del stack[-size:]
        stack.append(states[stack[-1]][arg.origin.name][1])
        if terminal == "$END" and stack[-1] == end:
            return tuple(stack)


@lru_cache(maxsize=16_384)
def accepted(state: State) -> frozenset[str]:
    """The terminals that can come next (``$END`` when the sentence may end here);
    what lark's ``InteractiveParser.accepts()`` says, without copying parsers."""
    states = _table()[0]
    return frozenset(t for t in states[state[-1]] if t.isupper() and advance(state, t) is not None)


# --- Building the dataclasses ------------------------------------------------------


class _BadNumber(Exception):
    """A number that is no id; raised inside the transformer."""

    def __init__(self, token: Token, message: str, kind: str) -> None:
        super().__init__(message)
        self.token = token
        self.message = message
        self.kind = kind


def _span(meta: Meta) -> Span:
    return Span(meta.start_pos, meta.end_pos)


def _number(token: Token, kind: str, least: int = 1) -> int:
    """The number a token spells; checks its size before converting it."""
    digits = str(token).lstrip("0")
    if len(digits) > len(str(MAX_ID)) or (digits and int(digits) > MAX_ID):
        shown = str(token) if len(token) <= 20 else f"{token[:12]}... ({len(token)} digits)"
        what = "ids go" if least else "numbers go"
        raise _BadNumber(token, f"the number {shown} is too large: {what} up to {MAX_ID}", kind)
    if not digits and least:
        raise _BadNumber(token, f"{token} is not an id: ids start at 1", kind)
    return int(digits or "0")


@dataclass(frozen=True)
class _Between:
    """``between vp2 and vp3``: a corridor named without its direction."""

    one: int
    other: int


#: The state or place of ``AskAgents``: its name, its vertiports, and whether its
#: corridor was named ``between`` two vertiports.
_Place = tuple[str, tuple[int, ...], bool]


def _corridor_of(parts: tuple[Any, ...]) -> tuple[tuple[int, int, bool], tuple[Any, ...]]:
    """The corridor that opens ``parts`` (two vertiports, or a ``_Between``):
    from, to, and whether it was named either way; then the parts after it."""
    if isinstance(parts[0], _Between):
        return (parts[0].one, parts[0].other, True), parts[1:]
    return (parts[0], parts[1], False), parts[2:]


def _negated(children: tuple[Any, ...]) -> tuple[tuple[int, ...], bool]:
    """The ids among a rule's children, in order, and whether a NOT is among them
    (before or after its subject: ``_agent_not`` in the grammar)."""
    ids = tuple(c for c in children if isinstance(c, int))
    return ids, any(isinstance(c, Token) and c.type == "NOT" for c in children)


@dataclass(frozen=True)
class _Asked:
    """A sentence said as a question (the rule ``asked``), while it is built."""

    sentence: Any


@dataclass(frozen=True)
class _Corrected:
    """An order said after ``correction,`` (the rule ``correction``), while it is built."""

    sentence: Any


def _spoken_value(words: Iterable[str]) -> str:
    """The digits a spoken number says: ``one zero`` 10, ``niner`` 9, ``twelve`` 12
    (a word for more than nine stands alone or ends the number)."""
    return "".join(str(_NUMBER_WORDS[w.lower()]) for w in words)


@v_args(inline=True, meta=True)
class _Build(Transformer[Token, Utterance]):
    """Parse tree to ``Utterance``: one method per rule of the grammar."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text

    def start(self, meta: Meta, sentence: Any) -> Utterance:
        corrected = isinstance(sentence, _Corrected)
        if corrected:
            sentence = sentence.sentence
        asked = isinstance(sentence, _Asked)
        if asked:
            sentence = sentence.sentence
        if isinstance(sentence, tuple):
            addressee, clauses = sentence
            return Utterance(self.text, addressee, clauses, asked, corrected)
        return Utterance(self.text, None, (sentence,), asked, corrected)

    def asked(self, meta: Meta, sentence: Any) -> _Asked:
        return _Asked(sentence)

    def correction(self, meta: Meta, sentence: Any) -> _Corrected:
        return _Corrected(sentence)

    def spoken(self, meta: Meta, *words: Token) -> Token:
        first, last = words[0], words[-1]
        return Token("INT", _spoken_value(words), first.start_pos, end_pos=last.end_pos)

    # names and numbers
    def agent(self, meta: Meta, number: Token) -> int:
        return _number(number, "agent")

    def uatm(self, meta: Meta, number: Token) -> int:
        return _number(number, "uatm")

    def vp(self, meta: Meta, number: Token) -> int:
        return _number(number, "vp")

    def heading(self, meta: Meta, vp: int) -> int:
        return vp

    def detail(self, meta: Meta) -> bool:
        return True

    def route(self, meta: Meta, *vps: int) -> tuple[int, ...]:
        return vps

    # statements and questions
    def identify(self, meta: Meta, vp: int) -> Identify:
        return Identify(vp, _span(meta))

    def ask_covered(
        self, meta: Meta, heading_to: int | None, negation: Token | None, uatm: int
    ) -> AskCovered:
        return AskCovered(uatm, negation is not None, heading_to, _span(meta))

    def ask_covers(self, meta: Meta, heading_to: int | None, *rest: Any) -> AskCovered:
        (uatm,), negated = _negated(rest)
        return AskCovered(uatm, negated, heading_to, _span(meta))

    def ask_covering(self, meta: Meta, agent: int) -> AskCovering:
        return AskCovering(agent, _span(meta))

    def between(self, meta: Meta, one: int, other: int) -> _Between:
        return _Between(one, other)

    def ask_corridor(self, meta: Meta, *parts: Any) -> AskCorridor:
        (frm, to, either), (closed,) = _corridor_of(parts)
        return AskCorridor(frm, to, closed, _span(meta), either)

    def closed_word(self, meta: Meta) -> bool:
        return True

    def open_word(self, meta: Meta) -> bool:
        return False

    def ask_where(self, meta: Meta, agent: int) -> AskWhere:
        return AskWhere(agent, _span(meta))

    def ask_route(self, meta: Meta, agent: int) -> AskRoute:
        return AskRoute(agent, _span(meta))

    # shift questions
    def ask_agents(self, meta: Meta, *parts: Any) -> AskAgents:
        count = any(p is True for p in parts)
        state, vps, either = next(p for p in parts if isinstance(p, tuple))
        return AskAgents(state, vps, count, _span(meta), either)

    def how_many(self, meta: Meta) -> bool:
        return True

    def holding(self, meta: Meta) -> _Place:
        return "holding", (), False

    def waiting_takeoff(self, meta: Meta) -> _Place:
        return "waiting_takeoff", (), False

    def waiting_landing(self, meta: Meta) -> _Place:
        return "waiting_landing", (), False

    def in_corridor(self, meta: Meta, *parts: Any) -> _Place:
        (frm, to, either), _ = _corridor_of(parts)
        return "in_corridor", (frm, to), either

    def heading_to(self, meta: Meta, vp: int) -> _Place:
        return "heading", (vp,), False

    def at_vp(self, meta: Meta, vp: int) -> _Place:
        return "at", (vp,), False

    def ask_covering_place(self, meta: Meta, *parts: Any) -> AskCoveringPlace:
        if len(parts) == 1:
            return AskCoveringPlace(parts[0], None, None, _span(meta))
        waypoint, frm, to = parts
        at = _number(waypoint, "waypoint", least=0)
        return AskCoveringPlace(None, at, (frm, to), _span(meta))

    def ask_reach(self, meta: Meta, agent: int) -> AskReach:
        return AskReach(agent, _span(meta))

    def ask_step(self, meta: Meta) -> AskStep:
        return AskStep(_span(meta))

    def ask_when(self, meta: Meta, agent: int, vp: int | None = None) -> AskWhen:
        return AskWhen(agent, vp, _span(meta))

    def what_if(self, meta: Meta, clause: Clause) -> Clause:
        return clause

    def what_if_congested(self, meta: Meta, *parts: Any) -> WhatIfCongested:
        (frm, to, either), _ = _corridor_of(parts)
        return WhatIfCongested(frm, to, _span(meta), either)

    def what_if_rerouted(self, meta: Meta, agent: int, via: int) -> WhatIfRerouted:
        return WhatIfRerouted(agent, via, _span(meta))

    def do_it(self, meta: Meta) -> DoIt:
        return DoIt(_span(meta))

    def ask_orders(self, meta: Meta) -> AskOrders:
        return AskOrders(_span(meta))

    def ask_closed(self, meta: Meta, closed: bool) -> AskClosed:
        return AskClosed(_span(meta))

    # why questions
    def why_rerouted(self, meta: Meta, *rest: Any) -> WhyRerouted:
        (agent,), negated = _negated(rest[:-1])
        return WhyRerouted(agent, negated, bool(rest[-1]), _span(meta))

    def why_covered(self, meta: Meta, *rest: Any) -> WhyCovered:
        (agent, uatm), negated = _negated(rest[:-1])
        return WhyCovered(agent, uatm, negated, bool(rest[-1]), _span(meta))

    def why_covers(self, meta: Meta, *rest: Any) -> WhyCovered:
        (uatm, agent), negated = _negated(rest[:-1])
        return WhyCovered(agent, uatm, negated, bool(rest[-1]), _span(meta))

    def why_relayed(self, meta: Meta, uatm: int, agent: int, detail: bool | None) -> WhyRelayed:
        return WhyRelayed(uatm, agent, bool(detail), _span(meta))

    def why_reached(self, meta: Meta, *rest: Any) -> WhyReached:
        (uatm, agent), negated = _negated(rest[:-1])
        return WhyReached(uatm, agent, negated, bool(rest[-1]), _span(meta))

    def why_delivered(
        self, meta: Meta, agent: int, step: Token | None, detail: bool | None
    ) -> WhyDelivered:
        return WhyDelivered(
            agent,
            _number(step, "step", least=0) if step is not None else None,
            bool(detail),
            _span(meta),
        )

    def why_last(self, meta: Meta, detail: bool | None) -> WhyLast:
        return WhyLast(bool(detail), _span(meta))

    # reports and orders
    # the callsign first or last: the one id among the clauses
    def to_uatm(self, meta: Meta, *children: Any) -> tuple[Addressee, tuple[Clause, ...]]:
        (uatm,) = (c for c in children if isinstance(c, int))
        return UatmRef(uatm), tuple(c for c in children if not isinstance(c, int))

    def to_agent(self, meta: Meta, *children: Any) -> tuple[Addressee, tuple[Clause, ...]]:
        (agent,) = (c for c in children if isinstance(c, int))
        return AgentRef(agent), tuple(c for c in children if not isinstance(c, int))

    def report_congested(self, meta: Meta, *parts: Any) -> ReportCongested:
        (frm, to, either), _ = _corridor_of(parts)
        return ReportCongested(frm, to, _span(meta), either)

    def report_clear(self, meta: Meta, *parts: Any) -> ReportClear:
        (frm, to, either), _ = _corridor_of(parts)
        return ReportClear(frm, to, _span(meta), either)

    def detour(self, meta: Meta, target: int, via: int, *more: int) -> DetourVia | DetourRoute:
        if more:
            return DetourRoute(target, (via, *more), _span(meta))
        return DetourVia(target, via, _span(meta))

    def change_route(self, meta: Meta, route: tuple[int, ...]) -> ChangeRoute:
        return ChangeRoute(route, _span(meta))

    def direct_to(self, meta: Meta, vp: int) -> DirectTo:
        return DirectTo(vp, _span(meta))

    def expect(self, meta: Meta, what: tuple[str, int | None]) -> Expect:
        return Expect(what[0], what[1], _span(meta))

    def expect_landing(self, meta: Meta, vp: int | None) -> tuple[str, int | None]:
        return "landing", vp

    def expect_takeoff(self, meta: Meta) -> tuple[str, int | None]:
        return "takeoff", None

    def expect_route(self, meta: Meta) -> tuple[str, int | None]:
        return "route", None

    def expect_clearance(self, meta: Meta) -> tuple[str, int | None]:
        return "clearance", None

    def cleared_takeoff(self, meta: Meta) -> ClearedTakeoff:
        return ClearedTakeoff(_span(meta))

    def cleared_landing(self, meta: Meta, vp: int) -> ClearedLanding:
        return ClearedLanding(vp, _span(meta))

    def hold(self, meta: Meta, *rest: Token | None) -> Hold:
        waypoint = rest[0] if rest else None
        at = None if waypoint is None else _number(waypoint, "waypoint", least=0)
        return Hold(at, _span(meta))

    def resume(self, meta: Meta) -> Resume:
        return Resume(_span(meta))

    # time
    def next_step(self, meta: Meta) -> NextStep:
        return NextStep(_span(meta))

    def run_to(self, meta: Meta, step: Token) -> RunTo:
        return RunTo(_number(step, "step", least=0), _span(meta))

    def run_until(self, meta: Meta, agent: int) -> RunUntilLands:
        return RunUntilLands(agent, _span(meta))

    def show_messages(self, meta: Meta, step: Token | None) -> ShowMessages:
        at = None if step is None else _number(step, "step", least=0)
        return ShowMessages(at, _span(meta))

    # the conversation
    def say_again(self, meta: Meta) -> SayAgain:
        return SayAgain(_span(meta))

    def undo(self, meta: Meta) -> Undo:
        return Undo(_span(meta))

    def help(self, meta: Meta, topic: str | None) -> Help:
        return Help(_span(meta), topic)

    def topic(self, meta: Meta) -> str:
        return self.text[meta.start_pos : meta.end_pos].lower()

    def confirm_yes(self, meta: Meta) -> Confirm:
        return Confirm(True, _span(meta))

    def confirm_no(self, meta: Meta) -> Confirm:
        return Confirm(False, _span(meta))

    def acknowledge(self, meta: Meta) -> Acknowledge:
        said = self.text[meta.start_pos : meta.end_pos].lower()
        return Acknowledge(said.startswith("stand"), _span(meta))

    def follow_agent(self, meta: Meta, agent: int) -> FollowUp:
        return FollowUp(agent, None, None, _span(meta))

    def follow_uatm(self, meta: Meta, uatm: int) -> FollowUp:
        return FollowUp(None, uatm, None, _span(meta))

    def follow_vp(self, meta: Meta, vp: int) -> FollowUp:
        return FollowUp(None, None, vp, _span(meta))


# --- Tokens, even of text the lexer does not know ------------------------------------


def _token(kind: str, text: str, start: int, end: int) -> Token:
    return Token(kind, text[start:end], start_pos=start, end_pos=end)


def _bad_run(text: str, start: int) -> int:
    """The end of a run of characters the lexer does not know: the rest of that
    word (without the punctuation after it, if it has letters or digits)."""
    end = start
    while end < len(text) and end - start < _REPAIRABLE and not text[end].isspace():
        end += 1
    if any(c.isalnum() for c in text[start:end]):
        while end > start + 1 and text[end - 1] in ",;.?!":
            end -= 1
    return max(end, start + 1)


def _tokens(text: str) -> list[Token]:
    """The tokens of ``text``; a run of characters the lexer does not know is one
    ``WORD`` (with the letters glued before it), and ``3.5`` is one ``DECIMAL``."""
    tokens: list[Token] = []
    pos = 0
    while pos < len(text):
        try:
            for token in lex(text[pos:]):
                start = (token.start_pos or 0) + pos
                tokens.append(_token(token.type, text, start, start + len(token)))
            break
        except UnexpectedCharacters as error:
            start = pos + (error.pos_in_stream or 0)
            end = _bad_run(text, start)
            if tokens and tokens[-1].end_pos == start and str(tokens[-1]).isalpha():
                start = tokens.pop().start_pos or 0
            tokens.append(_token("WORD", text, start, end))
            pos = end
    merged: list[Token] = []
    for token in tokens:
        if (
            token.type == "INT"
            and len(merged) >= 2
            and merged[-1].type == "DOT"
            and merged[-2].type == "INT"
            and merged[-2].end_pos == merged[-1].start_pos
            and merged[-1].end_pos == token.start_pos
        ):
            merged[-2:] = [_token("DECIMAL", text, merged[-2].start_pos or 0, token.end_pos or 0)]
        else:
            merged.append(token)
    return merged


# --- Parsing and errors ----------------------------------------------------------------


class _Failure(Exception):
    """Why a sentence was not understood, before a suggestion is looked for."""

    def __init__(
        self,
        message: str,
        column: int,
        expected: tuple[str, ...] = (),
        word: tuple[int, int] | None = None,
        tokens: list[Token] | None = None,
        index: int = 0,
        state: State | None = None,
        number_kind: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.column = column
        self.expected = expected
        self.word = word  # offsets of the word not understood
        self.tokens = tokens  # the sentence's tokens, for repairs
        self.index = index  # the token not understood (len(tokens): the end)
        self.state = state  # the parser's state before it
        self.number_kind = number_kind  # for a bad number: its kind


def _quoted(word: str) -> str:
    if len(word) > _SHOWN:
        word = word[:_SHOWN] + "..."
    shown = "".join(c if c.isprintable() else repr(c)[1:-1] for c in word)
    return f'"{shown}"'


def _next_number(text: str, pos: int) -> str:
    match = re.match(r"\s*([0-9]{1,10})(?![0-9])", text[pos : pos + 40])
    return match.group(1) if match else "3"


def _first_failure(tokens: list[Token]) -> tuple[int, State]:
    """The index of the first token the parser does not take, and its state before it."""
    state = initial_state()
    for index, token in enumerate(tokens):
        after = advance(state, token.type)
        if after is None:
            return index, state
        state = after
    return len(tokens), state


_ADDRESSEES = {"UATM": "AGENT", "AGENT": "UATM"}
_CALLEE = {"UATM": "UATM", "AGENT": "Agent", "_CALLSIGN": ""}


def _other_addressee(tokens: list[Token], index: int) -> str | None:
    """``AGENT`` when ``tokens[index]`` starts an order a UATM was given that only an
    agent takes (``UATM 1, hold``), ``UATM`` the other way round; else None."""
    if len(tokens) < 2 or tokens[0].type not in _ADDRESSEES or tokens[1].type != "INT":
        return None
    start = 3 if len(tokens) > 2 and tokens[2].type == "COMMA" else 2
    if index != start:
        return None
    other = _ADDRESSEES[tokens[0].type]
    addressed = run_terminals(initial_state(), (other, "INT", "COMMA"))
    if addressed is None or tokens[index].type not in accepted(addressed):
        return None
    return other


def run_terminals(state: State, terminals: Iterable[str]) -> State | None:
    """The parser state after feeding ``terminals``; ``None`` if one is not accepted."""
    for terminal in terminals:
        after = advance(state, terminal)
        if after is None:
            return None
        state = after
    return state


def _hint(text: str, tokens: list[Token], index: int, accepts: frozenset[str]) -> str | None:
    """A specific hint for a common near-miss at ``tokens[index]``, if it is one."""
    token = tokens[index]
    said = str(token).lower()
    other = _other_addressee(tokens, index)
    if other == "AGENT":
        return f'"{token}" is an order to an agent: say "Agent <number>, {token} ..."'
    if other == "UATM":
        return 'reports and detours go to a UATM: say "UATM <number>, ..."'
    if _CALLEE.get(token.type) is None and "_CALLSIGN" in accepts:
        whom = "UATM" if "UATM" in accepts else "Agent"
        return f'say whom it is for: "{whom} <number>, ..." first or "..., {whom} <number>" last'
    if token.type == "COMMA" and ("SEMICOLON" in accepts or "_AND" in accepts):
        return 'join two orders with ";" or "and"'
    synonym = _SYNONYMS.get(said)
    if synonym is not None and synonym[0] in accepts:
        terminal, why = synonym
        instead = spelling(terminal) or ""
        if terminal == "AGENT":
            instead = f"{instead} {_next_number(text, token.end_pos or 0)}"
        return f'say "{instead}" ({why})'
    if token.type == "DECIMAL":
        return "say a whole number"
    if "CLEARED" in accepts and said in ("take", "takeoff", "take-off", "land"):
        if said == "land":
            return 'say "cleared to land at vp<number>" (ICAO phraseology)'
        return 'say "cleared for take-off" (ICAO phraseology)'
    if said in ("take", "takeoff", "take-off") and "LAND" in accepts:
        return 'say "cleared for take-off"; "cleared to" is for "cleared to land"'
    if "COMMA" in accepts and token.type in ("DOT", "SEMICOLON", "WORD") and said in ".;:":
        addressed = index >= 2 and tokens[index - 2].type in ("UATM", "AGENT")
        if addressed:
            return f'put a comma after the addressee: "{text[: tokens[index - 1].end_pos]}, ..."'
    return None


def _syntax_failure(text: str) -> _Failure:
    """The first word not understood in ``text``, which the parser refused."""
    tokens = _tokens(text)
    index, state = _first_failure(tokens)
    accepts = accepted(state)
    expected = words_for(accepts - lenient_terminals()) or words_for(accepts)  # the canonical words
    if index == len(tokens):
        column = len(text.rstrip()) + 1
        return _Failure("the sentence ends too early", column, expected, None, tokens, index, state)
    token = tokens[index]
    start = token.start_pos or 0
    word = (start, token.end_pos or start + len(token))
    message = f"I did not understand {_quoted(text[word[0] : word[1]])} here"
    hint = _hint(text, tokens, index, accepts)
    if hint is not None:
        message = f"{message}: {hint}"
    return _Failure(message, start + 1, expected, word, tokens, index, state)


@lru_cache(maxsize=4_096)
def _understand(text: str) -> Utterance:
    """Parse without looking for suggestions; raises ``_Failure``.

    Kept for the texts understood last (an ``Utterance`` is frozen, and what a
    text means never changes within a process): a manager says ``Next step.``,
    ``Why?`` and ``This is the manager of vp3.`` again and again, and a parse
    and its meaning cost about half a millisecond (the test suite parses about
    38,000 sentences, 8,000 of them distinct). A text not understood is parsed
    again each time (its ``_Failure`` is not kept)."""
    if len(text) > MAX_LENGTH:
        raise _Failure(
            f"the sentence is too long ({len(text)} characters; at most {MAX_LENGTH})",
            MAX_LENGTH + 1,
        )
    clean = text.translate(_LOOKALIKES)
    if not clean.strip():
        raise _Failure(
            "the sentence is empty", 1, words_for(accepted(initial_state()) - lenient_terminals())
        )
    try:
        tree = parser().parse(clean)
    except UnexpectedInput:
        raise _syntax_failure(clean) from None
    except LarkError as error:  # not raised by lark's LALR parser for text, but never leak
        raise _Failure(f"I did not understand this sentence ({error})", 1) from None
    try:
        built = _Build(text).transform(tree)
    except VisitError as error:
        if isinstance(error.orig_exc, _BadNumber):
            bad = error.orig_exc
            start = bad.token.start_pos or 0
            word = (start, bad.token.end_pos or start + len(bad.token))
            raise _Failure(bad.message, start + 1, (), word, number_kind=bad.kind) from None
        raise
    if not built.asked and "?" in _END_RE.search(clean).group():  # type: ignore[union-attr]
        built = Utterance(built.text, built.addressee, built.clauses, True)
    return built


@lru_cache(maxsize=4_096)
def _understood(text: str) -> bool:
    try:
        _understand(text)
    except _Failure:
        return False
    return True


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


_ASKING = {("WHAT", "IF"), ("CAN",), ("WILL",)}


def statement_of(text: str) -> str:
    """A sentence said as a question (``Utterance.asked``) as the statement that
    would do it: without ``what if`` / ``can`` / ``will`` and ending in ``.``
    (``Run to step 8?`` -> ``Run to step 8.``)."""
    clean = normalized(text)
    tokens = _tokens(clean)
    start = 0
    for opener in _ASKING:
        if tuple(t.type for t in tokens[: len(opener)]) == opener and len(tokens) > len(opener):
            start = tokens[len(opener)].start_pos or 0
    body = text[start:].rstrip()
    body = body[: len(body) - len(_END_RE.search(body).group())]  # type: ignore[union-attr]
    return f"{body[:1].upper()}{body[1:]}." if body else text


# --- Suggestions: the closest sentence the parser takes ----------------------------------


def _distance(a: str, b: str) -> int:
    """The Levenshtein distance between two words (rapidfuzz)."""
    return int(Levenshtein.distance(a, b))


def _spelled_like(keyword: str, said: str) -> str:
    """``keyword`` capitalised like ``said`` ("Whre" -> "Where"; "UAV" -> "agent")."""
    if keyword.islower() and said[:1].isupper() and not said[1:2].isupper():
        return keyword.capitalize()
    return keyword


@dataclass(frozen=True)
class _Piece:
    """One token of a repaired sentence: ``orig`` is the index of the token it
    keeps or replaces in the sentence (-1 for a word put in)."""

    terminal: str
    text: str
    orig: int
    close: bool = True  # kept, or replaced by a close word


_DELETE = 1.0  # leaving a word out
_CUT = 1.05  # leaving out the rest, once the sentence is complete (a bit more than one word)
_INSERT = {
    "INT": 0.3,
    "COMMA": 0.3,
    "NOT": 1.6,  # never turn a question round lightly
    "VERTIPORT": 1.1,  # "vp3" rather than "vertiport 3"
    "DOT": 0.2,
    "QMARK": 0.2,
    "BANG": 0.2,
    "PORT": 1.1,
}
# Words and marks of the lenient surface (the lexicon's other ways): a
# suggestion puts in the canonical words only.
_LENIENT = {"MINUS", "SLASH", "THEN", "SPOKEN", "_CALLSIGN", "DRONE", "DRONES", "AIRCRAFT"}
_LENIENT |= {"VEHICLE", "VEHICLES", "UAV", "UAVS", "PORT", "WHO", "EVERYTHING", "TRAFFIC"}
_LENIENT |= {"DIVERT", "THROUGH", "BOUND", "HEADED", "GOING", "FLYING", "SEND", "EVERYONE"}
_LENIENT |= {"EVERYBODY", "NEW", "CLOSE", "BLOCK", "REOPEN", "OPEN", "CONGESTION", "BLOCKED"}
_LENIENT |= {"CLOSED", "REOPENED", "AGAIN", "NOW", "RIGHT", "POSITION", "REPORT", "GIVE"}
_LENIENT |= {"ME", "TELL", "PLAN", "FLIGHT", "ON", "TAKING", "GET", "GOT", "HAS", "BEEN"}
_LENIENT |= {"RE", "ROUTED", "DETOURED", "DIVERTED", "WAY", "DEPARTURE", "LANDING", "OWN"}
_LENIENT |= {"NAVIGATION", "REPEAT", "COPY", "STANDBY", "STAND", "ROGER", "DISREGARD", "DO"}
_LENIENT |= {"CORRECTION", "A", "FLIGHT", "_FOR_VP"}
_LENIENT_TEXT = {"->", "re-routed", "re-open", "re-route"}  # keywords lark names __ANON_n


@cache
def lenient_terminals() -> frozenset[str]:
    """The terminals of the lenient surface, by name: words a manager may say that
    neither a suggestion nor completion ever writes (the canonical forms do)."""
    texts = {
        t.name for t in parser().terminals if getattr(t.pattern, "value", None) in _LENIENT_TEXT
    }
    return frozenset(_LENIENT | texts)


_NEVER_INSERTED = {"_PLEASE", "_AND", "$END", "__ANON_0", "SEMICOLON"}  # __ANON_0: 's
_NEVER_TAKEN = {"WORD", "DECIMAL"}  # tokens no rule uses
_MAX_EDITS = 6
_MAX_POPS = 200


def _replacement(token: Token, terminal: str) -> tuple[float, bool] | None:
    """The cost of writing ``terminal`` for ``token``, and whether they are close."""
    return _word_cost(str(token).lower(), token.type, terminal)


@lru_cache(maxsize=16_384)
def _word_cost(said: str, kind: str, terminal: str) -> tuple[float, bool] | None:
    if terminal == "INT":
        if kind == "DECIMAL" or said in _NUMBER_WORDS:
            return 0.1, True
        return 1.0, False
    target = spelling(terminal)
    if target is None:
        return None
    synonym = _SYNONYMS.get(said)
    if synonym is not None and synonym[0] == terminal:
        return 0.1, True
    if not any(c.isalnum() for c in said) or not target[-1].isalnum():
        # punctuation for punctuation; a mark for a word is a deletion and an insertion
        both = not any(c.isalnum() for c in said) and not target[-1].isalnum()
        return (0.3, False) if both else None
    distance = _spelt_close(said, target.lower())  # "agian": "again"
    if distance is not None:
        return 0.2 + 0.1 * distance, True
    if terminal in ("_PLEASE", "_AND") or terminal in lenient_terminals() or said in _keywords():
        # a lenient word is only written for one spelt like it, and a keyword said
        # is never swapped for another ("your" for "the" makes another order)
        return None
    return _INSERT.get(terminal, 1.0), False


def _keepable(token: Token) -> bool:
    """Whether a suggestion could keep ``token``'s word: the parser takes it as it
    is, or some terminal is spelt close to it (``_word_cost``)."""
    if token.type not in _NEVER_TAKEN:
        return True
    return _close_to_some(str(token).lower(), token.type)


@lru_cache(maxsize=16_384)
def _close_to_some(said: str, kind: str) -> bool:
    """Whether ``_word_cost`` finds some terminal close to ``said``: what it
    checks, without a cost for every terminal."""
    if kind == "DECIMAL" or said in _NUMBER_WORDS or said in _SYNONYMS:
        return True
    if not any(c.isalnum() for c in said):
        return False
    return any(_spelt_close(said, target) is not None for target in _word_spellings())


def _spelt_close(said: str, target: str) -> int | None:
    """How many edits make ``said`` the keyword ``target`` (both lower case) when
    they are spelt alike: at most a third of its letters (at least one); else None."""
    bound = max(1, len(target) // 3)
    if abs(len(target) - len(said)) > bound:
        return None
    distance = int(DamerauLevenshtein.distance(said, target, score_cutoff=bound))
    return distance if distance <= bound else None


@cache
def _every_terminal() -> tuple[str, ...]:
    """Every terminal a word may be replaced by (the grammar's, and numbers)."""
    return tuple(sorted({t.name for t in parser().terminals} | {"INT"}))


@cache
def _word_spellings() -> tuple[str, ...]:
    """The spellings of the terminals that end in a letter or digit, lower case."""
    found = {spelling(name) for name in _every_terminal()}
    return tuple(sorted(w.lower() for w in found if w and w[-1].isalnum()))


def _content_keyword(token: Token) -> bool:
    """Whether ``token`` is a keyword of the grammar that carries meaning (four
    letters or more: ``covered``, ``holding``), which a suggestion may neither
    leave out nor swap for a word of another stem (``lands`` for ``landed`` is
    the same word)."""
    word = str(token)
    return len(word) >= 4 and word.isalpha() and token.type in _keyword_terminals()


def _said_before(token: Token, pieces: tuple[_Piece, ...]) -> bool:
    """Whether the suggestion already has the word ``token`` says (a word said
    twice, ``rerouted rerouted``: leaving the second out keeps the meaning)."""
    word = str(token).lower()
    return any(p.text.lower() == word for p in pieces)


def _swapped_keyword(token: Token, terminal: str) -> bool:
    """Whether writing ``terminal`` for ``token`` swaps a content keyword for a
    word of another stem."""
    other = (spelling(terminal) or "")[:4].lower()
    return _content_keyword(token) and other != str(token)[:4].lower()


@cache
def _keyword_terminals() -> frozenset[str]:
    """The terminals of the grammar's keywords (words of letters)."""
    return frozenset(
        t.name
        for t in parser().terminals
        if isinstance(t.pattern, PatternStr) and t.pattern.value.isalpha()
    )


def _number_for(pieces: tuple[_Piece, ...], names: Names | None) -> int:
    kind = NUMBER_KIND.get(pieces[-1].terminal, "") if pieces else ""
    return default_number(kind, names)


def _unchanged(tokens: list[Token], piece: _Piece) -> bool:
    return piece.orig >= 0 and str(tokens[piece.orig]) == piece.text


def _render(text: str, tokens: list[Token], pieces: tuple[_Piece, ...]) -> str:
    """The repaired sentence: the manager's own words and spacing where kept."""
    out: list[str] = []
    previous: _Piece | None = None
    for piece in pieces:
        if previous is not None:
            if (
                _unchanged(tokens, previous)
                and _unchanged(tokens, piece)
                and (piece.orig == previous.orig + 1)
            ):
                out.append(text[tokens[previous.orig].end_pos : tokens[piece.orig].start_pos])
            elif (
                piece.text in _PUNCTUATION
                or previous.text.lower() == "vp"
                and piece.terminal == "INT"
            ):
                pass
            else:
                out.append(" ")
        out.append(piece.text)
        previous = piece
    return "".join(out).strip()


def _lowered_after_insertions(pieces: tuple[_Piece, ...]) -> tuple[_Piece, ...]:
    """A capitalised first word that no longer comes first, in lower case."""
    for i, piece in enumerate(pieces):
        if piece.orig >= 0:
            if i and piece.text[:1].isupper() and piece.text[1:].islower():
                lowered = _Piece(piece.terminal, piece.text.lower(), piece.orig, piece.close)
                return (*pieces[:i], lowered, *pieces[i + 1 :])
            return pieces
    return pieces


def _repair(
    text: str, failure: _Failure, names: Names | None, keeps: Callable[[str], bool]
) -> str | None:
    """The cheapest sentence the parser takes that keeps most of ``text``'s words.

    Dijkstra over (token index, parser state): at the token the parser does not
    take, that token may be replaced by a terminal the state accepts (cheap when
    spelled alike), a terminal may be put in before it, or it may be left out;
    once the sentence could end, the rest may be cut.  None when the best
    sentence keeps fewer than half of the words.
    """
    tokens = failure.tokens
    if tokens is None or failure.state is None or len(tokens) > _REPAIRABLE_TOKENS:
        return None
    pieces0 = tuple(_Piece(t.type, str(t), i) for i, t in enumerate(tokens[: failure.index]))
    total = len(tokens)
    wordy = [any(c.isalnum() for c in str(t)) for t in tokens]
    words = sum(wordy)
    # the words from each index on that a suggestion could keep: a word of the
    # grammar, or one spelt close to one; the search needs half of all words kept
    keepable = [w and _keepable(t) for w, t in zip(wordy, tokens, strict=True)]
    left = [sum(keepable[i:]) for i in range(total + 1)]
    if 2 * left[0] < words:
        return None
    # (cost, order, done, index, state, pieces, edits, kept)
    Node = tuple[float, int, bool, int, State, tuple[_Piece, ...], int, int]
    heap: list[Node] = [(0.0, 0, False, failure.index, failure.state, pieces0, 0, 0)]
    heap[0] = (*heap[0][:7], sum(wordy[: failure.index]))
    best: dict[tuple[int, State], float] = {}
    counter = 0
    pops = 0

    def push(
        cost: float,
        index: int,
        state: State,
        pieces: tuple[_Piece, ...],
        edits: int,
        kept: int,
        done: bool = False,
    ) -> None:
        nonlocal counter
        if edits > _MAX_EDITS or 2 * (kept + left[index]) < words:
            return  # too many edits, or too few of the manager's words left
        if not done:
            key = (index, state)
            if best.get(key, float("inf")) <= cost:
                return
            best[key] = cost
        counter += 1
        heapq.heappush(heap, (cost, counter, done, index, state, pieces, edits, kept))

    while heap and pops < _MAX_POPS:
        cost, _, done, index, state, pieces, edits, kept = heapq.heappop(heap)
        pops += 1
        if done:
            repaired = _render(text, tokens, _lowered_after_insertions(pieces))
            if keeps(repaired):
                return repaired
            continue
        while index < total:  # what the parser takes as it is, it keeps
            after = advance(state, tokens[index].type)
            if after is None:
                break
            pieces = (*pieces, _Piece(tokens[index].type, str(tokens[index]), index))
            state, index, kept = after, index + 1, kept + wordy[index]
        accepts = accepted(state)
        if "$END" in accepts and pieces:
            if index == total:
                push(cost, index, state, pieces, edits, kept, done=True)
                continue
            if not any(_content_keyword(t) and not _said_before(t, pieces) for t in tokens[index:]):
                push(cost + _CUT, total, state, pieces, edits + 1, kept, done=True)
        if index < total:
            token = tokens[index]
            if not _content_keyword(token) or _said_before(token, pieces):
                push(cost + _DELETE, index + 1, state, pieces, edits + 1, kept)
            for terminal in sorted(accepts - {"$END"}):
                replaced = _replacement(token, terminal)
                after = advance(state, terminal)
                if replaced is None or after is None:
                    continue
                if not replaced[1] and _swapped_keyword(token, terminal):
                    continue  # a word spelt right keeps its meaning: not "holding" for "covered"
                if terminal == "INT":
                    value = str(token)
                    if token.type == "DECIMAL":
                        written = value.split(".")[0]
                    else:
                        written = str(_NUMBER_WORDS.get(value.lower(), _number_for(pieces, names)))
                else:
                    written = _spelled_like(spelling(terminal) or "", str(token))
                piece = _Piece(terminal, written, index, replaced[1])
                close = kept + (replaced[1] and wordy[index])
                push(cost + replaced[0], index + 1, after, (*pieces, piece), edits + 1, close)
        if index < total and tokens[index].type in _NEVER_TAKEN:
            continue  # no word put in before it makes the parser take it
        for terminal in sorted(accepts - _NEVER_INSERTED - lenient_terminals()):
            after = advance(state, terminal)
            if after is None:
                continue
            if terminal == "INT":
                written = str(_number_for(pieces, names))
            else:
                written = spelling(terminal) or ""
            if not pieces and terminal in ("UATM", "AGENT"):  # an addressee: "UATM 1, "
                number = str(default_number(NUMBER_KIND[terminal], names))
                numbered = advance(after, "INT")
                addressed = advance(numbered, "COMMA") if numbered is not None else None
                if addressed is not None:
                    trio = (
                        _Piece(terminal, written, -1),
                        _Piece("INT", number, -1),
                        _Piece("COMMA", ",", -1),
                    )
                    push(cost + 1.3, index, addressed, trio, edits + 1, kept)
                continue
            if not pieces and written.islower():
                written = written.capitalize()
            insert = _INSERT.get(terminal, 1.0)
            piece = _Piece(terminal, written, -1)
            push(cost + insert, index, after, (*pieces, piece), edits + 1, kept)
    return None


def _rewrites(text: str) -> Iterator[str]:
    """Whole-phrase fixes of near-misses the word-by-word search cannot make."""
    keywords = "|".join(sorted(w for w in _keywords() if len(w) >= 4))
    yield re.sub(rf"(?i)\bun-?({keywords})\b", r"not \1", text)
    yield re.sub(r"(?i)\b([a-z]+)['\u2019]nt\b", r"\1n't", text)  # "is'nt": "isn't"
    yield re.sub(r"(?i)\b(?:cleared\s+(?:to|for)\s+)?take[\s-]?off\b", "cleared for take-off", text)
    yield re.sub(
        r"(?i)\b(?:cleared\s+(?:to|for)\s+)?land(?:ing)?\s+at\b", "cleared to land at", text
    )


def _suggest(text: str, failure: _Failure, names: Names | None = None) -> str:
    """A whole sentence that would be understood and means what ``text`` does (the
    same ``features``), as close to ``text`` as found; else ``Help`` for the
    topic ``text`` seems to be about (``help_topic``)."""
    if not text.strip():
        return EXAMPLES[0]
    if len(text) > _REPAIRABLE:
        return "Help"
    clean = text.translate(_LOOKALIKES)
    said = features(clean)

    def keeps(candidate: str) -> bool:
        return _understood(candidate) and keeps_meaning(said, features(candidate))

    if failure.number_kind is not None and failure.word is not None:
        start, end = failure.word
        number = str(default_number(failure.number_kind, names))
        repaired = clean[:start] + number + clean[end:]
        if keeps(repaired):
            return repaired
    for rewritten in _rewrites(clean):
        if rewritten != clean and keeps(rewritten):
            return rewritten
    if failure.tokens is None:
        failure = _syntax_failure(clean)
    tokens = failure.tokens or []
    if len(tokens) >= 2 and tokens[0].type in _ADDRESSEES and tokens[1].type == "INT":
        other = _ADDRESSEES[tokens[0].type]  # an agent's order given to a UATM, or back
        addressee = "Agent" if other == "AGENT" else "UATM"
        named = default_number(NUMBER_KIND[other], names)
        swapped = f"{addressee} {named}{clean[tokens[1].end_pos :]}".strip()
        if keeps(swapped):
            return swapped
    if failure.state is not None and "_CALLSIGN" in accepted(failure.state):
        for terminal, callsign in (("UATM", "UATM"), ("AGENT", "Agent")):
            if terminal in accepted(failure.state):  # the callsign left out: put it first
                called = default_number(NUMBER_KIND[terminal], names)
                body = clean.strip()
                addressed = f"{callsign} {called}, {body[:1].lower()}{body[1:]}"
                if keeps(addressed):
                    return addressed
    found = _repair(clean, failure, names, keeps)
    return found if found is not None else help_for(clean)


# --- What a sentence means, for suggestions that keep it ----------------------------------

#: The moods of a sentence: what saying it does.
QUESTION, ORDER, TIME, CONVERSATION = "question", "order", "time", "conversation"
_KIND_WORDS = {"agent": "agent", "uatm": "uatm", "vp": "vp", "vertiport": "vp"}
_KIND_WORDS |= {"step": "step", "waypoint": "waypoint", "drone": "agent", "uav": "agent"}
_QUESTION_WORDS = frozenset(
    [
        "which",
        "where",
        "what",
        "why",
        "when",
        "who",
        "whom",
        "whose",
        "how",
        "is",
        "are",
        "was",
        "were",
        "did",
        "does",
        "do",
        "has",
        "have",
        "show",
        "report",
        "tell",
    ]
)
_MODALS = frozenset(["can", "could", "will", "would", "shall", "should", "may", "might", "must"])
_TIME_WORDS = frozenset(["next", "run", "advance", "continue", "go", "wait"])
_CONVERSATION_WORDS = frozenset(
    [
        "this",
        "say",
        "undo",
        "help",
        "correct",
        "affirm",
        "affirmative",
        "yes",
        "negative",
        "cancel",
        "no",
        "roger",
        "ok",
        "okay",
        "wilco",
        "i",
        "standby",
        "disregard",
        "copy",
        "repeat",
    ]
)
#: After an addressee, a word that asks for information rather than orders.
_ASKING_VERBS = frozenset(["report", "say", "tell", "state", "confirm", "give"])
_NEGATIONS = frozenset({"not", "n't", "never"})


def _negates(token: Token, said: str, keywords: Collection[str]) -> bool:
    """Whether a word (``said``, lower case) is a negation: ``not``, ``n't``,
    ``never``; ``nt`` (``wasnt'``: was + nt'), "not" misspelt (``nott``) or an
    auxiliary + ``'nt`` (``is'nt``); ``un-`` before a keyword of four letters or
    more (``uncovered``), but not a keyword itself (``undo`` is no un- do)."""
    if token.type == "NOT" or said in _NEGATIONS:
        return True
    if token.type == "WORD" and (
        said.replace("'", "").replace("\u2019", "") == "nt"
        or _misspelt_not(said)
        or re.fullmatch(r"[a-z]+['\u2019]nt['\u2019]?", said)
    ):
        return True
    stem = said[2:].lstrip("-")
    return said.startswith("un") and said not in keywords and len(stem) >= 4 and stem in keywords


def _misspelt_not(word: str) -> bool:
    """``word`` is "not" typed one letter off (``nott``, ``nto``, ``noot``, ``nt``):
    an n and a t, one edit from "not", and no other English word this language
    reads (``now``, ``nor`` and ``no`` have no t; ``net``, ``nut`` and ``note``
    are not words of its sentences). A suggestion must keep it as the "not" it
    was meant to be, never drop it."""
    return (
        word != "not"
        and word.isalpha()
        and word.startswith("n")
        and "t" in word
        and DamerauLevenshtein.distance(word, "not") <= 1
    )


#: The words that say what an order or a command does, each as the act it names.
_ACTS = {
    **{
        w: w
        for w in [
            "congested",
            "clear",
            "detour",
            "reroute",
            "change",
            "hold",
            "resume",
            "land",
            "run",
            "next",
        ]
    },
    **{w: w for w in ["undo", "negative", "cancel", "correct", "affirm", "yes", "no", "help"]},
    **{"take": "takeoff", "takeoff": "takeoff", "take-off": "takeoff", "landing": "land"},
    **{"proceed": "direct", "direct": "direct", "expect": "expect"},
}
#: Words a manager may use for an act (``_SYNONYMS``), but "roger", which only
#: says the readback was heard: a suggestion never makes it a confirmation.
_ACT_SYNONYMS = {"affirmative": "affirm", "ok": "correct", "okay": "correct"}


@dataclass(frozen=True)
class Features:
    """What a sentence means, as far as a suggestion must keep it.

    ``polarity``: how many negations (``_negates``: ``not``, ``n't``, ``never``,
    "not" misspelt as ``nott``, ``un-`` before a keyword: ``uncovered``);
    ``entities``: the (kind, number) of each name (``agent``, ``uatm``, ``vp``,
    ``step``, ``waypoint``; a kind without a number or a number without a kind
    has None there, and a number that can name nothing, as ``agent 0``, None);
    ``addressee``: the name it opens with;
    ``moods``: what saying it may do (one of ``QUESTION``, ``ORDER``, ``TIME``,
    ``CONVERSATION`` when it parses; guessed from its first words otherwise);
    ``asked``: said as a question (a ``?``, an opening ``can`` / ``what if``,
    or a question's own mood); ``acts``: what its words order or command
    (``hold``, ``congested``, ``run``, ...: ``_ACTS``, also misspelt)."""

    polarity: int
    entities: tuple[tuple[str | None, int | None], ...]
    addressee: tuple[str, int | None] | None
    moods: frozenset[str]
    asked: bool
    acts: frozenset[str] = frozenset()


def _mood_of(utterance: Utterance) -> str:
    clause = utterance.clauses[0]
    if utterance.addressee is not None or isinstance(clause, DoIt):
        return ORDER  # "Do it": the order of the last what-if, given
    if isinstance(clause, (NextStep, RunTo, RunUntilLands)):
        return TIME
    if isinstance(clause, (Identify, Undo, Confirm, Help, SayAgain, Acknowledge)):
        return CONVERSATION
    return QUESTION


def _close(word: str, words: Collection[str]) -> bool:
    """``word`` is one of ``words``, or (four letters or more) one letter off one,
    or two letters of one swapped (``hodl``)."""
    if word in words:
        return True
    return len(word) >= 4 and any(
        abs(len(w) - len(word)) <= 1 and DamerauLevenshtein.distance(word, w) <= 1
        for w in words
        if len(w) >= 4
    )


def _entity_number(token: Token, kind: str | None) -> int | None:
    said = str(token).lower()
    if token.type == "DECIMAL":
        said = said.split(".")[0]
    if said in _NUMBER_WORDS:
        value = _NUMBER_WORDS[said]
    elif said.isdigit():
        # Kept even where it names nothing ("agent 0", a number past any id):
        # a suggestion must not put another number in its place.
        value = int(said.lstrip("0") or "0")
    else:
        return None
    return value


def _kind(token: Token, numbered: bool) -> str | None:
    """The kind of name ``token`` says: a keyword, or (``numbered``: a number
    follows) a word spelt like one or standing for one (``drone``)."""
    if token.type in NUMBER_KIND:
        return NUMBER_KIND[token.type]
    word = str(token).lower()
    if numbered and word.isalpha() and word.endswith("s") and word[:-1] in _KIND_WORDS:
        return _KIND_WORDS[word[:-1]]  # a plural before a number still names one ("agents 1")
    if numbered and token.type == "WORD" and word.isalpha():
        for spelled, kind in _KIND_WORDS.items():
            if word == spelled or (len(spelled) >= 4 and _close(word, (spelled,))):
                return kind
    return None


def _is_number(token: Token) -> bool:
    return token.type in ("INT", "DECIMAL") or str(token).lower() in _NUMBER_WORDS


@lru_cache(maxsize=4_096)
def features(text: str) -> Features:
    """The ``Features`` of a sentence, parsed or not."""
    clean = normalized(text)
    tokens = [t for t in _tokens(clean) if t.type not in ("MINUS", "SLASH")]  # vp2-vp3
    words = [t for t in tokens if t.type not in ("_PLEASE", "COMMA", "_CALLSIGN")]
    polarity = 0
    acts: set[str] = set()

    def following_word(i: int) -> str:
        rest = [str(t).lower() for t in tokens[i + 1 :] if any(c.isalnum() for c in str(t))]
        return rest[0] if rest else ""

    keywords = _keywords()
    entities: list[tuple[str | None, int | None]] = []
    i = 0
    while i < len(tokens):
        token, said = tokens[i], str(tokens[i]).lower()
        if _negates(token, said, keywords):
            polarity += 1
        if said == "cleared":  # "cleared to" land, "cleared for" take-off, "is cleared": clear
            acts.add({"to": "land", "for": "takeoff"}.get(following_word(i), "clear"))
        elif said in _ACTS or said in _ACT_SYNONYMS:
            acts.add(_ACTS.get(said) or _ACT_SYNONYMS[said])
        elif token.type == "WORD" and said.isalpha():
            acts.update(_ACTS[w] for w in _ACTS if len(w) >= 4 and _close(said, (w,)))
        following = tokens[i + 1] if i + 1 < len(tokens) else None
        numbered = following is not None and _is_number(following)
        kind = _kind(token, numbered)
        if kind is not None and following is not None and numbered:
            entities.append((kind, _entity_number(following, kind)))
            i += 2
            continue
        if kind is not None:
            entities.append((kind, None))
        elif _is_number(token):
            entities.append((None, _entity_number(token, None)))
        i += 1
    addressee = None
    if len(words) >= 2 and _is_number(words[1]) and _kind(words[0], True) in ("agent", "uatm"):
        kind = _kind(words[0], True) or ""
        addressee = (kind, _entity_number(words[1], kind))
    first = str(words[0]).lower() if words else ""
    if words and words[0].type == "WORD":
        first = first.split("'")[0] or first  # "is't", "who'd": the word before the mark
    opener = tuple(t.type for t in words[:2])
    modal = first in _MODALS or opener == ("WHAT", "IF")
    moods: frozenset[str]
    try:
        utterance = _understand(clean)
    except _Failure:
        utterance = None
    if utterance is not None:
        moods = frozenset({_mood_of(utterance)})
    elif modal:
        moods = frozenset({QUESTION, ORDER, TIME})
    elif words and words[0].type == "_AND":
        moods = frozenset({QUESTION})
    elif addressee is not None:
        rest = [t for t in words[2:] if t.type != "COMMA"]
        verb = str(rest[0]).lower() if rest else ""
        moods = frozenset({QUESTION if _close(verb, _ASKING_VERBS) else ORDER})
    elif first == "do" and "?" not in clean:
        moods = frozenset({QUESTION, ORDER})  # "Do agents ... ?" asks, "Do it." orders
    elif _close(first, _QUESTION_WORDS):
        moods = frozenset({QUESTION})
    elif _close(first, _TIME_WORDS):
        moods = frozenset({TIME})
    elif _close(first, _CONVERSATION_WORDS):
        moods = frozenset({CONVERSATION})
    else:
        moods = frozenset({QUESTION, ORDER, CONVERSATION})
    asked = "?" in clean or modal or moods == {QUESTION}
    named = tuple(sorted(entities, key=repr))
    return Features(polarity, named, addressee, moods, asked, frozenset(acts))


def keeps_meaning(said: Features, suggested: Features) -> bool:
    """Whether a suggestion (``suggested``, of a sentence that parses) keeps the
    meaning of what was said: the same polarity, asked as a question or not alike,
    a mood ``said`` may have, no act ``said`` does not name, and the same names:
    where ``said`` has a kind without a number, the suggestion may give it one
    (``Where is agent?``: ``Where is agent 3?``), or a number without a kind, a
    kind; a UATM may be put in as the addressee of a sentence that named none
    (a report goes to the manager's UATM; an agent is never put in); a kind
    without a number in the suggestion names nothing (``Next step``)."""
    if said.polarity != suggested.polarity or said.asked != suggested.asked:
        return False
    if not suggested.moods <= said.moods or not suggested.acts <= said.acts:
        return False
    if "expect" in said.acts and "expect" not in suggested.acts:
        return False  # advice is never made a clearance or an order
    need = Counter(said.entities)
    have = Counter(e for e in suggested.entities if e[1] is not None)
    common = need & have
    need, have = need - common, have - common
    for entity in [e for e in need if e[0] is not None and e[1] is None]:
        filled = sum(n for e, n in have.items() if e[0] == entity[0])
        need[entity] = min(need[entity], filled)  # a kind left without a number: optional
    # a UATM put in as the addressee, not an agent: which agent is the order
    if (
        suggested.addressee is not None
        and said.addressee is None
        and suggested.addressee[0] == "uatm"
        and suggested.addressee in have
        and not any(k == "uatm" for k, _ in said.entities)
    ):
        have[suggested.addressee] -= 1
    for (kind, number), count in list(need.items()):
        for _ in range(count):
            match = next(
                (
                    e
                    for e, n in have.items()
                    if n > 0
                    and (kind is None or e[0] == kind)
                    and (number is None or e[1] == number)
                ),
                None,
            )
            if match is None:
                return False
            have[match] -= 1
            need[(kind, number)] -= 1
    return not +have and not +need


_STOP_WORDS = frozenset(
    ["a", "an", "the", "of", "to", "by", "is", "are", "at", "in", "for", "and", "or", "it", "its"]
)


def _stems(sentence: str) -> set[str]:
    """The words of a sentence but the smallest, each cut to its first four letters
    (``covered``, ``covers``, ``coverage``: ``cove``; ``lands``, ``land``: ``land``)."""
    return {w[:4] for w in re.findall(r"[a-z]+", sentence.lower()) if w not in _STOP_WORDS}


@cache
def _topic_words() -> dict[str, set[str]]:
    """The words (``_stems``) of each topic's examples, descriptions and rules
    (the keywords of the rules its forms stand above), and its name."""
    grammar = grammar_path().read_text(encoding="utf-8")
    keywords: dict[str, set[str]] = {}  # the keywords of each rule's definition
    for rule, body in re.findall(r"(?ms)^\??([a-z_][a-z0-9_]*)\s*:(.*?)(?=^\S|\Z)", grammar):
        keywords[rule] = _stems(" ".join(re.findall(r'"([A-Za-z-]+)"i', body)))
    words: dict[str, set[str]] = {}
    for form in forms():
        if form.topic:
            found = words.setdefault(form.topic, {form.topic[:4]})
            found |= _stems(form.example) | _stems(form.description)
            found |= keywords.get(form.rule, set())
    return words


def help_for(text: str) -> str:
    """``Help <topic>`` for the topic whose forms share most words with ``text``
    (examples, descriptions and the topic's name; a word counts 1/n when n
    topics have it, so that "hold" says more than "UATM"), or ``Help`` when
    none shares a word."""
    said = _stems(text)
    topics = _topic_words()
    spread = Counter(w for words in topics.values() for w in words)
    scores = {t: sum(1 / spread[w] for w in said & words) for t, words in topics.items()}
    best = max(scores.items(), key=lambda item: item[1], default=("", 0.0))
    return f"Help {best[0]}" if best[1] > 0 else "Help"
