"""Apply one-line mutants to the package, one at a time, and check that the tests catch each.

Each mutant of ``tests/mutants.yaml`` (issue 9) replaces its text, the test files below run, the
file is restored (even on Ctrl-C); caught when a test fails.

Usage: ``python scripts/check_mutants.py [--output results/mutants.md] [--only NAME ...]``
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

import yaml

from eqsb3.report import emit, md_table

REPO = Path(__file__).resolve().parents[1]
TESTS = [f"tests/test_{name}.py" for name in ("eq", "exact", "unification", "basis", "safe_load")]


def run_tests() -> tuple[int, list[str], float]:
    """Run the tests: exit code, failing test ids, seconds."""
    started = time.perf_counter()
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf", *TESTS]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False)
    failed = re.findall(r"^FAILED (\S+)", proc.stdout, flags=re.MULTILINE)
    return proc.returncode, failed, time.perf_counter() - started


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=None, help="write a markdown report here")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="only these mutants")
    args = parser.parse_args(argv)
    mutants = yaml.safe_load((REPO / "tests" / "mutants.yaml").read_text())
    code, failed, seconds = run_tests()
    if code != 0:
        print(f"the unmutated tests fail ({failed}): fix them first", file=sys.stderr)
        return 1
    rows = []
    for m in (m for m in mutants if not args.only or m["name"] in args.only):
        path = REPO / m["path"]
        source = path.read_text()
        if source.count(m["old"]) != 1:
            rows.append((m, "site not found", []))
            continue
        try:
            path.write_text(source.replace(m["old"], m["new"]))
            code, failed, seconds = run_tests()
        finally:
            path.write_text(source)
        rows.append((m, "caught" if failed else f"SURVIVED (exit {code})", failed))
        print(f"{m['name']}: {len(failed)} failing tests ({seconds:.0f} s)", flush=True)
    tests = ", ".join(f"`{t}`" for t in TESTS)
    command = f"Command: `python scripts/check_mutants.py --output results/mutants.md`; tests run: {tests}"
    lines = ["# Mutants of the package against the tests", "", command, ""]
    body = []
    for m, outcome, failed in rows:
        failing = "<br>".join(f"`{t.split('/')[-1]}`" for t in failed) or "-"
        body.append([m["name"], m["what"], f"`{m['path']}`", outcome, failing])
    emit(lines + md_table(["mutant", "change", "file", "outcome", "failing tests"], body)[:-1], args.output)
    return 0 if all(outcome == "caught" for _, outcome, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
