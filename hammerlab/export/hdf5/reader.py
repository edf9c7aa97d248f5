"""Reading a hammerlab-impact HDF5 file back without the model code: arrays, dicts, tuples."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import yaml

from ...frf.estimators import FRFEstimate, force_amplitude
from .checker import check_file, store_mode
from .codec import attrs_dict, read_table
from .layout import DERIVED_H2_ATTR, STORE_MODES, SYNTHESIS, entry_for

__all__ = ["StoredRun", "StoredResult", "read_result", "read_identification",
           "read_synthesis"]


@dataclass(frozen=True)
class StoredRun:
    """One run as stored: records, windows, FRF estimate, peaks, hit table.

    A file of store mode ``frf`` has no records and windows (None here); one of mode
    ``summary`` has no FRF either (``frf`` None; ``accepted`` and ``reject_reason`` then
    come from the hit table)."""

    run: int
    force_n: np.ndarray | None     # hits x samples, N
    response_ms2: np.ndarray | None  # hits x channels x samples, m/s^2
    accepted: np.ndarray           # bool per hit
    reject_reason: tuple           # str per hit ("" if accepted)
    time_s: np.ndarray | None      # samples, s from the record start
    window_force: np.ndarray | None
    window_response: np.ndarray | None
    frf: FRFEstimate | None        # the run's H1, H2, coherence and spectral densities
    peaks: tuple                   # per channel: tuple of dicts (Peak fields)
    hits: tuple                    # dicts, HitRow.as_dict()
    attrs: dict

    def force_amplitude(self):
        """``(frequency_hz, |F|)`` of every hit's stored force record with the stored force
        window: `frf.estimators.force_amplitude` (Hz; N s, hits x lines, up to fs/2);
        None for a file without records (store ``frf`` or ``summary``)."""
        if self.force_n is None:
            return None
        return force_amplitude(self.force_n, self.window_force,
                               float(self.attrs["time"]["sample_rate_hz"]))


@dataclass(frozen=True)
class StoredResult:
    """Everything a hammerlab-impact file holds, read back without the model code."""

    path: Path
    attrs: dict                    # root attributes
    config: dict                   # the resolved test config (parsed config_yaml)
    stage_config: dict             # the stage config (parsed stage_yaml)
    model: dict                    # M, K, C, dof_labels, dof_units, modes/..., tables
    test: str
    section_attrs: dict
    channels: tuple                # dicts
    paper_table: tuple             # dicts
    average: dict                  # frequency_hz, H1, H2, coherence
    runs: tuple                    # StoredRun
    summary: tuple                 # dicts
    comparison: tuple              # dicts
    identification: object = None  # `read_identification` of the section, None without
    store: str = "full"            # what the file keeps: full, frf or summary
    synthesis: object = None       # `read_synthesis`: the average's synthesis, or None
    model_rows: tuple = ()         # dicts: the table's rows against the stage's own modes
    outside_band: tuple = ()       # dicts: the pooled FRF's peaks outside the band


def read_result(path, *, store: str | None = None,
                verify_content: bool = True) -> StoredResult:
    """Read a file written by `write_result` back into arrays, dicts and tuples.

    Arrays come back bit for bit; tables as tuples of dicts (None where the result had
    None); ``config``/``stage_config`` are the parsed YAML attributes. ``store``
    (`layout.STORE_MODES`) reads no more than a file of that mode keeps (``summary``: the
    model, the tables and each run's peaks and hits: what an index page shows), whatever
    the file holds; ``verify_content`` as `check_file`.
    """
    p = check_file(path, verify_content=verify_content)
    with h5py.File(p, "r") as f:
        attrs = attrs_dict(f)
        g = f["model"]
        model = {"attrs": attrs_dict(g)}
        for k in ("M", "K", "C"):
            model[k] = g[k][()]
        for k in ("dof_labels", "dof_units"):
            model[k] = tuple(g[k].asstr()[()])
        mg = g["modes"]
        model["modes"] = {k: (tuple(mg[k].asstr()[()]) if k == "label" else mg[k][()])
                          for k in mg}
        for k in ("bodies", "points", "added_masses"):
            model[k] = read_table(g[k])
        test = next(iter(f["sections"]))
        sec = f["sections"][test]
        kept = store_mode(f)
        if store is not None and STORE_MODES.index(store) > STORE_MODES.index(kept):
            kept = store
        sec = _Kept(sec, kept)
        avg = _average(sec["average"]) if "average" in sec else {}
        runs = []
        for name in sorted(sec["runs"]):
            rg = _Kept(sec["runs"][name], kept)
            hits = read_table(rg["hits"])
            peaks_rows = read_table(rg["peaks"])
            t = _Kept(rg["time"], kept) if "time" in rg else None
            fr = _Kept(rg["frf"], kept) if "frf" in rg else None
            n_ch = fr["H1"].shape[0] if fr is not None else len(sec.attrs["response_dof_ids"])
            peaks = tuple(tuple({k: v for k, v in r.items()
                                 if k not in ("channel_index", "channel")}
                                for r in peaks_rows if r["channel_index"] == c)
                          for c in range(n_ch))

            def get(g, k):
                return g[k][()] if g is not None and k in g else None
            if t is not None and "accepted" in t:
                accepted = t["accepted"][()]
                reasons = tuple(t["reject_reason"].asstr()[()])
            else:
                accepted = np.array([bool(h["accepted"]) for h in hits], bool)
                reasons = tuple(str(h.get("reason") or "") for h in hits)
            runs.append(StoredRun(
                run=int(rg.attrs["run"]), force_n=get(t, "force"),
                response_ms2=get(t, "response"), accepted=accepted,
                reject_reason=reasons, time_s=get(t, "time_s"),
                window_force=get(fr, "window_force"),
                window_response=get(fr, "window_response"),
                frf=_estimate(fr) if fr is not None else None,
                peaks=peaks, hits=hits,
                attrs={**attrs_dict(rg), **({"time": attrs_dict(t)} if t is not None else {}),
                       **({"frf": attrs_dict(fr)} if fr is not None else {})}))
        return StoredResult(
            path=p, attrs=attrs, config=yaml.safe_load(attrs["config_yaml"]),
            stage_config=yaml.safe_load(attrs["stage_yaml"]), model=model, test=test,
            section_attrs=attrs_dict(sec), channels=read_table(sec["channels"]),
            paper_table=read_table(sec["paper_table"]), average=avg, runs=tuple(runs),
            summary=read_table(sec["summary"]), comparison=read_table(sec["comparison"]),
            identification=read_identification(sec["identification"])
            if "identification" in sec else None, store=kept,
            synthesis=read_synthesis(sec) if "average" in sec else None,
            model_rows=read_table(sec["model_rows"]) if "model_rows" in sec else (),
            outside_band=read_table(sec["outside_band"]) if "outside_band" in sec else ())


class _Kept:
    """A group as a file of store mode ``store`` would hold it: the members the layout
    table keeps in that mode, found by name (``in``, ``[]``, iteration
    and ``attrs`` otherwise as the h5py group's)."""

    def __init__(self, group, store: str):
        self._g, self._store = group, store
        self.attrs, self.name = group.attrs, group.name

    def _kept(self, key: str) -> bool:
        try:
            return entry_for(f"{self._g.name}/{key}").kept(self._store)
        except KeyError:                 # not declared (a newer file's): as it is
            return True

    def __contains__(self, key) -> bool:
        return key in self._g and self._kept(key)

    def __getitem__(self, key):
        if not self._kept(key):
            raise KeyError(key)
        return self._g[key]

    def __iter__(self):
        return (k for k in self._g if self._kept(k))

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def get(self, key, default=None):
        return self[key] if key in self else default


def read_synthesis(sec):
    """The section's synthesis (`layout.SYNTHESIS`) as the `identification.synthesis.
    Synthesis` the test made (one reference: the FRF axes are channels x 1), or None for
    a file without one (peak picking, a summary file, a file written before it)."""
    if SYNTHESIS not in sec:
        return None
    from ...identification.synthesis import Synthesis
    ds = sec[SYNTHESIS]
    H = ds[()]
    a = ds.attrs
    lines = np.isfinite(H).all(axis=0)
    f = sec["average/frequency_hz"][()]
    return Synthesis(lines=lines, frequency_hz=f[lines], H=H[:, None, lines],
                     correlation=np.asarray(a["synthesis_correlation"], float)[:, None],
                     error=np.asarray(a["synthesis_error_pct"], float)[:, None] / 100.0,
                     n_modes=int(a["n_modes"]), n_background=int(a["n_background_poles"]),
                     band_hz=tuple(float(v) for v in a["band_hz"]))


def _h2(g) -> np.ndarray:
    """A group's H2: stored, or (a reduced file) recomputed from its spectra bit for bit
    as the writer checked it would be."""
    if "H2" in g or DERIVED_H2_ATTR not in g.attrs:
        return g["H2"][()]
    from ...frf.estimators import estimate_from_spectra
    return estimate_from_spectra(g["frequency_hz"][()], g["Gff"][()], g["Gyy"][()],
                                 g["Gfy"][()], 1).H2


def _average(g) -> dict:
    out = {k: g[k][()] for k in g}
    if "H2" not in out and "Gyy" in out:
        out["H2"] = _h2(g)
    return out


def _estimate(fr) -> FRFEstimate:
    return FRFEstimate(frequency_hz=fr["frequency_hz"][()], H1=fr["H1"][()], H2=_h2(fr),
                       coherence=fr["coherence"][()], Gff=fr["Gff"][()], Gyy=fr["Gyy"][()],
                       Gfy=fr["Gfy"][()], n_averages=int(fr.attrs["n_averages"]))


def _arrays(g) -> dict:
    return {k: g[k][()] for k in g if isinstance(g[k], h5py.Dataset)}


def read_identification(g):
    """A section's ``identification/`` group as a read-only namespace: ``method``;
    for the wide-band method ``diagram`` (the pooled FRF's poles of every order, the mode
    indicator and its selected modes: the attributes the stabilization plot reads),
    ``modes`` (paired over the runs) and ``runs`` (per run), arrays in SI; ``selection``
    (``auto``, or ``manual``: the user's pick, whose arrays ``picks`` holds, also on the
    diagram as ``pick_hz`` and ``pick_pole_index``: the attributes the stabilization
    plot marks)."""
    from types import SimpleNamespace
    attrs = attrs_dict(g)
    out = {"method": attrs.get("method", "peaks"), "attrs": attrs,
           "selection": str(attrs.get("selection", "auto")),
           "picks": _arrays(g["picks"]) if "picks" in g else None}
    if "diagram" in g:
        dg = g["diagram"]
        d = {**_arrays(dg), **_arrays(dg["modes"])}
        band = attrs.get("band_hz", [np.nan, np.nan])
        tau = attrs.get("exp_window_tau_s", np.nan)
        d["settings"] = SimpleNamespace(
            band_hz=(float(band[0]), float(band[1])), max_order=int(attrs["max_order"]),
            min_order=int(attrs["min_order"]), weighting=str(attrs["weighting"]),
            exp_window_tau_s=None if not np.isfinite(tau) else float(tau))
        d["indicator_kind"] = str(dg.attrs.get("indicator_kind", "sum"))
        d["n_modes"] = int(d["frequency_hz"].size)
        d["selection"] = out["selection"]
        picks = out["picks"] or {}
        d["pick_hz"] = picks.get("frequency_hz", np.zeros(0))
        d["pick_pole_index"] = picks.get("pole_index", np.zeros(0, int))
        out["diagram"] = SimpleNamespace(**d)
        out["modes"] = _arrays(g["modes"])
        out["runs"] = {k: _arrays(g["runs"][k]) for k in sorted(g["runs"])}
    return SimpleNamespace(**out)
