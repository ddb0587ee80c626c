# The adversarial prior's dataset for walking to a goal (AMP: these clips; APP: their
# specialists' state-action pairs): walking straight, turning both ways at 47 deg/s
# (the walk bent into circles, ./bob clips bend deepmimic/walk), and standing.
name: navigate
skills:
  - {name: walk, clip: deepmimic/walk}
  - {name: walk_turn_left, clip: deepmimic/walk_turn_left}
  - {name: walk_turn_right, clip: deepmimic/walk_turn_right}
  - {name: stand, clip: bvh/fair_stand_wave_idle}
