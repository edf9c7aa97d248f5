"""CSV tables of a virtual test: summary.csv, frf.csv, hits.csv and (wide-band method)
synthesis.csv. Column names carry units.

Everything is written from what the `TestResult` carries: the summary rows (`SummaryRow`
defines the columns), the pooled average, the exact noise-free expectation of H1, the
structure's accelerance along the sensor axis, and the synthesis of the identified model
(`identification.synthesis`: per FRF its correlation and error, `SYNTHESIS_COLUMNS`).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..virtual_test.result import SummaryRow

__all__ = ["summary_rows", "frf_columns", "hits_rows", "synthesis_rows", "write_rows",
           "summary_csv_text", "write_tables", "SYNTHESIS_COLUMNS"]

#: synthesis.csv, one row per FRF (response channel / reference): the model synthesised
#: (modes, background poles, band) and its correlation (0..1) and error (%) against the
#: pooled H1 (`identification.synthesis`)
SYNTHESIS_COLUMNS = ("channel", "reference", "n_modes", "n_background_poles", "band_min_hz",
                     "band_max_hz", "synthesis_correlation", "synthesis_error_pct")


def summary_rows(result) -> tuple[list[str], list[dict]]:
    """One row per mode seen in the runs (mean and std over runs), with its partners."""
    return list(SummaryRow.columns()), [r.as_dict() for r in result.summary]


def frf_columns(result) -> dict:
    """Pooled H1, H2 and coherence per channel; the noise-free expectation of H1 (exact
    chain with window, ``result.expected_h1``); and the structure's accelerance along the
    sensor axis alone (no sensor dynamics, transverse pick-up or window: `model_axis_*`)."""
    av = result.average
    f = av.frequency_hz
    cols = {"frequency_hz": f}
    multi = len(result.spec.responses) > 1
    for c, ch in enumerate(result.spec.responses):
        p = f"{ch.dof_id} " if multi else ""
        H1, expected, model = av.H1[c], result.expected_h1[c], result.model_axis[c]
        cols[f"{p}h1_real_ms2_per_n"] = H1.real
        cols[f"{p}h1_imag_ms2_per_n"] = H1.imag
        cols[f"{p}h1_magnitude_ms2_per_n"] = np.abs(H1)
        cols[f"{p}h1_phase_deg"] = np.degrees(np.angle(H1))
        cols[f"{p}h2_magnitude_ms2_per_n"] = np.abs(av.H2[c])
        cols[f"{p}coherence"] = av.coherence[c]
        cols[f"{p}expected_h1_magnitude_ms2_per_n"] = np.abs(expected)
        cols[f"{p}expected_h1_phase_deg"] = np.degrees(np.angle(expected))
        cols[f"{p}model_axis_magnitude_ms2_per_n"] = np.abs(model)
        cols[f"{p}model_axis_phase_deg"] = np.degrees(np.angle(model))
        if result.synthesis is not None:      # NaN outside the identification band
            Hs = result.synthesis.full_axis(f.size)[c, 0]
            cols[f"{p}synthesis_magnitude_ms2_per_n"] = np.abs(Hs)
            cols[f"{p}synthesis_phase_deg"] = np.degrees(np.angle(Hs))
    return cols


def synthesis_rows(result) -> tuple[list[str], list[dict]]:
    """One row per FRF of the synthesis (`SYNTHESIS_COLUMNS`); no rows without one."""
    syn = result.synthesis
    rows = []
    if syn is not None:
        ref = result.spec.excitation.dof_id
        for c, ch in enumerate(result.spec.responses):
            rows.append({"channel": ch.dof_id, "reference": ref, "n_modes": syn.n_modes,
                         "n_background_poles": syn.n_background,
                         "band_min_hz": syn.band_hz[0], "band_max_hz": syn.band_hz[1],
                         "synthesis_correlation": float(syn.correlation[c, 0]),
                         "synthesis_error_pct": float(syn.error_pct[c, 0])})
    return list(SYNTHESIS_COLUMNS), rows


def hits_rows(result) -> tuple[list[str], list[dict]]:
    rows = [h.as_dict() for run in result.runs for h in run.hits]
    return list(rows[0].keys()), rows


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"        # the one boolean convention of every table
    if isinstance(v, (float, np.floating)):
        return "" if np.isnan(v) else f"{float(v):.10g}"
    return str(v)


def _write_csv(fh, columns: list[str], rows: list[dict]) -> None:
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in columns])


def write_rows(path: Path, columns: list[str], rows: list[dict]) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        _write_csv(fh, columns, rows)
    return path


def summary_csv_text(result) -> str:
    buf = io.StringIO()
    _write_csv(buf, *summary_rows(result))
    return buf.getvalue()


def write_tables(result, folder: Path) -> list[Path]:
    folder = Path(folder)
    out = [write_rows(folder / "summary.csv", *summary_rows(result)),
           write_rows(folder / "hits.csv", *hits_rows(result))]
    if result.synthesis is not None:
        out.append(write_rows(folder / "synthesis.csv", *synthesis_rows(result)))
    cols = frf_columns(result)
    names = list(cols)
    data = np.column_stack([cols[k] for k in names])
    p = folder / "frf.csv"
    np.savetxt(p, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    out.append(p)
    return out
