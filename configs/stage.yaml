# The air-bearing ultra-precision dual stage of Bao & Mao (2016) as the paper builds it:
# 4 rigid bodies, 24 DOF, air bearings as sliding springs, the x stator bolted to the
# ground, open loop (no servo), damping "with only structural damping".
#
# Frame: origin at the centre of the granite's top surface, x along the x linear motor,
# z up. Every value carries its unit and says where it comes from:
#   [paper]      printed in the paper;
#   [derived]    from the paper's dimensions or physics, with the reasoning;
#   [chosen]     the paper lost it and it is not fitted: the reasoning is given;
#   [identified] the paper lost it and it is fitted to the paper's simulation column of
#                Table 2 (`hammerlab calibrate --config stage --params calibration
#                --reference simulation`), bounds and 1-sigma in configs/calibration.yaml
#                and docs/calibration.md.
# Bodies are numbered in the order listed (body 1 ... body 4).
#
# Stiffness units: the paper prints "75, 66, 100 N/mm"; this model reads them as N/um
# (docs/stiffness-units.md: with N/mm the fine stage's z bounce would be near 28 Hz instead
# of the table's 872-896 Hz, and typical aerostatic pads are tens of N/um).
#
# Extensions (physics the paper does not have) live in their own configs: stage.servo.yaml
# (position loops closed, elastomer mounts), stage.film.yaml and stage.dynamic.yaml (the
# gas-film solver's stiffness).

name: Bao & Mao (2016) air-bearing dual stage
source: "X. Bao, J. Mao, Adv. Mech. Eng. 8(8) 2016, DOI 10.1177/1687814016664290"
# measurement points of the modal survey (`hammerlab run survey`), on the parts below
geometry: geometry              # the shipped configs/geometry.yaml (found by name from a copy elsewhere)

# The paper's model is open loop [paper: eq. 2 has no control term]: the motor directions
# are free, so the stage has two rigid-body modes at 0 Hz, along x (coarse and fine stage
# together) and along y (the fine stage); no command matches them to a table row.
motors: free

# This stage models the paper's simulation column of Table 2 (its own model); every command
# assigns table rows against that column and shows the error against both.
table_column: simulation

pose:
  x: 0 mm
  y: 0 mm

pose_axes:
  x:
    direction: +X
    bodies: [coarse, fine, air_foot]   # the x slider carries the y axis and the fine stage
    travel: "[-150, 150] mm"           # [chosen] x stator 585 mm long, slider 330 mm: +-127 mm fits; rounded up to allow the overhang the bearings tolerate
  y:
    direction: +Y
    bodies: [fine, air_foot]
    travel: "[-80, 80] mm"             # [chosen] keeps the 900 mm beam inside the 280 mm y carriage

