//! The cheap invariants of the Sutong windy study (issue 13, results/sutong_wind/README.md):
//! its wind-on campaigns load the windless baseline's windows and roughness, so the windy and
//! windless (1 + I) are compared on the same traffic; and run 1's wind-only response at C,
//! computed in the time domain by the campaigns' own wind-only path, equals the frequency-domain
//! `wvb wind buffeting` within the statistical error of the records.

mod common;

use wvb::aero::buffeting::periodic_record;
use wvb::aero::spectral::{response_rows, spectral_response};
use wvb::campaign::{Campaign, Overrides};
use wvb::scenario::wind::WindSetup;
use wvb::scenario::Scenario;
use wvb::solver::{Scratch, SolverOptions};

/// A shipped scenario as a TOML table, without the keys that name the campaign (name,
/// description, output directory) and, for a wind-on one, without its wind: `[wind]`,
/// `[vehicle_wind]`, `[campaign.wind]` and `[campaign] vehicle_wind_classes`.
fn without_wind(file: &str) -> toml::Table {
    let text = std::fs::read_to_string(common::repo(file)).unwrap();
    let mut t: toml::Table = text.parse().unwrap();
    for k in ["name", "description", "wind", "vehicle_wind"] {
        t.remove(k);
    }
    let c = t.get_mut("campaign").unwrap().as_table_mut().unwrap();
    for k in ["out", "wind", "vehicle_wind_classes"] {
        c.remove(k);
    }
    t
}

fn campaign(file: &str) -> Campaign {
    Campaign::new(
        Scenario::load(&common::repo(file)).unwrap(),
        &Overrides::default(),
    )
    .unwrap()
}

/// The wind-on campaigns of run 4 differ from their windless baselines only by the wind, and
/// a windy sample i at speed k is the windless sample j = its stream index: the same window,
/// vehicles, roughness and seed (bit for bit), hence the same static traffic peaks (the wind
/// does not enter R_st). The peaks agree to round-off, not bit for bit: a wind-on run starts its
/// time grid ⌈spin_up/Δt⌉ steps earlier, t = t_start + i·Δt, so the same instants carry a
/// different last bit (measured: 3 ulp), and 1e-13 of the peak is that round-off with a wide
/// margin. Checked on the first two windows at each of the two speeds.
#[test]
fn windy_samples_carry_the_windless_baseline_s_traffic_and_roughness() {
    for (windy, windless) in [
        (
            "scenarios/sutong_wind_good.toml",
            "scenarios/sutong_wind_off_good.toml",
        ),
        (
            "scenarios/sutong_wind_average.toml",
            "scenarios/sutong_wind_off_average.toml",
        ),
    ] {
        assert_eq!(
            without_wind(windy),
            without_wind(windless),
            "{windy} and {windless} must differ only in their wind"
        );
    }
    let (windy, windless) = (
        campaign("scenarios/sutong_wind_good.toml"),
        campaign("scenarios/sutong_wind_off_good.toml"),
    );
    let (seed, per_speed) = (windy.config.seed, windy.config.samples);
    let runs = windy.wind_runs().expect("a wind-on campaign");
    let mut scratch = Scratch::default();
    let mut speeds_seen = Vec::new();
    for i in [0, 1, per_speed, per_speed + 1] {
        let (k, j) = runs.pick(seed, i, per_speed);
        speeds_seen.push(runs.setups[k].speed);
        let (event, road) = windy.sample_inputs(i).unwrap().expect("a loaded window");
        let (event0, road0) = windless.sample_inputs(j).unwrap().unwrap();
        assert_eq!(format!("{event:?}"), format!("{event0:?}"), "sample {i}");
        assert_eq!(road, road0, "sample {i}");
        let (a, b) = (
            windy.sample(i, &mut scratch),
            windless.sample(j, &mut scratch),
        );
        assert_eq!(a.status.as_str(), "ok", "windy sample {i}: {}", a.message);
        assert_eq!(
            b.status.as_str(),
            "ok",
            "windless sample {j}: {}",
            b.message
        );
        assert_eq!(
            (
                a.seed,
                a.window_start_s.to_bits(),
                a.n_vehicles,
                a.n_axles_total
            ),
            (
                b.seed,
                b.window_start_s.to_bits(),
                b.n_vehicles,
                b.n_axles_total
            )
        );
        for (r, (pa, pb)) in a.peaks.iter().zip(&b.peaks).enumerate() {
            let (x, y) = (pa.static_peak, pb.static_peak);
            assert!(
                (x - y).abs() <= 1e-13 * y.abs(),
                "sample {i}, response {r}: static peak {x} vs {y}"
            );
        }
    }
    assert_eq!(speeds_seen, [30.0, 30.0, 49.8, 49.8]);
}

