"""Side by side with pip's MiniGrid 3.2.0: same seeds, same random actions, same everything.

For every MiniGrid family this package builds, at least 10,000 uniformly random steps in
total over its registered ids; each step compares the observation (image, direction,
mission), reward, terminated and truncated exactly. Episodes that end are reset alternately
with the next seed and without a seed (MiniGrid then draws the next layout from the generator
it kept), so both reset paths are compared; after every reset the full grid and the agent's
pose are compared too.
"""

import gymnasium as gym
import numpy as np
import pytest

import frontier_nav
from conftest import FAMILIES, actions

STEPS_PER_FAMILY = 10_000


def run_side_by_side(layout: str, seed: int, steps: int, **kwargs) -> int:
    """Steps MiniGrid's and our env in lockstep; returns the number of episodes seen."""
    ref = gym.make(layout, **kwargs).unwrapped
    ours = frontier_nav.make(layout, **kwargs)
    episodes = 0
    where = f"{layout} seed {seed}"

    def compare_reset(ro, oo, what):
        assert np.array_equal(ro["image"], oo["image"]), f"{what}: reset image"
        assert ro["direction"] == oo["direction"], f"{what}: reset direction"
        assert ro["mission"] == oo["mission"], f"{what}: mission"
        assert tuple(ref.agent_pos) == ours.agent_pos, f"{what}: agent_pos"
        assert np.array_equal(ref.grid.encode(), ours.grid_encoding()), f"{what}: grid"

    ro, _ = ref.reset(seed=seed)
    oo, _ = ours.reset(seed=seed)
    compare_reset(ro, oo, f"{where} first reset")
    for t, a in enumerate(actions(seed, steps)):
        a = int(a)
        ro, rr, rte, rtr, _ = ref.step(a)
        oo, orr, ote, otr, _ = ours.step(a)
        what = f"{where} episode {episodes} step {t} action {a}"
        assert np.array_equal(ro["image"], oo["image"]), f"{what}: image"
        assert oo["image"].dtype == np.uint8 and oo["image"].shape == ro["image"].shape
        assert ro["direction"] == oo["direction"], f"{what}: direction"
        assert ro["mission"] == oo["mission"], f"{what}: mission"
        assert float(rr) == orr, f"{what}: reward {rr} vs {orr}"
        assert (bool(rte), bool(rtr)) == (ote, otr), f"{what}: terminated/truncated"
        if rte or rtr:
            episodes += 1
            if episodes % 2:
                ro, _ = ref.reset()
                oo, _ = ours.reset()
            else:
                s = seed + 1000 + episodes
                ro, _ = ref.reset(seed=s)
                oo, _ = ours.reset(seed=s)
            compare_reset(ro, oo, f"{where} reset after episode {episodes}")
    return episodes


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_family_matches_minigrid_over_10000_random_steps(minigrid, family):
    ids = FAMILIES[family]
    assert ids, family
    per_id = -(-STEPS_PER_FAMILY // len(ids))
    episodes = 0
    for k, layout in enumerate(ids):
        episodes += run_side_by_side(layout, seed=100_000 + 17 * k, steps=per_id)
    assert per_id * len(ids) >= STEPS_PER_FAMILY
    # Random actions end episodes by truncation at least; resets must have been compared.
    assert episodes >= len(ids), f"{family}: only {episodes} episodes"


def test_minigrid_kwargs_match(minigrid):
    """MiniGrid's constructor kwargs mean the same here (view size, step limit, see-through)."""
    run_side_by_side("MiniGrid-FourRooms-v0", 7, 1500, agent_view_size=5, max_steps=37)
    run_side_by_side("MiniGrid-FourRooms-v0", 8, 1500, agent_view_size=9, see_through_walls=True)
    run_side_by_side("MiniGrid-DoorKey-8x8-v0", 9, 1500, agent_view_size=3)


def test_a_difference_is_caught(minigrid):
    """The comparison can fail: a different step limit on one side is found."""
    ref = gym.make("MiniGrid-FourRooms-v0").unwrapped
    ours = frontier_nav.make("MiniGrid-FourRooms-v0", max_steps=99)
    ref.reset(seed=1)
    ours.reset(seed=1)
    for t in range(100):
        r = ref.step(0)
        o = ours.step(0)
        if (r[2], r[3]) != (o[2], o[3]):
            assert t == 98
            return
    pytest.fail("a step limit of 99 against 100 went unnoticed")


def test_same_seed_same_trajectory_other_seed_other(minigrid):
    def trace(seed):
        env = frontier_nav.make("MiniGrid-FourRooms-v0")
        obs, _ = env.reset(seed=seed)
        out = [obs["image"].tobytes()]
        for a in actions(5, 300):
            obs, r, te, tr, _ = env.step(int(a))
            out.append(obs["image"].tobytes())
            if te or tr:
                obs, _ = env.reset()
        return hash(tuple(out))

    assert trace(3) == trace(3)
    assert trace(3) != trace(4)
