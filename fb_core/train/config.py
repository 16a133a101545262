"""Training configuration: one frozen dataclass per run, JSON round-trip, population keys.

A `TrainConfig` resolves everything a run needs. Values marked "paper" come from the
appendix "Hyperparameters" of the paper (table tab:hyperparameters) or its experimental
setup; "reference" from the public FB implementations (docs/fb-algorithm.md);
"ours" are our choices, and "reduced" marks the reduced profile's deviations (a 2-core CPU
budget; a probe showed the paper's learning rates learn nothing within 10k updates).

The architecture reading of the paper's "Hidden Layers (Forward, Backward, Actor) [256, 256]":
width h = `hidden` for every network; B = Linear(in, h) -> LayerNorm -> tanh -> Linear(h, h) ->
ReLU -> Linear(h, d) -> sqrt(d) sphere (two hidden layers of h); F and the actor = two
embeddings Linear(in, h) -> LayerNorm -> tanh -> Linear(h, h/2) -> ReLU, concatenated (width h),
then one hidden Linear(h, h) -> ReLU and the output layer (two hidden layers of h after the
input embedding). See fb_core/fb/networks.py.

Members of a population may differ only in the fields of `MEMBER_FIELDS` (seed, k, gamma,
learning rates, divergence bound); every other field is part of `shape_key`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from fb_core import validate
from fb_core.errors import UsageError

ENVS = ("four-rooms", "maze", "large-maze")
OBS_TYPES = ("state", "pixels")
EVAL_Z = ("goal", "reward")
PROFILES = ("reduced", "extended", "full")
# 2: FB conventions of Meta Motivo by default (issue 9); sim='device' (batched device environments,
# counter-based random streams) and adam='onepass' (issue 12). (sim='host', adam='v1' and our
# version-1 conventions gave version 1's numbers; retired, see below.)
# 3 (issue 18): a run's numbers no longer depend on how it is trained (threads, population,
# position in it: fb_core/fb/layers.py one_thread and _ALIGN_BYTES), arith='v3' (the losses
# without N x N matrices, a faster tanh, one addcmul per LayerNorm) and the precision field.
# arith='v2' gives version 2's arithmetic (version 2 itself gave a member other numbers at other
# positions of a population and with other thread counts; version 3 gives the member-alone,
# one-thread numbers whatever the plan).
# 4: a wall contact's push no longer depends on the batch's other rows (PointMaze.physics: the
# corner candidates only where there is a corner; before, a face penetration below the program's
# rounding slack got no push when another environment of the population touched a corner, and
# the face push otherwise): version 3's "whatever the plan" held except for that rare event.
CONFIG_VERSION = 4
#: The modules of the FB update (FBAgent.update and what it runs), and (CONFIG_VERSION, the hash of
#: their code) as last confirmed: tests/test_update_version.py fails when `update_code_hash()` or
#: CONFIG_VERSION differs from this record, so a change of the update's code is a decision: bump
#: CONFIG_VERSION when a number moves, or record the new hash under the same version when none
#: does (docs/fb-algorithm.md, "Changing the FB update").
UPDATE_MODULES = (
    "fb_core.fb.agent",
    "fb_core.fb.losses",
    "fb_core.fb.networks",
    "fb_core.fb.layers",
    "fb_core.fb.optim",
)
UPDATE_CODE = (4, "838a4d1286c73df2")
# The one-path update (issue 26) retired the code of sim='host', adam='v1', arith='v2' and of our
# version-1 conventions that neither reference code base uses (`RETIRED_CONVENTIONS`): each field
# stays, pinned to its one value, so that run ids do not change; the retired code is in git history
# (`git log -S "def _collect_device"` finds the last commit that had it).
SIMS = ("device",)
ADAMS = ("onepass",)
ARITHS = ("v3", "v3-dense")
#: arith -> the agent's loss form (fb_core.fb.losses.LOSS_FORMS)
LOSS_FORM_OF_ARITH = {"v3": "auto", "v3-dense": "dense"}
PRECISIONS = ("fp32", "bf16")


def _convention(what: str, retired: tuple[str, ...] = (), **choices: str) -> dict:
    """Field metadata of an FB convention: what it is, and its choices (the first is the default
    of the full profile, Meta Motivo's) with their sources; `retired`: the choices whose code
    left the trainer (our version-1 conventions with no reference behind them), still
    documented. Read by fb_core/analysis/hyperparameters.py (the book's conventions table)."""
    return {"convention": what, "choices": dict(choices), "retired": tuple(retired)}


@dataclass(frozen=True)
class TrainConfig:
    """Everything that defines one training run (flat, so `dataclasses.replace` is easy)."""

    # --- task -------------------------------------------------------------------------------
    env: str = "four-rooms"
    """Maze map: 'four-rooms' | 'maze' | 'large-maze' (paper: the three OGBench-style tasks)."""
    obs: str = "state"
    """'state': (x, y) through the RBF encoder (paper, after Touati & Ollivier 2021);
    'pixels': 64x64x3 top-down images through a DrQ-style CNN (paper, fig:ablations_extra a)."""
    k: int = 10
    """Action repetition: one agent step = k base steps (paper default 10). A step that reaches
    the goal or the time limit stops early, so such a row covers fewer than k base steps
    (fb_core/fb/agent.py)."""
    max_steps: int = 1000
    """Episode time limit in BASE environment steps, the same for every k (ours: so k does not
    change the time the agent has; OGBench navigate tasks use 1000)."""
    num_envs: int = 1
    """Environments per agent during training (paper/probe: one environment per agent)."""
    rbf_per_axis: int = 21
    """RBF centres per axis, a grid over the arena (reference T21: 21 x 21 = 441 features;
    reduced: 11 x 11)."""
    pixel_size: int = 64
    """Image side for obs='pixels' (paper: 64 x 64 x 3)."""

    # --- FB objective ----------------------------------------------------------------------
    gamma: float = 0.95
    """NOMINAL discount, i.e. of the k-repeat MDP (paper, experimental setup: 0.95);
    gamma_eff = gamma ** (1 / k)."""
    d: int = 100
    """Embedding dimension of F and B (paper default 100)."""
    orth_coef: float = 1.0
    """Coefficient of the orthonormality loss of B (paper: 1.0, Meta Motivo's ortho_coef = 1;
    the loss it multiplies is set by `orth_form`)."""
    ensemble: int = 2
    """Forward ensemble size (paper: 2); the FB target aggregates the members with
    `fb_target_agg`, the actor's Q takes their min."""
    tau: float = 0.01
    """Soft target update rate for F and B, every step (reference: 0.01)."""
    z_buffer_ratio: float = 0.5
    """Share of z drawn as proj(B(s)) of a replay state, the rest from the sqrt(d) sphere
    (paper: 0.5)."""
    z_hold: int = 10
    """Agent steps the acting z is held before resampling; also resampled at episode start
    (paper: 10)."""

    # --- FB conventions (issue 9) ----------------------------------------------------------
    # Where the two reference code bases differ, or where our first version differed from
    # both. Default (the full profile): what Meta Motivo, the paper's code base, does
    # (facebookresearch/metamotivo: metamotivo/fb/agent.py, metamotivo/nn_models.py, and its
    # point-mass configuration examples/fb_train_dmc.py). controllable_agent =
    # facebookresearch/controllable_agent url_benchmark/agent/fb_ddpg.py, url_benchmark/utils.py.
    # Choices of our version 1 that no reference uses are retired (documented, no longer valid).
    fb_target_agg: str = field(
        default="mean",
        metadata=_convention(
            "FB target: aggregate of the F ensemble in T = agg_k Fbar_k(s', a', z) . Bbar(s'_j); the "
            "actor's Q is the min in every case (Meta Motivo's actor_pessimism_penalty = 0.5 is the min "
            "for two members; controllable_agent: torch.min(Q1, Q2))",
            mean="Meta Motivo: get_targets_uncertainty with fb_pessimism_penalty = 0 (examples/fb_train_dmc.py)",
            min="controllable_agent: torch.min(target_M1, target_M2) (fb_ddpg.py update_fb); our version 1",
        ),
    )
    orth_form: str = field(
        default="metamotivo",
        metadata=_convention(
            "Orthonormality loss of B, C = B B^T over the batch",
            metamotivo="Meta Motivo update_fb: 1/2 mean_{i!=j} C_ij^2 - mean_i C_ii",
            controllable_agent="controllable_agent update_fb: mean_{i!=j} C_ij^2 - 2 mean_i C_ii, twice "
            "Meta Motivo's at the same orth_coef; our version 1",
        ),
    )
    actor_update: str = field(
        default="after_f",
        metadata=_convention(
            "Order of the actor's update within one update step",
            after_f="both references (update_fb, then update_actor): F, B and the pixel encoder take "
            "their Adam step, then the actor's loss uses the updated F",
            joint="one backward pass, the actor's loss with F from before the step; our version 1",
            retired=("joint",),
        ),
    )
    f_init_gain: str = field(
        default="relu",
        metadata=_convention(
            "Gain of the orthogonal init of F's weights (B and the actor: gain 1 in both references)",
            relu="sqrt(2): Meta Motivo's weight_init gives its parallel ensemble layers (DenseParallel) "
            "calculate_gain('relu')",
            linear="1: controllable_agent (nn.Linear, orthogonal_ with gain 1); our version 1",
        ),
    )
    conv_init_gain: str = field(
        default="relu",
        metadata=_convention(
            "Gain of the orthogonal init of the pixel encoder's convolutions (Meta Motivo has none)",
            relu="sqrt(2): controllable_agent utils.weight_init for nn.Conv2d, as DrQ-v2",
            linear="1: our version 1",
            retired=("linear",),
        ),
    )
    action_clamp: str = field(
        default="straight_through",
        metadata=_convention(
            "Clamp of noisy actions to the box (acting, target policy, actor's loss)",
            straight_through="both references (TruncatedNormal._clamp): the value clamp(x, -1 + 1e-6, "
            "1 - 1e-6), the gradient of x, so clamped samples still train the actor",
            plain="torch.clamp to [-1, 1]: a clamped sample passes no gradient; our version 1",
            retired=("plain",),
        ),
    )
    acting_noise: str = field(
        default="unclipped",
        metadata=_convention(
            "Exploration noise when collecting data (target-policy and actor-loss noise: clipped to "
            "actor_clip in both references)",
            unclipped="both references act with dist.sample(), clip = None: mu + actor_std * eps",
            clipped="noise clipped to +-actor_clip; our version 1",
            retired=("clipped",),
        ),
    )
    z_other_state: str = field(
        default="permutation",
        metadata=_convention(
            "The other batch state whose B gives a training z (share z_buffer_ratio of the rows)",
            permutation="a random permutation of the batch: Meta Motivo sample_mixed_z, "
            "B(next_obs[randperm]) (controllable_agent permutes obs instead of next_obs)",
            with_replacement="independent uniform indices; our version 1",
            retired=("with_replacement",),
        ),
    )

    # --- networks ------------------------------------------------------------------------
    hidden: int = 256
    """Width h of F, B and actor (paper: [256, 256]; see the module docstring for the
    reading; reduced: 64)."""
    actor_std: float = 0.2
    """Std of the actor's Gaussian noise when acting, in the target policy and in the actor's
    loss (reference: 0.2, Meta Motivo's actor_std and controllable_agent's stddev_schedule)."""
    actor_clip: float = 0.3
    """Clip of the target-policy and actor-loss noise (reference: 0.3, stddev_clip in both);
    acting noise is clipped only if `acting_noise` = 'clipped'."""
    cnn_channels: int = 32
    """Channels of each of the 4 conv layers of the pixel encoder (reference, DrQ-v2: 32)."""
    aug_pad: int = 4
    """Random-shift augmentation padding for pixels (reference, DrQ-v2: 4)."""

    # --- optimisation ----------------------------------------------------------------------
    lr_f: float = 1e-5
    """Adam learning rate of F (paper: 1e-5; reduced: 3e-4)."""
    lr_b: float = 1e-6
    """Adam learning rate of B (paper: 1e-6; reduced: 3e-4)."""
    lr_actor: float = 1e-6
    """Adam learning rate of the actor (paper: 1e-6; reduced: 3e-4)."""
    batch_size: int = 512
    """Transitions per gradient step (paper: 512 for states, 128 for images; reduced: 256)."""
    replay_size: int = 1_000_000
    """Replay capacity in transitions per agent (paper: 1e6)."""

    # --- schedule --------------------------------------------------------------------------
    steps: int = 1_000_000
    """Gradient steps per agent; one k-repeat environment interaction per gradient step and
    environment (paper: 1e6; reduced: 3000; extended: 15,000)."""
    warmup_steps: int = 1000
    """Agent steps of uniform random actions before the first update (ours; probe: 1000)."""
    seed: int = 0
    """Seed of this member: networks, data collection, sampling (paper: five seeds)."""
    eval_interval: int = 20_000
    """Gradient steps between evaluations/diagnostics; also the last step (ours)."""
    eval_episodes: int = 50
    """Evaluation episodes with distinct random start and goal cells, the same for every agent
    (paper: 50)."""
    eval_z: str = "goal"
    """Task inference at evaluation: 'goal', z = proj(B(goal)) (ours; the paper's goal-reaching
    tasks), or 'reward', z_R = proj(sum_i r(s_i) B(s_i)) over up to `reward_samples` replay states
    with the sparse goal reward r (1 within the goal radius); falls back to 'goal' when no replay
    state is rewarded."""
    reward_samples: int = 10_000
    """Replay states used for reward inference (ours)."""
    eval_seed: int = 12345
    """Seed of the evaluation episodes (ours; shared by all runs so episodes are identical)."""
    checkpoint_interval: int = 20_000
    """Gradient steps between checkpoints (ours); a checkpoint is also written at the end."""
    divergence_bound: float = 1e5
    """A run is marked diverged when a loss is non-finite or the batch mean |Q| exceeds this
    (ours)."""
    diag_batch: int = 512
    """Replay transitions used for the Bellman errors and the spectral metrics (ours)."""
    adam: str = "onepass"
    """Adam's arithmetic (ours), pinned: 'onepass' = PyTorch's foreach-Adam form, in place
    (fb_core.fb.optim.adam_step, CONFIG_VERSION 2; version 1's 'v1' is retired)."""
    arith: str = "v3"
    """The networks' and losses' arithmetic (ours): 'v3' (CONFIG_VERSION 3, every run so far) = the FB
    and orthonormality losses from d x d Gram matrices, no N x N matrix
    (fb_core.fb.losses.fb_loss_gram; with fb_target_agg 'mean': 'min' needs the N x N target
    and stays dense), tanh as 2 sigmoid(2x) - 1 (absolute error at most 2e-7), the LayerNorm
    affine in one addcmul (fb_core/fb/layers.py; version 2's 'v2' is retired); 'v3-dense' =
    'v3' with both losses in their dense N x N form under every target aggregate (the agent's
    loss_form 'dense', fb_core.fb.losses.fb_losses: the form a new loss term goes into first;
    under 'min' the same numbers as 'v3', under 'mean' other float roundings, about 1e-7
    relative per update). A choice of this field, not a field of its own, so that no
    existing run id moves (the run id hashes every field)."""
    precision: str = "fp32"
    """The update's matrix products (ours): 'fp32', or 'bf16' = operands rounded to bfloat16,
    fp32 accumulation, bf16 results, on the matrix units where the machine has them (AMX /
    AVX512-BF16 CPUs, CUDA; emulated with the same numbers elsewhere: slower than fp32 there);
    parameters, Adam, losses, gradients and every elementwise operation stay fp32, and
    collection, evaluation and diagnostics run in fp32 (the `precision` argument of
    fb_core.fb.layers.bmm)."""
    sim: str = "device"
    """How environments and random numbers run (ours; it fixes the numbers, so it is part of
    the run), pinned: 'device' = all members' environments batched in one PointMaze on the
    trainer's device (per-member k by masking) and counter-based random streams per member on
    the device (fb_core/train/rng.py), no host sync inside a training step (CONFIG_VERSION 2;
    version 1's 'host' is retired)."""
    trainer_version: int = CONFIG_VERSION
    """The trainer's version (CONFIG_VERSION), part of the resolved config and so of the run
    id: a run or bundle of another version never resolves to today's run id (reported stale,
    retrained), and a config of another version is refused (ours)."""

    def __post_init__(self):
        validate_config(self)


#: The FB convention fields -> their valid choices (field metadata, see `_convention`).
CONVENTION_CHOICES = {
    f.name: tuple(c for c in f.metadata["choices"] if c not in f.metadata["retired"])
    for f in dataclasses.fields(TrainConfig)
    if "convention" in f.metadata
}
#: The FB convention fields -> their retired choices (documented; their code left the trainer).
RETIRED_CONVENTIONS = {
    f.name: f.metadata["retired"]
    for f in dataclasses.fields(TrainConfig)
    if "convention" in f.metadata and f.metadata["retired"]
}
INIT_GAINS = {"relu": 2.0**0.5, "linear": 1.0}  # torch.nn.init.calculate_gain of each name


def update_code_hash(sources: dict | None = None) -> str:
    """The first 16 hex digits of sha256 of the code of `UPDATE_MODULES`: each module's syntax
    tree without its bare strings (docstrings, attribute docstrings), written back by
    `ast.unparse`, so that comments, docstrings and formatting do not count and every other edit
    does. `sources`: module -> source text (default: the installed files), for tests."""
    import ast
    import hashlib
    import importlib.util

    def bare_string(stmt) -> bool:
        return isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant) and isinstance(stmt.value.value, str)

    h = hashlib.sha256()
    for mod in UPDATE_MODULES:
        text = (
            sources[mod] if sources is not None else open(importlib.util.find_spec(mod).origin, encoding="utf-8").read()
        )
        tree = ast.parse(text)
        for node in ast.walk(tree):
            for name in ("body", "orelse", "finalbody"):
                stmts = getattr(node, name, None)
                if isinstance(stmts, list) and any(bare_string(x) for x in stmts):
                    setattr(node, name, [x for x in stmts if not bare_string(x)] or [ast.Pass()])
        h.update(f"{mod}\n{ast.unparse(tree)}\0".encode())
    return h.hexdigest()[:16]


def agent_hparams(cfg: "TrainConfig"):
    """The agent's settings (fb_core.fb.agent.AgentHParams) of a config."""
    from fb_core.fb.agent import AgentHParams

    return AgentHParams(
        ensemble=cfg.ensemble,
        actor_std=cfg.actor_std,
        actor_clip=cfg.actor_clip,
        orth_coef=cfg.orth_coef,
        z_buffer_ratio=cfg.z_buffer_ratio,
        tau=cfg.tau,
        fb_target_agg=cfg.fb_target_agg,
        orth_form=cfg.orth_form,
        f_init_gain=INIT_GAINS[cfg.f_init_gain],
        conv_init_gain=INIT_GAINS[cfg.conv_init_gain],
        precision=cfg.precision,
        loss_form=LOSS_FORM_OF_ARITH[cfg.arith],
    )


# Fields in which members of one population may differ.
MEMBER_FIELDS = ("seed", "k", "gamma", "lr_f", "lr_b", "lr_actor", "divergence_bound")


def validate_config(cfg: TrainConfig) -> None:
    """Raise UsageError on an invalid field (called by TrainConfig itself)."""
    validate.choice("env", cfg.env, ENVS)
    validate.choice("obs", cfg.obs, OBS_TYPES)
    validate.choice("eval_z", cfg.eval_z, EVAL_Z)
    if cfg.trainer_version != CONFIG_VERSION:
        raise UsageError(
            f"invalid trainer_version {cfg.trainer_version!r}: this code is version {CONFIG_VERSION} "
            "(a run of another version cannot be resumed or reused; retrain it)"
        )
    validate.choice("sim", cfg.sim, SIMS)
    validate.choice("adam", cfg.adam, ADAMS)
    validate.choice("arith", cfg.arith, ARITHS)
    validate.choice("precision", cfg.precision, PRECISIONS)
    for name, choices in CONVENTION_CHOICES.items():
        if getattr(cfg, name) in RETIRED_CONVENTIONS.get(name, ()):
            raise UsageError(
                f"invalid {name} {getattr(cfg, name)!r}: retired (our version 1's, no reference uses it; "
                f"its code is in git history): choose from {', '.join(choices)}"
            )
        validate.choice(name, getattr(cfg, name), choices)
    for name in (
        "k",
        "max_steps",
        "num_envs",
        "rbf_per_axis",
        "pixel_size",
        "d",
        "ensemble",
        "z_hold",
        "hidden",
        "cnn_channels",
        "batch_size",
        "replay_size",
        "steps",
        "eval_interval",
        "eval_episodes",
        "checkpoint_interval",
        "diag_batch",
        "reward_samples",
    ):
        value = getattr(cfg, name)
        if isinstance(value, bool) or not isinstance(value, int):
            raise UsageError(f"invalid {name} {value!r}: must be an integer >= 1")
        validate.positive_int(name, value)
    for name in ("warmup_steps", "seed", "eval_seed", "aug_pad"):
        value = getattr(cfg, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise UsageError(f"invalid {name} {value!r}: must be an integer >= 0")
    if cfg.hidden % 2:
        raise UsageError(f"invalid hidden {cfg.hidden!r}: must be even (embeddings of hidden/2)")
    validate.discount(cfg.gamma)
    validate.float_in("tau", cfg.tau, 0.0, 1.0, closed=True)
    validate.float_in("z_buffer_ratio", cfg.z_buffer_ratio, 0.0, 1.0, closed=True)
    for name in ("lr_f", "lr_b", "lr_actor", "divergence_bound"):
        validate.float_in(name, getattr(cfg, name), 0.0, math.inf)
    for name in ("orth_coef", "actor_std", "actor_clip"):
        validate.float_in(name, getattr(cfg, name), 0.0, math.inf, closed=True)
        if not math.isfinite(getattr(cfg, name)):
            raise UsageError(f"invalid {name} {getattr(cfg, name)!r}: must be finite")


_FIELD_NAMES = tuple(f.name for f in dataclasses.fields(TrainConfig))
_FIELD_SET = frozenset(_FIELD_NAMES)


def config_to_dict(cfg: TrainConfig) -> dict:
    """JSON-able dict; `config_from_dict(config_to_dict(c)) == c` exactly (floats via repr).
    The same dict as `dataclasses.asdict` (every field is a str, int or float: the config is
    flat), read field by field: asdict's recursive copy made resolving the full profile's runs
    most of a book page's time."""
    return {name: getattr(cfg, name) for name in _FIELD_NAMES}


_DEFAULTS = config_to_dict(TrainConfig())  # every field at its default (make_config's base)


def config_from_dict(d: dict) -> TrainConfig:
    names = _FIELD_SET
    unknown = sorted(set(d) - names)
    if unknown:
        raise UsageError(f"unknown config fields {unknown}: valid fields are {sorted(names)}")
    return TrainConfig(**d)


def shape_key(cfg: TrainConfig) -> tuple:
    """Configs with equal shape_key can be trained together as one population: every field
    except the per-member ones (`MEMBER_FIELDS`)."""
    return tuple((f.name, getattr(cfg, f.name)) for f in dataclasses.fields(cfg) if f.name not in MEMBER_FIELDS)


# --- profiles ----------------------------------------------------------------------------
# "full": the paper's table. "reduced": a 2-core CPU budget; the probe of
# docs/fb-algorithm.md ("The probe behind the reduced sizes") learned at 5k updates with hidden 64, lr 3e-4, 121 RBF
# features, batch 256, d 50 on Four-Rooms; the reduced rung trains 3000 of them (the CI budget,
# fb_core/experiments/profiles.py REDUCED.reasons['steps']).
_PROFILE_DEFAULTS = {
    "full": dict(),
    "reduced": dict(
        hidden=64,
        lr_f=3e-4,
        lr_b=3e-4,
        lr_actor=3e-4,
        batch_size=256,
        rbf_per_axis=11,
        steps=3000,
        replay_size=100_000,
        eval_interval=1000,
        checkpoint_interval=1000,
        d=50,
    ),
    # "extended": the reduced sizes at 15,000 updates, 5x the reduced rung's 3000 (the budget
    # ladder's middle rung; fb_core/experiments/profiles.py EXTENDED says why 15,000).
    "extended": dict(
        hidden=64,
        lr_f=3e-4,
        lr_b=3e-4,
        lr_actor=3e-4,
        batch_size=256,
        rbf_per_axis=11,
        steps=15_000,
        replay_size=100_000,
        eval_interval=2500,
        checkpoint_interval=2500,
        d=50,
    ),
}


def profile_defaults(profile: str) -> dict:
    """The field overrides of a profile (a copy)."""
    validate.choice("profile", profile, PROFILES)
    return dict(_PROFILE_DEFAULTS[profile])


def make_config(profile: str = "reduced", **overrides) -> TrainConfig:
    """A TrainConfig from a profile's defaults and explicit overrides. Image runs get the
    paper's image batch size (128) unless batch_size is given."""
    values = profile_defaults(profile)
    if overrides.get("obs") == "pixels" and "batch_size" not in overrides:
        values["batch_size"] = 128
    values.update(overrides)
    return config_from_dict({**_DEFAULTS, **values})
