"""Shared helpers: MiniGrid ids by family, and the random action streams of the tests."""

import numpy as np
import pytest

import frontier_nav

#: Each MiniGrid family this package builds, with its registered ids.
FAMILIES = {
    "Empty": [i for i in frontier_nav.minigrid_ids() if i.startswith("MiniGrid-Empty-")],
    "FourRooms": ["MiniGrid-FourRooms-v0"],
    "DoorKey": [i for i in frontier_nav.minigrid_ids() if i.startswith("MiniGrid-DoorKey-")],
    "MultiRoom": [i for i in frontier_nav.minigrid_ids() if i.startswith("MiniGrid-MultiRoom-")],
}


def actions(seed: int, n: int, shape=()):
    """`n` uniformly random MiniGrid actions (0..6) from a seeded generator."""
    return np.random.default_rng(seed).integers(0, 7, size=(n, *shape))


@pytest.fixture(scope="session")
def minigrid():
    """pip's minigrid 3.2.0, or the test is skipped (CI installs it)."""
    mg = pytest.importorskip("minigrid")
    assert mg.__version__ == "3.2.0", f"the reference is minigrid 3.2.0, found {mg.__version__}"
    return mg
