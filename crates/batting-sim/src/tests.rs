//! Tests of the simulated experiment as a whole (issue 3, item 9).

use super::contact::{first_contact, proximity, Pose};
use super::montecarlo::{run_trials_on, Summary};
use super::outcome::Outcome;
use super::tracking::{execute, Command, TrackingMode, TrackingSettings};
use super::trial::{line_contact_point, run_trial, Experiment, TrialRecord};
use super::world::{DragSetting, Flight};
use super::{Policy, SimSettings};
use batting::arm::ArmParams;
use batting::impact::ImpactObject;
use batting::math::Vec2;
use batting::motion::SwingTiming;
use batting::scenario::Scenario;

/// An experiment in the ideal world (the truth is the belief) with the paper's drag-free aim:
/// the world these tests pin.
fn experiment(name: &str, policy: Policy, noise: f64, drag: DragSetting) -> Experiment {
    let mut s = SimSettings {
        policy,
        noise,
        lab_world: super::lab::LabWorld::ideal(),
        aim: super::AimSetting::DragFree,
        // These tests check single swings from rest (a trial's command is rebuilt from its
        // executed plan, [`command_of`]); replanning during the swing has its own tests
        // (tests/replan_during_swing.rs).
        replan_during_swing: false,
        ..SimSettings::default()
    };
    s.world.drag = drag;
    Experiment::new(&Scenario::builtin(name).unwrap(), s).unwrap()
}

/// The swing command of a trial's executed plan.
fn command_of(exp: &Experiment, r: &TrialRecord) -> Option<(Command, f64)> {
    let p = r.plan?;
    let timing = SwingTiming {
        tau: p.tau[0],
        tau1: p.tau[1],
        tau2: p.tau[2],
        accelerations: [p.theta_dot[0] / p.tau[1], p.theta_dot[1] / p.tau[2]],
        tau1_bounds: [0.0, 0.0],
    };
    Some((
        Command::swing(p.motion_start_time, exp.problem.arm.initial_angles, timing),
        p.hit_time,
    ))
}

/// Miss distances below this are "exact" (m): the issue's 1 mm.
const EXACT_MISS: f64 = 1e-3;

#[test]
fn exact_world_and_perfect_knowledge_hit_the_target_for_every_point_contact_plan() {
    // With no drag, no noise and the true state, the world is the planner's model: every plan
    // with a point contact must reach the target (miss < 1 mm). The contact is found by the
    // CCD from geometry alone, so this checks the CCD, the impact and the planner together.
    for name in ["pingpong", "paper-ellipse", "hexagon"] {
        let exp = experiment(name, Policy::Perfect, 0.0, DragSetting::Off);
        let mut planned = 0;
        let mut line_contacts = 0;
        // Vertex-only contacts (the default) plan about half of the hexagon throws.
        for i in 0..36 {
            let (r, _) = run_trial(&exp, 11, i, false);
            if r.plan.is_none() {
                continue;
            }
            planned += 1;
            let c = r.contact.expect("an exact plan touches the object");
            // The contact happens at the planned time, to the CCD's resolution.
            assert!(c.time_error.abs() < 1e-8, "{name} {i}: {c:?}");
            if c.line_contact.is_some() {
                // An edge planned flush on the bat is a line contact; its impulse acts where
                // the two-point resolution puts it, not necessarily at the planned point
                // (reported, not a failure of the simulation).
                line_contacts += 1;
                continue;
            }
            let miss = r.miss_distance.unwrap();
            assert!(miss < EXACT_MISS, "{name} {i}: miss {miss} m, {r:?}");
            assert!(c.point_error < 1e-6, "{name} {i}: {c:?}");
            assert_eq!(r.outcome, Outcome::Success);
        }
        assert!(planned >= 12, "{name}: only {planned} plans");
        if name != "hexagon" {
            assert_eq!(line_contacts, 0, "{name}");
        }
    }
}

