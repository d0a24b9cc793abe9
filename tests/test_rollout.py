"""EQ's own rollout loop against SB3's: the same steps, callbacks, episode statistics and logs.

``SB3Loop`` is EQ collecting through ``OffPolicyAlgorithm.collect_rollouts`` itself, finishing a
step on which a callback stopped as the class docstring of EQ says (EQ's loop before it had its
own). Both must learn the same weights to the bit, hand the callbacks the same locals and
calls, fill the same episode buffers and write the same log records.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import RolloutReturn, TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.vec_env import DummyVecEnv
from toy_envs import make_walk

from eqsb3 import EQ, UnificationCallback

#: what SB3's loop hands the callbacks each step (besides its bookkeeping)
STEP_LOCALS = ("actions", "buffer_actions", "new_obs", "rewards", "dones", "infos", "num_collected_steps")


class SB3Loop(EQ):
    def collect_rollouts(  # type: ignore[override]
        self,
        env: Any,
        callback: Any,
        train_freq: Any,
        replay_buffer: Any,
        action_noise: Any = None,
        learning_starts: int = 0,
        log_interval: int | None = None,
    ) -> RolloutReturn:
        left = -(-(self._total_timesteps - self.num_timesteps) // env.num_envs)
        steps = TrainFreq(max(1, min(train_freq.frequency, left)), TrainFrequencyUnit.STEP)
        rollout = OffPolicyAlgorithm.collect_rollouts(
            self, env, callback, steps, replay_buffer, action_noise, learning_starts, log_interval
        )
        if rollout.continue_training:
            return rollout
        step = callback.locals  # SB3 returned right after on_step: finish the step
        dones, infos = step["dones"], step["infos"]
        self._update_info_buffer(infos, dones)
        self._store_transition(None, step["buffer_actions"], step["new_obs"], step["rewards"], dones, infos)
        self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
        self._on_step()
        ended = int(np.count_nonzero(dones))
        for _ in range(ended):
            self._episode_num += 1
            if log_interval is not None and self._episode_num % log_interval == 0:
                self.dump_logs()
        return RolloutReturn(rollout.episode_timesteps, rollout.n_episodes + ended, False)


class Watch(BaseCallback):
    """Records every call it gets and what the loop showed it; stops at ``stop`` env steps."""

    def __init__(self, stop: int | None = None) -> None:
        super().__init__()
        self.stop, self.events, self.episodes = stop, [], 0

    def _on_rollout_start(self) -> None:
        self.events.append(("rollout_start", self.model.num_timesteps))

    def _on_rollout_end(self) -> None:
        self.events.append(("rollout_end", self.model.num_timesteps))

    def _on_step(self) -> bool:
        seen = [self.locals[k] for k in STEP_LOCALS]  # a KeyError if the loop did not pass one
        seen = [
            timeless(v) if k == "infos" else np.array(v).tolist()
            for k, v in zip(STEP_LOCALS, seen, strict=True)
        ]
        counts = (self.n_calls, self.num_timesteps, self.model._episode_num, len(self.model.ep_info_buffer))
        self.events.append(("step", *counts, *seen))
        self.episodes += int(np.count_nonzero(self.locals["dones"]))
        return self.stop is None or self.episodes < self.stop  # stops on an episode's last step


def timeless(infos: list[dict[str, Any]]) -> str:
    """The infos without the Monitor's wall-clock time ``episode["t"]``."""
    return repr([{k: {**v, "t": None} if k == "episode" else v for k, v in info.items()} for info in infos])


class Records(KVWriter):
    def __init__(self) -> None:
        self.dumps: list[dict[str, Any]] = []

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0) -> None:
        timeless = {k: v for k, v in key_values.items() if not k.startswith("time/") or k == "time/episodes"}
        self.dumps.append({"step": step, **timeless})


def run(cls: type[EQ], n_envs: int, env_id: str) -> tuple[EQ, Watch, Records, UnificationCallback]:
    if env_id == "walk":  # no Monitor: info["is_success"] on every step, taken when an episode ends
        env = DummyVecEnv([lambda: make_walk(max_steps=25, step=0.25, goal=0.5)] * n_envs)
        env.seed(3)
    else:
        env = make_vec_env(env_id, n_envs=n_envs, seed=0)
    model = cls("RBFPolicy", env, policy_kwargs=dict(grid=(4, 4)), seed=0)
    records = Records()
    model.set_logger(Logger(None, [records]))
    stage, watch = UnificationCallback(count_on="step"), Watch(stop=5)  # stops mid-chunk
    for steps in (10**6, 1000 * n_envs):  # until the stop, then on
        model.learn(steps, callback=CallbackList([stage, watch]), log_interval=2, reset_num_timesteps=False)
        watch.stop = None
    return model, watch, records, stage


@pytest.mark.parametrize(("n_envs", "env_id"), [(1, "eqsb3/BallChase-v0"), (3, "walk")])
def test_eqs_loop_is_sb3s_loop(n_envs: int, env_id: str) -> None:
    ours, reference = run(EQ, n_envs, env_id), run(SB3Loop, n_envs, env_id)
    (model, watch, records, stage), (ref, ref_watch, ref_records, ref_stage) = ours, reference
    assert model.num_timesteps == ref.num_timesteps > 1000 * n_envs
    assert model.num_timesteps % 128 != 0  # the stop came mid-chunk
    assert stage.n_merges == ref_stage.n_merges >= 3  # the basis changed on the way
    assert model._episode_num == ref._episode_num >= 5
    np.testing.assert_array_equal(np.asarray(model.policy.weights), np.asarray(ref.policy.weights))
    np.testing.assert_array_equal(stage.S, ref_stage.S)
    assert watch.events == ref_watch.events
    assert [(e["r"], e["l"]) for e in model.ep_info_buffer] == [(e["r"], e["l"]) for e in ref.ep_info_buffer]
    assert max(len(model.ep_info_buffer), len(model.ep_success_buffer)) >= 5
    assert list(model.ep_success_buffer) == list(ref.ep_success_buffer)
    assert records.dumps == ref_records.dumps and len(records.dumps) >= 3
    for name in ("_td_abs_sum", "_td_count", "_n_updates"):
        assert getattr(model, name) == getattr(ref, name)


def test_a_subclass_on_step_runs_after_every_step() -> None:
    class Counting(EQ):
        calls = 0

        def _on_step(self) -> None:
            Counting.calls += 1

    Counting("RBFPolicy", make_vec_env(lambda: make_walk(), n_envs=2, seed=0), seed=0).learn(300)
    assert Counting.calls == 150
