//! Fig. 6: at the plan's hit time, (a) the feasible (θ₁, θ̇₁) region, the zero curves of the
//! constraints that bound it labelled by their inequalities, the η_c curve (the physical
//! stationary point of the energy, and the paper's printed formula dashed), the optimum and a
//! non-optimal feasible state; (b) the arm at impact, the object, its incoming and outgoing
//! trajectories and the target.
//!
//! The region is the union over a dense contact sampling of [`Candidate::intervals`] (the
//! exact feasible θ̇₁ set of each pose, NOTES §3). A constraint's curve is the set of zero
//! crossings of [`SwingProblem::slack`] along θ̇₁ for each sampled pose; a point of it *bounds*
//! the region when every other constraint holds there.
//!
//! [`Candidate::intervals`]: batting::planner::Candidate::intervals

use crate::draw::{self, ArmLook, AxesSpec, Glyph, LegendEntry, Marker};
use crate::geometry::{flight_path, world_outline, xy, Bounds};
use crate::style::{self, lighten, Style, CATEGORICAL, LEGEND_FONT};
use crate::{Figure, VizError};
use batting::arm::ArmParams;
use batting::energy::{printed_eta_c, EnergyQuadratic};
use batting::flight::ObjectState;
use batting::math::{bisect, Vec2};
use batting::motion::{Constraint, Interval, SwingProblem};
use batting::planner::{HitTime, Plan, PlanOutcome};
use batting::scenario::Scenario;
use batting::shapes::{ObjectShape, SamplingDensity};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Fig. 6 settings. Defaults are documented per field.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig6Settings {
    /// Coarse samples over a smooth boundary, to find where states are feasible. Default 768
    /// (8 × the planner's 96, so the planner's samples are among them).
    pub coarse_smooth: usize,
    /// Coarse samples along each polygon edge. Default 48.
    pub coarse_edge: usize,
    /// Coarse normals per polygon vertex. Default 88.
    pub coarse_vertex: usize,
    /// Coarse samples added on each side of a feasible run before resampling it finely.
    /// Default 24 (three planner sample spacings on a smooth boundary).
    pub run_margin: usize,
    /// Fine samples over each run. Default 400.
    pub fine_samples: usize,
    /// Points of the θ̇₁ grid searched for constraint zero crossings. Default 800.
    pub velocity_grid: usize,
}

impl Default for Fig6Settings {
    fn default() -> Self {
        Fig6Settings {
            coarse_smooth: 768,
            coarse_edge: 48,
            coarse_vertex: 88,
            run_margin: 24,
            fine_samples: 400,
            velocity_grid: 800,
        }
    }
}

/// Largest sample count accepted for any setting (cost grows linearly).
pub const MAX_SAMPLES: usize = 20_000;

/// Two crossings of one constraint on neighbouring poses are joined when they differ by less
/// than this fraction of the θ̇₁ window: a larger step is a different branch of the curve.
pub const JOIN_FRACTION: f64 = 0.08;

/// A constraint counts as holding at a crossing point of another when its slack is at least
/// this (in its own units, see [`SwingProblem::slack`]): far below any slack of the examples,
/// far above rounding.
pub const ON_BOUNDARY_SLACK: f64 = -1e-9;

/// Width of the plot of panel (a) without its legend column (logical px).
const PLOT_A_WIDTH: f64 = 760.0;

/// The θ̇₁ window is the feasible range grown by this fraction of its size on each side.
pub const WINDOW_MARGIN: f64 = 0.35;

/// A polyline in (θ₁ rad, θ̇₁ rad/s).
pub type Polyline = Vec<(f64, f64)>;

/// One sampled pose that passed the task condition, with what Fig. 6 draws of it.
#[derive(Debug, Clone, PartialEq)]
pub struct StateColumn {
    /// Index of the run (a contiguous stretch of boundary) it belongs to.
    pub run: usize,
    /// Patch index.
    pub patch: usize,
    /// Contact parameter.
    pub parameter: f64,
    /// IK branch.
    pub branch: usize,
    /// Task root index.
    pub root: usize,
    /// Joint angles (rad).
    pub theta: [f64; 2],
    /// Feasible θ̇₁ intervals (rad/s).
    pub intervals: Vec<Interval>,
    /// The swing problem of this pose.
    pub swing: SwingProblem,
    /// The energy along the velocity line.
    pub energy: EnergyQuadratic,
    /// The physical stationary point η_c (rad/s).
    pub eta_c: Option<f64>,
    /// The stationary point as printed in the paper (rad/s).
    pub eta_c_printed: f64,
}

