# Calibrated stage model: GENERATED, do not edit by hand (edit the parameter file and
# re-run the command below).
# command:    hammerlab calibrate --config configs/stage.yaml --table configs/modal_table.yaml --params configs/calibration.yaml --out configs/stage.calibrated.yaml --seed 2016 --starts 8 --report-dir results/calibration
# made:       2026-12-12 17:55 UTC
# from:       configs/stage.yaml
# table:      configs/modal_table.yaml
# parameters: configs/calibration.yaml (16 free parameters, seed 2016, 8 starts)
# objective:  1.10592 (sum of squared residuals: relative frequency errors + shape, label-margin and spacing penalties; see docs/calibration.md)
# before:     matched 10/13, shapes agree 6/13, |error| mean 11.43 %, max 23.91 %, objective 2.7072
# after:      matched 13/13, shapes agree 9/13, |error| mean 5.25 %, max 24.90 %, objective 1.1059
# Parameters changed from the source file (start -> result [bounds], linearised 1-sigma):
#   bearings.coarse_vertical.stiffness: 75 N/um -> 58.42 N/um [52.5 N/um, 97.5 N/um], NOT IDENTIFIED by the table
#   bearings.coarse_horizontal.stiffness: 66 N/um -> 59.05 N/um [46.2 N/um, 85.8 N/um], +-16.5 %
#   bearings.air_foot.stiffness: 100 N/um -> 123.4 N/um [70 N/um, 130 N/um], +-7.1 %
#   joints.ground_mounts.stiffness.z: 5 N/um -> 3.191 N/um [1 N/um, 50 N/um], NOT IDENTIFIED by the table
#   joints.ground_mounts.stiffness.x: 2 N/um -> 28.52 N/um [0.3 N/um, 50 N/um], +-2.2 %
#   joints.x_motor.stiffness.x: 4 N/um -> 11.29 N/um [0.5 N/um, 20 N/um], NOT IDENTIFIED by the table
#   joints.y_motor.stiffness.y: 3 N/um -> 8.606 N/um [0.5 N/um, 20 N/um], NOT IDENTIFIED by the table
#   joints.planar_motor.stiffness.x: 1 N/um -> 10 N/um [0.2 N/um, 10 N/um], NOT IDENTIFIED by the table
#   joints.planar_motor.rotational_stiffness.rz: 1e+04 N m/rad -> 8.719e+04 N m/rad [1000 N m/rad, 1e+05 N m/rad], +-2.0 %
#   bodies[1].parts[0].hollow_fraction: 0.75 -> 0.6782 [0.5, 0.9], +-4.9 %
#   bodies[2].parts[0].hollow_fraction: 0.6 -> 0.3 [0.3, 0.9], NOT IDENTIFIED by the table
#   bearings.air_foot.pads[0].ring.radius: 98.5 mm -> 112 mm [80 mm, 112 mm], NOT IDENTIFIED by the table
#   bearings.coarse_vertical.pads[0].at[1][0]: 120 mm -> 140 mm [60 mm, 150 mm], +-8.3 %
#   bearings.coarse_vertical.pads[1].at[1][0]: 35 mm -> 39.82 mm [20 mm, 50 mm], NOT IDENTIFIED by the table
#   bearings.coarse_horizontal.pads[0].at[0][2]: 32.5 mm -> 60 mm [10 mm, 60 mm], +-4.6 %
#   bearings.coarse_horizontal.pads[1].at[0][2]: 169.5 mm -> 135 mm [135 mm, 205 mm], +-7.9 %
# The [paper]/[chosen] comments of the source file are not repeated here: read them there.

name: Bao & Mao (2016) air-bearing dual stage (calibrated)
source: X. Bao, J. Mao, Adv. Mech. Eng. 8(8) 2016, DOI 10.1177/1687814016664290
motors: servo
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
      kg/m^3, hollow_fraction: 0.6}
- name: coarse
  label: coarse stage (body 2)
  description: x-motor slider = y-motor stator [paper]
  parts:
  - {name: x_slider_y_stator, shape: box, size: '[330, 280, 209] mm', center: '[0, -178, 169.5] mm', density: 2700
      kg/m^3, hollow_fraction: 0.6782185158}
