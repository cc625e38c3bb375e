//! The arm's side of the hit-time proof ([`super::task_bound`]) with the bat's exact geometry
//! and the swing's directions (issue 10 item 2): for the normals `n̂` of an arc, the most
//! normal batting velocity `v_bn⁻ = (J₁ᵀn̂)θ̇₁ + (J₂ᵀn̂)θ̇₂` any pose and swing can give, or
//! that no pose exists.
//!
//! **Geometry.** A contact point `p` with inward normal `n̂` has `h = n̂ᵀp` and
//! `t = n̂⊥ᵀp` (`n̂⊥` the normal turned by +π/2). IK branch `b` (eq. (20)) puts joint 2 at
//! `l₁l̂₁ = h n̂ + σ S n̂⊥` with `S = √(l₁² − h²)` (`σ = −1` for branch 0, `+1` for branch 1)
//! and the bat along `l̂₂ = −f n̂⊥` (`f` the face's sign), so the bat distance is
//! `a = l̂₂ᵀ(p − l₁l̂₁) = −f(t − σS)`, which (18) puts in `(l₂, l₂ + l_b]`; the joint angles
//! are `θ₁ = φ + σβ` and `θ₂ = −fπ/2 − σβ` (`φ` the polar angle of `n̂`, `β = acos(h/l₁)`),
//! both in their ranges. The Jacobian's normal row is `J₁ᵀn̂ = −t` and `J₂ᵀn̂ = f a`.
//!
//! **Swing.** Per joint, with the speed change `u = θ̇ − θ̇⁰` and the displacement beyond
//! coasting `e = Δθ − θ̇⁰D` (module [`crate::motion`]): `eu > 0`, `2e/u ≥ |u|/δ` and
//! `e/u ≤ D − |u|/(2δ)` (the constraints `U₁ ≥ L₁`, `U₃ ≥ L₁` for joint 1 and `U₂ ≥ L₂`,
//! `U₃ ≥ L₂` for joint 2 of eq. (31), NOTES §3), so `u` has the sign of `e` and
//! `2|e|/(D + √(D² − 2|e|/δ)) ≤ |u| ≤ √(2δ|e|)`; then `|θ̇| ≤ ω` and, from a moving start,
//! `θ̇ θ̇⁰ ≥ 0`. The two joints are bounded independently (a relaxation: the velocity line
//! and the joint timing tie them).
//!
//! **Object.** The contact point is `p = o_o + r_o` with `n̂ᵀr_o ∈ [−r, −w]` (`r` the
//! bounding radius, `w` the centre of mass's least distance to the boundary: the object lies
//! on the inward side of its tangent at the contact) and `|n̂⊥ᵀr_o| ≤ √(r² − w²)`; for a
//! circle `p = o_o − r n̂` exactly.
//!
//! Every quantity is bounded by interval arithmetic over the arc's normals, so the result is
//! an upper bound over every normal of the arc, contact, branch and swing.

