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
                               [--only-scenarios] [--plot-only] [--deck-modes]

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
APPROACH_M = 100.0  # the vehicles' run-in before the deck (solver.approach, roughness.approach_m)
ENTRY_RAMP_S = 0.0  # [vehicle_wind] entry_ramp_s; 0: no ramp, the second pass (--entry-ramp, --approach)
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
approach = {APPROACH_M:g}{"" if APPROACH_M == 100.0 else "                   # covers the entry ramp at 130 km/h"}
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
""" + ("" if APPROACH_M == 100.0 else f"approach_m = {APPROACH_M:g}                  # the vehicles start here: covers the entry ramp\n")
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
""" + (f"entry_ramp_s = {ENTRY_RAMP_S:g}                # wind loads rise over each truck's first {ENTRY_RAMP_S:g} s (docs/vehicles.md)\n" if ENTRY_RAMP_S else "") + f"""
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
    out.mkdir(parents=True, exist_ok=True)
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


def deck_modes(args):
    """buffeting_deck_modes.csv: `wvb wind buffeting` of `lu` (30 km/h scenario) with the 22 deck
    modes of `[bridge.modes] min_deck_fraction = 0.4` beside the plain lowest 22 (buffeting.csv)."""
    work = pathlib.Path(args.work) / "deck_modes"
    work.mkdir(parents=True, exist_ok=True)
    base = {float(r["wind_mps"]): r for r in csv.DictReader(open(OUT / "buffeting.csv")) if r["model"] == "lu"}
    rows = []
    for u in WINDS:
        _, t = scenario("lu", 30.0, 1, [u], "convoy_30kmh.csv", name="seed001_lu_deck_modes")
        t = t.replace('method = "lanczos"\n', 'method = "lanczos"\nmin_deck_fraction = 0.4          # deck modes only\n')
        t = t.replace("spacing_f_hz = 0.3              # covers the 22 modes (<= 0.275 Hz)", "spacing_f_hz = 0.45             # covers the 22 deck modes (<= 0.430 Hz)")
        path = work / f"lu_{u:g}.toml"
        path.write_text(t)
        out = work / f"lu_{u:g}"
        subprocess.run([args.wvb, "wind", "buffeting", str(path), "--out", str(out)], check=True, capture_output=True)
        row = {"wind_mps": u}
        for x in json.loads((out / "buffeting.json").read_text()):
            if x["point"] == "main_mid":
                q = x["quantity"]
                plain = float(base[u][f"fd_{q}_rms"])
                row.update({f"fd_{q}_rms": x["rms"], f"plain_{q}_rms": plain, f"change_{q}_pct": 100 * (x["rms"] / plain - 1)})
        rows.append(row)
    write_csv(OUT / "buffeting_deck_modes.csv", rows)


def wilson(k, n, z=1.959963984540054):
    """95 % Wilson score interval of k events in n trials (stats::summary::wilson_interval)."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def collect(work, jobs, buf):
    """study.csv: one row per (case, V, U) from the campaigns' samples.parquet."""
    import pyarrow.parquet as pq

    fd_mean = {
        (r["model"], float(r["wind_mps"]), q): float(r[f"fd_{q}_mean"])
        for r in buf
        for q in ("displacement", "lateral", "torsion")
        if r.get(f"fd_{q}_mean") not in (None, "")
    }
    fd_mean.update({("smooth", u, q): v for (m, u, q), v in fd_mean.items() if m == "lu"})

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
                        # sigma^2 about the frequency domain's mean static response (the same
                        # R q-bar): a record's own mean would drop the slowest gusts' variance
                        fdm = fd_mean.get((j["case"], u, q))
                        v2 = [s[q]["wind_rms"] ** 2 + ((s[q]["wind_mean"] - fdm) ** 2 if fdm is not None else 0.0) for s in ss]
                        m2 = mean(v2)
                        row[f"td_{q}_rms"] = math.sqrt(m2)
                        row[f"td_{q}_mean"] = mean([s[q]["wind_mean"] for s in ss])
                        if n > 1 and m2 > 0:  # standard error of sigma = 1/2 standard error of sigma^2 / sigma^2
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
    global OUT, APPROACH_M, ENTRY_RAMP_S
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wvb", default="/work/bin/wvb-seed001c")
    ap.add_argument("--work", default="/tmp/seed001c")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--samples", default="lu=16,none=16,lqs=8,mqs=8,mbm=8,qs=2,smooth=4,calm=4")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--only-scenarios", action="store_true")
    ap.add_argument("--plot-only", action="store_true", help="only the plots and tables from the csv files")
    ap.add_argument("--finish-from-log", help="the driver's output of a pass that stopped after its campaigns")
    ap.add_argument("--deck-modes", action="store_true", help="only buffeting_deck_modes.csv (min_deck_fraction)")
    ap.add_argument("--entry-ramp", type=float, default=0.0, help="[vehicle_wind] entry_ramp_s (s); 0: none")
    ap.add_argument("--approach", type=float, default=APPROACH_M, help="solver.approach and roughness.approach_m (m)")
    ap.add_argument("--speeds", default=",".join(f"{v:g}" for v in SPEEDS), help="convoy speeds (km/h) of the campaigns")
    ap.add_argument("--cases-at", default="", help="case=V,... : run these cases at this speed only (the --speeds for the rest)")
    ap.add_argument("--out", default=str(OUT), help="where the csv files, tables and plots go")
    ap.add_argument("--buffeting-from", help="a buffeting.csv to reuse instead of running `wvb wind buffeting`")
    args = ap.parse_args()
    OUT, APPROACH_M, ENTRY_RAMP_S = pathlib.Path(args.out), args.approach, args.entry_ramp
    args.samples = {k: int(v) for k, v in (x.split("=") for x in args.samples.split(","))}
    work = pathlib.Path(args.work)

    # committed scenarios: the reference case and the rigid-road accident scenario; with the
    # entry ramp or another approach the reference case goes beside that pass's tables
    (ROOT / "scenarios" / "seed001_convoy_80kmh.csv").write_text(convoy_csv(80.0))
    second_pass = ENTRY_RAMP_S == 0.0 and APPROACH_M == 100.0
    OUT.mkdir(parents=True, exist_ok=True)
    (ROOT / "scenarios" / "seed001_case.toml" if second_pass else OUT / "seed001_case.toml").write_text(
        scenario("lu", 80.0, 16, WINDS, "seed001_convoy_80kmh.csv" if second_pass else "../../../scenarios/seed001_convoy_80kmh.csv", name="seed001_case")[1]
    )
    (ROOT / "scenarios" / "seed001_trucks.toml").write_text(trucks_scenario())
    if args.only_scenarios:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "logs").mkdir(exist_ok=True)
    if args.deck_modes:
        deck_modes(args)
        return
    if args.finish_from_log:
        import ast

        lines = [x.split(" s ", 1) for x in open(args.finish_from_log) if x.strip().endswith("}") and " s {" in x]
        done = [ast.literal_eval(d.strip()) for _, d in lines]
        wall = max(float(t) for t, _ in lines)
        finish(args, work, args.cases.split(","), done, time.monotonic() - wall)
        plots()
        tables()
        return
    if not args.plot_only:
        work.mkdir(parents=True, exist_ok=True)
        for v in SPEEDS:
            (work / f"convoy_{v:g}kmh.csv").write_text(convoy_csv(v))
        cases = args.cases.split(",")
        speeds = [float(v) for v in args.speeds.split(",")]
        at = {c: [float(v)] for c, v in (x.split("=") for x in args.cases_at.split(",") if x)}
        jobs = [(c, v, args.samples[c]) for c in cases for v in at.get(c, speeds)]
        jobs.sort(key=lambda j: (j[0] != "qs", j[1]))  # the slow qs campaigns first
        t0 = time.monotonic()
        load = open(OUT / "logs" / "load.txt", "w")
        done = []
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            futs = [ex.submit(campaign_job, args, *j) for j in jobs]
            if args.buffeting_from:  # the frequency domain does not see the vehicles: reuse a pass's
                done += [dict(r, wind_mps=float(r["wind_mps"]), rc=int(r["rc"]), cpu_s=float(r["cpu_s"])) for r in csv.DictReader(open(args.buffeting_from))]
            else:
                futs += [ex.submit(buffeting_job, args, m, u) for m in MODELS for u in (WINDS_QS if m in ("qs", "lqs") else WINDS) if "lu" in cases]
            for f in cf.as_completed(futs):
                r = f.result()
                done.append(r)
                up = open("/proc/loadavg").read().split()[:3]
                print(f"{time.monotonic() - t0:7.1f} s {r}", flush=True)
                load.write(f"{time.monotonic() - t0:.0f} s: load {' '.join(up)} after {r.get('name', r.get('model'))}\n")
                load.flush()
        finish(args, work, cases, done, t0)
    else:  # redo the collection from the campaigns' tables when they are still there
        camp = [dict(r, speed_kmh=float(r["speed_kmh"]), rc=int(r["rc"]), cpu_s=float(r["cpu_s"]), wall_s=float(r["wall_s"])) for r in csv.DictReader(open(OUT / "campaigns.csv"))]
        buf = list(csv.DictReader(open(OUT / "buffeting.csv")))
        if all((work / "runs" / r["name"] / "samples.parquet").exists() for r in camp if r["rc"] == 0):
            write_csv(OUT / "study.csv", collect(work, camp, buf))
    plots()
    tables()


