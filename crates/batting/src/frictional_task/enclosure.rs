//! Rigorous enclosures of the root curves `θ̇(ψ)` over a ψ interval, and a proof that the
//! swing is infeasible on a whole box of joint velocities: the branch-and-bound of
//! [`super::FrictionalPose::solve`] for the ballistic flight (module doc of
//! [`crate::frictional_task`], "Why no feasible arc is missed").
//!
//! **Interval arithmetic.** [`Iv`] rounds every bound outward by one float step after each
//! operation (`+ − × ÷ √` are correctly rounded in IEEE 754, so the exact result lies inside);
//! `sin`/`cos` are widened by [`TRIG_ULPS`] float steps (glibc's are within one). The pose's
//! constants (`W`'s components, `J⁻¹`, `n̂`, `v_o⁻`, …) are the `f64` values the point
//! evaluation uses, taken as exact.
//!
//! **The impulse per phase piece.** With `u = ρ û(ψ)`, `v_n = −ρ cos ψ`, `v_t = ρ sin ψ`,
//! the trace of [`crate::friction::trace_impulse`] takes one of three shapes on each side
//! `s = sgn ψ` (ratio `r = −μ s`, `a_n = W_nn + W_nt r`, `a_t = W_tn + W_tt r`): the slip
//! stops (only if `a_t s < 0`) at `p_s = −sin ψ/a_t`, compression ends sliding at
//! `p_c = cos ψ/a_n`, and the sliding trace ends at `(1 + e) p_c`. So the slip stops during
//! compression where `|tan ψ| < k₁ = |a_t|/a_n`, during restitution where
//! `k₁ < |tan ψ| < k₂ = (1 + e) k₁`, and never beyond; stick or reversal after the stop is
//! decided by `W` alone. The pieces are split at `ψ = 0, ±atan k₁, ±atan k₂`
//! ([`Bounder::boundaries`]) and on each the impulse is the closed form of [`Stop`], the very
//! trace written out (the unit test checks it against `trace_impulse`).
//!
//! **From impulse to joint velocities.** The post-impact velocity `V⁺ = V⁻ + ρ D(ψ)`,
//! `D = I₁/m_o`, passes through the target when `A ρ² + B ρ + C = 0` (eq. (12) with `D` for
//! `c n̂`: [`crate::task::task_coefficients`]); each root's interval follows from the
//! quadratic formula, kept to `0 < ρ ≤ ρ_max` (beyond, some joint exceeds its speed limit),
//! and `θ̇ = J⁻¹ (v_o⁻ − ρ û)`. Root labels are the ascending order of the real roots, as
//! [`crate::task::task_root_set`] returns them; where `A`'s interval holds zero the order is
//! unknown and both labels get the hull of both roots.
//!
//! **Infeasibility of a box.** [`Bounder::swing_excluded`]: some constraint of
//! [`crate::motion::SwingProblem`] has a negative upper bound over the whole box (the
//! direction constraints first cut the speed changes to their required sign).

use super::FrictionalPose;
use crate::aero_task::FlightModel;
use crate::math::{perp, Vec2};
use crate::motion::SwingProblem;
use nalgebra::Matrix2;

/// Float steps by which `sin` and `cos` bounds are widened: glibc's are within one ulp.
const TRIG_ULPS: usize = 4;
/// Relative outward widening of every bound: two units in the last place (`2⁻⁵¹`), so that
/// the widening, itself rounded, still exceeds the one-ulp error of the operation.
const OUTWARD_RELATIVE: f64 = 4.5e-16;
/// Absolute outward widening: covers results rounded to (or below) the subnormal range.
const OUTWARD_ABSOLUTE: f64 = 1e-300;

/// A closed interval of reals with outward-rounded bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iv {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// The whole real line: what an undefined operation (NaN) encloses.
const ENTIRE: Iv = Iv {
    lo: f64::NEG_INFINITY,
    hi: f64::INFINITY,
};

impl Iv {
    /// `[x, x]`, exact.
    pub fn point(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }

    /// `[lo, hi]` widened by at least one float step each way (NaN: the whole line):
    /// [`OUTWARD_RELATIVE`] of the bound plus [`OUTWARD_ABSOLUTE`], cheaper than stepping.
    #[inline(always)]
    fn outward(lo: f64, hi: f64) -> Iv {
        let r = Iv {
            lo: lo - (lo.abs() * OUTWARD_RELATIVE + OUTWARD_ABSOLUTE),
            hi: hi + (hi.abs() * OUTWARD_RELATIVE + OUTWARD_ABSOLUTE),
        };
        if r.lo.is_nan() || r.hi.is_nan() {
            return ENTIRE;
        }
        r
    }

    #[inline(always)]
    fn add(self, o: Iv) -> Iv {
        Iv::outward(self.lo + o.lo, self.hi + o.hi)
    }

    #[inline(always)]
    fn sub(self, o: Iv) -> Iv {
        Iv::outward(self.lo - o.hi, self.hi - o.lo)
    }

    fn neg(self) -> Iv {
        Iv {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    #[inline(always)]
    fn mul(self, o: Iv) -> Iv {
        let (a, b, c, d) = (
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        );
        // A NaN product (0·∞) makes the sum NaN; `min`/`max` would skip it.
        if (a + b + c + d).is_nan() && [a, b, c, d].iter().any(|x| x.is_nan()) {
            return ENTIRE;
        }
        Iv::outward(a.min(b).min(c.min(d)), a.max(b).max(c.max(d)))
    }

    /// Times an exact constant.
    fn scale(self, k: f64) -> Iv {
        self.mul(Iv::point(k))
    }

    /// `1/self`; the whole line if the interval holds zero.
    fn recip(self) -> Iv {
        if self.lo <= 0.0 && self.hi >= 0.0 {
            return ENTIRE;
        }
        Iv::outward(1.0 / self.hi, 1.0 / self.lo)
    }

    /// `1/self` for `self ≥ 0` (a zero lower bound gives `+∞`).
    fn recip_nonnegative(self) -> Iv {
        Iv::outward(1.0 / self.hi, 1.0 / self.lo)
    }

    fn div(self, o: Iv) -> Iv {
        self.mul(o.recip())
    }

    fn sq(self) -> Iv {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Iv::outward(0.0, a.max(b)).max0()
        } else {
            Iv::outward(a.min(b), a.max(b)).max0()
        }
    }

    /// `√self` of the non-negative part; `None` if there is none.
    fn sqrt(self) -> Option<Iv> {
        if self.hi < 0.0 || self.hi.is_nan() {
            return None;
        }
        Some(Iv::outward(self.lo.max(0.0).sqrt(), self.hi.sqrt()).max0())
    }

    /// The lower bound clipped at zero (for quantities known to be non-negative).
    fn max0(self) -> Iv {
        Iv {
            lo: self.lo.max(0.0),
            hi: self.hi.max(0.0),
        }
    }

    fn contains_zero(self) -> bool {
        self.lo <= 0.0 && self.hi >= 0.0
    }

    fn hull(self, o: Iv) -> Iv {
        Iv {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    /// The intersection, `None` if empty.
    fn meet(self, lo: f64, hi: f64) -> Option<Iv> {
        let (a, b) = (self.lo.max(lo), self.hi.min(hi));
        (a <= b).then_some(Iv { lo: a, hi: b })
    }

    /// Widened by `k` float steps each way.
    fn widen(self, k: usize) -> Iv {
        let rel = k as f64 * 0.5 * OUTWARD_RELATIVE;
        Iv {
            lo: self.lo - (self.lo.abs() * rel + OUTWARD_ABSOLUTE),
            hi: self.hi + (self.hi.abs() * rel + OUTWARD_ABSOLUTE),
        }
    }
}

/// `(cos ψ, sin ψ)` over `[a, b] ⊂ (−π/2, π/2)`: sin rises, cos peaks at 0.
fn cos_sin(a: f64, b: f64) -> (Iv, Iv) {
    let (ca, cb) = (a.cos(), b.cos());
    let cos_hi = if a <= 0.0 && b >= 0.0 {
        1.0
    } else {
        ca.max(cb)
    };
    let cos = Iv {
        lo: ca.min(cb),
        hi: cos_hi,
    }
    .widen(TRIG_ULPS);
    let sin = Iv {
        lo: a.sin(),
        hi: b.sin(),
    }
    .widen(TRIG_ULPS);
    (cos, sin)
}

/// The arithmetic the impulse and root formulas run in: intervals ([`Iv`]) for the
/// enclosure of the values, [`Dv`] for the enclosure of their derivatives in ψ as well.
trait Arith: Copy {
    fn entire() -> Self;
    fn plus(self, o: Self) -> Self;
    fn minus(self, o: Self) -> Self;
    fn times(self, o: Self) -> Self;
    fn times_k(self, k: f64) -> Self;
    fn inverse(self) -> Self;
    fn squared(self) -> Self;
    fn root(self) -> Option<Self>;
    /// Clip the value at zero where the exact quantity is known to be non-negative.
    fn clip0(self) -> Self;
    /// The hull with the constant `x` (not smooth: a derivative becomes unknown).
    fn with_point(self, x: f64) -> Self;
    fn value(self) -> Iv;
    /// Plus a constant (no derivative).
    fn plus_constant(self, c: Iv) -> Self;
}

impl Arith for Iv {
    fn entire() -> Self {
        ENTIRE
    }
    fn plus(self, o: Self) -> Self {
        self.add(o)
    }
    fn minus(self, o: Self) -> Self {
        self.sub(o)
    }
    fn times(self, o: Self) -> Self {
        self.mul(o)
    }
    fn times_k(self, k: f64) -> Self {
        self.scale(k)
    }
    fn inverse(self) -> Self {
        self.recip()
    }
    fn squared(self) -> Self {
        self.sq()
    }
    fn root(self) -> Option<Self> {
        self.sqrt()
    }
    fn clip0(self) -> Self {
        self.max0()
    }
    fn with_point(self, x: f64) -> Self {
        self.hull(Iv::point(x))
    }
    fn value(self) -> Iv {
        self
    }
    fn plus_constant(self, c: Iv) -> Self {
        self.add(c)
    }
}

/// A function of ψ over an interval: enclosures of its values and of its derivative `d/dψ`
/// (forward-mode differentiation in interval arithmetic), for the mean-value form
/// `f(ψ) ∈ f(m) + f′(Ψ)(Ψ − m)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dv {
    /// Values.
    v: Iv,
    /// Derivatives in ψ.
    d: Iv,
}

impl Arith for Dv {
    fn entire() -> Self {
        Dv {
            v: ENTIRE,
            d: ENTIRE,
        }
    }
    fn plus(self, o: Self) -> Self {
        Dv {
            v: self.v.add(o.v),
            d: self.d.add(o.d),
        }
    }
    fn minus(self, o: Self) -> Self {
        Dv {
            v: self.v.sub(o.v),
            d: self.d.sub(o.d),
        }
    }
    fn times(self, o: Self) -> Self {
        Dv {
            v: self.v.mul(o.v),
            d: self.d.mul(o.v).add(self.v.mul(o.d)),
        }
    }
    fn times_k(self, k: f64) -> Self {
        Dv {
            v: self.v.scale(k),
            d: self.d.scale(k),
        }
    }
    fn inverse(self) -> Self {
        let r = self.v.recip();
        Dv {
            v: r,
            d: self.d.neg().mul(r.sq()),
        }
    }
    fn squared(self) -> Self {
        Dv {
            v: self.v.sq(),
            d: self.v.mul(self.d).scale(2.0),
        }
    }
    fn root(self) -> Option<Self> {
        let v = self.v.sqrt()?;
        let d = if v.lo > 0.0 {
            self.d.mul(v.scale(2.0).recip())
        } else {
            ENTIRE
        };
        Some(Dv { v, d })
    }
    fn clip0(self) -> Self {
        Dv {
            v: self.v.max0(),
            d: self.d,
        }
    }
    fn with_point(self, x: f64) -> Self {
        Dv {
            v: self.v.hull(Iv::point(x)),
            d: ENTIRE,
        }
    }
    fn value(self) -> Iv {
        self.v
    }
    fn plus_constant(self, c: Iv) -> Self {
        Dv {
            v: self.v.add(c),
            d: self.d,
        }
    }
}

/// Where the slip stops in a phase piece (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// Sliding throughout.
    Never,
    /// The slip stops during compression.
    Compression,
    /// The slip stops during restitution.
    Restitution,
}

/// The enclosure of one root label's joint velocities over a ψ interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Enclosure {
    /// No root of this label anywhere on the interval.
    Absent,
    /// `(θ̇₁, θ̇₂)` lie in this box (rad/s).
    Joint([Iv; 2]),
}

