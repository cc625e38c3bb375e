//! Uncertainty in, probability out (issue 9): how likely a plan is to send the object within
//! the success radius of the target, given the uncertainty it will meet.
//!
//! **Sources** ([`Source`], 18 of them): the object's state at the hit (the EKF's 6×6
//! covariance, in its order `x, y, v_x, v_y, angle, spin`), the arm's errors at the hit
//! (θ, θ̇, and the arm's lateness `δt_h` against the planned hit time), the restitution `e`,
//! the Coulomb friction `μ`, the drag `k` and Magnus `k_M` coefficients, the object's mass and
//! inertia (relative), and the bat's mounting angle. They are independent of one another
//! except within the object's state.
//!
//! **Propagation** (linear): the nonlinear [`forward::ForwardModel`] maps a perturbation `x`
//! of the sources to the closest approach of the post-impact flight to the target (contact
//! time and point, impact, flight: see that module); its Jacobian `J = ∂m/∂x` (2×18) is exact,
//! from forward-mode dual numbers (`num-dual`), and the landing covariance is `J Σ_x Jᵀ`
//! (m²). The mean is the forward model at `x = 0`: under the belief (`μ`, `k`, `k_M`, the
//! face offset of [`Belief`]) that is the plan's own miss when the belief is the planner's
//! model, and a predicted miss when it is not.
//!
//! **Probability.** `success_probability = P(‖m‖ < r)` for `m ~ N(m̄, J Σ_x Jᵀ)`, computed by
//! [`disk_probability`] (one exact normal-CDF dimension, one adaptive Gauss-Kronrod
//! dimension; error < 1e-8 with the integral over the bat), jointly with the contact landing on the bat: the contact's
//! distance `a` along link 2 is a third linearised output, and
//! `P = ∫_{l₂}^{l₂+l_b} φ(a) P(‖m‖ < r | a) da` (the conditional Gaussian of `m` given `a`),
//! so a plan near the end of the bat pays for the throws the bat misses.

pub mod angle;
mod calibration;
mod disk;
pub mod forward;
pub mod objective;

pub use calibration::CameraCalibration;
pub use disk::{
    adaptive_gauss_kronrod, disk_probability, disk_probability_within, normal_cdf, normal_interval,
};
pub use objective::{plan_with_objective, Objective, ObjectiveKind};

use crate::error::{non_negative, positive, BattingError};
use crate::estimate::Covariance;
use crate::math::Vec2;
use crate::planner::{Plan, Problem};
use crate::shapes::Patch;
use angle::NodeRule;
use forward::{BatEnd, BodyContact, ForwardModel};
use nalgebra::{Matrix2, SMatrix, SVector};
use num_dual::DualSVec64;
use serde::Serialize;
use serde_json::{json, Value};

/// Number of uncertainty sources.
pub const SOURCES: usize = 18;

/// One source of uncertainty: its index in `x` is its position in [`Source::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Object centre of mass x at the hit (m).
    ObjectX,
    /// Object centre of mass y at the hit (m).
    ObjectY,
    /// Object velocity x at the hit (m/s).
    ObjectVx,
    /// Object velocity y at the hit (m/s).
    ObjectVy,
    /// Object angle at the hit (rad).
    ObjectAngle,
    /// Object spin at the hit (rad/s).
    ObjectSpin,
    /// Joint 1 angle error at the hit (rad).
    Theta1,
    /// Joint 2 angle error at the hit (rad).
    Theta2,
    /// Joint 1 velocity error at the hit (rad/s).
    Theta1Dot,
    /// Joint 2 velocity error at the hit (rad/s).
    Theta2Dot,
    /// The arm's lateness: it passes the planned state this much after the planned time (s).
    HitTime,
    /// Restitution error (unitless).
    Restitution,
    /// Coulomb friction error (unitless).
    Friction,
    /// Drag coefficient error (1/m).
    Drag,
    /// Magnus coefficient error (unitless).
    Magnus,
    /// Relative error of the object's mass (unitless).
    Mass,
    /// Relative error of the object's inertia (unitless).
    Inertia,
    /// The bat's mounting angle error about link 2 (rad).
    BatAngle,
}

