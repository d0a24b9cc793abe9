"""``python -m eqsb3.train``: one trainer for EQ, Q-learning and every SB3 baseline.

::

    python -m eqsb3.train                                 # the shipped ball_eq config
    python -m eqsb3.train --config configs/ball_dqn.yaml  # a config file (or a shipped name: ball_dqn)
    python -m eqsb3.train --config ball_eq --seed 0 1 2 --set budget.n_episodes=50 --log-dir runs
    python -m eqsb3.train --resume runs/ball_eq/eq_seed0_20250101-120000/checkpoints/model_5000_steps.zip

Each seed runs in ``<log-dir>/<config name>/<algo>_seed<N>_<timestamp>/``; what it holds,
``--resume``, Ctrl-C (exit 130) and config errors (one line, exit 2): README, "Train".
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import json
import math
import multiprocessing
import os
import shutil
import signal
import sys
import time
from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common import callbacks as sb3_callbacks
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ProgressBarCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from eqsb3.callbacks import (
    RobustnessCallback,
    RunCheckpointCallback,
    StopTrainingOnInterrupt,
    StopTrainingOnMaxTrials,
    TrialCounter,
    TrialEvalCallback,
    TrialProgressBarCallback,
)
from eqsb3.config import (
    Config,
    ConfigError,
    algo_kwargs,
    check_config,
    dump_config,
    load_config,
    packaged_configs,
    resolve_algorithm,
    resolve_resume,
    sidecar,
    vec_normalize_kwargs,
)
from eqsb3.evaluation import EvaluationResult, time_limit_of
from eqsb3.growth import Growth
from eqsb3.io import handling_sigint, write_json_atomic, write_text_atomic
from eqsb3.schema import EXIT_INTERRUPTED, cli_error, one_line, run_cli
from eqsb3.serialization import LOAD_ERRORS
from eqsb3.unification import UnificationCallback

PROG = "eqsb3.train"
FINAL_KEYS = ("trials", "timesteps", "n_episodes", "mean_steps_to_goal", "mean_reward")  # of status.json


@dataclasses.dataclass
class RunResult:
    """What one run left behind."""

    run_dir: Path
    status: str  #: ``completed`` or ``interrupted``
    timesteps: int  #: env steps trained (including those before a resume)
    trials: int  #: trials (episodes over all envs) trained
    evaluations: dict[str, EvaluationResult]  #: the last evaluation by rule (empty without evaluation)
    evaluated_after: int | None  #: trials trained at that evaluation
    n_basis: int | None  #: EQ's number of basis functions at the end (None for other algorithms)
    wall_time: float  #: seconds spent in this run
    callbacks: dict[str, Any] = dataclasses.field(default_factory=dict)  #: the named ones, at the end


# ----------------------------------------------------------------------------- helpers
def make_run_dir(log_dir: str | Path, config: Config, seed: int) -> Path:
    """Create ``<log_dir>/<name>/<algo>_seed<N>_<timestamp>/`` (a suffix keeps it unique)."""
    assert config.name is not None
    base = Path(log_dir) / config.name
    base.mkdir(parents=True, exist_ok=True)
    algo = config.algo.name.rsplit(":", 1)[-1].lower()  # the short name, or the class name
    stem = f"{algo}_seed{seed}_{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    for i in range(1000):
        path = base / (stem if i == 0 else f"{stem}-{i}")
        with contextlib.suppress(FileExistsError):
            path.mkdir()
            return path
    raise RuntimeError(f"could not create a unique run folder under {base}")  # pragma: no cover


def want_progress_bar(setting: bool | str, stream: Any = None) -> bool:
    """Whether to show SB3's progress bar (``auto``: in a terminal, unless ``CI`` is set)."""
    stream = sys.stderr if stream is None else stream
    if setting is False:
        return False
    if setting == "auto":
        ci = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
        if ci or not (hasattr(stream, "isatty") and stream.isatty()):
            return False
    if sb3_callbacks.tqdm is None:  # SB3's progress bar needs tqdm and rich
        notice = "no progress bar: it needs tqdm and rich (pip install tqdm rich)"
        print(f"{PROG}: notice: {notice}; set logging.progress_bar=false to silence this", file=sys.stderr)
        return False
    return True


