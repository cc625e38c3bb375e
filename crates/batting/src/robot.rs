//! What the robot runs between its camera and its arm (Algorithm 1 in the loop, Sec. V):
//! frames in, estimates and plans out.
//!
//! A [`RobotLoop`] holds the robot's **belief**: the planning problem with its nominal arm,
//! object and restitution ([`Problem`]), the camera it believes it has and its estimator's
//! settings, and the drag law it believes the object flies with ([`Belief`]). It knows nothing
//! else about the world. A streaming user
//! 1. pushes each frame's measurement as it arrives ([`RobotLoop::push_frame`]; its
//!    `available_at` is the loop's clock `now`), and the arm's measured state when it has one
//!    ([`RobotLoop::push_arm_state`]);
//! 2. polls the plan to execute ([`RobotLoop::plan`]) and whether it may still change
//!    ([`RobotLoop::settled`]).
//!
//! Each frame the EKF takes the measurement; once it has converged (Algorithm 1 line 3) the
//! loop plans from its estimate ([`plan_from_prediction`]), charging the planning latency τ_p
//! (the swing may start no earlier than `now + τ_p`, eq. (30)). The policy ([`LoopPolicy`])
//! decides when to plan again and which plan to execute. The simulated experiment (crate
//! `batting-sim`) drives the same type with simulated frames, and `batting serve` with JSON
//! lines, so the two give the same plan from the same frames by construction.
//!
//! **Perfect sensing** (a labelled upper bound, never a robot's mode): [`RobotLoop::push_state`]
//! hands the loop an object state instead of a frame; the loop then plans from that state
//! exactly as it would from a converged estimate, and learns the drag from the states it has
//! seen as the EKF learns it from frames (exactly, here).

use crate::camera::{Camera, Measurement};
use crate::error::{non_negative, BattingError};
use crate::estimate::{Ekf, EkfSettings, PROPAGATION_STEP};
use crate::flight::{Aerodynamics, ObjectState};
use crate::math::Vec2;
use crate::motion::{chain_state_at, ArmStart, SwingSegment};
use crate::planner::warm::Outcome;
use crate::planner::{HitTime, Infeasibility, Plan, PlanOutcome, Planner, Problem, StageCounts};
use crate::trajectory::Flight;
use crate::uncertainty::{plan_with_objective, Objective, Uncertainty};
use serde::Serialize;
use std::time::Instant;

/// A plan whose post-impact flight under the believed drag passes this close to the target (m)
/// counts as compensated: a tenth of Table II's success radius.
pub const COMPENSATED_MISS: f64 = 0.01;
/// Drag compensation stops once the dragged flight passes this close to the target (m): a
/// tenth of a millimetre, far below every other error of the loop.
const COMPENSATION_DONE: f64 = 1e-4;
/// At most this many drag-compensation iterations may be asked for.
pub const MAX_DRAG_COMPENSATION: usize = 20;
/// The arm counts as at rest when both joint speeds are below this (rad/s): encoder noise of a
/// held joint is far below it, a swing far above it.
pub const ARM_REST_SPEED: f64 = 1e-3;

/// When the loop plans and which plan it executes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopPolicy {
    /// The paper's: plan once, as soon as the estimate has converged (retrying at each new frame
    /// while no plan is found), then execute that plan.
    Paper,
    /// The paper's future work (Sec. VI): plan again from every new estimate until the latest
    /// plan's swing starts (a new plan must be ready, τ_p after its frame, before the current
    /// plan's swing begins), and execute the latest plan.
    Replan,
}

/// How the planner learns the object's state at a hit time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Prediction {
    /// The estimator's drag-aware prediction at each scanned hit time (Algorithm 1 line 6).
    /// Default.
    Estimator,
    /// The planner's own drag-free extrapolation of the current estimate.
    Ballistic,
}

/// What the aim's drag compensation flies the planned post-impact flight with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Aim {
    /// The paper's planner: a drag-free flight to the target, no compensation.
    DragFree,
    /// The loop's own estimates: the EKF's drag (and the believed Magnus constant) at the plan,
    /// the believed drag under perfect sensing. Default.
    Estimated,
    /// Given aerodynamics, not the loop's: the simulation hands the world's true ones here, as
    /// a labelled upper bound (`--aim oracle`); a robot never has them.
    Oracle {
        /// The aerodynamics handed in.
        aero: Aerodynamics,
    },
}

/// How the loop flies a planned post-impact flight to judge its aim (drag compensation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlightModel {
    /// RK4 step (s). Default 1 ms.
    pub step: f64,
    /// A flight ends below this height (m, relative to J₁; the target's height if lower).
    /// Default −1 m.
    pub floor: f64,
    /// Longest flight followed (s). Default 3 s.
    pub horizon: f64,
}

impl Default for FlightModel {
    fn default() -> Self {
        FlightModel {
            step: 1e-3,
            floor: -1.0,
            horizon: 3.0,
        }
    }
}

/// The loop's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopSettings {
    /// When to plan and which plan to execute. Default [`LoopPolicy::Paper`].
    pub policy: LoopPolicy,
    /// Where the planner's object state at a hit time comes from. Default
    /// [`Prediction::Estimator`].
    pub prediction: Prediction,
    /// Most planning attempts (bounds `replan` and the retries of `paper`). Default 150.
    pub max_plan_attempts: usize,
    /// What the aim flies with. Default [`Aim::Estimated`].
    pub aim: Aim,
    /// Drag-compensation iterations of the aim ([`compensate_drag`]) unless the aim is
    /// [`Aim::DragFree`]. Default 3.
    pub drag_compensation: usize,
    /// How the loop flies a planned post-impact flight.
    pub flight: FlightModel,
    /// Wall-clock budget of one planning attempt (s): a plan found later is late, reported
    /// and not adopted (the previous plan stands). `None` (default): no deadline, as in the
    /// simulation, which charges the planning latency τ_p instead. `batting serve` sets it
    /// to the frame interval: a plan must be ready by the next frame.
    pub deadline: Option<f64>,
    /// Under [`LoopPolicy::Replan`]: keep planning after the swing has begun, each plan from
    /// the commanded state at the time it takes effect (`now + τ_p`), until that time reaches
    /// the current hit time (issue 10 item 3). A new plan is adopted only when the planner
    /// found it feasible from that state. Default true (+8.7 points of success on both
    /// ping-pong and hexagon lab-world throws, README "Replanning during the swing"); false:
    /// replanning stops at the swing's start.
    pub replan_during_swing: bool,
    /// When plans' success probabilities are computed. Default [`Forecasting::EveryPlan`].
    pub forecasting: Forecasting,
    /// When an infeasible attempt's reason is worked out. Default [`Reasons::EveryAttempt`].
    pub reasons: Reasons,
}

/// When the loop works out why an attempt found no plan. The scan over hit times does not plan
/// the hit times the planner's bounds prove infeasible ([`scan_prediction`]); the reason's
/// "most removed by" names the constraint that removed the most candidates over all hit times
/// in reach, so a reason needs their planning after all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reasons {
    /// At every infeasible attempt: each [`PlanAttempt`] carries its reason. Default.
    EveryAttempt,
    /// Only for the loop's final [`RobotLoop::no_plan_reason`], from the inputs of the attempt
    /// it comes from (the same reason as under [`Reasons::EveryAttempt`]); an attempt whose
    /// scan found no plan carries no reason. For a simulation that reports only the final
    /// reason.
    Final,
}

/// When the loop computes a plan's success probability (issue 9's forecast: a linearised
/// propagation through the post-impact flight, several times the cost of the plan itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Forecasting {
    /// For every plan as it is made: each [`PlanAttempt`] and the current [`LoopPlan`] carry
    /// it (`batting serve`, a single trial's detail). Default.
    EveryPlan,
    /// Only for the plan taken out of the loop ([`RobotLoop::into_plan`]), from the inputs the
    /// loop held when that plan was made (the EKF's covariance predicted to its hit time, the
    /// believed drag, the arm's initial angles): the same number as under
    /// [`Forecasting::EveryPlan`], computed once per throw instead of once per replan.
    /// Attempts and [`RobotLoop::plan`] then carry `None`. For a simulation that reports only
    /// the executed plan.
    ExecutedPlan,
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings {
            policy: LoopPolicy::Paper,
            prediction: Prediction::Estimator,
            max_plan_attempts: 150,
            aim: Aim::Estimated,
            drag_compensation: 3,
            flight: FlightModel::default(),
            deadline: None,
            replan_during_swing: true,
            forecasting: Forecasting::EveryPlan,
            reasons: Reasons::EveryAttempt,
        }
    }
}

impl LoopSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<(), BattingError> {
        if self.max_plan_attempts == 0 {
            return Err(BattingError::field(
                "max_plan_attempts",
                "must be at least 1",
            ));
        }
        if self.drag_compensation > MAX_DRAG_COMPENSATION {
            return Err(BattingError::field(
                "drag_compensation",
                format!("at most {MAX_DRAG_COMPENSATION} iterations"),
            ));
        }
        if let Some(d) = self.deadline {
            crate::error::positive("deadline", d)?;
        }
        crate::error::positive("flight.step", self.flight.step)?;
        crate::error::finite("flight.floor", self.flight.floor)?;
        crate::error::positive("flight.horizon", self.flight.horizon)?;
        non_negative("flight.horizon", self.flight.horizon)?;
        Ok(())
    }
}

