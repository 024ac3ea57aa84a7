# The paper robot (Pajak & Pajak 2016, Sec. 4) through the URDF path: the URDF is generated from
# config/paper_robot.yaml (python -m mobmanip_planner.description). This file gives the same
# f, A, N, M, F as the hand-written model (test/test_urdf_robot.py). The planner's default
# `robot: paper` uses the hand-written model (core/model/paper_robot.py); this file is for the
# equivalence test and as the smallest example of a robot file (msg_docs/robots.md).
name: paper_urdf
urdf: ../../urdf/paper_robot.urdf        # relative to this file (source tree and share/ alike)
end_effector_link: end_effector
wheels: {right: wheel_right, left: wheel_left}
joints: [arm_joint1, arm_joint2, arm_joint3]
# J^R of (11) = base_x, base_y, base_theta and these (J^F = the wheels), as in the paper
task_joints: [arm_joint1, arm_joint2, arm_joint3]
gravity_m_s2: 9.81
# the paper's limits (7): asymmetric, so they override the URDF's symmetric efforts
control_limits:
  wheel_right: [-25.0, 25.0]
  wheel_left: [-25.0, 25.0]
  arm_joint1: [-30.0, 30.0]
  arm_joint2: [0.0, 450.0]
  arm_joint3: [0.0, 20.0]
# the paper counts the joint-3 torque opposite to the generalised force along q3
actuator_signs: {arm_joint3: -1.0}
posture:
  arm_joint1: {weight: 0.01, nominal: 0.0}
home: {arm_joint1: 0.0, arm_joint2: 0.5, arm_joint3: 0.3}
platform: {footprint_radius_m: 0.4317, top_m: 0.3}
collision:
  # fitted to the URDF's collision geometry by
  # python -m mobmanip_planner.description.spheres config/robots/paper.yaml (msg_docs/robots.md)
  spheres:
  - link: base_link
    center: [-0.0867, -0.1, 0.175]
    radius: 0.1853
  - link: base_link
    center: [-0.0867, 0.1, 0.175]
    radius: 0.1853
  - link: base_link
    center: [0.1, -0.1, 0.175]
    radius: 0.1853
  - link: base_link
    center: [0.1, 0.1, 0.175]
    radius: 0.1853
  - link: base_link
    center: [0.2867, -0.1, 0.175]
    radius: 0.1853
  - link: base_link
    center: [0.2867, 0.1, 0.175]
    radius: 0.1853
  - link: arm_link1
    center: [0.0, 0.0, 0.35]
    radius: 0.0866
  - link: arm_link1
    center: [0.0, 0.0, 0.45]
    radius: 0.0866
  - link: arm_link2
    center: [0.0375, 0.0, 0.0]
    radius: 0.0679
  - link: arm_link2
    center: [0.1125, 0.0, 0.0]
    radius: 0.0679
  - link: arm_link2
    center: [0.1875, 0.0, 0.0]
    radius: 0.0679
  - link: arm_link2
    center: [0.2625, 0.0, 0.0]
    radius: 0.0679
  - link: arm_link3
    center: [0.0333, 0.0, 0.0]
    radius: 0.0657
  - link: arm_link3
    center: [0.1, 0.0, 0.0]
    radius: 0.0657
  - link: arm_link3
    center: [0.1667, 0.0, 0.0]
    radius: 0.0657
