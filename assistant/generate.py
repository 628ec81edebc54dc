"""Generated scenarios in the paper's vocabulary: ``uatm scenario generate``."""

from __future__ import annotations

import argparse
from typing import Any


def register(sub: Any) -> None:
    """Add ``uatm scenario`` to the command line."""
    parser: argparse.ArgumentParser = sub.add_parser("scenario", help="generate scenarios")
    parser.set_defaults(run=lambda args: 2)
