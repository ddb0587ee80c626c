# The adversarial prior's dataset for walking to a target and striking it (issue 19;
# AMP: these clips; APP: their specialists' state-action pairs): skill set navigate's
# walking, turning both ways at 47 deg/s and standing, plus DeepMimic's punch (the
# right-hand strike that punch_strike imitates). Episodes start in these clips' states.
name: strike
skills:
  - {name: walk, clip: deepmimic/walk}
  - {name: walk_turn_left, clip: deepmimic/walk_turn_left}
  - {name: walk_turn_right, clip: deepmimic/walk_turn_right}
  - {name: stand, clip: bvh/fair_stand_wave_idle}
  # A change takes the punch up in its guard (frames 0-15, as the strike app's policy
  # set does) and leaves it at the clip's end: a distillation's selector runs a whole punch.
  - {name: punch, clip: deepmimic/punch, frames: [0, 16], leave: cycle_end}