#[test]
fn continuous_collision_detection_agrees_with_brute_force_time_stepping() {
    // Trials with sensing and tracking errors three times the paper's: the CCD's first contact
    // (or none) against a scan of the same motions at 10 µs for the first overlap.
    let step = 1e-5;
    let mut compared = 0;
    let mut misses = 0;
    for name in ["pingpong", "hexagon", "paper-ellipse"] {
        let exp = experiment(name, Policy::Perfect, 3.0, DragSetting::FromBody);
        let arm = &exp.problem.arm;
        let shape = &exp.problem.object.shape;
        for i in 0..10 {
            let (r, _) = run_trial(&exp, 23, i, false);
            let Some((planned, hit)) = command_of(&exp, &r) else {
                continue;
            };
            // The planned swing, and ones started 100 ms early and 150 ms late (which often miss).
            for delay in [0.0, -0.1, 0.15] {
                let command = Command {
                    start: planned.start + delay,
                    ..planned.clone()
                };
                let flight = Flight::simulate(r.throw, 0.0, exp.drag, 9.8, 1e-3, -1.0, 3.0);
                // Arm errors 3× the paper's in the error model: the bat misses some objects.
                let ts = TrackingSettings {
                    mode: TrackingMode::ErrorModel,
                    ..TrackingSettings::default()
                };
                let mut rng = super::stream_rng(i, super::Stream::Arm);
                let motion = execute(
                    arm,
                    9.8,
                    command.clone(),
                    hit + 0.1 + delay.max(0.0),
                    &ts,
                    3.0,
                    &mut rng,
                );
                let pose_at = |t: f64| {
                    let o = flight.state_at(t);
                    Pose {
                        theta: motion.state_at(t).0,
                        object_position: o.position,
                        object_angle: o.angle,
                    }
                };
                let from = command.start - 0.05;
                let to = hit + 0.1 + delay.max(0.0);
                let bound = 30.0; // m/s, above any relative speed here
                let ccd = first_contact(arm, shape, pose_at, from, to, bound, 0.0);
                // Fine steps wherever the bodies are within 5 cm (farther apart, 1 ms steps cannot
                // skip a contact: 30 m/s moves 3 cm in 1 ms).
                let mut brute = None;
                let mut t = from;
                while t <= to {
                    let p = proximity(arm, shape, &pose_at(t));
                    if p.overlapping || p.distance <= 1e-9 {
                        brute = Some(t);
                        break;
                    }
                    t += if p.distance > 0.05 { 1e-3 } else { step };
                }
                match (ccd, brute) {
                    (Some(c), Some(t)) => {
                        // The scan finds the first overlapping sample: at most one step after.
                        assert!(
                            t >= c.time - 1e-9 && t <= c.time + step + 1e-9,
                            "{name} {i}: ccd {} brute {t}",
                            c.time
                        );
                        compared += 1;
                    }
                    (None, None) => misses += 1,
                    (c, b) => panic!("{name} {i}: ccd {c:?}, brute force {b:?}"),
                }
            }
        }
    }
    assert!(compared >= 10, "{compared} contacts compared");
    assert!(misses >= 3, "{misses} misses compared");
}

#[test]
fn results_are_identical_for_one_and_two_threads() {
    let exp = experiment("pingpong", Policy::Paper, 1.0, DragSetting::FromBody);
    let json = |threads: usize| -> Vec<String> {
        run_trials_on(Some(threads), &exp, 5, 12, &|| {})
            .unwrap()
            .iter()
            .map(|r| serde_json::to_string(r).unwrap())
            .collect()
    };
    let one = json(1);
    let two = json(2);
    assert_eq!(one, two);
    // And the summary (without the measured latency).
    let records = run_trials_on(Some(2), &exp, 5, 12, &|| {}).unwrap();
    let s = Summary::new(&records, "paper", 5);
    assert_eq!(s.trials, 12);
    assert_eq!(s.counts.iter().sum::<usize>(), 12);
}

#[test]
fn policies_and_noise_levels_see_the_same_throws() {
    let a = experiment("hexagon", Policy::Paper, 1.0, DragSetting::FromBody);
    let b = experiment("hexagon", Policy::Perfect, 0.0, DragSetting::FromBody);
    for i in 0..5 {
        assert_eq!(
            run_trial(&a, 9, i, false).0.throw,
            run_trial(&b, 9, i, false).0.throw
        );
    }
}

