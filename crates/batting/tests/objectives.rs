//! Planner objectives (issue 9 item 2): `energy` is the paper's plan unchanged, `probability`
//! is never less likely than it, `energy_within` is the least energy above its threshold.

use batting::planner::{Plan, PlanOutcome};
use batting::scenario::Scenario;
use batting::uncertainty::{forecast, Objective, ObjectiveKind};

const BUILTINS: [&str; 4] = ["paper-ellipse", "paper-polygon", "pingpong", "hexagon"];

fn planned(s: &Scenario) -> Plan {
    match s.plan() {
        PlanOutcome::Planned(p) => *p,
        PlanOutcome::Infeasible(i) => panic!("{}: {}", s.name, i.summary),
    }
}

fn probability(s: &Scenario, p: &Plan) -> f64 {
    forecast(&s.problem, p, &s.problem.settings.uncertainty)
        .unwrap()
        .success_probability
}

fn with(name: &str, objective: Objective) -> Scenario {
    let mut s = Scenario::builtin(name).unwrap();
    s.problem.settings.objective = objective;
    s
}

/// A plan is a plan: the swing is feasible at its θ̇ and the flight passes through the target.
fn assert_valid(name: &str, p: &Plan) {
    assert!(
        p.miss_distance < 1e-9,
        "{name}: misses by {}",
        p.miss_distance
    );
    let th1 = p.theta_dot[0];
    assert!(
        p.feasible_theta1_dot
            .iter()
            .any(|iv| iv.lo <= th1 && th1 <= iv.hi),
        "{name}: θ̇₁ {th1} outside {:?}",
        p.feasible_theta1_dot
    );
    assert!(p.motion_start_time >= -1e-12);
}

#[test]
fn probability_objective_is_never_less_likely_than_the_energy_plan() {
    for name in BUILTINS {
        let energy = Scenario::builtin(name).unwrap();
        let e_plan = planned(&energy);
        let likely = with(name, Objective::Probability);
        let p_plan = planned(&likely);
        assert_valid(name, &p_plan);
        let (pe, pp) = (probability(&energy, &e_plan), probability(&likely, &p_plan));
        assert!(pp >= pe - 1e-12, "{name}: {pp} < {pe}");
        // Least energy is least energy: the probability plan never costs less.
        assert!(p_plan.energy >= e_plan.energy - 1e-9, "{name}");
    }
    // Where the energy plan strikes at the bat's tip (half the throws meet its end), the
    // probability objective moves the contact inward.
    let e = planned(&Scenario::builtin("hexagon").unwrap());
    let s = with("hexagon", Objective::Probability);
    let p = planned(&s);
    assert!(probability(&s, &p) > probability(&s, &e) + 0.1);
}

#[test]
fn energy_within_takes_the_least_energy_above_its_threshold() {
    let name = "hexagon";
    let base = Scenario::builtin(name).unwrap();
    let e_plan = planned(&base);
    let pe = probability(&base, &e_plan);
    let best = planned(&with(name, Objective::Probability));
    let pmax = probability(&base, &best);
    // A threshold the energy plan meets: the energy plan itself.
    let s = with(
        name,
        Objective::EnergyWithin {
            min_probability: pe - 1e-3,
        },
    );
    assert_eq!(planned(&s), e_plan);
    // Between: a plan at least that likely, costing at least the energy plan and at most the
    // most likely plan.
    let mid = 0.5 * (pe + pmax);
    let s = with(
        name,
        Objective::EnergyWithin {
            min_probability: mid,
        },
    );
    let p = planned(&s);
    assert_valid(name, &p);
    assert!(probability(&s, &p) >= mid);
    assert!(p.energy >= e_plan.energy - 1e-9 && p.energy <= best.energy + 1e-9);
    // Above anything found: no plan, and the reason says how likely the best was.
    let s = with(
        name,
        Objective::EnergyWithin {
            min_probability: 0.999,
        },
    );
    match s.plan() {
        PlanOutcome::Infeasible(i) => assert!(i.summary.contains("0.999"), "{}", i.summary),
        PlanOutcome::Planned(p) => panic!("planned with {}", probability(&s, &p)),
    }
}

