//! The launch velocities that send the object through the target under drag, computed once
//! per hit time (issue 8 item 2: drag-aware planning fast enough to replan every frame).
//!
//! With a frictionless impact the post-impact flight starts at the object's centre of mass
//! `o` whatever the contact; with friction too (the impulse moves the centre of mass, not its
//! position). So at one hit time every task condition of `flight = "drag"` asks the same
//! question for a different ray of post-impact velocities `V⁺ = V⁻ + c d̂` (`d̂` the contact
//! normal, or the frictional impulse's direction [`crate::frictional_task`]): where does the
//! ray meet the set `Γ = {V : R(V) = 0}` of launch velocities whose flight from `o` crosses
//! the target's vertical at the target's height ([`crate::aero_task`]'s residual `R`)?
//! [`ReachCurve`] computes `Γ` once and intersects rays with it in closed form, in place of
//! integrating the flight some thirty times per ray ([`SpeedChangeFlight::roots`]).
//!
//! **Γ is a curve in polar form.** Under gravity and quadratic drag (no lift) the flights from
//! one point in one direction `φ` are ordered by speed: in the hodograph form,
//! `1/(v cos θ)²` at path angle `θ` is affine in `1/(v₀ cos φ)²` with a positive slope, so a
//! faster launch is faster at every path angle, bends less per metre of `x`
//! (`dθ/dx = −g/v²`) and so passes higher over every `x`. `R` is therefore increasing in the
//! speed along each direction, and `Γ` has at most one point per direction:
//! `V = s(φ)(cos φ, sin φ)` for `φ` between the line of sight to the target (`s → ∞`: the
//! flight is straight) and the vertical (`s → ∞`: a lob), with the target side mirrored to
//! `+x`. A ray meets `Γ` exactly where its roots are, no bracketing needed.
//!
//! **The curve.** Nodes `s(φ)` are solved on the flight integrated with
//! [`POLISH_STEP`] to [`RESIDUAL_TOLERANCE`] (secant steps kept inside a bracket), with
//! tangents `dV/dφ` and `dT/dφ` (`T` the crossing time) from central differences of `R` and
//! `T` (implicit function theorem, `ds/dφ = −R_φ/R_s`). Between nodes `V(φ)` is the cubic
//! Hermite interpolant, whose error behaves as `t²(1 − t)²` in the segment's parameter `t`:
//! each segment is accepted when the flight launched at its midpoint passes within
//! [`CURVE_TOLERANCE`] of the target's height and its crossing time is within
//! [`TIME_TOLERANCE`] of the interpolated one, else split at the midpoint. The curve is built
//! lazily: [`ReachCurve::new`] solves only the skeleton, and each ray refines only the segments
//! whose directions it spans (a segment's split depends on its two nodes alone, so every
//! segment refined is the one the curve refined everywhere would have, and a ray's roots are
//! the same). Outside the segments that may hold `Γ`'s slowest point `s(φ)` is monotone, so
//! a segment where the ray is slower than the segment's slower node (by [`SPEED_MARGIN`]) holds
//! no root and is not refined either: most rays of a batting swing sweep the lob directions
//! near the vertical slowly, where `Γ` is fast. The ends are
//! extended (halving the distance to the singular direction) until both end speeds exceed
//! the fastest launch a ray can produce, `max(|V⁻|, |V⁻ + c_max d̂|)`; since `s(φ)` falls
//! from the line of sight to its minimum and rises to the vertical, every point of `Γ` of
//! that speed or less lies between the end nodes.
//!
//! **The roots of a ray.** On each segment the interpolant is a cubic Bézier curve, and the
//! ray's line `m̂ᵀ(V − V⁻) = 0` (`m̂ ⊥ d̂`) is a cubic polynomial in `t`: segments whose four
//! control points lie on one side are skipped (convex hull), the others are split at the
//! polynomial's critical points into monotone pieces and each sign change is bisected. Every
//! intersection of the ray with the interpolated curve is found; each passes the target
//! within about [`CURVE_TOLERANCE`] under [`POLISH_STEP`] (plus that step's own 4e-8 m error
//! against [`crate::aero_task::FLIGHT_STEP`]). Only a tangency of the ray with `Γ` closer
//! than the interpolation error can be judged differently from the flight itself: a flight
//! that grazes the target's height, at the edge of the task condition's existence.
//!
//! Where the curve cannot serve (Magnus lift, whose spin breaks the ordering; a node that does
//! not converge; an end that cannot be extended far enough) [`ReachCache::roots`] falls back
//! to [`SpeedChangeFlight::roots`].

