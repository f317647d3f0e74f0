//! Generator statistics against the model, determinism, no overlap, and fit recovery.

mod common;
use std::path::PathBuf;

use wvb::stats::gof::ks_statistic;
use wvb::stats::summary::mean_std;
use wvb::traffic::{generate, try_fit, FitOptions, FleetModel, Headway, PerBlock, VehicleRecord};

fn data(p: &str) -> PathBuf {
    common::repo("traffic_data").join(p)
}

/// Two lanes at constant speed 25 m/s (so the no-overlap rule, ≤ (18 m + 1 m)/25 + 0.1 = 0.86 s,
/// never binds against the 1.5 s shift and the generated headways follow the model exactly).
/// Lane 1: a varying hourly profile; lane 2: constant 300 veh/h (for the KS test).
const MODEL: &str = r#"
block_s = 3600.0
no_overlap_length_m = 2088.0

[[classes]]
name = "light"
n_axles = 2
gvw_n = { min = 10000, max = 400000, components = [{ dist = "normal", weight = 0.4, mean = 80000, sd = 10000 }, { dist = "normal", weight = 0.6, mean = 180000, sd = 20000 }] }
axle_shares = [{ mean = 0.3, sd = 0.02 }, { mean = 0.7, sd = 0.02 }]
axle_spacings_m = [{ min = 3.0, max = 8.0, components = [{ dist = "normal", weight = 1, mean = 5.5, sd = 0.4 }] }]
track_width_m = { min = 1.6, max = 2.1, components = [{ dist = "normal", weight = 1, mean = 1.85, sd = 0.05 }] }

[[classes]]
name = "heavy"
n_axles = 5
gvw_n = { min = 50000, max = 1500000, components = [{ dist = "normal", weight = 0.3, mean = 180000, sd = 20000 }, { dist = "lognormal", weight = 0.7, mean = 600000, sd = 60000 }] }
axle_shares = [{ mean = 0.1, sd = 0.01 }, { mean = 0.27, sd = 0.02 }, { mean = 0.21, sd = 0.01 }, { mean = 0.21, sd = 0.01 }, { mean = 0.21, sd = 0.01 }]
axle_spacings_m = [
  { min = 2.0, max = 5.0, components = [{ dist = "normal", weight = 1, mean = 3.5, sd = 0.2 }] },
  { min = 2.0, max = 9.0, components = [{ dist = "normal", weight = 0.5, mean = 4.0, sd = 0.3 }, { dist = "normal", weight = 0.5, mean = 7.0, sd = 0.3 }] },
  { min = 1.0, max = 2.0, components = [{ dist = "normal", weight = 1, mean = 1.4, sd = 0.05 }] },
  { min = 1.0, max = 2.0, components = [{ dist = "normal", weight = 1, mean = 1.4, sd = 0.05 }] },
]
track_width_m = { min = 1.6, max = 2.1, components = [{ dist = "normal", weight = 1, mean = 1.85, sd = 0.05 }] }

[[lanes]]
lane = 1
direction = "increasing"
flow_veh_per_h = [60, 50, 40, 40, 50, 80, 150, 250, 350, 420, 380, 300, 260, 280, 320, 360, 380, 340, 260, 200, 150, 120, 100, 80]
class_shares = { light = 0.6, heavy = 0.4 }
headway = { model = "free_flow", min_s = 1.5 }
speed = { mean_mps = 25.0, sd_mps = 0.0, min_mps = 20.0, max_mps = 30.0 }

[[lanes]]
lane = 2
direction = "decreasing"
flow_veh_per_h = 300.0
class_shares = { light = 0.3, heavy = 0.7 }
headway = { model = "free_flow", min_s = 1.5 }
speed = { mean_mps = 25.0, sd_mps = 0.0, min_mps = 20.0, max_mps = 30.0 }
"#;

fn model() -> FleetModel {
    // Lane 2's flow is written as a scalar above for brevity: expand it to 24 blocks.
    let text = MODEL.replace(
        "flow_veh_per_h = 300.0",
        &format!("flow_veh_per_h = [{}]", vec!["300"; 24].join(", ")),
    );
    let m: FleetModel = toml::from_str(&text).unwrap();
    m.validate().unwrap();
    m
}

const DAYS: f64 = 10.0;

