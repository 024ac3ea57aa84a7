"""One OMPL search of the platform's box (core/planning/route_ompl.py): the direction of each
route pose, and re-seeding for reproducible searches."""

import math

import numpy as np

from mobmanip_planner.core.planning.route_ompl import IN_PLACE_M, Budget, directions, seed_ompl


def test_forward_reverse_and_turn_in_place_poses_are_told_apart():
    forward = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]])
    np.testing.assert_array_equal(directions(forward), [1, 1, 1])
    backward = np.array([[0.0, 0.0, math.pi / 2], [0.0, -0.1, math.pi / 2], [0.0, -0.2, math.pi / 2]])
    np.testing.assert_array_equal(directions(backward), [-1, -1, -1])
    spin = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.5], [1.0 + 0.5 * IN_PLACE_M, 1.0, 1.0]])
    np.testing.assert_array_equal(directions(spin), [0, 0, 0])
    assert directions(forward[:1]).tolist() == [0]


def test_a_reseeded_search_draws_the_same_numbers():
    from ompl import base as ob

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)

    def draws(seed):
        seed_ompl(seed)
        sampler = space.allocDefaultStateSampler()
        state = space.allocState()
        out = []
        for _ in range(3):
            sampler.sampleUniform(state)
            out.append((state[0], state[1]))
        return out

    assert draws(5) == draws(5) and draws(5) != draws(6)


def test_the_budget_is_exhausted_by_checks_time_or_a_newer_request():
    newer = [False]
    budget = Budget(3, 60.0, lambda: newer[0])
    budget.calls = 2
    assert not budget.exhausted()
    budget.calls = 3
    assert budget.exhausted()
    budget.restart()
    assert budget.calls == 0 and not budget.exhausted()
    newer[0] = True
    assert budget.exhausted() and budget.renewed().exhausted()
    assert Budget(100, 0.0, lambda: False).exhausted()  # past its time cap
