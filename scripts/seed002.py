#!/usr/bin/env python3
"""Seed 002's study (issue 15): a light-rail train on the Shanghai Yangtze River Bridge in wind.

Writes the case scenarios of seed 002 Table 1 from scenarios/seed002_bridge.toml, runs them with
`wvb simulate` (rail runs, several track / wind seeds where randomness matters), `wvb modal` (the
first lateral frequency of each lateral stiffness) and `wvb wind buffeting` (the deck's lateral and
vertical mean and RMS under the 30 m/s wind, which `simulate` does not output), collects
results/seed002/runs.csv (one row per run, with wall and CPU seconds) and results/seed002/cases.csv
(one row per case: mean, min and max over the seeds), and plots the seed's Figs. 4-7 as far as wvb
produces them (PNG + SVG).

    python3 scripts/seed002.py [--wvb /work/bin/wvb-main7] [--wvb-rail /work/bin/wvb-railwind]
                               [--work /tmp/seed002] [--seeds 1,2,3,4,5] [--cases 1,5,7,...]
                               [--plot-only]

Every train run uses --wvb-rail (wind in rail runs and the suspension springs' geometric stiffness)
when that binary exists, so all train cases share one car model; without it the windless train
cases run on --wvb and the windy ones (2, 3, 4, 6, 8-11) are listed as pending. The moving masses
(road vehicles), `wvb modal` and `wvb wind buffeting` run on --wvb.
Histories (≈ 57 MB per run) stay in the work directory; only decimated series of the figure cases
(seed 1) and the tables go to results/seed002/.
"""

import argparse
import csv
import json
import math
import os
import pathlib
import re
import sys

import numpy as np
import pyarrow.parquet as pq

sys.dont_write_bytecode = True  # no scripts/__pycache__ in the worktree
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from seed001 import timed

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "seed002"
BASE = ROOT / "scenarios" / "seed002_bridge.toml"

# --- the seed's case (§4.1) ----------------------------------------------------------------
SPEED = 25.0  # 90 km/h
N_CARS = 10  # 2 locomotives (cars 1 and 10) + 8 coaches (cars 2-9): coach k is car k + 1
CAR_SPACING = 19.0  # m, front wheelset to front wheelset (B-type car length)
TRACK_LANE = 1  # track 1 at Y = +2 m: the windward track for direction "-y"
U_DECK = 30.0  # m/s, mean wind at deck level
WIND_DT_S = 0.2  # s, the deck wind record step (Nyquist 2.5 Hz covers the modes below 2 Hz)
IZ_BASE = 600.0  # m^4, the tuned lateral second moment of scenarios/seed002_bridge.toml
IZ_FACTORS = [0.5, 1.0, 2.0, 4.0]  # cases 8-11
GRAVITY = 9.80665  # m/s^2, wvb's shared::GRAVITY
# metro preset (docs/rail.md): W = g (m_c/4 + m_t/2 + m_w) per axle
AXLE_N = GRAVITY * (35000.0 / 4 + 3000.0 / 2 + 1400.0)
AXLE_SPACINGS = [2.2, 10.4, 2.2]  # wheelbase 2.2 m, bogie centres 12.6 m
CONTACT_WIDTH = 1.493  # 2b, the wheels' contact points (m)
FIG_DECIMATE = 10  # series kept for the figures: every 10th step of 2 ms = 50 Hz

