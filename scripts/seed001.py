#!/usr/bin/env python3
"""Seed 001's study on the Great Belt East suspension bridge (issue 14, second pass: campaigns).

Writes one campaign scenario per (deck model, convoy speed) with the wind speeds as sub-campaigns
(`[campaign.wind] speeds`, common random numbers: sample j of every speed shares its turbulence
and roughness seeds, and so do the models), runs them with `wvb run` (deck wind, vehicle wind on
the convoy through `[campaign] vehicle_wind_classes`, unilateral slip-angle tyres and the driver),
runs `wvb wind buffeting` per (model, U) (frequency-domain mid-span RMS), `wvb vehicle accident`
(rigid road, quasi-static), a few `wvb simulate --sample` re-runs (when the lane offset and the
lift-offs happen), collects results/seed001/study.csv and plots one figure per finding.

    python3 scripts/seed001.py [--wvb /work/bin/wvb-seed001c] [--work /tmp/seed001c] [--jobs 2]
                               [--samples lu=16,none=16,lqs=8,mqs=8,mbm=8,qs=2,smooth=4,calm=4]
                               [--only-scenarios] [--plot-only]

The convoy is the campaign's traffic: a records file per convoy speed holding just the 20 trucks
(`WORK/convoy_<V>kmh.csv`, front axles 75 m apart, lane 1), read with `source = "consecutive"`
and one window covering it (`length_s` = the convoy's passage + 1 s), so every sample runs the
same convoy with its own turbulence and roughness. The committed scenarios/seed001_case.toml (lu,
80 km/h) and scenarios/seed001_trucks.toml are written by the same functions
(`--only-scenarios`); their convoy file is scenarios/seed001_convoy_80kmh.csv.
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
MAIN_MID_X = 1347.0  # main mid-span
N_TRUCKS = 20  # convoy of 20 light trucks
GAP_M = 75.0  # 75 m apart (front axle to front axle)
ROUGHNESS_A = 16e-6  # Dodds-Robson A (m^3/cycle), 8 correlated profiles (2 per lane, 4 lanes)
I_U, I_W = 0.08, 0.06  # the seed's turbulence intensities
SPIN_UP_S = 120.0
APPROACH_M = 100.0
FREE_VIBRATION_S = 5.0
WHEELBASE_M = 8.0
# light truck: seed 001's A = 10.5 m^2, h_v = 1.5 m, axles 3 m before / 5 m behind the CG,
# track 2.2 m; the 9 t weight is the placeholder of scenarios/vehicle_wind_trucks.toml
AXLES_N = [55162.40625, 33097.44375]
WEIGHT_N = 88259.85
# seed 000's driver gains read in deg/m and deg s/m (results/seed000/README.md); the reaction
# time 0.1 s is ours: 0.2 s is unstable at 130 km/h (rightmost root +0.013 1/s)
DRIVER = (0.0034906585, 0.0122173048, 0.1)

MODELS = ["qs", "lqs", "lu", "mqs", "mbm"]
WINDS = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0]
SPEEDS = [30.0, 80.0, 130.0]
# qs and lqs: no aerodynamic torsional damping, onset 30.31 m/s; a campaign with 35 m/s is refused
WINDS_QS = [u for u in WINDS if u <= 30.0]
# "none": the same gusts on the trucks, no wind load on the deck (the deck stays still in the
# wind): the gusty reference that separates the deck's wind-induced motion from the gusts.
# "smooth": lu on a smooth deck; "calm": the rough deck without wind (finding 1).
CASES = MODELS + ["none", "smooth", "calm"]


def convoy_csv(v_kmh):
    """The convoy as traffic records: 20 light trucks in lane 1, front axles 75 m apart."""
    v = v_kmh / 3.6
    rows = ["time_s,lane,direction,speed_mps,n_axles,axle_weights_n,axle_spacings_m,track_width_m,class"]
    for i in range(N_TRUCKS):
        rows.append(f"{i * GAP_M / v!r},1,increasing,{v!r},2,{AXLES_N[0]};{AXLES_N[1]},{WHEELBASE_M:g},2.2,light_truck")
    return "\n".join(rows) + "\n"


def window_s(v_kmh):
    """The one traffic window: the convoy's front axles enter within it."""
    return math.ceil((N_TRUCKS - 1) * GAP_M / (v_kmh / 3.6)) + 1.0


