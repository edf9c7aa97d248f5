# The default stage with frequency-dependent bearing stiffness (issue 16): each bearing
# keeps the paper's static stiffness per spring (configs/stage.yaml) and scales it by the
# gas film's k(f) / k(0), the linearised unsteady Reynolds solution of its bearing config
# (`hammerlab bearing CONFIG --dynamic`, docs/bearing.md: pocket volume, gas
# compressibility and orifice dynamics included). The modes come from an iteration per mode
# (K at the mode's own frequency) and the virtual test's records from the FRF route
# (docs/virtual-test.md). The film geometries are partly chosen (the paper lost them):
# this is a what-if model of how much the paper's static springs miss.
# configs/stage.yaml, the default stage this was built on, is now stage.servo.yaml (the
# same file renamed); extend the default stage again when one ships under that name
extends: stage.servo.yaml
name: Bao & Mao (2016) dual stage, frequency-dependent bearing stiffness
bearings:
  coarse_vertical:
    dynamic: {solver: bearings/coarse_vertical.yaml}     # k(f)/k(0): 1.06 at 60 Hz, 1.49 at 1.1 kHz
  coarse_horizontal:
    dynamic: {solver: bearings/coarse_horizontal.yaml}   # 1.05 at 60 Hz, 1.76 at 1.1 kHz
  air_foot:
    dynamic: {solver: bearings/air_foot.yaml}            # 0.98-1.00 over 60-1100 Hz
