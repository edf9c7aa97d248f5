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
script, from the frame data in the page (JSON, ``mode-animation-data``, `animation_data`):
each point of the wireframe moves by the MEASURED complex shape, ``Re(U e^{i w t})`` with
``U`` the sum of its measured DOFs' components times their directions
(`survey_plots.measured_motion`: each DOF with its own phase), or, by choice, by each
body's rigid-body fit times ``cos(w t)`` (`survey_plots.point_motion`), the largest
motion drawn as DISPLAY_FRACTION of the stage's size times an amplitude factor. Node
labels (the UFF node numbers), an x, y, z triad, and controls: play/pause, phase,
amplitude, measured or fitted shape, azimuth and elevation (drag a view, or buttons;
`survey_plots.view_project` is the projection). The script exposes
``window.hammerlabAnimation`` (its state, ``project``, ``frame3d``, ``setPhase``...), which
the tests use. Everything is in the page: no network, no library.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import yaml

from .checks_html import driving_html, reciprocity_html
from .report import COMPLEXITY_NOTE, PAGE_STYLE, _html_table, doubt_note
from ..frf.checks import survey_checks
from .stabilization_plot import plot_stabilization
from ..outputs import staged
from .survey_plots import (DISPLAY_FRACTION, plot_frf_overview, plot_mac,
                           plot_reciprocity, plot_shapes,
                           VIEW_AZIMUTH_DEG, VIEW_ELEVATION_DEG, measured_motion,
                           point_motion, view_from_stored, view_project)

__all__ = ["write_survey_report", "ANIMATION_PERIOD_S", "view_project", "animation_data"]

ANIMATION_PERIOD_S = 1.6
SVG_SIZE_PX = (400, 300)
#: the share of the SVG's smaller side left free on each side of the structure
ANIMATION_MARGIN = 0.08
MODE_COLUMNS = ("mode", "frequency_hz", "frequency_hz_std", "damping_ratio",
                "damping_ratio_std", "n_runs", "mpc", "mpd_deg", "complexity", "doubtful",
                "label", "fit_residual", "fit_residual_max", "model_mode", "model_mode_hz",
                "model_damping_ratio", "mac", "label_agrees", "model_label", "table_row",
                "table_experiment_hz", "error_pct", "shape_agrees", "doubt")
#: the columns the page shows first (one line per mode, fits a 1280 px window); the rest
#: (`MODE_MORE_COLUMNS`, with the mode number) fold under the table
MODE_MAIN_COLUMNS = ("mode", "frequency_hz", "frequency_hz_std", "damping_ratio", "mpc",
                     "mpd_deg", "complexity", "doubtful", "label", "model_mode",
                     "model_mode_hz", "mac", "table_row", "table_experiment_hz", "error_pct")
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


def _polylines(view) -> list[list[int]]:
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
    return lines


def animation_data(view, node_numbers=None) -> dict:
    """What the page's script draws (module doc), as plain lists: the points (m), their
    names and node numbers, the trace lines, the view (size in px, scale in px/m, centre,
    start azimuth and elevation in deg) and per mode the measured complex motion of every
    point (``re``, ``im``: `survey_plots.measured_motion`) and its rigid-body fit
    (``rigid``: `survey_plots.point_motion`), each with the scale (m per unit of the
    shape) that draws its largest motion as DISPLAY_FRACTION of the stage's extent."""
    xyz = np.asarray(view.xyz_m, float)
    w, h = SVG_SIZE_PX
    centre = 0.5 * (xyz.min(axis=0) + xyz.max(axis=0))
    radius = max(float(np.max(np.linalg.norm(xyz - centre, axis=1))), 1e-9)
    scale = min(w, h) * (1 - 2 * ANIMATION_MARGIN) / (2 * radius)
    extent = float(np.max(np.ptp(xyz, axis=0)))
    measured = set(view.measured_points)
    nodes = (list(range(1, len(view.point_names) + 1)) if node_numbers is None
             else [int(n) for n in node_numbers])
    modes = []
    for m in range(len(view.mode_titles)):
        u = measured_motion(view, m)
        peak = float(np.max(np.linalg.norm(np.abs(u), axis=1))) if u.size else 0.0
        r = point_motion(view, m)
        peak_r = float(np.max(np.linalg.norm(r, axis=1))) if r.size else 0.0
        modes.append({
            "id": f"anim-mode-{m + 1}", "title": view.mode_titles[m],
            "re": np.round(u.real, 6).tolist(), "im": np.round(u.imag, 6).tolist(),
            "scale_measured": DISPLAY_FRACTION * extent / peak if peak > 0 else 0.0,
            "rigid": np.round(r, 6).tolist(),
            "scale_rigid": DISPLAY_FRACTION * extent / peak_r if peak_r > 0 else 0.0})
    return {"points": xyz.tolist(), "names": list(view.point_names), "nodes": nodes,
            "measured": [k in measured for k in range(len(view.point_names))],
            "lines": _polylines(view),
            "view": {"size": [w, h], "scale_px_per_m": scale, "centre": centre.tolist(),
                     "azimuth_deg": VIEW_AZIMUTH_DEG, "elevation_deg": VIEW_ELEVATION_DEG,
                     "period_s": ANIMATION_PERIOD_S},
            "modes": modes}