def event_seconds(v_mps):
    """Event length of the convoy: approach + the convoy's length + the deck + free vibration."""
    return (APPROACH_M + (N_TRUCKS - 1) * GAP_M + DECK_LENGTH + WHEELBASE_M) / v_mps + FREE_VIBRATION_S


def deck_block(model):
    """[wind.deck]: the Sutong placeholder coefficients of docs/wind.md (not Great Belt data),
    flat-plate flutter derivatives, Sears admittance for the unsteady models lu and mbm."""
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
    if model in ("lu", "mbm"):
        lines.append('admittance = "sears"')
    return "\n".join(lines) + "\n"


def scenario(case, v_kmh, samples, winds, convoy, name=None, seed=1):
    """A campaign: deck model `case` (or none / smooth / calm), the convoy at v_kmh, the wind
    speeds as sub-campaigns of `samples` samples each."""
    v = v_kmh / 3.6
    model = {"smooth": "lu", "calm": None}.get(case, case)
    name = name or f"seed001_{case}_{v_kmh:g}kmh"
    duration = math.ceil(SPIN_UP_S + event_seconds(v) + 60.0)
    pts = (
        f'{{ name = "main_mid", span = "1624m", x = {MAIN_MID_X}, span_length = 1624.0, '
        'quantity = ["displacement", "lateral", "torsion"] }'
    )
    s = f"""# Seed 001 (issue 14): Great Belt East Bridge, a convoy of {N_TRUCKS} light trucks {GAP_M:g} m apart at
# eccentricity 6.6 m, {v_kmh:g} km/h, {f'gusty wind (I_u = {I_U:.0%}, I_w = {I_W:.0%}), deck model "{model}"' if model else "no wind"}{", smooth deck" if case == "smooth" else ""}.
# Written by scripts/seed001.py; placeholders are marked (results/seed001/README.md).
name = "{name}"
description = "Great Belt East, 20 light trucks at {v_kmh:g} km/h, {f"deck model {model}" if model else "no wind"}"

[bridge]
lanes = [-6.6, -2.85, 2.85, 6.6]   # four 3.75 m lanes; the convoy in lane 1 (Y = -6.6 m, windward)
# main mid-span: vertical (down +), lateral (+Y, the wind's direction) and torsion (about +X)
response_points = [{pts}]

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
tyre_lateral = "slip"              # slip-angle tyres: C_alpha/W = 5.44 /rad, mu = 0.5 (placeholders)

[driver]                           # seed 000's (0.2, 0.7) read in deg/m, deg s/m; the delay is ours
lambda1 = {DRIVER[0]}
lambda2 = {DRIVER[1]}
delay_s = {DRIVER[2]}

[traffic]                          # the convoy: one window holding its 20 trucks
records = "{convoy}"
source = "consecutive"
length_s = {window_s(v_kmh):g}
mode = "isolated"

[campaign]
samples = {samples}
seed = {seed}
vehicle_model = "truck3d"          # seed 004's suspension scaled to the 9 t truck's wheel loads
"""
    if model:
        s += '''vehicle_wind_classes = { default = "light_truck" }

[campaign.wind]
speeds = [''' + ", ".join(f"{u:g}" for u in winds) + "]\n"
    if case != "smooth":
        s += f"""
[roughness]
spectrum = "dodds-robson"
a = {ROUGHNESS_A:g}                       # seed 001: A = 16e-6 m^3/cycle
w1 = 2.0
w2 = 2.0                           # 8 correlated profiles: two wheel paths per lane, rho_r = 4
"""
    if model:
        s += f"""
[wind]
mean_speed_mps = {winds[-1]:g}
reference_height_m = 67.0          # deck axis 67 m above sea level
turbulence_intensity_u = {I_U}      # seed 001
turbulence_intensity_w = {I_W}      # seed 001
spectrum_u = "kaimal"
spectrum_w = "lumley-panofsky"
coherence_cu = 7.0
coherence_cw = 7.0
dt_s = 0.2
duration_s = {duration:g}
direction = "+y"
spin_up_s = {SPIN_UP_S:g}

""" + deck_block(model) + f"""
[vehicle_wind]
air_density = 1.225

[vehicle_wind.classes.light_truck]
coefficients = "T1"                # placeholder coefficients (docs/vehicles.md), NOT measured
area_m2 = 10.5                     # seed 001
h_ref_m = 1.5                      # seed 001
weight_n = {WEIGHT_N}               # placeholder: 9 t
track_m = 2.2
"""
    return name, s


