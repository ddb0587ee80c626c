# The walk-and-strike priors' warm start (issue 19): the strike specialists distilled
# (DAgger) into the prior policy's form: Bob's own state plus a target (as a navigate
# goal, its height, a hit flag), absolute PD targets, the network and action std of
# strike_amp (strike_app's are the same). The env runs the skill set's clips with a
# reference so that each world's specialist acts; the student's target is made in
# hindsight (bob_policy.training.prior_distill: walking, a target far ahead; in the
# punch, the target punch_strike trained on, hit after its strike frame).
#   ./bob train src/bob_policy/config/train/strike_init.yaml --init src/bob_policy/policies/navigate_init
#   ./bob train src/bob_policy/config/train/strike_amp.yaml --init runs/train/strike_init/latest
#   ./bob train src/bob_policy/config/train/strike_app.yaml --init runs/train/strike_init/latest
# --init navigate_init: the navigate warm start already walks to goals; its observations
# are a prefix of these (the height and hit flag start at zero weight), so only the
# punch is new to it.
name: strike_init
env:
  selector:
    skill_set: strike         # walk, turning both ways, stand, punch (the priors' dataset)
    hold_s: [3.0, 6.0]
  action_scale: 0.2           # the specialists' (residual, around the reference's next pose)
  fall_bodies: all_but_feet   # the priors' fall rule
  num_envs: 128
  episode_start_s: 20.0       # no curriculum: the experts hold whole episodes
  episode_end_s: 20.0
ppo:                          # only the update's sizes and precision are used: no PPO runs
  steps_per_env: 32
  epochs: 5
  num_minibatches: 8
  backward_precision: auto
run:
  max_samples: 1.0e6
  max_wall_s: 14400
  seed: 1
  checkpoint_every: 10
  prior_distill:
    prior: strike_amp.yaml    # the student's observation, actions, network and init_std are this config's
    # Standing is left out: a strike target is never where Bob stands (a target at his
    # pelvis would be touched by it), and the strike task has no goal to stop at.
    experts: {walk: walk, walk_turn_left: walk_turn_left, walk_turn_right: walk_turn_right, stand: null,
              punch: punch_strike}
    beta: [1.0, 0.0]
    beta_samples: 5.0e5
    goal_ahead_s: [1.0, 7.0]
    goal_distance: [2.0, 15.0]  # walking targets 2-15 m off: nearer ones are the punch's to learn
    resync_s: 0.5
    expert_noise: true
    buffer_samples: 65536
    learning_rate: 1.0e-3
