//! The planner checked as the independent verifier of issue 2 would check it: every plan is
//! physically right (object state, contact on the boundary, pose, impact, flight through the
//! target, every swing constraint, tight feasible intervals), its energy is no higher than at
//! any feasible state found by an independent brute-force search at the same hit time, and
//! infeasible outcomes account for every sampled candidate.

mod common;

use batting::arm::EnergyModel;
use batting::impact::ImpactModel;
use batting::math::Vec2;
use batting::motion::{SwingProblem, VelocityLine};
use batting::planner::{Plan, PlanOutcome, Problem, Stage};
use batting::scenario::{Scenario, BUILTINS};
use batting::shapes::SamplingDensity;
use common::plan_check::*;
use common::Swing;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Contact samples of the brute-force search at the built-in hit times (the brief's 20 000).
const FINE_SAMPLES: usize = 20_000;

/// Contact samples of the brute-force search for the random throws (cheaper; its minimum can
/// only be higher, which keeps the `plan ≤ brute + 1e-3` check sound).
const COARSE_SAMPLES: usize = 4_000;

fn planned(s: &Scenario) -> Box<Plan> {
    match s.plan() {
        PlanOutcome::Planned(p) => p,
        PlanOutcome::Infeasible(i) => panic!("{}: no plan: {}", s.name, i.summary),
    }
}

/// Sampled (contact, IK branch) candidates per hit time: two branches per contact sample.
fn candidates_per_hit_time(problem: &Problem) -> usize {
    let st = &problem.settings;
    let density = SamplingDensity {
        smooth: st.boundary_samples,
        per_edge: st.edge_samples,
        per_vertex: st.normals_per_vertex,
    };
    let samples: usize = problem
        .object
        .shape
        .as_shape()
        .patches()
        .iter()
        .map(|p| p.samples(&density).len())
        .sum();
    2 * samples
}

/// Fig. 6 settings: paper-ellipse at hit time 0.39 under a model and its fitted target.
fn fig6(model: ImpactModel, energy: EnergyModel, target: (f64, f64)) -> Scenario {
    let mut s = Scenario::builtin("paper-ellipse").unwrap();
    s.problem.settings.hit_time = Some(0.39);
    s.problem.settings.impact_model = model;
    s.problem.settings.energy_model = energy;
    s.problem.target = Vec2::new(target.0, target.1);
    s
}

/// The scenarios whose plans are checked in full: the built-ins, and Fig. 6 under both models.
fn checked_scenarios() -> Vec<Scenario> {
    let mut v: Vec<Scenario> = BUILTINS
        .iter()
        .map(|b| Scenario::builtin(b.name).unwrap())
        .collect();
    v.push(fig6(ImpactModel::Rigid, EnergyModel::Physical, (2.0, -0.2)));
    v.push(fig6(ImpactModel::Paper, EnergyModel::Paper, (2.0, -0.1)));
    v
}

#[test]
fn builtin_plans_are_physically_right() {
    for s in checked_scenarios() {
        let plan = planned(&s);
        if let Err(e) = verify_plan(&s, &plan) {
            panic!("{} (hit time {}): {e}", s.name, plan.hit_time);
        }
        let total: usize = plan.counts.counts.iter().sum();
        assert_eq!(
            total,
            candidates_per_hit_time(&s.problem),
            "{}: stage counts",
            s.name
        );
        assert!(plan.counts.feasible() >= 1);
    }
}

/// The acceptance check: the plan's energy is at most 1e-3 J above an independent
/// fine optimisation at the same hit time, and no random feasible state is lower.
#[test]
fn plan_energy_is_minimal_against_brute_force_at_the_same_hit_time() {
    for (i, s) in checked_scenarios().into_iter().enumerate() {
        let plan = planned(&s);
        let bf = brute_force(
            &s,
            &s.problem,
            plan.hit_time,
            FINE_SAMPLES,
            4,
            1000 + i as u64,
        );
        let (best, theta, theta_dot) = bf
            .best
            .unwrap_or_else(|| panic!("{}: brute force found nothing feasible", s.name));
        eprintln!(
            "{} hit {:.3}: plan {:.6} J at θ {:?} θ̇ {:?}; brute force {:.6} J at θ {:?} θ̇ {:?} ({} feasible states, {} random, min {:.6})",
            s.name, plan.hit_time, plan.energy, plan.theta, plan.theta_dot, best, theta, theta_dot,
            bf.feasible_states, bf.random_states, bf.random_min
        );
        assert!(
            plan.energy <= best + BRUTE_FORCE_TOL,
            "{}: plan {} vs brute force {best}",
            s.name,
            plan.energy
        );
        assert!(
            best - plan.energy <= BRUTE_FORCE_TOL,
            "{}: brute force {best} far above the plan {}",
            s.name,
            plan.energy
        );
        assert!(bf.random_states > 100, "{}: too few random states", s.name);
        assert!(
            plan.energy <= bf.random_min + RANDOM_STATE_TOL,
            "{}: a random feasible state has energy {} < plan {}",
            s.name,
            bf.random_min,
            plan.energy
        );
    }
}

/// Random throws near the built-in ones (throw position, velocity, spin and target perturbed):
/// every plan passes the full check, its energy is at most 1e-3 J above a brute-force search
/// at its hit time and below every random feasible state, and a decent fraction of the throws
/// plan at all. All failures are collected and reported together.
#[test]
fn random_throws_near_the_builtins_plan_correctly() {
    let mut rng = Pcg64Mcg::seed_from_u64(20240611);
    let mut tried = 0;
    let mut ok = 0;
    let mut failures: Vec<String> = Vec::new();
    for b in BUILTINS.iter() {
        for _ in 0..8 {
            let mut s = Scenario::builtin(b.name).unwrap();
            s.throw.position +=
                Vec2::new(rng.random_range(-0.08..0.08), rng.random_range(-0.08..0.08));
            s.throw.velocity += Vec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3));
            s.throw.angular_velocity += rng.random_range(-3.0..3.0);
            s.problem.target += Vec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.2..0.2));
            tried += 1;
            let PlanOutcome::Planned(plan) = s.plan() else {
                continue;
            };
            ok += 1;
            let label = format!(
                "{} #{tried} (throw {:?} {:?} spin {}, target {:?}, hit {})",
                b.name,
                s.throw.position.as_slice(),
                s.throw.velocity.as_slice(),
                s.throw.angular_velocity,
                s.problem.target.as_slice(),
                plan.hit_time
            );
            if let Err(e) = verify_plan(&s, &plan) {
                failures.push(format!("{label}: {e}"));
            }
            let bf = brute_force(
                &s,
                &s.problem,
                plan.hit_time,
                COARSE_SAMPLES,
                2,
                tried as u64,
            );
            if let Some((best, theta, _)) = bf.best {
                if plan.energy > best + BRUTE_FORCE_TOL {
                    failures.push(format!(
                        "{label}: plan energy {} J, brute force {best} J at θ {theta:?} (contact {:?})",
                        plan.energy, bf.best_contact
                    ));
                }
            }
            if plan.energy > bf.random_min + RANDOM_STATE_TOL {
                failures.push(format!(
                    "{label}: random feasible state {} J below the plan {} J",
                    bf.random_min, plan.energy
                ));
            }
        }
    }
    eprintln!("{ok} of {tried} perturbed throws planned");
    assert!(
        ok * 2 >= tried,
        "only {ok} of {tried} perturbed throws planned"
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Regression (found by the test above): a feasible range of contacts narrower than the
/// boundary sampling step. paper-ellipse, throw perturbed; at hit time 0.41 the contacts
/// s ∈ [6.0960, 6.1226] rad (branch α − β, the larger task root) are feasible down to
/// E = −5.2127 J, but the 96 samples (spacing 2π/96 = 0.065 rad, 6.0868 and 6.1523 around
/// it) miss the range, so the plan settles at +2.8814 J elsewhere. The checker accepts
/// at most 1e-3 J above a fine optimisation at the same hit time.
#[test]
fn planner_finds_feasible_contact_range_narrower_than_its_sampling_step() {
    let s = perturbed(
        "paper-ellipse",
        [1.4601547832979638, 0.7620428854838064],
        [-2.913692251382343, 0.9542992894707065],
        9.838749068137876,
        [2.0718386789551677, -0.10320327430434767],
        0.41,
    );
    let best = plan_matches_brute_force(&s, 0.41, 7);
    assert!(
        best < -5.21,
        "the brute force finds the narrow range: {best}"
    );
}

/// Plan `s` (its hit time fixed at `hit`), check the plan physically, and require its energy
/// within [`BRUTE_FORCE_TOL`] of a fine brute-force search at that hit time; the brute force's
/// best energy (J).
fn plan_matches_brute_force(s: &Scenario, hit: f64, seed: u64) -> f64 {
    let plan = planned(s);
    verify_plan(s, &plan).unwrap();
    let bf = brute_force(s, &s.problem, hit, FINE_SAMPLES, 0, seed);
    let (best, ..) = bf.best.unwrap();
    assert!(
        plan.energy <= best + BRUTE_FORCE_TOL,
        "plan energy {} J at θ {:?}; a feasible state at {best} J exists at contact {:?}",
        plan.energy,
        plan.theta,
        bf.best_contact
    );
    best
}

/// A perturbed throw with its hit time fixed.
fn perturbed(
    name: &str,
    pos: [f64; 2],
    vel: [f64; 2],
    spin: f64,
    target: [f64; 2],
    hit: f64,
) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    s.throw.position = Vec2::new(pos[0], pos[1]);
    s.throw.velocity = Vec2::new(vel[0], vel[1]);
    s.throw.angular_velocity = spin;
    s.problem.target = Vec2::new(target[0], target[1]);
    s.problem.settings.hit_time = Some(hit);
    s
}

