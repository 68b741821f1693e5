"""The cost at scale in docs/performance.md (issue 25): the targets' rows and the table of cost
against joints and parameters (TR-robot 2 / arm3 3 / UR5 6 / Panda 7 joints), from run_all.py's
``law_steps`` (every law on every robot), ``scale`` (in-process, lockstep separate and composed,
realtime composed at 1 kHz of the composite case) and ``soak`` results.
"""
from __future__ import annotations

from typing import Optional

ARMS = ("ur5", "panda")
TARGETS = {
    "composite_step_us": 40.0,  # UR5 and Panda composite law step, median
    "every_law_us": 60.0,  # every law on both arms, median
    "in_process_ur5": 15.0,  # x real time, UR5 composite
    "lockstep_ur5_composed": 800.0,  # cycles/s with the recorder
    "realtime_rate": 990.0,  # Hz at 1 kHz
    "realtime_jitter_us": 1000.0,  # p99 period jitter
    "soak_memory_growth": 0.05,  # RSS end / start - 1
}
LAWS = ("computed_torque", "direct", "indirect", "composite")


def _met(ok: bool) -> str:
    return "yes" if ok else "**no**"


def _ba(after: Optional[float], before: Optional[float], digits: int, unit: str = "") -> str:
    if after is None:
        return "n/a"
    text = f"{after:,.{digits}f}{unit}"
    return text if before is None else f"{before:,.{digits}f}{unit} -> **{text}**"


def _step(results: Optional[dict], robot: str, law: str) -> Optional[dict]:
    for row in (results or {}).get("law_steps", {}).get("steps", []):
        if row["robot"] == robot and row["law"] == law:
            return row
    return None


def _steady(results: Optional[dict], robot: str, law: str) -> Optional[dict]:
    """The law's step on the arm over law_steps' steady window (after the start-up)."""
    for row in (results or {}).get("law_steps", {}).get("steady", []):
        if row["robot"] == robot and row["law"] == law:
            return row
    return None


def _median(results, robot, law) -> Optional[float]:
    row = _step(results, robot, law)
    return None if row is None else row["median_us"]


def _scale_row(results: Optional[dict], kind: str, robot: str, composed: bool = True) -> Optional[dict]:
    """The scale group's in-process, lockstep or realtime row of ``robot``."""
    scale = (results or {}).get("scale") or {}
    if kind == "in_process":
        rows = (scale.get("in_process") or {}).get("rtf", [])
        return next((row for row in rows if row["robot"] == robot), None)
    if kind == "lockstep":
        return next((row for row in scale.get("lockstep", [])
                     if row["robot"] == robot and row["composed"] == composed), None)
    return next((run for row in scale.get("realtime", []) for run in row["runs"]
                 if run.get("robot") == robot), None)


def _get(row: Optional[dict], key: str) -> Optional[float]:
    return None if row is None else row.get(key)


