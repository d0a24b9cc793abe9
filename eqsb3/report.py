"""``python -m eqsb3.report FOLDER``: curves with 95% bands, tables and CSVs from run and sweep folders.

::

    python -m eqsb3.report runs/compare_ball          # a sweep folder (eqsb3.sweep calls this at its end)
    python -m eqsb3.report runs                       # any log dir of trainer runs (or a tune folder)
    python -m eqsb3.report runs/compare_ball --out results --rule stochastic
    python -m eqsb3.report --paper runs/paper_ball runs/paper_goalie --out results/paper

Everything is read from what the trainer records in each run folder. What a sweep folder gets:
README, "A comparison sweep on a laptop"; what ``--paper`` writes: ``results/paper/README.md``.
Intervals are Student-t 95% over seeds (:func:`mean_ci`): the quantile from a table (df 1-30),
then the Cornish-Fisher expansion (within 1e-4), not SciPy (40 MB).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
import stable_baselines3
import torch

from eqsb3 import schema
from eqsb3.evaluation import RULES, read_evaluations
from eqsb3.io import read_csv, write_csv, write_text_atomic

PROG = "eqsb3.report"
# Student's t quantile t_{0.975, df} for df = 1..30.
T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip
RULE_TITLES = {"greedy": "greedy rule (argmax)", "stochastic": "stochastic rule (EQ: Boltzmann, eq. 27)"}
TRAINING_TAG = "rollout/ep_len_mean"
THRESHOLD_NOTE = (
    "Greedy evaluations, mean [95% confidence interval] over seeds (Student's t). Env steps to the first "
    "evaluation whose mean return reaches the threshold: over the seeds that reached it. Env steps/s: "
    "of training, without the evaluations; wall time: the whole run."
)


@dataclass
class RunInfo:
    """A completed run: its cell group (the folder above it), its folder and its ``status.json``."""

    group: str
    run_dir: Path
    status: dict[str, Any]

    def evaluations(self) -> list[dict[str, Any]]:
        """Its ``evaluations.csv`` rows, the last one per (trials, rule), in order (``[]`` without it)."""
        last = {(r["trials"], r["rule"]): r for r in read_evaluations(self.run_dir / "evaluations.csv")}
        return [last[k] for k in sorted(k for k in last if k[0] is not None)]


@dataclass
class ReportOutputs:
    """What :func:`report_sweep` wrote: curves, table (markdown, CSV), its rows, the thresholds files."""

    png: Path
    markdown: Path
    csv: Path
    table: list[dict[str, Any]] = field(default_factory=list)
    thresholds: list[Path] = field(default_factory=list)


# ----------------------------------------------------------------------------- statistics
def t975(df: int) -> float:
    """The 97.5% quantile of Student's t with ``df`` degrees of freedom (two-sided 95%)."""
    if df < 1:
        raise ValueError(f"df must be at least 1, got {df}")
    if df <= len(T975):
        return T975[df - 1]
    z = 1.959963984540054  # the standard normal's 97.5% quantile
    g1, g2 = (z**3 + z) / 4, (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    return z + g1 / df + g2 / df**2 + g3 / df**3


def mean_ci(values: Iterable[float | None]) -> tuple[float, float, int]:
    """Mean and half-width of its 95% confidence interval (Student's t over the values).

    :param values: one value per seed (``None`` and NaN are left out)
    :return: ``(mean, half-width, n)``; the half-width is NaN for fewer than two values
    """
    x = np.asarray([v for v in values if v is not None and not math.isnan(v)], dtype=np.float64)
    if len(x) < 2:
        return (float(x[0]) if len(x) else math.nan), math.nan, len(x)
    return float(x.mean()), float(t975(len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))), len(x)


# ----------------------------------------------------------------------------- reading
def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON file, or ``None`` when it is missing or broken."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def find_runs(folder: str | Path) -> tuple[list[RunInfo], list[dict[str, Any]]]:
    """The completed runs of a sweep folder (or any log dir), and the cells that did not complete."""
    root = Path(folder)
    summary = read_json(root / "sweep_summary.json")
    if summary is None:
        paths = sorted([*root.glob("*/*/status.json"), *root.glob("*/status.json")])
        runs = [RunInfo(p.parent.parent.name, p.parent, s) for p in paths if (s := read_json(p))]
        return [r for r in runs if r.status.get("status") == "completed"], []
    runs, failures = [], []
    for cell in summary.get("cells", []):
        run_dir = root / (cell.get("run_dir") or "-")
        status = read_json(run_dir / "status.json") or {}
        if cell.get("status") == status.get("status") == "completed":
            runs.append(RunInfo(cell["group"], run_dir, status))
        else:
            failures.append({k: cell.get(k) for k in ("cell", "group", "status", "error")})
    return runs, failures


