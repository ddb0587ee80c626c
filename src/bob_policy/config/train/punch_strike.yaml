# Punch that strikes a target with the right hand, from scratch:
# ./bob train src/bob_policy/config/train/punch_strike.yaml
# DeepMimic's punch is one-shot (2.1 s), so every episode is one punch at one target;
# the task's share of the reward ramps in once the imitation has been learned.
name: punch_strike
env:
  clip: deepmimic/punch
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  strike:
    limb: right_hand
    bodies: [right_hand, right_forearm]
    # Where DeepMimic's punch lands: 0.45-0.65 m from where Bob's pelvis will be at the
    # fastest frame, 0.25 rad to the left of its heading, 1.2-1.4 m high.
    distance: [0.45, 0.65]
    bearing: 0.25
    angle: 0.5
    height: [1.2, 1.4]
    radius: 0.2
    min_speed: 1.5
    weight: 0.3
    weight_ramp_samples: 3.0e6   # imitation first: a strike learned from scratch trades tracking away
  transitions:
    # In the app the punch starts from the walk, on its guard frames (policy set: frames
    # [0, 16]): from the walk policy's own states (bob_policy.training.handover), as the app's are:
    # a settled walk, and a walk 0.3-3 s after it took over from a kick or a punch
    # (switched_in), as when strikes come one after another.
    # (The first 8.68 M samples handed over from the walk clip's states.)
    sources:
      - {policy: walk}
      - {policy: walk, switched_in: true, seconds: 3.0}
    frames: [0, 16]
    fraction: 0.4
    velocity_noise: 0.2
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
  max_samples: 13.5e6       # shipped: 8.68 M; 1.97 M with handovers from the walk policy; 2.85 M with the
                            # walk after a strike too
  max_wall_s: 14400
  seed: 1
  checkpoint_every: 10