def target_rows(r: dict, b: Optional[dict]) -> list[str]:
    """The rows of issue 25's targets (the summary table's format)."""
    lines = []
    add = lines.append
    if any(_step(r, arm, "composite") for arm in ARMS):
        for arm in ARMS:
            value = _median(r, arm, "composite")
            if value is not None:
                add(f"| controller step, composite on {arm}, median (issue 25) | <= "
                    f"{TARGETS['composite_step_us']:.0f} us | "
                    f"{_ba(value, _median(b, arm, 'composite'), 1, ' us')} | "
                    f"{_met(value <= TARGETS['composite_step_us'])} |")
        arm_rows = [row for row in r["law_steps"]["steps"] if row["robot"] in ARMS]
        add(_every_law_row(arm_rows, "first 2 s of the path"))
        for arm in ARMS:
            row = _steady(r, arm, "composite")
            if row is not None:
                window = "-".join(f"{t:g}" for t in row["window_s"])
                add(f"| controller step, composite on {arm}, median after the start-up (sim "
                    f"{window} s; the exact norm of P on {100 * row['exact_norm_share']:.0f} % of its "
                    f"steps) (issue 25) | <= {TARGETS['composite_step_us']:.0f} us | "
                    f"{_ba(row['median_us'], _get(_steady(b, arm, 'composite'), 'median_us'), 1, ' us')} | "
                    f"{_met(row['median_us'] <= TARGETS['composite_step_us'])} |")
        steady = [row for row in r["law_steps"].get("steady", []) if row["robot"] in ARMS]
        if steady:
            replaced = {(row["robot"], row["law"]) for row in steady}
            add(_every_law_row([row for row in arm_rows if (row["robot"], row["law"]) not in replaced]
                               + steady, "indirect and composite after the start-up"))
    ip = _scale_row(r, "in_process", "ur5")
    if ip:
        add(f"| in-process runner, UR5 composite (issue 25) | >= {TARGETS['in_process_ur5']:.0f}x "
            f"real time | {_ba(ip['real_time_factor'], _get(_scale_row(b, 'in_process', 'ur5'), 'real_time_factor'), 2, 'x')} | "
            f"{_met(ip['real_time_factor'] >= TARGETS['in_process_ur5'])} |")
    lock = _scale_row(r, "lockstep", "ur5", composed=True)
    if lock:
        add(f"| lockstep graph, UR5 composite, {_composed(lock)}, with the recorder (issue 25) | >= "
            f"{TARGETS['lockstep_ur5_composed']:.0f} cycles/s | "
            f"{_ba(lock['cycles_per_s'], _get(_scale_row(b, 'lockstep', 'ur5', True), 'cycles_per_s'), 0)} | "
            f"{_met(lock['cycles_per_s'] >= TARGETS['lockstep_ur5_composed'])} |")
    rt = _scale_row(r, "realtime", "ur5")
    if rt:
        add(f"| realtime {_composed(rt)} 1 kHz, UR5 composite, {rt['duration_sim_s']:g} s: achieved rate, "
            f"p99 period jitter, missed commands (issue 25) | >= {TARGETS['realtime_rate']:.0f} Hz, "
            f"< {TARGETS['realtime_jitter_us'] / 1000:g} ms | {rt['achieved_rate_hz']:.1f} Hz, "
            f"{rt['jitter_p99_us']:.0f} us, {rt.get('missed_commands', 'n/a')} | "
            f"{_met(_realtime_ok(rt))} |")
    for soak in _soaks(r):
        growth = _growth(soak)
        add(f"| soak: realtime {_composed(soak)} 1 kHz (realtime_wait {_wait_mode(soak)}), UR5 composite, {soak['minutes']:g} "
            f"min ({soak['machine']['date']}): "
            f"worst minute's rate and p99 jitter, missed commands (watchdog outages after the "
            f"first command), memory growth (issue 25) | "
            f">= {TARGETS['realtime_rate']:.0f} Hz, < {TARGETS['realtime_jitter_us'] / 1000:g} ms "
            f"every minute, none missed, < {100 * TARGETS['soak_memory_growth']:.0f} % | "
            f"{_worst_minute(soak)}, {soak['missed_commands']} "
            f"({soak.get('watchdog_outages', 'n/a')}), "
            f"{'n/a' if growth is None else f'{100 * growth:+.1f} %'} | "
            f"{_met(_soak_ok(soak))} |")
    return lines


def _every_law_row(rows: list[dict], window: str) -> str:
    worst = max(rows, key=lambda row: row["median_us"])
    within = sum(row["median_us"] <= TARGETS["every_law_us"] for row in rows)
    return (f"| controller step, every law on UR5 and Panda, {window}: the largest median "
            f"(issue 25) | <= {TARGETS['every_law_us']:.0f} us | {worst['median_us']:.1f} us "
            f"({worst['law']} on {worst['robot']}; {within} of {len(rows)} within) | "
            f"{_met(worst['median_us'] <= TARGETS['every_law_us'])} |")


def _composed(row: dict) -> str:
    """``composed`` or ``composed, intra-process`` (the container's --use-intra-process-comms)."""
    return "composed, intra-process" if row.get("intra_process") else "composed"


