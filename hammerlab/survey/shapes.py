"""Measured mode shapes: each body's rigid motion fitted to its points, the shape's label
by the model's kinetic-energy rule, MAC and AutoMAC, pairing with the model's modes, the
table rows, and which model modes a survey can see.

Rigid fit. A mode's shape ``psi`` at the measured DOFs (complex, any scale) is first
turned real: rotated by the angle ``theta = arg(sum psi^2) / 2`` that puts it on its
best straight line in the complex plane (the line MPC measures collinearity against),
then its real part is kept. Per body, the rows ``A`` of its measured DOFs
(`geometry.dof_rows`: ``d^T [I, -[p - c]x]``) give the six coordinates of the body's
reference point by least squares, ``q = A^+ psi``, with the pseudo-inverse truncated to
the directions `geometry.observability` counts as observed (an unobserved motion, the
air-foot's z under a roving hammer, is set to 0). The fit residual
``|psi - A q| / |psi|`` per body says where a body is not rigid or a point is wrong; it
is NaN where the body has no redundant DOF (``n_dofs <= rank``).

Label. The 24 fitted coordinates ``q`` get the model's label rule, with the model's mass
matrix: `structure.modal.kinetic_energy_shares` and `structure.modal.label_from_energy`
(docs/modal-labels.md), the functions that label the model's own modes.

Correlation. MAC ``|a^H b|^2 / (|a|^2 |b|^2)`` (`modal_metrics.mac_matrix`)
over the measured DOFs, test against model (the model's shapes at the same DOFs) and test
against test (AutoMAC). Test modes are paired one-to-one with model modes by a Hungarian
assignment on ``(1 - MAC) + |f_test - f_model| / f_model``, pairs with MAC below
PAIR_MAC_MIN or further apart than PAIR_REL_MAX left unpaired.

Visibility. A model mode is *visible* in a survey when at least one of its noise-free
FRFs (the model's analytic accelerance between the survey's response and excitation
rows) has a peak within VISIBLE_WINDOW of the mode's frequency whose prominence is at
least VISIBLE_PROMINENCE_DB (the 3 dB peak criterion of the paper's tests,
`calibration.visibility`, `processing.prominence_db`), and the mode's own modal term
lifts that FRF at its natural frequency by at least VISIBLE_LIFT_DB,
``20 log10(|H| / |H - H_r|) >= 3 dB``: the peak is the mode's own, not a neighbour's
bump beside an antiresonance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly
from ..identification.prominence import find_peaks_prominence
from ..modal_metrics import mac_matrix
from ..structure.modal import Modes, frf, kinetic_energy_shares, label_from_energy
from ..structure.model import Stage
from .geometry import OBSERVABLE_MIN, body_block, dof_rows, radius_of_gyration_m

__all__ = ["PAIR_MAC_MIN", "PAIR_REL_MAX", "VISIBLE_PROMINENCE_DB", "VISIBLE_WINDOW",
           "VISIBLE_GRID_HZ", "VISIBLE_LIFT_DB", "RigidFit", "real_shape", "rigid_fit",
           "measured_labels", "mac_matrix", "pair_modes", "visible_modes"]

#: a test mode and a model mode are partners only when their MAC is at least this...
PAIR_MAC_MIN = 0.5
#: ... and their frequencies within this fraction of the model's
PAIR_REL_MAX = 0.2
#: visibility: a peak of this prominence (dB) within this fraction of the mode's frequency
VISIBLE_PROMINENCE_DB = 3.0
VISIBLE_WINDOW = 0.02
#: ... in an FRF where the mode's own term lifts |H| at its frequency by this much, dB
VISIBLE_LIFT_DB = 3.0
VISIBLE_GRID_HZ = 0.25


@dataclass(frozen=True)
class RigidFit:
    """Rigid-body fit of every mode's measured shape (module doc).

    Attributes
    ----------
    q:
        Fitted coordinates of the bodies' reference points, (n_dof, n_modes) real: m and
        rad per unit of the real shape (DOF order of the stage, `Stage.dof_labels`).
    residual:
        ``|psi_b - A_b q_b| / |psi_b|`` per body and mode, (n_bodies, n_modes); NaN where
        the body has no redundant DOF.
    rank:
        Observed rigid motions per body (of 6), (n_bodies,).
    n_dofs:
        Measured DOFs per body, (n_bodies,).
    real_shapes:
        The measured shapes turned real (module doc), (n_out, n_modes).
    """

    q: np.ndarray
    residual: np.ndarray
    rank: np.ndarray
    n_dofs: np.ndarray
    real_shapes: np.ndarray

    def __post_init__(self):
        for name in ("q", "residual", "rank", "n_dofs", "real_shapes"):
            object.__setattr__(self, name, readonly(np.asarray(getattr(self, name))))


def real_shape(psi) -> np.ndarray:
    """A complex shape (n,) turned real (module doc): rotated onto its best line in the
    complex plane, real part kept, largest component positive."""
    psi = np.asarray(psi, complex)
    s = np.sum(psi * psi)
    theta = 0.5 * np.angle(s) if abs(s) > 0 else 0.0
    r = (psi * np.exp(-1j * theta)).real
    k = int(np.argmax(np.abs(r))) if r.size else 0
    return r if r.size == 0 or r[k] >= 0 else -r


def _truncated_pinv(A: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, int]:
    """``A^+`` through the SVD of ``A diag(scale)``, keeping the singular values of at
    least OBSERVABLE_MIN; and how many were kept."""
    if A.shape[0] == 0:
        return np.zeros((A.shape[1], 0)), 0
    As = A * scale[None, :]
    u, s, vt = np.linalg.svd(As, full_matrices=False)
    keep = s >= OBSERVABLE_MIN
    inv = (vt[keep].T / s[keep]) @ u[:, keep].T
    return scale[:, None] * inv, int(keep.sum())


def rigid_fit(stage: Stage, dofs, shapes) -> RigidFit:
    """Fit each body's rigid motion to every mode's measured shape (module doc).

    Parameters
    ----------
    stage:
        The stage the DOFs are on (its geometry points among its named points).
    dofs:
        ``(point, unit direction)`` of each measured DOF, (n_out,).
    shapes:
        Measured shapes at the DOFs, (n_out, n_modes) complex (any scale per mode).
    """
    shapes = np.asarray(shapes, complex).reshape(len(dofs), -1)
    real = np.stack([real_shape(shapes[:, r]) for r in range(shapes.shape[1])], axis=1) \
        if shapes.shape[1] else np.zeros((len(dofs), 0))
    rows = dof_rows(stage, dofs)
    body_of = np.array([stage.body_index(stage.points[p].body) for p, _ in dofs])
    nb = len(stage.bodies)
    q = np.zeros((stage.n_dof, real.shape[1]))
    resid = np.full((nb, real.shape[1]), np.nan)
    ranks, counts = np.zeros(nb, int), np.zeros(nb, int)
    for i, b in enumerate(stage.bodies):
        mine = np.flatnonzero(body_of == i)
        counts[i] = mine.size
        L = radius_of_gyration_m(stage, b.name)
        A = body_block(stage, b.name, rows[mine])
        pinv, ranks[i] = _truncated_pinv(A, np.array([1, 1, 1, 1 / L, 1 / L, 1 / L]))
        if mine.size == 0:
            continue
        qb = pinv @ real[mine]
        q[6 * i:6 * i + 6] = qb
        if mine.size > ranks[i]:
            norm = np.linalg.norm(real[mine], axis=0)
            err = np.linalg.norm(real[mine] - A @ qb, axis=0)
            with np.errstate(invalid="ignore", divide="ignore"):
                resid[i] = np.where(norm > 0, err / norm, np.nan)
    return RigidFit(q, resid, ranks, counts, real)


def measured_labels(modes: Modes, q) -> tuple:
    """The model's label (`structure.modal.label_from_energy`) of each fitted rigid motion
    ``q`` (n_dof, n_modes), with the model's mass matrix."""
    q = np.asarray(q, float)
    if q.shape[1] == 0:
        return ()
    ke = kinetic_energy_shares(modes.assembly.M, q)
    return tuple(label_from_energy(modes.assembly, ke[:, r]) for r in range(q.shape[1]))


