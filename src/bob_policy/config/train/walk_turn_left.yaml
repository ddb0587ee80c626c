# Imitate the walk bent into a steady left turn (47 deg/s, clip deepmimic/walk_turn_left,
# made by ./bob clips bend deepmimic/walk): a turning specialist for the adversarial
# prior's dataset (skill set navigate), trained from scratch as the zombie walk:
#   ./bob train src/bob_policy/config/train/walk_turn_left.yaml
name: walk_turn_left
env:
  clip: deepmimic/walk_turn_left
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  fall_bodies: all_but_feet  # DESIGN.md's fall: hands down ends it (the zombie learned to stand on all fours)
ppo:
  steps_per_env: 32         # 4096 samples per iteration
  epochs: 3                 # 3 since 2026-12-18 (5 before): the same walk per sample, 17 % faster (docs/benchmarks.md)
  num_minibatches: 2        # 2048 per minibatch: large batches are far cheaper per sample on a CPU
  gamma: 0.95
  lam: 0.95
  learning_rate: 3.0e-4
  desired_kl: 0.01
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  init_std: 0.4             # in action units: 0.08 rad of exploration noise per step
run:
  max_samples: 8.0e6        # the walk reached 2.1 cm in 3.56 M
  max_wall_s: 28800         # counted over resumes
  seed: 1
  checkpoint_every: 10
