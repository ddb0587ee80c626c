# Bob's MuJoCo world and simulation settings (bob_sim.core.world.WorldConfig).
physics:
  timestep: 0.004166666666666667   # s (1/240): 8 substeps per 30 Hz control step
  control_rate: 30.0               # Hz: policy/controller commands
  integrator: implicitfast         # implicit damping of the position servos
  iterations: 20
  gravity: [0.0, 0.0, -9.81]
floor:
  size: 60.0                       # m, half extent
  friction: [1.0, 0.005, 0.0001]
fall:
  # A fall: a body not listed here touches the floor, or the pelvis drops below min_pelvis_height.
  allowed_contacts: [right_foot, left_foot]
  min_pelvis_height: 0.3           # m
strike:
  default_min_speed: 1.5           # m/s toward the target for a hit (the original work's rule)
  limbs:                           # bodies that count for each limb name in a TaskGoal
    right_foot: [right_foot, right_shin, right_thigh]
    left_foot: [left_foot, left_shin, left_thigh]
    right_hand: [right_hand, right_forearm]
    left_hand: [left_hand, left_forearm]
  forbidden: [pelvis, torso, head]  # their touching the target fails the strike
render:
  width: 640
  height: 480
