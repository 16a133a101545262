"""The paper's claims (1-13, and 14-16: statements of its appendices checked since issue 38), each defined once:
its number, its statement in this project's
words, the paper's own words (quoted from its LaTeX source), the metrics a continuous claim's
rule needs, and where its rule and figures live. Data only: the rules are the functions of
fb_core.analysis.claims_discrete (claims 1-3, exact) and fb_core.analysis.claims (4-13, over
seeds), each named in ``Claim.rule``; a claim's figures are those of
fb_core.experiments.figures that list it (``claim_figures``). The dictionaries
``claims_discrete.CLAIMS``, ``claims_report.PAPER_WORDS`` and ``claims.NEEDS`` are read from here."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    """One claim of the paper."""

    number: int  # 1-16, as docs/claims.md numbers them
    statement: str  # what is checked, in the project's words
    paper: str  # the paper's own words
    needs: tuple = ()  # the summary metrics its rule reads (a table without one: "not testable"); () for 1-3

    @property
    def rule(self) -> str:
        """The module and function that judge it."""
        mod = "claims_discrete" if self.number <= 3 else "claims"
        return f"fb_core.analysis.{mod}.claim{self.number}"


REGISTRY: dict[int, Claim] = {
    c.number: c
    for c in (
        Claim(
            1,
            "Discrete: increasing k lowers the stable rank and the spectral entropy of the SR.",
            "Effective rank decreases by increasing k or gamma in both discrete (top) and continuous (bottom).",
        ),
        Claim(
            2,
            "Discrete: increasing gamma lowers the effective rank too, abruptly (near rank-one "
            "collapse as gamma -> 1), while k gives a controlled decay with higher entropy.",
            "Discount-driven compression is abrupt and unstable, often causing collapse in stable "
            "rank and entropy. Temporal abstraction instead induces a controlled spectral decay [...]"
            " maintaining higher spectral entropy.",
        ),
        Claim(
            3,
            "Theory: |lambda_{d+1}(P~^pi)| <= C_rep |lambda_{d+1}(P_A)|^k (Lemma 'Eigenvalue "
            "Contraction') and sigma_{d+1}(M~) <= kappa(S) / (1 - gamma^k |lambda_{d+1}(P~^pi)|); the"
            " worst-case constants are loose.",
            "The constant C_rep > 0 is a worst-case bound [...] In practice, we believe the spectral "
            "decay of P~^pi to be significantly faster than suggested by the worst-case bound derived"
            " here.",
        ),
        Claim(
            4,
            "Continuous: the same spectral trends hold for F B^T.",
            "Across both discrete and continuous settings, larger k accelerates the decay of tail singular values.",
            ("stable_rank", "spectral_entropy"),
        ),
        Claim(
            5,
            "k > 1 improves return; k = 1 is poor regardless of d and gamma.",
            "Addition of temporal abstraction (k>1) boosts performance, whereas increasing d or gamma alone does not.",
            ("episodic_return",),
        ),
        Claim(
            6,
            "Past an optimal k (k = 50) return degrades.",
            "Empirically, Figure [k ablation] shows performance degrading beyond an optimal k.",
            ("episodic_return",),
        ),
        Claim(
            7,
            "Raising d at k = 1 (the paper: 25 to 400) brings no gain, and raises the Bellman error.",
            "larger d increases Bellman error, while [...] shows no performance gain without temporal"
            " abstraction (k=1), even when scaling d from 25 to 400.",
            ("episodic_return", "bellman_error"),
        ),
        Claim(
            8,
            "gamma = 0.999 gives poor return; the absolute Bellman error grows with gamma while the "
            "normalised one falls.",
            "the absolute Bellman error grows with gamma [...] the relative Bellman error decreases, "
            "while the episodic return simultaneously deteriorates.",
            ("episodic_return", "bellman_error", "normalized_bellman_error"),
        ),
        Claim(
            9,
            "Increasing k does not raise the Bellman error and lowers the normalised one.",
            "Increasing k (c) does not increase the Bellman error. [...] increasing the degree of "
            "temporal abstraction consistently reduces [the relative Bellman error].",
            ("bellman_error", "normalized_bellman_error"),
        ),
        Claim(
            10,
            "The best k lies around 5 to 10 across moderate gamma and d.",
            "Performance is highest in the magenta region around k in [5,10] across moderate gamma and d.",
            ("episodic_return",),
        ),
        Claim(
            11,
            "At a fixed effective horizon, lower gamma with larger k beats high gamma.",
            "A higher return (larger radius) for a similar task horizon can be achieved by combining "
            "a lower nominal gamma with a higher k.",
            ("episodic_return",),
        ),
        Claim(
            12,
            "The k effect holds with image observations (CNN encoder).",
            "similar results hold with learned CNN encoders",
            ("episodic_return",),
        ),
        Claim(
            13,
            "Exploration coverage is not much affected by k.",
            "increasing action repetition did not significantly influence the exploration coverage of the state space",
            ("coverage",),
        ),
        # issue 38: the paper's statements the book did not check; numbered after 13 (1-13 keep their meaning)
        Claim(
            14,
            "d has a negligible effect on the normalised Bellman error.",
            "We observe that increasing the embedding dimension has a negligible effect on the relative Bellman error",
            ("normalized_bellman_error",),
        ),
        Claim(
            15,
            "F B^T keeps more spectral entropy along k than along gamma at a like stable rank.",
            "Entropy decreases more smoothly as k increases, suggesting a more stable reduction in "
            "effective rank as compared to increasing gamma.",
            ("stable_rank", "spectral_entropy"),
        ),
        Claim(
            16,
            "k's cut of the normalised Bellman error grows with gamma.",
            "increasing the degree of temporal abstraction consistently reduces it. This reduction becomes "
            "more pronounced as the discount factor gamma increases",
            ("normalized_bellman_error",),
        ),
    )
}


#: Every claim's number, and those of the continuous claims (4 on; 1-3 are the discrete ones, judged
#: by fb_core.analysis.claims_discrete): what the pages, the rules' hash and the tests read, so that a
#: new claim is its registry entry and its rule.
CLAIM_NUMBERS = tuple(sorted(REGISTRY))
CONTINUOUS_CLAIMS = tuple(n for n in CLAIM_NUMBERS if n > 3)


def claim_figures(n: int) -> list[str]:
    """The figures whose runs claim n is judged on (those of fb_core.experiments.figures that list it)."""
    from fb_core.experiments.figures import FIGURES

    return [label for label, f in FIGURES.items() if n in f.claims]
