//! `batting trials` (the simulated experiment, Table II by Monte Carlo) and `batting trial`
//! (one trial in full detail).
//!
//! Both build a [`batting_sim::trial::Experiment`] from a scenario (object, arm, target,
//! restitution) and the simulation's settings; throws are generated (the scenario's own throw
//! is not used). Bad settings are one line on stderr and exit code 2.

use batting::uncertainty::ObjectiveKind;
use batting::BattingError;
use batting_sim::compare::{common_planned, paired_success, success_over};
use batting_sim::lab::LabWorld;
use batting_sim::montecarlo::{run_trials_on, Summary};
use batting_sim::options::{add_success_shares, check_trials, summary_json, TrialOptions};
use batting_sim::outcome::{wilson_interval, Outcome};
use batting_sim::trial::{detail_json, run_trial, Experiment, Series, TrialRecord};
use batting_sim::{AimSetting, Policy};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

/// The options shared by `trials` and `trial`.
#[derive(clap::Args, Debug, Clone)]
pub struct CommonArgs {
    /// The object, by built-in scenario name: pingpong, hexagon, paper-ellipse, paper-polygon
    /// (default pingpong).
    #[arg(long, conflicts_with = "scenario")]
    pub object: Option<String>,
    /// A scenario (built-in name or .toml/.json file) giving object, arm, target, restitution.
    #[arg(long)]
    pub scenario: Option<String>,
    /// replan (the default: replan at every frame, during the swing too), paper (the paper's
    /// Table II: plan once when the estimate converges), perfect (replan from the true state: an upper bound) or oracle (perfect
    /// that also knows the trial's true world: an upper bound). `batting trials` takes a
    /// comma-separated list and compares the policies on the same throws.
    #[arg(long, default_value = batting_sim::Policy::DEFAULT_NAME)]
    pub policy: String,
    /// The world: lab (every difference from the robot's belief on), ideal (the truth is the
    /// belief, drag only), or a comma-separated list of restitution, drag, magnus, friction,
    /// mass, camera, arm.
    #[arg(long, default_value = "lab")]
    pub world: String,
    /// What the aim's drag compensation flies: drag-free (the paper's planner), estimated (the
    /// loop's own estimates) or oracle (the world's true aerodynamics: an upper bound).
    #[arg(long, default_value = "estimated")]
    pub aim: String,
    /// Sensing and actuation errors: paper (the paper's sizes), none (exact), or a factor.
    #[arg(long, default_value = "paper", allow_hyphen_values = true)]
    pub noise: String,
    /// Air drag in the world: on (from the object's body) or off.
    #[arg(long, default_value = "on")]
    pub drag: String,
    /// Arm execution: dynamics (computed torque on the arm's dynamics) or error-model
    /// (reference plus Gaussian errors of the paper's sizes).
    #[arg(long, default_value = "dynamics")]
    pub tracking: String,
    /// Planning latency τ_p charged to each plan (s).
    #[arg(long, default_value_t = 0.0052, allow_negative_numbers = true)]
    pub latency: f64,
    /// What the planner is told the object's state at a hit time is: estimator (the
    /// drag-aware prediction) or ballistic (the planner's own drag-free extrapolation).
    #[arg(long, default_value = "estimator")]
    pub prediction: String,
    /// An alias of `--aim estimated`.
    #[arg(long)]
    pub compensate_drag: bool,
    /// Also plan contacts inside polygon edges (the bat flush with an edge; off by default,
    /// since such line contacts rarely strike where planned).
    #[arg(long)]
    pub edge_contacts: bool,
    /// Coulomb friction coefficient of the true impact when the world's friction component is
    /// off (a reality gap: the planner assumes none).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub friction: f64,
    /// The robot's planner impact model (`[planner] impact_model`): rigid, paper or
    /// frictional (default: the scenario's).
    #[arg(long)]
    pub impact_model: Option<String>,
    /// The Coulomb friction the robot's planner believes of its bat (`[planner] friction`);
    /// with `--impact-model frictional` it defaults to the bat's nominal 0.35. Never the
    /// world's true μ, which each lab throw draws on its own (and `--friction` sets when the
    /// world's friction component is off).
    #[arg(long, allow_negative_numbers = true)]
    pub planner_friction: Option<f64>,
    /// The robot's planned post-impact flight (`[planner] flight`): ballistic, drag or
    /// drag_magnus (default: the scenario's), flown with the loop's own drag estimate and
    /// believed Magnus constant.
    #[arg(long)]
    pub flight: Option<String>,
    /// Under replan (and perfect, oracle): on keeps replanning after the swing has begun, each
    /// plan from the arm's commanded state when it takes effect (default); off stops at the
    /// swing's start.
    #[arg(long, default_value = "on")]
    pub replan_during_swing: String,
    /// The planner's objective in the loop: energy (the paper's least energy), probability
    /// (the most likely success under the loop's belief) or energy_within (least energy at
    /// least --min-probability likely). `batting trials` takes a comma-separated list and
    /// compares every policy and objective on the same throws.
    #[arg(long, default_value = "energy")]
    pub objective: String,
    /// The least success probability of `--objective energy_within` (default 0.5).
    #[arg(long)]
    pub min_probability: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `batting trials`.
#[derive(clap::Args, Debug, Clone)]
pub struct TrialsArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Number of throws.
    #[arg(long, default_value_t = 100)]
    pub n: u64,
    /// Master seed; trial i's seed derives from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write one JSON line per trial to this file (index order).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also draw the trials figure (closest approaches around the target, miss histogram) to
    /// this .svg or .png file.
    #[arg(long, value_parser = crate::view::plot_path)]
    pub plot: Option<PathBuf>,
}