def _realtime_ok(run: dict) -> bool:
    return (run["achieved_rate_hz"] >= TARGETS["realtime_rate"]
            and run["jitter_p99_us"] < TARGETS["realtime_jitter_us"])


def _wait_mode(soak: dict) -> str:
    """How the soak's plant waited for its ticks, its realtime_wait (soaks before --soak-wait:
    its timer)."""
    return soak.get("wait", "timer")


def _growth(soak: dict) -> Optional[float]:
    """The largest relative RSS growth of the loop's processes from start to end."""
    rss = soak.get("rss_kib")
    if not rss:
        return None
    return max(rss["end"][k] / rss["start"][k] - 1.0 for k in rss["start"])


def _worst_minute(soak: dict) -> str:
    minutes = soak.get("per_minute") or []
    if not minutes:
        return "no whole minute"
    rate = min(m["achieved_rate_hz"] for m in minutes)
    jitter = max(m["jitter_p99_us"] for m in minutes)
    return f"{rate:.1f} Hz, {jitter:.0f} us"


def _soak_ok(soak: dict) -> bool:
    minutes = soak.get("per_minute") or []
    growth = _growth(soak)
    return (bool(minutes) and all(m["achieved_rate_hz"] >= TARGETS["realtime_rate"]
                                  and m["jitter_p99_us"] < TARGETS["realtime_jitter_us"]
                                  and m["missed_commands"] == 0 for m in minutes)
            and soak["missed_commands"] == 0 and growth is not None
            and growth < TARGETS["soak_memory_growth"])


