"""SB3 PPO on a MiniGrid id through frontier_nav's env (the Rust core behind MiniGrid's API),
with an image-flattening wrapper so that SB3's MlpPolicy reads the observation.

    pip install ./python stable-baselines3 torch
    python python/examples/sb3_minigrid.py --env MiniGrid-Empty-5x5-v0 --timesteps 50000

The same script runs on pip's MiniGrid with `--minigrid` (same observations, rewards and seeds).
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import frontier_nav  # noqa: F401  (registers frontier_nav/<MiniGrid id>)


class FlatImage(gym.ObservationWrapper):
    """MiniGrid's ``{"image", "direction", "mission"}`` as one float32 vector: the 7x7x3 image
    divided by 10 (object, colour and state indices are below 11), then the heading one-hot."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        n = int(np.prod(env.observation_space["image"].shape))
        self.observation_space = gym.spaces.Box(0.0, 1.0, (n + 4,), np.float32)

    def observation(self, obs):
        out = np.zeros(self.observation_space.shape, np.float32)
        img = obs["image"].reshape(-1)
        out[: img.size] = img / 10.0
        out[img.size + int(obs["direction"])] = 1.0
        return out


def mean_return(model, env_id: str, episodes: int, seed: int) -> float:
    env = FlatImage(gym.make(env_id))
    total = 0.0
    obs, _ = env.reset(seed=seed)
    for _ in range(episodes):
        while True:
            a, _ = model.predict(obs, deterministic=True)
            obs, r, te, tr, _ = env.step(int(a))
            total += r
            if te or tr:
                obs, _ = env.reset()
                break
    return total / episodes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="MiniGrid-Empty-5x5-v0")
    p.add_argument("--timesteps", type=int, default=50_000)
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--minigrid", action="store_true", help="pip's MiniGrid instead of ours")
    args = p.parse_args()
    torch.set_num_threads(1)
    if args.minigrid:
        import minigrid  # noqa: F401

        env_id = args.env
    else:
        env_id = f"frontier_nav/{args.env}"
    venv = make_vec_env(env_id, n_envs=args.n_envs, seed=args.seed, wrapper_class=FlatImage)
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=4, learning_rate=2.5e-4,
                ent_coef=0.01, seed=args.seed, verbose=0, device="cpu")
    before = mean_return(model, env_id, 100, 100_000)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    train_s = time.perf_counter() - t0
    after = mean_return(model, env_id, 100, 100_000)
    print(json.dumps({"env": env_id, "timesteps": model.num_timesteps,
                      "train_seconds": round(train_s, 1),
                      "steps_per_second": round(model.num_timesteps / train_s),
                      "mean_return_before": round(before, 3), "mean_return_after": round(after, 3),
                      "eval": "100 episodes from seed 100000, deterministic"}))


if __name__ == "__main__":
    main()
