"""Parse + meaning of one sentence, and completion per keystroke, at 10,000 agents.

Every utterance of the natural corpus (``tests/corpus/natural.txt``) and every
canonical sentence it names, with each agent number replaced by one drawn from
1..10,000, is parsed into its ``Utterance`` (the frozen dataclasses: its
meaning); each near-miss of ``tests/corpus/natural_near.txt`` is parsed to its
error and suggestion (the search for a suggestion that keeps the meaning).
Then every sentence is typed one character at a time into the chat's completer
and grey hint, with a scenario's names of 10,000 agents (after ``agent`` the
completer offers them all).  Targets: parse + meaning p99 under 5 ms,
completion per keystroke under 1 ms.

    .venv/bin/python benchmarks/parse.py
"""

from __future__ import annotations

import random
import re
import statistics
import sys
import time
from pathlib import Path

from prompt_toolkit.buffer import Buffer
from prompt_toolkit.completion import CompleteEvent
from prompt_toolkit.document import Document

from assistant.core.errors import InputError
from assistant.language.complete import NextWordsSuggest, SentenceCompleter
from assistant.language.parse import parse, parser

ROOT = Path(__file__).resolve().parent.parent
AGENTS = 10_000
PARSE_TARGET_MS = 5.0
KEYSTROKE_TARGET_MS = 1.0


def _sentences(name: str, separator: str) -> list[str]:
    found = []
    for line in (ROOT / "tests" / "corpus" / name).read_text(encoding="utf-8").splitlines():
        if separator in line and not line.startswith("#"):
            said, _, canonical = line.partition(separator)
            found += [said, canonical]
    return list(dict.fromkeys(found))


def _renumbered(sentence: str, rng: random.Random) -> str:
    """Each agent number (in digits) replaced by one of 1..AGENTS."""
    return re.sub(
        r"(?i)\b(agent|drone)\s*\d+", lambda m: f"{m.group(1)} {rng.randint(1, AGENTS)}", sentence
    )


def _percentile(times: list[float], q: float) -> float:
    ordered = sorted(times)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] * 1000


def main() -> int:
    parser()  # built once, as in the chat
    rng = random.Random(18)
    valid = [_renumbered(s, rng) for s in _sentences("natural.txt", " => ")]
    near = [_renumbered(s, rng) for s in _sentences("natural_near.txt", " ?> ")]
    parse_times, near_times = [], []
    for sentence in valid + near:
        started = time.perf_counter()
        try:
            parse(sentence)
        except InputError:
            near_times.append(time.perf_counter() - started)
            continue
        parse_times.append(time.perf_counter() - started)
    completer = SentenceCompleter(range(1, AGENTS + 1), range(1, 8), range(1, 4), range(1, 10))
    suggest = NextWordsSuggest.like(completer)
    event = CompleteEvent(completion_requested=True)
    keys: list[float] = []
    for sentence in valid:
        for i in range(1, len(sentence) + 1):
            line = sentence[:i]
            started = time.perf_counter()
            list(completer.get_completions(Document(line), event))
            suggest.get_suggestion(Buffer(), Document(line))
            keys.append(time.perf_counter() - started)
    p99 = _percentile(parse_times, 0.99)
    key_mean = statistics.fmean(keys) * 1000
    key_p99 = _percentile(keys, 0.99)
    print(f"agents: {AGENTS:,}")
    print(
        f"parse + meaning: {len(parse_times)} sentences, median "
        f"{_percentile(parse_times, 0.5):.3f} ms, mean "
        f"{statistics.fmean(parse_times) * 1000:.3f} ms, p99 {p99:.3f} ms "
        f"(target {PARSE_TARGET_MS} ms)"
    )
    print(
        f"near-miss + suggestion: {len(near_times)} sentences, mean "
        f"{statistics.fmean(near_times) * 1000:.3f} ms, p99 {_percentile(near_times, 0.99):.3f} ms"
    )
    print(
        f"completion + hint per keystroke: {len(keys)} keystrokes, median "
        f"{_percentile(keys, 0.5):.3f} ms, mean {key_mean:.3f} ms, "
        f"p99 {key_p99:.3f} ms (target {KEYSTROKE_TARGET_MS} ms)"
    )
    return 0 if p99 < PARSE_TARGET_MS and key_mean < KEYSTROKE_TARGET_MS else 1


if __name__ == "__main__":
    sys.exit(main())
