<mujoco model="cycloid_like scene">
  <!-- The robot file holds the robot only; the floor, light and (through sim3d.physics.build_model) any
       obstacles belong to the scene. Floor friction 0.7 (Nao sole, robot-parameters.md); the contact
       solref/solimp of the feet are set in the robot's "foot" class. -->
  <include file="cycloid_like.xml"/>
  <statistic center="0 0 0.2" extent="0.6"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20"/>
  </visual>
  <asset>
    <!-- A small skybox: a gradient looks the same at 64 px, and MuJoCo builds the 512 x 3072 one at every
         compile (12 of the scene's 13 ms; every episode compiles its own scene with its obstacles). -->
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="384"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>
  <worldbody>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="1" conaffinity="1"
      condim="3" friction="0.7 0.005 0.0001"/>
  </worldbody>
</mujoco>
