"""Env steps per second of EQ against SB3's off-policy loop, measured in one run.

Measures, on the same env (the ball task by default):

- ``random``: SB3's off-policy step loop acting at random with no training (DQN before
  ``learning_starts``, ``train_freq=1``): close to the ceiling of any SB3 algorithm here;
- ``eq``: EQ with 16 Gaussians (4 x 4) and the unification callback, through ``learn()``;
- ``dqn``: SB3 DQN with ``train_freq=1`` (one gradient step per env step);
- ``eq_x8``: EQ as above on 8 vectorized envs (DummyVecEnv), steps counted over all envs.

Each measurement is repeated ``--repeats`` times, interleaved so that load on the machine
hits all of them alike, and the median is reported. Prints the ratios and, with
``--output``, writes them as a markdown table.

Usage: ``python scripts/bench_throughput.py [--steps 20000] [--repeats 3] [--output FILE]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.env_util import make_vec_env

import eqsb3  # noqa: F401  (registers the envs)
from eqsb3 import EQ, UnificationCallback
from eqsb3.report import emit

TARGETS = {"eq / random": 0.85, "eq / dqn": 15.0, "eq_x8 / eq": 3.0}


def steps_per_second(build: Callable[[], tuple[object, object]], steps: int) -> float:
    """Build a model (and its callback), then time ``learn(steps)``."""
    model, callback = build()
    start = time.perf_counter()
    model.learn(steps, callback=callback)  # type: ignore[attr-defined]
    return steps / (time.perf_counter() - start)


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

    def eq(n: int) -> Callable[[], tuple[object, object]]:
        return lambda: (
            EQ("RBFPolicy", vec(n), policy_kwargs=dict(basis="gaussian", grid=(4, 4)), seed=0),
            UnificationCallback(),
        )

    builds: dict[str, tuple[Callable[[], tuple[object, object]], int]] = {
        "random": (
            lambda: (DQN("MlpPolicy", vec(), learning_starts=10**9, train_freq=1, seed=0), None),
            args.steps,
        ),
        "eq": (eq(1), args.steps),
        "dqn": (
            lambda: (DQN("MlpPolicy", vec(), learning_starts=0, train_freq=1, seed=0), None),
            args.dqn_steps,
        ),
        "eq_x8": (eq(8), args.steps),
    }
    results: dict[str, list[float]] = {name: [] for name in builds}
    for _ in range(args.repeats):
        for name, (build, steps) in builds.items():
            results[name].append(steps_per_second(build, steps))
    med = {name: statistics.median(values) for name, values in results.items()}
    ratios = {
        "eq / random": med["eq"] / med["random"],
        "eq / dqn": med["eq"] / med["dqn"],
        "eq_x8 / eq": med["eq_x8"] / med["eq"],
    }
    lines = [
        f"# Throughput on {args.env} (median of {args.repeats}, env steps/s)",
        "",
        "| loop | steps/s |",
        "| --- | ---: |",
        *[f"| {name} | {value:,.0f} |" for name, value in med.items()],
        "",
        "| ratio | measured | target | met |",
        "| --- | ---: | ---: | :---: |",
        *[
            f"| {name} | {value:.2f} | >= {TARGETS[name]:g} | {'yes' if value >= TARGETS[name] else 'NO'} |"
            for name, value in ratios.items()
        ],
    ]
    emit(lines, args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