use crate::aero_task::{
    crossing_with_step, Crossing, SpeedChangeFlight, POLISH_STEP, RESIDUAL_TOLERANCE,
};
use crate::flight::Aerodynamics;
use crate::math::Vec2;
use crate::task::TaskRoot;
use std::cell::RefCell;

/// Largest height (m) above or below the target at which the flight launched at a segment's
/// midpoint may cross: ten times under the 1e-6 m the planned flight is held to (the
/// interpolation error, `∝ t²(1 − t)²`, is largest there).
pub const CURVE_TOLERANCE: f64 = 1e-7;
/// Largest error (s) of the interpolated crossing time at a segment's midpoint: the flight
/// time only sets the horizon of the plan's closest-approach search.
pub const TIME_TOLERANCE: f64 = 1e-5;
/// Rays asked of one hit time before its curve is built: a curve costs the root search of
/// some ten rays, so hit times asked only a few are served ray by ray.
pub const CURVE_AFTER: usize = 12;
/// Nodes of the first skeleton, evenly in `φ` between the singular directions.
const SKELETON: usize = 7;
/// Cap on the curve's nodes (a curve needing more falls back to the ray-by-ray search).
const MAX_NODES: usize = 600;
/// Relative step of the forward differences of the tangents: their truncation error
/// (~1e-7 relative) and rounding error (~1e-16/1e-7) both stay far below what moves the
/// interpolant by [`CURVE_TOLERANCE`] (the midpoint checks would split it otherwise).
const DIFF_STEP: f64 = 1e-7;
/// Cap on the secant steps of one node.
const MAX_SOLVE: usize = 80;
/// Cap on the extensions of one end.
const MAX_EXTEND: usize = 60;
/// Segments narrower than this in `φ` (rad) are not split further.
const MIN_SEGMENT: f64 = 1e-9;
/// Bisections of a monotone piece of the ray's cubic (to below 1e-18 in `t`).
const MAX_BISECTIONS: usize = 64;
/// Relative margin by which a ray must stay slower than a segment's slower node for the
/// segment to be left unrefined ([`ray_needs`]): a refined interpolant's speed departs from
/// `Γ`'s by about [`CURVE_TOLERANCE`] over `∂R/∂s` (~1e-6 m/s), far inside it.
const SPEED_MARGIN: f64 = 1e-3;
/// Roots closer than this (m/s, relative) are one root met at a node by two segments.
const SAME_ROOT: f64 = 1e-9;

/// One node of the curve (mirrored frame: the target at `+x`), in the coordinates
/// `u = V_y/V_x = tan φ`, `w = 1/V_x²` (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    /// Launch direction (rad).
    phi: f64,
    /// Launch speed on `Γ` (m/s).
    speed: f64,
    /// `u = tan φ`.
    u: f64,
    /// `w = 1/V_x²` (s²/m²).
    w: f64,
    /// `dw/du` (s²/m²).
    dw: f64,
    /// Crossing time (s).
    time: f64,
    /// `dT/du` (s).
    dtime: f64,
    /// `∂R/∂s` (s): the residual's rise with the speed.
    slope: f64,
    /// Whether the segment to the next node has passed its midpoint check.
    right_ok: bool,
}

/// `Γ` at one hit time (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct ReachCurve {
    /// Drag-only aerodynamics of the flight.
    aero: Aerodynamics,
    /// Gravity along −y (m/s²).
    gravity: f64,
    /// Target relative to the launch point, as given (m).
    q: Vec2,
    /// The same mirrored to `+x` (m).
    qm: Vec2,
    /// `sign(q.x)`.
    side: f64,
    /// Nodes, ascending in `φ`.
    nodes: Vec<Node>,
    /// Whether each end (line of sight, vertical) may still be extended.
    open: [bool; 2],
    /// Whether a segment's refinement failed (cap met, node not converged): the curve then
    /// serves no more rays.
    failed: bool,
}

fn unit(phi: f64) -> Vec2 {
    Vec2::new(phi.cos(), phi.sin())
}

