"""SB3 PPO on the paper's global proposal task (frontier_nav/GlobalTask-v0), evaluated under the
paper's protocol (20,000 proposals on seeds from 100000) against the random polar proposer.

    pip install ./python stable-baselines3 torch
    python python/examples/sb3_global.py --timesteps 300000

Prints one JSON object per line: training progress, then the protocol's results for the trained
policy (sampled and deterministic) and for a seeded uniform random proposer.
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

import frontier_nav  # noqa: F401  (registers frontier_nav/GlobalTask-v0)
from frontier_nav import protocol


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--timesteps", type=int, default=300_000, help="proposals to train on")
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--reward", default="sparse", choices=["sparse", "dense"])
    p.add_argument("--frame", default="agent", choices=["world", "agent"])
    p.add_argument("--seed", type=int, default=0, help="training seed (layout seeds below 90000)")
    p.add_argument("--eval-proposals", type=int, default=20_000)
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--save", default=None, help="save the model here")
    p.add_argument("--log-std-init", type=float, default=0.0,
                   help="initial log std of the Gaussian policy (SB3's default 0)")
    p.add_argument("--task", action="append", default=[], metavar="KEY=VALUE",
                   help="another GlobalConfig field, e.g. cells=signed or waste_streak=true")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    config = {"reward": args.reward, "frame": args.frame}
    for kv in args.task:
        k, _, v = kv.partition("=")
        config[k] = {"true": True, "false": False}.get(v, v)

    # make_vec_env seeds env i with seed + i: training layouts from `seed` (below 90000), each
    # env continuing its own episodes, held-out layouts skipped (the trainers' rule).
    venv = make_vec_env("frontier_nav/GlobalTask-v0", n_envs=args.n_envs, seed=args.seed,
                        env_kwargs=config)
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, n_epochs=10, gamma=0.99,
                learning_rate=3e-4, ent_coef=0.0, seed=args.seed, verbose=0, device="cpu",
                policy_kwargs={"log_std_init": args.log_std_init})
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    train_s = time.perf_counter() - t0
    print(json.dumps({"trained_proposals": model.num_timesteps, "train_seconds": round(train_s, 1),
                      "proposals_per_second": round(model.num_timesteps / train_s),
                      **config}), flush=True)
    if args.save:
        model.save(args.save)

    def policy(deterministic: bool):
        return lambda env, obs: model.predict(obs, deterministic=deterministic)[0]

    torch.manual_seed(args.seed)  # the sampled mode's draws
    for mode, pol in [("sampled", policy(False)), ("deterministic", policy(True)),
                      ("random", protocol.random_proposer(args.seed))]:
        t0 = time.perf_counter()
        out = protocol.evaluate(pol, proposals=args.eval_proposals, seed=100_000, **config)
        out.pop("episodes")
        print(json.dumps({"policy": "ppo" if mode != "random" else "random", "mode": mode,
                          **{k: round(v, 3) if isinstance(v, float) else v
                             for k, v in out.items()},
                          "eval_seconds": round(time.perf_counter() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
