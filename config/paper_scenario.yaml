# The scene of Pajak & Pajak (2016), Sec. 4 (Fig. 1). World frame, metres.
description: "Pajak & Pajak 2016, Sec. 4: reach P_f = (3.5, 2.0, 1.0) among four cylinders and two spheres"
start_q: [0.0, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.5, 0.3]   # q0 of the paper
goal: [3.5, 2.0, 1.0]                                              # P_f of the paper
# The paper gives the cylinders' centre points with z = 0 and a height of 0.2 ("only the
# platform can collide with them"): they stand on the floor, so the volume centre is z = 0.1.
obstacles:
  - {type: cylinder, center: [0.7, 0.4, 0.1], radius: 0.25, height: 0.2}
  - {type: cylinder, center: [1.0, 1.65, 0.1], radius: 0.25, height: 0.2}
  - {type: cylinder, center: [2.25, 1.0, 0.1], radius: 0.25, height: 0.2}
  - {type: cylinder, center: [2.1, 1.95, 0.1], radius: 0.25, height: 0.2}
  - {type: sphere, center: [0.5, 1.3, 0.7], radius: 0.25}
  - {type: sphere, center: [2.7, 1.9, 0.8], radius: 0.25}
safety_zone: 0.5     # paper: radius of each safety zone, from the obstacle's axis/centre
delta: 0.005         # paper: obstacle enlargement for the discretised robot
cases:
  # Sec. 4, simulation 1: gains that violate the control limits (Fig. 4)
  sim1: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: false, disturbance: false}
  # simulation 2: the constant gains of Sec. 3.3 for THIS model's inertias. The paper's procedure
  # (core/gain_search.py: largest_constant_scale) gives the time scale c = 0.469 of the sim-1 gains
  # (lambda_v = c 3.6, lambda_l = c^2 3.0) on the obstacle-free task; rounded down to c = 0.45.
  # (The paper's own robot gave c = 0.61: 2.2 and 1.1.)
  sim2: {lambda_v: 1.62, lambda_l: 0.6075, lambda_ll: 1.0, control_limits: true, disturbance: false}
  # simulation 3: simulation 2 with friction, the time-varying disturbance and measurement noise
  sim3: {lambda_v: 1.62, lambda_l: 0.6075, lambda_ll: 1.0, control_limits: true, disturbance: true, noise: true}
  # Fig. 3b: obstacles ignored
  sim1_no_avoidance: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: false,
                      collision_avoidance: false, global_layer: false}
  # Galicki's controller (32) with the paper's coefficients
  galicki: {controller: galicki, sigma: 0.23, mu: 10.0, alpha: 1.0, control_limits: false}
  # beyond the paper: gains chosen from (31) at every control step, sim 1 gains as the ceiling
  online_scaling: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: true, online_scaling: true}
