"""The parse stage: the manager's sentence in, an ``Utterance`` out.

``parse(text)`` reads one sentence of the controlled English in
``grammar/manager.lark`` with lark's LALR parser and builds the frozen
dataclasses of ``assistant.language``.  Anything it does not understand raises
an ``InputError`` (never another exception) that says where (the 1-based
column of the first word not understood), what could have come there, spelled
as a manager types it (``"agent"``, ``"UATM"``, ``"vp<number>"``, ``"a
number"``, ``"?"``), and a whole sentence that would have been understood.

``EXAMPLES`` holds one sentence per sentence form; each parses.  ``parser()``
is the one LALR parser, built once; ``words_for()`` spells its terminals as
words (for completion and help).

Every clause carries the ``Span`` of its own words: offsets into the original
text.  Before lexing, a few look-alike characters are replaced one for one
(no-break and other Unicode spaces by a space, typographic apostrophes by
``'``), so offsets are those of the original text.  The column of an error is
the character offset plus one, counting a line break as one character.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from functools import cache
from typing import Any

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import (
    LarkError,
    UnexpectedInput,
    UnexpectedToken,
    VisitError,
)
from lark.lark import PostLex
from lark.lexer import PatternStr
from lark.parsers.lalr_interactive_parser import InteractiveParser
from lark.tree import Meta

from .errors import InputError
from .language import (
    Addressee,
    AgentRef,
    AskCovered,
    AskRoute,
    AskWhere,
    ChangeRoute,
    Clause,
    DetourRoute,
    DetourVia,
    Identify,
    ReportCongested,
    Span,
    UatmRef,
    Utterance,
    WhyCovered,
    WhyLast,
    WhyReached,
    WhyRelayed,
    WhyRerouted,
)
from .resources import grammar_path

__all__ = ["EXAMPLES", "MAX_ID", "MAX_LENGTH", "build_parser", "parse", "parser", "words_for"]

#: One sentence per sentence form, in the order a ``Help`` command shows them.
EXAMPLES: tuple[str, ...] = (
    "This is the manager of vp3.",
    "Which agents are covered by UATM 1?",
    "Which agents heading to vp3 are not covered by UATM 1?",
    "Where is agent 3?",
    "What is the route of agent 3?",
    "UATM 1, the corridor from vp2 to vp3 is congested.",
    "UATM 1, detour all agents heading to vp3 via vp7.",
    "UATM 1, detour all agents heading to vp3 via vp1, vp2, vp7, vp3.",
    "UATM 1, the corridor from vp2 to vp3 is congested; detour all agents heading to vp3 via vp7.",
    "Agent 3, change your route to vp1, vp2, vp7, vp3.",
    "Why was agent 3 rerouted?",
    "Why was agent 8 not rerouted?",
    "Why is agent 2 covered by UATM 1?",
    "Why is agent 3 not covered by UATM 1?",
    "Why did UATM 2 relay the new route to agent 3?",
    "Why did UATM 1 reach agent 1?",
    "Why did UATM 1 not reach agent 10?",
    "Why was agent 3 rerouted in detail?",
    "Why?",
)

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

# Words a manager may use for ours; the error says which word to say instead.
_SYNONYMS = {"drone": "agent", "drones": "agents", "uav": "agent", "uavs": "agents"}

# Terminals spelled as words; string keywords are spelled by their own text.
_SPELLING = {
    "INT": "a number",
    "VP": "vp<number>",
    "VERTIPORT": "vp<number>",
    "_PLEASE": "please",
    "_AND": "and",
    "$END": "the end of the sentence",
}
_END_MARKS = (".", "?", "!", "the end of the sentence")
_SHOWN = 30  # characters of a word quoted in a message
_REPAIRABLE = 1_000  # longer sentences get no repaired suggestion
_COMPARED_WORDS = 60  # words compared with the examples
_WORDS_RE = re.compile(r"[a-z]+|[0-9]+|[^\sa-z0-9]", re.IGNORECASE | re.ASCII)


class _KeepWords(PostLex):
    """Keeps WORD in the lexer although no rule uses it (see the grammar)."""

    always_accept = ("WORD",)

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        return stream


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
    """The parser, built once."""
    return build_parser()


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


# --- Building the dataclasses ------------------------------------------------------


class _BadNumber(Exception):
    """A number that is no id; raised inside the transformer."""

    def __init__(self, token: Token, message: str) -> None:
        super().__init__(message)
        self.token = token
        self.message = message


def _span(meta: Meta) -> Span:
    return Span(meta.start_pos, meta.end_pos)


def _id(token: Token) -> int:
    """The id a number token spells; checks its size before converting it."""
    digits = str(token).lstrip("0")
    if len(digits) > len(str(MAX_ID)) or (digits and int(digits) > MAX_ID):
        shown = str(token) if len(token) <= 20 else f"{token[:12]}... ({len(token)} digits)"
        raise _BadNumber(token, f"the number {shown} is too large: ids go up to {MAX_ID}")
    if not digits:
        raise _BadNumber(token, f"{token} is not an id: ids start at 1")
    return int(digits)


@v_args(inline=True, meta=True)
class _Build(Transformer[Token, Utterance]):
    """Parse tree to ``Utterance``: one method per rule of the grammar."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text

    def start(self, meta: Meta, sentence: Any) -> Utterance:
        if isinstance(sentence, tuple):
            addressee, clauses = sentence
            return Utterance(self.text, addressee, clauses)
        return Utterance(self.text, None, (sentence,))

    # names and numbers
    def agent(self, meta: Meta, number: Token) -> int:
        return _id(number)

    def uatm(self, meta: Meta, number: Token) -> int:
        return _id(number)

    def vp(self, meta: Meta, number: Token) -> int:
        return _id(number)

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

    def ask_where(self, meta: Meta, agent: int) -> AskWhere:
        return AskWhere(agent, _span(meta))

    def ask_route(self, meta: Meta, agent: int) -> AskRoute:
        return AskRoute(agent, _span(meta))

    # why questions
    def why_rerouted(
        self, meta: Meta, agent: int, negation: Token | None, detail: bool | None
    ) -> WhyRerouted:
        return WhyRerouted(agent, negation is not None, bool(detail), _span(meta))

    def why_covered(
        self, meta: Meta, agent: int, negation: Token | None, uatm: int, detail: bool | None
    ) -> WhyCovered:
        return WhyCovered(agent, uatm, negation is not None, bool(detail), _span(meta))

    def why_relayed(self, meta: Meta, uatm: int, agent: int, detail: bool | None) -> WhyRelayed:
        return WhyRelayed(uatm, agent, bool(detail), _span(meta))

    def why_reached(
        self, meta: Meta, uatm: int, negation: Token | None, agent: int, detail: bool | None
    ) -> WhyReached:
        return WhyReached(uatm, agent, negation is not None, bool(detail), _span(meta))

    def why_last(self, meta: Meta, detail: bool | None) -> WhyLast:
        return WhyLast(bool(detail), _span(meta))

    # reports and orders
    def to_uatm(
        self, meta: Meta, uatm: int, *clauses: Clause
    ) -> tuple[Addressee, tuple[Clause, ...]]:
        return UatmRef(uatm), clauses

    def to_agent(
        self, meta: Meta, agent: int, *clauses: Clause
    ) -> tuple[Addressee, tuple[Clause, ...]]:
        return AgentRef(agent), clauses

    def report_congested(self, meta: Meta, frm: int, to: int) -> ReportCongested:
        return ReportCongested(frm, to, _span(meta))

    def detour(self, meta: Meta, target: int, via: int, *more: int) -> DetourVia | DetourRoute:
        if more:
            return DetourRoute(target, (via, *more), _span(meta))
        return DetourVia(target, via, _span(meta))

    def change_route(self, meta: Meta, route: tuple[int, ...]) -> ChangeRoute:
        return ChangeRoute(route, _span(meta))


