//! Planar impact **with Coulomb friction** (the paper's future work, Sec. VI), for the reality
//! gap of the simulated experiment and for studying how much friction changes a plan's outcome.
//!
//! The frictionless model of [`crate::impact`] is the case `μ = 0`. With friction the impulse
//! `I = p_n n̂ + p_t t̂` (`t̂ = n̂⊥`) is traced as a function of the normal impulse `p_n`
//! (Stronge's method, after Routh): the contact velocity `v = v_o − v_b` changes as
//! `dv = W dI` (eq. (3)); while the contact slides, `dp_t = −μ sgn(v_t) dp_n`; when `v_t`
//! reaches zero the contact sticks if the ratio `r = −W_tn/W_tt` needed to keep `v_t = 0` is
//! within the friction cone (`|r| ≤ μ`), and otherwise slides on in the direction of
//! `sgn(W_tn)` (slip reversal). Compression ends at `v_n = 0`; restitution ends once the work of
//! the normal impulse recovers `e²` of what compression absorbed (the energetic coefficient of
//! Sec. II-B; with friction this is what keeps the energy from increasing, which Newton's law
//! does not guarantee).
//!
//! Each phase is linear in `p_n`, so the trace is exact: no integration step.

use crate::arm::ArmParams;
use crate::impact::{
    arm_contact, inverse_mass_matrix, object_mobility, ImpactModel, ImpactObject, ImpactOutcome,
    NormalImpulse,
};
use crate::math::{cross, perp, Vec2};
use nalgebra::Matrix2;
use serde::Serialize;

/// How the contact ended the impact (in JSON: `slide`, `stick`, `reversal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum FinalContact {
    /// Sliding throughout (or frictionless).
    #[serde(rename = "slide")]
    Sliding,
    /// The tangential velocity reached zero and stayed there.
    #[serde(rename = "stick")]
    Sticking,
    /// The tangential velocity reached zero and reversed.
    #[serde(rename = "reversal")]
    Reversed,
}

impl FinalContact {
    /// All endings, in the order slide, stick, reversal.
    pub const ALL: [FinalContact; 3] = [
        FinalContact::Sliding,
        FinalContact::Sticking,
        FinalContact::Reversed,
    ];

    /// The name used in JSON and text output.
    pub fn name(self) -> &'static str {
        match self {
            FinalContact::Sliding => "slide",
            FinalContact::Sticking => "stick",
            FinalContact::Reversed => "reversal",
        }
    }
}

/// The frictional impulse and its bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionalImpulse {
    /// Impulse on the object, world frame (N·s).
    pub impulse: Vec2,
    /// Normal component `p_n` (N·s).
    pub normal_impulse: f64,
    /// Tangential component `p_t` along `t̂ = n̂⊥` (N·s).
    pub tangential_impulse: f64,
    /// Contact velocity after the impact, world frame (m/s).
    pub velocity_after: Vec2,
    /// Work of the normal impulse during compression (J, ≤ 0).
    pub compression_work: f64,
    /// Normal impulse at the end of compression (N·s).
    pub compression_impulse: f64,
    /// How the contact ended.
    pub final_contact: FinalContact,
}

/// Phases at most: slide, stick or reverse, then restitution splits each once. A trace
/// needing more has a degenerate `W`.
const MAX_SEGMENTS: usize = 16;

/// Relative size below which the tangential velocity counts as zero: rounding of
/// `v_t + a_t Δp` near its root is about `1e-15` of the speeds involved.
const STICK_TOLERANCE: f64 = 1e-12;

/// The scalars the impulse trace runs on: `f64`, or a forward-mode dual number of `num-dual`
/// (branch decisions on the real parts), so that [`crate::uncertainty`] differentiates the very
/// trace the planner and the simulator use.
pub trait TraceScalar: num_dual::DualNum<Primitive = f64> + Copy {}
impl<T: num_dual::DualNum<Primitive = f64> + Copy> TraceScalar for T {}

/// The impact problem in the contact frame `(n̂, t̂ = n̂⊥)`: `W`'s four components and the
/// contact velocity before, all in any [`TraceScalar`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFrame<D> {
    /// `n̂ᵀ W n̂`, `n̂ᵀ W t̂`, `t̂ᵀ W n̂`, `t̂ᵀ W t̂` (1/kg).
    pub w: [D; 4],
    /// Normal contact velocity before (m/s, < 0 approaching).
    pub vn: D,
    /// Tangential contact velocity before (m/s).
    pub vt: D,
    /// The contact speed `|v|` before (m/s): the scale of the stick test.
    pub speed: f64,
}