def by_group(runs: Sequence[RunInfo]) -> dict[str, list[RunInfo]]:
    """Runs by group, in the order the groups first appear."""
    out: dict[str, list[RunInfo]] = {}
    for run in runs:
        out.setdefault(run.group, []).append(run)
    return out


def eval_rows(runs: Sequence[RunInfo]) -> list[dict[str, Any]]:
    """Mean steps to the goal against trials, by group and rule (``evaluations.csv``): stats rows."""
    points: dict[tuple[str, str, int], list[dict[str, float]]] = {}
    for run in runs:
        for r in run.evaluations():
            steps = {"mean_steps_to_goal": r["mean_steps_to_goal"]}
            points.setdefault((run.group, r["rule"], r["trials"]), []).append(steps)
    ordered = sorted(points.items(), key=lambda item: item[0][2])
    return [stats_of(v, group=g, rule=rule, trials=t) for (g, rule, t), v in ordered]


def read_scalars(run_dir: Path, tag: str) -> tuple[np.ndarray, np.ndarray]:
    """One TensorBoard scalar of a run folder, read with tensorboard's ``EventAccumulator``."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    kinds = ("images", "histograms", "tensors", "audio", "compressedHistograms")
    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0, **dict.fromkeys(kinds, 1)}).Reload()
    events = acc.Scalars(tag) if tag in acc.Tags().get("scalars", []) else []
    return np.array([e.step for e in events], dtype=np.float64), np.array([e.value for e in events])


def training_curve(
    runs: Sequence[RunInfo], tag: str = TRAINING_TAG, n_points: int = 100
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """A TensorBoard scalar against env steps, averaged over a group's runs (each interpolated onto a
    common grid over the steps all runs cover): steps, mean, 95% half-width, runs."""
    series = [s for s in (read_scalars(run.run_dir, tag) for run in runs) if len(s[0])]
    if not series:
        return np.zeros(0), np.zeros(0), np.zeros(0), 0
    lo, hi = max(x[0] for x, _ in series), min(x[-1] for x, _ in series)
    grid = np.linspace(lo, hi, n_points) if hi > lo else np.array([lo])
    values = np.stack([np.interp(grid, x, y) for x, y in series])
    stats = np.array([mean_ci(values[:, j])[:2] for j in range(len(grid))])
    return grid, stats[:, 0], stats[:, 1], len(series)


# ----------------------------------------------------------------------------- sweep tables
def final_metrics(status: dict[str, Any]) -> dict[str, Any]:
    """A run's ``status.json`` as a row: steps, trials, the final evaluation by rule (after
    ``evaluated_after`` trials), the basis count, the wall time."""
    final = status.get("final_evaluation") or {}
    out = {k: status.get(k) for k in ("timesteps", "trials")}
    out["evaluated_after"] = next((v.get("trials") for v in final.values()), None)
    for rule, metric in ((r, m) for r in RULES for m in ("mean_steps_to_goal", "success_rate")):
        out[f"{rule}_{metric}"] = (final.get(rule) or {}).get(metric)
    return out | {k: status.get(k) for k in ("n_basis", "wall_time_s")}


def final_table(runs: Sequence[RunInfo], failures: Sequence[dict[str, Any]] = ()) -> list[dict[str, Any]]:
    """One row per group: :func:`stats_of` over its runs' :func:`final_metrics`, and its cells that failed."""
    groups, failed = by_group(runs), [str(f.get("group")) for f in failures]
    rows = []
    for group in dict.fromkeys([*groups, *failed]):
        statuses = [r.status for r in groups.get(group, [])]
        head = {k: ", ".join(sorted({str(s.get(k)) for s in statuses})) for k in ("algo", "env")}
        metrics = stats_of([final_metrics(s) for s in statuses], group=group, **head)
        rows.append(metrics | {"failed": failed.count(group)})
    return rows


