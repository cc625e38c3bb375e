//! Physics identities of the frictionless impact (paper Sec. II, III-C; NOTES §2 items 2, 8,
//! 20), as property tests over random valid cases: random arm states (both Θ₂ branches, both
//! σ₁ readings), random contacts on the bat with the normal pointing into the object, random
//! objects approaching the bat, `e ∈ [0, 1]`.
//!
//! Every expected value is computed here from first principles (see `common`), not read from
//! the library: post-impact contact velocities from the post-impact body velocities, the mass
//! matrix from the three bodies' kinetic energies, the energy function of eq. (5) integrated
//! numerically along the impulse.

mod common;

use batting::arm::ArmParams;
use batting::impact::{
    arm_impact, arm_mobility, free_bat_impact, object_mobility, FreeBat, ImpactModel, ImpactObject,
    ImpactOutcome,
};
use batting::math::Vec2;
use common::*;
use proptest::prelude::*;

/// Relative tolerance for identities that hold exactly in real arithmetic and are computed
/// with a handful of operations on O(1)…O(10³) numbers: a few hundred ulps.
const IDENTITY_RTOL: f64 = 1e-10;

/// Simpson steps for integrating eq. (5); the integrand is linear in I, so any even count is
/// exact up to rounding.
const SIMPSON_STEPS: usize = 64;

#[derive(Debug, Clone)]
struct ArmCase {
    arm: ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    object: ImpactObject,
    p: Vec2,
    n: Vec2,
    e: f64,
}

/// A random object on the `+n` side of the contact `p`, approaching the bat point moving at
/// `bat_point_velocity` (its velocity is shifted along `n` if it was not approaching).
#[allow(clippy::too_many_arguments)]
fn object_at(
    p: Vec2,
    n: Vec2,
    mass: f64,
    radius: f64,
    offset: (f64, f64),
    velocity: (f64, f64, f64),
    approach: f64,
    bat_point_velocity: Vec2,
) -> ImpactObject {
    let t = perp(n);
    let position = p + n * offset.0 + t * offset.1;
    let mut object = ImpactObject {
        mass,
        inertia: 0.5 * mass * radius * radius,
        position,
        velocity: Vec2::new(velocity.0, velocity.1),
        angular_velocity: velocity.2,
    };
    let vn = n.dot(
        &(object.velocity + perp(p - position) * object.angular_velocity - bat_point_velocity),
    );
    if vn > -0.1 {
        object.velocity -= n * (vn + approach);
    }
    object
}

fn arm_case() -> impl Strategy<Value = ArmCase> {
    (
        (any::<bool>(), any::<bool>(), -0.429..3.571f64, 0.0..1.0f64),
        (-0.85..0.85f64, -5.0..5.0f64, 0.0..1.0f64),
        (0.002..0.2f64, 0.01..0.08f64, 0.005..0.08f64, -0.05..0.05f64),
        (-8.0..8.0f64, -8.0..8.0f64, -30.0..30.0f64, 0.1..5.0f64),
        0.0..=1.0f64,
    )
        .prop_map(
            |(
                (mirrored, com1, t1, t2f),
                (w1, w2, af),
                (m, r, depth, side),
                (vx, vy, om, appr),
                e,
            )| {
                let mut arm = ArmParams {
                    sigma1_about_com: com1,
                    ..ArmParams::default()
                };
                if mirrored {
                    arm.theta2_range = [-3.1, 0.9];
                    arm.initial_angles = [0.0, -3.0];
                }
                let [lo, hi] = arm.theta2_range;
                let theta = [t1, lo + (hi - lo) * t2f];
                let theta_dot = [w1, w2];
                let a = arm.l2 + arm.lb * (0.001 + 0.999 * af);
                let p = joint2(&arm, theta) + unit(theta[0] + theta[1]) * a;
                let n = arm.face_normal(theta);
                let vb = link2_point_velocity(&arm, theta, theta_dot, p);
                let object = object_at(p, n, m, r, (depth, side), (vx, vy, om), appr, vb);
                ArmCase {
                    arm,
                    theta,
                    theta_dot,
                    object,
                    p,
                    n,
                    e,
                }
            },
        )
}

#[derive(Debug, Clone)]
struct BatCase {
    bat: FreeBat,
    object: ImpactObject,
    p: Vec2,
    n: Vec2,
    e: f64,
}

