#!/usr/bin/env python3
"""Seed 001's comfort at the driver's seat, through campaigns (issue 14).

The study's campaigns (scripts/seed001.py) took the trucks' comfort at their centre of gravity,
because campaigns had no seat offset. This driver re-runs the study's `lu` campaign scenario
(written by scripts/seed001.py's `scenario`, unchanged but for one line) with `[campaign]
seat_offset_m = [3.0, 0.5, 1.0]` (the first pass's seat: 3 m forward, 0.5 m left, 1 m up from
the centre of gravity; placeholder) for the rough deck with wind (`lu`), the smooth deck with wind
(`smooth`) and the rough deck without wind (`calm`), winds 5, 15, 25, 35 m/s, convoy speeds 30,
80, 130 km/h, and the same campaigns without `seat_offset_m` (comfort at the centre of gravity,
the same seeds: sample j of every case, placement and wind speed shares its turbulence and
roughness seeds). It writes results/seed001/comfort_seat.csv (one row per case, V, U: the
convoy's largest a_v at the seat and at the centre of gravity, mean, standard deviation and range
over the samples, the paired seat/CG ratio, the comfort levels, the loss-of-control counts), the
tables of results/seed001/comfort_seat.md (between its `<!-- tables -->` markers) and
results/seed001/comfort_seat.{png,svg}.

    python3 scripts/seed001_seat.py [--wvb /work/bin/wvb-main8] [--work /tmp/seed001seat]
                                    [--jobs 2] [--samples 8] [--plot-only] [--probes]

results/seed001/comfort_seat.md was made with --samples 16, then --plot-only --probes (12 `wvb
simulate --sample` runs: the weighted axes of sample 0). The page's prose is written by hand from
these tables.
"""

import argparse
import concurrent.futures as cf
import csv
import json
import math
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import seed001  # noqa: E402  (the study's scenario writer, convoy records and timing)

OUT = seed001.OUT
SEAT_M = [3.0, 0.5, 1.0]  # placeholder: x forward, y left, z up from the CG (first pass)
WINDS = [5.0, 15.0, 25.0, 35.0]
SPEEDS = seed001.SPEEDS
CASES = ["lu", "smooth", "calm"]  # rough deck + wind, smooth deck + wind, rough deck, no wind
PLACES = ["seat", "cg"]
# ISO 2631-1 Annex C lower bounds as wvb takes them (docs/vehicles.md), m/s^2
ANNEX_C = [0.315, 0.5, 0.8, 1.25, 2.0]


def scenario_text(case, v, samples, place):
    """The study's campaign scenario; at the seat with `seat_offset_m` after `[campaign]`."""
    name, text = seed001.scenario(case, v, samples, WINDS, f"convoy_{v:g}kmh.csv", name=f"seat_{case}_{place}_{v:g}kmh")
    if place == "seat":
        line = f"seat_offset_m = [{', '.join(repr(x) for x in SEAT_M)}]   # placeholder: the driver's seat from the CG (x fwd, y left, z up)\n"
        assert text.count("\n[campaign]\n") == 1, "the study's scenario has no single [campaign] table"
        text = text.replace("\n[campaign]\n", "\n[campaign]\n" + line)
    return name, text


def campaign_job(args, case, v, place):
    """One `wvb run --threads 1`; returns its exit code, wall and CPU seconds."""
    work = pathlib.Path(args.work)
    name, text = scenario_text(case, v, args.samples, place)
    path = work / f"{name}.toml"
    path.write_text(text)
    out = work / "runs" / name
    out.mkdir(parents=True, exist_ok=True)
    rc, wall, cpu = seed001.timed([args.wvb, "run", str(path), "--out", str(out), "--threads", "1", "--quiet"], work / f"{name}.log")
    load = open("/proc/loadavg").read().split()[0]
    return dict(case=case, speed_kmh=v, place=place, name=name, samples=args.samples, rc=rc, wall_s=round(wall, 2), cpu_s=round(cpu, 2), load_1min=load)


