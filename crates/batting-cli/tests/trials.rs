//! `batting trials` and `batting trial` as a user runs them: the JSON contract of issue 3,
//! the trace file, identical results whatever the thread count, the exact-world check, and
//! bad settings (exit code 2, one line on stderr, never a panic).

mod common;
use common::{batting, json};
use serde_json::Value;

const OUTCOMES: [&str; 6] = [
    "missed_object",
    "missed_target",
    "close",
    "success",
    "no_plan",
    "out_of_reach",
];

#[test]
fn trials_json_has_the_issue_keys_and_counts_every_trial() {
    let j = json(&batting(&[
        "trials", "--object", "pingpong", "--n", "16", "--seed", "4", "--json",
    ]));
    assert_eq!(j["trials"], 16);
    // The default policy is `replan` (issue 9: the default loop is the best combination).
    assert_eq!(j["policy"], "replan");
    assert_eq!(j["seed"], 4);
    let total: u64 = OUTCOMES
        .iter()
        .map(|k| j["outcomes"][k].as_u64().expect(k))
        .sum();
    assert_eq!(total, 16);
    assert!(j["median_miss_m"].is_number() || j["median_miss_m"].is_null());
    assert!(j["plan_latency_us"]["median"].is_number());
    assert!(j["plan_latency_us"]["p90"].is_number());
}