/// What the loop believes beyond its planning problem: its camera, its estimator and the drag
/// law of the object's flight.
#[derive(Debug, Clone)]
pub struct Belief {
    /// The camera the estimator assumes (its calibration and noise).
    pub camera: Camera,
    /// The estimator's settings.
    pub ekf: EkfSettings,
    /// The aerodynamics the loop believes (the nominal drag, the prior of the EKF's drag
    /// estimate, and the Magnus constant).
    pub aero: Aerodynamics,
    /// Whether frames carry the object's angle (an orientation marker).
    pub track_angle: bool,
}

/// The estimate a plan was made from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopEstimate {
    /// Capture time of the estimate's last frame (s).
    pub time: f64,
    /// When it reached the planner: the loop's `now` (s).
    pub available_at: f64,
    /// Frames the estimator had taken.
    pub frames: usize,
    /// The estimate.
    pub state: ObjectState,
    /// Standard deviations of `(x, y, v_x, v_y, θ, ω)` (m, m, m/s, m/s, rad, rad/s).
    pub std: [f64; 6],
    /// The drag constant the loop believed (1/m): the EKF's estimate.
    pub drag_coefficient: f64,
    /// Its standard deviation (1/m); 0 when the drag is not estimated.
    pub drag_coefficient_std: f64,
}

/// A plan the loop made, with when and from what.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopPlan {
    /// The plan.
    pub plan: Box<Plan>,
    /// The loop's clock when planning started (s).
    pub made_at: f64,
    /// The estimate it came from (`None` under perfect sensing).
    pub estimate: Option<LoopEstimate>,
    /// Its success probability (issue 9) under what the loop believes: the EKF's covariance
    /// predicted to the hit time, the believed drag, and the planner's `[uncertainty]` for the
    /// rest (no object uncertainty under perfect sensing). `None` if it cannot be computed.
    pub success_probability: Option<f64>,
    /// The forecast that probability comes from (landing covariance, mean miss, the object's
    /// covariance at the hit), when computed.
    pub forecast: Option<crate::uncertainty::Forecast>,
    /// The commanded swings in order: the one in force when the arm began moving, then each
    /// adopted during the swing, taking over from its predecessor's commanded state
    /// ([`crate::motion::chain_state_at`]); the last is `plan`'s.
    pub swing: Vec<SwingSegment>,
    /// Plans adopted after the swing began (`swing.len() − 1`).
    pub replans_during_swing: usize,
}

/// The estimate after one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimateSample {
    /// Capture time of the frame (s).
    pub time: f64,
    /// Arrival time of the frame (s).
    pub available_at: f64,
    /// Whether the filter had converged (Algorithm 1 line 3).
    pub converged: bool,
    /// The estimate.
    pub state: ObjectState,
    /// Standard deviations of `(x, y, v_x, v_y, θ, ω)`.
    pub std: [f64; 6],
}

/// The result of one planning attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AttemptStatus {
    /// A plan was found.
    Planned,
    /// No feasible batting state.
    Infeasible,
}

/// One planning attempt.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanAttempt {
    /// When it started (s).
    pub made_at: f64,
    /// `planned` or `infeasible`.
    pub status: AttemptStatus,
    /// Why not, when infeasible.
    pub reason: Option<String>,
    /// Hit time (s).
    pub hit_time: Option<f64>,
    /// Swing start (s).
    pub motion_start_time: Option<f64>,
    /// Planned joint angles at the hit (rad).
    pub theta: Option<[f64; 2]>,
    /// Planned joint velocities at the hit (rad/s).
    pub theta_dot: Option<[f64; 2]>,
    /// Planned contact point (m).
    pub contact_point: Option<Vec2>,
    /// Whether this is the plan that was executed.
    pub executed: bool,
    /// Whether the loop adopted the plan as the one to execute (a compensated replan may keep
    /// the current one); a later adopted plan replaces it.
    #[serde(skip)]
    pub adopted: bool,
    /// Wall-clock time of the attempt (µs); measured, not reproducible, not in the JSON.
    #[serde(skip)]
    pub wall_us: f64,
    /// The plan's success probability as the loop believes it (see [`LoopPlan`]).
    pub success_probability: Option<f64>,
    /// Whether the plan missed [`LoopSettings::deadline`] (then it was not adopted).
    #[serde(skip)]
    pub late: bool,
    /// The plan a late attempt found (kept for reporting; `None` otherwise).
    #[serde(skip)]
    pub late_plan: Option<Box<Plan>>,
}

/// What one pushed frame (or state) did.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameStep {
    /// The estimate after the frame, once the estimator is initialised.
    pub estimate: Option<EstimateSample>,
    /// The planning attempt the frame triggered, if any.
    pub attempt: Option<PlanAttempt>,
}

/// The arm's measured state, as its encoders report it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArmState {
    /// Time of the reading (s).
    pub time: f64,
    /// Joint angles (rad).
    pub theta: [f64; 2],
    /// Joint velocities (rad/s).
    pub theta_dot: [f64; 2],
}

/// Why a loop (or a simulated trial) has no plan. Serialised as one line for a person, the
/// same strings the traces and `batting serve` have always carried.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(into = "String")]
pub enum NoPlanReason {
    /// The estimate never converged (Algorithm 1 line 3), so no attempt could be made.
    NeverConverged,
    /// The estimate converged but the policy allowed no attempt (the arm was moving, or the
    /// attempts were spent).
    NoAttemptAllowed,
    /// The planner found no plan: its report of the most telling attempt.
    Infeasible {
        /// The planner's one-line summary ([`Infeasibility::summary`]).
        summary: String,
        /// Hit times at which the object was within the arm's reach in that attempt.
        hit_times_in_reach: usize,
    },
    /// The loop could not be built: its estimator refused the settings (the error's message).
    Estimator(String),
    /// The simulated trial's world could not be built (the error's message; simulation only).
    World(String),
}

impl std::fmt::Display for NoPlanReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoPlanReason::NeverConverged => f.write_str("the motion estimate never converged"),
            NoPlanReason::NoAttemptAllowed => f.write_str("no planning attempt was allowed"),
            NoPlanReason::Infeasible { summary, .. } => f.write_str(summary),
            NoPlanReason::Estimator(e) => write!(f, "estimator: {e}"),
            NoPlanReason::World(e) => write!(f, "world: {e}"),
        }
    }
}

impl From<NoPlanReason> for String {
    fn from(r: NoPlanReason) -> String {
        r.to_string()
    }
}

/// Where the loop's object state comes from.
#[derive(Debug, Clone)]
enum Sensor {
    /// The EKF on camera frames.
    Camera(Box<Ekf>),
    /// Perfect sensing: the object's state is handed in ([`RobotLoop::push_state`]); the drag
    /// is learnt from the states seen.
    Perfect(DragFromStates),
}

/// The drag constant learnt from exact states (perfect sensing): between two states the mean
/// acceleration `a = Δv/Δt` at the mean velocity `v̄` is `−k|v̄|v̄ + k_M ω v̄⊥ − g ŷ` (the
/// believed `k_M`), so `k = −(a + g ŷ − k_M ω v̄⊥)·v̄ / |v̄|³`; the estimate is the mean over
/// the pairs seen (the midpoint rule's error is O(Δt²), below 10⁻³ relative at 150 Hz).
#[derive(Debug, Clone, Default)]
struct DragFromStates {
    last: Option<(f64, ObjectState)>,
    sum: f64,
    pairs: usize,
}

/// Below this speed (m/s) a pair of states says little about the drag (the drag acceleration
/// `k|v|²` is then below 10⁻³ of gravity for a ping-pong ball).
const DRAG_LEARNING_MIN_SPEED: f64 = 0.3;

impl DragFromStates {
    fn push(&mut self, t: f64, s: &ObjectState, aero: Aerodynamics, gravity: f64) {
        if let Some((t0, s0)) = self.last {
            let dt = t - t0;
            let v = (s.velocity + s0.velocity) / 2.0;
            let speed = v.norm();
            if dt > 0.0 && speed > DRAG_LEARNING_MIN_SPEED {
                let a = (s.velocity - s0.velocity) / dt;
                let omega = (s.angular_velocity + s0.angular_velocity) / 2.0;
                let lift = Vec2::new(-v.y, v.x) * (aero.magnus * omega);
                let k = -(a + Vec2::new(0.0, gravity) - lift).dot(&v) / speed.powi(3);
                if k.is_finite() {
                    self.sum += k;
                    self.pairs += 1;
                }
            }
        }
        self.last = Some((t, *s));
    }

    /// The learnt aerodynamics: the nominal until a pair was seen.
    fn aero(&self, nominal: Aerodynamics) -> Aerodynamics {
        if self.pairs == 0 || nominal.drag == 0.0 {
            return nominal;
        }
        Aerodynamics {
            drag: (self.sum / self.pairs as f64).max(0.0),
            magnus: nominal.magnus,
        }
    }
}

/// Algorithm 1 in the loop: see the module docs.
#[derive(Debug, Clone)]
pub struct RobotLoop {
    problem: Problem,
    /// A warm planner for `problem` (kept in step with it before each plan stage): every
    /// planner call of the loop reuses its buffers, with the cold planner's answers.
    planner: Planner,
    settings: LoopSettings,
    aero: Aerodynamics,
    sensor: Sensor,
    current: Option<LoopPlan>,
    attempts: usize,
    plans_made: usize,
    give_up: bool,
    ever_converged: bool,
    /// The arm's measured state while it moves outside the loop's command (encoders).
    arm_moving: Option<ArmStart>,
    /// Whether the attempt under way takes over a swing under way.
    takeover: bool,
    no_plan_reason: Option<KeptReason>,
    /// Under [`Forecasting::ExecutedPlan`], the current plan's forecast inputs (`None` before a
    /// plan is adopted).
    current_forecast: Option<ForecastInput>,
}

