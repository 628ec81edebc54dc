"""Time per step of the simulation: multi-shot grounding against re-grounding.

The 1,000-agent generated scenario (``uatm scenario generate --vertiports 100
--agents 1000 --uatms 10 --steps 50 --seed 1``) is advanced 50 steps with
``Next step.`` (issue 5): each step grounds only ``settle(t - 1)``, ``step(t)``
and the deliveries it brings. Beside it, the same state is built from scratch at
some steps (a new control, ``base``, then every step again), as a session that
re-grounded its whole history for every sentence would. Figures, not a test::

    .venv/bin/python benchmarks/steps.py            # 1,000 agents, 50 steps
    .venv/bin/python benchmarks/steps.py --quick    # 200 agents, 20 steps

Targets: the 50th step no slower than 1.5x the 5th, and at least 5x faster than
re-grounding by step 50. The session grounds its steps in windows
(docs/semantics.md, "Windows"): the steps that open a new window are listed
with what they cost, and the mean of the last ten steps is set beside the mean
of the first ten, windows included. ``--one-control`` measures one control for
the whole session (no windows), for comparison.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from assistant.dialogue.session import Session  # noqa: E402
from assistant.world.facts import session_facts  # noqa: E402
from assistant.world.generate import generate_scenario  # noqa: E402
from assistant.world.reason import Reasoner, resident_bytes  # noqa: E402
from assistant.world.scenario import load_scenario  # noqa: E402


def scenario_file(agents: int, vertiports: int, steps: int) -> Path:
    out = ROOT / "build" / "bench" / f"steps-{agents}.lp"
    out.parent.mkdir(parents=True, exist_ok=True)
    sc = generate_scenario(vertiports=vertiports, agents=agents, uatms=10, steps=steps, seed=1)
    out.write_text(sc.to_asp(), encoding="utf-8")
    return out


def from_scratch(session: Session, step: int) -> float:
    """Seconds to build the state at ``step`` in a new control."""
    began = time.perf_counter()
    reasoner = Reasoner(session.scenario, window=0)
    reasoner.reset(session_facts(session.start), session.start)
    while reasoner.now is not None and reasoner.now < step:
        reasoner.advance()
    return time.perf_counter() - began


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="200 agents, 20 steps")
    parser.add_argument("--one-control", action="store_true", help="no windows")
    args = parser.parse_args(argv)
    agents, vertiports, steps = (200, 40, 20) if args.quick else (1000, 100, 50)
    path = scenario_file(agents, vertiports, steps)
    session = Session(load_scenario(path))
    if args.one_control:
        session.reasoner.window = 0
    session.handle("Which agents are covered by UATM 1?")  # ground the start
    per_step: dict[int, float] = {}
    opened: dict[int, float] = {}
    for _ in range(steps - 1):
        windows = len(session.reasoner.controls)
        began = time.perf_counter()
        reply = session.handle("Next step.")
        per_step[session.now] = time.perf_counter() - began
        if len(session.reasoner.controls) > windows:
            opened[session.now] = per_step[session.now]
        if not reply.ok:
            print(f"step {session.now}: {reply.text}", file=sys.stderr)
            return 1
    last = session.now
    held = resident_bytes()
    marks = sorted({2, 5, 10, 20, 30, 40, last} & set(per_step))
    mode = "one control" if args.one_control else f"windows (factor {session.reasoner.window:g})"
    print(f"# Steps: {agents} agents, {vertiports} vertiports, steps 1..{last}, {mode}")
    print()
    print("| step | incremental (ms) | re-grounded from scratch (ms) | ratio |")
    print("|---:|---:|---:|---:|")
    ratios: dict[int, float] = {}
    for t in marks:
        scratch = statistics.median(from_scratch(session, t) for _ in range(3))
        ratios[t] = scratch / per_step[t]
        print(f"| {t} | {per_step[t] * 1000:.1f} | {scratch * 1000:.1f} | {ratios[t]:.1f}x |")
    print()
    fifth = per_step.get(5, per_step[min(per_step)])
    flat = per_step[last] / fifth
    print(
        f"- step {last} / step 5: {flat:.2f}x (target <= 1.5x: {'met' if flat <= 1.5 else 'missed'})"
    )
    print(
        f"- re-grounding / incremental at step {last}: {ratios[last]:.1f}x "
        f"(target >= 5x: {'met' if ratios[last] >= 5 else 'missed'})"
    )
    print(f"- median step: {statistics.median(per_step.values()) * 1000:.1f} ms")
    ordered = [per_step[t] for t in sorted(per_step)]
    first, final = statistics.mean(ordered[:10]), statistics.mean(ordered[-10:])
    print(
        f"- mean of the last 10 steps / the first 10 (windows opened included): "
        f"{final * 1000:.1f} / {first * 1000:.1f} ms = {final / first:.2f}x"
    )
    if opened:
        listed = ", ".join(f"{t} ({v * 1000:.0f} ms)" for t, v in sorted(opened.items()))
        print(f"- steps that opened a new window: {listed}")
    print(f"- controls at the end: {len(session.reasoner.controls)}")
    print(f"- resident memory after the last step: {held / (1 << 20):,.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