def probe_job(args, case, v, place, u):
    """`wvb simulate --sample` of sample 0 of the campaign's U sub-campaign: the weighted axes
    a_wx, a_wy, a_wz of the convoy's truck with the largest a_v, and their convoy means."""
    work = pathlib.Path(args.work)
    name = f"seat_{case}_{place}_{v:g}kmh"
    k = 0 if case == "calm" else WINDS.index(u)
    out = work / "probe" / f"{name}_{u:g}"
    out.mkdir(parents=True, exist_ok=True)
    rc, _, cpu = seed001.timed(
        [args.wvb, "simulate", str(work / f"{name}.toml"), "--sample", str(k * args.samples), "--samples", str(args.samples), "--seed", "1", "--out", str(out)],
        out.with_suffix(".log"),
    )
    row = dict(case=case, speed_kmh=v, place=place, wind_mps=u, rc=rc, cpu_s=round(cpu, 2))
    if rc == 0:
        trucks = [r for r in json.loads((out / "summary.json").read_text()) if "vehicle" in r]
        top = max(trucks, key=lambda r: r["a_v_mps2"])
        row.update(vehicle=top["vehicle"], a_v=top["a_v_mps2"])
        for ax in "xyz":
            row[f"a_w{ax}"] = top[f"a_w{ax}_mps2"]
            row[f"mean_a_w{ax}"] = sum(r[f"a_w{ax}_mps2"] for r in trucks) / len(trucks)
        (out / "histories.parquet").unlink(missing_ok=True)
    return row


def per_sample(work, name):
    """{U: {sample_id: row}} of a campaign's samples with every quantity's status ok."""
    import pyarrow.parquet as pq

    by = {}
    for r in pq.read_table(work / "runs" / name / "samples.parquet").to_pylist():
        by.setdefault(r.get("wind_speed_mps", 0.0), {}).setdefault(r["sample_id"], []).append(r)
    return {u: {k: rs[0] for k, rs in s.items() if all(x["status"] == "ok" for x in rs)} for u, s in by.items()}


def stats(xs):
    """Mean, sample standard deviation, min, max."""
    n = len(xs)
    m = sum(xs) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else float("nan")
    return m, sd, min(xs), max(xs)


