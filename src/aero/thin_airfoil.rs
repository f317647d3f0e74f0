//! Thin-airfoil (flat plate) unsteady aerodynamics: Theodorsen's circulation function C(k),
//! Sears' gust function S(k) and the flat plate's aerodynamic transfer matrix Q(K).
//!
//! Time dependence e^{iωt}; k = bω/U = K/2 with b = B/2 the half chord (docs/wind.md, Reference numbers).
//! - C(k) = H₁⁽²⁾(k) / (H₁⁽²⁾(k) + i H₀⁽²⁾(k)), H_n⁽²⁾ = J_n − i Y_n.
//! - S(k) = [J₀(k) − i J₁(k)] C(k) + i J₁(k) (gust referenced to the mid-chord).
//! - Q(K) in the ½ρU²B normalisation of [`super::derivatives`], rows (L, D, M), columns
//!   (h/B, p/B, α), with F = C(K/2):
//!   Q_Lh = (π/2)K² − 2πiK·F,  Q_Lα = −2πF(1 + iK/4) − iπK/2,
//!   Q_Mh = (iπK/2)F,          Q_Mα = (π/2)F(1 + iK/4) − iπK/8 + πK²/64,
//!   the lateral row and column zero. These are Scanlan's flat-plate derivatives (docs/wind.md,
//!   Reference numbers; doubled for the B normalisation) written without the 1/K factors, so they hold down
//!   to K = 0: Q(0) = [[0, 0, −2π], [0, 0, 0], [0, 0, π/2]] (C_L′ = 2π, C_M′ = π/2).

use rustfft::num_complex::Complex64;

use super::bessel::j0_j1_y0_y1;

/// A 3 × 3 complex matrix, rows (L, D, M) and columns (h/B, p/B, α).
pub type Transfer = [[Complex64; 3]; 3];

/// Theodorsen's function C(k) = F + iG; C(0) = 1.
pub fn theodorsen(k: f64) -> Complex64 {
    if k <= 0.0 {
        return Complex64::new(1.0, 0.0);
    }
    let [j0, j1, y0, y1] = j0_j1_y0_y1(k);
    let h0 = Complex64::new(j0, -y0);
    let h1 = Complex64::new(j1, -y1);
    h1 / (h1 + Complex64::i() * h0)
}

/// Sears' function S(k); S(0) = 1.
pub fn sears(k: f64) -> Complex64 {
    if k <= 0.0 {
        return Complex64::new(1.0, 0.0);
    }
    let [j0, j1, _, _] = j0_j1_y0_y1(k);
    let i = Complex64::i();
    (Complex64::new(j0, 0.0) - i * j1) * theodorsen(k) + i * j1
}

/// The flat plate's transfer matrix Q(K), K = Bω/U ≥ 0 (module doc).
pub fn flat_plate(k_red: f64) -> Transfer {
    let pi = std::f64::consts::PI;
    let c = theodorsen(0.5 * k_red);
    let i = Complex64::i();
    let z = Complex64::new(0.0, 0.0);
    let kk = k_red;
    let one_ik4 = Complex64::new(1.0, 0.25 * kk);
    let q_lh = Complex64::new(0.5 * pi * kk * kk, 0.0) - 2.0 * pi * kk * i * c;
    let q_la = -2.0 * pi * c * one_ik4 - i * (0.5 * pi * kk);
    let q_mh = i * (0.5 * pi * kk) * c;
    let q_ma = 0.5 * pi * c * one_ik4 - i * (pi * kk / 8.0) + pi * kk * kk / 64.0;
    [[q_lh, z, q_la], [z, z, z], [q_mh, z, q_ma]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theodorsen_and_sears_reference_values() {
        // docs/wind.md, Reference numbers: C(0.1) = 0.8319 − 0.1723i, C(0.5) = 0.5979 − 0.1507i,
        // C(1) = 0.5394 − 0.1003i (4 decimals: tolerance half a unit of the last digit).
        for (k, re, im) in [
            (0.1, 0.8319, -0.1723),
            (0.5, 0.5979, -0.1507),
            (1.0, 0.5394, -0.1003),
        ] {
            let c = theodorsen(k);
            assert!(
                (c.re - re).abs() < 5e-5 && (c.im - im).abs() < 5e-5,
                "C({k}) = {c}"
            );
        }
        // docs/wind.md, Reference numbers: |S(0.1)|² = 0.7012.
        assert!((sears(0.1).norm_sqr() - 0.7012).abs() < 5e-5);
        // Limits: C → 1 and S → 1 as k → 0; C → ½ and |S| → 0 as k → ∞.
        assert!((theodorsen(1e-9) - 1.0).norm() < 1e-6);
        assert!((theodorsen(500.0) - 0.5).norm() < 1e-3);
        assert!(sears(500.0).norm() < 0.02);
    }
}