# --- Parsing and errors ----------------------------------------------------------------


class _Failure(Exception):
    """Why a sentence was not understood, before a suggestion is looked for."""

    def __init__(
        self,
        message: str,
        column: int,
        expected: tuple[str, ...] = (),
        word: tuple[int, int] | None = None,
        lark_error: UnexpectedInput | None = None,
        accepts: frozenset[str] = frozenset(),
    ) -> None:
        super().__init__(message)
        self.message = message
        self.column = column
        self.expected = expected
        self.word = word  # offsets of the word not understood
        self.lark_error = lark_error
        self.accepts = accepts


def _quoted(word: str) -> str:
    if len(word) > _SHOWN:
        word = word[:_SHOWN] + "..."
    shown = "".join(c if c.isprintable() else repr(c)[1:-1] for c in word)
    return f'"{shown}"'


def _word_at(text: str, pos: int) -> tuple[int, int]:
    """Offsets of the run of non-space characters that starts at ``pos``."""
    end = pos
    while end < len(text) and end - pos < _REPAIRABLE and not text[end].isspace():
        end += 1
    return pos, max(end, pos + 1)


def _next_number(text: str, pos: int) -> str:
    match = re.match(r"\s*([0-9]{1,10})(?![0-9])", text[pos : pos + 40])
    return match.group(1) if match else "3"


