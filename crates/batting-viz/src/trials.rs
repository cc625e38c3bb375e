//! The `trials` figure: where the batted throws of a simulated experiment (`batting trials`,
//! issue 3) went. Per policy, a column with (top) the closest-approach point of every batted
//! throw around the target, with the Table II circles of 0.1 m and 0.3 m, and (bottom) the
//! histogram of the miss distances.
//!
//! The closest-approach *point* is not in a trial record (only its distance and time are), so
//! it is recomputed here from what is: the object's state just after the impact
//! (`impact.object_after`, at `contact.time`) flown by the world's own free flight
//! ([`Flight::simulate`], drag included, the same settings as the trial) to the recorded
//! `arrival_time`. The recomputed distance to the target must equal the recorded
//! `miss_distance` ([`MISS_AGREEMENT`]): a trace made with another scenario or drag setting is
//! an error, not a wrong picture.

use crate::draw::{self, AxesSpec, Glyph, LegendEntry, Marker};
use crate::geometry::{xy, Bounds};
use crate::style::{self, lighten, Style, LEGEND_FONT, TITLE_FONT};
use crate::{Figure, VizError};
use batting::flight::{Aerodynamics, ObjectState};
use batting::math::Vec2;
use batting::scenario::Scenario;
use batting_sim::montecarlo::run_trials;
use batting_sim::outcome::{
    classify, median, quantile, Happening, Outcome, CLOSE_DISTANCE, SUCCESS_DISTANCE,
};
use batting_sim::trial::{Experiment, TrialRecord};
use batting_sim::world::Flight;
use batting_sim::{Policy, SimSettings};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The recomputed miss distance must agree with the recorded one to this (m). The flight is
/// recomputed with the same deterministic integrator from the recorded state, which a trace
/// holds to the last bit or so (serde_json's default float parser is not always correctly
/// rounded); that moves the closest approach by nanometres. 1 µm is far below anything drawn
/// and far above that, while a trace from another scenario or drag setting misses by
/// centimetres or more.
pub const MISS_AGREEMENT: f64 = 1e-6;

/// Settings of the figure when it runs the trials itself. Defaults are documented per field.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialsSettings {
    /// Throws per policy. Default 300.
    pub n: u64,
    /// Master seed (trial `i` is trial `i` of `batting trials --seed S`). Default 1.
    pub seed: u64,
    /// The policies run, one column each. Default paper, replan, perfect.
    pub policies: Vec<Policy>,
    /// The simulation's settings; `policy` is replaced by each of `policies`. Default
    /// [`SimSettings::default`].
    pub sim: SimSettings,
    /// Width of a histogram bin (m). Default 0.02.
    pub bin_width: f64,
}

impl Default for TrialsSettings {
    fn default() -> Self {
        TrialsSettings {
            n: 300,
            seed: 1,
            policies: vec![Policy::Paper, Policy::Replan, Policy::Perfect],
            sim: SimSettings::default(),
            bin_width: 0.02,
        }
    }
}

/// Most throws per policy the figure runs itself (the CLI's `batting trials` allows more).
pub const MAX_TRIALS: u64 = 1_000_000;

/// Where one batted throw went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Trial index.
    pub index: u64,
    /// The closest-approach point of the centre of mass (m).
    pub point: Vec2,
    /// Its distance from the target: the miss distance (m).
    pub miss: f64,
    /// The outcome (success, close or missed target).
    pub outcome: Outcome,
}

/// The trials of one policy.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyTrials {
    /// The column's label: the policy name (or a trace's label).
    pub label: String,
    /// Trials in the run.
    pub trials: usize,
    /// Count per outcome, in [`Outcome::ALL`] order.
    pub counts: [usize; 6],
    /// Every batted throw, in index order.
    pub approaches: Vec<Approach>,
}

impl PolicyTrials {
    /// Count of one outcome.
    pub fn count(&self, o: Outcome) -> usize {
        Outcome::ALL
            .iter()
            .position(|x| *x == o)
            .map(|i| self.counts[i])
            .unwrap_or(0)
    }

    /// Throws with a plan (the denominator of Table II).
    pub fn planned(&self) -> usize {
        Outcome::ALL
            .iter()
            .zip(self.counts)
            .filter(|(o, _)| o.is_planned())
            .map(|(_, k)| k)
            .sum()
    }

