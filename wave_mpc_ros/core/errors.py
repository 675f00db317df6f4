"""User-facing input errors: one line naming the file, the place and the reason."""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Bad user input (file, parameter, argument).

    ``str(err)`` is a single line ``source:line: field: reason`` with the parts
    that are known; command-line front ends print it and exit with code 2.
    """

    def __init__(
        self,
        reason: str,
        *,
        source: str | Path | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        # One line whatever the underlying library wrote (YAML errors span lines).
        self.reason = " ".join(str(reason).split())
        self.source = str(source) if source is not None else None
        self.line = line
        self.field = field
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.source:
            where = self.source
            if self.line is not None:
                where += f":{self.line}"
            where += ": "
        elif self.line is not None:
            where = f"line {self.line}: "
        fld = f"{self.field}: " if self.field else ""
        return f"{where}{fld}{self.reason}"
