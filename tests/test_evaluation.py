"""The paper's evaluation protocol and the trial-based callbacks."""

from __future__ import annotations

import json
import math
import random
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.env_util import make_vec_env

from eqsb3 import EQ
from eqsb3.callbacks import StopTrainingOnMaxTrials, TrialCounter, TrialEvalCallback
from eqsb3.evaluation import (
    CSV_FIELDS,
    EvaluationResult,
    FunctionPolicy,
    evaluate,
    read_evaluations,
    seeded_rngs,
)

LIMIT = 10


class ReachEnv(gym.Env[np.ndarray, int]):
    """Action 1 from step ``need`` on gets the goal (reward 1, success); action 0 at step
    ``fail_at`` ends the episode as a failure; the time limit is ``LIMIT`` steps."""

    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012

    def __init__(self, need: int = 3, fail_at: int | None = None, report_success: bool = True) -> None:
        self.observation_space = spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Discrete(2)
        self.need, self.fail_at, self.report_success = need, fail_at, report_success
        self.t = 0

    def _obs(self) -> np.ndarray:
        return np.array([min(self.t / LIMIT, 1.0), self.np_random.uniform()], dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.t += 1
        success = action == 1 and self.t >= self.need
        failure = action == 0 and self.fail_at is not None and self.t >= self.fail_at
        info = {"is_success": success} if self.report_success else {}
        return self._obs(), float(success), success or failure, False, info


for _id, _kwargs in {
    "test/Reach-v0": {},
    "test/ReachFail-v0": {"fail_at": 2},
    "test/ReachNoInfo-v0": {"report_success": False},
}.items():
    if _id not in gym.registry:
        gym.register(_id, entry_point=ReachEnv, max_episode_steps=LIMIT, kwargs=_kwargs)


def constant(action: int) -> FunctionPolicy:
    return FunctionPolicy(lambda obs: action)


# ----------------------------------------------------------------------------- steps to the goal
def test_success_counts_its_length_and_failure_the_time_limit() -> None:
    env = make_vec_env("test/Reach-v0", n_envs=2, seed=0)
    good = evaluate(constant(1), env, n_episodes=6, rule="greedy", seed=0)
    assert good.n_episodes == 6
    assert good.mean_steps_to_goal == 3.0 and good.success_rate == 1.0 and good.mean_reward == 1.0
    bad = evaluate(constant(0), env, n_episodes=6, rule="greedy", seed=0)
    assert bad.mean_steps_to_goal == LIMIT and bad.success_rate == 0.0
    assert bad.time_limit == LIMIT


def test_an_early_failure_counts_as_the_time_limit() -> None:
    env = make_vec_env("test/ReachFail-v0", seed=0)
    result = evaluate(constant(0), env, n_episodes=3, seed=0)
    assert list(result.episode_lengths) == [2, 2, 2]
    assert list(result.steps_to_goal) == [LIMIT] * 3
    assert result.std_steps_to_goal == 0.0


def test_without_is_success_steps_are_lengths_and_success_is_nan() -> None:
    env = make_vec_env("test/ReachNoInfo-v0", seed=0)
    result = evaluate(constant(1), env, n_episodes=3, seed=0)
    assert result.successes is None
    assert math.isnan(result.success_rate)
    assert result.mean_steps_to_goal == 3.0


def test_result_row_has_the_csv_fields() -> None:
    result = EvaluationResult(
        "greedy", np.array([3, 10]), np.array([1.0, 0.0]), np.array([True, False]), LIMIT
    )
    row = result.row(trials=7, timesteps=99)
    assert tuple(row) == CSV_FIELDS
    assert row["mean_steps_to_goal"] == 6.5 and row["success_rate"] == 0.5 and row["trials"] == 7


def test_scripted_ball_policy_through_the_protocol() -> None:
    from eqsb3_envs.scripted import ball_scripted_policy

    env = make_vec_env("eqsb3/BallChase-v0", n_envs=4, seed=1)
    result = evaluate(FunctionPolicy(ball_scripted_policy), env, n_episodes=20, seed=1)
    assert result.success_rate > 0.9
    assert result.mean_steps_to_goal < 100


def test_rule_must_be_known() -> None:
    with pytest.raises(ValueError, match="rule"):
        evaluate(constant(1), make_vec_env("test/Reach-v0"), 1, rule="boltzmann")  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- seeding
class CoinModel:
    """Acts by a coin from NumPy's global generator when stochastic, 1 when greedy."""

    def predict(
        self, obs: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ):
        if deterministic:
            return np.ones(len(obs), dtype=np.int64), None
        return (np.random.random(len(obs)) < 0.3).astype(np.int64), None


def test_same_seed_same_placements_and_draws() -> None:
    env = make_vec_env("test/Reach-v0", n_envs=2, seed=5)
    first = evaluate(CoinModel(), env, n_episodes=8, rule="stochastic", seed=5)
    np.random.random(17)  # disturb the global stream in between
    second = evaluate(CoinModel(), env, n_episodes=8, rule="stochastic", seed=5)
    assert list(first.episode_lengths) == list(second.episode_lengths)
    other = evaluate(CoinModel(), env, n_episodes=8, rule="stochastic", seed=6)
    assert list(other.episode_lengths) != list(first.episode_lengths)


def test_evaluation_leaves_every_generator_as_it_was() -> None:
    model = EQ(
        "RBFPolicy",
        make_vec_env("test/Reach-v0"),
        policy_kwargs=dict(basis="rectangular", grid=[2, 2]),
        seed=0,
    )
    rng = model.policy.rng
    rng_state = rng.bit_generator.state
    space_state = model.action_space.np_random.bit_generator.state
    np_state, py_state, torch_state = np.random.get_state(), random.getstate(), torch.get_rng_state()
    for rule in ("greedy", "stochastic"):
        evaluate(model, make_vec_env("test/Reach-v0", seed=3), n_episodes=4, rule=rule, seed=3)
    assert model.policy.rng is rng and rng.bit_generator.state == rng_state
    assert model.action_space.np_random.bit_generator.state == space_state
    assert np.array_equal(np.random.get_state()[1], np_state[1])
    assert random.getstate() == py_state
    assert torch.equal(torch.get_rng_state(), torch_state)


def test_seeded_rngs_seeds_the_policy_generator() -> None:
    class Holder:
        rng = np.random.default_rng(0)

    holder = Holder()
    with seeded_rngs(7, holder):
        a = holder.rng.random()
    with seeded_rngs(7, holder):
        b = holder.rng.random()
    assert a == b == np.random.default_rng(7).random()


# ----------------------------------------------------------------------------- callbacks
def eq_model(n_envs: int = 1, seed: int = 0) -> EQ:
    env = make_vec_env("test/Reach-v0", n_envs=n_envs, seed=seed)
    return EQ("RBFPolicy", env, policy_kwargs=dict(basis="rectangular", grid=[2, 2]), seed=seed)


def test_trial_evaluations_run_one_step_after_the_trial_ends(tmp_path: Path) -> None:
    model = eq_model()
    csv_path = tmp_path / "evaluations.csv"
    evaluation = TrialEvalCallback(
        make_vec_env("test/Reach-v0", seed=9), at_trials=[2, 4], n_eval_episodes=3, seed=9, csv_path=csv_path
    )
    counter = TrialCounter()
    model.learn(10_000, callback=CallbackList([counter, evaluation, StopTrainingOnMaxTrials(5)]))
    lengths = np.cumsum(model.env.envs[0].get_episode_lengths())  # type: ignore[attr-defined]
    rows = read_evaluations(csv_path)
    assert [(r["trials"], r["rule"]) for r in rows] == [
        (2, "greedy"),
        (2, "stochastic"),
        (4, "greedy"),
        (4, "stochastic"),
        (5, "greedy"),  # the final evaluation, when training stops
        (5, "stochastic"),
    ]
    assert [r["timesteps"] for r in rows[::2]] == [lengths[1] + 1, lengths[3] + 1, lengths[4] + 1]
    assert model.num_timesteps == lengths[4] + 1  # stopped one step after the 5th trial
    assert counter.n_trials == 5
    assert all(r["n_episodes"] == 3 for r in rows)


def test_every_steps_and_no_final(tmp_path: Path) -> None:
    model = eq_model()
    evaluation = TrialEvalCallback(
        make_vec_env("test/Reach-v0"),
        at_trials=None,
        every_steps=7,
        n_eval_episodes=2,
        rules=["greedy"],
        final=False,
    )
    model.learn(30, callback=evaluation)
    assert [row["timesteps"] for row in evaluation.history] == [7, 14, 21, 28]


def test_trials_are_summed_over_envs() -> None:
    model = eq_model(n_envs=3)
    stop = StopTrainingOnMaxTrials(7)
    model.learn(10_000, callback=stop)
    monitors = model.env.envs  # type: ignore[attr-defined]
    assert stop.n_trials >= 7
    assert sum(len(m.get_episode_lengths()) for m in monitors) == stop.n_trials
    assert stop.n_trials < 7 + 3 + 3  # at most one vector step past the budget, plus the late stop


def test_evaluating_does_not_change_training() -> None:
    def train(with_eval: bool) -> np.ndarray:
        env = make_vec_env("eqsb3/BallChase-v0", seed=0, env_kwargs={"max_episode_steps": 30})
        model = EQ("RBFPolicy", env, policy_kwargs=dict(basis="gaussian", grid=[4, 4]), seed=0)
        callbacks = [StopTrainingOnMaxTrials(8)]
        if with_eval:
            eval_env = make_vec_env("eqsb3/BallChase-v0", 2, 1, env_kwargs={"max_episode_steps": 30})
            callbacks.insert(0, TrialEvalCallback(eval_env, at_trials=[2, 4, 6], n_eval_episodes=4))
        model.learn(10_000, callback=CallbackList(callbacks))
        return model.policy.w_np.copy()

    assert np.array_equal(train(False), train(True))


def test_conditions_are_the_protocol_in_the_changed_envs() -> None:
    from eqsb3.evaluation import ROBUSTNESS_FIELDS, evaluate_conditions
    from eqsb3_envs.scripted import ball_scripted_policy

    policy = FunctionPolicy(ball_scripted_policy)
    conditions = {"wide": {"fov_deg": 120.0}, "fast": {"linear_speed": 0.2}}
    rows = evaluate_conditions(policy, "eqsb3/BallChase-v0", {"sensor_noise": 0.05}, conditions, 30, seed=7)
    assert [(r["condition"], r["rule"]) for r in rows] == [
        (c, rule) for c in ("nominal", "wide", "fast") for rule in ("greedy", "stochastic")
    ]
    assert all(set(r) == set(ROBUSTNESS_FIELDS) for r in rows)
    for name, extra in (("nominal", {}), *conditions.items()):
        env = make_vec_env("eqsb3/BallChase-v0", seed=7, env_kwargs={"sensor_noise": 0.05, **extra})
        expected = evaluate(policy, env, 30, "greedy", seed=7)  # the same protocol, by hand
        (row,) = [r for r in rows if r["condition"] == name and r["rule"] == "greedy"]
        assert row["mean_steps_to_goal"] == expected.mean_steps_to_goal
        assert json.loads(row["env_kwargs"]) == extra
    steps = {r["condition"]: r["mean_steps_to_goal"] for r in rows if r["rule"] == "greedy"}
    assert steps["fast"] < steps["nominal"]  # a faster robot gets there in fewer steps
