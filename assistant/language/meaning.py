"""What a sentence means, for suggestions that keep it: ``features``, ``keeps_meaning``.

A suggestion keeps the meaning when it has the ``features`` of the sentence
said (``keeps_meaning``): as many negations (``not``, ``n't``, ``un-``), the
same names (agents, vertiports, UATMs, steps, waypoints; a number may only fill
a name left without one), the same mood (question, order, time command,
conversation), asked as a question or not alike, and no act the sentence did
not name (``hold``, ``run``, ...).  ``help_for(text)`` is the ``Help`` of the
topic ``text`` seems to be about.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Collection
from dataclasses import dataclass
from functools import cache, lru_cache

from lark import Token
from rapidfuzz.distance import DamerauLevenshtein

from assistant.core.resources import grammar_path
from assistant.language.clauses import (
    Acknowledge,
    Confirm,
    DoIt,
    Help,
    Identify,
    NextStep,
    RunTo,
    RunUntilLands,
    SayAgain,
    Undo,
    Utterance,
)
from assistant.language.grammar import (
    _NUMBER_WORDS,
    NUMBER_KIND,
    _keywords,
    forms,
    normalized,
)
from assistant.language.understand import _Failure, _tokens, _understand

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