/// The constants of one side `s = sgn ψ` of the trace.
#[derive(Debug, Clone, Copy)]
struct Side {
    /// `r = −μ s`.
    ratio: f64,
    /// `a_n = W_nn + W_nt r` (1/kg).
    an: f64,
    /// `a_t = W_tn + W_tt r` (1/kg).
    at: f64,
    /// `|tan ψ|` below which the slip stops during compression (∞ if it always does).
    k1: f64,
    /// `|tan ψ|` below which it stops before the trace ends; 0 if it never stops.
    k2: f64,
}

/// Everything the enclosures need at one pose (ballistic flight only).
#[derive(Debug, Clone, Copy)]
pub struct Bounder {
    n: Vec2,
    t: Vec2,
    /// `W_nn, W_nt, W_tn, W_tt` as the trace computes them.
    w: [f64; 4],
    e: f64,
    sides: [Side; 2],
    /// After the slip stops: `(ratio, a_n)` of the stick or reversal segment.
    after_stop: (f64, f64),
    mass: f64,
    v0: Vec2,
    q: Vec2,
    gravity: f64,
    v_o: Vec2,
    j_inv: Matrix2<f64>,
    rho_max: f64,
    swing: SwingProblem,
}

impl Side {
    fn new(w: [f64; 4], mu: f64, e: f64, s: f64) -> Side {
        let [wnn, wnt, wtn, wtt] = w;
        let ratio = -mu * s;
        let an = wnn + wnt * ratio;
        let at = wtn + wtt * ratio;
        let (k1, k2) = if at * s < 0.0 {
            let k1 = if an > 0.0 {
                at.abs() / an
            } else {
                f64::INFINITY
            };
            (k1, (1.0 + e) * k1)
        } else {
            (0.0, 0.0)
        };
        Side {
            ratio,
            an,
            at,
            k1,
            k2,
        }
    }
}

