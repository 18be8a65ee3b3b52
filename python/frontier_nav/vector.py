"""The native vector env: N envs stepped in Rust with the GIL released (``CoreVecEnv``)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from frontier_nav._frontier_nav import CoreVecEnv
from frontier_nav.envs import check_common_kwargs, check_int, check_seed, fresh_seed
from frontier_nav.spaces import action_space, check_mission, default_mission, observation_space

#: From this many envs on, the default steps them on all CPUs. Measured on 2 cores (FourRooms,
#: steps/s, 1 vs 2 threads): 256 envs 6.3M vs 5.7M, 384 envs 5.9M vs 6.2M, 512 envs 4.9M vs
#: 8.8M, 1024 envs 5.3M vs 10.0M: one env steps in about 0.2 us, so a thread hand-off only
#: pays once a batch no longer fits the cache of one core.
PARALLEL_FROM = 512


class FrontierNavVectorEnv(VectorEnv):
    """``num_envs`` copies of one layout, stepped together in Rust.

    It equals gymnasium's ``SyncVectorEnv`` over ``num_envs`` single envs (of this package or
    of MiniGrid) step for step: ``reset(seed=S)`` seeds env ``i`` with ``S + i``, autoreset is
    ``NEXT_STEP`` (the step after an episode ends resets that env, ignores its action and
    reports reward 0 and no end flags), and later episodes draw from each env's own generator.

    The arrays a ``reset``/``step`` returns are owned by the env and overwritten by the next
    call (no allocation per step; PufferLib's and EnvPool's buffer contract): copy what you
    keep, or pass ``copy=True``. ``mission`` is one shared tuple of strings.

    Args:
        layout, text, max_steps, agent_view_size, see_through_walls, mission: as for
            :class:`frontier_nav.FrontierNavEnv`.
        num_envs: number of envs.
        num_threads: threads that step the envs; default 1 below ``PARALLEL_FROM`` envs, else
            the number of CPUs.
        copy: return fresh copies of the arrays instead of the owned ones.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        layout: str | None = None,
        *,
        num_envs: int,
        text: str | None = None,
        max_steps: int | None = None,
        agent_view_size: int = 7,
        see_through_walls: bool | None = None,
        mission: str | None = None,
        num_threads: int | None = None,
        copy: bool = False,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError("the native vector env does not render; render a single env")
        if (layout is None) == (text is None):
            raise ValueError("give exactly one of a layout id and text=<a text map>")
        max_steps, agent_view_size = check_common_kwargs(max_steps, agent_view_size)
        num_envs = check_int("num_envs", num_envs, 1, 1 << 20)
        if num_threads is None:
            num_threads = (os.cpu_count() or 1) if num_envs >= PARALLEL_FROM else 1
        self._core = CoreVecEnv(
            layout,
            num_envs=int(num_envs),
            text=text,
            max_steps=max_steps,
            agent_view_size=agent_view_size,
            see_through_walls=see_through_walls,
            num_threads=check_int("num_threads", num_threads, 1, 1024),
        )
        self.num_envs = int(num_envs)
        self.num_threads = int(num_threads)
        self.layout = layout
        self.copy = copy
        self.render_mode = None
        self.mission = check_mission(default_mission(layout) if mission is None else mission)
        self.single_observation_space = observation_space(agent_view_size)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        (
            self._image,
            self._direction,
            self._reward,
            self._terminated,
            self._truncated,
        ) = self._core.buffers()
        self._missions = (self.mission,) * self.num_envs
        self._seeded = False

    def _obs(self) -> dict[str, Any]:
        if self.copy:
            return {
                "image": self._image.copy(),
                "direction": self._direction.copy(),
                "mission": self._missions,
            }
        return {"image": self._image, "direction": self._direction, "mission": self._missions}

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """``SyncVectorEnv``'s ``reset``: an int seeds env ``i`` with ``seed + i``; a list gives
        one seed (or ``None``) per env; ``None`` continues each env's generator."""
        if options and "reset_mask" in options:
            raise NotImplementedError(
                "options['reset_mask'] (partial resets for autoreset_mode DISABLED) is not "
                "supported: this env auto-resets (NEXT_STEP)"
            )
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(
                    f"a list of seeds needs one per env: {self.num_envs} envs, {len(seed)} seeds"
                )
            seeds = [check_seed(s) for s in seed]
        else:
            s = check_seed(seed)
            if s + self.num_envs > 2**64:
                raise ValueError(f"seed + num_envs must stay below 2**64, got seed {s}")
            seeds = [s + i for i in range(self.num_envs)]
        if not self._seeded:
            seeds = [fresh_seed() if s is None else s for s in seeds]
        self._core.reset(seeds)
        self._seeded = True
        return self._obs(), {}

    def step(self, actions):
        """Steps all envs: ``(obs, reward, terminated, truncated, {})`` as owned arrays.

        ``actions`` must be integers of shape ``(num_envs,)`` in 0..6 (any integer dtype; int64
        is used as is, others are converted).
        """
        a = np.asarray(actions)
        if a.dtype != np.int64:
            if a.dtype.kind not in "iu":
                raise TypeError(f"actions must be integers, got dtype {a.dtype}")
            a = a.astype(np.int64)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        if not a.flags.c_contiguous:
            a = np.ascontiguousarray(a)
        self._core.step(a)
        if self.copy:
            return self._obs(), self._reward.copy(), self._terminated.copy(), self._truncated.copy(), {}
        return self._obs(), self._reward, self._terminated, self._truncated, {}

    def close_extras(self, **kwargs: Any) -> None:
        """Marks the core closed: later ``reset``/``step`` raise ``RuntimeError``."""
        self._core.close()