def pair_modes(test_hz, model_hz, mac_tm) -> list:
    """One-to-one pairs ``(test index, model index)`` by MAC and frequency (module doc);
    ``mac_tm`` (n_test, n_model)."""
    test_hz = np.asarray(test_hz, float)
    model_hz = np.asarray(model_hz, float)
    if test_hz.size == 0 or model_hz.size == 0:
        return []
    rel = np.abs(test_hz[:, None] - model_hz[None, :]) / model_hz[None, :]
    cost = (1.0 - mac_tm) + rel
    ok = (mac_tm >= PAIR_MAC_MIN) & (rel <= PAIR_REL_MAX)
    big = 1e6
    from scipy.optimize import linear_sum_assignment
    r, c = linear_sum_assignment(np.where(ok, cost, big))
    return sorted((int(i), int(j)) for i, j in zip(r, c) if ok[i, j])


def _single_mode(modes: Modes, r: int) -> Modes:
    """The modes object holding mode ``r`` alone (its own term of `structure.modal.frf`)."""
    from dataclasses import replace
    k = [r]
    return replace(modes, frequency_hz=modes.frequency_hz[k],
                   damping_ratio=modes.damping_ratio[k], shapes=modes.shapes[:, k],
                   kinetic_energy=modes.kinetic_energy[:, k], labels=(modes.labels[r],),
                   rigid=modes.rigid[k])


