# Calibrated stage model: GENERATED, do not edit by hand (edit the parameter file and
# re-run the command below).
# command:    hammerlab calibrate --config stage --params calibration.twin --reference experiment --starts 1 --out configs/stage.calibrated.yaml --report-dir results/calibration
# made:       2026-12-22 03:22 UTC
# from:       configs/stage.yaml
# table:      configs/modal_table.yaml
# parameters: configs/calibration.twin.yaml (23 free parameters, seed 2016, 1 starts)
# objective:  2.51284 (sum of squared residuals: relative frequency errors + shape, label-margin and spacing penalties; see docs/calibration.md)
# before:     8/13 rows within 10 % with the table's shape (paired 8, shapes agree 8), |error| mean 0.82 %, max 1.73 %, objective 2.5165
# after:      8/13 rows within 10 % with the table's shape (paired 8, shapes agree 8), |error| mean 0.49 %, max 1.13 %, objective 2.5128
# Parameters changed from the source file (start -> result [bounds], linearised 1-sigma):
#   joints.ground_bolts.stiffness.x: 1724 N/um -> 2127 N/um [50 N/um, 5000 N/um], NOT IDENTIFIED by the table
#   joints.ground_bolts.stiffness.z: 359.7 N/um -> 382.1 N/um [50 N/um, 5000 N/um], NOT IDENTIFIED by the table
#   joints.ground_bolts.at[1][0]: 243 mm -> 227.6 mm [150 mm, 360 mm], NOT IDENTIFIED by the table
#   joints.ground_bolts.at[2][1]: 249 mm -> 252.4 mm [120 mm, 275 mm], NOT IDENTIFIED by the table
#   joints.table_mount.stiffness.x: 127.2 N/um -> 124.4 N/um [50 N/um, 2e+04 N/um], +-5.4 %
#   joints.table_mount.stiffness.z: 2025 N/um -> 1687 N/um [100 N/um, 2e+04 N/um], NOT IDENTIFIED by the table
#   joints.table_mount.rotational_stiffness.rx: 2.222e+06 N m/rad -> 2.482e+06 N m/rad [1e+04 N m/rad, 2e+07 N m/rad], NOT IDENTIFIED by the table
#   joints.table_mount.rotational_stiffness.rz: 4.252e+05 N m/rad -> 3.136e+05 N m/rad [1e+04 N m/rad, 2e+07 N m/rad], NOT IDENTIFIED by the table
#   bodies[0].parts[1].hollow_fraction: 0.52 -> 0.5337 [0.3, 0.9], NOT IDENTIFIED by the table
#   bodies[1].parts[0].hollow_fraction: 0.3574 -> 0.361 [0.3, 0.9], NOT IDENTIFIED by the table
#   bodies[2].parts[0].hollow_fraction: 0.5076 -> 0.5227 [0.2, 0.9], NOT IDENTIFIED by the table
#   bodies[2].parts[1].hollow_fraction: 0.7947 -> 0.7954 [0, 0.8], NOT IDENTIFIED by the table
#   bodies[2].parts[1].center[2]: 112.7 mm -> 112.4 mm [95 mm, 125 mm], NOT IDENTIFIED by the table
#   bodies[3].parts[0].hollow_fraction: 0.06723 -> 0.0658 [0, 0.7], NOT IDENTIFIED by the table
#   bearings.coarse_vertical.pads[0].at[1][0]: 157.5 mm -> 157.8 mm [40 mm, 160 mm], +-1.6 %
#   bearings.coarse_vertical.pads[0].at[2][1]: 62.82 mm -> 65.1 mm [30 mm, 100 mm], NOT IDENTIFIED by the table
#   bearings.coarse_vertical.pads[1].at[1][0]: 49.48 mm -> 49.85 mm [15 mm, 50 mm], NOT IDENTIFIED by the table
#   bearings.coarse_vertical.pads[1].at[2][1]: 86.71 mm -> 77.1 mm [30 mm, 138 mm], NOT IDENTIFIED by the table
#   bearings.coarse_horizontal.pads[0].at[1][0]: 110.8 mm -> 115.4 mm [40 mm, 160 mm], NOT IDENTIFIED by the table
#   bearings.coarse_horizontal.pads[0].at[0][2]: 54 mm -> 49.27 mm [5 mm, 60 mm], NOT IDENTIFIED by the table
#   bearings.coarse_horizontal.pads[1].at[1][1]: 117.3 mm -> 109.6 mm [30 mm, 138 mm], NOT IDENTIFIED by the table
#   bearings.coarse_horizontal.pads[1].at[0][2]: 145.7 mm -> 149.4 mm [135 mm, 205 mm], NOT IDENTIFIED by the table
#   bearings.air_foot.pads[0].ring.radius: 75.44 mm -> 75.24 mm [60 mm, 112 mm], NOT IDENTIFIED by the table
# The [paper]/[chosen] comments of the source file are not repeated here: read them there.

name: Bao & Mao (2016) air-bearing dual stage (calibrated)
source: X. Bao, J. Mao, Adv. Mech. Eng. 8(8) 2016, DOI 10.1177/1687814016664290
geometry: geometry
motors: free
table_column: experiment
pose: {x: 0 mm, y: 0 mm}
pose_axes:
  x:
    direction: +X
    bodies: [coarse, fine, air_foot]
    travel: '[-150, 150] mm'
  y:
    direction: +Y
    bodies: [fine, air_foot]
    travel: '[-80, 80] mm'
