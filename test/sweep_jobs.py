"""Test helper: the short sweep jobs that test_batch and test_sweep run (kinematic plant, 20 s)."""

from mobmanip_planner import sweep

FAST = {"kinematic": True, "overrides": {"time_limit_s": 20.0}}


def jobs(families=("between", "doorway"), scenes=2, seed=0):
    return sweep.family_jobs(list(families), scenes, seed, ["sweep"], **FAST)