/// Cubic Hermite coefficients `β₀..β₃` in `t ∈ [0, 1]` of values `(ya, yb)` and slopes
/// `(da, db)` per unit of the parameter, over a width `h`.
fn hermite(ya: f64, da: f64, yb: f64, db: f64, h: f64) -> [f64; 4] {
    [
        ya,
        h * da,
        3.0 * (yb - ya) - h * (2.0 * da + db),
        2.0 * (ya - yb) + h * (da + db),
    ]
}

fn poly_at(p: &[f64; 4], t: f64) -> f64 {
    ((p[3] * t + p[2]) * t + p[1]) * t + p[0]
}

/// `w` and `T` interpolated on the segment from `a` to `b` at `t ∈ [0, 1]`.
fn segment_at(a: &Node, b: &Node, t: f64) -> (f64, f64) {
    let h = b.u - a.u;
    (
        poly_at(&hermite(a.w, a.dw, b.w, b.dw, h), t),
        poly_at(&hermite(a.time, a.dtime, b.time, b.dtime, h), t),
    )
}

/// The launch velocity at `(u, w)` (mirrored frame).
fn velocity(u: f64, w: f64) -> Vec2 {
    let vx = 1.0 / w.sqrt();
    Vec2::new(vx, u * vx)
}

/// Product of polynomials (ascending coefficients), truncated to degree 3.
fn mul(p: &[f64; 4], q: &[f64; 4]) -> [f64; 4] {
    let mut r = [0.0; 4];
    for i in 0..4 {
        for j in 0..4 - i {
            r[i + j] += p[i] * q[j];
        }
    }
    r
}

/// Up to four values kept in place (no allocation: the root search runs for every segment of
/// every ray).
#[derive(Debug, Clone, Copy, Default)]
struct Few {
    values: [f64; 4],
    len: usize,
}

impl Few {
    /// Append `v` (dropped beyond four, which the callers never reach).
    fn push(&mut self, v: f64) {
        if let Some(slot) = self.values.get_mut(self.len) {
            *slot = v;
            self.len += 1;
        }
    }

    fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// Every root in `[lo, hi]` of the cubic with ascending coefficients `a`: split at its
/// critical points into monotone pieces, each sign change bisected (at most three pieces, so
/// at most four roots with `hi`).
fn cubic_roots_in(a: [f64; 4], lo: f64, hi: f64) -> Few {
    let p = |t: f64| poly_at(&a, t);
    // Critical points: 3a₃t² + 2a₂t + a₁ = 0.
    let mut candidates = Few::default();
    candidates.push(lo);
    let (qa, qb, qc) = (3.0 * a[3], 2.0 * a[2], a[1]);
    let scale = qa.abs().max(qb.abs()).max(qc.abs());
    if scale > 0.0 {
        if qa.abs() <= 1e-14 * scale {
            if qb != 0.0 {
                candidates.push(-qc / qb);
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let k = -0.5 * (qb + qb.signum() * disc.sqrt());
                if k != 0.0 {
                    candidates.push(k / qa);
                    candidates.push(qc / k);
                }
            }
        }
    }
    let mut cuts = Few::default();
    for &t in candidates.as_slice() {
        if t.is_finite() && t >= lo && t < hi {
            cuts.push(t);
        }
    }
    cuts.push(hi);
    cuts.values[..cuts.len].sort_unstable_by(f64::total_cmp);
    let mut unique = Few::default();
    for &t in cuts.as_slice() {
        if unique.as_slice().last() != Some(&t) {
            unique.push(t);
        }
    }
    let mut out = Few::default();
    for w in unique.as_slice().windows(2) {
        let (mut l, mut h) = (w[0], w[1]);
        let (fl, fh) = (p(l), p(h));
        if fl == 0.0 {
            out.push(l);
            continue;
        }
        if (fl > 0.0) == (fh > 0.0) || fh == 0.0 {
            continue;
        }
        for _ in 0..MAX_BISECTIONS {
            let mid = 0.5 * (l + h);
            if mid <= l || mid >= h {
                break;
            }
            if (p(mid) > 0.0) == (fl > 0.0) {
                l = mid;
            } else {
                h = mid;
            }
        }
        out.push(0.5 * (l + h));
    }
    if p(hi) == 0.0 {
        out.push(hi);
    }
    out
}

/// The interval of `c` where `g₀ + g₁c ≥ 0`, intersected with `(lo, hi)`.
fn half_line(g: [f64; 2], (lo, hi): (f64, f64)) -> (f64, f64) {
    if g[1] > 0.0 {
        (lo.max(-g[0] / g[1]), hi)
    } else if g[1] < 0.0 {
        (lo, hi.min(-g[0] / g[1]))
    } else if g[0] >= 0.0 {
        (lo, hi)
    } else {
        (1.0, 0.0)
    }
}

/// The speed changes `c ∈ [lo, hi] ⊂ [0, c_max]` at which the ray `v0 + c d` (mirrored)
/// points between the directions of nodes `a` and `b` with `V_x > 0`; `None` if none.
fn ray_range(a: &Node, b: &Node, v0: Vec2, d: Vec2, c_max: f64) -> Option<(f64, f64)> {
    let h = b.u - a.u;
    // t(c) = M(c)/L₁(c), M = (V_y − u_a V_x)/h, L₁ = V_x; t ∈ [0, 1] and V_x > 0 bound c.
    let l1 = [v0.x, d.x];
    let m = [(v0.y - a.u * v0.x) / h, (d.y - a.u * d.x) / h];
    let mut range = (0.0, c_max);
    range = half_line(l1, range);
    range = half_line(m, range);
    range = half_line([l1[0] - m[0], l1[1] - m[1]], range);
    if range.0.is_nan() || range.1.is_nan() || range.0 > range.1 {
        None
    } else {
        Some(range)
    }
}

/// Whether the ray `v0 + c d` (mirrored) needs the segment from `a` to `b` refined: it points
/// between their directions ([`ray_range`]) and, unless the segment may hold `Γ`'s slowest
/// point (it meets `valley`, [`ReachCurve::valley`]), it is at least nearly as fast there as
/// the segment's slower node. Outside the valley `s(φ)` is monotone, so on the segment `Γ` is
/// no slower than that node, and a ray slower than it everywhere on the segment meets neither
/// `Γ` nor its refined interpolant there ([`SPEED_MARGIN`]).
fn ray_needs(a: &Node, b: &Node, v0: Vec2, d: Vec2, c_max: f64, valley: (f64, f64)) -> bool {
    let Some((lo, hi)) = ray_range(a, b, v0, d, c_max) else {
        return false;
    };
    let in_valley = b.phi > valley.0 && a.phi < valley.1;
    // |V| is convex along the ray: its largest value on the range is at an end.
    let fastest = (v0 + d * lo).norm().max((v0 + d * hi).norm());
    in_valley || fastest >= (1.0 - SPEED_MARGIN) * a.speed.min(b.speed)
}

impl ReachCurve {
    /// The curve's skeleton for flights from the launch point to `q` (target relative to it,
    /// m) under drag-only `aero` (its segments are refined when rays meet them,
    /// [`ReachCurve::roots`]); `None` with lift, without a horizontal distance, or when its
    /// nodes do not converge.
    pub fn new(aero: Aerodynamics, gravity: f64, q: Vec2) -> Option<Self> {
        if aero.magnus != 0.0 || q.x == 0.0 || !q.x.is_finite() || !q.y.is_finite() {
            return None;
        }
        let side = q.x.signum();
        let qm = Vec2::new(q.x.abs(), q.y);
        let mut curve = ReachCurve {
            aero,
            gravity,
            q,
            qm,
            side,
            nodes: Vec::new(),
            open: [true, true],
            failed: false,
        };
        let (lo, hi) = curve.limits();
        for k in 1..=SKELETON {
            let phi = lo + (hi - lo) * k as f64 / (SKELETON + 1) as f64;
            let slope = curve.nodes.last().map(|n: &Node| n.slope);
            let node = curve.solve(phi, curve.ballistic_speed(phi), slope)?;
            curve.nodes.push(node);
        }
        Some(curve)
    }

    /// Whether the curve is the one of a flight with these parameters.
    pub fn serves(&self, aero: &Aerodynamics, gravity: f64, q: Vec2) -> bool {
        self.aero == *aero && self.gravity == gravity && self.q == q
    }

    /// The singular directions: the line of sight to the target and the vertical (rad).
    fn limits(&self) -> (f64, f64) {
        (self.qm.y.atan2(self.qm.x), std::f64::consts::FRAC_PI_2)
    }

