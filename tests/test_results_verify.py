"""`results verify` (fb_core/results/verify.py): a retrain equals a committed bundle bit for bit;
a trainer change that moves a number, or a bundle whose number was edited, fails with the
field named; bad input exits 2 with one line; a covering sample covers every code path.

The committed-bundle check reads conftest's reduced_bundle_check (results/reduced.tar.gz's
covering sample, retrained once per session and shared with the book's fixture); the others use
a bundle of two tiny runs made here."""

import itertools
import json
import tarfile
from pathlib import Path

import pytest

import cli
from fb_core.experiments.backend import run_id
from fb_core.experiments.executors import train_population
from fb_core.results import bundle as B
from fb_core.results import verify as V
from fb_core.train.config import config_to_dict, make_config

ROOT = Path(__file__).resolve().parents[1]
TINY = dict(
    steps=24,
    warmup_steps=8,
    hidden=16,
    d=8,
    batch_size=16,
    eval_interval=12,
    checkpoint_interval=12,
    eval_episodes=4,
    diag_batch=32,
    max_steps=40,
    rbf_per_axis=5,
    replay_size=1000,
)

pytestmark = pytest.mark.usefixtures("torch_one_thread")


def write_bundle(path: Path, store_root: Path, rids, edit=None) -> Path:
    """A bundle of the store's runs in export_bundle's format (every packed and artifact
    file, and spectrum.json); `edit(name, data) -> data` rewrites a member before its
    checksums are taken (the marker's too, so that only the edited number is off)."""
    runs, payload = {}, []
    for rid in rids:
        d = store_root / rid
        data = {
            n: (d / n).read_bytes() for n in ("config.json", "summary.json", "metrics.jsonl", "model.pt", "replay.pt")
        }
        data["spectrum.json"] = B._spectrum_bytes(d)
        if edit:
            data = {n: edit(n, b) for n, b in data.items()}
        marker = json.loads((d / B.MARKER).read_text())
        marker["files"] = {n: B._sha256(data[n]) for n in marker["files"]}
        data[B.MARKER] = edit(B.MARKER, json.dumps(marker).encode()) if edit else json.dumps(marker).encode()
        runs[rid] = {"files": {n: B._sha256(b) for n, b in data.items()}, "studies": []}
        payload += [(f"runs/{rid}/{n}", b) for n, b in data.items()]
    manifest = {
        "bundle_version": B.BUNDLE_VERSION,
        "kind": "fb-core results bundle",
        "profile": "reduced",
        "slice": None,
        "code": {"commit": None},
        "trainer_version": 4,
        "devices": ["cpu"],
        "runs": runs,
        "missing": [],
    }
    with tarfile.open(path, "w:gz") as tar:
        B._add(tar, B.MANIFEST, json.dumps(manifest).encode())
        for name, data in payload:
            B._add(tar, name, data)
    return path


@pytest.fixture(scope="module")
def tiny_bundle(tmp_path_factory):
    """A bundle of two tiny runs (k 1 and k 3) trained here, and the store they came from."""
    import torch

    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        tmp = tmp_path_factory.mktemp("tiny")
        configs = [config_to_dict(make_config("reduced", **TINY, k=k, seed=k)) for k in (1, 3)]
        for cfg in configs:  # one population each, as verify trains them (the plan never changes a number)
            out = train_population(tmp / "store", [cfg], progress=False, log=lambda m: None)
            assert out[0]["outcome"] == "trained", out
    finally:
        torch.set_num_threads(old)
    rids = [run_id(c) for c in configs]
    return write_bundle(tmp / "tiny.tar.gz", tmp / "store", rids), tmp / "store", rids