    /// Median miss distance over the batted throws (m).
    pub fn median_miss(&self) -> Option<f64> {
        median(&self.approaches.iter().map(|a| a.miss).collect::<Vec<_>>())
    }

    /// No trial yet, in a column labelled `label`.
    fn empty(label: String) -> PolicyTrials {
        PolicyTrials {
            label,
            trials: 0,
            counts: [0; 6],
            approaches: Vec::new(),
        }
    }

    /// From the records of a run of `exp` (any order).
    pub fn from_records(
        exp: &Experiment,
        label: &str,
        records: &[TrialRecord],
    ) -> Result<PolicyTrials, VizError> {
        let mut run = PolicyTrials::empty(label.to_string());
        for r in records {
            let batted = match (&r.contact, &r.impact, r.arrival_time, r.miss_distance) {
                (Some(c), Some(i), Some(t), Some(m)) => Some(Batted {
                    contact_time: c.time,
                    after: i.object_after,
                    arrival_time: t,
                    miss: m,
                    aero: Aerodynamics {
                        drag: r.world.drag_coefficient,
                        magnus: r.world.magnus_coefficient,
                    },
                }),
                _ => None,
            };
            run.add(
                exp,
                r.index,
                r.outcome,
                batted,
                &format!("trial {}", r.index),
            )?;
        }
        run.approaches.sort_by_key(|a| a.index);
        Ok(run)
    }

    /// From a `batting trials --trace` file (one JSON trial record per line) of a run of
    /// `exp`'s scenario and drag. `label` names the column; `None` takes the lines' `policy`
    /// field if they have one, else [`infer_policy`].
    pub fn from_trace(
        exp: &Experiment,
        label: Option<&str>,
        text: &str,
    ) -> Result<PolicyTrials, VizError> {
        let lines = trace_lines(text)?;
        let mut run = PolicyTrials::empty(String::new());
        for (line_no, v) in &lines {
            let what = format!("trace line {line_no}");
            let bad = |field: &str| VizError::Settings(format!("{what}: bad or missing `{field}`"));
            let key = v["outcome"].as_str().ok_or_else(|| bad("outcome"))?;
            let outcome = Outcome::ALL
                .into_iter()
                .find(|o| o.key() == key)
                .ok_or_else(|| bad("outcome"))?;
            let index = v["index"].as_u64().ok_or_else(|| bad("index"))?;
            let batted = Batted::from_trace_line(exp, v, &what)?;
            run.add(exp, index, outcome, batted, &what)?;
        }
        run.label = match label {
            Some(l) => l.to_string(),
            None => trace_label(&lines),
        };
        run.approaches.sort_by_key(|a| a.index);
        Ok(run)
    }

    /// Count one trial; for a batted one (contact time, state after the impact, arrival time,
    /// miss distance) recompute its closest-approach point.
    fn add(
        &mut self,
        exp: &Experiment,
        index: u64,
        outcome: Outcome,
        batted: Option<Batted>,
        what: &str,
    ) -> Result<(), VizError> {
        self.trials += 1;
        if let Some(i) = Outcome::ALL.iter().position(|o| *o == outcome) {
            self.counts[i] += 1;
        }
        let is_batted = matches!(
            outcome,
            Outcome::Success | Outcome::Close | Outcome::MissedTarget
        );
        if is_batted != batted.is_some() {
            return Err(VizError::Settings(format!(
                "{what}: outcome `{}` {} a miss distance",
                outcome.key(),
                if is_batted { "without" } else { "with" }
            )));
        }
        if let Some(b) = batted {
            let miss = b.miss;
            if classify(Happening::Batted(miss)) != outcome {
                return Err(VizError::Settings(format!(
                    "{what}: outcome `{}` disagrees with the miss distance {miss} m",
                    outcome.key()
                )));
            }
            let point =
                closest_approach_point(exp, b.aero, b.contact_time, &b.after, b.arrival_time);
            let target = exp.problem.target;
            let recomputed = (point - target).norm();
            if !(recomputed - miss).abs().le(&MISS_AGREEMENT) {
                return Err(VizError::Settings(format!(
                    "{what}: the recorded miss distance {miss:.6} m is not that of the flight \
                     recomputed for scenario `{}` with drag k = {} 1/m ({recomputed:.6} m): \
                     give the scenario and --drag of the run",
                    exp.scenario, exp.drag.coefficient
                )));
            }
            self.approaches.push(Approach {
                index,
                point,
                miss,
                outcome,
            });
        }
        Ok(())
    }
}

