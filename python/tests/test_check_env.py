"""gymnasium's env checker on every registered id, and the MiniGrid-shaped interface."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import frontier_nav

# Every registered world id but the two generic ones, which need a kwarg (checked below); the
# exploration tasks (which do not render) are checked in test_tasks.py.
TASKS = tuple(f"/{t}" for t in frontier_nav.tasks.TASK_IDS)
CHECKED = [i for i in frontier_nav.registered_ids()
           if not i.endswith(("/Layout-v0", "/TextMap-v0") + TASKS)]


@pytest.mark.parametrize("gid", CHECKED)
def test_check_env_passes(gid):
    env = gym.make(gid, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


def test_check_env_on_generic_ids():
    check_env(gym.make("frontier_nav/Layout-v0", layout="FrontierNav-Maze-v0:width=41,braid=0.2").unwrapped)
    check_env(gym.make("frontier_nav/TextMap-v0", text="#####\n#>.G#\n#####\n").unwrapped)


def test_every_minigrid_id_is_registered_with_its_spec():
    for layout in frontier_nav.minigrid_ids():
        spec = gym.spec(f"frontier_nav/{layout}")
        assert spec.kwargs == {"layout": layout}
        assert spec.max_episode_steps is None, "the env truncates itself, as MiniGrid's"
        assert spec.vector_entry_point is not None


def test_render_rgb_array_is_the_whole_grid():
    env = gym.make("frontier_nav/MiniGrid-FourRooms-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (19 * 32, 19 * 32, 3) and frame.dtype == np.uint8
    assert frame.std() > 0
    small = gym.make("frontier_nav/MiniGrid-Empty-5x5-v0", render_mode="rgb_array", tile_size=8)
    small.reset(seed=0)
    assert small.render().shape == (40, 40, 3)
    plain = gym.make("frontier_nav/MiniGrid-Empty-5x5-v0")
    plain.reset(seed=0)
    assert plain.render() is None


def test_render_matches_minigrid_frame_size(minigrid):
    ref = gym.make("MiniGrid-DoorKey-8x8-v0", render_mode="rgb_array")
    ours = gym.make("frontier_nav/MiniGrid-DoorKey-8x8-v0", render_mode="rgb_array")
    ref.reset(seed=3)
    ours.reset(seed=3)
    assert ref.render().shape == ours.render().shape


def test_text_maps_and_missions():
    env = frontier_nav.make_text_map("# a map\nmax_steps = 10\n#####\n#>.G#\n#####\n")
    obs, _ = env.reset(seed=0)
    assert obs["mission"] == "reach the goal" and env.max_steps == 10
    env.step(2)
    _, r, te, tr, _ = env.step(2)
    assert te and not tr and r == pytest.approx(1 - 0.9 * 2 / 10)
    assert frontier_nav.make("FrontierNav-Floorplan-32x32-v0").mission == "explore the map"
    assert frontier_nav.make("MiniGrid-DoorKey-5x5-v0", mission="open it").mission == "open it"
