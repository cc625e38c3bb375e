//! The options of `batting trials` and `batting trial` as a user writes them (words and
//! numbers, from the command line or Python's `batting.trials`), turned into an
//! [`Experiment`], and the summary JSON of a run. One parser for every front end, so their
//! messages and meanings agree.

use crate::compare::success_over;
use crate::lab::LabWorld;
use crate::montecarlo::Summary;
use crate::tracking::TrackingMode;
use crate::trial::{Experiment, TrialRecord};
use crate::world::DragSetting;
use crate::{AimSetting, Policy, Prediction, SimSettings};
use batting::impact::ImpactModel;
use batting::planner::PlannerSettings;
use batting::scenario::Scenario;
use batting::uncertainty::{Objective, ObjectiveKind};
use batting::BattingError;
use serde_json::{json, Value};

/// The options shared by `trials` and `trial`; defaults are the command line's.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOptions {
    /// A built-in scenario name for the object (wins over `scenario`).
    pub object: Option<String>,
    /// A scenario: built-in name or `.toml` / `.json` path. Neither: `pingpong`.
    pub scenario: Option<String>,
    /// `paper`, `replan`, `perfect` or `oracle`.
    pub policy: String,
    /// `paper`, `none` or a non-negative factor.
    pub noise: String,
    /// `on` or `off`.
    pub drag: String,
    /// `dynamics` or `error-model`.
    pub tracking: String,
    /// Planning latency τ_p (s).
    pub latency: f64,
    /// `estimator` or `ballistic`.
    pub prediction: String,
    /// An alias of `aim = "estimated"`.
    pub compensate_drag: bool,
    /// Also plan contacts inside polygon edges.
    pub edge_contacts: bool,
    /// Coulomb friction coefficient of the true impact when the world's friction is off.
    pub friction: f64,
    /// `lab`, `ideal` or a comma-separated list of components ([`LabWorld::parse`]).
    pub world: String,
    /// `drag-free`, `estimated` or `oracle` ([`AimSetting::parse`]).
    pub aim: String,
    /// `on` or `off`: replanning after the swing has begun (`replan` and its bounds).
    pub replan_during_swing: String,
    /// The planner's objective in the loop: `energy`, `probability` or `energy_within`
    /// ([`ObjectiveKind::parse`]).
    pub objective: String,
    /// `min_probability` of `energy_within` (default 0.5); only with that objective.
    pub min_probability: Option<f64>,
    /// What the robot's planner assumes, over the scenario's `[planner]` keys.
    pub planner: PlannerOptions,
}

/// Overrides of the scenario's `[planner]` keys for the robot's planner (`batting trials
/// --impact-model`, `--planner-friction`, `--flight`); `None` keeps the scenario's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlannerOptions {
    /// `[planner] impact_model`: `rigid`, `paper` or `frictional`.
    pub impact_model: Option<String>,
    /// `[planner] friction` (unitless): the μ the robot believes of its bat. With
    /// `impact_model = "frictional"` and no friction given anywhere, the bat's nominal
    /// [`NOMINAL_BAT_FRICTION`].
    pub friction: Option<f64>,
    /// `[planner] flight`: `ballistic`, `drag` or `drag_magnus` (flown with the loop's own
    /// drag estimate and believed Magnus constant, [`batting::robot::RobotLoop`]).
    pub flight: Option<String>,
}

/// The μ the robot believes of its rubber-faced bat when told to plan with friction but not
/// how much: the middle of the lab world's default range `U(0.25, 0.45)` (`lab` module doc),
/// a nominal value, never a trial's true μ.
pub const NOMINAL_BAT_FRICTION: f64 = 0.35;

