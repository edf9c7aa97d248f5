"""The one exception family of hammerlab.

User mistakes (bad configs, bad files, bad command-line values) are `InputError`s: they
name the file, the key path inside it and the offending value, and the CLI prints them as
one line and exits with code 2. Failures of the computation itself are `HammerlabError`s.
"""

from __future__ import annotations


class HammerlabError(Exception):
    """Base class of every error hammerlab raises on purpose."""


class InputError(HammerlabError, ValueError):
    """Bad user input: a config value, a file, a command-line option.

    Parameters
    ----------
    message:
        What is wrong, in words an engineer reads once (no trailing period needed).
    file:
        The file the value came from, if any.
    key:
        Dotted key path inside that file (``tests.test3.sensor`` or ``bodies[2].mass``).
    value:
        The offending value as the user wrote it.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 value: object = None, has_value: bool | None = None):
        self.message = message
        self.file = None if file is None else str(file)
        self.key = key
        self.value = value
        self.has_value = (value is not None) if has_value is None else has_value
        super().__init__(self.one_line())

    def one_line(self) -> str:
        where = []
        if self.file:
            where.append(self.file)
        if self.key:
            where.append(self.key)
        head = ": ".join(where)
        val = f" (got {self.value!r})" if self.has_value else ""
        return f"{head}: {self.message}{val}" if head else f"{self.message}{val}"


class ConvergenceError(HammerlabError):
    """An iterative solver did not reach its tolerance; the message gives the residual."""
