"""``uatm audit verify|report|why``: the chain checked, the reports, the cause of an event.

The paper transcript's journal is made once (``uatm replay transcripts/paper.txt
--journal J``).  Its HTML report is rendered in a real headless Chromium: a
screenshot is kept at ``build/paper-audit.png`` (a CI artifact) and the DOM is
checked for each rerouted agent's section, its justification and the network
picture.  Its Markdown report is checked in as ``docs/examples/paper-audit.md``
(``make examples`` writes it) and compared here.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
from collections.abc import Callable
from html.parser import HTMLParser
from pathlib import Path

import pytest
from conftest import ROOT, Run, uatm_here
from hypothesis import given, settings
from hypothesis import strategies as st

from assistant.audit.chain import encode_line
from assistant.audit.reading import read_journal

REROUTED = [1, 2, 3, 4, 5, 6]
EXAMPLE = ROOT / "docs" / "examples" / "paper-audit.md"
BUILD = ROOT / "build"
#: The journal line of the paper transcript's one order (header = line 1).
ORDER_LINE = 6


def uatm_run(tmp: Path, *args: str, cwd: Path = ROOT) -> Run:
    """``uatm`` with ``args``, in this process (``conftest.uatm_here``)."""
    return uatm_here(tmp, *args, cwd=cwd)


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The journal of the paper transcript (named as ``make examples`` names it)."""
    tmp = tmp_path_factory.mktemp("paper")
    path = tmp / "paper-audit.jsonl"
    run = uatm_run(tmp, "replay", "transcripts/paper.txt", "--journal", str(path))
    assert run.code == 0, run.err
    return path


@pytest.fixture(autouse=True)
def _same_key(request: pytest.FixtureRequest, tmp_path: Path) -> None:
    """The test's ``uatm`` runs hold the key the paper journal was written with
    (each run's state folder is under its test's ``tmp_path``)."""
    if "paper" not in request.fixturenames:
        return
    paper: Path = request.getfixturevalue("paper")
    key = paper.parent / "state" / "uatm-assistant" / "journal.key"
    mine = tmp_path / "state" / "uatm-assistant" / "journal.key"
    if key.exists() and not mine.exists():
        mine.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(key, mine)


@pytest.fixture
def copy(paper: Path, tmp_path: Path) -> Callable[[], Path]:
    def make() -> Path:
        target = tmp_path / "j.jsonl"
        shutil.copy(paper, target)
        return target

    return make


def lines_of(path: Path) -> list[bytes]:
    return path.read_bytes().splitlines()


def write_lines(path: Path, lines: list[bytes]) -> None:
    path.write_bytes(b"".join(x + b"\n" for x in lines))


# ------------------------------------------------------------------ verify


def test_verify_intact(paper: Path, tmp_path: Path) -> None:
    run = uatm_run(tmp_path, "audit", "verify", str(paper))
    assert run.code == 0
    [line] = run.out.splitlines()
    assert "chain intact: 11 lines, 10 turns, 1 order committed" in line


def test_verify_names_a_changed_line(copy: Callable[[], Path], tmp_path: Path) -> None:
    path = copy()
    lines = lines_of(path)
    lines[3] = lines[3].replace(b"UATM 1", b"UATM 2", 1)
    write_lines(path, lines)
    run = uatm_run(tmp_path, "audit", "verify", str(path))
    assert run.code == 1
    assert f"{path}:4: chain broken: line 4 was changed" in run.err


def test_verify_names_a_changed_line_whose_hash_was_redone(
    copy: Callable[[], Path], tmp_path: Path
) -> None:
    """A forger who fixes the line's own hash is still caught by the next line."""
    path = copy()
    lines = lines_of(path)
    record = json.loads(lines[3])
    record["input"] = "Which agents are covered by UATM 2?"
    body = {k: v for k, v in record.items() if k not in {"seq", "prev", "sha"}}
    lines[3] = encode_line(record["seq"], record["prev"], body)
    write_lines(path, lines)
    run = uatm_run(tmp_path, "audit", "verify", str(path))
    assert run.code == 1
    assert "line 4 was changed: line 5 holds a different hash of it" in run.err


