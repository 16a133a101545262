"""Profiles: which runs exist, as data. A profile is a set of *studies* (named groups of
training points, each trained once per seed of the study) on top of the trainer's defaults
for that profile (``fb_core.train.config.profile_defaults``), plus the reason for every
deviation of the reduced profile from the paper.

Every study is written down with the claims it serves and why its points were chosen.
Figures (``fb_core.experiments.figures``) name the studies they read; the same study names
exist in every profile (a study may be empty where a profile cannot afford it), so a figure
is a function of the profile, not a code path.

- ``full`` is the paper: the appendix's hyperparameter table, 1e6 gradient steps, five
  seeds, k in {1, 3, 5, 10, 20, 50}, d in {25, 50, 100, 200, 400}, nominal gamma in
  {0.9, 0.95, 0.99, 0.999} on Four-Rooms; Large-Maze and Maze for coverage; image runs.
- ``reduced`` regenerates the whole book on a 2-core CPU: a sparse set of points, each chosen
  for a claim, at the trainer's reduced settings (``fb_core.train.config.profile_defaults``)
  and the seeds of each study below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from fb_core import validate

#: Paper grids (experimental setup and figures; the gamma grid names 0.95 and 0.999 in the
#: text, 0.9 and 0.99 are ours to fill the heatmap of fig:k_z_gamma_heatmap b).
PAPER_K = (1, 3, 5, 10, 20, 50)
PAPER_D = (25, 50, 100, 200, 400)
PAPER_GAMMA = (0.9, 0.95, 0.99, 0.999)
PAPER_SEEDS = (0, 1, 2, 3, 4)


def _ro(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


@dataclass(frozen=True)
class Study:
    """A group of training points, each trained once per seed."""

    name: str  # one of STUDY_NAMES
    points: tuple  # config overrides (env, obs, k, gamma, d, steps ...), one dict per point
    seeds: tuple  # seeds of every point
    claims: tuple  # the claims (1-16, docs/claims.md) this study carries
    why: str  # why these points (and, in the reduced profile, why so few)
    #: its runs serve only this study's claims, whatever figure draws them: a study whose points sit at
    #: another budget than the rung's (the image study's state runs at the image runs' batch and updates),
    #: which a claim of the figure's other studies must not pool with the rung's own runs
    own_claims_only: bool = False


@dataclass(frozen=True)
class Throughput:
    """A measured rate of a profile's runs on one kind of device: what cost estimates use, with
    what was measured (a whole sweep, or the update alone), where and when."""

    device: str  # 'cpu' | 'cuda'
    agent_updates_per_s: float
    measured: str  # what was timed, on which machine, with which plan, when (printed beside every estimate)
    workers: int = 1  # the parallel workers of the measured plan: the rate is their sum, each worker at its share


@dataclass(frozen=True)
class Slice:
    """One slice of a long rung (fb_core.experiments.slices): the runs whose config matches,
    trained and committed together as results/NAME.tar.gz."""

    name: str  # its bundle is results/NAME.tar.gz
    match: Mapping  # config field -> tuple of values a run of the slice takes (the first matching slice wins)
    why: str  # what the slice holds and why it was sized so
    # its own measured rate on the CPU, where its sizes differ from the profile's
    throughput: "Throughput | None" = None


@dataclass(frozen=True)
class Profile:
    """A named budget: the trainer's defaults for it, extra overrides, and the studies."""

    name: str  # 'reduced' | 'extended' | 'full'
    train_profile: str  # key of fb_core.train.config.profile_defaults
    description: str  # one line for the book ("profile and budget that built this page")
    budget: str  # the compute budget it is sized for
    studies: tuple  # Study objects, one per name of STUDY_NAMES
    figure_defaults: Mapping  # the paper's defaults for this profile (k, gamma, d, env, obs)
    overrides: Mapping = field(default_factory=lambda: _ro({}))  # applied to every run
    reasons: Mapping = field(default_factory=lambda: _ro({}))  # deviation from full -> why
    conventions: str = ""  # why this profile's FB conventions (fb_core.train.config, issue 9) are what they are
    max_population: int = 64  # largest population trained as one batched model
    #: whether this profile's book imports its committed results bundle (results/NAME.tar.gz)
    #: before training: False for reduced, the profile CI regenerates from nothing
    book_uses_bundle: bool = True
    #: a long rung's slices (fb_core.experiments.slices.Slice): lists of whole runs, each trained and
    #: committed as its own bundle (results/SLICE.tar.gz); empty: one bundle, results/NAME.tar.gz
    slices: tuple = ()
    #: measured rates, at most one per device kind; a device without one has no estimate (said so)
    throughputs: tuple = ()

    def throughput(self, device: str) -> "Throughput | None":
        """The measured rate of this profile's runs on `device` ('cpu' | 'cuda'), or None."""
        kind = "cuda" if str(device).startswith("cuda") else "cpu"
        for t in self.throughputs:
            if t.device == kind:
                return t
        return None

    def study(self, name: str) -> Study:
        for s in self.studies:
            if s.name == name:
                return s
        raise KeyError(f"profile {self.name!r} has no study {name!r}")


#: The lr_ratio study where a rung has none (its reason).
NO_LR_RATIO = (
    "not in this rung: claim 6's learning-rate sensitivity (B and the actor at a tenth of F's rate, the "
    "paper's ratio) is a slice of the long rung (long-9)"
)

#: Every profile defines these studies (possibly empty).
STUDY_NAMES = ("k", "k_x_d", "k_x_gamma", "pixels", "coverage", "lr_ratio")


def _grid(**axes) -> tuple:
    """Cartesian product of keyword axes -> tuple of dicts (the order of the arguments)."""
    points = [{}]
    for name, values in axes.items():
        points = [{**p, name: v} for p in points for v in values]
    return tuple(points)


FULL = Profile(
    name="full",
    train_profile="full",
    description="full: the paper's settings (appendix table), 1e6 gradient steps, five seeds",
    budget="one H100 (about 12-24 GPU-hours, not yet measured) or a Slurm cluster; see docs/running-at-scale.md",
    # No GPU rate: none has been measured (benchmarks/device_check.py measures one); estimates on
    # cuda say so. The CPU rate is this profile's real trainer at the paper's sizes.
    throughputs=(
        Throughput(
            "cpu",
            12.3,
            "status --measure's probe at the paper's sizes: a population of 8 runs "
            "in each of 2 workers x 1 thread at once, 20 updates after a 50-step "
            "warm-up, on this project's 2-core CPU (AMD EPYC, AVX2), CONFIG_VERSION 3, "
            "2026-12-17",
            workers=2,
        ),
    ),
    conventions=(
        "Meta Motivo's, the paper's code base (the first choice of every convention field): the "
        "paper takes its hyperparameters and its z sampling from Meta Motivo"
    ),
    figure_defaults=_ro(dict(env="four-rooms", obs="state", k=10, gamma=0.95, d=100, low_rank_d=25, high_gamma=0.999)),
    studies=(
        Study(
            "k",
            _grid(k=PAPER_K, gamma=(0.95,), d=(100,)),
            PAPER_SEEDS,
            (4, 5, 6, 9, 10, 15, 16),
            "the paper's default slice (Four-Rooms, gamma 0.95, d 100), every k",
        ),
        Study(
            "k_x_d",
            _grid(k=PAPER_K, d=PAPER_D, gamma=(0.95,)),
            PAPER_SEEDS,
            (5, 7, 10, 14),
            "the k x d grid of fig:k_z_gamma_heatmap a at gamma 0.95",
        ),
        Study(
            "k_x_gamma",
            _grid(k=PAPER_K, gamma=PAPER_GAMMA, d=(100,)),
            PAPER_SEEDS,
            (4, 5, 8, 10, 11, 15, 16),
            "the k x gamma grid of fig:k_z_gamma_heatmap b at d 100; its (gamma, k) pairs give fig:ablations_extra b",
        ),
        Study(
            "pixels",
            _grid(obs=("pixels",), k=(1, 10), gamma=(0.95,), d=(100,)),
            PAPER_SEEDS,
            (12,),
            "image inputs (CNN) at k = 1 and k = 10 (the paper does not list the k of its image "
            "runs; ours); the state counterparts are in study k",
        ),
        Study(
            "coverage",
            _grid(env=("large-maze", "maze"), k=PAPER_K, gamma=(0.95,), d=(100,)),
            PAPER_SEEDS,
            (13,),
            "fig:coverage: Large-Maze (and Maze), every k",
        ),
        Study(
            "lr_ratio",
            (),
            (0,),
            (),
            "no sensitivity runs: this profile trains the paper's own learning rates "
            "(F 1e-5, B and the actor 1e-6), the ratio the long rung's sensitivity study tests",
        ),
    ),
)