/// `batting trial`.
#[derive(clap::Args, Debug, Clone)]
pub struct TrialArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Master seed (as for `batting trials`).
    #[arg(long)]
    pub seed: u64,
    /// Trial index under that seed (trial i of `batting trials --seed S`).
    #[arg(long, default_value_t = 0)]
    pub index: u64,
    /// Also write what the robot's loop was given, as `batting serve` input: the arm's state
    /// (at rest at its initial angles) and every frame the camera delivered, one JSON line
    /// each. `batting serve` with the same options then makes the same plan.
    #[arg(long)]
    pub observations: Option<PathBuf>,
}

/// Table II of the paper: (missed object, missed target, close, success) for the objects it
/// reports.
fn paper_row(scenario: &str) -> Option<[usize; 4]> {
    match scenario {
        "pingpong" => Some([20, 10, 19, 11]),
        "hexagon" => Some([15, 4, 8, 4]),
        _ => None,
    }
}

/// The options of the command line for policy `policy` (the first of `--policy` if `None`)
/// and objective `objective` (`--objective` if `None`).
fn options(
    c: &CommonArgs,
    policy: Option<Policy>,
    objective: Option<ObjectiveKind>,
) -> TrialOptions {
    TrialOptions {
        object: c.object.clone(),
        scenario: c.scenario.clone(),
        policy: policy
            .map(|p| p.name().to_string())
            .unwrap_or_else(|| c.policy.clone()),
        noise: c.noise.clone(),
        drag: c.drag.clone(),
        tracking: c.tracking.clone(),
        latency: c.latency,
        prediction: c.prediction.clone(),
        compensate_drag: c.compensate_drag,
        edge_contacts: c.edge_contacts,
        friction: c.friction,
        world: c.world.clone(),
        aim: c.aim.clone(),
        planner: batting_sim::options::PlannerOptions {
            impact_model: c.impact_model.clone(),
            friction: c.planner_friction,
            flight: c.flight.clone(),
        },
        replan_during_swing: c.replan_during_swing.clone(),
        objective: objective
            .map(|o| o.name().to_string())
            .unwrap_or_else(|| c.objective.clone()),
        // With a list of objectives the threshold is energy_within's alone.
        min_probability: match objective {
            Some(o) if o != ObjectiveKind::EnergyWithin => None,
            _ => c.min_probability,
        },
    }
}

