"""Review plots and a static HTML page redrawn from a hammerlab-impact HDF5 file alone.

`write_report(h5_path, out_dir)` reads nothing but the file, through the one reader
(`hammerlab.export.hdf5.read_result`, its `StoredResult`; no config, no model code), so
what a reviewer sees is what the file holds. It writes into ``out_dir``:

* ``frf_chNN.png`` per response channel: |H1| (log), phase and coherence of every run and
  of the run average, the picked peaks (per run, and the summary's mean per mode) and the
  paper's modal-table frequencies as vertical lines (matched rows solid, others dotted);
* ``force_hits.png``: the force pulses of every hit around the trigger (rejected hits in red)
  and their amplitude spectra ``dt |rfft(w x)|`` with the stored force window
  (`StoredRun.force_amplitude`: `hammerlab.frf.estimators.force_amplitude` of the stored
  records);
* ``hit_records.png`` (a full file): the first accepted hit's force record with the force
  window, its response time history with the response (exponential) window, and the
  windowed response;
* ``h1_h2.png``: |H1| and |H2| of the run average with the coherence;
* ``hits.png``: peak force and contact duration per hit, accepted or rejected, by run;
* ``index.html``: the key settings (whether the test is a driving point, and if so its
  checks, `frf.checks.driving_point`), the figures, the comparison and summary tables, and
  the FRF synthesis of the identified model per FRF (its correlation and error; the
  FRF figures draw the synthesis over the measured H1), or why there is none (peak
  picking has no modal model).

Matplotlib is used through `matplotlib.figure.Figure` (the Agg canvas), never pyplot, so no
display and no global state are touched.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import yaml
from matplotlib.figure import Figure

from .checks_html import driving_html
from .formatting import display_headers, display_rows
from ..frf.checks import one_reference_driving_points, survey_pairs
from .page_style import PAGE_STYLE as _PAGE_STYLE
from .frfplot import FRFView, build_frf_view, draw_frf
from .hdf5.reader import read_result
from .stabilization_plot import plot_stabilization
from ..outputs import staged

__all__ = ["write_report"]

RUN_ALPHA = 0.45
DPI = 110


# ----------------------------------------------------------------------------- reading
def _str_list(v) -> list[str]:
    return [x.decode() if isinstance(x, bytes) else str(x) for x in np.atleast_1d(v)]


def _run_name(run) -> str:
    """A run's name in the file (``runs/run_NN``), as the figures label it."""
    return f"run_{run.run:02d}"


def _responses(r) -> list[dict]:
    """The response channels of a `StoredResult` (its ``channels`` of role response)."""
    return [c for c in r.channels if c["role"] == "response"]


def _method(r) -> str:
    """The identification method the file's test used (``peaks`` without the group)."""
    return r.identification.method if r.identification is not None else "peaks"


def _n_averages(run) -> int:
    """The hits a stored run averaged (its FRF's, or the run's count in a summary file)."""
    return run.frf.n_averages if run.frf is not None else int(run.attrs.get("n_accepted", 0))


# ----------------------------------------------------------------------------- figures
def _frf_view(r) -> FRFView:
    """The FRF figure's data from a `StoredResult`, by the builder of the figure `hammerlab
    run` draws (`frfplot.build_frf_view`; the file keeps no noise-free H1)."""
    sec, av = r.section_attrs, r.average
    gff = av["Gff"] if "Gff" in av else np.mean([run.frf.Gff for run in r.runs], axis=0)
    return build_frf_view(
        test=r.test, description=str(sec["description"]),
        reference=str(sec["excitation_dof_id"]), channels=[c["dof_id"] for c in _responses(r)],
        frequency_hz=av["frequency_hz"], average_h1=av["H1"], coherence=av["coherence"],
        gff=gff, n_averages=sum(_n_averages(run) for run in r.runs),
        runs=[(_run_name(run), run.frf.H1) for run in r.runs],
        modes=[(m["channel"], m["peak_hz_mean"], m["table_row"]) for m in r.summary],
        table=[(t["row"], t["experiment_hz"]) for t in r.paper_table],
        band_hz=(float(sec.get("min_frequency_hz", 0.0)),
                 float(sec.get("max_frequency_hz", np.inf))),
        min_coherence=float(sec.get("min_coherence", 0.0)),
        outside_band=[(o["channel_index"], o["frequency_hz"]) for o in r.outside_band],
        method=_method(r), synthesis=r.synthesis)


