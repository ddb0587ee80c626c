# One policy for the three walk styles (issue: multi-skill policy), the style chosen by
# a one-hot input in the skill set's order (bob_sim/config/skill_sets/walk_styles.yaml).
# The selection changes every U[2, 5] s within an episode (the original: a 7.5 s mean);
# the new clip starts on the frame nearest Bob's pose, placed on him. At U[5, 10] s, with
# episodes of 0.5 s growing to 20 s over 5 M samples, the distillation saw few changes:
# its student at 2.1 M samples tracked each style within 4-7 cm and fell after 67 % of
# the changes eval-styles makes (held U[2, 4] s). Episodes start at 10 s for the same reason.
#   ./bob train src/bob_policy/config/train/walk_styles.yaml
name: walk_styles
env:
  selector:
    skill_set: walk_styles
    hold_s: [2.0, 5.0]
    focus: {window_s: 2.0}  # the changes followed by a fall drawn more often (bob_sim/envs/switch_focus.py)
  fall_bodies: all_but_feet  # DESIGN.md's fall, as the zombie and stealthy specialists
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 10.0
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
  critic_warmup_samples: 2.0e5  # after the distillation: the critic alone first, on PPO's own returns
  critic_learning_rate: 1.0e-4  # its own rate, not the KL schedule's (as the priors')
run:
  max_samples: 40.0e6      # the issue's budget (the original: 207 M)
  max_wall_s: 86400        # counted over resumes
  seed: 1
  checkpoint_every: 10
  snapshot_every_samples: 1.0e6   # keep a copy every 1 M samples: the student before PPO took over was lost once
  # Distilled first (DAgger, bob_policy.training.distill) from the three specialists, each
  # labelling its own style's worlds; PPO takes over after run.distill.samples. Beta (the
  # share of worlds where the expert acts) reaches 0 at 1.5 M samples; after that the
  # student acts everywhere and the experts only label its states (DAgger proper). With
  # beta annealed over the whole of a 3 M phase the student still tracked 5.7 cm when PPO
  # took over, and lost it (docs/experiments/2026-12-18-priors-warm-start.md).
  distill:
    experts: {walk: walk, zombie_walk: zombie_walk, stealthy_walk: stealthy_walk}
    samples: 5.0e6
    beta_samples: 1.5e6
