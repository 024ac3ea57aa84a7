"""Dynamics (8) against an independent engine: MuJoCo, built from the same URDF.

The paper robot's M(q) and bias forces F(q, q_dot) = C(q, q_dot) q_dot + G(q) (hand-written model,
``core/sim/dynamics.py``, friction off) equal MuJoCo's ``mj_fullM`` and ``qfrc_bias`` for the
URDF generated from config/paper_robot.yaml (planar base as slide x, slide y, hinge z; wheel
hinges; the arm), at 200 random states."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from mobmanip_planner.bench_robots import dynamics_against_mujoco, paper_dynamics_against_mujoco  # noqa: E402
from mobmanip_planner.core.model.paper_robot import PaperRobot  # noqa: E402
from mobmanip_planner.core.sim.mujoco_model import mujoco_robot  # noqa: E402
from mobmanip_planner.description.paper_urdf import paper_robot_urdf  # noqa: E402

REL_TOL = 1e-6


def test_paper_robot_dynamics_8_equal_mujoco_at_random_states():
    result = paper_dynamics_against_mujoco(states=200)
    assert result["states"] >= 100
    assert result["mass_matrix"] <= REL_TOL, f"M(q): max rel. error {result['mass_matrix']:.3e}"
    assert result["bias"] <= REL_TOL, f"C q_dot + G: max rel. error {result['bias']:.3e}"


def test_mujoco_comparison_detects_a_wrong_inertia():
    """The comparison can fail: 1 kg more on link 3 in MuJoCo's copy is seen at once."""
    robot = PaperRobot()
    urdf = paper_robot_urdf(robot.params)
    heavier = urdf.replace(
        f'<mass value="{robot.params.link3_kg!r}"/>', f'<mass value="{robot.params.link3_kg + 1.0!r}"/>'
    )
    assert heavier != urdf
    result = dynamics_against_mujoco(robot, heavier, 9.81, states=20)
    assert max(result["mass_matrix"], result["bias"]) > 1e-3


def test_mujoco_model_has_the_planar_base_and_the_contract_coordinates():
    robot = PaperRobot()
    engine = mujoco_robot(paper_robot_urdf(robot.params), robot.joint_names)
    assert engine.model.nq == engine.model.nv == 8
    kinds = [int(engine.model.joint(name).type[0]) for name in robot.joint_names]
    import mujoco

    slide, hinge = int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)
    assert kinds == [slide, slide, hinge, hinge, hinge, hinge, slide, hinge]
    np.testing.assert_allclose(engine.model.body("base_link").subtreemass[0], 134.0, atol=1e-9)