REDUCED_SEEDS = (0, 1, 2)

REDUCED = Profile(
    name="reduced",
    train_profile="reduced",
    description=(
        "reduced: a sparse set of runs at small sizes, chosen claim by claim (the "
        "hyperparameter page lists the settings against the paper's)"
    ),
    budget=(
        "the whole book in at most 20 minutes on a 2-core CPU (measured: the sweep 13 min from an "
        "empty store with 2 workers, 2026-12-15)"
    ),
    figure_defaults=_ro(dict(env="four-rooms", obs="state", k=10, gamma=0.95, d=50, low_rank_d=25, high_gamma=0.999)),
    studies=(
        Study(
            "k",
            _grid(k=(1, 3, 10, 50), gamma=(0.95,), d=(50,)),
            REDUCED_SEEDS,
            (4, 5, 6, 9, 10, 15, 16),
            "four k at the default slice: 1 (no abstraction), 3 (already helps in the paper), "
            "10 (the paper's default and best region), 50 (past the optimum, claim 6); "
            "5 and 20 dropped for budget",
        ),
        Study(
            "k_x_d",
            _grid(k=(1,), d=(25, 64), gamma=(0.95,)),
            REDUCED_SEEDS[:2],
            (7, 14),
            "claim 7 at k = 1: d 25 and 64 beside study k's d 50 (three d values), two seeds "
            "(the fewest with an interval). Every d within the networks' width 64: F's and B's "
            "output layers are Linear(64, d), so rank(F B^T) <= min(d, 64), and a larger d could not "
            "use its extra dimensions and would build 'no gain from d' in (d 100, trained until "
            "2026-12-21, was retired for that reason; the paper's d 25 to 256 at its width 256 is "
            "25/256 to 256/256 of the width, here 25/64 to 64/64); no k x d grid",
        ),
        Study(
            "k_x_gamma",
            ({"k": 1, "gamma": 0.999, "d": 50}, {"k": 10, "gamma": 0.999, "d": 50}, {"k": 10, "gamma": 0.99, "d": 50}),
            REDUCED_SEEDS[:2],
            (5, 8, 11, 15, 16),
            "gamma 0.999 at k = 1 and k = 10, two seeds (claims 5 and 8: high gamma alone is "
            "poor; with study k, two gamma at k = 1 and at k = 10). k = 1 at 0.999 has the "
            "effective horizon of k = 50 at 0.95 (claim 11). k = 10 at 0.99 was added for claim "
            "11: its effective horizon also matches k = 50 at 0.95, so claim 11 has a pair in "
            "which neither side is k = 1 (a pair against k = 1 restates claim 5's 'k = 1 is "
            "poor'), and it matches k = 1 at 0.999 too. The horizon match of k = 10 at 0.95 "
            "(k = 1 at 0.995) was left out to fit the budget",
        ),
        Study(
            "pixels",
            (),
            (0,),
            (12,),
            "no image runs: four conv layers over 64x64x3 images (forward and backward, for F, B "
            "and the actor) cost far more per update than the small state networks, and this "
            "budget has no room left (not measured; claim 12 is left to the long rung's image study and the "
            "full profile)",
        ),
        Study(
            "coverage",
            _grid(env=("large-maze",), k=(1, 3, 10, 50), gamma=(0.95,), d=(50,), steps=(2000,)),
            REDUCED_SEEDS[:2],
            (13,),
            "fig:coverage on Large-Maze with two seeds and 2000 updates: exploration coverage is "
            "a property of data collection, cheap to measure; the scatter needs one run per k, "
            "and claim 13's equivalence test needs a second seed for a variance (one seed "
            "cannot decide 'not much affected')",
        ),
        Study("lr_ratio", (), (0,), (), NO_LR_RATIO),
    ),
    reasons=_ro(
        {
            "steps": "3000 updates (coverage runs 2000): the CI budget (the whole test suite, which trains "
            "this rung from an empty store, well under 30 minutes on 2 cores). Until 2026-12-15 the "
            "rung trained 5000 updates, and its sweep alone took 27 minutes of a 35-minute "
            "`make test`; the update, not the code around it, is the cost (CPU-bound matmuls at "
            "these sizes). A run's first 3000 updates do not depend on its length, so the 5000-update "
            "runs' evaluations at step 3000 are this rung's numbers (checked when it was cut). A probe "
            "saw k = 10 beat k = 1 on this Four-Rooms at 5k-10k updates; the extended rung (15,000) "
            "is where the ladder starts to say more",
            "hidden": "64 instead of 256: about 4x cheaper per update on 2 CPU cores; the probe learned with it",
            "lr_f": "3e-4: the paper's 1e-5 / 1e-6 learned nothing within 10k updates in the probe; "
            "3e-4 learned about twice as fast as 1e-4",
            "lr_b": "3e-4: as lr_f (the paper's 1e-6 does not move B within the budget)",
            "lr_actor": "3e-4: as lr_f",
            "batch_size": "256 instead of 512: half the cost per update",
            "rbf_per_axis": "11 x 11 = 121 RBF features instead of 21 x 21: a smaller first layer on a 9 x 9 map",
            "replay_size": "1e5 instead of 1e6: holds every transition of a run anyway (at most 4000 agent "
            "steps: 1000 warm-up + 3000)",
            "eval_interval": "every 1000 updates: three points per training curve",
            "checkpoint_interval": "every 1000 updates: a killed sweep loses at most 1000 updates a run",
            "d": "50 instead of 100 as the default slice: cheaper, the probe's setting",
            "seeds": "3 seeds instead of 5 for study k, 2 for the d and gamma points and the coverage "
            "runs (the fewest that give an interval at all, and a wide one: the claims page "
            "prints each interval with its n): the 20-minute budget",
            "k values": "1, 3, 10, 50: one point below, in and past the paper's best region",
            "d values": "25, 50 and 64 (every d within the width 64) and only at k = 1, where claim 7 is made",
            "gamma values": "0.95 and 0.999; 0.99 only at k = 10 (claim 11); 0.9 dropped (and 0.995, "
            "the horizon match of k = 10)",
            "environments": "Four-Rooms and Large-Maze (coverage only); Maze dropped",
            "image runs": "none: beyond the 2-core budget (see the pixels study)",
            "runs": "a sparse set of points chosen claim by claim (the studies above say which)",
            "agent updates": "the sum over the studies above; `python cli.py status --profile reduced` "
            "counts the runs and estimates the time at the rate measured for this sweep "
            "(Profile.throughputs, which names the measurement); --measure measures the "
            "machine it runs on",
        }
    ),
    conventions=(
        "Meta Motivo's, as the full profile: chosen by the rule written in "
        "the conventions benchmark before its numbers were seen (take version 1's conventions "
        "only if they beat these on mean success at k = 10, gamma 0.95, with a Welch 95 % interval "
        "of the difference above 0); the committed measurement (the table below) did not find "
        "version 1's better"
    ),
    # populations of at most 7 runs: from 8 environments on, a member's last bits depend on its population (the
    # actor's tanh fills an ATen vector block; docs/running-at-scale.md), so the rung CI trains stays below it and
    # its numbers are its runs' own whatever the plan (the committed bundle was retrained so on 2026-12-25, 494 s on
    # 2 workers x 1 thread: populations of 2, 2, 4, 4, 5, 5 on Four-Rooms, whose 22 runs came out bit for bit as
    # before, and 4 and 4 on Large-Maze, whose 8 runs, a population of 8 before, differ from step 1,000 on).
    # Before: 16, the fastest plan measured on 2 cores;
    # measured: `time python cli.py sweep --profile reduced --workers 2 --threads 1 --max-population 16` from an
    # empty store (CONFIG_VERSION 2 before it: 107/s, 8.2e4 agent-updates in 766 s, 2 x 1 x 8, Xeon)
    max_population=7,
    throughputs=(
        Throughput(
            "cpu",
            140.0,
            "the reduced profile's sweep from an empty store, 8.2e4 agent-updates in "
            "586 s, 2 workers x 1 thread, populations of at most 16, on this project's "
            "2-core CPU (AMD EPYC), CONFIG_VERSION 3, 2026-12-18",
            workers=2,
        ),
    ),
    book_uses_bundle=False,  # `make book` / `make test` regenerate every reduced run (what CI checks)
)

