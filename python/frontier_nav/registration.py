"""Registers every id with gymnasium under the ``frontier_nav/`` namespace."""

from __future__ import annotations

import gymnasium as gym

from frontier_nav._frontier_nav import frontiernav_ids, minigrid_ids

#: The gymnasium namespace: ``frontier_nav/MiniGrid-FourRooms-v0`` is MiniGrid's
#: ``MiniGrid-FourRooms-v0`` built by this package.
NAMESPACE = "frontier_nav"

_ENTRY = "frontier_nav.envs:FrontierNavEnv"
_VECTOR_ENTRY = "frontier_nav.vector:FrontierNavVectorEnv"


def registered_ids() -> list[str]:
    """Every gymnasium id this package registers (with the namespace)."""
    ids = [f"{NAMESPACE}/{i}" for i in minigrid_ids() + frontiernav_ids()]
    return ids + [f"{NAMESPACE}/Layout-v0", f"{NAMESPACE}/TextMap-v0"]


def register_envs() -> None:
    """Registers the MiniGrid ids, the documented ``FrontierNav-*`` ids, and two generic ids:
    ``frontier_nav/Layout-v0`` (needs ``layout=`` any id, ``:key=value`` parameters included)
    and ``frontier_nav/TextMap-v0`` (needs ``text=`` a text map). Idempotent.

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