impl RobotLoop {
    /// A loop that plans for `problem` from camera frames, with its `belief`.
    pub fn new(
        problem: Problem,
        belief: Belief,
        settings: LoopSettings,
    ) -> Result<RobotLoop, BattingError> {
        settings.validate()?;
        let ekf = Ekf::with_aerodynamics(
            belief.ekf,
            belief.camera,
            belief.aero,
            problem.gravity,
            belief.track_angle,
        )?;
        Ok(Self::with_sensor(
            problem,
            belief.aero,
            settings,
            Sensor::Camera(Box::new(ekf)),
        ))
    }

    /// A loop with perfect sensing (an upper bound, not a robot's mode): it is handed the
    /// object's state ([`RobotLoop::push_state`]) and predicts with the believed `aero`.
    pub fn perfect_sensing(
        problem: Problem,
        aero: Aerodynamics,
        settings: LoopSettings,
    ) -> Result<RobotLoop, BattingError> {
        settings.validate()?;
        non_negative("aerodynamics.drag", aero.drag)?;
        crate::error::finite("aerodynamics.magnus", aero.magnus)?;
        Ok(Self::with_sensor(
            problem,
            aero,
            settings,
            Sensor::Perfect(DragFromStates::default()),
        ))
    }

    fn with_sensor(
        problem: Problem,
        aero: Aerodynamics,
        settings: LoopSettings,
        sensor: Sensor,
    ) -> RobotLoop {
        RobotLoop {
            planner: Planner::unchecked(problem.clone()),
            problem,
            settings,
            aero,
            sensor,
            current: None,
            attempts: 0,
            plans_made: 0,
            give_up: false,
            ever_converged: false,
            arm_moving: None,
            takeover: false,
            no_plan_reason: None,
            current_forecast: None,
        }
    }

    /// Take one frame's measurement; `m.available_at` is the loop's clock `now`. The EKF takes
    /// it, and if the policy allows, the loop plans from the new estimate.
    pub fn push_frame(&mut self, m: &Measurement) -> FrameStep {
        let Sensor::Camera(ekf) = &mut self.sensor else {
            return FrameStep {
                estimate: None,
                attempt: None,
            };
        };
        ekf.push(m);
        let now = m.available_at;
        let converged = ekf.converged();
        let estimate = ekf.state().map(|state| EstimateSample {
            time: ekf.time(),
            available_at: now,
            converged,
            state,
            std: std_of(ekf),
        });
        let (k, k_std) = ekf.drag_estimate().unwrap_or((self.aero.drag, 0.0));
        let basis = estimate.map(|e| LoopEstimate {
            time: e.time,
            available_at: now,
            frames: ekf.frames(),
            state: e.state,
            std: e.std,
            drag_coefficient: k,
            drag_coefficient_std: k_std,
        });
        let aero = ekf.aerodynamics().unwrap_or(self.aero);
        self.ever_converged |= converged;
        let mut step = FrameStep {
            estimate,
            attempt: None,
        };
        if let (true, Some(estimate)) = (converged && self.may_plan(now), basis) {
            step.attempt =
                Some(self.attempt(now, estimate.state, estimate.time, aero, Some(estimate)));
        }
        step
    }

    /// Perfect sensing: take the object's state at `now` (s) and plan from it if the policy
    /// allows. Ignored by a loop on camera frames.
    pub fn push_state(&mut self, now: f64, state: &ObjectState) -> FrameStep {
        let mut step = FrameStep {
            estimate: None,
            attempt: None,
        };
        let gravity = self.problem.gravity;
        let nominal = self.aero;
        if let Sensor::Perfect(learn) = &mut self.sensor {
            learn.push(now, state, nominal, gravity);
            let aero = learn.aero(nominal);
            self.ever_converged = true;
            if self.may_plan(now) {
                step.attempt = Some(self.attempt(now, *state, now, aero, None));
            }
        }
        step
    }

    /// Take the arm's measured state. While no swing is committed, an arm at rest is where the
    /// next plan's swing starts (the planner's initial angles become the measured ones), and an
    /// arm that moves is where it starts from a moving start (the measured state, carried by
    /// coasting to the time the plan takes effect). Once a swing is committed the loop's own
    /// commanded state is the start of later plans: the tracking error is the controller's.
    pub fn push_arm_state(&mut self, arm: &ArmState) {
        let finite = arm
            .theta
            .iter()
            .chain(arm.theta_dot.iter())
            .all(|v| v.is_finite());
        if !finite || self.committed(arm.time) {
            return;
        }
        let at_rest = arm.theta_dot.iter().all(|w| w.abs() < ARM_REST_SPEED);
        self.arm_moving = (!at_rest).then_some(ArmStart {
            theta: arm.theta,
            theta_dot: arm.theta_dot,
            time: arm.time,
        });
        if at_rest {
            self.problem.arm.initial_angles = arm.theta;
        }
    }

    /// The plan to execute now, if any.
    pub fn plan(&self) -> Option<&LoopPlan> {
        self.current.as_ref()
    }

    /// Whether the arm's swing has begun by `now` (s) as far as planning is concerned: a new
    /// plan, ready `τ_p` after `now`, would come too late to start from rest.
    pub fn committed(&self, now: f64) -> bool {
        self.current.as_ref().is_some_and(|c| {
            // The arm moves under the loop's command from the first swing's speed change, or
            // from its takeover when it took over a moving arm.
            let first = c.swing.first().map_or(c.plan.motion_start_time, |s| {
                if s.from.is_at_rest() {
                    s.motion_start
                } else {
                    s.from.time
                }
            });
            now + self.problem.settings.planning_latency > first
        })
    }

    /// Whether a plan made at `now` (s) could still retarget the swing under way: replanning
    /// during the swing is on and it would take effect before the current hit time.
    fn may_retarget(&self, now: f64) -> bool {
        self.settings.replan_during_swing
            && self
                .current
                .as_ref()
                .is_some_and(|c| now + self.problem.settings.planning_latency < c.plan.hit_time)
    }

    /// The state a plan made at `now` (s) starts from, and whether it takes over the swing
    /// under way: the commanded state at `now + τ_p` when a swing is under way (and replanning
    /// during it is on), else the measured state of an arm moving outside the loop's command,
    /// else `None` (at rest at the initial angles).
    fn swing_start(&self, now: f64) -> (Option<ArmStart>, bool) {
        if !self.committed(now) {
            return (self.arm_moving, false);
        }
        let effect = now + self.problem.settings.planning_latency;
        let commanded = self
            .current
            .as_ref()
            .filter(|_| self.may_retarget(now))
            .and_then(|c| chain_state_at(&c.swing, effect));
        match commanded {
            Some((theta, theta_dot, _)) => (
                Some(ArmStart {
                    theta,
                    theta_dot,
                    time: effect,
                }),
                true,
            ),
            None => (None, false),
        }
    }

    /// Whether the loop's plan can no longer change after `now` (s): `paper` has a plan, `replan`
    /// has committed to one, or no plan will come (the object will never be in reach, or the
    /// attempts are spent).
    pub fn settled(&self, now: f64) -> bool {
        match (&self.current, self.settings.policy) {
            (Some(_), LoopPolicy::Paper) => true,
            (Some(_), LoopPolicy::Replan) => self.committed(now) && !self.may_retarget(now),
            (None, _) => self.give_up || self.attempts >= self.settings.max_plan_attempts,
        }
    }

    /// Frames the estimator has taken (0 under perfect sensing).
    pub fn frames(&self) -> usize {
        match &self.sensor {
            Sensor::Camera(ekf) => ekf.frames(),
            Sensor::Perfect(_) => 0,
        }
    }

    /// Planning attempts so far.
    pub fn attempts(&self) -> usize {
        self.attempts
    }

    /// Attempts that produced a plan.
    pub fn plans_made(&self) -> usize {
        self.plans_made
    }

    /// The planning problem as the loop now holds it.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The aerodynamics the loop believed before any frame (its nominal).
    pub fn nominal_aerodynamics(&self) -> Aerodynamics {
        self.aero
    }

    /// Why there is no plan (`None` while there is one, or before any attempt was possible
    /// for a loop that has not seen its estimate converge yet: then it says so).
    pub fn no_plan_reason(&self) -> Option<NoPlanReason> {
        if self.current.is_some() {
            return None;
        }
        let kept = self.no_plan_reason.as_ref().map(|r| match r {
            KeptReason::Known(reason) => reason.clone(),
            KeptReason::Deferred(d) => d.reason(&self.problem),
        });
        kept.or(Some(if self.ever_converged {
            NoPlanReason::NoAttemptAllowed
        } else {
            NoPlanReason::NeverConverged
        }))
    }

    /// The current plan, taken out of the loop (with its success probability computed now
    /// under [`Forecasting::ExecutedPlan`]).
    pub fn into_plan(self) -> Option<LoopPlan> {
        let mut current = self.current?;
        if self.settings.forecasting == Forecasting::ExecutedPlan {
            current.forecast = self
                .current_forecast
                .as_ref()
                .and_then(|f| f.run(&self.problem, &current.plan));
            current.success_probability = current.forecast.as_ref().map(|f| f.success_probability);
        }
        Some(current)
    }

    /// Whether the policy allows a planning attempt at `now`.
    fn may_plan(&self, now: f64) -> bool {
        !self.give_up
            && self.attempts < self.settings.max_plan_attempts
            && match (&self.current, self.settings.policy) {
                (None, _) => true,
                (Some(_), LoopPolicy::Replan) => !self.committed(now) || self.may_retarget(now),
                (Some(_), LoopPolicy::Paper) => false,
            }
    }

