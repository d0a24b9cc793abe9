"""Apply one-line mutants to the package, one at a time, and check that the tests catch each.

The eight mutants are the ones a review found surviving the default test run (issue 9).
For each: the source line is replaced, the test files below run (``pytest -q -p
no:cacheprovider``), the file is restored, and the failing tests are listed. A mutant is
caught when at least one test fails. The working tree is left as it was (each file is
restored even on Ctrl-C).

Usage: ``python scripts/check_mutants.py [--output results/mutants.md] [--only NAME ...]``
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from eqsb3.report import emit

REPO = Path(__file__).resolve().parents[1]
TESTS = ["tests/test_eq.py", "tests/test_exact.py", "tests/test_unification.py", "tests/test_basis.py"]


@dataclass(frozen=True)
class Mutant:
    name: str
    what: str
    path: str
    old: str
    new: str


MUTANTS = [
    Mutant(
        "env-order",
        "the n_envs transitions of a vector step learned in reverse env order",
        "eqsb3/eq.py",
        "            out,\n            phi,\n            out_next,\n"
        "            buffer_action.reshape(-1).tolist(),\n"
        "            reward.tolist(),\n            discounts,\n",
        "            out[::-1],\n            phi[::-1],\n            out_next[::-1],\n"
        "            buffer_action.reshape(-1).tolist()[::-1],\n            reward.tolist()[::-1],\n"
        "            discounts[::-1],\n",
    ),
    Mutant(
        "reset-S",
        "the surviving functions' S reset to 0 after a merge",
        "eqsb3/unification.py",
        "s_new[: len(rest), : len(rest)] = self.S[np.ix_(rest, rest)]",
        "s_new[: len(rest), : len(rest)] = 0.0",
    ),
    Mutant(
        "min-basis",
        "min_basis off by one (merging down to min_basis - 1)",
        "eqsb3/unification.py",
        "if n_basis <= self.min_basis:",
        "if n_basis < self.min_basis:",
    ),
    Mutant(
        "temperature",
        "the callback's own temperature ignored (always the policy's)",
        "eqsb3/unification.py",
        "policy.temperature if self.temperature is None else self.temperature,",
        "policy.temperature,",
    ),
    Mutant(
        "merge-normalize",
        "normalize_output not passed to the merge",
        "eqsb3/unification.py",
        "self.weight_rule, policy.normalize_output",
        "self.weight_rule",
    ),
    Mutant(
        "lr-frozen",
        "the learning-rate schedule frozen at its start",
        "eqsb3/eq.py",
        "float(self.lr_schedule(self._current_progress_remaining)),",
        "float(self.lr_schedule(1.0)),",
    ),
    Mutant(
        "eq21-outer",
        "eq. 21 with outer(dx, dx) instead of diag(dx^2)",
        "eqsb3/basis.py",
        "sigma_new = sigma_n + np.diag(dx**2)",
        "sigma_new = sigma_n + np.outer(dx, dx)",
    ),
    Mutant(
        "policy-params",
        "RBFPolicy's saved constructor parameters without normalize_output",
        "eqsb3/policies.py",
        "            normalize_output=self.normalize_output,\n"
        "            initial_value=self.initial_value,\n",
        "            initial_value=self.initial_value,\n",
    ),
]


def run_tests() -> tuple[int, list[str], float]:
    started = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf", *TESTS],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    failed = re.findall(r"^FAILED (\S+)", proc.stdout, flags=re.MULTILINE)
    return proc.returncode, failed, time.perf_counter() - started


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=None, help="write a markdown report here")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="only these mutants")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.only or m.name in args.only]
    code, failed, seconds = run_tests()
    if code != 0:
        print(f"the unmutated tests fail ({failed}): fix them first", file=sys.stderr)
        return 1
    rows = []
    for mutant in chosen:
        path = REPO / mutant.path
        source = path.read_text()
        if source.count(mutant.old) != 1:
            rows.append((mutant, "site not found", []))
            continue
        try:
            path.write_text(source.replace(mutant.old, mutant.new))
            code, failed, seconds = run_tests()
        finally:
            path.write_text(source)
        rows.append((mutant, "caught" if failed else f"SURVIVED (exit {code})", failed))
        print(f"{mutant.name}: {len(failed)} failing tests ({seconds:.0f} s)", flush=True)
    lines = [
        "# Mutants of the package against the tests",
        "",
        "Command: `python scripts/check_mutants.py --output results/mutants.md`; tests run: "
        + ", ".join(f"`{t}`" for t in TESTS),
        "",
        "| mutant | change | file | outcome | failing tests |",
        "| --- | --- | --- | --- | --- |",
        *[
            f"| {m.name} | {m.what} | `{m.path}` | {outcome} | "
            + ("<br>".join(f"`{t.split('/')[-1]}`" for t in failed) or "-")
            + " |"
            for m, outcome, failed in rows
        ],
    ]
    emit(lines, args.output)
    return 0 if all(outcome == "caught" for _, outcome, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
