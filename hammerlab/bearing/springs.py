"""Check of the sliding-spring method: the film's 3x3 stiffness against its springs.

Bao & Mao (2016) replace each bearing film by "sliding springs": normal stiffness only,
at a few points (12 on the air-foot ring, one per coarse pad; their eq. (1)). Springs
k_i at in-plane positions (x_i, y_i) from a reference point give, for the slider motion
q = (h, theta_x, theta_y) of `tilt` (gap h1 = h + theta_x y - theta_y x),

    K_springs = sum_i k_i g_i g_i^T,   g_i = (1, y_i, -x_i),                     (S1)

i.e. normal stiffness sum k_i, tilt stiffnesses sum k_i y_i^2 (about x) and sum k_i x_i^2
(about y), couplings sum k_i y_i, -sum k_i x_i, -sum k_i x_i y_i. The film's own
K = -dQ/dq (`tilt`, `dynamic`) is compared with (S1) term by term.

Layouts that reproduce the film (same normal stiffness and the same two tilt
stiffnesses, no couplings for a symmetric bearing):

- a ring of n >= 3 equal springs of radius R: tilt = K_zz R^2 / 2 about any axis, so
  R_eq = sqrt(2 K_tt / K_zz);
- four equal springs K_zz / 4 at (+-a_x, +-a_y): a_x = sqrt(K_yy / K_zz),
  a_y = sqrt(K_xx / K_zz) (K_xx, K_yy the tilt stiffnesses about x and y); one spring
  at the pad centre has no tilt stiffness at all.

The stage's springs are read from a `hammerlab.structure` Stage object (duck-typed: its
``bearings`` of sliding springs and ``pose_axes``), without importing the structure
package. All values SI.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..arrays import readonly


def spring_matrix(positions_xy_m, stiffness_n_per_m) -> np.ndarray:
    """3x3 stiffness (S1) of normal springs at in-plane positions (n, 2) from the reference.

    ``stiffness_n_per_m`` is one value per spring or a scalar. Rows/columns
    (h, theta_x, theta_y); units N/m, N/rad, N m/m, N m/rad.
    """
    xy = np.atleast_2d(np.asarray(positions_xy_m, dtype=float))
    k = np.broadcast_to(np.asarray(stiffness_n_per_m, dtype=float), (xy.shape[0],))
    G = np.stack([np.ones(xy.shape[0]), xy[:, 1], -xy[:, 0]], axis=1)
    return np.einsum("i,ij,ik->jk", k, G, G)


def equivalent_ring_radius_m(film_matrix) -> float:
    """Radius of a ring of n >= 3 equal springs with the film's tilt/normal ratio (m).

    Uses the mean of the two tilt stiffnesses (equal for an axisymmetric bearing).
    """
    K = np.asarray(film_matrix, dtype=float)
    return float(np.sqrt(2.0 * 0.5 * (K[1, 1] + K[2, 2]) / K[0, 0]))


def equivalent_four_springs_m(film_matrix) -> tuple[float, float]:
    """(a_x, a_y) of four equal springs K_zz / 4 at (+-a_x, +-a_y) matching the film (m)."""
    K = np.asarray(film_matrix, dtype=float)
    return float(np.sqrt(K[2, 2] / K[0, 0])), float(np.sqrt(K[1, 1] / K[0, 0]))


# -- the stage's springs --------------------------------------------------------------------
_AXES = np.eye(3)


def bearing_frame(normal, travel=None) -> np.ndarray:
    """(x, y, n) unit rows of a bearing's frame, right-handed (x cross y = n).

    ``travel``: the direction the slider travels along relative to the stator, which is
    the pad's x axis (its ``length_x``, "along the travel", in the bearing configs); when
    it is missing or not in the bearing's plane, x is the next global axis after the
    normal's (X -> Y -> Z -> X).
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    x = None
    if travel is not None:
        t = np.asarray(travel, dtype=float)
        t = t - (t @ n) * n
        if np.linalg.norm(t) > 1e-9:
            x = t / np.linalg.norm(t)
    if x is None:
        i = int(np.argmax(np.abs(n)))
        x = _AXES[(i + 1) % 3] - (_AXES[(i + 1) % 3] @ n) * n
        x = x / np.linalg.norm(x)
    y = np.cross(n, x)
    return np.stack([x, y, n])


@dataclass(frozen=True)
class SpringLayout:
    """The sliding springs the stage model uses for one physical bearing.

    ``positions_xy_m`` are in the bearing's frame (``frame`` rows x, y, n, global) from
    ``centroid_m`` (global, m, at pose zero).
    """

    kind: str
    pad: str
    names: tuple
    frame: np.ndarray
    centroid_m: np.ndarray
    positions_xy_m: np.ndarray
    stiffness_n_per_m: np.ndarray

    @property
    def matrix(self) -> np.ndarray:
        """(S1) about the centroid in the bearing's frame."""
        return spring_matrix(self.positions_xy_m, self.stiffness_n_per_m)

    @property
    def ring_radius_m(self) -> float:
        """Mean distance of the springs from their centroid (0 for one spring)."""
        return float(np.mean(np.linalg.norm(self.positions_xy_m, axis=1)))


def _travel_direction(stage, stator: str, slider: str):
    dirs = [np.asarray(ax.direction, float) for ax in stage.pose_axes
            if slider in ax.bodies and stator not in ax.bodies]
    return dirs[0] if len(dirs) == 1 else None


