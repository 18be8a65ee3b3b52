"""``frontier_nav.explore`` returns the CLI's ``explore --json`` numbers."""

import json
import math
import os
import pathlib
import subprocess

import pytest

import frontier_nav

REPO = pathlib.Path(__file__).resolve().parents[2]
CLASSICAL = ["nearest-frontier", "utility", "frontier-tour", "distance-advantage", "room-first",
             "random-frontier", "random-walk", "oracle"]

# `frontier-nav explore --episodes 200 --json` (and `--replan commit`) on FourRooms seeds
# 100000..100199, as the CLI printed them.
CLI_NEAREST = {
    "on-change": {"covered": 200, "steps_mean": 75.415, "steps_median": 74.0, "steps_p90": 91.0,
                  "subgoals_mean": 33.53, "coverage_at": {"25": 0.5838076956570148,
                  "50": 0.8509615385532379, "75": 0.9855384561419487, "100": 0.9997499996423721}},
    "commit": {"covered": 200, "steps_mean": 97.07, "steps_median": 97.5, "steps_p90": 116.0,
               "subgoals_mean": 13.99, "coverage_at": {"25": 0.5121730791032314,
               "50": 0.7294807720184326, "75": 0.9114230763912201, "100": 0.9849615338444709}},
}


@pytest.mark.parametrize("replan", ["on-change", "commit"])
def test_nearest_frontier_matches_recorded_cli_output(replan):
    out = frontier_nav.explore("MiniGrid-FourRooms-v0", seed=100_000, episodes=200, replan=replan)
    assert out["explorer"] == "nearest-frontier" and out["replan"] == replan
    assert out["episodes"] == 200 and out["seed"] == 100_000
    for k, v in CLI_NEAREST[replan].items():
        assert out[k] == v, k


def cli():
    path = pathlib.Path(os.environ.get("FNAV_CLI", REPO / "target" / "release" / "frontier-nav"))
    if not path.is_file():
        pytest.skip(f"no CLI binary at {path} (build it with `cargo build --release`)")
    return path


@pytest.mark.parametrize("explorer", CLASSICAL)
@pytest.mark.parametrize("replan", ["on-change", "commit"])
def test_every_classical_explorer_matches_the_cli(explorer, replan):
    args = ["explore", "--explorer", explorer, "--replan", replan, "--episodes", "20", "--json"]
    ref = json.loads(subprocess.run([cli(), *args], capture_output=True, check=True, text=True).stdout)
    ours = frontier_nav.explore(explorer=explorer, replan=replan, episodes=20)
    for k, v in ours.items():
        assert ref[k] == v, k


@pytest.mark.parametrize("seed,extra", [(90_000, ["--any-seed"]), (100_000, ["--held-out-layouts"])])
def test_validation_and_held_out_seeds_are_the_clis(seed, extra):
    # Below 100000 the CLI skips the layouts held out of training, and --held-out-layouts keeps
    # only those: the same episodes must run here (on Floorplan-24, whose layouts vary).
    env = "FrontierNav-Floorplan-24x24-v0"
    args = ["explore", "--env", env, "--seed", str(seed), "--episodes", "20", "--json", *extra]
    ref = json.loads(subprocess.run([cli(), *args], capture_output=True, check=True, text=True).stdout)
    ours = frontier_nav.explore(env, seed=seed, episodes=20, any_seed=seed < 100_000,
                                held_out_layouts="--held-out-layouts" in extra)
    assert ours["layouts"] == ref["layouts"]
    for k, v in ours.items():
        assert ref[k] == v, k
    plain = frontier_nav.explore(env, seed=seed, episodes=20, any_seed=seed < 100_000)
    if seed < 100_000:
        assert plain == ours
    else:
        assert plain["steps_mean"] != ours["steps_mean"]


