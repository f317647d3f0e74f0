#!/usr/bin/env python3
"""Seed 001's study on the Great Belt East suspension bridge (issue 14, first pass).

Writes the scenario variants (deck model x mean wind speed x convoy speed), runs them with
`wvb simulate` (deck wind, vehicle wind on the convoy, unilateral tyres) and `wvb wind buffeting`
(mid-span RMS of the lateral displacement and the torsion, which `simulate` does not output),
runs `wvb vehicle accident` (rigid road), collects results/seed001/study.csv and plots one figure
per finding (PNG + SVG).

    python3 scripts/seed001.py [--wvb /work/bin/wvb-main] [--work /tmp/seed001] [--jobs 2]
                               [--models qs,lqs,lu,mqs,mbm] [--winds 5,10,15,20,25,30,35]
                               [--speeds 30,80,130] [--ext-winds 40,45] [--ext-models lu,mqs,mbm]
                               [--seeds 2,3] [--no-extras] [--only-scenarios] [--plot-only]

Besides the five models, `--models` takes "none" (the same gusts on the trucks, no wind load on the
deck) and "lu_chi1", "mbm_chi1" (lu, mbm with chi = 1). Each pass merges its rows into study.csv;
results/seed001/README.md lists the three passes of the study.

The committed scenarios/seed001_case.toml (lu, 25 m/s, 80 km/h) and scenarios/seed001_trucks.toml
are written by the same functions (`--only-scenarios`). Histories (large Parquet files) stay in the
work directory; only the table and the plots go to results/seed001/.
"""

import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "seed001"

# --- the seed's case (issue 14) -------------------------------------------------------------
DECK_LENGTH = 2694.0  # 535 + 1624 + 535 m
N_TRUCKS = 20  # convoy of 20 light trucks
GAP_M = 75.0  # 75 m apart (front axle to front axle)
LANE_Y = -6.6  # eccentricity 6.6 m: lane 1, the windward outer lane for direction "+y"
ROUGHNESS_A = 16e-6  # Dodds-Robson A (m^3/cycle), 8 correlated profiles (2 per lane, 4 lanes)
I_U = 0.08  # the seed's I_u; I_w = 6 % cannot be set (README: gaps)
SPIN_UP_S = 120.0
APPROACH_M = 100.0
FREE_VIBRATION_S = 5.0
WHEELBASE_M = 8.0
# light truck: seed 001's A = 10.5 m^2, h_v = 1.5 m, axles 3 m before / 5 m behind the CG,
# track 2.2 m; the 9 t weight is the placeholder of scenarios/vehicle_wind_trucks.toml
AXLES_N = [55162.40625, 33097.44375]
WEIGHT_N = 88259.85
SEAT = [3.0, 0.5, 1.0]  # placeholder: driver over the front axle, 0.5 m left, 1 m above the CG

MODELS = ["qs", "lqs", "lu", "mqs", "mbm"]
CHI1 = ["lu_chi1", "mbm_chi1"]
# "none": the same gusty wind on the vehicles, no wind load on the deck (the deck stays still in
# the wind): the reference that separates the deck's wind-induced motion from the gusts


def deck_block(model):
    """[wind.deck]: the Sutong placeholder coefficients of docs/wind.md (not Great Belt data),
    flat-plate flutter derivatives, Sears admittance for the unsteady models lu and mbm
    ("lu_chi1", "mbm_chi1": the same with chi = 1, to separate the admittance from the model)."""
    chi1 = model.endswith("_chi1")
    model = model.removesuffix("_chi1")
    lines = [
        "[wind.deck]",
        f'model = "{model}"',
        "width_m = 31.0",
        "air_density = 1.22",
        'drag_reference = "B"',
        'load_spacing_m = "auto"',
        "spacing_f_hz = 0.3              # covers the 22 modes (<= 0.275 Hz)",
        "# placeholders (docs/wind.md, Reference numbers; NOT measured on the Great Belt box):",
        "# C_D = 0.08, C_L = -0.10 + 4.5 alpha, C_M = 0.02 + 1.0 alpha (alpha in rad), linear on +-6 deg",
        "coefficients = { alpha_deg = [-6.0, 0.0, 6.0], cd = [0.08, 0.08, 0.08], "
        "cl = [-0.571238898, -0.10, 0.371238898], cm = [-0.084719755, 0.02, 0.124719755] }",
    ]
    if model in ("lu", "mbm", "mqs"):
        lines.append('flutter_derivatives = "flat-plate"')
    if model in ("lu", "mbm") and not chi1:
        lines.append('admittance = "sears"')
    return "\n".join(lines) + "\n"


