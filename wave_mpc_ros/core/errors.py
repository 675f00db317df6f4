"""User-facing input errors: one line naming the file, the place and the reason."""

from __future__ import annotations

from pathlib import Path

#: The longest reason an error line quotes [characters].
MAX_REASON = 300


def printable(text: str) -> str:
    """``text`` with every character a terminal would act on (escape sequences,
    newlines, lone surrogates) written as its Python escape: a name read from a
    file can neither forge a line of output nor fail to print."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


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
        # One line whatever the underlying library wrote (YAML errors span lines), of a
        # readable length whatever the file held (a line of 1.2 MB was quoted whole once).
        text = printable(" ".join(str(reason).split()))
        self.reason = text if len(text) <= MAX_REASON else text[:MAX_REASON - 12] + " ... (cut)"
        if field is not None:
            field = printable(field)
        if field is not None and len(field) > 80:
            field = field[:68] + " ... (cut)"
        self.source = printable(str(source)) if source is not None else None
        if self.source is not None and len(self.source) > 200:
            self.source = self.source[:188] + " ... (cut)"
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
