//! The uncertainty propagation (issue 9 item 1): the dual-number Jacobian against central
//! finite differences of the same nonlinear forward model, the mean against the plan, and the
//! success probability against a Monte Carlo of the nonlinear forward model.

use batting::math::{rotation, Vec2};
use batting::planner::{Plan, PlanOutcome};
use batting::scenario::Scenario;
use batting::uncertainty::forward::BodyContact;
use batting::uncertainty::{
    forecast, forward_model, linearise, Belief, Source, Uncertainty, SOURCES,
};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

const BUILTINS: [&str; 4] = ["paper-ellipse", "paper-polygon", "pingpong", "hexagon"];

fn plan_of(name: &str) -> (Scenario, Plan) {
    let s = Scenario::builtin(name).unwrap();
    match s.plan() {
        PlanOutcome::Planned(p) => (s, *p),
        PlanOutcome::Infeasible(i) => panic!("{name}: {}", i.summary),
    }
}

/// A belief with friction, drag and lift, so that every branch of the model is exercised.
fn rich_belief() -> Belief {
    Belief {
        friction: 0.25,
        drag: 0.13,
        magnus: 0.01,
        face_offset: 0.004,
    }
}

/// Finite-difference steps per source: ~1e-5 of each source's natural scale, where the
/// truncation error (h²) and the rounding error (1e-16/h, the root solves converge to
/// ~1e-15) are both below 1e-9 relative.
fn step(source: Source) -> f64 {
    match source {
        Source::ObjectX | Source::ObjectY => 1e-6,
        Source::ObjectVx | Source::ObjectVy => 1e-5,
        Source::ObjectAngle | Source::Theta1 | Source::Theta2 | Source::BatAngle => 1e-6,
        Source::ObjectSpin => 1e-4,
        Source::Theta1Dot | Source::Theta2Dot => 1e-5,
        Source::HitTime => 1e-7,
        _ => 1e-6,
    }
}

#[test]
fn jacobian_matches_central_finite_differences() {
    for name in BUILTINS {
        let (s, plan) = plan_of(name);
        for belief in [Belief::default(), rich_belief()] {
            let model = forward_model(&s.problem, &plan, &belief);
            let (_, jac) = linearise(&model).unwrap_or_else(|| panic!("{name}: no landing"));
            for (k, source) in Source::ALL.iter().enumerate() {
                let h = step(*source);
                let at = |sign: f64| {
                    let mut x = [0.0; SOURCES];
                    x[k] = sign * h;
                    let l = model.landing(&x).unwrap();
                    [l.miss.x, l.miss.y, l.bat_distance]
                };
                let (plus, minus) = (at(1.0), at(-1.0));
                for r in 0..3 {
                    let fd = (plus[r] - minus[r]) / (2.0 * h);
                    let ad = jac[(r, k)];
                    assert!(
                        (fd - ad).abs() <= 1e-5 * (1.0 + ad.abs()),
                        "{name} {belief:?} {}: row {r}: dual {ad} vs finite difference {fd}",
                        source.key()
                    );
                }
            }
        }
    }
}

#[test]
fn the_mean_is_the_plans_own_landing_under_the_planners_model() {
    for name in BUILTINS {
        let (s, plan) = plan_of(name);
        let model = forward_model(&s.problem, &plan, &Belief::default());
        let l = model.landing(&[0.0f64; SOURCES]).unwrap();
        assert!(l.contact_time.abs() < 1e-12, "{name}: {}", l.contact_time);
        assert!((l.bat_distance - plan.bat_distance).abs() < 1e-9, "{name}");
        let miss = l.miss.x.hypot(l.miss.y);
        assert!((miss - plan.miss_distance).abs() < 1e-9, "{name}: {miss}");
        assert!(
            (l.flight_time - (plan.arrival_time - plan.hit_time)).abs() < 1e-9,
            "{name}"
        );
        // A belief the planner does not share moves the landing off the target.
        let other = forward_model(&s.problem, &plan, &rich_belief())
            .landing(&[0.0f64; SOURCES])
            .unwrap();
        assert!(other.miss.x.hypot(other.miss.y) > 1e-3, "{name}");
    }
}

/// Draws of the sources from the uncertainty's covariance (Cholesky factor).
fn draws(u: &Uncertainty, n: usize, seed: u64) -> Vec<[f64; SOURCES]> {
    let sigma = u.source_covariance();
    // Sources without spread make Σ singular: factor Σ + εI, ε far below every variance used.
    let chol = (sigma + nalgebra::SMatrix::<f64, SOURCES, SOURCES>::identity() * 1e-30)
        .cholesky()
        .unwrap();
    let l = chol.l();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let z =
                nalgebra::SVector::<f64, SOURCES>::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let x = l * z;
            std::array::from_fn(|k| x[k])
        })
        .collect()
}

