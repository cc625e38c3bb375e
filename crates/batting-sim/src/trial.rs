//! One trial: a throw, seen, estimated, planned for, batted (or not), and classified.
//!
//! **Stages.** [`run_trial`] is a pipeline of named stages, each returning a typed record:
//! [`throw`] ([`ThrowStage`]: the release and the true flight), [`sense`] ([`SensedFrame`]s:
//! the camera's frames with the trial's noise), [`plan`] ([`PlanStage`]: the robot's own loop,
//! [`batting::robot::RobotLoop`], fed those frames), [`execute_plan`] ([`ExecuteStage`]: the
//! arm runs the plan), [`strike`] ([`StrikeStage`]: the true contact and impact) and [`fly`]
//! ([`FlyStage`]: the batted flight). The trace line is serialised from their records.
//!
//! [`run_trial`] returns a [`TrialRecord`] (the `--trace` line of `batting trials`) and, when
//! asked, the time series of [`Series`] (`batting trial`). Both serialise to JSON with the
//! field names below; every time is absolute (s from the release at `t = 0`), every position is
//! in the world frame with J₁ at the origin (m), angles in rad, velocities in m/s and rad/s.
//!
//! **JSON** (stable; more keys may be added, none renamed). An `ObjectState` is
//! `{ "position": [x, y], "angle": θ, "velocity": [vx, vy], "angular_velocity": ω }`; a
//! vector is `[x, y]`; an absent item is `null`.
//!
//! A **trace line** ([`TrialRecord`]): `index`, `seed` (the trial's own), `outcome`
//! (`missed_object`, `missed_target`, `close`, `success`, `no_plan`, `out_of_reach`), `throw`
//! (ObjectState at `t = 0`), `closest_to_j1`, `estimate` ([`EstimateRecord`]: `time`,
//! `available_at`, `frames`, `state`, `std` [6], `truth`, `position_error`, `velocity_error`),
//! `plan` ([`PlanRecord`]: `made_at`, `hit_time`, `motion_start_time`, `tau` [τ, τ₁, τ₂],
//! `theta`, `theta_dot`, `contact_point`, `contact_normal`, `bat_distance`,
//! `predicted_object`, `true_object`, `prediction_error`, `planned_velocity_after`,
//! `planned_miss`, `planned_miss_with_drag`, `energy`), `plan_attempts`, `plans_made`,
//! `no_plan_reason`, `arm` ([`ArmRecord`]: `mode`, `theta_error`, `theta_dot_error`,
//! `saturated_steps`), `contact` ([`ContactRecord`]: `time`, `point`, `line_contact`,
//! `normal`, `bat_distance`, `feature`, `time_error`, `point_error`), `impact`
//! ([`ImpactRecord`]: `theta`, `theta_dot_before`, `theta_dot_after`, `object_before`,
//! `object_after`, `impulse`, `normal_velocity` [before, after], `batting_velocity`),
//! `miss_distance`, `arrival_time`.
//!
//! **`batting trial --json`** ([`detail_json`]): `scenario`, `policy`, `noise`, `seed`,
//! `index`, `settings`, `scene` ([`Experiment::scene_json`]: target, gravity, restitution, arm
//! lengths and ranges, object geometry in its body frame, drag, reach, floor, camera), `trial`
//! (the trace line above), `series` ([`Series`], every `step` = [`SERIES_STEP`] s unless
//! said): `truth` (`{t, position, angle, velocity, angular_velocity}` from 0 to the contact,
//! or the whole flight), `frames` (`{time, seen, available_at, pixel, angle, true_pixel}`,
//! every camera frame up to the contact), `estimates` (`{time, available_at, converged,
//! state, std}` after each frame once the filter is initialised), `plans` (`{made_at, status,
//! reason, hit_time, motion_start_time, theta, theta_dot, contact_point, executed}` per
//! attempt), `arm` (`{t, theta_ref, theta_dot_ref, theta, theta_dot, torque, bat: [P₀, P₁]}`
//! from 0 to the end of the contact search), `post_impact` (like `truth`, from the contact
//! to the end of the flight); and `measured` (`plan_wall_us`, not reproducible).
//!
//! **Timing of a plan.** A plan is computed at `now`, the arrival time of the frame that
//! triggered it (its capture time plus the camera latency), from the estimate at that frame's
//! capture time; its swing may start no earlier than `now + τ_p` (the planner enforces
//! `τ ≤ t_hit − now − τ_p`, eq. (30)). Under `perfect` it is computed from the true state at
//! the frame instants from the release on (`now = k / frame_rate`), until one succeeds.

use super::contact::{bat_speed_bound, first_contact, object_speed_bound, BatFeature, Pose};
use super::lab::{Nominal, TrialWorld, TrueWorld};
use super::outcome::{classify, Happening, Outcome};
use super::sensing::observe;
use super::tracking::{execute, ArmMotion, Command, MotionKind};
use super::world::{drag_for_body, magnus_for_body, BodyDrag, Flight};
use super::{stream_rng, trial_seed, AimSetting, Policy, SimSettings, Stream};
use batting::arm::ArmParams;
use batting::camera::{Camera, Measurement};
use batting::error::BattingError;
use batting::flight::{Aerodynamics, ObjectState, QuadraticDrag};
use batting::impact::{arm_impact, ImpactModel, ImpactObject, ImpactOutcome};
use batting::math::{perp, Vec2};
use batting::motion::SwingSegment;
use batting::planner::{Plan, Problem};
use batting::robot::{
    dragged_arrival, Aim, Belief, FlightModel, Forecasting, FrameStep, LoopEstimate, LoopPlan,
    LoopPolicy, LoopSettings, NoPlanReason, Reasons, RobotLoop,
};
pub use batting::robot::{EstimateSample, PlanAttempt};
use batting::scenario::Scenario;
use batting::shapes::ObjectShape;
use nalgebra::Vector2;
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::Serialize;

/// Spacing of the time series of [`Series`] (s): 2 ms, 500 samples per second, finer than the
/// camera's frames and enough to animate a 5 m/s object smoothly (1 cm per sample).
pub const SERIES_STEP: f64 = 0.002;
/// A touch whose bodies are not approaching is skipped by this much before the search goes on
/// (s); 10 µs moves the bodies by about 0.1 mm.
const SEPARATING_TOUCH_SKIP: f64 = 1e-5;
/// At most this many non-approaching touches are skipped before the next one is taken as the
/// contact (with zero impulse).
const MAX_SKIPPED_TOUCHES: usize = 8;

/// A validated experiment: the scenario with the simulation's settings applied.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Scenario name.
    pub scenario: String,
    /// The planning problem (the scenario's, with τ_p from the settings).
    pub problem: Problem,
    /// The settings.
    pub settings: SimSettings,
    /// The world's drag law.
    pub drag: QuadraticDrag,
    /// The drag the object's body would have (reported even when drag is off).
    pub body_drag: BodyDrag,
    /// The true camera.
    pub camera: Camera,
    /// The camera the estimator assumes (its noise scaled by `settings.noise`).
    pub ekf_camera: Camera,
    /// Whether the object carries the orientation marker (every shape but the circle).
    pub track_angle: bool,
    /// Reach of the arm for the object's centre: `l₁ + l₂ + l_b` + bounding radius (m).
    pub reach: f64,
    /// The nominal values the world's draws centre on.
    pub nominal: Nominal,
    /// The aerodynamics the robot's loop believes: the nominal drag and, when the world has
    /// Magnus lift, the nominal Magnus constant.
    pub belief_aero: Aerodynamics,
}

