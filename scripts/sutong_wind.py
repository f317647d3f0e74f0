#!/usr/bin/env python3
"""Seed 004's windy study on the Sutong bridge (issue 13, first pass).

Writes the scenarios `scenarios/sutong_wind_*.toml` from scenarios/sutong_day_wind.toml (the deck
wind of seed 004 on the PLACEHOLDER coefficients), runs them with `wvb run` (campaigns) and
`wvb wind buffeting` (run 1, Fig. 16), and collects results/sutong_wind/: per campaign its
`summary.txt`, `fits.parquet`, `codes.parquet`, `manifest.json`, `run.txt` and the distributions at C of
`wvb report`; `cases.csv` (the statistics at C per case, definition and speed), `run1_buffeting.json`
and the figures (PNG + SVG).

    python3 scripts/sutong_wind.py [--wvb /work/bin/wvb-main2] [--work /tmp/sw]
                                   [--cases good,average,...] [--only-scenarios] [--collect-only]
                                   [--no-collect]

The samples (samples.parquet) stay in WORK/<case>/; re-running a case gives the same bits.
"""

import argparse
import csv
import json
import pathlib
import re
import shutil
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from seed001 import timed  # noqa: E402  (wall and wait4 CPU of one command)

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "sutong_wind"
BASE = ROOT / "scenarios" / "sutong_day_wind.toml"
FIRST_WINDOW = 288  # 8:00: the heaviest 3 h of the shipped day (3304 trucks in 8-11 h)
SAMPLES = 108  # 3 h of 100 s windows
ROUGH = {"good": "16e-6", "average": "64e-6"}

VEHICLE_WIND = """
[vehicle_wind]
air_density = 1.22

[vehicle_wind.classes.truck]
coefficients = "T1"          # PLACEHOLDER (docs/vehicles.md), not measured
area_m2 = 10.5               # seed 004 A_f
h_ref_m = 1.5                # seed 004 h_v
"""

# case -> (roughness, wind speeds or None for windless, what differs, description)
CASES = {
    "good": ("good", [30.0, 49.8], "", "run 4"),
    "average": ("average", [30.0, 49.8], "", "run 4"),
    "off_good": ("good", None, "", "run 4's windless baseline on the same windows"),
    "off_average": ("average", None, "", "run 4's windless baseline on the same windows"),
    "u20_good": ("good", [20.0], "", "run 3: 20 m/s"),
    "diag_novw": ("good", [49.8], "novw", "run 5: no vehicle wind"),
    "diag_explicit": ("good", [49.8], "explicit", "run 5: explicit (previous-step) aero coupling"),
    "diag_nose": ("good", [49.8], "nose", "run 5: no self-excited forces (model buffeting)"),
    "diag_mf": ("good", [49.8], "mf", "run 5: moving forces instead of vehicles"),
    "iu10_good": ("good", [30.0, 49.8], "iu0.10", "run 4's sensitivity to the turbulence intensity: I_u = 0.10"),
    "iu14_good": ("good", [30.0, 49.8], "iu0.14", "run 4's sensitivity to the turbulence intensity: I_u = 0.14"),
}