/// A polyline of one constraint's zero crossings; `bounding[k]` tells whether point `k` lies
/// on the boundary of the feasible region.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintCurve {
    /// The constraint.
    pub constraint: Constraint,
    /// Points (θ₁ rad, θ̇₁ rad/s).
    pub points: Vec<(f64, f64)>,
    /// Per point: every other constraint holds there.
    pub bounding: Vec<bool>,
    /// Per point: the index of its pose in [`Fig6::columns`].
    pub columns: Vec<usize>,
}

/// A feasible state marked in panel (a).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkedState {
    /// Joint angles (rad).
    pub theta: [f64; 2],
    /// Joint velocities (rad/s).
    pub theta_dot: [f64; 2],
    /// Energy under the plan's energy model (J).
    pub energy: f64,
}

/// The data of Fig. 6.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig6 {
    /// Scenario name.
    pub scenario: String,
    /// The arm.
    pub arm: ArmParams,
    /// The object's boundary.
    pub shape: ObjectShape,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// The target (m).
    pub target: Vec2,
    /// The throw state and its time (s).
    pub throw: (ObjectState, f64),
    /// The plan.
    pub plan: Plan,
    /// Every sampled pose near the feasible region, ordered along the boundary within a run.
    pub columns: Vec<StateColumn>,
    /// Zero curves of every constraint that crosses the window.
    pub curves: Vec<ConstraintCurve>,
    /// Constraints that bound the region somewhere in the window, in [`Constraint::ALL`] order.
    pub bounding: Vec<Constraint>,
    /// The window of panel (a): θ₁ (rad) × θ̇₁ (rad/s).
    pub window: Bounds,
    /// The optimum (the plan's state).
    pub optimum: MarkedState,
    /// A non-optimal feasible state.
    pub non_optimal: Option<MarkedState>,
}

fn check(name: &str, v: usize) -> Result<(), VizError> {
    if v == 0 || v > MAX_SAMPLES {
        return Err(VizError::Settings(format!(
            "fig6 {name} must be in 1..={MAX_SAMPLES}, got {v}"
        )));
    }
    Ok(())
}

impl Fig6 {
    /// Plan the scenario and sample the feasible states at the plan's hit time.
    pub fn compute(scenario: &Scenario, settings: &Fig6Settings) -> Result<Fig6, VizError> {
        check("coarse_smooth", settings.coarse_smooth)?;
        check("coarse_edge", settings.coarse_edge)?;
        check("coarse_vertex", settings.coarse_vertex)?;
        check("fine_samples", settings.fine_samples.max(2))?;
        check("velocity_grid", settings.velocity_grid.max(2))?;
        if settings.run_margin > MAX_SAMPLES {
            return Err(VizError::Settings("fig6 run_margin too large".into()));
        }
        let plan = match scenario.plan() {
            PlanOutcome::Planned(p) => *p,
            PlanOutcome::Infeasible(inf) => {
                return Err(VizError::NoPlan {
                    scenario: scenario.name.clone(),
                    summary: inf.summary,
                })
            }
        };
        let problem = &scenario.problem;
        let ctx = HitTime::new(problem, &scenario.throw, scenario.throw_time, plan.hit_time);
        let columns = sample_columns(&ctx, settings);
        let optimum = MarkedState {
            theta: plan.theta,
            theta_dot: plan.theta_dot,
            energy: plan.energy,
        };
        let window = window(&columns, &optimum);
        let curves = constraint_curves(&columns, &window, settings.velocity_grid.max(2));
        let bounding: Vec<Constraint> = Constraint::ALL
            .into_iter()
            .filter(|c| {
                curves.iter().any(|cv| {
                    cv.constraint == *c
                        && cv
                            .points
                            .iter()
                            .zip(&cv.bounding)
                            .any(|(p, b)| *b && window.contains(*p))
                })
            })
            .collect();
        let non_optimal = non_optimal_state(&columns, &optimum);
        Ok(Fig6 {
            scenario: scenario.name.clone(),
            arm: problem.arm.clone(),
            shape: problem.object.shape.clone(),
            gravity: problem.gravity,
            target: problem.target,
            throw: (scenario.throw, scenario.throw_time),
            plan,
            columns,
            curves,
            bounding,
            window,
            optimum,
            non_optimal,
        })
    }

    /// The post-impact object state of the plan.
    pub fn outgoing_state(&self) -> ObjectState {
        let o = &self.plan.object_at_impact;
        ObjectState {
            position: o.position,
            angle: o.angle,
            velocity: self.plan.impact.object_velocity,
            angular_velocity: self.plan.impact.object_angular_velocity,
        }
    }

    /// Runs of neighbouring columns of one (run, branch, root), in boundary order.
    pub fn sheets(&self) -> Vec<Vec<&StateColumn>> {
        let mut keys: Vec<(usize, usize, usize)> = self
            .columns
            .iter()
            .map(|c| (c.run, c.branch, c.root))
            .collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .map(|k| {
                self.columns
                    .iter()
                    .filter(|c| (c.run, c.branch, c.root) == k)
                    .collect()
            })
            .collect()
    }

