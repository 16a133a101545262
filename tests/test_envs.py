"""Batched torch point maze: invariants, and agreement with OGBench's MuJoCo point maze."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fb_core.envs import ActionRepeat, PointMaze, RBFEncoder
from fb_core.envs.pointmaze import CONTACT_RESIDUAL
from fb_core.errors import UsageError
from fb_core.maps import MAP_NAMES, MAPS, OGBENCH_MAZE_TYPE

F64 = torch.float64


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    """Small tensors: one intra-op thread is faster, and far faster on a loaded 2-core machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


# ------------------------------------------------------------------------------- invariants
def random_actions(n, steps, seed, hold=1, dtype=torch.float32):
    """(steps, n, 2) uniform actions in [-1, 1], each held for ``hold`` steps."""
    g = torch.Generator().manual_seed(seed)
    a = torch.rand(-(-steps // hold), n, 2, generator=g, dtype=dtype) * 2 - 1
    return a.repeat_interleave(hold, dim=0)[:steps]


@pytest.mark.parametrize("map_name", MAP_NAMES)
def test_never_inside_a_wall_and_success_terminates(map_name):
    env = PointMaze(map_name, num_envs=512, seed=1, max_steps=300)
    penetration = 0.0
    n_success = n_trunc = 0
    for a in random_actions(512, 1500, seed=2, hold=10) * 1.5:  # beyond [-1, 1]: clipped
        goal, steps_before = env.goal.clone(), env.steps.clone()
        res = env.step(a)
        assert not env.in_wall(res.final_obs).any()
        assert not env.in_wall(res.obs).any()
        dist = torch.linalg.vector_norm(res.final_obs - goal, dim=-1)
        assert torch.equal(res.success, dist <= 1.0)
        assert torch.equal(res.terminated, res.success)
        assert torch.equal(res.reward, res.success.float())
        assert torch.equal(res.goal, goal)
        assert torch.equal(res.truncated, ~res.success & (steps_before + 1 >= 300))
        done = res.terminated | res.truncated
        assert (env.steps[done] == 0).all() and (env.steps[~done] == steps_before[~done] + 1).all()
        assert torch.equal(res.obs[~done], res.final_obs[~done])
        # the ball's overlap with a wall never exceeds the resting level of the longest (diagonal)
        # step pushing into it: 0.2 sqrt(2) c / (1 - c) = 0.061 (0.043 for a face)
        penetration = max(penetration, 0.7 - env.wall_distance(res.final_obs.double()).min().item())
        n_success += int(res.success.sum())
        n_trunc += int(res.truncated.sum())
    assert penetration <= 0.2 * 2**0.5 * CONTACT_RESIDUAL / (1 - CONTACT_RESIDUAL) + 1e-4
    assert n_success > 0 and n_trunc > 0


def test_clipping_and_free_move():
    env = PointMaze("four-rooms", num_envs=3, dtype=F64)
    start = torch.tensor([[0.0, 0.0], [8.0, 8.0], [20.0, 4.0]], dtype=F64)
    env.reset_to(start, torch.full((3, 2), 100.0, dtype=F64))
    res = env.step(torch.tensor([[0.5, -0.25], [3.0, -7.0], [-1.0, 1.0]], dtype=F64))
    assert torch.allclose(
        res.final_obs, start + 0.2 * torch.tensor([[0.5, -0.25], [1.0, -1.0], [-1.0, 1.0]], dtype=F64)
    )


def test_physics_equals_generic_3x3_form():
    for map_name in MAP_NAMES:
        env = PointMaze(map_name, num_envs=1, dtype=F64)
        xy, a = near_wall_states(env, 1000, seed=3)
        assert torch.allclose(env.physics(xy, a), env.physics_generic(xy, a), atol=1e-12)


def test_corner_shortcut_gives_the_same_bits():
    """physics(shortcut=True) skips the corner program when no environment of the batch touches
    a corner (the masked step of the trainer does so on CPU since CONFIG_VERSION 3): in chunks
    of 4 near-wall states (some with, most without a corner contact) the result equals the
    full program's bit for bit, float32 as the trainer."""
    for map_name in MAP_NAMES:
        env = PointMaze(map_name, num_envs=1)
        xy, a = near_wall_states(env, 2000, seed=11)
        xy, a = xy.float(), a.float()
        full = env.physics(xy, a, shortcut=False)
        short = torch.cat([env.physics(xy[i : i + 4], a[i : i + 4], shortcut=True) for i in range(0, len(xy), 4)])
        assert torch.equal(short, full), map_name


def _face_and_corner_states(env):
    """Two float32 states with zero action: a ball whose penetration into the wall on its left is
    5e-6 (below the program's rounding slack of 100 epsilons) and a ball deep in a wall corner."""
    from fb_core.envs.pointmaze import BALL_RADIUS, MAZE_UNIT, OFFSET

    h = MAZE_UNIT / 2
    nb = env._nbr_walls.numpy()  # (R*C, 8): L, R, D, U, LD, RD, LU, RU
    cols = env.shape[1]
    cells = [tuple(c) for c in env.free_cells.tolist()]
    face = next(c for c in cells if nb[c[0] * cols + c[1], 0] == 1)  # a wall on the left
    corner = next(c for c in cells if nb[c[0] * cols + c[1], 4] == 1 and nb[c[0] * cols + c[1], [0, 2]].sum() == 0)
    centre = lambda c: (MAZE_UNIT * c[1] - OFFSET, MAZE_UNIT * c[0] - OFFSET)  # noqa: E731
    fx, fy = centre(face)
    cx, cy = centre(corner)
    xy = torch.tensor([[fx - h + BALL_RADIUS - 5e-6, fy], [cx - h + 0.3, cy - h + 0.3]], dtype=torch.float32)
    return xy, torch.zeros_like(xy)


@pytest.mark.parametrize("map_name", MAP_NAMES)
def test_a_rows_push_does_not_depend_on_its_batch(map_name):
    """A ball with a face contact and no corner contact gets the face push f whether or not
    another row of the batch touches a corner (CONFIG_VERSION 4: before, the corner program let
    a zero push win for penetrations below its slack, so a population member's trajectory
    depended, rarely, on its companions). Checked on the three paths: the program with and
    without the shortcut, and the NumPy step."""
    env = PointMaze(map_name, num_envs=1)
    xy, a = _face_and_corner_states(env)
    alone = env.physics(xy[:1], a[:1], shortcut=True)  # no corner in the batch: p + f
    assert not torch.equal(alone, xy[:1])  # the face push moves it
    for shortcut in (True, False):
        both = env.physics(xy, a, shortcut=shortcut)  # the corner row runs the program for both
        assert torch.equal(both[:1], alone), (map_name, shortcut)
        assert torch.equal(env.physics(xy[:1], a[:1], shortcut=shortcut), alone)
    assert torch.equal(torch.from_numpy(env.physics_numpy(xy.numpy(), a.numpy()))[:1], alone)
    # the masked step of a population: member 0's position alone and beside the corner ball
    outs = []
    for rows in (xy[:1], xy):
        e = PointMaze(map_name, num_envs=len(rows), auto_reset=False)
        e.reset_to(rows, torch.full_like(rows, 100.0))
        n = len(rows)
        res = e.step_masked(torch.zeros(n, 2), torch.full((n,), 3), 3, torch.full((n,), 1000))
        outs.append(res.final_obs[:1])
    assert torch.equal(outs[0], outs[1])


@pytest.mark.parametrize("dtype", [torch.float32, F64])
def test_numpy_cpu_path_equals_torch_physics(dtype):
    for map_name in MAP_NAMES:
        env = PointMaze(map_name, num_envs=1, dtype=dtype)
        xy, a = near_wall_states(env, 2000, seed=8)
        xy, a = xy.to(dtype), a.to(dtype)
        ours = torch.from_numpy(env.physics_numpy(xy.numpy(), a.numpy()))
        assert ours.dtype == dtype
        assert torch.allclose(ours, env.physics(xy, a), atol=1e-5 if dtype == torch.float32 else 1e-12)


def test_numpy_and_torch_loops_give_the_same_episodes():
    def run(numpy_on_cpu):
        env = ActionRepeat(PointMaze("maze", num_envs=300, seed=2, max_steps=200, dtype=F64), 7)
        env.base_env.numpy_on_cpu = numpy_on_cpu
        out = []
        for a in random_actions(300, 60, seed=3, dtype=F64):
            r = env.step(a)
            out.append(torch.cat([r.obs, r.final_obs, r.goal, r.reward[:, None], r.truncated[:, None].double()], 1))
        return torch.stack(out)

    assert torch.allclose(run(True), run(False), atol=1e-12)


@pytest.mark.parametrize("map_name", MAP_NAMES)
def test_reset_covers_every_free_cell_with_distinct_start_and_goal(map_name):
    env = PointMaze(map_name, num_envs=20000, seed=0)
    start, goal = env.pos, env.goal
    cs, cg = env.cell_of(start), env.cell_of(goal)
    assert (cs != cg).any(dim=1).all()
    assert ((start - cs.flip(1).double().mul(4).sub(4).float()).abs() <= 1.0).all()
    free = {tuple(c) for c in env.free_cells.tolist()}
    assert {tuple(c) for c in cs.tolist()} == free
    assert {tuple(c) for c in cg.tolist()} == free
    counts = torch.bincount(cs[:, 0] * env.shape[1] + cs[:, 1], minlength=env.shape[0] * env.shape[1])
    counts = counts[counts > 0].double()
    expected = 20000 / len(free)
    assert (counts - expected).abs().max() < 6 * expected**0.5  # uniform over free cells


def test_same_seed_same_episodes():
    def run(seed):
        env = PointMaze("maze", num_envs=64, seed=seed, max_steps=50)
        out = [env.reset()]
        for a in random_actions(64, 200, seed=5):
            r = env.step(a)
            out += [r.obs, r.goal]
        return torch.stack(out)

    assert torch.equal(run(7), run(7))
    assert not torch.equal(run(7), run(8))
    g1, g2 = torch.Generator().manual_seed(3), torch.Generator().manual_seed(3)
    env = PointMaze("large-maze", num_envs=1)
    s1, t1 = env.sample_tasks(100, g1)
    s2, t2 = env.sample_tasks(100, g2)
    assert torch.equal(s1, s2) and torch.equal(t1, t2)


@pytest.mark.parametrize("k", [1, 5, 10])
def test_action_repeat_equals_k_manual_steps(k):
    n, max_steps = 256, 97  # a limit that is not a multiple of k
    wrapped = ActionRepeat(PointMaze("four-rooms", num_envs=n, seed=4, max_steps=max_steps), k)
    manual = PointMaze("four-rooms", num_envs=n, seed=4, max_steps=max_steps, auto_reset=False)
    assert wrapped.k == k and wrapped.num_envs == n and wrapped.map_name == "four-rooms"
    wrapped.reset_to(manual.pos, manual.goal)
    for t, a in enumerate(random_actions(n, 40, seed=6)):
        manual.reset_to(wrapped.pos, wrapped.goal)
        manual.steps = wrapped.steps.clone()
        res = wrapped.step(a)
        pos = manual.pos.clone()
        success = torch.zeros(n, dtype=torch.bool)
        truncated = torch.zeros(n, dtype=torch.bool)
        active = torch.ones(n, dtype=torch.bool)
        for _ in range(k):  # k manual base steps; each env stops when its episode ends
            r = manual.step(a)
            pos = torch.where(active[:, None], r.final_obs, pos)
            success |= active & r.success
            truncated |= active & r.truncated
            active &= ~(r.success | r.truncated)
        assert torch.equal(res.final_obs, pos)
        assert torch.equal(res.success, success) and torch.equal(res.truncated, truncated)
        assert torch.equal(res.reward, success.float())
    # the time limit is counted in base steps: an unreachable goal is truncated after 97 base steps
    wrapped.reset_to(torch.tensor([0.0, 0.0]), torch.tensor([100.0, 100.0]))
    agent_steps = 0
    while True:
        agent_steps += 1
        r = wrapped.step(torch.zeros(n, 2))
        if r.truncated.all():
            break
    assert agent_steps == -(-max_steps // k)


def test_rbf_encoder():
    env = PointMaze("large-maze", num_envs=1000, seed=0)
    enc = RBFEncoder(env.bounds, n_per_axis=21)
    f = enc(env.pos)
    assert f.shape == (1000, 441)
    assert torch.allclose(f.sum(-1), torch.ones(1000), atol=1e-5)
    assert ((f == 0) | (f >= 1e-6)).all()  # no subnormals, no tiny features
    # the largest feature sits at the centre nearest to the position
    u = (env.pos - torch.tensor(env.bounds[::2])) / torch.tensor(
        [env.bounds[1] - env.bounds[0], env.bounds[3] - env.bounds[2]]
    )
    nearest = (u * 20).round().long().clamp(0, 20)
    assert torch.equal(f.argmax(-1), nearest[:, 0] * 21 + nearest[:, 1])
    assert enc(torch.zeros(3, 5, 2)).shape == (3, 5, 441)


def test_bad_input():
    with pytest.raises(UsageError, match="invalid env"):
        PointMaze("mazee")
    env = PointMaze("maze", num_envs=2)
    with pytest.raises(UsageError, match="inside a wall"):
        env.reset_to(torch.tensor([[-4.0, 0.0], [0.0, 0.0]]), torch.zeros(2, 2))
    with pytest.raises(UsageError, match="action shape"):
        env.step(torch.zeros(3, 2))


# --------------------------------------------------------------------- agreement with OGBench
ogbench = pytest.importorskip("ogbench")
from fb_core.envs.ogbench_backend import (  # noqa: E402
    OGBenchPointMaze,
    make_ogbench_env,
    make_raw_env,
    measure_contact_residual,
    step_from,
)


def test_maps_equal_installed_ogbench_maps():
    for name, maze_type in OGBENCH_MAZE_TYPE.items():
        if maze_type is None:
            continue
        env = make_raw_env(name)
        ours = np.array([[1 if ch == "#" else 0 for ch in row] for row in MAPS[name]])
        assert np.array_equal(env.maze_map, ours), name
    four = make_raw_env("four-rooms")
    blocks = {four.model.geom(g).name for g in range(four.model.ngeom)} - {"floor", "pointbody", "target"}
    assert blocks == {f"block_{i}_{j}" for i, j in np.argwhere(np.array(four.maze_map) == 1)}
    assert np.array_equal(
        four.maze_map, np.array([[1 if ch == "#" else 0 for ch in row] for row in MAPS["four-rooms"]])
    )


def test_contact_residual_measured_in_mujoco():
    m = measure_contact_residual()
    # constant over penetration depths 0.01 .. 0.28, and equal to the constant of the torch model
    assert m["c_max"] - m["c_min"] < 1e-6
    assert abs(m["c"] - CONTACT_RESIDUAL) < 1e-5, m


def near_wall_states(env, n, seed):
    """n valid positions (in a free cell, at most resting overlap with walls) in the arena,
    half of them within 0.2 of a wall, and uniform actions: ((n, 2), (n, 2)) float64."""
    g = torch.Generator().manual_seed(seed)
    b = env.bounds
    low = torch.tensor([b[0], b[2]], dtype=F64)
    span = torch.tensor([b[1] - b[0], b[3] - b[2]], dtype=F64)
    xy = torch.rand(20 * n, 2, generator=g, dtype=F64) * span + low
    ok = ~env.in_wall(xy)
    rest = 0.2 * CONTACT_RESIDUAL / (1 - CONTACT_RESIDUAL)
    ok &= env.wall_distance(xy) >= 0.7 - rest
    near = env.wall_distance(xy) < 0.9  # the ball within 0.2 of a wall
    xy = torch.cat([xy[ok & near][: n // 2], xy[ok & ~near][: n - n // 2]])
    a = torch.rand(len(xy), 2, generator=g, dtype=F64) * 2 - 1
    return xy, a


@pytest.mark.parametrize("map_name", MAP_NAMES)
def test_one_step_agreement_by_number_of_contacts(map_name):
    env = PointMaze(map_name, num_envs=1, dtype=F64)
    raw = make_raw_env(map_name)
    raw.reset(seed=0)
    xy, a = near_wall_states(env, 2000, seed=11)
    ours = env.physics(xy, a).numpy()
    mj = np.stack([step_from(raw, x, u) for x, u in zip(xy.numpy(), a.numpy())])
    err = np.abs(ours - mj).max(axis=1)
    contacts = env.contacts(xy, a).numpy()
    assert (contacts == 0).sum() > 300 and (contacts == 1).sum() > 200 and (contacts >= 2).sum() > 5
    assert err[contacts == 0].max() <= 1e-6
    assert err[contacts == 1].max() <= 1e-4
    assert err[contacts >= 2].max() <= 0.1  # corners and seams: per-axis max of the pushes


def wall_sliding_actions(steps):
    """(steps, 2): long diagonal pushes (slide along walls into corners), then random held actions."""
    pushes = torch.tensor([[1.0, 0.3], [0.2, 1.0], [-1.0, -0.4], [-0.3, 1.0], [1.0, -1.0], [-1.0, 1.0]], dtype=F64)
    slide = pushes.repeat_interleave(60, dim=0)
    return torch.cat([slide, random_actions(1, steps - len(slide), seed=21, hold=10, dtype=F64)[:, 0]])


@pytest.mark.parametrize("map_name", MAP_NAMES)
def test_open_loop_1000_steps_with_wall_sliding_and_corners(map_name):
    start = {"four-rooms": (4.0, 4.0), "maze": (0.0, 0.0), "large-maze": (12.0, 8.0)}[map_name]
    actions = wall_sliding_actions(1000)  # (1000, 2)
    far = torch.tensor([[1e3, 1e3]], dtype=F64)  # unreachable goal: no episode end
    ours = PointMaze(map_name, num_envs=1, dtype=F64, max_steps=10**6, auto_reset=False)
    ref = OGBenchPointMaze(map_name, num_envs=1, dtype=F64, max_steps=10**6, auto_reset=False)
    ours.reset_to(torch.tensor([start], dtype=F64), far)
    ref.reset_to(torch.tensor([start], dtype=F64), far)
    traj_ours, traj_ref, contacts, one_step = [], [], [], []
    for a in actions:
        prev_ref = ref.pos
        traj_ours.append(ours.step(a[None]).final_obs[0])
        traj_ref.append(ref.step(a[None]).final_obs[0])
        # one step of the torch model from MuJoCo's own state
        p = prev_ref
        one_step.append((ours.physics(p, a[None])[0] - traj_ref[-1]).abs().max().item())
        contacts.append(int(ours.contacts(p, a[None])[0]))
    traj_ours, traj_ref = torch.stack(traj_ours), torch.stack(traj_ref)
    contacts, one_step = np.array(contacts), np.array(one_step)
    assert (contacts == 1).sum() > 100 and (contacts >= 2).sum() > 5  # it did slide along walls and into corners
    assert one_step[contacts == 0].max() <= 1e-6
    assert one_step[contacts == 1].max() <= 1e-4
    assert torch.linalg.vector_norm(traj_ours - traj_ref, dim=-1).max() <= 0.3


def test_ogbench_backend_api_and_reset_protocol():
    ref = make_ogbench_env("four-rooms", num_envs=3, seed=5, max_steps=20, dtype=F64)
    ours = PointMaze("four-rooms", num_envs=3, seed=5, max_steps=20, dtype=F64)
    assert torch.allclose(torch.as_tensor(ref.pos), ours.pos)
    assert torch.allclose(torch.as_tensor(ref.goal), ours.goal)
    for a in random_actions(3, 45, seed=1, hold=5, dtype=F64):
        r1, r2 = ref.step(a), ours.step(a)
        assert r1.obs.shape == (3, 2) and r1.success.dtype == torch.bool
        assert torch.equal(r1.truncated, r2.truncated)
        assert torch.allclose(r1.goal, r2.goal)
    assert torch.equal(ref.cell_of(ref.reset()), ours.cell_of(torch.as_tensor(ref.pos)))
    with pytest.raises(UsageError, match="inside a wall"):
        ref.reset_to(torch.tensor([[-4.0, 0.0]] * 3), torch.zeros(3, 2))


def test_hundred_thousand_envs_in_one_step():
    env = ActionRepeat(PointMaze("large-maze", num_envs=100_000, seed=0), 5)
    res = env.step(torch.rand(100_000, 2, generator=torch.Generator().manual_seed(0)) * 2 - 1)
    assert res.obs.shape == (100_000, 2) and res.reward.shape == (100_000,)
    assert not env.in_wall(res.final_obs).any()


def test_float32_default_close_to_float64():
    e32 = PointMaze("maze", num_envs=2000, seed=9)
    e64 = PointMaze("maze", num_envs=2000, seed=9, dtype=F64)
    e64.reset_to(e32.pos.double(), e32.goal.double())
    assert e32.pos.dtype == torch.float32 and e32.goal.dtype == torch.float32
    for a in random_actions(2000, 50, seed=4, hold=10):
        r32, r64 = e32.step(a), e64.step(a.double())
        live = ~(r32.terminated | r32.truncated | r64.terminated | r64.truncated)
        assert (r32.final_obs.double() - r64.final_obs)[live].abs().max() < 1e-3
        e64.reset_to(e32.pos.double(), e32.goal.double())
        e64.steps = e32.steps.clone()
