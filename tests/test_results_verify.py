"""`results verify` (fb_core/results/verify.py): a retrain equals a committed bundle bit for bit;
a trainer change that moves a number, or a bundle whose number was edited, fails with the
field named; bad input exits 2 with one line; a covering sample covers every code path.

The committed-bundle check retrains the cheapest run of results/reduced.tar.gz that carries
weights (about 70 s of one CPU core); the others use a bundle of two tiny runs made here."""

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
REDUCED = ROOT / "results" / "reduced.tar.gz"
TINY = dict(steps=24, warmup_steps=8, hidden=16, d=8, batch_size=16, eval_interval=12, checkpoint_interval=12,
            eval_episodes=4, diag_batch=32, max_steps=40, rbf_per_axis=5, replay_size=1000)

pytestmark = pytest.mark.usefixtures("torch_one_thread")


def write_bundle(path: Path, store_root: Path, rids, edit=None) -> Path:
    """A bundle of the store's runs in export_bundle's format (every packed and artifact
    file, and spectrum.json); `edit(name, data) -> data` rewrites a member before its
    checksums are taken (the marker's too, so that only the edited number is off)."""
    runs, payload = {}, []
    for rid in rids:
        d = store_root / rid
        data = {n: (d / n).read_bytes() for n in ("config.json", "summary.json", "metrics.jsonl", "model.pt",
                                                  "replay.pt")}
        data["spectrum.json"] = B._spectrum_bytes(d)
        if edit:
            data = {n: edit(n, b) for n, b in data.items()}
        marker = json.loads((d / B.MARKER).read_text())
        marker["files"] = {n: B._sha256(data[n]) for n in marker["files"]}
        data[B.MARKER] = edit(B.MARKER, json.dumps(marker).encode()) if edit else json.dumps(marker).encode()
        runs[rid] = {"files": {n: B._sha256(b) for n, b in data.items()}, "studies": []}
        payload += [(f"runs/{rid}/{n}", b) for n, b in data.items()]
    manifest = {"bundle_version": B.BUNDLE_VERSION, "kind": "fb-core results bundle", "profile": "reduced",
                "slice": None, "code": {"commit": None}, "trainer_version": 4, "devices": ["cpu"], "runs": runs,
                "missing": []}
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
        assert ": equal (" in line and "model.pt 3 tensors" in line and "replay.pt" in line \
            and "spectrum.json" in line and "metrics.jsonl 2 rows" in line, line
    assert out.splitlines()[-1].startswith(f"verify {path}: all 2 run(s) checked equal the bundle bit for bit")
    assert "population 1 of 2" in err  # progress, on stderr
    assert list(tmp_path.iterdir()) == []  # the scratch store is gone


def test_a_trainer_change_that_moves_a_number_makes_verify_fail(tiny_bundle, capsys, tmp_path, monkeypatch):
    """Issue 42: an Adam step that scales the gradients by 1 + 2^-10 (what a changed loss or
    optimiser would do, without a CONFIG_VERSION bump) no longer reproduces the bundle."""
    import fb_core.fb.agent as agent

    path, _, rids = tiny_bundle
    real = agent.adam_step
    monkeypatch.setattr(agent, "adam_step", lambda states, params, grads, active: real(
        states, params, [g * (1 + 2**-10) for g in grads], active))
    code, out, err = verify([path, "--runs", rids[0], "--scratch", tmp_path], capsys)
    assert code == 1, out + err
    line = next(x for x in out.splitlines() if x.startswith(f"run {rids[0]}"))
    assert ": differs at " in line and " vs retrained " in line and "more field" in line, line
    assert out.splitlines()[-1].startswith(f"verify {path}: 1 of 1 run(s) checked differ from the bundle: "
                                           f"{rids[0]} (differs)"), out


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
def test_the_cheapest_reduced_run_with_weights_is_retrained_bit_for_bit(capsys, tmp_path):
    _, runs, _ = V.bundle_runs(REDUCED)
    cheapest = min((r for r in runs if "model.pt" in r.files), key=lambda r: (r.cost, r.run_id))
    code, out, err = verify([REDUCED, "--runs", cheapest.run_id, "--scratch", tmp_path], capsys)
    assert code == 0, out + err
    assert f"run {cheapest.run_id} (" in out and "model.pt 3 tensors" in out, out


@pytest.mark.parametrize("argv,names", [
    (["{tmp}/none.tar.gz"], "FILE"),
    (["{tmp}/file.txt"], "bundle"),
    (["{tiny}", "--runs", "0123456789abcdef"], "--runs"),
    (["{tiny}", "--sample", "0"], "sample"),
    (["{tiny}", "--sample", "x"], "sample"),
    (["{tiny}", "--sample", "2", "--all"], "--all"),
    (["{tiny}", "--threads", "0"], "threads"),
])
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
    for i, (env, obs, k) in enumerate(itertools.product(("four-rooms", "maze", "large-maze"), ("state", "pixels"),
                                                        (1, 10, 50))):
        cost = 10.0 * k ** 0.5 * (3 if obs == "pixels" else 1) * (1 + i % 4)
        out.append((f"{i:016x}", {"env": env, "obs": obs, "k": k, "precision": ("fp32", "bf16")[i % 2],
                                  "seed": i % 3, "gamma": 0.95, "sim": "device"}, cost))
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
        least = min(sum(c for _, _, c in sub) for sub in itertools.combinations(cands, n)
                    if len(set().union(*(V.code_paths(x) for _, x, _ in sub))) == most)
        assert few.cost == pytest.approx(least)
    text = V.describe_paths(V.choose_sample(cands, 1).uncovered, every)
    assert all(f"{f} " in text for f in ("k", "env", "obs", "precision")), text
    # more: the cheapest cover, then the cheapest others
    more = V.choose_sample(cands, len(s.chosen) + 2)
    assert more.chosen[: len(s.chosen)] == s.chosen and len(more.chosen) == len(s.chosen) + 2
    assert more.chosen[len(s.chosen):] == sorted((r for r in cost if r not in s.chosen), key=lambda r: (cost[r], r))[:2]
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
    volatile = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                    and getattr(n.targets[0], "id", "") == "VOLATILE")
    assert set(V.IGNORED_FIELDS) == set(volatile)
    diffs, new = [], []
    V.diff_values({"a": 1.0, "wall_s": 3, "b": [1, 2], "c": {"x": True}}, {"a": 1.0, "wall_s": 4, "b": [1, 3],
                  "c": {"x": 1}, "d": 0}, "summary.json:", diffs, new, ignore=V.IGNORED_FIELDS)
    assert diffs == [("summary.json: b[1]", 2, 3), ("summary.json: c.x", True, 1)] and new == ["summary.json: d"]
