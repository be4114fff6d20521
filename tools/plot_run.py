#!/usr/bin/env python3
"""Plot one hmcl-sim run: pressures, LV volume, the P–V loop, one beat's waveforms and the path resistances.

usage: plot_run.py --csv RUN.csv --out RUN.png [--title NAME] [--last-beats N]
                   [--targets TARGETS.json] [--summary SUMMARY.json] [--quiet]
The CSV is hmcl-sim's (one row per control period, units in the column names).
TARGETS.json is an object of hemodynamic targets, or a scenario holding one as
"targets": keys heart_rate_bpm, co_l_min, map_mmhg, sbp_mmhg, dbp_mmhg,
systolic_fraction (any subset; others are ignored). SUMMARY.json is hmcl-sim's
--summary of the same run: its waveform figures are written beside the beat.
"""
import argparse
import csv
import json
import math
import sys

# The targets the beat panel marks (docs/formats.md, "Plot").
TARGET_KEYS = ("heart_rate_bpm", "co_l_min", "map_mmhg", "sbp_mmhg", "dbp_mmhg", "systolic_fraction")


def read_targets(path):
    """The targets of `path`: a plain object, or a scenario's "targets"."""
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"plot_run.py: error: cannot read targets {path}: {e}")
    if isinstance(doc, dict) and isinstance(doc.get("targets"), dict):
        doc = doc["targets"]
    if not isinstance(doc, dict):
        sys.exit(f"plot_run.py: error: {path}: targets must be a JSON object")
    targets = {}
    for key in TARGET_KEYS:
        if key in doc:
            value = doc[key]
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                sys.exit(f"plot_run.py: error: {path}: target {key} must be a number")
            targets[key] = float(value)
    return targets


def last_complete_beat(beats):
    """Row indices of the last beat the CSV holds completely (the next one has begun)."""
    last = max(beats)
    rows = [i for i, b in enumerate(beats) if b == last - 1]
    if not rows:  # a single beat: show what there is
        rows = [i for i, b in enumerate(beats) if b == last]
    return rows