def _frf_figure(r, k: int, unwrapped_phase: bool = False) -> Figure:
    return draw_frf(_frf_view(r), [k], unwrapped_phase=unwrapped_phase, dpi=DPI)


def _force_window_s(r) -> tuple[float, float]:
    """The time span the force figure shows, s: the pulse, and a rebound 2-8 ms after it."""
    pre = float(r.section_attrs["pretrigger_s"])
    longest = max((h["pulse_duration_s"] for run in r.runs for h in run.hits), default=1e-3)
    return max(0.0, pre - max(2e-3, longest)), pre + max(12e-3, 8 * longest)


def _draw_hit(ax_t, ax_f, t, sel, x, fr, F, keep, ok, lab) -> None:
    """One hit's force pulse (time axes) and amplitude spectrum (frequency axes)."""
    color = "tab:blue" if ok else "tab:red"
    ax_t.plot(1e3 * t[sel], x[sel], color=color, lw=0.6, alpha=0.35 if ok else 0.8,
              label=lab)
    ax_f.semilogy(fr[keep], F[keep], color=color, lw=0.5, alpha=0.25 if ok else 0.7)


def _db_lines(ax_f, spectra) -> None:
    """-10 and -20 dB lines under the median first-line amplitude of the accepted hits."""
    if not spectra:
        return
    ref = np.median([s[1] for s in spectra])
    for db in (-10, -20):
        ax_f.axhline(ref * 10 ** (db / 20), color="0.3", lw=0.6, ls=":")
        ax_f.annotate(f"{db} dB", (0.99, ref * 10 ** (db / 20)),
                      xycoords=("axes fraction", "data"), ha="right", va="bottom", fontsize=7)


def _force_figure(r) -> Figure:
    """Every hit's force pulse around the trigger and its amplitude spectrum ``dt |rfft(w
    x)|`` with the stored force window (`StoredRun.force_amplitude`), from a full file's
    records."""
    fig = Figure(figsize=(10, 4.2), dpi=DPI, layout="constrained")
    ax_t, ax_f = fig.subplots(1, 2)
    sec = r.section_attrs
    pre = float(sec["pretrigger_s"])
    t_lo, t_hi = _force_window_s(r)
    labels = {True: "accepted hit", False: "rejected hit"}    # each given once
    spectra = []
    for run in r.runs:
        t = run.time_s
        sel = (t >= t_lo) & (t <= t_hi)
        fr, F = run.force_amplitude()
        keep = fr <= float(sec["bandwidth_hz"]) * (1 + 1e-12)
        for h, ok in enumerate(run.accepted):
            _draw_hit(ax_t, ax_f, t, sel, run.force_n[h], fr, F[h], keep, ok,
                      labels.pop(bool(ok), None))
            if ok:
                spectra.append(F[h, keep])
    ax_t.axvline(1e3 * pre, color="k", lw=0.6, ls="--", label="trigger (pretrigger)")
    ax_t.axhline(float(sec["trigger_level_n"]), color="0.4", lw=0.6, ls=":",
                 label=f"trigger level {float(sec['trigger_level_n']):g} N")
    ax_t.set_xlabel("time from record start [ms]")
    ax_t.set_ylabel("force [N]")
    ax_t.set_title(f"force pulses ({sec['hammer_model']}, {sec['hammer_tip']} tip)", fontsize=10)
    ax_t.legend(fontsize=7)
    _db_lines(ax_f, spectra)
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("force spectrum |F(f)| [N s]")
    ax_f.set_title("force spectra of every hit (force window applied)", fontsize=10)
    ax_f.set_xlim(0, float(sec["bandwidth_hz"]))
    for ax in (ax_t, ax_f):
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return fig


