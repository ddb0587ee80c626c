# The strike app's skills, and strike goals anywhere for a walk-and-strike prior policy
# (AMP or APP, issue 19: src/bob_policy/config/train/strike_app.yaml, strike_amp.yaml):
# a right-hand goal in the `world` or `bob` frame within 15 m goes to the prior, which
# walks Bob over and strikes; once the goal ends (hit, timeout, failure) Bob goes back
# to the walk (return_after_strike). `reference`-frame goals (a script's, on the running
# skill's strike) and the other limbs' stay the specialists'; /skill_select still names
# walk, spinkick and punch (indexes 0-2 as in `strike`), not the prior.
# (bob_policy.skills.strike_prior; docs/apps.md, "Walking over to strike".)
extends: strike
name: strike_anywhere
prior:
  # A shipped policy's name or a checkpoint folder; empty: the shipped strike_app, else
  # strike_amp (neither is shipped yet: ./bob launch strike ... prior:=FOLDER). A folder
  # that is missing, not a walk-and-strike prior, or broken is refused at start-up.
  policy: ""
  name: strike_prior          # the skill's name in SKILL_CHANGED events, /bob/reference and reports
  frames: [world, bob]        # the goal frames it takes
  max_distance: 15.0          # m from Bob's pelvis: the issue's, its training's targets' (1-15 m); farther is refused
