//! `batting.trials`: the simulated experiment (Table II by Monte Carlo) from Python.

use crate::convert::{to_py, value_error};
use batting_sim::compare::common_planned;
use batting_sim::montecarlo::{run_trials_on, Summary};
use batting_sim::options::{add_success_shares, check_trials, summary_json, TrialOptions};
use batting_sim::trial::TrialRecord;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::Instant;

/// One trace key's values over the trials (`Null` where a trial has none).
type Columns = BTreeMap<String, Vec<Value>>;

/// Every leaf of a trace line, by dotted path (`plan.hit_time`, `throw.position`, ...);
/// arrays stay whole (a `[x, y]` is one column of pairs).
fn leaves(prefix: &str, v: &Value, i: usize, n: usize, cols: &mut Columns) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&path, x, i, n, cols);
            }
        }
        leaf => {
            cols.entry(prefix.to_string())
                .or_insert_with(|| vec![Value::Null; n])[i] = leaf.clone();
        }
    }
}

/// A column as a numpy array: numbers (NaN where absent) as float64, fixed-length number
/// arrays as a 2-D float64 array, booleans as bool, anything else as an object array.
fn column<'py>(
    py: Python<'py>,
    np: &Bound<'py, PyModule>,
    values: &[Value],
) -> PyResult<Bound<'py, PyAny>> {
    let numbers: Option<Vec<f64>> = values
        .iter()
        .map(|v| match v {
            Value::Null => Some(f64::NAN),
            x => x.as_f64(),
        })
        .collect();
    if let Some(x) = numbers {
        return np.call_method1("array", (x,));
    }
    let width = values.iter().find_map(|v| v.as_array().map(Vec::len));
    let rows: Option<Vec<Vec<f64>>> = values
        .iter()
        .map(|v| match v {
            Value::Null => width.map(|w| vec![f64::NAN; w]),
            Value::Array(a) if Some(a.len()) == width => a.iter().map(Value::as_f64).collect(),
            _ => None,
        })
        .collect();
    if let (Some(r), Some(w)) = (rows, width) {
        if w > 0 {
            return np.call_method1("array", (r,));
        }
    }
    if values.iter().all(|v| v.is_boolean()) {
        let b: Vec<bool> = values.iter().map(|v| v.as_bool() == Some(true)).collect();
        return np.call_method1("array", (b,));
    }
    let objects = values
        .iter()
        .map(|v| to_py(py, v))
        .collect::<PyResult<Vec<_>>>()?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "object")?;
    let arr = np.call_method("empty", (objects.len(),), Some(&kwargs))?;
    for (i, o) in objects.into_iter().enumerate() {
        arr.set_item(i, o)?;
    }
    Ok(arr)
}

/// Simulate `n` throws (Sec. V, Table II): the summary dict of `batting trials --json`, plus
/// `per_trial`, a dict of numpy arrays with one entry per trial for every key of the trace
/// line (`batting trials --trace`), by dotted path: `outcome`, `miss_distance`,
/// `plan.hit_time`, `estimate.frames`, `contact.time_error`, `throw.position` (n × 2), ...
/// (NaN where a trial has none). The options are the command line's (`world`: `lab`,
/// `ideal` or components `C1,C2,...`; `aim`: `drag-free`, `estimated` or `oracle`;
/// `replan_during_swing`: under `replan`, `perfect` and `oracle`, keep replanning after the
/// swing began, default `True`, as `--replan-during-swing`; `policy`: default `replan`, as
/// `--policy`); results depend only on (options, seed), not on `threads`.
#[pyfunction]
#[pyo3(signature = (
    object = None, *, scenario = None, n = 100, seed = 1, policy = "replan", noise = None,
    drag = "on", tracking = "dynamics", latency = 0.0052, prediction = "estimator",
    compensate_drag = false, edge_contacts = false, friction = 0.0, world = "lab",
    aim = "estimated", replan_during_swing = true, threads = None
))]
#[allow(clippy::too_many_arguments)]
pub fn trials<'py>(
    py: Python<'py>,
    object: Option<String>,
    scenario: Option<String>,
    n: u64,
    seed: u64,
    policy: &str,
    noise: Option<&Bound<'py, PyAny>>,
    drag: &str,
    tracking: &str,
    latency: f64,
    prediction: &str,
    compensate_drag: bool,
    edge_contacts: bool,
    friction: f64,
    world: &str,
    aim: &str,
    replan_during_swing: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let noise = match noise {
        None => "paper".to_string(),
        Some(v) => v.str()?.to_string(),
    };
    let options = TrialOptions {
        object,
        scenario,
        policy: policy.into(),
        noise,
        drag: drag.into(),
        tracking: tracking.into(),
        latency,
        prediction: prediction.into(),
        compensate_drag,
        edge_contacts,
        friction,
        world: world.into(),
        aim: aim.into(),
        replan_during_swing: if replan_during_swing { "on" } else { "off" }.into(),
        ..TrialOptions::default()
    };
    let exp = options
        .experiment(|p| std::fs::read_to_string(p))
        .map_err(value_error)?;
    let n = check_trials(n).map_err(value_error)?;
    let clock = Instant::now();
    let records: Vec<TrialRecord> = py
        .detach(|| run_trials_on(threads, &exp, seed, n, &|| {}))
        .map_err(value_error)?;
    let elapsed = clock.elapsed().as_secs_f64();
    let summary = Summary::new(&records, exp.settings.policy.name(), seed);
    let mut j = summary_json(&exp, &summary);
    // One policy: the throws "every compared policy planned" are the ones it planned.
    add_success_shares(&mut j, &records, &common_planned(&[records.as_slice()]));
    j["elapsed_s"] = elapsed.into();
    j["trials_per_s"] = (n as f64 / elapsed.max(1e-9)).into();
    j["threads"] = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |t| t.get()))
        .into();
    let out = to_py(py, &j)?;
    let mut cols = Columns::new();
    for (i, r) in records.iter().enumerate() {
        let line = serde_json::to_value(r)
            .map_err(|e| value_error(batting::BattingError::Parse(e.to_string())))?;
        leaves("", &line, i, records.len(), &mut cols);
    }
    let np = py.import("numpy")?;
    let per_trial = PyDict::new(py);
    for (k, v) in &cols {
        per_trial.set_item(k, column(py, &np, v)?)?;
    }
    out.set_item("per_trial", per_trial)?;
    Ok(out)
}