# Table 1 of seed 002 (as described in §4.2-4.6). wind: none | mean | natural | deck (natural wind
# on the deck only, none on the train); vehicle: train | moving-mass.
CASES = {
    1: {"label": "no wind", "wind": "none", "track": True, "vehicle": "train", "iz": 1.0},
    2: {"label": "mean wind", "wind": "mean", "track": True, "vehicle": "train", "iz": 1.0},
    3: {"label": "natural wind", "wind": "natural", "track": True, "vehicle": "train", "iz": 1.0},
    4: {"label": "bridge buffeting, no wind on the train", "wind": "deck", "track": True, "vehicle": "train", "iz": 1.0},
    5: {"label": "no irregularity, no wind", "wind": "none", "track": False, "vehicle": "train", "iz": 1.0},
    6: {"label": "no irregularity, natural wind", "wind": "natural", "track": False, "vehicle": "train", "iz": 1.0},
    7: {"label": "moving masses, no wind", "wind": "none", "track": False, "vehicle": "moving-mass", "iz": 1.0},
    8: {"label": "I_z x 0.5, natural wind", "wind": "natural", "track": True, "vehicle": "train", "iz": 0.5},
    9: {"label": "I_z x 1, natural wind", "wind": "natural", "track": True, "vehicle": "train", "iz": 1.0},
    10: {"label": "I_z x 2, natural wind", "wind": "natural", "track": True, "vehicle": "train", "iz": 2.0},
    11: {"label": "I_z x 4, natural wind", "wind": "natural", "track": True, "vehicle": "train", "iz": 4.0},
}
# The windless companions of cases 8-11 (the stiffness alone, no wind): run with the windless binary.
for k, f in zip((108, 109, 110, 111), IZ_FACTORS):
    CASES[k] = {"label": f"I_z x {f:g}, no wind", "wind": "none", "track": True, "vehicle": "train", "iz": f}
# The deck wind with the train as moving masses (runs without wind in rail runs): the bridge's
# response to the train's masses and the wind in one time-domain run.
CASES[702] = {"label": "moving masses, mean wind", "wind": "mean", "track": False, "vehicle": "moving-mass", "iz": 1.0}
CASES[703] = {"label": "moving masses, natural wind", "wind": "natural", "track": False, "vehicle": "moving-mass", "iz": 1.0}
# Track sensitivity (not the seed's): case 1 on rougher FRA classes, for the magnitude of the car
# accelerations against the seed's 1.503 m/s^2.
for k, cls in ((205, 5), (204, 4), (203, 3)):
    CASES[k] = {"label": f"FRA class {cls}, no wind", "wind": "none", "track": True, "vehicle": "train", "iz": 1.0, "track_class": cls}
# Cases that are the same scenario as another (same seeds, so the same bits): not run twice.
ALIAS = {9: 3, 109: 1}

CAR_METRICS = [
    ("body_acc_vertical_mps2", "acc_z_mps2"),
    ("body_acc_lateral_mps2", "acc_y_mps2"),
    ("derailment_q_over_p", "q_over_p"),
    ("load_reduction", "load_reduction"),
    ("wheelset_lateral_n", "h_n"),
    ("overturning", "overturning"),
    ("sperling_vertical", "sperling_z"),
    ("sperling_lateral", "sperling_y"),
]


def base_text(iz_factor):
    """The bridge scenario with I_z scaled (cases 8-11)."""
    text = BASE.read_text()
    if iz_factor != 1.0:
        text, n = re.subn(r"^iz = 600\.0 ", f"iz = {IZ_BASE * iz_factor:.1f} ", text, flags=re.MULTILINE)
        assert n == 1, "scenarios/seed002_bridge.toml: the `iz = 600.0` line moved"
    return text


def wind_block(kind):
    """[wind] + [wind.deck] for the deck: 30 m/s at deck level (the deck line is at the reference
    height, so the power law alpha = 0.12 changes nothing on it; wvb puts no wind on the pylons or
    cables), I_u = 12 % (placeholder, the seed gives none), Kaimal u / Lumley-Panofsky w,
    Davenport C = 7, the Sutong placeholder coefficients of docs/wind.md (the seed's measured
    ones are not given), flat-plate derivatives through the rational functions, Sears admittance.
    kind "mean": the static load only (model "static")."""
    model = "static" if kind == "mean" else "lu"
    s = f"""
[wind]
mean_speed_mps = {U_DECK:g}
reference_height_m = 60.0          # deck axis 60 m above the pile caps (README: estimate)
profile_exponent = 0.12            # seed 002 eq. 9 (acts only off the deck line)
turbulence_intensity_u = 0.12      # placeholder
spectrum_u = "kaimal"
spectrum_w = "lumley-panofsky"
coherence_cu = 7.0
coherence_cw = 7.0
dt_s = {WIND_DT_S:g}
duration_s = 600.0
direction = "-y"                   # towards -Y: track 1 (Y = +2 m) is windward
spin_up_s = 120.0

[wind.deck]
model = "{model}"
width_m = 51.5
depth_m = 5.0
air_density = 1.22
drag_reference = "B"
load_spacing_m = "auto"
# placeholders (docs/wind.md, NOT the seed's section-model values): C_D = 0.08,
# C_L = -0.10 + 4.5 alpha, C_M = 0.02 + 1.0 alpha (alpha in rad), linear on +-6 deg
coefficients = {{ alpha_deg = [-6.0, 0.0, 6.0], cd = [0.08, 0.08, 0.08], cl = [-0.571238898, -0.10, 0.371238898], cm = [-0.084719755, 0.02, 0.124719755] }}
"""
    if model == "lu":
        s += 'flutter_derivatives = "flat-plate"\nadmittance = "sears"\n'
    return s


