extends: common.yaml
name: test2
description: "Test 2 [paper]: hit the y-motor stator (body 2) in z, measure the y-motor slider (body 3) in z"
excitation: {point: y_stator_top, direction: -Z}
responses:
  - {point: y_slider_top, direction: +Z}
sensor: {model: CA-YD-106}                           # [paper]
shows: [rx, ry, z]
