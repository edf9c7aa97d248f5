# A horizontal (guiding) pad of the coarse air-bearing system (Bao & Mao 2016): a
# rectangular pocketed-orifice pad acting sideways on its guide, preloaded by the opposed
# pad. Paper: stiffness "66 N/mm" per pad (read as 66 N/um, docs/stiffness-units.md),
# damping ratio 0.0117. Size, feeds, orifice, pocket and preload were lost. This design has
# the printed static stiffness as its own equilibrium stiffness (66.0 N/um per spring), so
# that configs/stage.dynamic.yaml may scale the printed spring by this film's k(f)/k(0).
# Sources: [paper] printed; [kept] the earlier chosen value, unchanged; [derived] follows
# from the stage's parts or a design rule (reason given); [identified] fitted to the printed
# stiffness (bench/film_consistency.py --identify reproduces it).
name: coarse_horizontal
description: coarse-stage horizontal rectangular pad, 2 pocketed orifices
type: rectangular
springs: 1

gas:
  ambient_pressure: 101.325 kPa
  supply_pressure: 0.6 MPa        # absolute [kept]: one shop-air supply for all bearings, 0.4-0.7 MPa usual
  viscosity: 1.81e-5 Pa s
  temperature: 293.15 K
  gas_constant: 287.05 J/(kg K)
  gamma: 1.4

restrictor:
  orifice_diameter: 0.141 mm      # [identified]: the pad's peak static stiffness is 66 N/um (brentq over 0.1-0.3 mm)
  discharge_coefficient: 0.8      # [kept] typical sharp-edged micro-orifice

geometry:
  length_x: 80 mm                 # along the travel [derived]: the y-guide pads sit 100 mm either side of
                                  # the 280 mm carriage's centre (configs/stage*.yaml), 2 x 40 mm fits
  length_y: 60 mm                 # across [derived]: the x stator's side face is 65 mm tall (2.5 mm edges)
  feeds:                          # [kept] two orifices on the long axis, a quarter of the pad from the ends
    - {x: -20 mm, y: 0 mm}
    - {x: 20 mm, y: 0 mm}
  pocket_side: 2 mm               # [kept] small square pocket under each orifice
  pocket_depth: 40 um             # [derived] >= d/4 = 35 um: the bore, not the curtain pi d (h + depth),
                                  # meters the flow at every gap (a pocketed orifice); no deeper, to keep
                                  # the gas volume behind the film (pneumatic hammer) small

grid:
  cells_x: 200                    # 0.4 mm cells
  cells_y: 150

load:
  supported_weight: 0 N           # horizontal: carries no weight
  preload:
    force: 552 N                  # [derived] the design rule: the pad runs at the gap of its highest
                                  # stiffness (11.4 um), where the film carries 552 N; the opposed
                                  # pad's push (identical pad, same gap)

analysis:
  gaps: "[4, 6, 8, 10, 12, 14, 16, 20] um"
  gap_step: 0.05 um
  gap_search: "[2, 40] um"
  frequencies: "[80, 128, 591] Hz"
  tilt: 10 urad                   # finite tilt of the restoring moment (--compare-springs, issue 16):
                                  # 0.4 um at the 40 mm pad ends, small against the gap
  tilt_step: 1 urad               # central-difference step of the tilt-stiffness check

dynamic:                          # linearised unsteady film (issue 16, docs/bearing.md)
  frequencies: {from: 1 Hz, to: 2 kHz, count: 50}   # the issue's band, log-spaced
  feed_volume: 0 mm^3             # (lost) the orifice opens straight into its 40 um pocket: no
                                  # gas volume between restrictor and film beyond the pocket
  pocket_polytropic_exponent: 1.0 # isothermal: heat crosses the 40 um depth in
                                  # h^2/alpha = 7e-5 s (air alpha 2.2e-5 m^2/s), far below a 2 kHz period
