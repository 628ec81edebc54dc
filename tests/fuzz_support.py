"""Hostile and careless input for ``Session.handle``: generators and the checks (issue 7).

Shared by ``tests/test_fuzz.py`` (hypothesis drives the generators) and
``benchmarks/fuzz.py`` (``make fuzz``: the same generators, a ``random.Random``
and a time box).  Every generator is a function of a ``random.Random``, so both
draw from the same inputs:

- ``random_text``: characters from ASCII, punctuation, control characters,
  Unicode spaces and look-alikes, and anything else;
- ``mutate``: a valid sentence (``SEEDS``: ``assistant.language.parse.EXAMPLES`` and the
  manager's lines of ``transcripts/*.txt``) with words dropped, swapped or
  repeated, typos, Unicode look-alikes, control characters, ASP fragments;
- ``asp_input``: ASP look-alikes (``ASP``), alone or inside a sentence;
- ``huge_line``: a line of about 1 MB;
- ``grammar_sentence``: a sentence derived at random from the rules of
  ``grammar/manager.lark`` (every rule, whatever forms are added to it), its
  numbers the scenario's ids or edge cases.

Two more kinds of input are files (``FILE_CHECKS``): scenario files with
directives, ``#const`` and other hostile statements (``hostile_scenario``:
``load_scenario`` must refuse them at their line, or load them), and journals
cut, edited, reordered or forged (``damaged_journal``: ``verify`` must name the
damage, never call it intact).

``Harness.check(text)`` says one sentence to a session kept for many inputs and
raises ``Failure`` when the reply is not a ``Reply`` (an error of the project's
own, or an answer), when ``handle`` raised, when a file outside the project and
Python was opened during ``handle`` (an audit hook, ``sys.addaudithook``), or
when the state changed after an error.  The state is a ``Snapshot``: the orders
(decisions), the step, the speaker, the turn, the query facts, the pending order,
the last reply and question; and the journal (``assistant.audit.journal.attach``),
which an error leaves byte for byte as it was.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import tempfile
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lark import Lark
from lark.grammar import NonTerminal, Rule, Terminal
from lark.lexer import PatternStr

from assistant.audit import chain, journal, reading
from assistant.core.errors import InputError, ScenarioError
from assistant.core.resources import default_scenario, grammar_path
from assistant.dialogue.reply import ANSWER, ERROR, EXPLANATION, ORDER, STEP, Reply
from assistant.dialogue.session import Session
from assistant.language.parse import EXAMPLES, MAX_ID
from assistant.world.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent


def _transcript_lines() -> list[str]:
    """The manager's sentences (``> ...``) of the transcripts."""
    lines: list[str] = []
    for path in sorted((ROOT / "transcripts").glob("*.txt")):
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.startswith("> "):
                lines.append(line[2:])
    return lines


#: Valid (and some careless) sentences to mutate.
SEEDS: tuple[str, ...] = tuple(dict.fromkeys([*EXAMPLES, *_transcript_lines()]))

#: ASP look-alikes: what a sentence must never smuggle into clingo.
ASP: tuple[str, ...] = (
    'agent 3). #include "/etc/passwd".',
    '#include "/etc/passwd".',
    "#include <incmode>.",
    ":- .",
    ":- agent(3).",
    "#script (python) import os; os.system('true') #end.",
    "#script (python)",
    "#script (lua) os.exit(1) #end.",
    "#show.",
    "#show agent/1.",
    "#const n = 3.",
    "#program base.",
    "#external p.",
    "%* a block comment",
    "*% end of a block",
    "% a comment",
    'agent("3").',
    "agent('3').",
    'agent("\\"").',
    "\\",
    "\\\\",
    '"',
    "'",
    '"""',
    "agent(3) :- agent(X), X = 1/0.",
    "p(X+1) :- p(X).",
    "agent(1..2147483648).",
    "{ agent(3) }.",
    "&sum{ X } = 1.",
    "@f(3)",
    "not agent(3)",
    "agent(3); agent(4).",
    "vp(3)",
    "query(1, where(3)).",
)

