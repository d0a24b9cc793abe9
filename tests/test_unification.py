"""The unification stage (eqs. 12-23) and saving/loading models whose basis changed."""

from __future__ import annotations

import dataclasses
import json
import math
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import toy_envs
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from toy_envs import ScriptedObsEnv, make_walk

from eqsb3 import EQ, UnificationCallback


def _two_gaussians(weight_rule: str = "paper") -> tuple[EQ, UnificationCallback]:
    """Two 2-D Gaussians as in test_basis's hand example, wired into a real model."""
    env = ScriptedObsEnv(observations=[0.0] * 4, rewards=[0.0] * 3)
    model = EQ(
        "RBFPolicy",
        env,
        temperature=0.1,
        policy_kwargs=dict(centers=[[0.0], [1.0]], covariances=[[1.0], [4.0]]),
        seed=0,
    )
    cb = UnificationCallback(a=1.0, b=0.5, beta=0.1, threshold=0.25, weight_rule=weight_rule)  # type: ignore[arg-type]
    model.set_logger(configure(None, []))
    cb.init_callback(model)
    cb.on_training_start({}, {})
    return model, cb


def test_s_matrix_follows_eq18_by_hand() -> None:
    _, cb = _two_gaussians()
    # all weights 0: U = 0 everywhere, P = (1/2, 1/2) at both centres, KL = 0 (eq. 14)
    # eq. 15: d_0^2(mu_1) = 1 / 1, d_1^2(mu_0) = 1 / 4
    s01, s10 = math.exp(-0.5 * 1.0), math.exp(-0.5 * 0.25)  # eq. 16
    assert cb.S is not None and np.all(cb.S == 0)  # eq. 17
    cb.threshold = 10.0  # no merge yet
    cb.update()
    np.testing.assert_allclose(cb.S, [[0, 0.1 * s01], [0.1 * s10, 0]])  # eq. 18, t = 1
    cb.update(ticks=2)
    # two more advances: S(3) = (1 - b)^2 S(1) + (1 - (1 - b)^2) s
    np.testing.assert_allclose(cb.S[0, 1], 0.81 * 0.1 * s01 + 0.19 * s01)
    assert cb.t == 3


def test_highest_pair_above_threshold_merges_with_eqs_19_23() -> None:
    model, cb = _two_gaussians("paper")
    model.policy.weights.copy_(th.tensor([[1.0, 0.0], [0.0, 2.0]], dtype=th.float64))
    cb.threshold = 0.05
    merged = cb.update()
    # the larger of S_01 = 0.1 s_0(1), S_10 = 0.1 s_1(0) is S_10 (smaller distance): n = 1, m = 0
    assert merged and model.policy.n_basis == 1 and cb.n_merges == 1
    # eq. 19 with n = 1 (centre 1, variance 4), m = 0: d_n^2(mu_m) = 1/4, d_m^2(mu_n) = 1, D = 5/4
    # mu_new = (1 / 1.25) * 1 + (0.25 / 1.25) * 0 = 0.8 ; eq. 21: Sigma = 4 + (0.8 - 1)^2 = 4.04
    np.testing.assert_allclose(np.asarray(model.policy.centers), [[0.8]])
    np.testing.assert_allclose(np.asarray(model.policy.covariances), [[[4.04]]])
    np.testing.assert_allclose(np.asarray(model.policy.weights), [[1.0, 2.0]])  # eq. 23: W_n + W_m
    assert cb.S is not None and cb.S.shape == (1, 1) and cb.S[0, 0] == 0


def test_preserve_rule_keeps_the_value_at_the_new_centre() -> None:
    model, cb = _two_gaussians("preserve")
    model.policy.weights.copy_(th.tensor([[1.0, 0.0], [0.0, 2.0]], dtype=th.float64))
    u_before = model.policy.q_values(np.array([[0.8]]))
    cb.threshold = 0.05
    assert cb.update()
    w = np.asarray(model.policy.weights)
    # B_0(0.8) = exp(-0.32), B_1(0.8) = exp(-0.04 / 8)
    np.testing.assert_allclose(w, [[math.exp(-0.32), 2 * math.exp(-0.005)]])
    np.testing.assert_allclose(model.policy.q_values(np.array([[0.8]])), u_before)


