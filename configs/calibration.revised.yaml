# Free parameters of `hammerlab calibrate` (issue 4): key paths into configs/stage.revised.yaml,
# bounds with the stage value's unit, and why the bounds are physical. Every other value
# of the stage stays as configs/stage.revised.yaml writes it. Syntax: docs/calibration.md.
# A path in `also` is tied to the parameter (same value; a leading '-' mirrors it).
# Goes with the structural revision configs/stage.revised.yaml (docs/calibration.md,
# "Structural revision"): the black springs (table_mount) and the bolted ground mounts are
# now free, the pad heights/spacings that the revision fixed are not.
measurement_uncertainty: 1 %     # [chosen] 1-sigma of a measured frequency: 0.5 Hz lines, averaging, pose scatter

parameters:
  # --- air-bearing films: the paper's figures read as N/um (docs/stiffness-units.md) ---
  bearings.coarse_vertical.stiffness:
    lower: 52.5 N/um
    upper: 97.5 N/um
    start: 53.6 N/um
    reason: +-30 % of the paper's 75 N/um; CFD stiffness of a pad at its design gap is good to that order (supply pressure, gap). Start from the structural exploration's optimum
  bearings.coarse_horizontal.stiffness:
    lower: 46.2 N/um
    upper: 85.8 N/um
    start: 55.1 N/um
    reason: +-30 % of the paper's 66 N/um; start from the structural exploration's optimum
  bearings.air_foot.stiffness:
    lower: 70 N/um
    upper: 130 N/um
    start: 104 N/um
    reason: +-30 % of the paper's 100 N/um per restrictor (vacuum preload level is not given); start from the structural exploration's optimum
  # --- the paper's black springs: structural flexibility between table and air-foot (FE values not published) ---
  joints.table_mount.stiffness.z:
    lower: 300 N/um
    upper: 3000 N/um
    reason: axial stiffness of a self-aligning post/flexure under a 234 mm foot, from a slender 20 mm flexure neck (300 N/um) to a short solid post (3000 N/um)
  joints.table_mount.rotational_stiffness.rx:
    lower: 1.0e5 N m/rad
    upper: 3.0e6 N m/rad
    reason: roll stiffness of the mount, from a blade-flexure pair 60 mm apart (1e5) to a bolted 234 mm interface (3e6)
  joints.table_mount.rotational_stiffness.ry:
    lower: 3.0e3 N m/rad
    upper: 1.0e5 N m/rad
    reason: pitch stiffness of a self-aligning flexure hinge (a few 1e3 to 1e5 N m/rad for steel blade hinges carrying ~50 kg)
  # --- the granite's bolted mounts ([paper]: bolted to the ground) ---
  joints.ground_mounts.stiffness.z:
    lower: 100 N/um
    upper: 1000 N/um
    reason: bolted steel foot, EA/L of M16-M24 bolts over 50-150 mm with contact compliance
  joints.ground_mounts.stiffness.x:
    lower: 20 N/um
    upper: 300 N/um
    also: [joints.ground_mounts.stiffness.y]
    reason: lateral stiffness of the same bolted feet, a twentieth to two thirds of the axial value (friction-locked shear contact)
  # --- servo position loops (not in the paper): loop bandwidths on the moved masses ---
  joints.x_motor.stiffness.x:
    lower: 0.5 N/um
    upper: 20 N/um
    reason: m (2 pi f)^2 with ~70 kg and f = 13-85 Hz, the range of linear-motor position loops
  joints.y_motor.stiffness.y:
    lower: 0.5 N/um
    upper: 20 N/um
    reason: same rule on the ~45 kg the y motor moves (17-100 Hz)
  joints.planar_motor.stiffness.x:
    lower: 0.2 N/um
    upper: 10 N/um
    also: [joints.planar_motor.stiffness.y]
    reason: planar-motor in-plane loops, 40-280 Hz on the ~3.2 kg air-foot
  joints.planar_motor.rotational_stiffness.rz:
    lower: 1.0e3 N m/rad
    upper: 1.0e5 N m/rad
    reason: planar-motor yaw loop, 30-300 Hz on the air-foot's yaw inertia
  # --- masses the paper gives only as envelopes ---
  bodies[1].parts[0].hollow_fraction:
    lower: 0.5
    upper: 0.9
    reason: pocketed aluminium carriage, 10-50 % of its 330 x 280 x 209 mm envelope is metal
  bodies[2].parts[0].hollow_fraction:
    lower: 0.3
    upper: 0.9
    reason: hollow aluminium beam (section lost), wall share 10-70 %
  # --- geometry the PDF lost (Figure 7 and the pad drawings) ---
  bearings.air_foot.pads[0].ring.radius:
    lower: 80 mm
    upper: 112 mm
    reason: restrictor circle must lie on the land inside the 234 mm foot (r < 117 mm) and outside the vacuum chamber
  bearings.coarse_vertical.pads[1].at[1][0]:
    lower: 20 mm
    upper: 50 mm
    also: ["-bearings.coarse_vertical.pads[1].at[0][0]", "bearings.coarse_vertical.pads[1].at[3][0]", "-bearings.coarse_vertical.pads[1].at[2][0]"]
    reason: x half-spacing of the y-guide vertical pads, inside the 100 mm beam (< 50 mm)
