"""Every command of cli.py with unwritable, missing and malformed path arguments and malformed
number arguments: exit code 2, one line on stderr naming the argument, no traceback, nothing
written. An exhaustive table (command x argument x bad value), run through cli.main in this
process (the same parser and dispatch as the script)."""

import os
from pathlib import Path

import pytest

import cli

UNWRITABLE_DIR = "/proc/fb-core-nope"  # /proc accepts no new files, even for root
BAD_NUMBERS = ("abc", "nan", "inf", "-1", "0", "1.5", "")

# (case id, argv with {tmp} for a scratch folder, the argument the error must name)
CASES = [
    # path arguments: outputs that cannot be written, missing folders, malformed paths
    ("mdp-export-unwritable", ["mdp", "export", "--env", "four-rooms", "--out", "/proc/nope.npz"], "out"),
    ("mdp-export-missing-folder", ["mdp", "export", "--out", "{tmp}/no/such/folder/x.npz"], "out"),
    ("mdp-export-folder", ["mdp", "export", "--out", "{tmp}"], "out"),
    ("mdp-export-trailing-slash", ["mdp", "export", "--out", "{tmp}/new/"], "out"),
    ("mdp-export-empty", ["mdp", "export", "--out", ""], "out"),
    ("mdp-export-nul", ["mdp", "export", "--out", "{tmp}/a\x00b.npz"], "out"),
    ("mdp-export-under-a-file", ["mdp", "export", "--out", "{tmp}/file.txt/x.npz"], "out"),
    ("env-show-unwritable", ["env", "show", "--out", "/proc/nope.png"], "out"),
    ("env-show-missing-folder", ["env", "show", "--out", "{tmp}/no/x.png"], "out"),
    ("env-show-bad-suffix", ["env", "show", "--out", "{tmp}/x.txt"], "out"),
    (
        "env-rollout-missing-actions",
        ["env", "rollout", "--start", "4,4", "--actions", "{tmp}/none.npy", "--out", "{tmp}/o.npy"],
        "actions",
    ),
    (
        "env-rollout-actions-folder",
        ["env", "rollout", "--start", "4,4", "--actions", "{tmp}", "--out", "{tmp}/o.npy"],
        "actions",
    ),
    (
        "env-rollout-actions-not-npy",
        ["env", "rollout", "--start", "4,4", "--actions", "{tmp}/file.txt", "--out", "{tmp}/o.npy"],
        "actions",
    ),
    (
        "env-rollout-unwritable",
        ["env", "rollout", "--start", "4,4", "--actions", "{tmp}/a.npy", "--out", "/proc/o.npy"],
        "out",
    ),
    (
        "env-rollout-bad-start",
        ["env", "rollout", "--start", "x,4", "--actions", "{tmp}/a.npy", "--out", "{tmp}/o.npy"],
        "start",
    ),
    ("train-unwritable", ["train", "--out", UNWRITABLE_DIR, "--steps", "10"], "out"),
    ("train-out-is-file", ["train", "--out", "{tmp}/file.txt", "--steps", "10"], "out"),
    ("train-out-empty", ["train", "--out", "", "--steps", "10"], "out"),
    # (a missing store is read as empty by status and claims: every run missing)
    ("status-store-is-file", ["status", "--profile", "reduced", "--runs-dir", "{tmp}/file.txt"], "runs-dir"),
    ("status-store-empty-path", ["status", "--profile", "reduced", "--runs-dir", ""], "runs-dir"),
    ("claims-store-is-file", ["claims", "--profile", "reduced", "--runs-dir", "{tmp}/file.txt"], "runs-dir"),
    ("claims-store-nul", ["claims", "--profile", "reduced", "--runs-dir", "{tmp}/a\x00b"], "runs-dir"),
    ("sweep-unwritable-store", ["sweep", "--profile", "reduced", "--runs-dir", UNWRITABLE_DIR], "runs-dir"),
    ("sweep-store-is-file", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/file.txt"], "runs-dir"),
    (
        "sweep-slurm-logs-unwritable",
        [
            "sweep",
            "--profile",
            "reduced",
            "--runs-dir",
            "{tmp}/s",
            "--executor",
            "slurm",
            "--slurm-cluster",
            "local",
            "--slurm-logs",
            UNWRITABLE_DIR,
        ],
        "slurm-logs",
    ),
    (
        "results-export-unwritable",
        ["results", "export", "--profile", "reduced", "/proc/nope.tar.gz", "--runs-dir", "{tmp}"],
        "FILE",
    ),
    (
        "results-export-missing-folder",
        ["results", "export", "--profile", "reduced", "{tmp}/no/b.tar.gz", "--runs-dir", "{tmp}"],
        "FILE",
    ),
    (
        "results-export-bad-suffix",
        ["results", "export", "--profile", "reduced", "{tmp}/b.zip", "--runs-dir", "{tmp}"],
        "FILE",
    ),
    (
        "results-export-store-is-file",
        ["results", "export", "--profile", "reduced", "{tmp}/b.tar.gz", "--runs-dir", "{tmp}/file.txt"],
        "runs-dir",
    ),
    ("results-import-missing", ["results", "import", "{tmp}/none.tar.gz", "--runs-dir", "{tmp}/s"], "FILE"),
    ("results-import-not-a-bundle", ["results", "import", "{tmp}/file.txt", "--runs-dir", "{tmp}/s"], "bundle"),
    (
        "results-import-unwritable-store",
        ["results", "import", "{tmp}/file.txt", "--runs-dir", UNWRITABLE_DIR],
        "runs-dir",
    ),
    # choices
    (
        "results-export-profile",
        ["results", "export", "--profile", "huge", "{tmp}/b.tar.gz", "--runs-dir", "{tmp}"],
        "profile",
    ),
    (
        "status-measure-device",
        ["status", "--profile", "reduced", "--measure", "--device", "tpu", "--runs-dir", "{tmp}"],
        "device",
    ),
    ("spectra-env", ["spectra", "--env", "nowhere"], "env"),
    ("figures-profile", ["figures", "--profile", "huge"], "profile"),
    ("figures-only", ["figures", "--profile", "reduced", "--only", "no_such_page"], "notebook"),
    ("status-only", ["status", "--profile", "reduced", "--only", "fig:nope", "--runs-dir", "{tmp}"], "fig:nope"),
    ("sweep-device", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--device", "tpu"], "device"),
    ("sweep-executor", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--executor", "cloud"], "executor"),
    # selections (--where / --set): an unknown field, a malformed value, a value no run takes
    ("sweep-where-field", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--where", "nope=1"], "nope"),
    ("sweep-where-value", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--where", "k=abc"], "k="),
    ("sweep-where-no-value", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--where", "k="], "k="),
    ("sweep-where-no-run", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--where", "seed=9"], "seed=9"),
    ("sweep-set-field", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--set", "bogus=1"], "bogus"),
    ("sweep-set-no-equals", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--set", "steps"], "steps"),
    ("sweep-set-value", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--set", "steps=1.5"], "steps"),
    ("sweep-set-zero", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--set", "steps=0"], "steps"),
    ("status-where-no-run", ["status", "--profile", "reduced", "--runs-dir", "{tmp}", "--where", "k=7"], "k=7"),
    ("status-set-value", ["status", "--profile", "reduced", "--runs-dir", "{tmp}", "--set", "gamma=x"], "gamma"),
    # a sweep far beyond a working day on this device
    ("sweep-full-on-cpu-without-yes", ["sweep", "--profile", "full", "--runs-dir", "{tmp}/s"], "--yes"),
]

# number arguments: every bad value for each (argv prefix, flag)
NUMBER_ARGS = [
    (["spectra"], "--k"),
    (["spectra"], "--gamma"),
    (["spectra"], "--resolution"),
    (["spectra"], "--slip"),
    (["mdp", "export", "--out", "{tmp}/x.npz"], "--resolution"),
    (["mdp", "export", "--out", "{tmp}/x.npz"], "--slip"),
    (["env", "bench"], "--seconds"),
    (["train", "--out", "{tmp}/runs"], "--k"),
    (["train", "--out", "{tmp}/runs"], "--gamma"),
    (["train", "--out", "{tmp}/runs"], "--d"),
    (["train", "--out", "{tmp}/runs"], "--steps"),
    (["train", "--out", "{tmp}/runs"], "--threads"),
    (["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s"], "--max-population"),
    (
        ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--executor", "slurm", "--slurm-cluster", "local"],
        "--slurm-time",
    ),
    (
        ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--executor", "slurm", "--slurm-cluster", "local"],
        "--runs-per-job",
    ),
    (
        ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--executor", "slurm", "--slurm-cluster", "local"],
        "--slurm-cpus",
    ),
    (["figures", "--profile", "reduced"], "--workers"),
    (["status", "--profile", "reduced", "--measure", "--runs-dir", "{tmp}/s"], "--workers"),
    (["book", "--profile", "reduced"], "--workers"),
]
# values that are valid for some number arguments (slip 0: no slip; 1.5 s of timing)
VALID_FOR = {"--slip": {"0"}, "--seconds": {"1.5"}}
for prefix, flag in NUMBER_ARGS:
    for value in BAD_NUMBERS:
        if value in VALID_FOR.get(flag, set()):
            continue
        CASES.append(
            (
                f"{'-'.join(w for w in prefix if not w.startswith(('-', '{')))}{flag}={value or 'empty'}",
                [*prefix, flag, value],
                flag.lstrip("-"),
            )
        )
CASES.append(
    ("sweep--workers=-1", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--workers", "-1"], "workers")
)
CASES.append(
    ("sweep--workers=abc", ["sweep", "--profile", "reduced", "--runs-dir", "{tmp}/s", "--workers", "abc"], "workers")
)


def _tree(root: Path) -> set:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


@pytest.mark.parametrize("argv,names", [pytest.param(a, n, id=i) for i, a, n in CASES])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(
    argv, names, tmp_path, capsys, monkeypatch, torch_one_thread
):
    import numpy as np

    (tmp_path / "file.txt").write_text("not a folder, not an array\n")
    np.save(tmp_path / "a.npy", np.zeros((3, 2)))
    monkeypatch.setenv("FB_RUNS_DIR", str(tmp_path / "default-store"))  # never the repository's runs/
    before = _tree(tmp_path)
    repo_before = _tree(Path(cli.__file__).parent / "book") if (Path(cli.__file__).parent / "book").exists() else set()
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own errors (a missing required argument, a bad choice)
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, (argv, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err + out
    assert lines[0].startswith("cli.py"), err
    assert names in lines[0], (names, lines[0])
    assert _tree(tmp_path) == before, "a rejected command wrote files"
    assert not os.path.exists("/proc/nope.npz")
    book = Path(cli.__file__).parent / "book"
    assert (_tree(book) if book.exists() else set()) == repo_before
