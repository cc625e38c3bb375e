//! The warm [`Planner`] (issue 10 item 4): the same answer as a cold `Problem::plan` over
//! successive frames of several scenarios, and zero heap allocations per warm replan, counted
//! by a global allocator of this test binary (its own binary, so that no other test's
//! allocations are counted).

use batting::flight::{Aerodynamics, ObjectState};
use batting::math::Vec2;
use batting::motion::ArmStart;
use batting::planner::warm::Outcome;
use batting::planner::{HitTime, Infeasibility, PlanOutcome, Planner, Problem, StageCounts};
use batting::robot::plan_from_prediction_warm;
use batting::scenario::{Scenario, BUILTINS};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations (and reallocations) made on the current thread while counting is on.
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    // `try_with`: the thread-locals may be gone while a thread exits.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by `f` on this thread.
fn allocations<T>(f: impl FnOnce() -> T) -> (T, usize) {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    let out = f();
    COUNTING.with(|on| on.set(false));
    (out, ALLOCATIONS.with(|n| n.get()))
}

/// Camera frames at 30 Hz.
const FRAME: f64 = 1.0 / 30.0;

/// The estimate at frame `k`: the true flight from the throw, off by a deterministic error of
/// a few millimetres and centimetres per second, as an estimator's would be.
fn estimate(s: &Scenario, k: usize) -> (ObjectState, f64) {
    let dt = k as f64 * FRAME;
    let mut state = s.throw.after(dt, s.problem.gravity);
    let e = (k as f64 * 1.7).sin();
    state.position += Vec2::new(0.002 * e, -0.001 * e);
    state.velocity += Vec2::new(0.01 * e, 0.02 * e);
    (state, s.throw_time + dt)
}