    /// The aerodynamics the aim flies with, given the loop's current belief `believed`.
    fn aim_aero(&self, believed: Aerodynamics) -> Option<Aerodynamics> {
        match self.settings.aim {
            Aim::DragFree => None,
            Aim::Estimated => Some(believed),
            Aim::Oracle { aero } => Some(aero),
        }
    }

    /// One planning attempt at `now` from `state` (known at `t_state`), predicted with the
    /// believed `aero`, adopted as the current plan when the policy says so: the stages
    /// predict → plan → aim → score → adopt, each with its record.
    fn attempt(
        &mut self,
        now: f64,
        state: ObjectState,
        t_state: f64,
        aero: Aerodynamics,
        estimate: Option<LoopEstimate>,
    ) -> PlanAttempt {
        self.attempts += 1;
        let clock = Instant::now();
        // Stage start: where the swing takes over (at rest unless a swing is under way).
        (self.problem.arm_start, self.takeover) = self.swing_start(now);
        let mut predicted = self.predict(state, t_state, aero);
        let (outcome, deferred) = self.plan_stage(now, &mut predicted);
        let aimed = self.aim_stage(now, outcome, &predicted);
        let aimed = self.objective_stage(now, aimed, predicted.aim, aero);
        let timing = self.timing(clock);
        match aimed.outcome {
            PlanOutcome::Planned(plan) => {
                self.plans_made += 1;
                let scored = self.score(plan, predicted.aim, aimed.miss);
                self.adopt(now, scored, timing, estimate)
            }
            PlanOutcome::Infeasible(inf) => self.reject(now, inf, deferred, timing),
        }
    }

    /// Stage predict: the object's flight from `state` (known at `t_state`) under the believed
    /// `aero`, and what the aim flies with.
    fn predict(&self, state: ObjectState, t_state: f64, aero: Aerodynamics) -> Predicted {
        Predicted {
            propagator: Propagator {
                state,
                time: t_state,
                aero,
                gravity: self.problem.gravity,
            },
            aim: self.aim_aero(aero),
            planning: self.planning_problem(aero),
        }
    }

    /// The problem the planner solves under the believed `aero`: with a post-impact flight
    /// under air (`[planner] flight = "drag" | "drag_magnus"`) the loop's problem with the
    /// believed coefficients (the EKF's drag estimate, the believed Magnus constant) in place
    /// of the nominal ones; `None` for the ballistic flight, which uses none. The impact model
    /// and its friction are the loop's nominal ones: the loop never knows a true μ.
    fn planning_problem(&self, aero: Aerodynamics) -> Option<Problem> {
        (self.problem.settings.flight != crate::aero_task::FlightModel::Ballistic).then(|| {
            let mut p = self.problem.clone();
            p.object.aerodynamics = aero;
            p
        })
    }

    /// Stage plan: the planner's answer at `now` from the prediction. The loop's own problem
    /// (the ballistic flight) is planned by the loop's warm planner, set to it first (the
    /// swing's start and initial angles); a prediction's own planning problem cold. Under
    /// [`Reasons::Final`] a scan that found no plan leaves its excluded hit times unplanned:
    /// the outcome's summary is then empty and the pending scan comes with it.
    fn plan_stage(
        &mut self,
        now: f64,
        predicted: &mut Predicted,
    ) -> (PlanOutcome, Option<PendingInfeasibility>) {
        let prop = &mut predicted.propagator;
        if let Some(problem) = predicted.planning.as_ref() {
            let outcome = match self.settings.prediction {
                Prediction::Estimator => plan_from_prediction(problem, now, &mut |h| prop.at(h)),
                Prediction::Ballistic => problem.plan(&prop.at(now), now),
            };
            return (outcome, None);
        }
        self.sync_planner();
        match self.settings.prediction {
            Prediction::Estimator => {
                match scan_prediction(&mut self.planner, now, &mut |h| prop.at(h)) {
                    Scanned::Planned(plan) => (PlanOutcome::Planned(plan), None),
                    Scanned::Infeasible(pending)
                        if self.settings.reasons == Reasons::Final
                            && !pending.proven.is_empty() =>
                    {
                        (PlanOutcome::Infeasible(pending.unresolved()), Some(pending))
                    }
                    Scanned::Infeasible(pending) => (pending.resolve(&mut self.planner), None),
                }
            }
            Prediction::Ballistic => (
                plan_cold_equivalent(&mut self.planner, None, &prop.at(now), now),
                None,
            ),
        }
    }

    /// Bring the warm planner's problem to the loop's: what changes between attempts (the
    /// swing's start and the arm's initial angles) and the target (which the aim stage moves).
    fn sync_planner(&mut self) {
        self.planner
            .set_initial_angles(self.problem.arm.initial_angles);
        // The loop's own values are finite (a measured state is checked when pushed, a
        // commanded one comes from a plan), so these cannot fail; if one did, fall back on a
        // fresh planner for the loop's problem.
        let synced = self
            .planner
            .set_arm_start(self.problem.arm_start)
            .and_then(|_| self.planner.set_target(self.problem.target));
        if synced.is_err() {
            self.planner = Planner::unchecked(self.problem.clone());
        }
    }

    /// Stage aim: a found plan's aim compensated for the drag the prediction's aim flies with
    /// ([`compensate_drag_miss`]), replanning the prediction's planning problem (the loop's own
    /// by its warm planner); an infeasible outcome, or a drag-free aim, passes unchanged.
    fn aim_stage(&mut self, now: f64, outcome: PlanOutcome, predicted: &Predicted) -> Aimed {
        match (outcome, predicted.aim) {
            (PlanOutcome::Planned(p), Some(aim)) if self.settings.drag_compensation > 0 => {
                let (plan, miss) = match predicted.planning.as_ref() {
                    Some(problem) => compensate_drag_miss(
                        problem,
                        p,
                        now,
                        aim,
                        &self.settings.flight,
                        self.settings.drag_compensation,
                    ),
                    None => compensate_drag_miss_warm(
                        &mut self.planner,
                        &self.problem,
                        p,
                        now,
                        aim,
                        &self.settings.flight,
                        self.settings.drag_compensation,
                    ),
                };
                Aimed {
                    outcome: PlanOutcome::Planned(plan),
                    miss: Some(miss),
                }
            }
            (outcome, _) => Aimed {
                outcome,
                miss: None,
            },
        }
    }

    /// The wall time an attempt started at `clock` has taken, and whether it missed the
    /// deadline.
    fn timing(&self, clock: Instant) -> AttemptTiming {
        let wall_us = clock.elapsed().as_secs_f64() * 1e6;
        AttemptTiming {
            wall_us,
            late: self.settings.deadline.is_some_and(|d| wall_us > d * 1e6),
        }
    }

    /// Stage score: a found plan's success probability under the loop's belief (under
    /// [`Forecasting::ExecutedPlan`] the adopt stage keeps its inputs instead).
    fn score(&self, plan: Box<Plan>, aim: Option<Aerodynamics>, miss: Option<f64>) -> Scored {
        let forecast = match self.settings.forecasting {
            Forecasting::EveryPlan => self.forecast_input(&plan).run(&self.problem, &plan),
            Forecasting::ExecutedPlan => None,
        };
        Scored {
            success_probability: forecast.as_ref().map(|f| f.success_probability),
            forecast,
            plan,
            aim,
            aimed_miss: miss,
        }
    }

    /// Stage adopt: a scored plan becomes the current plan unless it is late or should not
    /// replace the current one ([`RobotLoop::adopts`]).
    fn adopt(
        &mut self,
        now: f64,
        scored: Scored,
        timing: AttemptTiming,
        estimate: Option<LoopEstimate>,
    ) -> PlanAttempt {
        let plan = scored.plan;
        let mut a = PlanAttempt {
            status: AttemptStatus::Planned,
            hit_time: Some(plan.hit_time),
            motion_start_time: Some(plan.motion_start_time),
            theta: Some(plan.theta),
            theta_dot: Some(plan.theta_dot),
            contact_point: Some(plan.contact_point),
            success_probability: scored.success_probability,
            ..PlanAttempt::empty(now, timing)
        };
        if timing.late {
            a.late_plan = Some(plan);
        } else if self.adopts(&plan, scored.aim, scored.aimed_miss) {
            a.adopted = true;
            // A plan from a moving start takes over the swing under way; one from rest
            // replaces the current plan wholly.
            let (mut swing, replans) = match (&self.current, self.takeover) {
                (Some(c), true) => (c.swing.clone(), c.replans_during_swing + 1),
                _ => (Vec::new(), 0),
            };
            swing.push(plan.segment());
            if self.settings.forecasting == Forecasting::ExecutedPlan {
                // Taken now: the EKF moves on with the next frame.
                self.current_forecast = Some(self.forecast_input(&plan));
            }
            self.current = Some(LoopPlan {
                plan,
                made_at: now,
                estimate,
                success_probability: scored.success_probability,
                forecast: scored.forecast,
                swing,
                replans_during_swing: replans,
            });
        }
        a
    }

