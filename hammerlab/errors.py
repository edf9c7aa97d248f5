"""The one exception family of hammerlab.

User mistakes (bad configs, bad files, bad command-line values) are `InputError`s: they
name the file, the key path inside it and the offending value, and the CLI prints them as
one line and exits with code 2. They are raised only at the boundary where user input is
read (the config readers, the CLI, the file readers).

Kernels (the numerical functions and the frozen model objects) raise `ValueError` or
`TypeError` for bad arguments, as numpy and scipy do, so a programming error is never
reported as the user's fault; the boundary that built the arguments from a config turns a
`ValueError` into an `InputError` naming the key. `UnitError` (a unit expression that
cannot be read or has the wrong dimension) and `GridError` (a film-solver grid that cannot
resolve its geometry) are such kernel errors of the family. Failures of the computation
itself are `HammerlabError`s.
"""

from __future__ import annotations

import builtins
import datetime
import os
import reprlib

#: an error line echoes at most about this many characters of the bad value
VALUE_ECHO_CHARS = 64
#: a whole error line (file, key path, message, echo) is cut to about this many characters;
#: the message is shortened, never the file or the key path
LINE_CHARS = 220


class _BoundedRepr(reprlib.Repr):
    """`reprlib.Repr` that never falls back to an object's own ``repr``: subclasses of the
    containers and scalars a config holds (a `configio.Tree` is a dict) are shown as their
    base type, anything else by its type name (its ``repr`` may walk an expanded alias
    bomb, or be as long as it likes)."""

    _AS = ((str, "repr_str"), (int, "repr_int"), (dict, "repr_dict"),
           (list, "repr_list"), (tuple, "repr_tuple"), (frozenset, "repr_frozenset"),
           (set, "repr_set"))

    def repr_instance(self, x, level):
        if x is None or isinstance(x, bool):
            return builtins.repr(x)
        if isinstance(x, (float, complex)):         # numpy's float64 too, as a plain number
            return builtins.repr(complex(x) if isinstance(x, complex) else float(x))
        for base, method in self._AS:
            if isinstance(x, base):
                return getattr(self, method)(x, level)
        if isinstance(x, (bytes, bytearray)):
            return builtins.repr(bytes(x[:self.maxstring]))
        if isinstance(x, (datetime.date, datetime.time, datetime.timedelta)):
            return builtins.repr(x)
        if isinstance(x, os.PathLike):
            return self.repr_str(os.fspath(x), level)
        shape = getattr(x, "shape", None)          # a numpy array or scalar: its numbers
        if isinstance(shape, tuple) and hasattr(x, "dtype") and hasattr(x, "tolist"):
            if getattr(x, "size", 0) <= self.maxlist:
                return self.repr1(x.tolist(), level)
            return f"<array of shape {shape}>"
        return f"<{type(x).__name__}>"


def short_repr(value, limit: int = VALUE_ECHO_CHARS) -> str:
    """``repr(value)`` cut to about ``limit`` characters, without walking a huge or deeply
    nested value (an alias bomb or a 4 MB string under an unknown key) and without calling
    the ``repr`` of an object it does not know (`_BoundedRepr`)."""
    r = _BoundedRepr()
    r.maxlevel, r.maxdict, r.maxlist, r.maxtuple, r.maxset = 3, 4, 6, 6, 6
    r.maxfrozenset = r.maxdeque = r.maxarray = 6
    r.maxstring, r.maxother, r.maxlong = limit, limit, 40
    try:
        text = r.repr(value)
    except Exception:                       # a value whose repr fails is named by type
        text = f"<{type(value).__name__}>"
    text = text.replace("\n", " ")
    return text if len(text) <= limit else text[:limit - 3] + "..."


class HammerlabError(Exception):
    """Base class of every error hammerlab raises on purpose."""


_NO_VALUE = object()


def invalid(message: str, value=_NO_VALUE) -> ValueError:
    """The `ValueError` a kernel raises for a bad argument, naming the value (shortened):
    ``raise invalid("sample rate must be > 0", value=fs)``."""
    if value is _NO_VALUE:
        return ValueError(message)
    return ValueError(f"{message} (got {short_repr(value)})")


class UnitError(HammerlabError, ValueError):
    """A unit expression could not be read, or has the wrong dimension for its quantity."""


class GridError(HammerlabError, ValueError):
    """A film-solver grid too coarse (or otherwise unable) to resolve its geometry."""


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
        val = f" (got {short_repr(self.value)})" if self.has_value else ""
        message = self.message
        room = max(LINE_CHARS - len(head) - len(val) - 2, 48)
        if len(message) > room:
            message = message[:room - 3] + "..."
        return f"{head}: {message}{val}" if head else f"{message}{val}"


class ConvergenceError(HammerlabError):
    """An iterative solver did not reach its tolerance; the message gives the residual."""
