"""The natural corpus: what managers type, and what it must mean.

``tests/corpus/natural.txt`` holds utterances written as managers write them
(plain English, ATC phraseology, corridors named every way, spoken numbers, the
callsign last), each with the canonical sentence (a README form) whose parse it
must equal, spans left out.  ``tests/corpus/natural_near.txt`` holds near-misses
(typos and slips of the keywords): each must be refused with a suggestion that
keeps the meaning of what was said (``features``, issue "Never do what the
manager did not mean") and means the canonical sentence given, or is the
``Help`` given.  That no sentence has two trees, hence two meanings, is a
property of the grammar, checked once for every sentence: its LALR(1) table
has no conflict (``tests/test_parse.py``).
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from assistant.core.errors import InputError
from assistant.dialogue.kinds import ACTING_CLAUSES
from assistant.language.clauses import Clause, Utterance
from assistant.language.parse import EXAMPLES, features, keeps_meaning, parse

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "corpus"
_HELP = re.compile(r"Help( [a-z]+)?")


def _pairs(name: str, separator: str) -> list[tuple[int, str, str]]:
    """(line, utterance, expected) of a corpus file."""
    found = []
    lines = (CORPUS / name).read_text(encoding="utf-8").splitlines()
    for number, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        said, sep, expected = line.partition(separator)
        assert sep, f"{name}:{number}: no {separator!r}: {line!r}"
        found.append((number, said, expected))
    return found


VALID = _pairs("natural.txt", " => ")
NEAR = _pairs("natural_near.txt", " ?> ")


def _clause(clause: Clause) -> str:
    fields = [f for f in dataclasses.fields(clause) if f.name != "span"]
    return f"{type(clause).__name__}({', '.join(repr(getattr(clause, f.name)) for f in fields)})"


def meaning(utterance: Utterance) -> tuple[object, ...]:
    """What an utterance means: everything but its text and spans (and whether a
    question was asked with a "?": it is a question either way; an order or a
    time command asked is not given, so there it counts)."""
    acting = any(isinstance(c, ACTING_CLAUSES) for c in utterance.clauses)
    return (
        utterance.addressee,
        tuple(_clause(c) for c in utterance.clauses),
        utterance.asked and acting,
        utterance.correction,
    )


def _readme_examples() -> set[str]:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    return set(EXAMPLES) | set(re.findall(r"`([^`\n]+)`", readme))


def test_the_corpus_is_large() -> None:
    assert len(VALID) + len(NEAR) >= 600
    assert len(NEAR) >= 150
    said = [s for _, s, _ in VALID + NEAR]
    assert len(set(said)) == len(said), "an utterance twice"


def test_no_utterance_is_a_readme_example() -> None:
    examples = _readme_examples()
    assert [s for _, s, _ in VALID + NEAR if s.strip() in examples] == []


@pytest.mark.parametrize(
    ("said", "canonical"), [(s, c) for _, s, c in VALID], ids=[f"{n}: {s}" for n, s, _ in VALID]
)
def test_natural_utterance_means_its_canonical_sentence(said: str, canonical: str) -> None:
    assert meaning(parse(said)) == meaning(parse(canonical))


@pytest.mark.parametrize(
    ("said", "expected"), [(s, c) for _, s, c in NEAR], ids=[f"{n}: {s}" for n, s, _ in NEAR]
)
def test_near_miss_gets_a_hint_that_keeps_the_meaning(said: str, expected: str) -> None:
    with pytest.raises(InputError) as caught:
        parse(said)
    suggestion = caught.value.suggestion
    if _HELP.fullmatch(expected):
        assert suggestion == expected
        return
    assert keeps_meaning(features(said), features(suggestion)), suggestion
    assert meaning(parse(suggestion)) == meaning(parse(expected)), suggestion


def test_the_check_can_fail() -> None:
    """A paraphrase of another meaning is seen (the test above can fail)."""
    assert meaning(parse("who's covered by UATM 1")) != meaning(parse("Which UATM covers agent 1?"))
    assert meaning(parse("why didn't agent 8 get rerouted")) != meaning(
        parse("Why was agent 8 rerouted?")
    )
    assert meaning(parse("close vp3-vp2, UATM 1")) != meaning(
        parse("UATM 1, the corridor from vp2 to vp3 is congested.")
    )