def fmt(value: float | None, digits: int = 1, scale: float = 1.0) -> str:
    """A number for a table (``–`` for none or NaN; with an interval: :func:`fmt_ci`)."""
    return "–" if value is None or math.isnan(value) else f"{value * scale:.{digits}f}"


def md_table(header: Sequence[str], body: Iterable[Sequence[str]], align: str = "") -> list[str]:
    """A markdown table and a blank line; ``align``: a letter per column, ``l`` (default), ``r``, ``c``."""
    rules = {"l": " --- |", "r": " ---: |", "c": " :---: |"}
    lines = ["| " + " | ".join(header) + " |", "|" + "".join(rules[a] for a in align.ljust(len(header), "l"))]
    return [*lines, *("| " + " | ".join(row) + " |" for row in body), ""]


def markdown_table(rows: Sequence[dict[str, Any]], failures: Sequence[dict[str, Any]] = ()) -> str:
    """The final-metrics table as markdown (mean [95% confidence interval] over the runs)."""
    body = []
    for r in rows:
        runs = f"{r['n_seeds']}" + (f" ({r['failed']} failed)" if r["failed"] else "")
        cells = [r["group"], r["algo"], runs, fmt_ci(r, "trials", 0)]
        for rule in RULES:
            steps, success = f"{rule}_mean_steps_to_goal", f"{rule}_success_rate"  # intervals clipped
            cells += [fmt_ci(r, steps, bounds=(0, math.inf)), fmt_ci(r, success, 0, 100, (0, 1))]
        body.append([*cells, fmt_ci(r, "n_basis"), fmt_ci(r, "wall_time_s")])
    per_rule = [h for r in RULES for h in (f"steps to goal, {r}", "success (%)")]
    header = ["group", "algo", "runs", "trials", *per_rule, "basis functions", "wall time (s)"]
    lines = md_table(header, body, "lll" + "r" * 7)
    lines.append(
        "Each run's final evaluation, mean [95% confidence interval] over the runs (Student's t; success "
        "clipped to [0, 100] %, steps to >= 0); steps to the goal count a failed episode as the time limit."
    )
    if failures:
        lines += ["", "Cells that did not complete:", ""]
        for f in failures:
            lines.append(f"- `{f['cell']}`: {f['status']}" + (f": {f['error']}" if f.get("error") else ""))
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- figures
@dataclass
class Series:
    """One curve: legend text, abscissae, mean and 95% half-width (NaN: no band), colour, marker."""

    label: str
    x: np.ndarray
    mean: np.ndarray
    half: np.ndarray
    color: Any = None
    marker: str | None = "o"