def _h1_h2_figure(r) -> Figure:
    """|H1| and |H2| of the run average (log, (m/s^2)/N) of every response channel, with
    the ordinary coherence [-]: where noise sits on the response H1 reads low, where it
    sits on the force H2 reads high (Ewins sec. 4.5); ``H1 / H2`` is the coherence."""
    av, chans = r.average, _responses(r)
    f = av["frequency_hz"]
    sec = r.section_attrs
    band = (f >= float(sec.get("min_frequency_hz", 0.0))) & \
           (f <= float(sec.get("max_frequency_hz", np.inf)))
    fig = Figure(figsize=(10, 5.6), dpi=DPI, layout="constrained")
    ax_h, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1.3])
    for k, ch in enumerate(chans):
        ax_h.semilogy(f[band], np.abs(av["H1"][k][band]), lw=1.0, color=f"C{2 * k}",
                      label=f"|H1| {ch['dof_id']}")
        ax_h.semilogy(f[band], np.abs(av["H2"][k][band]), lw=0.9, ls="--",
                      color=f"C{2 * k + 1}", label=f"|H2| {ch['dof_id']}")
        ax_c.plot(f[band], av["coherence"][k][band], lw=0.8, color=f"C{2 * k}",
                  label=f"coherence {ch['dof_id']}")
    ax_h.set_ylabel("|H| [(m/s^2)/N]")
    ax_h.set_title(f"{r.test}: H1 and H2 of the run average, / "
                   f"{sec['excitation_dof_id']}", fontsize=10)
    ax_h.legend(fontsize=7, loc="lower right", ncols=max(1, len(chans)))
    ax_c.set_ylim(0, 1.05)
    ax_c.set_ylabel("coherence [-]")
    ax_c.set_xlabel("frequency [Hz]")
    for ax in (ax_h, ax_c):
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return fig


def _first_accepted(r):
    """(run, hit index) of the first accepted hit of a full file, or None."""
    for run in r.runs:
        ok = np.flatnonzero(np.asarray(run.accepted, bool))
        if ok.size:
            return run, int(ok[0])
    return None


def _records_figure(r, run, h: int) -> Figure:
    """One accepted hit: its force record [N] with the force window [-] (the pulse, zoomed),
    and its response records [m/s^2] over the whole record with the exponential window
    [-] overlaid, each window on a second axis; then the windowed response."""
    t = run.time_s
    sec = r.section_attrs
    t_lo, t_hi = _force_window_s(r)
    chans = _responses(r)
    fig = Figure(figsize=(10, 7.2), dpi=DPI, layout="constrained")
    ax_f, ax_r, ax_w = fig.subplots(3, 1)
    sel = (t >= t_lo) & (t <= max(t_hi, t_lo + 1.2 * float(sec["force_window_s"])))
    ax_f.plot(1e3 * t[sel], run.force_n[h][sel], color="tab:blue", lw=0.9, label="force")
    ax_f.set_ylabel("force [N]")
    ax_f.set_xlabel("time from record start [ms]")
    tw = ax_f.twinx()
    tw.plot(1e3 * t[sel], run.window_force[sel], color="k", lw=0.8, ls="--",
            label="force window")
    tw.set_ylim(0, 1.1)
    tw.set_ylabel("window [-]")
    ax_f.set_title(f"{_run_name(run)} hit {h + 1}: force record and force window "
                   f"({1e3 * float(sec['force_window_s']):g} ms)", fontsize=10)
    ax_f.legend(fontsize=7, loc="upper right")
    tw.legend(fontsize=7, loc="center right")
    tau = float(sec["exponential_tau_s"])
    for k, ch in enumerate(chans):
        y = run.response_ms2[h, k]
        ax_r.plot(t, y, lw=0.5, color=f"C{k}", label=f"response {ch['dof_id']}")
        ax_w.plot(t, run.window_response * y, lw=0.5, color=f"C{k}",
                  label=f"windowed {ch['dof_id']}")
    for ax in (ax_r, ax_w):
        ax.set_ylabel("acceleration [m/s^2]")
        ax.set_xlabel("time from record start [s]")
        ax.legend(fontsize=7, loc="upper right")
    tr = ax_r.twinx()
    tr.plot(t, run.window_response, color="k", lw=0.8, ls="--",
            label="exponential window" if np.isfinite(tau) else "response window")
    tr.set_ylim(0, 1.1)
    tr.set_ylabel("window [-]")
    tr.legend(fontsize=7, loc="center right")
    ax_r.set_title("response time history of the hit, with the response window"
                   + (f" (exponential, tau {tau:g} s)" if np.isfinite(tau) else ""),
                   fontsize=10)
    ax_w.set_title("the response as the FRF sees it (window applied)", fontsize=10)
    for ax in (ax_f, ax_r, ax_w):
        ax.grid(True, lw=0.3, alpha=0.5)
    return fig


