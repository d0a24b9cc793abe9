"""``python -m eqsb3.report``: statistics, curves and the final-metrics table from the runs."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from eqsb3.evaluation import CSV_FIELDS
from eqsb3.io import write_csv
from eqsb3.report import (
    eval_rows,
    find_runs,
    main,
    markdown_table,
    mean_ci,
    report_sweep,
    stats_of,
    t975,
    training_curve,
)

# Steps to the goal per group, seed and evaluation point (after 10 and 20 trials).
CURVES = {
    "fast": {0: [50.0, 20.0], 1: [60.0, 24.0], 2: [40.0, 22.0]},
    "slow": {0: [180.0, 150.0], 1: [200.0, 170.0]},
}


def fake_run(run_dir: Path, seed: int, values: list[float], algo: str = "eq") -> None:
    """A completed run folder as the trainer writes it: status.json, evaluations.csv, events."""
    from torch.utils.tensorboard import SummaryWriter

    run_dir.mkdir(parents=True)
    with open(run_dir / "evaluations.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(CSV_FIELDS))
        writer.writeheader()
        for trials, value in zip((10, 20), values, strict=True):
            for rule, shift in (("greedy", 0.0), ("stochastic", 5.0)):
                row = dict.fromkeys(CSV_FIELDS, 0.0)
                row.update(trials=trials, timesteps=100 * trials, rule=rule, n_episodes=10)
                row.update(mean_steps_to_goal=value + shift, success_rate=0.5)
                writer.writerow(row)
    final = {
        rule: {"trials": 20, "mean_steps_to_goal": values[-1] + shift, "success_rate": 0.5, "n_episodes": 10}
        for rule, shift in (("greedy", 0.0), ("stochastic", 5.0))
    }
    status = {"status": "completed", "algo": algo, "env": "eqsb3/BallChase-v0", "seed": seed, "trials": 20}
    status.update(final_evaluation=final, n_basis=12 if algo == "eq" else None, wall_time_s=3.0)
    (run_dir / "status.json").write_text(json.dumps(status))
    writer = SummaryWriter(str(run_dir))
    for step in range(100, 2001, 100):
        writer.add_scalar("rollout/ep_len_mean", values[0] - step / 100 + seed, step)
    writer.close()


@pytest.fixture(scope="module")
def log_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("plots")
    for group, seeds in CURVES.items():
        for seed, values in seeds.items():
            fake_run(root / group / f"eq_seed{seed}_20250101-00000{seed}", seed, values)
    return root


def test_t_quantiles_and_the_confidence_interval() -> None:
    assert t975(1) == pytest.approx(12.706) and t975(10) == pytest.approx(2.228)
    # beyond the table: the Cornish-Fisher expansion against a printed t table (3 decimals)
    for df, printed in ((31, 2.040), (40, 2.021), (60, 2.000), (120, 1.980), (1000, 1.962)):
        assert t975(df) == pytest.approx(printed, abs=6e-4), df
    with pytest.raises(ValueError):
        t975(0)
    mean, half, n = mean_ci([50.0, 60.0, 40.0])
    assert (mean, n) == (50.0, 3) and half == pytest.approx(4.303 * 10.0 / math.sqrt(3))
    assert mean_ci([7.0])[0] == 7.0 and math.isnan(mean_ci([7.0])[1])
    assert mean_ci([math.nan, 2.0, 4.0])[:1] == (3.0,) and mean_ci([])[2] == 0


def test_curves_average_over_seeds(log_dir: Path) -> None:
    runs, failures = find_runs(log_dir)
    assert failures == [] and {r.group for r in runs} == {"fast", "slow"}
    fast = [r for r in runs if r.group == "fast"]
    curve = [r for r in eval_rows(fast) if r["rule"] == "greedy"]
    assert [(r["trials"], r["mean_steps_to_goal"], r["n_seeds"]) for r in curve] == [
        (10, 50.0, 3),
        (20, 22.0, 3),
    ]
    half = curve[1]["mean_steps_to_goal_ci_high"] - 22.0
    assert half == pytest.approx(mean_ci([20.0, 24.0, 22.0])[1])
    assert [r["mean_steps_to_goal"] for r in eval_rows(fast) if r["rule"] == "stochastic"] == [55.0, 27.0]
    steps, mean, half, n = training_curve(fast)  # from the TensorBoard event files
    assert n == 3 and steps[0] == 100 and steps[-1] == 2000
    assert mean[0] == pytest.approx(50.0 - 1 + 1) and not np.isnan(half).any()


def test_plot_writes_a_png_and_the_tables(log_dir: Path, tmp_path: Path) -> None:
    outputs = report_sweep(log_dir, tmp_path)
    assert outputs.png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = outputs.markdown.read_text()
    half = mean_ci([20.0, 24.0, 22.0])[1]
    greedy, stochastic = (f"{m:.1f} [{m - half:.1f}, {m + half:.1f}]" for m in (22.0, 27.0))
    assert f"| fast | eq | 3 | 20 | {greedy} | 50 | {stochastic} | 50 | 12.0 | 3.0 |" in table
    assert "| slow | eq | 2 | 20 | 160.0 [" in table
    with open(outputs.csv, newline="") as fh:
        rows = {r["group"]: r for r in csv.DictReader(fh)}
    assert float(rows["slow"]["greedy_mean_steps_to_goal"]) == 160.0
    high = float(rows["slow"]["greedy_mean_steps_to_goal_ci_high"])
    assert high - 160.0 == pytest.approx(mean_ci([150.0, 170.0])[1])


def test_the_table_clips_intervals_to_the_metrics_range() -> None:
    # two seeds: mean 0.2 +- 12.706 * 0.2828 / sqrt(2) = 0.2 +- 2.54 (success), 20 +- 254 (steps)
    per_seed = [{"greedy_success_rate": s, "greedy_mean_steps_to_goal": 100 * s} for s in (0.0, 0.4)]
    row = stats_of(per_seed, group="g", algo="eq", failed=0)
    assert row["greedy_success_rate_ci_low"] < -2.3 and row["greedy_mean_steps_to_goal_ci_low"] < -230
    for key in ("trials", "n_basis", "wall_time_s"):
        row[key] = math.nan
    cells = markdown_table([row]).splitlines()[2].split(" | ")
    assert cells[4:6] == ["20.0 [0.0, 274.1]", "20 [0, 100]"]  # not [-234.1, ...] nor [-234, 274]


def test_the_csv_writer_leaves_nan_none_and_missing_cells_empty(tmp_path: Path) -> None:
    rows = [{"a": 1.5, "b": math.nan, "c": None, "extra": 3}, {"a": np.float64("nan"), "c": "x"}]
    write_csv(tmp_path / "t.csv", rows, fields=["a", "b", "c"])
    assert (tmp_path / "t.csv").read_text() == "a,b,c\n1.5,,\n,,x\n"  # by hand


def test_the_curves_figure_keeps_its_title(
    log_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import eqsb3.report as report

    titles: list[str] = []
    monkeypatch.setattr(report, "plot_panels", lambda panels, path, title: titles.append(title) or path)
    report.plot_curves(find_runs(log_dir)[0], tmp_path / "c.png", title="my sweep")
    assert titles == ["my sweep: mean over seeds, 95% confidence bands"]  # not a panel's heading


def test_a_sweep_summary_decides_the_runs_and_lists_failures(log_dir: Path, tmp_path: Path) -> None:
    cells = [
        {
            "cell": f"fast/seed{s}",
            "group": "fast",
            "status": "completed",
            "run_dir": f"fast/eq_seed{s}_20250101-00000{s}",
        }
        for s in (0, 1)
    ]
    cells.append(
        {"cell": "slow/seed0", "group": "slow", "status": "failed", "run_dir": None, "error": "boom"}
    )
    (log_dir / "sweep_summary.json").write_text(json.dumps({"cells": cells}))
    try:
        outputs = report_sweep(log_dir, tmp_path)
    finally:
        (log_dir / "sweep_summary.json").unlink()
    assert [row["group"] for row in outputs.table] == ["fast", "slow"]
    assert outputs.table[0]["n_seeds"] == 2 and outputs.table[1]["failed"] == 1
    assert "- `slow/seed0`: failed: boom" in outputs.markdown.read_text()


def test_cli(log_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(log_dir), "--out", str(tmp_path), "--rule", "stochastic"]) == 0
    out = capsys.readouterr().out
    assert "| fast | eq | 3 |" in out and str(tmp_path / "learning_curves.png") in out
    assert main([str(tmp_path / "nothing")]) == 2
    assert "eqsb3.report: error: FOLDER: expected a folder" in capsys.readouterr().err
    assert main([str(tmp_path)]) == 2  # a folder without runs


def test_threshold_report_of_a_tiny_cartpole_sweep(tmp_path: Path) -> None:
    """``report.thresholds``: steps to the first greedy evaluation at or above the threshold per
    seed, the last greedy return, the basis count, checked against the run folders' own files."""
    from eqsb3.schema import dump_yaml, read_yaml
    from eqsb3.sweep import run_sweep, sweep_from_dict

    box = {"algo.policy_kwargs.grid": [2, 2, 2, 2], "env.id": "CartPole-v1"}
    box["algo.policy_kwargs.grid_bounds"] = [[-2.4, -3, -0.21, -3], [2.4, 3, 0.21, 3]]
    every = {"budget.n_timesteps": 3000, "budget.n_episodes": None, "callbacks.evaluation.at_trials": None}
    every |= {"callbacks.evaluation.every_steps": 1000, "callbacks.evaluation.n_episodes": 5}
    every |= {"callbacks.evaluation.rules": ["greedy"], "callbacks.checkpoint.enabled": False}
    every |= {"callbacks.unification.enabled": False}
    sweep = {"name": "tiny", "configs": [{"config": "ball_eq", "label": "eq", "set": box}], "seeds": [0, 1]}
    sweep |= {"set": every, "report": {"thresholds": {"CartPole-v1": 1000}}, "plot": False}
    result = run_sweep(sweep_from_dict(sweep), tmp_path, quiet=True)
    assert result.exit_status == 0
    folder = tmp_path / "tiny"
    per_seed = []
    for run_dir in sorted(folder.glob("eq/*_seed*")):
        with open(run_dir / "evaluations.csv", newline="") as fh:
            per_seed.append([(int(r["timesteps"]), float(r["mean_reward"])) for r in csv.DictReader(fh)])
    threshold = max(v for _, v in per_seed[0])  # seed 0 reaches it at its best point
    firsts = [next((t for t, v in seed if v >= threshold), None) for seed in per_seed]
    data = read_yaml(folder / "sweep.yaml")
    data["report"]["thresholds"] = {"CartPole-v1": threshold}
    (folder / "sweep.yaml").write_text(dump_yaml(data))
    assert main([str(folder)]) == 0
    with open(folder / "thresholds.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    reached = [t for t in firsts if t is not None]
    assert int(row["reached"]) == len(reached) and int(row["n_seeds"]) == 2
    assert float(row["steps_to_threshold"]) == pytest.approx(np.mean(reached))
    last = [seed[-1][1] for seed in per_seed]
    half = 12.706 * np.std(last, ddof=1) / np.sqrt(2)  # t_{0.975, 1}
    assert float(row["last_return"]) == pytest.approx(np.mean(last))
    assert float(row["last_return_ci_high"]) == pytest.approx(np.mean(last) + half)
    assert float(row["n_basis"]) == 16.0
    speeds = []
    for run_dir in sorted(folder.glob("eq/*_seed*")):
        status = json.loads((run_dir / "status.json").read_text())
        with open(run_dir / "progress.csv", newline="") as fh:
            evaluating = [float(r["time/eval_time_s"]) for r in csv.DictReader(fh) if r["time/eval_time_s"]]
        assert len(evaluating) == 3 and 0 < evaluating[-1] < status["wall_time_s"]  # one per evaluation
        speeds.append(status["timesteps"] / (status["wall_time_s"] - evaluating[-1]))
    assert float(row["steps_per_s"]) == pytest.approx(np.mean(speeds))
    with open(folder / "greedy_curves.csv", newline="") as fh:
        curve = list(csv.DictReader(fh))
    assert [int(r["timesteps"]) for r in curve] == [t for t, _ in per_seed[0]]
    assert float(curve[0]["mean_reward"]) == pytest.approx((per_seed[0][0][1] + per_seed[1][0][1]) / 2)
    for name in ("thresholds.md", "greedy_curves.png", "basis_curves.png", "thresholds_runs.csv"):
        assert (folder / name).is_file()
    assert f"| {len(reached)} of 2 |" in (folder / "thresholds.md").read_text()
    # a resumed run: its steps/s counts only the steps it trained itself (after the checkpoint)
    resumed = sorted(folder.glob("eq/*_seed*"))[1] / "status.json"
    status = json.loads(resumed.read_text())
    resumed.write_text(json.dumps(status | {"timesteps_at_start": 1000}))
    assert main([str(folder)]) == 0
    with open(folder / "thresholds.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    speeds[1] *= (status["timesteps"] - 1000) / status["timesteps"]
    assert float(row["steps_per_s"]) == pytest.approx(np.mean(speeds))
