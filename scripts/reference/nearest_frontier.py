#!/usr/bin/env python3
"""Independent nearest-frontier explorer on MiniGrid itself (pip `minigrid`), for reference numbers.

Written from the definitions in DESIGN.md (observed map, frontier, clusters, reaching a target,
explorer decisions, reachable area / coverage, low-level steps), not from the Rust code. The
environment, its layouts, its step rules and its 7x7 egocentric observation with occlusion are
MiniGrid's own: the script steps `env.unwrapped` and reads `obs["image"]`.

Definitions as implemented (DESIGN.md; the two choices it leaves open are `--variants`):

* Observed map: canvas of side C = 2 * max(W, H) + 2; world cell w -> w - start + (C/2, C/2).
  Each step, every visible cell of the 7x7 view (image object index != 0) is written to the
  canvas, except the view's agent cell [3][6]; the start cell is recorded as empty [1, 0, 0].
  View cell (vx, vy) is world cell  a + (6 - vy) * F + (vx - 3) * R  (F heading, R = (-F.y, F.x)).
* Traversable: empty, floor, goal, open door. Layouts with doors are refused (FourRooms has none;
  DESIGN.md's toggle-to-open rule is not implemented here).
* Reachable area: traversable cells of the true grid 4-connected to the start cell.
  Coverage = seen reachable cells / reachable cells. Covered at coverage 1.0.
* Frontier cell: seen, traversable, 4-adjacent to an unseen canvas cell. Clusters: 8-connected.
* Reaching a frontier cell: standing on it facing one of its unseen 4-neighbours.
* Planner: poses (x, y, dir) over seen traversable cells; left, right, forward each cost 1.
* Target and pick (`TARGET_COST` of `--variants`): a cluster's target is its cell nearest to the
  agent by pose-space path cost, ties to the smaller (x, y); nearest frontier picks the cluster
  whose target is cheapest to reach, ties to the smaller target. DESIGN.md says "nearest by
  pose-space path cost" for the target and leaves open which cost that is:
    - `cell-reach` (the literal reading): the target is the cell cheapest over all four headings;
      clusters are compared by the cost of the target's cheapest reach pose;
    - `reach`: the target is the cell whose cheapest reach pose is cheapest (clusters compared by
      that cost, so the pick is the frontier cell with the cheapest reach pose overall);
    - `cell`: cheapest over all headings for both.
  The plan always goes to a reach pose of the target.
* Plan among equally cheap ones (`PLAN_TIES`, not fixed by DESIGN.md):
    - `lex`: the lexicographically smallest action sequence in MiniGrid's action order
      (left=0 < right=1 < forward=2) among the cheapest that end in any reach pose of the target
      (equal to following the tree of a FIFO breadth-first search that tries actions in that order);
    - `bfs`: the cheapest reach pose, ties to the lower heading index, then that BFS tree's path;
    - `fwd`: as `lex` with forward < left < right (a deliberately different tie-break).
* Replan: `commit` executes each plan to its end; `on-change` re-decides as soon as the target is
  no longer a frontier (checked after every step). Both re-decide when the plan is done.
  Every decision (pick of a target) counts as one sub-goal.
* Budget 2000 low-level steps; the episode ends when covered, at the budget, or when no frontier
  is reachable ("stuck").

Usage:  python nearest_frontier.py --seeds 100000 200 --out ref.json   (see README.md)
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import deque

import gymnasium
import minigrid  # noqa: F401  (registers the MiniGrid ids)
from minigrid.core.constants import OBJECT_TO_IDX

UNSEEN = OBJECT_TO_IDX["unseen"]  # 0
EMPTY = OBJECT_TO_IDX["empty"]
FLOOR = OBJECT_TO_IDX["floor"]
GOAL = OBJECT_TO_IDX["goal"]
DOOR = OBJECT_TO_IDX["door"]
LEFT, RIGHT, FORWARD = 0, 1, 2  # MiniGrid's action indices
DIRS = [(1, 0), (0, 1), (-1, 0), (0, -1)]  # MiniGrid: 0 = +x, 1 = +y, 2 = -x, 3 = -y
N4 = DIRS
N8 = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]


def traversable_code(obj: int) -> bool:
    if obj == DOOR:
        raise SystemExit("doors are not handled by this reference script")
    return obj in (EMPTY, FLOOR, GOAL)


class ObservedMap:
    def __init__(self, side: int, start: tuple[int, int]):
        self.side = side
        self.start = start
        self.obj = [[UNSEEN] * side for _ in range(side)]  # [x][y] object index, 0 = unseen
        self.half = side // 2

    def canvas(self, w):
        return (w[0] - self.start[0] + self.half, w[1] - self.start[1] + self.half)

    def seen(self, c) -> bool:
        x, y = c
        return 0 <= x < self.side and 0 <= y < self.side and self.obj[x][y] != UNSEEN

    def unseen(self, c) -> bool:
        x, y = c
        return 0 <= x < self.side and 0 <= y < self.side and self.obj[x][y] == UNSEEN

    def free(self, c) -> bool:
        return self.seen(c) and traversable_code(self.obj[c[0]][c[1]])

    def is_frontier(self, c) -> bool:
        return self.free(c) and any(self.unseen((c[0] + dx, c[1] + dy)) for dx, dy in N4)

    def update(self, image, agent_world, agent_dir, true_grid=None):
        fx, fy = DIRS[agent_dir]
        rx, ry = -fy, fx
        ax, ay = agent_world
        n = image.shape[0]  # 7
        for vx in range(n):
            for vy in range(n):
                if (vx, vy) == (n // 2, n - 1):
                    continue  # the view's agent cell shows what is carried, not the ground
                code = int(image[vx][vy][0])
                if code == UNSEEN:
                    continue
                ahead, right = (n - 1) - vy, vx - n // 2
                w = (ax + ahead * fx + right * rx, ay + ahead * fy + right * ry)
                if true_grid is not None:  # self-check: a seen cell is the true cell
                    W, H = true_grid.width, true_grid.height
                    if 0 <= w[0] < W and 0 <= w[1] < H:
                        cell = true_grid.get(*w)
                        truth = EMPTY if cell is None else cell.encode()[0]
                    else:
                        truth = OBJECT_TO_IDX["wall"]
                    assert truth == code, (w, truth, code)
                c = self.canvas(w)
                if 0 <= c[0] < self.side and 0 <= c[1] < self.side:
                    self.obj[c[0]][c[1]] = code

    def frontier_clusters(self):
        cells = [
            (x, y) for x in range(self.side) for y in range(self.side) if self.is_frontier((x, y))
        ]
        cellset = set(cells)
        seen, clusters = set(), []
        for c in cells:
            if c in seen:
                continue
            comp, q = [], deque([c])
            seen.add(c)
            while q:
                u = q.popleft()
                comp.append(u)
                for dx, dy in N8:
                    v = (u[0] + dx, u[1] + dy)
                    if v in cellset and v not in seen:
                        seen.add(v)
                        q.append(v)
            clusters.append(comp)
        return clusters


def step_pose(m: ObservedMap, pose, action):
    x, y, d = pose
    if action == LEFT:
        return (x, y, (d + 3) % 4)
    if action == RIGHT:
        return (x, y, (d + 1) % 4)
    nx, ny = x + DIRS[d][0], y + DIRS[d][1]
    if m.free((nx, ny)):
        return (nx, ny, d)
    return None  # blocked or unknown: not a planner move


def cost_field(m: ObservedMap, start):
    """BFS over poses from the agent's pose: cost of every reachable pose."""
    dist, parent = {start: 0}, {}
    q = deque([start])
    while q:
        p = q.popleft()
        for a in (LEFT, RIGHT, FORWARD):
            n = step_pose(m, p, a)
            if n is not None and n not in dist:
                dist[n] = dist[p] + 1
                parent[n] = (p, a)
                q.append(n)
    return dist, parent