    /// An attempt that found no plan: keeps the most telling reason, and gives up when the
    /// object will never be in reach. A `deferred` scan (under [`Reasons::Final`]) is kept
    /// with the inputs to work its reason out later, and the attempt carries none.
    fn reject(
        &mut self,
        now: f64,
        inf: Infeasibility,
        deferred: Option<PendingInfeasibility>,
        timing: AttemptTiming,
    ) -> PlanAttempt {
        // Keep the most telling reason: once the object has passed, later attempts can only say
        // it is out of reach, which hides why the attempts in reach failed.
        let keep = inf.hit_times_in_reach > 0 || self.no_plan_reason.is_none();
        let reason = match deferred {
            Some(pending) => {
                if keep {
                    self.no_plan_reason = Some(KeptReason::Deferred(Box::new(DeferredReason {
                        pending,
                        arm_start: self.problem.arm_start,
                        initial_angles: self.problem.arm.initial_angles,
                    })));
                }
                None
            }
            None => {
                if keep {
                    self.no_plan_reason = Some(KeptReason::Known(NoPlanReason::Infeasible {
                        summary: inf.summary.clone(),
                        hit_times_in_reach: inf.hit_times_in_reach,
                    }));
                }
                Some(inf.summary)
            }
        };
        // The prediction says the object will never be in reach: later estimates of the same
        // flight will not differ enough to matter.
        self.give_up |= inf.hit_times_in_reach == 0;
        PlanAttempt {
            status: AttemptStatus::Infeasible,
            reason,
            ..PlanAttempt::empty(now, timing)
        }
    }

    /// The uncertainty a plan hitting at `hit_time` (s) meets, as the loop believes it: the
    /// EKF's covariance predicted to the hit time plus the bias the camera's documented
    /// calibration spreads give it (none under perfect sensing), the believed
    /// aerodynamics `aero` (the EKF's drag estimate, with the EKF's drag std when the drag is
    /// estimated), and the planner's `[uncertainty]` for every other source. `None` when the
    /// EKF cannot predict that far.
    fn uncertainty_at(&self, hit_time: f64, aero: Aerodynamics) -> Option<Uncertainty> {
        let ekf = match &self.sensor {
            Sensor::Camera(ekf) => Some(&**ekf),
            Sensor::Perfect(_) => None,
        };
        uncertainty_from(&self.problem.settings.uncertainty, ekf, hit_time, aero)
    }

    /// What a plan's success probability under the loop's belief is computed from: the
    /// uncertainty of [`RobotLoop::uncertainty_at`] at the plan's hit time under the
    /// aerodynamics the loop now believes (the EKF's drag estimate and its std, the believed
    /// Magnus constant: what the aim stage compensated with), so that the forecast's mean
    /// flight is the aim's; the EKF is kept as it is now, to predict when the forecast runs.
    fn forecast_input(&self, plan: &Plan) -> ForecastInput {
        let (ekf, aero) = match &self.sensor {
            Sensor::Camera(ekf) => (Some(ekf.clone()), ekf.aerodynamics().unwrap_or(self.aero)),
            Sensor::Perfect(_) => (None, self.aero),
        };
        ForecastInput {
            ekf,
            hit_time: plan.hit_time,
            aero,
            initial_angles: self.problem.arm.initial_angles,
        }
    }

    /// Stage objective (issue 9), for `probability` and `energy_within` (other outcomes pass
    /// unchanged): at the aimed energy plan's hit time and aim (the point its planned drag-free
    /// flight passes through: the target, or the drag-compensated aim), the planner's
    /// objective search under the loop's belief ([`RobotLoop::uncertainty_at`]). With a
    /// compensated aim the search judges plans drag-free against the aim, as the compensation
    /// does; with the drag-free aim, against the target under the believed drag.
    /// `energy_within` finding no plan likely enough is infeasible.
    fn objective_stage(
        &self,
        now: f64,
        aimed_energy: Aimed,
        aim: Option<Aerodynamics>,
        aero: Aerodynamics,
    ) -> Aimed {
        let plan = match aimed_energy.outcome {
            PlanOutcome::Planned(p) if self.problem.settings.objective != Objective::Energy => p,
            outcome => {
                return Aimed {
                    outcome,
                    miss: aimed_energy.miss,
                }
            }
        };
        let Some(mut u) = self.uncertainty_at(plan.hit_time, aero) else {
            return Aimed {
                outcome: PlanOutcome::Planned(plan),
                miss: aimed_energy.miss,
            };
        };
        let g = self.problem.gravity;
        let mut aimed = self.problem.clone();
        aimed.settings.hit_time = Some(plan.hit_time);
        if aim.is_some() && self.settings.drag_compensation > 0 {
            let after = ObjectState {
                position: plan.object_at_impact.position,
                angle: plan.object_at_impact.angle,
                velocity: plan.impact.object_velocity,
                angular_velocity: plan.impact.object_angular_velocity,
            };
            aimed.target = after.after(plan.arrival_time - plan.hit_time, g).position;
            u.belief.drag = 0.0;
            u.belief.magnus = 0.0;
        }
        let virt = plan.object_at_impact.after(-(plan.hit_time - now), g);
        // The chosen plan's dragged miss is not the energy plan's: the adopt stage flies it.
        Aimed {
            outcome: plan_with_objective(&aimed, &virt, now, &u),
            miss: None,
        }
    }

    /// Whether a new plan replaces the current one: always, except that with drag
    /// compensation a replan whose aim could not be compensated does not replace a
    /// better-aimed current plan. `aimed_miss` is the plan's closest approach under `aim` if
    /// the aim stage already flew it.
    fn adopts(&self, plan: &Plan, aim: Option<Aerodynamics>, aimed_miss: Option<f64>) -> bool {
        let (Some(current), Some(aim)) = (&self.current, aim) else {
            return true;
        };
        if self.settings.drag_compensation == 0 {
            return true;
        }
        let f = &self.settings.flight;
        let new = aimed_miss.unwrap_or_else(|| dragged_arrival(&self.problem, plan, aim, f).1);
        !(new > COMPENSATED_MISS && new > dragged_arrival(&self.problem, &current.plan, aim, f).1)
    }
}

/// Record of the predict stage: how the loop predicts the object, and what its aim flies with.
struct Predicted {
    /// The object's flight under the believed drag, from the estimate.
    propagator: Propagator,
    /// What the aim's drag compensation flies with (`None`: the drag-free aim).
    aim: Option<Aerodynamics>,
    /// The problem planned under the belief ([`RobotLoop::planning_problem`]; `None`: the
    /// loop's own).
    planning: Option<Problem>,
}

/// How long an attempt took (up to the end of its aim stage).
#[derive(Debug, Clone, Copy)]
struct AttemptTiming {
    /// Wall-clock time (µs).
    wall_us: f64,
    /// Whether it missed [`LoopSettings::deadline`].
    late: bool,
}

/// Record of the score stage: a found plan and what the loop believes of it.
struct Scored {
    /// The plan (aim compensated).
    plan: Box<Plan>,
    /// Its success probability under the loop's belief (`None` when deferred).
    success_probability: Option<f64>,
    /// The forecast it comes from.
    forecast: Option<crate::uncertainty::Forecast>,
    /// What the aim flew with (`None`: the drag-free aim).
    aim: Option<Aerodynamics>,
    /// The aim stage's closest approach of the plan's flight under `aim` to the target (m),
    /// when it compensated the drag.
    aimed_miss: Option<f64>,
}

/// Record of the aim stage: the planner's outcome with its aim compensated.
struct Aimed {
    /// The outcome.
    outcome: PlanOutcome,
    /// The compensated plan's closest approach under the aim's drag to the target (m).
    miss: Option<f64>,
}

/// The reason the loop keeps for having no plan.
#[derive(Debug, Clone)]
enum KeptReason {
    /// Worked out when its attempt was made.
    Known(NoPlanReason),
    /// To be worked out when asked ([`Reasons::Final`]).
    Deferred(Box<DeferredReason>),
}

/// An attempt's scan that found no plan, with what its planner's problem was then: the
/// loop's problem with this swing start and these initial angles (nothing else of it
/// changes while the loop runs).
#[derive(Debug, Clone)]
struct DeferredReason {
    /// The scan, its excluded hit times not yet planned.
    pending: PendingInfeasibility,
    /// The swing's start of the attempt.
    arm_start: Option<ArmStart>,
    /// The arm's initial angles of the attempt (rad).
    initial_angles: [f64; 2],
}

impl DeferredReason {
    /// The reason, as the attempt would have reported it, for the loop's `problem`.
    fn reason(&self, problem: &Problem) -> NoPlanReason {
        let mut p = problem.clone();
        p.arm_start = self.arm_start;
        p.arm.initial_angles = self.initial_angles;
        let mut planner = Planner::unchecked(p);
        let inf = self.pending.clone().resolve_infeasibility(&mut planner);
        NoPlanReason::Infeasible {
            summary: inf.summary,
            hit_times_in_reach: inf.hit_times_in_reach,
        }
    }
}

/// The uncertainty a plan hitting at `hit_time` (s) meets ([`RobotLoop::uncertainty_at`]):
/// the planner's `[uncertainty]` settings `settings` with the believed `aero`, and the object's
/// covariance of `ekf` predicted to the hit (none under perfect sensing, `ekf` `None`).
fn uncertainty_from(
    settings: &Uncertainty,
    ekf: Option<&Ekf>,
    hit_time: f64,
    aero: Aerodynamics,
) -> Option<Uncertainty> {
    let mut u = settings.clone();
    u.belief.drag = aero.drag;
    u.belief.magnus = aero.magnus;
    match ekf {
        Some(ekf) => {
            u.object_covariance = ekf.predict(hit_time)?.1
                + u.camera_calibration.bias_covariance(
                    ekf.camera(),
                    &ekf.state()?,
                    hit_time - ekf.time(),
                    ekf.track_angle(),
                );
            if let Some((_, k_std)) = ekf.drag_estimate() {
                u.drag_std = k_std;
            }
        }
        None => u.object_covariance = Default::default(),
    }
    Some(u)
}