    /// The shaded region: polygons (θ₁, θ̇₁) between neighbouring columns with the same number
    /// of intervals, one per interval index.
    pub fn region(&self) -> Vec<Vec<(f64, f64)>> {
        let mut out = Vec::new();
        for sheet in self.sheets() {
            let mut start = 0;
            while start < sheet.len() {
                let k = sheet[start].intervals.len();
                let mut end = start + 1;
                while end < sheet.len() && sheet[end].intervals.len() == k && k > 0 {
                    end += 1;
                }
                if k > 0 {
                    let run = &sheet[start..end];
                    for i in 0..k {
                        let mut poly: Vec<(f64, f64)> = run
                            .iter()
                            .map(|c| (c.theta[0], c.intervals[i].hi))
                            .collect();
                        poly.extend(run.iter().rev().map(|c| (c.theta[0], c.intervals[i].lo)));
                        if run.len() == 1 {
                            // A single column: a sliver one pixel wide is drawn as a line.
                            poly.truncate(0);
                            poly.push((run[0].theta[0], run[0].intervals[i].lo));
                            poly.push((run[0].theta[0], run[0].intervals[i].hi));
                        }
                        out.push(poly);
                    }
                }
                start = end;
            }
        }
        out
    }

    /// The η_c curves (physical, printed), per sheet (θ₁ rad, θ̇₁ rad/s).
    pub fn eta_curves(&self) -> (Vec<Polyline>, Vec<Polyline>) {
        let mut physical = Vec::new();
        let mut printed = Vec::new();
        for sheet in self.sheets() {
            let mut cur: Vec<(f64, f64)> = Vec::new();
            for c in &sheet {
                match c.eta_c {
                    Some(e) if e.is_finite() => cur.push((c.theta[0], e)),
                    _ => {
                        if cur.len() > 1 {
                            physical.push(std::mem::take(&mut cur));
                        }
                        cur.clear();
                    }
                }
            }
            if cur.len() > 1 {
                physical.push(cur);
            }
            let p: Vec<(f64, f64)> = sheet
                .iter()
                .filter(|c| c.eta_c_printed.is_finite())
                .map(|c| (c.theta[0], c.eta_c_printed))
                .collect();
            if p.len() > 1 {
                printed.push(p);
            }
        }
        (physical, printed)
    }
}

/// Bisection steps that pin where a sheet of states stops being feasible along the boundary:
/// 40 halvings of a fine step leave a gap far below a pixel.
const EDGE_BISECTIONS: usize = 40;

/// Sample the boundary coarsely; resample each feasible run (grown by the margin) finely; then
/// resample finely again only the part whose θ₁ falls in the window, and pin the ends of the
/// feasible stretches by bisection, so that the region and its corners are drawn sharply.
fn sample_columns(ctx: &HitTime, settings: &Fig6Settings) -> Vec<StateColumn> {
    let fine = settings.fine_samples.max(2);
    // Pass 1: coarse runs, resampled finely with a margin.
    let runs = feasible_runs(ctx, settings);
    let first: Vec<StateColumn> = runs
        .iter()
        .enumerate()
        .flat_map(|(r, &(pi, sa, sb))| sample_range(ctx, r, pi, sa, sb, fine))
        .collect();
    let Some(optimum_like) = first.iter().find(|c| !c.intervals.is_empty()) else {
        return first;
    };
    let provisional = window(
        &first,
        &MarkedState {
            theta: optimum_like.theta,
            theta_dot: [optimum_like.intervals[0].lo, 0.0],
            energy: 0.0,
        },
    );
    // Pass 2: only the stretch of each run whose poses fall in the window.
    let mut columns = Vec::new();
    for (r, &(pi, sa, sb)) in runs.iter().enumerate() {
        let step = (sb - sa) / (fine - 1) as f64;
        let inside: Vec<f64> = first
            .iter()
            .filter(|c| c.run == r && c.theta[0] >= provisional.x0 && c.theta[0] <= provisional.x1)
            .map(|c| c.parameter)
            .collect();
        let lo = inside.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = inside.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            continue;
        }
        let (a, b) = ((lo - step).max(sa), (hi + step).min(sb));
        columns.extend(sample_range(ctx, r, pi, a, b, fine));
    }
    pin_stretch_ends(ctx, columns)
}