#[test]
fn success_probability_matches_a_monte_carlo_of_the_nonlinear_model() {
    const N: usize = 6000;
    // Linearisation error allowed on top of the Monte Carlo's 4σ: the landing is nearly
    // linear over the spreads used (curvature terms are ~1 % of the spread).
    const LINEARISATION: f64 = 0.02;
    let mut cases = Vec::new();
    for name in BUILTINS {
        cases.push((name, Uncertainty::default()));
    }
    let mut rich = Uncertainty {
        friction_std: 0.05,
        drag_std: 0.013,
        magnus_std: 0.0015,
        belief: rich_belief(),
        ..Uncertainty::default()
    };
    rich.success_radius = 0.15;
    cases.push(("pingpong", rich));
    for (name, u) in cases {
        let (s, plan) = plan_of(name);
        let f = forecast(&s.problem, &plan, &u).unwrap();
        let model = forward_model(&s.problem, &plan, &u.belief);
        let arm = &s.problem.arm;
        let mut hits = 0usize;
        let mut misses = Vec::new();
        for x in draws(&u, N, 7) {
            // The landing covariance is the face contact's, wherever it falls.
            if let Some(l) = model.landing(&x) {
                misses.push([l.miss.x, l.miss.y]);
            }
            if model
                .landing_with_ends(&x)
                .is_some_and(|l| l.succeeds(arm, u.success_radius))
            {
                hits += 1;
            }
        }
        let p_mc = hits as f64 / N as f64;
        let p = f.success_probability;
        let mc_std = (p * (1.0 - p) / N as f64).sqrt();
        assert!(
            (p_mc - p).abs() <= 4.0 * mc_std + LINEARISATION,
            "{name}: forecast {p}, Monte Carlo {p_mc}"
        );
        // The landing covariance: the trace agrees to 10 %.
        let n = misses.len() as f64;
        let mean = misses
            .iter()
            .fold([0.0; 2], |a, m| [a[0] + m[0] / n, a[1] + m[1] / n]);
        let trace: f64 = misses
            .iter()
            .map(|m| (m[0] - mean[0]).powi(2) + (m[1] - mean[1]).powi(2))
            .sum::<f64>()
            / (n - 1.0);
        let predicted = f.landing_covariance.trace();
        assert!(
            (trace / predicted - 1.0).abs() < 0.1,
            "{name}: landing variance {trace} vs predicted {predicted}"
        );
        println!("{name}: forecast {p:.4}, Monte Carlo {p_mc:.4}, variance {trace:.3e} vs {predicted:.3e}");
    }
}

#[test]
fn more_uncertainty_never_raises_a_centred_plans_probability() {
    let (s, plan) = plan_of("pingpong");
    let mut last = 1.0;
    for scale in [0.5, 1.0, 2.0, 4.0] {
        let mut u = Uncertainty::default();
        u.object_covariance *= scale * scale;
        u.theta_std = u.theta_std.map(|v| v * scale);
        u.restitution_std *= scale;
        let p = forecast(&s.problem, &plan, &u).unwrap().success_probability;
        // Within two quadrature errors (the bat's integral is exact to 1e-8).
        assert!(p <= last + 2e-8, "scale {scale}: {p} > {last}");
        last = p;
    }
    // No uncertainty at all: a plan through the target, well inside the bat, surely succeeds.
    let none = Uncertainty {
        object_covariance: Default::default(),
        theta_std: [0.0; 2],
        theta_dot_std: [0.0; 2],
        hit_time_std: 0.0,
        restitution_std: 0.0,
        mass_std: 0.0,
        inertia_std: 0.0,
        bat_angle_std: 0.0,
        ..Uncertainty::default()
    };
    let f = forecast(&s.problem, &plan, &none).unwrap();
    assert_eq!(f.success_probability, 1.0);
    assert_eq!(f.landing_covariance, nalgebra::Matrix2::zeros());
}

#[test]
fn uncertainty_section_is_validated_and_documented_defaults_apply() {
    let base = Scenario::builtin("pingpong").unwrap().spec;
    let mut spec = base.clone();
    spec.uncertainty.restitution_std = Some(-0.1);
    let err = Scenario::from_spec(spec).unwrap_err().to_string();
    assert!(err.contains("uncertainty.restitution_std"), "{err}");
    let mut spec = base.clone();
    let mut m = [[0.0; 6]; 6];
    m[0][1] = 1e-4;
    spec.uncertainty.object_covariance = Some(m);
    let err = Scenario::from_spec(spec).unwrap_err().to_string();
    assert!(err.contains("symmetric"), "{err}");
    let mut spec = base.clone();
    spec.uncertainty.success_radius = Some(0.0);
    assert!(Scenario::from_spec(spec).is_err());
    let text = format!(
        "{}\n[uncertainty]\nbogus = 1\n",
        batting::scenario::BUILTINS[2].toml
    );
    let err = Scenario::from_toml(&text).unwrap_err().to_string();
    assert!(err.contains("bogus"), "{err}");
    let text = format!(
        "{}\n[uncertainty]\nobject_std = [0.001, 0.001, 0.01, 0.01, 0.0, 0.0]\nsuccess_radius = 0.05\n",
        batting::scenario::BUILTINS[2].toml
    );
    let s = Scenario::from_toml(&text).unwrap();
    assert_eq!(s.problem.settings.uncertainty.success_radius, 0.05);
    assert_eq!(
        s.problem.settings.uncertainty.object_covariance[(2, 2)],
        1e-4
    );
    assert_eq!(
        s.problem.settings.uncertainty.theta_std,
        Uncertainty::default().theta_std
    );
    assert_eq!(
        Scenario::builtin("pingpong")
            .unwrap()
            .problem
            .settings
            .uncertainty,
        Uncertainty::default()
    );
}