fn bat_case() -> impl Strategy<Value = BatCase> {
    (
        (0.0..std::f64::consts::TAU, -1.0..1.0f64, -1.0..1.0f64),
        (0.05..1.0f64, 0.02..0.2f64, 0.0..0.05f64, -0.15..0.15f64),
        (-6.0..6.0f64, -6.0..6.0f64, -20.0..20.0f64),
        (0.002..0.2f64, 0.01..0.08f64, 0.005..0.08f64, -0.05..0.05f64),
        (-8.0..8.0f64, -8.0..8.0f64, -30.0..30.0f64, 0.1..5.0f64),
        0.0..=1.0f64,
    )
        .prop_map(
            |(
                (na, px, py),
                (mb, rb, bdepth, bside),
                (bvx, bvy, bw),
                (m, r, depth, side),
                (vx, vy, om, appr),
                e,
            )| {
                let n = unit(na);
                let p = Vec2::new(px, py);
                // The bat's centre of mass is on the −n side (the bat pushes along +n).
                let center = p - n * bdepth + perp(n) * bside;
                let bat = FreeBat {
                    velocity: Vec2::new(bvx, bvy),
                    angular_velocity: bw,
                    mass: mb,
                    inertia: mb * rb * rb / 3.0,
                    center,
                };
                let vb = bat.velocity + perp(p - center) * bw;
                let object = object_at(p, n, m, r, (depth, side), (vx, vy, om), appr, vb);
                BatCase {
                    bat,
                    object,
                    p,
                    n,
                    e,
                }
            },
        )
}

fn object_point_velocity(o: &ImpactObject, v: Vec2, w: f64, p: Vec2) -> Vec2 {
    v + perp(p - o.position) * w
}

/// Pre-impact normal contact velocity `n̂ᵀ(v_o − v_b)`, computed here.
fn arm_vn_before(c: &ArmCase) -> f64 {
    let vo = object_point_velocity(&c.object, c.object.velocity, c.object.angular_velocity, c.p);
    c.n.dot(&(vo - link2_point_velocity(&c.arm, c.theta, c.theta_dot, c.p)))
}

fn arm_vn_after(c: &ArmCase, out: &ImpactOutcome) -> f64 {
    let vo = object_point_velocity(
        &c.object,
        out.object_velocity,
        out.object_angular_velocity,
        c.p,
    );
    let td = out
        .arm_theta_dot
        .expect("arm models report joint velocities");
    c.n.dot(&(vo - link2_point_velocity(&c.arm, c.theta, td, c.p)))
}

fn run_arm(c: &ArmCase, model: ImpactModel) -> ImpactOutcome {
    arm_impact(
        &c.arm,
        c.theta,
        c.theta_dot,
        &c.object,
        c.p,
        c.n,
        c.e,
        model,
    )
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= IDENTITY_RTOL * (1.0 + scale.abs())
}

