//! Planner objectives (issue 9 item 2): the paper's least energy, the most likely success, or
//! the least energy that is likely enough.
//!
//! * [`Objective::Energy`] is Algorithm 1 unchanged ([`Problem::plan`]'s own search).
//! * [`Objective::Probability`] maximises [`forecast`]'s `success_probability` over the hit
//!   time, the contact and θ̇₁; energy breaks ties (within [`PROBABILITY_TIE`]).
//! * [`Objective::EnergyWithin`] takes the least energy with `success_probability ≥
//!   min_probability`: the energy plan itself when it qualifies, else the least-energy
//!   qualifying state found by the search below; no plan when none qualifies.
//!
//! **Search.** The minimum-energy plan sits on a corner of the feasible set, but under the
//! planner's model every feasible state reaches the target, so the probability varies only
//! through how sensitive the landing is to each source, smoothly over the feasible set. The
//! search therefore evaluates the probability on the planner's own samples: every hit time in
//! reach (the scan of [`Problem::hit_times`]; one when the hit time is fixed, as in the
//! robot's loop), every sampled contact with a feasible θ̇₁ set, and on each feasible interval
//! its centre (the state farthest from the interval's ends, where the arm's θ̇₁ error is least
//! likely to leave it) plus the minimum-energy θ̇₁ where it lies in the interval. The best
//! state's θ̇₁ is then refined by golden section on its interval. One forecast per interval
//! keeps a plan to a few tens of forecasts (README "Success probability": the cost per plan).

use super::{
    forecast_with, forward_model, linearise, mode_probabilities, Accuracy, Uncertainty,
    SEARCH_TOLERANCE,
};
use crate::energy::EnergyQuadratic;
use crate::error::BattingError;
use crate::flight::ObjectState;
use crate::math::golden_section_max;
use crate::motion::Interval;
use crate::planner::{
    Candidate, HitTime, Infeasibility, Plan, PlanOutcome, Problem, StageCounts, FEASIBILITY_MARGIN,
};
use serde::{Deserialize, Serialize};

/// What the planner optimises.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "snake_case", tag = "objective")]
pub enum Objective {
    /// Least arm energy (the paper's, Sec. III-E). Default.
    #[default]
    Energy,
    /// Greatest success probability; energy breaks ties.
    Probability,
    /// Least energy with a success probability of at least `min_probability`.
    EnergyWithin {
        /// The least acceptable success probability, in [0, 1].
        min_probability: f64,
    },
}

/// The objective's name in scenario files, JSON and on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// [`Objective::Energy`].
    #[default]
    Energy,
    /// [`Objective::Probability`].
    Probability,
    /// [`Objective::EnergyWithin`].
    EnergyWithin,
}

impl ObjectiveKind {
    /// The name used in files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ObjectiveKind::Energy => "energy",
            ObjectiveKind::Probability => "probability",
            ObjectiveKind::EnergyWithin => "energy_within",
        }
    }

    /// Parse a name (`energy`, `probability`, `energy_within`).
    pub fn parse(name: &str) -> Result<Self, BattingError> {
        match name {
            "energy" => Ok(ObjectiveKind::Energy),
            "probability" => Ok(ObjectiveKind::Probability),
            "energy_within" | "energy-within" => Ok(ObjectiveKind::EnergyWithin),
            other => Err(BattingError::field(
                "objective",
                format!("unknown objective `{other}` (energy, probability, energy_within)"),
            )),
        }
    }
}

/// Default `min_probability` of `energy_within` (unitless): an even chance or better.
pub const DEFAULT_MIN_PROBABILITY: f64 = 0.5;

impl Objective {
    /// The objective of a kind; `min_probability` (default [`DEFAULT_MIN_PROBABILITY`]) is
    /// allowed only with `energy_within` and must lie in [0, 1]. `field` names it in errors.
    pub fn new(
        kind: ObjectiveKind,
        min_probability: Option<f64>,
        field: &str,
    ) -> Result<Objective, BattingError> {
        match (kind, min_probability) {
            (ObjectiveKind::EnergyWithin, p) => {
                let p = p.unwrap_or(DEFAULT_MIN_PROBABILITY);
                if !(0.0..=1.0).contains(&p) {
                    return Err(BattingError::field(
                        field,
                        format!("must lie in [0, 1], got {p}"),
                    ));
                }
                Ok(Objective::EnergyWithin { min_probability: p })
            }
            (_, Some(_)) => Err(BattingError::field(
                field,
                "is used only with objective = \"energy_within\"",
            )),
            (ObjectiveKind::Energy, None) => Ok(Objective::Energy),
            (ObjectiveKind::Probability, None) => Ok(Objective::Probability),
        }
    }

