"""The package's one exception type for bad input."""

from __future__ import annotations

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


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