impl Experiment {
    /// Validate `settings` against `scenario`.
    pub fn new(scenario: &Scenario, settings: SimSettings) -> Result<Experiment, BattingError> {
        settings.validate()?;
        // A noisier camera gives a filter that cannot reach the paper-noise bounds of
        // "converges enough": the bounds grow with the noise (never shrink below them).
        let mut settings = settings;
        let scale = settings.noise.max(1.0);
        let c = &mut settings.ekf.convergence;
        c.max_position_std *= scale;
        c.max_velocity_std *= scale;
        c.max_angle_std *= scale;
        c.max_angular_velocity_std *= scale;
        let mut problem = scenario.problem.clone();
        problem.settings.planning_latency = settings.planning_latency;
        problem.settings.edge_contacts = settings.edge_contacts;
        problem.settings.hit_time = None;
        let drag = settings.world.drag_for(&problem.object);
        let body_drag = drag_for_body(&problem.object);
        let camera = Camera::new(settings.camera)?;
        let ekf_camera = camera.with_noise_scale(settings.noise)?;
        let track_angle = !matches!(problem.object.shape, ObjectShape::Circle(_));
        let arm = &problem.arm;
        let reach = arm.l1 + arm.l2 + arm.lb + problem.object.shape.as_shape().bounding_radius();
        let magnus = settings
            .lab_world
            .belief_magnus(magnus_for_body(&problem.object));
        let nominal = Nominal {
            restitution: problem.restitution,
            drag: drag.coefficient,
            magnus,
            friction: settings.friction,
            mass: problem.object.mass,
            inertia: problem.object.inertia,
        };
        let belief_aero = Aerodynamics {
            drag: drag.coefficient,
            magnus,
        };
        // The loop's success probabilities know the lab's documented spreads (issue 9).
        problem.settings.uncertainty =
            settings
                .lab_world
                .prior(&problem.settings.uncertainty, drag.coefficient, magnus);
        let exp = Experiment {
            scenario: scenario.name.clone(),
            problem,
            settings,
            drag,
            body_drag,
            camera,
            ekf_camera,
            track_angle,
            reach,
            nominal,
            belief_aero,
        };
        // The robot loop checks its own settings and its estimator's.
        exp.robot_loop(&TrialWorld::new(&exp, 0)?)?;
        Ok(exp)
    }

    /// The floor of every flight: a flight ends below `min(floor, target_y)` (m).
    pub fn floor(&self) -> f64 {
        self.settings.world.floor.min(self.problem.target.y)
    }
}

/// The estimate a plan was made from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimateRecord {
    /// Capture time of the estimate's last frame (s).
    pub time: f64,
    /// When it reached the planner (s).
    pub available_at: f64,
    /// Frames the estimator had taken.
    pub frames: usize,
    /// The estimate.
    pub state: ObjectState,
    /// Standard deviations of `(x, y, v_x, v_y, θ, ω)` (m, m, m/s, m/s, rad, rad/s).
    pub std: [f64; 6],
    /// The true state at `time`.
    pub truth: ObjectState,
    /// `|estimated − true position|` (m).
    pub position_error: f64,
    /// `|estimated − true velocity|` (m/s).
    pub velocity_error: f64,
    /// The drag constant the loop believed (1/m): its EKF's estimate.
    pub drag_coefficient: f64,
    /// Its standard deviation (1/m).
    pub drag_coefficient_std: f64,
}

/// The executed plan, with what it predicted and what was true.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlanRecord {
    /// When planning started (s).
    pub made_at: f64,
    /// Planned hit time (s).
    pub hit_time: f64,
    /// When the joints start (s).
    pub motion_start_time: f64,
    /// Swing duration τ, and τ₁, τ₂ (s).
    pub tau: [f64; 3],
    /// Planned joint angles at the hit (rad).
    pub theta: [f64; 2],
    /// Planned joint velocities at the hit (rad/s).
    pub theta_dot: [f64; 2],
    /// Planned contact point (m).
    pub contact_point: Vec2,
    /// Planned contact normal, bat into object.
    pub contact_normal: Vec2,
    /// Planned contact distance from J₂ along link 2 (m).
    pub bat_distance: f64,
    /// The object's state at the hit time as the planner predicted it.
    pub predicted_object: ObjectState,
    /// The object's true state at the planned hit time.
    pub true_object: ObjectState,
    /// `|predicted − true position|` at the hit time (m).
    pub prediction_error: f64,
    /// Planned post-impact velocity of the object (m/s).
    pub planned_velocity_after: Vec2,
    /// Closest approach to the planner's target under its (drag-free) model (m).
    pub planned_miss: f64,
    /// Closest approach to the target of the planned post-impact flight flown with the world's
    /// drag law (m): what the plan would give if everything else went to plan.
    pub planned_miss_with_drag: f64,
    /// Energy of the arm at the hit under the planner's energy model (J).
    pub energy: f64,
    /// The plan's success probability as the loop believed it when it planned (issue 9).
    pub success_probability: Option<f64>,
    /// The forecast behind it (issue 9), for checking it against the outcome.
    pub forecast: Option<ForecastRecord>,
}

/// What the loop's forecast of the executed plan said, beyond its probability (issue 9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForecastRecord {
    /// Mean closest-approach point minus the target under the loop's belief (m).
    pub mean_miss: Vec2,
    /// Covariance of the closest-approach point (m²), row-major.
    pub landing_covariance: [[f64; 2]; 2],
    /// Probability that the contact falls on the bat.
    pub hit_probability: f64,
    /// Mean contact distance along link 2 (m) and its standard deviation (m).
    pub bat_distance: [f64; 2],
    /// The object's state covariance at the hit the forecast used, order
    /// `(x, y, v_x, v_y, angle, spin)` (SI units and their products), row-major.
    pub object_covariance: [[f64; 6]; 6],
    /// Each source's share of the landing variance (m²), in `batting::uncertainty::Source`
    /// order.
    pub variance_by_source: [f64; batting::uncertainty::SOURCES],
}

impl ForecastRecord {
    /// The record of forecast `f`.
    pub fn new(f: &batting::uncertainty::Forecast) -> ForecastRecord {
        let c = &f.landing_covariance;
        let o = &f.object_covariance;
        ForecastRecord {
            mean_miss: f.mean_miss,
            landing_covariance: [[c[(0, 0)], c[(0, 1)]], [c[(1, 0)], c[(1, 1)]]],
            hit_probability: f.hit_probability,
            bat_distance: [f.bat_distance, f.bat_distance_std],
            object_covariance: std::array::from_fn(|i| std::array::from_fn(|j| o[(i, j)])),
            variance_by_source: f.variance_by_source,
        }
    }
}

/// How the arm executed the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArmRecord {
    /// `dynamics`, `error_model` or `exact`.
    pub mode: &'static str,
    /// Executed minus commanded joint angles at the planned hit time (rad).
    pub theta_error: [f64; 2],
    /// Executed minus commanded joint velocities at the planned hit time (rad/s).
    pub theta_dot_error: [f64; 2],
    /// Integration steps at which a torque limit bound (`dynamics` only).
    pub saturated_steps: usize,
}

