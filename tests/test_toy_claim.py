"""A new claim is its registry entry and its rule (issue 43): in a temporary copy of fb_core, a toy
claim 17 added to fb_core/analysis/registry.py and its rule `claim17` to fb_core/analysis/claims.py,
nothing else, is picked up by the rules (CLAIM_FUNCTIONS, NEEDS), the rules' hash (its roots and
its value), the claims page's rules section, the judging of a results table, and the checks that
compare the docs' list of claims with the registry (which then ask for its row)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

REGISTRY_ENTRY = """
REGISTRY[17] = Claim(
    17,
    "Toy: k = 10 returns more than k = 1 on the default slice.",
    "a toy statement",
    ("episodic_return",))
"""

RULE = '''

def claim17(c: Ctx) -> Verdict:
    """Toy claim 17: k = 10 returns more than k = 1 at the default gamma and d (a test's claim)."""
    parts = [Part("(a)", "k=10 beats k=1", "episodic_return", "greater", "k=10", "k=1", _sel(c.default, k=10),
                  _sel(c.default, k=1))]
    return _result(17, c, parts, "")
'''

PROBE = r"""
import json, re
from fb_core.analysis import claims as C
from fb_core.analysis import verdicts as V
from fb_core.analysis.tables import read_results
from fb_core.booktools.claims_html import rules_html
from fb_core.analysis.claims_discrete import CLAIMS
rows = read_results(__import__("sys").argv[1])
out = {"functions": sorted(C.CLAIM_FUNCTIONS), "needs": list(C.NEEDS.get(17, ())),
       "root": "fb_core.analysis.claims:claim17" in V.RULE_ROOTS, "hash": V.rules_hash(),
       "page": "<b>Claim 17.</b>" in rules_html(),
       "judged": [v.claim for v in C.judge_results(rows, "reduced")], "docs_list": sorted(CLAIMS)}
print(json.dumps(out))
"""


def _probe(root: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root), "OMP_NUM_THREADS": "1"}
    r = subprocess.run(
        [sys.executable, "-c", PROBE, str(ROOT / "tests" / "data" / "reduced_results.csv")],
        capture_output=True,
        text=True,
        env=env,
        cwd=root,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_a_toy_claim_in_two_places_is_picked_up_everywhere(tmp_path):
    copy = tmp_path / "repo"
    shutil.copytree(ROOT / "fb_core", copy / "fb_core", ignore=shutil.ignore_patterns("__pycache__"))
    for f in ("pyproject.toml",):
        shutil.copy(ROOT / f, copy / f)
    before = _probe(copy)
    reg = copy / "fb_core" / "analysis" / "registry.py"
    text = reg.read_text()
    cut = text.index("\n\n#: Every claim's number")  # the entry goes in right after the registry's dict
    reg.write_text(text[:cut] + "\n" + REGISTRY_ENTRY + text[cut:])
    claims = copy / "fb_core" / "analysis" / "claims.py"
    text = claims.read_text()
    cut = text.index("\n\n#: Each continuous claim's rule, read from the registry")
    claims.write_text(text[:cut] + RULE + text[cut:])
    after = _probe(copy)
    assert 17 not in before["functions"] and 17 in after["functions"]
    assert after["needs"] == ["episodic_return"] and after["root"] and not before["root"]
    assert after["hash"] != before["hash"]  # the new rule is part of the rules' hash
    assert after["page"] and not before["page"]
    assert 17 in after["judged"] and after["judged"] == before["judged"] + [17]
    assert 17 in after["docs_list"]  # what tests/test_docs.py compares docs/claims.md with: it now asks for row 17
