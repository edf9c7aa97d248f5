# The air-foot of the fine stage (Bao & Mao 2016, Figure 3): an annular air bearing
# fed by 12 compound restrictors (orifice + rectangular chamber), a central vacuum
# preload chamber and two ambient vent grooves. Paper values: outer diameter 234 mm,
# 12 restrictors, orifice diameter 0.15 mm, stiffness "100 N/mm" per restrictor spring.
# Everything else was lost in the paper and is chosen here, with the reasoning.
# This film gives 19.6 N/um per restrictor, not the printed 100, and no air-foot within
# plausible bounds of the lost values reaches 100 (bench/film_consistency.py: at most 88 N/um
# with 0.7 MPa, a 20 kPa vacuum, Cd 0.6 and near-groove chambers, at a 4 um gap; the
# preload, which the film must carry at equilibrium, binds; only a perfect vacuum over the
# whole inner area on top of that touches 100). configs/stage.dynamic.yaml therefore keeps
# the air-foot's printed springs static instead of scaling them by this film's k(f)/k(0).
name: air_foot
description: annular air-foot, 12 compound restrictors, vacuum preload
type: annular
springs: 12                       # the stage model represents the air-foot by 12 springs

gas:
  ambient_pressure: 101.325 kPa
  supply_pressure: 0.6 MPa        # absolute; 5 bar gauge, the usual shop-air supply (lost)
  viscosity: 1.81e-5 Pa s         # air at 20 C
  temperature: 293.15 K
  gas_constant: 287.05 J/(kg K)
  gamma: 1.4

restrictor:
  orifice_diameter: 0.15 mm       # paper
  discharge_coefficient: 0.8      # typical sharp-edged micro-orifice (lost)

geometry:
  # The bearing land runs from the inner vent groove (its outer edge at 80 mm) to the
  # outer vent at the rim (117 mm = 234 mm / 2, paper). The two vent grooves are the
  # film's boundaries, both at ambient pressure; the vacuum chamber lies inside the inner
  # groove, is sealed from the land by it, and enters as a preload force (below).
  # 80 mm: the issue's damping benchmark (annulus 80-117 mm) suggests this land.
  inner_radius: 80 mm
  outer_radius: 117 mm
  inner_pressure: 101.325 kPa     # inner vent groove (ambient)
  outer_pressure: 101.325 kPa     # outer vent (ambient)
  feeds: 12                       # paper
  feed_radius: 98.5 mm            # mid-land (lost): symmetric feeding of the land
  chamber:                        # rectangular chamber of each compound restrictor (lost)
    radial_length: 2 mm
    tangential_length: 4 mm
    depth: 25 um                  # a few film gaps deep: isobaric, orifice controlled

grid:
  radial_cells: 148               # 0.25 mm radially; one 30 deg sector, periodic
  angular_cells: 128              # 0.4 mm at the feed radius

load:
  supported_mass: 38 kg           # fine stage (table + planar motor share), FACTS.md estimate
  preload:
    vacuum_pressure: 30 kPa       # absolute, -71 kPa gauge (lost; typical vacuum preload)
    vacuum_radius: 72 mm          # inside the inner vent groove (74-80 mm) (lost)

analysis:
  gaps: "[4, 6, 8, 10, 12, 14, 16, 20] um"
  gap_step: 0.05 um               # dh of eq. (5)
  gap_search: "[2, 40] um"        # where the equilibrium gap is sought
  frequencies: "[80, 896, 1003] Hz" # lowest mode, z bounce, highest mode (paper Table 2)
  tilt: 10 urad                   # finite tilt of the restoring moment (--compare-springs, issue 16):
                                  # 1.2 um at the 117 mm rim, small against the gap
  tilt_step: 1 urad               # central-difference step of the tilt-stiffness check

dynamic:                          # linearised unsteady film (issue 16, docs/bearing.md)
  frequencies: {from: 1 Hz, to: 2 kHz, count: 50}   # the issue's band, log-spaced
  feed_volume: 0 mm^3             # (lost) the orifice opens straight into its 25 um chamber: no
                                  # gas volume between restrictor and film beyond the chamber
  pocket_polytropic_exponent: 1.0 # isothermal: heat crosses the 25 um depth in
                                  # h^2/alpha = 3e-5 s (air alpha 2.2e-5 m^2/s), far below a 2 kHz period
