//! Planar vector helpers and a small real-root finder for polynomials of low degree.

use nalgebra::{Matrix2, Vector2};

/// A planar vector (m, m/s, or unitless, as documented at each use).
pub type Vec2 = Vector2<f64>;

/// `v⊥`: `v` rotated counter-clockwise by π/2, so that `v × u = v⊥ᵀ u` (paper, Sec. I).
#[inline]
pub fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// The planar cross product `a × b = a_x b_y − a_y b_x` (a scalar, paper Sec. I).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The unit vector at polar angle `angle` (rad).
#[inline]
pub fn unit(angle: f64) -> Vec2 {
    Vec2::new(angle.cos(), angle.sin())
}

/// Counter-clockwise rotation matrix `R(angle)` (NOTES §0).
#[inline]
pub fn rotation(angle: f64) -> Matrix2<f64> {
    let (s, c) = angle.sin_cos();
    Matrix2::new(c, -s, s, c)
}

/// Wrap an angle to `(−π, π]`.
pub fn wrap_angle(angle: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = angle.rem_euclid(two_pi);
    if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

/// Bisection stops when the bracket is this narrow relative to its scale: close to the
/// spacing of `f64` near the root, so roots are as exact as the function evaluations allow.
const ROOT_RELATIVE_TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// Evaluate the polynomial `Σ coeffs[k] x^k` by Horner's rule.
pub fn poly_eval(coeffs: &[f64], x: f64) -> f64 {
    coeffs.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

fn poly_derivative(coeffs: &[f64]) -> Vec<f64> {
    coeffs
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, &c)| c * k as f64)
        .collect()
}

