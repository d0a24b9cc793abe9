"""Env steps per second of EQ against SB3's off-policy loop, measured in one run.

``random``: SB3's off-policy loop acting at random without training (DQN before
``learning_starts``) in EQ's 128-step chunks, the ceiling here; ``eq``: EQ, 4 x 4 Gaussians and
the unification callback; ``eq_no_callback`` / ``eq_no_merge`` (``threshold=inf``): the callback's
own per-step cost; ``dqn``: SB3 DQN, ``train_freq=1``; ``eq_x8``: ``eq`` on 8 vectorized envs;
``random_x8``: ``random`` on the same 8 envs (``random_x8 / random``, no target: how far SB3's own
loop gains from 8 envs, whose steps and per-env work do not shrink).
Interleaved repeats, medians; the ratios are only meaningful on a quiet machine.

Usage: ``python scripts/bench_throughput.py [--steps 20000] [--repeats 3] [--output FILE]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.env_util import make_vec_env

from eqsb3 import EQ, UnificationCallback
from eqsb3.report import emit, md_table

TARGETS = {"eq / random": 0.85, "eq / dqn": 15.0, "eq_x8 / eq": 3.0}
RBF = {"policy_kwargs": {"basis": "gaussian", "grid": (4, 4)}, "seed": 0}


def steps_per_second(build: Callable[[], tuple[Any, Any]], steps: int) -> tuple[float, float]:
    """Build a model (and its callback), time ``learn(steps)``: steps per second of wall time, and of
    this process's CPU time (less sensitive to other jobs; both loops are single-threaded)."""
    model, callback = build()
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(steps, callback=callback)
    return steps / (time.perf_counter() - wall), steps / (time.process_time() - cpu)


def callback_parts(env: Any) -> tuple[float, float]:
    """The unification callback's ``on_step`` on a step without reward, and one update of ``S`` (what
    a rewarded step adds), in µs, timed on a model with the 4 x 4 basis."""
    callback = UnificationCallback(threshold=float("inf"))
    EQ("RBFPolicy", env, **RBF).learn(256, callback=callback)
    callback.locals.update(rewards=np.zeros(1, dtype=np.float32), dones=np.zeros(1, dtype=bool))
    plain = min(timeit.repeat(callback.on_step, number=20_000, repeat=5)) / 20_000
    return 1e6 * plain, 1e6 * min(timeit.repeat(callback.update, number=200, repeat=5)) / 200


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="eqsb3/BallChase-v0")
    parser.add_argument("--steps", type=int, default=20_000, help="env steps per EQ / random measurement")
    parser.add_argument("--dqn-steps", type=int, default=2_000, help="env steps per DQN measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--output", type=Path, default=None, help="write a markdown table here")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan  # the machine's other work

    def vec(n: int = 1) -> Any:
        return make_vec_env(args.env, n_envs=n, seed=0)

    def eq(n: int, callback: Callable[[], Any] = UnificationCallback) -> Callable[[], tuple[Any, Any]]:
        return lambda: (EQ("RBFPolicy", vec(n), **RBF), callback())

    chunk = (EQ.rollout_steps, "step")  # the same collect_rollouts chunks as EQ

    def dqn(starts: int, freq: Any, n: int = 1) -> Callable[[], tuple[Any, Any]]:
        return lambda: (DQN("MlpPolicy", vec(n), learning_starts=starts, train_freq=freq, seed=0), None)

    builds: dict[str, tuple[Callable[[], tuple[Any, Any]], int]] = {
        "random": (dqn(10**9, chunk), args.steps),
        "eq": (eq(1), args.steps),
        "eq_no_callback": (eq(1, lambda: None), args.steps),
        "eq_no_merge": (eq(1, lambda: UnificationCallback(threshold=float("inf"))), args.steps),
        "dqn": (dqn(0, 1), args.dqn_steps),
        "eq_x8": (eq(8), args.steps),
        "random_x8": (dqn(10**9, chunk, 8), args.steps),
    }
    results: dict[str, list[tuple[float, float]]] = {name: [] for name in builds}
    for _ in range(args.repeats):
        for name, (build, steps) in builds.items():
            results[name].append(steps_per_second(build, steps))
    wall, cpu = ({name: statistics.median(v[i] for v in vs) for name, vs in results.items()} for i in (0, 1))
    pairs = {name: name.split(" / ") for name in (*TARGETS, "random_x8 / random")}
    ratios = {name: (wall[a] / wall[b], cpu[a] / cpu[b]) for name, (a, b) in pairs.items()}
    own = [1e6 * (1.0 / med["eq_no_merge"] - 1.0 / med["eq_no_callback"]) for med in (wall, cpu)]
    plain_us, update_us = callback_parts(vec())
    lines = [f"# Throughput on {args.env} (median of {args.repeats}, env steps/s)", ""]
    lines += [
        f"Command: `python scripts/bench_throughput.py --steps {args.steps} --repeats {args.repeats}"
        f" --dqn-steps {args.dqn_steps}`; load average {load:.1f} (1 min) before the measurement",
        "",
        *md_table(
            ["loop", "steps/s (wall)", "steps/s (CPU)"],
            [[n, f"{wall[n]:,.0f}", f"{cpu[n]:,.0f}"] for n in builds],
            "lrr",
        ),
        "Unification callback's own cost per step (1/eq_no_merge - 1/eq_no_callback): "
        f"{own[0]:.1f} µs (wall), {own[1]:.1f} µs (CPU); in parts (best of 5): "
        f"{plain_us:.2f} µs for `on_step` on a step without reward, {update_us:.0f} µs for the update "
        "of `S` (eq. 18, 16 functions) on a rewarded one",
        "",
    ]
    body = []
    for n, (w, c) in ratios.items():
        target = (f">= {TARGETS[n]:g}", "yes" if w >= TARGETS[n] else "NO") if n in TARGETS else ("-", "-")
        body.append([n, f"{w:.2f}", f"{c:.2f}", *target])
    lines += md_table(["ratio", "wall", "CPU", "target", "met (wall)"], body, "lrrrc")[:-1]
    emit(lines, args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