def test_no_merge_below_threshold_and_rectangular_refused() -> None:
    model, cb = _two_gaussians()
    cb.threshold = 0.99
    for _ in range(50):
        assert not cb.update()
    assert model.policy.n_basis == 2
    q = EQ("RBFPolicy", make_walk(), policy_kwargs=dict(basis="rectangular"))
    with pytest.raises(ValueError, match="Gaussian"):
        q.learn(10, callback=UnificationCallback())


@pytest.mark.parametrize(("count_on", "expected"), [("reward", 2), ("step", 5), ("episode", 1)])
def test_count_on(count_on: str, expected: int) -> None:
    env = ScriptedObsEnv(observations=[0.0] * 6, rewards=[1.0, 0.0, 0.0, 1.0, 0.0], terminal=True)
    model = EQ(
        "RBFPolicy", env, policy_kwargs=dict(centers=[[0.0], [1.5]], covariances=[[0.01], [0.01]]), seed=0
    )
    cb = UnificationCallback(count_on=count_on, threshold=0.99)  # type: ignore[arg-type]
    model.learn(5, callback=cb)
    assert cb.t == expected


def _merging_model(n_envs: int, tmp_path: Path) -> tuple[EQ, UnificationCallback]:
    env = make_vec_env(lambda: make_walk(goal=0.6), n_envs=n_envs, seed=0)
    model = EQ("RBFPolicy", env, policy_kwargs=dict(grid=(4, 4), width_scale=1.2), seed=0)
    cb = UnificationCallback(count_on="step", beta=0.1)
    model.learn(1200, callback=cb)
    assert 1 <= model.policy.n_basis < 16 and cb.n_merges == 16 - model.policy.n_basis
    return model, cb


@pytest.mark.parametrize("n_envs", [1, 4])
def test_save_load_round_trip_after_merges(n_envs: int, tmp_path: Path) -> None:
    model, cb = _merging_model(n_envs, tmp_path)
    model.save(tmp_path / "eq.zip")
    cb.save(tmp_path / "unification.npz")
    env = make_vec_env(lambda: make_walk(goal=0.6), n_envs=n_envs, seed=5)
    loaded = EQ.load(tmp_path / "eq.zip", env=env)
    assert loaded.policy.n_basis == model.policy.n_basis
    for name in ("centers", "covariances", "weights"):
        np.testing.assert_array_equal(
            np.asarray(getattr(loaded.policy, name)), np.asarray(getattr(model.policy, name))
        )
    obs = np.random.default_rng(0).uniform(0, 1, size=(64, 2)).astype(np.float32)
    np.testing.assert_array_equal(loaded.policy.q_values(obs), model.policy.q_values(obs))
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    # the callback state round-trips, and learning continues from the loaded model
    cb2 = UnificationCallback(count_on="step")
    cb2.load(tmp_path / "unification.npz")
    assert cb2.S is not None and cb.S is not None
    np.testing.assert_array_equal(cb2.S, cb.S)
    assert (cb2.t, cb2.n_merges) == (cb.t, cb.n_merges)
    before = np.asarray(loaded.policy.weights).copy()
    loaded.learn(400, callback=cb2, reset_num_timesteps=False)
    assert loaded.num_timesteps > model.num_timesteps
    assert cb2.S.shape == (loaded.policy.n_basis,) * 2
    assert loaded.policy.n_basis < len(before) or not np.array_equal(
        before, np.asarray(loaded.policy.weights)
    )