def plot_beat(fig, grid_row, c, targets, summary):
    """One beat's pressures and heart-valve flows, and its P–V loop, with the targets marked."""
    rows = last_complete_beat(c["beat"])
    t0 = c["t_s"][rows[0]]
    t = [1e3 * (c["t_s"][i] - t0) for i in rows]
    a = fig.add_subplot(grid_row[0])
    a.plot(t, [c["p_lv_mmhg"][i] for i in rows], label="P_LV", lw=1.0)
    a.plot(t, [c["p_ao_mmhg"][i] for i in rows], label="P_AO", lw=1.0)
    a.plot(t, [c["p_la_mmhg"][i] for i in rows], label="P_LA", lw=1.0)
    for key, label, style in (("sbp_mmhg", "SBP", ":"), ("map_mmhg", "MAP", "-."), ("dbp_mmhg", "DBP", "--")):
        if key in targets:
            a.axhline(targets[key], color="grey", ls=style, lw=0.8, label=f"target {label} {targets[key]:g}")
    flows = a.twinx()
    flows.plot(t, [c["q_aortic_ml_s"][i] for i in rows], color="C3", lw=0.8, alpha=0.7, label="Q aortic")
    flows.plot(t, [c["q_mitral_ml_s"][i] for i in rows], color="C4", lw=0.8, alpha=0.7, label="Q mitral")
    flows.set_ylabel("heart-valve flow (ml/s)")
    # Where the targets put the end of ejection: the aortic valve's opening
    # plus systolic_fraction of the target's (or the beat's) period.
    opening = next((k for k, i in enumerate(rows) if c["q_aortic_ml_s"][i] > 1.0), None)
    if "systolic_fraction" in targets and opening is not None:
        period_ms = 6e4 / targets["heart_rate_bpm"] if "heart_rate_bpm" in targets else t[-1] - t[0]
        end = t[opening] + targets["systolic_fraction"] * period_ms
        a.axvline(end, color="grey", ls=":", lw=0.8, label=f"target end of ejection ({targets['systolic_fraction']:g})")
    a.set_xlabel(f"time in the beat (ms; beat {int(c['beat'][rows[0]])})")
    a.set_ylabel("pressure (mmHg, gauge)")
    handles = a.get_legend_handles_labels()[0] + flows.get_legend_handles_labels()[0]
    a.legend(handles=handles, loc="upper right", fontsize="small")
    a.set_title("one beat: pressures and heart-valve flows")
    a.grid(alpha=0.3)
    if summary:
        lines = [f"{label} {summary[key]:.{digits}f}{unit}" for key, label, digits, unit in (
            ("ejection_ms", "ejection", 0, " ms"), ("isovolumic_contraction_ms", "IVC", 0, " ms"),
            ("isovolumic_relaxation_ms", "IVR", 0, " ms"),
            ("peak_aortic_flow_percent_of_ejection", "peak Q_AO at", 0, " %"),
            ("peak_p_lv_percent_of_ejection", "peak P_LV at", 0, " %"),
            ("systolic_fraction", "systolic", 2, ""), ("co_l_min", "CO", 2, " L/min"))
            if isinstance(summary.get(key), (int, float))]
        a.text(0.01, 0.98, "\n".join(lines), transform=a.transAxes, va="top", fontsize="x-small",
               bbox={"facecolor": "white", "alpha": 0.7, "lw": 0})

    a = fig.add_subplot(grid_row[1])
    a.plot([c["v_lv_ml"][i] for i in rows], [c["p_lv_mmhg"][i] for i in rows], lw=1.0)
    for key, label, style in (("sbp_mmhg", "SBP", ":"), ("dbp_mmhg", "DBP", "--")):
        if key in targets:
            a.axhline(targets[key], color="grey", ls=style, lw=0.8, label=f"target {label}")
    if "co_l_min" in targets and "heart_rate_bpm" in targets:
        # The target's stroke volume, drawn from the beat's end-systolic volume.
        sv = 1e3 * targets["co_l_min"] / targets["heart_rate_bpm"]
        v_es = min(c["v_lv_ml"][i] for i in rows)
        a.axvspan(v_es, v_es + sv, color="grey", alpha=0.12, label=f"target SV {sv:.1f} ml")
    a.set_xlabel("V_LV (ml)")
    a.set_ylabel("P_LV (mmHg)")
    a.set_title("the beat's P–V loop")
    if a.get_legend_handles_labels()[0]:
        a.legend(loc="upper right", fontsize="small")
    a.grid(alpha=0.3)


# The bench's true path resistances and the estimator's, as (label, true, estimate) columns.
RESISTANCES = [(label, f"r_{key}_dyn_s_cm5", f"r_{key}_estimate_dyn_s_cm5")
               for label, key in (("R_AO", "ao"), ("R_sys", "sys"), ("R_mitral", "mitral"))]


