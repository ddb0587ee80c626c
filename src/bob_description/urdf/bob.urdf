<?xml version="1.0"?>
<!-- Generated from bob_description/config/bob.yaml by `./bob description generate`; do not edit by hand. The floating base world -> pelvis is published on /tf by the simulator. -->
<robot name="bob">
  <material name="skin">
    <color rgba="0.87 0.72 0.6 1" />
  </material>
  <material name="shirt">
    <color rgba="0.47 0.55 0.69 1" />
  </material>
  <material name="trousers">
    <color rgba="0.25 0.3 0.4 1" />
  </material>
  <material name="shoes">
    <color rgba="0.15 0.15 0.15 1" />
  </material>
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0" />
      <mass value="7.26" />
      <inertia ixx="0.061371276" ixy="0" ixz="0" iyy="0.029648479" iyz="7.0438759e-18" izz="0.061371276" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 1.5708 1.5708" />
      <geometry>
        <cylinder radius="0.095" length="0.14" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 -0.07 0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.095" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0.07 0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.095" />
      </geometry>
      <material name="trousers" />
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 1.5708 1.5708" />
      <geometry>
        <cylinder radius="0.095" length="0.14" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.07 0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.095" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.07 0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.095" />
      </geometry>
    </collision>
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="-0.0122362 0 0.159071" rpy="0 0 0" />
      <mass value="20.99" />
      <inertia ixx="0.30718911" ixy="0" ixz="0.0047374599" iyy="0.26942553" iyz="0" izz="0.16135724" />
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0.13" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.125" length="0.14" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="-0.01 0 0.06" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.125" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="-0.01 0 0.2" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.125" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="-0.02 0 0.26" rpy="0 1.5708 1.5708" />
      <geometry>
        <cylinder radius="0.065" length="0.24" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="-0.02 -0.12 0.26" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="-0.02 0.12 0.26" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
      <material name="shirt" />
    </visual>
    <collision>
      <origin xyz="-0.01 0 0.13" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.125" length="0.14" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.01 0 0.06" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.125" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.01 0 0.2" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.125" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.02 0 0.26" rpy="0 1.5708 1.5708" />
      <geometry>
        <cylinder radius="0.065" length="0.24" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.02 -0.12 0.26" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.02 0.12 0.26" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
    </collision>
  </link>
  <link name="chest_y_link" />
  <joint name="chest_y" type="revolute">
    <origin xyz="0 0 0.24" rpy="0 0 0" />
    <parent link="pelvis" />
    <child link="chest_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-0.6981317008" upper="1.570796327" effort="250" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="chest_z_link" />
  <joint name="chest_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="chest_y_link" />
    <child link="chest_z_link" />
    <axis xyz="0 0 1" />
    <limit lower="-1.047197551" upper="1.047197551" effort="250" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="chest_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="chest_z_link" />
    <child link="torso" />
    <axis xyz="1 0 0" />
    <limit lower="-0.7853981634" upper="0.7853981634" effort="250" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.017106 0 0.118778" rpy="0 0 0" />
      <mass value="4.51" />
      <inertia ixx="0.024817082" ixy="0" ixz="-0.0012897858" iyy="0.024996933" iyz="0" izz="0.015713276" />
    </inertial>
    <visual>
      <origin xyz="0.02 0 0.14" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.1" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0.005 0 0.03" rpy="0 0.165149 0" />
      <geometry>
        <cylinder radius="0.05" length="0.0608276" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0.01 0 0.06" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0.02 0 0.14" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.1" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.005 0 0.03" rpy="0 0.165149 0" />
      <geometry>
        <cylinder radius="0.05" length="0.0608276" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0.01 0 0.06" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
    </collision>
  </link>
  <link name="neck_y_link" />
  <joint name="neck_y" type="revolute">
    <origin xyz="-0.01 0 0.34" rpy="0 0 0" />
    <parent link="torso" />
    <child link="neck_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-1.047197551" upper="1.221730476" effort="60" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="neck_x_link" />
  <joint name="neck_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="neck_y_link" />
    <child link="neck_x_link" />
    <axis xyz="1 0 0" />
    <limit lower="-0.7853981634" upper="0.7853981634" effort="60" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="neck_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="neck_x_link" />
    <child link="head" />
    <axis xyz="0 0 1" />
    <limit lower="-1.396263402" upper="1.396263402" effort="60" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.205" rpy="0 0 0" />
      <mass value="9.2" />
      <inertia ixx="0.1445446" ixy="0" ixz="0" iyy="0.1445446" iyz="0" izz="0.018626504" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.065" length="0.33" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
      <material name="trousers" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.065" length="0.33" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
    </collision>
  </link>
  <link name="right_hip_y_link" />
  <joint name="right_hip_y" type="revolute">
    <origin xyz="0 -0.09 0" rpy="0 0 0" />
    <parent link="pelvis" />
    <child link="right_hip_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-2.617993878" upper="0.6981317008" effort="300" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_hip_z_link" />
  <joint name="right_hip_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_hip_y_link" />
    <child link="right_hip_z_link" />
    <axis xyz="0 0 1" />
    <limit lower="-1.047197551" upper="1.047197551" effort="300" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="right_hip_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_hip_z_link" />
    <child link="right_thigh" />
    <axis xyz="1 0 0" />
    <limit lower="-1.396263402" upper="0.6108652382" effort="300" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 -0.205" rpy="0 0 0" />
      <mass value="2.81" />
      <inertia ixx="0.038927945" ixy="0" ixz="0" iyy="0.038927945" iyz="0" izz="0.0033944328" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.05" length="0.33" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
      <material name="trousers" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.05" length="0.33" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="right_knee" type="revolute">
    <origin xyz="0 0 -0.424" rpy="0 0 0" />
    <parent link="right_thigh" />
    <child link="right_shin" />
    <axis xyz="0 1 0" />
    <limit lower="0" upper="2.792526803" effort="250" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.055 0 -0.0335" rpy="0 0 0" />
      <mass value="0.89" />
      <inertia ixx="0.00093368417" ixy="0" ixz="0" iyy="0.0053466008" iyz="0" izz="0.0056144167" />
    </inertial>
    <visual>
      <origin xyz="0.055 0 -0.0335" rpy="0 0 0" />
      <geometry>
        <box size="0.26 0.09 0.067" />
      </geometry>
      <material name="shoes" />
    </visual>
    <collision>
      <origin xyz="0.055 0 -0.0335" rpy="0 0 0" />
      <geometry>
        <box size="0.26 0.09 0.067" />
      </geometry>
    </collision>
  </link>
  <link name="right_ankle_y_link" />
  <joint name="right_ankle_y" type="revolute">
    <origin xyz="0 0 -0.426" rpy="0 0 0" />
    <parent link="right_shin" />
    <child link="right_ankle_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-1.134464014" upper="1.047197551" effort="150" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_ankle_x_link" />
  <joint name="right_ankle_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_ankle_y_link" />
    <child link="right_ankle_x_link" />
    <axis xyz="1 0 0" />
    <limit lower="-0.6981317008" upper="0.6981317008" effort="150" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="right_ankle_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_ankle_x_link" />
    <child link="right_foot" />
    <axis xyz="0 0 1" />
    <limit lower="-0.7853981634" upper="0.7853981634" effort="150" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.155" rpy="0 0 0" />
      <mass value="1.76" />
      <inertia ixx="0.015146622" ixy="0" ixz="0" iyy="0.015146622" iyz="0" izz="0.0017130194" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.155" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.045" length="0.25" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.28" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
      <material name="shirt" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.155" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.045" length="0.25" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.28" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
    </collision>
  </link>
  <link name="right_shoulder_x_link" />
  <joint name="right_shoulder_x" type="revolute">
    <origin xyz="-0.02 -0.185 0.27" rpy="0 0 0" />
    <parent link="torso" />
    <child link="right_shoulder_x_link" />
    <axis xyz="1 0 0" />
    <limit lower="-3.141592654" upper="0.7853981634" effort="120" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_shoulder_z_link" />
  <joint name="right_shoulder_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_shoulder_x_link" />
    <child link="right_shoulder_z_link" />
    <axis xyz="0 0 1" />
    <limit lower="-1.745329252" upper="1.745329252" effort="120" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="right_shoulder_y" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="right_shoulder_z_link" />
    <child link="right_upper_arm" />
    <axis xyz="0 1 0" />
    <limit lower="-2.617993878" upper="2.094395102" effort="120" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0" />
      <mass value="1.05" />
      <inertia ixx="0.0054353474" ixy="0" ixz="0" iyy="0.0054353474" iyz="0" izz="0.00068909511" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.037" length="0.19" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.037" length="0.19" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
    </collision>
  </link>
  <joint name="right_elbow" type="revolute">
    <origin xyz="0 0 -0.32" rpy="0 0 0" />
    <parent link="right_upper_arm" />
    <child link="right_forearm" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="2.792526803" effort="80" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.0007744" ixy="0" ixz="0" iyy="0.0007744" iyz="0" izz="0.0002944" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.06" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
    </collision>
  </link>
  <joint name="right_wrist" type="fixed">
    <origin xyz="0 0 -0.253" rpy="0 0 0" />
    <parent link="right_forearm" />
    <child link="right_hand" />
  </joint>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.205" rpy="0 0 0" />
      <mass value="9.2" />
      <inertia ixx="0.1445446" ixy="0" ixz="0" iyy="0.1445446" iyz="0" izz="0.018626504" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.065" length="0.33" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
      <material name="trousers" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.065" length="0.33" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.065" />
      </geometry>
    </collision>
  </link>
  <link name="left_hip_y_link" />
  <joint name="left_hip_y" type="revolute">
    <origin xyz="0 0.09 0" rpy="0 0 0" />
    <parent link="pelvis" />
    <child link="left_hip_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-2.617993878" upper="0.6981317008" effort="300" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_hip_z_link" />
  <joint name="left_hip_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_hip_y_link" />
    <child link="left_hip_z_link" />
    <axis xyz="0 0 1" />
    <limit lower="-1.047197551" upper="1.047197551" effort="300" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="left_hip_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_hip_z_link" />
    <child link="left_thigh" />
    <axis xyz="1 0 0" />
    <limit lower="-0.6108652382" upper="1.396263402" effort="300" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 -0.205" rpy="0 0 0" />
      <mass value="2.81" />
      <inertia ixx="0.038927945" ixy="0" ixz="0" iyy="0.038927945" iyz="0" izz="0.0033944328" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.05" length="0.33" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
      <material name="trousers" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
      <material name="trousers" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.205" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.05" length="0.33" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.37" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.05" />
      </geometry>
    </collision>
  </link>
  <joint name="left_knee" type="revolute">
    <origin xyz="0 0 -0.424" rpy="0 0 0" />
    <parent link="left_thigh" />
    <child link="left_shin" />
    <axis xyz="0 1 0" />
    <limit lower="0" upper="2.792526803" effort="250" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.055 0 -0.0335" rpy="0 0 0" />
      <mass value="0.89" />
      <inertia ixx="0.00093368417" ixy="0" ixz="0" iyy="0.0053466008" iyz="0" izz="0.0056144167" />
    </inertial>
    <visual>
      <origin xyz="0.055 0 -0.0335" rpy="0 0 0" />
      <geometry>
        <box size="0.26 0.09 0.067" />
      </geometry>
      <material name="shoes" />
    </visual>
    <collision>
      <origin xyz="0.055 0 -0.0335" rpy="0 0 0" />
      <geometry>
        <box size="0.26 0.09 0.067" />
      </geometry>
    </collision>
  </link>
  <link name="left_ankle_y_link" />
  <joint name="left_ankle_y" type="revolute">
    <origin xyz="0 0 -0.426" rpy="0 0 0" />
    <parent link="left_shin" />
    <child link="left_ankle_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-1.134464014" upper="1.047197551" effort="150" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_ankle_x_link" />
  <joint name="left_ankle_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_ankle_y_link" />
    <child link="left_ankle_x_link" />
    <axis xyz="1 0 0" />
    <limit lower="-0.6981317008" upper="0.6981317008" effort="150" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="left_ankle_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_ankle_x_link" />
    <child link="left_foot" />
    <axis xyz="0 0 1" />
    <limit lower="-0.7853981634" upper="0.7853981634" effort="150" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.155" rpy="0 0 0" />
      <mass value="1.76" />
      <inertia ixx="0.015146622" ixy="0" ixz="0" iyy="0.015146622" iyz="0" izz="0.0017130194" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.155" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.045" length="0.25" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
      <material name="shirt" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.28" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
      <material name="shirt" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.155" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.045" length="0.25" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.28" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.045" />
      </geometry>
    </collision>
  </link>
  <link name="left_shoulder_x_link" />
  <joint name="left_shoulder_x" type="revolute">
    <origin xyz="-0.02 0.185 0.27" rpy="0 0 0" />
    <parent link="torso" />
    <child link="left_shoulder_x_link" />
    <axis xyz="1 0 0" />
    <limit lower="-0.7853981634" upper="3.141592654" effort="120" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_shoulder_z_link" />
  <joint name="left_shoulder_z" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_shoulder_x_link" />
    <child link="left_shoulder_z_link" />
    <axis xyz="0 0 1" />
    <limit lower="-1.745329252" upper="1.745329252" effort="120" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <joint name="left_shoulder_y" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="left_shoulder_z_link" />
    <child link="left_upper_arm" />
    <axis xyz="0 1 0" />
    <limit lower="-2.617993878" upper="2.094395102" effort="120" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0" />
      <mass value="1.05" />
      <inertia ixx="0.0054353474" ixy="0" ixz="0" iyy="0.0054353474" iyz="0" izz="0.00068909511" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.037" length="0.19" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.037" length="0.19" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.22" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.037" />
      </geometry>
    </collision>
  </link>
  <joint name="left_elbow" type="revolute">
    <origin xyz="0 0 -0.32" rpy="0 0 0" />
    <parent link="left_upper_arm" />
    <child link="left_forearm" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="2.792526803" effort="80" velocity="20" />
    <dynamics damping="1" />
  </joint>
  <link name="left_hand">
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.0007744" ixy="0" ixz="0" iyy="0.0007744" iyz="0" izz="0.0002944" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.06" rpy="0 3.14159 0" />
      <geometry>
        <cylinder radius="0.04" length="0.08" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.04" />
      </geometry>
    </collision>
  </link>
  <joint name="left_wrist" type="fixed">
    <origin xyz="0 0 -0.253" rpy="0 0 0" />
    <parent link="left_forearm" />
    <child link="left_hand" />
  </joint>
</robot>
