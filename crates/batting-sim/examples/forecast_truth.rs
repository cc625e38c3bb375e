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

use batting::arm::ArmParams;
use batting::math::Vec2;
use batting::planner::Plan;
use batting::robot::LoopPlan;
use batting::scenario::Scenario;
use batting::uncertainty::forward::{BatEnd, BodyContact, ForwardModel, Landing};
use batting::uncertainty::{forward_model, Forecast, Source, Uncertainty, SOURCES};
use batting_sim::trial::{
    execute_swing, fly, plan, sense, strike, throw, ExecuteStage, Experiment, StrikeStage,
};
use batting_sim::world::Flight;
use batting_sim::{lab::TrialWorld, trial_seed, Policy, SimSettings};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::{json, Value};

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

/// The command line: `OBJECT POLICY N [SEED]`.
struct Args {
    /// The built-in object's scenario name.
    object: String,
    /// The robot's policy.
    policy: Policy,
    /// Trials to run.
    n: u64,
    /// The master seed of the trials.
    master: u64,
}

impl Args {
    /// Read the command line (defaults: hexagon, paper, 100 trials, seed 1).
    fn parse() -> Args {
        let args: Vec<String> = std::env::args().collect();
        Args {
            object: args.get(1).map_or("hexagon", |s| s.as_str()).to_string(),
            policy: Policy::parse(args.get(2).map_or("paper", |s| s.as_str())).expect("policy"),
            n: args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100),
            master: args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1),
        }
    }
}

/// The options read from the environment (see the module's doc).
struct Options {
    /// `FT_SAMPLES`: print every Monte Carlo draw.
    samples: bool,
    /// `FT_CONDITIONAL`: compute [`conditional_success`].
    conditional: bool,
    /// `FT_CONDITIONAL=loo`: draw the group, hold every other source.
    leave_one_out: bool,
    /// `FT_MAX_P`: the conditional share only for plans forecast below it (unitless).
    max_p: f64,
    /// `FT_DRAWS`: draws of the per-trial Monte Carlo.
    draws: usize,
}

