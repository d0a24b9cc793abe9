"""Shared by the benchmark scripts: print a markdown report and optionally write it."""

from __future__ import annotations

from pathlib import Path


def emit(lines: list[str], output: Path | None) -> None:
    """Print the report and, when ``output`` is given, write it there (parents created).

    :param lines: the markdown lines
    :param output: a file path, or None to only print
    """
    text = "\n".join(lines)
    print(text)
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text + "\n")
