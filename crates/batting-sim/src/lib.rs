//! # batting-sim
//!
//! The experiment of the batting toolkit, simulated (Sec. V): world truth, throws, camera
//! noise, the robot's estimator and planner in the loop, the arm, the true impact, outcomes
//! (Table II) and the Monte Carlo over many throws. What a robot runs lives in the core crate
//! `batting` (no random numbers, no threads); this crate adds the world it meets: seeded random
//! throws and noise (rand) and parallel trials (rayon).
//!
//! One **trial** ([`trial::run_trial`]) is one throw:
//! 1. **Throw** ([`throws`]): a release state drawn from [`throws::ThrowSettings`] at `t = 0`.
//! 2. **World truth** ([`world`]): free flight under gravity and quadratic drag.
//! 3. **Sensing** ([`sensing`], [`batting::camera`]): frames at the camera's rate, each with pixel (and angle)
//!    noise, lost outside the image, delivered after the camera's latency.
//! 4. **Estimation** ([`batting::estimate`]): the EKF takes each frame as it arrives.
//! 5. **Planning** (Algorithm 1 complete, [`Policy`]): once the EKF says it has converged
//!    (line 3), Algorithm 1 runs from the estimate; a failed attempt is retried at the next
//!    frame (line 21, the outer loop). The planning latency τ_p
//!    ([`SimSettings::planning_latency`], default the paper's 5.2 ms) is charged: the swing may
//!    start no earlier than `τ_p` after the frame that triggered the plan arrived.
//! 6. **Execution** ([`tracking`]): the arm runs the commanded bang-coast swing imperfectly.
//! 7. **Contact** ([`contact`]): continuous collision detection between the true bat and the
//!    true object; none is "missed object".
//! 8. **Impact** ([`batting::impact::arm_impact`], rigid arm, frictionless; or with Coulomb
//!    friction, [`SimSettings::friction`]) with the arm's actual state at the contact, then free
//!    flight with drag; the miss distance is the closest approach of the centre of mass to the
//!    target ([`outcome`]).
//!
//! **The planner's model and the world differ.** The planner ([`batting::planner`]) is
//! drag-free: its task condition (eq. (12)) sends the object on a parabola to the target. The
//! world has drag (unless `--drag off`). Before the impact this is bridged as Algorithm 1
//! line 6 says ("predict the object's state at t + τ_max"): with
//! [`Prediction::Estimator`] (default) the object's state at each scanned hit time is the
//! estimator's drag-aware prediction, handed to the planner as the ballistic state at `now`
//! that reaches exactly that state at the hit time (see [`batting::robot::plan_from_prediction`]). After
//! the impact it is not bridged by default: the planner aims a drag-free flight at the target
//! and drag shortens it. That gap is real (the paper's robot faced it too) and is part of what
//! the trials measure; `--drag off` removes it, and [`SimSettings::drag_compensation`]
//! (`--compensate-drag`) corrects the aim for it.
//!
//! **Seeds.** Every trial's random streams (throw, camera noise, arm errors) derive from
//! `(master seed, trial index)` only ([`trial_seed`]), so results do not depend on the number
//! of threads, and the policies and noise levels compare on the same throws.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod compare;
pub mod contact;
pub mod lab;
pub mod montecarlo;
pub mod options;
pub mod outcome;
pub mod sensing;
pub mod throws;
pub mod tracking;
pub mod trial;
pub mod world;

use batting::camera::CameraSettings;
use batting::error::{non_negative, BattingError};
use batting::estimate::EkfSettings;
use serde::Serialize;

/// When and from what the planner plans (Algorithm 1 in the loop).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// The paper's: plan once, as soon as the estimate has converged (retrying at each new frame
    /// while no plan is found), then execute that plan.
    Paper,
    /// The paper's future work (Sec. VI): plan again from every new estimate until the latest
    /// plan's swing starts (a new plan must be ready, τ_p after its frame, before the current
    /// plan's swing begins), and execute the latest plan.
    Replan,
    /// `replan` given the true object state at every frame instant (no camera, no estimator,
    /// no camera latency); everything else as the loop believes. An upper bound of `replan`.
    Perfect,
    /// `perfect` that also knows the trial's true world: restitution, mass, inertia, the arm's
    /// calibration and the air (its prediction and its aim fly the true aerodynamics). An
    /// upper bound of `perfect`; no robot has it.
    Oracle,
}