def event_seconds(v_mps):
    """Event length of the convoy: approach + the convoy's length + the deck + free vibration."""
    return (APPROACH_M + (N_TRUCKS - 1) * GAP_M + DECK_LENGTH + WHEELBASE_M) / v_mps + FREE_VIBRATION_S


def scenario(model, u_mps, v_kmh, roughness=True, name=None, wind=True):
    v = v_kmh / 3.6
    name = name or f"seed001_{model}_{u_mps:g}mps_{v_kmh:g}kmh{'' if roughness else '_smooth'}"
    duration = math.ceil(SPIN_UP_S + event_seconds(v) + 60.0)
    s = f"""# Seed 001 (issue 14): Great Belt East Bridge, a convoy of {N_TRUCKS} light trucks {GAP_M:g} m apart at
# eccentricity {abs(LANE_Y)} m, {v_kmh:g} km/h, {f'gusty wind {u_mps:g} m/s (I_u = {I_U:.0%}), deck model "{model}"' if wind else "no wind"}.
# Written by scripts/seed001.py; placeholders are marked (results/seed001/README.md).
name = "{name}"
description = "Great Belt East, 20 light trucks at {v_kmh:g} km/h, {f"wind {u_mps:g} m/s, deck model {model}" if wind else "no wind"}"

[bridge]
lanes = [-6.6, -2.85, 2.85, 6.6]   # four 3.75 m lanes; the convoy in lane 1 (Y = -6.6 m, windward)

[bridge.suspension]                # Great Belt defaults (scenarios/great_belt/README.md)

[bridge.modes]
n_modes = 22                       # seed 001
method = "lanczos"

[bridge.damping]
type = "constant"
ratio = 0.005                      # seed 001: 0.5 %

[solver]
dt = 0.01
approach = {APPROACH_M:g}
free_vibration = {FREE_VIBRATION_S:g}
contact = "unilateral"
"""
    if roughness:
        s += f"""
[roughness]
spectrum = "dodds-robson"
a = {ROUGHNESS_A:g}                       # seed 001: A = 16e-6 m^3/cycle
w1 = 2.0
w2 = 2.0                           # 8 correlated profiles: two wheel paths per lane, rho_r = 4
"""
    if wind:
        s += f"""
[wind]
mean_speed_mps = {u_mps:g}
reference_height_m = 67.0          # deck axis 67 m above sea level
turbulence_intensity_u = {I_U}      # seed 001; I_w follows from the spectrum (4.2 %, not the seed's 6 %)
spectrum_u = "kaimal"
spectrum_w = "lumley-panofsky"
coherence_cu = 7.0
coherence_cw = 7.0
dt_s = 0.2
duration_s = {duration:g}
direction = "+y"
spin_up_s = {SPIN_UP_S:g}

""" + deck_block(model)
    s += f"""
[vehicle_wind]
air_density = 1.225

[vehicle_wind.classes.light_truck]
coefficients = "T1"                # placeholder coefficients (docs/vehicles.md), NOT measured
area_m2 = 10.5                     # seed 001
h_ref_m = 1.5                      # seed 001
weight_n = {WEIGHT_N}               # placeholder: 9 t
track_m = 2.2
vehicles = [{", ".join(f'"lt{i + 1:02d}"' for i in range(N_TRUCKS))}]
"""
    for i in range(N_TRUCKS):
        s += f"""
[[vehicles]]
name = "lt{i + 1:02d}"
lane = 1
speed = {v:.6f}
entry_time = {i * GAP_M / v:.6f}
[vehicles.model]
kind = "truck3d"
axle_weights = {AXLES_N}   # N: 9 t (placeholder) split 5/8, 3/8
axle_spacings = [{WHEELBASE_M:g}]
track_width = 2.2
seat_offset_m = {SEAT}       # placeholder seat position
"""
    return name, s