- name: fine
  label: fine stage (body 3)
  description: y-motor slider + planar motor + table [paper]
  parts:
  - {name: y_slider, shape: box, size: '[100, 900, 80] mm', center: '[0, 50, 169.5] mm', density: 2700
      kg/m^3, hollow_fraction: 0.3000000322}
  - {name: planar_motor, shape: box, size: '[310, 310, 40] mm', center: '[0, 105, 109.5] mm', density: 7850
      kg/m^3, hollow_fraction: 0.4}
  - {name: table, shape: box, size: '[288, 319, 33] mm', center: '[0, 105, 56.5] mm', density: 2700 kg/m^3}
- name: air_foot
  label: air-foot (body 4)
  description: annular air bearing with vacuum preload chamber [paper]
  parts:
  - {name: air_foot, shape: cylinder, diameter: 234 mm, length: 40 mm, axis: z, center: '[0, 105, 20]
      mm', density: 2700 kg/m^3, hollow_fraction: 0.3}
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
    stiffness: 58.41700683 N/um
    damping_ratio: 0.0097
    pads:
    - {name: x_guide_vertical, stator: base, slider: coarse, normal: +Z, at: '[[-140.0347312, -248, 65],
        [140.0347312, -248, 65], [-140.0347312, -108, 65], [140.0347312, -108, 65]] mm'}
    - {name: y_guide_vertical, stator: coarse, slider: fine, carried_by: coarse, normal: +Z, at: '[[-39.82204728,
        -278, 129.5], [39.82204728, -278, 129.5], [-39.82204728, -78, 129.5], [39.82204728, -78, 129.5]]
        mm'}
  coarse_horizontal:
    stiffness: 59.04883661 N/um
    damping_ratio: 0.0117
    pads:
    - {name: x_guide_horizontal, stator: base, slider: coarse, normal: +Y, at: '[[-120, -283, 60], [120,
        -283, 60], [-120, -73, 60], [120, -73, 60]] mm'}
    - {name: y_guide_horizontal, stator: coarse, slider: fine, carried_by: coarse, normal: +X, at: '[[-50,
        -278, 135.0001097], [-50, -78, 135.0001097], [50, -278, 135.0001097], [50, -78, 135.0001097]]
        mm'}
  air_foot:
    stiffness: 123.3574816 N/um
    damping_ratio: 0.0074
    pads:
    - name: air_foot_restrictor
      stator: base
      slider: air_foot
      normal: +Z
      ring: {center: '[0, 105, 0] mm', radius: 111.9998659 mm, count: 12, start_angle: 15 deg}
joints:
  ground_mounts:
    role: mount
    between: [ground, base]
    description: the base is bolted to the ground [paper]; four bolted levelling mounts
    at: '[[-320, -233, -100], [320, -233, -100], [-320, 233, -100], [320, 233, -100]] mm'
    stiffness: {x: 28.51988373 N/um, y: 28.51988373 N/um, z: 3.191393402 N/um}
    damping_ratio: 0.05
  x_motor:
    role: motor
    between: [base, coarse]
    carried_by: coarse
    description: x linear motor position loop
    at: '[0, -178, 32.5] mm'
    stiffness: {x: 11.2865245 N/um}
    damping_ratio: 0.3
  y_motor:
    role: motor
    between: [coarse, fine]
    carried_by: coarse
    description: y linear motor position loop
    at: '[0, -178, 169.5] mm'
    stiffness: {y: 8.606083157 N/um}
    damping_ratio: 0.3
  table_mount:
    role: structural
    between: [fine, air_foot]
    carried_by: air_foot
    description: the table is mounted directly on the air-foot [paper]; its vertical load path
    at: '[0, 105, 40] mm'
    stiffness: {z: 2000 N/um}
    rotational_stiffness: {rx: 2.0e6 N m/rad, ry: 2.0e6 N m/rad}
    damping_ratio: 0.02
  planar_motor:
    role: motor
    between: [fine, air_foot]
    carried_by: air_foot
    description: planar motor in-plane loops (x, y, rz) between the y slider and the fine stage
    at: '[0, 105, 40] mm'
    stiffness: {x: 9.999999997 N/um, y: 9.999999997 N/um}
    rotational_stiffness: {rz: 87190.68231 N m/rad}
    damping_ratio: 0.3
