# Imitate DeepMimic's zombie_walk (clip deepmimic/zombie_walk), from scratch as the walk was:
#   ./bob train src/bob_policy/config/train/zombie_walk.yaml
# (warm-started from the shipped walk, --init, it learned slower: its late-training network
# moves KL past the target even at the 1e-5 rate floor; 26 cm after 0.17 M samples)
name: zombie_walk
env:
  clip: deepmimic/zombie_walk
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
