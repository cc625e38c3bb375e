//! Reproduction tests named after the paper's figures (NOTES §1), and tests that pin what
//! does **not** reproduce, with the reason, so that neither can change silently.
//!
//! Tolerances follow the paper's printed precision: "3 dp" means within half a unit of the
//! third decimal (5e-4), "4 digits" within half a unit of the fourth significant digit.

mod common;

use batting::arm::{ArmParams, EnergyModel};
use batting::impact::{arm_impact, arm_mobility, ImpactModel, ImpactObject};
use batting::math::Vec2;
use batting::motion::{max_displacement, SwingProblem, VelocityLine};
use batting::planner::{Candidate, HitTime, PlanOutcome};
use batting::scenario::Scenario;
use batting::task::{discriminant, printed_discriminant, task_roots};
use common::*;
use rand::{RngExt, SeedableRng};

/// Half a unit of the third decimal: agreement "to 3 dp".
const DP3: f64 = 5e-4;

fn ellipse() -> Scenario {
    Scenario::builtin("paper-ellipse").unwrap()
}

/// paper-ellipse at the Fig. 6 hit time under a model and its fitted target (NOTES §1.4).
fn fig6(model: ImpactModel, energy: EnergyModel, target: (f64, f64)) -> Scenario {
    let mut s = ellipse();
    s.problem.settings.hit_time = Some(0.39);
    s.problem.settings.impact_model = model;
    s.problem.settings.energy_model = energy;
    s.problem.target = Vec2::new(target.0, target.1);
    s
}

fn plan_of(s: &Scenario) -> Box<batting::planner::Plan> {
    match s.plan() {
        PlanOutcome::Planned(p) => p,
        PlanOutcome::Infeasible(i) => panic!("no plan: {}", i.summary),
    }
}

/// The Fig. 7 polygon at t = 0.45 (NOTES §1.3): centre of mass (0.5500, 0.58275), contact at
/// vertex (0.03, −0.04) placed relative to the centroid, the printed normal (0.992, 0.127).
fn fig7_case() -> (ArmParams, ImpactObject, Vec2, Vec2) {
    let com = Vec2::new(0.5500, 0.58275);
    let centroid = Vec2::new(-0.002805, 0.024715);
    let p = com + rot(4.5, Vec2::new(0.03, -0.04) - centroid);
    let object = ImpactObject {
        mass: 0.0175,
        inertia: 0.0000267,
        position: com,
        velocity: Vec2::new(-3.0, -2.91),
        angular_velocity: 10.0,
    };
    (
        ArmParams::default(),
        object,
        p,
        Vec2::new(0.992, 0.127).normalize(),
    )
}

const FIG7_THETA: [f64; 2] = [0.219, 1.479];
const FIG7_THETA_DOT: [f64; 2] = [0.525, -4.884];

// ---------------------------------------------------------------------------------------
// Fig. 5

/// NOTES §1.1: the ellipse at t = 0.29 and 0.39 with g = 9.8 (rotation = spin · t).
#[test]
fn fig5_ellipse_positions() {
    let s = ellipse();
    for (t, x, y, rotation) in [(0.29, 0.688, 0.636, 2.9), (0.39, 0.408, 0.423, 3.9)] {
        let o = s.throw.after(t - s.throw_time, s.problem.gravity);
        assert!(
            (o.position.x - x).abs() < DP3 && (o.position.y - y).abs() < DP3,
            "t = {t}: {:?}",
            o.position
        );
        assert!((o.angle - rotation).abs() < 1e-12);
        // Independently: (1.5, 0.7) + (−2.8, 1.2)t − (0, 4.9t²).
        let own = Vec2::new(1.5 - 2.8 * t, 0.7 + 1.2 * t - 4.9 * t * t);
        assert!((o.position - own).norm() < 1e-12);
    }
    // With g = 9.81 the t = 0.39 position would round to 0.422 (NOTES §0: g = 9.8).
    let o = s.throw.after(0.39, 9.81);
    assert!((o.position.y - 0.422).abs() < DP3);
}

