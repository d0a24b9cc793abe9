"""scripts/reproduce_paper.py: a tiny ``--quick`` run end to end, and its statistics."""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import pytest
from conftest import REPO, cli_env

from eqsb3.config import check_config, load_config

sys.path.insert(0, str(REPO / "scripts"))
import reproduce_paper as rp

TINY = (
    "--quick",
    "--seeds",
    "2",
    "--placements",
    "4",
    "--ball-trials",
    "2",
    "4",
    "--goalie-trials",
    "2",
    "4",
    "--set",
    "env.kwargs.max_episode_steps=25",
    "--set",
    "callbacks.checkpoint.enabled=false",
    "--set",
    "logging.tensorboard=false",
)
CSVS = (
    "entries.csv",
    "runs.csv",
    "evaluations_all.csv",
    "ball_curves.csv",
    "ball_basis.csv",
    "ball_allocation.csv",
    "goalie_curves.csv",
    "goalie_basis.csv",
    "goalie_allocation.csv",
    "basis_over_trials.csv",
    "scripted.csv",
    "robustness.csv",
    "robustness_raw.csv",
)
PNGS = (
    "ball_steps.png",
    "ball_basis.png",
    "ball_allocation.png",
    "goalie_curves.png",
    "goalie_basis.png",
    "goalie_allocation.png",
    "robustness.png",
)


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("name", ["ball_eq_paper", "goalie_eq_paper"])
def test_paper_configs_are_shipped_linked_and_paper_faithful(name: str) -> None:
    config = check_config(load_config(name))
    assert config.algo.policy_kwargs["normalize_output"] is False
    assert config.algo.policy_kwargs["initial_value"] == 0.0
    assert config.callbacks.unification.enabled
    assert (REPO / "configs" / f"{name}.yaml").read_bytes() == (
        REPO / "eqsb3" / "configs" / f"{name}.yaml"
    ).read_bytes()


def test_t_interval() -> None:
    assert rp.t_quantile(0.975, 1) == pytest.approx(12.7062, abs=1e-3)
    assert rp.t_quantile(0.975, 9) == pytest.approx(2.2622, abs=1e-3)
    assert rp.t_quantile(0.975, 1000) == pytest.approx(1.9623, abs=1e-3)
    mean, lo, hi, n = rp.mean_ci([1.0, 2.0, 3.0, float("nan")])
    assert (mean, n) == (2.0, 3)
    assert hi - mean == pytest.approx(mean - lo) == pytest.approx(4.3027 / math.sqrt(3), abs=1e-3)


def test_goalie_metrics_recover_the_saved_shot_length() -> None:
    # two saves of 10 and 20 steps, two goals; time limit 200
    row = {"success_rate": 0.5, "mean_steps_to_goal": (10 + 20 + 200 + 200) / 4, "mean_reward": 6.0}
    row["mean_episode_length"] = (10 + 20 + 30 + 40) / 4
    metrics = rp.goalie_metrics(row, 200)
    assert metrics["save_rate"] == 0.5
    assert metrics["saved_length"] == pytest.approx(15.0)
    assert metrics["between_fraction"] == pytest.approx(6.0 / 25.0)


def test_quick_run_writes_every_output(tmp_path: Path) -> None:
    import subprocess

    out = tmp_path / "paper"
    cmd = [sys.executable, str(REPO / "scripts" / "reproduce_paper.py"), *TINY, "--out", str(out)]
    proc = subprocess.run(cmd, cwd=tmp_path, env=cli_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in (*CSVS, *PNGS, "README.md", "manifest.json", ".gitignore"):
        assert (out / name).is_file(), name
    for name in PNGS:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["failed"] == [] and manifest["seeds"] == [0, 1] and manifest["placements"] == 4

    runs = read_csv(out / "runs.csv")
    assert {r["status"] for r in runs} == {"completed"}
    by_task = {task: {r["entry"] for r in runs if r["task"] == task} for task in ("ball", "goalie")}
    assert {"qlearning", "eq_paper", "dqn"} <= by_task["ball"]
    assert {"qlearning", "eq_paper", "dqn"} <= by_task["goalie"]
    entries = read_csv(out / "entries.csv")
    assert all(e["settings"] for e in entries)

    curves = read_csv(out / "ball_curves.csv")
    assert {r["rule"] for r in curves} == {"greedy", "stochastic"}
    assert {int(r["trials"]) for r in curves} == {2, 4}
    for row in curves:
        assert int(row["n_seeds"]) == 2
        assert float(row["steps_ci_low"]) <= float(row["steps"]) <= float(row["steps_ci_high"])
        assert 0 < float(row["steps"]) <= 25
    goalie = read_csv(out / "goalie_curves.csv")
    assert {"save_rate", "between_fraction", "saved_length"} <= set(goalie[0])
    basis = read_csv(out / "ball_basis.csv")
    row0 = next(r for r in basis if r["entry"] == "eq_paper" and r["trials"] == "0")
    assert float(row0["n_basis"]) == 16 and float(row0["paper"]) == 16
    robust = read_csv(out / "robustness.csv")
    assert {r["condition"] for r in robust if r["task"] == "ball"} == {
        c.key for c in rp.TASKS["ball"].conditions
    }
    assert {r["rule"] for r in robust} == {"greedy", "stochastic"}
    scripted = read_csv(out / "scripted.csv")
    assert {r["task"] for r in scripted} == {"ball", "goalie"}
    readme = (out / "README.md").read_text()
    for text in ("quick version", "16 / 4.2 / 2.8 / 2.5", "Boltzmann", "greedy", "ball_steps.png"):
        assert text in readme

    # a second run reuses every completed run and only redoes the analysis
    again = subprocess.run(cmd, cwd=tmp_path, env=cli_env(), capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-3000:]
    assert {r["reused"] for r in read_csv(out / "runs.csv")} == {"True"}
    assert read_csv(out / "ball_curves.csv") == curves
