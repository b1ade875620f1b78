<!-- Unitree Go1 (MJCF), primitive geometry only; same bodies/joints/axes/offsets/inertials as go1.urdf.
     Figures: /work/shared/robots/go1-facts.md (Unitree URDF, MuJoCo Menagerie Go1, legged SDK go1_const.h).
     Joint ranges here are the Menagerie MJCF column (the URDF carries the Unitree URDF column; they
     disagree on purpose, as the published models do). Actuators are torque motors: the environment
     computes the PD law tau = Kp (q* - q) - Kd qd itself (see README.md). Load scene.xml for a floor. -->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>
  <!-- 200 Hz physics (policy at 50 Hz = decimation 4). Elliptic friction cone with impratio 100 as in
       Menagerie's Go1: stops the slow stance creep a pyramidal cone shows under a soft PD. -->
  <option timestep="0.005" cone="elliptic" impratio="100"/>

  <default>
    <default class="go1">
      <!-- armature / frictionloss as in Menagerie's Go1; passive damping kept small (Menagerie: 2,
           abduction 1) because the env's PD supplies the damping Kd. -->
      <joint axis="0 1 0" damping="0.1" armature="0.01" frictionloss="0.2"/>
      <motor gear="1" ctrlrange="-23.7 23.7" forcerange="-23.7 23.7"/>
      <!-- legs: visual only; never collide with anything -->
      <geom contype="0" conaffinity="0" group="1" density="0"/>
      <default class="hip">
        <joint axis="1 0 0" range="-0.863 0.863"/>
      </default>
      <default class="thigh">
        <joint range="-0.686 4.501"/>
      </default>
      <default class="calf">
        <joint range="-2.818 -0.888"/>
        <motor ctrlrange="-35.55 35.55" forcerange="-35.55 35.55"/>
      </default>
      <!-- trunk and feet: collide with the world (floor contype=1) but not with each other -->
      <default class="collision">
        <geom contype="0" conaffinity="1" group="0" condim="3" friction="0.8 0.02 0.01"/>
        <!-- feet use MuJoCo's default solref/solimp (about 5 mm sink at rest); Menagerie's softer
             foot solimp="0.015 1 0.031" lets the feet sink about 12 mm into the floor -->
        <default class="foot">
          <geom type="sphere" size="0.023" mass="0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="dark" rgba="0.2 0.2 0.2 1"/>
    <material name="silver" rgba="0.8 0.8 0.75 1"/>
    <material name="black" rgba="0.05 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <body name="trunk" pos="0 0 0.27" childclass="go1">
      <freejoint name="root"/>
      <inertial pos="0.0223 0.002 -0.0005" mass="5.204" diaginertia="0.0168101 0.0630105 0.0716565"/>
      <geom name="trunk" class="collision" type="box" size="0.125 0.04 0.057" material="silver"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0049 0.0076 -0.0001" mass="0.68" diaginertia="0.000399 0.000734 0.000468"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 -0.045 0" quat="0.7071068 0.7071068 0 0" material="dark"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003 0.0193 -0.0305" mass="1.009" diaginertia="0.004609 0.004787 0.000709"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065" material="silver"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.1462" mass="0.196" diaginertia="0.001485 0.001498 3.58e-05"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom type="cylinder" size="0.011 0.1065" pos="0 0 -0.1065" material="dark"/>
            <body name="FR_foot" pos="0 0 -0.213">
              <geom name="FR_foot" class="foot" material="black"/>
            </body>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0049 -0.0076 -0.0001" mass="0.68" diaginertia="0.000399 0.000734 0.000468"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 0.045 0" quat="0.7071068 0.7071068 0 0" material="dark"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003 -0.0193 -0.0305" mass="1.009" diaginertia="0.004609 0.004787 0.000709"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065" material="silver"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.1462" mass="0.196" diaginertia="0.001485 0.001498 3.58e-05"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom type="cylinder" size="0.011 0.1065" pos="0 0 -0.1065" material="dark"/>
            <body name="FL_foot" pos="0 0 -0.213">
              <geom name="FL_foot" class="foot" material="black"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0049 0.0076 -0.0001" mass="0.68" diaginertia="0.000399 0.000734 0.000468"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 -0.045 0" quat="0.7071068 0.7071068 0 0" material="dark"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003 0.0193 -0.0305" mass="1.009" diaginertia="0.004609 0.004787 0.000709"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065" material="silver"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.1462" mass="0.196" diaginertia="0.001485 0.001498 3.58e-05"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom type="cylinder" size="0.011 0.1065" pos="0 0 -0.1065" material="dark"/>
            <body name="RR_foot" pos="0 0 -0.213">
              <geom name="RR_foot" class="foot" material="black"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0049 -0.0076 -0.0001" mass="0.68" diaginertia="0.000399 0.000734 0.000468"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 0.045 0" quat="0.7071068 0.7071068 0 0" material="dark"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003 -0.0193 -0.0305" mass="1.009" diaginertia="0.004609 0.004787 0.000709"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom type="box" size="0.017 0.01225 0.1065" pos="0 0 -0.1065" material="silver"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.1462" mass="0.196" diaginertia="0.001485 0.001498 3.58e-05"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom type="cylinder" size="0.011 0.1065" pos="0 0 -0.1065" material="dark"/>
            <body name="RL_foot" pos="0 0 -0.213">
              <geom name="RL_foot" class="foot" material="black"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- torque motors, order FR, FL, RR, RL x (hip, thigh, calf) = joint order = SDK motor order -->
  <actuator>
    <motor class="hip" name="FR_hip" joint="FR_hip_joint"/>
    <motor class="thigh" name="FR_thigh" joint="FR_thigh_joint"/>
    <motor class="calf" name="FR_calf" joint="FR_calf_joint"/>
    <motor class="hip" name="FL_hip" joint="FL_hip_joint"/>
    <motor class="thigh" name="FL_thigh" joint="FL_thigh_joint"/>
    <motor class="calf" name="FL_calf" joint="FL_calf_joint"/>
    <motor class="hip" name="RR_hip" joint="RR_hip_joint"/>
    <motor class="thigh" name="RR_thigh" joint="RR_thigh_joint"/>
    <motor class="calf" name="RR_calf" joint="RR_calf_joint"/>
    <motor class="hip" name="RL_hip" joint="RL_hip_joint"/>
    <motor class="thigh" name="RL_thigh" joint="RL_thigh_joint"/>
    <motor class="calf" name="RL_calf" joint="RL_calf_joint"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <jointpos name="FR_hip_pos" joint="FR_hip_joint"/>
    <jointpos name="FR_thigh_pos" joint="FR_thigh_joint"/>
    <jointpos name="FR_calf_pos" joint="FR_calf_joint"/>
    <jointpos name="FL_hip_pos" joint="FL_hip_joint"/>
    <jointpos name="FL_thigh_pos" joint="FL_thigh_joint"/>
    <jointpos name="FL_calf_pos" joint="FL_calf_joint"/>
    <jointpos name="RR_hip_pos" joint="RR_hip_joint"/>
    <jointpos name="RR_thigh_pos" joint="RR_thigh_joint"/>
    <jointpos name="RR_calf_pos" joint="RR_calf_joint"/>
    <jointpos name="RL_hip_pos" joint="RL_hip_joint"/>
    <jointpos name="RL_thigh_pos" joint="RL_thigh_joint"/>
    <jointpos name="RL_calf_pos" joint="RL_calf_joint"/>
    <jointvel name="FR_hip_vel" joint="FR_hip_joint"/>
    <jointvel name="FR_thigh_vel" joint="FR_thigh_joint"/>
    <jointvel name="FR_calf_vel" joint="FR_calf_joint"/>
    <jointvel name="FL_hip_vel" joint="FL_hip_joint"/>
    <jointvel name="FL_thigh_vel" joint="FL_thigh_joint"/>
    <jointvel name="FL_calf_vel" joint="FL_calf_joint"/>
    <jointvel name="RR_hip_vel" joint="RR_hip_joint"/>
    <jointvel name="RR_thigh_vel" joint="RR_thigh_joint"/>
    <jointvel name="RR_calf_vel" joint="RR_calf_joint"/>
    <jointvel name="RL_hip_vel" joint="RL_hip_joint"/>
    <jointvel name="RL_thigh_vel" joint="RL_thigh_joint"/>
    <jointvel name="RL_calf_vel" joint="RL_calf_joint"/>
  </sensor>

  <keyframe>
    <!-- Menagerie "home": trunk at 0.27 m, every leg (hip, thigh, calf) = (0, 0.9, -1.8) -->
    <key name="home" qpos="0 0 0.27 1 0 0 0 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8"/>
  </keyframe>
</mujoco>
