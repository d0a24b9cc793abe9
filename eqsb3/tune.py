"""``python -m eqsb3.tune``: search a training config's keys (EQ's unification constants) with Optuna's TPE.

::

    python -m eqsb3.tune --config configs/tune_eq_ball.yaml --n-trials 40    # trials as Ray tasks
    python -m eqsb3.tune --config tune_eq_ball --address auto                # on an existing cluster
    python -m eqsb3.tune --config tune_eq_ball --backend local --n-trials 20 # local worker processes
    python -m eqsb3.train --config runs/tune_eq_ball/best.yaml               # the best config, as is

The keys: ``configs/README.md``; the objective, the folder and the backends: README, "Tuning
EQ's unification constants". Exit status: 0 a best config was written, 1 every trial failed, 2
config error, 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

from eqsb3 import schema
from eqsb3.backends import Job, Outcome, add_backend_options, check_backend, import_extra, run_jobs
from eqsb3.config import Config, check_config, dump_config, from_dict
from eqsb3.io import write_csv, write_json_atomic, write_text_atomic
from eqsb3.report import RunInfo, pick, report_after
from eqsb3.schema import ConfigError, cli_error
from eqsb3.sweep import read_tool_config, resolve_config
from eqsb3.train import run

PROG = "eqsb3.tune"
EXIT_ALL_FAILED, EXIT_INTERRUPTED = 1, schema.EXIT_INTERRUPTED
BACKENDS = ("ray", "local")
TUNING = "for tuning"


# ----------------------------------------------------------------------------- schema
@dataclass
class ParamSpace:
    """One tuned key: ``float``, ``int`` (``low`` to ``high`` inclusive; ``log`` needs ``low > 0``) or
    ``categorical`` (``choices``)."""

    type: Literal["float", "int", "categorical"] = "float"
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: list[Any] | None = None

    def distribution(self, dist: Any) -> Any:
        """Its distribution from ``optuna.distributions`` (``dist``)."""
        if self.type == "categorical":
            return dist.CategoricalDistribution(list(self.choices or []))
        cls, cast = (dist.IntDistribution, int) if self.type == "int" else (dist.FloatDistribution, float)
        return cls(cast(self.low or 0), cast(self.high or 0), log=self.log)


@dataclass
class ObjectiveConfig:
    """Mean steps to the goal after ``after_trials`` trials (``None``: ``budget.n_episodes``) by ``rule``."""

    after_trials: int | None = None
    rule: Literal["greedy", "stochastic"] = "greedy"


@dataclass
class SamplerConfig:
    """Optuna's TPE sampler: its ``seed`` (``None``: not reproducible) and its random trials first."""

    seed: int | None = 0
    n_startup_trials: schema.NonNegativeInt = 10


@dataclass
class TuneConfig:
    """A whole tune config (its keys: ``configs/README.md``)."""

    name: str | None = None
    config: str = "ball_eq"
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    set: dict[str, Any] = field(default_factory=dict)
    overrides: list[str] = field(default_factory=list)
    objective: ObjectiveConfig = field(default_factory=ObjectiveConfig)
    space: dict[str, Any] = field(default_factory=dict)
    n_trials: schema.PositiveInt = 20
    sampler: SamplerConfig = field(default_factory=SamplerConfig)


@dataclass
class TunePlan:
    """A checked tune config (``spec.objective.after_trials`` resolved): its folder's name, the
    distributions, the base training config's file and data, the fixed overrides, the tune file."""

    name: str
    spec: TuneConfig
    space: dict[str, ParamSpace]
    config_path: Path
    base: dict[str, Any]
    overrides: list[str]
    source: Path | None = None


@dataclass
class TuneResult:
    """What a search left behind: the tune folder, one row per trial (``tune_summary.json``'s ``trials``), the
    best row and ``best.yaml`` (``None`` when every trial failed), whether Ctrl-C stopped it."""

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
    plan: TunePlan, params: dict[str, Any], seed: int | None, name: str, for_run: bool = True
) -> Config:
    """The training config of one trial (and seed): base, ``set``, ``overrides``, then the params.

    :raises ConfigError: when the config is not valid
    """
    texts = [*plan.overrides, *(schema.format_override(k, v) for k, v in params.items())]
    data = schema.apply_overrides(plan.base, [*texts, *(["logging.progress_bar=false"] if for_run else [])])
    data.update(name=name, seeds=[seed] if seed is not None else list(plan.spec.seeds))
    return check_config(from_dict(data, name=name))