_SCRIPT = """
(function () {
  var data = JSON.parse(document.getElementById('mode-animation-data').textContent);
  var V = data.view, W = V.size[0], H = V.size[1], S = V.scale_px_per_m;
  var NS = 'http://www.w3.org/2000/svg';
  var st = {az: V.azimuth_deg, el: V.elevation_deg, amp: 1, kind: 'measured',
            playing: true, phase: 0, last: null};
  function project(p) {
    var a = st.az * Math.PI / 180, e = st.el * Math.PI / 180, c = V.centre;
    var x = p[0] - c[0], y = p[1] - c[1], z = p[2] - c[2];
    var h = x * Math.cos(a) - y * Math.sin(a), d = x * Math.sin(a) + y * Math.cos(a);
    return [W / 2 + S * h, H / 2 - S * (z * Math.cos(e) - d * Math.sin(e))];
  }
  // every point's position (m) in mode m at phase wt: the measured Re(U e^{i wt}) or the
  // rigid-body fit times cos(wt), times the scale and the amplitude factor
  function frame3d(m, phase, kind) {
    var M = data.modes[m], c = Math.cos(phase), s = Math.sin(phase);
    kind = kind || st.kind;
    return data.points.map(function (p, k) {
      var out = [];
      for (var i = 0; i < 3; i++) {
        var u = kind === 'rigid' ? M.scale_rigid * M.rigid[k][i] * c
                                 : M.scale_measured * (M.re[k][i] * c - M.im[k][i] * s);
        out.push(p[i] + st.amp * u);
      }
      return out;
    });
  }
  function el(name, attrs, parent) {
    var e = document.createElementNS(NS, name);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    parent.appendChild(e);
    return e;
  }
  function pts(xy, idx) {
    return idx.map(function (k) { return xy[k][0].toFixed(1) + ',' + xy[k][1].toFixed(1); })
              .join(' ');
  }
  var views = data.modes.map(function (M, m) {
    var svg = document.getElementById(M.id);
    var g = {svg: svg, still: [], moving: [], dots: [], labels: [], axes: []};
    data.lines.forEach(function () {
      g.still.push(el('polyline', {'class': 'undeformed'}, svg));
    });
    data.lines.forEach(function () {
      g.moving.push(el('polyline', {'class': 'deformed'}, svg));
    });
    data.points.forEach(function (p, k) {
      var dot = el('circle', {r: 2.4, 'class': data.measured[k] ? 'node measured'
                                                                   : 'node unmeasured'}, svg);
      el('title', {}, dot).textContent = data.nodes[k] + ': ' + data.names[k];
      g.dots.push(dot);
      var t = el('text', {'class': 'node-label'}, svg);
      t.textContent = String(data.nodes[k]);
      g.labels.push(t);
    });
    var triad = el('g', {'class': 'triad'}, svg);
    ['x', 'y', 'z'].forEach(function (name) {
      var line = el('line', {'class': 'axis axis-' + name}, triad);
      var t = el('text', {'class': 'axis-label'}, triad);
      t.textContent = name;
      g.axes.push({line: line, text: t});
    });
    svg.addEventListener('pointerdown', function (ev) {
      var x0 = ev.clientX, y0 = ev.clientY, a0 = st.az, e0 = st.el;
      svg.setPointerCapture(ev.pointerId);
      function move(e) {
        setView(a0 - 0.5 * (e.clientX - x0), e0 + 0.5 * (e.clientY - y0));
      }
      function up() {
        svg.removeEventListener('pointermove', move);
        svg.removeEventListener('pointerup', up);
      }
      svg.addEventListener('pointermove', move);
      svg.addEventListener('pointerup', up);
    });
    svg.setAttribute('data-ready', '1');
    return g;
  });
  function draw() {
    var base = data.points.map(project);
    var origin = [22, H - 22], c = V.centre;
    var tips = [[1, 0, 0], [0, 1, 0], [0, 0, 1]].map(function (ax) {
      var q = project([c[0] + ax[0], c[1] + ax[1], c[2] + ax[2]]), o = project(c);
      return [(q[0] - o[0]) / S, (q[1] - o[1]) / S];
    });
    views.forEach(function (g, m) {
      var xy = frame3d(m, st.phase).map(project);
      data.lines.forEach(function (idx, j) {
        g.still[j].setAttribute('points', pts(base, idx));
        g.moving[j].setAttribute('points', pts(xy, idx));
      });
      xy.forEach(function (q, k) {
        g.dots[k].setAttribute('cx', q[0].toFixed(2));
        g.dots[k].setAttribute('cy', q[1].toFixed(2));
        g.labels[k].setAttribute('x', (q[0] + 3).toFixed(1));
        g.labels[k].setAttribute('y', (q[1] - 3).toFixed(1));
      });
      g.axes.forEach(function (a, i) {
        var x = origin[0] + 16 * tips[i][0], y = origin[1] + 16 * tips[i][1];
        a.line.setAttribute('x1', origin[0]); a.line.setAttribute('y1', origin[1]);
        a.line.setAttribute('x2', x.toFixed(1)); a.line.setAttribute('y2', y.toFixed(1));
        a.text.setAttribute('x', (origin[0] + 21 * tips[i][0] - 3).toFixed(1));
        a.text.setAttribute('y', (origin[1] + 21 * tips[i][1] + 3).toFixed(1));
      });
    });
    var ph = document.getElementById('anim-phase');
    if (ph) ph.value = String(Math.round((st.phase * 180 / Math.PI) % 360));
    var out = document.getElementById('anim-view-text');
    if (out) out.textContent = 'azimuth ' + st.az.toFixed(0) + ' deg, elevation ' +
                               st.el.toFixed(0) + ' deg, amplitude x' + st.amp.toFixed(1);
  }
  function setView(az, elev) {
    st.az = ((az % 360) + 360) % 360;
    st.el = Math.max(-90, Math.min(90, elev));
    draw();
  }
  function setPhase(phase) { st.phase = phase; draw(); }
  function setPlaying(on) {
    st.playing = on; st.last = null;
    var b = document.getElementById('anim-play');
    if (b) b.textContent = on ? 'pause' : 'play';
  }
  function tick(t) {
    if (st.playing) {
      if (st.last !== null) st.phase = (st.phase + 2 * Math.PI * (t - st.last) /
                                        (1000 * V.period_s)) % (2 * Math.PI);
      st.last = t;
      draw();
    }
    window.requestAnimationFrame(tick);
  }
  function bind(id, ev, fn) {
    var e = document.getElementById(id);
    if (e) e.addEventListener(ev, function () { fn(e); });
  }
  bind('anim-play', 'click', function () { setPlaying(!st.playing); });
  bind('anim-amplitude', 'input', function (e) { st.amp = parseFloat(e.value); draw(); });
  bind('anim-phase', 'input', function (e) {
    setPlaying(false); setPhase(parseFloat(e.value) * Math.PI / 180);
  });
  bind('anim-kind', 'change', function (e) { st.kind = e.value; draw(); });
  [['anim-left', -15, 0], ['anim-right', 15, 0], ['anim-up', 0, 10], ['anim-down', 0, -10]]
    .forEach(function (b) {
      bind(b[0], 'click', function () { setView(st.az + b[1], st.el + b[2]); });
    });
  bind('anim-reset', 'click', function () { setView(V.azimuth_deg, V.elevation_deg); });
  window.hammerlabAnimation = {data: data, state: st, project: project, frame3d: frame3d,
                               draw: draw, setView: setView, setPhase: setPhase,
                               setPlaying: setPlaying};
  draw();
  window.requestAnimationFrame(tick);
})();
"""