bodies:
- name: base
  label: base (body 1)
  description: granite base + x linear-motor stator, bolted to the ground [paper]
  parts:
  - {name: granite, shape: box, size: '[740, 566, 100] mm', center: '[0, 0, -50] mm', density: 2700 kg/m^3}
  - {name: x_stator, shape: box, size: '[585, 210, 65] mm', center: '[0, -178, 32.5] mm', density: 7850
      kg/m^3, hollow_fraction: 0.5337094309}
- name: coarse
  label: coarse stage (body 2)
  description: x-motor slider = y-motor stator [paper]
  parts:
  - {name: x_slider_y_stator, shape: box, size: '[330, 280, 209] mm', center: '[0, -178, 169.5] mm', density: 2700
      kg/m^3, hollow_fraction: 0.3610135756}
- name: fine
  label: fine stage (body 3)
  description: y-motor slider + planar motor + table [paper]
  parts:
  - {name: y_slider, shape: box, size: '[100, 900, 80] mm', center: '[0, 50, 169.5] mm', density: 2700
      kg/m^3, hollow_fraction: 0.5226533956}
  - {name: planar_motor, shape: box, size: '[310, 310, 40] mm', center: '[0, 105, 112.3876346] mm', density: 7850
      kg/m^3, hollow_fraction: 0.7954151637}
  - {name: table, shape: box, size: '[288, 319, 33] mm', center: '[0, 105, 56.5] mm', density: 2700 kg/m^3}
- name: air_foot
  label: air-foot (body 4)
  description: annular air bearing with vacuum preload chamber [paper]
  parts:
  - {name: air_foot, shape: cylinder, diameter: 234 mm, length: 40 mm, axis: z, center: '[0, 105, 20]
      mm', density: 2700 kg/m^3, hollow_fraction: 0.06580001847}
points:
  y_stator_top: {body: coarse, at: '[120, -88, 274] mm', description: 'top of the y-motor stator, off-centre
      in x and y so rx and ry show'}
  y_stator_side: {body: coarse, at: '[130, -38, 250] mm', description: '+y face of the coarse stage, high
      and off-centre in x (Y hits show rx, rz)'}
  y_stator_end: {body: coarse, at: '[165, -120, 250] mm', description: '+x face of the coarse stage, high
      and off-centre in y (X hits show ry, rz)'}
  y_slider_top: {body: fine, at: '[30, 260, 209.5] mm', description: 'top of the y-motor slider (beam),
      between the carriage and the fine stage'}
  table_corner: {body: fine, at: '[120, 240, 73] mm', description: 'top face of the table near a corner
      (Z hits show the fine stage rx, ry)'}
  table_centre: {body: fine, at: '[0, 105, 73] mm', description: centre of the table's top face}
bearings:
  coarse_vertical:
    stiffness: 75 N/um
    damping_ratio: 0.0097
    pads:
    - {name: x_guide_vertical, stator: base, slider: coarse, normal: +Z, offset: '[0, -178, 65] mm', at: '[[-157.7605978,
        -65.09948322, 0], [157.7605978, -65.09948322, 0], [-157.7605978, 65.09948322, 0], [157.7605978,
        65.09948322, 0]] mm'}
    - {name: y_guide_vertical, stator: coarse, slider: fine, carried_by: coarse, normal: +Z, offset: '[0,
        -178, 129.5] mm', at: '[[-49.84794902, -77.09875954, 0], [49.84794902, -77.09875954, 0], [-49.84794902,
        77.09875954, 0], [49.84794902, 77.09875954, 0]] mm'}
  coarse_horizontal:
    stiffness: 66 N/um
    damping_ratio: 0.0117
    pads:
    - {name: x_guide_horizontal, stator: base, slider: coarse, normal: +Y, offset: '[0, 0, 0] mm', at: '[[-115.3789101,
        -283, 49.26591722], [115.3789101, -283, 49.26591722], [-115.3789101, -73, 49.26591722], [115.3789101,
        -73, 49.26591722]] mm'}
    - {name: y_guide_horizontal, stator: coarse, slider: fine, carried_by: coarse, normal: +X, offset: '[0,
        -178, 0] mm', at: '[[-50, -109.5781044, 149.3608071], [-50, 109.5781044, 149.3608071], [50, -109.5781044,
        149.3608071], [50, 109.5781044, 149.3608071]] mm'}
  air_foot:
    stiffness: 100 N/um
    damping_ratio: 0.0074
    pads:
    - name: air_foot_restrictor
      stator: base
      slider: air_foot
      normal: +Z
      ring: {center: '[0, 105, 0] mm', radius: 75.24136714 mm, count: 12, start_angle: 15 deg}
joints:
  ground_bolts:
    role: mount
    between: [ground, base]
    description: the x stator is fixed on the ground through bolts [paper]; four bolted feet under the
      granite
    at: '[[-227.6044884, -252.3664246, -100], [227.6044884, -252.3664246, -100], [-227.6044884, 252.3664246,
      -100], [227.6044884, 252.3664246, -100]] mm'
    stiffness: {x: 2127.313653 N/um, y: 2127.313653 N/um, z: 382.1212467 N/um}
    damping_ratio: 0.02
  table_mount:
    role: structural
    between: [fine, air_foot]
    carried_by: air_foot
    description: the table is mounted on the air-foot directly [paper]; the black spring of that interface
    at: '[0, 105, 40] mm'
    stiffness: {x: 124.4254034 N/um, y: 124.4254034 N/um, z: 1686.908505 N/um}
    rotational_stiffness: {rx: 2482028.881 N m/rad, ry: 2482028.881 N m/rad, rz: 313632.5436 N m/rad}
    damping_ratio: 0.02
