# Section V of the paper, SI units. The paper lists F_x twice; the second bound (0.5) is F_y.
name: paper
plant_model: detailed
x0: [0.0, 0.0, 0.0, 0.0]
x_ref: [20.0, 0.0, 0.0, 0.0]   # the coarse reference z_ref follows through the projection
models:
  detailed:                     # eq. sim_model_det, constraints eq. constraints_det
    _target_: mgmpc.DoubleIntegrator
    mass: 0.5
    state_names: [p_x, v_x, p_y, v_y]
    input_names: [F_x, F_y]
    position: [0, 2]
    state_lower: [-.inf, -3.0, -5.0, -3.0]
    state_upper: [.inf, 3.0, 5.0, 3.0]
    input_lower: [-3.0, -0.5]
    input_upper: [3.0, 0.5]
    Q: [1.0, 0.0, 5.0, 0.0]
    R: [0.1, 0.1]
    ci_lower: [-.inf, 0.0, -5.0, 0.0]   # X_CI: v_x = v_y = 0, |p_y| <= 5 (eq. CIconstraint)
    ci_upper: [.inf, 0.0, 5.0, 0.0]
  coarse:                       # eq. sim_model_cor, constraints eq. constraints_cor
    _target_: mgmpc.SingleIntegrator
    state_names: [p_x, p_y]
    input_names: [v_x, v_y]
    position: [0, 1]
    state_lower: [-.inf, -5.0]
    state_upper: [.inf, 5.0]
    input_lower: [-3.0, -3.0]
    input_upper: [3.0, 3.0]
    Q: [1.0, 5.0]
    R: [0.01, 0.01]
    # Z_CI, "positions only" reading: the projection of X_CI onto z (|p_y| <= 5), the smallest set
    # that Assumption 3 allows; v = 0 keeps it invariant. Set ci_input_zero: true for the
    # "standstill" reading (last coarse input v_{kf-1} = 0).
    ci_lower: [-.inf, -5.0]
    ci_upper: [.inf, 5.0]
    ci_input_zero: false
projections:
  - source: detailed            # eq. sim_projection: z = (p_x, p_y), v = (v_x, v_y)
    target: coarse
    matrix:
      - [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      - [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
      - [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
      - [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
obstacles:
  - {name: circle, a: 1.5, b: 1.5, x: 10.0, y: -0.1}
  - {name: ellipse, a: 5.0, b: 1.4, x: 15.2, y: 1.3}
side_obstacle: 0
reach_tol: 0.5
