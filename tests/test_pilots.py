"""Issue 41: the image pilot's go / no-go rule (fb_core/experiments/pilots.py), written before
any pilot ran, on crafted evaluation curves: for (a run that learns), against (a run at the
random floor), borderline (at the threshold), a best-evaluation spike (the rule reads the last
evaluations, not the best), and malformed curves."""

import pytest

from fb_core.errors import UsageError
from fb_core.experiments.pilots import LAST_EVALS, PILOT_MARGIN, floor_high, pilot_decision


def curve(*rates):
    return [{"step": 1000 * (i + 1), "success_rate": r} for i, r in enumerate(rates)]


FLOOR = 0.170  # Four-Rooms, k = 10: the upper end of its random floor's interval


def test_a_run_that_learns_is_go_and_one_at_the_floor_is_not():
    up = pilot_decision(curve(0.10, 0.22, 0.34, 0.40), FLOOR)
    assert up["go"] and up["statistic"] == pytest.approx(0.37) and up["needed"] == pytest.approx(FLOOR + PILOT_MARGIN)
    flat = pilot_decision(curve(0.14, 0.16, 0.12, 0.18), FLOOR)
    assert not flat["go"] and flat["reading"].startswith("NO-GO")
    assert "0.150" in flat["reading"] and "0.270" in flat["reading"]


def test_the_threshold_itself_is_go_and_just_below_is_not():
    at = FLOOR + PILOT_MARGIN
    assert pilot_decision(curve(0.0, at, at), FLOOR)["go"]
    assert not pilot_decision(curve(0.0, at - 0.01, at - 0.01), FLOOR)["go"]


def test_a_spike_in_an_early_evaluation_does_not_make_a_go():
    """The best evaluation (0.5) clears the bar; the last ones do not: the rule reads the last."""
    assert LAST_EVALS == 2
    assert not pilot_decision(curve(0.5, 0.1, 0.12), FLOOR)["go"]


@pytest.mark.parametrize(
    "evals, floor, what",
    [
        (curve(0.4), FLOOR, "1 evaluation"),
        ([], FLOOR, "0 evaluation"),
        (curve(0.2, 1.2), FLOOR, "success_rate in [0, 1]"),
        (curve(0.2, float("nan")), FLOOR, "success_rate in [0, 1]"),
        ([{"step": 1}, {"step": 2}], FLOOR, "needs a success_rate"),
        (curve(0.2, 0.3), 1.5, "invalid random floor"),
    ],
)
def test_malformed_curves_are_refused_by_name(evals, floor, what):
    with pytest.raises(UsageError, match="invalid"):
        try:
            pilot_decision(evals, floor)
        except UsageError as e:
            assert what in str(e), str(e)
            raise


def test_the_floor_is_the_committed_one_and_an_unknown_point_is_refused():
    assert floor_high("four-rooms", 10) == pytest.approx(0.169961)
    with pytest.raises(UsageError, match="no committed random floor"):
        floor_high("four-rooms", 7)


def test_the_pilot_command_judges_a_finished_image_run_and_records_it(tmp_path, monkeypatch, capsys):
    """`cli.py pilot RUN --state RUN --write` on two tiny runs (16 x 16 images, a few updates):
    the rule's reading, the state run beside it, the record written; bad input exits 2."""
    import json

    import cli
    from fb_core.experiments import pilots

    def train(obs, out):
        extra = ["--set", "pixel_size=16", "--set", "cnn_channels=4"] if obs == "pixels" else []
        argv = ["train", "--obs", obs, "--k", "10", "--d", "8", "--steps", "8", "--set", "hidden=16",
                "--set", "batch_size=8", "--set", "warmup_steps=10", "--set", "eval_interval=4",
                "--set", "eval_episodes=2", "--set", "checkpoint_interval=4", *extra, "--threads", "1",
                "--out", str(out), "--no-progress"]  # fmt: skip
        assert cli.main(argv) == 0
        (run,) = out.iterdir()
        return run

    img, state = train("pixels", tmp_path / "img"), train("state", tmp_path / "state")
    capsys.readouterr()
    monkeypatch.setattr(pilots, "PILOTS_FILE", tmp_path / "pilots.json")
    assert cli.main(["pilot", str(img), "--state", str(state), "--name", "tiny", "--why", "a test", "--write"]) == 0
    out = capsys.readouterr().out
    assert "pilot tiny: four-rooms, k 10, 16 x 16 images, batch 8" in out
    assert "GO: mean success of the last 2 evaluations" in out
    assert "beside it, the state run" in out
    (rec,) = json.loads((tmp_path / "pilots.json").read_text())["pilots"]
    assert rec["name"] == "tiny" and rec["design"]["pixel_size"] == 16 and len(rec["curve"]) == 2
    assert rec["decision"]["needed"] == pytest.approx(floor_high("four-rooms", 10) + PILOT_MARGIN)
    for sp in (rec["spread"], rec["state"]["spread"]):  # the representation at init and at the end
        assert set(sp) == {"init", "final"} and sp["init"]["points"] == 464
    assert "over 464 free positions: at init features" in out
    assert cli.main(["pilot", str(state)]) == 2  # a state run is not a pilot
    assert "a pilot is an image run" in capsys.readouterr().err


