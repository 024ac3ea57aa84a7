# The paper's start and goal without obstacles: the end-effector error follows e(0) phi(t) of (14).
description: "obstacle-free variant of the paper's task"
start_q: [0.0, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.5, 0.3]
goal: [3.5, 2.0, 1.0]
obstacles: []
safety_zone: 0.5
cases:
  sim1: {lambda_v: 3.6, lambda_l: 3.0, lambda_ll: 1.0, control_limits: false}
  sim2: {lambda_v: 2.2, lambda_l: 1.1, lambda_ll: 1.0, control_limits: false}
