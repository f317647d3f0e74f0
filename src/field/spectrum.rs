//! One-sided power spectral densities of road roughness and of atmospheric turbulence, with
//! exact (closed-form) or high-order numerical band integrals.
//!
//! Conventions (see `docs/fields.md`):
//! - Every PSD here is **one-sided** and per **cycle** (per cycle/m for roughness, per Hz for
//!   wind), so that the variance of the process is `σ² = ∫₀^∞ S(n) dn`.
//! - A PSD per radian, `Φ(Ω)` with `Ω = 2πn`, is `Φ(Ω) = S(n)/(2π)`; ISO 8608 tables quote
//!   `G_d(n₀)` per cycle/m, which is what `gd_n0` expects.
//! - `band_power(n1, n2)` is `∫_{n1}^{n2} S(n) dn`, the variance carried by the band.

/// Von Kármán's constant κ (–).
pub const KARMAN: f64 = 0.4;

/// ISO 8608 reference wavenumber n₀ (cycle/m).
pub const ISO_N0: f64 = 0.1;

/// Dodds–Robson discontinuity wavenumber n₀' = 1/(2π) cycle/m.
pub const DODDS_ROBSON_N0: f64 = 1.0 / (2.0 * std::f64::consts::PI);

/// Geometric-mean `G_d(n₀)` of ISO 8608 class `class` (A–H, case-insensitive), m³
/// (= m²/(cycle/m)). `None` for an unknown class.
pub fn iso8608_gd_n0(class: &str) -> Option<f64> {
    let c = class.trim().to_ascii_uppercase();
    let idx = ["A", "B", "C", "D", "E", "F", "G", "H"]
        .iter()
        .position(|&k| k == c)?;
    Some(16e-6 * 4f64.powi(idx as i32))
}

/// A road-roughness displacement PSD made of power-law pieces `S(n) = a·(n/n_ref)^(−w)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpectrum {
    /// Amplitude at the reference wavenumber (m³ = m²/(cycle/m)).
    pub a: f64,
    /// Reference wavenumber where the two pieces meet (cycle/m).
    pub n_ref: f64,
    /// Exponent (waviness) below `n_ref` (–).
    pub w_low: f64,
    /// Exponent (waviness) above `n_ref` (–).
    pub w_high: f64,
}

impl RoadSpectrum {
    /// ISO 8608: `G_d(n) = G_d(n₀)·(n/n₀)^(−2)`, n₀ = 0.1 cycle/m.
    pub fn iso8608(gd_n0: f64) -> Self {
        Self {
            a: gd_n0,
            n_ref: ISO_N0,
            w_low: 2.0,
            w_high: 2.0,
        }
    }

    /// Dodds & Robson: `S(n) = A·(n/n₀')^(−w₁)` for n ≤ n₀', `A·(n/n₀')^(−w₂)` above,
    /// n₀' = 1/(2π) cycle/m, A in m³/cycle.
    pub fn dodds_robson(a: f64, w1: f64, w2: f64) -> Self {
        Self {
            a,
            n_ref: DODDS_ROBSON_N0,
            w_low: w1,
            w_high: w2,
        }
    }

    /// One-sided PSD S(n), m³ (m² per cycle/m), n in cycle/m.
    pub fn psd(&self, n: f64) -> f64 {
        if n <= 0.0 {
            return 0.0;
        }
        let w = if n <= self.n_ref {
            self.w_low
        } else {
            self.w_high
        };
        self.a * (n / self.n_ref).powf(-w)
    }

    /// Exact `∫_{n1}^{n2} S(n) dn` (m²), 0 < n1 ≤ n2.
    pub fn band_power(&self, n1: f64, n2: f64) -> f64 {
        if n2 <= n1 || n2 <= 0.0 {
            return 0.0;
        }
        let n1 = n1.max(f64::MIN_POSITIVE);
        let piece = |lo: f64, hi: f64, w: f64| -> f64 {
            if hi <= lo {
                return 0.0;
            }
            let (u1, u2) = (lo / self.n_ref, hi / self.n_ref);
            if (w - 1.0).abs() < 1e-12 {
                self.a * self.n_ref * (u2 / u1).ln()
            } else {
                self.a * self.n_ref * (u2.powf(1.0 - w) - u1.powf(1.0 - w)) / (1.0 - w)
            }
        };
        piece(n1, n2.min(self.n_ref), self.w_low) + piece(n1.max(self.n_ref), n2, self.w_high)
    }
}

