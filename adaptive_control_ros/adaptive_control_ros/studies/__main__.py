"""study SPEC.yaml [--out DIR] [--workers N | --scheduler ADDRESS] [--trials N] [--resume]:
a tune (nominal, robust or multi-objective) or a sweep, outputs in DIR (the spec format:
docs/studies.md)."""
from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import Optional, Sequence

from . import SpecError, StoreError, load_spec, run_study
from .engine import security_of


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="study.sh", description=__doc__.split("\n")[0])
    p.add_argument("spec", type=Path)
    p.add_argument("--out", type=Path, help="output directory (default results/studies/NAME)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="embedded cluster: N worker processes "
                       "(default: the number of cores), on 127.0.0.1")
    where.add_argument("--scheduler", help="a running Dask scheduler, e.g. tls://host:8786")
    p.add_argument("--tls-ca-file", help="CA certificate of the cluster (Dask TLS)")
    p.add_argument("--tls-cert", help="this client's certificate")
    p.add_argument("--tls-key", help="this client's private key")
    p.add_argument("--dashboard", metavar="127.0.0.1:PORT",
                   help="embedded cluster: serve the Dask dashboard there (off by default)")
    p.add_argument("--trials", type=int, help="tune: trial budget (overrides the spec's)")
    p.add_argument("--resume", action="store_true", help="finish the study stopped in --out")
    p.add_argument("--no-confirm", action="store_true",
                   help="tune: skip the confirmation run through the ROS graph")
    p.add_argument("--no-isolation", action="store_true",
                   help="confirmation run on the host network (default: its own namespace)")
    args = p.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        p.error("--workers must be >= 1")
    if args.trials is not None and args.trials < 1:
        p.error("--trials must be >= 1")
    if args.dashboard and not args.dashboard.startswith(("127.0.0.1:", "localhost:")):
        p.error("--dashboard: a loopback address 127.0.0.1:PORT (anyone reaching the dashboard "
                "sees the cluster)")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    # SIGINT stops a study (KeyboardInterrupt) even when it was started where SIGINT is ignored:
    # a background job of a non-interactive shell inherits SIG_IGN, and Python then installs no
    # handler of its own (seen: the SIGINT test of a suite started by such a script)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    args = parse_args(argv)
    try:
        spec = load_spec(args.spec, args.trials)
        security = security_of(args.tls_ca_file, args.tls_cert, args.tls_key)
    except (SpecError, ValueError) as err:
        print(f"study: {args.spec}: {err}", file=sys.stderr)
        return 2
    out = args.out or Path("results") / "studies" / spec.name
    try:
        summary = run_study(spec, out, workers=args.workers, scheduler=args.scheduler,
                            security=security, resume=args.resume,
                            confirm=not args.no_confirm, isolate=not args.no_isolation,
                            dashboard=args.dashboard)
    except (StoreError, ConnectionError) as err:
        print(f"study: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"study: interrupted; finished trials kept in {out} (trials.csv); "
              f"--resume completes the rest", file=sys.stderr)
        return 130
    brief = {k: summary.get(k) for k in ("status", "best", "baseline", "best_over_baseline",
                                         "note", "confirmation", "points_recorded")
             if k in summary}
    print(json.dumps(brief, indent=1, default=float))
    print(f"study: outputs in {out}")
    confirmation = summary.get("confirmation")
    return 1 if confirmation is not None and not confirmation["ok"] else 0


if __name__ == "__main__":
    sys.exit(main())
