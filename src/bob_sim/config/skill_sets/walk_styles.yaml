# The walk styles of the original work's multi-skill task: one policy, the style
# chosen by a one-hot input in this order (the order is the one-hot's: keep it).
name: walk_styles
skills:
  - {name: walk, clip: deepmimic/walk}
  - {name: zombie_walk, clip: deepmimic/zombie_walk}
  - {name: stealthy_walk, clip: deepmimic/stealthy_walk}
