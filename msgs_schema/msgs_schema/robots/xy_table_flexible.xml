<!-- Flexible XY-table (seed 002): the two x belt wheels phi1 (driven) and phi2 (driven through
     the shaft) joined by a torsion spring of stiffness k instead of a rigid bar; phi3 is the y
     axis. Each x wheel carries half of the rigid table's a1 and of its friction a3, so that
     k -> infinity gives back xy_table.xml. The spring is a fixed tendon L = phi1 - phi2 of rest
     length 0 storing (1/2) k (phi1 - phi2)^2; the plant's `spring_stiffness` parameter sets k.
     The y slideway is then skewed by the angle rx (phi1 - phi2) / b (b = 1 m), which moves the
     end effector: x = rx (phi1 + phi2) / 2 - y sin(theta), y = ry phi3 cos(theta).
     Only phi1 and phi3 are actuated. -->
<mujoco model="xy_table_flexible">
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
      <body name="x_wheel_driven">
        <joint name="phi1" type="hinge" axis="0 0 1" frictionloss="0.2235"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1.85e-3 1.85e-3 1.85e-3"/>
        <geom name="x_wheel_driven" class="visual" type="cylinder" pos="0 0 0.0" size="0.06 0.008" rgba="0.95 0.55 0.1 1"/>
        <geom name="x_wheel_driven_mark" class="visual" type="box" pos="0.03 0 0.009" size="0.03 0.005 0.002" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="x_wheel_far">
        <joint name="phi2" type="hinge" axis="0 0 1" frictionloss="0.2235"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1.85e-3 1.85e-3 1.85e-3"/>
        <geom name="x_wheel_far" class="visual" type="cylinder" pos="0 0 -0.025" size="0.05 0.008" rgba="0.6 0.35 0.1 1"/>
        <geom name="x_wheel_far_mark" class="visual" type="box" pos="0.025 0 -0.016" size="0.025 0.005 0.002" rgba="0.1 0.1 0.1 1"/>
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
  <tendon>
    <fixed name="x_shaft" stiffness="10" springlength="0">
      <joint joint="phi1" coef="1"/>
      <joint joint="phi2" coef="-1"/>
    </fixed>
  </tendon>
  <actuator>
    <motor name="phi1" joint="phi1"/>
    <motor name="phi3" joint="phi3"/>
  </actuator>
</mujoco>