def trucks_scenario():
    """The convoy's truck without wind or deck, for `wvb vehicle accident` (rigid road)."""
    return f"""# Seed 001's light truck for `wvb vehicle accident` (rigid road, quasi-static).
# Written by scripts/seed001.py; placeholders are marked (results/seed001/README.md).
name = "seed001_trucks"
description = "Seed 001's light truck (placeholders) on a rigid road"

[bridge]
lanes = [-6.6, -2.85, 2.85, 6.6]

[bridge.suspension]

[bridge.modes]
n_modes = 22
method = "lanczos"

[solver]
dt = 0.01
contact = "unilateral"

[vehicle_wind]
air_density = 1.225

[vehicle_wind.classes.light_truck]
coefficients = "T1"                # placeholder coefficients (docs/vehicles.md), NOT measured
area_m2 = 10.5                     # seed 001
h_ref_m = 1.5                      # seed 001
weight_n = {WEIGHT_N}               # placeholder: 9 t
track_m = 2.2
vehicles = ["lt01"]

[[vehicles]]
name = "lt01"
lane = 1
speed = 22.222222
[vehicles.model]
kind = "truck3d"
axle_weights = {AXLES_N}   # N: 9 t (placeholder) split 5/8, 3/8
axle_spacings = [{WHEELBASE_M:g}]
track_width = 2.2
"""


def timed(cmd, log):
    """Runs cmd; returns (exit code, wall s, CPU s = user + sys of that process, from wait4)."""
    t0 = time.monotonic()
    with open(log, "w") as f:
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT)
        _, status, ru = os.wait4(p.pid, 0)
    return os.waitstatus_to_exitcode(status), time.monotonic() - t0, ru.ru_utime + ru.ru_stime


def campaign_job(args, case, v, samples):
    """One `wvb run` (threads 1; --jobs campaigns run side by side)."""
    work = pathlib.Path(args.work)
    winds = WINDS_QS if case in ("qs", "lqs") else WINDS
    name, text = scenario(case, v, samples, winds, f"convoy_{v:g}kmh.csv")
    path = work / f"{name}.toml"
    path.write_text(text)
    out = work / "runs" / name
    out.mkdir(parents=True, exist_ok=True)
    rc, wall, cpu = timed(
        [args.wvb, "run", str(path), "--out", str(out), "--threads", "1", "--quiet"], work / f"{name}.log"
    )
    if rc == 0:
        # the accident rates with their Wilson intervals as wvb prints them
        with open(work / f"{name}.summary.txt", "w") as f:
            subprocess.run([args.wvb, "summary", str(out)], stdout=f, stderr=subprocess.STDOUT)
    return dict(case=case, speed_kmh=v, samples=samples, name=name, rc=rc, wall_s=round(wall, 2), cpu_s=round(cpu, 2))


