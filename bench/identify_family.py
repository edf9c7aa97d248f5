"""The identification benchmark family: random identification cases that nobody tunes by hand,
each identified by hammerlab (`identify_test`, the path `hammerlab run` takes) and by
sdypy-EMA's LSCF side by side, scored against the model's true modes.

    python bench/bench_identify.py --family [--cases 72] [--seed 2024]

Classes (drawn in turn, every case from its own seed):

* ``bodies``: 1-3 rigid boxes stacked on sliding springs (hammerlab's own structure
  model: `structure.model.Stage`, `assemble`, `modes`), 7-10 springs per body (at least three along z, two along x and y) with random
  normals, positions, stiffness 10^6-10^8 N/m and damping ratios 0.003-0.05 (modal strain
  energy: classically damped);
* ``pair`` / ``triplet``: two or three modes 0.2-2 half-power bands apart, residues of
  either sign at the first response, their ratio 1:1 to 1:100 (log-uniform), zeta
  0.003-0.05, plus two well separated modes in the band and one above it (the residual);
* ``complex`` (outside the identifier's model class): a ``bodies`` case with a viscous
  damper across one spring (stiffness-proportional on that element only), so the damping
  is not proportional and the modes are complex; truth from the state-space eigenvalues;
* ``dynamic`` (outside): the paper's stage with frequency-dependent film stiffness
  (`configs/stage.dynamic.yaml`), FRFs by a direct solve at every line; truth from
  `structure.modal.dynamic_modes`, with the damping ratio of the pole the FRF shows
  (`_apparent_damping`: a stiffening film widens the resonance beyond the modal strain
  energy's zeta);
* ``sensor`` (outside): a light ``bodies`` case measured by CA-YD-117 accelerometers
  (50 g each) with their mass on the structure and their own transfer function (mounted
  resonance and charge-amplifier high-pass) in the measured FRF; truth: the modes with
  the sensors' masses on.

Each case: 1-6 responses, one hammer point; a test of 4 runs of 20 hits: per hit, the
exact FRF times a half-sine force spectrum (0.25 ms, hit strength +-20 %), white complex
noise on force and response (1x to 10x, log-uniform; 1x: response noise 45 dB below the
response's rms over the band, force noise 45 dB below the force's, per hit and line: about
the shipped tests' noise floors, 0.003 m/s^2 and 0.01 N rms), H1 averaged per run
and pooled. The frequency-domain simulation has no leakage (the record is taken as long
as the response): the lightly damped cases are kinder than a 2 s record would be.

Visibility (which true modes a test can claim): a mode is *visible* when the part of its
own FRF term that the rest of the true model cannot absorb is at least VISIBLE_SNR2 (10
standard deviations) in chi-square units: the weighted least-squares residual of its
term projected on the other modes' terms (residues free per response), their pole shifts
(frequency and damping of every other mode within 3 bandwidths), and the residual terms
(constant and w^2 per response), with the H1 variance of the noise injected. Its
half-power band must also lie in the analysed band.

Scoring (one-to-one, `scipy.optimize.linear_sum_assignment`): an identified mode is
assigned to a true mode within ``max(zeta f, 2 df)`` of it, cost the distance over that
gate; found = assigned to a visible mode; assigned to an invisible mode: not false (a
bonus); not assigned: false. sdypy-EMA: its stable poles (its own criteria, 0.1 % in
frequency and 5 % in damping between consecutive orders, from `Model.select_closest_poles`'
``f_stable``), chained into columns order to order; a column stable over 5 or more
consecutive orders is a pick (the way its docs pick: `select_closest_poles` at the
column's frequency). Coverage: ``|f - f_true| <= 3 std`` of the reported std (the
run-to-run std of `hammerlab run`), and the same for damping.
"""

from __future__ import annotations

import contextlib
import functools
import io
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from hammerlab.frf.estimators import estimate_from_spectra, pool
from hammerlab.identification import identify_test
from hammerlab.structure import inertia
from hammerlab.structure.modal import direct_frf, frf as modal_frf, modes as solve_modes
from hammerlab.structure.model import (AddedMass, Body, Point, SlidingSpring, Stage,
                                       assemble, point_row)

CLASSES = ("bodies", "pair", "triplet", "complex", "dynamic", "sensor")
OUTSIDE = ("complex", "dynamic", "sensor")
DF_HZ = 0.5
N_RUNS, N_HITS = 4, 20
PULSE_S = 0.25e-3
NOISE_DB = 45.0
VISIBLE_SNR2 = 100.0
STABLE_RUN = 5
MAX_ORDER = 60
AXES = np.eye(3)


