"""``python -m eqsb3.sweep``: cells, the local and Ray backends, failures, resume, validation."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import TINY, scalar_tags

from eqsb3.config import load_config
from eqsb3.eq import EQ
from eqsb3.schema import format_override
from eqsb3.sweep import (
    SweepPlan,
    SweepResult,
    find_completed,
    main,
    run_sweep,
    sweep_from_dict,
)

FAST = (*TINY, "callbacks.unification.log_figure=false")
DQN_SMALL = {
    "algo.kwargs.learning_starts": 10,
    "algo.kwargs.buffer_size": 1000,
    "algo.kwargs.target_update_interval": 20,
    "algo.policy_kwargs.net_arch": [16],
}
# Two algorithms x two seeds, plus a cell that raises when it runs: EQ rejects the learning
# rate only when it is constructed (the config checks pass).
SWEEP: dict[str, Any] = {
    "name": "tiny",
    "configs": [
        "ball_eq",
        {"config": "ball_dqn", "set": DQN_SMALL},
        {"config": "ball_qlearning", "label": "broken", "set": {"algo.kwargs.temperature": -1.0}},
    ],
    "seeds": [0, 1],
    "overrides": list(FAST),
}
EXPECTED_RUNS = {
    ("ball_eq", "eq_seed0"),
    ("ball_eq", "eq_seed1"),
    ("ball_dqn", "dqn_seed0"),
    ("ball_dqn", "dqn_seed1"),
}


class SelfKillingEQ(EQ):
    """EQ whose worker process is killed (SIGKILL) as soon as training starts."""

    def learn(self, *args: Any, **kwargs: Any) -> Any:
        os.kill(os.getpid(), signal.SIGKILL)


class FailingEQ(EQ):
    """EQ that raises as soon as training starts (after its run folder exists)."""

    def learn(self, *args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("deliberate failure")


def runs_of(sweep_dir: Path) -> set[tuple[str, str]]:
    """(group, run-folder name without its timestamp) of every run folder of a sweep."""
    return {(p.parent.name, p.name.rsplit("_", 1)[0]) for p in sweep_dir.glob("*/*") if p.is_dir()}


def by_cell(result: SweepResult) -> dict[str, dict[str, Any]]:
    return {r["cell"]: r for r in result.records}


@pytest.fixture(scope="module")
def plan() -> SweepPlan:
    return sweep_from_dict(SWEEP)


@pytest.fixture(scope="module")
def local_sweep(plan: SweepPlan, tmp_path_factory: pytest.TempPathFactory) -> SweepResult:
    return run_sweep(plan, tmp_path_factory.mktemp("local"), backend="local", max_concurrent=2)


@pytest.fixture(scope="module")
def ray_local() -> Any:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'eqsb3[ray]'; CI installs it)")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning")
    yield ray
    ray.shutdown()


# ----------------------------------------------------------------------------- cells
def test_cells_are_named_by_config_and_seed(plan: SweepPlan) -> None:
    keys = [c.key for c in plan.cells]
    assert keys == [f"{g}/seed{s}" for g in ("ball_eq", "ball_dqn", "broken") for s in (0, 1)]
    cell = plan.cells[2]
    assert cell.config["name"] == "ball_dqn" and cell.config["seeds"] == [0]
    assert cell.config["algo"]["kwargs"]["learning_starts"] == 10
    assert cell.config["budget"]["n_episodes"] == 6  # from the overrides
    assert cell.config["logging"]["progress_bar"] is False
    assert plan.cells[4].overrides == ["algo.kwargs.temperature=-1.0"]
    assert sweep_from_dict(SWEEP).cells == plan.cells  # deterministic


def test_grids_and_envs_name_their_groups() -> None:
    data = {
        "configs": [
            "ball_qlearning",
            {"config": "ball_qlearning", "label": "ql_fast", "grid": {"algo.kwargs.gamma": [0.9]}},
        ],
        "envs": ["eqsb3/BallChase-v0", {"kwargs": {"sensor_noise": 0.05}, "label": "noisy"}],
        "grid": {"algo.kwargs.learning_rate": [0.1, 0.5], "callbacks.evaluation.seed": [1]},
        "seeds": [3],
    }
    plan = sweep_from_dict(data, name="grid")
    groups = [c.group for c in plan.cells]
    assert groups[:4] == [
        "ball_qlearning,BallChase-v0,learning_rate=0.1",
        "ball_qlearning,BallChase-v0,learning_rate=0.5",
        "ball_qlearning,noisy,learning_rate=0.1",
        "ball_qlearning,noisy,learning_rate=0.5",
    ]
    assert len(set(groups)) == len(groups) == 8
    noisy = plan.cells[2].config
    assert noisy["env"]["kwargs"]["sensor_noise"] == 0.05 and noisy["algo"]["kwargs"]["learning_rate"] == 0.1
    assert noisy["callbacks"]["evaluation"]["seed"] == 1  # a one-value grid key is not in the name
    assert plan.cells[4].config["algo"]["kwargs"]["gamma"] == 0.9
    # Two entries that would share a group name get a short hash each.
    twins = sweep_from_dict(
        {"configs": ["ball_eq", {"config": "ball_eq", "set": {"algo.kwargs.gamma": 0.9}}]}
    )
    names = [c.group for c in twins.cells]
    assert len(set(names)) == 2 and all(n.startswith("ball_eq,") for n in names)


@pytest.mark.parametrize(
    "value", [0.1, 1e-05, "abc", "1e-5", None, True, [4, 4], {"a": 1, "b": [1, 2]}, "x: y"]
)
def test_format_override_round_trips(value: Any) -> None:
    text = format_override("algo.kwargs.x", value)
    key, _, raw = text.partition("=")
    assert key == "algo.kwargs.x" and yaml.safe_load(raw) == value


# ----------------------------------------------------------------------------- local backend
def test_local_sweep_runs_every_cell_as_a_trainer_run(local_sweep: SweepResult) -> None:
    sweep_dir = local_sweep.sweep_dir
    assert runs_of(sweep_dir) == EXPECTED_RUNS
    cells = by_cell(local_sweep)
    for key in ("ball_eq/seed0", "ball_eq/seed1", "ball_dqn/seed0", "ball_dqn/seed1"):
        record = cells[key]
        assert record["status"] == "completed" and not record["skipped"], record
        run_dir = sweep_dir / record["run_dir"]
        status = json.loads((run_dir / "status.json").read_text())
        assert status["status"] == "completed" and status["trials"] == 6
        assert (
            record["greedy_mean_steps_to_goal"] == status["final_evaluation"]["greedy"]["mean_steps_to_goal"]
        )
        assert "eval/mean_steps_to_goal" in scalar_tags(run_dir)  # the trainer's TensorBoard tags
        config = load_config(str(run_dir / "config.yaml"))
        assert config.name == key.split("/")[0] and config.seeds == [int(key[-1])]
    assert local_sweep.count("completed") == 4 and local_sweep.count("failed") == 2
    assert local_sweep.exit_status == 1


def test_a_failing_cell_is_reported_and_the_rest_finish(local_sweep: SweepResult) -> None:
    for seed in (0, 1):
        record = by_cell(local_sweep)[f"broken/seed{seed}"]
        assert record["status"] == "failed"
        assert "temperature must be > 0" in record["error"] and "\n" not in record["error"]
        assert record["run_dir"] is None  # the constructor refused it: no run folder, as in the trainer
    summary = json.loads((local_sweep.sweep_dir / "sweep_summary.json").read_text())
    assert summary["counts"] == {"completed": 4, "failed": 2}
    assert {"command", "commit", "dirty", "versions", "started", "finished"} <= set(summary)  # provenance
    assert summary["command"].startswith("python -m eqsb3.sweep --config ")
    assert [c["cell"] for c in summary["cells"]] == [c["cell"] for c in local_sweep.records]
    csv_text = (local_sweep.sweep_dir / "sweep_summary.csv").read_text()
    assert csv_text.count("\n") == 7 and "broken/seed1" in csv_text


def test_the_sweep_ends_with_plots(local_sweep: SweepResult) -> None:
    sweep_dir = local_sweep.sweep_dir
    assert (sweep_dir / "learning_curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = (sweep_dir / "final_metrics.md").read_text()
    assert "| ball_eq | eq | 2 |" in table and "| ball_dqn | dqn | 2 |" in table
    assert "`broken/seed0`: failed" in table


def test_resume_skips_completed_cells(local_sweep: SweepResult, plan: SweepPlan, tmp_path: Path) -> None:
    sweep_dir = tmp_path / "tiny"
    shutil.copytree(local_sweep.sweep_dir, sweep_dir)
    rerun = by_cell(local_sweep)["ball_dqn/seed1"]
    status_path = sweep_dir / rerun["run_dir"] / "status.json"
    status = json.loads(status_path.read_text())
    status_path.write_text(json.dumps({**status, "status": "interrupted"}))  # as after a Ctrl-C
    before = {p: p.stat().st_mtime_ns for p in sweep_dir.glob("*/*/status.json")}
    result = run_sweep(plan, tmp_path, backend="local", max_concurrent=2, plot=False)
    cells = by_cell(result)
    assert [k for k, r in cells.items() if r["skipped"]] == [
        "ball_eq/seed0",
        "ball_eq/seed1",
        "ball_dqn/seed0",
    ]
    assert cells["ball_dqn/seed1"]["status"] == "completed" and not cells["ball_dqn/seed1"]["skipped"]
    assert cells["ball_dqn/seed1"]["run_dir"] != rerun["run_dir"]  # a new run folder
    assert cells["broken/seed0"]["status"] == "failed"  # failed cells run again
    after = {p: p.stat().st_mtime_ns for p in sweep_dir.glob("*/*/status.json")}
    assert {p: t for p, t in after.items() if p in before} == before  # nothing rewritten
    assert len(after) == len(before) + 1
    # A changed config is a different cell: nothing of it counts as done.
    changed = sweep_from_dict({**SWEEP, "overrides": [*FAST, "budget.n_episodes=5"]})
    assert all(find_completed(sweep_dir, cell) is None for cell in changed.cells)


def test_killed_and_raising_cells_do_not_lose_the_others(tmp_path: Path) -> None:
    data = {
        "name": "failures",
        "configs": [
            "ball_qlearning",
            {"config": "ball_qlearning", "label": "killed", "set": {"algo.name": "test_sweep:SelfKillingEQ"}},
            {"config": "ball_qlearning", "label": "raises", "set": {"algo.name": "test_sweep:FailingEQ"}},
        ],
        "seeds": [0],
        "overrides": list(FAST),
    }
    result = run_sweep(sweep_from_dict(data), tmp_path, backend="local", max_concurrent=2, plot=False)
    cells = by_cell(result)
    assert cells["ball_qlearning/seed0"]["status"] == "completed"
    assert cells["killed/seed0"]["status"] == "failed"
    assert "worker process died" in cells["killed/seed0"]["error"]
    assert cells["raises/seed0"]["status"] == "failed"
    assert cells["raises/seed0"]["error"] == "deliberate failure"
    assert "RuntimeError" in cells["raises/seed0"]["traceback"]
    status = json.loads((result.sweep_dir / cells["raises/seed0"]["run_dir"] / "status.json").read_text())
    assert status["status"] == "failed"
    # No run folder is left claiming to be running.
    states = {json.loads(p.read_text())["status"] for p in result.sweep_dir.glob("*/*/status.json")}
    assert "running" not in states


# ----------------------------------------------------------------------------- Ray backend
def test_ray_sweep_matches_the_local_one(
    ray_local: Any, plan: SweepPlan, local_sweep: SweepResult, tmp_path: Path
) -> None:
    result = run_sweep(plan, tmp_path, backend="ray", plot=False)
    assert runs_of(result.sweep_dir) == runs_of(local_sweep.sweep_dir) == EXPECTED_RUNS
    ray_cells, local_cells = by_cell(result), by_cell(local_sweep)
    assert ray_cells.keys() == local_cells.keys()
    for key, record in ray_cells.items():
        local = local_cells[key]
        assert record["status"] == local["status"], key
        for column in ("timesteps", "trials", "greedy_mean_steps_to_goal", "stochastic_mean_steps_to_goal"):
            assert record[column] == local[column], (key, column)  # the same runs, wherever they ran
    assert (result.sweep_dir / "sweep_summary.csv").is_file()


# ----------------------------------------------------------------------------- CLI and validation
def write_sweep(tmp_path: Path, data: dict[str, Any]) -> str:
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.parametrize(
    ("data", "key", "text"),
    [
        ({"confgs": ["ball_eq"]}, "confgs", "did you mean 'configs'"),
        (
            {"configs": ["ball_eq"], "set": {"callbacks.unification.treshold": 0.1}},
            "callbacks.unification.treshold",
            "[cell ball_eq/seed0]",
        ),
        (
            {"configs": ["ball_eq"], "grid": {"budget.n_episodes": 3}},
            "grid.budget.n_episodes",
            "non-empty list",
        ),
        ({"configs": ["no_such_config"]}, "configs[0].config", "shipped config name"),
        (
            {"configs": [{"config": "ball_dqn", "set": {"callbacks.unification.enabled": True}}]},
            "callbacks.unification.enabled",
            "needs EQ",
        ),
        ({"configs": ["ball_eq"], "seeds": [0, 0]}, "seeds", "distinct"),
        ({"configs": [{"config": "ball_eq", "label": ".."}]}, "configs[0].label", "a folder name"),
        (
            {"configs": ["ball_eq"], "envs": [{"kwargs": {"speed": 1}, "label": "a/b"}]},
            "envs[0].label",
            "'/'",
        ),
        ({"configs": ["ball_eq"], "envs": ["eqsb3/NoSuchEnv-v0"]}, "env.id", "registered Gymnasium"),
        ({"env": {"id": "eqsb3/BallChase-v0"}}, "env", "looks like a training config"),
        ({"configs": ["ball_eq"], "report": {"threshold": {}}}, "report.threshold", "thresholds"),
        (
            {"configs": ["ball_eq"], "report": {"thresholds": {"CartPole-v1": "hi"}}},
            "report.thresholds.CartPole-v1",
            "number",
        ),
        (
            {"configs": ["ball_eq"], "report": {"thresholds": {"MountainCr-v0": -110}}},
            "report.thresholds.MountainCr-v0",
            "the env id of a cell (eqsb3/BallChase-v0)",
        ),
    ],
)
def test_config_errors_are_one_line_before_anything_runs(
    data: dict[str, Any], key: str, text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log_dir = tmp_path / "runs"
    assert main(["--config", write_sweep(tmp_path, data), "--log-dir", str(log_dir)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"eqsb3.sweep: error: {key}: ") and err.count("\n") == 1, err
    assert text in err
    assert not log_dir.exists()  # nothing left behind


def test_option_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write_sweep(tmp_path, {"configs": ["ball_eq"]})
    assert main(["--config", path, "--address", "auto", "--log-dir", str(tmp_path / "runs")]) == 2
    assert "eqsb3.sweep: error: --address: expected --backend ray" in capsys.readouterr().err
    assert main(["--config", path, "--max-concurrent", "0"]) == 2
    assert "--max-concurrent: expected a positive integer" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    assert main(["--config", path, "--backend", "ray", "--log-dir", str(tmp_path / "runs")]) == 2
    err = capsys.readouterr().err
    hint = 'pip install "eqsb3[ray]"'
    assert err == f"eqsb3.sweep: error: --backend: expected Ray to be installed for --backend ray: {hint}\n"
    assert not (tmp_path / "runs").exists()


def test_dry_run_lists_the_cells(
    local_sweep: SweepResult, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = write_sweep(tmp_path, SWEEP)
    assert main(["--config", path, "--log-dir", str(local_sweep.sweep_dir.parent), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 6
    assert lines[0].startswith("ball_eq/seed0\teq\t-\tdone: ")
    assert lines[4] == "broken/seed0\teq\talgo.kwargs.temperature=-1.0\tto run"


def test_shipped_sweep_config_is_valid() -> None:
    from eqsb3.sweep import load_sweep

    plan = load_sweep("compare_ball")
    assert plan.name == "compare_ball"
    assert {c.group for c in plan.cells} == {"ball_eq", "ball_qlearning", "ball_dqn"}
    assert len(plan.cells) == 15
    repo = Path(__file__).resolve().parents[1]
    assert (repo / "configs" / "compare_ball.yaml").read_bytes() == (
        repo / "eqsb3" / "configs" / "compare_ball.yaml"
    ).read_bytes()


def test_two_sweeps_never_share_a_folder(plan: SweepPlan, tmp_path: Path) -> None:
    from eqsb3.config import ConfigError
    from eqsb3.sweep import sweep_lock

    sweep_dir = tmp_path / plan.name
    sweep_dir.mkdir()
    with sweep_lock(sweep_dir), pytest.raises(ConfigError, match="expected no other sweep running"):
        run_sweep(plan, tmp_path)
    assert sorted(p.name for p in sweep_dir.iterdir()) == [".sweep.lock"]  # nothing ran


def test_the_self_organization_screen_and_the_mountaincar_pair() -> None:
    from eqsb3.sweep import load_sweep

    screen = load_sweep("screen_self_org")
    groups = {c.group: c for c in screen.cells}
    assert len(groups) == 15 and len(screen.cells) == 75  # the variants of the screen, 5 seeds each
    for cell in screen.cells:  # evaluated after the last trial (or at the end of a step budget)
        ev, budget = cell.config["callbacks"]["evaluation"], cell.config["budget"]["n_episodes"]
        assert budget in ev["at_trials"] and budget == (300 if cell.group.startswith("goalie") else 400)
    off = groups["ball_no_unification"].config["callbacks"]
    assert not off["unification"]["enabled"] and not off["growth"]["enabled"]
    paper = groups["goalie_paper_similarity_counter"].config["callbacks"]["unification"]
    assert (paper["a"], paper["gap_temperature"], paper["count_on"]) == (1.0, None, "reward")
    classic = {c.group: c.config for c in load_sweep("compare_classic").cells}
    fixed, grown = classic["mountaincar_fixed_gaussian"], classic["mountaincar_growth_merge"]
    assert fixed["algo"]["kwargs"]["learning_rate"] == grown["algo"]["kwargs"]["learning_rate"] == 0.5
    assert not fixed["callbacks"]["growth"]["enabled"] and not fixed["callbacks"]["unification"]["enabled"]
    assert grown["callbacks"]["growth"]["enabled"] and grown["callbacks"]["unification"]["enabled"]
    assert fixed["algo"]["policy_kwargs"]["grid"] == [8, 8] == grown["algo"]["policy_kwargs"]["grid"]
    # the runs of results/classic/: mountaincar_eq's settings before its T schedule, kept by the other groups
    groups = ["mountaincar_qlearning", "mountaincar_fixed_gaussian", "mountaincar_growth_merge"]
    for algo in (classic[g]["algo"] for g in [*groups, "mountaincar_growth_merge_value"]):
        assert (algo["kwargs"]["gamma"], algo["kwargs"]["temperature"]) == (1.0, 0.1)
        assert algo["policy_kwargs"]["width_scale"] == 1.15
    assert classic["mountaincar_qlearning"]["algo"]["kwargs"]["learning_rate"] == "lin_0.5"
    assert classic["mountaincar_eq"]["algo"]["kwargs"]["temperature"] == "lin_2.0_0.1_0.05"
    # likewise acrobot_qlearning keeps acrobot_eq's T and output from before d190f89
    before, now = classic["acrobot_qlearning"]["algo"], classic["acrobot_eq"]["algo"]
    assert (before["kwargs"]["temperature"], before["policy_kwargs"]["normalize_output"]) == (3.0, True)
    assert (now["kwargs"]["temperature"], now["policy_kwargs"]["normalize_output"]) == (8.0, False)


def test_dry_run_into_a_pipe_closed_early_prints_no_traceback(tmp_path: Path) -> None:
    import subprocess

    # the reader is gone before the sweep prints (as `| head` once it has its lines)
    argv = [sys.executable, "-m", "eqsb3.sweep", "--config", "compare_classic", "--dry-run"]
    proc = subprocess.Popen(
        [*argv, "--log-dir", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() == 1 and "Traceback" not in err and "BrokenPipeError" not in err
