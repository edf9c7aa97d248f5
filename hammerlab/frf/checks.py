"""The checks a modal engineer makes on measured FRFs before trusting them: reciprocity
of a reciprocal pair and the signature of a driving point.

Reciprocity (Maxwell-Betti; Ewins, *Modal Testing*, 2nd ed., sec. 2.3): for a linear
structure ``H_ij = H_ji``. `reciprocity` gives the level difference
``20 log10(|H_ij| / |H_ji|)`` in dB at every line of the band and at each mode, with the
coherence of both FRFs, and flags a disagreement (``|difference| > tolerance_db`` where
both coherences are above ``min_coherence``) apart from lines where the coherence is too
low to judge.

Driving point (response DOF = excitation DOF; Ewins sec. 2.8, Avitabile, *Modal Testing:
A Practitioner's Guide*, ch. 5): every modal constant is ``phi_i^2 / m_r > 0``, so

* the residues of the receptance, ``A_r = phi_i^2 / (2 j m_r omega_d)``, all have
  ``Im A_r < 0`` (one sign);
* the imaginary part of the accelerance at each resonance, ``-omega^2 A_r / sigma_r``,
  is positive for every mode (one sign);
* between any two resonances there is an anti-resonance: the accelerance's phase, 0 deg
  just above a resonance, returns past 90 deg (``Re H < 0``) before the next one, or |H|
  has a minimum well below both peaks (judged between the resonances that peak in the
  FRF);
* the phase of the accelerance stays within 0..180 deg (``Im H >= 0``) for light damping.

Plain arrays in, frozen results out: the reports read them, they compute nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SurveyChecks", "survey_checks", "SurveyPairs", "survey_pairs",
           "one_reference_driving_points", "ReciprocityAtMode", "Reciprocity", "reciprocity",
           "ResonanceCheck", "DrivingPoint", "driving_point", "TOLERANCE_DB", "MIN_COHERENCE",
           "ANTIRESONANCE_DEPTH_DB", "PEAK_PROMINENCE_DB"]

#: a reciprocal pair agrees within this level difference, dB
TOLERANCE_DB = 1.0
#: below this coherence (either FRF) a difference is not judged
MIN_COHERENCE = 0.9
#: a resonance peaks in an FRF when |H| there stands this far above its minima towards the
#: neighbouring modes, dB
PEAK_PROMINENCE_DB = 3.0
#: an anti-resonance lies at least this far below the lower of its two peaks, dB
ANTIRESONANCE_DEPTH_DB = 6.0


def _db_ratio(a, b) -> np.ndarray:
    a, b = np.abs(np.asarray(a)), np.abs(np.asarray(b))
    with np.errstate(divide="ignore", invalid="ignore"):
        return 20.0 * np.log10(a / b)


def _line(frequency_hz: np.ndarray, f: float) -> int:
    return int(np.argmin(np.abs(frequency_hz - f)))


@dataclass(frozen=True)
class ReciprocityAtMode:
    """The pair at one mode's line: difference [dB], both coherences [-], the verdict
    (``ok``, ``differs`` or ``low coherence``)."""

    mode: int
    frequency_hz: float
    difference_db: float
    coherence_ij: float
    coherence_ji: float
    verdict: str


@dataclass(frozen=True)
class Reciprocity:
    """A reciprocal pair over the band (module doc). Arrays are over ``frequency_hz`` (the
    band's lines): ``difference_db`` = 20 log10(|H_ij|/|H_ji|), ``differs`` (judged and
    outside the tolerance), ``low_coherence`` (either coherence below the threshold)."""

    dof_i: str
    dof_j: str
    frequency_hz: np.ndarray
    difference_db: np.ndarray
    coherence_ij: np.ndarray
    coherence_ji: np.ndarray
    differs: np.ndarray
    low_coherence: np.ndarray
    at_modes: tuple
    tolerance_db: float
    min_coherence: float

    @property
    def max_abs_judged_db(self) -> float:
        """The largest |difference| over the lines where both coherences are high, dB."""
        ok = ~self.low_coherence & np.isfinite(self.difference_db)
        return float(np.max(np.abs(self.difference_db[ok]))) if ok.any() else float("nan")

    @property
    def fraction_within(self) -> float:
        """The share of judged lines within the tolerance [-]."""
        judged = ~self.low_coherence
        return float(np.mean(~self.differs[judged])) if judged.any() else float("nan")

    def spans(self, mask) -> list[tuple[float, float]]:
        """The frequency spans (Hz, first and last line) where ``mask`` holds."""
        m = np.asarray(mask, bool)
        out, start = [], None
        for k, v in enumerate(m):
            if v and start is None:
                start = k
            if not v and start is not None:
                out.append((float(self.frequency_hz[start]), float(self.frequency_hz[k - 1])))
                start = None
        if start is not None:
            out.append((float(self.frequency_hz[start]), float(self.frequency_hz[-1])))
        return out


def reciprocity(frequency_hz, h_ij, h_ji, coherence_ij, coherence_ji, mode_hz=(),
                band_hz=(0.0, np.inf), dof_i: str = "i", dof_j: str = "j",
                tolerance_db: float = TOLERANCE_DB,
                min_coherence: float = MIN_COHERENCE) -> Reciprocity:
    """Compare ``h_ij`` (response i / force j) with ``h_ji`` over ``band_hz`` and at the
    line nearest each of ``mode_hz`` (module doc). Any consistent FRF unit."""
    f = np.asarray(frequency_hz, float)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    fb = f[sel]
    d = _db_ratio(np.asarray(h_ij)[sel], np.asarray(h_ji)[sel])
    ci, cj = np.asarray(coherence_ij, float)[sel], np.asarray(coherence_ji, float)[sel]
    low = (ci < min_coherence) | (cj < min_coherence)
    differs = ~low & (np.abs(d) > tolerance_db)
    rows = []
    for k, fm in enumerate(mode_hz):
        if not band_hz[0] <= fm <= band_hz[1] or fb.size == 0:
            continue
        n = _line(fb, fm)
        verdict = ("low coherence" if low[n] else "differs" if differs[n] else "ok")
        rows.append(ReciprocityAtMode(k + 1, float(fm), float(d[n]), float(ci[n]),
                                      float(cj[n]), verdict))
    return Reciprocity(dof_i, dof_j, fb, d, ci, cj, differs, low, tuple(rows),
                       float(tolerance_db), float(min_coherence))


@dataclass(frozen=True)
class ResonanceCheck:
    """One resonance of a driving point: the line's frequency [Hz], Im of the accelerance
    there [(m/s^2)/N] and its sign, the residue's imaginary part (m/(N s), None without
    residues), whether |H| peaks there (the largest |H| between the neighbouring modes'
    lines, PEAK_PROMINENCE_DB above the minima on both sides: a mode this DOF hardly sees
    does not), and the anti-resonance (frequency [Hz], depth below the lower
    of the two peaks [dB], whether the phase returns past 90 deg or it is
    ANTIRESONANCE_DEPTH_DB deep) before the next
    resonance that peaks (None for one that does not peak, and for the last one)."""

    mode: int
    frequency_hz: float
    imag_accelerance: float
    imag_residue: float | None
    peaks: bool
    antiresonance_hz: float | None
    antiresonance_depth_db: float | None
    antiresonance_ok: bool | None


@dataclass(frozen=True)
class DrivingPoint:
    """The driving-point checks (module doc): per resonance a `ResonanceCheck`; the
    verdicts ``imag_one_sign`` (Im H at every resonance positive), ``residues_one_sign``
    (None without residues), ``antiresonances_ok`` (one between every pair) and
    ``phase_fraction`` (share of coherent band lines with phase in 0..180 deg)."""

    dof: str
    resonances: tuple
    imag_one_sign: bool
    residues_one_sign: bool | None
    antiresonances_ok: bool
    phase_fraction: float

    @property
    def ok(self) -> bool:
        return bool(self.imag_one_sign and self.residues_one_sign is not False
                    and self.antiresonances_ok)

    def text(self) -> str:
        """One line: each verdict in words."""
        n = len(self.resonances)
        parts = [f"Im H > 0 at {sum(r.imag_accelerance > 0 for r in self.resonances)}/{n} "
                 f"resonances" + (" (one sign)" if self.imag_one_sign else " (MIXED signs)")]
        if self.residues_one_sign is not None:
            parts.append("residues one sign" if self.residues_one_sign
                         else "residues of MIXED sign")
        pairs = [r for r in self.resonances if r.antiresonance_ok is not None]
        parts.append(f"anti-resonance between {sum(bool(r.antiresonance_ok) for r in pairs)}"
                     f"/{len(pairs)} pairs of resonances")
        parts.append(f"phase within 0..180 deg at {100 * self.phase_fraction:.0f} % of the "
                     f"coherent lines")
        return "; ".join(parts)


def driving_point(frequency_hz, accelerance, mode_hz, coherence=None, residues=None,
                  band_hz=(0.0, np.inf), dof: str = "",
                  depth_db: float = ANTIRESONANCE_DEPTH_DB,
                  min_coherence: float = MIN_COHERENCE) -> DrivingPoint:
    """Check a driving-point accelerance (module doc) at the resonances ``mode_hz`` (Hz,
    those in ``band_hz``). ``residues``: the receptance residues of the same modes
    (m/(N s), complex), optional. The resonance line is the |H| maximum within
    +-0.5 % of the mode's frequency."""
    f = np.asarray(frequency_hz, float)
    h = np.asarray(accelerance, complex)
    coh = np.ones_like(f) if coherence is None else np.asarray(coherence, float)
    order = [k for k in np.argsort(mode_hz) if band_hz[0] <= mode_hz[k] <= band_hz[1]]
    lines = []
    for k in order:
        near = np.flatnonzero(np.abs(f - mode_hz[k]) <= max(0.005 * mode_hz[k], 0.0))
        near = near if near.size else np.array([_line(f, mode_hz[k])])
        lines.append(int(near[np.argmax(np.abs(h[near]))]))
    a = np.abs(h)
    peak = []
    for n, ln in enumerate(lines):              # stands PEAK_PROMINENCE_DB above both sides
        lo = lines[n - 1] if n else max(0, ln - max(3, int(0.05 * ln)))
        hi = lines[n + 1] if n + 1 < len(lines) else min(f.size - 1, ln + max(3, int(0.05 * ln)))
        left, right = a[lo:ln], a[ln + 1:hi + 1]
        peak.append(bool(left.size and right.size
                         and _db_ratio(a[ln], left.min()) >= PEAK_PROMINENCE_DB
                         and _db_ratio(a[ln], right.min()) >= PEAK_PROMINENCE_DB))
    seen = [n for n in range(len(lines)) if peak[n]]   # resonances that peak in this FRF
    nxt = {seen[i]: seen[i + 1] for i in range(len(seen) - 1)}
    res = []
    for n, (k, ln) in enumerate(zip(order, lines)):
        anti_hz = depth = ok = None
        if n in nxt:
            ln2 = lines[nxt[n]]
            seg = np.arange(ln + 1, ln2)
            if seg.size:
                m = int(seg[np.argmin(np.abs(h[seg]))])
                anti_hz = float(f[m])
                depth = float(_db_ratio(min(abs(h[ln]), abs(h[ln2])), h[m]))
            # the phase returns past 90 deg (Re H < 0) between the two, or a deep minimum
            ok = bool(seg.size and (np.any(h[seg].real < 0) or depth >= depth_db))
        ir = None if residues is None else float(np.imag(residues[k]))
        res.append(ResonanceCheck(int(k) + 1, float(f[ln]), float(h[ln].imag), ir, peak[n],
                                  anti_hz, depth, ok))
    imag_ok = all(r.imag_accelerance > 0 for r in res)
    resid = None if residues is None else (all(r.imag_residue < 0 for r in res)
                                           or all(r.imag_residue > 0 for r in res))
    anti_ok = all(r.antiresonance_ok for r in res if r.antiresonance_ok is not None)
    band = (f >= band_hz[0]) & (f <= band_hz[1]) & (coh >= min_coherence) & (f > 0)
    phase = float(np.mean(h[band].imag >= 0)) if band.any() else float("nan")
    return DrivingPoint(dof, tuple(res), bool(imag_ok), resid, bool(anti_ok), phase)