def train_wind_block(kind):
    """[trains.wind] (wind in rail runs): the cars read the deck's wind record at their centres;
    "mean": the mean speed only; "deck": no wind on the train (case 4). The coefficients, the
    area (55 m^2) and the reference height (3.7 m) are the binary's placeholders."""
    if kind == "none":
        return ""
    if kind == "deck":
        return "[trains.wind]\nenabled = false                    # case 4: bridge buffeting, no wind on the train\n"
    s = '[trains.wind]\ncoefficients = "light-rail-placeholder"   # NOT measured (the seed\'s cross-slot values are not given)\n'
    if kind == "mean":
        s += "turbulence = false                 # the mean speed only\n"
    return s


def train_block(kind):
    return f"""
[[trains]]
name = "lrt"                       # cars lrt_c1 (locomotive), lrt_c2 ... lrt_c9 (coaches 1-8), lrt_c10 (locomotive)
speed = {SPEED:g}                      # m/s = 90 km/h
lane = {TRACK_LANE}
car_spacing = {CAR_SPACING:g}
{train_wind_block(kind)}[[trains.cars]]
preset = "metro"                   # locomotives and coaches share the placeholder metro preset
count = {N_CARS}
"""


def moving_mass_block():
    """Case 7: the cars' axle loads as moving masses on the track line (no vehicle DOF)."""
    s = ""
    for k in range(N_CARS):
        s += f"""
[[vehicles]]
name = "mm{k + 1}"
y = 2.0
speed = {SPEED:g}
entry_time = {k * CAR_SPACING / SPEED!r}
[vehicles.model]
kind = "moving_mass"
axle_weights = [{", ".join(f"{AXLE_N:.1f}" for _ in range(4))}]   # N, the metro car's static axle load
axle_spacings = {AXLE_SPACINGS}
track_width = {CONTACT_WIDTH}
"""
    return s


def track_block(cls):
    return f"""
[track]
spectrum = "fra"
class = {cls}                          # 6: "American six" (seed 002 §4.4)
approach_m = 150.0
"""


def scenario(case):
    c = CASES[case]
    s = base_text(c["iz"]).replace('name = "seed002_bridge"', f'name = "seed002_case{case}"', 1)
    s = f"# Seed 002 case {case}: {c['label']}. Written by scripts/seed002.py.\n" + s
    if c["track"]:
        s += track_block(c.get("track_class", 6))
    if c["wind"] != "none":
        s += wind_block(c["wind"])
    s += train_block(c["wind"]) if c["vehicle"] == "train" else moving_mass_block()
    return s


def needs_wind_binary(case):
    """Wind during a rail run (deck or train); road vehicles in wind run on any binary."""
    return CASES[case]["wind"] != "none" and CASES[case]["vehicle"] == "train"


def binary(args, case):
    """The binary of a case's runs, None when it needs the rail binary and that is missing."""
    if CASES[case]["vehicle"] == "train" and pathlib.Path(args.wvb_rail).exists():
        return args.wvb_rail
    return None if needs_wind_binary(case) else args.wvb


def seeds_for(case, seeds):
    """Randomness: the track (FRA class 6) and the turbulence; a smooth run without turbulence is
    deterministic."""
    c = CASES[case]
    return seeds if (c["track"] or c["wind"] in ("natural", "deck")) else [1]


