"""``python -m eqsb3.sweep``: many ordinary trainer runs (configs x envs x grids x seeds), local or on Ray.

::

    python -m eqsb3.sweep --config configs/compare_ball.yaml              # a process pool, one run per core
    python -m eqsb3.sweep --config compare_ball --backend ray --address auto   # join an existing cluster
    python -m eqsb3.sweep --config compare_ball --seed 0 1 --set budget.n_episodes=20 --dry-run
    python -m eqsb3.sweep --config paper_ball paper_goalie --log-dir results/paper/runs   # the paper

A *cell* is one base config with one combination of env and grid values, run for one seed:
an ordinary :func:`eqsb3.train.run` in ``<log-dir>/<sweep>/<group>/``. The keys:
``configs/README.md``; the folder, resume, failures (exit 1), Ctrl-C (130): README, "A comparison
sweep on a laptop"; one sweep at a time holds a folder (a lock). Several sweeps run one after
another; when every one has ``report.paper``, :func:`eqsb3.paper_report.report_paper` follows
(into ``report.out``; refused on a checkout with uncommitted changes unless ``--force``).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import copy
import dataclasses
import hashlib
import itertools
import json
import re
import signal
import socket
import sys
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

import filelock
import yaml

from eqsb3 import schema
from eqsb3.backends import Job, Outcome, add_backend_options, check_backend, run_jobs
from eqsb3.config import check_config, find_config, from_dict
from eqsb3.evaluation import RULES
from eqsb3.io import handling_sigint, write_csv, write_json_atomic, write_text_atomic
from eqsb3.paper_report import report_paper
from eqsb3.report import ReportConfig, final_metrics, git_state, manifest, read_json, report_after
from eqsb3.schema import ConfigError, cli_error
from eqsb3.train import run

PROG = "eqsb3.sweep"
EXIT_FAILED_CELLS, EXIT_INTERRUPTED = 1, schema.EXIT_INTERRUPTED
METRIC_FIELDS = tuple(final_metrics({}))  # a summary row's metrics, from a run's status.json
CELL_FIELDS = ("cell", "group", "label", "config", "overrides", "seed", "algo", "env", "status", "skipped")
SUMMARY_FIELDS: tuple[str, ...] = (*CELL_FIELDS, "run_dir", *METRIC_FIELDS, "host", "error")
# Keys a training config has and a sweep config has not: a training config passed as a sweep.
TRAINING_KEYS = ("env", "algo", "budget", "callbacks", "logging", "resume")


# ----------------------------------------------------------------------------- schema
@dataclass
class SweepEntry:  # one base training config of a sweep
    config: str = ""
    label: str | None = None
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)


@dataclass
class EnvChoice:  # one value of the env axis
    id: str | None = None
    kwargs: dict[str, Any] = field(default_factory=dict)
    label: str | None = None


@dataclass
class SweepConfig:  # a whole sweep config (its keys: configs/README.md)
    name: str | None = None
    configs: list[SweepEntry] = field(default_factory=list)
    seeds: list[int] = field(default_factory=lambda: [0])
    envs: list[EnvChoice] | None = None
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)
    overrides: list[str] = field(default_factory=list)
    plot: bool = True
    report: ReportConfig = field(default_factory=ReportConfig)


@dataclass
class Cell:  # one trainer run of a sweep
    key: str
    group: str
    label: str
    source: str
    overrides: list[str]
    seed: int
    config: dict[str, Any]


@dataclass
class SweepPlan:
    """A validated sweep: its name (folder), config, cells (by group, then seed) and file."""

    name: str
    spec: SweepConfig
    cells: list[Cell]
    source: Path | None = None


@dataclass
class SweepResult:
    """What a sweep left behind: its folder, one summary row per cell, whether Ctrl-C stopped it."""

    sweep_dir: Path
    records: list[dict[str, Any]]
    interrupted: bool = False

    def count(self, status: str) -> int:
        """Number of cells with this status (``completed``, ``failed``, ``interrupted``, ``cancelled``)."""
        return sum(1 for r in self.records if r["status"] == status)

    @property
    def exit_status(self) -> int:
        """0 when every cell completed, 130 after Ctrl-C, 1 when some cell failed."""
        if self.interrupted:
            return EXIT_INTERRUPTED
        return 0 if all(r["status"] == "completed" for r in self.records) else EXIT_FAILED_CELLS


# ----------------------------------------------------------------------------- loading
def mapping_overrides(mapping: dict[str, Any], where: str) -> list[str]:
    """``KEY=VALUE`` strings of a ``set`` mapping; :class:`ConfigError` on a bad key or value."""
    for key in mapping:
        if not key or any(not p for p in key.split(".")):
            raise ConfigError(f"{where}.{key}", "expected a dotted key such as budget.n_episodes")
    return [schema.format_override(key, value) for key, value in mapping.items()]


def check_grid(grid: dict[str, Any], where: str) -> None:
    """Check that a grid's values are non-empty lists of distinct values (else :class:`ConfigError`)."""
    mapping_overrides(dict.fromkeys(grid), where)
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            found = schema.describe_value(values)
            raise ConfigError(f"{where}.{key}", f"expected a non-empty list of values, found {found}")
        if len({schema.format_override(key, v) for v in values}) != len(values):
            raise ConfigError(f"{where}.{key}", f"expected distinct values, found {values!r}")