def test_saved_zip_needs_no_cloudpickle_for_eq_data(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    model, _ = _merging_model(1, tmp_path)
    model.save(tmp_path / "eq.zip")
    with zipfile.ZipFile(tmp_path / "eq.zip") as archive:
        data = json.loads(archive.read("data"))
        names = archive.namelist()
    # nothing is pickled: the spaces, the learning rate and the policy class are JSON too
    pickled = {k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v}
    assert not pickled, pickled
    for key in ("temperature", "gamma", "policy_kwargs", "learning_rate"):
        assert key in data and key not in pickled
    assert data["policy_kwargs"]["width_scale"] == 1.2 and data["policy_kwargs"]["grid"] == [4, 4]
    assert "policy.pth" in names and "policy.optimizer.pth" not in names
    # the tensors load with weights_only=True
    with zipfile.ZipFile(tmp_path / "eq.zip") as archive, archive.open("policy.pth") as f:
        import io

        state = th.load(io.BytesIO(f.read()), weights_only=True)
    assert state["weights"].shape == (model.policy.n_basis, 5)

    # with cloudpickle made unusable, the model still loads when SB3's pickled entries are given
    import cloudpickle

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("cloudpickle.loads was called")

    monkeypatch.setattr(cloudpickle, "loads", refuse)
    env = make_walk(goal=0.6)
    custom = {
        "policy_class": model.policy_class,
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "lr_schedule": model.lr_schedule,
    }
    loaded = EQ.load(tmp_path / "eq.zip", custom_objects=custom)
    obs = np.random.default_rng(0).uniform(0, 1, size=(16, 2)).astype(np.float32)
    np.testing.assert_array_equal(loaded.policy.q_values(obs), model.policy.q_values(obs))


def test_policy_save_load_round_trip_after_merges(tmp_path: Path) -> None:
    model, _ = _merging_model(1, tmp_path)
    model.policy.save(str(tmp_path / "policy.pth"))
    loaded = type(model.policy).load(str(tmp_path / "policy.pth"))
    assert loaded.n_basis == model.policy.n_basis
    obs = np.random.default_rng(1).uniform(0, 1, size=(32, 2))
    np.testing.assert_array_equal(loaded.q_values(obs), model.policy.q_values(obs))


@pytest.mark.parametrize("share", [0.0, float("inf")])
def test_allocation_figures_are_written_and_closed(share: float, tmp_path: Path) -> None:
    import matplotlib.pyplot as plt
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    env = make_vec_env(lambda: make_walk(goal=0.6), n_envs=1, seed=0)
    model = EQ("RBFPolicy", env, policy_kwargs=dict(grid=(4, 4), width_scale=1.2), seed=0)
    model.set_logger(configure(str(tmp_path), ["tensorboard"]))
    cb = UnificationCallback(count_on="step", beta=0.1)
    cb.figure_time_share = share  # 0: only the first and the final figure; inf: one per merge
    open_before = len(plt.get_fignums())
    model.learn(1200, callback=cb)
    model.logger.close()
    assert cb.n_merges >= 5
    assert len(plt.get_fignums()) == open_before  # every figure was closed
    assert cb.n_figures == (2 if share == 0.0 else cb.n_merges + 2)
    assert cb.figure_seconds > 0
    acc = EventAccumulator(str(tmp_path), size_guidance={"images": 0})
    acc.Reload()
    assert len(acc.Images("eq/basis_allocation")) == cb.n_figures


# ------------------------------------------------------------- four Gaussians in 2-D, by hand
def _four_gaussians(normalize_output: bool = False, **callback: object) -> tuple[EQ, UnificationCallback]:
    """f0 at (0, 0), I; f1 at (1, 1), diag(4, 1); f2 at (4, 0), I; f3 at (4, 3), I.

    Weights are the same for every action (W_m(a) = m + 1), so that U(mu_n, .) is flat, every
    P(mu_n) is uniform and the K-L term of eq. 16 is 0: s_n(m) = exp(-b d_n^2(mu_m)).
    """
    env = gym.wrappers.TimeLimit(toy_envs.WalkEnv(), 10)
    env.observation_space = gym.spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float32)
    model = EQ(
        "RBFPolicy",
        env,
        policy_kwargs=dict(
            centers=[[0, 0], [1, 1], [4, 0], [4, 3]],
            covariances=[[1, 1], [4, 1], [1, 1], [1, 1]],
            normalize_output=normalize_output,
        ),
        seed=0,
    )
    model.policy.weights.copy_(th.tensor([[1.0] * 5, [2.0] * 5, [3.0] * 5, [4.0] * 5], dtype=th.float64))
    cb = UnificationCallback(a=1.0, b=0.5, beta=0.1, **callback)  # type: ignore[arg-type]
    model.set_logger(configure(None, []))
    cb.init_callback(model)
    cb.on_training_start({}, {})
    return model, cb


