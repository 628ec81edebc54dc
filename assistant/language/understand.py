"""A sentence understood (``_understand``), or where and why it is not (``_Failure``).

A sentence is lexed (``_tokens``: words the lexer does not know become tokens
too, so that an error can name them), parsed with the one LALR parser and
built (``build``).  When it is not understood, the failure says where (the
1-based column of the first word not understood: the character offset plus one,
counting a line break as one character), what could have come there, spelled as
a manager types it (``"agent"``, ``"UATM"``, ``"vp<number>"``, ``"a number"``,
``"?"``), and a hint for a common near-miss (``_hint``: an order said to the wrong
addressee, a word managers use for a keyword, a decimal number, ...).

An ``Utterance`` is ``asked`` when it ends in ``?`` or opens with ``what if``,
``can`` or ``will``: the session then does nothing it says
(``statement_of(text)`` is the statement that would).  ``Utterance.correction``:
said after ``correction,`` (it replaces the order read back).
"""

from __future__ import annotations

import re
from functools import lru_cache

from lark import Token
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, VisitError

from assistant.language.build import _BadNumber, _Build
from assistant.language.clauses import (
    Utterance,
)
from assistant.language.grammar import (
    _LOOKALIKES,
    _SYNONYMS,
    MAX_LENGTH,
    State,
    accepted,
    advance,
    initial_state,
    lenient_terminals,
    lex,
    normalized,
    parser,
    run_terminals,
    spelling,
    words_for,
)

_END_RE = re.compile(r"[.?!\s]*$")  # the marks that end a sentence


_SHOWN = 30  # characters of a word quoted in a message
_REPAIRABLE = 1_000  # longer sentences get no repaired suggestion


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
