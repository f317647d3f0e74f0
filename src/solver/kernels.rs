//! Dense kernels of the coupled step: dot products and matrix–vector products over the modes
//! (N ≈ 20–200) with eight partial sums, so that the loops vectorise and do not wait on one
//! chain of dependent additions. The order of the additions is fixed by the source (lane
//! l = i mod 8, then a fixed tree), and no multiply–add is fused, so a result is the same on
//! every x86-64 CPU whichever build of the step runs (baseline or AVX2, `partitioned::Isa`;
//! tests/stepper.rs); it differs from a sequential sum by round-off only.

const LANES: usize = 8;

/// The fixed reduction tree of eight partial sums.
#[inline(always)]
fn reduce(s: &[f64; LANES]) -> f64 {
    ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]))
}

/// Σ a_i b_i (a and b of equal length).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    let (a, b) = (&a[..n], &b[..n]);
    let m = n - n % LANES;
    let mut s = [0.0f64; LANES];
    for (x, y) in a[..m].chunks_exact(LANES).zip(b[..m].chunks_exact(LANES)) {
        for l in 0..LANES {
            s[l] += x[l] * y[l];
        }
    }
    // the tail into the first lanes (independent additions, not a chain)
    for (l, (x, y)) in a[m..].iter().zip(&b[m..]).enumerate() {
        s[l] += x * y;
    }
    reduce(&s)
}

/// K dot products a_k · b_k, each as [`dot`].
#[inline(always)]
pub fn dots<const K: usize>(a: [&[f64]; K], b: [&[f64]; K]) -> [f64; K] {
    let mut out = [0.0; K];
    for k in 0..K {
        out[k] = dot(a[k], b[k]);
    }
    out
}

/// y += A x for a row-major A (rows of length x.len()), one [`dot`] per row.
#[inline(always)]
pub fn mul_add(a: &[f64], x: &[f64], y: &mut [f64]) {
    let n = x.len();
    for (yi, row) in y.iter_mut().zip(a.chunks_exact(n)) {
        *yi += dot(row, x);
    }
}

/// y += A x as [`mul_add`], in a build with AVX2 enabled when the CPU has it: the N² products of
/// the extras in the form of the `modes` module comment (explicit extras, the monolithic and
/// rail steps; the partitioned step's implicit extras use [`fused_mul_add`]). The
/// kernel fixes the order of the additions and fuses no multiply–add, so both builds give the
/// same bits (tested below); the check is one cached feature test per call.
#[inline]
pub fn mul_add_wide(a: &[f64], x: &[f64], y: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        return unsafe { mul_add_avx2(a, x, y) };
    }
    mul_add(a, x, y)
}

/// [`mul_add`] with AVX2 intrinsics: four rows at a time (independent chains, so the adds do
/// not wait on each other), each row's eight partial sums in two 4-wide registers, lane l
/// taking the products i ≡ l (mod 8) in order, the tail into the first lanes, then the fixed
/// tree of [`reduce`]: the additions and products of [`dot`], so the same bits.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn mul_add_avx2(a: &[f64], x: &[f64], y: &mut [f64]) {
    use std::arch::x86_64::*;
    const ROWS: usize = 4;
    let n = x.len();
    if n == 0 {
        return;
    }
    let rows = y.len().min(a.len() / n);
    let m = n - n % LANES;
    let finish = |lo: __m256d, hi: __m256d, row: &[f64]| -> f64 {
        let mut s = [0.0f64; LANES];
        // SAFETY: s has eight lanes; unaligned stores.
        unsafe {
            _mm256_storeu_pd(s.as_mut_ptr(), lo);
            _mm256_storeu_pd(s.as_mut_ptr().add(4), hi);
        }
        for (l, (p, q)) in row[m..].iter().zip(&x[m..]).enumerate() {
            s[l] += p * q;
        }
        reduce(&s)
    };
    let (ap, xp) = (a.as_ptr(), x.as_ptr());
    let mut r = 0;
    while r + ROWS <= rows {
        let mut lo = [_mm256_setzero_pd(); ROWS];
        let mut hi = [_mm256_setzero_pd(); ROWS];
        let mut c = 0;
        while c < m {
            // SAFETY: c + 8 ≤ m ≤ n and row r + k < rows ≤ a.len() / n.
            unsafe {
                let xl = _mm256_loadu_pd(xp.add(c));
                let xh = _mm256_loadu_pd(xp.add(c + 4));
                for k in 0..ROWS {
                    let row = ap.add((r + k) * n + c);
                    lo[k] = _mm256_add_pd(lo[k], _mm256_mul_pd(_mm256_loadu_pd(row), xl));
                    hi[k] = _mm256_add_pd(hi[k], _mm256_mul_pd(_mm256_loadu_pd(row.add(4)), xh));
                }
            }
            c += LANES;
        }
        for k in 0..ROWS {
            y[r + k] += finish(lo[k], hi[k], &a[(r + k) * n..(r + k + 1) * n]);
        }
        r += ROWS;
    }
    for (yi, row) in y[r..rows].iter_mut().zip(a[r * n..].chunks_exact(n)) {
        *yi += dot(row, x);
    }
}

