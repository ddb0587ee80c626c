# MotionBuilder HumanIK `Character1_*` rig as shipped with MASS (lsw9021/MASS).
# 37 joints incl. *_RIGMESH helpers (dropped), Y up, centimetres, ZXY channels.
name: mass_humanik
description: MotionBuilder HumanIK Character1_* rig (MASS data, 37 joints)
signature: [Character1_Hips, Character1_Spine, Character1_Spine1, Character1_Neck, Character1_Head, Character1_LeftUpLeg, Character1_LeftLeg, Character1_LeftFoot, Character1_LeftArm, Character1_LeftForeArm, Character1_LeftHand]
units: cm
up: auto             # detected from the motion (head over feet: y here); stating it would refuse a file turned to Z up
forward: auto
tpose_frame: auto
links:
  pelvis: Character1_Hips
  torso: Character1_Spine1
  head: Character1_Head
  right_thigh: Character1_RightUpLeg
  right_shin: Character1_RightLeg
  right_foot: Character1_RightFoot
  right_upper_arm: Character1_RightArm
  right_forearm: Character1_RightForeArm
  right_hand: Character1_RightHand
  left_thigh: Character1_LeftUpLeg
  left_shin: Character1_LeftLeg
  left_foot: Character1_LeftFoot
  left_upper_arm: Character1_LeftArm
  left_forearm: Character1_LeftForeArm
  left_hand: Character1_LeftHand
ends:
  right_foot: Character1_RightToeBase
  left_foot: Character1_LeftToeBase
  head: Character1_Head/end
