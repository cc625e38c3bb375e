//! `batting ablation`: what each difference of the lab world costs (issue 7, item 5).
//!
//! One policy runs on the same throws (same master seed, so trial `i` is the same throw in
//! every row) in the ideal world, with each component of the lab world alone, in the whole lab
//! world, and with all but each component. Each row gives the success over all throws with
//! its Wilson interval and a paired difference on the same throws (Newcombe's interval,
//! McNemar's exact p): a component alone against `ideal` (what it costs on its own), and all
//! but one against `lab` (what removing it recovers).

use crate::trials::{experiment, CommonArgs};
use batting::BattingError;
use batting_sim::compare::{paired_success, success_over, PairedDifference};
use batting_sim::lab::Component;
use batting_sim::montecarlo::run_trials_on;
use batting_sim::options::check_trials;
use batting_sim::trial::TrialRecord;
use serde::Serialize;
use std::io::Write;
use std::time::Instant;

/// `batting ablation`.
#[derive(clap::Args, Debug, Clone)]
pub struct AblationArgs {
    /// The trial options, as for `batting trials`; `--world` is set by the ablation itself
    /// and must be left at its default. The policy defaults to `replan`, as the README's table.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Throws per row (every row flies the same throws).
    #[arg(long, default_value_t = 300)]
    pub n: u64,
    /// Master seed; trial i's seed derives from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Which world a row runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowKind {
    /// No component on: the truth is the belief (drag only).
    Ideal,
    /// One component on.
    Alone,
    /// Every component on.
    Lab,
    /// Every component but one.
    AllBut,
}

/// One row of the ablation.
#[derive(Debug, Clone, Serialize)]
pub struct AblationRow {
    /// Which world.
    pub kind: RowKind,
    /// The component alone or left out (`None` for `ideal` and `lab`).
    pub component: Option<Component>,
    /// The `--world` value the row ran.
    pub world: String,
    /// Throws batted to success (miss < 0.1 m).
    pub successes: usize,
    /// Throws.
    pub trials: usize,
    /// `successes / trials`.
    pub success: f64,
    /// Wilson 95 % interval of `success`.
    pub success_ci95: [f64; 2],
    /// Against `ideal` (a component alone) or `lab` (all but one), on the same throws.
    pub paired: Option<PairedDifference>,
    /// Wall time of the row (s).
    pub elapsed_s: f64,
}

/// The rows' worlds, in order: ideal, each alone, lab, all but each.
fn worlds() -> Vec<(RowKind, Option<Component>, String)> {
    let mut out = vec![(RowKind::Ideal, None, "ideal".to_string())];
    for c in Component::ALL {
        out.push((RowKind::Alone, Some(c), c.name().to_string()));
    }
    out.push((RowKind::Lab, None, "lab".to_string()));
    for c in Component::ALL {
        let rest: Vec<&str> = Component::ALL
            .into_iter()
            .filter(|o| *o != c)
            .map(Component::name)
            .collect();
        out.push((RowKind::AllBut, Some(c), rest.join(",")));
    }
    out
}

/// One row's world and what its trials gave.
struct RowRun {
    kind: RowKind,
    component: Option<Component>,
    world: String,
    records: Vec<TrialRecord>,
    elapsed_s: f64,
}

/// Run every row's world on the same throws.
fn run_rows(args: &AblationArgs) -> Result<Vec<RowRun>, BattingError> {
    let mut out = Vec::new();
    for (kind, component, world) in worlds() {
        let mut c = args.common.clone();
        c.world = world.clone();
        let exp = experiment(&c)?;
        let clock = Instant::now();
        let records = run_trials_on(args.threads, &exp, args.seed, args.n, &|| {})?;
        out.push(RowRun {
            kind,
            component,
            world,
            records,
            elapsed_s: clock.elapsed().as_secs_f64(),
        });
    }
    Ok(out)
}

/// `batting ablation`.
pub fn run(args: AblationArgs) -> Result<u8, BattingError> {
    check_trials(args.n)?;
    if args.common.world != "lab" {
        return Err(BattingError::field(
            "world",
            "the ablation runs every world itself; leave --world at its default",
        ));
    }
    if args.common.policy.contains(',') {
        return Err(BattingError::field(
            "policy",
            "the ablation runs one policy (e.g. --policy replan)",
        ));
    }
    // Fail on bad options before the work.
    experiment(&args.common)?;
    let runs = run_rows(&args)?;
    let reference = |k: RowKind| {
        runs.iter()
            .find(|r| r.kind == k)
            .map(|r| r.records.as_slice())
    };
    let (ideal, lab) = (reference(RowKind::Ideal), reference(RowKind::Lab));
    let rows: Vec<AblationRow> = runs
        .iter()
        .map(|r| {
            let RowRun {
                kind,
                component,
                world,
                records,
                elapsed_s,
            } = r;
            let (successes, trials, success, ci) = success_over(records, &|_| true);
            let against = match kind {
                RowKind::Alone => ideal.map(|r| ("ideal", r)),
                RowKind::AllBut => lab.map(|r| ("lab", r)),
                _ => None,
            };
            AblationRow {
                kind: *kind,
                component: *component,
                world: world.clone(),
                successes,
                trials,
                success,
                success_ci95: ci,
                paired: against
                    .map(|b| paired_success((world.as_str(), records), b, "all", &|_| true)),
                elapsed_s: *elapsed_s,
            }
        })
        .collect();
    let text = if args.common.json {
        let j = serde_json::json!({
            "policy": args.common.policy,
            "trials": args.n,
            "seed": args.seed,
            "rows": rows,
        });
        format!("{}\n", serde_json::to_string_pretty(&j).unwrap_or_default())
    } else {
        table(&rows)
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(0)
}

/// The rows as a Markdown table.
fn table(rows: &[AblationRow]) -> String {
    let mut o = String::from(
        "| world | success [Wilson 95 %] | paired difference [Newcombe 95 %], McNemar p |\n|---|---|---|\n",
    );
    for r in rows {
        let label = match (r.kind, r.component) {
            (RowKind::AllBut, Some(c)) => format!("all but `{}`", c.name()),
            _ => format!("`{}`", r.world),
        };
        let paired = r.paired.as_ref().map_or(String::from("–"), |d| {
            format!(
                "{:+.1} % [{:+.1}, {:+.1}] vs `{}`, p = {:.3}",
                100.0 * d.difference,
                100.0 * d.ci95[0],
                100.0 * d.ci95[1],
                d.b,
                d.mcnemar_p
            )
        });
        o.push_str(&format!(
            "| {label} | {} of {} ({:.1} %) [{:.1}, {:.1}] | {paired} |\n",
            r.successes,
            r.trials,
            100.0 * r.success,
            100.0 * r.success_ci95[0],
            100.0 * r.success_ci95[1],
        ));
    }
    o
}