def finish(args, work, cases, done, t0):
    """After the campaigns and buffeting runs (`done`, their rows): the probes, the rigid-road
    accident tool, and every csv file. `--finish-from-log LOG` re-enters here with the rows the
    driver printed, when a pass stopped after its campaigns."""
    camp = [r for r in done if "case" in r]
    buf = [r for r in done if "model" in r]
    probes = []
    if "lu" in cases:
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            futs = [ex.submit(probe_job, args, v, u) for v in sorted({r["speed_kmh"] for r in camp if r["case"] == "lu"}) for u in (15.0, 25.0, 35.0)]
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
    write_csv(OUT / "study.csv", collect(work, camp, buf))
    (OUT / "logs" / "cost.json").write_text(json.dumps(dict(
        wall_s=round(total, 1), campaigns_cpu_s=round(sum(r["cpu_s"] for r in camp), 1),
        buffeting_cpu_s=0.0 if args.buffeting_from else round(sum(r["cpu_s"] for r in buf), 1), buffeting_from=args.buffeting_from, probes_cpu_s=round(sum(r["cpu_s"] for r in probes), 1),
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


def load_rows():
    rows = list(csv.DictReader(open(OUT / "study.csv")))
    for r in rows:
        for k, v in list(r.items()):
            if k not in ("case", "status"):
                try:
                    r[k] = float(v)
                except ValueError:
                    r[k] = float("nan")
    return rows


def pick(rows, case, v, u):
    r = [x for x in rows if x["case"] == case and x["speed_kmh"] == v and x["wind_mps"] == u]
    return r[0] if r else None


def road_speed(u, col):
    """The rigid road's accident driving speed at wind speed u (km/h; inf above 180 km/h)."""
    road = [r for r in csv.DictReader(open(OUT / "accident_road.csv")) if r["vehicle"] == "light_truck"]
    pts = [(float(r["speed_kmh"]), float(r[col])) for r in road]
    for (v0, w0), (v1, w1) in zip(pts, pts[1:]):
        if w0 >= u >= w1:
            return v0 + (v1 - v0) * (w0 - u) / (w0 - w1)
    return float("inf") if u < pts[-1][1] else 0.0


def tables():
    """results/seed001/tables.md: the README's tables, from the csv files."""
    rows = load_rows()
    buf = {(r["model"], float(r["wind_mps"])): r for r in csv.DictReader(open(OUT / "buffeting.csv"))}
    g = lambda r, k: float(r[k]) if r and r.get(k) not in (None, "") else float("nan")
    out = []
    sc = {"displacement": 1e3, "lateral": 1e3, "torsion": 1e3}
    out.append("## Main mid-span RMS: frequency domain (`wvb wind buffeting`) and time domain (30 km/h campaigns)\n")
    out.append("vertical and lateral in mm, torsion in mrad; td: sqrt of the mean over the campaign's samples of")
    out.append("sigma^2 about the mean static response, +- its standard error; n samples\n")
    out.append("U (m/s) | model | n | vertical fd | vertical td | lateral fd | lateral td | torsion fd | torsion td")
    out.append("---|---|---|---|---|---|---|---|---")
    spread = {}
    for u in WINDS:
        for m in MODELS:
            fd, td = buf.get((m, u)), pick(rows, m, 30.0, u)
            if not fd and not td:
                continue
            if fd and fd["rc"] != "0":
                out.append(f"{u:g} | {m} | | refused: unstable | | | | |")
                continue
            cells = []
            for q in ("displacement", "lateral", "torsion"):
                f, t, e = g(fd, f"fd_{q}_rms") * sc[q], g(td, f"td_{q}_rms") * sc[q], g(td, f"td_{q}_rms_se") * sc[q]
                cells += [f"{f:.4g}", f"{t:.4g} ± {e:.2g}" if t == t else "–"]
                for dom, x in (("fd", f), ("td", t)):
                    if x == x:
                        spread.setdefault((u, q, dom), []).append((x, m))
            out.append(f"{u:g} | {m} | {g(td, 'n_ok'):.0f} | " + " | ".join(cells))
    out.append("\n## Spread between the five models: (max - min)/min of the mid-span RMS\n")
    out.append("U (m/s) | quantity | domain | models | spread | min (model) | max (model)")
    out.append("---|---|---|---|---|---|---")
    for (u, q, dom), xs in sorted(spread.items()):
        lo, hi = min(xs), max(xs)
        out.append(f"{u:g} | {q} | {dom} | {len(xs)} | {100 * (hi[0] / lo[0] - 1):.1f} % | {lo[0]:.4g} ({lo[1]}) | {hi[0]:.4g} ({hi[1]})")

    out.append("\n## Accident rates per sample (a sample = the convoy of 20 trucks), 95 % Wilson intervals\n")
    out.append("k/n [lower, upper] of samples in which any truck of the convoy set the flag")
    for kind in ("overturning", "side_slip", "yaw", "lift_off"):
        out.append(f"\n### {kind}\n")
        cases = [c for c in MODELS + ["none", "smooth"] if any(r["case"] == c for r in rows)]
        out.append("U (m/s) | V (km/h) | " + " | ".join(cases))
        out.append("---|---|" + "---|" * len(cases))
        for u in WINDS:
            for v in SPEEDS:
                cells = []
                for c in cases:
                    r = pick(rows, c, v, u)
                    cells.append(f"{g(r, 'n_' + kind):.0f}/{g(r, 'n_ok'):.0f} [{g(r, kind + '_lo'):.2f}, {g(r, kind + '_hi'):.2f}]" if r else "–")
                out.append(f"{u:g} | {v:g} | " + " | ".join(cells))

    out.append("\n## Vehicle criteria (means over the samples of the convoy's extremes)\n")
    cases = [c for c in MODELS + ["none", "smooth"] if any(r["case"] == c for r in rows)]
    for title, key, fmt in (
        ("min wheel force / static rear wheel load, mean of the samples' minima", "min_wheel_force_ratio_mean", "{:.3f}"),
        ("largest seat a_v of the convoy (m/s²), mean over the samples", "max_av_mean", "{:.3f}"),
        ("comfort level (ISO 2631-1 Annex C) of that a_v, median", "comfort_level_median", "{:.0f}"),
        ("largest lane offset of the convoy (m), median", "max_lane_offset_median_m", "{:.3f}"),
        ("largest yaw of the convoy (rad), median", "max_yaw_median_rad", "{:.3f}"),
    ):
        out.append(f"\n### {title}\n")
        out.append("U (m/s) | V (km/h) | " + " | ".join(cases))
        out.append("---|---|" + "---|" * len(cases))
        for u in WINDS:
            for v in SPEEDS:
                out.append(f"{u:g} | {v:g} | " + " | ".join(fmt.format(g(pick(rows, c, v, u), key)) if pick(rows, c, v, u) else "–" for c in cases))
        if key == "max_av_mean":
            out.append("no wind (calm, rough deck) | | " + ", ".join(f"{v:g} km/h: {g(pick(rows, 'calm', v, 0.0), key):.3f}" for v in SPEEDS))

    out.append("\n## Accident driving speed against wind speed\n")
    out.append("road: `wvb vehicle accident` (steady mean wind, quasi-static); bridge: the lowest convoy speed of the grid")
    out.append("whose overturning rate's Wilson interval excludes 0 (a rate > 0 seen), per case\n")
    out.append("U (m/s) | road, overturning (km/h) | road, side-slip μ = 0.5 (km/h) | bridge and still deck: lowest V with overturning")
    out.append("---|---|---|---")
    fmtv = lambda x: "> 180" if x == float("inf") else f"{x:.0f}"
    for u in WINDS:
        cells = []
        for c in MODELS + ["none"]:
            vs = [v for v in SPEEDS if (r := pick(rows, c, v, u)) and g(r, "n_overturning") > 0]
            if any(pick(rows, c, v, u) for v in SPEEDS):
                ran = "/".join(f"{v:g}" for v in SPEEDS if pick(rows, c, v, u))
                cells.append(f"{c} {min(vs):g}" if vs else f"{c} none of {ran}")
        out.append(f"{u:g} | {fmtv(road_speed(u, 'overturn_wind_mps'))} | {fmtv(road_speed(u, 'sideslip_wind_mps'))} | " + ", ".join(cells))

    probes = list(csv.DictReader(open(OUT / "probes.csv")))
    out.append("\n## When the lane offsets and lift-offs happen (lu, `wvb simulate --sample`, first sample of each speed)\n")
    out.append("U (m/s) | V (km/h) | max offset, first 10 s of each truck (m) | after (m) | trucks > 0.5 m: first 10 s / after | lift-offs: first 10 s / all")
    out.append("---|---|---|---|---|---")
    for p in sorted(probes, key=lambda p: (float(p["wind_mps"]), float(p["speed_kmh"]))):
        if p["rc"] != "0":
            continue
        out.append(
            f"{float(p['wind_mps']):g} | {float(p['speed_kmh']):g} | {float(p['max_offset_first_10s_m']):.3f} | {float(p['max_offset_after_10s_m']):.3f} | "
            f"{p['trucks_over_0p5m_first_10s']} / {p['trucks_over_0p5m_after_10s']} | {p['lift_offs_first_10s']} / {p['lift_offs']}"
        )

    camp = list(csv.DictReader(open(OUT / "campaigns.csv")))
    out.append("\n## Cost per campaign (`wvb run --threads 1`, two campaigns side by side)\n")
    out.append("campaign | samples | rc | wall (s) | CPU (s) | CPU per sample (s)")
    out.append("---|---|---|---|---|---")
    for r in camp:
        nw = len(WINDS_QS if r["case"] in ("qs", "lqs") else WINDS) if r["case"] != "calm" else 1
        ns = int(r["samples"]) * nw
        out.append(f"{r['name']} | {ns} | {r['rc']} | {float(r['wall_s']):.1f} | {float(r['cpu_s']):.1f} | {float(r['cpu_s']) / ns:.2f}")
    base_file = ROOT / "results" / "seed001" / "study.csv"
    if ENTRY_RAMP_S and base_file.exists():
        # the same cells of the second pass (no ramp, 100 m approach): what the start transient did
        base = list(csv.DictReader(open(base_file)))
        out.append(f"\n## Against the second pass (no ramp, 100 m approach): k/n of samples per flag, second pass -> entry ramp {ENTRY_RAMP_S:g} s\n")
        out.append("case | V (km/h) | U (m/s) | side-slip | yaw | overturning | lift-off | min wheel force / static (mean) | max seat a_v (mean, m/s²) | lane offset (median, m)")
        out.append("---|---|---|---|---|---|---|---|---|---")
        for r in rows:
            b = [x for x in base if x["case"] == r["case"] and float(x["speed_kmh"]) == r["speed_kmh"] and x["wind_mps"] not in ("", None) and float(x["wind_mps"]) == r["wind_mps"]]
            if not b or r["case"] == "calm":
                continue
            b = b[0]
            fl = lambda k: f"{float(b['n_' + k]):.0f}/{float(b['n_ok']):.0f} -> {r['n_' + k]:.0f}/{r['n_ok']:.0f}"
            nums = " | ".join(f"{float(b[k]):{f}} -> {r[k]:{f}}" for k, f in (("min_wheel_force_ratio_mean", ".3f"), ("max_av_mean", ".3f"), ("max_lane_offset_median_m", ".3g")))
            out.append(f"{r['case']} | {r['speed_kmh']:g} | {r['wind_mps']:g} | {fl('side_slip')} | {fl('yaw')} | {fl('overturning')} | {fl('lift_off')} | {nums}")
    title = f"third pass, with the entry ramp ({ENTRY_RAMP_S:g} s, approach {APPROACH_M:g} m)" if ENTRY_RAMP_S else "second pass"
    (OUT / "tables.md").write_text(f"# Tables of the seed 001 study, {title} (written by scripts/seed001.py)\n\n" + "\n".join(out) + "\n")


def plots():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "seed001"
    rows = load_rows()
    buf = list(csv.DictReader(open(OUT / "buffeting.csv")))
    g = lambda r, k: float(r[k]) if r and r.get(k) not in (None, "") else float("nan")

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "svg"):  # no date in the files, fixed SVG ids: redrawing gives the same bytes
            fig.savefig(OUT / f"{name}.{ext}", dpi=100, metadata={"Date": None} if ext == "svg" else {"Software": None})
        plt.close(fig)

    # finding 4: mid-span RMS per model against U, frequency and time domain
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (q, unit) in zip(axs, [("displacement", "mm"), ("lateral", "mm"), ("torsion", "mrad")]):
        for i, m in enumerate(MODELS):
            pts = sorted((float(r["wind_mps"]), g(r, f"fd_{q}_rms")) for r in buf if r["model"] == m and r["rc"] == "0")
            ax.plot([p[0] for p in pts], [p[1] * 1e3 for p in pts], "-", color=f"C{i}", label=f"{m}, frequency domain")
            td = sorted((r["wind_mps"], g(r, f"td_{q}_rms"), g(r, f"td_{q}_rms_se")) for r in rows if r["case"] == m and r["speed_kmh"] == 30.0)
            ax.errorbar([p[0] + 0.3 * (i - 2) for p in td], [p[1] * 1e3 for p in td], yerr=[p[2] * 1e3 for p in td], fmt="o", ms=3, color=f"C{i}", capsize=2, label=f"{m}, time domain (campaign, ± s.e.)")
        ax.set_xlabel("mean wind speed U (m/s)")
        ax.set_ylabel(f"main mid-span RMS {'vertical' if q == 'displacement' else q} ({unit})")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=6)
    fig.suptitle("Finding 4: mid-span RMS by deck model (placeholder coefficients)")
    save(fig, "rms_by_model")

    # finding 3: accident rates per model
    fig, axs = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    for ax, v in zip(axs, SPEEDS):
        for i, c in enumerate(MODELS + ["none"]):
            pts = sorted((r["wind_mps"], r["rate_overturning"], r["overturning_lo"], r["overturning_hi"]) for r in rows if r["case"] == c and r["speed_kmh"] == v)
            if not pts:
                continue
            x = [p[0] + 0.25 * (i - 2.5) for p in pts]
            ax.errorbar(x, [p[1] for p in pts], yerr=[[p[1] - p[2] for p in pts], [p[3] - p[1] for p in pts]], fmt="o-" if c != "none" else "s--", ms=3, capsize=2, color=f"C{i}" if c != "none" else "k", label=c if c != "none" else "none (still deck)")
        ax.set_title(f"convoy at {v:g} km/h")
        ax.set_xlabel("mean wind speed U (m/s)")
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("overturning rate per convoy crossing (95 % Wilson)")
    axs[0].legend(fontsize=7)
    fig.suptitle("Finding 3: deck model and the overturning rate of the convoy")
    save(fig, "vehicle_by_model")

    # finding 1: comfort, rough vs smooth vs calm
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for i, v in enumerate(SPEEDS):
        for c, mk, lab in (("lu", "o-", "rough deck, wind"), ("smooth", "s--", "smooth deck, wind")):
            # cells where a truck lost control (yaw or overturning) are left out: their a_v is
            # that of a spinning truck
            pts = sorted(
                (r["wind_mps"], r["max_av_mean"])
                for r in rows
                if r["case"] == c and r["speed_kmh"] == v and r["n_yaw"] == 0 and r["n_overturning"] == 0
            )
            ax.plot([p[0] for p in pts], [p[1] for p in pts], mk, color=f"C{i}", ms=4, label=f"{lab}, {v:g} km/h")
        calm = pick(rows, "calm", v, 0.0)
        if calm:
            ax.axhline(calm["max_av_mean"], color=f"C{i}", ls=":", lw=1, label=f"rough deck, no wind, {v:g} km/h")
    ax.set_xlabel("mean wind speed U (m/s)")
    ax.set_ylabel("largest seat a_v of the convoy (m/s²), mean")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    ax.text(0.02, 0.02, "cells with a loss of control (yaw > 0.2 rad or overturning) left out", transform=ax.transAxes, fontsize=6)
    ax.set_title("Finding 1: roughness and wind in the ride comfort (deck model lu)")
    save(fig, "comfort_roughness")

    # finding 2: accident driving speed, road and bridge
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    road = [r for r in csv.DictReader(open(OUT / "accident_road.csv")) if r["vehicle"] == "light_truck"]
    ax.plot([float(r["overturn_wind_mps"]) for r in road], [float(r["speed_kmh"]) for r in road], "k-", label="rigid road, overturning (wvb vehicle accident)")
    ax.plot([float(r["sideslip_wind_mps"]) for r in road], [float(r["speed_kmh"]) for r in road], "k--", label="rigid road, side-slip μ = 0.5")
    for c, dx, col in (("lu", -0.5, "C3"), ("none", 0.5, "C7")):
        for r in rows:
            if r["case"] == c and r["wind_mps"] > 0:
                k, n = r["n_overturning"], r["n_ok"]
                ax.plot(r["wind_mps"] + dx, r["speed_kmh"], "x" if k else "o", mfc="none", ms=6 + 6 * (k / n if n else 0), color=col)
                ax.annotate(f"{k:.0f}/{n:.0f}", (r["wind_mps"] + dx, r["speed_kmh"]), textcoords="offset points", xytext=(3, 3), fontsize=5, color=col)
    ax.plot([], [], "x", color="C3", label="bridge (lu): overturning in k of n crossings")
    ax.plot([], [], "x", color="C7", label="still deck (none): the same gusts, deck without wind load")
    ax.set_xlabel("mean wind speed U (m/s)")
    ax.set_ylabel("driving speed (km/h)")
    ax.set_xlim(0, 50)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    ax.set_title("Finding 2: accident driving speed against wind speed")
    save(fig, "accident_speed")


if __name__ == "__main__":
    sys.exit(main())
