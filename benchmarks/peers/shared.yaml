# The shared problem of the speed benchmark (issue 12): the BlueROV2 of the URBL paper
# (vehicles/bluerov2/urbl.yaml: same URDF, same links, masses, volumes and drag) as urblc
# flies it, with each T200 replaced by a LINEAR table thruster: thrust = F_max · x, x the
# command after a first-order lag of 0.1 s (the urbl overlay's), no motor or rotor
# dynamics. F_max = 46.46 N is the fitted t200 preset's steady bollard thrust at full
# forward command on the urbl overlay's 14.8 V supply. Deep water (no surface, no floor),
# so the only forces are gravity, the field's buoyancy and linear drag, and the thrusters:
# benchmarks/peers/mujoco_peer.py builds the same problem in MuJoCo and checks they agree.
name: bluerov2-shared
description: BlueROV2 (urbl links) with six linear lagged thrusters, deep water (benchmark peer)
urdf: ../../urdf/bluerov2.urdf
profiles: ../../vehicles/bluerov2/profiles

water:
  density: 1000.0   # [kg/m³]
  gravity: 9.81     # [m/s²]

defaults:
  link:
    drag_coefficient: 115.0  # ν [N·s/m³]
    rotational_drag: 0.1     # k [N·m·s/rad]

links:
  # HDPE frame, 970 kg/m³
  bottom_plate: {density: 970.0, drag_area: 0.0300}
  side_plate_left: {density: 970.0, drag_area: 0.0376}
  side_plate_right: {density: 970.0, drag_area: 0.0376}
  top_plate_front_left: {density: 970.0, drag_area: 0.0048}
  top_plate_front_right: {density: 970.0, drag_area: 0.0048}
  top_plate_rear_left: {density: 970.0, drag_area: 0.0048}
  top_plate_rear_right: {density: 970.0, drag_area: 0.0048}
  # fairing + polyurethane foam
  fairing_front_left: {density: 288.0, drag_area: 0.0073}
  fairing_front_right: {density: 288.0, drag_area: 0.0073}
  fairing_rear_left: {density: 288.0, drag_area: 0.0073}
  fairing_rear_right: {density: 288.0, drag_area: 0.0073}
  # enclosures
  electronics_enclosure: {density: 925.0, drag_area: 0.0296}
  battery_enclosure: {density: 830.0, drag_area: 0.0211}
  # lead ballast, 11.34 g/cm³
  ballast_1: {density: 11340.0, drag_area: 0.0008}
  ballast_2: {density: 11340.0, drag_area: 0.0008}
  ballast_3: {density: 11340.0, drag_area: 0.0008}
  ballast_4: {density: 11340.0, drag_area: 0.0008}
  ballast_5: {density: 11340.0, drag_area: 0.0008}
  # lights
  lumen_1: {density: 1000.0, drag_area: 0.0010}
  lumen_2: {density: 1000.0, drag_area: 0.0010}
  lumen_3: {density: 1000.0, drag_area: 0.0010}
  lumen_4: {density: 1000.0, drag_area: 0.0010}
  # T200 housings, 1.88 g/cm³
  thruster_1: {density: 1880.0, drag_area: 0.0100}
  thruster_2: {density: 1880.0, drag_area: 0.0100}
  thruster_3: {density: 1880.0, drag_area: 0.0100}
  thruster_4: {density: 1880.0, drag_area: 0.0100}
  thruster_5: {density: 1880.0, drag_area: 0.0100}
  thruster_6: {density: 1880.0, drag_area: 0.0100}

# Paper Fig. 9 layout and axes, as vehicles/bluerov2/urbl.yaml; linear tables, F_max 46.46 N.
thrusters:
  t1:
    link: thruster_1
    axis: [0.7071068, 0.7071068, 0.0]
    direction: 1
    model: table
    supply: {voltage: 14.8, lag: 0.1, dead_band: 0.0}  # [V], [s], [1]
    table: {command: [-1.0, 1.0], thrust: [-46.46, 46.46]}  # [1], [N]
  t2:
    link: thruster_2
    axis: [0.7071068, -0.7071068, 0.0]
    direction: -1
    model: table
    supply: {voltage: 14.8, lag: 0.1, dead_band: 0.0}  # [V], [s], [1]
    table: {command: [-1.0, 1.0], thrust: [-46.46, 46.46]}  # [1], [N]
  t3:
    link: thruster_3
    axis: [0.7071068, -0.7071068, 0.0]
    direction: 1
    model: table
    supply: {voltage: 14.8, lag: 0.1, dead_band: 0.0}  # [V], [s], [1]
    table: {command: [-1.0, 1.0], thrust: [-46.46, 46.46]}  # [1], [N]
  t4:
    link: thruster_4
    axis: [0.7071068, 0.7071068, 0.0]
    direction: -1
    model: table
    supply: {voltage: 14.8, lag: 0.1, dead_band: 0.0}  # [V], [s], [1]
    table: {command: [-1.0, 1.0], thrust: [-46.46, 46.46]}  # [1], [N]
  t5:
    link: thruster_5
    axis: [0.0, 0.0, 1.0]
    direction: -1
    model: table
    supply: {voltage: 14.8, lag: 0.1, dead_band: 0.0}  # [V], [s], [1]
    table: {command: [-1.0, 1.0], thrust: [-46.46, 46.46]}  # [1], [N]
  t6:
    link: thruster_6
    axis: [0.0, 0.0, 1.0]
    direction: 1
    model: table
    supply: {voltage: 14.8, lag: 0.1, dead_band: 0.0}  # [V], [s], [1]
    table: {command: [-1.0, 1.0], thrust: [-46.46, 46.46]}  # [1], [N]

simulation:
  step: 1.0             # [s] largest step; the error control shortens it where needed
  control_period: 0.02  # [s] commands sampled at 50 Hz
  output_period: 0.1    # [s] rows at 10 Hz
  tolerance: 7.0e-5     # local error per step: 0.47 mm over the 60 s forward profile, so
                        # that the default run is at the benchmark's equal accuracy (0.5 mm)

initial:
  position: [0.0, 0.0, -60.0]  # [m] 60 m down, at rest: the forward profile climbs 38 m (it
                               # pitches nose-up) and stays submerged