def make_env(config: Config, seed: int, checkpoint: Path | None = None) -> VecEnv:
    """The training env: SB3's ``make_vec_env`` (Monitor-wrapped copies, seeded ``seed + i``), in
    a VecNormalize with ``env.normalize`` (the statistics saved beside ``checkpoint``, if given)."""
    subproc = config.env.vec_env == "subproc"
    env = make_vec_env(
        config.env.id,
        n_envs=config.env.n_envs,
        seed=seed,
        env_kwargs=config.env.kwargs,
        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv,
        wrapper_class=WorkerIgnoresSigint if subproc else None,
    )
    if (normalize := vec_normalize_kwargs(config)) is None:
        return env
    if checkpoint is None:
        return construct("env.normalize", "VecNormalize", VecNormalize, env, **normalize)
    return load_statistics(checkpoint, env, "resume")


def load_statistics(checkpoint: Path, env: VecEnv, key: str) -> VecNormalize:
    """``env`` in the VecNormalize statistics saved beside a checkpoint or ``model.zip`` (``env.normalize``);
    when they cannot be read the env is closed and :class:`ConfigError` names ``key``."""
    stats = sidecar(checkpoint, "vecnormalize_", "pkl")
    try:
        return VecNormalize.load(str(stats), env)
    except LOAD_ERRORS as exc:
        _close(env)
        expected = "expected the VecNormalize statistics of the checkpoint (env.normalize)"
        raise ConfigError(key, f"{expected}, found {stats}: {one_line(exc)}") from None


class WorkerIgnoresSigint(gym.Wrapper):
    """Makes a SubprocVecEnv worker ignore SIGINT: a terminal's Ctrl-C reaches the whole
    process group, and the trainer decides how to stop (:class:`StopTrainingOnInterrupt`)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        if multiprocessing.parent_process() is not None:  # only inside a worker process
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def construct(key: str, name: str, make: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``make(*args, **kwargs)``; a rejected argument is a one-line :class:`ConfigError` at ``key``."""
    try:
        return make(*args, **kwargs)
    except (ValueError, TypeError, AssertionError) as exc:
        raise ConfigError(key, f"expected values {name} accepts, found an error: {one_line(exc)}") from None


def _trials_at(checkpoint: Path) -> int:
    """Trials done at ``checkpoint``: from its ``.json`` sidecar, or the ``status.json`` beside a
    final ``model.zip`` (raises :class:`ConfigError` when unreadable); else 0."""
    for path in (checkpoint.with_suffix(".json"), checkpoint.parent / "status.json"):
        if path.is_file():
            try:
                return int(json.loads(path.read_text())["trials"])
            except (ValueError, KeyError, TypeError, OSError) as exc:
                expected = f"expected a readable {path.name} with the trial count"
                raise ConfigError("resume", f"{expected}, found {path}: {one_line(exc)}") from None
    return 0


def resume_seed(seed: int, num_timesteps: int) -> int:
    """The 32-bit seed of a run resumed after ``num_timesteps`` steps: fresh env and action
    draws (not the run's start again), the same ones every time that checkpoint is resumed."""
    return int(np.random.SeedSequence([seed, num_timesteps]).generate_state(1)[0])


def _save_atomic(save: Callable[[Path], Any], path: Path) -> None:
    """``save`` to a temporary file renamed over ``path``."""
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    save(tmp)
    os.replace(tmp, path)


def _close(env: VecEnv | None) -> None:
    if env is not None:
        with contextlib.suppress(OSError, EOFError):  # subprocess workers already gone after a Ctrl-C
            env.close()


# ----------------------------------------------------------------------------- one run
def build_model(config: Config, env: VecEnv, seed: int) -> tuple[BaseAlgorithm, int]:
    """``(model, trials already done)``: the algorithm constructed, or loaded from ``config.resume``
    (raises :class:`ConfigError` when it rejects the config's kwargs or the checkpoint is unreadable)."""
    algo_cls = resolve_algorithm(config.algo.name)
    if config.resume is None:
        kwargs = {"seed": seed, "verbose": config.logging.verbose, "device": config.algo.device}
        kwargs |= {"policy_kwargs": copy.deepcopy(config.algo.policy_kwargs) or None}
        kwargs |= algo_kwargs(config)
        return construct("algo", algo_cls.__name__, algo_cls, config.algo.policy, env, **kwargs), 0
    checkpoint = resolve_resume(config.resume)
    trials = _trials_at(checkpoint)
    try:
        model = algo_cls.load(checkpoint, env=env, device=config.algo.device, print_system_info=False)
    except LOAD_ERRORS as exc:
        expected = f"a readable model file, found {checkpoint}"
        if "spaces do not match" in str(exc):  # a model of another env: not a damaged file
            expected = f"values {algo_cls.__name__} accepts, found an error"
        raise ConfigError("resume", f"expected {expected}: {one_line(exc)}") from None
    # this also seeds the env's next reset, which the first learn() call makes
    model.set_random_seed(resume_seed(seed, model.num_timesteps))
    buffer = sidecar(checkpoint, "replay_buffer_", "pkl")
    if buffer.is_file() and hasattr(model, "load_replay_buffer"):
        model.load_replay_buffer(buffer)
    return model, trials


