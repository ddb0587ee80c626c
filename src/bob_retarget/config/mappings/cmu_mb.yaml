# CMU motion capture database, cgspeed's MotionBuilder-friendly BVH conversion.
# 31 joints, Y up, CMU units (1/0.45 inch = 0.056444 m), ZYX channels, frame 0
# an added T-pose. LeftShoulder here is the clavicle (dropped); LeftArm the upper arm.
name: cmu_mb
description: CMU mocap, cgspeed MotionBuilder-friendly BVH (31 joints)
signature: [Hips, LHipJoint, LeftUpLeg, LeftLeg, LeftFoot, LowerBack, Spine1, Neck1, LeftShoulder, LeftArm, LeftForeArm, LeftHand]
units: cmu
up: auto             # detected from the motion (head over feet: y here); stating it would refuse a file turned to Z up
forward: auto
tpose_frame: auto        # present in most cgspeed files; detected
links:
  pelvis: Hips
  torso: Spine1            # the bone the arms and neck branch from: all spine bend included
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
  head: Head/end
