//! What the figures draw agrees with the physics, checked independently of the drawing code:
//! Fig. 5 poses touch their contacts with the bat's face (forward kinematics); Fig. 6's region
//! is feasible, its drawn boundaries are zeros of the constraints, the labelled constraints
//! explain every edge, η_c is stationary for the arm's own energy, and no sampled state beats
//! the plan's energy; Fig. 7's swing ends in the planned pose and the outgoing path passes the
//! target.

use batting::arm::ArmParams;
use batting::planner::PlanOutcome;
use batting::scenario::{Scenario, BUILTINS};
use batting_viz::fig5::{Fig5, Fig5Settings};
use batting_viz::fig6::{zero_crossings, Fig6, Fig6Settings};
use batting_viz::fig7::{round_step, Fig7, Fig7Settings};
use batting_viz::geometry::{world_outline, Bounds};

fn planned() -> Vec<Scenario> {
    BUILTINS
        .iter()
        .map(|b| Scenario::builtin(b.name).unwrap())
        .filter(|s| matches!(s.plan(), PlanOutcome::Planned(_)))
        .collect()
}

/// Rounding of the IK and forward kinematics chain (m, unitless): a few hundred ulps of 1 m.
const KINEMATICS_TOL: f64 = 1e-12;

#[test]
fn fig5_poses_put_the_bat_face_on_the_contact() {
    for b in BUILTINS.iter() {
        let s = Scenario::builtin(b.name).unwrap();
        let fig = Fig5::compute(&s, &Fig5Settings::default()).unwrap();
        let arm: &ArmParams = &fig.arm;
        let mut checked = 0;
        for set in &fig.sets {
            for p in &set.poses {
                // Forward kinematics: the point at distance a along link 2 is the contact.
                let q = arm.link2_point(p.theta, p.bat_distance);
                assert!((q - p.point).norm() < KINEMATICS_TOL, "{}: gap", b.name);
                // The face normal is the contact normal, and the contact is on the bat (18).
                assert!((arm.face_normal(p.theta) - p.normal).norm() < KINEMATICS_TOL);
                assert!(p.bat_distance > arm.l2 && p.bat_distance <= arm.l2 + arm.lb);
                // Joint ranges.
                assert!(p.theta[0] >= arm.theta1_range[0] && p.theta[0] <= arm.theta1_range[1]);
                assert!(p.theta[1] >= arm.theta2_range[0] && p.theta[1] <= arm.theta2_range[1]);
                checked += 1;
            }
        }
        assert!(checked > 100, "{}: only {checked} poses", b.name);
        for h in &fig.highlights {
            for d in &h.drawn {
                assert!(h.set.poses.contains(d));
            }
        }
        let times: Vec<f64> = fig.sets.iter().map(|s| s.hit_time).collect();
        assert!(times.windows(2).all(|w| w[1] > w[0]));
    }
}

/// The plan's hit time has feasible poses in Fig. 5 too (the planner's own samples are coarser,
/// so some Fig. 5 pose lies within one planner sample of the plan's pose).
#[test]
fn fig5_contains_the_planned_pose() {
    for s in planned() {
        let PlanOutcome::Planned(plan) = s.plan() else {
            unreachable!()
        };
        let settings = Fig5Settings {
            highlight_times: Some([plan.hit_time, plan.hit_time]),
            ..Fig5Settings::default()
        };
        let fig = Fig5::compute(&s, &settings).unwrap();
        let set = &fig.highlights[0].set;
        let nearest = set
            .poses
            .iter()
            .map(|p| (p.theta[0] - plan.theta[0]).abs() + (p.theta[1] - plan.theta[1]).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 0.05,
            "{}: nearest pose {nearest} rad away",
            s.name
        );
    }
}

