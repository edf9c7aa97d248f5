"""The review page of a modal survey, redrawn from its HDF5 file alone, with an animated
view of every mode.

`write_survey_report(h5_path, out_dir)` reads the survey file (`hdf5.survey.read_survey`:
no config, no model code) and writes into ``out_dir``: ``mac.png``, ``automac.png``,
``shapes.png``, ``stabilization.png`` (the figures ``hammerlab run survey`` draws, from the
same arrays), ``frf_overview.png`` (every FRF's magnitude, their sum, the stored CMIF, a
coherence map), ``reciprocity.png`` per reciprocal pair (`survey_plots.plot_reciprocity`)
and ``index.html`` with the survey's settings, the modes, the reciprocity and
driving-point checks (`frf.checks.survey_checks` of the stored FRFs), the paper's table
by the survey alone, the visible model modes, the observability of each body, the
measurements, and per mode a small animation.

The animation is an inline SVG per mode (class ``mode-animation``) moved by one inline
script: the wireframe in an isometric view, undeformed in grey and deformed in colour by
``sin(2 pi t / ANIMATION_PERIOD_S)`` times the mode's rigid-fit motion (the figures'
rule, `survey_plots.point_motion`), scaled like shapes.png. Everything is in the page:
no network, no library.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import yaml

from .checks_html import driving_html, reciprocity_html
from .report import PAGE_STYLE, _html_table, doubt_note
from ..frf.checks import survey_checks
from .stabilization_plot import plot_stabilization
from ..outputs import staged
from .survey_plots import (DISPLAY_FRACTION, plot_frf_overview, plot_mac,
                           plot_reciprocity, plot_shapes,
                           point_motion, view_from_stored)

__all__ = ["write_survey_report", "ANIMATION_PERIOD_S", "isometric"]

ANIMATION_PERIOD_S = 1.6
SVG_SIZE_PX = (340, 260)
MODE_COLUMNS = ("mode", "frequency_hz", "frequency_hz_std", "damping_ratio",
                "damping_ratio_std", "n_runs", "mpc", "doubtful", "label", "fit_residual",
                "fit_residual_max", "model_mode", "model_mode_hz", "model_damping_ratio", "mac",
                "label_agrees", "model_label", "table_row", "table_experiment_hz", "error_pct",
                "shape_agrees", "doubt")
#: the columns the page shows first (one line per mode, fits a 1280 px window); the rest
#: (`MODE_MORE_COLUMNS`, with the mode number) fold under the table
MODE_MAIN_COLUMNS = ("mode", "frequency_hz", "frequency_hz_std", "damping_ratio", "mpc",
                     "doubtful", "label", "model_mode", "model_mode_hz", "mac", "table_row",
                     "table_experiment_hz", "error_pct")
MODE_MORE_COLUMNS = ("mode",) + tuple(c for c in MODE_COLUMNS if c not in MODE_MAIN_COLUMNS)
#: headers of the columns the display rules do not name (units where there are any)
HEADERS = {"mode": "mode", "n_runs": "runs", "mpc": "MPC [-]", "label": "measured shape",
           "doubtful": "doubtful", "doubt": "doubt (why)",
           "fit_residual": "fit residual [-]", "fit_residual_max": "worst body residual [-]",
           "model_mode": "model mode", "mac": "MAC [-]", "label_agrees": "label = model's",
           "model_label": "model mode label", "table_row": "row", "shape_agrees": "shape ok",
           "test_mode": "test mode", "prominence_db": "peak prominence [dB]",
           "visible": "visible", "experiment_hz": "paper exp [Hz]",
           "simulation_hz": "paper sim [Hz]", "shape_text": "mode shape (paper)",
           "measured_dofs": "measured DOFs [-]", "observed_motions": "observed motions [-]",
           "smallest_singular_value": "smallest scaled singular value [-]",
           "radius_of_gyration_m": "radius of gyration [m]", "unobserved": "unobserved",
           "index": "measurement", "set_index": "sensor set", "excitation": "excitation",
           "responses": "responses", "force_range_v": "force range [V]",
           "response_range_v": "response range [V]", "hits": "hits [-]", "accepted": "accepted [-]",
           "rejected_because": "rejected because", "body": "body",
           "set_min_hz": "lowest over the sets [Hz]", "set_max_hz": "highest over the sets [Hz]",
           "spread_hz": "spread [Hz]", "half_power_bandwidth_hz": "half-power bandwidth [Hz]",
           "spread_per_bandwidth": "spread / bandwidth [-]", "identified_hz": "identified [Hz]",
           "identified_std_hz": "identified std [Hz]"}


def isometric(xyz) -> np.ndarray:
    """(n, 3) global coordinates -> (n, 2) screen coordinates of an isometric view, y up:
    ``((x - y) cos 30, z - (x + y) sin 30)`` (the x axis towards the lower right, y
    towards the lower left, z up)."""
    p = np.asarray(xyz, float)
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    return np.column_stack([(p[:, 0] - p[:, 1]) * c, p[:, 2] - (p[:, 0] + p[:, 1]) * s])


def _animation_data(view) -> list[dict]:
    """Per mode: the wireframe's polylines as point indices, the points' screen positions
    and screen displacements (px), in the SVG's frame."""
    base = isometric(view.xyz_m)
    lo, hi = base.min(axis=0), base.max(axis=0)
    w, h = SVG_SIZE_PX
    margin = 0.14
    scale = min(w, h) * (1 - 2 * margin) / max(float(np.max(hi - lo)), 1e-9)
    extent = float(np.max(np.ptp(view.xyz_m, axis=0)))

    def to_px(xy):
        return np.column_stack([w / 2 + scale * (xy[:, 0] - (lo[0] + hi[0]) / 2),
                                h / 2 - scale * (xy[:, 1] - (lo[1] + hi[1]) / 2)])

    base_px = to_px(base)
    lines = []
    for line in view.lines:
        cur = []
        for k in line:
            if k < 0:
                if len(cur) > 1:
                    lines.append(cur)
                cur = []
            else:
                cur.append(int(k))
        if len(cur) > 1:
            lines.append(cur)
    out = []
    for m in range(len(view.mode_titles)):
        u = point_motion(view, m)
        peak = float(np.max(np.linalg.norm(u, axis=1))) if u.size else 0.0
        s = DISPLAY_FRACTION * extent / peak if peak > 0 else 0.0
        d = isometric(s * u) * scale * np.array([1.0, -1.0])
        out.append({"id": f"anim-mode-{m + 1}", "base": np.round(base_px, 2).tolist(),
                    "disp": np.round(d, 2).tolist(), "lines": lines})
    return out