@dataclass
class Case:
    name: str
    cls: str
    f: np.ndarray                  # lines from 0 Hz
    band: tuple
    H: np.ndarray                  # exact measured FRF (n_out, lines)
    truth_pole: np.ndarray         # in-band true poles, rad/s (positive imaginary part)
    terms: np.ndarray              # each true mode's own FRF term (n_modes, n_out, lines)
    extra: np.ndarray              # the rest of the model as extra terms (n_extra, n_out, lines)
    info: dict = field(default_factory=dict)
    runs: list = field(default_factory=list)
    pooled: object = None
    variance: np.ndarray = None    # pooled H1 variance (n_out, lines)
    visible: np.ndarray = None
    snr2: np.ndarray = None

    @property
    def truth_f(self):
        return np.abs(self.truth_pole) / (2 * np.pi)

    @property
    def truth_zeta(self):
        return -self.truth_pole.real / np.abs(self.truth_pole)


def _pole(fn, zeta):
    w = 2 * np.pi * fn
    return -zeta * w + 1j * w * np.sqrt(1 - zeta ** 2)


def _classical_term(f, fn, zeta, A):
    """Accelerance of one classically damped mode, modal constant ``A`` per output."""
    w = 2 * np.pi * f
    wr = 2 * np.pi * fn
    return -(w ** 2)[None, :] * np.asarray(A)[:, None] / (wr ** 2 - w ** 2 + 2j * zeta * wr * w)


def _loguniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


# --- cases ---------------------------------------------------------------------------------
def _modal_group(rng, name, cls):
    n_group = 2 if cls == "pair" else 3
    n_out = int(rng.integers(1, 7))
    zeta = _loguniform(rng, 0.003, 0.05)
    f0 = float(rng.uniform(150, 700))
    spacing = float(rng.uniform(0.2, 2.0))            # half-power bands between neighbours
    gap = spacing * 2 * zeta * f0
    fns = f0 + gap * np.arange(n_group)
    zetas = zeta * rng.uniform(0.8, 1.25, n_group)
    ratio = _loguniform(rng, 1.0, 100.0)
    weak = int(rng.integers(1, n_group))             # which of the group is weakened
    sign = float(rng.choice([-1.0, 1.0]))
    A = rng.normal(size=(n_group, n_out))
    A[:, 0] = np.abs(A[:, 0]) + 0.5
    A[weak, 0] = sign * A[0, 0] / ratio
    A[weak, 1:] /= np.sqrt(ratio)                    # weak elsewhere too, less so
    span = fns[-1] - fns[0]
    width = max(60.0, 30 * zeta * f0)
    band = (max(f0 - width, 20.0), fns[-1] + width)
    f = np.arange(0.0, band[1] + 40 + DF_HZ / 2, DF_HZ)
    # context: two separated modes in band, one above it
    ctx_f = [band[0] + 0.25 * (band[1] - band[0] - span) * 0.5,
             band[1] - 0.25 * (band[1] - band[0] - span) * 0.5, band[1] * 1.6]
    ctx_z = [_loguniform(rng, 0.003, 0.05) for _ in ctx_f]
    ctx_A = rng.normal(size=(3, n_out))
    allf = np.concatenate([fns, ctx_f])
    allz = np.concatenate([zetas, ctx_z])
    allA = np.concatenate([A, ctx_A])
    terms = np.array([_classical_term(f, fr, z, a) for fr, z, a in zip(allf, allz, allA)])
    inb = (allf >= band[0]) & (allf <= band[1])
    info = dict(n_out=n_out, zeta=zeta, spacing_bands=spacing, ratio=ratio,
                sign="opposite" if sign < 0 else "same")
    return Case(name, cls, f, band, terms.sum(axis=0), _pole(allf[inb], allz[inb]),
                terms[inb], terms[~inb], info)


def _box_body(rng, name, z0, light=False):
    size = rng.uniform(0.08, 0.3, 3) * (0.5 if light else 1.0)
    size[2] *= 0.5
    props = inertia.box(size, 7800.0 * (0.15 if light else 1.0), (0.0, 0.0, z0 + size[2] / 2))
    return Body(name, name, props), size