/// Regression (found by the random throws): the end of a feasible range that lies between a
/// non-periodic patch's parameter end and its first sample is never refined. paper-polygon,
/// throw perturbed, hit time 0.47: on the vertex cone of patch 4 (normal angles
/// [2.6779, 3.9270] rad, samples from 2.7820) the contacts s ∈ [2.7808, 2.8045] are feasible,
/// cheapest at the lower end (E ≈ 2.304 J), which lies below the first sample; the plan stops
/// at 2.486 J.
#[test]
fn planner_refines_a_feasible_range_ending_before_the_first_sample() {
    let s = perturbed(
        "paper-polygon",
        [1.8453487896748841, 0.8637790738696413],
        [-2.826733655526008, 1.7442179584366682],
        7.762324774611255,
        [1.7140791322754978, -0.06567906945352472],
        0.47,
    );
    plan_matches_brute_force(&s, 0.47, 11);
}

/// Regression (found by the random throws): the other IK branch feasible only in a sliver
/// next to the refined end of a found range. paper-polygon, throw perturbed, hit time 0.44:
/// on patch 4 branch α + β is feasible up to s = 2.99417 (E = 6.789 J, the plan), while branch
/// α − β is feasible only for s ≈ 2.9934…2.9942, down to E ≈ 5.656 J; no sample sees it.
#[test]
fn planner_finds_the_other_branch_next_to_a_refined_range_end() {
    let s = perturbed(
        "paper-polygon",
        [1.9306579877254133, 0.8298227477898548],
        [-3.169302390085906, 1.7845182391609384],
        7.750567284785987,
        [1.733345508504344, 0.13689977198703326],
        0.44,
    );
    plan_matches_brute_force(&s, 0.44, 15);
}

