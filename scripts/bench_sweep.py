"""Wall-clock speed-up of the sweep backends over running the same cells one after another.

The same cells (8 by default: ball_eq and ball_qlearning, 4 seeds, 200 trials) run ``sequential``
(:func:`eqsb3.sweep.run_cell`, one after another, one torch thread), ``local`` and ``ray``
(:func:`eqsb3.sweep.run_sweep`; Ray timed with and without starting it), after a measure of what
the machine allows right now.
The final metrics of the three must be identical.

Usage: ``python scripts/bench_sweep.py [--episodes 200] [--seeds 4] [--workers N] [--keep DIR]``
"""

from __future__ import annotations

import argparse
import concurrent.futures
import importlib.util
import json
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path

import torch

from eqsb3.backends import default_workers
from eqsb3.sweep import SweepPlan, run_cell, run_sweep, sweep_from_dict


def make_plan(episodes: int, seeds: int) -> SweepPlan:
    """The benchmark's cells: ball_eq and ball_qlearning x ``seeds`` seeds, ``episodes`` trials."""
    points = sorted({max(1, episodes // 4), max(1, episodes // 2), episodes})
    overrides = {"budget.n_episodes": episodes, "callbacks.evaluation.at_trials": points}
    overrides |= {"callbacks.evaluation.n_episodes": 20, "callbacks.checkpoint.enabled": False}
    overrides |= {"callbacks.unification.log_figure": False}
    sweep = {"name": "bench_sweep", "configs": ["ball_eq", "ball_qlearning"], "seeds": list(range(seeds))}
    return sweep_from_dict(sweep | {"set": overrides, "plot": False})


def run_mode(mode: str, plan: SweepPlan, log_dir: Path, workers: int) -> dict[str, float | None]:
    """Run every cell by ``mode``, its output silenced; return each cell's final greedy metric."""
    sys.stdout.flush()
    saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # this process's and its workers' stdout
    try:
        if mode == "sequential":  # the sweep's own cell function, one after another
            torch.set_num_threads(1)
            where = str(log_dir / plan.name)
            records = [run_cell(c.config, c.seed, where) | {"cell": c.key} for c in plan.cells]
        else:
            records = run_sweep(plan, log_dir, mode, max_concurrent=workers, plot=False).records  # type: ignore[arg-type]
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    if failed := [r for r in records if r["status"] != "completed"]:
        first = f"{failed[0]['cell']}: {failed[0].get('error')}"
        raise RuntimeError(f"{mode}: {len(failed)} cells did not complete (the first: {first})")
    return {r["cell"]: r["greedy_mean_steps_to_goal"] for r in records}


def spin(n: int) -> float:
    """A CPU-bound pure-Python loop (the calibration's unit of work); returns its own time."""
    start, x = time.perf_counter(), 0
    for i in range(n):
        x = (x * 31 + i) % 1_000_003
    return time.perf_counter() - start


def machine_capacity(workers: int, n: int = 6_000_000) -> float:
    """How much faster ``workers`` copies of a CPU-bound loop finish side by side than in turn."""
    alone = sum(spin(n) for _ in range(workers))
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        list(pool.map(spin, [1000] * workers))  # start the workers first
        start = time.perf_counter()
        list(pool.map(spin, [n] * workers))
        return alone / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=200, help="trials per cell (default 200)")
    parser.add_argument("--seeds", type=int, default=4, help="seeds per config: 2 x seeds cells (default 4)")
    parser.add_argument("--workers", type=int, default=None, help="workers / Ray CPUs (default: the cores)")
    parser.add_argument(
        "--keep", metavar="DIR", help="keep the run folders in DIR (default: a temporary one)"
    )
    args = parser.parse_args(argv)
    workers, plan = args.workers or default_workers(), make_plan(args.episodes, args.seeds)
    modes = ["sequential", "local"] + (["ray"] if importlib.util.find_spec("ray") else [])
    print(f"bench_sweep: {len(plan.cells)} cells of {args.episodes} trials; {workers} workers")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"  load average before: {load:.2f}; machine: {workers} CPU-bound loops side by side run "
          f"{machine_capacity(workers):.2f}x faster than in turn")  # fmt: skip
    times: dict[str, float] = {}
    metrics: dict[str, dict[str, float | None]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(args.keep) if args.keep else Path(tmp)
        for mode in modes:
            start = time.perf_counter()
            if mode == "ray":
                import ray

                ray.init(
                    num_cpus=workers, include_dashboard=False, log_to_driver=False, logging_level="error"
                )
                started = time.perf_counter()
                try:
                    metrics[mode] = run_mode(mode, plan, root / mode, workers)  # on the instance started here
                finally:
                    ray.shutdown()
                times["ray, without starting Ray"] = time.perf_counter() - started
            else:
                metrics[mode] = run_mode(mode, plan, root / mode, workers)
            times[mode] = time.perf_counter() - start
        for mode, seconds in times.items():
            own = sum(json.loads(p.read_text())["wall_time_s"] for p in (root / mode).glob("**/status.json"))
            overlap = f"  (cells' own time {own:5.1f} s, {own / seconds:.2f} at once)"
            print(f"  {mode:<26} {seconds:7.1f} s{overlap if mode in modes else ''}")
    for mode in (m for m in times if m != "sequential"):
        print(f"  speed-up of {mode} over sequential: {times['sequential'] / times[mode]:.2f}x")
    same = all(metrics[m] == metrics["sequential"] for m in modes[1:])
    print(f"  final metrics identical across modes: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
