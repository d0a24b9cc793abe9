"""Which reading of eq. 23 keeps the learned policy through a merge? A measurement.

EQ (4 x 4 Gaussians + unification, the paper's parameters) on the ball task per seed and weight
rule (``paper``: ``W_n + W_m``; ``preserve``: ``W_n B_n(mu_new) + W_m B_m(mu_new)``); at every
merge, on a 21 x 21 grid: the fraction of unchanged greedy actions, the mean total-variation
distance of the eq. 27 distributions, and ``max_a |dU|`` at the point nearest the new centre.

Usage: ``python scripts/measure_weight_rules.py [--seeds 5] [--trials 200] [--output FILE]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import CallbackList, StopTrainingOnMaxEpisodes
from stable_baselines3.common.env_util import make_vec_env

from eqsb3 import EQ, UnificationCallback
from eqsb3 import basis as bf
from eqsb3.report import emit, md_table


class MeasuringUnification(UnificationCallback):
    """The unification callback, recording how much every merge changes the policy."""

    def __init__(self, probe: np.ndarray, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.probe = probe
        self.records: list[tuple[float, float, float]] = []

    def merge(self, n: int, m: int) -> None:
        policy = self.model.policy
        u_before = policy.q_values(self.probe)
        super().merge(n, m)
        u_after = policy.q_values(self.probe)
        mu_new = policy.mu_np[-1:]  # the merged function is appended last
        agreement = float(np.mean(u_before.argmax(axis=1) == u_after.argmax(axis=1)))
        p, q = bf.boltzmann(u_before, policy.temperature), bf.boltzmann(u_after, policy.temperature)
        tv = float(np.mean(0.5 * np.abs(p - q).sum(axis=1)))
        nearest = int(np.argmin(((self.probe - mu_new) ** 2).sum(axis=1)))
        self.records.append((agreement, tv, float(np.abs(u_after[nearest] - u_before[nearest]).max())))


def run(args: tuple[str, int, int]) -> tuple[str, int, list[tuple[float, float, float]]]:
    rule, seed, trials = args
    env = make_vec_env("eqsb3/BallChase-v0", n_envs=1, seed=seed)
    model = EQ("RBFPolicy", env, learning_rate=0.25, gamma=0.99, temperature=0.1, seed=seed)
    xs = np.linspace(-1, 1, 21)
    probe = np.stack(np.meshgrid(xs, xs, indexing="ij"), axis=-1).reshape(-1, 2)
    cb = MeasuringUnification(probe, weight_rule=rule)
    model.learn(10**8, callback=CallbackList([cb, StopTrainingOnMaxEpisodes(trials)]))
    return rule, seed, cb.records


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--output", type=Path, default=None)
    args = parser.parse_args(argv)
    with Pool(args.workers) as pool:
        results = pool.map(
            run, [(rule, seed, args.trials) for rule in bf.WEIGHT_RULES for seed in range(args.seeds)]
        )
    body = []
    for rule in bf.WEIGHT_RULES:
        rec = [r for rr, _, records in results if rr == rule for r in records]
        stats = ["", "", ""]  # a rule that never merged: empty cells
        if rec:
            agree, tv, du = zip(*rec, strict=True)
            stats = [
                f"{statistics.mean(agree):.3f}",
                f"{statistics.mean(tv):.3f}",
                f"{statistics.median(du):.3f}",
            ]
        body.append([rule, str(len(rec)), *stats])
    title = (
        f"# Eq. 23 readings: policy change per merge (ball task, {args.seeds} seeds x {args.trials} trials)"
    )
    header = ["weight rule", "merges", "greedy agreement", "Boltzmann TV", "max dU at mu_new (median)"]
    emit([title, "", *md_table(header, body, "lrrrr")[:-1]], args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
