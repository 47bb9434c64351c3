# What `diffeocert certify --property examples/corridor.property.yaml --model M` proves:
# g^{-1}(B(c, r)) lies inside the paper's 2D corridor, c = g(training goal), r as large
# as can be proved; and the gates a CI job enforces on top of the proof.
name: corridor-safety
description: The paper's 2D corridor (16 m x 16 m, world metres), goal (0, 6)
safe_set: {scenario: corridor}     # or a path (relative to this file), or {wkt: "POLYGON ((...))"}
normalization:                     # x_model = scale * x_world + offset (the paper's [-8, 8] -> [0, 1])
  scale: 0.0625
  offset: 0.5
center_point: [0, 6]               # world point whose image is the ball's centre: the training goal
radius: max                        # or a number (z-space)
lambda: 1.0                        # planner rate for the velocity / stability statements
units: m
goals:                             # extra goals for the report's trajectories (the paper's unseen goal)
  - [3, -1]
gates:
  min_coverage: 0.94               # area(X') / area(X_safe), proved with the local constants (shipped model: 0.9435)
  # max_velocity: 50               # certified planner speed, m/s at lambda (properties.velocity)
  # max_kappa: 1.0e+4              # certified overshoot constant (properties.stability)
  # min_sigma: 1.0e-3              # certified sigma_min(G) on X' (properties.lipschitz)