#[test]
fn paper_policy_plans_once_from_a_converged_estimate_with_the_latency_charged() {
    let exp = experiment("pingpong", Policy::Paper, 1.0, DragSetting::FromBody);
    let conv = exp.settings.ekf.convergence;
    let mut checked = 0;
    for i in 0..8 {
        let (r, series) = run_trial(&exp, 3, i, true);
        let series = series.unwrap();
        let (Some(p), Some(e)) = (r.plan, r.estimate) else {
            continue;
        };
        checked += 1;
        assert_eq!(r.plans_made, 1, "paper plans once");
        // Algorithm 1 line 3: the estimate had converged.
        assert!(e.frames >= conv.min_frames);
        assert!(e.std[0] <= conv.max_position_std && e.std[3] <= conv.max_velocity_std);
        // The plan starts after the frame arrived, and the swing after τ_p more.
        assert!(p.made_at >= e.time + exp.settings.camera.latency - 1e-12);
        assert!(p.motion_start_time >= p.made_at + exp.settings.planning_latency - 1e-9);
        // The executed plan is the one recorded, and no frame after the contact is kept.
        let executed: Vec<_> = series.plans.iter().filter(|a| a.executed).collect();
        assert_eq!(executed.len(), 1);
        assert_eq!(executed[0].hit_time, Some(p.hit_time));
        if let Some(c) = r.contact {
            assert!(series.frames.iter().all(|f| f.time <= c.time));
            assert!((series.truth.last().unwrap().t - c.time).abs() < 1e-12);
        }
    }
    assert!(checked >= 4);
}

#[test]
fn replan_executes_the_latest_plan_made_before_its_swing() {
    let exp = experiment("pingpong", Policy::Replan, 1.0, DragSetting::FromBody);
    let mut checked = 0;
    let mut replanned = 0;
    for i in 0..6 {
        let (r, series) = run_trial(&exp, 3, i, true);
        let Some(p) = r.plan else { continue };
        checked += 1;
        let plans: Vec<_> = series
            .unwrap()
            .plans
            .into_iter()
            .filter(|a| a.status == batting::robot::AttemptStatus::Planned)
            .collect();
        // A first plan found just before its swing must start is executed alone.
        replanned += usize::from(plans.len() >= 2);
        let last = plans.last().unwrap();
        assert!(last.executed && last.hit_time == Some(p.hit_time));
        // Every plan was made before the swing it replaced started, τ_p ahead.
        for w in plans.windows(2) {
            let start = w[0].motion_start_time.unwrap();
            assert!(w[1].made_at + exp.settings.planning_latency <= start + 1e-12);
        }
    }
    assert!(
        checked >= 3 && replanned >= 3,
        "{checked} planned, {replanned} replanned"
    );
}

#[test]
fn dynamics_errors_have_the_papers_sizes() {
    // The calibration of TrackingSettings: 95th percentiles of the errors at the hit over the
    // swings planned for ping-pong and hexagon throws, against the paper's bounds.
    let mut commands = Vec::new();
    for name in ["pingpong", "hexagon"] {
        let exp = experiment(name, Policy::Perfect, 0.0, DragSetting::Off);
        for i in 0..40 {
            let (r, _) = run_trial(&exp, 5, i, false);
            if let Some(c) = command_of(&exp, &r) {
                commands.push(c);
            }
        }
    }
    assert!(commands.len() >= 40);
    let arm = ArmParams::default();
    let ts = TrackingSettings::default();
    let mut rng = super::stream_rng(1, super::Stream::Arm);
    let mut errors: [Vec<f64>; 4] = Default::default();
    for (c, hit) in &commands {
        let m = execute(&arm, 9.8, c.clone(), hit + 0.01, &ts, 1.0, &mut rng);
        let (q, w) = m.state_at(*hit);
        let (qr, wr, _) = c.reference(*hit);
        for j in 0..2 {
            errors[j].push((q[j] - qr[j]).abs());
            errors[2 + j].push((w[j] - wr[j]).abs());
        }
    }
    let p95: Vec<f64> = errors
        .iter_mut()
        .map(|v| {
            v.sort_by(|a, b| a.total_cmp(b));
            v[(v.len() as f64 * 0.95) as usize]
        })
        .collect();
    // Joint 2's angle and velocity and joint 1's velocity within 40 % of the paper's.
    for (got, want) in [(p95[1], 0.016), (p95[2], 0.012), (p95[3], 0.065)] {
        assert!((got / want - 1.0).abs() < 0.4, "{p95:?}");
    }
    // Joint 1's angle error is smaller than the paper's (see TrackingSettings::model_error).
    assert!(p95[0] < 0.0026 && p95[0] > 0.0002, "{p95:?}");
}

