"""The exploration tasks as gymnasium envs (``frontier_nav.tasks``): spaces, check_env, the
trainers' seed rules, the vector env against single envs, and invariants against the CLI."""

import json
import os
import pathlib
import subprocess

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import frontier_nav
from frontier_nav import protocol
from frontier_nav.tasks import FrontierTaskEnv, GlobalTaskEnv, LocalTaskEnv

REPO = pathlib.Path(__file__).resolve().parents[2]
SMALL_DATA = {"episodes": 8}

GLOBAL_CONFIGS = [
    {},
    {"reward": "dense"},
    {"frame": "agent"},
    {"reward": "dense", "frame": "agent", "polar": "wrap"},
    {"cells": "signed", "waste_streak": True, "streak_no_gain": True},
]


@pytest.mark.parametrize("config", GLOBAL_CONFIGS, ids=lambda c: json.dumps(c))
def test_global_task_passes_check_env(config):
    env = gym.make("frontier_nav/GlobalTask-v0", **config)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    obs, _ = env.reset(seed=100_000)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)


@pytest.mark.parametrize("replan", ["commit", "on-change"])
def test_frontier_task_passes_check_env(replan):
    env = gym.make("frontier_nav/FrontierTask-v0", replan=replan, max_candidates=16)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.n == 16


def test_frontier_task_candidate_view_rows():
    # 16 features, then the 11 x 11 view around the target in its reach pose's frame: an
    # unseen plane and a blocked plane; the reach pose faces an unseen cell (view row 6,
    # column 5) and stands on its seen traversable target (row 5, column 5).
    plain = FrontierTaskEnv(max_candidates=8)
    env = FrontierTaskEnv(max_candidates=8, candidate_view=True)
    side = 40
    map_len = 4 * side * side
    assert plain.observation_space.shape == (map_len + 8 * 16,)
    assert env.observation_space.shape == (map_len + 8 * (16 + 242),)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=100_000)
    pobs, _ = plain.reset(seed=100_000)
    seen = 0
    for _ in range(10):
        rows = obs[map_len:].reshape(8, 258)
        n = info["candidates"]
        np.testing.assert_array_equal(rows[:n, :16], pobs[map_len:].reshape(8, 16)[:n])
        for k in range(n):
            unseen, blocked = rows[k, 16:137].reshape(11, 11), rows[k, 137:].reshape(11, 11)
            assert unseen[6, 5] == 1 and unseen[5, 5] == 0 and blocked[5, 5] == 0
            assert not np.any((unseen == 1) & (blocked == 1))
            seen += 1
        assert not np.any(rows[n:])
        obs, _, te, tr, info = env.step(0)
        pobs, *_ = plain.step(0)
        if te or tr:
            break
    assert seen > 10


def test_frontier_task_coarse_view_rows():
    # After the fine view, the 33 x 33 window in 3 x 3 blocks: unseen and blocked fractions;
    # its centre block holds the fine view's centre 3 x 3 cells. It needs the fine view.
    env = FrontierTaskEnv(max_candidates=8, candidate_view=True, coarse_view=True)
    map_len = 4 * 40 * 40
    assert env.observation_space.shape == (map_len + 8 * (16 + 242 + 242),)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=100_001)
    rows = obs[map_len:].reshape(8, 500)
    n = info["candidates"]
    assert n > 0
    for k in range(n):
        fine = rows[k, 16:258].reshape(2, 11, 11)
        coarse = rows[k, 258:].reshape(2, 11, 11)
        assert np.all((coarse >= 0) & (coarse <= 1)) and np.all(coarse.sum(axis=0) <= 1 + 1e-6)
        np.testing.assert_allclose(coarse[:, 5, 5] * 9, fine[:, 4:7, 4:7].sum(axis=(1, 2)),
                                   atol=1e-5)
        # Far blocks reach past the fine window: some of them are unseen.
        assert coarse[0].sum() > fine[0].sum() / 9
    with pytest.raises(ValueError, match="coarse_view"):
        FrontierTaskEnv(coarse_view=True)