def test_verify_names_a_removed_line(copy: Callable[[], Path], tmp_path: Path) -> None:
    path = copy()
    lines = lines_of(path)
    del lines[4]
    write_lines(path, lines)
    run = uatm_run(tmp_path, "audit", "verify", str(path))
    assert run.code == 1
    assert "a line was removed before line 5 (entry 4 missing)" in run.err


def test_verify_names_reordered_lines(copy: Callable[[], Path], tmp_path: Path) -> None:
    path = copy()
    lines = lines_of(path)
    lines[2], lines[3] = lines[3], lines[2]
    write_lines(path, lines)
    run = uatm_run(tmp_path, "audit", "verify", str(path))
    assert run.code == 1
    assert f"{path}:3: chain broken: line 3 is out of order" in run.err


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda ls: ls[:4] + [b"{not json"] + ls[5:], ":5: line 5 is not a JSON object"),
        (lambda ls: ls[:4] + [b"[1, 2]"] + ls[5:], ":5: line 5 is not a JSON object: a JSON list"),
        (lambda ls: ls[:4] + [b""] + ls[5:], ":5: line 5 is not a JSON object: the line is empty"),
        (
            lambda ls: [ls[0].replace(b'"version":1', b'"version":7')] + ls[1:],
            ":1: journal version 7 is unknown (this uatm reads version 1)",
        ),
        (lambda ls: ls[1:], ":1: the header is missing"),
        (lambda ls: [b'{"hello": "world"}'], ":1: not a uatm journal"),
    ],
)
def test_verify_bad_input(
    copy: Callable[[], Path],
    tmp_path: Path,
    damage: Callable[[list[bytes]], list[bytes]],
    expected: str,
) -> None:
    path = copy()
    write_lines(path, damage(lines_of(path)))
    run = uatm_run(tmp_path, "audit", "verify", str(path))
    assert run.code == 2
    assert expected in run.err
    assert run.err.count("\n") == 1


def test_verify_missing_empty_and_cut_short(copy: Callable[[], Path], tmp_path: Path) -> None:
    run = uatm_run(tmp_path, "audit", "verify", str(tmp_path / "none.jsonl"))
    assert run.code == 2 and "none.jsonl: no such journal" in run.err
    empty = tmp_path / "empty.jsonl"
    empty.write_bytes(b"")
    run = uatm_run(tmp_path, "audit", "verify", str(empty))
    assert run.code == 2 and "empty" in run.err
    path = copy()
    data = path.read_bytes()
    unsealed = data[: data.rstrip(b"\n").rfind(b"\n") + 1]  # a write cut short
    path.write_bytes(unsealed[:-40])
    run = uatm_run(tmp_path, "audit", "verify", str(path))
    assert run.code == 2 and ":11: line 11 is incomplete" in run.err


def test_report_and_why_of_a_missing_journal(tmp_path: Path) -> None:
    run = uatm_run(
        tmp_path, "audit", "report", str(tmp_path / "no.jsonl"), "-o", str(tmp_path / "r.html")
    )
    assert run.code == 2 and "no such journal" in run.err
    run = uatm_run(tmp_path, "audit", "why", str(tmp_path / "no.jsonl"), "agent 3")
    assert run.code == 2 and "no such journal" in run.err
    run = uatm_run(
        tmp_path, "audit", "report", str(tmp_path / "no.jsonl"), "-o", str(tmp_path / "r.pdf")
    )
    assert run.code == 2 and ".html, .md or .json" in run.err
    run = uatm_run(tmp_path, "audit")
    assert run.code == 2


# ------------------------------------------------------------------ why


def test_why_chains_back_to_the_words(paper: Path, tmp_path: Path) -> None:
    run = uatm_run(tmp_path, "audit", "why", str(paper), "agent 3 route change at step 2")
    assert run.code == 0, run.err
    out = run.out.splitlines()
    assert out[0].startswith("Agent 3's route changed at step 2: vp1 -> vp2 -> vp7 -> vp3")
    assert "relayed by UATM 2" in out[0]
    assert out[1] == "Cause: order 1, journal line 6, turn 5, given at step 1:"
    # the numbered steps are the session's own answer to "Why was agent 3 rerouted?"
    said = [
        json.loads(x) for x in paper.read_text().splitlines() if '"Why was agent 3 rerouted?"' in x
    ][0]
    assert out[2:-1] == said["reply"]["text"].splitlines()[1:]
    assert out[-1] == (
        "The manager's words: the manager of vp3, turn 5 (journal line 6): "
        '"UATM 1, the corridor from vp2 to vp3 is congested."'
    )