impl Source {
    /// All sources, in the order of the perturbation vector.
    pub const ALL: [Source; SOURCES] = [
        Source::ObjectX,
        Source::ObjectY,
        Source::ObjectVx,
        Source::ObjectVy,
        Source::ObjectAngle,
        Source::ObjectSpin,
        Source::Theta1,
        Source::Theta2,
        Source::Theta1Dot,
        Source::Theta2Dot,
        Source::HitTime,
        Source::Restitution,
        Source::Friction,
        Source::Drag,
        Source::Magnus,
        Source::Mass,
        Source::Inertia,
        Source::BatAngle,
    ];

    /// The key used in JSON.
    pub fn key(self) -> &'static str {
        match self {
            Source::ObjectX => "object_x",
            Source::ObjectY => "object_y",
            Source::ObjectVx => "object_vx",
            Source::ObjectVy => "object_vy",
            Source::ObjectAngle => "object_angle",
            Source::ObjectSpin => "object_spin",
            Source::Theta1 => "theta1",
            Source::Theta2 => "theta2",
            Source::Theta1Dot => "theta1_dot",
            Source::Theta2Dot => "theta2_dot",
            Source::HitTime => "hit_time",
            Source::Restitution => "restitution",
            Source::Friction => "friction",
            Source::Drag => "drag",
            Source::Magnus => "magnus",
            Source::Mass => "mass",
            Source::Inertia => "inertia",
            Source::BatAngle => "bat_angle",
        }
    }
}

/// The model of the world the loop believes, where it differs from the planner's
/// (frictionless, drag-free, a face on link 2's axis). Defaults: the planner's model.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Belief {
    /// Believed Coulomb friction at the bat, μ (unitless). Default 0.
    pub friction: f64,
    /// Believed drag coefficient k (1/m), `a = −k|v|v`. Default 0.
    pub drag: f64,
    /// Believed Magnus coefficient k_M (unitless), `a = k_M ω v⊥`. Default 0.
    pub magnus: f64,
    /// Believed offset of the bat's face from link 2's axis along its normal (m). Default 0.
    pub face_offset: f64,
}

/// Default object standard deviations at the hit `(x, y, v_x, v_y, angle, spin)` (m, m/s,
/// rad, rad/s), for a plan without an estimator (`batting plan`). Of the size of the simulated
/// loop's EKF when the `paper` policy plans a ping-pong throw: after 10 frames the position std
/// is 0.9 mm and the velocity std 0.026 m/s, which over the 0.5 s to the hit grows the
/// position std to about 1.3 cm along the flight; 5 mm and 0.03 m/s per axis, 0.05 rad and
/// 2 rad/s are round values of that order.
pub const DEFAULT_OBJECT_STD: [f64; 6] = [0.005, 0.005, 0.03, 0.03, 0.05, 2.0];
/// Joint angle errors at the hit (rad): the paper's "within 0.0026 and 0.016" (Sec. V) read as
/// 95 % bounds, σ = bound/2 (as the simulated arm's error model reads them).
pub const DEFAULT_THETA_STD: [f64; 2] = [0.0013, 0.008];
/// Joint velocity errors at the hit (rad/s): the paper's "within 0.012 and 0.065" (Sec. V) as
/// 95 % bounds.
pub const DEFAULT_THETA_DOT_STD: [f64; 2] = [0.006, 0.0325];
/// The arm's timing error at the hit (s): the command reaches the arm at a uniformly random
/// point of one 2 ms cycle of the WAM's 500 Hz control loop, σ = 2 ms/√12.
pub const DEFAULT_HIT_TIME_STD: f64 = 0.002 / 3.464_101_615_137_754_6;
/// Restitution spread (unitless): the lab world's documented `e_true = e + N(0, 0.03)` (issue 7).
pub const DEFAULT_RESTITUTION_STD: f64 = 0.03;
/// Relative mass spread: the lab world's documented `m · (1 + N(0, 0.03))` (issue 7).
pub const DEFAULT_MASS_STD: f64 = 0.03;
/// Relative inertia spread: the lab world's documented `σ_o · (1 + N(0, 0.05))` (issue 7).
pub const DEFAULT_INERTIA_STD: f64 = 0.05;
/// Bat mounting angle spread (rad): the lab world's documented N(0, 5 mrad) (issue 7).
pub const DEFAULT_BAT_ANGLE_STD: f64 = 0.005;
/// Success radius (m): Table II's "< 0.1 m".
pub const DEFAULT_SUCCESS_RADIUS: f64 = 0.1;

