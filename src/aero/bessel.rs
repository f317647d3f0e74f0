//! Bessel functions of the first and second kind of orders 0 and 1 for real x > 0, as needed by
//! Theodorsen's and Sears' functions.
//!
//! - x < 12: the ascending series (Abramowitz & Stegun 9.1.10–9.1.11):
//!   J₀ = Σ (−t)^k/(k!)², J₁ = (x/2) Σ (−t)^k/(k!(k+1)!), t = x²/4;
//!   Y₀ = (2/π)[(ln(x/2) + γ) J₀ − Σ H_k (−t)^k/(k!)²];
//!   Y₁ = −2/(πx) + (2/π) ln(x/2) J₁ − (x/2π) Σ (ψ(k+1) + ψ(k+2)) (−t)^k/(k!(k+1)!),
//!   with H_k the harmonic numbers and ψ(k+1) = −γ + H_k. The largest term at x = 12 is about
//!   4·10³, so cancellation costs about 4 digits: absolute error ≤ 1e-12.
//! - x ≥ 12: Hankel's asymptotic expansion (A&S 9.2.5–9.2.10) summed up to its smallest term,
//!   which is about e^(−2x) ≤ 4e-11 of the leading one: absolute error ≤ 1e-12.

/// Euler–Mascheroni constant γ.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// Switch between the ascending series and the asymptotic expansion.
const ASYMPTOTIC_FROM: f64 = 12.0;

/// [J₀(x), J₁(x), Y₀(x), Y₁(x)] for x > 0 (absolute error ≤ 1e-12).
pub fn j0_j1_y0_y1(x: f64) -> [f64; 4] {
    debug_assert!(x > 0.0, "Bessel functions of the second kind need x > 0");
    if x < ASYMPTOTIC_FROM {
        series(x)
    } else {
        asymptotic(x)
    }
}

fn series(x: f64) -> [f64; 4] {
    let t = 0.25 * x * x;
    let (mut j0, mut j1, mut s0, mut s1) = (0.0, 0.0, 0.0, 0.0);
    // term0 = (−t)^k/(k!)², term1 = (−t)^k/(k!(k+1)!), hk = H_k
    let (mut term0, mut term1, mut hk) = (1.0f64, 1.0f64, 0.0f64);
    let mut k = 0usize;
    loop {
        let hk1 = hk + 1.0 / (k + 1) as f64;
        j0 += term0;
        j1 += term1;
        s0 -= hk * term0;
        s1 += (hk + hk1 - 2.0 * EULER_GAMMA) * term1;
        k += 1;
        term0 *= -t / (k * k) as f64;
        term1 *= -t / (k * (k + 1)) as f64;
        hk = hk1;
        if k > 2 && term0.abs() < 1e-18 && term1.abs() < 1e-18 {
            break;
        }
    }
    j1 *= 0.5 * x;
    let pi = std::f64::consts::PI;
    let l = (0.5 * x).ln();
    let y0 = (2.0 / pi) * ((l + EULER_GAMMA) * j0 + s0);
    let y1 = -2.0 / (pi * x) + (2.0 / pi) * l * j1 - (0.5 * x / pi) * s1;
    [j0, j1, y0, y1]
}

fn asymptotic(x: f64) -> [f64; 4] {
    let mut out = [0.0; 4];
    for n in 0..2 {
        let mu = (4 * n * n) as f64;
        let (mut p, mut q) = (0.0, 0.0);
        let mut term = 1.0f64;
        let mut k = 0usize;
        loop {
            // term = a_k(n)/x^k with a_k = Π_{j=1..k}(μ − (2j−1)²)/(k! 8^k); P takes the even k
            // with alternating signs, Q the odd ones.
            let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
            if k % 2 == 0 {
                p += sign * term;
            } else {
                q += sign * term;
            }
            let next =
                term * (mu - ((2 * k + 1) * (2 * k + 1)) as f64) / ((k + 1) as f64 * 8.0 * x);
            if next.abs() >= term.abs() || next.abs() < 1e-17 {
                break;
            }
            term = next;
            k += 1;
        }
        let chi = x - (0.5 * n as f64 + 0.25) * std::f64::consts::PI;
        let a = (2.0 / (std::f64::consts::PI * x)).sqrt();
        let (s, c) = chi.sin_cos();
        out[n] = a * (p * c - q * s);
        out[2 + n] = a * (p * s + q * c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from scipy.special 1.17 (j0, j1, y0, y1), printed with repr.
    #[test]
    fn matches_reference_values() {
        let cases: [(f64, [f64; 4]); 6] = [
            (
                0.05,
                [
                    0.9993750976494685,
                    0.024992188313759704,
                    -1.9793110008172097,
                    -12.789855171174972,
                ],
            ),
            (
                1.0,
                [
                    0.7651976865579665,
                    0.44005058574493355,
                    0.08825696421567697,
                    -0.7812128213002888,
                ],
            ),
            (
                5.0,
                [
                    -0.1775967713143383,
                    -0.3275791375914653,
                    -0.30851762524903303,
                    0.14786314339122691,
                ],
            ),
            (
                11.9,
                [
                    0.02504944169958986,
                    -0.22898324966192404,
                    -0.2298332139433751,
                    -0.03471149833403043,
                ],
            ),
            (
                12.0,
                [
                    0.04768931079683335,
                    -0.2234471044906276,
                    -0.2252373126343615,
                    -0.057099218260896756,
                ],
            ),
            (
                40.0,
                [
                    0.007366890584236951,
                    0.126038318037585,
                    0.12593641705826097,
                    -0.005793505821549509,
                ],
            ),
        ];
        for (x, r) in cases {
            let v = j0_j1_y0_y1(x);
            for i in 0..4 {
                assert!(
                    (v[i] - r[i]).abs() < 2e-12,
                    "x = {x}, function {i}: {} vs {}",
                    v[i],
                    r[i]
                );
            }
        }
    }
}