def build_callbacks(
    config: Config, run_dir: Path, initial_trials: int, checkpoint: Path | None
) -> tuple[list[BaseCallback], dict[str, Any]]:
    """The run's callbacks in the order SB3 calls them (unification, as part of EQ's update, the
    trial counter, evaluation, the trial budget, checkpoints, the progress bar) and the named ones
    (``unification``, ``counter``, ``evaluation``); ``checkpoint``'s unification state is loaded."""
    named: dict[str, Any] = {}
    callbacks: list[BaseCallback] = []
    verbose = config.logging.verbose
    start_of = {"initial_trials": initial_trials, "verbose": verbose}
    uni, grow = config.callbacks.unification, config.callbacks.growth
    if uni.enabled or grow.enabled:
        # every field of a config section is an argument; None: the default
        kwargs = {k: v for k, v in dataclasses.asdict(uni).items() if k != "enabled" and v is not None}
        kwargs.update(log_figure=uni.log_figure and config.logging.tensorboard, verbose=verbose)
        if grow.enabled:
            grow_kwargs = {k: v for k, v in dataclasses.asdict(grow).items() if k != "enabled"}
            kwargs["growth"] = construct("callbacks.growth", "Growth", Growth, **grow_kwargs)
        unification = named["unification"] = construct(
            "callbacks.unification", "UnificationCallback", UnificationCallback, merge=uni.enabled, **kwargs
        )
        if checkpoint is not None and (state := sidecar(checkpoint, "unification_", "npz")).is_file():
            try:
                unification.load(state)
            except LOAD_ERRORS as exc:
                expected = "expected a readable unification state"
                raise ConfigError("resume", f"{expected}, found {state}: {one_line(exc)}") from None
        callbacks.append(unification)
    counter = named["counter"] = TrialCounter(initial_trials)
    callbacks.append(counter)
    ev = config.callbacks.evaluation
    if ev.enabled:
        eval_env = make_vec_env(config.env.id, ev.n_envs, ev.seed, env_kwargs=config.env.kwargs)
        if (normalize := vec_normalize_kwargs(config)) is not None:  # synced before each evaluation
            eval_env = VecNormalize(eval_env, **normalize | {"training": False, "norm_reward": False})
        common = {"rules": ev.rules, "seed": ev.seed}
        when = {"at_trials": ev.at_trials, "every_steps": ev.every_steps, "final": ev.final}
        csv = run_dir / "evaluations.csv"
        evaluation = named["evaluation"] = TrialEvalCallback(
            eval_env, n_eval_episodes=ev.n_episodes, csv_path=csv, **when, **common, **start_of
        )
        callbacks.append(evaluation)
        if ev.conditions:
            robust = {"env_id": config.env.id, "env_kwargs": config.env.kwargs, "conditions": ev.conditions}
            robust |= {"n_episodes": ev.n_episodes, "n_envs": ev.n_envs, **common}
            callbacks.append(RobustnessCallback(run_dir / "robustness.csv", counter, **robust))
    if config.budget.n_episodes is not None:
        callbacks.append(StopTrainingOnMaxTrials(config.budget.n_episodes, initial_trials, verbose=verbose))
    ck = config.callbacks.checkpoint
    if ck.enabled:
        kwargs = {"n_envs": config.env.n_envs, "unification": named.get("unification"), **start_of}
        path, buffer = str(run_dir / "checkpoints"), ck.save_replay_buffer
        callbacks.append(RunCheckpointCallback(ck.save_freq, path, save_replay_buffer=buffer, **kwargs))
    if want_progress_bar(config.logging.progress_bar):
        if config.budget.n_episodes is not None and config.budget.n_timesteps is None:
            callbacks.append(TrialProgressBarCallback(config.budget.n_episodes, initial_trials))
        else:
            callbacks.append(ProgressBarCallback())
    return callbacks, named


