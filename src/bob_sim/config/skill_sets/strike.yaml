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
  - {name: punch, clip: deepmimic/punch}
