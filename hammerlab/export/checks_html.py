"""The HTML of the driving-point and reciprocity checks (`frf.checks`), shared by the test
and the survey pages: the results are computed there; this only writes them out."""

from __future__ import annotations

import html

import numpy as np

__all__ = ["RECIPROCITY_HEADERS", "DRIVING_HEADERS", "reciprocity_html", "driving_html"]

RECIPROCITY_HEADERS = {"mode": "mode", "frequency_hz": "frequency [Hz]",
                       "difference_db": "|H_ij| / |H_ji| [dB]",
                       "coherence_ij": "coherence H_ij [-]", "coherence_ji": "coherence H_ji [-]",
                       "verdict": "verdict"}
DRIVING_HEADERS = {"mode": "mode", "frequency_hz": "resonance line [Hz]",
                   "imag_accelerance": "Im H [(m/s^2)/N]",
                   "imag_residue": "Im residue [m/(N s)]", "peaks": "peaks here",
                   "antiresonance_hz": "next anti-resonance [Hz]",
                   "antiresonance_depth_db": "its depth [dB]",
                   "antiresonance_ok": "anti-resonance found"}


def _table(rows, headers) -> str:
    if not rows:
        return "<p><em>no rows</em></p>"
    head = "".join(f"<th>{html.escape(headers[c])}</th>" for c in headers)
    body = "\n".join("<tr>" + "".join(f"<td>{html.escape(r[c])}</td>" for c in headers)
                     + "</tr>" for r in rows)
    return (f'<div class="table compact">\n<table>\n<tr>{head}</tr>\n{body}\n</table>\n'
            f"</div>")


def _spans(spans, limit: int = 8) -> str:
    if not spans:
        return "none"
    txt = ", ".join(f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}" for lo, hi in spans[:limit])
    return txt + (f" and {len(spans) - limit} more" if len(spans) > limit else "") + " Hz"


def reciprocity_html(rec) -> str:
    """One reciprocal pair: a sentence over the band, the table at the modes."""
    judged = ~rec.low_coherence
    k = (int(np.nanargmax(np.where(judged, np.abs(rec.difference_db), -1.0)))
         if judged.any() else None)
    worst = ("" if k is None else
             f" The largest judged difference is {rec.difference_db[k]:+.1f} dB at "
             f"{rec.frequency_hz[k]:g} Hz.")
    lead = (f"<p>H({html.escape(rec.dof_i)} / {html.escape(rec.dof_j)}) against "
            f"H({html.escape(rec.dof_j)} / {html.escape(rec.dof_i)}) over "
            f"{rec.frequency_hz[0]:g}-{rec.frequency_hz[-1]:g} Hz: "
            f"{100 * rec.fraction_within:.0f} % of the lines with both coherences "
            f"&ge; {rec.min_coherence:g} agree within {rec.tolerance_db:g} dB.{worst} "
            f"Outside the tolerance: {html.escape(_spans(rec.spans(rec.differs)))}. "
            f"Coherence below {rec.min_coherence:g} (not judged): "
            f"{html.escape(_spans(rec.spans(rec.low_coherence)))}.</p>")
    rows = [{"mode": str(m.mode), "frequency_hz": f"{m.frequency_hz:.1f}",
             "difference_db": f"{m.difference_db:+.2f}", "coherence_ij": f"{m.coherence_ij:.3f}",
             "coherence_ji": f"{m.coherence_ji:.3f}", "verdict": m.verdict}
            for m in rec.at_modes]
    return lead + "\n" + _table(rows, RECIPROCITY_HEADERS)


def _opt(v, fmt: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    return format(v, fmt)


def driving_html(dp) -> str:
    """One driving point: the verdicts in a sentence, the table per resonance."""
    rows = [{"mode": str(r.mode), "frequency_hz": f"{r.frequency_hz:g}",
             "imag_accelerance": f"{r.imag_accelerance:+.3g}",
             "imag_residue": _opt(r.imag_residue, "+.3g"), "peaks": "yes" if r.peaks else "no",
             "antiresonance_hz": _opt(r.antiresonance_hz, "g"),
             "antiresonance_depth_db": _opt(r.antiresonance_depth_db, ".1f"),
             "antiresonance_ok": _opt(r.antiresonance_ok, "")} for r in dp.resonances]
    headers = dict(DRIVING_HEADERS)
    if all(r.imag_residue is None for r in dp.resonances):
        del headers["imag_residue"]
    return (f"<p>Driving point {html.escape(dp.dof)}: "
            f"<strong>{'passes' if dp.ok else 'FAILS'}</strong>: {html.escape(dp.text())}.</p>\n"
            + _table(rows, headers))
