"""`results verify`: retrain runs of a results bundle (fb_core/results/bundle.py) into a scratch
store with their recorded configurations and compare every recorded number with the bundle's.

The trainer gives the same numbers for the same configuration on any machine, thread count and
population (tests/test_train.py), so a retrained run equals its bundle bit for bit. What is
compared, per run, is every file the bundle carries for it except the completion marker (whose
checksums cover the timings; its configuration is config.json's):

- config.json, summary.json, spectrum.json: every field, nested lists and dicts element by
  element, floats exactly (JSON round-trips a float exactly), except ``IGNORED_FIELDS``;
- metrics.jsonl (or metrics.csv): the same number of rows, every field of every row;
- model.pt, replay.pt: every tensor's dtype, shape and bytes (reported by the sha256 of its
  bytes). The files' own bytes differ on every save: torch writes a random
  ``serialization_id`` into each archive, so the manifest's file checksums cannot match.

A field that the bundle records and the retrain lacks is a difference; a field that only
today's trainer writes (added since the bundle was made, e.g. path_coverage) is listed as new
and is not one: the recorded numbers are what is checked. A run whose configuration no longer
resolves to its id under today's code (``results import`` calls it stale) cannot be retrained
as recorded and counts as a difference.

Which plan: a run is retrained alone, or with runs of its own k and shape in a population of
fewer than ``PLAN_SENSITIVE_ENVS`` environments, except a run the bundle records in a
population of at least that many environments: that population is retrained whole, its
members in the order the sweep trained them, and every member is compared. The trainer's
numbers do not depend on the plan below that size, and do at it (measured on
results/reduced.tar.gz: of its Large-Maze population of 8, two members retrained alone differ
from the bundle from their first evaluation on, and all 8 retrained as that population equal
it bit for bit; its Four-Rooms members of populations of 2 and 6 equal it alone). The cause:
ATen runs an element-wise op (the actor's tanh, a sigmoid) in vector code on chunks of 16
float32 values and in scalar code on the rest, and the two round differently in about 4 % of
values; a population's per-step action tensor (members x environments x 2) reaches a chunk at
8 environments, so from there a member's actions, and with them everything after, depend on
its companions and its place among them.

Which runs: all of them, those named, or a sample that covers every code path the bundle's
runs exercise (``code_paths``: each value of k, env, obs, precision and of every other
categorical setting, and each kind of file recorded: the weights, the replay subsample and the
spectrum are compared by their own code) at the least cost (``choose_sample``: an exact search, or greedy set
cover when many paths vary; the cost of a run is its share of the wall-clock time recorded in
the bundle, ``run_cost``).
"""

from __future__ import annotations

import io
import json
import math
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

from fb_core.errors import UsageError
from fb_core.experiments.backend import DEFAULT_BACKEND, Backend, run_id as compute_run_id
from fb_core.experiments.store import MARKER

#: The summary (and metrics row) fields that are not compared, each with why. Timings: found by
#: name in a summary (fb_core/train/trainer.py, finalise): wall-clock seconds and rates, which
#: differ on every machine and every run. And the plan the run was trained with (the trainer's
#: summary says "none of it changes the numbers on CPU": tests/test_train.py compares runs
#: trained with different plans ignoring exactly these six, its VOLATILE): a retrain uses its
#: own plan. Nothing else is ignored; the device is compared.
IGNORED_FIELDS = {
    "wall_s": "timing: wall-clock seconds of the run's population",
    "agent_updates_per_s": "timing: a rate",
    "timing_s": "timing: seconds spent collecting, updating, evaluating, checkpointing",
    "timing_by_interval": "timing: the same per evaluation interval",
    "population_size": "plan: how many runs were trained together as one batched model",
    "torch_threads": "plan: the CPU threads it was trained with",
}
#: The configuration fields whose values are code paths that a covering sample must exercise
#: (besides these, every other categorical setting: ``code_paths``).
COVER_FIELDS = ("k", "env", "obs", "precision")
_SKIPPED_FILES = (MARKER,)  # checksums of timing-bearing files; its config is config.json's
#: A population of at least this many environments (members x num_envs) is plan-sensitive (module
#: doc): a run recorded in one is retrained in it, whole; a population verify forms itself stays
#: below it.
PLAN_SENSITIVE_ENVS = 8


# --- comparison ------------------------------------------------------------------------------
_MISSING = "<missing>"


