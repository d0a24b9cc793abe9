"""The paper's claims, re-measured on 10 seeds by the trainer (long experiments: marked ``slow``,
skipped by default; ``python -m pytest -m slow`` runs them, about a minute on 2 cores).

What they compare against is the paper, not this code's output: its Fig. 2 basis counts for the
paper's readings on the ball task, and on the goalie (section 4, Fig. 7) a final basis of 4 +- 1
functions whose greedy actions run from the left actions to the right ones, with a save rate at
least Q-learning's (run here too, on the same shots).
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from eqsb3.config import check_config, load_config
from eqsb3.eq import EQ
from eqsb3.paper_report import basis_at, read_basis, runs_across
from eqsb3.train import RunResult, run

pytestmark = pytest.mark.slow
SEEDS = range(10)
QUIET = ("logging.tensorboard=false", "logging.progress_bar=false", "callbacks.checkpoint.enabled=false")


def train(name: str, log_dir: Path, *overrides: str) -> list[RunResult]:
    """One run per seed of a shipped config, with the overrides."""
    config = check_config(load_config(name, overrides=[*QUIET, *overrides]))
    return [run(config, seed, log_dir) for seed in SEEDS]


def test_the_paper_readings_merge_the_ball_basis_as_fig_2(tmp_path: Path) -> None:
    fig2 = {50: 4.2, 100: 2.8, 200: 2.5}  # mean basis functions after N trials, read off Fig. 2
    runs = train("ball_eq_paper", tmp_path, "callbacks.evaluation.enabled=false", "logging.log_interval=1")
    counts = {t: [basis_at(read_basis(r.run_dir), t, 16) for r in runs] for t in fig2}
    for trials, paper in fig2.items():
        assert abs(np.mean(counts[trials]) - paper) <= 1.0, (trials, counts[trials])


def test_the_goalie_saves_as_q_learning_does_with_fig_7_allocations(tmp_path: Path) -> None:
    protocol = ("callbacks.evaluation.at_trials=[300]", "callbacks.evaluation.n_episodes=200")
    protocol += ("callbacks.evaluation.rules=[greedy]", "budget.n_episodes=300")
    eq = train("goalie_eq", tmp_path, *protocol)
    q = train("goalie_qlearning", tmp_path, *protocol)
    saves = [[r.evaluations["greedy"].success_rate for r in runs] for runs in (eq, q)]
    assert np.mean(saves[0]) >= np.mean(saves[1]), saves
    sides = {"left fast": -1, "left slow": -1, "stop": 0, "right slow": 1, "right fast": 1}
    names = gym.make("eqsb3/Goalie-v0").metadata["action_names"]
    across = 0
    for r in eq:
        policy = EQ.load(r.run_dir / "model.zip").policy
        greedy = policy.q_values(policy.mu_np).argmax(axis=1)[np.argsort(policy.mu_np[:, 0])]
        across += runs_across([names[a] for a in greedy], sides, (3, 5))
    assert across >= 8, across
