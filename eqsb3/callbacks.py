"""SB3 callbacks that glue the trainer together: trials, stopping, checkpoints, evaluation, progress.

A *trial* is the paper's unit: one finished episode, summed over the training envs. SB3
calls ``on_step`` after ``env.step`` but *before* the transition is learned from, so the
trial-based callbacks act one step after trial ``N`` ends: "after N trials" means N trials
learned from (as far as the algorithm's update schedule goes).
"""

from __future__ import annotations

import bisect
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common import callbacks as sb3_callbacks
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CheckpointCallback,
    EvalCallback,
    ProgressBarCallback,
    StopTrainingOnMaxEpisodes,
)
from stable_baselines3.common.vec_env import VecEnv, sync_envs_normalization

from eqsb3.evaluation import (
    CSV_FIELDS,
    ROBUSTNESS_FIELDS,
    EvaluationResult,
    Rule,
    evaluate,
    evaluate_conditions,
)
from eqsb3.io import deferred_sigint, write_csv, write_json_atomic


class TrialCounterMixin:
    """Counts trials (finished episodes over all envs) from SB3's ``dones`` local into ``n_trials``."""

    n_trials: int
    locals: dict[str, Any]

    def _count_trials(self) -> int:
        """Add this step's finished episodes to ``n_trials`` and return their number."""
        dones = self.locals.get("dones")
        done = int(np.sum(dones)) if dones is not None else 0
        self.n_trials += done
        return done


class StopTrainingOnMaxTrials(TrialCounterMixin, StopTrainingOnMaxEpisodes):
    """SB3's :class:`StopTrainingOnMaxEpisodes` counting trials over all envs (not per env),
    stopping one step after the last trial ends so that its last transition is learned."""

    def __init__(self, max_trials: int, initial_trials: int = 0, verbose: int = 0) -> None:
        super().__init__(max_episodes=max_trials, verbose=verbose)
        self.n_trials = initial_trials
        self._reached = initial_trials >= max_trials

    def _on_step(self) -> bool:
        if self._reached:
            if self.verbose >= 1:
                print(f"Stopping training after {self.n_trials} trials ({self.num_timesteps} steps)")
            return False
        self._count_trials()
        self.n_episodes = self.n_trials
        self._reached = self.n_trials >= self.max_episodes
        return True


