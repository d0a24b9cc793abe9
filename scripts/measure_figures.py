"""Open figures and drawing time of a long run with hundreds of merges or insertions.

EQ through the trainer with TensorBoard on: on ``MountainCar-v0`` from a 15 x 15 Gaussian grid,
unification on every rewarded step (-1 on every step: merges by the hundred); with ``--acrobot``,
``acrobot_eq`` (6-D, growth from an empty basis: insertions by the hundred). Reported: the merges
and insertions, figures written, most open at once and after the run, the share of wall time
spent drawing.

Usage: ``python scripts/measure_figures.py [--steps 40000] [--acrobot] [--output results/figures.md]``
(``--every-merge``: no time budget, a figure after every merge or insertion).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import eqsb3.basis_figure
from eqsb3.config import check_config, load_config
from eqsb3.report import emit, md_table, pyplot
from eqsb3.train import run
from eqsb3.unification import UnificationCallback


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40_000)
    parser.add_argument("--grid", type=int, default=15, help="cells per axis of the initial grid")
    parser.add_argument("--every-merge", action="store_true", help="no time budget: draw after every change")
    parser.add_argument("--acrobot", action="store_true", help="acrobot_eq: insertions instead of merges")
    parser.add_argument("--output", type=Path, default=None, help="write a markdown report here")
    args = parser.parse_args(argv)
    common = (
        f"budget.n_episodes=null budget.n_timesteps={args.steps} callbacks.evaluation.enabled=false "
        "logging.tensorboard=true callbacks.checkpoint.enabled=false logging.progress_bar=false"
    ).split()
    task = "Acrobot-v1, acrobot_eq's growth from an empty basis" if args.acrobot else "MountainCar-v0"
    mountaincar = (
        f"env.id=MountainCar-v0 env.kwargs={{}} algo.policy_kwargs.grid=[{args.grid},{args.grid}] "
        "callbacks.unification.min_basis=1 callbacks.unification.count_on=reward"
    ).split()
    overrides = common if args.acrobot else mountaincar + common
    config = check_config(load_config("acrobot_eq" if args.acrobot else "ball_eq", overrides=overrides))
    config.name = "figures"
    if args.every_merge:
        UnificationCallback.figure_time_share = float("inf")
    open_after_draw: list[int] = []
    draw = eqsb3.basis_figure.plot_basis_allocation

    def counting_draw(*a: Any, **k: Any) -> Any:
        fig = draw(*a, **k)
        open_after_draw.append(len(pyplot().get_fignums()))
        return fig

    eqsb3.basis_figure.plot_basis_allocation = counting_draw  # type: ignore[assignment]
    with tempfile.TemporaryDirectory() as log_dir:
        started = time.perf_counter()
        result = run(config, seed=0, log_dir=log_dir)
        wall = time.perf_counter() - started
    uni = result.callbacks["unification"]
    every = " --every-merge" if args.every_merge else ""
    start = 0 if args.acrobot else args.grid**2
    flags = f"{every}{' --acrobot' if args.acrobot else f' --grid {args.grid}'}"
    lines = [
        f"# Allocation figures on {task} ({args.steps} steps"
        f"{'' if args.acrobot else f', {args.grid}x{args.grid} grid'}"
        f"{', a figure after every change' if args.every_merge else ''})",
        "",
        f"Command: `python scripts/measure_figures.py --steps {args.steps}{flags}`"
        " (one run, seed 0, through `eqsb3.train.run`)",
        "",
    ]
    body = [
        ["basis functions, start -> end", f"{start} -> {result.n_basis}"],
        ["merges, insertions", f"{uni.n_merges}, {uni.n_insertions}"],
        ["figures written to TensorBoard", f"{uni.n_figures}"],
        ["most figures open at once", f"{max(open_after_draw, default=0)}"],
        ["figures open after the run", f"{len(pyplot().get_fignums())}"],
        ["run wall time (s)", f"{wall:.1f}"],
        ["time drawing (s)", f"{uni.figure_seconds:.2f}"],
        ["share of the run spent drawing", f"{100 * uni.figure_seconds / wall:.1f}% (target < 5%)"],
        ["mean time per figure (s)", f"{uni.figure_seconds / max(uni.n_figures, 1):.3f}"],
    ]
    emit(lines + md_table(["quantity", "value"], body, "lr")[:-1], args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