impl PlannerOptions {
    /// Apply the overrides to the robot's planner settings and validate them.
    pub fn apply(&self, settings: &mut PlannerSettings) -> Result<(), BattingError> {
        let parse = |key: &str, v: &str, expected: &str| {
            BattingError::field(key, format!("must be {expected}, got `{v}`"))
        };
        if let Some(m) = &self.impact_model {
            settings.impact_model = serde_json::from_value(json!(m.replace('-', "_")))
                .map_err(|_| parse("impact_model", m, "rigid, paper or frictional"))?;
        }
        if let Some(f) = &self.flight {
            settings.flight = serde_json::from_value(json!(f.replace('-', "_")))
                .map_err(|_| parse("flight", f, "ballistic, drag or drag_magnus"))?;
        }
        match self.friction {
            Some(mu) => settings.friction = mu,
            None if settings.impact_model == ImpactModel::Frictional
                && settings.friction == 0.0 =>
            {
                settings.friction = NOMINAL_BAT_FRICTION
            }
            None => {}
        }
        settings.validate()
    }
}

impl Default for TrialOptions {
    fn default() -> Self {
        TrialOptions {
            object: None,
            scenario: None,
            policy: Policy::DEFAULT_NAME.into(),
            noise: "paper".into(),
            drag: "on".into(),
            tracking: "dynamics".into(),
            latency: 0.0052,
            prediction: "estimator".into(),
            compensate_drag: false,
            edge_contacts: false,
            friction: 0.0,
            world: "lab".into(),
            aim: "estimated".into(),
            replan_during_swing: "on".into(),
            objective: "energy".into(),
            min_probability: None,
            planner: PlannerOptions::default(),
        }
    }
}

/// `paper` (1), `none` (0) or a finite non-negative factor.
pub fn parse_noise(s: &str) -> Result<f64, BattingError> {
    let v = match s {
        "paper" => 1.0,
        "none" => 0.0,
        other => other.parse::<f64>().map_err(|_| {
            BattingError::field(
                "noise",
                format!("must be paper, none or a non-negative factor, got `{other}`"),
            )
        })?,
    };
    if !(v.is_finite() && v >= 0.0) {
        return Err(BattingError::field(
            "noise",
            format!("must be a finite non-negative factor, got `{s}`"),
        ));
    }
    Ok(v)
}

/// `on` (drag from the object's body) or `off`.
pub fn parse_drag(s: &str) -> Result<DragSetting, BattingError> {
    match s {
        "on" => Ok(DragSetting::FromBody),
        "off" => Ok(DragSetting::Off),
        other => Err(BattingError::field(
            "drag",
            format!("must be on or off, got `{other}`"),
        )),
    }
}

fn parse_tracking(s: &str) -> Result<TrackingMode, BattingError> {
    match s {
        "dynamics" => Ok(TrackingMode::Dynamics),
        "error-model" | "error_model" => Ok(TrackingMode::ErrorModel),
        other => Err(BattingError::field(
            "tracking",
            format!("must be dynamics or error-model, got `{other}`"),
        )),
    }
}

/// `on` or `off` for option `field`.
fn parse_on_off(field: &str, s: &str) -> Result<bool, BattingError> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        other => Err(BattingError::field(
            field,
            format!("must be on or off, got `{other}`"),
        )),
    }
}

fn parse_prediction(s: &str) -> Result<Prediction, BattingError> {
    match s {
        "estimator" => Ok(Prediction::Estimator),
        "ballistic" => Ok(Prediction::Ballistic),
        other => Err(BattingError::field(
            "prediction",
            format!("must be estimator or ballistic, got `{other}`"),
        )),
    }
}

impl TrialOptions {
    /// The scenario: `object`, else `scenario` (a file's text from `read`, see
    /// [`Scenario::load`]), else `pingpong`.
    pub fn scenario(
        &self,
        read: impl Fn(&std::path::Path) -> std::io::Result<String>,
    ) -> Result<Scenario, BattingError> {
        match (&self.object, &self.scenario) {
            (Some(name), _) => Scenario::builtin(name),
            (None, Some(path)) => Scenario::load(path, read),
            (None, None) => Scenario::builtin("pingpong"),
        }
    }