@dataclass
class Panel:
    """One axes: title, axis labels, curves, reference lines ``(y, label, style)``, y limits
    to which the bands are clipped (``None``: 0 to the largest mean)."""

    title: str
    xlabel: str
    ylabel: str
    series: list[Series]
    refs: list[tuple[float, str, str]] = field(default_factory=list)
    ylim: tuple[float, float] | None = None


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the file-only Agg backend (:mod:`eqsb3.basis_figure` selects it)."""
    from eqsb3.basis_figure import plt

    return plt


def plot_panels(panels: Sequence[Panel], path: Path, title: str, ncols: int | None = None) -> Path:
    """Draw panels of mean curves with 95% bands into one PNG, with one legend below."""
    plt = pyplot()
    ncols = ncols or max(1, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.6 * ncols, 3.9 * nrows + 0.9), squeeze=False)
    legend: dict[str, Any] = {}
    for ax, panel in zip(axes.flat, panels, strict=False):
        means = [float(np.nanmax(s.mean)) for s in panel.series if len(s.x) and not np.isnan(s.mean).all()]
        bottom, top = panel.ylim or (0.0, max(means, default=1.0))
        for s in panel.series:
            (line,) = ax.plot(s.x, s.mean, marker=s.marker, ms=3.5, lw=1.6, color=s.color, label=s.label)
            low, high = np.clip(s.mean - s.half, bottom, top), np.clip(s.mean + s.half, bottom, top)
            band = ~np.isnan(s.half)
            ax.fill_between(s.x[band], low[band], high[band], color=line.get_color(), alpha=0.18, lw=0)
        for y, label, style in panel.refs:
            ax.axhline(y, color="black" if style == "--" else "gray", ls=style, lw=1.1, label=label)
        ax.set_title(panel.title, fontsize=10)
        ax.set(xlabel=panel.xlabel, ylabel=panel.ylabel, ylim=panel.ylim or (0, None))
        ax.grid(alpha=0.3)
        legend.update(zip(*reversed(ax.get_legend_handles_labels()), strict=True))
    for ax in axes.flat[len(panels) :]:
        ax.set_visible(False)
    per_row = max(1, min(4, len(legend), 2 * ncols))
    fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=per_row, fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, min(0.4, 0.045 * math.ceil(len(legend) / per_row) / nrows + 0.02), 1, 0.97))
    return save(fig, path)


def save(fig: Any, path: Path) -> Path:
    """Write a figure to a PNG and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def plot_curves(
    runs: Sequence[RunInfo], path: Path, rules: Sequence[str] | None = None, title: str = ""
) -> Path:
    """The learning curves of every group: one panel per rule, plus TensorBoard's training curve."""
    groups, rows = by_group(runs), eval_rows(runs)
    found = list(dict.fromkeys(r["rule"] for r in rows))
    panels = []
    for rule in rules or [r for r in RULES if r in found] + [r for r in found if r not in RULES]:
        series = [rows_series(rows, g, "mean_steps_to_goal", "trials", rule=rule) for g in groups]
        heading = RULE_TITLES.get(rule, rule)  # not ``title``: the figure's
        panels.append(Panel(heading, "trials (training episodes)", "mean steps to the goal", series))
    training = [(g, *training_curve(m)) for g, m in groups.items()]
    series = [Series(f"{g} (n={n})", x, m, h, marker=None) for g, x, m, h, n in training if len(x)]
    if series:
        tag = f"training episodes ({TRAINING_TAG}, TensorBoard)"
        panels.append(Panel(tag, "env steps", "mean episode length (last 100)", series))
    return plot_panels(panels, path, f"{title + ': ' if title else ''}mean over seeds, 95% confidence bands")


def report_sweep(
    folder: str | Path, out_dir: str | Path | None = None, rules: Sequence[str] | None = None
) -> ReportOutputs:
    """Learning curves and the final-metrics table of a sweep folder (or any log dir).

    :param out_dir: where to write (default: ``folder``)
    :param rules: the rules to draw (default: all found)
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
    write_csv(out / "final_metrics.csv", rows)
    spec = folder_report(root)
    extra = report_thresholds(runs, spec, out, root.resolve().name) if spec.thresholds else []
    return ReportOutputs(png, md, out / "final_metrics.csv", rows, extra)


# ----------------------------------------------------------------------------- tables of stats rows
def stats_of(rows: list[dict[str, float]], **key: Any) -> dict[str, Any]:
    """``key``, ``n_seeds`` and, for every metric of per-seed rows, ``{name, name_ci_low, name_ci_high}``
    of :func:`mean_ci` (one value: the value itself)."""
    out: dict[str, Any] = {**key, "n_seeds": len(rows)}
    for name in rows[0] if rows else ():
        mean, half, n = mean_ci(r[name] for r in rows)
        half = 0.0 if n == 1 else half
        out |= {name: mean, f"{name}_ci_low": mean - half, f"{name}_ci_high": mean + half}
    return out


def rows_series(
    rows: list[dict[str, Any]],
    group: str,
    metric: str,
    x: str,
    scale: float = 1.0,
    label: str | None = None,
    color: Any = None,
    marker: str | None = "o",
    **where: Any,
) -> Series:
    """A group's curve of a metric against ``x``, from rows of :func:`stats_of` (with ``where``)."""
    sel = [r for r in rows if r["group"] == group and all(r[k] == v for k, v in where.items())]
    xs, mean, high = (np.array([r[k] for r in sel], float) for k in (x, metric, f"{metric}_ci_high"))
    label = label or f"{group} (n={max((r['n_seeds'] for r in sel), default=0)})"
    return Series(label, xs, mean * scale, (high - mean) * scale, color, marker)


