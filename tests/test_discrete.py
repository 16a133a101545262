"""The discrete math against independent facts."""

import numpy as np
import pytest

from fb_core import maps
from fb_core.discrete import (
    check_bounds,
    make_grid_mdp,
    policy_transition,
    q_grid,
    repeat_transitions,
    singular_values,
    spectra_table,
    spectral_entropy,
    sr_row_grid,
    stable_rank,
    successor_representation,
    truncated_svd,
    uniform_policy,
)
from fb_core.errors import UsageError


@pytest.fixture(scope="module")
def mdp():
    return make_grid_mdp("four-rooms", resolution=1, slip=0.2)


def test_ogbench_maps_match_the_installed_package():
    ogbench_maze = pytest.importorskip("ogbench.locomaze.maze")
    src = open(ogbench_maze.__file__).read()
    for name, maze_type in maps.OGBENCH_MAZE_TYPE.items():
        if maze_type is None:
            continue
        block = src.split(f"elif self._maze_type == '{maze_type}':")[1].split("elif")[0]
        rows = [
            list(map(int, line.strip().strip("[],").split(",")))
            for line in block.splitlines()
            if line.strip().startswith("[1")
        ]
        assert np.array_equal(np.array(rows), maps.maze_map(name)), name


def test_four_rooms_layout():
    m = maps.maze_map("four-rooms")
    assert m.shape == (9, 9)
    assert (m[0] == 1).all() and (m[-1] == 1).all() and (m[:, 0] == 1).all() and (m[:, -1] == 1).all()
    assert (m == 0).sum() == 4 * 9 + 4  # four 3 x 3 rooms and four doors
    assert [tuple(c) for c in np.argwhere(m[1:8, 1:8] == 0) if c[0] == 3 or c[1] == 3] == [
        (1, 3),
        (3, 1),
        (3, 5),
        (5, 3),
    ]


@pytest.mark.parametrize("env", maps.MAP_NAMES)
@pytest.mark.parametrize("resolution", [1, 2])
def test_transitions_are_stochastic_and_states_are_free_cells(env, resolution):
    mdp = make_grid_mdp(env, resolution, 0.1)
    assert np.allclose(mdp.P.sum(axis=2), 1.0)
    assert (mdp.P >= 0).all()
    assert mdp.num_states == (maps.maze_map(env) == 0).sum() * resolution**2


def test_walls_keep_the_agent_in_place():
    mdp = make_grid_mdp("four-rooms", 1, 0.0)
    s = mdp.state_of_maze_cell(1, 1)  # bottom-left corner of the bottom-left room
    down, left, up = 1, 3, 0
    assert mdp.P[down, s, s] == 1.0 and mdp.P[left, s, s] == 1.0
    assert mdp.P[up, s, mdp.state_of_maze_cell(2, 1)] == 1.0


def test_slip_mixes_in_the_uniform_action():
    det = make_grid_mdp("four-rooms", 1, 0.0)
    slip = make_grid_mdp("four-rooms", 1, 0.4)
    assert np.allclose(slip.P, 0.6 * det.P + 0.4 * det.P.mean(axis=0, keepdims=True))


def test_policy_transition_rows_sum_to_one(mdp):
    pi = uniform_policy(mdp)
    for k in (1, 3, 10):
        Pt = policy_transition(repeat_transitions(mdp.P, k), pi)
        assert Pt.shape == (mdp.num_states * 4, mdp.num_states * 4)
        assert np.allclose(Pt.sum(axis=1), 1.0)


def test_policy_transition_entries(mdp):
    rng = np.random.default_rng(0)
    pi = rng.dirichlet(np.ones(4), size=mdp.num_states)
    Pk = repeat_transitions(mdp.P, 2)
    Pt = policy_transition(Pk, pi)
    A = 4
    for _ in range(20):
        s, a, s2, a2 = rng.integers(mdp.num_states), rng.integers(A), rng.integers(mdp.num_states), rng.integers(A)
        assert np.isclose(Pt[s * A + a, s2 * A + a2], Pk[a, s, s2] * pi[s2, a2])


def test_k1_is_the_base_mdp(mdp):
    assert np.array_equal(repeat_transitions(mdp.P, 1), mdp.P)
    P3 = repeat_transitions(mdp.P, 3)
    assert np.allclose(P3[2], mdp.P[2] @ mdp.P[2] @ mdp.P[2])


def test_sr_equals_its_neumann_series(mdp):
    Pt = policy_transition(repeat_transitions(mdp.P, 2), uniform_policy(mdp))
    gamma = 0.8
    M = successor_representation(Pt, gamma)
    series, term = np.zeros_like(Pt), np.eye(Pt.shape[0])
    for _ in range(400):
        series += term
        term = gamma * term @ Pt
    assert np.allclose(M, series, atol=1e-10)
    assert np.allclose(M.sum(axis=1), 1.0 / (1.0 - gamma))


def test_metrics_of_known_matrices():
    n = 7
    s = singular_values(np.eye(n))
    assert stable_rank(s) == pytest.approx(n)
    assert spectral_entropy(s) == pytest.approx(1.0)
    u = np.arange(1.0, n + 1)
    s1 = singular_values(np.outer(u, u[::-1]))
    assert stable_rank(s1) == pytest.approx(1.0, abs=1e-12)
    assert spectral_entropy(s1) == pytest.approx(0.0, abs=1e-12)
    d = np.array([3.0, 2.0, 1.0])
    s2 = singular_values(np.diag(d))
    assert stable_rank(s2) == pytest.approx(14.0 / 9.0)
    p = d**2 / 14.0
    assert spectral_entropy(s2) == pytest.approx(-(p * np.log(p)).sum() / np.log(3))