/// The uncertainty a plan will meet. Defaults are the constants above; friction, drag and
/// Magnus have no spread by default (the planner's model has none of them).
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Covariance of the object's state at the hit, order `(x, y, v_x, v_y, angle, spin)`
    /// (the EKF's; units m², m²/s², rad², their products).
    pub object_covariance: Covariance,
    /// Joint angle error std at the hit (rad).
    pub theta_std: [f64; 2],
    /// Joint velocity error std at the hit (rad/s).
    pub theta_dot_std: [f64; 2],
    /// The arm's timing error std at the hit (s).
    pub hit_time_std: f64,
    /// Restitution std (unitless).
    pub restitution_std: f64,
    /// Friction std (unitless).
    pub friction_std: f64,
    /// Drag coefficient std (1/m).
    pub drag_std: f64,
    /// Magnus coefficient std (unitless).
    pub magnus_std: f64,
    /// Relative std of the object's mass (unitless).
    pub mass_std: f64,
    /// Relative std of the object's inertia (unitless).
    pub inertia_std: f64,
    /// Bat mounting angle std (rad).
    pub bat_angle_std: f64,
    /// The model the loop believes (means of friction, drag, Magnus, the face offset).
    pub belief: Belief,
    /// Spreads of the camera's calibration, whose bias of the estimate the loop adds to the
    /// EKF's covariance ([`CameraCalibration::bias_covariance`]). Default none.
    pub camera_calibration: CameraCalibration,
    /// Success radius r of `P(miss < r)` (m).
    pub success_radius: f64,
}

impl Default for Uncertainty {
    fn default() -> Self {
        Uncertainty {
            object_covariance: Covariance::from_diagonal(&SVector::<f64, 6>::from(
                DEFAULT_OBJECT_STD.map(|s| s * s),
            )),
            theta_std: DEFAULT_THETA_STD,
            theta_dot_std: DEFAULT_THETA_DOT_STD,
            hit_time_std: DEFAULT_HIT_TIME_STD,
            restitution_std: DEFAULT_RESTITUTION_STD,
            friction_std: 0.0,
            drag_std: 0.0,
            magnus_std: 0.0,
            mass_std: DEFAULT_MASS_STD,
            inertia_std: DEFAULT_INERTIA_STD,
            bat_angle_std: DEFAULT_BAT_ANGLE_STD,
            belief: Belief::default(),
            camera_calibration: CameraCalibration::default(),
            success_radius: DEFAULT_SUCCESS_RADIUS,
        }
    }
}

/// Relative asymmetry or negative eigenvalue of the object covariance tolerated as rounding
/// (an EKF's covariance is symmetric to ~1e-16 relative; 1e-9 leaves room for hand-typed files).
const COVARIANCE_TOLERANCE: f64 = 1e-9;

impl Uncertainty {
    /// Check every field; `prefix` names the section in messages (e.g. `uncertainty`).
    pub fn validate(&self, prefix: &str) -> Result<(), BattingError> {
        let f = |name: &str| format!("{prefix}.{name}");
        let scalars = [
            ("hit_time_std", self.hit_time_std),
            ("restitution_std", self.restitution_std),
            ("friction_std", self.friction_std),
            ("drag_std", self.drag_std),
            ("magnus_std", self.magnus_std),
            ("mass_std", self.mass_std),
            ("inertia_std", self.inertia_std),
            ("bat_angle_std", self.bat_angle_std),
            ("theta_std[0]", self.theta_std[0]),
            ("theta_std[1]", self.theta_std[1]),
            ("theta_dot_std[0]", self.theta_dot_std[0]),
            ("theta_dot_std[1]", self.theta_dot_std[1]),
            ("friction", self.belief.friction),
            ("drag", self.belief.drag),
        ];
        for (name, v) in scalars {
            non_negative(&f(name), v)?;
        }
        crate::error::finite(&f("magnus"), self.belief.magnus)?;
        crate::error::finite(&f("face_offset"), self.belief.face_offset)?;
        positive(&f("success_radius"), self.success_radius)?;
        self.camera_calibration.validate(prefix)?;
        let p = &self.object_covariance;
        if p.iter().any(|x| !x.is_finite()) {
            return Err(BattingError::field(
                f("object_covariance"),
                "must be finite",
            ));
        }
        let scale = p.diagonal().amax().max(f64::MIN_POSITIVE);
        if (p - p.transpose()).amax() > COVARIANCE_TOLERANCE * scale {
            return Err(BattingError::field(
                f("object_covariance"),
                "must be symmetric",
            ));
        }
        let eigen = p.symmetric_eigen();
        if eigen.eigenvalues.min() < -COVARIANCE_TOLERANCE * scale {
            return Err(BattingError::field(
                f("object_covariance"),
                "must be positive semi-definite",
            ));
        }
        Ok(())
    }