/// The scenario and settings from the common options.
pub fn experiment(c: &CommonArgs) -> Result<Experiment, BattingError> {
    options(c, None, None).experiment(|p| std::fs::read_to_string(p))
}

/// The policies of `--policy` (a comma-separated list, each once).
fn policies(c: &CommonArgs) -> Result<Vec<Policy>, BattingError> {
    let mut out = Vec::new();
    for p in c.policy.split(',') {
        let p = Policy::parse(p.trim())?;
        if out.contains(&p) {
            return Err(BattingError::field(
                "policy",
                format!("`{}` is listed twice", p.name()),
            ));
        }
        out.push(p);
    }
    Ok(out)
}

/// The objectives of `--objective` (a comma-separated list, each once).
fn objectives(c: &CommonArgs) -> Result<Vec<ObjectiveKind>, BattingError> {
    let mut out = Vec::new();
    for o in c.objective.split(',') {
        let o = ObjectiveKind::parse(o.trim())?;
        if out.contains(&o) {
            return Err(BattingError::field(
                "objective",
                format!("`{}` is listed twice", o.name()),
            ));
        }
        out.push(o);
    }
    if c.min_probability.is_some() && !out.contains(&ObjectiveKind::EnergyWithin) {
        return Err(BattingError::field(
            "min_probability",
            "is used only with --objective energy_within",
        ));
    }
    Ok(out)
}

/// The experiment of `--policy`'s `policy` with `--objective`'s `objective`.
fn experiment_for(
    c: &CommonArgs,
    policy: Policy,
    objective: ObjectiveKind,
) -> Result<Experiment, BattingError> {
    options(c, Some(policy), Some(objective)).experiment(|p| std::fs::read_to_string(p))
}

/// A run's name in comparisons: its policy, and its objective when several are compared.
fn run_label(exp: &Experiment, objectives: usize) -> String {
    let policy = exp.settings.policy.name();
    if objectives > 1 {
        format!("{policy}/{}", exp.problem.settings.objective.kind().name())
    } else {
        policy.to_string()
    }
}

fn world_label(w: &LabWorld) -> String {
    let names = w.names();
    if names.len() == 7 {
        "lab".into()
    } else if names.is_empty() {
        "ideal".into()
    } else {
        names.join(",")
    }
}

fn noise_label(noise: f64) -> String {
    if noise == 0.0 {
        "none".into()
    } else if noise == 1.0 {
        "paper".into()
    } else {
        format!("×{noise}")
    }
}

/// `--observations`: the serve input lines of trial (`seed`, `index`).
fn write_observations(
    exp: &Experiment,
    seed: u64,
    index: u64,
    path: &std::path::Path,
) -> Result<(), BattingError> {
    use batting::stream::Input;
    let (_, series) = run_trial(exp, seed, index, true);
    let frames = series.map(|s| s.frames).unwrap_or_default();
    let arm = Input::Arm {
        t: 0.0,
        theta: exp.problem.arm.initial_angles,
        theta_dot: [0.0, 0.0],
    };
    let seen = frames.iter().filter_map(|f| {
        f.pixel.map(|p| Input::Frame {
            // The stamp the loop took: arrival minus the nominal latency (in the lab world
            // the true latency differs, so this is not the nominal capture instant).
            t: f.stamp.unwrap_or(f.time),
            pixel: [p.x, p.y],
            marker_angle: f.angle,
        })
    });
    let mut text = String::new();
    for line in std::iter::once(arm).chain(seen) {
        text.push_str(&serde_json::to_string(&line).unwrap_or_default());
        text.push('\n');
    }
    std::fs::write(path, text)
        .map_err(|e| BattingError::Parse(format!("cannot write {}: {e}", path.display())))
}

