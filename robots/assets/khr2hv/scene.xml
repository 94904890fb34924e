<!-- Floor, light and floor-contact sensors around the KHR-2HV. -->
<mujoco model="khr2hv scene">
  <include file="khr2hv.xml"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <texture type="2d" name="grid" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="grid" condim="3" friction="1 0.005 0.0001" solref="0.01 1" rgba="0.75 0.75 0.8 1"/>
  </worldbody>
  <sensor>
    <contact name="l_foot_floor" geom1="l_sole_g" geom2="floor" data="found force" reduce="netforce"/>
    <contact name="r_foot_floor" geom1="r_sole_g" geom2="floor" data="found force" reduce="netforce"/>
    <contact name="robot_floor" subtree1="torso" geom2="floor" data="found"/>
  </sensor>
</mujoco>