def _bodies_stage(rng, n_bodies, light=False):
    bodies, springs, points, z0 = [], [], {}, 0.0
    sizes = []
    for i in range(n_bodies):
        b, size = _box_body(rng, f"b{i + 1}", z0, light)
        bodies.append(b)
        sizes.append(size)
        below = "ground" if i == 0 else f"b{i}"
        c = np.asarray(b.props.com_m)
        n_spr = int(rng.integers(7, 11))
        for k in range(n_spr):
            axis = (2, 2, 2, 0, 0, 1, 1)[k] if k < 7 else int(rng.integers(0, 3))
            normal = AXES[axis] * (1 if rng.random() < 0.5 else -1)
            at = c + rng.uniform(-0.5, 0.5, 3) * size
            at[axis] = c[axis] - 0.5 * size[axis] * np.sign(normal[axis])
            kk = _loguniform(rng, 1e6, 1e8) * (0.05 if light else 1.0)
            springs.append(SlidingSpring(f"s{i + 1}_{k}", "air", below, b.name, b.name, normal,
                                         at, kk, _loguniform(rng, 0.003, 0.05)))
        for k in range(3):
            at = c + rng.uniform(-0.5, 0.5, 3) * size
            at[2] = c[2] + 0.5 * size[2]
            points[f"p{i + 1}_{k}"] = Point(f"p{i + 1}_{k}", b.name, at)
        z0 += size[2]
    return Stage("family", tuple(bodies), points, tuple(springs), (), (), {}, motors="free",
                 table_column="simulation")


def _points_and_dirs(rng, stage, n_out):
    names = sorted(stage.points)
    out = []
    for k in range(n_out):
        out.append((names[int(rng.integers(0, len(names)))], AXES[int(rng.integers(0, 3))]))
    drive = (names[-1], np.array([0.3, 0.4, 0.866]))
    return out, drive


def _structure_case(rng, name, cls):
    light = cls == "sensor"
    stage = _bodies_stage(rng, int(rng.integers(1, 4)), light=light)
    n_out = int(rng.integers(1, 7))
    resp, drive = _points_and_dirs(rng, stage, n_out)
    if light:
        stage = stage.with_added_masses([AddedMass(f"acc{k}", p, 0.050)
                                         for k, (p, _) in enumerate(resp)])
    asm = assemble(stage)
    m = solve_modes(asm)
    band = (20.0, 1100.0)
    f = np.arange(0.0, band[1] + 40 + DF_HZ / 2, DF_HZ)
    rows = np.array([point_row(stage, stage.pose_m, p, d) for p, d in resp])
    c_in = point_row(stage, stage.pose_m, *drive)
    info = dict(n_out=n_out, bodies=len(stage.bodies))
    if cls == "complex":
        return _complex_case(rng, name, asm, m, rows, c_in, f, band, info)
    a = rows @ m.shapes
    b = c_in @ m.shapes
    terms = np.array([_classical_term(f, m.frequency_hz[r], m.damping_ratio[r], a[:, r] * b[r])
                      for r in range(m.n_modes) if not m.rigid[r]])
    fr, zr = m.frequency_hz[~m.rigid], m.damping_ratio[~m.rigid]
    H = terms.sum(axis=0)
    if light:
        from hammerlab.sensors.accelerometer import SENSORS, charge_amplifier_for, sensor_transfer
        acc = SENSORS["CA-YD-117"]
        tf = sensor_transfer(acc, charge_amplifier_for(acc, 0.01)).frequency_response(f)
        g = np.asarray(tf).reshape(-1)[: f.size] / 0.01   # relative to the nominal sensitivity
        H = H * g[None, :]
        terms = terms * g[None, None, :]
        info["sensor"] = "CA-YD-117, 50 g"
    inb = (fr >= band[0]) & (fr <= band[1])
    return Case(name, cls, f, band, H, _pole(fr[inb], zr[inb]), terms[inb], terms[~inb], info)


