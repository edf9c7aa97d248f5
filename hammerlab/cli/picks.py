"""The user's pick on the command line: ``--select F1,F2,...`` and ``--poles FILE.csv``.

Both read user input, so every mistake is an `InputError` naming the option or the file,
the key and the value (one line, exit code 2). The picks themselves are applied by
`hammerlab.identification.manual`.

* ``--select``: frequencies with units, as ``--band`` takes them (``140.3Hz,142.4Hz``,
  ``[140.3, 142.4] Hz``, ``5.4krad/s``); a bare number is refused like everywhere in
  hammerlab (a frequency needs its unit).
* ``--poles``: a CSV file (UTF-8, comma separated, ``#`` comment lines and blank lines
  skipped) with a header naming the columns with their units: ``frequency_hz`` and
  ``damping_ratio`` (the columns of ``hammerlab identify``'s own modes.csv, which may be
  given back edited), or ``frequency [Hz]`` and ``damping [%]`` (the terminal table's
  headers); other columns are ignored. Each row is one pole: plain numbers in the
  header's unit, the frequency in the identification band and ``0 < damping ratio <
  ZETA_MAX``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["parse_select", "read_poles_csv", "MAX_PICKS", "POLE_COLUMNS"]

#: at most this many picks (each is a mode of the maximum-likelihood fit)
MAX_PICKS = 100
#: accepted headers (lower case, spaces trimmed) -> (quantity, factor to SI)
POLE_COLUMNS = {"frequency_hz": ("frequency", 1.0), "frequency [hz]": ("frequency", 1.0),
                "damping_ratio": ("damping", 1.0), "damping [%]": ("damping", 0.01)}
_NAME = {"frequency": "frequency_hz", "damping": "damping_ratio"}


def _in_band(f: float, band_hz) -> bool:
    return bool(np.isfinite(f) and band_hz[0] <= f <= band_hz[1])


def parse_select(text: str, band_hz) -> tuple[tuple[float, ...], tuple[str, ...]]:
    """``--select``: the frequencies (Hz) and the user's text of each, in the user's order.
    Each must be in ``band_hz``."""
    from .. import units
    key = "--select"
    body = text.strip()
    if body.startswith("["):                     # [140.3, 142.4] Hz
        try:
            values = tuple(float(v) for v in np.atleast_1d(units.parse(body, "frequency")))
        except units.UnitError as exc:
            raise InputError(str(exc), key=key, value=text) from None
        items = tuple(f"{v:g} Hz" for v in values)
    else:                                        # 140.3Hz,142.4Hz
        items = tuple(p.strip() for p in body.split(","))
        if not all(items):
            raise InputError("expected frequencies with units separated by commas, e.g. "
                             "140.3Hz,142.4Hz", key=key, value=text)
        values = []
        for p in items:
            try:
                values.append(float(units.parse(p, "frequency")))
            except units.UnitError as exc:
                raise InputError(str(exc), key=key, value=p) from None
        values = tuple(values)
    if not values:
        raise InputError("no frequency given", key=key, value=text)
    if len(values) > MAX_PICKS:
        raise InputError(f"more than {MAX_PICKS} picks", key=key, value=text)
    for v, p in zip(values, items):
        if not _in_band(v, band_hz):
            raise InputError(f"outside the identification band {band_hz[0]:g}-{band_hz[1]:g} "
                             f"Hz", key=key, value=p)
    return values, items


def read_poles_csv(path, band_hz, zeta_max: float):
    """``--poles``: ``(frequency_hz, damping_ratio, lines)`` of the poles file, arrays in
    the file's order, ``lines`` the file's line number of each pole (module doc)."""
    path = Path(path)
    where = dict(file=str(path))
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError("no such poles file", key="--poles", value=str(path)) from None
    except IsADirectoryError:
        raise InputError("is a folder, not a poles file", key="--poles",
                         value=str(path)) from None
    except UnicodeDecodeError:
        raise InputError("not a UTF-8 text (CSV) file", **where) from None
    except OSError as exc:
        raise InputError(f"cannot read the poles file: {exc.strerror or exc}", key="--poles",
                         value=str(path)) from None
    rows = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1)
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise InputError("empty poles file: expected a header with frequency_hz and "
                         "damping_ratio and one row per pole", **where)
    header_line, header = rows[0]
    columns = {}
    for i, name in enumerate(header):
        hit = POLE_COLUMNS.get(name.strip().lower())
        if hit is not None and hit[0] not in columns:
            columns[hit[0]] = (i, name.strip(), hit[1])
    for quantity in ("frequency", "damping"):
        if quantity not in columns:
            accepted = " or ".join(k for k, v in POLE_COLUMNS.items() if v[0] == quantity)
            raise InputError(f"missing column {_NAME[quantity]} (the header needs {accepted})",
                             key=f"line {header_line} (header)", value=",".join(header),
                             **where)
    if len(rows) == 1:
        raise InputError("no poles: the file has a header and no rows", **where)
    if len(rows) - 1 > MAX_PICKS:
        raise InputError(f"more than {MAX_PICKS} poles", **where)
    out = {"frequency": [], "damping": []}
    lines = []
    for n, r in rows[1:]:
        for quantity, (i, name, factor) in columns.items():
            key = f"line {n}, {name}"
            cell = r[i].strip() if i < len(r) else ""
            if not cell:
                raise InputError("no value", key=key, value=cell, **where)
            try:
                v = float(cell) * factor
            except ValueError:
                raise InputError("not a number", key=key, value=cell, **where) from None
            if quantity == "frequency" and not _in_band(v, band_hz):
                raise InputError(f"outside the identification band {band_hz[0]:g}-"
                                 f"{band_hz[1]:g} Hz", key=key, value=cell, **where)
            if quantity == "damping" and not (np.isfinite(v) and 0 < v < zeta_max):
                raise InputError(f"damping ratio must be within 0 < zeta < {zeta_max:g}",
                                 key=key, value=cell, **where)
            out[quantity].append(v)
        lines.append(n)
    return np.array(out["frequency"]), np.array(out["damping"]), tuple(lines)