impl Options {
    /// Read the `FT_*` variables.
    fn from_env() -> Options {
        Options {
            samples: std::env::var_os("FT_SAMPLES").is_some(),
            conditional: std::env::var_os("FT_CONDITIONAL").is_some(),
            leave_one_out: std::env::var("FT_CONDITIONAL").is_ok_and(|v| v == "loo"),
            max_p: std::env::var("FT_MAX_P")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(1.0),
            draws: std::env::var("FT_DRAWS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(DRAWS),
        }
    }
}

fn main() {
    let args = Args::parse();
    let options = Options::from_env();
    let settings = SimSettings {
        policy: args.policy,
        ..SimSettings::default()
    };
    let exp =
        Experiment::new(&Scenario::builtin(&args.object).expect("object"), settings).expect("exp");
    for index in 0..args.n {
        let Some(trial) = run_trial(&exp, trial_seed(args.master, index)) else {
            continue;
        };
        println!("{}", compare(&exp, &trial, index, &options));
    }
}

/// One lab-world trial that was planned, struck and flown: what the forecast is judged by.
struct Trial {
    /// The trial's true world.
    world: TrialWorld,
    /// The object's true flight to the hit.
    flight: Flight,
    /// The plan the loop executed.
    exec: LoopPlan,
    /// Its forecast.
    fc: Forecast,
    /// The arm's execution of the swing.
    executed: ExecuteStage,
    /// The true contact.
    struck: StrikeStage,
    /// The realised landing offset from the target (m).
    landing: [f64; 2],
}

/// Throw, sense, plan, swing, strike and fly trial `seed`; `None` when any stage ends it
/// (out of reach, no plan or forecast, no contact).
fn run_trial(exp: &Experiment, seed: u64) -> Option<Trial> {
    let world = TrialWorld::new(exp, seed).ok()?;
    let thrown = throw(exp, seed, world.aero);
    if thrown.closest_to_j1 > exp.reach {
        return None;
    }
    let flight = thrown.flight;
    let frames = sense(exp, seed, &flight, &world);
    let exec = plan(exp, &world, &flight, &frames, false).executed?;
    let fc = exec.forecast.clone()?;
    let p = &exec.plan;
    let executed = execute_swing(exp, seed, p, &exec.swing, &flight);
    let struck = strike(exp, &world, &flight, &executed, p)?;
    let flown = fly(exp, &world, &struck);
    let landing = flown.flight.state_at(flown.arrival_time).position - exp.problem.target;
    Some(Trial {
        world,
        flight,
        exec,
        fc,
        executed,
        struck,
        landing: [landing.x, landing.y],
    })
}

/// The drag coefficient the plan believed: the estimate's, else the experiment's belief.
fn drag_belief(exp: &Experiment, exec: &LoopPlan) -> f64 {
    exec.estimate
        .as_ref()
        .map(|e| e.drag_coefficient)
        .unwrap_or(exp.belief_aero.drag)
}

/// The realised perturbation `x` of every source: the true world and the arm's execution
/// against the plan's belief.
fn realised_perturbation(exp: &Experiment, trial: &Trial) -> [f64; SOURCES] {
    let t = &trial.world.truth;
    let u = &exp.problem.settings.uncertainty;
    let p = &trial.exec.plan;
    let truth_at_hit = trial.flight.state_at(p.hit_time);
    let o = &p.object_at_impact;
    let mut x = [0.0; SOURCES];
    x[0] = truth_at_hit.position.x - o.position.x;
    x[1] = truth_at_hit.position.y - o.position.y;
    x[2] = truth_at_hit.velocity.x - o.velocity.x;
    x[3] = truth_at_hit.velocity.y - o.velocity.y;
    // Wrapped to (−π, π]: a turn of 2π is the same body.
    let turn = truth_at_hit.angle - o.angle;
    x[4] = turn - std::f64::consts::TAU * (turn / std::f64::consts::TAU).round();
    x[5] = truth_at_hit.angular_velocity - o.angular_velocity;
    let r = &trial.executed.record;
    x[6] = r.theta_error[0] + trial.world.bat_offsets[0];
    x[7] = r.theta_error[1] + trial.world.truth.arm.joint_offsets[1];
    x[17] = trial.world.truth.arm.bat_mount_error;
    x[8] = r.theta_dot_error[0];
    x[9] = r.theta_dot_error[1];
    x[11] = t.restitution - exp.problem.restitution;
    x[12] = t.friction - u.belief.friction;
    x[13] = t.drag_coefficient - drag_belief(exp, &trial.exec);
    x[14] = t.magnus_coefficient - exp.belief_aero.magnus;
    x[15] = t.mass / exp.problem.object.mass - 1.0;
    x[16] = t.inertia / exp.problem.object.inertia - 1.0;
    x
}

/// The forecast's linear prediction `m̄ + J x` of the landing offset (m).
fn linear_prediction(fc: &Forecast, x: &[f64; SOURCES]) -> [f64; 2] {
    let mut linear = [fc.mean_miss.x, fc.mean_miss.y];
    for (k, xk) in x.iter().enumerate() {
        linear[0] += fc.jacobian[(0, k)] * xk;
        linear[1] += fc.jacobian[(1, k)] * xk;
    }
    linear
}

/// The forward model's landing offset with one group of sources at a time at `x`.
fn group_landings(model: &ForwardModel, x: &[f64; SOURCES]) -> serde_json::Map<String, Value> {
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
        by_group.insert(name.to_string(), json!(miss_at(model, &y)));
    }
    by_group
}

/// The forward model's landing offset at `y` (m).
fn miss_at(model: &ForwardModel, y: &[f64; SOURCES]) -> Option<[f64; 2]> {
    model.landing(y).map(|l| [l.miss.x, l.miss.y])
}

/// The uncertainty the forecast used (the object's covariance at the hit, the estimate's
/// drag std) and the covariance of its sources.
fn forecast_sources(exp: &Experiment, trial: &Trial) -> (Uncertainty, Sigma) {
    let mut used = exp.problem.settings.uncertainty.clone();
    used.object_covariance = trial.fc.object_covariance;
    if let Some(e) = trial.exec.estimate.as_ref() {
        used.drag_std = e.drag_coefficient_std;
    }
    let sigma = used.source_covariance() + Sigma::identity() * 1e-30;
    (used, sigma)
}

/// The covariance of the sources.
type Sigma = nalgebra::SMatrix<f64, SOURCES, SOURCES>;

/// The forward model of the executed plan with what turns its contact and judges a landing.
struct TrialModel<'a> {
    /// The forward model under the plan's belief.
    model: ForwardModel,
    /// The polygon's vertices (empty for a smooth body).
    vertices: Vec<Vec2>,
    /// The vertex the plan strikes with, for a polygon.
    planned_vertex: Option<Vec2>,
    /// The executed plan.
    plan: &'a Plan,
    /// The arm (belief).
    arm: &'a ArmParams,
    /// The success radius around the target (m).
    success_radius: f64,
}