def scenario(case):
    """The scenario text of one case: sutong_day_wind.toml on windows 288-395 with the case's
    roughness, speeds and mechanism switched off."""
    rough, speeds, off, what = CASES[case]
    name = f"sutong_wind_{case}"
    s = "name = " + BASE.read_text().split("name = ", 1)[1]
    s = s.replace('name = "sutong_day_wind"', f'name = "{name}"')
    classes = speeds is not None and off not in ("novw", "mf")
    at = "" if speeds is None else " at " + " and ".join(f"{u:g}" for u in speeds) + " m/s"
    wind = "windless" if speeds is None else ("deck and vehicle wind" if classes else "deck wind") + at
    s = re.sub(
        r'description = ".*"',
        f'description = "Sutong bridge, 8:00-11:00 toll-station traffic, 100 s windows, 100 km/h, {rough} roughness, {wind}"',
        s,
    )
    a = ROUGH[rough]
    s = s.replace('a = 16e-6                    # "good" (seed 004)', f'{"a = " + a:<29}# "{rough}" (seed 004)')
    s = s.replace(
        "speed_mps = 27.78",
        "first_window = 288           # 8:00: the heaviest 3 h of the day (3304 trucks in 8-11 h)\nspeed_mps = 27.78",
    )
    s = s.replace("samples = 864", f"samples = {SAMPLES}                # 8:00-11:00")
    s = s.replace(
        'out = "results/sutong_day_wind"',
        f'out = "results/{name}"'
        + ('\nvehicle_wind_classes = { default = "truck" }   # every axle count: the T1 placeholder class' if classes else "")
        + ('\nvehicle_model = "moving_force"' if off == "mf" else ""),
    )
    if speeds is None:
        s = s.split("\n[wind]\n", 1)[0]
    else:
        s = s.replace("speeds = [30.0, 49.8]", "speeds = [" + ", ".join(f"{u:.1f}" for u in speeds) + "]")
        if off == "explicit":
            s = s.replace('admittance = "sears"', 'admittance = "sears"\ncoupling = "explicit"          # seed 004\'s previous-step self-excited forces')
        if off.startswith("iu"):
            s = s.replace("turbulence_intensity_u = 0.12", f"turbulence_intensity_u = {off[2:]}   # sensitivity run (0.12 +- 0.02)")
        if off == "nose":
            s = s.replace('model = "lu"', 'model = "buffeting"          # no self-excited forces')
        if classes or off == "novw":
            s += VEHICLE_WIND
    head = (
        f"# Issue 13, {what} (scripts/sutong_wind.py writes this file): the Sutong day campaign of\n"
        "# scenarios/sutong_day_wind.toml on the 3 h of heaviest traffic of the shipped day (8:00-11:00,\n"
        f'# 3304 trucks, windows 288-395), roughness "{rough}" (Dodds-Robson A = {a}), 100 km/h, isolated\n'
        "# 100 s windows"
        + (
            ", windless."
            if speeds is None
            else ", deck wind `lu` with PLACEHOLDER coefficients (docs/wind.md), flat-plate\n"
            "# derivatives, Sears admittance"
            + ("" if not classes else ", and the deck's wind record on every truck (PLACEHOLDER T1\n# coefficients, A_f = 10.5 m2, h_v = 1.5 m).")
            + ("." if not classes else "")
        )
        + "\n"
    )
    return name, head + s


def buffeting_scenarios():
    """Run 1 (Fig. 16): scenarios/sutong_wind.toml (lu) and its copy without self-excited forces."""
    lu = ROOT / "scenarios" / "sutong_wind.toml"
    s = lu.read_text().replace('name = "sutong_wind"', 'name = "sutong_wind_only_buffeting"')
    s = s.replace('model = "lu"', 'model = "buffeting"          # no self-excited forces (run 1, Fig. 16)')
    s = "# Issue 13 run 1: scenarios/sutong_wind.toml without self-excited forces (scripts/sutong_wind.py).\n" + s
    path = ROOT / "scenarios" / "sutong_wind_only_buffeting.toml"
    path.write_text(s)
    return {"lu": lu, "buffeting": path}


def run(args, case):
    name, _ = scenario(case)
    out = pathlib.Path(args.work) / name
    load0 = open("/proc/loadavg").read().split()[0]
    rc, wall, cpu = timed(
        [args.wvb, "run", str(ROOT / "scenarios" / f"{name}.toml"), "--out", str(out), "--threads", "2", "--quiet"],
        pathlib.Path(args.work) / f"{name}.log",
    )
    load1 = open("/proc/loadavg").read().split()[0]
    n = pq.read_table(out / "samples.parquet", columns=["sample_id"]).num_rows // 6 if rc == 0 else 0
    (out / "run.txt").write_text(
        f"{name}: {n} samples, rc {rc}, {wall:.1f} s wall, {cpu:.1f} CPU-s (user + sys, 2 threads), "
        f"{cpu / max(n, 1):.3f} CPU-s per sample; 1-min load {load0} at the start, {load1} at the end\n"
    )
    print((out / "run.txt").read_text().strip(), flush=True)


