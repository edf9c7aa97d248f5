"""The text of `hammerlab inspect`: the key settings of a result file, then its tree with
shapes, types and units."""

from __future__ import annotations

import h5py
import numpy as np

from .checker import check_file, seal_text, store_mode
from .codec import read_table

__all__ = ["describe"]


def _shape_text(shape) -> str:
    return " x ".join(str(s) for s in shape) if shape else "scalar"


def _dtype_text(ds) -> str:
    dt = ds.dtype
    if dt.names:
        return f"table[{', '.join(dt.names)}]"
    if h5py.check_string_dtype(dt):
        return "string"
    return str(dt)


def _settings_lines(f, name: str) -> list[str]:
    a = f.attrs
    s = f["sections"][name].attrs
    lines = [f"{name}: {s['description']}"]
    resp = ", ".join(str(x) for x in s["response_dof_ids"])
    lines += [
        f"  excitation   {s['excitation_dof_id']}   {s['hammer_model']}, {s['hammer_tip']} tip, "
        f"{1e3 * s['hammer_sensitivity_v_per_n']:.4g} mV/N, range {s['hammer_range_n']:.4g} N",
        f"  responses    {resp}   {s['sensor_model']}, "
        f"{1e12 * s['sensor_charge_sensitivity_c_per_ms2']:.4g} pC/(m/s^2), "
        f"{1e3 * s['response_sensitivity_v_per_ms2']:.4g} mV/(m/s^2)",
        f"  acquisition  {s['sample_rate_hz']:g} Hz, {s['n_samples']} samples "
        f"({s['record_length_s']:g} s), bandwidth {s['bandwidth_hz']:g} Hz, "
        f"df {s['resolution_hz']:g} Hz, {s['adc_bits']} bit",
        f"  ranges       force {s['force_range_v']:g} V, response {s['response_range_v']:g} V "
        f"({s['range_mode']}); trigger {s['trigger_level_n']:g} N, "
        f"pretrigger {1e3 * s['pretrigger_s']:g} ms",
    ]
    tau = s["exponential_tau_s"]
    exp = ("no exponential window" if not np.isfinite(tau) else
           f"exponential tau {tau:g} s" + (" (force too)" if s["exponential_on_force"] else ""))
    lines.append(f"  windows      force {1e3 * s['force_window_s']:g} ms "
                 f"(+{1e3 * s['force_taper_s']:g} ms taper), {exp}")
    runs = f["sections"][name]["runs"]
    counts = []
    reasons: dict = {}
    for r in sorted(runs):
        if "time/accepted" in runs[r]:
            acc = runs[r]["time/accepted"][()]
            whys = runs[r]["time/reject_reason"].asstr()[()]
        else:                                   # a summary file: the hit table says it
            hits = read_table(runs[r]["hits"])
            acc = np.array([bool(h["accepted"]) for h in hits], bool)
            whys = [str(h.get("reason") or "") for h in hits]
        counts.append(f"{int(acc.sum())}/{acc.size}")
        for why in whys:
            if why:
                reasons[why] = reasons.get(why, 0) + 1
    why = ", ".join(f"{v} {k.replace('; ', ' + ')}" for k, v in sorted(reasons.items()))
    why = why or "none"
    lines.append(f"  runs         {len(counts)} (accepted/hits: {', '.join(counts)}); "
                 f"rejected: {why}")
    lines.append(f"  seed {a['seed']}, written by hammerlab {a['hammerlab_version']} "
                 f"at {a['created_utc']}")
    store = store_mode(f)
    if store != "full":
        lines.append(f"  store {store}: " + ("no time records or windows (FRFs, spectra, "
                                             "identification and tables kept)"
                                             if store == "frf" else
                                             "the model and the tables only (no FRFs)"))
    return lines


def _survey_lines(f) -> list[str]:
    """The key settings of a survey file."""
    a, s = f.attrs, f["survey"].attrs
    refs = ", ".join(str(x) for x in np.atleast_1d(s["references"]))
    n_dofs = len(f["survey/dofs"]) if "survey/dofs" in f else "?"
    return [f"survey {a['survey']}: {a['description']}",
            f"  {s['method']}: {n_dofs} measured DOFs ({s['outputs']}) x references {refs}, "
            f"{int(s['runs'])} runs x "
            f"{int(s['hits_per_point'])} hits per point; {s['sensor_model']}, "
            f"{float(s['sensor_mass_kg']) * 1e3:g} g",
            f"  band {float(s['min_frequency_hz']):g}-{float(s['max_frequency_hz']):g} Hz of "
            f"{float(s['bandwidth_hz']):g} Hz, df {float(s['resolution_hz']):g} Hz, "
            f"seed {a['seed']}; stage {a['stage_file']}"]


def describe(path, all_runs: bool = False, strict: bool = False) -> list[str]:
    """Lines for `hammerlab inspect`: key settings, the seal, then the tree with shapes
    and units. A file without a seal is refused if ``strict``, else said to be unsealed.

    Runs after the first are collapsed to one line unless ``all_runs``.
    """
    from .survey import check_survey_file, is_survey_file
    survey = is_survey_file(path)
    p = check_survey_file(path, strict) if survey else check_file(path, strict=strict)
    seal = seal_text(p)
    rows: list[tuple[str, str, str, str, str]] = []

    with h5py.File(p, "r") as f:
        if survey:
            head = [f"{p}  ({f.attrs['format']})"] + _survey_lines(f)
        else:
            name = next(iter(f["sections"]))
            head = [f"{p}  ({f.attrs['format']})"] + _settings_lines(f, name)
        head += [f"  {seal}", "", "tree"]

        def walk(g, depth):
            for k in g:
                obj = g[k]
                ind = "  " * depth
                if isinstance(obj, h5py.Group):
                    if (not all_runs and g.name.endswith("/runs") and k != sorted(g)[0]):
                        continue
                    rows.append((f"{ind}{k}/", "", "", "", ""))
                    walk(obj, depth + 1)
                    if not all_runs and g.name.endswith("/runs") and k == sorted(g)[0] \
                            and len(g) > 1:
                        rest = sorted(g)[1:]
                        rows.append((f"{ind}{rest[0]} .. {rest[-1]}/", "", "",
                                     "", "same layout as " + k + " (inspect --all-runs)"))
                else:
                    unit = str(obj.attrs.get("unit", "?"))
                    if obj.dtype.names:
                        unit = "per column"
                    rows.append((f"{ind}{k}", _shape_text(obj.shape), _dtype_text(obj),
                                 unit, str(obj.attrs.get("quantity", ""))))

        walk(f, 1)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = min(max(len(r[2]) for r in rows), 12)
    w3 = max(len(r[3]) for r in rows)
    out = head + ["/"]
    for r in rows:
        dt = r[2] if len(r[2]) <= w2 else "table"
        what = r[4].split(";")[0]
        out.append(f"{r[0]:<{w0}}  {r[1]:<{w1}}  {dt:<{w2}}  {r[3]:<{w3}}  {what}".rstrip())
    return out