/// Run `batting trials`: one policy, or several compared on the same throws.
pub fn run_trials(args: TrialsArgs) -> Result<u8, BattingError> {
    let pols = policies(&args.common)?;
    let objs = objectives(&args.common)?;
    let exps = pols
        .iter()
        .flat_map(|p| objs.iter().map(move |o| (*p, *o)))
        .map(|(p, o)| experiment_for(&args.common, p, o))
        .collect::<Result<Vec<_>, _>>()?;
    let labels: Vec<String> = exps.iter().map(|e| run_label(e, objs.len())).collect();
    check_trials(args.n)?;
    if args.threads == Some(0) {
        return Err(BattingError::field("threads", "must be at least 1"));
    }
    // Open the trace first, so that a bad path fails before the work.
    let mut trace = match &args.trace {
        Some(path) => Some(TraceFile::create(path)?),
        None => None,
    };
    let (runs, elapsed) = run_every_experiment(&args, &exps)?;
    if let Some(t) = trace.as_mut() {
        t.write_runs(&exps, &runs)?;
    }
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let slices: Vec<&[TrialRecord]> = runs.iter().map(|r| r.as_slice()).collect();
    let done = FinishedRuns {
        common: common_planned(&slices),
        summaries: exps
            .iter()
            .zip(&runs)
            .map(|(exp, records)| Summary::new(records, exp.settings.policy.name(), args.seed))
            .collect(),
        exps,
        labels,
        runs,
        elapsed,
        threads,
    };
    emit(&if args.common.json {
        done.json(&args)
    } else {
        done.text()
    });
    if let Some(path) = &args.plot {
        crate::view::write_trials_plot(&done.exps[0], &done.runs[0], args.seed, path)?;
    }
    Ok(0)
}

/// Run `args.n` trials of every experiment in turn, with a progress bar on a terminal: each
/// run's records and its wall time (s).
fn run_every_experiment(
    args: &TrialsArgs,
    exps: &[Experiment],
) -> Result<(Vec<Vec<TrialRecord>>, Vec<f64>), BattingError> {
    let total = args.n * exps.len() as u64;
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(total);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} trials, {per_sec}, eta {eta}",
        ) {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut runs = Vec::new();
    let mut elapsed = Vec::new();
    for exp in exps {
        let clock = Instant::now();
        runs.push(run_trials_on(
            args.threads,
            exp,
            args.seed,
            args.n,
            &|| bar.inc(1),
        )?);
        elapsed.push(clock.elapsed().as_secs_f64());
    }
    bar.finish_and_clear();
    Ok((runs, elapsed))
}

/// `--trace F`: one JSON line per trial.
struct TraceFile {
    path: std::path::PathBuf,
    writer: std::io::BufWriter<std::fs::File>,
}

impl TraceFile {
    fn create(path: &std::path::Path) -> Result<Self, BattingError> {
        let file = std::fs::File::create(path).map_err(|e| Self::fail_at(path, e))?;
        Ok(TraceFile {
            path: path.to_path_buf(),
            writer: std::io::BufWriter::new(file),
        })
    }

    fn fail_at(path: &std::path::Path, e: std::io::Error) -> BattingError {
        BattingError::Parse(format!("cannot write trace {}: {e}", path.display()))
    }

    /// Every run's trace lines. One policy: the trace line as it always was; several: each
    /// line also says its policy and objective.
    fn write_runs(
        &mut self,
        exps: &[Experiment],
        runs: &[Vec<TrialRecord>],
    ) -> Result<(), BattingError> {
        let path = self.path.clone();
        let fail = |e: std::io::Error| Self::fail_at(&path, e);
        for (exp, records) in exps.iter().zip(runs) {
            for r in records {
                let line = if exps.len() == 1 {
                    serde_json::to_string(r).unwrap_or_default()
                } else {
                    let mut v = serde_json::to_value(r).unwrap_or_default();
                    v["policy"] = serde_json::json!(exp.settings.policy.name());
                    v["objective"] =
                        serde_json::json!(exp.problem.settings.objective.kind().name());
                    serde_json::to_string(&v).unwrap_or_default()
                };
                writeln!(self.writer, "{line}").map_err(fail)?;
            }
        }
        self.writer.flush().map_err(fail)
    }
}

