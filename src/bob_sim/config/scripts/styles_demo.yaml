# The styles demo (`./bob demo --app styles`): 60 simulated seconds of the walk styles, one
# multi-skill policy, the style changed every 2-4 s (held U[2, 4] s, drawn once with seed 0)
# by name, index and one-hot in turn; every ordered pair of styles 3-4 times. Bob starts on
# the skill set's first skill (walk). The one-hot's order is the skill set's
# (bob_sim/config/skill_sets/walk_styles.yaml): walk, zombie_walk, stealthy_walk.
# Format: bob_sim.core.script.
actions:
  - {at: 3.3, select: stealthy_walk}                # walk -> stealthy_walk
  - {at: 5.4, select: {index: 0}}                   # stealthy_walk -> walk
  - {at: 7.4, select: {one_hot: [0, 1, 0]}}         # walk -> zombie_walk
  - {at: 11.2, select: walk}                        # zombie_walk -> walk
  - {at: 14.4, select: {index: 2}}                  # walk -> stealthy_walk
  - {at: 17.5, select: {one_hot: [0, 1, 0]}}        # stealthy_walk -> zombie_walk
  - {at: 21.4, select: stealthy_walk}               # zombie_walk -> stealthy_walk
  - {at: 23.4, select: {index: 1}}                  # stealthy_walk -> zombie_walk
  - {at: 27.1, select: {one_hot: [1, 0, 0]}}        # zombie_walk -> walk
  - {at: 30.6, select: zombie_walk}                 # walk -> zombie_walk
  - {at: 33.0, select: {index: 2}}                  # zombie_walk -> stealthy_walk
  - {at: 36.1, select: {one_hot: [0, 1, 0]}}        # stealthy_walk -> zombie_walk
  - {at: 38.7, select: stealthy_walk}               # zombie_walk -> stealthy_walk
  - {at: 40.8, select: {index: 0}}                  # stealthy_walk -> walk
  - {at: 43.0, select: {one_hot: [0, 1, 0]}}        # walk -> zombie_walk
  - {at: 46.3, select: walk}                        # zombie_walk -> walk
  - {at: 49.5, select: {index: 2}}                  # walk -> stealthy_walk
  - {at: 53.5, select: {one_hot: [1, 0, 0]}}        # stealthy_walk -> walk
  - {at: 57.5, select: zombie_walk}                 # walk -> zombie_walk
