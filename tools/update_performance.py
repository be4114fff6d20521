#!/usr/bin/env python3
"""Render Google Benchmark JSON output into the tables of docs/performance.md
(the blocks between '<!-- BEGIN name -->' and '<!-- END name -->').

usage: update_performance.py BENCH.json DOC.md
"""
import json
import platform
import re
import sys


def load(path):
    with open(path) as f:
        data = json.load(f)
    return data["context"], {b["name"]: b for b in data["benchmarks"] if b.get("run_type", "iteration") == "iteration"}


def step_table(b):
    rows = ["| what | float (ns) | double (ns) | per second (float) |", "|---|---|---|---|"]
    for label, name in [("whole control step (EKF, supervisor, reference, FBL, valve map)", "BM_ControlStep"),
                        ("EKF: predict + 7 sequential fusions", "BM_EkfPredictAndFuse"),
                        ("FBL controller (cascade + eq. 63)", "BM_FblController")]:
        f, d = b.get(f"{name}<float>"), b.get(f"{name}<double>")
        if not f or not d:
            continue
        rows.append(f"| {label} | {f['cpu_time']:.0f} | {d['cpu_time']:.0f} | {1e9 / f['cpu_time'] / 1e6:.2f} M |")
    return "\n".join(rows)


def rtf_table(b):
    rows = ["| run (pv, 60 s, 1 kHz control) | plant | real-time factor (wall) | per CPU second | vs the CVODE plant, same run (CPU) | plant steps per period |",
            "|---|---|---|---|---|---|"]
    for label, name, reference in [
            ("closed loop, double core, no output files", "BM_ClosedLoopPv60s", "BM_ClosedLoopPv60sCvode"),
            ("closed loop, double core, no output files", "BM_ClosedLoopPv60sCvode", None),
            ("closed loop, double core, no output files", "BM_ClosedLoopPv60sArkodeErk", "BM_ClosedLoopPv60sCvode"),
            ("closed loop, double core, `--csv`", "BM_ClosedLoopPv60sCsv", "BM_ClosedLoopPv60sCvodeCsv"),
            ("closed loop, double core, `--csv`", "BM_ClosedLoopPv60sCvodeCsv", None),
            ("closed loop, float core, no output files", "BM_ClosedLoopPv60sFloatCore", None),
            ("open loop (issue 2 drive), no output files", "BM_OpenLoopPv60s", "BM_OpenLoopPv60sCvode"),
            ("open loop (issue 2 drive), no output files", "BM_OpenLoopPv60sCvode", None)]:
        r = b.get(name + "/iterations:3")
        if not r:
            continue
        plant = "cvode" if "Cvode" in name else "arkode_erk" if "Arkode" in name else "rk4 (default)"
        ref = b.get(reference + "/iterations:3") if reference else None
        # Simulated seconds per second of the process's CPU time: what a shared machine's load does not move.
        cpu_rtf = 60.0 / (r["cpu_time"] / 1e3)
        ratio = f"{ref['cpu_time'] / r['cpu_time']:.2f}×" if ref else "—"
        rows.append(f"| {label} | {plant} | {r['real_time_factor']:.0f}× | {cpu_rtf:.0f}× | {ratio} | {r['plant_steps_per_period']:.2f} |")
    return "\n".join(rows)


def integrators_table(b):
    rows = ["| plant.integrator | worst pressure error (mmHg) | worst V_LV error (ml) | ideal valves only: pressure (mmHg) / V_LV (ml) | plant µs per period | vs cvode rtol 1e-6 | steps / right-hand sides per period |",
            "|---|---|---|---|---|---|---|"]
    cvode = b.get("BM_PlantIntegrator/cvode_rtol_1e-6/iterations:1")
    labels = {"rk4": "rk4 (default)", "rk4_4_substeps": "rk4, 4 substeps", "cvode_rtol_1e-6": "cvode, rtol 1e-6 (its default)",
              "cvode_rtol_1e-7": "cvode, rtol 1e-7", "arkode_erk_rtol_1e-6": "arkode_erk, rtol 1e-6"}
    for name, r in b.items():
        if not name.startswith("BM_PlantIntegrator/"):
            continue
        key = name.split("/")[1]
        ratio = f"{cvode['plant_us_per_period'] / r['plant_us_per_period']:.1f}× faster" if cvode else "—"
        if cvode is r:
            ratio = "1×"
        rows.append(f"| {labels.get(key, key)} | {r['worst_pressure_error_mmhg']:.4f} | {r['worst_v_lv_error_ml']:.5f} | "
                    f"{r['worst_pressure_error_ideal_mmhg']:.4f} / {r['worst_v_lv_error_ideal_ml']:.5f} | "
                    f"{r['plant_us_per_period']:.2f} | {ratio} | {r['steps_per_period']:.2f} / {r['rhs_per_period']:.2f} |")
    return "\n".join(rows)


