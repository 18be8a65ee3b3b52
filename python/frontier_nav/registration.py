"""Registers every id with gymnasium under the ``frontier_nav/`` namespace."""

from __future__ import annotations

import gymnasium as gym

from frontier_nav._frontier_nav import frontiernav_ids, minigrid_ids
from frontier_nav.tasks import TASK_IDS

#: The gymnasium namespace: ``frontier_nav/MiniGrid-FourRooms-v0`` is MiniGrid's
#: ``MiniGrid-FourRooms-v0`` built by this package.
NAMESPACE = "frontier_nav"

_ENTRY = "frontier_nav.envs:FrontierNavEnv"
_VECTOR_ENTRY = "frontier_nav.vector:FrontierNavVectorEnv"


def registered_ids() -> list[str]:
    """Every gymnasium id this package registers (with the namespace)."""
    ids = [f"{NAMESPACE}/{i}" for i in minigrid_ids() + frontiernav_ids()]
    ids += [f"{NAMESPACE}/Layout-v0", f"{NAMESPACE}/TextMap-v0"]
    return ids + [f"{NAMESPACE}/{t}" for t in TASK_IDS]


def register_envs() -> None:
    """Registers the MiniGrid ids, the documented ``FrontierNav-*`` ids, and two generic ids:
    ``frontier_nav/Layout-v0`` (needs ``layout=`` any id, ``:key=value`` parameters included)
    and ``frontier_nav/TextMap-v0`` (needs ``text=`` a text map); and the exploration tasks
    ``frontier_nav/GlobalTask-v0``, ``FrontierTask-v0``, ``LocalTask-v0``. Idempotent.

    No ``max_episode_steps``: like MiniGrid, the env truncates itself at ``max_steps``.
    """
    for layout in minigrid_ids() + frontiernav_ids():
        gid = f"{NAMESPACE}/{layout}"
        if gid not in gym.registry:
            gym.register(
                id=gid,
                entry_point=_ENTRY,
                vector_entry_point=_VECTOR_ENTRY,
                kwargs={"layout": layout},
            )
    for name in ("Layout-v0", "TextMap-v0"):
        gid = f"{NAMESPACE}/{name}"
        if gid not in gym.registry:
            gym.register(id=gid, entry_point=_ENTRY, vector_entry_point=_VECTOR_ENTRY)
    # The exploration tasks (frontier_nav.tasks): each budgets its own episodes.
    for name, (entry, vector_entry) in TASK_IDS.items():
        gid = f"{NAMESPACE}/{name}"
        if gid not in gym.registry:
            gym.register(id=gid, entry_point=entry, vector_entry_point=vector_entry)
