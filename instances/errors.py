"""The one error type for bad user input: it names the field and the reason."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: ``field`` says where, ``reason`` says what; the CLI exits with code 2."""

    def __init__(self, field: str, reason: str, source: str | None = None) -> None:
        self.field = field
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {reason}")


class InstanceError(InputError):
    """A problem in an instance file or in generator options."""
