"""The soak row's figures (scripts/benchmarks/realtime.py, report_scale.py) on made-up arrival
stamps: missed commands, per-minute rate and jitter, memory growth and the verdict."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts" / "benchmarks"))

import realtime  # noqa: E402
import report_scale  # noqa: E402

T = 1e-3


def test_a_period_without_a_command_is_missed():
    states = np.arange(10) * T
    commands = states[:-1] + 0.3 * T  # one command after each state but the last
    assert realtime._missed_commands(states, commands) == 0
    dropped = np.delete(commands, [2, 5])  # no command between states 2-3 and 5-6
    assert realtime._missed_commands(states, dropped) == 2
    doubled = np.sort(np.r_[commands, commands[4] + 0.1 * T])  # two in one period: none missed
    assert realtime._missed_commands(states, doubled) == 0


def test_minutes_give_each_whole_minute_its_rate_jitter_and_misses():
    rng = np.random.default_rng(0)
    states = np.arange(150_000) * T + rng.uniform(0, 50e-6, 150_000)  # 2.5 min, <= 50 us late
    states[90_000:90_010] += np.linspace(0, 4e-3, 10)  # a 4 ms stall in minute 2 (ramped)
    states[90_010:] += 4e-3
    commands = np.delete(states[:-1] + 0.5 * T, [70_000])  # one missed, in minute 2
    rows = realtime._minutes(states, commands, T, start=0.0)
    assert [row["minute"] for row in rows] == [1, 2]  # the half minute left out
    first, second = rows
    assert abs(first["achieved_rate_hz"] - 1000.0) < 0.01
    assert first["jitter_p99_us"] < 50.0 and first["missed_commands"] == 0
    assert second["missed_commands"] == 1
    assert second["achieved_rate_hz"] < first["achieved_rate_hz"]


def _soak(rate, jitter, missed, rss_end):
    return {"per_minute": [{"minute": 1, "achieved_rate_hz": rate, "jitter_p99_us": jitter,
                            "missed_ticks": 0, "missed_commands": missed}],
            "missed_commands": missed,
            "rss_kib": {"start": {"loop": 100_000}, "end": {"loop": rss_end},
                        "seconds_between": 60.0}}


def test_the_soak_verdict_needs_rate_jitter_no_miss_and_flat_memory():
    assert report_scale._soak_ok(_soak(999.5, 300.0, 0, 104_000))
    assert abs(report_scale._growth(_soak(999.5, 300.0, 0, 104_000)) - 0.04) < 1e-12
    assert not report_scale._soak_ok(_soak(985.0, 300.0, 0, 100_000))  # rate
    assert not report_scale._soak_ok(_soak(999.5, 1200.0, 0, 100_000))  # jitter
    assert not report_scale._soak_ok(_soak(999.5, 300.0, 1, 100_000))  # a missed command
    assert not report_scale._soak_ok(_soak(999.5, 300.0, 0, 106_000))  # memory +6 %


def _results(scale_us: float) -> dict:
    robots = {"tr_robot": (2, 3), "arm3": (3, 16), "ur5": (6, 36), "panda": (7, 50)}
    steps = [{"robot": robot, "law": law, "joints": n, "parameters": p,
              "median_us": scale_us * p * (2.0 if law in ("indirect", "composite") else 1.0)}
             for robot, (n, p) in robots.items()
             for law in ("computed_torque", "direct", "indirect", "composite", "pid")]
    steady = [{"robot": robot, "law": law, "parameters": robots[robot][1], "window_s": [4.0, 6.0],
               "repeats": 3, "exact_norm_share": 0.0, "median_us": scale_us * robots[robot][1],
               "p99_us": 2 * scale_us * robots[robot][1]}
              for robot in ("ur5", "panda") for law in ("indirect", "composite")]
    return {"law_steps": {"steps": steps, "steady": steady},
            "scale": {"in_process": {"rtf": [{"robot": r, "real_time_factor": 100.0 / p}
                                             for r, (_, p) in robots.items()]},
                      "lockstep": [{"robot": r, "composed": c, "cycles_per_s": 5000.0 / p * (2 if c else 1)}
                                   for r, (_, p) in robots.items() for c in (False, True)],
                      "realtime": [{"runs": [{"robot": r, "achieved_rate_hz": 999.0,
                                              "jitter_p99_us": 20.0 * p, "missed_commands": 0,
                                              "duration_sim_s": 10.0}]} for r, (_, p) in robots.items()]}}


def test_the_cost_table_has_a_row_per_robot_and_the_targets_their_verdicts():
    after, before = _results(0.5), _results(1.0)
    lines = report_scale.section(after, before)
    first = next(i for i, line in enumerate(lines) if line.startswith("| "))
    table = lines[first:lines.index("", first)]  # the cost table; the steady rows' follow it
    rows = {line.split(" | ")[0][2:]: line for line in table[2:]}  # after the header and rule
    assert set(rows) == {"tr_robot", "arm3", "ur5", "panda"}
    assert "| 6 | 36 | 36.0 -> **18.0** |" in rows["ur5"]  # computed torque, before -> after
    assert "72.0 -> **36.0** | 18.0 |" in rows["ur5"]  # composite, then the PID family
    assert "139 -> **139** / 278 -> **278**" in rows["ur5"]  # lockstep separate / composed
    assert rows["panda"].endswith("| 999.0, 1000, 0 |")  # realtime rate, jitter, missed
    targets = report_scale.target_rows(after, before)
    verdict = {line.split(" | ")[0]: line.rsplit(" | ", 1)[1] for line in targets}
    assert verdict["| controller step, composite on ur5, median (issue 25)"] == "yes |"  # 36 us
    assert verdict["| controller step, composite on panda, median (issue 25)"] == "**no** |"  # 50
    assert verdict["| controller step, every law on UR5 and Panda, first 2 s of the path: the "
                   "largest median (issue 25)"] == "yes |"  # 50 us
    steady = [line for line in targets if "after the start-up (sim 4-6 s" in line]
    assert [line.rsplit(" | ", 1)[1] for line in steady] == ["yes |", "yes |"]  # 18, 25 us
    assert "36.0 us -> **18.0 us**" in steady[0] and "0 % of its steps" in steady[0]
    assert verdict["| controller step, every law on UR5 and Panda, indirect and composite after "
                   "the start-up: the largest median (issue 25)"] == "yes |"  # 25 us
    steady_table = [line for line in lines[lines.index("", first) + 1:] if line.startswith("| ")]
    assert "| panda | composite | 50.0 / 100 -> **25.0 / 50** | 0 % |" in steady_table
    assert verdict["| in-process runner, UR5 composite (issue 25)"] == "**no** |"  # 2.8x
    assert verdict["| lockstep graph, UR5 composite, composed, with the recorder (issue 25)"] == "**no** |"


@pytest.mark.parametrize("intra_process", [None, True])
def test_the_soak_row_and_section_name_how_the_plant_waited(intra_process):
    """``bench.sh --soak-wait``: the row and the section say which realtime_wait ran (a soak
    of before the option: the timer), and whether the container delivered intra-process (a
    soak of before issue 25's option: through the middleware)."""
    for recorded, shown in ((None, "timer"), ("spin", "spin"), ("timer", "timer")):
        soak = dict(_soak(999.5, 300.0, 0, 100_000), minutes=1.0, achieved_rate_hz=999.5,
                    jitter_p99_us=300.0, missed_ticks=0, commands_per_state=1.0,
                    machine={"date": "2026-12-25", "nproc": 2, "cpu": "AMD EPYC",
                             "loadavg": [0.5], "loadavg_end": [0.6]},
                    load={"busy_cores": 0.9, "other_cores": 0.0, "steal_cores": 0.0})
        if recorded:
            soak["wait"] = recorded
        if intra_process:
            soak["intra_process"] = True
        nodes = "composed, intra-process" if intra_process else "composed"
        row = next(line for line in report_scale.target_rows({"soak": soak}, None)
                   if line.startswith("| soak"))
        assert f"realtime {nodes} 1 kHz (realtime_wait {shown})" in row
        assert row.endswith("| yes |")
        section = report_scale.soak_section(soak)
        assert f"realtime {nodes} 1 kHz (realtime_wait {shown})" in section[0]
        flag = "" if intra_process else " --soak-through-middleware"
        assert f"--soak-wait {shown}{flag}`" in section[1]


def test_each_configurations_last_soak_has_its_row_and_section():
    """``bench.sh --soak`` keeps one file per realtime_wait and delivery: the doc shows each,
    with its own verdict, and the account of the bound once."""
    def soak(wait, rate):
        return dict(_soak(rate, 300.0, 0, 100_000), minutes=1.0, achieved_rate_hz=rate,
                    jitter_p99_us=300.0, missed_ticks=0, commands_per_state=1.0, wait=wait,
                    intra_process=True,
                    machine={"date": "2026-12-25", "nproc": 2, "cpu": "AMD EPYC",
                             "loadavg": [0.5], "loadavg_end": [0.6]},
                    load={"busy_cores": 0.9, "other_cores": 0.0, "steal_cores": 0.0})
    results = {"soaks": [soak("spin", 999.5), soak("timer", 985.0)]}
    rows = [line for line in report_scale.target_rows(results, None) if line.startswith("| soak")]
    assert [("(realtime_wait spin)" in r, r.endswith("| yes |")) for r in rows] == [
        (True, True), (False, False)]
    assert "(realtime_wait timer)" in rows[1] and rows[1].endswith("| **no** |")
    lines = report_scale.section({**_results(0.5), **results}, None)
    assert sum(line.startswith("### Soak") for line in lines) == 2
    assert lines.count(report_scale.SOAK_BOUND) == 1
