"""The FB update's code and CONFIG_VERSION move together: fb_core/train/config.py records
UPDATE_CODE = (CONFIG_VERSION, update_code_hash()), the hash of the code of UPDATE_MODULES
(syntax trees without docstrings: comments, docstrings and formatting do not count). A change
of the update's code without a new record fails here, saying what to do; docs/fb-algorithm.md,
"Changing the FB update", says why (a changed number under an unchanged version lets the run
store serve the old runs as if they were today's)."""

import importlib.util

from fb_core.train.config import CONFIG_VERSION, UPDATE_CODE, UPDATE_MODULES, update_code_hash


def test_the_update_code_is_recorded_beside_config_version():
    now = update_code_hash()
    version, recorded = UPDATE_CODE
    assert (version, recorded) == (CONFIG_VERSION, now), (
        f"The FB update's code ({', '.join(UPDATE_MODULES)}) hashes to {now!r}; fb_core/train/config.py "
        f"records UPDATE_CODE = {UPDATE_CODE!r} with CONFIG_VERSION = {CONFIG_VERSION}. Decide whether a number "
        "moved: retrain a few tiny runs before and after the change (k 1 and 10, fb_target_agg mean and min) "
        "and compare them (fb_core.results.verify.compare_run). If any number moved, bump CONFIG_VERSION "
        f"(with its note) and set UPDATE_CODE = ({CONFIG_VERSION + 1}, {now!r}), and update tests/fb_reference.py "
        f"to the new update; if none moved, set UPDATE_CODE = ({CONFIG_VERSION}, {now!r}) and say in the commit "
        "how you showed it. See docs/fb-algorithm.md, 'Changing the FB update'."
    )


def _sources() -> dict:
    return {m: open(importlib.util.find_spec(m).origin, encoding="utf-8").read() for m in UPDATE_MODULES}


def test_update_code_hash_moves_with_code_not_with_comments_docstrings_or_formatting():
    src = _sources()
    base = update_code_hash(src)
    assert base == update_code_hash()

    def edited(old: str, new: str, mod: str = "fb_core.fb.losses") -> str:
        assert old in src[mod], old
        return update_code_hash({**src, mod: src[mod].replace(old, new, 1)})

    # comments, docstrings (module, function, attribute), formatting: the same hash
    assert edited("    G, K, N, _ = M.shape\n", "    G, K, N, _ = M.shape  # a comment\n") == base
    assert edited('"""FB losses', '"""The FB losses') == base
    assert edited("    diag = M_diag.mean(dim=-1)  # (G, K)\n", "    diag = M_diag.mean(\n        dim=-1)\n") == base
    assert (
        edited(
            '    loss_form: str = "auto"',
            '    loss_form: str = "auto"\n    """an attribute docstring"""',
            "fb_core.fb.agent",
        )
        == base
    )
    # code: another hash (a constant of the FB loss, an operation of the agent, a new helper)
    assert edited("offdiag = 0.5 * off_sum / (N * (N - 1))", "offdiag = 0.25 * off_sum / (N * (N - 1))") != base
    assert edited("(L.fb + hp.orth_coef * L.orth)", "(L.fb + 2 * hp.orth_coef * L.orth)", "fb_core.fb.agent") != base
    assert edited("ORTH_FORMS = (", "def helper():\n    return 1\n\n\nORTH_FORMS = (") != base
