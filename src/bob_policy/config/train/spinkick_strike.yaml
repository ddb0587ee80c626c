# Spinkick that strikes a target with the right foot (the original work's strike task),
# warm-started from the shipped spinkick imitation policy:
# ./bob train src/bob_policy/config/train/spinkick_strike.yaml --init src/bob_policy/policies/spinkick
# (From scratch, with gamma 0.99, the policy learned to survive without tracking: 45 cm at 2.5 M samples.)
name: spinkick_strike
env:
  clip: deepmimic/spinkick
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 4.0      # the source already survives long episodes
  episode_end_s: 20.0
  episode_anneal_samples: 2.0e6
  strike:
    # The original rule: thigh, shin or foot reaching the target at >= 1.5 m/s toward it.
    limb: right_foot
    bodies: [right_foot, right_shin, right_thigh]
    # 0.45-0.75 m from where Bob's pelvis will be when the kick is fastest, toward where
    # the reference foot crosses 1.35 m (2.70 rad from the heading the cycle starts
    # with), +-0.5 rad, 1.3-1.4 m high, radius 0.2 m (the original work's distribution).
    # One target per kick: the next appears 0.6 s after the strike (0.67 s before its own);
    # until then a hit pays 1 and a miss 0 (from 0.1 s after the strike moment).
    distance: [0.45, 0.75]
    bearing: 2.70
    angle: 0.5
    height: [1.3, 1.4]
    radius: 0.2
    min_speed: 1.5
    weight: 0.5               # the task's share (DeepMimic's strike: 0.3; shipped: 0.3 to 10.08 M, then 0.5)
    weight_ramp_samples: 1.0e6   # the task's share grows slowly, so the imitation is not unlearned
    respawn_after_s: 0.6
    miss_after_s: 0.1
    # Training's targets start on the clip's own arc (0.65-0.75 m, +-0.1 rad, where the
    # kick already hits) and move a tenth of the way to the distribution above whenever
    # 80 % of the last 1000 targets were hit. Evaluation uses the distribution above.
    curriculum:
      distance: [0.65, 0.75]
      angle: 0.1
      promote_at: 0.8
      window: 1000
      step: 0.1
  transitions:
    # In the app the kick starts from the walk, on the spinkick frame nearest Bob's pose:
    # from the walk policy's own states (bob_policy.training.handover). (The shipped 7.97 M samples
    # handed over from the walk clip's states.)
    sources:
      - {policy: walk}
    fraction: 0.3
ppo:
  steps_per_env: 32         # 4096 samples per iteration
  epochs: 3                 # 3 since 2026-12-18 (5 before): the same walk per sample, 17 % faster (docs/benchmarks.md)
  num_minibatches: 2        # 2048 per minibatch: large batches are far cheaper per sample on a CPU
  gamma: 0.95               # the source's, so its value function still fits; the task reward is dense
  lam: 0.95
  learning_rate: 1.0e-4     # fine-tuning: the KL schedule moves it from here
  desired_kl: 0.02          # twice rsl_rl's default: the KL schedule then runs the rate at 3-8e-5, not 2-3e-5 (shipped from 11.22 M)
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  init_std: 0.4             # unused under --init: the source's exploration noise carries over
run:
  max_samples: 20.0e6
  max_wall_s: 14400
  seed: 1
  checkpoint_every: 10