def reach_poses(m: ObservedMap, c):
    return [
        (c[0], c[1], d)
        for d, (dx, dy) in enumerate(DIRS)
        if m.unseen((c[0] + dx, c[1] + dy))
    ]


def plan_to(m: ObservedMap, start, goals, order=(LEFT, RIGHT, FORWARD)):
    """Lexicographically smallest cheapest action sequence from start to any pose in goals, in
    the action order `order`: backward BFS from the goals, then greedy forward."""
    goals = set(goals)
    # predecessors: p --a--> n. Backward: from n find all p with step_pose(p, a) == n.
    to_goal = {g: 0 for g in goals}
    q = deque(goals)
    while q:
        n = q.popleft()
        x, y, d = n
        preds = [(x, y, (d + 1) % 4), (x, y, (d + 3) % 4)]  # left from d+1, right from d-1
        px, py = x - DIRS[d][0], y - DIRS[d][1]
        if m.free((px, py)):
            preds.append((px, py, d))
        for p in preds:
            if m.free((p[0], p[1])) and p not in to_goal:
                to_goal[p] = to_goal[n] + 1
                q.append(p)
    if start not in to_goal:
        return None
    plan, p = [], start
    while to_goal[p] > 0:
        for a in order:
            n = step_pose(m, p, a)
            if n is not None and to_goal.get(n, -1) == to_goal[p] - 1:
                plan.append(a)
                p = n
                break
        else:
            raise AssertionError("no descent")
    return plan


