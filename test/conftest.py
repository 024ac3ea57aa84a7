"""Shared fixtures: the paper robot, its compiled law, a seeded RNG."""

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mobmanip_planner.core.assemble import law_of  # noqa: E402

Q0 = np.array([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.5, 0.3])
GOAL = np.array([3.5, 2.0, 1.0])


@pytest.fixture(scope="session")
def law():
    return law_of("paper")


@pytest.fixture(scope="session")
def robot(law):
    return law.model


@pytest.fixture
def rng():
    return np.random.default_rng(20161)


@pytest.fixture(scope="session")
def config_dir():
    return ROOT / "config"