@pytest.mark.parametrize("task", [{}, {"observation": "view", "reward": "sparse"},
                                  {"frame": "agent", "reward": "euclidean"}])
def test_local_task_passes_check_env(task):
    env = gym.make("frontier_nav/LocalTask-v0", data=SMALL_DATA, **task)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space == gym.spaces.Discrete(3)


def test_observations_stay_in_their_spaces_under_random_play():
    for env in (GlobalTaskEnv(frame="agent", waste_streak=True), FrontierTaskEnv(),
                LocalTaskEnv(data=SMALL_DATA)):
        env.action_space.seed(1)
        obs, _ = env.reset(seed=5)
        for _ in range(300):
            assert env.observation_space.contains(obs)
            a = env.action_space.sample()
            obs, r, te, tr, info = env.step(a)
            assert np.isfinite(r)
            if te or tr:
                obs, _ = env.reset()


# --- the paper's protocol and nearest-frontier: the CLI's numbers -------------------------

# `frontier-nav eval global --policy nearest-frontier --proposals 2000 --seed 100000 --json`
CLI_NEAREST_2000 = {"episodes_covered": 131, "mean_reward": 0.9863557251908404,
                    "proposals_per_episode_mean": 15.16030534351145,
                    "steps_per_episode_mean": 96.77099236641222}


def cli():
    path = pathlib.Path(os.environ.get("FNAV_CLI", REPO / "target" / "release" / "frontier-nav"))
    if not path.is_file():
        pytest.skip(f"no CLI binary at {path} (build it with `cargo build --release`)")
    return path


def test_nearest_frontier_through_the_env_matches_the_recorded_protocol():
    out = protocol.evaluate(protocol.nearest_frontier, proposals=2000, seed=100_000)
    for k, v in CLI_NEAREST_2000.items():
        assert out[k] == pytest.approx(v, rel=1e-12), k
    assert out["proposals_counted"] <= 2000
    assert [e["seed"] for e in out["episodes"]] == list(range(100_000, 100_000 + len(out["episodes"])))


@pytest.mark.parametrize("config", [[], ["--held-out-layouts"]])
def test_nearest_frontier_through_the_env_matches_the_cli(config, tmp_path):
    r = subprocess.run([str(cli()), "eval", "global", "--policy", "nearest-frontier",
                        "--proposals", "2000", "--seed", "100000", "--json", *config],
                       capture_output=True, text=True, check=True)
    want = json.loads(r.stdout)
    got = protocol.evaluate(protocol.nearest_frontier, proposals=2000, seed=100_000,
                            held_out_layouts=bool(config))
    for k in ("episodes_covered", "mean_reward", "proposals", "proposals_per_episode_mean",
              "used_per_episode_mean", "steps_per_episode_mean"):
        assert got[k] == pytest.approx(want[k], rel=1e-12), k
    if "episodes" in want:
        assert [e["seed"] for e in got["episodes"]] == [e["seed"] for e in want["episodes"]]


def test_random_proposer_covers_about_as_many_as_the_cli_random():
    # The CLI's random proposer covers 141 episodes in 20,000 proposals from seed 100000 (its
    # own generator); a seeded uniform proposer through the env lands near it.
    out = protocol.evaluate(protocol.random_proposer(0), proposals=20_000, seed=100_000)
    assert 110 <= out["episodes_covered"] <= 180, out["episodes_covered"]
    assert 0.8 < out["mean_reward"] < 0.95


