"""Stability of poles over model orders: the classification a stabilization diagram shows.

Each pole of order ``q`` is compared with the pole of order ``q - 1`` nearest to it in
frequency (Peeters et al. 2004, sec. 4; Simcenter Testlab's PolyMAX criteria and
defaults):

* ``NEW`` (Testlab's "o"): no pole of the previous order within the frequency criterion;
* ``FREQUENCY`` ("f"): ``|f_q - f_(q-1)| / f_q <= frequency_tol`` (default 1 %);
* ``DAMPING`` ("d"): and ``|zeta_q - zeta_(q-1)| / zeta_q <= damping_tol`` (default 5 %);
* ``VECTOR`` ("s", stable in all): and ``1 - MAC(l_q, l_(q-1)) <= vector_tol`` (default
  2 %) on the participation factors ``l``. With one reference the participation factor is a
  scalar and the vector criterion always holds.

These thresholds are what the diagram displays; the automatic selection
(`hammerlab.identification.selection`) does not use them.

`pole_distance` is the dimensionless distance the selection clusters with (Reynders,
Houbrechts & De Roeck 2012, eq. (8)): ``|lambda_i - lambda_j| / max(|lambda_i|, |lambda_j|)
+ 1 - MAC(l_i, l_j)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly
from ..modal_metrics import mac
from .classes import DAMPING, FREQUENCY, NEW, STABILITY_NAMES, VECTOR
from .polymax import pole_to_modal

__all__ = ["NEW", "FREQUENCY", "DAMPING", "VECTOR", "STABILITY_NAMES", "Stability",
           "classify", "mac", "pole_distance", "nearest_neighbour_distance",
           "FREQUENCY_TOL", "DAMPING_TOL", "VECTOR_TOL"]

FREQUENCY_TOL = 0.01     # Testlab default, relative
DAMPING_TOL = 0.05       # Testlab default, relative
VECTOR_TOL = 0.02        # Testlab default, 1 - MAC


@dataclass(frozen=True)
class Stability:
    """Stability class of every pole (see the module doc), with the criteria used."""

    code: np.ndarray            # (n_poles,) int: NEW, FREQUENCY, DAMPING or VECTOR
    frequency_tol: float
    damping_tol: float
    vector_tol: float

    def __post_init__(self):
        object.__setattr__(self, "code", readonly(self.code))


def pole_distance(lam_a, part_a, lam_b, part_b) -> np.ndarray:
    """Reynders et al. (2012) distance between poles (rad/s) with participation vectors.

    Broadcasts: ``lam_a`` (...), ``part_a`` (..., n_ref), etc.
    """
    lam_a = np.asarray(lam_a, dtype=complex)
    lam_b = np.asarray(lam_b, dtype=complex)
    rel = np.abs(lam_a - lam_b) / np.maximum(np.abs(lam_a), np.abs(lam_b))
    return rel + 1.0 - mac(part_a, part_b)


def classify(order, pole_rad_s, participation, *, frequency_tol: float = FREQUENCY_TOL,
             damping_tol: float = DAMPING_TOL, vector_tol: float = VECTOR_TOL) -> Stability:
    """Stability class of each pole against the previous order (module doc).

    Parameters
    ----------
    order:
        Model order of each pole, (n_poles,) int.
    pole_rad_s:
        Poles, rad/s, (n_poles,) complex.
    participation:
        Participation factors, (n_poles, n_ref) complex.
    frequency_tol, damping_tol, vector_tol:
        Relative frequency change, relative damping change and ``1 - MAC``.

    Returns
    -------
    Stability
    """
    order = np.asarray(order)
    lam = np.asarray(pole_rad_s, dtype=complex)
    part = np.asarray(participation, dtype=complex)
    if lam.shape != order.shape or part.shape[0] != lam.size:
        raise ValueError(f"order {order.shape}, poles {lam.shape} and participation "
                         f"{part.shape} do not match")
    for name, v in (("frequency_tol", frequency_tol), ("damping_tol", damping_tol),
                    ("vector_tol", vector_tol)):
        if not v > 0:
            raise ValueError(f"{name}={v!r} must be > 0")
    fn, zeta = pole_to_modal(lam)
    code = np.full(lam.size, NEW, dtype=int)
    orders = np.unique(order)
    for q_prev, q in zip(orders[:-1], orders[1:]):
        cur = np.flatnonzero(order == q)
        prev = np.flatnonzero(order == q_prev)
        if prev.size == 0 or cur.size == 0:
            continue
        j = prev[np.argmin(np.abs(fn[cur][:, None] - fn[prev][None, :]), axis=1)]
        df = np.abs(fn[cur] - fn[j]) / fn[cur]
        with np.errstate(invalid="ignore", divide="ignore"):
            dz = np.abs(zeta[cur] - zeta[j]) / np.abs(zeta[cur])
        dv = 1.0 - mac(part[cur], part[j])
        ok_f = df <= frequency_tol
        ok_d = ok_f & (dz <= damping_tol)
        ok_v = ok_d & (dv <= vector_tol)
        code[cur] = np.where(ok_v, VECTOR, np.where(ok_d, DAMPING,
                                                    np.where(ok_f, FREQUENCY, NEW)))
    return Stability(code=code, frequency_tol=float(frequency_tol),
                     damping_tol=float(damping_tol), vector_tol=float(vector_tol))


def nearest_neighbour_distance(order, pole_rad_s, participation) -> np.ndarray:
    """Distance (`pole_distance`) of each pole to the nearest pole of an adjacent order.

    Both the previous and the next computed order are searched; a pole with no adjacent
    order gets ``inf``.
    """
    order = np.asarray(order)
    lam = np.asarray(pole_rad_s, dtype=complex)
    part = np.asarray(participation, dtype=complex)
    out = np.full(lam.size, np.inf)
    orders = np.unique(order)
    idx = {q: np.flatnonzero(order == q) for q in orders}
    for k, q in enumerate(orders):
        cur = idx[q]
        for nb in (k - 1, k + 1):
            if 0 <= nb < orders.size and idx[orders[nb]].size:
                other = idx[orders[nb]]
                d = pole_distance(lam[cur][:, None], part[cur][:, None, :],
                                  lam[other][None, :], part[other][None, :, :])
                out[cur] = np.minimum(out[cur], d.min(axis=1))
    return out
