extends: common.yaml
name: test3
description: "Test 3 [paper]: hit the y-motor slider (body 3) in z, measure the y-motor stator (body 2) in z"
excitation: {point: y_slider_top, direction: -Z}
responses:
  - {point: y_stator_top, direction: +Z}
sensor: {model: CA-YD-117}                           # [paper]
shows: [rx, ry, z]
