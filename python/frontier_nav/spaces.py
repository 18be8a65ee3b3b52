"""The observation and action spaces shared by the single and the vector env, and missions."""

from __future__ import annotations

import string

import numpy as np
from gymnasium import spaces

#: Characters a mission may use (MiniGrid's missions are lower-case words and spaces).
MISSION_CHARSET = string.ascii_letters + string.digits + " ,.'-"

#: Longest mission string (MiniGrid's longest, DoorKey's, has 53 characters).
MISSION_MAX_LENGTH = 256

#: MiniGrid's ``_gen_mission()`` for each family this package builds.
_MISSIONS = (
    ("MiniGrid-FourRooms-", "reach the goal"),
    ("MiniGrid-Empty-", "get to the green goal square"),
    ("MiniGrid-DoorKey-", "use the key to open the door and then get to the goal"),
    ("MiniGrid-MultiRoom-", "traverse the rooms to get to the goal"),
    ("FrontierNav-MultiRoom-", "traverse the rooms to get to the goal"),
    ("FrontierNav-", "explore the map"),
)


def default_mission(layout: str | None) -> str:
    """MiniGrid's mission for a layout id; text maps (``layout=None``) get ``reach the goal``."""
    if layout is None:
        return "reach the goal"
    for prefix, mission in _MISSIONS:
        if layout.startswith(prefix):
            return mission
    return "reach the goal"


def check_mission(mission: str) -> str:
    """The mission if it fits :func:`observation_space`'s Text space, else a ``ValueError``."""
    if not isinstance(mission, str) or not 1 <= len(mission) <= MISSION_MAX_LENGTH:
        raise ValueError(f"mission must be a string of 1..{MISSION_MAX_LENGTH} characters, got {mission!r}")
    bad = sorted(set(mission) - set(MISSION_CHARSET))
    if bad:
        raise ValueError(f"mission {mission!r} has characters outside {MISSION_CHARSET!r}: {bad}")
    return mission


def observation_space(agent_view_size: int) -> spaces.Dict:
    """MiniGrid's observation space: ``image`` (V, V, 3) uint8, ``direction``, ``mission``."""
    v = agent_view_size
    return spaces.Dict(
        {
            "image": spaces.Box(low=0, high=255, shape=(v, v, 3), dtype=np.uint8),
            "direction": spaces.Discrete(4),
            "mission": spaces.Text(max_length=MISSION_MAX_LENGTH, charset=MISSION_CHARSET),
        }
    )


def action_space() -> spaces.Discrete:
    """MiniGrid's seven actions: left, right, forward, pickup, drop, toggle, done."""
    return spaces.Discrete(7)
