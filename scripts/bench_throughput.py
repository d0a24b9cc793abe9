"""Env steps per second of EQ against SB3's off-policy loop, measured in one run.

Measures, on the same env (the ball task by default):

- ``random``: SB3's off-policy step loop acting at random with no training (DQN before
  ``learning_starts``) with EQ's rollout chunking, ``train_freq=(EQ.rollout_steps, "step")``
  (128-step ``collect_rollouts`` calls): the ceiling of any SB3 off-policy algorithm here;
- ``eq``: EQ with 16 Gaussians (4 x 4) and the unification callback (the paper's settings),
  through ``learn()``;
- ``eq_no_callback``: the same EQ without the callback, and ``eq_no_merge``: with a
  callback that never merges (``threshold=inf``: ``S`` is kept up to date, the basis stays
  at 16), for the callback's own per-step cost, ``1/eq_no_merge - 1/eq_no_callback``;
- ``dqn``: SB3 DQN with ``train_freq=1`` (one gradient step per env step);
- ``eq_x8``: EQ as ``eq`` on 8 vectorized envs (DummyVecEnv), steps counted over all envs;
- ``random_x8``: ``random`` on the same 8 envs, for how far SB3's own loop gains from 8 envs
  (``random_x8 / random``, no target: the env steps and SB3's per-env work do not shrink).

Each measurement is repeated ``--repeats`` times, interleaved so that load on the machine
hits all of them alike, and the median is reported. Prints the ratios and, with
``--output``, writes them as a markdown table. The ratios are only meaningful on a quiet
machine.

Usage: ``python scripts/bench_throughput.py [--steps 20000] [--repeats 3] [--output FILE]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.env_util import make_vec_env

import eqsb3  # noqa: F401  (registers the envs)
from eqsb3 import EQ, UnificationCallback
from eqsb3.report import emit

TARGETS = {"eq / random": 0.85, "eq / dqn": 15.0, "eq_x8 / eq": 3.0}


def steps_per_second(build: Callable[[], tuple[object, object]], steps: int) -> tuple[float, float]:
    """Build a model (and its callback), then time ``learn(steps)``.

    :return: steps per second of wall time, and of this process's CPU time (less sensitive
        to other jobs on a shared machine; both loops are single-threaded)
    """
    model, callback = build()
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(steps, callback=callback)  # type: ignore[attr-defined]
    return steps / (time.perf_counter() - wall), steps / (time.process_time() - cpu)


def callback_parts(vec: Callable[[], object]) -> tuple[float, float]:
    """The unification callback's ``on_step`` on a step without reward, and one update of
    ``S`` (what a rewarded step adds), in µs, timed on a model with the 4 x 4 basis."""
    model = EQ("RBFPolicy", vec(), policy_kwargs=dict(basis="gaussian", grid=(4, 4)), seed=0)
    callback = UnificationCallback(threshold=float("inf"))
    model.learn(256, callback=callback)
    callback.locals.update(rewards=np.zeros(1, dtype=np.float32), dones=np.zeros(1, dtype=bool))
    plain = min(timeit.repeat(callback.on_step, number=20_000, repeat=5)) / 20_000
    update = min(timeit.repeat(callback.update, number=200, repeat=5)) / 200
    return 1e6 * plain, 1e6 * update


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="eqsb3/BallChase-v0")
    parser.add_argument("--steps", type=int, default=20_000, help="env steps per EQ / random measurement")
    parser.add_argument("--dqn-steps", type=int, default=2_000, help="env steps per DQN measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--output", type=Path, default=None, help="write a markdown table here")
    args = parser.parse_args(argv)
    th.set_num_threads(1)

    def vec(n: int = 1) -> object:
        return make_vec_env(args.env, n_envs=n, seed=0)

    def eq(
        n: int, callback: Callable[[], object | None] = UnificationCallback
    ) -> Callable[[], tuple[object, object]]:
        return lambda: (
            EQ("RBFPolicy", vec(n), policy_kwargs=dict(basis="gaussian", grid=(4, 4)), seed=0),
            callback(),
        )

    chunk = (EQ.rollout_steps, "step")  # the same collect_rollouts chunks as EQ
    builds: dict[str, tuple[Callable[[], tuple[object, object]], int]] = {
        "random": (
            lambda: (DQN("MlpPolicy", vec(), learning_starts=10**9, train_freq=chunk, seed=0), None),
            args.steps,
        ),
        "eq": (eq(1), args.steps),
        "eq_no_callback": (eq(1, lambda: None), args.steps),
        "eq_no_merge": (eq(1, lambda: UnificationCallback(threshold=float("inf"))), args.steps),
        "dqn": (
            lambda: (DQN("MlpPolicy", vec(), learning_starts=0, train_freq=1, seed=0), None),
            args.dqn_steps,
        ),
        "eq_x8": (eq(8), args.steps),
        "random_x8": (
            lambda: (DQN("MlpPolicy", vec(8), learning_starts=10**9, train_freq=chunk, seed=0), None),
            args.steps,
        ),
    }
    results: dict[str, list[tuple[float, float]]] = {name: [] for name in builds}
    for _ in range(args.repeats):
        for name, (build, steps) in builds.items():
            results[name].append(steps_per_second(build, steps))
    wall = {name: statistics.median(v[0] for v in values) for name, values in results.items()}
    cpu = {name: statistics.median(v[1] for v in values) for name, values in results.items()}

    def ratios(med: dict[str, float]) -> dict[str, float]:
        return {
            "eq / random": med["eq"] / med["random"],
            "eq / dqn": med["eq"] / med["dqn"],
            "eq_x8 / eq": med["eq_x8"] / med["eq"],
            "random_x8 / random": med["random_x8"] / med["random"],
        }

    def callback_us(med: dict[str, float]) -> float:
        return 1e6 * (1.0 / med["eq_no_merge"] - 1.0 / med["eq_no_callback"])

    by_wall, by_cpu = ratios(wall), ratios(cpu)
    plain_us, update_us = callback_parts(vec)
    lines = [
        f"# Throughput on {args.env} (median of {args.repeats}, env steps/s)",
        "",
        f"Command: `python scripts/bench_throughput.py --steps {args.steps} --repeats {args.repeats}"
        f" --dqn-steps {args.dqn_steps}`",
        "",
        "| loop | steps/s (wall) | steps/s (CPU) |",
        "| --- | ---: | ---: |",
        *[f"| {name} | {wall[name]:,.0f} | {cpu[name]:,.0f} |" for name in builds],
        "",
        "Unification callback's own cost per step (1/eq_no_merge - 1/eq_no_callback): "
        f"{callback_us(wall):.1f} µs (wall), {callback_us(cpu):.1f} µs (CPU); in parts (best of 5): "
        f"{plain_us:.2f} µs for `on_step` on a step without reward, {update_us:.0f} µs for the update "
        "of `S` (eq. 18, 16 functions) on a rewarded one",
        "",
        "| ratio | wall | CPU | target | met (wall) |",
        "| --- | ---: | ---: | ---: | :---: |",
        *[
            f"| {name} | {value:.2f} | {by_cpu[name]:.2f} | >= {TARGETS[name]:g} | "
            f"{'yes' if value >= TARGETS[name] else 'NO'} |"
            if name in TARGETS
            else f"| {name} | {value:.2f} | {by_cpu[name]:.2f} | - | - |"
            for name, value in by_wall.items()
        ],
    ]
    emit(lines, args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
