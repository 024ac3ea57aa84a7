# TIAGo (config/robots/tiago.yaml) through the same law (26): from its home posture at the world
# origin, heading +x, reach a point at table height beyond two low boxes' worth of clutter.
# World frame, metres. Obstacles: the same kinds as the paper's scene (floor cylinders that
# only the platform can meet, spheres at arm height).
description: "TIAGo: reach P_f = (3.0, 1.2, 0.8) among three floor cylinders and a sphere"
robot: tiago
goal: [3.0, 1.2, 0.8]
obstacles:
  - {type: cylinder, center: [1.2, -0.3, 0.1], radius: 0.2, height: 0.2}
  - {type: cylinder, center: [1.5, 1.3, 0.1], radius: 0.2, height: 0.2}
  - {type: cylinder, center: [2.2, 0.4, 0.1], radius: 0.2, height: 0.2}
  - {type: sphere, center: [2.0, 2.0, 0.9], radius: 0.2}
safety_zone: 0.5
delta: 0.005
cases:
  # the paper's simulation-2 gains, control limits on (the URDF's efforts)
  sim2: {lambda_v: 1.62, lambda_l: 0.6075, lambda_ll: 1.0, control_limits: true, time_limit_s: 60.0}
  # obstacles ignored
  no_avoidance: {lambda_v: 1.62, lambda_l: 0.6075, lambda_ll: 1.0, control_limits: true,
                 collision_avoidance: false, global_layer: false, time_limit_s: 60.0}
  # gains chosen from (31) at every step, simulation-1 gains as the ceiling
  online_scaling: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: true, online_scaling: true,
                   time_limit_s: 60.0}