def test_why_other_forms(paper: Path, tmp_path: Path) -> None:
    run = uatm_run(tmp_path, "audit", "why", str(paper), "Agent", "6")
    assert run.code == 0 and run.out.startswith("Agent 6's route changed at step 2")
    run = uatm_run(tmp_path, "audit", "why", str(paper), "order 1")
    assert run.code == 0 and run.out.startswith("Order 1 (journal line 6")
    run = uatm_run(tmp_path, "audit", "why", str(paper), "agent 3 route change at step 3")
    assert run.code == 1
    assert "no route change of agent 3 at step 3" in run.out and "step 2 (order 1" in run.out
    run = uatm_run(tmp_path, "audit", "why", str(paper), "agent 8")
    assert run.code == 1 and "no order of this journal changed its plan" in run.out
    run = uatm_run(tmp_path, "audit", "why", str(paper), "the weather")
    assert run.code == 2 and "cannot read the event" in run.err


# ------------------------------------------------------------------ reports


def report(tmp: Path, journal: Path, name: str) -> tuple[Run, Path]:
    out = tmp / name
    return uatm_run(tmp, "audit", "report", str(journal), "-o", str(out)), out


def test_json_report(paper: Path, tmp_path: Path) -> None:
    run, out = report(tmp_path, paper, "r.json")
    assert run.code == 0, run.err
    data = json.loads(out.read_text())
    assert data["format"] == "uatm-audit" and data["journal"]["intact"] is True
    [order] = data["orders"]
    assert order["words"] == "UATM 1, the corridor from vp2 to vp3 is congested."
    assert order["readback"].startswith("Readback: the corridor from vp2 to vp3 closed")
    assert order["direct"] == [1, 2, 4, 5]
    assert [r["agent"] for r in order["relayed"]] == [3, 6]
    assert sorted(order["justification"]["agents"]) == [str(a) for a in REROUTED]
    assert [a["agent"] for a in data["agents"]] == REROUTED
    assert data["open"][0]["status"] == "never acknowledged"
    assert data["acks"] == [] and "No acknowledgements" in data["acks_note"]
    assert len(data["turns"]) == 10  # every turn is a reply (none of them an error)


def test_html_report_is_self_contained(paper: Path, tmp_path: Path) -> None:
    run, out = report(tmp_path, paper, "r.html")
    assert run.code == 0, run.err
    html = out.read_text()
    assert html.startswith("<!DOCTYPE html>")
    for outside in ("<link", "src=", "@import", "url(http", "//cdn", "https:"):
        assert outside not in html
    assert set(re.findall(r"http://[^\"' ]+", html)) == {"http://www.w3.org/2000/svg"}
    assert html.count('<svg id="network"') == 1
    assert '<svg id="messages-6"' in html
    for a in REROUTED:
        assert f'id="agent-{a}"' in html and f'id="why-6-agent-{a}"' in html
    assert "<details" in html and "@media print" in html


def test_markdown_report_has_no_html(paper: Path, tmp_path: Path) -> None:
    run, out = report(tmp_path, paper, "r.md")
    assert run.code == 0, run.err
    text = out.read_text()
    assert not re.search(r"<[A-Za-z/!]", text)
    assert text.startswith("# Audit report: paper-audit.jsonl\n")
    for a in REROUTED:
        assert f"#### Why agent {a} was rerouted" in text and f"### Agent {a}\n" in text
    assert max(len(line) for line in text.splitlines() if not line.startswith("|")) <= 100