/// Regression (found by a wider run of the random throws): a feasible range found by climbing
/// the margin between two infeasible samples must also have its energy minimised inside, not
/// only its ends taken. hexagon, throw perturbed, hit time 0.5152: on edge patch 11 the range
/// s ∈ [0.447, 0.553] is cheapest at s ≈ 0.4965 (E = 4.0168 J) while its ends cost ≈ 4.07 J.
#[test]
fn planner_minimises_energy_inside_a_range_found_by_margin_climbing() {
    let s = perturbed(
        "hexagon",
        [3.0536077109744935, 0.8471952910620898],
        [-5.324498757535218, 1.5653275621236906],
        2.405523398888825,
        [2.3101209377070573, -0.41197995614754496],
        0.5152,
    );
    plan_matches_brute_force(&s, 0.5152, 19);
}

/// Infeasible outcomes carry reason counts that sum to the sampled candidates: two IK
/// branches per contact sample per hit time in reach that the task-speed bound did not
/// prove infeasible (those are not sampled).
#[test]
fn infeasible_outcomes_count_every_sampled_candidate() {
    let mut cases: Vec<(&str, Scenario)> = Vec::new();
    let mut slow = Scenario::builtin("paper-ellipse").unwrap();
    slow.problem.arm.velocity_limits = [0.05, 0.05];
    cases.push(("joint speed limits 0.05 rad/s", slow));
    let mut weak = Scenario::builtin("paper-polygon").unwrap();
    weak.problem.arm.acceleration_limits = [0.5, 0.5];
    cases.push(("acceleration limits 0.5 rad/s²", weak));
    let mut early = Scenario::builtin("paper-ellipse").unwrap();
    early.problem.settings.hit_time = Some(0.3);
    cases.push(("fixed hit time 0.3 s", early));
    let mut far = Scenario::builtin("pingpong").unwrap();
    far.throw.position = Vec2::new(8.0, 3.0);
    far.throw.velocity = Vec2::new(1.0, 0.0);
    cases.push(("never in reach", far));
    for (what, s) in cases {
        let PlanOutcome::Infeasible(inf) = s.plan() else {
            panic!("{what}: expected no plan");
        };
        let total: usize = inf.counts.counts.iter().sum();
        assert!(
            inf.hit_times_proven_infeasible + inf.hit_times_proven_after_sampling
                <= inf.hit_times_in_reach,
            "{what}"
        );
        assert_eq!(
            total,
            (inf.hit_times_in_reach - inf.hit_times_proven_infeasible)
                * candidates_per_hit_time(&s.problem),
            "{what}: counts {:?} over {} hit times in reach",
            inf.counts.counts,
            inf.hit_times_in_reach
        );
        assert_eq!(inf.counts.feasible(), 0, "{what}");
        assert!(inf.hit_times_scanned >= inf.hit_times_in_reach);
        assert!(!inf.summary.is_empty());
        // The JSON reason names every stage with its count.
        let j = inf.to_json(&s.problem);
        assert_eq!(j["status"], "infeasible");
        let mut sum = 0;
        for st in Stage::ALL {
            sum += j["reason"][st.key()]
                .as_u64()
                .unwrap_or_else(|| panic!("{what}: reason lacks {}", st.key()))
                as usize;
        }
        assert_eq!(sum, total, "{what}: JSON reason counts");
        eprintln!(
            "{what}: {} over {} hit times in reach ({})",
            inf.counts.to_json(),
            inf.hit_times_in_reach,
            inf.summary
        );
    }
}