/// The builds of [`fused_mul_add`]: the portable one (`f64::mul_add`, a correctly rounded
/// multiply–add on every CPU) and AVX2 with FMA; both give the same bits. (An AVX-512F form,
/// a row's eight lanes in one register, measured no faster on the development machine: the
/// products stream their matrices from L2.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Fused {
    Portable,
    Avx2,
}

impl Fused {
    /// The widest build this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Fused::Avx2;
        }
        Fused::Portable
    }
}

/// Length of a row padded to a multiple of eight (the rows of [`fused_mul_add`]'s matrices).
pub fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// y += A x for a row-major A whose rows have x.len() values, x.len() a multiple of eight (the
/// rows zero-padded, [`padded`]; x's padding zero): lane l of each row takes the products of
/// the columns j ≡ l (mod 8) in order, each added by a fused multiply–add (one rounding), then
/// the fixed tree of [`reduce`]. The dense N² products of the aeroelastic extras (the
/// partitioned step's `DenseStep`); both builds of `isa` give the same bits (tested below).
/// Not the order of [`mul_add`]: the two differ by round-off.
#[inline]
pub fn fused_mul_add(isa: Fused, a: &[f64], x: &[f64], y: &mut [f64]) {
    let ld = x.len();
    debug_assert!(ld % LANES == 0 && a.len() >= y.len() * ld);
    match isa {
        // SAFETY: `Fused::detect` reported the features (callers never pass a wider build).
        #[cfg(target_arch = "x86_64")]
        Fused::Avx2 => unsafe { fused_avx2(a, x, y) },
        _ => {
            for (yi, row) in y.iter_mut().zip(a.chunks_exact(ld)) {
                let mut s = [0.0f64; LANES];
                for (r, v) in row.chunks_exact(LANES).zip(x.chunks_exact(LANES)) {
                    for l in 0..LANES {
                        s[l] = r[l].mul_add(v[l], s[l]);
                    }
                }
                *yi += reduce(&s);
            }
        }
    }
}

/// [`fused_mul_add`] with AVX2 and FMA: four rows at a time, a row's eight lanes in two 4-wide
/// registers.
///
/// # Safety
/// The CPU must support AVX2 and FMA; the shapes as in [`fused_mul_add`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fused_avx2(a: &[f64], x: &[f64], y: &mut [f64]) {
    let rows = y.len().min(a.len() / x.len());
    let mut r = 0;
    while r + 4 <= rows {
        // SAFETY: rows r..r + 4 exist; the CPU has AVX2 and FMA.
        unsafe { avx2_rows::<4>(a, x, &mut y[r..r + 4], r) };
        r += 4;
    }
    for r in r..rows {
        // SAFETY: as above.
        unsafe { avx2_rows::<1>(a, x, &mut y[r..r + 1], r) };
    }
}

/// Rows r..r + R of [`fused_avx2`] into y (R values).
///
/// # Safety
/// The CPU must support AVX2 and FMA; a has the rows, x.len() is a multiple of eight.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn avx2_rows<const R: usize>(a: &[f64], x: &[f64], y: &mut [f64], r: usize) {
    use std::arch::x86_64::*;
    let ld = x.len();
    debug_assert!(a.len() >= (r + R) * ld && y.len() == R);
    let (ap, xp) = (a.as_ptr(), x.as_ptr());
    let mut lo = [_mm256_setzero_pd(); R];
    let mut hi = [_mm256_setzero_pd(); R];
    let mut c = 0;
    while c < ld {
        // SAFETY: c + 8 ≤ ld and the rows exist.
        unsafe {
            let (xl, xh) = (_mm256_loadu_pd(xp.add(c)), _mm256_loadu_pd(xp.add(c + 4)));
            for k in 0..R {
                let row = ap.add((r + k) * ld + c);
                lo[k] = _mm256_fmadd_pd(_mm256_loadu_pd(row), xl, lo[k]);
                hi[k] = _mm256_fmadd_pd(_mm256_loadu_pd(row.add(4)), xh, hi[k]);
            }
        }
        c += LANES;
    }
    for k in 0..R {
        let mut s = [0.0f64; LANES];
        // SAFETY: s has eight lanes; unaligned stores.
        unsafe {
            _mm256_storeu_pd(s.as_mut_ptr(), lo[k]);
            _mm256_storeu_pd(s.as_mut_ptr().add(4), hi[k]);
        }
        y[k] += reduce(&s);
    }
}

/// y = A x for a row-major A (rows of length x.len()) as 0 + [`mul_add`], with the AVX2 kernel
/// of [`mul_add_wide`] when `avx2` is set and the CPU has it: the same bits either way (the
/// caller's build of the step chooses, `partitioned::Isa`). The station-space dots of the
/// partitioned step (`kinematics::station_dots`).
#[inline(always)]
pub fn mul_in(avx2: bool, a: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    #[cfg(target_arch = "x86_64")]
    if avx2 && std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        return unsafe { mul_add_avx2(a, x, y) };
    }
    let _ = avx2;
    mul_add(a, x, y)
}

