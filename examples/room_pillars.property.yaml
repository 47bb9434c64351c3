# What `diffeocert certify --property examples/room_pillars.property.yaml --model M` proves for
# the room with pillars: X' inside the room, c = g(training goal), and the gates a CI job enforces.
# With models/room-sphere-world.safetensors the disks come from the model's metadata
# ("sphere_world": each pillar and the table map into a disk of their own, X' = g^{-1}(Z));
# with models/room-single-ball.safetensors, X' = g^{-1}(B(c, r)) as for the corridor.
name: room-pillars-safety
description: A 16 m x 16 m room (world metres) with a square pillar, a round pillar and a table; goal (0, 6)
safe_set: room_pillars.geojson     # relative to this file
normalization:                     # x_model = scale * x_world + offset: the room's box [-8, 8]^2 -> [0, 1]^2
  scale: 0.0625
  offset: 0.5
center_point: [0, 6]               # world point whose image is the ball's centre: the training goal
radius: max                        # or a number (z-space)
lambda: 1.0                        # planner rate for the velocity / stability statements
units: m
goals:                             # extra goals for the report's trajectories (behind the table, beside the pillars)
  - [0, -6]
  - [-6, 2]
  - [6, 2]
gates:
  min_coverage: 0.9                # area(X') / area(X_safe), proved (single-ball model: 0.9523 by train's report)
