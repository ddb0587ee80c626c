# FAIR AnimatedDrawings example BVH (Meta's motion library, MIT).
# 27 joints, Z up, facing -Y in the rest pose, XYZ channels, units not stated
# (adult proportions at about 0.04 m per unit: the retargeter scales by leg
# length, so only the report needs them). T-pose rest, no T-pose frame.
name: fair
description: FAIR AnimatedDrawings BVH (27 joints, Spine..Spine3)
signature: [Hips, Spine, Spine1, Spine2, Spine3, Neck, Head, LeftShoulder, LeftArm, LeftForeArm, LeftHand, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase]
units: auto
up: auto             # detected from the motion (z here)
forward: auto        # the way the take starts facing (+y in the shipped takes; the rig faces -y at zero)
tpose_frame: auto
links:
  pelvis: Hips
  torso: Spine3
  head: Head
  right_thigh: RightUpLeg
  right_shin: RightLeg
  right_foot: RightFoot
  right_upper_arm: RightArm
  right_forearm: RightForeArm
  right_hand: RightHand
  left_thigh: LeftUpLeg
  left_shin: LeftLeg
  left_foot: LeftFoot
  left_upper_arm: LeftArm
  left_forearm: LeftForeArm
  left_hand: LeftHand
ends:
  right_foot: RightToeBase
  left_foot: LeftToeBase
  right_hand: RightHandEnd
  left_hand: LeftHandEnd
  head: Head/end