# `frontier-nav explore --explorer learned-frontier --episodes 200 --json` (the shipped
# candidate-view policy of session 12) on FourRooms seeds 100000..100199, as the CLI printed it.
CLI_LEARNED = {"covered": 200, "steps_mean": 67.47, "steps_median": 66.0, "steps_p90": 79.1,
               "subgoals_mean": 31.08, "steps_to": {"0.9": 54.02, "0.95": 57.81},
               "coverage_at": {"25": 0.5704230765998364, "50": 0.8704615366458893,
                               "75": 0.9931153830885887, "100": 0.9999230769276619}}


def test_learned_frontier_matches_recorded_cli_output():
    # The package's burn-free kernel and embedded weights give the CLI's numbers.
    out = frontier_nav.explore(explorer="learned-frontier", episodes=200)
    assert out["explorer"] == "learned-frontier"
    for k, v in CLI_LEARNED.items():
        assert out[k] == v, k
    # The same file by path.
    same = frontier_nav.explore(explorer="learned-frontier", episodes=20,
                                policy=str(REPO / "assets" / "frontier_policy.safetensors"))
    assert same == frontier_nav.explore(explorer="learned-frontier", episodes=20)


@pytest.mark.parametrize("env", ["MiniGrid-MultiRoom-N6-v0", "FrontierNav-Floorplan-32x32-v0"])
@pytest.mark.parametrize("replan", ["on-change", "commit"])
def test_learned_frontier_matches_the_cli(env, replan):
    args = ["explore", "--explorer", "learned-frontier", "--env", env, "--replan", replan,
            "--episodes", "10", "--json"]
    ref = json.loads(subprocess.run([cli(), *args], capture_output=True, check=True, text=True).stdout)
    ours = frontier_nav.explore(env, explorer="learned-frontier", replan=replan, episodes=10)
    for k, v in ours.items():
        assert ref[k] == v, k


def test_an_ensemble_matches_the_cli():
    # `A+B` is the mean of the two policies' logits, in the package's kernel as in the CLI's
    # `--global A+B`; it explores unlike either member alone.
    a, b = (str(REPO / "assets" / f) for f in ("frontier_any.safetensors",
                                               "frontier_policy.safetensors"))
    args = ["explore", "--explorer", "learned-frontier", "--global", f"{a}+{b}",
            "--env", "FrontierNav-Floorplan-32x32-v0", "--episodes", "8", "--json"]
    ref = json.loads(subprocess.run([cli(), *args], capture_output=True, check=True, text=True).stdout)
    ours = frontier_nav.explore("FrontierNav-Floorplan-32x32-v0", explorer="learned-frontier",
                                episodes=8, policy=f"{a}+{b}")
    for k, v in ours.items():
        assert ref[k] == v, k
    for member in (a, b):
        alone = frontier_nav.explore("FrontierNav-Floorplan-32x32-v0",
                                     explorer="learned-frontier", episodes=8, policy=member)
        assert alone["steps_mean"] != ours["steps_mean"], member
    with pytest.raises(ValueError, match="local_any.safetensors"):
        frontier_nav.explore(explorer="learned-frontier", episodes=1,
                             policy=a + "+" + str(REPO / "assets" / "local_any.safetensors"))


@pytest.mark.parametrize(
    "env, episodes, extra",
    [
        ("MiniGrid-FourRooms-v0", 40, []),
        ("FrontierNav-Floorplan-32x32-v0", 8, []),
        ("MiniGrid-MultiRoom-N6-v0", 10, ["--replan", "commit"]),
        ("FrontierNav-Maze-31x31-v0", 6, ["--global", "nearest-frontier"]),
        ("MiniGrid-FourRooms-v0", 30, ["--global", "assets/global_dense_agent.safetensors"]),
        ("MiniGrid-FourRooms-v0", 30, ["--global", "assets/global_sparse.safetensors",
                                       "--replan", "commit"]),
    ],
)
def test_hierarchical_matches_the_cli(env, episodes, extra):
    # The package's burn-free local driver (embedded local_any policy) and proposers (the
    # frontier kernel, nearest-frontier, the polar MLP kernel) explore as the CLI's.
    kw = {}
    if "--replan" in extra:
        kw["replan"] = "commit"
    if "--global" in extra:
        g = extra[extra.index("--global") + 1]
        kw["policy"] = g if g == "nearest-frontier" else str(REPO / g)
        extra = [str(REPO / a) if a.startswith("assets/") else a for a in extra]
    args = ["explore", "--explorer", "hierarchical", "--env", env, "--episodes", str(episodes),
            "--json", *extra]
    ref = json.loads(subprocess.run([cli(), *args], capture_output=True, check=True, text=True).stdout)
    ours = frontier_nav.explore(env, explorer="hierarchical", episodes=episodes, **kw)
    assert ours["explorer"] == "hierarchical" and ours["covered"] > 0
    for k, v in ours.items():
        assert ref[k] == v, k