def _hand_s() -> np.ndarray:
    """s_n(m) = exp(-0.5 d_n^2(mu_m)) (eq. 16 with KL = 0), d_n^2 in n's metric (eq. 15)."""
    d2 = {  # worked out from the centres and variances in _four_gaussians' docstring
        (0, 1): 1 + 1, (1, 0): 1 / 4 + 1, (0, 2): 16, (2, 0): 16, (0, 3): 16 + 9, (3, 0): 16 + 9,
        (1, 2): 9 / 4 + 1, (2, 1): 9 + 1, (1, 3): 9 / 4 + 4, (3, 1): 9 + 4, (2, 3): 9, (3, 2): 9,
    }  # fmt: skip
    s = np.zeros((4, 4))
    for (n, m), d in d2.items():
        s[n, m] = math.exp(-0.5 * d)
    return s


@pytest.mark.parametrize("normalize_output", [False, True])
def test_four_gaussians_in_2d_merge_by_eqs_16_to_23(normalize_output: bool) -> None:
    model, cb = _four_gaussians(normalize_output, threshold=0.09, weight_rule="preserve")
    s = _hand_s()
    assert not cb.update()  # t = 1: S = 0.1 s (eq. 18); the largest, S_10 = 0.0535, is below 0.09
    np.testing.assert_allclose(cb.S, 0.1 * s, rtol=1e-12)
    assert cb.update()  # t = 2: S = 0.19 s; S_10 = 0.1017 > 0.09 > S_01 = 0.0699: n = 1, m = 0
    assert model.policy.n_basis == 3
    # eq. 20: D = d_1^2(mu_0) + d_0^2(mu_1) = 1.25 + 2 = 3.25
    # eq. 19: mu_new = (2 / 3.25) (1, 1) + (1.25 / 3.25) (0, 0) = (8/13, 8/13)
    # eq. 22: dx = mu_new - mu_1 = (-5/13, -5/13), on both axes
    # eq. 21: Sigma_new = diag(4, 1) + diag(dx^2) = diag(4 + 25/169, 1 + 25/169)
    mu_new = np.array([8 / 13, 8 / 13])
    sigma_new = np.diag([4 + 25 / 169, 1 + 25 / 169])
    centers, covs, w = (np.asarray(getattr(model.policy, k)) for k in ("centers", "covariances", "weights"))
    np.testing.assert_allclose(
        centers, [[4, 0], [4, 3], mu_new], rtol=1e-12
    )  # survivors first, then the new one
    np.testing.assert_allclose(covs, [np.eye(2), np.eye(2), sigma_new], rtol=1e-12, atol=1e-15)
    # eq. 23, value-preserving reading: W_1 B_1(mu_new) + W_0 B_0(mu_new), with
    # B_1(mu_new) = exp(-(25/169) (1/4 + 1) / 2) and B_0(mu_new) = exp(-(64/169) (1 + 1) / 2)
    b1, b0 = math.exp(-0.5 * (25 / 169) * 1.25), math.exp(-64 / 169)
    w_new = 2.0 * b1 + 1.0 * b0
    if normalize_output:  # the pair's weighted average at mu_new
        w_new /= b1 + b0
    np.testing.assert_allclose(w, [[3.0] * 5, [4.0] * 5, [w_new] * 5], rtol=1e-12)
    # S: the survivors keep theirs (S_23 = 0.19 s_2(3)), the new function starts at 0 (eq. 17)
    expected = np.zeros((3, 3))
    expected[0, 1], expected[1, 0] = 0.19 * s[2, 3], 0.19 * s[3, 2]
    np.testing.assert_allclose(cb.S, expected, rtol=1e-12)
    # t = 3 (threshold raised): the new function's rows are 0.1 s, the survivors' 0.271 s
    cb.threshold = 10.0
    cb.update()
    inv = np.diag(1 / np.diag(sigma_new))
    d_new_2 = (np.array([4, 0]) - mu_new) @ inv @ (np.array([4, 0]) - mu_new)  # d_new^2(mu_2)
    d_2_new = float(np.sum((mu_new - np.array([4, 0])) ** 2))  # d_2^2(mu_new), identity metric
    assert cb.S[2, 0] == pytest.approx(0.1 * math.exp(-0.5 * d_new_2), rel=1e-12)
    assert cb.S[0, 2] == pytest.approx(0.1 * math.exp(-0.5 * d_2_new), rel=1e-12)
    assert cb.S[0, 1] == pytest.approx(0.271 * s[2, 3], rel=1e-12)