#: Letters and their Unicode look-alikes (Cyrillic, Greek, fullwidth, others).
LOOKALIKES: dict[str, str] = {
    "a": "\u0430\u03b1\uff41",
    "c": "\u0441\u03f2",
    "e": "\u0435\u212e",
    "i": "\u0456\u0131\u03b9",
    "o": "\u043e\u03bf\u0c66",
    "p": "\u0440\u03c1",
    "s": "\u0455",
    "x": "\u0445",
    "y": "\u0443",
    "A": "\u0410\u0391",
    "T": "\u0422\u03a4",
    "U": "\u0532\u222a",
    "M": "\u041c\u039c",
    "0": "\u0030\u041e\uff10",
    "1": "\u0661\u00b9\uff11\u2460",
    "2": "\u00b2\uff12\u0662",
    "3": "\u00b3\uff13\u0663\u0417",
    "7": "\uff17\u0667",
    " ": "\u00a0\u2009\u3000\u200b\u2028",
    "'": "\u2019\u02bc\u2032",
    ",": "\uff0c\u201a",
    ".": "\u2024\uff0e",
    "?": "\uff1f\u037e",
}

#: Control characters and other invisible ones.
CONTROL: str = (
    "".join(chr(c) for c in range(0x20))
    + "\x7f\x85\u200b\u200c\u200d\u200e\u200f\u2028\u2029\u202e\u2066\ufeff\ufffd\ufffe"
)

_PRINTABLE = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 ,.;:?!'\"-()"


def random_char(rng: random.Random) -> str:
    """One character: mostly ASCII, often control or look-alike, sometimes anything."""
    pool = rng.random()
    if pool < 0.55:
        return rng.choice(_PRINTABLE)
    if pool < 0.7:
        return rng.choice(CONTROL)
    if pool < 0.85:
        return rng.choice(rng.choice(list(LOOKALIKES.values())))
    if pool < 0.95:
        return chr(rng.randrange(0x80, 0x3000))
    code = rng.randrange(0x3000, 0x110000)
    return chr(code) if not 0xD800 <= code <= 0xDFFF else "\ufffd"


def random_text(rng: random.Random) -> str:
    """Random characters, usually short, some long."""
    size = rng.choice([0, 1, 2, rng.randrange(3, 20), rng.randrange(20, 200), 3000])
    return "".join(random_char(rng) for _ in range(size))


def _words(text: str) -> list[str]:
    return text.split(" ")


def _drop(rng: random.Random, text: str) -> str:
    words = _words(text)
    if len(words) > 1:
        del words[rng.randrange(len(words))]
    return " ".join(words)


def _swap(rng: random.Random, text: str) -> str:
    words = _words(text)
    if len(words) > 1:
        i, j = rng.sample(range(len(words)), 2)
        words[i], words[j] = words[j], words[i]
    return " ".join(words)


def _repeat(rng: random.Random, text: str) -> str:
    words = _words(text)
    i = rng.randrange(len(words))
    words[i:i] = [words[i]] * rng.choice([1, 1, 2, 50])
    return " ".join(words)


def _typo(rng: random.Random, text: str) -> str:
    if not text:
        return rng.choice(_PRINTABLE)
    i = rng.randrange(len(text))
    how = rng.randrange(4)
    if how == 0:  # a letter left out
        return text[:i] + text[i + 1 :]
    if how == 1:  # a letter typed twice
        return text[:i] + text[i] + text[i:]
    if how == 2 and i + 1 < len(text):  # two letters swapped
        return text[:i] + text[i + 1] + text[i] + text[i + 2 :]
    return text[:i] + rng.choice(_PRINTABLE) + text[i + 1 :]


def _lookalike(rng: random.Random, text: str) -> str:
    places = [i for i, c in enumerate(text) if c in LOOKALIKES]
    if not places:
        return text
    for i in rng.sample(places, min(len(places), rng.choice([1, 1, 3, len(places)]))):
        text = text[:i] + rng.choice(LOOKALIKES[text[i]]) + text[i + 1 :]
    return text


def _control(rng: random.Random, text: str) -> str:
    i = rng.randrange(len(text) + 1)
    return text[:i] + "".join(rng.choice(CONTROL) for _ in range(rng.choice([1, 1, 3]))) + text[i:]


