"""Shared helpers for the trainer, config, evaluation and enjoy tests."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# Overrides that make any shipped ball config finish in a few seconds: short episodes,
# few trials, small evaluations, frequent checkpoints.
TINY: tuple[str, ...] = (
    "env.kwargs.max_episode_steps=25",
    "budget.n_episodes=6",
    "callbacks.evaluation.at_trials=[2, 4]",
    "callbacks.evaluation.n_episodes=4",
    "callbacks.evaluation.n_envs=2",
    "callbacks.checkpoint.save_freq=40",
    "logging.progress_bar=false",
)
# Unification that merges within a few steps (so eq/merges is written in a tiny run).
FAST_MERGES: tuple[str, ...] = ("callbacks.unification.count_on=step", "callbacks.unification.threshold=0.01")


def cli_env() -> dict[str, str]:
    """The environment of a CLI subprocess: CI mode (no progress bar), repo importable."""
    env = dict(os.environ)
    env["CI"] = "true"
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def run_cli(
    module: str, args: Sequence[str], cwd: Path, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m <module> <args>`` and capture its output.

    :param module: ``eqsb3.train`` or ``eqsb3.enjoy``
    :param args: command-line arguments
    :param cwd: working directory
    :param timeout: seconds before the test fails
    :return: the finished process
    """
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        cwd=cwd,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def sets(*overrides: str) -> list[str]:
    """``--set`` arguments for the given overrides.

    :param overrides: ``KEY=VALUE`` strings
    :return: ``["--set", o1, "--set", o2, ...]``
    """
    out: list[str] = []
    for override in overrides:
        out += ["--set", override]
    return out


def run_dirs(log_dir: Path) -> list[Path]:
    """The run folders under a log dir (``<log_dir>/<config>/<run>/``), sorted.

    :param log_dir: the log dir
    :return: the folders
    """
    return sorted(p for p in log_dir.glob("*/*") if p.is_dir())


def scalar_tags(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """Every TensorBoard scalar of a run folder, read back with tensorboard's EventAccumulator.

    :param run_dir: the run folder (event files directly inside)
    :return: tag -> [(step, value), ...]
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


@pytest.fixture(scope="session")
def eq_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One tiny EQ run of the shipped ball_eq config through the CLI (shared by several tests).

    :return: its run folder
    """
    log_dir = tmp_path_factory.mktemp("eq_run")
    proc = run_cli(
        "eqsb3.train", ["--config", "ball_eq", "--log-dir", str(log_dir), *sets(*TINY, *FAST_MERGES)], log_dir
    )
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = run_dirs(log_dir)
    return run_dir
