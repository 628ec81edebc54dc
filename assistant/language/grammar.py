"""The grammar of the manager's language and its one LALR parser.

``forms()`` reads the sentence forms from the grammar: each ``//? description |
example`` comment above a rule (``EXAMPLES`` holds their examples, in order),
under the topic of the ``//# topic`` line above it (``topics()``).
``parser()`` is the one LALR parser, built once (and kept on disk:
``kept_parser``); ``words_for()`` spells its terminals as words, as a manager
types them.  ``initial_state()``, ``advance()`` and ``accepted()`` run its parse
table on states alone (no tree), cached, for completion and repairs.

The grammar is lenient: a lexicon of the ways managers say a thing (plain
English, ATC phraseology, corridors named every way, spoken numbers, the
callsign last), all alternatives of its rules.  Those lenient words
(``lenient_terminals()``) are understood but never written: a suggestion, the
words expected at an error and completion keep to the canonical forms.

Before lexing, a few look-alike characters are replaced one for one
(``normalized``: no-break and other Unicode spaces by a space, typographic
apostrophes by ``'``), so offsets are those of the original text.  ``wasn't``
and the like are read as ``was`` and NOT (the terminal CONTRACTION, split after
lexing by the post-lexer, ``_KeepWords``).
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any

from lark import Lark, Token
from lark.lark import PostLex
from lark.lexer import LexerThread, PatternStr
from lark.parsers.lalr_analysis import Shift

from assistant.core import cache as core_cache
from assistant.core.resources import grammar_path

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


def run_terminals(state: State, terminals: Iterable[str]) -> State | None:
    """The parser state after feeding ``terminals``; ``None`` if one is not accepted."""
    for terminal in terminals:
        after = advance(state, terminal)
        if after is None:
            return None
        state = after
    return state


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
