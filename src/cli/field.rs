//! `wvb field …` (random-field generators).
//!
//! `wvb field roughness` writes long-format Parquet `path (u32), y_m, x_m, z_m (f64)`, one row
//! per path and sample, path-major; `wvb field wind` writes `point (u32), x_m, t_s, u_mps, w_mps`,
//! point-major. Errors name the flag and the fix.
use std::path::PathBuf;

use anyhow::{bail, Result};
use wvb::field::roughness::{self, CoherenceWavenumber, RoadSpectrumKind, RoughnessConfig};
use wvb::field::wind::{self, USpectrumKind, WSpectrumKind, WindConfig};
use wvb::field::Amplitudes;
use wvb::output::table::{provenance, Column, Table};

#[derive(Debug, clap::Subcommand)]
pub enum FieldCmd {
    /// Road roughness on parallel wheel paths (ISO 8608 class or Dodds–Robson), exact lateral
    /// coherence exp(−ρ t Ω).
    Roughness(RoughnessArgs),
    /// Turbulent wind u, w on a line of deck points (Kaimal/von Kármán u; Panofsky–McCormick,
    /// Lumley–Panofsky or von Kármán w; Davenport coherence).
    Wind(WindArgs),
    /// Track irregularity of a scenario's `[track]` along both rails over its deck (profile,
    /// cross-level, alignment, gauge; FRA or German spectra): `track.parquet`,
    /// `track_psd.parquet` and the PSD plot `track_psd.png`/`.svg` (docs/rail.md).
    Track(TrackArgs),
}

