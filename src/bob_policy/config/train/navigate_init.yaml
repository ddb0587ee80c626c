# The adversarial priors' warm start (issue 18): the navigate specialists distilled
# (DAgger) into the prior policy's form: Bob's own state plus a navigate goal, absolute
# PD targets, the network and action std of navigate_amp (navigate_app's are the same).
# The env runs the skill set's clips with a reference so that each world's specialist
# acts; the student's goal is made in hindsight from the reference (bob_policy.training.prior_distill).
#   ./bob train src/bob_policy/config/train/navigate_init.yaml [--resume]
#   ./bob train src/bob_policy/config/train/navigate_amp.yaml --init runs/train/navigate_init/latest
#   ./bob train src/bob_policy/config/train/navigate_app.yaml --init runs/train/navigate_init/latest
name: navigate_init
env:
  selector:
    skill_set: navigate       # walk, turning both ways, stand (the priors' dataset)
    hold_s: [3.0, 6.0]        # switches (walk <-> turns <-> stand) are what a prior must also do
  action_scale: 0.2           # the specialists' (residual, around the reference's next pose)
  fall_bodies: all_but_feet   # the priors' fall rule
  num_envs: 128
  episode_start_s: 20.0       # no curriculum: the experts hold whole episodes
  episode_end_s: 20.0
ppo:                          # only the update's sizes and precision are used: no PPO runs
  steps_per_env: 32           # 4096 new samples per iteration ...
  epochs: 5                   # ... and 5 x 8 minibatches of 512 drawn from the buffer
  num_minibatches: 8
  backward_precision: auto
run:
  max_samples: 1.0e6
  max_wall_s: 14400
  seed: 1
  checkpoint_every: 10
  prior_distill:
    prior: navigate_amp.yaml  # the student's observation, actions, network and init_std are this config's
    # A skill's expert may be null: its clip is left out (the walk is no stand-in for the
    # stand: on the standing reference it falls after 1.8 s on average).
    experts: {walk: walk, walk_turn_left: walk_turn_left, walk_turn_right: walk_turn_right, stand: stand}
    beta: [1.0, 0.0]          # P(the expert's action is executed), annealed ...
    beta_samples: 5.0e5       # ... over the first half; the student acts alone after it
    goal_ahead_s: [1.0, 7.0]  # the goal: where the reference's root is U[1, 7] s ahead (per world and
                              # selection): a turn's goal then lies 23-164 deg to its side, a prior's anywhere
    goal_distance: [0.5, 15.0]  # moved out along its direction to U[0.5, 15] m: the prior's goals lie within 15 m
    resync_s: 0.5             # the reference re-placed on Bob's pose this often: labels the student can learn
    expert_noise: true        # the experts act with the student's noise (0.08 rad): recoveries to learn from
    buffer_samples: 65536     # the latest labelled samples, the updates' data
    learning_rate: 1.0e-3
