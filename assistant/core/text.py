"""Text as it may reach a terminal: what the interfaces print and the audit
commands write to the console (a sentence may hold ESC, NUL or bidirectional
controls that move the cursor or reorder the screen)."""

from __future__ import annotations

__all__ = ["safe"]

#: Characters that are not control characters but reorder or hide text on a terminal.
_INVISIBLE = frozenset("\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def _escaped(c: str) -> str:
    code = ord(c)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def safe(text: str) -> str:
    """``text`` as it may reach a terminal: every control character but the line
    break (C0, DEL, C1) and every bidirectional control written as an escape
    (``\x1b``, ``\x00``, ``\u202e``); the rest as it is."""
    if text.isprintable() and not _INVISIBLE.intersection(text):
        return text
    return "".join(
        _escaped(c)
        if c != "\n" and ((not c.isprintable() and _control(c)) or c in _INVISIBLE)
        else c
        for c in text
    )


def _control(c: str) -> bool:
    code = ord(c)
    return code < 0x20 or 0x7F <= code < 0xA0