    /// The drag-free speed through the target in direction `φ` (a first guess: drag needs
    /// more).
    fn ballistic_speed(&self, phi: f64) -> f64 {
        let (c, s) = (phi.cos(), phi.sin());
        let rise = self.qm.x * s / c - self.qm.y;
        (self.gravity * self.qm.x * self.qm.x / (2.0 * c * c * rise.max(1e-12))).sqrt()
    }

    fn crossing(&self, v: Vec2) -> Option<Crossing> {
        crossing_with_step(&self.aero, self.gravity, self.qm, v, 0.0, POLISH_STEP)
    }

    /// The node in direction `φ`: secant steps on the speed from `guess`, kept inside the
    /// bracket found so far (a flight that falls short counts as below).
    fn solve(&self, phi: f64, guess: f64, slope: Option<f64>) -> Option<Node> {
        let u = unit(phi);
        let mut s = if guess.is_finite() && guess > 0.0 {
            guess
        } else {
            1.0
        };
        // (speed, residual) below and above the root.
        type Side = Option<(f64, f64)>;
        let (mut lo, mut hi): (Side, Side) = (None, None);
        let mut prev: Option<(f64, f64)> = None;
        for _ in 0..MAX_SOLVE {
            let x = self.crossing(u * s);
            if let Some(c) = x {
                if c.residual.abs() <= RESIDUAL_TOLERANCE {
                    return self.node(phi, s, c);
                }
            }
            let f = x.map_or(f64::NEG_INFINITY, |c| c.residual);

            if f < 0.0 {
                lo = Some((s, f));
            } else {
                hi = Some((s, f));
            }
            let secant = match prev {
                Some((sp, fp)) if f.is_finite() && fp.is_finite() && fp != f => {
                    s - f * (s - sp) / (f - fp)
                }
                // A Newton step with a neighbour's slope, else 0.1 % against the sign.
                None if f.is_finite() => match slope {
                    Some(k) if k > 0.0 => s - f / k,
                    _ => s * (1.0 - 1e-3 * f.signum()),
                },
                _ => f64::NAN,
            };
            prev = Some((s, f));
            let next = match (lo, hi) {
                (Some(l), Some(h)) => {
                    if secant > l.0.min(h.0) && secant < l.0.max(h.0) {
                        secant
                    } else {
                        0.5 * (l.0 + h.0)
                    }
                }
                (Some(l), None) => {
                    if secant.is_finite() && secant > l.0 {
                        secant.min(4.0 * l.0)
                    } else {
                        1.5 * l.0
                    }
                }
                (None, Some(h)) => {
                    if secant.is_finite() && secant > 0.0 && secant < h.0 {
                        secant.max(0.25 * h.0)
                    } else {
                        h.0 / 1.5
                    }
                }
                (None, None) => return None,
            };
            if let (Some(l), Some(h)) = (lo, hi) {
                if (h.0 - l.0).abs() <= 1e-15 * h.0 {
                    break;
                }
            }
            s = next;
        }
        None
    }

    /// The node at a converged speed `s`: tangents by forward differences (module doc).
    fn node(&self, phi: f64, s: f64, at: Crossing) -> Option<Node> {
        let u_hat = unit(phi);
        let h = DIFF_STEP * s;
        let ds = self.crossing(u_hat * (s + h))?;
        let dp = self.crossing(unit(phi + DIFF_STEP) * s)?;
        let r_s = (ds.residual - at.residual) / h;
        let t_s = (ds.time - at.time) / h;
        let r_phi = (dp.residual - at.residual) / DIFF_STEP;
        let t_phi = (dp.time - at.time) / DIFF_STEP;
        // R rises with the speed (module doc); anything else is not this curve.
        if r_s.is_nan() || r_s <= 0.0 || u_hat.x <= 0.0 {
            return None;
        }
        let s_phi = -r_phi / r_s; // ds/dφ on Γ
        let vx = s * u_hat.x;
        let vx_phi = s_phi * u_hat.x - s * u_hat.y;
        let du_dphi = 1.0 / (u_hat.x * u_hat.x);
        Some(Node {
            phi,
            speed: s,
            u: u_hat.y / u_hat.x,
            w: 1.0 / (vx * vx),
            dw: -2.0 * vx_phi / (vx * vx * vx) / du_dphi,
            time: at.time,
            dtime: (t_phi + t_s * s_phi) / du_dphi,
            slope: r_s,
            right_ok: false,
        })
    }

