"""The fixed cost of a ground call (issue 19): the encodings as written against
the text the grounder is given (``encodings.grounding_text``: anonymous variables of
positive body literals named).

gringo turns a body literal with an anonymous variable into a projection whose
auxiliary rule belongs to no program part, so every ground call grounds it
again, whichever parts it is given, and so does every backend block (the facts
of an order or a question). This measures, on each tier's session after a
congestion report and a few steps:

- an empty ground call (a part with no rules; what every call pays);
- a backend block adding one fact (what every call with facts pays on top);
- a question (``Which agents are covered by UATM m?``) end to end, and one step;

with the control grounded from either text, alternated run by run in one
process, so that the machine's drift falls on both.

    .venv/bin/python benchmarks/ground_calls.py [--tiers paper,S,M] [--runs 5]
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from figures import median_of  # noqa: E402
from tiers import ab_on_tiers, report_sentence  # noqa: E402

#: The two texts: as the encodings are written, and as the grounder is given them.
TEXTS = ("written", "given")


def measure(path: Path, plan: dict[str, Any], text: str) -> dict[str, float]:
    """One session on ``path`` grounded from ``text``: the four figures, in seconds."""
    import clingo
    from clingo import Function, Number

    from assistant.dialogue.session import Session
    from assistant.world import encodings
    from assistant.world.scenario import load_scenario

    given = encodings.grounding_text
    if text == "written":
        encodings.grounding_text = encodings.encoding_text  # type: ignore[assignment]
    try:
        session = Session(load_scenario(path), speaker=plan["speaker"])
        for sentence in (report_sentence(plan), "Next step.", "Next step."):
            session.handle(sentence)
        ctl: clingo.Control = session.reasoner.controls[-1]
        ctl.add("empty", ["n"], "")
        count = [0]

        def empty() -> None:
            count[0] += 1
            ctl.ground([("empty", [Number(count[0])])])

        def block() -> None:
            count[0] += 1
            with ctl.backend() as backend:
                backend.add_rule([backend.add_atom(Function("unread", [Number(count[0])]))])

        empty()  # the first call after an ``add`` also reads the program again
        question = f"Which agents are covered by UATM {plan['uatm']}?"
        return {
            "empty ground call": median_of(empty, 30),
            "backend block": median_of(block, 30),
            "question": median_of(lambda: session.handle(question), 5),
            "step": median_of(lambda: session.handle("Next step."), 3),
        }
    finally:
        encodings.grounding_text = given


def main() -> None:
    ab_on_tiers(__doc__, TEXTS, measure)


if __name__ == "__main__":
    main()
