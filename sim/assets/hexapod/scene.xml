<!-- The hexapod on a flat PVC-like floor, with a sky and a key light. -->
<mujoco model="hexapod scene">
  <include file="hexapod.xml"/>

  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <global offwidth="640" offheight="480"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.1 0.1 0.15"
             width="256" height="256"/>
    <texture name="pvc" type="2d" builtin="flat" rgb1="0.82 0.80 0.76" width="64" height="64"/>
    <material name="pvc" texture="pvc" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="key" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <!-- PVC flooring: rubber on PVC, sliding friction about 0.8 (estimate); priority 1 so the
         floor's friction, not the foot's, sets the contact (terrains do the same) -->
    <geom name="floor" type="plane" size="0 0 0.05" material="pvc" friction="0.8 0.005 0.0001" priority="1"
          contype="1" conaffinity="1" condim="3"/>
  </worldbody>
</mujoco>