/// What a record says of a batted throw, enough to recompute where it went.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Batted {
    /// When the bat struck (s).
    contact_time: f64,
    /// The object's state just after the impact.
    after: ObjectState,
    /// When the closest approach to the target happens (s).
    arrival_time: f64,
    /// The recorded miss distance (m).
    miss: f64,
    /// The trial's true air.
    aero: Aerodynamics,
}

impl Batted {
    /// The batted throw of trace line `v` (`what` names it in errors); `None` without a miss
    /// distance. A trace flown with air drag does not belong to a drag-free experiment, nor
    /// the other way round.
    fn from_trace_line(
        exp: &Experiment,
        v: &serde_json::Value,
        what: &str,
    ) -> Result<Option<Batted>, VizError> {
        if v["miss_distance"].is_null() {
            return Ok(None);
        }
        let bad = |field: &str| VizError::Settings(format!("{what}: bad or missing `{field}`"));
        let miss = v["miss_distance"]
            .as_f64()
            .ok_or_else(|| bad("miss_distance"))?;
        let arrival_time = v["arrival_time"]
            .as_f64()
            .ok_or_else(|| bad("arrival_time"))?;
        let contact_time = v["contact"]["time"]
            .as_f64()
            .ok_or_else(|| bad("contact.time"))?;
        let after: ObjectState = serde_json::from_value(v["impact"]["object_after"].clone())
            .map_err(|_| bad("impact.object_after"))?;
        let aero = trace_aero(exp, &v["world"]);
        if (aero.drag > 0.0) != (exp.drag.coefficient > 0.0) {
            return Err(VizError::Settings(format!(
                "{what}: the trace's drag k = {} 1/m does not match the experiment's \
                 k = {} 1/m (the flight recomputed would differ): give the scenario and \
                 --drag of the run",
                aero.drag, exp.drag.coefficient
            )));
        }
        Ok(Some(Batted {
            contact_time,
            after,
            arrival_time,
            miss,
            aero,
        }))
    }
}

/// The trial's true air from a trace line's `world` (a trace of the lab world says it; an
/// older trace's world is the experiment's drag without lift).
fn trace_aero(exp: &Experiment, w: &serde_json::Value) -> Aerodynamics {
    match (
        w["drag_coefficient"].as_f64(),
        w["magnus_coefficient"].as_f64(),
    ) {
        (Some(drag), Some(magnus)) => Aerodynamics { drag, magnus },
        _ => Aerodynamics::from(exp.drag),
    }
}

/// A trace's non-blank lines, parsed, with their line numbers (from 1); an error for a line
/// that is not JSON or a trace without any.
fn trace_lines(text: &str) -> Result<Vec<(usize, serde_json::Value)>, VizError> {
    let mut lines = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: serde_json::Value = serde_json::from_str(line)
            .map_err(|e| VizError::Settings(format!("trace line {}: not JSON: {e}", k + 1)))?;
        lines.push((k + 1, v));
    }
    if lines.is_empty() {
        return Err(VizError::Settings("the trace holds no trial".into()));
    }
    Ok(lines)
}

/// The column's label of an unlabelled trace: its first line's `policy`, else the policy
/// [`infer_policy`] reads from all its lines.
fn trace_label(lines: &[(usize, serde_json::Value)]) -> String {
    lines[0].1["policy"]
        .as_str()
        .map(str::to_string)
        .unwrap_or_else(|| {
            infer_policy(lines.iter().map(|(_, v)| v))
                .name()
                .to_string()
        })
}

/// The policy a trace (which does not name it) was most likely run with: `perfect` plans
/// without an estimate, `replan` makes more than one plan in some throw, else `paper`.
pub fn infer_policy<'a>(lines: impl Iterator<Item = &'a serde_json::Value>) -> Policy {
    let mut any_plan = false;
    let mut replanned = false;
    let mut estimated = false;
    for v in lines {
        if !v["plan"].is_null() {
            any_plan = true;
            estimated |= !v["estimate"].is_null();
        }
        replanned |= v["plans_made"].as_u64().unwrap_or(0) > 1;
    }
    if any_plan && !estimated {
        Policy::Perfect
    } else if replanned {
        Policy::Replan
    } else {
        Policy::Paper
    }
}

