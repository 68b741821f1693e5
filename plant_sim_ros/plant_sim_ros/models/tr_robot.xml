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
  <worldbody>
    <body name="carriage">
      <joint name="x" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>
      <body name="rod">
        <joint name="phi" type="hinge" axis="0 0 1"/>
        <!-- uniform rod: I_zz about its centre m3 l^2 / 12 = 0.046875 -->
        <inertial pos="0.375 0 0" mass="1" diaginertia="0.0001 0.046875 0.046875"/>
        <body name="payload" pos="0.75 0 0">
          <inertial pos="0 0 0" mass="2" diaginertia="0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="x" joint="x"/>
    <motor name="phi" joint="phi"/>
  </actuator>
</mujoco>
