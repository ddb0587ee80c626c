# The navigate demo (`./bob demo --app navigate`): 90 simulated seconds, five goals on the
# ground, close and far, each sent once the one before has had its time limit
# (distance / 0.7 m/s + 5 s), so none replaces another. Format: bob_sim.core.script; `bob`-frame
# goals are x forward and y left of Bob's pelvis heading when the goal takes effect.
actions:
  - {at: 1.0, navigate: {id: ahead_4m, frame: bob, position: [4.0, 0.0]}}           # close, straight on (10.7 s)
  - {at: 13.0, navigate: {id: left_5m, frame: bob, position: [0.0, 5.0]}}           # close, a left turn (12.1 s)
  - {at: 27.0, navigate: {id: back_right_7m, frame: bob, position: [-3.0, -6.0]}}   # close, turn about (14.6 s)
  - {at: 43.0, navigate: {id: underfoot, frame: bob, position: [0.0, 0.0]}}         # reached at once
  - {at: 44.0, navigate: {id: far_26m, frame: bob, position: [26.0, 0.0], radius: 0.5}}   # far (42.1 s)
