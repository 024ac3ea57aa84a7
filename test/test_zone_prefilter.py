"""The prefilter of (21) never drops a pair inside a safety zone and drops most others."""

from __future__ import annotations

import numpy as np
from obstacle_helpers import RNG_SEED, paper_obstacles, vase

from mobmanip_planner.core.obstacles.zone_prefilter import ZonePrefilter


def test_every_pair_inside_a_zone_is_a_candidate():
    rng = np.random.default_rng(RNG_SEED)
    obstacles = paper_obstacles() + [vase()]
    thickness = np.full(len(obstacles), 0.25)
    prefilter = ZonePrefilter(obstacles, thickness)
    P = rng.uniform([-0.5, -0.5, -0.3], [3.5, 3.0, 1.5], (3000, 3))
    S = np.column_stack([ob.signed_distance(P)[0] for ob in obstacles])  # (L, J)
    candidate = np.zeros(S.size, dtype=bool)
    candidate[prefilter.candidates(P)] = True
    in_zone = (S <= thickness).reshape(-1)  # flat index l * J + j
    assert in_zone.sum() > 200
    assert np.all(candidate[in_zone])
    assert candidate.sum() < 3 * in_zone.sum()  # and it does filter
