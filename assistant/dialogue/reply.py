"""Structured replies: what the assistant answers, before any rendering.

``Reply.to_json()`` gives the public ``--json`` fields (``input``, ``ok``,
``kind``, ``text``, ``agents``, ``reroutes``, ``unreachable``, ``unable``,
``error``); scripts depend on them: extend, never rename or drop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from assistant.core.errors import InputError

ANSWER = "answer"
ORDER = "order"
EXPLANATION = "explanation"
#: Time advanced: ``extra["steps"]`` lists what each step brought.
STEP = "step"
ERROR = "error"


@dataclass(frozen=True)
class Reroute:
    """A new route for one agent: from the start of its current corridor."""

    agent: int
    step: int
    route: tuple[int, ...]
    via: tuple[int, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "agent": self.agent,
            "step": self.step,
            "route": list(self.route),
            "via": list(self.via),
        }


@dataclass(frozen=True)
class Unable:
    """An agent an order concerns but cannot reroute, and why (in English)."""

    agent: int
    reason: str

    def to_json(self) -> dict[str, Any]:
        return {"agent": self.agent, "reason": self.reason}


@dataclass(frozen=True)
class Reply:
    """One reply to one sentence."""

    input: str
    ok: bool
    kind: str
    text: str
    agents: tuple[int, ...] | None = None
    reroutes: tuple[Reroute, ...] | None = None
    unreachable: tuple[int, ...] | None = None
    unable: tuple[Unable, ...] | None = None
    error: InputError | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The reply as the ``--json`` object."""
        data: dict[str, Any] = {
            "input": self.input,
            "ok": self.ok,
            "kind": self.kind,
            "text": self.text,
        }
        if self.agents is not None:
            data["agents"] = list(self.agents)
        if self.reroutes is not None:
            data["reroutes"] = [r.to_json() for r in self.reroutes]
        if self.unreachable is not None:
            data["unreachable"] = list(self.unreachable)
        if self.unable is not None:
            data["unable"] = [u.to_json() for u in self.unable]
        if self.error is not None:
            data["error"] = {
                "message": self.error.message,
                "column": self.error.column,
                "expected": list(self.error.expected),
                "suggestion": self.error.suggestion,
            }
        data.update(self.extra)
        return data


def error_reply(text: str, error: InputError) -> Reply:
    """The reply to a sentence that was not understood or could not be acted on."""
    return Reply(input=text, ok=False, kind=ERROR, text=error.one_line(), error=error)
