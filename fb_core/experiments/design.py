"""Design checks of training points, run before they are trained (issue 38): can the point decide
its claim as the paper words it? For a return point on a map, two things can make it unable to:
goals that the time limit does not let any policy reach, and a success rate at its bound for every
k (then no comparison of k is informative). ``map_point_checks`` measures both without a network:

- reachability: for each evaluation episode of the map (the trainer's protocol, eval_tasks), the
  shortest path between the start's and the goal's cells through free cells (breadth-first, cell
  centre to cell centre, 4 units a cell), against the farthest a ball can move within the time
  limit (max_steps base steps x 0.2 units a base step);
- the random floor of each k at 2,000 episodes (fb_core.train.random_floor): a k whose random
  actions already succeed in most episodes leaves no room above the floor.

The result is written beside each point (fb_core/experiments/data/design_checks.json, with the
command that regenerates it: ``python cli.py design --json``), and the long rung's Maze and
Large-Maze slices were checked with it before they were trained."""

from __future__ import annotations

from collections import deque

import numpy as np

from fb_core.envs.pointmaze import ACTION_SCALE, MAX_STEPS, MAZE_UNIT
from fb_core.experiments.floors import DESIGN_FILE, _read_floors, random_floors  # noqa: F401 (re-exported)
from fb_core.maps import maze_map
from fb_core.train.evaluation import eval_tasks
from fb_core.train.random_floor import FLOOR_EPISODES, random_floor


def _bfs(walls: np.ndarray, start: tuple) -> np.ndarray:
    """Cells from `start` (4-neighbour moves through free cells); -1 where unreachable."""
    dist = np.full(walls.shape, -1, dtype=np.int64)
    dist[start] = 0
    q = deque([start])
    while q:
        i, j = q.popleft()
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            a, b = i + di, j + dj
            if 0 <= a < walls.shape[0] and 0 <= b < walls.shape[1] and not walls[a, b] and dist[a, b] < 0:
                dist[a, b] = dist[i, j] + 1
                q.append((a, b))
    return dist


def _cell(xy) -> tuple:
    # cell (i, j) is centred at x = 4 j - 4, y = 4 i - 4 (fb_core.envs.pointmaze)
    return int(round((float(xy[1]) + 4.0) / MAZE_UNIT)), int(round((float(xy[0]) + 4.0) / MAZE_UNIT))


def reachability(env: str, episodes: int = 50, eval_seed: int = 0, max_steps: int = MAX_STEPS) -> dict:
    """The evaluation episodes' shortest paths (units) against the time limit's reach."""
    walls = maze_map(env).astype(bool)
    starts, goals = eval_tasks(env, episodes, eval_seed)
    lengths = []
    for s, g in zip(starts.tolist(), goals.tolist()):
        d = _bfs(walls, _cell(s))[_cell(g)]
        lengths.append(float("inf") if d < 0 else MAZE_UNIT * float(d))
    reach = max_steps * ACTION_SCALE
    return {
        "episodes": episodes,
        "reach_units": reach,
        "longest_path_units": max(lengths),
        "median_path_units": float(np.median(lengths)),
        "share_reachable": float(np.mean([x <= reach for x in lengths])),
    }


def map_point_checks(env: str, ks, episodes: int = FLOOR_EPISODES) -> dict:
    """Reachability of env's evaluation goals and the random floor of every k, with a verdict
    line per point: 'can decide' when every goal is reachable within the time limit and the
    floor leaves room (its upper 95 % bound below 0.9), else the reason it cannot."""
    reach = reachability(env)
    points = []
    for k in ks:
        fl = random_floor(env, k, episodes=episodes)
        why = []
        if reach["share_reachable"] < 1.0:
            why.append(f"{1 - reach['share_reachable']:.0%} of the goals lie beyond the time limit's reach")
        if fl["ci"][1] >= 0.9:
            why.append(f"random actions already succeed in {fl['success_rate']:.0%} of episodes")
        points.append(
            {
                "env": env,
                "k": int(k),
                "random_floor": fl,
                "check": "can decide" if not why else "cannot decide: " + "; ".join(why),
            }
        )
    return {"env": env, "reachability": reach, "points": points}


DESIGN_COMMAND = "python cli.py design --write"