def _complex_case(rng, name, asm, m, rows, c_in, f, band, info):
    M, K = asm.M, asm.K
    springs = [e for e in asm.elements if e.kind == "air"]
    e = springs[int(rng.integers(0, len(springs)))]
    # a damper across one spring: 2-5 % extra damping of the mode that works it most
    u = np.einsum("ir,ij,jr->r", m.shapes, e.K, m.shapes)
    r = int(np.argmax(np.where(m.rigid, -1, u / np.maximum(m.omega ** 2, 1e-9))))
    beta = 2 * rng.uniform(0.02, 0.05) / m.omega[r] * m.omega[r] ** 2 / max(u[r], 1e-12)
    C = m.damping_matrix() + beta * e.K
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, V = scipy.linalg.eig(A)
    keep = lam.imag > 2 * np.pi * 0.05
    w = 2 * np.pi * f
    H = np.zeros((rows.shape[0], f.size), complex)
    live = w > 0
    for k, wk in enumerate(w):
        if wk > 0:
            X = np.linalg.solve(K - wk ** 2 * M + 1j * wk * C, c_in)
            H[:, k] = -wk ** 2 * rows @ X
    # own terms from the state-space residues (displacement), times -w^2
    Vl = np.linalg.inv(V)
    B = np.concatenate([np.zeros(n), np.linalg.solve(M, c_in)])
    Cr = np.concatenate([rows, np.zeros_like(rows)], axis=1)
    terms, poles = [], []
    for k in np.flatnonzero(keep):
        j = int(np.argmin(np.abs(lam - np.conj(lam[k]))))
        t = np.zeros((rows.shape[0], f.size), complex)
        for q in (k, j):
            R = (Cr @ V[:, q]) * (Vl[q] @ B)
            t += R[:, None] / (1j * w[None, :] - lam[q])
        terms.append(-(w ** 2)[None, :] * t)
        poles.append(lam[k])
    poles = np.array(poles)
    terms = np.array(terms)
    fr = np.abs(poles) / (2 * np.pi)
    inb = (fr >= band[0]) & (fr <= band[1])
    info["damper"] = e.name
    H[:, ~live] = 0.0
    return Case(name, "complex", f, band, H, poles[inb], terms[inb], terms[~inb], info)


def asm_of(stage):
    return _dynamic_stage()[2]


def _apparent_damping(asm, m, which):
    """The damping ratio of the pole a frequency-dependent stiffness gives each mode's FRF:
    with ``k(w) = phi^T K(w) phi`` (mass-normalised phi) the modal denominator
    ``k(w) - w^2 + 2 i zeta w_r w`` vanishes near ``w_r`` at ``w_r + i zeta w_r / (1 -
    k'(w_r) / (2 w_r))`` to first order: a film that stiffens with frequency widens the
    resonance. ``dynamic_modes`` reports the ``zeta`` of the modal strain energy; the FRF
    (and any identification of it) shows this one."""
    out = []
    for r in which:
        phi = m.shapes[:, r]
        fr = m.frequency_hz[r]
        h = 1e-3 * fr
        kp = (phi @ asm.stiffness_at(fr + h) @ phi - phi @ asm.stiffness_at(fr - h) @ phi) \
            / (2 * h * 2 * np.pi)
        out.append(m.damping_ratio[r] / (1 - kp / (2 * 2 * np.pi * fr)))
    return np.array(out)


@functools.lru_cache(maxsize=1)
def _dynamic_stage():
    from hammerlab.structure.config import DEFAULT_STAGE, load_stage
    stage = load_stage(DEFAULT_STAGE.with_name("stage.dynamic.yaml"))
    asm = assemble(stage)
    return stage, solve_modes(asm), asm


def _dynamic_case(rng, name, cls):
    stage, m, _ = _dynamic_stage()
    n_out = int(rng.integers(1, 7))
    names = sorted(stage.points)
    resp = [(names[int(rng.integers(0, len(names)))], AXES[int(rng.integers(0, 3))])
            for _ in range(n_out)]
    drive = (names[int(rng.integers(0, len(names)))], AXES[int(rng.integers(0, 3))])
    band = (20.0, 1100.0)
    f = np.arange(0.0, band[1] + 40 + DF_HZ / 2, DF_HZ)
    rows = np.array([point_row(stage, stage.pose_m, p, d) for p, d in resp])
    c_in = point_row(stage, stage.pose_m, *drive)
    H = direct_frf(m, rows, c_in[None, :], f)[:, 0, :]
    a, b = rows @ m.shapes, c_in @ m.shapes
    el = ~m.rigid
    terms = np.array([_classical_term(f, m.frequency_hz[r], m.damping_ratio[r], a[:, r] * b[r])
                      for r in np.flatnonzero(el)])
    fr = m.frequency_hz[el]
    zr = _apparent_damping(asm_of(stage), m, np.flatnonzero(el))
    inb = (fr >= band[0]) & (fr <= band[1])
    info = dict(n_out=n_out, drive=drive[0])
    # the rigid modes' mass line is in the data: an extra term (constant accelerance)
    rig = (a[:, m.rigid] * b[m.rigid]).sum(axis=1)
    extra = np.concatenate([terms[~inb], np.broadcast_to(rig[:, None], H.shape)[None]])
    return Case(name, cls, f, band, H, _pole(fr[inb], zr[inb]), terms[inb], extra, info)


