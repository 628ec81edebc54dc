"""The handlers of time (``Next step.``, ``Run to step N.``, ``Run until agent A
lands.``) and of ``Show the messages``: the move grounded step by step, landings
decided by the encodings (``no_landing/4``, ``run_ends/4``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from clingo import Number, Symbol

from assistant.core.errors import InputError
from assistant.dialogue.reply import ANSWER, STEP, Reply
from assistant.dialogue.why import why_messages
from assistant.language.clauses import NextStep, RunTo, RunUntilLands, ShowMessages, Utterance
from assistant.world.facts import fn
from assistant.world.timeline import Message, StepReport, carried_rows, messages, step_report

if TYPE_CHECKING:
    from assistant.dialogue.session import Session


#: The most steps one sentence may advance time by.
STEP_LIMIT = 200


def _step_atoms(report: StepReport, fresh: Sequence[Symbol]) -> list[Symbol]:
    """What ``Why?`` explains of a step: the atoms of the events its report
    tells, or, when it tells none, the agents' positions."""
    told = {(e.kind, e.agent) for e in report.events}
    late = ("delivered_late", "lapsed")  # (order, agent, step); the others (agent, step, ...)
    events = []
    for atom in fresh:
        args = atom.arguments
        if atom.name not in {kind for kind, _ in told} or len(args) < 3:
            continue
        agent, step = (args[1], args[2]) if atom.name in late else (args[0], args[1])
        if (atom.name, agent.number) in told and step == Number(report.step):
            events.append(atom)
    if events:
        return sorted(events)
    return sorted(a for a in fresh if a.name == "pos" and a.arguments[1] == Number(report.step))


def advance(
    session: Session, utterance: Utterance, clause: NextStep | RunTo | RunUntilLands
) -> Reply:
    """``Next step.``, ``Run to step N.``, ``Run until agent A lands.``: the
    reasoner grounds one step at a time; a run that cannot end is refused
    and changes nothing.

    A run stopped by Ctrl-C (``KeyboardInterrupt``) or a limit of the
    reasoning stands at the last step it completed and says so (``Stopped
    at step 9 of 200: interrupted.``, ``extra["stopped"]``; ``ok`` false);
    stopped before its first step, it changes nothing and the interrupt or
    the limit's error goes on. ``stop_after`` replays a stopped run."""
    if session.pending is not None:
        raise InputError("an order is waiting for your readback", suggestion="correct")
    start = session.now
    if isinstance(clause, NextStep):
        target = start + 1
    elif isinstance(clause, RunTo):
        target = clause.step
        if target <= start:
            raise InputError(
                f"it is already step {start}; time only runs forward",
                suggestion=f"Run to step {start + 1}.",
            )
        if target - start > STEP_LIMIT:
            raise InputError(
                f"Unable: at most {STEP_LIMIT} steps at a time (step {target} is "
                f"{target - start} steps away)",
                suggestion=f"Run to step {start + STEP_LIMIT}.",
            )
    else:
        target = start + STEP_LIMIT
        _can_land(session, clause.agent)
    replayed, session.stop_after = session.stop_after, None
    reasoner = session._reasoner()
    #: Each step done: its report, its messages and its event atoms.
    done: list[tuple[StepReport, list[Message], list[Symbol]]] = []
    stop = ""
    stopped: tuple[str, str] | None = None  # (by, reason): the run did not end
    busy = False  # within a step: what the reasoner holds of it is not whole
    deadline = reasoner.deadline
    try:
        while session.now < target:
            if replayed is not None and session.now >= replayed[0]:
                stopped = (replayed[1], replayed[2])
                break
            # The limits are checked between steps, where the run can stop
            # cleanly; within a step, the reasoner's own checks allow it one
            # more time limit before they stop it (and the step is taken back).
            reasoner.deadline = deadline
            reasoner._check_limits()
            if deadline is not None:
                reasoner.deadline = deadline + reasoner.time_limit
            busy = True
            t = session.now + 1
            before = carried(session, session.now)
            reasoner.advance()
            fresh = reasoner.fresh
            report = step_report(t, fresh, before)
            said = messages([a for a in fresh if a.name == "message"], t, session._outcomes())
            done.append((report, said, fresh))  # the step is done
            session.now = t
            session.world_.version += 1
            session._carry = (t, carried_rows(fresh, t))
            busy = False
            if isinstance(clause, RunUntilLands):
                stop = _landing_stop(session, clause.agent)
                if stop:
                    break
    except (InputError, KeyboardInterrupt) as error:
        # What stands is the last step done: time stops there (before the
        # sentence, when no step was done), and what the reasoner grounded of
        # the step under way is taken back (the session is grounded again).
        session.now = start + len(done)
        if busy:
            session._dirty = True
        if not done:
            raise
        if isinstance(error, InputError):
            stopped = ("limit", error.message.removeprefix("Unable: "))
        else:
            stopped = ("interrupt", "interrupted")
    finally:
        reasoner.deadline = deadline
    if isinstance(clause, RunUntilLands) and not stop and stopped is None:
        session.now = start
        session._dirty = True
        raise InputError(
            f"Unable, due to: agent {clause.agent} does not land within {STEP_LIMIT} steps; "
            f"time stays at step {start}",
            suggestion=f"Where is agent {clause.agent}?",
        )
    session._commit_turn()
    session._state = None
    session._what_if = None  # time moved: a what-if asked before is asked again
    reports = [report for report, _, _ in done]
    lines: list[str] = []
    waits = ("requests_takeoff", "requests_landing")
    for report in reports[:-1]:  # a run: what happened at each step, positions at the end
        news = tuple(e for e in report.events if e.kind not in waits)
        if news:
            lines += replace(report, events=news).lines()[:-1]
    if reports:
        lines += reports[-1].lines()
    if stop:
        lines.append(stop)
    extra: dict[str, Any] = {
        "step": session.now,
        "timeline": [r.to_json() for r in reports],
        "messages": [m.to_json() for _, said, _ in done for m in said],
    }
    if stopped is not None:
        by, reason = stopped
        if isinstance(clause, RunUntilLands):
            lines.append(
                f"Stopped at step {session.now}, before agent {clause.agent} landed: {reason}."
            )
        else:
            lines.append(f"Stopped at step {session.now} of {target}: {reason}.")
        extra["stopped"] = {"step": session.now, "target": target, "by": by, "reason": reason}
    if done:
        last, atoms = reports[-1].step, _step_atoms(reports[-1], done[-1][2])
        session._why_next = lambda session: (f"Step {last}:", session.explainer().why(*atoms))
    return Reply(utterance.text, stopped is None, STEP, "\n".join(lines), extra=extra)


