"""Attacks on the assistant (issue 17), each written as the attack, each refused.

A hostile scenario file (``#const`` rewriting the encodings, ``/dev/zero``), a
hostile journal (cut short, edited with the plain chain recomputed, reordered),
a second writer of the same journal, numbers beyond what clingo holds, and
control characters meant for the terminal.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from assistant.errors import ScenarioError
from assistant.resources import default_scenario
from assistant.scenario import load_scenario
from assistant.session import Session

VP1_CLOSES = "UATM 1, the corridor from vp2 to vp3 is congested."


def _paper_with(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "hostile.lp"
    text = default_scenario().read_text(encoding="utf-8")
    path.write_text(text.rstrip("\n") + "\n" + extra, encoding="utf-8")
    return path


# ------------------------------------------------------------------ #const


def test_vp1_may_not_close_a_corridor_of_vp2_and_vp3() -> None:
    """The order the ``#const r=99.`` attack wants through is refused without it."""
    session = Session(load_scenario(default_scenario()), speaker=1)
    reply = session.handle(VP1_CLOSES)
    assert not reply.ok and not session.orders, reply.text


@pytest.mark.parametrize("const", ["r=99", "s=1", "t=3", "not_integer=foo", "n = 3"])
def test_a_scenario_may_not_set_a_constant(tmp_path: Path, const: str) -> None:
    path = _paper_with(tmp_path, f"#const {const}.\n")
    line = len(path.read_text(encoding="utf-8").splitlines())
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert caught.value.line == line and caught.value.file == str(path)
    name = const.split("=")[0].strip()
    assert f"#const {name} is not allowed" in caught.value.message


def test_a_constant_among_facts_is_refused_at_its_line(tmp_path: Path) -> None:
    path = tmp_path / "c.lp"
    path.write_text("vp(a).\n#const not_integer=foo.\nvp(1).\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="#const not_integer is not allowed") as caught:
        load_scenario(path)
    assert caught.value.line == 2


def test_the_constant_attack_as_a_session_would_meet_it(tmp_path: Path) -> None:
    """Were the scenario loaded, vp1's order would go through: it must not load."""
    path = _paper_with(tmp_path, "#const r=99.\n")
    with pytest.raises(ScenarioError, match="parameter of the encodings"):
        Session(load_scenario(path), speaker=1).handle(VP1_CLOSES)