impl<'a> TrialModel<'a> {
    /// The model of `trial`'s plan under its belief, judged within `success_radius` (m).
    fn new(exp: &'a Experiment, trial: &'a Trial, success_radius: f64) -> TrialModel<'a> {
        let mut belief = exp.problem.settings.uncertainty.belief;
        belief.drag = drag_belief(exp, &trial.exec);
        belief.magnus = exp.belief_aero.magnus;
        let model = forward_model(&exp.problem, &trial.exec.plan, &belief);
        let planned_vertex = match model.contact {
            BodyContact::Fixed(v) => Some(v),
            _ => None,
        };
        TrialModel {
            model,
            vertices: exp.problem.object.shape.as_shape().vertices(),
            planned_vertex,
            plan: &trial.exec.plan,
            arm: &exp.problem.arm,
            success_radius,
        }
    }

    /// The model at draw `y`: the vertex the polygon turned by the angle error presents to
    /// the bat (the least along the planned normal), and whether it is another vertex.
    fn turned(&self, y: &[f64; SOURCES]) -> (ForwardModel, bool) {
        let p = self.plan;
        let mut m = self.model.clone();
        let mut other = false;
        if !self.vertices.is_empty() {
            let turn = batting::math::rotation(p.object_at_impact.angle + y[4]);
            if let Some(v) = self.vertices.iter().min_by(|a, b| {
                let h = |v: &Vec2| p.contact_normal.dot(&(turn * v));
                h(a).total_cmp(&h(b))
            }) {
                m.contact = BodyContact::Fixed(*v);
                other = self.planned_vertex.is_some_and(|pv| (pv - v).norm() > 1e-9);
            }
        }
        (m, other)
    }

    /// A success: the contact on the bat and the closest approach within the radius.
    fn good(&self, l: Option<Landing<f64>>) -> bool {
        l.is_some_and(|l| l.succeeds(self.arm, self.success_radius))
    }
}

/// The nonlinear Monte Carlo's tallies over draws of the forecast's sources.
struct MonteCarlo {
    /// Draws.
    draws: usize,
    /// Successes with the turned polygon's vertex and the bat's ends.
    hits: usize,
    /// Successes of the planned contact.
    fixed_hits: usize,
    /// Draws that turned the polygon onto another vertex.
    switched: usize,
    /// Successes among those.
    switched_hits: usize,
    /// Every draw's `[[m_x, m_y, a], angle, restitution]` (with `FT_SAMPLES` only).
    samples: Vec<Value>,
}

/// Draw the forecast's sources (`sigma`) `options.draws` times, seeded by `index`, and tally
/// the turned and the planned contacts' successes.
fn monte_carlo(tm: &TrialModel, sigma: &Sigma, index: u64, options: &Options) -> MonteCarlo {
    let l = sigma.cholesky().expect("covariance").l();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(index);
    let mut mc = MonteCarlo {
        draws: options.draws,
        hits: 0,
        fixed_hits: 0,
        switched: 0,
        switched_hits: 0,
        samples: Vec::new(),
    };
    for _ in 0..options.draws {
        let zv = nalgebra::SVector::<f64, SOURCES>::from_fn(|_, _| StandardNormal.sample(&mut rng));
        let y = l * zv;
        let y: [f64; SOURCES] = std::array::from_fn(|k| y[k]);
        let (m, other) = tm.turned(&y);
        if other {
            mc.switched += 1;
        }
        let was_switched = match (&m.contact, tm.planned_vertex) {
            (BodyContact::Fixed(v), Some(pv)) => (pv - v).norm() > 1e-9,
            _ => false,
        };
        let drawn = m.landing_with_ends(&y);
        if options.samples {
            let round = |v: f64| (v * 1e4).round() / 1e4;
            mc.samples.push(json!([
                drawn.map(|l| [round(l.miss.x), round(l.miss.y), round(l.bat_distance)]),
                round(y[4]),
                round(y[11]),
            ]));
        }
        if tm.good(drawn) {
            mc.hits += 1;
            if was_switched {
                mc.switched_hits += 1;
            }
        }
        if tm.good(tm.model.landing(&y)) {
            mc.fixed_hits += 1;
        }
    }
    mc
}

/// The forward model at the realised perturbation with the bat's ends.
struct AtRealised {
    /// With the turned polygon's vertex and the bat's ends: the contact the forecast models.
    with_ends: Option<Landing<f64>>,
    /// The same with the true arm's link lengths (an oracle: what the belief cannot know).
    with_true_arm: Option<Landing<f64>>,
    /// The turn of an end's edge normal from the planned normal (rad), when the contact
    /// passes an end onto an edge.
    end_edge: Option<f64>,
}