def bfs_tree_plan(dist_parent, start, goal):
    """The plan along the BFS tree of `cost_field` (first discovery, actions tried in MiniGrid's
    order left, right, forward)."""
    parent = dist_parent[1]
    plan, p = [], goal
    while p != start:
        p, a = parent[p]
        plan.append(a)
    plan.reverse()
    return plan


def decide(m: ObservedMap, agent_pose, target_cost: str, plan_ties: str):
    """Nearest frontier: returns (target cell, plan) or None."""
    dist, parent = cost_field(m, agent_pose)

    def reach_cost(c):
        costs = [dist[p] for p in reach_poses(m, c) if p in dist]
        return min(costs) if costs else None

    def cell_cost(c):
        costs = [dist[(c[0], c[1], d)] for d in range(4) if (c[0], c[1], d) in dist]
        return min(costs) if costs else None

    rank = reach_cost if target_cost == "reach" else cell_cost
    best = None  # (selection cost, target)
    for comp in m.frontier_clusters():
        scored = [(k, c) for c in comp if (k := rank(c)) is not None]
        if not scored:
            continue  # cluster cut off on the observed map
        k, target = min(scored)  # least cost, ties to the smaller (x, y)
        if target_cost == "cell-reach":
            k = reach_cost(target)
            if k is None:
                continue  # no reach pose of the target is reachable
        if best is None or (k, target) < best:
            best = (k, target)
    if best is None:
        return None
    target = best[1]
    goals = reach_poses(m, target)
    if plan_ties == "lex":
        plan = plan_to(m, agent_pose, goals)
    elif plan_ties == "fwd":
        plan = plan_to(m, agent_pose, goals, (FORWARD, LEFT, RIGHT))
    else:  # cheapest reach pose, ties to the lower heading, along the BFS tree
        goal = min((dist[g], g[2], g) for g in goals if g in dist)[2]
        plan = bfs_tree_plan((dist, parent), agent_pose, goal)
    assert plan is not None and len(plan) > 0
    return target, plan


def reachable_cells(grid, start):
    def trav(w):
        if not (0 <= w[0] < grid.width and 0 <= w[1] < grid.height):
            return False
        cell = grid.get(*w)
        return cell is None or traversable_code(cell.encode()[0])

    seen = {start}
    q = deque([start])
    while q:
        u = q.popleft()
        for dx, dy in N4:
            v = (u[0] + dx, u[1] + dy)
            if v not in seen and trav(v):
                seen.add(v)
                q.append(v)
    return seen