/// The trace's result in the contact frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpulseTrace<D> {
    /// Normal impulse `p_n` (N·s).
    pub normal_impulse: D,
    /// Tangential impulse `p_t` (N·s).
    pub tangential_impulse: D,
    /// Work of the normal impulse during compression (J, ≤ 0).
    pub compression_work: D,
    /// Normal impulse at the end of compression (N·s).
    pub compression_impulse: D,
    /// How the contact ended.
    pub final_contact: FinalContact,
}

/// Trace the impulse of a frictional impact in the contact frame, in any [`TraceScalar`]
/// (see [`frictional_impulse`] for the model). With `μ = 0` the ratio is `−μ sgn(v_t)`, zero
/// in value but keeping the derivative with respect to μ.
pub fn trace_impulse<D: TraceScalar>(
    frame: &ContactFrame<D>,
    restitution: D,
    friction: D,
) -> Option<ImpulseTrace<D>> {
    if frame.vn.re() >= 0.0 {
        return None;
    }
    let mut trace = Trace::start(frame);
    for _ in 0..MAX_SEGMENTS {
        let slip = trace.slip_law(frame, friction);
        let segment = trace.segment(frame, slip)?;
        trace.advance(slip, segment);
        if segment.ends_phase && !trace.end_phase(restitution) {
            break;
        }
    }
    Some(trace.finish())
}

/// The state of the impulse trace between segments: impulses so far, the contact velocity,
/// the phase and the work bookkeeping of the energetic restitution (Sec. II-B).
struct Trace<D> {
    /// Normal contact velocity (m/s).
    vn: D,
    /// Tangential contact velocity (m/s).
    vt: D,
    /// Normal impulse so far (N·s).
    pn: D,
    /// Tangential impulse so far (N·s).
    pt: D,
    /// In compression (`v_n < 0`), else restitution.
    compressing: bool,
    /// Work `∫ v_n dp_n` of the current phase (J).
    work: D,
    /// Compression's work, once compression ended (J, ≤ 0).
    compression_work: D,
    /// Compression's normal impulse, once compression ended (N·s).
    compression_impulse: D,
    /// The restitution work to recover, `−e² × compression_work` (J).
    target: D,
    /// How the contact ends, as far as traced.
    final_contact: FinalContact,
    /// The contact has stuck (it then stays stuck).
    stuck: bool,
    /// The stick test's velocity scale (m/s).
    scale: f64,
}

/// One segment's slip law: how the tangential impulse and velocity follow `p_n`.
#[derive(Clone, Copy)]
struct SlipLaw<D> {
    /// `dp_t/dp_n`: `−μ sgn(v_t)` sliding, `−W_tn/W_tt` stuck (unitless).
    ratio: D,
    /// `dv_n/dp_n` (1/kg).
    an: D,
    /// `dv_t/dp_n` (1/kg): zero while stuck.
    at: D,
}

/// One segment's length and how it ends.
#[derive(Clone, Copy)]
struct Segment<D> {
    /// Normal impulse of the segment (N·s).
    dp: D,
    /// It ends the phase (compression at `v_n = 0`, or restitution's work recovered), rather
    /// than the slip (at `v_t = 0`).
    ends_phase: bool,
    /// The slip stops within the segment or at its end.
    slip_stops: bool,
}

impl<D: TraceScalar> Trace<D> {
    fn start(frame: &ContactFrame<D>) -> Self {
        let zero = D::from(0.0);
        Trace {
            vn: frame.vn,
            vt: frame.vt,
            pn: zero,
            pt: zero,
            compressing: true,
            work: zero,
            compression_work: zero,
            compression_impulse: zero,
            target: zero,
            final_contact: FinalContact::Sliding,
            stuck: false,
            scale: frame.speed.max(f64::MIN_POSITIVE),
        }
    }

