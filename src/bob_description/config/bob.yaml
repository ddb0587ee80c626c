# Bob: the one source of truth for his body. `./bob description generate` writes
# urdf/bob.urdf (ROS, RViz) and mjcf/bob.xml (MuJoCo) from this file; a test
# regenerates both and checks they match what is committed and agree with each other.
#
# Frames: Z up, X forward, Y left (REP 103). Units: metres, kilograms; joint
# ranges in degrees (converted to radians in both outputs). At zero joint angles
# Bob stands upright with arms hanging (DeepMimic's rest pose), so DeepMimic clips
# transfer joint for joint.
#
# Sources:
# - Layout: DeepMimic's 15-joint humanoid (shared/data/deepmimic/characters/*.txt),
#   28 actuated hinges; wrists fixed as in DeepMimic.
# - Segment lengths: Winter, "Biomechanics and Motor Control of Human Movement"
#   (4th ed., 2009), segment lengths as fractions of height H, with H = 1.73 m
#   (the original Bob's height). Thigh 0.245 H, shank 0.246 H, ankle height
#   0.039 H, upper arm 0.186 H, forearm 0.146 H, foot length 0.152 H.
#   The original Bob (bob.txt) has a 0.45 m thigh and 0.37 m shank, far from
#   human proportions; we use Winter's, which keep his 0.88-0.90 m leg length.
# - Segment masses: de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's
#   segment inertia parameters", male fractions, total 65 kg: head+neck 6.94 %,
#   trunk 43.46 % (lower trunk 11.17 % -> pelvis, middle+upper 32.29 % -> torso),
#   upper arm 2.71 %, forearm 1.62 %, hand 0.61 %, thigh 14.16 %, shank 4.33 %,
#   foot 1.37 %. Inertias come from the collision shapes at those masses.
# - Left/right symmetry: the original Bob's right thigh capsule (0.35 m) is longer
#   than his left (0.30 m), a slip; here every right segment mirrors the left.
# - Ranges of motion: AAOS normal joint ranges, widened where the shipped clips
#   (DeepMimic backflip/sideflip/spinkick/roll) need it; see the comment per joint.
# - PD gains: DeepMimic's humanoid3d controller (kp, kd = kp/10), raised for Bob's
#   larger mass; torque limits in the range of measured human peak joint torques.

name: bob
total_mass_check: [58.0, 70.0]     # kg; a test keeps the sum in this range

materials:
  skin: [0.87, 0.72, 0.60, 1.0]
  shirt: [0.47, 0.55, 0.69, 1.0]
  trousers: [0.25, 0.30, 0.40, 1.0]
  shoes: [0.15, 0.15, 0.15, 1.0]

defaults:
  armature: 0.02        # kg m^2 per hinge; keeps stiff PD stable at large time steps
  damping: 1.0          # N m s/rad passive joint damping
  friction: [1.0, 0.02, 0.01]

# Hinge order per 3-DoF joint is intrinsic, parent to child: R = R1 @ R2 @ R3.
# The middle hinge is the one whose +-90 deg (gimbal lock) the motions reach least,
# chosen per joint over all 12 DeepMimic clips (largest |middle angle| seen: chest
# YZX 24 deg, neck YXZ 41, hip YZX 47, ankle YXZ 38, shoulder XZY 72; the other
# orders reach 80-89 deg on hips and shoulders during flips).
# Every link named right_* is mirrored (y -> -y) into left_*: positions flip y,
# hinge ranges about x and z flip sign, so Bob is symmetric by construction.
mirror: {from: right_, to: left_}

