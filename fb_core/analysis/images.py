"""Claim 12's image runs in words (issue 41): which rung trains them, at which frames, batch and
budget against the paper's, computed from the runs' own configurations (fb_core.experiments.
figures.profile_runs), for the Fig. 6 page and the hyperparameters page. Data and sentences
only: the page draws."""

from __future__ import annotations

from fb_core.analysis.schema import updates_text
from fb_core.experiments.figures import profile_runs
from fb_core.experiments.profiles import LADDER

LABEL = "fig:ablations_extra"


def image_design(rung: str) -> dict | None:
    """The image runs a rung lists for Fig. 6 (a): {runs, ks, seeds, pixel_size, batch_size,
    aug_pad, steps} (each a sorted list of the values its runs take), None where it lists none."""
    runs = [r.config for r in profile_runs(rung, [LABEL]) if r.config["obs"] == "pixels"]
    if not runs:
        return None
    out = {"runs": len(runs)}
    for key, field in (("ks", "k"), ("seeds", "seed"), *((f, f) for f in ("pixel_size", "batch_size", "aug_pad"))):
        out[key] = sorted({c[field] for c in runs})
    out["steps"] = sorted({int(c["steps"]) for c in runs})
    return out


def _design_words(d: dict) -> str:
    px = "/".join(map(str, d["pixel_size"]))
    return (
        f"{px} x {px} x 3 frames, batch {'/'.join(map(str, d['batch_size']))}, random-shift pad "
        f"{'/'.join(map(str, d['aug_pad']))}, {' / '.join(updates_text(s) for s in d['steps'])} updates per run"
    )


def image_runs_text(rows, rung: str) -> str:
    """What a Fig. 6 page says of its image runs: on the lead rung `rung`, how many of them its
    rows hold and their design against the paper's (the full profile's image runs: the paper's
    64 x 64 frames, batch 128, 1,000,000 updates); where it has none, which longer rung trains
    them (and that the figure below draws it so far) or that only the full profile does."""
    img = [r for r in rows if r["obs"] == "pixels"]
    n = len(img)
    paper = image_design("full")
    theirs = f"the paper's: {_design_words(paper)}" if paper else "the paper trains image runs"
    mine = image_design(rung)
    if n and mine:
        return (
            f"Image runs in the {rung} rung at the default gamma and d: {n} (k "
            f"{', '.join(map(str, sorted({r['k'] for r in img})))}; seeds "
            f"{', '.join(map(str, sorted({r['seed'] for r in img})))}; {mine['runs']} listed), at "
            f"{_design_words(mine)}; {theirs}."
        )
    later = [x for x in LADDER[LADDER.index(rung) + 1 :] if x != "full" and image_design(x)] if rung in LADDER else []
    if later:
        d = image_design(later[0])
        return (
            f"The {rung} rung has no image runs, so panel (a), input type, is left out above. The {later[0]} rung "
            f"trains {d['runs']} (k {', '.join(map(str, d['ks']))}, seeds {', '.join(map(str, d['seeds']))}) at "
            f"{_design_words(d)}; {theirs}. Its figure so far is below, beside that rung's state runs of the "
            "same budget where they are in."
        )
    return (
        f"Image runs at the default gamma and d in the {rung} rung: 0; panel (a), input type, needs them and is left "
        f"out (the full profile trains them: {_design_words(paper) if paper else 'the paper'})."
    )
