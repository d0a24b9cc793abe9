"""Every transition the env produced is learned exactly once, in order: across a callback's
stop and a continued ``learn``, a checkpoint and ``--resume``, a Ctrl-C and ``--resume``.

Each test records what the env actually did (``toy_envs.Recorder``) and replays it through
the hand-written tabular Q-learning of ``test_eq``; EQ with a rectangular basis must end
with the same table, to the bit.
"""

from __future__ import annotations

import json
import signal
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from test_eq import tabular_q_learning
from toy_envs import Recorder, make_walk

from eqsb3 import EQ
from eqsb3.config import check_config, load_config
from eqsb3.train import run

EDGES = [np.linspace(0.0, 1.0, 5)] * 2
ALPHA, GAMMA = 0.25, 0.99
#: every transition the registered test env made, in the order DummyVecEnv stepped them
LOG: list[tuple] = []
#: raise a SIGINT (as a Ctrl-C would) inside the env step that makes this many transitions
INTERRUPT_AT: list[int] = []


def walk(**kwargs: Any) -> gym.Env:
    """The walk with long steps and a near goal: many rewarded transitions."""
    return make_walk(max_steps=25, step=0.25, goal=0.5, **kwargs)


class InterruptingRecorder(Recorder):
    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        result = super().step(action)
        if INTERRUPT_AT and len(self.log) == INTERRUPT_AT[0]:
            signal.raise_signal(signal.SIGINT)  # arrives in the middle of a vectorized step
        return result


def make_recorded_walk(**kwargs: Any) -> gym.Env:
    return InterruptingRecorder(walk(**kwargs), LOG)


gym.register("eqsb3test/RecordedWalk-v0", entry_point=make_recorded_walk)


def q_of(log: list[tuple]) -> np.ndarray:
    return tabular_q_learning(log, EDGES, 5, alpha=ALPHA, gamma=GAMMA)


def episodes_in(log: list[tuple]) -> int:
    return sum(1 for t in log if t[4] or t[5])


def assert_many_rewards(log: list[tuple], q: np.ndarray) -> None:
    # the replay is only a check if many transitions carry a reward and many entries moved
    assert sum(1 for t in log if t[2] != 0) >= 20
    assert np.count_nonzero(q) >= 30