    /// The 18×18 covariance of the sources, in [`Source::ALL`] order.
    pub fn source_covariance(&self) -> SMatrix<f64, SOURCES, SOURCES> {
        let mut s = SMatrix::<f64, SOURCES, SOURCES>::zeros();
        s.fixed_view_mut::<6, 6>(0, 0)
            .copy_from(&((self.object_covariance + self.object_covariance.transpose()) * 0.5));
        let stds = [
            self.theta_std[0],
            self.theta_std[1],
            self.theta_dot_std[0],
            self.theta_dot_std[1],
            self.hit_time_std,
            self.restitution_std,
            self.friction_std,
            self.drag_std,
            self.magnus_std,
            self.mass_std,
            self.inertia_std,
            self.bat_angle_std,
        ];
        for (k, sd) in stds.iter().enumerate() {
            s[(6 + k, 6 + k)] = sd * sd;
        }
        s
    }
}

/// What the propagation gives for one plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Forecast {
    /// `P(miss < r)`, the contact on the bat included.
    pub success_probability: f64,
    /// Probability that the contact falls on the bat, `P(l₂ < a ≤ l₂ + l_b)`.
    pub hit_probability: f64,
    /// Covariance of the closest-approach point (m²).
    pub landing_covariance: Matrix2<f64>,
    /// Mean closest-approach point minus the target under the belief (m).
    pub mean_miss: Vec2,
    /// Mean contact distance `a` along link 2 (m).
    pub bat_distance: f64,
    /// Its standard deviation (m).
    pub bat_distance_std: f64,
    /// `∂m/∂x` (m per source unit), rows x and y, columns [`Source::ALL`].
    pub jacobian: SMatrix<f64, 2, SOURCES>,
    /// `∂a/∂x` (m per source unit).
    pub bat_jacobian: SVector<f64, SOURCES>,
    /// Each source's share of the landing variance `tr(J_k Σ_kk J_kᵀ)` (m²); the object's
    /// six, correlated, are reported on their diagonal terms.
    pub variance_by_source: [f64; SOURCES],
    /// The success radius used (m).
    pub success_radius: f64,
    /// The object's state covariance at the hit it was computed with (order of
    /// [`Uncertainty::object_covariance`]).
    pub object_covariance: Covariance,
}

impl Forecast {
    /// The keys added to a plan's JSON: `success_probability`, `landing_covariance`, and the
    /// details under `uncertainty`.
    pub fn to_json(&self) -> Value {
        let c = &self.landing_covariance;
        let mut by_source = serde_json::Map::new();
        for (s, v) in Source::ALL.iter().zip(self.variance_by_source.iter()) {
            by_source.insert(s.key().to_string(), json!(v));
        }
        json!({
            "success_probability": self.success_probability,
            "landing_covariance": [[c[(0, 0)], c[(0, 1)]], [c[(1, 0)], c[(1, 1)]]],
            "uncertainty": {
                "success_radius": self.success_radius,
                "hit_probability": self.hit_probability,
                "mean_miss": [self.mean_miss.x, self.mean_miss.y],
                "bat_distance_std": self.bat_distance_std,
                "variance_by_source": Value::Object(by_source),
            },
        })
    }

    /// The JSON keys of a plan whose propagation failed (no impact under the believed model
    /// at the plan, or derivatives that overflow on absurd inputs such as a 1e-300 kg object):
    /// probability 0, no covariance, and the reason under `uncertainty.error`.
    pub fn failed_json() -> Value {
        json!({
            "success_probability": 0.0,
            "uncertainty": { "error": FORECAST_FAILED },
        })
    }
}

