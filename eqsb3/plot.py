"""``python -m eqsb3.plot --sweep <folder>``: learning curves with 95% bands and a table of final metrics.

::

    python -m eqsb3.plot --sweep runs/compare_ball   # a sweep folder (eqsb3.sweep calls this at its end)
    python -m eqsb3.plot --sweep runs                # or any log dir of trainer runs
    python -m eqsb3.plot --sweep runs/compare_ball --out results --rule stochastic

Everything is read from what the trainer already records in each run folder:

* ``evaluations.csv`` (the paper's protocol, :mod:`eqsb3.evaluation`): mean steps to the goal
  after N trials, one panel per action rule, one curve per cell group (the mean over its
  seeds) with a 95% band (Student's t confidence interval of that mean; none for one seed);
* the TensorBoard event files, read with tensorboard's ``EventAccumulator``: SB3's
  ``rollout/ep_len_mean`` (the mean length of the last 100 training episodes, i.e. steps to
  the ball while learning on the ball task) against env steps, in a last panel;
* ``status.json``: the final evaluation of each run, for the table.

The runs are those of ``sweep_summary.json`` when the folder has one (completed cells; the
failed ones are listed under the table), else every completed run folder found as
``<folder>/<group>/<run>/`` (or ``<folder>/<run>/``), grouped by their group folder.

Writes into ``--out`` (default: the folder itself) ``learning_curves.png``,
``final_metrics.md`` and ``final_metrics.csv``, and prints the markdown table.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from eqsb3.callbacks import write_text_atomic
from eqsb3.evaluation import read_evaluations

PROG = "eqsb3.plot"
# Student's t quantile t_{0.975, df} for df = 1..30 (beyond: a close approximation).
_T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip
RULE_TITLES = {"greedy": "greedy rule", "stochastic": "stochastic rule (EQ: Boltzmann, eq. 27)"}
TRAINING_TAG = "rollout/ep_len_mean"
TABLE_FIELDS: tuple[str, ...] = (
    "group",
    "algo",
    "env",
    "runs",
    "failed",
    "trials",
    "greedy_mean_steps_to_goal",
    "greedy_ci95",
    "greedy_success_rate",
    "stochastic_mean_steps_to_goal",
    "stochastic_ci95",
    "stochastic_success_rate",
    "n_basis",
    "wall_time_s",
)


@dataclass
class RunInfo:
    """A completed run to plot.

    :param group: its cell group (the trainer's config name: the folder above the run)
    :param run_dir: the run folder
    :param status: its parsed ``status.json``
    """

    group: str
    run_dir: Path
    status: dict[str, Any]


@dataclass
class PlotOutputs:
    """What :func:`plot_sweep` wrote.

    :param png: the learning curves
    :param markdown: the final-metrics table (markdown)
    :param csv: the same table as CSV
    :param table: its rows
    :param failures: the cells that did not complete (``cell``, ``status``, ``error``)
    """

    png: Path
    markdown: Path
    csv: Path
    table: list[dict[str, Any]] = field(default_factory=list)
    failures: list[dict[str, Any]] = field(default_factory=list)


# ----------------------------------------------------------------------------- statistics
def t975(df: int) -> float:
    """The 97.5% quantile of Student's t with ``df`` degrees of freedom (two-sided 95%).

    :param df: degrees of freedom, at least 1
    :return: the quantile (exact to 3 decimals up to 30, within 0.002 beyond)
    """
    if df < 1:
        raise ValueError(f"df must be at least 1, got {df}")
    return _T975[df - 1] if df <= len(_T975) else 1.960 + 2.4 / df


def mean_ci(values: Sequence[float]) -> tuple[float, float, int]:
    """Mean and half-width of its 95% confidence interval (Student's t over the values).

    :param values: one value per seed (NaNs are left out)
    :return: ``(mean, half-width, n)``; the half-width is NaN for fewer than two values
    """
    x = np.asarray([v for v in values if v is not None and not math.isnan(v)], dtype=np.float64)
    n = len(x)
    if n == 0:
        return math.nan, math.nan, 0
    if n == 1:
        return float(x[0]), math.nan, 1
    return float(x.mean()), float(t975(n - 1) * x.std(ddof=1) / math.sqrt(n)), n


# ----------------------------------------------------------------------------- reading
def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def find_runs(folder: str | Path) -> tuple[list[RunInfo], list[dict[str, Any]]]:
    """The completed runs of a sweep folder (or any log dir), and the cells that did not complete.

    :param folder: a sweep folder (with ``sweep_summary.json``), a log dir, or a group folder
    :return: ``(runs, failures)``; runs in the summary's order, else sorted by group and folder
    """
    root = Path(folder)
    summary = _read_json(root / "sweep_summary.json")
    runs: list[RunInfo] = []
    failures: list[dict[str, Any]] = []
    if summary is not None:
        for cell in summary.get("cells", []):
            run_dir = root / cell["run_dir"] if cell.get("run_dir") else None
            status = _read_json(run_dir / "status.json") if run_dir is not None else None
            if (
                cell.get("status") == "completed"
                and status is not None
                and status.get("status") == "completed"
            ):
                runs.append(RunInfo(cell["group"], run_dir, status))  # type: ignore[arg-type]
            else:
                failures.append(
                    {
                        "cell": cell.get("cell"),
                        "group": cell.get("group"),
                        "status": cell.get("status"),
                        "error": cell.get("error"),
                    }
                )
        return runs, failures
    for path in sorted([*root.glob("*/*/status.json"), *root.glob("*/status.json")]):
        status = _read_json(path)
        if status is not None and status.get("status") == "completed":
            runs.append(RunInfo(path.parent.parent.name, path.parent, status))
    return runs, failures


def _groups(runs: Sequence[RunInfo]) -> dict[str, list[RunInfo]]:
    out: dict[str, list[RunInfo]] = {}
    for run in runs:
        out.setdefault(run.group, []).append(run)
    return out


def eval_curve(runs: Sequence[RunInfo], rule: str) -> list[tuple[int, float, float, int]]:
    """Mean steps to the goal against trials over a group's runs (from their ``evaluations.csv``).

    :param runs: the runs of one group
    :param rule: ``greedy`` or ``stochastic``
    :return: ``(trials, mean, 95% half-width, n runs)`` per evaluation point, in order
    """
    by_trials: dict[int, list[float]] = {}
    for run in runs:
        path = run.run_dir / "evaluations.csv"
        if not path.is_file():
            continue
        last: dict[int, float] = {}
        for row in read_evaluations(path):
            if row["rule"] == rule and row["trials"] is not None:
                last[row["trials"]] = row["mean_steps_to_goal"]  # a repeated point: the latest
        for trials, value in last.items():
            by_trials.setdefault(trials, []).append(value)
    return [(t, *mean_ci(v)) for t, v in sorted(by_trials.items())]  # type: ignore[misc]


def read_scalars(run_dir: Path, tag: str) -> tuple[np.ndarray, np.ndarray]:
    """One TensorBoard scalar of a run folder, read with tensorboard's ``EventAccumulator``.

    :param run_dir: the run folder (its event files)
    :param tag: e.g. ``rollout/ep_len_mean``
    :return: ``(steps, values)``, empty when the tag is missing
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    guidance = {
        "scalars": 0,
        "images": 1,
        "histograms": 1,
        "tensors": 1,
        "audio": 1,
        "compressedHistograms": 1,
    }
    acc = EventAccumulator(str(run_dir), size_guidance=guidance)
    acc.Reload()
    if tag not in acc.Tags().get("scalars", []):
        return np.zeros(0), np.zeros(0)
    events = acc.Scalars(tag)
    return np.array([e.step for e in events], dtype=np.float64), np.array([e.value for e in events])


def training_curve(
    runs: Sequence[RunInfo], tag: str = TRAINING_TAG, n_points: int = 100
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """A TensorBoard scalar against env steps, averaged over a group's runs.

    Each run is interpolated onto a common grid over the steps all runs cover.

    :param runs: the runs of one group
    :param tag: the scalar
    :param n_points: grid points
    :return: ``(steps, mean, 95% half-width, n runs)``; empty arrays without data
    """
    series = [read_scalars(run.run_dir, tag) for run in runs]
    series = [(x, y) for x, y in series if len(x)]
    if not series:
        return np.zeros(0), np.zeros(0), np.zeros(0), 0
    lo = max(x[0] for x, _ in series)
    hi = min(x[-1] for x, _ in series)
    grid = np.linspace(lo, hi, n_points) if hi > lo else np.array([lo])
    values = np.stack([np.interp(grid, x, y) for x, y in series])
    stats = [mean_ci(values[:, j]) for j in range(len(grid))]
    return grid, np.array([s[0] for s in stats]), np.array([s[1] for s in stats]), len(series)


# ----------------------------------------------------------------------------- table
def final_table(runs: Sequence[RunInfo], failures: Sequence[dict[str, Any]] = ()) -> list[dict[str, Any]]:
    """One row per group: the final evaluation (``status.json``) averaged over its runs.

    :param runs: the completed runs
    :param failures: the cells that did not complete (counted per group)
    :return: rows with the keys of :data:`TABLE_FIELDS`
    """
    failed: dict[str, int] = {}
    for f in failures:
        failed[str(f.get("group"))] = failed.get(str(f.get("group")), 0) + 1
    rows = []
    groups = _groups(runs)
    for group in [*groups, *(g for g in failed if g not in groups)]:
        members = groups.get(group, [])
        statuses = [r.status for r in members]
        row: dict[str, Any] = {
            "group": group,
            "algo": ", ".join(sorted({str(s.get("algo")) for s in statuses})) or "",
            "env": ", ".join(sorted({str(s.get("env")) for s in statuses})) or "",
            "runs": len(members),
            "failed": failed.get(group, 0),
            "trials": mean_ci([float(s.get("trials") or math.nan) for s in statuses])[0],
        }
        for rule in ("greedy", "stochastic"):
            finals = [(s.get("final_evaluation") or {}).get(rule) or {} for s in statuses]
            steps = [f.get("mean_steps_to_goal") for f in finals]
            mean, half, _ = mean_ci([math.nan if v is None else float(v) for v in steps])
            success = [f.get("success_rate") for f in finals]
            row[f"{rule}_mean_steps_to_goal"] = mean
            row[f"{rule}_ci95"] = half
            row[f"{rule}_success_rate"] = mean_ci([math.nan if v is None else float(v) for v in success])[0]
        basis = [s.get("n_basis") for s in statuses]
        row["n_basis"] = mean_ci([math.nan if b is None else float(b) for b in basis])[0]
        row["wall_time_s"] = mean_ci([float(s.get("wall_time_s") or math.nan) for s in statuses])[0]
        rows.append(row)
    return rows


def _fmt(value: float, digits: int = 1) -> str:
    return "–" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def _fmt_ci(mean: float, half: float) -> str:
    if math.isnan(mean):
        return "–"
    return f"{mean:.1f}" if math.isnan(half) else f"{mean:.1f} ± {half:.1f}"


def _fmt_rate(value: float) -> str:
    return "–" if math.isnan(value) else f"{100 * value:.0f}%"


def markdown_table(rows: Sequence[dict[str, Any]], failures: Sequence[dict[str, Any]] = ()) -> str:
    """The final-metrics table as markdown (± is the 95% confidence interval over seeds).

    :param rows: from :func:`final_table`
    :param failures: cells that did not complete, listed below the table
    :return: markdown text
    """
    lines = [
        "| group | algo | runs | trials | steps to goal, greedy | success | steps to goal, stochastic "
        "| success | basis functions | wall time (s) |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        runs = f"{r['runs']}" + (f" ({r['failed']} failed)" if r["failed"] else "")
        lines.append(
            f"| {r['group']} | {r['algo']} | {runs} | {_fmt(r['trials'], 0)} "
            f"| {_fmt_ci(r['greedy_mean_steps_to_goal'], r['greedy_ci95'])} "
            f"| {_fmt_rate(r['greedy_success_rate'])} "
            f"| {_fmt_ci(r['stochastic_mean_steps_to_goal'], r['stochastic_ci95'])} "
            f"| {_fmt_rate(r['stochastic_success_rate'])} | {_fmt(r['n_basis'], 1)} "
            f"| {_fmt(r['wall_time_s'], 1)} |"
        )
    lines.append("")
    lines.append(
        "Mean steps to the goal at each run's final evaluation (a failed episode counts as the time "
        "limit), mean over the runs; ± is the 95% confidence interval of that mean (Student's t)."
    )
    if failures:
        lines.append("")
        lines.append("Cells that did not complete:")
        lines.append("")
        lines += [
            f"- `{f['cell']}`: {f['status']}" + (f": {f['error']}" if f.get("error") else "")
            for f in failures
        ]
    return "\n".join(lines) + "\n"


def _csv_text(rows: Sequence[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(TABLE_FIELDS), lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow(
            {k: "" if isinstance(r[k], float) and math.isnan(r[k]) else r[k] for k in TABLE_FIELDS}
        )
    return buffer.getvalue()


# ----------------------------------------------------------------------------- figure
def _largest_value(runs: Sequence[RunInfo], rule: str) -> float:
    """The largest mean steps to the goal any run recorded by ``rule`` (about the time limit)."""
    values = [
        row["mean_steps_to_goal"]
        for run in runs
        if (run.run_dir / "evaluations.csv").is_file()
        for row in read_evaluations(run.run_dir / "evaluations.csv")
        if row["rule"] == rule
    ]
    return max(values, default=math.inf)


def _draw(
    ax: Any,
    x: np.ndarray,
    mean: np.ndarray,
    half: np.ndarray,
    color: Any,
    label: str,
    top: float,
    marker: str | None = None,
) -> None:
    """A mean curve and its band, the band clipped to the values' range ``[0, top]``."""
    ax.plot(x, mean, marker=marker, ms=3, lw=1.6, color=color, label=label)
    band = ~np.isnan(half)
    if band.any():
        low = np.clip(mean - half, 0.0, top)[band]
        high = np.clip(mean + half, 0.0, top)[band]
        ax.fill_between(x[band], low, high, color=color, alpha=0.2, lw=0)


def plot_curves(
    runs: Sequence[RunInfo], path: Path, rules: Sequence[str] | None = None, title: str = ""
) -> Path:
    """Draw the learning curves of every group (one panel per rule, plus TensorBoard's training curve).

    :param runs: the completed runs
    :param path: the PNG to write
    :param rules: the rules to draw (default: those found in ``evaluations.csv``)
    :param title: the figure's title
    :return: ``path``
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _groups(runs)
    if rules is None:
        found: list[str] = []
        for run in runs:
            path_csv = run.run_dir / "evaluations.csv"
            if path_csv.is_file():
                found += [r["rule"] for r in read_evaluations(path_csv) if r["rule"] not in found]
        rules = [r for r in ("greedy", "stochastic") if r in found] + [
            r for r in found if r not in RULE_TITLES
        ]
    training = {g: training_curve(members) for g, members in groups.items()}
    has_training = any(len(c[0]) for c in training.values())
    n_panels = max(1, len(rules) + int(has_training))
    fig, axes = plt.subplots(1, n_panels, figsize=(5.2 * n_panels, 4.2), squeeze=False)
    cmap = plt.get_cmap("tab10" if len(groups) <= 10 else "tab20")
    colors = {g: cmap(i % cmap.N) for i, g in enumerate(groups)}
    for ax, rule in zip(axes[0], rules, strict=False):
        curves = {group: eval_curve(members, rule) for group, members in groups.items()}
        top = _largest_value(runs, rule)
        for group, curve in curves.items():
            if not curve:
                continue
            x = np.array([c[0] for c in curve], dtype=np.float64)
            mean = np.array([c[1] for c in curve])
            half = np.array([c[2] for c in curve])
            n = max(c[3] for c in curve)
            _draw(ax, x, mean, half, colors[group], f"{group} (n={n})", top, marker="o")
        ax.set_title(RULE_TITLES.get(rule, rule), fontsize=10)
        ax.set_xlabel("trials (training episodes)")
        ax.set_ylabel("mean steps to the goal")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    if has_training:
        ax = axes[0][len(rules)]
        top = max((float(np.max(c[1])) for c in training.values() if len(c[1])), default=math.inf)
        for group, (x, mean, half, n) in training.items():
            if len(x):
                _draw(ax, x, mean, half, colors[group], f"{group} (n={n})", top)
        ax.set_title(f"training episodes ({TRAINING_TAG}, TensorBoard)", fontsize=10)
        ax.set_xlabel("env steps")
        ax.set_ylabel("mean episode length (last 100 episodes)")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if not handles and has_training:
        handles, labels = axes[0][-1].get_legend_handles_labels()
    if handles:
        if len(handles) <= 6:
            axes[0][0].legend(handles, labels, fontsize=8)
        else:
            fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=min(4, len(handles)))
            fig.subplots_adjust(bottom=0.12 + 0.05 * math.ceil(len(handles) / 4))
    suptitle = (f"{title}: " if title else "") + "mean over seeds, 95% confidence bands"
    fig.suptitle(suptitle, fontsize=11)
    fig.tight_layout(rect=(0, 0.05 * math.ceil(len(handles) / 4) if len(handles) > 6 else 0, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_sweep(
    folder: str | Path, out_dir: str | Path | None = None, rules: Sequence[str] | None = None
) -> PlotOutputs:
    """Learning curves and the final-metrics table of a sweep folder (or any log dir).

    :param folder: the sweep folder
    :param out_dir: where to write (default: ``folder``)
    :param rules: the rules to draw (default: all found)
    :return: the paths written and the table
    :raises FileNotFoundError: when the folder has no completed run
    """
    root = Path(folder)
    runs, failures = find_runs(root)
    if not runs:
        raise FileNotFoundError(f"no completed run folder under {root}")
    out = Path(out_dir) if out_dir is not None else root
    out.mkdir(parents=True, exist_ok=True)
    png = plot_curves(runs, out / "learning_curves.png", rules=rules, title=root.resolve().name)
    rows = final_table(runs, failures)
    md = out / "final_metrics.md"
    write_text_atomic(md, f"# {root.resolve().name}: final metrics\n\n" + markdown_table(rows, failures))
    csv_path = out / "final_metrics.csv"
    write_text_atomic(csv_path, _csv_text(rows))
    return PlotOutputs(png=png, markdown=md, csv=csv_path, table=rows, failures=list(failures))


# ----------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.plot``.

    :return: the parser
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        usage="python -m eqsb3.plot --sweep FOLDER [--out DIR] [--rule greedy|stochastic]",
        description="Learning curves (95% bands) and a final-metrics table of a sweep folder or log dir.",
    )
    parser.add_argument(
        "--sweep", required=True, metavar="FOLDER", help="a sweep folder (or a log dir of runs)"
    )
    parser.add_argument("--out", metavar="DIR", help="where to write (default: the folder itself)")
    parser.add_argument(
        "--rule", action="append", choices=("greedy", "stochastic"), help="rules to draw (default: all found)"
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.plot``.

    :param argv: command-line arguments
    :return: 0, or 2 when the folder holds no completed run
    """
    args = build_parser().parse_args(argv)
    if not Path(args.sweep).is_dir():
        print(
            f"{PROG}: error: --sweep: expected a folder, found no such folder {args.sweep!r}", file=sys.stderr
        )
        return 2
    try:
        outputs = plot_sweep(args.sweep, args.out, rules=args.rule)
    except FileNotFoundError as exc:
        print(f"{PROG}: error: --sweep: expected completed runs, found none ({exc})", file=sys.stderr)
        return 2
    print(outputs.markdown.read_text(), end="")
    print(f"{PROG}: {outputs.png}, {outputs.markdown}, {outputs.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
