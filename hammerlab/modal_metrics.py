"""Indicators of mode shapes: MAC, mass-weighted MAC, MPC, MPD and complexity.

The one home of these formulas; the identification, the survey, the matching of modes to
the paper's table and the calibration all call them.

Correlation of two shapes ``a``, ``b`` (complex, over the same DOFs):

* **MAC**, modal assurance criterion (Allemang & Brown 1982; Allemang 2003, "The modal
  assurance criterion - twenty years of use and abuse", Sound and Vibration 37(8)):
  ``|a^H b|^2 / ((a^H a)(b^H b))``, 0 (orthogonal) to 1 (one a complex multiple of the
  other). Zero vectors give 0.
* **mass-weighted MAC** of real shapes with the mass matrix ``M``:
  ``(a^T M b)^2 / ((a^T M a)(b^T M b))``, the squared cosine of the angle between the shapes
  in the kinetic-energy inner product (1 on the diagonal for mass-normalised modes of one
  model, 0 between two of its modes).

Indicators of one shape ``psi`` (over its components, e.g. the outputs):

* **MPC**, modal phase collinearity (Pappa, Elliott & Schenk 1993, "Consistent-mode
  indicator for the eigensystem realization algorithm", J. Guidance, Control and Dynamics
  16(5)): with the 2 x 2 scatter matrix of ``[Re psi, Im psi]`` (not centred) and its
  eigenvalues ``e1 >= e2``, ``MPC = ((e1 - e2) / (e1 + e2))^2``: 1 for a real (monophase)
  shape of any overall phase, 0 when the scatter is isotropic (phases spread evenly, as
  ``[1, i]``). A zero shape gives 1.
* **MPD**, mean phase deviation (Reynders, Houbrechts & De Roeck 2012, "Fully automated
  (operational) modal analysis", Mech. Syst. Signal Process. 29, eq. (6)), degrees: the
  ``|psi_o|``-weighted mean angle between each component and the best straight line
  through the shape in the complex plane (the principal axis of the scatter), 0 for a real
  shape, at most 90. A zero shape gives 0.
* **complexity**: the share of the shape's energy in quadrature with that line,
  ``sum |Im(psi e^-i theta)|^2 / sum |psi|^2``, 0 (real) to 0.5 (isotropic). A zero shape
  gives 0.

With one component MPC, MPD and complexity are trivially 1, 0 and 0.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mac", "mac_matrix", "mass_mac", "mpc", "mpd_deg", "complexity"]


def mac(a, b, *, zero: float = 0.0) -> np.ndarray:
    """MAC ``|a^H b|^2 / ((a^H a)(b^H b))`` of shapes along the last axis (module doc).

    ``a`` and ``b`` (..., n_dof), complex or real, broadcast against each other; the result
    has the broadcast leading shape. A zero vector gives ``zero``. Over the lines of two
    FRFs the same formula is their correlation (`identification.synthesis.correlation`).
    """
    a = np.asarray(a, dtype=complex)
    b = np.asarray(b, dtype=complex)
    num = np.abs(np.sum(np.conj(a) * b, axis=-1)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=-1) * np.sum(np.abs(b) ** 2, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), zero)


def mac_matrix(a, b) -> np.ndarray:
    """MAC of every column of ``a`` (n_dof, ma) with every column of ``b`` (n_dof, mb):
    (ma, mb). A 1-D ``a`` or ``b`` is one column."""
    a = np.asarray(a)
    b = np.asarray(b)
    a = a[:, None] if a.ndim == 1 else a
    b = b[:, None] if b.ndim == 1 else b
    return mac(a.T[:, None, :], b.T[None, :, :])


def mass_mac(phi_a, phi_b, M) -> np.ndarray:
    """Mass-weighted MAC of every column of ``phi_a`` (n_dof, ma) with every column of
    ``phi_b`` (n_dof, mb), real shapes, mass matrix ``M`` (n_dof, n_dof): (ma, mb)."""
    phi_a, phi_b, M = np.asarray(phi_a), np.asarray(phi_b), np.asarray(M)
    num = (phi_a.T @ M @ phi_b) ** 2
    da = np.einsum("ir,ij,jr->r", phi_a, M, phi_a)
    db = np.einsum("ir,ij,jr->r", phi_b, M, phi_b)
    return num / np.outer(da, db)


def _scatter(psi):
    """The shape as a complex vector, and the 2 x 2 scatter of its real and imaginary
    parts, ``[[Re.Re, Re.Im], [Re.Im, Im.Im]]``."""
    psi = np.asarray(psi, dtype=complex).ravel()
    a, b = psi.real, psi.imag
    return psi, np.array([[a @ a, a @ b], [a @ b, b @ b]])


def _principal_angle(C) -> float:
    """Angle (rad) of the principal axis of the scatter ``C``: the best straight line
    through the components in the complex plane."""
    return 0.5 * float(np.arctan2(2 * C[0, 1], C[0, 0] - C[1, 1]))


def mpc(psi) -> float:
    """Modal phase collinearity of a shape (module doc), 0..1."""
    _, C = _scatter(psi)
    e = np.linalg.eigvalsh(C)
    tot = e.sum()
    return float(((e[1] - e[0]) / tot) ** 2) if tot > 0 else 1.0


def mpd_deg(psi) -> float:
    """Mean phase deviation of a shape from its principal line (module doc), degrees."""
    psi, C = _scatter(psi)
    mag = np.abs(psi)
    if not mag.sum() > 0:
        return 0.0
    theta = _principal_angle(C)
    dev = np.arccos(np.clip(np.abs(np.cos(np.angle(psi) - theta)), 0.0, 1.0))
    return float(np.degrees(np.sum(mag * dev) / mag.sum()))


def complexity(psi) -> float:
    """Energy share of the shape in quadrature with its principal line (module doc), 0..0.5."""
    psi, C = _scatter(psi)
    tot = float(np.sum(np.abs(psi) ** 2))
    if not tot > 0:
        return 0.0
    rot = psi * np.exp(-1j * _principal_angle(C))
    return float(np.sum(rot.imag ** 2) / tot)