/// `batting trials --json` with several runs (policy × objective) on the same throws.
#[derive(serde::Serialize)]
struct ComparedRuns<'a> {
    /// Each run's summary, as a single run's `--json`.
    policies: Vec<serde_json::Value>,
    /// Throws per run.
    trials: u64,
    /// The master seed.
    seed: u64,
    /// The scenario's name.
    scenario: &'a str,
    /// The lab world's components that are on.
    world: Vec<&'static str>,
    /// The aim setting's name.
    aim: &'static str,
    /// Throws every run planned.
    common_planned: usize,
    /// Paired differences of success between the runs.
    paired: Vec<batting_sim::compare::PairedDifference>,
}

/// What `batting trials` reports on: every run (policy × objective) on the same throws.
struct FinishedRuns {
    exps: Vec<Experiment>,
    labels: Vec<String>,
    runs: Vec<Vec<TrialRecord>>,
    /// Each run's wall time (s).
    elapsed: Vec<f64>,
    summaries: Vec<Summary>,
    /// The throws every run planned.
    common: Vec<bool>,
    threads: usize,
}

impl FinishedRuns {
    /// `--json`: one run's summary, or every run's and their paired comparisons.
    fn json(&self, args: &TrialsArgs) -> String {
        let mut per: Vec<serde_json::Value> = self
            .exps
            .iter()
            .zip(&self.runs)
            .zip(self.summaries.iter().zip(&self.elapsed))
            .map(|((exp, records), (summary, secs))| {
                policy_json(
                    exp,
                    records,
                    summary,
                    &self.common,
                    *secs,
                    args.n,
                    self.threads,
                )
            })
            .collect();
        let j = if per.len() == 1 {
            per.remove(0)
        } else {
            let exp = &self.exps[0];
            serde_json::to_value(ComparedRuns {
                policies: per,
                trials: args.n,
                seed: args.seed,
                scenario: &exp.scenario,
                world: exp.settings.lab_world.names(),
                aim: exp.settings.aim.name(),
                common_planned: self.common.iter().filter(|c| **c).count(),
                paired: comparisons(&self.labels, &self.runs, &self.common),
            })
            .unwrap_or_default()
        };
        format!("{}\n", serde_json::to_string_pretty(&j).unwrap_or_default())
    }

    /// The text report: each run's table and shares, then the paired comparisons.
    fn text(&self) -> String {
        let mut text = String::new();
        for ((exp, records), (summary, secs)) in self
            .exps
            .iter()
            .zip(&self.runs)
            .zip(self.summaries.iter().zip(&self.elapsed))
        {
            text.push_str(&table(exp, summary, *secs, self.threads));
            text.push_str(&shares_lines(records, &self.common, self.exps.len() > 1));
            text.push('\n');
        }
        if self.exps.len() > 1 {
            text.push_str(&comparison_table(&self.labels, &self.runs, &self.common));
        }
        text
    }
}

/// The JSON summary of one policy's run: the summary's keys, the run's settings, and the
/// success shares over all throws and over the throws every compared policy planned.
fn policy_json(
    exp: &Experiment,
    records: &[TrialRecord],
    summary: &Summary,
    common: &[bool],
    elapsed: f64,
    n: u64,
    threads: usize,
) -> serde_json::Value {
    let mut j = summary_json(exp, summary);
    add_success_shares(&mut j, records, common);
    j["elapsed_s"] = serde_json::json!(elapsed);
    j["trials_per_s"] = serde_json::json!(n as f64 / elapsed.max(1e-9));
    j["threads"] = serde_json::json!(threads);
    j
}