_SCRIPT = """
(function () {
  var modes = JSON.parse(document.getElementById('mode-animation-data').textContent);
  var period = %(period)s * 1000;
  function pts(m, f, idx) {
    return idx.map(function (k) {
      return (m.base[k][0] + f * m.disp[k][0]).toFixed(1) + ',' +
             (m.base[k][1] + f * m.disp[k][1]).toFixed(1);
    }).join(' ');
  }
  var svgNS = 'http://www.w3.org/2000/svg';
  modes.forEach(function (m) {
    var svg = document.getElementById(m.id);
    m.moving = m.lines.map(function (idx) {
      var still = document.createElementNS(svgNS, 'polyline');
      still.setAttribute('points', pts(m, 0, idx));
      still.setAttribute('class', 'undeformed');
      svg.appendChild(still);
      var line = document.createElementNS(svgNS, 'polyline');
      line.setAttribute('class', 'deformed');
      svg.appendChild(line);
      return {el: line, idx: idx};
    });
    svg.setAttribute('data-ready', '1');
  });
  function frame(t) {
    var f = Math.sin(2 * Math.PI * t / period);
    modes.forEach(function (m) {
      m.moving.forEach(function (l) { l.el.setAttribute('points', pts(m, f, l.idx)); });
    });
    window.requestAnimationFrame(frame);
  }
  window.requestAnimationFrame(frame);
})();
"""


def _table(rows, columns, css_class: str = "") -> str:
    return _html_table(rows, columns, HEADERS, css_class)


