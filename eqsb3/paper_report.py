"""The paper's reproduction report (``python -m eqsb3.report --paper``): the tables, figures and CSVs of
``results/paper/`` from the two paper sweeps (``configs/paper_ball.yaml``, ``paper_goalie.yaml``), as their
``report.paper`` sections (:class:`~eqsb3.report.PaperTask`) say.

The generic pieces (finding runs, ``mean_ci``, tables of stats rows, panels of curves) are
:mod:`eqsb3.report`'s; this module adds what only the paper's two tasks need: per-task metrics,
the basis-count table against the paper's Fig. 2, the allocation figures, the robustness tables.
"""

from __future__ import annotations

import itertools
import math
import os
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from eqsb3.config import import_object, load_config, resolve_algorithm
from eqsb3.evaluation import RULES, FunctionPolicy, evaluate_conditions
from eqsb3.io import read_csv, write_csv, write_json_atomic, write_text_atomic
from eqsb3.report import (
    RULE_TITLES,
    Panel,
    PaperTask,
    RunInfo,
    Series,
    by_group,
    find_runs,
    fmt,
    fmt_ci,
    folder_report,
    md_table,
    pick,
    plot_panels,
    pyplot,
    rows_series,
    save,
    stats_of,
)

RUN_KEYS = ("seed", "status", "trials")


def task_metrics(task: PaperTask, row: dict[str, Any], limit: int) -> dict[str, float]:
    """The metrics of one evaluation row.

    Always ``steps`` (a miss counts as the time limit) and ``success_rate``. With a ``save_rate``
    metric (the goalie) also: ``save_rate`` (a success is a save: every default shot is on target),
    ``between_fraction`` (rewarded steps per step: the time between ball and goal, eq. 32) and
    ``saved_length``, recovered exactly from ``mean_steps_to_goal = s * saved_length + (1 - s) * limit``.
    """
    s, steps = float(row["success_rate"]), float(row["mean_steps_to_goal"])
    out = {"steps": steps, "success_rate": s}
    if any(m[0] == "save_rate" for m in task.metrics):
        out["save_rate"] = s
        out["between_fraction"] = float(row["mean_reward"]) / float(row["mean_episode_length"])
        out["saved_length"] = (steps - (1.0 - s) * limit) / s if s > 0 else math.nan
    return out


def runs_across(actions: Sequence[str], sides: dict[str, int], counts: Sequence[int]) -> bool:
    """Whether greedy actions by centre run from one side to the other (the paper's Fig. 7): their
    ``sides`` never decreasing, the first negative, the last positive, ``counts[0]``-``counts[1]`` of them."""
    d = [sides[a] for a in actions]
    ordered = all(x <= y for x, y in itertools.pairwise(d))
    return counts[0] <= len(d) <= counts[1] and ordered and d[0] < 0 < d[-1]


def metric_range(metric: str, limit: float) -> tuple[float, float]:
    """A metric's range, to which the intervals of tables and plots are clipped (the CSVs keep them)."""
    return (0.0, 1.0) if metric in ("success_rate", "save_rate", "between_fraction") else (0.0, float(limit))


def read_basis(run_dir: Path) -> dict[int, int]:
    """``eq/n_basis`` after each trial, from ``progress.csv`` (a row per episode with ``log_interval: 1``)."""
    rows = [r for r in read_csv(run_dir / "progress.csv") if r.get("time/episodes") and r.get("eq/n_basis")]
    return {int(float(r["time/episodes"])): int(float(r["eq/n_basis"])) for r in rows}


def basis_at(per_trial: dict[int, int], trials: int, initial: int | None) -> float:
    """Basis functions after ``trials`` trials: the last record at or before it."""
    known = [t for t in per_trial if t <= trials]
    return math.nan if initial is None else float(per_trial[max(known)] if known else initial)


@dataclass
class PaperGroup:
    """One entry of a paper sweep, read back: its key, completed runs, the first run's config, its
    display name and colour (``report.labels`` / ``colors``), each run's basis counts
    (:func:`read_basis`), final policy and basis functions before training (EQ only; else ``None``)."""

    key: str
    runs: list[RunInfo]
    config: Any
    label: str = ""
    color: str | None = None
    basis: list[dict[int, int]] = field(default_factory=list)
    policies: list[Any] = field(default_factory=list)
    initial: int | None = None


