#!/usr/bin/env python3
"""Plot one hmcl-sim run: pressures, LV volume, the P–V loop and the path resistances.

usage: plot_run.py --csv RUN.csv --out RUN.png [--title NAME] [--last-beats N] [--quiet]
The CSV is hmcl-sim's (one row per control period, units in the column names).
"""
import argparse
import csv
import math
import sys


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
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit("plot_run.py: error: matplotlib is missing (apt-get install python3-matplotlib)")

    names = ["t_s", "p_lv_mmhg", "p_ao_mmhg", "p_la_mmhg", "v_lv_ml", "v_ref_ml", "beat",
             "p_lv_active_mmhg", "p_lv_passive_mmhg"]
    c = read_columns(args.csv, names, [n for _, true, est in RESISTANCES for n in (true, est)])
    t = c["t_s"]
    last_beat = max(c["beat"])
    first_loop_beat = last_beat - args.last_beats + 1
    loop = [i for i, b in enumerate(c["beat"]) if b >= first_loop_beat]
    # Without an estimator (open loop, an older CSV) there is nothing to compare.
    estimated = [r for r in RESISTANCES
                 if r[1] in c and r[2] in c and any(math.isfinite(v) for v in c[r[2]])]

    rows = 3 if estimated else 2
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

    if estimated:
        # One log axis: R_sys is some 20 to 50 times R_AO and R_mitral.
        a = fig.add_subplot(grid[2, :])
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
