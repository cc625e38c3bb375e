//! An independent cross-check of the frictionless impact (paper Sec. II, III-C; NOTES §2
//! item 8) against the rapier2d-f64 0.36.1 physics engine, set up as
//! `shared/notes/crates.md` ("Rapier as a cross-check") prescribes:
//! * contact recycling off, dt = 1/4000 s, gravity zero;
//! * the arm as a multibody (fixed base, two revolute joints) whose joint coordinates are set
//!   with `apply_displacements` after a first `forward_kinematics`, with zero joint damping,
//!   no motors, no limits;
//! * restitution e and friction 0 on both colliders with the combine rules Max (restitution)
//!   and Min (friction); colliders of zero density, exact masses through
//!   `additional_mass_properties(MassProperties::new(com, m, I_com))`;
//! * velocities read after the first step (in which the contact is new and bounces), with the
//!   arm's free motion over that step (Coriolis) taken from a run without the object; then a
//!   few more steps to check that no second contact follows.
//!
//! Rapier applies Newton's restitution once per new contact; without friction that is the same
//! impulse as the energetic law, so `impact::arm_impact` under `rigid` must agree with it,
//! while the printed Sec. III-C matrix (`paper`) must not.

use batting::arm::ArmParams;
use batting::impact::{
    arm_impact, free_bat_impact, FreeBat, ImpactModel, ImpactObject, ImpactOutcome,
};
use batting::math::Vec2;
use batting::scenario::Scenario;
use batting::shapes::ObjectShape;
use rapier2d_f64::prelude::*;

/// Relative agreement demanded between rapier and the rigid model: crates.md measured
/// 3e-4 - 5e-4 for this setup; the brief asks for about 1e-3.
const AGREEMENT: f64 = 2e-3;

/// The integration step (s), crates.md.
const DT: f64 = 1.0 / 4000.0;

/// Steps after the impact over which no second contact may occur (5 ms).
const AFTER_STEPS: usize = 20;

fn v(x: Vec2) -> Vector {
    Vector::new(x.x, x.y)
}

fn back(x: Vector) -> Vec2 {
    Vec2::new(x.x, x.y)
}

/// The object as rapier sees it: its collider shape in the body frame (origin at the centre
/// of mass).
enum Body {
    Ball(f64),
    Convex(Vec<Vec2>),
}

struct Incoming {
    body: Body,
    object: ImpactObject,
    angle: f64,
}

fn world() -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters.dt = DT;
    w.integration_parameters.contact_recycling = false;
    w
}

fn collider(shape: ColliderBuilder, e: f64) -> ColliderBuilder {
    shape
        .density(0.0)
        .friction(0.0)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(e)
        .restitution_combine_rule(CoefficientCombineRule::Max)
}

fn insert_object(w: &mut PhysicsWorld, inc: &Incoming, e: f64) -> RigidBodyHandle {
    let o = &inc.object;
    let rb = RigidBodyBuilder::dynamic()
        .translation(v(o.position))
        .rotation(inc.angle)
        .linvel(v(o.velocity))
        .angvel(o.angular_velocity)
        .linear_damping(0.0)
        .angular_damping(0.0)
        .can_sleep(false)
        .additional_mass_properties(MassProperties::new(Vector::ZERO, o.mass, o.inertia));
    let shape = match &inc.body {
        Body::Ball(r) => ColliderBuilder::ball(*r),
        Body::Convex(pts) => {
            ColliderBuilder::convex_hull(&pts.iter().map(|p| v(*p)).collect::<Vec<_>>())
                .expect("convex")
        }
    };
    let h = w.insert_body(rb);
    w.insert_collider(collider(shape, e), Some(h));
    h
}

/// Half-thickness of the bat collider (m); its striking face is the link-2 line itself.
const BAT_HALF_THICKNESS: f64 = 0.005;

struct Arm {
    joint2: MultibodyJointHandle,
}

