<!-- Rigid XY-table of the adaptive-control report (seed 002), in joint space: the belt-wheel
     angles phi1 (x axis) and phi3 (y axis), each a rotor carrying the reflected inertia of its
     axis and Coulomb friction:
       a1 phi1'' + a3 sign(phi1') = T1,   a2 phi3'' + a4 sign(phi3') = T3,
     a1 = J1 + (m1 + m2 + me + my) rx^2, a2 = J3 + me ry^2 (rx = ry = 0.01 m).
     True a = [3.7e-3, 3.88e-4, 0.447, 0.154] as the report states them (its data give
     a1 = 3.74e-3; the report's simulations use 3.7e-3, so does this file).
     Friction is MuJoCo's frictionloss, a dry-friction constraint (stick-slip, not a smoothed
     sign), made stiff (solimpfriction 0.9999): while sliding it gives the Coulomb torque to
     1e-6; held below breakaway (0.9 a3) a wheel creeps 1e-5 to 4e-5 rad/s.
     End effector: x = rx phi1, y = ry phi3. -->
<mujoco model="xy_table">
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
    <!-- the table's workspace (end effector x, y in [0, 1] m), its belt wheels coaxial at the
         origin corner as the joint-space model has them -->
    <geom name="table" class="visual" type="box" pos="0.5 0.5 -0.03" size="0.56 0.56 0.01" rgba="0.75 0.78 0.8 1"/>
    <geom name="x_rail" class="visual" type="box" pos="0.5 -0.08 -0.01" size="0.56 0.015 0.01" rgba="0.4 0.4 0.45 1"/>
    <geom name="y_rail" class="visual" type="box" pos="-0.08 0.5 -0.01" size="0.015 0.56 0.01" rgba="0.4 0.4 0.45 1"/>
    <!-- one frame body: Pinocchio's MJCF reader builds a single kinematic tree -->
    <body name="frame">
      <body name="x_wheel">
        <joint name="phi1" type="hinge" axis="0 0 1" frictionloss="0.447"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="3.7e-3 3.7e-3 3.7e-3"/>
        <geom name="x_wheel" class="visual" type="cylinder" pos="0 0 0.0" size="0.06 0.008" rgba="0.95 0.55 0.1 1"/>
        <geom name="x_wheel_mark" class="visual" type="box" pos="0.03 0 0.009" size="0.03 0.005 0.002" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="y_wheel">
        <joint name="phi3" type="hinge" axis="0 0 1" frictionloss="0.154"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="3.88e-4 3.88e-4 3.88e-4"/>
        <geom name="y_wheel" class="visual" type="cylinder" pos="0 0 0.03" size="0.04 0.008" rgba="0.2 0.5 0.9 1"/>
        <geom name="y_wheel_mark" class="visual" type="box" pos="0.02 0 0.039" size="0.02 0.005 0.002" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="phi1" joint="phi1"/>
    <motor name="phi3" joint="phi3"/>
  </actuator>
</mujoco>
