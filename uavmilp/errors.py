"""The package's one exception type for bad input."""

from __future__ import annotations

import reprlib
from typing import Any


class InputError(ValueError):
    """Bad input: names the field and the offending value.

    The CLI turns it into exit status 2 with nothing written.
    """

    def __init__(self, field: str, value: Any, why: str) -> None:
        self.field = field
        self.value = value
        self.why = why
        super().__init__(f"{field}: {why} (got {_short(value)})")


_REPR = reprlib.Repr()  # Python 3.11's Repr takes no arguments: set its limits one by one
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict = 4, 6, 6
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 200, 40, 200  # file paths stay whole


def _short(value: Any, limit: int = 240) -> str:
    # reprlib never builds the whole repr of a huge value (a list from a hostile file)
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
