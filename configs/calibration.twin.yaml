# Free parameters of the paper's stage (configs/stage.yaml): the values the paper lost
# (FACTS.md), each with physical bounds. `hammerlab calibrate --config stage --params
# calibration --reference simulation` fits them to the paper's simulation column
# (the paper's own model); `--reference experiment` to the measured column
# (configs/stage.calibrated.yaml). The paper's printed values (bearing stiffnesses and
# damping ratios, part sizes) are never free. A path in `also` is tied to the parameter
# (same value; a leading '-' mirrors it). Syntax: docs/calibration.md.
measurement_uncertainty: 1 %     # [chosen] 1-sigma of a table frequency: 0.5 Hz lines, averaging, pose scatter

parameters:
  # --- the black springs (FE stiffnesses the paper does not publish) ---
  joints.ground_bolts.stiffness.x:
    start: 1724.208 N/um
    lower: 50 N/um
    upper: 5000 N/um
    also: [joints.ground_bolts.stiffness.y]
    reason: lateral stiffness of a bolted foot on a floor, friction-locked shear of a compliant plinth up to an M24 clamp
  joints.ground_bolts.stiffness.z:
    start: 359.6572 N/um
    lower: 50 N/um
    upper: 5000 N/um
    reason: axial stiffness of a bolted foot, EA/L of the bolt and the compression of the plinth
  joints.ground_bolts.at[1][0]:
    start: 243.0252 mm
    lower: 150 mm
    upper: 360 mm
    also: ["-joints.ground_bolts.at[0][0]", "-joints.ground_bolts.at[2][0]", "joints.ground_bolts.at[3][0]"]
    reason: x half-spacing of the feet under the 740 mm granite (< 370 mm)
  joints.ground_bolts.at[2][1]:
    start: 249.0453 mm
    lower: 120 mm
    upper: 275 mm
    also: ["-joints.ground_bolts.at[0][1]", "-joints.ground_bolts.at[1][1]", "joints.ground_bolts.at[3][1]"]
    reason: y half-spacing of the feet under the 566 mm granite (< 283 mm)
  joints.table_mount.stiffness.x:
    start: 127.2135 N/um
    lower: 50 N/um
    upper: 20000 N/um
    also: [joints.table_mount.stiffness.y]
    reason: shear stiffness of the table-to-air-foot interface, from a thin adhesive or shim layer to a solid bolted flange
  joints.table_mount.stiffness.z:
    start: 2024.736 N/um
    lower: 100 N/um
    upper: 20000 N/um
    reason: axial stiffness of the same interface
  joints.table_mount.rotational_stiffness.rx:
    start: 2221793 N m/rad
    lower: 1.0e4 N m/rad
    upper: 2.0e7 N m/rad
    also: [joints.table_mount.rotational_stiffness.ry]
    reason: tilt stiffness of the interface, a compliant three-point seat to a clamped 234 mm flange
  joints.table_mount.rotational_stiffness.rz:
    start: 425156.2 N m/rad
    lower: 1.0e4 N m/rad
    upper: 2.0e7 N m/rad
    reason: torsion stiffness of the same interface
  # --- masses and inertias: the paper gives envelopes only ---
  bodies[0].parts[1].hollow_fraction:
    start: 0.5200322
    lower: 0.3
    upper: 0.9
    reason: U-channel magnet track, 10-70 % of its 585 x 210 x 65 mm envelope is steel
  bodies[1].parts[0].hollow_fraction:
    start: 0.357447
    lower: 0.3
    upper: 0.9
    reason: pocketed aluminium carriage, 10-70 % of its 330 x 280 x 209 mm envelope is metal
  bodies[2].parts[0].hollow_fraction:
    start: 0.5075909
    lower: 0.2
    upper: 0.9
    reason: hollow aluminium beam (section lost), wall share 10-80 %
  bodies[2].parts[1].hollow_fraction:
    start: 0.7946688
    lower: 0.0
    upper: 0.8
    reason: planar motor coils and back iron, 20-100 % of its envelope
  bodies[2].parts[1].center[2]:
    start: 112.6644 mm
    lower: 95 mm
    upper: 125 mm
    reason: height of the planar motor between the table top (73 mm) and the beam's underside (129.5 mm)
  bodies[3].parts[0].hollow_fraction:
    start: 0.06723472
    lower: 0.0
    upper: 0.7
    reason: the air-foot's vacuum chamber, vents and feed channels
  # --- geometry the PDF lost (Figure 7 and the pad drawings); the split stays 4 + 4 ---
  bearings.coarse_vertical.pads[0].at[1][0]:
    start: 157.4887 mm
    lower: 40 mm
    upper: 160 mm
    also: ["-bearings.coarse_vertical.pads[0].at[0][0]", "-bearings.coarse_vertical.pads[0].at[2][0]", "bearings.coarse_vertical.pads[0].at[3][0]"]
    reason: x half-spacing of the x-guide vertical pads inside the 330 mm carriage (< 165 mm)
  bearings.coarse_vertical.pads[0].at[2][1]:
    start: 62.81724 mm
    lower: 30 mm
    upper: 100 mm
    also: ["-bearings.coarse_vertical.pads[0].at[0][1]", "-bearings.coarse_vertical.pads[0].at[1][1]", "bearings.coarse_vertical.pads[0].at[3][1]"]
    reason: y half-spacing of the same pads on the 210 mm wide stator (< 105 mm)
  bearings.coarse_vertical.pads[1].at[1][0]:
    start: 49.48425 mm
    lower: 15 mm
    upper: 50 mm
    also: ["-bearings.coarse_vertical.pads[1].at[0][0]", "-bearings.coarse_vertical.pads[1].at[2][0]", "bearings.coarse_vertical.pads[1].at[3][0]"]
    reason: x half-spacing of the y-guide vertical pads under the 100 mm beam (< 50 mm)
  bearings.coarse_vertical.pads[1].at[2][1]:
    start: 86.70579 mm
    lower: 30 mm
    upper: 138 mm
    also: ["-bearings.coarse_vertical.pads[1].at[0][1]", "-bearings.coarse_vertical.pads[1].at[1][1]", "bearings.coarse_vertical.pads[1].at[3][1]"]
    reason: y half-spacing of the y-guide vertical pads along the 280 mm carriage (< 140 mm)
  bearings.coarse_horizontal.pads[0].at[1][0]:
    start: 110.8022 mm
    lower: 40 mm
    upper: 160 mm
    also: ["-bearings.coarse_horizontal.pads[0].at[0][0]", "-bearings.coarse_horizontal.pads[0].at[2][0]", "bearings.coarse_horizontal.pads[0].at[3][0]"]
    reason: x half-spacing of the x-guide side pads inside the 330 mm carriage
  bearings.coarse_horizontal.pads[0].at[0][2]:
    start: 53.99955 mm
    lower: 5 mm
    upper: 60 mm
    also: ["bearings.coarse_horizontal.pads[0].at[1][2]", "bearings.coarse_horizontal.pads[0].at[2][2]", "bearings.coarse_horizontal.pads[0].at[3][2]"]
    reason: height of the x-guide side pads on the 65 mm high stator faces
  bearings.coarse_horizontal.pads[1].at[1][1]:
    start: 117.3283 mm
    lower: 30 mm
    upper: 138 mm
    also: ["-bearings.coarse_horizontal.pads[1].at[0][1]", "-bearings.coarse_horizontal.pads[1].at[2][1]", "bearings.coarse_horizontal.pads[1].at[3][1]"]
    reason: y half-spacing of the y-guide side pads along the 280 mm carriage
  bearings.coarse_horizontal.pads[1].at[0][2]:
    start: 145.7145 mm
    lower: 135 mm
    upper: 205 mm
    also: ["bearings.coarse_horizontal.pads[1].at[1][2]", "bearings.coarse_horizontal.pads[1].at[2][2]", "bearings.coarse_horizontal.pads[1].at[3][2]"]
    reason: height of the y-guide side pads on the beam's 80 mm high faces (129.5-209.5 mm)
  bearings.air_foot.pads[0].ring.radius:
    start: 75.43613 mm
    lower: 60 mm
    upper: 112 mm
    reason: the restrictor circle on the land of the 234 mm foot (r < 117 mm), outside the vacuum chamber
