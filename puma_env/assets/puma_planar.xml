<!--
  PUMA 560 in its planar 3-joint mode (planar q1, q2, q3 = PUMA joints 2, 3, 5), torque controlled.

  Frames: the arm moves in the world x-z plane; world x is the task frame's x (forward), world z
  its y (up). Every hinge turns about world +y, so a positive angle turns a link clockwise as drawn
  with x right and z up. At q = 0 the upper arm points along +x and forearm and tool point up:
  the tool tip ("tip" site) is at (L1, L2 + L3) = (0.4115, 0.5931).

  Numbers, from the simulator's puma560.prm (see puma_env/provenance.py for the lumping, which a
  test recomputes against this file):
    upper arm   = PUMA link 2             17.40 kg, com 0.068 m from the shoulder
    forearm     = PUMA links 3 + 4        6.86 kg, com 0.177677 m from the elbow
    wrist+tool  = PUMA links 5 + 6 + gripper   0.63 kg, com 0.039492 m from the wrist centre
  Joint armature = reflected motor inertia (4.710, 0.830, 0.179 kg m^2); damping = viscous friction
  (10, 5, 0.5 Nm s/rad); frictionloss = dynamic Coulomb friction (2.5, 1.2, 0.1 Nm).
  Torque limits (seed Table 1, PUMA joints 2, 3, 5): 156.4, 89.4, 20.1 Nm.
  Joint ranges are this project's choice (the PUMA's sign convention per joint is unknown): they hold
  every trajectory of the lab (B1, B2c, C1, C4) with at least 0.3 rad of margin; q3 keeps PUMA joint
  5's symmetric range.
  The "payload" body is a point mass at the tool tip, 0 kg unless load_model(payload=...) sets it.
  No geom collides (contype = conaffinity = 0): the plant has no contacts.
-->
<mujoco model="puma560_planar">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="implicitfast"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.92 0.94 0.97" rgb2="0.75 0.8 0.87"
             width="64" height="64"/>
    <material name="link" rgba="0.75 0.55 0.25 1"/>
    <material name="joint" rgba="0.25 0.25 0.3 1"/>
    <material name="tool" rgba="0.35 0.5 0.75 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
    <joint type="hinge" axis="0 1 0" limited="true"/>
    <motor ctrllimited="true"/>
  </default>

  <worldbody>
    <camera name="side" pos="0.45 -1.9 0.3" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <geom name="pedestal" type="box" pos="0 0.08 -0.45" size="0.08 0.05 0.42" material="joint"/>
    <geom name="backdrop" type="plane" pos="0.45 0.25 0.2" zaxis="0 -1 0" size="1.4 1.0 0.01"
          rgba="0.96 0.96 0.96 1"/>

    <body name="upper_arm" pos="0 0 0">
      <joint name="q1" range="-2.1 2.1" armature="4.71" damping="10" frictionloss="2.5"/>
      <inertial pos="0.068 0 0" mass="17.4" diaginertia="0.13 0.539 0.524"/>
      <geom name="shoulder" type="cylinder" fromto="0 -0.06 0 0 0.06 0" size="0.055" material="joint"/>
      <geom name="upper_arm" type="capsule" fromto="0 0 0 0.4115 0 0" size="0.04" material="link"/>

      <body name="forearm" pos="0.4115 0 0">
        <joint name="q2" range="-1.4 2.4" armature="0.83" damping="5" frictionloss="1.2"/>
        <inertial pos="0 0 0.177677" mass="6.86" diaginertia="0.254561 0.274561 0.02"/>
        <geom name="elbow" type="cylinder" fromto="0 -0.05 0 0 0.05 0" size="0.045" material="joint"/>
        <geom name="forearm" type="capsule" fromto="0 0 0 0 0 0.4331" size="0.032" material="link"/>

        <body name="wrist" pos="0 0 0.4331">
          <joint name="q3" range="-1.7453 1.7453" armature="0.179" damping="0.5" frictionloss="0.1"/>
          <inertial pos="0 0 0.039492" mass="0.63" diaginertia="0.01198 0.01208 0.02034"/>
          <geom name="wrist" type="cylinder" fromto="0 -0.04 0 0 0.04 0" size="0.03" material="joint"/>
          <geom name="tool" type="capsule" fromto="0 0 0 0 0 0.16" size="0.015" material="tool"/>
          <site name="tip" pos="0 0 0.16" size="0.012" rgba="0.9 0.1 0.1 1"/>
          <body name="payload" pos="0 0 0.16">
            <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
          </body>
        </body>
      </body>
    </body>

    <body name="target" mocap="true" pos="0.8 0 0.35">
      <geom name="target" type="sphere" size="0.014" rgba="0.1 0.7 0.2 0.8"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="tau1" joint="q1" ctrlrange="-156.4 156.4"/>
    <motor name="tau2" joint="q2" ctrlrange="-89.4 89.4"/>
    <motor name="tau3" joint="q3" ctrlrange="-20.1 20.1"/>
  </actuator>
</mujoco>