def sweep_from_dict(data: dict[str, Any], name: str | None = None, source: Path | None = None) -> SweepPlan:
    """Build and validate a sweep from plain data (what a sweep YAML file holds): its structure here, its
    cells in :func:`plan_sweep` (:class:`ConfigError` on the first problem)."""
    if not isinstance(data, dict):
        raise ConfigError("config", f"expected a mapping, found {schema.describe_value(data)}")
    training = [k for k in TRAINING_KEYS if k in data]
    if training and "configs" not in data:
        raise ConfigError(
            training[0],
            "unknown key of a sweep config; this looks like a training config: run it with "
            "python -m eqsb3.train, or list it under configs:",
        )
    data = copy.deepcopy(data)
    for key, short in (("configs", "config"), ("envs", "id")):
        if isinstance(data.get(key), list):
            data[key] = [{short: c} if isinstance(c, str) else c for c in data[key]]
    spec = schema.build(SweepConfig, data)
    spec.name = spec.name if spec.name is not None else name or "sweep"
    schema.check_folder_name("name", spec.name)
    if not spec.configs:
        message = "expected a non-empty list of training configs (names or paths), found none"
        raise ConfigError("configs", message)
    for i, entry in enumerate(spec.configs):
        if not entry.config:
            raise ConfigError(f"configs[{i}].config", "expected a config name or path, found none")
        if entry.label is not None:  # a group folder's name, or its first part
            schema.check_folder_name(f"configs[{i}].label", entry.label)
        check_grid(entry.grid, f"configs[{i}].grid")
    schema.check_seeds("seeds", spec.seeds)
    if spec.envs is not None and not spec.envs:
        raise ConfigError("envs", "expected a non-empty list or null, found []")
    for i, env in enumerate(spec.envs or []):
        if env.id is None and not env.kwargs:
            raise ConfigError(f"envs[{i}]", "expected an id and/or kwargs, found neither")
        if env.label is not None:
            schema.check_folder_name(f"envs[{i}].label", env.label)
        mapping_overrides({f"env.kwargs.{k}": v for k, v in env.kwargs.items()}, f"envs[{i}]")
    check_grid(spec.grid, "grid")
    return plan_sweep(spec, source=source)


def resolve_config(text: str, key: str, base_dir: Path | None = None) -> Path:
    """The YAML file a config key names (a path from the cwd, else from ``base_dir``, or a shipped name)."""
    if not Path(text).is_file() and base_dir is not None and (base_dir / text).is_file():
        return (base_dir / text).resolve()
    try:
        return find_config(text).resolve()
    except ConfigError as exc:
        raise ConfigError(key, exc.message) from None


def short_text(value: Any) -> str:
    """A value as a folder-name fragment."""
    text = value if isinstance(value, str) else yaml.safe_dump(value, default_flow_style=True, width=10**9)
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", str(text).removesuffix("\n...\n").strip()).strip("_") or "_"


def env_label(env: EnvChoice) -> str:
    """An env choice's part of the group names."""
    if env.label is not None:
        return env.label
    parts = [short_text(env.id.rsplit("/", 1)[-1].rsplit(":", 1)[-1])] if env.id is not None else []
    return ",".join(parts + [f"{k}={short_text(v)}" for k, v in env.kwargs.items()])


