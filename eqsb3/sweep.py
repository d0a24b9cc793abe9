"""``python -m eqsb3.sweep``: many ordinary trainer runs (configs x envs x grids x seeds), local or on Ray.

::

    python -m eqsb3.sweep --config configs/compare_ball.yaml              # a process pool, one run per core
    python -m eqsb3.sweep --config compare_ball --backend ray             # a local Ray instance
    python -m eqsb3.sweep --config compare_ball --backend ray --address auto   # join an existing cluster
    python -m eqsb3.sweep --config compare_ball --seed 0 1 --set budget.n_episodes=20 --dry-run

A sweep config is a YAML mapping (every key but ``configs`` is optional)::

    name: null            # the sweep folder under --log-dir; null: the sweep file's stem
    configs:              # base training configs: shipped names or paths (relative paths are
      - ball_eq           #   tried from the working directory, then from the sweep file's folder)
      - config: ball_dqn  # or a mapping:
        label: dqn        #   the cell group's name (default: the config's own name)
        set: {algo.kwargs.learning_rate: 0.0005}           # overrides of this config only
        grid: {algo.kwargs.batch_size: [32, 64]}           # a grid of this config only
    seeds: [0, 1, 2]      # every cell is run once per seed
    envs: null            # optional env axis: ids or {id, kwargs, label}; each sets env.id and env.kwargs.*
    set: {}               # overrides of every cell (dotted keys, as the trainer's --set)
    grid: {}              # dotted key -> list of values; the cells are the Cartesian product
    overrides: []         # KEY=VALUE strings applied to every cell last (--set appends here)
    plot: true            # draw learning curves and the final-metrics table at the end

A *cell* is one base config with one combination of env and grid values, run for one seed:
an ordinary :func:`eqsb3.train.run` in its own run folder, so a sweep's output opens in
TensorBoard like single runs do (``tensorboard --logdir runs/<sweep>``)::

    <log-dir>/<sweep name>/
        sweep.yaml                  the sweep config as run (with --set / --seed folded in)
        sweep_summary.csv / .json   one row per cell: status, run folder, final metrics, error
        <group>/<algo>_seed<N>_<timestamp>/   the trainer's run folders (config.yaml, status.json, ...)
        learning_curves.png, final_metrics.md / .csv   from :mod:`eqsb3.plot`

The *group* of a cell is the config's label followed by the values that vary across the
sweep (``ball_eq,threshold=0.1``; a short hash is added if two groups would share a name),
and is the trainer's ``name`` of the run, so the group is the folder. A cell's identity is
its group and seed (``ball_eq,threshold=0.1/seed2``), both derived from the sweep config
alone. Overrides apply in this order: the base file, the sweep's ``set``, the entry's
``set``, the env, the grid values, ``overrides`` (and ``--set``); ``logging.progress_bar``
is always off in cells.

**Resume.** Re-running a sweep into the same folder skips every cell that already has a
completed run (``status.json`` says ``completed``) with exactly the cell's resolved
config; the others (failed, interrupted, killed, never started, or changed) run again in
new run folders. **Failures** stay in their cell: an exception, even a worker process
killed by the OS, is recorded in the summary (``status`` ``failed`` and a one-line
``error``; the JSON adds the traceback), and the other cells finish (a worker that dies
takes its pool down: the cells that were running in it run again, each alone, and only
the one whose worker dies again is failed). Ctrl-C (or SIGTERM) lets the running cells
save their models (``interrupted``), records the rest as ``cancelled``, and exits with
status 130. One sweep at a time runs in a folder (``.sweep.lock``). ``--dry-run`` lists
the cells and which ones resume would skip.

**Backends.** ``local`` (the default) is a :class:`concurrent.futures.ProcessPoolExecutor`
of ``--max-concurrent`` workers (default: the cores), started with ``forkserver`` where it
exists (else ``spawn``), one torch thread each. ``ray`` submits each cell as a Ray task
(one CPU) to a new local Ray instance, or with ``--address`` to an existing cluster
(``auto``, ``HOST:PORT`` or ``ray://HOST:10001``); the nodes need eqsb3 installed, and the
log dir must be a path every node can write to (a shared file system), because each
trainer run writes its folder where it runs.

Config errors are reported before anything runs, as one line on stderr naming the key
(``eqsb3.sweep: error: <key>: ...``), with exit status 2 and no folder created. The exit
status is 0 when every cell completed, 1 when some failed, 130 after Ctrl-C.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import contextlib
import copy
import csv
import dataclasses
import hashlib
import io
import itertools
import json
import multiprocessing
import os
import re
import signal
import socket
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

import yaml

from eqsb3.callbacks import write_json_atomic, write_text_atomic
from eqsb3.config import (
    ConfigError,
    _build,
    _describe_value,
    _Dumper,
    _one_line,
    _suggest,
    apply_overrides,
    check_config,
    find_config,
    from_dict,
    parse_override,
    read_yaml,
    to_dict,
)

PROG = "eqsb3.sweep"
EXIT_CONFIG_ERROR = 2
EXIT_FAILED_CELLS = 1
EXIT_INTERRUPTED = 130
RAY_INSTALL_HINT = 'pip install "eqsb3[ray]"'
SUMMARY_FIELDS: tuple[str, ...] = (
    "cell",
    "group",
    "label",
    "config",
    "overrides",
    "seed",
    "algo",
    "env",
    "status",
    "skipped",
    "run_dir",
    "timesteps",
    "trials",
    "evaluated_after",
    "greedy_mean_steps_to_goal",
    "greedy_success_rate",
    "stochastic_mean_steps_to_goal",
    "stochastic_success_rate",
    "n_basis",
    "wall_time_s",
    "host",
    "error",
)
# Keys a training config has and a sweep config has not: a training config passed as a sweep.
_TRAINING_KEYS = ("env", "algo", "budget", "callbacks", "logging", "resume")


# ----------------------------------------------------------------------------- schema
@dataclass
class SweepEntry:
    """One base training config of a sweep.

    :param config: a shipped config's name or a YAML path
    :param label: the name of its cell groups (default: the config's own ``name``)
    :param set: overrides of this config's cells (dotted key -> value)
    :param grid: a grid of this config's cells only (dotted key -> list of values)
    """

    config: str = ""
    label: str | None = None
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)


@dataclass
class EnvChoice:
    """One value of the env axis.

    :param id: sets ``env.id`` (``None``: the base config's env)
    :param kwargs: each sets ``env.kwargs.<key>`` (merged into the base config's kwargs)
    :param label: its part of the group name (default: the id's last part and the kwargs)
    """

    id: str | None = None
    kwargs: dict[str, Any] = field(default_factory=dict)
    label: str | None = None


@dataclass
class SweepConfig:
    """A whole sweep config (see the module docstring).

    :param name: the sweep folder under the log dir (``None``: the sweep file's stem)
    :param configs: the base training configs
    :param seeds: the seeds of every cell
    :param envs: the env axis (``None``: each config's own env)
    :param set: overrides of every cell
    :param grid: dotted key -> list of values, crossed with everything else
    :param overrides: ``KEY=VALUE`` strings applied to every cell last (what ``--set`` adds)
    :param plot: draw learning curves and the final-metrics table at the end
    """

    name: str | None = None
    configs: list[SweepEntry] = field(default_factory=list)
    seeds: list[int] = field(default_factory=lambda: [0])
    envs: list[EnvChoice] | None = None
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)
    overrides: list[str] = field(default_factory=list)
    plot: bool = True


@dataclass
class Cell:
    """One trainer run of a sweep.

    :param key: its identity, ``<group>/seed<N>``
    :param group: the trainer's ``name`` of the run, i.e. its folder under the sweep folder
    :param label: the base config's label
    :param source: the base config as written in the sweep config
    :param overrides: the overrides that vary across the sweep (env and grid), ``KEY=VALUE``
    :param seed: the seed
    :param config: the resolved and checked training config, as plain data (seeds ``[seed]``)
    """

    key: str
    group: str
    label: str
    source: str
    overrides: list[str]
    seed: int
    config: dict[str, Any]


@dataclass
class SweepPlan:
    """A validated sweep: its config and its cells.

    :param name: the sweep's name (its folder under the log dir)
    :param spec: the sweep config (with command-line ``--set`` / ``--seed`` folded in)
    :param cells: every cell, grouped by group then seed
    :param source: the sweep file (``None`` when built from data)
    """

    name: str
    spec: SweepConfig
    cells: list[Cell]
    source: Path | None = None


@dataclass
class SweepResult:
    """What a sweep left behind.

    :param sweep_dir: the sweep folder
    :param records: one summary row per cell (the keys of :data:`SUMMARY_FIELDS`, plus
        ``overrides`` as a list and ``traceback``)
    :param interrupted: whether Ctrl-C stopped it
    """

    sweep_dir: Path
    records: list[dict[str, Any]]
    interrupted: bool = False

    def count(self, status: str) -> int:
        """Number of cells with this status.

        :param status: ``completed``, ``failed``, ``interrupted`` or ``cancelled``
        :return: the count
        """
        return sum(1 for r in self.records if r["status"] == status)

    @property
    def exit_status(self) -> int:
        """0 when every cell completed, 130 after Ctrl-C, 1 when some cell failed."""
        if self.interrupted:
            return EXIT_INTERRUPTED
        return 0 if all(r["status"] == "completed" for r in self.records) else EXIT_FAILED_CELLS


# ----------------------------------------------------------------------------- overrides
def format_override(key: str, value: Any) -> str:
    """A ``KEY=VALUE`` override (as the trainer's ``--set``) that parses back to ``value``.

    :param key: a dotted key
    :param value: a YAML-representable value
    :return: the override text
    :raises ConfigError: when the value does not survive the round trip (e.g. a multi-line string)
    """
    try:
        text = yaml.safe_dump(value, default_flow_style=True, width=10**9).strip()
    except yaml.YAMLError:
        raise ConfigError(key, f"expected a YAML value, found {_describe_value(value)}") from None
    text = text.removesuffix("\n...").strip()
    override = f"{key}={text}"
    if "\n" in text or parse_override(override) != (key, value):
        raise ConfigError(key, f"expected a value that fits on one line, found {_describe_value(value)}")
    return override


def _mapping_overrides(mapping: dict[str, Any], where: str) -> list[str]:
    """``KEY=VALUE`` strings of a ``set`` mapping, with its keys checked."""
    out = []
    for key, value in mapping.items():
        parts = key.split(".")
        if not key or any(not p for p in parts):
            raise ConfigError(f"{where}.{key}", "expected a dotted key such as budget.n_episodes")
        out.append(format_override(key, value))
    return out


def _check_grid(grid: dict[str, Any], where: str) -> dict[str, list[Any]]:
    """A grid's values must be non-empty lists of distinct values."""
    for key, values in grid.items():
        if not key or any(not p for p in key.split(".")):
            raise ConfigError(f"{where}.{key}", "expected a dotted key such as budget.n_episodes")
        if not isinstance(values, list) or not values:
            raise ConfigError(
                f"{where}.{key}", f"expected a non-empty list of values, found {_describe_value(values)}"
            )
        texts = [format_override(key, v) for v in values]
        if len(set(texts)) != len(texts):
            raise ConfigError(f"{where}.{key}", f"expected distinct values, found {values!r}")
    return grid


# ----------------------------------------------------------------------------- loading
def _normalize(data: dict[str, Any]) -> dict[str, Any]:
    """Turn the short forms (a config or env given as a string) into mappings."""
    data = copy.deepcopy(data)
    if isinstance(data.get("configs"), list):
        data["configs"] = [{"config": c} if isinstance(c, str) else c for c in data["configs"]]
    if isinstance(data.get("envs"), list):
        data["envs"] = [{"id": e} if isinstance(e, str) else e for e in data["envs"]]
    return data


def parse_sweep(data: dict[str, Any], name: str | None = None) -> SweepConfig:
    """Check the structure of a sweep config (not the cells: see :func:`plan_sweep`).

    :param data: the mapping parsed from YAML
    :param name: the name to use when ``data`` has none (the sweep file's stem)
    :return: the sweep config
    :raises ConfigError: on an unknown key, a wrong type or a value out of range
    """
    if not isinstance(data, dict):
        raise ConfigError("config", f"expected a mapping, found {_describe_value(data)}")
    training = [k for k in _TRAINING_KEYS if k in data]
    if training and "configs" not in data:
        raise ConfigError(
            training[0],
            "unknown key of a sweep config; this looks like a training config: run it with "
            "python -m eqsb3.train, or list it under configs:",
        )
    spec = _build(SweepConfig, _normalize(data), "")
    if spec.name is None:
        spec.name = name or "sweep"
    if not spec.name or "/" in spec.name or spec.name in {".", ".."}:
        raise ConfigError("name", f"expected a folder name without '/', found {_describe_value(spec.name)}")
    if not spec.configs:
        raise ConfigError(
            "configs", "expected a non-empty list of training configs (names or paths), found none"
        )
    for i, entry in enumerate(spec.configs):
        if not entry.config:
            raise ConfigError(f"configs[{i}].config", "expected a config name or path, found none")
        if entry.label is not None and (not entry.label or "/" in entry.label):
            raise ConfigError(f"configs[{i}].label", f"expected a name without '/', found {entry.label!r}")
        _mapping_overrides(entry.set, f"configs[{i}].set")
        _check_grid(entry.grid, f"configs[{i}].grid")
    if not spec.seeds:
        raise ConfigError("seeds", "expected a non-empty list of integers, found []")
    if any(s < 0 for s in spec.seeds) or len(set(spec.seeds)) != len(spec.seeds):
        raise ConfigError("seeds", f"expected distinct non-negative integers, found {spec.seeds}")
    if spec.envs is not None:
        if not spec.envs:
            raise ConfigError("envs", "expected a non-empty list or null, found []")
        for i, env in enumerate(spec.envs):
            if env.id is None and not env.kwargs:
                raise ConfigError(f"envs[{i}]", "expected an id and/or kwargs, found neither")
            if env.label is not None and (not env.label or "/" in env.label):
                raise ConfigError(f"envs[{i}].label", f"expected a name without '/', found {env.label!r}")
            _mapping_overrides({f"env.kwargs.{k}": v for k, v in env.kwargs.items()}, f"envs[{i}]")
    _mapping_overrides(spec.set, "set")
    _check_grid(spec.grid, "grid")
    for text in spec.overrides:
        parse_override(text)
    return spec


def _resolve_entry(entry: SweepEntry, index: int, base_dir: Path | None) -> Path:
    """The YAML file of a sweep entry: a path (from the cwd, else the sweep file's folder) or a name."""
    candidate = Path(entry.config)
    if not candidate.is_file() and base_dir is not None and (base_dir / candidate).is_file():
        return (base_dir / candidate).resolve()
    try:
        path = find_config(entry.config)
    except ConfigError as exc:
        raise ConfigError(f"configs[{index}].config", exc.message) from None
    return path.resolve()


def _short(value: Any) -> str:
    """A value as a folder-name fragment."""
    text = value if isinstance(value, str) else yaml.safe_dump(value, default_flow_style=True, width=10**9)
    text = str(text).removesuffix("\n...\n").strip()
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", text).strip("_") or "_"


def _env_overrides(env: EnvChoice) -> list[str]:
    out = [format_override("env.id", env.id)] if env.id is not None else []
    return out + [format_override(f"env.kwargs.{k}", v) for k, v in env.kwargs.items()]


def _env_label(env: EnvChoice) -> str:
    if env.label is not None:
        return env.label
    parts = [_short(env.id.rsplit("/", 1)[-1].rsplit(":", 1)[-1])] if env.id is not None else []
    parts += [f"{k}={_short(v)}" for k, v in env.kwargs.items()]
    return ",".join(parts)


def _grid_names(keys: Iterable[str]) -> dict[str, str]:
    """The short name of each varying key in group names: its last part, unless ambiguous."""
    keys = list(dict.fromkeys(keys))
    last = collections.Counter(k.rsplit(".", 1)[-1] for k in keys)
    return {k: (k.rsplit(".", 1)[-1] if last[k.rsplit(".", 1)[-1]] == 1 else k) for k in keys}


def plan_sweep(spec: SweepConfig, source: Path | None = None, check: bool = True) -> SweepPlan:
    """Expand a sweep config into its cells, and validate every cell like the trainer does.

    :param spec: a structurally valid sweep config (:func:`parse_sweep`)
    :param source: the sweep file (relative config paths are also tried from its folder)
    :param check: run :func:`~eqsb3.config.check_config` on every cell (env ids, algorithms,
        their kwargs); structure and types are always checked
    :return: the plan
    :raises ConfigError: on the first problem, naming the key and the cell
    """
    base_dir = source.parent if source is not None else None
    common = _mapping_overrides(spec.set, "set")
    envs: list[EnvChoice | None] = list(spec.envs) if spec.envs else [None]
    vary_env = len(envs) > 1

    @dataclass
    class Piece:  # one cell group before it has its name
        index: int
        entry: SweepEntry
        data: dict[str, Any]
        label: str
        entry_set: list[str]
        env_set: list[str]
        env_part: str | None
        grid_set: list[tuple[str, str, str]]  # (key, KEY=VALUE, short value)

    pieces: list[Piece] = []
    for i, entry in enumerate(spec.configs):
        path = _resolve_entry(entry, i, base_dir)
        data = read_yaml(path, key=f"configs[{i}].config")
        try:
            own_name = from_dict(copy.deepcopy(data), name=path.stem).name
        except ConfigError as exc:
            raise ConfigError(exc.key, f"{exc.message} [in {entry.config}]") from None
        label = entry.label or own_name or path.stem
        entry_set = _mapping_overrides(entry.set, f"configs[{i}].set")
        grid = {**spec.grid, **entry.grid}
        for env in envs:
            env_set = _env_overrides(env) if env is not None else []
            env_part = _env_label(env) if (vary_env and env is not None) else None
            for values in itertools.product(*grid.values()):
                grid_set = [(k, format_override(k, v), _short(v)) for k, v in zip(grid, values, strict=True)]
                pieces.append(Piece(i, entry, data, label, entry_set, env_set, env_part, grid_set))
    # A grid key is part of the group names where it takes more than one value.
    values_of: dict[str, set[str]] = collections.defaultdict(set)
    for piece in pieces:
        for key, text, _ in piece.grid_set:
            values_of[key].add(text)
    varying = [k for k in values_of if len(values_of[k]) > 1]
    short_names = _grid_names(varying)
    names = []
    for piece in pieces:
        parts = [piece.label, *([piece.env_part] if piece.env_part else [])]
        parts += [f"{short_names[k]}={short}" for k, _, short in piece.grid_set if k in short_names]
        names.append(",".join(parts))
    identities = [
        json.dumps([p.entry.config, p.entry_set, p.env_set, [t for _, t, _ in p.grid_set]]) for p in pieces
    ]
    sharing: dict[str, set[str]] = collections.defaultdict(set)
    for name, identity in zip(names, identities, strict=True):
        sharing[name].add(identity)
    cells: list[Cell] = []
    seen: dict[str, int] = {}
    for name, identity, piece in zip(names, identities, pieces, strict=True):
        if len(sharing[name]) > 1 or len(name) > 120:  # a short hash keeps group names apart
            name = f"{name[:100]},{hashlib.sha1(identity.encode()).hexdigest()[:8]}"
        if name in seen:
            raise ConfigError(
                f"configs[{piece.index}]",
                f"expected distinct cells, found {name!r} twice (configs[{seen[name]}] is the same)",
            )
        seen[name] = piece.index
        grid_texts = [t for _, t, _ in piece.grid_set]
        all_overrides = [
            *common,
            *piece.entry_set,
            *piece.env_set,
            *grid_texts,
            *spec.overrides,
            "logging.progress_bar=false",
        ]
        for seed in spec.seeds:
            key = f"{name}/seed{seed}"
            try:
                cell_data = apply_overrides(piece.data, all_overrides)
                cell_data["name"] = name
                cell_data["seeds"] = [seed]
                config = from_dict(cell_data, name=name)
                if config.resume is not None:
                    config.resume = str(Path(config.resume).resolve())
                if check:
                    check_config(config)
            except ConfigError as exc:
                raise ConfigError(exc.key, f"{exc.message} [cell {key}]") from None
            cells.append(
                Cell(
                    key=key,
                    group=name,
                    label=piece.label,
                    source=piece.entry.config,
                    overrides=[*piece.entry_set, *piece.env_set, *grid_texts],
                    seed=seed,
                    config=to_dict(config),
                )
            )
    assert spec.name is not None
    return SweepPlan(name=spec.name, spec=spec, cells=cells, source=source)


def _add_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """``data`` with command-line ``--set`` overrides appended to its ``overrides``."""
    data = dict(data)
    existing = data.get("overrides")
    if overrides and (existing is None or isinstance(existing, list)):
        data["overrides"] = [*(existing or []), *overrides]
    return data


def load_sweep(
    path_or_name: str,
    overrides: Sequence[str] = (),
    seeds: Sequence[int] | None = None,
    name: str | None = None,
    check: bool = True,
) -> SweepPlan:
    """Load and validate a sweep config file (a path or a shipped name such as ``compare_ball``).

    :param path_or_name: the sweep file
    :param overrides: ``--set`` overrides of every cell
    :param seeds: replaces ``seeds`` (``--seed``)
    :param name: replaces ``name``
    :param check: also check every cell against the registry (:func:`~eqsb3.config.check_config`)
    :return: the plan
    :raises ConfigError: on any problem (one line naming the key)
    """
    path = find_config(path_or_name).resolve()
    data = read_yaml(path)
    if seeds is not None:
        data["seeds"] = list(seeds)
    if name is not None:
        data["name"] = name
    data = _add_overrides(data, overrides)
    spec = parse_sweep(data, name=path.stem)
    return plan_sweep(spec, source=path, check=check)


def sweep_from_dict(
    data: dict[str, Any], name: str | None = None, overrides: Sequence[str] = (), check: bool = True
) -> SweepPlan:
    """Build and validate a sweep from plain data (what a sweep YAML file holds).

    :param data: the sweep config mapping
    :param name: the name when ``data`` has none
    :param overrides: ``--set`` overrides of every cell
    :param check: also check every cell against the registry
    :return: the plan
    :raises ConfigError: on any problem
    """
    data = _add_overrides(data, overrides)
    spec = parse_sweep(data, name=name)
    return plan_sweep(spec, check=check)


# ----------------------------------------------------------------------------- one cell
def _run_dirs_of(log_dir: Path, group: str, seed: int) -> list[Path]:
    """The run folders of a group and seed, oldest first."""
    folder = log_dir / group
    if not folder.is_dir():
        return []
    found = []
    for p in folder.iterdir():
        match = re.fullmatch(rf"[^/]+_seed{seed}_(\d{{8}}-\d{{6}})(?:-(\d+))?", p.name)
        if match and p.is_dir():
            found.append(((match.group(1), int(match.group(2) or 0)), p))
    return [p for _, p in sorted(found)]  # by the trainer's timestamp, then its uniqueness suffix


def _read_status(run_dir: Path) -> dict[str, Any] | None:
    try:
        return json.loads((run_dir / "status.json").read_text())
    except (OSError, ValueError):
        return None


def record_from_run(run_dir: Path, status: dict[str, Any] | None = None) -> dict[str, Any]:
    """The metrics columns of a summary row, from a run folder's ``status.json``.

    :param run_dir: the run folder
    :param status: its parsed status.json (read when ``None``)
    :return: ``status``, ``timesteps``, ``trials``, final evaluation metrics, ``n_basis``, ...
    """
    status = status if status is not None else (_read_status(run_dir) or {})
    final = status.get("final_evaluation") or {}
    out: dict[str, Any] = {
        "status": status.get("status", "failed"),
        "run_dir": str(run_dir),
        "timesteps": status.get("timesteps"),
        "trials": status.get("trials"),
        "n_basis": status.get("n_basis"),
        "wall_time_s": status.get("wall_time_s"),
        "evaluated_after": next((v.get("trials") for v in final.values()), None),
    }
    for rule in ("greedy", "stochastic"):
        out[f"{rule}_mean_steps_to_goal"] = (final.get(rule) or {}).get("mean_steps_to_goal")
        out[f"{rule}_success_rate"] = (final.get(rule) or {}).get("success_rate")
    return out


def run_cell(config_data: dict[str, Any], seed: int, log_dir: str) -> dict[str, Any]:
    """Run one cell: an ordinary trainer run of a resolved config, in a worker process.

    :param config_data: the cell's resolved config as plain data (:attr:`Cell.config`)
    :param seed: its seed
    :param log_dir: the sweep folder (the run folder goes into ``<log_dir>/<name>/``)
    :return: the summary columns of the cell (see :func:`record_from_run`) plus ``host`` and
        ``error`` / ``traceback`` when it failed
    """
    from eqsb3.train import run

    log_path = Path(log_dir)
    host = socket.gethostname()
    group = config_data.get("name") or "?"
    before = set(_run_dirs_of(log_path, group, seed))
    try:
        config = check_config(from_dict(copy.deepcopy(config_data)))
        result = run(config, seed, log_path)
    except Exception as exc:
        new = [d for d in _run_dirs_of(log_path, group, seed) if d not in before]
        record = record_from_run(new[-1]) if new else {"status": "failed", "run_dir": None}
        record.update(status="failed", host=host, error=_one_line(exc), traceback=traceback.format_exc())
        return record
    record = record_from_run(result.run_dir)
    record["status"] = result.status
    record["host"] = host
    if result.status == "interrupted":
        record["error"] = "interrupted"
    return record


# ----------------------------------------------------------------------------- backends
@dataclass
class Job:
    """A function call to run in a worker.

    :param key: its name (a cell's key, a trial's number)
    :param fn: a module-level function (workers import it by name)
    :param args: its arguments (picklable)
    """

    key: str
    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()


@dataclass
class Outcome:
    """How a job ended.

    :param status: ``ok`` (``value`` is the function's return value), ``failed`` (it raised,
        or its worker died), ``interrupted`` (Ctrl-C), ``cancelled`` (never started)
    :param value: the return value
    :param error: one line
    :param traceback: the worker's traceback
    """

    status: Literal["ok", "failed", "interrupted", "cancelled"]
    value: Any = None
    error: str | None = None
    traceback: str | None = None


def call_job(fn: Callable[..., Any], args: tuple[Any, ...]) -> Outcome:
    """Run a job in a worker, with Ctrl-C enabled for its duration, and catch what it raises.

    :param fn: the function
    :param args: its arguments
    :return: the outcome
    """
    previous: Any = None
    with contextlib.suppress(ValueError):  # not in the main thread: leave signals alone
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return Outcome("ok", value=fn(*args))
    except KeyboardInterrupt:
        return Outcome("interrupted", error="interrupted")
    except Exception as exc:
        return Outcome("failed", error=_one_line(exc), traceback=traceback.format_exc())
    finally:
        if previous is not None:
            with contextlib.suppress(ValueError):
                signal.signal(signal.SIGINT, previous)


def _init_worker() -> None:
    """Pool worker set-up: one torch thread, its own process group, Ctrl-C ignored when idle.

    The parent forwards one SIGINT to its workers on Ctrl-C (so a terminal's Ctrl-C does not
    reach them twice), and :func:`call_job` enables it while a job runs.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(os, "setpgid"):
        with contextlib.suppress(OSError):
            os.setpgid(0, 0)
    with contextlib.suppress(ImportError):
        import torch

        torch.set_num_threads(1)


def default_workers() -> int:
    """The cores this process may use.

    :return: at least 1
    """
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def _mp_context() -> multiprocessing.context.BaseContext:
    """``forkserver`` (with the trainer preloaded, so workers start fast) where it exists, else ``spawn``."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["eqsb3.train"])
        return ctx
    return multiprocessing.get_context("spawn")


def _forward_sigint() -> None:
    """One SIGINT to every worker process (they sit in their own process groups)."""
    for child in multiprocessing.active_children():
        if child.pid is not None:
            with contextlib.suppress(OSError):
                os.kill(child.pid, signal.SIGINT)


def run_local(
    jobs: Iterable[Job], on_done: Callable[[Job, Outcome], None], max_workers: int | None = None
) -> bool:
    """Run jobs in a process pool; call ``on_done`` in this process as each one ends.

    ``jobs`` is consumed lazily, one job per free worker (a generator may decide the next job
    from the outcomes so far). A worker that dies (killed, out of memory) breaks the pool:
    the pool is replaced, and the jobs that were running in it run again, each in a pool of
    its own, so that only the job that kills its worker is recorded as failed.

    :param jobs: the jobs
    :param on_done: called with each job and its outcome
    :param max_workers: jobs running at once (default: the cores)
    :return: True when Ctrl-C interrupted the run (running jobs were asked to stop and
        waited for; ``jobs`` is left unconsumed, and the jobs taken but not started were
        reported ``cancelled``)
    """
    limit = max_workers or default_workers()
    ctx = _mp_context()
    source: Iterator[Job] = iter(jobs)
    suspects: collections.deque[Job] = collections.deque()  # were running when a worker died
    waiting: collections.deque[Job] = collections.deque()  # taken from ``jobs``, not yet submitted
    in_flight: dict[concurrent.futures.Future[Outcome], tuple[Job, Any, bool]] = {}
    shared: concurrent.futures.ProcessPoolExecutor | None = None
    exhausted = False
    interrupted = False

    def new_pool(n: int) -> concurrent.futures.ProcessPoolExecutor:
        return concurrent.futures.ProcessPoolExecutor(n, mp_context=ctx, initializer=_init_worker)

    def settle(future: concurrent.futures.Future[Outcome]) -> None:
        nonlocal shared
        job, pool, isolated = in_flight.pop(future)
        try:
            outcome = future.result()
        except concurrent.futures.process.BrokenProcessPool:
            if pool is shared:
                shared = None
                pool.shutdown(wait=False, cancel_futures=True)
            if not isolated and not interrupted:
                suspects.append(job)  # run it again alone: was it the one that died?
                return
            outcome = Outcome("failed", error="the worker process died (killed, or out of memory?)")
        except concurrent.futures.CancelledError:
            outcome = Outcome("cancelled", error="cancelled")
        except Exception as exc:  # e.g. an argument that does not pickle
            outcome = Outcome("failed", error=_one_line(exc), traceback=traceback.format_exc())
        if isolated:
            pool.shutdown(wait=False)
        on_done(job, outcome)

    try:
        while True:
            while not interrupted and len(in_flight) < limit:
                if suspects:
                    job, isolated = suspects.popleft(), True
                elif waiting:
                    job, isolated = waiting.popleft(), False
                elif not exhausted:
                    try:
                        job, isolated = next(source), False
                    except StopIteration:
                        exhausted = True
                        continue
                else:
                    break
                if isolated:
                    pool = new_pool(1)
                else:
                    if shared is None:
                        shared = new_pool(limit)
                    pool = shared
                try:
                    future = pool.submit(call_job, job.fn, job.args)
                except concurrent.futures.process.BrokenProcessPool:  # it broke since the last wait
                    shared = None
                    pool.shutdown(wait=False, cancel_futures=True)
                    (suspects if isolated else waiting).appendleft(job)
                    continue
                in_flight[future] = (job, pool, isolated)
            if not in_flight:
                break
            try:
                done, _ = concurrent.futures.wait(in_flight, return_when=concurrent.futures.FIRST_COMPLETED)
            except KeyboardInterrupt:
                if not interrupted:  # a second Ctrl-C just waits on
                    _forward_sigint()
                interrupted = True
                continue
            for future in done:
                settle(future)
    finally:
        if shared is not None:
            shared.shutdown(wait=True)
    if interrupted:
        for job in [*suspects, *waiting]:
            on_done(job, Outcome("cancelled", error="cancelled"))
    return interrupted


def import_ray() -> Any:
    """Import Ray, or fail with the install hint.

    :return: the ``ray`` module
    :raises ConfigError: (key ``--backend``) when Ray is not installed
    """
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "--backend", f"expected Ray to be installed for --backend ray: {RAY_INSTALL_HINT}"
        ) from None
    return ray


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[Any]:
    """Ray, initialized for the duration: reuses a running ``ray.init``; else starts a local
    instance (``address`` ``None``) or joins the cluster at ``address``, and shuts it down after.

    :param address: ``None`` (a new local instance), ``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``
    :param num_cpus: CPUs of a new local instance (default: the cores)
    :return: the ``ray`` module
    """
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    kwargs: dict[str, Any] = {
        "include_dashboard": False,
        "configure_logging": True,
        "logging_level": "warning",
    }
    if address is None:
        ray.init(address="local", num_cpus=num_cpus or default_workers(), **kwargs)
    else:
        ray.init(address=address, **kwargs)
    try:
        yield ray
    finally:
        ray.shutdown()


def run_ray(
    jobs: Iterable[Job],
    on_done: Callable[[Job, Outcome], None],
    address: str | None = None,
    max_concurrent: int | None = None,
) -> bool:
    """Run jobs as Ray tasks (one CPU each); call ``on_done`` here as each one ends.

    :param jobs: the jobs (consumed lazily, up to ``max_concurrent`` at a time)
    :param on_done: called with each job and its outcome
    :param address: see :func:`ray_session`
    :param max_concurrent: tasks in flight at once (default: a new local instance's cores;
        on a cluster, as many as it schedules)
    :return: True when Ctrl-C interrupted the run (``jobs`` is left unconsumed)
    """
    limit = max_concurrent or (None if address is not None else default_workers())
    with ray_session(address, num_cpus=limit) as ray:
        task = ray.remote(num_cpus=1, max_retries=0)(call_job)
        source: Iterator[Job] = iter(jobs)
        in_flight: dict[Any, Job] = {}
        exhausted = interrupted = False

        def settle(ref: Any) -> None:
            job = in_flight.pop(ref)
            try:
                outcome = ray.get(ref)
            except ray.exceptions.TaskCancelledError:
                outcome = Outcome("interrupted", error="interrupted")
            except ray.exceptions.RayError as exc:
                outcome = Outcome("failed", error=f"the Ray task failed: {_one_line(exc)}")
            on_done(job, outcome)

        while True:
            while not interrupted and not exhausted and (limit is None or len(in_flight) < limit):
                try:
                    job = next(source)
                except StopIteration:
                    exhausted = True
                    break
                in_flight[task.remote(job.fn, job.args)] = job
            if not in_flight:
                break
            try:
                ready, _ = ray.wait(list(in_flight), num_returns=1)
            except KeyboardInterrupt:
                interrupted = True
                for ref in in_flight:
                    with contextlib.suppress(Exception):
                        ray.cancel(ref)  # KeyboardInterrupt in the task: the run saves and stops
                continue
            for ref in ready:
                settle(ref)
    return interrupted


# ----------------------------------------------------------------------------- the sweep
def find_completed(sweep_dir: Path, cell: Cell) -> Path | None:
    """A completed run of the cell already in the sweep folder (the newest), for resume.

    :param sweep_dir: the sweep folder
    :param cell: the cell
    :return: its run folder, or ``None``
    """
    for run_dir in reversed(_run_dirs_of(sweep_dir, cell.group, cell.seed)):
        status = _read_status(run_dir)
        if not status or status.get("status") != "completed" or status.get("seed") != cell.seed:
            continue
        try:
            done = to_dict(from_dict(read_yaml(run_dir / "config.yaml")))
        except ConfigError:
            continue
        if done == cell.config:
            return run_dir
    return None


def _base_record(cell: Cell) -> dict[str, Any]:
    record: dict[str, Any] = dict.fromkeys(SUMMARY_FIELDS)
    record.update(
        cell=cell.key,
        group=cell.group,
        label=cell.label,
        config=cell.source,
        overrides=list(cell.overrides),
        seed=cell.seed,
        algo=cell.config["algo"]["name"],
        env=cell.config["env"]["id"],
        skipped=False,
        traceback=None,
    )
    return record


def _relative(path: str | None, root: Path) -> str | None:
    if path is None:
        return None
    with contextlib.suppress(ValueError):
        return str(Path(path).resolve().relative_to(root.resolve()))
    return path


def write_summary(
    sweep_dir: Path, plan: SweepPlan, records: Sequence[dict[str, Any]], info: dict[str, Any]
) -> None:
    """Write ``sweep_summary.csv`` and ``sweep_summary.json`` (atomically).

    :param sweep_dir: the sweep folder
    :param plan: the sweep
    :param records: one row per cell
    :param info: sweep-level fields of the JSON (backend, times, ...)
    """
    rows = []
    for record in records:
        row = {k: record.get(k) for k in SUMMARY_FIELDS}
        row["overrides"] = "; ".join(record.get("overrides") or [])
        rows.append({k: "" if v is None else v for k, v in row.items()})
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(SUMMARY_FIELDS), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(sweep_dir / "sweep_summary.csv", buffer.getvalue())
    counts = collections.Counter(r["status"] for r in records)
    data = {
        "sweep": plan.name,
        "source": str(plan.source) if plan.source is not None else None,
        **info,
        "counts": dict(counts),
        "cells": list(records),
    }
    write_json_atomic(sweep_dir / "sweep_summary.json", data)


def _describe_metrics(record: dict[str, Any]) -> str:
    parts = []
    for rule, name in (("greedy", "greedy"), ("stochastic", "stochastic")):
        value = record.get(f"{rule}_mean_steps_to_goal")
        if value is not None:
            parts.append(f"{name} {value:.1f}")
    return f" ({', '.join(parts)} steps to the goal)" if parts else ""


def run_sweep(
    plan: SweepPlan,
    log_dir: str | Path = "runs",
    backend: Literal["local", "ray"] = "local",
    address: str | None = None,
    max_concurrent: int | None = None,
    plot: bool | None = None,
    quiet: bool = False,
) -> SweepResult:
    """Run every cell of a sweep not yet completed, and write the summary (and plots).

    :param plan: a validated sweep (:func:`load_sweep`)
    :param log_dir: the log dir; the sweep folder is ``<log_dir>/<plan.name>``
    :param backend: ``local`` (a process pool) or ``ray``
    :param address: with ``ray``: the cluster to join (``None``: a new local instance)
    :param max_concurrent: cells running at once (default: the cores; on a cluster, no limit)
    :param plot: draw learning curves and the final-metrics table (``None``: the sweep's ``plot``)
    :param quiet: print nothing but errors
    :return: the summary
    :raises ConfigError: when Ray is asked for and missing, or ``max_concurrent`` is not positive
    """
    if backend not in ("local", "ray"):
        raise ConfigError(
            "--backend", f"expected local or ray{_suggest(str(backend), ['local', 'ray'])}, found {backend!r}"
        )
    if max_concurrent is not None and max_concurrent < 1:
        raise ConfigError("--max-concurrent", f"expected a positive integer, found {max_concurrent}")
    if address is not None and backend != "ray":
        raise ConfigError("--address", f"expected --backend ray with it, found --backend {backend}")
    if backend == "ray":
        import_ray()
    sweep_dir = (Path(log_dir) / plan.name).resolve()
    sweep_dir.mkdir(parents=True, exist_ok=True)
    with sweep_lock(sweep_dir):
        return _run_sweep(plan, sweep_dir, backend, address, max_concurrent, plot, quiet)


@contextlib.contextmanager
def sweep_lock(sweep_dir: Path) -> Iterator[None]:
    """Hold ``<sweep>/.sweep.lock`` (an ``flock``, released even if the process dies), so that two
    sweeps never run into the same folder at once (where there is no ``fcntl``: no lock).

    :param sweep_dir: the sweep folder
    :raises ConfigError: (key ``--log-dir``) when another process holds it
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    path = sweep_dir / ".sweep.lock"
    with open(path, "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ConfigError(
                "--log-dir", f"expected no other sweep running in {sweep_dir}, found one (it holds {path})"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _run_sweep(
    plan: SweepPlan,
    sweep_dir: Path,
    backend: str,
    address: str | None,
    max_concurrent: int | None,
    plot: bool | None,
    quiet: bool,
) -> SweepResult:
    """The body of :func:`run_sweep`, in a locked sweep folder."""
    write_text_atomic(
        sweep_dir / "sweep.yaml",
        "# The sweep as run; repeat (or resume) it with\n"
        f"# python -m {PROG} --config {sweep_dir / 'sweep.yaml'} --log-dir {sweep_dir.parent}\n"
        + yaml.dump(_spec_data(plan), Dumper=_Dumper, sort_keys=False, width=100),
    )

    def say(text: str) -> None:
        if not quiet:
            print(f"{PROG}: {text}", flush=True)

    records = [_base_record(cell) for cell in plan.cells]
    index = {cell.key: i for i, cell in enumerate(plan.cells)}
    todo: list[Cell] = []
    for cell, record in zip(plan.cells, records, strict=True):
        done = find_completed(sweep_dir, cell)
        if done is None:
            record["status"] = "pending"
            todo.append(cell)
        else:
            record.update(record_from_run(done), skipped=True)
    started = time.time()
    info: dict[str, Any] = {
        "backend": backend,
        "address": address,
        "started": datetime.fromtimestamp(started).isoformat(timespec="seconds"),
        "finished": None,
    }
    write_summary(sweep_dir, plan, _for_summary(records, sweep_dir), info)
    n_skip = len(plan.cells) - len(todo)
    say(
        f"{plan.name}: {len(plan.cells)} cells, {n_skip} already completed, {len(todo)} to run "
        f"on {backend} -> {sweep_dir}"
    )
    # Seed-major order: every group gets its first seed early.
    todo.sort(key=lambda c: (plan.spec.seeds.index(c.seed), index[c.key]))
    jobs = (Job(c.key, run_cell, (c.config, c.seed, str(sweep_dir))) for c in todo)
    finished = 0

    def on_done(job: Job, outcome: Outcome) -> None:
        nonlocal finished
        record = records[index[job.key]]
        if outcome.status == "ok":
            record.update(outcome.value)
        else:
            cell = plan.cells[index[job.key]]
            record.update(status="failed" if outcome.status == "failed" else outcome.status)
            record.update(error=outcome.error, traceback=outcome.traceback)
            if outcome.status != "cancelled":
                runs = _run_dirs_of(sweep_dir, cell.group, cell.seed)
                if runs and (runs[-1].stat().st_mtime >= started):
                    record.update({k: v for k, v in record_from_run(runs[-1]).items() if k != "status"})
        finished += 1
        if outcome.status != "cancelled":
            line = f"[{finished}/{len(todo)}] {job.key} {record['status']}"
            say(line + (f": {record['error']}" if record.get("error") else _describe_metrics(record)))
        write_summary(sweep_dir, plan, _for_summary(records, sweep_dir), info)

    if todo:
        if backend == "ray":
            interrupted = run_ray(jobs, on_done, address=address, max_concurrent=max_concurrent)
        else:
            interrupted = run_local(
                jobs, on_done, max_workers=min(max_concurrent or default_workers(), len(todo))
            )
    else:
        interrupted = False
    for record in records:
        if record["status"] == "pending":  # never started (Ctrl-C)
            record.update(status="cancelled", error="cancelled")
    _mark_dead_attempts(sweep_dir, plan.cells, started)
    info["finished"] = datetime.now().isoformat(timespec="seconds")
    info["wall_time_s"] = round(time.time() - started, 3)
    write_summary(sweep_dir, plan, _for_summary(records, sweep_dir), info)
    result = SweepResult(
        sweep_dir=sweep_dir, records=_for_summary(records, sweep_dir), interrupted=interrupted
    )
    counts = collections.Counter(r["status"] for r in records)
    parts = [
        f"{counts.get(s, 0)} {s}"
        for s in ("completed", "failed", "interrupted", "cancelled")
        if counts.get(s)
    ]
    say(f"{plan.name}: {', '.join(parts)} ({n_skip} skipped) -> {sweep_dir / 'sweep_summary.csv'}")
    for record in records:
        if record["status"] == "failed":
            say(f"  failed: {record['cell']}: {record['error']}")
    if (plan.spec.plot if plot is None else plot) and counts.get("completed"):
        try:
            from eqsb3.plot import plot_sweep

            outputs = plot_sweep(sweep_dir)
            say(f"plots: {outputs.png}, table: {outputs.markdown}")
        except Exception as exc:  # a plot must never fail a sweep whose runs are done
            print(f"{PROG}: warning: could not plot the sweep: {_one_line(exc)}", file=sys.stderr)
    return result


def _mark_dead_attempts(sweep_dir: Path, cells: Sequence[Cell], since: float) -> None:
    """Mark ``failed`` the run folders of this sweep still ``running`` once every worker is done.

    Their worker died (killed, out of memory, or stopped with its pool when another worker
    died, in which case the cell ran again); the trainer had no chance to say so.

    :param sweep_dir: the sweep folder
    :param cells: the cells
    :param since: the sweep's start (older folders are left alone)
    """
    for cell in cells:
        for run_dir in _run_dirs_of(sweep_dir, cell.group, cell.seed):
            status = _read_status(run_dir)
            if status is None or status.get("status") != "running" or run_dir.stat().st_ctime < since - 1:
                continue
            status.update(status="failed", error=f"its worker process died ({PROG} found it still running)")
            with contextlib.suppress(OSError):
                write_json_atomic(run_dir / "status.json", status)


def _for_summary(records: list[dict[str, Any]], sweep_dir: Path) -> list[dict[str, Any]]:
    out = []
    for record in records:
        row = dict(record)
        row["run_dir"] = _relative(row.get("run_dir"), sweep_dir)
        out.append(row)
    return out


def _spec_data(plan: SweepPlan) -> dict[str, Any]:
    """The sweep config as plain data, with file paths made absolute (so sweep.yaml runs from anywhere)."""
    data = dataclasses.asdict(plan.spec)
    base = plan.source.parent if plan.source is not None else None
    for entry in data["configs"]:
        path = Path(entry["config"])
        if path.is_file():
            entry["config"] = str(path.resolve())
        elif base is not None and (base / path).is_file():
            entry["config"] = str((base / path).resolve())
    return data


# ----------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.sweep``.

    :return: the parser
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        usage="python -m eqsb3.sweep --config FILE|NAME [--backend local|ray] [--address ADDR] "
        "[--max-concurrent N] [--log-dir DIR] [--seed N ...] [--set KEY=VALUE ...] [--dry-run]",
        description="Run a sweep of ordinary trainer runs (configs x envs x grids x seeds), "
        "in a local process pool or on Ray.",
        epilog="Shipped sweep: compare_ball (EQ vs Q-learning vs DQN on the ball task, 5 seeds).",
    )
    parser.add_argument(
        "--config",
        required=True,
        metavar="FILE|NAME",
        help="the sweep config (a YAML file or a shipped name)",
    )
    parser.add_argument(
        "--backend", default="local", choices=("local", "ray"), help="local process pool (default) or Ray"
    )
    parser.add_argument(
        "--address",
        metavar="ADDR",
        help="with --backend ray: join this cluster (auto, HOST:PORT, ray://HOST:10001)",
    )
    parser.add_argument(
        "--max-concurrent", type=int, metavar="N", help="cells running at once (default: the cores)"
    )
    parser.add_argument("--log-dir", default="runs", help="where the sweep folder goes (default: runs)")
    parser.add_argument("--seed", type=int, nargs="+", metavar="N", help="seeds (replaces the sweep's seeds)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of every cell (applied last); repeatable",
    )
    parser.add_argument("--name", help="the sweep folder's name (replaces the sweep's name)")
    parser.add_argument("--no-plot", action="store_true", help="do not draw the plots at the end")
    parser.add_argument(
        "--dry-run", action="store_true", help="list the cells and what resume would skip, run nothing"
    )
    return parser


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.sweep``.

    :param argv: command-line arguments (default ``sys.argv[1:]``)
    :return: exit status: 0 all completed, 1 some failed, 2 config error, 130 interrupted
    """
    args = build_parser().parse_args(argv)
    previous: Any = None
    with contextlib.suppress(ValueError):  # SIGTERM (a scheduler, timeout) stops it like Ctrl-C
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        return _main(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main(args: argparse.Namespace) -> int:
    try:
        if args.max_concurrent is not None and args.max_concurrent < 1:
            raise ConfigError("--max-concurrent", f"expected a positive integer, found {args.max_concurrent}")
        if args.address is not None and args.backend != "ray":
            raise ConfigError("--address", f"expected --backend ray with it, found --backend {args.backend}")
        if args.backend == "ray":
            import_ray()
        plan = load_sweep(args.config, overrides=args.set, seeds=args.seed, name=args.name)
        if args.dry_run:
            sweep_dir = Path(args.log_dir) / plan.name
            for cell in plan.cells:
                done = find_completed(sweep_dir, cell) if sweep_dir.is_dir() else None
                state = f"done: {done}" if done is not None else "to run"
                overrides = "; ".join(cell.overrides) or "-"
                print(f"{cell.key}\t{cell.config['algo']['name']}\t{overrides}\t{state}")
            return 0
        result = run_sweep(
            plan,
            args.log_dir,
            backend=args.backend,
            address=args.address,
            max_concurrent=args.max_concurrent,
            plot=False if args.no_plot else None,
        )
    except ConfigError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_CONFIG_ERROR
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if result.interrupted:
        print(f"{PROG}: interrupted", file=sys.stderr)
    return result.exit_status


if __name__ == "__main__":
    sys.exit(main())