/// The turbulence spectrum models of docs/validation.md §2.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TurbulenceModel {
    /// Kaimal (Simiu–Scanlan form), along-wind: `n S/u*² = 200 f/(1 + 50 f)^(5/3)`, σ² = 6 u*².
    Kaimal,
    /// Panofsky–McCormick, vertical: `n S/u*² = 6 f/(1 + 4 f)²`, σ² = 1.5 u*².
    PanofskyMcCormick,
    /// Lumley–Panofsky, vertical: `n S/u*² = 3.36 f/(1 + 10 f^(5/3))`, σ² ≈ 1.673 u*².
    LumleyPanofsky,
    /// von Kármán, along-wind: `n S/σ² = 4 f_L/(1 + 70.8 f_L²)^(5/6)`, f_L = n L/U.
    VonKarmanU,
    /// von Kármán, vertical: `n S/σ² = 4 f_L(1 + 755.2 f_L²)/(1 + 283.2 f_L²)^(11/6)`.
    VonKarmanW,
}

/// A turbulence PSD at one point: model plus the local scales.
///
/// `f = n z/U` is the Monin coordinate of the surface-layer models; `f_L = n L/U` that of von
/// Kármán. The PSD is in (m/s)² per Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurbulenceSpectrum {
    pub model: TurbulenceModel,
    /// Friction velocity u* (m/s) (surface-layer models).
    pub u_star: f64,
    /// Height z of the point (m).
    pub z: f64,
    /// Mean speed U at the point (m/s).
    pub mean: f64,
    /// Variance σ² (m²/s²) (von Kármán models).
    pub variance: f64,
    /// Integral length scale L (m) (von Kármán models).
    pub length: f64,
}

impl TurbulenceSpectrum {
    /// One-sided PSD S(n), (m/s)²/Hz, n in Hz.
    pub fn psd(&self, n: f64) -> f64 {
        if n <= 0.0 {
            return 0.0;
        }
        let us2 = self.u_star * self.u_star;
        let f = n * self.z / self.mean;
        let fl = n * self.length / self.mean;
        let n_s = match self.model {
            TurbulenceModel::Kaimal => us2 * 200.0 * f / (1.0 + 50.0 * f).powf(5.0 / 3.0),
            TurbulenceModel::PanofskyMcCormick => us2 * 6.0 * f / ((1.0 + 4.0 * f).powi(2)),
            TurbulenceModel::LumleyPanofsky => us2 * 3.36 * f / (1.0 + 10.0 * f.powf(5.0 / 3.0)),
            TurbulenceModel::VonKarmanU => {
                self.variance * 4.0 * fl / (1.0 + 70.8 * fl * fl).powf(5.0 / 6.0)
            }
            TurbulenceModel::VonKarmanW => {
                self.variance * 4.0 * fl * (1.0 + 755.2 * fl * fl)
                    / (1.0 + 283.2 * fl * fl).powf(11.0 / 6.0)
            }
        };
        n_s / n
    }

    /// `∫_{n1}^{n2} S(n) dn` in (m/s)²: closed form for Kaimal and Panofsky–McCormick,
    /// composite Gauss–Legendre (relative error < 1e-10) otherwise.
    pub fn band_power(&self, n1: f64, n2: f64) -> f64 {
        if n2 <= n1 {
            return 0.0;
        }
        let us2 = self.u_star * self.u_star;
        let c = self.z / self.mean;
        match self.model {
            TurbulenceModel::Kaimal => {
                let g = |n: f64| (1.0 + 50.0 * c * n).powf(-2.0 / 3.0);
                6.0 * us2 * (g(n1) - g(n2))
            }
            TurbulenceModel::PanofskyMcCormick => {
                let g = |n: f64| 1.0 / (1.0 + 4.0 * c * n);
                1.5 * us2 * (g(n1) - g(n2))
            }
            _ => integrate(|n| self.psd(n), n1, n2),
        }
    }
}

