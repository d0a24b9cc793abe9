"""The unification stage (eqs. 12-23) and saving/loading models whose basis changed."""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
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