def buffeting_job(args, model, u):
    """`wvb wind buffeting` at U for the 30 km/h scenario (the longest record: the finest cells)."""
    work = pathlib.Path(args.work)
    _, text = scenario(model, 30.0, 1, [u], "convoy_30kmh.csv", name=f"seed001_{model}_buffeting")
    path = work / "buffeting" / f"{model}_{u:g}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    out = work / "buffeting" / f"{model}_{u:g}"
    rc, wall, cpu = timed([args.wvb, "wind", "buffeting", str(path), "--out", str(out)], work / "buffeting" / f"{model}_{u:g}.log")
    row = dict(model=model, wind_mps=u, rc=rc, wall_s=round(wall, 2), cpu_s=round(cpu, 2))
    if rc == 0:
        for r in json.loads((out / "buffeting.json").read_text()):
            if r["point"] == "main_mid":
                row[f"fd_{r['quantity']}_rms"] = r["rms"]
                row[f"fd_{r['quantity']}_mean"] = r["mean"]
    return row


def probe_job(args, v, u):
    """`wvb simulate --sample 0` of the lu campaign at (U, V): when each truck's largest lane offset
    and its lift-off happen, counted from the truck's start (APPROACH_M before the deck)."""
    import pyarrow.parquet as pq

    work = pathlib.Path(args.work)
    name = f"seed001_lu_{v:g}kmh"
    k = WINDS.index(u)
    n = args.samples["lu"]
    out = work / "probe" / f"{v:g}_{u:g}"
    rc, wall, cpu = timed(
        [args.wvb, "simulate", str(work / f"{name}.toml"), "--sample", str(k * n), "--samples", str(n), "--seed", "1", "--out", str(out)],
        work / "probe" / f"{v:g}_{u:g}.log",
    )
    row = dict(speed_kmh=v, wind_mps=u, sample=k * n, rc=rc, cpu_s=round(cpu, 2))
    if rc != 0:
        return row
    tb = pq.read_table(out / "histories.parquet")
    t = tb.column("t_s").to_pylist()
    summ = [r for r in json.loads((out / "summary.json").read_text()) if "vehicle" in r]
    early, late, lifts_early, lifts = [], [], 0, 0
    for r in summ:
        y = tb.column(f"{r['vehicle']}_lateral_offset_m").to_pylist()
        act = [i for i, x in enumerate(y) if x != 0.0]
        if not act:
            continue
        t0 = t[act[0]]
        early.append(max(abs(y[i]) for i in act if t[i] < t0 + 10.0))
        late.append(max([abs(y[i]) for i in act if t[i] >= t0 + 10.0] or [0.0]))
        if r.get("lift_off_t_s") is not None:
            lifts += 1
            lifts_early += r["lift_off_t_s"] < t0 + 10.0
    row.update(
        max_offset_first_10s_m=max(early),
        max_offset_after_10s_m=max(late),
        trucks_over_0p5m_first_10s=sum(x > 0.5 for x in early),
        trucks_over_0p5m_after_10s=sum(x > 0.5 for x in late),
        lift_offs=lifts,
        lift_offs_first_10s=lifts_early,
    )
    (out / "histories.parquet").unlink(missing_ok=True)
    return row


