#!/usr/bin/env python3
"""Issue 13, run 2 (seed 004 Fig. 17): the busiest 10 min of the shipped day (9:00-9:10, 219
trucks, 843 axles) at 20, 30 and 49.8 m/s, run with histories by `wvb simulate --sample k` on
scenarios/sutong_wind_run2.toml (run 4's scenario on that one 10-min window). Writes
results/sutong_wind/run2.csv, run2_fig17d.csv and the plots fig17_*.png/svg. Each run needs
~9 GB of memory (the per-wheel histories of 219 trucks over 70 000 steps), the Fig. 17(d) run
~17 GB (three columns per wheel).

    python3 scripts/sutong_wind_run2.py --wvb target/release/wvb --work /tmp/run2
    python3 scripts/sutong_wind_run2.py --plot-only --work /tmp/run2
"""

import argparse
import csv
import json
import pathlib
import sys

import numpy as np
import pyarrow.parquet as pq

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from seed001 import timed  # noqa: E402  (wall and wait4 CPU of one command)

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "sutong_wind"
# (label, scenario, sample): one window, sample k at speeds[k]
CASES = [
    ("20", "sutong_wind_run2", 0),
    ("30", "sutong_wind_run2", 1),
    ("49.8", "sutong_wind_run2", 2),
]


def simulate_sample(args, scenario, sample, out):
    """`wvb simulate SCENARIO --sample N --out OUT`, its wall and CPU time in OUT/time.txt."""
    cmd = [args.wvb, "simulate", str(ROOT / "scenarios" / f"{scenario}.toml"), "--sample", str(sample), "--out", str(out)]
    out.mkdir(parents=True, exist_ok=True)
    rc, wall, cpu = timed(cmd, out / "simulate.log")
    if rc != 0:
        sys.exit(f"{' '.join(cmd)} failed: see {out / 'simulate.log'}")
    (out / "time.txt").write_text(f"{wall:.2f} s wall, {cpu:.2f} CPU-s\n")


def run(args):
    for label, scen, i in CASES:
        out = pathlib.Path(args.work) / f"u{label}"
        simulate_sample(args, scen, i, out)
        print(label, "m/s:", (out / "time.txt").read_text().strip(), flush=True)


