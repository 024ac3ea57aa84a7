# TIAGo (PAL Robotics): differential-drive base (PMB-2), torso lift, 7-DOF arm, no hand.
# URDF from the example-robot-data wheel on PyPI (tiago_description, licence CC-BY-NC-ND 3.0:
# used as installed, not copied into this repository). Keys: msg_docs/robots.md.
name: tiago
urdf: package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf
end_effector_link: arm_tool_link          # the contract's end-effector for TIAGo
# wheel radius (0.0985 m, the wheel links' collision cylinders) and half-track (0.2022 m, the
# wheel joints' origins) are read from the URDF
wheels: {right: wheel_right_joint, left: wheel_left_joint}
# the joints the planner moves, after the wheels: the torso lift and the four joints that place
# the wrist. The task is the tool point's position (m = 3); the wrist (arm_5..7) moves it by a few
# centimetres only, has the smallest efforts (3 and 6.6 N m) and is held (held_joints). With the
# wrist planned, its directions were governed by the posture term alone, and in a hand-written
# scene it ran to its limits within a second once the control limits bound (measured state 5 cm
# off the plan); the head stays at 0.
joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint]
held_joints: {arm_5_joint: -1.57, arm_6_joint: 1.0, arm_7_joint: 0.0}
# J^R of (11): base_x, base_y, base_theta and these three. Of the triples, this one has the
# largest smallest |det| of the position-Jacobian block over 300 random arm postures (6e-4;
# torso + shoulder yaw + shoulder pitch move the tool point along independent directions).
task_joints: [torso_lift_joint, arm_1_joint, arm_2_joint]
gravity_m_s2: 9.81
# control limits: the URDF's efforts (wheels 6 N m, torso 2000 N, arm 39/39/17.86/17.86 N m)
# home: a "ready" posture, torso half up and the arm stretched forward (arm_1 = 1.57 turns it to
# the front), the posture term's nominal: starting there the transversality error E^T(0) is
# only the manipulability's gradient. From PAL's tucked home (0.2, -1.34, -0.2, 1.94), 1.4 rad
# from this nominal, the first seconds swung the arm through its range (arm_1 to its limit
# within 4 s) and the run failed.
home: {torso_lift_joint: 0.15, arm_1_joint: 1.57, arm_2_joint: 0.0, arm_3_joint: 0.0, arm_4_joint: 1.0}
# Posture term of (10): weight/2 (s - nominal)^2 about the home posture. The manipulability sqrt(det(J J^T)) depends neither
# on the torso height nor on arm_1 (a turn of the whole arm about a vertical axis): without this
# term the index has no strict minimum and [E^I_q; A] of (26) is singular at the goal. Measured
# reasons for the weights: torso 1.0 per m^2 (with 0.01 the torso took the height and overran its
# 0.35 m limit by 0.15 m); 0.1 per rad^2 for the arm (with 0.01, the paper robot's arm-yaw
# weight, about PAL's tucked home, a goal 1 m high ended with the tool point above the axle,
# where the platform can circle the goal with the arm fixed: the robot kept driving round it).
posture:
  torso_lift_joint: {weight: 1.0, nominal: 0.15}
  arm_1_joint: {weight: 0.1, nominal: 1.57}
  arm_2_joint: {weight: 0.1, nominal: 0.0}
  arm_3_joint: {weight: 0.1, nominal: 0.0}
  arm_4_joint: {weight: 0.1, nominal: 1.0}
