# CMU motion capture database, cgspeed's 3dsMax-friendly BVH conversion.
# 31 joints, Y up, CMU units, ZYX channels (ZXY on the arms), no T-pose frame;
# arms hang in the rest pose. LeftCollar is the clavicle (dropped), LeftShoulder
# the upper arm, LeftElbow the forearm, LeftWrist the hand.
name: cmu_max
description: CMU mocap, cgspeed 3dsMax-friendly BVH (31 joints)
signature: [Hips, LHipJoint, LeftHip, LeftKnee, LeftAnkle, lowerback, Chest2, lowerneck, LeftCollar, LeftShoulder, LeftElbow, LeftWrist]
units: cmu
up: auto             # detected from the motion (head over feet: y here); stating it would refuse a file turned to Z up
forward: auto
tpose_frame: auto
links:
  pelvis: Hips
  torso: Chest2
  head: Head
  right_thigh: RightHip
  right_shin: RightKnee
  right_foot: RightAnkle
  right_upper_arm: RightShoulder
  right_forearm: RightElbow
  right_hand: RightWrist
  left_thigh: LeftHip
  left_shin: LeftKnee
  left_foot: LeftAnkle
  left_upper_arm: LeftShoulder
  left_forearm: LeftElbow
  left_hand: LeftWrist
ends:
  right_foot: RightToe
  left_foot: LeftToe
  head: Head/end