#: the controls above the animations (ids the script binds)
_CONTROLS = """<div class="anim-controls no-print" role="group" aria-label="animation controls">
<button type="button" id="anim-play">pause</button>
<label>phase [deg] <input type="range" id="anim-phase" min="0" max="359" step="1"
 value="0"></label>
<label>amplitude [x] <input type="range" id="anim-amplitude" min="0" max="4" step="0.1"
 value="1"></label>
<label>shape <select id="anim-kind"><option value="measured" selected>measured (complex,
 each DOF its own phase)</option><option value="rigid">rigid-body fit</option></select>
</label>
<span>view <button type="button" id="anim-left" title="azimuth -15 deg">&#8592;</button>
<button type="button" id="anim-right" title="azimuth +15 deg">&#8594;</button>
<button type="button" id="anim-up" title="elevation +10 deg">&#8593;</button>
<button type="button" id="anim-down" title="elevation -10 deg">&#8595;</button>
<button type="button" id="anim-reset">isometric</button></span>
<span id="anim-view-text"></span>
</div>"""


def _json_in_html(data) -> str:
    """JSON safe inside a ``script`` element (no ``</`` closes it early)."""
    return json.dumps(data).replace("</", "<\\/")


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
        f"{100 * r['damping_ratio']:.2f} %, MPC {r['mpc']:.3f}, MPD {r['mpd_deg']:.1f} deg, "
        f"{html.escape(r['label'])}</figcaption></figure>"
        for k, (d, r) in enumerate(zip(anim["modes"], modes)))
    legend = ", ".join(f"{n} {html.escape(str(p))}"
                       for n, p in zip(anim["nodes"], anim["names"]))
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
svg.mode-animation {{ border: 1px solid #ddd; background: #fcfcfc; cursor: grab;
                     touch-action: none; }}
