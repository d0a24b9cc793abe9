"""SB3 callbacks that glue the trainer together: trials, stopping, checkpoints, progress.

A *trial* is the paper's unit: one finished episode. With several training envs the
trials of all envs are summed (SB3's :class:`StopTrainingOnMaxEpisodes` counts per env).

SB3 calls a callback's ``on_step`` right after ``env.step`` and *before* the transition
is stored and trained on. A callback that acted on the step that ends trial ``N`` would
therefore see a model that has not yet learned from that trial's last transition (for
the ball task, the rewarded one). The trial-based callbacks here act one step later, on
the first step of trial ``N + 1``, which that model has not learned from yet: "after N
trials" means exactly N trials learned from (as far as the algorithm's own update
schedule goes: EQ learns every step, DQN every ``train_freq`` steps, PPO per rollout).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CheckpointCallback,
    ProgressBarCallback,
    StopTrainingOnMaxEpisodes,
)


class TrialCounterMixin:
    """Counts trials (finished episodes over all envs) from SB3's ``dones`` local.

    :ivar n_trials: trials finished so far, including ``initial_trials``
    """

    n_trials: int
    locals: dict[str, Any]

    def _count_trials(self) -> int:
        """Add this step's finished episodes to :attr:`n_trials`.

        :return: the number of episodes that finished on this step
        """
        dones = self.locals.get("dones")
        done = int(np.sum(dones)) if dones is not None else 0
        self.n_trials += done
        return done


class StopTrainingOnMaxTrials(TrialCounterMixin, StopTrainingOnMaxEpisodes):
    """SB3's :class:`StopTrainingOnMaxEpisodes`, counting trials over all envs, and
    stopping one step after the last trial ends so that its last transition is learned.

    :param max_trials: stop after this many trials in total (not per env)
    :param initial_trials: trials already done (when resuming)
    :param verbose: 1 prints a line when it stops
    """

    def __init__(self, max_trials: int, initial_trials: int = 0, verbose: int = 0) -> None:
        super().__init__(max_episodes=max_trials, verbose=verbose)
        self.n_trials = initial_trials
        self._reached = initial_trials >= max_trials

    def _init_callback(self) -> None:
        self._total_max_episodes = self.max_episodes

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
    """SB3's :class:`CheckpointCallback`, also saving beside each ``<prefix>_<N>_steps.zip``
    a ``<prefix>_<N>_steps.json`` (timesteps, trials) and, for EQ, the unification state
    (``<prefix>_unification_<N>_steps``), so that a run can be resumed from it.

    A checkpoint falls due every ``save_freq`` steps and is written at the start of the next
    rollout (for EQ: within ``EQ.rollout_steps`` vector steps), when every step counted so far
    has been learned from. SB3's own callback saves inside ``on_step``, before that step is
    stored, so a resumed run would lose the step its counters include (and, on the ball task,
    possibly a trial's only rewarded transition). ``<N>`` is the step count at the save.

    :param save_freq: env steps (summed over envs) between two checkpoints
    :param save_path: the checkpoints folder
    :param n_envs: training envs (SB3 counts ``save_freq`` in calls, i.e. per vector step)
    :param name_prefix: file-name prefix
    :param unification: the run's unification callback, or ``None``
    :param initial_trials: trials already done (when resuming)
    :param save_replay_buffer: also save the replay buffer
    :param verbose: 2 prints each save
    """

    def __init__(
        self,
        save_freq: int,
        save_path: str,
        n_envs: int = 1,
        name_prefix: str = "model",
        unification: BaseCallback | None = None,
        initial_trials: int = 0,
        save_replay_buffer: bool = False,
        verbose: int = 0,
    ) -> None:
        super().__init__(
            save_freq=max(save_freq // n_envs, 1),
            save_path=save_path,
            name_prefix=name_prefix,
            save_replay_buffer=save_replay_buffer,
            verbose=verbose,
        )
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
            vec_normalize = self.model.get_vec_normalize_env()
            if self.save_vecnormalize and vec_normalize is not None:
                vec_normalize.save(self._checkpoint_path("vecnormalize_", extension="pkl"))
            if self.unification is not None:
                self.unification.save(self._checkpoint_path("unification_", "npz"))  # type: ignore[attr-defined]
            # written last: a checkpoint is complete when its .json exists
            write_json_atomic(
                Path(self._checkpoint_path(extension="json")),
                {"timesteps": self.num_timesteps, "trials": self.n_trials},
            )
        return True


class StopTrainingOnInterrupt(BaseCallback):
    """Turns a Ctrl-C (SIGINT) during training into a stop at the end of the current step.

    While :meth:`catching_sigint` is active (main thread only), the first SIGINT sets
    :attr:`interrupted` and the next ``on_step`` returns False: the step the env was in
    completes (EQ learns it), nothing is cut in half. A second SIGINT raises
    ``KeyboardInterrupt`` at once.

    :param prog: the program name for the notice printed on the first Ctrl-C
    """

    def __init__(self, prog: str = "") -> None:
        super().__init__()
        self.prog = prog
        self.interrupted = False

    def _on_step(self) -> bool:
        return not self.interrupted

    @contextmanager
    def catching_sigint(self) -> Iterator[None]:
        """Install the handler for the block (a no-op outside the main thread)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def handler(signum: int, frame: Any) -> None:
            if self.interrupted:
                raise KeyboardInterrupt
            self.interrupted = True
            notice = f"{self.prog}: stopping after this step (Ctrl-C again to abort)"
            print(notice, file=sys.stderr, flush=True)

        previous = signal.signal(signal.SIGINT, handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)


class TrialProgressBarCallback(TrialCounterMixin, ProgressBarCallback):
    """SB3's :class:`ProgressBarCallback` counting trials instead of steps (for a budget in
    trials, where the step total is only an upper bound).

    :param total_trials: the trial budget
    :param initial_trials: trials already done (when resuming)
    """

    def __init__(self, total_trials: int, initial_trials: int = 0) -> None:
        super().__init__()
        self.total_trials = total_trials
        self.n_trials = initial_trials
        self._initial_trials = initial_trials

    def _on_training_start(self) -> None:
        from stable_baselines3.common import callbacks as sb3_callbacks

        self.pbar = sb3_callbacks.tqdm(total=self.total_trials - self._initial_trials, unit="trial")

    def _on_step(self) -> bool:
        done = self._count_trials()
        if done:
            self.pbar.update(done)
        return True


def progress_bar_available() -> bool:
    """Whether SB3's progress bar can run (it needs ``tqdm`` and ``rich``).

    :return: True when both import
    """
    from stable_baselines3.common import callbacks as sb3_callbacks

    return sb3_callbacks.tqdm is not None


@contextmanager
def deferred_sigint() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) until the block is done, then deliver it to the handler that
    was in place (by default Python's, which raises ``KeyboardInterrupt``).

    Outside the main thread (where signal handlers cannot be set) it does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            signal.raise_signal(signal.SIGINT)


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    """Write JSON through a temporary file renamed over ``path``.

    :param path: destination
    :param data: JSON-serializable mapping
    """
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def write_text_atomic(path: Path, text: str) -> None:
    """Write text through a temporary file renamed over ``path`` (readers never see half a file).

    :param path: destination
    :param text: the content
    """
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class TrialCounter(TrialCounterMixin, BaseCallback):
    """Counts trials (finished episodes over all envs); the trainer's record of progress.

    :param initial_trials: trials already done (when resuming)
    """

    def __init__(self, initial_trials: int = 0) -> None:
        super().__init__()
        self.n_trials = initial_trials

    def _on_step(self) -> bool:
        self._count_trials()
        return True
