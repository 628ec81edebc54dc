"""Explanation audit reports: ``uatm audit verify|report|why JOURNAL``."""

from __future__ import annotations

import argparse
from typing import Any


def register(sub: Any) -> None:
    """Add ``uatm audit`` to the command line."""
    parser: argparse.ArgumentParser = sub.add_parser(
        "audit", help="check and report a session journal"
    )
    parser.set_defaults(run=lambda args: 2)
