# One policy for backflip, sideflip and jump, and standing between them (issue:
# multi-skill policy; skill set bob_sim/config/skill_sets/acrobatics.yaml), the skill
# chosen by a one-hot. Each selection is held U[2, 6] s (a flip cycle is 1.7-2.4 s, so
# most selections see one or two flips; the original's walks: U[5, 10] s); a change
# due mid-flip waits for the landing.
#
# Distilled first (DAgger, bob_policy.training.distill) from the shipped backflip and sideflip
# specialists; the stand and the jump have none yet and learn by PPO alone, which takes
# over from the distillation after run.distill.samples.
#   ./bob train src/bob_policy/config/train/acrobatics.yaml
name: acrobatics
env:
  selector:
    skill_set: acrobatics
    hold_s: [2.0, 6.0]
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose (the specialists')
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
ppo:
  steps_per_env: 32         # 4096 samples per iteration
  epochs: 3                 # 3 since 2026-12-18 (5 before): the same walk per sample, 17 % faster (docs/benchmarks.md)
  num_minibatches: 2
  gamma: 0.95
  lam: 0.95
  learning_rate: 3.0e-4
  desired_kl: 0.01
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  init_std: 0.4             # in action units: 0.08 rad of exploration noise per step
  backward_precision: auto
  critic_warmup_samples: 2.0e5  # after the distillation: the critic alone first (as walk_styles)
  critic_learning_rate: 1.0e-4
run:
  max_samples: 80.0e6       # the issue's budget
  max_wall_s: 172800        # counted over resumes
  seed: 1
  checkpoint_every: 10
  snapshot_every_samples: 1.0e6   # keep a copy every 1 M samples: the student before PPO took over was lost once
  distill:
    experts: {stand: null, backflip: backflip, sideflip: sideflip, jump: null}
    samples: 4.0e6
    beta_samples: 1.5e6     # beta at 0 after it: the student flips, the experts label (as walk_styles)