def section(r: dict, b: Optional[dict]) -> list[str]:
    """The cost at scale: one row per robot, and the soak's minutes."""
    robots = [robot for robot in ("tr_robot", "arm3", "ur5", "panda") if _step(r, robot, "composite")]
    if not robots:
        return []
    lines = []
    add = lines.append
    add("## The cost at scale (issue 25)\n")
    add("The same figures on the TR-robot (2 joints), arm3 (3), the UR5 (6) and the Panda (7): the "
        "law steps of section 3 (median, us; `law_steps.py`), the composite case's in-process "
        "real-time factor (`in_process.py --scale`: run_closed_loop, 6 s, fastest of 3), its "
        "lockstep graph with the recorder in separate processes and composed (`lockstep_graph.py "
        "--robot`, cycles per wall second) and realtime composed at 1 kHz (`realtime.py --robot "
        "--composed --rates 1000`: achieved rate, p99 period jitter, periods without a command); "
        "composed runs with the container's intra-process delivery (`--intra-process`) where the "
        "row says so, as the experiments' --composed does since issue 25. "
        "Cases: each robot's package configs (TR-robot: tr_robot.yaml, tr_circle, tr_*.yaml; "
        "arm3: arm3_choi.yaml, arm_lines, the laws' defaults; UR5 and Panda: ur5.yaml / "
        "panda.yaml, their fourier paths, ur5_*.yaml / panda_*.yaml). PID family: the largest "
        "median of pid, autotuning_pid, robust, self_tuning. `before -> after` where a before "
        "run is given.\n")
    add("| robot | joints | parameters | " + " | ".join(LAWS) + " | PID family | in-process "
        "(x real time) | lockstep separate / composed (cycles/s) | realtime 1 kHz composed (Hz, "
        "p99 jitter us, missed) |")
    add("|---|---:|---:|" + "---:|" * len(LAWS) + "---:|---:|---:|---:|")
    for robot in robots:
        comp = _step(r, robot, "composite")
        cells = [robot, str(comp.get("joints", "")), str(comp["parameters"])]
        cells += [_ba(_median(r, robot, law), _median(b, robot, law), 1) for law in LAWS]
        pid = [row["median_us"] for row in r["law_steps"]["steps"]
               if row["robot"] == robot and row["law"] not in LAWS]
        cells.append(f"{max(pid):.1f}" if pid else "-")
        ip = _scale_row(r, "in_process", robot)
        cells.append(_ba(_get(ip, "real_time_factor"),
                         _get(_scale_row(b, "in_process", robot), "real_time_factor"), 1))
        sep, com = (_scale_row(r, "lockstep", robot, c) for c in (False, True))
        bsep, bcom = (_scale_row(b, "lockstep", robot, c) for c in (False, True))
        cells.append(f"{_ba(_get(sep, 'cycles_per_s'), _get(bsep, 'cycles_per_s'), 0)} / "
                     f"{_ba(_get(com, 'cycles_per_s'), _get(bcom, 'cycles_per_s'), 0)}")
        rt = _scale_row(r, "realtime", robot)
        cells.append("n/a" if rt is None else
                     f"{rt['achieved_rate_hz']:.1f}, {rt['jitter_p99_us']:.0f}, "
                     f"{rt.get('missed_commands', 'n/a')}")
        add("| " + " | ".join(cells) + " |")
    add("")
    steady = r["law_steps"].get("steady", [])
    if steady:
        window = "-".join(f"{t:g}" for t in steady[0]["window_s"])
        add(f"The steps with a gain matrix on the arms after the start-up (`law_steps.py`: sim "
            f"{window} s of the same runs, fastest of {steady[0]['repeats']} replays). ||P|| is "
            "tracked within 1e-13 above its exact value (`estimation/top_eigenvalue.py`): "
            "Lanczos from the last step's Ritz vector and Temple's bound in O(p^2); where the "
            "top eigenvalues of P cluster, a shifted Cholesky certificate (one factorisation "
            "of p^3 / 3 flops and Temple's bound on its inverse where the bound of the second "
            "eigenvalue lies below the first, else two factorisations; against 4 p^3 / 3 and a "
            "multisection for the exact solve). From P(0) = I that is nearly every step of the "
            "first 2-3 s, where BGF holds 15-45 eigenvalues within 1e-3 of k0: the table above "
            "(first 2 s) is that start-up.\n")
        add("| robot | law | median / p99 (us) | steps with the exact norm of P |")
        add("|---|---|---:|---:|")
        for row in steady:
            before = _steady(b, row["robot"], row["law"])
            cell = f"{row['median_us']:.1f} / {row['p99_us']:.0f}"
            if before is not None:
                cell = f"{before['median_us']:.1f} / {before['p99_us']:.0f} -> **{cell}**"
            add(f"| {row['robot']} | {row['law']} | {cell} | "
                f"{100 * row['exact_norm_share']:.0f} % |")
        add("")
    parts = [(robot, _scale_row(r, "in_process", robot)) for robot in robots]
    parts = [(robot, row["breakdown"]) for robot, row in parts if row and "breakdown" in row]
    if parts:
        names = list(parts[0][1]["us_per_step"])
        add("Where an in-process step's time goes (mean us per 1 ms step, each part timed alone "
            "on a 2 s run of the composite case; `in_process.py --scale`):\n")
        add("| robot | " + " | ".join(names) + " | total |")
        add("|---|" + "---:|" * (len(names) + 1))
        for robot, bd in parts:
            add(f"| {robot} | " + " | ".join(f"{bd['us_per_step'][k]:.0f}" for k in names)
                + f" | {bd['total_us_per_step']:.0f} |")
        add("")
    soaks = _soaks(r)
    for soak in soaks:
        lines += soak_section(soak)
    if soaks:
        lines += [SOAK_BOUND, ""]
    return lines


def _soaks(results: dict) -> list[dict]:
    """The soaks of ``results``: the last of each configuration (``soaks``), or one (``soak``,
    results of before the configurations were kept apart)."""
    return results.get("soaks") or ([results["soak"]] if results.get("soak") else [])


