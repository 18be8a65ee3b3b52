"""The native vector env equals N single envs stepped one by one (ours and MiniGrid's)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

import frontier_nav
from conftest import actions


def make_native(layout, n, **kwargs):
    return gym.make_vec(
        f"frontier_nav/{layout}", num_envs=n, vectorization_mode="vector_entry_point", **kwargs
    )


def assert_same_step(a, b, what):
    (ao, ar, ate, atr, _), (bo, br, bte, btr, _) = a, b
    assert np.array_equal(ao["image"], bo["image"]), f"{what}: image"
    assert np.array_equal(ao["direction"], bo["direction"]), f"{what}: direction"
    assert tuple(ao["mission"]) == tuple(bo["mission"]), f"{what}: mission"
    assert np.array_equal(ar, br), f"{what}: reward {ar} vs {br}"
    assert np.array_equal(ate, bte), f"{what}: terminated"
    assert np.array_equal(atr, btr), f"{what}: truncated"


def run_against(reference: VectorEnv, native: VectorEnv, seed: int, steps: int) -> int:
    """Lockstep comparison; returns how many episode ends were seen."""
    ends = 0
    ro, _ = reference.reset(seed=seed)
    no, _ = native.reset(seed=seed)
    assert np.array_equal(ro["image"], no["image"]) and np.array_equal(ro["direction"], no["direction"])
    for t, a in enumerate(actions(seed, steps, (native.num_envs,))):
        r = reference.step(a)
        n = native.step(a)
        assert_same_step(r, n, f"step {t}")
        ends += int(np.sum(r[2] | r[3]))
        if t == steps // 2:
            # A seedless reset mid-run continues every env's generator, in both.
            ro, _ = reference.reset()
            no, _ = native.reset()
            assert np.array_equal(ro["image"], no["image"]), "seedless reset"
    return ends


@pytest.mark.parametrize("layout", ["MiniGrid-FourRooms-v0", "MiniGrid-Empty-Random-5x5-v0"])
def test_native_equals_sync_vector_env_of_our_single_envs(layout):
    n = 8
    ref = gym.make_vec(f"frontier_nav/{layout}", num_envs=n, vectorization_mode="sync")
    ends = run_against(ref, make_native(layout, n), seed=123, steps=700)
    assert ends >= 2 * n, "autoresets must have happened"


@pytest.mark.parametrize("layout", ["MiniGrid-FourRooms-v0", "MiniGrid-DoorKey-5x5-v0", "MiniGrid-MultiRoom-N2-S4-v0"])
def test_native_equals_sync_vector_env_of_minigrid(minigrid, layout):
    n = 6
    ref = SyncVectorEnv([lambda: gym.make(layout) for _ in range(n)])
    ends = run_against(ref, make_native(layout, n), seed=7, steps=600)
    assert ends >= n


def test_threads_change_nothing():
    """A rayon pool of 2 threads steps the same trajectories as one thread."""
    n = 100
    one = make_native("MiniGrid-FourRooms-v0", n, num_threads=1, copy=True)
    two = make_native("MiniGrid-FourRooms-v0", n, num_threads=2, copy=True)
    assert (one.unwrapped.num_threads, two.unwrapped.num_threads) == (1, 2)
    run_against(one, two, seed=99, steps=300)


def test_is_a_gymnasium_vector_env_with_minigrid_spaces():
    env = make_native("MiniGrid-FourRooms-v0", 4)
    assert isinstance(env.unwrapped, VectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    single = gym.make("frontier_nav/MiniGrid-FourRooms-v0")
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    assert obs["image"].shape == (4, 7, 7, 3) and obs["image"].dtype == np.uint8
    assert obs["direction"].dtype == np.int64
    obs, r, te, tr, info = env.step(env.action_space.sample())
    assert obs in env.observation_space
    assert r.dtype == np.float64 and te.dtype == np.bool_ and tr.dtype == np.bool_


def test_owned_buffers_are_reused_unless_copy():
    env = make_native("MiniGrid-FourRooms-v0", 3)
    o1, _ = env.reset(seed=0)
    o2, r2, *_ = env.step(np.zeros(3, dtype=np.int64))
    assert o1["image"] is o2["image"], "owned arrays, overwritten in place"
    c = make_native("MiniGrid-FourRooms-v0", 3, copy=True)
    c1, _ = c.reset(seed=0)
    c2, *_ = c.step(np.zeros(3, dtype=np.int64))
    assert c1["image"] is not c2["image"]
    assert np.array_equal(c2["image"], o2["image"])


def test_any_integer_dtype_and_lists_are_accepted():
    a = make_native("MiniGrid-FourRooms-v0", 4)
    b = make_native("MiniGrid-FourRooms-v0", 4, copy=True)
    a.reset(seed=5)
    b.reset(seed=5)
    for acts in ([2, 2, 1, 0], np.array([2, 0, 2, 2], dtype=np.uint8), np.array([1, 2, 3, 4], dtype=np.int32)):
        x = a.step(acts)
        y = b.step(np.asarray(acts, dtype=np.int64))
        assert_same_step(x, y, str(acts))


def test_text_map_vector_env():
    text = "#####\n#>.G#\n#####\n"
    env = gym.make_vec("frontier_nav/TextMap-v0", num_envs=2, vectorization_mode="vector_entry_point", text=text)
    env.reset(seed=0)
    _, r, te, _, _ = env.step(np.array([2, 2]))
    assert not te.any()
    _, r, te, _, _ = env.step(np.array([2, 0]))
    assert te.tolist() == [True, False] and r[0] > 0.9 and r[1] == 0.0
    obs, r, te, _, _ = env.step(np.array([0, 0]))
    assert r.tolist() == [0.0, 0.0] and not te.any(), "NEXT_STEP: the reset step"