def _accepts(interactive: InteractiveParser) -> frozenset[str]:
    """The terminals that can come next (lark's ``accepts`` is untyped)."""
    accepted: set[str] = interactive.accepts()  # type: ignore[no-untyped-call]
    return frozenset(accepted)


def _syntax_failure(text: str, error: UnexpectedInput) -> _Failure:
    try:
        accepts = _accepts(error.interactive_parser)
    except (AttributeError, LarkError):
        accepts = frozenset()
    expected = words_for(accepts)
    if isinstance(error, UnexpectedToken) and error.token.type == "$END":
        column = len(text.rstrip()) + 1
        return _Failure("the sentence ends too early", column, expected, None, error, accepts)
    if isinstance(error, UnexpectedToken):
        start = error.token.start_pos or 0
        end = error.token.end_pos or start + len(error.token)
        if error.token.type == "WORD":  # and the look-alike letters glued to it
            while end < len(text) and end - start < _REPAIRABLE and text[end].isalpha():
                end += 1
        word = (start, end)
    else:
        start = error.pos_in_stream or 0
        word = _word_at(text, start)
    said = text[word[0] : word[1]]
    message = f"I did not understand {_quoted(said)} here"
    synonym = _SYNONYMS.get(said.lower())
    if synonym is not None:
        number = _next_number(text, word[1]) if synonym == "agent" else ""
        instead = f"{synonym} {number}".strip()
        message = f'{message}: say "{instead}" (drones are agents here)'
    return _Failure(message, start + 1, expected, word, error, accepts)


def _understand(text: str) -> Utterance:
    """Parse without looking for suggestions; raises ``_Failure``."""
    if len(text) > MAX_LENGTH:
        raise _Failure(
            f"the sentence is too long ({len(text)} characters; at most {MAX_LENGTH})",
            MAX_LENGTH + 1,
        )
    clean = text.translate(_LOOKALIKES)
    if not clean.strip():
        raise _Failure(
            "the sentence is empty", 1, words_for(_accepts(parser().parse_interactive("")))
        )
    try:
        tree = parser().parse(clean)
    except UnexpectedInput as error:
        raise _syntax_failure(clean, error) from None
    except LarkError as error:  # not raised by lark's LALR parser for text, but never leak
        raise _Failure(f"I did not understand this sentence ({error})", 1) from None
    try:
        return _Build(text).transform(tree)
    except VisitError as error:
        if isinstance(error.orig_exc, _BadNumber):
            token = error.orig_exc.token
            start = token.start_pos or 0
            word = (start, token.end_pos or start + len(token))
            raise _Failure(error.orig_exc.message, start + 1, ("a number",), word) from None
        raise


def _understood(text: str) -> bool:
    try:
        _understand(text)
    except _Failure:
        return False
    return True


def parse(text: str) -> Utterance:
    """The meaning of one sentence; ``InputError`` if it is not understood."""
    try:
        return _understand(text)
    except _Failure as failure:
        raise InputError(
            failure.message, failure.column, failure.expected, _suggest(text, failure)
        ) from None


