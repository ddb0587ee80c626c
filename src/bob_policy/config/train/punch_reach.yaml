# The punch reaching a target position with the right hand (the reach variant of the
# strike task: no speed rule), warm-started from the punch strike:
# ./bob train src/bob_policy/config/train/punch_reach.yaml --init src/bob_policy/policies/punch_strike
name: punch_reach
env:
  clip: deepmimic/punch
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  strike:
    kind: reach               # the hand has to get to the target, at any speed
    limb: right_hand
    bodies: [right_hand, right_forearm]
    # The punch strike's distribution: where DeepMimic's punch lands, 0.45-0.65 m from
    # Bob's pelvis at the fastest frame, 0.25 rad to the left of its heading, 1.2-1.4 m high.
    distance: [0.45, 0.65]
    bearing: 0.25
    angle: 0.5
    height: [1.2, 1.4]
    radius: 0.2
    weight: 0.3
    weight_ramp_samples: 0.5e6   # the source already punches: ramp the new rule in briefly
ppo:
  steps_per_env: 32         # 4096 samples per iteration
  epochs: 3                 # 3 since 2026-12-18 (5 before): the same walk per sample, 17 % faster (docs/benchmarks.md)
  num_minibatches: 2        # 2048 per minibatch: large batches are far cheaper per sample on a CPU
  gamma: 0.95              # the punch lands within 1 s of any start; the task reward is dense
  lam: 0.95
  learning_rate: 3.0e-4
  desired_kl: 0.01
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  init_std: 0.4             # in action units: 0.08 rad of exploration noise per step
run:
  max_samples: 20.0e6
  max_wall_s: 14400
  seed: 1
  checkpoint_every: 10