def normalised(text: str) -> str:
    text = re.sub(
        r"- Journal: .*?\((\d+) lines\)\.", r"- Journal: <journal> (\1 lines).", text, flags=re.S
    )
    text = re.sub(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(?:\.\d+)?Z", "<time>", text)
    return re.sub(r"uatm-assistant \S+?(,|\s)", r"uatm-assistant <version>\1", text)


def test_markdown_example_is_up_to_date(paper: Path, tmp_path: Path) -> None:
    """``docs/examples/paper-audit.md`` is what ``make examples`` writes today."""
    run, out = report(tmp_path, paper, "paper-audit.md")
    assert run.code == 0, run.err
    made = normalised(out.read_text())
    kept = normalised(EXAMPLE.read_text())
    assert made == kept, "docs/examples/paper-audit.md is out of date: run make examples"


def test_report_of_a_broken_chain_is_marked(copy: Callable[[], Path], tmp_path: Path) -> None:
    path = copy()
    lines = lines_of(path)
    lines[ORDER_LINE - 1] = lines[ORDER_LINE - 1].replace(b"is congested", b"is clear", 1)
    lines[8] = b"{broken"
    write_lines(path, lines)
    run, out = report(tmp_path, path, "r.html")
    assert run.code == 1
    assert "chain is broken" in run.err and out.exists()
    html = out.read_text()
    assert '<div id="chain-broken"' in html
    assert f'id="line-{ORDER_LINE}" class="order-row" data-broken="true"' in html
    assert 'id="line-9" data-broken="true"' in html
    assert f'<section id="order-{ORDER_LINE}" class="order"' in html
    assert re.search(rf'<section id="order-{ORDER_LINE}"[^>]*data-broken="true"', html)
    run, md = report(tmp_path, path, "r.md")
    assert run.code == 1
    text = md.read_text()
    assert "WARNING: the journal's chain is broken" in text
    assert f"line {ORDER_LINE} was changed" in text and "(!) Line 9" in text
    run, js = report(tmp_path, path, "r.json")
    data = json.loads(js.read_text())
    assert data["journal"]["intact"] is False
    assert {p["line"] for p in data["journal"]["problems"]} == {ORDER_LINE, 9}
    assert data["orders"][0]["problems"]
    run = uatm_run(tmp_path, "audit", "why", str(path), "agent 3")
    assert run.code == 1 and "WARNING: journal line 6 is marked" in run.out


def test_report_of_undone_and_confirmed_orders(tmp_path: Path) -> None:
    from assistant.audit import journal
    from assistant.audit.commands import audit_data
    from assistant.audit.report_md import markdown_report
    from assistant.core.resources import default_scenario
    from assistant.dialogue.session import Session
    from assistant.world.scenario import load_scenario

    path = tmp_path / "j.jsonl"
    s = Session(load_scenario(default_scenario()), speaker=3)
    import argparse

    journal.attach(s, argparse.Namespace(journal=path, command="chat"))
    s.handle("UATM 1, the corridor from vp2 to vp3 is congested.", confirm=True)
    s.handle("correct")
    s.handle("Undo")
    s.handle("UATM 1, detour all agents heading to vp3 via vp7.", confirm=True)
    data = audit_data(read_journal(path))
    [order] = data["orders"]
    assert order["status"] == "undone" and order["said"]["line"] == 2
    assert order["confirmed_by"] == "correct"
    statuses = [o["status"] for o in data["open"]]
    assert statuses == ["awaiting readback", "undone at turn 2, never acknowledged"]
    text = markdown_report(data)
    assert "Awaiting readback" in text and "(undone)" in text


# ------------------------------------------------------------------ Chromium


class Dom(HTMLParser):
    """Elements with an id, their attributes and the text inside them."""

    VOID = {"meta", "br", "img", "input", "link", "hr", "wbr", "source", "col", "area"}

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str | None] = []
        self.ids: dict[str, dict[str, str | None]] = {}
        self.text: dict[str, list[str]] = {}
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag in self.VOID:
            return
        ident = a.get("id")
        if ident:
            self.ids[ident] = a
            self.text[ident] = []
        self.stack.append(ident)

    def handle_startendtag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))

    def handle_endtag(self, tag: str) -> None:
        if tag not in self.VOID and self.stack:
            self.stack.pop()

    def handle_data(self, data: str) -> None:
        for ident in self.stack:
            if ident:
                self.text[ident].append(data)

    def inside(self, ident: str) -> str:
        return " ".join(" ".join(self.text[ident]).split())


