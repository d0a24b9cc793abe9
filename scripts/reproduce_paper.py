"""Reproduce the paper's experiments (sections 3 and 4) in one command: two sweeps and the report.

::

    python scripts/reproduce_paper.py                 # the full run -> results/paper/ (~20 min, 2 cores)
    python scripts/reproduce_paper.py --quick         # 2 seeds, 50 placements -> results/paper_quick/
    python scripts/reproduce_paper.py --report-only   # tables and figures again from the sweep folders
    python scripts/reproduce_paper.py --backend ray --address auto --log-dir /shared/runs

It runs exactly::

    python -m eqsb3.sweep --config paper_ball --log-dir results/paper/runs
    python -m eqsb3.sweep --config paper_goalie --log-dir results/paper/runs
    python -m eqsb3.report --paper results/paper/runs/paper_ball results/paper/runs/paper_goalie \\
        --out results/paper

after checking that the checkout is clean: a results page is made at a commit, so uncommitted
changes are refused unless ``--force`` (and the manifest then says ``"dirty": true``). Running
it again resumes: completed cells with the same resolved config are not trained twice.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from eqsb3.report import git_state, manifest, report_paper
from eqsb3.schema import ConfigError
from eqsb3.sweep import load_sweep, run_sweep

PROG = "reproduce_paper"
REPO = Path(__file__).resolve().parents[1]
SWEEPS = ("paper_ball", "paper_goalie")
QUICK = ("callbacks.evaluation.n_episodes=50",)


def build_parser() -> argparse.ArgumentParser:
    """The command line.

    :return: the parser
    """
    parser = argparse.ArgumentParser(
        prog="python scripts/reproduce_paper.py", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="seeds 0 and 1, 50 placements (a smoke test)")
    parser.add_argument(
        "--out", type=Path, help="results folder (default results/paper, --quick results/paper_quick)"
    )
    parser.add_argument("--log-dir", type=Path, help="where the sweep folders go (default: <out>/runs)")
    parser.add_argument("--backend", default="local", choices=("local", "ray"), help="eqsb3.sweep's backend")
    parser.add_argument("--address", help="with --backend ray: the cluster to join")
    parser.add_argument("--max-concurrent", type=int, metavar="N", help="runs at once (default: the cores)")
    parser.add_argument("--seed", type=int, nargs="+", metavar="N", help="seeds (replaces the sweeps' 0..9)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override every cell")
    parser.add_argument("--report-only", action="store_true", help="no training: the report from the sweeps")
    parser.add_argument("--force", action="store_true", help="run on a checkout with uncommitted changes")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run both sweeps and the report.

    :param argv: command-line arguments
    :return: 0 when every cell completed, 1 when some failed, 2 on a refused checkout or a
        config error, 130 after Ctrl-C
    """
    args = build_parser().parse_args(argv)
    started = time.time()
    commit, dirty = git_state(REPO)
    if dirty and not args.force:
        print(f"{PROG}: error: the checkout has uncommitted changes (at {commit}): commit them, or pass "
              "--force (the manifest then records dirty: true)", file=sys.stderr)  # fmt: skip
        return 2
    out = args.out or REPO / ("results/paper_quick" if args.quick else "results/paper")
    log_dir = args.log_dir or out / "runs"
    overrides = [*(QUICK if args.quick else ()), *args.set]
    seeds = args.seed or ([0, 1] if args.quick else None)
    status = 0
    try:
        plans = [load_sweep(name, overrides=overrides, seeds=seeds) for name in SWEEPS]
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
