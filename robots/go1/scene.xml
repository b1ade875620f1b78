<!-- Go1 on a flat checker floor. Load this file (not go1.xml) for simulation:
     mujoco.MjModel.from_xml_path("robots/go1/scene.xml"). No image files: textures are builtin. -->
<mujoco model="go1 scene">
  <include file="go1.xml"/>

  <statistic center="0 0 0.15" extent="0.8"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="-130" elevation="-20" offwidth="1280" offheight="720"/>
    <quality shadowsize="4096"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="true"/>
    <!-- contype=1 collides with the robot's trunk and feet (contype=0 conaffinity=1); legs are visual only -->
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="1" conaffinity="1"
          condim="3" friction="0.8 0.02 0.01"/>
  </worldbody>
</mujoco>
