# The default stage with frequency-dependent bearing stiffness (issue 16): a bearing keeps
# the paper's static stiffness per spring and scales it by its gas film's k(f) / k(0), the
# linearised unsteady Reynolds solution of its bearing config (`hammerlab bearing CONFIG
# --dynamic`, docs/bearing.md: pocket volume, gas compressibility and orifice dynamics
# included). The modes come from an iteration per mode (K at the mode's own frequency) and
# the virtual test's records from the FRF route (docs/virtual-test.md).
#
# This is physically consistent only where the film's own static stiffness is the printed
# one: then printed x k(f)/k(0) is that film's k(f), which stays below its trapped-gas
# limit. The coarse pads' configs are designed so (bench/film_consistency.py; docs/bearing.md,
# "Film stiffness consistent with the printed springs"). The air-foot's film cannot reach the
# printed 100 N/um per restrictor within plausible bounds of its lost design values, so
# the air-foot stays static. The film geometries are partly chosen or fitted (the paper lost
# them): this is a what-if model of how much the paper's static springs miss.
# An extension of the paper's stage (configs/stage.yaml): physics the paper does not have.
extends: stage.yaml
name: Bao & Mao (2016) dual stage, frequency-dependent bearing stiffness
bearings:
  coarse_vertical:
    # film 75.0 N/um static (printed 75 N/um); k(f)/k(0) 1.013 at 60 Hz, 1.156 at 1.1 kHz;
    # trapped-gas limit 92.6 N/um (1.236 k(0))
    dynamic: {solver: bearings/coarse_vertical.yaml}
  coarse_horizontal:
    # film 66.0 N/um static (printed 66 N/um); k(f)/k(0) 1.043 at 60 Hz, 1.291 at 1.1 kHz;
    # trapped-gas limit 91.0 N/um (1.379 k(0))
    dynamic: {solver: bearings/coarse_horizontal.yaml}
  # air_foot: static, the printed 100 N/um per restrictor (no `dynamic` entry). Its film
  # (bearings/air_foot.yaml) gives 19.6 N/um per restrictor, and no design within plausible
  # bounds of its lost values reaches 100 (at most 88 N/um, bench/film_consistency.py).
  # Scaling 100 N/um by the k(f)/k(0) of a 19.6 N/um film would mix two bearings; that
  # film's ratio (0.998 at 60 Hz, 0.986 at 1.1 kHz) would move the stage little anyway.