#[test]
fn fig6_region_is_feasible_and_bounded_by_the_labelled_constraints() {
    for s in planned() {
        let fig = Fig6::compute(&s, &Fig6Settings::default()).unwrap();
        let w = fig.window;
        let mut edges = 0;
        for c in &fig.columns {
            for iv in &c.intervals {
                assert!(iv.hi > iv.lo);
                assert!(c.swing.is_feasible(0.5 * (iv.lo + iv.hi)), "{}", s.name);
                if c.theta[0] < w.x0 || c.theta[0] > w.x1 {
                    continue;
                }
                // Every end of a feasible interval is a zero of a labelled constraint.
                for x in [iv.lo, iv.hi] {
                    let binding = fig
                        .bounding
                        .iter()
                        .any(|k| c.swing.slack(*k, x).abs() < 1e-7);
                    assert!(binding, "{}: θ1 {} end {x} unexplained", s.name, c.theta[0]);
                    edges += 1;
                }
            }
        }
        assert!(edges > 50, "{}: {edges} edges", s.name);
        // The drawn constraint curves are zeros of their constraints.
        for cv in &fig.curves {
            for (p, ci) in cv.points.iter().zip(&cv.columns) {
                let col = &fig.columns[*ci];
                assert_eq!(col.theta[0], p.0);
                let v = col.swing.slack(cv.constraint, p.1);
                assert!(v.abs() < 1e-9, "{}: {:?} slack {v}", s.name, cv.constraint);
            }
        }
    }
}

#[test]
fn fig6_marked_states_are_feasible_and_the_optimum_is_least_energy() {
    for s in planned() {
        let fig = Fig6::compute(&s, &Fig6Settings::default()).unwrap();
        let plan = &fig.plan;
        let o = fig.optimum;
        assert_eq!(o.theta, plan.theta);
        assert_eq!(o.theta_dot, plan.theta_dot);
        assert!(plan
            .feasible_theta1_dot
            .iter()
            .any(|iv| iv.lo <= o.theta_dot[0] && o.theta_dot[0] <= iv.hi));
        let e_model = s.problem.settings.energy_model;
        let g = s.problem.gravity;
        // The energies are the arm's own energy of the marked states.
        let direct = fig.arm.energy(o.theta, o.theta_dot, g, e_model);
        assert!((direct - o.energy).abs() < 1e-9);
        let m = fig.non_optimal.expect("a non-optimal state");
        assert!(m.energy > o.energy);
        assert!((fig.arm.energy(m.theta, m.theta_dot, g, e_model) - m.energy).abs() < 1e-9);
        let col = fig
            .columns
            .iter()
            .find(|c| c.theta == m.theta)
            .expect("its pose is sampled");
        assert!(col.swing.is_feasible(m.theta_dot[0]));
        assert!((col.swing.line.theta2_dot(m.theta_dot[0]) - m.theta_dot[1]).abs() < 1e-12);
        // No densely sampled feasible state has less energy than the plan (up to the planner's
        // refinement tolerance on the contact parameter, which moves the energy by < 1e-6 J).
        for c in &fig.columns {
            for iv in &c.intervals {
                let (_, e) = c.energy.minimize(*iv, 0.0);
                assert!(e >= o.energy - 1e-6, "{}: {e} < {}", s.name, o.energy);
            }
        }
    }
}

#[test]
fn fig6_eta_c_is_stationary_for_the_arm_energy() {
    let s = Scenario::builtin("paper-ellipse").unwrap();
    let fig = Fig6::compute(&s, &Fig6Settings::default()).unwrap();
    let model = s.problem.settings.energy_model;
    let g = s.problem.gravity;
    for c in fig.columns.iter().step_by(7) {
        let eta = c.eta_c.expect("convex energy");
        let e = |x: f64| {
            fig.arm
                .energy(c.theta, [x, c.swing.line.theta2_dot(x)], g, model)
        };
        let h = 1e-4;
        let slope = (e(eta + h) - e(eta - h)) / (2.0 * h);
        assert!(slope.abs() < 1e-8, "slope {slope}");
        assert!(e(eta + 0.1) > e(eta) && e(eta - 0.1) > e(eta), "a minimum");
    }
}