    /// Its kind.
    pub fn kind(self) -> ObjectiveKind {
        match self {
            Objective::Energy => ObjectiveKind::Energy,
            Objective::Probability => ObjectiveKind::Probability,
            Objective::EnergyWithin { .. } => ObjectiveKind::EnergyWithin,
        }
    }

    /// Check `min_probability`.
    pub fn validate(&self) -> Result<(), BattingError> {
        if let Objective::EnergyWithin { min_probability } = *self {
            Objective::new(
                self.kind(),
                Some(min_probability),
                "planner.min_probability",
            )?;
        }
        Ok(())
    }
}

/// Probabilities this close count as equal, and energy decides: far below what 10⁶ throws
/// could tell apart, far above the reported probability's quadrature error (1e-8).
pub const PROBABILITY_TIE: f64 = 1e-6;
/// The tie when candidates are scored at [`Accuracy::Search`]: twice its quadrature error, so
/// that quadrature noise never outvotes energy.
pub const SEARCH_PROBABILITY_TIE: f64 = 2.0 * SEARCH_TOLERANCE;
/// Golden-section tolerance of the final θ̇₁ refinement (rad/s): 1e-4 rad/s is a hundredth of
/// the arm's velocity error (Sec. V).
const THETA1_DOT_TOLERANCE: f64 = 1e-4;

/// A plan with its score.
struct Scored {
    plan: Plan,
    probability: f64,
}

/// How finely `objective`'s search scores candidates: `probability` ranks them at
/// [`Accuracy::Search`] (the loop and `batting plan` forecast the chosen plan again at
/// [`Accuracy::Report`]); `energy_within` compares each with its threshold at
/// [`Accuracy::Report`].
fn search_accuracy(objective: Objective) -> Accuracy {
    match objective {
        Objective::Probability => Accuracy::Search,
        _ => Accuracy::Report,
    }
}

/// The score of `plan` at `accuracy`: its success probability, 0 when the forecast fails.
fn score(problem: &Problem, plan: &Plan, uncertainty: &Uncertainty, accuracy: Accuracy) -> f64 {
    forecast_with(problem, plan, uncertainty, accuracy).map_or(0.0, |f| f.success_probability)
}

/// How the final θ̇₁ refinement scores its golden-section trial points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ranking {
    /// Every trial point with the full forecast ([`score`]: for a polygon, the angle
    /// quadrature's 9 re-linearised nodes). The reference the fast ranking is tested against.
    Full,
    /// The trial points with the linear forecast ([`linear_score`]: one linearisation, no angle
    /// quadrature; a tenth of a polygon's full forecast, the same for a ball or an ellipse,
    /// whose forecast has no angle quadrature). The point it finds is then scored in full and
    /// replaces the best state only if [`better`] says so in full, so the chosen plan's score
    /// is always a full one and the ranking can only lose the gain the refinement would have
    /// found; over the hexagon's lab throws the full refinement found none (its optimum sat on
    /// the interval's energy end, already scanned: test `fast_ranking_picks_the_full_rankings_plans`).
    #[default]
    Fast,
}

/// The linear forecast's success probability of `plan` at `accuracy` (the forecast without the
/// polygon's angle quadrature), 0 when the propagation fails. Equal to [`score`] when the
/// object's contact follows the bat's normal (a ball, an ellipse).
fn linear_score(
    problem: &Problem,
    plan: &Plan,
    uncertainty: &Uncertainty,
    accuracy: Accuracy,
) -> f64 {
    let model = forward_model(problem, plan, &uncertainty.belief);
    let Some((mean, jac)) = linearise(&model) else {
        return 0.0;
    };
    let sigma = uncertainty.source_covariance();
    let cov3 = jac * sigma * jac.transpose();
    let cov3 = (cov3 + cov3.transpose()) * 0.5;
    let r = uncertainty.success_radius;
    let x0 = [0.0; super::SOURCES];
    mode_probabilities(&model, &x0, &sigma, &mean, &jac, &cov3, r, accuracy).0
}

/// The plan at candidate `c`'s θ̇₁ = `theta1_dot` (feasible), with its success probability.
fn plan_at(
    problem: &Problem,
    ctx: &HitTime,
    c: &Candidate,
    theta1_dot: f64,
    uncertainty: &Uncertainty,
    accuracy: Accuracy,
) -> Option<Scored> {
    plan_scored_by(problem, ctx, c, theta1_dot, |plan| {
        score(problem, plan, uncertainty, accuracy)
    })
}

