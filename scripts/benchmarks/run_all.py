"""Every benchmark of scripts/benchmarks in one run (what scripts/bench.sh starts inside the
loopback-only namespace): ping-pong and ring round trips, the lockstep graph (with and without
the observer, and a py-spy profile), controller step times, the in-process runner, realtime
mode, live_view's cost to the lockstep loop, study throughput on the embedded Dask cluster,
and the cost at scale (issue 25: the in-process runner, the lockstep graph separate and
composed, and realtime composed at 1 kHz on the TR-robot, arm3, UR5 and Panda composite cases;
their law steps are in the laws group). Writes OUT/results.json and, unless --no-doc,
docs/performance.md (report.py).

``--soak [MINUTES]`` (default 30) runs only the soak instead: realtime composed at 1 kHz on the
UR5 composite case for MINUTES wall minutes (missed commands, rate and p99 jitter per minute, the
loop process's RSS at the start and the end), into OUT/soak_WAIT[_dds].json (one file per
realtime_wait and delivery); the doc takes the last soak of each from there (a full run's doc
includes them; a soak rewrites the doc of OUT/results.json).

``--source DIR`` runs the benchmarks on another source tree (DIR/<package>/<package>, e.g. a
``git archive`` of an older commit; put first on PYTHONPATH), for a before/after comparison;
such a run also stores OUT/trajectories.npz, which a later run given ``--before OUT/results.json``
compares its in-process trajectories with.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

from benchlib import ROOT, SCALE_ROBOTS, log, machine, require_namespace

HERE = Path(__file__).resolve().parent
PACKAGES = ("adaptive_control_ros", "trajectory_ros", "plant_sim_ros", "msgs_schema")
GROUPS = ("ping", "lockstep", "variants", "profile", "laws", "inprocess", "startup", "realtime",
          "live_view", "study", "scale")
SOAK_ROBOT, SOAK_RATE_HZ = "ur5", 1000.0


def _jiffies() -> tuple[int, int, int]:
    """(busy, steal, total) CPU jiffies of the whole machine (/proc/stat is not namespaced);
    steal: time the hypervisor gave this VM's vCPUs to other guests."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    total = sum(values[:8])  # guest time is counted in user already
    steal = values[7]
    return total - values[3] - values[4] - steal, steal, total


