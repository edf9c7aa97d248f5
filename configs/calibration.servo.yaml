# Free parameters of the servo extension (configs/stage.servo.yaml) for `hammerlab calibrate
# --config stage.servo --params calibration.servo`: key paths into that stage,
# bounds with the stage value's unit, and why the bounds are physical. Every other value
# of the stage stays as configs/stage.yaml writes it. Syntax: docs/calibration.md.
# A path in `also` is tied to the parameter (same value; a leading '-' mirrors it).
measurement_uncertainty: 1 %     # [chosen] 1-sigma of a measured frequency: 0.5 Hz lines, averaging, pose scatter

parameters:
  # --- air-bearing films: the paper's figures read as N/um (docs/stiffness-units.md) ---
  bearings.coarse_vertical.stiffness:
    lower: 52.5 N/um
    upper: 97.5 N/um
    reason: +-30 % of the paper's 75 N/um; CFD stiffness of a pad at its design gap is good to that order (supply pressure, gap)
  bearings.coarse_horizontal.stiffness:
    lower: 46.2 N/um
    upper: 85.8 N/um
    reason: +-30 % of the paper's 66 N/um
  bearings.air_foot.stiffness:
    lower: 70 N/um
    upper: 130 N/um
    reason: +-30 % of the paper's 100 N/um per restrictor (vacuum preload level is not given)
  # --- the granite's bolted levelling mounts (not in the paper) ---
  joints.ground_mounts.stiffness.z:
    lower: 1 N/um
    upper: 50 N/um
    reason: catalogue range of bolted levelling mounts, elastomer-padded (1 N/um) to steel-on-floor (50 N/um)
  joints.ground_mounts.stiffness.x:
    lower: 0.3 N/um
    upper: 50 N/um
    also: [joints.ground_mounts.stiffness.y]
    reason: lateral stiffness of the same mounts, a third of the soft vertical value up to bolted-rigid
  # --- servo position loops (not in the paper): 10-400 Hz loop bandwidths on the moved masses ---
  joints.x_motor.stiffness.x:
    lower: 0.5 N/um
    upper: 20 N/um
    reason: m (2 pi f)^2 with 50 kg and f = 16-100 Hz, the range of linear-motor position loops
  joints.y_motor.stiffness.y:
    lower: 0.5 N/um
    upper: 20 N/um
    reason: same rule on the ~38 kg the y motor moves
  joints.planar_motor.stiffness.x:
    lower: 0.2 N/um
    upper: 10 N/um
    also: [joints.planar_motor.stiffness.y]
    reason: planar-motor in-plane loops, 20-150 Hz on the air-foot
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
  bearings.coarse_vertical.pads[0].at[1][0]:
    lower: 60 mm
    upper: 150 mm
    also: ["-bearings.coarse_vertical.pads[0].at[0][0]", "bearings.coarse_vertical.pads[0].at[3][0]", "-bearings.coarse_vertical.pads[0].at[2][0]"]
    reason: x half-spacing of the x-guide vertical pads, symmetric, inside the 330 mm carriage (< 165 mm)
  bearings.coarse_vertical.pads[1].at[1][0]:
    lower: 20 mm
    upper: 50 mm
    also: ["-bearings.coarse_vertical.pads[1].at[0][0]", "bearings.coarse_vertical.pads[1].at[3][0]", "-bearings.coarse_vertical.pads[1].at[2][0]"]
    reason: x half-spacing of the y-guide vertical pads, inside the 100 mm beam (< 50 mm)
  bearings.coarse_horizontal.pads[0].at[0][2]:
    lower: 10 mm
    upper: 60 mm
    also: ["bearings.coarse_horizontal.pads[0].at[1][2]", "bearings.coarse_horizontal.pads[0].at[2][2]", "bearings.coarse_horizontal.pads[0].at[3][2]"]
    reason: height of the x-guide side pads on the 65 mm high stator faces
  bearings.coarse_horizontal.pads[1].at[0][2]:
    lower: 135 mm
    upper: 205 mm
    also: ["bearings.coarse_horizontal.pads[1].at[1][2]", "bearings.coarse_horizontal.pads[1].at[2][2]", "bearings.coarse_horizontal.pads[1].at[3][2]"]
    reason: height of the y-guide side pads on the beam's 80 mm high faces (129.5-209.5 mm)
