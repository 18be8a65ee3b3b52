"""The paper's evaluation protocol (DESIGN.md, "Paper evaluation protocol") over a Python
proposer of the global task, as ``frontier-nav eval global`` runs it.

Episodes run back to back on consecutive seeds ``S, S + 1, ...`` until ``proposals`` proposals
have been made in total; only the episode still in progress at the budget is dropped; an episode
that hit ``max_proposals`` uncovered counts as not covered. The summary has the CLI's
``eval global --json`` fields.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from frontier_nav.tasks import EVAL_SEED, GlobalTaskEnv

#: A proposer: ``policy(env, obs)`` returns a polar action ``(u, v)``, or the string
#: ``"nearest-frontier"`` to propose the nearest frontier's target.
Policy = Callable[[GlobalTaskEnv, np.ndarray], Any]


def nearest_frontier(env: GlobalTaskEnv, obs: np.ndarray) -> str:
    """DESIGN.md's nearest-frontier proposer."""
    return "nearest-frontier"


def random_proposer(seed: int = 0) -> Policy:
    """Uniform polar actions in ``[-1, 1]^2`` from a seeded generator."""
    rng = np.random.default_rng(seed)
    return lambda env, obs: rng.uniform(-1.0, 1.0, size=2).astype(np.float32)


def evaluate(
    policy: Policy,
    *,
    proposals: int = 20_000,
    seed: int = EVAL_SEED,
    held_out_layouts: bool = False,
    env: GlobalTaskEnv | None = None,
    **config: Any,
) -> dict[str, Any]:
    """Runs the protocol with ``policy`` on a :class:`GlobalTaskEnv` of ``config`` (or on
    ``env``); returns ``episodes_covered``, ``mean_reward``, ``proposals`` (the budget, as the
    CLI reports it), ``proposals_counted`` (made by the counted episodes),
    ``proposals_per_episode_mean``, ``used_per_episode_mean``, ``steps_per_episode_mean`` (means
    over covered episodes) and ``episodes`` (seed, covered, proposals, used, steps each)."""
    if proposals < 1:
        raise ValueError(f"proposals must be at least 1, got {proposals}")
    if env is None:
        env = GlobalTaskEnv(held_out_layouts=held_out_layouts, **config)
    max_proposals = int(env.config.get("max_proposals", 1000))
    obs, info = env.reset(seed=seed)
    total, counted = 0, []
    while True:
        choice = policy(env, obs)
        if isinstance(choice, str) and choice == "nearest-frontier":
            t = env.nearest_frontier_target()
            if t is None:
                x, y, _ = env.agent()
                t = (x, y)
            obs, _, terminated, truncated, info = env.propose(t)
        else:
            obs, _, terminated, truncated, info = env.step(choice)
        p = info["proposals"]
        if terminated or truncated:
            if total + p > proposals:
                break
            counted.append({"seed": info["layout_seed"], "covered": bool(terminated),
                            "proposals": p, "used": info["used"], "steps": info["steps"]})
            total += p
            if total == proposals:
                break
            obs, info = env.reset()
        elif total + p >= proposals:
            break
    covered = [e for e in counted if e["covered"]]

    def mean(f):
        return float(np.mean([f(e) for e in covered])) if covered else 0.0

    return {
        "proposals": proposals,
        "proposals_counted": total,
        "episodes_covered": len(covered),
        "mean_reward": mean(lambda e: 1.0 - 0.9 * e["proposals"] / max_proposals),
        "proposals_per_episode_mean": mean(lambda e: e["proposals"]),
        "used_per_episode_mean": mean(lambda e: e["used"]),
        "steps_per_episode_mean": mean(lambda e: e["steps"]),
        "episodes": counted,
    }
