"""eqsb3.basis against numbers worked out by hand from the paper's equations."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eqsb3 import basis as bf


def test_grid_cells_tile_the_box_in_c_order() -> None:
    low, high, centers = bf.grid_cells(np.array([-1.0, 0.0]), np.array([1.0, 4.0]), (2, 4))
    # 2 x 4 cells, last axis fastest: cell 0 = x in [-1, 0), y in [0, 1); cell 1 = y in [1, 2) ...
    np.testing.assert_array_equal(centers[0], [-0.5, 0.5])
    np.testing.assert_array_equal(centers[1], [-0.5, 1.5])
    np.testing.assert_array_equal(centers[4], [0.5, 0.5])
    np.testing.assert_array_equal(low[7], [0.0, 3.0])
    np.testing.assert_array_equal(high[7], [1.0, 4.0])


def test_rectangular_cells_are_half_open_and_cover_the_upper_bound() -> None:
    low, high, _ = bf.grid_cells(np.array([0.0]), np.array([1.0]), (4,))
    x = np.array([[0.0], [0.25], [0.2499], [0.5], [1.0]])
    b = bf.rectangular_activations(x, low, high, np.array([1.0]))
    # eq. 4 on [0, .25), [.25, .5), [.5, .75), [.75, 1]: each point in exactly one cell
    assert b.tolist() == [[1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    outside = bf.rectangular_activations(np.array([[1.5]]), low, high, np.array([1.0]))
    assert outside.sum() == 0
    np.testing.assert_array_equal(bf.normalize_activations(outside), [[0, 0, 0, 0]])


def test_gaussian_and_mahalanobis_by_hand() -> None:
    centers = np.array([[0.0, 0.0], [1.0, 0.0]])
    precisions = np.linalg.inv(np.array([np.eye(2), np.diag([4.0, 1.0])]))
    x = np.array([[0.0, 1.0]])
    d2 = bf.mahalanobis_sq(x, centers, precisions)
    # eq. 15: d_0^2 = 0 + 1 = 1; d_1^2 = (-1)^2 / 4 + 1^2 / 1 = 1.25
    np.testing.assert_allclose(d2, [[1.0, 1.25]])
    # eq. 5: exp(-1/2), exp(-0.625); eq. 10: each over their sum
    b = bf.gaussian_activations(d2)
    np.testing.assert_allclose(b, [[math.exp(-0.5), math.exp(-0.625)]])
    total = math.exp(-0.5) + math.exp(-0.625)
    phi = bf.normalized_gaussian_activations(d2)
    np.testing.assert_allclose(phi, [[math.exp(-0.5) / total, math.exp(-0.625) / total]])


def diagonal_of(centers: np.ndarray, precisions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(centers.T), np.ascontiguousarray(-0.5 * np.einsum("nii->in", precisions))


def test_nearest_basis_by_hand_on_both_paths() -> None:
    # x = (1, 2); centre (0, 0) with sigma (1, 2): d2 = 1 + 1 = 2; centre (1, 1) with sigma
    # (0.5, 1): d2 = 0 + 1 = 1; centre (3, 2) with sigma (1, 1): d2 = 4 (eq. 15)
    centers = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 2.0]])
    precisions = np.linalg.inv(np.stack([np.diag([1.0, 4.0]), np.diag([0.25, 1.0]), np.eye(2)]))
    x = np.array([1.0, 2.0])
    assert bf.nearest_basis(x, centers, precisions) == (1, 1.0)
    assert bf.nearest_basis(x, centers, precisions, diagonal_of(centers, precisions)) == (1, 1.0)
    far = bf.nearest_basis(np.array([3.0, 3.0]), centers, precisions, diagonal_of(centers, precisions))
    assert far == (2, 1.0)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 40), st.integers(1, 7), st.integers(0, 2**32 - 1))
def test_nearest_basis_diagonal_path_is_the_full_one_to_the_bit(n: int, d: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    centers = rng.normal(size=(n, d)) * rng.uniform(0.1, 10.0)
    sigma = rng.uniform(0.01, 5.0, size=(n, d))
    precisions = np.linalg.inv(np.stack([np.diag(s**2) for s in sigma]))
    x = rng.normal(size=d) * rng.uniform(0.1, 20.0)
    full = bf.nearest_basis(x, centers, precisions)
    assert bf.nearest_basis(x, centers, precisions, diagonal_of(centers, precisions)) == full


def test_normalized_activations_survive_underflow() -> None:
    d2 = np.array([[4000.0, 4002.0]])  # exp(-2000) underflows to 0 in float64
    assert bf.gaussian_activations(d2).sum() == 0.0
    phi = bf.normalized_gaussian_activations(d2)
    # ratio exp(-2000) / (exp(-2000) + exp(-2001)) = 1 / (1 + e^-1)
    np.testing.assert_allclose(phi, [[1 / (1 + math.exp(-1)), math.exp(-1) / (1 + math.exp(-1))]])


def test_boltzmann_by_hand() -> None:
    # eq. 27 with T = 0.1: U / T = (ln 3, 0) -> p = (3/4, 1/4)
    p = bf.boltzmann(np.array([0.1 * math.log(3.0), 0.0]), 0.1)
    np.testing.assert_allclose(p, [0.75, 0.25])
    np.testing.assert_allclose(
        np.exp(bf.log_boltzmann(np.array([0.1 * math.log(3.0), 0.0]), 0.1)), [0.75, 0.25]
    )


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-1e5, 1e5, allow_nan=False), min_size=2, max_size=6),
    st.floats(1e-1, 10.0),
)
def test_boltzmann_is_finite_and_matches_eq27(u: list[float], t: float) -> None:
    scale = 1e6 * t / max(1.0, max(abs(v) for v in u))  # U / T up to 1e6
    uu = np.array(u) * scale
    p = bf.boltzmann(uu, t)
    logp = bf.log_boltzmann(uu, t)
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(logp))
    assert abs(p.sum() - 1.0) < 1e-12 and np.all(p >= 0)
    # independent eq. 27: exp(U_i / T) / sum_j exp(U_j / T), written with Python floats,
    # shifted by the max (exact in real arithmetic) so math.exp cannot overflow
    z = [v / t for v in uu.tolist()]
    top = max(z)
    ref = [math.exp(v - top) for v in z]
    np.testing.assert_allclose(p, [r / sum(ref) for r in ref], rtol=1e-9, atol=1e-300)
    draws = bf.sample_boltzmann(np.tile(uu, (64, 1)), t, np.random.default_rng(0))
    assert draws.min() >= 0 and draws.max() < len(u)


def test_sample_boltzmann_frequencies_match_eq27() -> None:
    u = np.array([[0.0, 0.1 * math.log(3.0), -0.2]])
    p = bf.boltzmann(u, 0.1)[0]
    draws = bf.sample_boltzmann(np.repeat(u, 200_000, axis=0), 0.1, np.random.default_rng(1))
    freq = np.bincount(draws, minlength=3) / draws.size
    np.testing.assert_allclose(freq, p, atol=4e-3)


def test_kl_and_similarity_by_hand() -> None:
    # P_0 = (1/2, 1/2) (U = 0), P_1 = (3/4, 1/4) (U / T = (ln 3, 0)), T = 0.1
    u = np.array([[0.0, 0.0], [0.1 * math.log(3.0), 0.0]])
    centers = np.array([[0.0, 0.0], [1.0, 0.0]])
    cov = np.array([np.eye(2), np.diag([4.0, 1.0])])
    s = bf.similarity_matrix(centers, np.linalg.inv(cov), u, 0.1, a=1.0, b=0.5)
    # eq. 14: I(P_0; P_1) = 1/2 ln(2/3) + 1/2 ln 2 = 1/2 ln(4/3)
    kl01 = 0.5 * math.log(4.0 / 3.0)
    # I(P_1; P_0) = 3/4 ln(3/2) + 1/4 ln(1/2)
    kl10 = 0.75 * math.log(1.5) + 0.25 * math.log(0.5)
    # eq. 15: d_0^2(mu_1) = 1 (identity); d_1^2(mu_0) = 1 / 4
    # eq. 16: s_n(m) = exp(-a I - b d_n^2(mu_m))
    np.testing.assert_allclose(s[0, 1], math.exp(-kl01 - 0.5 * 1.0))
    np.testing.assert_allclose(s[1, 0], math.exp(-kl10 - 0.5 * 0.25))
    assert s[0, 0] == 0 and s[1, 1] == 0  # a function is never merged with itself


def test_value_term_of_the_similarity_by_hand() -> None:
    # three 1-D Gaussians at 0, 1, 3 (unit variances), the K-L term off (a = 0); V = max_a U = (0, 1, 2)
    centers, precisions = np.array([[0.0], [1.0], [3.0]]), np.ones((3, 1, 1))
    u = np.array([[0.0, 0.0], [1.0, 0.4], [1.0, 2.0]])
    # sd(V) = sqrt(2/3): ((V_n - V_m) / sd)^2 = 1.5 for neighbours in V, 6 for 0 and 2
    # d^2 = 1 (0-1), 9 (0-3), 4 (1-3); s = exp(-b d^2 - c (dV / sd)^2), b = 0.5, c = 2
    expected = np.exp(
        -np.array([[0, 0.5 + 3.0, 4.5 + 12.0], [0.5 + 3.0, 0, 2.0 + 3.0], [4.5 + 12.0, 2.0 + 3.0, 0]])
    )
    np.fill_diagonal(expected, 0.0)
    s = bf.similarity_matrix(centers, precisions, u, 0.1, a=0.0, b=0.5, value_weight=2.0)
    np.testing.assert_allclose(s, expected, rtol=1e-12)
    # scale-free: every U times 7, shifted by -3
    s_scaled = bf.similarity_matrix(centers, precisions, 7.0 * u - 3.0, 0.1, a=0.0, b=0.5, value_weight=2.0)
    np.testing.assert_allclose(s_scaled, expected, rtol=1e-12)
    # value_weight 0 is eq. 16 as printed; equal values add no term
    plain = np.exp(-0.5 * np.array([[0, 1.0, 9.0], [1.0, 0, 4.0], [9.0, 4.0, 0]]))
    np.fill_diagonal(plain, 0.0)
    np.testing.assert_allclose(bf.similarity_matrix(centers, precisions, u, 0.1, 0.0, 0.5), plain, rtol=1e-12)
    flat = np.ones((3, 2))
    np.testing.assert_allclose(
        bf.similarity_matrix(centers, precisions, flat, 0.1, 1.0, 0.5, value_weight=2.0), plain
    )


def test_kl_is_zero_for_equal_and_positive_otherwise() -> None:
    lp = bf.log_boltzmann(np.array([1.0, 2.0, 3.0]), 1.0)
    lq = bf.log_boltzmann(np.array([3.0, 2.0, 1.0]), 1.0)
    assert bf.kl_divergence(lp, lp) == pytest.approx(0.0, abs=1e-15)
    assert bf.kl_divergence(lp, lq) > 0


MU_N, SIGMA_N, W_N = np.array([0.0, 0.0]), np.eye(2), np.array([1.0, 0.0])
MU_M, SIGMA_M, W_M = np.array([1.0, 0.0]), np.diag([4.0, 1.0]), np.array([0.0, 2.0])


def test_merge_geometry_by_hand() -> None:
    mu, sigma, _ = bf.merge(MU_N, SIGMA_N, W_N, MU_M, SIGMA_M, W_M, "paper")
    # eq. 15: d_n^2(mu_m) = 1, d_m^2(mu_n) = 1/4; eq. 20: D = 1.25
    # eq. 19: mu_new = (0.25 / 1.25) mu_n + (1 / 1.25) mu_m = (0.8, 0)
    np.testing.assert_allclose(mu, [0.8, 0.0])
    # eqs. 21-22: dx = (0.8, 0); Sigma_new = I + diag(0.64, 0)
    np.testing.assert_allclose(sigma, [[1.64, 0.0], [0.0, 1.0]])


def test_merge_weights_paper_reading() -> None:
    _, _, w = bf.merge(MU_N, SIGMA_N, W_N, MU_M, SIGMA_M, W_M, "paper")
    # eq. 23 as printed: W_n B_n(mu_n) + W_m B_m(mu_m) = W_n + W_m
    np.testing.assert_allclose(w, [1.0, 2.0])


def test_merge_weights_preserving_reading() -> None:
    _, _, w = bf.merge(MU_N, SIGMA_N, W_N, MU_M, SIGMA_M, W_M, "preserve")
    # B_n(mu_new) = exp(-0.8^2 / 2) = exp(-0.32); B_m(mu_new) = exp(-(0.2^2 / 4) / 2) = exp(-0.005)
    bn, bm = math.exp(-0.32), math.exp(-0.005)
    np.testing.assert_allclose(w, [1.0 * bn, 2.0 * bm])
    _, _, wn = bf.merge(MU_N, SIGMA_N, W_N, MU_M, SIGMA_M, W_M, "preserve", normalized_output=True)
    np.testing.assert_allclose(wn, [bn / (bn + bm), 2.0 * bm / (bn + bm)])


def test_merge_rejects_unknown_rule() -> None:
    with pytest.raises(ValueError, match="weight_rule"):
        bf.merge(MU_N, SIGMA_N, W_N, MU_M, SIGMA_M, W_M, "average")  # type: ignore[arg-type]


def test_sequential_td_update_equals_one_transition_at_a_time() -> None:
    rng = np.random.default_rng(0)
    n, n_basis, k = 6, 5, 3
    b = rng.uniform(0.0, 1.0, size=(n, n_basis))
    b_next = rng.uniform(0.0, 1.0, size=(n, n_basis))
    phi = b / b.sum(axis=1, keepdims=True)
    actions = [0, 2, 0, 1, 0, 2]  # repeated actions: later transitions see earlier updates
    rewards = [1.0, 0.0, 0.5, 0.0, 1.0, 0.0]
    discounts = [0.9, 0.9, 0.0, 0.9, 0.9, 0.0]
    w0 = rng.normal(size=(n_basis, k))
    # reference: eqs. 9-10 literally, one transition after another
    w_ref = w0.copy()
    td_ref = []
    for i in range(n):
        a = actions[i]
        td = rewards[i] + discounts[i] * max(b_next[i] @ w_ref) - b[i] @ w_ref[:, a]
        w_ref[:, a] = w_ref[:, a] + 0.25 * td * phi[i]
        td_ref.append(td)
    w = w0.copy()
    td = bf.sequential_td_update(w, b, phi, b_next, actions, rewards, discounts, 0.25)
    np.testing.assert_allclose(td, td_ref, rtol=1e-12)
    np.testing.assert_allclose(w, w_ref, rtol=1e-12)


def test_value_gap_temperature_by_hand() -> None:
    # gaps (max - min over actions) 2 and 0.5: mean 1.25, times 0.4
    assert bf.value_gap_temperature(np.array([[1.0, 3.0, 2.0], [0.0, 0.5, 0.25]]), 0.4) == pytest.approx(0.5)
    assert bf.value_gap_temperature(np.zeros((0, 3)), 0.4) == 1.0
