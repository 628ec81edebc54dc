"""The explicit-ambiguity check of the grammar (tests/test_parse.py and
tests/test_corpus_natural.py): an Earley parser on the same grammar and tokens
as the LALR parser, which gives an ``_ambig`` node where a sentence has two trees.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from functools import cache

from lark import Lark

from assistant.core.resources import grammar_path
from assistant.language.parse import normalized, postlex


@cache
def earley() -> Lark:
    """The grammar with an Earley parser that keeps every tree (``_ambig`` where
    there are two), on the LALR parser's tokens: its basic lexer, and the
    post-lexer that reads "wasn't" as "was" and NOT, as the LALR parser does."""
    return Lark(
        grammar_path().read_text(encoding="utf-8"),
        parser="earley",
        lexer="basic",
        ambiguity="explicit",
        g_regex_flags=re.ASCII,
        postlex=postlex(),
    )


def ambiguous(sentences: Iterable[str]) -> list[str]:
    """The sentences with more than one tree.

    With a basic lexer, the Earley parser matches a terminal by the token's type
    alone, so two sentences whose tokens have the same types have the same trees
    up to the tokens' text: one sentence of each sequence of types is parsed
    (about 1,100 sentences are 770 sequences)."""
    parser = earley()
    shapes: dict[tuple[str, ...], tuple[str, list[str]]] = {}
    for sentence in dict.fromkeys(sentences):
        text = normalized(sentence)
        key = tuple(t.type for t in parser.lex(text))
        shapes.setdefault(key, (text, []))[1].append(sentence)
    found = []
    for text, same in shapes.values():
        if any(sub.data == "_ambig" for sub in parser.parse(text).iter_subtrees()):
            found += same
    return found
