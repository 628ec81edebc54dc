"""The session journal: every turn, append-only, each line chained to the last."""

from __future__ import annotations

import argparse

from .session import Session


def attach(session: Session, args: argparse.Namespace) -> None:
    """Journal ``session`` as the command line asks (``--journal``, ``--resume``)."""
