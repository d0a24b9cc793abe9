"""Wall-clock speed-up of the sweep backends over running the same cells one after another.

The same cells (by default 8: EQ and tabular Q-learning on the ball task, 4 seeds each, the
paper's budget of 200 trials) are run three ways, in this order, in one invocation:

- ``sequential``: :func:`eqsb3.train.run` for each cell in this process, one after another
  (one torch thread, as the workers use);
- ``local``: :func:`eqsb3.sweep.run_sweep` with the local process pool (one worker per core);
- ``ray``: the same with ``backend="ray"``, a new local Ray instance with one CPU per core;
  timed with and without starting Ray (skipped when Ray is not installed).

First it measures what the machine itself allows: ``workers`` copies of a CPU-bound loop
side by side against one after another (below ``workers``x when other work shares the
cores). Every mode's time includes its own start-up (the pool's workers, Ray), and the
final metrics of the three are compared (the same runs must give the same numbers).
Prints the times, the speed-ups, and how many cells ran at once on average (the cells' own
run times summed over the wall-clock time: a speed-up below that means the cells slowed
each other down); on 2 free cores expect close to 2x for long enough cells.

Usage: ``python scripts/bench_sweep.py [--episodes 200] [--seeds 4] [--workers N] [--keep DIR]``

Shorter cells measure start-up more than parallelism: the pool's workers take about 2 s to
start, Ray about 3 s plus its workers' first imports.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import json
import os
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import torch

from eqsb3.config import from_dict
from eqsb3.sweep import SweepPlan, default_workers, run_sweep, sweep_from_dict
from eqsb3.train import run


def make_plan(episodes: int, seeds: int) -> SweepPlan:
    """The benchmark's cells: ball_eq and ball_qlearning x ``seeds`` seeds, ``episodes`` trials."""
    points = sorted({max(1, episodes // 4), max(1, episodes // 2), episodes})
    data = {
        "name": "bench_sweep",
        "configs": ["ball_eq", "ball_qlearning"],
        "seeds": list(range(seeds)),
        "set": {
            "budget.n_episodes": episodes,
            "callbacks.evaluation.at_trials": points,
            "callbacks.evaluation.n_episodes": 20,
            "callbacks.checkpoint.enabled": False,
            "callbacks.unification.log_figure": False,
        },
        "plot": False,
    }
    return sweep_from_dict(data)


def sequential(plan: SweepPlan, log_dir: Path) -> dict[str, float | None]:
    """Run every cell here, one after another; return each cell's final greedy metric."""
    torch.set_num_threads(1)
    out = {}
    for cell in plan.cells:
        with contextlib.redirect_stdout(io.StringIO()):
            result = run(from_dict(dict(cell.config)), cell.seed, log_dir / plan.name)
        out[cell.key] = result.evaluations["greedy"].mean_steps_to_goal
    return out


@contextlib.contextmanager
def quiet_fd1() -> Iterator[None]:
    """Send file descriptor 1 (this process's and its workers' stdout) to /dev/null."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def swept(plan: SweepPlan, log_dir: Path, backend: str, workers: int) -> dict[str, float | None]:
    """Run the sweep on a backend; return each cell's final greedy metric."""
    with quiet_fd1():
        result = run_sweep(plan, log_dir, backend=backend, max_concurrent=workers, plot=False)  # type: ignore[arg-type]
    failed = [r["cell"] for r in result.records if r["status"] != "completed"]
    if failed:
        raise RuntimeError(f"{backend}: cells did not complete: {failed}")
    return {r["cell"]: r["greedy_mean_steps_to_goal"] for r in result.records}


def _spin(n: int) -> float:
    """A CPU-bound pure-Python loop (the calibration's unit of work); returns its own time."""
    start = time.perf_counter()
    x = 0
    for i in range(n):
        x = (x * 31 + i) % 1_000_003
    return time.perf_counter() - start


def machine_capacity(workers: int, n: int = 6_000_000) -> float:
    """How much faster ``workers`` copies of a CPU-bound loop finish side by side than one after
    another: the most any backend can gain on this machine right now (other work included)."""
    import concurrent.futures
    import multiprocessing

    alone = sum(_spin(n) for _ in range(workers))
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        list(pool.map(_spin, [1000] * workers))  # start the workers first
        start = time.perf_counter()
        list(pool.map(_spin, [n] * workers))
        together = time.perf_counter() - start
    return alone / together


def cell_seconds(folder: Path) -> float:
    """The trainer's own wall time of every run under ``folder``, summed (from status.json)."""
    return sum(json.loads(p.read_text())["wall_time_s"] for p in folder.glob("**/status.json"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=200, help="trials per cell (default 200)")
    parser.add_argument(
        "--seeds", type=int, default=4, help="seeds per config: 2 configs x seeds cells (default 4)"
    )
    parser.add_argument("--workers", type=int, default=None, help="workers / Ray CPUs (default: the cores)")
    parser.add_argument(
        "--keep", metavar="DIR", help="keep the run folders in DIR (default: a temporary folder)"
    )
    args = parser.parse_args(argv)
    workers = args.workers or default_workers()
    plan = make_plan(args.episodes, args.seeds)
    modes = ["sequential", "local"] + (["ray"] if importlib.util.find_spec("ray") else [])
    print(
        f"bench_sweep: {len(plan.cells)} cells ({', '.join(c.key for c in plan.cells)}), "
        f"{args.episodes} trials each; {workers} workers on {default_workers()} usable cores"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"  load average before: {load:.2f} (other work on the machine slows the parallel modes)")
    capacity = machine_capacity(workers)
    print(f"  machine: {workers} CPU-bound loops side by side run {capacity:.2f}x faster than in turn")
    times: dict[str, float] = {}
    metrics: dict[str, dict[str, float | None]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(args.keep) if args.keep else Path(tmp)
        for mode in modes:
            start = time.perf_counter()
            if mode == "sequential":
                metrics[mode] = sequential(plan, root / mode)
            elif mode == "local":
                metrics[mode] = swept(plan, root / mode, mode, workers)
            else:
                import ray

                with quiet_fd1():
                    ray.init(
                        num_cpus=workers, include_dashboard=False, log_to_driver=False, logging_level="error"
                    )
                started = time.perf_counter()
                try:
                    metrics[mode] = swept(plan, root / mode, mode, workers)  # uses the instance started here
                finally:
                    ray.shutdown()
                times["ray, without starting Ray"] = time.perf_counter() - started
            times[mode] = time.perf_counter() - start
        busy = {mode: cell_seconds(root / mode) for mode in modes}
        for mode, seconds in times.items():
            base = mode.split(",")[0]
            overlap = f"  (cells' own time {busy[base]:5.1f} s, {busy[base] / seconds:.2f} at once)"
            print(f"  {mode:<26} {seconds:7.1f} s" + (overlap if base == mode else ""))
    for mode in times:
        if mode != "sequential":
            print(f"  speed-up of {mode} over sequential: {times['sequential'] / times[mode]:.2f}x")
    same = all(metrics[m] == metrics["sequential"] for m in modes[1:])
    print(f"  final metrics identical across modes: {'yes' if same else 'NO'}")
    if "ray" not in modes:
        print("  ray: skipped (not installed: pip install 'eqsb3[ray]')")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
