"""``python -m eqsb3.tune``: Ray Tune + Optuna end to end, the local fallback, the objective, validation.

Only what runs a search needs Optuna (and Ray); checking a tune config needs neither, so the
validation tests run everywhere.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import TINY

from eqsb3.config import check_config, load_config
from eqsb3.evaluation import read_evaluations
from eqsb3.tune import TunePlan, TuneResult, load_tune, main, objective_of, parse_tune, run_tune

OPTUNA_MISSING = "Optuna is not installed (pip install 'eqsb3[ray]'; CI installs it)"
TUNE: dict[str, Any] = {
    "name": "tiny_tune",
    "config": "ball_eq",
    "seeds": [0, 1],
    "overrides": [*TINY, "callbacks.unification.log_figure=false", "callbacks.checkpoint.enabled=false"],
    "objective": {"after_trials": 4, "rule": "stochastic"},
    "space": {
        "callbacks.unification.a": {"type": "float", "low": 0.1, "high": 10.0, "log": True},
        "callbacks.unification.threshold": {"type": "float", "low": 0.001, "high": 0.5, "log": True},
        "callbacks.unification.min_basis": {"type": "int", "low": 1, "high": 8},
        "callbacks.unification.count_on": {"type": "categorical", "choices": ["reward", "step"]},
    },
    "n_trials": 4,
    "sampler": {
        "seed": 0,
        "n_startup_trials": 4,
    },  # all four from the seeded sampler: the same on both backends
}


@pytest.fixture(scope="module")
def plan() -> TunePlan:
    return parse_tune(TUNE)


@pytest.fixture(scope="module")
def ray_local() -> Any:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'eqsb3[ray]'; CI installs it)")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning")
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def local_tune(plan: TunePlan, tmp_path_factory: pytest.TempPathFactory) -> TuneResult:
    pytest.importorskip("optuna", reason=OPTUNA_MISSING)
    return run_tune(plan, tmp_path_factory.mktemp("local"), backend="local", max_concurrent=2)


def check_result(result: TuneResult, plan: TunePlan) -> None:
    """Four completed trials, each objective the mean of its runs' evaluations, and a loadable best config."""
    assert result.exit_status == 0
    assert [r["status"] for r in result.trials] == ["completed"] * 4
    for row in result.trials:
        assert len(row["run_dirs"]) == 2
        values = [objective_of(d, 4, "stochastic") for d in row["run_dirs"]]
        assert row["per_seed"] == pytest.approx(values)
        assert row["objective"] == pytest.approx(sum(values) / 2)
        for run_dir in map(Path, row["run_dirs"]):
            assert run_dir.parent.name == row["trial"] and run_dir.parent.parent == result.tune_dir
            run_config = load_config(str(run_dir / "config.yaml"))
            for key, value in row["params"].items():
                name = key.rsplit(".", 1)[1]
                assert getattr(run_config.callbacks.unification, name) == value, key
    best = result.best
    assert best is not None and best["objective"] == min(r["objective"] for r in result.trials)
    assert result.best_config == result.tune_dir / "best.yaml"
    config = check_config(load_config(str(result.best_config)))  # ready for python -m eqsb3.train
    assert config.name == "tiny_tune_best" and config.seeds == [0, 1]
    assert config.callbacks.unification.a == best["params"]["callbacks.unification.a"]
    assert config.callbacks.unification.count_on == best["params"]["callbacks.unification.count_on"]
    assert config.budget.n_episodes == 6 and config.logging.progress_bar is False  # the overrides, as tuned
    with open(result.tune_dir / "tune_trials.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and {"objective", "callbacks.unification.a", "seed_0", "seed_1"} <= set(rows[0])
    table = (result.tune_dir / "final_metrics.md").read_text()  # the report: one group per trial
    assert all(f"| {r['trial']} | eq | 2 |" in table for r in result.trials)


def test_ray_tune_runs_four_trials_and_writes_the_best_config(
    ray_local: Any, plan: TunePlan, local_tune: TuneResult, tmp_path: Path
) -> None:
    result = run_tune(plan, tmp_path, backend="ray")
    check_result(result, plan)
    assert json.loads((result.tune_dir / "tune_summary.json").read_text())["backend"] == "ray"
    proposals = sorted(tuple(sorted(r["params"].items())) for r in result.trials)
    assert proposals == sorted(tuple(sorted(r["params"].items())) for r in local_tune.trials)


def test_local_tune_with_optuna_alone(local_tune: TuneResult, plan: TunePlan) -> None:
    check_result(local_tune, plan)
    assert [r["trial"] for r in local_tune.trials] == [f"trial_{i:04d}" for i in range(4)]


def test_objective_reads_the_evaluation_after_n_trials(local_tune: TuneResult) -> None:
    run_dir = Path(local_tune.trials[0]["run_dirs"][0])
    rows = read_evaluations(run_dir / "evaluations.csv")
    (row,) = [r for r in rows if r["trials"] == 4 and r["rule"] == "greedy"]
    assert objective_of(run_dir, 4, "greedy") == row["mean_steps_to_goal"]
    with pytest.raises(ValueError, match="no greedy evaluation after 3 trials"):
        objective_of(run_dir, 3, "greedy")


# ----------------------------------------------------------------------------- validation
def write_tune(tmp_path: Path, **changes: Any) -> str:
    path = tmp_path / "tune.yaml"
    path.write_text(yaml.safe_dump({**TUNE, **changes}))
    return str(path)


@pytest.mark.parametrize(
    ("changes", "key", "text"),
    [
        ({"spcae": {}}, "spcae", "did you mean 'space'"),
        (
            {"space": {"callbacks.unification.tresh": {"low": 0.1, "high": 1.0}}},
            "callbacks.unification.tresh",
            "unknown key",
        ),
        (
            {"space": {"callbacks.unification.beta": {"low": 0.1, "high": 2.0}}},
            "callbacks.unification.beta",
            "[0, 1]",
        ),
        (
            {"space": {"callbacks.unification.a": {"low": 1.0, "high": 0.5}}},
            "space.callbacks.unification.a",
            "low < high",
        ),
        (
            {"space": {"callbacks.unification.a": {"low": 0.0, "high": 1.0, "log": True}}},
            "space.callbacks.unification.a.low",
            "positive",
        ),
        (
            {"space": {"callbacks.unification.a": {"type": "gaussian"}}},
            "space.callbacks.unification.a.type",
            "one of",
        ),
        ({"objective": {"after_trials": 3}}, "objective.after_trials", "evaluation point"),
        (  # ball_eq stops at 400 trials or 15k steps: "after its last trial" has no fixed count
            {"objective": {"after_trials": None, "rule": "greedy"}},
            "objective.after_trials",
            "budget.n_timesteps may end a run before budget.n_episodes",
        ),
        ({"config": "no_such_config"}, "config", "shipped config name"),
        ({"n_trials": 0}, "n_trials", "positive"),
        ({"sampler": {"n_startup_trials": -1}}, "sampler.n_startup_trials", "expected an integer >= 0"),
    ],
)
def test_config_errors_are_one_line(
    changes: dict[str, Any], key: str, text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log_dir = tmp_path / "runs"
    assert (
        main(["--config", write_tune(tmp_path, **changes), "--backend", "local", "--log-dir", str(log_dir)])
        == 2
    )
    err = capsys.readouterr().err
    assert err.startswith(f"eqsb3.tune: error: {key}: ") and err.count("\n") == 1, err
    assert text in err
    assert not log_dir.exists()


def test_missing_ray_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    assert main(["--config", write_tune(tmp_path), "--log-dir", str(tmp_path / "runs")]) == 2
    hint = 'pip install "eqsb3[ray]"'
    assert (
        capsys.readouterr().err
        == f"eqsb3.tune: error: --backend: expected Ray to be installed for --backend ray: {hint}\n"
    )


def test_missing_optuna_is_one_line_after_the_config_is_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "optuna", None)  # as if Optuna were not installed
    args = ["--backend", "local", "--log-dir", str(tmp_path / "runs")]
    assert main(["--config", write_tune(tmp_path, n_trials=0), *args]) == 2
    assert capsys.readouterr().err.startswith("eqsb3.tune: error: n_trials: ")  # the config first
    assert main(["--config", write_tune(tmp_path), *args]) == 2
    hint = 'pip install "eqsb3[ray]"'
    assert (
        capsys.readouterr().err
        == f"eqsb3.tune: error: --backend: expected Optuna to be installed for tuning: {hint}\n"
    )
    assert not (tmp_path / "runs").exists()


def test_the_objectives_rule_is_a_key_greedy_by_default() -> None:
    data = {k: v for k, v in TUNE.items() if k != "objective"} | {"objective": {"after_trials": 4}}
    assert parse_tune(data).spec.objective.rule == "greedy"
    assert parse_tune(TUNE).spec.objective.rule == "stochastic"
    # ball_eq is the greedy-safe config (its Boltzmann rule is not what it is for): tuned by greedy
    shipped = load_tune("tune_eq_ball")
    assert shipped.config_path.stem == "ball_eq" and shipped.spec.objective.rule == "greedy"


def test_set_goes_after_the_files_overrides_and_a_bad_one_is_still_reported(tmp_path: Path) -> None:
    from eqsb3.config import ConfigError

    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(TUNE))
    plan = load_tune(str(path), overrides=["budget.n_episodes=6"], seeds=[3])
    assert plan.overrides[-1] == "budget.n_episodes=6" and plan.spec.seeds == [3]
    path.write_text(yaml.safe_dump({**TUNE, "overrides": "budget.n_episodes=6"}))
    with pytest.raises(ConfigError, match=r"^overrides: expected a list"):
        load_tune(str(path), overrides=["budget.n_episodes=6"])


def test_shipped_tune_config_is_valid() -> None:
    plan = load_tune("tune_eq_ball", n_trials=3)
    assert plan.spec.n_trials == 3 and plan.spec.objective.after_trials == 50
    assert set(plan.space) == {
        f"callbacks.unification.{k}" for k in ("a", "b", "beta", "threshold", "gap_temperature")
    }
    repo = Path(__file__).resolve().parents[1]
    assert (repo / "configs" / "tune_eq_ball.yaml").read_bytes() == (
        repo / "eqsb3" / "configs" / "tune_eq_ball.yaml"
    ).read_bytes()


def test_a_finished_search_is_not_mixed_with_a_new_one(local_tune: TuneResult, plan: TunePlan) -> None:
    from eqsb3.config import ConfigError

    with pytest.raises(ConfigError, match="found a finished search"):
        run_tune(plan, local_tune.tune_dir.parent, backend="local")
