"""The paper's reproduction: its two sweep configs, the report, and the one sweep command end to end."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import REPO, cli_env, run_cli

from eqsb3.config import check_config, load_config
from eqsb3.paper_report import runs_across, task_metrics

TINY = (
    "env.kwargs.max_episode_steps=25",
    "budget.n_episodes=4",
    "callbacks.evaluation.at_trials=[2, 4]",
    "callbacks.evaluation.n_episodes=4",
    "callbacks.checkpoint.enabled=false",
    "logging.tensorboard=false",
)
CSVS = (
    "runs",
    "scripted",
    "robustness",
    *(f"{t}_{k}" for t in ("ball", "goalie") for k in ("curves", "final", "basis")),
)
PNGS = ("ball_curves", "ball_basis", "ball_allocation", "goalie_curves", "goalie_basis", "robustness")
PNGS += ("goalie_allocation", "goalie_allocation_seeds")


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


@pytest.mark.parametrize(("sweep", "budgets"), [("paper_ball", {"eq": 400}), ("paper_goalie", {})])
def test_the_sweeps_list_the_reproductions_cells(sweep: str, budgets: dict[str, int], tmp_path: Path) -> None:
    proc = run_cli("eqsb3.sweep", ["--config", sweep, "--dry-run", "--log-dir", str(tmp_path)], tmp_path)
    assert proc.returncode == 0, proc.stderr
    cells = [line.split("\t") for line in proc.stdout.strip().splitlines()]
    groups = ["qlearning", "eq_paper", "eq", "dqn"]
    assert sorted(c[0] for c in cells) == sorted(f"{g}/seed{s}" for g in groups for s in range(10))
    assert {c[3] for c in cells} == {"to run"}
    from eqsb3.sweep import load_sweep

    plan = load_sweep(sweep)
    default = 200 if sweep == "paper_ball" else 300
    for cell in plan.cells:
        ev = cell.config["callbacks"]["evaluation"]
        assert (ev["n_episodes"], ev["rules"], len(ev["conditions"])) == (200, ["greedy", "stochastic"], 4)
        assert cell.config["budget"]["n_episodes"] == budgets.get(cell.label, default)
        assert max(ev["at_trials"]) == cell.config["budget"]["n_episodes"]


def test_the_goalie_order_check_of_fig_7() -> None:
    from eqsb3.sweep import load_sweep

    goalie = load_sweep("paper_goalie").spec.report.paper
    assert goalie is not None and goalie.sides_counts == [3, 5]

    def across(*actions: str) -> bool:
        return runs_across(actions, goalie.sides, goalie.sides_counts)

    assert across("left fast", "left fast", "right fast", "right fast")  # the shipped config's usual one
    assert across("left fast", "left slow", "stop", "right slow", "right fast")
    assert across("left slow", "right slow", "right fast")
    assert not across("left fast", "right fast")  # too few
    assert not across("left fast", "left slow", "stop", "stop", "right slow", "right fast")  # too many
    assert not across("left fast", "right fast", "left slow", "right fast")  # back to the left
    assert not across("stop", "right slow", "right fast")  # not a left action first
    assert not across("left fast", "left slow", "stop")  # not a right action last
    assert not across("right fast", "right slow", "left slow", "left fast")  # right to left


def test_goalie_metrics_recover_the_saved_shot_length() -> None:
    # two saves of 10 and 20 steps, two goals; time limit 200; 6 rewarded steps in 25 per shot
    row = {"success_rate": 0.5, "mean_steps_to_goal": (10 + 20 + 200 + 200) / 4, "mean_reward": 6.0}
    row["mean_episode_length"] = (10 + 20 + 30 + 40) / 4
    from eqsb3.sweep import load_sweep

    ball, goalie = (load_sweep(name).spec.report.paper for name in ("paper_ball", "paper_goalie"))
    assert ball is not None and goalie is not None
    metrics = task_metrics(goalie, row, 200)
    assert metrics["save_rate"] == 0.5
    assert metrics["saved_length"] == pytest.approx(15.0)
    assert metrics["between_fraction"] == pytest.approx(6.0 / 25.0)
    assert set(task_metrics(ball, row, 200)) == {"steps", "success_rate"}


def test_a_dirty_checkout_is_refused_unless_forced(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from eqsb3 import sweep

    monkeypatch.setattr(sweep, "git_state", lambda where=None: ("abc1234", True))
    out, log_dir = tmp_path / "out", tmp_path / "runs"
    sweeps = ["--config", "paper_ball", "paper_goalie", "--log-dir", str(log_dir)]
    args = [*sweeps, "--report-out", str(out)]
    assert sweep.main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "uncommitted changes (at abc1234)" in err and "--force" in err
    assert not out.exists() and not log_dir.exists()
    assert sweep.main([*args, "--dry-run"]) == 0  # listing the cells is no report
    # not every sweep a paper one, or no report: no paper report, nothing refused (nothing run either)
    monkeypatch.setattr(sweep, "run_sweep", lambda *a: sweep.SweepResult(tmp_path, []))
    assert sweep.main([*sweeps, "--no-plot"]) == 0
    assert sweep.main(["--config", "paper_ball", "compare_ball", "--log-dir", str(log_dir)]) == 0
    capsys.readouterr()
    assert sweep.main(["--config", "paper_ball", "compare_ball", "--report-out", str(out)]) == 2
    assert (
        "--report-out: expected sweeps that all have report.paper, found a sweep" in capsys.readouterr().err
    )
    # forced: it goes on (and here finds no runs to report on: exit 1, one line)
    capsys.readouterr()
    assert sweep.main([*args, "--force"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the paper report" in err and not out.exists()


def test_one_command_runs_both_sweeps_and_writes_the_report(tmp_path: Path) -> None:
    out = tmp_path / "paper"
    cmd = [sys.executable, "-m", "eqsb3.sweep", "--config", "paper_ball", "paper_goalie", "--force"]
    cmd += ["--report-out", str(out), "--log-dir", str(out / "runs")]
    cmd += ["--seed", "0", "1", *(a for t in TINY for a in ("--set", t))]
    proc = subprocess.run(cmd, cwd=tmp_path, env=cli_env(), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in CSVS:
        assert (out / f"{name}.csv").is_file(), name
    for name in PNGS:
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest) >= {"command", "commit", "dirty", "versions", "sweeps"} and manifest["forced"]
    assert [s["task"] for s in manifest["sweeps"]] == ["ball", "goalie"]
    assert all(s["failed"] == [] and s["seeds"] == [0, 1] for s in manifest["sweeps"])

    runs = read_csv(out / "runs.csv")
    assert len(runs) == 16 and {r["status"] for r in runs} == {"completed"}
    curves = read_csv(out / "ball_curves.csv")
    assert {r["group"] for r in curves} == {"qlearning", "eq_paper", "eq", "dqn"}
    assert {(r["rule"], int(r["trials"])) for r in curves} == {
        (r, t) for r in ("greedy", "stochastic") for t in (2, 4)
    }
    for row in curves:
        assert int(row["n_seeds"]) == 2
        assert float(row["steps_ci_low"]) <= float(row["steps"]) <= float(row["steps_ci_high"])
        assert 0 < float(row["steps"]) <= 25
    assert {"save_rate", "between_fraction", "saved_length"} <= set(read_csv(out / "goalie_curves.csv")[0])
    basis = read_csv(out / "ball_basis.csv")
    row0 = next(r for r in basis if r["group"] == "eq_paper" and r["trials"] == "0")
    assert float(row0["n_basis"]) == 16 and float(row0["paper"]) == 16
    conditions = yaml.safe_load((REPO / "configs" / "paper_ball.yaml").read_text())["set"]
    expected = {"nominal", *conditions["callbacks.evaluation.conditions"]}
    robust = read_csv(out / "robustness.csv")
    assert {r["condition"] for r in robust if r["task"] == "ball"} == expected
    assert {r["rule"] for r in robust} == {"greedy", "stochastic"}
    scripted = read_csv(out / "scripted.csv")
    assert {r["condition"] for r in scripted if r["task"] == "ball"} == expected
    # "final": each run's last evaluation (runs on a step budget end at different trials), by hand
    # from the runs' own evaluations.csv
    final = {(r["group"], r["rule"]): r for r in read_csv(out / "ball_final.csv")}
    assert len(final) == 8 and {r["trials_max"] for r in final.values()} == {"4"}
    for (group, rule), row in final.items():
        lasts = []
        for path in sorted((out / "runs" / "paper_ball" / group).glob("*/evaluations.csv")):
            lasts.append(float([r for r in read_csv(path) if r["rule"] == rule][-1]["mean_steps_to_goal"]))
        assert len(lasts) == 2 and float(row["steps"]) == pytest.approx(sum(lasts) / 2), (group, rule)
    tables = (out / "tables.md").read_text()
    assert tables.count("\n| final | ") == 10  # under every table: (2 ball + 3 goalie metrics) x 2 rules
    for text in ("## Ball task (section 3)", "## Goalie task (section 4)", "Robustness", "paper", "greedy"):
        assert text in tables

    # running it again resumes: every cell is skipped, the report comes out the same
    again = subprocess.run(cmd, cwd=tmp_path, env=cli_env(), capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    summary = json.loads((out / "runs" / "paper_ball" / "sweep_summary.json").read_text())
    assert {c["skipped"] for c in summary["cells"]} == {True}
    assert read_csv(out / "ball_curves.csv") == curves


def test_the_final_row_names_the_trials_where_the_runs_ended_apart() -> None:
    from eqsb3.paper_report import PaperGroup, PaperTables
    from eqsb3.report import PaperTask, stats_of

    task = PaperTask(name="t", title="T", metrics=[["steps", "mean steps", 1.0]])
    groups = [PaperGroup(key, runs=[None, None], config=None, label=key) for key in ("a", "b")]
    tables = PaperTables(task, groups, 200, [], {}, [])
    # group a's two runs stopped on a step budget after 384 and 400 trials, b's both after 200
    for key, ends in (("a", [(384, 28.0), (400, 24.0)]), ("b", [(200, 50.0), (200, 70.0)])):
        for rule in ("greedy", "stochastic"):
            span = {"trials_min": min(t for t, _ in ends), "trials_max": max(t for t, _ in ends)}
            tables.final.append(stats_of([{"steps": s} for _, s in ends], group=key, rule=rule) | span)
    finals = [line for line in tables.markdown() if line.startswith("| final |")]
    # by hand: 26 +- 12.706 x 2 (a); 60 +- 12.706 x 10, clipped to [0, 200] (b)
    assert finals == ["| final | 26.0 [0.6, 51.4] (384-400) | 60.0 [0.0, 187.1] |"] * 2