/// Why a forecast can fail, in one line.
pub const FORECAST_FAILED: &str =
    "no impact under the believed model at this plan, or its derivatives overflow";

/// The forward model of `plan` under `problem` and the belief.
pub fn forward_model(problem: &Problem, plan: &Plan, belief: &Belief) -> ForwardModel {
    let patches = problem.object.shape.as_shape().patches();
    let contact = match patches.get(plan.contact_patch) {
        Some(Patch::EllipseArc { semi_axes }) => BodyContact::Ellipse {
            semi_axes: *semi_axes,
        },
        Some(patch) => BodyContact::Fixed(patch.eval(plan.contact_parameter).point),
        None => BodyContact::Fixed(
            crate::math::rotation(-plan.object_at_impact.angle)
                * (plan.contact_point - plan.object_at_impact.position),
        ),
    };
    ForwardModel {
        arm: problem.arm.clone(),
        gravity: problem.gravity,
        target: problem.target,
        object: plan.object_at_impact,
        mass: problem.object.mass,
        inertia: problem.object.inertia,
        restitution: problem.restitution,
        theta: plan.theta,
        theta_dot: plan.theta_dot,
        face: plan.face.sign(),
        contact,
        vertices: problem.object.shape.as_shape().vertices(),
        belief: *belief,
        flight_guess: plan.arrival_time - plan.hit_time,
    }
}

/// Linearised outputs: the mean `(m_x, m_y, a)` and the Jacobian (3 × 18).
pub fn linearise(model: &ForwardModel) -> Option<(SVector<f64, 3>, SMatrix<f64, 3, SOURCES>)> {
    linearise_at(model, &[0.0; SOURCES])
}

/// [`linearise`] about the perturbation `x0` (units of [`Source::ALL`]): the outputs at `x0`
/// and their Jacobian there.
pub fn linearise_at(
    model: &ForwardModel,
    x0: &[f64; SOURCES],
) -> Option<(SVector<f64, 3>, SMatrix<f64, 3, SOURCES>)> {
    let mut x = x0.map(DualSVec64::<SOURCES>::from_re);
    for (i, xi) in x.iter_mut().enumerate() {
        *xi = xi.derivative(i);
    }
    // The roots in f64 first (cheap), then one dual Newton step from each.
    let start = model.landing(x0)?;
    let landing = model.linear_landing(&x, &start)?;
    let outputs = [landing.miss.x, landing.miss.y, landing.bat_distance];
    let mut mean = SVector::<f64, 3>::zeros();
    let mut jac = SMatrix::<f64, 3, SOURCES>::zeros();
    for (r, o) in outputs.iter().enumerate() {
        mean[r] = o.re;
        let g = o
            .eps
            .unwrap_generic(nalgebra::Const::<SOURCES>, nalgebra::U1);
        for k in 0..SOURCES {
            jac[(r, k)] = g[k];
        }
    }
    mean.iter()
        .chain(jac.iter())
        .all(|v| v.is_finite())
        .then_some((mean, jac))
}

/// Absolute tolerance of the integral over the contact's position on the bat (probability):
/// 1e-8 is far below what 10⁶ throws resolve (1e-3) and below the objective's tie
/// ([`objective::PROBABILITY_TIE`], 1e-6), and costs a third of the nested quadrature's 1e-10.
const BAT_INTEGRAL_TOLERANCE: f64 = 1e-8;
/// Absolute tolerance of each disc probability inside that integral: its errors are weighted
/// by a density integrating to at most 1, so they add at most this to the total.
const NESTED_DISK_TOLERANCE: f64 = 1e-9;
/// The bat integral's window: the contact's normal mass beyond this many standard deviations
/// (`2Φ(−8.5) ≈ 2e-17`) is dropped, far below [`BAT_INTEGRAL_TOLERANCE`].
const BAT_TAIL_SIGMAS: f64 = 8.5;
/// A contact whose mean lies this many standard deviations inside both ends of the bat is
/// taken as independent of them: `P ≈ P(hit) · P(‖m‖ < r)`. With `q` the contact's mass off
/// the bat, `P − P(hit)·P(‖m‖ < r) = q·P(‖m‖ < r) − ∫_off φ(a) P(‖m‖ < r | a) da`, both terms in
/// `[0, q]`, so the error is at most `q ≤ 2Φ(−6.5) ≈ 8e-11`, below [`BAT_INTEGRAL_TOLERANCE`].
const BAT_INSIDE_SIGMAS: f64 = 6.5;