class RunCheckpointCallback(TrialCounterMixin, CheckpointCallback):
    """SB3's :class:`CheckpointCallback`, also saving EQ's ``unification`` state, the VecNormalize
    statistics (as SB3's ``save_vecnormalize``) and, last, ``<prefix>_<N>_steps.json`` (timesteps, trials):
    the checkpoint is complete. It falls due every ``save_freq`` env steps (over ``n_envs``) and
    is written at the next rollout start, once every step it counts has been learned from (SB3's
    saves in ``on_step``, before the step is stored: a resume would lose it).
    """

    def __init__(
        self,
        save_freq: int,
        save_path: str,
        n_envs: int = 1,
        unification: BaseCallback | None = None,
        initial_trials: int = 0,
        save_replay_buffer: bool = False,
        verbose: int = 0,
    ) -> None:
        every = max(save_freq // n_envs, 1)
        super().__init__(every, save_path, "model", save_replay_buffer, verbose=verbose)
        self.unification = unification
        self.n_trials = initial_trials
        self.due = False

    def _on_step(self) -> bool:
        self._count_trials()
        if self.n_calls % self.save_freq == 0:
            self.due = True  # written at the next rollout start, once this step is learned
        return True

    def _on_rollout_start(self) -> None:
        if not self.due:
            return
        self.due = False
        self.num_timesteps = self.model.num_timesteps
        with deferred_sigint():  # a Ctrl-C waits until the checkpoint is whole
            self.model.save(self._checkpoint_path(extension="zip"))
            buffer = getattr(self.model, "replay_buffer", None)
            if self.save_replay_buffer and buffer is not None:
                self.model.save_replay_buffer(self._checkpoint_path("replay_buffer_", extension="pkl"))  # type: ignore[attr-defined]
            if self.unification is not None:
                self.unification.save(self._checkpoint_path("unification_", "npz"))  # type: ignore[attr-defined]
            if (vec_normalize := self.model.get_vec_normalize_env()) is not None:
                vec_normalize.save(self._checkpoint_path("vecnormalize_", extension="pkl"))
            done = {"timesteps": self.num_timesteps, "trials": self.n_trials}
            write_json_atomic(Path(self._checkpoint_path(extension="json")), done)


class StopTrainingOnInterrupt(BaseCallback):
    """With :meth:`on_sigint` the SIGINT handler (``with eqsb3.io.handling_sigint(cb.on_sigint)``), a first
    Ctrl-C sets ``interrupted`` and stops training at the end of the step (EQ learns it), a second raises
    ``KeyboardInterrupt``."""

    def __init__(self, prog: str = "") -> None:
        super().__init__()
        self.prog = prog
        self.interrupted = False

    def _on_step(self) -> bool:
        return not self.interrupted

    def on_sigint(self, signum: int, frame: Any) -> None:
        if self.interrupted:
            raise KeyboardInterrupt
        self.interrupted = True
        print(f"{self.prog}: stopping after this step (Ctrl-C again to abort)", file=sys.stderr, flush=True)


class TrialProgressBarCallback(TrialCounterMixin, ProgressBarCallback):
    """SB3's :class:`ProgressBarCallback` counting trials of a trial budget instead of steps."""

    def __init__(self, total_trials: int, initial_trials: int = 0) -> None:
        super().__init__()
        self.total_trials = total_trials
        self.n_trials = initial_trials

    def _on_training_start(self) -> None:
        self.pbar = sb3_callbacks.tqdm(total=self.total_trials - self.n_trials, unit="trial")

    def _on_step(self) -> bool:
        if done := self._count_trials():
            self.pbar.update(done)
        return True


class TrialCounter(TrialCounterMixin, BaseCallback):
    """Counts trials (finished episodes over all envs): the trainer's record of progress."""

    def __init__(self, initial_trials: int = 0) -> None:
        super().__init__()
        self.n_trials = initial_trials

    def _on_step(self) -> bool:
        self._count_trials()
        return True


class TrialEvalCallback(TrialCounterMixin, EvalCallback):
    """Evaluate by the paper's protocol one step after given trial counts end (a row records the
    actual count), and/or every k steps: ``eval/*`` tags (the others rules' ``_<rule>``, the
    greedy one's bare) to the logger, rows to ``csv_path`` (None: no file). Keywords as in
    :class:`eqsb3.config.EvaluationConfig`."""

    def __init__(
        self,
        eval_env: VecEnv | gym.Env,
        at_trials: Sequence[int] | None = (10, 20, 30, 40, 50, 100, 150, 200),
        every_steps: int | None = None,
        n_eval_episodes: int = 100,
        rules: Sequence[Rule] = ("greedy", "stochastic"),
        seed: int = 12345,
        csv_path: str | Path | None = None,
        final: bool = True,
        initial_trials: int = 0,
        verbose: int = 0,
    ) -> None:
        super().__init__(eval_env, n_eval_episodes=n_eval_episodes, eval_freq=0, verbose=verbose, warn=False)
        self.at_trials = sorted(set(at_trials or ()))
        self.every_steps = every_steps
        self.rules = list(rules)
        self.primary = "greedy" if "greedy" in self.rules else self.rules[0]
        self.seed = seed
        self.csv_path = Path(csv_path) if csv_path is not None else None
        self.final = final
        self.n_trials = initial_trials
        self._next_target = bisect.bisect_right(self.at_trials, initial_trials)  # at_trials[:i] are done
        self._pending = False
        self.last_eval_timesteps: int | None = None
        self.eval_time_s = 0.0  # seconds spent evaluating (``time/eval_time_s``: training speed without it)
        self.last_results: dict[str, EvaluationResult] = {}
        self.history: list[dict[str, Any]] = []

    def _init_callback(self) -> None:  # not EvalCallback's: it warns on subproc vs dummy envs
        if self.csv_path is not None:
            self.csv_path.parent.mkdir(parents=True, exist_ok=True)
        self._periods_done = self.model.num_timesteps // self.every_steps if self.every_steps else 0

    def _on_step(self) -> bool:
        due = self._pending
        self._pending = False
        if self._count_trials() and bisect.bisect_right(self.at_trials, self.n_trials) > self._next_target:
            self._next_target = bisect.bisect_right(self.at_trials, self.n_trials)
            self._pending = True
        if self.every_steps and self.num_timesteps // self.every_steps > self._periods_done:
            self._periods_done = self.num_timesteps // self.every_steps
            due = True
        if due:
            self.evaluate_now()
        return True

    def _on_training_end(self) -> None:
        if self._pending or (self.final and self.last_eval_timesteps != self.model.num_timesteps):
            self.num_timesteps = self.model.num_timesteps
            self.evaluate_now()

    def evaluate_now(self) -> None:
        """Evaluate now by every rule, log the ``eval/*`` tags, add the rows to the CSV."""
        if self.model.get_vec_normalize_env() is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        started = time.perf_counter()
        episodes, seed = self.n_eval_episodes, self.seed
        results = {r: evaluate(self.model, self.eval_env, episodes, r, seed) for r in self.rules}  # type: ignore[arg-type]
        self.history += [result.row(self.n_trials, self.num_timesteps) for result in results.values()]
        if self.csv_path is not None:
            write_csv(self.csv_path, self.history, CSV_FIELDS)
        for rule, result in results.items():
            suffix = "" if rule == self.primary else f"_{rule}"  # the greedy rule's tags bare
            self.logger.record(f"eval/mean_steps_to_goal{suffix}", result.mean_steps_to_goal)
            self.logger.record(f"eval/mean_reward{suffix}", result.mean_reward)
            if result.successes is not None:
                self.logger.record(f"eval/success_rate{suffix}", result.success_rate)
            if self.verbose >= 1:
                where = f"after {self.n_trials} trials ({self.num_timesteps} steps), {rule}"
                r = result
                print(f"Eval {where}: steps to goal {r.mean_steps_to_goal:.1f}, success {r.success_rate:.2f}")
        self.eval_time_s += time.perf_counter() - started
        self.logger.record("eval/trials", self.n_trials)
        self.logger.record("time/eval_time_s", round(self.eval_time_s, 3), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        primary = results[self.primary]  # EvalCallback's attributes
        self.last_mean_reward = primary.mean_reward
        self.best_mean_reward = max(self.best_mean_reward, primary.mean_reward)
        self.last_eval_timesteps = self.num_timesteps
        self.last_results = results


class RobustnessCallback(BaseCallback):
    """When training ends, :func:`eqsb3.evaluation.evaluate_conditions` (``evaluate_kwargs``) of the
    final model into ``csv_path`` (the robustness test); ``counter`` gives the ``trials`` column."""

    def __init__(
        self, csv_path: Path, counter: TrialCounterMixin | None = None, **evaluate_kwargs: Any
    ) -> None:
        super().__init__()
        self.csv_path, self.counter, self.evaluate_kwargs = csv_path, counter, evaluate_kwargs

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        trials = self.counter.n_trials if self.counter is not None else None
        rows = evaluate_conditions(
            self.model, **self.evaluate_kwargs, trials=trials, timesteps=self.num_timesteps
        )
        write_csv(self.csv_path, rows, ROBUSTNESS_FIELDS)