/// The runs of feasible coarse samples on each patch, as (patch, start, end) parameter ranges
/// widened by the settings' margin (periodic patches wrap their last run into the first).
fn feasible_runs(ctx: &HitTime, settings: &Fig6Settings) -> Vec<(usize, f64, f64)> {
    let patches = ctx.problem.object.shape.as_shape().patches();
    let density = SamplingDensity {
        smooth: settings.coarse_smooth,
        per_edge: settings.coarse_edge,
        per_vertex: settings.coarse_vertex,
    };
    let mut runs: Vec<(usize, f64, f64)> = Vec::new();
    for (pi, patch) in patches.iter().enumerate() {
        let (lo, hi, periodic) = patch.parameter_range();
        let coarse = patch.samples(&density);
        let n = coarse.len();
        let feasible: Vec<bool> = coarse
            .iter()
            .map(|&s| {
                ctx.evaluate(pi, s)
                    .1
                    .iter()
                    .any(|c| !c.intervals.is_empty())
            })
            .collect();
        let idx = index_runs(&feasible, periodic);
        let step = if periodic {
            (hi - lo) / n as f64
        } else if n > 1 {
            coarse[1] - coarse[0]
        } else {
            hi - lo
        };
        let origin = if periodic { lo } else { coarse[0] };
        let m = settings.run_margin as f64;
        for (a, b) in idx {
            let mut sa = origin + step * (a as f64 - m);
            let mut sb = origin + step * (b as f64 + m);
            if periodic {
                sb = sb.min(sa + (hi - lo));
            } else {
                sa = sa.max(lo);
                sb = sb.min(hi);
            }
            runs.push((pi, sa, sb));
        }
    }
    runs
}

/// The index ranges `[a, b]` of consecutive `true`s; on a periodic patch a run through the
/// end continues from the start (its `a` is then negative).
fn index_runs(feasible: &[bool], periodic: bool) -> Vec<(isize, isize)> {
    let n = feasible.len();
    let mut idx: Vec<(isize, isize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if feasible[i] {
            let a = i;
            while i + 1 < n && feasible[i + 1] {
                i += 1;
            }
            idx.push((a as isize, i as isize));
        }
        i += 1;
    }
    if periodic && idx.len() > 1 {
        let first = idx[0];
        let last = idx[idx.len() - 1];
        if first.0 == 0 && last.1 == n as isize - 1 {
            idx.pop();
            idx[0] = (last.0 - n as isize, first.1);
        }
    }
    idx
}

/// Sort the columns by (run, branch, root, parameter) and add, between each feasible and
/// infeasible neighbour, the last feasible column found by bisection (the stretch's end).
fn pin_stretch_ends(ctx: &HitTime, mut columns: Vec<StateColumn>) -> Vec<StateColumn> {
    columns.sort_by(|a, b| {
        (a.run, a.branch, a.root)
            .cmp(&(b.run, b.branch, b.root))
            .then(a.parameter.total_cmp(&b.parameter))
    });
    let mut extra = Vec::new();
    for w in columns.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if (a.run, a.branch, a.root) != (b.run, b.branch, b.root)
            || a.intervals.is_empty() == b.intervals.is_empty()
        {
            continue;
        }
        let key = (a.branch, a.root);
        let (mut s_in, mut s_out) = if a.intervals.is_empty() {
            (b.parameter, a.parameter)
        } else {
            (a.parameter, b.parameter)
        };
        let mut best: Option<StateColumn> = None;
        for _ in 0..EDGE_BISECTIONS {
            let mid = 0.5 * (s_in + s_out);
            let col = column_at(ctx, a.run, a.patch, mid, key);
            match col {
                Some(c) if !c.intervals.is_empty() => {
                    s_in = mid;
                    best = Some(c);
                }
                _ => s_out = mid,
            }
        }
        extra.extend(best);
    }
    columns.extend(extra);
    columns.sort_by(|a, b| {
        (a.run, a.branch, a.root)
            .cmp(&(b.run, b.branch, b.root))
            .then(a.parameter.total_cmp(&b.parameter))
    });
    columns
}

/// The columns at `count` parameters evenly over `[sa, sb]` of patch `pi`.
fn sample_range(
    ctx: &HitTime,
    run: usize,
    pi: usize,
    sa: f64,
    sb: f64,
    count: usize,
) -> Vec<StateColumn> {
    (0..count)
        .flat_map(|k| {
            let s = sa + (sb - sa) * k as f64 / (count - 1) as f64;
            columns_at(ctx, run, pi, s)
        })
        .collect()
}

/// Every candidate at one contact parameter as a column.
fn columns_at(ctx: &HitTime, run: usize, pi: usize, s: f64) -> Vec<StateColumn> {
    let problem = ctx.problem;
    let arm = &problem.arm;
    let (_, cands) = ctx.evaluate(pi, s);
    cands
        .into_iter()
        .map(|c| {
            let energy = EnergyQuadratic::new(
                arm,
                c.pose.theta,
                c.swing.line,
                problem.gravity,
                problem.settings.energy_model,
            );
            StateColumn {
                run,
                patch: pi,
                parameter: s,
                branch: c.branch,
                root: c.root,
                theta: c.pose.theta,
                intervals: c.intervals.to_vec(),
                swing: c.swing,
                energy,
                eta_c: energy.stationary_point(),
                eta_c_printed: printed_eta_c(arm, c.pose.theta, c.swing.line),
            }
        })
        .collect()
}

