extends: common.yaml
name: test6
description: "Test 6: horizontal hit on the coarse stage's +x face, high and off-centre in y"
# [chosen] the paper says test 6 excites the coarse stage's rotations about y and z: an X
# force 250 mm up (lever arm for ry) and 58 mm off the carriage's centre line in y (rz)
excitation: {point: y_stator_end, direction: -X}
responses:
  - {point: y_stator_end, direction: +X}
sensor: {model: CA-YD-117}                           # [paper]
shows: [ry, rz]
