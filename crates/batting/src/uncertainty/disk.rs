//! The probability that a 2-D Gaussian lands inside a disc: `P(‖m‖ < r)` for
//! `m ~ N(μ, Σ)`, with a mean offset and any (possibly singular) covariance.
//!
//! **How.** `Σ = λ₁e₁e₁ᵀ + λ₂e₂e₂ᵀ` (λ₁ ≥ λ₂ ≥ 0, closed-form symmetric eigen-decomposition);
//! in that frame the two coordinates `u, v` are independent, `u ~ N(a, λ₁)`, `v ~ N(b, λ₂)`, and
//!
//! `P = ∫_{−r}^{r} φ_u(u) [Φ((w(u) − b)/√λ₂) − Φ((−w(u) − b)/√λ₂)] du`, `w(u) = √(r² − u²)`:
//!
//! the inner integral over `v` is exact (the normal CDF, from `libm::erfc`, accurate to a few
//! ulps even far in the tails), so only one dimension is integrated numerically, along the
//! wider axis. The integral runs over `[−r, r] ∩ [a − 12√λ₁, a + 12√λ₁]` (the normal mass
//! outside 12 σ is below 10⁻³²), with the substitution `u = r sin ψ`, which removes the
//! square-root singularity of `w` at `u = ±r`, by globally adaptive Gauss-Kronrod (7-15)
//! quadrature to an absolute error estimate of [`DISK_TOLERANCE`]. A singular direction
//! (`λ₂ = 0`) makes the inner bracket an indicator; then `P` is the 1-D normal mass of
//! `|u| < √(r² − b²)`, in closed form. Tests compare with the closed forms of the centred
//! circular case (`1 − exp(−r²/2σ²)`) and of the degenerate case, and with a polar product rule.

/// Target absolute error of the adaptive quadrature (probability units): far below any
/// difference a Monte Carlo of 10⁶ throws could resolve (10⁻³), and above the rounding of
/// sums of ~10³ terms of order 1 (10⁻¹³).
pub const DISK_TOLERANCE: f64 = 1e-12;

/// Most subintervals of the adaptive quadrature: the integrand is smooth after the
/// substitution, and even a window of 24 σ over a 10⁶ times wider disc needs fewer than 60.
const MAX_INTERVALS: usize = 400;

/// The normal distribution's mass beyond this many standard deviations is negligible
/// (`Φ(−12) ≈ 1.8·10⁻³³`).
const TAIL_SIGMAS: f64 = 12.0;

/// A normal tail beyond this many standard deviations is dropped from a difference of CDFs:
/// its mass `Φ(−8.5) ≈ 9.5·10⁻¹⁸` is below a tenth of the spacing of floats near 1, so it
/// changes an interval's probability by less than 10⁻¹⁷ absolute, and skips the error
/// function where a quadrature node lies deep inside or outside an interval.
const NEGLIGIBLE_TAIL_Z: f64 = 8.5;

/// `Φ(z)` for the lower end of an interval (`z ≤ 0`): 0 beyond [`NEGLIGIBLE_TAIL_Z`].
fn lower_tail(z: f64) -> f64 {
    if z < -NEGLIGIBLE_TAIL_Z {
        0.0
    } else {
        normal_cdf(z)
    }
}

/// The standard normal CDF `Φ(x)`, accurate in both tails.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// `P(lo < N(mean, std²) < hi)` for `lo ≤ hi`; `std = 0` is a point mass.
pub fn normal_interval(mean: f64, std: f64, lo: f64, hi: f64) -> f64 {
    if hi <= lo {
        return 0.0;
    }
    if std <= 0.0 {
        return if mean > lo && mean < hi { 1.0 } else { 0.0 };
    }
    let (zl, zh) = ((lo - mean) / std, (hi - mean) / std);
    // Subtract the smaller tail masses: accurate when both ends lie on the same side. A tail
    // beyond NEGLIGIBLE_TAIL_Z counts as 0 (an error below 10⁻¹⁷).
    if zl > 0.0 {
        lower_tail(-zl) - lower_tail(-zh)
    } else if zh > NEGLIGIBLE_TAIL_Z {
        1.0 - lower_tail(zl)
    } else {
        normal_cdf(zh) - lower_tail(zl)
    }
    .clamp(0.0, 1.0)
}

/// Eigen-decomposition of the symmetric 2×2 `[[sxx, sxy], [sxy, syy]]`: `(λ₁, λ₂, e₁)` with
/// `λ₁ ≥ λ₂` (negative round-off clamped to 0) and `e₁` the unit eigenvector of `λ₁`.
pub fn symmetric_eigen(sxx: f64, sxy: f64, syy: f64) -> (f64, f64, [f64; 2]) {
    let mean = 0.5 * (sxx + syy);
    let half_diff = 0.5 * (sxx - syy);
    let radius = half_diff.hypot(sxy);
    let (l1, l2) = ((mean + radius).max(0.0), (mean - radius).max(0.0));
    // The angle of e₁: tan 2α = 2 sxy / (sxx − syy).
    let alpha = 0.5 * sxy.atan2(half_diff);
    (l1, l2, [alpha.cos(), alpha.sin()])
}

