"""Self-organization measurements: the shipped EQ configs over 10 seeds, by the protocol of results/paper/.

    python scripts/self_org.py --output results/self_org            # the committed run
    python scripts/self_org.py --output /tmp/so --seeds 0 1 2 --placements 50   # a quick look

Trainer runs of shipped configs, evaluated after the last trial on 200 fixed placements by both
rules, and the scripted policies on the same placements: ``runs.csv``, ``goalie_allocations.png``
and ``README.md`` (mean, 95% t-interval). MountainCar: 3 seeds, 20k steps, greedy every 2.5k.
"""

from __future__ import annotations

import argparse
import io
import itertools
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np

from eqsb3 import EQ
from eqsb3.basis_figure import plot_basis_allocation
from eqsb3.config import check_config, load_config
from eqsb3.evaluation import FunctionPolicy, evaluate, make_eval_env
from eqsb3.io import write_csv
from eqsb3.report import git_state, mean_ci, pyplot, read_csv
from eqsb3.train import run
from eqsb3_envs import scripted

# (task, label, config, overrides, n_seeds); MountainCar: the fixed 8 x 8, then + growth, merging
MC = ["env.id=MountainCar-v0", "algo.policy_kwargs.grid=[8,8]", "algo.kwargs.learning_rate=0.5"]
MC += ["algo.kwargs.temperature=0.1", "algo.policy_kwargs.initial_value=0.0"]
OFF = ["callbacks.unification.enabled=false", "callbacks.growth.enabled=false"]
ENTRIES = [
    ("ball", "EQ (ball_eq)", "ball_eq", [], None),
    ("ball", "EQ (paper, ball_eq_paper)", "ball_eq_paper", [], None),
    ("goalie", "EQ (goalie_eq)", "goalie_eq", [], None),
    ("goalie", "Q-learning (goalie_qlearning)", "goalie_qlearning", [], None),
    ("mountaincar", "fixed 8x8", "ball_eq", [*MC, *OFF], 3),
    ("mountaincar", "8x8 + growth + merging", "ball_eq", MC, 3),
]
QUIET = ["logging.progress_bar=false", "callbacks.checkpoint.enabled=false", "logging.tensorboard=false"]
GOALIE_ACTIONS = ["left fast", "left slow", "stop", "right slow", "right fast"]
LEFT_TO_RIGHT = {0: -1, 1: -1, 2: 0, 3: 1, 4: 1}  # goalie actions: left fast/slow, stop, right slow/fast


def goalie_pattern(model: EQ) -> tuple[list[int], bool]:
    """Greedy action of each basis function ordered by angle, and whether they read left -> right
    (non-decreasing direction, a left action first, a right one last) with 4 +- 1 functions."""
    p = model.policy
    actions = p.q_values(p.mu_np).argmax(axis=1)[np.argsort(p.mu_np[:, 0])].tolist()
    d = [LEFT_TO_RIGHT[a] for a in actions]
    return actions, 3 <= len(d) <= 5 and d[0] < 0 < d[-1] and all(x <= y for x, y in itertools.pairwise(d))


