//! Special functions: erf/erfc, the standard normal cdf and quantile, ln Γ and Γ; branch-free
//! e^x and ln(1 + v) for loops the compiler vectorises ([`exp_bf`], [`ln_1p_bf`]).
//!
//! `erf`/`erfc` are a port of FreeBSD msun `s_erf.c` (Sun Microsystems fdlibm, freely
//! redistributable; as carried by the `libm` crate), accurate to about 1 ulp. The normal quantile
//! is Wichura's AS 241 (PPND16, 1988), polished by one Newton step on `erfc`. ln Γ uses the
//! Lanczos approximation (g = 7, n = 9), relative error ≈ 1e-15 for x > 0.
//! [`exp_bf`] is Cody–Waite reduction by ln 2 and a degree-13 Taylor polynomial; [`ln_1p_bf`]
//! the fdlibm `e_log.c` reduction and minimax polynomial with the ln(1 + v) correction term: both
//! within 2 ulp of the libm functions (tested), written without branches or calls so that a loop
//! over them runs in vector registers (the libm calls cannot). They use only +, −, ×, ÷ and bit
//! operations, so they give the same bits in every instruction-set build.

// The published coefficients are kept digit for digit.
#![allow(clippy::excessive_precision)]

use std::f64::consts::{FRAC_1_SQRT_2, PI};

const ERX: f64 = 8.45062911510467529297e-01;
const EFX8: f64 = 1.02703333676410069053e+00;
const PP0: f64 = 1.28379167095512558561e-01;
const PP1: f64 = -3.25042107247001499370e-01;
const PP2: f64 = -2.84817495755985104766e-02;
const PP3: f64 = -5.77027029648944159157e-03;
const PP4: f64 = -2.37630166566501626084e-05;
const QQ1: f64 = 3.97917223959155352819e-01;
const QQ2: f64 = 6.50222499887672944485e-02;
const QQ3: f64 = 5.08130628187576562776e-03;
const QQ4: f64 = 1.32494738004321644526e-04;
const QQ5: f64 = -3.96022827877536812320e-06;
const PA0: f64 = -2.36211856075265944077e-03;
const PA1: f64 = 4.14856118683748331666e-01;
const PA2: f64 = -3.72207876035701323847e-01;
const PA3: f64 = 3.18346619901161753674e-01;
const PA4: f64 = -1.10894694282396677476e-01;
const PA5: f64 = 3.54783043256182359371e-02;
const PA6: f64 = -2.16637559486879084300e-03;
const QA1: f64 = 1.06420880400844228286e-01;
const QA2: f64 = 5.40397917702171048937e-01;
const QA3: f64 = 7.18286544141962662868e-02;
const QA4: f64 = 1.26171219808761642112e-01;
const QA5: f64 = 1.36370839120290507362e-02;
const QA6: f64 = 1.19844998467991074170e-02;
const RA0: f64 = -9.86494403484714822705e-03;
const RA1: f64 = -6.93858572707181764372e-01;
const RA2: f64 = -1.05586262253232909814e+01;
const RA3: f64 = -6.23753324503260060396e+01;
const RA4: f64 = -1.62396669462573470355e+02;
const RA5: f64 = -1.84605092906711035994e+02;
const RA6: f64 = -8.12874355063065934246e+01;
const RA7: f64 = -9.81432934416914548592e+00;
const SA1: f64 = 1.96512716674392571292e+01;
const SA2: f64 = 1.37657754143519042600e+02;
const SA3: f64 = 4.34565877475229228821e+02;
const SA4: f64 = 6.45387271733267880336e+02;
const SA5: f64 = 4.29008140027567833386e+02;
const SA6: f64 = 1.08635005541779435134e+02;
const SA7: f64 = 6.57024977031928170135e+00;
const SA8: f64 = -6.04244152148580987438e-02;
const RB0: f64 = -9.86494292470009928597e-03;
const RB1: f64 = -7.99283237680523006574e-01;
const RB2: f64 = -1.77579549177547519889e+01;
const RB3: f64 = -1.60636384855821916062e+02;
const RB4: f64 = -6.37566443368389627722e+02;
const RB5: f64 = -1.02509513161107724954e+03;
const RB6: f64 = -4.83519191608651397019e+02;
const SB1: f64 = 3.03380607434824582924e+01;
const SB2: f64 = 3.25792512996573918826e+02;
const SB3: f64 = 1.53672958608443695994e+03;
const SB4: f64 = 3.19985821950859553908e+03;
const SB5: f64 = 2.55305040643316442583e+03;
const SB6: f64 = 4.74528541206955367215e+02;
const SB7: f64 = -2.24409524465858183362e+01;