def test_paper_weight_rule_adds_the_weights() -> None:
    model, cb = _four_gaussians(threshold=0.09, weight_rule="paper")
    cb.update()
    assert cb.update()
    np.testing.assert_array_equal(np.asarray(model.policy.weights)[-1], [3.0] * 5)  # eq. 23: W_1 + W_0


@pytest.mark.parametrize("min_basis", [2, 3])
def test_min_basis_is_the_floor(min_basis: int) -> None:
    model, cb = _four_gaussians(threshold=1e-9, min_basis=min_basis)
    for _ in range(20):
        cb.update()
    assert model.policy.n_basis == min_basis and cb.n_merges == 4 - min_basis


def test_the_callbacks_own_temperature_enters_the_kl_term() -> None:
    # two 1-D Gaussians (centres 0 and 1, variances 1 and 4), W_0 = (1, 0), W_1 = (0, 0):
    # U(mu_0) = (1, 0), U(mu_1) = (B_0(1), 0) = (e^-1/2, 0) (eq. 3)
    def s01(temperature: float) -> float:
        def p(u0: float) -> tuple[float, float]:  # eq. 27 with two actions
            z = math.exp(u0 / temperature)
            return z / (z + 1), 1 / (z + 1)

        p0, p1 = p(1.0), p(math.exp(-0.5))
        kl = sum(a * math.log(a / b) for a, b in zip(p0, p1, strict=True))  # eq. 14
        return math.exp(-1.0 * kl - 0.5 * 1.0)  # eq. 16, d_0^2(mu_1) = 1

    for temperature, expected in ((None, s01(0.1)), (0.5, s01(0.5))):
        model, cb = _two_gaussians()
        cb.temperature = temperature
        model.policy.weights.copy_(th.tensor([[1.0, 0.0], [0.0, 0.0]], dtype=th.float64))
        cb.threshold = 10.0
        cb.update()
        assert cb.S is not None
        assert cb.S[0, 1] == pytest.approx(0.1 * expected, rel=1e-12)
    assert s01(0.5) != pytest.approx(s01(0.1), rel=1e-3)  # the two temperatures are told apart


def test_the_callbacks_value_weight_enters_eq_16() -> None:
    # W_0 = (1, 1), W_1 = (0, 0): U(mu_0) = (1, 1), U(mu_1) = B_0(1) (1, 1) = e^-1/2 (1, 1) (eq. 3):
    # uniform distributions, K-L 0; V = (1, e^-1/2), sd(V) = (1 - e^-1/2) / 2, ((V_0 - V_1) / sd)^2 = 4
    model, cb = _two_gaussians()
    cb.value_weight = 0.25
    model.policy.weights.copy_(th.tensor([[1.0, 1.0], [0.0, 0.0]], dtype=th.float64))
    cb.threshold = 10.0
    cb.update()
    assert cb.S is not None
    expected = 0.1 * np.exp(-np.array([[0.0, 0.5 * 1.0 + 1.0], [0.5 * 0.25 + 1.0, 0.0]]))  # eqs. 16, 18
    np.fill_diagonal(expected, 0.0)
    np.testing.assert_allclose(cb.S, expected, rtol=1e-12)
    with pytest.raises(ValueError, match="value_weight"):
        UnificationCallback(value_weight=-1.0)