def tolerance_table(b):
    rows = ["| plant setting | worst pressure error vs rtol 1e-10 (mmHg) | closed-loop steps per period | closed-loop real-time factor |",
            "|---|---|---|---|"]
    for name, r in b.items():
        if not name.startswith("BM_PlantTolerance/"):
            continue
        label = name.split("/")[1].replace("_", " ").replace("rtol ", "rtol ")
        rows.append(f"| {label} | {r['worst_pressure_error_mmhg']:.3f} | {r['closed_loop_steps_per_period']:.2f} | "
                    f"{r['closed_loop_real_time_factor']:.0f}× |")
    return "\n".join(rows)


def replay_table(b):
    rows = ["| log (pv, 60 s, float core) replayed with --check, no CSV | frames per second (wall) | periods per second (wall) | per period (wall) | periods per CPU second | vs one thread, same run (wall) |",
            "|---|---|---|---|---|---|"]
    one = b.get("BM_ReplayPv60s/iterations:10")
    for label, name in [("one thread (default): decode + EKF + controller + compare", "BM_ReplayPv60s/iterations:10"),
                        ("`--pipelined`: decoding on a second thread", "BM_ReplayPv60sPipelined/iterations:10")]:
        r = b.get(name)
        if r:
            ratio = f"{r['periods_per_s'] / one['periods_per_s']:.2f}×" if one else "—"
            per_cpu = 60000.0 / (r["cpu_time"] / 1e3)  # (both threads' CPU time, pipelined)
            rows.append(f"| {label} | {r['frames_per_s'] / 1e6:.2f} M | "
                        f"{r['periods_per_s'] / 1e6:.2f} M | {1e9 / r['periods_per_s']:.0f} ns | {per_cpu / 1e6:.2f} M | {ratio} |")
    return "\n".join(rows)


def decode_table(b):
    rows = ["| one period's two frames (SensorSample 23 B + ValveCommand 58 B unstuffed) | ns |", "|---|---|"]
    for label, name in [("whole decode (COBS, CRC, header, fields)", "BM_DecodePeriodFrames"),
                        ("of which COBS", "BM_CobsDecodePeriodFrames"), ("of which CRC-16", "BM_Crc16PeriodFrames")]:
        r = b.get(name)
        if r:
            rows.append(f"| {label} | {r['cpu_time']:.0f} |")
    return "\n".join(rows)


def machine(context):
    return (f"{context.get('num_cpus')} × {context.get('mhz_per_cpu')} MHz, {platform.system()} {platform.machine()}, "
            f"load {', '.join(f'{x:.2f}' for x in context.get('load_avg', []))}, run {context.get('date')}")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    context, benchmarks = load(sys.argv[1])
    tables = {"machine": machine(context), "step": step_table(benchmarks), "rtf": rtf_table(benchmarks),
              "tolerance": tolerance_table(benchmarks), "replay": replay_table(benchmarks),
              "integrators": integrators_table(benchmarks), "decode": decode_table(benchmarks)}
    with open(sys.argv[2]) as f:
        doc = f.read()
    for name, text in tables.items():
        if text.count("\n") < 2 and text.startswith("|"):
            continue  # no rows measured in this run (e.g. --benchmark_filter): keep the old table
        doc = re.sub(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", lambda m: m.group(1) + text + "\n" + m.group(2),
                     doc, flags=re.S)
    with open(sys.argv[2], "w") as f:
        f.write(doc)
    print(f"updated {sys.argv[2]}")


if __name__ == "__main__":
    main()