#: marker and colour of each rejection reason in the hit figure, in the reasons' sorted order
REJECT_STYLES = tuple(zip("xs^Dv*", ("tab:red", "tab:orange", "tab:purple", "tab:brown",
                                     "tab:pink", "tab:olive")))


def _reject_styles(r) -> dict:
    """``{reason: (marker, colour)}`` of the file's rejected hits (``surplus`` for a hit
    rejected for none), in sorted order."""
    reasons = sorted({h["reason"] or "surplus" for run in r.runs for h in run.hits
                      if not h["accepted"]})
    return dict(zip(reasons, REJECT_STYLES))


def _plot_run_hits(axes, x, series, ok, why, styles, seen: set, first: bool) -> None:
    """One run's hits at ``x`` on each of ``axes`` (its values in ``series``): accepted
    ones as dots, rejected ones by reason; the first axes' legend names each reason once
    (``seen``) and the accepted ones for the ``first`` run."""
    for ax, y in zip(axes, series):
        main = ax is axes[0]
        ax.plot(x[ok], y[ok], "o", color="tab:blue", ms=4,
                label="accepted" if first and main else None)
        for reason, (m, c) in styles.items():
            sel = ~ok & (why == reason)
            if sel.any():
                ax.plot(x[sel], y[sel], m, color=c, ms=6, mfc="none",
                        label=f"rejected: {reason}" if main and reason not in seen else None)
                if main:
                    seen.add(reason)


def _hits_figure(r) -> Figure:
    """Peak force and (unless the tip's contact time is one for every hit) contact duration
    of every hit, run after run, accepted or rejected by reason."""
    sec = r.section_attrs
    durations = [1e3 * h["pulse_duration_s"] for run in r.runs for h in run.hits]
    constant = bool(durations) and np.ptp(durations) <= 0.01 * np.mean(durations)
    fig = Figure(figsize=(10, 3.4 if constant else 5), dpi=DPI, layout="constrained")
    # a linear tip: one duration, said in words instead of a flat line
    axes = [fig.subplots(1, 1)] if constant else list(fig.subplots(2, 1, sharex=True))
    styles = _reject_styles(r)
    x0 = 0
    ticks, labels, seen = [], [], set()
    for run in r.runs:
        hits = run.hits
        x = x0 + np.arange(1, len(hits) + 1)
        ok = np.array([h["accepted"] for h in hits], bool)
        series = (np.array([h["peak_force_n"] for h in hits]),
                  1e3 * np.array([h["pulse_duration_s"] for h in hits]))
        why = np.array([h["reason"] or "surplus" for h in hits])
        _plot_run_hits(axes, x, series, ok, why, styles, seen, x0 == 0)
        ticks.append(x0 + (len(hits) + 1) / 2)
        labels.append(f"{_run_name(run)}\n{int(ok.sum())}/{len(hits)} accepted")
        x0 += len(hits) + 2
        for ax in axes:
            ax.axvline(x0 - 1, color="0.7", lw=0.6)
    ax_p = axes[0]
    ax_p.axhline(float(sec["nominal_force_n"]), color="0.4", lw=0.6, ls="--",
                 label=f"nominal {float(sec['nominal_force_n']):g} N")
    ax_p.set_ylabel("peak force [N]")
    ax_p.legend(fontsize=7, ncol=3)
    title = "hit acceptance (every hit, in order)"
    if constant:
        title += (f"; contact duration {np.mean(durations):.3g} ms for every hit (the "
                  f"{sec['hammer_tip']} tip is linear: its contact time does not depend "
                  f"on the force)")
        ax_p.set_xticks(ticks, labels, fontsize=8)
    else:
        axes[1].set_ylabel("contact duration [ms]")
        axes[1].set_xticks(ticks, labels, fontsize=8)
        axes[1].ticklabel_format(axis="y", useOffset=False)
    ax_p.set_title(title, fontsize=9)
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.5)
    return fig