#[test]
fn objective_settings_are_validated_by_name() {
    let base = Scenario::builtin("pingpong").unwrap().spec;
    let mut spec = base.clone();
    spec.planner.min_probability = Some(0.5);
    let err = Scenario::from_spec(spec).unwrap_err().to_string();
    assert!(err.contains("planner.min_probability"), "{err}");
    let mut spec = base.clone();
    spec.planner.objective = Some(ObjectiveKind::EnergyWithin);
    spec.planner.min_probability = Some(1.5);
    let err = Scenario::from_spec(spec).unwrap_err().to_string();
    assert!(err.contains("planner.min_probability"), "{err}");
    let mut spec = base;
    spec.planner.objective = Some(ObjectiveKind::EnergyWithin);
    let s = Scenario::from_spec(spec).unwrap();
    assert_eq!(
        s.problem.settings.objective,
        Objective::EnergyWithin {
            min_probability: 0.5
        }
    );
    let text = format!(
        "{}\n[planner]\nobjective = \"probability\"\n",
        batting::scenario::BUILTINS[1].toml
    );
    let s = Scenario::from_toml(&text).unwrap();
    assert_eq!(s.problem.settings.objective, Objective::Probability);
    assert!(ObjectiveKind::parse("fastest").is_err());
}

/// The fast ranking of the θ̇₁ refinement (`Ranking::Fast`: its golden section on the linear
/// forecast) picks the full ranking's plan (every trial point with the polygon's angle
/// quadrature), or one as likely to within the search's tie, on the built-in throws and on
/// the polygons under the lab's angle uncertainty (σ ≈ 0.12 rad at the hit) with the object's
/// covariance scaled, each with every hit time free and at fixed hit times (as the loop plans).
#[test]
fn fast_ranking_picks_the_full_rankings_plans() {
    use batting::uncertainty::objective::{
        plan_with_objective_ranked, Ranking, SEARCH_PROBABILITY_TIE,
    };
    let mut cases = Vec::new();
    for name in BUILTINS {
        cases.push((name.to_string(), with(name, Objective::Probability)));
    }
    for name in ["hexagon", "paper-polygon"] {
        let hit = planned(&Scenario::builtin(name).unwrap()).hit_time;
        for (scale, angle_std, dt) in [
            (1.0, 0.12, None),
            (0.5, 0.12, Some(0.0)),
            (2.0, 0.12, Some(-0.01)),
            (1.0, 0.06, Some(0.01)),
            (3.0, 0.2, Some(0.0)),
        ] {
            let mut s = with(name, Objective::Probability);
            let u = &mut s.problem.settings.uncertainty;
            u.object_covariance *= scale * scale;
            u.object_covariance[(4, 4)] = angle_std * angle_std;
            s.problem.settings.hit_time = dt.map(|d| hit + d);
            cases.push((format!("{name} ×{scale} σθ {angle_std} dt {dt:?}"), s));
        }
    }
    let (mut same, mut both) = (0, 0);
    for (label, s) in &cases {
        let u = &s.problem.settings.uncertainty;
        let plan = |ranking| match plan_with_objective_ranked(
            &s.problem,
            &s.throw,
            s.throw_time,
            u,
            ranking,
        ) {
            PlanOutcome::Planned(p) => Some(*p),
            PlanOutcome::Infeasible(_) => None,
        };
        let (full, fast) = match (plan(Ranking::Full), plan(Ranking::Fast)) {
            (Some(full), Some(fast)) => (full, fast),
            (full, fast) => {
                assert_eq!(full.is_some(), fast.is_some(), "{label}");
                continue;
            }
        };
        both += 1;
        let (pf, pq) = (probability(s, &full), probability(s, &fast));
        assert_valid(label, &fast);
        assert!(
            pq >= pf - SEARCH_PROBABILITY_TIE,
            "{label}: fast {pq} against full {pf}"
        );
        if fast == full {
            same += 1;
        } else {
            eprintln!(
                "{label}: fast θ̇₁ {} P {pq}, full θ̇₁ {} P {pf}",
                fast.theta_dot[0], full.theta_dot[0]
            );
        }
        // A ball's and an ellipse's forecast has no angle quadrature: both rankings are one.
        if !name_is_polygon(label) {
            assert_eq!(fast, full, "{label}");
        }
    }
    eprintln!("{same} of {both} plans identical ({} cases)", cases.len());
    assert!(both * 2 >= cases.len(), "{both} of {} planned", cases.len());
    assert!(same * 4 >= both * 3, "{same} of {both}");
}

fn name_is_polygon(label: &str) -> bool {
    label.starts_with("hexagon") || label.starts_with("paper-polygon")
}
