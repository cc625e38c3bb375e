//! The nonlinear forward model that the uncertainty is propagated through, generic over the
//! scalar so that one code path gives the value (`f64`, for Monte Carlo and finite
//! differences) and its exact first derivatives (forward-mode dual numbers of `num-dual`).
//!
//! Given a perturbation `x` of every [`super::Source`] around the plan, it finds
//! 1. **the contact**: the arm coasts at its (perturbed) joint velocities through its
//!    (perturbed) pose, `θ(τ) = θ + δθ + θ̇(τ − δt_h)`; the object flies from its (perturbed)
//!    state at the hit time; the contact is the first time `τ` (near 0) at which the gap
//!    `n̂ᵀ(c − J₂) − h` between the bat's face line and the object's support point `c` in
//!    direction `−n̂` closes (for an ellipse or circle `c` slides on the boundary with the
//!    bat's normal; a polygon vertex — or edge — keeps the planned body point);
//! 2. **the impact** at that state: rigid arm `W = W_object + J M⁻¹ Jᵀ`, Coulomb friction
//!    with energetic restitution, traced as [`crate::friction::frictional_impulse`] does
//!    (slide, stick, reversal; with `μ = 0` it is the frictionless impact of eqs. (5)-(8));
//! 3. **the flight** to the closest approach to the target, `(p(t) − d)ᵀ v(t) = 0`, under
//!    gravity, quadratic drag `−k|v|v` and Magnus lift `k_M ω v⊥` (classical Runge-Kutta).
//!
//! Both root solves (contact time, closest approach) iterate `t ← t − f(t)/s` with a slope `s`
//! of the real part. At the converged value the dual part satisfies `f_x + f_t t_x = 0`, the
//! implicit-function derivative, whatever `s` is: the iteration's fixed point is exact.

use super::{Belief, SOURCES};
use crate::arm::ArmParams;
use crate::flight::ObjectState;
use crate::math::Vec2;
use nalgebra::Matrix2;

/// The scalars the forward model runs on: `f64` or a dual number over `f64`.
pub trait Real: crate::friction::TraceScalar {}
impl<T: crate::friction::TraceScalar> Real for T {}

/// A planar vector of [`Real`]s.
#[derive(Debug, Clone, Copy)]
pub struct V<D> {
    /// x component.
    pub x: D,
    /// y component.
    pub y: D,
}

impl<D: Real> V<D> {
    #[inline]
    fn new(x: D, y: D) -> Self {
        V { x, y }
    }
    #[inline]
    fn of(v: Vec2) -> Self {
        V::new(D::from(v.x), D::from(v.y))
    }
    #[inline]
    fn unit(angle: D) -> Self {
        let (s, c) = angle.sin_cos();
        V::new(c, s)
    }
    #[inline]
    fn dot(self, o: Self) -> D {
        self.x * o.x + self.y * o.y
    }
    #[inline]
    fn cross(self, o: Self) -> D {
        self.x * o.y - self.y * o.x
    }
    #[inline]
    fn perp(self) -> Self {
        V::new(-self.y, self.x)
    }
    #[inline]
    fn norm(self) -> D {
        self.dot(self).sqrt()
    }
    #[inline]
    fn add(self, o: Self) -> Self {
        V::new(self.x + o.x, self.y + o.y)
    }
    #[inline]
    fn sub(self, o: Self) -> Self {
        V::new(self.x - o.x, self.y - o.y)
    }
    #[inline]
    fn scale(self, s: D) -> Self {
        V::new(self.x * s, self.y * s)
    }
    /// `R(angle) self`.
    #[inline]
    fn rotate(self, angle: D) -> Self {
        let (s, c) = angle.sin_cos();
        V::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
}

/// A symmetric-or-not 2×2 matrix of [`Real`]s, row-major.
type M2<D> = [[D; 2]; 2];

fn mat_vec<D: Real>(m: &M2<D>, v: V<D>) -> V<D> {
    V::new(m[0][0] * v.x + m[0][1] * v.y, m[1][0] * v.x + m[1][1] * v.y)
}

/// How the object's contact point follows the bat's normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodyContact {
    /// An ellipse (a circle when equal): the point of the boundary whose inward normal is the
    /// bat's, `(A cos s, B sin s)` with `s = atan2(−n_y/A, −n_x/B)` in the body frame.
    Ellipse {
        /// Semi-axes (m).
        semi_axes: [f64; 2],
    },
    /// A point fixed in the body (a polygon vertex, or the planned point of an edge) (m).
    Fixed(Vec2),
    /// A polygon's edge met by an end of the bat (the end's rounded corner against the edge,
    /// as the lab world's contact resolves it: the normal is the edge's): a point of the edge
    /// and its outward unit normal, body frame (m, unitless).
    Edge {
        /// Which end of the bat meets the edge.
        end: BatEnd,
        /// A point of the edge, body frame (m).
        point: Vec2,
        /// The edge's outward unit normal, body frame.
        outward: Vec2,
    },
}