    /// The simulation's settings (everything not named here at its default).
    pub fn settings(&self) -> Result<SimSettings, BattingError> {
        let aim = AimSetting::parse(&self.aim)?;
        if self.compensate_drag && aim != AimSetting::Estimated {
            return Err(BattingError::field(
                "aim",
                format!("--compensate-drag is --aim estimated, not {}", aim.name()),
            ));
        }
        let mut s = SimSettings {
            policy: Policy::parse(self.policy.trim())?,
            noise: parse_noise(&self.noise)?,
            planning_latency: self.latency,
            edge_contacts: self.edge_contacts,
            friction: self.friction,
            lab_world: LabWorld::parse(&self.world)?,
            aim,
            replan_during_swing: parse_on_off("replan_during_swing", &self.replan_during_swing)?,
            ..SimSettings::default()
        };
        s.world.drag = parse_drag(&self.drag)?;
        s.tracking.mode = parse_tracking(&self.tracking)?;
        s.prediction = parse_prediction(&self.prediction)?;
        Ok(s)
    }

    /// The validated experiment.
    pub fn experiment(
        &self,
        read: impl Fn(&std::path::Path) -> std::io::Result<String>,
    ) -> Result<Experiment, BattingError> {
        let mut scenario = self.scenario(read)?;
        self.planner.apply(&mut scenario.problem.settings)?;
        let mut settings = self.settings()?;
        // The scenario's `[world]` section sets the lab world's spreads.
        if let Some(w) = &scenario.spec.world {
            settings.lab_world.spreads = serde_json::from_value(w.clone())
                .map_err(|e| BattingError::Parse(format!("scenario [world]: {e}")))?;
        }
        let mut exp = Experiment::new(&scenario, settings)?;
        exp.problem.settings.objective = self.objective()?;
        Ok(exp)
    }

    /// The objective of `objective` and `min_probability`.
    pub fn objective(&self) -> Result<Objective, BattingError> {
        let kind = ObjectiveKind::parse(self.objective.trim())?;
        Objective::new(kind, self.min_probability, "min_probability")
    }
}

/// Largest number of trials one run takes.
pub const MAX_TRIALS: u64 = 10_000_000;

/// Check a trial count: 1 to [`MAX_TRIALS`].
pub fn check_trials(n: u64) -> Result<u64, BattingError> {
    if n == 0 || n > MAX_TRIALS {
        return Err(BattingError::field(
            "n",
            format!("must be in 1..={MAX_TRIALS}, got {n}"),
        ));
    }
    Ok(n)
}

/// The JSON of `batting trials --json` but for its measured keys (`elapsed_s`,
/// `trials_per_s`, `threads`): the summary's keys and the experiment's settings.
pub fn summary_json(exp: &Experiment, summary: &Summary) -> Value {
    let mut j = summary.to_json();
    j["scenario"] = json!(exp.scenario);
    j["noise"] = json!(exp.settings.noise);
    j["drag_k"] = json!(exp.drag.coefficient);
    j["tracking"] = json!(exp.settings.tracking.mode.name());
    let planner = &exp.problem.settings;
    j["planner"] = json!({
        "impact_model": planner.impact_model.name(),
        "friction": planner.friction,
        "flight": planner.flight.name(),
    });
    j["planning_latency_s"] = json!(exp.settings.planning_latency);
    j["drag_compensation"] = json!(if exp.settings.aim == AimSetting::DragFree {
        0
    } else {
        exp.settings.drag_compensation
    });
    j["world"] = json!(exp.settings.lab_world.names());
    j["aim"] = json!(exp.settings.aim.name());
    j["replan_during_swing"] = json!(exp.settings.replan_during_swing);
    j["objective"] = json!(exp.problem.settings.objective.kind().name());
    if let Objective::EnergyWithin { min_probability } = exp.problem.settings.objective {
        j["min_probability"] = json!(min_probability);
    }
    j
}

/// Add to a run's summary JSON the success shares over all its throws (`success_over_all`) and
/// over the throws every compared policy planned (`success_over_common_planned`; `common[i]`
/// marks throw `i`), each with its Wilson 95 % interval.
pub fn add_success_shares(j: &mut Value, records: &[TrialRecord], common: &[bool]) {
    let (k, _, share, ci) = success_over(records, &|_| true);
    j["success_over_all"] = json!({"count": k, "share": share, "wilson95": ci});
    let (k, m, share, ci) = success_over(records, &|i| common.get(i).copied().unwrap_or(false));
    j["success_over_common_planned"] =
        json!({"count": k, "throws": m, "share": share, "wilson95": ci});
}
