<!-- PhantomX-like hexapod with 18 Dynamixel AX-12A servos.
     Every dimension, mass and joint parameter is listed with its unit and source in README.md.
     Units: m, kg, rad (angles in this file: degrees, see <compiler>).
     Joint axes: coxa yaws about +z; femur and tibia turn about -y of the leg frame, so a
     positive angle lifts the foot. At qpos = 0 a leg is stretched out horizontally. -->
<mujoco model="hexapod">
  <compiler angle="degree" autolimits="true"/>

  <default>
    <default class="hexapod">
      <!-- armature: AX-12A rotor inertia reflected through the 254:1 gearbox (estimate);
           frictionloss: gearbox stiction (estimate). No joint damping: back-EMF damping
           comes out of the electrical servo model in sim/servo.py. -->
      <joint type="hinge" armature="0.005" frictionloss="0.02" damping="0"/>
      <motor ctrlrange="-1.6 1.6" ctrllimited="true"/>
      <geom contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.17 1"/>
      <site group="3" size="0.005"/>
      <default class="coxa">
        <joint axis="0 0 1" range="-60 60"/>
      </default>
      <default class="femur">
        <joint axis="0 -1 0" range="-95 95"/>
      </default>
      <default class="tibia">
        <joint axis="0 -1 0" range="-145 30"/>
      </default>
      <default class="link">
        <geom type="capsule" size="0.008" rgba="0.75 0.75 0.78 1"/>
      </default>
      <default class="servo">
        <!-- AX-12A case 32 x 50 x 40 mm -->
        <geom type="box" size="0.020 0.016 0.025" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="shin">
        <geom type="capsule" size="0.009" contype="1" conaffinity="0" condim="3" group="1"
              rgba="0.75 0.75 0.78 1"/>
      </default>
      <default class="foot">
        <!-- rubber foot tip, 12 mm radius -->
        <geom type="sphere" size="0.012" contype="1" conaffinity="0" condim="3" group="1"
              friction="1.0 0.005 0.0001" rgba="0.05 0.05 0.05 1"/>
      </default>
      <default class="trunk">
        <geom type="box" contype="1" conaffinity="0" condim="3" group="1" rgba="0.2 0.2 0.22 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="torso" pos="0 0 0.112" childclass="hexapod">
      <freejoint name="root"/>
      <!-- frame plates, brackets, wiring and hardware -->
      <geom name="trunk" class="trunk" size="0.13 0.075 0.02" mass="0.697"/>
      <!-- 3S 2200 mAh LiPo, under the top plate -->
      <geom name="battery" type="box" size="0.052 0.017 0.012" pos="-0.02 0 -0.005" mass="0.19"/>
      <!-- onboard computer and servo controller on the top plate -->
      <geom name="computer" type="box" size="0.04 0.04 0.012" pos="-0.04 0 0.032" mass="0.12"/>
      <geom name="controller" type="box" size="0.025 0.02 0.005" pos="0.04 0 0.025" mass="0.04"/>
      <!-- ASUS Xtion Pro Live on a mast at the front -->
      <geom name="camera_mount" type="box" size="0.01 0.02 0.02" pos="0.10 0 0.04" mass="0.06"/>
      <geom name="camera_body" type="box" size="0.018 0.09 0.015" pos="0.115 0 0.06" mass="0.17"/>
      <!-- looks along +x, pitched 25 deg down; fovy = Xtion vertical FOV -->
      <camera name="rgbd" pos="0.135 0 0.06" xyaxes="0 -1 0 0.4226 0 0.9063" fovy="45"/>
      <site name="imu" pos="0 0 0"/>
      <geom class="servo" name="lf_coxa_servo" pos="0.12 0.06 0" euler="0 0 45" mass="0.0546"/>
      <geom class="servo" name="lm_coxa_servo" pos="0.0 0.065 0" euler="0 0 90" mass="0.0546"/>
      <geom class="servo" name="lr_coxa_servo" pos="-0.12 0.06 0" euler="0 0 135" mass="0.0546"/>
      <geom class="servo" name="rf_coxa_servo" pos="0.12 -0.06 0" euler="0 0 -45" mass="0.0546"/>
      <geom class="servo" name="rm_coxa_servo" pos="0.0 -0.065 0" euler="0 0 -90" mass="0.0546"/>
      <geom class="servo" name="rr_coxa_servo" pos="-0.12 -0.06 0" euler="0 0 -135" mass="0.0546"/>
      <body name="lf_coxa" pos="0.12 0.06 0" euler="0 0 45">
        <joint name="lf_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.052 0 0" mass="0.020"/>
        <geom class="servo" pos="0.052 0 0" mass="0.0546"/>
        <body name="lf_femur" pos="0.052 0 0">
          <joint name="lf_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.066 0 0" mass="0.030"/>
          <geom class="servo" pos="0.066 0 0" mass="0.0546"/>
          <body name="lf_tibia" pos="0.066 0 0">
            <joint name="lf_tibia" class="tibia"/>
            <geom class="shin" fromto="0 0 0 0.13 0 0" mass="0.032"/>
            <geom class="foot" name="lf_foot" pos="0.13 0 0" mass="0.008"/>
            <site name="lf_foot" pos="0.13 0 0"/>
          </body>
        </body>
      </body>
      <body name="lm_coxa" pos="0.0 0.065 0" euler="0 0 90">
        <joint name="lm_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.052 0 0" mass="0.020"/>
        <geom class="servo" pos="0.052 0 0" mass="0.0546"/>
        <body name="lm_femur" pos="0.052 0 0">
          <joint name="lm_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.066 0 0" mass="0.030"/>
          <geom class="servo" pos="0.066 0 0" mass="0.0546"/>
          <body name="lm_tibia" pos="0.066 0 0">
            <joint name="lm_tibia" class="tibia"/>
            <geom class="shin" fromto="0 0 0 0.13 0 0" mass="0.032"/>
            <geom class="foot" name="lm_foot" pos="0.13 0 0" mass="0.008"/>
            <site name="lm_foot" pos="0.13 0 0"/>
          </body>
        </body>
      </body>
      <body name="lr_coxa" pos="-0.12 0.06 0" euler="0 0 135">
        <joint name="lr_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.052 0 0" mass="0.020"/>
        <geom class="servo" pos="0.052 0 0" mass="0.0546"/>
        <body name="lr_femur" pos="0.052 0 0">
          <joint name="lr_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.066 0 0" mass="0.030"/>
          <geom class="servo" pos="0.066 0 0" mass="0.0546"/>
          <body name="lr_tibia" pos="0.066 0 0">
            <joint name="lr_tibia" class="tibia"/>
            <geom class="shin" fromto="0 0 0 0.13 0 0" mass="0.032"/>
            <geom class="foot" name="lr_foot" pos="0.13 0 0" mass="0.008"/>
            <site name="lr_foot" pos="0.13 0 0"/>
          </body>
        </body>
      </body>
      <body name="rf_coxa" pos="0.12 -0.06 0" euler="0 0 -45">
        <joint name="rf_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.052 0 0" mass="0.020"/>
        <geom class="servo" pos="0.052 0 0" mass="0.0546"/>
        <body name="rf_femur" pos="0.052 0 0">
          <joint name="rf_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.066 0 0" mass="0.030"/>
          <geom class="servo" pos="0.066 0 0" mass="0.0546"/>
          <body name="rf_tibia" pos="0.066 0 0">
            <joint name="rf_tibia" class="tibia"/>
            <geom class="shin" fromto="0 0 0 0.13 0 0" mass="0.032"/>
            <geom class="foot" name="rf_foot" pos="0.13 0 0" mass="0.008"/>
            <site name="rf_foot" pos="0.13 0 0"/>
          </body>
        </body>
      </body>
      <body name="rm_coxa" pos="0.0 -0.065 0" euler="0 0 -90">
        <joint name="rm_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.052 0 0" mass="0.020"/>
        <geom class="servo" pos="0.052 0 0" mass="0.0546"/>
        <body name="rm_femur" pos="0.052 0 0">
          <joint name="rm_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.066 0 0" mass="0.030"/>
          <geom class="servo" pos="0.066 0 0" mass="0.0546"/>
          <body name="rm_tibia" pos="0.066 0 0">
            <joint name="rm_tibia" class="tibia"/>
            <geom class="shin" fromto="0 0 0 0.13 0 0" mass="0.032"/>
            <geom class="foot" name="rm_foot" pos="0.13 0 0" mass="0.008"/>
            <site name="rm_foot" pos="0.13 0 0"/>
          </body>
        </body>
      </body>
      <body name="rr_coxa" pos="-0.12 -0.06 0" euler="0 0 -135">
        <joint name="rr_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.052 0 0" mass="0.020"/>
        <geom class="servo" pos="0.052 0 0" mass="0.0546"/>
        <body name="rr_femur" pos="0.052 0 0">
          <joint name="rr_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.066 0 0" mass="0.030"/>
          <geom class="servo" pos="0.066 0 0" mass="0.0546"/>
          <body name="rr_tibia" pos="0.066 0 0">
            <joint name="rr_tibia" class="tibia"/>
            <geom class="shin" fromto="0 0 0 0.13 0 0" mass="0.032"/>
            <geom class="foot" name="rr_foot" pos="0.13 0 0" mass="0.008"/>
            <site name="rr_foot" pos="0.13 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="lf_coxa" joint="lf_coxa" class="hexapod" gear="1"/>
    <motor name="lf_femur" joint="lf_femur" class="hexapod" gear="1"/>
    <motor name="lf_tibia" joint="lf_tibia" class="hexapod" gear="1"/>
    <motor name="lm_coxa" joint="lm_coxa" class="hexapod" gear="1"/>
    <motor name="lm_femur" joint="lm_femur" class="hexapod" gear="1"/>
    <motor name="lm_tibia" joint="lm_tibia" class="hexapod" gear="1"/>
    <motor name="lr_coxa" joint="lr_coxa" class="hexapod" gear="1"/>
    <motor name="lr_femur" joint="lr_femur" class="hexapod" gear="1"/>
    <motor name="lr_tibia" joint="lr_tibia" class="hexapod" gear="1"/>
    <motor name="rf_coxa" joint="rf_coxa" class="hexapod" gear="1"/>
    <motor name="rf_femur" joint="rf_femur" class="hexapod" gear="1"/>
    <motor name="rf_tibia" joint="rf_tibia" class="hexapod" gear="1"/>
    <motor name="rm_coxa" joint="rm_coxa" class="hexapod" gear="1"/>
    <motor name="rm_femur" joint="rm_femur" class="hexapod" gear="1"/>
    <motor name="rm_tibia" joint="rm_tibia" class="hexapod" gear="1"/>
    <motor name="rr_coxa" joint="rr_coxa" class="hexapod" gear="1"/>
    <motor name="rr_femur" joint="rr_femur" class="hexapod" gear="1"/>
    <motor name="rr_tibia" joint="rr_tibia" class="hexapod" gear="1"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
  </sensor>

  <keyframe>
    <!-- standing: feet 0.142 m from each coxa axis, 0.100 m below the torso origin
         (sim.gait stance defaults; a test checks the two agree) -->
    <key name="home" qpos="0 0 0.112 1 0 0 0 0 0.4146 -1.7558 0 0.4146 -1.7558 0 0.4146 -1.7558 0 0.4146 -1.7558 0 0.4146 -1.7558 0 0.4146 -1.7558"/>
  </keyframe>
</mujoco>