def pick(rows: Sequence[dict[str, Any]], **where: Any) -> dict[str, Any] | None:
    """The first row with these values."""
    return next((r for r in rows if all(r.get(k) == v for k, v in where.items())), None)


def fmt_ci(
    row: dict[str, Any] | None,
    metric: str,
    digits: int = 1,
    scale: float = 1.0,
    bounds: tuple[float, float] = (-math.inf, math.inf),
    missing: str = "-",
) -> str:
    """``mean [low, high]`` of a row of :func:`stats_of` columns, the interval clipped to ``bounds``."""
    if row is None or math.isnan(row.get(metric, math.nan)):
        return missing
    lo, hi = max(row[f"{metric}_ci_low"], bounds[0]) * scale, min(row[f"{metric}_ci_high"], bounds[1]) * scale
    text = f"{row[metric] * scale:.{digits}f}"
    return text + ("" if math.isclose(lo, hi) else f" [{lo:.{digits}f}, {hi:.{digits}f}]")


# ----------------------------------------------------------------------------- thresholds
@dataclass
class ReportConfig:
    """The ``report:`` section of a sweep config (configs/README.md, "Sweep configs")."""

    thresholds: dict[str, float] = field(default_factory=dict)  # env id -> greedy mean return to reach
    labels: dict[str, str] = field(default_factory=dict)  # group -> display name (figures, paper tables)
    colors: dict[str, str] = field(default_factory=dict)  # group -> matplotlib colour
    paper: PaperTask | None = None  # the paper's report of this sweep (python -m eqsb3.report --paper)
    out: str | None = None  # where python -m eqsb3.sweep writes the paper report (from the cwd)


def threshold_run(run: RunInfo, threshold: float) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """A run's greedy evaluations, and: env steps to the first whose mean return reaches ``threshold``
    (``None``: never), the last one's return, the final basis count, env steps/s of training
    (the steps this run trained, ``status.json``'s ``timesteps`` less ``timesteps_at_start``, over
    its wall-clock less ``time/eval_time_s``), the wall-clock."""
    s, rows = run.status, read_evaluations(run.run_dir / "evaluations.csv")
    greedy = sorted((r for r in rows if r["rule"] == "greedy"), key=lambda r: r["timesteps"])
    progress = read_csv(run.run_dir / "progress.csv")
    evaluating = [float(r["time/eval_time_s"]) for r in progress if r.get("time/eval_time_s")]
    wall = float(s.get("wall_time_s") or math.nan)
    training = wall - (evaluating[-1] if evaluating else 0.0)
    trained = (s.get("timesteps") or 0) - (s.get("timesteps_at_start") or 0)  # by this run (a resume)
    reached = next((r["timesteps"] for r in greedy if r["mean_reward"] >= threshold), None)
    out = {"steps_to_threshold": reached, "last_return": greedy[-1]["mean_reward"] if greedy else None}
    out |= {"n_basis": s.get("n_basis"), "steps_per_s": trained / training if training > 0 else math.nan}
    return greedy, out | {"wall_time_s": wall}