/// Find a root of a continuous `f` on `[lo, hi]` given `f(lo)` and `f(hi)` of opposite signs
/// (or one of them zero), by bisection to the precision of `f64`.
pub fn bisect(mut f: impl FnMut(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let mut f_lo = f(lo);
    if f_lo == 0.0 {
        return lo;
    }
    if f(hi) == 0.0 {
        return hi;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (hi - lo) <= ROOT_RELATIVE_TOLERANCE * mid.abs().max(1e-300) || mid == lo || mid == hi {
            return mid;
        }
        let f_mid = f(mid);
        if f_mid == 0.0 {
            return mid;
        }
        if (f_mid < 0.0) == (f_lo < 0.0) {
            lo = mid;
            f_lo = f_mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Iteration cap of [`monotone_root`]: safeguarded Newton halves the bracket at worst, and 200
/// halvings exhaust any `f64` bracket; Newton itself converges in well under 10.
const MAX_ROOT_ITERATIONS: usize = 200;

/// The most roots [`cubic_roots_in`] can report before de-duplication: a sign-change root and
/// an exact zero per monotone piece (3 pieces), a zero at `hi` and two touching extrema.
const MAX_CUBIC_ROOTS: usize = 9;

/// Real roots of a polynomial of degree ≤ 3 in an interval, ascending; no heap allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicRoots {
    roots: [f64; MAX_CUBIC_ROOTS],
    len: usize,
}

impl CubicRoots {
    fn push(&mut self, x: f64) {
        if self.len < MAX_CUBIC_ROOTS {
            self.roots[self.len] = x;
            self.len += 1;
        }
    }

    /// The roots, ascending.
    pub fn as_slice(&self) -> &[f64] {
        &self.roots[..self.len]
    }
}

/// `p(x)` and `p′(x)` of a cubic `Σ c[k] x^k` by Horner's rule.
#[inline]
fn cubic_eval_with_derivative(c: &[f64; 4], x: f64) -> (f64, f64) {
    let f = ((c[3] * x + c[2]) * x + c[1]) * x + c[0];
    let df = (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
    (f, df)
}

/// `p(x)` of a cubic by Horner's rule (the same operations as [`poly_eval`]).
#[inline]
fn cubic_eval(c: &[f64; 4], x: f64) -> f64 {
    ((c[3] * x + c[2]) * x + c[1]) * x + c[0]
}

/// The root of a cubic in `[a, b]`, on which it is monotone with `f(a)`, `f(b)` of opposite
/// signs: Newton's method safeguarded by the bracket (a step leaving it bisects instead), to
/// the precision of `f64` ([`ROOT_RELATIVE_TOLERANCE`]), as exact as bisection in a handful of
/// evaluations.
fn monotone_root(c: &[f64; 4], mut a: f64, mut b: f64, fa: f64) -> f64 {
    let negative_at_a = fa < 0.0;
    let mut x = 0.5 * (a + b);
    for _ in 0..MAX_ROOT_ITERATIONS {
        let (f, df) = cubic_eval_with_derivative(c, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == negative_at_a {
            a = x;
        } else {
            b = x;
        }
        let newton = x - f / df;
        let next = if newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        let scale = ROOT_RELATIVE_TOLERANCE * next.abs().max(1e-300);
        if (next - x).abs() <= scale || (b - a) <= scale || next == a || next == b {
            return next;
        }
        x = next;
    }
    x
}

/// The sign of a cubic `Σ c[k] x^k` on all of `[a, b]` when it is certain: the Taylor bound
/// `|p(m + t) − p(m)| ≤ |p′(m)|r + |p″(m)/2|r² + |c₃|r³` (`m` the midpoint, `r` the half-width)
/// below `|p(m)|`, with room for rounding (`CERTAIN_SIGN_ROOM` of the terms' size) and for
/// [`cubic_roots_in`]'s touching tolerance, so that it finds no root in `[a, b]` either.
/// `Some(true)` for positive, `Some(false)` for negative, `None` when not certain.
pub fn cubic_sign_on(c: &[f64; 4], a: f64, b: f64) -> Option<bool> {
    let m = 0.5 * (a + b);
    let r = 0.5 * (b - a);
    let (f, df) = cubic_eval_with_derivative(c, m);
    let half_d2 = c[2] + 3.0 * c[3] * m;
    let spread = (df.abs() + (half_d2.abs() + c[3].abs() * r) * r) * r;
    let size = c.iter().fold(0.0_f64, |acc, &x| acc.max(x.abs())) * (1.0 + m.abs() + r).powi(3);
    let room = spread + CERTAIN_SIGN_ROOM * size;
    if !(room.is_finite() && f.is_finite()) {
        return None;
    }
    if f > room {
        Some(true)
    } else if f < -room {
        Some(false)
    } else {
        None
    }
}

/// Relative room for rounding in [`cubic_sign_on`]: 10⁴ float spacings of the polynomial's
/// terms, 100× [`cubic_roots_in`]'s touching tolerance (1e-13 of the largest coefficient).
const CERTAIN_SIGN_ROOM: f64 = 1e-11;

/// Real roots of `c₀ + c₁x + c₂x²` (`c₂ ≠ 0`), ascending, by the stable formula.
fn quadratic_roots(c0: f64, c1: f64, c2: f64) -> ([f64; 2], usize) {
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 || !disc.is_finite() {
        return ([0.0; 2], 0);
    }
    let h = -0.5 * (c1 + c1.signum() * disc.sqrt());
    if h == 0.0 {
        return ([0.0; 2], 1); // c₀ = c₁ = 0: the double root 0
    }
    let (r1, r2) = (h / c2, c0 / h);
    ([r1.min(r2), r1.max(r2)], 2)
}

/// All real roots in `[lo, hi]` of the polynomial `Σ c[k] x^k` of degree ≤ 3, ascending, with
/// the semantics of [`poly_roots_in`] and no heap allocation: the monotone pieces come from
/// the derivative's closed-form roots, each sign change is found by [`monotone_root`], and a
/// critical point where the polynomial touches zero within rounding is a (double) root.
pub fn cubic_roots_in(c: [f64; 4], lo: f64, hi: f64) -> CubicRoots {
    cubic_roots_in_where(c, lo, hi, |_, _| true)
}

/// [`cubic_roots_in`] restricted to the monotone pieces `[a, b]` of `[lo, hi]` for which
/// `wanted(a, b)` holds (a touching extremum `x` counts as the piece `[x, x]`): the roots
/// reported are exactly those [`cubic_roots_in`] finds in the wanted pieces, bit for bit (the
/// pieces, their ends and the root iteration are the same), and the rest are not computed.
pub fn cubic_roots_in_where(
    c: [f64; 4],
    lo: f64,
    hi: f64,
    wanted: impl Fn(f64, f64) -> bool,
) -> CubicRoots {
    let mut out = CubicRoots {
        roots: [0.0; MAX_CUBIC_ROOTS],
        len: 0,
    };
    let degree = c.iter().rposition(|&x| x != 0.0).unwrap_or(0);
    if degree == 0 || lo > hi || lo.is_nan() || hi.is_nan() {
        return out;
    }
    let scale = c[..=degree].iter().fold(0.0_f64, |m, &x| m.max(x.abs()));
    // Critical points: roots of p′ = c₁ + 2c₂x + 3c₃x².
    let (critical, n_critical) = match degree {
        3 => quadratic_roots(c[1], 2.0 * c[2], 3.0 * c[3]),
        2 => ([-c[1] / (2.0 * c[2]), 0.0], 1),
        _ => ([0.0; 2], 0),
    };
    let critical = &critical[..n_critical];
    let mut knots = [lo, hi, hi, hi];
    let mut n_knots = 1;
    for &x in critical {
        if x > lo && x < hi {
            knots[n_knots] = x;
            n_knots += 1;
        }
    }
    knots[n_knots] = hi;
    n_knots += 1;
    for w in knots[..n_knots].windows(2) {
        let (a, b) = (w[0], w[1]);
        if !wanted(a, b) {
            continue;
        }
        let (fa, fb) = (cubic_eval(&c, a), cubic_eval(&c, b));
        if fa == 0.0 {
            out.push(a);
        }
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            out.push(monotone_root(&c, a, b, fa));
        }
    }
    if wanted(hi, hi) && cubic_eval(&c, hi) == 0.0 {
        out.push(hi);
    }
    let touch = 1e-13 * scale;
    for &x in critical {
        if x >= lo
            && x <= hi
            && wanted(x, x)
            && cubic_eval(&c, x).abs() <= touch * (1.0 + x.abs().powi(degree as i32))
        {
            out.push(x);
        }
    }
    let roots = &mut out.roots[..out.len];
    roots.sort_unstable_by(|a, b| a.total_cmp(b));
    let mut kept = 0;
    for i in 0..roots.len() {
        if kept == 0 || (roots[i] - roots[kept - 1]).abs() > 1e-12 * (1.0 + roots[kept - 1].abs()) {
            roots[kept] = roots[i];
            kept += 1;
        }
    }
    out.len = kept;
    out
}

/// All real roots in `[lo, hi]` of the polynomial `Σ coeffs[k] x^k`, ascending.
///
/// Exact splitting into monotone pieces at the roots of the derivative (recursively), then
/// bisection on each piece with a sign change; so no root is missed for any degree, and
/// double roots are found as the extrema where the polynomial touches zero within rounding.
/// A polynomial that vanishes identically has no isolated roots and yields none. Degree ≤ 3
/// goes to [`cubic_roots_in`].
pub fn poly_roots_in(coeffs: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let degree = coeffs.iter().rposition(|&x| x != 0.0).unwrap_or(0);
    if degree <= 3 {
        let mut c = [0.0; 4];
        for (slot, &x) in c.iter_mut().zip(coeffs) {
            *slot = x;
        }
        return cubic_roots_in(c, lo, hi).as_slice().to_vec();
    }
    let mut c: Vec<f64> = coeffs.to_vec();
    while c.last().is_some_and(|&x| x == 0.0) {
        c.pop();
    }
    if c.len() <= 1 || lo > hi {
        return Vec::new();
    }
    let scale = c.iter().fold(0.0_f64, |m, &x| m.max(x.abs()));
    let critical = poly_roots_in(&poly_derivative(&c), lo, hi);
    let mut knots = Vec::with_capacity(critical.len() + 2);
    knots.push(lo);
    knots.extend(critical.iter().copied().filter(|&x| x > lo && x < hi));
    knots.push(hi);
    let mut roots: Vec<f64> = Vec::new();
    let touch = 1e-13 * scale;
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (fa, fb) = (poly_eval(&c, a), poly_eval(&c, b));
        if fa == 0.0 {
            roots.push(a);
        }
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            roots.push(bisect(|x| poly_eval(&c, x), a, b));
        }
    }
    if poly_eval(&c, hi) == 0.0 {
        roots.push(hi);
    }
    // Double roots: a critical point where the polynomial touches zero.
    for &x in &critical {
        if poly_eval(&c, x).abs() <= touch * (1.0 + x.abs().powi(c.len() as i32 - 1)) {
            roots.push(x);
        }
    }
    roots.sort_by(|a, b| a.total_cmp(b));
    roots.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * (1.0 + b.abs()));
    roots
}

/// Golden-section search for a maximum of `f` on `[a, b]` to width `tol`; returns the
/// maximiser. Exact for unimodal `f`, a local maximum otherwise.
pub fn golden_section_max(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    golden_section_min(|x| -f(x), a, b, tol)
}

/// Golden-section search for a minimum of `f` on `[a, b]` to width `tol`; returns the
/// minimiser.
pub fn golden_section_min(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    // 200 iterations shrink any bracket by 0.618²⁰⁰ ≈ 1e-42: a guard against a `tol` below
    // the bracket's rounding, never reached otherwise.
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - ratio * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + ratio * (b - a);
            fd = f(d);
        }
    }
    if fc <= fd {
        c
    } else {
        d
    }
}