@pytest.mark.parametrize("replan,steps_mean", [("commit", 97.07), ("on-change", 75.415)])
def test_frontier_task_candidate_zero_is_the_cli_nearest_frontier(replan, steps_mean):
    # `frontier-nav explore --episodes 200 [--replan commit] --json` on seeds 100000..100199
    # (the numbers test_explore.py checks): always picking candidate 0 is nearest-frontier.
    env = FrontierTaskEnv(replan=replan)
    steps, covered = [], 0
    obs, info = env.reset(seed=100_000)
    for ep in range(200):
        assert info["layout_seed"] == 100_000 + ep
        while True:
            assert info["action_mask"][0] and env.action_masks()[0]
            obs, r, te, tr, info = env.step(0)
            if te or tr:
                break
        steps.append(info["steps"])
        covered += te
        obs, info = env.reset()
    assert covered == 200
    assert np.mean(steps) == pytest.approx(steps_mean, rel=1e-12)


def test_polar_action_proposes_the_nearest_frontier_target():
    # Stepping with nearest_frontier_action() proposes exactly nearest_frontier_target().
    env = GlobalTaskEnv(frame="agent")
    env.reset(seed=100_003)
    hits = 0
    while True:
        t = env.nearest_frontier_target()
        a = env.nearest_frontier_action()
        if a is None:
            obs, r, te, tr, info = env.propose(t)
        else:
            hits += 1
            obs, r, te, tr, info = env.step(a)
        assert info["target"] == t and info["waste"] is None, info
        if te or tr:
            break
    assert te and hits > 5


def test_polar_geometry_and_waste_reasons():
    env = GlobalTaskEnv()
    env.reset(seed=100_000)
    x, y, d = env.agent()
    # u = -1: radius 0, the agent's own cell: wasted, the agent does not move.
    assert env.polar_target([-1.0, 0.0]) == (x, y)
    obs, r, te, tr, info = env.step(np.array([-1.0, 0.0], np.float32))
    assert info["waste"] == "own-cell" and info["target"] == (x, y) and env.agent() == (x, y, d)
    assert r == 0.0 and info["used"] == 0 and info["proposals"] == 1
    # The nearest frontier's target, proposed by its polar action: used.
    t = env.nearest_frontier_target()
    a = env.polar_action(t)
    assert a is not None and env.polar_target(a) == t
    obs, r, te, tr, info = env.step(a)
    assert info["waste"] is None and info["target"] == t and info["used"] == 1
    assert env.agent()[:2] == t


def test_sparse_and_dense_rewards_as_designed():
    for reward in ("sparse", "dense"):
        env = GlobalTaskEnv(reward=reward)
        obs, info = env.reset(seed=100_010)
        total, last = 0.0, None
        while True:
            obs, r, te, tr, info = env.propose(env.nearest_frontier_target())
            total += r
            last = r
            if te or tr:
                break
        assert te and info["coverage"] == 1.0
        p = info["proposals"]
        if reward == "sparse":
            assert last == pytest.approx(1 - 0.9 * p / 1000) and total == last
        else:
            # Used proposals pay newly seen / reachable; the covering one B - p / 1000.
            assert last == pytest.approx(2.0 - p / 1000)
            assert 0 < total - last < 1.0


# --- seeds: the trainers' rules -----------------------------------------------------------

def walls(seed):
    e = frontier_nav.make("MiniGrid-FourRooms-v0")
    e.reset(seed=seed)
    return (e.grid_encoding()[:, :, 0] == 2).tobytes()


def test_evaluation_seeds_are_consecutive_and_held_out_ones_are_never_trained_on():
    env = GlobalTaskEnv()
    _, info = env.reset(seed=100_000)
    seeds = [info["layout_seed"]] + [env.reset()[1]["layout_seed"] for _ in range(5)]
    assert seeds == list(range(100_000, 100_006))
    held = GlobalTaskEnv(held_out_layouts=True)
    _, info = held.reset(seed=100_000)
    held_seeds = [info["layout_seed"]] + [held.reset()[1]["layout_seed"] for _ in range(299)]
    assert held_seeds == sorted(set(held_seeds)) and held_seeds[0] >= 100_000
    assert 300 * 5 < held_seeds[-1] - 100_000 < 300 * 12  # about one layout in 8
    held_walls = {walls(s) for s in held_seeds}
    # Training episodes (seed below 90000) skip held-out layouts: S + k, or the next seed
    # whose layout is not held out.
    train = FrontierTaskEnv()
    _, info = train.reset(seed=1000)
    exact = 0
    for k in range(1500):
        s = info["layout_seed"]
        assert 1000 + k <= s < 1000 + k + 64
        assert walls(s) not in held_walls, (k, s)
        exact += s == 1000 + k
        _, info = train.reset()
    assert 0.8 * 1500 < exact < 0.95 * 1500
    with pytest.raises(ValueError, match="held_out_layouts needs evaluation seeds"):
        held.reset(seed=5)


