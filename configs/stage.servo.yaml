# EXTENSION, not the paper's model: the Bao & Mao (2016) dual stage with its position loops
# closed and the granite on elastomer levelling mounts. The paper's own model (open loop,
# base bolted to the ground, structural damping only) is configs/stage.yaml; this file is
# this project's what-if of a powered stage on soft feet, kept for comparison. The servo
# "springs" (zeta 0.3) and the elastomer mounts (zeta 0.05) are physics the paper does not
# have: 11 of its modes below 107 Hz hold most of their strain energy in them, and it does
# not reproduce the paper's Table 2 (`hammerlab modes --config stage.servo --compare`).
#
# Frame: origin at the centre of the granite's top surface, x along the x linear motor,
# z up. Every value carries its unit. Values printed in the paper are marked [paper];
# everything else is marked [chosen] with the reasoning (../shared/paper/FACTS.md).
#
# Stiffness units: the paper prints "75, 66, 100 N/mm"; this model reads them as N/um
# (docs/stiffness-units.md).

name: Bao & Mao (2016) air-bearing dual stage, servo loops closed, elastomer mounts (extension)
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
        hollow_fraction: 0.75             # [chosen] pocketed/ribbed carriage; gives 13 kg, typical of 300 mm air-bearing carriages
  - name: fine
    label: fine stage (body 3)
    description: y-motor slider + planar motor + table [paper]
    parts:
      - name: y_slider
        shape: box
        size: "[100, 900, 80] mm"         # length 900 mm [paper]; section 100 x 80 mm [chosen] (lost)
        center: "[0, 50, 169.5] mm"       # [chosen] passes through the y carriage (body 2)
        density: 2700 kg/m^3              # [chosen] aluminium beam
        hollow_fraction: 0.6              # [chosen] hollow extrusion
      - name: planar_motor
        shape: box
        size: "[310, 310, 40] mm"         # length 310 mm [paper]; square plan and 40 mm height [chosen]
        center: "[0, 105, 109.5] mm"      # [chosen] hung under the beam, above the table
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
        # a 240 x 140 mm pad pattern under the carriage
        at: "[[-120, -248, 65], [120, -248, 65], [-120, -108, 65], [120, -108, 65]] mm"
      - name: y_guide_vertical
        stator: coarse
        slider: fine
        carried_by: coarse    # [chosen] the pads sit in the short carriage and ride the 900 mm beam
        normal: +Z
        at: "[[-35, -278, 129.5], [35, -278, 129.5], [-35, -78, 129.5], [35, -78, 129.5]] mm"
  coarse_horizontal:
    stiffness: 66 N/um        # [paper] printed 66 N/mm, read as N/um
    damping_ratio: 0.0117     # [paper]
    pads:
      - name: x_guide_horizontal
        stator: base
        slider: coarse
        normal: +Y
        # [chosen] on the two side faces of the x stator (y = -283 and -73 mm)
        at: "[[-120, -283, 32.5], [120, -283, 32.5], [-120, -73, 32.5], [120, -73, 32.5]] mm"
      - name: y_guide_horizontal
        stator: coarse
        slider: fine
        carried_by: coarse
        normal: +X
        at: "[[-50, -278, 169.5], [-50, -78, 169.5], [50, -278, 169.5], [50, -78, 169.5]] mm"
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
          radius: 98.5 mm      # [chosen] middle of an 80-117 mm bearing land inside the 234 mm foot
          count: 12
          start_angle: 15 deg

joints:
  ground_mounts:
    role: mount
    between: [ground, base]
    description: the base is bolted to the ground [paper]; four bolted levelling mounts
    # [chosen] bolted levelling feet with elastomer pads: catalogue values 1-20 N/um
    # vertical, lateral about a third of that; the four feet at the granite's corners
    at: "[[-320, -233, -100], [320, -233, -100], [-320, 233, -100], [320, 233, -100]] mm"
    stiffness: {x: 2 N/um, y: 2 N/um, z: 5 N/um}
    damping_ratio: 0.05       # [chosen] elastomer pad, loss factor about 0.1
  x_motor:
    role: motor
    between: [base, coarse]
    carried_by: coarse
    description: x linear motor position loop
    # [chosen] a ~45 Hz position loop on the ~50 kg it moves: k = m (2 pi f)^2 = 4 N/um
    at: "[0, -178, 32.5] mm"
    stiffness: {x: 4 N/um}
    damping_ratio: 0.3        # [chosen] a PID loop near its bandwidth is well damped
  y_motor:
    role: motor
    between: [coarse, fine]
    carried_by: coarse
    description: y linear motor position loop
    at: "[0, -178, 169.5] mm" # [chosen] in the carriage, on the beam axis
    stiffness: {y: 3 N/um}    # [chosen] ~45 Hz on the ~38 kg it moves
    damping_ratio: 0.3
  table_mount:
    role: structural
    between: [fine, air_foot]
    carried_by: air_foot
    description: the table is mounted directly on the air-foot [paper]; its vertical load path
    at: "[0, 105, 40] mm"
    # [chosen] the paper's black springs came from FE runs it does not publish: a bolted
    # 234 mm interface, 2000 N/um and 2 MN m/rad, keeps this joint's own modes above 2 kHz
    stiffness: {z: 2000 N/um}
    rotational_stiffness: {rx: 2.0e6 N m/rad, ry: 2.0e6 N m/rad}
    damping_ratio: 0.02       # [chosen] bolted joint
  planar_motor:
    role: motor
    between: [fine, air_foot]
    carried_by: air_foot
    description: planar motor in-plane loops (x, y, rz) between the y slider and the fine stage
    at: "[0, 105, 40] mm"
    stiffness: {x: 1 N/um, y: 1 N/um}
    rotational_stiffness: {rz: 1.0e4 N m/rad}   # [chosen] ~100 Hz loops on the air-foot
    damping_ratio: 0.3