/// The true first contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactRecord {
    /// Contact time (s).
    pub time: f64,
    /// Contact point on the object (m); for a line contact the point where the resultant
    /// impulse acts (see [`line_contact_point`]).
    pub point: Vec2,
    /// A line contact (a polygon edge flush on the bat): the two ends of the touching part (m).
    pub line_contact: Option<[Vec2; 2]>,
    /// Unit normal, bat into object.
    pub normal: Vec2,
    /// Distance of the contact from J₂ along link 2 (m).
    pub bat_distance: f64,
    /// `face`, `back_face`, `tip` or `base`.
    pub feature: BatFeature,
    /// Contact time minus planned hit time (s).
    pub time_error: f64,
    /// `|contact point − planned contact point|` (m).
    pub point_error: f64,
}

/// The true impact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImpactRecord {
    /// Joint angles at the contact (rad).
    pub theta: [f64; 2],
    /// Joint velocities just before (rad/s).
    pub theta_dot_before: [f64; 2],
    /// Joint velocities just after (rad/s).
    pub theta_dot_after: [f64; 2],
    /// The object just before.
    pub object_before: ObjectState,
    /// The object just after.
    pub object_after: ObjectState,
    /// Normal impulse on the object (N·s).
    pub impulse: f64,
    /// Normal contact velocity before and after (m/s).
    pub normal_velocity: [f64; 2],
    /// Velocity of the bat's contact point just before (m/s).
    pub batting_velocity: Vec2,
}

/// The summary of one trial: the `--trace` line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialRecord {
    /// Trial index.
    pub index: u64,
    /// The trial's seed (from the master seed and the index).
    pub seed: u64,
    /// The trial's true world parameters.
    pub world: TrueWorld,
    /// The outcome.
    pub outcome: Outcome,
    /// The release state at `t = 0`.
    pub throw: ObjectState,
    /// Closest approach of the true centre to J₁ before any impact (m).
    pub closest_to_j1: f64,
    /// The estimate the executed plan came from (`paper`, `replan`).
    pub estimate: Option<EstimateRecord>,
    /// The executed plan.
    pub plan: Option<PlanRecord>,
    /// Planning attempts.
    pub plan_attempts: usize,
    /// Attempts that produced a plan.
    pub plans_made: usize,
    /// Plans adopted after the swing began (`--replan-during-swing on`), each taking over from
    /// the commanded state; 0 otherwise.
    pub replans_during_swing: usize,
    /// Why there is no plan, when there is none.
    pub no_plan_reason: Option<NoPlanReason>,
    /// The arm's execution.
    pub arm: Option<ArmRecord>,
    /// The true contact.
    pub contact: Option<ContactRecord>,
    /// The true impact.
    pub impact: Option<ImpactRecord>,
    /// Closest approach of the batted centre of mass to the target (m).
    pub miss_distance: Option<f64>,
    /// When that closest approach happens (s).
    pub arrival_time: Option<f64>,
    /// The batted centre of mass at its closest approach minus the target (m).
    pub landing_offset: Option<Vec2>,
    /// Wall-clock time of each planning attempt (µs); measured, so not reproducible, and left
    /// out of the JSON.
    #[serde(skip)]
    pub plan_wall_us: Vec<f64>,
}

/// One state of the object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StateSample {
    /// Time (s).
    pub t: f64,
    /// The state.
    #[serde(flatten)]
    pub state: ObjectState,
}

/// One camera frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameSample {
    /// Capture time (s).
    pub time: f64,
    /// Whether the object was seen (false: the frame is lost).
    pub seen: bool,
    /// Arrival at the estimator (s); absent when lost.
    pub available_at: Option<f64>,
    /// The capture time the loop was told (s): arrival minus the nominal latency, which in
    /// the lab world differs from `time` by the latency error; absent when lost.
    pub stamp: Option<f64>,
    /// Measured centre (px, u right, v down); absent when lost.
    pub pixel: Option<Vec2>,
    /// Measured angle (rad); absent when lost or not measured.
    pub angle: Option<f64>,
    /// True centre projected without noise (px).
    pub true_pixel: Vec2,
}

/// The arm at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArmSample {
    /// Time (s).
    pub t: f64,
    /// Commanded joint angles (rad).
    pub theta_ref: [f64; 2],
    /// Commanded joint velocities (rad/s).
    pub theta_dot_ref: [f64; 2],
    /// Executed joint angles (rad).
    pub theta: [f64; 2],
    /// Executed joint velocities (rad/s).
    pub theta_dot: [f64; 2],
    /// Applied torques (N·m), `dynamics` mode only.
    pub torque: Option<[f64; 2]>,
    /// Bat ends `[P₀, P₁]` at `l₂` and `l₂ + l_b` (m).
    pub bat: [Vec2; 2],
}

/// The time series of one trial, for the viewer.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Series {
    /// Sample spacing of `truth`, `arm` and `post_impact` (s).
    pub step: f64,
    /// True object before the impact (or over the whole flight without one), from `t = 0`
    /// every `step`, ending with the state at the contact when there is one.
    pub truth: Vec<StateSample>,
    /// Every camera frame up to the contact (or the end of the search), lost ones included.
    pub frames: Vec<FrameSample>,
    /// The estimate after every frame the estimator took, once initialised.
    pub estimates: Vec<EstimateSample>,
    /// Every planning attempt.
    pub plans: Vec<PlanAttempt>,
    /// Commanded and executed arm from `t = 0` to the end of the contact search, every `step`
    /// (the executed motion ignores the impact's effect on the arm, which is in `impact`).
    pub arm: Vec<ArmSample>,
    /// True object after the impact, from the contact every `step`.
    pub post_impact: Vec<StateSample>,
}

/// The first stage (throw): the release state and the true free flight before any impact.
#[derive(Debug, Clone)]
pub struct ThrowStage {
    /// The release state at `t = 0`.
    pub release: ObjectState,
    /// The true flight from the release.
    pub flight: Flight,
    /// Closest approach of the true centre to J₁ (m).
    pub closest_to_j1: f64,
}

/// One camera frame of the sense stage: what the camera measured and what was true.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensedFrame {
    /// Capture time (s).
    pub time: f64,
    /// The true state at `time`.
    pub truth: ObjectState,
    /// The measurement, `None` when the frame is lost.
    pub measurement: Option<Measurement>,
    /// The true centre projected without noise (px).
    pub true_pixel: Vec2,
}

/// What the plan stage produced: the robot loop's plan to execute and its history.
#[derive(Debug, Clone)]
pub struct PlanStage {
    /// The plan the loop settled on.
    pub executed: Option<LoopPlan>,
    /// Planning attempts.
    pub attempts: usize,
    /// Attempts that produced a plan.
    pub plans_made: usize,
    /// Why there is no plan, when there is none.
    pub no_plan_reason: Option<NoPlanReason>,
    /// Frames handed to the loop (a prefix of the sensed frames).
    pub frames_used: usize,
    /// The estimate after every frame the loop took (with `detail` only).
    pub estimates: Vec<EstimateSample>,
    /// Every planning attempt (with `detail` only).
    pub plans: Vec<PlanAttempt>,
    /// Wall-clock time of each planning attempt (µs).
    pub plan_wall_us: Vec<f64>,
}

/// What the execute stage produced: the arm's motion under the plan.
#[derive(Debug, Clone)]
pub struct ExecuteStage {
    /// The executed motion.
    pub motion: ArmMotion,
    /// End of the contact search (s).
    pub window_end: f64,
    /// Its summary for the trace.
    pub record: ArmRecord,
}

/// What the strike stage produced: the true first contact and the impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrikeStage {
    /// The contact.
    pub contact: ContactRecord,
    /// The impact.
    pub impact: ImpactRecord,
}

