"""File I/O shared by the trainer and the many-runs tools: atomic writes, one CSV writer and reader, Ctrl-C.

Every writer goes through a temporary file renamed over the destination: a reader (TensorBoard,
a sweep's resume, a report) sees the old file or the new one, never half of one.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import signal
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def write_text_atomic(path: Path, text: str) -> None:
    """Write text through a temporary file renamed over ``path`` (readers never see half a file)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    """Write JSON through a temporary file renamed over ``path``."""
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def write_csv(path: Path, rows: Sequence[dict[str, Any]], fields: Sequence[str] | None = None) -> None:
    """The one CSV writer: a whole table, written atomically (a growing log: all its rows each time);
    NaN is an empty cell, as None and a missing key are (anything else is written with ``str``)."""
    fields = list(dict.fromkeys(k for row in rows for k in row) if fields is None else fields)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fields, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    cells = ({k: "" if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()} for r in rows)
    writer.writerows(cells)
    write_text_atomic(path, buffer.getvalue())


def read_csv(path: Path) -> list[dict[str, str]]:
    """A CSV file's rows (``[]`` when it is missing)."""
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@contextmanager
def handling_sigint(handler: Any, signum: int = signal.SIGINT) -> Iterator[None]:
    """``handler`` for SIGINT (Ctrl-C; or ``signum``) within the block, the previous one restored after;
    outside the main thread (where signal handlers cannot be set: a Ray trial, a thread pool) nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signum, handler)
    try:
        yield
    finally:
        signal.signal(signum, previous)


@contextmanager
def deferred_sigint() -> Iterator[None]:
    """Hold a Ctrl-C until the block is done, then deliver it to the handler that was in place
    (by default Python's, which raises ``KeyboardInterrupt``)."""
    received: list[int] = []
    try:
        with handling_sigint(lambda signum, frame: received.append(signum)):
            yield
    finally:
        if received:
            signal.raise_signal(signal.SIGINT)
