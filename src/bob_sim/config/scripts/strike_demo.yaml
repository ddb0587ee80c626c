# The strike demo (`./bob demo`): 58 simulated seconds of walking, kicking and punching
# at targets, with skill switches by name, index and one-hot, and by strike goal; the
# first and last targets lie 5 m off, in the `world` and `bob` frames: Bob walks over
# (policy set strike_approach, the demo's: ./bob demo --policy-set) and punches.
# Format: bob_sim.core.script. `reference`-frame targets sit where the running skill's reference
# strikes next (sent once that skill runs), raised 0.2 m to the 1.3-1.4 m the trained kick
# was trained on (the clip's foot passes at 1.14 m: a stand-in hits them too), in effect
# 0.6 s before the strike (training shows the next target 0.67 s before it). The `bob`-frame
# target is where the trained kick, started from the walk on its cycle's last frame (the
# nearest to a walking pose), strikes next: 0.6 m from where his pelvis will be, at the
# bearing training draws its targets on (from the clip: 0.77 s after the switch).
actions:
  # 5 m off in the world frame, before anything else (Bob starts at the origin, facing +x):
  - at: 0.5
    strike: {id: far1, limb: right_hand, frame: world, position: [4.0, -3.0, 1.3], timeout: 12.1}
  - {at: 15.0, select: spinkick}                       # by name
  - at: 16.0
    strike: {id: kick1, limb: right_foot, frame: reference, skill: spinkick, position: [0, 0, 0.2], lead: 0.6, timeout: 3.0}
  # After a hit Bob goes back to walking (return_after_strike); then a switch by index ...
  - {at: 21.0, select: {index: 1}}                     # spinkick
  - at: 22.0
    strike: {id: kick2, limb: right_foot, frame: reference, skill: spinkick, position: [0, 0, 0.2], lead: 0.6, timeout: 3.0}
  # ... and by one-hot:
  - {at: 27.0, select: {one_hot: [0, 0, 1, 0, 0]}}    # punch (walk, spinkick, punch, turn_left, turn_right)
  - at: 27.0
    strike: {id: punch1, limb: right_hand, frame: reference, skill: punch, lead: 0.2, timeout: 3.0}
  - {at: 31.0, select: walk}
  # A strike goal alone selects the skill that strikes with its limb:
  - at: 33.0
    strike: {id: kick3, limb: right_foot, frame: bob, position: [-0.3, 0.2, 1.35], timeout: 4.0}
  - {at: 38.0, select: spinkick}
  - at: 39.0
    strike: {id: kick4, limb: right_foot, frame: reference, skill: spinkick, position: [0, 0, 0.2], lead: 0.6, timeout: 3.0}
  # 5.4 m off in Bob's own frame, ahead and to his left:
  - at: 43.0
    strike: {id: far2, limb: right_hand, frame: bob, position: [5.0, 2.0, 1.3], timeout: 12.7}
