//! `batting serve`: a trial's observations replayed give the trial's plan; every line is
//! answered, bad lines name their field; late plans stand aside; the joint reference follows
//! the plan; TCP on loopback; 100 000 lines with 10 % faults.

use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_batting"))
}

/// Trial (`seed`, `index`) of `object` under `policy`: its `--observations` text and its
/// trace line. `serve` is given the same belief options.
fn observations(object: &str, policy: &str, seed: u64, index: u64) -> (String, Value) {
    let dir = std::env::temp_dir().join(format!("batting-serve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{object}-{policy}-{seed}-{index}.jsonl"));
    let out = bin()
        .args(["trial", "--object", object, "--policy", policy, "--json"])
        .args(["--seed", &seed.to_string(), "--index", &index.to_string()])
        .arg("--observations")
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trial: Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    (text, trial["trial"].clone())
}

fn serve(input: &str, args: &[&str]) -> Vec<Value> {
    let mut child = bin()
        .arg("serve")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let text = input.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn of_type<'a>(lines: &'a [Value], kind: &str) -> Vec<&'a Value> {
    lines.iter().filter(|l| l["type"] == kind).collect()
}

/// The last adopted (not late) plan line.
fn last_plan(lines: &[Value]) -> Option<&Value> {
    of_type(lines, "plan")
        .into_iter()
        .rev()
        .find(|p| p["late"] == false)
}

/// Replay tolerance: the plan is the same computation on the same numbers (JSON floats
/// round-trip exactly), so 1e-12 is the issue's bound, not a fudge.
const REPLAY_TOLERANCE: f64 = 1e-12;

fn assert_same_plan(served: &Value, trial_plan: &Value) {
    let close = |a: &Value, b: &Value, what: &str| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!((a - b).abs() <= REPLAY_TOLERANCE, "{what}: {a} vs {b}");
    };
    close(&served["hit_time"], &trial_plan["hit_time"], "hit_time");
    assert!(served["target"].is_array() && served["status"] == "planned");
    close(&served["made_at"], &trial_plan["made_at"], "made_at");
    close(
        &served["motion_start_time"],
        &trial_plan["motion_start_time"],
        "motion_start_time",
    );
    for k in 0..2 {
        close(
            &served["arm_state"]["theta"][k],
            &trial_plan["theta"][k],
            "theta",
        );
        close(
            &served["arm_state"]["theta_dot"][k],
            &trial_plan["theta_dot"][k],
            "theta_dot",
        );
        close(
            &served["contact"]["point"][k],
            &trial_plan["contact_point"][k],
            "contact point",
        );
    }
}

/// `serve`'s belief for the ping-pong trials of policy `paper` that these tests replay (the
/// default policy is `replan`).
const PINGPONG_PAPER: [&str; 6] = [
    "--object",
    "pingpong",
    "--policy",
    "paper",
    "--deadline",
    "none",
];

/// A trial with a plan under `policy` (the first of indices 0..10).
fn planned_trial(object: &str, policy: &str) -> (String, Value) {
    (0..10)
        .map(|i| observations(object, policy, 1, i))
        .find(|(_, t)| !t["plan"].is_null())
        .expect("a trial with a plan among the first ten")
}

#[test]
fn serve_replays_the_trials_plan_to_1e_12() {
    for (object, policy) in [("pingpong", "paper"), ("hexagon", "replan")] {
        let (obs, trial) = planned_trial(object, policy);
        let lines = serve(
            &obs,
            &["--object", object, "--policy", policy, "--deadline", "none"],
        );
        assert!(
            of_type(&lines, "error").is_empty(),
            "{:?}",
            of_type(&lines, "error")
        );
        let plan = last_plan(&lines).expect("serve made a plan");
        assert_same_plan(plan, &trial["plan"]);
        // One estimate per frame line, one acknowledgement per arm line.
        let frames = obs.lines().filter(|l| l.contains("\"frame\"")).count();
        assert_eq!(of_type(&lines, "estimate").len(), frames);
        assert_eq!(of_type(&lines, "arm").len(), 1);
    }
}