def report_thresholds(runs: Sequence[RunInfo], spec: ReportConfig, out: Path, title: str) -> list[Path]:
    """Per group: ``thresholds.md`` / ``.csv`` (:func:`threshold_run` over seeds: mean and 95% interval;
    steps to the threshold over the seeds that reached it), the greedy return against env steps
    (``greedy_curves.png`` / ``.csv``, a panel per env) and EQ's basis count (``basis_curves.png``)."""
    table, curves, per_run, panels, basis, thresholds = [], [], [], [], [], spec.thresholds
    seen: dict[str, list[float]] = {}  # every greedy return per env: the bands are clipped to their range
    for group, members in by_group(runs).items():
        env = str(members[0].status.get("env"))
        head = {"group": group, "algo": members[0].status.get("algo"), "env": env}
        done = [threshold_run(run, thresholds.get(env, math.nan)) for run in members]
        per_run += [
            head | {"seed": run.status.get("seed")} | d for run, (_, d) in zip(members, done, strict=True)
        ]
        reached = sum(d["steps_to_threshold"] is not None for _, d in done)
        table.append(stats_of([d for _, d in done], **head, threshold=thresholds.get(env), reached=reached))
        points: dict[int, list[dict[str, float]]] = {}
        for r in (r for greedy, _ in done for r in greedy):
            points.setdefault(r["timesteps"], []).append({"mean_reward": r["mean_reward"]})
            seen.setdefault(env, []).append(r["mean_reward"])
        curves += [stats_of(v, group=group, env=env, timesteps=t) for t, v in sorted(points.items())]
    for env in dict.fromkeys(r["env"] for r in table):
        groups = [r["group"] for r in table if r["env"] == env]
        refs = [(thresholds[env], f"threshold {thresholds[env]:g}", "--")] if env in thresholds else []
        series = [
            rows_series(curves, g, "mean_reward", "timesteps", color=spec.colors.get(g)) for g in groups
        ]
        low, high = min(seen.get(env, [0.0])), max(seen.get(env, [1.0]))
        margin = 0.05 * (high - low or 1.0)
        ylim = (low - margin, high + margin)
        panels.append(Panel(env, "env steps", "greedy mean return", series, refs, ylim))
        counts = [(g, *training_curve([r for r in runs if r.group == g], "eq/n_basis")) for g in groups]
        series = [
            Series(f"{g} (n={n})", x, m, h, spec.colors.get(g), None) for g, x, m, h, n in counts if len(x)
        ]
        basis += [Panel(env, "env steps", "basis functions", series)] if series else []
    body = []
    for r in table:
        cells = [r["group"], r["algo"], r["env"], fmt(r["threshold"], 0), fmt_ci(r, "steps_to_threshold", 0)]
        cells += [
            f"{r['reached']} of {r['n_seeds']}",
            fmt_ci(r, "last_return"),
            fmt_ci(r, "n_basis", missing=""),
        ]
        body.append([*cells, fmt_ci(r, "steps_per_s", 0), fmt_ci(r, "wall_time_s")])
    header = ["group", "algo", "env", "threshold", "env steps to threshold", "seeds reached"]
    header += ["greedy return, last", "basis functions", "env steps/s", "wall time (s)"]
    lines = [f"# {title}: env steps to the threshold", "", *md_table(header, body, "llll" + "r" * 6)]
    lines.append(THRESHOLD_NOTE)
    write_text_atomic(out / "thresholds.md", "\n".join(lines) + "\n")
    for name, rows in (("thresholds", table), ("thresholds_runs", per_run), ("greedy_curves", curves)):
        write_csv(out / f"{name}.csv", rows)
    written = [out / f"{n}.csv" for n in ("thresholds", "thresholds_runs", "greedy_curves")]
    band = "mean over seeds, 95% bands"
    written.append(plot_panels(panels, out / "greedy_curves.png", f"{title}: greedy return, {band}"))
    if basis:
        written.append(plot_panels(basis, out / "basis_curves.png", f"{title}: basis functions (EQ), {band}"))
    return [out / "thresholds.md", *written]


def report_after(folder: Path, prog: str, say: Callable[[str], None]) -> None:
    """:func:`report_sweep` at the end of a sweep or a search: a failure only warns (its runs are done)."""
    try:
        outputs = report_sweep(folder)
    except Exception as exc:
        print(f"{prog}: warning: could not write the report: {schema.one_line(exc)}", file=sys.stderr)
        return
    say(f"plots: {outputs.png}, table: {outputs.markdown}" + "".join(f", {p}" for p in outputs.thresholds))


def emit(lines: list[str], output: Path | None) -> None:
    """Print a markdown report (a benchmark's) and, when ``output`` is given, write it there."""
    print("\n".join(lines))
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(output, "\n".join(lines) + "\n")


# ----------------------------------------------------------------------------- the paper
@dataclass
class PaperTask:
    """``report.paper`` of a paper sweep (``configs/paper_*.yaml``): what ``--paper`` shows of its task."""

    name: str = "task"  # the prefix of its files
    title: str = ""
    scripted: str = ""  # "module:function", observation -> action: the reference policy
    axis_labels: list[str] = field(default_factory=list)
    metrics: list[list[Any]] = field(default_factory=list)  # [column, label, display scale], headline first
    basis_points: list[int] = field(default_factory=list)  # the rows (trials) of the basis table
    basis_paper: list[list[float]] = field(default_factory=list)  # [trials, count] read off the paper
    basis_refs: list[list[Any]] = field(default_factory=list)  # [count, label]: lines of the basis figure
    pattern: list[str] = field(default_factory=list)  # the paper's final greedy actions, by centre
    sides: dict[str, int] = field(default_factory=dict)  # action -> side (-1, 0, 1): Fig. 7's order
    sides_counts: list[int] = field(default_factory=lambda: [1, 10**9])  # [fewest, most] functions there
    every_seed: str | None = None  # a group drawn seed by seed (<name>_allocation_seeds.png)
    marks: list[float] = field(default_factory=list)  # 1-d allocation figure: vertical lines at these x
    xlim: list[float] | None = None  # 1-d allocation figure: its x range
    headline: str = "mean_steps_to_goal"  # the evaluations.csv column that picks a representative seed