/// y += Σ_r c_r a_r over R rows a_r of y.len() values, added row after row for each entry
/// (((y + c₀a₀) + c₁a₁) + …, the order of R calls of an axpy), so every build gives the same
/// bits; one pass over y instead of R. The station-space force projection of the partitioned
/// step (`kinematics::project`).
#[inline(always)]
pub fn add_scaled_rows<const R: usize>(c: [f64; R], a: [&[f64]; R], y: &mut [f64]) {
    let n = y.len();
    let a = a.map(|r| &r[..n]);
    for i in 0..n {
        let mut v = y[i];
        for r in 0..R {
            v += c[r] * a[r][i];
        }
        y[i] = v;
    }
}

/// y = A x for a row-major A (rows of length x.len()).
#[inline(always)]
pub fn mul(a: &[f64], x: &[f64], y: &mut [f64]) {
    let n = x.len();
    for (yi, row) in y.iter_mut().zip(a.chunks_exact(n)) {
        *yi = dot(row, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dots_match_sequential_sums_to_round_off() {
        for n in [1usize, 7, 8, 9, 20, 70, 71] {
            let a: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| (0.7 * i as f64 + 0.1).cos()).collect();
            let c: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let seq = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
            let [d1, d2] = dots([&a, &c], [&b, &b]);
            let scale: f64 = c.iter().zip(&b).map(|(p, q)| (p * q).abs()).sum();
            // reassociation of n terms: at most n ulps of the sum of magnitudes
            assert!(
                (d1 - seq(&a, &b)).abs() <= n as f64 * f64::EPSILON * scale,
                "{n}"
            );
            assert!(
                (d2 - seq(&c, &b)).abs() <= n as f64 * f64::EPSILON * scale,
                "{n}"
            );
            assert_eq!(dot(&a, &b), d1);
        }
    }

    #[test]
    fn every_build_of_the_fused_product_gives_the_same_bits() {
        for n in [1usize, 3, 4, 7, 8, 9, 20, 70, 71] {
            let ld = padded(n);
            // a tall matrix (rows not a multiple of four) with zero-padded rows
            let rows = 2 * n + 1;
            let mut a = vec![0.0; rows * ld];
            for i in 0..rows {
                for j in 0..n {
                    a[i * ld + j] = (0.37 * (i * n + j) as f64).sin() * 1e3;
                }
            }
            let mut x = vec![0.0; ld];
            for (j, v) in x[..n].iter_mut().enumerate() {
                *v = (0.7 * j as f64 + 0.1).cos();
            }
            let run = |isa: Fused| {
                let mut y = vec![0.5; rows];
                fused_mul_add(isa, &a, &x, &mut y);
                y
            };
            let portable = run(Fused::Portable);
            if Fused::Avx2 <= Fused::detect() {
                assert_eq!(run(Fused::Avx2), portable, "{n}");
            }
            // against the unfused kernel: round-off of n terms
            let mut y0 = vec![0.5; rows];
            for (yi, row) in y0.iter_mut().zip(a.chunks_exact(ld)) {
                *yi += dot(&row[..n], &x[..n]);
            }
            for i in 0..rows {
                let scale: f64 = (0..n).map(|j| (a[i * ld + j] * x[j]).abs()).sum::<f64>() + 0.5;
                assert!(
                    (portable[i] - y0[i]).abs() <= (n + 1) as f64 * f64::EPSILON * scale,
                    "{n}"
                );
            }
        }
    }

    #[test]
    fn scaled_rows_add_in_the_order_of_single_axpys() {
        for n in [1usize, 7, 8, 9, 20, 70] {
            let rows: Vec<Vec<f64>> = (0..3)
                .map(|r| {
                    (0..n)
                        .map(|i| (0.3 * (i + 7 * r) as f64).sin() * 1e3)
                        .collect()
                })
                .collect();
            let c = [0.7, -1.3e-2, 5.0];
            let mut y: Vec<f64> = (0..n).map(|i| (0.9 * i as f64).cos()).collect();
            let mut y_seq = y.clone();
            add_scaled_rows(c, [&rows[0][..], &rows[1][..], &rows[2][..]], &mut y);
            for (cr, row) in c.iter().zip(&rows) {
                for (v, a) in y_seq.iter_mut().zip(row) {
                    *v += cr * a;
                }
            }
            assert_eq!(y, y_seq, "{n}");
        }
    }

    #[test]
    fn the_wide_product_gives_the_bits_of_the_baseline_one() {
        for n in [1usize, 3, 4, 7, 8, 9, 20, 70, 71] {
            let a: Vec<f64> = (0..n * n).map(|i| (0.37 * i as f64).sin() * 1e3).collect();
            let x: Vec<f64> = (0..n).map(|i| (0.7 * i as f64 + 0.1).cos()).collect();
            let (mut y0, mut y1) = (vec![0.5; n], vec![0.5; n]);
            mul_add(&a, &x, &mut y0);
            mul_add_wide(&a, &x, &mut y1);
            assert_eq!(y0, y1, "{n}");
        }
    }
}