def second_difference(x, dt):
    """(x[i+1] - 2x[i] + x[i-1]) / dt^2. For Newmark's average-acceleration rule this is exactly
    (a[i+1] + 2a[i] + a[i-1]) / 4 (x_{i+1} - x_i = dt v_i + dt^2 (a_i + a_{i+1}) / 4 and
    v_{i+1} - v_i = dt (a_i + a_{i+1}) / 2), a 1-2-1 average of the solver's own acceleration."""
    return (x[2:] - 2.0 * x[1:-1] + x[:-2]) / dt**2


def collect_run(out, case, seed, fig):
    row = {}
    summ = json.loads((out / "summary.json").read_text())
    if isinstance(summ, list):  # road vehicles (case 7): the response rows only
        summ = {"responses": [r for r in summ if "point" in r]}
    cars = summ.get("cars", [])
    if cars:
        for key, col in CAR_METRICS:
            # Q/P is infinite (JSON null) when a wheel's load reaches zero: the contact holds
            # the wheel on the rail (no jump, seed 002's assumption), so P can go negative
            row[col] = max(math.inf if c[key] is None else c[key] for c in cars)
        row["cars_wheel_unloaded"] = sum(1 for c in cars if c["load_reduction"] >= 1.0)
        row["h_kn"] = row.pop("h_n") / 1e3
        # the limits exceeded (the index names, e.g. "Q/P;ΔP/P̄") and by how many cars
        row["flags"] = ";".join(sorted({f.split(" = ")[0] for c in cars for f in c["flags"]}))
        row["cars_flagged"] = sum(1 for c in cars if c["flags"])
    for r in summ["responses"]:
        if r["point"] == "mid" and r["quantity"] == "displacement":
            row["mid_disp_z_peak_m"] = r["dynamic_peak"]
            row["mid_impact_factor"] = r["impact_factor"]
    h = pq.read_table(out / "histories.parquet")
    t = h.column("t_s").to_numpy()
    dt = t[1] - t[0]
    z = h.column("mid_displacement_dynamic_m").to_numpy()
    a = second_difference(z, dt)
    row["mid_disp_z_rms_m"] = float(np.sqrt(np.mean((z - z.mean()) ** 2)))
    row["mid_acc_z_max_mps2"] = float(np.abs(a).max())
    row["mid_acc_z_rms_mps2"] = float(np.sqrt(np.mean(a**2)))
    names = h.schema.names
    wind_col = "mid_displacement_wind_m"
    w = None
    if wind_col in names:  # wind-on runs: the wind-only run R_w on the same grid
        w = h.column(wind_col).to_numpy()
        aw = second_difference(w, dt)
        row["mid_disp_z_wind_mean_m"] = float(w.mean())
        row["mid_disp_z_wind_rms_m"] = float(np.sqrt(np.mean((w - w.mean()) ** 2)))
        row["mid_acc_z_wind_max_mps2"] = float(np.abs(aw).max())
        row["mid_acc_z_wind_rms_mps2"] = float(np.sqrt(np.mean(aw**2)))
    if fig and seed == 1:
        keep = {"t_s": t, "mid_disp_z_m": z, "mid_acc_z_mps2": np.concatenate(([0.0], a, [0.0]))}
        if w is not None:
            keep["mid_disp_z_wind_m"] = w
        for col, name in (
            ("lrt_c9_body_acc_z_mps2", "coach8_acc_z_mps2"),
            ("lrt_c9_body_acc_y_mps2", "coach8_acc_y_mps2"),
            ("lrt_c1_ws1_h_n", "loco1_ws1_h_n"),
            ("lrt_c9_on_deck", "coach8_on_deck"),
        ):
            if col in names:
                keep[name] = h.column(col).to_numpy().astype(float)
        for lat in ("mid_lateral_dynamic_m", "mid_lateral_m"):  # if a binary records it
            if lat in names:
                keep["mid_disp_y_m"] = h.column(lat).to_numpy()
        n = len(t)
        idx = np.arange(0, n, FIG_DECIMATE)
        with open(OUT / f"series_case{case}.csv", "w", newline="") as f:
            wr = csv.writer(f)
            wr.writerow(keep.keys())
            for i in idx:
                wr.writerow([f"{keep[k][i]:.6g}" for k in keep])
    return row


