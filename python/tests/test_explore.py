"""``frontier_nav.explore`` returns the CLI's ``explore --json`` numbers."""

import json
import math
import os
import pathlib
import subprocess

import pytest

import frontier_nav

REPO = pathlib.Path(__file__).resolve().parents[2]
CLASSICAL = ["nearest-frontier", "utility", "frontier-tour", "random-frontier", "random-walk", "oracle"]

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
        ({"explorer": "hierarchical"}, "learned explorers need the CLI"),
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
