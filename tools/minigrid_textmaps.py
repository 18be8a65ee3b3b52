#!/usr/bin/env python3
"""Export MiniGrid 3.2.0 layouts that the world layer does not generate (LockedRoom,
KeyCorridor, ...) as text maps (crates/world/src/textmap.rs), one file per (env id, seed), so
that `frontier-nav explore --map FILE` explores exactly MiniGrid's map from MiniGrid's start
pose (issue 14's evaluation on MiniGrid's own structured families).

    python3 -m venv /tmp/mg && /tmp/mg/bin/pip install minigrid==3.2.0 gymnasium==1.4.0 numpy==2.4.6
    /tmp/mg/bin/python tools/minigrid_textmaps.py OUT_DIR MiniGrid-LockedRoom-v0 100000 20

Every cell is written from `env.unwrapped.grid` after `reset(seed=S)`: walls `#`, empty `.`,
goal `G`, lava `~`, and each other (object, colour, state) through a `legend` line of its own
character. The agent's cell and direction are MiniGrid's.
"""
from __future__ import annotations

import sys
import warnings

import gymnasium as gym
import minigrid  # noqa: F401  (registers the MiniGrid-* ids)

ARROWS = {0: ">", 1: "v", 2: "<", 3: "^"}
# Characters free for legend entries (not built-ins).
FREE = list("abcdefhijklmnopqrstuwxyzCEFHIJMNPQRSTUWXYZ0123456789")


def door_state(obj) -> str:
    if obj.is_locked:
        return "locked"
    return "open" if obj.is_open else "closed"


def export(env_id: str, seed: int) -> str:
    env = gym.make(env_id)
    env.reset(seed=seed)
    u = env.unwrapped
    legend: dict[tuple, str] = {}
    rows = []
    for y in range(u.height):
        row = []
        for x in range(u.width):
            if (x, y) == tuple(u.agent_pos):
                row.append(ARROWS[int(u.agent_dir)])
                continue
            o = u.grid.get(x, y)
            if o is None:
                row.append(".")
            elif o.type == "wall":
                row.append("#")
            elif o.type == "goal":
                row.append("G")
            elif o.type == "lava":
                row.append("~")
            else:
                key = (o.type, o.color, door_state(o) if o.type == "door" else "")
                if key not in legend:
                    legend[key] = FREE[len(legend)]
                row.append(legend[key])
        rows.append("".join(row))
    head = [f"# {env_id} seed {seed}, exported from minigrid 3.2.0 by tools/minigrid_textmaps.py",
            f"max_steps = {u.max_steps}"]
    for (t, c, s), ch in legend.items():
        head.append(f"legend {ch} = {t} {c}" + (f" {s}" if s else ""))
    env.close()
    return "\n".join(head + rows) + "\n"


def main() -> None:
    if len(sys.argv) != 5:
        sys.exit("usage: minigrid_textmaps.py OUT_DIR ENV_ID FIRST_SEED COUNT")
    out, env_id, first, count = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    import pathlib
    d = pathlib.Path(out)
    d.mkdir(parents=True, exist_ok=True)
    warnings.filterwarnings("ignore")
    name = env_id.removeprefix("MiniGrid-").removesuffix("-v0")
    for s in range(first, first + count):
        (d / f"{name}-{s}.txt").write_text(export(env_id, s))


if __name__ == "__main__":
    main()