/// An end of the bat: where a contact falls when the object's point would meet the face's line
/// beyond the bat (eq. (18)'s `l₂ < a ≤ l₂ + l_b` violated).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatEnd {
    /// The far end, `a = l₂ + l_b`.
    Tip,
    /// The near end, `a = l₂`.
    Base,
}

impl BatEnd {
    /// Both ends.
    pub const BOTH: [BatEnd; 2] = [BatEnd::Tip, BatEnd::Base];

    /// The end's distance from J₂ along link 2 (m).
    pub fn distance(self, arm: &ArmParams) -> f64 {
        match self {
            BatEnd::Tip => arm.l2 + arm.lb,
            BatEnd::Base => arm.l2,
        }
    }

    /// The end a face contact at distance `a` (m) along link 2 falls past, if it is off the bat.
    pub fn past(arm: &ArmParams, a: f64) -> Option<BatEnd> {
        if a > arm.l2 + arm.lb {
            Some(BatEnd::Tip)
        } else if a <= arm.l2 {
            Some(BatEnd::Base)
        } else {
            None
        }
    }
}

impl BodyContact {
    fn point<D: Real>(&self, body_normal: V<D>) -> V<D> {
        match *self {
            BodyContact::Ellipse { semi_axes: [a, b] } => {
                let s = (-body_normal.y / D::from(a)).atan2(-body_normal.x / D::from(b));
                let (sin, cos) = s.sin_cos();
                V::new(cos * a, sin * b)
            }
            BodyContact::Fixed(p) | BodyContact::Edge { point: p, .. } => V::of(p),
        }
    }
}

/// Everything fixed about the plan and the world model the loop believes.
#[derive(Debug, Clone)]
pub struct ForwardModel {
    /// The arm (nominal).
    pub arm: ArmParams,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Target (m).
    pub target: Vec2,
    /// Object state at the planned hit time.
    pub object: ObjectState,
    /// Object mass (kg) and inertia (kg·m²).
    pub mass: f64,
    /// Object inertia about its centre of mass (kg·m²).
    pub inertia: f64,
    /// Planned restitution.
    pub restitution: f64,
    /// Planned joint angles (rad) and velocities (rad/s) at the hit.
    pub theta: [f64; 2],
    /// Planned joint velocities at the hit (rad/s).
    pub theta_dot: [f64; 2],
    /// The striking face's sign (±1).
    pub face: f64,
    /// The object's contact.
    pub contact: BodyContact,
    /// The polygon's hull, body frame, counter-clockwise (m); empty for an ellipse: the edges
    /// an end of the bat can meet ([`ForwardModel::end_contact`]).
    pub vertices: Vec<Vec2>,
    /// The believed model (friction, drag, Magnus, face offset).
    pub belief: Belief,
    /// First guess of the flight time to the closest approach (s).
    pub flight_guess: f64,
}

/// The forward model's answer.
#[derive(Debug, Clone, Copy)]
pub struct Landing<D> {
    /// Closest-approach point minus the target (m).
    pub miss: V<D>,
    /// Where on link 2 the contact falls, `a` (m); on the bat when `l₂ < a ≤ l₂ + l_b`.
    pub bat_distance: D,
    /// Time of the contact relative to the planned hit time (s).
    pub contact_time: D,
    /// Flight time from the contact to the closest approach (s).
    pub flight_time: D,
    /// The end of the bat that met the object; `None` for the face.
    pub end: Option<BatEnd>,
}