svg .undeformed {{ fill: none; stroke: #bbb; stroke-width: 1; stroke-dasharray: 3 2; }}
svg .deformed {{ fill: none; stroke: #c0392b; stroke-width: 1.6; }}
svg .node.measured {{ fill: #c0392b; }}
svg .node.unmeasured {{ fill: #fff; stroke: #c0392b; stroke-width: 1; }}
svg .node-label {{ font-size: 8px; fill: #444; }}
svg .axis {{ stroke-width: 1.4; }}
svg .axis-x {{ stroke: #d62728; }} svg .axis-y {{ stroke: #2ca02c; }}
svg .axis-z {{ stroke: #1f77b4; }}
svg .axis-label {{ font-size: 9px; font-weight: bold; fill: #333; }}
div.anim-controls {{ display: flex; flex-wrap: wrap; gap: 0.4em 1.2em; align-items: center;
                    margin: 0.5em 0; font-size: 0.85em; }}
pre {{ background: #f6f6f6; padding: 0.5em; font-size: 0.8em; overflow-x: auto; }}
</style></head><body>
<h1>{html.escape(str(a['survey']))}: modal survey review</h1>
<p>Redrawn from <code>{html.escape(Path(s.path).name)}</code> alone.</p>
<table>{settings}</table>
<h2>Identified modes</h2>
<p>{html.escape(COMPLEXITY_NOTE)}</p>
{doubt_note(modes, 'frequency_hz')}
{_mode_tables(modes)}
{checks_html}
<h2>Mode animations</h2>
<p>Each mode as measured: every measured DOF moves along its direction with its own
amplitude and phase, Re(&psi; e<sup>i&omega;t</sup>), so a complex mode shows its
travelling parts; a point moves only along its measured directions (filled dot: a point
with a measured DOF, hollow: none, it stays still). Or, by the shape selector, each
body's rigid-body fit of the real shape times cos &omega;t. Grey dashed: undeformed; the
largest motion is drawn as {100 * DISPLAY_FRACTION:.0f} % of the stage's size times the
amplitude factor. Drag a view (or use the arrows) to turn it; the triad shows the global
x, y, z axes. Nodes (UFF numbers): {legend}.</p>
{_CONTROLS}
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
<script type="application/json" id="mode-animation-data">{_json_in_html(anim)}</script>
<script>{_SCRIPT}</script>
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
        nodes = [int(p["uff_node"]) for p in s.geometry["points"]]
        page.write_text(_page(s, images, animation_data(view, nodes),
                              _checks_section(checks, recip)), encoding="utf-8")
        written = [p for p, _ in images] + [p for p, _ in recip] + [page]
    return [final / p.name for p in written]
