# The air-bearing dual stage of Bao & Mao (2016), 4 bodies, 24 DOF: STRUCTURAL REVISION for
# calibration (issue 4; docs/calibration.md, "Structural revision"). It differs from
# configs/stage.yaml where marked "issue 4 revision": bolted steel ground feet instead of
# elastomer mounts, a self-aligning table mount (the paper's FE 'black springs'), the pad
# layout, masses and servo loops found by a bounded search. configs/stage.calibrated.yaml is
# calibrated from this file. The default stage stays configs/stage.yaml (see the note there).
#
#
# Frame: origin at the centre of the granite's top surface, x along the x linear motor,
# z up. Every value carries its unit. Values printed in the paper are marked [paper];
# everything else is marked [chosen] with the reasoning, because the PDF lost it (see
# ../shared/paper/FACTS.md). Bodies are numbered in the order listed (body 1 ... body 4).
#
# Stiffness units: the paper prints "75, 66, 100 N/mm"; this model reads them as N/um
# (docs/stiffness-units.md gives the evidence: with N/mm the fine stage's z bounce would be
# near 28 Hz instead of the table's 872-896 Hz, and typical aerostatic pads are tens of N/um).

name: Bao & Mao (2016) air-bearing dual stage (structural revision)
source: "X. Bao, J. Mao, Adv. Mech. Eng. 8(8) 2016, DOI 10.1177/1687814016664290"
# measurement points of the modal survey (`hammerlab run survey`), on the parts below
geometry: geometry              # the shipped configs/geometry.yaml (found by name from a copy elsewhere)

# Motor directions (x motor, y motor, planar motor x/y/rz): 'servo' closes the position
# loops (a powered stage, as in a hammer test of a stage under control, the default);
# 'free' leaves them unrestrained, giving 0 Hz rigid-body modes (stage switched off,
# floating on air).
motors: servo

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
        hollow_fraction: 0.6              # [chosen] U-channel track, about 40 % of the envelope is steel
  - name: coarse
    label: coarse stage (body 2)
    description: x-motor slider = y-motor stator [paper]
    parts:
      - name: x_slider_y_stator
        shape: box
        size: "[330, 280, 209] mm"        # [paper]
        center: "[0, -178, 169.5] mm"     # [chosen] riding on the x stator (its underside at z = 65 mm)
        density: 2700 kg/m^3              # [chosen] aluminium carriage
        hollow_fraction: 0.585            # [chosen] pocketed/ribbed carriage, 41 % metal: 21 kg with the y-motor coils and pad carriers it holds (issue 4 revision; was 0.75)
  - name: fine
    label: fine stage (body 3)
    description: y-motor slider + planar motor + table [paper]
    parts:
      - name: y_slider
        shape: box
        size: "[100, 900, 80] mm"         # length 900 mm [paper]; section 100 x 80 mm [chosen] (lost)
        center: "[0, 50, 169.5] mm"       # [chosen] passes through the y carriage (body 2)
        density: 2700 kg/m^3              # [chosen] aluminium beam
        hollow_fraction: 0.517            # [chosen] hollow extrusion, about half metal: thick walls for a 900 mm guide beam (issue 4 revision; was 0.6)
      - name: planar_motor
        shape: box
        size: "[310, 310, 40] mm"         # length 310 mm [paper]; square plan and 40 mm height [chosen]
        center: "[0, 105, 100.5] mm"      # [chosen] hung under the beam (its bottom at 129.5 mm), 7.5 mm clear of the table top (73 mm); issue 4 revision, was 109.5
        density: 7850 kg/m^3              # [chosen] coils and back iron
        hollow_fraction: 0.4              # [chosen]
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
        hollow_fraction: 0.3              # [chosen] vacuum chamber, vents and feed channels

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
        # [chosen] 4 of the 8 x-guide pads vertical (FACTS: likely 4 + 4), at the corners of
        # a 194 x 121 mm pad pattern under the carriage, inside the 330 mm carriage and on the
        # 210 mm stator (issue 4 revision; was 240 x 140 mm)
        at: "[[-97, -238.3, 65], [97, -238.3, 65], [-97, -117.7, 65], [97, -117.7, 65]] mm"
      - name: y_guide_vertical
        stator: coarse
        slider: fine
        carried_by: coarse    # [chosen] the pads sit in the short carriage and ride the 900 mm beam
        normal: +Z
        # [chosen] under the beam, x = +-27.9 mm on its 100 mm width, y = -178 +- 112 mm: near both
        # ends of the 280 mm carriage, the longest base it allows (issue 4 revision; was +-35, +-100)
        at: "[[-27.9, -290, 129.5], [27.9, -290, 129.5], [-27.9, -66, 129.5], [27.9, -66, 129.5]] mm"
  coarse_horizontal:
    stiffness: 66 N/um        # [paper] printed 66 N/mm, read as N/um
    damping_ratio: 0.0117     # [paper]
    pads:
      - name: x_guide_horizontal
        stator: base
        slider: coarse
        normal: +Y
        # [chosen] on the two side faces of the x stator (y = -283 and -73 mm), x = +-96.7 mm, high on
        # the 65 mm faces (59.1 mm), where the carriage's side skirts reach (issue 4 revision; was +-120, 32.5)
        at: "[[-96.7, -283, 59.1], [96.7, -283, 59.1], [-96.7, -73, 59.1], [96.7, -73, 59.1]] mm"
      - name: y_guide_horizontal
        stator: coarse
        slider: fine
        carried_by: coarse
        normal: +X
        # [chosen] on the beam's side faces (x = +-50 mm), y = -178 +- 94.5 mm, near the beam's top
        # edge (204.7 mm of 129.5-209.5): the carriage's upper pad row (issue 4 revision; was z 169.5, y +-100)
        at: "[[-50, -272.5, 204.7], [-50, -83.5, 204.7], [50, -272.5, 204.7], [50, -83.5, 204.7]] mm"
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
          radius: 93 mm        # [chosen] on the 80-117 mm bearing land inside the 234 mm foot, a little inside its middle (issue 4 revision; was 98.5)
          count: 12
          start_angle: 15 deg

