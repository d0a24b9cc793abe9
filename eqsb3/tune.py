"""``python -m eqsb3.tune``: search EQ's unification constants with Ray Tune + Optuna (TPE).

::

    python -m eqsb3.tune --config configs/tune_eq_ball.yaml --n-trials 40    # Ray Tune, local Ray
    python -m eqsb3.tune --config tune_eq_ball --address auto                # on an existing cluster
    python -m eqsb3.tune --config tune_eq_ball --backend local --n-trials 20 # Optuna alone, local pool
    python -m eqsb3.train --config runs/tune_eq_ball/best.yaml               # the best config, as is

A tune config is a YAML mapping (every key is optional)::

    name: null            # the tune folder under --log-dir; null: the tune file's stem
    config: ball_eq       # the training config to tune (a shipped name or a path)
    seeds: [0, 1, 2]      # every trial trains one run per seed; the objective is their mean
    set: {}               # overrides of every trial run (dotted keys, as the trainer's --set)
    overrides: []         # KEY=VALUE overrides applied after set (what --set adds)
    objective:
      after_trials: null  # the paper's metric after this many trials; null: budget.n_episodes.
                          # It must be an evaluation point (callbacks.evaluation.at_trials,
                          # or the budget's last trial with callbacks.evaluation.final)
      rule: greedy        # the rule the tuned config is meant to act by: greedy (argmax, SB3's
                          # predict(deterministic=True)) or stochastic (EQ: the Boltzmann rule, eq. 27)
    space:                # dotted key -> a distribution, applied after set and overrides
      callbacks.unification.a: {type: float, low: 0.1, high: 10.0, log: true}
      callbacks.unification.min_basis: {type: int, low: 1, high: 8}
      callbacks.unification.count_on: {type: categorical, choices: [reward, step]}
    n_trials: 20          # trials (--n-trials replaces it)
    sampler:
      seed: 0             # seed of the TPE sampler (null: not reproducible)
      n_startup_trials: 10  # random trials before TPE takes over

**The objective** of a trial is the paper's metric, mean steps to the goal after
``objective.after_trials`` trials by ``objective.rule``, read from each run's
``evaluations.csv`` and averaged over the seeds (lower is better). A trial's runs are ordinary
trainer runs in ``<log-dir>/<name>/trial_<id>/`` (TensorBoard and :mod:`eqsb3.report` open
the tune folder like a sweep's), which also gets ``tune_trials.csv`` / ``tune_summary.json``
(every trial's parameters, objective, per-seed values, run folders, error) and ``best.yaml``
(the best trial's full training config, ready for ``python -m eqsb3.train --config``).

**Backends.** ``ray`` (default): :class:`ray.tune.Tuner` with Optuna's TPE sampler through
``OptunaSearch``, one CPU per trial, on a new local Ray instance or with ``--address`` on a
cluster (with a shared log dir). ``local``: the same sampler through Optuna's ask-and-tell
interface on the worker processes of :mod:`eqsb3.sweep`, without Ray. Both need Optuna (the
``ray`` extra); checking a tune config does not.

Config errors are one line on stderr naming the key, exit status 2, before anything runs.
Exit status 0: a best config was written; 1: every trial failed; 130: interrupted.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

from eqsb3.config import Config, check_config, dump_config, find_config, from_dict
from eqsb3.evaluation import read_evaluations
from eqsb3.io import write_csv, write_json_atomic, write_text_atomic
from eqsb3.schema import (
    ConfigError,
    apply_overrides,
    build,
    check_folder_name,
    check_seeds,
    describe_value,
    format_override,
    parse_override,
    read_yaml,
)
from eqsb3.sweep import (
    RAY_INSTALL_HINT,
    Job,
    Outcome,
    add_backend_options,
    check_backend,
    default_workers,
    ray_session,
    run_local,
)

PROG = "eqsb3.tune"
EXIT_CONFIG_ERROR = 2
EXIT_ALL_FAILED = 1
EXIT_INTERRUPTED = 130
METRIC = "objective"
TRIAL_FIELDS: tuple[str, ...] = ("trial", "status", "objective", "params", "per_seed", "run_dirs", "error")


# ----------------------------------------------------------------------------- schema
@dataclass
class ParamSpace:
    """The distribution of one tuned key.

    :param type: ``float``, ``int`` or ``categorical``
    :param low: lower bound (``float``, ``int``), inclusive
    :param high: upper bound (``float``, ``int``), inclusive
    :param log: sample on a log scale (``float``, ``int``; needs ``low > 0``)
    :param choices: the values (``categorical``)
    """

    type: Literal["float", "int", "categorical"] = "float"
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: list[Any] | None = None


@dataclass
class ObjectiveConfig:
    """The paper's metric.

    :param after_trials: mean steps to the goal after this many trials (``None``: the budget's
        ``n_episodes``)
    :param rule: the action rule the tuned config is meant to be used with: ``greedy`` (the
        default, what ``predict(deterministic=True)`` and SB3's EvalCallback do) or
        ``stochastic`` (EQ: the paper's Boltzmann rule, eq. 27)
    """

    after_trials: int | None = None
    rule: Literal["greedy", "stochastic"] = "greedy"


@dataclass
class SamplerConfig:
    """Optuna's TPE sampler.

    :param seed: its seed (``None``: not reproducible)
    :param n_startup_trials: random trials before TPE models the results
    """

    seed: int | None = 0
    n_startup_trials: int = 10


@dataclass
class TuneConfig:
    """A whole tune config (see the module docstring).

    :param name: the tune folder under the log dir (``None``: the tune file's stem)
    :param config: the training config to tune
    :param seeds: the seeds of every trial
    :param set: overrides of every trial run (dotted key -> value)
    :param overrides: ``KEY=VALUE`` overrides after ``set`` (``--set`` appends here)
    :param objective: the metric
    :param space: dotted key -> :class:`ParamSpace` (as a mapping)
    :param n_trials: number of trials
    :param sampler: the TPE sampler
    """

    name: str | None = None
    config: str = "ball_eq"
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    set: dict[str, Any] = field(default_factory=dict)
    overrides: list[str] = field(default_factory=list)
    objective: ObjectiveConfig = field(default_factory=ObjectiveConfig)
    space: dict[str, Any] = field(default_factory=dict)
    n_trials: int = 20
    sampler: SamplerConfig = field(default_factory=SamplerConfig)


@dataclass
class TunePlan:
    """A validated tune config, ready to run.

    :param name: the tune folder's name
    :param spec: the tune config
    :param space: the parsed distributions
    :param trial_data: what a trial needs (see :func:`run_trial`): the base config's data,
        the fixed overrides, the seeds, the objective
    :param source: the tune file
    """

    name: str
    spec: TuneConfig
    space: dict[str, ParamSpace]
    trial_data: dict[str, Any]
    source: Path | None = None


@dataclass
class TuneResult:
    """What a search left behind.

    :param tune_dir: the tune folder
    :param trials: one row per trial (the keys of :data:`TRIAL_FIELDS`)
    :param best: the best row (``None`` when every trial failed)
    :param best_config: the path of ``best.yaml`` (``None`` likewise)
    :param interrupted: whether Ctrl-C stopped it
    """

    tune_dir: Path
    trials: list[dict[str, Any]]
    best: dict[str, Any] | None
    best_config: Path | None
    interrupted: bool = False

    @property
    def exit_status(self) -> int:
        """0 with a best config, 130 after Ctrl-C, else 1."""
        if self.interrupted:
            return EXIT_INTERRUPTED
        return 0 if self.best is not None else EXIT_ALL_FAILED


# ----------------------------------------------------------------------------- trials
def trial_config(
    trial_data: dict[str, Any], params: dict[str, Any], seed: int | None, name: str, for_run: bool = True
) -> Config:
    """The training config of one trial (and seed): base, ``set``, ``overrides``, then the params.

    :param trial_data: :attr:`TunePlan.trial_data`
    :param params: dotted key -> value
    :param seed: the seed (``None``: the tuned seeds)
    :param name: the config's name (the trial's folder)
    :param for_run: turn the progress bar off (trial runs run side by side)
    :return: the checked config
    :raises ConfigError: when the config is not valid
    """
    texts = [*trial_data["overrides"], *(format_override(k, v) for k, v in params.items())]
    if for_run:
        texts.append("logging.progress_bar=false")
    data = apply_overrides(trial_data["base"], texts)
    data["name"] = name
    data["seeds"] = [seed] if seed is not None else list(trial_data["seeds"])
    return check_config(from_dict(data, name=name))


def objective_of(run_dir: str | Path, after_trials: int, rule: str) -> float:
    """The paper's metric of one run: mean steps to the goal after ``after_trials`` trials.

    :param run_dir: the run folder (its ``evaluations.csv``)
    :param after_trials: the evaluation point
    :param rule: the action rule
    :return: the value
    :raises ValueError: when the run has no such evaluation
    """
    path = Path(run_dir) / "evaluations.csv"
    rows = read_evaluations(path) if path.is_file() else []
    values = [r["mean_steps_to_goal"] for r in rows if r["trials"] == after_trials and r["rule"] == rule]
    if not values:
        raise ValueError(f"no {rule} evaluation after {after_trials} trials in {path}")
    return float(values[-1])


def run_trial(trial_data: dict[str, Any], params: dict[str, Any], name: str, log_dir: str) -> dict[str, Any]:
    """Train one trial: one ordinary trainer run per seed; return the objective.

    :param trial_data: :attr:`TunePlan.trial_data`
    :param params: the sampled values (dotted key -> value)
    :param name: the trial's folder under ``log_dir``
    :param log_dir: the tune folder
    :return: ``objective`` (mean over the seeds), ``per_seed`` and ``run_dirs``
    :raises RuntimeError: when a run does not complete
    """
    from eqsb3.train import run

    values, run_dirs = [], []
    for seed in trial_data["seeds"]:
        config = trial_config(trial_data, params, seed, name)
        result = run(config, seed, log_dir)
        if result.status != "completed":
            raise KeyboardInterrupt if result.status == "interrupted" else RuntimeError(result.status)
        values.append(objective_of(result.run_dir, trial_data["after_trials"], trial_data["rule"]))
        run_dirs.append(str(result.run_dir))
    return {"objective": float(sum(values) / len(values)), "per_seed": values, "run_dirs": run_dirs}


# ----------------------------------------------------------------------------- loading
def _check_param(key: str, space: ParamSpace) -> list[Any]:
    """Check one distribution; return the values to try the config with (its extremes)."""
    where = f"space.{key}"
    if space.type == "categorical":
        if not space.choices:
            raise ConfigError(f"{where}.choices", "expected a non-empty list for a categorical, found none")
        return list(space.choices)
    for bound in ("low", "high"):
        value = getattr(space, bound)
        if value is None:
            raise ConfigError(f"{where}.{bound}", f"expected a number for a {space.type}, found null")
        if space.type == "int" and float(value) != int(value):
            raise ConfigError(f"{where}.{bound}", f"expected an integer for an int, found {value}")
    assert space.low is not None and space.high is not None
    if not space.low < space.high:
        raise ConfigError(where, f"expected low < high, found low {space.low}, high {space.high}")
    if space.log and space.low <= 0:
        raise ConfigError(f"{where}.low", f"expected a positive low with log: true, found {space.low}")
    if space.type == "int":
        return [int(space.low), int(space.high)]
    return [float(space.low), float(space.high)]


def parse_tune(data: dict[str, Any], name: str | None = None, source: Path | None = None) -> TunePlan:
    """Check a tune config and the configs its search space spans.

    The base config with ``set`` and ``overrides`` is checked like the trainer checks a config,
    and again with each distribution's bounds (or each choice), so a key or a range the
    trainer would reject is reported now.

    :param data: the mapping parsed from YAML
    :param name: the name when ``data`` has none
    :param source: the tune file (a relative ``config`` is also tried from its folder)
    :return: the plan
    :raises ConfigError: on the first problem (one line naming the key)
    """
    if not isinstance(data, dict):
        raise ConfigError("config", f"expected a mapping, found {describe_value(data)}")
    spec = build(TuneConfig, data, "")
    if spec.name is None:
        spec.name = name or "tune"
    check_folder_name("name", spec.name)
    check_seeds("seeds", spec.seeds)
    if spec.n_trials < 1:
        raise ConfigError("n_trials", f"expected a positive integer, found {spec.n_trials}")
    if spec.sampler.n_startup_trials < 0:
        raise ConfigError(
            "sampler.n_startup_trials", f"expected 0 or more, found {spec.sampler.n_startup_trials}"
        )
    if not spec.space:
        raise ConfigError("space", "expected at least one key to tune, found none")
    space = {key: build(ParamSpace, value, f"space.{key}") for key, value in spec.space.items()}
    candidate = Path(spec.config)
    if not candidate.is_file() and source is not None and (source.parent / candidate).is_file():
        path = (source.parent / candidate).resolve()
    else:
        try:
            path = find_config(spec.config).resolve()
        except ConfigError as exc:
            raise ConfigError("config", exc.message) from None
    base = read_yaml(path, key="config")
    fixed = [format_override(k, v) for k, v in spec.set.items()]
    for text in spec.overrides:
        parse_override(text)
    trial_data: dict[str, Any] = {
        "base": base,
        "overrides": [*fixed, *spec.overrides],
        "seeds": list(spec.seeds),
        "rule": spec.objective.rule,
        "after_trials": spec.objective.after_trials,
        "config_path": str(path),
    }
    try:
        config = trial_config(trial_data, {}, None, spec.name)
    except ConfigError as exc:
        raise ConfigError(exc.key, f"{exc.message} [in {spec.config} with set and overrides]") from None
    for key, param in space.items():
        for value in _check_param(key, param):
            try:
                trial_config(trial_data, {key: value}, None, spec.name)
            except ConfigError as exc:
                raise ConfigError(exc.key, f"{exc.message} [with space.{key} = {value!r}]") from None
    ev = config.callbacks.evaluation
    if not ev.enabled:
        raise ConfigError(
            "callbacks.evaluation.enabled", "expected true (the objective is an evaluation), found false"
        )
    if spec.objective.rule not in ev.rules:
        raise ConfigError(
            "objective.rule",
            f"expected one of callbacks.evaluation.rules {ev.rules}, found {spec.objective.rule!r}",
        )
    after = (
        spec.objective.after_trials if spec.objective.after_trials is not None else config.budget.n_episodes
    )
    if after is None or after < 1:
        raise ConfigError(
            "objective.after_trials",
            f"expected a positive integer (budget.n_episodes is null), found {after}",
        )
    points = set(ev.at_trials or ())
    if ev.final and config.budget.n_episodes is not None:
        points.add(config.budget.n_episodes)
    budget = config.budget.n_episodes
    if (budget is not None and after > budget) or after not in points:
        raise ConfigError(
            "objective.after_trials",
            f"expected an evaluation point ({', '.join(map(str, sorted(points))) or 'none'}: "
            f"callbacks.evaluation.at_trials up to budget.n_episodes {budget}), found {after}",
        )
    trial_data["after_trials"] = after
    return TunePlan(name=spec.name, spec=spec, space=space, trial_data=trial_data, source=source)


def load_tune(
    path_or_name: str,
    overrides: Sequence[str] = (),
    seeds: Sequence[int] | None = None,
    n_trials: int | None = None,
    name: str | None = None,
) -> TunePlan:
    """Load and check a tune config file.

    :param path_or_name: the file, or a shipped name (``tune_eq_ball``)
    :param overrides: ``--set`` overrides of every trial run
    :param seeds: replaces ``seeds``
    :param n_trials: replaces ``n_trials``
    :param name: replaces ``name``
    :return: the plan
    :raises ConfigError: on any problem
    """
    path = find_config(path_or_name).resolve()
    data = read_yaml(path)
    if overrides:
        existing = data.get("overrides")
        data["overrides"] = [*(existing if isinstance(existing, list) else []), *overrides]
    for key, value in (
        ("seeds", list(seeds) if seeds is not None else None),
        ("n_trials", n_trials),
        ("name", name),
    ):
        if value is not None:
            data[key] = value
    return parse_tune(data, name=path.stem, source=path)


# ----------------------------------------------------------------------------- search
def import_optuna() -> Any:
    """Import Optuna, or fail with the install hint.

    :return: the ``optuna`` module
    :raises ConfigError: (key ``--backend``) when it is missing
    """
    try:
        import optuna
    except ImportError:
        raise ConfigError(
            "--backend", f"expected Optuna to be installed for tuning: {RAY_INSTALL_HINT}"
        ) from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def distributions(space: dict[str, ParamSpace]) -> dict[str, Any]:
    """The Optuna distributions of a search space.

    :param space: dotted key -> distribution
    :return: dotted key -> :mod:`optuna.distributions` object
    """
    optuna = import_optuna()
    out: dict[str, Any] = {}
    for key, p in space.items():
        if p.type == "categorical":
            out[key] = optuna.distributions.CategoricalDistribution(list(p.choices or []))
        elif p.type == "int":
            out[key] = optuna.distributions.IntDistribution(int(p.low or 0), int(p.high or 0), log=p.log)
        else:
            out[key] = optuna.distributions.FloatDistribution(
                float(p.low or 0), float(p.high or 0), log=p.log
            )
    return out


def make_sampler(spec: TuneConfig) -> Any:
    """Optuna's TPE sampler of a tune config (``constant_liar`` for trials run side by side).

    :param spec: the tune config
    :return: a :class:`optuna.samplers.TPESampler`
    """
    optuna = import_optuna()
    return optuna.samplers.TPESampler(
        seed=spec.sampler.seed, n_startup_trials=spec.sampler.n_startup_trials, constant_liar=True
    )


def _ray_trainable(params: dict[str, Any], trial_data: dict[str, Any], log_dir: str) -> None:
    """A Ray Tune function trainable: one trial, reported once."""
    from ray import tune

    name = f"trial_{tune.get_context().get_trial_id()}"
    result = run_trial(trial_data, params, name, log_dir)
    metrics: dict[str, Any] = {METRIC: result["objective"], "group": name}
    metrics.update({f"seed_{s}": v for s, v in zip(trial_data["seeds"], result["per_seed"], strict=True)})
    metrics["run_dirs"] = json.dumps(result["run_dirs"])
    tune.report(metrics)


def _tune_ray(
    plan: TunePlan, tune_dir: Path, address: str | None, max_concurrent: int | None, say: Any
) -> tuple[list[dict[str, Any]], bool]:
    """Ray Tune + OptunaSearch; return the trial rows and whether it was interrupted."""
    limit = max_concurrent or (None if address is not None else default_workers())
    # Ray Tune's legacy console output honours verbose=0 (the newer one still prints its
    # banners); eqsb3 prints one line per trial itself. An explicit setting wins.
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    with ray_session(address, num_cpus=limit):
        from ray import tune
        from ray.tune.search.optuna import OptunaSearch

        searcher = OptunaSearch(
            space=distributions(plan.space), metric=METRIC, mode="min", sampler=make_sampler(plan.spec)
        )
        n_total = plan.spec.n_trials
        done = [0]

        class Progress(tune.Callback):
            def on_trial_complete(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
                done[0] += 1
                value = (trial.last_result or {}).get(METRIC)
                text = f"{value:.2f}" if isinstance(value, float) else str(value)
                say(f"[{done[0]}/{n_total}] trial_{trial.trial_id}: {text} ({_params_text(trial.config)})")

            def on_trial_error(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
                done[0] += 1
                say(f"[{done[0]}/{n_total}] trial_{trial.trial_id} failed ({_params_text(trial.config)})")

        trainable = tune.with_resources(
            functools.partial(_ray_trainable, trial_data=plan.trial_data, log_dir=str(tune_dir)), {"cpu": 1}
        )
        run_config = tune.RunConfig(
            name=f"{plan.name}_{datetime.now().strftime('%Y%m%d-%H%M%S')}",
            storage_path=str(tune_dir / "ray"),
            verbose=0,
            callbacks=[Progress()],
            failure_config=tune.FailureConfig(max_failures=0),
        )
        tune_config = tune.TuneConfig(search_alg=searcher, num_samples=n_total, max_concurrent_trials=limit)
        tuner = tune.Tuner(trainable, tune_config=tune_config, run_config=run_config)
        signums = [signal.SIGINT, *([signal.SIGUSR1] if hasattr(signal, "SIGUSR1") else [])]
        handlers = {signum: signal.getsignal(signum) for signum in signums}
        try:
            grid = tuner.fit()
        finally:  # Ray Tune installs its own handlers (Ctrl-C stops it) and leaves them in place
            if threading.current_thread() is threading.main_thread():
                for signum, handler in handlers.items():
                    if handler is not None:
                        signal.signal(signum, handler)
        rows = []
        for result in grid:
            metrics, params = result.metrics or {}, {k: (result.config or {}).get(k) for k in plan.space}
            row = {
                "trial": f"trial_{metrics.get('trial_id') or Path(str(result.path)).name}",
                "params": params,
            }
            if result.error is None and METRIC in metrics:
                row.update(trial=metrics.get("group") or row["trial"], status="completed", error=None)
                row.update(
                    objective=float(metrics[METRIC]), run_dirs=json.loads(metrics.get("run_dirs") or "[]")
                )
                row["per_seed"] = [metrics.get(f"seed_{s}") for s in plan.trial_data["seeds"]]
            else:
                error = _last_line(result.error) if result.error is not None else "no result (stopped)"
                row.update(status="failed", objective=None, per_seed=[], run_dirs=[], error=error)
            rows.append(row)
        return rows, len(rows) < n_total  # fewer results than trials: Ctrl-C stopped it


def _tune_local(
    plan: TunePlan, tune_dir: Path, max_concurrent: int | None, say: Any
) -> tuple[list[dict[str, Any]], bool]:
    """Optuna's ask-and-tell on the sweep's process pool; return the trial rows and whether interrupted."""
    optuna = import_optuna()
    study = optuna.create_study(direction="minimize", sampler=make_sampler(plan.spec))
    dists = distributions(plan.space)
    asked: dict[str, Any] = {}
    rows: dict[str, dict[str, Any]] = {}
    n_total = plan.spec.n_trials
    ended = [0]

    def jobs() -> Iterator[Job]:
        for _ in range(n_total):
            trial = study.ask(dists)
            name = f"trial_{trial.number:04d}"
            asked[name] = trial
            rows[name] = {"trial": name, "status": "pending", "params": dict(trial.params)}
            yield Job(name, run_trial, (plan.trial_data, dict(trial.params), name, str(tune_dir)))

    def on_done(job: Job, outcome: Outcome) -> None:
        trial = asked.get(job.key)
        row = rows.setdefault(job.key, {"trial": job.key, "params": {}})
        ended[0] += outcome.status != "cancelled"
        if outcome.status == "ok":
            row.update(status="completed", error=None, **outcome.value)
            study.tell(trial, outcome.value["objective"])
            text = f"{row['objective']:.2f} ({_params_text(row['params'])})"
            say(f"[{ended[0]}/{n_total}] {job.key}: {text}")
        else:
            row.update(status="failed" if outcome.status == "failed" else outcome.status, objective=None)
            row.update(error=outcome.error, per_seed=[], run_dirs=[])
            if trial is not None:
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
            if outcome.status == "failed":
                say(f"[{ended[0]}/{n_total}] {job.key} failed: {outcome.error}")

    interrupted = run_local(jobs(), on_done, max_workers=min(max_concurrent or default_workers(), n_total))
    return [rows[k] for k in sorted(rows)], interrupted


def _last_line(error: BaseException) -> str:
    """The last line of an error's text (a Ray task error's text ends with the original exception)."""
    lines = [line.strip() for line in str(error).strip().splitlines() if line.strip()]
    text = lines[-1] if lines else type(error).__name__
    return text if len(text) <= 300 else text[:297] + "..."


def _params_text(params: dict[str, Any]) -> str:
    parts = []
    for key, value in params.items():
        short = key.rsplit(".", 1)[-1]
        parts.append(f"{short}={value:.4g}" if isinstance(value, float) else f"{short}={value}")
    return ", ".join(parts)


def write_best(plan: TunePlan, best: dict[str, Any], path: Path, n_completed: int) -> Path:
    """Write the best trial's training config as a ready-to-run YAML.

    :param plan: the search
    :param best: the best trial's row
    :param path: the YAML file
    :param n_completed: trials that completed (for the header)
    :return: ``path``
    """
    config = trial_config(plan.trial_data, best["params"], None, f"{plan.name}_best", for_run=False)
    after, rule = plan.trial_data["after_trials"], plan.trial_data["rule"]
    rule_name = "Boltzmann/stochastic" if rule == "stochastic" else "greedy"
    lines = [
        f"Best of {n_completed} completed trials of python -m {PROG} --config {plan.source or plan.name}:",
        f"{best['trial']}: mean steps to the goal after {after} trials ({rule_name} rule), "
        f"{best['objective']:.3f} over seeds {plan.trial_data['seeds']}",
        "tuned:",
        *(f"  {k}: {v!r}" for k, v in best["params"].items()),
        f"Run it: python -m eqsb3.train --config {path}",
    ]
    write_text_atomic(path, dump_config(config, header="\n".join(lines)))
    return path


def _write_trials(tune_dir: Path, plan: TunePlan, rows: list[dict[str, Any]], info: dict[str, Any]) -> None:
    seeds = plan.trial_data["seeds"]
    table = [
        {
            **row,
            **(row.get("params") or {}),
            **{f"seed_{s}": v for s, v in zip(seeds, row.get("per_seed") or [], strict=False)},
        }
        for row in rows
    ]
    fields = ["trial", "status", "objective", *plan.space, *(f"seed_{s}" for s in seeds), "error"]
    write_csv(tune_dir / "tune_trials.csv", table, fields)
    write_json_atomic(tune_dir / "tune_summary.json", {**info, "trials": rows})


def run_tune(
    plan: TunePlan,
    log_dir: str | Path = "runs",
    backend: Literal["ray", "local"] = "ray",
    address: str | None = None,
    max_concurrent: int | None = None,
    quiet: bool = False,
) -> TuneResult:
    """Run the search, write the trials table and the best config.

    :param plan: a checked tune config (:func:`load_tune`)
    :param log_dir: the log dir; the tune folder is ``<log_dir>/<plan.name>``
    :param backend: ``ray`` (Ray Tune + OptunaSearch) or ``local`` (Optuna on a process pool)
    :param address: with ``ray``: the cluster to join (``None``: a new local instance)
    :param max_concurrent: trials running at once (default: the cores; on a cluster, no limit)
    :param quiet: print nothing but errors
    :return: the trials and the best
    :raises ConfigError: when Ray / Optuna are missing, an option is invalid, or the tune folder
        already holds a finished search
    """
    check_backend(backend, address, max_concurrent, choices=("ray", "local"))
    import_optuna()

    def say(text: str) -> None:
        if not quiet:
            print(f"{PROG}: {text}", flush=True)

    tune_dir = (Path(log_dir) / plan.name).resolve()
    if (tune_dir / "tune_summary.json").exists():
        raise ConfigError(
            "name",
            f"expected a new tune folder, found a finished search in {tune_dir} (pass --name or --log-dir)",
        )
    tune_dir.mkdir(parents=True, exist_ok=True)
    started = time.time()
    info: dict[str, Any] = {
        "tune": plan.name,
        "source": str(plan.source) if plan.source is not None else None,
        "config": plan.trial_data["config_path"],
        "backend": backend,
        "objective": {"after_trials": plan.trial_data["after_trials"], "rule": plan.trial_data["rule"]},
        "seeds": plan.trial_data["seeds"],
        "space": {k: vars(v) for k, v in plan.space.items()},
        "started": datetime.fromtimestamp(started).isoformat(timespec="seconds"),
    }
    say(
        f"{plan.name}: {plan.spec.n_trials} trials x {len(plan.trial_data['seeds'])} seeds of "
        f"{Path(plan.trial_data['config_path']).stem} on {backend}, minimizing mean steps to the goal after "
        f"{plan.trial_data['after_trials']} trials ({plan.trial_data['rule']}) -> {tune_dir}"
    )
    try:
        if backend == "ray":
            rows, interrupted = _tune_ray(plan, tune_dir, address, max_concurrent, say)
        else:
            rows, interrupted = _tune_local(plan, tune_dir, max_concurrent, say)
    except KeyboardInterrupt:
        rows, interrupted = [], True
    completed = [r for r in rows if r["status"] == "completed" and r.get("objective") is not None]
    best = min(completed, key=lambda r: r["objective"]) if completed else None
    best_path = None
    if best is not None:
        best_path = write_best(plan, best, tune_dir / "best.yaml", len(completed))
    info.update(
        finished=datetime.now().isoformat(timespec="seconds"),
        wall_time_s=round(time.time() - started, 3),
        best=best,
        best_config=str(best_path) if best_path is not None else None,
    )
    _write_trials(tune_dir, plan, rows, info)
    n_failed = sum(1 for r in rows if r["status"] == "failed")
    say(
        f"{plan.name}: {len(completed)} trials completed, {n_failed} failed -> {tune_dir / 'tune_trials.csv'}"
    )
    if best is not None:
        say(f"best: {best['trial']}: {best['objective']:.3f} ({_params_text(best['params'])}) -> {best_path}")
    return TuneResult(
        tune_dir=tune_dir, trials=rows, best=best, best_config=best_path, interrupted=interrupted
    )


# ----------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.tune``.

    :return: the parser
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        usage="python -m eqsb3.tune --config FILE|NAME [--n-trials N] [--backend ray|local] [--address ADDR] "
        "[--max-concurrent N] [--log-dir DIR] [--seed N ...] [--set KEY=VALUE ...]",
        description="Tune EQ's unification constants with Ray Tune + Optuna (TPE) on the paper's metric.",
        epilog="Shipped tune config: tune_eq_ball.",
    )
    parser.add_argument(
        "--config", required=True, metavar="FILE|NAME", help="the tune config (a file or a name)"
    )
    parser.add_argument("--n-trials", type=int, metavar="N", help="number of trials (replaces n_trials)")
    add_backend_options(parser, ("ray", "local"), "trials")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.tune``.

    :param argv: command-line arguments
    :return: exit status: 0 best config written, 1 every trial failed, 2 config error, 130 interrupted
    """
    args = build_parser().parse_args(argv)
    try:
        if args.n_trials is not None and args.n_trials < 1:
            raise ConfigError("--n-trials", f"expected a positive integer, found {args.n_trials}")
        check_backend(args.backend, args.address, args.max_concurrent, choices=("ray", "local"))
        plan = load_tune(
            args.config, overrides=args.set, seeds=args.seed, n_trials=args.n_trials, name=args.name
        )
        import_optuna()
        result = run_tune(
            plan, args.log_dir, backend=args.backend, address=args.address, max_concurrent=args.max_concurrent
        )
    except ConfigError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_CONFIG_ERROR
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return result.exit_status


if __name__ == "__main__":
    sys.exit(main())