/// How finely [`forecast_with`] integrates the success probability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// The reported probability: the bat integral to [`BAT_INTEGRAL_TOLERANCE`], each disc
    /// probability inside it to [`NESTED_DISK_TOLERANCE`].
    Report,
    /// The objective's search (ranking candidates): to [`SEARCH_TOLERANCE`], a hundredth of
    /// what 10⁶ throws resolve; the chosen plan is then forecast at [`Accuracy::Report`].
    Search,
}

/// Absolute tolerance (probability) of the bat integral and of each disc probability in it at
/// [`Accuracy::Search`]: 1e-5 is a hundredth of what 10⁶ throws resolve (1e-3); candidates this
/// close are alike to any experiment.
pub const SEARCH_TOLERANCE: f64 = 1e-5;

/// The success and hit probabilities of linearised outputs `(m_x, m_y, a)` ~ N(`mean`,
/// `cov3`) (m, m²): `P(‖m‖ < r, l₂ < a ≤ l₂ + l_b)` and `P(l₂ < a ≤ l₂ + l_b)`, to `accuracy`.
pub(crate) fn outcome_probabilities(
    mean: &SVector<f64, 3>,
    cov3: &nalgebra::Matrix3<f64>,
    arm: &crate::arm::ArmParams,
    r: f64,
    accuracy: Accuracy,
) -> (f64, f64) {
    outcome_probabilities_within(mean, cov3, (arm.l2, arm.l2 + arm.lb), r, accuracy)
}

/// [`outcome_probabilities`] with `a` in `interval` (m; its ends may be infinite):
/// `P(‖m‖ < r, a ∈ interval)` and `P(a ∈ interval)`.
fn outcome_probabilities_within(
    mean: &SVector<f64, 3>,
    cov3: &nalgebra::Matrix3<f64>,
    interval: (f64, f64),
    r: f64,
    accuracy: Accuracy,
) -> (f64, f64) {
    let (outer_tolerance, disk_tolerance) = match accuracy {
        Accuracy::Report => (BAT_INTEGRAL_TOLERANCE, NESTED_DISK_TOLERANCE),
        Accuracy::Search => (SEARCH_TOLERANCE, SEARCH_TOLERANCE),
    };
    let landing_covariance = cov3.fixed_view::<2, 2>(0, 0).into_owned();
    let (a_mean, a_var) = (mean[2], cov3[(2, 2)].max(0.0));
    let a_std = a_var.sqrt();
    let (lo, hi) = interval;
    let miss = [mean[0], mean[1]];
    let m2 = |m: &Matrix2<f64>| [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]];
    let hit_probability = normal_interval(a_mean, a_std, lo, hi);
    let inside_bat =
        a_mean - BAT_INSIDE_SIGMAS * a_std > lo && a_mean + BAT_INSIDE_SIGMAS * a_std <= hi;
    if a_std == 0.0 || inside_bat {
        let disk = match accuracy {
            Accuracy::Report => disk_probability(miss, m2(&landing_covariance), r),
            Accuracy::Search => {
                disk_probability_within(miss, m2(&landing_covariance), r, disk_tolerance)
            }
        };
        return (hit_probability * disk, hit_probability);
    }
    // m | a ~ N(m̄ + β (a − ā), Σ_m − β βᵀ σ_a²), β = Σ_ma / σ_a².
    let beta = [cov3[(0, 2)] / a_var, cov3[(1, 2)] / a_var];
    let mut conditional = landing_covariance;
    for i in 0..2 {
        for j in 0..2 {
            conditional[(i, j)] -= beta[i] * beta[j] * a_var;
        }
    }
    let cond = m2(&conditional);
    let density = |a: f64| {
        let z = (a - a_mean) / a_std;
        (-0.5 * z * z).exp() / (a_std * (2.0 * std::f64::consts::PI).sqrt())
    };
    let window = (
        lo.max(a_mean - BAT_TAIL_SIGMAS * a_std),
        hi.min(a_mean + BAT_TAIL_SIGMAS * a_std),
    );
    let success = adaptive_gauss_kronrod(
        |a| {
            let shift = a - a_mean;
            let m = [miss[0] + beta[0] * shift, miss[1] + beta[1] * shift];
            density(a) * disk_probability_within(m, cond, r, disk_tolerance)
        },
        window.0,
        window.1,
        outer_tolerance,
    )
    .clamp(0.0, 1.0);
    (success, hit_probability)
}

