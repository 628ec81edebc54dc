"""What a new control costs (issue 19): every statement of the encodings given when
it is opened, against each part's statements given when it first grounds the part
(``reason.LAZY``).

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

with ``LAZY`` on and off, alternated run by run in one process, so that the
machine's drift falls on both.

    .venv/bin/python benchmarks/opens.py [--tiers paper,S,M] [--runs 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from figures import alternated, median, median_of, table  # noqa: E402
from tiers import TIERS, WORK, plan_tier, report_sentence, scenario_file  # noqa: E402

MODES = ("at open", "lazy")


def measure(path: Path, plan: dict[str, Any], mode: str) -> dict[str, float]:
    """The three figures on ``path`` with the statements given ``mode``, in seconds."""
    from assistant.dialogue.session import Session
    from assistant.world import reason
    from assistant.world.scenario import load_scenario

    reason.LAZY = mode == "lazy"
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
        reason.LAZY = True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tiers", default="paper,S,M")
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    tiers = {t.name: t for t in TIERS if t.name in args.tiers.split(",")}
    files = {n: (scenario_file(t, WORK), plan_tier(n)) for n, t in tiers.items()}
    rows = alternated(list(tiers), MODES, args.runs, lambda n, mode: measure(*files[n], mode))
    for line in table(rows, ["tier", "measured", "at open (ms)", "lazy (ms)", "lazy / at open"]):
        print(line)


if __name__ == "__main__":
    main()