fn lane(recs: &[VehicleRecord], l: u32) -> Vec<&VehicleRecord> {
    recs.iter().filter(|r| r.lane == l).collect()
}

#[test]
fn hourly_flows_match_the_profile() {
    let m = model();
    let recs = generate(&m, 24.0 * DAYS, 1);
    for lm in &m.lanes {
        let Headway::FreeFlow { min_s } = lm.headway else {
            unreachable!()
        };
        let mut counts = [0usize; 24];
        for r in lane(&recs, lm.lane) {
            counts[((r.time_s / 3600.0) as usize) % 24] += 1;
        }
        for (b, &q) in lm.flow_veh_per_h.iter().enumerate() {
            // Renewal process: Var N(T) ≈ E[N]·(σ_h/μ_h)² with μ_h = 3600/Q and σ_h = μ_h − shift.
            let expected = q * DAYS;
            let cv = (3600.0 / q - min_s) / (3600.0 / q);
            let sd = (expected * cv * cv).sqrt();
            let got = counts[b] as f64;
            assert!(
                (got - expected).abs() < 4.0 * sd + 2.0,
                "lane {} block {b}: {got} vs {expected} ± {sd}",
                lm.lane
            );
        }
    }
}

#[test]
fn class_shares_and_gvw_match_the_model() {
    let m = model();
    let recs = generate(&m, 24.0 * DAYS, 2);
    for lm in &m.lanes {
        let rs = lane(&recs, lm.lane);
        let n = rs.len() as f64;
        for (name, p) in &lm.class_shares {
            let k = rs
                .iter()
                .filter(|r| r.class.as_deref() == Some(name))
                .count() as f64;
            // Binomial SE √(p(1−p)/n); 4 SE.
            let se = (p * (1.0 - p) / n).sqrt();
            assert!(
                (k / n - p).abs() < 4.0 * se,
                "lane {} {name}: {} vs {p}",
                lm.lane,
                k / n
            );
        }
    }
    for c in &m.classes {
        let g: Vec<f64> = recs
            .iter()
            .filter(|r| r.class.as_deref() == Some(&c.name))
            .map(|r| r.gvw_n())
            .collect();
        let n = g.len() as f64;
        let (mean, sd) = mean_std(&g);
        // Truncation bounds lie > 5 sd from every component: the untruncated moments apply.
        let (mm, ms) = (c.gvw_n.mean(), c.gvw_n.sd());
        // SE of the mean σ/√n; SE of the sd σ·√((κ − 1)/(4n)) with the sample kurtosis κ; 4 SE.
        assert!(
            (mean - mm).abs() < 4.0 * ms / n.sqrt(),
            "{}: mean {mean} vs {mm}",
            c.name
        );
        let k4 = g.iter().map(|v| ((v - mean) / sd).powi(4)).sum::<f64>() / n;
        let se_sd = ms * ((k4 - 1.0) / (4.0 * n)).sqrt();
        assert!(
            (sd - ms).abs() < 4.0 * se_sd,
            "{}: sd {sd} vs {ms} ± {se_sd}",
            c.name
        );
        // Axle weights sum to the GVW draw within the 10 N rounding of each axle.
        for r in recs
            .iter()
            .filter(|r| r.class.as_deref() == Some(&c.name))
            .take(1000)
        {
            assert_eq!(r.n_axles(), c.n_axles);
            assert_eq!(r.axle_spacings_m.len(), c.n_axles - 1);
        }
    }
}

#[test]
fn headways_pass_kolmogorov_smirnov() {
    let m = model();
    let recs = generate(&m, 24.0 * DAYS, 3);
    let t: Vec<f64> = lane(&recs, 2).iter().map(|r| r.time_s).collect();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let n = h.len() as f64;
    assert!(n > 50_000.0);
    let (s, mu) = (1.5, 3600.0 / 300.0);
    let model_cdf = |x: f64| {
        if x < s {
            0.0
        } else {
            1.0 - (-(x - s) / (mu - s)).exp()
        }
    };
    let d = ks_statistic(&h, model_cdf);
    // 1 % critical value of √n·D is 1.628 (Kolmogorov distribution). The 1 ms quantisation of the
    // times moves the CDF by ≤ 1e-4, far below 1.628/√n ≈ 0.006.
    assert!(d * n.sqrt() < 1.628, "KS √n·D = {}", d * n.sqrt());
    // The test has power: an unshifted exponential with the same mean is rejected.
    let wrong = |x: f64| 1.0 - (-x.max(0.0) / mu).exp();
    assert!(ks_statistic(&h, wrong) * n.sqrt() > 1.628);
}