impl Policy {
    /// The loop's default: `replan` (with replanning during the swing and the `energy`
    /// objective), the best combination measured over 1000 lab throws (README, issue 9).
    /// `paper` is the paper's Table II experiment and stays one flag away.
    pub const DEFAULT: Policy = Policy::Replan;

    /// [`Policy::DEFAULT`]'s name, for command-line defaults.
    pub const DEFAULT_NAME: &'static str = "replan";

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Policy::Paper => "paper",
            Policy::Replan => "replan",
            Policy::Perfect => "perfect",
            Policy::Oracle => "oracle",
        }
    }

    /// Parse `paper`, `replan`, `perfect` or `oracle`.
    pub fn parse(s: &str) -> Result<Policy, BattingError> {
        match s {
            "paper" => Ok(Policy::Paper),
            "replan" => Ok(Policy::Replan),
            "perfect" => Ok(Policy::Perfect),
            "oracle" => Ok(Policy::Oracle),
            _ => Err(BattingError::field(
                "policy",
                format!("must be paper, replan, perfect or oracle, got `{s}`"),
            )),
        }
    }

    /// Whether the policy senses perfectly (no camera).
    pub fn perfect_sensing(self) -> bool {
        matches!(self, Policy::Perfect | Policy::Oracle)
    }
}

/// What the aim's drag compensation flies the planned post-impact flight with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AimSetting {
    /// The paper's planner: a drag-free flight aimed at the target.
    DragFree,
    /// The loop's own estimates (the EKF's drag, the believed Magnus constant). Default.
    Estimated,
    /// The world's true aerodynamics: an upper bound, labelled as such.
    Oracle,
}

impl AimSetting {
    /// The name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            AimSetting::DragFree => "drag-free",
            AimSetting::Estimated => "estimated",
            AimSetting::Oracle => "oracle",
        }
    }

    /// Parse `drag-free`, `estimated` or `oracle`.
    pub fn parse(s: &str) -> Result<AimSetting, BattingError> {
        match s {
            "drag-free" => Ok(AimSetting::DragFree),
            "estimated" => Ok(AimSetting::Estimated),
            "oracle" => Ok(AimSetting::Oracle),
            _ => Err(BattingError::field(
                "aim",
                format!("must be drag-free, estimated or oracle, got `{s}`"),
            )),
        }
    }
}

/// How the planner learns the object's state at a hit time (the robot loop's setting).
pub use batting::robot::Prediction;

/// Every setting of the simulated experiment. Defaults are documented per field.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimSettings {
    /// Planning policy. Default [`Policy::DEFAULT`] (`replan`).
    pub policy: Policy,
    /// Scale of every sensing and actuation error (`--noise`): 0 is exact sensing and exact
    /// tracking, 1 the paper's sizes (default).
    pub noise: f64,
    /// World truth: drag, integration step, floor, horizon.
    pub world: world::WorldSettings,
    /// The throw generator.
    pub throws: throws::ThrowSettings,
    /// The camera (its noise is multiplied by `noise`).
    pub camera: CameraSettings,
    /// The estimator. It assumes the camera's noise times `noise`, and the world's drag; the
    /// standard-deviation bounds of its convergence test are multiplied by `max(1, noise)`.
    pub ekf: EkfSettings,
    /// The arm's execution (its errors are multiplied by `noise`).
    pub tracking: tracking::TrackingSettings,
    /// The bat's thickness for the contact.
    pub contact: contact::ContactSettings,
    /// Planning and transmission latency τ_p charged to every plan (s). Default 0.0052, the
    /// paper's 5.2 ms; it replaces the scenario's `planner.planning_latency`.
    pub planning_latency: f64,
    /// Where the planner's object state at the hit time comes from. Default
    /// [`Prediction::Estimator`].
    pub prediction: Prediction,
    /// Most planning attempts per trial (bounds `replan` and the retries of `paper`).
    /// Default 150 (a whole flight at 150 Hz is about 100 frames).
    pub max_plan_attempts: usize,
    /// How long after the planned hit time the bat is followed for a contact (s). Default 0.1.
    pub follow_through: f64,
    /// Iterations of the aim's drag compensation (not in the paper) unless [`SimSettings::aim`]
    /// is drag-free: after each plan, the planned post-impact flight is flown with the aim's
    /// aerodynamics, and the planner is run again at the same hit time with its target moved by
    /// the predicted shortfall, this many times ([`batting::robot::compensate_drag`]). Under
    /// `replan`, a new plan whose aim could not be compensated (dragged miss above
    /// [`batting::robot::COMPENSATED_MISS`] and above the current plan's) does not replace the
    /// current plan. Default 3.
    pub drag_compensation: usize,
    /// Plan contacts inside polygon edges too (`--edge-contacts`). Default false: a flush
    /// edge is a line contact whose first point of impact is an end vertex, set by the relative
    /// rotation, so an edge plan's assumed impulse point is rarely the real one (in the exact
    /// world 38 of 133 hexagon edge plans missed by over 1 mm; with noise they almost always
    /// miss). The paper's experiment batted the hexagon at its vertices.
    pub edge_contacts: bool,
    /// Coulomb friction coefficient μ of the true impact (`--friction`) when the world's
    /// friction component is off, a reality gap: the planner assumes a frictionless contact
    /// (Sec. II), the world then applies [`batting::friction::arm_impact_with_friction`].
    /// Default 0.
    pub friction: f64,
    /// The world's differences from the robot's belief (`--world`). Default all on
    /// ([`lab::LabWorld::lab`]).
    pub lab_world: lab::LabWorld,
    /// What the aim flies with (`--aim`). Default [`AimSetting::Estimated`].
    pub aim: AimSetting,
    /// Under `replan` (and the bounds built on it): keep replanning after the swing has begun,
    /// from the commanded state (`--replan-during-swing on`,
    /// [`batting::robot::LoopSettings::replan_during_swing`]). Default true.
    pub replan_during_swing: bool,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            policy: Policy::DEFAULT,
            noise: 1.0,
            world: world::WorldSettings::default(),
            throws: throws::ThrowSettings::default(),
            camera: CameraSettings::default(),
            ekf: EkfSettings::default(),
            tracking: tracking::TrackingSettings::default(),
            contact: contact::ContactSettings::default(),
            planning_latency: 0.0052,
            prediction: Prediction::Estimator,
            max_plan_attempts: 150,
            follow_through: 0.1,
            drag_compensation: 3,
            edge_contacts: false,
            friction: 0.0,
            lab_world: lab::LabWorld::lab(),
            aim: AimSetting::Estimated,
            replan_during_swing: true,
        }
    }
}

