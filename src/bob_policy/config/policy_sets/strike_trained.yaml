# The strike app's skills with every trained policy, the kick's included (see strike.yaml:
# the walk does not yet take over from it well enough for it to be the default).
# Everything else is strike.yaml's.
extends: strike
name: strike_trained
skills:
  - name: spinkick
    use: [spinkick_strike, clip_tracking:deepmimic/spinkick]