def timed(cmd, log):
    """Runs cmd; returns (exit code, wall s, CPU s = user + sys of that process, from wait4)."""
    t0 = time.monotonic()
    with open(log, "w") as f:
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT)
        _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, time.monotonic() - t0, ru.ru_utime + ru.ru_stime


def run_case(args, model, u, v, roughness=True, seed=1):
    """One `wvb simulate` run (u = 0: no [wind], the convoy on the rough deck only) and, for the
    slowest convoy (the longest wind record), the frequency-domain buffeting of the deck."""
    wind = u > 0
    name, text = scenario(model, u, v, roughness, wind=wind)
    if seed != 1:
        name += f"_seed{seed}"
    work = pathlib.Path(args.work)
    (work / "scen").mkdir(parents=True, exist_ok=True)
    path = work / "scen" / f"{name}.toml"
    path.write_text(text)
    out = work / "runs" / name
    out.mkdir(parents=True, exist_ok=True)
    row = {
        "model": model if wind else "none",
        "wind_mps": u,
        "speed_kmh": v,
        "roughness": roughness,
        "seed": seed,
        "name": name,
    }
    rc, wall, cpu = timed(
        [args.wvb, "simulate", str(path), "--out", str(out), "--seed", str(seed)], out / "simulate.log"
    )
    row.update(simulate_rc=rc, simulate_wall_s=round(wall, 2), simulate_cpu_s=round(cpu, 2))
    if rc == 0:
        row.update(collect_simulate(out))
        (out / "histories.parquet").unlink(missing_ok=True)  # ~80 MB each; re-run to get them
    else:
        row["error"] = (out / "simulate.log").read_text().strip().splitlines()[-1][:300]
    # the deck response does not depend on the convoy: one buffeting analysis per (model, U)
    if wind and model != "none" and v == args.speeds[0] and roughness and seed == 1:
        bout = work / "buffeting" / f"{model}_{u:g}"
        bout.mkdir(parents=True, exist_ok=True)
        rc, wall, cpu = timed([args.wvb, "wind", "buffeting", str(path), "--out", str(bout)], bout / "buffeting.log")
        row.update(buffeting_rc=rc, buffeting_wall_s=round(wall, 2), buffeting_cpu_s=round(cpu, 2))
        if rc == 0:
            for r in json.loads((bout / "buffeting.json").read_text()):
                if r["point"] == "main_mid":
                    row[f"fd_{r['quantity']}_rms"] = r["rms"]
                    row[f"fd_{r['quantity']}_mean"] = r["mean"]
    return row