def _same(a, b) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def diff_values(bundle, retrained, path: str, out: list, new: list | None = None, ignore: Iterable[str] = ()) -> None:
    """Append (path, bundle value, retrained value) to `out` for every recorded leaf of `bundle`
    that `retrained` lacks or holds differently (dicts by key, lists by position, numbers
    exactly). Keys of `retrained` absent from `bundle` go to `new` (their paths); top-level
    keys in `ignore` are skipped."""
    ignore = set(ignore)
    if isinstance(bundle, dict) and isinstance(retrained, dict):
        for key in sorted(bundle, key=str):
            if key in ignore:
                continue
            sub = f"{path} {key}" if path.endswith(":") else f"{path}.{key}"
            if key not in retrained:
                out.append((sub, bundle[key], _MISSING))
            else:
                diff_values(bundle[key], retrained[key], sub, out, new)
        if new is not None:
            new += [
                f"{path} {k}" if path.endswith(":") else f"{path}.{k}"
                for k in sorted(set(retrained) - set(bundle) - ignore, key=str)
            ]
        return
    if isinstance(bundle, list) and isinstance(retrained, list):
        if len(bundle) != len(retrained):
            out.append((f"{path} (length)", len(bundle), len(retrained)))
        for i, (a, b) in enumerate(zip(bundle, retrained)):
            diff_values(a, b, f"{path}[{i}]", out, new)
        return
    if not _same(bundle, retrained):
        out.append((path, bundle, retrained))


def _rows_jsonl(data: bytes) -> list:
    return [json.loads(line) for line in data.decode("utf-8").splitlines() if line.strip()]


def _rows_csv(data: bytes) -> list:
    import csv

    from fb_core.experiments.store import _number

    return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(io.StringIO(data.decode("utf-8")))]


def _tensor_digest(t) -> str:
    """The first 16 hex digits of the sha256 of a tensor's bytes (the weights' checksum)."""
    import hashlib

    import torch

    data = t.detach().cpu().contiguous().reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b""
    return hashlib.sha256(data).hexdigest()[:16]


def _diff_torch(a, b, path: str, out: list) -> None:
    import torch

    if isinstance(a, torch.Tensor) or isinstance(b, torch.Tensor):
        if not (isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor)):
            out.append((path, type(a).__name__, type(b).__name__))
        elif a.dtype != b.dtype or tuple(a.shape) != tuple(b.shape):
            out.append((path, f"{a.dtype} {tuple(a.shape)}", f"{b.dtype} {tuple(b.shape)}"))
        elif _tensor_digest(a) != _tensor_digest(b):
            out.append((path, f"sha256 {_tensor_digest(a)}", f"sha256 {_tensor_digest(b)}"))
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(a, key=str):
            sub = f"{path} {key}" if path.endswith(":") else f"{path}.{key}"
            if key not in b:
                out.append((sub, "present", _MISSING))
            else:
                _diff_torch(a[key], b[key], sub, out)
        return
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            out.append((f"{path} (length)", len(a), len(b)))
        for i, (x, y) in enumerate(zip(a, b)):
            _diff_torch(x, y, f"{path}[{i}]", out)
        return
    diff_values(a, b, path, out)