@pytest.fixture(scope="module")
def chromium() -> str:
    """Debian's chromium, installed by ``.ci/install-chromium.sh`` when missing."""
    found = shutil.which("chromium")
    if found:
        return found
    script = ROOT / ".ci" / "install-chromium.sh"
    if os.geteuid() != 0:
        pytest.skip(
            "chromium is not installed and cannot be installed here (not root): "
            "run .ci/install-chromium.sh as root"
        )
    done = subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=1200)
    found = shutil.which("chromium")
    if not found:
        tail = " ".join((done.stdout + done.stderr).split()[-40:])
        pytest.skip(
            f"chromium cannot be installed here ({script.name} exit {done.returncode}: {tail})"
        )
    return found


def browse(exe: str, tmp: Path, *args: str) -> subprocess.CompletedProcess[str]:
    profile = tmp / f"profile-{len(list(tmp.iterdir()))}"
    return subprocess.run(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            f"--user-data-dir={profile}",
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "HOME": str(tmp)},
    )


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def test_html_report_in_chromium(paper: Path, chromium: str, tmp_path: Path) -> None:
    BUILD.mkdir(exist_ok=True)
    html = BUILD / "paper-audit.html"
    png = BUILD / "paper-audit.png"
    run = uatm_run(tmp_path, "audit", "report", str(paper), "-o", str(html))
    assert run.code == 0, run.err
    png.unlink(missing_ok=True)
    url = html.resolve().as_uri()
    shot = browse(chromium, tmp_path, f"--screenshot={png}", "--window-size=1280,2400", url)
    assert png.exists(), shot.stderr[-2000:]
    assert png_size(png) == (1280, 2400)
    assert png.stat().st_size > 50_000  # a page with pictures and text, not a blank one

    dumped = browse(chromium, tmp_path, "--dump-dom", url)
    assert dumped.returncode == 0, dumped.stderr[-2000:]
    dom = Dom()
    dom.feed(dumped.stdout)
    assert "network" in dom.ids and dom.ids["network"].get("data-figure") == "network"
    assert dom.ids["network"].get("data-vertiports") == "7"
    corridors = [a for t, a in dom.tags if t == "line" and a.get("class") == "corridor"]
    assert len(corridors) == 4
    dots = {
        a.get("data-agent"): a.get("data-rerouted")
        for t, a in dom.tags
        if a.get("class") == "agent-dot"
    }
    assert dots == {str(a): "true" for a in REROUTED}
    assert any(a.get("class") == "coverage" for _, a in dom.tags)
    order = f"order-{ORDER_LINE}"
    assert order in dom.ids
    assert "UATM 1, the corridor from vp2 to vp3 is congested." in dom.inside(order)
    assert f"messages-{ORDER_LINE}" in dom.ids
    for a in REROUTED:
        section = f"agent-{a}"
        assert dom.ids[section].get("data-rerouted") == "true"
        assert "vp1 -> vp2 -> vp7 -> vp3" in dom.inside(section)
        why = f"why-{ORDER_LINE}-agent-{a}"
        assert dom.ids[why].get("class") == "justification"
        steps = dom.inside(why)
        assert f"Order 1 reroutes agent {a}" in steps
        assert f"agent {a} is at waypoint" in steps
    assert "pending" in dom.ids and "never acknowledged" in dom.inside("pending")


# ------------------------------------------------------------------ groups by shape


def crowded(n: int, seed: int) -> str:
    """The paper's network with agents 1..n at seeded waypoints of vp1 -> vp2, all
    flying vp1 -> vp2 -> vp3 (many agents at each waypoint: many alike)."""
    import random

    from generator import make_scenario, paper

    rng = random.Random(seed)
    base = paper()
    return make_scenario(
        vertiports=base.vertiports,
        uatms=base.uatms,
        agents=range(1, n + 1),
        edges={(u, v): k for u, v, k in base.edges},
        cover=base.cover,
        covered={(u, v, m): (lo, hi) for u, v, m, lo, hi in base.covered},
        locs={a: (1, 2, rng.randint(1, 20)) for a in range(1, n + 1)},
        plans={a: (1, 2, 3) for a in range(1, n + 1)},
        style="paper",
    ).to_asp()