    /// Coulomb's law for the next segment: sliding opposes `v_t`; at `v_t = 0` the contact
    /// sticks if the ratio that keeps `v_t = 0` lies in the friction cone, else it slides on
    /// in the direction its acceleration takes it (slip reversal).
    fn slip_law(&mut self, frame: &ContactFrame<D>, friction: D) -> SlipLaw<D> {
        let c = |v: f64| D::from(v);
        let [wnn, wnt, wtn, wtt] = frame.w;
        let ratio = if friction.re() == 0.0 {
            -friction * c(self.vt.re().signum())
        } else if self.stuck || self.vt.re().abs() <= STICK_TOLERANCE * self.scale {
            let r = if wtt.re() > 0.0 { -wtn / wtt } else { c(0.0) };
            if r.re().abs() <= friction.re() {
                self.stuck = true;
                self.final_contact = FinalContact::Sticking;
                self.vt = c(0.0);
                r
            } else {
                self.final_contact = FinalContact::Reversed;
                -friction * c(wtn.re().signum())
            }
        } else {
            -friction * c(self.vt.re().signum())
        };
        let an = wnn + wnt * ratio;
        let at = if self.stuck {
            c(0.0)
        } else {
            wtn + wtt * ratio
        };
        SlipLaw { ratio, an, at }
    }

    /// The segment's length: until `v_t = 0` (the slip stops), `v_n = 0` (compression ends) or
    /// the restitution work is recovered, whichever comes first. `None`: the trace fails (a
    /// compression that deepens for ever, or a non-finite length).
    fn segment(&self, frame: &ContactFrame<D>, slip: SlipLaw<D>) -> Option<Segment<D>> {
        let (vn, vt, an, at) = (self.vn, self.vt, slip.an, slip.at);
        let slip_end = (!self.stuck && at.re() != 0.0 && vt.re() != 0.0 && (-vt / at).re() > 0.0)
            .then(|| -vt / at);
        // A segment deepening the approach is followed only while the slip is bound to stop.
        if self.compressing && an.re() <= 0.0 && slip_end.is_none() {
            return None;
        }
        let phase_end = if self.compressing {
            (an.re() > 0.0).then(|| -vn / an)
        } else {
            self.restitution_end(frame, an)
        };
        let ends_phase = match (phase_end, slip_end) {
            (Some(pe), Some(d)) => pe.re() <= d.re(),
            (Some(_), None) => true,
            (None, _) => false,
        };
        let dp = if ends_phase { phase_end } else { slip_end }?;
        dp.re().is_finite().then_some(Segment {
            dp,
            ends_phase,
            slip_stops: slip_end.is_some(),
        })
    }

    /// The least `Δ > 0` with `work + v_n Δ + a_n Δ²/2 = target`: the normal impulse left
    /// until restitution has recovered its work.
    fn restitution_end(&self, frame: &ContactFrame<D>, an: D) -> Option<D> {
        let c = |v: f64| D::from(v);
        let vn = self.vn;
        let remaining = self.target - self.work;
        if remaining.re() <= 0.0 {
            Some(c(0.0))
        } else if an.re().abs() < f64::EPSILON * frame.w[0].re().abs() {
            Some(remaining / c(vn.re().max(f64::MIN_POSITIVE)))
        } else {
            let disc = vn * vn + c(2.0) * an * remaining;
            (disc.re() >= 0.0).then(|| (-vn + disc.sqrt()) / an)
        }
    }

    /// Move along the segment: the velocity is linear in `p_n` (eq. (3)), the work quadratic.
    fn advance(&mut self, slip: SlipLaw<D>, seg: Segment<D>) {
        let dp = seg.dp;
        self.work += self.vn * dp + D::from(0.5) * slip.an * dp * dp;
        self.pn += dp;
        self.pt += slip.ratio * dp;
        self.vn += slip.an * dp;
        self.vt = if seg.slip_stops && !seg.ends_phase {
            D::from(0.0)
        } else {
            self.vt + slip.at * dp
        };
    }

    /// At a phase end: compression hands over to restitution, whose target is `e²` of the
    /// work compression absorbed (the energetic coefficient, Sec. II-B). Whether the trace
    /// goes on.
    fn end_phase(&mut self, restitution: D) -> bool {
        if !self.compressing {
            return false;
        }
        self.compressing = false;
        self.vn = D::from(0.0);
        self.compression_work = self.work;
        self.compression_impulse = self.pn;
        self.target = -restitution * restitution * self.work;
        self.work = D::from(0.0);
        self.target.re() > 0.0
    }

    fn finish(self) -> ImpulseTrace<D> {
        ImpulseTrace {
            normal_impulse: self.pn,
            tangential_impulse: self.pt,
            compression_work: self.compression_work,
            compression_impulse: self.compression_impulse,
            final_contact: self.final_contact,
        }
    }
}