# ----------------------------------------------------------------------------- html
COMPARISON_COLUMNS = ("channel", "table_row", "table_experiment_hz", "table_simulation_hz",
                      "peak_hz_mean", "peak_hz_std", "error_pct", "error_sim_pct",
                      "shape_agrees", "damping_ratio_mean", "model_mode", "model_mode_hz",
                      "model_mode_label")
SUMMARY_COLUMNS = ("channel", "peak_hz_mean", "peak_hz_std", "damping_ratio_mean",
                   "damping_ratio_std", "mpc", "mpd_deg", "complexity", "n_runs", "doubtful",
                   "table_row",
                   "table_experiment_hz", "error_pct", "shape_agrees", "model_mode_hz",
                   "model_error_hz", "model_mode_label", "doubt")
#: headers of the columns the display rules do not name (units where there are any)
HEADERS = {"channel": "channel", "table_row": "row", "n_runs": "runs", "mpc": "MPC [-]",
           "shape_agrees": "shape ok", "model_mode": "model mode",
           "model_mode_label": "model mode (body, motion, KE share)",
           "doubtful": "doubtful", "doubt": "doubt (why)"}
#: the marker of a doubtful mode in a table (the reason in its tooltip and in the row)
DOUBT_MARK = "\u26a0 doubtful"


SYNTHESIS_HEADERS = {"channel": "response", "reference": "reference",
                     "synthesis_correlation": "correlation [-]",
                     "synthesis_error_pct": "error [%]"}


def _synthesis_section(r) -> str:
    """The FRF synthesis per FRF (correlation 0..1, error %), or why there is none."""
    syn = r.synthesis
    if syn is None:
        why = ("peak picking (processing.method: peaks) fits each peak alone, not a modal "
               "model of the FRF" if _method(r) == "peaks"
               else "the file holds no synthesis of its identification")
        return f"<p>No FRF synthesis: {html.escape(why)}.</p>"
    band = syn.band_hz
    ref = str(r.section_attrs["excitation_dof_id"])
    rows = [{"channel": c["dof_id"], "reference": ref, "synthesis_correlation": f"{corr:.5f}",
             "synthesis_error_pct": f"{err:.3g}"}
            for c, corr, err in zip(_responses(r), syn.correlation[:, 0], syn.error_pct[:, 0])]
    lead = (f"{html.escape(syn.label)}, {syn.n_background} "
            f"background poles, over {band[0]:g}-{band[1]:g} Hz against the pooled H1: "
            f"correlation = |&Sigma; H1 conj(Hs)|&sup2; / (&Sigma; |H1|&sup2; &Sigma; "
            f"|Hs|&sup2;), error = &Sigma; |H1 - Hs|&sup2; / &Sigma; |H1|&sup2; (the share of "
            f"the measured energy the synthesis does not explain).")
    return (f"<p>{lead}</p>\n"
            + _html_table(rows, ("channel", "reference", "synthesis_correlation",
                                 "synthesis_error_pct"), SYNTHESIS_HEADERS))


#: the style every review page shares (the run, index and survey pages)
PAGE_STYLE = _PAGE_STYLE


def _html_table(rows, columns, headers=None, css_class: str = "") -> str:
    """A table with readable headers (units in brackets; ``headers`` override the column
    names, the run report's `HEADERS` by default) and numbers rounded to what the
    run-to-run scatter supports (`formatting.display_rows`), in a box that scrolls sideways
    by itself, so the page never does. A doubtful mode's row (``doubtful`` yes) is marked:
    class ``doubtful``, its ``doubtful`` cell `DOUBT_MARK` with the reason as its tooltip."""
    if not rows:
        return "<p><em>no rows</em></p>"
    cols = [c for c in columns if c in rows[0]]
    head = "".join(f"<th>{html.escape(h)}</th>"
                   for h in display_headers(cols, HEADERS if headers is None else headers))
    lines = []
    for r, cells in zip(rows, display_rows(rows, cols)):
        doubtful = bool(r.get("doubtful"))
        why = html.escape(str(r.get("doubt") or ""), quote=True)
        tds = []
        for c, v in zip(cols, cells):
            if c == "doubtful" and doubtful:
                tds.append(f'<td class="doubt-mark" title="{why}">{html.escape(DOUBT_MARK)}'
                           f"</td>")
            else:
                tds.append(f"<td>{html.escape(v)}</td>")
        cls = f' class="doubtful" title="{why}"' if doubtful else ""
        lines.append(f"<tr{cls}>" + "".join(tds) + "</tr>")
    body = "\n".join(lines)
    cls = f"table {css_class}".strip()
    return f'<div class="{cls}">\n<table>\n<tr>{head}</tr>\n{body}\n</table>\n</div>'


