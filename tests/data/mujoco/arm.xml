<!-- rotframes test model: a free base with an IMU site and a driven hinged arm, every
     kinematic sensor MuJoCo has; RK4, started moving from its keyframe. -->
<mujoco model="rotframes-arm">
  <option timestep="0.002" integrator="RK4" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="base" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05" mass="2"/>
      <site name="imu" pos="0.1 0.05 0.02" euler="10 20 30"/>
      <body name="arm" pos="0.2 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" damping="0.01"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="0.3"/>
        <site name="tip" pos="0.3 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m" joint="hinge" gear="1" ctrllimited="true" ctrlrange="-0.5 0.5"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="acc" site="imu"/>
    <velocimeter name="vel" site="imu"/>
    <framelinvel name="imu_v" objtype="site" objname="imu"/>
    <frameangvel name="base_w" objtype="xbody" objname="base"/>
    <framelinacc name="base_com_a" objtype="body" objname="base"/>
    <frameangacc name="base_wdot" objtype="xbody" objname="base"/>
    <framelinvel name="tip_v" objtype="site" objname="tip"/>
    <framelinacc name="tip_a" objtype="site" objname="tip"/>
    <gyro name="tip_gyro" site="tip"/>
  </sensor>
  <keyframe>
    <key qpos="0 0 1 1 0 0 0 0.3" qvel="0.5 -0.2 3 0.8 -1.2 2.0 1.5"/>
  </keyframe>
</mujoco>
