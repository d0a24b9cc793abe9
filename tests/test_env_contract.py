"""The contract every env eqsb3 ships keeps, written once and run for each (add a case to add an env).

Registration with its time limit and spaces, Gymnasium's and SB3's env checkers, determinism
under a seed (across resets without one), observations always in the space, one-line
``ValueError``/``RuntimeError`` for bad actions, a step before reset, unknown reset options
and an unknown render mode. What is particular to a task is in its own test file.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import eqsb3_envs  # noqa: F401  (registers the env ids)


def ball_invariant(env: gym.Env, obs: np.ndarray, info: dict[str, Any]) -> None:
    assert np.all(np.abs(env.unwrapped.robot_pos) <= env.unwrapped.field_size / 2)  # never leaves the field


def goalie_invariant(env: gym.Env, obs: np.ndarray, info: dict[str, Any]) -> None:
    assert 0.0 <= obs[0] < 360.0 and 0.0 <= info["angle_deg"] < 360.0  # an angle, never 360


@dataclass(frozen=True)
class Case:
    """One shipped env: its id, entry point, spaces, sensor-noise levels to exercise, and a
    task-specific invariant checked on every step of random rollouts."""

    id: str
    entry_point: str
    observation_space: gym.Space
    noises: tuple[float, ...]
    invariant: Callable[[gym.Env, np.ndarray, dict[str, Any]], None]
    checker_kwargs: tuple[dict[str, Any], ...] = field(default=({}, {"render_mode": "rgb_array"}))


CASES = [
    Case(
        "eqsb3/BallChase-v0",
        "eqsb3_envs.ball:BallChaseEnv",
        gym.spaces.Box(-1.0, 1.0, (2,), np.float32),
        (0.0, 0.05, 0.5, 3.0),
        ball_invariant,
        ({}, {"sensor_noise": 0.2}, {"render_mode": "rgb_array"}, {"fov_deg": 360}),
    ),
    Case(
        "eqsb3/Goalie-v0",
        "eqsb3_envs.goalie:GoalieEnv",
        gym.spaces.Box(0.0, 360.0, (1,), np.float32),
        (0.0, 1.0, 20.0, 400.0),
        goalie_invariant,
        ({}, {"sensor_noise": 10.0}, {"render_mode": "rgb_array"}),
    ),
]
IDS = [c.id.split("/")[1] for c in CASES]
CHECKER_CASES = [(c, kw) for c in CASES for kw in c.checker_kwargs]


def assert_same_info(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_registered_with_time_limit_and_spaces(case: Case) -> None:
    env = gym.make(case.id)
    assert env.spec is not None and env.spec.entry_point == case.entry_point
    assert env.spec.max_episode_steps == 200
    module, name = case.entry_point.split(":")
    assert type(env.unwrapped).__name__ == name and type(env.unwrapped).__module__ == module
    assert env.observation_space == case.observation_space
    assert env.action_space == gym.spaces.Discrete(5)
    env.close()


@pytest.mark.parametrize(("case", "kwargs"), CHECKER_CASES, ids=[f"{c.id}-{kw}" for c, kw in CHECKER_CASES])
def test_env_checkers_pass_without_warnings(case: Case, kwargs: dict[str, Any]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(case.id, **kwargs)
        gym_check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)
        env.close()


@pytest.mark.parametrize("case", CASES, ids=IDS)
@pytest.mark.parametrize("noisy", [False, True])
def test_same_seed_same_trajectory(case: Case, noisy: bool) -> None:
    noise = case.noises[1] if noisy else 0.0
    env_a, env_b = gym.make(case.id, sensor_noise=noise), gym.make(case.id, sensor_noise=noise)
    actions = np.random.default_rng(123).integers(0, 5, size=600)
    obs_a, info_a = env_a.reset(seed=7)
    obs_b, info_b = env_b.reset(seed=7)
    n_episodes = 1
    for action in actions:
        np.testing.assert_array_equal(obs_a, obs_b)
        assert_same_info(info_a, info_b)
        obs_a, rew_a, term_a, trunc_a, info_a = env_a.step(int(action))
        obs_b, rew_b, term_b, trunc_b, info_b = env_b.step(int(action))
        assert (rew_a, term_a, trunc_a) == (rew_b, term_b, trunc_b)
        if term_a or trunc_a:
            obs_a, info_a = env_a.reset()
            obs_b, info_b = env_b.reset()
            n_episodes += 1
    assert n_episodes >= 3  # the sequence spans resets without a seed too


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_different_seeds_differ(case: Case) -> None:
    env = gym.make(case.id)
    starts = [env.reset(seed=seed) for seed in range(3)]
    for (obs_a, info_a), (obs_b, info_b) in itertools.pairwise(starts):
        same_info = all(np.array_equal(info_a[k], info_b[k]) for k in info_a)
        assert not (np.array_equal(obs_a, obs_b) and same_info)


@pytest.mark.parametrize("case", CASES, ids=IDS)
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), which=st.integers(0, 3))
def test_observations_always_in_space(case: Case, seed: int, which: int) -> None:
    env = gym.make(case.id, sensor_noise=case.noises[which])
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    for _ in range(1200):
        assert env.observation_space.contains(obs), obs
        assert obs.dtype == np.float32
        case.invariant(env, obs, info)
        obs, _, terminated, truncated, info = env.step(int(rng.integers(5)))
        if terminated or truncated:
            obs, info = env.reset()


@pytest.mark.parametrize("case", CASES, ids=IDS)
@pytest.mark.parametrize("action", [5, -1, 2.0, "2", None, np.array([1, 2])], ids=repr)
def test_invalid_actions_are_refused(case: Case, action: Any) -> None:
    for env in (gym.make(case.id).unwrapped, gym.make(case.id)):
        env.reset(seed=0)
        with pytest.raises(ValueError, match="invalid action"):
            env.step(action)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_numpy_integer_actions_are_accepted(case: Case) -> None:
    env = gym.make(case.id).unwrapped
    env.reset(seed=0)
    env.step(np.int64(2))
    env.step(np.array(3))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_step_before_reset(case: Case) -> None:
    with pytest.raises(RuntimeError, match="reset"):
        gym.make(case.id).unwrapped.step(2)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_unknown_reset_options_and_render_mode(case: Case) -> None:
    with pytest.raises(ValueError, match="unknown reset options"):
        gym.make(case.id).unwrapped.reset(seed=0, options={"no_such_option": 1})
    with warnings.catch_warnings(), pytest.raises(ValueError, match="render_mode must be"):
        warnings.simplefilter("ignore")  # gym.make warns about an unknown render_mode first
        gym.make(case.id, render_mode="ascii")