def doubt_note(rows, frequency_key: str, channel_key: str | None = None) -> str:
    """A paragraph naming the doubtful modes of ``rows`` (``doubtful`` yes) with their
    reasons: they are in the tables below with no row of the paper's table (a doubt shown,
    not hidden). Empty without one."""
    bad = [r for r in rows if r.get("doubtful")]
    if not bad:
        return ""
    items = "".join(
        f"<li>{r[frequency_key]:.2f} Hz"
        + (f" ({html.escape(str(r[channel_key]))})" if channel_key and r.get(channel_key)
           else "")
        + (f", model mode {int(r['model_mode'])}" if r.get("model_mode") is not None else "")
        + f": {html.escape(str(r.get('doubt') or ''))}</li>" for r in bad)
    return (f'<div class="doubt-note"><p>{html.escape(DOUBT_MARK)}: {len(bad)} mode'
            f'{"s" if len(bad) > 1 else ""} doubtful as one mode, given no row of the '
            f"paper's table (they keep their model partner):</p><ul>{items}</ul></div>")


def _settings(res) -> list[tuple[str, str]]:
    s, r = res.section_attrs, res.attrs
    tau = float(s["exponential_tau_s"])
    driving = survey_pairs([str(s["excitation_dof_id"])],
                           [c["dof_id"] for c in _responses(res)]).driving
    return [
        ("test", f"{res.test}: {s['description']}"),
        ("driving point", "yes" if driving else "no"),
        ("excitation", f"{s['excitation_dof_id']}: {s['hammer_model']}, {s['hammer_tip']} tip, "
                       f"{1e3 * float(s['hammer_sensitivity_v_per_n']):.4g} mV/N"),
        ("responses", f"{', '.join(_str_list(s['response_dof_ids']))}: {s['sensor_model']}, "
                      f"{1e3 * float(s['response_sensitivity_v_per_ms2']):.4g} mV/(m/s^2)"),
        ("acquisition", f"{float(s['sample_rate_hz']):g} Hz, {int(s['n_samples'])} samples, "
                        f"bandwidth {float(s['bandwidth_hz']):g} Hz, "
                        f"df {float(s['resolution_hz']):g} Hz"),
        ("ranges", f"force {float(s['force_range_v']):g} V, response "
                   f"{float(s['response_range_v']):g} V ({s['range_mode']})"),
        ("windows", f"force {1e3 * float(s['force_window_s']):g} ms, "
                    + ("no exponential window" if not np.isfinite(tau)
                       else f"exponential tau {tau:g} s")),
        ("runs", ", ".join(f"{_run_name(r_)}: {int(r_.accepted.sum())}/{r_.accepted.size} "
                           f"hits accepted" for r_ in res.runs)),
        ("file", f"{res.path.name}: {r['format']}, hammerlab {r['hammerlab_version']}, "
                 f"seed {r['seed']}, written {r['created_utc']}"
                 + {"full": "", "frf": "; store frf: no time records, so no force figure",
                    "summary": "; store summary: tables only, no FRF figures"
                    }.get(res.store, f"; store {res.store}")),
    ]


#: why a one-FRF test's summary has no MPC, MPD or complexity column
ONE_FRF_MPC_NOTE = ("MPC, MPD and complexity are not shown: with one FRF the mode shape is "
                    "a single number, so its phase collinearity is 1 and its phase "
                    "deviation and complexity 0 whatever the mode (and the diagram's "
                    "vector check does not apply).")