@dataclass
class PaperTables:
    """Everything :func:`report_paper` shows of one task's sweep, read back by :meth:`read`."""

    task: PaperTask
    groups: list[PaperGroup]
    limit: int
    actions: list[str]  # the env's metadata["action_names"]
    scripted: dict[str, dict[str, float]]
    failures: list[dict[str, Any]]
    curves: list[dict[str, Any]] = field(default_factory=list)
    final: list[dict[str, Any]] = field(default_factory=list)  # each run's last evaluation, by group and rule
    basis: list[dict[str, Any]] = field(default_factory=list)
    allocation: list[dict[str, Any]] = field(default_factory=list)
    robustness: list[dict[str, Any]] = field(default_factory=list)
    paper_basis: dict[int, float] = field(default_factory=dict)  # report.paper.basis_paper, by trials

    @classmethod
    def read(cls, folder: str | Path) -> PaperTables:
        """Read a paper sweep folder back; the scripted policy is measured here by
        :func:`eqsb3.evaluation.evaluate_conditions` with the runs' own evaluation settings.

        :raises FileNotFoundError: when it has no completed run
        :raises ValueError: when its sweep config has no ``report.paper``
        """
        runs, failures = find_runs(folder)
        if not runs:
            raise FileNotFoundError(f"no completed run folder under {folder}")
        spec = folder_report(Path(folder))
        if spec.paper is None:
            raise ValueError(f"{folder}: expected a paper sweep (with report.paper), found none")
        task, found = spec.paper, by_group(runs).items()
        groups = [PaperGroup(k, v, load_config(str(v[0].run_dir / "config.yaml"))) for k, v in found]
        env_id = groups[0].config.env.id
        for g in groups:
            g.label, g.color = spec.labels.get(g.key, g.key), spec.colors.get(g.key)
            g.basis = [read_basis(run.run_dir) for run in g.runs]
            if g.config.algo.name == "eq":
                algo, kw = resolve_algorithm("eq"), g.config.algo.policy_kwargs
                g.policies = [algo.load(run.run_dir / "model.zip", device="cpu").policy for run in g.runs]
                p = g.policies[0]  # the count before training: the same policy built afresh
                g.initial = type(p)(p.observation_space, p.action_space, **kw).n_basis
        kwargs, ev = groups[0].config.env.kwargs, groups[0].config.callbacks.evaluation
        env = gym.make(env_id, **kwargs)
        limit, actions = int(env.spec.max_episode_steps), list(env.metadata["action_names"])  # type: ignore[union-attr]
        env.close()
        if unknown := sorted(set(task.sides) - set(actions)):
            raise ValueError(f"report.paper.sides: expected actions of {env_id} {actions}, found {unknown}")
        policy = FunctionPolicy(import_object(task.scripted, "report.paper.scripted"))
        protocol = (ev.conditions, ev.n_episodes, ["greedy"], ev.seed, ev.n_envs)
        rows = evaluate_conditions(policy, env_id, kwargs, *protocol)
        measured = {r["condition"]: task_metrics(task, r, limit) for r in rows}
        tables = cls(task, groups, limit, actions, measured, failures)
        tables.paper_basis = {int(t): float(c) for t, c in task.basis_paper}
        tables.compute()
        return tables

    def compute(self) -> None:
        """The curves, basis counts, allocations and robustness rows (the CSVs)."""
        task, keys, limit = self.task, [g.key for g in self.groups], self.limit
        curves: dict[tuple[str, str, int], list[dict[str, float]]] = {}
        final: dict[tuple[str, str], list[dict[str, float]]] = {}  # runs on a step budget end apart
        robust: dict[tuple[str, str, str], list[dict[str, float]]] = {}
        for g in self.groups:
            points = g.config.callbacks.evaluation.at_trials  # a run's end off them: in final only
            for run, basis in zip(g.runs, g.basis, strict=True):
                last = {}
                for r in run.evaluations():
                    m = task_metrics(task, r, limit) | {"n_basis": basis_at(basis, r["trials"], g.initial)}
                    if not points or r["trials"] in points:
                        curves.setdefault((g.key, r["rule"], r["trials"]), []).append(m)
                    last[r["rule"]] = m | {"trials": r["trials"]}  # evaluations() is in trial order
                for rule, m in last.items():
                    final.setdefault((g.key, rule), []).append(m)
                found = {
                    (r["condition"], r["rule"]): task_metrics(task, r, limit)
                    for r in read_csv(run.run_dir / "robustness.csv")
                }
                for (condition, rule), m in found.items():  # with the paired change from the nominal env
                    base = found.get(("nominal", rule), m)
                    delta = {f"delta_{k}": m[k] - base[k] for k in m}
                    robust.setdefault((g.key, condition, rule), []).append(m | delta)
            for trials in range(max(max(b, default=0) for b in g.basis) + 1) if g.initial is not None else ():
                values = [basis_at(b, trials, g.initial) for b in g.basis]
                extra = {"min": min(values), "max": max(values), "paper": self.paper_basis.get(trials)}
                row = stats_of([{"n_basis": v} for v in values], group=g.key, trials=trials)
                self.basis.append(row | extra)
            for run, policy in zip(g.runs, g.policies, strict=False):  # the final allocations, by centre
                mu, sd = policy.mu_np, np.sqrt(np.diagonal(policy.cov_np, axis1=1, axis2=2))
                greedy, seed = policy.q_values(mu).argmax(axis=1), run.status.get("seed")
                for rank, m in enumerate(np.lexsort(mu.T[::-1])):
                    row = {"group": g.key, "seed": seed, "n_basis": policy.n_basis, "rank": rank}
                    row["greedy_action"] = self.actions[int(greedy[m])]
                    for i in range(mu.shape[1]):
                        row |= {f"center_{i}": float(mu[m, i]), f"sigma_{i}": float(sd[m, i])}
                    self.allocation.append(row)
        ordered = sorted(curves.items(), key=lambda item: (keys.index(item[0][0]), *item[0][1:]))
        self.curves = [stats_of(v, group=g, rule=r, trials=t) for (g, r, t), v in ordered]
        self.final = [
            stats_of(v, group=g, rule=r)
            | {"trials_min": min(m["trials"] for m in v), "trials_max": max(m["trials"] for m in v)}
            for (g, r), v in sorted(final.items(), key=lambda item: (keys.index(item[0][0]), item[0][1]))
        ]
        self.robustness = [  # the groups in order, each as its robustness.csv
            stats_of(v, task=task.name, group=g, condition=c, rule=r, time_limit=limit)
            for (g, c, r), v in robust.items()
        ]

    def representative(self, g: PaperGroup) -> int:
        """A representative seed of a group: the most common final count; among those, the final
        headline metric (Boltzmann rule) closest to their median."""
        counts = [p.n_basis for p in g.policies]
        mode = max(set(counts), key=lambda v: (counts.count(v), -v))
        pool = [i for i, c in enumerate(counts) if c == mode]
        key = self.task.headline
        values = [[r for r in g.runs[i].evaluations() if r["rule"] == "stochastic"][-1][key] for i in pool]
        return pool[int(np.argmin(np.abs(np.array(values) - np.median(values))))]

    def series(self, g: PaperGroup, metric: str, scale: float, **where: Any) -> Series:
        """A group's curve against trials: of a metric by a rule (``where``), else of the basis count."""
        rows, marker = (self.curves, "o") if where else (self.basis, None)
        return rows_series(rows, g.key, metric, "trials", scale, g.label, g.color, marker, **where)

    def figures(self, out: Path) -> list[Path]:
        """``<task>_curves.png``, ``<task>_basis.png``, ``<task>_allocation.png``."""
        task, limit, panels = self.task, self.limit, []
        for metric, ylabel, scale in task.metrics:
            ref = self.scripted.get("nominal", {}).get(metric, math.nan) * scale
            refs = [(ref, "scripted policy (same placements)", "--")] if not math.isnan(ref) else []
            refs += [(limit, f"time limit ({limit})", ":")] if metric == "steps" else []
            ylim = (0.0, metric_range(metric, limit)[1] * scale)
            for rule in RULES:
                series = [self.series(g, metric, scale, rule=rule) for g in self.groups]
                xlabel = "trials (training episodes)"
                panels.append(Panel(RULE_TITLES[rule], xlabel, ylabel, series, refs, ylim))
        counts = [r["n_seeds"] for r in self.curves] or [0]  # fewer where runs ended before a point
        n = f"{max(counts)}" if min(counts) == max(counts) else f"{min(counts)}-{max(counts)}"
        title = f"{task.title}: mean over {n} seeds, 95% t-bands (clipped to the metric's range)"
        written = [plot_panels(panels, out / f"{task.name}_curves.png", title, 2)]
        series = [self.series(g, "n_basis", 1.0) for g in self.groups if g.initial is not None]
        if self.paper_basis:
            x, y = (np.array(v, float) for v in zip(*sorted(self.paper_basis.items()), strict=True))
            series.append(Series("paper, Fig. 2", x, y, np.full(len(x), np.nan), "black", "X"))
        refs = [(float(count), str(label), "--") for count, label in task.basis_refs]
        ylim = (0, max((g.initial or 0) for g in self.groups) * 1.05)
        what = "basis functions (training acts by the Boltzmann rule)"
        panel = Panel(what, "trials", "count", series, refs, ylim)
        title = f"{task.title}: mean, 95% CI over seeds"
        written.append(plot_panels([panel], out / f"{task.name}_basis.png", title))
        drawn = [g for g in self.groups if g.policies and g.config.callbacks.unification.enabled]
        if drawn:
            picks = [(g, self.representative(g)) for g in drawn]
            path = out / f"{task.name}_allocation.png"
            written.append(self.allocation_figure(picks, path, "a representative seed", len(picks)))
        for g in (g for g in drawn if g.key == task.every_seed):
            picks, path = [(g, i) for i in range(len(g.runs))], out / f"{task.name}_allocation_seeds.png"
            written.append(self.allocation_figure(picks, path, f"every seed of {g.label}", 2))
        return written

    def allocation_figure(self, picks: list[tuple[PaperGroup, int]], path: Path, what: str, n: int) -> Path:
        """The final allocations of (group, run index) pairs, ``n`` a row (:mod:`eqsb3.basis_figure`)."""
        from eqsb3.basis_figure import plot_basis_allocation

        task, one_d, nrows = self.task, len(self.task.axis_labels) == 1, math.ceil(len(picks) / n)
        size = (7.0 * n, (4.6 if one_d else 5.6) * nrows)
        fig, axes = pyplot().subplots(nrows, n, figsize=size, squeeze=False)
        for ax in axes.flat[len(picks) :]:
            ax.set_visible(False)
        for ax, (g, i) in zip(axes.flat, picks, strict=False):
            title = f"{g.label}, seed {g.runs[i].status.get('seed')}: {g.policies[i].n_basis} functions"
            plot_basis_allocation(g.policies[i], ax, title, self.actions, task.axis_labels)
            for edge in task.marks if one_d else ():
                ax.axvline(edge, color="black", ls="--", lw=0.8)
            if one_d and task.xlim:
                ax.set_xlim(*task.xlim)
        fig.suptitle(f"{task.title}: final allocation of {what} (colour: greedy action)")
        fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / size[1]) if nrows > 1 else None)  # room for the title
        return save(fig, path)

    def markdown(self) -> list[str]:
        """The task's part of ``tables.md``."""
        task, groups, limit = self.task, self.groups, self.limit
        nominal = self.scripted.get("nominal", {})
        scripted_text = ", ".join(
            f"{label} {fmt(nominal.get(m), 1, scale=s)}" for m, label, s in task.metrics
        )
        lines = [
            f"## {task.title}",
            "",
            f"Scripted policy (same protocol and placements): {scripted_text}.",
            "",
        ]
        names = [g.label for g in groups]

        def cells(rows: list[dict[str, Any]], metric: str, scale: float, **where: Any) -> list[str]:
            """A cell per group, with its number of seeds where some runs ended before this point and,
            in the final row, the trials the runs ended at where they differ."""
            bounds, out = metric_range(metric, limit), []
            for g in groups:
                row = pick(rows, group=g.key, **where) or {}
                n = f" (n={row['n_seeds']})" if row and row["n_seeds"] < len(g.runs) else ""
                if row.get("trials_min") != row.get("trials_max"):
                    n += f" ({row['trials_min']}-{row['trials_max']})"
                out.append(fmt_ci(row or None, metric, 1, scale, bounds) + n)
            return out

        for metric, label, scale in task.metrics:
            for rule in RULES:
                points = sorted({r["trials"] for r in self.curves if r["rule"] == rule})
                body = [[str(t), *cells(self.curves, metric, scale, rule=rule, trials=t)] for t in points]
                body.append(["final", *cells(self.final, metric, scale, rule=rule)])
                lines += [f"**{label}, {RULE_TITLES[rule]}**", "", *md_table(["trials", *names], body)]
        groups = [g for g in groups if g.initial is not None]
        paper = self.paper_basis
        body = [
            [str(t), fmt(paper.get(t)), *cells(self.basis, "n_basis", 1, trials=t)] for t in task.basis_points
        ]
        lines += ["**Basis functions after N trials** (mean [95% CI] over seeds)", ""]
        lines += md_table(["trials", "paper", *(g.label for g in groups)], body)
        for g in (g for g in groups if g.config.callbacks.unification.enabled):
            seeds = [run.status.get("seed") for run in g.runs]
            rows = [r for r in self.allocation if r["group"] == g.key]
            patterns = [tuple(r["greedy_action"] for r in rows if r["seed"] == s) for s in seeds]
            text = f"- {g.label}: final counts {sorted(len(p) for p in patterns)}"
            if task.pattern:
                four, found = ", ".join(task.pattern), patterns.count(tuple(task.pattern))
                text += f"; the paper's four ({four}) in {found} of {len(seeds)} seeds"
            if task.sides:
                (low, high), n = task.sides_counts, len(seeds)
                found = sum(runs_across(p, task.sides, task.sides_counts) for p in patterns)
                text += f"; {low}-{high} functions, one side to the other (Fig. 7), in {found} of {n} seeds"
            common_text = "; ".join(f"{', '.join(p)} ({n})" for p, n in Counter(patterns).most_common(3))
            lines.append(f"{text}; greedy actions by centre: {common_text}")
        groups, (metric, label, scale) = self.groups, task.metrics[0]
        conditions = list(dict.fromkeys(r["condition"] for r in self.robustness))
        for rule in RULES if conditions else ():
            body = []
            for c in conditions:
                row = [fmt(self.scripted.get(c, {}).get(metric), 1, scale=scale)]
                texts = cells(self.robustness, metric, scale, condition=c, rule=rule)
                for g, text in zip(groups, texts, strict=True):
                    d = pick(self.robustness, group=g.key, condition=c, rule=rule)
                    paired = d is not None and c != "nominal"
                    row.append(text + (f" (Δ {fmt(d[f'delta_{metric}'], 1, scale=scale)})" if paired else ""))  # type: ignore[index]
                body.append([c, *row])
            title = f"**Robustness: {label} of the final models, {RULE_TITLES[rule]}** (Δ: paired change)"
            lines += ["", title, "", *md_table(["condition", "scripted", *names], body)]
        return lines