def objective_of(run_dir: str | Path, after_trials: int, rule: str) -> float:
    """The paper's metric of one run: mean steps to the goal after ``after_trials`` trials.

    :raises ValueError: when the run has no such evaluation
    """
    path = Path(run_dir) / "evaluations.csv"
    row = pick(RunInfo("", path.parent, {}).evaluations(), trials=after_trials, rule=rule)
    if row is None:
        raise ValueError(f"no {rule} evaluation after {after_trials} trials in {path}")
    return float(row["mean_steps_to_goal"])


def run_trial(plan: TunePlan, params: dict[str, Any], name: str, log_dir: str) -> dict[str, Any]:
    """Train one trial, in a worker: one ordinary trainer run per seed.

    :raises RuntimeError: when a run does not complete
    """
    values, run_dirs = [], []
    objective = plan.spec.objective
    for seed in plan.spec.seeds:
        result = run(trial_config(plan, params, seed, name), seed, log_dir)
        if result.status != "completed":
            raise KeyboardInterrupt if result.status == "interrupted" else RuntimeError(result.status)
        values.append(objective_of(result.run_dir, objective.after_trials, objective.rule))  # type: ignore[arg-type]
        run_dirs.append(str(result.run_dir))
    return {"objective": float(sum(values) / len(values)), "per_seed": values, "run_dirs": run_dirs}


# ----------------------------------------------------------------------------- loading
def param_extremes(key: str, space: ParamSpace) -> list[Any]:
    """Check one distribution; return the values to try the config with (its extremes or choices).

    :raises ConfigError: on a missing or inverted bound, or no choices
    """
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
    low, high = float(space.low), float(space.high)  # type: ignore[arg-type]
    if not low < high:
        raise ConfigError(where, f"expected low < high, found low {space.low}, high {space.high}")
    if space.log and low <= 0:
        raise ConfigError(f"{where}.low", f"expected a positive low with log: true, found {space.low}")
    return [int(low), int(high)] if space.type == "int" else [low, high]


def parse_tune(data: dict[str, Any], name: str | None = None, source: Path | None = None) -> TunePlan:
    """Check a tune config, and the training configs its search space spans (the base with ``set``
    and ``overrides``, and again with each distribution's bounds or choices) like the trainer does.

    :raises ConfigError: on the first problem (one line naming the key)
    """
    spec = schema.build(TuneConfig, data)  # ("config: expected a mapping" for anything else)
    spec.name = spec.name if spec.name is not None else name or "tune"
    schema.check_folder_name("name", spec.name)
    schema.check_seeds("seeds", spec.seeds)
    if not spec.space:
        raise ConfigError("space", "expected at least one key to tune, found none")
    space = {key: schema.build(ParamSpace, value, f"space.{key}") for key, value in spec.space.items()}
    path = resolve_config(spec.config, "config", source.parent if source is not None else None)
    overrides = [*(schema.format_override(k, v) for k, v in spec.set.items()), *spec.overrides]
    base = schema.read_yaml(path, key="config")
    plan = TunePlan(spec.name, spec, space, path, base, overrides, source)
    try:
        config = trial_config(plan, {}, None, spec.name)
    except ConfigError as exc:
        raise ConfigError(exc.key, f"{exc.message} [in {spec.config} with set and overrides]") from None
    for key, param in space.items():
        for value in param_extremes(key, param):
            try:
                trial_config(plan, {key: value}, None, spec.name)
            except ConfigError as exc:
                raise ConfigError(exc.key, f"{exc.message} [with space.{key} = {value!r}]") from None
    ev, budget = config.callbacks.evaluation, config.budget.n_episodes
    if not ev.enabled:
        message = "expected true (the objective is an evaluation), found false"
        raise ConfigError("callbacks.evaluation.enabled", message)
    if spec.objective.rule not in ev.rules:
        message = f"expected one of callbacks.evaluation.rules {ev.rules}, found {spec.objective.rule!r}"
        raise ConfigError("objective.rule", message)
    after = spec.objective.after_trials if spec.objective.after_trials is not None else budget
    if spec.objective.after_trials is None and config.budget.n_timesteps is not None and budget is not None:
        message = "expected a number of trials (budget.n_timesteps may end a run before budget.n_episodes)"
        raise ConfigError("objective.after_trials", f"{message}, found null")
    if after is None or after < 1:
        message = f"expected a positive integer (budget.n_episodes is null), found {after}"
        raise ConfigError("objective.after_trials", message)
    points = set(ev.at_trials or ()) | ({budget} if ev.final and budget is not None else set())
    if (budget is not None and after > budget) or after not in points:
        message = (
            f"expected an evaluation point ({', '.join(map(str, sorted(points))) or 'none'}: "
            f"callbacks.evaluation.at_trials up to budget.n_episodes {budget}), found {after}"
        )
        raise ConfigError("objective.after_trials", message)
    spec.objective.after_trials = after
    return plan


