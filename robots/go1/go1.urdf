<?xml version="1.0"?>
<!-- Unitree Go1, primitive geometry only. Figures: /work/shared/robots/go1-facts.md (Unitree URDF,
     MuJoCo Menagerie Go1, legged SDK go1_const.h); see robots/go1/README.md.
     Joint limits here are the Unitree URDF column; go1.xml carries the Menagerie MJCF column. -->
<robot name="go1">
  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <material name="silver"><color rgba="0.8 0.8 0.75 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>

  <link name="trunk">
    <inertial>
      <origin xyz="0.0223 0.002 -0.0005" rpy="0 0 0"/>
      <mass value="5.204"/>
      <inertia ixx="0.0168101" ixy="0" ixz="0" iyy="0.0630105" iyz="0" izz="0.0716565"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.25 0.08 0.114"/>
      </geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.25 0.08 0.114"/>
      </geometry>
    </collision>
  </link>

  <link name="imu_link"/>
  <joint name="imu_joint" type="fixed">
    <parent link="trunk"/>
    <child link="imu_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- FR leg -->
  <joint name="FR_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <origin xyz="0.1881 -0.04675 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8029" upper="0.8029" effort="33.5" velocity="50"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="FR_hip">
    <inertial>
      <origin xyz="-0.0049 0.0076 -0.0001" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.000399" ixy="0" ixz="0" iyy="0.000734" iyz="0" izz="0.000468"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>

  <joint name="FR_thigh_joint" type="revolute">
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0472" upper="4.1888" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="FR_thigh">
    <inertial>
      <origin xyz="-0.003 0.0193 -0.0305" rpy="0 0 0"/>
      <mass value="1.009"/>
      <inertia ixx="0.004609" ixy="0" ixz="0" iyy="0.004787" iyz="0" izz="0.000709"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="FR_calf_joint" type="revolute">
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6965" upper="-0.9163" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="FR_calf">
    <inertial>
      <origin xyz="0.0043 0.001 -0.1462" rpy="0 0 0"/>
      <mass value="0.196"/>
      <inertia ixx="0.001485" ixy="0" ixz="0" iyy="0.001498" iyz="0" izz="3.58e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="FR_foot_joint" type="fixed">
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
  </joint>

  <!-- foot: massless (the published calf mass 0.196 kg includes the foot) -->
  <link name="FR_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
    </collision>
  </link>

  <!-- FL leg -->
  <joint name="FL_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <origin xyz="0.1881 0.04675 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8029" upper="0.8029" effort="33.5" velocity="50"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="FL_hip">
    <inertial>
      <origin xyz="-0.0049 -0.0076 -0.0001" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.000399" ixy="0" ixz="0" iyy="0.000734" iyz="0" izz="0.000468"/>
    </inertial>
    <visual>
      <origin xyz="0 0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>

  <joint name="FL_thigh_joint" type="revolute">
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0472" upper="4.1888" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="FL_thigh">
    <inertial>
      <origin xyz="-0.003 -0.0193 -0.0305" rpy="0 0 0"/>
      <mass value="1.009"/>
      <inertia ixx="0.004609" ixy="0" ixz="0" iyy="0.004787" iyz="0" izz="0.000709"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="FL_calf_joint" type="revolute">
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6965" upper="-0.9163" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="FL_calf">
    <inertial>
      <origin xyz="0.0043 0.001 -0.1462" rpy="0 0 0"/>
      <mass value="0.196"/>
      <inertia ixx="0.001485" ixy="0" ixz="0" iyy="0.001498" iyz="0" izz="3.58e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="FL_foot_joint" type="fixed">
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
  </joint>

  <!-- foot: massless (the published calf mass 0.196 kg includes the foot) -->
  <link name="FL_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
    </collision>
  </link>

  <!-- RR leg -->
  <joint name="RR_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <origin xyz="-0.1881 -0.04675 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8029" upper="0.8029" effort="33.5" velocity="50"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="RR_hip">
    <inertial>
      <origin xyz="0.0049 0.0076 -0.0001" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.000399" ixy="0" ixz="0" iyy="0.000734" iyz="0" izz="0.000468"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>

  <joint name="RR_thigh_joint" type="revolute">
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0472" upper="4.1888" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="RR_thigh">
    <inertial>
      <origin xyz="-0.003 0.0193 -0.0305" rpy="0 0 0"/>
      <mass value="1.009"/>
      <inertia ixx="0.004609" ixy="0" ixz="0" iyy="0.004787" iyz="0" izz="0.000709"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="RR_calf_joint" type="revolute">
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6965" upper="-0.9163" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="RR_calf">
    <inertial>
      <origin xyz="0.0043 0.001 -0.1462" rpy="0 0 0"/>
      <mass value="0.196"/>
      <inertia ixx="0.001485" ixy="0" ixz="0" iyy="0.001498" iyz="0" izz="3.58e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="RR_foot_joint" type="fixed">
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
  </joint>

  <!-- foot: massless (the published calf mass 0.196 kg includes the foot) -->
  <link name="RR_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
    </collision>
  </link>

  <!-- RL leg -->
  <joint name="RL_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <origin xyz="-0.1881 0.04675 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8029" upper="0.8029" effort="33.5" velocity="50"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="RL_hip">
    <inertial>
      <origin xyz="0.0049 -0.0076 -0.0001" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.000399" ixy="0" ixz="0" iyy="0.000734" iyz="0" izz="0.000468"/>
    </inertial>
    <visual>
      <origin xyz="0 0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.045 0" rpy="1.5707963 0 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
  </link>

  <joint name="RL_thigh_joint" type="revolute">
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0472" upper="4.1888" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="RL_thigh">
    <inertial>
      <origin xyz="-0.003 -0.0193 -0.0305" rpy="0 0 0"/>
      <mass value="1.009"/>
      <inertia ixx="0.004609" ixy="0" ixz="0" iyy="0.004787" iyz="0" izz="0.000709"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <box size="0.034 0.0245 0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="RL_calf_joint" type="revolute">
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6965" upper="-0.9163" effort="33.5" velocity="28"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>

  <link name="RL_calf">
    <inertial>
      <origin xyz="0.0043 0.001 -0.1462" rpy="0 0 0"/>
      <mass value="0.196"/>
      <inertia ixx="0.001485" ixy="0" ixz="0" iyy="0.001498" iyz="0" izz="3.58e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.011" length="0.213"/>
      </geometry>
    </collision>
  </link>

  <joint name="RL_foot_joint" type="fixed">
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
  </joint>

  <!-- foot: massless (the published calf mass 0.196 kg includes the foot) -->
  <link name="RL_foot">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.023"/>
      </geometry>
    </collision>
  </link>

</robot>