def report_paper(folders: Sequence[str | Path], out: str | Path, info: dict[str, Any]) -> list[Path]:
    """The paper's tables, CSVs and PNGs from the sweep folders of ``paper_ball`` / ``paper_goalie``.

    :param folders: the sweep folders (one per task)
    :param out: the output folder (``results/paper``)
    :param info: the manifest (:func:`manifest`: command, commit, clean or not)
    :return: the files written
    :raises FileNotFoundError: when a folder has no completed run
    :raises ValueError: when a folder's sweep config has no ``report.paper``
    """
    out, read = Path(out), [PaperTables.read(folder) for folder in folders]  # all read before any write
    out.mkdir(parents=True, exist_ok=True)
    dirty = "**Made from a checkout with uncommitted changes: not a result.** " if info["dirty"] else ""
    head = f"{dirty}Generated by `{info['command']}` at commit `{info['commit']}` ({info['started']})"
    lines = [
        "# Reproduction of the paper: tables",
        "",
        f"{head}; `README.md` beside it says what is measured.",
        "",
    ]
    csvs: dict[str, list[dict[str, Any]]] = {}
    figures, robust, runs, scripted_rows, sweeps = [], [], [], [], []
    for folder, tables in zip(folders, read, strict=True):
        task, failures = tables.task, tables.failures
        names = ("curves", "final", "basis", "allocation")
        csvs |= {f"{task.name}_{name}": getattr(tables, name) for name in names}
        figures += tables.figures(out)
        lines += [*tables.markdown(), *([f"Cells that did not complete: {failures}", ""] if failures else [])]
        robust += tables.robustness
        scripted_rows += [{"task": task.name, "condition": c, **m} for c, m in tables.scripted.items()]
        for g in tables.groups:
            for run, basis in zip(g.runs, g.basis, strict=True):
                row = {"task": task.name, "group": g.key, **{k: run.status.get(k) for k in RUN_KEYS}}
                row |= {"final_n_basis": basis[max(basis)] if basis else None}
                rel = os.path.relpath(run.run_dir, out)
                runs.append(row | {"wall_time_s": run.status.get("wall_time_s"), "run_dir": rel})
        seeds = sorted({run.status.get("seed") for g in tables.groups for run in g.runs})
        sweeps.append({"folder": str(folder), "task": task.name, "seeds": seeds, "failed": failures})
    csvs |= {"robustness": robust, "scripted": scripted_rows, "runs": runs}
    for name, rows in csvs.items():
        write_csv(out / f"{name}.csv", rows)
    figures.append(plot_robustness(read, out / "robustness.png"))
    write_text_atomic(out / "tables.md", "\n".join(lines) + "\n")
    write_json_atomic(out / "manifest.json", {**info, "sweeps": sweeps})
    return [*(out / f"{name}.csv" for name in csvs), *figures, out / "tables.md", out / "manifest.json"]