/// What a plan's success probability is computed from, taken when the plan was made: the
/// estimator as it was then (its covariance is predicted to the hit only when the forecast
/// runs, which under [`Forecasting::ExecutedPlan`] is once per throw).
#[derive(Debug, Clone)]
struct ForecastInput {
    /// The EKF when the plan was made (`None` under perfect sensing).
    ekf: Option<Box<Ekf>>,
    /// The plan's hit time (s).
    hit_time: f64,
    /// The aerodynamics the loop believed (the EKF's drag estimate, the believed Magnus
    /// constant).
    aero: Aerodynamics,
    /// The arm's initial angles the plan's swing starts from (rad).
    initial_angles: [f64; 2],
}

impl ForecastInput {
    /// The forecast of `plan` ([`crate::uncertainty::forecast_in_loop`]) for `problem` with the initial
    /// angles held here, under the uncertainty of [`uncertainty_from`] (`None` if the EKF
    /// cannot predict to the hit time).
    fn run(&self, problem: &Problem, plan: &Plan) -> Option<crate::uncertainty::Forecast> {
        let uncertainty = uncertainty_from(
            &problem.settings.uncertainty,
            self.ekf.as_deref(),
            self.hit_time,
            self.aero,
        )?;
        let forecast = |p: &Problem| crate::uncertainty::forecast_in_loop(p, plan, &uncertainty);
        if problem.arm.initial_angles == self.initial_angles {
            forecast(problem)
        } else {
            let mut p = problem.clone();
            p.arm.initial_angles = self.initial_angles;
            forecast(&p)
        }
    }
}

impl PlanAttempt {
    /// An attempt at `now` with nothing found yet (status infeasible until set).
    fn empty(now: f64, timing: AttemptTiming) -> PlanAttempt {
        PlanAttempt {
            made_at: now,
            status: AttemptStatus::Infeasible,
            reason: None,
            hit_time: None,
            motion_start_time: None,
            theta: None,
            theta_dot: None,
            contact_point: None,
            executed: false,
            adopted: false,
            wall_us: timing.wall_us,
            success_probability: None,
            late: timing.late,
            late_plan: None,
        }
    }
}

fn std_of(ekf: &Ekf) -> [f64; 6] {
    let mut s = [0.0; 6];
    if let Some(p) = ekf.covariance() {
        for (i, v) in s.iter_mut().enumerate() {
            *v = p[(i, i)].max(0.0).sqrt();
        }
    }
    s
}

/// Propagates a state forward through a drag law, incrementally.
struct Propagator {
    state: ObjectState,
    time: f64,
    aero: Aerodynamics,
    gravity: f64,
}

impl Propagator {
    fn at(&mut self, t: f64) -> ObjectState {
        if t >= self.time {
            self.state =
                self.aero
                    .propagate(&self.state, t - self.time, self.gravity, PROPAGATION_STEP);
            self.time = t;
            self.state
        } else {
            self.aero
                .propagate(&self.state, t - self.time, self.gravity, PROPAGATION_STEP)
        }
    }
}

/// Algorithm 1 (lines 4-19) from a prediction: for each hit time `h` the planner scans
/// ([`Problem::hit_times`], in order), `predict(h)` gives the object's state at `h`; the
/// planner is handed the drag-free state at `now` whose parabola passes through exactly that
/// state at `h` (`predict(h)` flown back by `h − now` without drag), with its hit time fixed
/// to `h`. So the planner's contact geometry, impact and timing at `h` are those of the
/// predicted state, and the first hit time with enough feasible states is taken, as the planner's
/// own scan does. Without drag this is the planner's own scan.
pub fn plan_from_prediction(
    problem: &Problem,
    now: f64,
    predict: &mut dyn FnMut(f64) -> ObjectState,
) -> PlanOutcome {
    plan_from_prediction_warm(&mut Planner::unchecked(problem.clone()), now, predict)
}

/// [`plan_from_prediction`] for the warm `planner`'s problem: every hit time's plan reuses the
/// planner's buffers (its warm start is not used, so the answer is the cold one). The
/// planner's hit-time setting is restored before it returns.
pub fn plan_from_prediction_warm(
    planner: &mut Planner,
    now: f64,
    predict: &mut dyn FnMut(f64) -> ObjectState,
) -> PlanOutcome {
    match scan_prediction(planner, now, predict) {
        Scanned::Planned(plan) => PlanOutcome::Planned(plan),
        Scanned::Infeasible(pending) => pending.resolve(planner),
    }
}

/// What [`scan_prediction`] found.
enum Scanned {
    /// The plan at the first hit time with one.
    Planned(Box<Plan>),
    /// No plan at any hit time that was planned; the hit times the swing bound excluded are
    /// still to be planned for their stage counts ([`PendingInfeasibility::resolve`]).
    Infeasible(PendingInfeasibility),
}

/// [`plan_from_prediction_warm`]'s scan over the hit times, with the hit times that the
/// planner's bounds prove to have no feasible state at any contact
/// ([`HitTime::task_speed_possible`], [`HitTime::task_swing_possible`]) not planned: a fixed
/// hit time's plan there could only be infeasible, so the first hit time with a plan is the
/// same. Only their stage counts (which [`Infeasibility::summary`] names the most removing
/// stage from) are left out, for [`PendingInfeasibility::resolve`] if no plan is found. With
/// a feasible-sample threshold above 1 every hit time is sampled as before. The planner's
/// hit-time setting is restored before it returns.
fn scan_prediction(
    planner: &mut Planner,
    now: f64,
    predict: &mut dyn FnMut(f64) -> ObjectState,
) -> Scanned {
    let scan_hit_time = planner.problem().settings.hit_time;
    let hit_times = planner.problem().hit_times(now);
    let mut scan = HitScan::new(planner.problem(), now);
    let mut proven = Vec::new();
    let mut was_in_reach = false;
    let mut found = None;
    for h in hit_times {
        scan.scanned += 1;
        let hit = PredictedHit::new(planner.problem(), now, h, predict);
        let sampled = {
            let ctx = HitTime::new(planner.problem(), &hit.virtual_state, now, h);
            if !ctx.in_reach() {
                None
            } else if scan.threshold <= 1 {
                Some(ScanStep::Plan {
                    possible: ctx.task_speed_possible() && ctx.task_swing_possible(),
                })
            } else {
                Some(ScanStep::Sampled(ctx.sample().1))
            }
        };
        let Some(step) = sampled else {
            if was_in_reach {
                break;
            }
            continue;
        };
        was_in_reach = true;
        scan.in_reach += 1;
        let counts = match step {
            ScanStep::Plan { possible: false } => {
                proven.push(ProvenHit {
                    hit,
                    scanned: scan.scanned,
                });
                continue;
            }
            ScanStep::Plan { possible: true } => None,
            ScanStep::Sampled(counts) => Some(counts),
        };
        if let Some(plan) = scan.try_hit(planner, counts, &hit) {
            found = Some(plan);
            break;
        }
    }
    planner.set_hit_time_unchecked(scan_hit_time);
    match found {
        Some(plan) => Scanned::Planned(plan),
        None => Scanned::Infeasible(PendingInfeasibility { scan, proven }),
    }
}

/// What the scan does at one hit time in reach.
enum ScanStep {
    /// Plan it (a feasible-sample threshold of 1), unless `possible` is false: the planner's
    /// bounds prove that no contact there has a feasible state.
    Plan {
        /// Whether a feasible state may exist.
        possible: bool,
    },
    /// Its samples' stage counts (a threshold above 1).
    Sampled(StageCounts),
}

/// A hit time the scan did not plan because the planner's bounds exclude it.
#[derive(Debug, Clone, Copy)]
struct ProvenHit {
    /// The hit time and its prediction.
    hit: PredictedHit,
    /// Hit times scanned up to and with it.
    scanned: usize,
}

/// A scan that found no plan, before the excluded hit times' stage counts are added.
#[derive(Debug, Clone)]
struct PendingInfeasibility {
    /// The scan's record.
    scan: HitScan,
    /// The hit times excluded by the planner's bounds, in scan order.
    proven: Vec<ProvenHit>,
}

impl PendingInfeasibility {
    /// The outcome the scan without the bounds gives: each excluded hit time planned in turn
    /// (with the planner's bounds sound, each is infeasible and adds its stage counts; were
    /// one planned, it would be the first hit time with a plan, and is returned), then the
    /// scan's fallback or its infeasibility. The planner's hit-time setting is restored.
    fn resolve(mut self, planner: &mut Planner) -> PlanOutcome {
        let scan_hit_time = planner.problem().settings.hit_time;
        let outcome = match self.plan_proven(planner, true) {
            Some(plan) => PlanOutcome::Planned(plan),
            None => self.scan.finish(planner),
        };
        planner.set_hit_time_unchecked(scan_hit_time);
        outcome
    }

    /// [`PendingInfeasibility::resolve`]'s infeasibility, for a scan whose attempt is over (so
    /// with no fallback: the bounds are used only with a feasible-sample threshold of 1); an
    /// excluded hit time with a plan (which the bounds rule out) would add no counts.
    fn resolve_infeasibility(mut self, planner: &mut Planner) -> Infeasibility {
        let scan_hit_time = planner.problem().settings.hit_time;
        self.plan_proven(planner, false);
        planner.set_hit_time_unchecked(scan_hit_time);
        self.scan.infeasibility()
    }

    /// Plan the excluded hit times in scan order, adding their stage counts; with `stop`, the
    /// first plan found is returned.
    fn plan_proven(&mut self, planner: &mut Planner, stop: bool) -> Option<Box<Plan>> {
        for proven in std::mem::take(&mut self.proven) {
            let scanned = self.scan.scanned;
            self.scan.scanned = proven.scanned;
            let plan = self.scan.try_hit(planner, None, &proven.hit);
            self.scan.scanned = scanned;
            if let (Some(plan), true) = (plan, stop) {
                return Some(plan);
            }
        }
        None
    }