/// Each adjacent pair of the listed runs (later minus earlier; runs named by `labels`), over
/// all throws and over the throws every run planned.
fn comparisons(
    labels: &[String],
    runs: &[Vec<TrialRecord>],
    common: &[bool],
) -> Vec<batting_sim::compare::PairedDifference> {
    let mut out = Vec::new();
    for w in 0..labels.len().saturating_sub(1) {
        let a = (labels[w + 1].as_str(), runs[w + 1].as_slice());
        let b = (labels[w].as_str(), runs[w].as_slice());
        out.push(paired_success(a, b, "all", &|_| true));
        out.push(paired_success(a, b, "common_planned", &|i| {
            common.get(i).copied().unwrap_or(false)
        }));
    }
    out
}

/// The success shares over all throws (and over the common planned throws when compared).
fn shares_lines(records: &[TrialRecord], common: &[bool], compared: bool) -> String {
    let (k, n, share, ci) = success_over(records, &|_| true);
    let mut o = format!(
        "success over all throws    {k} of {n}: {:.1} % [{:.1}, {:.1}] %\n",
        100.0 * share,
        100.0 * ci[0],
        100.0 * ci[1]
    );
    if compared {
        let (k, n, share, ci) = success_over(records, &|i| common.get(i).copied().unwrap_or(false));
        o.push_str(&format!(
            "success over common plans  {k} of {n}: {:.1} % [{:.1}, {:.1}] % (throws every compared policy planned)\n",
            100.0 * share,
            100.0 * ci[0],
            100.0 * ci[1]
        ));
    }
    o
}

/// The paired comparisons as a table.
fn comparison_table(labels: &[String], runs: &[Vec<TrialRecord>], common: &[bool]) -> String {
    let mut o = String::from(
        "paired differences of success (same throws; Newcombe 95 % interval, McNemar exact p)\n",
    );
    for d in comparisons(labels, runs, common) {
        o.push_str(&format!(
            "  {:>7} − {:<7} over {:<14} n = {:>5}: {:+.1} % [{:+.1}, {:+.1}] %, only {} {}, only {} {}, p = {:.3}\n",
            d.a,
            d.b,
            d.over,
            d.n,
            100.0 * d.difference,
            100.0 * d.ci95[0],
            100.0 * d.ci95[1],
            d.a,
            d.only_a,
            d.b,
            d.only_b,
            d.mcnemar_p
        ));
    }
    o
}

/// Write to stdout; a closed pipe (`| head`) is not an error worth a panic.
fn emit(text: &str) {
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

fn pct(k: usize, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        100.0 * k as f64 / n as f64
    }
}

/// The Table II-like table.
fn table(exp: &Experiment, s: &Summary, elapsed: f64, threads: usize) -> String {
    let mut o = table_header(exp, s);
    outcome_rows(&mut o, exp, s);
    medians_and_time(&mut o, s, elapsed, threads);
    o
}

/// The run's settings, one line.
fn table_header(exp: &Experiment, s: &Summary) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} trials of {}: policy {}, objective {}, noise {}, drag {} (k = {:.4} 1/m){}, tracking {}, τ_p = {} ms, seed {}",
        s.trials,
        exp.scenario,
        s.policy,
        exp.problem.settings.objective.kind().name(),
        noise_label(exp.settings.noise),
        if exp.drag.coefficient > 0.0 { "on" } else { "off" },
        exp.drag.coefficient,
        match exp.settings.aim {
            AimSetting::DragFree => ", aim drag-free".to_string(),
            AimSetting::Estimated => ", aim compensated with the loop's estimates".to_string(),
            AimSetting::Oracle => ", aim compensated with the true air (oracle, an upper bound)".to_string(),
        } + &format!(", world {}", world_label(&exp.settings.lab_world)),
        exp.settings.tracking.mode.name(),
        exp.settings.planning_latency * 1e3,
        s.seed
    );
    o
}