/// A scenario with its target moved where no state is feasible (the `batting bench` worst case).
fn worst(name: &str) -> Scenario {
    let b = BUILTINS.iter().find(|b| b.name == name).unwrap();
    let toml: String = b
        .toml
        .lines()
        .map(|l| {
            if l.starts_with("target =") {
                "target = [2.0, 5.0]".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    Scenario::from_toml(&toml).unwrap()
}

fn scenarios() -> Vec<Scenario> {
    let mut out: Vec<Scenario> = BUILTINS
        .iter()
        .map(|b| Scenario::builtin(b.name).unwrap())
        .collect();
    out.push(worst("paper-ellipse"));
    out.push(worst("hexagon"));
    out
}

fn same(problem: &Problem, warm: Outcome<'_>, cold: &PlanOutcome, what: &str) {
    let warm = warm.to_outcome();
    assert_eq!(
        &warm, cold,
        "{what}: the warm plan differs from the cold one"
    );
    let _ = problem;
}

#[test]
fn warm_replans_give_the_cold_plan_over_successive_frames() {
    let mut planned = 0;
    let mut infeasible = 0;
    for s in scenarios() {
        let mut planner = Planner::new(s.problem.clone()).unwrap();
        for k in 0..8 {
            let (state, now) = estimate(&s, k);
            let cold = s.problem.plan(&state, now);
            let warm = planner.plan(&state, now);
            match warm {
                Outcome::Planned(_) => planned += 1,
                Outcome::Infeasible(_) => infeasible += 1,
            }
            same(&s.problem, warm, &cold, &format!("{} frame {k}", s.name));
        }
        // The warm start points at the last plan's contact.
        if let Some(Outcome::Planned(p)) = planner.last() {
            let w = planner.warm_start().expect("a plan leaves a warm start");
            assert_eq!(
                (w.hit_time, w.patch, w.parameter),
                (p.hit_time, p.contact_patch, p.contact_parameter)
            );
        } else {
            assert!(planner.warm_start().is_none());
        }
    }
    // Both kinds of answer were compared.
    assert!(
        planned >= 20 && infeasible >= 8,
        "{planned} planned, {infeasible} infeasible"
    );
}

#[test]
fn a_moved_start_pose_is_planned_as_a_cold_problem_with_that_pose() {
    let s = Scenario::builtin("pingpong").unwrap();
    let mut planner = Planner::new(s.problem.clone()).unwrap();
    let (state, now) = estimate(&s, 0);
    let _ = planner.plan(&state, now);
    planner.set_initial_angles([0.05, 2.9]);
    let mut problem = s.problem.clone();
    problem.arm.initial_angles = [0.05, 2.9];
    let cold = problem.plan(&state, now);
    same(
        &problem,
        planner.plan(&state, now),
        &cold,
        "moved start pose",
    );
}

#[test]
fn warm_replans_allocate_nothing() {
    for s in scenarios() {
        let mut planner = Planner::new(s.problem.clone()).unwrap();
        let frames: Vec<(ObjectState, f64)> = (0..8).map(|k| estimate(&s, k)).collect();
        // The first frame's plan grows the buffers to this problem's size; every later frame
        // is a new estimate, planned warm.
        let _ = planner.plan(&frames[0].0, frames[0].1);
        for (k, (state, now)) in frames.iter().enumerate().skip(1) {
            let (planned, n) = allocations(|| planner.plan(state, *now).plan().is_some());
            assert_eq!(
                n, 0,
                "{} frame {k} (planned: {planned}): {n} allocations",
                s.name
            );
        }
    }
}

#[test]
fn a_cold_plan_does_allocate_so_the_counter_counts() {
    let s = Scenario::builtin("paper-ellipse").unwrap();
    let (_, n) = allocations(|| s.plan());
    assert!(n > 10, "{n}");
}

#[test]
fn a_budget_that_runs_out_falls_back_on_the_last_plans_state() {
    let s = Scenario::builtin("paper-ellipse").unwrap();
    let mut planner = Planner::new(s.problem.clone()).unwrap();
    let (state, now) = estimate(&s, 0);
    let first = planner.plan(&state, now).plan().cloned().expect("planned");
    assert!(planner.set_budget_us(Some(0.0)).is_err());
    // A nanosecond: the budget runs out before the scan reaches a feasible hit time.
    planner.set_budget_us(Some(1e-3)).unwrap();
    // The next frame's estimate, exact: a frame later the swing has less time, so the
    // least-energy state moves.
    let now = s.throw_time + FRAME;
    let state = s.throw.after(FRAME, s.problem.gravity);
    let p = planner
        .plan(&state, now)
        .plan()
        .cloned()
        .expect("the warm start's plan");
    assert_eq!(p.budget_exhausted, Some(true));
    let step = s.problem.settings.hit_time_step;
    assert!(
        (p.hit_time - first.hit_time).abs() <= 2.0 * step + 1e-12,
        "{}",
        p.hit_time
    );
    assert_eq!(p.contact_patch, first.contact_patch);
    assert!((p.contact_parameter - first.contact_parameter).abs() < 0.07);
    assert!(p.motion_start_time >= now, "{} {now}", p.motion_start_time);
    // Replanned for the new estimate: the object is where the new estimate puts it.
    let expected = state.after(p.hit_time - now, s.problem.gravity);
    assert!((p.object_at_impact.position - expected.position).norm() < 1e-12);
    assert!(
        p.energy.is_finite() && p.miss_distance < 0.05,
        "{}",
        p.miss_distance
    );
    // Without a warm start the same budget gives no plan.
    planner.forget();
    assert!(planner.plan(&state, now).plan().is_none());
}

#[test]
fn a_fixed_hit_time_set_on_a_warm_planner_plans_as_a_cold_problem_with_it() {
    let s = Scenario::builtin("hexagon").unwrap();
    let mut planner = Planner::new(s.problem.clone()).unwrap();
    let (state, now) = estimate(&s, 0);
    let scanned = planner.plan(&state, now).plan().cloned().expect("planned");
    assert!(planner.set_hit_time(Some(f64::NAN)).is_err());
    for h in [scanned.hit_time, scanned.hit_time + 0.02, 0.05] {
        planner.set_hit_time(Some(h)).unwrap();
        let mut problem = s.problem.clone();
        problem.settings.hit_time = Some(h);
        let cold = problem.plan(&state, now);
        same(
            &problem,
            planner.plan(&state, now),
            &cold,
            &format!("hit time {h}"),
        );
    }
    planner.set_hit_time(None).unwrap();
    same(
        &s.problem,
        planner.plan(&state, now),
        &s.problem.plan(&state, now),
        "scan again",
    );
}

/// The robot loop's planning from a prediction ([`plan_from_prediction`]) as it was before it
/// ran on a warm planner: for each scanned hit time in reach, a cold `Problem::plan` with the
/// hit time fixed, from the drag-free state at `now` through the predicted state (the
/// threshold of one feasible state, the default). Without a plan: the candidates removed per
/// constraint summed over the hit times in reach, and the hit times scanned and in reach
/// (`None` when no hit time was in reach).
fn cold_from_prediction(
    problem: &Problem,
    now: f64,
    predict: &dyn Fn(f64) -> ObjectState,
) -> Option<PlanOutcome> {
    assert_eq!(problem.settings.min_feasible_states, 1);
    let mut single = problem.clone();
    let mut scanned = 0;
    let (mut in_reach, mut counts) = (0, StageCounts::default());
    let mut was_in_reach = false;
    for h in problem.hit_times(now) {
        scanned += 1;
        let virt = predict(h).after(-(h - now), problem.gravity);
        if !HitTime::new(problem, &virt, now, h).in_reach() {
            if was_in_reach {
                break;
            }
            continue;
        }
        was_in_reach = true;
        in_reach += 1;
        single.settings.hit_time = Some(h);
        match single.plan(&virt, now) {
            PlanOutcome::Planned(mut p) => {
                p.hit_times_scanned = scanned;
                p.threshold_met = true;
                return Some(PlanOutcome::Planned(p));
            }
            PlanOutcome::Infeasible(inf) => {
                for (a, b) in counts.counts.iter_mut().zip(inf.counts.counts) {
                    *a += b;
                }
            }
        }
    }
    (in_reach > 0).then(|| {
        PlanOutcome::Infeasible(Infeasibility {
            summary: String::new(),
            hit_times_scanned: scanned,
            hit_times_in_reach: in_reach,
            hit_times_proven_infeasible: 0,
            hit_times_proven_after_sampling: 0,
            counts,
        })
    })
}

#[test]
fn the_loops_warm_planning_from_a_prediction_gives_the_cold_plans_frame_by_frame() {
    // Drag the planner does not model, so every hit time has its own virtual state; one warm
    // planner over the frames of each scenario, its swing start moved between frames as the
    // loop moves it (at rest, then a moving arm), against cold plans of the same problem.
    let aero = Aerodynamics {
        drag: 0.13,
        magnus: 0.0,
    };
    let (mut planned, mut infeasible) = (0, 0);
    for s in scenarios() {
        let mut planner = Planner::new(s.problem.clone()).unwrap();
        for k in 0..8 {
            let (state, now) = estimate(&s, k);
            let g = s.problem.gravity;
            let predict = |h: f64| aero.propagate(&state, h - now, g, 1e-3);
            let mut problem = s.problem.clone();
            problem.arm_start = (k % 3 == 2).then_some(ArmStart {
                theta: [0.1, 2.8],
                theta_dot: [0.5, -0.3],
                time: now,
            });
            planner.set_arm_start(problem.arm_start).unwrap();
            let warm = plan_from_prediction_warm(&mut planner, now, &mut |h| predict(h));
            // The planner's hit-time setting is restored (a scan, as the problem's).
            assert_eq!(planner.problem().settings.hit_time, None);
            match cold_from_prediction(&problem, now, &predict) {
                Some(cold @ PlanOutcome::Planned(_)) => {
                    planned += 1;
                    assert_eq!(warm, cold, "{} frame {k}", s.name);
                }
                Some(PlanOutcome::Infeasible(cold)) => {
                    infeasible += 1;
                    let PlanOutcome::Infeasible(warm) = warm else {
                        panic!(
                            "{} frame {k}: a warm plan where the cold planner has none",
                            s.name
                        )
                    };
                    // Hit times the planner's bounds exclude are planned only for their
                    // counts, once no hit time has a plan: the counts are every hit time's.
                    assert_eq!(warm.counts, cold.counts, "{} frame {k}", s.name);
                    assert_eq!(warm.hit_times_in_reach, cold.hit_times_in_reach);
                    assert_eq!(warm.hit_times_scanned, cold.hit_times_scanned);
                }
                None => assert!(
                    matches!(warm, PlanOutcome::Infeasible(_)),
                    "{} frame {k}: a warm plan with no hit time in reach",
                    s.name
                ),
            }
        }
    }
    assert!(
        planned >= 12 && infeasible >= 12,
        "{planned} planned, {infeasible} infeasible"
    );
}