/// [`golden_section_min`] from comparisons alone: `le(c, d)` says whether `f(c) ≤ f(d)`, the
/// only use the section makes of `f`. The same steps in the same arithmetic, so the same answer
/// bit for bit where `le` answers as the values would; for a caller that knows the order of
/// some pairs without evaluating `f` (a function known to be monotone on a range).
pub fn golden_section_by(
    mut le: impl FnMut(f64, f64) -> bool,
    mut a: f64,
    mut b: f64,
    tol: f64,
) -> f64 {
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    // The same cap as `golden_section_min`'s.
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        if le(c, d) {
            b = d;
            d = c;
            c = b - ratio * (b - a);
        } else {
            a = c;
            c = d;
            d = a + ratio * (b - a);
        }
    }
    if le(c, d) {
        c
    } else {
        d
    }
}

/// Iteration cap of [`brent_min`]: every second step at worst is a golden-section step, which
/// shrinks the bracket by 0.618, so 400 steps shrink any bracket by 0.618²⁰⁰ ≈ 1e-42 (as
/// [`golden_section_min`]'s cap); Brent's parabolic steps take well under 20 on smooth functions.
const MAX_BRENT_ITERATIONS: usize = 400;

/// A point of a function: the argument and its value (`+∞` where the function is undefined).
pub type Point = (f64, f64);