impl Bounder {
    /// The bounder of `pose`, `None` for a flight other than ballistic or a singular `J`.
    pub fn new(pose: &FrictionalPose) -> Option<Bounder> {
        if pose.flight.0 != FlightModel::Ballistic {
            return None;
        }
        let j_inv = pose.jacobian.try_inverse()?;
        let n = pose.normal;
        let t = perp(n);
        let wm = pose.mobility;
        let w = [
            n.dot(&(wm * n)),
            n.dot(&(wm * t)),
            t.dot(&(wm * n)),
            t.dot(&(wm * t)),
        ];
        let (e, mu) = pose.restitution_friction;
        let [wnn, wnt, wtn, wtt] = w;
        let r = if wtt > 0.0 { -wtn / wtt } else { 0.0 };
        let ratio2 = if r.abs() <= mu { r } else { -mu * wtn.signum() };
        let lim = pose.arm.velocity_limits;
        let jm = pose.jacobian;
        let rho_max = pose.object_point_velocity.norm()
            + jm.column(0).norm() * lim[0]
            + jm.column(1).norm() * lim[1];
        Some(Bounder {
            n,
            t,
            w,
            e,
            sides: [Side::new(w, mu, e, -1.0), Side::new(w, mu, e, 1.0)],
            after_stop: (ratio2, wnn + wnt * ratio2),
            mass: pose.mass_inertia.0,
            v0: pose.before.0,
            q: pose.q,
            gravity: pose.gravity,
            v_o: pose.object_point_velocity,
            j_inv,
            // Rounding of the norms: the bound only needs to hold, so widen it slightly.
            rho_max: rho_max * (1.0 + 1e-12),
            swing: super::point_swing(
                pose.arm,
                &pose.start,
                pose.theta,
                [0.0, 0.0],
                pose.time_available,
            ),
        })
    }