def load_tune(
    path_or_name: str,
    overrides: Sequence[str] = (),
    seeds: Sequence[int] | None = None,
    n_trials: int | None = None,
    name: str | None = None,
) -> TunePlan:
    """Load and check a tune config file (or a shipped name such as ``tune_eq_ball``).

    :param overrides: ``--set`` overrides of every trial run
    :param seeds: replaces ``seeds``
    :param n_trials: replaces ``n_trials``
    :param name: replaces ``name``
    :raises ConfigError: on any problem
    """
    replaced = {"seeds": None if seeds is None else list(seeds), "n_trials": n_trials, "name": name}
    path, data = read_tool_config(path_or_name, overrides, **replaced)
    return parse_tune(data, name=path.stem, source=path)


# ----------------------------------------------------------------------------- search
def search(
    plan: TunePlan, tune_dir: Path, backend: str, address: str | None, max_concurrent: int | None, say: Any
) -> tuple[list[dict[str, Any]], bool]:
    """Optuna's ask-and-tell (TPE, ``constant_liar``), the trials run on :mod:`eqsb3.backends`."""
    optuna = import_extra("optuna", TUNING)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    seed, startup = plan.spec.sampler.seed, plan.spec.sampler.n_startup_trials
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup, constant_liar=True)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    dists = {key: p.distribution(optuna.distributions) for key, p in plan.space.items()}
    n_total = plan.spec.n_trials
    asked: dict[str, Any] = {}
    rows: dict[str, dict[str, Any]] = {}

    def jobs() -> Iterator[Job]:
        for _ in range(n_total):  # asked one at a time, when a worker is free
            trial = study.ask(dists)
            name = f"trial_{trial.number:04d}"
            asked[name] = trial
            rows[name] = {"trial": name, "status": "pending", "params": dict(trial.params)}
            yield Job(name, run_trial, (plan, dict(trial.params), name, str(tune_dir)))

    def on_done(job: Job, outcome: Outcome) -> None:
        row = rows[job.key]
        if outcome.status == "ok":
            row.update(status="completed", error=None, **outcome.value)
            study.tell(asked[job.key], outcome.value["objective"])
        else:
            row.update(status=outcome.status, objective=None, error=outcome.error, per_seed=[], run_dirs=[])
            study.tell(asked[job.key], state=optuna.trial.TrialState.FAIL)
        done = f"[{sum(r['status'] != 'pending' for r in rows.values())}/{n_total}] {job.key}"
        shown = (
            f"{k.rsplit('.', 1)[-1]}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
            for k, v in row["params"].items()
        )
        params = ", ".join(shown)
        if row["objective"] is not None:
            say(f"{done}: {row['objective']:.2f} ({params})")
        elif outcome.status == "failed":
            say(f"{done} failed: {outcome.error}")

    interrupted = run_jobs(jobs(), on_done, backend, address, max_concurrent)
    return [rows[k] for k in sorted(rows)], interrupted


def write_best(plan: TunePlan, best: dict[str, Any], path: Path, n_completed: int) -> Path:
    """Write the best trial's training config as a ready-to-run YAML."""
    config = trial_config(plan, best["params"], None, f"{plan.name}_best", for_run=False)
    after, rule = plan.spec.objective.after_trials, plan.spec.objective.rule
    lines = [
        f"Best of {n_completed} completed trials of python -m {PROG} --config {plan.source or plan.name}:",
        f"{best['trial']}: mean steps to the goal after {after} trials ({rule} rule), "
        f"{best['objective']:.3f} over seeds {plan.spec.seeds}",
        "tuned:",
        *(f"  {k}: {v!r}" for k, v in best["params"].items()),
        f"Run it: python -m eqsb3.train --config {path}",
    ]
    write_text_atomic(path, dump_config(config, header="\n".join(lines)))
    return path


