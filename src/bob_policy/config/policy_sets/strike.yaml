# The strike app's skills (format: bob_policy.skills.policy_sets.PolicySet; docs/apps.md, "Policy sets").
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
  max_hold: 5.0               # s: a skill's leave_speed_error holds a wanted switch at most this long
  # From one strike skill to another through the walk, which runs at least min_run s: each
  # policy learned to take over from the walk, not from the others (a kick handed straight
  # to the punch fell in the punch).
  via_initial: true
  min_run: 0.5
skills:
  - name: walk
    use: [walk, clip_tracking:deepmimic/walk]
    # A walk has no goal of its own: its reference lies where the last switch put it. Once
    # Bob's pelvis is 10 cm off it (after a kick's spin, say), it is placed on him again,
    # phase kept. Without this, the walk after the trained kick chased a reference it had
    # lagged and fell seconds later (./bob eval-switches: docs/experiments/2026-12-17-strike-handover.md).
    resync_drift: 0.1
  - name: spinkick
    use: [spinkick_strike, clip_tracking:deepmimic/spinkick]
    strike: right_foot        # takes strike goals for this limb (TaskGoal.limb)
    # Left near its cycle boundary (the original work switches skills there), on the
    # wind-up's planted left foot, not while landing from the spin: frames 3-4, where the
    # walk takes over best (from the 15.59 M kick's states, the walk fell after 31 of 64 on
    # frame 2, 14 on frame 3, 13 on frame 4, 54 on frames 5-7) ...
    leave_frames: [3, 5]
    # ... and only while Bob moves as the kick's reference does (root velocity within
    # 0.3 m/s), or it kicks one more cycle (at most switch.max_hold s): of the states the
    # walk fell from, most were a kick off its reference (slow, low), not a fast spin.
    leave_speed_error: 0.3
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