#[test]
fn line_contact_resolves_to_the_middle_when_symmetric_and_to_one_end_when_the_other_separates() {
    // A bat at rest, an object translating onto it: the ends approach equally and the object's
    // mobility is symmetric about its centre, so the impulses are equal at ends symmetric about
    // the centre's projection.
    let arm = ArmParams::default();
    let theta = [0.0, 1.5];
    let n = arm.face_normal(theta);
    let (l1, l2) = arm.link_directions(theta);
    let mid = l1 * arm.l1 + l2 * 0.5;
    let object = ImpactObject {
        mass: 0.086,
        inertia: 1e-4,
        position: mid + n * 0.03,
        velocity: -n * 3.0,
        angular_velocity: 0.0,
    };
    let ends = [mid - l2 * 0.02, mid + l2 * 0.02];
    let p = line_contact_point(&arm, theta, [0.0, 0.0], &object, ends, n, 0.5);
    // The arm's mobility differs along the bat, so the resultant is near, not at, the middle;
    // with a far heavier arm (rigid wall) it is exactly the middle.
    assert!((p - mid).norm() < 0.02);
    let mut heavy = arm.clone();
    heavy.m1 *= 1e6;
    heavy.m2 *= 1e6;
    heavy.mb *= 1e6;
    heavy.sigma1 *= 1e6;
    heavy.sigma2 *= 1e6;
    heavy.sigmab *= 1e6;
    let p = line_contact_point(&heavy, theta, [0.0, 0.0], &object, ends, n, 0.5);
    assert!((p - mid).norm() < 1e-6, "{}", (p - mid).norm());
    // Spinning so that one end recedes: only the approaching end acts.
    let spinning = ImpactObject {
        velocity: -n * 0.1,
        angular_velocity: 40.0,
        ..object
    };
    let p = line_contact_point(&heavy, theta, [0.0, 0.0], &spinning, ends, n, 0.5);
    let v = |q: Vec2| n.dot(&spinning.point_velocity(q));
    let approaching = if v(ends[0]) < v(ends[1]) {
        ends[0]
    } else {
        ends[1]
    };
    assert!((p - approaching).norm() < 1e-12, "{p} vs {approaching}");
}

#[test]
fn summary_json_has_the_issue_keys() {
    let exp = experiment("hexagon", Policy::Perfect, 1.0, DragSetting::FromBody);
    let records = run_trials_on(Some(1), &exp, 1, 6, &|| {}).unwrap();
    let j = Summary::new(&records, "perfect", 1).to_json();
    for key in [
        "trials",
        "policy",
        "seed",
        "outcomes",
        "median_miss_m",
        "plan_latency_us",
    ] {
        assert!(j.get(key).is_some(), "{key}");
    }
    for key in [
        "missed_object",
        "missed_target",
        "close",
        "success",
        "no_plan",
        "out_of_reach",
    ] {
        assert!(j["outcomes"][key].is_u64(), "{key}");
    }
    assert!(j["plan_latency_us"].get("median").is_some());
    assert!(j["plan_latency_us"].get("p90").is_some());
    assert_eq!(j["trials"], 6);
}

#[test]
fn bad_settings_are_errors_not_panics() {
    let scenario = Scenario::builtin("pingpong").unwrap();
    let bad = [
        SimSettings {
            noise: -1.0,
            ..SimSettings::default()
        },
        SimSettings {
            noise: f64::NAN,
            ..SimSettings::default()
        },
        SimSettings {
            planning_latency: -0.1,
            ..SimSettings::default()
        },
        SimSettings {
            max_plan_attempts: 0,
            ..SimSettings::default()
        },
    ];
    for s in bad {
        assert!(Experiment::new(&scenario, s).is_err());
    }
    let mut s = SimSettings::default();
    s.throws.speed = [7.0, 6.0];
    assert!(Experiment::new(&scenario, s).is_err());
    let mut s = SimSettings::default();
    s.tracking.step = 0.1;
    assert!(Experiment::new(&scenario, s).is_err());
    let mut s = SimSettings::default();
    s.camera.frame_rate = 0.0;
    assert!(Experiment::new(&scenario, s).is_err());
}

