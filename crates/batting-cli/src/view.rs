//! `batting view` (one trial as a self-contained, offline HTML page) and the command-line side
//! of the trials figure (`batting plot trials`, `batting trials --plot FILE`), both from
//! batting-viz.
//!
//! The experiment is built as `batting trials` builds it (scenario or built-in object, policy,
//! noise, drag; every other simulation setting at its default), so `batting view --seed S
//! --index I` shows trial `I` of `batting trials --seed S`.

use batting::scenario::Scenario;
use batting::BattingError;
use batting_sim::options::{parse_drag, parse_noise};
use batting_sim::trial::{Experiment, TrialRecord};
use batting_sim::{Policy, SimSettings};
use batting_viz::trials::{PolicyTrials, TrialsFigure, TrialsSettings};
use batting_viz::{render, ImageFormat, RenderSettings, VizError};
use std::path::{Path, PathBuf};

/// Arguments of `batting view`.
#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// The object, by built-in scenario name (default pingpong).
    #[arg(long, conflicts_with = "scenario")]
    pub object: Option<String>,
    /// A scenario (built-in name or .toml/.json file) giving object, arm, target, restitution.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Master seed (as for `batting trials`).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Trial index under that seed.
    #[arg(long, default_value_t = 0)]
    pub index: u64,
    /// replan (the default), paper, perfect or oracle.
    #[arg(long, default_value = batting_sim::Policy::DEFAULT_NAME)]
    pub policy: String,
    /// Sensing and actuation errors: paper, none, or a factor.
    #[arg(long, default_value = "paper")]
    pub noise: String,
    /// Air drag in the world: on or off.
    #[arg(long, default_value = "on")]
    pub drag: String,
    /// The HTML file written.
    #[arg(long, default_value = "view.html")]
    pub out: PathBuf,
}

/// The options of `batting plot trials` (flattened into `batting plot`'s arguments).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TrialsPlotArgs {
    /// trials only: a `batting trials --trace` file, as FILE or LABEL=FILE (the column's
    /// label, e.g. replan=r.jsonl; default: the policy inferred from the trace). Repeat to
    /// compare runs side by side. Without --trace the trials are run.
    #[arg(long = "trace", value_name = "[LABEL=]FILE")]
    pub trace: Vec<String>,
    /// trials only: the object, by built-in scenario name (default pingpong).
    #[arg(long, conflicts_with = "scenario")]
    pub object: Option<String>,
    /// trials only: throws per policy when running the trials (default 300).
    #[arg(long)]
    pub n: Option<u64>,
    /// trials only: master seed when running the trials (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// trials only: the policies run, comma separated, or all (default all: paper, replan,
    /// perfect).
    #[arg(long)]
    pub policy: Option<String>,
    /// trials only: sensing and actuation errors when running: paper, none, or a factor.
    #[arg(long)]
    pub noise: Option<String>,
    /// trials only: air drag of the world, on or off (default on); for --trace, that of the run.
    #[arg(long)]
    pub drag: Option<String>,
}

/// The scenario: a built-in object, else a scenario name or file, else pingpong.
fn scenario_of(object: Option<&str>, scenario: Option<&str>) -> Result<Scenario, BattingError> {
    match (object, scenario) {
        (Some(name), _) => Scenario::builtin(name),
        (None, Some(path)) => crate::input::load_scenario(path),
        (None, None) => Scenario::builtin("pingpong"),
    }
}

/// The simulation's settings from the shared options (everything else at its default).
fn sim_settings(policy: Policy, noise: &str, drag: &str) -> Result<SimSettings, BattingError> {
    let mut s = SimSettings {
        policy,
        noise: parse_noise(noise)?,
        ..SimSettings::default()
    };
    s.world.drag = parse_drag(drag)?;
    Ok(s)
}