def _axis(dof_id: str) -> tuple[str, str, int]:
    """``point:+X`` -> (point, axis, sign)."""
    point, d = str(dof_id).rsplit(":", 1)
    return point, d[-1].upper(), -1 if d.startswith("-") else 1


@dataclass(frozen=True)
class SurveyPairs:
    """Where in an (outputs x references) FRF matrix of a roving-hammer survey the
    driving points and reciprocal pairs are. ``driving``: (output, reference, sign) with
    the output DOF on the reference's point and axis; ``reciprocal``: (output a,
    reference a, output b, reference b, sign) with H[a] = response at reference a / force
    at output a and output a on reference b's point and axis (and b the other way round).
    ``sign`` (+-1) makes the FRF one of the DOFs as the reference is oriented: a hammer
    DOF along -Z against a +Z accelerometer measures -H."""

    driving: tuple
    reciprocal: tuple


def survey_pairs(output_ids, reference_ids) -> SurveyPairs:
    """Find the driving points and reciprocal pairs (`SurveyPairs`) by point and axis of
    the DOF ids (``point:+X``)."""
    outs = [_axis(o) for o in output_ids]
    refs = [_axis(r) for r in reference_ids]
    on = {}                                     # reference index -> (output index, sign)
    for r, (rp, ra, rs) in enumerate(refs):
        for o, (op, oa, os_) in enumerate(outs):
            if (op, oa) == (rp, ra):
                on[r] = (o, rs * os_)
    driving = tuple((o, r, s) for r, (o, s) in sorted(on.items()))
    recip = []
    for a in range(len(refs)):
        for b in range(a + 1, len(refs)):
            if a in on and b in on:
                # response at a, force at b's DOF: output on[b], reference a; and back
                (ob, sb), (oa, sa) = on[b], on[a]
                recip.append((ob, a, oa, b, sb * sa))
    return SurveyPairs(driving, tuple(recip))


