"""What live_view costs a lockstep loop: the lockstep graph of lockstep_graph.py (TR-robot,
composite, bag_recorder) without and with live_view beside it (a foxglove.sdk.v1 viewer
subscribed to every channel, 30 Hz per channel), ``--pairs`` pairs of runs one right after the
other (the order swapped from one pair to the next, so a drift of the machine's load cancels).
Slowdown = 1 - median over the pairs of (cycles/s with) / (cycles/s without); the issue's bound
is 10 %. On a machine shared with other work the single ratios scatter by tens of percent: the
CPU live_view takes (cores, from /proc) is reported too: bounded by ``rate``, not by the loop's
speed, and moved much less by the load.

Run inside scripts/ns.sh (scripts/bench.sh does).
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np

from benchlib import emit, log, require_namespace
from lockstep_graph import run_graph


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=8.0, help="sim seconds per run")
    parser.add_argument("--pairs", type=int, default=2)
    parser.add_argument("--workdir", type=Path, default=None)
    args = parser.parse_args()
    require_namespace()
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="live_view_"))
    runs = {False: [], True: []}
    for k in range(args.pairs):
        for live in ((False, True) if k % 2 == 0 else (True, False)):
            run_dir = workdir / f"{'with' if live else 'without'}_{k}"
            result = run_graph("tr_robot", "composite", args.duration, False, run_dir,
                               live_view=live)
            shutil.rmtree(run_dir / "bag", ignore_errors=True)  # read already; bags are large
            runs[live].append(result)
            log(f"  {'with' if live else 'without'} live_view: {result['cycles_per_s']:.0f}"
                f" cycles/s{'; relayed ' + str(result['live_view_messages']) if live else ''}")
    ratios = [w["cycles_per_s"] / wo["cycles_per_s"] for w, wo in zip(runs[True], runs[False])]
    cpu = [r["cpu_share"].get("live_view") for r in runs[True]]
    emit({
        "duration_sim_s": args.duration, "pairs": args.pairs,
        "without_cycles_per_s": [r["cycles_per_s"] for r in runs[False]],
        "with_cycles_per_s": [r["cycles_per_s"] for r in runs[True]],
        "median_without": float(np.median([r["cycles_per_s"] for r in runs[False]])),
        "median_with": float(np.median([r["cycles_per_s"] for r in runs[True]])),
        "ratios": ratios,
        "slowdown": 1.0 - float(np.median(ratios)),
        "live_view_cpu_share": cpu,
        "median_cpu_share": float(np.median([c for c in cpu if c is not None] or [np.nan])),
        "live_view_messages": [r["live_view_messages"] for r in runs[True]],
    })


if __name__ == "__main__":
    main()