def plot_robustness(read: list[PaperTables], path: Path) -> Path:
    """Bars of each task's headline metric per condition and group, one panel per rule, with
    95% whiskers clipped to the metric's range."""
    read = [t for t in read if t.robustness]
    n = max(1, len(read))
    fig, axes = pyplot().subplots(n, 2, figsize=(14, 4.2 * n), squeeze=False)
    for ax_row, tables in zip(axes, read, strict=False):
        task, sel, by_key = tables.task, tables.robustness, {g.key: g for g in tables.groups}
        (metric, ylabel, scale), (low, high) = task.metrics[0], metric_range(task.metrics[0][0], tables.limit)
        conditions, groups = (list(dict.fromkeys(r[k] for r in sel)) for k in ("condition", "group"))
        width = 0.8 / len(groups)  # of a bar: the groups side by side fill 0.8 of a condition
        for ax, rule in zip(ax_row, RULES, strict=True):
            for k, g in enumerate(groups):
                pts = [(c, pick(sel, group=g, condition=cn, rule=rule)) for c, cn in enumerate(conditions)]
                pts = [(c - 0.4 + width * (k + 0.5), r) for c, r in pts if r is not None]
                y = np.array([r[metric] for _, r in pts])
                lo, hi = (
                    np.clip([r[f"{metric}_ci_{s}"] for _, r in pts], low, high) for s in ("low", "high")
                )
                err, x = np.clip([y - lo, hi - y], 0, None) * scale, [x for x, _ in pts]
                ax.bar(x, y * scale, width, yerr=err, color=by_key[g].color, label=by_key[g].label)
            ax.set_xticks(range(len(conditions)), conditions, fontsize=8, rotation=15)
            ax.set(ylabel=ylabel, title=f"{task.title}: {RULE_TITLES[rule]}")
            ax.grid(axis="y", alpha=0.3)
        ax_row[-1].legend(fontsize=8)
    fig.suptitle("Robustness: the final models in envs they were not trained in (whiskers: 95% t-interval)")
    fig.tight_layout()
    return save(fig, path)
