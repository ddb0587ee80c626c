# Walk to a target within 15 m and strike it with the right hand (issue 19), with an
# adversarial policy prior (APP: D(s, a) against the specialists of skill set strike:
# walk, walk_turn_left, walk_turn_right, stand, and punch_strike for the punch). No
# reference to follow: episodes start in the dataset's states, the policy sees Bob's own
# state and the target (as a navigate goal: direction, 2, and distance, 1; its height, 1;
# the hit flag, 1), and acts with absolute PD targets.
# Reward: lerp(task, style, 0.5), the task DeepMimic's strike reward (envs/tasks/walk_strike.py).
#   ./bob train src/bob_policy/config/train/strike_app.yaml [--set run.seed=2] [--init POLICY]
# Warm start (the issue allows one): --init src/bob_policy/policies/navigate_app. Its
# observations are a prefix of these (the target's first 3 numbers are its goal's), so it
# starts out walking to the target; the height and the hit flag start at zero weight.
# A fresh discriminator; warm the critic up: --set ppo.critic_warmup_samples=2e5
# --set ppo.critic_learning_rate=1e-4, as for the navigate runs (docs/priors.md).
# The specialists are recorded in their own training envs (punch_strike with its strike
# target, drawn as it trained) with the learner's noise (0.08 rad). Its AMP twin is
# strike_amp.yaml.
name: strike_app
env:
  dataset_starts: strike
  action_mode: absolute
  action_scale: 1.0         # rad per unit action: PD targets around the stand pose (all joints 0)
  reward: {weights: {}}     # nothing to imitate: the style reward comes from the discriminator
  fall_bodies: all_but_feet
  num_envs: 128
  episode_start_s: 10.0     # no curriculum: walking up to 15 m to a target needs whole episodes
  episode_end_s: 20.0
  episode_anneal_samples: 5.0e6
  tasks:
    - kind: walk_strike
      distance: [1.0, 15.0]     # the issue: targets 1-15 m from Bob, any bearing
      height: [1.2, 1.4]
      radius: 0.2
      bodies: [right_hand, right_forearm]
      min_speed: 1.5            # the hit rule's speed toward the centre (m/s)
      near_distance: 1.4        # DeepMimic's: r_near within, r_far beyond
      speed: 1.0                # v* of r_far: DeepMimic's, the walk's own pace, no need to jog
      far_weight: 0.3
      near_weight: 0.3          # a hit pays 1
      respawn_s: [1.0, 2.0]     # a hit target pays 1 for 1-2 s more, then the next
      time_limit_speed: 0.7     # a target unhit after distance / 0.7 m/s + 5 s is missed
      time_limit_s: 5.0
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
  max_samples: 60.0e6       # the issue's budget per run
  max_wall_s: 259200
  seed: 1
  checkpoint_every: 10
  snapshot_every_samples: 2.0e6   # a copy of the checkpoint every 2 M samples: the learning curves (./bob bench priors)
  adversarial:
    kind: app
    dataset: strike
    experts: {walk: walk, walk_turn_left: walk_turn_left, walk_turn_right: walk_turn_right, stand: stand,
              punch: punch_strike}
    noise: 0.4              # the specialists' action units (0.2 rad each): 0.08 rad, the learner's init_std
    style_weight: 0.5
    discriminator: {hidden: [1024, 512], learning_rate: 1.0e-4, gradient_penalty: 10.0, updates_per_iteration: 2,
                    minibatch: 512}
