"""The cache on disk (``assistant/core/cache.py``): what is read back is what would
have been worked out, a bad or foreign file is never read, and a change of any
file the values depend on finds nothing kept."""

from __future__ import annotations

import os
import pickle
import stat
from collections.abc import Callable
from pathlib import Path

import clingo.ast
import pytest
from conftest import Run

from assistant.core import cache
from assistant.language import parse
from assistant.world import encodings, rules

SENTENCES = (
    "UATM 1, the corridor from vp2 to vp3 is congested.",
    "Why was agent 3 rerouted?",
    "Which agents are covered by UATM 1?",
    "Agent 4, change your route to vp1, vp2, vp4.",
    "Run to step 3.",
)


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    where = tmp_path / "cache"
    monkeypatch.setenv("UATM_CACHE_DIR", str(where))
    return where


def counting(value: object) -> tuple[Callable[[], object], list[int]]:
    calls: list[int] = []

    def make() -> object:
        calls.append(1)
        return value

    return make, calls


def test_a_value_is_worked_out_once_then_read_back(folder: Path) -> None:
    make, calls = counting({"a": (1, 2), "b": frozenset({3})})
    assert cache.kept("thing", make) == {"a": (1, 2), "b": frozenset({3})}
    assert cache.kept("thing", make) == {"a": (1, 2), "b": frozenset({3})}
    assert len(calls) == 1
    [kept] = folder.glob("thing-*")
    assert kept.name == f"thing-{cache.digest()}.pickle"
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    assert not list(folder.glob(".thing-*"))  # nothing left aside


def test_off_keeps_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("UATM_CACHE_DIR", "off")
    make, calls = counting([1])
    assert cache.kept("thing", make) == [1]
    assert cache.kept("thing", make) == [1]
    assert len(calls) == 2
    assert cache.path_of("thing") is None


@pytest.mark.parametrize("content", [b"", b"\x80\x05cut short", b"not a pickle"])
def test_a_file_cut_short_is_worked_out_again(folder: Path, content: bytes) -> None:
    make, calls = counting((7, "seven"))
    path = cache.path_of("thing")
    assert path is not None
    path.write_bytes(content)
    assert cache.kept("thing", make) == (7, "seven")
    assert len(calls) == 1
    assert pickle.loads(path.read_bytes()) == (7, "seven")  # and written whole


def test_a_folder_others_may_write_to_is_not_read(folder: Path) -> None:
    make, calls = counting("mine")
    cache.kept("thing", make)
    [path] = folder.glob("thing-*")
    path.write_bytes(pickle.dumps("planted"))
    os.chmod(folder, 0o777)
    assert cache.kept("thing", make) == "mine"
    assert len(calls) == 2
    os.chmod(folder, 0o700)
    assert cache.kept("thing", make) == "planted"  # (the check is what kept it out)


def test_a_link_is_not_read(folder: Path, tmp_path: Path) -> None:
    make, calls = counting("mine")
    path = cache.path_of("thing")
    assert path is not None
    other = tmp_path / "elsewhere.pickle"
    other.write_bytes(pickle.dumps("planted"))
    path.symlink_to(other)
    assert cache.kept("thing", make) == "mine"
    assert calls == [1]


def test_another_digest_is_removed_when_a_new_one_is_written(folder: Path) -> None:
    folder.mkdir(mode=0o700)
    old = folder / "thing-0123456789abcdef0123456789abcdef.pickle"
    old.write_bytes(pickle.dumps("old"))
    other = folder / "other-0123456789abcdef0123456789abcdef.pickle"
    other.write_bytes(pickle.dumps("other kind"))
    make, _ = counting("new")
    assert cache.kept("thing", make) == "new"
    assert not old.exists()
    assert other.exists()


def test_the_digest_changes_with_any_file_it_reads(tmp_path: Path) -> None:
    roots = []
    for name in ("code", "data"):
        root = tmp_path / name
        (root / "sub").mkdir(parents=True)
        (root / "sub" / "a.txt").write_text("one")
        (root / "b.txt").write_text("two")
        roots.append((name, root, "*"))
    first = cache.digest_of(roots)
    assert cache.digest_of(roots) == first
    (tmp_path / "data" / "sub" / "a.txt").write_text("one!")
    assert cache.digest_of(roots) != first
    (tmp_path / "data" / "sub" / "a.txt").write_text("one")
    assert cache.digest_of(roots) == first
    (tmp_path / "code" / "c.txt").write_text("")
    assert cache.digest_of(roots) != first


def test_the_digest_covers_the_code_the_grammar_and_the_encodings() -> None:
    roots = {label: root for label, root, _ in cache.roots()}
    assert (roots["assistant"] / "core" / "cache.py").is_file()
    assert (roots["grammar"] / "manager.lark").is_file()
    assert (roots["encodings"] / "domain.lp").is_file()


def test_what_is_read_back_is_what_is_worked_out(folder: Path) -> None:
    """The parser, the rules, the grounder's text and the order parts' rules,
    read back from a fresh cache, equal those worked out without one (the
    process's own copies, ``parse.parser`` and the like, are left alone)."""
    names = encodings.ENCODINGS
    built = parse.build_parser()
    texts = tuple(encodings._grounding(n) for n in names)
    for _ in range(2):  # worked out and written, then read back
        kept = parse.kept_parser()
        for sentence in SENTENCES:
            assert kept.parse(sentence) == built.parse(sentence)
        assert rules.kept_program(names) == rules.read_program(
            encodings.encoding_path(n) for n in names
        )
        assert encodings.kept_grounding() == dict(zip(names, texts))
        read, made = encodings.kept_encodings(texts), encodings._split(texts)
        again: list[object] = []
        clingo.ast.parse_string(made[0], again.append)
        assert list(map(str, read.statements)) == list(map(str, again))
        assert (read.order_rules, read.elsewhere, read.step_rules, read.step_heads) == made[1:]
    assert {p.name.split("-")[0] for p in folder.iterdir()} == {
        "parser",
        "grounding",
        "encodings",
        "program_" + "_".join(n.removesuffix(".lp") for n in names),
    }


def test_a_second_process_answers_the_same_from_the_cache(
    uatm: Callable[..., Run], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("UATM_CACHE_DIR", str(tmp_path / "cache"))
    said = (
        "ask",
        "--json",
        "This is the manager of vp3.",
        "UATM 1, the corridor from vp2 to vp3 is congested.",
        "Why was agent 3 rerouted?",
    )
    first = uatm(*said)
    assert len(list((tmp_path / "cache").iterdir())) == 4
    second = uatm(*said)
    monkeypatch.setenv("UATM_CACHE_DIR", "off")
    third = uatm(*said)
    assert first.code == second.code == third.code == 0
    assert first.out == second.out == third.out
    assert [r["kind"] for r in first.json()] == ["answer", "order", "explanation"]
