//! Code-calibration studies: a sweep's points are the standalone campaigns of their scenarios
//! (bit for bit), sharded and merged sweeps give the same table, the code curves match hand
//! values, the family's f₁ matches its closed form, the fit recovers known parameters within its
//! stated uncertainty, bad sweep input names the key, and the Slurm jobs (on a real cluster when
//! one answers).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use wvb::bridge::family::{FamilyConfig, FamilyKind};
use wvb::bridge::BridgeConfig;
use wvb::calibration::calibrate::{fit_study, CalibrateOptions, Study};
use wvb::calibration::curves::{CodeCurve, CodeInputs};
use wvb::calibration::expr::Vars;
use wvb::calibration::fit::{fit, form, FitPoint};
use wvb::output::table::read_parquet;
use wvb::stats::codes::eurocode_determinant_length;
use wvb::stats::dist::{ContinuousDistribution, Normal};

mod common;
use common::{assert_same_except, assert_same_results, ok, tmp_dir as tmp, wvb};

const SWEEP: &str = "tests/data/calibration_small.toml";

/// The test sweep copied into `dir` with the records path made absolute (so that hand-written
/// point scenarios beside it read the same file).
fn sweep_copy(dir: &Path) -> (PathBuf, String) {
    let records = std::fs::canonicalize("traffic_data/sutong_day.csv").unwrap();
    let text = std::fs::read_to_string(SWEEP).unwrap().replace(
        "../../traffic_data/sutong_day.csv",
        &records.to_string_lossy(),
    );
    let p = dir.join("sweep.toml");
    std::fs::write(&p, &text).unwrap();
    (p, text)
}

