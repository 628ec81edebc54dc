"""Input help for the chat: tab completion and grey hints of the next words.

Both come from the grammar: the words typed so far are lexed and run through
the LALR parse table (``assistant.language.parse.advance``), and the terminals the parser
accepts next (``accepted``, what lark's ``InteractiveParser.accepts()`` says)
are spelled as a manager types them (``which``, ``UATM``, ``vp3``).  A number
is offered only as the scenario's own names: after ``agent`` its agents, after
``UATM`` its UATMs, after ``vp`` its vertiports (the first ``LISTED_NAMES`` of
those that start with what is typed).  Only the canonical words are
offered: the lenient surface of the lexicon (``drones``, ``port 2``, spoken
numbers, a callsign last: ``assistant.language.parse.lenient_terminals``) is understood
but never proposed, so what completion writes is the README's form.

``SentenceCompleter`` is a prompt_toolkit ``Completer``; ``NextWordsSuggest``
an ``AutoSuggest`` that shows, in grey, the words that must come next (as long
as only one can).  Both are fast enough to run on every keystroke: the states
of the parse table and the prefixes seen are cached, so a keystroke costs a
lexer run over the line and a few dictionary look-ups
(``benchmarks/completion.py`` measures it).
"""

from __future__ import annotations

import re
from bisect import bisect_left
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from functools import lru_cache

from lark.exceptions import LarkError
from prompt_toolkit.auto_suggest import AutoSuggest, Suggestion
from prompt_toolkit.buffer import Buffer
from prompt_toolkit.completion import CompleteEvent, Completer, Completion
from prompt_toolkit.document import Document

from assistant.language.grammar import (
    NUMBER_KIND,
    Names,
    State,
    accepted,
    advance,
    initial_state,
    lenient_terminals,
    lex,
    normalized,
    run_terminals,
    spelling,
)

__all__ = ["Candidate", "NextWordsSuggest", "SentenceCompleter", "candidates", "hint"]

# The word being typed: letters, digits and hyphens, or an apostrophe and letters.
_PARTIAL = re.compile(r"(?:[A-Za-z0-9]+(?:-[A-Za-z]*)*|'[A-Za-z]*)$")
# Terminals never offered: optional words and marks that go anywhere.
_OPTIONAL = frozenset({"_PLEASE", "_AND", "DOT", "QMARK", "BANG", "$END", "SEMICOLON"})
_NO_SPACE_BEFORE = {",", ";", ".", "?", "!", "'s"}
_HINT_WORDS = 8  # at most this many words in a grey hint
#: At most this many of the scenario's names are listed at once, the smallest
#: first (``agent 1`` lists 1, 10, 11, ...): a menu of 10,000 agents helps nobody,
#: and building it cost more than a keystroke may (``benchmarks/parse.py``).
LISTED_NAMES = 100
_META = {"agent": "agent", "uatm": "UATM", "vp": "vertiport", "step": "step"}


@dataclass(frozen=True)
class Candidate:
    """A word that can come next: its text, the terminals it is, and a short label."""

    text: str
    terminals: tuple[str, ...]
    meta: str = ""


@lru_cache(maxsize=4_096)
def _state_after(prefix: str) -> tuple[State, str, int] | None:
    """The parser's state after the words of ``prefix``, the last terminal, and the
    number of tokens; None when the lexer or the parser refuses them."""
    state = initial_state()
    last = ""
    count = 0
    try:
        for token in lex(normalized(prefix)):
            after = advance(state, token.type)
            if after is None:
                return None
            state, last, count = after, token.type, count + 1
    except LarkError:
        return None
    return state, last, count


@lru_cache(maxsize=4_096)
def _candidates(state: State, last: str, at_start: bool, names: Names) -> tuple[Candidate, ...]:
    words: list[Candidate] = []
    numbers: list[Candidate] = []
    for terminal in sorted(accepted(state) - _OPTIONAL - lenient_terminals()):
        if terminal == "INT":
            kind = NUMBER_KIND.get(last, "")
            label = _META.get(kind, kind)
            numbers += [Candidate(str(n), ("INT",), label) for n in sorted(names.of_kind(kind))]
            continue
        if terminal == "VP":
            for n in sorted(names.vertiports):
                numbers.append(Candidate(f"vp{n}", ("VP", "INT"), "vertiport"))
            if not names.vertiports:
                words.append(Candidate("vp", ("VP",)))
            continue
        text = spelling(terminal)
        if text is None or not (text[:1].isalpha() or text == "'s"):
            continue
        if at_start and text.islower():
            text = text.capitalize()
        words.append(Candidate(text, (terminal,)))
    if at_start and "_AND" in accepted(state):
        words.append(Candidate("And", ("_AND",)))
    words.sort(key=lambda c: c.text.lower())
    return (*words, *numbers)