@dataclass(frozen=True)
class SurveyChecks:
    """A survey's checks: per reciprocal pair a `Reciprocity` (with the two FRFs'
    magnitudes over its lines, (m/s^2)/N, for the figure), per driving point a
    `DrivingPoint`."""

    reciprocity: tuple
    magnitudes: tuple            # per pair: (|H_ij|, |H_ji|) over its lines
    driving: tuple


def survey_checks(frequency_hz, H1, coherence, output_ids, reference_ids, mode_hz,
                  residues=None, band_hz=(0.0, np.inf)) -> SurveyChecks:
    """Every driving point and reciprocal pair of an (outputs x references x lines) FRF
    matrix (`survey_pairs`), checked over ``band_hz`` at the modes ``mode_hz``;
    ``residues`` (outputs x references x modes), optional."""
    f = np.asarray(frequency_hz, float)
    H1, coherence = np.asarray(H1), np.asarray(coherence)
    sp = survey_pairs(output_ids, reference_ids)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    recs, mags = [], []
    for oa, a, ob, b, sign in sp.reciprocal:
        recs.append(reciprocity(f, H1[oa, a], sign * H1[ob, b], coherence[oa, a],
                                coherence[ob, b], mode_hz, band_hz,
                                dof_i=str(reference_ids[a]), dof_j=str(reference_ids[b])))
        mags.append((np.abs(H1[oa, a][sel]), np.abs(H1[ob, b][sel])))
    drv = tuple(driving_point(f, sign * H1[o, r], mode_hz, coherence[o, r],
                              None if residues is None else sign * np.asarray(residues)[o, r],
                              band_hz, dof=str(reference_ids[r]))
                for o, r, sign in sp.driving)
    return SurveyChecks(tuple(recs), tuple(mags), drv)