FIG_CASES = {1, 2, 3, 4, 5, 6, 7, 702, 703}


def run_simulate(args, case, seed):
    c = CASES[case]
    wvb = binary(args, case)
    work = pathlib.Path(args.work)
    (work / "scen").mkdir(parents=True, exist_ok=True)
    path = work / "scen" / f"case{case}.toml"
    path.write_text(scenario(case))
    out = work / "runs" / f"case{case}_s{seed}"
    out.mkdir(parents=True, exist_ok=True)
    row = {"case": case, "label": c["label"], "seed": seed, "binary": pathlib.Path(wvb).name}
    rc, wall, cpu = timed([wvb, "simulate", str(path), "--out", str(out), "--seed", str(seed)], out / "simulate.log")
    row.update(rc=rc, wall_s=round(wall, 2), cpu_s=round(cpu, 2), load1=round(os.getloadavg()[0], 2))
    if rc == 0:
        row.update(collect_run(out, case, seed, case in FIG_CASES))
        (out / "histories.parquet").unlink(missing_ok=True)
    else:
        row["error"] = (out / "simulate.log").read_text().strip().splitlines()[-1][:300]
    print(f"case {case} seed {seed}: rc {rc}, {wall:.1f} s wall, {cpu:.1f} CPU-s", flush=True)
    return row


def run_modal(args, f):
    """First lateral, vertical and torsional frequencies of the bridge with I_z x f."""
    work = pathlib.Path(args.work)
    path = work / "scen" / f"modal_iz{f:g}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(base_text(f))
    out = work / "modal" / f"iz{f:g}"
    out.mkdir(parents=True, exist_ok=True)
    rc, wall, cpu = timed([args.wvb, "modal", str(path), "--out", str(out)], out / "modal.log")
    assert rc == 0, (out / "modal.log").read_text()
    first = {}
    for m in pq.read_table(out / "modes.parquet").to_pylist():
        d = str(m["direction"])
        if d in ("vertical", "lateral", "torsion") and d not in first:
            first[d] = (m["mode"], m["frequency_hz"])
    return {
        "iz_factor": f,
        "iz_m4": IZ_BASE * f,
        "f_vertical_hz": first["vertical"][1],
        "f_lateral_hz": first["lateral"][1],
        "lateral_mode": first["lateral"][0],
        "f_torsion_hz": first["torsion"][1],
        "modal_wall_s": round(wall, 2),
        "modal_cpu_s": round(cpu, 2),
    }


def run_buffeting(args, f):
    """The deck alone under the natural 30 m/s wind (frequency domain): mean and RMS of the
    mid-span vertical and lateral displacement, and the RMS accelerations from the PSDs
    (sigma_a^2 = sum (2 pi n)^4 S(n) dn over the record's frequency cells)."""
    work = pathlib.Path(args.work)
    path = work / "scen" / f"buffeting_iz{f:g}.toml"
    text = base_text(f).replace('name = "seed002_bridge"', f'name = "seed002_buffeting_iz{f:g}"', 1)
    # the modal basis of the wind runs: every mode below 2 Hz (the wind record's band ends at 2.5 Hz)
    text = text.replace("n_modes = 60 ", "n_modes = 200\nf_max_hz = 2.0 ", 1)
    path.write_text(text + wind_block("natural"))
    out = work / "buffeting" / f"iz{f:g}"
    out.mkdir(parents=True, exist_ok=True)
    rc, wall, cpu = timed([args.wvb, "wind", "buffeting", str(path), "--out", str(out)], out / "buffeting.log")
    assert rc == 0, (out / "buffeting.log").read_text()
    stats = {(r["point"], r["quantity"]): r for r in json.loads((out / "buffeting.json").read_text())}
    psd = pq.read_table(out / "buffeting_psd.parquet").to_pylist()
    row = {"iz_factor": f, "buffeting_wall_s": round(wall, 2), "buffeting_cpu_s": round(cpu, 2)}
    for q, tag in (("displacement", "z"), ("lateral", "y")):
        row[f"wind_mid_disp_{tag}_mean_m"] = stats[("mid", q)]["mean"]
        row[f"wind_mid_disp_{tag}_rms_m"] = stats[("mid", q)]["rms"]
        cells = [(r["frequency_hz"], r["psd"]) for r in psd if r["point"] == "mid" and r["quantity"] == q]
        n = np.array([c[0] for c in cells])
        s = np.array([c[1] for c in cells])
        # the synthesis cells (field::synth::Grid::cell): [n - dn/2, n + dn/2], the first from
        # f_min = 1/T, the last to f_max = 1/(2 dt_s)
        dn = n[1] - n[0]
        width = np.minimum(n + dn / 2, 1.0 / (2 * WIND_DT_S)) - np.maximum(n - dn / 2, n[0])
        row[f"wind_mid_acc_{tag}_rms_mps2"] = float(np.sqrt(np.sum((2 * np.pi * n) ** 4 * s * width)))
        # the same sum without the weight must give the tool's own RMS (a check of the cells)
        rms = float(np.sqrt(np.sum(s * width)))
        assert abs(rms / stats[("mid", q)]["rms"] - 1) < 1e-9, (rms, stats[("mid", q)]["rms"])
    return row