/// Run `batting view`.
pub fn run(args: ViewArgs) -> Result<u8, BattingError> {
    let scenario = scenario_of(args.object.as_deref(), args.scenario.as_deref())?;
    let settings = sim_settings(Policy::parse(&args.policy)?, &args.noise, &args.drag)?;
    let exp = Experiment::new(&scenario, settings)?;
    let data = batting_viz::view::trial_data(&exp, args.seed, args.index);
    let html = batting_viz::view::page(&data);
    if let Err(e) = std::fs::write(&args.out, html) {
        eprintln!("error: cannot write {}: {e}", args.out.display());
        return Ok(2);
    }
    let t = &data["trial"];
    let miss = t["miss_distance"]
        .as_f64()
        .map(|m| format!(", miss {m:.3} m"))
        .unwrap_or_default();
    println!(
        "wrote {} (trial {} of seed {}, {}, policy {}: {}{miss})",
        args.out.display(),
        args.index,
        args.seed,
        exp.scenario,
        exp.settings.policy.name(),
        t["outcome"].as_str().unwrap_or("?"),
    );
    Ok(0)
}

/// Report a figure error on one line and return its exit code.
fn fail(e: VizError) -> Result<u8, BattingError> {
    eprintln!("error: {e}");
    Ok(e.exit_code())
}

/// `FILE` or `LABEL=FILE`: an existing file wins, so a path holding `=` still works.
fn split_trace(spec: &str) -> (Option<&str>, &str) {
    if Path::new(spec).exists() {
        return (None, spec);
    }
    match spec.split_once('=') {
        Some((label, file)) if !label.is_empty() => (Some(label), file),
        _ => (None, spec),
    }
}

/// Policies from `paper,replan` or `all`.
fn parse_policies(s: &str) -> Result<Vec<Policy>, BattingError> {
    if s == "all" {
        return Ok(vec![Policy::Paper, Policy::Replan, Policy::Perfect]);
    }
    let mut out = Vec::new();
    for p in s.split(',') {
        let p = Policy::parse(p.trim())?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out)
}