#[inline]
fn high_word(x: f64) -> u32 {
    (x.to_bits() >> 32) as u32
}

/// erfc on 0.84375 ≤ |x| < 28 (x may be negative; the caller handles the reflection).
fn erfc_mid(ix: u32, x: f64) -> f64 {
    if ix < 0x3ff40000 {
        // |x| < 1.25
        let s = x.abs() - 1.0;
        let p = PA0 + s * (PA1 + s * (PA2 + s * (PA3 + s * (PA4 + s * (PA5 + s * PA6)))));
        let q = 1.0 + s * (QA1 + s * (QA2 + s * (QA3 + s * (QA4 + s * (QA5 + s * QA6)))));
        return 1.0 - ERX - p / q;
    }
    let x = x.abs();
    let s = 1.0 / (x * x);
    let (r, big_s) = if ix < 0x4006db6d {
        // |x| < 1/0.35
        (
            RA0 + s * (RA1 + s * (RA2 + s * (RA3 + s * (RA4 + s * (RA5 + s * (RA6 + s * RA7)))))),
            1.0 + s
                * (SA1
                    + s * (SA2
                        + s * (SA3 + s * (SA4 + s * (SA5 + s * (SA6 + s * (SA7 + s * SA8))))))),
        )
    } else {
        (
            RB0 + s * (RB1 + s * (RB2 + s * (RB3 + s * (RB4 + s * (RB5 + s * RB6))))),
            1.0 + s * (SB1 + s * (SB2 + s * (SB3 + s * (SB4 + s * (SB5 + s * (SB6 + s * SB7)))))),
        )
    };
    let z = f64::from_bits(x.to_bits() & 0xffff_ffff_0000_0000);
    (-z * z - 0.5625).exp() * ((z - x) * (z + x) + r / big_s).exp() / x
}

/// Error function erf(x) = (2/√π) ∫₀ˣ e^(−t²) dt.
pub fn erf(x: f64) -> f64 {
    let ix = high_word(x) & 0x7fff_ffff;
    if x.is_nan() {
        return f64::NAN;
    }
    if ix >= 0x7ff00000 {
        return x.signum();
    }
    if ix < 0x3feb0000 {
        if ix < 0x3e300000 {
            return 0.125 * (8.0 * x + EFX8 * x);
        }
        let z = x * x;
        let r = PP0 + z * (PP1 + z * (PP2 + z * (PP3 + z * PP4)));
        let s = 1.0 + z * (QQ1 + z * (QQ2 + z * (QQ3 + z * (QQ4 + z * QQ5))));
        return x + x * (r / s);
    }
    let y = if ix < 0x40180000 {
        1.0 - erfc_mid(ix, x)
    } else {
        1.0
    };
    if x < 0.0 {
        -y
    } else {
        y
    }
}

