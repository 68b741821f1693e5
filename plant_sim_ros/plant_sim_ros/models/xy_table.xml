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
  <worldbody>
    <!-- one frame body: Pinocchio's MJCF reader builds a single kinematic tree -->
    <body name="frame">
      <body name="x_wheel">
        <joint name="phi1" type="hinge" axis="0 0 1" frictionloss="0.447"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="3.7e-3 3.7e-3 3.7e-3"/>
      </body>
      <body name="y_wheel">
        <joint name="phi3" type="hinge" axis="0 0 1" frictionloss="0.154"
          solreffriction="0.002 1" solimpfriction="0.9999 0.999999 0.001"/>
        <inertial pos="0 0 0" mass="1" diaginertia="3.88e-4 3.88e-4 3.88e-4"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="phi1" joint="phi1"/>
    <motor name="phi3" joint="phi3"/>
  </actuator>
</mujoco>