def run_episode(env_id: str, seed: int, replan: str, max_steps: int, target_cost: str,
                plan_ties: str, check: bool):
    env = gymnasium.make(env_id)
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    start = tuple(int(v) for v in u.agent_pos)
    side = 2 * max(u.width, u.height) + 2
    m = ObservedMap(side, start)
    sc = m.canvas(start)
    m.obj[sc[0]][sc[1]] = EMPTY  # the start cell is recorded as empty
    m.update(obs["image"], start, int(obs["direction"]), u.grid if check else None)

    reach = reachable_cells(u.grid, start)
    reach_canvas = [m.canvas(w) for w in reach]

    def coverage():
        return sum(1 for c in reach_canvas if m.seen(c)) / len(reach_canvas)

    steps = subgoals = 0
    cov = coverage()
    target, plan = None, []
    while cov < 1.0 and steps < max_steps:
        pose = (*m.canvas(tuple(int(v) for v in u.agent_pos)), int(u.agent_dir))
        if not plan or (replan == "on-change" and not m.is_frontier(target)):
            d = decide(m, pose, target_cost, plan_ties)
            if d is None:
                break  # stuck: no reachable frontier
            target, plan = d
            subgoals += 1
        a = plan.pop(0)
        expect = step_pose(m, pose, a)
        obs, _, _, _, _ = u.step(a)  # the goal is plain floor here: termination is ignored
        steps += 1
        now = (*m.canvas(tuple(int(v) for v in u.agent_pos)), int(u.agent_dir))
        assert now == expect, (seed, steps, pose, a, now, expect)
        m.update(obs["image"], tuple(int(v) for v in u.agent_pos), int(obs["direction"]),
                 u.grid if check else None)
        cov = coverage()
    env.close()
    return {
        "seed": seed,
        "covered": cov >= 1.0,
        "steps": steps,
        "subgoals": subgoals,
        "reachable": len(reach),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", default="MiniGrid-FourRooms-v0")
    ap.add_argument("--seeds", nargs=2, type=int, default=[100000, 200], metavar=("FIRST", "N"))
    ap.add_argument("--modes", nargs="+", default=["commit", "on-change"],
                    choices=["commit", "on-change"])
    ap.add_argument("--max-steps", type=int, default=2000)
    ap.add_argument("--variants", nargs="+", metavar="TARGET_COST:PLAN_TIES",
                    default=["cell-reach:lex", "cell-reach:fwd", "reach:lex"],
                    help="TARGET_COST in cell-reach, reach, cell; PLAN_TIES in lex, bfs, fwd")
    ap.add_argument("--check", action="store_true",
                    help="assert every seen cell equals the true MiniGrid cell")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)

    first, n = args.seeds
    header = {
        "script": "scripts/reference/nearest_frontier.py",
        "minigrid": minigrid.__version__,
        "gymnasium": gymnasium.__version__,
        "command": "python scripts/reference/nearest_frontier.py " + " ".join(
            sys.argv[1:] if argv is None else argv),
        "env": args.env,
        "first_seed": first,
        "seeds": n,
        "max_steps": args.max_steps,
        "fields": "per run, lists indexed by seed - first_seed: covered (coverage 1.0 reached), "
                  "steps (low-level steps taken), subgoals (decisions), reachable (cells)",
    }
    runs = []
    for variant in args.variants:
        target_cost, plan_ties = variant.split(":")
        assert target_cost in ("cell-reach", "reach", "cell"), variant
        assert plan_ties in ("lex", "bfs", "fwd"), variant
        for mode in args.modes:
            eps = [run_episode(args.env, s, mode, args.max_steps, target_cost, plan_ties,
                               args.check)
                   for s in range(first, first + n)]
            run = {"target_cost": target_cost, "plan_ties": plan_ties, "mode": mode}
            for k in ("covered", "steps", "subgoals", "reachable"):
                run[k] = [e[k] for e in eps]
            runs.append(run)
            print(f"{target_cost} {plan_ties} {mode}: covered {sum(run['covered'])}/{n}, "
                  f"mean steps {sum(run['steps']) / n:.3f}, "
                  f"mean subgoals {sum(run['subgoals']) / n:.3f}", file=sys.stderr)
    with open(args.out, "w") as f:
        f.write('{\n "header": ' + json.dumps(header) + ',\n "runs": [\n')
        f.write(",\n".join("  " + json.dumps(r, separators=(",", ":")) for r in runs))
        f.write("\n ]\n}\n")


if __name__ == "__main__":
    main()
