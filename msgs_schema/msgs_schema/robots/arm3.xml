<!-- 3-DOF elbow arm under gravity, like the 3-link robots of the Choi et al. (000) and
     Nicosia-Tomei (001) seeds: joint q1 about the vertical z (base yaw, feels no gravity), the
     shoulder q2 and the elbow q3 about +y, links along +x at q = 0.
     Link data (chosen, realistic for a 1 m reach industrial-type arm):
       base    m = 5 kg,  I_zz = 0.1 kg m^2, shoulder 0.4 m above the base joint
       link 2  m = 12 kg, length 0.5 m, centre of mass 0.25 m, uniform rod
       link 3  m = 6 kg,  length 0.5 m, centre of mass 0.25 m, uniform rod
       motor armature (rotor inertia times gear ratio squared) 0.5, 1.0, 0.5 kg m^2.
     The armature keeps the smallest mass-matrix eigenvalue near 0.5 kg m^2, as on real
     geared arms, which is what lets the seeds' high gains run in a sampled loop. -->
<mujoco model="arm3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <!-- Visual geoms (class "visual"): no contact (contype = conaffinity = 0), group 1, mass-free
       (density 0; every body's explicit <inertial> sets its mass anyway), so the dynamics are
       those of the inertials alone (plant_sim_ros/test/test_visual_geoms.py checks it). -->
  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="0 0 -1" diffuse="0.6 0.6 0.6"/>
    <light name="side" directional="true" pos="2 -2 2" dir="-1 1 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" class="visual" type="plane" size="1.0 1.0 0.01" rgba="0.75 0.78 0.8 1"/>
    <body name="base">
      <joint name="q1" type="hinge" axis="0 0 1" armature="0.5"/>
      <inertial pos="0 0 0.2" mass="5" diaginertia="0.1 0.1 0.1"/>
      <geom name="base" class="visual" type="cylinder" fromto="0 0 0 0 0 0.4" size="0.06" rgba="0.3 0.3 0.35 1"/>
      <body name="upper_arm" pos="0 0 0.4">
        <joint name="q2" type="hinge" axis="0 1 0" armature="1.0"/>
        <inertial pos="0.25 0 0" mass="12" diaginertia="0.01 0.25 0.25"/>
        <geom name="shoulder" class="visual" type="sphere" size="0.07" rgba="0.2 0.2 0.25 1"/>
        <geom name="upper_arm" class="visual" type="capsule" fromto="0 0 0 0.5 0 0" size="0.045" rgba="0.95 0.55 0.1 1"/>
        <body name="forearm" pos="0.5 0 0">
          <joint name="q3" type="hinge" axis="0 1 0" armature="0.5"/>
          <inertial pos="0.25 0 0" mass="6" diaginertia="0.005 0.125 0.125"/>
          <geom name="elbow" class="visual" type="sphere" size="0.055" rgba="0.2 0.2 0.25 1"/>
          <geom name="forearm" class="visual" type="capsule" fromto="0 0 0 0.5 0 0" size="0.035" rgba="0.2 0.5 0.9 1"/>
          <geom name="tool" class="visual" type="sphere" pos="0.5 0 0" size="0.03" rgba="0.85 0.1 0.1 1"/>
          <site name="tool" pos="0.5 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="q1" joint="q1"/>
    <motor name="q2" joint="q2"/>
    <motor name="q3" joint="q3"/>
  </actuator>
</mujoco>