use crate::arm::ArmParams;
use crate::math::{cross, Vec2};
use crate::motion::ArmStart;
use crate::shapes::ObjectShape;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Relative tolerance (of each comparison's scale) by which a geometric or swing condition must
/// fail before a branch counts as impossible: the planner's IK and swing constraints are
/// computed in floating point (relative error ~1e-15), so 1e-9 keeps the proof conservative.
const GEOMETRY_SLACK: f64 = 1e-9;

/// The most error (rad) of [`fast_atan2`]: Abramowitz and Stegun 4.4.49 bound its polynomial's
/// error by 2e-8 rad; 1e-6 leaves room for rounding (checked on a dense grid in the tests).
const ANGLE_SLACK: f64 = 1e-6;

/// `atan2(y, x)` (rad, in `[−π, π]`) to within [`ANGLE_SLACK`], without libm: the proof's
/// angles are widened by that much, and this runs a few times per bound (issue 10's
/// instruction counts). 0 for `(0, 0)`.
pub(super) fn fast_atan2(y: f64, x: f64) -> f64 {
    // Abramowitz and Stegun 4.4.49: atan z = z(1 + Σ a_2k z^2k) on [0, 1], |error| ≤ 2e-8.
    const A: [f64; 8] = [
        -0.333_331_452_8,
        0.199_935_508_5,
        -0.142_088_994_4,
        0.106_562_639_3,
        -0.075_289_640_0,
        0.042_909_613_8,
        -0.016_165_736_7,
        0.002_866_225_7,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    let (num, den) = if ay <= ax { (ay, ax) } else { (ax, ay) };
    if den.is_nan() || den <= 0.0 {
        return 0.0;
    }
    let z = num / den;
    let z2 = z * z;
    let poly = A.iter().rev().fold(0.0, |acc, a| acc * z2 + a);
    let atan = z * (1.0 + z2 * poly);
    let mut r = if ay <= ax { atan } else { FRAC_PI_2 - atan };
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// `⌊x⌋` for the small angles' turn counts here, without libm's call (`f64::floor` is a call
/// on this target); exact for `|x| < 2⁵²`, `f64::floor` beyond.
fn floor(x: f64) -> f64 {
    if x.abs() < 4.0e15 {
        let i = x as i64 as f64;
        if i > x {
            i - 1.0
        } else {
            i
        }
    } else {
        x.floor()
    }
}

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Span {
    /// The least value.
    pub lo: f64,
    /// The greatest value.
    pub hi: f64,
}

impl Span {
    /// `[lo, hi]` (the caller orders them).
    pub fn new(lo: f64, hi: f64) -> Self {
        Span { lo, hi }
    }

    /// `[a, b]` or `[b, a]`, whichever is ordered.
    fn ordered(a: f64, b: f64) -> Self {
        Span::new(a.min(b), a.max(b))
    }

    /// `{x + y}`.
    fn add(self, o: Span) -> Span {
        Span::new(self.lo + o.lo, self.hi + o.hi)
    }

    /// `{x + k}`.
    fn shift(self, k: f64) -> Span {
        Span::new(self.lo + k, self.hi + k)
    }

    /// `{k x}`.
    fn scale(self, k: f64) -> Span {
        Span::ordered(self.lo * k, self.hi * k)
    }

    /// Widened by `eps` on both sides.
    fn widen(self, eps: f64) -> Span {
        Span::new(self.lo - eps, self.hi + eps)
    }

    /// The common part with `[lo, hi]`, if any.
    fn meet(self, lo: f64, hi: f64) -> Option<Span> {
        let s = Span::new(self.lo.max(lo), self.hi.min(hi));
        (s.lo <= s.hi).then_some(s)
    }

    /// The least interval holding both.
    fn hull(self, o: Span) -> Span {
        Span::new(self.lo.min(o.lo), self.hi.max(o.hi))
    }

    /// `max {x y}` over both intervals (at a corner: the product is bilinear).
    fn max_product(self, o: Span) -> f64 {
        (self.lo * o.lo)
            .max(self.lo * o.hi)
            .max(self.hi * o.lo)
            .max(self.hi * o.hi)
    }

    /// `{x²}`.
    fn square(self) -> Span {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Span::new(0.0, a.max(b))
        } else {
            Span::ordered(a, b)
        }
    }
}

/// The unit normals from `from` counter-clockwise to `to`, less than π apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct NormalArc {
    from: Vec2,
    to: Vec2,
}

impl NormalArc {
    /// The directions of a box of `D` with these corners that does not hold the origin: a
    /// line through the origin separates them, so they span less than π, from and to two
    /// corners (the most clockwise and the most counter-clockwise).
    pub fn of_box(corners: &[Vec2; 4]) -> Self {
        let (mut from, mut to) = (corners[0], corners[0]);
        for d in &corners[1..] {
            if cross(from, *d) < 0.0 {
                from = *d;
            }
            if cross(to, *d) > 0.0 {
                to = *d;
            }
        }
        NormalArc {
            from: from.normalize(),
            to: to.normalize(),
        }
    }

    /// Whether the direction of `u` lies on the arc.
    fn holds(&self, u: Vec2) -> bool {
        cross(self.from, u) >= 0.0 && cross(u, self.to) >= 0.0
    }

    /// `{n̂ᵀv}` over the arc's normals: the ends' values, and `±|v|` where `±v` points into it.
    pub fn dot_span(&self, v: Vec2) -> Span {
        let mut s = Span::ordered(self.from.dot(&v), self.to.dot(&v));
        if self.holds(v) {
            s.hi = v.norm();
        }
        if self.holds(-v) {
            s.lo = -v.norm();
        }
        s
    }

    /// The polar angles of the arc's normals (rad), from that of `from` on.
    fn polar(&self) -> Span {
        let lo = fast_atan2(self.from.y, self.from.x);
        let width = if self.from == self.to {
            0.0
        } else {
            fast_atan2(cross(self.from, self.to), self.from.dot(&self.to)).max(0.0)
        };
        Span::new(lo, lo + width).widen(2.0 * ANGLE_SLACK)
    }
}

/// The fixed inputs of the arm's side at one hit time.
#[derive(Debug, Clone, Copy)]
pub(super) struct SwingBound {
    /// `l₁` (m).
    l1: f64,
    /// `l₂` (m).
    l2: f64,
    /// `l₂ + l_b` (m).
    l2_lb: f64,
    /// The face's sign `f` ([`crate::arm::Face::sign`]).
    face: f64,
    /// Θ₁ and Θ₂ (rad).
    ranges: [[f64; 2]; 2],
    /// The swing's start state.
    start: ArmStart,
    /// `D = τ_max − τ_p` (s).
    time: f64,
    /// `ω_k` (rad/s).
    omega: [f64; 2],
    /// `δ_k` (rad/s²).
    delta: [f64; 2],
    /// `r`: the object's bounding radius (m).
    radius: f64,
    /// `w`: the least distance from the centre of mass to the boundary (m).
    inner: f64,
    /// `√(r² − w²)`: the most `|n̂⊥ᵀr_o|` (m), also the most lever `|r_o × n̂|` of the spin.
    tangential: f64,
}

/// `w` of [`SwingBound`]: a lower bound of the distance from the centre of mass (the body
/// frame's origin) to the boundary of the convex shape the bat touches (m), 0 where the
/// origin is not inside.
pub(super) fn inner_radius(shape: &ObjectShape) -> f64 {
    match shape {
        ObjectShape::Circle(c) => c.radius,
        ObjectShape::Ellipse(e) => e.semi_axes[0].min(e.semi_axes[1]),
        ObjectShape::Polygon(p) => {
            // The hull is counter-clockwise: the origin's signed distance to each edge's line.
            let n = p.hull.len();
            let least = (0..n)
                .map(|i| {
                    let (a, b) = (p.hull[i], p.hull[(i + 1) % n]);
                    let edge = b - a;
                    let len = edge.norm();
                    if len > 0.0 {
                        crate::math::cross(edge, -a) / len
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min);
            if least.is_finite() {
                least.max(0.0)
            } else {
                0.0
            }
        }
    }
}

impl SwingBound {
    /// The arm's side for `arm`, a swing from `start` with `time` (s) available, and an object
    /// of bounding radius `radius` (m) and inner radius `inner` (m) ([`inner_radius`]).
    pub fn new(arm: &ArmParams, start: ArmStart, time: f64, radius: f64, inner: f64) -> Self {
        let inner = inner.clamp(0.0, radius);
        SwingBound {
            l1: arm.l1,
            l2: arm.l2,
            l2_lb: arm.l2 + arm.lb,
            face: arm.face().sign(),
            ranges: [arm.theta1_range, arm.theta2_range],
            start,
            time,
            omega: arm.velocity_limits,
            delta: arm.acceleration_limits,
            radius,
            inner,
            tangential: (radius * radius - inner * inner).max(0.0).sqrt(),
        }
    }

    /// The most lever `|r_o × n̂|` (m) the object's spin acts through.
    pub fn spin_lever(&self) -> f64 {
        self.tangential
    }

    /// An upper bound of `v_bn⁻` (m/s) over every normal of `arc`, every contact with such a
    /// normal of the object with its centre at `position`, every IK branch and every swing;
    /// `None` where no branch has a pose for any of them (module docs).
    pub fn most_normal_speed(&self, arc: &NormalArc, position: Vec2) -> Option<f64> {
        let length_eps = GEOMETRY_SLACK * (self.l1 + self.l2_lb + position.norm());
        // n̂ᵀo_o, and n̂⊥ᵀo_o = n̂ᵀ(o_y, −o_x).
        let along = arc.dot_span(position);
        let across = arc.dot_span(Vec2::new(position.y, -position.x));
        let h = along
            .add(Span::new(-self.radius, -self.inner))
            .widen(length_eps)
            .meet(-self.l1, self.l1)?; // (19)
        let t = across
            .add(Span::new(-self.tangential, self.tangential))
            .widen(length_eps);
        let l1_sq = self.l1 * self.l1;
        let h_sq = h.square();
        let s = Span::new(
            (l1_sq - h_sq.hi).max(0.0).sqrt(),
            (l1_sq - h_sq.lo).max(0.0).sqrt(),
        );
        // (18) first, the cheapest test: a = −f(t − σS) for σ = −1 (branch 0) and +1.
        let bat = |sigma: f64| {
            t.add(s.scale(-sigma))
                .scale(-self.face)
                .meet(self.l2 - length_eps, self.l2_lb + length_eps)
        };
        let branches = [(-1.0, bat(-1.0)), (1.0, bat(1.0))];
        if branches.iter().all(|(_, a)| a.is_none()) {
            return None;
        }
        // β = acos(h/l₁) = atan2(√(l₁² − h²), h), decreasing in h.
        let root = |h: f64| (l1_sq - h * h).max(0.0).sqrt();
        let beta = Span::new(fast_atan2(root(h.hi), h.hi), fast_atan2(root(h.lo), h.lo))
            .widen(ANGLE_SLACK + GEOMETRY_SLACK);
        let mut polar = None;
        let mut best: Option<f64> = None;
        for (sigma, a) in branches {
            let Some(a) = a else { continue };
            let theta2_raw = beta
                .scale(-sigma)
                .shift(-self.face * FRAC_PI_2)
                .widen(GEOMETRY_SLACK);
            let Some(theta2) = in_range(theta2_raw, self.ranges[1]) else {
                continue;
            };
            let polar = *polar.get_or_insert_with(|| arc.polar());
            let theta1_raw = polar.add(beta.scale(sigma)).widen(GEOMETRY_SLACK);
            let Some(theta1) = in_range(theta1_raw, self.ranges[0]) else {
                continue;
            };
            let (Some(rate1), Some(rate2)) = (self.rates(0, theta1), self.rates(1, theta2)) else {
                continue;
            };
            // v_bn⁻ = −t θ̇₁ + f a θ̇₂.
            let v = t.scale(-1.0).max_product(rate1) + a.scale(self.face).max_product(rate2);
            best = Some(best.map_or(v, |b| b.max(v)));
        }
        best
    }

    /// The joint velocities θ̇_k (rad/s) a swing can end with at an angle in `theta` (module
    /// docs), `None` where none.
    fn rates(&self, k: usize, theta: Span) -> Option<Span> {
        let (v0, omega, delta, d) = (
            self.start.theta_dot[k],
            self.omega[k],
            self.delta[k],
            self.time,
        );
        let excess = theta
            .shift(-self.start.theta[k] - v0 * d)
            .widen(GEOMETRY_SLACK);
        let limit = omega * (1.0 + GEOMETRY_SLACK);
        let mut out: Option<Span> = None;
        for sign in [1.0, -1.0] {
            // |e| on this side of zero.
            let (m_lo, m_hi) = if sign > 0.0 {
                (excess.lo.max(0.0), excess.hi)
            } else {
                ((-excess.hi).max(0.0), -excess.lo)
            };
            if m_hi <= 0.0 {
                continue;
            }
            let root = d * d - 2.0 * m_lo / delta;
            if root < -GEOMETRY_SLACK * d * d {
                continue; // not even the least excess can be covered in time
            }
            let u_lo = (1.0 - GEOMETRY_SLACK) * 2.0 * m_lo / (d + root.max(0.0).sqrt());
            let u_hi = (1.0 + GEOMETRY_SLACK) * (2.0 * delta * m_hi).sqrt();
            if u_lo > u_hi {
                continue;
            }
            let mut w = Span::new(u_lo, u_hi)
                .scale(sign)
                .shift(v0)
                .meet(-limit, limit);
            if v0 > 0.0 {
                w = w.and_then(|w| w.meet(0.0, f64::INFINITY));
            } else if v0 < 0.0 {
                w = w.and_then(|w| w.meet(f64::NEG_INFINITY, 0.0));
            }
            if let Some(w) = w {
                out = Some(out.map_or(w, |o| o.hull(w)));
            }
        }
        out
    }
}

/// The hull of the angles `x + 2πk` (any integer `k`) of `raw` that lie in `range` (rad):
/// every `k` from the least to the greatest with a common part gives one.
fn in_range(raw: Span, range: [f64; 2]) -> Option<Span> {
    let k_lo = -floor((raw.hi - range[0]) / TAU);
    let k_hi = floor((range[1] - raw.lo) / TAU);
    if k_lo.is_nan() || k_hi.is_nan() || k_lo > k_hi {
        return None;
    }
    Span::new(raw.lo + k_lo * TAU, raw.hi + k_hi * TAU).meet(range[0], range[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_is_within_its_slack_of_atan2() {
        let n = 200_000;
        let mut worst = 0.0_f64;
        for k in 0..n {
            let angle = -PI + TAU * (k as f64 + 0.5) / n as f64;
            for r in [1e-3, 1.0, 7.5] {
                let (y, x) = (r * angle.sin(), r * angle.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 0.1 * ANGLE_SLACK, "worst error {worst}");
        assert_eq!(fast_atan2(0.0, 1.0), 0.0);
        assert!((fast_atan2(0.0, -1.0) - PI).abs() < 1e-15);
    }

    #[test]
    fn floor_matches_the_library_floor() {
        for x in [-7.5, -2.0, -1e-300, 0.0, 0.3, 2.0, 6.999, 1e16, -1e16] {
            assert_eq!(floor(x), x.floor(), "{x}");
        }
        assert!(floor(f64::NAN).is_nan());
    }

    #[test]
    fn an_arc_of_box_directions_holds_every_corner() {
        let corners = [
            Vec2::new(1.0, -0.5),
            Vec2::new(1.0, 0.7),
            Vec2::new(2.0, -0.5),
            Vec2::new(2.0, 0.7),
        ];
        let arc = NormalArc::of_box(&corners);
        for c in &corners {
            assert!(arc.holds(*c), "{c:?}");
            let d = arc.dot_span(Vec2::new(0.3, -0.2));
            let v = c.normalize().dot(&Vec2::new(0.3, -0.2));
            assert!(d.lo <= v + 1e-15 && v <= d.hi + 1e-15);
        }
    }
}