/// Object + arm kinetic energy with the physical mass matrix (J).
fn arm_system_energy(c: &ArmCase, v: Vec2, w: f64, td: [f64; 2]) -> f64 {
    0.5 * c.object.mass * v.norm_squared()
        + 0.5 * c.object.inertia * w * w
        + arm_kinetic_energy(&c.arm, c.theta, td)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// NOTES §2 item 20: without friction the energetic law is Newton's, `v_n⁺ = −e v_n⁻`,
    /// with `v_n⁺` recomputed from the post-impact velocities of both bodies.
    #[test]
    fn newton_law_holds_for_arm_models(c in arm_case()) {
        let vn = arm_vn_before(&c);
        prop_assert!(vn < 0.0);
        for model in [ImpactModel::Rigid, ImpactModel::Paper] {
            let out = run_arm(&c, model);
            prop_assert!(close(out.normal.normal_velocity_before, vn, vn), "{model:?}");
            let after = arm_vn_after(&c, &out);
            prop_assert!(close(after, -c.e * vn, vn), "{model:?}: v_n⁺ = {after}, −e v_n⁻ = {}", -c.e * vn);
            prop_assert!(close(out.normal.normal_velocity_after, after, vn));
            prop_assert!(out.normal.impulse > 0.0);
        }
    }

    #[test]
    fn newton_law_holds_for_free_bat(c in bat_case()) {
        let vo = object_point_velocity(&c.object, c.object.velocity, c.object.angular_velocity, c.p);
        let vb = c.bat.velocity + perp(c.p - c.bat.center) * c.bat.angular_velocity;
        let vn = c.n.dot(&(vo - vb));
        let out = free_bat_impact(&c.bat, &c.object, c.p, c.n, c.e);
        let (bv, bw) = out.bat_after.expect("free bat reports its velocities");
        let vo_after = object_point_velocity(&c.object, out.object_velocity, out.object_angular_velocity, c.p);
        let vb_after = bv + perp(c.p - c.bat.center) * bw;
        let after = c.n.dot(&(vo_after - vb_after));
        prop_assert!(close(after, -c.e * vn, vn), "v_n⁺ = {after}, −e v_n⁻ = {}", -c.e * vn);
    }

    /// Eq. (5)-(7): integrate dE/dI = −n̂ᵀv(I) numerically, with the contact velocity v(I)
    /// recomputed from the bodies' velocities after an impulse I (eq. (1) for the object, the
    /// model's joint-velocity change for the arm). Compression stores E_max by I_c; restitution
    /// releases e²E_max by I_r.
    #[test]
    fn restitution_phase_releases_e2_emax_arm(c in arm_case()) {
        for model in [ImpactModel::Rigid, ImpactModel::Paper] {
            let out = run_arm(&c, model);
            let vn_at = |i: f64| {
                let v = c.object.velocity + c.n * (i / c.object.mass);
                let w = c.object.angular_velocity + cross(c.p - c.object.position, c.n) * i / c.object.inertia;
                let d = arm_delta(&c.arm, c.theta, c.p, c.n, i, model);
                let td = [c.theta_dot[0] + d[0], c.theta_dot[1] + d[1]];
                c.n.dot(&(object_point_velocity(&c.object, v, w, c.p) - link2_point_velocity(&c.arm, c.theta, td, c.p)))
            };
            let ic = out.normal.compression_impulse;
            let ir = out.normal.impulse;
            let stored = simpson(|i| -vn_at(i), 0.0, ic, SIMPSON_STEPS);
            let released = -simpson(|i| -vn_at(i), ic, ir, SIMPSON_STEPS);
            let emax = out.normal.max_energy;
            prop_assert!(vn_at(ic).abs() <= 1e-9 * (1.0 + arm_vn_before(&c).abs()), "compression ends at zero velocity");
            prop_assert!(close(stored, emax, emax), "{model:?}: ∫₀^I_c = {stored}, E_max = {emax}");
            prop_assert!(close(released, c.e * c.e * stored, emax), "{model:?}: released {released}, e²E_max {}", c.e * c.e * stored);
            prop_assert!(close(out.normal.released_energy, released, emax));
        }
    }

    #[test]
    fn restitution_phase_releases_e2_emax_free_bat(c in bat_case()) {
        let out = free_bat_impact(&c.bat, &c.object, c.p, c.n, c.e);
        let vn_at = |i: f64| {
            let v = c.object.velocity + c.n * (i / c.object.mass);
            let w = c.object.angular_velocity + cross(c.p - c.object.position, c.n) * i / c.object.inertia;
            let bv = c.bat.velocity - c.n * (i / c.bat.mass);
            let bw = c.bat.angular_velocity - cross(c.p - c.bat.center, c.n) * i / c.bat.inertia;
            c.n.dot(&(object_point_velocity(&c.object, v, w, c.p) - (bv + perp(c.p - c.bat.center) * bw)))
        };
        let ic = out.normal.compression_impulse;
        let stored = simpson(|i| -vn_at(i), 0.0, ic, SIMPSON_STEPS);
        let released = -simpson(|i| -vn_at(i), ic, out.normal.impulse, SIMPSON_STEPS);
        prop_assert!(close(stored, out.normal.max_energy, stored));
        prop_assert!(close(released, c.e * c.e * stored, stored));
    }

    /// NOTES §2 item 8: under `rigid`, W = W_object + J M⁻¹ Jᵀ is symmetric positive definite,
    /// and equals the matrix built here from the bodies' kinetic energies.
    #[test]
    fn rigid_w_is_symmetric_positive_definite(c in arm_case()) {
        let w = object_mobility(c.object.mass, c.object.inertia, c.p - c.object.position)
            + arm_mobility(&c.arm, c.theta, c.p, ImpactModel::Rigid);
        let scale = w.norm();
        prop_assert!((w[(0, 1)] - w[(1, 0)]).abs() <= 1e-12 * scale, "asymmetric: {w}");
        let ours = body_mobility(c.object.mass, c.object.inertia, c.p - c.object.position)
            + arm_share(&c.arm, c.theta, c.p, ImpactModel::Rigid);
        prop_assert!((w - ours).norm() <= IDENTITY_RTOL * scale, "library {w} vs ours {ours}");
        let sym = (w + w.transpose()) * 0.5;
        let eig = sym.symmetric_eigen().eigenvalues;
        prop_assert!(eig.iter().all(|&l| l > 0.0), "eigenvalues {eig}");
        // The arm's share alone is positive semi-definite.
        let arm_eig = arm_mobility(&c.arm, c.theta, c.p, ImpactModel::Rigid).symmetric_eigen().eigenvalues;
        prop_assert!(arm_eig.iter().all(|&l| l >= -1e-12 * scale));
        // And the outcome reports this W.
        let out = run_arm(&c, ImpactModel::Rigid);
        prop_assert!((out.mobility - w).norm() <= 1e-14 * scale);
    }

    /// Eq. (1) and the arm dynamics: the object's linear momentum changes by I n̂ and its
    /// angular momentum about its centre by r_o × I n̂ (every model); the arm's generalised
    /// momentum changes by −Jᵀ n̂ I (rigid), with M and J built here.
    #[test]
    fn momentum_bookkeeping_arm(c in arm_case()) {
        for model in [ImpactModel::Rigid, ImpactModel::Paper] {
            let out = run_arm(&c, model);
            let i = out.normal.impulse;
            let dp = (out.object_velocity - c.object.velocity) * c.object.mass;
            prop_assert!((dp - c.n * i).norm() <= IDENTITY_RTOL * (1.0 + i), "{model:?}");
            let dl = (out.object_angular_velocity - c.object.angular_velocity) * c.object.inertia;
            prop_assert!(close(dl, cross(c.p - c.object.position, c.n) * i, i));
        }
        let out = run_arm(&c, ImpactModel::Rigid);
        let i = out.normal.impulse;
        let td = out.arm_theta_dot.unwrap();
        let dtd = nalgebra::Vector2::new(td[0] - c.theta_dot[0], td[1] - c.theta_dot[1]);
        let m = mass_matrix(&c.arm, c.theta);
        let j = jacobian(&c.arm, c.theta, c.p);
        let lhs = m * dtd;
        let rhs = -(j.transpose() * c.n) * i;
        prop_assert!((lhs - rhs).norm() <= IDENTITY_RTOL * (1.0 + rhs.norm()), "M Δθ̇ = {lhs}, −Jᵀn I = {rhs}");
    }

    /// Free bat: total linear momentum is conserved, and angular momentum about any point.
    #[test]
    fn momentum_conserved_free_bat(c in bat_case(), ox in -2.0..2.0f64, oy in -2.0..2.0f64) {
        let out = free_bat_impact(&c.bat, &c.object, c.p, c.n, c.e);
        let (bv, bw) = out.bat_after.unwrap();
        let origin = Vec2::new(ox, oy);
        let linear = |vo: Vec2, vb: Vec2| vo * c.object.mass + vb * c.bat.mass;
        let angular = |vo: Vec2, wo: f64, vb: Vec2, wb: f64| {
            c.object.inertia * wo
                + c.object.mass * cross(c.object.position - origin, vo)
                + c.bat.inertia * wb
                + c.bat.mass * cross(c.bat.center - origin, vb)
        };
        let p0 = linear(c.object.velocity, c.bat.velocity);
        let p1 = linear(out.object_velocity, bv);
        prop_assert!((p0 - p1).norm() <= IDENTITY_RTOL * (1.0 + p0.norm()), "{p0} → {p1}");
        let l0 = angular(c.object.velocity, c.object.angular_velocity, c.bat.velocity, c.bat.angular_velocity);
        let l1 = angular(out.object_velocity, out.object_angular_velocity, bv, bw);
        prop_assert!(close(l0, l1, l0.abs() + out.normal.impulse * 3.0), "{l0} → {l1}");
    }

    /// The kinetic energy lost is the (1 − e²) part of E_max not released (Sec. II-B), for
    /// the object with the rigid arm (T_arm = ½θ̇ᵀM(θ)θ̇) and with the free bat; and
    /// E_max = (v_n⁻)²/(2 n̂ᵀWn̂) with W built here.
    #[test]
    fn kinetic_energy_loss_is_one_minus_e2_emax_arm(c in arm_case()) {
        let out = run_arm(&c, ImpactModel::Rigid);
        let before = arm_system_energy(&c, c.object.velocity, c.object.angular_velocity, c.theta_dot);
        let after = arm_system_energy(&c, out.object_velocity, out.object_angular_velocity, out.arm_theta_dot.unwrap());
        let emax = out.normal.max_energy;
        let loss = before - after;
        prop_assert!((loss - (1.0 - c.e * c.e) * emax).abs() <= 1e-9 * (1.0 + before), "loss {loss}, (1−e²)E_max {}", (1.0 - c.e * c.e) * emax);
        let w = body_mobility(c.object.mass, c.object.inertia, c.p - c.object.position)
            + arm_share(&c.arm, c.theta, c.p, ImpactModel::Rigid);
        let vn = arm_vn_before(&c);
        prop_assert!(close(emax, vn * vn / (2.0 * c.n.dot(&(w * c.n))), emax));
    }

    #[test]
    fn kinetic_energy_loss_is_one_minus_e2_emax_free_bat(c in bat_case()) {
        let out = free_bat_impact(&c.bat, &c.object, c.p, c.n, c.e);
        let (bv, bw) = out.bat_after.unwrap();
        let t = |vo: Vec2, wo: f64, vb: Vec2, wb: f64| {
            0.5 * c.object.mass * vo.norm_squared()
                + 0.5 * c.object.inertia * wo * wo
                + 0.5 * c.bat.mass * vb.norm_squared()
                + 0.5 * c.bat.inertia * wb * wb
        };
        let before = t(c.object.velocity, c.object.angular_velocity, c.bat.velocity, c.bat.angular_velocity);
        let after = t(out.object_velocity, out.object_angular_velocity, bv, bw);
        let emax = out.normal.max_energy;
        prop_assert!(((before - after) - (1.0 - c.e * c.e) * emax).abs() <= 1e-9 * (1.0 + before));
        let w = body_mobility(c.object.mass, c.object.inertia, c.p - c.object.position)
            + body_mobility(c.bat.mass, c.bat.inertia, c.p - c.bat.center);
        prop_assert!((out.mobility - w).norm() <= IDENTITY_RTOL * w.norm());
    }
}