def plan_sweep(spec: SweepConfig, source: Path | None = None) -> SweepPlan:
    """Expand a sweep config into its cells, each validated like the trainer does (:class:`ConfigError`)."""
    common = mapping_overrides(spec.set, "set")
    envs = spec.envs or [EnvChoice()]  # no env axis: one choice that changes nothing
    # A grid key is part of the group names where it takes more than one value (by its last
    # part, unless that is ambiguous).
    values_of: dict[str, set[str]] = collections.defaultdict(set)
    for entry in spec.configs:
        for key, values in {**spec.grid, **entry.grid}.items():
            values_of[key] |= {schema.format_override(key, v) for v in values}
    varying = [k for k in values_of if len(values_of[k]) > 1]
    last = collections.Counter(k.rsplit(".", 1)[-1] for k in varying)
    short_names = {k: k.rsplit(".", 1)[-1] if last[k.rsplit(".", 1)[-1]] == 1 else k for k in varying}
    groups: list[tuple[Any, ...]] = []  # (name, identity, entry index, entry, label, data, overrides)
    for i, entry in enumerate(spec.configs):
        path = resolve_config(entry.config, f"configs[{i}].config", source.parent if source else None)
        data = schema.read_yaml(path, key=f"configs[{i}].config")
        try:
            own_name = from_dict(copy.deepcopy(data), name=path.stem).name
        except ConfigError as exc:
            raise ConfigError(exc.key, f"{exc.message} [in {entry.config}]") from None
        entry_set, grid = mapping_overrides(entry.set, f"configs[{i}].set"), {**spec.grid, **entry.grid}
        label = entry.label or own_name or path.stem
        for env in envs:
            env_set = [schema.format_override("env.id", env.id)] if env.id is not None else []
            env_set += [schema.format_override(f"env.kwargs.{k}", v) for k, v in env.kwargs.items()]
            env_part = [env_label(env)] if len(envs) > 1 else []
            for values in itertools.product(*grid.values()):
                pairs = list(zip(grid, values, strict=True))
                grid_set = [schema.format_override(k, v) for k, v in pairs]
                shown = [f"{short_names[k]}={short_text(v)}" for k, v in pairs if k in short_names]
                identity = json.dumps([entry.config, entry_set, env_set, grid_set])
                name = ",".join([label, *env_part, *shown])
                groups.append((name, identity, i, entry, label, data, [*entry_set, *env_set, *grid_set]))
    identities = collections.Counter(name for name, _ in {g[:2] for g in groups})  # of each group name
    cells: list[Cell] = []
    seen: dict[str, int] = {}
    for name, identity, index, entry, label, data, varied in groups:
        if identities[name] > 1 or len(name) > 120:  # a short hash keeps group names apart
            name = f"{name[:100]},{hashlib.sha1(identity.encode()).hexdigest()[:8]}"
        if name in seen:
            message = f"expected distinct cells, found {name!r} twice (configs[{seen[name]}] is the same)"
            raise ConfigError(f"configs[{index}]", message)
        seen[name] = index
        overrides = [*common, *varied, *spec.overrides, "logging.progress_bar=false"]
        for seed in spec.seeds:
            key = f"{name}/seed{seed}"
            try:
                cell_data = schema.apply_overrides(data, overrides) | {"name": name, "seeds": [seed]}
                config = from_dict(cell_data, name=name)
                if config.resume is not None:
                    config.resume = str(Path(config.resume).resolve())
                check_config(config)
            except ConfigError as exc:
                raise ConfigError(exc.key, f"{exc.message} [cell {key}]") from None
            cells.append(Cell(key, name, label, entry.config, varied, seed, dataclasses.asdict(config)))
    envs = sorted({c.config["env"]["id"] for c in cells})
    for env in spec.report.thresholds:
        if env not in envs:
            expected = f"expected the env id of a cell ({', '.join(envs)})"
            raise ConfigError(f"report.thresholds.{env}", f"{expected}, found another")
    return SweepPlan(name=str(spec.name), spec=spec, cells=cells, source=source)