/// Trace the impulse of a frictional impact.
///
/// `mobility` is `W` (1/kg), `normal` the unit contact normal from the bat into the object,
/// `velocity_before` the contact velocity `v_o − v_b` (m/s), `restitution` the energetic `e`,
/// `friction` the Coulomb coefficient `μ ≥ 0`. Returns `None` when the bodies are separating
/// (`v_n ≥ 0`) or when friction jams the contact (`dv_n/dp_n ≤ 0` while compressing, which a
/// positive-definite `W` with small enough μ excludes). A sliding segment that would deepen
/// the approach (`dv_n/dp_n ≤ 0`) is followed while the slip is still bound to stop: once
/// it stops, sticking has `dv_n/dp_n = det W / W_tt > 0` (Stronge's "jam" resolved by stick).
/// The trace itself is [`trace_impulse`].
pub fn frictional_impulse(
    mobility: &Matrix2<f64>,
    normal: Vec2,
    velocity_before: Vec2,
    restitution: f64,
    friction: f64,
) -> Option<FrictionalImpulse> {
    let n = normal;
    let t = perp(n);
    let w = mobility;
    let frame = ContactFrame {
        w: [
            n.dot(&(w * n)),
            n.dot(&(w * t)),
            t.dot(&(w * n)),
            t.dot(&(w * t)),
        ],
        vn: n.dot(&velocity_before),
        vt: t.dot(&velocity_before),
        speed: velocity_before.norm(),
    };
    let trace = trace_impulse(&frame, restitution, friction)?;
    let impulse = n * trace.normal_impulse + t * trace.tangential_impulse;
    Some(FrictionalImpulse {
        impulse,
        normal_impulse: trace.normal_impulse,
        tangential_impulse: trace.tangential_impulse,
        velocity_after: velocity_before + w * impulse,
        compression_work: trace.compression_work,
        compression_impulse: trace.compression_impulse,
        final_contact: trace.final_contact,
    })
}

/// Velocities after a frictional impact of an arm-held bat (rigid arm, `W = W_object + J M⁻¹ Jᵀ`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionalOutcome {
    /// The impulse trace.
    pub impulse: FrictionalImpulse,
    /// Object velocity after (m/s).
    pub object_velocity: Vec2,
    /// Object angular velocity after (rad/s).
    pub object_angular_velocity: f64,
    /// Joint velocities after (rad/s): `θ̇⁺ = θ̇⁻ − M⁻¹Jᵀ I`.
    pub arm_theta_dot: [f64; 2],
}

/// The rigid-arm impact of [`crate::impact::arm_impact`] with Coulomb friction `μ` at the
/// contact `p`, normal `n` (unit, bat into object). `None` as for [`frictional_impulse`].
#[allow(clippy::too_many_arguments)]
pub fn arm_impact_with_friction(
    arm: &ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    object: &ImpactObject,
    p: Vec2,
    n: Vec2,
    restitution: f64,
    friction: f64,
) -> Option<FrictionalOutcome> {
    let r_o = p - object.position;
    let (w, v_b) = arm_contact(arm, theta, theta_dot, object, p, ImpactModel::Rigid);
    let j = arm.contact_jacobian(theta, p);
    let f = frictional_impulse(&w, n, object.point_velocity(p) - v_b, restitution, friction)?;
    let d = -(inverse_mass_matrix(arm, theta) * j.transpose() * f.impulse);
    Some(FrictionalOutcome {
        impulse: f,
        object_velocity: object.velocity + f.impulse / object.mass,
        object_angular_velocity: object.angular_velocity + cross(r_o, f.impulse) / object.inertia,
        arm_theta_dot: [theta_dot[0] + d.x, theta_dot[1] + d.y],
    })
}

/// An object striking an immovable surface (the ground, a wall) with Coulomb friction: the
/// surface term of `W` vanishes, so `W = W_object` (eq. (4)) and the contact velocity is the
/// object's point velocity (eq. (2)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceImpact {
    /// `W = W_object` (1/kg).
    pub mobility: Matrix2<f64>,
    /// Contact velocity before the impact, world frame (m/s).
    pub contact_velocity_before: Vec2,
    /// The impulse trace; `None` when the object is not approaching the surface (`v_n ≥ 0`),
    /// which leaves it unchanged.
    pub impulse: Option<FrictionalImpulse>,
    /// Object velocity after (m/s).
    pub object_velocity: Vec2,
    /// Object angular velocity after (rad/s).
    pub object_angular_velocity: f64,
}

/// Friction stopped the normal approach from ever ending (possible only for a `W` that is
/// not positive definite).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("friction jams the contact: the normal approach never ends")]
pub struct FrictionJam;