@pytest.mark.parametrize("seed", [1, 2])
def test_report_groups_explanations_by_shape(tmp_path: Path, seed: int) -> None:
    """A report of 200 agents' reroutes writes one explanation per shape, and every
    agent's explanation comes back from its group step for step: the same as its
    part of the whole graph (what the report wrote per agent before), and the
    same as the explainer's own ``why`` of that agent alone."""
    import argparse

    from assistant.audit import journal
    from assistant.audit.model import agent_justification, audit_data, sub_explanation
    from assistant.dialogue.session import Session
    from assistant.explain.explainer import numbered
    from assistant.world.facts import fn
    from assistant.world.scenario import load_scenario

    scenario = tmp_path / "crowded.lp"
    scenario.write_text(crowded(200, seed), encoding="utf-8")
    path = tmp_path / "j.jsonl"
    s = Session(load_scenario(scenario), speaker=3)
    journal.attach(s, argparse.Namespace(journal=path, command="chat"))
    s.handle("UATM 1, the corridor from vp2 to vp3 is congested.")
    data = audit_data(read_journal(path))
    [order] = data["orders"]
    rerouted = [r["agent"] for r in order["reroutes"]]
    assert len(rerouted) == 200
    j = order["justification"]
    # groups are used: fewer explanations written than agents, each agent in one group
    assert len(j["agents"]) < len(rerouted) / 2
    members = [a for g in j["groups"] for a in g["agents"]]
    assert sorted(members) == sorted(rerouted)
    assert {str(g["first"]) for g in j["groups"]} == set(j["agents"])
    # the journal wrote the graph of each group's first agent only
    turns = [json.loads(line) for line in lines_of(path)]
    decided = [t for t in turns if t.get("decision")]  # (the last line is the seal)
    record = decided[-1]["decision"]["justification"]
    assert record["groups"] == j["groups"] and record["atoms"] == [
        f"rerouted(1,{a})" for a in rerouted
    ]
    # the whole graph, as the journal wrote it before, and the explainer alone
    ex = journal.explainer_of(s)
    atoms = [fn("rerouted", 1, a) for a in rerouted]
    whole = ex.why(*atoms)
    for a, atom in zip(rerouted, atoms):
        got = agent_justification(order, a)
        assert got is not None
        part = sub_explanation(whole, str(atom))
        assert part is not None
        assert got["steps"] == [st.to_json() for st in part.steps], a
        assert got["numbered"] == numbered(part)
        alone = ex.why(atom)
        assert [(st["text"], st["source"], st["holds"]) for st in got["steps"]] == [
            (st.text, st.source, st.holds) for st in alone.steps
        ], a
    # the Markdown report writes each group's explanation once, with its agents
    md = tmp_path / "r.md"
    run = uatm_run(tmp_path, "audit", "report", str(path), "-o", str(md))
    assert run.code == 0, run.err
    text = md.read_text()
    assert text.count("#### Why agent") == len(j["groups"])
    # and why of an agent that is not its group's first is its own explanation
    g = next(g for g in j["groups"] if len(g["agents"]) > 1)
    other = g["agents"][-1]
    run = uatm_run(tmp_path, "audit", "why", str(path), f"agent {other} route change at step 2")
    assert run.code == 0, run.err
    mine = agent_justification(order, other)
    assert mine is not None
    assert run.out.splitlines()[2:-1] == mine["numbered"]
    assert f"agent {other} " in run.out and f"agent {g['first']} " not in run.out


@settings(max_examples=300, deadline=None)
@given(
    st.text(alphabet="0123456789 ag(),:", max_size=40),
    st.integers(min_value=0, max_value=120),
    st.integers(min_value=0, max_value=120),
)
def test_cut_and_renamed_find_the_same_numbers(text: str, agent: int, other: int) -> None:
    """A shape cuts the agent's number where it stands alone, and an explanation is
    renamed at those places, no other: inside a longer number it stays."""
    from assistant.audit.model import renamed
    from assistant.explain.explainer import Explanation, Step
    from assistant.explain.shapes import cut

    pieces = cut(text, agent)
    assert str(agent).join(pieces) == text
    step = Step(1, text, True, text, "", None, ())
    [again] = renamed(Explanation((step,), (1,)), agent, other).steps
    assert again.text == again.atom == str(other).join(pieces)
    for piece, after in zip(pieces, pieces[1:]):
        assert not piece[-1:].isdigit() and not after[:1].isdigit()
