"""Modal analysis of an assembled stage: modes, damping, labels and analytic FRFs.

Damping model (modal strain energy): every stiffness element e carries a damping ratio
zeta_e (air bearings: the paper's 0.0097 / 0.0117 / 0.0074; joints: their configured
structural value). Mode r gets

    zeta_r = sum_e zeta_e U_e,r / sum_e U_e,r,   U_e,r = phi_r^T K_e phi_r / 2,

the strain-energy-weighted mean, so a mode that works mostly in the air-foot film gets the
air-foot's damping and a base-rocking mode the mount's. The equivalent viscous matrix is
C = M Phi diag(2 zeta_r w_r) Phi^T M (classically damped, so the undamped shapes hold).

Labels: the kinetic energy of mode r splits exactly over the coordinates as
e_i = phi_i (M phi)_i / phi^T M phi. The dominant body is the one with the largest sum of
e_i; the dominant motion is that body's coordinate with the largest e_i (translations of
its centre of mass, rotations about axes through it). A mode is *mixed* when the runner-up
coordinate of the dominant body holds at least MIXED_RATIO of the dominant one's energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..arrays import readonly
from ..poleres import PoleResidue
from .model import DOF_NAMES, Assembly

RIGID_BODY_HZ = 0.05      # below this a mode is a rigid-body (mechanism) mode
MIXED_RATIO = 0.75        # runner-up / dominant KE share that makes a mode "mixed"
MOTION_WORDS = {"x": "x", "y": "y", "z": "z", "rx": "rot-x", "ry": "rot-y", "rz": "rot-z"}


@dataclass(frozen=True)
class ModeLabel:
    body: str
    body_label: str
    motion: str              # one of DOF_NAMES
    share: float             # KE share of (body, motion)
    body_share: float        # KE share of the body
    runner_up: str           # second coordinate of the dominant body
    runner_up_share: float
    mixed: bool
    #: the dominant body's six coordinate shares (x, y, z, rx, ry, rz) of that body's own
    #: kinetic energy (they sum to 1): what the table matcher's 50 % rule reads
    body_shares: tuple = ()

    def motion_share(self, motions) -> float:
        """The share of the dominant body's kinetic energy held by ``motions``."""
        return float(sum(self.body_shares[DOF_NAMES.index(m)] for m in motions
                         if m in DOF_NAMES)) if self.body_shares else 0.0

    def text(self) -> str:
        """``body (its share of the mode's energy) motion (its share of the body's)``, e.g.
        ``fine stage (body 3) 74 %: rot-y 61 %``; a mixed mode names its runner-up too."""
        own = self.body_shares
        top = own[DOF_NAMES.index(self.motion)] if own else self.share
        s = f"{self.body_label} {100 * self.body_share:.0f} %: {MOTION_WORDS[self.motion]} " \
            f"{100 * top:.0f} %"
        if self.mixed:
            second = own[DOF_NAMES.index(self.runner_up)] if own else self.runner_up_share
            s += f" + {MOTION_WORDS[self.runner_up]} {100 * second:.0f} %"
        return s

    def motions(self) -> tuple:
        return (self.motion, self.runner_up) if self.mixed else (self.motion,)


@dataclass(frozen=True)
class Modes:
    """Modes of an assembly: frequencies (Hz), damping ratios, mass-normalised shapes."""

    assembly: Assembly
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray           # n_dof x n_modes, phi^T M phi = I
    kinetic_energy: np.ndarray   # n_dof x n_modes, columns sum to 1
    labels: tuple
    rigid: np.ndarray            # bool per mode

    def __post_init__(self):
        object.__setattr__(self, "frequency_hz", readonly(self.frequency_hz))
        object.__setattr__(self, "damping_ratio", readonly(self.damping_ratio))
        object.__setattr__(self, "shapes", readonly(self.shapes))
        object.__setattr__(self, "kinetic_energy", readonly(self.kinetic_energy))
        object.__setattr__(self, "rigid", readonly(self.rigid))

    @property
    def omega(self) -> np.ndarray:
        return 2 * np.pi * self.frequency_hz

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)

    def damping_matrix(self) -> np.ndarray:
        """Equivalent viscous C = M Phi diag(2 zeta w) Phi^T M, in N s/m (and N m s/rad)."""
        M = self.assembly.M
        Phi = self.shapes
        return M @ Phi @ np.diag(2 * self.damping_ratio * self.omega) @ Phi.T @ M

    def participation(self, point: str, direction) -> np.ndarray:
        """Modal displacement of a point along a direction, per mode (m per unit modal coordinate)."""
        return self.assembly.point_row(point, direction) @ self.shapes