    /// Split the segments a ray overlaps (`overlaps(a, b)`) until each passes its midpoint
    /// check; false if the cap is met or a node does not converge. A segment's split depends
    /// only on its two nodes, so the segments refined are those of the curve refined
    /// everywhere; the others wait until a ray meets them (the lazy build, module doc).
    fn refine_where(&mut self, overlaps: impl Fn(&Node, &Node) -> bool) -> bool {
        let mut i = 0;
        while i + 1 < self.nodes.len() {
            let (a, b) = (self.nodes[i], self.nodes[i + 1]);
            if a.right_ok || !overlaps(&a, &b) {
                i += 1;
                continue;
            }
            let (w, time) = segment_at(&a, &b, 0.5);
            let u = 0.5 * (a.u + b.u);
            let mid = velocity(u, w);
            let ok = w > 0.0
                && self.crossing(mid).is_some_and(|c| {
                    c.residual.abs() <= CURVE_TOLERANCE && (c.time - time).abs() <= TIME_TOLERANCE
                });
            if ok {
                self.nodes[i].right_ok = true;
                i += 1;
                continue;
            }
            if self.nodes.len() >= MAX_NODES || b.phi - a.phi < MIN_SEGMENT {
                return false;
            }
            let phi = u.atan();
            let guess = if w > 0.0 {
                mid.norm()
            } else {
                a.speed.max(b.speed)
            };
            let Some(node) = self.solve(phi, guess, Some(0.5 * (a.slope + b.slope))) else {
                return false;
            };
            self.nodes.insert(i + 1, node);
        }
        true
    }

    /// Whether the ray `v0 + c d`, `0 < c ≤ c_max` (mirrored), reaches beyond end `end` of
    /// the curve (0: the line-of-sight end, 1: the lob end) at least as fast as the end node:
    /// only there can it meet the part of `Γ` not yet computed, since `s(φ)` rises beyond the
    /// ends (module doc).
    fn enters(&self, end: usize, v0: Vec2, d: Vec2, c_max: f64) -> bool {
        let e = if end == 0 {
            self.nodes[0]
        } else {
            self.nodes[self.nodes.len() - 1]
        };
        let u = unit(e.phi);
        let sign = if end == 0 { -1.0 } else { 1.0 };
        // Beyond the end's direction: sign·(u × V) ≥ 0, and V_x > 0.
        let cross = |v: Vec2| sign * (u.x * v.y - u.y * v.x);
        let mut range = (0.0, c_max);
        range = half_line([cross(v0), cross(d)], range);
        range = half_line([v0.x, d.x], range);
        if range.0.is_nan() || range.1.is_nan() || range.0 > range.1 {
            return false;
        }
        // |V| is convex along the ray: its largest value on the range is at an end.
        let fastest = (v0 + d * range.0).norm().max((v0 + d * range.1).norm());
        fastest >= e.speed
    }

    /// The directions (rad) between which `Γ`'s slowest point lies: the neighbours of the
    /// slowest node (unbounded past an end), since `s(φ)` falls to its minimum and rises
    /// after it (module doc).
    fn valley(&self) -> (f64, f64) {
        let slowest = (0..self.nodes.len())
            .min_by(|&i, &j| self.nodes[i].speed.total_cmp(&self.nodes[j].speed))
            .unwrap_or(0);
        let phi = |i: Option<usize>, beyond: f64| {
            i.and_then(|i| self.nodes.get(i)).map_or(beyond, |n| n.phi)
        };
        (
            phi(slowest.checked_sub(1), f64::NEG_INFINITY),
            phi(Some(slowest + 1), f64::INFINITY),
        )
    }

    /// One more node beyond end `end`, halfway to its singular direction; closes the end when
    /// it does not converge.
    fn extend_once(&mut self, end: usize) {
        let (lo, hi) = self.limits();
        let e = if end == 0 {
            self.nodes[0]
        } else {
            self.nodes[self.nodes.len() - 1]
        };
        let limit = if end == 0 { lo } else { hi };
        let phi = 0.5 * (e.phi + limit);
        match self.solve(phi, 1.5 * e.speed, Some(e.slope)) {
            Some(node) if end == 0 => self.nodes.insert(0, node),
            Some(node) => {
                let n = self.nodes.len();
                self.nodes[n - 1].right_ok = false;
                self.nodes.push(node);
            }
            None => self.open[end] = false,
        }
    }