def test_truncated_svd_error_is_the_next_singular_value():
    rng = np.random.default_rng(1)
    M = rng.normal(size=(30, 30))
    s = singular_values(M)
    for r in (1, 4, 10):
        assert np.linalg.norm(M - truncated_svd(M, r), 2) == pytest.approx(s[r])
        assert np.linalg.matrix_rank(truncated_svd(M, r)) == r


def test_spectra_change_as_k_grows_on_the_default_layout():
    rows = spectra_table("four-rooms", [1, 10, 20, 50], [0.95])
    srank = [r.stable_rank for r in rows]
    assert all(b < a for a, b in zip(srank, srank[1:]))  # including k = 20 -> 50: not saturated
    assert not np.allclose(rows[2].singular_values, rows[3].singular_values, rtol=1e-3)
    # computed once per arguments (fb_core.discrete.analysis._SPECTRA); each call its own arrays
    again = spectra_table("four-rooms", (1, 10, 20, 50), (0.95,))
    assert [a.stable_rank for a in again] == srank
    again[0].singular_values[:] = 0
    assert spectra_table("four-rooms", [1, 10, 20, 50], [0.95])[0].singular_values[0] > 0


def test_without_slip_large_k_saturates():
    rows = spectra_table("four-rooms", [20, 50], [0.95], resolution=2, slip=0.0)
    assert rows[0].stable_rank == pytest.approx(rows[1].stable_rank, rel=1e-6)


def test_effective_discount_in_the_table():
    (r,) = spectra_table("four-rooms", [10], [0.95], resolution=1)
    assert r.gamma_eff == pytest.approx(0.95**0.1)
    assert r.horizon_eff == pytest.approx(1 / (1 - 0.95**0.1))


def test_sr_and_q_grids(mdp):
    Pt = policy_transition(mdp.P, uniform_policy(mdp))
    M = successor_representation(Pt, 0.9)
    s0 = mdp.state_of_maze_cell(1, 1)
    sr = sr_row_grid(M, mdp, s0)
    assert np.nansum(sr) == pytest.approx(10.0)  # occupancies sum to 1 / (1 - gamma)
    assert np.isnan(sr[0, 0])  # a wall
    q = q_grid(M, mdp, s0)
    assert np.nanargmax(q) == np.ravel_multi_index((1, 1), q.shape)


def test_theory_bounds_hold_and_flag_d_below_actions(mdp):
    checks = check_bounds(mdp, [1, 5, 20], [2, 8], 0.95)
    assert all(c.contraction_holds and c.sigma_holds for c in checks)
    assert all(c.d_below_actions == (c.d < 4) for c in checks)
    assert all(c.lambda_pa == pytest.approx(1.0) for c in checks if c.d < 4)
    # the measured |lambda_{d+1}(P~)| decays with k
    lam = [c.lambda_pt for c in checks if c.d == 8]
    assert lam[0] > lam[1] > lam[2]


def test_defective_matrix_is_flagged():
    from fb_core.discrete.theory import eigen

    jordan = np.array([[1.0, 1.0], [0.0, 1.0]])
    assert eigen(jordan).defective
    assert not eigen(np.diag([1.0, 0.5])).defective


@pytest.mark.parametrize("kwargs", [dict(env="nope"), dict(resolution=0), dict(slip=1.5)])
def test_bad_mdp_arguments(kwargs):
    with pytest.raises(UsageError):
        make_grid_mdp(**kwargs)


def test_the_entropy_trend_sentence_names_the_gammas_against_claim_1():
    """discrete.analysis.entropy_trend_text on crafted rows (falling, bumpy, rising) and on the
    default layout's rows, where each gamma lands in the clause its series says."""
    from fb_core.discrete.analysis import SpectraRow, entropy_trend_text

    def row(k, g, nse):
        return SpectraRow("four-rooms", 1, 0.1, k, g, g, 1.0, 10, 4, 1.0, nse, np.ones(3))

    text = entropy_trend_text(
        [
            row(1, 0.95, 0.5),
            row(10, 0.95, 0.4),
            row(1, 0.9, 0.3),
            row(10, 0.9, 0.35),
            row(1, 0.99, 0.5),
            row(5, 0.99, 0.55),
            row(10, 0.99, 0.3),
        ]
    )
    assert text == (
        "The normalised spectral entropy falls with every step of k at gamma 0.95; it falls overall "
        "but rises at some step of k at gamma 0.99 (0.500 at the smallest k, 0.300 at the largest); it "
        "rises overall, against claim 1's direction, at gamma 0.9 (0.300 at the smallest k, 0.350 at "
        "the largest)."
    ), text
    rows = spectra_table("four-rooms", [1, 10, 50], [0.9, 0.95])
    real = entropy_trend_text(rows)
    for g in (0.9, 0.95):
        series = [r.nse for r in sorted((r for r in rows if r.gamma == g), key=lambda r: r.k)]
        assert (f"against claim 1's direction, at gamma {g:g}" in real) == (series[-1] > series[0]), (g, series, real)