class Runner:
    def __init__(self, env: dict, out: Path):
        self.env, self.out, self.load = env, out, {}

    def run(self, name: str, script: str, *args: str) -> dict:
        """One benchmark program; its JSON, with the machine's CPU use while it ran (busy
        cores, of which this benchmark's processes)."""
        busy0, steal0, total0 = _jiffies()
        own0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.monotonic()
        proc = subprocess.run([sys.executable, str(HERE / script), *args], env=self.env,
                              stdout=subprocess.PIPE, text=True)
        wall = time.monotonic() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"{script} {' '.join(args)} failed ({proc.returncode})")
        busy1, steal1, total1 = _jiffies()
        own1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cores = os.cpu_count() or 1
        span = max(1, total1 - total0)
        busy = (busy1 - busy0) / span * cores
        steal = (steal1 - steal0) / span * cores
        own = (own1.ru_utime + own1.ru_stime - own0.ru_utime - own0.ru_stime) / wall
        self.load[name] = {"wall_s": wall, "busy_cores": busy, "benchmark_cores": own,
                           "other_cores": max(0.0, busy - own), "steal_cores": steal,
                           "loadavg": os.getloadavg()[0]}
        log(f"  [{name}: {wall:.0f} s, machine busy {busy:.2f} cores, of which others "
            f"{max(0.0, busy - own):.2f}; stolen by the hypervisor {steal:.2f}]")
        return json.loads(proc.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "bench")
    parser.add_argument("--source", type=Path, help="source tree to benchmark instead of this one")
    parser.add_argument("--label", help="what --source is, for the doc (e.g. 'commit 62b8282')")
    parser.add_argument("--before", type=Path, help="results.json of an earlier (--source) run")
    parser.add_argument("--quick", action="store_true", help="shorter runs (a smoke test)")
    parser.add_argument("--only", nargs="+", choices=GROUPS, default=GROUPS,
                        help="run only these groups (a partial run writes no doc)")
    parser.add_argument("--composed", action="store_true",
                        help="the lockstep repeat and variants with the loop nodes in one "
                             "container process (the rows and profiles of both kinds of graph, "
                             "side by side, are always run)")
    parser.add_argument("--soak", type=float, nargs="?", const=30.0, metavar="MINUTES",
                        help="only the soak: realtime composed at 1 kHz on the UR5 composite "
                             "case for MINUTES (default 30)")
    parser.add_argument("--soak-wait", choices=("timer", "spin"), default="timer",
                        help="the soak plant's realtime_wait (default timer, the plant's "
                             "default: a late tick stretches its period, the rate falls; spin: "
                             "ticks on time, a late answer waits for the next period, commands "
                             "are missed)")
    parser.add_argument("--soak-through-middleware", action="store_true",
                        help="the soak's container without --use-intra-process-comms (its "
                             "nodes' messages to each other through Fast DDS, as before issue 25)")
    parser.add_argument("--no-doc", action="store_true")
    parser.add_argument("--doc", type=Path, default=ROOT / "docs" / "performance.md")
    args = parser.parse_args()
    require_namespace()
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    if args.source:
        src = args.source.resolve()
        env["PYTHONPATH"] = os.pathsep.join([str(src / p) for p in PACKAGES] + [env.get("PYTHONPATH", "")])
    q = args.quick
    runner = Runner(env, out)
    source = str(args.source.resolve()) if args.source else "working tree"
    results = {"machine": machine(), "source": args.label or source, "quick": q,
               "composed": args.composed}
    composed = ["--composed"] if args.composed else []
    log(f"benchmarks of {results['source']} -> {out}")
    if args.soak is not None:
        soak(runner, args, results, out)
        return
    only = set(args.only)
    if "ping" in only:
        results["ping_pong"] = [runner.run(f"ring{n}_{e}", "ping_pong.py", "--processes", str(n),
                                       "--executor", e, "--messages", "500" if q else "3000")
                                for n in (2, 3) for e in ("events", "single")]
    duration = "3" if q else "10"
    if "lockstep" in only:
        results["lockstep"] = [
            runner.run("lockstep", "lockstep_graph.py", "--duration", duration,
                       "--workdir", str(out / "lockstep")),
            runner.run("lockstep_observer", "lockstep_graph.py", "--duration", duration,
                       "--observer", "--workdir", str(out / "lockstep_observer")),
            runner.run("lockstep_repeat", "lockstep_graph.py", "--duration", duration, *composed,
                       "--workdir", str(out / "lockstep_repeat")),
            # composed (issue 13): trajectory, [observer,] controller, plant in one container
            runner.run("lockstep_composed", "lockstep_graph.py", "--duration", duration,
                       "--composed", "--workdir", str(out / "lockstep_composed")),
            runner.run("lockstep_observer_composed", "lockstep_graph.py", "--duration", duration,
                       "--observer", "--composed",
                       "--workdir", str(out / "lockstep_observer_composed")),
            # issue 25: composed with intra-process delivery (as the experiments' --composed)
            runner.run("lockstep_composed_ipc", "lockstep_graph.py", "--duration", duration,
                       "--composed", "--intra-process",
                       "--workdir", str(out / "lockstep_composed_ipc")),
        ]
    if "variants" in only:
        results["lockstep_variants"] = [
            dict(runner.run("lockstep_" + key, "lockstep_graph.py", "--duration", duration, flag,
                            *composed, "--workdir", str(out / f"lockstep_{key}")), label=label)
            for key, flag, label in (
                ("trajectory_sim_time", "--trajectory-sim-time",
                 "trajectory_node with use_sim_time true (a /clock take per cycle)"),
                ("no_recorder", "--no-recorder", "no bag_recorder (a /joint_states probe instead)"),
                ("no_publish_ahead", "--no-publish-ahead",
                 "trajectory_node without publish_ahead (plant -> trajectory -> controller)"),
            )]
    if "profile" in only:
        results["lockstep_profile"] = runner.run(
            "lockstep_profile", "lockstep_graph.py", "--duration", "8" if q else "16", "--profile",
            "3" if q else "6", "--workdir", str(out / "lockstep_profile"))
        # issue 13: where the composed loop's time goes (one container process, the recorder)
        results["lockstep_profile_composed"] = runner.run(
            "lockstep_profile_composed", "lockstep_graph.py", "--duration", "8" if q else "16",
            "--profile", "3" if q else "6", "--composed",
            "--workdir", str(out / "lockstep_profile_composed"))
    if "laws" in only:
        results["law_steps"] = runner.run("law_steps", "law_steps.py", "--duration",
                                          "0.5" if q else "2", "--breakdown")
    in_process = ["--duration", "2" if q else "6", "--repeats", "1" if q else "3"]
    trajectories = out / "trajectories.npz"
    if "inprocess" in only:
        if args.source:
            runner.run("trajectories", "in_process.py", "--save", str(trajectories))
        elif args.before and (args.before.parent / "trajectories.npz").is_file():
            in_process += ["--compare", str(args.before.parent / "trajectories.npz")]
        results["in_process"] = runner.run("in_process", "in_process.py", *in_process)
    if "startup" in only:
        results["startup"] = runner.run("startup", "startup.py", "--runs", "2" if q else "4")
    if "realtime" in only:
        results["realtime"] = runner.run("realtime", "realtime.py", "--duration",
                                         "3" if q else "8", "--sleep-floor", "2" if q else "10",
                                         "--workdir", str(out / "realtime"))
        # issue 13: realtime composed, both ways of waiting; issue 25: intra-process too
        for ipc in (False, True):
            for wait in ("timer", "spin"):
                name = ("realtime_composed" + ("_ipc" if ipc else "")
                        + ("_spin" if wait == "spin" else ""))
                results[name] = runner.run(
                    name, "realtime.py", "--composed", *(["--intra-process"] if ipc else []),
                    "--wait", wait, "--duration", "3" if q else "30", "--workdir", str(out / name))
    if "scale" in only:  # issue 25: the cost against joints and parameters
        results["scale"] = scale(runner, out, q)
    if "live_view" in only:
        results["live_view"] = runner.run("live_view", "live_view_overhead.py", "--duration",
                                          "3" if q else "5", "--pairs", "2" if q else "4",
                                          "--workdir", str(out / "lockstep_live_view"))
    if "study" in only:
        results["study"] = runner.run("study", "study.py", "--trials", "4" if q else "12")
    results["load"] = runner.load
    results["machine"]["loadavg_end"] = list(os.getloadavg())
    for path in out.glob("lockstep*"):
        subprocess.run(["rm", "-rf", str(path / "bag")], check=False)  # bags are large
    (out / "results.json").write_text(json.dumps(results, indent=1))
    log(f"results in {out / 'results.json'}")
    if not args.no_doc and only == set(GROUPS):
        _write_doc(results, args, out)


