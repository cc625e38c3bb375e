//! Diagnostic (issue 9): each lab-world trial's forecast against the truth. For the executed
//! plan it rebuilds the perturbation `x` of every source that the trial's true world and the
//! arm's execution realised, and prints one JSON line per trial: the realised landing offset,
//! the forecast's mean, its linear prediction `m̄ + J x`, the nonlinear forward model at `x`,
//! and the forward model with one group of sources at a time.
//!
//! `cargo run --release -p batting-sim --example forecast_truth -- OBJECT POLICY N [SEED]`

use batting::scenario::Scenario;
use batting::uncertainty::{forward_model, Source, SOURCES};
use batting_sim::trial::{execute_swing, fly, plan, sense, strike, throw, Experiment};
use batting_sim::{lab::TrialWorld, trial_seed, Policy, SimSettings};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::json;

/// Draws per trial of the nonlinear Monte Carlo of the forecast's own sources.
const DRAWS: usize = 400;

/// The std of source `k` the forecast used (the object's from its covariance at the hit).
fn u_k_std(fc: &batting::uncertainty::Forecast, k: usize) -> f64 {
    if k < 6 {
        fc.object_covariance[(k, k)].sqrt()
    } else {
        let j2 = fc.jacobian[(0, k)].powi(2) + fc.jacobian[(1, k)].powi(2);
        if j2 > 0.0 {
            (fc.variance_by_source[k] / j2).sqrt()
        } else {
            0.0
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let object = args.get(1).map_or("hexagon", |s| s.as_str());
    let policy = Policy::parse(args.get(2).map_or("paper", |s| s.as_str())).expect("policy");
    let n: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100);
    let master: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let settings = SimSettings {
        policy,
        ..SimSettings::default()
    };
    let exp = Experiment::new(&Scenario::builtin(object).expect("object"), settings).expect("exp");
    for index in 0..n {
        let seed = trial_seed(master, index);
        let Ok(world) = TrialWorld::new(&exp, seed) else {
            continue;
        };
        let thrown = throw(&exp, seed, world.aero);
        let flight = &thrown.flight;
        if thrown.closest_to_j1 > exp.reach {
            continue;
        }
        let frames = sense(&exp, seed, flight, &world);
        let planned = plan(&exp, &world, flight, &frames, false);
        let Some(exec) = planned.executed else {
            continue;
        };
        let Some(fc) = exec.forecast.clone() else {
            continue;
        };
        let p = &exec.plan;
        let executed = execute_swing(&exp, seed, p, &exec.swing, flight);
        let Some(struck) = strike(&exp, &world, flight, &executed, p) else {
            continue;
        };
        let flown = fly(&exp, &world, &struck);
        let landing = flown.flight.state_at(flown.arrival_time).position - exp.problem.target;
        // The realised perturbation of every source.
        let t = &world.truth;
        let u = &exp.problem.settings.uncertainty;
        let truth_at_hit = flight.state_at(p.hit_time);
        let o = &p.object_at_impact;
        let est = exec.estimate.as_ref();
        let drag_belief = est
            .map(|e| e.drag_coefficient)
            .unwrap_or(exp.belief_aero.drag);
        let mut x = [0.0; SOURCES];
        x[0] = truth_at_hit.position.x - o.position.x;
        x[1] = truth_at_hit.position.y - o.position.y;
        x[2] = truth_at_hit.velocity.x - o.velocity.x;
        x[3] = truth_at_hit.velocity.y - o.velocity.y;
        x[4] = truth_at_hit.angle - o.angle;
        x[5] = truth_at_hit.angular_velocity - o.angular_velocity;
        let r = &executed.record;
        x[6] = r.theta_error[0] + world.bat_offsets[0];
        x[7] = r.theta_error[1] + world.bat_offsets[1];
        x[8] = r.theta_dot_error[0];
        x[9] = r.theta_dot_error[1];
        x[11] = t.restitution - exp.problem.restitution;
        x[12] = t.friction - u.belief.friction;
        x[13] = t.drag_coefficient - drag_belief;
        x[14] = t.magnus_coefficient - exp.belief_aero.magnus;
        x[15] = t.mass / exp.problem.object.mass - 1.0;
        x[16] = t.inertia / exp.problem.object.inertia - 1.0;
        let mut belief = u.belief;
        belief.drag = drag_belief;
        belief.magnus = exp.belief_aero.magnus;
        let model = forward_model(&exp.problem, p, &belief);
        let at = |y: &[f64; SOURCES]| model.landing(y).map(|l| [l.miss.x, l.miss.y]);
        let mut linear = [fc.mean_miss.x, fc.mean_miss.y];
        for (k, xk) in x.iter().enumerate() {
            linear[0] += fc.jacobian[(0, k)] * xk;
            linear[1] += fc.jacobian[(1, k)] * xk;
        }
        let groups: [(&str, &[usize]); 5] = [
            ("object", &[0, 1, 2, 3, 4, 5]),
            ("arm", &[6, 7, 8, 9, 10, 17]),
            ("impact", &[11, 12, 15, 16]),
            ("air", &[13, 14]),
            ("angle", &[4, 5]),
        ];
        let mut by_group = serde_json::Map::new();
        for (name, ks) in groups {
            let mut y = [0.0; SOURCES];
            for &k in ks {
                y[k] = x[k];
            }
            by_group.insert(name.to_string(), json!(at(&y)));
        }
        // The nonlinear model's success over draws of the forecast's sources, the contact
        // the vertex the turned polygon presents to the bat (as the world's).
        let mut used = u.clone();
        used.object_covariance = fc.object_covariance;
        if let Some(e) = est {
            used.drag_std = e.drag_coefficient_std;
        }
        let sigma = used.source_covariance()
            + nalgebra::SMatrix::<f64, SOURCES, SOURCES>::identity() * 1e-30;
        let l = sigma.cholesky().expect("covariance").l();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(index);
        let vertices: Vec<batting::math::Vec2> = exp.problem.object.shape.as_shape().vertices();
        let mut hits = 0;
        let (mut switched, mut switched_hits, mut fixed_hits) = (0, 0, 0);
        let planned_vertex = match model.contact {
            batting::uncertainty::forward::BodyContact::Fixed(v) => Some(v),
            _ => None,
        };
        for _ in 0..DRAWS {
            let zv =
                nalgebra::SVector::<f64, SOURCES>::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let y = l * zv;
            let y: [f64; SOURCES] = std::array::from_fn(|k| y[k]);
            let mut m = model.clone();
            if !vertices.is_empty() {
                let turn = batting::math::rotation(p.object_at_impact.angle + y[4]);
                if let Some(v) = vertices.iter().min_by(|a, b| {
                    let h = |v: &batting::math::Vec2| p.contact_normal.dot(&(turn * v));
                    h(a).total_cmp(&h(b))
                }) {
                    m.contact = batting::uncertainty::forward::BodyContact::Fixed(*v);
                    if planned_vertex.is_some_and(|pv| (pv - v).norm() > 1e-9) {
                        switched += 1;
                    }
                }
            }
            let arm = &exp.problem.arm;
            let good = |l: Option<batting::uncertainty::forward::Landing<f64>>| {
                l.is_some_and(|l| {
                    l.bat_distance > arm.l2
                        && l.bat_distance <= arm.l2 + arm.lb
                        && l.miss.x.hypot(l.miss.y) < used.success_radius
                })
            };
            let was_switched = match (&m.contact, planned_vertex) {
                (batting::uncertainty::forward::BodyContact::Fixed(v), Some(pv)) => {
                    (pv - v).norm() > 1e-9
                }
                _ => false,
            };
            if good(m.landing(&y)) {
                hits += 1;
                if was_switched {
                    switched_hits += 1;
                }
            }
            if good(model.landing(&y)) {
                fixed_hits += 1;
            }
        }
        let names: Vec<&str> = Source::ALL.iter().map(|s| s.key()).collect();
        println!(
            "{}",
            json!({
                "index": index,
                "p": exec.success_probability,
                "p_mc": hits as f64 / DRAWS as f64,
                "p_mc_fixed": fixed_hits as f64 / DRAWS as f64,
                "mc_switched": switched as f64 / DRAWS as f64,
                "mc_switched_hits": switched_hits as f64 / DRAWS as f64,
                "landing": [landing.x, landing.y],
                "mean": [fc.mean_miss.x, fc.mean_miss.y],
                "linear": linear,
                "nonlinear": at(&x),
                "groups": by_group,
                "x": x.to_vec(),
                "jacobian": [(0..SOURCES).map(|k| fc.jacobian[(0, k)]).collect::<Vec<_>>(), (0..SOURCES).map(|k| fc.jacobian[(1, k)]).collect::<Vec<_>>()],
                "std": (0..SOURCES).map(|k| u_k_std(&fc, k)).collect::<Vec<_>>(),
                "sources": names,
                "cov": [[fc.landing_covariance[(0, 0)], fc.landing_covariance[(0, 1)]], [fc.landing_covariance[(1, 0)], fc.landing_covariance[(1, 1)]]],
                "contact_feature": format!("{:?}", struck.contact.feature),
            })
        );
    }
}
