# Spinkick that strikes a target with the right foot (the original work's strike task).
# ./bob train src/bob_policy/config/train/spinkick_strike.yaml
name: spinkick_strike
env:
  clip: deepmimic/spinkick
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  strike:
    # The original rule: thigh, shin or foot reaching the target at >= 1.5 m/s toward it.
    limb: right_foot
    bodies: [right_foot, right_shin, right_thigh]
    # About 0.5 m from where the reference pelvis is when the kick is fastest, on the
    # side the clip kicks (2.64 rad from the heading it starts the cycle with),
    # +-0.5 rad, 1.3-1.4 m high, radius 0.2 m (the original work's distribution).
    distance: [0.45, 0.75]
    bearing: 2.64
    angle: 0.5
    height: [1.3, 1.4]
    radius: 0.2
    min_speed: 1.5
    weight: 0.3
ppo:
  steps_per_env: 32         # 4096 samples per iteration
  epochs: 5
  num_minibatches: 2        # 2048 per minibatch: large batches are far cheaper per sample on a CPU
  gamma: 0.99              # DeepMimic: 0.99 for tasks
  lam: 0.95
  learning_rate: 3.0e-4
  desired_kl: 0.01
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  init_std: 0.4             # in action units: 0.08 rad of exploration noise per step
run:
  max_samples: 60.0e6
  max_wall_s: 14400
  seed: 1
  checkpoint_every: 10
