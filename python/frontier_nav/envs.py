"""The single gymnasium env: MiniGrid's API over the Rust core (``CoreEnv``)."""

from __future__ import annotations

import operator
import secrets
from typing import Any

import gymnasium as gym

from frontier_nav._frontier_nav import CoreEnv
from frontier_nav.spaces import action_space, check_mission, default_mission, observation_space


def check_seed(seed: Any) -> int | None:
    """``seed`` as an int in 0..2**64, or ``None``; otherwise a clear ``TypeError``/``ValueError``.

    The Rust core seeds numpy's ``SeedSequence`` from a 64-bit integer, as MiniGrid does for
    every seed below 2**64.
    """
    if seed is None:
        return None
    try:
        s = operator.index(seed)
    except TypeError:
        raise TypeError(f"seed must be an integer or None, got {seed!r}") from None
    if not 0 <= s < 2**64:
        raise ValueError(f"seed must be in 0..2**64, got {s}")
    return s


def check_int(name: str, value: Any, lo: int, hi: int) -> int:
    """``value`` as an int in ``lo..=hi``, else a ``TypeError``/``ValueError`` naming ``name``
    (instead of the core's bare ``OverflowError`` for a negative or huge int)."""
    try:
        v = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {value!r}") from None
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be in {lo}..={hi}, got {v}")
    return v


def check_common_kwargs(max_steps: Any, agent_view_size: Any) -> tuple[int | None, int]:
    """MiniGrid's ``max_steps`` (None or 1..2**32-1) and ``agent_view_size`` checked; the core
    checks the view size further (odd, at most 31)."""
    if max_steps is not None:
        max_steps = check_int("max_steps", max_steps, 1, 2**32 - 1)
    return max_steps, check_int("agent_view_size", agent_view_size, 1, 1 << 16)


def fresh_seed() -> int:
    """A seed from the OS, for a first ``reset()`` without one (gymnasium's contract: unseeded
    means random). Every seeded use is deterministic."""
    return secrets.randbits(63)


class FrontierNavEnv(gym.Env):
    """A MiniGrid-compatible env stepped in Rust.

    Args:
        layout: a layout id, e.g. ``MiniGrid-FourRooms-v0`` or
            ``FrontierNav-Maze-31x31-v0:braid=0.2`` (see ``frontier_nav.registered_ids()``).
        text: a text map instead of a layout id (the format of the project README).
        render_mode: ``None`` or ``"rgb_array"`` (the whole grid, view highlighted).
        max_steps: truncation limit; default MiniGrid's for the id (or the text map's).
        agent_view_size: side of the egocentric view (odd, 3..31; MiniGrid's default 7).
        see_through_walls: default MiniGrid's for the id.
        mission: the ``mission`` string of observations; default MiniGrid's for the id.
        tile_size: pixels per cell of ``render()``; default MiniGrid's 32, smaller for maps
            wider than 256 cells so that a frame stays within 8192 pixels a side.

    Observations are ``{"image": (V, V, 3) uint8, "direction": int, "mission": str}``, each
    ``image`` a fresh array. ``reset(seed=S)`` gives MiniGrid's layout for seed ``S``, and a
    later ``reset()`` without a seed continues the same generator, as MiniGrid does.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        layout: str | None = None,
        *,
        text: str | None = None,
        render_mode: str | None = None,
        max_steps: int | None = None,
        agent_view_size: int = 7,
        see_through_walls: bool | None = None,
        mission: str | None = None,
        tile_size: int | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if (layout is None) == (text is None):
            raise ValueError("give exactly one of a layout id and text=<a text map>")
        max_steps, agent_view_size = check_common_kwargs(max_steps, agent_view_size)
        self._core = CoreEnv(
            layout,
            text=text,
            max_steps=max_steps,
            agent_view_size=agent_view_size,
            see_through_walls=see_through_walls,
        )
        self.layout = layout
        self.render_mode = render_mode
        if tile_size is None:
            tile_size = max(1, min(32, 8192 // max(self._core.size)))
        self.tile_size = tile_size
        self.mission = check_mission(default_mission(layout) if mission is None else mission)
        self.observation_space = observation_space(agent_view_size)
        self.action_space = action_space()
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """MiniGrid's ``reset``: ``(obs, {})``; ``options`` are accepted and ignored, as there."""
        seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = fresh_seed()
        image, direction = self._core.reset(seed)
        self._seeded = True
        return {"image": image, "direction": direction, "mission": self.mission}, {}

    def step(self, action):
        """MiniGrid's ``step``: ``(obs, reward, terminated, truncated, {})``."""
        try:
            a = operator.index(action)
        except TypeError:
            raise TypeError(
                f"action must be an integer in 0..6, got {action!r} ({type(action).__name__})"
            ) from None
        image, direction, reward, terminated, truncated = self._core.step(a)
        obs = {"image": image, "direction": direction, "mission": self.mission}
        return obs, reward, terminated, truncated, {}

    def render(self):
        """The whole grid as ``(H * tile, W * tile, 3)`` uint8 in ``rgb_array`` mode, else None."""
        if self.render_mode != "rgb_array":
            return None
        return self._core.render(self.tile_size)

    def close(self):
        """Marks the env closed; later ``reset``/``step`` raise ``RuntimeError``."""
        self._core.close()

    # MiniGrid's attributes, read-only, for code written against MiniGrid's env.
    @property
    def agent_pos(self) -> tuple[int, int]:
        """Agent position ``(x, y)``."""
        return self._core.agent_pos

    @property
    def agent_dir(self) -> int:
        """Agent heading (0 = +x, 1 = +y, 2 = -x, 3 = -y)."""
        return self._core.agent_dir

    @property
    def step_count(self) -> int:
        """Steps taken in this episode."""
        return self._core.step_count

    @property
    def max_steps(self) -> int:
        """Truncation limit."""
        return self._core.max_steps

    @property
    def width(self) -> int:
        """Grid width."""
        return self._core.size[0]

    @property
    def height(self) -> int:
        """Grid height."""
        return self._core.size[1]

    def grid_encoding(self):
        """MiniGrid's ``grid.encode()``: ``(W, H, 3)`` uint8, indexed ``[x][y]``."""
        return self._core.grid_encoding()


def make(layout: str, **kwargs: Any) -> FrontierNavEnv:
    """A :class:`FrontierNavEnv` for any layout id, including ``FrontierNav-*`` ids with
    ``:key=value`` parameters that ``gymnasium.make`` cannot name (no gymnasium wrappers)."""
    return FrontierNavEnv(layout, **kwargs)


def make_text_map(text: str, **kwargs: Any) -> FrontierNavEnv:
    """A :class:`FrontierNavEnv` on a text map (a bad map raises ``ValueError`` with its line)."""
    return FrontierNavEnv(text=text, **kwargs)