def carried(session: Session, t: int) -> dict[str, set[tuple[int, ...]]]:
    """The (agent, vertiport) rows of ``arrived`` and ``landed`` at step ``t``
    (kept from the step's own atoms when time advanced to it in this control)."""
    if session._carry is not None and session._carry[0] == t and not session._dirty:
        return session._carry[1]
    model = session.reasoner.model()
    out: dict[str, set[tuple[int, ...]]] = {}
    for name in ("arrived", "landed"):
        out[name] = {(a, g) for (a, u, g) in model.rows(name, 3) if u == t}
    return out


def _landing_reason(session: Session, a: int, name: str) -> tuple[str, int] | None:
    """The first (reason, vertiport) of ``name/4`` of encodings/questions.lp
    (``no_landing``, ``run_ends``) for agent ``a`` now, asked as a question
    the assistant puts to itself (``World.probes``); None when none holds."""
    q, model = session._query(fn("lands", a), None, probe=True)
    found = sorted(
        (str(s.arguments[2]), s.arguments[3].number)
        for s in model.of(name, 4)
        if s.arguments[0].number == q and s.arguments[1].number == a
    )
    return found[0] if found else None


def _can_land(session: Session, a: int) -> None:
    """Refuse ``Run until agent A lands`` when time alone would not bring it
    down: what ``no_landing/4`` of encodings/questions.lp says."""
    found = _landing_reason(session, a, "no_landing")
    if found is None:
        return
    reason, v = found
    if reason == "landed":
        raise InputError(f"agent {a} has already landed at vp{v}")
    if reason == "arrived":
        raise InputError(
            f"Unable, due to: agent {a} waits over vp{v} for your landing clearance",
            suggestion=f"Agent {a}, cleared to land at vp{v}.",
        )
    if reason == "grounded":
        raise InputError(
            f"Unable, due to: agent {a} waits at vp{v} and has not been cleared for take-off",
            suggestion=f"Agent {a}, cleared for take-off.",
        )
    raise InputError(
        f"Unable, due to: agent {a} is not flying and not waiting to take off, so it will never land"
    )


def _landing_stop(session: Session, a: int) -> str:
    """Why a run until agent ``a`` lands stops now ('' to go on): what
    ``run_ends/4`` of encodings/questions.lp says at this step."""
    found = _landing_reason(session, a, "run_ends")
    if found is None:
        return ""
    reason, v = found
    if reason == "landed":
        return f"Agent {a} has landed at vp{v} (step {session.now})."
    return (
        f"Agent {a} waits over vp{v} for your landing clearance (step {session.now}): "
        f"say Agent {a}, cleared to land at vp{v}."
    )


def show_messages(session: Session, utterance: Utterance, clause: ShowMessages) -> Reply:
    """``Show the messages of step N.``: every message of the protocol at that step."""
    t = session.now if clause.step is None else clause.step
    if t > session.now:
        raise InputError(f"step {t} has not happened yet (it is step {session.now})")
    model = session.state_model()
    found = messages(model.of("message", 4), t, session._outcomes())
    session._commit_turn()
    session._why_next = why_messages(t)
    if not found:
        text = f"No messages at step {t}."
    else:
        text = f"Messages of step {t}:\n" + "\n".join(
            f"{i}. {m.text}" for i, m in enumerate(found, start=1)
        )
    return Reply(
        utterance.text, True, ANSWER, text, extra={"messages": [m.to_json() for m in found]}
    )