def aggregate(runs, modal, buff):
    """cases.csv: per case the mean, min and max over its seeds of every run metric, the first
    lateral frequency of its bridge and the deck's frequency-domain wind response."""
    metrics = [
        "acc_z_mps2",
        "acc_y_mps2",
        "q_over_p",
        "load_reduction",
        "h_kn",
        "overturning",
        "sperling_z",
        "sperling_y",
        "cars_wheel_unloaded",
        "mid_disp_z_peak_m",
        "mid_disp_z_rms_m",
        "mid_acc_z_max_mps2",
        "mid_acc_z_rms_mps2",
        "mid_disp_z_wind_mean_m",
        "mid_disp_z_wind_rms_m",
        "mid_acc_z_wind_max_mps2",
        "mid_acc_z_wind_rms_mps2",
    ]
    rows = []
    for case, c in CASES.items():
        rs = [r for r in runs if r["case"] == ALIAS.get(case, case) and r.get("rc") == 0]
        row = {"case": case, "label": c["label"] + (f" (= case {ALIAS[case]})" if case in ALIAS else ""), "wind": c["wind"], "irregularity": c["track"], "vehicle": c["vehicle"], "iz_factor": c["iz"]}
        m = modal.get(c["iz"])
        if m:
            row["f_lateral_hz"] = round(m["f_lateral_hz"], 5)
        row["runs"] = len(rs)
        row["seeds"] = " ".join(str(r["seed"]) for r in rs)
        if not rs:
            row["status"] = "pending: needs wind in rail runs" if needs_wind_binary(case) else "not run"
        else:
            row["status"] = "done"
            row["binary"] = rs[0]["binary"]
            row["cpu_s_per_run"] = round(float(np.mean([r["cpu_s"] for r in rs])), 2)
            for k in metrics:
                v = [r[k] for r in rs if k in r and r[k] != ""]
                if v:
                    row[k] = f"{np.mean(v):.4g}"
                    row[k + "_min"] = f"{np.min(v):.4g}"
                    row[k + "_max"] = f"{np.max(v):.4g}"
        b = buff.get(c["iz"])
        if b and c["wind"] in ("mean", "natural", "deck"):
            # the deck's own wind response at mid-span (no train): mean always, RMS for the
            # turbulent cases
            row["wind_mid_disp_y_mean_m"] = f"{b['wind_mid_disp_y_mean_m']:.4g}"
            row["wind_mid_disp_z_mean_m"] = f"{b['wind_mid_disp_z_mean_m']:.4g}"
            if c["wind"] != "mean":
                for k in ("wind_mid_disp_y_rms_m", "wind_mid_disp_z_rms_m", "wind_mid_acc_y_rms_mps2", "wind_mid_acc_z_rms_mps2"):
                    row[k] = f"{b[k]:.4g}"
        rows.append(row)
    return rows


def write_csv(path, rows):
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def load_series(case):
    p = OUT / f"series_case{case}.csv"
    if not p.exists():
        return None
    with open(p) as f:
        r = csv.reader(f)
        head = next(r)
        data = np.array([[float(x) for x in row] for row in r])
    return {k: data[:, i] for i, k in enumerate(head)}