def _mode_tables(modes) -> str:
    """The identified modes: the main columns, one line a mode, then the other columns
    folded (``details``) under them, all of `MODE_COLUMNS` between the two."""
    more = len(MODE_MORE_COLUMNS) - 1
    return (_table(modes, MODE_MAIN_COLUMNS, "compact modes")
            + f"\n<details class=\"more-columns\"><summary>{more} more columns: damping "
              f"std, runs, fit residuals, the model's damping and label, shape checks, "
              f"why doubtful</summary>\n"
            + _table(modes, MODE_MORE_COLUMNS) + "\n</details>")


def _settings(s) -> list[tuple[str, str]]:
    a, sv = s.attrs, s.survey["attrs"]
    refs = ", ".join(str(x) for x in np.atleast_1d(sv["references"]))
    tau = float(sv["exponential_tau_s"])
    n_meas = len(s.survey["measurements"])
    return [
        ("survey", f"{a['survey']}: {a.get('description', '')}"),
        ("method", f"{a['method'].replace('_', ' ')}; outputs: {sv['outputs']}"),
        ("references", refs),
        ("measured", f"{len(s.survey['dofs'])} DOFs at {len(s.geometry['points'])} points, "
                     f"{n_meas} measurements x {sv['runs']} runs x {sv['hits_per_point']} hits "
                     f"({sv['n_averages']} averages per FRF)"),
        ("hammer", f"{sv['hammer_model']}, {sv['hammer_tip']} tip, nominal "
                   f"{float(sv['nominal_force_n']):g} N"),
        ("sensor", f"{sv['sensor_model']}, {1e3 * float(sv['sensor_mass_kg']):g} g"),
        ("acquisition", f"{float(sv['sample_rate_hz']):g} Hz, {int(sv['n_samples'])} samples, "
                        f"bandwidth {float(sv['bandwidth_hz']):g} Hz, "
                        f"df {float(sv['resolution_hz']):g} Hz, analysis "
                        f"{float(sv['min_frequency_hz']):g}-{float(sv['max_frequency_hz']):g} Hz"
                        + ("" if not np.isfinite(tau) else f", exponential tau {tau:g} s")),
        ("file", f"{Path(s.path).name}: {a['format']}, hammerlab {a['hammerlab_version']}, "
                 f"seed {a['seed']}, written {a['created_utc']}"),
    ]


def stored_checks(s):
    """The driving-point and reciprocity checks (`frf.checks.survey_checks`) of a stored
    survey: its pooled FRF matrix over the analysis band, at the identified modes, with
    the pooled identification's residues."""
    sv = s.survey
    frf = sv["frf"]
    ids = [d["dof_id"] for d in sv["dofs"]]
    refs = [r["dof_id"] for r in sv["references"]]
    modes = list(sv["modes"])
    ident = sv.get("identification", {})
    residues = ident.get("diagram", {}).get("modes", {}).get("residues")
    band = (float(sv["attrs"]["min_frequency_hz"]), float(sv["attrs"]["max_frequency_hz"]))
    return survey_checks(frf["frequency_hz"], frf["H1"], frf["coherence"], ids, refs,
                         np.array([m["frequency_hz"] for m in modes], float), residues, band)


def _checks_section(checks, recip_images) -> str:
    """The reciprocity pairs (figure, sentence, table at the modes) and driving points."""
    if not checks.reciprocity and not checks.driving:
        return ("<h2>Reciprocity and driving points</h2>\n<p>No hammer DOF lies on a "
                "reference's point and axis: no driving point, no reciprocal pair.</p>")
    parts = ["<h2>Reciprocity and driving points</h2>",
             "<p>Reciprocity (H_ij = H_ji): the level difference of each reciprocal pair, "
             "judged where both coherences are high. Driving points (hammer on a "
             "reference's point and axis, the FRF taken as the reference is oriented): "
             "every mode's Im H at resonance and residue of one sign, an anti-resonance "
             "between resonances that peak, phase within 0..180 deg.</p>"]
    for rec, (p, cap) in zip(checks.reciprocity, recip_images):
        parts.append(f'<figure class="wide"><img src="{html.escape(p.name)}" '
                     f'alt="{html.escape(cap)}"><figcaption>{html.escape(cap)}</figcaption>'
                     f"</figure>")
        parts.append(reciprocity_html(rec))
    for dp in checks.driving:
        parts.append(driving_html(dp))
    return "\n".join(parts)


