#!/usr/bin/env python3
"""Instructions per control step of the firmware under QEMU, written into
docs/performance.md (the blocks between '<!-- BEGIN firmware... -->' and
'<!-- END firmware... -->'). A benchmark, not a test: it measures and asserts
nothing.

Each scenario (pv, as, svr: their whole default runs, and pv with the
physiological beat at 70 bpm) is run by hmcl-sim with the firmware in QEMU in
lockstep (--target qemu), and its link log is read back:
every ValveCommand carries the instructions of its control step, counted by
SysTick under -icount (hal/mps2/include/hmcl/mps2/systick.hpp), so the figures
are exact and the same on every machine and every run. The step profile
image (firmware/mps2/step_profile.cpp) says where they go.

The lockstep's speed (wall clock, so it moves with the machine's load): the
60 s pv run of the QEMU tests (qemu_lockstep_pv_60s_run) on the board's two
links, the semihosting FIFOs (the default) and UART 0, one after the other.

usage: firmware_benchmark.py HMCL_SIM QEMU_IMAGE_DIR DOC.md
"""
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BUDGET = 20000  # docs/performance.md: instructions per control step, worst case (raised from 8 000 for online estimation)
# (the table's name for the run, scenario, settings)
SCENARIOS = [("pv", "pv", []), ("as", "as", []), ("svr", "svr", []),
             ("pv, physiological beat, 70 bpm", "pv", ["reference.shape=physiological", "heart_rate_bpm=70"])]


def cobs_decode(data):
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        i += 1
        out += data[i:i + code - 1]
        i += code - 1
        if code < 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def valve_commands(log_path):
    """(sequence, step_cycles, status) of every ValveCommand in a link log."""
    frames = Path(log_path).read_bytes().split(b"\x00")[:-1]
    for wire in frames:
        frame = cobs_decode(wire)
        if len(frame) >= 8 and frame[1] == 0x02:  # ValveCommand: payload at 6, step_cycles at payload + 46
            yield (int.from_bytes(frame[2:6], "little"), int.from_bytes(frame[52:56], "little"),
                   int.from_bytes(frame[48:50], "little"))


def run_scenario(sim, image, run, log):
    name, scenario, settings = run
    summary = log.with_suffix(".json")
    subprocess.run([sim, "--scenario", scenario, "--target", "qemu", "--image", image, "--log", str(log),
                    "--summary", str(summary), "--quiet"] + [a for s in settings for a in ("--set", s)], check=True)
    steps = list(valve_commands(log))
    running = [cycles for _, cycles, status in steps if status & 0x1]
    worst = max(range(len(steps)), key=lambda k: steps[k][1])
    wall = json.loads(summary.read_text())["wall_time_s"]
    return {"scenario": name, "periods": len(steps), "median": statistics.median(c for _, c, _ in steps),
            "worst": steps[worst][1], "worst_period": worst, "running_median": statistics.median(running),
            "running_worst": max(running), "first": steps[0][1], "wall_s": wall}


def lockstep_speed(sim, image, link, folder, duration_s=60):
    """The ctest's 60 s pv run on one link: the run's wall time (from its summary) and the process's."""
    summary = Path(folder) / f"speed-{link}.json"
    load = os.getloadavg()[0]
    started = time.monotonic()
    # hmcl-sim reaps QEMU, so the children's CPU time is both processes'.
    cpu_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sim, "--scenario", "pv", "--duration", str(duration_s), "--target", "qemu", "--qemu-link", link,
                    "--image", image, "--summary", str(summary), "--quiet"], check=True)
    cpu_after = resource.getrusage(resource.RUSAGE_CHILDREN)
    process_s = time.monotonic() - started
    cpu_s = (cpu_after.ru_utime + cpu_after.ru_stime) - (cpu_before.ru_utime + cpu_before.ru_stime)
    run_s = json.loads(summary.read_text())["wall_time_s"]
    return {"link": link, "duration_s": duration_s, "run_s": run_s, "process_s": process_s, "cpu_s": cpu_s,
            "load": load}


def profile(image):
    qemu = ["qemu-system-arm", "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "stdio",
            "-semihosting-config", "enable=on,target=native", "-icount", "shift=7", "-kernel", image]
    out = subprocess.run(qemu, check=True, capture_output=True, text=True, stdin=subprocess.DEVNULL).stdout
    parts = {}
    for line in out.splitlines():
        name, _, values = line.partition(": ")
        if values and all(v.isdigit() for v in values.split()):
            median, worst = values.split()
            parts[name] = (int(median), int(worst))
    return parts