# --- Suggestions -------------------------------------------------------------------------


def _distance(a: Iterable[Any], b: Iterable[Any]) -> int:
    """Levenshtein distance between two sequences (of characters or of words)."""
    first, second = list(a), list(b)
    previous = list(range(len(second) + 1))
    for i, x in enumerate(first, 1):
        current = [i]
        for j, y in enumerate(second, 1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (x != y)))
        previous = current
    return previous[-1]


def _spelled_like(keyword: str, said: str) -> str:
    if keyword.islower() and said[:1].isupper():
        return keyword.capitalize()
    return keyword


def _repairs(text: str, failure: _Failure) -> Iterator[str]:
    """Sentences that differ from ``text`` in the word not understood."""
    if failure.word is None:
        return
    start, end = failure.word
    said = text[start:end]
    before, after = text[:start], text[end:]
    synonym = _SYNONYMS.get(said.lower())
    if synonym is not None:
        yield before + _spelled_like(synonym, said) + after
    keywords = {w for w in words_for(failure.accepts) if w.isalpha()}
    close = sorted((_distance(said.lower(), k.lower()), k) for k in keywords)
    for distance, keyword in close:
        if distance <= max(1, len(said) // 3):
            yield before + _spelled_like(keyword, said) + after
    yield (before.rstrip() + " " + after.lstrip()).strip()


@cache
def _malformed_examples() -> dict[str, tuple[str, ...]]:
    """For each example, the example cut before each of its words, then a stray word.

    ``UnexpectedInput.match_examples`` finds an example whose cut fails in the
    parser state the manager's sentence failed in: the form they were saying.
    """
    table = {}
    for example in EXAMPLES:
        starts = [token.start_pos or 0 for token in parser().lex(example)]
        table[example] = tuple(example[:start] + " xyzzy" for start in starts)
    return table


def _words(text: str) -> list[str]:
    return [w.lower() for w in _WORDS_RE.findall(text[:_REPAIRABLE])][:_COMPARED_WORDS]


def _by_closeness(text: str) -> list[str]:
    """The examples, closest to ``text`` first (edit distance over words)."""
    said = _words(text)
    return sorted(EXAMPLES, key=lambda example: _distance(said, _words(example)))


@cache
def _cut_failure(cut: str) -> tuple[UnexpectedToken | None, frozenset[str]]:
    """How the parser fails on a cut example (worked out once per cut)."""
    try:
        parser().parse(cut)
    except UnexpectedToken as failed:
        return failed, _accepts(failed.interactive_parser)
    return None, frozenset()


def _form_of(error: UnexpectedInput, accepts: frozenset[str], examples: list[str]) -> str | None:
    """The example whose form the sentence failed in, by ``match_examples``.

    A cut counts only where the parser could go on with the same terminals as
    in the sentence (lark's own ``use_accepts`` check logs with a format that
    fails on LALR parser states, so ``parse_cut`` does it).
    """

    def parse_cut(cut: str) -> Tree[Token]:
        failed, cut_accepts = _cut_failure(cut)
        if failed is not None and cut_accepts == accepts:
            raise failed.with_traceback(None)
        return Tree("elsewhere", [])

    malformed = _malformed_examples()
    try:
        return error.match_examples(
            parse_cut, [(example, malformed[example]) for example in examples], use_accepts=False
        )
    except (LarkError, AssertionError):
        return None


def _suggest(text: str, failure: _Failure) -> str:
    """A whole sentence that would be understood, as close to ``text`` as found."""
    if not text.strip():
        return EXAMPLES[0]
    closest = _by_closeness(text)
    if len(text) <= _REPAIRABLE:
        clean = text.translate(_LOOKALIKES)
        for repaired in _repairs(clean, failure):
            if repaired != clean and _understood(repaired):
                return repaired
        if failure.lark_error is not None:
            form = _form_of(failure.lark_error, failure.accepts, closest)
            if form is not None:
                return form
    return closest[0]
