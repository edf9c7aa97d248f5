"""CSV tables of a virtual test: summary.csv, frf.csv, hits.csv. Column names carry units."""

from __future__ import annotations

from pathlib import Path

import csv

import numpy as np

from ..structure.modal import point_frf

SUMMARY_COLUMNS = [
    "test", "channel", "reference", "peak_hz_mean", "peak_hz_std", "damping_ratio_mean",
    "damping_ratio_std", "n_runs", "table_row", "table_experiment_hz", "table_simulation_hz",
    "error_pct", "error_sim_pct", "shape_agrees", "model_mode", "model_mode_hz", "model_error_hz",
    "model_damping_ratio", "model_mode_label",
]


def summary_rows(result) -> tuple[list[str], list[dict]]:
    """One row per mode seen in the runs (mean and std over runs), with its partners."""
    return SUMMARY_COLUMNS, [{k: r.get(k) for k in SUMMARY_COLUMNS} for r in result.summary]


def model_accelerance(result, channel: int, frequency_hz) -> np.ndarray:
    """The model's exact accelerance for a channel ((m/s^2)/N, sensor mass included)."""
    spec = result.spec
    ch = spec.responses[channel]
    ex = spec.excitation
    return point_frf(result.modes, ch.point, ch.direction, ex.point, ex.direction,
                     frequency_hz, "accelerance")


def expected_h1(result, frequency_hz) -> np.ndarray:
    """What a noise-free test would read ((m/s^2)/N, channels x lines): the exact analog
    chain (structure with sensor mass, 5 % transverse pick-up, sensor and charge amplifier;
    the anti-alias filter cancels) at s = i w + 1/tau, the exponential window's pole shift."""
    from ..virtual_test.chain import build_chain
    chain = build_chain(result.spec)
    tau = result.spec.processing.exponential_tau_s
    s = 2j * np.pi * np.asarray(frequency_hz, float) + (1.0 / tau if tau else 0.0)
    G = chain.response_sys(s)[:, 0] / chain.force_sys(s)[None, :]
    return G * chain.force_v_per_n / chain.response_v_per_ms2


def frf_columns(result) -> dict:
    """Pooled H1, H2 and coherence per channel; the noise-free expectation of H1 (exact
    chain with window, `expected_h1`); and the structure's accelerance along the sensor
    axis alone (no sensor dynamics, transverse pick-up or window: `model_axis_*`)."""
    f = result.frequency_hz
    H1, H2, coh = result.mean_frf()
    cols = {"frequency_hz": f}
    multi = len(result.spec.responses) > 1
    expected = expected_h1(result, f)
    for c, ch in enumerate(result.spec.responses):
        p = f"{ch.dof_id} " if multi else ""
        model = model_accelerance(result, c, f)
        cols[f"{p}h1_real_ms2_per_n"] = H1[c].real
        cols[f"{p}h1_imag_ms2_per_n"] = H1[c].imag
        cols[f"{p}h1_magnitude_ms2_per_n"] = np.abs(H1[c])
        cols[f"{p}h1_phase_deg"] = np.degrees(np.angle(H1[c]))
        cols[f"{p}h2_magnitude_ms2_per_n"] = np.abs(H2[c])
        cols[f"{p}coherence"] = coh[c]
        cols[f"{p}expected_h1_magnitude_ms2_per_n"] = np.abs(expected[c])
        cols[f"{p}expected_h1_phase_deg"] = np.degrees(np.angle(expected[c]))
        cols[f"{p}model_axis_magnitude_ms2_per_n"] = np.abs(model)
        cols[f"{p}model_axis_phase_deg"] = np.degrees(np.angle(model))
    return cols


def hits_rows(result) -> tuple[list[str], list[dict]]:
    rows = [h.as_dict() for run in result.runs for h in run.hits]
    return list(rows[0].keys()), rows


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)):
        return "" if np.isnan(v) else f"{float(v):.10g}"
    return str(v)


def write_rows(path: Path, columns: list[str], rows: list[dict]) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            w.writerow([_fmt(r.get(c)) for c in columns])
    return path


def summary_csv_text(result) -> str:
    import io
    buf = io.StringIO()
    cols, rows = summary_rows(result)
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in cols])
    return buf.getvalue()


def write_tables(result, folder: Path) -> list[Path]:
    folder = Path(folder)
    out = [write_rows(folder / "summary.csv", *summary_rows(result)),
           write_rows(folder / "hits.csv", *hits_rows(result))]
    cols = frf_columns(result)
    names = list(cols)
    data = np.column_stack([cols[k] for k in names])
    p = folder / "frf.csv"
    np.savetxt(p, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    out.append(p)
    return out