    /// The task roots of the ray `V⁺ = velocity_before + c direction` (`direction` unit) with
    /// `0 < c ≤ c_max`, ascending, after refining the segments the ray spans; `None` when the
    /// curve cannot cover the ray's speeds or a segment's refinement fails (then for every
    /// later ray too).
    pub fn roots(
        &mut self,
        velocity_before: Vec2,
        direction: Vec2,
        c_max: f64,
    ) -> Option<Vec<TaskRoot>> {
        if !c_max.is_finite() || c_max <= 0.0 {
            return Some(Vec::new());
        }
        let mirror = |v: Vec2| Vec2::new(self.side * v.x, v.y);
        let (v0, d) = (mirror(velocity_before), mirror(direction));
        for end in 0..2 {
            for _ in 0..MAX_EXTEND {
                if !self.enters(end, v0, d, c_max) {
                    break;
                }
                if !self.open[end] || self.nodes.len() >= MAX_NODES {
                    return None;
                }
                self.extend_once(end);
            }
            if self.enters(end, v0, d, c_max) {
                return None;
            }
        }
        let valley = self.valley();
        let needs = |a: &Node, b: &Node| ray_needs(a, b, v0, d, c_max, valley);
        if self.failed || !self.refine_where(needs) {
            self.failed = true;
            return None;
        }
        // Along the ray V_x = L₁(c) = e + fc, V_y = a + bc (mirrored).
        let l1 = [v0.x, d.x, 0.0, 0.0];
        let mut out: Vec<TaskRoot> = Vec::new();
        for nodes in self.nodes.windows(2) {
            let (na, nb) = (&nodes[0], &nodes[1]);
            let h = nb.u - na.u;
            // Only the segments the ray needs can hold its roots (`ray_needs`), and those are
            // refined.
            if !needs(na, nb) {
                continue;
            }
            let Some(range) = ray_range(na, nb, v0, d, c_max) else {
                continue;
            };
            let m = [(v0.y - na.u * v0.x) / h, (d.y - na.u * d.x) / h, 0.0, 0.0];
            // w(t) L₁³ − L₁ = 0: Σ βₖ Mᵏ L₁³⁻ᵏ − L₁, a cubic in c (module doc).
            let beta = hermite(na.w, na.dw, nb.w, nb.dw, h);
            let l1_2 = mul(&l1, &l1);
            let m_2 = mul(&m, &m);
            let terms = [
                mul(&l1_2, &l1),
                mul(&l1_2, &m),
                mul(&l1, &m_2),
                mul(&m_2, &m),
            ];
            let mut poly = [-l1[0], -l1[1], 0.0, 0.0];
            for (k, term) in terms.iter().enumerate() {
                for i in 0..4 {
                    poly[i] += beta[k] * term[i];
                }
            }
            for &c in cubic_roots_in(poly, range.0, range.1).as_slice() {
                if c <= 0.0 || c > c_max {
                    continue;
                }
                let t = (poly_at(&m, c) / poly_at(&l1, c)).clamp(0.0, 1.0);
                out.push(TaskRoot {
                    speed_change: c,
                    velocity_after: velocity_before + direction * c,
                    flight_time: segment_at(na, nb, t).1,
                });
            }
        }
        out.sort_by(|a, b| a.speed_change.total_cmp(&b.speed_change));
        out.dedup_by(|b, a| {
            (b.speed_change - a.speed_change).abs() <= SAME_ROOT * a.speed_change.max(1.0)
        });
        Some(out)
    }