/// What the fly stage produced: the batted flight and its closest approach to the target.
#[derive(Debug, Clone)]
pub struct FlyStage {
    /// The flight after the impact.
    pub flight: Flight,
    /// Closest approach of the centre of mass to the target (m).
    pub miss_distance: f64,
    /// When it happens (s).
    pub arrival_time: f64,
}

impl Experiment {
    /// The robot loop's settings under this experiment for a trial in `world` (whose true
    /// aerodynamics only the oracle aim is handed).
    pub fn loop_settings(&self, world: &TrialWorld) -> LoopSettings {
        let s = &self.settings;
        let oracle_aim = Aim::Oracle { aero: world.aero };
        LoopSettings {
            policy: match s.policy {
                Policy::Paper => LoopPolicy::Paper,
                Policy::Replan | Policy::Perfect | Policy::Oracle => LoopPolicy::Replan,
            },
            prediction: s.prediction,
            max_plan_attempts: s.max_plan_attempts,
            aim: match (s.policy, s.aim) {
                (Policy::Oracle, AimSetting::DragFree) => Aim::DragFree,
                (Policy::Oracle, _) | (_, AimSetting::Oracle) => oracle_aim,
                (_, AimSetting::DragFree) => Aim::DragFree,
                (_, AimSetting::Estimated) => Aim::Estimated,
            },
            drag_compensation: s.drag_compensation,
            flight: FlightModel {
                step: s.world.step,
                floor: s.world.floor,
                horizon: s.world.horizon,
            },
            deadline: None,
            replan_during_swing: s.replan_during_swing,
            forecasting: Forecasting::EveryPlan,
            reasons: Reasons::EveryAttempt,
        }
    }

    /// The loop's settings for a real robot, which meets no simulated world: as
    /// [`Experiment::loop_settings`], with an oracle aim (which needs the world's truth) taken
    /// as the estimated one.
    pub fn robot_loop_settings(&self) -> LoopSettings {
        let mut s = self.loop_settings(&TrialWorld::nominal(self));
        if matches!(s.aim, Aim::Oracle { .. }) {
            s.aim = Aim::Estimated;
        }
        s
    }

    /// What the robot loop believes: the estimator's camera and settings, and the air.
    pub fn belief(&self) -> Belief {
        Belief {
            camera: self.ekf_camera.clone(),
            ekf: self.settings.ekf,
            aero: self.belief_aero,
            track_angle: self.track_angle,
        }
    }

    /// A fresh robot loop for a trial in `world`: on camera frames, or with perfect sensing
    /// under [`Policy::Perfect`], and under [`Policy::Oracle`] also with the world's truth.
    pub fn robot_loop(&self, world: &TrialWorld) -> Result<RobotLoop, BattingError> {
        self.robot_loop_reporting(world, Forecasting::EveryPlan, Reasons::EveryAttempt)
    }

    /// [`Experiment::robot_loop`], with its plans' success probabilities computed as
    /// `forecasting` says and its infeasible attempts' reasons as `reasons` says.
    pub fn robot_loop_reporting(
        &self,
        world: &TrialWorld,
        forecasting: Forecasting,
        reasons: Reasons,
    ) -> Result<RobotLoop, BattingError> {
        let settings = LoopSettings {
            forecasting,
            reasons,
            ..self.loop_settings(world)
        };
        match self.settings.policy {
            Policy::Perfect => {
                RobotLoop::perfect_sensing(self.problem.clone(), self.belief_aero, settings)
            }
            Policy::Oracle => RobotLoop::perfect_sensing(
                world.oracle_problem(&self.problem),
                world.aero,
                settings,
            ),
            Policy::Paper | Policy::Replan => {
                RobotLoop::new(self.problem.clone(), self.belief(), settings)
            }
        }
    }
}

/// Stage throw: trial `seed`'s release (aimed by the thrower with the nominal drag) and its
/// true flight in `world`'s air.
pub fn throw(exp: &Experiment, seed: u64, aero: Aerodynamics) -> ThrowStage {
    let s = &exp.settings;
    let g = exp.problem.gravity;
    let mut throw_rng = stream_rng(seed, Stream::Throw);
    let release = s.throws.draw(&mut throw_rng, exp.drag, g);
    let flight = Flight::simulate(
        release,
        0.0,
        aero,
        g,
        s.world.step,
        exp.floor(),
        s.world.horizon,
    );
    let closest_to_j1 = flight.closest_to_origin();
    ThrowStage {
        release,
        flight,
        closest_to_j1,
    }
}

/// Stage sense: every camera frame of the flight, seen by `world`'s true camera with trial
/// `seed`'s noise (none under perfect sensing, which has no camera). Frame `k` is captured at
/// `t_k + jitter`, reaches the loop at `t_k + latency_true` and is stamped `t_k + δ` by a loop
/// that believes the nominal latency (`δ` the latency error).
pub fn sense(exp: &Experiment, seed: u64, flight: &Flight, world: &TrialWorld) -> Vec<SensedFrame> {
    if exp.settings.policy.perfect_sensing() {
        return Vec::new();
    }
    let mut cam_rng = stream_rng(seed, Stream::Camera);
    let mut jitter_rng = stream_rng(seed, Stream::Jitter);
    let jitter_std = world.truth.camera.jitter_std;
    let delta = world.truth.camera.latency_error;
    let camera = &world.camera;
    exp.camera
        .frame_times(0.0, flight.end_time())
        .into_iter()
        .map(|time| {
            let jitter: f64 = if jitter_std > 0.0 {
                jitter_std * jitter_rng.sample::<f64, _>(StandardNormal)
            } else {
                0.0
            };
            let truth = flight.state_at(time + jitter);
            let measurement = observe(
                camera,
                time + jitter,
                &truth,
                exp.track_angle,
                exp.settings.noise,
                &mut cam_rng,
            )
            .map(|m| Measurement {
                time: time + delta,
                available_at: time + exp.camera.settings.latency + delta,
                ..m
            });
            SensedFrame {
                time,
                truth,
                measurement,
                true_pixel: camera.project(truth.position),
            }
        })
        .collect()
}

/// Stage plan: the robot loop takes the frames in order (or, under [`Policy::Perfect`], the
/// true state at every frame instant) until its plan is settled; with `detail` it goes on
/// taking frames until the end of the plan's contact window, for the time series.
pub fn plan(
    exp: &Experiment,
    world: &TrialWorld,
    flight: &Flight,
    frames: &[SensedFrame],
    detail: bool,
) -> PlanStage {
    let mut stage = PlanStage::empty();
    let (forecasting, reasons) = reporting(detail);
    let mut robot = match exp.robot_loop_reporting(world, forecasting, reasons) {
        Ok(r) => r,
        Err(e) => {
            stage.no_plan_reason = Some(NoPlanReason::Estimator(e.to_string()));
            return stage;
        }
    };
    if exp.settings.policy.perfect_sensing() {
        stage.feed_true_states(exp, flight, &mut robot, detail);
    } else {
        stage.feed_frames(exp, frames, &mut robot, detail);
    }
    stage.finish(robot);
    stage
}

/// What the robot loop reports: only the executed plan's success probability and the final
/// reason unless `detail` asks for every attempt's.
fn reporting(detail: bool) -> (Forecasting, Reasons) {
    if detail {
        (Forecasting::EveryPlan, Reasons::EveryAttempt)
    } else {
        (Forecasting::ExecutedPlan, Reasons::Final)
    }
}

impl PlanStage {
    /// Nothing planned yet.
    fn empty() -> PlanStage {
        PlanStage {
            executed: None,
            attempts: 0,
            plans_made: 0,
            no_plan_reason: None,
            frames_used: 0,
            estimates: Vec::new(),
            plans: Vec::new(),
            plan_wall_us: Vec::new(),
        }
    }