#[test]
fn exact_world_with_perfect_knowledge_succeeds_on_every_planned_throw() {
    // The circle: no line contacts, so every planned throw must succeed within 1 mm.
    let dir = std::env::temp_dir().join(format!("batting-trials-exact-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("trace.jsonl");
    let j = json(&batting(&[
        "trials",
        "--object",
        "pingpong",
        "--n",
        "20",
        "--seed",
        "2",
        "--policy",
        "perfect",
        "--world",
        "ideal",
        "--noise",
        "none",
        "--drag",
        "off",
        "--json",
        "--trace",
        trace.to_str().unwrap(),
    ]));
    let planned = 20
        - j["outcomes"]["no_plan"].as_u64().unwrap()
        - j["outcomes"]["out_of_reach"].as_u64().unwrap();
    assert!(planned >= 10);
    assert_eq!(j["outcomes"]["success"].as_u64().unwrap(), planned);
    let text = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 20);
    for (i, l) in lines.iter().enumerate() {
        assert_eq!(l["index"], i as u64);
        for key in ["throw", "estimate", "plan", "contact", "impact", "outcome"] {
            assert!(l.get(key).is_some(), "{key}");
        }
        if l["outcome"] == "success" {
            assert!(l["miss_distance"].as_f64().unwrap() < 1e-3);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_and_two_threads_give_the_same_trials() {
    let dir = std::env::temp_dir().join(format!("batting-trials-threads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |threads: &str| {
        let trace = dir.join(format!("t{threads}.jsonl"));
        let j = json(&batting(&[
            "trials",
            "--object",
            "hexagon",
            "--n",
            "10",
            "--seed",
            "7",
            "--threads",
            threads,
            "--json",
            "--trace",
            trace.to_str().unwrap(),
        ]));
        (
            j["outcomes"].clone(),
            std::fs::read_to_string(&trace).unwrap(),
        )
    };
    let (o1, t1) = run("1");
    let (o2, t2) = run("2");
    assert_eq!(o1, o2);
    assert_eq!(t1, t2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn trial_json_is_one_trial_with_its_time_series() {
    let j = json(&batting(&[
        "trial", "--seed", "3", "--object", "hexagon", "--json",
    ]));
    assert_eq!(j["seed"], 3);
    assert_eq!(j["index"], 0);
    for key in [
        "truth",
        "frames",
        "estimates",
        "plans",
        "arm",
        "post_impact",
        "step",
    ] {
        assert!(j["series"].get(key).is_some(), "series.{key}");
    }
    assert!(j["scene"]["object"]["geometry"]["kind"] == "polygon");
    assert!(!j["series"]["truth"].as_array().unwrap().is_empty());
    // The same trial as index 0 of `batting trials --seed 3`.
    let dir = std::env::temp_dir().join(format!("batting-trial-one-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let trace = dir.join("t.jsonl");
    let o = batting(&[
        "trials",
        "--object",
        "hexagon",
        "--n",
        "1",
        "--seed",
        "3",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let line: Value =
        serde_json::from_str(std::fs::read_to_string(&trace).unwrap().trim()).unwrap();
    assert_eq!(line, j["trial"]);
    let _ = std::fs::remove_dir_all(&dir);
    // The human summary runs too.
    let o = batting(&["trial", "--seed", "3"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("outcome"));
}

/// `--flight`, `--impact-model`, `--planner-friction` set the robot's planner (issue 8: the
/// loop plans with its estimated drag and the nominal friction it believes) and the summary
/// says which; a bad value is one line naming the option, exit 2.
#[test]
fn planner_options_set_the_robots_planner_and_bad_values_name_the_option() {
    let j = json(&batting(&[
        "trials", "--n", "2", "--seed", "3", "--flight", "drag", "--json",
    ]));
    assert_eq!(j["planner"]["flight"], "drag");
    assert_eq!(j["planner"]["impact_model"], "rigid");
    let o = batting(&[
        "trials",
        "--n",
        "1",
        "--seed",
        "3",
        "--impact-model",
        "frictional",
        "--json",
    ]);
    let j = json(&o);
    assert_eq!(j["planner"]["impact_model"], "frictional");
    assert_eq!(j["planner"]["friction"], 0.35);
    assert_eq!(j["planner"]["flight"], "ballistic");
    for (args, word) in [
        (&["trials", "--flight", "sideways"][..], "flight"),
        (&["trials", "--impact-model", "soft"][..], "impact_model"),
        (&["trials", "--planner-friction", "0.2"][..], "friction"),
        (
            &[
                "trials",
                "--impact-model",
                "frictional",
                "--planner-friction",
                "-1",
            ][..],
            "friction",
        ),
    ] {
        let o = batting(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(word), "{args:?}: {err}");
    }
}

#[test]
fn bad_settings_exit_2_with_one_line() {
    let cases: &[&[&str]] = &[
        &["trials", "--policy", "psychic"],
        &["trials", "--noise", "-1"],
        &["trials", "--noise", "loud"],
        &["trials", "--noise", "inf"],
        &["trials", "--drag", "maybe"],
        &["trials", "--n", "0"],
        &["trials", "--object", "brick"],
        &["trials", "--scenario", "/nonexistent/s.toml"],
        &["trials", "--threads", "0"],
        &["trials", "--latency", "-0.1"],
        &["trials", "--tracking", "telepathy"],
        &["trials", "--prediction", "oracle"],
        &["trials", "--n", "2", "--trace", "/nonexistent/dir/t.jsonl"],
        &["trial", "--seed", "1", "--policy", "psychic"],
        &["trial", "--seed", "1", "--object", "brick"],
        &["trials", "--objective", "fastest"],
        &["trials", "--objective", "energy,energy"],
        &[
            "trials",
            "--objective",
            "energy",
            "--min-probability",
            "0.5",
        ],
        &[
            "trials",
            "--objective",
            "energy_within",
            "--min-probability",
            "1.5",
        ],
    ];
    for args in cases {
        let o = batting(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error:"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // Argument errors caught by the parser (unknown flag, missing value, conflicting
    // options) also exit with 2.
    for args in [
        &["trials", "--bogus"][..],
        &["trial"][..],
        &["trials", "--object", "pingpong", "--scenario", "hexagon"][..],
    ] {
        let o = batting(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    }
}

#[test]
fn objectives_are_compared_on_the_same_throws_with_the_loops_probability() {
    let j = json(&batting(&[
        "trials",
        "--object",
        "pingpong",
        "--n",
        "4",
        "--seed",
        "2",
        "--policy",
        "paper",
        "--objective",
        "energy,energy_within",
        "--min-probability",
        "0.3",
        "--json",
    ]));
    let runs = j["policies"].as_array().expect("two runs");
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["objective"], "energy");
    assert_eq!(runs[1]["objective"], "energy_within");
    assert_eq!(runs[1]["min_probability"], 0.3);
    let paired = j["paired"].as_array().expect("paired");
    assert_eq!(paired[0]["a"], "paper/energy_within");
    assert_eq!(paired[0]["b"], "paper/energy");
    assert_eq!(paired[0]["n"], 4);
}

#[test]
fn calibration_plot_draws_a_trials_json_and_rejects_other_files() {
    let dir = std::env::temp_dir().join(format!("batting-calibration-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bins: Vec<Value> = (0..10)
        .map(|k| {
            let p = 0.1 * k as f64 + 0.05;
            serde_json::json!({"count": 60 * (k % 3), "predicted": p, "observed": (p + 0.02).min(1.0)})
        })
        .collect();
    let good = dir.join("run.json");
    let run = serde_json::json!({"scenario": "pingpong", "policy": "paper", "trials": 600,
        "calibration": bins, "brier": 0.2});
    std::fs::write(&good, run.to_string()).expect("write");
    let out = dir.join("cal.svg");
    let o = batting(&[
        "plot",
        "calibration",
        "--trials-json",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("0.020"));
    assert!(std::fs::read_to_string(&out).expect("svg").contains("<svg"));
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"trials": 3}"#).expect("write");
    let o = batting(&[
        "plot",
        "calibration",
        "--trials-json",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("calibration"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