/// A swing problem built around a state that is feasible by construction: speeds and timings
/// inside their limits, Δθ from (27′); then a random line through that state.
fn swing_case() -> impl Strategy<Value = (Swing, f64)> {
    (
        (0.02..0.85f64, any::<bool>(), 0.05..5.0f64, any::<bool>()),
        (0.08..0.6f64, 0.0..1.0f64, 0.0..1.0f64, 0.0..0.3f64),
        (-3.0..3.0f64, -0.3..0.3f64, any::<bool>()),
    )
        .prop_map(
            |((w1, s1, w2, s2), (tau, f1, f2, spare), (l2, jitter, perturb))| {
                let w = [if s1 { w1 } else { -w1 }, if s2 { w2 } else { -w2 }];
                let dmax = [8.0, 60.0];
                let mut taus = [0.0; 2];
                for k in 0..2 {
                    let lo = w[k].abs() / dmax[k];
                    taus[k] = lo.min(tau) + (tau - lo.min(tau)) * [f1, f2][k];
                }
                let mut delta = [w[0] * (tau - taus[0] / 2.0), w[1] * (tau - taus[1] / 2.0)];
                if perturb {
                    delta[1] *= 1.0 + jitter;
                }
                let sw = Swing {
                    delta,
                    lambda: [w[1] - l2 * w[0], l2],
                    available: tau + spare,
                    omega: [0.85, 5.0],
                    delta_max: dmax,
                };
                (sw, w[0])
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// `SwingProblem::feasible_theta1_dot` against the constraints written out again: every
    /// interval end is tight, the union agrees with a dense grid, and `timing` picks τ₁ at the
    /// middle of (31) with τ and τ₂ from (27′).
    #[test]
    fn feasible_theta1_dot_intervals_are_exact_and_tight((sw, w1) in swing_case()) {
        let lib = SwingProblem {
            delta_theta: sw.delta,
            start_velocity: [0.0; 2],
            line: VelocityLine { lambda1: sw.lambda[0], lambda2: sw.lambda[1] },
            time_available: sw.available,
            velocity_limits: sw.omega,
            acceleration_limits: sw.delta_max,
        };
        let ivs: Vec<(f64, f64)> = lib.feasible_theta1_dot().iter().map(|i| (i.lo, i.hi)).collect();
        for &(a, b) in &ivs {
            if let Err(e) = check_interval_tight(&sw, a, b) {
                return Err(TestCaseError::fail(e));
            }
        }
        if let Err(e) = check_intervals_dense(&sw, &ivs, 2000) {
            return Err(TestCaseError::fail(e));
        }
        // The state the case was built around is feasible, so it lies in an interval (unless it
        // sits within rounding of an end).
        if sw.feasible(w1) && sw.feasible(w1 - 1e-7) && sw.feasible(w1 + 1e-7) {
            prop_assert!(ivs.iter().any(|&(a, b)| w1 >= a && w1 <= b), "{w1} feasible but not in {ivs:?}");
            let t = lib.timing(w1).expect("feasible state has a timing");
            let (lo, hi) = sw.tau1_window(w1);
            prop_assert!((t.tau1 - 0.5 * (lo + hi)).abs() <= 1e-12);
            let t1 = sw.delta[0] / w1;
            let t2 = sw.delta[1] / sw.w2(w1);
            prop_assert!((t.tau - (t1 + 0.5 * t.tau1)).abs() <= 1e-12);
            prop_assert!((t.tau2 - (t.tau1 + 2.0 * (t1 - t2))).abs() <= 1e-12);
            prop_assert!(t.tau <= sw.available + 1e-12);
        }
    }
}