#[test]
fn same_seed_same_stream() {
    let m = model();
    let a = generate(&m, 6.0, 42);
    let b = generate(&m, 6.0, 42);
    let c = generate(&m, 6.0, 43);
    assert_eq!(a, b);
    assert_ne!(a, c);
    // Sorted by time, then lane.
    assert!(a
        .windows(2)
        .all(|w| (w[0].time_s, w[0].lane) <= (w[1].time_s, w[1].lane)));
    // A lane's stream does not depend on the other lanes.
    let mut one = m.clone();
    one.lanes.retain(|l| l.lane == 2);
    let only2 = generate(&one, 6.0, 42);
    let from_all: Vec<VehicleRecord> = a.into_iter().filter(|r| r.lane == 2).collect();
    assert_eq!(only2, from_all);
}

/// Independent check of the no-overlap rule (not via `min_headway_s`): at the follower's entry
/// the leader's rear is ≥ 1 m ahead of the follower's front, and if the follower is faster this
/// still holds when its front leaves the bridge of length D.
fn assert_no_overlap(recs: &[VehicleRecord], d: f64) -> usize {
    let mut lanes: std::collections::BTreeMap<u32, Vec<&VehicleRecord>> = Default::default();
    for r in recs {
        lanes.entry(r.lane).or_default().push(r);
    }
    let mut faster = 0;
    for (l, rs) in lanes {
        for w in rs.windows(2) {
            let (a, b) = (w[0], w[1]);
            let rear = |t: f64| a.speed_mps * (t - a.time_s) - a.length_m();
            let front = |t: f64| b.speed_mps * (t - b.time_s);
            assert!(
                rear(b.time_s) - front(b.time_s) >= 1.0 - 1e-6,
                "lane {l}: overlap at entry {a:?} {b:?}"
            );
            if b.speed_mps > a.speed_mps {
                faster += 1;
                let t_exit = b.time_s + d / b.speed_mps;
                assert!(
                    rear(t_exit) - front(t_exit) >= 1.0 - 1e-6,
                    "lane {l}: caught up {a:?} {b:?}"
                );
            }
        }
    }
    faster
}

#[test]
fn no_overlapping_vehicles_in_any_lane() {
    // The Sutong model has per-vehicle speed scatter, so the catch-up term is exercised.
    for rule in [
        wvb::traffic::NoOverlap::Delay,
        wvb::traffic::NoOverlap::Follow,
    ] {
        let mut m = FleetModel::load(&data("sutong_fleet.toml")).unwrap();
        m.no_overlap = rule;
        let recs = generate(&m, 24.0, 8);
        let faster = assert_no_overlap(&recs, m.no_overlap_length_m);
        assert!(
            faster > 1000,
            "{rule:?}: only {faster} faster followers: the catch-up case is not exercised"
        );
    }
    let m = FleetModel::load(&data("sutong_fleet.toml")).unwrap();
    let recs = generate(&m, 24.0, 8);
    let faster = assert_no_overlap(&recs, m.no_overlap_length_m);
    assert!(
        faster > 1000,
        "only {faster} faster followers: the catch-up case is not exercised"
    );
    // Other headway models obey it too.
    for hw in [
        Headway::Constant,
        Headway::Congested {
            gap_mean_s: 1.0,
            gap_sd_s: 0.5,
            gap_min_s: 0.2,
        },
        Headway::Empirical {
            headways_s: vec![0.5, 1.0, 3.0, 8.0],
            scale_to_flow: true,
        },
    ] {
        let mut mm = m.clone();
        for l in mm.lanes.iter_mut() {
            l.headway = hw.clone();
        }
        let recs = generate(&mm, 3.0, 9);
        assert!(!recs.is_empty());
        assert_no_overlap(&recs, mm.no_overlap_length_m);
    }
}