#: a frequency-dependent stiffness: a mode's iteration stops when its frequency moves less
#: than this (relative) ...
DYNAMIC_TOL_REL = 1e-9
#: ... within this many evaluations of K(f)
DYNAMIC_MAX_ITER = 100


def modes(assembly: Assembly) -> Modes:
    """Solve K phi = w^2 M phi and attach damping and labels (see module docstring).

    With frequency-dependent bearing stiffness (`Assembly.is_dynamic`) every mode comes
    from its own iteration (`dynamic_modes`): K is evaluated at the mode's own frequency
    until that frequency is a root of det(K(f) - (2 pi f)^2 M) = 0.
    """
    if assembly.is_dynamic:
        return dynamic_modes(assembly)
    M, K = assembly.M, assembly.K
    w2, Phi = scipy.linalg.eigh(K, M)
    scale = max(np.max(np.abs(w2)), 1.0)
    w2 = np.where(np.abs(w2) < 1e-12 * scale, 0.0, w2)
    if np.any(w2 < 0):
        w2 = np.clip(w2, 0.0, None)  # numerical: K is positive semi-definite by construction
    omega = np.sqrt(w2)
    f = omega / (2 * np.pi)
    rigid = f < RIGID_BODY_HZ
    # modal strain energy damping
    zeta = np.zeros(len(f))
    num = np.zeros(len(f))
    den = np.zeros(len(f))
    for e in assembly.elements:
        u = element_strain_energy(e.K, Phi)
        num += e.damping_ratio * u
        den += u
    ok = (den > 0) & ~rigid
    zeta[ok] = num[ok] / den[ok]
    ke = kinetic_energy_shares(M, Phi)
    labels = tuple(label_from_energy(assembly, ke[:, r]) for r in range(len(f)))
    return Modes(assembly, f, zeta, Phi, ke, labels, rigid)


def element_strain_energy(K_e: np.ndarray, Phi: np.ndarray) -> np.ndarray:
    """``phi_r^T K_e phi_r`` per column of ``Phi`` (twice the strain energy of each shape
    in one element). An element couples the coordinates of at most two bodies, so only
    its non-zero rows and columns enter: O(n_dof^2) to find them, O(12^2 n_modes) for the
    product, instead of the O(n_dof^2 n_modes) of the dense triple product, which summed
    over the O(n_dof) elements made the modal solve O(n_dof^4) (bench/bench_growth.py)."""
    live = np.flatnonzero(np.any(K_e != 0.0, axis=0) | np.any(K_e != 0.0, axis=1))
    sub = Phi[live]
    return np.einsum("ir,ij,jr->r", sub, K_e[np.ix_(live, live)], sub)


def dynamic_modes(assembly: Assembly) -> Modes:
    """Modes of a stage whose bearing stiffness depends on frequency (a film's k(f)).

    Mode r starts from the static solution (K at 0 Hz) and is iterated: solve
    K(f) phi = w^2 M phi at the current frequency f, follow the eigenvector of highest
    mass-weighted MAC to the current shape, set f to its frequency, until f moves by less
    than `DYNAMIC_TOL_REL` (a fixed point f = sqrt(eig(K(f), M)) / 2 pi, the mode's own
    root of det(K(f) - w^2 M) = 0). Each mode's shape is mass-normalised; its damping is
    the modal strain-energy average with the element stiffnesses at its own frequency.
    Rigid-body modes keep their static solution.
    """
    from ..errors import ConvergenceError
    M = assembly.M
    K0 = assembly.stiffness_at(0.0)
    w2, Phi0 = scipy.linalg.eigh(K0, M)
    w2 = np.clip(np.where(np.abs(w2) < 1e-12 * max(np.max(np.abs(w2)), 1.0), 0.0, w2), 0, None)
    f0 = np.sqrt(w2) / (2 * np.pi)
    rigid = f0 < RIGID_BODY_HZ
    n = len(f0)
    f = f0.copy()
    Phi = Phi0.copy()
    for r in np.flatnonzero(~rigid):
        fr, phi = f0[r], Phi0[:, r]
        for _ in range(DYNAMIC_MAX_ITER):
            w2r, V = scipy.linalg.eigh(assembly.stiffness_at(fr), M)
            j = int(np.argmax(np.abs(V.T @ M @ phi)))
            f_new = float(np.sqrt(max(w2r[j], 0.0)) / (2 * np.pi))
            phi = V[:, j] * np.sign(V[:, j] @ M @ phi or 1.0)
            done = abs(f_new - fr) <= DYNAMIC_TOL_REL * max(fr, 1.0)
            fr = f_new
            if done:
                break
        else:
            raise ConvergenceError(f"mode {r + 1} of the frequency-dependent stage did not "
                                   f"converge in {DYNAMIC_MAX_ITER} iterations "
                                   f"(last {fr:.6g} Hz)")
        f[r], Phi[:, r] = fr, phi
    zeta = np.zeros(n)
    for r in np.flatnonzero(~rigid):
        num = den = 0.0
        for e in assembly.elements:
            scale = 1.0 if e.dynamic is None else float(e.dynamic.ratio_at(f[r]))
            u = scale * float(Phi[:, r] @ e.K @ Phi[:, r])
            num += e.damping_ratio * u
            den += u
        zeta[r] = num / den if den > 0 else 0.0
    ke = kinetic_energy_shares(M, Phi)
    labels = tuple(label_from_energy(assembly, ke[:, r]) for r in range(n))
    order = np.argsort(f, kind="stable")
    return Modes(assembly, f[order], zeta[order], Phi[:, order], ke[:, order],
                 tuple(labels[i] for i in order), rigid[order])


