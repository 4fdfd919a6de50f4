"""`short_repr`: how every error message echoes an input value (bounded time, bounded length, one line)."""

from __future__ import annotations

import reprlib
from typing import Any

_repr = reprlib.Repr()
_repr.maxlevel = 3
_repr.maxlist = _repr.maxtuple = _repr.maxset = _repr.maxfrozenset = _repr.maxdict = 6
_repr.maxstring = _repr.maxother = 60
_repr.maxlong = 40

#: The default of `short_repr`'s `limit`, and of `planners.limits.InputLimits.message_chars` (which reads it
#: from here: limits imports params, which imports this module, so this module imports neither).
MESSAGE_CHARS = 80


def short_repr(value: Any, limit: int | None = None) -> str:
    """`repr(value)` in bounded time and at most `limit` characters (default `MESSAGE_CHARS`, the default
    of `planners.limits.InputLimits.message_chars`), on one line."""
    n = int(MESSAGE_CHARS if limit is None else limit)
    try:
        text = _repr.repr(value)
    except Exception:  # a value whose repr fails: name its type
        text = f"<{type(value).__name__}>"
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    return text if len(text) <= n else text[: max(1, n - 3)] + "..."


def one_line(message: str) -> str:
    """`message` with every run of whitespace (newlines included) folded into one space."""
    return " ".join(str(message).split())