/// The impact of `object` on an immovable surface at world point `p`, unit normal `n` from
/// the surface into the object, energetic restitution `e` and friction `μ`.
pub fn fixed_surface_impact(
    object: &ImpactObject,
    p: Vec2,
    n: Vec2,
    restitution: f64,
    friction: f64,
) -> Result<SurfaceImpact, FrictionJam> {
    let r_o = p - object.position;
    let w = object_mobility(object.mass, object.inertia, r_o);
    let v = object.point_velocity(p);
    let impulse = if n.dot(&v) >= 0.0 {
        None
    } else {
        Some(frictional_impulse(&w, n, v, restitution, friction).ok_or(FrictionJam)?)
    };
    let total = impulse.map_or(Vec2::zeros(), |f| f.impulse);
    Ok(SurfaceImpact {
        mobility: w,
        contact_velocity_before: v,
        impulse,
        object_velocity: object.velocity + total / object.mass, // eq. (1)
        object_angular_velocity: object.angular_velocity + cross(r_o, total) / object.inertia,
    })
}

impl FrictionalOutcome {
    /// As the frictionless [`ImpactOutcome`] of an arm: `normal` holds the normal impulse
    /// `p_n`, `I_c`, `E_max = −∫v_n dp_n` over compression and `v_n` before and after.
    pub fn as_impact_outcome(
        &self,
        mobility: Matrix2<f64>,
        normal: Vec2,
        batting_velocity: Vec2,
        restitution: f64,
    ) -> ImpactOutcome {
        let f = &self.impulse;
        let max_energy = -f.compression_work;
        let vn_after = normal.dot(&f.velocity_after);
        let vn_before = vn_after - normal.dot(&(mobility * f.impulse));
        ImpactOutcome {
            mobility,
            normal: NormalImpulse {
                normal_mobility: normal.dot(&(mobility * normal)),
                normal_velocity_before: vn_before,
                compression_impulse: f.compression_impulse,
                impulse: f.normal_impulse,
                max_energy,
                released_energy: restitution * restitution * max_energy,
                normal_velocity_after: vn_after,
            },
            batting_velocity,
            object_velocity: self.object_velocity,
            object_angular_velocity: self.object_angular_velocity,
            arm_theta_dot: Some(self.arm_theta_dot),
            bat_after: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::impact::normal_impulse;
    use proptest::prelude::*;

    fn spd(a: f64, b: f64, c: f64) -> Matrix2<f64> {
        // [a b; b c] made positive definite.
        let m = Matrix2::new(a, b, 0.0, c);
        m * m.transpose() + Matrix2::identity() * 0.1
    }

    proptest! {
        #[test]
        fn frictionless_case_is_the_energetic_impact(
            a in 0.1f64..10.0, b in -5.0f64..5.0, c in 0.1f64..10.0,
            angle in 0.0f64..std::f64::consts::TAU, vn in -5.0f64..-0.01, vt in -5.0f64..5.0, e in 0.0f64..1.0,
        ) {
            let w = spd(a, b, c);
            let n = Vec2::new(angle.cos(), angle.sin());
            let v = n * vn + perp(n) * vt;
            let f = frictional_impulse(&w, n, v, e, 0.0).unwrap();
            let exact = normal_impulse(n.dot(&(w * n)), vn, e);
            prop_assert!((f.normal_impulse - exact.impulse).abs() <= 1e-9 * exact.impulse.abs());
            prop_assert!(f.tangential_impulse.abs() < 1e-15);
        }

        #[test]
        fn friction_never_creates_energy_and_respects_the_cone(
            a in 0.1f64..10.0, b in -5.0f64..5.0, c in 0.1f64..10.0,
            angle in 0.0f64..std::f64::consts::TAU, vn in -5.0f64..-0.01, vt in -5.0f64..5.0,
            e in 0.0f64..1.0, mu in 0.0f64..1.5,
        ) {
            let w = spd(a, b, c);
            let n = Vec2::new(angle.cos(), angle.sin());
            let v = n * vn + perp(n) * vt;
            if let Some(f) = frictional_impulse(&w, n, v, e, mu) {
                // Kinetic energy change of the whole system: Iᵀ(v⁻ + v⁺)/2 (linear impulse response).
                let de = 0.5 * f.impulse.dot(&(v + f.velocity_after));
                prop_assert!(de <= 1e-9 * (1.0 + v.norm_squared() * f.normal_impulse), "energy gained: {}", de);
                prop_assert!(f.tangential_impulse.abs() <= mu * f.normal_impulse * (1.0 + 1e-9) + 1e-15);
                prop_assert!(f.normal_impulse > 0.0);
                // The bodies separate.
                prop_assert!(n.dot(&f.velocity_after) >= -1e-9 * v.norm());
            }
        }
    }

    #[test]
    fn large_friction_sticks() {
        let w = Matrix2::new(3.0, 0.5, 0.5, 2.0);
        let n = Vec2::new(1.0, 0.0);
        let v = Vec2::new(-2.0, 0.3);
        let f = frictional_impulse(&w, n, v, 0.5, 5.0).unwrap();
        assert_eq!(f.final_contact, FinalContact::Sticking);
        // Stuck from then on: no tangential contact velocity after the impact.
        assert!(perp(n).dot(&f.velocity_after).abs() < 1e-12);
    }

    #[test]
    fn arm_with_zero_friction_matches_the_frictionless_arm() {
        let arm = ArmParams::default();
        let object = ImpactObject {
            mass: 0.0175,
            inertia: 3.55e-5,
            position: Vec2::new(0.45, 0.45),
            velocity: Vec2::new(-2.8, -2.5),
            angular_velocity: 10.0,
        };
        let theta = [-0.28, 2.12];
        let n = arm.face_normal(theta);
        let p = arm.link2_point(theta, 0.5);
        let exact = crate::impact::arm_impact(
            &arm,
            theta,
            [-0.85, -2.8],
            &object,
            p,
            n,
            0.8,
            ImpactModel::Rigid,
        );
        let f =
            arm_impact_with_friction(&arm, theta, [-0.85, -2.8], &object, p, n, 0.8, 0.0).unwrap();
        assert!((f.object_velocity - exact.object_velocity).norm() < 1e-12);
        let td = exact.arm_theta_dot.unwrap();
        assert!(
            (f.arm_theta_dot[0] - td[0]).abs() < 1e-12
                && (f.arm_theta_dot[1] - td[1]).abs() < 1e-12
        );
        // With friction the tangential impulse changes the spin.
        let g =
            arm_impact_with_friction(&arm, theta, [-0.85, -2.8], &object, p, n, 0.8, 0.3).unwrap();
        assert!((g.object_angular_velocity - exact.object_angular_velocity).abs() > 1.0);
    }

    #[test]
    fn fixed_surface_conserves_angular_momentum_about_the_contact() {
        // An ellipse-like body dropped spinning onto the ground: the impulse acts at the contact
        // point, so the angular momentum about that point is conserved, and stick ends with no
        // contact slip.
        let object = ImpactObject {
            mass: 0.0364,
            inertia: 1.684e-5,
            position: Vec2::new(0.0, 0.03),
            velocity: Vec2::new(0.6, -2.5),
            angular_velocity: -8.0,
        };
        let p = Vec2::new(0.004, 0.0);
        let n = Vec2::new(0.0, 1.0);
        for (mu, end) in [(0.0, FinalContact::Sliding), (2.0, FinalContact::Sticking)] {
            let s = fixed_surface_impact(&object, p, n, 0.5, mu).unwrap();
            let r = object.position - p;
            let l = |v: Vec2, w: f64| object.mass * cross(r, v) + object.inertia * w;
            let before = l(object.velocity, object.angular_velocity);
            let after = l(s.object_velocity, s.object_angular_velocity);
            assert!((before - after).abs() < 1e-15, "{before} vs {after}");
            let f = s.impulse.unwrap();
            assert_eq!(f.final_contact, end);
            let after_contact =
                s.object_velocity + perp(p - object.position) * s.object_angular_velocity;
            assert!((after_contact - f.velocity_after).norm() < 1e-12);
        }
        // Moving away from the ground: nothing happens.
        let away = ImpactObject {
            velocity: Vec2::new(0.0, 1.0),
            angular_velocity: 0.0,
            ..object
        };
        let s = fixed_surface_impact(&away, p, n, 0.5, 0.3).unwrap();
        assert!(s.impulse.is_none() && s.object_velocity == away.velocity);
    }

    #[test]
    fn separating_contact_has_no_impact() {
        let w = Matrix2::identity();
        assert!(
            frictional_impulse(&w, Vec2::new(1.0, 0.0), Vec2::new(0.5, 1.0), 0.8, 0.3).is_none()
        );
    }
}