#: what the shape indicators of the mode table mean
COMPLEXITY_NOTE = ("Shape indicators: MPC, the modal phase collinearity (1: every DOF in "
                   "phase or in antiphase, a real shape; the mean over the runs); MPD, the "
                   "mean phase deviation of the DOFs from the measured shape's best "
                   "straight line in the complex plane, in deg (0: real); complexity, the "
                   "share of the shape's energy in quadrature with that line, in % (0: "
                   "real, 50: as complex as a shape can be).")
#: the shape indicators of the summary computed from the stored shapes
SHAPE_INDICATORS = ("mpd_deg", "complexity")


def with_shape_indicators(r) -> list[dict]:
    """The summary rows of a `StoredResult`, each with the mean phase deviation (deg) and
    complexity (`modal_metrics`) of its mode's stored shape (the identification's modes
    paired over the runs, ``identification/modes/shapes``, matched by frequency); None
    where the file holds no shapes (peak picking)."""
    from ..modal_metrics import complexity, mpd_deg
    modes = getattr(r.identification, "modes", None) if r.identification else None
    shapes = None if not modes else modes.get("shapes")
    out = []
    for row in r.summary:
        row = dict(row)
        row["mpd_deg"] = row["complexity"] = None
        if shapes is not None and np.size(shapes):
            f = np.asarray(modes["frequency_hz"], float)
            k = int(np.argmin(np.abs(f - float(row["peak_hz_mean"]))))
            psi = np.asarray(shapes)[:, k]
            row["mpd_deg"], row["complexity"] = mpd_deg(psi), complexity(psi)
        out.append(row)
    return out


#: the summary's columns folded under its table (the long text: why a mode is doubtful,
#: which the note above the figures gives too)
SUMMARY_MORE_COLUMNS = ("channel", "peak_hz_mean", "doubt")


def stored_driving_points(r) -> list:
    """The driving-point checks (`frf.checks.one_reference_driving_points`) of every response
    channel of a `StoredResult` on the excitation's point and axis, over the analysis
    band: at the pooled diagram's modes with their residues (pLSCF), or at the summary's
    peaks of that channel (peak picking, no residues)."""
    if not r.average:
        return []
    sec = r.section_attrs
    chans = [c["dof_id"] for c in _responses(r)]
    band = (float(sec.get("min_frequency_hz", 0.0)), float(sec.get("max_frequency_hz", np.inf)))
    diagram = getattr(r.identification, "diagram", None) if r.identification else None
    if diagram is not None and getattr(diagram, "residues", None) is not None:
        modes = {"mode_hz": diagram.frequency_hz,
                 "residues": np.asarray(diagram.residues)[:, 0]}
    else:
        modes = {"peaks_hz": [[m["peak_hz_mean"] for m in r.summary if m["channel"] == c]
                              for c in chans]}
    avg = r.average
    return list(one_reference_driving_points(sec["excitation_dof_id"], chans,
                                             avg["frequency_hz"], avg["H1"], avg["coherence"],
                                             band, **modes))


def _driving_section(r) -> str:
    """Whether the test is a driving point, and if so its checks."""
    dps = stored_driving_points(r)
    if not dps:
        return ""
    return ("<h2>Driving point</h2>\n<p>driving point: yes (the response "
            + ", ".join(html.escape(d.dof) for d in dps) + " is on the excitation's point "
            "and axis). Checks: Im H at every resonance and every residue of one sign, an "
            "anti-resonance between resonances that peak, phase within 0..180 deg.</p>\n"
            + "\n".join(driving_html(d) for d in dps))


def _summary_section(r) -> str:
    """The summary table, one line a mode (the reasons for doubt folded under it), with
    the MPC, MPD and complexity of each mode's shape; with one FRF (one response) without
    them, which are trivially 1, 0 and 0 there, and a sentence saying so."""
    cols = tuple(c for c in SUMMARY_COLUMNS if c != "doubt")
    lead = ""
    if len(_responses(r)) == 1:
        cols = tuple(c for c in cols if c not in ("mpc",) + SHAPE_INDICATORS)
        lead = f"<p>{html.escape(ONE_FRF_MPC_NOTE)}</p>\n"
    elif _method(r) != "peaks":
        lead = f"<p>{html.escape(COMPLEXITY_NOTE)}</p>\n"
    table = _html_table(with_shape_indicators(r), cols, css_class="compact")
    if any(row.get("doubt") for row in r.summary):
        table += ('\n<details class="more-columns"><summary>why doubtful, per mode</summary>\n'
                  + _html_table(r.summary, SUMMARY_MORE_COLUMNS) + "\n</details>")
    return lead + table


