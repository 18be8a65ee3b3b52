"""frontier_nav: MiniGrid-compatible gridworlds in Rust, as gymnasium environments.

Importing the package registers every id under the ``frontier_nav/`` namespace::

    import gymnasium, frontier_nav
    env = gymnasium.make("frontier_nav/MiniGrid-FourRooms-v0")
    venv = gymnasium.make_vec("frontier_nav/MiniGrid-FourRooms-v0", num_envs=256,
                              vectorization_mode="vector_entry_point")

Observations, rewards, termination, truncation and ``reset(seed=S)`` layouts are MiniGrid
3.2.0's for the MiniGrid ids (checked step for step against pip's ``minigrid`` by the tests).
The exploration tasks (``frontier_nav/GlobalTask-v0``, ``FrontierTask-v0``, ``LocalTask-v0``)
are in :mod:`frontier_nav.tasks`.
"""

from frontier_nav._frontier_nav import (
    __version__,
    canonical_id,
    explore,
    frontiernav_ids,
    generate_expert,
    minigrid_ids,
)
from frontier_nav.envs import FrontierNavEnv, make, make_text_map
from frontier_nav.tasks import (
    FrontierTaskEnv,
    GlobalTaskEnv,
    LocalTaskEnv,
    TaskVectorEnv,
)
from frontier_nav.registration import NAMESPACE, register_envs, registered_ids
from frontier_nav.vector import FrontierNavVectorEnv

register_envs()

__all__ = [
    "NAMESPACE",
    "FrontierNavEnv",
    "FrontierNavVectorEnv",
    "FrontierTaskEnv",
    "GlobalTaskEnv",
    "LocalTaskEnv",
    "TaskVectorEnv",
    "__version__",
    "canonical_id",
    "explore",
    "frontiernav_ids",
    "generate_expert",
    "make",
    "make_text_map",
    "minigrid_ids",
    "register_envs",
    "registered_ids",
]