/// Ratio σ²/u*² of a surface-layer model integrated over all frequencies (–): 6 for Kaimal,
/// 1.5 for Panofsky–McCormick, 3.36·10^(−3/5)·(3π/5)/sin(3π/5) ≈ 1.6730 for Lumley–Panofsky.
pub fn variance_ratio(model: TurbulenceModel) -> f64 {
    match model {
        TurbulenceModel::Kaimal | TurbulenceModel::VonKarmanU => 6.0,
        TurbulenceModel::PanofskyMcCormick | TurbulenceModel::VonKarmanW => 1.5,
        TurbulenceModel::LumleyPanofsky => {
            let p = 3.0 * std::f64::consts::PI / 5.0;
            3.36 * 10f64.powf(-0.6) * p / p.sin()
        }
    }
}

/// 8-point Gauss–Legendre nodes and weights on [−1, 1].
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// `∫_a^b f(n) dn` for a smooth positive spectrum on 0 < a < b: 8-point Gauss–Legendre on
/// log-spaced panels (64 per decade, at least one). Exact for polynomials of degree 15 on each
/// panel; for the spectra here the relative error is below 1e-12.
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let a = a.max(f64::MIN_POSITIVE);
    let decades = (b / a).log10();
    let panels = ((decades * 64.0).ceil() as usize).max(1);
    let r = (b / a).powf(1.0 / panels as f64);
    let mut lo = a;
    let mut sum = 0.0;
    for p in 0..panels {
        let hi = if p + 1 == panels { b } else { lo * r };
        let (m, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        sum += h * GL8.iter().map(|&(x, w)| w * f(m + h * x)).sum::<f64>();
        lo = hi;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_classes_and_dodds_robson_conversion() {
        assert_eq!(iso8608_gd_n0("B"), Some(64e-6));
        assert_eq!(iso8608_gd_n0("h"), Some(262_144e-6));
        assert_eq!(iso8608_gd_n0("Z"), None);
        // A = 0.3948·G_d(0.1) makes the two w = 2 spectra identical.
        let iso = RoadSpectrum::iso8608(64e-6);
        let dr = RoadSpectrum::dodds_robson(0.3948 * 64e-6, 2.0, 2.0);
        for n in [0.02, 0.1, 1.0, 7.0] {
            assert!((dr.psd(n) / iso.psd(n) - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn road_band_power_is_exact() {
        let s = RoadSpectrum::dodds_robson(16e-6, 2.5, 1.5);
        for (a, b) in [(0.014f64, 60.0f64), (0.2, 0.3), (0.01, 0.15), (0.159, 0.16)] {
            let num = integrate(|n| s.psd(n), a, b.min(s.n_ref))
                + integrate(|n| s.psd(n), a.max(s.n_ref), b);
            let ex = s.band_power(a, b);
            assert!((num / ex - 1.0).abs() < 1e-10, "{a} {b}: {num} vs {ex}");
        }
    }

    #[test]
    fn closed_forms_match_quadrature_and_total_variances() {
        let mk = |model| TurbulenceSpectrum {
            model,
            u_star: 1.3,
            z: 60.0,
            mean: 25.0,
            variance: 2.0,
            length: 120.0,
        };
        for model in [TurbulenceModel::Kaimal, TurbulenceModel::PanofskyMcCormick] {
            let s = mk(model);
            let q = integrate(|n| s.psd(n), 1.0 / 600.0, 5.0);
            assert!((q / s.band_power(1.0 / 600.0, 5.0) - 1.0).abs() < 1e-10);
            let total = integrate(|n| s.psd(n), 1e-9, 1e7);
            let expect = variance_ratio(model) * 1.3 * 1.3;
            assert!((total / expect - 1.0).abs() < 1e-3, "{model:?}");
        }
        let lp = mk(TurbulenceModel::LumleyPanofsky);
        let total = integrate(|n| lp.psd(n), 1e-9, 1e9);
        let expect = variance_ratio(TurbulenceModel::LumleyPanofsky) * 1.69;
        assert!((total / expect - 1.0).abs() < 1e-4);
        for model in [TurbulenceModel::VonKarmanU, TurbulenceModel::VonKarmanW] {
            let s = mk(model);
            let total = integrate(|n| s.psd(n), 1e-9, 1e9);
            assert!((total / 2.0 - 1.0).abs() < 2e-3, "{model:?}: {total}");
        }
    }
}
