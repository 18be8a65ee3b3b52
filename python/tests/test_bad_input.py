"""Bad input from Python raises an exception with a clear message, never a crash.

Every case runs in this interpreter: if one took the process down, the suite would not finish.
"""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import NameNotFound, ResetNeeded

import frontier_nav
from frontier_nav._frontier_nav import CoreEnv, CoreVecEnv


def native(n=4, **kw):
    return gym.make_vec("frontier_nav/MiniGrid-FourRooms-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)


@pytest.mark.parametrize(
    "layout, needle",
    [
        ("MiniGrid-Foo-v0", "unknown environment"),
        ("FourRooms", "not of the form"),
        ("MiniGrid-Empty-3x4-v0", "width and height must be equal"),
        ("FrontierNav-Floorplan-v0:foo=1", "unknown key `foo`"),
        ("FrontierNav-Maze-31x31-v0:braid=2", "`braid`"),
        ("MiniGrid-Empty-Random-3x3-v0", "size must be in 4..=1024"),
    ],
)
def test_unknown_or_malformed_ids(layout, needle):
    for make in (
        lambda: frontier_nav.make(layout),
        lambda: gym.make("frontier_nav/Layout-v0", layout=layout),
        lambda: gym.make_vec("frontier_nav/Layout-v0", num_envs=2, vectorization_mode="vector_entry_point", layout=layout),
    ):
        with pytest.raises(ValueError) as e:
            make()
        assert layout in str(e.value) and needle in str(e.value), str(e.value)


def test_unregistered_gymnasium_id():
    with pytest.raises(NameNotFound):
        gym.make("frontier_nav/MiniGrid-Nope-v0")


@pytest.mark.parametrize(
    "text, needle",
    [
        ("#####\n#..G#\n#####\n", "agent"),
        ("#####\n#>.G#\n####\n", ":3: row has 4 cells"),
        ("#####\n#>.X#\n#####\n", ":2: unknown character 'X' at column 4"),
        ("", "no grid rows"),
        ("legend 1 = dragon\n#####\n#>1G#\n#####\n", "dragon"),
    ],
)
def test_bad_text_maps(text, needle):
    with pytest.raises(ValueError) as e:
        frontier_nav.make_text_map(text)
    assert needle in str(e.value), str(e.value)


def test_layout_and_text_are_exclusive():
    with pytest.raises(ValueError, match="exactly one"):
        frontier_nav.FrontierNavEnv()
    with pytest.raises(ValueError, match="exactly one"):
        frontier_nav.FrontierNavEnv("MiniGrid-FourRooms-v0", text="#####\n#>.G#\n#####\n")
    with pytest.raises(ValueError, match="exactly one"):
        CoreEnv(None)


@pytest.mark.parametrize(
    "kwargs, exc, needle",
    [
        ({"agent_view_size": 4}, ValueError, "must be odd"),
        ({"agent_view_size": 33}, ValueError, "must be odd"),
        ({"max_steps": 0}, ValueError, "max_steps"),
        ({"max_steps": -1}, ValueError, "max_steps must be in 1..="),
        ({"max_steps": 2**40}, ValueError, "max_steps must be in 1..="),
        ({"max_steps": 1.5}, TypeError, "max_steps must be an integer"),
        ({"agent_view_size": -7}, ValueError, "agent_view_size must be in"),
        ({"render_mode": "human"}, ValueError, "render_mode"),
        ({"mission": "héllo"}, ValueError, "characters outside"),
        ({"tile_size": 0}, None, None),
    ],
)
def test_bad_constructor_kwargs(kwargs, exc, needle):
    if exc is None:  # tile_size 0 fails at render time
        env = frontier_nav.make("MiniGrid-FourRooms-v0", render_mode="rgb_array", **kwargs)
        env.reset(seed=0)
        with pytest.raises(ValueError, match="tile"):
            env.render()
        return
    with pytest.raises(exc, match=needle):
        frontier_nav.make("MiniGrid-FourRooms-v0", **kwargs)


@pytest.mark.parametrize("action", [7, -1, 100, 2**40])
def test_single_action_out_of_range(action):
    env = frontier_nav.make("MiniGrid-FourRooms-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not a MiniGrid action"):
        env.step(action)
    assert env.step_count == 0, "a refused action does not count as a step"


@pytest.mark.parametrize("action", [2.0, "2", None, np.array([1, 2]), np.float32(1)])
def test_single_action_of_wrong_type(action):
    env = gym.make("frontier_nav/MiniGrid-FourRooms-v0")
    env.reset(seed=0)
    with pytest.raises(TypeError, match="action must be an integer"):
        env.unwrapped.step(action)


def test_numpy_integer_actions_are_fine():
    env = frontier_nav.make("MiniGrid-FourRooms-v0")
    env.reset(seed=0)
    for a in (np.int64(2), np.uint8(1), np.array(0)):
        env.step(a)
    assert env.step_count == 3


@pytest.mark.parametrize("seed, exc", [(-1, ValueError), (2**64, ValueError), (1.5, TypeError), ("1", TypeError)])
def test_bad_seeds(seed, exc):
    with pytest.raises(exc, match="seed"):
        frontier_nav.make("MiniGrid-FourRooms-v0").reset(seed=seed)
    with pytest.raises(exc, match="seed"):
        native().reset(seed=seed)


def test_step_before_reset_and_after_close():
    with pytest.raises(ResetNeeded):
        gym.make("frontier_nav/MiniGrid-FourRooms-v0").step(0)
    raw = frontier_nav.make("MiniGrid-FourRooms-v0")
    with pytest.raises(RuntimeError, match="before reset"):
        raw.step(0)
    with pytest.raises(RuntimeError, match="before reset"):
        frontier_nav.make("MiniGrid-FourRooms-v0", render_mode="rgb_array").render()
    raw.reset(seed=0)
    raw.close()
    for call in (lambda: raw.step(0), lambda: raw.reset(seed=0)):
        with pytest.raises(RuntimeError, match="closed"):
            call()
    v = native()
    with pytest.raises(RuntimeError, match="before reset"):
        v.step(np.zeros(4, dtype=np.int64))
    v.reset(seed=0)
    v.close()
    for call in (lambda: v.step(np.zeros(4, dtype=np.int64)), lambda: v.reset(seed=0)):
        with pytest.raises(RuntimeError, match="closed"):
            call()


@pytest.mark.parametrize(
    "actions, exc, needle",
    [
        (np.zeros(3, dtype=np.int64), ValueError, r"shape \(4,\)"),
        (np.zeros((4, 1), dtype=np.int64), ValueError, r"shape \(4,\)"),
        (np.zeros(5, dtype=np.int64), ValueError, r"shape \(4,\)"),
        (np.zeros(4, dtype=np.float32), TypeError, "integers"),
        (np.array(["a"] * 4), TypeError, "integers"),
        (np.array([0, 1, 7, 2]), ValueError, "env 2: action 7"),
        (np.array([0, -3, 1, 2]), ValueError, "env 1: action -3"),
        (3, ValueError, r"shape \(4,\)"),
    ],
)
def test_vector_bad_actions_leave_envs_untouched(actions, exc, needle):
    v = native(copy=True)
    before, _ = v.reset(seed=11)
    with pytest.raises(exc, match=needle):
        v.step(actions)
    # No env moved: stepping both from here gives the same as a fresh copy.
    w = native(copy=True)
    w.reset(seed=11)
    a = np.array([2, 2, 2, 2])
    assert np.array_equal(v.step(a)[0]["image"], w.step(a)[0]["image"])


def test_core_vector_env_checks_itself():
    """The compiled core refuses bad input on its own (for code that skips the wrapper)."""
    with pytest.raises(ValueError, match="num_envs"):
        CoreVecEnv("MiniGrid-FourRooms-v0", num_envs=0)
    with pytest.raises(ValueError, match="num_threads"):
        CoreVecEnv("MiniGrid-FourRooms-v0", num_envs=2, num_threads=0)
    core = CoreVecEnv("MiniGrid-FourRooms-v0", num_envs=2)
    with pytest.raises(ValueError, match="one seed per env"):
        core.reset([1])
    with pytest.raises(ValueError, match="first reset"):
        core.reset([None, None])
    core.reset([1, 2])
    with pytest.raises(TypeError):
        core.step(np.zeros(2, dtype=np.int32))
    with pytest.raises(ValueError, match="shape"):
        core.step(np.zeros(3, dtype=np.int64))
    core.step(np.zeros(2, dtype=np.int64)[::1])
    with pytest.raises(RuntimeError, match="contiguous"):
        core.step(np.zeros(4, dtype=np.int64)[::2])
    with pytest.raises(ValueError, match="first reset"):
        CoreEnv("MiniGrid-FourRooms-v0").reset(None)


def test_vector_reset_seed_lists_and_options():
    v = native()
    with pytest.raises(ValueError, match="one per env"):
        v.reset(seed=[1, 2])
    v.reset(seed=[1, 2, None, 4])  # None on a first reset draws a fresh seed
    with pytest.raises(NotImplementedError, match="reset_mask"):
        v.reset(options={"reset_mask": np.ones(4, dtype=bool)})
    with pytest.raises(ValueError, match="render"):
        native(render_mode="rgb_array")
    for bad, exc in ((0, ValueError), (-2, ValueError), (2.0, TypeError)):
        with pytest.raises(exc, match="num_envs"):
            native(n=bad)
    with pytest.raises(ValueError, match="num_threads"):
        native(num_threads=0)