/// The plan at candidate `c`'s θ̇₁ = `theta1_dot` (feasible), scored by `scorer`.
fn plan_scored_by(
    problem: &Problem,
    ctx: &HitTime,
    c: &Candidate,
    theta1_dot: f64,
    scorer: impl Fn(&Plan) -> f64,
) -> Option<Scored> {
    if !c.swing.is_feasible(theta1_dot) {
        return None;
    }
    let energy = EnergyQuadratic::new(
        &problem.arm,
        c.pose.theta,
        c.swing.line,
        problem.gravity,
        problem.settings.energy_model,
    )
    .eval(theta1_dot);
    let mut at = c.clone();
    at.optimum = Some((theta1_dot, energy));
    let plan = problem.build_plan(ctx, at, Default::default(), 0, true)?;
    let probability = scorer(&plan);
    Some(Scored { plan, probability })
}

/// The θ̇₁ value tried on an interval: its centre.
fn centre(iv: &Interval) -> f64 {
    0.5 * (iv.lo + iv.hi)
}

/// Whether `a` is better than `b` under `objective`.
fn better(objective: Objective, a: &Scored, b: &Scored) -> bool {
    match objective {
        Objective::EnergyWithin { min_probability } => {
            let (qa, qb) = (
                a.probability >= min_probability,
                b.probability >= min_probability,
            );
            match (qa, qb) {
                (true, false) => true,
                (false, true) => false,
                (true, true) => a.plan.energy < b.plan.energy,
                // Neither qualifies: keep the more likely, to report it.
                (false, false) => a.probability > b.probability,
            }
        }
        _ => {
            let tie = match search_accuracy(objective) {
                Accuracy::Search => SEARCH_PROBABILITY_TIE,
                Accuracy::Report => PROBABILITY_TIE,
            };
            a.probability > b.probability + tie
                || ((a.probability - b.probability).abs() <= tie && a.plan.energy < b.plan.energy)
        }
    }
}

/// Plan under `problem.settings.objective` for an object in `state` at `now`, judging plans
/// with `uncertainty`. With [`Objective::Energy`] this is [`Problem::plan`]. The θ̇₁
/// refinement ranks with [`Ranking::Fast`].
pub fn plan_with_objective(
    problem: &Problem,
    state: &ObjectState,
    now: f64,
    uncertainty: &Uncertainty,
) -> PlanOutcome {
    plan_with_objective_ranked(problem, state, now, uncertainty, Ranking::Fast)
}

/// [`plan_with_objective`] with the θ̇₁ refinement ranked by `ranking`: the energy plan, then
/// (unless it already answers the objective) the scan of the planner's samples, the θ̇₁
/// refinement of the best (for [`Objective::Probability`]) and the threshold check.
pub fn plan_with_objective_ranked(
    problem: &Problem,
    state: &ObjectState,
    now: f64,
    uncertainty: &Uncertainty,
    ranking: Ranking,
) -> PlanOutcome {
    let objective = problem.settings.objective;
    let mut energy_problem = problem.clone();
    energy_problem.settings.objective = Objective::Energy;
    let base = energy_problem.plan(state, now);
    if objective == Objective::Energy {
        return base;
    }
    let PlanOutcome::Planned(base_plan) = base else {
        return base; // nothing is feasible at all
    };
    let accuracy = search_accuracy(objective);
    let base_probability = score(problem, &base_plan, uncertainty, accuracy);
    if let Objective::EnergyWithin { min_probability } = objective {
        if base_probability >= min_probability {
            return PlanOutcome::Planned(base_plan);
        }
    }
    let search = Search {
        problem: &energy_problem,
        state,
        now,
        uncertainty,
        accuracy,
        objective,
    };
    let counts = base_plan.counts.clone();
    let base = Scored {
        plan: *base_plan,
        probability: base_probability,
    };
    let mut scan = scan_samples(&search, base, &counts);
    if objective == Objective::Probability {
        refine_theta1_dot(&search, &mut scan, ranking);
    }
    conclude(objective, scan, counts)
}

/// What every stage of the search shares: the energy problem, the object and the scoring.
struct Search<'a> {
    /// The problem with [`Objective::Energy`]: the planner whose samples are scored.
    problem: &'a Problem,
    /// The object's state at `now`.
    state: &'a ObjectState,
    /// The time of `state` (s).
    now: f64,
    /// The uncertainty the plans are judged under.
    uncertainty: &'a Uncertainty,
    /// How finely candidates are scored ([`search_accuracy`]).
    accuracy: Accuracy,
    /// The objective ranking the candidates.
    objective: Objective,
}

/// Where the best sampled state lies: the θ̇₁ refinement's start.
struct SampledAt {
    /// Its hit time (s).
    hit_time: f64,
    /// Its contact.
    candidate: Candidate,
    /// Its feasible θ̇₁ interval (rad/s).
    interval: Interval,
}

