"""The screen behind the self-organization readings: variants of the shipped configs, few seeds.

    python scripts/screen_self_org.py --output results/self_org/screening.md

Each variant is the shipped config plus ``--set`` overrides, trained once per seed with the
trainer and evaluated after its last trial on 100 fixed placements (evaluation seed 12345)
by both rules. A screen, not a confirmation: 5 seeds (the README's numbers come from
scripts/self_org.py's 10 seeds).
"""

from __future__ import annotations

import argparse
import io
import shlex
import sys
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np

from eqsb3 import EQ
from eqsb3.config import check_config, load_config
from eqsb3.report import git_state
from eqsb3.train import run

PAPER = ["callbacks.unification.a=1", "callbacks.unification.gap_temperature=null"]  # the paper's similarity
COUNTER = ["callbacks.unification.count_on=reward"]  # the paper's counter
OFF, NO_GROWTH = ["callbacks.unification.enabled=false"], ["callbacks.growth.enabled=false"]
LR, T, GRID = "algo.kwargs.learning_rate=", "algo.kwargs.temperature=", "algo.policy_kwargs.grid="
BETA, TH = "callbacks.unification.beta=", "callbacks.unification.threshold="
# (config, label, overrides of the shipped config)
VARIANTS = [
    ("ball_eq", "no unification (16 fixed Gaussians)", [*OFF, *NO_GROWTH]),
    ("ball_eq", "no unification, T = 0.1", [*OFF, *NO_GROWTH, f"{T}0.1"]),
    ("ball_eq", "paper similarity and counter", [*PAPER, *COUNTER]),
    ("ball_eq", "previous shipped (alpha 0.25, beta 0.1, th 0.25)", [f"{LR}0.25", f"{BETA}0.1", f"{TH}0.25"]),
    ("ball_eq", "alpha 0.25", [f"{LR}0.25"]),
    ("ball_eq", "alpha 0.5", [f"{LR}0.5"]),
    ("ball_eq", "beta 0.1, th 0.25 (the goalie's)", [f"{BETA}0.1", f"{TH}0.25"]),
    ("ball_eq", "th 0.25", [f"{TH}0.25"]),
    ("ball_eq", "5 x 4 grid", [f"{GRID}[5,4]"]),
    ("ball_eq", "T = 0.005", [f"{T}0.005"]),
    ("ball_eq", "gamma 0.95", ["algo.kwargs.gamma=0.95"]),
    ("ball_eq", "shipped", []),
    ("goalie_eq", "paper similarity and counter", [*PAPER, *COUNTER, *NO_GROWTH]),
    ("goalie_eq", "shipped, beta 0.05, th 0.2 (the ball's)", [f"{BETA}0.05", f"{TH}0.2"]),
    ("goalie_eq", "shipped", []),
]
QUIET = ["logging.progress_bar=false", "callbacks.checkpoint.enabled=false", "logging.tensorboard=false"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("results/self_org/screening.md"))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument(
        "--only", nargs="+", metavar="LABEL", help="run only the variants with these labels (default: all)"
    )
    parser.add_argument("--log-dir", type=Path, default=Path("runs/screen_self_org"))
    args = parser.parse_args()
    lines = [
        "| config | variant | greedy (per seed) | Boltzmann (per seed) | final basis | goalie: by angle |"
    ]
    lines.append("| --- | --- | --- | --- | --- | --- |")
    variants = [v for v in VARIANTS if args.only is None or v[1] in args.only]
    if args.only is not None and len(variants) == 0:
        parser.error(f"no variant is labelled {args.only}")
    for name, label, sets in variants:
        goalie, n_basis, patterns = name.startswith("goalie"), [], []
        values: dict[str, list[float]] = {"greedy": [], "stochastic": []}
        for seed in args.seeds:
            config = load_config(name, overrides=[*QUIET, *sets], seeds=[seed])
            config.callbacks.evaluation.at_trials = [config.budget.n_episodes]
            with redirect_stdout(io.StringIO()):
                result = run(check_config(config), seed, args.log_dir)
            for rule, v in values.items():
                v.append(
                    getattr(result.evaluations[rule], "success_rate" if goalie else "mean_steps_to_goal")
                )
            n_basis.append(result.n_basis)
            if goalie:
                p = EQ.load(result.run_dir / "model.zip").policy
                actions = p.q_values(p.mu_np).argmax(axis=1)[np.argsort(p.mu_np[:, 0])]
                patterns.append("".join("LlsrR"[a] for a in actions))
        unit = "save rate" if goalie else "steps"
        greedy, boltz = (
            f"{np.mean(v):.2f} {unit} ({', '.join(f'{x:.2f}' for x in v)})" for v in values.values()
        )
        lines.append(f"| {name} | {label} | {greedy} | {boltz} | {n_basis} | {' '.join(patterns)} |")
        print(lines[-1], flush=True)
    head = "# Self-organization screen\n\n```\n"
    head += f"python {shlex.join(sys.argv)}\n```\n\nCommit {git_state()[0]}; "
    head += (
        f"seeds {args.seeds}; 100 placements after the last trial (ball: 400, goalie: 300); goalie letters "
    )
    head += "by angle: L left fast, l left slow, s stop, r right slow, R right fast.\n"
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(head + "\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