    /// The scan's infeasibility with the excluded hit times' counts left out: its summary is
    /// empty (the counts name the most removing constraint), its hit-time counts are whole.
    fn unresolved(&self) -> Infeasibility {
        Infeasibility {
            summary: String::new(),
            hit_times_scanned: self.scan.scanned,
            hit_times_in_reach: self.scan.in_reach,
            hit_times_proven_infeasible: 0,
            hit_times_proven_after_sampling: 0,
            counts: self.scan.removed.clone(),
        }
    }
}

/// What the cold planner ([`Problem::plan`]) answers for an object in `state` at `now` with
/// the hit time fixed to `hit_time` (`None`: scanned), computed by the warm `planner` in its
/// buffers; its warm start is dropped first, so that it cannot change the answer.
fn plan_cold_equivalent(
    planner: &mut Planner,
    hit_time: Option<f64>,
    state: &ObjectState,
    now: f64,
) -> PlanOutcome {
    planner.forget();
    planner.set_hit_time_unchecked(hit_time);
    planner.plan(state, now).to_outcome()
}

/// One scanned hit time's prediction, as [`plan_from_prediction`] hands it to the planner.
#[derive(Debug, Clone, Copy)]
struct PredictedHit {
    /// The hit time (s).
    hit_time: f64,
    /// The drag-free state at `now` whose parabola passes through the predicted state at
    /// `hit_time`.
    virtual_state: ObjectState,
}

impl PredictedHit {
    /// `predict(h)` flown back to `now` without drag.
    fn new(
        problem: &Problem,
        now: f64,
        h: f64,
        predict: &mut dyn FnMut(f64) -> ObjectState,
    ) -> PredictedHit {
        PredictedHit {
            hit_time: h,
            virtual_state: predict(h).after(-(h - now), problem.gravity),
        }
    }
}

/// What [`plan_from_prediction`]'s scan over hit times has seen so far.
#[derive(Debug, Clone)]
struct HitScan {
    /// The planning time (s).
    now: f64,
    /// Feasible samples a hit time needs to be taken at once.
    threshold: usize,
    /// Hit times scanned.
    scanned: usize,
    /// Hit times in reach.
    in_reach: usize,
    /// Candidates removed per constraint, summed over the hit times in reach.
    removed: StageCounts,
    /// The hit time with the most feasible samples below the threshold, and their number.
    fallback: Option<(usize, PredictedHit)>,
}

impl HitScan {
    fn new(problem: &Problem, now: f64) -> HitScan {
        HitScan {
            now,
            threshold: problem.settings.min_feasible_states.max(1),
            scanned: 0,
            in_reach: 0,
            removed: StageCounts::default(),
            fallback: None,
        }
    }

    /// Plan one hit time in reach: at once when the threshold is 1 (then the planner samples
    /// and refines), else from its samples' `counts`: the plan there when it has enough
    /// feasible states; otherwise it is remembered as the fallback if it beats the current one.
    fn try_hit(
        &mut self,
        planner: &mut Planner,
        counts: Option<StageCounts>,
        hit: &PredictedHit,
    ) -> Option<Box<Plan>> {
        let Some(counts) = counts else {
            return match planner.plan_fixed(hit.hit_time, &hit.virtual_state, self.now) {
                Outcome::Planned(p) => {
                    let mut p = Box::new(p.clone());
                    p.hit_times_scanned = self.scanned;
                    p.threshold_met = true;
                    Some(p)
                }
                Outcome::Infeasible(inf) => {
                    self.remove(&inf.counts);
                    None
                }
            };
        };
        self.remove(&counts);
        let feasible = counts.feasible();
        if feasible >= self.threshold {
            // Not a return on failure: the refinement may still miss what sampling found.
            if let Some(p) = self.plan_at(planner, hit, true) {
                return Some(p);
            }
        } else if feasible > 0 && self.fallback.map(|(n, _)| feasible > n).unwrap_or(true) {
            self.fallback = Some((feasible, *hit));
        }
        None
    }

    /// The planner at `hit`'s hit time, from its virtual state.
    fn plan_at(
        &mut self,
        planner: &mut Planner,
        hit: &PredictedHit,
        threshold_met: bool,
    ) -> Option<Box<Plan>> {
        match plan_cold_equivalent(planner, Some(hit.hit_time), &hit.virtual_state, self.now) {
            PlanOutcome::Planned(mut p) => {
                p.hit_times_scanned = self.scanned;
                p.threshold_met = threshold_met;
                Some(p)
            }
            PlanOutcome::Infeasible(_) => None,
        }
    }

    fn remove(&mut self, c: &StageCounts) {
        for (a, b) in self.removed.counts.iter_mut().zip(c.counts.iter()) {
            *a += b;
        }
    }

    /// After the scan: the fallback's plan, or why there is none.
    fn finish(mut self, planner: &mut Planner) -> PlanOutcome {
        if let Some((_, hit)) = self.fallback {
            if let Some(p) = self.plan_at(planner, &hit, false) {
                return PlanOutcome::Planned(p);
            }
        }
        PlanOutcome::Infeasible(self.infeasibility())
    }

    /// Why the scan found no plan.
    fn infeasibility(self) -> Infeasibility {
        let in_reach = self.in_reach;
        let summary = if in_reach == 0 {
            "the object never comes within the arm's reach".to_string()
        } else {
            let worst = crate::planner::Stage::ALL[..7]
                .iter()
                .max_by_key(|s| self.removed.counts[**s as usize])
                .map(|s| s.key())
                .unwrap_or("");
            format!(
                "no feasible batting state at any of {in_reach} hit times in reach (most removed by {worst})"
            )
        };
        Infeasibility {
            summary,
            hit_times_scanned: self.scanned,
            hit_times_in_reach: in_reach,
            hit_times_proven_infeasible: 0,
            hit_times_proven_after_sampling: 0,
            counts: self.removed,
        }
    }
}

/// The closest approach to `problem`'s target of a plan's post-impact flight under `aero`
/// (drag and Magnus lift, with the spin the plan gives): `(closest point (m), distance (m))`.
pub fn dragged_arrival(
    problem: &Problem,
    plan: &Plan,
    aero: Aerodynamics,
    model: &FlightModel,
) -> (Vec2, f64) {
    let after = ObjectState {
        position: plan.object_at_impact.position,
        angle: plan.object_at_impact.angle,
        velocity: plan.impact.object_velocity,
        angular_velocity: plan.impact.object_angular_velocity,
    };
    let floor = model.floor.min(problem.target.y);
    // A NaN step flies the whole flight too.
    let stoppable = model.step >= MIN_ARRIVAL_STEP && aero != Aerodynamics::NONE;
    let f = if !stoppable {
        Flight::simulate(
            after,
            plan.hit_time,
            aero,
            problem.gravity,
            model.step,
            floor,
            model.horizon,
        )
    } else {
        flight_past_closest(after, plan.hit_time, aero, problem, model, floor)
    };
    let (t, d) = f.closest_approach(problem.target);
    (f.state_at(t).position, d)
}

/// Below this RK4 step (s) [`dragged_arrival`] flies the whole flight: [`flight_past_closest`]
/// takes one RK4 step per sample, as [`Aerodynamics::propagate`] does over a step of at most
/// itself (`⌈h/h⌉ = 1`) above its 1 ns floor.
const MIN_ARRIVAL_STEP: f64 = 1e-6;

/// The lift may bend a descending flight upwards by at most this share of gravity for
/// [`flight_past_closest`] to stop (a factor 2 on the bound of the lift, against the RK4
/// samples' departure from the exact flight's energy).
const LIFT_SHARE_OF_GRAVITY: f64 = 0.5;

/// A descending sample must be below the target by this much more than the closest sample so
/// far (m) for [`flight_past_closest`] to stop: far above the RK4 samples' departure from the
/// exact flight (below 10⁻¹⁰ m over the flight at 1 ms) and a distance's rounding.
const STOP_MARGIN: f64 = 1e-6;