/// Complementary error function erfc(x) = 1 − erf(x), accurate in relative terms for large x.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let ix = high_word(x) & 0x7fff_ffff;
    if ix >= 0x7ff00000 {
        return if x > 0.0 { 0.0 } else { 2.0 };
    }
    if ix < 0x3feb0000 {
        if ix < 0x3c700000 {
            return 1.0 - x;
        }
        let z = x * x;
        let r = PP0 + z * (PP1 + z * (PP2 + z * (PP3 + z * PP4)));
        let s = 1.0 + z * (QQ1 + z * (QQ2 + z * (QQ3 + z * (QQ4 + z * QQ5))));
        let y = r / s;
        if x < 0.25 {
            return 1.0 - (x + x * y);
        }
        return 0.5 - (x - 0.5 + x * y);
    }
    if ix < 0x403c0000 {
        return if x < 0.0 {
            2.0 - erfc_mid(ix, x)
        } else {
            erfc_mid(ix, x)
        };
    }
    if x < 0.0 {
        2.0
    } else {
        0.0
    }
}

/// Standard normal cdf Φ(z) = ½ erfc(−z/√2) (accurate in the lower tail).
#[inline]
pub fn norm_cdf(z: f64) -> f64 {
    0.5 * erfc(-z * FRAC_1_SQRT_2)
}

/// Standard normal survival function 1 − Φ(z) = ½ erfc(z/√2) (accurate in the upper tail).
#[inline]
pub fn norm_sf(z: f64) -> f64 {
    0.5 * erfc(z * FRAC_1_SQRT_2)
}

/// Standard normal density φ(z) = exp(−z²/2)/√(2π).
#[inline]
pub fn norm_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * PI).sqrt()
}

fn poly(c: &[f64; 8], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// Standard normal quantile Φ⁻¹(p), 0 < p < 1 (±∞ at 0 and 1, NaN outside).
///
/// Wichura (1988), Algorithm AS 241 PPND16, then one Newton step on Φ(z) − p (for p ≤ ½, on the
/// upper tail by symmetry), which brings the error to a few ulps.
pub fn norm_ppf(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 8] = [
        3.387_132_872_796_366_6,
        133.141_667_891_784_38,
        1_971.590_950_306_551_4,
        13_731.693_765_509_461,
        45_921.953_931_549_87,
        67_265.770_927_008_7,
        33_430.575_583_588_13,
        2_509.080_928_730_122_7,
    ];
    const B: [f64; 8] = [
        1.0,
        42.313_330_701_600_91,
        687.187_007_492_057_9,
        5_394.196_021_424_751,
        21_213.794_301_586_597,
        39_307.895_800_092_71,
        28_729.085_735_721_943,
        5_226.495_278_852_546,
    ];
    const C: [f64; 8] = [
        1.423_437_110_749_683_5,
        4.630_337_846_156_545,
        5.769_497_221_460_691,
        3.647_848_324_763_204_5,
        1.270_458_252_452_368_4,
        0.241_780_725_177_450_6,
        0.022_723_844_989_269_184,
        7.745_450_142_783_414e-4,
    ];
    const D: [f64; 8] = [
        1.0,
        2.053_191_626_637_759,
        1.676_384_830_183_803_8,
        0.689_767_334_985_1,
        0.148_103_976_427_480_08,
        0.015_198_666_563_616_457,
        5.475_938_084_995_345e-4,
        1.050_750_071_644_416_8e-9,
    ];
    const E: [f64; 8] = [
        6.657_904_643_501_103,
        5.463_784_911_164_114,
        1.784_826_539_917_291_3,
        0.296_560_571_828_504_9,
        0.026_532_189_526_576_124,
        0.001_242_660_947_388_078_4,
        2.711_555_568_743_487_6e-5,
        2.010_334_399_292_288_1e-7,
    ];
    const F: [f64; 8] = [
        1.0,
        0.599_832_206_555_887_9,
        0.136_929_880_922_735_8,
        0.014_875_361_290_850_615,
        7.868_691_311_456_133e-4,
        1.846_318_317_510_054_8e-5,
        1.421_511_758_316_446e-7,
        2.044_263_103_389_939_8e-15,
    ];
    let q = p - 0.5;
    let mut z = if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        q * poly(&A, r) / poly(&B, r)
    } else {
        let r0 = if q < 0.0 { p } else { 1.0 - p };
        let r = (-r0.ln()).sqrt();
        let v = if r <= 5.0 {
            let r = r - 1.6;
            poly(&C, r) / poly(&D, r)
        } else {
            let r = r - 5.0;
            poly(&E, r) / poly(&F, r)
        };
        if q < 0.0 {
            -v
        } else {
            v
        }
    };
    // One Newton step, on the tail where the probability is small (no cancellation).
    if z.is_finite() {
        let dens = norm_pdf(z);
        if dens > 0.0 {
            if p < 0.5 {
                z -= (norm_cdf(z) - p) / dens;
            } else {
                z += (norm_sf(z) - (1.0 - p)) / dens;
            }
        }
    }
    z
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; reflection for x < ½).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Γ(x)Γ(1−x) = π / sin(πx)
        return (PI / (PI * x).sin()).abs().ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Γ(x) for x > 0 (exp of [`ln_gamma`]).