def total_timesteps(config: Config, model: BaseAlgorithm, trials_done: int) -> int:
    """The ``total_timesteps`` for ``learn``, counted from the model's current steps. With
    only a trial budget it is an upper bound (every remaining trial at the time limit, plus
    one step for stopping one step late); the trial budget stops training."""
    budget = config.budget
    if budget.n_timesteps is not None:
        return max(budget.n_timesteps - model.num_timesteps, 0)
    assert budget.n_episodes is not None and model.env is not None
    n_envs = model.env.num_envs
    limit = time_limit_of(model.env)
    assert limit is not None, "check_config guarantees a time limit or n_timesteps"
    remaining = max(budget.n_episodes - trials_done, 0)
    return (math.ceil(remaining / n_envs) * limit + 1) * n_envs


def run(config: Config, seed: int, log_dir: str | Path = "runs") -> RunResult:
    """Train one seed of a config that passed :func:`~eqsb3.config.check_config`, in its own run folder.
    A constructor rejecting the config raises :class:`ConfigError` and leaves no run folder; a
    Ctrl-C saves model.zip and marks the run ``interrupted``; another error marks it ``failed``."""
    started = time.time()
    run_config = copy.deepcopy(config)
    run_config.seeds = [seed]
    if run_config.resume is not None:
        run_config.resume = str(Path(run_config.resume).resolve())
    checkpoint = resolve_resume(run_config.resume) if run_config.resume is not None else None

    env, run_dir = make_env(run_config, seed, checkpoint), None
    try:
        model, initial_trials = build_model(run_config, env, seed)
        run_dir = make_run_dir(log_dir, run_config, seed)
        callbacks, named = build_callbacks(run_config, run_dir, initial_trials, checkpoint)
    except BaseException:  # a config error found this late still leaves no run folder behind
        _close(env)
        if run_dir is not None:
            shutil.rmtree(run_dir, ignore_errors=True)
            with contextlib.suppress(OSError):
                run_dir.parent.rmdir()  # the config's folder, if this run was its first
        raise
    first = {"timesteps_at_start": int(model.num_timesteps)}  # > 0 after a resume
    status = "failed"
    try:
        repeat = f"python -m eqsb3.train --config {run_dir / 'config.yaml'}"
        header = f"Resolved config of run {run_dir.name}; repeat it with\n{repeat}"
        write_text_atomic(run_dir / "config.yaml", dump_config(run_config, header=header))
        _write_status(run_dir, "running", run_config, seed, model, initial_trials, started, **first)
        formats = ["csv", *(["tensorboard"] if run_config.logging.tensorboard else [])]
        formats += ["stdout"] if run_config.logging.verbose else []
        model.set_logger(configure(str(run_dir), formats))
        steps = total_timesteps(run_config, model, initial_trials)
        what = f"{run_config.name} seed {seed}: training {run_config.algo.name} on {run_config.env.id}"
        print(f"{PROG}: {what} -> {run_dir}", flush=True)
        interrupt = StopTrainingOnInterrupt(PROG)
        with handling_sigint(interrupt.on_sigint):  # a no-op outside the main thread
            model.learn(
                total_timesteps=steps,
                callback=CallbackList([*callbacks, interrupt]),
                log_interval=run_config.logging.log_interval,
                reset_num_timesteps=checkpoint is None,
                progress_bar=False,
            )
        status = "interrupted" if interrupt.interrupted else "completed"
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        with handling_sigint(signal.SIG_IGN):  # a second Ctrl-C must not break the save
            try:
                trials = named["counter"].n_trials
                if status == "failed":
                    _write_status(run_dir, status, run_config, seed, model, trials, started, **first)
                else:
                    result = _finish(run_dir, status, run_config, seed, model, named, started, first)
            finally:
                _close(env)
                if "evaluation" in named:
                    _close(named["evaluation"].eval_env)
                with contextlib.suppress(AttributeError):  # no logger yet after a very early Ctrl-C
                    model.logger.close()
    return result


def _write_status(
    run_dir: Path, status: str, config: Config, seed: int, model: BaseAlgorithm, trials: int, started: float,
    **extra: Any,
) -> None:  # fmt: skip
    data = {
        "status": status,
        "config": config.name,
        "algo": config.algo.name,
        "env": config.env.id,
        "seed": seed,
        "timesteps": int(model.num_timesteps),
        "trials": trials,
        "started": datetime.fromtimestamp(started).isoformat(timespec="seconds"),
        "wall_time_s": round(time.time() - started, 3),
        "resumed_from": config.resume,
    }
    write_json_atomic(run_dir / "status.json", data | extra)