/// Run `batting plot trials` (format and output already resolved by `batting plot`).
pub fn run_trials_plot(
    args: &TrialsPlotArgs,
    scenario: Option<&str>,
    format: ImageFormat,
    out: &Path,
) -> Result<u8, BattingError> {
    let figure = match trials_figure(args, scenario) {
        Ok(f) => f,
        Err(PlotFailure::Input(e)) => return Err(e),
        Err(PlotFailure::Figure(e)) => return fail(e),
    };
    match write_figure(&figure, format, out) {
        Ok(()) => {
            println!(
                "wrote {} (trials, {}, scenario {}, {})",
                out.display(),
                format.extension(),
                figure.scenario,
                figure
                    .runs
                    .iter()
                    .map(|r| format!("{}: {} throws", r.label, r.trials))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            Ok(0)
        }
        Err(e) => fail(e),
    }
}

/// Why the trials figure was not made.
enum PlotFailure {
    /// A bad option or scenario (exit 2, reported by `main`).
    Input(BattingError),
    /// The figure's own error (its exit code, reported by [`fail`]).
    Figure(VizError),
}

impl From<BattingError> for PlotFailure {
    fn from(e: BattingError) -> Self {
        PlotFailure::Input(e)
    }
}

impl From<VizError> for PlotFailure {
    fn from(e: VizError) -> Self {
        PlotFailure::Figure(e)
    }
}

/// The trials figure: of the traces given, else of trials run here.
fn trials_figure(
    args: &TrialsPlotArgs,
    scenario: Option<&str>,
) -> Result<TrialsFigure, PlotFailure> {
    let scene = scenario_of(args.object.as_deref(), scenario)?;
    let drag = args.drag.as_deref().unwrap_or("on");
    if args.trace.is_empty() {
        run_figure(args, &scene, drag)
    } else {
        traced_figure(args, &scene, drag)
    }
}

/// Run `--n` trials of each `--policy` (at `--seed`, `--noise` and `drag`) and draw them.
fn run_figure(
    args: &TrialsPlotArgs,
    scene: &Scenario,
    drag: &str,
) -> Result<TrialsFigure, PlotFailure> {
    let policies = parse_policies(args.policy.as_deref().unwrap_or("all"))?;
    let settings = TrialsSettings {
        n: args.n.unwrap_or(TrialsSettings::default().n),
        seed: args.seed.unwrap_or(TrialsSettings::default().seed),
        sim: sim_settings(
            Policy::Paper,
            args.noise.as_deref().unwrap_or("paper"),
            drag,
        )?,
        policies,
        ..TrialsSettings::default()
    };
    eprintln!(
        "running {} trials of {} for each of {} ...",
        settings.n,
        scene.name,
        settings
            .policies
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(TrialsFigure::run(scene, &settings)?)
}

/// Draw the `--trace` files (each a column) of runs of `scene` with `drag`; the options that
/// run trials are refused.
fn traced_figure(
    args: &TrialsPlotArgs,
    scene: &Scenario,
    drag: &str,
) -> Result<TrialsFigure, PlotFailure> {
    if args.n.is_some() || args.seed.is_some() || args.policy.is_some() || args.noise.is_some() {
        return Err(VizError::Settings(
            "--n, --seed, --policy and --noise run the trials; with --trace the trials are read from the trace".into(),
        )
        .into());
    }
    let exp = Experiment::new(scene, sim_settings(Policy::Paper, "paper", drag)?)?;
    let runs = args
        .trace
        .iter()
        .map(|spec| read_trace(&exp, spec))
        .collect::<Result<Vec<_>, VizError>>()?;
    Ok(TrialsFigure::new(
        &exp,
        None,
        runs,
        TrialsSettings::default().bin_width,
    )?)
}

/// One `[LABEL=]FILE` trace read as a column; its errors name the file.
fn read_trace(exp: &Experiment, spec: &str) -> Result<PolicyTrials, VizError> {
    let (label, file) = split_trace(spec);
    let text = std::fs::read_to_string(file)
        .map_err(|e| VizError::Settings(format!("cannot read trace {file}: {e}")))?;
    match PolicyTrials::from_trace(exp, label, &text) {
        Err(VizError::Settings(m)) => Err(VizError::Settings(format!("{file}: {m}"))),
        r => r,
    }
}

fn write_figure(figure: &TrialsFigure, format: ImageFormat, out: &Path) -> Result<(), VizError> {
    let bytes = render(figure, format, &RenderSettings::default())?;
    std::fs::write(out, bytes).map_err(|e| VizError::Io {
        path: out.display().to_string(),
        message: e.to_string(),
    })
}

/// The `--plot FILE` of `batting trials`: a path ending in .svg or .png (checked when the
/// arguments are parsed, before any trial runs).
pub fn plot_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    match ImageFormat::from_path(&p) {
        Some(_) => Ok(p),
        None => Err(format!("`{s}` must end in .svg or .png")),
    }
}

/// After `batting trials --plot FILE`: draw the run's trials figure (one column, its policy)
/// to FILE (SVG or PNG by its extension); the message goes to stderr so that `--json` output
/// stays one JSON document.
pub fn write_trials_plot(
    exp: &Experiment,
    records: &[TrialRecord],
    seed: u64,
    path: &Path,
) -> Result<(), BattingError> {
    let format = ImageFormat::from_path(path)
        .ok_or_else(|| BattingError::field("plot", "must end in .svg or .png"))?;
    let result = PolicyTrials::from_records(exp, exp.settings.policy.name(), records)
        .and_then(|run| {
            TrialsFigure::new(
                exp,
                Some(seed),
                vec![run],
                TrialsSettings::default().bin_width,
            )
        })
        .and_then(|fig| write_figure(&fig, format, path));
    match result {
        Ok(()) => {
            eprintln!("wrote {} (trials plot)", path.display());
            Ok(())
        }
        Err(e) => Err(BattingError::field("plot", e.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_specs_split_a_label_unless_the_whole_is_a_file() {
        assert_eq!(
            split_trace("replan=/no/such/r.jsonl"),
            (Some("replan"), "/no/such/r.jsonl")
        );
        assert_eq!(split_trace("/no/such/r.jsonl"), (None, "/no/such/r.jsonl"));
        assert_eq!(split_trace("=x"), (None, "=x"));
    }

    #[test]
    fn policies_parse_as_a_list_or_all() {
        assert_eq!(parse_policies("all").unwrap().len(), 3);
        assert_eq!(
            parse_policies("perfect, paper,perfect").unwrap(),
            vec![Policy::Perfect, Policy::Paper]
        );
        assert!(parse_policies("best").is_err());
    }

    #[test]
    fn plot_paths_need_an_image_extension() {
        assert!(plot_path("a/b.PNG").is_ok());
        assert!(plot_path("t.svg").is_ok());
        assert!(plot_path("t.pdf").is_err());
        assert!(plot_path("t").is_err());
    }
}