def tick_label(case):
    """Axis label of a case: the seed's number, 8*-11* for the windless stiffness companions,
    F5-F3 for the track-class sensitivity."""
    if 108 <= case <= 111:
        return f"{case - 100}*"
    if 203 <= case <= 205:
        return f"F{case - 200}"
    return str(case)


def plots():
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["svg.hashsalt"] = "seed002"
    import matplotlib.pyplot as plt

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(OUT / f"{name}.{ext}", dpi=110, metadata={"Date": None} if ext == "svg" else {"Software": None})
        plt.close(fig)

    cases = {int(r["case"]): r for r in read_csv(OUT / "cases.csv")}
    s = {k: load_series(k) for k in FIG_CASES}

    # Fig. 4 / 7: the mid-span lateral displacement. simulate records no lateral deck response,
    # so the deck's own wind response (frequency domain) is shown: mean and mean +- 3 sigma per
    # lateral stiffness, against no wind (0).
    b = read_csv(OUT / "bridge_wind.csv")
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    f_lat = [float(r["f_lateral_hz"]) for r in b]
    for tag, a, title in (("y", ax[0], "lateral (towards +Y)"), ("z", ax[1], "vertical (down)")):
        mean = np.array([float(r[f"wind_mid_disp_{tag}_mean_m"]) for r in b])
        rms = np.array([float(r[f"wind_mid_disp_{tag}_rms_m"]) for r in b])
        # the mean is the static response to the mean wind (the `static` model's, case 2)
        a.errorbar(f_lat, mean, yerr=3 * rms, fmt="o-", capsize=4, label="30 m/s: mean (= mean wind alone) ± 3σ of the buffeting")
        a.axhline(0.0, color="k", lw=0.8, label="no wind")
        for x, r in zip(f_lat, b):
            a.annotate(f"I_z×{float(r['iz_factor']):g}", (x, float(r[f"wind_mid_disp_{tag}_mean_m"])), textcoords="offset points", xytext=(4, 6), fontsize=8)
        a.set_xlabel("first lateral frequency (Hz)")
        a.set_ylabel(f"mid-span {title} displacement (m)")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle("Deck at mid-span under 30 m/s wind, no train (wvb wind buffeting)")
    save(fig, "fig4_7_midspan_wind_displacement")

    # Fig. 5: coach 8 vertical acceleration. Mean vs natural wind when both ran; otherwise the
    # windless run with and without irregularity.
    fig, ax = plt.subplots(figsize=(9, 3.8))
    pairs = [(2, "mean wind (case 2)"), (3, "natural wind (case 3)")]
    if not all(s.get(k) is not None for k, _ in pairs):
        pairs = [(1, "FRA class 6 track, no wind (case 1)"), (5, "no irregularity, no wind (case 5)")]
    for k, lab in pairs:
        d = s[k]
        on = d["coach8_on_deck"] > 0
        ax.plot(d["t_s"][on], d["coach8_acc_z_mps2"][on], lw=0.6, label=lab)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("coach 8 body vertical acceleration (m/s²)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Coach 8 (car 9) on the deck, seed 1, 50 Hz samples of the 2 ms record")
    save(fig, "fig5_coach8_vertical_acceleration")

    # Fig. 6: wheelset lateral force with and without irregularity.
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for k, lab in ((1, "FRA class 6 track (case 1)"), (5, "no irregularity (case 5)"), (3, "FRA 6, natural wind (case 3)"), (6, "no irregularity, natural wind (case 6)")):
        if s.get(k) is not None:
            d = s[k]
            ax.plot(d["t_s"], d["loco1_ws1_h_n"] / 1e3, lw=0.6, label=lab)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("locomotive 1, wheelset 1: H (kN)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Wheelset lateral force, seed 1")
    save(fig, "fig6_wheelset_lateral_force")

    # Mid-span vertical displacement: train vs moving masses vs smooth track (no wind).
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for k, lab in ((1, "train, FRA 6 (case 1)"), (5, "train, no irregularity (case 5)"), (7, "moving masses (case 7)")):
        if s.get(k) is not None:
            d = s[k]
            ax.plot(d["t_s"], d["mid_disp_z_m"], lw=0.8, label=lab)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("mid-span vertical displacement, down (m)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, "midspan_vertical_train_vs_moving_masses")

    # The deck with the train's masses: no wind, mean wind, natural wind (cases 7, 702, 703).
    if all(s.get(k) is not None for k in (7, 702, 703)):
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for k, lab in ((7, "no wind (case 7)"), (702, "mean wind 30 m/s (702)"), (703, "natural wind 30 m/s, seed 1 (703)")):
            d = s[k]
            ax[0].plot(d["t_s"], d["mid_disp_z_m"], lw=0.8, label=lab)
            ax[1].plot(d["t_s"], d["mid_acc_z_mps2"], lw=0.6, label=lab)
        ax[0].set_ylabel("mid-span vertical\ndisplacement, down (m)")
        ax[1].set_ylabel("mid-span vertical\nacceleration (m/s²)")
        ax[1].set_xlabel("t (s)")
        for a in ax:
            a.grid(alpha=0.3)
        ax[0].legend(fontsize=8)
        ax[0].set_title("Main-span centre under the train's masses (moving masses) in wind")
        save(fig, "midspan_moving_masses_in_wind")

    # Indices per case (bars with the seeds' range).
    done = [k for k in sorted(cases) if cases[k]["status"] == "done" and "acc_z_mps2" in cases[k] and cases[k]["acc_z_mps2"]]
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    for a, (key, lab) in zip(axs, (("acc_z_mps2", "max body acc. vertical (m/s²)"), ("acc_y_mps2", "max body acc. lateral (m/s²)"), ("h_kn", "max |H| (kN)"))):
        v = np.array([float(cases[k][key]) for k in done])
        lo = np.array([float(cases[k][key + "_min"]) for k in done])
        hi = np.array([float(cases[k][key + "_max"]) for k in done])
        x = np.arange(len(done))
        a.bar(x, v, yerr=[v - lo, hi - v], capsize=3, color="C0")
        a.set_xticks(x, [tick_label(k) for k in done], fontsize=8)
        a.set_xlabel("case (n*: windless; Fn: case 1 on FRA n)")
        a.set_ylabel(lab)
        a.grid(alpha=0.3, axis="y")
    fig.suptitle("Train indices per case: mean over seeds, bars = min-max")
    save(fig, "indices_by_case")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--wvb", default="/work/bin/wvb-main7")
    p.add_argument("--wvb-rail", default="/work/bin/wvb-railwind")
    p.add_argument("--work", default="/tmp/seed002")
    p.add_argument("--seeds", default="1,2,3,4,5")
    p.add_argument("--cases", default=",".join(str(k) for k in CASES))
    p.add_argument("--plot-only", action="store_true")
    args = p.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    if not args.plot_only:
        seeds = [int(x) for x in args.seeds.split(",")]
        modal = {f: run_modal(args, f) for f in IZ_FACTORS}
        buff = {f: run_buffeting(args, f) for f in IZ_FACTORS}
        write_csv(OUT / "bridge_wind.csv", [{**modal[f], **buff[f]} for f in IZ_FACTORS])
        old = read_csv(OUT / "runs.csv") if (OUT / "runs.csv").exists() else []
        wanted = [int(x) for x in args.cases.split(",")]
        runs = [r for r in old if int(r["case"]) not in wanted]
        for r in runs:  # rows read back from the CSV: numbers as numbers
            for k, v in r.items():
                try:
                    r[k] = int(v) if k in ("case", "seed", "rc", "cars_flagged", "cars_wheel_unloaded") else float(v)
                except ValueError:
                    pass
        for case in wanted:
            if case in ALIAS:
                continue
            if binary(args, case) is None:
                print(f"case {case}: pending ({args.wvb_rail} not found)")
                continue
            for seed in seeds_for(case, seeds):
                runs.append(run_simulate(args, case, seed))
        runs.sort(key=lambda r: (int(r["case"]), int(r["seed"])))
        write_csv(OUT / "runs.csv", runs)
        write_csv(OUT / "cases.csv", aggregate(runs, modal, buff))
    plots()


if __name__ == "__main__":
    main()