/// The centre of mass at `arrival` (s) of the free flight leaving the impact at `t_contact`
/// (s) in `after`, flown as the trial flies it (the trial's true air `aero`, the world's step,
/// floor and horizon).
pub fn closest_approach_point(
    exp: &Experiment,
    aero: Aerodynamics,
    t_contact: f64,
    after: &ObjectState,
    arrival: f64,
) -> Vec2 {
    let w = &exp.settings.world;
    let floor = w.floor.min(exp.problem.target.y);
    let post = Flight::simulate(
        *after,
        t_contact,
        aero,
        exp.problem.gravity,
        w.step,
        floor,
        w.horizon,
    );
    post.state_at(arrival).position
}

/// The data of the trials figure.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialsFigure {
    /// Scenario name.
    pub scenario: String,
    /// The target (m).
    pub target: Vec2,
    /// The master seed, when known.
    pub seed: Option<u64>,
    /// One column per policy.
    pub runs: Vec<PolicyTrials>,
    /// Half-width of the closest-approach panels about the target (m).
    pub view_radius: f64,
    /// Largest miss distance binned; larger ones are counted in the last bar (m).
    pub histogram_max: f64,
    /// Width of a histogram bin (m).
    pub bin_width: f64,
}

/// Where the circles are labelled: the polar angle on the circle (rad), lower right.
const LABEL_ANGLE: f64 = -0.6;
/// Smallest half-width of the closest-approach panels (m): the 0.3 m circle with room.
const MIN_VIEW_RADIUS: f64 = 0.4;
/// Largest half-width of the closest-approach panels (m): beyond, points are drawn at the edge.
const MAX_VIEW_RADIUS: f64 = 1.5;
/// Smallest and largest binned miss distance (m).
const HISTOGRAM_RANGE: (f64, f64) = (0.5, 2.0);
/// Most histogram bins (a readable bar is a few pixels wide).
const MAX_BINS: usize = 200;

impl TrialsFigure {
    /// The figure of `runs` of one scenario (`exp`), one column each.
    pub fn new(
        exp: &Experiment,
        seed: Option<u64>,
        runs: Vec<PolicyTrials>,
        bin_width: f64,
    ) -> Result<TrialsFigure, VizError> {
        if runs.is_empty() {
            return Err(VizError::Settings("no run to draw".into()));
        }
        if !(bin_width.is_finite() && bin_width > 0.0) {
            return Err(VizError::Settings(format!(
                "the histogram bin width must be a positive length in m, got {bin_width}"
            )));
        }
        let mut misses: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.approaches.iter().map(|a| a.miss))
            .filter(|m| m.is_finite())
            .collect();
        misses.sort_by(|a, b| a.total_cmp(b));
        let round_up = |v: f64, step: f64| (v / step).ceil() * step;
        let view_radius = quantile(&misses, 0.9)
            .map(|q| round_up(q * 1.15, 0.1))
            .unwrap_or(MIN_VIEW_RADIUS)
            .clamp(MIN_VIEW_RADIUS, MAX_VIEW_RADIUS);
        let histogram_max = quantile(&misses, 0.97)
            .map(|q| round_up(q * 1.05, 0.1))
            .unwrap_or(HISTOGRAM_RANGE.0)
            .clamp(HISTOGRAM_RANGE.0, HISTOGRAM_RANGE.1);
        let bin_width = bin_width.max(histogram_max / MAX_BINS as f64);
        Ok(TrialsFigure {
            scenario: exp.scenario.clone(),
            target: exp.problem.target,
            seed,
            runs,
            view_radius,
            histogram_max,
            bin_width,
        })
    }

    /// Run `settings.n` trials of each of `settings.policies` on `scenario` (rayon's pool)
    /// and draw them.
    pub fn run(scenario: &Scenario, settings: &TrialsSettings) -> Result<TrialsFigure, VizError> {
        if settings.n == 0 || settings.n > MAX_TRIALS {
            return Err(VizError::Settings(format!(
                "the number of throws must be in 1..={MAX_TRIALS}, got {}",
                settings.n
            )));
        }
        if settings.policies.is_empty() {
            return Err(VizError::Settings("no policy to run".into()));
        }
        let mut runs = Vec::new();
        let mut first: Option<Experiment> = None;
        for policy in &settings.policies {
            let sim = SimSettings {
                policy: *policy,
                ..settings.sim.clone()
            };
            let exp = Experiment::new(scenario, sim)?;
            let records = run_trials(&exp, settings.seed, settings.n, &|| {});
            runs.push(PolicyTrials::from_records(&exp, policy.name(), &records)?);
            first.get_or_insert(exp);
        }
        let exp = first.ok_or_else(|| VizError::Settings("no policy to run".into()))?;
        TrialsFigure::new(&exp, Some(settings.seed), runs, settings.bin_width)
    }

    /// Histogram counts: `bins` bars of [`Self::bin_width`] from 0, the last one also holding
    /// every miss at or beyond [`Self::histogram_max`].
    pub fn histogram(&self, run: &PolicyTrials) -> Vec<usize> {
        let bins = self.bins();
        let mut counts = vec![0usize; bins];
        for a in &run.approaches {
            let k = if a.miss.is_finite() {
                ((a.miss / self.bin_width).floor().max(0.0) as usize).min(bins - 1)
            } else {
                bins - 1
            };
            counts[k] += 1;
        }
        counts
    }

    /// Number of histogram bins.
    pub fn bins(&self) -> usize {
        ((self.histogram_max / self.bin_width).round() as usize).clamp(1, MAX_BINS)
    }

    fn policy_color(&self, k: usize) -> RGBColor {
        match self.runs[k].label.as_str() {
            "paper" => style::INCOMING,
            "replan" => POLICY_REPLAN,
            "perfect" => POLICY_PERFECT,
            _ => style::CATEGORICAL[k % style::CATEGORICAL.len()],
        }
    }
}

