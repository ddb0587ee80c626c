# Issue 19's fixed check: right-hand strike goals anywhere within 15 m, in the `world` and
# `bob` frames, at varied distances, bearings and heights. Written on 2026-12-18 before
# any walk-and-strike prior was tuned and kept fixed: the policy set that hits most of
# these with the fewest falls is the strike app's default. The world-frame goals come
# first, while Bob is still near the origin (each lies within 15 m of him wherever the
# first took him); the rest are in his own frame. Each goal's timeout is its distance /
# 0.7 m/s + 5 s (issue 19's time limit; 20 s for the world-frame ones); the next comes a
# second after it.
#   ./bob demo --script strike_anywhere_check --duration 130 --policy-set strike_approach
#   ./bob demo --script strike_anywhere_check --duration 130 --policy-set strike_anywhere --policy FOLDER
actions:
  - at: 2.0
    strike: {id: t1, limb: right_hand, frame: world, position: [4.0, 3.0, 1.3], timeout: 20.0}
  - at: 23.0
    strike: {id: t2, limb: right_hand, frame: world, position: [-2.0, 6.0, 1.25], timeout: 20.0}
  - at: 44.0
    strike: {id: t3, limb: right_hand, frame: bob, position: [3.0, 0.0, 1.3], timeout: 9.3}
  - at: 54.0
    strike: {id: t4, limb: right_hand, frame: bob, position: [4.0, 5.0, 1.25], timeout: 14.1}
  - at: 69.0
    strike: {id: t5, limb: right_hand, frame: bob, position: [-2.0, -1.0, 1.35], timeout: 8.2}
  - at: 78.0
    strike: {id: t6, limb: right_hand, frame: bob, position: [10.0, -6.0, 1.3], timeout: 21.7}
  - at: 101.0
    strike: {id: t7, limb: right_hand, frame: bob, position: [0.0, 1.5, 1.4], timeout: 7.1}
  - at: 109.0
    strike: {id: t8, limb: right_hand, frame: bob, position: [-8.0, 4.0, 1.3], timeout: 17.7}
