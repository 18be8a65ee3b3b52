#!/usr/bin/env python3
"""Random-action steps/s through Python: frontier_nav against MiniGrid 3.2.0 and EnvPool 1.2.5.

Measures, in one run on this machine (FourRooms, uniformly random actions, auto-reset):

* single env: ``gymnasium.make("frontier_nav/MiniGrid-FourRooms-v0")`` against
  ``gymnasium.make("MiniGrid-FourRooms-v0")`` (both with gymnasium's default wrappers);
* 256 envs: our native vector env (``make_vec(..., vectorization_mode="vector_entry_point")``,
  1 and 2 threads) against gymnasium's ``SyncVectorEnv`` over MiniGrid (fewer steps: it is slow)
  and ``envpool.make_gymnasium("MiniGrid-FourRooms-v0", num_envs=256, num_threads=2)``.

Prints a table, or with ``--json`` exactly one JSON object on stdout (progress on stderr).
Each row keeps the best of ``--repeats`` timed runs after a warm-up (the machine is shared).
Competitors that are not installed are reported as missing, not faked.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import gymnasium as gym
import numpy as np

import frontier_nav  # noqa: F401  (registers frontier_nav/...)

ID = "MiniGrid-FourRooms-v0"


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def single_env_sps(make, steps: int, seed: int) -> float:
    env = make()
    acts = np.random.default_rng(seed).integers(0, 7, size=steps).tolist()
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in acts:
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
    dt = time.perf_counter() - t0
    env.close()
    return steps / dt


def vector_env_sps(env, batches: int, seed: int) -> float:
    n = env.num_envs
    acts = np.random.default_rng(seed).integers(0, 7, size=(batches, n))
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    dt = time.perf_counter() - t0
    return batches * n / dt


def best(fn, repeats: int) -> float:
    fn()  # warm-up
    return max(fn() for _ in range(repeats))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--steps", type=int, default=200_000, help="single-env steps per run of ours")
    ap.add_argument("--batches", type=int, default=4_000, help="vector steps per run of ours")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=100_000)
    args = ap.parse_args()
    n, r, s = args.num_envs, args.repeats, args.seed
    rows: dict[str, float | None] = {}

    log("frontier_nav single env ...")
    rows["frontier_nav_single"] = best(
        lambda: single_env_sps(lambda: gym.make(f"frontier_nav/{ID}"), args.steps, s), r
    )
    try:
        import minigrid  # noqa: F401

        log("minigrid single env ...")
        rows["minigrid_single"] = best(
            lambda: single_env_sps(lambda: gym.make(ID), max(2_000, args.steps // 40), s), r
        )
    except ImportError:
        rows["minigrid_single"] = None

    for threads in (1, 2):
        log(f"frontier_nav vector env, {n} envs, {threads} thread(s) ...")
        env = gym.make_vec(
            f"frontier_nav/{ID}", num_envs=n, vectorization_mode="vector_entry_point",
            num_threads=threads,
        )
        rows[f"frontier_nav_vector_{threads}t"] = best(lambda: vector_env_sps(env, args.batches, s), r)
        env.close()

    if rows["minigrid_single"] is not None:
        log(f"gymnasium SyncVectorEnv over minigrid, {n} envs ...")
        env = gym.vector.SyncVectorEnv([lambda: gym.make(ID) for _ in range(n)])
        rows["minigrid_sync_vector"] = best(
            lambda: vector_env_sps(env, max(10, args.batches // 200), s), r
        )
        env.close()
    else:
        rows["minigrid_sync_vector"] = None

    try:
        import envpool

        log(f"envpool, {n} envs, 2 threads ...")
        env = envpool.make_gymnasium(ID, num_envs=n, num_threads=2, seed=s)
        rows["envpool_2t"] = best(lambda: vector_env_sps(env, max(100, args.batches // 10), s), r)
        env.close()
    except ImportError:
        rows["envpool_2t"] = None

    ours_vec = max(rows["frontier_nav_vector_1t"], rows["frontier_nav_vector_2t"])
    ratios = {
        "single_vs_minigrid": rows["frontier_nav_single"] / rows["minigrid_single"]
        if rows["minigrid_single"] else None,
        "vector_vs_envpool": ours_vec / rows["envpool_2t"] if rows["envpool_2t"] else None,
        "vector_vs_sync_minigrid": ours_vec / rows["minigrid_sync_vector"]
        if rows["minigrid_sync_vector"] else None,
    }
    out = {
        "env_id": ID,
        "num_envs": n,
        "steps_per_second": {k: (round(v) if v else None) for k, v in rows.items()},
        "ratios": {k: (round(v, 1) if v else None) for k, v in ratios.items()},
        "versions": versions(),
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(table(out))
    return 0


def versions() -> dict[str, str | None]:
    out = {"frontier_nav": frontier_nav.__version__, "gymnasium": gym.__version__, "numpy": np.__version__}
    for name in ("minigrid", "envpool"):
        try:
            out[name] = __import__(name).__version__
        except ImportError:
            out[name] = None
    return out


def table(out: dict) -> str:
    n = out["num_envs"]
    labels = {
        "frontier_nav_single": "frontier_nav, 1 env (gymnasium.make)",
        "minigrid_single": "MiniGrid 3.2.0, 1 env (gymnasium.make)",
        "frontier_nav_vector_1t": f"frontier_nav vector env, {n} envs, 1 thread",
        "frontier_nav_vector_2t": f"frontier_nav vector env, {n} envs, 2 threads",
        "minigrid_sync_vector": f"SyncVectorEnv over MiniGrid, {n} envs",
        "envpool_2t": f"EnvPool 1.2.5, {n} envs, 2 threads",
    }
    lines = [f"{out['env_id']}, uniformly random actions", "", f"| {'what':<46} | {'steps/s':>12} |",
             f"|{'-' * 48}|{'-' * 14}:|"]
    for k, label in labels.items():
        v = out["steps_per_second"][k]
        lines.append(f"| {label:<46} | {v:>12,} |" if v else f"| {label:<46} | {'not installed':>12} |")
    lines.append("")
    for k, v in out["ratios"].items():
        lines.append(f"{k}: {v}x" if v else f"{k}: n/a")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
