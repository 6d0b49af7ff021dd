"""``thermoreg-study SPEC --out DIR [--scheduler ADDRESS] [--workers N]``."""

from __future__ import annotations

import argparse
import sys

from .runner import run_study
from .spec import SpecError, load_spec


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="thermoreg-study",
        description="Run a design study (TOML spec) on Dask; the table goes to DIR/results.parquet "
        "and is resumed when DIR already holds part of it.",
    )
    parser.add_argument("spec", help="the study spec (TOML)")
    parser.add_argument("--out", required=True, help="output folder (table, parts, study.json)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler, tcp://HOST:PORT")
    where.add_argument("--workers", type=int, help="worker processes of the LocalCluster "
                       "[default: one per core]")
    where.add_argument("--in-process", action="store_true",
                       help="no Dask: run one by one in this process")
    parser.add_argument("--limit", type=int, help="run at most this many of the missing runs")
    parser.add_argument("--flush-every", type=float, default=2.0,
                        help="seconds between Parquet parts [default: 2]")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        spec = load_spec(args.spec)
    except SpecError as e:
        print(f"thermoreg-study: error: {e}", file=sys.stderr)
        return 2
    try:
        result = run_study(
            spec, args.out, scheduler=args.scheduler, workers=args.workers,
            in_process=args.in_process, progress=False if args.no_progress else None,
            flush_every=args.flush_every, limit=args.limit,
        )
    except KeyboardInterrupt:
        print("thermoreg-study: interrupted; the finished runs are kept, run the same command "
              "again to resume", file=sys.stderr)
        return 130
    except RuntimeError as e:
        print(f"thermoreg-study: error: {e}", file=sys.stderr)
        return 1
    total = len(result.table)
    failed_total = int((result.table["status"] != "ok").sum())
    rate = result.ran / result.wall_time if result.wall_time > 0 else float("nan")
    print(f"{spec.name}: {total} runs in {result.path} ({failed_total} failed); this call ran "
          f"{result.ran} in {result.wall_time:.1f} s ({rate:.2f} runs/s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
