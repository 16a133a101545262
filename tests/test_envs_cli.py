"""`cli.py env show | rollout | bench`: outputs, and one-line errors with exit code 2 and
nothing written on bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

import cli


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_show_writes_an_image(tmp_path, capsys):
    out = tmp_path / "fr.png"
    code, _, _ = run(["env", "show", "--env", "four-rooms", "--out", str(out)], capsys)
    assert code == 0 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("backend", ["torch", "ogbench"])
def test_rollout(tmp_path, capsys, backend):
    if backend == "ogbench":
        pytest.importorskip("ogbench")
    actions = np.tile([[1.0, 0.3]], (120, 1))
    actions[60:] = [[-0.5, 2.0]]  # clipped to [-0.5, 1]
    np.save(tmp_path / "a.npy", actions)
    out = tmp_path / "t.npy"
    code, _, err = run(
        [
            "env",
            "rollout",
            "--env",
            "maze",
            "--backend",
            backend,
            "--start",
            "0,0",
            "--actions",
            str(tmp_path / "a.npy"),
            "--out",
            str(out),
        ],
        capsys,
    )
    assert code == 0, err
    traj = np.load(out)
    assert traj.shape == (120, 2)
    assert np.allclose(traj[0], [0.2, 0.06])  # first step is a free move
    assert np.linalg.norm(traj[1:] - traj[:-1], axis=1).max() <= 0.2 * 2**0.5 + 1e-9  # increment + push-out


BAD = [
    ({"--env": "mazee"}, "invalid env"),
    ({"--backend": "jax"}, "invalid backend"),
    ({"--start": "0;0"}, "invalid start"),
    ({"--start": "1,2,3"}, "invalid start"),
    ({"--start": "-4,0"}, "inside a wall"),
    ({"--start": "100,100"}, "inside a wall"),
    ({"--actions": "{bad}"}, "shape (5, 3)"),
    ({"--actions": "{missing}"}, "no such file"),
    ({"--actions": "{nan}"}, "finite"),
]


@pytest.mark.parametrize("override,message", BAD)
def test_rollout_bad_input(tmp_path, capsys, override, message):
    np.save(tmp_path / "a.npy", np.zeros((4, 2)))
    np.save(tmp_path / "bad.npy", np.zeros((5, 3)))
    np.save(tmp_path / "nan.npy", np.full((4, 2), np.nan))
    names = {"bad": tmp_path / "bad.npy", "missing": tmp_path / "none.npy", "nan": tmp_path / "nan.npy"}
    args = {"--env": "maze", "--backend": "torch", "--start": "0,0", "--actions": str(tmp_path / "a.npy")}
    args.update({k: v.format(**names) for k, v in override.items()})
    out = tmp_path / "t.npy"
    argv = ["env", "rollout", "--out", str(out)] + [f"{k}={v}" for k, v in args.items()]
    code, _, err = run(argv, capsys)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_show_bad_suffix(tmp_path, capsys):
    code, _, err = run(["env", "show", "--env", "maze", "--out", str(tmp_path / "m.txt")], capsys)
    assert code == 2 and "suffix" in err and not (tmp_path / "m.txt").exists()


def test_bench_json(capsys):
    pytest.importorskip("ogbench")
    code, out, _ = run(["env", "bench", "--json", "--seconds", "0.02"], capsys)
    assert code == 0
    result = json.loads(out)
    assert set(result["torch_steps_per_s"]) >= {"1", "256", "4096"}
    assert result["speedup_vs_ogbench"] > 0 and result["ogbench_steps_per_s"] > 0  # no timed assertion
