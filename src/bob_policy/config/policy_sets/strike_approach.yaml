# The strike app's skills, and strike goals anywhere: a goal out of the strike skill's
# reach makes Bob walk over first with the walking specialists, steering by the walk
# and the walk turning left and right (bob_policy.skills.approach), then strike.
# Measured with `./bob eval-approach` (docs/apps.md, "Walking over to strike").
extends: strike
name: strike_approach
skills:
  # After walk, spinkick and punch (indexes 0-2 as in `strike`): selectable too.
  - name: turn_left
    use: [walk_turn_left]
    resync_drift: 0.1         # as the walk: its reference lies where the last switch put it
  - name: turn_right
    use: [walk_turn_right]
    resync_drift: 0.1
approach:
  walk: walk
  left: turn_left
  right: turn_right
  band_deg: 20                # the way to go more than this off Bob's heading: turn toward it
  reach: 0.3                  # m: strike once the strike point has come up to the target, this close
  lead: 0.0                   # s: from the walk the switch comes within a step or two (measured)