def tables(results, parts):
    rows = ["| run (whole default run, 1 kHz, QEMU -icount shift=7) | periods | median | worst (period) | "
            "while running: median / worst | first step (EKF start) | vs the 20 000 budget | wall time |",
            "|---|---|---|---|---|---|---|---|"]
    for r in results:
        rows.append(f"| {r['scenario']} | {r['periods']} | {r['median']:.0f} | {r['worst']} ({r['worst_period']}) | "
                    f"{r['running_median']:.0f} / {r['running_worst']} | {r['first']} | "
                    f"{r['worst'] / BUDGET * 100:.0f} % | {r['wall_s']:.0f} s |")
    labels = [("step", "whole control step"),
              ("ekf_predict", "EKF predict (model, ∂f/∂x, F·P·Fᵀ on the pattern, Q)"),
              ("model_rates", "  of which: pressures, valve openings, flows, rates"),
              ("state_jacobian", "  of which: ∂f/∂x on its 34 non-zeros"),
              ("ekf_fuse_all", "EKF: the seven scalar fusions of a sample"),
              ("ekf_fuse_p_lv", "  one accepted fusion (P_LV)"),
              ("ekf_fuse_p1", "  the P1 fusion"),
              ("rest", "the rest: counts → Pa, supervisor, reference, FBL, valve map")]
    profile_rows = ["| part (still bench, 256 periods) | median | worst |", "|---|---|---|"]
    for key, label in labels:
        if key in parts:
            profile_rows.append(f"| {label} | {parts[key][0]} | {parts[key][1]} |")
    return {"firmware": "\n".join(rows), "firmware_profile": "\n".join(profile_rows)}


def link_table(speeds):
    labels = {"semihosting": "semihosting FIFOs (default)", "uart": "UART 0 (`--qemu-link uart`)"}
    uart = next((r for r in speeds if r["link"] == "uart"), None)
    rows = ["| pv, 60 s, firmware in QEMU in lockstep | link | real-time factor (the run, wall) | per period (wall) | "
            "per CPU second (hmcl-sim + QEMU) | whole process (QEMU start, upload: the ctest's wall time) | "
            "vs the UART link, same benchmark (whole process) | load (1 min) |",
            "|---|---|---|---|---|---|---|---|"]
    for r in speeds:
        ratio = f"{uart['process_s'] / r['process_s']:.1f}× faster" if uart and r is not uart else "—"
        rows.append(f"| `hmcl-sim --scenario pv --duration 60 --target qemu` | {labels[r['link']]} | "
                    f"{r['duration_s'] / r['run_s']:.1f}× | {r['run_s'] / (r['duration_s'] * 1000) * 1e6:.0f} µs | "
                    f"{r['duration_s'] / r['cpu_s']:.1f}× | {r['process_s']:.1f} s | {ratio} | {r['load']:.1f} |")
    return "\n".join(rows)


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sim, image_dir, doc_path = sys.argv[1:]
    image = str(Path(image_dir) / "hmcl_firmware_qemu.elf")
    with tempfile.TemporaryDirectory() as folder:
        results = [run_scenario(sim, image, run, Path(folder) / f"{i}.log") for i, run in enumerate(SCENARIOS)]
        speeds = [lockstep_speed(sim, image, link, folder) for link in ("semihosting", "uart")]
    parts = profile(str(Path(image_dir) / "hmcl_qemu_step_profile.elf"))
    for r in results:
        print(f"{r['scenario']}: {r['periods']} steps, instructions median {r['median']:.0f}, worst {r['worst']} "
              f"(period {r['worst_period']}); budget {BUDGET}")
    for r in speeds:
        print(f"pv 60 s on the {r['link']} link: {r['duration_s'] / r['run_s']:.1f}x real time, "
              f"process {r['process_s']:.1f} s (load {r['load']:.1f})")
    doc = Path(doc_path).read_text()
    import re
    for name, text in {**tables(results, parts), "firmware_link": link_table(speeds)}.items():
        doc, n = re.subn(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)",
                         lambda m: m.group(1) + text + "\n" + m.group(2), doc, flags=re.S)
        if n != 1:
            sys.exit(f"{doc_path} has no '<!-- BEGIN {name} -->' block")
    Path(doc_path).write_text(doc)
    print(f"updated {doc_path}")


if __name__ == "__main__":
    main()