/// The `replan` policy's colour.
const POLICY_REPLAN: RGBColor = RGBColor(148, 103, 189);
/// The `perfect` policy's colour.
const POLICY_PERFECT: RGBColor = RGBColor(140, 86, 75);
/// Success (< 0.1 m).
const SUCCESS: RGBColor = RGBColor(0, 150, 60);
/// Close (< 0.3 m).
const CLOSE: RGBColor = RGBColor(245, 130, 20);
/// Missed target (≥ 0.3 m).
const MISSED: RGBColor = RGBColor(214, 39, 40);

fn outcome_color(o: Outcome) -> RGBColor {
    match o {
        Outcome::Success => SUCCESS,
        Outcome::Close => CLOSE,
        _ => MISSED,
    }
}

/// Width of one policy's column (logical px).
const COLUMN_WIDTH: u32 = 700;
/// Height of the figure's title row (logical px).
const HEADER: f64 = TITLE_FONT * 1.8;
/// Height of the closest-approach panels (logical px).
const SCATTER_HEIGHT: u32 = 780;
/// Height of the histograms (logical px).
const HISTOGRAM_HEIGHT: u32 = 470;

impl Figure for TrialsFigure {
    fn size(&self) -> (u32, u32) {
        let w = COLUMN_WIDTH * self.runs.len().max(1) as u32;
        (
            w.max(900),
            HEADER as u32 + SCATTER_HEIGHT + HISTOGRAM_HEIGHT,
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let n: Vec<usize> = self.runs.iter().map(|r| r.trials).collect();
        let throws = if n.iter().all(|k| *k == n[0]) {
            format!("{} throws per policy", n[0])
        } else {
            "throws per policy as counted below".to_string()
        };
        let seed = self.seed.map(|s| format!(", seed {s}")).unwrap_or_default();
        let area = draw::titled(
            root,
            &format!(
                "Where the batted throws went: {} ({throws}{seed})",
                self.scenario
            ),
            style,
        )?;
        let (top, bottom) = area.split_vertically(style.px(SCATTER_HEIGHT as f64));
        let ymax = self
            .runs
            .iter()
            .map(|r| self.histogram(r).into_iter().max().unwrap_or(0))
            .max()
            .unwrap_or(0);
        let letters = "abcdefghijklmnopqrstuvwxyz";
        let columns = (1, self.runs.len());
        let cells = top
            .split_evenly(columns)
            .into_iter()
            .zip(bottom.split_evenly(columns));
        for (k, (upper, lower)) in cells.enumerate() {
            let letter = letters.chars().nth(k % 26).unwrap_or('a');
            self.draw_scatter(&upper, k, letter, style)?;
            self.draw_histogram(&lower, k, ymax, style)?;
        }
        Ok(())
    }
}

fn fmt_m(v: f64) -> String {
    draw::format_number(v, if v < 1.0 { 3 } else { 2 })
}

/// The Table II circles and lines: success within 0.1 m, close within 0.3 m, with their labels.
const TABLE_II_RADII: [(f64, &str); 2] = [(SUCCESS_DISTANCE, "0.1 m"), (CLOSE_DISTANCE, "0.3 m")];

/// The batted outcomes in drawing order: the worse ones on top.
const BATTED_OUTCOMES: [Outcome; 3] = [Outcome::Success, Outcome::Close, Outcome::MissedTarget];

impl TrialsFigure {
    /// Panel (letter) of column `k`: every batted throw's closest-approach point around the
    /// target, with the Table II circles and a legend of the counts.
    fn draw_scatter<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        k: usize,
        letter: char,
        style: &Style,
    ) -> Result<(), VizError> {
        let run = &self.runs[k];
        let area = scatter_header(area, run, letter, style)?;
        let t = xy(self.target);
        let r = self.view_radius;
        let bounds = Bounds {
            x0: t.0 - r,
            x1: t.0 + r,
            y0: t.1 - r,
            y1: t.1 + r,
        };
        let spec = AxesSpec {
            equal_aspect: true,
            ticks: 6,
            ..AxesSpec::default()
        };
        let mut ax = draw::axes(&area, bounds, &spec, style)?;
        let shown = ax.bounds;
        let labels = draw_table_circles(&mut ax, t, style)?;
        let beyond = draw_approaches(&mut ax, run, t, &shown, style)?;
        ax.marker(t, Marker::Cross, 11.0, style::INK)?;
        let entries = scatter_legend(run, beyond);
        // The legend avoids the points (those beyond at the edge), the labels and the target.
        let mut pts: Vec<(f64, f64)> = run
            .approaches
            .iter()
            .map(|a| clamp_to_box(t, xy(a.point), &shown))
            .collect();
        pts.extend(labels);
        pts.push(t);
        ax.legend_avoiding(&entries, &pts)
    }