def _page(s, images, anim, checks_html: str = "") -> str:
    a = s.attrs
    settings = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                         for k, v in _settings(s))
    figs = "\n".join(f'<figure><img src="{html.escape(p.name)}" alt="{html.escape(cap)}">'
                     f"<figcaption>{html.escape(cap)}</figcaption></figure>"
                     for p, cap in images)
    modes = list(s.survey["modes"])
    w, h = SVG_SIZE_PX
    anims = "\n".join(
        f'<figure class="anim"><svg class="mode-animation" id="{d["id"]}" width="{w}" '
        f'height="{h}" viewBox="0 0 {w} {h}" role="img" aria-label="mode {k + 1}"></svg>'
        f"<figcaption>mode {r['mode']}: {r['frequency_hz']:.2f} Hz, "
        f"{100 * r['damping_ratio']:.2f} %, {html.escape(r['label'])}</figcaption></figure>"
        for k, (d, r) in enumerate(zip(anim, modes)))
    pt = s.survey["paper_table"]
    pa = s.survey["paper_table@attrs"]
    summary = (f"{int(pa['matched'])}/{len(pt)} rows matched, {int(pa['shapes_agree'])} shapes "
               f"agree" + ("" if not np.isfinite(float(pa["max_abs_error_pct"])) else
                           f", |error| max {float(pa['max_abs_error_pct']):.1f} %, mean "
                           f"{float(pa['mean_abs_error_pct']):.1f} %"))
    consistency = ""
    if "consistency" in s.survey:
        consistency = ("<h2>Roving accelerometer: the structure of each sensor set</h2>\n"
                       "<p>Each set carries its own sensors' mass: each model mode's frequency "
                       "over the sets, against its half-power bandwidth.</p>\n"
                       + _table(list(s.survey["consistency"]),
                                ("model_mode", "model_mode_hz", "label", "set_min_hz",
                                 "set_max_hz", "spread_hz", "half_power_bandwidth_hz",
                                 "spread_per_bandwidth", "identified_hz",
                                 "identified_std_hz")))
    cfg = yaml.safe_load(str(a["config_yaml"]))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{html.escape(str(a['survey']))}: hammerlab survey review</title>