def test_training_seeds_wrap_below_90000_and_reset_is_deterministic():
    env = GlobalTaskEnv(frame="agent")
    o1, i1 = env.reset(seed=89_999)
    o2, i2 = env.reset(seed=89_999)
    assert np.array_equal(o1, o2) and i1 == i2
    s = env.reset()[1]["layout_seed"]
    assert s < 100  # (89999 + 1) mod 90000 = 0, or the next layout not held out
    # A validation seed: consecutive layouts that are not held out, never training ones.
    _, info = env.reset(seed=90_000)
    assert 90_000 <= info["layout_seed"] < 90_064


# --- the vector env: the trainers' EpisodeIndex over N single envs --------------------------

def run_vector_against_singles(make_single, vec, steps, actions_for, seed):
    n = vec.num_envs
    obs, info = vec.reset(seed=seed)
    singles = [make_single() for _ in range(n)]
    episode = [0] * n
    cur = []
    for i, e in enumerate(singles):
        o, inf = e.reset(seed=seed + i)
        assert np.array_equal(o, obs[i])
        cur.append(inf)
    ended_total = 0
    for t in range(steps):
        acts = actions_for(t, singles, cur)
        obs, rew, term, trunc, info = vec.step(acts)
        for i, e in enumerate(singles):
            o, r, te, tr, inf = e.step(acts[i])
            assert r == rew[i] and te == term[i] and tr == trunc[i], (t, i)
            if te or tr:
                ended_total += 1
                assert info["_final_obs"][i] and np.array_equal(info["final_obs"][i], o)
                episode[i] += 1
                o, inf = e.reset(seed=seed + i + episode[i] * n)
            else:
                assert not info["_final_obs"][i]
            assert np.array_equal(o, obs[i]), (t, i)
            cur[i] = inf
    return ended_total


@pytest.mark.parametrize("frame", ["world", "agent"])
def test_global_vector_env_equals_single_envs_on_evaluation_seeds(frame):
    n = 4
    vec = gym.make_vec("frontier_nav/GlobalTask-v0", num_envs=n,
                       vectorization_mode="vector_entry_point", frame=frame, reward="dense",
                       max_proposals=30)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    rng = np.random.default_rng(3)
    ended = run_vector_against_singles(
        lambda: GlobalTaskEnv(frame=frame, reward="dense", max_proposals=30), vec, 200,
        lambda t, s, c: rng.uniform(-1, 1, size=(n, 2)).astype(np.float32), 100_000)
    assert ended >= 20


def test_frontier_vector_env_equals_single_envs_with_masks():
    n = 3
    vec = frontier_nav.tasks.FrontierTaskVectorEnv(num_envs=n, num_threads=2)
    rng = np.random.default_rng(4)

    def pick(t, singles, cur):
        masks = vec.action_masks()
        for i, e in enumerate(singles):
            assert np.array_equal(masks[i], e.action_masks())
        return np.array([rng.choice(np.flatnonzero(m)) for m in masks])

    ended = run_vector_against_singles(FrontierTaskEnv, vec, 150, pick, 100_000)
    assert ended >= 5


