"""The package's one exception type for bad input."""

from __future__ import annotations

import enum
import reprlib
from typing import Any


class _Missing(enum.Enum):
    """The type of `MISSING` (an enum member: one object, picklable, typed)."""

    MISSING = "missing"

    def __repr__(self) -> str:
        return "MISSING"


MISSING = _Missing.MISSING
"""The value of an `InputError` for a field that is absent (a required key):
the message then shows no "(got ...)", since nothing was given."""


class InputError(ValueError):
    """Bad input: names the field and the offending value.

    The message reads ``"{field}: {why} (got {value})"``, or ``"{field}: {why}"``
    when ``value`` is `MISSING` (a required key that is absent). The CLI turns
    it into exit status 2 with nothing written.
    """

    def __init__(self, field: str, value: Any, why: str) -> None:
        self.field = field
        self.value = value
        self.why = why
        got = "" if value is MISSING else f" (got {_short(value)})"
        super().__init__(f"{field}: {why}{got}")

    def __reduce__(self) -> tuple[Any, ...]:
        # ValueError pickles its args (the message); rebuild from the three parts instead
        return (type(self), (self.field, self.value, self.why))


_REPR = reprlib.Repr()  # Python 3.11's Repr takes no arguments: set its limits one by one
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict = 4, 6, 6
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 200, 40, 200  # file paths stay whole


def _short(value: Any, limit: int = 240) -> str:
    # reprlib never builds the whole repr of a huge value (a list from a hostile file)
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