# Joint limits: the index's penalty (weight 5, margin 0.1) once more with this weight (105 in
# all): with 5 alone the manipulability pulled arm_2 0.033 rad past its limit.
joint_limit_penalty: {weight: 100.0, margin: 0.1}
# Collision spheres fitted to the URDF collision geometry (meshes included) by
# python -m mobmanip_planner.description.spheres config/robots/tiago.yaml (see msg_docs/robots.md):
# centres in the link frames, radii in m; the points of (20) are the centres.
collision:
  spheres:
  - link: base_link
    center: [-0.125, -0.1249, -0.0048]
    radius: 0.1896
  - link: base_link
    center: [-0.125, -0.1249, 0.1327]
    radius: 0.1896
  - link: base_link
    center: [-0.125, 0.1249, -0.0048]
    radius: 0.1896
  - link: base_link
    center: [-0.125, 0.1249, 0.1327]
    radius: 0.1896
  - link: base_link
    center: [0.125, -0.1249, -0.0048]
    radius: 0.1896
  - link: base_link
    center: [0.125, -0.1249, 0.1327]
    radius: 0.1896
  - link: base_link
    center: [0.125, 0.1249, -0.0048]
    radius: 0.1896
  - link: base_link
    center: [0.125, 0.1249, 0.1327]
    radius: 0.1896
  - link: base_antenna_left_link
    center: [0.0, 0.0, 0.085]
    radius: 0.0292
  - link: base_antenna_left_link
    center: [0.0, 0.0, 0.1417]
    radius: 0.0292
  - link: base_antenna_right_link
    center: [0.0, 0.0, 0.085]
    radius: 0.0292
  - link: base_antenna_right_link
    center: [0.0, 0.0, 0.1417]
    radius: 0.0292
  - link: torso_fixed_link
    center: [-0.084, -0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [-0.084, 0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.08, -0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.08, 0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.162, -0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.162, 0.0, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.162, 0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.244, -0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.244, 0.0, 0.05]
    radius: 0.0769
  - link: torso_fixed_link
    center: [0.244, 0.0833, 0.05]
    radius: 0.0769
  - link: torso_fixed_column_link
    center: [0.0, 0.0, 0.0917]
    radius: 0.1867
  - link: torso_fixed_column_link
    center: [0.0, 0.0, 0.275]
    radius: 0.1867
  - link: torso_fixed_column_link
    center: [0.0, 0.0, 0.4583]
    radius: 0.1867
  - link: torso_lift_link
    center: [-0.0622, -0.0834, -0.3502]
    radius: 0.1753
  - link: torso_lift_link
    center: [-0.0622, -0.0834, -0.1167]
    radius: 0.1753
  - link: torso_lift_link
    center: [-0.0622, 0.0839, -0.3502]
    radius: 0.1753
  - link: torso_lift_link
    center: [-0.0622, 0.0839, -0.1167]
    radius: 0.1753
  - link: torso_lift_link
    center: [0.139, -0.0834, -0.3502]
    radius: 0.1753
  - link: torso_lift_link
    center: [0.139, -0.0834, -0.1167]
    radius: 0.1753
  - link: torso_lift_link
    center: [0.139, 0.0839, -0.3502]
    radius: 0.1753
  - link: torso_lift_link
    center: [0.139, 0.0839, -0.1167]
    radius: 0.1753
  - link: arm_1_link
    center: [0.0054, -0.0168, -0.0224]
    radius: 0.09
  - link: arm_1_link
    center: [0.0054, 0.0527, -0.0224]
    radius: 0.09
  - link: arm_1_link
    center: [0.1192, -0.0168, -0.0224]
    radius: 0.09
  - link: arm_1_link
    center: [0.1192, 0.0527, -0.0224]
    radius: 0.09
  - link: arm_2_link
    center: [-0.0186, -0.0001, -0.0244]
    radius: 0.0673
  - link: arm_2_link
    center: [-0.0186, -0.0001, 0.0294]
    radius: 0.0673
  - link: arm_2_link
    center: [0.0481, -0.0001, -0.0244]
    radius: 0.0673
  - link: arm_2_link
    center: [0.0481, -0.0001, 0.0294]
    radius: 0.0673
  - link: arm_3_link
    center: [-0.0418, 0.0044, -0.2268]
    radius: 0.0778
  - link: arm_3_link
    center: [-0.0418, 0.0044, -0.1325]
    radius: 0.0778
  - link: arm_3_link
    center: [-0.0418, 0.0044, -0.0382]
    radius: 0.0778
  - link: arm_3_link
    center: [0.0184, 0.0044, -0.2268]
    radius: 0.0778
  - link: arm_3_link
    center: [0.0184, 0.0044, -0.1325]
    radius: 0.0778
  - link: arm_3_link
    center: [0.0184, 0.0044, -0.0382]
    radius: 0.0778
  - link: arm_4_link
    center: [-0.1509, -0.0211, 0.0228]
    radius: 0.0741
  - link: arm_4_link
    center: [-0.1509, 0.0394, 0.0228]
    radius: 0.0741
  - link: arm_4_link
    center: [-0.0698, -0.0211, 0.0228]
    radius: 0.0741
  - link: arm_4_link
    center: [-0.0698, 0.0394, 0.0228]
    radius: 0.0741
  - link: arm_4_link
    center: [0.0114, -0.0211, 0.0228]
    radius: 0.0741
  - link: arm_4_link
    center: [0.0114, 0.0394, 0.0228]
    radius: 0.0741
  - link: arm_5_link
    center: [-0.0008, -0.0331, 0.0545]
    radius: 0.0786
  - link: arm_5_link
    center: [-0.0008, -0.0331, 0.1445]
    radius: 0.0786
  - link: arm_5_link
    center: [-0.0008, 0.033, 0.0545]
    radius: 0.0786
  - link: arm_5_link
    center: [-0.0008, 0.033, 0.1445]
    radius: 0.0786
  - link: arm_6_link
    center: [-0.0194, -0.0208, 0.0]
    radius: 0.0378
  - link: arm_6_link
    center: [-0.0194, 0.0208, 0.0]
    radius: 0.0378
  - link: arm_6_link
    center: [0.0251, -0.0208, 0.0]
    radius: 0.0378
  - link: arm_6_link
    center: [0.0251, 0.0208, 0.0]
    radius: 0.0378
  - link: wrist_ft_link
    center: [0.0, 0.0, 0.0]
    radius: 0.0328
  - link: wrist_ft_tool_link
    center: [0.0, 0.0, 0.0]
    radius: 0.0357
  
