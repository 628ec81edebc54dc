"""Time per keystroke of the chat's input help, over the example corpus.

Every sentence of the corpus (the grammar's examples, the valid sentences of
``tests/corpus/`` and the manager's sentences of ``transcripts/``) is typed one
character at a time; at each keystroke the completer lists its completions and
the grey hint is computed, as the chat does.  The same keystrokes are then fed
to a bare ``parser().parse_interactive(text)`` (lexing and feeding the tokens,
no ``accepts()``), measured in the same run, for the ratio.

Three runs of the input help: cold (every cache empty), a new line (the states
of the parse table known, the line's prefixes not: what typing a new sentence
costs) and warm (the same line typed again).  Target: under 1 ms a keystroke.

    .venv/bin/python benchmarks/completion.py
"""

from __future__ import annotations

import contextlib
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

from lark.exceptions import UnexpectedInput
from prompt_toolkit.buffer import Buffer
from prompt_toolkit.completion import CompleteEvent
from prompt_toolkit.document import Document

from assistant.language import complete, parse
from assistant.language.complete import NextWordsSuggest, SentenceCompleter
from assistant.language.parse import EXAMPLES, parser

ROOT = Path(__file__).resolve().parent.parent

TARGET_MS = 1.0


def corpus() -> list[str]:
    """The grammar's examples, the corpus's valid sentences, the transcripts' sentences."""
    sentences = list(EXAMPLES)
    for path in sorted((ROOT / "tests" / "corpus").glob("*.txt")):
        lines = path.read_text(encoding="utf-8").splitlines()
        for line, after in zip(lines, [*lines[1:], ""]):
            if line.startswith("> ") and after.startswith("= "):
                sentences.append(line[2:])
    for path in sorted((ROOT / "transcripts").glob("*.txt")):
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.startswith("> "):
                sentences.append(line[2:])
    return list(dict.fromkeys(sentences))


def keystrokes(sentences: list[str]) -> list[str]:
    """The line after each keystroke of each sentence."""
    return [sentence[:i] for sentence in sentences for i in range(1, len(sentence) + 1)]


def timed(lines: list[str], step: Callable[[str], object]) -> list[float]:
    """Seconds per line."""
    times = []
    for line in lines:
        started = time.perf_counter()
        step(line)
        times.append(time.perf_counter() - started)
    return times


def clear_all() -> None:
    complete._state_after.cache_clear()
    complete._candidates.cache_clear()
    parse.advance.cache_clear()
    parse.accepted.cache_clear()


def main() -> int:
    parser()  # built once, as in the chat; not a keystroke's cost
    names = range(1, 21), range(1, 8), range(1, 4), range(1, 10)
    completer = SentenceCompleter(*names)
    suggest = NextWordsSuggest.like(completer)
    buffer = Buffer()
    event = CompleteEvent(completion_requested=True)

    def help_step(line: str) -> object:
        document = Document(line)
        listed = list(completer.get_completions(document, event))
        return listed, suggest.get_suggestion(buffer, document)

    def bare_step(line: str) -> object:
        interactive = parser().parse_interactive(line)
        with contextlib.suppress(UnexpectedInput):
            interactive.exhaust_lexer()
        return interactive

    sentences = corpus()
    lines = keystrokes(sentences)
    clear_all()
    cold = timed(lines, help_step)
    complete._state_after.cache_clear()  # the line's prefixes are new, the states known
    new_line = timed(lines, help_step)
    warm = timed(lines, help_step)
    bare = timed(lines, bare_step)

    def ms(values: list[float]) -> str:
        mean = statistics.fmean(values) * 1000
        p99 = sorted(values)[int(len(values) * 0.99)] * 1000
        return f"mean {mean:.3f} ms, p99 {p99:.3f} ms, max {max(values) * 1000:.3f} ms"

    bare_mean = statistics.fmean(bare)
    print(f"{len(sentences)} sentences, {len(lines)} keystrokes")
    print(f"bare parse_interactive feed:        {ms(bare)}")
    for label, values in (("cold caches", cold), ("new line", new_line), ("warm", warm)):
        ratio = statistics.fmean(values) / bare_mean
        print(f"completion + hint, {label + ':':13s}    {ms(values)}  ({ratio:.2f}x the bare feed)")
    worst = statistics.fmean(new_line) * 1000
    verdict = "under" if worst < TARGET_MS else "OVER"
    print(f"a new line costs {worst:.3f} ms a keystroke: {verdict} the {TARGET_MS:g} ms target")
    return 0 if worst < TARGET_MS else 1


if __name__ == "__main__":
    sys.exit(main())
