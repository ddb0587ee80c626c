<!-- Generated from bob_description/config/bob.yaml by `./bob description generate`; do not edit by hand. -->
<mujoco model="bob">
  <compiler angle="radian" autolimits="true" />
  <default>
    <joint type="hinge" armature="0.02" damping="1" limited="true" />
    <geom contype="1" conaffinity="0" condim="3" friction="1 0.02 0.01" group="1" />
    <position ctrllimited="true" forcelimited="true" />
  </default>
  <asset>
    <material name="skin" rgba="0.87 0.72 0.6 1" />
    <material name="shirt" rgba="0.47 0.55 0.69 1" />
    <material name="trousers" rgba="0.25 0.3 0.4 1" />
    <material name="shoes" rgba="0.15 0.15 0.15 1" />
  </asset>
  <worldbody>
    <body name="pelvis" pos="0 0 0.917">
      <freejoint name="root" />
      <inertial pos="0 0 0.04" mass="7.26" fullinertia="0.061371276 0.029648479 0.061371276 0 0 7.0438759e-18" />
      <geom mass="0" name="pelvis_0" material="trousers" type="capsule" fromto="0 -0.07 0.04 0 0.07 0.04" size="0.095" />
      <site name="pelvis" size="0.01" group="5" />
      <body name="torso" pos="0 0 0.24">
        <inertial pos="-0.0122362 0 0.159071" mass="20.99" fullinertia="0.30718911 0.26942553 0.16135724 0 0.0047374599 0" />
        <joint name="chest_y" axis="0 1 0" range="-0.6981317008 1.570796327" />
        <joint name="chest_z" axis="0 0 1" range="-1.047197551 1.047197551" />
        <joint name="chest_x" axis="1 0 0" range="-0.7853981634 0.7853981634" />
        <geom mass="0" name="torso_0" material="shirt" type="capsule" fromto="-0.01 0 0.06 -0.01 0 0.2" size="0.125" />
        <geom mass="0" name="torso_1" material="shirt" type="capsule" fromto="-0.02 -0.12 0.26 -0.02 0.12 0.26" size="0.065" />
        <site name="torso" size="0.01" group="5" />
        <body name="head" pos="-0.01 0 0.34">
          <inertial pos="0.017106 0 0.118778" mass="4.51" fullinertia="0.024817082 0.024996933 0.015713276 0 -0.0012897858 0" />
          <joint name="neck_y" axis="0 1 0" range="-1.047197551 1.221730476" />
          <joint name="neck_x" axis="1 0 0" range="-0.7853981634 0.7853981634" />
          <joint name="neck_z" axis="0 0 1" range="-1.396263402 1.396263402" />
          <geom mass="0" name="head_0" material="skin" type="sphere" pos="0.02 0 0.14" size="0.1" />
          <geom mass="0" name="head_1" material="skin" type="capsule" fromto="0 0 0 0.01 0 0.06" size="0.05" />
          <site name="head" size="0.01" group="5" />
        </body>
        <body name="right_upper_arm" pos="-0.02 -0.185 0.27">
          <inertial pos="0 0 -0.155" mass="1.76" fullinertia="0.015146622 0.015146622 0.0017130194 0 0 0" />
          <joint name="right_shoulder_x" axis="1 0 0" range="-3.141592654 0.7853981634" />
          <joint name="right_shoulder_z" axis="0 0 1" range="-1.745329252 1.745329252" />
          <joint name="right_shoulder_y" axis="0 1 0" range="-2.617993878 2.094395102" />
          <geom mass="0" name="right_upper_arm_0" material="shirt" type="capsule" fromto="0 0 -0.03 0 0 -0.28" size="0.045" />
          <site name="right_upper_arm" size="0.01" group="5" />
          <body name="right_forearm" pos="0 0 -0.32">
            <inertial pos="0 0 -0.125" mass="1.05" fullinertia="0.0054353474 0.0054353474 0.00068909511 0 0 0" />
            <joint name="right_elbow" axis="0 -1 0" range="0 2.792526803" />
            <geom mass="0" name="right_forearm_0" material="skin" type="capsule" fromto="0 0 -0.03 0 0 -0.22" size="0.037" />
            <site name="right_forearm" size="0.01" group="5" />
            <body name="right_hand" pos="0 0 -0.253">
              <inertial pos="0 0 -0.06" mass="0.4" fullinertia="0.0007744 0.0007744 0.0002944 0 0 0" />
              <geom mass="0" name="right_hand_0" material="skin" type="capsule" fromto="0 0 -0.02 0 0 -0.1" size="0.04" />
              <site name="right_hand" size="0.01" group="5" />
            </body>
          </body>
        </body>
        <body name="left_upper_arm" pos="-0.02 0.185 0.27">
          <inertial pos="0 0 -0.155" mass="1.76" fullinertia="0.015146622 0.015146622 0.0017130194 0 0 0" />
          <joint name="left_shoulder_x" axis="1 0 0" range="-0.7853981634 3.141592654" />
          <joint name="left_shoulder_z" axis="0 0 1" range="-1.745329252 1.745329252" />
          <joint name="left_shoulder_y" axis="0 1 0" range="-2.617993878 2.094395102" />
          <geom mass="0" name="left_upper_arm_0" material="shirt" type="capsule" fromto="0 0 -0.03 0 0 -0.28" size="0.045" />
          <site name="left_upper_arm" size="0.01" group="5" />
          <body name="left_forearm" pos="0 0 -0.32">
            <inertial pos="0 0 -0.125" mass="1.05" fullinertia="0.0054353474 0.0054353474 0.00068909511 0 0 0" />
            <joint name="left_elbow" axis="0 -1 0" range="0 2.792526803" />
            <geom mass="0" name="left_forearm_0" material="skin" type="capsule" fromto="0 0 -0.03 0 0 -0.22" size="0.037" />
            <site name="left_forearm" size="0.01" group="5" />
            <body name="left_hand" pos="0 0 -0.253">
              <inertial pos="0 0 -0.06" mass="0.4" fullinertia="0.0007744 0.0007744 0.0002944 0 0 0" />
              <geom mass="0" name="left_hand_0" material="skin" type="capsule" fromto="0 0 -0.02 0 0 -0.1" size="0.04" />
              <site name="left_hand" size="0.01" group="5" />
            </body>
          </body>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.09 0">
        <inertial pos="0 0 -0.205" mass="9.2" fullinertia="0.1445446 0.1445446 0.018626504 0 0 0" />
        <joint name="right_hip_y" axis="0 1 0" range="-2.617993878 0.6981317008" />
        <joint name="right_hip_z" axis="0 0 1" range="-1.047197551 1.047197551" />
        <joint name="right_hip_x" axis="1 0 0" range="-1.396263402 0.6108652382" />
        <geom mass="0" name="right_thigh_0" material="trousers" type="capsule" fromto="0 0 -0.04 0 0 -0.37" size="0.065" />
        <site name="right_thigh" size="0.01" group="5" />
        <body name="right_shin" pos="0 0 -0.424">
          <inertial pos="0 0 -0.205" mass="2.81" fullinertia="0.038927945 0.038927945 0.0033944328 0 0 0" />
          <joint name="right_knee" axis="0 1 0" range="0 2.792526803" />
          <geom mass="0" name="right_shin_0" material="trousers" type="capsule" fromto="0 0 -0.04 0 0 -0.37" size="0.05" />
          <site name="right_shin" size="0.01" group="5" />
          <body name="right_foot" pos="0 0 -0.426">
            <inertial pos="0.055 0 -0.0335" mass="0.89" fullinertia="0.00093368417 0.0053466008 0.0056144167 0 0 0" />
            <joint name="right_ankle_y" axis="0 1 0" range="-1.134464014 1.047197551" />
            <joint name="right_ankle_x" axis="1 0 0" range="-0.6981317008 0.6981317008" />
            <joint name="right_ankle_z" axis="0 0 1" range="-0.7853981634 0.7853981634" />
            <geom mass="0" name="right_foot_0" material="shoes" type="box" pos="0.055 0 -0.0335" size="0.13 0.045 0.0335" />
            <site name="right_foot" size="0.01" group="5" />
          </body>
        </body>
      </body>
      <body name="left_thigh" pos="0 0.09 0">
        <inertial pos="0 0 -0.205" mass="9.2" fullinertia="0.1445446 0.1445446 0.018626504 0 0 0" />
        <joint name="left_hip_y" axis="0 1 0" range="-2.617993878 0.6981317008" />
        <joint name="left_hip_z" axis="0 0 1" range="-1.047197551 1.047197551" />
        <joint name="left_hip_x" axis="1 0 0" range="-0.6108652382 1.396263402" />
        <geom mass="0" name="left_thigh_0" material="trousers" type="capsule" fromto="0 0 -0.04 0 0 -0.37" size="0.065" />
        <site name="left_thigh" size="0.01" group="5" />
        <body name="left_shin" pos="0 0 -0.424">
          <inertial pos="0 0 -0.205" mass="2.81" fullinertia="0.038927945 0.038927945 0.0033944328 0 0 0" />
          <joint name="left_knee" axis="0 1 0" range="0 2.792526803" />
          <geom mass="0" name="left_shin_0" material="trousers" type="capsule" fromto="0 0 -0.04 0 0 -0.37" size="0.05" />
          <site name="left_shin" size="0.01" group="5" />
          <body name="left_foot" pos="0 0 -0.426">
            <inertial pos="0.055 0 -0.0335" mass="0.89" fullinertia="0.00093368417 0.0053466008 0.0056144167 0 0 0" />
            <joint name="left_ankle_y" axis="0 1 0" range="-1.134464014 1.047197551" />
            <joint name="left_ankle_x" axis="1 0 0" range="-0.6981317008 0.6981317008" />
            <joint name="left_ankle_z" axis="0 0 1" range="-0.7853981634 0.7853981634" />
            <geom mass="0" name="left_foot_0" material="shoes" type="box" pos="0.055 0 -0.0335" size="0.13 0.045 0.0335" />
            <site name="left_foot" size="0.01" group="5" />
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="chest_y" joint="chest_y" kp="1000" kv="100" ctrlrange="-0.6981317008 1.570796327" forcerange="-250 250" />
    <position name="chest_z" joint="chest_z" kp="1000" kv="100" ctrlrange="-1.047197551 1.047197551" forcerange="-250 250" />
    <position name="chest_x" joint="chest_x" kp="1000" kv="100" ctrlrange="-0.7853981634 0.7853981634" forcerange="-250 250" />
    <position name="neck_y" joint="neck_y" kp="150" kv="15" ctrlrange="-1.047197551 1.221730476" forcerange="-60 60" />
    <position name="neck_x" joint="neck_x" kp="150" kv="15" ctrlrange="-0.7853981634 0.7853981634" forcerange="-60 60" />
    <position name="neck_z" joint="neck_z" kp="150" kv="15" ctrlrange="-1.396263402 1.396263402" forcerange="-60 60" />
    <position name="right_hip_y" joint="right_hip_y" kp="600" kv="60" ctrlrange="-2.617993878 0.6981317008" forcerange="-300 300" />
    <position name="right_hip_z" joint="right_hip_z" kp="600" kv="60" ctrlrange="-1.047197551 1.047197551" forcerange="-300 300" />
    <position name="right_hip_x" joint="right_hip_x" kp="600" kv="60" ctrlrange="-1.396263402 0.6108652382" forcerange="-300 300" />
    <position name="right_knee" joint="right_knee" kp="600" kv="60" ctrlrange="0 2.792526803" forcerange="-250 250" />
    <position name="right_ankle_y" joint="right_ankle_y" kp="400" kv="40" ctrlrange="-1.134464014 1.047197551" forcerange="-150 150" />
    <position name="right_ankle_x" joint="right_ankle_x" kp="400" kv="40" ctrlrange="-0.6981317008 0.6981317008" forcerange="-150 150" />
    <position name="right_ankle_z" joint="right_ankle_z" kp="400" kv="40" ctrlrange="-0.7853981634 0.7853981634" forcerange="-150 150" />
    <position name="right_shoulder_x" joint="right_shoulder_x" kp="400" kv="40" ctrlrange="-3.141592654 0.7853981634" forcerange="-120 120" />
    <position name="right_shoulder_z" joint="right_shoulder_z" kp="400" kv="40" ctrlrange="-1.745329252 1.745329252" forcerange="-120 120" />
    <position name="right_shoulder_y" joint="right_shoulder_y" kp="400" kv="40" ctrlrange="-2.617993878 2.094395102" forcerange="-120 120" />
    <position name="right_elbow" joint="right_elbow" kp="300" kv="30" ctrlrange="0 2.792526803" forcerange="-80 80" />
    <position name="left_hip_y" joint="left_hip_y" kp="600" kv="60" ctrlrange="-2.617993878 0.6981317008" forcerange="-300 300" />
    <position name="left_hip_z" joint="left_hip_z" kp="600" kv="60" ctrlrange="-1.047197551 1.047197551" forcerange="-300 300" />
    <position name="left_hip_x" joint="left_hip_x" kp="600" kv="60" ctrlrange="-0.6108652382 1.396263402" forcerange="-300 300" />
    <position name="left_knee" joint="left_knee" kp="600" kv="60" ctrlrange="0 2.792526803" forcerange="-250 250" />
    <position name="left_ankle_y" joint="left_ankle_y" kp="400" kv="40" ctrlrange="-1.134464014 1.047197551" forcerange="-150 150" />
    <position name="left_ankle_x" joint="left_ankle_x" kp="400" kv="40" ctrlrange="-0.6981317008 0.6981317008" forcerange="-150 150" />
    <position name="left_ankle_z" joint="left_ankle_z" kp="400" kv="40" ctrlrange="-0.7853981634 0.7853981634" forcerange="-150 150" />
    <position name="left_shoulder_x" joint="left_shoulder_x" kp="400" kv="40" ctrlrange="-0.7853981634 3.141592654" forcerange="-120 120" />
    <position name="left_shoulder_z" joint="left_shoulder_z" kp="400" kv="40" ctrlrange="-1.745329252 1.745329252" forcerange="-120 120" />
    <position name="left_shoulder_y" joint="left_shoulder_y" kp="400" kv="40" ctrlrange="-2.617993878 2.094395102" forcerange="-120 120" />
    <position name="left_elbow" joint="left_elbow" kp="300" kv="30" ctrlrange="0 2.792526803" forcerange="-80 80" />
  </actuator>
  <keyframe>
    <key name="stand" qpos="0 0 0.917 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" />
  </keyframe>
</mujoco>