def kinetic_energy_shares(M: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Kinetic-energy split of real shapes over the coordinates (module docstring):
    ``e_i = phi_i (M phi)_i / phi^T M phi``, per column of ``shapes`` (n_dof x n); each
    column sums to 1. ``M`` in the stage's DOF units (kg, kg m, kg m^2)."""
    Phi = np.asarray(shapes, float)
    ke = Phi * (np.asarray(M, float) @ Phi)
    return ke / ke.sum(axis=0, keepdims=True)


def label_from_energy(assembly: Assembly, ke: np.ndarray) -> ModeLabel:
    """The label of a shape from its kinetic-energy shares ``ke`` (n_dof,), by the rule of
    docs/modal-labels.md: dominant body, its dominant coordinate, mixed when the runner-up
    holds at least MIXED_RATIO of it. The model's modes and the survey's measured shapes
    (`hammerlab.survey.shapes`) are labelled by this one function."""
    stage = assembly.stage
    per_body = ke.reshape(len(stage.bodies), 6)
    b = int(np.argmax(per_body.sum(axis=1)))
    shares = per_body[b]
    order = np.argsort(shares)[::-1]
    top, second = int(order[0]), int(order[1])
    body = stage.bodies[b]
    mixed = shares[second] >= MIXED_RATIO * shares[top]
    total = float(shares.sum())
    own = tuple(float(v) / total for v in shares) if total > 0 else (0.0,) * 6
    return ModeLabel(body.name, body.label, DOF_NAMES[top], float(shares[top]),
                     float(per_body[b].sum()), DOF_NAMES[second], float(shares[second]),
                     bool(mixed), own)


KINDS = ("receptance", "mobility", "accelerance")
KIND_UNITS = {"receptance": "m/N", "mobility": "(m/s)/N", "accelerance": "(m/s^2)/N"}


def frf(m: Modes, response_row: np.ndarray, excitation_row: np.ndarray, frequency_hz,
        kind: str = "accelerance") -> np.ndarray:
    """Analytic FRF of the damped model between two coordinate rows (see `Assembly.point_row`).

    H(w) = sum_r (c_p phi_r)(c_q phi_r) / (w_r^2 - w^2 + 2 i zeta_r w_r w), times (i w) for
    mobility and -w^2 for accelerance. Rigid-body modes give the mass line.
    """
    if kind not in KINDS:
        raise ValueError(f"{kind=} must be one of {KINDS}")
    if m.assembly.is_dynamic:
        return direct_frf(m, response_row, excitation_row, frequency_hz, kind)
    w = 2 * np.pi * np.asarray(frequency_hz, float)
    a = response_row @ m.shapes
    b = excitation_row @ m.shapes
    wr = m.omega
    z = m.damping_ratio
    with np.errstate(divide="ignore", invalid="ignore"):
        den = wr[None, :] ** 2 - w[:, None] ** 2 + 2j * z[None, :] * wr[None, :] * w[:, None]
        if kind == "accelerance":
            # -w^2 / den per mode; a rigid-body mode's is 1 at every line, 0 Hz included
            # (its mass line), where the product would be 0 / 0
            factor = -(w ** 2)[:, None] / den
            factor = np.where(np.asarray(m.rigid, bool)[None, :], 1.0, factor)
            return ((a * b)[None, :] * factor).sum(axis=1)
        H = (a * b)[None, :] / den
    H = H.sum(axis=1)
    if kind == "mobility":
        H = 1j * w * H
    return H


def direct_frf(m: Modes, response_rows: np.ndarray, excitation_rows: np.ndarray, frequency_hz,
               kind: str = "accelerance", *, exp_window_tau_s=None) -> np.ndarray:
    """The FRF by a direct solve at every line, H = c_out (K(f) + s^2 M + s C)^-1 c_in^T
    (receptance; times s mobility, times s^2 accelerance) at s = i w, with K(f) the
    stiffness at each line (frequency-dependent bearings) and C the modes' equivalent
    viscous damping (`Modes.damping_matrix`). Rows (n_dof) or (k, n_dof) each; the result
    is (lines,), or (n_out, n_in, lines) for 2-D rows.

    ``exp_window_tau_s``: what an exponential window of that time constant shows, the same
    at ``s = i w + 1/tau`` (every pole shifted by ``-1/tau``); K(f) is known on the real
    axis only and is taken at the line's own frequency (an error second order in
    ``1/(tau w)``)."""
    f = np.asarray(frequency_hz, float)
    w = 2 * np.pi * f
    s = 1j * w + (1.0 / float(exp_window_tau_s) if exp_window_tau_s else 0.0)
    out = np.atleast_2d(np.asarray(response_rows, float))
    inn = np.atleast_2d(np.asarray(excitation_rows, float))
    asm = m.assembly
    C = m.damping_matrix()
    H = np.zeros((out.shape[0], inn.shape[0], f.size), complex)
    # a stage with rigid-body modes (open-loop travel axes) is singular at s = 0: there the
    # accelerance is its limit, the rigid modes' mass line, and the other kinds diverge
    dc = (s == 0.0) & bool(np.any(m.rigid))
    live = ~dc
    if np.any(live):
        sl = s[live]
        A = (asm.stiffness_at(f[live]) + (sl * sl)[:, None, None] * asm.M[None]
             + sl[:, None, None] * C[None])
        X = np.linalg.solve(A, np.broadcast_to(inn.T, (sl.size,) + inn.T.shape))  # (L, dof, in)
        H[:, :, live] = np.einsum("od,ldi->oil", out, X)
    if kind == "mobility":
        H = s * H
    elif kind == "accelerance":
        H = (s * s) * H
    if np.any(dc):
        if kind == "accelerance":
            phi = m.shapes[:, m.rigid]
            H[:, :, dc] = ((out @ phi) @ (inn @ phi).T)[:, :, None]
        else:
            H[:, :, dc] = np.inf
    if np.ndim(response_rows) == 1 and np.ndim(excitation_rows) == 1:
        return H[0, 0]
    return H


def accelerance_pole_residue(m: Modes, out_rows: np.ndarray, in_rows: np.ndarray) -> PoleResidue:
    """The accelerance of `frf` ((m/s^2)/N between coordinate rows) in pole-residue form,
    the realisation the exact time-domain engine (`hammerlab.poleres`) cascades.

    Mode r contributes A_r s^2 / (s^2 + 2 zeta w s + w^2) = A_r - A_r (2 zeta w s + w^2) /
    ((s - l1)(s - l2)), with modal constant A_r = (c_out phi_r)(c_in phi_r); rigid-body
    modes give only the direct (mass-line) term. An overdamped mode (zeta >= 1) has two
    real poles. ``out_rows`` (..., n_dof), ``in_rows`` (k, n_dof): channels (..., k).
    """
    a = out_rows @ m.shapes                       # (..., n_modes)
    b = in_rows @ m.shapes                        # (k, n_modes)
    A = a[..., None, :] * b                       # (..., k, n_modes)
    direct = A.sum(axis=-1)
    poles, res = [], []
    for r in range(m.n_modes):
        if m.rigid[r]:
            continue
        w, z = m.omega[r], m.damping_ratio[r]
        if z < 1.0:
            wd = w * np.sqrt(1.0 - z * z)
            l1, l2 = complex(-z * w, wd), complex(-z * w, -wd)
        else:
            q = w * np.sqrt(z * z - 1.0)
            l1, l2 = complex(-z * w + q, 0.0), complex(-z * w - q, 0.0)
        for la, lb in ((l1, l2), (l2, l1)):
            poles.append(la)
            res.append(-A[..., r] * (2 * z * w * la + w * w) / (la - lb))
    return PoleResidue(np.array(poles), np.stack(res, axis=-1), direct)


def point_frf(m: Modes, response_point: str, response_dir, excitation_point: str,
              excitation_dir, frequency_hz, kind: str = "accelerance") -> np.ndarray:
    """`frf` between two named points and directions of the stage."""
    a = m.assembly
    return frf(m, a.point_row(response_point, response_dir),
               a.point_row(excitation_point, excitation_dir), frequency_hz, kind)
