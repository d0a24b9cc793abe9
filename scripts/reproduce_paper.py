"""Reproduce the paper's experiments (sections 3 and 4) with the project's own trainer.

Every training run is an ordinary :func:`eqsb3.train.run` of a shipped config
(``eqsb3/configs/*.yaml``) with a few ``--set``-style overrides (evaluation points, number
of placements, budget, no progress bar): the same code path as ``python -m eqsb3.train``.
Independent runs (entry x seed) go to a process pool, one torch thread per worker.

::

    python scripts/reproduce_paper.py                       # the full run -> results/paper/
    python scripts/reproduce_paper.py --quick               # a small version -> results/paper_quick/
    python scripts/reproduce_paper.py --seeds 20 --placements 1000 --workers 2
    python scripts/reproduce_paper.py --analyze-only        # redo tables, plots, README from the runs
    python scripts/reproduce_paper.py --quick --tasks ball --entries eq_paper qlearning
    python scripts/reproduce_paper.py --quick --set env.kwargs.max_episode_steps=25  # tiny (tests)

What is measured
----------------
*Ball task* (section 3, ``eqsb3/BallChase-v0``): Q-learning (``ball_qlearning``: EQ with
a 4 x 4 rectangular basis, no unification), EQ as the paper has it (``ball_eq_paper``),
the shipped greedy-safe EQ (``ball_eq``, its settings read from the file) and SB3's DQN
(``ball_dqn``). Average steps to get the ball (a miss counts as the 200-step time limit)
after 10, 20, 30, 40, 50, 100, 150, 200 trials (plus a config's own later points, when its
budget is longer), each over ``--seeds`` training seeds and ``--placements`` random ball
placements, with 95 % t-intervals over the seeds; the scripted policy
(:func:`eqsb3_envs.scripted.ball_scripted_policy`, through :class:`eqsb3.evaluation.FunctionPolicy`)
on the same placements as the reference line; the number of basis functions after 0, 50,
100, 200 trials beside the paper's 16 / 4.2 / 2.8 / 2.5.

*Goalie task* (section 4, ``eqsb3/Goalie-v0``): the same entries with the goalie configs
(``goalie_qlearning``, ``goalie_eq_paper``, ``goalie_eq``, ``goalie_dqn``): the save rate,
the fraction of each shot's steps the goalie spends between ball and goal (the rewarded
band of eq. 32), the length of the saved shots, the number of basis functions over trials
and the final allocation over the angle axis with each function's greedy action.

*Robustness* (the paper's claim): the final model of every seed evaluated with sensor
noise and in a slightly different env than it trained on (see :data:`TASKS`).

*Action rules*: every evaluation is reported for both rules: ``stochastic``, the paper's
Boltzmann rule (eq. 27, seeded; for DQN it is epsilon-greedy at DQN's current epsilon),
and ``greedy`` (``deterministic=True``, what users and SB3's ``EvalCallback`` do).

Outputs (``--out``, default ``results/paper``, with ``--quick`` ``results/paper_quick``)
---------------------------------------------------------------------------------------
::

    README.md                 our numbers beside the paper's, and where they differ
    manifest.json             command, settings, commit, versions, wall time
    entries.csv               the compared entries: config, label, policy settings
    runs.csv                  one row per training run: seed, run folder, status, wall time
    evaluations_all.csv       every evaluation row of every run (+ n_basis, goalie metrics)
    ball_curves.csv           per entry, rule and trial count: mean and 95 % CI over seeds
    ball_basis.csv            basis functions after 0, 50, 100, 200 trials (+ the paper's)
    goalie_curves.csv         save rate, time between ball and goal, saved-shot length
    goalie_basis.csv          basis functions after given trials
    ball_allocation.csv, goalie_allocation.csv   final basis functions of every EQ / Q-learning
                              seed (centre, width, greedy action), ordered by centre
    basis_over_trials.csv     basis functions after every trial (mean and CI over seeds)
    scripted.csv              the scripted policies, every condition
    robustness.csv            final models under noise / other envs, per rule
    robustness_raw.csv        the same per seed (with the paired change from the as-trained env)
    ball_steps.png, ball_basis.png, ball_allocation.png,
    goalie_curves.png, goalie_basis.png, goalie_allocation.png, robustness.png
    runs/                     the trainer's run folders (git-ignored: large)

Re-running into the same ``--out`` reuses every run that completed with exactly the same
resolved config and seed (``--fresh`` retrains everything); a changed config file is
trained again.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import csv
import dataclasses
import inspect
import json
import math
import multiprocessing
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a file from a checkout: make eqsb3/envs importable
    sys.path.insert(0, str(REPO))

import eqsb3_envs.ball  # noqa: E402
import eqsb3_envs.goalie  # noqa: E402
from eqsb3.config import Config, check_config, load_config, to_dict  # noqa: E402
from eqsb3.evaluation import (  # noqa: E402
    CSV_FIELDS,
    FunctionPolicy,
    evaluate,
    make_eval_env,
    read_evaluations,
)
from eqsb3_envs import scripted  # noqa: E402

PROG = "reproduce_paper"
RULES: tuple[str, ...] = ("stochastic", "greedy")
CONFIDENCE = 0.95
#: The paper's evaluation points (section 3) and its Fig. 2 basis counts.
PAPER_TRIALS: tuple[int, ...] = (10, 20, 30, 40, 50, 100, 150, 200)
PAPER_BASIS: dict[int, float] = {0: 16.0, 50: 4.2, 100: 2.8, 200: 2.5}
#: The paper's final goalie allocation (section 4.2), ordered by the angle x.
PAPER_GOALIE_PATTERN: tuple[str, ...] = ("left fast", "left slow", "right slow", "right fast")


# ----------------------------------------------------------------------------- what is compared
@dataclasses.dataclass(frozen=True)
class Entry:
    """One compared learner: a shipped config and how the report names it.

    :param key: short id (``eq_paper``), unique within a task
    :param config: shipped config name (``ball_eq_paper``) or a YAML path
    :param label: the name in tables and plots
    """

    key: str
    config: str
    label: str


@dataclasses.dataclass(frozen=True)
class Condition:
    """An evaluation env for the robustness test: the training env with other kwargs.

    :param key: short id
    :param label: the name in tables and plots
    :param kwargs: env kwargs set on top of the config's ``env.kwargs``
    """

    key: str
    label: str
    kwargs: dict[str, Any]


@dataclasses.dataclass(frozen=True)
class Task:
    """One of the paper's two experiments.

    :param name: ``ball`` or ``goalie``
    :param title: a heading
    :param env_id: the Gymnasium id
    :param entries: the learners compared
    :param trials: evaluation points of the full run (trials)
    :param quick_trials: evaluation points of ``--quick``
    :param basis_trials: trial counts of the basis-function table
    :param conditions: robustness conditions (the first is the nominal env)
    :param scripted: the hand-written reference policy
    :param action_names: names of the five actions
    :param axis_labels: names of the observation axes
    """

    name: str
    title: str
    env_id: str
    entries: tuple[Entry, ...]
    trials: tuple[int, ...]
    quick_trials: tuple[int, ...]
    basis_trials: tuple[int, ...]
    conditions: tuple[Condition, ...]
    scripted: Callable[[np.ndarray], int]
    action_names: tuple[str, ...]
    axis_labels: tuple[str, ...]


TASKS: dict[str, Task] = {
    "ball": Task(
        name="ball",
        title="Ball task (section 3)",
        env_id="eqsb3/BallChase-v0",
        entries=(
            Entry("qlearning", "ball_qlearning", "Q-learning (4x4 rectangular)"),
            Entry("eq_paper", "ball_eq_paper", "EQ (paper)"),
            Entry("eq_greedy_safe", "ball_eq", "EQ (greedy-safe)"),
            Entry("dqn", "ball_dqn", "DQN"),
        ),
        trials=PAPER_TRIALS,
        quick_trials=(10, 50, 100, 200),
        basis_trials=(0, 50, 100, 200),
        conditions=(
            Condition("nominal", "as trained", {}),
            Condition("noise_0.05", "sensor noise 0.05", {"sensor_noise": 0.05}),
            Condition("noise_0.1", "sensor noise 0.1", {"sensor_noise": 0.1}),
            Condition("fov_120", "field of view 120° (trained 90°)", {"fov_deg": 120.0}),
            Condition("speed_0.15", "linear speed 0.15 (trained 0.1)", {"linear_speed": 0.15}),
        ),
        scripted=scripted.ball_scripted_policy,
        action_names=eqsb3_envs.ball.ACTION_NAMES,
        axis_labels=("ball's image position obs[0] (-1 left, +1 right)", "distance cue obs[1]"),
    ),
    "goalie": Task(
        name="goalie",
        title="Goalie task (section 4)",
        env_id="eqsb3/Goalie-v0",
        entries=(
            Entry("qlearning", "goalie_qlearning", "Q-learning (8 rectangular cells)"),
            Entry("eq_paper", "goalie_eq_paper", "EQ (paper)"),
            Entry("eq_shipped", "goalie_eq", "EQ (goalie_eq.yaml)"),
            Entry("dqn", "goalie_dqn", "DQN"),
        ),
        trials=(*PAPER_TRIALS, 300),
        quick_trials=(10, 50, 100, 200),
        basis_trials=(0, 50, 100, 200, 300),
        conditions=(
            Condition("nominal", "as trained", {}),
            Condition("noise_5", "sensor noise 5°", {"sensor_noise": 5.0}),
            Condition("noise_10", "sensor noise 10°", {"sensor_noise": 10.0}),
            Condition(
                "slow_goalie",
                "goalie speeds 0.01/0.03 (trained 0.015/0.04)",
                {"slow_speed": 0.01, "fast_speed": 0.03},
            ),
            Condition(
                "fast_shots",
                "shot speeds 0.07-0.15 (trained 0.05-0.12)",
                {"shot_speed_range": [0.07, 0.15]},
            ),
        ),
        scripted=scripted.goalie_scripted_policy,
        action_names=eqsb3_envs.goalie.ACTION_NAMES,
        axis_labels=("ball-goal angle x (degrees)",),
    ),
}
RULE_LABELS: dict[str, str] = {
    "stochastic": "Boltzmann rule (eq. 27, the paper's; DQN: ε-greedy)",
    "greedy": "greedy rule (argmax, deterministic=True)",
}
ENTRY_STYLE: dict[str, tuple[str, str]] = {  # key -> (colour, marker)
    "qlearning": ("tab:orange", "s"),
    "eq_paper": ("tab:blue", "o"),
    "eq_greedy_safe": ("tab:green", "^"),
    "eq_shipped": ("tab:green", "^"),
    "dqn": ("tab:purple", "D"),
}


# ----------------------------------------------------------------------------- statistics
def t_quantile(p: float, df: int) -> float:
    """Quantile of Student's t distribution (no SciPy: bisection on a numerically
    integrated CDF, accurate to about 1e-6 for ``df >= 1``).

    :param p: probability in (0.5, 1)
    :param df: degrees of freedom (>= 1)
    :return: ``t`` with ``P(T <= t) = p``
    """
    if not 0.5 < p < 1.0 or df < 1:
        raise ValueError(f"need 0.5 < p < 1 and df >= 1, got p={p}, df={df}")
    log_norm = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)

    def cdf(t: float) -> float:
        # substitute t = tan(u): the integrand is smooth and the interval finite
        u = np.linspace(0.0, math.atan(t), 4001)
        x = np.tan(u)
        f = np.exp(log_norm - (df + 1) / 2 * np.log1p(x * x / df)) / np.cos(u) ** 2
        h = u[1] - u[0]
        simpson = h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())
        return 0.5 + float(simpson)

    lo, hi = 0.0, 1.0
    while cdf(hi) < p:
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cdf(mid) < p else (lo, mid)
    return 0.5 * (lo + hi)


def mean_ci(values: Iterable[float], confidence: float = CONFIDENCE) -> tuple[float, float, float, int]:
    """Mean and t-interval over independent values (NaNs dropped).

    :param values: one value per seed
    :param confidence: the interval's coverage
    :return: ``(mean, low, high, n)``; with one value the interval is the value itself,
        with none everything is NaN
    """
    x = np.asarray([v for v in values if v is not None and not math.isnan(v)], dtype=np.float64)
    n = len(x)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(x.mean())
    if n == 1:
        return mean, mean, mean, 1
    half = t_quantile(0.5 + confidence / 2, n - 1) * float(x.std(ddof=1)) / math.sqrt(n)
    return mean, mean - half, mean + half, n


def fmt_ci(
    mean: float,
    lo: float,
    hi: float,
    digits: int = 1,
    scale: float = 1.0,
    bounds: tuple[float, float] | None = None,
) -> str:
    """``mean [lo, hi]`` for a table.

    :param mean: the mean
    :param lo: lower bound
    :param hi: upper bound
    :param digits: decimals
    :param scale: multiply first (100 for percentages)
    :param bounds: the metric's range (before scaling): the interval is clipped to it
    :return: the text (``-`` for NaN)
    """
    if math.isnan(mean):
        return "-"
    if bounds is not None:
        lo, hi = max(lo, bounds[0]), min(hi, bounds[1])
    if math.isclose(lo, hi) and math.isclose(lo, mean):
        return f"{mean * scale:.{digits}f}"
    return f"{mean * scale:.{digits}f} [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}]"


def metric_bounds(metric: str, limit: int) -> tuple[float, float] | None:
    """The natural range of a metric (rates in [0, 1], steps in [0, time limit]); the
    t-intervals of the tables and plots are clipped to it (the CSVs keep them unclipped).

    :param metric: the metric's name
    :param limit: the time limit
    :return: ``(low, high)``, or ``None`` for an unbounded metric (changes ``delta_*``)
    """
    if metric in ("success_rate", "save_rate", "between_fraction"):
        return (0.0, 1.0)
    if metric in ("steps", "saved_length"):
        return (0.0, float(limit))
    return None


# ----------------------------------------------------------------------------- configs
@dataclasses.dataclass
class Plan:
    """Everything the run depends on, decided from the command line.

    :param out: the output folder
    :param tasks: task names to run
    :param entries: entry keys to run (all when empty)
    :param seeds: training seeds
    :param placements: evaluation episodes (random placements) per evaluation and rule
    :param trials: evaluation points per task
    :param extend: let a config whose own budget is longer than the last point run it out
        (with its own later evaluation points)
    :param overrides: ``KEY=VALUE`` overrides of every training config (``--set``)
    :param workers: processes
    :param quick: the small version
    """

    out: Path
    tasks: list[str]
    entries: list[str]
    seeds: list[int]
    placements: int
    trials: dict[str, list[int]]
    extend: bool
    overrides: list[str]
    workers: int
    quick: bool


def build_config(task: Task, entry: Entry, plan: Plan) -> Config:
    """The training config of an entry: the shipped file plus the reproduction's overrides.

    :param task: the task
    :param entry: the entry
    :param plan: the plan
    :return: a checked config (``seeds`` not set; :func:`eqsb3.train.run` sets them)
    """
    base = load_config(entry.config, overrides=plan.overrides)
    points = list(plan.trials[task.name])
    budget = max(points)
    if plan.extend:
        own_budget = base.budget.n_episodes or budget
        budget = max(budget, own_budget)
        own_points = base.callbacks.evaluation.at_trials or []
        points = sorted(set(points) | {p for p in own_points if max(plan.trials[task.name]) < p <= budget})
    overrides = [
        f"budget.n_episodes={budget}",
        "budget.n_timesteps=null",
        f"callbacks.evaluation.at_trials={json.dumps(points)}",
        f"callbacks.evaluation.n_episodes={plan.placements}",
        "callbacks.evaluation.rules=[greedy, stochastic]",
        "callbacks.evaluation.enabled=true",
        "callbacks.evaluation.every_steps=null",
        "logging.progress_bar=false",
        "logging.log_interval=1",
        *plan.overrides,
    ]
    config = load_config(entry.config, overrides=overrides)
    return check_config(config)


def _defaults(cls: type) -> dict[str, Any]:
    """Keyword defaults of a class's constructor, following ``**kwargs`` up its bases.

    :param cls: a class
    :return: name -> default
    """
    out: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        with contextlib.suppress(TypeError, ValueError):
            for name, param in inspect.signature(init).parameters.items():
                if param.default is not inspect.Parameter.empty:
                    out[name] = param.default
    return out


def config_identity(config: Config) -> dict[str, Any]:
    """The parts of a checked config that decide a run's outcome (no name, seeds, resume),
    with the algorithm's and the policy's constructor defaults filled in, so that a config
    that spells out a default equals one that leaves it out.

    :param config: a checked config (``algo.policy`` resolved)
    :return: plain data, comparable with ``==``
    """
    from eqsb3.config import resolve_algorithm, resolve_policy

    data = to_dict(config)
    for key in ("name", "seeds", "resume"):
        data.pop(key, None)
    data["logging"].pop("progress_bar", None)
    algo_cls = resolve_algorithm(config.algo.name)
    algo_defaults = _defaults(algo_cls)
    data["algo"]["kwargs"] = {**algo_defaults, **data["algo"]["kwargs"]}
    if config.algo.policy is not None:
        policy_cls = resolve_policy(algo_cls, config.algo.policy)
        policy_defaults = _defaults(policy_cls)
        data["algo"]["policy_kwargs"] = {**policy_defaults, **data["algo"]["policy_kwargs"]}
    return json.loads(json.dumps(data, default=repr))


def time_limit(env_id: str, kwargs: dict[str, Any]) -> int:
    """The time limit of ``gym.make(env_id, **kwargs)``.

    :param env_id: the env id
    :param kwargs: its kwargs
    :return: ``max_episode_steps``
    """
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    try:
        assert env.spec is not None and env.spec.max_episode_steps is not None
        return int(env.spec.max_episode_steps)
    finally:
        env.close()


def initial_basis(config: Config, env_id: str) -> int | None:
    """Number of basis functions an EQ policy starts with (``None`` for other algorithms).

    :param config: the config
    :param env_id: the env id
    :return: the grid's cell count
    """
    if config.algo.name != "eq":
        return None
    grid = config.algo.policy_kwargs.get("grid")
    if config.algo.policy_kwargs.get("centers") is not None:
        return len(config.algo.policy_kwargs["centers"])
    if grid is None:
        import gymnasium as gym

        from eqsb3.policies import DEFAULT_CELLS_PER_AXIS

        env = gym.make(env_id, **config.env.kwargs)
        d = int(env.observation_space.shape[0])
        env.close()
        return int(DEFAULT_CELLS_PER_AXIS**d)
    return int(np.prod(grid))


# ----------------------------------------------------------------------------- one job (a worker)
@dataclasses.dataclass
class Job:
    """One training run and the robustness evaluation of its final model.

    :param task: task name
    :param entry: entry key
    :param config: the checked training config
    :param seed: the training seed
    :param runs_dir: the trainer's ``log_dir``
    :param placements: episodes per robustness evaluation and rule
    :param conditions: robustness conditions
    :param reuse: a completed run folder to reuse (no training)
    """

    task: str
    entry: str
    config: Config
    seed: int
    runs_dir: Path
    placements: int
    conditions: tuple[Condition, ...]
    reuse: Path | None = None


@dataclasses.dataclass
class JobResult:
    """What a job reports back.

    :param task: task name
    :param entry: entry key
    :param seed: the seed
    :param run_dir: the run folder (``None`` when it failed before having one)
    :param status: ``completed``, ``reused``, ``interrupted`` or ``failed``
    :param wall_time: seconds spent in the job
    :param error: a one-line error
    """

    task: str
    entry: str
    seed: int
    run_dir: Path | None
    status: str
    wall_time: float
    error: str = ""


ROBUST_FIELDS: tuple[str, ...] = ("condition", "env_kwargs", *CSV_FIELDS)


def load_model(run_dir: Path, config: Config) -> Any:
    """The final model of a run (``model.zip``), loaded with its algorithm class.

    :param run_dir: the run folder
    :param config: its config
    :return: the model
    """
    from eqsb3.config import resolve_algorithm

    return resolve_algorithm(config.algo.name).load(run_dir / "model.zip", device="cpu")


def robustness_rows(
    predictor: Any, config: Config, conditions: Sequence[Condition], placements: int, trials: int | str = ""
) -> list[dict[str, Any]]:
    """Evaluate a model (or a :class:`FunctionPolicy`) in every condition by both rules,
    by the protocol of :mod:`eqsb3.evaluation` with the config's evaluation seed and envs.

    :param predictor: anything with SB3's ``predict``
    :param config: the training config (env id and kwargs, evaluation seed and ``n_envs``)
    :param conditions: the conditions
    :param placements: episodes per evaluation
    :param trials: the trial count to write in the rows
    :return: one row per condition and rule (``condition``, ``env_kwargs`` and CSV_FIELDS)
    """
    ev = config.callbacks.evaluation
    rows = []
    for condition in conditions:
        kwargs = {**config.env.kwargs, **condition.kwargs}
        env = make_eval_env(config.env.id, kwargs, n_envs=ev.n_envs, seed=ev.seed)
        try:
            for rule in RULES:
                result = evaluate(predictor, env, placements, rule, ev.seed)  # type: ignore[arg-type]
                row = result.row(None, 0)
                row["trials"] = trials
                rows.append({"condition": condition.key, "env_kwargs": json.dumps(condition.kwargs), **row})
        finally:
            env.close()
    return rows


def write_csv(path: Path, rows: Sequence[dict[str, Any]], fields: Sequence[str] | None = None) -> None:
    """Write rows as CSV (through a temporary file renamed over ``path``).

    :param path: the file
    :param rows: mappings
    :param fields: column order (default: the keys of the first row, then any new ones)
    """
    if fields is None:
        keys: dict[str, None] = {}
        for row in rows:
            keys.update(dict.fromkeys(row))
        fields = list(keys)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(fields), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row.get(k)) for k in fields})
    os.replace(tmp, path)


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    if isinstance(value, Path):
        return str(value)
    return value


def run_job(job: Job) -> JobResult:
    """Train one seed of one entry with :func:`eqsb3.train.run` (unless a completed run is
    reused), then evaluate its final model under every robustness condition.

    Writes ``robustness.csv`` into the run folder.

    :param job: the job
    :return: its result (exceptions are caught and reported as ``failed``)
    """
    from eqsb3.train import run

    started = time.time()
    run_dir: Path | None = job.reuse
    try:
        status = "reused"
        if run_dir is None:
            result = run(job.config, job.seed, job.runs_dir)
            run_dir, status = result.run_dir, result.status
            if status != "completed":
                return JobResult(job.task, job.entry, job.seed, run_dir, status, time.time() - started)
        robust = run_dir / "robustness.csv"
        if not robust.is_file():
            model = load_model(run_dir, job.config)
            trials = json.loads((run_dir / "status.json").read_text())["trials"]
            rows = robustness_rows(model, job.config, job.conditions, job.placements, trials)
            write_csv(robust, rows, ROBUST_FIELDS)
        return JobResult(job.task, job.entry, job.seed, run_dir, status, time.time() - started)
    except KeyboardInterrupt:
        return JobResult(job.task, job.entry, job.seed, run_dir, "interrupted", time.time() - started)
    except Exception as exc:
        text = " ".join(f"{type(exc).__name__}: {exc}".split())[:300]
        return JobResult(job.task, job.entry, job.seed, run_dir, "failed", time.time() - started, text)


def _init_worker() -> None:
    """Pool worker set-up: one torch thread (tiny networks; threads only fight for the cores)."""
    with contextlib.suppress(ImportError):
        import torch

        torch.set_num_threads(1)


def find_completed_run(runs_dir: Path, config: Config, seed: int) -> Path | None:
    """The newest completed run of ``config`` and ``seed`` under ``runs_dir``, if any.

    A run matches when its ``status.json`` says ``completed`` for this seed, its
    ``model.zip`` exists and its ``config.yaml`` resolves to the same config.

    :param runs_dir: the trainer's log dir
    :param config: the checked config
    :param seed: the seed
    :return: the run folder or ``None``
    """
    assert config.name is not None
    folder = runs_dir / config.name
    if not folder.is_dir():
        return None
    want = config_identity(config)
    for run_dir in sorted(folder.iterdir(), reverse=True):
        status_file = run_dir / "status.json"
        if not (status_file.is_file() and (run_dir / "model.zip").is_file()):
            continue
        try:
            status = json.loads(status_file.read_text())
            if status.get("status") != "completed" or status.get("seed") != seed:
                continue
            theirs = load_config(str(run_dir / "config.yaml"))
        except Exception:
            continue
        if theirs.algo.policy is None:
            theirs.algo.policy = config.algo.policy
        if config_identity(theirs) == want:
            return run_dir
    return None


def run_jobs(jobs: list[Job], workers: int) -> list[JobResult]:
    """Run jobs in a process pool (in this process with one worker), printing progress.

    :param jobs: the jobs, longest first for a balanced pool
    :param workers: processes
    :return: the results, in the order they finished
    """
    results: list[JobResult] = []
    total = len(jobs)

    def report(res: JobResult) -> None:
        results.append(res)
        where = res.run_dir.name if res.run_dir is not None else "-"
        extra = f": {res.error}" if res.error else ""
        print(
            f"{PROG}: [{len(results)}/{total}] {res.task} {res.entry} seed {res.seed} "
            f"{res.status} in {res.wall_time:.0f} s ({where}){extra}",
            flush=True,
        )

    if workers <= 1:
        _init_worker()
        for job in jobs:
            report(run_job(job))
        return results
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker) as pool:
        futures = {pool.submit(run_job, job): job for job in jobs}
        try:
            for future in concurrent.futures.as_completed(futures):
                job = futures[future]
                try:
                    report(future.result())
                except Exception as exc:  # a worker killed by the OS, a pickling error, ...
                    report(JobResult(job.task, job.entry, job.seed, None, "failed", 0.0, repr(exc)[:300]))
        except KeyboardInterrupt:
            for future in futures:
                future.cancel()
            raise
    return results


def job_cost(job: Job) -> float:
    """A rough relative cost, to start the longest jobs first."""
    cost = float(job.config.budget.n_episodes or 1)
    if job.config.algo.name != "eq":
        cost *= 5.0  # a gradient step per env step
    if job.task == "ball":
        cost *= 2.0
    return 0.0 if job.reuse is not None else cost


# ----------------------------------------------------------------------------- reading the runs back
def read_basis_per_trial(run_dir: Path) -> dict[int, int]:
    """``eq/n_basis`` after each trial, from the run's ``progress.csv`` (SB3's CSV logger:
    one row per finished episode with ``log_interval: 1``, holding ``time/episodes``).

    :param run_dir: the run folder
    :return: trials -> number of basis functions (empty for non-EQ runs)
    """
    path = run_dir / "progress.csv"
    out: dict[int, int] = {}
    if not path.is_file():
        return out
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            episodes, n_basis = row.get("time/episodes"), row.get("eq/n_basis")
            if episodes and n_basis:
                out[int(float(episodes))] = int(float(n_basis))
    return out


def basis_at(per_trial: dict[int, int], trials: int, initial: int | None) -> float:
    """Basis functions after ``trials`` trials: the last record at or before it.

    :param per_trial: from :func:`read_basis_per_trial`
    :param trials: the trial count
    :param initial: the count before training (``None``: not an EQ run)
    :return: the count (NaN when unknown)
    """
    if initial is None:
        return math.nan
    known = [t for t in per_trial if t <= trials]
    return float(per_trial[max(known)]) if known else float(initial)


def goalie_metrics(row: dict[str, Any], limit: int) -> dict[str, float]:
    """The goalie's metrics from one evaluation row.

    - ``save_rate``: the success rate (``is_success``: with the default ``shot_spread = 1``
      every shot is on target and a success is a save);
    - ``between_fraction``: rewarded steps per step, i.e. the fraction of the shot the goalie
      spends between ball and goal (eq. 32: ``|180 - x| < 20``);
    - ``saved_length``: mean length of the saved shots, recovered exactly from the row,
      since ``mean_steps_to_goal = s * saved_length + (1 - s) * limit``.

    :param row: a row with ``success_rate``, ``mean_steps_to_goal``, ``mean_reward``,
        ``mean_episode_length``
    :param limit: the env's time limit
    :return: the three metrics
    """
    s = float(row["success_rate"])
    steps = float(row["mean_steps_to_goal"])
    saved = (steps - (1.0 - s) * limit) / s if s > 0 else math.nan
    return {
        "save_rate": s,
        "between_fraction": float(row["mean_reward"]) / float(row["mean_episode_length"]),
        "saved_length": saved,
    }


@dataclasses.dataclass
class RunRecord:
    """One completed run, read back.

    :param task: task name
    :param entry: entry key
    :param seed: the seed
    :param run_dir: the run folder
    :param evaluations: its evaluation rows (deduplicated by trials and rule)
    :param basis: trials -> basis functions
    :param initial_basis: basis functions before training
    :param robustness: its robustness rows
    :param wall_time: trainer wall time (s)
    :param status: as in its status.json
    """

    task: str
    entry: str
    seed: int
    run_dir: Path
    evaluations: list[dict[str, Any]]
    basis: dict[int, int]
    initial_basis: int | None
    robustness: list[dict[str, Any]]
    wall_time: float
    status: str


def read_run(task: Task, entry: Entry, config: Config, seed: int, run_dir: Path) -> RunRecord:
    """Read a run folder back (evaluations, basis counts, robustness rows).

    :param task: the task
    :param entry: the entry
    :param config: its config
    :param seed: the seed
    :param run_dir: the run folder
    :return: the record
    """
    seen: set[tuple[Any, str]] = set()
    evaluations = []
    for row in read_evaluations(run_dir / "evaluations.csv"):
        key = (row["trials"], row["rule"])
        if row["trials"] is None or key in seen:
            continue
        seen.add(key)
        evaluations.append(row)
    robustness = []
    path = run_dir / "robustness.csv"
    if path.is_file():
        with open(path, newline="", encoding="utf-8") as fh:
            robustness = list(csv.DictReader(fh))
    status = json.loads((run_dir / "status.json").read_text())
    return RunRecord(
        task=task.name,
        entry=entry.key,
        seed=seed,
        run_dir=run_dir,
        evaluations=evaluations,
        basis=read_basis_per_trial(run_dir),
        initial_basis=initial_basis(config, task.env_id),
        robustness=robustness,
        wall_time=float(status.get("wall_time_s", math.nan)),
        status=str(status.get("status")),
    )


# ----------------------------------------------------------------------------- analysis
@dataclasses.dataclass
class Analysis:
    """Everything the tables, plots and README are made of.

    :param plan: the plan
    :param configs: (task, entry key) -> config
    :param records: (task, entry key) -> records (one per seed)
    :param duplicates: (task, entry key) -> the earlier entry key it is identical to
    :param scripted: task -> condition key -> rule -> evaluation row of the scripted policy
    :param limits: task -> time limit
    """

    plan: Plan
    configs: dict[tuple[str, str], Config]
    records: dict[tuple[str, str], list[RunRecord]]
    duplicates: dict[tuple[str, str], str]
    scripted: dict[str, dict[str, dict[str, dict[str, Any]]]]
    limits: dict[str, int]


def active_entries(analysis: Analysis, task: Task) -> list[Entry]:
    """The entries of a task that have runs (in the task's order)."""
    return [e for e in task.entries if analysis.records.get((task.name, e.key))]


def metric_of(task: Task, row: dict[str, Any], limit: int) -> dict[str, float]:
    """The metrics of one evaluation row: steps and success for the ball, the goalie's three.

    :param task: the task
    :param row: an evaluation row (numbers parsed)
    :param limit: the time limit
    :return: metric name -> value
    """
    base = {"steps": float(row["mean_steps_to_goal"]), "success_rate": float(row["success_rate"])}
    if task.name == "goalie":
        base.update(goalie_metrics(row, limit))
    return base


def curves(analysis: Analysis, task: Task) -> list[dict[str, Any]]:
    """Mean and CI over seeds per entry, rule and evaluation point.

    :param analysis: the analysis
    :param task: the task
    :return: rows for ``<task>_curves.csv``
    """
    rows = []
    limit = analysis.limits[task.name]
    for entry in active_entries(analysis, task):
        records = analysis.records[(task.name, entry.key)]
        points = sorted({r["trials"] for rec in records for r in rec.evaluations})
        for rule in RULES:
            for trials in points:
                per_seed = [
                    metric_of(task, r, limit)
                    for rec in records
                    for r in rec.evaluations
                    if r["trials"] == trials and r["rule"] == rule
                ]
                basis = [basis_at(rec.basis, trials, rec.initial_basis) for rec in records]
                row: dict[str, Any] = {
                    "entry": entry.key,
                    "label": entry.label,
                    "config": entry.config,
                    "rule": rule,
                    "trials": trials,
                    "n_seeds": len(per_seed),
                    "placements": records[0].evaluations[0]["n_episodes"],
                    "time_limit": limit,
                }
                for name in per_seed[0] if per_seed else ():
                    mean, lo, hi, _ = mean_ci(m[name] for m in per_seed)
                    row.update({name: mean, f"{name}_ci_low": lo, f"{name}_ci_high": hi})
                mean, lo, hi, _ = mean_ci(basis)
                row.update({"n_basis": mean, "n_basis_ci_low": lo, "n_basis_ci_high": hi})
                rows.append(row)
    return rows


def basis_table(analysis: Analysis, task: Task) -> list[dict[str, Any]]:
    """Basis functions after the task's table points, per EQ entry, with the paper's.

    :param analysis: the analysis
    :param task: the task
    :return: rows for ``<task>_basis.csv``
    """
    rows = []
    for entry in active_entries(analysis, task):
        records = analysis.records[(task.name, entry.key)]
        if records[0].initial_basis is None:
            continue
        last = max(max(rec.basis, default=0) for rec in records)
        for trials in task.basis_trials:
            if trials > last:
                continue
            values = [basis_at(rec.basis, trials, rec.initial_basis) for rec in records]
            mean, lo, hi, n = mean_ci(values)
            finite = [v for v in values if not math.isnan(v)]
            rows.append(
                {
                    "entry": entry.key,
                    "label": entry.label,
                    "trials": trials,
                    "n_seeds": n,
                    "n_basis": mean,
                    "ci_low": lo,
                    "ci_high": hi,
                    "min": min(finite) if finite else math.nan,
                    "max": max(finite) if finite else math.nan,
                    "paper": PAPER_BASIS.get(trials, math.nan) if task.name == "ball" else math.nan,
                }
            )
    return rows


def basis_over_trials(analysis: Analysis, task: Task) -> list[dict[str, Any]]:
    """Basis functions after every trial, mean and CI over seeds, per EQ entry.

    :param analysis: the analysis
    :param task: the task
    :return: rows
    """
    rows = []
    for entry in active_entries(analysis, task):
        records = analysis.records[(task.name, entry.key)]
        if records[0].initial_basis is None:
            continue
        last = max(max(rec.basis, default=0) for rec in records)
        for trials in range(last + 1):
            mean, lo, hi, n = mean_ci(basis_at(rec.basis, trials, rec.initial_basis) for rec in records)
            rows.append(
                {
                    "task": task.name,
                    "entry": entry.key,
                    "label": entry.label,
                    "trials": trials,
                    "n_seeds": n,
                    "n_basis": mean,
                    "ci_low": lo,
                    "ci_high": hi,
                }
            )
    return rows


def robustness_table(analysis: Analysis, task: Task) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Final models under every condition: per seed, and mean and CI over seeds, with the
    paired change from the same seed's nominal condition (``delta_<metric>``).

    :param analysis: the analysis
    :param task: the task
    :return: ``(aggregated rows, raw rows)``
    """
    limit = analysis.limits[task.name]
    raw, rows = [], []
    conditions = {c.key: c for c in task.conditions}
    nominal_key = task.conditions[0].key
    for entry in active_entries(analysis, task):
        records = analysis.records[(task.name, entry.key)]
        for condition in task.conditions:
            for rule in RULES:
                per_seed = []
                for rec in records:
                    found = {r["condition"]: r for r in rec.robustness if r["rule"] == rule}
                    if condition.key not in found or nominal_key not in found:
                        continue
                    m = metric_of(task, found[condition.key], limit)
                    base = metric_of(task, found[nominal_key], limit)
                    m.update({f"delta_{k}": m[k] - base[k] for k in list(m)})
                    per_seed.append(m)
                    raw.append(
                        {
                            "task": task.name,
                            "entry": entry.key,
                            "seed": rec.seed,
                            "condition": condition.key,
                            "rule": rule,
                            "trials": found[condition.key]["trials"],
                            **m,
                        }
                    )
                if not per_seed:
                    continue
                row: dict[str, Any] = {
                    "task": task.name,
                    "entry": entry.key,
                    "label": entry.label,
                    "condition": condition.key,
                    "condition_label": conditions[condition.key].label,
                    "rule": rule,
                    "n_seeds": len(per_seed),
                    "time_limit": limit,
                }
                for name in per_seed[0]:
                    mean, lo, hi, _ = mean_ci(m[name] for m in per_seed)
                    row.update({name: mean, f"{name}_ci_low": lo, f"{name}_ci_high": hi})
                rows.append(row)
    return rows, raw


def representative(records: Sequence[RunRecord], task: Task) -> RunRecord:
    """A representative seed: its final basis count is the most common one among the seeds,
    and among those its final Boltzmann-rule metric is closest to their median.

    :param records: one per seed
    :param task: the task
    :return: one of ``records``
    """
    finals = [rec.basis[max(rec.basis)] if rec.basis else -1 for rec in records]
    mode = max(set(finals), key=lambda v: (finals.count(v), -v))
    pool = [rec for rec, f in zip(records, finals, strict=True) if f == mode]

    def final_metric(rec: RunRecord) -> float:
        rows = [r for r in rec.evaluations if r["rule"] == "stochastic"]
        return float(rows[-1]["success_rate" if task.name == "goalie" else "mean_steps_to_goal"])

    values = [final_metric(rec) for rec in pool]
    median = float(np.median(values))
    return pool[int(np.argmin([abs(v - median) for v in values]))]


def allocation_rows(analysis: Analysis, task: Task) -> list[dict[str, Any]]:
    """Final basis functions of every EQ seed: centre, width and greedy action, by centre.

    :param analysis: the analysis
    :param task: the task
    :return: rows for ``<task>_allocation.csv``
    """
    rows = []
    for entry in active_entries(analysis, task):
        config = analysis.configs[(task.name, entry.key)]
        if config.algo.name != "eq":
            continue
        for rec in analysis.records[(task.name, entry.key)]:
            policy = load_model(rec.run_dir, config).policy
            greedy = policy.q_values(policy.mu_np).argmax(axis=1)
            order = np.lexsort(policy.mu_np.T[::-1])
            for rank, m in enumerate(order):
                row: dict[str, Any] = {
                    "entry": entry.key,
                    "seed": rec.seed,
                    "n_basis": policy.n_basis,
                    "rank": rank,
                    "greedy_action": task.action_names[int(greedy[m])],
                }
                for i, value in enumerate(policy.mu_np[m]):
                    row[f"center_{i}"] = float(value)
                    row[f"sigma_{i}"] = float(np.sqrt(policy.cov_np[m][i, i]))
                rows.append(row)
    return rows


# ----------------------------------------------------------------------------- plots
def _n(count: int, noun: str) -> str:
    """``1 seed``, ``2 seeds``."""
    return f"{count} {noun}{'' if count == 1 else 's'}"


def _style(key: str) -> tuple[str, str]:
    return ENTRY_STYLE.get(key, ("tab:gray", "x"))


def plot_curves(
    analysis: Analysis,
    task: Task,
    rows: list[dict[str, Any]],
    metrics: Sequence[tuple[str, str, float]],
    path: Path,
) -> None:
    """Learning curves with 95 % CI bands: one column per action rule, one row per metric,
    with the scripted policy as a dashed reference line.

    :param analysis: the analysis
    :param task: the task
    :param rows: from :func:`curves`
    :param metrics: (column, y label, scale) per row of panels
    :param path: the PNG
    """
    n_seeds = max((r["n_seeds"] for r in rows), default=0)
    placements = rows[0]["placements"] if rows else 0
    fig, axes = plt.subplots(
        len(metrics), len(RULES), figsize=(12, 3.6 * len(metrics) + 0.6), squeeze=False, sharex=True
    )
    nominal = analysis.scripted.get(task.name, {}).get("nominal", {})
    limit = analysis.limits[task.name]
    for i, (metric, ylabel, scale) in enumerate(metrics):
        for j, rule in enumerate(RULES):
            ax = axes[i][j]
            for entry in active_entries(analysis, task):
                sel = sorted(
                    (r for r in rows if r["entry"] == entry.key and r["rule"] == rule),
                    key=lambda r: r["trials"],
                )
                if not sel:
                    continue
                x = np.array([r["trials"] for r in sel])
                y = np.array([r[metric] for r in sel], dtype=float) * scale
                lo = np.array([r[f"{metric}_ci_low"] for r in sel], dtype=float)
                hi = np.array([r[f"{metric}_ci_high"] for r in sel], dtype=float)
                bounds = metric_bounds(metric, limit)
                if bounds is not None:  # the t-interval, clipped to the metric's range
                    lo, hi = np.clip(lo, *bounds), np.clip(hi, *bounds)
                lo, hi = lo * scale, hi * scale
                color, marker = _style(entry.key)
                ax.plot(x, y, marker=marker, color=color, label=entry.label, lw=1.8, ms=5)
                ax.fill_between(x, lo, hi, color=color, alpha=0.18, lw=0)
            if nominal:
                ref = metric_of(task, nominal["greedy"], limit)[metric] * scale
                if not math.isnan(ref):
                    ax.axhline(ref, color="black", ls="--", lw=1.2, label="scripted policy (same placements)")
                    ax.annotate(
                        f"scripted {ref:.3g}",
                        (1.0, ref),
                        xycoords=("axes fraction", "data"),
                        xytext=(-4, -3),
                        textcoords="offset points",
                        ha="right",
                        va="top",
                        fontsize=8,
                    )
            if metric == "saved_length":
                ax.set_ylim(bottom=0)
            if metric == "steps":
                ax.axhline(limit, color="gray", ls=":", lw=1, label=f"time limit ({limit})")
                ax.set_ylim(0, limit * 1.05)
            if metric in ("save_rate", "between_fraction", "success_rate"):
                ax.set_ylim(-2 if scale == 100 else -0.02, 102 if scale == 100 else 1.02)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(RULE_LABELS[rule], fontsize=10)
            if i == len(metrics) - 1:
                ax.set_xlabel("trials (training episodes)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 6), fontsize=9, frameon=False)
    fig.suptitle(
        f"{task.title}: {_n(n_seeds, 'seed')} x {placements} random placements per point; "
        f"bands: 95% t-interval over seeds (clipped to the metric's range)",
        fontsize=11,
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_basis(analysis: Analysis, task: Task, rows: list[dict[str, Any]], path: Path) -> None:
    """Basis functions over trials (mean and 95 % CI over seeds), with the paper's values.

    :param analysis: the analysis
    :param task: the task
    :param rows: from :func:`basis_over_trials`
    :param path: the PNG
    """
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for entry in active_entries(analysis, task):
        sel = [r for r in rows if r["entry"] == entry.key]
        if not sel:
            continue
        color, _ = _style(entry.key)
        x = np.array([r["trials"] for r in sel])
        ax.plot(x, [r["n_basis"] for r in sel], color=color, lw=1.8, label=f"{entry.label} (mean)")
        ax.fill_between(
            x, [r["ci_low"] for r in sel], [r["ci_high"] for r in sel], color=color, alpha=0.2, lw=0
        )
        config = analysis.configs[(task.name, entry.key)]
        floor = config.callbacks.unification.min_basis
        if config.callbacks.unification.enabled and floor > 1:
            ax.axhline(floor, color=color, ls=":", lw=1, label=f"{entry.label}: min_basis {floor}")
    if task.name == "ball":
        px, py = zip(*sorted(PAPER_BASIS.items()), strict=True)
        ax.plot(px, py, "kX", ms=10, ls="none", label="paper, Fig. 2: 16 / 4.2 / 2.8 / 2.5")
        for xx, yy in zip(px, py, strict=True):
            ax.annotate(f"{yy:g}", (xx, yy), textcoords="offset points", xytext=(6, 6), fontsize=9)
    else:
        ax.axhline(4, color="black", ls="--", lw=1.2, label="paper, section 4.2: 4 functions at the end")
    n_seeds = max((r["n_seeds"] for r in rows), default=0)
    ax.set_xlabel("trials (training episodes)")
    ax.set_ylabel("number of basis functions")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(
        f"{task.title}: basis functions over training ({_n(n_seeds, 'seed')}, band: 95% CI)\n"
        "training acts by the Boltzmann rule (eq. 27); no evaluation rule involved",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_allocation(analysis: Analysis, task: Task, path: Path) -> list[tuple[str, RunRecord, list[str]]]:
    """The final allocation of a representative seed of every EQ entry, coloured by each
    function's greedy action (:func:`eqsb3.plotting.plot_basis_allocation`).

    :param analysis: the analysis
    :param task: the task
    :param path: the PNG
    :return: per EQ entry: its key, the seed drawn and its greedy actions ordered along x
    """
    from eqsb3.plotting import plot_basis_allocation

    eq_entries = [
        e for e in active_entries(analysis, task) if analysis.configs[(task.name, e.key)].algo.name == "eq"
    ]
    eq_entries = [e for e in eq_entries if analysis.configs[(task.name, e.key)].callbacks.unification.enabled]
    drawn: list[tuple[str, RunRecord, list[str]]] = []
    if not eq_entries:
        return drawn
    one_d = task.name == "goalie"
    fig, axes = plt.subplots(
        1,
        len(eq_entries),
        figsize=(max((7.5 if one_d else 5.8) * len(eq_entries), 9.0), 4.6 if one_d else 5.6),
        squeeze=False,
    )
    for ax, entry in zip(axes[0], eq_entries, strict=True):
        config = analysis.configs[(task.name, entry.key)]
        rec = representative(analysis.records[(task.name, entry.key)], task)
        policy = load_model(rec.run_dir, config).policy
        greedy = policy.q_values(policy.mu_np).argmax(axis=1)
        order = np.argsort(policy.mu_np[:, 0])
        actions = [task.action_names[int(greedy[m])] for m in order]
        drawn.append((entry.key, rec, actions))
        plot_basis_allocation(
            policy,
            ax=ax,
            title=f"{entry.label}, seed {rec.seed}: {policy.n_basis} functions",
            action_names=task.action_names,
            axis_labels=task.axis_labels,
        )
        if one_d:
            ax.axvspan(0, 90, color="gray", alpha=0.15)
            ax.axvspan(270, 360, color="gray", alpha=0.15)
            for edge in (160, 200):  # lines, not a band: the background colours are the greedy actions
                ax.axvline(edge, color="black", ls="--", lw=0.8)
            ax.text(75, 1.0, "ball in\ngoal\n(eq. 31)", ha="center", va="top", fontsize=7)
            ax.text(285, 1.0, "ball in\ngoal\n(eq. 31)", ha="center", va="top", fontsize=7)
            ax.text(180, 0.02, "reward band\n|180-x|<20", ha="center", va="bottom", fontsize=7)
            ax.set_xlim(60, 300)
            ax.set_xticks(range(60, 301, 30))
            ax.set_xlabel(
                task.axis_labels[0] + "\ngreedy actions left to right: " + ", ".join(actions), fontsize=8
            )
    rule_note = "greedy action = argmax_a U(mu_m, a) at each centre"
    if one_d:
        rule_note += "; paper, section 4.2: left fast, left slow, right slow, right fast"
    fig.suptitle(f"{task.title}: final basis allocation of a representative seed\n({rule_note})", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return drawn


def plot_robustness(analysis: Analysis, tables: dict[str, list[dict[str, Any]]], path: Path) -> None:
    """Final models under every robustness condition: ball steps and goalie save rate, per
    rule, with 95 % CIs and the scripted policy per condition.

    :param analysis: the analysis
    :param tables: task -> rows of :func:`robustness_table`
    :param path: the PNG
    """
    tasks = [t for t in analysis.plan.tasks if tables.get(t)]
    if not tasks:
        return
    fig, axes = plt.subplots(len(tasks), len(RULES), figsize=(15, 4.3 * len(tasks) + 0.8), squeeze=False)
    for i, name in enumerate(tasks):
        task = TASKS[name]
        metric, ylabel, scale = ("steps", "mean steps to get the ball", 1.0)
        if name == "goalie":
            metric, ylabel, scale = ("save_rate", "save rate (%)", 100.0)
        entries = active_entries(analysis, task)
        conds = list(task.conditions)
        width = 0.8 / max(len(entries), 1)
        for j, rule in enumerate(RULES):
            ax = axes[i][j]
            for k, entry in enumerate(entries):
                color, _ = _style(entry.key)
                xs, ys, errs = [], [], [[], []]
                for c, cond in enumerate(conds):
                    sel = [
                        r
                        for r in tables[name]
                        if r["entry"] == entry.key and r["condition"] == cond.key and r["rule"] == rule
                    ]
                    if not sel:
                        continue
                    r = sel[0]
                    y = r[metric] * scale
                    xs.append(c - 0.4 + width * (k + 0.5))
                    ys.append(y)
                    low, high = r[f"{metric}_ci_low"], r[f"{metric}_ci_high"]
                    bounds = metric_bounds(metric, analysis.limits[name])
                    if bounds is not None:  # the t-interval, clipped to the metric's range
                        low, high = max(low, bounds[0]), min(high, bounds[1])
                    errs[0].append(max(y - low * scale, 0.0))
                    errs[1].append(max(high * scale - y, 0.0))
                ax.bar(xs, ys, width, color=color, alpha=0.8, label=entry.label, yerr=errs, capsize=2)
            ref = analysis.scripted.get(name, {})
            for c, cond in enumerate(conds):
                if cond.key in ref:
                    value = metric_of(task, ref[cond.key]["greedy"], analysis.limits[name])[metric] * scale
                    ax.plot(
                        [c - 0.45, c + 0.45],
                        [value, value],
                        color="black",
                        ls="--",
                        lw=1.2,
                        label="scripted policy" if c == 0 else None,
                    )
            ax.set_xticks(range(len(conds)))
            ax.set_xticklabels([c.label for c in conds], fontsize=7, rotation=15, ha="right")
            ax.set_ylabel(ylabel)
            ax.grid(axis="y", alpha=0.3)
            ax.set_title(f"{task.title}: {RULE_LABELS[rule]}", fontsize=9)
            if name == "ball":
                ax.set_ylim(0, analysis.limits[name] * 1.05)
            else:
                ax.set_ylim(0, 105)
        axes[i][-1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(
        "Robustness: final models evaluated in envs they were not trained on (bars: mean over seeds, "
        "whiskers: 95% t-interval, clipped to the metric's range)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- README
def _pick(rows: Sequence[dict[str, Any]], **where: Any) -> dict[str, Any] | None:
    for row in rows:
        if all(row.get(k) == v for k, v in where.items()):
            return row
    return None


def _cell(row: dict[str, Any] | None, metric: str, digits: int = 1, scale: float = 1.0) -> str:
    if row is None or metric not in row:
        return "-"
    bounds = metric_bounds(metric, int(row.get("time_limit", 10**9)))
    return fmt_ci(row[metric], row[f"{metric}_ci_low"], row[f"{metric}_ci_high"], digits, scale, bounds)


def _compare(a: dict[str, Any] | None, b: dict[str, Any] | None, metric: str, lower_is_better: bool) -> str:
    """How ``a`` compares with ``b``, by the overlap of their intervals: a phrase that reads
    ``"A is <phrase> B"`` (``better than``, ``worse than``, ``not clearly different from ...``)."""
    if a is None or b is None or math.isnan(a[metric]) or math.isnan(b[metric]):
        return "not comparable with"
    if min(int(a.get("n_seeds", 2)), int(b.get("n_seeds", 2))) < 2:
        return "not comparable (one seed: no interval) with"
    a_lo, a_hi, b_lo, b_hi = (
        a[f"{metric}_ci_low"],
        a[f"{metric}_ci_high"],
        b[f"{metric}_ci_low"],
        b[f"{metric}_ci_high"],
    )
    if a_hi < b_lo:
        return "better than" if lower_is_better else "worse than"
    if a_lo > b_hi:
        return "worse than" if lower_is_better else "better than"
    return "not clearly different (overlapping 95% intervals) from"


def describe_entry(config: Config) -> str:
    """A short description of an entry's settings, read from its config.

    :param config: the config
    :return: text
    """
    if config.algo.name != "eq":
        kw = ", ".join(f"{k}={v}" for k, v in config.algo.kwargs.items())
        return f"`{config.algo.name}` ({config.algo.policy}, {config.algo.policy_kwargs}); {kw}"
    pk = ", ".join(f"{k}={v}" for k, v in config.algo.policy_kwargs.items())
    uni = config.callbacks.unification
    text = f"policy_kwargs: {pk}; T={config.algo.kwargs.get('temperature')}"
    if uni.enabled:
        rule = uni.weight_rule or "callback default"
        text += (
            f"; unification a={uni.a}, b={uni.b}, beta={uni.beta}, th={uni.threshold}, "
            f"count_on={uni.count_on}, weight_rule={rule}, min_basis={uni.min_basis}"
        )
    else:
        text += "; no unification"
    return text


def write_readme(
    analysis: Analysis,
    tables: dict[str, dict[str, Any]],
    drawn: dict[str, list[tuple[str, RunRecord, list[str]]]],
    manifest: dict[str, Any],
    path: Path,
) -> None:
    """Write ``README.md``: what was run, our numbers beside the paper's, and where they differ.

    :param analysis: the analysis
    :param tables: per task: ``curves``, ``basis``, ``robustness`` rows, ``allocation`` rows
    :param drawn: per task: the representative allocations drawn
    :param manifest: the manifest
    :param path: the file
    """
    plan = analysis.plan
    lines: list[str] = []
    add = lines.append
    title = "Reproduction of the paper's experiments" + (" (quick version)" if plan.quick else "")
    add(f"# {title}\n")
    add(
        "S. Enokida, T. Ohashi, T. Yoshida, T. Ejima, *Extended Q-Learning: Reinforcement Learning "
        "Using Self-Organized State Space*, RoboCup 2000. Produced by `scripts/reproduce_paper.py` "
        "with the project's own trainer (`eqsb3.train.run` on the shipped configs plus the "
        "overrides listed below); every number here is read from the CSV files beside this page.\n"
    )
    if plan.quick:
        add(
            "**This is the `--quick` version: few seeds, few placements, few evaluation points. "
            "Its numbers are a smoke test, not results.**\n"
        )
    add("```")
    add(manifest["command"])
    add("```\n")
    add(
        f"- {len(plan.seeds)} training seeds ({', '.join(map(str, plan.seeds))}), "
        f"{plan.placements} random placements per evaluation and rule (the paper: 1000), "
        "the same placements for every point, entry and seed (evaluation seed of the configs)."
    )
    add(
        "- Intervals are 95% t-intervals over the training seeds (`mean [low, high]`), clipped to "
        "the metric's range in tables and plots (the CSVs keep them unclipped); a point's value per "
        "seed is the mean over its placements."
    )
    add(
        "- Action rules, always both: **Boltzmann** = `stochastic` in `evaluations.csv`, "
        "`predict(deterministic=False)`: the paper's rule (eq. 27, T = 0.1, draws seeded) for EQ "
        "and Q-learning, epsilon-greedy at DQN's current epsilon for DQN; **greedy** = "
        "`predict(deterministic=True)`, what users and SB3's `EvalCallback` do."
    )
    dirty = " (with uncommitted changes)" if manifest.get("dirty") else ""
    add(
        f"- Commit `{manifest.get('commit', '?')}`{dirty}, "
        f"{manifest['started']}, {manifest['workers']} worker processes, "
        f"wall time {manifest['wall_time_s'] / 60:.1f} min.\n"
    )
    add("## What is compared\n")
    add("| task | entry | config | settings (read from the config file) |")
    add("| --- | --- | --- | --- |")
    for name in plan.tasks:
        task = TASKS[name]
        for entry in task.entries:
            key = (name, entry.key)
            if key in analysis.duplicates:
                add(
                    f"| {name} | {entry.label} | `{entry.config}` | identical to "
                    f"`{dict((e.key, e.config) for e in task.entries)[analysis.duplicates[key]]}` "
                    "at the time of this run: not run twice |"
                )
            elif key in analysis.configs and analysis.records.get(key):
                add(
                    f"| {name} | {entry.label} | `{entry.config}` | {describe_entry(analysis.configs[key])} |"
                )
    add("")
    add(
        "Overrides of every run: `budget.n_episodes` = the last evaluation point (or the config's own "
        "budget when longer, with its own later evaluation points), `callbacks.evaluation.at_trials`, "
        f"`callbacks.evaluation.n_episodes={plan.placements}`, both rules, no progress bar, "
        "`logging.log_interval=1`"
        + (f", and `--set {' '.join(plan.overrides)}`" if plan.overrides else "")
        + ".\n"
    )

    if "ball" in plan.tasks and tables.get("ball"):
        _readme_ball(analysis, tables["ball"], drawn.get("ball", []), add)
    if "goalie" in plan.tasks and tables.get("goalie"):
        _readme_goalie(analysis, tables["goalie"], drawn.get("goalie", []), add)
    _readme_robustness(analysis, tables, add)
    _readme_differences(analysis, tables, add)
    add("## Files\n")
    add(
        "`entries.csv`, `runs.csv` (every run and its folder), `evaluations_all.csv` (every evaluation "
        "row of every run, with `n_basis` and the goalie metrics), `ball_curves.csv`, `goalie_curves.csv`, "
        "`ball_basis.csv`, `goalie_basis.csv`, `basis_over_trials.csv`, `goalie_allocation.csv`, "
        "`ball_allocation.csv`, `scripted.csv`, `robustness.csv`, `robustness_raw.csv`, "
        "`manifest.json`; plots `ball_steps.png`, `ball_basis.png`, `ball_allocation.png`, "
        "`goalie_curves.png`, `goalie_basis.png`, `goalie_allocation.png`, `robustness.png`. "
        "The run folders themselves (`runs/`, TensorBoard logs, models) are not committed; "
        "`python scripts/reproduce_paper.py --analyze-only` redoes every table and plot from them.\n"
    )
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _scripted_cell(analysis: Analysis, task: Task, metric: str, condition: str = "nominal") -> float:
    row = analysis.scripted.get(task.name, {}).get(condition, {}).get("greedy")
    if row is None:
        return math.nan
    return metric_of(task, row, analysis.limits[task.name])[metric]


def _readme_ball(
    analysis: Analysis,
    tab: dict[str, Any],
    drawn: list[tuple[str, RunRecord, list[str]]],
    add: Callable[[str], None],
) -> None:
    task = TASKS["ball"]
    rows = tab["curves"]
    entries = active_entries(analysis, task)
    scripted_steps = _scripted_cell(analysis, task, "steps")
    add("## Ball task (section 3)\n")
    add("![ball steps](ball_steps.png)\n")
    add(
        f"Scripted policy (`eqsb3_envs.scripted.ball_scripted_policy`, same protocol and placements): "
        f"**{scripted_steps:.1f} steps**, success "
        f"{100 * _scripted_cell(analysis, task, 'success_rate'):.0f}%. "
        f"A miss counts as the time limit ({analysis.limits['ball']} steps). The paper's curves "
        "are lost with its figures: there is nothing to put beside these but the paper's claim that EQ "
        "does better than Q-learning.\n"
    )
    points = sorted({r["trials"] for r in rows})
    for rule in RULES:
        add(f"**Average steps to get the ball, {RULE_LABELS[rule]}**\n")
        add("| trials | " + " | ".join(e.label for e in entries) + " |")
        add("| --- |" + " --- |" * len(entries))
        for trials in points:
            cells = [_cell(_pick(rows, entry=e.key, rule=rule, trials=trials), "steps") for e in entries]
            add(f"| {trials} | " + " | ".join(cells) + " |")
        add("")
    add("**Success rate (%) after the last point**\n")
    add("| entry | " + " | ".join(RULE_LABELS[r].split(" (")[0] for r in RULES) + " |")
    add("| --- |" + " --- |" * len(RULES))
    for e in entries:
        last = max(r["trials"] for r in rows if r["entry"] == e.key)
        cells = [
            _cell(_pick(rows, entry=e.key, rule=r, trials=last), "success_rate", 0, 100.0) for r in RULES
        ]
        add(f"| {e.label} (after {last}) | " + " | ".join(cells) + " |")
    add("")
    add("### Number of basis functions (the paper's Fig. 2)\n")
    add("![ball basis](ball_basis.png)\n")
    basis = tab["basis"]
    eq_keys = [e for e in entries if _pick(basis, entry=e.key)]
    trials_cols = sorted({r["trials"] for r in basis})
    add("| trials | paper | " + " | ".join(f"{e.label} (mean [CI], min-max)" for e in eq_keys) + " |")
    add("| --- | --- |" + " --- |" * len(eq_keys))
    for trials in trials_cols:
        paper = PAPER_BASIS.get(trials)
        cells = []
        for e in eq_keys:
            r = _pick(basis, entry=e.key, trials=trials)
            cells.append(
                "-"
                if r is None
                else f"{fmt_ci(r['n_basis'], r['ci_low'], r['ci_high'])}, {r['min']:.0f}-{r['max']:.0f}"
            )
        add(f"| {trials} | {'-' if paper is None else f'{paper:g}'} | " + " | ".join(cells) + " |")
    add(
        "\nThe counts are read from each run's `progress.csv` (`eq/n_basis` after every trial, "
        "SB3's logger); Q-learning keeps its 16 cells.\n"
    )
    if drawn:
        add("### Final allocation (representative seeds)\n")
        add("![ball allocation](ball_allocation.png)\n")
        for key, rec, _actions in drawn:
            label = dict((e.key, e.label) for e in task.entries)[key]
            add(f"- {label}: seed {rec.seed}, {rec.basis[max(rec.basis)] if rec.basis else '?'} functions.")
        add("")


def _readme_goalie(
    analysis: Analysis,
    tab: dict[str, Any],
    drawn: list[tuple[str, RunRecord, list[str]]],
    add: Callable[[str], None],
) -> None:
    task = TASKS["goalie"]
    rows = tab["curves"]
    entries = active_entries(analysis, task)
    add("## Goalie task (section 4)\n")
    add("![goalie curves](goalie_curves.png)\n")
    add(
        "Metrics of a shot, from each evaluation row: **save rate** (`is_success`; with the default "
        "`shot_spread = 1` every shot is on target, so a success is a save), **time between ball and "
        "goal** (the fraction of the shot's steps with `|180 - x| < 20`, the goalie between ball and goal: "
        "the reward of eq. 32 per step) and the **length of the saved shots** (steps until the save; "
        "recovered exactly from `mean_steps_to_goal = s * saved + (1 - s) * time limit`). "
        f"Scripted policy (`eqsb3_envs.scripted.goalie_scripted_policy`): save rate "
        f"{100 * _scripted_cell(analysis, task, 'save_rate'):.1f}%, between ball and goal "
        f"{100 * _scripted_cell(analysis, task, 'between_fraction'):.0f}% of the time, saved shots last "
        f"{_scripted_cell(analysis, task, 'saved_length'):.1f} steps. The paper reports no numbers "
        "for the goalie (a real robot), only the final allocation.\n"
    )
    points = sorted({r["trials"] for r in rows})
    for rule in RULES:
        add(f"**Save rate (%) and time between ball and goal (% of steps), {RULE_LABELS[rule]}**\n")
        add("| trials | " + " | ".join(e.label for e in entries) + " |")
        add("| --- |" + " --- |" * len(entries))
        for trials in points:
            cells = []
            for e in entries:
                r = _pick(rows, entry=e.key, rule=rule, trials=trials)
                cells.append(
                    "-"
                    if r is None
                    else f"{_cell(r, 'save_rate', 0, 100.0)}; {_cell(r, 'between_fraction', 0, 100.0)}"
                )
            add(f"| {trials} | " + " | ".join(cells) + " |")
        add("")
    add("### Number of basis functions\n")
    add("![goalie basis](goalie_basis.png)\n")
    basis = tab["basis"]
    eq_keys = [e for e in entries if _pick(basis, entry=e.key)]
    add("| trials | paper | " + " | ".join(f"{e.label} (mean [CI], min-max)" for e in eq_keys) + " |")
    add("| --- | --- |" + " --- |" * len(eq_keys))
    for trials in sorted({r["trials"] for r in basis}):
        cells = []
        for e in eq_keys:
            r = _pick(basis, entry=e.key, trials=trials)
            cells.append(
                "-"
                if r is None
                else f"{fmt_ci(r['n_basis'], r['ci_low'], r['ci_high'])}, {r['min']:.0f}-{r['max']:.0f}"
            )
        add(
            f"| {trials} | {'4 (at the end)' if trials == max(r['trials'] for r in basis) else '-'} | "
            + " | ".join(cells)
            + " |"
        )
    add("")
    add("### Final allocation over the angle axis\n")
    add("![goalie allocation](goalie_allocation.png)\n")
    alloc = tab["allocation"]
    for e in eq_keys:
        seeds = sorted({r["seed"] for r in alloc if r["entry"] == e.key})
        patterns = []
        for seed in seeds:
            sel = sorted(
                (r for r in alloc if r["entry"] == e.key and r["seed"] == seed), key=lambda r: r["rank"]
            )
            patterns.append(tuple(r["greedy_action"] for r in sel))
        hits = sum(p == PAPER_GOALIE_PATTERN for p in patterns)
        counts = sorted(len(p) for p in patterns)
        add(
            f"- {e.label}: final counts over seeds {counts}; the paper's four functions "
            f"(left fast, left slow, right slow, right fast, by angle) in **{hits} of "
            f"{len(patterns)}** seeds."
        )
        common: dict[tuple[str, ...], int] = {}
        for p in patterns:
            common[p] = common.get(p, 0) + 1
        top = sorted(common.items(), key=lambda kv: -kv[1])[:3]
        add(
            "  Most frequent final patterns (greedy action of each function, by angle): "
            + "; ".join(f"{', '.join(p) or 'none'} ({_n(n, 'seed')})" for p, n in top)
            + "."
        )
    for key, rec, actions in drawn:
        label = dict((e.key, e.label) for e in task.entries)[key]
        add(f"- Drawn: {label}, seed {rec.seed}: {', '.join(actions)}.")
    config = analysis.configs.get(("goalie", "eq_paper")) or next(
        (c for (t, _), c in analysis.configs.items() if t == "goalie" and c.algo.name == "eq"), None
    )
    if config is not None:
        bounds = config.algo.policy_kwargs.get("grid_bounds")
        add(
            f"\nThe goalie configs place their initial grid ({config.algo.policy_kwargs.get('grid')}) over "
            + (
                "the observation space's full [0, 360) degrees (no `grid_bounds`)"
                if bounds is None
                else f"`grid_bounds` {bounds}"
            )
            + ": the angle only lives in (90, 270) during a shot (eq. 31 ends it outside), so "
            + (
                "only the centres inside that interval see data; the others are never visited "
                "and merge among themselves."
                if bounds is None
                else "every function starts where the data is."
            )
            + "\n"
        )


def _readme_robustness(
    analysis: Analysis, tables: dict[str, dict[str, Any]], add: Callable[[str], None]
) -> None:
    add("## Robustness (the paper's claim)\n")
    add(
        "The final model of every seed, evaluated (same protocol, same evaluation seed) in the env it "
        "trained on and in envs it did not: sensor noise, and slightly different robot or shots. The "
        "paper claims EQ's simpler model is robust to both; it shows no numbers.\n"
    )
    add("![robustness](robustness.png)\n")
    for name in analysis.plan.tasks:
        tab = tables.get(name)
        if not tab:
            continue
        task = TASKS[name]
        rows = tab["robustness"]
        entries = active_entries(analysis, task)
        metric, what, digits, scale = ("steps", "mean steps to get the ball", 1, 1.0)
        if name == "goalie":
            metric, what, digits, scale = ("save_rate", "save rate (%)", 0, 100.0)
        for rule in RULES:
            add(f"**{task.title}, {what}, {RULE_LABELS[rule]}**\n")
            add("| condition | scripted | " + " | ".join(e.label for e in entries) + " |")
            add("| --- | --- |" + " --- |" * len(entries))
            for cond in task.conditions:
                ref = _scripted_cell(analysis, task, metric, cond.key) * scale
                cells = [
                    _cell(_pick(rows, entry=e.key, condition=cond.key, rule=rule), metric, digits, scale)
                    for e in entries
                ]
                add(f"| {cond.label} | {ref:.{digits}f} | " + " | ".join(cells) + " |")
            add("")
        add(
            f"**{task.title}, change of the {what} from the as-trained env** (per seed, paired: "
            "the same model in both envs; Boltzmann rule; greedy rule)\n"
        )
        add("| condition | " + " | ".join(e.label for e in entries) + " |")
        add("| --- |" + " --- |" * len(entries))
        for cond in task.conditions[1:]:
            cells = []
            for e in entries:
                parts = [
                    _cell(
                        _pick(rows, entry=e.key, condition=cond.key, rule=rule),
                        f"delta_{metric}",
                        digits,
                        scale,
                    )
                    for rule in RULES
                ]
                cells.append("; ".join(parts))
            add(f"| {cond.label} | " + " | ".join(cells) + " |")
        add("")
        nominal = _pick(rows, entry="eq_paper", condition="nominal", rule="greedy")
        final = _pick(
            tab["curves"],
            entry="eq_paper",
            rule="greedy",
            trials=max((r["trials"] for r in tab["curves"] if r["entry"] == "eq_paper"), default=-1),
        )
        if nominal is not None and final is not None:
            same = math.isclose(nominal["steps"], final["steps"], rel_tol=1e-9)
            add(
                f"Check: the nominal condition re-evaluates the saved `model.zip`; it reproduces the "
                f"trainer's last evaluation {'exactly' if same else 'NOT exactly (investigate)'} "
                f"({nominal['steps']:.2f} vs {final['steps']:.2f} mean steps, EQ (paper), greedy).\n"
            )


def _readme_differences(
    analysis: Analysis, tables: dict[str, dict[str, Any]], add: Callable[[str], None]
) -> None:
    add("## Beside the paper: where we agree, where we differ, and why\n")
    add(
        "The paper gives exactly one table of numbers (Fig. 2: 16 / 4.2 / 2.8 / 2.5 basis functions "
        "after 0 / 50 / 100 / 200 trials); its curves and allocations are lost with its figures. "
        "Everything else below compares with its claims in words. The statements are generated from "
        "the numbers above.\n"
    )
    ball = tables.get("ball")
    if ball:
        rows, basis = ball["curves"], ball["basis"]
        last = max((r["trials"] for r in rows if r["entry"] == "eq_paper"), default=None)
        for rule in RULES:
            eq = _pick(rows, entry="eq_paper", rule=rule, trials=last)
            q = _pick(rows, entry="qlearning", rule=rule, trials=last)
            if eq and q:
                add(
                    f"- Ball, {rule} rule, after {last} trials: EQ (paper) {eq['steps']:.1f} steps vs "
                    f"Q-learning {q['steps']:.1f}: EQ is {_compare(eq, q, 'steps', True)} Q-learning."
                )
        scripted_steps = _scripted_cell(analysis, TASKS["ball"], "steps")
        for e in active_entries(analysis, TASKS["ball"]):
            end = max(r["trials"] for r in rows if r["entry"] == e.key)
            g = _pick(rows, entry=e.key, rule="greedy", trials=end)
            b = _pick(rows, entry=e.key, rule="stochastic", trials=end)
            if g and b:
                ok = g["steps"] <= 2 * scripted_steps
                add(
                    f"- Ball, {e.label} after {end} trials: greedy {g['steps']:.1f}, Boltzmann "
                    f"{b['steps']:.1f} steps (scripted {scripted_steps:.1f}); the greedy policy "
                    f"{'meets' if ok else 'misses'} the issue's bar of 2 x the scripted steps."
                )
        for e in active_entries(analysis, TASKS["ball"]):
            if not analysis.configs[("ball", e.key)].callbacks.unification.enabled:
                continue
            r200 = _pick(basis, entry=e.key, trials=200)
            if r200 is not None:
                inside = r200["ci_low"] <= 2.5 <= r200["ci_high"]
                verdict = f"the paper value is {'inside' if inside else 'outside'} our interval"
                if r200["n_seeds"] < 2:
                    verdict = "one seed: no interval"
                add(
                    f"- Ball, {e.label}: {r200['n_basis']:.2f} [{r200['ci_low']:.2f}, {r200['ci_high']:.2f}] "
                    f"basis functions after 200 trials vs the paper's 2.5: "
                    f"{verdict}."
                )
    goalie = tables.get("goalie")
    if goalie:
        rows = goalie["curves"]
        last = max((r["trials"] for r in rows if r["entry"] == "eq_paper"), default=None)
        for rule in RULES:
            eq = _pick(rows, entry="eq_paper", rule=rule, trials=last)
            q = _pick(rows, entry="qlearning", rule=rule, trials=last)
            if eq and q:
                add(
                    f"- Goalie, {rule} rule, after {last} trials: save rate EQ (paper) "
                    f"{100 * eq['save_rate']:.0f}% "
                    f"vs Q-learning {100 * q['save_rate']:.0f}%: EQ is "
                    f"{_compare(eq, q, 'save_rate', False)} Q-learning."
                )
    for name in analysis.plan.tasks:
        tab = tables.get(name)
        if not tab:
            continue
        rows = tab["robustness"]
        metric, lower = ("steps", True) if name == "ball" else ("save_rate", False)
        for rule in RULES:
            for cond in TASKS[name].conditions[1:]:
                eq = _pick(rows, entry="eq_paper", condition=cond.key, rule=rule)
                q = _pick(rows, entry="qlearning", condition=cond.key, rule=rule)
                if eq and q:
                    scale = 100.0 if name == "goalie" else 1.0
                    unit = " points" if name == "goalie" else " steps"
                    add(
                        f"- Robustness, {name}, {cond.label}, {rule} rule: EQ (paper) is "
                        f"{_compare(eq, q, metric, lower)} Q-learning there; its change from the "
                        f"as-trained env is {_cell(eq, 'delta_' + metric, 1, scale)}{unit}, Q-learning's "
                        f"{_cell(q, 'delta_' + metric, 1, scale)}{unit}: EQ's change is "
                        f"{_compare(eq, q, 'delta_' + metric, lower)} Q-learning's."
                    )
    add("\nWhy the numbers can differ from the paper's, whatever they show:\n")
    add(
        "- **The tasks are reconstructions.** The paper describes its ball simulation in one figure "
        "(lost) and its goalie on a real robot; field size, speeds, camera model, time limit and the "
        "exact sensor coding here are the project's choices (`envs/ball.py`, `envs/goalie.py`). "
        "Steps to the ball depend on them directly; basis counts depend on them through how often "
        "rewards come."
    )
    add(
        "- **The Gaussian width is not in the paper.** The basis count after 200 trials hangs on it "
        "(`DEFAULT_WIDTH_SCALE` in `eqsb3/policies.py`, calibrated by measurement; see "
        "`../shared/paper/READING.md` in the project notes)."
    )
    add(
        "- **Ambiguous readings** (eq. 16's typo, eq. 23 printed vs. value-preserving, when S "
        "advances, how many pairs merge at once): the project's choices are documented in "
        "`eqsb3/unification.py`; other choices give other counts."
    )
    add(
        "- **Greedy vs. Boltzmann.** The paper's agents act by eq. 27. With the unnormalized output "
        "of eq. 3 and zero initial weights, merged and overlapping Gaussians inflate `U`; the "
        "Boltzmann draw still finds the ball while the greedy argmax can lock onto one action (often "
        "a spin) and hit the time limit. The greedy-safe `ball_eq.yaml` is the project's fix "
        "(settings in the table at the top); it is not the paper's algorithm, and its basis "
        "count is bounded below by its `min_basis`."
    )
    add(
        "- **Placements and seeds.** The paper averages 1000 placements per point and does not "
        "say over how many learning runs; we average over seeds with intervals, which the paper "
        "does not report.\n"
    )


# ----------------------------------------------------------------------------- main
def scripted_references(analysis: Analysis) -> list[dict[str, Any]]:
    """Measure the scripted policies in every condition (same protocol and placements).

    :param analysis: the analysis (``scripted`` is filled in)
    :return: rows for ``scripted.csv``
    """
    rows = []
    for name in analysis.plan.tasks:
        task = TASKS[name]
        config = next((c for (t, _), c in analysis.configs.items() if t == name), None)
        if config is None:
            continue
        out = analysis.scripted.setdefault(name, {})
        policy = FunctionPolicy(task.scripted)
        for row in robustness_rows(policy, config, task.conditions, analysis.plan.placements):
            out.setdefault(row["condition"], {})[row["rule"]] = row
            rows.append({"task": name, **row, **metric_of(task, row, analysis.limits[name])})
    return rows


def git_state() -> tuple[str, bool]:
    """The checkout's commit and whether it has uncommitted changes (read-only).

    :return: ``(commit, dirty)``; ``("unknown", False)`` outside a git checkout
    """
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = bool(
            subprocess.run(
                ["git", "status", "--porcelain"], cwd=REPO, capture_output=True, text=True, check=True
            ).stdout.strip()
        )
        return commit, dirty
    except (OSError, subprocess.CalledProcessError):
        return "unknown", False


def build_parser() -> argparse.ArgumentParser:
    """The command line.

    :return: the parser
    """
    parser = argparse.ArgumentParser(
        prog="python scripts/reproduce_paper.py",
        description="Reproduce the paper's ball and goalie experiments with eqsb3.train and the "
        "shipped configs.",
    )
    parser.add_argument(
        "--quick", action="store_true", help="a small version (2 seeds, 50 placements, 4 points)"
    )
    parser.add_argument(
        "--out", type=Path, help="output folder (default results/paper, --quick: results/paper_quick)"
    )
    parser.add_argument("--seeds", type=int, help="training seeds 0..N-1 (default 10, --quick 2)")
    parser.add_argument(
        "--placements", type=int, help="random placements per evaluation (default 200, --quick 50)"
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument(
        "--tasks", nargs="+", choices=sorted(TASKS), default=["ball", "goalie"], help="tasks to run"
    )
    parser.add_argument(
        "--entries",
        nargs="+",
        default=[],
        metavar="KEY",
        help="only these entries (qlearning eq_paper eq_greedy_safe eq_shipped dqn)",
    )
    parser.add_argument("--ball-trials", type=int, nargs="+", metavar="N", help="ball evaluation points")
    parser.add_argument("--goalie-trials", type=int, nargs="+", metavar="N", help="goalie evaluation points")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of every training config",
    )
    parser.add_argument(
        "--fresh", action="store_true", help="retrain even when a matching completed run exists"
    )
    parser.add_argument(
        "--analyze-only", action="store_true", help="no training: tables, plots and README from the runs"
    )
    return parser


def make_plan(args: argparse.Namespace) -> Plan:
    """Decide the plan from the command line.

    :param args: parsed arguments
    :return: the plan
    """
    quick = bool(args.quick)
    out = args.out or (REPO / ("results/paper_quick" if quick else "results/paper"))
    seeds = args.seeds if args.seeds is not None else (2 if quick else 10)
    placements = args.placements if args.placements is not None else (50 if quick else 200)
    if seeds < 1 or placements < 1 or args.workers < 1:
        raise SystemExit(f"{PROG}: error: --seeds, --placements and --workers must be >= 1")
    trials: dict[str, list[int]] = {}
    explicit = False
    for name in TASKS:
        given = getattr(args, f"{name}_trials")
        explicit |= given is not None
        default = TASKS[name].quick_trials if quick else TASKS[name].trials
        trials[name] = sorted(set(given if given is not None else default))
        if min(trials[name]) < 1:
            raise SystemExit(f"{PROG}: error: --{name}-trials must be >= 1")
    known = {e.key for t in TASKS.values() for e in t.entries}
    unknown = set(args.entries) - known
    if unknown:
        raise SystemExit(f"{PROG}: error: unknown entries {sorted(unknown)}; known: {sorted(known)}")
    return Plan(
        out=Path(out),
        tasks=list(dict.fromkeys(args.tasks)),
        entries=list(args.entries),
        seeds=list(range(seeds)),
        placements=placements,
        trials=trials,
        extend=not quick and not explicit,
        overrides=list(args.set),
        workers=args.workers,
        quick=quick,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run (or re-analyze) the reproduction.

    :param argv: command-line arguments
    :return: exit status: 0 all runs completed, 1 some failed, 130 interrupted
    """
    args = build_parser().parse_args(argv)
    plan = make_plan(args)
    started = time.time()
    plan.out.mkdir(parents=True, exist_ok=True)
    runs_dir = plan.out / "runs"
    (plan.out / ".gitignore").write_text("runs/\n", encoding="utf-8")

    configs: dict[tuple[str, str], Config] = {}
    duplicates: dict[tuple[str, str], str] = {}
    for name in plan.tasks:
        task = TASKS[name]
        seen: list[tuple[str, dict[str, Any]]] = []
        config_of = {e.key: e.config for e in task.entries}
        for entry in task.entries:
            if plan.entries and entry.key not in plan.entries:
                continue
            config = build_config(task, entry, plan)
            identity = config_identity(config)
            twin = next((key for key, ident in seen if ident == identity), None)
            if twin is not None:
                duplicates[(name, entry.key)] = twin
                print(f"{PROG}: {entry.config} is identical to {config_of[twin]}: not run twice")
                continue
            seen.append((entry.key, identity))
            configs[(name, entry.key)] = config

    jobs = []
    reuse: dict[tuple[str, str, int], Path] = {}
    for (name, key), config in configs.items():
        for seed in plan.seeds:
            found = None if args.fresh else find_completed_run(runs_dir, config, seed)
            if found is not None:
                reuse[(name, key, seed)] = found
            if args.analyze_only:
                continue
            jobs.append(
                Job(name, key, config, seed, runs_dir, plan.placements, TASKS[name].conditions, found)
            )
    jobs.sort(key=job_cost, reverse=True)
    n_reused = sum(j.reuse is not None for j in jobs)
    interrupted = False
    results: list[JobResult] = []
    if jobs:
        print(
            f"{PROG}: {len(jobs)} runs ({n_reused} reused) on {plan.workers} workers -> {runs_dir}",
            flush=True,
        )
        try:
            results = run_jobs(jobs, plan.workers)
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted", file=sys.stderr)
            interrupted = True
    failed = [r for r in results if r.status not in ("completed", "reused")]

    # --- read everything back
    records: dict[tuple[str, str], list[RunRecord]] = {}
    run_rows = []
    done = {
        (r.task, r.entry, r.seed): r for r in results if r.status in ("completed", "reused") and r.run_dir
    }
    for (name, key), config in configs.items():
        entry = next(e for e in TASKS[name].entries if e.key == key)
        for seed in plan.seeds:
            res = done.get((name, key, seed))
            run_dir = res.run_dir if res is not None else reuse.get((name, key, seed))
            if run_dir is None:
                continue
            rec = read_run(TASKS[name], entry, config, seed, run_dir)
            records.setdefault((name, key), []).append(rec)
            run_rows.append(
                {
                    "task": name,
                    "entry": key,
                    "config": entry.config,
                    "seed": seed,
                    "status": rec.status,
                    "reused": res is None or res.status == "reused",
                    "trainer_wall_time_s": rec.wall_time,
                    "final_n_basis": rec.basis[max(rec.basis)] if rec.basis else "",
                    "run_dir": os.path.relpath(run_dir, plan.out),
                }
            )
    if not records:
        print(f"{PROG}: no completed runs to analyze", file=sys.stderr)
        return 130 if interrupted else 1
    limits = {
        name: time_limit(TASKS[name].env_id, next(c for (t, _), c in configs.items() if t == name).env.kwargs)
        for name in plan.tasks
        if any(t == name for t, _ in configs)
    }
    analysis = Analysis(plan, configs, records, duplicates, {}, limits)
    print(f"{PROG}: analyzing {sum(len(v) for v in records.values())} runs", flush=True)

    out = plan.out
    entry_rows = []
    for (name, key), config in configs.items():
        entry = next(e for e in TASKS[name].entries if e.key == key)
        entry_rows.append(
            {
                "task": name,
                "entry": key,
                "label": entry.label,
                "config": entry.config,
                "settings": describe_entry(config),
            }
        )
    for (name, key), twin in duplicates.items():
        entry = next(e for e in TASKS[name].entries if e.key == key)
        entry_rows.append(
            {
                "task": name,
                "entry": key,
                "label": entry.label,
                "config": entry.config,
                "settings": f"identical to {twin}: not run",
            }
        )
    write_csv(out / "entries.csv", entry_rows)
    write_csv(out / "runs.csv", run_rows)
    write_csv(out / "scripted.csv", scripted_references(analysis))
    all_rows = []
    for (name, key), recs in records.items():
        for rec in recs:
            for r in rec.evaluations:
                all_rows.append(
                    {
                        "task": name,
                        "entry": key,
                        "seed": rec.seed,
                        **{k: r[k] for k in CSV_FIELDS},
                        "n_basis": basis_at(rec.basis, r["trials"], rec.initial_basis),
                        **(goalie_metrics(r, limits[name]) if name == "goalie" else {}),
                    }
                )
    write_csv(out / "evaluations_all.csv", all_rows)

    tables: dict[str, dict[str, Any]] = {}
    drawn: dict[str, list[tuple[str, RunRecord, list[str]]]] = {}
    over_trials: list[dict[str, Any]] = []
    robust_all: list[dict[str, Any]] = []
    robust_raw: list[dict[str, Any]] = []
    for name in plan.tasks:
        task = TASKS[name]
        if not active_entries(analysis, task):
            continue
        tab: dict[str, Any] = {"curves": curves(analysis, task), "basis": basis_table(analysis, task)}
        tab["robustness"], raw = robustness_table(analysis, task)
        tab["allocation"] = allocation_rows(analysis, task)
        tables[name] = tab
        write_csv(out / f"{name}_curves.csv", tab["curves"])
        write_csv(out / f"{name}_basis.csv", tab["basis"])
        write_csv(out / f"{name}_allocation.csv", tab["allocation"])
        over = basis_over_trials(analysis, task)
        over_trials += over
        robust_all += tab["robustness"]
        robust_raw += raw
        if name == "ball":
            metrics = [
                ("steps", "mean steps to get the ball", 1.0),
                ("success_rate", "success rate (%)", 100.0),
            ]
        else:
            metrics = [
                ("save_rate", "save rate (%)", 100.0),
                ("between_fraction", "time between ball and goal (% of steps)", 100.0),
                ("saved_length", "length of saved shots (steps)", 1.0),
            ]
        plot_curves(
            analysis,
            task,
            tab["curves"],
            metrics,
            out / f"{name}_{'steps' if name == 'ball' else 'curves'}.png",
        )
        plot_basis(analysis, task, over, out / f"{name}_basis.png")
        drawn[name] = plot_allocation(analysis, task, out / f"{name}_allocation.png")
    write_csv(out / "basis_over_trials.csv", over_trials)
    write_csv(out / "robustness.csv", robust_all)
    write_csv(out / "robustness_raw.csv", robust_raw)
    plot_robustness(analysis, {k: v["robustness"] for k, v in tables.items()}, out / "robustness.png")

    commit, dirty = git_state()
    import stable_baselines3
    import torch

    manifest = {
        "command": "python scripts/reproduce_paper.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "started": datetime.fromtimestamp(started).isoformat(timespec="seconds"),
        "wall_time_s": round(time.time() - started, 1),
        "commit": commit,
        "dirty": dirty,
        "workers": plan.workers,
        "seeds": plan.seeds,
        "placements": plan.placements,
        "trials": plan.trials,
        "extend_to_config_budget": plan.extend,
        "overrides": plan.overrides,
        "quick": plan.quick,
        "runs": len(run_rows),
        "failed": [dataclasses.asdict(r) | {"run_dir": str(r.run_dir)} for r in failed],
        "interrupted": interrupted,
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "torch": torch.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "matplotlib": matplotlib.__version__,
        },
    }
    if args.analyze_only:
        previous = plan.out / "manifest.json"
        if previous.is_file():
            old = json.loads(previous.read_text())
            manifest.update(
                {k: old[k] for k in ("command", "started", "wall_time_s", "commit", "dirty") if k in old}
            )
            manifest["reanalyzed"] = datetime.now().isoformat(timespec="seconds")
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n", encoding="utf-8")
    write_readme(analysis, tables, drawn, manifest, out / "README.md")
    print(f"{PROG}: wrote {out} in {time.time() - started:.0f} s", flush=True)
    if interrupted:
        return 130
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