def collect(args):
    """Copies the small outputs, writes cases.csv, tables.md and the plots."""
    work = pathlib.Path(args.work)
    OUT.mkdir(parents=True, exist_ok=True)
    rows, data = [], {}
    for case in CASES:
        name, _ = scenario(case)
        src = work / name
        if not (src / "samples.parquet").exists():
            continue
        dst = OUT / name
        (dst / "report").mkdir(parents=True, exist_ok=True)
        for f in ("fits.parquet", "codes.parquet", "manifest.json", "run.txt"):
            shutil.copy(src / f, dst / f)
        (dst / "summary.txt").write_text(subprocess.run([args.wvb, "summary", str(src)], capture_output=True, text=True, check=True).stdout)
        subprocess.run([args.wvb, "report", str(src)], capture_output=True, check=True)
        if not case.startswith("diag"):  # the distributions at C; the diagnostics are in run5_diagnostics
            for f in sorted((src / "report").glob("cdf_1088m_C*.png")):
                shutil.copy(f, dst / "report" / f.name)
        t = pq.read_table(src / "samples.parquet").to_pydict()
        ok = np.array([s == "ok" for s in t["status"]])
        point = np.array(t["point"])
        qty = np.array(t["quantity"])
        u = np.array(t["wind_speed_mps"]) if "wind_speed_mps" in t else np.zeros(len(ok))
        defs = ["windless"] if CASES[case][1] is None else ["sub", "tot", "raw"]
        for sp in sorted(set(u[ok])):
            for q in ("displacement", "moment"):
                m = ok & (point == "C") & (qty == q) & (u == sp)
                for d in defs:
                    col = {"windless": "impact_factor", "raw": "impact_factor"}.get(d, f"impact_factor_{d}")
                    order = np.argsort(np.array(t["sample_id"])[m])
                    x = np.array(t[col])[m][order]
                    data[(case, float(sp), q, d)] = x
                    row = dict(case=case, roughness=CASES[case][0], wind_mps=sp, quantity=q, definition=d, n=len(x),
                               mean=x.mean(), sd=x.std(ddof=1), p95=np.quantile(x, 0.95), max=x.max())
                    if d in ("sub", "windless"):
                        st = np.abs(np.array(t["static_peak"])[m])
                        row["static_peak_mean"] = st.mean()
                        if d == "sub":
                            wp = np.abs(np.array(t["wind_peak"])[m] - np.array(t["wind_mean"])[m])
                            row["buffeting_over_static_median"] = np.median(wp / st)
                            row["wind_rms_td"] = np.sqrt(np.mean(np.array(t["wind_rms"])[m] ** 2))
                            row["wind_mean_td"] = np.mean(np.array(t["wind_mean"])[m])
                        if "min_wheel_force_n" in t:
                            row["min_wheel_force_n"] = np.array(t["min_wheel_force_n"])[m].min()
                            row["lift_off"] = int(np.array(t["lift_off"])[m].sum())
                            row["overturning"] = int(sum("overturning" in a for a in np.array(t["accident"])[m]))
                        row["cpu_s_per_sample"] = np.array(t["cpu_s"])[m].mean()
                    rows.append(row)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(OUT / "cases.csv", "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    fd = {}
    for model, path in buffeting_scenarios().items():
        bout = work / f"buffeting_{model}"
        rc, wall, cpu = timed([args.wvb, "wind", "buffeting", str(path), "--out", str(bout)], work / f"buffeting_{model}.log")
        fd[model] = dict(wall_s=round(wall, 2), cpu_s=round(cpu, 2),
                         rows=[r for r in json.loads((bout / "buffeting.json").read_text()) if r["point"] == "C"])
    (OUT / "run1_buffeting.json").write_text(json.dumps(fd, indent=1) + "\n")
    plots(data, fd)


def plots(data, fd):
    """data[(case, U, quantity, definition)]: (1 + I) at C per window, in window order."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "sutong_wind"

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "svg"):  # no date in the files: redrawing gives the same bytes
            fig.savefig(OUT / f"{name}.{ext}", dpi=110, metadata={"Date": None} if ext == "svg" else {"Software": None})
        plt.close(fig)

    def ecdf(ax, x, **kw):
        x = np.sort(x)
        ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", **kw)

    # Fig. 16: mean and RMS at C, with and without self-excited forces
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, q in zip(axs, ("displacement", "lateral")):
        for i, model in enumerate(("buffeting", "lu")):
            r = next(r for r in fd[model]["rows"] if r["quantity"] == q)
            label = "no self-excited forces (buffeting)" if model == "buffeting" else "with self-excited forces (lu)"
            ax.bar([i * 0.4 - 0.2, 1.8 + i * 0.4], [abs(r["mean"]) * 1e3, r["rms"] * 1e3], 0.4, label=label)
        ax.set_xticks([0.0, 2.0], ["|mean|", "RMS"])
        ax.set_ylabel("mm")
        ax.set_title(f"C, {'vertical' if q == 'displacement' else 'lateral'}, 49.8 m/s (placeholder coefficients)", fontsize=9)
        ax.legend(fontsize=7)
    save(fig, "fig16_wind_only")

    # Figs 19-20: distributions at C, windless and windy, both definitions, both roughness grades
    fig, axs = plt.subplots(2, 2, figsize=(11, 8))
    for i, q in enumerate(("displacement", "moment")):
        for j, d in enumerate(("sub", "tot")):
            ax = axs[i, j]
            for rough, ls in (("good", "-"), ("average", "--")):
                for key, c, lab in (((f"off_{rough}", 0.0, q, "windless"), "k", "windless"),
                                    ((rough, 30.0, q, d), "tab:blue", "30 m/s"), ((rough, 49.8, q, d), "tab:red", "49.8 m/s")):
                    if key in data:
                        ecdf(ax, data[key], ls=ls, c=c, label=f"{lab}, {rough}")
            ax.axvline(1.25, ls=":", c="grey")
            ax.set_xlabel(f"(1 + I)_{d} at C, {q}" + ("" if d == "sub" else " (log scale)"))
            if d == "tot":
                ax.set_xscale("log")
            ax.set_ylabel("fraction of the 108 windows")
            ax.set_title("placeholder coefficients; 8-11 h, 100 km/h", fontsize=8)
            ax.legend(fontsize=7)
    save(fig, "fig19_20_cdf_C")

    # Fig. 18 / run 3: the traffic part in wind against the windless traffic response, same windows
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, q in zip(axs, ("displacement", "moment")):
        x = data.get(("off_good", 0.0, q, "windless"), np.array([1.0]))
        for case, u, c in (("u20_good", 20.0, "tab:green"), ("good", 30.0, "tab:blue"), ("good", 49.8, "tab:red")):
            if (case, u, q, "sub") in data and len(x) == SAMPLES:
                ax.plot(x, data[(case, u, q, "sub")], ".", c=c, ms=4, label=f"{u:g} m/s")
        lo, hi = min(x.min(), 0.98), max(x.max(), 1.1)
        ax.plot([lo, hi], [lo, hi], "k:", lw=1)
        ax.set_xlabel(f"windless (1 + I) at C, {q}")
        ax.set_ylabel("(1 + I)_sub, same window")
        ax.set_title("roughness good; placeholder coefficients", fontsize=8)
        ax.legend(fontsize=7)
    save(fig, "fig18_sub_vs_windless")

    # run 5: one mechanism off at a time, 49.8 m/s, good roughness
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, q in zip(axs, ("displacement", "moment")):
        if ("off_good", 0.0, q, "windless") in data:
            ecdf(ax, data[("off_good", 0.0, q, "windless")], c="k", label="windless")
        for case, lab in (("good", "all on (run 4)"), ("diag_novw", "no vehicle wind"), ("diag_explicit", "explicit coupling"),
                          ("diag_nose", "no self-excited forces"), ("diag_mf", "moving forces")):
            if (case, 49.8, q, "sub") in data:
                ecdf(ax, data[(case, 49.8, q, "sub")], label=lab)
        ax.set_xscale("log")  # no self-excited forces: up to 5.7
        ax.set_xlabel(f"(1 + I)_sub at C, {q}, 49.8 m/s (log scale)")
        ax.set_ylabel("fraction of the 108 windows")
        ax.set_title("roughness good; placeholder coefficients", fontsize=8)
        ax.legend(fontsize=7)
    save(fig, "run5_diagnostics")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--wvb", default="/work/bin/wvb-main2")
    ap.add_argument("--work", default="/tmp/sw")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--only-scenarios", action="store_true")
    ap.add_argument("--collect-only", action="store_true")
    ap.add_argument("--no-collect", action="store_true")
    args = ap.parse_args()
    cases = args.cases.split(",")
    for case in CASES:
        name, text = scenario(case)
        (ROOT / "scenarios" / f"{name}.toml").write_text(text)
    buffeting_scenarios()
    if args.only_scenarios:
        return 0
    if not args.collect_only:
        for case in cases:
            run(args, case)
    if not args.no_collect:
        collect(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
