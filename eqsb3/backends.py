"""Where many-runs tools run their jobs: local worker processes or Ray tasks.

:func:`run_jobs` runs :class:`Job` s (a module-level function and picklable arguments) on the
``local`` backend (a ``ProcessPoolExecutor`` of one per job, so that a worker the OS kills fails
its own job only) or on ``ray`` (one CPU per task, a new local instance or a cluster), keeping
at most a given number running and reporting each :class:`Outcome` as it ends; Ctrl-C asks the
running jobs to stop once. Used by :mod:`eqsb3.sweep` (cells) and :mod:`eqsb3.tune` (trials),
which also share the command-line options (:func:`add_backend_options`, :func:`check_backend`).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import functools
import importlib
import multiprocessing
import os
import signal
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import torch

from eqsb3 import schema
from eqsb3.io import handling_sigint
from eqsb3.schema import ConfigError

RAY_INSTALL_HINT = 'pip install "eqsb3[ray]"'


@dataclass
class Job:
    """A call to run in a worker: its name, a module-level function and its (picklable) arguments."""

    key: str
    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()


@dataclass
class Outcome:
    """How a job ended: ``ok`` (``value``: what it returned), ``failed`` or ``interrupted``."""

    status: Literal["ok", "failed", "interrupted"]
    value: Any = None
    error: str | None = None
    traceback: str | None = None


def call_job(fn: Callable[..., Any], args: tuple[Any, ...]) -> Outcome:
    """Run a job in a worker with Ctrl-C enabled while it runs (main thread only), catching what it raises."""
    try:
        with handling_sigint(signal.default_int_handler):
            return Outcome("ok", value=fn(*args))
    except KeyboardInterrupt:
        return Outcome("interrupted", error="interrupted")
    except Exception as exc:
        return Outcome("failed", error=schema.one_line(exc), traceback=traceback.format_exc())


def init_worker() -> None:
    """Worker set-up: one torch thread, its own process group, Ctrl-C ignored until a job runs
    (the parent forwards one SIGINT on Ctrl-C, so a terminal's Ctrl-C does not arrive twice)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(os, "setpgid"):
        with contextlib.suppress(OSError):
            os.setpgid(0, 0)
    torch.set_num_threads(1)


def default_workers() -> int:
    """The cores this process may use (at least 1)."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def drive(
    jobs: Iterable[Job],
    on_done: Callable[[Job, Outcome], None],
    limit: int | None,
    submit: Callable[[Callable[..., Any], tuple[Any, ...]], Any],
    wait: Callable[[list[Any]], tuple[Iterable[Any], Any]],
    settle: Callable[[Any], Outcome],
    interrupt: Callable[[list[Any]], None],
) -> bool:
    """The loop of every backend: keep up to ``limit`` jobs running, taking the next job only when
    one is free (a generator may decide it from the outcomes so far), and report each outcome; on
    Ctrl-C, ask the running jobs to stop once and wait for them. Returns whether Ctrl-C came.
    """
    source, running, interrupted = iter(jobs), {}, False
    while True:
        while not interrupted and (limit is None or len(running) < limit) and (job := next(source, None)):
            running[submit(job.fn, job.args)] = job
        if not running:
            return interrupted
        try:
            done = wait(list(running))[0]
        except KeyboardInterrupt:
            if not interrupted:  # a second Ctrl-C just waits on
                interrupt(list(running))
            interrupted = True
            continue
        for handle in done:
            on_done(running.pop(handle), settle(handle))


def run_local(
    jobs: Iterable[Job], on_done: Callable[[Job, Outcome], None], max_workers: int | None = None
) -> bool:
    """Run jobs on the ``local`` backend (the module's docstring says how; see :func:`drive`)."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["eqsb3.train"])  # workers start fast
    else:
        ctx = multiprocessing.get_context("spawn")
    pools: dict[concurrent.futures.Future[Outcome], concurrent.futures.ProcessPoolExecutor] = {}

    def submit(fn: Callable[..., Any], args: tuple[Any, ...]) -> concurrent.futures.Future[Outcome]:
        pool = concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx, initializer=init_worker)
        future = pool.submit(call_job, fn, args)
        pools[future] = pool
        return future

    def settle(future: concurrent.futures.Future[Outcome]) -> Outcome:
        pools.pop(future).shutdown(wait=False)
        try:
            return future.result()
        except concurrent.futures.process.BrokenProcessPool:
            return Outcome("failed", error="the worker process died (killed, or out of memory?)")
        except Exception as exc:  # e.g. an argument that does not pickle
            return Outcome("failed", error=schema.one_line(exc), traceback=traceback.format_exc())

    def interrupt(_: list[Any]) -> None:
        for child in multiprocessing.active_children():  # they sit in their own process groups
            with contextlib.suppress(OSError, TypeError):
                os.kill(child.pid, signal.SIGINT)  # type: ignore[arg-type]

    wait = functools.partial(concurrent.futures.wait, return_when=concurrent.futures.FIRST_COMPLETED)
    try:
        return drive(jobs, on_done, max_workers or default_workers(), submit, wait, settle, interrupt)
    finally:
        for pool in pools.values():
            pool.shutdown(wait=True)


def check_backend(
    backend: str, address: str | None, max_concurrent: int | None, choices: Sequence[str] = ("local", "ray")
) -> None:
    """Check ``--backend``, ``--address``, ``--max-concurrent`` of a many-runs tool (:class:`ConfigError`)."""
    if backend not in choices:
        found = f"{schema.suggest(backend, choices)}, found {backend!r}"
        raise ConfigError("--backend", f"expected {' or '.join(choices)}{found}")
    if max_concurrent is not None:
        schema.convert(max_concurrent, schema.PositiveInt, "--max-concurrent")
    if address is not None and backend != "ray":
        raise ConfigError("--address", f"expected --backend ray with it, found --backend {backend}")
    if backend == "ray":
        import_extra("ray")


def add_backend_options(
    parser: argparse.ArgumentParser, choices: Sequence[str], what: str, tool: str, nargs: str | None = None
) -> None:
    """``--config``, ``--backend``, ``--address``, ``--max-concurrent``, ``--log-dir``, ``--seed``, ``--set``,
    ``--name`` of a many-runs tool.

    :param choices: the tool's backends, the default first
    :param what: what runs at once (``cells``, ``trials``)
    :param tool: what its config is (``sweep``, ``tune``)
    :param nargs: ``--config``'s (``+``: several configs, run one after another)
    """
    add = parser.add_argument
    add("--config", required=True, nargs=nargs, metavar="FILE|NAME", help=f"the {tool} config (file or name)")
    add("--backend", default=choices[0], choices=choices, help=f"default: {choices[0]}")
    add("--address", metavar="ADDR", help="with --backend ray: join this cluster (auto, HOST:PORT)")
    add("--max-concurrent", type=int, metavar="N", help=f"{what} at once (default: the cores)")
    add("--log-dir", default="runs", help="where its folder goes (default: runs)")
    add("--seed", type=int, nargs="+", metavar="N", help="seeds (replaces the config's)")
    add("--set", action="append", default=[], metavar="KEY=VALUE", help="override every run's key")
    add("--name", help="its folder's name (replaces the config's name)")


def import_extra(module: str, what: str = "for --backend ray") -> Any:
    """Import Ray or Optuna, or raise :class:`ConfigError` (key ``--backend``) with the install hint."""
    try:
        return importlib.import_module(module)
    except ImportError:
        message = f"expected {module.capitalize()} to be installed {what}: {RAY_INSTALL_HINT}"
        raise ConfigError("--backend", message) from None


def run_ray(
    jobs: Iterable[Job],
    on_done: Callable[[Job, Outcome], None],
    address: str | None = None,
    max_concurrent: int | None = None,
) -> bool:
    """Run jobs as Ray tasks, one CPU each (see :func:`drive`), on a running ``ray.init``, else on a
    new local instance (``address`` None) or the cluster at ``address`` (``auto``, ``HOST:PORT``), shut
    down after."""
    ray = import_extra("ray")
    limit = max_concurrent or (None if address is not None else default_workers())
    own = not ray.is_initialized()
    if own:
        where = {"address": "local", "num_cpus": limit} if address is None else {"address": address}
        ray.init(**where, include_dashboard=False, configure_logging=True, logging_level="warning")
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(call_job)

        def settle(ref: Any) -> Outcome:
            try:
                return ray.get(ref)
            except ray.exceptions.TaskCancelledError:
                return Outcome("interrupted", error="interrupted")
            except ray.exceptions.RayError as exc:
                return Outcome("failed", error=f"the Ray task failed: {schema.one_line(exc)}")

        def interrupt(refs: list[Any]) -> None:
            for ref in refs:
                with contextlib.suppress(Exception):
                    ray.cancel(ref)

        return drive(jobs, on_done, limit, task.remote, ray.wait, settle, interrupt)
    finally:
        if own:
            ray.shutdown()


def run_jobs(
    jobs: Iterable[Job],
    on_done: Callable[[Job, Outcome], None],
    backend: str,
    address: str | None,
    max_concurrent: int | None,
) -> bool:
    """Run jobs on a backend (``ray`` or ``local``); whether Ctrl-C came."""
    if backend == "ray":
        return run_ray(jobs, on_done, address, max_concurrent)
    return run_local(jobs, on_done, max_concurrent)