#[test]
fn zero_crossings_skip_poles_and_find_roots() {
    let s = Scenario::builtin("paper-ellipse").unwrap();
    let fig = Fig6::compute(&s, &Fig6Settings::default()).unwrap();
    let c = fig
        .columns
        .iter()
        .find(|c| !c.intervals.is_empty())
        .unwrap();
    for k in batting::motion::Constraint::ALL {
        for x in zero_crossings(&c.swing, k, -5.0, 5.0, 2001) {
            assert!(c.swing.slack(k, x).abs() < 1e-9, "{k:?} at {x}");
        }
    }
    // T₁ = Δθ₁/θ̇₁ has a pole at θ̇₁ = 0; Accel1BeforeImpact changes sign there but has no zero.
    let near_zero = zero_crossings(
        &c.swing,
        batting::motion::Constraint::Accel1BeforeImpact,
        -1e-3,
        1e-3,
        11,
    );
    assert!(near_zero.iter().all(|x| x.abs() > 1e-6), "{near_zero:?}");
}

#[test]
fn fig7_swing_reaches_the_planned_state_and_the_object_reaches_the_target() {
    for s in planned() {
        let fig = Fig7::compute(&s, &Fig7Settings::default()).unwrap();
        let plan = &fig.plan;
        let first = fig.swing.first().unwrap();
        let last = fig.swing.last().unwrap();
        assert_eq!(first.theta, fig.arm.initial_angles);
        assert!((first.time - plan.motion_start_time).abs() < 1e-12);
        assert!((last.time - plan.hit_time).abs() < 1e-9);
        for k in 0..2 {
            assert!((last.theta[k] - plan.theta[k]).abs() < 1e-9, "{}", s.name);
        }
        // The outgoing path passes the target within its sampling: 200 points over the flight.
        let step = fig
            .outgoing_path
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .fold(0.0, f64::max);
        let closest = fig
            .outgoing_path
            .iter()
            .map(|p| (p - fig.target).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest <= plan.miss_distance + step,
            "{}: {closest}",
            s.name
        );
        // The incoming path ends where the object is hit, the outgoing path starts there.
        let end = fig.incoming_path.last().unwrap();
        assert!((end - plan.object_at_impact.position).norm() < 1e-9);
        assert!((fig.outgoing_path[0] - plan.object_at_impact.position).norm() < 1e-12);
        // The contact point lies on the object's drawn outline at impact (chord error of
        // 96 points on the ellipse: a(1 − cos(π/96)) < 5e-5 m; polygon vertices are exact).
        let outline = world_outline(&fig.shape, &plan.object_at_impact);
        let d = (0..outline.len())
            .map(|i| {
                let (a, b) = (outline[i], outline[(i + 1) % outline.len()]);
                let t = ((plan.contact_point - a).dot(&(b - a)) / (b - a).norm_squared())
                    .clamp(0.0, 1.0);
                (plan.contact_point - (a + (b - a) * t)).norm()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(d < 5e-5, "{}: contact {d} m off the outline", s.name);
        // Outlines before impact are at regular times from the throw.
        for (k, o) in fig.incoming.iter().enumerate() {
            assert!((o.time - (s.throw_time + k as f64 * fig.object_step)).abs() < 1e-12);
            assert!(o.time < plan.hit_time);
        }
        assert!(fig
            .outgoing
            .iter()
            .all(|o| o.time <= plan.arrival_time + 1e-9));
    }
}

#[test]
fn placed_outlines_keep_their_area() {
    // Rotation and translation preserve area: the polygon's placed outline has its area.
    let s = Scenario::builtin("paper-polygon").unwrap();
    let shape = &s.problem.object.shape;
    let area = |pts: &[batting::Vec2]| {
        (0..pts.len())
            .map(|i| batting::math::cross(pts[i], pts[(i + 1) % pts.len()]))
            .sum::<f64>()
            / 2.0
    };
    let state = s.throw.after(0.37, 9.8);
    let placed = world_outline(shape, &state);
    assert!((area(&placed) - shape.as_shape().area()).abs() < 1e-15);
    let b = Bounds::of(placed.iter().map(|p| (p.x, p.y))).unwrap();
    assert!(b.contains((state.position.x, state.position.y)));
}

#[test]
fn round_steps_are_one_two_five() {
    assert_eq!(round_step(0.47, 8.0), 0.1);
    assert_eq!(round_step(0.38, 8.0), 0.05);
    assert_eq!(round_step(0.18, 5.0), 0.05);
    assert_eq!(round_step(1.0, 5.0), 0.2);
}
