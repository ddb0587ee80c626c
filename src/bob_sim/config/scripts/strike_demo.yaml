# The strike demo (`./bob demo`): 30 simulated seconds of walking, kicking and punching
# at targets, with skill switches by name, index and one-hot, and by strike goal.
# Format: bob_sim.script. `reference`-frame targets sit where the running skill's reference
# strikes next (sent once that skill runs): a clip-tracking stand-in can hit them too. The
# `bob`-frame target is ahead of Bob, as a trained strike policy's training drew them.
actions:
  - {at: 2.0, select: spinkick}                       # by name
  - at: 3.0
    strike: {id: kick1, limb: right_foot, frame: reference, skill: spinkick, lead: 0.3, timeout: 3.0}
  # After a hit Bob goes back to walking (return_after_strike); then a switch by index ...
  - {at: 8.0, select: {index: 1}}                     # spinkick
  - at: 9.0
    strike: {id: kick2, limb: right_foot, frame: reference, skill: spinkick, lead: 0.3, timeout: 3.0}
  # ... and by one-hot:
  - {at: 14.0, select: {one_hot: [0, 0, 1]}}          # punch
  - at: 14.0
    strike: {id: punch1, limb: right_hand, frame: reference, skill: punch, lead: 0.2, timeout: 3.0}
  - {at: 18.0, select: walk}
  # A strike goal alone selects the skill that strikes with its limb:
  - at: 20.0
    strike: {id: kick3, limb: right_foot, frame: bob, position: [1.0, 0.5, 1.35], timeout: 4.0}
  - {at: 25.0, select: spinkick}
  - at: 26.0
    strike: {id: kick4, limb: right_foot, frame: reference, skill: spinkick, lead: 0.3, timeout: 3.0}
