"""``frontier_nav.generate_expert`` writes the CLI's ``generate expert`` dataset, byte for byte."""

import json
import subprocess

import numpy as np
import pytest

import frontier_nav
from test_explore import cli


def test_the_dataset_is_the_clis(tmp_path):
    ours, theirs = tmp_path / "py", tmp_path / "cli"
    out = frontier_nav.generate_expert(ours, env="FrontierNav-Floorplan-32x32-v0", episodes=12,
                                       seed=3, shard_size=5, threads=1)
    subprocess.run([cli(), "generate", "expert", "--env", "FrontierNav-Floorplan-32x32-v0",
                    "--episodes", "12", "--seed", "3", "--shard-size", "5", "--out", str(theirs)],
                   check=True, capture_output=True)
    files = sorted(p.name for p in theirs.iterdir())
    assert files == sorted(p.name for p in ours.iterdir())
    assert files == ["manifest.json", "shard-00000.npz", "shard-00001.npz", "shard-00002.npz"]
    for f in files:
        assert (ours / f).read_bytes() == (theirs / f).read_bytes(), f
    m = json.loads((ours / "manifest.json").read_text())
    assert out["episodes"] == 12 and out["shards"] == 3
    assert out["decisions"] == m["counts"]["decisions"] > 12
    assert out["bytes"] == sum((ours / f).stat().st_size for f in files)
    # numpy reads the shards.
    with np.load(ours / "shard-00000.npz") as z:
        assert len(z.files) > 3


def test_thread_count_does_not_change_the_bytes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    frontier_nav.generate_expert(a, episodes=6, threads=1)
    frontier_nav.generate_expert(b, episodes=6, threads=2)
    for f in sorted(p.name for p in a.iterdir()):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"episodes": 0}, "at least 1"),
        ({"env": "MiniGrid-Foo-v0"}, "MiniGrid-Foo-v0"),
        ({"replan": "never"}, "on-change, commit"),
        ({"threads": 0}, "threads"),
        ({"compression_level": 12}, "compression"),
    ],
)
def test_bad_settings_are_refused(tmp_path, kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        frontier_nav.generate_expert(tmp_path / "d", **{"episodes": 2, **kwargs})


def test_a_non_empty_directory_needs_force(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    (d / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        frontier_nav.generate_expert(d, episodes=2)
    frontier_nav.generate_expert(tmp_path / "e", episodes=2)
    frontier_nav.generate_expert(tmp_path / "e", episodes=3, force=True)
    m = json.loads((tmp_path / "e" / "manifest.json").read_text())
    assert m["counts"]["episodes"] == 3
