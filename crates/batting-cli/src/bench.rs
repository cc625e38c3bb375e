//! `batting bench`: planning latency and instructions per plan for each built-in scenario and
//! its worst case, and the simulated experiment's throughput.
//!
//! Instructions are counted by running this binary's `plan --repeat 1` under
//! `valgrind --tool=callgrind`, collecting only inside `Problem::plan` (so loading and
//! printing are excluded); where valgrind is not installed they are reported as absent.

use batting::scenario::{Scenario, BUILTINS};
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

/// A row of the table.
struct Row {
    name: String,
    median_us: f64,
    p90_us: f64,
    runs: usize,
    instructions: Option<u64>,
    planned: bool,
}

fn scratch_dir() -> PathBuf {
    std::env::temp_dir().join(format!("batting-bench-{}", std::process::id()))
}

/// Run and print; `trials` ping-pong trials are timed too (0 skips them); `count` runs
/// callgrind per case.
pub fn run(json: bool, runs: usize, trials: u64, count: bool) {
    let scratch = scratch_dir();
    let _ = std::fs::create_dir_all(&scratch);
    let mut rows = Vec::new();
    for case in cases(&scratch) {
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
        rows.push(Row {
            instructions: if count {
                instructions(&case.argument, &scratch)
            } else {
                None
            },
            name: case.name,
            median_us: percentile(&times, 0.5),
            p90_us: percentile(&times, 0.9),
            runs,
            planned,
        });
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let cpu = cpu_model();
    let throughput = if trials > 0 {
        trials_throughput(trials)
    } else {
        None
    };
    let (builtins, worst): (Vec<&Row>, Vec<&Row>) =
        rows.iter().partition(|r| !r.name.starts_with("worst-"));
    let row_json = |r: &&Row| {
        serde_json::json!({
            "name": r.name, "median_us": r.median_us, "p90_us": r.p90_us, "runs": r.runs,
            "instructions": r.instructions, "planned": r.planned,
        })
    };
    if json {
        let j = serde_json::json!({
            "cpu": cpu,
            "threads": 1,
            "scenarios": builtins.iter().map(row_json).collect::<Vec<_>>(),
            "worst_cases": worst.iter().map(row_json).collect::<Vec<_>>(),
            "worst_case_target": WORST_CASE_TARGET,
            "trials": throughput.map(|(rate, secs, threads)| serde_json::json!({
                "object": "pingpong", "policy": "paper", "n": trials,
                "seconds": secs, "trials_per_s": rate, "threads": threads,
            })),
        });
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
    } else {
        println!("planning latency and instructions per whole plan, one thread, {cpu}");
        println!(
            "(worst-*: the scenario with target {WORST_CASE_TARGET:?}, no feasible state in reach)"
        );
        println!(
            "{:<20} {:>12} {:>12} {:>6} {:>14}",
            "scenario", "median µs", "p90 µs", "runs", "instructions"
        );
        for r in &rows {
            let ir = r.instructions.map_or("n/a".to_string(), |n| n.to_string());
            println!(
                "{:<20} {:>12.1} {:>12.1} {:>6} {:>14}",
                r.name, r.median_us, r.p90_us, r.runs, ir
            );
        }
        if count && rows.iter().all(|r| r.instructions.is_none()) {
            println!("(instructions need valgrind on the PATH)");
        }
        if let Some((rate, secs, threads)) = throughput {
            println!(
                "trials: {trials} ping-pong trials, policy paper, paper noise: {secs:.2} s on {threads} threads ({rate:.0} trials/s)"
            );
        }
    }
}