bodies:
  - name: base
    label: base (body 1)
    description: granite base + x linear-motor stator, bolted to the ground [paper]
    parts:
      - name: granite
        shape: box
        size: "[740, 566, 100] mm"        # [paper]
        center: "[0, 0, -50] mm"
        density: 2700 kg/m^3              # [chosen] black granite for metrology bases, 2650-3000 kg/m^3
      - name: x_stator
        shape: box
        size: "[585, 210, 65] mm"         # [paper]
        center: "[0, -178, 32.5] mm"      # [chosen] along the -y edge of the granite, leaving the rest for the fine stage
        density: 7850 kg/m^3              # [chosen] steel magnet track
        hollow_fraction: 0.4901259      # [identified] U-channel track: the metal share of the envelope (bounds 0.3-0.9)
  - name: coarse
    label: coarse stage (body 2)
    description: x-motor slider = y-motor stator [paper]
    parts:
      - name: x_slider_y_stator
        shape: box
        size: "[330, 280, 209] mm"        # [paper]
        center: "[0, -178, 169.5] mm"     # [chosen] riding on the x stator (its underside at z = 65 mm)
        density: 2700 kg/m^3              # [chosen] aluminium carriage
        hollow_fraction: 0.4951414      # [identified] pocketed/ribbed carriage (bounds 0.3-0.9: 10-70 % metal)
  - name: fine
    label: fine stage (body 3)
    description: y-motor slider + planar motor + table [paper]
    parts:
      - name: y_slider
        shape: box
        size: "[100, 900, 80] mm"         # length 900 mm [paper]; section 100 x 80 mm [chosen] (lost)
        center: "[0, 50, 169.5] mm"       # [chosen] passes through the y carriage (body 2)
        density: 2700 kg/m^3              # [chosen] aluminium beam
        hollow_fraction: 0.3319741        # [identified] hollow extrusion (bounds 0.2-0.9)
      - name: planar_motor
        shape: box
        size: "[310, 310, 40] mm"         # length 310 mm [paper]; square plan and 40 mm height [chosen]
        center: "[0, 105, 102.2141] mm"     # [identified] height: hung under the beam, above the table (bounds 95-125 mm)
        density: 7850 kg/m^3              # [chosen] coils and back iron
        hollow_fraction: 0.6774404          # [identified] (bounds 0-0.8)
      - name: table
        shape: box
        size: "[288, 319, 33] mm"         # [paper]
        center: "[0, 105, 56.5] mm"       # [chosen] mounted on the air-foot [paper]
        density: 2700 kg/m^3              # [chosen] aluminium
  - name: air_foot
    label: air-foot (body 4)
    description: annular air bearing with vacuum preload chamber [paper]
    parts:
      - name: air_foot
        shape: cylinder
        diameter: 234 mm                  # [paper]
        length: 40 mm                     # [chosen] (lost)
        axis: z
        center: "[0, 105, 20] mm"         # [chosen] centred on the free part of the granite
        density: 2700 kg/m^3              # [chosen] aluminium
        hollow_fraction: 0.1079698          # [identified] vacuum chamber, vents and feed channels (bounds 0-0.7)

# Named points for excitation and response. The paper's Figure 7 positions were lost; these
# are [chosen] so that each test sees the modes the paper says it shows (configs/tests/).
points:
  y_stator_top:
    body: coarse
    at: "[120, -88, 274] mm"
    description: top of the y-motor stator, off-centre in x and y so rx and ry show
  y_stator_side:
    body: coarse
    at: "[130, -38, 250] mm"
    description: +y face of the coarse stage, high and off-centre in x (Y hits show rx, rz)
  y_stator_end:
    body: coarse
    at: "[165, -120, 250] mm"
    description: +x face of the coarse stage, high and off-centre in y (X hits show ry, rz)
  y_slider_top:
    body: fine
    at: "[30, 260, 209.5] mm"
    description: top of the y-motor slider (beam), between the carriage and the fine stage
  table_corner:
    body: fine
    at: "[120, 240, 73] mm"
    description: top face of the table near a corner (Z hits show the fine stage rx, ry)
  table_centre:
    body: fine
    at: "[0, 105, 73] mm"
    description: centre of the table's top face