/// `P(‖m‖ < radius)` for `m ~ N(mean, cov)`, `cov = [[sxx, sxy], [sxy, syy]]` (units of
/// `mean`², positive semi-definite). See the module doc for the method; the absolute error
/// is below about [`DISK_TOLERANCE`]. Non-finite input gives 0.
pub fn disk_probability(mean: [f64; 2], cov: [[f64; 2]; 2], radius: f64) -> f64 {
    disk_probability_within(mean, cov, radius, DISK_TOLERANCE)
}

/// [`disk_probability`] to the absolute error estimate `tolerance` (probability units).
pub fn disk_probability_within(
    mean: [f64; 2],
    cov: [[f64; 2]; 2],
    radius: f64,
    tolerance: f64,
) -> f64 {
    let finite = mean
        .iter()
        .chain(cov.iter().flatten())
        .all(|x| x.is_finite());
    if !finite || radius.is_nan() || radius <= 0.0 || radius.is_infinite() {
        return 0.0;
    }
    let (l1, l2, e1) = symmetric_eigen(cov[0][0], 0.5 * (cov[0][1] + cov[1][0]), cov[1][1]);
    let a = mean[0] * e1[0] + mean[1] * e1[1];
    let b = -mean[0] * e1[1] + mean[1] * e1[0];
    let (s1, s2) = (l1.sqrt(), l2.sqrt());
    let r = radius;
    if s1 == 0.0 {
        return if a.hypot(b) < r { 1.0 } else { 0.0 };
    }
    if s2 == 0.0 {
        // The indicator |b| < √(r² − u²), i.e. |u| < √(r² − b²).
        if b.abs() >= r {
            return 0.0;
        }
        let half = (r * r - b * b).sqrt();
        return normal_interval(a, s1, -half, half);
    }
    let lo = (a - TAIL_SIGMAS * s1).max(-r);
    let hi = (a + TAIL_SIGMAS * s1).min(r);
    if hi <= lo {
        return 0.0;
    }
    let (psi_lo, psi_hi) = (
        (lo / r).clamp(-1.0, 1.0).asin(),
        (hi / r).clamp(-1.0, 1.0).asin(),
    );
    let integrand = |psi: f64| {
        let (sin, cos) = psi.sin_cos();
        let u = r * sin;
        let w = r * cos.max(0.0);
        let z = (u - a) / s1;
        let density = (-0.5 * z * z).exp() / (s1 * (2.0 * std::f64::consts::PI).sqrt());
        density * normal_interval(b, s2, -w, w) * r * cos
    };
    adaptive_gauss_kronrod(integrand, psi_lo, psi_hi, tolerance).clamp(0.0, 1.0)
}