class StopAtBasis(BaseCallback):
    """Stops training once the basis is down to ``n`` functions."""

    def __init__(self, n: int) -> None:
        super().__init__()
        self.n = n

    def _on_step(self) -> bool:
        return self.model.policy.n_basis > self.n


def _ball_eq_settings() -> tuple[dict, dict, dict]:
    """EQ's, the policy's and the unification callback's arguments in the shipped ball_eq."""
    from eqsb3.config import algo_kwargs, load_config

    config = load_config("ball_eq")
    uni = {k: v for k, v in dataclasses.asdict(config.callbacks.unification).items() if v is not None}
    uni.pop("enabled")
    uni.pop("log_figure", None)
    grow = {k: v for k, v in dataclasses.asdict(config.callbacks.growth).items() if v is not None}
    if grow.pop("enabled"):
        uni["growth"] = grow
    return algo_kwargs(config), dict(config.algo.policy_kwargs), uni  # lin_<x>: an SB3 schedule


def _ball_eq_callback(uni: dict) -> UnificationCallback:
    """A fresh unification stage (with its own growth, if the config grows) from those arguments."""
    from eqsb3.growth import Growth

    growth = uni.get("growth")
    return UnificationCallback(**{**uni, "growth": None if growth is None else Growth(**growth)})


def test_ball_eq_save_load_and_resume_with_several_functions_left(tmp_path: Path) -> None:
    kwargs, policy_kwargs, uni = _ball_eq_settings()
    assert policy_kwargs["normalize_output"] and "gap_temperature" in uni  # the shipped settings
    env = make_vec_env("eqsb3/BallChase-v0", n_envs=1, seed=0)
    model = EQ("RBFPolicy", env, policy_kwargs=policy_kwargs, seed=0, **kwargs)
    cb = _ball_eq_callback(uni)
    model.learn(10**6, callback=[cb, StopAtBasis(7)])  # from the 5 x 2 grid: 3 merges or more
    assert 3 < model.policy.n_basis <= 7 and cb.n_merges >= 3
    model.save(tmp_path / "eq.zip")
    cb.save(tmp_path / "unification.npz")
    model.policy.save(str(tmp_path / "policy.pth"))

    loaded = EQ.load(tmp_path / "eq.zip", env=make_vec_env("eqsb3/BallChase-v0", n_envs=1, seed=0))
    cb2 = _ball_eq_callback(uni)
    cb2.load(tmp_path / "unification.npz")
    policy = type(model.policy).load(str(tmp_path / "policy.pth"))
    low, high = model.observation_space.low, model.observation_space.high
    obs = np.random.default_rng(0).uniform(low, high, size=(200, 2))
    for other in (loaded.policy, policy):
        np.testing.assert_array_equal(other.q_values(obs), model.policy.q_values(obs))
        np.testing.assert_array_equal(other.action_probabilities(obs), model.policy.action_probabilities(obs))
    assert loaded.policy.normalize_output and policy.normalize_output
    assert cb2.S is not None and cb.S is not None
    np.testing.assert_array_equal(cb2.S, cb.S)
    assert (cb2.t, cb2.n_merges) == (cb.t, cb.n_merges)

    # resume both from a reset env with the same seed: they must go on identically
    for m in (model, loaded):
        m._last_obs = None  # type: ignore[assignment]  # the next learn() resets the env
        m.set_random_seed(7)
    model.learn(6000, callback=cb, reset_num_timesteps=False)
    loaded.learn(6000, callback=cb2, reset_num_timesteps=False)
    assert loaded.num_timesteps == model.num_timesteps
    assert cb2.n_merges == cb.n_merges
    for name in ("centers", "covariances", "weights"):
        np.testing.assert_array_equal(
            np.asarray(getattr(loaded.policy, name)), np.asarray(getattr(model.policy, name))
        )
    np.testing.assert_array_equal(cb2.S, cb.S)