def one_reference_driving_points(excitation_id, response_ids, frequency_hz, H1, coherence,
                                 band_hz=(0.0, np.inf), *, mode_hz=None, residues=None,
                                 peaks_hz=None) -> tuple:
    """The `DrivingPoint` of every response of a one-reference test that is on the
    excitation's point and axis (``point:+Z`` against a hammer along ``-Z``: its FRF
    taken as the response is oriented), checked over ``band_hz``. ``H1`` and
    ``coherence`` are (responses x lines). The resonances are either ``mode_hz`` (Hz),
    the same for every response, with their ``residues`` (responses x modes) or None (a
    wide-band identification), or ``peaks_hz``: one array per response (peak picking)."""
    if (mode_hz is None) == (peaks_hz is None):
        raise ValueError("give either mode_hz (with residues) or peaks_hz")
    f = np.asarray(frequency_hz, float)
    out = []
    ids = [str(r) for r in response_ids]
    for _, k, sign in survey_pairs([str(excitation_id)], ids).driving:
        modes = mode_hz if peaks_hz is None else peaks_hz[k]
        res = None if residues is None else sign * np.asarray(residues)[k]
        out.append(driving_point(f, sign * np.asarray(H1)[k], np.asarray(modes, float),
                                 np.asarray(coherence)[k], res, band_hz, dof=ids[k]))
    return tuple(out)