def collect(work, jobs):
    """comfort_seat.csv rows: per (case, V, U) the seat and CG a_v over the same samples."""
    runs = {(j["case"], j["speed_kmh"], j["place"]): j for j in jobs}
    rows = []
    for case in CASES:
        for v in SPEEDS:
            got = {p: per_sample(work, runs[(case, v, p)]["name"]) for p in PLACES if runs.get((case, v, p), {}).get("rc") == 0}
            if "seat" not in got:
                continue
            for u in sorted(got["seat"]):
                seat = got["seat"][u]
                cg = got.get("cg", {}).get(u, {})
                ids = sorted(set(seat) & set(cg)) if cg else sorted(seat)
                one = [seat[k] for k in ids]
                row = dict(case=case, speed_kmh=v, wind_mps=u, n=len(ids))
                for kind in ("overturning", "yaw", "side_slip"):
                    row[f"n_{kind}"] = sum(kind in r["accident"].split("+") for r in one)
                for p, src in (("seat", seat), ("cg", cg)):
                    if not src:
                        continue
                    av = [src[k]["max_av_mps2"] for k in ids]
                    m, sd, lo, hi = stats(av)
                    lv = sorted(src[k]["comfort_level"] for k in ids)
                    row.update({f"{p}_av_mean": m, f"{p}_av_sd": sd, f"{p}_av_min": lo, f"{p}_av_max": hi,
                                f"{p}_level_median": lv[len(lv) // 2], f"{p}_level_min": lv[0], f"{p}_level_max": lv[-1]})
                if cg:
                    m, sd, lo, hi = stats([seat[k]["max_av_mps2"] / cg[k]["max_av_mps2"] for k in ids])
                    row.update(ratio_seat_cg_mean=m, ratio_seat_cg_min=lo, ratio_seat_cg_max=hi)
                row["cpu_s_per_sample_seat"] = sum(r["cpu_s"] for r in one) / len(one)
                rows.append(row)
    return rows


def lost(r):
    """A truck lost control in some sample: its a_v is that of a spinning truck."""
    return r["n_yaw"] > 0 or r["n_overturning"] > 0


def crossover(pick, v, p):
    """U* (m/s) where the smooth deck's mean a_v crosses the windless rough deck's, as text."""
    calm = pick.get(("calm", v, 0.0))
    pts = [(u, pick[("smooth", v, u)]) for u in WINDS if ("smooth", v, u) in pick]
    for (ua, ra), (ub, rb) in zip(pts, pts[1:]):
        if lost(ra) or lost(rb) or not calm:
            break
        a, b, c = ra[p + "_av_mean"], rb[p + "_av_mean"], calm[p + "_av_mean"]
        if a <= c <= b:
            return f"{ua * (c / a) ** (math.log(ub / ua) / math.log(b / a)):.1f}"
    last = max((u for u, r in pts if not lost(r)), default=None)
    return f"not bracketed: below {last:g} m/s the smooth deck stays under it, above a truck loses control" if last else "–"


def load_rows():
    rows = list(csv.DictReader(open(OUT / "comfort_seat.csv")))
    for r in rows:
        for k, x in list(r.items()):
            if k != "case":
                r[k] = float(x) if x != "" else float("nan")
    return rows


def tables(jobs, probes):
    """The generated part of comfort_seat.md."""
    rows = load_rows()
    pick = {(r["case"], r["speed_kmh"], r["wind_mps"]): r for r in rows}
    out = ["### Largest a_v of the convoy per sample, at the seat and at the centre of gravity\n"]
    out.append("a_v in m/s²: mean ± sample standard deviation over the n samples [min, max]; seat/CG: the paired ratio")
    out.append("of the same samples, mean [min, max]; level: the Annex C level of each sample's a_v, median (range);")
    out.append("lost: samples with yaw > 0.2 rad or overturning (their a_v is that of a spinning truck)\n")
    out.append("case | V (km/h) | U (m/s) | n | seat a_v | seat level | CG a_v | CG level | seat / CG | lost")
    out.append("---|---|---|---|---|---|---|---|---|---")
    lab = {"lu": "rough, wind", "smooth": "smooth, wind", "calm": "rough, no wind"}
    lvl = lambda r, p: f"{r[p + '_level_median']:.0f}" + ("" if r[p + "_level_min"] == r[p + "_level_max"] else f" ({r[p + '_level_min']:.0f}–{r[p + '_level_max']:.0f})")
    for case in CASES:
        for v in SPEEDS:
            for u in [0.0] if case == "calm" else WINDS:
                r = pick.get((case, v, u))
                if not r:
                    continue
                av = lambda p: f"{r[p + '_av_mean']:.3g} ± {r[p + '_av_sd']:.2g} [{r[p + '_av_min']:.3g}, {r[p + '_av_max']:.3g}]"
                nl = max(r["n_yaw"], r["n_overturning"])
                out.append(
                    f"{lab[case]} | {v:g} | {'–' if case == 'calm' else f'{u:g}'} | {r['n']:.0f} | {av('seat')} | {lvl(r, 'seat')} | {av('cg')} | {lvl(r, 'cg')} | "
                    f"{r['ratio_seat_cg_mean']:.3f} [{r['ratio_seat_cg_min']:.3f}, {r['ratio_seat_cg_max']:.3f}] | {nl:.0f}/{r['n']:.0f}"
                )
    out.append("\n### Roughness against wind: smooth / rough deck, roughness share of a_v², quadrature check\n")
    out.append("ratios of the mean a_v over the samples. share: (rough deck, no wind)² / (rough deck, wind)², the part of a_v²")
    out.append("the roughness alone gives; quad: √(no wind² + smooth²) / rough, 1 if roughness and wind add in quadrature;")
    out.append("– where a truck lost control on the rough or the smooth deck\n")
    out.append("V (km/h) | U (m/s) | seat: smooth / rough | seat: share | seat: quad | CG: smooth / rough | CG: share | CG: quad")
    out.append("---|---|---|---|---|---|---|---")
    for v in SPEEDS:
        calm = pick.get(("calm", v, 0.0))
        for u in WINDS:
            r, s = pick.get(("lu", v, u)), pick.get(("smooth", v, u))
            if not r or not s or not calm:
                continue
            if lost(r) or lost(s):
                out.append(f"{v:g} | {u:g} | – | – | – | – | – | –")
                continue
            cells = []
            for p in PLACES:
                a, w, c = r[p + "_av_mean"], s[p + "_av_mean"], calm[p + "_av_mean"]
                cells += [f"{w / a:.2f}", f"{(c / a) ** 2:.2f}", f"{math.hypot(c, w) / a:.3f}"]
            out.append(f"{v:g} | {u:g} | " + " | ".join(cells))
    out.append("\n### Wind speed at which the smooth deck's a_v reaches the windless rough deck's\n")
    out.append("U* where a_v(smooth, U) = a_v(rough, no wind): above it the wind gives more of a_v² than the roughness;")
    out.append("power-law interpolation of the mean a_v between the two winds that bracket it, both without a loss of control\n")
    out.append("V (km/h) | seat: U* (m/s) | CG: U* (m/s)")
    out.append("---|---|---")
    for v in SPEEDS:
        out.append(f"{v:g} | " + " | ".join(crossover(pick, v, p) for p in PLACES))
    if probes:
        out.append("\n### Which axes: `wvb simulate --sample` of sample 0, the truck with the largest a_v\n")
        out.append("weighted RMS (m/s²) of that truck, a_wx, a_wy (W_d), a_wz (W_k), and in brackets their means over the 20 trucks")
        out.append("(the campaign's samples j = 0 of the cells above)\n")
        out.append("case | V (km/h) | U (m/s) | place | truck | a_v | a_wx | a_wy | a_wz")
        out.append("---|---|---|---|---|---|---|---|---")
        for q in probes:
            if q["rc"] != 0:
                out.append(f"{lab[q['case']]} | {q['speed_kmh']:g} | {q['wind_mps']:g} | {q['place']} | rc {q['rc']} | | | |")
                continue
            ax = " | ".join(f"{q[f'a_w{a}']:.3f} ({q[f'mean_a_w{a}']:.3f})" for a in "xyz")
            u = "–" if q["case"] == "calm" else f"{q['wind_mps']:g}"
            out.append(f"{lab[q['case']]} | {q['speed_kmh']:g} | {u} | {'seat' if q['place'] == 'seat' else 'CG'} | {q['vehicle']} | {q['a_v']:.3f} | {ax}")
    out.append("\n### Cost per campaign (`wvb run --threads 1`, campaigns side by side)\n")
    out.append("campaign | samples | rc | wall (s) | CPU (s) | CPU per sample (s) | 1-min load at its end")
    out.append("---|---|---|---|---|---|---")
    for j in jobs:
        ns = int(j["samples"]) * (1 if j["case"] == "calm" else len(WINDS))
        out.append(f"{j['name']} | {ns} | {j['rc']} | {float(j['wall_s']):.1f} | {float(j['cpu_s']):.1f} | {float(j['cpu_s']) / ns:.2f} | {j['load_1min']}")
    cpu = sum(float(j["cpu_s"]) for j in jobs)
    out.append(f"\nall campaigns: CPU {cpu:.1f} s" + (f"; the {len(probes)} probes: CPU {sum(q['cpu_s'] for q in probes):.1f} s" if probes else ""))
    md = OUT / "comfort_seat.md"
    text = md.read_text() if md.exists() else "<!-- tables -->\n<!-- /tables -->\n"
    head, rest = text.split("<!-- tables -->\n", 1)
    tail = rest.split("<!-- /tables -->", 1)[1]
    md.write_text(head + "<!-- tables -->\n" + "\n".join(out) + "\n<!-- /tables -->" + tail)


def plots():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "seed001_seat"
    rows = load_rows()
    fig, axs = plt.subplots(1, 3, figsize=(13, 4.3), sharey=True)
    for ax, v in zip(axs, SPEEDS):
        for case, col, lab in (("lu", "C3", "rough deck, wind"), ("smooth", "C0", "smooth deck, wind")):
            for p, mk, ls, dx in (("seat", "o", "-", -0.3), ("cg", "s", ":", 0.3)):
                pts = sorted((r["wind_mps"], r[p + "_av_mean"], r[p + "_av_sd"]) for r in rows if r["case"] == case and r["speed_kmh"] == v and not lost(r))
                ax.errorbar([q[0] + dx for q in pts], [q[1] for q in pts], yerr=[q[2] for q in pts], fmt=mk + ls, ms=4, capsize=2, color=col,
                            mfc=col if p == "seat" else "none", label=f"{lab}, {'seat' if p == 'seat' else 'CG'}")
        for r in rows:
            if r["case"] == "calm" and r["speed_kmh"] == v:
                ax.axhline(r["seat_av_mean"], color="k", ls="-", lw=0.8, label="rough deck, no wind, seat")
                ax.axhline(r["cg_av_mean"], color="k", ls=":", lw=0.8, label="rough deck, no wind, CG")
        for b in ANNEX_C[:2]:
            ax.axhline(b, color="0.6", lw=0.6, ls="--")
            ax.text(0.99, b, f"{b:g}", fontsize=6, va="bottom", ha="right", color="0.4", transform=ax.get_yaxis_transform())
        ax.set_title(f"convoy at {v:g} km/h")
        ax.set_xlabel("mean wind speed U (m/s)")
        ax.set_xlim(0, 38)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("largest a_v of the convoy (m/s²), mean ± s.d.")
    axs[0].legend(fontsize=6, loc="upper left")
    axs[2].text(0.02, 0.02, "cells with a loss of control (yaw > 0.2 rad or overturning) left out;\ndashed grey: Annex C level bounds 0.315, 0.5 m/s²",
                transform=axs[2].transAxes, fontsize=6)
    fig.suptitle(f"Seed 001, deck model lu: ride comfort at the driver's seat {SEAT_M} m from the CG (placeholder) and at the CG")
    fig.tight_layout()
    for ext in ("png", "svg"):  # no date in the files, fixed SVG ids
        fig.savefig(OUT / f"comfort_seat.{ext}", dpi=100, metadata={"Date": None} if ext == "svg" else {"Software": None})
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wvb", default="/work/bin/wvb-main8")
    ap.add_argument("--work", default="/tmp/seed001seat")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--samples", type=int, default=8, help="samples per (case, V, U)")
    ap.add_argument("--places", default="seat,cg")
    ap.add_argument("--probes", action="store_true", help="also `wvb simulate --sample` of sample 0 at 30 and 80 km/h, 25 m/s and no wind (WORK/probes.json)")
    ap.add_argument("--plot-only", action="store_true", help="only the tables and the plot, from comfort_seat.csv and WORK/cost.json")
    args = ap.parse_args()
    work = pathlib.Path(args.work)
    cost = work / "cost.json"  # the campaigns' exit codes and costs (the tables print them)
    if not args.plot_only:
        work.mkdir(parents=True, exist_ok=True)
        for v in SPEEDS:
            (work / f"convoy_{v:g}kmh.csv").write_text(seed001.convoy_csv(v))
        places = args.places.split(",")
        # the seat first (the task's output), the slow 30 km/h campaigns first within each
        todo = [(c, v, p) for p in places for v in SPEEDS for c in CASES]
        t0 = time.monotonic()
        jobs = []
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            for f in cf.as_completed([ex.submit(campaign_job, args, *j) for j in todo]):
                jobs.append(f.result())
                print(f"{time.monotonic() - t0:7.1f} s {jobs[-1]}", flush=True)
        jobs.sort(key=lambda j: (PLACES.index(j["place"]), CASES.index(j["case"]), j["speed_kmh"]))
        seed001.write_csv(OUT / "comfort_seat.csv", collect(work, jobs))
        cost.write_text(json.dumps(dict(wall_s=round(time.monotonic() - t0, 1), wvb=args.wvb, jobs_in_parallel=args.jobs, campaigns=jobs), indent=1))
    probes = work / "probes.json"
    if args.probes:
        todo = [(c, v, p, 0.0 if c == "calm" else 25.0) for v in (30.0, 80.0) for c in CASES for p in PLACES]
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            probes.write_text(json.dumps(list(ex.map(lambda j: probe_job(args, *j), todo)), indent=1))
    tables(json.loads(cost.read_text())["campaigns"], json.loads(probes.read_text()) if probes.exists() else [])
    plots()


if __name__ == "__main__":
    sys.exit(main())