links:
  - name: pelvis
    parent: null              # floating base: world -> pelvis is published by the simulator
    mass: 7.26
    material: trousers
    shapes:
      - {type: capsule, from: [0.0, -0.07, 0.04], to: [0.0, 0.07, 0.04], radius: 0.095}

  - name: torso
    parent: pelvis
    joint: {name: chest, pos: [0.0, 0.0, 0.24]}
    hinges:
      - {axis: y, range: [-40, 90]}     # flexion (+: bend forward)
      - {axis: z, range: [-60, 60]}     # axial twist
      - {axis: x, range: [-45, 45]}     # lateral bend
    pd: {kp: 1000, kd: 100, torque: 250}
    mass: 20.99
    material: shirt
    shapes:
      - {type: capsule, from: [-0.01, 0.0, 0.06], to: [-0.01, 0.0, 0.2], radius: 0.125}
      - {type: capsule, from: [-0.02, -0.12, 0.26], to: [-0.02, 0.12, 0.26], radius: 0.065}

  - name: head
    parent: torso
    joint: {name: neck, pos: [-0.01, 0.0, 0.34]}
    hinges:
      - {axis: y, range: [-60, 70]}     # flexion (+: chin down)
      - {axis: x, range: [-45, 45]}
      - {axis: z, range: [-80, 80]}
    pd: {kp: 150, kd: 15, torque: 60}
    mass: 4.51
    material: skin
    shapes:
      - {type: sphere, pos: [0.02, 0.0, 0.14], radius: 0.1}
      - {type: capsule, from: [0.0, 0.0, 0.0], to: [0.01, 0.0, 0.06], radius: 0.05}

  - name: right_thigh
    parent: pelvis
    joint: {name: right_hip, pos: [0.0, -0.09, 0.0]}
    hinges:
      - {axis: y, range: [-150, 40]}    # -: flexion (thigh forward), +: extension
      - {axis: z, range: [-60, 60]}     # internal/external rotation
      - {axis: x, range: [-80, 35]}     # -: abduction (out to the right)
    pd: {kp: 600, kd: 60, torque: 300}
    mass: 9.2
    material: trousers
    shapes:
      - {type: capsule, from: [0.0, 0.0, -0.04], to: [0.0, 0.0, -0.37], radius: 0.065}

  - name: right_shin
    parent: right_thigh
    joint: {name: right_knee, pos: [0.0, 0.0, -0.424]}
    hinges:
      - {axis: y, range: [0, 160]}      # +: flexion
    pd: {kp: 600, kd: 60, torque: 250}
    mass: 2.81
    material: trousers
    shapes:
      - {type: capsule, from: [0.0, 0.0, -0.04], to: [0.0, 0.0, -0.37], radius: 0.05}

  - name: right_foot
    parent: right_shin
    joint: {name: right_ankle, pos: [0.0, 0.0, -0.426]}
    hinges:
      - {axis: y, range: [-65, 60]}     # +: plantarflexion; -65: the rigid foot has no toes, landings bend the ankle instead
      - {axis: x, range: [-40, 40]}     # inversion/eversion
      - {axis: z, range: [-45, 45]}
    pd: {kp: 400, kd: 40, torque: 150}
    mass: 0.89
    material: shoes
    shapes:
      - {type: box, pos: [0.055, 0.0, -0.0335], half: [0.13, 0.045, 0.0335]}

  - name: right_upper_arm
    parent: torso
    joint: {name: right_shoulder, pos: [-0.02, -0.185, 0.27]}
    hinges:
      - {axis: x, range: [-180, 45]}    # -: abduction (arm out to the right)
      - {axis: z, range: [-100, 100]}   # twist about the arm
      - {axis: y, range: [-150, 120]}   # -: flexion (arm forward/up)
    pd: {kp: 400, kd: 40, torque: 120}
    mass: 1.76
    material: shirt
    shapes:
      - {type: capsule, from: [0.0, 0.0, -0.03], to: [0.0, 0.0, -0.28], radius: 0.045}

  - name: right_forearm
    parent: right_upper_arm
    joint: {name: right_elbow, pos: [0.0, 0.0, -0.32]}
    hinges:
      - {axis: -y, range: [0, 160]}     # +: flexion (forearm forward)
    pd: {kp: 300, kd: 30, torque: 80}
    mass: 1.05
    material: skin
    shapes:
      - {type: capsule, from: [0.0, 0.0, -0.03], to: [0.0, 0.0, -0.22], radius: 0.037}

  - name: right_hand
    parent: right_forearm
    joint: {name: right_wrist, pos: [0.0, 0.0, -0.253], fixed: true}
    mass: 0.4
    material: skin
    shapes:
      - {type: capsule, from: [0.0, 0.0, -0.02], to: [0.0, 0.0, -0.1], radius: 0.04}