    /// Number of nodes (for the cost reported in tests and benchmarks).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the curve has no node (never, for a built curve).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// What a hit time knows of its curve.
#[derive(Debug, Clone, PartialEq)]
enum CacheState {
    /// Rays asked so far, served ray by ray.
    Counting(usize),
    /// The curve.
    Built(Box<ReachCurve>),
    /// No curve serves this hit time (lift, or it did not converge).
    Off,
}

/// The lazily built [`ReachCurve`] of one hit time: the first [`CURVE_AFTER`] rays are
/// searched one by one ([`SpeedChangeFlight::roots`]), later ones on the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachCache {
    state: RefCell<CacheState>,
}

impl Default for ReachCache {
    fn default() -> Self {
        ReachCache {
            state: RefCell::new(CacheState::Counting(0)),
        }
    }
}

impl ReachCache {
    /// The task roots of `flight` with `0 < c ≤ c_max`, ascending: on the hit time's curve
    /// where it serves this flight, else by [`SpeedChangeFlight::roots`].
    pub fn roots(&self, flight: &SpeedChangeFlight, c_max: f64) -> Vec<TaskRoot> {
        let mut state = self.state.borrow_mut();
        if let CacheState::Counting(n) = &mut *state {
            *n += 1;
            if *n <= CURVE_AFTER || flight.aero.magnus != 0.0 {
                return flight.roots(c_max);
            }
            *state = match ReachCurve::new(flight.aero, flight.gravity, flight.q) {
                Some(curve) => CacheState::Built(Box::new(curve)),
                None => CacheState::Off,
            };
        }
        if let CacheState::Built(curve) = &mut *state {
            if curve.serves(&flight.aero, flight.gravity, flight.q) {
                let n = flight.normal;
                if let Some(r) = curve.roots(flight.velocity_before, n / n.norm(), c_max) {
                    return r;
                }
            }
        }
        flight.roots(c_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero_task::SpeedChangeFlight;

    /// Every ray's roots on the curve are the ray-by-ray search's roots (to 1e-6 m/s), and
    /// each sends the flight through the target within the 1e-6 m a plan is held to.
    #[test]
    fn the_curve_finds_the_roots_the_ray_search_finds() {
        let aero = Aerodynamics {
            drag: 0.131,
            magnus: 0.0,
        };
        let q = Vec2::new(1.8, 0.53);
        let mut curve = ReachCurve::new(aero, 9.8, q).unwrap();
        let mut compared = 0;
        for k in 0..60 {
            let angle = -1.2 + 2.4 * f64::from(k) / 59.0;
            for v0 in [
                Vec2::new(-3.0, -2.9),
                Vec2::new(-4.5, 1.0),
                Vec2::new(-1.0, -4.0),
            ] {
                let n = Vec2::new(angle.cos(), angle.sin());
                let flight = SpeedChangeFlight {
                    aero,
                    gravity: 9.8,
                    q,
                    velocity_before: v0,
                    spin_before: 0.0,
                    normal: n,
                    spin_per_speed: 0.0,
                };
                let c_max = 20.0;
                let scan = flight.roots(c_max);
                let Some(on_curve) = curve.roots(v0, n, c_max) else {
                    continue;
                };
                assert_eq!(
                    scan.len(),
                    on_curve.len(),
                    "{angle} {v0:?}: {scan:?} {on_curve:?}"
                );
                for (a, b) in scan.iter().zip(&on_curve) {
                    assert!(
                        (a.speed_change - b.speed_change).abs() < 1e-6,
                        "{a:?} {b:?}"
                    );
                    let x = flight.crossing(b.speed_change).unwrap();
                    assert!(x.residual.abs() < 1e-6, "{x:?}");
                    assert!((x.time - b.flight_time).abs() < 1e-4, "{x:?} {b:?}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 40, "{compared}");
    }

    /// The lazily refined curve gives every ray the roots of the curve refined everywhere
    /// first, and refines fewer segments.
    #[test]
    fn lazy_refinement_gives_the_roots_of_the_full_curve() {
        let aero = Aerodynamics {
            drag: 0.131,
            magnus: 0.0,
        };
        // The target on the −x side: the mirrored frame.
        let q = Vec2::new(-1.8, 0.53);
        let mut lazy = ReachCurve::new(aero, 9.8, q).unwrap();
        let mut full = lazy.clone();
        assert!(full.refine_where(|_, _| true));
        let mut compared = 0;
        for k in 0..40 {
            let angle = std::f64::consts::PI - 1.2 + 2.4 * f64::from(k) / 39.0;
            let n = Vec2::new(angle.cos(), angle.sin());
            let v0 = Vec2::new(3.0, -2.9);
            let (Some(a), Some(b)) = (lazy.roots(v0, n, 20.0), full.roots(v0, n, 20.0)) else {
                continue;
            };
            assert_eq!(a, b, "{angle}");
            compared += a.len();
        }
        assert!(compared > 10, "{compared}");
        let refined = |c: &ReachCurve| c.nodes.iter().filter(|n| n.right_ok).count();
        assert!(
            refined(&lazy) < refined(&full),
            "{} {}",
            lazy.len(),
            full.len()
        );
    }
}
