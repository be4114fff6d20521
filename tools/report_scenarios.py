#!/usr/bin/env python3
"""Run the shipped scenarios with hmcl-sim and print (or splice into a
document) the tables that docs/model.md and docs/control.md quote.

usage: report_scenarios.py [--sim build/host/sim_host/hmcl-sim] [--update FILE ...]

With --update, each FILE's blocks between '<!-- BEGIN name -->' and
'<!-- END name -->' are replaced by the freshly measured table `name`.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

PAPER = {  # Table 2, "Numerical" column (the paper's own figures)
    "pv": dict(p_lv_max=131.22, p_lv_min=10.23, p_ao_max=129.11, p_ao_min=74.64, v_lv_max=118.56, v_lv_min=50.04, sv=64.52, co=4.64),
    "as": dict(p_lv_max=153.52, p_lv_min=13.87, p_ao_max=141.19, p_ao_min=78.33, v_lv_max=97.44, v_lv_min=54.24, sv=38.19, co=2.74),
    "svr": dict(p_lv_max=156.14, p_lv_min=12.58, p_ao_max=153.18, p_ao_min=89.77, v_lv_max=91.06, v_lv_min=56.61, sv=31.39, co=2.29),
}


def run(sim, scenario, sets=(), duration=None):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "s.json")
        cmd = [sim, "--scenario", scenario, "--quiet", "--summary", out]
        for s in sets:
            cmd += ["--set", s]
        if duration:
            cmd += ["--duration", str(duration)]
        done = subprocess.run(cmd)
        if done.returncode not in (0, 5):  # 5: the run latched a fault, which the tables show
            sys.exit(f"report_scenarios.py: error: {' '.join(cmd)} exited {done.returncode}")
        with open(out) as f:
            return json.load(f)


def fmt(v, digits=1):
    return "–" if v is None else f"{v:.{digits}f}"


def table2(sim):
    rows = ["| case | source | P_LV max/min | P_AO max/min | P_LA mean | V_LV max/min | SV | CO | tracking RMSE | estimate RMSE |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for case in ("pv", "as", "svr"):
        p = PAPER[case]
        rows.append(f"| {case.upper()} | paper | {p['p_lv_max']} / {p['p_lv_min']} | {p['p_ao_max']} / {p['p_ao_min']} | – | "
                    f"{p['v_lv_max']} / {p['v_lv_min']} | {p['sv']} | {p['co']} | – | – |")
        r = run(sim, case)
        rows.append(f"| {case.upper()} | ours | {fmt(r['p_lv_max_mmhg'])} / {fmt(r['p_lv_min_mmhg'])} | "
                    f"{fmt(r['p_ao_max_mmhg'])} / {fmt(r['p_ao_min_mmhg'])} | {fmt(r['p_la_mean_mmhg'])} | "
                    f"{fmt(r['v_lv_max_ml'])} / {fmt(r['v_lv_min_ml'])} | {fmt(r['sv_ml'])} | {fmt(r['co_l_min'], 2)} | "
                    f"{fmt(r['v_lv_tracking_rmse_ml'], 2)} | {fmt(r['v_lv_estimate_rmse_ml'], 2)} |")
    return "\n".join(rows)


def balance(sim):
    rows = ["| case | mean P_AO | mean P_LA | R_sys (mmHg·s/ml) | CO (ml/s) | R_sys·CO | relative error |",
            "|---|---|---|---|---|---|---|"]
    for case in ("pv", "as", "svr"):
        r = run(sim, case)
        r_sys = r["r_sys_dyn_s_cm5"] / 1333.22
        co = r["co_l_min"] * 1000 / 60
        rows.append(f"| {case.upper()} | {fmt(r['p_ao_mean_mmhg'], 2)} | {fmt(r['p_la_mean_mmhg'], 2)} | {r_sys:.4f} | "
                    f"{co:.2f} | {r_sys * co:.2f} | {r['mean_pressure_balance_error']:+.2e} |")
    return "\n".join(rows)


def sweep(sim):
    r = run(sim, "hr")
    rows = ["| HR (bpm) | SV (ml) | CO (L/min) | P_LV max/min | P_AO max/min | P_LA mean | tracking RMSE (ml) |",
            "|---|---|---|---|---|---|---|"]
    for s in r["sweep"]:
        rows.append(f"| {s['hr_bpm']:.0f} | {fmt(s['sv_ml'], 2)} | {fmt(s['co_l_min'], 2)} | {fmt(s['p_lv_max_mmhg'])} / "
                    f"{fmt(s['p_lv_min_mmhg'])} | {fmt(s['p_ao_max_mmhg'])} / {fmt(s['p_ao_min_mmhg'])} | "
                    f"{fmt(s['p_la_mean_mmhg'])} | {fmt(s['v_lv_tracking_rmse_ml'], 2)} |")
    return "\n".join(rows)


def controllers(sim):
    rows = ["| controller | P_LV max/min | P_AO max/min | V_LV max/min | SV | tracking RMSE (ml) | LV valve openings per beat | faults |",
            "|---|---|---|---|---|---|---|---|"]
    cases = [("default (cascade FBL)", []),
             ("paper eq. 63–65, as printed", ["controller=paper", "paper.sign=printed"]),
             ("paper eq. 63–65, sign-corrected", ["controller=paper", "paper.sign=corrected"]),
             ("paper, sign-corrected, g2/g3 limits ×10", ["controller=paper", "paper.sign=corrected",
                                                        "valves.g_max_kg_per_pa_s=[3e-8,2e-6,6e-6,1e-7,1e-7,1e-7,1e-7]"])]
    for name, sets in cases:
        r = run(sim, "pv", sets)
        rows.append(f"| {name} | {fmt(r['p_lv_max_mmhg'])} / {fmt(r['p_lv_min_mmhg'])} | {fmt(r['p_ao_max_mmhg'])} / "
                    f"{fmt(r['p_ao_min_mmhg'])} | {fmt(r['v_lv_max_ml'])} / {fmt(r['v_lv_min_ml'])} | {fmt(r['sv_ml'])} | "
                    f"{fmt(r['v_lv_tracking_rmse_ml'], 2)} | {fmt(r['valve_switches_per_beat'])} | {r['fault_code']} |")
    return "\n".join(rows)


def mismatch(sim):
    rows = ["| plant option | P_LV max/min | P_AO max/min | V_LV max/min | SV | tracking RMSE (ml) | estimate RMSE (ml) | faults |",
            "|---|---|---|---|---|---|---|---|"]
    cases = [("as the controller assumes", []),
             ("Mynard heart valves", ["plant.heart_valves=mynard"]),
             ("gas-valve lag 5 ms", ["plant.gas_valve_lag_s=0.005"]),
             ("sensor bias +2 mmHg on P_LV,g", ["sensors.bias_mmhg=[0,2,0,0,0,0,0]"]),
             ("control period 2 ms", ["control_period_s=0.002"]),
             ("control period 5 ms", ["control_period_s=0.005"]),
             ("bench R_sys 1800 (+20 %), controller told 1500", ['events=[{"t_s":0,"set":"r_sys_dyn_s_cm5","value":1800}]']),
             ("bench R_ao 25 (−26 %), controller told 34", ['events=[{"t_s":0,"set":"r_ao_dyn_s_cm5","value":25}]']),
             ("bench R_mitral 80 (+20 %), controller told 66.7", ['events=[{"t_s":0,"set":"r_mitral_dyn_s_cm5","value":80}]'])]
    for name, sets in cases:
        r = run(sim, "pv", sets)
        rows.append(f"| {name} | {fmt(r['p_lv_max_mmhg'])} / {fmt(r['p_lv_min_mmhg'])} | {fmt(r['p_ao_max_mmhg'])} / "
                    f"{fmt(r['p_ao_min_mmhg'])} | {fmt(r['v_lv_max_ml'])} / {fmt(r['v_lv_min_ml'])} | {fmt(r['sv_ml'])} | "
                    f"{fmt(r['v_lv_tracking_rmse_ml'], 2)} | {fmt(r['v_lv_estimate_rmse_ml'], 2)} | {r['fault_code']} |")
    return "\n".join(rows)


def step(key, value):
    return f'events=[{{"t_s":6,"set":"{key}","value":{value}}}]'


def robustness(sim):
    """The bench differs from the configuration (docs/control.md §6, §8): the
    rows of the robustness issue, each as hmcl-sim --scenario pv --set …"""
    rows = ["| the bench (controller not told) | tracking RMSE (ml) | estimate RMSE (ml) | R_AO / R_sys / R_mitral estimated (bench) | authority limit | faults |",
            "|---|---|---|---|---|---|"]
    cases = [("as configured", []),
             ("R_sys 1500 → 1000 at 6 s", [step("r_sys_dyn_s_cm5", 1000)]),
             ("R_sys 1500 → 2500 at 6 s (Figure 5)", [step("r_sys_dyn_s_cm5", 2500)]),
             ("… with initial.la_gas_mmhg 30, p1_ref_mmhg 200", [step("r_sys_dyn_s_cm5", 2500), "initial.la_gas_mmhg=30", "p1_ref_mmhg=200"]),
             ("R_sys 1500 → 3000 at 6 s", [step("r_sys_dyn_s_cm5", 3000)]),
             ("… with initial.la_gas_mmhg 50, p1_ref_mmhg 230", [step("r_sys_dyn_s_cm5", 3000), "initial.la_gas_mmhg=50", "p1_ref_mmhg=230"]),
             ("R_AO 34 → 144 at 6 s", [step("r_ao_dyn_s_cm5", 144)]),
             ("R_AO 34 → 300 at 6 s", [step("r_ao_dyn_s_cm5", 300)]),
             ("… with p1_ref_mmhg 200", [step("r_ao_dyn_s_cm5", 300), "p1_ref_mmhg=200"]),
             ("R_mitral ×0.5 at 6 s", [step("r_mitral_dyn_s_cm5", 33.33)]),
             ("R_mitral ×2 at 6 s", [step("r_mitral_dyn_s_cm5", 133.32)]),
             ("… with initial.la_gas_mmhg 30", [step("r_mitral_dyn_s_cm5", 133.32), "initial.la_gas_mmhg=30"])]
    for key, label in (("r_sys", "R_sys"), ("r_ao", "R_AO"), ("r_mitral", "R_mitral")):
        for f in (0.5, 0.8, 1.2, 1.5):
            cases.append((f"{label} ×{f} from the start", [f"plant.{key}_factor={f}"]))
    cases.append(("… R_sys ×1.5 with initial.la_gas_mmhg 30, p1_ref_mmhg 200", ["plant.r_sys_factor=1.5", "initial.la_gas_mmhg=30", "p1_ref_mmhg=200"]))
    cases += [("gas valve lag 5 ms", ["plant.gas_valve_lag_s=0.005"]),
              ("gas valve lag 10 ms", ["plant.gas_valve_lag_s=0.01"]),
              ("valve map +20 %", ["plant.valve_map_error_percent=20"]),
              ("valve map −20 %", ["plant.valve_map_error_percent=-20"]),
              ("Mynard heart valves", ["plant.heart_valves=mynard"]),
              ("V_ref 10.5 / 118.56 ml", ["v_ref_min_ml=10.5"]),
              ("HR 120 bpm", ["heart_rate_bpm=120"]),
              ("p1_ref 80 mmHg", ["p1_ref_mmhg=80"])]
    for name, sets in cases:
        r = run(sim, "pv", sets)
        limit = r.get("authority_limit")
        limit_text = "–" if not limit else f"{limit} {100 * r[limit + '_fraction']:.0f} %"
        rows.append(f"| {name} | {fmt(r['v_lv_tracking_rmse_ml'], 2)} | {fmt(r['v_lv_estimate_rmse_ml'], 2)} | "
                    f"{fmt(r['r_ao_estimate_mean_dyn_s_cm5'])} / {fmt(r['r_sys_estimate_mean_dyn_s_cm5'], 0)} / "
                    f"{fmt(r['r_mitral_estimate_mean_dyn_s_cm5'])} ({fmt(r['r_ao_dyn_s_cm5'])} / {fmt(r['r_sys_dyn_s_cm5'], 0)} / "
                    f"{fmt(r['r_mitral_dyn_s_cm5'])}) | {limit_text} | {r['fault_code']} |")
    return "\n".join(rows)


TABLES = {"table2": table2, "balance": balance, "sweep": sweep, "controllers": controllers, "mismatch": mismatch,
          "robustness": robustness}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--sim", default=os.path.join(here, "..", "build", "host", "sim_host", "hmcl-sim"))
    ap.add_argument("--update", nargs="*", default=[])
    ap.add_argument("--only", nargs="*", default=list(TABLES))
    args = ap.parse_args()
    if not os.access(args.sim, os.X_OK):
        sys.exit(f"report_scenarios.py: error: {args.sim} is not built (cmake --build --preset host)")
    results = {name: TABLES[name](args.sim) for name in args.only}
    if not args.update:
        for name, text in results.items():
            print(f"## {name}\n\n{text}\n")
        return
    for path in args.update:
        with open(path) as f:
            doc = f.read()
        for name, text in results.items():
            pattern = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
            doc = pattern.sub(lambda m: m.group(1) + text + "\n" + m.group(2), doc)
        with open(path, "w") as f:
            f.write(doc)
        print(f"updated {path}")


if __name__ == "__main__":
    main()