def make_case(index: int, seed: int) -> Case:
    cls = CLASSES[index % len(CLASSES)]
    rng = np.random.default_rng([seed, index])
    name = f"{cls}-{index:03d}"
    if cls in ("pair", "triplet"):
        case = _modal_group(rng, name, cls)
    elif cls == "dynamic":
        case = _dynamic_case(rng, name, cls)
    else:
        case = _structure_case(rng, name, cls)
    case.info["noise_x"] = _loguniform(rng, 1.0, 10.0)
    simulate_test(case, rng)
    case.snr2 = visibility(case)
    fr, z = case.truth_f, case.truth_zeta
    inside = (fr * (1 - z) >= case.band[0]) & (fr * (1 + z) <= case.band[1])
    case.visible = (case.snr2 >= VISIBLE_SNR2) & inside
    return case


# --- the test ------------------------------------------------------------------------------
def _force_spectrum(f):
    """Half-sine pulse of PULSE_S, unit peak, N s: its Fourier transform's magnitude."""
    T = PULSE_S
    w = 2 * np.pi * f
    W = np.pi / T
    with np.errstate(divide="ignore", invalid="ignore"):
        F = W * (1 + np.exp(-1j * w * T)) / (W ** 2 - w ** 2)
    F[np.isclose(w, W)] = T / 2
    return 100.0 * F                               # 100 N peak


def simulate_test(case: Case, rng):
    f, H = case.f, case.H
    F0 = _force_spectrum(f)
    band = (f >= case.band[0]) & (f <= case.band[1])
    Y0 = H * F0[None, :]
    noise = case.info["noise_x"]
    sy = noise * 10 ** (-NOISE_DB / 20) * np.sqrt(np.mean(np.abs(Y0[:, band]) ** 2, axis=1))
    sf = noise * 10 ** (-NOISE_DB / 20) * np.sqrt(np.mean(np.abs(F0[band]) ** 2))
    runs = []
    sum_ff = np.zeros(f.size)
    for _ in range(N_RUNS):
        Gff = np.zeros(f.size)
        Gyy = np.zeros(H.shape)
        Gfy = np.zeros(H.shape, complex)
        for _ in range(N_HITS):
            F = F0 * rng.uniform(0.8, 1.2)
            Y = H * F[None, :]
            cn = lambda shape, s: s * (rng.normal(size=shape) + 1j * rng.normal(size=shape)) / np.sqrt(2)
            Fm = F + cn(f.size, sf)
            Ym = Y + cn(H.shape, sy[:, None])
            Gff += np.abs(Fm) ** 2
            Gyy += np.abs(Ym) ** 2
            Gfy += np.conj(Fm)[None, :] * Ym
            sum_ff += np.abs(F) ** 2
        runs.append(estimate_from_spectra(f, Gff / N_HITS, Gyy / N_HITS, Gfy / N_HITS, N_HITS))
    case.runs = runs
    case.pooled = pool(runs)
    case.variance = (sy[:, None] ** 2 + np.abs(H) ** 2 * sf ** 2) / sum_ff[None, :]


