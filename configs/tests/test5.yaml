extends: common.yaml
name: test5
description: "Test 5: horizontal hit on the coarse stage's +y face, high and off-centre in x"
# [chosen] the paper lost the points; it says test 5 excites the coarse stage's rotations
# about x and z: a Y force 250 mm up (lever arm for rx) and 130 mm off-centre in x (rz)
excitation: {point: y_stator_side, direction: -Y}
responses:
  - {point: y_stator_side, direction: +Y}
sensor: {model: CA-YD-117}                           # [paper]
shows: [rx, rz]