/// The forward model at the realised perturbation `x` (the true arm from `world`).
fn at_realised(tm: &TrialModel, x: &[f64; SOURCES], world: &TrialWorld) -> AtRealised {
    let with_ends = tm.turned(x).0.landing_with_ends(x);
    let with_true_arm = {
        let mut m = tm.turned(x).0;
        m.arm = world.arm.clone();
        m.landing_with_ends(x)
    };
    let p = tm.plan;
    let end_edge = tm.model.landing(x).and_then(|l| {
        let end = BatEnd::past(tm.arm, l.bat_distance)?;
        match tm.turned(x).0.end_contact(x, end)? {
            BodyContact::Edge { outward, .. } => {
                let n = batting::math::rotation(p.object_at_impact.angle + x[4]) * -outward;
                Some(p.contact_normal.perp(&n).asin())
            }
            _ => None,
        }
    });
    AtRealised {
        with_ends,
        with_true_arm,
        end_edge,
    }
}

/// Trial `index`'s forecast against its truth: one JSON line.
fn compare(exp: &Experiment, trial: &Trial, index: u64, options: &Options) -> Value {
    let x = realised_perturbation(exp, trial);
    let (used, sigma) = forecast_sources(exp, trial);
    let tm = TrialModel::new(exp, trial, used.success_radius);
    let mc = monte_carlo(&tm, &sigma, index, options);
    let conditional =
        if options.conditional && trial.exec.success_probability.unwrap_or(0.0) < options.max_p {
            let turned = |y: &[f64; SOURCES]| tm.good(tm.turned(y).0.landing_with_ends(y));
            conditional_success(&sigma, &x, index, &turned, options.leave_one_out)
        } else {
            Value::Null
        };
    let realised = at_realised(&tm, &x, &trial.world);
    report(trial, &tm, &x, index, conditional, &mc, &realised)
}

/// The JSON line of trial `index`.
fn report(
    trial: &Trial,
    tm: &TrialModel,
    x: &[f64; SOURCES],
    index: u64,
    conditional: Value,
    mc: &MonteCarlo,
    realised: &AtRealised,
) -> Value {
    let (fc, p, struck, model) = (&trial.fc, tm.plan, &trial.struck, &tm.model);
    let draws = mc.draws;
    let names: Vec<&str> = Source::ALL.iter().map(|s| s.key()).collect();
    let (with_ends, with_true_arm) = (realised.with_ends, realised.with_true_arm);
    json!({
        "index": index,
        "p": trial.exec.success_probability,
        "conditional": conditional,
        "samples": mc.samples,
        "object_cov": (0..6).map(|i| (0..6).map(|j| fc.object_covariance[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "p_mc": mc.hits as f64 / draws as f64,
        "p_mc_fixed": mc.fixed_hits as f64 / draws as f64,
        "mc_switched": mc.switched as f64 / draws as f64,
        "mc_switched_hits": mc.switched_hits as f64 / draws as f64,
        "landing": trial.landing,
        "mean": [fc.mean_miss.x, fc.mean_miss.y],
        "linear": linear_prediction(fc, x),
        "nonlinear": miss_at(model, x),
        "nonlinear_ends": with_ends.map(|l| [l.miss.x, l.miss.y]),
        "model_end": with_ends.map(|l| format!("{:?}", l.end)),
        "nonlinear_ends_true_arm": with_true_arm.map(|l| [l.miss.x, l.miss.y]),
        "model_end_normal_turn": realised.end_edge,
        "groups": group_landings(model, x),
        "x": x.to_vec(),
        "jacobian": [(0..SOURCES).map(|k| fc.jacobian[(0, k)]).collect::<Vec<_>>(), (0..SOURCES).map(|k| fc.jacobian[(1, k)]).collect::<Vec<_>>()],
        "std": (0..SOURCES).map(|k| u_k_std(fc, k)).collect::<Vec<_>>(),
        "sources": names,
        "cov": [[fc.landing_covariance[(0, 0)], fc.landing_covariance[(0, 1)]], [fc.landing_covariance[(1, 0)], fc.landing_covariance[(1, 1)]]],
        "contact_feature": format!("{:?}", struck.contact.feature),
        "bat_distance": struck.contact.bat_distance,
        "line_contact": struck.contact.line_contact.is_some(),
        "normal_turn": p.contact_normal.perp(&struck.contact.normal).asin(),
        "model_bat_distance": model.landing(x).map(|l| l.bat_distance),
        "forecast_bat_distance": [fc.bat_distance, fc.bat_distance_std],
    })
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