/// Run 1 (Fig. 16): the wind-only response at C at 49.8 m/s (`lu`: buffeting with the
/// self-excited forces, placeholder coefficients) by `WindSetup::wind_only_run`, the
/// diagonalised recurrence every wind-on campaign sample uses for R_w, against
/// `spectral_response` (what `wvb wind buffeting` prints) on the same frequency cells (one
/// synthesis period of the 600 s record). Per record: the mean and variance of the vertical
/// displacement and the sagging moment at C after 200 s (the start from rest has decayed: the
/// aerodynamically damped vertical mode at C, ζ ≈ 3 %, forgets it in ~30 s). Over 48
/// records the time-domain mean of each statistic must lie within 4 standard errors of the
/// frequency-domain value (a 4-σ test: it fails by chance once in ~16 000 runs), and the
/// standard error of σ must be ≤ 2.5 % so the test can see a wrong admittance, coherence or
/// aerodynamic damping (each moves σ by more than 10 %).
#[test]
fn run_1_time_domain_rms_at_c_matches_wind_buffeting() {
    let sc = Scenario::load(&common::repo("scenarios/sutong_wind.toml")).unwrap();
    let basis = sc.modal_basis().unwrap();
    let setup = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
    assert_eq!(setup.speed, 49.8);
    let plan = setup.plan(setup.field.duration_s).unwrap();
    let record = periodic_record(&setup.field, setup.field.duration_s);
    let rows = response_rows(&basis);
    let fd = spectral_response(&setup.aero, &setup.state, &record, &rows).unwrap();
    let at_c = |q: &str| {
        rows.iter()
            .position(|r| r.point == "C" && r.quantity == q)
            .unwrap()
    };
    let picked = [at_c("displacement"), at_c("moment")];
    let extras = setup.extras();
    let dt = sc.solver.dt;
    let t_end = plan.duration - setup.field.dt_s;
    let opts = SolverOptions {
        dt,
        t_start: Some(0.0),
        t_end: Some(t_end),
        // at rest in the static state q̄, as every wind-on run starts
        initial: Some((setup.state.q_static.clone(), vec![0.0; basis.n_modes()])),
        peak_window: Some((200.0, t_end)),
        ..Default::default()
    };
    assert!(
        setup.wind_only_recurrence(&basis, &extras, dt).is_some(),
        "run 1 must use the campaigns' diagonalised wind-only path"
    );
    let records = 48;
    let mut scratch = Scratch::default();
    // per record: (mean, variance) of each picked response
    let mut stats = vec![[(0.0f64, 0.0f64); 2]; records];
    for (rec, st) in stats.iter_mut().enumerate() {
        let mut wind = setup.sample(&plan, 5000 + rec as u64, 0.0).unwrap();
        let (res, _) = setup
            .wind_only_run(&mut scratch, &basis, &extras, &opts, &mut wind)
            .unwrap();
        for (k, &r) in picked.iter().enumerate() {
            // `response_rows` starts with the basis's response shapes, in the order of
            // `SimResult::responses`
            let v = &res.responses[r];
            let n = v.len() as f64;
            let m = v.iter().sum::<f64>() / n;
            st[k] = (m, v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n);
        }
    }
    let n = records as f64;
    let mean_se = |xs: &[f64]| {
        let m = xs.iter().sum::<f64>() / n;
        let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        (m, sd / n.sqrt())
    };
    for (k, &r) in picked.iter().enumerate() {
        let (m, se_m) = mean_se(&stats.iter().map(|s| s[k].0).collect::<Vec<_>>());
        let (var, se_var) = mean_se(&stats.iter().map(|s| s[k].1).collect::<Vec<_>>());
        let (sigma, sigma_fd) = (var.sqrt(), fd.variance[r].sqrt());
        // standard error of σ = ½ · standard error of σ² / σ
        let se_sigma = 0.5 * se_var / sigma;
        eprintln!(
            "C {}: mean {m:.5e} ± {se_m:.2e} (frequency domain {:.5e}), σ {sigma:.5e} ± {se_sigma:.2e} \
             (frequency domain {sigma_fd:.5e}, {:+.2} %)",
            rows[r].quantity,
            fd.mean[r],
            100.0 * (sigma / sigma_fd - 1.0)
        );
        assert!(
            se_sigma < 0.025 * sigma,
            "the statistics are too short: {se_sigma}"
        );
        assert!(
            (sigma - sigma_fd).abs() < 4.0 * se_sigma,
            "C {}: σ {sigma} vs {sigma_fd} (standard error {se_sigma})",
            rows[r].quantity
        );
        assert!(
            (m - fd.mean[r]).abs() < 4.0 * se_m.max(1e-9 * fd.mean[r].abs()),
            "C {}: mean {m} vs {} (standard error {se_m})",
            rows[r].quantity,
            fd.mean[r]
        );
    }
}
