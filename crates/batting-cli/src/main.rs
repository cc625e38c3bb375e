//! `batting`: the command-line face of the `batting` library. Thin: parse, call, print.
//!
//! Exit codes: 0 success (planned), 3 no feasible plan, 2 bad input (one line on stderr).

mod ablation;
mod bench;
mod fit_impact;
mod input;
mod plot;
mod report;
mod serve;
mod trials;
mod view;

use clap::{Parser, Subcommand};
use std::io::Read;
use std::process::ExitCode;

/// Plan, simulate and evaluate a 2-link arm batting a flying object to a target (2D).
#[derive(Parser)]
#[command(name = "batting", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan the minimum-energy batting of a scenario (Algorithm 1 with a known throw).
    Plan(PlanArgs),
    /// Compute one impact read as JSON from standard input.
    Impact {
        /// Print JSON (the only format; kept for symmetry with the other commands).
        #[arg(long)]
        json: bool,
    },
    /// Fit restitution and friction of the fixed-surface impact to measured impacts (CSV) and
    /// report the prediction errors of the frictionless and frictional models.
    FitImpact(fit_impact::FitImpactArgs),
    /// Draw the paper's Fig. 5, 6 or 7 for a scenario, or the trials figure, as SVG or PNG.
    Plot(plot::PlotArgs),
    /// Simulate the experiment (Sec. V) over many throws: Table II by Monte Carlo.
    Trials(trials::TrialsArgs),
    /// Simulate one throw in full detail, time series included.
    Trial(trials::TrialArgs),
    /// What each difference of the lab world costs: one policy on the same throws in the
    /// ideal world, with each component alone, in the lab world and with all but each.
    Ablation(ablation::AblationArgs),
    /// Run the robot's loop on a stream: camera frames and arm states in as JSON lines,
    /// estimates, plans and the joint reference out (standard input/output or --listen).
    Serve(serve::ServeArgs),
    /// Write one trial as a self-contained HTML page that animates it (works offline).
    View(view::ViewArgs),
    /// List the built-in scenarios.
    Scenarios,
    /// Measure planning latency and instructions per plan (built-in scenarios and their
    /// worst cases) and the simulated experiment's throughput.
    Bench {
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Runs per scenario.
        #[arg(long, default_value_t = 200)]
        runs: usize,
        /// Ping-pong trials (policy paper) to time as well; 0 skips them.
        #[arg(long, default_value_t = 1000)]
        trials: u64,
        /// Skip counting instructions per plan with valgrind (callgrind).
        #[arg(long)]
        no_instructions: bool,
    },
}

/// The arguments of `batting plan`.
#[derive(clap::Args)]
struct PlanArgs {
    /// A built-in scenario name (see `batting scenarios`) or a .toml/.json file.
    #[arg(long, default_value = "paper-ellipse")]
    scenario: String,
    /// Print JSON instead of a summary.
    #[arg(long)]
    json: bool,
    /// Plan this many times, each from scratch (no warm start, no cache), and print the
    /// last plan: for profiling.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    repeat: u64,
    /// With --repeat: plan with one warm `batting::planner::Planner`, which keeps its
    /// buffers from plan to plan (the same answer; for profiling warm replans).
    #[arg(long)]
    warm: bool,
    /// What to optimise: energy (the paper's least energy), probability (the most likely
    /// success under the scenario's [uncertainty]) or energy_within (least energy with a
    /// success probability of at least --min-probability). Default: the scenario's
    /// `[planner] objective`, else energy.
    #[arg(long)]
    objective: Option<String>,
    /// The least success probability of `--objective energy_within` (default 0.5).
    #[arg(long, allow_negative_numbers = true)]
    min_probability: Option<f64>,
    /// Wall-clock budget of the plan (µs), overriding the scenario's `planner.budget_us`:
    /// the best plan found in time, with `"budget_exhausted"` in the JSON.
    #[arg(long)]
    budget_us: Option<f64>,
}

/// Exit code for bad input.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for "no feasible plan".
const EXIT_INFEASIBLE: u8 = 3;