def _tensors(obj) -> int:
    import torch

    if isinstance(obj, torch.Tensor):
        return 1
    if isinstance(obj, dict):
        return sum(_tensors(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return sum(_tensors(v) for v in obj)
    return 0


def compare_run(files: Mapping[str, bytes], run_dir: Path) -> tuple[list, list, list]:
    """(differences, new fields, what was compared) of a retrained run folder against the
    bundle's files of that run ({name: bytes}). Differences are (field, bundle, retrained)."""
    import torch

    diffs, new, compared = [], [], []
    for name in sorted(files):
        if name in _SKIPPED_FILES:
            continue
        data = files[name]
        path = run_dir / name
        if name == "spectrum.json":  # derived at export from model.pt and replay.pt: derived again
            from fb_core.results.bundle import _spectrum_bytes

            mine = _spectrum_bytes(run_dir)
        else:
            mine = path.read_bytes() if path.is_file() else None
        if mine is None:
            diffs.append((name, "present", _MISSING))
            continue
        if name.endswith(".pt"):
            a = torch.load(io.BytesIO(data), weights_only=True, map_location="cpu")
            b = torch.load(io.BytesIO(mine), weights_only=True, map_location="cpu")
            _diff_torch(a, b, f"{name}:", diffs)
            compared.append(f"{name} {_tensors(a)} tensors")
        elif name.endswith((".jsonl", ".csv")):
            rows_a, rows_b = (
                (_rows_jsonl(data), _rows_jsonl(mine))
                if name.endswith(".jsonl")
                else (_rows_csv(data), _rows_csv(mine))
            )
            if len(rows_a) != len(rows_b):
                diffs.append((f"{name} (rows)", len(rows_a), len(rows_b)))
            row_new: list = []
            for i, (ra, rb) in enumerate(zip(rows_a, rows_b)):
                diff_values(
                    ra, rb, f"{name} row {i + 1} (step {ra.get('step', '?')}):", diffs, row_new, ignore=IGNORED_FIELDS
                )
            new += sorted({f"{name}: {p.rsplit(':', 1)[1].strip()}" for p in row_new})
            compared.append(f"{name} {len(rows_a)} rows")
        elif name.endswith(".json"):
            a, b = json.loads(data.decode("utf-8")), json.loads(mine.decode("utf-8"))
            diff_values(a, b, f"{name}:", diffs, new, ignore=IGNORED_FIELDS if name == "summary.json" else ())
            compared.append(f"{name} {len(a) if isinstance(a, dict) else 1} fields")
        else:
            if data != mine:
                diffs.append((name, f"{len(data)} bytes", f"{len(mine)} bytes"))
            compared.append(name)
    return diffs, new, compared


# --- the bundle's runs and a covering sample -------------------------------------------------
@dataclass(frozen=True)
class BundleRun:
    run_id: str
    config: dict  # the resolved configuration recorded in its marker
    files: dict  # {name: bytes} of the bundle's files of this run
    cost: float  # run_cost
    #: the ids of the plan-sensitive population the bundle records it in, in training order (itself
    #: included), which a retrain must reproduce (recorded_populations); () when it is retrained alone
    population: tuple = ()

    @property
    def paths(self) -> set:
        """The code paths it exercises (code_paths of its configuration and its files)."""
        return code_paths(self.config, self.files)


def run_cost(summary: Mapping, config: Mapping) -> float | None:
    """The cost proxy of a run: its share of the wall-clock seconds recorded in the bundle,
    wall_s / population_size (the seconds of the population it was trained in, on the machine
    that trained it, divided among its members); None when the summary records no wall_s."""
    wall, pop = summary.get("wall_s"), summary.get("population_size") or 1
    if isinstance(wall, (int, float)) and wall > 0:
        return float(wall) / max(1, int(pop))
    return None


def bundle_runs(path) -> tuple[dict, list[BundleRun], str]:
    """(manifest, runs sorted by id, cost unit) of a bundle, after read_bundle's checks
    (BundleError, exit 2, on a damaged or foreign file). The cost unit is 's' (recorded
    seconds, run_cost) or, when some run records no wall_s, 'updates x k' for every run."""
    from fb_core.results.bundle import BundleError, read_bundle

    manifest, members = read_bundle(path)
    runs, costs = [], []
    for rid in sorted(manifest["runs"]):
        files = {name: members[f"runs/{rid}/{name}"] for name in manifest["runs"][rid]["files"]}
        try:
            config = json.loads(files[MARKER].decode("utf-8"))["config"]
            summary = json.loads(files["summary.json"].decode("utf-8"))
        except (KeyError, ValueError, TypeError, UnicodeDecodeError):
            raise BundleError(f"invalid bundle {str(path)!r}: run {rid} has no readable marker and summary") from None
        runs.append((rid, config, files))
        costs.append(run_cost(summary, config))
    if all(c is not None for c in costs):
        unit = "s"
    else:
        unit = "updates x k"
        costs = [float(int(c.get("steps", 1)) * int(c.get("k", 1))) for _, c, _ in runs]
    pops = recorded_populations(manifest, [(r, c, f) for r, c, f in runs])
    return manifest, [BundleRun(r, c, f, cost, pops.get(r, ())) for (r, c, f), cost in zip(runs, costs)], unit


def recorded_populations(
    manifest: Mapping, runs: Sequence[tuple[str, Mapping, Mapping]], backend: Backend = DEFAULT_BACKEND
) -> dict[str, tuple]:
    """{run_id: its population's run ids in training order} for the runs the bundle records in a
    plan-sensitive population (at least PLAN_SENSITIVE_ENVS environments). A population is the
    runs whose summaries record the same population_size and wall_s (the seconds of the
    population, shared by its members) and whose configurations share the trainer's shape key;
    only a group of exactly population_size runs is one (else its runs are retrained as any
    other). Training order: the sweep's (fb_core.experiments.executors.plan_populations: the
    profile's runs in their order, fb_core.experiments.profile_runs, sorted by k, stably); a run
    that today's profile does not list comes after those, by id."""
    groups: dict = {}
    for rid, cfg, files in runs:
        try:
            summary = json.loads(files["summary.json"].decode("utf-8"))
        except (KeyError, ValueError, UnicodeDecodeError):
            continue
        size, wall = summary.get("population_size"), summary.get("wall_s")
        if not isinstance(size, int) or isinstance(size, bool) or not isinstance(wall, (int, float)):
            continue
        envs = size * int(cfg.get("num_envs", 1) or 1)
        if envs >= PLAN_SENSITIVE_ENVS:
            groups.setdefault((size, float(wall), repr(backend.key(dict(cfg)))), []).append((rid, cfg))
    order = _training_order(manifest.get("profile"), backend)
    out = {}
    for (size, _, _), members in groups.items():
        if len(members) != size:
            continue
        ids = tuple(
            rid for rid, _ in sorted(members, key=lambda m: (int(m[1].get("k", 1)), order.get(m[0], len(order)), m[0]))
        )
        out.update({rid: ids for rid in ids})
    return out


def _training_order(profile, backend: Backend) -> dict[str, int]:
    """{run_id: its place among the profile's runs} (fb_core.experiments.profile_runs); empty for
    a profile today's code does not know."""
    from fb_core.experiments import profile_runs
    from fb_core.experiments.profiles import PROFILES

    if profile not in PROFILES:
        return {}
    return {r.run_id: i for i, r in enumerate(profile_runs(profile, backend=backend))}


def code_paths(config: Mapping, files: Iterable[str] = ()) -> set:
    """The code paths a run exercises, as (field, value) pairs: its k, env, obs and precision,
    its value of every other categorical (string or boolean) setting, and ("file", NAME) for
    each file the bundle records of it (the marker aside): model.pt and replay.pt are compared
    tensor by tensor, spectrum.json is derived again from them, so a sample that checks the
    committed weights must hold a run that records them."""
    items = {(f, config.get(f)) for f in COVER_FIELDS}
    items |= {(f, v) for f, v in config.items() if f not in COVER_FIELDS and isinstance(v, (str, bool))}
    items |= {("file", n) for n in files if n not in _SKIPPED_FILES}
    return items


@dataclass
class Sample:
    chosen: list  # run ids, in the order picked
    covered: set  # (field, value) pairs the chosen runs exercise
    uncovered: set  # those of the candidates that they do not
    cover_size: int  # the fewest runs that cover every path
    cost: float  # the chosen runs' total cost
    cost_all: float  # every candidate's
    exact: bool = True  # False: too many distinct paths for the exact search, greedy cover


#: Up to this many distinct code paths (that not every run shares) the sample is found by an
#: exact search (a dynamic programme over the sets of paths covered); above it, greedily.
EXACT_PATHS = 14


def choose_sample(
    candidates: Sequence[tuple[str, Mapping, float]], n: int | None = None, paths: Mapping[str, set] | None = None
) -> Sample:
    """Runs among `candidates` ((run_id, config, cost)) that cover the code paths of them all
    (``code_paths`` of each config, or `paths[run_id]` where given: a run's recorded files, a
    population's members together). n=None: the cheapest cover (least total cost; ties: fewer
    runs, then the smaller ids). n given: among the samples of at most n runs, those that cover
    the most paths, the cheapest of them; if it covers every path with fewer than n runs, the
    cheapest other runs are added up to n. Exact (a dynamic programme over the sets of paths
    covered) while at most EXACT_PATHS paths vary among the runs; above that, greedy weighted
    set cover (each step the run of the most new paths per unit of cost)."""
    ids = [rid for rid, _, _ in candidates]
    given = paths or {}
    paths = {rid: set(given[rid]) if rid in given else code_paths(cfg) for rid, cfg, _ in candidates}
    cost = {rid: float(c) for rid, _, c in candidates}
    universe = set().union(*paths.values()) if paths else set()
    shared = set.intersection(*paths.values()) if paths else set()
    varying = sorted(universe - shared, key=lambda p: (str(p[0]), _order(p[1])))
    if len(varying) <= EXACT_PATHS:
        bit = {p: 1 << i for i, p in enumerate(varying)}
        masks = [sum(bit[p] for p in paths[r] if p in bit) for r in ids]
        full = (1 << len(varying)) - 1
        layer = {0: (0.0, ())}  # paths covered -> (least cost, runs) with j runs
        layers = [layer]
        for _ in range(min(len(varying), len(ids), n if n is not None else len(ids))):
            nxt: dict = {}
            for mask, (c, chosen) in layer.items():
                for i, m in enumerate(masks):
                    m2 = mask | m
                    if m2 != mask:  # a run that adds a path (so never one already chosen)
                        cand = (c + cost[ids[i]], tuple(sorted(chosen + (i,))))
                        if m2 not in nxt or cand < nxt[m2]:
                            nxt[m2] = cand
            if not nxt:
                break
            layers.append(layer := nxt)
        fewest = next((j for j, lay in enumerate(layers) if full in lay), None)
        if n is None:
            _, best = min((lay[full][0], j, lay[full][1]) for j, lay in enumerate(layers) if full in lay)[1:]
        else:
            _, _, _, best = min(
                (-bin(mask).count("1"), c, j, ch) for j, lay in enumerate(layers) for mask, (c, ch) in lay.items()
            )
        chosen = [ids[i] for i in best]
        if fewest is None:  # n smaller than any cover: the fewest runs that cover all, by the greedy count
            fewest = len(_greedy(paths, cost, universe))
        exact = True
    else:
        cover = _greedy(paths, cost, universe)
        fewest, exact = len(cover), False
        chosen = cover if n is None or n >= len(cover) else _greedy(paths, cost, universe, by_ratio=False, limit=n)
    if not chosen and ids:  # every run exercises the same paths: the cheapest one
        chosen = [min(ids, key=lambda r: (cost[r], r))]
    if n is not None and len(chosen) < n:
        chosen += sorted((r for r in ids if r not in chosen), key=lambda r: (cost[r], r))[: n - len(chosen)]
    covered = set().union(*(paths[r] for r in chosen)) if chosen else set()
    return Sample(chosen, covered, universe - covered, fewest, sum(cost[r] for r in chosen), sum(cost.values()), exact)


def _greedy(paths: Mapping, cost: Mapping, universe: set, by_ratio: bool = True, limit: int | None = None) -> list:
    """Greedy set cover: each step the run of the most new paths per unit of cost (by_ratio) or
    of the most new paths (ties: the cheaper, then the smaller id)."""
    chosen, covered = [], set()
    while covered != universe and (limit is None or len(chosen) < limit):
        rest = [r for r in paths if r not in chosen and paths[r] - covered]

        def score(r):
            new, c = len(paths[r] - covered), cost[r]
            return ((new / c if c > 0 else math.inf) if by_ratio else new, -c, _neg(r))

        best = max(rest, key=score)
        chosen.append(best)
        covered |= paths[best]
    return chosen


def _neg(rid: str) -> tuple:
    return tuple(-ord(ch) for ch in rid)  # max() of (..., _neg(id)) prefers the smaller id


def describe_paths(items: Iterable, every: Iterable = ()) -> str:
    """'k 1, 3; env four-rooms; obs state; precision fp32' (+ the other categorical settings
    that vary among `every`'s)."""
    by_field: dict = {}
    for f, v in items:
        by_field.setdefault(f, set()).add(v)
    varying = {f for f, v in _group(every).items() if len(v) > 1}
    shown = [f for f in COVER_FIELDS if f in by_field] + sorted(
        f for f in by_field if f not in COVER_FIELDS and f in varying
    )
    return "; ".join(f"{f} " + ", ".join(str(v) for v in sorted(by_field[f], key=_order)) for f in shown) or "nothing"


def _group(items: Iterable) -> dict:
    out: dict = {}
    for f, v in items:
        out.setdefault(f, set()).add(v)
    return out


def _order(v):
    return (0, v, "") if isinstance(v, (int, float)) and not isinstance(v, bool) else (1, 0, str(v))


# --- verify ----------------------------------------------------------------------------------
@dataclass
class RunCheck:
    run_id: str
    outcome: str  # equal | differs | stale | failed
    differences: list = field(default_factory=list)  # (field, bundle value, retrained value)
    new_fields: list = field(default_factory=list)
    compared: list = field(default_factory=list)
    detail: str = ""


@dataclass
class VerifyReport:
    bundle: str
    runs: int  # runs in the bundle
    checks: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return bool(self.checks) and all(c.outcome == "equal" for c in self.checks)


def _short(v, width: int = 48) -> str:
    text = v if isinstance(v, str) else json.dumps(v) if isinstance(v, (dict, list)) else repr(v)
    return text if len(text) <= width else text[: width - 3] + "..."


def _label(cfg: Mapping) -> str:
    return (
        f"{cfg.get('env')}, {cfg.get('obs')}, k {cfg.get('k')}, {cfg.get('precision')}, gamma {cfg.get('gamma')}, "
        f"d {cfg.get('d')}, seed {cfg.get('seed')}, {cfg.get('steps')} updates"
    )


def outcome_line(check: RunCheck, cfg: Mapping) -> str:
    head = f"run {check.run_id} ({_label(cfg)}): "
    if check.outcome == "equal":
        return head + "equal (" + ", ".join(check.compared) + ")"
    if check.outcome in ("stale", "failed"):
        return head + f"{check.outcome}: {check.detail}"
    f, a, b = check.differences[0]
    more = len(check.differences) - 1
    return (
        head
        + f"differs at {f}: bundle {_short(a)} vs retrained {_short(b)}"
        + (f" (and {more} more field{'s' if more != 1 else ''})" if more else "")
    )


def _populations(runs: Sequence[BundleRun], backend: Backend) -> list[list[dict]]:
    """The populations a verify trains: each recorded plan-sensitive population whole, in its
    training order; the other runs grouped as the trainer batches them (equal shape_key) and by
    k (a population steps kmax base steps per agent step for every member), in chunks of fewer
    than PLAN_SENSITIVE_ENVS environments (so that each computes as alone)."""
    out, groups, seen = [], {}, set()
    by_id = {r.run_id: r for r in runs}
    for r in runs:
        if r.population and all(m in by_id for m in r.population):
            if r.population not in seen:
                seen.add(r.population)
                out.append([by_id[m].config for m in r.population])
        else:
            groups.setdefault((repr(backend.key(r.config)), int(r.config.get("k", 1))), []).append(r.config)
    for g in groups.values():
        size = max(1, (PLAN_SENSITIVE_ENVS - 1) // int(g[0].get("num_envs", 1) or 1))
        out += [g[i : i + size] for i in range(0, len(g), size)]
    return out


def verify_runs(
    path,
    runs: Sequence[BundleRun],
    *,
    bundle_size: int,
    backend: Backend = DEFAULT_BACKEND,
    device: str = "cpu",
    scratch=None,
    workers: int = 1,
    log: Callable = print,
    progress: Callable = lambda m: print(m, file=sys.stderr, flush=True),
) -> VerifyReport:
    """Retrain `runs` (of the bundle at `path`) into a scratch store (a temporary folder under
    `scratch`, removed after) with their recorded configurations and compare (compare_run).
    workers=1 trains the populations one after the other in this process (with its torch
    threads); more trains them in a pool of that many processes of one torch thread each, the
    costliest first (the plan never changes a number: tests/test_train.py). `log` gets one
    outcome line per run as its population ends; `progress` a line per population and per
    evaluation."""
    from fb_core.experiments.executors import LocalExecutor, train_population
    from fb_core.results.bundle import _stale_reason

    t0 = time.perf_counter()
    report = VerifyReport(str(path), bundle_size)
    by_id = {r.run_id: r for r in runs}
    todo, checks = [], {}
    for r in runs:
        why = _stale_reason(r.config, r.run_id, backend)
        if why:
            checks[r.run_id] = RunCheck(r.run_id, "stale", detail=f"cannot be retrained as recorded: {why}")
            log(outcome_line(checks[r.run_id], r.config))
        else:
            todo.append(r)
    root = Path(tempfile.mkdtemp(prefix="fb-verify-", dir=scratch))
    try:
        pops = _populations(todo, backend)
        if workers > 1:  # the costliest first, so that the pool's last population is a short one
            pops.sort(key=lambda pop: -sum(by_id[compute_run_id(c)].cost for c in pop))
        state = {"done": 0, "t": time.perf_counter()}

        def finished(pop, outcomes) -> None:
            for o in outcomes:
                rid = o["run_id"]
                if o["outcome"] not in ("trained",):
                    checks[rid] = RunCheck(rid, "failed", detail=f"{o['outcome']} {o['detail']}".strip())
                    continue
                diffs, new, compared = compare_run(by_id[rid].files, root / rid)
                checks[rid] = RunCheck(rid, "differs" if diffs else "equal", diffs, new, compared)
            state["done"] += len(pop)
            progress(
                f"[{state['done']}/{len(todo)} runs retrained] a population of {len(pop)} run(s) ended, "
                f"{time.perf_counter() - state['t']:.0f} s since the previous"
            )
            state["t"] = time.perf_counter()
            for c in pop:
                rid = compute_run_id(c)
                log(outcome_line(checks[rid], by_id[rid].config))

        for i, pop in enumerate(pops):
            progress(
                f"population {i + 1} of {len(pops)}: {len(pop)} run(s) ({_label(pop[0]).split(', gamma')[0]}): "
                + ", ".join(compute_run_id(c) for c in pop)
            )
            if workers <= 1:
                finished(
                    pop,
                    train_population(
                        root, pop, backend=backend, device=device, progress=False, log=lambda m: progress(f"  {m}")
                    ),
                )
        if workers > 1 and pops:
            LocalExecutor(workers=min(workers, len(pops)), device=device, threads=1).run(
                root, pops, backend, on_done=finished, log=lambda m: progress(f"  {m}")
            )
    finally:
        shutil.rmtree(root, ignore_errors=True)
    report.checks = [checks[r.run_id] for r in runs]
    report.seconds = time.perf_counter() - t0
    return report


def select_runs(
    runs: Sequence[BundleRun], *, ids: Sequence[str] | None = None, sample: int | None = None, all_runs: bool = False
) -> tuple[list[BundleRun], Sample | None]:
    """The runs to verify: those named by `ids` (UsageError naming the valid ids for an
    unknown one), then all of them (all_runs, or ids without sample) or a covering sample of
    `sample` picks (default: the cheapest cover; choose_sample). A run of a recorded
    plan-sensitive population (BundleRun.population) brings the population's other members: a
    population is one pick, at the cost and with the paths of all its members. UsageError for
    sample < 1 or both sample and all_runs."""
    if sample is not None and all_runs:
        raise UsageError(f"invalid --sample {sample}: give --sample N or --all, not both")
    if sample is not None and (isinstance(sample, bool) or not isinstance(sample, int) or sample < 1):
        raise UsageError(f"invalid --sample {sample!r}: must be an integer >= 1 (or --all)")
    by_id = {r.run_id: r for r in runs}
    pool = list(runs)
    if ids is not None:
        bad = [i for i in ids if i not in by_id]
        if bad or not ids:
            raise UsageError(
                f"invalid --runs {','.join(bad) if bad else ''!r}: the bundle's runs are " + ", ".join(sorted(by_id))
            )
        pool = [by_id[i] for i in dict.fromkeys(ids)]
        if sample is None:
            all_runs = True  # the named runs, with their populations' other members
    if all_runs:
        return _with_populations(pool, by_id), None
    # a plan-sensitive population is one pick: its members are retrained together (cost and paths summed)
    units: dict = {}
    for r in pool:
        units.setdefault(r.population[0] if r.population else r.run_id, r.population or (r.run_id,))
    cands = [(uid, {}, sum(by_id[m].cost for m in members)) for uid, members in units.items()]
    paths = {uid: set().union(*(by_id[m].paths for m in members)) for uid, members in units.items()}
    s = choose_sample(cands, sample, paths=paths)
    return [by_id[m] for uid in s.chosen for m in units[uid]], s


def _with_populations(runs: Sequence[BundleRun], by_id: Mapping[str, BundleRun]) -> list[BundleRun]:
    """`runs` with the other members of every plan-sensitive population among them (after the
    first member named), each run once."""
    out: dict = {}
    for r in runs:
        for m in r.population or (r.run_id,):
            out.setdefault(m, by_id[m])
    return list(out.values())
