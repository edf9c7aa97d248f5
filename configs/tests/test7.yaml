extends: common.yaml
name: test7
description: "Test 7: vertical hit near a corner of the fine stage's table"
# [chosen] the paper says test 7 excites the fine stage's rotations about x and y: a Z
# force off-centre in both x (ry) and y (rx) on the table's top face
excitation: {point: table_corner, direction: -Z}
responses:
  - {point: table_corner, direction: +Z}
sensor: {model: CA-YD-106}                           # [paper]
shows: [rx, ry]
