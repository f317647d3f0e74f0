#!/usr/bin/env python3
"""Seed 000's validation study (issue 12): a single high-sided truck at 60 km/h crossing a
344 + 688 + 344 m cable-stayed bridge in the first upwind lane under a 10 m/s crosswind, with and
without the deck-vehicle aerodynamic interference.

Writes the scenario variants, runs them with `wvb simulate` (two at a time, `nice`), writes the
CSV tables of results/seed000/ and one plot per finding (PNG + SVG).

    python3 scripts/seed000.py [--wvb /work/bin/wvb-main3] [--work /tmp/seed000] [--jobs 2]
                               [--seeds 1,...,10] [--variants off,on,...] [--lateral] [--delay 0.05] [--gains-deg]
                               [--only-scenarios] [--plot-only]

Variants (each run for every seed: one wind and roughness realisation per seed):
- `windless`: no wind (roughness only);
- `off`: 10 m/s, deck model lu, no interference (the pure-deck and on-ground coefficients);
- `on`: the same wind with the interference: seed 000's segmental factors R_j(alpha) on the deck
  forces around the truck and a lane factor on the truck's coefficients (placeholders, README);
- `on_deck`, `on_vehicle`: each half of `on` alone;
- `on_x10`: the deck factors' deviations from 1 ten times larger (a sensitivity check);
- `still`: the truck in the same gusts, no wind load on the deck (deck model "none").
`--lateral` (needs a wvb with the slip-angle tyres and the driver, e.g. /work/bin/wvb-lateral)
adds `tyre_lateral = "slip"` and seed 000's driver to every variant (results go to the `lat_`
tables).

`wvb simulate` records the deck's vertical response only; for the mid-span lateral displacement
and torsion the runs use the generator's own modal basis exported by `wvb modal --export`, with
two response points added whose influence rows are the lateral and torsion shapes at mid-span
(`[bridge.import]`, WORK/scen/basis.json). The pass checks that this basis reproduces the
generator's vertical mid-span history (logs/import_check.txt).

The committed scenarios/seed000_case.toml (interference on, seed 1 in the README) is written by
the same functions; histories stay in WORK, results/seed000/ gets small CSV extracts.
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
OUT = ROOT / "results" / "seed000"

# --- the seed's case ---------------------------------------------------------------------------
SPANS = [344.0, 688.0, 344.0]
X_MID = 688.0  # main mid-span (deck starts at X = 0)
V = 60.0 / 3.6  # 60 km/h
APPROACH_M = 277.8  # the truck starts 277.8 m before the deck (seed 000 §5)
T_SHIFT = APPROACH_M / V  # seed's clock: t_seed = t_wvb + 16.668 s (on the deck at 16.668 s)
U = 10.0  # mean crosswind at the deck (m/s)
LANES = [-6.625, -2.875, 2.875, 6.625]  # dual two-lane carriageway, 3.75 m lanes, 2 m median
# wind towards +Y: the windward edge is at Y = -17 m, lane 1 (Y = -6.625 m) the first upwind lane
SEAT = [3.0, 0.5, 1.0]
# seed 001's light truck (placeholder for seed 000's high-sided vehicle, whose data the seed does
# not print): 9 t split 5/8 : 3/8, axles 3 m before and 5 m behind the CG, track 2.2 m
AXLES_N = [55162.40625, 33097.44375]
WEIGHT_N = 88259.85
LENGTH_M = 9.0  # L_v: the 21 interference segments are 3 m long
PSI0 = math.atan2(U, V)  # mean relative yaw, 0.540 rad = 30.96 deg

# placeholder interference: deviation of R_j from 1 at the mean yaw, per |j| (0..3; 0 beyond)
R_DEV = {"drag": [0.20, 0.20, 0.10, 0.05], "lift": [-0.20, -0.20, -0.10, -0.05], "moment": [0.30, 0.30, 0.15, 0.05]}
LANE_FACTOR = 1.10  # placeholder: the truck's coefficients on the deck 10 % above those on the ground

VARIANTS = ["windless", "off", "on", "on_deck", "on_vehicle", "on_x10", "still"]

BRIDGE = """[bridge.cable_stayed]
# Tuned to seed 000's first lateral / vertical / torsional modes 0.196 / 0.243 / 1.024 Hz
# (results/seed000/README.md, "The bridge"); keys not given are the generator's defaults.
spans = [344.0, 688.0, 344.0]
element_length = 4.0
lateral_bearings_at_towers = true   # lateral bearings at the towers: first lateral mode 0.196 Hz
[bridge.cable_stayed.deck]          # steel box 34 m x 3.5 m
a = 1.5                             # m2
iy = 4.5                            # m4
iz = 140.0                          # m4: tuned to the lateral mode
j = 15.5                            # m4: tuned to the torsion mode (with the polar inertia)
steel_mass_per_length = 15000.0     # kg/m
superimposed_mass_per_length = 5000.0
mass_inertia_per_length = 1.4e6     # kg m2/m: tuned to the torsion mode
cable_plane_y = 16.0
bearing_y = 10.0
[bridge.cable_stayed.tower]         # inverted-Y concrete towers, 225 m high (175 m above the deck)
base_z = -50.0
top_z = 175.0
junction_z = 110.0
base_y = 28.0
crossbeam_z = -5.0
anchor_top_z = 171.0
anchor_spacing_z = 2.2
anchor_y = 2.0
leg = { depth = 21.0, width = 7.0, wall = 1.5 }     # depth along X: tuned to the vertical mode
column = { depth = 18.0, width = 9.0, wall = 1.5 }
[bridge.cable_stayed.cables]        # 21 cables per fan, ~16 m apart on the deck
per_fan = 21
main_first = 16.0
side_first = 16.0
main_mid_gap = 16.0
side_end = 12.0
stress_ratio = 0.25
"""


def interference_table(scale=1.0):
    """deck_interference = {drag, lift, moment}: 21 rows [c0, c1, c2] per force,
    R_j(alpha) = 1 + scale * dev_|j| * (alpha / psi0)^2 (1 at alpha = 0, 1 + dev at the mean yaw)."""
    parts = []
    for force, dev in R_DEV.items():
        rows = []
        for j in range(-10, 11):
            d = scale * (dev[abs(j)] if abs(j) < len(dev) else 0.0)
            rows.append(f"[1.0, 0.0, {d / PSI0**2:.9g}]")
        parts.append(f"{force} = [{', '.join(rows)}]")
    return "{ " + ", ".join(parts) + " }"


def scenario(variant, bridge="generator", lateral=False, delay=0.05, name=None, gains_deg=False):
    """One variant as TOML. bridge = "generator" ([bridge.cable_stayed]) or "import" (basis.json
    next to the scenario, the same basis with the lateral and torsion mid-span points)."""
    name = name or f"seed000_{variant}"
    wind = variant != "windless"
    if bridge == "generator":
        b = BRIDGE + '\n[bridge.modes]\nn_modes = 30                        # up to 1.65 Hz: the first torsion mode is mode 21\nmethod = "lanczos"\n'
    else:
        b = '[bridge.import]\npath = "basis.json"                 # the generator\'s basis (scripts/seed000.py)\n'
    s = f"""# Seed 000 (issue 12): a single truck at 60 km/h in the first upwind lane of a 344 + 688 + 344 m