    /// ψ where the phase piece changes, inside `(lo, hi)`, ascending.
    pub fn boundaries(&self, lo: f64, hi: f64) -> Vec<f64> {
        let mut out = vec![0.0];
        for (side, s) in self.sides.iter().zip([-1.0, 1.0]) {
            for k in [side.k1, side.k2] {
                if k > 0.0 && k.is_finite() {
                    out.push(s * k.atan());
                }
            }
        }
        out.retain(|&x| x > lo && x < hi);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    /// The side and the piece at ψ (the middle of an interval between boundaries).
    fn piece(&self, psi: f64) -> (Side, Stop) {
        let side = self.sides[usize::from(psi > 0.0)];
        let t = psi.tan().abs();
        let stop = if t < side.k1 {
            Stop::Compression
        } else if t < side.k2 {
            Stop::Restitution
        } else {
            Stop::Never
        };
        (side, stop)
    }

    /// The impulse per unit `|u|` in the contact frame, `(p_n, p_t)`, over `cos ψ`, `sin ψ`
    /// (piece `stop` of `side`); `None` where the trace has no impulse (a jam).
    fn impulse<T: Arith>(&self, side: Side, stop: Stop, c: T, s: T) -> Option<(T, T)> {
        let e = self.e;
        let (r, an, at) = (side.ratio, side.an, side.at);
        let (r2, an2) = self.after_stop;
        match stop {
            Stop::Never => {
                if an <= 0.0 {
                    return None;
                }
                let pn = c.times_k((1.0 + e) / an);
                Some((pn, pn.times_k(r)))
            }
            Stop::Compression => {
                if an2 <= 0.0 {
                    return None;
                }
                let ps = s.times_k(-1.0 / at).clip0();
                let vn1 = ps.times_k(an).minus(c);
                let w1 = ps.squared().times_k(0.5 * an).minus(c.times(ps));
                let d2 = vn1.times_k(-1.0 / an2).clip0();
                let w2 = vn1.squared().times_k(-0.5 / an2);
                let target = w1.plus(w2).times_k(-e * e);
                let d3 = target.times_k(2.0 / an2).root()?;
                let pn = ps.plus(d2).plus(d3);
                let pt = ps.times_k(r).plus(d2.plus(d3).times_k(r2));
                Some((pn, pt))
            }
            Stop::Restitution => {
                if an <= 0.0 || an2.abs() < f64::EPSILON * self.w[0].abs() {
                    // The trace's near-linear restitution branch: not enclosed.
                    return Some((T::entire(), T::entire()));
                }
                let pc = c.times_k(1.0 / an);
                let ps = s.times_k(-1.0 / at).clip0();
                let slid = ps.minus(pc).clip0();
                let vn = slid.times_k(an);
                let w_r1 = slid.squared().times_k(0.5 * an);
                let target = c.squared().times_k(0.5 * e * e / an);
                let remaining = target.minus(w_r1);
                let disc = vn.squared().plus(remaining.times_k(2.0 * an2));
                let d3 = disc.root()?.minus(vn).times_k(1.0 / an2);
                // The trace takes a zero step where nothing remains to recover.
                let d3 = if remaining.value().lo <= 0.0 {
                    d3.with_point(0.0)
                } else {
                    d3
                };
                Some((ps.plus(d3), ps.times_k(r).plus(d3.times_k(r2))))
            }
        }
    }

    /// Both labels' `θ̇` where the chain is smooth on the whole interval (`A` of one sign,
    /// the discriminant positive), from `cos ψ`, `sin ψ` in any [`Arith`]; `None` otherwise.
    fn smooth_theta_dot<T: Arith>(
        &self,
        side: Side,
        stop: Stop,
        c: T,
        s: T,
    ) -> Option<[[T; 2]; 2]> {
        let (pn, pt) = self.impulse(side, stop, c, s)?;
        let inv_m = 1.0 / self.mass;
        let dx = pn
            .times_k(self.n.x)
            .plus(pt.times_k(self.t.x))
            .times_k(inv_m);
        let dy = pn
            .times_k(self.n.y)
            .plus(pt.times_k(self.t.y))
            .times_k(inv_m);
        let (v, q) = (self.v0, self.q);
        let d_cross_q = dx.times_k(q.y).minus(dy.times_k(q.x));
        let v_cross_q = v.x * q.y - v.y * q.x;
        let a = dx.times(d_cross_q);
        let b = d_cross_q.times_k(v.x).plus(dx.times_k(v_cross_q));
        let cc = v.x * v_cross_q + 0.5 * self.gravity * q.x * q.x;
        let av = a.value();
        if av.contains_zero() {
            return None;
        }
        let disc = b.squared().minus(a.times_k(4.0 * cc));
        if disc.value().lo <= 0.0 {
            return None;
        }
        let root = disc.root()?;
        let half_inv_a = a.times_k(2.0).inverse();
        let minus = b.times_k(-1.0).minus(root).times(half_inv_a);
        let plus = b.times_k(-1.0).plus(root).times(half_inv_a);
        let ordered = if av.lo > 0.0 {
            [minus, plus]
        } else {
            [plus, minus]
        };
        let ux = c.times_k(-self.n.x).plus(s.times_k(self.t.x));
        let uy = c.times_k(-self.n.y).plus(s.times_k(self.t.y));
        let m = self.j_inv;
        Some(ordered.map(|r| {
            // v_b = v_o − ρ û (the constant v_o has no derivative).
            let vx = r.times(ux).times_k(-1.0);
            let vy = r.times(uy).times_k(-1.0);
            let (ox, oy) = (Iv::point(self.v_o.x), Iv::point(self.v_o.y));
            let w0 = ox.scale(m[(0, 0)]).add(oy.scale(m[(0, 1)]));
            let w1 = ox.scale(m[(1, 0)]).add(oy.scale(m[(1, 1)]));
            [
                (vx.times_k(m[(0, 0)]).plus(vy.times_k(m[(0, 1)])), w0),
                (vx.times_k(m[(1, 0)]).plus(vy.times_k(m[(1, 1)])), w1),
            ]
            .map(|(t, w)| t.plus_constant(w))
        }))
    }

    /// The impulse per unit `|u|` at one ψ (tests: against the trace).
    #[cfg(test)]
    pub fn impulse_at(&self, psi: f64) -> Option<(f64, f64)> {
        let (side, stop) = self.piece(psi);
        let (c, s) = cos_sin(psi, psi);
        self.impulse(side, stop, c, s)
            .map(|(pn, pt)| (0.5 * (pn.lo + pn.hi), 0.5 * (pt.lo + pt.hi)))
    }

    /// Enclosures of both root labels' joint velocities over `[a, b]`, which must lie in one
    /// phase piece (between neighbouring [`Bounder::boundaries`]).
    pub fn enclose(&self, a: f64, b: f64) -> [Enclosure; 2] {
        let (side, stop) = self.piece(0.5 * (a + b));
        let (c, s) = cos_sin(a, b);
        let Some((pn, pt)) = self.impulse(side, stop, c, s) else {
            return [Enclosure::Absent; 2];
        };
        let inv_m = 1.0 / self.mass;
        let dx = pn
            .scale(self.n.x)
            .add(pt.scale(self.t.x))
            .scale(inv_m)
            .widen(1);
        let dy = pn
            .scale(self.n.y)
            .add(pt.scale(self.t.y))
            .scale(inv_m)
            .widen(1);
        let Some(rho) = self.rho_roots(dx, dy) else {
            return [Enclosure::Absent; 2];
        };
        // û = −cos ψ n̂ + sin ψ t̂; v_b = v_o − ρ û; θ̇ = J⁻¹ v_b.
        let ux = c.scale(-self.n.x).add(s.scale(self.t.x));
        let uy = c.scale(-self.n.y).add(s.scale(self.t.y));
        // A valid root reaches the target forwards in time: `q_x / V_x⁺ > 0` (NOTES §2 item 4).
        let forwards = |r: Iv| {
            let vx = Iv::point(self.v0.x).add(r.mul(dx)).scale(self.q.x.signum());
            vx.hi > 0.0
        };
        rho.map(|r| match r.filter(|&r| forwards(r)) {
            None => Enclosure::Absent,
            Some(r) => {
                let vx = Iv::point(self.v_o.x).sub(r.mul(ux));
                let vy = Iv::point(self.v_o.y).sub(r.mul(uy));
                let m = self.j_inv;
                Enclosure::Joint([
                    vx.scale(m[(0, 0)]).add(vy.scale(m[(0, 1)])),
                    vx.scale(m[(1, 0)]).add(vy.scale(m[(1, 1)])),
                ])
            }
        })
    }

    /// [`Bounder::enclose`]'s boxes `naive` over `[a, b]` met with the mean-value form
    /// ([`Bounder::centered`]) where that applies.
    pub fn refine(&self, a: f64, b: f64, naive: [Enclosure; 2]) -> [Enclosure; 2] {
        let (side, stop) = self.piece(0.5 * (a + b));
        match self.centered(side, stop, a, b) {
            Some(centered) => [0, 1].map(|k| match naive[k] {
                Enclosure::Joint(w) => {
                    let meet = |x: Iv, y: Iv| x.meet(y.lo, y.hi);
                    match (meet(w[0], centered[k][0]), meet(w[1], centered[k][1])) {
                        (Some(x), Some(y)) => Enclosure::Joint([x, y]),
                        // Both hold every point: none is there.
                        _ => Enclosure::Absent,
                    }
                }
                Enclosure::Absent => Enclosure::Absent,
            }),
            None => naive,
        }
    }

    /// The mean-value form `θ̇(ψ) ∈ θ̇(m) + θ̇′(Ψ)(Ψ − m)` of both labels over `Ψ = [a, b]`
    /// where the chain is smooth on all of it ([`Bounder::smooth_theta_dot`]): tighter than
    /// the plain interval evaluation by the ratio of its overestimation, as `Ψ` shrinks.
    fn centered(&self, side: Side, stop: Stop, a: f64, b: f64) -> Option<[[Iv; 2]; 2]> {
        let m = 0.5 * (a + b);
        let (c, s) = cos_sin(a, b);
        let dc = Dv { v: c, d: s.neg() };
        let ds = Dv { v: s, d: c };
        let slope = self.smooth_theta_dot(side, stop, dc, ds)?;
        let (cm, sm) = cos_sin(m, m);
        let at_m = self.smooth_theta_dot(side, stop, cm, sm)?;
        let offset = Iv::outward(a - m, b - m);
        Some([0, 1].map(|k| [0, 1].map(|j| at_m[k][j].add(slope[k][j].d.mul(offset)))))
    }

    /// The roots `ρ ∈ (0, ρ_max]` of `A ρ² + B ρ + C` for `D ∈ dx × dy`, per label (module
    /// doc); `None` if no real root exists anywhere on the box.
    fn rho_roots(&self, dx: Iv, dy: Iv) -> Option<[Option<Iv>; 2]> {
        let (v, q) = (self.v0, self.q);
        // A = D_x (D × q), B = V_x (D × q) + D_x (V × q), C = V_x (V × q) + g q_x²/2.
        let d_cross_q = dx.scale(q.y).sub(dy.scale(q.x));
        let v_cross_q = v.x * q.y - v.y * q.x;
        let a = dx.mul(d_cross_q);
        let b = d_cross_q.scale(v.x).add(dx.scale(v_cross_q));
        let cc = Iv::point(v.x)
            .scale(v_cross_q)
            .add(Iv::point(0.5 * self.gravity * q.x).scale(q.x));
        let disc = b.sq().sub(a.mul(cc).scale(4.0));
        let root = disc.sqrt()?;
        let keep = |r: Iv| r.meet(f64::MIN_POSITIVE, self.rho_max);
        if !a.contains_zero() {
            let half_inv_a = a.scale(2.0).recip();
            let minus = b.neg().sub(root).mul(half_inv_a);
            let plus = b.neg().add(root).mul(half_inv_a);
            let (small, large) = if a.lo > 0.0 {
                (minus, plus)
            } else {
                (plus, minus)
            };
            return Some([keep(small), keep(large)]);
        }
        // A may vanish: the order is unknown, both labels get both roots. The stable form
        // h = −(B + sgn(B) √disc)/2 gives the roots C/h and h/A.
        if b.contains_zero() {
            let all = keep(ENTIRE);
            return Some([all, all]);
        }
        let sign = b.lo.signum();
        let h = b.add(root.scale(sign)).scale(-0.5);
        let finite = keep(cc.div(h));
        // h/A > 0 needs A of h's sign: then h/A ≥ |h|_min / |A|_max on that side.
        let a_same = if sign < 0.0 { a.hi } else { -a.lo }; // |A| on h's side (h has −sgn B)
        let h_min = h.lo.abs().min(h.hi.abs());
        let large = (a_same > 0.0)
            .then(|| Iv::outward(h_min / a_same, f64::INFINITY))
            .and_then(keep);
        let both = match (finite, large) {
            (Some(x), Some(y)) => Some(x.hull(y)),
            (x, None) => x,
            (None, y) => y,
        };
        Some([both, both])
    }

    /// Whether the swing is infeasible at every joint velocity of the box (module doc).
    pub fn swing_excluded(&self, w: [Iv; 2]) -> bool {
        let sp = &self.swing;
        let d = sp.time_available;
        let mut a = [Iv::point(0.0); 2];
        let mut big_t = [Iv::point(0.0); 2];
        for k in 0..2 {
            let (omega, v0) = (sp.velocity_limits[k], sp.start_velocity[k]);
            let wk = w[k];
            // Speed limit: the least |θ̇_k| on the box.
            let least = if wk.contains_zero() {
                0.0
            } else {
                wk.lo.abs().min(wk.hi.abs())
            };
            if least > omega {
                return true;
            }
            // No reversal of a moving start.
            if v0 != 0.0 && wk.scale(v0.signum()).hi < 0.0 {
                return true;
            }
            // Direction (26′): u_k = θ̇_k − θ̇_k⁰ of the sign of e_k = Δθ_k − θ̇_k⁰ D.
            let e = sp.delta_theta[k] - v0 * d;
            if e == 0.0 || e.is_nan() {
                return true;
            }
            let u = wk.sub(Iv::point(v0)).scale(e.signum());
            let Some(ak) = u.meet(0.0, f64::INFINITY) else {
                return true;
            };
            if ak.hi <= 0.0 {
                return true;
            }
            a[k] = ak;
            big_t[k] = ak.recip_nonnegative().scale(e.abs());
        }
        let [d1, d2] = sp.acceleration_limits;
        let l1 = a[0].scale(1.0 / d1);
        let l2 = a[1].scale(1.0 / d2);
        let [t1, t2] = big_t;
        let dd = Iv::point(d);
        let slacks = [
            t1.scale(2.0).sub(l1),
            t2.scale(4.0).sub(t1.scale(2.0)).sub(l1),
            dd.sub(t1).scale(2.0).sub(l1),
            t1.scale(4.0).sub(t2.scale(2.0)).sub(l2),
            t2.scale(2.0).sub(l2),
            dd.sub(t2).scale(2.0).sub(l2),
        ];
        slacks.iter().any(|s| s.hi < 0.0)
    }
}
