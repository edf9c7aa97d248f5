extends: common.yaml
name: test1
description: "Test 1 [paper]: hit the y-motor stator (body 2) in z, measure it in z (driving point)"
excitation: {point: y_stator_top, direction: -Z}     # hammer pushes down on the top face
responses:
  - {point: y_stator_top, direction: +Z}
sensor: {model: CA-YD-106}                           # [paper]
shows: [rx, ry, z]     # [paper] tests 1-4 show the coarse stage's rx, ry and z translation