def read_tool_config(
    path_or_name: str, overrides: Sequence[str] = (), **replaced: Any
) -> tuple[Path, dict[str, Any]]:
    """A sweep or tune config's file (a path or a shipped name) and data, with ``--set`` overrides
    after its ``overrides`` (a value that is no list is left to the schema to report) and the
    ``replaced`` keys that are not None (``--seed``, ``--name``, ...)."""
    path = find_config(path_or_name).resolve()
    data = schema.read_yaml(path) | {k: v for k, v in replaced.items() if v is not None}
    if overrides and isinstance(existing := data.get("overrides") or [], list):
        data["overrides"] = [*existing, *overrides]
    return path, data


def load_sweep(
    path_or_name: str,
    overrides: Sequence[str] = (),
    seeds: Sequence[int] | None = None,
    name: str | None = None,
) -> SweepPlan:
    """Load and validate a sweep config file (a path or a shipped name such as ``compare_ball``).

    :param overrides: ``--set`` overrides of every cell
    :param seeds: replaces ``seeds`` (``--seed``)
    :param name: replaces ``name``
    """
    path, data = read_tool_config(
        path_or_name, overrides, seeds=None if seeds is None else list(seeds), name=name
    )
    return sweep_from_dict(data, path.stem, source=path)


# ----------------------------------------------------------------------------- one cell
def run_dirs_of(log_dir: Path, group: str, seed: int) -> list[Path]:
    """The run folders of a group and seed, oldest first (by the trainer's timestamp, then its suffix)."""
    found = []
    for p in (log_dir / group).iterdir() if (log_dir / group).is_dir() else ():
        match = re.fullmatch(rf"[^/]+_seed{seed}_(\d{{8}}-\d{{6}})(?:-(\d+))?", p.name)
        if match and p.is_dir():
            found.append(((match.group(1), int(match.group(2) or 0)), p))
    return [p for _, p in sorted(found)]


def record_from_run(run_dir: Path) -> dict[str, Any]:
    """The metrics columns of a summary row, from a run folder's ``status.json``."""
    status = read_json(run_dir / "status.json") or {}
    return final_metrics(status) | {"status": status.get("status", "failed"), "run_dir": str(run_dir)}


def run_cell(config_data: dict[str, Any], seed: int, log_dir: str) -> dict[str, Any]:
    """Run one cell: an ordinary trainer run of a resolved config, in a worker process."""
    log_path, host, group = Path(log_dir), socket.gethostname(), config_data.get("name") or "?"
    before = set(run_dirs_of(log_path, group, seed))
    try:
        result = run(check_config(from_dict(copy.deepcopy(config_data))), seed, log_path)
    except Exception as exc:
        new = [d for d in run_dirs_of(log_path, group, seed) if d not in before]
        record = record_from_run(new[-1]) if new else {"run_dir": None}
        record |= {"status": "failed", "host": host, "error": schema.one_line(exc)}
        return record | {"traceback": traceback.format_exc()}
    record = record_from_run(result.run_dir) | {"status": result.status, "host": host}
    return record | ({"error": "interrupted"} if result.status == "interrupted" else {})


# ----------------------------------------------------------------------------- the sweep
def find_completed(sweep_dir: Path, cell: Cell) -> Path | None:
    """The newest completed run of the cell already in the sweep folder, for resume."""
    for run_dir in reversed(run_dirs_of(sweep_dir, cell.group, cell.seed)):
        status = read_json(run_dir / "status.json")
        if not status or status.get("status") != "completed" or status.get("seed") != cell.seed:
            continue
        with contextlib.suppress(ConfigError):
            if dataclasses.asdict(from_dict(schema.read_yaml(run_dir / "config.yaml"))) == cell.config:
                return run_dir
    return None


def relative_rows(records: Sequence[dict[str, Any]], sweep_dir: Path) -> list[dict[str, Any]]:
    """Summary rows with ``run_dir`` relative to the sweep folder (where it is inside it)."""
    rows = []
    for record in records:
        run_dir = record.get("run_dir")
        with contextlib.suppress(ValueError, TypeError):
            run_dir = str(Path(run_dir).resolve().relative_to(sweep_dir.resolve()))  # type: ignore[arg-type]
        rows.append({**record, "run_dir": run_dir})
    return rows


