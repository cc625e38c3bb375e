//! `batting bench`: planning latency and instructions per plan for each built-in scenario and
//! its worst case, and the simulated experiment's throughput.
//!
//! Instructions are counted by running this binary's `plan --repeat 1` under
//! `valgrind --tool=callgrind`, collecting only inside `Problem::plan` (so loading and
//! printing are excluded); where valgrind is not installed they are reported as absent.

use batting::scenario::{Scenario, BUILTINS};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// The worst case of a scenario: the same throw with the target moved here (m), out of every
/// feasible batting's reach while the object still passes the arm, so that no hit time in
/// reach has a feasible state and the planner searches them all.
pub const WORST_CASE_TARGET: [f64; 2] = [2.0, 5.0];

/// The function callgrind counts: one whole plan.
const PLAN_SYMBOL: &str = "batting::planner::Problem::plan";

/// The CPU model from /proc/cpuinfo, or "unknown".
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let idx = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[idx.min(sorted.len() - 1)]
}

/// Throughput of the simulated experiment: `n` ping-pong trials under policy `paper` at the
/// paper's noise, on all cores (trials/s, seconds, threads).
fn trials_throughput(n: u64) -> Option<(f64, f64, usize)> {
    let scenario = Scenario::builtin("pingpong").ok()?;
    let settings = batting_sim::SimSettings {
        policy: batting_sim::Policy::Paper,
        ..batting_sim::SimSettings::default()
    };
    let exp = batting_sim::trial::Experiment::new(&scenario, settings).ok()?;
    let t = Instant::now();
    let records = batting_sim::montecarlo::run_trials(&exp, 1, n, &|| {});
    let secs = t.elapsed().as_secs_f64();
    std::hint::black_box(records);
    Some((n as f64 / secs, secs, rayon::current_num_threads()))
}

/// The TOML of a built-in scenario with its target moved to [`WORST_CASE_TARGET`].
fn worst_case_toml(toml: &str) -> String {
    toml.lines()
        .map(|l| {
            if l.starts_with("target =") {
                format!(
                    "target = [{:?}, {:?}]",
                    WORST_CASE_TARGET[0], WORST_CASE_TARGET[1]
                )
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// One benchmarked plan: a built-in scenario or its worst case.
struct Case {
    /// `paper-ellipse`, or `worst-paper-ellipse`.
    name: String,
    scenario: Scenario,
    /// What `batting plan --scenario` is given to plan it.
    argument: String,
}

fn cases(scratch: &Path) -> Vec<Case> {
    let mut out = Vec::new();
    for b in BUILTINS.iter() {
        if let Ok(scenario) = Scenario::builtin(b.name) {
            out.push(Case {
                name: b.name.to_string(),
                scenario,
                argument: b.name.to_string(),
            });
        }
    }
    for b in BUILTINS.iter() {
        let toml = worst_case_toml(b.toml);
        let path = scratch.join(format!("worst-{}.toml", b.name));
        if let (Ok(scenario), Ok(())) = (Scenario::from_toml(&toml), std::fs::write(&path, &toml)) {
            out.push(Case {
                name: format!("worst-{}", b.name),
                scenario,
                argument: path.to_string_lossy().into_owned(),
            });
        }
    }
    out
}

/// Instructions of one whole plan, counted by callgrind; `None` without valgrind.
fn instructions(argument: &str, scratch: &Path) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let out_file = scratch.join("callgrind.out");
    let output = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out_file.display()))
        .arg(format!("--toggle-collect={PLAN_SYMBOL}"))
        .arg(exe)
        .args(["plan", "--json", "--repeat", "1", "--scenario", argument])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .ok()?;
    let _ = std::fs::remove_file(&out_file);
    String::from_utf8_lossy(&output.stderr)
        .lines()
        .find_map(|l| l.split("Collected :").nth(1))
        .and_then(|n| n.trim().replace(',', "").parse().ok())
}

/// A row of the table (and of the JSON's `scenarios` or `worst_cases`). Its fields are in
/// the JSON's (alphabetical) key order.
#[derive(Serialize)]
struct Row {
    /// Instructions of one whole plan; `None` without valgrind or when not counted.
    instructions: Option<u64>,
    /// Median wall time of a plan (µs).
    median_us: f64,
    /// The case's name (`worst-` for a worst case).
    name: String,
    /// 90th percentile of the wall time of a plan (µs).
    p90_us: f64,
    /// Whether the case has a feasible plan.
    planned: bool,
    /// Plans timed.
    runs: usize,
}

/// The simulated experiment's throughput, in the JSON's key order.
#[derive(Serialize)]
struct Throughput {
    /// Trials run.
    n: u64,
    /// The object (`pingpong`).
    object: &'static str,
    /// The policy (`paper`).
    policy: &'static str,
    /// Wall time of the run (s).
    seconds: f64,
    /// Threads of rayon's pool.
    threads: usize,
    /// Trials per second (1/s).
    trials_per_s: f64,
}

/// `batting bench --json`, in its key order.
#[derive(Serialize)]
struct BenchReport<'a> {
    /// The CPU model.
    cpu: &'a str,
    /// The built-in scenarios' rows.
    scenarios: Vec<&'a Row>,
    /// Threads a plan runs on (1).
    threads: usize,
    /// The trials' throughput, when timed.
    trials: Option<Throughput>,
    /// The worst cases' target (m).
    worst_case_target: [f64; 2],
    /// The worst cases' rows.
    worst_cases: Vec<&'a Row>,
}