def test_vector_env_training_seeds_follow_episode_index():
    # Slot i's k-th episode of a reset with seed S (< 90000) is episode k of a single env
    # reset with S + i + k N... whose layout seed is train_layout_seed(S, i, k, N) -- the
    # trainers' rule, seen through episode 0 of a single env seeded S + i + k N.
    n, s = 3, 500
    vec = frontier_nav.tasks.GlobalTaskVectorEnv(num_envs=n, max_proposals=5)
    obs, _ = vec.reset(seed=s)
    single = GlobalTaskEnv(max_proposals=5)
    episode = [0] * n
    for t in range(12):
        obs, r, te, tr, info = vec.step(np.zeros((n, 2), np.float32))
        for i in range(n):
            if info["_final_obs"][i]:
                episode[i] += 1
                o, _ = single.reset(seed=s + i + episode[i] * n)
                assert np.array_equal(o, obs[i])
    assert episode == [2, 2, 2]


def test_local_task_oracle_reaches_every_goal_optimally():
    env = LocalTaskEnv(data=SMALL_DATA, curriculum={"repeats": 2})
    assert env.num_submaps > 20
    obs, info = env.reset(seed=0)
    for _ in range(30):
        ret = 0.0
        while True:
            a = int(np.flatnonzero(env.oracle_actions())[0])
            obs, r, te, tr, info = env.step(a)
            ret += r
            if te or tr:
                break
        assert te and info["success"] and info["spl"] == 1.0
        assert info["actions"] == info["optimal"]
        assert ret <= 100.0
        obs, info = env.reset()


def test_local_vector_env_runs_the_curriculum():
    vec = gym.make_vec("frontier_nav/LocalTask-v0", num_envs=4,
                       vectorization_mode="vector_entry_point", data=SMALL_DATA,
                       reward="euclidean")
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (4, vec.single_observation_space.shape[0])
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(300):
        obs, r, te, tr, info = vec.step(rng.integers(0, 3, size=4))
        ended += int(info["_final_obs"].sum())
    assert ended > 4


# --- bad input ------------------------------------------------------------------------------

def test_bad_task_input_raises_clear_errors():
    with pytest.raises(ValueError, match="unknown field `rewrd`"):
        GlobalTaskEnv(rewrd="dense")
    with pytest.raises(ValueError, match="unknown variant `denser`"):
        GlobalTaskEnv(reward="denser")
    with pytest.raises(ValueError, match="r_max"):
        GlobalTaskEnv(r_max=0)
    with pytest.raises(ValueError, match="max_candidates"):
        FrontierTaskEnv(max_candidates=0)
    with pytest.raises(ValueError, match="unknown field"):
        LocalTaskEnv(data={"episodez": 3})
    with pytest.raises(ValueError, match="MiniGrid"):
        FrontierTaskEnv(env="Nope-v0")
    env = GlobalTaskEnv()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=100_000)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="canvas"):
        env.propose((10**6, 0))
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=1)
    f = FrontierTaskEnv()
    _, info = f.reset(seed=100_000)
    bad = int(np.flatnonzero(~info["action_mask"])[0])
    with pytest.raises(ValueError, match="masked out"):
        f.step(bad)
    with pytest.raises(ValueError, match="in 0..31"):
        f.step(32)
    with pytest.raises(TypeError):
        f.step(0.5)
    # An episode that ended cannot be stepped on.
    f.reset(seed=100_000)
    while True:
        *_, te, tr, _ = f.step(0)
        if te or tr:
            break
    with pytest.raises(RuntimeError, match="ended"):
        f.step(0)
    vec = frontier_nav.tasks.FrontierTaskVectorEnv(num_envs=2)
    vec.reset(seed=100_000)
    bad = int(np.flatnonzero(~vec.action_masks()[1])[0])
    with pytest.raises(ValueError, match="env 1: action .* is masked out"):
        vec.step(np.array([0, bad]))
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.array([0]))
    with pytest.raises(TypeError, match="integers"):
        vec.step(np.array([0.0, 0.0]))
