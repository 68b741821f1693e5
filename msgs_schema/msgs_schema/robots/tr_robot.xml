<!-- TR-robot of the adaptive-control report (seed 002): a carriage on a prismatic joint x and a
     pendulum rod on a revolute joint phi carrying a payload at its tip, in a horizontal plane.
     Data: carriage m1 = 2 kg, rod m3 = 1 kg uniform of length l = 0.75 m, payload m2 = 2 kg.
     Payload position: (x + l cos phi, l sin phi). Joint axes: x along +x, phi about +z, so
       M(q) = [[a1, -a2 l sin phi], [-a2 l sin phi, a3 l^2]], Coriolis on x: -a2 l cos(phi) phi'^2,
     with a1 = m1 + m2 + m3 = 5, a2 = m2 + m3/2 = 2.5, a3 = m2 + m3/3 = 2.333 (report eq. 3.1-3.4).
     Gravity acts along -z, normal to the plane of motion, so it does no work. -->
<mujoco model="tr_robot">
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
    <light name="side" directional="true" pos="1 -2 2" dir="-0.5 1 -1" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" class="visual" type="plane" pos="0 0 -0.06" size="1.2 0.9 0.01" rgba="0.75 0.78 0.8 1"/>
    <geom name="rail" class="visual" type="box" pos="0 0 -0.04" size="1.4 0.02 0.015" rgba="0.4 0.4 0.45 1"/>
    <body name="carriage">
      <joint name="x" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
      <geom name="carriage" class="visual" type="box" size="0.1 0.07 0.025" rgba="0.3 0.3 0.35 1"/>
      <body name="rod">
        <joint name="phi" type="hinge" axis="0 0 1"/>
        <!-- uniform rod: I_zz about its centre m3 l^2 / 12 = 0.046875 -->
        <inertial pos="0.375 0 0" mass="1" diaginertia="0.0001 0.046875 0.046875"/>
        <geom name="pivot" class="visual" type="cylinder" fromto="0 0 0.02 0 0 0.05" size="0.03" rgba="0.2 0.2 0.25 1"/>
        <geom name="rod" class="visual" type="capsule" fromto="0 0 0.04 0.75 0 0.04" size="0.015" rgba="0.95 0.55 0.1 1"/>
        <body name="payload" pos="0.75 0 0">
          <inertial pos="0 0 0" mass="2" diaginertia="0 0 0"/>
          <geom name="payload" class="visual" type="sphere" pos="0 0 0.04" size="0.06" rgba="0.85 0.1 0.1 1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="x" joint="x"/>
    <motor name="phi" joint="phi"/>
  </actuator>
</mujoco>