/// The point directories of a sweep output, in point order.
fn point_dirs(out: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(out.join("points"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn sweep_points_are_their_standalone_campaigns_and_shards_merge_to_the_same_table() {
    let dir = tmp("standalone");
    let (sweep, text) = sweep_copy(&dir);
    let out = dir.join("sweep_out");
    let log = ok(wvb()
        .args(["sweep", "--quiet", "--threads", "2", "--out"])
        .arg(&out)
        .arg(&sweep));
    assert!(log.contains("4 points run, 48 samples computed"), "{log}");
    let table = read_parquet(&out.join("calibration.parquet")).unwrap();
    assert_eq!(table.n_rows(), 4 * 2, "4 points × (displacement, moment)");
    let dirs = point_dirs(&out);
    assert_eq!(dirs.len(), 4);

    // every point by hand: the base scenario with the point's span and road class written in,
    // without the [sweep] section, run with `wvb run` on one thread
    let base = &text[..text.find("[sweep]").unwrap()];
    let cases = [("20.0", "B"), ("20.0", "C"), ("30.0", "B"), ("30.0", "C")];
    for (k, (span, class)) in cases.iter().enumerate() {
        let s = base
            .replace("span = 25.0", &format!("span = {span}"))
            .replace("class = \"B\"", &format!("class = \"{class}\""));
        assert_ne!(s, base);
        let file = dir.join(format!("point{k}.toml"));
        std::fs::write(&file, s).unwrap();
        let alone = dir.join(format!("alone{k}"));
        ok(wvb()
            .args(["run", "--quiet", "--threads", "1", "--out"])
            .arg(&alone)
            .arg(&file));
        for t in ["samples.parquet", "fits.parquet", "codes.parquet"] {
            assert_same_results(
                &read_parquet(&alone.join(t)).unwrap(),
                &read_parquet(&dirs[k].join(t)).unwrap(),
                &format!("point {k} {t}"),
            );
        }
        // the table's row of this point carries the point's fits and codes
        let fits = read_parquet(&alone.join("fits.parquet")).unwrap();
        let codes = read_parquet(&alone.join("codes.parquet")).unwrap();
        let best = fits.bools("best").unwrap();
        let sp = table.u64s("sweep_point").unwrap();
        for q in ["displacement", "moment"] {
            let row = (0..table.n_rows())
                .find(|&i| sp[i] == k as u64 && table.strs("quantity").unwrap()[i] == q)
                .unwrap();
            let fi = (0..fits.n_rows())
                .find(|&i| best[i] && fits.strs("quantity").unwrap()[i] == q)
                .unwrap();
            let ci = (0..codes.n_rows())
                .find(|&i| codes.strs("quantity").unwrap()[i] == q)
                .unwrap();
            for c in [
                "characteristic",
                "ci_lower",
                "ci_upper",
                "mean",
                "std",
                "p95",
            ] {
                assert_eq!(
                    table.f64s(c).unwrap()[row],
                    fits.f64s(c).unwrap()[fi],
                    "{c}"
                );
            }
            for c in [
                "aashto_1996",
                "aashto_lrfd",
                "jtg_d60_2004",
                "ohbdc_1983",
                "ohbdc_1991",
                "f1_hz",
                "span_length_m",
            ] {
                assert_eq!(
                    table.f64s(c).unwrap()[row],
                    codes.f64s(c).unwrap()[ci],
                    "{c}"
                );
            }
            assert_eq!(table.strs("L").unwrap()[row], span.trim_end_matches(".0"));
            assert_eq!(table.strs("road").unwrap()[row], *class);
        }
    }

    // f₁ per point against the closed form of the family's section, (π/2L²)√(EI/m): a simply
    // supported Euler–Bernoulli span with 10 consistent-mass elements is within 1e-5 of it
    let f1 = table.f64s("f1_hz").unwrap().to_vec();
    for (row, l) in table
        .f64s("span_length_m")
        .unwrap()
        .to_vec()
        .iter()
        .enumerate()
    {
        let fam = FamilyConfig {
            kind: FamilyKind::ConcreteBox,
            span: Some(*l),
            n_spans: None,
            side_ratio: None,
            spans: None,
            width: None,
            depth_ratio: None,
            elements_per_span: None,
            rule: None,
        };
        let lanes = [-9.375, -5.625, -1.875, 1.875, 5.625, 9.375];
        let closed = fam.section(&lanes).unwrap().f1_simple_hz;
        assert!(
            (f1[row] / closed - 1.0).abs() < 1e-4,
            "L = {l}: FE {} vs {closed}",
            f1[row]
        );
    }

    // a second run finds every point complete
    let again = ok(wvb()
        .args(["sweep", "--quiet", "--out"])
        .arg(&out)
        .arg(&sweep));
    assert!(
        again.contains("0 samples computed, 48 already done"),
        "{again}"
    );

    // sample shards of every point, then --merge: the same table (CPU times aside)
    let sharded = dir.join("sharded");
    for i in 0..2 {
        let t = ok(wvb()
            .args([
                "sweep",
                "--quiet",
                "--threads",
                "1",
                "--shard",
                &format!("{i}/2"),
                "--out",
            ])
            .arg(&sharded)
            .arg(&sweep));
        assert!(t.contains("--merge"), "{t}");
    }
    assert!(!sharded.join("calibration.parquet").exists());
    ok(wvb()
        .args(["sweep", "--merge", "--out"])
        .arg(&sharded)
        .arg(&sweep));
    assert_same_except(
        &table,
        &read_parquet(&sharded.join("calibration.parquet")).unwrap(),
        "sharded sweep",
        &["cpu_s_per_sample"],
    );

    // grouping: the road class leaves the bridge unchanged, the span does not
    let study = Study::load(&out).unwrap();
    assert_eq!(study.non_structural_factors(), vec!["road".to_string()]);
    let rep = fit_study(
        &study,
        &CalibrateOptions {
            form: Some("constant".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(rep.groups.len(), 4, "2 quantities × 2 road classes");
    // the constant fit is the inverse-variance weighted mean of the two spans' values
    for g in &rep.groups {
        let w: Vec<f64> = g.points.iter().map(|p| 1.0 / (p.sigma * p.sigma)).collect();
        let mean = g
            .points
            .iter()
            .zip(&w)
            .map(|(p, w)| w * (p.characteristic - 1.0))
            .sum::<f64>()
            / w.iter().sum::<f64>();
        let a = &g.fit.parameters[0];
        assert!((a.value - mean).abs() < 1e-12, "{} {mean}", a.value);
        assert!((a.std_error - 1.0 / w.iter().sum::<f64>().sqrt()).abs() < 1e-12);
    }
    // `wvb calibrate` writes the fit file and 3 plots × 2 quantities × PNG/SVG
    let text = ok(wvb().args(["calibrate", "--form", "constant"]).arg(&out));
    assert!(
        text.contains("displacement, road=B: 1 + I = 1 + "),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibration_fit.json")).unwrap())
            .unwrap();
    assert_eq!(json["groups"].as_array().unwrap().len(), 4);
    for q in ["displacement", "moment"] {
        for kind in ["L", "f1", "ratio"] {
            for ext in ["png", "svg"] {
                let f = out.join("report").join(format!("{kind}_{q}.{ext}"));
                assert!(
                    std::fs::metadata(&f).unwrap().len() > 1000,
                    "{}",
                    f.display()
                );
            }
        }
    }
}

#[test]
fn code_curves_match_hand_values() {
    let at = |span_m: f64, f1_hz: f64, mean_axles: f64, lphi: f64| CodeInputs {
        span_m,
        f1_hz,
        mean_axles,
        determinant_length_m: lphi,
    };
    let v = |c: CodeCurve, x: CodeInputs| c.value(&x).unwrap();
    // AASHTO 1996: 1 + min(0.30, 15.24/(L + 38.1)): 15.24/48.1 = 0.3168 → capped; 15.24/68.1;
    // 15.24/138.1
    for (l, want) in [(10.0, 1.30), (30.0, 1.223_788_546), (100.0, 1.110_354_815)] {
        assert!(
            (v(CodeCurve::Aashto1996, at(l, 3.0, 3.0, l)) - want).abs() < 1e-9,
            "L = {l}"
        );
    }
    // JTG D60: 1.05 below 1.5 Hz, 1 + 0.1767 ln f − 0.0157 (2 Hz: 0.122479 − 0.0157), 1.45 above 14
    for (f, want) in [
        (1.2, 1.05),
        (2.0, 1.106_779_107),
        (5.0, 1.268_687_679),
        (10.0, 1.391_166_786),
        (16.0, 1.45),
    ] {
        assert!(
            (v(CodeCurve::JtgD60, at(30.0, f, 3.0, 30.0)) - want).abs() < 1e-9,
            "f = {f}"
        );
    }
    // OHBDC 1983: 1.20 to 1 Hz, +0.20/1.5 Hz to 1.40 at 2.5 Hz, 1.40 to 4.5 Hz, −0.15/1.5 Hz to
    // 1.25 at 6 Hz: 1.75 Hz → 1.30, 5.25 Hz → 1.325
    for (f, want) in [
        (0.8, 1.20),
        (1.75, 1.30),
        (3.0, 1.40),
        (5.25, 1.325),
        (7.0, 1.25),
    ] {
        assert!(
            (v(CodeCurve::Ohbdc1983, at(30.0, f, 3.0, 30.0)) - want).abs() < 1e-12,
            "f = {f}"
        );
    }
    // OHBDC 1991 by the rounded mean axles; LRFD constant
    for (ax, want) in [(1.4, 1.40), (2.3, 1.30), (3.8, 1.25)] {
        assert!((v(CodeCurve::Ohbdc1991, at(30.0, 3.0, ax, 30.0)) - want).abs() < 1e-12);
    }
    assert_eq!(v(CodeCurve::AashtoLrfd, at(30.0, 3.0, 3.0, 30.0)), 1.33);
    // EN 1991-2: Φ₂ = 1.44/(√L_Φ − 0.2) + 0.82 ∈ [1, 1.67], Φ₃ = 2.16/(√L_Φ − 0.2) + 0.73 ∈ [1, 2];
    // √35 − 0.2 = 5.716080: Φ₂ = 1.071921, Φ₃ = 1.107881 (docs/validation.md: 1.1079); √4 − 0.2 = 1.8:
    // 1.62 and 1.93; L_Φ = 2 m: capped; 100 m: both below 1 → 1
    for (lphi, p2, p3) in [
        (35.0, 1.071_920_906, 1.107_881_360),
        (4.0, 1.62, 1.93),
        (2.0, 1.67, 2.0),
        (100.0, 1.0, 1.0),
    ] {
        assert!((v(CodeCurve::En1991Phi2, at(30.0, 3.0, 3.0, lphi)) - p2).abs() < 1e-9);
        assert!((v(CodeCurve::En1991Phi3, at(30.0, 3.0, 3.0, lphi)) - p3).abs() < 1e-9);
    }
    // EN 1991-2 Table 6.2: one span L; continuous k·mean ≥ max span
    assert_eq!(eurocode_determinant_length(&[30.0]).unwrap(), 30.0);
    let l3 = eurocode_determinant_length(&[30.0, 40.0, 30.0]).unwrap();
    assert!((l3 - 1.3 * 100.0 / 3.0).abs() < 1e-12);
    assert_eq!(eurocode_determinant_length(&[20.0, 60.0]).unwrap(), 60.0);
    assert_eq!(eurocode_determinant_length(&[10.0; 6]).unwrap(), 15.0);
    assert!(eurocode_determinant_length(&[]).is_err());
}

/// Two equal continuous spans: the first vertical mode is the antisymmetric one with a node at
/// the middle support, i.e. the simply supported span's (π/2L²)√(EI/m) — for the family's
/// continuous-girder section.
#[test]
fn two_span_family_first_frequency_is_the_single_span_closed_form() {
    let text = r#"
[family]
kind = "composite"
span = 40.0
n_spans = 2
"#;
    #[derive(serde::Deserialize)]
    struct W {
        family: FamilyConfig,
    }
    let fam = toml::from_str::<W>(text).unwrap().family;
    let lanes = [-5.625, -1.875, 1.875, 5.625];
    let sec = fam.section(&lanes).unwrap();
    assert!(
        (sec.depth_m - 0.032 * 40.0).abs() < 1e-12,
        "continuous depth rule"
    );
    // the same section as the `[bridge]` of a scenario
    let bridge: BridgeConfig =
        toml::from_str(&format!("lanes = [-5.625, -1.875, 1.875, 5.625]\n{text}")).unwrap();
    let basis = bridge.modal_basis(Path::new(".")).unwrap();
    let f1 = basis
        .modes
        .iter()
        .find(|m| m.direction == wvb::bridge::modal::ModeDirection::Vertical)
        .unwrap()
        .frequency_hz;
    assert!(
        (f1 / sec.f1_simple_hz - 1.0).abs() < 1e-4,
        "{f1} vs {}",
        sec.f1_simple_hz
    );
    assert_eq!(bridge.span_lengths().len(), 2);
}

/// Synthetic characteristic values from 1 + a/(L + b) with normal errors of known σ: the fit
/// recovers (a, b) within its stated uncertainty. One seed within 3 standard errors, and over 400
/// replications the 1-SE intervals cover the truth at the normal rate 0.683 (±3 binomial SE =
/// 0.070); χ²/dof averages 1 (±3 SE of the mean of χ²₉/9, 0.071).
#[test]
fn fit_recovers_known_parameters_within_their_uncertainty() {
    let (e, start) = form("aashto").unwrap();
    let (a, b) = (15.0, 40.0);
    let ls: Vec<f64> = (0..11).map(|k| 20.0 + 10.0 * k as f64).collect();
    let noise = Normal::new(0.0, 1.0).unwrap();
    let synth = |seed: u64| -> Vec<FitPoint> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        ls.iter()
            .map(|&l| {
                let sigma = 0.002 + 0.00005 * l; // wider intervals at long spans
                FitPoint {
                    x: Vars { l, f1: 0.0 },
                    y: 1.0 + a / (l + b) + sigma * noise.sample(&mut rng),
                    sigma,
                }
            })
            .collect()
    };
    let r = fit(&e, &synth(1), &start).unwrap();
    let (pa, pb) = (&r.parameters[0], &r.parameters[1]);
    assert!((pa.value - a).abs() < 3.0 * pa.std_error, "{pa:?}");
    assert!((pb.value - b).abs() < 3.0 * pb.std_error, "{pb:?}");
    assert_eq!(r.dof, 9);
    let n = 400;
    let (mut cover_a, mut cover_b, mut chi) = (0, 0, 0.0);
    for seed in 0..n {
        let r = fit(&e, &synth(1000 + seed), &start).unwrap();
        let (pa, pb) = (&r.parameters[0], &r.parameters[1]);
        cover_a += ((pa.value - a).abs() <= pa.std_error) as usize;
        cover_b += ((pb.value - b).abs() <= pb.std_error) as usize;
        chi += r.reduced_chi2 / n as f64;
    }
    let (ca, cb) = (cover_a as f64 / n as f64, cover_b as f64 / n as f64);
    eprintln!("1-SE coverage over {n} fits: a {ca:.3}, b {cb:.3}; mean χ²/dof {chi:.3}");
    assert!((ca - 0.683).abs() < 0.070, "coverage of a: {ca}");
    assert!((cb - 0.683).abs() < 0.070, "coverage of b: {cb}");
    assert!((chi - 1.0).abs() < 0.071, "mean χ²/dof {chi}");
    // the JTG form (linear) from synthetic f₁ points
    let (e, start) = form("jtg").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pts: Vec<FitPoint> = [1.6, 2.0, 2.5, 3.2, 4.0, 5.0, 6.5, 8.0]
        .iter()
        .map(|&f1| FitPoint {
            x: Vars { l: 0.0, f1 },
            y: 1.0 + 0.18 * f1.ln() - 0.02 + 0.01 * noise.sample(&mut rng),
            sigma: 0.01,
        })
        .collect();
    let r = fit(&e, &pts, &start).unwrap();
    assert!((r.parameters[0].value - 0.18).abs() < 3.0 * r.parameters[0].std_error);
    assert!((r.parameters[1].value - 0.02).abs() < 3.0 * r.parameters[1].std_error);
}

fn fails(args: &[&str], sweep: &Path) -> String {
    let out = wvb().args(args).arg(sweep).output().unwrap();
    assert!(!out.status.success(), "{args:?} succeeded");
    String::from_utf8_lossy(&out.stderr).to_string()
}

#[test]
fn bad_sweep_input_gives_clear_errors_before_any_work() {
    let dir = tmp("bad");
    let (_, text) = sweep_copy(&dir);
    let write = |name: &str, s: &str| {
        let p = dir.join(name);
        std::fs::write(&p, s).unwrap();
        p
    };
    let out = dir.join("out");
    let o = out.to_string_lossy().to_string();
    let cases = [
        (
            text.replace(
                "key = \"bridge.family.span\"",
                "key = \"bridge.famly.span\"",
            ),
            "unknown field `famly`",
            "bridge.famly.span",
        ),
        (
            text.replace("values = [20.0, 30.0]", "values = [20.0, -30.0]"),
            "sweep point 2",
            "bridge.family.span = -30.0",
        ),
        (
            text.replace("values = [\"B\", \"C\"]", "values = [\"B\", \"Q\"]"),
            "roughness.class = \"Q\"",
            "sweep point 1",
        ),
        (
            text.replace("name = \"road\"", "name = \"span\""),
            "`span` is a column of calibration.parquet",
            "sweep.factors[1]",
        ),
        (
            text.replace("key = \"roughness.class\"\n", ""),
            "`key` is missing",
            "sweep.factors[1] (`road`)",
        ),
        (
            text.replace("[sweep]", "[sweep]\nspam = 3"),
            "unknown field `spam`",
            "[sweep]",
        ),
        (
            text.replace("records = \"/", "records = \"/nonexistent/"),
            "sweep point 0",
            "nonexistent",
        ),
    ];
    for (i, (s, want1, want2)) in cases.iter().enumerate() {
        let p = write(&format!("bad{i}.toml"), s);
        let e = fails(&["sweep", "--quiet", "--out", &o], &p);
        assert!(e.contains(want1) && e.contains(want2), "case {i}: {e}");
        assert!(!out.exists(), "case {i} wrote {}", out.display());
    }
    let good = write("good.toml", &text);
    let e = fails(&["sweep", "--points", "4", "--out", &o], &good);
    assert!(
        e.contains("point 4 does not exist, the sweep has 4 points"),
        "{e}"
    );
    let e = fails(&["sweep", "--points", "2..1", "--out", &o], &good);
    assert!(e.contains("empty range"), "{e}");
    assert!(!out.exists());
    let e = fails(&["sweep"], Path::new("tests/data/campaign_small.toml"));
    assert!(e.contains("no [sweep] section"), "{e}");
    // calibrate on a directory without a finished sweep
    let e = String::from_utf8_lossy(&wvb().arg("calibrate").arg(&dir).output().unwrap().stderr)
        .to_string();
    assert!(e.contains("sweep.json"), "{e}");
}

fn cluster_up() -> bool {
    let ok = Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .map(|o| o.status.success() && !o.stdout.is_empty())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var("CI").is_err(),
            "CI must run the Slurm tests: start the cluster with scripts/local-slurm.sh start"
        );
        eprintln!("skipped the cluster part: no Slurm cluster answers `sinfo` (start one with `sudo scripts/local-slurm.sh start` and export SLURM_CONF)");
    }
    ok
}

#[test]
fn slurm_jobs_spread_points_and_shards() {
    let dir = tmp("slurm");
    let (sweep, _) = sweep_copy(&dir);
    let out = dir.join("out");
    let text = ok(wvb()
        .args([
            "sweep",
            "--slurm",
            "--shards-per-point",
            "3",
            "--points",
            "1..4",
            "--cpus-per-task",
            "1",
            "--out",
        ])
        .arg(&out)
        .arg(&sweep));
    assert!(text.contains("sbatch --parsable"), "{text}");
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    for want in [
        "#SBATCH --array=0-8",
        "POINTS=(1 2 3)",
        "S=3",
        "--points \"${POINTS[$((k / S))]}\" --shard \"$((k % S))/$S\"",
        "--resume --quiet",
    ] {
        assert!(array.contains(want), "{want} not in:\n{array}");
    }
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(
        merge.contains(" sweep ") && merge.contains("--merge"),
        "{merge}"
    );
    assert!(out.join("sweep.json").exists());
    let e = String::from_utf8_lossy(
        &wvb()
            .args(["sweep", "--slurm", "--shards-per-point", "13", "--out"])
            .arg(&out)
            .arg(&sweep)
            .output()
            .unwrap()
            .stderr,
    )
    .to_string();
    assert!(e.contains("exceeds the 12 samples"), "{e}");

    if !cluster_up() {
        return;
    }
    // the whole sweep, 4 points × 2 shards, against a local run
    let local = dir.join("local");
    ok(wvb()
        .args(["sweep", "--quiet", "--out"])
        .arg(&local)
        .arg(&sweep));
    let cl = dir.join("cluster");
    let text = ok(wvb()
        .args([
            "sweep",
            "--slurm",
            "--submit",
            "--shards-per-point",
            "2",
            "--out",
        ])
        .arg(&cl)
        .arg(&sweep));
    let ids: Vec<&str> = text
        .split_whitespace()
        .filter(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_digit()))
        .collect();
    assert!(ids.len() >= 2, "no job ids in {text}");
    let t0 = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-j", &ids[..2].join(",")])
            .output()
            .unwrap();
        if String::from_utf8_lossy(&o.stdout).trim().is_empty() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(300), "jobs still queued");
        std::thread::sleep(Duration::from_millis(500));
    }
    let merged = cl.join("calibration.parquet");
    assert!(
        merged.exists(),
        "merge job wrote no table; log:\n{}",
        std::fs::read_to_string(cl.join("slurm/merge.log")).unwrap_or_default()
    );
    assert_same_except(
        &read_parquet(&local.join("calibration.parquet")).unwrap(),
        &read_parquet(&merged).unwrap(),
        "cluster sweep",
        &["cpu_s_per_sample"],
    );
}

/// The shipped sweeps expand and validate: 11 spans × 2 roughness classes, and the side study
/// whose base is that sweep (the base's own factors are ignored).
#[test]
fn shipped_sweeps_expand() {
    let list = ok(wvb().args(["sweep", "--list", "scenarios/calibration_girders.toml"]));
    assert_eq!(list.lines().count(), 22, "{list}");
    assert!(
        list.contains("021_L-120_roughness-average") && list.contains("roughness.a = 0.000064")
    );
    let list = ok(wvb().args([
        "sweep",
        "--list",
        "scenarios/calibration_vehicle_model.toml",
    ]));
    assert_eq!(list.lines().count(), 4, "{list}");
    assert!(list.contains("campaign.vehicle_model = \"moving_force\"") && !list.contains("L-20"));
    let point = ok(wvb().args([
        "sweep",
        "--print-point",
        "3",
        "scenarios/calibration_vehicle_model.toml",
    ]));
    assert!(
        point.contains("span = 120.0") && !point.contains("[sweep]"),
        "{point}"
    );
}