/// The column of one (branch, root) at a contact parameter, if that candidate exists.
fn column_at(
    ctx: &HitTime,
    run: usize,
    pi: usize,
    s: f64,
    key: (usize, usize),
) -> Option<StateColumn> {
    columns_at(ctx, run, pi, s)
        .into_iter()
        .find(|c| (c.branch, c.root) == key)
}

/// The window of panel (a): the feasible states (and the optimum), grown on every side.
fn window(columns: &[StateColumn], optimum: &MarkedState) -> Bounds {
    let pts = columns
        .iter()
        .flat_map(|c| {
            c.intervals
                .iter()
                .flat_map(move |iv| [(c.theta[0], iv.lo), (c.theta[0], iv.hi)])
        })
        .chain(std::iter::once((optimum.theta[0], optimum.theta_dot[0])));
    let b = Bounds::of(pts).unwrap_or(Bounds {
        x0: optimum.theta[0] - 0.1,
        x1: optimum.theta[0] + 0.1,
        y0: optimum.theta_dot[0] - 0.1,
        y1: optimum.theta_dot[0] + 0.1,
    });
    let w = (b.x1 - b.x0).max(0.02);
    let h = (b.y1 - b.y0).max(0.05);
    let (cx, cy) = (0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1));
    Bounds {
        x0: cx - w * (0.5 + WINDOW_MARGIN),
        x1: cx + w * (0.5 + WINDOW_MARGIN),
        y0: cy - h * (0.5 + WINDOW_MARGIN),
        y1: cy + h * (0.5 + WINDOW_MARGIN),
    }
}

/// Zero crossings of `constraint` along θ̇₁ in `[y0, y1]` for one pose: sign changes on a
/// grid, refined by bisection; a sign change across a pole (where the slack grows instead of
/// vanishing, as `T_k = Δθ_k/θ̇_k` at θ̇_k = 0) is not a crossing.
pub fn zero_crossings(
    swing: &SwingProblem,
    constraint: Constraint,
    y0: f64,
    y1: f64,
    grid: usize,
) -> Vec<f64> {
    if grid < 2 || y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater) {
        return Vec::new();
    }
    let f = |x: f64| swing.slack(constraint, x);
    let xs: Vec<f64> = (0..grid)
        .map(|k| y0 + (y1 - y0) * k as f64 / (grid - 1) as f64)
        .collect();
    let vs: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
    let mut out = Vec::new();
    for k in 0..grid - 1 {
        let (a, b) = (vs[k], vs[k + 1]);
        if !(a.is_finite() && b.is_finite()) {
            continue;
        }
        if a == 0.0 {
            out.push(xs[k]);
            continue;
        }
        if (a < 0.0) == (b < 0.0) || b == 0.0 {
            continue;
        }
        let x = bisect(f, xs[k], xs[k + 1]);
        let v = f(x);
        if v.is_finite() && v.abs() <= a.abs().min(b.abs()) {
            out.push(x);
        }
    }
    out
}

fn constraint_curves(
    columns: &[StateColumn],
    window: &Bounds,
    grid: usize,
) -> Vec<ConstraintCurve> {
    let tol = JOIN_FRACTION * (window.y1 - window.y0);
    let margin = 0.05 * (window.x1 - window.x0);
    let mut keys: Vec<(usize, usize, usize)> =
        columns.iter().map(|c| (c.run, c.branch, c.root)).collect();
    keys.sort();
    keys.dedup();
    let mut out = Vec::new();
    for constraint in Constraint::ALL {
        for key in &keys {
            let sheet: Vec<usize> = (0..columns.len())
                .filter(|&i| {
                    let c = &columns[i];
                    (c.run, c.branch, c.root) == *key
                        && c.theta[0] >= window.x0 - margin
                        && c.theta[0] <= window.x1 + margin
                })
                .collect();
            let mut open: Vec<ConstraintCurve> = Vec::new();
            for &ci in &sheet {
                let col = &columns[ci];
                let roots = zero_crossings(&col.swing, constraint, window.y0, window.y1, grid);
                let mut next: Vec<ConstraintCurve> = Vec::new();
                for y in roots {
                    let bounding = Constraint::ALL
                        .iter()
                        .filter(|&&c| c != constraint)
                        .all(|&c| col.swing.slack(c, y) >= ON_BOUNDARY_SLACK);
                    let best = open
                        .iter()
                        .enumerate()
                        .filter_map(|(i, ch)| ch.points.last().map(|p| (i, (p.1 - y).abs())))
                        .filter(|(_, d)| *d < tol)
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map(|(i, _)| i);
                    let mut chain = match best {
                        Some(i) => open.swap_remove(i),
                        None => ConstraintCurve {
                            constraint,
                            points: Vec::new(),
                            bounding: Vec::new(),
                            columns: Vec::new(),
                        },
                    };
                    chain.points.push((col.theta[0], y));
                    chain.bounding.push(bounding);
                    chain.columns.push(ci);
                    next.push(chain);
                }
                out.append(&mut open); // not continued: finished
                open = next;
            }
            out.append(&mut open);
        }
    }
    out
}