def read_columns(path, names, optional=()):
    """The columns `names` (all required) and those of `optional` the CSV has."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [n for n in names if n not in (reader.fieldnames or [])]
        if missing:
            sys.exit(f"plot_run.py: error: {path} lacks columns {', '.join(missing)}")
        names = list(names) + [n for n in optional if n in reader.fieldnames]
        cols = {n: [] for n in names}
        for line, row in enumerate(reader, start=2):
            for n in names:
                try:
                    cols[n].append(float(row[n]))
                except (TypeError, ValueError):
                    sys.exit(f"plot_run.py: error: {path} line {line}: column {n} is not a number")
    if not cols[names[0]]:
        sys.exit(f"plot_run.py: error: {path} has no rows")
    return cols


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--last-beats", type=int, default=3,
                    help="beats shown in the P–V loop panel (default 3)")
    ap.add_argument("--targets", help="hemodynamic targets to mark: an object, or a scenario with one as \"targets\"")
    ap.add_argument("--summary", help="hmcl-sim's summary of the run: its waveform figures beside the beat")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    targets = read_targets(args.targets) if args.targets else {}
    summary = None
    if args.summary:
        try:
            with open(args.summary) as f:
                summary = json.load(f)
        except (OSError, ValueError) as e:
            sys.exit(f"plot_run.py: error: cannot read summary {args.summary}: {e}")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit("plot_run.py: error: matplotlib is missing (apt-get install python3-matplotlib)")

    names = ["t_s", "p_lv_mmhg", "p_ao_mmhg", "p_la_mmhg", "v_lv_ml", "v_ref_ml", "beat",
             "p_lv_active_mmhg", "p_lv_passive_mmhg", "q_aortic_ml_s", "q_mitral_ml_s"]
    c = read_columns(args.csv, names, [n for _, true, est in RESISTANCES for n in (true, est)])
    t = c["t_s"]
    last_beat = max(c["beat"])
    first_loop_beat = last_beat - args.last_beats + 1
    loop = [i for i, b in enumerate(c["beat"]) if b >= first_loop_beat]
    # Without an estimator (open loop, an older CSV) there is nothing to compare.
    estimated = [r for r in RESISTANCES
                 if r[1] in c and r[2] in c and any(math.isfinite(v) for v in c[r[2]])]

    rows = 4 if estimated else 3
    fig = plt.figure(figsize=(12, 4 * rows))
    grid = fig.add_gridspec(rows, 2)
    ax = [[fig.add_subplot(grid[r, k]) for k in range(2)] for r in range(2)]
    a = ax[0][0]
    a.plot(t, c["p_lv_mmhg"], label="P_LV", lw=0.8)
    a.plot(t, c["p_ao_mmhg"], label="P_AO", lw=0.8)
    a.plot(t, c["p_la_mmhg"], label="P_LA", lw=0.8)
    a.set_xlabel("time (s)")
    a.set_ylabel("pressure (mmHg, gauge)")
    a.legend(loc="upper right")
    a.grid(alpha=0.3)

    a = ax[0][1]
    a.plot(t, c["v_lv_ml"], label="V_LV", lw=0.8)
    if any(math.isfinite(v) for v in c["v_ref_ml"]):
        a.plot(t, c["v_ref_ml"], "--", label="V_ref", lw=0.8)
    a.set_xlabel("time (s)")
    a.set_ylabel("LV volume (ml)")
    a.legend(loc="upper right")
    a.grid(alpha=0.3)

    a = ax[1][0]
    a.plot([c["v_lv_ml"][i] for i in loop], [c["p_lv_mmhg"][i] for i in loop], lw=0.8)
    a.set_xlabel("V_LV (ml)")
    a.set_ylabel("P_LV (mmHg)")
    a.set_title(f"P–V loop, last {args.last_beats} beats")
    a.grid(alpha=0.3)

    a = ax[1][1]
    tl = [t[i] for i in loop]
    a.plot(tl, [c["p_lv_active_mmhg"][i] for i in loop], label="active (gas)", lw=0.8)
    a.plot(tl, [c["p_lv_passive_mmhg"][i] for i in loop], label="passive (head)", lw=0.8)
    a.set_xlabel("time (s)")
    a.set_ylabel("P_LV parts (mmHg)")
    a.legend(loc="upper right")
    a.grid(alpha=0.3)

    plot_beat(fig, (grid[2, 0], grid[2, 1]), c, targets, summary)

    if estimated:
        # One log axis: R_sys is some 20 to 50 times R_AO and R_mitral.
        a = fig.add_subplot(grid[3, :])
        for k, (label, true, est) in enumerate(estimated):
            colour = f"C{k}"
            a.plot(t, c[true], color=colour, lw=1.2, label=f"{label} bench")
            a.plot(t, c[est], "--", color=colour, lw=0.8, label=f"{label} estimated")
        a.set_yscale("log")
        a.set_xlabel("time (s)")
        a.set_ylabel("path resistance (dyn·s/cm⁵)")
        a.set_title("path resistances: the bench's and the estimator's")
        a.legend(loc="center", ncol=len(estimated), fontsize="small")  # between R_sys and the others
        a.grid(alpha=0.3, which="both")

    fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    if not args.quiet:
        print(f"plot written to {args.out}")


if __name__ == "__main__":
    main()
