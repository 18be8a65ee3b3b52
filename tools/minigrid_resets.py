#!/usr/bin/env python3
"""Record MiniGrid 3.2.0 reset layouts for the Rust seed-compatibility tests.

Regenerate (output is byte-identical):

    python3 -m venv /tmp/mg && /tmp/mg/bin/pip install minigrid==3.2.0 gymnasium==1.4.0 numpy==2.4.6
    /tmp/mg/bin/python tools/minigrid_resets.py crates/world/tests/fixtures/minigrid_resets.json

For every (env_id, seed) below: `env = gym.make(env_id)`, `env.reset(seed=seed)`, then record
`env.unwrapped`'s grid encoding, agent pose, size, max_steps, see_through_walls and the state of
its numpy PCG64 generator after the reset (so a port can check it consumed exactly the same
draws). Layout of the file: see crates/world/tests/fixtures/README.md.
"""
from __future__ import annotations

import json
import sys
import warnings

import gymnasium as gym
import minigrid  # noqa: F401  (registers the MiniGrid-* ids)
import numpy as np

CASES: list[tuple[str, list[int]]] = [
    ("MiniGrid-FourRooms-v0", list(range(0, 41)) + list(range(100000, 100041)) + list(range(90000, 90006))),
    ("MiniGrid-Empty-8x8-v0", list(range(0, 6))),
    ("MiniGrid-Empty-16x16-v0", list(range(0, 6))),
    ("MiniGrid-Empty-5x5-v0", list(range(0, 6))),
    ("MiniGrid-Empty-Random-6x6-v0", list(range(0, 6))),
    ("MiniGrid-DoorKey-8x8-v0", list(range(0, 11))),
    ("MiniGrid-DoorKey-5x5-v0", list(range(0, 11))),
    ("MiniGrid-DoorKey-16x16-v0", list(range(0, 11))),
    ("MiniGrid-MultiRoom-N4-S5-v0", list(range(0, 11))),
    ("MiniGrid-MultiRoom-N2-S4-v0", list(range(0, 11))),
    ("MiniGrid-MultiRoom-N6-v0", list(range(0, 11))),
]


def record(env_id: str, seed: int) -> dict:
    env = gym.make(env_id)
    env.reset(seed=seed)
    u = env.unwrapped
    enc = u.grid.encode()  # shape (width, height, 3), indexed [x][y][channel]
    assert enc.shape == (u.width, u.height, 3)
    bg = u.np_random.bit_generator.state
    case = {
        "env_id": env_id,
        "seed": seed,
        "width": int(u.width),
        "height": int(u.height),
        "max_steps": int(u.max_steps),
        "see_through_walls": bool(u.see_through_walls),
        "agent_pos": [int(u.agent_pos[0]), int(u.agent_pos[1])],
        "agent_dir": int(u.agent_dir),
        # C-order flatten of encode(): index = (x * height + y) * 3 + channel
        "grid": [int(v) for v in enc.reshape(-1)],
        "rng_after": {
            "state": f"{bg['state']['state']:032x}",
            "inc": f"{bg['state']['inc']:032x}",
            "has_uint32": int(bg["has_uint32"]),
            "uinteger": int(bg["uinteger"]),
        },
    }
    if env_id.startswith("MiniGrid-MultiRoom"):
        case["rooms"] = [
            {
                "top": [int(r.top[0]), int(r.top[1])],
                "size": [int(r.size[0]), int(r.size[1])],
                "entry_door": [int(r.entryDoorPos[0]), int(r.entryDoorPos[1])],
                "exit_door": None if r.exitDoorPos is None else [int(r.exitDoorPos[0]), int(r.exitDoorPos[1])],
            }
            for r in u.rooms
        ]
    env.close()
    return case


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(f"usage: {sys.argv[0]} OUT.json")
    warnings.simplefilter("ignore")  # gymnasium's deprecation warning for MultiRoom-N4-S5-v0
    out = {
        "format_version": 1,
        "minigrid_version": minigrid.__version__,
        "gymnasium_version": gym.__version__,
        "numpy_version": np.__version__,
        "grid_layout": "flat C-order of grid.encode(): index (x*height + y)*3 + channel; channels = object, color, state",
        "cases": [record(env_id, seed) for env_id, seeds in CASES for seed in seeds],
    }
    with open(sys.argv[1], "w") as f:
        json.dump(out, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