/// Parse the command line. Every subcommand accepts negative numbers as values, so that
/// `--n -5` is reported as a bad value of `--n` rather than an unknown flag `-5`; a parse
/// error is printed as one line (clap's first) and exits 2. Help and version print as usual.
fn parse() -> Result<Cli, ExitCode> {
    use clap::error::ErrorKind;
    use clap::{CommandFactory, FromArgMatches};
    let command = Cli::command().mut_subcommands(|sub| sub.allow_negative_numbers(true));
    let parsed = command
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    parsed.map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { 0 })
        }
        _ => {
            let text = e.render().to_string();
            let line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            let line = line.strip_prefix("error: ").unwrap_or(line);
            eprintln!("error: {line}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
    })
}

fn main() -> ExitCode {
    let cli = match parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}

fn run(cli: Cli) -> Result<u8, batting::BattingError> {
    match cli.command {
        Command::Plan(args) => run_plan(args),
        Command::Impact { json: _ } => run_impact(),
        Command::FitImpact(args) => fit_impact::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Trials(args) => trials::run_trials(args),
        Command::Trial(args) => trials::run_trial_detail(args),
        Command::Ablation(args) => ablation::run(args),
        Command::Serve(args) => serve::run(args),
        Command::View(args) => view::run(args),
        Command::Scenarios => {
            for b in batting::scenario::BUILTINS.iter() {
                println!("{:<14} {}", b.name, b.description);
            }
            Ok(0)
        }
        Command::Bench {
            json,
            runs,
            trials,
            no_instructions,
        } => {
            bench::run(json, runs.max(1), trials, !no_instructions);
            Ok(0)
        }
    }
}

/// `batting plan`: load the scenario with the command line's overrides, plan it (`--repeat`
/// times) and print the plan; exit 3 without one.
fn run_plan(args: PlanArgs) -> Result<u8, batting::BattingError> {
    let mut scenario = input::load_scenario(&args.scenario)?;
    apply_plan_overrides(&mut scenario, &args)?;
    let outcome = plan_repeated(&scenario, args.repeat, args.warm)?;
    let planned = matches!(outcome, batting::planner::PlanOutcome::Planned(_));
    if args.json {
        println!("{}", report::plan_json(&scenario, &outcome));
    } else {
        print!("{}", report::plan_text(&scenario, &outcome));
    }
    Ok(if planned { 0 } else { EXIT_INFEASIBLE })
}

/// The objective (`--objective`, `--min-probability`) and budget (`--budget-us`) given on the
/// command line, over the scenario's.
fn apply_plan_overrides(
    scenario: &mut batting::scenario::Scenario,
    args: &PlanArgs,
) -> Result<(), batting::BattingError> {
    if args.objective.is_some() || args.min_probability.is_some() {
        let kind = match &args.objective {
            Some(name) => batting::uncertainty::ObjectiveKind::parse(name)?,
            None => scenario.problem.settings.objective.kind(),
        };
        scenario.problem.settings.objective =
            batting::uncertainty::Objective::new(kind, args.min_probability, "--min-probability")?;
    }
    if args.budget_us.is_some() {
        scenario.problem.settings.budget_us = args.budget_us;
        scenario.problem.settings.validate()?;
    }
    Ok(())
}

/// The scenario's plan, made `repeat` times (each from scratch, or with one warm planner) and
/// the last kept: for profiling.
fn plan_repeated(
    scenario: &batting::scenario::Scenario,
    repeat: u64,
    warm: bool,
) -> Result<batting::planner::PlanOutcome, batting::BattingError> {
    if warm {
        let mut planner = batting::planner::Planner::new(scenario.problem.clone())?;
        for _ in 1..repeat {
            std::hint::black_box(planner.plan(&scenario.throw, scenario.throw_time));
        }
        Ok(planner
            .plan(&scenario.throw, scenario.throw_time)
            .to_outcome())
    } else {
        let mut outcome = scenario.plan();
        for _ in 1..repeat {
            outcome = std::hint::black_box(scenario.plan());
        }
        Ok(outcome)
    }
}

/// `batting impact`: one impact case read as JSON from standard input, its outcome printed as
/// JSON.
fn run_impact() -> Result<u8, batting::BattingError> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| batting::BattingError::Parse(format!("cannot read standard input: {e}")))?;
    let case = batting::case::ImpactCase::from_json(&text)?;
    let j = case.outcome()?.to_json();
    println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
    Ok(0)
}
