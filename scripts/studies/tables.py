"""tables.py [--results DIR]: markdown tables of the studies' outputs (DIR/<study>/summary.json
and trials.jsonl, default results/studies), as docs/studies.md quotes them; a robust tune's
table of every run at every condition."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def records(d: Path) -> list[dict]:
    """The trial (or point) records, a tune's cases left out."""
    rows = [json.loads(line) for line in (d / "trials.jsonl").read_text().splitlines() if line]
    return [r for r in rows if r.get("kind") != "case"]


def fmt(v, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def tune_table(d: Path) -> list[str]:
    s = json.loads((d / "summary.json").read_text())
    rows = records(d)
    walls = [r["wall_s"] for r in rows if r["status"] == "ok"]
    keys = list(s["baseline"]["values"])
    out = [f"### {s['name']}\n",
           f"{s['trials_recorded']} trials ({', '.join(f'{k}: {v}' for k, v in s['status'].items())}, "
           f"baseline and compared laws included); trial wall time {min(walls):.1f}-"
           f"{max(walls):.1f} s on {len({w for r in rows for w in r['worker'].split()})} workers.\n",
           "| run | " + " | ".join(keys) + " | RMS e (window) | max e (window) | RMS effort | settling | objective |",
           "|---" * (len(keys) + 6) + "|"]
    entries = [("baseline (spec gains)", s["baseline"]), (f"best (trial {s['best']['trial']})", s["best"])]
    entries += [(f"{k} (compared)", v) for k, v in s.get("compare", {}).items()]
    for label, e in entries:
        if e["status"] != "ok":
            out.append(f"| {label} | {e['status']}: {e['reason']} |")
            continue
        vals = [fmt(e["values"].get(k), 4) for k in keys]
        out.append(f"| {label} | " + " | ".join(vals) + f" | {fmt(e['rms_position_error'])} | "
                   f"{fmt(e['max_position_error'])} | {fmt(e['rms_effort'])} | "
                   f"{fmt(e['settling_time'])} | {fmt(e['objective'])} |")
    if "best_over_baseline" in s:
        out.append(f"\nbest / baseline objective: {s['best_over_baseline']:.3g}")
    c = s.get("confirmation")
    for case in ("nominal", "worst"):
        if c and case in c:
            e = c[case]
            out.append(f"\nConfirmation through the ROS lockstep graph at the {case} case"
                       f"{' ' + str(e['condition']) if 'condition' in e else ''}: largest metric "
                       f"difference bag vs in-process {e.get('largest_difference', float('nan')):.2e} "
                       f"(tolerance {e.get('tolerance')}): "
                       f"{'ok' if e['ok'] else 'NOT ok: ' + e.get('reason', '')}")
    if s.get("note"):
        out.append(f"\n{s['note']}")
    if "at_conditions" in s:
        out += ["", f"Objective at each condition ({s['reduce']} over them):", "",
                "| condition | " + " | ".join(s["at_conditions"]) + " |",
                "|---" * (1 + len(s["at_conditions"])) + "|"]
        for i, cond in enumerate(s["conditions"]):
            cells = [fmt(v[i]) if v[i] is not None else "failed" for v in s["at_conditions"].values()]
            out.append(f"| {', '.join(f'{k} = {v:g}' for k, v in cond.items())} | "
                       + " | ".join(cells) + " |")
    refused = sorted({r["reason"].split(" = ")[0].split(":")[0]
                      for r in rows if r["status"] == "refused"})
    if refused:
        out.append(f"\nRefused (never run) on: {', '.join(refused)}.")
    return out


def sweep_table(d: Path, metric: str = "max_position_error", threshold: float = 1e-3) -> list[str]:
    s = json.loads((d / "summary.json").read_text())
    rows = records(d)
    out = [f"### {s['name']}\n",
           f"{s['points_recorded']} points ({', '.join(f'{k}: {v}' for k, v in s['status'].items())}). "
           f"Late error: max |e_j| over [{s['window'][0]:g}, {s['window'][1]:g}] s (mm):\n"]
    b_key, m_key = "joint_damping[1]", "mass_schedule[0]"
    bs = sorted({r["values"][b_key] for r in rows})
    ms = sorted({r["values"][m_key] for r in rows})
    laws = list(s["laws"])
    out.append("| b (N m s/rad) | " + " | ".join(f"{law} m={m:g}" for law in laws for m in ms) + " |")
    out.append("|---" * (1 + len(laws) * len(ms)) + "|")
    table = {(r["law"], r["values"][b_key], r["values"][m_key]): r for r in rows}
    for b in bs:
        cells = []
        for law in laws:
            for m in ms:
                r = table.get((law, b, m))
                cells.append("-" if r is None else ("failed" if r["status"] != "ok"
                                                    else f"{1e3 * r[metric]:.3g}"))
        out.append(f"| {b:g} | " + " | ".join(cells) + " |")
    out.append("")
    for law in laws:
        first = []
        for m in ms:
            above = [b for b in bs if (law, b, m) in table and (table[(law, b, m)]["status"] != "ok"
                                                               or table[(law, b, m)][metric] > threshold)]
            first.append(f"m = {m:g} kg: " + (f"b >= {above[0]:g}" if above else "never in [0, 200]"))
        out.append(f"- {law}: late error above {threshold * 1e3:g} mm from " + "; ".join(first))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--results", type=Path, default=ROOT / "results" / "studies")
    a = p.parse_args()
    for name, make in (("tune_tr_composite", tune_table), ("tr_damping_robustness", sweep_table),
                       ("arm3_pid_vs_autotuning", tune_table), ("tr_composite_robust", tune_table),
                       ("ur5_payload_nominal", tune_table), ("ur5_payload_robust", tune_table)):
        d = a.results / name
        if (d / "summary.json").is_file():
            print("\n".join(make(d)) + "\n")


if __name__ == "__main__":
    main()