impl Landing<f64> {
    /// The issue-9 success: the closest approach within `success_radius` (m) of the target,
    /// after a contact on the bat's face (18) or at one of its ends; the event a Monte Carlo of
    /// the forward model counts.
    pub fn succeeds(&self, arm: &ArmParams, success_radius: f64) -> bool {
        (self.end.is_some() || arm.on_bat(self.bat_distance))
            && self.miss.x.hypot(self.miss.y) < success_radius
    }
}

/// Iterations of a root solve at most; the slope is exact to ~1e-8, so the value converges
/// quadratically-like in 3-5 and the dual part in 1-2 more.
const MAX_ROOT_ITERATIONS: usize = 40;
/// Iterations kept after the residual is below tolerance, to converge the dual part.
const EXTRA_ITERATIONS: usize = 2;
/// A root solve has converged when its Newton step is below this (s): at the few m/s of a
/// batting that is ~1e-11 m, far below any physical size and above the rounding of a
/// residual built from positions of order 1 m (1e-16 m times ~100 integration steps).
const TIME_TOLERANCE: f64 = 1e-12;
/// Step of the finite-difference slope of the contact gap (s): the gap is smooth on the scale
/// of the 1e-3 s it changes by a millimetre; 1e-6 s keeps the slope exact to ~1e-9 relative.
const SLOPE_STEP: f64 = 1e-6;
/// Largest Runge-Kutta step of the post-impact flight (s): with drag `k ≈ 0.13 /m` at 6 m/s
/// the local error is ~1e-14 m per step, so a 0.5 s flight is exact to ~1e-12 m (and exact for
/// a drag-free flight, a polynomial of degree 2).
pub const FLIGHT_STEP: f64 = 2.5e-3;
/// The contact is sought within this of the planned hit time (s): beyond it the object is
/// centimetres from the planned contact and the linearisation means nothing anyway.
const MAX_CONTACT_SHIFT: f64 = 0.05;

/// Solve `f(t) = 0` from `t0`, `f` returning the value and a slope of its real part; `None`
/// when it fails to converge or leaves `bound` (s).
fn solve<D: Real>(f: impl Fn(D) -> (D, f64), t0: D, bound: (f64, f64)) -> Option<D> {
    let mut t = t0;
    let mut extra = 0;
    for _ in 0..MAX_ROOT_ITERATIONS {
        let (value, slope) = f(t);
        if !(slope.is_finite() && slope != 0.0 && value.re().is_finite()) {
            return None;
        }
        let converged = (value.re() / slope).abs() <= TIME_TOLERANCE;
        t -= value * D::from(1.0 / slope);
        if !(t.re() > bound.0 && t.re() < bound.1) {
            return None;
        }
        if converged {
            extra += 1;
            if extra > EXTRA_ITERATIONS {
                return Some(t);
            }
        }
    }
    None
}

/// The scan of [`first_closest_approach`] steps this much (s): a closest approach is a sign
/// change of `(p − d)ᵀ v` from − to +, which for a flight of a few m/s past a target metres
/// away lies tenths of a second from any other root; 20 ms separates them.
const APPROACH_SCAN_STEP: f64 = 0.02;
/// Bisections of the scan's bracket: 2⁻⁴⁰ of 20 ms is below [`TIME_TOLERANCE`].
const APPROACH_BISECTIONS: usize = 40;