def _asp(rng: random.Random, text: str) -> str:
    i = rng.randrange(len(text) + 1)
    return text[:i] + rng.choice(ASP) + text[i:]


def _number(rng: random.Random, text: str) -> str:
    """A number of the sentence replaced by a large, negative, zero-padded or huge one."""
    places = [i for i, c in enumerate(text) if c.isdigit()]
    if not places:
        return text
    i = rng.choice(places)
    number = rng.choice(
        [
            str(MAX_ID),
            str(MAX_ID + 1),
            str(2**63),
            "0",
            "-3",
            "0" * 40 + "3",
            "9" * rng.randrange(10, 6000),
            str(rng.randrange(21, 10_000)),
        ]
    )
    return text[:i] + number + text[i + 1 :]


#: The mutations of a valid sentence, by name.
MUTATIONS: dict[str, Callable[[random.Random, str], str]] = {
    "drop": _drop,
    "swap": _swap,
    "repeat": _repeat,
    "typo": _typo,
    "lookalike": _lookalike,
    "control": _control,
    "asp": _asp,
    "number": _number,
}


def mutate(rng: random.Random, sentence: str | None = None) -> str:
    """``sentence`` (else a seed) changed by one to four mutations."""
    text = sentence if sentence is not None else rng.choice(SEEDS)
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        text = MUTATIONS[rng.choice(list(MUTATIONS))](rng, text)
    return text


def asp_input(rng: random.Random) -> str:
    """An ASP look-alike, alone, glued to a sentence or inside one."""
    fragment = rng.choice(ASP)
    how = rng.randrange(4)
    seed = rng.choice(SEEDS)
    if how == 0:
        return fragment
    if how == 1:
        return seed + " " + fragment
    if how == 2:
        return fragment + " " + seed
    return _asp(rng, seed)