def visibility(case: Case) -> np.ndarray:
    """Per true mode, the chi-square of its own term that the rest of the model cannot
    absorb (module doc)."""
    f = case.f
    lines = (f >= case.band[0]) & (f <= case.band[1])
    fl = f[lines]
    wt = 1.0 / np.sqrt(case.variance[:, lines])            # (n_out, L)
    n_out = wt.shape[0]
    terms = case.terms[:, :, lines]
    n = terms.shape[0]
    fr, z = case.truth_f, case.truth_zeta
    bw = np.maximum(2 * z * fr, 2 * DF_HZ)
    eps = 1e-6
    out = np.zeros(n)

    def stacked(col):                                       # (n_out, L) complex -> real vector
        c = (col * wt).reshape(-1)
        return np.concatenate([c.real, c.imag])

    basis_fixed = []
    for i in range(n_out):
        for g in (np.ones(fl.size), fl ** 2):
            col = np.zeros((n_out, fl.size), complex)
            col[i] = g
            basis_fixed += [stacked(col), stacked(1j * col)]
    for e in case.extra[:, :, lines]:
        for i in range(n_out):
            col = np.zeros((n_out, fl.size), complex)
            col[i] = e[i]
            basis_fixed += [stacked(col), stacked(1j * col)]
    for r in range(n):
        basis = list(basis_fixed)
        for k in range(n):
            if k == r:
                continue
            for i in range(n_out):
                col = np.zeros((n_out, fl.size), complex)
                col[i] = terms[k, i]
                basis += [stacked(col), stacked(1j * col)]
            if abs(fr[k] - fr[r]) <= 3 * (bw[k] + bw[r]):
                # a pole shift: the term's derivative along frequency and damping
                for df_, dz in ((eps * fr[k], 0.0), (0.0, eps * max(z[k], 1e-3))):
                    shifted = _classical_term(fl, fr[k] + df_, z[k] + dz, np.ones(n_out))
                    base = _classical_term(fl, fr[k], z[k], np.ones(n_out))
                    ratio = terms[k] / np.where(base == 0, 1, base)
                    d = (shifted - base) * ratio / eps
                    basis.append(stacked(d))
        Bm = np.array(basis).T
        y = stacked(terms[r])
        coef, *_ = np.linalg.lstsq(Bm, y, rcond=None)
        out[r] = float(np.sum((y - Bm @ coef) ** 2) * 2)   # |e|^2 / var, complex
    return out


# --- the tools -----------------------------------------------------------------------------
@dataclass
class Found:
    f: np.ndarray
    zeta: np.ndarray
    f_std: np.ndarray
    z_std: np.ndarray
    seconds: float


def run_hammerlab(case: Case) -> Found:
    t = time.process_time()
    ti = identify_test(case.runs, case.pooled, band_hz=case.band, max_order=MAX_ORDER)
    dt = time.process_time() - t
    ms = ti.modes
    return Found(np.array([m.frequency_hz for m in ms]), np.array([m.damping_ratio for m in ms]),
                 np.array([m.frequency_hz_std for m in ms]),
                 np.array([m.damping_ratio_std for m in ms]), dt)


def run_sdypy(case: Case) -> Found:
    import sdypy.EMA as EMA
    H = case.pooled.H1
    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.process_time()
        model = EMA.Model(frf=H, freq=case.f, lower=case.band[0], upper=case.band[1],
                          pol_order_high=MAX_ORDER, frf_form="accelerance")
        model.get_poles(show_progress=False)
        mid = [0.5 * (case.band[0] + case.band[1])]
        model.select_closest_poles(mid)
        picks = stable_columns(model.f_stable, case.band)
        if picks:
            model.select_closest_poles(picks)
            fz, zz = np.asarray(model.nat_freq, float), np.asarray(model.nat_xi, float)
        else:
            fz = zz = np.zeros(0)
        dt = time.process_time() - t
    keep = (fz >= case.band[0]) & (fz <= case.band[1])
    fz, zz = fz[keep], zz[keep]
    # one pick per column; two columns on one pole are one mode
    order = np.argsort(fz)
    fz, zz = fz[order], zz[order]
    uniq = np.ones(fz.size, bool)
    uniq[1:] = np.diff(fz) > 1e-3 * fz[1:]
    nan = np.full(int(uniq.sum()), np.nan)
    return Found(fz[uniq], zz[uniq], nan, nan, dt)


def stable_columns(f_stable, band, rel: float = 1e-3) -> list:
    """Frequencies of the columns of sdypy-EMA's stable poles (``f_stable``: rows = poles,
    columns = orders, 0 where not stable) that stay stable over STABLE_RUN or more
    consecutive orders; a pole continues a column when it is within ``rel`` of the
    column's last pole at the previous order."""
    fs = np.asarray(f_stable, float)
    cols: list = []                    # [last_f, last_order, length]
    done = []
    for q in range(fs.shape[1]):
        here = fs[:, q]
        here = np.sort(here[(here > band[0]) & (here < band[1])])
        used = set()
        for c in cols:
            if c[1] != q - 1:
                continue
            if here.size:
                k = int(np.argmin(np.abs(here - c[0])))
                if abs(here[k] - c[0]) <= rel * c[0] and k not in used:
                    used.add(k)
                    c[0], c[1], c[2] = here[k], q, c[2] + 1
        for k, v in enumerate(here):
            if k not in used:
                cols.append([v, q, 1])
        done = [c for c in cols if c[2] >= STABLE_RUN]
    picks = sorted(c[0] for c in done)
    out = []
    for p in picks:
        if not out or p - out[-1] > rel * p:
            out.append(p)
    return out