/// The outcomes' counts, shares and Wilson intervals, beside the paper's Table II row.
fn outcome_rows(o: &mut String, exp: &Experiment, s: &Summary) {
    use std::fmt::Write as _;
    let paper = paper_row(&exp.scenario);
    let _ = writeln!(
        o,
        "\n{:<26} {:>6} {:>8}   {:<16}{}",
        "outcome",
        "count",
        "share",
        "Wilson 95 %",
        if paper.is_some() {
            "   paper, Table II"
        } else {
            ""
        }
    );
    let paper_total: usize = paper.map(|p| p.iter().sum()).unwrap_or(0);
    for (i, o_) in [
        Outcome::MissedObject,
        Outcome::MissedTarget,
        Outcome::Close,
        Outcome::Success,
    ]
    .iter()
    .enumerate()
    {
        let k = s.count(*o_);
        let (lo, hi) = wilson_interval(k, s.planned);
        let _ = write!(
            o,
            "{:<26} {:>6} {:>7.1} %   [{:>4.1}, {:>4.1}] %",
            o_.label(),
            k,
            pct(k, s.planned),
            100.0 * lo,
            100.0 * hi
        );
        if let Some(p) = paper {
            let _ = write!(o, "   {:>3} ({:.1} %)", p[i], pct(p[i], paper_total));
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(
        o,
        "{:<26} {:>6}            (the shares above are of these){}",
        "planned throws",
        s.planned,
        if paper.is_some() {
            format!("   {paper_total:>3}")
        } else {
            String::new()
        }
    );
    for o_ in [Outcome::NoPlan, Outcome::OutOfReach] {
        let k = s.count(o_);
        let (lo, hi) = wilson_interval(k, s.trials);
        let _ = writeln!(
            o,
            "{:<26} {:>6} {:>7.1} %   [{:>4.1}, {:>4.1}] %   of all throws",
            o_.label(),
            k,
            pct(k, s.trials),
            100.0 * lo,
            100.0 * hi
        );
    }
}

/// The medians of miss and prediction error, the planning latency and the wall time.
fn medians_and_time(o: &mut String, s: &Summary, elapsed: f64, threads: usize) {
    use std::fmt::Write as _;
    let _ = writeln!(o);
    match s.median_miss {
        Some(m) => {
            let _ = writeln!(
                o,
                "median miss distance       {m:.4} m (over the batted throws)"
            );
        }
        None => {
            let _ = writeln!(o, "median miss distance       - (no throw was batted)");
        }
    }
    if let Some(e) = s.median_prediction_error {
        let _ = writeln!(
            o,
            "median prediction error    {e:.4} m (object position at the planned hit time)"
        );
    }
    match s.plan_latency_us {
        Some((m, p90)) => {
            let _ = writeln!(
                o,
                "planning latency           median {m:.0} µs, p90 {p90:.0} µs (measured per attempt; {} attempts, {} plans)",
                s.plan_attempts, s.plans_made
            );
        }
        None => {
            let _ = writeln!(o, "planning latency           - (no attempt)");
        }
    }
    let _ = writeln!(
        o,
        "time                       {elapsed:.2} s on {threads} threads ({:.1} trials/s)",
        s.trials as f64 / elapsed.max(1e-9)
    );
}

/// Run `batting trial`.
pub fn run_trial_detail(args: TrialArgs) -> Result<u8, BattingError> {
    let exp = experiment(&args.common)?;
    if let Some(path) = &args.observations {
        write_observations(&exp, args.seed, args.index, path)?;
    }
    if args.common.json {
        let j = detail_json(&exp, args.seed, args.index);
        emit(&format!(
            "{}\n",
            serde_json::to_string(&j).unwrap_or_default()
        ));
        return Ok(0);
    }
    let (r, series) = run_trial(&exp, args.seed, args.index, true);
    let mut o = String::new();
    trial_before_the_hit(&mut o, &exp, args.seed, &r, series.as_ref());
    trial_at_the_hit(&mut o, &r);
    emit(&o);
    Ok(0)
}

/// `batting trial`'s text, up to the plan: the throw, the camera, the estimate, planning.
fn trial_before_the_hit(
    o: &mut String,
    exp: &Experiment,
    seed: u64,
    r: &TrialRecord,
    series: Option<&Series>,
) {
    use std::fmt::Write as _;
    let _ = writeln!(
        o,
        "trial {} of seed {} ({}): policy {}, noise {}, drag k = {:.4} 1/m",
        r.index,
        seed,
        exp.scenario,
        exp.settings.policy.name(),
        noise_label(exp.settings.noise),
        exp.drag.coefficient
    );
    let t = &r.throw;
    let _ = writeln!(
        o,
        "throw        from ({:.3}, {:.3}) m at ({:.3}, {:.3}) m/s, angle {:.3} rad, spin {:.2} rad/s; closest to J1 {:.3} m",
        t.position.x, t.position.y, t.velocity.x, t.velocity.y, t.angle, t.angular_velocity, r.closest_to_j1
    );
    if let Some(sr) = series {
        let seen = sr.frames.iter().filter(|f| f.seen).count();
        let _ = writeln!(
            o,
            "camera       {} frames up to the contact, {} seen; {} estimates",
            sr.frames.len(),
            seen,
            sr.estimates.len()
        );
    }
    if let Some(e) = &r.estimate {
        let _ = writeln!(
            o,
            "estimate     at {:.4} s after {} frames: position error {:.2} mm (std {:.2}, {:.2} mm), velocity error {:.3} m/s",
            e.time, e.frames, e.position_error * 1e3, e.std[0] * 1e3, e.std[1] * 1e3, e.velocity_error
        );
    }
    let _ = writeln!(
        o,
        "planning     {} attempts, {} plans",
        r.plan_attempts, r.plans_made
    );
    if let Some(p) = &r.plan {
        let _ = writeln!(
            o,
            "plan         made at {:.4} s: hit {:.4} s, swing from {:.4} s, θ = ({:.4}, {:.4}), θ̇ = ({:.4}, {:.4}); predicted position off by {:.2} mm",
            p.made_at, p.hit_time, p.motion_start_time, p.theta[0], p.theta[1], p.theta_dot[0], p.theta_dot[1], p.prediction_error * 1e3
        );
    }
}

/// `batting trial`'s text from the swing on: the arm's errors, the contact, the impact and
/// the outcome.
fn trial_at_the_hit(o: &mut String, r: &TrialRecord) {
    use std::fmt::Write as _;
    if let Some(a) = &r.arm {
        let _ = writeln!(
            o,
            "arm          {}: errors at the hit θ ({:+.4}, {:+.4}) rad, θ̇ ({:+.4}, {:+.4}) rad/s",
            a.mode, a.theta_error[0], a.theta_error[1], a.theta_dot_error[0], a.theta_dot_error[1]
        );
    }
    if let Some(c) = &r.contact {
        let _ = writeln!(
            o,
            "contact      at {:.5} s ({:+.2} ms from the plan) on the {} at a = {:.4} m, point ({:.4}, {:.4}) ({:.2} mm from the plan)",
            c.time,
            c.time_error * 1e3,
            c.feature.name(),
            c.bat_distance,
            c.point.x,
            c.point.y,
            c.point_error * 1e3
        );
    }
    if let Some(i) = &r.impact {
        let v = i.object_after.velocity;
        let _ = writeln!(
            o,
            "impact       impulse {:.5} N·s, object leaves at ({:.3}, {:.3}) m/s, spin {:.2} rad/s",
            i.impulse, v.x, v.y, i.object_after.angular_velocity
        );
    }
    if let Some(m) = r.miss_distance {
        let _ = writeln!(o, "miss         {:.4} m from the target", m);
    }
    if let Some(reason) = &r.no_plan_reason {
        let _ = writeln!(o, "no plan      {reason}");
    }
    let _ = writeln!(o, "outcome      {}", r.outcome.label());
}