def folder_report(root: Path) -> ReportConfig:
    """The ``report:`` section of a sweep folder's ``sweep.yaml`` (none: an empty one)."""
    data = schema.read_yaml(root / "sweep.yaml") if (root / "sweep.yaml").is_file() else {}
    return schema.build(ReportConfig, data.get("report") or {}, "report")


# ----------------------------------------------------------------------------- provenance
def git_state(where: Path | None = None) -> tuple[str, bool]:
    """The checkout's commit and whether it has uncommitted changes (read-only)."""
    cwd = where or Path(__file__).resolve().parent
    try:
        run = [
            subprocess.run(["git", *a], cwd=cwd, capture_output=True, text=True, check=True).stdout
            for a in (("rev-parse", "--short", "HEAD"), ("status", "--porcelain", "--untracked-files=no"))
        ]
    except (OSError, subprocess.CalledProcessError):
        return "unknown", False
    return run[0].strip(), bool(run[1].strip())


def manifest(command: str, started: float, **extra: Any) -> dict[str, Any]:
    """What a results page was made from: the command, commit, clean or not, versions, time."""
    commit, dirty = git_state()
    versions = {"python": platform.python_version(), "numpy": np.__version__, "torch": torch.__version__}
    return {
        "command": command,
        "commit": commit,
        "dirty": dirty,
        "started": datetime.fromtimestamp(started).isoformat(timespec="seconds"),
        "wall_time_s": round(time.time() - started, 1),
        "versions": versions | {"stable_baselines3": stable_baselines3.__version__},
        **extra,
    }


# ----------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.report``."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Curves (95% bands), tables and CSVs of sweep folders or log dirs of trainer runs.",
    )
    parser.add_argument("folders", nargs="+", metavar="FOLDER", help="sweep folders (or log dirs of runs)")
    parser.add_argument("--out", metavar="DIR", help="where to write (default: the folder itself)")
    parser.add_argument("--rule", action="append", choices=RULES, help="rules to draw (default: all found)")
    parser.add_argument("--paper", action="store_true", help="the paper's reproduction from its two sweeps")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.report``."""
    args = build_parser().parse_args(argv)
    started = time.time()
    missing = [f for f in args.folders if not Path(f).is_dir()]
    try:
        if missing:
            raise ValueError(f"expected a folder, found no such folder {missing[0]!r}")
        if not args.paper and len(args.folders) != 1:
            raise ValueError(f"expected one folder without --paper, found {len(args.folders)}")
        if args.paper:
            out = Path(args.out or "results/paper")
            command = "python -m eqsb3.report --paper " + " ".join(args.folders) + f" --out {out}"
            from eqsb3.paper_report import report_paper  # it builds on this module

            written = report_paper(args.folders, out, manifest(command, started))
            print(f"{PROG}: {len(written)} files -> {out}")
            return 0
        outputs = report_sweep(args.folders[0], args.out, rules=args.rule)
    except FileNotFoundError as exc:  # no completed run in the folder
        found = f"expected completed runs, found none ({exc})"
        return schema.cli_error(PROG, schema.ConfigError("FOLDER", found))
    except ValueError as exc:  # the arguments, or the folder's sweep.yaml
        return schema.cli_error(PROG, schema.ConfigError("FOLDER", str(exc)))
    print(outputs.markdown.read_text(), end="")
    print(f"{PROG}:", ", ".join(map(str, [outputs.png, outputs.markdown, outputs.csv, *outputs.thresholds])))
    return 0


if __name__ == "__main__":
    schema.run_cli(main)