# cable-stayed bridge under a {U:g} m/s crosswind; variant "{variant}". Written by scripts/seed000.py;
# placeholders are marked (results/seed000/README.md).
name = "{name}"
description = "seed 000: truck at 60 km/h, cable-stayed 344 + 688 + 344 m, {'wind 10 m/s' if wind else 'no wind'}, variant {variant}"

[bridge]
lanes = {LANES}   # lane 1 (Y = -6.625 m) is the first upwind lane
{b}
[bridge.damping]
type = "constant"
ratio = 0.01                        # seed 000: 1 %

[solver]
dt = 0.001                          # seed 000: 0.001 s
approach = {APPROACH_M}                    # seed 000: the truck starts 277.8 m before the deck
free_vibration = 5.0
contact = "unilateral"
"""
    if lateral:
        s += 'tyre_lateral = "slip"               # slip-angle tyres (placeholder C_alpha, mu = 0.5)\n'
    s += """
[roughness]
class = "B"                         # seed 000: class B, in plane
coherence_rho = 4.0                 # seed 000 eq. 31: rho_r = 4.0 (Omega in rad/m)
approach_m = 290.0                  # the rough road under the whole approach
"""
    if wind:
        model = "none" if variant == "still" else "lu"
        s += f"""
[wind]
mean_speed_mps = {U:g}               # seed 000: 10 m/s
reference_height_m = 50.0           # placeholder: the deck height is not printed
# turbulence not printed: log law with z0 = 0.01 m (I_u = 11.5 %), Kaimal u, Panofsky-McCormick w
dt_s = 0.1
duration_s = 240.0
direction = "+y"
spin_up_s = 120.0

[wind.deck]
model = "{model}"                       # {'the deck carries no wind load (still deck)' if model == 'none' else 'flat-plate flutter derivatives (seed 000: Theodorsen)'}
width_m = 34.0
depth_m = 3.5
air_density = 1.225
drag_reference = "B"                # seed 000 eq. 5
drag_lift_term = false              # seed 000 eq. 11a has no -C_L w/U term
# placeholders (docs/wind.md, Reference numbers; seed 000's deck coefficients are not printed):
# C_D = 0.08, C_L = -0.10 + 4.5 alpha, C_M = 0.02 + 1.0 alpha (alpha in rad), linear on +-6 deg
coefficients = {{ alpha_deg = [-6.0, 0.0, 6.0], cd = [0.08, 0.08, 0.08], cl = [-0.571238898, -0.10, 0.371238898], cm = [-0.084719755, 0.02, 0.124719755] }}
"""
        if model == "lu":
            s += 'flutter_derivatives = "flat-plate"\n'  # admittance: none (seed 000: units)
    s += "\n[vehicle_wind]\nair_density = 1.225\n"
    if variant in ("on", "on_vehicle"):
        s += f"lane_factors = [{LANE_FACTOR}]               # placeholder: the truck's coefficients on the deck vs on the ground\n"
    s += f"""
[vehicle_wind.classes.hsv]
coefficients = "T1"                 # placeholder coefficients (docs/vehicles.md), NOT measured
area_m2 = 10.5
h_ref_m = 1.5
length_m = {LENGTH_M}                      # L_v: placeholder
weight_n = {WEIGHT_N}               # placeholder: 9 t
track_m = 2.2
vehicles = ["truck"]
"""
    if variant in ("on", "on_deck", "on_x10"):
        s += "# seed 000 eq. 6-10 with PLACEHOLDER factors (README: the seed prints no values)\n"
        s += f"deck_interference = {interference_table(10.0 if variant == 'on_x10' else 1.0)}\n"
    if lateral:
        # seed 000 eq. 15 prints (0.2, 0.7) without units: read in rad/m and rad s/m, or with
        # gains_deg in deg/m and deg s/m (the README explains the choice)
        k = math.pi / 180.0 if gains_deg else 1.0
        unit = "deg" if gains_deg else "rad"
        s += f"""