/// A feasible state away from the optimum: the pose nearest the middle of the feasible θ₁
/// span (the farther half from the optimum if that is at an end), at the middle of its widest
/// interval.
fn non_optimal_state(columns: &[StateColumn], optimum: &MarkedState) -> Option<MarkedState> {
    let feasible: Vec<&StateColumn> = columns.iter().filter(|c| !c.intervals.is_empty()).collect();
    let lo = feasible
        .iter()
        .map(|c| c.theta[0])
        .fold(f64::INFINITY, f64::min);
    let hi = feasible
        .iter()
        .map(|c| c.theta[0])
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return None;
    }
    let mid = 0.5 * (lo + hi);
    let aim = 0.5
        * (mid
            + if (optimum.theta[0] - lo) < (hi - optimum.theta[0]) {
                hi
            } else {
                lo
            });
    let aim = if hi - lo < 1e-6 {
        mid
    } else {
        0.5 * (aim + mid)
    };
    let col = feasible.iter().min_by(|a, b| {
        (a.theta[0] - aim)
            .abs()
            .total_cmp(&(b.theta[0] - aim).abs())
    })?;
    let iv = col
        .intervals
        .iter()
        .max_by(|a, b| (a.hi - a.lo).total_cmp(&(b.hi - b.lo)))?;
    let x = 0.5 * (iv.lo + iv.hi);
    if !col.swing.is_feasible(x) {
        return None;
    }
    Some(MarkedState {
        theta: col.theta,
        theta_dot: [x, col.swing.line.theta2_dot(x)],
        energy: col.energy.eval(x),
    })
}

fn state_text(m: &MarkedState) -> String {
    format!(
        "({:.3}, {:.3}, {:.3}, {:.3}), E = {:.3} J",
        m.theta[0], m.theta[1], m.theta_dot[0], m.theta_dot[1], m.energy
    )
    .replace('-', "\u{2212}")
}

impl Figure for Fig6 {
    fn size(&self) -> (u32, u32) {
        (2000, 900)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        // Panel (a) is the plot plus a column for its legend and the two states, as wide as
        // their text; panel (b) takes the rest.
        let entries = self.state_entries();
        let (lw, _) = draw::legend_size(root, &entries, style)?;
        let font = style.font(LEGEND_FONT);
        let mut tw = 0;
        for line in self.state_lines() {
            tw = tw.max(root.estimate_text_size(&line.0, &font)?.0 as i32);
        }
        let side = lw.max(tw) + style.px(24.0);
        let (left, right) = root.split_horizontally(style.px(PLOT_A_WIDTH) + side);
        self.draw_states(&left, &entries, style)?;
        self.draw_plane(&right, style)
    }
}

impl Fig6 {
    /// The η_c values (physical, printed) of the poses whose θ₁ is in the window (rad/s).
    fn eta_values(&self) -> (Vec<f64>, Vec<f64>) {
        let w = &self.window;
        let inside: Vec<&StateColumn> = self
            .columns
            .iter()
            .filter(|c| c.theta[0] >= w.x0 && c.theta[0] <= w.x1)
            .collect();
        (
            inside
                .iter()
                .filter_map(|c| c.eta_c)
                .filter(|e| e.is_finite())
                .collect(),
            inside
                .iter()
                .map(|c| c.eta_c_printed)
                .filter(|e| e.is_finite())
                .collect(),
        )
    }

    /// Where a curve with these values is when it misses the window (NOTES §1.4: the physical
    /// η_c never lies between the feasible bounds in the paper's example), else nothing.
    fn outside_note(&self, values: &[f64]) -> String {
        let w = &self.window;
        if values.is_empty() {
            return String::new();
        }
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let side = if lo > w.y1 {
            "above"
        } else if hi < w.y0 {
            "below"
        } else {
            return String::new();
        };
        format!(
            " ({side}: {} to {} rad/s)",
            draw::format_number(lo, 2),
            draw::format_number(hi, 2)
        )
    }

    fn constraint_color(&self, c: Constraint) -> RGBColor {
        let i = self.bounding.iter().position(|b| *b == c).unwrap_or(0);
        CATEGORICAL[i % CATEGORICAL.len()]
    }