/// Brent's minimisation (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973,
/// ch. 5): parabolic steps through the three best points, golden-section steps where a
/// parabola is not trusted (a non-finite value among them, a step leaving the bracket or
/// longer than half the step before last). `a` and `b` bracket, with `x` between them and
/// `f(x)` no larger than `f(a)`, `f(b)` (values of `+∞` count as undefined there); their values
/// seed the first parabola, so `f` is not evaluated at them again. Stops when the best point
/// is within `tol` of both ends of the bracket: for a unimodal `f` the minimiser is within
/// `tol` of the returned point (as [`golden_section_min`]'s bracket of width `tol`), a local
/// minimum otherwise. Returns the best point evaluated (or `x` itself).
pub fn brent_min(mut f: impl FnMut(f64) -> f64, a: Point, x: Point, b: Point, tol: f64) -> Point {
    // (3 − √5)/2: the golden section of the larger part of the bracket.
    let golden = 0.5 * (3.0 - 5f64.sqrt());
    let (lo, hi) = if a.0 <= b.0 { (a, b) } else { (b, a) };
    let (mut a, mut b) = (lo.0, hi.0);
    let (mut x, mut fx) = x;
    // w: the second-best point, v: the previous w; seeded with the bracket's better end.
    let ((mut w, mut fw), (mut v, mut fv)) = if lo.1 <= hi.1 { (lo, hi) } else { (hi, lo) };
    // d: the last step, e: the step before it (a parabolic step must be shorter than e/2).
    let (mut d, mut e) = (0.0_f64, b - a);
    for _ in 0..MAX_BRENT_ITERATIONS {
        let xm = 0.5 * (a + b);
        // Half the tolerance, with room for the float spacing at x so steps always move.
        let tol1 = 0.5 * tol + 2.0 * f64::EPSILON * x.abs();
        let tol2 = 2.0 * tol1;
        if !(x - xm).abs().is_finite() || (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut parabolic = false;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let previous = e;
            // NaN (from an infinite value) fails every comparison: a golden step.
            if p.abs() < (0.5 * q * previous).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                parabolic = true;
            }
        }
        if !parabolic {
            e = if x >= xm { a - x } else { b - x };
            d = golden * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic xorshift in [0, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The least value on a dense grid of `[a, b]` and where it is.
    fn dense_min(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
        let n = 200_000;
        (0..=n)
            .map(|i| a + (b - a) * i as f64 / n as f64)
            .map(|x| (x, f(x)))
            .fold((a, f64::INFINITY), |m, p| if p.1 < m.1 { p } else { m })
    }

    /// Brent's minimum agrees with a dense scan on unimodal functions of several kinds
    /// (smooth, a kink, a minimum at a feasible range's end with `+∞` beyond it, flat-bottomed
    /// quartics), and it takes far fewer evaluations than golden section on smooth ones.
    #[test]
    fn brent_agrees_with_dense_scan_on_unimodal_functions() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let tol = 1e-9;
        for trial in 0..400 {
            let m = uniform(&mut state) * 2.0 - 1.0;
            let k = 0.1 + 10.0 * uniform(&mut state);
            let end = m + 0.05 + uniform(&mut state); // feasible range ends here
            let kind = trial % 4;
            let f = |x: f64| match kind {
                0 => k * (x - m).powi(2) + (3.0 * (x - m)).sin().powi(2) * 0.1,
                1 => k * (x - m).abs() + 0.3 * (x - m).max(0.0),
                2 if x > end => f64::INFINITY,
                2 => -k * x + 0.2 * x * x,
                _ => k * (x - m).powi(4) + 0.01 * (x - m).powi(2),
            };
            let (a, b) = (-1.5, 2.5);
            // A bracketing interior point: the best of a coarse grid (as the planner's samples).
            let x0 = (1..40)
                .map(|i| a + (b - a) * i as f64 / 40.0)
                .min_by(|p, q| f(*p).total_cmp(&f(*q)))
                .unwrap();
            let calls = std::cell::Cell::new(0);
            let counted = |x: f64| {
                calls.set(calls.get() + 1);
                f(x)
            };
            let (x, fx) = brent_min(counted, (a, f(a)), (x0, f(x0)), (b, f(b)), tol);
            let (xs, fs) = dense_min(&f, a, b);
            let grid = (b - a) / 200_000.0;
            assert!(fx == f(x), "value returned is f(x)");
            assert!(
                fx <= fs + 1e-9 * (1.0 + fs.abs()),
                "kind {kind}: {fx} above scan {fs}"
            );
            assert!(
                (x - xs).abs() <= grid + tol,
                "kind {kind}: {x} vs scan {xs}"
            );
            // Where the minimum is a kink or a range's end, it is placed to the tolerance; a
            // smooth minimum only as well as the values resolve it (f(x) at f's rounding).
            let (exact, kinked) = match kind {
                1 => (m, true),
                2 => (end.min(2.5 * k), end < 2.5 * k), // -k x + 0.2 x² falls up to x = 2.5 k
                _ => (m, false),
            };
            if kinked {
                assert!((x - exact).abs() <= tol, "kind {kind}: {x} vs {exact}");
            } else {
                assert!(
                    fx <= f(exact) + 1e-14 * (1.0 + fx.abs()),
                    "kind {kind}: {fx} vs {}",
                    f(exact)
                );
            }
            assert!(
                calls.get() < MAX_BRENT_ITERATIONS,
                "{} evaluations",
                calls.get()
            );
            if kind == 0 {
                assert!(calls.get() <= 25, "smooth: {} evaluations", calls.get());
            }
        }
    }

    /// The comparison form of golden section gives `golden_section_min`'s answer bit for bit.
    #[test]
    fn golden_section_by_comparisons_is_golden_section() {
        let mut state = 0x51_7cc1_b727_220a_u64;
        for _ in 0..300 {
            let m = uniform(&mut state) * 4.0 - 2.0;
            let end = m + uniform(&mut state) - 0.3;
            let f = |x: f64| {
                if x > end {
                    f64::INFINITY
                } else {
                    (x - m).powi(2) + (5.0 * x).sin() * 0.1
                }
            };
            let (a, b) = (-3.0, 3.0);
            let tol = 10f64.powf(-3.0 - 9.0 * uniform(&mut state));
            let by = golden_section_by(|c, d| f(c) <= f(d), a, b, tol);
            assert_eq!(by.to_bits(), golden_section_min(f, a, b, tol).to_bits());
        }
    }

    /// On a bumpy function Brent's answer is a local minimum within its bracket: no lower
    /// value a tolerance either side, and never above the bracket's seed values.
    #[test]
    fn brent_finds_a_local_minimum_of_a_bumpy_function() {
        let f = |x: f64| (x - 0.3).powi(2) + 0.02 * (40.0 * x).sin();
        let tol = 1e-9;
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..200 {
            let a = uniform(&mut state) * 2.0 - 1.0;
            let b = a + 0.01 + uniform(&mut state);
            let x0 = a + (b - a) * (0.1 + 0.8 * uniform(&mut state));
            if f(x0) > f(a) || f(x0) > f(b) {
                continue; // not a bracket
            }
            let (x, fx) = brent_min(f, (a, f(a)), (x0, f(x0)), (b, f(b)), tol);
            assert!(x >= a && x <= b && fx <= f(x0));
            // A local minimum, or the bracket's end where the function still falls.
            let interior = x - a > 2.0 * tol && b - x > 2.0 * tol;
            if interior {
                let slope = 2.0 * (x - 0.3) + 0.8 * (40.0 * x).cos();
                let curvature = 2.0 - 32.0 * (40.0 * x).sin();
                assert!(curvature > 0.0, "not a minimum at {x}");
                assert!(
                    slope.abs() * 1e-3 <= 1e-4 + curvature * 2.0 * tol * 1e-3,
                    "slope {slope} at {x}"
                );
            }
            let (_, fs) = dense_min(&f, (x - 1e-3).max(a), (x + 1e-3).min(b));
            assert!(fx <= fs + 1e-12, "{fx} above the scan near it {fs}");
        }
    }

    #[test]
    fn cubic_roots_are_found_in_order() {
        // (x - 1)(x + 2)(x - 0.5) = x³ + 0.5x² − 2.5x + 1
        let r = poly_roots_in(&[1.0, -2.5, 0.5, 1.0], -10.0, 10.0);
        assert_eq!(r.len(), 3);
        for (got, want) in r.iter().zip([-2.0, 0.5, 1.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    /// The allocation-free cubic solver against cubics with known roots, and every sign
    /// change on a fine grid is one of its roots (a deterministic sweep of scales and spreads).
    #[test]
    fn cubic_roots_match_known_roots_and_every_sign_change() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..500 {
            let roots = [next() * 5.0, next() * 5.0, next() * 5.0];
            let k = next() * 3.0 + 0.01;
            let [a, b, c] = roots;
            // k (x − a)(x − b)(x − c)
            let coeffs = [
                -k * a * b * c,
                k * (a * b + b * c + a * c),
                -k * (a + b + c),
                k,
            ];
            let found = cubic_roots_in(coeffs, -6.0, 6.0);
            for r in roots {
                let near = found
                    .as_slice()
                    .iter()
                    .any(|x| (x - r).abs() < 1e-6 * (1.0 + r.abs()));
                let close_pair = roots.iter().filter(|&&o| (o - r).abs() < 1e-3).count() > 1;
                assert!(near || close_pair, "{r} not in {:?}", found.as_slice());
            }
            let grid = 2000;
            for i in 0..grid {
                let (x0, x1) = (
                    -6.0 + 12.0 * i as f64 / grid as f64,
                    -6.0 + 12.0 * (i + 1) as f64 / grid as f64,
                );
                if poly_eval(&coeffs, x0) * poly_eval(&coeffs, x1) < 0.0 {
                    assert!(
                        found.as_slice().iter().any(|&x| x >= x0 && x <= x1),
                        "sign change in [{x0}, {x1}] missed: {:?}",
                        found.as_slice()
                    );
                }
            }
        }
    }

    #[test]
    fn double_root_is_found() {
        // (x - 3)² = x² − 6x + 9
        let r = poly_roots_in(&[9.0, -6.0, 1.0], 0.0, 5.0);
        assert_eq!(r.len(), 1);
        assert!((r[0] - 3.0).abs() < 1e-6);
    }

    #[test]
    fn perp_makes_cross_a_dot() {
        let v = Vec2::new(0.3, -1.2);
        let u = Vec2::new(2.0, 0.7);
        assert!((cross(v, u) - perp(v).dot(&u)).abs() < 1e-15);
    }

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
    }
}
