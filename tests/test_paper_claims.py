"""The paper's claims, re-measured on the paper sweeps' 10 seeds by the trainer (long experiments:
marked ``slow``, skipped by default; ``python -m pytest -m slow`` runs them, about a minute).

The ball test compares against the paper's numbers (Fig. 2's basis counts for the paper's
readings). The goalie test checks the paper's Fig. 7 (a final basis of 4 +- 1 functions whose
greedy actions run from the left actions to the right ones, read as ``paper_goalie.yaml``'s
``report.paper.sides`` says) and issue 10's bar for the shipped config: a save rate at least
tabular Q-learning's (the project's baseline, run here on the same shots; the paper has no
Q-learning goalie). The third checks issue 10's bars for the shipped ball config against the
scripted policy on the same placements.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from eqsb3.config import Config, check_config, load_config
from eqsb3.eq import EQ
from eqsb3.evaluation import FunctionPolicy, evaluate_conditions
from eqsb3.paper_report import basis_at, read_basis, runs_across
from eqsb3.sweep import load_sweep
from eqsb3.train import RunResult, run

pytestmark = pytest.mark.slow
QUIET = ("logging.tensorboard=false", "logging.progress_bar=false", "callbacks.checkpoint.enabled=false")


def train(name: str, sweep: str, log_dir: Path, *overrides: str) -> tuple[Config, list[RunResult]]:
    """A shipped config with the overrides, one run per seed of the paper sweep ``sweep``."""
    config = check_config(load_config(name, overrides=[*QUIET, *overrides]))
    return config, [run(config, seed, log_dir) for seed in load_sweep(sweep).spec.seeds]


def test_the_paper_readings_merge_the_ball_basis_as_fig_2(tmp_path: Path) -> None:
    fig2 = {50: 4.2, 100: 2.8, 200: 2.5}  # mean basis functions after N trials, read off Fig. 2
    off = ("callbacks.evaluation.enabled=false", "logging.log_interval=1")  # a count per trial
    config, runs = train("ball_eq_paper", "paper_ball", tmp_path, *off)
    initial = int(np.prod(config.algo.policy_kwargs["grid"]))
    counts = {t: [basis_at(read_basis(r.run_dir), t, initial) for r in runs] for t in fig2}
    for trials, paper in fig2.items():
        assert abs(np.mean(counts[trials]) - paper) <= 1.0, (trials, counts[trials])


def test_the_goalie_saves_as_q_learning_does_with_fig_7_allocations(tmp_path: Path) -> None:
    protocol = ("callbacks.evaluation.at_trials=[300]", "callbacks.evaluation.n_episodes=200")
    protocol += ("callbacks.evaluation.rules=[greedy]", "budget.n_episodes=300")
    config, eq = train("goalie_eq", "paper_goalie", tmp_path, *protocol)
    _, q = train("goalie_qlearning", "paper_goalie", tmp_path, *protocol)
    saves = [[r.evaluations["greedy"].success_rate for r in runs] for runs in (eq, q)]
    assert np.mean(saves[0]) >= np.mean(saves[1]), saves
    fig7 = load_sweep("paper_goalie").spec.report.paper
    assert fig7 is not None
    env = gym.make(config.env.id)
    names, _ = env.metadata["action_names"], env.close()
    across = 0
    for r in eq:
        policy = EQ.load(r.run_dir / "model.zip").policy
        greedy = policy.q_values(policy.mu_np).argmax(axis=1)[np.argsort(policy.mu_np[:, 0])]
        across += runs_across([names[a] for a in greedy], fig7.sides, fig7.sides_counts)
    assert across >= 8, across


def test_the_shipped_ball_eq_is_within_the_bars_of_the_scripted_policy(tmp_path: Path) -> None:
    from eqsb3_envs.scripted import ball_scripted_policy

    protocol = ("callbacks.evaluation.at_trials=[400]", "callbacks.evaluation.n_episodes=200")
    config, runs = train("ball_eq", "paper_ball", tmp_path, *protocol)  # 400 trials or 15k steps
    ev = config.callbacks.evaluation
    policy, env_id = FunctionPolicy(ball_scripted_policy), config.env.id
    [scripted] = evaluate_conditions(policy, env_id, {}, {}, ev.n_episodes, ["greedy"], ev.seed, ev.n_envs)
    steps = {rule: np.mean([r.evaluations[rule].mean_steps_to_goal for r in runs]) for rule in ev.rules}
    assert steps["greedy"] <= 1.25 * scripted["mean_steps_to_goal"], (steps, scripted)
    assert steps["stochastic"] <= 1.5 * scripted["mean_steps_to_goal"], (steps, scripted)
    assert all(r.n_basis is not None and 3 <= r.n_basis <= 8 for r in runs), [r.n_basis for r in runs]
    assert config.callbacks.unification.min_basis == 1  # the size is the criterion's, not a floor's