# --- scoring -------------------------------------------------------------------------------
@dataclass
class Score:
    found: int = 0
    visible: int = 0
    missed: list = field(default_factory=list)
    false: int = 0
    false_hz: list = field(default_factory=list)
    bonus: int = 0
    f_cover: list = field(default_factory=list)
    z_cover: list = field(default_factory=list)
    found_mask: np.ndarray = None


def score(case: Case, got: Found) -> Score:
    fr, z = case.truth_f, case.truth_zeta
    gate = np.maximum(z * fr, 2 * DF_HZ)
    s = Score(visible=int(case.visible.sum()), found_mask=np.zeros(fr.size, bool))
    inb = (got.f >= case.band[0]) & (got.f <= case.band[1])
    gf = got.f[inb]
    idx = np.flatnonzero(inb)
    if gf.size and fr.size:
        cost = np.abs(gf[:, None] - fr[None, :]) / gate[None, :]
        big = 1e6
        c = np.where(cost <= 1.0, cost, big)
        rows, cols = linear_sum_assignment(c)
        pairs = [(i, j) for i, j in zip(rows, cols) if c[i, j] < big]
    else:
        pairs = []
    assigned = {i for i, _ in pairs}
    s.false_hz = [float(gf[i]) for i in range(gf.size) if i not in assigned]
    s.false = len(s.false_hz)
    for i, j in pairs:
        if case.visible[j]:
            s.found += 1
            s.found_mask[j] = True
            k = idx[i]
            if np.isfinite(got.f_std[k]):
                s.f_cover.append(abs(got.f[k] - fr[j]) <= 3 * got.f_std[k])
            if np.isfinite(got.z_std[k]):
                s.z_cover.append(abs(got.zeta[k] - z[j]) <= 3 * got.z_std[k])
        else:
            s.bonus += 1
    s.missed = [float(fr[j]) for j in np.flatnonzero(case.visible & ~s.found_mask)]
    return s


# --- the report ----------------------------------------------------------------------------
def run_family(n_cases: int, seed: int, tools=("hammerlab", "sdypy-EMA"), log=print):
    """Make, identify and score ``n_cases``; print the per-class table and the goals.
    Returns the rows (one per case and tool)."""
    runners = {"hammerlab": run_hammerlab, "sdypy-EMA": run_sdypy}
    rows = []
    for i in range(n_cases):
        t = time.process_time()
        case = make_case(i, seed)
        t_make = time.process_time() - t
        got = {}
        for tool in tools:
            try:
                got[tool] = runners[tool](case)
            except Exception as exc:                       # a tool failing is a result
                log(f"   {case.name}: {tool} failed: {type(exc).__name__}: {exc}")
                got[tool] = Found(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), 0.0)
        sc = {tool: score(case, g) for tool, g in got.items()}
        stable_sd = sc["sdypy-EMA"].found_mask if "sdypy-EMA" in sc else np.zeros(0, bool)
        row = dict(case=case.name, cls=case.cls, info=case.info, truth_f=case.truth_f,
                   snr2=case.snr2, visible=case.visible, scores=sc, found=got,
                   sdypy_stable=stable_sd, make_s=t_make)
        rows.append(row)
        h = sc.get("hammerlab")
        line = (f"   {case.name:12s} out {case.info['n_out']} noise {case.info['noise_x']:4.1f}x "
                f"visible {int(case.visible.sum()):2d}")
        for tool, s_ in sc.items():
            line += f" | {tool}: {s_.found} found, {s_.false} false ({got[tool].seconds:.1f} s)"
        log(line)
        if h is not None and h.missed:
            log(f"      hammerlab missed {', '.join(f'{x:.2f}' for x in h.missed)} Hz")
    report(rows, log)
    return rows