#[test]
fn friction_is_a_reality_gap_that_spins_the_object_and_never_adds_energy() {
    // The exact world with friction: the planner assumed none, so the spin after the impact
    // differs from the frictionless one, and the impact dissipates (object + arm).
    let base = experiment("paper-ellipse", Policy::Perfect, 0.0, DragSetting::Off);
    let mut settings = base.settings.clone();
    settings.friction = 0.3;
    let rough = Experiment::new(&Scenario::builtin("paper-ellipse").unwrap(), settings).unwrap();
    let arm = &rough.problem.arm;
    let mut compared = 0;
    for i in 0..12 {
        let (smooth, _) = run_trial(&base, 5, i, false);
        let (r, _) = run_trial(&rough, 5, i, false);
        let (Some(a), Some(b)) = (smooth.impact, r.impact) else {
            continue;
        };
        compared += 1;
        assert!((a.object_after.angular_velocity - b.object_after.angular_velocity).abs() > 1e-3);
        let o = &rough.problem.object;
        let energy = |v: Vec2, w: f64, td: [f64; 2]| {
            0.5 * o.mass * v.norm_squared()
                + 0.5 * o.inertia * w * w
                + arm.kinetic_energy(b.theta, td, batting::arm::EnergyModel::Physical)
        };
        let before = energy(
            b.object_before.velocity,
            b.object_before.angular_velocity,
            b.theta_dot_before,
        );
        let after = energy(
            b.object_after.velocity,
            b.object_after.angular_velocity,
            b.theta_dot_after,
        );
        assert!(
            after <= before + 1e-9,
            "trial {i}: energy {before} → {after}"
        );
    }
    assert!(compared >= 4, "only {compared} batted trials");
}

#[test]
fn replaying_a_trials_frames_through_a_fresh_robot_loop_gives_the_executed_plan() {
    // The robot loop is the whole of the robot's decision: the frames of the sense stage,
    // pushed one by one into a new loop, give the plan the trial executed (what `batting serve`
    // relies on), for both policies.
    use super::trial::{sense, throw};
    use batting::robot::RobotLoop;
    for policy in [Policy::Paper, Policy::Replan] {
        let exp = experiment("pingpong", policy, 1.0, DragSetting::FromBody);
        let mut compared = 0;
        for i in 0..8 {
            let (r, _) = run_trial(&exp, 5, i, false);
            let seed = super::trial_seed(5, i);
            let world = super::lab::TrialWorld::new(&exp, seed).unwrap();
            let frames = sense(&exp, seed, &throw(&exp, seed, world.aero).flight, &world);
            let mut robot =
                RobotLoop::new(exp.problem.clone(), exp.belief(), exp.loop_settings(&world))
                    .unwrap();
            for f in &frames {
                if let Some(m) = f.measurement {
                    robot.push_frame(&m);
                    if robot.settled(m.available_at) {
                        break;
                    }
                }
            }
            match (r.plan, robot.plan()) {
                (Some(p), Some(q)) => {
                    assert_eq!(p.hit_time, q.plan.hit_time);
                    assert_eq!(p.theta, q.plan.theta);
                    assert_eq!(p.theta_dot, q.plan.theta_dot);
                    assert_eq!(p.made_at, q.made_at);
                    compared += 1;
                }
                (None, None) => {}
                (a, b) => panic!(
                    "trial {i}: trace plan {a:?}, replayed {:?}",
                    b.map(|b| b.made_at)
                ),
            }
            assert_eq!(r.plan_attempts, robot.attempts());
        }
        assert!(compared >= 4, "{policy:?}: only {compared} plans compared");
    }
}

