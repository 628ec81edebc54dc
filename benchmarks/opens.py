"""What a new control costs (issue 19): every statement of the encodings given when
it is opened, against each part's statements given when it first grounds the part
(``reason.LAZY``); and (``--compare carry``) the opening parts grounded in every
control, against a control opened again given the atoms they derived (``reason.CARRY``).

clingo prepares every statement a control holds at its next ground call, grounded
or not, so a control that never grounds an order or a question form still paid
for their rules. Controls are opened for every session, every window, and every
rebuild after an order that is not kept (refused, dropped at its readback, a
what-if). This measures, on each tier:

- a control opened (``Reasoner._open``: the scenario, ``base``, ``state(0)``, the
  network's layers);
- a question asked after a what-if (``What if ... is congested?``), which grounds
  the session again without it;
- a fresh session's congestion report end to end;

with ``LAZY`` (or ``CARRY``) on and off, alternated run by run in one process, so
that the machine's drift falls on both.

    .venv/bin/python benchmarks/opens.py [--tiers paper,S,M] [--runs 5] [--compare carry]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from figures import median, median_of  # noqa: E402
from tiers import ab_on_tiers, report_sentence  # noqa: E402

#: The ways compared: ``LAZY`` off and on (``CARRY`` off), ``CARRY`` off and on.
MODES = {"lazy": ("at open", "lazy"), "carry": ("grounded", "carried")}


def measure(path: Path, plan: dict[str, Any], mode: str) -> dict[str, float]:
    """The three figures on ``path`` with the statements given ``mode``, in seconds."""
    from assistant.dialogue.session import Session
    from assistant.world import reason
    from assistant.world.scenario import load_scenario

    reason.LAZY = mode != "at open"
    reason.CARRY = mode == "carried"
    try:
        scenario = load_scenario(path)
        x, y = plan["corridor"]
        what_if = f"What if the corridor from vp{x} to vp{y} is congested?"
        question = f"Which agents are covered by UATM {plan['uatm']}?"
        session = Session(scenario, speaker=plan["speaker"])
        session.handle(question)

        def rebuilt() -> None:
            session.handle(what_if)
            t = time.perf_counter()
            session.handle(question)
            taken.append(time.perf_counter() - t)

        taken: list[float] = []
        for _ in range(5):
            rebuilt()

        def report() -> None:
            Session(scenario, speaker=plan["speaker"]).handle(report_sentence(plan))

        return {
            "control opened": median_of(session.reasoner._open, 10),
            "question after a what-if": median(taken),
            "report on a fresh session": median_of(report, 3),
        }
    finally:
        reason.LAZY = reason.CARRY = True


def main() -> None:
    ab_on_tiers(__doc__, MODES, measure)


if __name__ == "__main__":
    main()
