<!-- A small humanoid-like model written for rotframes' tests (not Gymnasium's): a free torso,
     two legs of hip, knee and ankle hinges, two arms, motors on every hinge, joint damping,
     a floor to fall onto, and an IMU on the torso.  Euler at 0.003 s like Gymnasium's humanoid. -->
<mujoco model="biped">
  <option timestep="0.003" gravity="0 0 -9.81"/>
  <default>
    <joint armature="0.02" damping="1" limited="true"/>
    <geom condim="3" friction="1 0.1 0.1" density="1000"/>
    <motor ctrlrange="-1 1" ctrllimited="true" gear="20"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1"/>
    <body name="torso" pos="0 0 1.0">
      <freejoint name="root"/>
      <geom name="chest" type="capsule" fromto="0 -0.07 0 0 0.07 0" size="0.07"/>
      <geom name="belly" type="capsule" fromto="0 -0.06 -0.25 0 0.06 -0.25" size="0.06"/>
      <site name="imu" pos="0.02 0.01 -0.1" quat="0.9238795 0 0.3826834 0"/>
      <body name="thigh_r" pos="0 -0.1 -0.35">
        <joint name="hip_r" type="hinge" axis="0 1 0" range="-90 30"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.05"/>
        <body name="shin_r" pos="0 0 -0.35">
          <joint name="knee_r" type="hinge" axis="0 1 0" range="-5 150"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04"/>
          <body name="foot_r" pos="0 0 -0.35">
            <joint name="ankle_r" type="hinge" axis="0 1 0" range="-45 45"/>
            <geom type="box" pos="0.05 0 0" size="0.09 0.04 0.02"/>
            <site name="toe_r" pos="0.13 0 -0.02"/>
          </body>
        </body>
      </body>
      <body name="thigh_l" pos="0 0.1 -0.35">
        <joint name="hip_l" type="hinge" axis="0 1 0" range="-90 30"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.05"/>
        <body name="shin_l" pos="0 0 -0.35">
          <joint name="knee_l" type="hinge" axis="0 1 0" range="-5 150"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04"/>
        </body>
      </body>
      <body name="arm_r" pos="0 -0.17 0">
        <joint name="shoulder_r" type="hinge" axis="0 1 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.25" size="0.03"/>
      </body>
      <body name="arm_l" pos="0 0.17 0">
        <joint name="shoulder_l" type="hinge" axis="1 0 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.25" size="0.03"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="hip_r"/><motor joint="knee_r"/><motor joint="ankle_r"/>
    <motor joint="hip_l"/><motor joint="knee_l"/>
    <motor joint="shoulder_r"/><motor joint="shoulder_l"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="acc" site="imu"/>
    <velocimeter name="vel" site="imu"/>
    <framelinvel name="toe_v" objtype="site" objname="toe_r"/>
    <framelinacc name="toe_a" objtype="site" objname="toe_r"/>
    <framequat name="torso_q" objtype="xbody" objname="torso"/>
    <framepos name="torso_p" objtype="xbody" objname="torso"/>
  </sensor>
</mujoco>