def test_hierarchical_takes_another_local_policy():
    # The paper's 40x40 local policy reads FourRooms' canvas through its own window.
    paper = frontier_nav.explore(explorer="hierarchical", episodes=20,
                                 local=str(REPO / "assets" / "local_policy.safetensors"))
    shipped = frontier_nav.explore(explorer="hierarchical", episodes=20)
    assert paper["covered"] > 15 and shipped["covered"] == 20
    assert paper != shipped
    with pytest.raises(ValueError, match="frontier_policy.safetensors.*not a `train local`"):
        frontier_nav.explore(explorer="hierarchical", episodes=1,
                             local=str(REPO / "assets" / "frontier_policy.safetensors"))
    with pytest.raises(ValueError, match="neither a frontier-selection policy.*nor a polar"):
        frontier_nav.explore(explorer="hierarchical", episodes=1,
                             policy=str(REPO / "assets" / "local_any.safetensors"))


def test_a_policy_of_another_kind_is_refused(tmp_path):
    with pytest.raises(ValueError, match="local_any.safetensors.*not a frontier-policy file"):
        frontier_nav.explore(explorer="learned-frontier", episodes=1,
                             policy=str(REPO / "assets" / "local_any.safetensors"))
    broken = tmp_path / "broken.safetensors"
    broken.write_bytes(b"not weights")
    with pytest.raises(ValueError, match="broken.safetensors"):
        frontier_nav.explore(explorer="learned-frontier", episodes=1, policy=str(broken))


def test_settings_and_text_maps():
    a = frontier_nav.explore("MiniGrid-DoorKey-8x8-v0", explorer="utility", lambda_=1.0, threshold=0.9,
                             budget=300, episodes=10)
    assert a["episodes"] == 10 and 0 < a["coverage_at"]["100"] <= 1
    t = frontier_nav.explore(text="#######\n#>....#\n#.....#\n#######\n", episodes=3)
    assert t["env"] == "<text map>" and t["covered"] == 3
    none = frontier_nav.explore(explorer="random-walk", budget=1, episodes=2)
    assert none["covered"] == 0 and math.isnan(none["steps_mean"])


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"explorer": "utility", "policy": "x.safetensors"}, "policy= is for learned-frontier"),
        ({"explorer": "utility", "local": "x.safetensors"}, "local= is for hierarchical"),
        ({"explorer": "hierarchical", "local": "no/such.safetensors"}, "no/such.safetensors"),
        ({"explorer": "learned-frontier", "policy": "no/such.safetensors"}, "no/such.safetensors"),
        ({"explorer": "nope"}, "is not one of"),
        ({"replan": "sometimes"}, "on-change, commit"),
        ({"seed": 5}, "any_seed=True"),
        ({"episodes": 0}, "at least 1"),
        ({"threshold": 0.0}, "coverage_threshold"),
        ({"lambda_": -1.0}, "lambda"),
        ({"budget": 0}, "max_steps"),
        ({"env": "MiniGrid-Foo-v0"}, "MiniGrid-Foo-v0"),
        ({"text": "#####\n#>#.#\n#####\n"}, "nothing is reachable"),
        ({"text": "###\n"}, "agent"),
    ],
)
def test_bad_explore_settings(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        frontier_nav.explore(**{"episodes": 2, **kwargs})
    assert frontier_nav.explore(seed=5, episodes=1, any_seed=True)["seed"] == 5