/// Does not reproduce: the Fig. 5 caption puts the ellipse at (0.433, 0.881) at t = 0.45; the
/// throw gives (0.2400, 0.2477), 0.61 m away, and the caption's own crosses fit the computed
/// position (NOTES §1.1). The rotation 4.5 does reproduce.
#[test]
fn fig5_caption_position_at_0_45_does_not_reproduce() {
    let s = ellipse();
    let o = s.throw.after(0.45, s.problem.gravity);
    assert!(
        (o.position - Vec2::new(0.2400, 0.2477)).norm() < 1e-4,
        "{:?}",
        o.position
    );
    assert!((o.angle - 4.5).abs() < 1e-12);
    let caption = Vec2::new(0.433, 0.881);
    let gap = (o.position - caption).norm();
    assert!(
        (gap - 0.662).abs() < 0.01 && gap > 0.6,
        "caption off by {gap} m"
    );
}

/// Does not reproduce: the range of θ₁ of feasible poses at t = 0.39 is printed as
/// (−0.429, 2.301); with Θ₂ = [−0.9, 3.1] it is [−0.384, 0.153], with the mirrored Θ₂ it is
/// [1.460, 1.996], and the task conditions remove nothing (NOTES §1.1).
#[test]
fn fig5_feasible_pose_range_at_0_39_does_not_reproduce() {
    for (mirrored, lo, hi) in [(false, -0.384, 0.153), (true, 1.460, 1.996)] {
        let s = ellipse();
        let mut arm = s.problem.arm.clone();
        if mirrored {
            arm.theta2_range = [-3.1, 0.9];
        }
        let o = s.throw.after(0.39, s.problem.gravity);
        let patch = &s.problem.object.shape.as_shape().patches()[0];
        let (mut pose_lo, mut pose_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut removed_by_task = 0;
        for k in 0..40_000 {
            let b = patch.eval(std::f64::consts::TAU * k as f64 / 40_000.0);
            let p = o.position + rot(o.angle, b.point);
            let n = rot(o.angle, b.normal);
            if n.x <= 0.0 {
                continue;
            }
            for branch in 0..2 {
                if let Ok(sol) = arm.inverse_kinematics(p, n, branch) {
                    pose_lo = pose_lo.min(sol.theta[0]);
                    pose_hi = pose_hi.max(sol.theta[0]);
                    let ok = task_roots(o.velocity, n, s.problem.target - o.position, 9.8)
                        .iter()
                        .any(|r| r.is_valid());
                    removed_by_task += usize::from(!ok);
                }
            }
        }
        assert!(
            (pose_lo - lo).abs() < 1e-3 && (pose_hi - hi).abs() < 1e-3,
            "mirrored {mirrored}: ({pose_lo}, {pose_hi})"
        );
        assert_eq!(removed_by_task, 0);
        assert!((pose_lo - -0.429).abs() > 0.04 || (pose_hi - 2.301).abs() > 0.3);
    }
}

// ---------------------------------------------------------------------------------------
// Fig. 6

/// NOTES §1.4: the optimum at hit time 0.39 is (−0.286, 2.182, −0.85, −2.868). Under `rigid`
/// with d = (2, −0.2) the planner gives θ̇₂ = −2.875 (NOTES), under the printed model and
/// energy with d = (2, −0.1) it gives −2.867; both fit the printed −2.868 to < 0.01. The
/// optimum is a corner: θ̇₁ at its Ω₁ bound, where the (31) constraint closes the interval.
#[test]
fn fig6_optimum_at_hit_time_0_39() {
    for (model, energy, target, theta2_dot) in [
        (
            ImpactModel::Rigid,
            EnergyModel::Physical,
            (2.0, -0.2),
            -2.875,
        ),
        (ImpactModel::Paper, EnergyModel::Paper, (2.0, -0.1), -2.867),
    ] {
        let s = fig6(model, energy, target);
        let p = plan_of(&s);
        assert_eq!(p.hit_time, 0.39);
        assert!(
            (p.theta[0] - -0.286).abs() < DP3 && (p.theta[1] - 2.182).abs() < DP3,
            "{model:?}: θ = {:?}",
            p.theta
        );
        assert!(
            (p.theta_dot[0] - -0.85).abs() < DP3,
            "{model:?}: θ̇ = {:?}",
            p.theta_dot
        );
        assert!(
            (p.theta_dot[1] - theta2_dot).abs() < 2.5e-3,
            "{model:?}: θ̇₂ = {}",
            p.theta_dot[1]
        );
        assert!((p.theta_dot[1] - -2.868).abs() < 0.01);
        // The corner: |θ̇₁| = ω₁ and the feasible interval is a sliver there.
        assert!((p.theta_dot[0].abs() - 0.85).abs() < 1e-8);
        let iv = p
            .feasible_theta1_dot
            .iter()
            .find(|i| p.theta_dot[0] >= i.lo && p.theta_dot[0] <= i.hi)
            .unwrap();
        assert!(iv.hi - iv.lo < 1e-6, "interval at the optimum {iv:?}");
        // The plan reaches the target.
        assert!(p.miss_distance < 1e-9);
    }
}

/// NOTES §1.4: after the velocity constraints the feasible θ₁ range at 0.39 is
/// (−0.286, −0.154) for every impact model once d is fitted; the left end is
/// θ̇₁min(τ − |θ̇₁min|/(2δ₁)) = −0.28634 (so τ_p ≈ 0).
#[test]
fn fig6_feasible_theta1_range() {
    assert!((max_displacement(0.39, 0.85, 8.0) - 0.28634).abs() < 1e-5);
    for (model, target) in [
        (ImpactModel::Rigid, (2.0, -0.2)),
        (ImpactModel::Paper, (2.0, -0.1)),
    ] {
        let s = fig6(model, EnergyModel::Physical, target);
        let ctx = HitTime::new(&s.problem, &s.throw, s.throw_time, 0.39);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..40_000 {
            let (_, cs) = ctx.evaluate(0, std::f64::consts::TAU * k as f64 / 40_000.0);
            for c in cs.iter().filter(|c| c.optimum.is_some()) {
                lo = lo.min(c.pose.theta[0]);
                hi = hi.max(c.pose.theta[0]);
            }
        }
        assert!(
            (lo - -0.286).abs() < DP3 && lo >= -0.28634 - 1e-6,
            "{model:?}: left end {lo}"
        );
        assert!(hi > -0.1550 && hi < -0.1530, "{model:?}: right end {hi}");
        assert!((hi - -0.154).abs() < 1.5e-3);
    }
}

/// The candidate at hit time 0.39 whose pose has θ₁ = `theta1` (branch α − β, θ₂ near
/// `theta2`): bisection on the contact parameter with the pose from IK alone, then the
/// library's candidate there (the larger valid task root).
fn fig6_candidate_at(s: &Scenario, theta1: f64, theta2: f64) -> Candidate {
    let ctx = HitTime::new(&s.problem, &s.throw, s.throw_time, 0.39);
    let patch = &s.problem.object.shape.as_shape().patches()[0];
    let pose = |sp: f64| {
        let (p, n) = ctx.contact(patch, sp);
        s.problem
            .arm
            .inverse_kinematics(p, n, 0)
            .ok()
            .filter(|q| (q.theta[1] - theta2).abs() < 0.05)
            .map(|q| q.theta[0] - theta1)
    };
    let n = 4000;
    for k in 1..n {
        let (s0, s1) = (
            std::f64::consts::TAU * (k - 1) as f64 / n as f64,
            std::f64::consts::TAU * k as f64 / n as f64,
        );
        let (Some(f0), Some(f1)) = (pose(s0), pose(s1)) else {
            continue;
        };
        if f0 * f1 > 0.0 {
            continue;
        }
        let (mut a, mut b) = (s0, s1);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if (pose(m).unwrap_or(f64::NAN) > 0.0) == (f0 > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
        return ctx
            .evaluate(0, 0.5 * (a + b))
            .1
            .into_iter()
            .filter(|c| c.branch == 0 && c.task.is_valid())
            .max_by_key(|c| c.root)
            .expect("a candidate at the bisected contact");
    }
    panic!("no contact with θ₁ = {theta1}");
}

/// NOTES §1.4: θ̇₂ predicted at the printed (θ₁, θ̇₁) of the optimal and the sub-optimal
/// state: paper W with d = (2, −0.1) gives −2.8670 / −2.4445, rigid with d = (2, −0.2)
/// −2.8742 / −2.4525, against the printed −2.868 / −2.450: the Fig. 6 data cannot tell the
/// impact models apart. The IK of the printed poses is consistent (θ₂ 2.1820 / 2.1373).
/// Computed at the contact whose pose has the printed θ₁ exactly.
#[test]
fn fig6_printed_states_predict_theta2_dot_under_both_models() {
    for (model, target, want) in [
        (ImpactModel::Paper, (2.0, -0.1), [-2.8670, -2.4445]),
        (ImpactModel::Rigid, (2.0, -0.2), [-2.8742, -2.4525]),
    ] {
        let s = fig6(model, EnergyModel::Physical, target);
        for (k, (theta1, theta2, theta1_dot, printed)) in [
            (-0.286, 2.182, -0.85, -2.868),
            (-0.184, 2.137, -0.588, -2.450),
        ]
        .into_iter()
        .enumerate()
        {
            let c = fig6_candidate_at(&s, theta1, theta2);
            assert!(
                (c.pose.theta[1] - [2.1820, 2.1373][k]).abs() < 2e-4,
                "θ₂ = {}",
                c.pose.theta[1]
            );
            let predicted = c.swing.line.theta2_dot(theta1_dot);
            // The sub-optimal printed pose has an IK gap of 8e-5 m (NOTES §1.4); at the exact
            // contact with its θ₁, θ̇₂ moves by up to 1.5e-3.
            let tol = [1e-3, 2e-3][k];
            assert!(
                (predicted - want[k]).abs() < tol,
                "{model:?} state {k}: θ̇₂ = {predicted}, NOTES {}",
                want[k]
            );
            assert!((predicted - printed).abs() < 0.01);
        }
    }
}

/// Does not reproduce: the printed energies −3.602 (optimal) and −1.817 (sub-optimal) follow
/// from the printed states under no tested formula (NOTES §1.4, §2 item 18). Ours: physical
/// −3.9528 / −1.62 (joint reading), printed Sec. III-E form −4.2652 / −1.7973; the potential
/// alone is −4.679 / −2.095.
#[test]
fn fig6_energies_do_not_reproduce() {
    let arm = ArmParams::default();
    let states = [
        ([-0.286, 2.182], [-0.85, -2.868], -3.602),
        ([-0.184, 2.137], [-0.588, -2.450], -1.817),
    ];
    let physical = [-3.9528, -1.6165];
    let paper = [-4.2652, -1.7973];
    let potential = [-4.679, -2.095];
    for (k, (theta, theta_dot, printed)) in states.into_iter().enumerate() {
        let ep = arm.energy(theta, theta_dot, 9.8, EnergyModel::Physical);
        let eq = arm.energy(theta, theta_dot, 9.8, EnergyModel::Paper);
        assert!((ep - energy(&arm, theta, theta_dot, 9.8, EnergyModel::Physical)).abs() < 1e-12);
        assert!((eq - energy(&arm, theta, theta_dot, 9.8, EnergyModel::Paper)).abs() < 1e-12);
        assert!((ep - physical[k]).abs() < 2e-3, "state {k}: physical {ep}");
        assert!((eq - paper[k]).abs() < 1e-3, "state {k}: printed form {eq}");
        assert!((arm.potential_energy(theta, 9.8) - potential[k]).abs() < 1e-3);
        for e in [ep, eq] {
            assert!(
                (e - printed).abs() > 0.015,
                "state {k}: {e} would reproduce {printed}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Fig. 7

/// NOTES §1.3: the rigid arm with e = 0.8, σ₂ and σ_b about J₂, reproduces the reported
/// V⁺ = (5.493, −1.821) to 4 digits: (5.493, −1.823), where V⁺_y is off by the rounding of the
/// printed normal (V⁺ − V⁻ ∥ n̂). The arm's share of n̂ᵀWn̂ is 1.8024, and the e that fits V⁺_x
/// is 0.8001. "52.455" is Δω = 52.56 (ω⁺ = 62.56).
#[test]
fn fig7_polygon_post_impact_velocity_rigid_e08() {
    let (arm, object, p, n) = fig7_case();
    let out = arm_impact(
        &arm,
        FIG7_THETA,
        FIG7_THETA_DOT,
        &object,
        p,
        n,
        0.8,
        ImpactModel::Rigid,
    );
    let v = out.object_velocity;
    assert!((v.x - 5.493).abs() < 5e-4, "V⁺ = {v:?}");
    assert!((v.y - -1.823).abs() < 5e-4, "V⁺ = {v:?}");
    assert!((v.y - -1.821).abs() < 2.5e-3);
    let share = arm_mobility(&arm, FIG7_THETA, p, ImpactModel::Rigid);
    assert!((n.dot(&(share * n)) - 1.8024).abs() < 1e-4);
    // e that fits the reported V⁺_x: V⁺ is linear in (1 + e).
    let per_unit = (v.x - object.velocity.x) / 1.8;
    let e_fit = (5.493 - object.velocity.x) / per_unit - 1.0;
    assert!((e_fit - 0.8001).abs() < 5e-4, "e fit {e_fit}");
    let dw = out.object_angular_velocity - object.angular_velocity;
    assert!((dw - 52.56).abs() < 0.01 && (out.object_angular_velocity - 62.56).abs() < 0.01);
    assert!(
        (dw - 52.455).abs() < 0.34,
        "52.455 lies in the Δω span [52.33, 52.79]"
    );
}

/// Does not reproduce, by design: the printed Sec. III-C arm matrix gives V⁺ = (5.687, −1.798)
/// (the e that would fit is 0.760), its arm share of n̂ᵀWn̂ is 0.4101, and it is asymmetric
/// (NOTES §1.3, §2 item 8).
#[test]
fn fig7_polygon_paper_model_misses() {
    let (arm, object, p, n) = fig7_case();
    let out = arm_impact(
        &arm,
        FIG7_THETA,
        FIG7_THETA_DOT,
        &object,
        p,
        n,
        0.8,
        ImpactModel::Paper,
    );
    let v = out.object_velocity;
    assert!(
        (v.x - 5.687).abs() < 1e-3 && (v.y - -1.798).abs() < 1e-3,
        "V⁺ = {v:?}"
    );
    assert!((v.x - 5.493).abs() > 0.15);
    let share = arm_mobility(&arm, FIG7_THETA, p, ImpactModel::Paper);
    assert!((n.dot(&(share * n)) - 0.4101).abs() < 1e-3);
    assert!((share[(0, 1)] - share[(1, 0)]).abs() > 0.5);
    let per_unit = (v.x - object.velocity.x) / 1.8;
    let e_fit = (5.493 - object.velocity.x) / per_unit - 1.0;
    assert!((e_fit - 0.760).abs() < 1e-3, "e fit {e_fit}");
}

/// NOTES §1.3: the printed contact (0.479, 0.564) is vertex (0.03, −0.04) placed about the
/// centroid, so the printed object position is the centre of mass, not the vertex frame's
/// origin; the footnote polygon is non-convex; the printed arm pose's face normal is
/// (0.9919, 0.1269).
#[test]
fn fig7_printed_position_is_the_centre_of_mass() {
    let (arm, _, p, _) = fig7_case();
    assert!((p - Vec2::new(0.4798, 0.5643)).norm() < 1e-4, "{p:?}");
    let other = Vec2::new(0.55, 0.58275) + rot(4.5, Vec2::new(0.03, -0.04));
    assert!((other - Vec2::new(0.5046, 0.5619)).norm() < 1e-4);
    assert!((other - Vec2::new(0.479, 0.564)).norm() > 0.02);
    let s = Scenario::builtin("paper-polygon").unwrap();
    let batting::shapes::ObjectShape::Polygon(poly) = &s.problem.object.shape else {
        panic!("paper-polygon is a polygon");
    };
    assert_eq!(poly.hull.len(), 5, "one reflex vertex");
    assert!((poly.centroid_in_input_frame - Vec2::new(-0.002805, 0.024715)).norm() < 1e-6);
    assert!((s.problem.object.inertia - 0.0000267).abs() < 1e-12);
    assert!((0.0175 * batting::shapes::Shape::unit_inertia(poly) - 2.6719e-5).abs() < 1e-8);
    assert!((arm.face_normal(FIG7_THETA) - Vec2::new(0.9919, 0.1269)).norm() < 1e-4);
}

/// Does not reproduce: the reported V⁺ = (5.493, −1.821) from (0.5500, 0.58275) reaches
/// x = 1.5 at t = 0.6229 ("0.623" ✓) but 2.1 cm above d = (1.5, 0.1). The exact solution of
/// (12) for d is c = 8.4086, V⁺ = (5.341, −1.842), arrival after 0.6279 s; the other root,
/// c = 1.643, passes (13) and (14) but reaches d at t = −0.69 (NOTES §1.3, §2 item 4).
#[test]
fn fig7_reported_flight_misses_the_target() {
    let o = Vec2::new(0.55, 0.58275);
    let d = Vec2::new(1.5, 0.1);
    let (t, dy) = miss_at_target_x(o, Vec2::new(5.493, -1.821), 9.8, d).unwrap();
    assert!(
        (0.45 + t - 0.6229).abs() < 1e-4 && (dy - 0.0212).abs() < 5e-4,
        "t {t}, above by {dy}"
    );
    let n = Vec2::new(0.992, 0.127).normalize();
    let roots = task_roots(Vec2::new(-3.0, -2.91), n, d - o, 9.8);
    assert_eq!(roots.len(), 2);
    let valid: Vec<_> = roots.iter().filter(|r| r.is_valid()).collect();
    assert_eq!(valid.len(), 1);
    let r = valid[0];
    assert!((r.speed_change - 8.4086).abs() < 1e-3);
    assert!((r.velocity_after - Vec2::new(5.341, -1.842)).norm() < 1e-3);
    assert!((0.45 + r.flight_time - 0.6279).abs() < 1e-4);
    let spurious = roots.iter().find(|r| !r.is_valid()).unwrap();
    assert!((spurious.speed_change - 1.643).abs() < 1e-3 && spurious.speed_change > 0.0);
    assert!((spurious.flight_time - -0.69).abs() < 0.01);
    assert!(discriminant(Vec2::new(-3.0, -2.91), n, d - o, 9.8) >= 0.0);
}

// ---------------------------------------------------------------------------------------
// Sec. V

/// A swing problem whose line passes through the printed state (any slope will do for the
/// timing, which depends on the state only).
fn printed_swing(theta: [f64; 2], theta_dot: [f64; 2], available: f64) -> SwingProblem {
    let line = VelocityLine {
        lambda1: theta_dot[1],
        lambda2: 0.0,
    };
    SwingProblem::new(&ArmParams::default(), theta, line, available)
}

/// NOTES §1.5: the hexagon state (−0.052, 2.163, −0.352, −4.769) with τ_max = 0.3,
/// τ_p = 5.2 ms and the initial pose (0, 3): (31) gives LHS 0.13505, RHS 0.29415, so
/// τ₁ = 0.2146 → "0.215" and τ₂ = 0.1590 → "0.159" (NOTES: 0.1594), with
/// τ = 0.2550 ≤ τ_max − τ_p.
#[test]
fn hexagon_experiment_timings() {
    let (theta, theta_dot) = ([-0.052, 2.163], [-0.352, -4.769]);
    let t = printed_swing(theta, theta_dot, 0.3 - 0.0052)
        .timing(theta_dot[0])
        .expect("feasible");
    assert!((t.tau1_bounds[0] - 0.13505).abs() < 1e-5 && (t.tau1_bounds[1] - 0.29415).abs() < 1e-5);
    assert!((t.tau1 - 0.215).abs() < DP3, "τ₁ = {}", t.tau1);
    assert!((t.tau2 - 0.159).abs() < DP3, "τ₂ = {}", t.tau2);
    // τ = T₁ + τ₁/2 = 0.2550 (NOTES rounds τ₁ to 0.215 first: 0.2552).
    assert!(
        (t.tau - 0.2552).abs() < 3e-4 && t.tau <= 0.3 - 0.0052,
        "τ = {}",
        t.tau
    );
    // Independently from the raw constraints.
    let sw = Swing {
        delta: [-0.052, 2.163 - 3.0],
        lambda: [theta_dot[1], 0.0],
        available: 0.2948,
        omega: [0.85, 5.0],
        delta_max: [8.0, 60.0],
    };
    let (lo, hi) = sw.tau1_window(theta_dot[0]);
    assert!((0.5 * (lo + hi) - t.tau1).abs() < 1e-12);
    // With τ_p = 0 τ₁ would be 0.2152 (NOTES §1.5).
    let t0 = printed_swing(theta, theta_dot, 0.3)
        .timing(theta_dot[0])
        .unwrap();
    assert!((t0.tau1 - 0.2152).abs() < 1e-4);
}

/// NOTES §2 item 13: Algorithm 1 line 14 prints θ̈_k ← Δθ_k/τ_k; it must be θ̇_k/τ_k. For the
/// hexagon the printed form gives (−0.24, −5.26), the corrected (−1.64, −30.0); only the
/// corrected one reaches θ̇ at the end of the acceleration phase.
#[test]
fn algorithm1_line14_acceleration_is_velocity_over_tau() {
    let (theta, theta_dot) = ([-0.052, 2.163], [-0.352, -4.769]);
    let t = printed_swing(theta, theta_dot, 0.3 - 0.0052)
        .timing(theta_dot[0])
        .unwrap();
    assert!(
        (t.accelerations[0] - -1.64).abs() < 0.01 && (t.accelerations[1] - -30.0).abs() < 0.05,
        "{:?}",
        t.accelerations
    );
    let printed = [(theta[0] - 0.0) / t.tau1, (theta[1] - 3.0) / t.tau2];
    assert!(
        (printed[0] - -0.24).abs() < 0.01 && (printed[1] - -5.26).abs() < 0.01,
        "{printed:?}"
    );
    assert!((printed[1] * t.tau2 - theta_dot[1]).abs() > 1.0);
}

/// NOTES §1.5: the ping-pong state (0.038, 2.262, 0.086, −3.276) with τ_max = 0.45 is
/// infeasible at its printed precision (LHS 0.01075 > RHS 0.00588): T₁ = 0.038/0.086 is
/// ill-conditioned; the paper's τ₁ = 0.011, τ₂ = 0.439 are consistent within rounding only.
#[test]
fn pingpong_printed_state_is_infeasible_at_printed_precision() {
    let sw = printed_swing([0.038, 2.262], [0.086, -3.276], 0.45 - 0.0052);
    assert!(sw.timing(0.086).is_none());
    let own = Swing {
        delta: [0.038, 2.262 - 3.0],
        lambda: [-3.276, 0.0],
        available: 0.45 - 0.0052,
        omega: [0.85, 5.0],
        delta_max: [8.0, 60.0],
    };
    let (lo, hi) = own.tau1_window(0.086);
    assert!(
        (lo - 0.01075).abs() < 1e-4 && (hi - 0.00588).abs() < 2e-4,
        "({lo}, {hi})"
    );
    assert!(lo > hi);
}

// ---------------------------------------------------------------------------------------
// Printed equations that do not hold

/// NOTES §2 item 3: the printed (13) has the wrong sign (q × n̂ where n̂ × q is meant). The
/// NOTES counterexample, and on random cases: the corrected discriminant decides exactly when
/// the task equation has a real root, the printed one disagrees with it in sign often
/// (65 % in NOTES' sample, over half here).
#[test]
fn printed_eq13_has_the_wrong_sign() {
    let (v, n, q) = (
        Vec2::new(-3.0, -1.0),
        Vec2::new(0.8, 0.6),
        Vec2::new(1.0, 1.0),
    );
    assert!((discriminant(v, n, q, 9.8) - -2.136).abs() < 1e-3);
    assert!((printed_discriminant(v, n, q, 9.8) - 11.816).abs() < 1e-3);
    assert!(task_roots(v, n, q, 9.8).is_empty());
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(13);
    let (mut disagree, total) = (0, 20_000);
    for _ in 0..total {
        let v = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        let n = unit(rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
        let q = Vec2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let d = discriminant(v, n, q, 9.8);
        assert_eq!(
            d >= 0.0,
            !task_roots(v, n, q, 9.8).is_empty(),
            "v {v:?} n {n:?} q {q:?}"
        );
        disagree += usize::from((d >= 0.0) != (printed_discriminant(v, n, q, 9.8) >= 0.0));
    }
    let fraction = disagree as f64 / total as f64;
    assert!(
        fraction > 0.5 && fraction < 0.6,
        "printed (13) disagrees in {fraction}"
    );
}

/// NOTES §1.5, §2 item 12: the literal (26), θ̇_k θ_k > 0, fails for joint 2 in every example
/// (θ₂ > 0 with θ̇₂ < 0), while the corrected Δθ_k θ̇_k > 0 (from (0, 3)) holds.
#[test]
fn literal_26_fails_for_joint_2_in_every_example() {
    let examples = [
        ("Fig. 6 optimal", [-0.286, 2.182], [-0.85, -2.868]),
        ("Fig. 6 sub-optimal", [-0.184, 2.137], [-0.588, -2.450]),
        ("Fig. 7", [0.219, 1.479], [0.525, -4.884]),
        ("ping-pong", [0.038, 2.262], [0.086, -3.276]),
        ("hexagon", [-0.052, 2.163], [-0.352, -4.769]),
    ];
    for (what, theta, theta_dot) in examples {
        assert!(
            theta[1] * theta_dot[1] < 0.0,
            "{what}: literal (26) would hold for joint 2"
        );
        assert!(theta[0] * theta_dot[0] > 0.0, "{what}: joint 1");
        for k in 0..2 {
            let delta = theta[k] - [0.0, 3.0][k];
            assert!(
                delta * theta_dot[k] > 0.0,
                "{what}: corrected (26′) fails for joint {}",
                k + 1
            );
        }
    }
}

/// NOTES §2 item 5: the printed (21), θ₂ = π ± atan2(n̂ᵀl̂₁, n̂ × l̂₁), gives ±1.6625 for the
/// polygon pose; the corrected θ₂ = atan2(n̂ᵀl̂₁, n̂ × l̂₁) gives 1.4791 (printed 1.479).
#[test]
fn printed_eq21_gives_the_wrong_theta2() {
    let arm = ArmParams::default();
    let n = arm.face_normal(FIG7_THETA);
    let l1 = unit(FIG7_THETA[0]);
    let base = n.dot(&l1).atan2(cross(n, l1));
    let printed =
        [std::f64::consts::PI + base, std::f64::consts::PI - base].map(batting::math::wrap_angle);
    for p in printed {
        assert!((p.abs() - 1.6625).abs() < 1e-3, "printed (21): {p}");
    }
    assert!((base - 1.479).abs() < DP3, "corrected (21): {base}");
}

/// NOTES §2 item 7: the printed (25) is missing 1/a: for the polygon state it gives
/// θ̇₂ = −2.190 where the state has −4.884; the corrected form gives −4.8841.
#[test]
fn printed_eq25_is_missing_one_over_a() {
    let arm = ArmParams::default();
    let (theta, theta_dot) = (FIG7_THETA, FIG7_THETA_DOT);
    let a = 0.4485;
    let vbn = -(arm.l1 * theta[1].cos() + a) * theta_dot[0] - a * theta_dot[1];
    let printed = -vbn - (arm.l1 * theta[1].cos() + a) * theta_dot[0];
    let corrected = -(vbn + (arm.l1 * theta[1].cos() + a) * theta_dot[0]) / a;
    assert!((printed - -2.190).abs() < 1e-3, "{printed}");
    assert!((corrected - -4.884).abs() < 1e-9);
    // The library's velocity line (from v_bn = n̂ᵀJθ̇) is the corrected form.
    let p = joint2(&arm, theta) + unit(theta[0] + theta[1]) * a;
    let j = jacobian(&arm, theta, p).transpose() * arm.face_normal(theta);
    let line = VelocityLine::from_normal_jacobian([j.x, j.y], vbn).unwrap();
    assert!((line.theta2_dot(theta_dot[0]) - corrected).abs() < 1e-9);
}