/// Documents (does not endorse) the printed Sec. III-C arm model: its joint-velocity jumps
/// are not those of a mechanical system with the arm's mass matrix, so the kinetic energy
/// bookkeeping of Sec. II-B fails with it (NOTES §2 item 8). Pinned on the Fig. 7 state.
#[test]
fn paper_arm_model_breaks_energy_bookkeeping_on_fig7_state() {
    let arm = ArmParams::default();
    let com = Vec2::new(0.5500, 0.58275);
    let vertex = Vec2::new(0.03, -0.04) - Vec2::new(-0.002805, 0.024715);
    let p = com + rot(4.5, vertex);
    let n = Vec2::new(0.992, 0.127).normalize();
    let c = ArmCase {
        arm,
        theta: [0.219, 1.479],
        theta_dot: [0.525, -4.884],
        object: ImpactObject {
            mass: 0.0175,
            inertia: 0.0000267,
            position: com,
            velocity: Vec2::new(-3.0, -2.91),
            angular_velocity: 10.0,
        },
        p,
        n,
        e: 0.8,
    };
    let rigid = run_arm(&c, ImpactModel::Rigid);
    let paper = run_arm(&c, ImpactModel::Paper);
    let loss = |out: &ImpactOutcome| {
        arm_system_energy(
            &c,
            c.object.velocity,
            c.object.angular_velocity,
            c.theta_dot,
        ) - arm_system_energy(
            &c,
            out.object_velocity,
            out.object_angular_velocity,
            out.arm_theta_dot.unwrap(),
        )
    };
    let expected = |out: &ImpactOutcome| (1.0 - c.e * c.e) * out.normal.max_energy;
    assert!((loss(&rigid) - expected(&rigid)).abs() < 1e-12);
    let mismatch = (loss(&paper) - expected(&paper)).abs();
    assert!(
        mismatch > 0.1 * expected(&paper),
        "paper model energy mismatch {mismatch}"
    );
}
