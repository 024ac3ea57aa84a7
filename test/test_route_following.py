"""Law (26) along routes that turn in place and reverse (issue 16, item 1): the route's
end-effector path (``route_search.end_effector_path``: platform + reach * heading) through
``PathTarget`` with the platform poses and ``LawController.advance(..., platform_target=...)``,
the paper robot in closed loop, kinematic and with the plant (8)."""

import numpy as np
import pytest

from mobmanip_planner.core.assemble import dynamics_of
from mobmanip_planner.core.law.planning_law import Gains
from mobmanip_planner.core.planning.law_controller import LawController
from mobmanip_planner.core.planning.route_search import Disc, Footprint, box_clearance
from mobmanip_planner.core.planning.settings import TrackingGains
from mobmanip_planner.core.planning.target_path import PathTarget
from mobmanip_planner.core.sim.plant import Plant

#: the arm at the index's optimum, the platform at the origin facing +x
Q_START = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.022, 1.131])
H = 0.01


@pytest.fixture(scope="module")
def controller_law(law):
    return LawController(law, clip_controls=False).platform_task


def turn_then_away():
    """Turn in place by 180 deg, then drive 1 m away (forward, in the new heading)."""
    turn = [(0.0, 0.0, t) for t in np.linspace(0.0, np.pi, 37)]
    away = [(-s, 0.0, np.pi) for s in np.linspace(0.05, 1.0, 20)]
    return np.array(turn + away)


def straight_back(distance_m=1.0):
    return np.array([(-s, 0.0, 0.0) for s in np.linspace(0.0, distance_m, 21)])


def end_effector_path(law, q, poses):
    """As ``route_search.end_effector_path`` in free space: reach ahead of each pose, at the
    end-effector's height, from where the end-effector is."""
    reach, point = Footprint.of(law.model).reach_m, law.kinematics(q)[0]
    path = np.array([[x + reach * np.cos(t), y + reach * np.sin(t), point[2]] for x, y, t in poses])
    path[0] = point
    return path


def follow(law, controller, q0, poses, with_platform=True, plant=None, steps=4000):
    """Closed loop: the target moves at 0.5 m/s at most; kinematic (the plan is the state) or
    the plant with the PD feedback of the planner (``Planner._controls``)."""
    model = law.model
    gains = Gains.uniform(model, 1.62, 0.6075, 1.0)
    path = PathTarget(end_effector_path(law, q0, poses), 0.5, 0.4, platform_poses=poses)
    q, q_dot = q0.copy(), np.zeros(model.n)
    if plant is not None:
        dynamics, tracking = dynamics_of(law), TrackingGains()
        rows = np.flatnonzero(np.any(model.input_matrix() != 0, axis=1))
        plant.reset(q0)
    log = []
    for _ in range(steps):
        target = path.advance(H, 0.5)
        platform = path.platform_target() if with_platform else None
        motion = controller.advance(q, q_dot, target, gains, np.zeros(8), 0.0, None, model, H, None, platform)
        if plant is not None:
            q_meas, q_dot_meas = plant.measure()
            NM, NF = dynamics.control_map(q, q_dot)
            feedback = law.actuated_lift(q)[0] @ (
                tracking.kp * (q[rows] - q_meas[rows]) + tracking.kd * (q_dot[rows] - q_dot_meas[rows])
            )
            plant.step(NM @ (motion.q_ddot + feedback) + NF, H)
        q, q_dot = motion.q_next, motion.q_dot_next
        true_q, true_q_dot = (plant.state.q, plant.state.q_dot) if plant is not None else (q, q_dot)
        X = path.route_pose()[0]
        log.append(
            (
                np.linalg.norm(law.monitor(true_q, true_q_dot)[1]),
                np.hypot(*(true_q[:2] - X[:2])),
                abs(true_q[2] - X[2]),
                *true_q[:3],
            )
        )
        if path.finished and np.linalg.norm(q_dot) < 1e-3:
            break
    return path, true_q, np.array(log)