<style>
{PAGE_STYLE}
div.anims {{ display: flex; flex-wrap: wrap; gap: 0.5em; }}
figure.anim {{ margin: 0; width: {w}px; font-size: 0.75em; }}
svg.mode-animation {{ border: 1px solid #ddd; background: #fcfcfc; }}
svg .undeformed {{ fill: none; stroke: #bbb; stroke-width: 1; stroke-dasharray: 3 2; }}
svg .deformed {{ fill: none; stroke: #c0392b; stroke-width: 1.6; }}
pre {{ background: #f6f6f6; padding: 0.5em; font-size: 0.8em; overflow-x: auto; }}
</style></head><body>
<h1>{html.escape(str(a['survey']))}: modal survey review</h1>
<p>Redrawn from <code>{html.escape(Path(s.path).name)}</code> alone.</p>
<table>{settings}</table>
<h2>Identified modes</h2>
{doubt_note(modes, 'frequency_hz')}
{_mode_tables(modes)}
{checks_html}
<h2>Mode animations</h2>
<p>Isometric view; each mode moves the wireframe by its measured shape's rigid-body fit
(grey: undeformed).</p>
<div class="anims">
{anims}
</div>
<h2>The paper's Table 2 by the survey alone (frequency and measured shape)</h2>
<p>{html.escape(summary)}</p>
{_table(list(pt), ("row", "shape_text", "experiment_hz", "simulation_hz", "test_mode",
                   "frequency_hz", "error_pct", "shape_agrees"))}
<div class="figures">
{figs}
</div>
<h2>Model modes the survey can see</h2>
{_table(list(s.survey["visibility"]), ("model_mode", "frequency_hz", "damping_ratio", "label",
                                       "visible", "prominence_db", "test_mode"))}
<h2>Each body's rigid motion from its measured DOFs</h2>
{_table(list(s.geometry["observability"]), ("body", "measured_dofs", "observed_motions",
                                             "smallest_singular_value", "radius_of_gyration_m",
                                             "unobserved"))}
{consistency}
<h2>Measurements</h2>
{_table(list(s.survey["measurements"]), ("index", "set_index", "excitation", "responses",
                                         "force_range_v", "response_range_v", "hits",
                                         "accepted", "rejected_because"))}
<h2>Resolved survey configuration</h2>
<pre>{html.escape(yaml.safe_dump(cfg, sort_keys=False))}</pre>
<script type="application/json" id="mode-animation-data">{json.dumps(anim)}</script>
<script>{_SCRIPT % {"period": ANIMATION_PERIOD_S}}</script>
</body></html>
"""


def write_survey_report(h5_path, out_dir) -> list[Path]:
    """Draw the survey's figures and ``index.html`` from a survey file (module doc)."""
    import h5py
    from .hdf5.reader import read_identification
    from .hdf5.survey import read_survey
    s = read_survey(h5_path)
    with h5py.File(s.path, "r") as f:        # the stored diagram, read as the test file's is
        diagram = read_identification(f["survey/identification"]).diagram
    final = Path(out_dir)
    with staged(final) as out:                   # a failure leaves no half report
        sv = s.survey
        modes = list(sv["modes"])
        model_no = sv["correlation"]["model_modes"]
        model_f = s.model["modes"]["frequency_hz"]
        test = [f"{r['mode']}: {r['frequency_hz']:.1f} Hz" for r in modes]
        model = [f"{int(j)}: {model_f[int(j) - 1]:.1f} Hz" for j in model_no]
        name = str(s.attrs["survey"])
        view = view_from_stored(s)
        frf = sv["frf"]
        images = [
            (plot_frf_overview(frf["frequency_hz"], frf["H1"], frf["coherence"],
                               (float(sv["attrs"]["min_frequency_hz"]),
                                float(sv["attrs"]["max_frequency_hz"])),
                               out / "frf_overview.png",
                               title=f"{name}: all {np.asarray(frf['H1']).shape[0]} x "
                                     f"{np.asarray(frf['H1']).shape[1]} FRFs, their sum, the "
                                     f"CMIF and the coherence",
                               indicator_hz=diagram.indicator_frequency_hz,
                               indicator=diagram.mode_indicator,
                               mode_hz=[r["frequency_hz"] for r in modes]),
             "every FRF's magnitude and their sum, the complex mode indicator of the FRF "
             "matrix and every FRF's coherence, with the identified modes"),
            (plot_mac(sv["correlation"]["mac"], test, model, out / "mac.png",
                      title=f"{name}: MAC of the measured shapes against the model's modes",
                      xlabel="model mode", ylabel="test mode"),
             "MAC of the measured shapes against the model's modes, at the measured DOFs"),
            (plot_mac(sv["correlation"]["automac"], test, test, out / "automac.png",
                      title=f"{name}: AutoMAC of the measured shapes", xlabel="test mode",
                      ylabel="test mode"), "AutoMAC of the measured shapes"),
            (plot_shapes(view, out / "shapes.png"),
             "each mode on the wireframe, undeformed and deformed, in the two views that "
             "show its motion"),
            (plot_stabilization(diagram, out / "stabilization.png",
                                title=f"{name}: stabilization diagram of the pooled survey"),
             "stabilization diagram of the pooled survey FRF matrix"),
        ]
        checks = stored_checks(s)
        recip = []
        for k, rec in enumerate(checks.reciprocity):
            p = out / ("reciprocity.png" if k == 0 else f"reciprocity_{k + 1}.png")
            recip.append((plot_reciprocity(rec, checks.magnitudes[k], p,
                                           title=f"{name}: reciprocity {rec.dof_i} / "
                                                 f"{rec.dof_j} against {rec.dof_j} / "
                                                 f"{rec.dof_i}"),
                          f"reciprocal pair {rec.dof_i} / {rec.dof_j}: both FRFs, their "
                          f"level difference and coherences"))
        page = out / "index.html"
        page.write_text(_page(s, images, _animation_data(view),
                              _checks_section(checks, recip)), encoding="utf-8")
        written = [p for p, _ in images] + [p for p, _ in recip] + [page]
    return [final / p.name for p in written]
