//! Diagnostic (issue 9): each lab-world trial's forecast against the truth. For the executed
//! plan it rebuilds the perturbation `x` of every source that the trial's true world and the
//! arm's execution realised, and prints one JSON line per trial: the realised landing offset,
//! the forecast's mean, its linear prediction `m̄ + J x`, the nonlinear forward model at `x`,
//! and the forward model with one group of sources at a time.
//!
//! `cargo run --release -p batting-sim --example forecast_truth -- OBJECT POLICY N [SEED]`
//!
//! Each line also has the true contact (`contact_feature`, `bat_distance`, `line_contact`, the
//! turn of its normal from the planned one `normal_turn`, rad) beside the forward model's
//! contact at `x` (`model_bat_distance`) and the forecast's (`forecast_bat_distance`: mean,
//! std). Options, by environment variable:
//! - `FT_SAMPLES=1`: every Monte Carlo draw's `[[m_x, m_y, a], angle, restitution]` (`samples`);
//! - `FT_CONDITIONAL=1`: `conditional`, the success share with each group of sources held at
//!   its realised value and the others drawn conditional on it ([`conditional_success`]);
//!   `FT_CONDITIONAL=loo`: the other way round (the group drawn, every other source held);
//!   `FT_MAX_P=P`: only for plans forecast below `P`;
//! - `FT_DRAWS=N`: draws of the per-trial Monte Carlo (default [`DRAWS`]).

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
        // Wrapped to (−π, π]: a turn of 2π is the same body.
        let turn = truth_at_hit.angle - o.angle;
        x[4] = turn - std::f64::consts::TAU * (turn / std::f64::consts::TAU).round();
        x[5] = truth_at_hit.angular_velocity - o.angular_velocity;
        let r = &executed.record;
        x[6] = r.theta_error[0] + world.bat_offsets[0];
        x[7] = r.theta_error[1] + world.truth.arm.joint_offsets[1];
        x[17] = world.truth.arm.bat_mount_error;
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
        let mut samples = Vec::new();
        // The model at draw `y`: the vertex the polygon turned by the angle error presents to
        // the bat (the least along the planned normal), and whether it is another vertex.
        let turned_model = |y: &[f64; SOURCES]| {
            let mut m = model.clone();
            let mut other = false;
            if !vertices.is_empty() {
                let turn = batting::math::rotation(p.object_at_impact.angle + y[4]);
                if let Some(v) = vertices.iter().min_by(|a, b| {
                    let h = |v: &batting::math::Vec2| p.contact_normal.dot(&(turn * v));
                    h(a).total_cmp(&h(b))
                }) {
                    m.contact = batting::uncertainty::forward::BodyContact::Fixed(*v);
                    other = planned_vertex.is_some_and(|pv| (pv - v).norm() > 1e-9);
                }
            }
            (m, other)
        };
        let arm = &exp.problem.arm;
        // A success: the contact on the bat and the closest approach within the radius.
        let good = |l: Option<batting::uncertainty::forward::Landing<f64>>| {
            l.is_some_and(|l| l.succeeds(arm, used.success_radius))
        };
        let draws: usize = std::env::var("FT_DRAWS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(DRAWS);
        for _ in 0..draws {
            let zv =
                nalgebra::SVector::<f64, SOURCES>::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let y = l * zv;
            let y: [f64; SOURCES] = std::array::from_fn(|k| y[k]);
            let (m, other) = turned_model(&y);
            if other {
                switched += 1;
            }
            let was_switched = match (&m.contact, planned_vertex) {
                (batting::uncertainty::forward::BodyContact::Fixed(v), Some(pv)) => {
                    (pv - v).norm() > 1e-9
                }
                _ => false,
            };
            let drawn = m.landing_with_ends(&y);
            if std::env::var_os("FT_SAMPLES").is_some() {
                let round = |v: f64| (v * 1e4).round() / 1e4;
                samples.push(json!([
                    drawn.map(|l| [round(l.miss.x), round(l.miss.y), round(l.bat_distance)]),
                    round(y[4]),
                    round(y[11]),
                ]));
            }
            if good(drawn) {
                hits += 1;
                if was_switched {
                    switched_hits += 1;
                }
            }
            if good(model.landing(&y)) {
                fixed_hits += 1;
            }
        }
        let max_p: f64 = std::env::var("FT_MAX_P")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1.0);
        let conditional = if std::env::var_os("FT_CONDITIONAL").is_some()
            && exec.success_probability.unwrap_or(0.0) < max_p
        {
            let turned = |y: &[f64; SOURCES]| good(turned_model(y).0.landing_with_ends(y));
            let leave_one_out = std::env::var("FT_CONDITIONAL").is_ok_and(|v| v == "loo");
            conditional_success(&sigma, &x, index, &turned, leave_one_out)
        } else {
            serde_json::Value::Null
        };
        let names: Vec<&str> = Source::ALL.iter().map(|s| s.key()).collect();
        // The forward model at the realised perturbation with the turned polygon's vertex and
        // the bat's ends: the contact the forecast now models.
        let with_ends = turned_model(&x).0.landing_with_ends(&x);
        // The same with the true arm's link lengths (an oracle: what the belief cannot know).
        let with_true_arm = {
            let mut m = turned_model(&x).0;
            m.arm = world.arm.clone();
            m.landing_with_ends(&x)
        };
        let end_edge = model.landing(&x).and_then(|l| {
            let end =
                batting::uncertainty::forward::BatEnd::past(&exp.problem.arm, l.bat_distance)?;
            match turned_model(&x).0.end_contact(&x, end)? {
                batting::uncertainty::forward::BodyContact::Edge { outward, .. } => {
                    let n = batting::math::rotation(p.object_at_impact.angle + x[4]) * -outward;
                    Some(p.contact_normal.perp(&n).asin())
                }
                _ => None,
            }
        });
        println!(
            "{}",
            json!({
                "index": index,
                "p": exec.success_probability,
                "conditional": conditional,
                "samples": samples,
                "object_cov": (0..6).map(|i| (0..6).map(|j| fc.object_covariance[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
                "p_mc": hits as f64 / draws as f64,
                "p_mc_fixed": fixed_hits as f64 / draws as f64,
                "mc_switched": switched as f64 / draws as f64,
                "mc_switched_hits": switched_hits as f64 / draws as f64,
                "landing": [landing.x, landing.y],
                "mean": [fc.mean_miss.x, fc.mean_miss.y],
                "linear": linear,
                "nonlinear": at(&x),
                "nonlinear_ends": with_ends.map(|l| [l.miss.x, l.miss.y]),
                "model_end": with_ends.map(|l| format!("{:?}", l.end)),
                "nonlinear_ends_true_arm": with_true_arm.map(|l| [l.miss.x, l.miss.y]),
                "model_end_normal_turn": end_edge,
                "groups": by_group,
                "x": x.to_vec(),
                "jacobian": [(0..SOURCES).map(|k| fc.jacobian[(0, k)]).collect::<Vec<_>>(), (0..SOURCES).map(|k| fc.jacobian[(1, k)]).collect::<Vec<_>>()],
                "std": (0..SOURCES).map(|k| u_k_std(&fc, k)).collect::<Vec<_>>(),
                "sources": names,
                "cov": [[fc.landing_covariance[(0, 0)], fc.landing_covariance[(0, 1)]], [fc.landing_covariance[(1, 0)], fc.landing_covariance[(1, 1)]]],
                "contact_feature": format!("{:?}", struck.contact.feature),
                "bat_distance": struck.contact.bat_distance,
                "line_contact": struck.contact.line_contact.is_some(),
                "normal_turn": p.contact_normal.perp(&struck.contact.normal).asin(),
                "model_bat_distance": model.landing(&x).map(|l| l.bat_distance),
                "forecast_bat_distance": [fc.bat_distance, fc.bat_distance_std],
            })
        );
    }
}

/// Draws per trial and group of the conditional Monte Carlo.
const CONDITIONAL_DRAWS: usize = 300;

/// The groups of sources held at their realised values in [`conditional_success`].
const CONDITIONAL_GROUPS: [(&str, &[usize]); 13] = [
    ("none", &[]),
    ("object_position", &[0, 1]),
    ("object_velocity", &[2, 3]),
    ("angle", &[4]),
    ("spin", &[5]),
    ("angle_spin", &[4, 5]),
    ("object", &[0, 1, 2, 3, 4, 5]),
    ("arm", &[6, 7, 8, 9, 17]),
    ("restitution", &[11]),
    ("friction", &[12]),
    ("air", &[13, 14]),
    ("mass", &[15, 16]),
    (
        "all_but_angle",
        &[0, 1, 2, 3, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17],
    ),
];

/// For each group `G`: the share of draws that succeed with the sources of `G` held at their
/// realised values `x` and the others drawn from their Gaussian conditional on them
/// (`x_r | x_G ~ N(Σ_rG Σ_GG⁻¹ x_G, Σ_rr − Σ_rG Σ_GG⁻¹ Σ_Gr)`), common random numbers across
/// groups. If the forecast's joint distribution is the realised one, the average over trials
/// of each group's share equals the average of `none`'s.
fn conditional_success(
    sigma: &nalgebra::SMatrix<f64, SOURCES, SOURCES>,
    x: &[f64; SOURCES],
    index: u64,
    success: &dyn Fn(&[f64; SOURCES]) -> bool,
    leave_one_out: bool,
) -> serde_json::Value {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(index ^ 0x5eed);
    let z: Vec<nalgebra::SVector<f64, SOURCES>> = (0..CONDITIONAL_DRAWS)
        .map(|_| nalgebra::SVector::from_fn(|_, _| StandardNormal.sample(&mut rng)))
        .collect();
    let mut out = serde_json::Map::new();
    for (name, held) in CONDITIONAL_GROUPS {
        // Leave one out: hold every source but the group's.
        let complement: Vec<usize> = (0..SOURCES).filter(|k| !held.contains(k)).collect();
        let g: &[usize] = if leave_one_out { &complement } else { held };
        let rest: Vec<usize> = (0..SOURCES).filter(|k| !g.contains(k)).collect();
        let sub = |rows: &[usize], cols: &[usize]| {
            nalgebra::DMatrix::from_fn(rows.len(), cols.len(), |i, j| sigma[(rows[i], cols[j])])
        };
        let s_gg = sub(g, g);
        let s_rg = sub(&rest, g);
        let s_rr = sub(&rest, &rest);
        let xg = nalgebra::DVector::from_iterator(g.len(), g.iter().map(|&k| x[k]));
        let (mean, cov) = if g.is_empty() {
            (nalgebra::DVector::zeros(rest.len()), s_rr)
        } else {
            let Some(inv) =
                (s_gg + nalgebra::DMatrix::identity(g.len(), g.len()) * 1e-30).try_inverse()
            else {
                continue;
            };
            (&s_rg * &inv * &xg, &s_rr - &s_rg * &inv * s_rg.transpose())
        };
        let cov = (&cov + cov.transpose()) * 0.5
            + nalgebra::DMatrix::identity(rest.len(), rest.len()) * 1e-24;
        let Some(chol) = cov.cholesky() else {
            continue;
        };
        let l = chol.l();
        let mut hits = 0usize;
        for zk in &z {
            let zr = nalgebra::DVector::from_iterator(rest.len(), rest.iter().map(|&k| zk[k]));
            let yr = &mean + &l * zr;
            let mut y = *x;
            for (i, &k) in rest.iter().enumerate() {
                y[k] = yr[i];
            }
            hits += usize::from(success(&y));
        }
        out.insert(
            name.to_string(),
            json!(hits as f64 / CONDITIONAL_DRAWS as f64),
        );
    }
    serde_json::Value::Object(out)
}