#[test]
fn a_moving_arm_is_planned_from_its_measured_state_and_a_resting_arm_sets_the_swings_start() {
    use super::trial::{sense, throw};
    use batting::robot::{ArmState, RobotLoop};
    let exp = experiment("pingpong", Policy::Paper, 1.0, DragSetting::FromBody);
    let seed = super::trial_seed(5, 0);
    let world = super::lab::TrialWorld::new(&exp, seed).unwrap();
    let frames = sense(&exp, seed, &throw(&exp, seed, world.aero).flight, &world);
    let settings = exp.loop_settings(&world);
    let q0 = exp.problem.arm.initial_angles;
    let latency = exp.problem.settings.planning_latency;
    // An arm moving at every frame: plans start from the measured state, carried by coasting
    // to the time they take effect.
    let mut robot = RobotLoop::new(exp.problem.clone(), exp.belief(), settings).unwrap();
    let speed = [0.3, 0.0];
    for m in frames.iter().filter_map(|f| f.measurement) {
        robot.push_arm_state(&ArmState {
            time: m.available_at,
            theta: q0,
            theta_dot: speed,
        });
        robot.push_frame(&m);
        if robot.plan().is_some() {
            break;
        }
    }
    assert!(robot.attempts() > 0);
    let plan = &robot.plan().expect("a plan from the moving arm").plan;
    assert_eq!(plan.start.theta_dot, speed);
    assert!((plan.start.theta[0] - (q0[0] + speed[0] * latency)).abs() < 1e-12);
    assert!(plan.theta_dot[0] >= 0.0, "joint 1 does not reverse");
    // An arm at rest a little off its nominal start: plans start from where it is.
    let q = [q0[0] + 0.01, q0[1] - 0.01];
    let mut robot = RobotLoop::new(exp.problem.clone(), exp.belief(), settings).unwrap();
    robot.push_arm_state(&ArmState {
        time: 0.0,
        theta: q,
        theta_dot: [0.0, 0.0],
    });
    for m in frames.iter().filter_map(|f| f.measurement) {
        robot.push_frame(&m);
        if robot.settled(m.available_at) {
            break;
        }
    }
    assert_eq!(robot.problem().arm.initial_angles, q);
    assert!(robot.attempts() > 0);
}

#[test]
fn executed_plan_forecast_is_the_same_whether_every_plan_or_only_the_executed_one_is_forecast() {
    // Outside a single trial's detail the loop forecasts only the plan it executes
    // (`Forecasting::ExecutedPlan`) from the inputs it held when that plan was made; a detailed
    // trial forecasts every plan. The executed plan's probability must not depend on which.
    let exp = Experiment::new(
        &Scenario::builtin("pingpong").unwrap(),
        SimSettings {
            policy: Policy::Replan,
            ..SimSettings::default()
        },
    )
    .unwrap();
    let mut compared = 0;
    for i in 0..6 {
        let (lazy, _) = run_trial(&exp, 7, i, false);
        let (eager, _) = run_trial(&exp, 7, i, true);
        let (Some(a), Some(b)) = (lazy.plan, eager.plan) else {
            continue;
        };
        assert_eq!(a.hit_time, b.hit_time);
        assert_eq!(a.success_probability, b.success_probability);
        compared += a.success_probability.is_some() as usize;
    }
    assert!(compared >= 2, "only {compared} forecasts compared");
}

#[test]
fn the_final_no_plan_reason_is_the_same_whether_every_attempts_reason_or_only_the_final_one_is_worked_out(
) {
    // Outside a single trial's detail the loop works out only its final reason
    // (`Reasons::Final`): an infeasible attempt's hit times excluded by the planner's bounds
    // are planned (for their stage counts) only when that reason is asked for. A detailed
    // trial works out every attempt's reason. The trial must not depend on which.
    let exp = Experiment::new(
        &Scenario::builtin("hexagon").unwrap(),
        SimSettings {
            policy: Policy::Paper,
            ..SimSettings::default()
        },
    )
    .unwrap();
    let (mut without_plan, mut with_plan) = (0, 0);
    for i in 0..8 {
        let (lazy, _) = run_trial(&exp, 1, i, false);
        let (eager, _) = run_trial(&exp, 1, i, true);
        assert_eq!(lazy.no_plan_reason, eager.no_plan_reason, "trial {i}");
        assert_eq!(lazy.plan_attempts, eager.plan_attempts, "trial {i}");
        assert_eq!(lazy.plans_made, eager.plans_made, "trial {i}");
        assert_eq!(
            lazy.plan
                .as_ref()
                .map(|p| (p.hit_time, p.theta, p.theta_dot)),
            eager
                .plan
                .as_ref()
                .map(|p| (p.hit_time, p.theta, p.theta_dot)),
            "trial {i}"
        );
        match lazy.no_plan_reason {
            Some(batting::robot::NoPlanReason::Infeasible {
                hit_times_in_reach, ..
            }) if hit_times_in_reach > 0 => without_plan += 1,
            _ => with_plan += lazy.plan.is_some() as usize,
        }
    }
    assert!(
        without_plan >= 2 && with_plan >= 2,
        "{without_plan} trials with a reason, {with_plan} with a plan"
    );
}