joints:
  ground_mounts:
    role: mount
    between: [ground, base]
    description: the base is bolted to the ground [paper]; four bolted mounts
    # [chosen] issue 4 revision: the paper says bolted, so steel bolted feet, not elastomer
    # levelling pads (was 5 / 2 N/um): an M20 bolt clamping a 100 mm foot is about EA/L =
    # 500 N/um axially; 444 N/um per foot vertical, lateral (shear of a friction-locked
    # contact) about a fifth of it, 96.4 N/um. Feet at +-270 x +-238 mm: 100 mm in from the
    # granite's x ends, 45 mm from its y edges (was +-320 x +-233)
    at: "[[-270, -238, -100], [270, -238, -100], [-270, 238, -100], [270, 238, -100]] mm"
    stiffness: {x: 96.4 N/um, y: 96.4 N/um, z: 444 N/um}
    damping_ratio: 0.02       # [chosen] bolted steel joint (was 0.05 for elastomer pads): loss factor about 0.04, as the table_mount's bolted value
  x_motor:
    role: motor
    between: [base, coarse]
    carried_by: coarse
    description: x linear motor position loop
    # [chosen] k = m (2 pi f)^2: 0.535 N/um on the ~70 kg it moves is a ~14 Hz position loop,
    # a soft, low-bandwidth loop as for a hammer test at standstill (issue 4 revision; was 4 N/um)
    at: "[0, -178, 32.5] mm"
    stiffness: {x: 0.535 N/um}
    damping_ratio: 0.3        # [chosen] a PID loop near its bandwidth is well damped
  y_motor:
    role: motor
    between: [coarse, fine]
    carried_by: coarse
    description: y linear motor position loop
    at: "[0, -178, 169.5] mm" # [chosen] in the carriage, on the beam axis
    stiffness: {y: 2.91 N/um} # [chosen] ~40 Hz on the ~45 kg it moves (issue 4 revision; was 3 N/um)
    damping_ratio: 0.3
  table_mount:
    role: structural
    between: [fine, air_foot]
    carried_by: air_foot
    description: the table is mounted directly on the air-foot [paper]; its vertical load path
    at: "[0, 105, 40] mm"
    # [chosen] issue 4 revision: the paper's black springs are structural flexibility from FE
    # runs it does not publish. Here the table sits on the air-foot through a self-aligning
    # mount (usual for air-foot fine stages, so that the film stays parallel to the granite
    # despite table-flatness and assembly errors): axially stiff, 1070 N/um (a short post or
    # flexure), stiff in roll about x (7.1e5 N m/rad, a blade-flexure pair spread across y)
    # and compliant in pitch about y (1.37e4 N m/rad, the hinge axis along y so that the foot
    # follows the granite along the x travel). Was a rigid bolted interface (2000 N/um,
    # 2e6 N m/rad). The weakest assumption of the model; calibrated (configs/calibration.yaml).
    stiffness: {z: 1070 N/um}
    rotational_stiffness: {rx: 7.1e5 N m/rad, ry: 1.37e4 N m/rad}
    damping_ratio: 0.02       # [chosen] bolted joint
  planar_motor:
    role: motor
    between: [fine, air_foot]
    carried_by: air_foot
    description: planar motor in-plane loops (x, y, rz) between the y slider and the fine stage
    at: "[0, 105, 40] mm"
    # [chosen] issue 4 revision (was 1 N/um, 1e4 N m/rad): 2.12 N/um in-plane and 2410 N m/rad
    # in yaw, loops of about 130 Hz and 50 Hz on the ~3.2 kg air-foot and its yaw inertia
    stiffness: {x: 2.12 N/um, y: 2.12 N/um}
    rotational_stiffness: {rz: 2410 N m/rad}
    damping_ratio: 0.3