#[test]
fn the_joint_reference_runs_at_500_hz_to_the_planned_hit() {
    let (obs, _) = planned_trial("pingpong", "paper");
    let lines = serve(&obs, &PINGPONG_PAPER);
    let plan = last_plan(&lines).unwrap();
    let cmds = of_type(&lines, "command");
    let t: Vec<f64> = cmds.iter().map(|c| c["t"].as_f64().unwrap()).collect();
    assert!(t
        .windows(2)
        .all(|w| ((w[1] - w[0]) - 1.0 / 500.0).abs() < 1e-12));
    let hit = plan["hit_time"].as_f64().unwrap();
    let made = plan["made_at"].as_f64().unwrap();
    assert!(t[0] >= made && t[0] < made + 1.0 / 500.0 + 1e-12);
    assert!(*t.last().unwrap() <= hit && *t.last().unwrap() > hit - 1.0 / 500.0);
    // From the last tick the reference reaches the planned hit state: the swing's timing is
    // solved to about 1e-9 s, so 1e-6 (rad/s, rad) bounds what is left.
    const HIT_STATE_TOLERANCE: f64 = 1e-6;
    let last = cmds.last().unwrap();
    for k in 0..2 {
        let w = plan["arm_state"]["theta_dot"][k].as_f64().unwrap();
        let q = plan["arm_state"]["theta"][k].as_f64().unwrap();
        let dt = hit - t.last().unwrap();
        let w_ref = last["theta_dot"][k].as_f64().unwrap();
        let q_ref = last["theta"][k].as_f64().unwrap();
        let a = last["theta_ddot"][k].as_f64().unwrap();
        let rate = w_ref + a * dt;
        let angle = q_ref + w_ref * dt + 0.5 * a * dt * dt;
        assert!(
            (rate - w).abs() < HIT_STATE_TOLERANCE,
            "joint {k} rate {rate} vs {w}"
        );
        assert!(
            (angle - q).abs() < HIT_STATE_TOLERANCE,
            "joint {k} angle {angle} vs {q}"
        );
    }
    // Before the swing starts the arm rests.
    let start = plan["motion_start_time"].as_f64().unwrap();
    for c in cmds.iter().filter(|c| c["t"].as_f64().unwrap() < start) {
        assert_eq!(c["theta_dot"], serde_json::json!([0.0, 0.0]));
    }
}

#[test]
fn a_plan_past_the_deadline_is_reported_late_and_not_adopted() {
    let (obs, _) = planned_trial("pingpong", "paper");
    let lines = serve(&obs, &["--object", "pingpong", "--deadline", "1e-9"]);
    let plans = of_type(&lines, "plan");
    assert!(!plans.is_empty());
    assert!(plans
        .iter()
        .all(|p| p["late"] == true && p["hit_time"].is_f64()));
    assert!(of_type(&lines, "command").is_empty());
}