pub fn gamma(x: f64) -> f64 {
    ln_gamma(x).exp()
}

const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split for Cody–Waite: `LN2_HI` has 32 trailing zero bits, so k·LN2_HI is exact for |k| < 2²⁰.
const LN2_HI: f64 = 6.93147180369123816490e-01;
const LN2_LO: f64 = 1.90821492927058770002e-10;
/// 1.5·2⁵²: adding and subtracting it rounds to the nearest integer (|y| < 2⁵¹).
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// e^x without branches (see the module docs): +∞ above 709.78, 0 below −707 (where e^x is
/// below 1e-307), NaN for NaN.
#[inline(always)]
pub fn exp_bf(x: f64) -> f64 {
    let xc = x.clamp(-707.0, 709.78);
    let y = xc * LOG2_E + ROUND_MAGIC;
    let k = y - ROUND_MAGIC;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    // Taylor to r¹³/13! on |r| ≤ ln2/2 (truncation below 4e-18), by Estrin's scheme (a short
    // dependency chain)
    const C: [f64; 14] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let a: [f64; 7] = std::array::from_fn(|i| C[2 * i] + C[2 * i + 1] * r);
    let b0 = a[0] + a[1] * r2;
    let b1 = a[2] + a[3] * r2;
    let b2 = a[4] + a[5] * r2;
    let p = (b0 + b1 * r4) + (b2 + a[6] * r4) * r8;
    // 2^(k − 1) from the low bits of y (k − 1 + 1023 in 2..=2046), then × 2
    let scale = f64::from_bits(y.to_bits().wrapping_add(1022) << 52);
    let e = p * scale * 2.0;
    if x > 709.78 {
        f64::INFINITY
    } else if x < -707.0 {
        0.0
    } else if x.is_nan() {
        x
    } else {
        e
    }
}

const LG1: f64 = 6.666666666666735130e-01;
const LG2: f64 = 3.999999999940941908e-01;
const LG3: f64 = 2.857142874366239149e-01;
const LG4: f64 = 2.222219843214978396e-01;
const LG5: f64 = 1.818357216161805012e-01;
const LG6: f64 = 1.531383769920937332e-01;
const LG7: f64 = 1.479819860511658591e-01;

/// ln(1 + v) without branches for v > −1 with 1 + v a normal number and v finite (see the
/// module docs); NaN for v ≤ −1 is not promised (the caller checks the support).
#[inline(always)]
pub fn ln_1p_bf(v: f64) -> f64 {
    ln_1p_bf_inv(v, 1.0 / (1.0 + v))
}