    /// Keep what one frame's step of the loop produced: its attempt's wall time always, the
    /// attempt and the estimate with `detail` only.
    fn record(&mut self, step: FrameStep, detail: bool) {
        if let Some(a) = step.attempt {
            self.plan_wall_us.push(a.wall_us);
            if detail {
                self.plans.push(a);
            }
        }
        if let (true, Some(e)) = (detail, step.estimate) {
            self.estimates.push(e);
        }
    }

    /// Perfect sensing: hand the loop the true state at every frame instant until it settles.
    fn feed_true_states(
        &mut self,
        exp: &Experiment,
        flight: &Flight,
        robot: &mut RobotLoop,
        detail: bool,
    ) {
        for now in exp.camera.frame_times(0.0, flight.end_time()) {
            if robot.settled(now) {
                break;
            }
            let step = robot.push_state(now, &flight.state_at(now));
            self.record(step, detail);
        }
    }

    /// Camera sensing: hand the loop the frames in order until it settles (without `detail`)
    /// or the plan's contact window has passed; lost frames count as used.
    fn feed_frames(
        &mut self,
        exp: &Experiment,
        frames: &[SensedFrame],
        robot: &mut RobotLoop,
        detail: bool,
    ) {
        let follow = exp.settings.follow_through;
        for f in frames {
            // Nothing after the swing's contact window matters.
            if robot
                .plan()
                .is_some_and(|p| f.time > p.plan.hit_time + follow)
            {
                break;
            }
            self.frames_used += 1;
            let Some(m) = f.measurement else { continue };
            let step = robot.push_frame(&m);
            self.record(step, detail);
            if !detail && robot.settled(m.available_at) {
                break;
            }
        }
    }

    /// Take the loop's counts, reason and plan, and mark the executed plan's attempt.
    fn finish(&mut self, robot: RobotLoop) {
        self.attempts = robot.attempts();
        self.plans_made = robot.plans_made();
        self.no_plan_reason = robot.no_plan_reason();
        self.executed = robot.into_plan();
        if let Some(e) = &self.executed {
            // The executed plan: the last adopted one, made at `made_at`.
            if let Some(a) = self
                .plans
                .iter_mut()
                .rev()
                .find(|a| a.adopted && a.made_at == e.made_at)
            {
                a.executed = true;
            }
        }
    }
}

/// The trace's record of the executed plan: what it predicted and what was true.
pub fn plan_record(
    exp: &Experiment,
    world: &TrialWorld,
    flight: &Flight,
    exec: &LoopPlan,
) -> PlanRecord {
    let plan = &exec.plan;
    let true_at_hit = flight.state_at(plan.hit_time);
    PlanRecord {
        made_at: exec.made_at,
        hit_time: plan.hit_time,
        motion_start_time: plan.motion_start_time,
        tau: [plan.timing.tau, plan.timing.tau1, plan.timing.tau2],
        theta: plan.theta,
        theta_dot: plan.theta_dot,
        contact_point: plan.contact_point,
        contact_normal: plan.contact_normal,
        bat_distance: plan.bat_distance,
        predicted_object: plan.object_at_impact,
        true_object: true_at_hit,
        prediction_error: (plan.object_at_impact.position - true_at_hit.position).norm(),
        planned_velocity_after: plan.impact.object_velocity,
        planned_miss: plan.miss_distance,
        planned_miss_with_drag: dragged_arrival(
            &exp.problem,
            plan,
            world.aero,
            &exp.loop_settings(world).flight,
        )
        .1,
        energy: plan.energy,
        success_probability: exec.success_probability,
        forecast: exec.forecast.as_ref().map(ForecastRecord::new),
    }
}

/// The trace's record of the estimate a plan came from, with the truth at its time.
pub fn estimate_record(flight: &Flight, e: &LoopEstimate) -> EstimateRecord {
    let truth = flight.state_at(e.time);
    EstimateRecord {
        time: e.time,
        available_at: e.available_at,
        frames: e.frames,
        state: e.state,
        std: e.std,
        truth,
        position_error: (e.state.position - truth.position).norm(),
        velocity_error: (e.state.velocity - truth.velocity).norm(),
        drag_coefficient: e.drag_coefficient,
        drag_coefficient_std: e.drag_coefficient_std,
    }
}

/// Stage execute: the arm runs the plan's bang-coast swing with trial `seed`'s errors.
pub fn execute_plan(exp: &Experiment, seed: u64, plan: &Plan, flight: &Flight) -> ExecuteStage {
    execute_swing(exp, seed, plan, &[plan.segment()], flight)
}