class StopAt(BaseCallback):
    """Returns False on the step that reaches ``at`` env steps."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        return self.num_timesteps < self.at


def tabular_eq(env: VecEnv) -> EQ:
    return EQ(
        "RBFPolicy",
        env,
        learning_rate=ALPHA,
        gamma=GAMMA,
        policy_kwargs=dict(basis="rectangular", grid=(4, 4)),
        seed=0,
    )


# ----------------------------------------------------------------------------- the API
@pytest.mark.parametrize("n_envs", [1, 4])
def test_stop_then_continue_learns_every_transition_once(n_envs: int) -> None:
    log: list[tuple] = []
    env = make_vec_env(lambda: Recorder(walk(), log), n_envs=n_envs, seed=3)
    model = tabular_eq(env)
    model.learn(10**6, callback=StopAt(403 * n_envs))  # stops mid-chunk (128-step rollouts)
    assert model.num_timesteps == len(log) == 403 * n_envs
    # the stopping step was learned, and the next action is taken where the env now is
    np.testing.assert_array_equal(np.asarray(model.policy.weights), q_of(log))
    model.learn(257 * n_envs, reset_num_timesteps=False, callback=StopAt(600 * n_envs))
    model.learn(300 * n_envs, reset_num_timesteps=False)
    assert model.num_timesteps == len(log) == 900 * n_envs
    # no reset in between: each continued learn() picked up the very next transition
    for i in range(n_envs, len(log)):
        previous = log[i - n_envs]
        if not (previous[4] or previous[5]):
            np.testing.assert_array_equal(log[i][0], previous[3])
    q = q_of(log)
    assert_many_rewards(log, q)
    np.testing.assert_array_equal(np.asarray(model.policy.weights), q)  # to the bit


class InPlaceObservations(VecEnvWrapper):
    """A VecEnv that returns one observation buffer, overwritten in place every step."""

    def reset(self) -> np.ndarray:
        self.buffer = np.array(self.venv.reset())
        return self.buffer

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        obs, rewards, dones, infos = self.venv.step_wait()
        self.buffer[...] = obs
        return self.buffer, rewards, dones, infos


@pytest.mark.parametrize("n_envs", [1, 3])
def test_an_observation_buffer_mutated_in_place(n_envs: int) -> None:
    log: list[tuple] = []
    env = make_vec_env(lambda: Recorder(walk(), log), n_envs=n_envs, seed=1)
    model = tabular_eq(InPlaceObservations(env))
    model.learn(1500 * n_envs)
    q = q_of(log)
    assert_many_rewards(log, q)
    np.testing.assert_array_equal(np.asarray(model.policy.weights), q)


# ----------------------------------------------------------------------------- the trainer
def trainer_config(tmp_path: Path, n_envs: int, steps: int, resume: str | None = None) -> Any:
    overrides = [
        "env.id=eqsb3test/RecordedWalk-v0",
        "env.kwargs={}",
        f"env.n_envs={n_envs}",
        "budget.n_episodes=null",
        f"budget.n_timesteps={steps}",
        "callbacks.evaluation.enabled=false",
        f"callbacks.checkpoint.save_freq={300 * n_envs}",
        "logging.tensorboard=false",
        "logging.progress_bar=false",
    ]
    config = load_config(None if resume else "ball_qlearning", overrides=overrides, resume=resume)
    config.name = "exact"
    return check_config(config)


def final_weights(run_dir: Path) -> np.ndarray:
    return np.asarray(EQ.load(run_dir / "model.zip").policy.weights)


@pytest.mark.parametrize("n_envs", [1, 4])
def test_checkpoint_then_resume_learns_every_transition_once(n_envs: int, tmp_path: Path) -> None:
    LOG.clear()
    first = run(trainer_config(tmp_path, n_envs, 1000 * n_envs), seed=0, log_dir=tmp_path / "a")
    assert first.status == "completed"
    log_first = list(LOG)
    checkpoints = sorted(
        (first.run_dir / "checkpoints").glob("model_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1])
    )
    checkpoint = checkpoints[1]  # mid-run: the run went on past it
    saved = json.loads(checkpoint.with_suffix(".json").read_text())
    k = saved["timesteps"]
    assert 300 * n_envs < k < 1000 * n_envs and k % n_envs == 0
    # the checkpoint holds exactly the first k transitions, and counts their trials
    np.testing.assert_array_equal(np.asarray(EQ.load(checkpoint).policy.weights), q_of(log_first[:k]))
    assert saved["trials"] == episodes_in(log_first[:k])

    LOG.clear()
    config = trainer_config(tmp_path, n_envs, 1500 * n_envs, resume=str(checkpoint))
    resumed = run(config, seed=0, log_dir=tmp_path / "b")
    assert resumed.status == "completed"
    replay = log_first[:k] + LOG
    assert resumed.timesteps == len(replay) == 1500 * n_envs
    assert resumed.trials == episodes_in(replay)  # the trial count continues exactly
    q = q_of(replay)
    assert_many_rewards(replay, q)
    np.testing.assert_array_equal(final_weights(resumed.run_dir), q)


@pytest.mark.parametrize("n_envs", [1, 4])
def test_ctrl_c_then_resume_learns_every_transition_once(n_envs: int, tmp_path: Path) -> None:
    LOG.clear()
    INTERRUPT_AT[:] = [700 * n_envs + max(n_envs - 1, 1)]  # within vector step 701 (not its last env)
    try:
        first = run(trainer_config(tmp_path, n_envs, 10**6), seed=0, log_dir=tmp_path / "a")
    finally:
        INTERRUPT_AT.clear()
    assert first.status == "interrupted"
    log_first = list(LOG)
    assert first.timesteps == len(log_first) == 701 * n_envs  # the interrupted step completed
    np.testing.assert_array_equal(final_weights(first.run_dir), q_of(log_first))
    status = json.loads((first.run_dir / "status.json").read_text())
    assert status["status"] == "interrupted" and status["trials"] == episodes_in(log_first)

    LOG.clear()
    resumed = run(
        trainer_config(tmp_path, n_envs, 1200 * n_envs, resume=str(first.run_dir / "model.zip")),
        seed=0,
        log_dir=tmp_path / "b",
    )
    assert resumed.status == "completed"
    replay = log_first + LOG
    assert resumed.timesteps == len(replay) == 1200 * n_envs
    assert resumed.trials == episodes_in(replay)
    q = q_of(replay)
    assert_many_rewards(replay, q)
    np.testing.assert_array_equal(final_weights(resumed.run_dir), q)


def test_resume_draws_fresh_placements_and_actions(tmp_path: Path) -> None:
    """With alpha = 0 the actions are the Boltzmann sampler's draws alone (U = 0 everywhere)
    and the placements the env's: a resumed run must not replay the run's first 200 steps."""
    LOG.clear()
    config = trainer_config(tmp_path, 1, 600)
    config.algo.kwargs["learning_rate"] = 0.0
    first = run(config, seed=0, log_dir=tmp_path / "a")
    start = list(LOG[:200])
    checkpoint = sorted((first.run_dir / "checkpoints").glob("model_*_steps.zip"))[0]

    def resumed_steps(log_dir: Path) -> list[tuple]:
        LOG.clear()
        result = run(trainer_config(tmp_path, 1, 800, resume=str(checkpoint)), seed=0, log_dir=log_dir)
        assert result.status == "completed"
        return list(LOG[:200])

    after = resumed_steps(tmp_path / "b")
    actions = np.array([t[1] for t in start]), np.array([t[1] for t in after])
    assert np.mean(actions[0] == actions[1]) < 0.5  # 1/5 by chance; 1 if the draws restarted
    assert not np.array_equal(start[0][0], after[0][0])  # the first placement differs
    placements = [t[3] for t in start if t[4] or t[5]], [t[3] for t in after if t[4] or t[5]]
    assert len(placements[0]) >= 3 and len(placements[1]) >= 3
    # the same checkpoint resumed twice draws the same fresh streams
    again = resumed_steps(tmp_path / "c")
    assert [t[1] for t in again] == [t[1] for t in after]
    np.testing.assert_array_equal(np.array([t[0] for t in again]), np.array([t[0] for t in after]))
