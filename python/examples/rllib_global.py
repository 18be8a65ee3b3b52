"""Ray RLlib PPO on the global proposal task: `register_env` and several env runners (each a
process with its own frontier_nav envs), the recipe for training beyond one process.

    pip install ./python "ray[rllib]" torch
    python python/examples/rllib_global.py --iterations 3 --env-runners 2

Each env runner builds `GlobalTaskEnv(**env_config)`; RLlib seeds the runners' envs from
`--seed`, and seeds below 90000 are training layouts (held-out layouts skipped, as the Rust
trainers do). After training, the policy is evaluated under the paper's protocol in this
process (sampled actions, seeds from 100000).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def make_env(env_config):
    from frontier_nav.tasks import GlobalTaskEnv  # imported in each env runner's process

    return GlobalTaskEnv(**dict(env_config))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument("--env-runners", type=int, default=2)
    p.add_argument("--batch", type=int, default=4000, help="proposals per training iteration")
    p.add_argument("--reward", default="sparse")
    p.add_argument("--frame", default="agent")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-proposals", type=int, default=2000)
    args = p.parse_args()

    import ray
    import torch
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    from frontier_nav import protocol

    env_config = {"reward": args.reward, "frame": args.frame}
    register_env("frontier_nav_global", make_env)
    ray.init(num_cpus=args.env_runners + 1, include_dashboard=False, log_to_driver=False)
    config = (
        PPOConfig()
        .environment("frontier_nav_global", env_config=env_config)
        .env_runners(num_env_runners=args.env_runners, num_envs_per_env_runner=1,
                     num_cpus_per_env_runner=1)
        .training(train_batch_size_per_learner=args.batch, minibatch_size=256, num_epochs=10,
                  lr=3e-4, gamma=0.99)
        .debugging(seed=args.seed)
    )
    algo = config.build_algo()
    t0 = time.perf_counter()
    for i in range(args.iterations):
        r = algo.train()
        er = r.get("env_runners", {})
        print(json.dumps({
            "iteration": i + 1,
            "env_steps": int(er.get("num_env_steps_sampled_lifetime", 0)),
            "episode_return_mean": (round(float(er["episode_return_mean"]), 4)
                                    if "episode_return_mean" in er else None),
            "episodes": int(er.get("num_episodes_lifetime", 0)),
            "seconds": round(time.perf_counter() - t0, 1),
        }), flush=True)

    module = algo.get_module()
    torch.manual_seed(args.seed)

    def sampled(env, obs):
        out = module.forward_inference({"obs": torch.from_numpy(obs[None])})
        logits = out["action_dist_inputs"][0]
        mean, log_std = logits[:2], logits[2:]
        return (mean + log_std.exp() * torch.randn(2)).detach().numpy().astype(np.float32)

    res = protocol.evaluate(sampled, proposals=args.eval_proposals, seed=100_000, **env_config)
    res.pop("episodes")
    rnd = protocol.evaluate(protocol.random_proposer(args.seed), proposals=args.eval_proposals,
                            seed=100_000, **env_config)
    rnd.pop("episodes")
    print(json.dumps({"policy": "rllib-ppo", "mode": "sampled", **res}))
    print(json.dumps({"policy": "random", **rnd}))
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