[driver]                            # seed 000 eq. 15, (lambda1, lambda2) = (0.2, 0.7) read in {unit}/m, {unit} s/m; the delay is ours
lambda1 = {0.2 * k:.9g}                # rad/m
lambda2 = {0.7 * k:.9g}                # rad s/m
delay_s = {delay:g}                      # s
"""
    s += f"""
[[vehicles]]
name = "truck"
lane = 1
speed = {V:.6f}                  # 60 km/h
entry_time = 0.0
[vehicles.model]
kind = "truck3d"
axle_weights = {AXLES_N}   # N: 9 t (placeholder) split 5/8, 3/8
axle_spacings = [8.0]
track_width = 2.2
seat_offset_m = {SEAT}          # placeholder seat position
"""
    return name, s


def timed(cmd, log):
    """Runs cmd under nice; returns (exit code, wall s, CPU s = user + sys of the process)."""
    t0 = time.monotonic()
    with open(log, "w") as f:
        p = subprocess.Popen(["nice"] + cmd, stdout=f, stderr=subprocess.STDOUT)
        _, status, ru = os.wait4(p.pid, 0)
    return os.waitstatus_to_exitcode(status), time.monotonic() - t0, ru.ru_utime + ru.ru_stime


def make_basis(args, work):
    """WORK/scen/basis.json: `wvb modal --export` of the generator, plus the points C_lat (lateral
    shape v_n at mid-span, m, +Y) and C_tor (torsion shape theta_n, rad, about +X)."""
    scen = work / "scen"
    scen.mkdir(parents=True, exist_ok=True)
    _, text = scenario("off", name="seed000_modal")
    (scen / "seed000_modal.toml").write_text(text)
    raw = scen / "basis_generator.json"
    rc, wall, cpu = timed(
        [args.wvb, "modal", str(scen / "seed000_modal.toml"), "--out", str(work / "modal"), "--export", str(raw)],
        work / "modal.log",
    )
    if rc != 0:
        sys.exit(f"wvb modal failed: {(work / 'modal.log').read_text()}")
    b = json.loads(raw.read_text())
    x = b["deck"]["x"]
    k = min(range(len(x)), key=lambda i: abs(x[i] - X_MID))
    if abs(x[k] - X_MID) > 1e-9:
        sys.exit(f"no deck station at X = {X_MID}")
    for name, shape in (("C_lat", "lateral"), ("C_tor", "torsion")):
        b["response_points"].append(
            {"name": name, "span": "688m", "x": X_MID, "displacement": [row[k] for row in b["deck"][shape]]}
        )
    (scen / "basis.json").write_text(json.dumps(b))
    return wall, cpu


def run_case(args, variant, seed, bridge="import"):
    work = pathlib.Path(args.work)
    tag = ("lat_" if args.lateral else "") + variant
    name, text = scenario(variant, bridge=bridge, lateral=args.lateral, delay=args.delay, name=f"seed000_{tag}",
                          gains_deg=args.gains_deg)
    name += f"_s{seed}" + ("" if bridge == "import" else "_gen")
    path = work / "scen" / f"{name}.toml"
    path.write_text(text)
    out = work / "runs" / name
    out.mkdir(parents=True, exist_ok=True)
    rc, wall, cpu = timed([args.wvb, "simulate", str(path), "--out", str(out), "--seed", str(seed)], out / "simulate.log")
    row = {"variant": tag, "seed": seed, "bridge": bridge, "name": name, "rc": rc, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2)}
    if rc == 0:
        row.update(collect(out, keep=variant == "on" and seed == 1))
    else:
        row["error"] = (out / "simulate.log").read_text().strip().splitlines()[-1][:300]
    return row


def collect(out, keep=False):
    """Per run: the truck's summary, the deck's mid-span statistics over the crossing, the seat
    acceleration spectra (written next to the histories, for the tables and plots)."""
    import numpy as np
    import pyarrow.parquet as pq

    summ = json.loads((out / "summary.json").read_text())
    veh = [r for r in summ if r.get("vehicle") == "truck"][0]
    row = {k: veh[k] for k in (
        "min_wheel_force_n", "lift_off_wheel", "max_ltr", "max_friction_utilisation", "max_lateral_offset_m",
        "max_yaw_rad", "a_wx_mps2", "a_wy_mps2", "a_wz_mps2", "a_v_mps2", "comfort_level",
        "accident_overturning", "accident_side_slip", "accident_yaw")}
    row["min_wheel_force_ratio"] = veh["min_wheel_force_n"] / (min(AXLES_N) / 2)
    h = pq.read_table(out / "histories.parquet").to_pydict()
    t = np.asarray(h["t_s"]) + T_SHIFT
    on = (t >= T_SHIFT) & (t <= T_SHIFT + sum(SPANS) / V)  # front axle on the deck (seed 000's 16.7-99.2 s)
    for pt, q, unit in (("C", "displacement", "m"), ("C_lat", "displacement", "m"), ("C_tor", "displacement", "m")):
        key = f"{pt}_{q}_dynamic_{unit}"
        if key not in h:
            continue
        lab = {"C": "vert", "C_lat": "lat", "C_tor": "tor"}[pt]
        y = np.asarray(h[key])
        sign = -1.0 if lab == "vert" else 1.0  # vertical reported upward (+Z) here, as seed 000's plots
        y = sign * y
        row[f"deck_{lab}_mean"] = float(y[on].mean())
        row[f"deck_{lab}_std"] = float(y[on].std())
        row[f"deck_{lab}_min"] = float(y[on].min())
        row[f"deck_{lab}_max"] = float(y[on].max())
        wk = f"{pt}_{q}_wind_{unit}"
        if wk in h:
            dv = y - sign * np.asarray(h[wk])  # the truck's share: coupled minus wind-only (same record)
            row[f"deck_{lab}_truck_min"] = float(dv[on].min())
            row[f"deck_{lab}_truck_max"] = float(dv[on].max())
            row[f"deck_{lab}_wind_std"] = float((sign * np.asarray(h[wk]))[on].std())
            # the truck's extreme and when (seed time), and the dominant frequency of the wind-only
            # response over the crossing (periodogram maximum above 0.05 Hz)
            ext = int(np.argmax(np.abs(dv[on])))
            row[f"deck_{lab}_truck_ext_t_s"] = float(t[on][ext])
            yw = (sign * np.asarray(h[wk]))[on]
            pw = np.abs(np.fft.rfft(yw - yw.mean())) ** 2
            fw = np.fft.rfftfreq(len(yw), float(t[1] - t[0]))
            ok = fw > 0.05
            row[f"deck_{lab}_wind_fpeak_hz"] = float(fw[ok][np.argmax(pw[ok])])
    dt = float(t[1] - t[0])
    # the truck's lateral motion (0 with lateral tyre springs): RMS over the crossing and the
    # dominant frequency of the lane offset (seed 000 Figs. 8-9)
    for k, lab in (("truck_lateral_offset_m", "offset"), ("truck_yaw_rad", "yaw")):
        y = np.asarray(h[k])[on]
        row[f"{lab}_rms"] = float(np.sqrt(np.mean(y**2)))
        row[f"{lab}_mean"] = float(y.mean())
        row[f"{lab}_max_crossing"] = float(np.abs(y).max())
        p = np.abs(np.fft.rfft(y - y.mean())) ** 2
        f = np.fft.rfftfreq(len(y), dt)
        row[f"{lab}_fpeak_hz"] = float(f[1:][np.argmax(p[1:])]) if p[1:].max() > 0 else float("nan")
    spec = {}
    for ax in ("y", "z"):
        a = np.asarray(h[f"truck_seat_acc_{ax}_mps2"])[on]
        row[f"seat_{ax}_rms"] = float(np.sqrt(np.mean(a**2)))
        row[f"seat_{ax}_peak"] = float(np.abs(a).max())
        # amplitude spectrum (seed 000 Figs. 15-16): |FFT| * 2/N, Hann-free, over the crossing
        amp = np.abs(np.fft.rfft(a - a.mean())) * 2.0 / len(a)
        f = np.fft.rfftfreq(len(a), dt)
        # one-third-octave band RMS (seed 000 Figs. 17-18), from the periodogram
        psd = np.abs(np.fft.rfft(a)) ** 2 * 2.0 / len(a) ** 2
        bands = []
        for n in range(-10, 14):  # centres 0.1 .. 20 Hz (base-10 thirds)
            fc = 10 ** (n / 10)
            sel = (f >= fc * 10 ** (-0.05)) & (f < fc * 10 ** 0.05)
            bands.append((fc, float(math.sqrt(psd[sel].sum())) if sel.any() else 0.0))
        spec[ax] = {"f": f, "amp": amp, "bands": bands}
        for lo, hi in ((0.1, 0.5), (0.5, 5.0), (5.0, 20.0)):
            sel = (f >= lo) & (f < hi)
            row[f"seat_{ax}_fpeak_{lo:g}_{hi:g}_hz"] = float(f[sel][np.argmax(amp[sel])])
    np.savez_compressed(out / "spectra.npz", **{f"{ax}_{k}": (np.asarray(v) if k != "bands" else np.asarray(v))
                                               for ax in spec for k, v in spec[ax].items()})
    # decimated extract (every 50 ms) for the history plots
    keep = ["C_displacement_dynamic_m", "C_displacement_wind_m", "C_lat_displacement_dynamic_m", "C_lat_displacement_wind_m",
            "C_tor_displacement_dynamic_m", "C_tor_displacement_wind_m", "truck_axle1_left_force_n",
            "truck_axle1_right_force_n", "truck_axle2_left_force_n", "truck_axle2_right_force_n", "truck_axle1_ltr",
            "truck_axle2_ltr", "truck_lateral_offset_m", "truck_yaw_rad", "truck_seat_acc_y_mps2", "truck_seat_acc_z_mps2"]
    step = max(1, round(0.05 / dt))
    cols = [k for k in keep if k in h]
    with open(out / "extract.csv", "w", newline="") as fo:
        w = csv.writer(fo)
        w.writerow(["t_seed_s"] + cols)
        for i in range(0, len(t), step):
            w.writerow([f"{t[i]:.3f}"] + [f"{h[k][i]:.5g}" for k in cols])
    if not keep:  # ~25 MB each; re-run the variant (WORK/scen/) to get them back
        (out / "histories.parquet").unlink()
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wvb", default="/work/bin/wvb-main3")
    ap.add_argument("--work", default="/tmp/seed000")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", default="1,2,3,4,5,6,7,8,9,10")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--lateral", action="store_true", help="slip-angle tyres and seed 000's driver")
    ap.add_argument("--delay", type=float, default=0.05, help="driver reaction time (s), with --lateral")
    ap.add_argument("--gains-deg", action="store_true", help="read seed 000's (0.2, 0.7) in deg/m and deg s/m")
    ap.add_argument("--only-scenarios", action="store_true")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    (ROOT / "scenarios" / "seed000_case.toml").write_text(scenario("on", name="seed000_case")[1])
    if args.only_scenarios:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "logs").mkdir(exist_ok=True)
    if not args.plot_only:
        run_all(args)
    plots(args.lateral)


def run_all(args):
    work = pathlib.Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    prefix = "lat_" if args.lateral else ""
    load = [f"{time.strftime('%H:%M:%S', time.gmtime())} UTC start: {open('/proc/loadavg').read().strip()}"]
    t0 = time.monotonic()
    mwall, mcpu = make_basis(args, work)
    seeds = [int(s) for s in args.seeds.split(",")]
    cases = [(v, s, "import") for s in seeds for v in args.variants.split(",")]
    cases.append(("on", 1, "generator"))  # the import check: the generator's own basis, same run
    rows = []
    with cf.ThreadPoolExecutor(args.jobs) as ex:
        for r in ex.map(lambda c: run_case(args, *c), cases):
            rows.append(r)
            print(f"{r['name']}: rc {r['rc']} wall {r['wall_s']} s cpu {r['cpu_s']} s", flush=True)
            load.append(f"{time.strftime('%H:%M:%S', time.gmtime())} UTC after {r['name']}: {open('/proc/loadavg').read().strip()}")
    wall = time.monotonic() - t0
    cpu = sum(r["cpu_s"] for r in rows) + mcpu
    load.append(f"pass wall {wall:.1f} s, CPU {cpu:.1f} s (user + sys of every wvb process), {len(rows)} runs + modal")
    (OUT / "logs" / f"{prefix}load.txt").write_text("\n".join(load) + "\n")
    # import check: vertical mid-span history, generator basis vs exported basis
    import numpy as np

    import pyarrow.parquet as pq

    def col(name, k):
        p = work / "runs" / name / "histories.parquet"
        c = np.asarray(pq.read_table(p, columns=[k]).column(0))
        p.unlink()
        return c

    a = col(f"seed000_{prefix}on_s1", "C_displacement_dynamic_m")
    g = col(f"seed000_{prefix}on_s1_gen", "C_displacement_dynamic_m")
    msg = (f"vertical mid-span displacement, run seed000_{prefix}on seed 1: max |import - generator| = "
           f"{np.abs(a - g).max():.3e} m against max |generator| = {np.abs(g).max():.3e} m "
           f"({np.abs(a - g).max() / np.abs(g).max():.2e} of the peak)\n")
    (OUT / "logs" / f"{prefix}import_check.txt").write_text(msg)
    print(msg, end="")
    # frequency-domain cross-check of the wind-only mid-span RMS, and the quasi-static accident winds
    extra = []
    rc, w_, c_ = timed([args.wvb, "wind", "buffeting", str(work / "scen" / f"seed000_{prefix}off_s1.toml"), "--out",
                        str(work / "buffeting")], work / "buffeting.log")
    extra.append(f"wvb wind buffeting (off, import basis): rc {rc}, wall {w_:.2f} s, CPU {c_:.2f} s")
    if rc == 0:
        bj = [r for r in json.loads((work / "buffeting" / "buffeting.json").read_text())
              if (r["point"] == "C" and r["quantity"] in ("displacement", "lateral", "torsion"))
              or (r["point"] in ("C_lat", "C_tor") and r["quantity"] == "displacement")]
        (OUT / "logs" / f"{prefix}buffeting.json").write_text(json.dumps(bj, indent=1) + "\n")
    rc, w_, c_ = timed([args.wvb, "vehicle", "accident", str(work / "scen" / f"seed000_{prefix}off_s1.toml"),
                        "--speeds-kmh", "0,30,60,90,120", "--out", str(work / "accident")], work / "accident.log")
    extra.append(f"wvb vehicle accident: rc {rc}, wall {w_:.2f} s, CPU {c_:.2f} s")
    if rc == 0:
        with open(OUT / f"{prefix}accident_road.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["vehicle", "speed_kmh", "overturn_wind_mps", "sideslip_wind_mps"])
            w.writeheader()
            for r in pq.read_table(work / "accident" / "accident.parquet").to_pylist():
                w.writerow({k: r[k] for k in w.fieldnames})
    with open(OUT / "logs" / f"{prefix}load.txt", "a") as f:
        f.write("\n".join(extra) + "\n")
    rows = [r for r in rows if r["bridge"] == "import"]
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(OUT / f"{prefix}runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    # small extracts: seed 1 histories of the main variants; spectra and bands of every run
    import shutil

    for v in ("windless", "off", "on", "on_x10"):
        src = work / "runs" / f"seed000_{prefix}{v}_s1" / "extract.csv"
        if src.exists():
            shutil.copy(src, OUT / f"{prefix}history_{v}_s1.csv")
    with open(OUT / f"{prefix}seat_bands.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "seed", "axis", "f_centre_hz", "rms_mps2"])
        for r in rows:
            if r["rc"] != 0:
                continue
            z = np.load(work / "runs" / r["name"] / "spectra.npz")
            for ax in ("y", "z"):
                for fc, v in z[f"{ax}_bands"]:
                    w.writerow([r["variant"], r["seed"], ax, f"{fc:.4g}", f"{v:.6g}"])
    with open(OUT / f"{prefix}seat_spectra_s1.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "axis", "f_hz", "amplitude_mps2"])
        for v in ("off", "on"):
            z = np.load(work / "runs" / f"seed000_{prefix}{v}_s1" / "spectra.npz")
            for ax in ("y", "z"):
                fs, am = z[f"{ax}_f"], z[f"{ax}_amp"]
                sel = fs <= 20.0
                # keep every bin below 2 Hz, then every 5th: a small file that still shows the peaks
                for i in [i for i in range(len(fs)) if sel[i] and (fs[i] < 2.0 or i % 5 == 0)]:
                    w.writerow([v, ax, f"{fs[i]:.5g}", f"{am[i]:.5g}"])


METRICS = [  # (column, label, scale, unit)
    ("min_wheel_force_ratio", "min wheel force / static", 1.0, ""),
    ("max_ltr", "max load-transfer ratio", 1.0, ""),
    ("max_friction_utilisation", "max friction utilisation", 1.0, ""),
    ("a_wy_mps2", "seat a_wy (W_d)", 1.0, "m/s²"),
    ("a_wz_mps2", "seat a_wz (W_k)", 1.0, "m/s²"),
    ("a_v_mps2", "seat a_v", 1.0, "m/s²"),
    ("max_lateral_offset_m", "max lane offset (abs)", 1.0, "m"),
    ("max_yaw_rad", "max yaw (abs)", 1e3, "mrad"),
    ("offset_max_crossing", "max lane offset on the deck (abs)", 1e3, "mm"),
    ("yaw_max_crossing", "max yaw on the deck (abs)", 1e3, "mrad"),
    ("offset_rms", "lane offset RMS", 1e3, "mm"),
    ("offset_mean", "lane offset mean", 1e3, "mm"),
    ("yaw_rms", "yaw RMS", 1e3, "mrad"),
    ("deck_vert_min", "mid-span vertical, min (up +)", 1e3, "mm"),
    ("deck_vert_truck_min", "mid-span vertical, truck share min", 1e3, "mm"),
    ("deck_lat_max", "mid-span lateral, max", 1e3, "mm"),
    ("deck_lat_std", "mid-span lateral, std", 1e3, "mm"),
    ("deck_tor_max", "mid-span torsion, max", 1e6, "µrad"),
    ("deck_tor_min", "mid-span torsion, min", 1e6, "µrad"),
    ("deck_tor_std", "mid-span torsion, std", 1e6, "µrad"),
    ("deck_tor_truck_max", "mid-span torsion, truck share max", 1e6, "µrad"),
]


def read_rows(prefix):
    rows = [r for r in csv.DictReader(open(OUT / f"{prefix}runs.csv")) if r["rc"] == "0"]
    for r in rows:
        r["seed"] = int(r["seed"])
    return rows


def num(r, k):
    v = r.get(k, "")
    return float(v) if v not in ("", "None", "False", "True") else float("nan")


def tables(prefix):
    """results/seed000/<prefix>tables.md: every variant over the seeds, and the interference
    differences per seed against the scatter between the seeds."""
    import statistics as st

    rows = read_rows(prefix)
    variants = [v for v in VARIANTS if any(r["variant"] == prefix + v for r in rows)]
    seeds = sorted({r["seed"] for r in rows})
    get = {(r["variant"], r["seed"]): r for r in rows}
    out = [f"# Tables of the seed 000 study{' (slip-angle tyres and driver)' if prefix else ''} (written by scripts/seed000.py)\n"]
    out.append(f"Seeds (wind and roughness realisations): {', '.join(map(str, seeds))}. Mean ± standard deviation over the seeds; "
               "the deck statistics are over the truck's crossing (seed time 16.7–99.2 s).\n")
    out.append("quantity | " + " | ".join(variants))
    out.append("---|" + "---|" * len(variants))
    for k, lab, sc, unit in METRICS:
        cells = []
        for v in variants:
            xs = [num(get[(prefix + v, s)], k) * sc for s in seeds if (prefix + v, s) in get]
            xs = [x for x in xs if x == x]
            cells.append(f"{st.mean(xs):.4g} ± {st.stdev(xs):.2g}" if len(xs) > 1 else (f"{xs[0]:.4g}" if xs else "–"))
        out.append(f"{lab}{f' ({unit})' if unit else ''} | " + " | ".join(cells))
    for other in ("on", "on_deck", "on_vehicle", "on_x10", "still"):
        if other not in variants:
            continue
        out.append(f"\n## {other} − off, per seed, against the scatter between the seeds of off\n")
        out.append("quantity | " + " | ".join(f"seed {s}" for s in seeds) + " | largest \\|diff\\| | off: range over the seeds | ratio")
        out.append("---|" + "---|" * (len(seeds) + 3))
        for k, lab, sc, unit in METRICS:
            d = [(num(get[(prefix + other, s)], k) - num(get[(prefix + "off", s)], k)) * sc for s in seeds
                 if (prefix + other, s) in get and (prefix + "off", s) in get]
            base = [num(get[(prefix + "off", s)], k) * sc for s in seeds if (prefix + "off", s) in get]
            if not d or any(x != x for x in d):
                continue
            rng = max(base) - min(base)
            dm = max(abs(x) for x in d)
            ratio = f"{dm / rng:.3g}" if rng > 0 else "–"
            out.append(f"{lab}{f' ({unit})' if unit else ''} | " + " | ".join(f"{x:+.3g}" for x in d) + f" | {dm:.3g} | {rng:.3g} | {ratio}")
    out.append("\n## Frequencies and timing (variant off and on; min–max over the seeds)\n")
    out.append("quantity | off | on")
    out.append("---|---|---")
    extra = [("deck_vert_wind_fpeak_hz", "mid-span vertical, wind only: periodogram peak (Hz)"),
             ("deck_lat_wind_fpeak_hz", "mid-span lateral, wind only: periodogram peak (Hz)"),
             ("deck_tor_wind_fpeak_hz", "mid-span torsion, wind only: periodogram peak (Hz)"),
             ("deck_vert_truck_ext_t_s", "mid-span vertical, truck share: time of its extreme (s, seed clock)"),
             ("deck_tor_truck_ext_t_s", "mid-span torsion, truck share: time of its extreme (s)"),
             ("deck_lat_min", "mid-span lateral, smallest value over the crossing (m)"),
             ("offset_fpeak_hz", "lane offset: periodogram peak (Hz)"),
             ("yaw_fpeak_hz", "yaw: periodogram peak (Hz)"),
             ("seat_y_rms", "seat lateral acc., unweighted RMS (m/s²)"),
             ("seat_z_rms", "seat vertical acc., unweighted RMS (m/s²)"),
             ("seat_y_fpeak_0.1_0.5_hz", "seat lateral spectrum, peak in 0.1–0.5 Hz"),
             ("seat_y_fpeak_0.5_5_hz", "seat lateral spectrum, peak in 0.5–5 Hz"),
             ("seat_y_fpeak_5_20_hz", "seat lateral spectrum, peak in 5–20 Hz"),
             ("seat_z_fpeak_0.5_5_hz", "seat vertical spectrum, peak in 0.5–5 Hz"),
             ("seat_z_fpeak_5_20_hz", "seat vertical spectrum, peak in 5–20 Hz")]
    for k, lab in extra:
        cells = []
        for v in ("off", "on"):
            xs = [num(get[(prefix + v, s)], k) for s in seeds if (prefix + v, s) in get]
            xs = [x for x in xs if x == x]
            cells.append(f"{min(xs):.4g}–{max(xs):.4g}" if xs else "–")
        out.append(f"{lab} | " + " | ".join(cells))
    out.append("\n## Cost per run (wall and CPU s of `wvb simulate`)\n")
    out.append("variant | runs | wall s (mean) | CPU s (mean) | CPU s (total)")
    out.append("---|---|---|---|---")
    for v in variants:
        rr = [r for r in rows if r["variant"] == prefix + v]
        out.append(f"{v} | {len(rr)} | {st.mean(num(r, 'wall_s') for r in rr):.2f} | {st.mean(num(r, 'cpu_s') for r in rr):.2f} | "
                   f"{sum(num(r, 'cpu_s') for r in rr):.1f}")
    (OUT / f"{prefix}tables.md").write_text("\n".join(out) + "\n")


def plots(lateral):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "seed000"
    prefix = "lat_" if lateral else ""
    tables(prefix)

    def save(fig, name):
        fig.tight_layout()
        for ext in ("png", "svg"):  # no date in the files: redrawing gives the same bytes
            fig.savefig(OUT / f"{prefix}{name}.{ext}", dpi=110, metadata={"Date": None} if ext == "svg" else {"Software": None})
        plt.close(fig)

    def hist(v):
        p = OUT / f"{prefix}history_{v}_s1.csv"
        if not p.exists():
            return None
        rows = list(csv.DictReader(open(p)))
        return {k: [float(r[k]) for r in rows] for k in rows[0]}

    H = {v: hist(v) for v in ("windless", "off", "on", "on_x10", "still")}
    t_on, t_mid, t_off = T_SHIFT, T_SHIFT + X_MID / V, T_SHIFT + sum(SPANS) / V
    style = {"windless": ("0.6", "no wind"), "off": ("C0", "wind, no interference"), "on": ("C3", "wind, interference"),
             "on_x10": ("C2", "wind, interference ×10 (deck)"), "still": ("C1", "wind on the truck only (deck still)")}

    def marks(ax):
        ax.axvspan(t_on, t_off, color="0.93", zorder=0)
        ax.axvline(t_mid, color="k", lw=0.6, ls=":")
        ax.grid(alpha=0.3)

    # Figs. 4-7: deck mid-span
    fig, axs = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for ax, (key, sc, lab, sign) in zip(axs, [("C_displacement", 1e3, "vertical (mm, up +)", -1.0),
                                               ("C_lat_displacement", 1e3, "lateral (mm, downwind +)", 1.0),
                                               ("C_tor_displacement", 1e6, "torsion (µrad, about +X)", 1.0)]):
        h = H["off"]
        ax.plot(h["t_seed_s"], [sign * sc * x for x in h[f"{key}_wind_m"]], color="0.6", lw=0.8, label="wind only (no truck)")
        for v in ("off", "on", "on_x10"):
            if H[v]:
                ax.plot(H[v]["t_seed_s"], [sign * sc * x for x in H[v][f"{key}_dynamic_m"]], color=style[v][0], lw=0.8, label=style[v][1])
        ax.set_ylabel(f"mid-span {lab}")
        marks(ax)
    axs[0].legend(fontsize=7, ncol=2)
    axs[-1].set_xlabel("time (s; seed 000's clock: on the deck 16.7 s, at mid-span 57.9 s, off 99.2 s)")
    fig.suptitle("Seed 000 Figs. 4–7: main mid-span response, realisation 1")
    save(fig, "deck_midspan")

    # Figs. 8-14: the truck
    fig, axs = plt.subplots(5, 1, figsize=(10, 12), sharex=True)
    for v in ("off", "on"):
        h = H[v]
        c, lab = style[v]
        for k, ls in (("truck_axle1_left_force_n", "-"), ("truck_axle1_right_force_n", "--")):
            axs[0].plot(h["t_seed_s"], [x / 1e3 for x in h[k]], color=c, lw=0.6, ls=ls, label=f"{lab}, front {k.split('_')[2]}")
        axs[1].plot(h["t_seed_s"], h["truck_lateral_offset_m"], color=c, lw=0.8, label=f"{lab}: lane offset (m)")
        axs[2].plot(h["t_seed_s"], [1e3 * x for x in h["truck_yaw_rad"]], color=c, lw=0.8, label=f"{lab}: yaw (mrad)")
        axs[3].plot(h["t_seed_s"], h["truck_seat_acc_y_mps2"], color=c, lw=0.5, label=lab)
        axs[4].plot(h["t_seed_s"], h["truck_seat_acc_z_mps2"], color=c, lw=0.5, label=lab)
    if H["windless"]:
        axs[3].plot(H["windless"]["t_seed_s"], H["windless"]["truck_seat_acc_y_mps2"], color="0.6", lw=0.5, label="no wind")
    axs[0].set_ylabel("front wheel forces (kN)")
    axs[1].set_ylabel("lane offset (m)")
    axs[2].set_ylabel("yaw (mrad)")
    axs[3].set_ylabel("seat lateral acc. (m/s²)")
    axs[4].set_ylabel("seat vertical acc. (m/s²)")
    if not lateral:
        for ax in axs[1:3]:
            ax.text(0.01, 0.8, "0 by construction: lateral tyre springs, no driver (wvb-main3)", transform=ax.transAxes, fontsize=8)
    for ax in axs:
        marks(ax)
        ax.legend(fontsize=6, ncol=2, loc="lower right")
    axs[-1].set_xlabel("time (s; seed 000's clock)")
    fig.suptitle("Seed 000 Figs. 8–9 and 13–14: the truck, realisation 1")
    save(fig, "vehicle")

    # Figs. 15-16: amplitude spectra of the seat accelerations
    sp = list(csv.DictReader(open(OUT / f"{prefix}seat_spectra_s1.csv")))
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for ax, axis in zip(axs, ("y", "z")):
        for v in ("off", "on"):
            pts = [(float(r["f_hz"]), float(r["amplitude_mps2"])) for r in sp if r["variant"] == v and r["axis"] == axis]
            ax.semilogy([p[0] for p in pts], [p[1] for p in pts], color=style[v][0], lw=0.7, label=style[v][1])
        ax.set_xlim(0, 10)
        ax.set_ylim(1e-5, None)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"amplitude of the seat {'lateral' if axis == 'y' else 'vertical'} acc. (m/s²)")
        ax.axvline(0.196, color="k", lw=0.5, ls=":")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Seed 000 Figs. 15–16: seat acceleration spectra over the crossing, realisation 1 (dotted: bridge lateral mode)")
    save(fig, "seat_spectra")

    # Figs. 17-18: one-third-octave RMS, every seed
    bands = list(csv.DictReader(open(OUT / f"{prefix}seat_bands.csv")))
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for ax, axis in zip(axs, ("y", "z")):
        for v in ("windless", "off", "on"):
            b = {}
            for r in bands:
                if r["variant"] == prefix + v and r["axis"] == axis:
                    b.setdefault(float(r["f_centre_hz"]), []).append(float(r["rms_mps2"]))
            if not b:
                continue
            fc = sorted(b)
            ax.fill_between(fc, [min(b[f]) for f in fc], [max(b[f]) for f in fc], color=style[v][0], alpha=0.2)
            ax.loglog(fc, [sum(b[f]) / len(b[f]) for f in fc], "o-", ms=3, color=style[v][0], label=f"{style[v][1]} (mean, band: min–max of {len(b[fc[0]])} realisations)")
        ax.set_xlabel("one-third-octave centre (Hz)")
        ax.set_ylabel(f"seat {'lateral' if axis == 'y' else 'vertical'} RMS acc. (m/s²)")
        ax.set_ylim(1e-4, None)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    fig.suptitle("Seed 000 Figs. 17–18: seat RMS acceleration per one-third octave, with and without interference")
    save(fig, "seat_octave")

    # the "slight effect" against the realisation scatter
    rows = read_rows(prefix)
    sel = [m for m in METRICS if m[0] in ("min_wheel_force_ratio", "max_ltr", "a_v_mps2", "a_wy_mps2", "deck_lat_max",
                                           "deck_vert_truck_min", "deck_tor_max", "deck_tor_truck_max")]
    if lateral:
        sel[2:4] = [m for m in METRICS if m[0] in ("offset_max_crossing", "yaw_max_crossing")]
    fig, axs = plt.subplots(2, 4, figsize=(14, 6.5))
    for ax, (k, lab, sc, unit) in zip(axs.flat, sel):
        for i, v in enumerate(("windless", "off", "on", "on_deck", "on_vehicle", "on_x10", "still")):
            rr = sorted((r["seed"], num(r, k) * sc) for r in rows if r["variant"] == prefix + v)
            if rr and all(x[1] == x[1] for x in rr):
                c = style.get(v, (f"C{i + 3}", v))
                ax.plot([s + 0.08 * (i - 3) for s, _ in rr], [x for _, x in rr], "o", ms=4, mfc="none" if v in ("on_deck", "on_vehicle") else c[0],
                        color=c[0], label=c[1] if v in style else v)
        ax.set_title(f"{lab}" + (f" ({unit})" if unit else ""), fontsize=9)
        ax.set_xlabel("realisation (seed)")
        ax.grid(alpha=0.3)
    axs.flat[0].legend(fontsize=6)
    fig.suptitle("Interference on/off against the scatter between wind and roughness realisations")
    save(fig, "interference_scatter")


if __name__ == "__main__":
    sys.exit(main())
