# Imitate DeepMimic's walk (clip deepmimic/walk). ./bob train src/bob_policy/config/train/walk.yaml
name: walk
env:
  clip: deepmimic/walk
  num_envs: 128
  action_scale: 0.2         # rad per unit action, around the reference pose
  episode_start_s: 0.5
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  transitions:
    # The strike app hands Bob back to the walk after a kick or a punch, where the policy
    # sets let it (leave_frames): the spinkick's wind-up (frames 0-7), the punch once it
    # steps away (50-64). The handover states are the trained strike policies' own, as
    # the app's are (bob_policy.training.handover), and the clip kick's for the stand-in in the
    # `strike` set. Half the episodes start that way (the shipped walk's last 4.6 M; 0.4
    # before), the root's speed off by up to 0.2 m/s on top, so the walk takes over without
    # a fall. The app leaves the kick one cycle after the walk handed over to it: recorded
    # that way (switched_in, 1.8 s). The trained kick spins at 3 rad/s there, the hardest
    # handover: its share is 3 in 6 (weight), the punch's 2.
    sources:
      - {policy: punch_strike, frames: [50, 65], weight: 2.0}
      - {policy: spinkick_strike, frames: [0, 8], switched_in: true, seconds: 1.8, weight: 3.0}
      - {clip: deepmimic/spinkick, frames: [0, 8]}
    fraction: 0.5
    velocity_noise: 0.2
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
  max_samples: 26.0e6       # shipped: 3.56 M from scratch, 5.9 M with clip transition starts, 3 M with policy ones,
                            # 3.5 M with the kick's recorded as the app leaves it (switched_in), then
                            # 10 M with the 15.59 M kick's (docs/experiments/2026-12-17-strike-handover.md)
  max_wall_s: 20000         # the 2-hour target is the imitation's (24 min); the rest teaches switching
  seed: 1
  checkpoint_every: 10