/// The scan of the planner's samples: the best state so far and what was scanned.
struct Scan {
    /// The best plan found (the energy plan when no sample beats it).
    best: Scored,
    /// Where the best sample lies; `None` when the energy plan is still the best.
    best_at: Option<SampledAt>,
    /// The planner's counts at the best sample's hit time.
    best_counts: StageCounts,
    /// Hit times scanned.
    scanned: usize,
    /// Hit times in reach.
    in_reach: usize,
}

/// Score every hit time in reach, every sampled contact with a feasible θ̇₁ set and on each
/// interval its centre and the minimum-energy θ̇₁ where it lies inside; keep the best against
/// `base` (whose counts are `counts`).
fn scan_samples(search: &Search, base: Scored, counts: &StageCounts) -> Scan {
    let mut scan = Scan {
        best: base,
        best_at: None,
        best_counts: counts.clone(),
        scanned: 0,
        in_reach: 0,
    };
    for h in search.problem.hit_times(search.now) {
        scan.scanned += 1;
        let ctx = HitTime::new(search.problem, search.state, search.now, h);
        if !ctx.in_reach() {
            if scan.in_reach > 0 {
                break;
            }
            continue;
        }
        scan.in_reach += 1;
        let (rows, counts_here) = ctx.sample();
        for c in rows.iter().flatten().flat_map(|(_, cs)| cs.iter()) {
            let Some((optimum, _)) = c.optimum else {
                continue;
            };
            for iv in &c.intervals {
                for x in interval_points(iv, optimum).into_iter().flatten() {
                    let s = plan_at(
                        search.problem,
                        &ctx,
                        c,
                        x,
                        search.uncertainty,
                        search.accuracy,
                    );
                    if let Some(s) = s {
                        if better(search.objective, &s, &scan.best) {
                            scan.best = s;
                            scan.best_at = Some(SampledAt {
                                hit_time: h,
                                candidate: c.clone(),
                                interval: *iv,
                            });
                            scan.best_counts = counts_here.clone();
                        }
                    }
                }
            }
        }
    }
    scan
}

/// The θ̇₁ values tried on interval `iv`: its centre, and `optimum` (the minimum-energy θ̇₁)
/// where it lies in the interval.
fn interval_points(iv: &Interval, optimum: f64) -> [Option<f64>; 2] {
    let mut points = [Some(centre(iv)), None];
    if optimum >= iv.lo && optimum <= iv.hi {
        points[1] = Some(optimum);
    }
    points
}

/// Refine the best sample's θ̇₁ by golden section on its interval (trial points ranked by
/// `ranking`); the point found replaces the best plan only if [`better`] says so in full.
fn refine_theta1_dot(search: &Search, scan: &mut Scan, ranking: Ranking) {
    let Some(at) = &scan.best_at else {
        return;
    };
    let (problem, uncertainty, accuracy) = (search.problem, search.uncertainty, search.accuracy);
    let ctx = HitTime::new(problem, search.state, search.now, at.hit_time);
    let c = &at.candidate;
    let score = |x: f64| {
        let trial = match ranking {
            Ranking::Full => plan_at(problem, &ctx, c, x, uncertainty, accuracy),
            Ranking::Fast => plan_scored_by(problem, &ctx, c, x, |plan| {
                linear_score(problem, plan, uncertainty, accuracy)
            }),
        };
        trial.map_or(-1.0, |s| s.probability)
    };
    let (lo, hi) = (
        at.interval.lo + FEASIBILITY_MARGIN,
        at.interval.hi - FEASIBILITY_MARGIN,
    );
    if hi > lo {
        let x = golden_section_max(score, lo, hi, THETA1_DOT_TOLERANCE);
        if let Some(s) = plan_at(problem, &ctx, c, x, uncertainty, accuracy) {
            if better(search.objective, &s, &scan.best) {
                scan.best = s;
            }
        }
    }
}

/// The outcome of the search: for [`Objective::EnergyWithin`] no plan when the best misses
/// the threshold (with the energy plan's `counts`), else the best plan with its counts.
fn conclude(objective: Objective, scan: Scan, counts: StageCounts) -> PlanOutcome {
    let mut best = scan.best;
    if let Objective::EnergyWithin { min_probability } = objective {
        if best.probability < min_probability {
            return PlanOutcome::Infeasible(Infeasibility {
                summary: format!(
                    "no feasible batting state reaches success probability {min_probability} (the most likely found: {:.4})",
                    best.probability
                ),
                hit_times_scanned: scan.scanned,
                hit_times_in_reach: scan.in_reach,
                hit_times_proven_infeasible: 0,
                hit_times_proven_after_sampling: 0,
                counts,
            });
        }
    }
    if scan.best_at.is_some() {
        best.plan.counts = scan.best_counts;
    }
    best.plan.hit_times_scanned = scan.scanned.max(best.plan.hit_times_scanned);
    PlanOutcome::Planned(Box::new(best.plan))
}