def visible_modes(modes: Modes, out_rows, in_rows, candidates) -> dict:
    """``{model mode index: prominence (dB)}`` of the ``candidates`` visible in at least
    one FRF between ``out_rows`` (n_out, n_dof) and ``in_rows`` (n_in, n_dof) (module doc):
    a peak of VISIBLE_PROMINENCE_DB within VISIBLE_WINDOW of the mode's frequency, in an
    FRF where the mode's own term lifts |H| at its frequency by VISIBLE_LIFT_DB (the peak
    is the mode's, not a neighbour's bump beside an antiresonance). The structure's own
    accelerance (`structure.modal.frf`), noise-free."""
    f = np.asarray([modes.frequency_hz[i] for i in candidates], float)
    if f.size == 0:
        return {}
    grid = np.arange(max(VISIBLE_GRID_HZ, 0.8 * f.min()), 1.1 * f.max(), VISIBLE_GRID_HZ)
    own = {i: _single_mode(modes, i) for i in candidates}
    best = {i: -np.inf for i in candidates}
    for o in np.atleast_2d(out_rows):
        for e in np.atleast_2d(in_rows):
            db = 20 * np.log10(np.abs(frf(modes, o, e, grid)) + 1e-300)
            pk, prom = find_peaks_prominence(db, VISIBLE_PROMINENCE_DB)
            for i, fi in zip(candidates, f):
                near = np.abs(grid[pk] - fi) <= VISIBLE_WINDOW * fi
                if not np.any(near):
                    continue
                h = frf(modes, o, e, [fi])[0]
                rest = h - frf(own[i], o, e, [fi])[0]
                lift = 20 * np.log10(abs(h) / max(abs(rest), 1e-300))
                if lift >= VISIBLE_LIFT_DB:
                    best[i] = max(best[i], float(np.max(prom[near])))
    return {i: p for i, p in best.items() if p >= VISIBLE_PROMINENCE_DB}