def verify(argv, capsys):
    code = cli.main(["results", "verify", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_a_retrain_equals_the_tiny_bundle_in_every_file(tiny_bundle, capsys, tmp_path):
    path, _, rids = tiny_bundle
    code, out, err = verify([path, "--all", "--scratch", tmp_path], capsys)
    assert code == 0, out + err
    for rid in rids:
        line = next(x for x in out.splitlines() if x.startswith(f"run {rid}"))
        assert (
            ": equal (" in line
            and "model.pt 3 tensors" in line
            and "replay.pt" in line
            and "spectrum.json" in line
            and "metrics.jsonl 2 rows" in line
        ), line
    assert out.splitlines()[-1].startswith(f"verify {path}: all 2 run(s) checked equal the bundle bit for bit")
    assert "population 1 of 2" in err  # progress, on stderr
    assert list(tmp_path.iterdir()) == []  # the scratch store is gone


def test_a_trainer_change_that_moves_a_number_makes_verify_fail(tiny_bundle, capsys, tmp_path, monkeypatch):
    """Issue 42: an Adam step that scales the gradients by 1 + 2^-10 (what a changed loss or
    optimiser would do, without a CONFIG_VERSION bump) no longer reproduces the bundle."""
    import fb_core.fb.agent as agent

    path, _, rids = tiny_bundle
    real = agent.adam_step
    monkeypatch.setattr(
        agent,
        "adam_step",
        lambda states, params, grads, active: real(states, params, [g * (1 + 2**-10) for g in grads], active),
    )
    code, out, err = verify([path, "--runs", rids[0], "--scratch", tmp_path], capsys)
    assert code == 1, out + err
    line = next(x for x in out.splitlines() if x.startswith(f"run {rids[0]}"))
    assert ": differs at " in line and " vs retrained " in line and "more field" in line, line
    assert out.splitlines()[-1].startswith(
        f"verify {path}: 1 of 1 run(s) checked differ from the bundle: {rids[0]} (differs)"
    ), out


def test_an_edited_number_in_a_bundle_is_reported_with_both_values(tiny_bundle, capsys, tmp_path):
    _, store, rids = tiny_bundle

    def edit(name, data):
        if name != "summary.json":
            return data
        s = json.loads(data)
        s["bellman_error"] = 1.25
        return json.dumps(s).encode()

    path = write_bundle(tmp_path / "edited.tar.gz", store, rids[:1], edit)
    true = json.loads((store / rids[0] / "summary.json").read_text())["bellman_error"]
    code, out, err = verify([path, "--scratch", tmp_path], capsys)  # the default: a covering sample
    assert code == 1, out + err
    assert f"differs at summary.json: bellman_error: bundle 1.25 vs retrained {true!r}" in out, out


def test_a_run_stale_under_todays_code_is_a_difference_and_is_not_trained(tiny_bundle, capsys, tmp_path):
    _, store, rids = tiny_bundle

    def edit(name, data):  # a recorded configuration that today's code resolves to another id
        if name != B.MARKER:
            return data
        marker = json.loads(data)
        marker["config"]["hidden"] = 18
        return json.dumps(marker).encode()

    path = write_bundle(tmp_path / "stale.tar.gz", store, rids[:1], edit)
    code, out, err = verify([path, "--all"], capsys)
    assert code == 1, out + err
    assert f"run {rids[0]} (" in out and ": stale: cannot be retrained as recorded: its config hashes to " in out, out
    assert "population" not in err  # nothing trained


@pytest.mark.slow
@pytest.mark.xdist_group("book")  # the worker of the book's module, which reads the same session fixture
def test_the_reduced_bundles_covering_sample_is_retrained_bit_for_bit(reduced_bundle_check):
    """The committed results/reduced.tar.gz reproduces under today's code: its default covering
    sample, retrained once per session by conftest's reduced_bundle_check (the book's fixture
    imports the bundle only after it), equals the bundle in every recorded number, the weights,
    the replay subsample and the spectrum among them; it covers every code path of the bundle,
    and none of its runs needs its recorded population (all were trained below 8 environments)."""
    check = reduced_bundle_check
    every = set().union(*(r.paths for r in check.runs))
    assert check.sample is not None and check.sample.uncovered == set() and check.sample.covered == every
    assert {("file", n) for n in ("model.pt", "replay.pt", "spectrum.json")} <= every
    assert {f for f, _ in every} >= {"k", "env", "obs", "precision", "file"}
    assert [c.run_id for c in check.report.checks] == [r.run_id for r in check.chosen]
    # the bundle's runs were trained in populations below 8 environments (profiles.REDUCED.max_population 7): no
    # run of it is retrained as a recorded population (tests of recorded_populations craft one)
    assert {r.population for r in check.chosen if r.population} == set()
    assert check.report.ok, "\n".join(check.lines)
    compared = " ".join(x for c in check.report.checks for x in c.compared)
    assert "model.pt 3 tensors" in compared and "replay.pt" in compared and "spectrum.json" in compared, compared
    assert all(
        line.startswith(f"run {c.run_id} (") and ": equal (" in line
        for c, line in zip(sorted(check.report.checks, key=lambda c: c.run_id), sorted(check.lines))
    )


def test_a_population_of_8_environments_is_where_a_members_actions_depend_on_it():
    """Why verify retrains a run of a recorded population of at least PLAN_SENSITIVE_ENVS
    environments in that population (fb_core/results/verify.py): the actor's tanh of a member's
    action (one environment: 2 values) equals the member's own alone in every population below 8
    members, and not in every one from 8 on (ATen's vector code takes chunks of 16 float32
    values). When the trainer stops depending on it, this fails: lower the rule then."""
    import torch

    from fb_core.fb.layers import tanh

    g = torch.Generator().manual_seed(0)
    differ = {}
    for G in (1, 2, V.PLAN_SENSITIVE_ENVS - 1, V.PLAN_SENSITIVE_ENVS, 2 * V.PLAN_SENSITIVE_ENVS):
        xs = [torch.randn(G, 1, 2, generator=g) * 2 for _ in range(200)]
        differ[G] = sum(not torch.equal(tanh(x)[i], tanh(x[i : i + 1].clone())[0]) for x in xs for i in range(G))
    assert differ[1] == differ[2] == differ[V.PLAN_SENSITIVE_ENVS - 1] == 0, differ
    assert differ[V.PLAN_SENSITIVE_ENVS] > 0 and differ[2 * V.PLAN_SENSITIVE_ENVS] > 0, differ


def _summary_files(size, wall, cost=10.0):
    return {"summary.json": json.dumps({"population_size": size, "wall_s": wall}).encode(), B.MARKER: b"{}"}


def test_recorded_populations_are_found_whole_and_in_training_order():
    """A plan-sensitive population is the runs of one population_size and wall_s (and shape) when
    the bundle holds all of them, ordered by k (stably, as the sweep orders a population); a
    smaller population, or one the bundle holds only in part, is none."""
    cfg = lambda k, seed, **kw: {"env": "maze", "k": k, "seed": seed, "d": 50, **kw}  # noqa: E731
    ks = [50, 1, 10, 1, 3, 50, 10, 3]
    runs = [(f"{i:016x}", cfg(k, i), _summary_files(8, 100.0)) for i, k in enumerate(ks)]
    runs += [(f"{100 + i:016x}", cfg(1, i), _summary_files(7, 50.0)) for i in range(7)]  # 7 environments: alone
    runs += [(f"{200 + i:016x}", cfg(1, i), _summary_files(8, 60.0)) for i in range(5)]  # a part of a population
    runs += [(f"{300 + i:016x}", cfg(1, i, num_envs=2), _summary_files(4, 70.0)) for i in range(4)]  # 8 environments
    pops = V.recorded_populations({"profile": None}, runs)
    first = tuple(rid for rid, c, _ in sorted(runs[:8], key=lambda r: (r[1]["k"], r[0])))
    assert [pops[rid] for rid, _, _ in runs[:8]] == [first] * 8 and [runs[int(r, 16)][1]["k"] for r in first] == sorted(
        ks
    )
    assert not any(r in pops for r, _, _ in runs[8:20])
    assert all(len(pops[r]) == 4 for r, _, _ in runs[20:])


def test_a_recorded_population_is_one_pick_of_the_sample_and_named_runs_bring_their_companions():
    pop = tuple(f"{i:016x}" for i in range(8))
    runs = [
        V.BundleRun(rid, {"env": "large-maze", "k": 1 + i % 3}, {"summary.json": b"{}"}, 1.0, pop)
        for i, rid in enumerate(pop)
    ]
    runs += [
        V.BundleRun(f"{20:016x}", {"env": "four-rooms", "k": 1}, {"summary.json": b"{}", "model.pt": b""}, 3.0),
        V.BundleRun(f"{21:016x}", {"env": "four-rooms", "k": 1}, {"summary.json": b"{}"}, 1.0),
    ]
    chosen, s = V.select_runs(runs)
    assert [r.run_id for r in chosen] == list(pop) + [f"{20:016x}"] and s.cost == 11.0 and s.uncovered == set()
    one, s1 = V.select_runs(runs, sample=1)  # one pick: the population (the most paths), all 8 of it
    assert (
        [r.run_id for r in one] == list(pop)
        and s.cover_size == 2
        and s1.uncovered == {("env", "four-rooms"), ("file", "model.pt")}
    )
    named, _ = V.select_runs(runs, ids=[pop[3], f"{21:016x}"])
    assert [r.run_id for r in named] == list(pop) + [f"{21:016x}"]
    # what verify trains: a recorded population whole and in order; others by k, below 8 environments each
    tiny = [
        config_to_dict(make_config("reduced", **TINY, k=k, seed=s)) for k, s in [(1, i) for i in range(9)] + [(3, 0)]
    ]
    recorded = [V.BundleRun(run_id(c), c, {}, 1.0) for c in tiny]
    trained = V._populations(recorded, V.DEFAULT_BACKEND)
    assert [len(p) for p in trained] == [V.PLAN_SENSITIVE_ENVS - 1, 2, 1] and trained[2][0]["k"] == 3
    ids = tuple(run_id(c) for c in reversed(tiny[:8]))
    as_trained = [V.BundleRun(run_id(c), c, {}, 1.0, ids if run_id(c) in ids else ()) for c in tiny]
    trained = V._populations(as_trained, V.DEFAULT_BACKEND)
    assert [tuple(run_id(c) for c in p) for p in trained][0] == ids and [len(p) for p in trained] == [8, 1, 1]


def test_each_kind_of_recorded_file_is_a_code_path_of_the_sample():
    """A run recording weights is chosen over a cheaper one that does not: model.pt and replay.pt
    are compared tensor by tensor and spectrum.json derived again, code no other run exercises."""
    cands = [(f"{i:016x}", {"env": "four-rooms", "k": 1}, c) for i, c in enumerate((1.0, 6.0, 2.0, 3.0))]
    files = {
        f"{0:016x}": ["config.json", "summary.json", B.MARKER],
        f"{1:016x}": ["config.json", "summary.json", "model.pt", "spectrum.json", B.MARKER],
        f"{2:016x}": ["config.json", "summary.json", "model.pt", B.MARKER],
        f"{3:016x}": ["config.json", "summary.json", "spectrum.json", B.MARKER],
    }
    assert V.choose_sample(cands).chosen == [f"{0:016x}"]  # without the files: the cheapest
    paths = {rid: V.code_paths(cfg, files[rid]) for rid, cfg, _ in cands}
    s = V.choose_sample(cands, paths=paths)
    assert sorted(s.chosen) == [f"{2:016x}", f"{3:016x}"] and s.cost == 5.0 and s.uncovered == set()
    assert ("file", B.MARKER) not in s.covered and ("file", "model.pt") in s.covered
    one = V.choose_sample(cands, 1, paths=paths)  # one run: the most paths (the one with both files)
    assert one.chosen == [f"{1:016x}"] and one.uncovered == set() and one.cover_size == 1


@pytest.mark.parametrize(
    "argv,names",
    [
        (["{tmp}/none.tar.gz"], "FILE"),
        (["{tmp}/file.txt"], "bundle"),
        (["{tiny}", "--runs", "0123456789abcdef"], "--runs"),
        (["{tiny}", "--sample", "0"], "sample"),
        (["{tiny}", "--sample", "x"], "sample"),
        (["{tiny}", "--sample", "2", "--all"], "--all"),
        (["{tiny}", "--threads", "0"], "threads"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(argv, names, tiny_bundle, capsys, tmp_path):
    (tmp_path / "file.txt").write_text("not a bundle\n")
    before = sorted(tmp_path.rglob("*"))
    argv = [a.replace("{tmp}", str(tmp_path)).replace("{tiny}", str(tiny_bundle[0])) for a in argv]
    try:
        code, out, err = verify([*argv, "--scratch", tmp_path], capsys)
    except SystemExit as exc:  # argparse's own errors (two exclusive options)
        code, (out, err) = exc.code, capsys.readouterr()
    assert code == 2, (argv, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cli.py") and names in lines[0], err
    assert "Traceback" not in out + err
    if names == "--runs":  # the valid choices are named
        assert all(rid in lines[0] for rid in tiny_bundle[2]), lines[0]
    assert sorted(tmp_path.rglob("*")) == before


def _configs():
    """A crafted bundle of 18 runs: 3 environments, 2 observation types, 3 k, 2 precisions."""
    out = []
    for i, (env, obs, k) in enumerate(
        itertools.product(("four-rooms", "maze", "large-maze"), ("state", "pixels"), (1, 10, 50))
    ):
        cost = 10.0 * k**0.5 * (3 if obs == "pixels" else 1) * (1 + i % 4)
        out.append(
            (
                f"{i:016x}",
                {
                    "env": env,
                    "obs": obs,
                    "k": k,
                    "precision": ("fp32", "bf16")[i % 2],
                    "seed": i % 3,
                    "gamma": 0.95,
                    "sim": "device",
                },
                cost,
            )
        )
    return out


def _brute_force(cands):
    """{covered paths (frozenset): (least cost, fewest runs)} over all 2^18 subsets."""
    items = sorted(set().union(*(V.code_paths(c) for _, c, _ in cands)), key=str)
    bits = [sum(1 << items.index(p) for p in V.code_paths(c)) for _, c, _ in cands]
    n = len(cands)
    cov, cost = [0] * (1 << n), [0.0] * (1 << n)
    best: dict = {}
    for m in range(1, 1 << n):
        low = (m & -m).bit_length() - 1
        cov[m], cost[m] = cov[m & (m - 1)] | bits[low], cost[m & (m - 1)] + cands[low][2]
        c, k = best.get(cov[m], (float("inf"), n + 1))
        best[cov[m]] = (min(c, cost[m]), min(k, bin(m).count("1")))
    return {frozenset(p for i, p in enumerate(items) if key >> i & 1): v for key, v in best.items()}


def test_the_sample_covers_every_k_env_obs_and_precision_at_the_least_cost():
    cands = _configs()
    every = set().union(*(V.code_paths(c) for _, c, _ in cands))
    assert {f for f, _ in every} >= {"k", "env", "obs", "precision", "sim"}
    cost = {r: c for r, _, c in cands}
    s = V.choose_sample(cands)
    assert s.exact and s.uncovered == set() and s.covered == every
    assert s.cost == pytest.approx(sum(cost[r] for r in s.chosen)) and s.cost_all == pytest.approx(sum(cost.values()))
    brute = _brute_force(cands)
    assert s.cost == pytest.approx(brute[frozenset(every)][0])  # no cover is cheaper
    assert s.cover_size == min(n for cov, (_, n) in brute.items() if cov == every) == 3  # 3 k: at least 3 runs
    # fewer runs than a cover: the most paths (and the cheapest such), the rest named
    for n in (1, 2):
        few = V.choose_sample(cands, n)
        most = max(len(cov) for cov, (_, k) in brute.items() if k <= n)
        assert len(few.chosen) == n and len(few.covered) == most and few.uncovered == every - few.covered
        # (the least cost of covering `most` paths with exactly n runs: subsets of n runs, brute force)
        least = min(
            sum(c for _, _, c in sub)
            for sub in itertools.combinations(cands, n)
            if len(set().union(*(V.code_paths(x) for _, x, _ in sub))) == most
        )
        assert few.cost == pytest.approx(least)
    text = V.describe_paths(V.choose_sample(cands, 1).uncovered, every)
    assert all(f"{f} " in text for f in ("k", "env", "obs", "precision")), text
    # more: the cheapest cover, then the cheapest others
    more = V.choose_sample(cands, len(s.chosen) + 2)
    assert more.chosen[: len(s.chosen)] == s.chosen and len(more.chosen) == len(s.chosen) + 2
    assert (
        more.chosen[len(s.chosen) :] == sorted((r for r in cost if r not in s.chosen), key=lambda r: (cost[r], r))[:2]
    )
    # greedy (many varying paths) still covers everything
    V_exact, V.EXACT_PATHS = V.EXACT_PATHS, 0
    try:
        g = V.choose_sample(cands)
    finally:
        V.EXACT_PATHS = V_exact
    assert not g.exact and g.uncovered == set()
    # one run per path value is not needed when runs share every path: the cheapest one
    same = [(f"{i:016x}", {"env": "maze", "k": 1}, c) for i, c in enumerate((3.0, 1.0, 2.0))]
    assert V.choose_sample(same).chosen == [f"{1:016x}"]


def test_only_timings_and_the_plan_are_ignored():
    """Every ignored field is one the trainer writes into a summary as timing or plan (its
    finalise), and test_train's own list of volatile fields is the same."""
    import inspect

    from fb_core.train import trainer

    src = inspect.getsource(trainer.PopulationTrainer.finalise)
    assert all(f'"{f}"' in src for f in V.IGNORED_FIELDS)
    assert all(why.startswith(("timing:", "plan:")) for why in V.IGNORED_FIELDS.values())
    import ast

    tree = ast.parse((ROOT / "tests" / "test_train.py").read_text())
    volatile = next(
        ast.literal_eval(n.value)
        for n in tree.body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "VOLATILE"
    )
    assert set(V.IGNORED_FIELDS) == set(volatile)
    diffs, new = [], []
    V.diff_values(
        {"a": 1.0, "wall_s": 3, "b": [1, 2], "c": {"x": True}},
        {"a": 1.0, "wall_s": 4, "b": [1, 3], "c": {"x": 1}, "d": 0},
        "summary.json:",
        diffs,
        new,
        ignore=V.IGNORED_FIELDS,
    )
    assert diffs == [("summary.json: b[1]", 2, 3), ("summary.json: c.x", True, 1)] and new == ["summary.json: d"]