def design_checks(envs=None, ks=None, episodes: int = FLOOR_EPISODES) -> dict:
    """``map_point_checks`` of every map (default: the three point mazes) at every paper k, with
    the command that made it: what DESIGN_FILE holds."""
    from fb_core.experiments.profiles import PAPER_K
    from fb_core.maps import MAP_NAMES

    envs = tuple(envs or MAP_NAMES)
    ks = tuple(ks or PAPER_K)
    return {
        "command": DESIGN_COMMAND,
        "episodes": int(episodes),
        "what": "per map: the evaluation goals' shortest paths against the time limit's reach, and per k the "
        "success rate of uniform random actions held k base steps on fresh evaluation episodes of the "
        "trainer's protocol, with its 95 % Wilson interval (fb_core.train.random_floor); the floor is a "
        "property of the map and k (no network), the same for every gamma, d and budget",
        "maps": {env: map_point_checks(env, ks, episodes=episodes) for env in envs},
    }


def write_design_checks(path=DESIGN_FILE, **kw) -> dict:
    from fb_core.io import atomic_write_json

    rec = design_checks(**kw)
    atomic_write_json(path, rec)
    return rec


def image_point_checks(ks=None, design=None) -> dict:
    """Claim 12's image points (issue 41), checked before they are trained: can k = 1 against
    k = 10 with image inputs decide the claim as the paper words it ("k > 1 helps FB learn from
    images as well")? Read from what was committed before the study (no network): the random
    floor of each k on the map (DESIGN_FILE) and the go pilot's evaluations at this design
    (fb_core/experiments/data/pixel_pilots.json). Per point:

    - metric bound: the floor's upper 95 % bound below 0.9 (room above random actions); for the
      pilot's k, its statistic above the floor (the design learns: the go rule) and below 0.9
      (not at the ceiling), so the other k can land above, level or below it;
    - capacity: d at or below the networks' width (rank(F B^T) <= min(d, hidden)), the same
      heads and encoder at every k, so no k is capped where another is not;
    - comparison: images against images at one budget (the same updates for every k, the
      paper's design for claim 5), not claim 5 restated (that one reads the state runs).

    'can decide' when every check passes, else 'cannot decide: ' and the failed checks."""
    from fb_core.experiments.figures import resolve
    from fb_core.experiments.pilots import pilots
    from fb_core.experiments.profiles import IMAGE_DESIGN, IMAGE_K, IMAGE_SEEDS, LONG

    ks = tuple(ks or IMAGE_K)
    design = dict(design or IMAGE_DESIGN)
    # the go pilot whose design the points share (every field the pilot records but k)
    same = [p for p in pilots() if p["decision"]["go"] and all(p["design"].get(f) == v for f, v in design.items())]
    pilot = same[-1] if same else None
    floors = random_floors()
    points = []
    for k in ks:
        cfg = resolve(LONG, {**design, "k": int(k)}, IMAGE_SEEDS[0])  # the trainer's config of the point
        hidden = int(cfg["hidden"])
        fl = floors.get((design["env"], int(k)))
        why, reasons = [], []
        if fl is None:
            why.append(f"no committed random floor of {design['env']} at k = {k} (`cli.py design --write`)")
        elif fl["ci"][1] >= 0.9:
            why.append(f"random actions already succeed in {fl['success_rate']:.0%} of episodes")
        else:
            reasons.append(f"random floor {fl['success_rate']:.3f} (upper 95 % bound {fl['ci'][1]:.3f}) leaves room")
        if pilot is not None and int(pilot["design"]["k"]) == int(k):
            st = pilot["decision"]["statistic"]
            if st >= 0.9:
                why.append(f"the pilot at this design ends at {st:.2f}, at the ceiling")
            else:
                reasons.append(
                    f"the pilot {pilot['name']} at this design: {pilot['decision']['reading']}, below the ceiling 0.9"
                )
        elif pilot is None:
            why.append("no pilot at this design passed its go rule")
        if int(cfg["d"]) > hidden:
            why.append(f"d {cfg['d']} above the width {hidden} caps rank(F B^T) below d")
        else:
            reasons.append(f"d {cfg['d']} <= width {hidden}: no rank cap, the same at every k")
        reasons.append(f"images against images at {int(cfg['steps']):,} updates for every k (claim 5 reads state runs)")
        points.append(
            {
                **design,
                "k": int(k),
                "random_floor": fl,
                "reasons": reasons,
                "check": "can decide" if not why else "cannot decide: " + "; ".join(why),
            }
        )
    return {"pilot": None if pilot is None else pilot["name"], "points": points}
