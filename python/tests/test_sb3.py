"""SB3 smoke runs on the exploration tasks (skipped without stable-baselines3, as in CI, which
does not install torch): SB3's own env checker, PPO on the global task for a few thousand
proposals, MaskablePPO on the frontier task."""

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402

import frontier_nav  # noqa: E402,F401
from frontier_nav import protocol  # noqa: E402
from frontier_nav.tasks import FrontierTaskEnv, GlobalTaskEnv, LocalTaskEnv  # noqa: E402


def test_sb3_env_checker_accepts_the_tasks():
    for env in (GlobalTaskEnv(frame="agent", reward="dense"), FrontierTaskEnv(),
                LocalTaskEnv(data={"episodes": 4})):
        check_env(env, warn=True)


def test_ppo_smoke_on_the_global_task():
    import torch

    torch.set_num_threads(1)
    venv = make_vec_env("frontier_nav/GlobalTask-v0", n_envs=2, seed=0,
                        env_kwargs={"frame": "agent"})
    model = sb3.PPO("MlpPolicy", venv, n_steps=256, batch_size=128, n_epochs=2, seed=0,
                    device="cpu")
    model.learn(total_timesteps=3000)
    assert model.num_timesteps >= 3000
    out = protocol.evaluate(lambda env, obs: model.predict(obs, deterministic=False)[0],
                            proposals=300, seed=100_000, frame="agent")
    assert out["proposals"] == 300 and out["proposals_counted"] <= 300


def test_maskable_ppo_smoke_on_the_frontier_task():
    contrib = pytest.importorskip("sb3_contrib")
    import torch

    torch.set_num_threads(1)
    env = gym.make("frontier_nav/FrontierTask-v0", max_candidates=8)
    model = contrib.MaskablePPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1,
                                seed=0, device="cpu")
    model.learn(total_timesteps=512)
    obs, info = env.reset(seed=100_000)
    for _ in range(20):
        a, _ = model.predict(obs, action_masks=env.unwrapped.action_masks(), deterministic=True)
        assert info["action_mask"][int(a)]
        obs, r, te, tr, info = env.step(int(a))
        if te or tr:
            break
    assert np.all(np.isfinite(obs))