def write_summary(
    sweep_dir: Path, plan: SweepPlan, records: Sequence[dict[str, Any]], info: dict[str, Any]
) -> None:
    """Write ``sweep_summary.csv`` and ``sweep_summary.json`` (atomically)."""
    rows = relative_rows(records, sweep_dir)
    overrides = [r | {"overrides": "; ".join(r["overrides"])} for r in rows]
    write_csv(sweep_dir / "sweep_summary.csv", overrides, SUMMARY_FIELDS)
    counts = dict(collections.Counter(r["status"] for r in records))
    source = str(plan.source) if plan.source is not None else None
    summary = {"sweep": plan.name, "source": source, **info, "counts": counts, "cells": rows}
    write_json_atomic(sweep_dir / "sweep_summary.json", summary)


@contextlib.contextmanager
def sweep_lock(sweep_dir: Path) -> Iterator[None]:
    """Hold ``<sweep>/.sweep.lock`` (a :class:`filelock.FileLock`, an ``flock`` released even if the
    process dies): two sweeps never run into one folder (:class:`ConfigError` on ``--log-dir``)."""
    lock = filelock.FileLock(sweep_dir / ".sweep.lock", timeout=0)
    try:
        with lock:  # released on leaving the block, whatever ends it
            yield
    except filelock.Timeout:  # raised on entering: another sweep holds it
        message = f"expected no other sweep running in {sweep_dir}, found one (it holds {lock.lock_file})"
        raise ConfigError("--log-dir", message) from None


def run_sweep(
    plan: SweepPlan,
    log_dir: str | Path = "runs",
    backend: Literal["local", "ray"] = "local",
    address: str | None = None,
    max_concurrent: int | None = None,
    plot: bool | None = None,
    quiet: bool = False,
) -> SweepResult:
    """Run every cell of a sweep not yet completed, and write the summary (and the report).

    :param plan: a validated sweep (:func:`load_sweep`)
    :param log_dir: the log dir; the sweep folder is ``<log_dir>/<plan.name>``
    :param backend: ``local`` (worker processes) or ``ray``
    :param address: with ``ray``: the cluster to join (``None``: a new local instance)
    :param max_concurrent: cells running at once (default: the cores; on a cluster, no limit)
    :param plot: write the report of :mod:`eqsb3.report` (``None``: the sweep's ``plot``)
    :param quiet: print nothing but errors
    """
    check_backend(backend, address, max_concurrent)
    sweep_dir = (Path(log_dir) / plan.name).resolve()
    sweep_dir.mkdir(parents=True, exist_ok=True)
    with sweep_lock(sweep_dir):
        plot = plan.spec.plot if plot is None else plot
        return locked_sweep(plan, sweep_dir, backend, address, max_concurrent, quiet, plot)


