<!-- The arena the robots walk in, without a robot (dm_control's arenas, menagerie's scene
     split): physics options, a sky, the key light and the PVC floor (the terrain builder
     sets its friction, or lays collision tiles of several frictions on it).
     sim.scene attaches the hexapod (sim/assets/hexapod/hexapod.xml) where one is wanted. -->
<mujoco model="cotbench arena">
  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <global offwidth="640" offheight="480"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.1 0.1 0.15"
             width="256" height="256"/>
  </asset>

  <worldbody>
    <light name="key" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
