"""Quantities computed from the saved models of complete runs (through the trainer's loading
helpers, ``fb_core.train.inference``: ``torch.load(weights_only=True)``, never code): the SR
slice and Q of fig:cover_full's continuous rows, and the singular values of F B^T."""

from __future__ import annotations

from fb_core.experiments.backend import run_id
from fb_core.experiments.figures import COVER_COLUMNS, FIGURES, resolve
from fb_core.experiments.profiles import get_profile
from fb_core.experiments.store import RunStore


def cell_xy(cell) -> tuple[float, float]:
    """Maze cell (i, j) -> its centre (x, y) = (4 j - 4, 4 i - 4) (OGBench's convention)."""
    i, j = cell
    return 4.0 * j - 4.0, 4.0 * i - 4.0


def cover_grids(store=None, profile="reduced", n: int = 48) -> dict:
    """The continuous half of fig:cover_full from the four cover runs (first seed): for each
    column {title, label, run_id, sr, q} with sr = F(s0, a, z)^T B(s') over an n x n grid of s'
    (z = proj(B(goal)), mean over the four cardinal actions) and q = min_e F_e(s, a, z)^T z (e: the
    members of the forward ensemble; mean over the four actions); NaN inside walls.
    Start and goal are the discrete pages'
    cells (fb_core.discrete.settings), so both halves of the figure share them."""
    store = RunStore.of(store)
    backend = store.backend
    from fb_core.discrete.settings import discrete_settings
    from fb_core.train.inference import grid_points, load_run, q_grid, sr_slice_grid

    prof = get_profile(profile)
    ds = discrete_settings(prof.train_profile)  # same names: reduced, full
    start, goal = cell_xy(ds.start_cell), cell_xy(ds.goal_cell)
    columns = []
    for title, (_, overrides, seed) in zip(COVER_COLUMNS, FIGURES["fig:cover_full"].points(prof)):
        cfg = resolve(prof, overrides, seed, backend)
        rid = run_id(cfg)
        run = load_run(store.artifact(rid, "model.pt").parent)
        label = f"k={cfg['k']}, gamma={cfg['gamma']:g}, d={cfg['d']}"
        columns.append(
            {
                "title": title,
                "label": label,
                "run_id": rid,
                "config": cfg,
                "sr": sr_slice_grid(run, start, goal_xy=goal, n=n),
                "q": q_grid(run, goal, n=n),
            }
        )
    xs, ys, _ = grid_points(prof.figure_defaults["env"], n)
    dx, dy = xs[1] - xs[0], ys[1] - ys[0]
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    return {"columns": columns, "start": start, "goal": goal, "extent": extent}


#: The spectral page's sample: singular values of F B^T on this many saved replay transitions.
SPECTRUM_N = 256
#: A run's singular values as a small JSON file (``run_spectrum``): what a results bundle carries
#: for the spectral page instead of the model weights and the replay subsample.
SPECTRUM_FILE = "spectrum.json"


def run_spectrum(run_dir, n: int = SPECTRUM_N) -> dict:
    """{'n', 'singular_values'} of the row-normalised F B^T of a run's final model on n of its
    saved replay transitions (the trainer's ``fb_spectrum``; deterministic)."""
    from fb_core.train.inference import fb_spectrum, load_run

    sv = fb_spectrum(load_run(run_dir), run_dir, n=n)["singular_values"]
    return {"n": int(n), "singular_values": [float(x) for x in sv]}


def add_spectra(store, rows, n: int = SPECTRUM_N) -> list[dict]:
    """Copies of runs-table rows with ``singular_values`` of the row-normalised F B^T on n
    saved replay transitions (``run_spectrum``), computed from the run's model and replay, or,
    for a run imported from a results bundle without them, read from the spectrum.json the
    exporter computed with the same function; rows with neither are kept as they are."""
    import json

    store = RunStore.of(store)
    out = []
    for r in rows:
        r = dict(r)
        try:
            run_dir = store.artifact(r["run_id"], "model.pt").parent
            r["singular_values"] = run_spectrum(run_dir, n)["singular_values"]
        except FileNotFoundError:
            path = store.run_dir(r["run_id"]) / SPECTRUM_FILE
            if store.is_complete(r["run_id"]) and path.is_file():
                saved = json.loads(path.read_text(encoding="utf-8"))
                if saved.get("n") == n:
                    r["singular_values"] = [float(x) for x in saved["singular_values"]]
        out.append(r)
    return out
