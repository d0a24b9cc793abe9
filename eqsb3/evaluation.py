"""The paper's evaluation protocol: average steps to the goal after N trials (section 3).

:func:`evaluate` runs ``n_episodes`` episodes (random placements) of an evaluation env
seeded with ``seed``, through SB3's :func:`~stable_baselines3.common.evaluation.evaluate_policy`,
by one *action rule*: ``greedy`` (``deterministic=True``, as SB3's ``EvalCallback``) or
``stochastic`` (``deterministic=False``: EQ's Boltzmann rule, eq. 27, DQN's epsilon-greedy,
a draw from PPO's policy), its draws seeded and the generators restored afterwards, so an
evaluation never changes the course of training. **Steps to the goal** of an episode is its
length when it succeeded (``info["is_success"]``) and the env's time limit when it failed,
so an early failure never looks faster than a late success; without ``is_success`` it is
the length and the success rate is NaN. Every evaluation sees the same placements (paired
comparisons). :func:`evaluate_conditions` is the robustness test: the training env and
variants of it. The callbacks running this during training are in :mod:`eqsb3.callbacks`.
"""

from __future__ import annotations

import json
import math
import random
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecEnv

from eqsb3.io import read_csv

Rule = Literal["greedy", "stochastic"]
RULES: tuple[str, ...] = ("greedy", "stochastic")
CSV_FIELDS: tuple[str, ...] = (
    "trials", "timesteps", "rule", "n_episodes", "mean_steps_to_goal", "std_steps_to_goal", "success_rate",
    "mean_reward", "std_reward", "mean_episode_length",
)  # fmt: skip
ROBUSTNESS_FIELDS: tuple[str, ...] = ("condition", "env_kwargs", *CSV_FIELDS)


@dataclass(frozen=True)
class EvaluationResult:
    """One evaluation per episode: length, undiscounted return, ``info["is_success"]`` at its end
    (None when the env does not report it); and the env's time limit (None if it has none)."""

    rule: str
    episode_lengths: np.ndarray
    episode_rewards: np.ndarray
    successes: np.ndarray | None
    time_limit: int | None

    @property
    def n_episodes(self) -> int:
        return len(self.episode_lengths)

    @property
    def steps_to_goal(self) -> np.ndarray:
        """Per episode: the length of a success, the time limit for a failure."""
        lengths = self.episode_lengths.astype(np.float64)
        if self.successes is None or self.time_limit is None:
            return lengths
        return np.where(self.successes, lengths, float(self.time_limit))

    @property
    def mean_steps_to_goal(self) -> float:
        return float(np.mean(self.steps_to_goal))

    @property
    def std_steps_to_goal(self) -> float:
        return float(np.std(self.steps_to_goal))

    @property
    def success_rate(self) -> float:
        """Fraction of successful episodes (NaN when the env reports no success)."""
        return math.nan if self.successes is None else float(np.mean(self.successes))

    @property
    def mean_reward(self) -> float:
        """Mean undiscounted return."""
        return float(np.mean(self.episode_rewards))

    @property
    def std_reward(self) -> float:
        return float(np.std(self.episode_rewards))

    @property
    def mean_episode_length(self) -> float:
        return float(np.mean(self.episode_lengths))

    def row(self, trials: int | None, timesteps: int) -> dict[str, Any]:
        """One ``evaluations.csv`` row (:data:`CSV_FIELDS`)."""
        head = {"trials": "" if trials is None else trials, "timesteps": timesteps}
        return head | {k: getattr(self, k) for k in CSV_FIELDS[2:]}


