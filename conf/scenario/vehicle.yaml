# A three-lane motorway (the paper's motivation: lane decisions of an automated vehicle). The ego
# car, a kinematic bicycle at 25 m/s in the right lane, wants to keep its speed and the right
# lane. Slower cars drive ahead at constant speed, as moving safety ellipses: A in the right lane
# 30 m ahead at 18 m/s, B in the middle lane 75 m ahead at 10 m/s. Overtaking A through the
# middle lane is the cheap choice while only A is in view (B is beyond a 2 s horizon), but the
# ego catches up with B before it has passed A: a horizon that sees B in time goes left, or
# brakes behind A. Lanes 3.5 m wide (centres 1.75, 5.25, 8.75 m); the ego's centre stays 0.9 m
# inside the road edges. SI units, angles in rad.
name: vehicle
plant_model: detailed
x0: [0.0, 1.75, 0.0, 25.0]        # p_x, p_y, heading, speed
x_ref: [0.0, 1.75, 0.0, 25.0]     # right lane at 25 m/s (p_x is not weighted)
goal: [1, 3]                      # reached: in the right lane at the desired speed
reach_tol: 0.5
lanes: [1.75, 5.25, 8.75]
models:
  detailed:
    _target_: mgmpc.KinematicBicycle
    wheelbase: 2.7
    integrator: rk4
    state_names: [p_x, p_y, psi, v]
    input_names: [a, delta]
    position: [0, 1]
    state_lower: [-.inf, 0.9, -0.25, 0.0]
    state_upper: [.inf, 9.6, 0.25, 33.0]
    input_lower: [-6.0, -0.05]    # braking 6 m/s^2; steering 0.05 rad (12 m/s^2 at 25 m/s)
    input_upper: [2.5, 0.05]
    Q: [0.0, 0.2, 1.0, 1.0]
    R: [0.1, 50.0]
    # X_CI: heading along the road. Steering straight and braking (KinematicBicycle.ci_input)
    # keeps psi = 0 and the lateral position, and never catches up with a car ahead that keeps
    # its speed: the set is control invariant for the cars ahead (not for one already overtaken).
    ci_lower: [-.inf, 0.9, 0.0, 0.0]
    ci_upper: [.inf, 9.6, 0.0, 33.0]
  coarse:                         # a point mass moving with its velocity input
    _target_: mgmpc.SingleIntegrator
    state_names: [p_x, p_y]
    input_names: [v_x, v_y]
    position: [0, 1]
    state_lower: [-.inf, 0.9]
    state_upper: [.inf, 9.6]
    input_lower: [0.0, -3.0]
    input_upper: [33.0, 3.0]
    Q: [0.0, 0.2]
    R: [1.0, 1.0]                 # on (v_x - 25, v_y): the projected reference
    # Z_CI: on the road; standing still (v = 0) keeps it, and P maps X_CI into it
    ci_lower: [-.inf, 0.9]
    ci_upper: [.inf, 9.6]
    ci_input_zero: false
projections:
  - source: detailed              # z = (p_x, p_y), v = speed (cos psi, sin psi)
    target: coarse
    _target_: mgmpc.VehicleToPoint
obstacles:                        # safety ellipses: a car's length/width plus the ego's, + margin
  - {name: A, a: 5.5, b: 2.1, x: 30.0, y: 1.75, vx: 18.0}
  - {name: B, a: 5.5, b: 2.1, x: 75.0, y: 5.25, vx: 10.0}
side_obstacle: 0