def stage_layouts(stage, kind: str, springs_per_bearing: int) -> list[SpringLayout]:
    """The stage's sliding springs of bearing ``kind``, grouped into physical bearings.

    Springs of one pad entry (named ``<pad>_<i>``) are taken ``springs_per_bearing`` at a
    time in their order (12 for the air-foot ring, 1 for a coarse pad). Raises
    ``ValueError`` if the stage has no bearing of that kind or a pad's spring count is not
    a multiple of ``springs_per_bearing``.
    """
    springs = [s for s in stage.bearings if s.kind == kind]
    if not springs:
        known = sorted({s.kind for s in stage.bearings})
        raise ValueError(f"the stage has no bearing '{kind}'; known: {', '.join(known)}")
    pads: dict[str, list] = {}
    for s in springs:
        pads.setdefault(re.sub(r"_\d+$", "", s.name), []).append(s)
    out = []
    for pad, group in pads.items():
        if len(group) % springs_per_bearing:
            raise ValueError(f"pad '{pad}' has {len(group)} springs, not a multiple of the "
                             f"bearing's {springs_per_bearing}")
        for i in range(0, len(group), springs_per_bearing):
            chunk = group[i:i + springs_per_bearing]
            frame = bearing_frame(chunk[0].normal,
                                  _travel_direction(stage, chunk[0].stator, chunk[0].slider))
            pts = np.array([s.at_m for s in chunk], float)
            c = pts.mean(axis=0)
            xy = (pts - c) @ frame[:2].T
            k = np.array([s.stiffness_n_per_m for s in chunk], float)
            out.append(SpringLayout(kind, pad, tuple(s.name for s in chunk), readonly(frame),
                                    readonly(c), readonly(xy), readonly(k)))
    return out


# -- the comparison -----------------------------------------------------------------------
@dataclass(frozen=True)
class PadGroupCheck:
    """A group of single-spring bearings (e.g. the 4 vertical pads of a guide).

    Tilt stiffness of the group about its centroid, in the first pad's frame (about x, y):
    from the stage's springs, from the film's normal stiffness at the same points, and the
    film's own tilt stiffness of the pads that the point springs leave out.
    """

    pad: str
    count: int
    springs_tilt_n_m_per_rad: np.ndarray      # (2,) stage springs (S1)
    film_points_tilt_n_m_per_rad: np.ndarray  # (2,) film normal stiffness at the points
    film_own_tilt_n_m_per_rad: np.ndarray     # (2,) sum of the pads' own film tilt

    @property
    def missing_share(self) -> np.ndarray:
        """Share of the group's film tilt stiffness that point springs miss (0..1)."""
        total = self.film_points_tilt_n_m_per_rad + self.film_own_tilt_n_m_per_rad
        return self.film_own_tilt_n_m_per_rad / total


@dataclass(frozen=True)
class SpringCheck:
    """The film's 3x3 stiffness at equilibrium against one bearing's sliding springs."""

    bearing: str
    stage_kind: str
    gap_m: float
    film_matrix: np.ndarray       # 3x3 about the bearing's centre, pad frame
    springs_matrix: np.ndarray    # 3x3 of the stage's springs about their centroid
    layout: SpringLayout
    groups: tuple                 # PadGroupCheck per pad entry (single-spring bearings)
    equivalent_ring_radius_m: float
    equivalent_four_springs_m: tuple

    @property
    def relative_error(self) -> np.ndarray:
        """(springs - film) / film of the three diagonal terms (normal, tilt x, tilt y)."""
        f, s = np.diag(self.film_matrix), np.diag(self.springs_matrix)
        return (s - f) / f

    @property
    def tilt_to_normal_ratio_m2(self) -> tuple[np.ndarray, np.ndarray]:
        """K_tt / K_zz (m^2) of film and springs: what the layout alone decides."""
        f, s = self.film_matrix, self.springs_matrix
        return (np.array([f[1, 1], f[2, 2]]) / f[0, 0],
                np.array([s[1, 1], s[2, 2]]) / s[0, 0])


def compare_springs(film_matrix, layouts: list[SpringLayout], bearing: str,
                    gap_m: float) -> SpringCheck:
    """Compare the film's 3x3 stiffness with the stage's springs of that bearing.

    ``film_matrix``: the film's static K about the bearing's centre in its pad frame
    (`dynamic.FilmDynamics.static_impedance`). ``layouts``: the stage's bearings of this
    type (`stage_layouts`); the first is compared, and single-spring bearings are also
    summarised per pad entry (their group tilt with and without the pads' own tilt).
    """
    K = np.asarray(film_matrix, dtype=float)
    lay = layouts[0]
    groups = []
    if len(lay.names) == 1:
        pads: dict[str, list] = {}
        for L in layouts:
            pads.setdefault(L.pad, []).append(L)
        for pad, group in pads.items():
            frame = group[0].frame
            pts = np.array([L.centroid_m for L in group])
            xy = (pts - pts.mean(axis=0)) @ frame[:2].T
            ks = np.array([L.stiffness_n_per_m[0] for L in group])
            S = spring_matrix(xy, ks)
            Fp = spring_matrix(xy, K[0, 0])
            groups.append(PadGroupCheck(pad, len(group), readonly([S[1, 1], S[2, 2]]),
                                        readonly([Fp[1, 1], Fp[2, 2]]),
                                        readonly(len(group) * np.array([K[1, 1], K[2, 2]]))))
    return SpringCheck(bearing, lay.kind, gap_m, readonly(K), readonly(lay.matrix), lay,
                       tuple(groups), equivalent_ring_radius_m(K),
                       equivalent_four_springs_m(K))


__all__ = ["spring_matrix", "equivalent_ring_radius_m", "equivalent_four_springs_m",
           "bearing_frame", "SpringLayout", "stage_layouts", "PadGroupCheck", "SpringCheck",
           "compare_springs"]
