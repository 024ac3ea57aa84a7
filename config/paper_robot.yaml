# The mobile manipulator of Pajak & Pajak (2016), Sec. 4: a (2,0) differential-drive platform
# carrying an RPR arm. Values marked "paper" are published; the others are this package's
# choices (the paper gives no platform dimensions, link shapes or inertias). SI units.
kinematics:
  l2: 0.3            # paper: length of the horizontal arm link (joint 1 axis to joint 3)
  l3: 0.2            # paper: length of the last link (joint 3 to end-effector)
  a: 0.2             # paper: half the distance between the driving wheels
  r: 0.075           # paper: wheel radius
  x_r: 0.2           # paper: arm base in the platform frame
  y_r: 0.0           # paper
limits:
  q_min: [-3.141592653589793, 0.5, -1.5707963267948966]   # paper: (q1, q2, q3) lower limits
  q_max: [3.141592653589793, 2.0, 4.71238898038469]       # paper: upper limits
  u_min: [-25.0, -25.0, -30.0, 0.0, 0.0]                  # paper: wheel_r, wheel_l, joint1, joint2 (N), joint3
  u_max: [25.0, 25.0, 30.0, 450.0, 20.0]                  # paper
masses:
  platform_kg: 94.0       # paper: whole platform, wheels included
  link2_kg: 20.0          # paper
  link3_kg: 20.0          # paper
inertias:
  # Platform yaw inertia about the vertical axis through (x_c, y_c): a 94 kg box of
  # 0.56 m x 0.40 m, m (L^2 + W^2) / 12, rounded up for the wheels' offset.
  platform_yaw_kgm2: 3.8
  # Spin inertia of one driving wheel about its axle: a 2 kg disc of radius r, m r^2 / 2.
  wheel_spin_kgm2: 0.0056
  # The platform's centre of mass lies at (x_c, y_c), the axle midpoint. Links 2 and 3 are
  # uniform slender rods (no inertia about their own axis), both carried by the prismatic joint.
geometry:
  # Platform body: a box in the platform frame (x forward, y left, origin at the axle midpoint).
  body_x_m: [-0.18, 0.38]
  body_y_m: [-0.20, 0.20]
  body_z_m: [0.05, 0.30]
  # Collision points: rings around the body side at these heights and a grid on its top,
  # spacing as in the paper (0.1 m); points along the column and both links, same spacing.
  point_spacing_m: 0.1
  ring_heights_m: [0.05, 0.15, 0.30]
posture:
  # Secondary term of the index (10): weight/2 * q1^2, arm pointing forward.
  # Makes the final configuration a strict minimum (see core/model/index.py).
  arm_yaw_weight: 0.01
