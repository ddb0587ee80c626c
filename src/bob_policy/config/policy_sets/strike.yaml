# The strike app's skills (format: bob_policy.policy_sets.PolicySet; README "The strike app").
# Skills are listed in index order (SkillSelect.index, one_hot). Each `use` lists what may
# drive the skill, best first: a shipped policy (src/bob_policy/policies/<name>/) or a
# checkpoint folder, or `clip_tracking:<clip>`, the stand-in while the policy is not trained
# (it needs root_mode reference: the app's root_mode:=auto picks it then).
name: strike
initial: walk                 # what an episode starts with, and where Bob goes back to
return_after_strike: true     # once a strike goal ends (hit, timeout, failure): back to `initial`
recover_after_fall: 2.0       # s fallen before Bob is put back on his feet, on `initial` (0: never)
switch:
  planted_foot: true          # switch when a foot is planted (in the reference and for Bob) ...
  max_wait: 1.0               # ... or after at most this many simulated seconds
  foot_tolerance: 0.05        # m: Bob's foot this close in height to the reference's planted foot is down
  velocity_weight: 0.1        # s: root velocity (m/s) against body positions (m) in the pose match
skills:
  - name: walk
    use: [walk, clip_tracking:deepmimic/walk]
  - name: spinkick
    # The trained spinkick_strike hits 0.90 of its targets on its own (./bob eval), but the
    # walk falls after 28 of 67 of its handovers, and it hits 35 of 67 in the app
    # (./bob eval-switches). Until the walk takes it over, the stand-in runs here;
    # `strike_trained` is this set with it.
    use: [clip_tracking:deepmimic/spinkick]
    strike: right_foot        # takes strike goals for this limb (TaskGoal.limb)
    # Left near its cycle boundary (the original work switches skills there), on the
    # wind-up's planted left foot (frames 2-7), not while landing from the spin.
    leave_frames: [0, 8]
  - name: punch
    use: [punch_strike, clip_tracking:deepmimic/punch]
    strike: right_hand
    # One-shot clip: start it in the guard (frames 0-15), so a switch leaves time for the
    # punch (the hand is fastest at frame 23) and for a target to be sent before it.
    frames: [0, 16]
    # ... and leave it only once the punch is done, then go back to the walk: from frame
    # 50, where the clip steps away and the trained punch is upright and moving, like a
    # walker. Measured with ./bob eval-switches (16 strikes, seed 0): punch -> walk fell
    # 4 times in 10 leaving at 50-64, 10 in 10 leaving at 39-45 in the calm guard.
    leave_frames: [50, 65]
