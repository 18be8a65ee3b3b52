"""The exploration tasks of ``crates/tasks`` as gymnasium envs, stepped in Rust.

- :class:`GlobalTaskEnv` (``frontier_nav/GlobalTask-v0``): the paper's global proposal task.
  One step is one *proposal*: a polar action ``(u, v)`` in ``[-1, 1]^2`` proposes a canvas
  cell in the agent's frame, whose path is then executed with observation. Keyword arguments
  are ``GlobalConfig``'s fields: ``env_id``, ``reward`` (``"sparse"``/``"dense"``), ``frame``
  (``"world"``/``"agent"``), ``r_max``, ``max_proposals``, ``coverage_threshold``,
  ``dense_bonus``, ``dense_waste_penalty``, ``cells`` (``"two-channel"``/``"signed"``),
  ``waste_streak``, ``streak_no_gain``, ``polar`` (``"clamp"``/``"wrap"``).
- :class:`FrontierTaskEnv` (``frontier_nav/FrontierTask-v0``): pick one of the current frontier
  clusters (``Discrete(max_candidates)``, masked: ``info["action_mask"]`` and
  :meth:`FrontierTaskEnv.action_masks`, as sb3-contrib's ``MaskablePPO`` wants). Keyword
  arguments are ``FrontierTaskConfig``'s: ``env``, ``max_candidates``, ``replan``
  (``"commit"``/``"on-change"``), ``max_steps``, ``coverage_threshold``, ``step_scale``,
  ``view_size``. Action 0 is always nearest-frontier's choice.
- :class:`LocalTaskEnv` (``frontier_nav/LocalTask-v0``): drive to a goal on a submap of an
  expert's observed map (``Discrete(3)``: left, right, forward). Keyword arguments are
  ``LocalTaskConfig``'s (``reward``, ``gamma``, ``goal_reward``, ``observation``, ``frame``,
  ``view_size``, ``view_unseen_as_wall``, ``goal_vector``) plus ``data=dict(env=, seed=,
  episodes=, held_out_layouts=, dir=, submaps=dict(...SubmapConfig))`` (the expert episodes
  whose snapshots are the submaps, as ``train local`` builds them; default FourRooms seeds
  0..199) and ``curriculum=dict(repeats=, seed=)``.

Observations are flat float32 vectors, the layouts the Rust trainers feed their networks
(documented on ``GlobalObs``, ``FrontierObsLayout`` and ``LocalTaskConfig`` in
``crates/tasks``). Config errors (an unknown field, a bad value) raise ``ValueError`` with the
Rust message, which names the field.

**Seeds** are the Rust trainers': ``reset(seed=S)`` with ``S`` below 90000 starts the training
episode ``Task::start`` picks (layout seed ``S + k`` for the ``k``-th episode since the seeded
reset, modulo 90000, held-out layouts skipped); from 90000 the ``k``-th seed of the protocol's
stream (``90000..100000`` validation: layouts that are not held out; from 100000 evaluation:
``S + k``, or with ``held_out_layouts=True`` only held-out layouts). ``reset()`` without a seed
starts the next episode; the first one without a seed draws a random training seed.
"""

from __future__ import annotations

import json
import math
import operator
import secrets
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from frontier_nav._frontier_nav import CoreTask, CoreTaskVec
from frontier_nav.envs import check_seed

#: Layout seeds below this are training seeds (DESIGN.md "Conventions for numbers").
TRAIN_SEEDS = 90_000
#: First evaluation seed.
EVAL_SEED = 100_000

# Heading vectors by MiniGrid direction (0 = +x, 1 = +y, 2 = -x, 3 = -y).
_DIR_VEC = ((1, 0), (0, 1), (-1, 0), (0, -1))


