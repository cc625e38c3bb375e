//! Inverse kinematics (eqs. (16)-(21), NOTES §2 item 5) and the task condition (eqs. (10)-(14),
//! NOTES §2 items 3-4) as property tests.

mod common;

use batting::arm::{ArmParams, Face};
use batting::impact::{arm_impact, ImpactModel, ImpactObject};
use batting::math::Vec2;
use batting::task::{normal_batting_velocity, task_roots};
use common::*;
use proptest::prelude::*;

/// (16)-(18) must hold to this (m, or unitless for (16)): the brief's 1e-12.
const IK_TOL: f64 = 1e-12;

/// A valid root must send the centre of mass through the target to this (m), for flights a
/// batting arm can produce (at most `MEANINGFUL_FLIGHT_TIME` and `MEANINGFUL_SPEED`).
const TARGET_TOL: f64 = 1e-9;

/// Flights up to this long (s) get the absolute `TARGET_TOL`.
const MEANINGFUL_FLIGHT_TIME: f64 = 3.0;

/// Post-impact speeds up to this (m/s) get the absolute `TARGET_TOL`.
const MEANINGFUL_SPEED: f64 = 30.0;

/// The target tolerance for a flight of `t` seconds at speed `speed`. The quadratic also has
/// absurd valid roots (c ≈ 450 m/s, a 90 s flight 40 km high); there the height at the target
/// is a difference of numbers ~10⁴ m, so the tolerance scales with the flight's size.
fn target_tolerance(t: f64, speed: f64, g: f64) -> f64 {
    if t <= MEANINGFUL_FLIGHT_TIME && speed <= MEANINGFUL_SPEED {
        TARGET_TOL
    } else {
        TARGET_TOL * (speed * t).max(0.5 * g * t * t).max(1.0)
    }
}

fn arm(mirrored: bool) -> ArmParams {
    let mut arm = ArmParams::default();
    if mirrored {
        arm.theta2_range = [-3.1, 0.9];
        arm.initial_angles = [0.0, -3.0];
    }
    arm
}