def candidates(text: str, names: Names) -> tuple[str, tuple[Candidate, ...]]:
    """The word being typed at the end of ``text`` and the words it can become
    (all the next words when it is empty), as a manager types them."""
    match = _PARTIAL.search(text)
    partial = match.group(0) if match else ""
    found = _state_after(text[: len(text) - len(partial)])
    if found is None:
        return partial, ()
    state, last, count = found
    every = _candidates(state, last, count == 0, names)
    # the words come first in ``every``, then the names: all words, the first names
    listed = _word_count(state, last, count == 0, names) + LISTED_NAMES
    if not partial:
        return partial, every[:listed]
    keys, order = _by_text(state, last, count == 0, names)
    lowered = partial.lower()
    # the words that start so: a range of the sorted texts, in the order of ``every``
    start, end = bisect_left(keys, lowered), bisect_left(keys, lowered + "\U0010ffff")
    matching = [every[i] for i in sorted(order[start:end])[:listed]]
    return partial, tuple(_cased_like(c, partial) for c in matching)


@lru_cache(maxsize=4_096)
def _word_count(state: State, last: str, at_start: bool, names: Names) -> int:
    """How many of ``_candidates`` are words, not names (they come first)."""
    every = _candidates(state, last, at_start, names)
    return sum(1 for c in every if "INT" not in c.terminals)


@lru_cache(maxsize=4_096)
def _by_text(state: State, last: str, at_start: bool, names: Names) -> tuple[list[str], list[int]]:
    """The candidates' texts in lower case, sorted, and the index of each in
    ``_candidates``: a prefix is then found by bisection, not by a look at every
    name (10,000 agents: ``benchmarks/parse.py``)."""
    every = _candidates(state, last, at_start, names)
    ranked = sorted(range(len(every)), key=lambda i: every[i].text.lower())
    return [every[i].text.lower() for i in ranked], ranked


def _cased_like(candidate: Candidate, partial: str) -> Candidate:
    """``wh`` completes to ``where``, ``Wh`` to ``Where``; ``UATM`` stays."""
    text = candidate.text
    if not text[:1].isalpha():
        return candidate
    if text[1:] == text[1:].lower():
        first = text[0].upper() if partial[0].isupper() else text[0].lower()
        text = first + text[1:]
    return Candidate(text, candidate.terminals, candidate.meta)


def _only_next(state: State, last: str, names: Names) -> Candidate | None:
    """The one word that must come next: None when the sentence may end here, or
    when more than one word (or more than one name) can come."""
    accepts = accepted(state)
    if "$END" in accepts:
        return None
    meaningful = accepts - _OPTIONAL - lenient_terminals()
    if meaningful == {"COMMA"}:
        return Candidate(",", ("COMMA",))
    choices = _candidates(state, last, False, names)
    return choices[0] if len(meaningful) == 1 and len(choices) == 1 else None


def hint(text: str, names: Names) -> str:
    """The grey hint after ``text``: the rest of the word being typed, if only one
    word fits, then the words that must follow, as long as only one can."""
    partial, found = candidates(text, names)
    prefix = _state_after(text[: len(text) - len(partial)])
    if prefix is None:
        return ""
    state: State | None
    state, last, _ = prefix
    out = ""
    if partial:
        if len(found) != 1:
            return ""
        out = found[0].text[len(partial) :]
        state = run_terminals(state, found[0].terminals)
        last = found[0].terminals[-1]
    spaced = bool(partial) or not (text == "" or text[-1:].isspace())
    for _ in range(_HINT_WORDS):
        if state is None:
            break
        word = _only_next(state, last, names)
        if word is None:
            break
        gap = " " if spaced and word.text not in _NO_SPACE_BEFORE else ""
        out += gap + word.text
        spaced = True
        state = run_terminals(state, word.terminals)
        last = word.terminals[-1]
    return out


class SentenceCompleter(Completer):
    """Tab completion of the manager's sentences, with the scenario's own names."""

    def __init__(
        self,
        agents: Collection[int] = (),
        vertiports: Collection[int] = (),
        uatms: Collection[int] = (),
        steps: Collection[int] = (),
    ) -> None:
        self.names = Names.of(agents, vertiports, uatms, steps)

    def get_completions(
        self, document: Document, complete_event: CompleteEvent
    ) -> Iterator[Completion]:
        partial, found = candidates(document.text_before_cursor, self.names)
        for candidate in found:
            yield Completion(
                candidate.text,
                start_position=-len(partial),
                display_meta=candidate.meta or None,
            )


class NextWordsSuggest(AutoSuggest):
    """The grey inline hint of the next words (``Right`` or ``Ctrl-E`` takes it)."""

    def __init__(self, names: Names) -> None:
        self.names = names

    @classmethod
    def like(cls, completer: SentenceCompleter) -> NextWordsSuggest:
        """The hint for the names a completer knows."""
        return cls(completer.names)

    def get_suggestion(self, buffer: Buffer, document: Document) -> Suggestion | None:
        if not document.is_cursor_at_the_end:
            return None
        text = hint(document.text, self.names)
        return Suggestion(text) if text else None
