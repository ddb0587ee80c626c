# The acrobatics of the original work's multi-skill task (where it failed: after two days
# only the backflip worked): backflip, sideflip and jump in one policy, chosen by a one-hot
# in this order (the order is the one-hot's: keep it).
#
# Between flips Bob stands, in the flips' own stance: `stand` is the backflip's first
# frame held still (./bob clips hold deepmimic/backflip --frame 0 --name stand). Each
# flip's cycle starts and ends standing in that stance, so a flip is entered from it and
# lands in it with no pose to bridge; the walk cannot be flipped from, and FAIR's idle
# take waves and shifts its weight. It comes first: the skill an episode and the app
# start on.
#
# A flip is entered at its cycle's start (frames [0, 4): Bob still standing, before the
# crouch) and left only at its cycle's end, once it has landed (`leave: cycle_end`); a
# change that falls due mid-air waits for the landing. The original switched every skill
# at a cycle boundary.
name: acrobatics
skills:
  - {name: stand, clip: deepmimic/stand}
  - {name: backflip, clip: deepmimic/backflip, frames: [0, 4], leave: cycle_end}
  - {name: sideflip, clip: deepmimic/sideflip, frames: [0, 4], leave: cycle_end}
  - {name: jump, clip: deepmimic/jump, frames: [0, 4], leave: cycle_end}
