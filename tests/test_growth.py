"""Growth of the basis (eqsb3.growth) and the scale-free similarity, against hand computations."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch as th
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from toy_envs import ScriptedObsEnv, make_walk

from eqsb3 import EQ, Growth, UnificationCallback
from eqsb3 import basis as bf


def _two_gaussian_model(normalize_output: bool) -> EQ:
    """1-D Gaussians at 0 (variance 1) and 2 (variance 4), weights [[1, 0], [3, 1]]."""
    env = ScriptedObsEnv(observations=[0.0] * 4, rewards=[0.0] * 3)
    model = EQ(
        "RBFPolicy",
        env,
        policy_kwargs=dict(
            centers=[[0.0], [2.0]], covariances=[[1.0], [4.0]], normalize_output=normalize_output
        ),
        seed=0,
    )
    model.policy.weights.copy_(th.tensor([[1.0, 0.0], [3.0, 1.0]], dtype=th.float64))
    return model


def test_insertion_keeps_u_at_the_new_centre_by_hand_normalized() -> None:
    model = _two_gaussian_model(normalize_output=True)
    # x = 0.9: d_0^2 = 0.81, d_1^2 = 1.1^2 / 4 = 0.3025 (eq. 15): in its own metric function 1 is
    # the nearer one although its centre is further away in plain distance
    b0, b1 = math.exp(-0.5 * 0.81), math.exp(-0.5 * 0.3025)  # eq. 5
    u_before = [(1 * b0 + 3 * b1) / (b0 + b1), (0 * b0 + 1 * b1) / (b0 + b1)]  # U = sum W B / sum B
    Growth().insert(model.policy, np.array([0.9]))
    policy = model.policy
    assert policy.n_basis == 3
    np.testing.assert_allclose(policy.mu_np[2], [0.9])
    np.testing.assert_allclose(policy.cov_np[2], [[4.0]])  # the neighbour's width
    np.testing.assert_allclose(policy.w_np[2], u_before)  # W_new = U(x)
    # after: (sum W B + W_new * 1) / (sum B + 1) at x, worked out with the new function's B = 1
    u_after = [(1 * b0 + 3 * b1 + u_before[0]) / (b0 + b1 + 1), (1 * b1 + u_before[1]) / (b0 + b1 + 1)]
    np.testing.assert_allclose(u_after, u_before)
    np.testing.assert_allclose(policy.q_values(np.array([[0.9]]))[0], u_before, rtol=1e-12)
    # elsewhere U moves toward U(x): at x = 2, before (1 * e^-2 + 3) / (e^-2 + 1)
    before_2 = (1 * math.exp(-2.0) + 3) / (math.exp(-2.0) + 1)
    b_new = math.exp(-0.5 * 1.1**2 / 4.0)
    after_2 = (1 * math.exp(-2.0) + 3 + u_before[0] * b_new) / (math.exp(-2.0) + 1 + b_new)
    assert after_2 < before_2
    np.testing.assert_allclose(policy.q_values(np.array([[2.0]]))[0, 0], after_2, rtol=1e-12)


def test_insertion_keeps_u_everywhere_unnormalized() -> None:
    model = _two_gaussian_model(normalize_output=False)
    xs = np.linspace(-3, 5, 17)[:, None]
    before = model.policy.q_values(xs)
    Growth().insert(model.policy, np.array([0.9]))
    np.testing.assert_array_equal(model.policy.w_np[2], [0.0, 0.0])  # U' = U + W_new B_new: W_new = 0
    np.testing.assert_allclose(model.policy.q_values(xs), before, rtol=0, atol=1e-15)


def test_coverage_and_error_rules_by_hand() -> None:
    env = ScriptedObsEnv(observations=[0.0] * 4, rewards=[0.0] * 3)
    policy = EQ("RBFPolicy", env, policy_kwargs=dict(centers=[[0.0]], covariances=[[1.0]]), seed=0).policy
    growth = Growth(coverage=0.1)
    # exp(-x^2 / 2) < 0.1 exactly when |x| > sqrt(2 ln 10) = 2.1460
    assert not growth.wants(policy, np.array([2.14]))
    assert growth.wants(policy, np.array([-2.15]))
    gated = Growth(coverage=0.1, error_factor=2.0, error_beta=0.5)
    for td in (1.0, -1.0, 1.0):
        gated.observe(td)
    # bias-corrected running mean square of three errors of size 1 is 1: the gate is |td| > 2
    assert gated.mean_squared_error == pytest.approx(1.0)
    assert not gated.wants(policy, np.array([3.0]), td=1.9)
    assert gated.wants(policy, np.array([3.0]), td=-2.1)
    assert not gated.wants(policy, np.array([0.0]), td=50.0)  # covered: never
    capped = Growth(coverage=1.0, max_basis=1)
    assert not capped.wants(policy, np.array([9.0]))


def test_growth_measures_correlated_gaussians_in_their_own_metric() -> None:
    """Function 0 at (0, 0) with covariance [[1, .9], [.9, 1]], function 1 at (2, 2) with I.
    At x = (1, 1): d0^2 = (1, 1) inv(C0) (1, 1) = 2 / 1.9 = 1.0526 (eq. 15), d1^2 = 2. With the
    diagonal of C0 alone d0^2 would be 2 too: only the full metric finds x covered (0.5 < e^-0.526)."""
    kwargs = dict(centers=[[0.0, 0.0], [2.0, 2.0]], covariances=[[[1.0, 0.9], [0.9, 1.0]], np.eye(2)])
    policy = EQ("RBFPolicy", "MountainCar-v0", policy_kwargs=kwargs, seed=0).policy  # a 2-D space
    assert policy.diagonal_axes is None  # not diagonal: growth takes the full path
    assert bf.nearest_basis(np.array([1.0, 1.0]), policy.mu_np, policy.precisions) == pytest.approx(
        (0, 2.0 / 1.9)
    )
    assert not Growth(coverage=0.5).wants(policy, np.array([1.0, 1.0]))
    # once diagonal, the fast path's arrays are the new basis's, (d, N)
    policy.set_basis(policy.mu_np[::-1], np.stack([np.eye(2), np.diag([4.0, 0.25])]), policy.w_np)
    mu_t, half_precision_t = policy.diagonal_axes
    np.testing.assert_array_equal(mu_t, [[2.0, 0.0], [2.0, 0.0]])
    np.testing.assert_array_equal(half_precision_t, [[-0.5, -0.125], [-0.5, -2.0]])


OPTIMISTIC = dict(normalize_output=True, initial_value=1.0)


def test_empty_basis_grows_from_default_width() -> None:
    model = EQ("RBFPolicy", "CartPole-v1", policy_kwargs=OPTIMISTIC, seed=0)
    policy = model.policy
    assert policy.n_basis == 0
    np.testing.assert_array_equal(policy.q_values(np.zeros((3, 4))), np.zeros((3, 2)))
    growth = Growth()
    growth.insert(policy, np.array([0.1, 0.0, 0.0, 0.0]))
    # finite axes (x: +-4.8, theta: +-0.418879): 1.15 x the cell of a 4-cell grid; infinite: 1
    high = model.observation_space.high.astype(np.float64)
    sigma = [1.15 * 2 * high[0] / 4, 1.0, 1.15 * 2 * high[2] / 4, 1.0]
    np.testing.assert_allclose(policy.cov_np[0], np.diag(np.square(sigma)))
    np.testing.assert_array_equal(policy.w_np[0], [1.0, 1.0])  # the policy's initial value


class _MaxBasis(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.largest = 0

    def _on_step(self) -> bool:
        self.largest = max(self.largest, self.model.policy.n_basis)
        return True


def _grow_and_merge(seed: int = 0) -> tuple[EQ, UnificationCallback]:
    model = EQ(
        "RBFPolicy",
        make_walk(),
        policy_kwargs=dict(grid=(2, 2), normalize_output=True, initial_value=1.0),
        seed=seed,
    )
    stage = UnificationCallback(
        growth=Growth(coverage=0.99, max_basis=7), gap_temperature=0.3, count_on="episode", log_figure=False
    )
    return model, stage


def test_count_never_exceeds_max_basis_with_growth_and_merging() -> None:
    model, stage = _grow_and_merge()
    watch = _MaxBasis()
    model.learn(3000, callback=[stage, watch])
    assert stage.n_insertions > 0 and stage.n_merges > 0
    assert watch.largest == 7  # reached, never passed
    assert stage.S is not None and stage.S.shape == (model.policy.n_basis,) * 2


def test_s_matrix_gets_zero_rows_for_an_insertion() -> None:
    env = ScriptedObsEnv(observations=[0.0] * 4, rewards=[0.0] * 3)
    basis = dict(centers=[[0.0], [1.0]], covariances=[[1.0], [4.0]])
    model = EQ("RBFPolicy", env, policy_kwargs=basis, seed=0)
    stage = UnificationCallback(growth=Growth(), threshold=10.0)
    model.set_logger(configure(None, []))
    stage.init_callback(model)
    stage.on_training_start({}, {})
    stage.update()
    s_before = stage.S.copy()
    assert s_before[0, 1] > 0
    stage.growth.insert(model.policy, np.array([7.0]))
    stage.update()
    # eq. 18 once more on the old pair; the new function's rows and columns start at 0 (eq. 17)
    s = stage.similarities()
    np.testing.assert_allclose(stage.S[:2, :2], 0.9 * s_before + 0.1 * s[:2, :2])
    np.testing.assert_allclose(stage.S[2], 0.1 * s[2])
    np.testing.assert_allclose(stage.S[:, 2], 0.1 * s[:, 2])


def test_save_load_after_insertions_and_merges_is_exact(tmp_path: Path) -> None:
    model, stage = _grow_and_merge(seed=1)
    model.learn(3000, callback=stage)
    assert stage.n_insertions > 0 and stage.n_merges > 0
    model.save(tmp_path / "model.zip")
    stage.save(tmp_path / "stage.npz")
    loaded = EQ.load(tmp_path / "model.zip")
    restored = UnificationCallback(growth=Growth(coverage=0.99, max_basis=7), log_figure=False)
    restored.load(tmp_path / "stage.npz")
    x = np.random.default_rng(0).uniform(0, 1, size=(200, 2))
    assert loaded.policy.n_basis == model.policy.n_basis
    np.testing.assert_array_equal(loaded.policy.q_values(x), model.policy.q_values(x))
    greedy = model.predict(x, deterministic=True)[0]
    np.testing.assert_array_equal(loaded.predict(x, deterministic=True)[0], greedy)
    np.testing.assert_array_equal(restored.S, stage.S)
    assert restored.state_dict()["growth"] == stage.state_dict()["growth"]
    counts = (stage.t, stage.n_merges, stage.n_insertions)
    assert (restored.t, restored.n_merges, restored.n_insertions) == counts


def test_cartpole_trains_from_no_centres() -> None:
    model = EQ("RBFPolicy", "CartPole-v1", policy_kwargs=OPTIMISTIC, seed=0)
    stage = UnificationCallback(growth=Growth(), gap_temperature=0.3, count_on="episode", log_figure=False)
    model.learn(2000, callback=stage)
    assert model.policy.n_basis > 1 and stage.n_insertions > 1
    assert np.all(np.isfinite(model.policy.w_np))


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**31 - 1),
    st.floats(-12, 12),
    st.floats(-1e3, 1e3),
)
def test_gap_temperature_similarity_is_finite_and_scale_free(
    seed: int, log_scale: float, shift: float
) -> None:
    rng = np.random.default_rng(seed)
    n, k = 5, 4
    centers = rng.normal(size=(n, 2))
    precisions = np.repeat(np.eye(2)[None], n, axis=0) * rng.uniform(0.5, 2.0, size=(n, 1, 1))
    u = rng.normal(size=(n, k))
    scale = 10.0**log_scale
    reference = bf.similarity_matrix(centers, precisions, u, bf.value_gap_temperature(u, 0.3), 1.0, 0.5)
    scaled_u = scale * u + shift * scale  # every reward multiplied by `scale` (and a shift)
    s = bf.similarity_matrix(centers, precisions, scaled_u, bf.value_gap_temperature(scaled_u, 0.3), 1.0, 0.5)
    assert np.all(np.isfinite(s)) and np.all((s >= 0) & (s <= 1))
    np.testing.assert_allclose(s, reference, rtol=1e-6, atol=1e-9)
    # all gaps zero: any temperature, uniform distributions, K-L 0
    flat = np.full((n, k), scale)
    assert bf.value_gap_temperature(flat, 0.3) == 1.0


def test_trainer_runs_ball_eq_on_cartpole_with_no_centres(tmp_path: Path) -> None:
    from eqsb3.train import main

    argv = ["--config", "ball_eq", "--log-dir", str(tmp_path), "--set", "env.id=CartPole-v1"]
    for key in (
        "algo.policy_kwargs.grid=null",  # the ball's 5 x 2 grid: no grid, no centres
        "budget.n_episodes=5",
        "callbacks.evaluation.at_trials=[5]",
        "callbacks.evaluation.n_episodes=2",
        "callbacks.checkpoint.enabled=false",
        "logging.progress_bar=false",
    ):
        argv += ["--set", key]
    assert main(argv) == 0
    status = json.loads(next(tmp_path.glob("ball_eq/*/status.json")).read_text())
    assert status["status"] == "completed" and status["n_basis"] > 1


def test_td_errors_of_the_stage_by_hand() -> None:
    model = _two_gaussian_model(normalize_output=False)
    stage = UnificationCallback(growth=Growth(error_factor=1.0))
    model.set_logger(configure(None, []))
    stage.init_callback(model)

    def u(x: float) -> list[float]:  # eq. 3 by hand: W = [[1, 0], [3, 1]], variances 1 and 4
        b0, b1 = math.exp(-0.5 * x**2), math.exp(-0.5 * (x - 2.0) ** 2 / 4.0)
        return [1 * b0 + 3 * b1, 0 * b0 + 1 * b1]

    x = np.array([[0.5], [1.0], [2.0]])
    stage.locals = {
        "new_obs": np.array([[1.5], [0.0], [9.0]]),  # env 1 and 2 were reset: see their infos
        "rewards": np.array([0.5, 1.0, 0.0]),
        "dones": np.array([False, True, True]),
        "infos": [
            {},
            {"terminal_observation": np.array([3.0])},
            {"terminal_observation": np.array([-1.0]), "TimeLimit.truncated": True},
        ],
        "actions": np.array([1, 0, 1]),
    }
    expected = [
        0.5 + 0.99 * max(u(1.5)) - u(0.5)[1],
        1.0 + 0.0 - u(1.0)[0],  # terminal: no bootstrap
        0.0 + 0.99 * max(u(-1.0)) - u(2.0)[1],  # truncated: bootstraps from the terminal observation
    ]
    np.testing.assert_allclose(stage.td_errors(x), expected, rtol=1e-12)


def test_growth_with_another_algorithm_is_a_config_error(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    from eqsb3.train import main

    argv = ["--config", "ball_eq", "--log-dir", str(tmp_path)]
    for key in ("algo.name=dqn", "algo.policy=null", "algo.kwargs={}", "algo.policy_kwargs={}"):
        argv += ["--set", key]
    assert main([*argv, "--set", "callbacks.unification.enabled=false"]) == 2
    expected = "callbacks.growth.enabled: expected false for algo 'dqn' (growth needs EQ), found true"
    assert capsys.readouterr().err == f"eqsb3.train: error: {expected}\n"
    assert not list(tmp_path.glob("*/*"))  # no run folder left behind
