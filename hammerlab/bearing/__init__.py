"""The gas-film solver: bearing stiffness and damping from geometry and supply pressure.

Bao & Mao (2016) obtain each bearing's stiffness by solving the film pressure (CFD),
integrating the load (their eqs. (3) and (4)) and differencing over a small gap change
(eq. (5)); damping from the squeeze film (eq. (6)). This package does the same with a
finite-volume compressible Reynolds solver (`reynolds`), orifice restrictors (`orifice`)
and the bearing geometries of the stage (`geometry`).

The stage model calls `equilibrium_stiffness(config_path)`.

Beyond the parallel, static film:

- `tilt`: the steady film with a gap that varies linearly over the land
  (`TiltedFilmSolver`, `FilmPose`): restoring moments and the 3x3 stiffness in normal
  motion and the two tilts, by central differences;
- `dynamic`: the linearised unsteady Reynolds equation with pocket volume and orifice
  slope: `dynamic_coefficients(bearing, frequency_hz)` gives k(f), c(f) per bearing and
  per sliding spring; `FilmDynamics(solver)` keeps the steady state for repeated calls
  (a stage iterating k at each mode's frequency); `static_stiffness_matrix` the 3x3 at
  0 Hz (tilt stiffness in N m/rad);
- `springs`: the film's 3x3 against the stage's sliding springs (`compare_springs`).
"""

from __future__ import annotations

from pathlib import Path

from .config import load_bearing, make_solver, parse_gaps
from .film import (Bearing, FilmSolution, FilmSolver, Gas, Operating, Restrictor, equilibrium,
                   film_regime, performance_rows)
from .orifice import critical_pressure_ratio, orifice_mass_flow, restrictor_area
from .reynolds import annulus_squeeze_damping, squeeze_number
from .tilt import FilmPose, TiltedFilm, TiltedFilmSolver
from .dynamic import (DynamicCoefficients, FilmDynamics, FilmImpedance,
                      dynamic_coefficients, static_stiffness_matrix, trapped_gas_stiffness)
from .springs import SpringCheck, compare_springs, spring_matrix, stage_layouts


def equilibrium_stiffness(config_path: str | Path) -> dict:
    """Stiffness of one bearing at its equilibrium gap, from a bearing config.

    The equilibrium gap is where the film's load capacity (eqs. (3)/(4) of Bao & Mao
    2016) equals the supported weight plus the preload; the stiffness there is eq. (5),
    k = (W(h0) - W(h0 + dh)) / dh, with a central difference as a check.

    Returns a dict with (SI units throughout):

    - ``stiffness_n_per_m``: per sliding spring of the stage model (the whole bearing's
      stiffness divided by ``springs``, e.g. 12 for the air-foot), eq. (5) forward;
    - ``stiffness_central_n_per_m``: the same by central difference;
    - ``stiffness_total_n_per_m``: the whole bearing; ``springs``: the divisor;
    - ``gap_m``, ``load_n`` (whole bearing), ``required_load_n``;
    - ``mass_flow_kg_per_s``, ``pocket_pressure_pa`` (absolute);
    - ``damping_n_s_per_m`` (per spring) and ``damping_total_n_s_per_m``: incompressible
      squeeze film, eq. (6);
    - ``frequencies_hz``, ``squeeze_numbers``, ``film_regimes`` ('damper', 'transition'
      or 'spring' at each frequency);
    - ``bearing``: the config's name.

    Raises `hammerlab.errors.InputError` for a bad config and
    `hammerlab.errors.ConvergenceError` if no equilibrium lies in ``analysis.gap_search``.
    """
    bearing = load_bearing(config_path)
    return equilibrium(make_solver(bearing, str(config_path)))


__all__ = ["equilibrium_stiffness", "load_bearing", "make_solver", "parse_gaps", "Bearing",
           "FilmSolution", "FilmSolver", "Gas", "Operating", "Restrictor", "equilibrium",
           "film_regime", "performance_rows", "orifice_mass_flow", "restrictor_area",
           "critical_pressure_ratio", "annulus_squeeze_damping", "squeeze_number",
           "FilmPose", "TiltedFilm", "TiltedFilmSolver", "DynamicCoefficients", "FilmDynamics",
           "FilmImpedance", "dynamic_coefficients", "static_stiffness_matrix",
           "trapped_gas_stiffness", "SpringCheck", "compare_springs", "spring_matrix",
           "stage_layouts"]