def test_the_cost_table_names_the_benchs_image_sizes_and_refuses_a_partial_one(tmp_path):
    import json

    from fb_core.experiments import pilots
    from fb_core.measure.bench import SIZES

    for name, (image, batch) in pilots.COST_SIZES.items():
        assert (SIZES[name]["pixel_size"], SIZES[name]["batch"]) == (image, batch), name
    row = {"threads": 1, "path": "fp32", "ms_per_update": 100.0, "matmul_gflop_per_update": 6.9,
           "achieved_gflops": 65.0, "fraction_of_fp32_ceiling": 0.7}  # fmt: skip
    bench = {"ceiling": [{"rows": [{**row, "size": n} for n in pilots.COST_SIZES]}], "load_average_start": [1, 1, 1]}
    out = tmp_path / "p.json"
    cost = pilots.write_cost(bench, "python cli.py train bench ...", out)
    assert [r["image"] for r in cost["rows"]] == [64, 32, 64, 32] and json.loads(out.read_text())["pilots"] == []
    with pytest.raises(UsageError, match="invalid cost table"):
        pilots.write_cost({"ceiling": [{"rows": [{**row, "size": "pixels"}]}]}, "x", out)


def test_the_32_pixel_render_is_the_64_pixel_one_downsampled_within_a_bound():
    """Issue 41: the pilots' 32 x 32 frames show what the 64 x 64 frames show: the 64 x 64 render
    averaged over 2 x 2 blocks is within 3 of 255 of the 32 x 32 render on average over the frame,
    and the ball (the pixel that differs most from the empty background) lies within one pixel of
    where the downsampled frame puts it."""
    import numpy as np
    import torch

    from fb_core.envs.pixels import PixelRenderer

    gen = torch.Generator().manual_seed(0)
    xy = torch.rand(32, 2, generator=gen) * 24.0 - 1.0  # anywhere in Four-Rooms' arena (-2, 26)
    big, small = PixelRenderer("four-rooms", 64), PixelRenderer("four-rooms", 32)
    a = big.render(xy).numpy().astype(float)  # (N, 64, 64, 3)
    b = small.render(xy).numpy().astype(float)  # (N, 32, 32, 3)
    down = a.reshape(-1, 32, 2, 32, 2, 3).mean(axis=(2, 4))
    assert np.abs(down - b).mean() < 3.0
    bg_down = big.background.numpy().astype(float).reshape(32, 2, 32, 2, 3).mean(axis=(1, 3))
    bg_small = small.background.numpy().astype(float)
    for i in range(len(xy)):
        where_down = np.unravel_index(np.abs(down[i] - bg_down).sum(-1).argmax(), (32, 32))
        where_small = np.unravel_index(np.abs(b[i] - bg_small).sum(-1).argmax(), (32, 32))
        assert max(abs(where_down[0] - where_small[0]), abs(where_down[1] - where_small[1])) <= 1, i


def test_the_image_representation_starts_collapsed_and_the_state_one_does_not(tmp_path):
    """Issue 41's diagnosis of the NO-GO pilots, on the pilots' own architecture at init (no
    training): the pixel encoder's features of Four-Rooms' free positions lie within 10 % of
    their mean at 32 x 32 and 64 x 64 alike (the static background dominates them), so B gives
    every state nearly the same direction (mean cosine above 0.99: F B^T starts at rank 1); the
    RBF features of the state runs are spread (more than 100 %) and B's directions are not
    (below 0.6). The init is the trainer's own (checked against a PopulationTrainer's), and the
    spread is checked against a NumPy reading of the same definition."""
    import numpy as np
    import torch

    from fb_core.fb.networks import backward_net
    from fb_core.train.config import make_config
    from fb_core.train.inference import grid_points, init_run, representation_spread
    from fb_core.train.trainer import PopulationTrainer

    base = dict(env="four-rooms", k=10, gamma=0.95, d=50, batch_size=128, aug_pad=2)
    for size in (32, 64):
        cfg = make_config("extended", obs="pixels", pixel_size=size, **base)
        img = representation_spread(init_run(cfg), n=12)  # the free points of a 12 x 12 grid
        assert img["feature_spread"] < 0.10 and img["b_mean_cosine"] > 0.99 and img["b_stable_rank"] < 1.01, img
    cfg = make_config("extended", obs="state", **base)
    run = init_run(cfg)
    state = representation_spread(run)
    assert state["feature_spread"] > 1.0 and state["b_mean_cosine"] < 0.6 and state["b_stable_rank"] > 2, state

    trainer = PopulationTrainer([cfg], [tmp_path / "run"], log=lambda *a: None)
    for group, flat in trainer.agent.model.flat.items():
        assert flat.shape == run.model.flat[group].shape and torch.equal(flat, run.model.flat[group]), group

    xs, ys, free = grid_points("four-rooms", 24)
    X, Y = np.meshgrid(xs, ys)
    xy = np.stack([X, Y], -1).reshape(-1, 2)[free.reshape(-1)]
    feats = run.features(torch.tensor(xy, dtype=torch.float32))
    x = feats[0].double().numpy()
    b = backward_net(run.model.params["B"], feats)[0].double().numpy()
    spread = np.linalg.norm(x - x.mean(0), axis=1).mean() / np.linalg.norm(x.mean(0))
    u = b / np.linalg.norm(b, axis=1, keepdims=True)
    sv = np.linalg.svd(b, compute_uv=False)
    assert state["points"] == len(xy) == 464
    assert state["feature_spread"] == pytest.approx(spread, rel=1e-9)
    assert state["b_mean_cosine"] == pytest.approx((u @ u.T).mean(), rel=1e-9)
    assert state["b_stable_rank"] == pytest.approx((sv**2).sum() / sv[0] ** 2, rel=1e-9)