/// The two-link arm as a rapier multibody: link 1 with its mass at J₁ and inertia σ₁ about J₁
/// (Table I's joint reading); link 2 and the bat welded into one body with mass m₂ + m_b,
/// centre of mass (m₂d₂ + m_b d_b)/(m₂ + m_b) along l̂₂ and inertia about it
/// σ₂ + σ_b − (m₂d₂ + m_b d_b)²/(m₂ + m_b) (σ₂, σ_b about J₂). The bat is a box whose face
/// `l̂₂ᵀ(x − J₂) ∈ [l₂, l₂ + l_b]` on the link-2 line faces `face · l̂₂⊥`.
fn insert_arm(
    w: &mut PhysicsWorld,
    arm: &ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    e: f64,
) -> Arm {
    let base = w.insert_body(RigidBodyBuilder::fixed());
    let link1 = w.insert_body(
        RigidBodyBuilder::dynamic()
            .rotation(theta[0])
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(Vector::ZERO, arm.m1, arm.sigma1)),
    );
    let m = arm.m2 + arm.mb;
    let d = arm.m2 * arm.d2 + arm.mb * arm.db;
    let s = arm.sigma2 + arm.sigmab;
    let j2 = Vec2::new(theta[0].cos(), theta[0].sin()) * arm.l1;
    let link2 = w.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(v(j2))
            .rotation(theta[0] + theta[1])
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::new(d / m, 0.0),
                m,
                s - d * d / m,
            )),
    );
    // The striking face is the body's local y = 0; the box lies on the far side from `n`.
    let side = -arm.face().sign();
    let bat = ColliderBuilder::cuboid(0.5 * arm.lb, BAT_HALF_THICKNESS).translation(Vector::new(
        arm.l2 + 0.5 * arm.lb,
        side * BAT_HALF_THICKNESS,
    ));
    w.insert_collider(collider(bat, e), Some(link2));
    let j1 = RevoluteJointBuilder::new()
        .local_anchor1(Vector::ZERO)
        .local_anchor2(Vector::ZERO)
        .contacts_enabled(false);
    let j2b = RevoluteJointBuilder::new()
        .local_anchor1(Vector::new(arm.l1, 0.0))
        .local_anchor2(Vector::ZERO)
        .contacts_enabled(false);
    w.insert_multibody_joint(base, link1, j1).expect("joint 1");
    let joint2 = w
        .insert_multibody_joint(link1, link2, j2b)
        .expect("joint 2");
    let (mb, _) = w.multibody_joints.get_mut(joint2).expect("multibody");
    mb.forward_kinematics(&w.bodies, true);
    assert_eq!(mb.ndofs(), 2, "fixed base: two joint coordinates");
    mb.apply_displacements(&[theta[0], theta[1]]);
    mb.forward_kinematics(&w.bodies, true);
    mb.update_rigid_bodies(&mut w.bodies, true);
    mb.damping_mut().fill(0.0);
    mb.generalized_velocity_mut().copy_from_slice(&theta_dot);
    // The pose took: J₂ and link 2's direction.
    let rb = &w.bodies[link2];
    assert!(
        (back(rb.translation()) - j2).norm() < 1e-12,
        "J₂ at {:?}",
        rb.translation()
    );
    let ang = rb.rotation().angle();
    assert!(
        ((ang - theta[0] - theta[1]).sin()).abs() < 1e-12
            && (ang - theta[0] - theta[1]).cos() > 0.0
    );
    Arm { joint2 }
}

fn joint_velocities(w: &PhysicsWorld, arm: &Arm) -> [f64; 2] {
    let (mb, _) = w.multibody_joints.get(arm.joint2).expect("multibody");
    let g = mb.generalized_velocity();
    [g[0], g[1]]
}

/// Rapier's post-impact velocities: object (V, ω) and arm θ̇, the arm's free motion over the
/// impact step removed.
struct RapierOutcome {
    object_velocity: Vec2,
    object_angular_velocity: f64,
    theta_dot: [f64; 2],
}