/// The first closest approach of a flight after `t = 0`: the first time in `(0, horizon)` (s)
/// at which `f = (p − d)ᵀ v` turns from − to + (a least distance), bracketed by a scan and
/// bisected; `None` when there is none (the object flies away from the target from the
/// contact on). The fallback when Newton's method from the plan's flight time leaves the
/// bound: a contact at the bat's end sends the object along another normal, so the plan's
/// flight time is a poor guess, and Newton's method from there can run to the other root of
/// `f`, the greatest distance.
fn first_closest_approach(f: impl Fn(f64) -> f64, horizon: f64) -> Option<f64> {
    let steps = (horizon / APPROACH_SCAN_STEP).ceil() as usize;
    let mut lo = 0.0;
    let mut f_lo = f(lo);
    for k in 1..=steps {
        let hi = (k as f64 * APPROACH_SCAN_STEP).min(horizon);
        let f_hi = f(hi);
        if !(f_hi.is_finite() && f_lo.is_finite()) {
            return None;
        }
        if f_lo <= 0.0 && f_hi > 0.0 {
            let (mut a, mut b) = (lo, hi);
            for _ in 0..APPROACH_BISECTIONS {
                let mid = 0.5 * (a + b);
                if f(mid) <= 0.0 {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            return Some(0.5 * (a + b));
        }
        (lo, f_lo) = (hi, f_hi);
    }
    None
}

/// The believed object and air parameters moved by the sources of one forecast.
struct Perturbed<D> {
    /// The air: drag `k` (1/m), Magnus `k_M` and gravity (m/s²).
    aero: Aero<D>,
    /// Coefficient of restitution (1).
    restitution: D,
    /// Coulomb friction coefficient at the bat (1).
    friction: D,
    /// Object mass (kg).
    mass: D,
    /// Object inertia about its centre of mass (kg·m²).
    inertia: D,
}

/// Believed aerodynamics: drag `k` (1/m) and Magnus `k_M`.
struct Aero<D> {
    drag: D,
    magnus: D,
    gravity: D,
}

impl<D: Real> Aero<D> {
    #[inline]
    fn acceleration(&self, v: V<D>, omega: D) -> V<D> {
        let drag = v.scale(-(self.drag * v.norm()));
        let lift = v.perp().scale(self.magnus * omega);
        V::new(drag.x + lift.x, drag.y + lift.y - self.gravity)
    }

    /// Position, velocity and acceleration after `t` from `(p, v)`, spin `omega`, in `steps`
    /// RK4 steps.
    fn fly(&self, p: V<D>, v: V<D>, omega: D, t: D, steps: usize) -> (V<D>, V<D>, V<D>) {
        let h = t * D::from(1.0 / steps as f64);
        let (mut p, mut v) = (p, v);
        let half = h * D::from(0.5);
        let sixth = h * D::from(1.0 / 6.0);
        let two = D::from(2.0);
        for _ in 0..steps {
            let a1 = self.acceleration(v, omega);
            let v2 = v.add(a1.scale(half));
            let a2 = self.acceleration(v2, omega);
            let v3 = v.add(a2.scale(half));
            let a3 = self.acceleration(v3, omega);
            let v4 = v.add(a3.scale(h));
            let a4 = self.acceleration(v4, omega);
            p = p.add(v.add(v2.scale(two)).add(v3.scale(two)).add(v4).scale(sixth));
            v = v.add(
                a1.add(a2.scale(two))
                    .add(a3.scale(two))
                    .add(a4)
                    .scale(sixth),
            );
        }
        let a = self.acceleration(v, omega);
        (p, v, a)
    }
}

/// The bat and the object at one instant, perturbed.
struct Scene<D> {
    /// Joint angles (rad).
    theta: [D; 2],
    /// J₂ (m).
    joint2: V<D>,
    /// The face's direction along the bat and its normal into the object.
    along: V<D>,
    normal: V<D>,
    /// Object centre of mass, velocity, spin.
    position: V<D>,
    velocity: V<D>,
    spin: D,
    /// Contact point on the object (world, m).
    contact: V<D>,
    /// Gap between the face and the contact point along the normal (m).
    gap: D,
}

impl ForwardModel {
    /// The landing for a perturbation `x` of the sources (in [`super::Source`] order, units
    /// as documented there). `None` if the bodies do not meet near the planned hit, do not
    /// approach, or the flight has no closest approach.
    pub fn landing<D: Real>(&self, x: &[D; SOURCES]) -> Option<Landing<D>> {
        self.landing_from(x, 0.0, self.flight_guess)
    }

    /// [`ForwardModel::landing`] with the root solves started at the contact time `tau0` and
    /// the flight time `flight0` (s): started at the roots of the unperturbed `f64` model, the
    /// dual solve needs only the iterations that converge its derivative part.
    pub fn landing_from<D: Real>(
        &self,
        x: &[D; SOURCES],
        tau0: f64,
        flight0: f64,
    ) -> Option<Landing<D>> {
        let c = |v: f64| D::from(v);
        let Perturbed {
            aero,
            restitution,
            friction,
            mass,
            inertia,
        } = self.perturbed(x);
        let scene_at = |tau: D| self.scene(x, &aero, tau);
        let gap = |tau: D| {
            let g = scene_at(tau).gap;
            let step = c(SLOPE_STEP);
            let slope = (scene_at(tau + step).gap.re() - scene_at(tau - step).gap.re())
                / (2.0 * SLOPE_STEP);
            (g, slope)
        };
        let tau = solve(gap, c(tau0), (-MAX_CONTACT_SHIFT, MAX_CONTACT_SHIFT))?;
        let s = scene_at(tau);
        let theta_dot = [c(self.theta_dot[0]) + x[8], c(self.theta_dot[1]) + x[9]];
        let (w, v_bat) = self.mobility(&s, theta_dot, mass, inertia);
        let r_o = s.contact.sub(s.position);
        let v_contact = s.velocity.add(r_o.perp().scale(s.spin)).sub(v_bat);
        let impulse = frictional_impulse(&w, s.normal, v_contact, restitution, friction)?;
        let velocity = s.velocity.add(impulse.scale(mass.recip()));
        let spin = s.spin + r_o.cross(impulse) / inertia;
        let target = V::of(self.target);
        let steps = |t: f64| ((t.abs() / FLIGHT_STEP).ceil() as usize).max(1);
        let approach = |t: D| {
            let (p, v, a) = aero.fly(s.position, velocity, spin, t, steps(t.re()));
            let d = p.sub(target);
            let slope = (v.dot(v) + d.dot(a)).re();
            (d.dot(v), slope)
        };
        let horizon = (10.0 * self.flight_guess.abs()).max(1.0);
        let t = match solve(approach, c(flight0.max(0.0)), (0.0, horizon)) {
            Some(t) => t,
            None => {
                // From a far guess: bracketed in f64, then the plain solve from there (its
                // steps there carry the derivative part, as from any converged start).
                let t0 = first_closest_approach(|t| approach(c(t)).0.re(), horizon)?;
                solve(approach, c(t0), (0.0, horizon))?
            }
        };
        let (p, _, _) = aero.fly(s.position, velocity, spin, t, steps(t.re()));
        Some(Landing {
            miss: p.sub(target),
            bat_distance: s.along.dot(s.contact.sub(s.joint2)),
            contact_time: tau,
            flight_time: t,
            end: self.end(),
        })
    }

    /// [`ForwardModel::landing`] to first order about the unperturbed landing `at` (the `f64`
    /// model's, converged): exact in value at `x = 0` and in first derivatives, for a fraction
    /// of the cost of [`ForwardModel::landing_from`] in dual numbers. At a converged root `t₀`
    /// of `f`, one Newton step `t₀ − f(t₀)/f'(t₀)` carries the implicit derivative
    /// `−f_x/f_t` exactly, so each root costs one evaluation in `D` (the contact gap's slope
    /// from the `f64` model); the closest-approach point at the perturbed flight time is
    /// `p(t₀) + v(t₀)(t − t₀)`, exact to first order, so the flight is flown once.
    pub fn linear_landing<D: Real>(
        &self,
        x: &[D; SOURCES],
        at: &Landing<f64>,
    ) -> Option<Landing<D>> {
        let c = |v: f64| D::from(v);
        let Perturbed {
            aero,
            restitution,
            friction,
            mass,
            inertia,
        } = self.perturbed(x);
        let x0 = x.map(|v| v.re());
        let aero0 = self.perturbed(&x0).aero;
        let tau0 = at.contact_time;
        let gap0 = |t: f64| self.scene(&x0, &aero0, t).gap;
        let slope = (gap0(tau0 + SLOPE_STEP) - gap0(tau0 - SLOPE_STEP)) / (2.0 * SLOPE_STEP);
        if !(slope.is_finite() && slope != 0.0) {
            return None;
        }
        let tau = c(tau0) - self.scene(x, &aero, c(tau0)).gap * c(1.0 / slope);
        let s = self.scene(x, &aero, tau);
        let theta_dot = [c(self.theta_dot[0]) + x[8], c(self.theta_dot[1]) + x[9]];
        let (w, v_bat) = self.mobility(&s, theta_dot, mass, inertia);
        let r_o = s.contact.sub(s.position);
        let v_contact = s.velocity.add(r_o.perp().scale(s.spin)).sub(v_bat);
        let impulse = frictional_impulse(&w, s.normal, v_contact, restitution, friction)?;
        let velocity = s.velocity.add(impulse.scale(mass.recip()));
        let spin = s.spin + r_o.cross(impulse) / inertia;
        let t0 = at.flight_time;
        let steps = ((t0.abs() / FLIGHT_STEP).ceil() as usize).max(1);
        let (p, v, a) = aero.fly(s.position, velocity, spin, c(t0), steps);
        let d = p.sub(V::of(self.target));
        let approach_slope = (v.dot(v) + d.dot(a)).re();
        if !(approach_slope.is_finite() && approach_slope != 0.0) {
            return None;
        }
        let dt = -(d.dot(v)) * c(1.0 / approach_slope);
        Some(Landing {
            miss: d.add(v.scale(dt)),
            bat_distance: s.along.dot(s.contact.sub(s.joint2)),
            contact_time: tau,
            flight_time: c(t0) + dt,
            end: self.end(),
        })
    }

    /// The end of the bat this model's contact is at; `None` for the face.
    fn end(&self) -> Option<BatEnd> {
        match self.contact {
            BodyContact::Edge { end, .. } => Some(end),
            _ => None,
        }
    }

    /// The polygon's edge that `end` of the bat meets when this (face) model's contact at the
    /// perturbation `x` falls past that end: the edge of the polygon's side facing the bat
    /// (outward normal against the face's) whose span along the bat holds the end's corner,
    /// at the pose of the planned hit time. `None` for an ellipse, or when the polygon does
    /// not reach over the end (the end passes beside the object: no contact).
    pub fn end_contact(&self, x: &[f64; SOURCES], end: BatEnd) -> Option<BodyContact> {
        let n = self.vertices.len();
        if n < 3 || matches!(self.contact, BodyContact::Edge { .. }) {
            return None;
        }
        let aero = self.perturbed(x).aero;
        let s = self.scene(x, &aero, 0.0);
        let angle = self.object.angle + x[4];
        let world = |v: Vec2| s.position.add(V::<f64>::of(v).rotate(angle));
        // The end's corner, in the bat's coordinate along link 2 from the planned contact.
        let along = |p: V<f64>| s.along.dot(p.sub(s.contact));
        let corner = end.distance(&self.arm) - s.along.dot(s.contact.sub(s.joint2));
        (0..n).find_map(|i| {
            let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
            let d = b - a;
            let outward = Vec2::new(d.y, -d.x).normalize();
            let faces_bat = V::<f64>::of(outward).rotate(angle).dot(s.normal) < 0.0;
            let (sa, sb) = (along(world(a)), along(world(b)));
            let spans = sa.min(sb) <= corner && corner <= sa.max(sb) && sa != sb;
            (faces_bat && spans).then_some(BodyContact::Edge {
                end,
                point: a,
                outward,
            })
        })
    }

    /// The landing of the contact the bodies make at the perturbation `x`: the face's when its
    /// contact falls on the bat, else the end's it falls past, against the edge
    /// [`ForwardModel::end_contact`] gives (a polygon's; an ellipse's end contact is not
    /// modelled: its face landing is returned, off the bat). `None` as [`ForwardModel::landing`],
    /// or when the end passes beside the polygon.
    pub fn landing_with_ends(&self, x: &[f64; SOURCES]) -> Option<Landing<f64>> {
        let face = self.landing(x)?;
        let Some(end) = BatEnd::past(&self.arm, face.bat_distance) else {
            return Some(face);
        };
        if self.vertices.is_empty() {
            return Some(face);
        }
        let mut at_end = self.clone();
        at_end.contact = self.end_contact(x, end)?;
        at_end.landing(x)
    }

    /// The believed parameters moved by the sources `x`: the air (drag `x[13]`, Magnus
    /// `x[14]`), restitution `x[11]`, friction `x[12]`, and the mass and inertia scaled by
    /// `1 + x[15]`, `1 + x[16]`.
    fn perturbed<D: Real>(&self, x: &[D; SOURCES]) -> Perturbed<D> {
        let c = |v: f64| D::from(v);
        let one = c(1.0);
        let belief = &self.belief;
        Perturbed {
            aero: Aero {
                drag: c(belief.drag) + x[13],
                magnus: c(belief.magnus) + x[14],
                gravity: c(self.gravity),
            },
            restitution: c(self.restitution) + x[11],
            friction: c(belief.friction) + x[12],
            mass: c(self.mass) * (one + x[15]),
            inertia: c(self.inertia) * (one + x[16]),
        }
    }

    /// The perturbed bat and object at `tau` after the planned hit time.
    fn scene<D: Real>(&self, x: &[D; SOURCES], aero: &Aero<D>, tau: D) -> Scene<D> {
        let c = |v: f64| D::from(v);
        let o = &self.object;
        let p0 = V::new(c(o.position.x) + x[0], c(o.position.y) + x[1]);
        let v0 = V::new(c(o.velocity.x) + x[2], c(o.velocity.y) + x[3]);
        let angle0 = c(o.angle) + x[4];
        let spin = c(o.angular_velocity) + x[5];
        // Over the few ms of a contact shift, drag and lift barely change: constant acceleration.
        let a = aero.acceleration(v0, spin);
        let half_tau2 = tau * tau * c(0.5);
        let position = p0.add(v0.scale(tau)).add(a.scale(half_tau2));
        let velocity = v0.add(a.scale(tau));
        let angle = angle0 + spin * tau;
        let lag = tau - x[10];
        let theta = [
            c(self.theta[0]) + x[6] + (c(self.theta_dot[0]) + x[8]) * lag,
            c(self.theta[1]) + x[7] + (c(self.theta_dot[1]) + x[9]) * lag,
        ];
        let joint2 = V::<D>::unit(theta[0]).scale(c(self.arm.l1));
        let along = V::<D>::unit(theta[0] + theta[1] + x[17]);
        let h = c(self.belief.face_offset);
        let (normal, contact, gap) = match self.contact {
            BodyContact::Edge {
                end,
                point,
                outward,
            } => {
                // The end's corner, rounded by the face offset (the bat's half thickness, as
                // the lab's capsule), against the edge's line: the normal is the edge's.
                let corner = joint2.add(along.scale(c(end.distance(&self.arm))));
                let out = V::of(outward).rotate(angle);
                let on_edge = position.add(V::of(point).rotate(angle));
                let gap = out.dot(corner.sub(on_edge)) - h;
                (out.scale(c(-1.0)), corner.sub(out.scale(h)), gap)
            }
            _ => {
                let normal = along.perp().scale(c(self.face));
                let body_normal = normal.rotate(-angle);
                let contact = position.add(self.contact.point(body_normal).rotate(angle));
                let gap = normal.dot(contact.sub(joint2)) - h;
                (normal, contact, gap)
            }
        };
        Scene {
            theta,
            joint2,
            along,
            normal,
            position,
            velocity,
            spin,
            contact,
            gap,
        }
    }

    /// `W = W_object + J M⁻¹ Jᵀ` and the bat's contact-point velocity `J θ̇` (eqs. (3)-(4), (24)).
    fn mobility<D: Real>(
        &self,
        s: &Scene<D>,
        theta_dot: [D; 2],
        mass: D,
        inertia: D,
    ) -> (M2<D>, V<D>) {
        let c = |v: f64| D::from(v);
        let rp = s.contact.sub(s.position).perp();
        let inv_m = mass.recip();
        let inv_i = inertia.recip();
        // M(θ₂) = M₀ + cos θ₂ · C (the only dependence on the pose, Sec. III-E).
        let m0: Matrix2<f64> = self.arm.mass_matrix(std::f64::consts::FRAC_PI_2);
        let m1: Matrix2<f64> = self.arm.mass_matrix(0.0) - m0;
        let cos2 = s.theta[1].cos();
        let m = |i: usize, j: usize| c(m0[(i, j)]) + c(m1[(i, j)]) * cos2;
        let det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
        let minv = [
            [m(1, 1) / det, -m(0, 1) / det],
            [-m(1, 0) / det, m(0, 0) / det],
        ];
        // J = [p⊥, (p − J₂)⊥] by columns.
        let j1 = s.contact.perp();
        let j2 = s.contact.sub(s.joint2).perp();
        let jac = [[j1.x, j2.x], [j1.y, j2.y]];
        let mut w = [[c(0.0); 2]; 2];
        for (r, row) in w.iter_mut().enumerate() {
            for (k, cell) in row.iter_mut().enumerate() {
                let mut sum = c(0.0);
                for a in 0..2 {
                    for b in 0..2 {
                        sum += jac[r][a] * minv[a][b] * jac[k][b];
                    }
                }
                let rp_rp = [[rp.x * rp.x, rp.x * rp.y], [rp.y * rp.x, rp.y * rp.y]];
                let diag = if r == k { inv_m } else { c(0.0) };
                *cell = sum + diag + rp_rp[r][k] * inv_i;
            }
        }
        let v_bat = V::new(
            jac[0][0] * theta_dot[0] + jac[0][1] * theta_dot[1],
            jac[1][0] * theta_dot[0] + jac[1][1] * theta_dot[1],
        );
        (w, v_bat)
    }
}

/// The impulse on the object of a Coulomb-frictional impact with energetic restitution:
/// the library's trace [`crate::friction::trace_impulse`] in [`Real`] arithmetic. `None` when
/// the bodies separate or friction jams.
fn frictional_impulse<D: Real>(
    w: &M2<D>,
    n: V<D>,
    velocity_before: V<D>,
    restitution: D,
    friction: D,
) -> Option<V<D>> {
    let t = n.perp();
    let (wn, wt) = (mat_vec(w, n), mat_vec(w, t));
    let frame = crate::friction::ContactFrame {
        w: [n.dot(wn), n.dot(wt), t.dot(wn), t.dot(wt)],
        vn: n.dot(velocity_before),
        vt: t.dot(velocity_before),
        speed: velocity_before.norm().re(),
    };
    let trace = crate::friction::trace_impulse(&frame, restitution, friction)?;
    Some(
        n.scale(trace.normal_impulse)
            .add(t.scale(trace.tangential_impulse)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::perp;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The forward model's contact-frame wrapper of the one trace gives the library's impulse.
        #[test]
        fn generic_trace_is_the_librarys(
            a in 0.1f64..10.0, b in -5.0f64..5.0, cc in 0.1f64..10.0,
            angle in 0.0f64..std::f64::consts::TAU, vn in -5.0f64..-0.01, vt in -5.0f64..5.0,
            e in 0.0f64..1.0, mu in 0.0f64..1.5,
        ) {
            let m = Matrix2::new(a, b, 0.0, cc);
            let w = m * m.transpose() + Matrix2::identity() * 0.1;
            let n = Vec2::new(angle.cos(), angle.sin());
            let v = n * vn + perp(n) * vt;
            let lib = crate::friction::frictional_impulse(&w, n, v, e, mu);
            let wg = [[w[(0, 0)], w[(0, 1)]], [w[(1, 0)], w[(1, 1)]]];
            let ours = frictional_impulse(&wg, V::of(n), V::of(v), e, mu);
            match (lib, ours) {
                (Some(l), Some(o)) => {
                    let err = (l.impulse - Vec2::new(o.x, o.y)).norm();
                    prop_assert!(err <= 1e-12 * (1.0 + l.impulse.norm()), "{} vs {:?}", l.impulse, o);
                }
                (None, None) => {}
                (l, o) => prop_assert!(false, "{:?} vs {:?}", l, o),
            }
        }
    }
}
