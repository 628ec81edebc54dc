"""Errors the assistant reports to a person: one line, never a traceback."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class InputError(Exception):
    """A sentence that cannot be understood or acted on.

    ``column`` is 1-based (0 when the error is not tied to a place in the
    sentence); ``expected`` lists what would have been understood there, spelled
    as a manager types it; ``suggestion`` is a sentence that would work.
    """

    message: str
    column: int = 0
    expected: tuple[str, ...] = field(default_factory=tuple)
    suggestion: str = ""

    def __str__(self) -> str:
        return self.message

    def one_line(self) -> str:
        """The whole error on one line: where, what was expected, a suggestion."""
        message = _line(self.message)
        if self.expected or self.suggestion:
            message = message.rstrip(".")
        parts = [f"column {self.column}: {message}" if self.column else message]
        if self.expected:
            words = [f'"{w}"' for w in self.expected]
            listed = words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]
            parts.append("expected " + listed)
        if self.suggestion:
            parts.append(f"try: {_line(self.suggestion)}")
        return "; ".join(parts)


def _line(text: str) -> str:
    """Text on one line: line breaks and other white space folded to one space."""
    return " ".join(text.split())


@dataclass
class ScenarioError(Exception):
    """A scenario that does not make sense: the offending statement and where."""

    message: str
    file: str = ""
    line: int = 0

    def __str__(self) -> str:
        where = (
            f"{self.file}:{self.line}: "
            if self.file and self.line
            else (f"{self.file}: " if self.file else "")
        )
        return f"{where}{self.message}"
