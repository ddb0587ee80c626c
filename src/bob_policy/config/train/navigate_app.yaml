# Walk to a goal with an adversarial policy prior (APP: D(s, a) against the specialists of
# skill set navigate: walking, turning both ways, standing). No reference to follow:
# episodes start in the dataset's states, the policy sees Bob's own state and the goal
# (direction in its heading frame, distance), and acts with absolute PD targets.
# Reward: lerp(task, style, 0.5), the task DeepMimic's target-location reward.
#   ./bob train src/bob_policy/config/train/navigate_app.yaml [--set run.seed=2]
# Its AMP twin is navigate_amp.yaml. The specialists act with the learner's noise (0.08 rad).
name: navigate_app
env:
  dataset_starts: navigate
  action_mode: absolute
  action_scale: 1.0         # rad per unit action: PD targets around the stand pose (all joints 0)
  reward: {weights: {}}     # nothing to imitate: the style reward comes from the discriminator
  fall_bodies: all_but_feet
  num_envs: 128
  episode_start_s: 10.0     # no curriculum: a goal every 5-10 s needs whole episodes
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  tasks:
    - kind: navigate
      distance: [0.0, 15.0]     # the issue: goals within 15 m of Bob in training
      resample_s: [5.0, 10.0]
      radius: 0.5
      speed: 1.0                # v*: DeepMimic's, the walk's own pace (1.1-1.3 m/s), no need to jog
      fail_distance: 20.0
      weight: 1.0               # the env's reward is the task's; the trainer blends in the style
ppo:
  steps_per_env: 32
  epochs: 3                 # 3 since 2026-12-18 (5 before): the same walk per sample, 17 % faster (docs/benchmarks.md)
  num_minibatches: 2
  gamma: 0.99               # DeepMimic's for tasks
  lam: 0.95
  learning_rate: 3.0e-4
  desired_kl: 0.01
  actor_hidden: [512, 256]
  critic_hidden: [512, 256]
  init_std: 0.08            # rad: about the imitation policies' exploration at scale 0.2 x 0.4
  backward_precision: auto
run:
  max_samples: 40.0e6       # the issue's budget per run
  max_wall_s: 172800
  seed: 1
  checkpoint_every: 10
  snapshot_every_samples: 2.0e6   # a copy of the checkpoint every 2 M samples: the learning curves (./bob bench priors)
  adversarial:
    kind: app
    dataset: navigate
    experts: {walk: walk, walk_turn_left: walk_turn_left, walk_turn_right: walk_turn_right, stand: stand}
    noise: 0.4              # the specialists' action units (0.2 rad each): 0.08 rad, the learner's init_std
    style_weight: 0.5
    discriminator: {hidden: [1024, 512], learning_rate: 1.0e-4, gradient_penalty: 10.0, updates_per_iteration: 2,
                    minibatch: 512}