#: Base environment steps of every coverage run of the extended profile (equal base steps).
EXTENDED_COVERAGE_BASE_STEPS = 20_000


def equal_base_steps(k: int, base_steps: int, warmup_base_steps: int = 1000) -> dict:
    """Overrides giving a run of action repeat k about `base_steps` base environment steps in
    all, with the same random warm-up in base steps for every k: A = base_steps // k agent
    steps, of which ceil(warmup_base_steps / k) are the random warm-up and the rest one
    gradient step each (k = 50 at 20k base steps: 20 warm-up steps and 380 updates; k = 1:
    1,000 and 19,000). A warm-up equal in agent steps would give k = 50 fifty times the random
    base steps of k = 1, so random actions, not the agent, would explain its coverage."""
    agent_steps = max(2, base_steps // k)
    w = min(-(-warmup_base_steps // k), agent_steps // 2)
    return {"k": k, "warmup_steps": w, "steps": agent_steps - w}


#: Claim 13's checkpoints, written before any FB run was seen: the base steps (of a run, on
#: the trainer's grid of fb_core.envs.exploration.coverage_checkpoints) at which uniform random
#: actions at k = 1, under the trainer's episode protocol and counting only cells reached by a
#: move, cover a quarter, a half and three quarters of the maze's free cells (mean of 5
#: environments; fb_core.envs.exploration.checkpoints_at_shares, recomputed by
#: tests/test_claims.py). Early checkpoints are where exploration can differ at all: by 60,000
#: base steps every run of the long rung's study reached every cell.
COVERAGE_CHECKPOINTS: dict[str, dict[float, int]] = {
    "large-maze": {0.25: 6_000, 0.50: 15_000, 0.75: 25_000},
    "maze": {0.25: 3_000, 0.50: 7_000, 0.75: 15_000},
}


#: gamma 0.999 at k 1 and 10 (claims 5, 8) and k = 1 at gamma 0.995, the horizon match of k = 10
#: at 0.95 (claim 11): the extended and long rungs' k_x_gamma points
K_X_GAMMA_POINTS = (
    {"k": 1, "gamma": 0.999, "d": 50},
    {"k": 10, "gamma": 0.999, "d": 50},
    {"k": 1, "gamma": 0.995, "d": 50},
)

EXTENDED = Profile(
    name="extended",
    train_profile="extended",
    description=(
        "extended: the reduced sizes (hidden 64, batch 256, d 50, lr 3e-4) at 5x the reduced "
        "rung's updates (15,000 per run), every paper k, Maze, the horizon-matched pair, three seeds"
    ),
    budget=(
        "at most 2 hours on a 2-core CPU (measured: 87 min for the 49 runs with 2 workers, 2026-12-15; "
        "not yet timed on a GPU); the middle rung between reduced and full"
    ),
    figure_defaults=REDUCED.figure_defaults,
    studies=(
        Study(
            "k",
            _grid(k=PAPER_K, gamma=(0.95,), d=(50,)) + _grid(env=("maze",), k=(1, 10, 50), gamma=(0.95,), d=(50,)),
            REDUCED_SEEDS,
            (4, 5, 6, 9, 10, 15, 16),
            "(1) every paper k on the default Four-Rooms slice, three seeds: where the best k lies "
            "(claims 6, 10); (2) k 1, 10 and 50 on Maze, three seeds: whether the best k moves "
            "with the map's scale (the paper does not give its maps' sizes)",
        ),
        Study(
            "k_x_d",
            _grid(k=(1, 10, 50), d=(25,), gamma=(0.95,)),
            REDUCED_SEEDS,
            (7, 10, 14),
            "(5) d 25 at k 1, 10 and 50, three seeds: a second (gamma, d) slice with k below, in and "
            "above [5, 10], which claim 10 ('across moderate gamma and d') needs to be decidable, and a "
            "second d at k = 1 for claim 7 (d 25 against study k's 50; the paper goes to 400, which did "
            "not fit: d 400 costs several times d 50 per update)",
        ),
        Study(
            "k_x_gamma",
            K_X_GAMMA_POINTS,
            REDUCED_SEEDS,
            (5, 8, 11, 15, 16),
            "(3) gamma 0.999 at k 1 and 10 (claims 5, 8) and k = 1 at gamma 0.995, the horizon "
            "match of k = 10 at 0.95 (effective horizons 1 / (1 - gamma^(1/k)) within 3 %: claim 11 "
            "with k > 1 on the low-gamma side), three seeds",
        ),
        Study(
            "pixels",
            (),
            (0,),
            (12,),
            "(6) no image runs: a pixel update runs four conv layers over 64x64x3 images for F, B "
            "and the actor, an order of magnitude more FLOPs than a state update "
            "(`cli.py train bench` measures both), so two k at three seeds would cost more than "
            "the whole rung on a CPU; claim 12 is left to the long rung's image study (32 x 32, 30,000 updates) "
            "and the full profile",
        ),
        Study(
            "coverage",
            tuple(
                {"env": "large-maze", "gamma": 0.95, "d": 50, **equal_base_steps(k, EXTENDED_COVERAGE_BASE_STEPS)}
                for k in (1, 3, 10, 50)
            ),
            REDUCED_SEEDS,
            (13,),
            "(4) fig:coverage on Large-Maze at EQUAL BASE STEPS (20k base environment steps per "
            "run, so k = 1 gets 19k updates and k = 50 380, after the same 1,000 random base steps of "
            "warm-up for every k), three seeds: coverage compared at the same amount of experience, "
            "not the same number of updates",
        ),
        Study("lr_ratio", (), (0,), (), NO_LR_RATIO),
    ),
    reasons=_ro(
        {
            **{
                k: v
                for k, v in REDUCED.reasons.items()
                if k
                not in (
                    "steps",
                    "seeds",
                    "k values",
                    "gamma values",
                    "environments",
                    "image runs",
                    "runs",
                    "agent updates",
                    "d values",
                    "eval_interval",
                    "checkpoint_interval",
                )
            },
            "steps": "15,000 updates (then 3x the reduced rung's 5000, now 5x its 3000), chosen at the 84 "
            "agent-updates/s then measured for the reduced "
            "sweep: 4x (20,000) would have taken about 2.7 hours and 6x (30,000) did not fit 2 hours once Maze "
            "and the horizon-matched pair were in (every paper k at 3 seeds alone is 18 runs). The sweep then "
            "ran at 121 agent-updates/s (populations ordered by k): 87 min; under CONFIG_VERSION 3, with d 25 at "
            "k 1, 10 and 50 added, at 171/s (`cli.py status --profile extended` names the measurement)",
            "eval_interval": "every 2500 updates: six points per training curve",
            "checkpoint_interval": "every 2500 updates",
            "seeds": "3 seeds for every point (t_0.975 = 4.3 at 2 degrees of freedom) instead of 5",
            "k values": "every paper k (1, 3, 5, 10, 20, 50) on Four-Rooms; 1, 10, 50 on Maze",
            "d values": "50, and 25 at k 1, 10 and 50 (claim 10's second slice, claim 7's second d); 100 to 400 "
            "did not fit",
            "gamma values": "0.95, 0.995 (horizon match of k = 10) and 0.999",
            "environments": "Four-Rooms, Maze (three k) and Large-Maze (coverage at equal base steps)",
            "image runs": "none: beyond the 2-core budget (see the pixels study)",
            "runs": "points chosen in the order of the budget ladder until the budget was spent",
        }
    ),
    max_population=16,  # the fastest plan measured on 2 cores: 2 workers x 1 thread, populations of at most 16
    # measured: `time python cli.py sweep --profile extended --workers 2 --threads 1 --max-population 16`
    # from an empty store (CONFIG_VERSION 2 before it: 121/s, 6.33e5 agent-updates in 5231 s, 2 x 1 x 8, Xeon)
    throughputs=(
        Throughput(
            "cpu",
            171.0,
            "the extended profile's sweep from an empty store, 7.53e5 agent-updates in "
            "4400 s, 2 workers x 1 thread, populations of at most 16, on this "
            "project's 2-core CPU (AMD EPYC), CONFIG_VERSION 3, 2026-12-18 "
            "(results/extended.tar.gz)",
            workers=2,
        ),
    ),
)

#: Updates per run of the long rung's state runs: 3x the extended rung's 15,000 (issue 19: whether
#: k = 10 overtakes k = 50 past 15,000 is the open question of the k study).
LONG_STEPS = 45_000
RUNG_LR = 3e-4  # every network's learning rate on the reduced, extended and long rungs (fb_core.train.config)
LR_RATIO_LR = 3e-5  # B's and the actor's rate in the long rung's lr_ratio study: F's / 10, the paper's ratio
LONG_SEEDS = (0, 1, 2, 3, 4)  # the paper's five: the power figures of the extended rung ask for 5 or more
LONG_COVERAGE_BASE_STEPS = 60_000  # equal base steps per coverage run, 3x the extended rung's
#: claim 7's d at k = 1 beside the default 50 and long-3's 25: every d at or below the width (hidden 64)
LONG_CLAIM7_D = (8, 16, 32, 64)
#: issue 38: the k of claims 5, 6 and 10 on the two other maps (long-10 Maze, long-11 Large-Maze): k = 1 (claim
#: 5's baseline), 10 (inside the paper's best range 5 to 10), 20 (the best k on Four-Rooms' long rung) and 50
#: (claim 6's largest k), at the default gamma 0.95 and d 50
OTHER_MAP_K = (1, 10, 20, 50)
#: issue 38: k = 50 at the nominal discount that gives it k = 10's horizon at 0.95: gamma_eff = 0.95^(1/10) for
#: both, 1 / (1 - 0.95^0.1) = 195.5 base steps (0.95^5 = 0.7737809375 exactly in decimal). Does k = 50's edge over
#: k = 10 on Four-Rooms come from its longer horizon (975 base steps at 0.95) rather than from its stride?
K50_AT_K10_HORIZON = 0.7737809375
#: the long rung's coverage runs at equal base steps (long-8): each k's updates, what tells them from long-11's
#: Large-Maze return runs (45,000 updates every k)
LONG_COVERAGE_STEPS = tuple(equal_base_steps(k, LONG_COVERAGE_BASE_STEPS)["steps"] for k in (1, 3, 10, 50))


def _slices(*slices) -> tuple:
    return tuple(Slice(s[0], _ro(s[1]), *s[2:]) for s in slices)


AVX2_EPYC = "2-core AMD EPYC with AVX2 and no AVX-512"
AVX512_EPYC = "2-core AMD EPYC with AVX-512 (avx512f, avx512_bf16) and no AMX"


def _sweep_rate(
    name: str, what: str, updates: float, seconds: float, populations: str, cpu: str, date: str, aside: str = ""
) -> Throughput:
    """A slice's measured rate: `python cli.py sweep --profile long --slice NAME --workers 2 --threads 1`, its runs
    trained fresh under CONFIG_VERSION 4, `updates` agent-updates in `seconds` of wall time (the rate is their
    ratio, computed here), with what was measured written out for every estimate that uses it."""
    return Throughput(
        "cpu",
        round(updates / seconds, 1),
        f"the {name} slice's sweep ({what}): {updates / 1e5:g}e5 agent-updates in {seconds} s, 2 "
        f"workers x 1 thread, populations of {populations}{aside}, on a {cpu}, CONFIG_VERSION 4, {date} "
        f"(results/{name}.tar.gz)",
        workers=2,
    )


# measured: `python cli.py sweep --profile long --slice long-1 --workers 2 --threads 1`, the slice's 15 runs
# trained fresh under CONFIG_VERSION 4: populations of 7 (k 1 and 10; kmax 10, done after about 70 min) and 8
# (k 10 and 50; kmax 50), the kmax-50 one the critical path at 5686 s. For about 40 of those minutes other jobs
# (tests, a second sweep) shared the 2 cores, so the clean rate is higher; version 3's clean-ish run on the earlier
# AVX-512 machine took 5366 s.
K50_RATE = _sweep_rate(
    "long-1",
    "15 runs trained fresh",
    6.75e5,
    5686,
    "7 and 8",
    AVX2_EPYC,
    "2026-12-22",
    " (the k = 50 one the longest; other jobs shared the 2 cores for about 40 min)",
)
# measured: `python cli.py sweep --profile long --slice long-4 --workers 2 --threads 1`, the slice's 10 runs (d 8
# and 16 at k = 1) trained fresh under CONFIG_VERSION 4: two populations of 5, one per worker, nothing else on the
# cores but light reading (a shared machine: its speed varies from day to day, so a rate is its slice's own)
K1_RATE = _sweep_rate("long-4", "10 runs trained fresh, k = 1", 4.5e5, 4371, "5 and 5", AVX2_EPYC, "2026-12-23")
# measured: `python cli.py sweep --profile long --slice long-5 --workers 2 --threads 1`, the slice's 10 runs (d 32
# and 64 at k = 1) trained fresh under CONFIG_VERSION 4: two populations of 5 (d 32 done at 5931 s, d 64 the critical
# path at 6568 s), nothing else on the cores but light reading and tests for about 3 min. d 32 and 64 took 1.5x
# long-4's time (d 8 and 16) at the same k and sizes: a larger d costs more per update here
K1_WIDE_RATE = _sweep_rate(
    "long-5", "10 runs trained fresh, k = 1, d 32 and 64", 4.5e5, 6568, "5 and 5", AVX2_EPYC, "2026-12-23"
)
# measured: `python cli.py sweep --profile long --slice long-7 --workers 2 --threads 1`, the slice's 15 runs
# (gamma 0.999 at k 1 and 10, k = 1 at gamma 0.995) trained fresh under CONFIG_VERSION 4: populations of 7 (kmax 1)
# and 8 (kmax 10, the critical path at 1904 s), nothing else on the cores but light reading and short tests. This
# machine (a 2-core AMD EPYC with AVX-512 and AVX512-BF16, no AMX; ATen pinned to AVX2 as everywhere) ran 3.4x
# long-4's rate at the same sizes: the machine kind changes between sessions, so a rate names its CPU
GAMMA_RATE = _sweep_rate(
    "long-7",
    "15 runs trained fresh, k 1 and 10, gamma 0.995 and 0.999",
    6.75e5,
    1904,
    "7 and 8",
    AVX512_EPYC,
    "2026-12-23",
)
# measured: `python cli.py sweep --profile long --slice long-2 --workers 2 --threads 1`, the slice's 15 runs (k 3, 5
# and 20 at gamma 0.95, d 50) trained fresh under CONFIG_VERSION 4 on the same machine as long-7, right after it:
# populations of 7 (kmax 5, done at about 1950 s) and 8 (kmax 20, the critical path at 2215 s), nothing else on the
# cores but light reading
MID_K_RATE = _sweep_rate(
    "long-2", "15 runs trained fresh, k 3, 5 and 20", 6.75e5, 2215, "7 and 8", AVX512_EPYC, "2026-12-24"
)
# measured: `python cli.py sweep --profile long --slice long-3 --workers 2 --threads 1`, the slice's 15 runs (d 25 at
# k 1, 10 and 50) trained fresh under CONFIG_VERSION 4 on the same machine as long-2, after it: populations of 7
# (kmax 10, done at about 1900 s) and 8 (kmax 50, the critical path at 2533 s); the book test shared the cores for
# 4 min while only the kmax-50 population was left
D25_RATE = _sweep_rate(
    "long-3", "15 runs trained fresh, d 25 at k 1, 10 and 50", 6.75e5, 2533, "7 and 8", AVX512_EPYC, "2026-12-24"
)
# measured: `python cli.py sweep --profile long --slice long-11 --workers 2 --threads 1`, the slice's 20 runs (k 1,
# 10, 20 and 50 on Large-Maze at gamma 0.95, d 50, 45,000 updates) trained fresh under CONFIG_VERSION 4 (issue 38):
# populations of 10 (k 1 and 10; kmax 10, done after about 5,500 s) and 10 (k 20 and 50; kmax 50, the critical path
# at 6,541 s). Tests, book builds and helpers' jobs shared the 2 cores for most of it, so the clean rate is higher.
LARGE_MAZE_RATE = _sweep_rate(
    "long-11",
    "20 runs trained fresh, k 1, 10, 20 and 50 on Large-Maze",
    9e5,
    6541,
    "10 and 10",
    AVX512_EPYC,
    "2026-12-24",
    " (tests and book builds shared the 2 cores for most of it)",
)
# measured: `python cli.py sweep --profile long --slice long-10 --workers 2 --threads 1`, the slice's 20 runs (k 1,
# 10, 20 and 50 on Maze at gamma 0.95, d 50, 45,000 updates) trained fresh under CONFIG_VERSION 4 (issue 38):
# populations of 10 (k 1 and 10; kmax 10, done after about 6,110 s) and 10 (k 20 and 50; kmax 50, the critical path
# at 6,967 s). Book builds, tests and a clean-clone CI run (26 min of it) shared the 2 cores for most of it.
MAZE_RATE = _sweep_rate(
    "long-10",
    "20 runs trained fresh, k 1, 10, 20 and 50 on Maze",
    9e5,
    6967,
    "10 and 10",
    AVX512_EPYC,
    "2026-12-25",
    " (book builds, tests and a clean-clone CI run shared the 2 cores for most of it)",
)
# long-8 retrained whole on 2026-12-25 for the path metric (issue 38): every recorded number equal to the
# earlier bundle's (fb_core.results.verify.compare_run, 20 of 20), path coverage added; --max-population 3
COVERAGE_RATE = _sweep_rate(
    "long-8",
    "20 runs retrained for the path metric, k 1, 3, 10 and 50 on Large-Maze at equal base steps",
    428730,
    3884,
    "3 and 2 per k",
    AVX512_EPYC,
    "2026-12-25",
    " (a clean-clone CI run, tests and a results verify shared the 2 cores for most of it)",
)
HORIZON_K50_RATE = _sweep_rate(
    "long-12",
    "5 runs resumed from checkpoints at 5,000 and 10,000 updates, k = 50 at gamma 0.774",
    1.9e5,
    3771,
    "3 and 2",
    AVX512_EPYC,
    "2026-12-25",
    " (helpers' tests and book builds shared the 2 cores; the slice's first 3.5e4 "
    "updates were trained in two earlier, interrupted sessions)",
)
# measured: `python cli.py train bench --ceiling-only` (setting pixels:1:2, the default path): one image
# update (batch 128, 64 x 64 frames, 4 conv layers of 32 channels) of one agent on 2 threads takes 457 ms, its
# convolutions and products 42.5 GFLOP at 93 GFLOP/s, 84 % of that CPU's fp32 ceiling (110 GFLOP/s), on the
# project's earlier AVX2-only 2-core EPYC (no bf16 matrix units there; this session's EPYC has AVX512-BF16, unmeasured).
PIXEL_UPDATE_S = 0.457


def pixel_pilot() -> dict:
    """Claim 12's image pilot, measured before any image study was designed: one k = 10 image
    run of the long rung's sizes at batch 32 for 3,000 updates (its command, CPU, evaluations and
    timings: fb_core/experiments/data/pixel_pilot.json)."""
    import json
    from pathlib import Path

    return json.loads((Path(__file__).with_name("data") / "pixel_pilot.json").read_text(encoding="utf-8"))


def _pixel_cost() -> str:
    """Why the long rung trains no image study, from the pilot's own numbers: a k = 10 image run
    that never beat random actions held 10 steps has no effect for k = 1 to trail."""
    pilot = pixel_pilot()
    evals, steps = pilot["evaluations"], pilot["config"]["steps"]
    last, best = evals[-1], max(e["episodic_return"] for e in evals)
    random = last["random_success_rate"]
    core_hours = 6 * pilot["wall_s"] / 3600.0  # k 1 and 10 at 3 seeds, each at the pilot's wall time
    measured = (
        f"the pilot (data/pixel_pilot.json: one k = 10 image run at batch {pilot['config']['batch_size']}, "
        f"{steps:,} updates, one thread of a 2-core {pilot['cpu']['model']}) took {pilot['wall_s'] / 60:.0f} min "
        f"({1000 * pilot['timing_s']['update'] / steps:.0f} ms per update) and ended at return "
        f"{last['episodic_return']:.2f} (its best evaluation {best:.2f}; random actions held 10 steps "
        f"{random:.2f})"
    )
    later = _pixel_pilots_text()
    if later:
        return measured + "; " + later
    if best > random:
        return (
            measured + ": k = 10 with images learns at this budget, so an image study (k 1 and 10 at 3 seeds: "
            f"about {core_hours:.1f} core-hours) is the next slice to design; none is trained yet"
        )
    return (
        measured + ": k = 10 with images never beat random actions, so k = 1 has no effect to trail and a study "
        f"at this budget (k 1 and 10 at 3 seeds: about {core_hours:.1f} core-hours) cannot decide claim 12's "
        f"part; the paper's batch 128 costs {PIXEL_UPDATE_S * 1000:.0f} ms per update on 2 threads (`python "
        "cli.py train bench --ceiling-only`, setting pixels:1:2), so a budget where images learn is beyond a "
        "slice of about 2 hours. Claim 12 stays not testable on this CPU (the full profile's image runs are "
        "for a GPU)"
    )


def _pixel_pilots_text() -> str:
    """The pilots of issue 41 (data/pixel_pilots.json: the image update's cost table, then each
    pilot judged by the rule of fb_core/experiments/pilots.py) in words, the latest one deciding
    what follows; empty before the first."""
    from fb_core.experiments.pilots import LAST_EVALS, pilots, pilots_cost

    runs, cost = pilots(), pilots_cost()
    if not runs:
        return ""
    ms = {(r["size"], r["path"]): r["ms_per_update"] for r in cost["rows"]} if cost else {}
    text = "then (issue 41, data/pixel_pilots.json) "
    if ("pixels-32", "fp32") in ms and ("pixels", "fp32") in ms:
        text += (
            f"an image update at 32 x 32 and batch 128 cost {ms[('pixels-32', 'fp32')]:.0f} ms against "
            f"{ms[('pixels', 'fp32')]:.0f} at 64 x 64 (one thread, `train bench --ceiling-only`), and "
        )
    said = []
    for p in runs:
        d, s = p["design"], p.get("state")
        beside = (
            f"; the state run of the same budget and batch {s['statistic']:.2f} over its last {LAST_EVALS}"
            if s and s.get("statistic") is not None
            else ""
        )
        rank = [e.get("stable_rank") for e in p["curve"]][-1]
        rank_state = [e.get("stable_rank") for e in s["curve"]][-1] if s and s.get("curve") else None
        if rank is not None:  # a representation collapsed to rank 1 learns no goal
            beside += f"; the stable rank of F B^T at its last evaluation {rank:.2f}" + (
                f" (the state run's {rank_state:.2f})" if rank_state is not None else ""
            )
        sp, sp_state = p.get("spread"), (s or {}).get("spread")
        if sp:  # how far the run left a collapsed start (B's embeddings of the free positions nearly parallel)
            beside += f"; the mean cosine of its B embeddings after its last update {sp['final']['b_mean_cosine']:.3f}"
            if sp_state:
                beside += f" (the state run's {sp_state['final']['b_mean_cosine']:.3f})"
        said.append(
            f"the pilot {p['name']} (k = {d['k']}, {d['pixel_size']} x {d['pixel_size']}, batch {d['batch_size']}, "
            f"augmentation pad {d['aug_pad']}, lr {d['lr_f']:g}, {d['steps']:,} updates, {p['ms_per_update']:.0f} ms "
            f"an update) was {p['decision']['reading']}{beside}"
        )
    text += "; ".join(said)
    sp, sp_state = runs[-1].get("spread"), (runs[-1].get("state") or {}).get("spread")
    if sp:  # the diagnosis: at init the encoder's features barely move with the position, so B does not
        from fb_core.train.inference import SPREAD_GRID

        init, n = sp["init"], SPREAD_GRID
        text += (
            f". At init the image runs' B gives the {init['points']} free positions of a {n} x {n} grid nearly "
            f"one direction (mean cosine {init['b_mean_cosine']:.4f}; the encoder's features "
            f"{100 * init['feature_spread']:.1f} % apart: the static background dominates them and the ball "
            "covers a few pixels)"
        )
        if sp_state:
            text += (
                f", the state runs' B does not ({sp_state['init']['b_mean_cosine']:.3f}; RBF features "
                f"{100 * sp_state['init']['feature_spread']:.0f} % apart)"
            )
    if runs[-1]["decision"]["go"]:
        last, ks, cores, slice_h = runs[-1], (1, 10), 2, 2  # the study's k; a slice: at most 2 hours on 2 cores
        n = len(ks) * len(LONG_SEEDS)
        core_h = n * last["design"]["steps"] * last["ms_per_update"] / 1000 / 3600
        return text + (
            f". An image study at that design (k {ks[0]} and {ks[1]}, {len(LONG_SEEDS)} seeds: {n} runs of "
            f"{last['design']['steps']:,} updates, about {core_h:.1f} core-hours at the pilot's "
            f"{last['ms_per_update']:.0f} ms an update, so {math.ceil(core_h / (cores * slice_h)):d} slices of at most "
            f"{slice_h} hours on {cores} cores) is this rung's study pixels: the slices long-13, long-14 and long-15, "
            "with state runs of the same budget and batch beside it (long-16)"
        )
    return (
        text + ". Images have not learnt at any design tried, so claim 12 stays not testable on this CPU until a "
        "pilot passes (each next pilot changes one thing, its reason written before it runs: "
        "fb_core/experiments/pilots.py)"
    )


PIXEL_COST = _pixel_cost()

#: issue 41: the image study's design, the fourth pilot's (fb_core/experiments/data/pixel_pilots.json,
#: "k10-32px-b128-30000-pad2", go), at the long rung's evaluation and checkpoint intervals
IMAGE_DESIGN = {
    "obs": "pixels",
    "env": "four-rooms",  # the default map, the paper's image runs' (claim 12 reads fd["env"])
    "gamma": 0.95,  # the rung's default
    "d": 50,  # the rung's default
    "pixel_size": 32,  # 32 x 32 x 3 frames: an update costs about a sixth of 64 x 64's here (pixel_pilots.json)
    "batch_size": 128,  # the paper's image batch
    "aug_pad": 2,  # the random-shift pad scaled to the frame (4 px at 64 x 64 -> 2 at 32 x 32)
    "steps": 30_000,  # the budget the fourth pilot passed at (its third, 15,000, did not)
}
#: the state runs beside the image runs in Fig. 6 (a): the same budget and batch, state inputs (RBF features)
IMAGE_STATE_DESIGN = {
    "obs": "state",
    **{f: IMAGE_DESIGN[f] for f in ("env", "gamma", "d", "batch_size", "steps")},
}
# measured: `python cli.py sweep --profile long --slice long-13 --workers 2 --threads 1 --max-population 1`, the slice's
# 4 image runs (k 1 and 10, seeds 1 and 2; 32 x 32, batch 128, 30,000 updates) trained fresh under CONFIG_VERSION 4
# (issue 41): one run per worker, k = 1 first (both done at about 3,370 s), then k = 10; tests shared the 2 cores
# for about 25 min of the first round and long-16's sweep for the last minutes of the second
IMAGE_RATE = _sweep_rate(
    "long-13",
    "4 image runs trained fresh, k 1 and 10 at 32 x 32, batch 128",
    1.2e5,
    7356,
    "1 each",
    AVX512_EPYC,
    "2026-12-25",
    " (tests shared the 2 cores for part of it)",
)
# measured: `python cli.py sweep --profile long --slice long-16 --workers 2 --threads 1`, the slice's 10 state runs (k 1
# and 10, seeds 1-5, batch 128, 30,000 updates) trained fresh under CONFIG_VERSION 4 (issue 41): populations of 5 and 5,
# one per worker; long-13's last image run shared the cores for its first minutes
IMAGE_STATE_RATE = _sweep_rate(
    "long-16",
    "10 state runs trained fresh at the image budget, k 1 and 10, batch 128",
    3e5,
    1422,
    "5 and 5",
    AVX512_EPYC,
    "2026-12-25",
    " (long-13's last image run shared the cores at first)",
)
#: claim 12's k: 1 (the baseline) and 10 (the paper's default, the pilot's); k = 50 does not fit the budget
IMAGE_K = (1, 10)
#: five seeds, the paper's count, fresh: the pilots' seed 0 decided the design, so it stays out of the verdict
IMAGE_SEEDS = (1, 2, 3, 4, 5)

LONG = Profile(
    name="long",
    train_profile="extended",
    description=(
        f"long: the reduced sizes (hidden 64, batch 256, d 50, lr 3e-4) at {LONG_STEPS:,} updates per run "
        "(3x the extended rung), five seeds, trained and committed in slices"
    ),
    budget=(
        "several hours on a 2-core CPU, trained in slices of at most about 2 hours each "
        "(`python cli.py status --profile long` lists the slices, which are committed and what the rest "
        "costs)"
    ),
    figure_defaults=REDUCED.figure_defaults,
    overrides=_ro({"steps": LONG_STEPS, "eval_interval": 5000, "checkpoint_interval": 5000}),
    studies=(
        Study(
            "k",
            _grid(k=PAPER_K, gamma=(0.95,), d=(50,))
            + _grid(env=("maze", "large-maze"), k=OTHER_MAP_K, gamma=(0.95,), d=(50,)),
            LONG_SEEDS,
            (4, 5, 6, 9, 10, 13, 15, 16),
            "every paper k on the default Four-Rooms slice, five seeds, 3x extended's updates: the open "
            "question whether k = 10 overtakes k = 50 with training (claims 6, 10), and the spectral and "
            "Bellman claims with the seeds their power asks for (extended: claim 6 needs about 6 seeds, claim "
            "4 (b) 5, at the effects and spreads seen at 15,000 updates). Then k 1, 10, 20 and 50 on Maze "
            "(long-10) and on Large-Maze (long-11), the same sizes: the paper says the best k depends on the "
            "environment, so claims 5, 6 and 10 are read on every map (issue 38; each point's design check: "
            "fb_core.experiments.design.map_point_checks). Large-Maze's runs also give claim 13 as the paper "
            "measures coverage: one interaction per training step, the same updates for every k",
        ),
        Study(
            "k_x_d",
            _grid(k=(1, 10, 50), d=(25,), gamma=(0.95,)) + _grid(k=(1,), d=LONG_CLAIM7_D, gamma=(0.95,)),
            LONG_SEEDS,
            (7, 10, 14),
            "d 25 at k 1, 10 and 50 (claim 10's second slice), and d 8, 16, 32 and 64 at k = 1 (claim 7, "
            "smallest against largest d): every d at or below the networks' width. F's and B's output layers "
            "are Linear(hidden, d), so rank(F B^T) <= min(d, hidden = 64): a d above the width cannot use its "
            "extra dimensions and would build 'no gain from d' in (the retired d 100 and 400 points). d / width "
            "spans 8/64 to 64/64, the paper's 25/256 to 256/256",
        ),
        Study(
            "k_x_gamma",
            K_X_GAMMA_POINTS + ({"k": 10, "gamma": 0.99, "d": 50}, {"k": 50, "gamma": K50_AT_K10_HORIZON, "d": 50}),
            LONG_SEEDS,
            (5, 8, 11, 15, 16),
            "gamma 0.999 at k 1 and 10 (claims 5, 8; extended: claim 8 (a) needs about 13 seeds at its effect), "
            "k = 1 at gamma 0.995 (the horizon match of k = 10 at 0.95, against k = 1: listed, never deciding "
            "claim 11), and k = 10 at gamma 0.99 (effective horizon 995 base steps), claim 11's horizon-matched "
            "pair without k = 1 against k = 50 at gamma 0.95 (975), and k = 50 at gamma 0.95^5 = 0.774, k = 10's "
            "horizon at 0.95 (195 base steps: long-12, issue 38), which asks whether k = 50's edge over k = 10 "
            "is its horizon",
        ),
        Study(
            "pixels",
            tuple({**IMAGE_DESIGN, "k": k} for k in IMAGE_K) + tuple({**IMAGE_STATE_DESIGN, "k": k} for k in IMAGE_K),
            IMAGE_SEEDS,
            (12,),
            "claim 12 (issue 41): k = 1 and k = 10 with image inputs at the design the fourth pilot passed "
            f"({IMAGE_DESIGN['pixel_size']} x {IMAGE_DESIGN['pixel_size']} frames, batch "
            f"{IMAGE_DESIGN['batch_size']}, augmentation pad {IMAGE_DESIGN['aug_pad']}, "
            f"{IMAGE_DESIGN['steps']:,} updates; the paper: 64 x 64, batch 128, 1,000,000), five fresh seeds "
            "(IMAGE_SEEDS: not the pilot's seed 0, on which the go decision was read). Each point's design "
            "check: fb_core.experiments.design.image_point_checks. Beside them, state runs at the same budget and "
            "batch (IMAGE_STATE_DESIGN), what Fig. 6 (a) sets the image runs against; they serve claim 12's figure "
            "only (own_claims_only: claim 11 reads the rung's state runs at 45,000 updates). " + PIXEL_COST,
            own_claims_only=True,
        ),
        Study(
            "coverage",
            tuple(
                {"env": "large-maze", "gamma": 0.95, "d": 50, **equal_base_steps(k, LONG_COVERAGE_BASE_STEPS)}
                for k in (1, 3, 10, 50)
            ),
            LONG_SEEDS,
            (13,),
            "fig:coverage on Large-Maze at equal base steps (60k per run), five seeds (extended: claim 13's "
            "parts need 11 or more seeds at their spread)",
        ),
        Study(
            "lr_ratio",
            tuple({"k": k, "gamma": 0.95, "d": 50, "lr_b": LR_RATIO_LR, "lr_actor": LR_RATIO_LR} for k in (10, 50)),
            LONG_SEEDS,
            (),
            "claim 6's sensitivity to the learning rates: k = 10 and k = 50 with B and the actor at a tenth of F's "
            "rate (3e-5 against 3e-4), the paper's ratio (1e-6 against 1e-5), where every rung trains all three at "
            "one rate; beside long-1's k = 10 and k = 50 at the rung's rates, does the sign of k = 10 - k = 50 "
            "change? (claims.lr_sensitivity, written before these runs). Not a claim's verdict: a reading under "
            "claim 6",
        ),
    ),
    # slices of at most about 2 hours each on 2 cores, each at a measured sweep rate (its own, or a committed slice's
    # of the same sizes; the extended rung's where none is): `status --profile long` prints each one's updates and cost
    slices=_slices(
        (
            "long-1",
            {
                "env": ("four-rooms",),
                "obs": ("state",),
                "gamma": (0.95,),
                "d": (50,),
                "k": (1, 10, 50),
                "lr_b": (RUNG_LR,),
                "steps": (LONG_STEPS,),
            },
            "k 1, 10 and 50 on the default Four-Rooms slice: claim 6's open question (does k = 10 overtake k = 50?) "
            "and claims 4, 5, 9 at five seeds (its own measured rate: k = 50 collects 50 base steps per agent step)",
            K50_RATE,
        ),
        (
            "long-2",
            {
                "env": ("four-rooms",),
                "obs": ("state",),
                "gamma": (0.95,),
                "d": (50,),
                "lr_b": (RUNG_LR,),
                "steps": (LONG_STEPS,),
            },
            "k 3, 5 and 20 on the default slice: the rest of the paper's k (claims 4, 10) (its own measured rate)",
            MID_K_RATE,
        ),
        (
            "long-3",
            {"env": ("four-rooms",), "gamma": (0.95,), "d": (25,)},
            "d 25 at k 1, 10 and 50: claim 10's second slice, claim 7's smallest d (its own measured rate)",
            D25_RATE,
        ),
        (
            "long-4",
            {"env": ("four-rooms",), "gamma": (0.95,), "d": (8, 16)},
            "d 8 and 16 at k = 1 (claim 7's smallest d, within the width 64; its own measured rate)",
            K1_RATE,
        ),
        (
            "long-5",
            {"env": ("four-rooms",), "gamma": (0.95,), "d": (32, 64)},
            "d 32 and 64 at k = 1 (claim 7's largest d, at the width 64; its own measured rate)",
            K1_WIDE_RATE,
        ),
        (
            "long-6",
            {"env": ("four-rooms",), "gamma": (0.99,)},
            "k = 10 at gamma 0.99: claim 11's horizon-matched pair (995 base steps) against long-1's k = 50 at gamma "
            "0.95 (975), the pair without k = 1 that decides the claim; long-1's measured rate (the same sizes)",
            K50_RATE,
        ),
        (
            "long-7",
            {"env": ("four-rooms",), "gamma": (0.995, 0.999), "lr_b": (RUNG_LR,)},
            "gamma 0.999 at k 1 and 10 and k = 1 at gamma 0.995, the horizon match of k = 10 at 0.95 (claims 5, 8, 11) "
            "(its own measured rate)",
            GAMMA_RATE,
        ),
        (
            "long-8",
            {"env": ("large-maze",), "steps": LONG_COVERAGE_STEPS},
            "the Large-Maze coverage study at equal base steps (claim 13; its own measured rate, retrained "
            "for the path metric)",
            COVERAGE_RATE,
        ),
        (
            "long-9",
            {"lr_b": (LR_RATIO_LR,)},
            "claim 6's learning-rate sensitivity: k 10 and 50 with B and the actor at a tenth of F's rate "
            "(long-1's measured rate: the same sizes)",
            K50_RATE,
        ),
        (
            "long-10",
            {"env": ("maze",)},
            "k 1, 10, 20 and 50 on Maze at gamma 0.95, d 50: claims 5, 6 and 10 on a second map (issue 38; its own "
            "measured rate)",
            MAZE_RATE,
        ),
        (
            "long-11",
            {"env": ("large-maze",), "steps": (LONG_STEPS,)},
            "k 1, 10, 20 and 50 on Large-Maze at gamma 0.95, d 50: claims 5, 6 and 10 on a third map, and claim 13 at "
            "equal agent steps, the paper's way (issue 38; its own measured rate)",
            LARGE_MAZE_RATE,
        ),
        (
            "long-12",
            {"env": ("four-rooms",), "gamma": (K50_AT_K10_HORIZON,)},
            "k = 50 at gamma 0.95^5 = 0.774, k = 10's horizon at 0.95 (195 base steps): is k = 50's edge over k = 10 "
            "its horizon? (issue 38; its own measured rate)",
            HORIZON_K50_RATE,
        ),
        (
            "long-13",
            {"obs": ("pixels",), "seed": IMAGE_SEEDS[:2]},
            "claim 12's image runs, seeds 1 and 2 at k 1 and 10 (issue 41): four runs of 30,000 updates, one core "
            "each, two at a time (its own measured rate)",
            IMAGE_RATE,
        ),
        (
            "long-14",
            {"obs": ("pixels",), "seed": IMAGE_SEEDS[2:4]},
            "claim 12's image runs, seeds 3 and 4 at k 1 and 10 (long-13's measured rate: the same sizes)",
            IMAGE_RATE,
        ),
        (
            "long-15",
            {"obs": ("pixels",), "seed": IMAGE_SEEDS[4:]},
            "claim 12's image runs, seed 5 at k 1 and 10 (long-13's measured rate: the same sizes)",
            IMAGE_RATE,
        ),
        (
            "long-16",
            {"obs": ("state",), "steps": (IMAGE_DESIGN["steps"],)},
            "the state runs beside the image runs (Fig. 6 (a)): k 1 and 10, seeds 1-5, at the image runs' budget and "
            "batch (its own measured rate)",
            IMAGE_STATE_RATE,
        ),
    ),
    # the same sizes as the extended rung (hidden 64, batch 256, d 50, lr 3e-4): its measured
    # sweep rate is this rung's estimate, except where a slice measured its own (d 400)
    throughputs=tuple(
        Throughput(t.device, t.agent_updates_per_s, "the extended rung's, at the same sizes: " + t.measured, t.workers)
        for t in EXTENDED.throughputs
    ),
    reasons=_ro(
        {
            **{
                k: v
                for k, v in EXTENDED.reasons.items()
                if k in ("hidden", "lr_f", "lr_b", "lr_actor", "batch_size", "rbf_per_axis", "replay_size", "d")
            },
            "steps": f"{LONG_STEPS:,} updates per run (3x the extended rung): "
            "the extended rung's best k moved from 50 at "
            "5,000 updates to 20 at 15,000 and k = 10 gained most; whether the order settles is the question",
            "seeds": "five seeds per point, the paper's: the extended rung's intervals ask for 5 or more where a claim "
            "is close to a decision (the claims page gives the seeds each undecided part needs)",
            "k values": "every paper k on the default slice; 1, 10, 50 at d 25; 1 and 10 at gamma 0.999; 1 at the "
            "other d; 10 at gamma 0.99",
            "d values": "8, 16, 25, 32, 50 and 64: claim 7's range within the width 64 (rank(F B^T) <= min(d, 64); the "
            "paper's 25 to 400 at width 256 is 0.1 to 1.6 times its width, 8 to 64 here 0.125 to 1)",
            "gamma values": "0.95, 0.99 (claim 11's pair with k = 50 at 0.95), 0.995 and 0.999",
            "environments": "Four-Rooms and Large-Maze (coverage at equal base steps)",
            "image runs": (
                f"k {' and '.join(map(str, IMAGE_K))} at {IMAGE_DESIGN['pixel_size']} x {IMAGE_DESIGN['pixel_size']} "
                f"frames (the paper: 64 x 64), batch {IMAGE_DESIGN['batch_size']} (the paper's), augmentation pad "
                f"{IMAGE_DESIGN['aug_pad']} (4 at 64 x 64), {IMAGE_DESIGN['steps']:,} updates (the paper: "
                "1,000,000, about 18 h a run on a GPU), seeds 1-5: " + PIXEL_COST
            ),
            "runs": "the points each claim needs, at five seeds, in slices of at most about 2 hours each",
        }
    ),
    max_population=16,  # the fastest plan measured on 2 cores: 2 workers x 1 thread, populations of at most 16
)

PROFILES: dict[str, Profile] = {"reduced": REDUCED, "extended": EXTENDED, "long": LONG, "full": FULL}

#: The budget ladder, cheapest first: the claims page of a profile's book shows a column for
#: every rung whose runs are complete in the store, and the book of a rung imports the
#: committed bundles of the rungs below it (results/NAME.tar.gz, or one per slice) for those columns.
LADDER = ("reduced", "extended", "long", "full")


def rungs_below(name) -> tuple:
    """The ladder's rungs cheaper than profile `name` ('extended' -> ('reduced',))."""
    name = get_profile(name).name
    return LADDER[: LADDER.index(name)] if name in LADDER else ()


def get_profile(name) -> Profile:
    """'reduced' | 'extended' | 'long' | 'full' -> the Profile (a Profile passes through); UsageError otherwise."""
    if isinstance(name, Profile):
        return name
    validate.choice("profile", name, PROFILES)
    return PROFILES[name]
