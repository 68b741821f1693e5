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
  <worldbody>
    <!-- one frame body: Pinocchio's MJCF reader builds a single kinematic tree -->
    <body name="frame">
      <body name="x_wheel_driven">
        <joint name="phi1" type="hinge" axis="0 0 1" frictionloss="0.2235"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1.85e-3 1.85e-3 1.85e-3"/>
      </body>
      <body name="x_wheel_far">
        <joint name="phi2" type="hinge" axis="0 0 1" frictionloss="0.2235"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1.85e-3 1.85e-3 1.85e-3"/>
      </body>
      <body name="y_wheel">
        <joint name="phi3" type="hinge" axis="0 0 1" frictionloss="0.154"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="3.88e-4 3.88e-4 3.88e-4"/>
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
