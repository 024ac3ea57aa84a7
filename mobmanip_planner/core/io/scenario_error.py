"""The error of an input file that cannot be used, and its messages: one line that names the key
and quotes the bad value, never the whole of it."""

from __future__ import annotations

from ..base.errors import InputError


class ScenarioError(InputError):
    """A scenario file or value that cannot be used; the message says which key and why."""


MAX_MESSAGE_VALUE_CHARS = 60  #: a bad value is quoted in a message up to this length
MAX_MESSAGE_CHARS = 400  #: one error line is at most this long


def short(value, limit: int = MAX_MESSAGE_VALUE_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters (a bad value is never printed whole)."""
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - e.g. an int too long for str()
        text = f"<{type(value).__name__}>"
    text = text.replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_line(message: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """A message on one line of at most ``limit`` characters."""
    text = " ".join(str(message).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."
