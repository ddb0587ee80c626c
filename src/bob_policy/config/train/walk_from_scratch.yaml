# Imitate DeepMimic's walk from scratch, no handover starts: how the first shipped walk
# began (3.56 M samples, 2.1 cm root-relative, no fall in 20 episodes of 20 s). It is the
# yardstick that a change to the training loop keeps samples worth as much
# (docs/benchmarks.md, Training loop; with 3 PPO epochs: 2.29 cm, no fall):
#   ./bob train src/bob_policy/config/train/walk_from_scratch.yaml
#   ./bob eval runs/train/walk_from_scratch/latest --episodes 20 --seconds 20
name: walk_from_scratch
env:
  clip: deepmimic/walk
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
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
  backward_precision: auto  # bfloat16 backward where the CPU has it (networks._LowPrecisionGrad)
run:
  max_samples: 3.56e6
  max_wall_s: 7200
  seed: 1
  checkpoint_every: 10