def _finish(
    run_dir: Path, status: str, config: Config, seed: int, model: BaseAlgorithm, named: dict[str, Any],
    started: float, first: dict[str, int],
) -> RunResult:  # fmt: skip
    """Save the final model and state, write status.json and print the summary."""
    evaluation, n_basis = named.get("evaluation"), getattr(model.policy, "n_basis", None)
    history = evaluation.history if evaluation is not None else []
    results = dict(evaluation.last_results) if evaluation is not None else {}
    after, trials = history[-1]["trials"] if history else None, named["counter"].n_trials
    n_basis = int(n_basis) if n_basis is not None else None
    result = RunResult(run_dir, status, int(model.num_timesteps), trials, results, after, n_basis, 0.0, named)
    _save_atomic(model.save, run_dir / "model.zip")
    if "unification" in named:
        _save_atomic(named["unification"].save, run_dir / "unification.npz")
    if (vec_normalize := model.get_vec_normalize_env()) is not None:
        _save_atomic(vec_normalize.save, run_dir / "vecnormalize.pkl")
    final = {}
    for rule, r in result.evaluations.items():
        row = r.row(result.evaluated_after, evaluation.last_eval_timesteps)  # type: ignore[union-attr]
        final[rule] = {k: row[k] for k in FINAL_KEYS}
        final[rule]["success_rate"] = None if math.isnan(r.success_rate) else r.success_rate
    extra = {"final_evaluation": final, "n_basis": result.n_basis, **first}
    _write_status(run_dir, status, config, seed, model, result.trials, started, **extra)
    result.wall_time = time.time() - started
    print(summary(result, config), flush=True)
    return result


def summary(result: RunResult, config: Config) -> str:
    """The lines printed at the end of a run."""
    lines = [
        f"{PROG}: {config.name} seed {config.seeds[0]} {result.status}: {result.trials} trials, "
        f"{result.timesteps} steps, {result.wall_time:.1f} s -> {result.run_dir}"
    ]
    if result.evaluations:
        stochastic = "Boltzmann (eq. 27)" if result.n_basis is not None else "stochastic"
        parts, first = [], next(iter(result.evaluations.values()))
        goal = first.successes is not None  # else the env has no goal to count steps to
        for rule, r in result.evaluations.items():
            success = f", success {100 * r.success_rate:.0f}%" if goal else ""
            value = r.mean_steps_to_goal if goal else r.mean_reward
            parts.append(f"{stochastic if rule == 'stochastic' else rule} {value:.1f}{success}")
        where = f"after {result.evaluated_after} trials, over {first.n_episodes} placements"
        lines.append(f"  {'mean steps to the goal' if goal else 'mean return'} {where}: " + "; ".join(parts))
    if result.n_basis is not None:
        lines.append(f"  basis functions: {result.n_basis}")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.train``."""
    shipped = [n for n in sorted(packaged_configs()) if not n.startswith(("compare_", "paper_", "tune_"))]
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Train EQ, Q-learning or an SB3 baseline from a YAML config.",
        epilog=f"Shipped configs: {', '.join(shipped)} (ball_eq is the default).",
    )
    add = parser.add_argument
    help_config = "a YAML config file or a shipped config's name (default: ball_eq)"
    add("--config", metavar="FILE|NAME", help=help_config)
    add("--seed", type=int, nargs="+", metavar="N", help="seeds to run (replaces seeds)")
    help_set = "override a config key (dotted for nested keys; the value is parsed as YAML); repeatable"
    add("--set", action="append", default=[], metavar="KEY=VALUE", help=help_set)
    add("--log-dir", default="runs", help="where run folders go (default: runs)")
    help_resume = "continue from a checkpoint .zip or a run folder (same as --set resume=...)"
    add("--resume", metavar="CHECKPOINT", help=help_resume)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.train``."""
    args = build_parser().parse_args(argv)
    try:
        config = check_config(load_config(args.config, args.set, args.seed, args.resume))
        for seed in config.seeds:  # one after another; a Ctrl-C stops them
            if run(config, seed, args.log_dir).status == "interrupted":
                return EXIT_INTERRUPTED
    except (ConfigError, KeyboardInterrupt) as exc:
        return cli_error(PROG, exc)
    return 0


if __name__ == "__main__":
    run_cli(main)