    /// Histogram of column `k`'s miss distances on a count axis up to `ymax`, over the Table II
    /// bands, with the last bar's overflow noted.
    fn draw_histogram<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        k: usize,
        ymax: usize,
        style: &Style,
    ) -> Result<(), VizError> {
        let run = &self.runs[k];
        let color = self.policy_color(k);
        let entries = histogram_legend(run, color);
        let top = (ymax.max(1) as f64) * 1.08;
        let spec = AxesSpec {
            x_desc: "miss distance (m)",
            y_desc: "throws",
            headroom: draw::legend_height(&entries) + 22.0,
            ticks: 6,
            ..AxesSpec::default()
        };
        let bounds = Bounds {
            x0: 0.0,
            x1: self.histogram_max,
            y0: 0.0,
            y1: top,
        };
        let mut ax = draw::axes(area, bounds, &spec, style)?;
        let y1 = ax.bounds.y1;
        let plot = ax.chart.plotting_area().clone();
        self.draw_bands(&plot, y1, style)?;
        self.draw_bars(&plot, &self.histogram(run), color, style)?;
        for (x, label) in TABLE_II_RADII {
            ax.dashed(
                &[(x, 0.0), (x, y1)],
                style.stroke(style::INK, 1.6),
                8.0,
                5.0,
            )?;
            ax.text(
                label,
                (x, y1 * 0.62),
                (5.0, 0.0),
                Pos::new(HPos::Left, VPos::Center),
                LEGEND_FONT,
                style::INK,
            )?;
        }
        self.note_overflow(&mut ax, run, y1)?;
        draw::legend(
            &ax.plot_area(),
            &entries,
            draw::Corner::UpperRight,
            10.0,
            style,
        )
    }

    /// Table II's bands behind the bars: success (< 0.1 m) and close (< 0.3 m), up to `y1`.
    fn draw_bands<DB: DrawingBackend>(
        &self,
        plot: &draw::PlotArea<DB>,
        y1: f64,
        style: &Style,
    ) -> Result<(), VizError> {
        let s = *style;
        plot.draw(&Rectangle::new(
            [(0.0, 0.0), (SUCCESS_DISTANCE, y1)],
            s.fill_alpha(SUCCESS, 0.08),
        ))?;
        plot.draw(&Rectangle::new(
            [
                (SUCCESS_DISTANCE, 0.0),
                (CLOSE_DISTANCE.min(self.histogram_max), y1),
            ],
            s.fill_alpha(CLOSE, 0.08),
        ))?;
        Ok(())
    }

    /// The histogram's non-empty bars of `counts`, filled light in `color` and edged in it.
    fn draw_bars<DB: DrawingBackend>(
        &self,
        plot: &draw::PlotArea<DB>,
        counts: &[usize],
        color: RGBColor,
        style: &Style,
    ) -> Result<(), VizError> {
        let s = *style;
        let w = self.bin_width;
        for (i, c) in counts.iter().enumerate() {
            if *c == 0 {
                continue;
            }
            let (a, b) = (i as f64 * w, ((i + 1) as f64 * w).min(self.histogram_max));
            let bar = [(a, 0.0), (b, *c as f64)];
            plot.draw(&Rectangle::new(bar, s.fill(lighten(color, 0.25))))?;
            plot.draw(&Rectangle::new(bar, s.stroke(color, 1.0)))?;
        }
        Ok(())
    }

    /// How many misses the last bar holds at or beyond the histogram's range, when any.
    fn note_overflow<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
        run: &PolicyTrials,
        y1: f64,
    ) -> Result<(), VizError> {
        let over = run
            .approaches
            .iter()
            .filter(|a| a.miss >= self.histogram_max || a.miss.is_nan())
            .count();
        if over > 0 {
            ax.text(
                &format!("last bar: {over} at ≥ {} m", fmt_m(self.histogram_max)),
                (self.histogram_max, y1 * 0.45),
                (-6.0, 0.0),
                Pos::new(HPos::Right, VPos::Center),
                LEGEND_FONT,
                style::INK,
            )?;
        }
        Ok(())
    }
}