#[test]
fn a_polygons_angle_is_integrated_where_its_landing_is_not_linear() {
    // The lab's hexagon: the EKF's angle at the hit is uncertain by ~0.12 rad and its spin
    // moves with it (README "Success probability"), over which a vertex's lever arm turns far
    // from linearly. The forecast must agree with a Monte Carlo of the nonlinear model whose
    // contact is the vertex the turned polygon presents to the bat.
    let (p, p_mc, _) = hexagon_against_monte_carlo(0.1);
    println!("hexagon, angle std 0.12 rad: forecast {p:.4}, Monte Carlo {p_mc:.4}");
}

#[test]
fn a_contact_past_the_bats_end_is_the_ends_corner_on_the_polygons_edge() {
    // Half the hexagon's contacts fall past the bat's tip; there its corner meets the
    // hexagon's edge, whose normal is turned from the face's, so those throws land far from
    // the target. Over a radius of 0.6 m a fifth of all draws succeed that way: the forecast's
    // end mode (the end's landing linearised where that mode happens) must agree with the
    // Monte Carlo of the nonlinear model with the end's contact, and without it would fall short.
    const RADIUS: f64 = 1.0;
    let (p, p_mc, p_end) = hexagon_against_monte_carlo(RADIUS);
    println!("hexagon, r = {RADIUS} m: forecast {p:.4}, Monte Carlo {p_mc:.4} (at the bat's ends {p_end:.4})");
    // Above the agreement's tolerance (4σ + 0.01 ≈ 0.036 here): dropping the ends would fail.
    assert!(p_end > 0.04, "the ends' share {p_end} tests nothing");
}

/// The hexagon's forecast with the lab's angle and spin spreads and success radius `radius`
/// (m) against a 6000-draw Monte Carlo of the nonlinear model (the turned polygon's vertex,
/// the bat's ends): the forecast, the Monte Carlo and its share at the bat's ends; asserts
/// agreement within 4σ + 0.01.
fn hexagon_against_monte_carlo(radius: f64) -> (f64, f64, f64) {
    const N: usize = 6000;
    let (s, plan) = plan_of("hexagon");
    let mut u = Uncertainty {
        success_radius: radius,
        ..Uncertainty::default()
    };
    let (angle_std, spin_std, rho) = (0.12, 0.28, 0.9);
    u.object_covariance[(4, 4)] = angle_std * angle_std;
    u.object_covariance[(5, 5)] = spin_std * spin_std;
    u.object_covariance[(4, 5)] = rho * angle_std * spin_std;
    u.object_covariance[(5, 4)] = rho * angle_std * spin_std;
    let f = forecast(&s.problem, &plan, &u).unwrap();
    let model = forward_model(&s.problem, &plan, &u.belief);
    let vertices: Vec<Vec2> = s.problem.object.shape.as_shape().vertices();
    let arm = &s.problem.arm;
    let (mut hits, mut end_hits) = (0usize, 0usize);
    for x in draws(&u, N, 11) {
        let turn = rotation(plan.object_at_impact.angle + x[4]);
        let height = |v: &Vec2| plan.contact_normal.dot(&(turn * v));
        let vertex = vertices
            .iter()
            .min_by(|a, b| height(a).total_cmp(&height(b)))
            .unwrap();
        let mut m = model.clone();
        m.contact = BodyContact::Fixed(*vertex);
        let Some(l) = m.landing_with_ends(&x) else {
            continue;
        };
        if l.succeeds(arm, u.success_radius) {
            hits += 1;
            end_hits += usize::from(l.end.is_some());
        }
    }
    let p_mc = hits as f64 / N as f64;
    let p = f.success_probability;
    let mc_std = (p * (1.0 - p) / N as f64).sqrt();
    let p_end = end_hits as f64 / N as f64;
    // The quadrature's own error (nine nodes, a linearisation about each) is well below 0.01.
    assert!(
        (p_mc - p).abs() <= 4.0 * mc_std + 0.01,
        "r = {radius}: forecast {p}, Monte Carlo {p_mc} (at the ends {p_end})"
    );
    (p, p_mc, p_end)
}