def run_tune(
    plan: TunePlan,
    log_dir: str | Path = "runs",
    backend: Literal["ray", "local"] = "ray",
    address: str | None = None,
    max_concurrent: int | None = None,
) -> TuneResult:
    """Run the search, write the trials table and the best config.

    :param plan: a checked tune config (:func:`load_tune`)
    :param log_dir: the log dir; the tune folder is ``<log_dir>/<plan.name>``
    :param backend: ``ray`` (trials as Ray tasks) or ``local`` (worker processes)
    :param address: with ``ray``: the cluster to join (``None``: a new local instance)
    :param max_concurrent: trials running at once (default: the cores; on a cluster, no limit)
    :raises ConfigError: when Ray / Optuna are missing, an option is invalid, or the tune folder
        already holds a finished search
    """
    check_backend(backend, address, max_concurrent, choices=BACKENDS)
    import_extra("optuna", TUNING)
    tune_dir = (Path(log_dir) / plan.name).resolve()
    if (tune_dir / "tune_summary.json").exists():
        found = f"found a finished search in {tune_dir} (pass --name or --log-dir)"
        raise ConfigError("name", f"expected a new tune folder, {found}")
    tune_dir.mkdir(parents=True, exist_ok=True)

    say = functools.partial(print, f"{PROG}:", flush=True)
    started, seeds, objective = time.time(), plan.spec.seeds, plan.spec.objective
    info: dict[str, Any] = {"tune": plan.name, "source": str(plan.source) if plan.source else None}
    info.update(config=str(plan.config_path), backend=backend, seeds=seeds, objective=vars(objective))
    info.update(space={k: vars(v) for k, v in plan.space.items()})
    info["started"] = datetime.fromtimestamp(started).isoformat(timespec="seconds")
    what = f"{plan.spec.n_trials} trials x {len(seeds)} seeds of {plan.config_path.stem}"
    goal = f"mean steps to the goal after {objective.after_trials} trials ({objective.rule})"
    say(f"{plan.name}: {what} on {backend}, minimizing {goal} -> {tune_dir}")
    try:
        rows, interrupted = search(plan, tune_dir, backend, address, max_concurrent, say)
    except KeyboardInterrupt:
        rows, interrupted = [], True
    completed = [r for r in rows if r["status"] == "completed" and r.get("objective") is not None]
    best = min(completed, key=lambda r: r["objective"]) if completed else None
    best_path = write_best(plan, best, tune_dir / "best.yaml", len(completed)) if best is not None else None
    info["finished"] = datetime.now().isoformat(timespec="seconds")
    info["wall_time_s"] = round(time.time() - started, 3)
    info.update(best=best, best_config=str(best_path) if best_path is not None else None)
    seed_columns = [f"seed_{s}" for s in seeds]
    table = [r | r["params"] | dict(zip(seed_columns, r.get("per_seed") or [], strict=False)) for r in rows]
    fields = ["trial", "status", "objective", *plan.space, *seed_columns, "error"]
    table_path = tune_dir / "tune_trials.csv"
    write_csv(table_path, table, fields)
    write_json_atomic(tune_dir / "tune_summary.json", {**info, "trials": rows})
    n_failed = sum(1 for r in rows if r["status"] == "failed")
    say(f"{plan.name}: {len(completed)} trials completed, {n_failed} failed -> {table_path}")
    if best is not None:
        say(f"best: {best['trial']}: {best['objective']:.3f} ({best['params']}) -> {best_path}")
    if completed:  # the trials' learning curves and final metrics, as for a sweep
        report_after(tune_dir, PROG, say)
    return TuneResult(tune_dir, rows, best, best_path, interrupted)


# ----------------------------------------------------------------------------- CLI
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.tune``."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Tune a training config's keys with Optuna's TPE on the paper's metric (Ray or local).",
        epilog="Shipped tune config: tune_eq_ball.",
    )
    add_backend_options(parser, BACKENDS, "trials", "tune")
    parser.add_argument("--n-trials", type=int, metavar="N", help="number of trials (replaces n_trials)")
    args = parser.parse_args(argv)
    try:
        if args.n_trials is not None:
            schema.convert(args.n_trials, schema.PositiveInt, "--n-trials")
        check_backend(args.backend, args.address, args.max_concurrent, choices=BACKENDS)
        plan = load_tune(args.config, args.set, args.seed, args.n_trials, args.name)
        result = run_tune(plan, args.log_dir, args.backend, args.address, args.max_concurrent)
    except (ConfigError, KeyboardInterrupt) as exc:
        return cli_error(PROG, exc)
    return result.exit_status


if __name__ == "__main__":
    schema.run_cli(main)