/// An end of the bat whose share of the contact's distribution is below this (probability)
/// is left out of the success probability: its success is at most its share, and 1e-10 is
/// below [`BAT_INTEGRAL_TOLERANCE`] and a tenth of [`SEARCH_TOLERANCE`]'s millionth.
const END_MASS_FLOOR: f64 = 1e-10;

/// The success and face-hit probabilities at one linearisation point `x0` (sources'
/// covariance `sigma` about it) over the contact's modes: `P(‖m‖ < r, on the face)` from the
/// face's linearised outputs (`mean`, `jac`, `cov3`: [`linearise_at`] there) plus, for a
/// polygon, each end's `P(‖m_end‖ < r, a past the end)` ([`end_success`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn mode_probabilities(
    model: &ForwardModel,
    x0: &[f64; SOURCES],
    sigma: &SMatrix<f64, SOURCES, SOURCES>,
    mean: &SVector<f64, 3>,
    jac: &SMatrix<f64, 3, SOURCES>,
    cov3: &nalgebra::Matrix3<f64>,
    r: f64,
    accuracy: Accuracy,
) -> (f64, f64) {
    let (face, hit) = outcome_probabilities(mean, cov3, &model.arm, r, accuracy);
    let ends: f64 = BatEnd::BOTH
        .iter()
        .map(|&end| end_success(model, x0, sigma, mean, jac, end, r, accuracy))
        .sum();
    ((face + ends).clamp(0.0, 1.0), hit)
}

/// The success through `end` of the bat: the face's contact distance `a` (linearised: `mean`,
/// `jac` at `x0`) falls past the end, and then the end's corner meets the polygon's edge
/// ([`ForwardModel::end_contact`]) and sends it within `r`. The end's landing `m_e` is
/// linearised about `x_e = E[x | a past the end]` (where that mode happens; Gaussian
/// conditioning on the truncated `a`), referred back to `x0`, and integrated jointly with the
/// face's `a` over the region past the end, as the face's probability over the bat. 0 for an
/// ellipse, or when the end passes beside the polygon or has no impact.
#[allow(clippy::too_many_arguments)]
fn end_success(
    model: &ForwardModel,
    x0: &[f64; SOURCES],
    sigma: &SMatrix<f64, SOURCES, SOURCES>,
    mean: &SVector<f64, 3>,
    jac: &SMatrix<f64, 3, SOURCES>,
    end: BatEnd,
    r: f64,
    accuracy: Accuracy,
) -> f64 {
    if model.vertices.is_empty() {
        return 0.0;
    }
    let g: SVector<f64, SOURCES> = jac.row(2).transpose();
    let sg = sigma * g;
    let a_var = g.dot(&sg);
    let (a_mean, a_std) = (mean[2], a_var.max(0.0).sqrt());
    let at = end.distance(&model.arm);
    let region = match end {
        BatEnd::Tip => (at, f64::INFINITY),
        BatEnd::Base => (f64::NEG_INFINITY, at),
    };
    let mass = normal_interval(a_mean, a_std, region.0, region.1);
    if mass < END_MASS_FLOOR || a_std == 0.0 {
        return 0.0;
    }
    // E[a | a past the end] of the truncated normal, then x's conditional mean there.
    let z = (at - a_mean) / a_std;
    let phi = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let a_end = match end {
        BatEnd::Tip => a_mean + a_std * phi / mass,
        BatEnd::Base => a_mean - a_std * phi / mass,
    };
    let shift = sg * ((a_end - a_mean) / a_var);
    let x_end: [f64; SOURCES] = std::array::from_fn(|k| x0[k] + shift[k]);
    let Some(contact) = model.end_contact(&x_end, end) else {
        return 0.0;
    };
    let mut at_end = model.clone();
    at_end.contact = contact;
    let Some((m_end, j_end)) = linearise_at(&at_end, &x_end) else {
        return 0.0;
    };
    // m_e(x) ≈ m_e(x_e) + J_e (x − x_e), with the face's a beside it.
    let mut jac3 = j_end;
    jac3.set_row(2, &jac.row(2));
    let back = j_end.fixed_view::<2, SOURCES>(0, 0) * shift;
    let mean3 = SVector::<f64, 3>::new(m_end[0] - back[0], m_end[1] - back[1], a_mean);
    let cov3 = jac3 * sigma * jac3.transpose();
    let cov3 = (cov3 + cov3.transpose()) * 0.5;
    outcome_probabilities_within(&mean3, &cov3, region, r, accuracy).0
}