bearings:
  coarse_vertical:
    stiffness: 75 N/um        # [paper] printed 75 N/mm, read as N/um
    damping_ratio: 0.0097     # [paper]
    pads:
      - name: x_guide_vertical
        stator: base
        slider: coarse
        normal: +Z
        # [chosen] 4 of the 8 x-guide pads vertical (FACTS: the split was lost, likely 4 + 4);
        # [identified] their rectangle under the carriage, about the carriage's centre line
        offset: "[0, -178, 65] mm"
        at: "[[-149.8886, -77.70888, 0], [149.8886, -77.70888, 0], [-149.8886, 77.70888, 0], [149.8886, 77.70888, 0]] mm"
      - name: y_guide_vertical
        stator: coarse
        slider: fine
        carried_by: coarse    # [chosen] the pads sit in the short carriage and ride the 900 mm beam
        normal: +Z
        # [identified] under the beam (x within its 100 mm width), along the 280 mm carriage
        offset: "[0, -178, 129.5] mm"
        at: "[[-16.83995, -52.14851, 0], [16.83995, -52.14851, 0], [-16.83995, 52.14851, 0], [16.83995, 52.14851, 0]] mm"
  coarse_horizontal:
    stiffness: 66 N/um        # [paper] printed 66 N/mm, read as N/um
    damping_ratio: 0.0117     # [paper]
    pads:
      - name: x_guide_horizontal
        stator: base
        slider: coarse
        normal: +Y
        # [chosen] on the two side faces of the x stator (y = -283 and -73 mm);
        # [identified] their spacing along x and height on the 65 mm faces
        offset: "[0, 0, 0] mm"
        at: "[[-82.42563, -283, 45.42035], [82.42563, -283, 45.42035], [-82.42563, -73, 45.42035], [82.42563, -73, 45.42035]] mm"
      - name: y_guide_horizontal
        stator: coarse
        slider: fine
        carried_by: coarse
        normal: +X
        # [chosen] on the beam's side faces (x = +-50 mm); [identified] their spacing along
        # the carriage and height on the beam's 80 mm faces (129.5-209.5 mm)
        offset: "[0, -178, 0] mm"
        at: "[[-50, -115.6595, 189.0578], [-50, 115.6595, 189.0578], [50, -115.6595, 189.0578], [50, 115.6595, 189.0578]] mm"
  air_foot:
    stiffness: 100 N/um       # [paper] printed 100 N/mm, read as N/um
    damping_ratio: 0.0074     # [paper]
    pads:
      - name: air_foot_restrictor
        stator: base
        slider: air_foot
        normal: +Z
        ring:                  # 12 compound restrictors [paper], symmetric [paper]
          center: "[0, 105, 0] mm"
          radius: 97.49503 mm  # [identified] the restrictor circle inside the 234 mm foot (bounds 60-112 mm)
          count: 12
          start_angle: 15 deg

# The paper's black springs: structural flexibility "fixed at both ends", stiffness from
# FE runs it does not publish [paper]; all [identified]. Structural damping: a bolted steel
# joint dissipates 1-3 % of critical (Beards, "Structural Vibration: Analysis and Damping",
# 1996, ch. 4: bolted and riveted joints; Ungar's joint loss factors 0.02-0.06); 0.02 is
# [chosen] in that range, the only damping here that is not the bearings' [paper] values.
joints:
  ground_bolts:
    role: mount
    between: [ground, base]
    description: the x stator is fixed on the ground through bolts [paper]; four bolted feet under the granite
    # [identified] the feet's place under the 740 x 566 mm granite (bounds: x 150-360 mm,
    # y 120-275 mm) and each foot's stiffness (bounds 50-5000 N/um: a bolted foot on a
    # concrete floor, from a compliant plinth to an M24 clamp)
    at: "[[-258.0666, -146.3166, -100], [258.0666, -146.3166, -100], [-258.0666, 146.3166, -100], [258.0666, 146.3166, -100]] mm"
    stiffness: {x: 2018.074 N/um, y: 2018.074 N/um, z: 61.76506 N/um}
    damping_ratio: 0.02       # [chosen] bolted steel joint (see above)
  table_mount:
    role: structural
    between: [fine, air_foot]
    carried_by: air_foot
    description: the table is mounted on the air-foot directly [paper]; the black spring of that interface
    at: "[0, 105, 40] mm"
    # [identified] translation 50-20000 N/um, rotation 1e4-2e7 N m/rad
    stiffness: {x: 115.563 N/um, y: 115.563 N/um, z: 9782.406 N/um}
    rotational_stiffness: {rx: 11031.28 N m/rad, ry: 11031.28 N m/rad, rz: 1.608466e+07 N m/rad}
    damping_ratio: 0.02       # [chosen] bolted joint (see above)