/// Stage execute for a chain of commanded swings (`swing`, the loop plan's, ending with
/// `plan`'s): the first from rest, each later one taking over during the swing.
pub fn execute_swing(
    exp: &Experiment,
    seed: u64,
    plan: &Plan,
    swing: &[SwingSegment],
    flight: &Flight,
) -> ExecuteStage {
    let s = &exp.settings;
    let arm = &exp.problem.arm;
    let (start, timing) = swing
        .first()
        .map_or((plan.motion_start_time, plan.timing), |f| {
            (f.motion_start, f.timing)
        });
    let command = Command {
        start,
        initial: arm.initial_angles,
        timing,
        takeovers: swing.get(1..).unwrap_or(&[]).to_vec(),
    };
    let window_end = (plan.hit_time + s.follow_through).min(flight.end_time());
    let mut arm_rng = stream_rng(seed, Stream::Arm);
    let motion = execute(
        arm,
        exp.problem.gravity,
        command.clone(),
        window_end.max(plan.hit_time),
        &s.tracking,
        s.noise,
        &mut arm_rng,
    );
    let (q_hit, w_hit) = motion.state_at(plan.hit_time);
    let (qr_hit, wr_hit, _) = command.reference(plan.hit_time);
    let record = ArmRecord {
        mode: match motion.kind {
            MotionKind::Exact => "exact",
            MotionKind::ErrorModel { .. } => "error_model",
            MotionKind::Sampled { .. } => "dynamics",
        },
        theta_error: sub(q_hit, qr_hit),
        theta_dot_error: sub(w_hit, wr_hit),
        saturated_steps: match &motion.kind {
            MotionKind::Sampled {
                saturated_steps, ..
            } => *saturated_steps,
            _ => 0,
        },
    };
    ExecuteStage {
        motion,
        window_end,
        record,
    }
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Stage strike: the true first contact of the executed bat with the true object, and the
/// true impact there (rigid arm; frictionless unless `friction` > 0) with the arm's actual
/// state; `None` when the bat misses the object.
pub fn strike(
    exp: &Experiment,
    world: &TrialWorld,
    flight: &Flight,
    exec: &ExecuteStage,
    plan: &Plan,
) -> Option<StrikeStage> {
    let c = find_contact(exp, world, flight, &exec.motion, exec.window_end)?;
    let at = AtContact::new(world, flight, &exec.motion, &c);
    let out = arm_impact(
        &world.arm,
        at.theta,
        at.theta_dot,
        &at.object,
        at.point,
        at.normal,
        at.restitution,
        ImpactModel::Rigid,
    );
    // The reality gap of friction (Sec. VI's future work): the planner assumed none. Should
    // friction jam the contact (the trace has no end, `None`), the frictionless impact stands.
    let change = frictional_change(world, &at)
        .unwrap_or_else(|| ImpactChange::frictionless(&out, at.theta_dot));
    Some(StrikeStage {
        contact: contact_record(&world.arm, &at, &c, plan),
        impact: impact_record(&at, &out, &change),
    })
}

/// The true bodies at the first contact, as the impact law takes them.
struct AtContact {
    /// The bat's angles: the executed joint angles with the true bat offsets (rad).
    theta: [f64; 2],
    /// The executed joint velocities (rad/s).
    theta_dot: [f64; 2],
    /// The true object just before the impact.
    before: ObjectState,
    /// The object with its true mass (kg) and inertia (kg·m²) and its state before.
    object: ImpactObject,
    /// Where the impulse acts (m): the contact point, or a line contact's resultant.
    point: Vec2,
    /// Unit normal from the bat into the object.
    normal: Vec2,
    /// The true coefficient of restitution.
    restitution: f64,
}

impl AtContact {
    /// The arm's executed state and the true object at contact `c`; a line contact (a polygon
    /// edge flush on the bat) acts as one point contact at the resultant of its two end
    /// impulses ([`line_contact_point`]).
    fn new(
        world: &TrialWorld,
        flight: &Flight,
        motion: &ArmMotion,
        c: &super::contact::Contact,
    ) -> AtContact {
        let truth = &world.truth;
        let (q, theta_dot) = motion.state_at(c.time);
        let theta = world.bat_angles(q);
        let before = flight.state_at(c.time);
        let object = ImpactObject {
            mass: truth.mass,
            inertia: truth.inertia,
            position: before.position,
            velocity: before.velocity,
            angular_velocity: before.angular_velocity,
        };
        let point = match c.flush {
            Some(ends) => line_contact_point(
                &world.arm,
                theta,
                theta_dot,
                &object,
                ends,
                c.normal,
                truth.restitution,
            ),
            None => c.point,
        };
        AtContact {
            theta,
            theta_dot,
            before,
            object,
            point,
            normal: c.normal,
            restitution: truth.restitution,
        }
    }
}

/// What an impact changes: the velocities it leaves and its normal impulse.
struct ImpactChange {
    /// The object's velocity after (m/s).
    object_velocity: Vec2,
    /// The object's angular velocity after (rad/s).
    object_angular_velocity: f64,
    /// The joint velocities after (rad/s).
    theta_dot_after: [f64; 2],
    /// The normal impulse (N·s).
    impulse: f64,
    /// The normal relative velocity after (m/s).
    normal_velocity_after: f64,
}

impl ImpactChange {
    /// The frictionless rigid-arm impact's change (the joints keep `theta_dot` where the
    /// outcome has none).
    fn frictionless(out: &ImpactOutcome, theta_dot: [f64; 2]) -> ImpactChange {
        ImpactChange {
            object_velocity: out.object_velocity,
            object_angular_velocity: out.object_angular_velocity,
            theta_dot_after: out.arm_theta_dot.unwrap_or(theta_dot),
            impulse: out.normal.impulse,
            normal_velocity_after: out.normal.normal_velocity_after,
        }
    }
}

/// The rigid-arm impact with the world's true Coulomb friction; `None` without friction or
/// when friction jams the contact.
fn frictional_change(world: &TrialWorld, at: &AtContact) -> Option<ImpactChange> {
    let friction = world.truth.friction;
    let f = (friction > 0.0)
        .then(|| {
            batting::friction::arm_impact_with_friction(
                &world.arm,
                at.theta,
                at.theta_dot,
                &at.object,
                at.point,
                at.normal,
                at.restitution,
                friction,
            )
        })
        .flatten()?;
    Some(ImpactChange {
        object_velocity: f.object_velocity,
        object_angular_velocity: f.object_angular_velocity,
        theta_dot_after: f.arm_theta_dot,
        impulse: f.impulse.normal_impulse,
        normal_velocity_after: at.normal.dot(&f.impulse.velocity_after),
    })
}

/// The trace's record of the true contact `c`, against what `plan` predicted.
fn contact_record(
    arm: &ArmParams,
    at: &AtContact,
    c: &super::contact::Contact,
    plan: &Plan,
) -> ContactRecord {
    let (_, l2_hat) = arm.link_directions(at.theta);
    ContactRecord {
        time: c.time,
        point: at.point,
        line_contact: c.flush,
        normal: c.normal,
        bat_distance: l2_hat.dot(&(at.point - arm.joint2(at.theta))),
        feature: c.feature,
        time_error: c.time - plan.hit_time,
        point_error: (at.point - plan.contact_point).norm(),
    }
}

/// The trace's record of the true impact: the states before and after (`out` the
/// frictionless impact, for the normal velocity before and the batting velocity).
fn impact_record(at: &AtContact, out: &ImpactOutcome, change: &ImpactChange) -> ImpactRecord {
    let before = at.before;
    let after = ObjectState {
        position: before.position,
        angle: before.angle,
        velocity: change.object_velocity,
        angular_velocity: change.object_angular_velocity,
    };
    ImpactRecord {
        theta: at.theta,
        theta_dot_before: at.theta_dot,
        theta_dot_after: change.theta_dot_after,
        object_before: before,
        object_after: after,
        impulse: change.impulse,
        normal_velocity: [
            out.normal.normal_velocity_before,
            change.normal_velocity_after,
        ],
        batting_velocity: out.batting_velocity,
    }
}

/// Stage fly: the batted object's true flight from the contact, and its closest approach to
/// the target.
pub fn fly(exp: &Experiment, world: &TrialWorld, strike: &StrikeStage) -> FlyStage {
    let s = &exp.settings;
    let flight = Flight::simulate(
        strike.impact.object_after,
        strike.contact.time,
        world.aero,
        exp.problem.gravity,
        s.world.step,
        exp.floor(),
        s.world.horizon,
    );
    let (arrival_time, miss_distance) = flight.closest_approach(exp.problem.target);
    FlyStage {
        flight,
        miss_distance,
        arrival_time,
    }
}

/// Run trial `index` of the experiment under master seed `master`; with `detail`, also the time
/// series. Deterministic: the result depends only on the experiment, `master` and `index`
/// (apart from [`TrialRecord::plan_wall_us`]). The stages: [`throw`], [`sense`], [`plan`],
/// [`execute_plan`], [`strike`], [`fly`].
pub fn run_trial(
    exp: &Experiment,
    master: u64,
    index: u64,
    detail: bool,
) -> (TrialRecord, Option<Series>) {
    let seed = trial_seed(master, index);
    let world = match TrialWorld::new(exp, seed) {
        Ok(w) => w,
        Err(e) => return (TrialRecord::world_failed(exp, index, seed, &e), None),
    };
    let thrown = throw(exp, seed, world.aero);
    let flight = &thrown.flight;
    let mut rec = TrialRecord::new(index, seed, &thrown, world.truth);
    let mut series = detail.then(|| Series {
        step: SERIES_STEP,
        ..Series::default()
    });
    if thrown.closest_to_j1 > exp.reach {
        rec.outcome = classify(Happening::NeverInReach);
        Series::keep_truth(&mut series, flight, flight.end_time());
        return (rec, series);
    }
    let frames = sense(exp, seed, flight, &world);
    let planned = plan(exp, &world, flight, &frames, detail);
    rec.take_plan_stage(&planned);
    if let Some(sr) = series.as_mut() {
        sr.take_plan_stage(&planned, &frames);
    }
    let Some(exec) = planned.executed else {
        rec.outcome = classify(Happening::NoPlan);
        Series::keep_truth(&mut series, flight, flight.end_time());
        return (rec, series);
    };
    let plan = &exec.plan;
    rec.take_executed_plan(exp, &world, flight, &exec);
    let executed = execute_swing(exp, seed, plan, &exec.swing, flight);
    rec.arm = Some(executed.record);
    let arm = &exp.problem.arm;
    let Some(struck) = strike(exp, &world, flight, &executed, plan) else {
        rec.outcome = classify(Happening::NoContact);
        Series::keep_truth(&mut series, flight, flight.end_time());
        if let Some(sr) = series.as_mut() {
            sr.keep_arm(arm, &executed, executed.window_end);
        }
        return (rec, series);
    };
    let flown = fly(exp, &world, &struck);
    rec.take_batted(exp, &struck, &flown);
    let tc = struck.contact.time;
    Series::keep_truth(&mut series, flight, tc);
    if let Some(sr) = series.as_mut() {
        sr.post_impact = sample_flight(&flown.flight, tc, flown.flight.end_time());
        sr.keep_arm(arm, &executed, tc);
    }
    (rec, series)
}

impl Series {
    /// The true flight before the impact, from the release to `to` (s), when there is a
    /// series.
    fn keep_truth(series: &mut Option<Series>, flight: &Flight, to: f64) {
        if let Some(sr) = series.as_mut() {
            sr.truth = sample_flight(flight, 0.0, to);
        }
    }

    /// The frames handed to the loop and, from its detail, the estimates and attempts.
    fn take_plan_stage(&mut self, planned: &PlanStage, frames: &[SensedFrame]) {
        self.frames = frames[..planned.frames_used]
            .iter()
            .map(FrameSample::from)
            .collect();
        self.estimates = planned.estimates.clone();
        self.plans = planned.plans.clone();
    }

    /// The executed arm to the end of the contact search, and only the frames and estimates up
    /// to `to` (s).
    fn keep_arm(&mut self, arm: &ArmParams, executed: &ExecuteStage, to: f64) {
        self.arm = sample_arm(arm, &executed.motion, executed.window_end);
        self.frames.retain(|f| f.time <= to);
        self.estimates.retain(|e| e.time <= to);
    }
}

impl TrialRecord {
    /// The record of a trial that has only been thrown.
    fn new(index: u64, seed: u64, thrown: &ThrowStage, world: TrueWorld) -> TrialRecord {
        TrialRecord {
            index,
            seed,
            world,
            outcome: Outcome::NoPlan,
            throw: thrown.release,
            closest_to_j1: thrown.closest_to_j1,
            estimate: None,
            plan: None,
            plan_attempts: 0,
            plans_made: 0,
            replans_during_swing: 0,
            no_plan_reason: None,
            arm: None,
            contact: None,
            impact: None,
            miss_distance: None,
            arrival_time: None,
            landing_offset: None,
            plan_wall_us: Vec::new(),
        }
    }
}

impl TrialRecord {
    /// The record of a throw whose world could not be built (only a camera calibration drawn
    /// far outside its spread can fail): thrown in the drawn air, with no plan and the reason.
    fn world_failed(exp: &Experiment, index: u64, seed: u64, e: &BattingError) -> TrialRecord {
        let truth = exp.settings.lab_world.draw(seed, &exp.nominal);
        let aero = Aerodynamics {
            drag: truth.drag_coefficient,
            magnus: truth.magnus_coefficient,
        };
        let mut rec = TrialRecord::new(index, seed, &throw(exp, seed, aero), truth);
        rec.no_plan_reason = Some(NoPlanReason::World(e.to_string()));
        rec
    }

    /// The plan stage's counts, reason and wall times.
    fn take_plan_stage(&mut self, planned: &PlanStage) {
        self.plan_attempts = planned.attempts;
        self.plans_made = planned.plans_made;
        self.no_plan_reason = planned.no_plan_reason.clone();
        self.plan_wall_us = planned.plan_wall_us.clone();
    }

    /// The executed plan, the estimate it came from (with the truth) and its replans.
    fn take_executed_plan(
        &mut self,
        exp: &Experiment,
        world: &TrialWorld,
        flight: &Flight,
        exec: &LoopPlan,
    ) {
        self.estimate = exec.estimate.as_ref().map(|e| estimate_record(flight, e));
        self.plan = Some(plan_record(exp, world, flight, exec));
        self.replans_during_swing = exec.replans_during_swing;
    }

    /// The contact, the impact and the batted flight's closest approach, classified.
    fn take_batted(&mut self, exp: &Experiment, struck: &StrikeStage, flown: &FlyStage) {
        self.contact = Some(struck.contact);
        self.impact = Some(struck.impact);
        self.miss_distance = Some(flown.miss_distance);
        self.arrival_time = Some(flown.arrival_time);
        self.landing_offset =
            Some(flown.flight.state_at(flown.arrival_time).position - exp.problem.target);
        self.outcome = classify(Happening::Batted(flown.miss_distance));
    }
}

impl From<&SensedFrame> for FrameSample {
    fn from(f: &SensedFrame) -> FrameSample {
        let m = f.measurement;
        FrameSample {
            time: f.time,
            seen: m.is_some(),
            available_at: m.map(|m| m.available_at),
            stamp: m.map(|m| m.time),
            pixel: m.map(|m| m.pixel),
            angle: m.and_then(|m| m.angle),
            true_pixel: f.true_pixel,
        }
    }
}

/// Where the resultant impulse of a frictionless **line contact** acts: the edge's touching part
/// from `ends[0]` to `ends[1]` meets the bat with one normal `n`. It is resolved as two
/// simultaneous point contacts at the ends with Newton's restitution at each (exact for
/// frictionless contact, NOTES §2 item 20): impulses `λ ≥ 0` with `W λ = −(1 + e) v⁻`, where
/// `W_ij = n̂ᵀ(𝟙/m + r_i⊥r_j⊥ᵀ/σ)n̂ + (J(p_i)ᵀn̂)ᵀ M⁻¹ J(p_j)ᵀn̂` couples the two points through
/// the object and the rigid arm; if one λ would be negative only the other end acts (the
/// linear complementarity solution). All impulses share the normal, so their effect is one
/// impulse `λ₁ + λ₂` at `(λ₁p₁ + λ₂p₂)/(λ₁ + λ₂)`, which is returned; there a single-point
/// impact gives the same impulse (the normal velocity is affine along the edge).
pub fn line_contact_point(
    arm: &ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    object: &ImpactObject,
    ends: [Vec2; 2],
    n: Vec2,
    restitution: f64,
) -> Vec2 {
    let m_inv = arm
        .mass_matrix(theta[1])
        .try_inverse()
        .unwrap_or_else(nalgebra::Matrix2::zeros);
    let w = Vector2::new(theta_dot[0], theta_dot[1]);
    let j: Vec<Vector2<f64>> = ends
        .iter()
        .map(|p| arm.contact_jacobian(theta, *p).transpose() * n)
        .collect();
    let r: Vec<f64> = ends
        .iter()
        .map(|p| batting::math::cross(*p - object.position, n))
        .collect();
    let v: Vec<f64> = (0..2)
        .map(|i| n.dot(&object.point_velocity(ends[i])) - j[i].dot(&w))
        .collect();
    let mut wm = nalgebra::Matrix2::zeros();
    for a in 0..2 {
        for b in 0..2 {
            wm[(a, b)] =
                1.0 / object.mass + r[a] * r[b] / object.inertia + j[a].dot(&(m_inv * j[b]));
        }
    }
    let rhs = Vector2::new(-(1.0 + restitution) * v[0], -(1.0 + restitution) * v[1]);
    let both = wm.try_inverse().map(|inv| inv * rhs);
    let lambda = match both {
        Some(l) if l.x >= 0.0 && l.y >= 0.0 && l.x + l.y > 0.0 => [l.x, l.y],
        _ => {
            // One end only: the one whose lone impulse leaves the other end not approaching.
            let single = |i: usize| -> Option<f64> {
                let li = rhs[i] / wm[(i, i)];
                let k = 1 - i;
                (li > 0.0 && v[k] + wm[(k, i)] * li >= -restitution * v[k]).then_some(li)
            };
            match (single(0), single(1)) {
                (Some(a), _) => [a, 0.0],
                (None, Some(b)) => [0.0, b],
                (None, None) => {
                    if v[0] <= v[1] {
                        [1.0, 0.0]
                    } else {
                        [0.0, 1.0]
                    }
                }
            }
        }
    };
    (ends[0] * lambda[0] + ends[1] * lambda[1]) / (lambda[0] + lambda[1])
}

/// The first approaching contact of the bat and the object in `[0, window_end]`.
fn find_contact(
    exp: &Experiment,
    world: &TrialWorld,
    flight: &Flight,
    motion: &ArmMotion,
    window_end: f64,
) -> Option<super::contact::Contact> {
    let problem = &exp.problem;
    let arm = &world.arm;
    let shape = &problem.object.shape;
    let h = world.bat_half_thickness;
    let last = ((window_end - flight.start_time) / flight.step)
        .ceil()
        .max(0.0) as usize
        + 1;
    let (max_speed, max_spin) = flight
        .states
        .iter()
        .take(last + 1)
        .fold((0.0f64, 0.0f64), |(v, w), st| {
            (v.max(st.velocity.norm()), w.max(st.angular_velocity.abs()))
        });
    // Between samples the speed grows by at most g·step (and drag only slows).
    let object_bound = object_speed_bound(
        max_speed + problem.gravity * flight.step,
        max_spin,
        shape.as_shape(),
    );
    let bound = object_bound + bat_speed_bound(arm, motion.max_joint_speed(), h);
    let pose_at = |t: f64| {
        let o = flight.state_at(t);
        Pose {
            theta: world.bat_angles(motion.state_at(t).0),
            object_position: o.position,
            object_angle: o.angle,
        }
    };
    let mut from = 0.0;
    let mut last_contact = None;
    for _ in 0..=MAX_SKIPPED_TOUCHES {
        let c = first_contact(arm, shape, pose_at, from, window_end, bound, h)?;
        let (q, w) = motion.state_at(c.time);
        let q = world.bat_angles(q);
        let o = flight.state_at(c.time);
        let v_object = o.velocity + perp(c.point - o.position) * o.angular_velocity;
        let v_bat = arm.contact_jacobian(q, c.point) * Vector2::new(w[0], w[1]);
        if c.normal.dot(&(v_object - v_bat)) < 0.0 {
            return Some(c);
        }
        last_contact = Some(c);
        from = c.time + SEPARATING_TOUCH_SKIP;
        if from > window_end {
            break;
        }
    }
    last_contact
}

fn sample_flight(flight: &Flight, from: f64, to: f64) -> Vec<StateSample> {
    let n = ((to - from) / SERIES_STEP).floor().max(0.0) as usize;
    let mut out: Vec<StateSample> = (0..=n)
        .map(|k| {
            let t = from + k as f64 * SERIES_STEP;
            StateSample {
                t,
                state: flight.state_at(t),
            }
        })
        .collect();
    if out.last().map(|s| s.t < to).unwrap_or(true) {
        out.push(StateSample {
            t: to,
            state: flight.state_at(to),
        });
    }
    out
}

fn sample_arm(arm: &ArmParams, motion: &ArmMotion, to: f64) -> Vec<ArmSample> {
    let n = (to / SERIES_STEP).floor().max(0.0) as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * SERIES_STEP;
            let (qr, wr, _) = motion.command.reference(t);
            let (q, w) = motion.state_at(t);
            let torque = match &motion.kind {
                MotionKind::Sampled { step, torque, .. } if t >= motion.command.start => {
                    let i = (((t - motion.command.start) / step).round() as usize)
                        .min(torque.len().saturating_sub(1));
                    torque.get(i).copied()
                }
                _ => None,
            };
            let (b0, b1) = arm.bat_segment(q);
            ArmSample {
                t,
                theta_ref: qr,
                theta_dot_ref: wr,
                theta: q,
                theta_dot: w,
                torque,
                bat: [b0, b1],
            }
        })
        .collect()
}