def collect_simulate(out):
    """Mid-span wind-only statistics (time domain) and the convoy's extremes from summary.json."""
    rows = json.loads((out / "summary.json").read_text())
    row = {}
    for r in rows:
        if r.get("point") == "main_mid":
            q = r["quantity"]
            for k in ("wind_rms", "wind_mean", "wind_peak", "impact_factor", "impact_factor_sub", "impact_factor_tot"):
                if k in r:
                    row[f"td_{q}_{k}"] = r[k]
    veh = [r for r in rows if "vehicle" in r]
    row["n_vehicles"] = len(veh)
    row["min_wheel_force_n"] = min(x["min_wheel_force_n"] for x in veh)
    row["min_wheel_force_ratio"] = row["min_wheel_force_n"] / (min(AXLES_N) / 2)
    row["n_lift_off"] = sum(1 for x in veh if x["lift_off_wheel"])
    row["n_overturning"] = sum(1 for x in veh if x["accident_overturning"])
    row["n_side_slip"] = sum(1 for x in veh if x["accident_side_slip"])
    row["n_yaw"] = sum(1 for x in veh if x["accident_yaw"])
    row["n_friction_over_0.5"] = sum(1 for x in veh if x["max_friction_utilisation"] >= 0.5)
    row["max_ltr"] = max(x["max_ltr"] for x in veh)
    row["max_friction_utilisation"] = max(x["max_friction_utilisation"] for x in veh)
    for k in ("a_wx_mps2", "a_wy_mps2", "a_wz_mps2", "a_v_mps2"):
        row[f"mean_{k}"] = sum(x[k] for x in veh) / len(veh)
    row["max_a_v_mps2"] = max(x["a_v_mps2"] for x in veh)
    row["max_comfort_level"] = max(x["comfort_level"] for x in veh)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wvb", default="/work/bin/wvb-main")
    ap.add_argument("--work", default="/tmp/seed001")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--winds", default="5,10,15,20,25,30,35")
    ap.add_argument("--speeds", default="30,80,130")
    ap.add_argument("--ext-winds", default="40,45", help="beyond the seed's range, for --ext-models")
    ap.add_argument("--ext-models", default="lu,mqs,mbm")
    ap.add_argument("--seeds", default="2,3", help="further realisations (wind and roughness) for lu")
    ap.add_argument("--no-extras", action="store_true", help="only the model grid and its extension")
    ap.add_argument("--only-scenarios", action="store_true")
    ap.add_argument("--plot-only", action="store_true", help="only the plots and tables from study.csv")
    args = ap.parse_args()
    args.speeds = [float(x) for x in args.speeds.split(",")]
    winds = [float(x) for x in args.winds.split(",")]
    models = args.models.split(",")

    # committed scenarios: the reference case and the rigid-road accident scenario
    (ROOT / "scenarios" / "seed001_case.toml").write_text(scenario("lu", 25, 80, name="seed001_case")[1])
    (ROOT / "scenarios" / "seed001_trucks.toml").write_text(
        scenario("lu", 0, 80, roughness=False, wind=False, name="seed001_trucks")[1]
    )
    if args.only_scenarios:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    table = OUT / "study.csv"
    if not args.plot_only:
        fl = lambda t: [float(x) for x in t.split(",") if x]
        cases = [(m, u, v, True, 1) for m in models for u in winds for v in args.speeds]
        cases += [
            (m, u, v, True, 1) for m in args.ext_models.split(",") if m for u in fl(args.ext_winds) for v in args.speeds
        ]
        if not args.no_extras:
            # finding 1: the convoy on the rough deck without wind, and on a smooth deck in the wind
            cases += [("lu", 0.0, v, True, 1) for v in args.speeds]
            cases += [("lu", u, v, False, 1) for u in winds for v in args.speeds]
            # sampling scatter of the vehicle criteria: other wind and roughness realisations
            cases += [
                ("lu", u, v, True, k) for k in [int(x) for x in fl(args.seeds)] for u in winds for v in args.speeds
            ]
        cases.sort(key=lambda c: (c[0] != "qs", c[2]))  # the slow qs runs first
        t0 = time.monotonic()
        rows = []
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            futs = [ex.submit(run_case, args, *c) for c in cases]
            for f in cf.as_completed(futs):
                r = f.result()
                rows.append(r)
                print(
                    f"{r['name']}: rc {r['simulate_rc']} wall {r['simulate_wall_s']} s cpu {r['simulate_cpu_s']} s",
                    flush=True,
                )
        # rigid road: wvb vehicle accident
        acc = pathlib.Path(args.work) / "accident"
        rc, wall, cpu = timed(
            [
                args.wvb,
                "vehicle",
                "accident",
                str(ROOT / "scenarios" / "seed001_trucks.toml"),
                "--speeds-kmh",
                ",".join(str(v) for v in range(0, 181, 10)),
                "--out",
                str(acc),
            ],
            pathlib.Path(args.work) / "accident.log",
        )
        print(
            f"study wall {time.monotonic() - t0:.1f} s; vehicle accident rc {rc} wall {wall:.2f} s cpu {cpu:.2f} s",
            flush=True,
        )
        if table.exists():  # merge with an earlier pass: a run of the same name is replaced
            done = {r["name"] for r in rows}
            rows += [
                {k: v for k, v in r.items() if v != ""} for r in csv.DictReader(open(table)) if r["name"] not in done
            ]
            for r in rows:
                r["wind_mps"], r["speed_kmh"], r["seed"] = float(r["wind_mps"]), float(r["speed_kmh"]), int(r["seed"])
                r["roughness"] = r["roughness"] in (True, "True")
        keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("model", "wind_mps", "speed_kmh"), k))
        rows.sort(key=lambda r: (r["model"], r["wind_mps"], r["speed_kmh"], not r["roughness"], r["seed"]))
        with open(table, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
        import pyarrow.parquet as pq

        t = pq.read_table(acc / "accident.parquet").to_pylist()
        with open(OUT / "accident_road.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["vehicle", "speed_kmh", "overturn_wind_mps", "sideslip_wind_mps"])
            w.writeheader()
            for r in t:
                w.writerow({k: r[k] for k in w.fieldnames})
    plots()
    tables()


def tables():
    """results/seed001/tables.md: the README's tables, from study.csv and accident_road.csv."""
    rows = list(csv.DictReader(open(OUT / "study.csv")))
    f = lambda r, k: float(r[k]) if r.get(k) not in (None, "") else float("nan")
    ok = [r for r in rows if r["simulate_rc"] == "0"]
    out = []
    models = [m for m in MODELS if any(r["model"] == m for r in rows)]
    winds = sorted({float(r["wind_mps"]) for r in rows if float(r["wind_mps"]) > 0})
    speeds = sorted({float(r["speed_kmh"]) for r in rows})

    out.append("## Mid-span RMS (main_mid), frequency domain (`wvb wind buffeting`); vertical also time domain\n")
    out.append(
        "U (m/s) | model | vertical fd (mm) | vertical td, 30 km/h run (mm) | lateral fd (mm) | torsion fd (mrad)"
    )
    out.append("---|---|---|---|---|---")
    spread, spread_chi1 = {}, {}
    for u in winds:
        for m in models + [m for m in CHI1 if any(r["model"] == m for r in rows)]:
            fd = [r for r in rows if r["model"] == m and float(r["wind_mps"]) == u and r.get("fd_displacement_rms")]
            td = [
                r
                for r in ok
                if r["model"] == m
                and float(r["wind_mps"]) == u
                and float(r["speed_kmh"]) == speeds[0]
                and r["roughness"] == "True"
                and r["seed"] == "1"
            ]
            if not fd and not td:
                rr = [r for r in rows if r["model"] == m and float(r["wind_mps"]) == u and r["simulate_rc"] != "0"]
                if rr:
                    out.append(f"{u:g} | {m} | refused: unstable | | |")
                continue
            d = fd[0] if fd else {}
            vals = [
                f(d, "fd_displacement_rms") * 1e3,
                f(td[0], "td_displacement_wind_rms") * 1e3 if td else float("nan"),
                f(d, "fd_lateral_rms") * 1e3,
                f(d, "fd_torsion_rms") * 1e3,
            ]
            out.append(f"{u:g} | {m} | " + " | ".join(f"{x:.3g}" for x in vals))
            for q, x in zip(("vertical fd", "vertical td", "lateral fd", "torsion fd"), vals):
                if x == x:
                    if m in MODELS:
                        spread.setdefault((u, q), []).append((x, m))
                    if m in ("qs", "lqs", "mqs") or m in CHI1:
                        spread_chi1.setdefault((u, q), []).append((x, m))
    for title, sp in (
        ("the five models as run (Sears admittance on lu and mbm)", spread),
        ("all with chi = 1: qs, lqs, mqs, lu_chi1, mbm_chi1", spread_chi1),
    ):
        out.append(f"\n## Spread between the models, {title}: (max - min)/min of the mid-span RMS\n")
        out.append("U (m/s) | quantity | spread | min (model) | max (model)")
        out.append("---|---|---|---|---")
        for (u, q), xs in sorted(sp.items()):
            lo, hi = min(xs), max(xs)
            out.append(
                f"{u:g} | {q} | {100 * (hi[0] / lo[0] - 1):.1f} % | {lo[0]:.3g} ({lo[1]}) | {hi[0]:.3g} ({hi[1]})"
            )

    out.append("\n## Vehicle criteria of the convoy (seed 1; lu seeds 1-3 in brackets: min-max)\n")
    out.append("U (m/s) | V (km/h) | " + " | ".join(models) + " | none (deck still) | lu seeds 1-3")
    out.append("---|---|" + "---|" * (len(models) + 2))
    for crit, key, fmt in (
        ("min wheel force / static", "min_wheel_force_ratio", "{:.3f}"),
        ("wheels lifted (of 20)", "n_lift_off", "{:.0f}"),
        ("max friction utilisation", "max_friction_utilisation", "{:.3f}"),
        ("convoy mean seat a_v (m/s²)", "mean_a_v_mps2", "{:.3f}"),
        ("max comfort level", "max_comfort_level", "{:.0f}"),
    ):
        out.append(f"**{crit}** | | " + " | " * (len(models) + 1))
        for u in winds:
            for v in speeds:
                cells = []
                for m in models + ["none"]:
                    r = [
                        x
                        for x in ok
                        if x["model"] == m
                        and float(x["wind_mps"]) == u
                        and float(x["speed_kmh"]) == v
                        and x["roughness"] == "True"
                        and x["seed"] == "1"
                    ]
                    cells.append(fmt.format(f(r[0], key)) if r else "–")
                sd = [
                    f(x, key)
                    for x in ok
                    if x["model"] == "lu"
                    and float(x["wind_mps"]) == u
                    and float(x["speed_kmh"]) == v
                    and x["roughness"] == "True"
                ]
                cells.append((fmt.format(min(sd)) + "–" + fmt.format(max(sd))) if len(sd) > 1 else "–")
                out.append(f"{u:g} | {v:g} | " + " | ".join(cells))

    out.append("\n## Seat comfort, lu: roughness and wind separated (convoy means, m/s²: a_wz / a_wy / a_v)\n")
    out.append("U (m/s) | V (km/h) | rough, wind | smooth, wind | rough, no wind")
    out.append("---|---|---|---|---")
    for u in winds:
        for v in speeds:

            def cell(m, uu, rough):
                r = [
                    x
                    for x in ok
                    if x["model"] == m
                    and float(x["wind_mps"]) == uu
                    and float(x["speed_kmh"]) == v
                    and x["roughness"] == rough
                    and x["seed"] == "1"
                ]
                return (
                    " / ".join(f"{f(r[0], k):.3f}" for k in ("mean_a_wz_mps2", "mean_a_wy_mps2", "mean_a_v_mps2"))
                    if r
                    else "–"
                )

            sm = cell("lu", u, "False")
            if sm == "–":
                continue
            out.append(f"{u:g} | {v:g} | {cell('lu', u, 'True')} | {sm} | {cell('none', 0.0, 'True')}")

    out.append("\n## Accident driving speed against wind speed\n")
    road = [r for r in csv.DictReader(open(OUT / "accident_road.csv")) if r["vehicle"] == "light_truck"]

    def road_speed(u, col):
        pts = [(float(r["speed_kmh"]), float(r[col])) for r in road]
        for (v0, w0), (v1, w1) in zip(pts, pts[1:]):
            if w0 >= u >= w1:
                return v0 + (v1 - v0) * (w0 - u) / (w0 - w1)
        return float("inf") if u < pts[-1][1] else 0.0

    out.append(
        "U (m/s) | road, overturning (km/h) | road, side-slip μ = 0.5 (km/h) | bridge: lowest V with a lifted "
        "wheel, per model | bridge: lowest V with friction utilisation ≥ 0.5, per model"
    )
    out.append("---|---|---|---|---")
    fmtv = lambda x: "> 180" if x == float("inf") else f"{x:.0f}"
    for u in winds:
        lo, fr = [], []
        for m in models + ["none"]:
            sub = [
                x
                for x in ok
                if x["model"] == m and float(x["wind_mps"]) == u and x["roughness"] == "True" and x["seed"] == "1"
            ]
            if not sub:
                continue
            a = [float(x["speed_kmh"]) for x in sub if int(x["n_lift_off"]) > 0]
            b = [float(x["speed_kmh"]) for x in sub if f(x, "max_friction_utilisation") >= 0.5]
            lo.append(f"{m} {min(a):g}" if a else f"{m} none")
            fr.append(f"{m} {min(b):g}" if b else f"{m} none")
        out.append(
            f"{u:g} | {fmtv(road_speed(u, 'overturn_wind_mps'))} | {fmtv(road_speed(u, 'sideslip_wind_mps'))} | "
            + ", ".join(lo)
            + " | "
            + ", ".join(fr)
        )
    (OUT / "tables.md").write_text(
        "# Tables of the seed 001 study (written by scripts/seed001.py)\n\n" + "\n".join(out) + "\n"
    )


def plots():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "seed001"
    rows = list(csv.DictReader(open(OUT / "study.csv")))
    num = lambda r, k: float(r[k]) if r.get(k) not in (None, "") else float("nan")
    rough = [r for r in rows if r["roughness"] == "True" and r["simulate_rc"] == "0"]
    models = [m for m in MODELS if any(r["model"] == m for r in rows)]

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "svg"):  # no date in the files, fixed SVG ids: redrawing gives the same bytes
            fig.savefig(OUT / f"{name}.{ext}", dpi=110, metadata={"Date": None} if ext == "svg" else {"Software": None})
        plt.close(fig)

    # finding 4: mid-span RMS per model against U
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (q, unit, scale) in zip(
        axs, [("displacement", "mm", 1e3), ("lateral", "mm", 1e3), ("torsion", "mrad", 1e3)]
    ):
        for m in models + [m for m in CHI1 if any(r["model"] == m for r in rows)]:
            pts = sorted(
                {
                    (float(r["wind_mps"]), num(r, f"fd_{q}_rms"))
                    for r in rows
                    if r["model"] == m and r.get(f"fd_{q}_rms")
                }
            )
            if pts:
                ax.plot(
                    [p[0] for p in pts],
                    [p[1] * scale for p in pts],
                    "o-" if m in MODELS else "^:",
                    ms=4,
                    label=f"{m} (frequency domain)",
                )
            if q == "displacement":
                td = {}
                for r in rough:
                    if r["model"] == m and r.get("td_displacement_wind_rms"):
                        td.setdefault(float(r["wind_mps"]), []).append(num(r, "td_displacement_wind_rms"))
                if td:
                    us = sorted(td)
                    ax.plot(
                        us,
                        [sum(td[u]) / len(td[u]) * scale for u in us],
                        "x--",
                        color=ax.lines[-1].get_color() if pts else None,
                        label=f"{m} (time domain, simulate)",
                    )
        ax.set_xlabel("mean wind speed U (m/s)")
        ax.set_ylabel(f"main mid-span RMS {q} ({unit})")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    fig.suptitle("Finding 4: mid-span RMS by deck model")
    save(fig, "rms_by_model")

    # finding 3: vehicle criteria per model
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for m in models:
        for v, ls in zip(sorted({float(r["speed_kmh"]) for r in rough}), ["-", "--", ":"]):
            pts = sorted(
                (float(r["wind_mps"]), num(r, "min_wheel_force_ratio"), num(r, "max_a_v_mps2"))
                for r in rough
                if r["model"] == m and float(r["speed_kmh"]) == v and r["seed"] == "1"
            )
            axs[0].plot([p[0] for p in pts], [p[1] for p in pts], "o" + ls, label=f"{m} {v:g} km/h", ms=3)
            axs[1].plot([p[0] for p in pts], [p[2] for p in pts], "o" + ls, label=f"{m} {v:g} km/h", ms=3)
    other = [r for r in rough if r["model"] == "lu" and r["seed"] != "1"]
    for ax, k in zip(axs, ("min_wheel_force_ratio", "max_a_v_mps2")):
        ax.plot(
            [float(r["wind_mps"]) for r in other],
            [num(r, k) for r in other],
            "s",
            ms=5,
            mfc="none",
            color="k",
            alpha=0.5,
            label="lu, realisations 2 and 3 (all speeds)",
        )
    axs[0].set_ylabel("min wheel force / static (convoy)")
    axs[1].set_ylabel("max seat a_v over the convoy (m/s²)")
    for ax in axs:
        ax.set_xlabel("mean wind speed U (m/s)")
        ax.grid(alpha=0.3)
    axs[1].legend(fontsize=6, ncol=2)
    fig.suptitle("Finding 3: deck model and the vehicle criteria")
    save(fig, "vehicle_by_model")

    # finding 1: comfort, rough vs smooth
    fig, ax = plt.subplots(figsize=(6, 4))
    for flag, mk in (("True", "o-"), ("False", "s--")):
        sub = [
            r
            for r in rows
            if r["roughness"] == flag and r["simulate_rc"] == "0" and r["model"] == "lu" and r["seed"] == "1"
        ]
        for v in sorted({float(r["speed_kmh"]) for r in sub}):
            pts = sorted((float(r["wind_mps"]), num(r, "mean_a_v_mps2")) for r in sub if float(r["speed_kmh"]) == v)
            ax.plot(
                [p[0] for p in pts],
                [p[1] for p in pts],
                mk,
                label=f"{'rough A = 16e-6' if flag == 'True' else 'smooth road'}, {v:g} km/h",
            )
    ax.set_xlabel("mean wind speed U (m/s)")
    ax.set_ylabel("convoy mean seat a_v (m/s²), deck model lu")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Finding 1: roughness and wind in the seat comfort")
    save(fig, "comfort_roughness")

    # finding 2: accident wind against driving speed, road and bridge
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    road = list(csv.DictReader(open(OUT / "accident_road.csv")))
    lt = [r for r in road if r["vehicle"] == "light_truck"]
    ax.plot(
        [float(r["overturn_wind_mps"]) for r in lt],
        [float(r["speed_kmh"]) for r in lt],
        "k-",
        label="rigid road, overturning (wvb vehicle accident)",
    )
    ax.plot(
        [float(r["sideslip_wind_mps"]) for r in lt],
        [float(r["speed_kmh"]) for r in lt],
        "k--",
        label="rigid road, side-slip μ = 0.5",
    )
    sub = [r for r in rough if r["model"] == "lu" and float(r["wind_mps"]) > 0]
    cnt = {}
    for r in sub:
        k = (float(r["wind_mps"]), float(r["speed_kmh"]))
        cnt.setdefault(k, [0, 0])
        cnt[k][0] += int(r["n_lift_off"]) > 0
        cnt[k][1] += 1
    for (u, v), (a, n) in sorted(cnt.items()):
        ax.plot(u, v, "x" if a else "o", ms=9 if a else 6, mfc="none", color="C3" if a else "grey")
        ax.annotate(f"{a}/{n}", (u, v), textcoords="offset points", xytext=(4, 4), fontsize=6)
    ax.plot([], [], "x", color="C3", label="bridge (lu): a wheel lifted in a run (runs with lift-off / runs)")
    ax.plot([], [], "o", mfc="none", color="grey", label="bridge (lu): no wheel lifted")
    same = all(
        (int(r["n_lift_off"]) > 0) == (int(q["n_lift_off"]) > 0)
        for r in rough
        for q in rough
        if r["model"] != "lu"
        and q["model"] == "lu"
        and r["seed"] == q["seed"] == "1"
        and r["wind_mps"] == q["wind_mps"]
        and r["speed_kmh"] == q["speed_kmh"]
    )
    ax.text(
        0.02,
        0.02,
        "qs, lqs, mqs, mbm and the still deck ('none'): "
        + ("the same lift-off cells as lu (seed 1)" if same else "differ from lu in some cells (tables.md)"),
        transform=ax.transAxes,
        fontsize=6,
    )
    ax.set_xlabel("mean wind speed U (m/s)")
    ax.set_ylabel("driving speed (km/h)")
    ax.set_xlim(0, 50)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Finding 2: accident driving speed against wind speed")
    save(fig, "accident_speed")


if __name__ == "__main__":
    sys.exit(main())