def _page(r, images) -> str:
    settings = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                         for k, v in _settings(r))
    figs = "\n".join(f'<figure><img src="{html.escape(p.name)}" alt="{html.escape(cap)}">'
                     f"<figcaption>{html.escape(cap)}</figcaption></figure>"
                     for p, cap in images)
    cfg = r.config
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{html.escape(r.test)}: hammerlab review</title>
<style>
{PAGE_STYLE}
pre {{ background: #f6f6f6; padding: 0.5em; font-size: 0.8em; overflow-x: auto; }}
</style></head><body>
<h1>{html.escape(r.test)}: impact-test review</h1>
<p>Redrawn from <code>{html.escape(r.path.name)}</code> alone.</p>
<table>{settings}</table>
<h2>Comparison with the paper's modal table</h2>
{_html_table(r.comparison, COMPARISON_COLUMNS)}
{doubt_note(r.summary, 'peak_hz_mean', 'channel')}
<div class="figures">
{figs}
</div>
{_driving_section(r)}
<h2>FRF synthesis of the identified modes</h2>
{_synthesis_section(r)}
<h2>All modes seen across the runs (summary)</h2>
{_summary_section(r)}
<h2>Resolved test configuration</h2>
<pre>{html.escape(yaml.safe_dump(cfg, sort_keys=False))}</pre>
</body></html>
"""


def write_report(h5_path, out_dir, unwrapped_phase: bool = False) -> list[Path]:
    """Draw the review figures and ``index.html`` for a hammerlab-impact file.

    Parameters
    ----------
    h5_path:
        A file written by `hammerlab.export.hdf5.write_result` (checked by the caller).
    out_dir:
        Folder for the PNGs and the page (created if needed).

    Returns
    -------
    list of Path
        The PNGs, then ``index.html``.
    """
    r = read_result(h5_path, verify_content=False)   # the content: the caller's check
    final = Path(out_dir)
    with staged(final) as out:                   # a failure leaves no half report
        images = []
        for k, ch in enumerate(_responses(r) if r.average else ()):   # none in a summary file
            p = out / f"frf_ch{k + 1:02d}.png"
            _frf_figure(r, k, unwrapped_phase).savefig(p)
            images.append((p, f"H1, phase and coherence {ch['dof_id']} / "
                              f"{r.section_attrs['excitation_dof_id']}, runs and average"
                              + (", and its synthesis from the identified modes"
                                 if r.synthesis is not None else "")))
        if all(run.force_n is not None for run in r.runs):    # time records: a full file
            p = out / "force_hits.png"
            _force_figure(r).savefig(p)
            images.append((p, "force pulses and spectra of every hit"))
            first = _first_accepted(r)
            if first is not None:
                p = out / "hit_records.png"
                _records_figure(r, *first).savefig(p)
                images.append((p, f"one accepted hit ({_run_name(first[0])}, hit "
                                  f"{first[1] + 1}): force and response records with the "
                                  f"force and response windows"))
        if r.average and "H2" in r.average:
            p = out / "h1_h2.png"
            _h1_h2_figure(r).savefig(p)
            images.append((p, "H1 and H2 of the run average, with the coherence"))
        p = out / "hits.png"
        _hits_figure(r).savefig(p)
        images.append((p, "hit acceptance"))
        if r.identification is not None and hasattr(r.identification, "diagram"):
            p = out / "stabilization.png"   # (images[1]: after the first FRF, if any)
            plot_stabilization(r.identification.diagram, p,
                               title=f"{r.test}: stabilization diagram of the pooled FRF")
            images.insert(1, (p, "stabilization diagram (pLSCF over model orders) of the "
                                 "pooled FRF, with the selected modes"))
        page = out / "index.html"
        page.write_text(_page(r, images), encoding="utf-8")
        written = [p for p, _ in images] + [page]
    return [final / p.name for p in written]
