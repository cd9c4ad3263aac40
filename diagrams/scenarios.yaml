# Named scenarios for diagrams.scenario.load_scenario (each layered over the Scenario
# defaults). Run a mission of one: python scripts/run_mission.py --scenario
# diagrams/scenarios.yaml --name Table7_3auto [--world world4 ...] (flags override it).
Defaults: {}

# Every field set, to keep the loader and builders honest.
OneOfEverything:
  world: world3
  world_seed: 2
  robots:
    - {number: 1, heading: east}
    - {number: 2, heading: north}
  random_seed: 7
  simulation_duration: 0.2
  simulator_config:
    target_realtime_rate: 0.0
    publish_every_time_step: false
  plant_config:
    time_step: 0.01
    discrete_contact_approximation: sap
    contact_model: point
  ins:
    sigma_position: 0.004
    sigma_angle: 0.004
    drift_sigma: 0.001
    period: 0.02
  wheel_sensors:
    encoder_noise: 0.005
    battery_capacity: 500000.0
    initial_charge_fraction: 0.9
    idle_power: 10.0
    drive_efficiency: 0.75
    copper_loss: 0.4
    period: 0.02
  move:
    speed_profile: thesis
    forward_speed: 0.5
    rotate_speed: 0.4
    stuck_timeout: 4.0
  meshcat: false
  max_wheel_speed: 6.0
  senses: true
  categorizer:
    edge_margin: 0.05
  victim_sensor:
    hfov: 1.2
    period: 0.5
  frontier_map:
    min_points_beyond_edge: 10
  monitor:
    period: 0.5
  map_visualizer: {period: 1.0}
  point_clouds: false
  executive:
    control_mode: semi-autonomous
    learn: false
    centre_offset: null
  task:
    control_mode: semi-autonomous
    reclaim_margin: null
    rewards: {step: -2.0}
  operator:
    delay_s: 5.0
    max_steps: 3

# The mission of scripts/run_mission.py with no other choice: World 3, one robot, autonomous,
# the scripted operator off, 1500 simulated s.
Mission:
  world: world3
  simulation_duration: 1500.0

# Thesis Table 7 (scripts/table7.py runs each on Worlds 1-4; world3 here): one robot
# autonomous, one robot semi-autonomous (the scripted operator answers Human Control), and a
# team of three autonomous.
Table7_1auto:
  world: world3
  simulation_duration: 2500.0

Table7_1semi:
  world: world3
  simulation_duration: 2500.0
  executive: {control_mode: semi-autonomous}
  task: {control_mode: semi-autonomous}
  operator: {delay_s: 30.0, max_steps: 6}

Table7_3auto:
  world: world3
  simulation_duration: 2500.0
  robots: [{number: 1}, {number: 2}, {number: 3}]

# Section 6.1's four experiments (scripts/experiments.py runs each on its world kind:
# structured Worlds 1-2, unstructured Worlds 3-4).
Sec61_1auto_struct:
  world: world1
  simulation_duration: 1800.0

Sec61_1semi_unstruct:
  world: world3
  simulation_duration: 1800.0
  executive: {control_mode: semi-autonomous}
  task: {control_mode: semi-autonomous}
  operator: {delay_s: 30.0, max_steps: 6}

Sec61_3auto_struct:
  world: world1
  simulation_duration: 1800.0
  robots: [{number: 1}, {number: 2}, {number: 3}]

Sec61_3semi_unstruct:
  world: world3
  simulation_duration: 1800.0
  robots: [{number: 1}, {number: 2}, {number: 3}]
  executive: {control_mode: semi-autonomous}
  task: {control_mode: semi-autonomous}
  operator: {delay_s: 30.0, max_steps: 6}

# The Figure 13 experiment (scripts/error_convergence.py). Small rubble piles differ: the robot
# straddles some (pieces between its wheel tracks) and hardly deviates; the pile of world_seed 4
# is climbed by the wheels. Full runs with world seeds 0-5 (5 ms plant step, 5 N m wheels,
# generator of 2026-12-13): peak error after the rubble 0.5-1.3 cm for seeds 0-3 and 5; seed 4's
# pile yaws the robot ~35 deg: 20.4 cm, back below the flat-floor bound (1.1 cm; mean 0.19 cm)
# after 3 movements (with the former 12 N m wheels 0.5-4.0 cm, seed 4 the largest, 3.2 cm).
# Regenerated rubble or another wheel torque changes these numbers. At the 10 ms step (the
# default since 2026-12-21) seed 4: peak 8.8 cm, back below the bound after 2 movements.
Fig13:
  world: worlds/fig13_corridor.yaml
  world_seed: 4

# The same with Table 4's wheel speeds (0.3 rad/s).
Fig13Thesis:
  world: worlds/fig13_corridor.yaml
  world_seed: 4
  move: {speed_profile: thesis}

# Section 6.1's controls: the autonomous runs in the unstructured worlds.
Sec61_1auto_unstruct:
  world: world3
  simulation_duration: 1800.0

Sec61_3auto_unstruct:
  world: world3
  simulation_duration: 1800.0
  robots: [{number: 1}, {number: 2}, {number: 3}]