#[derive(Debug, clap::Args)]
pub struct TrackArgs {
    /// Scenario file (TOML) with a `[track]` table.
    scenario: PathBuf,
    /// Output directory (default results/<scenario name>/track).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seed S of the realisation (stream derive(S, TRACK, 0), as `wvb simulate --seed S`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(Debug, clap::Args)]
pub struct RoughnessArgs {
    /// ISO 8608 class A–H (geometric-mean G_d(0.1 cycle/m)); the default spectrum.
    #[arg(long, default_value = "B", conflicts_with_all = ["dodds_robson", "gd_n0"])]
    class: String,
    /// ISO 8608 G_d(n₀) at n₀ = 0.1 cycle/m, m³, instead of a class.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "dodds_robson")]
    gd_n0: Option<f64>,
    /// Dodds–Robson spectrum with coefficient A (m³/cycle) at n₀' = 1/(2π) cycle/m.
    #[arg(long, value_name = "A", allow_negative_numbers = true)]
    dodds_robson: Option<f64>,
    /// Dodds–Robson exponent below n₀'.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    w1: f64,
    /// Dodds–Robson exponent above n₀'.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    w2: f64,
    /// Deck length L (m); the profile covers [−approach, L].
    #[arg(long, allow_negative_numbers = true)]
    length: f64,
    /// Run-in length generated before the deck start (m).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    approach: f64,
    /// Number of parallel wheel paths, centred on y = 0.
    #[arg(long, default_value_t = 2)]
    paths: u32,
    /// Lateral spacing of the paths (m).
    #[arg(long, default_value_t = 1.8, allow_negative_numbers = true)]
    path_spacing: f64,
    /// Sample spacing along X (m).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    dx: f64,
    /// Lower band edge (cycle/m).
    #[arg(long, default_value_t = 0.014, allow_negative_numbers = true)]
    n_min: f64,
    /// Upper band edge (cycle/m); default the Nyquist wavenumber 1/(2·dx).
    #[arg(long, allow_negative_numbers = true)]
    n_max: Option<f64>,
    /// ρ_r of the lateral coherence exp(−ρ_r t Ω).
    #[arg(long, default_value_t = 4.0, allow_negative_numbers = true)]
    rho: f64,
    /// Ω in cycle/m instead of rad/m in the coherence.
    #[arg(long)]
    cyclic_coherence: bool,
    /// Tyre-footprint moving-average length (m), e.g. 0.24.
    #[arg(long, allow_negative_numbers = true)]
    smoothing: Option<f64>,
    /// Classical random-phase coefficients instead of Gaussian ones.
    #[arg(long)]
    random_phase: bool,
    /// Seed of the realisation.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output Parquet file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum SpecU {
    Kaimal,
    VonKarman,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum SpecW {
    PanofskyMccormick,
    LumleyPanofsky,
    VonKarman,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Method {
    /// AR(1) closed form for points on a line (O(N) per frequency).
    Line,
    /// General Cholesky factorisation per frequency (O(N³)); same statistics.
    Cholesky,
}

#[derive(Debug, clap::Args)]
pub struct WindArgs {
    /// Mean wind speed at the deck height (m/s).
    #[arg(long, allow_negative_numbers = true)]
    mean: f64,
    /// Deck height above ground/water (m); the reference height of the mean speed.
    #[arg(long, allow_negative_numbers = true)]
    height: f64,
    /// Number of points along the deck, at x = 0, D, 2D, …
    #[arg(long)]
    points: u32,
    /// Spacing D of the points (m).
    #[arg(long, allow_negative_numbers = true)]
    spacing: f64,
    /// Record duration T (s); round(T/dt) samples.
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    duration: f64,
    /// Time step (s); must satisfy dt ≤ 1/(2·f_max).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    dt: f64,
    /// Roughness length z0 (m); default 0.01 unless --iu is given.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "iu")]
    z0: Option<f64>,
    /// Along-wind turbulence intensity at the deck height, instead of --z0.
    #[arg(long, allow_negative_numbers = true)]
    iu: Option<f64>,
    /// Vertical turbulence intensity at the deck height (σ_w = I_w·U); default from u*.
    #[arg(long, allow_negative_numbers = true)]
    iw: Option<f64>,
    /// Along-wind spectrum.
    #[arg(long, value_enum, default_value = "kaimal")]
    spectrum_u: SpecU,
    /// Vertical spectrum.
    #[arg(long, value_enum, default_value = "panofsky-mccormick")]
    spectrum_w: SpecW,
    /// von Kármán length scale of u (m).
    #[arg(long, default_value_t = 150.0, allow_negative_numbers = true)]
    lu: f64,
    /// von Kármán length scale of w (m).
    #[arg(long, default_value_t = 75.0, allow_negative_numbers = true)]
    lw: f64,
    /// Davenport decay constant of u.
    #[arg(long, default_value_t = 7.0, allow_negative_numbers = true)]
    cu: f64,
    /// Davenport decay constant of w.
    #[arg(long, default_value_t = 6.5, allow_negative_numbers = true)]
    cw: f64,
    /// Power-law exponent of the mean profile.
    #[arg(long, default_value_t = 0.12, allow_negative_numbers = true)]
    alpha: f64,
    /// Lower band edge (Hz); default 1/T.
    #[arg(long, allow_negative_numbers = true)]
    f_min: Option<f64>,
    /// Upper band edge (Hz); default the Nyquist frequency 1/(2·dt).
    #[arg(long, allow_negative_numbers = true)]
    f_max: Option<f64>,
    /// Synthesis algorithm.
    #[arg(long, value_enum, default_value = "line")]
    method: Method,
    /// Classical random-phase coefficients instead of Gaussian ones.
    #[arg(long)]
    random_phase: bool,
    /// Seed of the realisation.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output Parquet file.
    #[arg(long)]
    out: PathBuf,
}

/// The flag that sets a configuration key, as messages write it (`` `--dx` ``).
fn flag(map: &[(&str, &str)], key: &'static str) -> String {
    let f = map.iter().find(|(k, _)| *k == key).map_or(key, |(_, f)| *f);
    format!("`{f}`")
}

const ROUGHNESS_FLAGS: &[(&str, &str)] = &[
    ("class", "--class"),
    ("gd_n0", "--gd-n0"),
    ("a", "--dodds-robson"),
    ("w1", "--w1"),
    ("w2", "--w2"),
    ("n_min", "--n-min"),
    ("n_max", "--n-max"),
    ("dx", "--dx"),
    ("coherence_rho", "--rho"),
    ("smoothing_m", "--smoothing"),
    ("approach_m", "--approach"),
];

const WIND_FLAGS: &[(&str, &str)] = &[
    ("mean_speed_mps", "--mean"),
    ("reference_height_m", "--height"),
    ("z0_m", "--z0"),
    ("turbulence_intensity_u", "--iu"),
    ("turbulence_intensity_w", "--iw"),
    ("length_scale_u_m", "--lu"),
    ("length_scale_w_m", "--lw"),
    ("coherence_cu", "--cu"),
    ("coherence_cw", "--cw"),
    ("profile_exponent", "--alpha"),
    ("f_min_hz", "--f-min"),
    ("f_max_hz", "--f-max"),
    ("dt_s", "--dt"),
    ("duration_s", "--duration"),
];

pub fn run(cmd: FieldCmd) -> Result<()> {
    match cmd {
        FieldCmd::Roughness(a) => run_roughness(a),
        FieldCmd::Wind(a) => run_wind(a),
        FieldCmd::Track(a) => run_track(a),
    }
}

fn amplitudes(random_phase: bool) -> Amplitudes {
    if random_phase {
        Amplitudes::RandomPhase
    } else {
        Amplitudes::Gaussian
    }
}

fn run_roughness(a: RoughnessArgs) -> Result<()> {
    if !(a.length.is_finite() && a.length > 0.0) {
        bail!(
            "`--length` = {} must be positive (deck length, m)",
            a.length
        );
    }
    if a.paths == 0 || a.paths > 10_000 {
        bail!("`--paths` = {} must be between 1 and 10000", a.paths);
    }
    if a.paths > 1 && !(a.path_spacing.is_finite() && a.path_spacing > 0.0) {
        bail!(
            "`--path-spacing` = {} must be positive (lateral distance between paths, m)",
            a.path_spacing
        );
    }
    let cfg = RoughnessConfig {
        spectrum: if a.dodds_robson.is_some() {
            RoadSpectrumKind::DoddsRobson
        } else {
            RoadSpectrumKind::Iso8608
        },
        class: a.class.clone(),
        gd_n0: a.gd_n0,
        a: a.dodds_robson,
        w1: a.w1,
        w2: a.w2,
        n_min: a.n_min,
        n_max: a.n_max,
        dx: a.dx,
        coherence_rho: a.rho,
        coherence_wavenumber: if a.cyclic_coherence {
            CoherenceWavenumber::Cyclic
        } else {
            CoherenceWavenumber::Angular
        },
        smoothing_m: a.smoothing,
        approach_m: a.approach,
        amplitudes: amplitudes(a.random_phase),
    };
    let names = |k: &'static str| flag(ROUGHNESS_FLAGS, k);
    cfg.validate_named(&names)?;
    cfg.check_paths(&names, a.length, a.paths as usize)?;
    let k = a.paths as usize;
    let y: Vec<f64> = (0..k)
        .map(|i| (i as f64 - 0.5 * (k as f64 - 1.0)) * a.path_spacing)
        .collect();
    let profile = roughness::generate(&cfg, 0.0, a.length, &y, a.seed)?;
    let n = profile.z[0].len();
    let mut path = Vec::with_capacity(k * n);
    let mut ys = Vec::with_capacity(k * n);
    let mut xs = Vec::with_capacity(k * n);
    let mut zs = Vec::with_capacity(k * n);
    for (p, zp) in profile.z.iter().enumerate() {
        for (i, &z) in zp.iter().enumerate() {
            path.push(p as u32);
            ys.push(profile.y[p]);
            xs.push(profile.x0 + i as f64 * profile.dx);
            zs.push(z);
        }
    }
    let mut table = Table::new()
        .with("path", Column::U32(path))
        .with("y_m", Column::F64(ys))
        .with("x_m", Column::F64(xs))
        .with("z_m", Column::F64(zs));
    table.metadata = provenance(&[("wvb_seed", a.seed.to_string())]);
    table.write_parquet(&a.out)?;
    eprintln!(
        "wrote {} paths × {n} samples to {} (band {}–{} cycle/m, target σ_z = {:.4} mm before \
         smoothing)",
        k,
        a.out.display(),
        cfg.n_min,
        cfg.n_max(),
        cfg.band_variance()?.sqrt() * 1e3
    );
    Ok(())
}

fn run_wind(a: WindArgs) -> Result<()> {
    if a.points == 0 || a.points > 1_000_000 {
        bail!("`--points` = {} must be between 1 and 1e6", a.points);
    }
    if !(a.spacing.is_finite() && a.spacing > 0.0) {
        bail!(
            "`--spacing` = {} must be positive (distance between deck points, m)",
            a.spacing
        );
    }
    let cfg = WindConfig {
        mean_speed_mps: a.mean,
        reference_height_m: a.height,
        z0_m: a.z0,
        turbulence_intensity_u: a.iu,
        turbulence_intensity_w: a.iw,
        spectrum_u: match a.spectrum_u {
            SpecU::Kaimal => USpectrumKind::Kaimal,
            SpecU::VonKarman => USpectrumKind::VonKarman,
        },
        spectrum_w: match a.spectrum_w {
            SpecW::PanofskyMccormick => WSpectrumKind::PanofskyMcCormick,
            SpecW::LumleyPanofsky => WSpectrumKind::LumleyPanofsky,
            SpecW::VonKarman => WSpectrumKind::VonKarman,
        },
        length_scale_u_m: a.lu,
        length_scale_w_m: a.lw,
        coherence_cu: a.cu,
        coherence_cw: a.cw,
        profile_exponent: a.alpha,
        f_min_hz: a.f_min,
        f_max_hz: a.f_max,
        dt_s: a.dt,
        duration_s: a.duration,
        amplitudes: amplitudes(a.random_phase),
    };
    let names = |k: &'static str| flag(WIND_FLAGS, k);
    cfg.validate_named(&names)?;
    cfg.check_points(&names, a.points as usize)?;
    let x: Vec<f64> = (0..a.points).map(|i| i as f64 * a.spacing).collect();
    let (n_t, dt, u, w) = match a.method {
        Method::Line => {
            let f = wind::generate_line(&cfg, &x, a.height, a.seed)?;
            (f.n_t, f.dt, f.u, f.w)
        }
        Method::Cholesky => {
            let pts: Vec<[f64; 3]> = x.iter().map(|&xi| [xi, 0.0, a.height]).collect();
            let f = wind::generate_points(&cfg, &pts, a.seed)?;
            (f.n_t, f.dt, f.u, f.w)
        }
    };
    let np = x.len();
    let mut point = Vec::with_capacity(np * n_t);
    let mut xs = Vec::with_capacity(np * n_t);
    let mut ts = Vec::with_capacity(np * n_t);
    for (j, &xj) in x.iter().enumerate() {
        for i in 0..n_t {
            point.push(j as u32);
            xs.push(xj);
            ts.push(i as f64 * dt);
        }
    }
    let mut table = Table::new()
        .with("point", Column::U32(point))
        .with("x_m", Column::F64(xs))
        .with("t_s", Column::F64(ts))
        .with("u_mps", Column::F64(u))
        .with("w_mps", Column::F64(w));
    table.metadata = provenance(&[("wvb_seed", a.seed.to_string())]);
    table.write_parquet(&a.out)?;
    let (vu, vw) = cfg.band_variances_at(a.height);
    let (f0, f1) = cfg.band();
    eprintln!(
        "wrote {np} points × {n_t} steps to {} (band {f0:.5}–{f1} Hz, target σ_u = {:.4} m/s, \
         σ_w = {:.4} m/s)",
        a.out.display(),
        vu.sqrt(),
        vw.sqrt()
    );
    Ok(())
}

fn run_track(a: TrackArgs) -> Result<()> {
    let sc = wvb::scenario::Scenario::load(&a.scenario)?;
    let Some(cfg) = &sc.track else {
        bail!(
            "{}: the scenario has no [track] table; add one (e.g. `[track]` with `spectrum = \"fra\"`, `class = 6`) to generate its irregularity",
            a.scenario.display()
        );
    };
    let basis = sc.modal_basis()?;
    let plan = sc
        .track_plan(&basis)?
        .ok_or_else(|| anyhow::anyhow!("no [track] plan"))?;
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name).join("track"));
    // the stream `wvb simulate --seed S` runs its trains on
    let seed = wvb::shared::seed::derive(a.seed, wvb::shared::seed::TRACK, 0);
    let files = wvb::output::rail::write_track(&out, cfg, &plan, seed)?;
    let sd = cfg.band_variances()?.map(|v| v.sqrt() * 1e3);
    eprintln!(
        "{} samples at dx = {} m from x = {:.2} m (band {}–{} cycle/m); target σ (mm): profile {:.3}, cross-level {:.3}, alignment {:.3}, gauge {:.3}",
        plan.n_samples(),
        cfg.dx,
        basis.deck.x[0] - cfg.approach_m,
        cfg.n_min,
        cfg.n_max,
        sd[0],
        sd[1],
        sd[2],
        sd[3]
    );
    for f in files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}