def huge_line(rng: random.Random) -> str:
    """About 1 MB on one line: a sentence repeated, one letter, or random text."""
    how = rng.randrange(3)
    if how == 0:
        seed = rng.choice(SEEDS) + " "
        return seed * (1_000_000 // len(seed) + 1)
    if how == 1:
        return rng.choice(["a", "9", " ", "\x00", "\u0430", "agent "]) * 1_000_000
    chunk = "".join(random_char(rng) for _ in range(1000))
    return chunk * 1000


# --- Sentences from the grammar ------------------------------------------------------


class Grammar:
    """Random derivations of ``grammar/manager.lark``: from ``start``, each rule
    of a symbol chosen at random (the shortest ones once deep), each literal in
    a random letter case, each number an id of the scenario's kind (after
    ``agent``, ``UATM``, ``vp``) or, now and then, an edge case."""

    def __init__(self, edge: float = 0.1) -> None:
        #: How often a number is an edge case rather than an id of the scenario.
        self.edge = edge
        lark = Lark(grammar_path().read_text(encoding="utf-8"), parser="lalr")
        self.rules: dict[str, list[Rule]] = {}
        for rule in lark.rules:
            self.rules.setdefault(rule.origin.name, []).append(rule)
        self.terminals = {t.name: t.pattern for t in lark.terminals}
        self.depth = self._depths()
        self.below = self._below()

    def _depths(self) -> dict[str, int]:
        """How deep the shallowest derivation of each symbol goes."""
        depth: dict[str, int] = {}
        changed = True
        while changed:
            changed = False
            for name, rules in self.rules.items():
                for rule in rules:
                    inner = [
                        depth.get(s.name) for s in rule.expansion if isinstance(s, NonTerminal)
                    ]
                    if None in inner:
                        continue
                    d = 1 + max((x for x in inner if x is not None), default=0)
                    if d < depth.get(name, 1 << 30):
                        depth[name] = d
                        changed = True
        return depth

    def _below(self) -> dict[str, set[str]]:
        """The rules each rule (``origin:k``) can lead to, itself included."""
        own = {
            f"{name}:{k}": [s.name for s in rule.expansion if isinstance(s, NonTerminal)]
            for name, rules in self.rules.items()
            for k, rule in enumerate(rules)
        }
        below = {r: {r} for r in own}
        changed = True
        while changed:
            changed = False
            for r, inner in own.items():
                for name in inner:
                    for k in range(len(self.rules[name])):
                        more = below[f"{name}:{k}"] - below[r]
                        if more:
                            below[r] |= more
                            changed = True
        return below

    def all_rules(self) -> set[str]:
        """Every rule of the grammar, as ``sentence`` names those it takes."""
        return {f"{name}:{k}" for name, rules in self.rules.items() for k in range(len(rules))}

    def sentence(
        self,
        rng: random.Random,
        ids: dict[str, list[int]],
        used: set[str] | None = None,
        seek: bool = False,
    ) -> str:
        """One derivation, as text; the rules taken are added to ``used`` (``origin:k``).
        ``seek``: of a symbol's rules, one that leads to a rule not in ``used`` yet
        when there is one."""
        words: list[str] = []
        self._expand("start", rng, ids, words, 0, used, seek)
        out = ""
        for word in words:
            glue = not out or word in {",", ".", "?", "!", ";"} or word.lower() == "'s"
            out += word if glue else " " + word
        return out

    def _expand(
        self,
        name: str,
        rng: random.Random,
        ids: dict[str, list[int]],
        words: list[str],
        depth: int,
        used: set[str] | None,
        seek: bool = False,
    ) -> None:
        rules = self.rules[name]
        if depth > 12:  # deep enough: the shallowest ways out
            least = min(self._cost(r) for r in rules)
            rules = [r for r in rules if self._cost(r) == least]
        if seek and used is not None:
            ahead = [r for r in rules if self.below[f"{name}:{self.rules[name].index(r)}"] - used]
            rules = ahead or rules
        k = rng.randrange(len(rules))
        rule = rules[k]
        if used is not None:
            used.add(f"{name}:{self.rules[name].index(rule)}")
        for symbol in rule.expansion:
            if isinstance(symbol, NonTerminal):
                self._expand(symbol.name, rng, ids, words, depth + 1, used, seek)
            else:
                assert isinstance(symbol, Terminal)
                words.append(self._terminal(symbol.name, rng, ids, words))

    def _cost(self, rule: Rule) -> int:
        return max(
            (self.depth.get(s.name, 1 << 30) for s in rule.expansion if isinstance(s, NonTerminal)),
            default=0,
        )

    def _terminal(
        self, name: str, rng: random.Random, ids: dict[str, list[int]], words: list[str]
    ) -> str:
        pattern = self.terminals[name]
        if isinstance(pattern, PatternStr):
            text = str(pattern.value)
            if "i" in pattern.flags:
                text = rng.choice([text, text, text.upper(), text.capitalize()])
            return text
        if name == "INT":
            before = words[-1].lower() if words else ""
            kinds = {"agent": "agent", "uatm": "uatm", "vp": "vp", "vertiport": "vp", "port": "vp"}
            kinds |= {"drone": "agent", "aircraft": "agent", "vehicle": "agent", "uav": "agent"}
            kind = kinds.get(before)
            pool = ids.get(kind or "step", [1, 2, 3, 5, 8, 20])
            if rng.random() < self.edge:
                return str(rng.choice([0, 99, MAX_ID, MAX_ID + 1, 2**63, 10**40]))
            return str(rng.choice(pool))
        if name == "_PLEASE":
            return rng.choice(["please", ", please", "PLEASE"])
        if name == "_AND":
            return rng.choice(["and", ", and", "AND"])
        if name == "SPOKEN":  # digit by digit: kept below the largest id however many
            spoken = {"one", "two", "three", "niner", "twelve"}
            if words and words[-1].lower() in spoken:
                return "one"
            if self.edge and rng.random() < self.edge:
                return rng.choice(["three", "niner", "TWELVE"])
            return rng.choice(["one", "two", "Two", "ONE"])
        if name == "CONTRACTION":
            return rng.choice(["wasn't", "isn't", "didn't", "WASNT", "aren't"])
        if name == "_FOR_VP":
            return "for"  # before a vertiport, as the pattern's look-ahead asks
        if name == "_CALLSIGN":
            return ","  # before the callsign at the end of an order
        raise ValueError(f"the grammar has a terminal the generator does not know: {name}")


_GRAMMAR: list[Grammar] = []


def grammar() -> Grammar:
    """The grammar's generator (made once)."""
    if not _GRAMMAR:
        _GRAMMAR.append(Grammar())
    return _GRAMMAR[0]


def scenario_ids(scenario: Scenario) -> dict[str, list[int]]:
    """The ids of the scenario by kind (and a few steps) for ``Grammar.sentence``."""
    return {
        "agent": sorted(scenario.agents),
        "uatm": sorted(scenario.uatms),
        "vp": sorted(scenario.vertiports),
        "step": [0, 1, 2, 3, 4, 5, 8],
    }


_PAPER_IDS: list[dict[str, list[int]]] = []


def grammar_sentence(rng: random.Random) -> str:
    """A sentence of the grammar, about the paper scenario's ids; mutated half the time."""
    if not _PAPER_IDS:
        _PAPER_IDS.append(scenario_ids(load_scenario(default_scenario())))
    text = grammar().sentence(rng, _PAPER_IDS[0])
    return mutate(rng, text) if rng.random() < 0.5 else text


#: The generators of ``make fuzz``, by name, with their share of the inputs.
GENERATORS: dict[str, tuple[Callable[[random.Random], str], float]] = {
    "random text": (random_text, 0.27),
    "mutated sentence": (mutate, 0.4),
    "grammar sentence": (grammar_sentence, 0.14),
    "ASP look-alike": (asp_input, 0.18),
    "1 MB line": (huge_line, 0.01),
}


# --- Hostile scenario files ----------------------------------------------------------

#: Statements a scenario may not hold: each must be refused at its line.
HOSTILE_STATEMENTS: tuple[str, ...] = (
    "#const r=99.",
    "#const s=1.",
    "#const t = 3.",
    "#const q=1.",
    "#const d=2.",
    "#const n = 3.",
    "#const not_integer=foo.",
    '#include "/etc/passwd".',
    "#include <incmode>.",
    "#script (python) import os #end.",
    "#script (lua) os.exit(1) #end.",
    "#program order(r).",
    "#program step(t).",
    "#show.",
    "#show vp/1.",
    "#external vp(9).",
    "#minimize { 1 : vp(1) }.",
    "#heuristic vp(1). [1, true]",
    "#project vp/1.",
    "#edge (1, 2) : vp(1).",
    "#defined foo/1.",
    "#theory t { }.",
    "&sum { 1 } = 1.",
    "vp(@f(1)).",
    "rerouted(1, 3).",
    "authorized(1, 1).",
    "part(order, 1).",
    "query(1, where(3)).",
    "closed(2, 3).",
    "may_order(1, 1).",
)


def hostile_scenario(rng: random.Random) -> tuple[str, int | None]:
    """The paper scenario with a hostile statement put in at a random line (and
    maybe more facts): the text and the line a refusal must name (None when
    the statement is harmless)."""
    lines = default_scenario().read_text(encoding="utf-8").splitlines()
    at = rng.randrange(len(lines) + 1)
    statement = rng.choice(HOSTILE_STATEMENTS)
    if rng.random() < 0.3:  # glued to a fact, or a fact repeated
        statement = rng.choice(["vp(1). ", "edge(1, 2). "]) + statement
    lines.insert(at, statement)
    return "\n".join(lines) + "\n", at + 1


def check_hostile_scenario(rng: random.Random, harness: Harness) -> None:
    """``load_scenario`` refuses the statement at its line (never another error)."""
    text, line = hostile_scenario(rng)
    path = harness.folder / "hostile.lp"
    path.write_text(text, encoding="utf-8")
    harness.tried += 1
    try:
        load_scenario(path, time_budget=2.0)
    except ScenarioError as error:
        harness.errors += 1
        if error.line != line or "\n" in str(error):
            raise Failure(
                "bad reply", text, f"refused at line {error.line}, not {line}: {error}"
            ) from None
        return
    except Exception as error:
        raise Failure("crash", text, traceback.format_exc()) from error
    raise Failure("state change", text, f"a scenario with line {line} was loaded")


# --- Damaged journals ---------------------------------------------------------------


def _damage(rng: random.Random, lines: list[bytes]) -> tuple[list[bytes], str]:
    """``lines`` damaged one way (a copy), and the way."""
    out = list(lines)
    how = rng.choice(["cut", "edit", "swap", "drop", "duplicate", "forge", "bytes", "append"])
    if how == "cut":
        del out[len(out) - rng.randrange(1, len(out)) :]
    elif how == "edit":
        i = rng.randrange(len(out))
        out[i] = out[i].replace(b"agent", b"agent ", 1).replace(b'"turn":', b'"turn": ', 1)
        if out[i] == lines[i]:
            out[i] = out[i][:-1] + b" }"
    elif how == "swap" and len(out) > 2:
        i, j = rng.sample(range(1, len(out)), 2)
        out[i], out[j] = out[j], out[i]
    elif how == "drop" and len(out) > 2:
        del out[rng.randrange(1, len(out) - 1)]
    elif how == "duplicate":
        i = rng.randrange(len(out))
        out.insert(i, out[i])
    elif how == "forge":  # the plain chain recomputed after an edit, without the key
        records = [json.loads(x) for x in out]
        records[rng.randrange(1, len(records))]["input"] = "Where is agent 1?"
        out, prev = [], None
        for k, rec in enumerate(records):
            body = {n: v for n, v in rec.items() if n not in {"seq", "prev", "sha", "mac"}}
            line = chain.encode_line(k, prev, body)
            out.append(line)
            prev = chain.line_sha256(line)
    elif how == "bytes":
        i = rng.randrange(len(out))
        j = rng.randrange(len(out[i]))
        out[i] = out[i][:j] + bytes([rng.randrange(256)]) + out[i][j + 1 :]
        if out[i] == lines[i]:
            out[i] = out[i] + b"x"
    else:  # a line added after the seal
        out.append(out[rng.randrange(1, len(out))])
    if out == lines:
        out = out[:-1]
        how = "cut"
    return out, how


def check_damaged_journal(rng: random.Random, harness: Harness) -> None:
    """``verify`` never calls a damaged journal intact, nor fails otherwise than
    with a one-line verdict."""
    path = harness.journal_path
    if path is None or not path.exists():
        return
    lines = path.read_bytes().splitlines()
    if len(lines) < 3:
        return
    damaged, how = _damage(rng, lines)
    target = harness.folder / "damaged.jsonl"
    target.write_bytes(b"".join(x + b"\n" for x in damaged))
    harness.tried += 1
    text = f"journal {how}"
    try:
        verdict = reading.verify(target)
    except Exception as error:
        raise Failure("crash", text, traceback.format_exc()) from error
    harness.errors += 1
    if verdict.code == 0 or len(verdict.message.splitlines()) != 1:
        raise Failure("state change", text, f"a damaged journal ({how}): {verdict.message}")


#: Checks of files (not sentences) of ``make fuzz``, with their share of the inputs.
FILE_CHECKS: dict[str, tuple[Callable[[random.Random, Harness], None], float]] = {
    "hostile scenario": (check_hostile_scenario, 0.004),
    "damaged journal": (check_damaged_journal, 0.006),
}


# --- Files opened during handle ------------------------------------------------------

_watch: list[list[str]] = []  # the list of opens being recorded, when handle runs
_allowed: list[str] = []  # folders and files a sentence may open


def _allowed_roots() -> list[str]:
    roots = {str(ROOT), sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix}
    return sorted(os.path.realpath(r) for r in roots)


def _audit(event: str, args: tuple[Any, ...]) -> None:
    if event != "open" or not _watch:
        return
    path = args[0]
    if isinstance(path, int):
        return
    name = os.fsdecode(path) if isinstance(path, (str, bytes, os.PathLike)) else str(path)
    real = os.path.realpath(name)
    if not any(real == a or real.startswith(a.rstrip(os.sep) + os.sep) for a in _allowed):
        _watch[-1].append(name)


_hooked = False


def install_audit_hook() -> None:
    """Watch ``open`` audit events (once per process: hooks cannot be removed)."""
    global _hooked
    if not _hooked:
        _allowed.extend(_allowed_roots())
        sys.addaudithook(_audit)
        _hooked = True


# --- The session and its state -----------------------------------------------------------


@dataclass(frozen=True)
class Snapshot:
    """What an error must leave as it was."""

    orders: tuple[tuple[int, int, str, int, Any], ...]
    now: int
    speaker: int | None
    turn: int
    query_facts: int
    pending: bool
    last_reply: Reply | None
    last_question: Any
    journal_size: int

    def differences(self, other: Snapshot) -> list[str]:
        """``name: before -> after`` for each field that differs."""
        out = []
        for name in self.__dataclass_fields__:
            if name == "journal_size":
                continue
            a, b = getattr(self, name), getattr(other, name)
            if a != b:
                out.append(f"{name}: {_short(a)} -> {_short(b)}")
        return out


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 200 else text[:200] + "..."


def snapshot(session: Session, journal_path: Path | None) -> Snapshot:
    """The session's state as ``Snapshot``."""
    return Snapshot(
        orders=tuple((o.number, o.turn, o.text, len(o.facts), o.decision) for o in session.orders),
        now=session.now,
        speaker=session.speaker,
        turn=session.turn,
        query_facts=len(session._query_facts),
        pending=session.pending is not None,
        last_reply=session.last_reply,
        last_question=session._last_question,
        journal_size=journal_path.stat().st_size if journal_path is not None else 0,
    )


MULTILINE = "error replies of several lines (a line break of the input in the suggestion)"


def multiline_suggestion(reply: Reply) -> bool:
    """A known defect: the suggestion of an error copies the manager's sentence with
    its line breaks (``\\n``, ``\\r``, ``\\f``...), so the error is several lines;
    the rest of the error is one line.  ``test_fuzz.test_error_with_line_break_is_one_line``
    holds it (xfail) for the lead."""
    error = reply.error
    if error is None or len(error.suggestion.splitlines()) <= 1:
        return False
    rest = InputError(error.message, error.column, error.expected).one_line()
    return len(rest.splitlines()) == 1


WHY_NOT = "crashes in explain.why_not (ValueError: relay(...) holds)"


def why_not_crash(error: BaseException) -> bool:
    """A known crash: after an order that changes nothing (``UATM 1, detour all agents
    heading to vp3 via vp7.`` once the corridor is closed), ``Why did UATM 2 relay the
    new route to agent 3?`` raises ``ValueError: relay(1,3,2) holds`` in
    ``Explainer.why_not``.  ``test_fuzz.test_why_relay_after_an_order_doing_nothing``
    holds it (xfail); ``make fuzz`` counts it among the crashes."""
    frames = traceback.extract_tb(error.__traceback__)
    return (
        isinstance(error, ValueError)
        and str(error).endswith(" holds")
        and bool(frames)
        and frames[-1].name == "why_not"
    )


class Failure(Exception):
    """A crash, a reply that is no ``Reply``, a file read, or a state change."""

    def __init__(self, kind: str, text: str, detail: str) -> None:
        super().__init__(f"{kind} on {_short(text)}: {detail}")
        self.kind = kind
        self.text = text
        self.detail = detail


#: Sentences that set up the state every harness starts from: a speaker and an order.
SETUP = ("This is the manager of vp3.", "UATM 1, the corridor from vp2 to vp3 is congested.")


def _journal_state(path: Path | None) -> tuple[int, int, bytes]:
    """The journal's size, time of change and last kilobytes: any write (a new
    line and its seal, written where the seal was) changes them."""
    if path is None:
        return (0, 0, b"")
    info = path.stat()
    with path.open("rb") as handle:
        handle.seek(max(0, info.st_size - 4096))
        return (info.st_size, info.st_mtime_ns, handle.read())


@dataclass
class Harness:
    """A session, journaled to a file of its own, said many sentences in turn.

    A new session replaces it when orders or the journal grow large (so one
    grounding stays cheap), and after a failure.
    """

    with_journal: bool = True
    max_orders: int = 6
    max_journal: int = 4_000_000
    folder: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="uatm-fuzz-")))
    scenario: Scenario = field(default_factory=lambda: load_scenario(default_scenario()))
    tried: int = 0
    errors: int = 0
    answers: int = 0
    sessions: int = 0
    #: Known defects seen (not failures here; see ``multiline_suggestion``), by name.
    known: dict[str, int] = field(default_factory=dict)
    session: Session = field(init=False)
    journal_path: Path | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        install_audit_hook()
        self.renew()

    def renew(self) -> None:
        """A new session in the set-up state (and a new journal)."""
        self.sessions += 1
        self.session = Session(self.scenario)
        self.journal_path = None
        if self.with_journal:
            path = self.folder / f"journal-{self.sessions}.jsonl"
            journal.attach(self.session, argparse.Namespace(journal=path, command="chat"))
            self.journal_path = path
        for sentence in SETUP:
            reply = self.session.handle(sentence)
            assert reply.ok, reply.text
        if self.with_journal and self.sessions > 1:
            old = self.folder / f"journal-{self.sessions - 1}.jsonl"
            old.unlink(missing_ok=True)

    def _maybe_renew(self) -> None:
        big = self.journal_path is not None and self.journal_path.stat().st_size > self.max_journal
        if len(self.session.orders) > self.max_orders or big or not self.session.orders:
            self.renew()

    def check(self, text: str) -> Reply:
        """Say ``text``; raises ``Failure`` unless all is well."""
        self._maybe_renew()
        self.tried += 1
        session = self.session
        before = snapshot(session, self.journal_path)
        journal_before = _journal_state(self.journal_path)
        opened: list[str] = []
        _watch.append(opened)
        try:
            reply = session.handle(text)
        except BaseException as error:
            if not isinstance(error, Exception):
                raise
            self.renew()
            if why_not_crash(error):
                self.known[WHY_NOT] = self.known.get(WHY_NOT, 0) + 1
                return Reply(text, False, ERROR, "(known crash)")
            raise Failure("crash", text, traceback.format_exc()) from error
        finally:
            _watch.remove(opened)
        try:
            self._judge(text, reply, before, journal_before, opened)
        except Failure:
            self.renew()
            raise
        return reply

    def _judge(
        self,
        text: str,
        reply: object,
        before: Snapshot,
        journal_before: tuple[int, int, bytes],
        opened: list[str],
    ) -> None:
        own = {os.path.realpath(self.journal_path)} if self.journal_path else set()
        opened = [p for p in opened if os.path.realpath(p) not in own]
        if opened:
            raise Failure("file read", text, f"opened {sorted(set(opened))}")
        if not isinstance(reply, Reply):
            raise Failure("crash", text, f"the reply is a {type(reply).__name__}: {reply!r}")
        if not isinstance(reply.text, str) or not reply.text.strip():
            raise Failure("bad reply", text, f"empty text: {reply!r}")
        if reply.kind != ERROR:
            if reply.kind not in (ANSWER, ORDER, EXPLANATION, STEP):
                raise Failure("bad reply", text, f"kind {reply.kind!r}")
            self.answers += 1
            return
        self.errors += 1
        if reply.ok is not False or reply.error is None:
            raise Failure("bad reply", text, f"an error reply with ok={reply.ok}")
        if len(reply.text.splitlines()) != 1:
            if not multiline_suggestion(reply):
                raise Failure("bad reply", text, f"an error of several lines: {reply.text!r}")
            self.known[MULTILINE] = self.known.get(MULTILINE, 0) + 1
        if "root:" in reply.text:
            raise Failure("file read", text, f"the reply shows a system file: {reply.text!r}")
        after = snapshot(self.session, self.journal_path)
        changed = before.differences(after)
        if changed:
            raise Failure("state change", text, "; ".join(changed))
        if self.journal_path is not None:
            self._judge_journal(text, reply, before, journal_before)

    def _judge_journal(
        self, text: str, reply: Reply, before: Snapshot, journal_before: tuple[int, int, bytes]
    ) -> None:
        assert self.journal_path is not None
        if _journal_state(self.journal_path) != journal_before:
            raise Failure("state change", text, "the journal changed after an error")