impl Experiment {
    /// The fixed scene, for a viewer: target, gravity, restitution, the arm's geometry, the
    /// object's geometry and mass properties, the drag, the camera.
    ///
    /// `object.geometry` is `{ "kind": "circle", "radius": r }`, `{ "kind": "ellipse",
    /// "semi_axes": [A, B] }` or `{ "kind": "polygon", "vertices": [[x, y], ...], "hull":
    /// [[x, y], ...] }` in the body frame (origin at the centre of mass, m).
    pub fn scene_json(&self) -> serde_json::Value {
        use serde_json::json;
        let p = &self.problem;
        let a = &p.arm;
        let geometry = match &p.object.shape {
            ObjectShape::Circle(c) => json!({ "kind": "circle", "radius": c.radius }),
            ObjectShape::Ellipse(e) => json!({ "kind": "ellipse", "semi_axes": e.semi_axes }),
            ObjectShape::Polygon(poly) => json!({
                "kind": "polygon",
                "vertices": poly.vertices.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
                "hull": poly.hull.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
            }),
        };
        json!({
            "scenario": self.scenario,
            "target": [p.target.x, p.target.y],
            "gravity": p.gravity,
            "restitution": p.restitution,
            "arm": {
                "l1": a.l1, "l2": a.l2, "lb": a.lb,
                "initial_angles": a.initial_angles,
                "theta1_range": a.theta1_range, "theta2_range": a.theta2_range,
                "face": a.face().sign(),
                "bat_half_thickness": self.settings.contact.bat_half_thickness,
            },
            "object": {
                "geometry": geometry,
                "mass": p.object.mass,
                "inertia": p.object.inertia,
                "orientation_marker": self.track_angle,
            },
            "drag": {
                "k": self.drag.coefficient,
                "body": self.body_drag,
            },
            "reach": self.reach,
            "floor": self.settings.world.floor.min(p.target.y),
            "camera": self.camera.settings,
        })
    }
}

/// `batting trial --json`: trial `index` under master seed `master` in full detail.
///
/// Keys: `scenario`, `policy`, `noise`, `seed` (master), `index`, `settings` (every
/// [`SimSettings`] field), `scene` ([`Experiment::scene_json`]), `trial` (the
/// [`TrialRecord`], the same as its `--trace` line), `series` ([`Series`]), and `measured`
/// (`plan_wall_us`: the wall-clock time of each planning attempt, not reproducible).
pub fn detail_json(exp: &Experiment, master: u64, index: u64) -> serde_json::Value {
    let (rec, series) = run_trial(exp, master, index, true);
    serde_json::json!({
        "scenario": exp.scenario,
        "policy": exp.settings.policy.name(),
        "noise": exp.settings.noise,
        "seed": master,
        "index": index,
        "settings": exp.settings,
        "scene": exp.scene_json(),
        "trial": rec,
        "series": series,
        "measured": { "plan_wall_us": rec.plan_wall_us },
    })
}