/// [`ln_1p_bf`] given p = 1/(1 + v), for callers that need p anyway (one division fewer).
#[inline(always)]
pub fn ln_1p_bf_inv(v: f64, p: f64) -> f64 {
    let u = 1.0 + v;
    // the part of v that 1 + v lost to rounding, as a first-order term: ln(1 + v) ≈ ln u + c/u
    let c = (v - (u - 1.0)) * p;
    let bits = u.to_bits();
    // u = 2^e·m, m in [√½, √2): take m from [1, 2) and halve it above √2
    let m1 = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let e1 = f64::from_bits(((bits >> 52) & 0x7ff) | 0x4330_0000_0000_0000)
        - (4_503_599_627_370_496.0 + 1023.0);
    let big = m1 > std::f64::consts::SQRT_2;
    let m = if big { 0.5 * m1 } else { m1 };
    let e = if big { e1 + 1.0 } else { e1 };
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    let hfsq = 0.5 * f * f;
    e * LN2_HI - ((hfsq - (s * (hfsq + r) + (e * LN2_LO + c))) - f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_values() {
        // Reference values from Abramowitz & Stegun table 7.1 / high-precision evaluation.
        assert!((erf(0.5) - 0.520_499_877_813_046_5).abs() < 1e-16);
        assert!((erf(1.0) - 0.842_700_792_949_714_9).abs() < 1e-16);
        assert!((erfc(3.0) - 2.209_049_699_858_544e-5).abs() < 1e-20);
        assert!((erfc(-1.0) - 1.842_700_792_949_715).abs() < 1e-15);
        assert!((erfc(10.0) / 2.088_487_583_762_545e-45 - 1.0).abs() < 1e-13);
    }

    #[test]
    fn normal_quantile_round_trip() {
        assert!((norm_ppf(0.975) - 1.959_963_984_540_054).abs() < 1e-14);
        assert!((norm_ppf(0.05) + 1.644_853_626_951_472_2).abs() < 1e-14);
        for &p in &[
            1e-300,
            1e-20,
            1e-8,
            0.001,
            0.2,
            0.5,
            0.7,
            0.999,
            1.0 - 1e-12,
        ] {
            let z = norm_ppf(p);
            let back = if p < 0.5 {
                norm_cdf(z)
            } else {
                1.0 - norm_sf(z)
            };
            assert!(
                (back - p).abs() <= 1e-14 * p.min(1.0 - p).max(1e-300) + 1e-16,
                "p={p}"
            );
        }
    }

    #[test]
    fn gamma_values() {
        assert!((gamma(5.0) - 24.0).abs() < 1e-12);
        assert!((gamma(0.5) - PI.sqrt()).abs() < 1e-14);
        assert!((ln_gamma(100.0) - 359.134_205_369_575_4).abs() < 1e-10);
        assert!((gamma(1.0 + 1.0 / 25.0) - 0.978_438_200_914_244_7).abs() < 1e-13);
    }

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn branch_free_exp_and_ln_1p_are_within_two_ulp_of_libm() {
        // a deterministic sweep (golden-ratio steps) over the ranges the GEV refits use
        let mut worst = (0, 0);
        for i in 0..200_000u32 {
            let q = (i as f64 * 0.618_033_988_749_895).fract();
            let x = -707.0 + q * 1416.7;
            worst.0 = worst.0.max(ulps(exp_bf(x), x.exp()));
            let small = (q - 0.5) * 1e-3;
            worst.0 = worst.0.max(ulps(exp_bf(small), small.exp()));
            for v in [
                q * 0.999_999 - 0.999_99,
                (q - 0.5) * 1e-6,
                q * 50.0,
                (q - 0.5) * 0.6,
                1e-300 * q,
            ] {
                let (a, b) = (ln_1p_bf(v), v.ln_1p());
                assert!(a.signum() == b.signum() || b == 0.0, "v={v}: {a} vs {b}");
                worst.1 = worst.1.max(ulps(a, b));
            }
        }
        assert!(
            worst.0 <= 2 && worst.1 <= 2,
            "worst ulps (exp, ln_1p) = {worst:?}"
        );
        assert_eq!(exp_bf(0.0), 1.0);
        assert_eq!(ln_1p_bf(0.0), 0.0);
        assert_eq!(exp_bf(710.0), f64::INFINITY);
        assert_eq!(exp_bf(-800.0), 0.0);
        assert!(exp_bf(f64::NAN).is_nan());
    }
}