class FunctionPolicy:
    """Adapt a function ``obs -> action`` (e.g. :func:`eqsb3_envs.scripted.ball_scripted_policy`)
    to SB3's ``predict``, so a hand-written policy is measured by the same protocol.
    """

    def __init__(self, fn: Any) -> None:
        self.fn = fn

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Actions for a batch of observations (SB3's ``PolicyPredictor`` protocol)."""
        return np.array([self.fn(obs) for obs in observation]), None


def time_limit_of(env: VecEnv) -> int | None:
    """The time limit (``spec.max_episode_steps``) of a vectorized env's first copy."""
    return getattr(env.get_attr("spec", indices=0)[0], "max_episode_steps", None)


@contextmanager
def seeded_rngs(seed: int, model: Any = None) -> Iterator[None]:
    """Seed every generator an action draw may use and restore them on exit: Python's, NumPy's
    and torch's global ones, ``model.action_space`` (DQN's random actions) and a ``policy.rng``
    NumPy Generator (EQ's Boltzmann draws, eq. 27), swapped for a fresh seeded one."""
    py_state, np_state, torch_state = random.getstate(), np.random.get_state(), torch.get_rng_state()
    space = getattr(model, "action_space", None)
    space_state = space.np_random.bit_generator.state if isinstance(space, gym.spaces.Space) else None
    policy = getattr(model, "policy", model)
    policy_rng = getattr(policy, "rng", None)
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    if space_state is not None:
        space.seed(seed)
    if isinstance(policy_rng, np.random.Generator):
        policy.rng = np.random.default_rng(seed)
    try:
        yield
    finally:
        random.setstate(py_state)
        np.random.set_state(np_state)
        torch.set_rng_state(torch_state)
        if space_state is not None:
            space.np_random.bit_generator.state = space_state
        if isinstance(policy_rng, np.random.Generator):
            policy.rng = policy_rng


def evaluate(
    model: BaseAlgorithm | Any,
    env: VecEnv,
    n_episodes: int = 100,
    rule: Rule = "greedy",
    seed: int | None = 0,
) -> EvaluationResult:
    """Evaluate anything with SB3's ``predict`` by the paper's protocol (the module docstring) in a
    Monitor-wrapped VecEnv (``make_vec_env``); ``seed`` reseeds the env and the draws, None continues them."""
    if rule not in RULES:
        raise ValueError(f"rule must be one of {RULES}, got {rule!r}")
    flags: list[Any] = []  # info["is_success"] at each episode's end

    def on_step(locals_: dict[str, Any], _globals: dict[str, Any]) -> None:
        if locals_["done"]:
            flags.append(locals_["info"].get("is_success"))

    with nullcontext() if seed is None else seeded_rngs(seed, model):
        if seed is not None:
            env.seed(seed)
        rewards, lengths = evaluate_policy(
            model, env, n_eval_episodes=n_episodes, deterministic=rule == "greedy",
            return_episode_rewards=True, callback=on_step,
        )  # fmt: skip
    successes = np.asarray([bool(f) for f in flags]) if any(f is not None for f in flags) else None
    lengths, rewards = np.asarray(lengths, dtype=np.int64), np.asarray(rewards, dtype=np.float64)
    return EvaluationResult(rule, lengths, rewards, successes, time_limit_of(env))


def read_evaluations(path: str | Path) -> list[dict[str, Any]]:
    """Read an ``evaluations.csv`` back, with numbers parsed (``[]`` when it is missing)."""
    rows: list[dict[str, Any]] = list(read_csv(Path(path)))
    for row in rows:
        row["trials"] = int(row["trials"]) if row["trials"] else None
        row.update({key: int(row[key]) for key in ("timesteps", "n_episodes")})
        row.update({key: float(row[key] or "nan") for key in CSV_FIELDS[4:]})  # "": NaN (no success info)
    return rows


def evaluate_conditions(
    model: BaseAlgorithm | Any,
    env_id: str,
    env_kwargs: dict[str, Any],
    conditions: dict[str, dict[str, Any]],
    n_episodes: int = 100,
    rules: Sequence[Rule] = ("greedy", "stochastic"),
    seed: int = 0,
    n_envs: int = 1,
    trials: int | None = None,
    timesteps: int = 0,
) -> list[dict[str, Any]]:
    """:func:`evaluate` by each rule in the nominal env and in each condition (the robustness test).

    ``conditions``: name -> kwargs on top of ``env_kwargs``; the same placements (``seed``) in
    each. Returns rows with the keys of :data:`ROBUSTNESS_FIELDS`, ``nominal`` first.
    """
    rows = []
    for name, kwargs in {"nominal": {}, **conditions}.items():
        env = make_vec_env(env_id, n_envs, seed, env_kwargs={**env_kwargs, **kwargs})
        try:
            for rule in rules:
                row = evaluate(model, env, n_episodes, rule, seed).row(trials, timesteps)
                rows.append({"condition": name, "env_kwargs": json.dumps(kwargs), **row})
        finally:
            env.close()
    return rows