fn scratch_dir() -> PathBuf {
    std::env::temp_dir().join(format!("batting-bench-{}", std::process::id()))
}

/// Run and print; `trials` ping-pong trials are timed too (0 skips them); `count` runs
/// callgrind per case.
pub fn run(json: bool, runs: usize, trials: u64, count: bool) {
    let scratch = scratch_dir();
    let _ = std::fs::create_dir_all(&scratch);
    let rows: Vec<Row> = cases(&scratch)
        .into_iter()
        .map(|case| time_case(case, runs, count, &scratch))
        .collect();
    let _ = std::fs::remove_dir_all(&scratch);
    let cpu = cpu_model();
    let throughput = (trials > 0)
        .then(|| trials_throughput(trials))
        .flatten()
        .map(|(rate, secs, threads)| Throughput {
            n: trials,
            object: "pingpong",
            policy: "paper",
            seconds: secs,
            threads,
            trials_per_s: rate,
        });
    if json {
        let (scenarios, worst_cases): (Vec<&Row>, Vec<&Row>) =
            rows.iter().partition(|r| !r.name.starts_with("worst-"));
        let report = BenchReport {
            cpu: &cpu,
            scenarios,
            threads: 1,
            trials: throughput,
            worst_case_target: WORST_CASE_TARGET,
            worst_cases,
        };
        println!(
            "{}",
            serde_json::to_string_pretty(&report).unwrap_or_default()
        );
    } else {
        print_table(&rows, &cpu, count, throughput.as_ref());
    }
}

/// Time `runs` plans of one case after a warm-up plan (µs each), and count one plan's
/// instructions when `count`.
fn time_case(case: Case, runs: usize, count: bool, scratch: &Path) -> Row {
    let planned = matches!(
        case.scenario.plan(), // warm up
        batting::planner::PlanOutcome::Planned(_)
    );
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(case.scenario.plan());
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(|a, b| a.total_cmp(b));
    Row {
        instructions: if count {
            instructions(&case.argument, scratch)
        } else {
            None
        },
        name: case.name,
        median_us: percentile(&times, 0.5),
        p90_us: percentile(&times, 0.9),
        runs,
        planned,
    }
}

/// The human-readable table: one row per case, then the trials' throughput.
fn print_table(rows: &[Row], cpu: &str, count: bool, throughput: Option<&Throughput>) {
    println!("planning latency and instructions per whole plan, one thread, {cpu}");
    println!(
        "(worst-*: the scenario with target {WORST_CASE_TARGET:?}, no feasible state in reach)"
    );
    println!(
        "{:<20} {:>12} {:>12} {:>6} {:>14}",
        "scenario", "median µs", "p90 µs", "runs", "instructions"
    );
    for r in rows {
        let ir = r.instructions.map_or("n/a".to_string(), |n| n.to_string());
        println!(
            "{:<20} {:>12.1} {:>12.1} {:>6} {:>14}",
            r.name, r.median_us, r.p90_us, r.runs, ir
        );
    }
    if count && rows.iter().all(|r| r.instructions.is_none()) {
        println!("(instructions need valgrind on the PATH)");
    }
    if let Some(t) = throughput {
        println!(
            "trials: {} ping-pong trials, policy paper, paper noise: {:.2} s on {} threads ({:.0} trials/s)",
            t.n, t.seconds, t.threads, t.trials_per_s
        );
    }
}