def _soak_name(wait: str, through_middleware: bool) -> str:
    """OUT's file of the last soak of one configuration: soak_spin.json, soak_timer_dds.json..."""
    return f"soak_{wait}{'_dds' if through_middleware else ''}.json"


def _write_doc(results: dict, args, out: Path) -> None:
    """docs/performance.md from ``results`` and the last soak of each configuration in OUT
    (their order: when they ran)."""
    before = json.loads(args.before.read_text()) if args.before else None
    soaks = sorted((json.loads(path.read_text()) for path in out.glob("soak_*.json")),
                   key=lambda soak: soak["machine"]["date"])
    if soaks:
        results = {**results, "soaks": soaks}
    from report import write_report
    write_report(results, before, args.doc)
    log(f"report in {args.doc}")


def scale(runner: Runner, out: Path, quick: bool) -> dict:
    """The composite law of each robot of SCALE_ROBOTS: the in-process runner's real-time
    factor, the lockstep graph (with the recorder) in separate processes and composed, and
    realtime composed at 1 kHz."""
    duration = "2" if quick else "6"
    rows = {"in_process": runner.run("scale_in_process", "in_process.py", "--scale",
                                     "--duration", duration, "--repeats", "1" if quick else "3"),
            "lockstep": [], "realtime": []}
    for robot in SCALE_ROBOTS:
        for composed in (False, True):
            name = f"scale_lockstep_{robot}" + ("_composed" if composed else "")
            rows["lockstep"].append(runner.run(
                name, "lockstep_graph.py", "--robot", robot, "--duration", "3" if quick else "8",
                *(["--composed", "--intra-process"] if composed else []),
                "--workdir", str(out / name)))
        name = f"scale_realtime_{robot}"
        rows["realtime"].append(runner.run(
            name, "realtime.py", "--robot", robot, "--composed", "--intra-process",
            "--rates", "1000",
            "--duration", "3" if quick else "10", "--workdir", str(out / name)))
    return rows


def soak(runner: Runner, args, results: dict, out: Path) -> None:
    """The soak row alone (``--soak MINUTES``): OUT/soak.json, and the doc rewritten from
    OUT/results.json when a full run left one."""
    minutes = args.soak
    if minutes <= 0:
        raise SystemExit(f"--soak: {minutes:g} minutes; a positive number expected")
    log(f"soak: realtime composed {SOAK_RATE_HZ:g} Hz (realtime_wait {args.soak_wait}), "
        f"{SOAK_ROBOT} composite, {minutes:g} min")
    run = runner.run("soak", "realtime.py", "--robot", SOAK_ROBOT, "--composed",
                     *([] if args.soak_through_middleware else ["--intra-process"]), "--rates",
                     str(SOAK_RATE_HZ), "--wait", args.soak_wait, "--duration",
                     str(minutes * 60.0), "--per-minute", "--workdir", str(out / "soak"))
    soak_result = {"machine": {**results["machine"], "loadavg_end": list(os.getloadavg())},
                   "minutes": minutes, "load": runner.load["soak"], **run["runs"][0]}
    path = out / _soak_name(args.soak_wait, args.soak_through_middleware)
    path.write_text(json.dumps(soak_result, indent=1))
    log(f"soak results in {path}")
    if not args.no_doc and (out / "results.json").is_file():
        _write_doc(json.loads((out / "results.json").read_text()), args, out)


if __name__ == "__main__":
    main()