def analyse(args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, hist = [], {}
    for label, scen, i in CASES:
        d = pathlib.Path(args.work) / f"u{label}"
        # only the columns used (the whole table holds ~4500 columns of 70 000 steps)
        names = pq.read_schema(d / "histories.parquet").names
        want = ["t_s"] + [n for n in names if n.startswith("C_")]
        want += [n for n in names if "_4ax_axle" in n and n.endswith("_force_n")]
        tab = pq.read_table(d / "histories.parquet", columns=want)
        h = {n: tab.column(n).to_numpy() for n in want}
        del tab
        t = h["t_s"]
        r = dict(U=label, sample=i, steps=len(t), cost=(d / "time.txt").read_text().strip())
        for q, unit, scale in (("displacement", "m", 1.0), ("moment", "nm", 1e-6)):
            st = np.array(h[f"C_{q}_static_{unit}"]) * scale
            wt = np.array(h[f"C_{q}_dynamic_{unit}"]) * scale
            w = np.array(h[f"C_{q}_wind_{unit}"]) * scale
            traffic = wt - w
            hist[(label, q)] = (t, st, wt, w)
            r[f"{q}_wind_mean"] = w.mean()
            r[f"{q}_wind_sd"] = w.std()
            r[f"{q}_wind_range"] = w.max() - w.min()
            r[f"{q}_static_traffic_peak"] = st[np.argmax(np.abs(st))]
            r[f"{q}_traffic_part_range"] = traffic.max() - traffic.min()
            r[f"{q}_buffeting_over_traffic"] = (w.max() - w.min()) / np.abs(st).max()
        # the 4-axle trucks: their smallest wheel force while on the deck
        four = sorted({c.split("_axle")[0] for c in h if "_4ax_axle" in c and c.endswith("_force_n")})
        mins = []
        for v in four:
            f = np.array([h[c] for c in h if c.startswith(v + "_axle") and c.endswith("_force_n")])
            on = np.any(f != 0.0, axis=0)
            mins.append((f[:, on].min() if on.any() else np.nan, v))
        r["trucks_4ax"] = len(four)
        r["trucks_4ax_with_a_wheel_force_le_0"] = sum(m <= 0.0 for m, _ in mins)
        if mins:
            m, v = min(mins)
            r["min_4ax_wheel_force_kn"] = m / 1e3
            r["min_4ax_vehicle"] = v
        rows.append(r)
        if label == "49.8" and four:
            # Fig. 17(c): the 4-axle truck with the smallest wheel force
            v = min(mins)[1]
            cols = [c for c in h if c.startswith(v + "_axle") and c.endswith("_force_n")]
            hist[("forces", v)] = (t, {c: np.array(h[c]) for c in cols})
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(OUT / "run2.csv", "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})

    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    for row, (label, _, _) in enumerate(CASES):
        for col, (q, ylab) in enumerate((("displacement", "vertical displacement at C (m, down +)"), ("moment", "sagging moment at C (MN·m)"))):
            t, st, wt, w = hist[(label, q)]
            ax = axes[row, col]
            ax.plot(t, w, lw=0.7, label="wind only $R_w$")
            ax.plot(t, wt, lw=0.7, label="wind + traffic $R_{wt}$")
            ax.plot(t, st, lw=1.0, color="k", label="static traffic $R_{st}$")
            ax.set_title(f"U = {label} m/s", fontsize=9)
            ax.set_ylabel(ylab, fontsize=8)
            if row == 0 and col == 0:
                ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle("Run 2 (seed 004 Fig. 17 a, b): the busiest 10 min of the day (9:00-9:10) at C; PLACEHOLDER coefficients", fontsize=10)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(OUT / f"fig17_ab_C.{ext}", dpi=110)
    plt.close(fig)

    forces = [k for k in hist if k[0] == "forces"]
    if forces:
        v = forces[0][1]
        t, cols = hist[forces[0]]
        fig, ax = plt.subplots(figsize=(10, 4))
        for c, f in cols.items():
            on = f != 0.0
            ax.plot(t[on], f[on] / 1e3, lw=0.6, label=c.replace(v + "_", ""))
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("wheel force (kN)")
        ax.set_title(f"Run 2 (Fig. 17 c): wheel forces of truck {v} at 49.8 m/s (T1 PLACEHOLDER vehicle coefficients)", fontsize=9)
        ax.legend(fontsize=6, ncol=4)
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(OUT / f"fig17_c_wheel_forces.{ext}", dpi=110)
        plt.close(fig)
    print(json.dumps(rows, indent=1, default=str))


def fig17d(args):
    """Fig. 17(d): roughness and "additional roughness" (the deck's displacement under the tyre)
    at the tyre with the smallest force of the 4-axle trucks at 49.8 m/s, in run 2's 10-min
    window (sample 2 of sutong_wind_run2). With the wheels' deck and roughness columns this run
    needs ~17 GB of memory, so it runs on its own."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = pathlib.Path(args.work) / "fig17d"
    if not args.plot_only:
        simulate_sample(args, "sutong_wind_run2", 2, d)
    names = pq.read_schema(d / "histories.parquet").names
    forces = [n for n in names if "_4ax_axle" in n and n.endswith("_force_n")]
    tab = pq.read_table(d / "histories.parquet", columns=["t_s"] + forces)
    t = tab.column("t_s").to_numpy()
    # the 4-axle truck and tyre with the smallest force while simulated
    worst = min((np.where(tab.column(n).to_numpy() != 0.0, tab.column(n).to_numpy(), np.inf).min(), n) for n in forces)
    wheel = worst[1][: -len("_force_n")]
    cols = [f"{wheel}_force_n", f"{wheel}_deck_m", f"{wheel}_roughness_m"]
    w = pq.read_table(d / "histories.parquet", columns=cols)
    f, deck, rough = (w.column(c).to_numpy() for c in cols)
    on = deck != 0.0
    row = dict(
        wheel=wheel,
        cost=(d / "time.txt").read_text().strip(),
        steps_on_deck=int(on.sum()),
        roughness_rms_mm=1e3 * np.sqrt(np.mean(rough[on] ** 2)),
        deck_mean_mm=1e3 * deck[on].mean(),
        deck_sd_mm=1e3 * deck[on].std(),
        deck_range_mm=1e3 * (deck[on].max() - deck[on].min()),
        min_force_kn=f[on].min() / 1e3,
    )
    with open(OUT / "run2_fig17d.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, list(row))
        wr.writeheader()
        wr.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(t[on], 1e3 * rough[on], lw=0.5, label="road roughness r")
    ax[0].plot(t[on], 1e3 * (rough[on] + deck[on]), lw=0.5, label="r + deck displacement under the tyre")
    ax[0].set_ylabel("mm (up +)")
    ax[0].legend(fontsize=7)
    ax[1].plot(t[on], 1e3 * deck[on], lw=0.8, color="C2", label='deck displacement under the tyre ("additional roughness")')
    ax[1].set_ylabel("mm (up +)")
    ax[1].set_xlabel("t (s)")
    ax[1].legend(fontsize=7)
    fig.suptitle(f"Run 2 (Fig. 17 d): tyre {wheel} at 49.8 m/s, the busiest 10 min of the day; PLACEHOLDER coefficients", fontsize=9)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(OUT / f"fig17_d_additional_roughness.{ext}", dpi=110)
    plt.close(fig)
    print(json.dumps(row, indent=1, default=str))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--wvb", default=str(ROOT / "target" / "release" / "wvb"))
    ap.add_argument("--work", default="/tmp/run2")
    ap.add_argument("--plot-only", action="store_true")
    ap.add_argument("--fig17d-only", action="store_true", help="only Fig. 17(d) (its own run, ~17 GB of memory)")
    args = ap.parse_args()
    if not args.plot_only and not args.fig17d_only:
        run(args)
    if not args.fig17d_only:
        analyse(args)
    fig17d(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
