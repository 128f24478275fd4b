# The paper's obstacles with a unicycle as the detailed model (examples/unicycle/unicycle.py) and
# the point mass as the coarse one, projected by mgmpc.VehicleToPoint.
name: unicycle
plant_model: fine
x0: [0.0, 0.0, 0.0, 0.0]
x_ref: [20.0, 0.0, 0.0, 0.0]
models:
  fine:
    _target_: unicycle.Unicycle
    state_names: [p_x, p_y, theta, v]
    input_names: [a, omega]
    position: [0, 1]
    Q: [1.0, 5.0, 0.0, 0.0]
    R: [0.1, 0.1]
    state_lower: [-.inf, -5.0, -.inf, 0.0]
    state_upper: [.inf, 5.0, .inf, 3.0]
    input_lower: [-2.0, -1.0]
    input_upper: [2.0, 1.0]
    ci_lower: [-.inf, -5.0, -.inf, 0.0]    # X_CI: at rest
    ci_upper: [.inf, 5.0, .inf, 0.0]
  coarse:
    _target_: mgmpc.SingleIntegrator
    state_names: [p_x, p_y]
    input_names: [v_x, v_y]
    position: [0, 1]
    Q: [1.0, 5.0]
    R: [0.01, 0.01]
    input_lower: [-3.0, -3.0]
    input_upper: [3.0, 3.0]
projections:
  - {source: fine, target: coarse, _target_: mgmpc.VehicleToPoint}
obstacles:
  - {name: circle, a: 1.5, b: 1.5, x: 10.0, y: -0.1}