    /// Panel (a): the feasible states at the hit time in the (θ₁, θ̇₁) plane with the
    /// constraint curves, the η_c curves and the optimum, and beside them the legend and the
    /// states spelled out.
    fn draw_states<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        entries: &[LegendEntry],
        style: &Style,
    ) -> Result<(), VizError> {
        let area = draw::titled(
            area,
            &format!(
                "(a) feasible states at the hit time t = {:.3} s ({})",
                self.plan.hit_time, self.scenario
            ),
            style,
        )?;
        let (plot, side) = area.split_horizontally(style.px(PLOT_A_WIDTH));
        let spec = AxesSpec {
            x_desc: "θ1 (rad)",
            y_desc: "dθ1/dt (rad/s)",
            ..AxesSpec::default()
        };
        let mut ax = draw::axes(&plot, self.window, &spec, style)?;
        self.draw_region(&mut ax)?;
        self.draw_constraint_curves(&mut ax)?;
        self.draw_eta_and_states(&mut ax)?;
        self.draw_state_side(&side, entries, style)
    }

    /// The feasible region filled (a degenerate one as a line).
    fn draw_region<DB: DrawingBackend>(&self, ax: &mut draw::Axes<'_, DB>) -> Result<(), VizError> {
        let s = ax.style;
        for poly in self.region() {
            if poly.len() == 2 {
                ax.line(&poly, s.stroke(style::FEASIBLE_FILL, 2.0))?;
            } else {
                ax.fill(&poly, s.fill(style::FEASIBLE_FILL))?;
            }
        }
        Ok(())
    }

    /// Constraint curves: the whole zero set thin and dashed, the bounding parts solid in the
    /// constraint's colour.
    fn draw_constraint_curves<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
    ) -> Result<(), VizError> {
        let s = ax.style;
        for cv in &self.curves {
            if !self.bounding.contains(&cv.constraint) {
                ax.dashed(&cv.points, s.stroke(style::QUIET, 1.2), 6.0, 5.0)?;
                continue;
            }
            let c = self.constraint_color(cv.constraint);
            ax.dashed(&cv.points, s.stroke(lighten(c, 0.35), 1.5), 6.0, 5.0)?;
            let mut piece: Vec<(f64, f64)> = Vec::new();
            for (p, b) in cv.points.iter().zip(&cv.bounding) {
                if *b {
                    piece.push(*p);
                } else {
                    if piece.len() > 1 {
                        ax.line(&piece, s.stroke(c, 3.5))?;
                    }
                    piece.clear();
                }
            }
            if piece.len() > 1 {
                ax.line(&piece, s.stroke(c, 3.5))?;
            }
        }
        Ok(())
    }

    /// The physical (solid) and printed (dashed) η_c curves, the non-optimal state when there
    /// is one and the optimum.
    fn draw_eta_and_states<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
    ) -> Result<(), VizError> {
        let s = ax.style;
        let (physical, printed) = self.eta_curves();
        for p in &physical {
            ax.line(p, s.stroke(style::INK, 2.5))?;
        }
        for p in &printed {
            ax.dashed(p, s.stroke(style::INK, 2.0), 9.0, 6.0)?;
        }
        if let Some(m) = &self.non_optimal {
            ax.marker(
                (m.theta[0], m.theta_dot[0]),
                Marker::Disc,
                8.0,
                style::NON_OPTIMAL,
            )?;
        }
        let o = &self.optimum;
        ax.marker(
            (o.theta[0], o.theta_dot[0]),
            Marker::Disc,
            8.0,
            style::OPTIMUM,
        )
    }

    /// Beside panel (a): the legend, a little above the middle, and the states spelled out
    /// under it.
    fn draw_state_side<DB: DrawingBackend>(
        &self,
        side: &DrawingArea<DB, Shift>,
        entries: &[LegendEntry],
        style: &Style,
    ) -> Result<(), VizError> {
        let s = *style;
        let (_, sh) = side.dim_in_pixel();
        let lh = draw::legend_size(side, entries, style)?.1;
        let top = ((sh as i32 - lh) / 2 - s.px(60.0)).max(0);
        draw::legend_at(side, entries, (s.px(6.0), top), style)?;
        let font = s.font(LEGEND_FONT);
        let mut y = top + lh + s.px(24.0);
        for (line, color) in self.state_lines() {
            side.draw(&Text::new(
                line,
                (s.px(10.0), y),
                font.clone().color(&color),
            ))?;
            y += s.px(LEGEND_FONT * 1.4);
        }
        Ok(())
    }

    /// The legend of panel (a).
    fn state_entries(&self) -> Vec<LegendEntry> {
        let mut entries = vec![LegendEntry::new(
            Glyph::Patch(style::FEASIBLE_FILL, lighten(style::OPTIMUM, 0.3)),
            "feasible states",
        )];
        for c in &self.bounding {
            entries.push(LegendEntry::new(
                Glyph::Line(self.constraint_color(*c), 3.5),
                c.label(),
            ));
        }
        if self
            .curves
            .iter()
            .any(|cv| !self.bounding.contains(&cv.constraint))
        {
            entries.push(LegendEntry::new(
                Glyph::Dashed(style::QUIET, 1.2),
                "other constraint boundaries",
            ));
        }
        let (physical, printed) = self.eta_values();
        entries.push(LegendEntry::new(
            Glyph::Line(style::INK, 2.5),
            format!("ηc: ∂E/∂(dθ1/dt) = 0{}", self.outside_note(&physical)),
        ));
        entries.push(LegendEntry::new(
            Glyph::Dashed(style::INK, 2.0),
            format!("ηc as printed in the paper{}", self.outside_note(&printed)),
        ));
        entries.push(LegendEntry::new(
            Glyph::Marker(Marker::Disc, style::OPTIMUM, 7.0),
            "optimum (the plan)",
        ));
        if self.non_optimal.is_some() {
            entries.push(LegendEntry::new(
                Glyph::Marker(Marker::Disc, style::NON_OPTIMAL, 7.0),
                "a non-optimal feasible state",
            ));
        }
        entries
    }

    /// The optimum and the non-optimal state spelled out, with their colours.
    fn state_lines(&self) -> Vec<(String, RGBColor)> {
        let mut lines = vec![
            ("x = (θ1, θ2, dθ1/dt, dθ2/dt):".to_string(), style::INK),
            (
                format!("optimum {}", state_text(&self.optimum)),
                style::OPTIMUM,
            ),
        ];
        if let Some(m) = &self.non_optimal {
            lines.push((format!("non-optimal {}", state_text(m)), style::NON_OPTIMAL));
        }
        lines
    }

    fn draw_plane<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let area = draw::titled(area, "(b) the batting at the optimum", style)?;
        let plan = &self.plan;
        let incoming: Vec<(f64, f64)> = flight_path(
            &self.throw.0,
            self.gravity,
            plan.hit_time - self.throw.1,
            200,
        )
        .into_iter()
        .map(xy)
        .collect();
        let flight = (plan.arrival_time - plan.hit_time).max(0.0);
        let outgoing: Vec<(f64, f64)> =
            flight_path(&self.outgoing_state(), self.gravity, flight * 1.08, 200)
                .into_iter()
                .map(xy)
                .collect();
        let outline: Vec<(f64, f64)> = world_outline(&self.shape, &plan.object_at_impact)
            .into_iter()
            .map(xy)
            .collect();
        let arm_pts = arm_points(&self.arm, plan.theta);
        let mut pts = incoming.clone();
        pts.extend(outgoing.iter().copied());
        pts.extend(arm_pts.iter().copied());
        pts.push(xy(self.target));
        let entries = vec![
            LegendEntry::new(Glyph::Arm(style::LINK, style::BAT), "arm at impact"),
            LegendEntry::new(Glyph::Line(style::INCOMING, 2.5), "incoming trajectory"),
            LegendEntry::new(Glyph::Line(style::OUTGOING, 2.5), "outgoing trajectory"),
            LegendEntry::new(
                Glyph::Marker(Marker::Disc, style::INK, 4.0),
                "contact point",
            ),
            LegendEntry::new(Glyph::Marker(Marker::Cross, style::TARGET, 8.0), "target"),
        ];
        let mut ax = draw::plane_axes(&area, &pts, 0.05, &entries, style)?;
        let s = *style;
        ax.line(&incoming, s.stroke(style::INCOMING, 2.5))?;
        ax.line(&outgoing, s.stroke(style::OUTGOING, 2.5))?;
        ax.outline(
            &outline,
            s.stroke(style::INCOMING, 1.5),
            Some(s.fill(lighten(style::INCOMING, 0.7))),
        )?;
        ax.base()?;
        ax.arm(&self.arm, plan.theta, &ArmLook::default())?;
        ax.marker(xy(plan.contact_point), Marker::Disc, 4.0, style::INK)?;
        ax.marker(xy(self.target), Marker::Cross, 10.0, style::TARGET)?;
        let mut avoid = pts;
        avoid.extend(outline);
        ax.legend_avoiding(&entries, &avoid)
    }
}

/// Points along the arm at `theta` (for keeping legends off it).
pub fn arm_points(arm: &ArmParams, theta: [f64; 2]) -> Vec<(f64, f64)> {
    let (_, b1) = arm.bat_segment(theta);
    let j2 = arm.joint2(theta);
    (0..=20)
        .flat_map(|k| {
            let u = k as f64 / 20.0;
            [xy(j2 * u), xy(j2 + (b1 - j2) * u)]
        })
        .collect()
}