def basis_after(run_dir: Path, trials: tuple[int, ...]) -> dict[int, float]:
    """``eq/n_basis`` after the given trials (the first record at or after each), from progress.csv."""
    rows = [r for r in read_csv(run_dir / "progress.csv") if r.get("eq/n_basis") and r.get("time/episodes")]
    return {n: float(next(r["eq/n_basis"] for r in rows if float(r["time/episodes"]) >= n)) for n in trials}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("results/self_org"))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    parser.add_argument("--placements", type=int, default=200)
    args = parser.parse_args()
    args.output.mkdir(parents=True, exist_ok=True)
    rows, models = [], {}
    for task, label, name, sets, n_seeds in ENTRIES:
        for seed in args.seeds[:n_seeds]:
            config = load_config(name, overrides=[*QUIET, *sets], seeds=[seed])
            ev = config.callbacks.evaluation
            if task == "mountaincar":  # every 2.5k steps, greedy, 100 episodes, to 20k steps
                config.budget.n_episodes, config.budget.n_timesteps = None, 20_000
                ev.at_trials, ev.every_steps, ev.rules, ev.n_episodes = None, 2_500, ["greedy"], 100
            else:
                ev.at_trials, ev.n_episodes = [config.budget.n_episodes], args.placements
            with redirect_stdout(io.StringIO()):
                result = run(check_config(config), seed, args.output / "runs")
            row = {"task": task, "entry": label, "config": name, "seed": seed, "n_basis": result.n_basis}
            for rule, r in result.evaluations.items():
                row |= {f"{rule}_steps": r.mean_steps_to_goal, f"{rule}_success": r.success_rate}
                row[f"{rule}_reward"] = r.mean_reward
            if task == "mountaincar":
                rewards = [float(r["mean_reward"]) for r in read_csv(result.run_dir / "evaluations.csv")]
                row["best_greedy_reward"] = max(rewards)
            if name == "ball_eq_paper":
                row.update(
                    {f"basis_after_{n}": v for n, v in basis_after(result.run_dir, (50, 100, 200)).items()}
                )
            if task == "goalie" and name == "goalie_eq":
                models[seed] = EQ.load(result.run_dir / "model.zip")
                actions, ok = goalie_pattern(models[seed])
                row["greedy_by_angle"], row["left_to_right_4pm1"] = " ".join(map(str, actions)), ok
            rows.append(row)
            print(row, flush=True)
    for task, fn, env_id in (
        ("ball", scripted.ball_scripted_policy, "eqsb3/BallChase-v0"),
        ("goalie", scripted.goalie_scripted_policy, "eqsb3/Goalie-v0"),
    ):
        env = make_eval_env(env_id, n_envs=10, seed=12345)  # the trainer's evaluation placements
        r = evaluate(FunctionPolicy(fn), env, args.placements, "greedy", 12345)
        rows.append({"task": task, "entry": f"scripted ({task})", "greedy_steps": r.mean_steps_to_goal,
                     "greedy_success": r.success_rate, "greedy_reward": r.mean_reward})  # fmt: skip
    keys = list(dict.fromkeys(k for r in rows for k in r))
    write_csv(args.output / "runs.csv", rows, keys)
    numeric = [k for k in keys if k not in ("task", "entry", "config", "seed", "greedy_by_angle")]
    table = ["| entry | seeds | " + " | ".join(numeric) + " |", "|" + " --- |" * (len(numeric) + 2)]
    for entry in dict.fromkeys(r["entry"] for r in rows):
        group = [r for r in rows if r["entry"] == entry]
        cells = []
        for k in numeric:
            mean, half, _ = mean_ci([float(r[k]) for r in group if r.get(k) is not None])
            ci = f" [{mean - half:.3f}, {mean + half:.3f}]" * (half == half)
            cells.append("" if mean != mean else f"{mean:.3f}{ci}")
        table.append(f"| {entry} | {len(group)} | " + " | ".join(cells) + " |")
    if models:
        fig, axes = pyplot().subplots(len(models), 1, figsize=(8, 1.9 * len(models)))
        for ax, (seed, model) in zip(np.atleast_1d(axes), sorted(models.items()), strict=True):
            title = f"goalie_eq seed {seed}: {model.policy.n_basis} functions"
            plot_basis_allocation(model.policy, ax=ax, title=title, action_names=GOALIE_ACTIONS)
        fig.savefig(args.output / "goalie_allocations.png", dpi=90)
    head = "# Self-organization: the shipped EQ configs\n\n```\n"
    head += f"python scripts/self_org.py --output {args.output}\n```\n\nCommit {git_state()[0]}; "
    head += (
        f"seeds {args.seeds}; {args.placements} placements per evaluation (seed 12345, as results/paper/); "
    )
    head += "mean [95% t-interval] over seeds; rows per run: runs.csv.\n"
    (args.output / "README.md").write_text("\n".join([head, *table]) + "\n")


if __name__ == "__main__":
    main()