def locked_sweep(
    plan: SweepPlan,
    sweep_dir: Path,
    backend: str,
    address: str | None,
    max_concurrent: int | None,
    quiet: bool,
    plot: bool,
) -> SweepResult:
    """The body of :func:`run_sweep`, in a locked sweep folder."""
    again = f"python -m {PROG} --config {sweep_dir / 'sweep.yaml'} --log-dir {sweep_dir.parent}"
    header = f"The sweep as run; repeat (or resume) it with\n{again}"
    write_text_atomic(sweep_dir / "sweep.yaml", schema.dump_yaml(spec_data(plan), header))

    def say(text: str) -> None:
        if not quiet:
            print(f"{PROG}: {text}", flush=True)

    records: list[dict[str, Any]] = []
    todo: list[Cell] = []
    for cell in plan.cells:
        algo, env = cell.config["algo"]["name"], cell.config["env"]["id"]
        record = dict.fromkeys(SUMMARY_FIELDS) | {"traceback": None, "skipped": False, "status": "pending"}
        record |= {"cell": cell.key, "group": cell.group, "label": cell.label, "config": cell.source}
        record |= {"seed": cell.seed, "overrides": list(cell.overrides), "algo": algo, "env": env}
        done = find_completed(sweep_dir, cell)
        todo += [cell] if done is None else []
        records.append(record | (record_from_run(done) | {"skipped": True} if done is not None else {}))
    started = time.time()  # the provenance: how to run it again, the commit, clean or not, versions
    info = manifest(again, started, backend=backend, address=address, finished=None)
    write_summary(sweep_dir, plan, records, info)
    n_skip = len(plan.cells) - len(todo)
    say(f"{plan.name}: {len(records)} cells, {n_skip} done, {len(todo)} to run on {backend} -> {sweep_dir}")
    index = {cell.key: i for i, cell in enumerate(plan.cells)}
    todo.sort(key=lambda c: (plan.spec.seeds.index(c.seed), index[c.key]))  # every group's first seed early
    finished = 0

    def on_done(job: Job, outcome: Outcome) -> None:
        nonlocal finished
        record, cell = records[index[job.key]], plan.cells[index[job.key]]
        if outcome.status == "ok":
            record.update(outcome.value)
        else:
            record.update(status=outcome.status, error=outcome.error, traceback=outcome.traceback)
            runs = run_dirs_of(sweep_dir, cell.group, cell.seed)
            if runs and runs[-1].stat().st_mtime >= started:  # the run folder it left
                record.update({k: v for k, v in record_from_run(runs[-1]).items() if k != "status"})
        finished += 1
        steps = {r: record.get(f"{r}_mean_steps_to_goal") for r in RULES}
        metrics = ", ".join(f"{r} {v:.1f}" for r, v in steps.items() if v is not None)
        goal = any(record.get(f"{r}_success_rate") is not None for r in RULES)  # else: no goal
        detail = f" ({metrics} steps {'to the goal' if goal else 'an episode'})" * bool(metrics)
        detail = f": {record['error']}" if record.get("error") else detail
        say(f"[{finished}/{len(todo)}] {job.key} {record['status']}{detail}")
        write_summary(sweep_dir, plan, records, info)

    jobs = (Job(c.key, run_cell, (c.config, c.seed, str(sweep_dir))) for c in todo)
    interrupted = bool(todo) and run_jobs(jobs, on_done, backend, address, max_concurrent)
    for record in records:
        if record["status"] == "pending":  # never started (Ctrl-C)
            record.update(status="cancelled", error="cancelled")
    mark_dead_attempts(sweep_dir, plan.cells, started)
    info["finished"] = datetime.now().isoformat(timespec="seconds")
    info["wall_time_s"] = round(time.time() - started, 3)
    write_summary(sweep_dir, plan, records, info)
    counts = collections.Counter(r["status"] for r in records)
    parts = [f"{counts[s]} {s}" for s in ("completed", "failed", "interrupted", "cancelled") if counts.get(s)]
    say(f"{plan.name}: {', '.join(parts)} ({n_skip} skipped) -> {sweep_dir / 'sweep_summary.csv'}")
    for record in (r for r in records if r["status"] == "failed"):
        say(f"  failed: {record['cell']}: {record['error']}")
    if plot and counts.get("completed"):
        report_after(sweep_dir, PROG, say)
    return SweepResult(sweep_dir, relative_rows(records, sweep_dir), interrupted)


def mark_dead_attempts(sweep_dir: Path, cells: Sequence[Cell], since: float) -> None:
    """Mark ``failed`` the run folders of this sweep still ``running`` once every worker is done:
    their worker died (killed, out of memory), and the trainer had no chance to say so."""
    for cell in cells:
        for run_dir in run_dirs_of(sweep_dir, cell.group, cell.seed):
            status = read_json(run_dir / "status.json")
            if status is None or status.get("status") != "running" or run_dir.stat().st_ctime < since - 1:
                continue
            status.update(status="failed", error=f"its worker process died ({PROG} found it still running)")
            with contextlib.suppress(OSError):
                write_json_atomic(run_dir / "status.json", status)


def spec_data(plan: SweepPlan) -> dict[str, Any]:
    """The sweep config as plain data, with file paths made absolute (so sweep.yaml runs from anywhere)."""
    data = dataclasses.asdict(plan.spec)
    base = plan.source.parent if plan.source is not None else None
    for entry in data["configs"]:  # a file (from the cwd, else beside the sweep file); a shipped name stays
        if Path(entry["config"]).is_file() or (base is not None and (base / entry["config"]).is_file()):
            entry["config"] = str(resolve_config(entry["config"], "configs", base))
    return data


