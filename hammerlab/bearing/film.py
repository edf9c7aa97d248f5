"""Bearing performance from the film solution: load, flow, stiffness, equilibrium, damping.

Implements the procedure of Bao & Mao (2016): the film pressure is solved (the paper used
CFD, here `reynolds`), the load capacity integrated (eqs. (3) and (4)), the stiffness
differenced over a small gap change (eq. (5)) and the squeeze-film damping estimated
(eq. (6)). All values SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ConvergenceError
from .geometry import build_network, known_group_pressures
from .orifice import orifice_mass_flow, restrictor_area
from .reynolds import (FilmNetwork, annulus_squeeze_damping, film_coefficient,
                       solve_pockets, squeeze_damping, squeeze_number, unit_solution)


@dataclass(frozen=True)
class Gas:
    """Supply and ambient state of the gas (absolute pressures)."""

    ambient_pa: float = 101325.0
    supply_pa: float = 6e5
    viscosity_pa_s: float = 1.81e-5
    temperature_k: float = 293.15
    gas_constant_j_per_kg_k: float = 287.05
    gamma: float = 1.4


@dataclass(frozen=True)
class Restrictor:
    """The orifice of every feed."""

    orifice_diameter_m: float
    discharge_coefficient: float


@dataclass(frozen=True)
class Operating:
    """What the bearing carries and where it is evaluated."""

    supported_weight_n: float = 0.0
    preload_n: float = 0.0
    gaps_m: tuple = (5e-6, 10e-6, 15e-6)
    gap_step_m: float = 0.1e-6
    gap_search_m: tuple = (1e-6, 60e-6)
    frequencies_hz: tuple = (100.0, 1000.0)
    springs: int = 1
    tilt_rad: float = 10e-6           # finite tilt at which the restoring moment is given
    tilt_step_rad: float = 1e-6       # central-difference step of the tilt stiffness


#: 1 Hz to 2 kHz, 50 log-spaced lines: the band of the stage's modes and beyond
DEFAULT_DYNAMIC_FREQUENCIES_HZ = tuple(float(f) for f in np.geomspace(1.0, 2000.0, 50))


@dataclass(frozen=True)
class Dynamics:
    """Settings of the linearised unsteady film (`dynamic`).

    Attributes
    ----------
    frequencies_hz:
        Where ``hammerlab bearing --dynamic`` evaluates k(f) and c(f).
    feed_volume_m3:
        Gas volume per feed between the orifice and the pocket, beyond the pocket itself
        (a drilled feed hole below the orifice); 0 when the orifice opens into the pocket.
    polytropic_exponent:
        Exponent n of the pocket gas, p V^n = const during a vibration: 1 isothermal (the
        film's own assumption), 1.4 adiabatic (a large, fast-breathing pocket).
    """

    frequencies_hz: tuple = DEFAULT_DYNAMIC_FREQUENCIES_HZ
    feed_volume_m3: float = 0.0
    polytropic_exponent: float = 1.0


@dataclass(frozen=True)
class Bearing:
    """One bearing type: geometry, gas, restrictors and operating point."""

    name: str
    geometry: object
    gas: Gas
    restrictor: Restrictor
    operating: Operating = Operating()
    description: str = ""
    dynamics: Dynamics = Dynamics()

    @property
    def required_load_n(self) -> float:
        """Load the film must carry at equilibrium: supported weight plus preload."""
        return self.operating.supported_weight_n + self.operating.preload_n


@dataclass(frozen=True)
class FilmSolution:
    """The film at one gap."""

    gap_m: float
    pressure_pa: np.ndarray           # absolute, every cell of the network
    pocket_pressure_pa: np.ndarray    # one per pocket of the network
    load_n: float                     # whole bearing, eqs. (3)/(4)
    mass_flow_kg_per_s: float         # whole bearing, supply flow
    residual: float                   # relative flow imbalance of the pocket balance
    network: FilmNetwork
    ambient_pa: float = 101325.0


class FilmSolver:
    """Film of one bearing, factorised once; `solve(gap)` is then a small flow balance.

    The p^2 equation of a parallel film scales with h^3 as a whole, so one unit solution
    (per group pressure) serves every gap exactly.
    """

    def __init__(self, bearing: Bearing, network: FilmNetwork | None = None):
        self.bearing = bearing
        # a network may be given, e.g. the whole air-foot ring instead of one sector
        self.network = build_network(bearing.geometry) if network is None else network
        self.unit = unit_solution(self.network)
        net = self.network
        self._known = known_group_pressures(bearing.geometry, bearing.gas.ambient_pa)
        self._pockets = np.array(net.pocket_groups, dtype=int)
        self._known_idx = np.array(sorted(self._known), dtype=int)
        self._known_p = np.array([self._known[k] for k in self._known_idx])

    @property
    def known_pressures_pa(self) -> dict:
        """{group index: absolute pressure} of the vents and pad edges."""
        return dict(self._known)

    def solve(self, gap_m: float) -> FilmSolution:
        """Pocket pressures, pressure field, load and flow at a uniform film gap (m)."""
        if not gap_m > 0:
            raise ValueError(f"gap must be positive, got {gap_m!r} m")
        b, gas, net, F = self.bearing, self.bearing.gas, self.network, self.unit.F
        coef = film_coefficient(gap_m, gas.viscosity_pa_s, gas.gas_constant_j_per_kg_k,
                                gas.temperature_k)
        area = restrictor_area(b.restrictor.orifice_diameter_m, gap_m,
                               b.geometry.pocket_depth_m)
        pk, ki = self._pockets, self._known_idx

        def inflow(p):
            return orifice_mass_flow(gas.supply_pa, p, area, b.restrictor.discharge_coefficient,
                                     gas.temperature_k, gas.gas_constant_j_per_kg_k, gas.gamma)

        fixed = F[np.ix_(pk, ki)] @ self._known_p ** 2
        p_low = float(np.min(self._known_p))
        p_pockets, res = solve_pockets(F[np.ix_(pk, pk)], fixed, coef, inflow, p_low,
                                       gas.supply_pa)
        g_p = np.zeros(net.n_groups)
        g_p[ki] = self._known_p
        g_p[pk] = p_pockets
        p_cells = np.sqrt(np.maximum(self.unit.cell_p2(g_p ** 2), 0.0))
        load = net.multiplicity * (float(net.cell_area_m2 @ (p_cells - gas.ambient_pa))
                                   + float(net.group_extra_area_m2 @ (g_p - gas.ambient_pa)))
        flow = net.multiplicity * float(np.sum(inflow(p_pockets)))
        return FilmSolution(gap_m, p_cells, p_pockets, load, flow, res, net, gas.ambient_pa)

    def load_n(self, gap_m: float) -> float:
        return self.solve(gap_m).load_n

    def stiffness_forward(self, gap_m: float, step_m: float | None = None) -> float:
        """Eq. (5) of Bao & Mao (2016): k = (W0 - W(h0 + dh)) / dh (N/m, whole bearing)."""
        dh = self.bearing.operating.gap_step_m if step_m is None else step_m
        return (self.load_n(gap_m) - self.load_n(gap_m + dh)) / dh

    def stiffness_central(self, gap_m: float, step_m: float | None = None) -> float:
        """Central difference check of eq. (5): (W(h - dh) - W(h + dh)) / (2 dh) (N/m)."""
        dh = self.bearing.operating.gap_step_m if step_m is None else step_m
        dh = min(dh, 0.5 * gap_m)
        return (self.load_n(gap_m - dh) - self.load_n(gap_m + dh)) / (2 * dh)

    def squeeze_damping(self, gap_m: float) -> float:
        """Eq. (6) in the incompressible limit, c = dW/d(dh/dt) of the whole land (N s/m)."""
        return squeeze_damping(self.network, gap_m, self.bearing.gas.viscosity_pa_s)

    def squeeze_numbers(self, gap_m: float) -> np.ndarray:
        """sigma = 12 mu omega L^2 / (pa h^2) at the operating frequencies."""
        b = self.bearing
        w = 2 * np.pi * np.asarray(b.operating.frequencies_hz, dtype=float)
        return squeeze_number(b.gas.viscosity_pa_s, w, b.geometry.characteristic_length_m,
                              b.gas.ambient_pa, gap_m)

    def equilibrium_gap(self) -> float:
        """Gap (m) at which the load capacity equals supported weight plus preload."""
        b = self.bearing
        need = b.required_load_n
        lo, hi = b.operating.gap_search_m
        w_lo, w_hi = self.load_n(lo) - need, self.load_n(hi) - need
        if w_lo < 0:
            raise ConvergenceError(
                f"{b.name}: the film cannot carry {need:.6g} N: at the smallest searched "
                f"gap {lo * 1e6:g} um it carries {w_lo + need:.6g} N")
        if w_hi > 0:
            raise ConvergenceError(
                f"{b.name}: the film still carries {w_hi + need:.6g} N > {need:.6g} N at "
                f"the largest searched gap {hi * 1e6:g} um")
        return brentq(lambda h: self.load_n(h) - need, lo, hi, xtol=1e-12, rtol=1e-10)


SIGMA_DAMPER = 1.0     # below: viscous damper (eq. (6) holds)
SIGMA_SPRING = 10.0    # above: trapped gas, the film acts as a spring


def film_regime(sigma: float) -> str:
    """Words for a squeeze number: 'damper', 'transition' or 'spring'."""
    if sigma < SIGMA_DAMPER:
        return "damper"
    if sigma < SIGMA_SPRING:
        return "transition"
    return "spring"


def performance_rows(solver: FilmSolver, gaps_m) -> list[dict]:
    """One row per gap: load, stiffness (eq. (5) forward and central), flow, pocket pressure.

    Loads and stiffnesses are for the whole bearing; ``stiffness_per_spring`` divides by
    the number of springs the stage model uses for it (12 for the air-foot).
    """
    n = solver.bearing.operating.springs
    rows = []
    for h in gaps_m:
        s = solver.solve(h)
        kf = solver.stiffness_forward(h)
        kc = solver.stiffness_central(h)
        rows.append({
            "gap_um": h * 1e6,
            "load_n": s.load_n,
            "stiffness_n_per_um": kf * 1e-6,
            "stiffness_central_n_per_um": kc * 1e-6,
            "stiffness_per_spring_n_per_um": kf * 1e-6 / n,
            "mass_flow_kg_per_s": s.mass_flow_kg_per_s,
            "pocket_pressure_pa": float(np.mean(s.pocket_pressure_pa)),
            "damping_n_s_per_m": solver.squeeze_damping(h),
        })
    return rows


def equilibrium(solver: FilmSolver) -> dict:
    """Equilibrium gap, load, stiffness (eq. (5)), damping (eq. (6)) and squeeze numbers."""
    b = solver.bearing
    h = solver.equilibrium_gap()
    s = solver.solve(h)
    kf = solver.stiffness_forward(h)
    kc = solver.stiffness_central(h)
    sig = solver.squeeze_numbers(h)
    n = b.operating.springs
    out = {
        "bearing": b.name,
        "gap_m": h,
        "load_n": s.load_n,
        "required_load_n": b.required_load_n,
        "stiffness_n_per_m": kf / n,
        "stiffness_central_n_per_m": kc / n,
        "stiffness_total_n_per_m": kf,
        "springs": n,
        "mass_flow_kg_per_s": s.mass_flow_kg_per_s,
        "pocket_pressure_pa": float(np.mean(s.pocket_pressure_pa)),
        "damping_total_n_s_per_m": solver.squeeze_damping(h),
        "damping_n_s_per_m": solver.squeeze_damping(h) / n,
        "frequencies_hz": [float(f) for f in b.operating.frequencies_hz],
        "squeeze_numbers": [float(x) for x in sig],
        "film_regimes": [film_regime(x) for x in sig],
    }
    return out


__all__ = ["Gas", "Restrictor", "Operating", "Dynamics", "Bearing", "FilmSolution", "FilmSolver",
           "performance_rows", "equilibrium", "film_regime", "annulus_squeeze_damping"]