def soak_section(soak: dict) -> list[str]:
    """The soak's minutes and memory (``run_all.py --soak``)."""
    m = soak["machine"]
    lines = [f"### Soak: realtime {_composed(soak)} 1 kHz (realtime_wait {_wait_mode(soak)}), UR5 composite, "
             f"{soak['minutes']:g} minutes\n",
             f"`bash scripts/bench.sh --soak {soak['minutes']:g} --soak-wait "
             f"{_wait_mode(soak)}{'' if soak.get('intra_process') else ' --soak-through-middleware'}` on {m['date']} ({m['nproc']} "
             f"cores, {m['cpu']}; load average {m['loadavg'][0]:.2f} at the start, "
             f"{m['loadavg_end'][0]:.2f} at the end; machine busy {soak['load']['busy_cores']:.2f} "
             f"cores, of which others {soak['load']['other_cores']:.2f}, stolen "
             f"{soak['load']['steal_cores']:.2f}). Over the whole run: "
             f"{soak['achieved_rate_hz']:.1f} Hz, p99 jitter {soak['jitter_p99_us']:.0f} us, "
             f"{soak['missed_ticks']} missed ticks, {soak['missed_commands']} periods without a "
             f"command, {soak['commands_per_state']:.4f} commands per state, "
             f"{soak.get('watchdog_outages', 'n/a')} watchdog outages after the first command"
             + ("; stopped at the wall limit, its sim time behind the wall clock (missed ticks)"
                if soak.get("wall_limited") else "") + ".\n",
             "| minute | rate (Hz) | p99 jitter (us) | missed ticks | missed commands |",
             "|---:|---:|---:|---:|---:|"]
    for row in soak.get("per_minute") or []:
        lines.append(f"| {row['minute']} | {row['achieved_rate_hz']:.1f} | "
                     f"{row['jitter_p99_us']:.0f} | {row['missed_ticks']} | "
                     f"{row['missed_commands']} |")
    rss = soak.get("rss_kib")
    if rss:
        lines.append("")
        lines.append(f"Resident memory over {rss['seconds_between']:.0f} s: " + "; ".join(
            f"{k} {rss['start'][k] / 1024:.1f} -> {rss['end'][k] / 1024:.1f} MiB "
            f"({100 * (rss['end'][k] / rss['start'][k] - 1):+.1f} %)" for k in rss["start"]) + ".")
    lines.append("")
    return lines


SOAK_BOUND = (
    "What bounds the rate (2026-12-25, same machine, the UR5 composite composed at 1 kHz). "
    "Through the middleware (30 s runs alternated timer, spin, timer, spin; `realtime.py --robot "
    "ur5 --composed --wait`): with the plant's rclpy timer 987.8 and 980.0 Hz, p99 jitter 880 "
    "and 952 us, no period without a command, the container at 0.74-0.78 cores; polling "
    "(realtime_wait spin) 999.6 and 998.6 Hz, p99 581 and 606 us, but 82 and 143 periods without "
    "a command (of about 30,000), at 0.83-0.87 cores. The loop's process spent 0.73-0.87 ms of "
    "CPU in each 1 ms period, of which the law's step is 45-70 us and MuJoCo's 6 us; the rest was "
    "rclpy's publishing, taking and dispatching of the three nodes' messages. A timer tick that "
    "comes late stretches its period (missed ticks, the rate falls); a polled tick on time left "
    "the controller's answer, a message still to be taken, to the next period (missed commands). "
    "Asynchronous publication (RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS, 20 s runs alternated, "
    "timer wait) was worse: 983.0 and 983.8 Hz and 105 and 117 periods without a command, "
    "against 995.4 and 996.2 Hz and none synchronous. With the container's intra-process "
    "delivery (`--intra-process`, 15 s runs alternated with the middleware, timer wait): 994.6 "
    "and 994.6 Hz, p99 558 and 683 us, the container at 0.57-0.61 cores, against 991.8 and "
    "993.1 Hz, p99 804 and 770 us, 0.70-0.71 cores; and polling, intra-process, the "
    "controller's answer runs in the same period as the tick that it answers (the deliveries "
    "follow the tick before the executor is called again), so no command is left to the next "
    "period. The two 30-minute soaks of 2026-12-25 above, both intra-process: polling met every "
    "target (others' work 0.00 cores); the timer kept every minute's p99 under 1 ms and missed "
    "no command, but 5 of 30 minutes ran at 984-988 Hz while other work on the machine took "
    "0.23 cores: a late wake-up still stretches a timer's period. So the soak's targets hold "
    "with realtime_wait spin; the timer, the plant's default at 0.61 against 0.74 cores, stays "
    "a few Hz short on a busy machine.")
