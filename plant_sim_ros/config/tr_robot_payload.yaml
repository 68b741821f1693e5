# TR-robot whose payload mass varies as m2(t) = 2 + sin(0.5 t) kg (report); the simulated mass
# is set each control period and no dm/dt term is added (see plant.py).
plant:
  ros__parameters:
    model: tr_robot
    control_period: 0.001
    physics_dt: 0.001
    initial_position: [-0.34951905283832895, 0.5235987755982988]
    mass_schedule_body: payload
    mass_schedule: [2.0, 1.0, 0.5]