def test_a_turn_in_place_keeps_the_box_clear_of_a_wall_just_ahead(law, controller_law):
    """The wall of issue 16: floor cylinders 0.55 m ahead of the axle; the box's farthest
    corner turns on a circle of radius 0.43 m. The route turns in place by 180 deg and drives
    1 m away; the platform follows it within millimetres, so the box clears the wall."""
    controller = LawController(law, clip_controls=False, platform_task=controller_law)
    poses = turn_then_away()
    path, q, log = follow(law, controller, Q_START, poses)
    assert path.finished and len(path.segments) == 2  # at rest between the turn and the drive
    assert abs(np.remainder(q[2], 2 * np.pi) - np.pi) < 0.01  # turned by 180 deg
    np.testing.assert_allclose(q[:2], (-1.0, 0.0), atol=0.01)  # and drove away
    assert np.max(log[:, 1]) < 0.01 and np.max(log[:, 2]) < 0.01  # on the route all the way
    assert np.max(log[:, 0]) < 1e-8  # |A q_dot|: the platform rolls without slipping
    footprint = Footprint.of(law.model)
    wall = tuple(Disc(0.55 + 0.1, y, 0.1) for y in np.linspace(-1.0, 1.0, 11))
    clearance = min(box_clearance(footprint, pose, wall, np.full(len(wall), 0.1)) for pose in log[:, 3:])
    assert clearance > 0.1


def test_reversing_with_the_platform_target_holds_the_heading_to_the_route(law, controller_law):
    """Backing up, the end-effector (ahead of the axle) trails the motion: (26) alone sees only
    the end-effector, and keeps much of a heading error it starts with (0.1 rad -> 0.039 rad
    after 1 m); with the route's heading in the index (``platform_task.py``) the heading
    returns to the route's."""
    q0 = Q_START.copy()
    q0[2] = 0.1  # the platform 0.1 rad off the route's heading
    alone = follow(law, LawController(law, clip_controls=False), q0, straight_back(), with_platform=False)
    held = follow(law, LawController(law, False, controller_law), q0, straight_back())
    for path, q, log in (alone, held):
        assert path.finished and np.max(log[:, 0]) < 1e-8
        assert q[0] < -0.95  # backed up by 1 m
    assert abs(held[1][2]) < 0.01 and abs(held[1][2]) < 0.25 * abs(alone[1][2])


def test_the_plant_follows_a_turn_in_place_and_a_reversal(law, controller_law):
    """With the dynamics (8) and the planner's PD feedback, no disturbance: the true platform
    turns by 180 deg and backs up 1 m within a centimetre and 0.01 rad of the route."""
    plant = Plant(law.model, dynamics_of(law), step_s=0.001, saturate=False)
    controller = LawController(law, False, controller_law)
    poses = np.vstack([turn_then_away()[:37], [(0.05 * k, 0.0, np.pi) for k in range(1, 21)]])
    path, q, log = follow(law, controller, Q_START, poses, plant=plant)
    assert path.finished and len(path.segments) == 2
    assert abs(np.remainder(q[2], 2 * np.pi) - np.pi) < 0.02
    np.testing.assert_allclose(q[:2], (1.0, 0.0), atol=0.02)  # reversed 1 m (heading pi, towards +x)
    assert np.max(log[:, 1]) < 0.01 and np.max(log[:, 2]) < 0.01  # (26) alone: 12 mm, 21 mrad


def test_without_a_platform_target_the_controller_is_law_26(law):
    controller = LawController(law, clip_controls=False)
    gains = Gains.uniform(law.model, 1.62, 0.6075, 1.0)
    target = (np.array([1.0, 0.5, 0.8]), np.array([0.1, 0.0, 0.0]), np.zeros(3))
    plain = controller.advance(Q_START, np.zeros(8), target, gains, np.zeros(8), 0.0, None, law.model, H)
    weightless = (np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(2))
    same = controller.advance(
        Q_START, np.zeros(8), target, gains, np.zeros(8), 0.0, None, law.model, H, platform_target=weightless
    )
    np.testing.assert_allclose(same.q_next, plain.q_next, atol=1e-12)
    np.testing.assert_allclose(same.q_ddot, plain.q_ddot, atol=1e-10)
