# Table 2 of Bao & Mao (2016): simulated and measured modes of the dual stage [paper].
# The per-mode test-number column was lost in extraction (FACTS.md). `shape` uses the
# coordinates x, y, z, rx, ry, rz of hammerlab's labels (docs/modal-labels.md); the paper's
# words are kept in `shape_text`. The paper reports mode 7's error as 0.5 %, its own
# figures give 0.34 %; errors here are always recomputed from the frequencies.
source: "Bao & Mao 2016, Table 2"
# Where the paper's text places each motion (section "Experiments"): tests 1-4 show the
# coarse stage's rotations about x and y and its translation along z, test 5 its rotations
# about x and z, test 6 about y and z, test 7 the fine stage's rotations about x and y.
# A model mode agrees with a row only when its dominant body belongs to a stage the text
# names for the row's motion, and the row's motions hold at least 50 % of that body's
# kinetic energy (docs/modal-labels.md).
# The stages as bodies of configs/stage.yaml [derived from the paper's text]: the coarse
# stage is what the coarse air-bearing system carries (its 16 bearings "support the linear
# motor slider in the x and y directions"): the x slider (body 2) and the y slider, which
# the paper's body 3 holds; the fine stage is what the air-foot carries: the planar motor
# and the table (body 3) and the air-foot (body 4). Body 3 therefore belongs to both. The
# base (body 1) belongs to neither: no row may be a mode of the base on its bolts.
stages:
  coarse stage: [coarse, fine]
  fine stage: [fine, air_foot]
seen_on:
  rx: [coarse stage, fine stage]
  ry: [coarse stage, fine stage]
  rz: [coarse stage]
  z: [coarse stage]
modes:
  - {row: 1,  simulation: 78 Hz,  experiment: 80 Hz,   shape: [ry],     shape_text: rotation about y}
  - {row: 2,  simulation: 128 Hz, experiment: 140 Hz,  shape: [rz],     shape_text: rotation about z}
  - {row: 3,  simulation: 149 Hz, experiment: 148 Hz,  shape: [ry],     shape_text: rotation about y}
  - {row: 4,  simulation: 300 Hz, experiment: 317 Hz,  shape: [rx],     shape_text: rotation about x}
  - {row: 5,  simulation: 416 Hz, experiment: 439 Hz,  shape: [ry],     shape_text: rotation about y}
  - {row: 6,  simulation: 490 Hz, experiment: 494 Hz,  shape: [rx],     shape_text: rotation about x}
  - {row: 7,  simulation: 591 Hz, experiment: 589 Hz,  shape: [rz],     shape_text: rotation about z}
  - {row: 8,  simulation: 724 Hz, experiment: 739 Hz,  shape: [ry],     shape_text: rotation about y}
  - {row: 9,  simulation: 754 Hz, experiment: 809 Hz,  shape: [rx],     shape_text: rotation about x}
  - {row: 10, simulation: 896 Hz, experiment: 872 Hz,  shape: [z],      shape_text: translation along z}
  - {row: 11, simulation: 912 Hz, experiment: 964 Hz,  shape: [rx],     shape_text: rotation about x}
  - {row: 12, simulation: 937 Hz, experiment: 972 Hz,  shape: [ry, rx], shape_text: rotation about y and x}
  - {row: 13, simulation: 981 Hz, experiment: 1003 Hz, shape: [ry],     shape_text: rotation about y}