def wilson(k, n, z=1.959963984540054):
    """95 % Wilson score interval of k events in n trials (stats::summary::wilson_interval)."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def collect(work, jobs):
    """study.csv: one row per (case, V, U) from the campaigns' samples.parquet."""
    import pyarrow.parquet as pq

    rows = []
    for j in jobs:
        if j["rc"] != 0:
            rows.append(dict(case=j["case"], speed_kmh=j["speed_kmh"], wind_mps="", status=f"rc {j['rc']}"))
            continue
        t = pq.read_table(work / "runs" / j["name"] / "samples.parquet").to_pylist()
        man = json.loads((work / "runs" / j["name"] / "manifest.json").read_text())
        by = {}
        for r in t:
            by.setdefault(r.get("wind_speed_mps", 0.0), {}).setdefault(r["sample_id"], {})[r["quantity"]] = r
        for u, samples in sorted(by.items()):
            ss = [s for s in samples.values() if all(x["status"] == "ok" for x in s.values())]
            n = len(ss)
            row = dict(
                case=j["case"], speed_kmh=j["speed_kmh"], wind_mps=u, n_samples=len(samples), n_ok=n,
                campaign_cpu_s=j["cpu_s"], campaign_wall_s=j["wall_s"], manifest_cpu_s=man.get("cpu_s"),
            )
            one = [s["displacement"] for s in ss]
            for kind in ("overturning", "side_slip", "yaw"):
                k = sum(kind in r["accident"].split("+") for r in one)
                lo, hi = wilson(k, n)
                row.update({f"n_{kind}": k, f"rate_{kind}": k / n if n else float("nan"), f"{kind}_lo": lo, f"{kind}_hi": hi})
            for key, flag in (("any", lambda r: r["accident"] != "none"), ("lift_off", lambda r: r["lift_off"])):
                k = sum(bool(flag(r)) for r in one)
                lo, hi = wilson(k, n)
                row.update({f"n_{key}": k, f"rate_{key}": k / n if n else float("nan"), f"{key}_lo": lo, f"{key}_hi": hi})
            if n:
                mean = lambda xs: sum(xs) / len(xs)
                row["min_wheel_force_ratio_mean"] = mean([r["min_wheel_force_n"] / (AXLES_N[1] / 2) for r in one])
                row["min_wheel_force_ratio_min"] = min(r["min_wheel_force_n"] / (AXLES_N[1] / 2) for r in one)
                row["max_ltr_mean"] = mean([r["max_ltr"] for r in one])
                row["max_av_mean"] = mean([r["max_av_mps2"] for r in one])
                row["comfort_level_max"] = max(r["comfort_level"] for r in one)
                row["comfort_level_median"] = sorted(r["comfort_level"] for r in one)[n // 2]
                if "max_lane_offset_m" in one[0]:
                    row["max_lane_offset_median_m"] = sorted(r["max_lane_offset_m"] for r in one)[n // 2]
                    row["max_yaw_median_rad"] = sorted(r["max_yaw_rad"] for r in one)[n // 2]
                row["cpu_s_per_sample"] = mean([r["cpu_s"] for r in one])
                for q in ("displacement", "lateral", "torsion"):
                    if "wind_rms" in ss[0][q]:
                        v2 = [s[q]["wind_rms"] ** 2 for s in ss]
                        m2 = mean(v2)
                        row[f"td_{q}_rms"] = math.sqrt(m2)
                        row[f"td_{q}_mean"] = mean([s[q]["wind_mean"] for s in ss])
                        if n > 1:  # standard error of sigma = 1/2 standard error of sigma^2 / sigma^2
                            sd = math.sqrt(sum((x - m2) ** 2 for x in v2) / (n - 1))
                            row[f"td_{q}_rms_se"] = 0.5 * sd / math.sqrt(n) / m2 * math.sqrt(m2)
            rows.append(row)
    return rows


def write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wvb", default="/work/bin/wvb-seed001c")
    ap.add_argument("--work", default="/tmp/seed001c")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--samples", default="lu=16,none=16,lqs=8,mqs=8,mbm=8,qs=2,smooth=4,calm=4")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--only-scenarios", action="store_true")
    ap.add_argument("--plot-only", action="store_true", help="only the plots and tables from the csv files")
    args = ap.parse_args()
    args.samples = {k: int(v) for k, v in (x.split("=") for x in args.samples.split(","))}
    work = pathlib.Path(args.work)

    # committed scenarios: the reference case and the rigid-road accident scenario
    (ROOT / "scenarios" / "seed001_convoy_80kmh.csv").write_text(convoy_csv(80.0))
    (ROOT / "scenarios" / "seed001_case.toml").write_text(
        scenario("lu", 80.0, 16, WINDS, "seed001_convoy_80kmh.csv", name="seed001_case")[1]
    )
    (ROOT / "scenarios" / "seed001_trucks.toml").write_text(trucks_scenario())
    if args.only_scenarios:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "logs").mkdir(exist_ok=True)
    if not args.plot_only:
        work.mkdir(parents=True, exist_ok=True)
        for v in SPEEDS:
            (work / f"convoy_{v:g}kmh.csv").write_text(convoy_csv(v))
        cases = args.cases.split(",")
        jobs = [(c, v, args.samples[c]) for c in cases for v in SPEEDS]
        jobs.sort(key=lambda j: (j[0] != "qs", j[1]))  # the slow qs campaigns first
        t0 = time.monotonic()
        load = open(OUT / "logs" / "load.txt", "w")
        done = []
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            futs = [ex.submit(campaign_job, args, *j) for j in jobs]
            futs += [ex.submit(buffeting_job, args, m, u) for m in MODELS for u in (WINDS_QS if m in ("qs", "lqs") else WINDS) if "lu" in cases]
            for f in cf.as_completed(futs):
                r = f.result()
                done.append(r)
                up = open("/proc/loadavg").read().split()[:3]
                print(f"{time.monotonic() - t0:7.1f} s {r}", flush=True)
                load.write(f"{time.monotonic() - t0:.0f} s: load {' '.join(up)} after {r.get('name', r.get('model'))}\n")
                load.flush()
        camp = [r for r in done if "case" in r]
        buf = [r for r in done if "model" in r]
        probes = []
        if "lu" in cases:
            with cf.ThreadPoolExecutor(args.jobs) as ex:
                futs = [ex.submit(probe_job, args, v, u) for v in SPEEDS for u in (15.0, 25.0, 35.0)]
                probes = [f.result() for f in futs]
        rc, wall, cpu = timed(
            [args.wvb, "vehicle", "accident", str(ROOT / "scenarios" / "seed001_trucks.toml"),
             "--speeds-kmh", ",".join(str(v) for v in range(0, 181, 10)), "--out", str(work / "accident")],
            work / "accident.log",
        )
        total = time.monotonic() - t0
        print(f"study wall {total:.1f} s; vehicle accident rc {rc} wall {wall:.2f} s cpu {cpu:.2f} s", flush=True)
        write_csv(OUT / "campaigns.csv", sorted(camp, key=lambda r: (CASES.index(r["case"]), r["speed_kmh"])))
        write_csv(OUT / "buffeting.csv", sorted(buf, key=lambda r: (MODELS.index(r["model"]), r["wind_mps"])))
        write_csv(OUT / "probes.csv", probes)
        write_csv(OUT / "study.csv", collect(work, camp))
        (OUT / "logs" / "cost.json").write_text(json.dumps(dict(
            wall_s=round(total, 1), campaigns_cpu_s=round(sum(r["cpu_s"] for r in camp), 1),
            buffeting_cpu_s=round(sum(r["cpu_s"] for r in buf), 1), probes_cpu_s=round(sum(r["cpu_s"] for r in probes), 1),
            accident_cpu_s=round(cpu, 2), jobs=args.jobs, wvb=args.wvb), indent=1))
        for r in camp:
            sfile = work / f"{r['name']}.summary.txt"
            if sfile.exists():
                (OUT / "logs" / f"{r['name']}.summary.txt").write_text(sfile.read_text())
        import pyarrow.parquet as pq

        t = pq.read_table(work / "accident" / "accident.parquet").to_pylist()
        with open(OUT / "accident_road.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["vehicle", "speed_kmh", "overturn_wind_mps", "sideslip_wind_mps"])
            w.writeheader()
            for r in t:
                w.writerow({k: r[k] for k in w.fieldnames})
    plots()
    tables()


def tables():
    pass


def plots():
    pass


if __name__ == "__main__":
    sys.exit(main())
