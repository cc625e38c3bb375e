//! `batting view`, `batting plot trials` and `batting trials --plot` as a user runs them: the
//! page embeds exactly what `batting trial --json` prints, the trials figure counts what
//! `batting trials --json` counts, and bad input is exit code 2 with one line on stderr.

mod common;
use common::{batting, code};
use serde_json::Value;
use std::path::PathBuf;
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let d =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-view-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// A bad-input failure: exit code 2 and one line on stderr containing `needle`.
fn assert_bad_input(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(code(o), 2, "stderr: {err}");
    assert!(err.contains(needle), "stderr lacks {needle:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The JSON inside `<script type="application/json" id="trial-data">`.
fn embedded(html: &str) -> Value {
    let open = r#"<script type="application/json" id="trial-data">"#;
    let start = html.find(open).expect("the data element") + open.len();
    let end = start + html[start..].find("</script>").expect("its end");
    serde_json::from_str(&html[start..end]).expect("the embedded data is JSON")
}

#[test]
fn view_embeds_exactly_what_batting_trial_prints() {
    for (object, seed, index, policy) in [
        ("pingpong", "1", "0", "paper"),
        ("paper-polygon", "2", "3", "replan"),
        ("hexagon", "7", "0", "perfect"),
    ] {
        let out = tmp(&format!("{object}-{seed}-{index}.html"));
        let o = batting(&[
            "view",
            "--object",
            object,
            "--seed",
            seed,
            "--index",
            index,
            "--policy",
            policy,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).starts_with("wrote "));
        let html = std::fs::read_to_string(&out).unwrap();
        let page = embedded(&html);
        let t = batting(&[
            "trial", "--object", object, "--seed", seed, "--index", index, "--policy", policy,
            "--json",
        ]);
        assert_eq!(code(&t), 0, "{}", stderr(&t));
        let trial: Value = serde_json::from_slice(&t.stdout).unwrap();
        for key in [
            "scenario", "policy", "noise", "seed", "index", "settings", "scene", "trial", "series",
        ] {
            assert_eq!(page[key], trial[key], "{object}: `{key}` differs");
        }
        // The derived block: one plane point per camera frame, null for the lost ones.
        let frames = trial["series"]["frames"].as_array().unwrap();
        let world = page["viewer"]["frames_world"].as_array().unwrap();
        assert_eq!(world.len(), frames.len());
        for (f, w) in frames.iter().zip(world) {
            assert_eq!(f["seen"].as_bool().unwrap(), !w.is_null());
        }
        let _ = std::fs::remove_file(&out);
    }
}

#[test]
fn view_reports_bad_input_on_one_line() {
    let out = tmp("bad.html");
    let o = out.to_str().unwrap();
    assert_bad_input(
        &batting(&["view", "--policy", "best", "--out", o]),
        "policy",
    );
    assert_bad_input(&batting(&["view", "--noise=-1", "--out", o]), "noise");
    assert_bad_input(&batting(&["view", "--drag", "maybe", "--out", o]), "drag");
    assert_bad_input(&batting(&["view", "--object", "kite", "--out", o]), "kite");
    assert_bad_input(
        &batting(&["view", "--out", "/nonexistent-dir/v.html"]),
        "/nonexistent-dir/v.html",
    );
}

#[test]
fn trials_plot_counts_what_batting_trials_counts() {
    let trace = tmp("default-policy.jsonl");
    let plot = tmp("after-run.svg");
    let o = batting(&[
        "trials",
        "--object",
        "pingpong",
        "--n",
        "24",
        "--seed",
        "5",
        "--json",
        "--trace",
        trace.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // The plot's message goes to stderr: stdout stays one JSON document.
    let summary: Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    assert!(stderr(&o).contains("trials plot"));
    let svg_after_run = std::fs::read_to_string(&plot).unwrap();
    let from_trace = tmp("from-trace.svg");
    let p = batting(&[
        "plot",
        "trials",
        "--trace",
        trace.to_str().unwrap(),
        "--out",
        from_trace.to_str().unwrap(),
    ]);
    assert_eq!(code(&p), 0, "{}", stderr(&p));
    let svg_from_trace = std::fs::read_to_string(&from_trace).unwrap();
    for svg in [&svg_after_run, &svg_from_trace] {
        assert!(svg.contains("<svg"));
        for (key, label) in [
            ("success", "success (&lt; 0.1 m)"),
            ("close", "close (&lt; 0.3 m)"),
            ("missed_target", "missed target (≥ 0.3 m)"),
        ] {
            let k = summary["outcomes"][key].as_u64().unwrap();
            assert!(
                svg.contains(&format!("{label}: {k}")),
                "the legend counts {k} for {key}"
            );
        }
        assert!(svg.contains("replan: "), "the default policy's legend");
        assert!(svg.contains("0.1 m") && svg.contains("0.3 m"));
    }
    // The same trace with another object is refused, not drawn wrong.
    assert_bad_input(
        &batting(&[
            "plot",
            "trials",
            "--trace",
            trace.to_str().unwrap(),
            "--object",
            "hexagon",
            "--out",
            tmp("wrong.svg").to_str().unwrap(),
        ]),
        "recomputed",
    );
    assert_bad_input(
        &batting(&[
            "plot",
            "trials",
            "--trace",
            trace.to_str().unwrap(),
            "--n",
            "5",
            "--out",
            tmp("n.svg").to_str().unwrap(),
        ]),
        "--trace",
    );
    assert_bad_input(
        &batting(&[
            "plot",
            "trials",
            "--trace",
            "/nonexistent-dir/t.jsonl",
            "--out",
            tmp("none.svg").to_str().unwrap(),
        ]),
        "/nonexistent-dir/t.jsonl",
    );
}

#[test]
fn plot_trials_runs_the_trials_when_no_trace_is_given() {
    let out = tmp("run.png");
    let o = batting(&[
        "plot",
        "trials",
        "--n",
        "10",
        "--policy",
        "perfect,paper",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("perfect: 10 throws, paper: 10 throws"),
        "{stdout}"
    );
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_bad_input(
        &batting(&[
            "plot",
            "trials",
            "--policy",
            "lucky",
            "--out",
            out.to_str().unwrap(),
        ]),
        "policy",
    );
}

#[test]
fn trials_plot_path_is_checked_before_the_trials_run() {
    // clap refuses the value before any trial: exit 2 and the reason.
    let o = batting(&["trials", "--n", "10000000", "--plot", "t.pdf"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains(".svg or .png"), "{}", stderr(&o));
}
