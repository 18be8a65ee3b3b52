"""A CleanRL-style PPO loop (single file, PyTorch) on frontier_nav's native vector env: N
MiniGrid envs stepped in Rust, whose owned numpy buffers go straight into torch tensors.

    pip install ./python torch
    python python/examples/cleanrl_vector.py --env MiniGrid-Empty-8x8-v0 --total-timesteps 200000

The vector env autoresets NEXT_STEP (gymnasium 1.x's default): the step after an episode ends
resets that env, ignores its action and reports reward 0. Those transitions are not real, so
they are masked out of the loss; GAE does not bootstrap across an episode end.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
from torch.distributions import Categorical

import frontier_nav  # noqa: F401

ACTIONS = 3  # left, right, forward: enough for navigation (MiniGrid's 7 include pickup etc.)


def flat(image: np.ndarray, direction: np.ndarray) -> torch.Tensor:
    """(N, 7, 7, 3) uint8 and (N,) headings as (N, 151) float32: image / 10, heading one-hot."""
    n = image.shape[0]
    x = torch.zeros((n, image[0].size + 4), dtype=torch.float32)
    x[:, : image[0].size] = torch.from_numpy(image.reshape(n, -1)).float() / 10.0
    x[torch.arange(n), image[0].size + torch.from_numpy(direction)] = 1.0
    return x


def layer(i: int, o: int, std: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(i, o)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    def __init__(self, obs_dim: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                    layer(64, 1, 1.0))
        self.actor = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                   layer(64, ACTIONS, 0.01))

    def value(self, x):
        return self.critic(x).squeeze(-1)

    def act(self, x, action=None):
        dist = Categorical(logits=self.actor(x))
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action), dist.entropy(), self.value(x)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="MiniGrid-Empty-8x8-v0")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--num-steps", type=int, default=128)
    p.add_argument("--total-timesteps", type=int, default=200_000)
    p.add_argument("--lr", type=float, default=2.5e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--update-epochs", type=int, default=4)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.01)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    n, t_len = args.num_envs, args.num_steps
    envs = gym.make_vec(f"frontier_nav/{args.env}", num_envs=n,
                        vectorization_mode="vector_entry_point")
    obs_np, _ = envs.reset(seed=args.seed)
    next_obs = flat(obs_np["image"], obs_np["direction"])
    obs_dim = next_obs.shape[1]
    agent = Agent(obs_dim)
    opt = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)

    obs = torch.zeros((t_len, n, obs_dim))
    actions = torch.zeros((t_len, n), dtype=torch.long)
    logps = torch.zeros((t_len, n))
    rewards = torch.zeros((t_len, n))
    dones = torch.zeros((t_len, n))
    valid = torch.zeros((t_len, n))
    values = torch.zeros((t_len, n))
    autoreset = torch.zeros(n, dtype=torch.bool)  # this step only resets (NEXT_STEP)
    ep_ret, ep_len = np.zeros(n), np.zeros(n, dtype=int)
    finished: list[float] = []
    step, t0, log = 0, time.perf_counter(), []
    updates = args.total_timesteps // (n * t_len)
    for update in range(updates):
        for t in range(t_len):
            obs[t] = next_obs
            valid[t] = (~autoreset).float()
            with torch.no_grad():
                a, lp, _, v = agent.act(next_obs)
            actions[t], logps[t], values[t] = a, lp, v
            o, r, te, tr, _ = envs.step(a.numpy())
            done = np.logical_or(te, tr)
            rewards[t] = torch.from_numpy(r).float()
            dones[t] = torch.from_numpy(done).float()
            live = ~autoreset.numpy()
            ep_ret[live] += r[live]
            ep_len[live] += 1
            for i in np.flatnonzero(done):
                finished.append(ep_ret[i])
                ep_ret[i], ep_len[i] = 0.0, 0
            autoreset = torch.from_numpy(done.copy())
            next_obs = flat(o["image"], o["direction"])  # copies out of the env's buffers
            step += n
        with torch.no_grad():
            next_v = agent.value(next_obs)
            adv = torch.zeros((t_len, n))
            last = torch.zeros(n)
            for t in reversed(range(t_len)):
                nv = next_v if t == t_len - 1 else values[t + 1]
                nonterm = 1.0 - dones[t]
                delta = rewards[t] + args.gamma * nv * nonterm - values[t]
                last = delta + args.gamma * args.gae_lambda * nonterm * last
                adv[t] = last
            ret = adv + values
        b_obs, b_a, b_lp = obs.reshape(-1, obs_dim), actions.reshape(-1), logps.reshape(-1)
        b_adv, b_ret, b_valid = adv.reshape(-1), ret.reshape(-1), valid.reshape(-1)
        idx = np.arange(n * t_len)
        mb = n * t_len // args.minibatches
        for _ in range(args.update_epochs):
            np.random.default_rng(update).shuffle(idx)
            for s in range(0, n * t_len, mb):
                j = torch.from_numpy(idx[s:s + mb])
                m = b_valid[j]
                k = m.sum().clamp(min=1.0)
                _, lp, ent, v = agent.act(b_obs[j], b_a[j])
                ratio = (lp - b_lp[j]).exp()
                a_mb = b_adv[j]
                a_mb = (a_mb - a_mb[m > 0].mean()) / (a_mb[m > 0].std() + 1e-8)
                pg = torch.max(-a_mb * ratio, -a_mb * ratio.clamp(1 - args.clip, 1 + args.clip))
                loss = ((pg + 0.5 * (v - b_ret[j]) ** 2 - args.ent_coef * ent) * m).sum() / k
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                opt.step()
        if (update + 1) % max(1, updates // 8) == 0 or update == updates - 1:
            recent = finished[-200:]
            line = {"step": step, "episodes": len(finished),
                    "mean_return_last_200": round(float(np.mean(recent)), 3) if recent else None,
                    "sps": round(step / (time.perf_counter() - t0))}
            log.append(line)
            print(json.dumps(line), flush=True)
    envs.close()


if __name__ == "__main__":
    main()