/// The scatter panel's title and its note of the unbatted throws; returns the area below.
fn scatter_header<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &PolicyTrials,
    letter: char,
    style: &Style,
) -> Result<DrawingArea<DB, Shift>, VizError> {
    let s = *style;
    let title = format!(
        "({letter}) {}: {} batted of {} planned ({} throws)",
        run.label,
        run.approaches.len(),
        run.planned(),
        run.trials
    );
    let area = draw::titled(area, &title, style)?;
    let (note, area) = area.split_vertically(s.px(LEGEND_FONT * 1.5));
    let (nw, nh) = note.dim_in_pixel();
    note.draw(&Text::new(
        format!(
            "missed object {}, no plan {}, never in reach {}",
            run.count(Outcome::MissedObject),
            run.count(Outcome::NoPlan),
            run.count(Outcome::OutOfReach)
        ),
        (nw as i32 / 2, nh as i32 / 2),
        s.font(LEGEND_FONT)
            .color(&style::QUIET)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    Ok(area)
}

/// The Table II circles about the target `t` (m), dashed, labelled on their lower right;
/// returns where the labels are (m).
fn draw_table_circles<DB: DrawingBackend>(
    ax: &mut draw::Axes<'_, DB>,
    t: (f64, f64),
    style: &Style,
) -> Result<Vec<(f64, f64)>, VizError> {
    let mut labels = Vec::new();
    for (radius, label) in TABLE_II_RADII {
        let ring: Vec<(f64, f64)> = (0..=128)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 128.0;
                (t.0 + radius * a.cos(), t.1 + radius * a.sin())
            })
            .collect();
        ax.dashed(&ring, style.stroke(style::INK, 1.6), 8.0, 5.0)?;
        // Lower right: the throws that fall short (drag) gather lower left.
        let at = (
            t.0 + radius * LABEL_ANGLE.cos(),
            t.1 + radius * LABEL_ANGLE.sin(),
        );
        ax.text(
            label,
            at,
            (5.0, 3.0),
            Pos::new(HPos::Left, VPos::Top),
            LEGEND_FONT,
            style::INK,
        )?;
        labels.push(at);
    }
    Ok(labels)
}