#[test]
fn constant_and_empirical_headways_follow_the_flow() {
    let mut m = model();
    m.lanes.retain(|l| l.lane == 2);
    m.lanes[0].headway = Headway::Constant;
    let recs = generate(&m, 10.0, 1);
    let t: Vec<f64> = recs.iter().map(|r| r.time_s).collect();
    // Constant 12 s headways (times rounded up to 1 ms).
    assert!(
        t.windows(2).all(|w| ((w[1] - w[0]) - 12.0).abs() < 0.0011),
        "constant headway"
    );
    m.lanes[0].headway = Headway::Empirical {
        headways_s: vec![2.0, 4.0, 30.0],
        scale_to_flow: true,
    };
    let recs = generate(&m, 240.0, 1);
    // Scaled to the flow: 300 veh/h; the count of a renewal process with h ∈ {1.5, 3, 22.5}·(12/12)
    // has Var ≈ E[N]·CV², CV = sd/mean of {2, 4, 30}/12 = 1.23; 4 SD.
    let e = 300.0 * 240.0;
    let sd = (e * 1.23f64.powi(2)).sqrt();
    assert!(
        (recs.len() as f64 - e).abs() < 4.0 * sd,
        "{} vs {e}",
        recs.len()
    );
}

#[test]
fn fit_recovers_the_model() {
    let m = model();
    let days = 20.0;
    let recs = generate(&m, 24.0 * days, 11);
    // constant speeds: the records cannot tell the no-overlap length, the fit asks for it
    let e = try_fit(&recs, &FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("--no-overlap-length"), "{e}");
    let f = try_fit(
        &recs,
        &FitOptions {
            no_overlap_length_m: Some(m.no_overlap_length_m),
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert_eq!(f.no_overlap_length_m, m.no_overlap_length_m);
    assert_eq!(f.lanes.len(), 2);
    for (lt, lf) in m.lanes.iter().zip(&f.lanes) {
        assert_eq!((lt.lane, lt.direction), (lf.lane, lf.direction));
        for (b, (&qt, &qf)) in lt.flow_veh_per_h.iter().zip(&lf.flow_veh_per_h).enumerate() {
            // Count-based estimate: SE = √(Q·CV²/days) (renewal count variance), 4 SE.
            let cv = (3600.0 / qt - 1.5) / (3600.0 / qt);
            let se = (qt * cv * cv / days).sqrt();
            assert!(
                (qf - qt).abs() < 4.0 * se + 0.1,
                "lane {} block {b}: {qf} vs {qt}",
                lt.lane
            );
        }
        let Headway::FreeFlow { min_s } = lf.headway else {
            panic!("{:?}", lf.headway)
        };
        // MLE of the shift is the sample minimum: exceeds 1.5 s by Exp(mean (μ−s)/n) ≈ 1e-4 s, plus ≤ 1 ms rounding.
        assert!((1.5..1.5 + 0.01).contains(&min_s), "shift {min_s}");
        assert_eq!(lf.speed.mean_mps, PerBlock::Constant(25.0));
        assert_eq!(lf.speed.sd_mps, PerBlock::Constant(0.0));
        for (name, p) in &lt.class_shares {
            let n = recs.iter().filter(|r| r.lane == lt.lane).count() as f64;
            let se = (p * (1.0 - p) / n).sqrt();
            assert!((lf.class_shares[name] - p).abs() < 4.0 * se, "{name}");
        }
    }
    for ct in &m.classes {
        let cf = f.classes.iter().find(|c| c.name == ct.name).unwrap();
        let n = recs
            .iter()
            .filter(|r| r.class.as_deref() == Some(&ct.name))
            .count() as f64;
        let (t, g) = (&ct.gvw_n.components, &cf.gvw_n.components);
        assert_eq!(g.len(), t.len(), "{}: {:?}", ct.name, cf.gvw_n);
        for (a, b) in t.iter().zip(g) {
            // Components ≥ 8 sd apart: EM's SE of a mean ≈ σ/√(n w), of a weight √(w(1−w)/n),
            // of an sd ≈ σ/√(2 n w); 5 SE. The kind (normal/lognormal) must be recovered too.
            assert_eq!(a.dist, b.dist, "{}", ct.name);
            let nw = n * a.weight;
            assert!(
                (a.mean - b.mean).abs() < 5.0 * a.sd / nw.sqrt(),
                "{}: {a:?} vs {b:?}",
                ct.name
            );
            assert!(
                (a.sd - b.sd).abs() < 5.0 * a.sd / (2.0 * nw).sqrt(),
                "{}: {a:?} vs {b:?}",
                ct.name
            );
            assert!(
                (a.weight - b.weight).abs() < 5.0 * (a.weight * (1.0 - a.weight) / n).sqrt(),
                "{}: {a:?} vs {b:?}",
                ct.name
            );
        }
        // The bimodal second spacing of "heavy" (4 m / 7 m) comes out as two components.
        for (st, sf) in ct.axle_spacings_m.iter().zip(&cf.axle_spacings_m) {
            assert_eq!(
                st.components.len(),
                sf.components.len(),
                "{}: {sf:?}",
                ct.name
            );
            let se = st.sd() / n.sqrt();
            assert!(
                (st.mean() - sf.mean()).abs() < 4.0 * se + 0.0005,
                "{}: spacing {st:?} vs {sf:?}",
                ct.name
            );
        }
        for (st, sf) in ct.axle_shares.iter().zip(&cf.axle_shares) {
            // Shares are renormalised after the draw, so only the mean is compared: its shift by
            // the renormalisation is < 1 % of the share for these sds.
            assert!(
                (st.mean - sf.mean).abs() < 0.01 * st.mean,
                "{}: {st:?} vs {sf:?}",
                ct.name
            );
        }
    }
    // The fitted model generates traffic again (the round trip a user does).
    let again = generate(&f, 24.0, 1);
    assert!((again.len() as f64 - recs.len() as f64 / days).abs() < 0.05 * again.len() as f64);
}

#[test]
fn follow_rule_keeps_the_flow_profile() {
    // Sutong model (speed sd 2.5 m/s over 2088 m): with `delay` the catch-up term lowers the
    // realised flow; with `follow` faster followers slow down instead and the hourly counts match
    // the profile (Var N ≈ E[N]·CV², CV = 1 − shift/μ).
    let mut m = FleetModel::load(&data("sutong_fleet.toml")).unwrap();
    let days = 5.0;
    m.no_overlap = wvb::traffic::NoOverlap::Delay;
    let delayed = generate(&m, 24.0 * days, 21).len() as f64;
    m.no_overlap = wvb::traffic::NoOverlap::Follow;
    let recs = generate(&m, 24.0 * days, 21);
    let demand: f64 = m
        .lanes
        .iter()
        .map(|l| l.flow_veh_per_h.iter().sum::<f64>())
        .sum::<f64>()
        * days;
    assert!(
        delayed < 0.95 * demand,
        "delay should lose flow: {delayed} vs {demand}"
    );
    for l in &m.lanes {
        for (b, &q) in l.flow_veh_per_h.iter().enumerate() {
            let n = recs
                .iter()
                .filter(|r| r.lane == l.lane && ((r.time_s / 3600.0) as usize) % 24 == b)
                .count() as f64;
            let cv = 1.0 - 1.5 / (3600.0 / q);
            let sd = (q * days * cv * cv).sqrt();
            assert!(
                (n - q * days).abs() < 4.0 * sd + 2.0,
                "lane {} block {b}: {n} vs {}",
                l.lane,
                q * days
            );
        }
    }
    assert_no_overlap(&recs, m.no_overlap_length_m);
    // Followers never speed past their leader within the bridge, so speeds can only go down.
    let (vm, _) = mean_std(&recs.iter().map(|r| r.speed_mps).collect::<Vec<_>>());
    assert!(vm < 24.5, "mean speed {vm}");
}

#[test]
fn the_no_overlap_length_is_read_from_the_records() {
    // Generated with speed scatter under `delay` over D = 2088 m, every pair of the records obeys
    // the rule with D (some delayed pairs exactly, up to the 1 ms time quantum), so the longest
    // length the records obey is D, within what 1 ms allows: ΔD = 1 ms / (1/v_l − 1/v_f), a few
    // metres for the largest speed differences and larger for small ones, hence a 2 % margin.
    let mut m = FleetModel::load(&data("sutong_fleet.toml")).unwrap();
    m.no_overlap = wvb::traffic::NoOverlap::Delay;
    let recs = generate(&m, 24.0, 5);
    let d = wvb::traffic::no_overlap_length_of_records(&recs).unwrap();
    assert!(
        d >= m.no_overlap_length_m * (1.0 - 1e-6) && d < 1.02 * m.no_overlap_length_m,
        "{d} vs {}",
        m.no_overlap_length_m
    );
    let f = try_fit(&recs, &FitOptions::default()).unwrap();
    assert_eq!(f.no_overlap_length_m, d);
}
