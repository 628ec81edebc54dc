"""The closest sentence the parser takes, for an error's suggestion (``_suggest``).

A search over the parser's states (``grammar.advance``): a word replaced by a
close keyword, a missing word put in, a stray word left out, each at a cost
(``_DELETE``, ``_CUT``, ``_INSERT``), cheapest first, at most ``_MAX_EDITS``
edits.  A sentence found is taken only when it keeps the meaning
(``meaning.keeps_meaning``); else the suggestion is ``Help <topic>``.  Keyword
typos are measured with rapidfuzz (Levenshtein, and Damerau-Levenshtein for a
swap of two letters).  ``names`` (the scenario's) fill a number a sentence left
without one.
"""

from __future__ import annotations

import heapq
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache, lru_cache

from lark import Token
from lark.lexer import PatternStr
from rapidfuzz.distance import DamerauLevenshtein, Levenshtein

from assistant.language.grammar import (
    _LOOKALIKES,
    _NUMBER_WORDS,
    _SYNONYMS,
    EXAMPLES,
    NUMBER_KIND,
    Names,
    State,
    _keywords,
    accepted,
    advance,
    default_number,
    lenient_terminals,
    parser,
    spelling,
)
from assistant.language.meaning import features, help_for, keeps_meaning
from assistant.language.understand import (
    _ADDRESSEES,
    _REPAIRABLE,
    _Failure,
    _syntax_failure,
    _understood,
)

_PUNCTUATION = {",", ";", ".", "?", "!", "'s"}


_REPAIRABLE_TOKENS = 80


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