/// Propagate `uncertainty` through `plan`: the landing covariance and the success
/// probability. `None` when the believed model has no impact at the plan (the bodies do not
/// approach, or the flight has no closest approach).
pub fn forecast(problem: &Problem, plan: &Plan, uncertainty: &Uncertainty) -> Option<Forecast> {
    forecast_with(problem, plan, uncertainty, Accuracy::Report)
}

/// [`forecast`] with the probability integrated to `accuracy`.
pub fn forecast_with(
    problem: &Problem,
    plan: &Plan,
    uncertainty: &Uncertainty,
    accuracy: Accuracy,
) -> Option<Forecast> {
    forecast_by(problem, plan, uncertainty, accuracy, NodeRule::Every)
}

/// [`forecast`] as the robot's loop makes it (`batting::robot`, so `batting trials`, `trial`
/// and `serve` alike): a polygon's angle quadrature by [`NodeRule::ByWeight`], its
/// probabilities within 5e-5 of [`forecast`]'s (README "Trials throughput"); an ellipse's
/// forecast is [`forecast`]'s. `batting plan` reports [`forecast`].
pub fn forecast_in_loop(
    problem: &Problem,
    plan: &Plan,
    uncertainty: &Uncertainty,
) -> Option<Forecast> {
    forecast_by(
        problem,
        plan,
        uncertainty,
        Accuracy::Report,
        NodeRule::ByWeight,
    )
}

/// [`forecast_with`] with a polygon's angle quadrature by `rule`.
fn forecast_by(
    problem: &Problem,
    plan: &Plan,
    uncertainty: &Uncertainty,
    accuracy: Accuracy,
    rule: NodeRule,
) -> Option<Forecast> {
    let model = forward_model(problem, plan, &uncertainty.belief);
    let at_zero = linearise(&model)?;
    let (mean, jac) = at_zero;
    let sigma = uncertainty.source_covariance();
    let cov3 = jac * sigma * jac.transpose();
    let cov3 = (cov3 + cov3.transpose()) * 0.5;
    let r = uncertainty.success_radius;
    let (a_mean, a_std) = (mean[2], cov3[(2, 2)].max(0.0).sqrt());
    let (success_probability, hit_probability, landing_covariance) = match angle::integrate_angle(
        problem,
        plan,
        (&model, &at_zero),
        &sigma,
        r,
        accuracy,
        rule,
    ) {
        Some(mix) => (
            mix.success_probability,
            mix.hit_probability,
            mix.landing_covariance,
        ),
        None => {
            let x0 = [0.0; SOURCES];
            let (p, h) = mode_probabilities(&model, &x0, &sigma, &mean, &jac, &cov3, r, accuracy);
            (p, h, cov3.fixed_view::<2, 2>(0, 0).into_owned())
        }
    };
    let mut variance_by_source = [0.0; SOURCES];
    for (k, v) in variance_by_source.iter_mut().enumerate() {
        *v = (jac[(0, k)].powi(2) + jac[(1, k)].powi(2)) * sigma[(k, k)];
    }
    Some(Forecast {
        success_probability,
        hit_probability,
        landing_covariance,
        mean_miss: Vec2::new(mean[0], mean[1]),
        bat_distance: a_mean,
        bat_distance_std: a_std,
        jacobian: jac.fixed_view::<2, SOURCES>(0, 0).into_owned(),
        bat_jacobian: jac.row(2).transpose(),
        variance_by_source,
        success_radius: r,
        object_covariance: uncertainty.object_covariance,
    })
}
