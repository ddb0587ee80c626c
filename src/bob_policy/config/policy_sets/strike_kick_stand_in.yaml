# The strike app's skills with the kick's clip-tracking stand-in (Bob's root carried along
# the spinkick clip) in place of the trained spinkick_strike: the default set until the
# walk could take over from the trained kick. Kept to compare the two (./bob eval-switches).
# Everything else is strike.yaml's.
extends: strike
name: strike_kick_stand_in
skills:
  - name: spinkick
    use: [clip_tracking:deepmimic/spinkick]
    leave_frames: [0, 8]      # the stand-in's own: its carried root does not stumble