def _config_json(what: str, config: dict[str, Any]) -> str:
    """The keyword arguments as JSON for the Rust serde structs (numpy scalars included)."""

    def plain(v: Any) -> Any:
        if isinstance(v, (np.integer,)):
            return int(v)
        if isinstance(v, (np.floating,)):
            return float(v)
        if isinstance(v, np.bool_):
            return bool(v)
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return v

    try:
        return json.dumps(plain(config), allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{what} config: {e}") from None


def _observation_space(spec: tuple) -> spaces.Box:
    """Cells in [0, 1] (or [-1, 1] for signed cells), the scalars after them within the bound
    the core derives from the task (history offsets, candidate features, goal embedding)."""
    dim, cells, cell_low, bound = spec[0], spec[1], spec[2], spec[3]
    low = np.full(dim, -bound, dtype=np.float32)
    high = np.full(dim, bound, dtype=np.float32)
    low[:cells], high[:cells] = cell_low, 1.0
    return spaces.Box(low, high, (dim,), np.float32)


class MaskedDiscrete(spaces.Discrete):
    """``Discrete(n)`` whose ``sample()`` without a mask draws among the env's currently allowed
    actions (so a random agent, or gymnasium's ``check_env``, only takes valid actions);
    ``sample(mask=...)`` and everything else are ``Discrete``'s."""

    def __init__(self, n: int, current_mask: np.ndarray, seed=None) -> None:
        super().__init__(n, seed=seed)
        self.current_mask = current_mask

    def sample(self, mask=None, probability=None):
        if mask is None and probability is None and self.current_mask.any():
            mask = self.current_mask.view(np.int8)
        return super().sample(mask=mask, probability=probability)


def _action_space(spec: tuple, mask: np.ndarray | None = None) -> spaces.Space:
    n = spec[4]
    if n is None:
        return spaces.Box(-1.0, 1.0, (2,), np.float32)
    if mask is not None:
        return MaskedDiscrete(n, mask)
    return spaces.Discrete(n)


def _first_seed() -> int:
    """A random training seed, for a first ``reset()`` without one."""
    return secrets.randbelow(TRAIN_SEEDS)


class _TaskEnv(gym.Env):
    """What the three task envs share."""

    metadata = {"render_modes": []}
    _kind = ""

    def __init__(self, config: dict[str, Any], *, held_out_layouts: bool = False,
                 render_mode: str | None = None) -> None:
        # The tasks do not render; a render_mode is accepted (SB3's make_vec_env passes
        # "rgb_array") and render() returns None.
        self.render_mode = render_mode
        self.config = dict(config)
        self._core = CoreTask(self._kind, _config_json(self._kind, config),
                              held_out_layouts=bool(held_out_layouts))
        spec = self._core.spec()
        # The current action mask (frontier task), one buffer the action space samples from.
        self._mask = np.zeros(spec[5], dtype=bool) if spec[5] else None
        self.observation_space = _observation_space(spec)
        self.action_space = _action_space(spec, self._mask)
        self._ready = False
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """``(obs, info)``; see the module docs for which episode a seed starts."""
        seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = _first_seed()
        obs, mask, info = self._core.reset(seed)
        self._seeded = self._ready = True
        if mask is not None:
            np.copyto(self._mask, mask)
            info["action_mask"] = mask
        return obs, info

    def _finish(self, out):
        obs, mask, reward, terminated, truncated, info = out
        if mask is not None:
            np.copyto(self._mask, mask)
            info["action_mask"] = mask
        return obs, float(reward), bool(terminated), bool(truncated), info

    def step(self, action):
        n = self.action_space.n
        try:
            a = operator.index(action)
        except TypeError:
            arr = np.asarray(action)
            if arr.shape not in ((), (1,)) or not np.issubdtype(arr.dtype, np.integer):
                raise TypeError(
                    f"action must be an integer in 0..{n - 1}, got {action!r}"
                ) from None
            a = int(arr.reshape(()))
        if not 0 <= a < n:
            raise ValueError(f"action must be in 0..{n - 1}, got {a}")
        return self._finish(self._core.step(a))

    def render(self):
        """The tasks do not render: ``None``."""
        return None

    def close(self):
        """Later ``reset``/``step`` raise ``RuntimeError``."""
        self._core.close()


class GlobalTaskEnv(_TaskEnv):
    """The paper's global proposal task (see the module docs); ``Box(-1, 1, (2,))`` actions.

    ``step`` folds the raw action into ``[-1, 1]^2`` by the config's ``polar`` rule
    (``"clamp"`` or ``"wrap"``) before mapping it to a cell; NaN or infinite values raise.
    ``info`` has the episode's ``layout_seed``, ``proposals``, ``used``, ``steps`` (low-level),
    ``coverage``, and after a step the proposed ``target`` canvas cell and ``waste`` (``None``
    when the proposal was used, else ``"off-canvas"``, ``"unseen"``, ``"obstacle"``,
    ``"own-cell"`` or ``"cut-off"``).
    """

    _kind = "global"

    def __init__(self, *, held_out_layouts: bool = False, render_mode: str | None = None,
                 **config: Any) -> None:
        super().__init__(config, held_out_layouts=held_out_layouts, render_mode=render_mode)
        self.r_max = float(config.get("r_max", 19.0))

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2,):
            raise ValueError(f"the global task's action is (u, v), shape (2,), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"the action must be finite, got {a.tolist()}")
        return self._finish(self._core.step(0, np.ascontiguousarray(a)))

    def propose(self, target: tuple[int, int]):
        """Proposes canvas cell ``target`` directly (as the protocol's nearest-frontier and
        frontier-selection proposers do); returns what ``step`` returns."""
        x, y = (operator.index(v) for v in target)
        if not (-(2**31) <= x < 2**31 and -(2**31) <= y < 2**31):
            raise ValueError(f"target {target!r} is not a canvas cell")
        return self._finish(self._core.propose(x, y))

    def nearest_frontier_target(self) -> tuple[int, int] | None:
        """The canvas cell DESIGN.md's nearest-frontier proposer proposes now (the target of the
        nearest frontier cluster, the agent's own cell skipped), or ``None`` when no frontier is
        left (the protocol then proposes the agent's own cell, a wasted proposal)."""
        return self._core.nearest_frontier_target()

    def agent(self) -> tuple[int, int, int]:
        """The agent's canvas pose ``(x, y, heading)``."""
        return self._core.agent()

    def polar_target(self, action) -> tuple[int, int]:
        """The canvas cell ``action`` would propose now (nothing is proposed)."""
        u, v = (float(x) for x in np.asarray(action, dtype=np.float32).reshape(2))
        return self._core.polar_target(u, v)

    def polar_action(self, target: tuple[int, int]) -> np.ndarray | None:
        """A polar action ``(u, v)`` in ``[-1, 1]^2`` that proposes canvas cell ``target``, or
        ``None`` when no polar action does (farther than ``r_max``, or the own cell)."""
        x, y, d = self._core.agent()
        fx, fy = _DIR_VEC[d]
        rx, ry = -fy, fx
        dx, dy = target[0] - x, target[1] - y
        a, b = dx * fx + dy * fy, dx * rx + dy * ry
        r = math.hypot(a, b)
        if r == 0 or r > self.r_max:
            return None
        uv = np.array([2.0 * r / self.r_max - 1.0, math.atan2(b, a) / math.pi], dtype=np.float32)
        uv = np.clip(uv, -1.0, 1.0)
        if tuple(self._core.polar_target(float(uv[0]), float(uv[1]))) != tuple(target):
            return None
        return uv

    def nearest_frontier_action(self) -> np.ndarray | None:
        """The polar action that proposes :meth:`nearest_frontier_target`, or ``None`` (no
        frontier left, or its target is farther than ``r_max``: use :meth:`propose`)."""
        t = self.nearest_frontier_target()
        return None if t is None else self.polar_action(t)


class FrontierTaskEnv(_TaskEnv):
    """The frontier-selection task (see the module docs); ``Discrete(max_candidates)``.

    A masked-out action raises ``ValueError``. ``info`` has ``action_mask``, ``candidates``,
    ``decisions``, ``steps`` (low-level), ``coverage``, ``stuck`` and ``layout_seed``.
    """

    _kind = "frontier"

    def __init__(self, *, held_out_layouts: bool = False, render_mode: str | None = None,
                 **config: Any) -> None:
        super().__init__(config, held_out_layouts=held_out_layouts, render_mode=render_mode)

    def action_masks(self) -> np.ndarray:
        """The current decision's allowed actions (bool, ``max_candidates``), for
        sb3-contrib's ``MaskablePPO``."""
        if not self._ready:
            raise gym.error.ResetNeeded("action_masks() before reset()")
        return self._mask.copy()


class LocalTaskEnv(_TaskEnv):
    """The local navigation task on expert submaps (see the module docs); ``Discrete(3)``.

    Building it runs the expert (``data.episodes`` nearest-frontier episodes) to collect the
    submaps, or reads them from ``data.dir``. ``info`` has ``known_cells``, ``optimal``,
    ``actions``, ``success`` and ``spl`` of the episode so far.
    """

    _kind = "local"

    def __init__(self, *, data: dict[str, Any] | None = None,
                 curriculum: dict[str, Any] | None = None, render_mode: str | None = None,
                 **task: Any) -> None:
        config = {"task": task, "data": dict(data or {}), "curriculum": dict(curriculum or {})}
        super().__init__(config, render_mode=render_mode)

    @property
    def num_submaps(self) -> int:
        """Submaps the episodes are drawn from."""
        return self._core.num_submaps()

    def oracle_actions(self) -> np.ndarray:
        """Every action (left, right, forward) that starts a shortest way to the goal."""
        return np.array(self._core.oracle_actions(), dtype=bool)


class TaskVectorEnv(VectorEnv):
    """``num_envs`` copies of one task stepped together in Rust, with the trainers' seeding.

    ``reset(seed=S)`` starts env ``i``'s ``k``-th episode as the Rust trainers' vector env does
    (``EpisodeIndex { seed: S, env: i, episode: k, num_envs: N }``: training layout seed
    ``(S + i + k N) mod 90000``, held-out layouts skipped; from 90000 the protocol's
    ``(i + k N)``-th seed). Autoreset is ``SAME_STEP``: an ended episode's env starts its next
    episode in the same step and returns its first observation; the last observation of the
    ended one is in ``info["final_obs"]`` (rows where ``info["_final_obs"]``), as the trainers'
    PPO bootstraps time-outs from it. The frontier task adds ``info["action_mask"]`` (and
    ``final_action_mask``) and :meth:`action_masks`.

    The arrays returned are owned by the env and overwritten by the next call (pass
    ``copy=True`` for fresh ones). Keyword arguments are the single env's.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}
    _kind = ""

    def __init__(self, *, num_envs: int, num_threads: int = 1, copy: bool = False,
                 held_out_layouts: bool = False, render_mode: str | None = None,
                 **config: Any) -> None:
        if self._kind == "local":
            config = {"task": {k: v for k, v in config.items() if k not in ("data", "curriculum")},
                      "data": dict(config.get("data") or {}),
                      "curriculum": dict(config.get("curriculum") or {})}
        self._core = CoreTaskVec(self._kind, _config_json(self._kind, config),
                                 num_envs=operator.index(num_envs),
                                 held_out_layouts=bool(held_out_layouts),
                                 num_threads=operator.index(num_threads))
        self.num_envs = self._core.num_envs
        spec = self._core.spec()
        self.single_observation_space = _observation_space(spec)
        self.single_action_space = _action_space(spec)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._discrete = spec[4] is not None
        self._masked = spec[5] > 0
        (self._obs, self._mask, self._reward, self._term, self._trunc, self._ended,
         self._final_obs, self._final_mask) = self._core.buffers()
        self._copy = bool(copy)
        self._seeded = False
        self.render_mode = render_mode  # accepted, not used: the tasks do not render

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self._copy else a

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """``(obs, info)``; one int seed for all envs (the trainers' rule), or ``None`` to start
        each env's next episode (a random training seed on the first reset)."""
        if isinstance(seed, (list, tuple)):
            raise ValueError("give one int seed: env i's episodes follow from it (see the docs)")
        seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = _first_seed()
        self._core.reset(seed)
        self._seeded = True
        info: dict[str, Any] = {}
        if self._masked:
            info["action_mask"] = self._out(self._mask)
        return self._out(self._obs), info

    def step(self, actions):
        if not self._seeded:
            raise gym.error.ResetNeeded("step() before reset()")
        if self._discrete:
            a = np.asarray(actions)
            if a.shape != (self.num_envs,):
                raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
            if not np.issubdtype(a.dtype, np.integer):
                raise TypeError(f"actions must be integers, got dtype {a.dtype}")
            self._core.step(discrete=np.ascontiguousarray(a, dtype=np.int64))
        else:
            a = np.asarray(actions, dtype=np.float32)
            if a.shape != (self.num_envs, 2):
                raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
            self._core.step(continuous=np.ascontiguousarray(a))
        info: dict[str, Any] = {"final_obs": self._out(self._final_obs),
                                "_final_obs": self._out(self._ended)}
        if self._masked:
            info["action_mask"] = self._out(self._mask)
            info["final_action_mask"] = self._out(self._final_mask)
        return (self._out(self._obs), self._out(self._reward), self._out(self._term),
                self._out(self._trunc), info)

    def action_masks(self) -> np.ndarray:
        """``(num_envs, max_candidates)`` allowed actions (frontier task)."""
        if not self._masked:
            raise AttributeError("only the frontier task has action masks")
        return self._out(self._mask)

    def close_extras(self, **kwargs: Any) -> None:
        self._core.close()


class GlobalTaskVectorEnv(TaskVectorEnv):
    """:class:`TaskVectorEnv` of the global task (``gymnasium.make_vec`` of GlobalTask-v0)."""

    _kind = "global"


class FrontierTaskVectorEnv(TaskVectorEnv):
    """:class:`TaskVectorEnv` of the frontier task."""

    _kind = "frontier"


class LocalTaskVectorEnv(TaskVectorEnv):
    """:class:`TaskVectorEnv` of the local task (curriculum over the envs, as ``train local``)."""

    _kind = "local"


#: Registered task ids (under the ``frontier_nav/`` namespace) and their classes.
TASK_IDS = {
    "GlobalTask-v0": ("frontier_nav.tasks:GlobalTaskEnv", "frontier_nav.tasks:GlobalTaskVectorEnv"),
    "FrontierTask-v0": ("frontier_nav.tasks:FrontierTaskEnv",
                        "frontier_nav.tasks:FrontierTaskVectorEnv"),
    "LocalTask-v0": ("frontier_nav.tasks:LocalTaskEnv", "frontier_nav.tasks:LocalTaskVectorEnv"),
}