/// Check (16)-(18), the ranges and the face for one IK solution.
fn check_ik(
    arm: &ArmParams,
    p: Vec2,
    n: Vec2,
    theta: [f64; 2],
    a: f64,
) -> Result<(), TestCaseError> {
    let l1h = unit(theta[0]);
    let l2h = unit(theta[0] + theta[1]);
    prop_assert!(n.dot(&l2h).abs() <= IK_TOL, "(16): n·l̂₂ = {}", n.dot(&l2h));
    prop_assert!(
        n.dot(&(p - l1h * arm.l1)).abs() <= IK_TOL,
        "(17): {}",
        n.dot(&(p - l1h * arm.l1))
    );
    let a_here = l2h.dot(&(p - l1h * arm.l1));
    prop_assert!(
        a_here > arm.l2 && a_here <= arm.l2 + arm.lb,
        "(18): a = {a_here}"
    );
    prop_assert!(
        (a_here - a).abs() <= IK_TOL,
        "reported a = {a}, actual {a_here}"
    );
    prop_assert!(theta[0] >= arm.theta1_range[0] && theta[0] <= arm.theta1_range[1]);
    prop_assert!(theta[1] >= arm.theta2_range[0] && theta[1] <= arm.theta2_range[1]);
    // The striking face's normal is n (NOTES §0).
    let face = match arm.face() {
        Face::Minus => -1.0,
        Face::Plus => 1.0,
    };
    prop_assert!((perp(l2h) * face - n).norm() <= IK_TOL);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// A contact generated from a pose: every IK solution satisfies (16)-(18) to 1e-12, and
    /// one of the two branches recovers the pose.
    #[test]
    fn ik_solutions_satisfy_16_to_18_and_recover_the_pose(
        mirrored in any::<bool>(), t1 in -0.429..3.571f64, t2f in 0.0..1.0f64, af in 0.0..1.0f64,
    ) {
        let arm = arm(mirrored);
        let [lo, hi] = arm.theta2_range;
        let theta = [t1, lo + (hi - lo) * t2f];
        let a = arm.l2 + arm.lb * (0.001 + 0.998 * af);
        let p = joint2(&arm, theta) + unit(theta[0] + theta[1]) * a;
        let n = arm.face_normal(theta);
        let mut recovered = false;
        for branch in 0..2 {
            if let Ok(s) = arm.inverse_kinematics(p, n, branch) {
                check_ik(&arm, p, n, s.theta, s.bat_distance)?;
                if (s.theta[0] - theta[0]).abs() < 1e-9 && (s.theta[1] - theta[1]).abs() < 1e-9 {
                    recovered = true;
                }
            }
        }
        prop_assert!(recovered, "pose {theta:?} not recovered from p = {p}, n = {n}");
    }

    /// Random contact points in the workspace and random normals: every solution satisfies
    /// (16)-(18), and the library finds exactly the poses an independent IK finds.
    #[test]
    fn ik_on_random_contacts_matches_an_independent_solver(
        mirrored in any::<bool>(), r in 0.0..1.2f64, phi in -3.2..3.2f64, alpha in -3.2..3.2f64,
    ) {
        let arm = arm(mirrored);
        let p = unit(phi) * r;
        let n = unit(alpha);
        let face = match arm.face() { Face::Minus => -1.0, Face::Plus => 1.0 };
        let mut ours = inverse_kinematics(&arm, p, n, face);
        let mut lib = Vec::new();
        for branch in 0..2 {
            if let Ok(s) = arm.inverse_kinematics(p, n, branch) {
                check_ik(&arm, p, n, s.theta, s.bat_distance)?;
                lib.push((s.theta, s.bat_distance));
            }
        }
        // Ignore solutions within 1e-9 of a range or bat end, where rounding decides.
        let marginal = |(t, a): &([f64; 2], f64)| {
            (a - arm.l2).abs() < 1e-9 || (a - arm.l2 - arm.lb).abs() < 1e-9
                || (t[0] - arm.theta1_range[0]).abs() < 1e-9 || (t[0] - arm.theta1_range[1]).abs() < 1e-9
                || (t[1] - arm.theta2_range[0]).abs() < 1e-9 || (t[1] - arm.theta2_range[1]).abs() < 1e-9
        };
        ours.retain(|s| !marginal(s));
        lib.retain(|s| !marginal(s));
        prop_assert_eq!(ours.len(), lib.len(), "ours {:?} library {:?}", ours, lib);
        for (t, _) in &ours {
            prop_assert!(lib.iter().any(|(u, _)| (u[0] - t[0]).abs() < 1e-9 && (u[1] - t[1]).abs() < 1e-9));
        }
    }

    /// The task roots: each real root solves (12) (expanded independently here); every valid
    /// root's ballistic flight passes through the target to 1e-9 m at its flight time; validity
    /// is exactly c > 0 and t > 0; no root of (12) is missed.
    #[test]
    fn task_roots_reach_the_target(
        vx in -8.0..2.0f64, vy in -6.0..6.0f64, alpha in -1.5..1.5f64,
        qx in 0.2..3.0f64, qy in -1.5..1.5f64, g in 9.0..10.0f64,
    ) {
        let v = Vec2::new(vx, vy);
        let n = unit(alpha);
        let q = Vec2::new(qx, qy);
        let roots = task_roots(v, n, q, g);
        let ours = task_speed_changes(v, n, q, g);
        prop_assert_eq!(roots.len(), ours.len(), "library {:?} ours {:?}", roots, ours);
        for (r, c) in roots.iter().zip(&ours) {
            prop_assert!((r.speed_change - c).abs() <= 1e-8 * (1.0 + c.abs()), "c = {} vs {c}", r.speed_change);
            prop_assert!((r.velocity_after - (v + n * r.speed_change)).norm() <= 1e-12 * (1.0 + r.speed_change.abs()));
            let t = r.flight_time;
            prop_assert_eq!(r.is_valid(), r.speed_change > 0.0 && t > 0.0 && t.is_finite());
            if r.is_valid() {
                let reached = r.velocity_after * t - Vec2::new(0.0, 0.5 * g * t * t);
                let tol = target_tolerance(t, r.velocity_after.norm(), g);
                prop_assert!((reached - q).norm() <= tol, "misses by {}", (reached - q).norm());
            }
        }
    }

    /// The whole chain under one model: the normal batting velocity for a valid root, put into
    /// a joint velocity with n̂ᵀJθ̇ = v_bn, through `arm_impact`, sends the object through the
    /// target to 1e-9 m.
    #[test]
    fn required_batting_velocity_reaches_the_target_through_the_arm_impact(
        t1 in -0.4..1.2f64, t2 in 1.0..3.0f64, af in 0.05..0.95f64,
        depth in 0.01..0.07f64, side in -0.04..0.04f64,
        vx in -5.0..-1.0f64, vy in -4.0..2.0f64, spin in -20.0..20.0f64,
        dx in 1.0..3.0f64, dy in -1.0..1.5f64, w1 in -0.85..0.85f64, e in 0.0..=1.0f64,
        paper in any::<bool>(),
    ) {
        let model = if paper { ImpactModel::Paper } else { ImpactModel::Rigid };
        let arm = ArmParams::default();
        let theta = [t1, t2];
        let a = arm.l2 + arm.lb * af;
        let p = joint2(&arm, theta) + unit(theta[0] + theta[1]) * a;
        let n = arm.face_normal(theta);
        prop_assume!(n.x > 0.0);
        let object = ImpactObject {
            mass: 0.0175,
            inertia: 0.0000355,
            position: p + n * depth + perp(n) * side,
            velocity: Vec2::new(vx, vy),
            angular_velocity: spin,
        };
        let target = Vec2::new(dx, dy);
        let g = 9.8;
        let q = target - object.position;
        let w = body_mobility(object.mass, object.inertia, p - object.position) + arm_share(&arm, theta, p, model);
        let nwn = n.dot(&(w * n));
        let von = n.dot(&(object.velocity + perp(p - object.position) * spin));
        let j = jacobian(&arm, theta, p).transpose() * n;
        for root in task_roots(object.velocity, n, q, g).into_iter().filter(|r| r.is_valid()) {
            let vbn = normal_batting_velocity(von, root.speed_change, object.mass, nwn, e);
            // Independent inversion of eq. (9): c = (1 + e)(v_bn − v_on)/(m_o n̂ᵀWn̂).
            prop_assert!(((1.0 + e) * (vbn - von) / (object.mass * nwn) - root.speed_change).abs() <= 1e-9 * (1.0 + root.speed_change));
            let w2 = (vbn - j.x * w1) / j.y;
            let out = arm_impact(&arm, theta, [w1, w2], &object, p, n, e, model);
            prop_assert!((out.object_velocity - root.velocity_after).norm() <= 1e-9 * (1.0 + root.speed_change));
            let (t, miss) = miss_at_target_x(object.position, out.object_velocity, g, target)
                .expect("a valid root reaches the target's x in positive time");
            prop_assert!((t - root.flight_time).abs() <= 1e-9 * (1.0 + t));
            let tol = target_tolerance(t, out.object_velocity.norm(), g);
            prop_assert!(miss.abs() <= tol, "{model:?}: misses by {miss} m (t = {t} s)");
        }
    }
}