def report(rows, log=print):
    tools = list(rows[0]["scores"]) if rows else []
    log("\n   per class: modes found / visible, missed, false (cases)")
    head = f"   {'class':9s} {'cases':>5s}"
    for tool in tools:
        head += f" | {tool + ' found/visible':>24s} {'missed':>6s} {'false':>5s}"
    head += " | f within 3 std | zeta within 3 std"
    log(head)
    total = {t: [0, 0, 0] for t in tools}
    cover_f, cover_z = [], []
    for cls in CLASSES + ("all",):
        sel = [r for r in rows if cls == "all" or r["cls"] == cls]
        if not sel:
            continue
        line = f"   {cls + ('*' if cls in OUTSIDE else ''):9s} {len(sel):5d}"
        for tool in tools:
            fo = sum(r["scores"][tool].found for r in sel)
            vi = sum(r["scores"][tool].visible for r in sel)
            fa = sum(r["scores"][tool].false for r in sel)
            line += f" | {f'{fo}/{vi}':>24s} {vi - fo:6d} {fa:5d}"
        fc = [c for r in sel for c in r["scores"]["hammerlab"].f_cover] if "hammerlab" in tools else []
        zc = [c for r in sel for c in r["scores"]["hammerlab"].z_cover] if "hammerlab" in tools else []
        line += (f" | {100 * np.mean(fc):5.1f} % of {len(fc):3d} | {100 * np.mean(zc):5.1f} % of "
                 f"{len(zc):3d}" if fc else " | -")
        log(line)
        if cls == "all":
            cover_f, cover_z = fc, zc
    log("   (* outside the identifier's model class)")
    if "hammerlab" not in tools:
        return
    n = len(rows)
    found = sum(r["scores"]["hammerlab"].found for r in rows)
    vis = sum(r["scores"]["hammerlab"].visible for r in rows)
    false = sum(r["scores"]["hammerlab"].false for r in rows)
    goals = []
    if "sdypy-EMA" in tools:
        sd = [(r["case"], f) for r in rows
              for f, s_, h in zip(r["truth_f"], r["sdypy_stable"],
                                  r["scores"]["hammerlab"].found_mask) if s_ and not h]
        n_sd = sum(int(np.sum(r["sdypy_stable"])) for r in rows)
        goals.append((f"every mode sdypy-EMA shows stable over >= {STABLE_RUN} orders "
                      f"({n_sd}): missed {len(sd)}", not sd))
        if sd:
            log("   modes sdypy-EMA shows stable that hammerlab misses: "
                + ", ".join(f"{c} {f:.2f} Hz" for c, f in sd))
    goals.append((f">= 95 % of the visible modes found: {found}/{vis} = "
                  f"{100 * found / max(vis, 1):.1f} %", found >= 0.95 * vis))
    goals.append((f"<= 1 false mode per 20 cases: {false} in {n} cases = "
                  f"{20 * false / max(n, 1):.2f} per 20", false <= n / 20))
    goals.append((f"frequency within 3 std for >= 95 %: {100 * np.mean(cover_f):.1f} % of "
                  f"{len(cover_f)}", np.mean(cover_f) >= 0.95 if cover_f else False))
    goals.append((f"damping within 3 std for >= 95 %: {100 * np.mean(cover_z):.1f} % of "
                  f"{len(cover_z)}", np.mean(cover_z) >= 0.95 if cover_z else False))
    log("\n   goals:")
    for text, ok in goals:
        log(f"   [{'met' if ok else 'NOT MET'}] {text}")


def write_markdown(rows, path, n_cases: int, seed: int):
    """The per-class table and the goals, as the bench printed them, in a markdown file
    (written whole: a temporary file renamed over it)."""
    import os
    from pathlib import Path
    lines: list = []
    report(rows, lines.append)
    per_case = []
    for r in rows:
        h = r["scores"].get("hammerlab")
        sd = r["scores"].get("sdypy-EMA")
        per_case.append(f"| {r['case']} | {r['info']['n_out']} | {r['info']['noise_x']:.1f} | "
                        f"{int(r['visible'].sum())} | {h.found if h else '-'} | "
                        f"{h.false if h else '-'} | {sd.found if sd else '-'} | "
                        f"{sd.false if sd else '-'} | "
                        f"{', '.join(f'{x:.2f}' for x in h.missed) if h and h.missed else ''} |")
    text = "\n".join([
        "# Identification benchmark family", "",
        "GENERATED by `python bench/bench_identify.py --family "
        f"--cases {n_cases} --seed {seed} --markdown {Path(path).as_posix()}`; do not edit.",
        "The cases, the truth, the visibility rule and the scoring are described in "
        "`bench/identify_family.py`.", "",
        "```", *[ln.strip("\n")[3:] if ln.strip("\n").startswith("   ") else ln.strip("\n")
                 for ln in lines], "```", "",
        "## Per case", "",
        "| case | responses | noise [x] | visible | hammerlab found | hammerlab false | "
        "sdypy-EMA found | sdypy-EMA false | hammerlab missed [Hz] |",
        "|---|---|---|---|---|---|---|---|---|", *per_case, ""])
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