/// The batted throws' closest-approach points, coloured by outcome, the worse on top; those
/// beyond the view `shown` drawn hollow at its edge on the ray from the target `t`. Returns
/// how many were beyond.
fn draw_approaches<DB: DrawingBackend>(
    ax: &mut draw::Axes<'_, DB>,
    run: &PolicyTrials,
    t: (f64, f64),
    shown: &Bounds,
    style: &Style,
) -> Result<usize, VizError> {
    let s = *style;
    let mut beyond = 0;
    for o in BATTED_OUTCOMES {
        for a in run.approaches.iter().filter(|a| a.outcome == o) {
            let p = xy(a.point);
            let c = outcome_color(o);
            if shown.contains(p) {
                ax.chart.plotting_area().draw(&Circle::new(
                    p,
                    s.px(4.5).max(1),
                    s.fill_alpha(c, 0.75),
                ))?;
            } else {
                beyond += 1;
                let edge = clamp_to_box(t, p, shown);
                ax.chart.plotting_area().draw(&Circle::new(
                    edge,
                    s.px(5.0).max(1),
                    s.stroke(c, 2.0),
                ))?;
            }
        }
    }
    Ok(beyond)
}

/// The scatter's legend: the target, each batted outcome's count (best first) and, when any,
/// the throws drawn at the edge.
fn scatter_legend(run: &PolicyTrials, beyond: usize) -> Vec<LegendEntry> {
    let mut entries = vec![LegendEntry::new(
        Glyph::Marker(Marker::Cross, style::INK, 8.0),
        "target",
    )];
    for o in BATTED_OUTCOMES.iter().rev() {
        entries.push(LegendEntry::new(
            Glyph::Marker(Marker::Disc, outcome_color(*o), 5.0),
            format!("{}: {}", o.label(), run.count(*o)),
        ));
    }
    if beyond > 0 {
        entries.push(LegendEntry::new(
            Glyph::Marker(Marker::Ring, style::QUIET, 5.0),
            format!("beyond the view, at its edge: {beyond}"),
        ));
    }
    entries
}

/// The histogram's legend: the run's batted count and median miss in its colour.
fn histogram_legend(run: &PolicyTrials, color: RGBColor) -> Vec<LegendEntry> {
    let label = match run.median_miss() {
        Some(m) => format!(
            "{}: {} batted, median miss {} m",
            run.label,
            run.approaches.len(),
            fmt_m(m)
        ),
        None => format!("{}: no throw batted", run.label),
    };
    vec![LegendEntry::new(
        Glyph::Patch(lighten(color, 0.25), color),
        label,
    )]
}

/// The point where the ray from `c` (inside `b`) towards `p` leaves `b`.
fn clamp_to_box(c: (f64, f64), p: (f64, f64), b: &Bounds) -> (f64, f64) {
    let (dx, dy) = (p.0 - c.0, p.1 - c.1);
    let mut s: f64 = 1.0;
    if dx > 0.0 {
        s = s.min((b.x1 - c.0) / dx);
    } else if dx < 0.0 {
        s = s.min((b.x0 - c.0) / dx);
    }
    if dy > 0.0 {
        s = s.min((b.y1 - c.1) / dy);
    } else if dy < 0.0 {
        s = s.min((b.y0 - c.1) / dy);
    }
    if s >= 1.0 {
        return p; // inside
    }
    let s = s.max(0.0) * 0.985; // just inside, so the marker is drawn
    (c.0 + s * dx, c.1 + s * dy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_beyond_the_view_are_moved_onto_its_edge_towards_them() {
        let b = Bounds {
            x0: -1.0,
            x1: 1.0,
            y0: -1.0,
            y1: 1.0,
        };
        let e = clamp_to_box((0.0, 0.0), (4.0, 2.0), &b);
        assert!((e.0 - 0.985).abs() < 1e-12 && (e.1 - 0.4925).abs() < 1e-12);
        assert!(b.contains(e));
        assert_eq!(clamp_to_box((0.0, 0.0), (0.5, -0.2), &b), (0.5, -0.2));
    }
}
