extends: common.yaml
name: test4
description: "Test 4 [paper]: hit the y-motor slider (body 3) in z, measure it in z (driving point)"
excitation: {point: y_slider_top, direction: -Z}
responses:
  - {point: y_slider_top, direction: +Z}
sensor: {model: CA-YD-117}                           # [paper]
shows: [rx, ry, z]