fn rapier_arm_impact(
    arm: &ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    inc: &Incoming,
    e: f64,
) -> RapierOutcome {
    // Reference: the arm alone for one step.
    let mut free = world();
    let free_arm = insert_arm(&mut free, arm, theta, theta_dot, e);
    free.step();
    let drift = joint_velocities(&free, &free_arm);
    let drift = [drift[0] - theta_dot[0], drift[1] - theta_dot[1]];
    assert!(
        drift[0].abs() < 0.05 && drift[1].abs() < 0.05,
        "free-motion drift {drift:?}"
    );
    // With the object.
    let mut w = world();
    let a = insert_arm(&mut w, arm, theta, theta_dot, e);
    let obj = insert_object(&mut w, inc, e);
    w.step();
    let rb = &w.bodies[obj];
    let out = RapierOutcome {
        object_velocity: back(rb.linvel()),
        object_angular_velocity: rb.angvel(),
        theta_dot: {
            let td = joint_velocities(&w, &a);
            [td[0] - drift[0], td[1] - drift[1]]
        },
    };
    assert!(
        (out.object_velocity - inc.object.velocity).norm() > 0.1,
        "no impact in the first step"
    );
    // No second contact: with zero gravity the object's velocity stays put afterwards.
    for _ in 0..AFTER_STEPS {
        w.step();
    }
    let rb = &w.bodies[obj];
    assert!(
        (back(rb.linvel()) - out.object_velocity).norm() < 1e-12,
        "a second contact followed"
    );
    out
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// Relative disagreement of rapier with a model outcome: the largest of the object velocity,
/// spin and joint velocity differences, each relative to the size of its change in the impact.
fn disagreement(r: &RapierOutcome, m: &ImpactOutcome, inc: &Incoming, theta_dot: [f64; 2]) -> f64 {
    let dv = (m.object_velocity - inc.object.velocity).norm();
    let mut worst = (r.object_velocity - m.object_velocity).norm() / dv;
    let dw = (m.object_angular_velocity - inc.object.angular_velocity).abs();
    if dw > 1e-9 {
        worst = worst.max(rel(
            r.object_angular_velocity,
            m.object_angular_velocity,
            dw,
        ));
    }
    let td = m.arm_theta_dot.expect("arm model");
    let dtd = ((td[0] - theta_dot[0]).powi(2) + (td[1] - theta_dot[1]).powi(2)).sqrt();
    for (got, want) in r.theta_dot.iter().zip(td) {
        worst = worst.max(rel(*got, want, dtd));
    }
    worst
}

/// The Fig. 7 polygon at t = 0.45: centre of mass (0.5500, 0.58275), angle 4.5, struck at
/// its hull vertex (0.03, −0.04) with the printed normal (0.992, 0.127) by the pose that puts
/// the bat exactly there (IK of the printed contact; NOTES §1.3 gives (0.2208, 1.4774)).
fn fig7() -> (ArmParams, [f64; 2], [f64; 2], Incoming, Vec2, Vec2) {
    let s = Scenario::builtin("paper-polygon").unwrap();
    let ObjectShape::Polygon(poly) = &s.problem.object.shape else {
        panic!("polygon")
    };
    let com = Vec2::new(0.55, 0.58275);
    let angle = 4.5;
    let vertex = Vec2::new(0.03, -0.04) - poly.centroid_in_input_frame;
    let p = com + batting::math::rotation(angle) * vertex;
    let n = Vec2::new(0.992, 0.127).normalize();
    let arm = ArmParams::default();
    let pose = arm
        .inverse_kinematics(p, n, 1)
        .expect("the printed contact is reachable");
    assert!((pose.theta[0] - 0.2208).abs() < 1e-3 && (pose.theta[1] - 1.4774).abs() < 1e-3);
    let inc = Incoming {
        body: Body::Convex(poly.hull.clone()),
        object: ImpactObject {
            mass: 0.0175,
            inertia: 0.0000267,
            position: com,
            velocity: Vec2::new(-3.0, -2.91),
            angular_velocity: 10.0,
        },
        angle,
    };
    (arm, pose.theta, [0.525, -4.884], inc, p, n)
}

/// A ping-pong ball struck by the paddle: the pose and velocities of the pingpong plan's
/// neighbourhood, the ball centre one radius along the face normal.
fn ball() -> (ArmParams, [f64; 2], [f64; 2], Incoming, Vec2, Vec2) {
    let arm = ArmParams::default();
    let theta = [-0.2607, 2.6255];
    let a = 0.3769;
    let l2h = Vec2::new((theta[0] + theta[1]).cos(), (theta[0] + theta[1]).sin());
    let p = arm.joint2(theta) + l2h * a;
    let n = arm.face_normal(theta);
    let r = 0.02;
    let inc = Incoming {
        body: Body::Ball(r),
        object: ImpactObject {
            mass: 0.0027,
            inertia: 7.2e-7,
            position: p + n * r,
            velocity: Vec2::new(-4.5, -3.731),
            angular_velocity: 0.0,
        },
        angle: 0.0,
    };
    (arm, theta, [-0.85, -2.08], inc, p, n)
}

fn check_arm_case(name: &str, case: (ArmParams, [f64; 2], [f64; 2], Incoming, Vec2, Vec2), e: f64) {
    let (arm, theta, theta_dot, inc, p, n) = case;
    let rigid = arm_impact(
        &arm,
        theta,
        theta_dot,
        &inc.object,
        p,
        n,
        e,
        ImpactModel::Rigid,
    );
    let paper = arm_impact(
        &arm,
        theta,
        theta_dot,
        &inc.object,
        p,
        n,
        e,
        ImpactModel::Paper,
    );
    let r = rapier_arm_impact(&arm, theta, theta_dot, &inc, e);
    let d_rigid = disagreement(&r, &rigid, &inc, theta_dot);
    let d_paper = disagreement(&r, &paper, &inc, theta_dot);
    eprintln!(
        "{name}: rapier V⁺ {:?} ω⁺ {:.4} θ̇⁺ {:?}; rigid V⁺ {:?} ω⁺ {:.4} θ̇⁺ {:?} (rel. {d_rigid:.2e}); paper V⁺ {:?} θ̇⁺ {:?} (rel. {d_paper:.2e})",
        r.object_velocity.as_slice(), r.object_angular_velocity, r.theta_dot,
        rigid.object_velocity.as_slice(), rigid.object_angular_velocity, rigid.arm_theta_dot.unwrap(),
        paper.object_velocity.as_slice(), paper.arm_theta_dot.unwrap()
    );
    assert!(
        d_rigid < AGREEMENT,
        "{name}: rapier and the rigid arm disagree by {d_rigid:.2e}"
    );
    assert!(
        d_paper > 10.0 * d_rigid && d_paper > 0.02,
        "{name}: the paper model should disagree more ({d_paper:.2e} vs {d_rigid:.2e})"
    );
}

#[test]
fn fig7_polygon_impact_matches_rapier_multibody_arm() {
    check_arm_case("Fig. 7 polygon", fig7(), 0.8);
}

#[test]
fn ball_impact_matches_rapier_multibody_arm() {
    check_arm_case("ping-pong ball", ball(), 0.777);
}

/// The free bat of eq. (4): two free rigid bodies, the paddle (m_b = 0.3433, σ_b = 0.0032
/// about its centre) moving and spinning into the polygon and into a ball.
#[test]
fn free_bat_impact_matches_rapier_two_bodies() {
    for (name, case, e) in [("polygon", fig7(), 0.8), ("ball", ball(), 0.777)] {
        let (arm, theta, _, inc, p, n) = case;
        // The paddle lies along link 2's direction with its face on p; its centre 0.05 m
        // along the face from p, half-thickness behind it.
        let l2h = Vec2::new((theta[0] + theta[1]).cos(), (theta[0] + theta[1]).sin());
        let half = 0.5 * arm.lb;
        let center = p + l2h * 0.05 - n * BAT_HALF_THICKNESS;
        let bat = FreeBat {
            velocity: Vec2::new(1.2, 0.4),
            angular_velocity: -3.0,
            mass: 0.3433,
            inertia: 0.0032,
            center,
        };
        let model = free_bat_impact(&bat, &inc.object, p, n, e);
        let mut w = world();
        let hb = w.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(v(center))
                .rotation(theta[0] + theta[1])
                .linvel(v(bat.velocity))
                .angvel(bat.angular_velocity)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    bat.mass,
                    bat.inertia,
                )),
        );
        w.insert_collider(
            collider(ColliderBuilder::cuboid(half, BAT_HALF_THICKNESS), e),
            Some(hb),
        );
        let ho = insert_object(&mut w, &inc, e);
        w.step();
        let (vo, wo) = (back(w.bodies[ho].linvel()), w.bodies[ho].angvel());
        let (vb, wb) = (back(w.bodies[hb].linvel()), w.bodies[hb].angvel());
        let (mvb, mwb) = model.bat_after.unwrap();
        let dv = (model.object_velocity - inc.object.velocity).norm();
        let dvb = (mvb - bat.velocity).norm();
        let dwb = (mwb - bat.angular_velocity).abs();
        let mut worst = (vo - model.object_velocity).norm() / dv;
        worst = worst
            .max((vb - mvb).norm() / dvb)
            .max((wb - mwb).abs() / dwb);
        let dwo = (model.object_angular_velocity - inc.object.angular_velocity).abs();
        if dwo > 1e-9 {
            worst = worst.max((wo - model.object_angular_velocity).abs() / dwo);
        }
        eprintln!("free bat / {name}: rapier V⁺ {:?} ω⁺ {wo:.4}, bat {:?} {wb:.4}; model V⁺ {:?} ω⁺ {:.4}, bat {:?} {mwb:.4} (rel. {worst:.2e})",
            vo.as_slice(), vb.as_slice(), model.object_velocity.as_slice(), model.object_angular_velocity, mvb.as_slice());
        assert!(
            worst < AGREEMENT,
            "free bat / {name}: rapier disagrees by {worst:.2e}"
        );
    }
}