# ----------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.sweep``."""
    parser = argparse.ArgumentParser(
        description="Run sweeps of ordinary trainer runs (configs x envs x grids x seeds), one after "
        "another, in local worker processes or on Ray.",
        prog=PROG,
        epilog="Shipped sweeps: compare_ball (EQ vs Q-learning vs DQN, 5 seeds), compare_classic, "
        "paper_ball, paper_goalie, screen_self_org. When every sweep has report.paper (paper_ball "
        "paper_goalie), the report at the end is the paper's (python -m eqsb3.report --paper).",
    )
    add_backend_options(parser, ("local", "ray"), "cells", "sweep", nargs="+")
    add = parser.add_argument
    add("--no-plot", action="store_true", help="do not write the report at the end")
    add("--dry-run", action="store_true", help="list the cells and what resume would skip")
    add("--report-out", metavar="DIR", help="the paper report's folder (default: the sweeps' report.out)")
    add("--force", action="store_true", help="the paper report from a checkout with uncommitted changes")
    return parser


def paper_out(plans: Sequence[SweepPlan], args: argparse.Namespace) -> Path | None:
    """Where the paper report of these sweeps goes when every one has ``report.paper`` (else ``None``):
    ``--report-out``, else the first sweep's ``report.out``, else ``--log-dir``. A checkout with
    uncommitted changes is refused (:class:`ConfigError`) unless ``--force``: it would not be a result."""
    if args.no_plot or not all(p.spec.report.paper for p in plans):
        if args.report_out is not None:
            found = "--no-plot" if args.no_plot else "a sweep without it"
            raise ConfigError("--report-out", f"expected sweeps that all have report.paper, found {found}")
        return None
    commit, dirty = git_state()
    if dirty and not args.force:
        message = f"expected a clean checkout for the paper report, found uncommitted changes (at {commit})"
        raise ConfigError("--force", f"{message}: commit them, or pass --force (the manifest says dirty)")
    return Path(args.report_out or plans[0].spec.report.out or args.log_dir)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.sweep``."""
    args = build_parser().parse_args(argv)
    started, status = time.time(), 0
    done: list[SweepResult] = []
    try:  # SIGTERM (a scheduler, timeout) stops it like Ctrl-C
        with handling_sigint(signal.default_int_handler, signal.SIGTERM):
            check_backend(args.backend, args.address, args.max_concurrent)  # before --dry-run too
            if args.name is not None and len(args.config) > 1:
                raise ConfigError("--name", f"expected one --config with it, found {len(args.config)}")
            plans = [load_sweep(c, overrides=args.set, seeds=args.seed, name=args.name) for c in args.config]
            for plan in plans if args.dry_run else []:
                for cell in plan.cells:
                    found = find_completed(Path(args.log_dir) / plan.name, cell)
                    state = f"done: {found}" if found is not None else "to run"
                    algo, overrides = cell.config["algo"]["name"], "; ".join(cell.overrides) or "-"
                    key = f"{plan.name}/{cell.key}" if len(plans) > 1 else cell.key
                    print(f"{key}\t{algo}\t{overrides}\t{state}")
            if args.dry_run:
                return 0
            out, plot = paper_out(plans, args), False if args.no_plot else None
            for plan in plans:
                result = run_sweep(plan, args.log_dir, args.backend, args.address, args.max_concurrent, plot)
                done.append(result)
                status = max(status, result.exit_status)
                if result.interrupted:
                    print(f"{PROG}: interrupted", file=sys.stderr)
                    return status
            if out is not None:
                command = " ".join(["python -m eqsb3.sweep", *(sys.argv[1:] if argv is None else argv)])
                info = manifest(command, started, backend=args.backend, overrides=args.set, forced=args.force)
                try:
                    written = report_paper([result.sweep_dir for result in done], out, info)
                except (FileNotFoundError, ValueError) as exc:  # its runs are done: exit 1
                    print(f"{PROG}: error: the paper report: {schema.one_line(exc)}", file=sys.stderr)
                    return max(status, EXIT_FAILED_CELLS)
                print(f"{PROG}: the paper report: {len(written)} files -> {out}")
    except (ConfigError, KeyboardInterrupt) as exc:
        return cli_error(PROG, exc)
    return status


if __name__ == "__main__":
    schema.run_cli(main)
