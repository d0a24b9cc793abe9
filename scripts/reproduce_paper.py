"""Reproduce the paper's experiments (sections 3 and 4) in one command: two sweeps and the report.

::

    python scripts/reproduce_paper.py                 # the full run -> results/paper/ (~20 min, 2 cores)
    python scripts/reproduce_paper.py --quick         # 2 seeds, 50 placements -> results/paper_quick/
    python scripts/reproduce_paper.py --report-only   # tables and figures again from the sweep folders
    python scripts/reproduce_paper.py --backend ray --address auto --log-dir /shared/runs

It runs ``python -m eqsb3.sweep --config paper_ball`` and ``--config paper_goalie`` (``--log-dir
results/paper/runs``), then ``python -m eqsb3.report --paper`` on both sweep folders (``--out
results/paper``), after checking that the checkout is clean: uncommitted changes are refused
unless ``--force`` (the manifest then says ``"dirty": true``). Running it again resumes.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from eqsb3.paper_report import report_paper
from eqsb3.report import git_state, manifest
from eqsb3.schema import ConfigError
from eqsb3.sweep import load_sweep, run_sweep

PROG = "reproduce_paper"
REPO = Path(__file__).resolve().parents[1]
SWEEPS = ("paper_ball", "paper_goalie")
QUICK = ("callbacks.evaluation.n_episodes=50",)


def main(argv: Sequence[str] | None = None) -> int:
    """Run both sweeps and the report: 0 every cell completed, 1 some failed, 2 refused or config error."""
    parser = argparse.ArgumentParser(
        prog="python scripts/reproduce_paper.py", description=__doc__.split("\n")[0]
    )
    add = parser.add_argument
    add("--quick", action="store_true", help="seeds 0 and 1, 50 placements (a smoke test)")
    add("--out", type=Path, help="results folder (default results/paper, --quick results/paper_quick)")
    add("--log-dir", type=Path, help="where the sweep folders go (default: <out>/runs)")
    add("--backend", default="local", choices=("local", "ray"), help="eqsb3.sweep's backend")
    add("--address", help="with --backend ray: the cluster to join")
    add("--max-concurrent", type=int, metavar="N", help="runs at once (default: the cores)")
    add("--seed", type=int, nargs="+", metavar="N", help="seeds (replaces the sweeps' 0..9)")
    add("--set", action="append", default=[], metavar="KEY=VALUE", help="override every cell")
    add("--report-only", action="store_true", help="no training: the report from the sweeps")
    add("--force", action="store_true", help="run on a checkout with uncommitted changes")
    args = parser.parse_args(argv)
    started = time.time()
    commit, dirty = git_state(REPO)
    if dirty and not args.force:
        print(f"{PROG}: error: the checkout has uncommitted changes (at {commit}): commit them, or pass "
              "--force (the manifest then records dirty: true)", file=sys.stderr)  # fmt: skip
        return 2
    out = args.out or REPO / ("results/paper_quick" if args.quick else "results/paper")
    log_dir = args.log_dir or out / "runs"
    overrides = [*(QUICK if args.quick else ()), *args.set]
    status = 0
    try:
        plans = [
            load_sweep(name, overrides, args.seed or ([0, 1] if args.quick else None)) for name in SWEEPS
        ]
        for plan in [] if args.report_only else plans:
            result = run_sweep(plan, log_dir, args.backend, args.address, args.max_concurrent)
            if result.interrupted:
                return 130
            status = max(status, result.exit_status)
        command = " ".join(["python scripts/reproduce_paper.py", *(sys.argv[1:] if argv is None else argv)])
        info = manifest(command, started, backend=args.backend, overrides=overrides, forced=args.force)
        written = report_paper([log_dir / plan.name for plan in plans], out, info)
    except ConfigError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"{PROG}: error: nothing to report: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    print(f"{PROG}: {len(written)} files -> {out} in {time.time() - started:.0f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