#[test]
fn bad_lines_are_answered_with_their_line_and_field() {
    let input = [
        r#"{"type":"frame","t":0.0,"pixel":[1000.0,500.0]}"#,
        r#"not json"#,
        r#"{"type":"frame","pixel":[1.0,2.0]}"#,
        r#"{"type":"frame","t":"soon","pixel":[1.0,2.0]}"#,
        r#"{"type":"frame","t":1e308,"pixel":[1.0,2.0]}"#,
        r#"{"type":"frame","t":0.0,"pixel":[1000.0,500.0]}"#,
        r#"{"type":"frame","t":0.01,"pixel":[1e308,500.0]}"#,
        r#"{"type":"frame","t":0.01,"pixel":[1.0]}"#,
        r#"{"type":"photo","t":0.01}"#,
        r#"{"type":"frame","t":0.01,"pixel":[1.0,2.0],"colour":"red"}"#,
        r#"{"type":"arm","t":0.0,"theta":[0.0,3.0],"theta_dot":[0.0,1e9]}"#,
        r#"[1, 2]"#,
        "",
        r#"{"type":"reset"}"#,
        r#"{"type":"frame","t":0.0,"pixel":[1000.0,500.0]}"#,
    ]
    .join("\n");
    let lines = serve(&format!("{input}\n"), &["--object", "pingpong"]);
    let errors: Vec<(u64, String)> = of_type(&lines, "error")
        .iter()
        .map(|e| {
            (
                e["line"].as_u64().unwrap(),
                e["message"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let expect = [
        (2, "not JSON"),
        (3, "missing field `t`"),
        (4, "invalid `t`: must be a number"),
        (5, "invalid `t`: must lie within"),
        (6, "invalid `t`: frames must arrive in time order"),
        (7, "invalid `pixel`"),
        (8, "invalid `pixel`: must be two numbers"),
        (9, "invalid `type`"),
        (10, "unknown field `colour`"),
        (11, "invalid `theta_dot[1]`"),
        (12, "expected a JSON object"),
        (13, "not JSON"),
    ];
    assert_eq!(errors.len(), expect.len(), "{errors:?}");
    for ((line, msg), (want_line, want)) in errors.iter().zip(expect) {
        assert_eq!(*line, want_line);
        assert!(msg.contains(want), "line {line}: {msg}");
    }
    // After the reset the same frame time is accepted again.
    let estimates = of_type(&lines, "estimate");
    assert_eq!(estimates.len(), 2);
    assert_eq!(estimates[1]["line"], 15);
    assert_eq!(of_type(&lines, "reset")[0]["line"], 14);
}

#[test]
fn serve_listens_on_loopback_tcp() {
    let (obs, trial) = planned_trial("pingpong", "paper");
    let mut child = bin()
        .args(["serve", "--object", "pingpong", "--policy", "paper"])
        .args(["--deadline", "none"])
        .args(["--listen", "127.0.0.1:0"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut banner = String::new();
    stderr.read_line(&mut banner).unwrap();
    let addr = banner.trim().rsplit(' ').next().unwrap().to_string();
    let result = (|| -> std::io::Result<Vec<Value>> {
        let mut stream = std::net::TcpStream::connect(&addr)?;
        stream.write_all(obs.as_bytes())?;
        stream.shutdown(std::net::Shutdown::Write)?;
        let mut text = String::new();
        stream.read_to_string(&mut text)?;
        Ok(text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect())
    })();
    let _ = child.kill();
    let _ = child.wait();
    let lines = result.unwrap();
    assert_same_plan(last_plan(&lines).unwrap(), &trial["plan"]);
    let bad = bin()
        .args(["serve", "--listen", "0.0.0.0:7878"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("only loopback"));
}

/// The kinds of malformed line the issue lists, for the frame just after `t` (s).
fn malformed(kind: usize, t: f64, last_frame: f64) -> String {
    match kind % 12 {
        0 => "{\"type\": \"frame\", \"t\": ".to_string(), // not JSON
        1 => format!(r#"{{"type":"frame","t":{t}}}"#),    // missing pixel
        2 => format!(r#"{{"type":"frame","t":{t},"pixel":"here"}}"#), // mistyped
        3 => r#"{"type":"frame","t":NaN,"pixel":[1.0,2.0]}"#.to_string(),
        4 => format!(r#"{{"type":"frame","t":{t},"pixel":[Infinity,2.0]}}"#),
        5 => format!(r#"{{"type":"frame","t":{t},"pixel":[1e308,2.0]}}"#),
        6 => r#"{"type":"frame","t":1e308,"pixel":[1.0,2.0]}"#.to_string(),
        7 => format!(
            r#"{{"type":"frame","t":{},"pixel":[1.0,2.0]}}"#,
            last_frame - 0.5
        ), // out of order
        8 => format!(r#"{{"type":"frame","t":{last_frame},"pixel":[1.0,2.0]}}"#), // duplicate
        9 => format!(r#"{{"type":"photo","t":{t}}}"#),                            // unknown type
        10 => format!(r#"{{"type":"arm","t":{t},"theta":[0.0,"x"],"theta_dot":[0.0,0.0]}}"#),
        _ => format!(r#"{{"type":"frame","t":{t},"pixel":[1.0,2.0],"marker_angle":-1e400}}"#),
    }
}

#[test]
fn a_hundred_thousand_lines_with_ten_percent_faults_are_all_answered_and_plan_the_same() {
    let (obs, _) = planned_trial("pingpong", "paper");
    let obs_lines: Vec<&str> = obs.lines().collect();
    let clean = serve(&obs, &PINGPONG_PAPER);
    // The same plan, wherever its frame sits in the stream.
    let without_line = |p: &Value| {
        let mut p = p.clone();
        p.as_object_mut().unwrap().remove("line");
        p
    };
    let clean_plan = without_line(last_plan(&clean).unwrap());
    // 100 000 lines: the trial's (arm + frames), 10 000 malformed, one of them 1 MB, and
    // valid arm readings at rest in between.
    const TOTAL: usize = 100_000;
    let frame_time = |l: &str| -> Option<f64> {
        let v: Value = serde_json::from_str(l).ok()?;
        (v["type"] == "frame").then(|| v["t"].as_f64()).flatten()
    };
    let mut lines: Vec<String> = Vec::with_capacity(TOTAL);
    let mut next_obs = 0;
    let mut last_frame = -1.0;
    let mut arm_t = 1.0e-6;
    let mut bad = 0;
    for i in 0..TOTAL {
        let slot = i * obs_lines.len() / TOTAL;
        if next_obs <= slot && next_obs < obs_lines.len() {
            let l = obs_lines[next_obs];
            if let Some(t) = frame_time(l) {
                last_frame = t;
            }
            lines.push(l.to_string());
            next_obs += 1;
        } else if i % 10 == 5 && last_frame >= 0.0 {
            let text = if bad == 0 {
                format!(
                    r#"{{"type":"frame","t":1.0,"pixel":[1.0,2.0],"pad":"{}"}}"#,
                    "x".repeat(1 << 20)
                )
            } else {
                malformed(bad, last_frame + 1e-4, last_frame)
            };
            bad += 1;
            lines.push(text);
        } else {
            arm_t += 1e-5;
            lines.push(format!(
                r#"{{"type":"arm","t":{arm_t},"theta":[0.0,3.0],"theta_dot":[0.0,0.0]}}"#
            ));
        }
    }
    assert_eq!(next_obs, obs_lines.len());
    // One line in ten after the first frame (about line 1000) is malformed.
    assert!(bad >= TOTAL / 10 - 200, "{bad} malformed lines");
    let input = lines.join("\n") + "\n";

    let mut child = bin()
        .args(["serve", "--object", "pingpong", "--policy", "paper"])
        .args(["--deadline", "none"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        stdin.write_all(input.as_bytes()).unwrap();
        stdin // kept open until the answers are read
    });
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut answered = vec![false; TOTAL + 1];
    let mut served = Vec::new();
    let mut text = String::new();
    let mut count = 0;
    while count < TOTAL {
        text.clear();
        if out.read_line(&mut text).unwrap() == 0 {
            break;
        }
        let v: Value = serde_json::from_str(&text).unwrap();
        if let Some(l) = v["line"].as_u64() {
            if !answered[l as usize] {
                answered[l as usize] = true;
                count += 1;
            }
        }
        if v["type"] == "plan" || v["type"] == "error" {
            served.push(v);
        }
    }
    // Every line answered while serve still runs: read its peak memory now.
    let peak_kb = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        });
    drop(writer.join().unwrap());
    let status = child.wait().unwrap();
    assert!(status.success(), "serve did not exit cleanly: {status:?}");
    assert_eq!(count, TOTAL, "lines answered");
    assert!(answered[1..].iter().all(|a| *a));
    let errors = served.iter().filter(|v| v["type"] == "error").count();
    assert_eq!(errors, bad, "one error per malformed line");
    assert!(served.iter().any(|v| v["message"]
        .as_str()
        .is_some_and(|m| m.contains("line too long"))));
    let plan = without_line(last_plan(&served).unwrap());
    assert_eq!(plan, clean_plan, "the faults changed the plan");
    if let Some(kb) = peak_kb {
        eprintln!("serve's peak memory over {TOTAL} lines: {kb} kB");
        // The 1 MB line is never held whole: the peak stays far below the input's 6 MB.
        assert!(kb < 64 * 1024, "peak memory {kb} kB");
    } else {
        eprintln!("no /proc: peak memory not checked");
    }
}
