"""`cli.py spectra` and `cli.py mdp export`, through the real entry point."""

import json
import subprocess
import sys

import numpy as np
import pytest


def cli(root, *args, cwd=None):
    return subprocess.run(
        [sys.executable, str(root / "cli.py"), *args], capture_output=True, text=True, cwd=cwd or root
    )


def test_spectra_json(root):
    out = cli(root, "spectra", "--env", "four-rooms", "--k", "10", "--gamma", "0.95", "--json")
    assert out.returncode == 0, out.stderr
    obj = json.loads(out.stdout)
    for key in ("stable_rank", "nse", "singular_values", "num_states", "num_actions", "gamma", "k", "gamma_eff"):
        assert key in obj
    s = np.array(obj["singular_values"])
    assert s.size == obj["num_states"] * obj["num_actions"]
    assert (np.diff(s) <= 0).all()
    assert obj["k"] == 10 and obj["gamma"] == 0.95


def test_spectra_text(root):
    out = cli(root, "spectra", "--k", "3")
    assert out.returncode == 0 and "stable rank" in out.stdout and "gamma_eff" in out.stdout


def test_export_then_check_the_spectrum_independently(root, tmp_path):
    path = tmp_path / "fr.npz"
    out = cli(root, "mdp", "export", "--env", "four-rooms", "--resolution", "1", "--slip", "0.1", "--out", str(path))
    assert out.returncode == 0, out.stderr
    data = np.load(path)
    P, pi, cells = data["P"], data["pi"], data["cells"]
    A, S, _ = P.shape
    assert pi.shape == (S, A) and cells.shape == (S, 2)
    # independent computation of the SR from the exported arrays
    Pk = np.stack([np.linalg.matrix_power(P[a], 10) for a in range(A)])
    Pt = np.einsum("asn,nb->sanb", Pk, pi).reshape(S * A, S * A)
    s_np = np.linalg.svd(np.linalg.inv(np.eye(S * A) - 0.95 * Pt), compute_uv=False)
    obj = json.loads(cli(root, "spectra", "--resolution", "1", "--slip", "0.1", "--k", "10", "--json").stdout)
    assert np.allclose(s_np, obj["singular_values"], rtol=1e-8)


def test_spectra_and_export_share_defaults(root, tmp_path):
    path = tmp_path / "d.npz"
    assert cli(root, "mdp", "export", "--out", str(path)).returncode == 0
    obj = json.loads(cli(root, "spectra", "--json").stdout)
    assert np.load(path)["P"].shape[1] == obj["num_states"]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["spectra", "--env", "moon"], "'moon'"),
        (["spectra", "--k", "0"], "'0'"),
        (["spectra", "--k", "2.5"], "'2.5'"),
        (["spectra", "--gamma", "1.0"], "'1.0'"),
        (["spectra", "--gamma", "0"], "'0'"),
        (["spectra", "--resolution", "0"], "'0'"),
        (["spectra", "--slip", "-0.1"], "'-0.1'"),
        (["mdp", "export", "--env", "moon", "--out", "X.npz"], "'moon'"),
        (["mdp", "export", "--k", "3", "--out", "X.npz"], "unrecognized"),
        (["figures", "--profile", "huge"], "'huge'"),
        (["figures", "--profile", "reduced", "--only", "nonexistent"], "'nonexistent'"),
        (["book", "--profile", "tiny"], "'tiny'"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(root, tmp_path, args, needle):
    out = cli(root, *args, cwd=tmp_path)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.stderr
    assert list(tmp_path.iterdir()) == []


def test_every_command_has_help(root):
    for args in (
        ["--help"],
        ["spectra", "--help"],
        ["mdp", "export", "--help"],
        ["figures", "--help"],
        ["book", "--help"],
    ):
        out = cli(root, *args)
        assert out.returncode == 0 and "usage" in out.stdout


def test_a_reader_that_leaves_early_gets_no_traceback(root, tmp_path):
    """`python cli.py status ... | head`: the reader closes the pipe before the command writes;
    the command stops quietly (exit 1, Python's recipe for SIGPIPE), no traceback on stderr."""
    p = subprocess.Popen(
        [sys.executable, str(root / "cli.py"), "status", "--profile", "long", "--runs-dir", str(tmp_path / "store")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=root,
    )
    p.stdout.close()  # before the interpreter has even imported the command
    err = p.stderr.read().decode()
    assert p.wait() == 1 and "Traceback" not in err and "BrokenPipeError" not in err, err
