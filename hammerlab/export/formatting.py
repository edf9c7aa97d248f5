"""Numbers as a test engineer reads them in a table (terminal, HTML).

* a measured mean is rounded to what its run-to-run standard deviation supports: the std to
  one significant digit (two when that digit is 1), the mean to the same decimal place
  (639.891 +- 0.002 Hz, not 639.8912345 +- 0.0022361);
* one column, one number of decimals: the most any of its rows supports
  (`column_decimals`), so the digits line up and no row loses the digits its std gives
  (416.670 +- 0.050 under 639.891 +- 0.002, not 416.67 +- 0.05);
* damping is shown in %, as Testlab does (``damping_ratio`` 0.0117 -> ``1.17``), and a
  shape's complexity too (a fraction of its energy, 0.0012 -> ``0.12``); a mean phase
  deviation (deg) to 2 decimals;
* yes/no for booleans, "-" where there is no value;
* headers are words with their unit in brackets (``peak [Hz]``, ``damping [%]``).

CSV and JSON keep the full precision (they are for programs); only the booleans follow the
one convention, yes/no, in CSV too.
"""

from __future__ import annotations

import math

__all__ = ["MISSING", "yes_no", "decimals_for", "column_decimals", "plural", "fmt_fixed", "fmt_cell", "display_rows",
           "display_headers"]

MISSING = "-"
MAX_DECIMALS = 4


def yes_no(v) -> str:
    return "yes" if v else "no"


def decimals_for(std: float | None, default: int = 2) -> int:
    """Decimal places a mean with this std supports (module docstring)."""
    if std is None or not math.isfinite(std) or std <= 0:
        return default
    e = math.floor(math.log10(std))
    lead = int(std / 10 ** e)
    d = -e + (1 if lead == 1 else 0)
    return max(0, min(MAX_DECIMALS, d))


def column_decimals(stds, default: int = 2) -> int:
    """The decimals of a column whose rows have the standard deviations ``stds``: the most
    `decimals_for` gives any of them (``default`` for a row without one; ``default`` for
    an empty column)."""
    ds = [decimals_for(s, default) for s in stds]
    return max(ds) if ds else default


def plural(n: int, noun: str, many: str | None = None) -> str:
    """``1 test``, ``2 tests``; ``many`` is the plural where it is not ``noun + "s"``."""
    return f"{n} {noun if n == 1 else (many or noun + 's')}"


def fmt_fixed(v, decimals: int, signed: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return MISSING
    return f"{v:+.{decimals}f}" if signed else f"{v:.{decimals}f}"


def fmt_cell(v) -> str:
    """A cell with no column-specific rule: yes/no, integers as they are, floats to 4
    significant digits (no exponent below 1e5)."""
    if v is None:
        return MISSING
    if isinstance(v, bool):
        return yes_no(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return MISSING
        return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.1e}"
    return str(v)


# column -> (header, how): "hz" (decimals from the paired std), "pct_ratio" (a ratio shown
# in %, decimals from its std), "pct" (a percentage, 1 decimal, signed), "hz_diff"
# (signed Hz, decimals of the row's frequency)
_RULES = {
    "peak_hz_mean": ("peak [Hz]", "hz", "peak_hz_std"),
    "peak_hz_std": ("std [Hz]", "std_hz", "peak_hz_std"),
    "frequency_hz": ("frequency [Hz]", "hz", "frequency_hz_std"),
    "frequency_hz_std": ("std [Hz]", "std_hz", "frequency_hz_std"),
    "damping_ratio_mean": ("damping [%]", "pct_ratio", "damping_ratio_std"),
    "damping_ratio_std": ("damping std [%]", "std_pct_ratio", "damping_ratio_std"),
    "damping_ratio": ("damping [%]", "pct_ratio", "damping_ratio_std"),
    "model_damping_ratio": ("model damping [%]", "pct_ratio", None),
    "table_experiment_hz": ("paper exp [Hz]", "hz0", None),
    "table_simulation_hz": ("paper sim [Hz]", "hz0", None),
    "error_pct": ("error vs exp [%]", "pct", None),
    "error_sim_pct": ("error vs sim [%]", "pct", None),
    "model_mode_hz": ("model [Hz]", "hz2", None),
    "model_error_hz": ("peak - model [Hz]", "hz_diff", "peak_hz_std"),
    "mpd_deg": ("MPD [deg]", "fixed2", None),
    "complexity": ("complexity [%]", "pct2", None),
}


def display_headers(columns, headers: dict | None = None) -> list[str]:
    """Readable headers with units for ``columns`` (``headers`` overrides)."""
    headers = headers or {}
    return [headers.get(c) or _RULES.get(c, (c.replace("_", " "),))[0] for c in columns]


def display_rows(rows, columns) -> list[list[str]]:
    """``rows`` (dicts) as table cells, every number rounded as the module docstring says,
    with one number of decimals per column (`column_decimals`)."""
    rows = list(rows)
    dec = {c: _column_decimals(rows, c) for c in columns}
    out = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c)
            rule = _RULES.get(c)
            if rule is None or v is None or isinstance(v, bool):
                cells.append(fmt_cell(v))
                continue
            _, how, std_key = rule
            std = r.get(std_key) if std_key else None
            if how in ("hz", "std_hz"):
                cells.append(fmt_fixed(v, dec[c]))
            elif how in ("pct_ratio", "std_pct_ratio"):
                cells.append(fmt_fixed(100 * v, dec[c]))
            elif how == "pct":
                cells.append(fmt_fixed(v, 1, signed=True))
            elif how == "hz_diff":
                cells.append(fmt_fixed(v, dec[c], signed=True))
            elif how == "hz0":
                cells.append(fmt_fixed(v, 0))
            elif how == "fixed2":
                cells.append(fmt_fixed(v, 2))
            elif how == "pct2":
                cells.append(fmt_fixed(100 * v, 2))
            else:                                           # hz2
                cells.append(fmt_fixed(v, 2))
        out.append(cells)
    return out


def _column_decimals(rows, column: str) -> int | None:
    """The decimals of ``column`` over ``rows`` for the rules whose decimals follow a std:
    the row's std (a std column: its own value), in % for the damping rules; None for the
    other rules."""
    rule = _RULES.get(column)
    if rule is None:
        return None
    _, how, std_key = rule
    if how not in ("hz", "std_hz", "pct_ratio", "std_pct_ratio", "hz_diff"):
        return None
    scale = 100.0 if how in ("pct_ratio", "std_pct_ratio") else 1.0
    stds = []
    for r in rows:
        v = r.get(column)
        if v is None or isinstance(v, bool):
            continue
        s = r.get(std_key) if std_key else None
        stds.append(None if s is None else scale * s)
    return column_decimals(stds)