/// [`Flight::simulate`] under drag or lift (`aero` not [`Aerodynamics::NONE`]) with RK4 step
/// `model.step ≥` [`MIN_ARRIVAL_STEP`], stopped once no later sample can come closer to the
/// target than the closest so far (and two samples past it), so that [`Flight::closest_approach`]
/// and [`Flight::state_at`] give the whole flight's answer bitwise: the same samples, the same
/// closest sample, its golden-section bracket within the samples kept.
///
/// Why no later sample comes closer, at a sample `(p, v)` below the target's height `q_y` and
/// descending (`v_y < 0`): the flight's energy `½|v|² + g y` does not grow (drag takes it, the
/// lift does no work), so later speeds are at most `V = (|v|² + 2g(p_y − floor + 1 m))^½` until
/// the flight ends a step below the floor. Where `v_y = 0` the vertical acceleration is
/// `k_M ω v_x − g ≤ |k_M ω| V − g < 0` when `|k_M ω| V ≤ g/2`, so the flight keeps descending:
/// every later sample is below `p_y`, at least `q_y − p_y` from the target. The flight stops
/// when that exceeds the closest sample's distance by [`STOP_MARGIN`].
fn flight_past_closest(
    start: ObjectState,
    start_time: f64,
    aero: Aerodynamics,
    problem: &Problem,
    model: &FlightModel,
    floor: f64,
) -> Flight {
    let (g, h, target) = (problem.gravity, model.step, problem.target);
    let max_steps = (model.horizon / h).ceil().max(1.0) as usize;
    let mut states = Vec::with_capacity(max_steps.min(4096) + 1);
    states.push(start);
    let distance = |s: &ObjectState| (s.position - target).norm();
    let mut best = (0, distance(&start));
    let omega = start.angular_velocity;
    let lift = (aero.magnus * omega).abs();
    let (mut p, mut v, mut angle) = (start.position, start.velocity, start.angle);
    for k in 1..=max_steps {
        // Aerodynamics::propagate over one step of h at most h: one RK4 step.
        let step = aero.rk4_step(v, omega, g, h);
        p += step.position_change;
        v += step.velocity_change;
        angle += omega * h;
        let s = ObjectState {
            position: p,
            angle,
            velocity: v,
            angular_velocity: omega,
        };
        states.push(s);
        let d = distance(&s);
        if d.total_cmp(&best.1) == std::cmp::Ordering::Less {
            best = (k, d);
        }
        if p.y < floor {
            break;
        }
        let below = target.y - p.y;
        if k >= best.0 + 2 && v.y < 0.0 && below > best.1 + STOP_MARGIN {
            let speed_bound = (v.norm_squared() + 2.0 * g * (p.y - floor + 1.0)).sqrt();
            if lift * speed_bound <= LIFT_SHARE_OF_GRAVITY * g {
                break;
            }
        }
    }
    Flight {
        start_time,
        step: h,
        states,
        aero,
        gravity: g,
    }
}

/// Drag compensation of a plan's aim (`iterations` times): the planned post-impact flight is
/// flown with `aero` (drag and lift); its closest point `c` to the target `d` moves the aim
/// `a ← a + (d − c)`, and the planner runs again at the same hit time, from the same predicted
/// object state, with target `a`. The plan whose dragged flight passes closest to `d` is kept
/// (the plan's own `miss_distance` is then relative to its aim).
pub fn compensate_drag(
    problem: &Problem,
    plan: Box<Plan>,
    now: f64,
    aero: Aerodynamics,
    model: &FlightModel,
    iterations: usize,
) -> Box<Plan> {
    compensate_drag_miss(problem, plan, now, aero, model, iterations).0
}

/// [`compensate_drag`], with the kept plan's closest approach to the target under `aero` (m).
pub fn compensate_drag_miss(
    problem: &Problem,
    plan: Box<Plan>,
    now: f64,
    aero: Aerodynamics,
    model: &FlightModel,
    iterations: usize,
) -> (Box<Plan>, f64) {
    let mut planner = Planner::unchecked(problem.clone());
    compensate_drag_miss_warm(&mut planner, problem, plan, now, aero, model, iterations)
}

/// [`compensate_drag_miss`] with the re-plans made by the warm `planner` for `problem` (its
/// buffers reused, its warm start not: the cold planner's answers); the planner's target and
/// hit-time setting are `problem`'s again when it returns.
pub fn compensate_drag_miss_warm(
    planner: &mut Planner,
    problem: &Problem,
    plan: Box<Plan>,
    now: f64,
    aero: Aerodynamics,
    model: &FlightModel,
    iterations: usize,
) -> (Box<Plan>, f64) {
    let target = problem.target;
    let g = problem.gravity;
    let virt = plan.object_at_impact.after(-(plan.hit_time - now), g);
    let hit_time = plan.hit_time;
    let (mut c, mut best_d) = dragged_arrival(problem, &plan, aero, model);
    let mut best = plan;
    let mut aim = target;
    for _ in 0..iterations {
        if best_d < COMPENSATION_DONE {
            break;
        }
        aim += target - c;
        // A non-finite aim (a diverging flight) is not planned for: the best so far stands.
        if planner.set_target(aim).is_err() {
            break;
        }
        let found = match planner.plan_fixed(hit_time, &virt, now) {
            Outcome::Planned(p) => Some(dragged_arrival(problem, p, aero, model))
                .map(|(c2, d2)| (c2, d2, (d2 < best_d).then(|| Box::new(p.clone())))),
            Outcome::Infeasible(_) => None,
        };
        let Some((c2, d2, better)) = found else { break };
        c = c2;
        if let Some(p) = better {
            best_d = d2;
            best = p;
        }
    }
    planner.set_hit_time_unchecked(problem.settings.hit_time);
    let _ = planner.set_target(target);
    (best, best_d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With `[planner] flight = "drag"` the loop plans the post-impact flight with its own
    /// belief of the drag, not the scenario's nominal coefficient (issue 8: the loop plans
    /// with the estimated coefficients).
    #[test]
    fn the_loop_plans_the_drag_flight_with_its_believed_drag() {
        let s = crate::scenario::Scenario::builtin("pingpong").unwrap();
        let mut problem = s.problem.clone();
        problem.settings.flight = crate::aero_task::FlightModel::Drag;
        problem.object.aerodynamics = Aerodynamics {
            drag: 0.131,
            magnus: 0.0,
        };
        let believed = Aerodynamics {
            drag: 0.05,
            magnus: 0.0,
        };
        let settings = LoopSettings {
            aim: Aim::DragFree,
            ..LoopSettings::default()
        };
        let mut robot = RobotLoop::perfect_sensing(problem.clone(), believed, settings).unwrap();
        // The scenario's throw, a tenth faster: the slower one falls short of the bat under drag.
        let mut throw = s.throw;
        throw.velocity *= 1.1;
        robot.push_state(s.throw_time, &throw);
        let Some(p) = robot.plan() else {
            panic!("no plan: {:?}", robot.no_plan_reason())
        };
        let plan = &p.plan;
        assert_eq!(plan.flight, crate::aero_task::FlightModel::Drag);
        let miss = |aero: Aerodynamics| {
            crate::aero_task::closest_approach(
                &aero,
                problem.gravity,
                plan.object_at_impact.position,
                plan.impact.object_velocity,
                plan.impact.object_angular_velocity,
                problem.target,
                3.0,
            )
            .distance
        };
        assert!(miss(believed) < 1e-6, "{}", miss(believed));
        assert!(plan.miss_distance < 1e-6);
        // The scenario's nominal drag would have aimed elsewhere.
        assert!(miss(problem.object.aerodynamics) > 0.01);
    }

    /// The dragged arrival's flight stopped once no later sample can come closer
    /// ([`flight_past_closest`]) gives the whole flight's closest approach bitwise, for drags
    /// and spins from none to far beyond a ping-pong ball's (where the lift bound keeps it
    /// flying), and for targets above and below the flight.
    #[test]
    fn the_stopped_dragged_flight_gives_the_whole_flights_closest_approach() {
        let s = crate::scenario::Scenario::builtin("pingpong").unwrap();
        let PlanOutcome::Planned(plan) = s.problem.plan(&s.throw, s.throw_time) else {
            panic!("the scenario plans");
        };
        let model = FlightModel::default();
        let (mut compared, mut stopped, mut flown) = (0, 0, 0);
        for drag in [0.0, 0.05, 0.131, 0.4] {
            for magnus in [0.0, 0.005, -0.02, 0.3, 5.0] {
                for lift in [-3.0, -1.0, 0.0, 0.4, 1.5] {
                    let aero = Aerodynamics { drag, magnus };
                    if aero == Aerodynamics::NONE {
                        continue;
                    }
                    let mut problem = s.problem.clone();
                    problem.target.y += lift;
                    let floor = model.floor.min(problem.target.y);
                    let after = ObjectState {
                        position: plan.object_at_impact.position,
                        angle: plan.object_at_impact.angle,
                        velocity: plan.impact.object_velocity,
                        angular_velocity: plan.impact.object_angular_velocity,
                    };
                    let g = problem.gravity;
                    let whole = Flight::simulate(
                        after,
                        plan.hit_time,
                        aero,
                        g,
                        model.step,
                        floor,
                        model.horizon,
                    );
                    let short =
                        flight_past_closest(after, plan.hit_time, aero, &problem, &model, floor);
                    assert_eq!(short.states[..], whole.states[..short.states.len()]);
                    let (t, d) = whole.closest_approach(problem.target);
                    let expected = (whole.state_at(t).position, d);
                    assert_eq!(
                        dragged_arrival(&problem, &plan, aero, &model),
                        expected,
                        "drag {drag} magnus {magnus} target {lift} m higher"
                    );
                    compared += 1;
                    if short.states.len() < whole.states.len() {
                        stopped += 1;
                    } else {
                        flown += 1;
                    }
                }
            }
        }
        assert!(
            stopped >= 10 && flown >= 5,
            "{stopped} stopped, {flown} flown whole"
        );
        assert_eq!(compared, stopped + flown);
    }

    /// The enum serialises to the one-line strings traces and `batting serve` carried when the
    /// reason was a string.
    #[test]
    fn no_plan_reason_serialises_to_the_historic_strings() {
        let cases = [
            (
                NoPlanReason::NeverConverged,
                "the motion estimate never converged",
            ),
            (
                NoPlanReason::NoAttemptAllowed,
                "no planning attempt was allowed",
            ),
            (
                NoPlanReason::Infeasible {
                    summary: "the object never comes within the arm's reach".into(),
                    hit_times_in_reach: 0,
                },
                "the object never comes within the arm's reach",
            ),
            (NoPlanReason::Estimator("bad".into()), "estimator: bad"),
            (NoPlanReason::World("bad".into()), "world: bad"),
        ];
        for (reason, text) in cases {
            assert_eq!(
                serde_json::to_string(&reason).unwrap(),
                serde_json::to_string(text).unwrap()
            );
            assert_eq!(reason.to_string(), text);
        }
    }
}