impl SimSettings {
    /// Check every field (the camera and the estimator are checked when built).
    pub fn validate(&self) -> Result<(), BattingError> {
        non_negative("noise", self.noise)?;
        if self.noise > 100.0 {
            return Err(BattingError::field(
                "noise",
                format!("must be at most 100 times the paper's, got {}", self.noise),
            ));
        }
        self.world.validate()?;
        self.throws.validate()?;
        self.tracking.validate()?;
        self.contact.validate()?;
        self.lab_world.validate()?;
        non_negative("planning_latency", self.planning_latency)?;
        non_negative("friction", self.friction)?;
        if self.planning_latency > 1.0 {
            return Err(BattingError::field(
                "planning_latency",
                format!("must be at most 1 s, got {}", self.planning_latency),
            ));
        }
        if self.max_plan_attempts == 0 {
            return Err(BattingError::field(
                "max_plan_attempts",
                "must be at least 1",
            ));
        }
        non_negative("follow_through", self.follow_through)?;
        if self.drag_compensation > 20 {
            return Err(BattingError::field(
                "drag_compensation",
                "at most 20 iterations",
            ));
        }
        if self.follow_through > 1.0 {
            return Err(BattingError::field("follow_through", "must be at most 1 s"));
        }
        Ok(())
    }
}

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of trial `index` under `master` (a function of both only).
pub fn trial_seed(master: u64, index: u64) -> u64 {
    splitmix64(splitmix64(master) ^ splitmix64(index.wrapping_add(0x5151_5151)))
}

/// The random streams of one trial, each seeded from the trial's seed and its purpose, so that
/// e.g. the throw does not depend on how many noise numbers the camera drew.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The throw's release state.
    Throw = 1,
    /// The camera's measurement noise.
    Camera = 2,
    /// The arm's execution errors.
    Arm = 3,
    /// The trial's true world parameters ([`lab`]).
    World = 4,
    /// The camera's per-frame timestamp jitter.
    Jitter = 5,
}

/// A seeded generator for one stream of a trial.
pub fn stream_rng(trial_seed: u64, stream: Stream) -> rand_pcg::Pcg64Mcg {
    use rand::SeedableRng;
    rand_pcg::Pcg64Mcg::seed_from_u64(splitmix64(trial_seed ^ splitmix64(stream as u64)))
}

#[cfg(test)]
mod tests;
