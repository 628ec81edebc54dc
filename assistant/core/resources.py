"""The one loader for ``grammar/`` and ``encodings/``.

In a checkout they live at the top of the repository, where domain experts edit
them; in an installed wheel they are shipped inside the package as
``assistant/_data/grammar`` and ``assistant/_data/encodings``.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent.parent  # assistant/


@cache
def data_dir(name: str) -> Path:
    """The folder ``grammar`` or ``encodings``, wherever the package was installed."""
    for candidate in (_PACKAGE / "_data" / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"the {name}/ folder is missing from this installation")


def grammar_path(name: str = "manager.lark") -> Path:
    """Path of a grammar file."""
    return data_dir("grammar") / name


def encoding_path(name: str) -> Path:
    """Path of an encoding file (``domain.lp``) or scenario (``scenarios/paper.lp``)."""
    return data_dir("encodings") / name


def default_scenario() -> Path:
    """The built-in paper scenario."""
    return encoding_path("scenarios/paper.lp")