/// Gauss-Kronrod 7-15 abscissae (positive half, descending, then 0).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights for [`XGK`].
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights for the odd-indexed [`XGK`] (1, 3, 5, 7).
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// The Kronrod estimate on `[a, b]` and its error estimate `|K − G|`.
fn gk15(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let fc = f(c);
    let (mut k, mut g) = (WGK[7] * fc, WG[3] * fc);
    for (i, &x) in XGK[..7].iter().enumerate() {
        let s = f(c - h * x) + f(c + h * x);
        k += WGK[i] * s;
        if i % 2 == 1 {
            g += WG[i / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// Globally adaptive Gauss-Kronrod quadrature of `f` on `[a, b]`: the interval of largest
/// error estimate is halved until the summed estimate is below `tol` or [`MAX_INTERVALS`]
/// intervals are in use.
pub fn adaptive_gauss_kronrod(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let (v, e) = gk15(&f, a, b);
    if e <= tol {
        // One rule suffices (as the loop below would find first): no list of intervals.
        return v;
    }
    let mut parts = vec![(a, b, v, e)];
    while parts.len() < MAX_INTERVALS {
        let total_error: f64 = parts.iter().map(|p| p.3).sum();
        if total_error <= tol {
            break;
        }
        let (worst, _) = parts
            .iter()
            .enumerate()
            .max_by(|x, y| x.1 .3.total_cmp(&y.1 .3))
            .unwrap_or((0, &parts[0]));
        let (lo, hi, _, _) = parts.swap_remove(worst);
        let mid = 0.5 * (lo + hi);
        let (v1, e1) = gk15(&f, lo, mid);
        let (v2, e2) = gk15(&f, mid, hi);
        parts.push((lo, mid, v1, e1));
        parts.push((mid, hi, v2, e2));
    }
    parts.iter().map(|p| p.2).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A polar product rule: `∫₀^r ∫₀^{2π} N(ρ cos α, ρ sin α) ρ dα dρ` with many nodes; an
    /// independent check of the 1-D reduction.
    fn polar_reference(mean: [f64; 2], cov: [[f64; 2]; 2], r: f64) -> f64 {
        let det = cov[0][0] * cov[1][1] - cov[0][1] * cov[1][0];
        let inv = [
            [cov[1][1] / det, -cov[0][1] / det],
            [-cov[1][0] / det, cov[0][0] / det],
        ];
        let norm = 1.0 / (2.0 * std::f64::consts::PI * det.sqrt());
        let density = |x: f64, y: f64| {
            let (dx, dy) = (x - mean[0], y - mean[1]);
            let q = dx * (inv[0][0] * dx + inv[0][1] * dy) + dy * (inv[1][0] * dx + inv[1][1] * dy);
            norm * (-0.5 * q).exp()
        };
        adaptive_gauss_kronrod(
            |rho| {
                adaptive_gauss_kronrod(
                    |alpha| density(rho * alpha.cos(), rho * alpha.sin()) * rho,
                    0.0,
                    std::f64::consts::TAU,
                    1e-13,
                )
            },
            0.0,
            r,
            1e-12,
        )
    }

    #[test]
    fn centred_circular_case_is_rayleigh() {
        for sigma in [1e-4, 0.01, 0.05, 0.1, 1.0, 100.0] {
            let p = disk_probability(
                [0.0, 0.0],
                [[sigma * sigma, 0.0], [0.0, sigma * sigma]],
                0.1,
            );
            let exact = 1.0 - (-0.01 / (2.0 * sigma * sigma)).exp();
            assert!((p - exact).abs() < 1e-11, "σ = {sigma}: {p} vs {exact}");
        }
    }

    #[test]
    fn singular_covariance_is_the_one_dimensional_normal() {
        // All spread along (1, 1)/√2 with std 0.06; the mean 0.03 across it.
        let s = 0.06f64;
        let c = 0.5 * s * s;
        let mean = [-0.03 / 2f64.sqrt(), 0.03 / 2f64.sqrt()];
        let p = disk_probability(mean, [[c, c], [c, c]], 0.1);
        let half = (0.01f64 - 0.0009).sqrt();
        let exact = normal_cdf(half / s) - normal_cdf(-half / s);
        assert!((p - exact).abs() < 1e-12, "{p} vs {exact}");
        // Nearly singular: the 2-D integral tends to the same value.
        let q = disk_probability(mean, [[c + 1e-14, c], [c, c + 1e-14]], 0.1);
        assert!((q - exact).abs() < 1e-6, "{q} vs {exact}");
    }

    #[test]
    fn dropped_tails_change_an_interval_by_less_than_1e_17() {
        // Against the difference of the full CDFs (smaller tails subtracted), over ends from
        // deep in one tail to deep in the other.
        let full = |zl: f64, zh: f64| {
            if zl > 0.0 {
                normal_cdf(-zl) - normal_cdf(-zh)
            } else {
                normal_cdf(zh) - normal_cdf(zl)
            }
        };
        for i in 0..=120 {
            for j in i..=120 {
                let (zl, zh) = (-15.0 + 0.25 * i as f64, -15.0 + 0.25 * j as f64);
                let p = normal_interval(0.0, 1.0, zl, zh);
                let want = if zh <= zl { 0.0 } else { full(zl, zh) };
                assert!((p - want).abs() < 1e-17, "[{zl}, {zh}]: {p} vs {want}");
            }
        }
    }

    #[test]
    fn point_mass_is_an_indicator() {
        assert_eq!(disk_probability([0.05, 0.05], [[0.0; 2]; 2], 0.1), 1.0);
        assert_eq!(disk_probability([0.08, 0.08], [[0.0; 2]; 2], 0.1), 0.0);
    }

    #[test]
    fn far_tails_stay_accurate() {
        // 30 σ away: beyond the 12 σ window, whose mass (< 1e-32) is dropped: exactly 0.
        let p = disk_probability([0.4, 0.0], [[1e-4, 0.0], [0.0, 1e-4]], 0.1);
        assert_eq!(p, 0.0);
        // 5 σ from the edge: the tail mass Φ(−5) = 2.87e-7, to a few digits despite its size.
        let p = disk_probability([0.15, 0.0], [[1e-4, 0.0], [0.0, 1e-12]], 0.1);
        assert!((p / normal_cdf(-5.0) - 1.0).abs() < 1e-3, "{p}");
        let q = disk_probability([0.0, 0.0], [[1e-8, 0.0], [0.0, 1e-8]], 0.1);
        assert_eq!(q, 1.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn agrees_with_a_polar_product_rule(
            mx in -0.2f64..0.2, my in -0.2f64..0.2,
            s1 in 0.005f64..0.3, s2 in 0.005f64..0.3, rho in -0.95f64..0.95,
        ) {
            let cov = [[s1 * s1, rho * s1 * s2], [rho * s1 * s2, s2 * s2]];
            let p = disk_probability([mx, my], cov, 0.1);
            let reference = polar_reference([mx, my], cov, 0.1);
            prop_assert!((p - reference).abs() < 1e-8, "{} vs {}", p, reference);
        }
    }
}
