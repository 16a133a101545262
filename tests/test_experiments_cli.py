"""`status`, `sweep` and `claims` on the command line: bad input gets one line and exit 2 with
nothing written; status and claims read an (empty) store."""

from __future__ import annotations

import json

import pytest

import cli
from fb_core.analysis.registry import CLAIM_NUMBERS


@pytest.mark.parametrize(
    "argv",
    [
        ["status", "--profile", "medium"],
        ["sweep", "--profile", "reduced", "--only", "fig:nope"],
        ["sweep", "--profile", "reduced", "--workers", "two"],
        ["sweep", "--profile", "reduced", "--workers", "-1"],
        ["sweep", "--profile", "reduced", "--executor", "cloud"],
        ["sweep", "--profile", "reduced", "--device", "tpu"],
        ["sweep", "--profile", "reduced", "--max-population", "0"],
        ["sweep", "--profile", "full", "--executor", "slurm", "--slurm-time", "0"],
        ["sweep", "--profile", "full", "--executor", "slurm", "--runs-per-job", "x"],
        ["sweep", "--profile", "full", "--executor", "slurm", "--slurm-cluster", "aws"],
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(argv, tmp_path, capsys):
    runs = tmp_path / "runs"
    assert cli.main([*argv, "--runs-dir", str(runs)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cli.py: error: invalid") and "\n" not in err
    assert not runs.exists()


def test_slurm_without_sbatch_and_cuda_without_gpu_are_usage_errors(tmp_path, capsys, monkeypatch):
    import shutil

    import torch

    runs = tmp_path / "runs"
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert cli.main(["sweep", "--profile", "full", "--executor", "slurm", "--runs-dir", str(runs)]) == 2
    assert "sbatch" in capsys.readouterr().err
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert cli.main(["sweep", "--profile", "reduced", "--device", "cuda", "--runs-dir", str(runs)]) == 2
    assert "cuda" in capsys.readouterr().err
    assert not runs.exists()


def test_unwritable_runs_dir(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert cli.main(["status", "--profile", "reduced", "--runs-dir", str(blocker)]) == 2
    assert "runs-dir" in capsys.readouterr().err


def test_status_json_lists_every_run_as_missing(tmp_path, capsys):
    runs = tmp_path / "runs"
    assert cli.main(["status", "--profile", "reduced", "--json", "--runs-dir", str(runs)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["profile"] == "reduced" and out["counts"]["missing"] == len(out["runs"]) > 0
    assert {"run_id", "status", "k", "gamma", "d", "seed", "steps", "figures", "claims"} <= set(out["runs"][0])
    assert cli.main(["status", "--profile", "full", "--only", "coverage", "--runs-dir", str(runs)]) == 0
    text = capsys.readouterr().out
    assert "large-maze" in text and "60 missing" in text
    assert not runs.exists()


def test_sweep_with_nothing_missing_trains_nothing(tmp_path, capsys, monkeypatch):
    from fb_core.experiments.store import RunState, RunStore

    monkeypatch.setattr(RunStore, "state", lambda self, rid: RunState(rid, "done", "complete"))
    assert cli.main(["sweep", "--profile", "reduced", "--runs-dir", str(tmp_path / "r")]) == 0
    assert "nothing to do" in capsys.readouterr().out


def test_claims_json_lists_the_16_claims(tmp_path, capsys, monkeypatch):
    import fb_core.analysis.claims_discrete as cd

    from fb_core.analysis.schema import SCHEMA_VERSION, Verdict

    monkeypatch.setattr(
        cd,
        "discrete_claims",
        lambda settings: [Verdict(claim=n, verdict="holds", reason=None, evidence="stub") for n in (1, 2, 3)],
    )
    assert cli.main(["claims", "--profile", "reduced", "--json", "--runs-dir", str(tmp_path / "r")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [c["claim"] for c in out] == list(CLAIM_NUMBERS)
    assert all({"schema", "claim", "verdict", "evidence"} <= set(c) and c["schema"] == SCHEMA_VERSION for c in out)
    assert [Verdict.from_json(c).to_json() for c in out] == out  # the one JSON form reads back to itself
    assert all(
        {"updates", "paper_updates", "base_env_steps", "seeds", "statistic"} <= set(c["budget"]) for c in out[3:]
    )
    assert out[3]["verdict"] == "not yet reproduced" and "sweep --profile reduced" in out[3]["evidence"]


def test_estimates_name_their_measured_rate_or_say_it_is_unmeasured(tmp_path, capsys):
    """status uses a rate measured for the profile on that kind of device and names the
    measurement; where there is none it says the rate is unmeasured (the full profile's former
    7000/s was never measured); a sweep without an estimate needs --yes and writes nothing."""
    runs = tmp_path / "runs"
    assert cli.main(["status", "--profile", "extended", "--runs-dir", str(runs)]) == 0
    out = capsys.readouterr().out
    from fb_core.experiments.profiles import EXTENDED

    rate = EXTENDED.throughput("cpu")
    assert (
        f"at {rate.agent_updates_per_s:g} agent-updates/s (measured: the extended profile's sweep from an empty store"
        in out
    )
    assert cli.main(["status", "--profile", "extended", "--device", "cuda", "--runs-dir", str(runs)]) == 0
    assert "unmeasured" in capsys.readouterr().out
    assert cli.main(["status", "--profile", "full", "--json", "--runs-dir", str(runs)]) == 0
    est = json.loads(capsys.readouterr().out)["estimate"]
    assert est["assumed_agent_updates_per_s"] != 7000 and "paper" in est["rate_measured"]
    assert cli.main(["sweep", "--profile", "extended", "--device", "cuda", "--runs-dir", str(runs)]) == 2
    assert not runs.exists()


def test_status_and_sweep_select_runs_with_one_set_of_options():
    """Issue 43: the options that choose a profile's runs are one argparse parent shared by
    `status` and `sweep` (fb_core.commands.experiments._selection_parent): the same flags with the
    same help, so what status lists for them is what sweep trains."""
    import argparse

    from fb_core.commands.experiments import _selection_parent

    parser = cli.build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    shared = {a.dest: a.help for a in _selection_parent()._actions}
    assert {"profile", "only", "slice", "where", "set", "runs_dir"} <= set(shared)
    for name in ("status", "sweep"):
        opts = {a.dest: a.help for a in sub.choices[name]._actions}
        assert {k: opts.get(k) for k in shared} == shared, name
