//! Executing the commanded swing: the arm follows the bang-coast reference of
//! [`batting::motion::swing_state`] imperfectly.
//!
//! Three modes ([`TrackingMode`]):
//! * **`Dynamics`** (default). The true arm obeys `M(θ)θ̈ + C(θ, θ̇)θ̇ + G(θ) = τ`
//!   ([`ArmParams::mass_matrix`], [`ArmParams::coriolis_torque`], [`ArmParams::gravity_torque`]),
//!   integrated by RK4 with step [`TrackingSettings::step`]. The controller is computed torque
//!   with PD feedback,
//!   `τ = M̂(θ)(θ̈_r + K_d(θ̇_r − θ̇) + K_p(θ_r − θ)) + Ĉ(θ, θ̇)θ̇ + Ĝ(θ) + b`,
//!   with `K_p = ω_n²`, `K_d = 2ω_n` (critically damped, natural frequencies
//!   [`TrackingSettings::bandwidth`]), clamped to [`TrackingSettings::torque_limits`]. The
//!   hatted model is the nominal arm; the **true** arm's masses, centre-of-mass distances and
//!   inertias differ from it by independent relative errors drawn per trial, Gaussian with
//!   standard deviation [`TrackingSettings::model_error`] (times the noise scale). `b` is the
//!   holding torque the (slow) integral action has settled to while the arm rested at `θ⁰`, so
//!   the swing starts exactly at rest at `θ⁰`. Tracking errors then come from the mismatch of
//!   the feed-forward, largest after the acceleration switches; the defaults are calibrated so
//!   that the errors at the impact are of the sizes the paper measured (Sec. V) for joint 2 and
//!   for joint 1's velocity (joint 1's angle error comes out smaller), see
//!   [`TrackingSettings::model_error`]. RK4 steps are split at the reference's acceleration
//!   switches, so an exact model tracks to 10⁻¹⁰ rad.
//! * **`ErrorModel`**: the executed state is the reference plus a smooth Gaussian error
//!   `e_k(t) = a_k cos Ω_k t + b_k sin Ω_k t`, `a_k, b_k ~ N(0, σ_k²)`, so `e_k(t) ~ N(0, σ_k²)`
//!   and `ė_k(t) ~ N(0, (Ω_k σ_k)²)` at every instant. The paper's "within" sizes (joint angles
//!   0.0026 and 0.016 rad, velocities 0.012 and 0.065 rad/s) are read as 95 % bounds:
//!   `σ_k = bound/2` and `Ω_k = velocity bound / angle bound`.
//! * **`Exact`**: the reference itself (what `--noise none` gives in every mode).

use batting::arm::ArmParams;
use batting::error::{non_negative, positive, BattingError};
use batting::motion::{swing_state, SwingSegment, SwingTiming};
use nalgebra::{Matrix2, Vector2};
use rand::RngExt;
use rand_distr::StandardNormal;
use serde::Serialize;

/// How the arm executes its swing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackingMode {
    /// Arm dynamics under a computed-torque PD controller with a mismatched model. Default.
    Dynamics,
    /// The reference plus a Gaussian error of the paper's sizes.
    ErrorModel,
    /// The reference exactly.
    Exact,
}

impl TrackingMode {
    /// The name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            TrackingMode::Dynamics => "dynamics",
            TrackingMode::ErrorModel => "error_model",
            TrackingMode::Exact => "exact",
        }
    }
}

/// Settings of the arm's execution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingSettings {
    /// The mode. Default [`TrackingMode::Dynamics`].
    pub mode: TrackingMode,
    /// `ErrorModel`: 95 % bounds of the joint-angle errors (rad). Default (0.0026, 0.016), Sec. V.
    pub angle_error: [f64; 2],
    /// `ErrorModel`: 95 % bounds of the joint-velocity errors (rad/s). Default (0.012, 0.065), Sec. V.
    pub velocity_error: [f64; 2],
    /// `Dynamics`: relative standard deviation of each true mass property (m₁, m₂, m_b, d₁, d₂,
    /// d_b, σ₁, σ₂, σ_b) from the controller's model (unitless). Default 0.08, calibrated with
    /// the default bandwidth on the swings planned for the built-in ping-pong and hexagon
    /// throws: the 95th percentiles of the errors at the hit are then (0.0007, 0.016) rad and
    /// (0.012, 0.064) rad/s against the paper's (0.0026, 0.016) and (0.012, 0.065). Joint 1's
    /// angle error is 3.7 times smaller than the paper's: with one controller, its velocity
    /// and angle errors cannot both match (the paper's ratio of 4.6 /s would need a loop far
    /// too slow for the swing). Test `dynamics_errors_have_the_papers_sizes` checks this.
    pub model_error: f64,
    /// `Dynamics`: natural frequency ω_n of each joint's closed loop (rad/s). Default (25, 11),
    /// chosen with `model_error` for the paper's error sizes.
    pub bandwidth: [f64; 2],
    /// `Dynamics`: joint torque limits `|τ_k| ≤ limit` (N·m). Default (60, 25): above what the
    /// planned swings need (at most about 40 and 12 N·m, gravity included), so the limits bind
    /// only for swings near the acceleration limits with a large model error.
    pub torque_limits: [f64; 2],
    /// `Dynamics`: RK4 step and sample spacing (s). Default 0.25 ms (ω_n · step ≤ 0.006).
    pub step: f64,
}

impl Default for TrackingSettings {
    fn default() -> Self {
        TrackingSettings {
            mode: TrackingMode::Dynamics,
            angle_error: [0.0026, 0.016],
            velocity_error: [0.012, 0.065],
            model_error: 0.08,
            bandwidth: [25.0, 11.0],
            torque_limits: [60.0, 25.0],
            step: 2.5e-4,
        }
    }
}

/// The largest relative model error drawn: a property off by more than half would no longer be
/// the same arm (and could make the true mass matrix singular).
const MAX_RELATIVE_MODEL_ERROR: f64 = 0.5;

impl TrackingSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<(), BattingError> {
        for k in 0..2 {
            non_negative(&format!("tracking.angle_error[{k}]"), self.angle_error[k])?;
            non_negative(
                &format!("tracking.velocity_error[{k}]"),
                self.velocity_error[k],
            )?;
            positive(&format!("tracking.bandwidth[{k}]"), self.bandwidth[k])?;
            positive(
                &format!("tracking.torque_limits[{k}]"),
                self.torque_limits[k],
            )?;
        }
        non_negative("tracking.model_error", self.model_error)?;
        positive("tracking.step", self.step)?;
        if self.step > 0.005 || self.step * self.bandwidth[0].max(self.bandwidth[1]) > 0.5 {
            return Err(BattingError::field(
                "tracking.step",
                "must be at most 5 ms and at most 0.5/bandwidth for a stable integration",
            ));
        }
        Ok(())
    }
}

/// A swing to execute: the reference is `swing_state(initial, timing, t − start)` until the
/// first takeover, then each takeover's swing from its time on (replanning during the swing).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Command {
    /// When the joints start moving (s).
    pub start: f64,
    /// Initial pose θ⁰ (rad).
    pub initial: [f64; 2],
    /// The swing timings.
    pub timing: SwingTiming,
    /// Swings adopted after the joints began moving, each taking over from the commanded state
    /// at its `from.time` (ascending); empty without replanning during the swing.
    pub takeovers: Vec<SwingSegment>,
}

impl Command {
    /// One swing from rest at `initial` (rad), starting at `start` (s).
    pub fn swing(start: f64, initial: [f64; 2], timing: SwingTiming) -> Self {
        Command {
            start,
            initial,
            timing,
            takeovers: Vec::new(),
        }
    }

    /// Reference angles, velocities and accelerations at time `t` (rad, rad/s, rad/s²).
    pub fn reference(&self, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        match self.takeovers.iter().rev().find(|s| s.from.time <= t) {
            Some(s) => s.state_at(t),
            None => swing_state(self.initial, &self.timing, t - self.start),
        }
    }

    /// Where the reference's acceleration jumps after `start` (s): the ends of the first swing's
    /// speed changes, then each takeover's time and its speed change's start and ends.
    fn switches(&self) -> Vec<f64> {
        let mut at = vec![self.start + self.timing.tau1, self.start + self.timing.tau2];
        for s in &self.takeovers {
            let m = s.motion_start;
            at.extend([s.from.time, m, m + s.timing.tau1, m + s.timing.tau2]);
        }
        at
    }

    /// `|θ̇_k|` of the reference at its largest up to `end` (s): within one swing a joint's
    /// speed runs monotonically from its start speed to its hit speed (no reversal), so the
    /// largest is at `end` or at a takeover.
    fn max_reference_speed(&self, end: f64) -> [f64; 2] {
        let mut m = [0.0f64; 2];
        let times = self
            .takeovers
            .iter()
            .map(|s| s.from.time)
            .filter(|&t| t < end);
        for t in times.chain(std::iter::once(end.max(self.start))) {
            let (_, w, _) = self.reference(t);
            m = [m[0].max(w[0].abs()), m[1].max(w[1].abs())];
        }
        m
    }
}

/// The executed arm motion over `[start, end]`; at rest at θ⁰ before `start`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmMotion {
    /// The command.
    pub command: Command,
    /// End of the simulated span (s); past it the motion is extrapolated by the reference
    /// (Exact, ErrorModel) or by coasting from the last sample (Dynamics).
    pub end: f64,
    /// How the motion is represented.
    pub kind: MotionKind,
}

/// The representation of an executed motion.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionKind {
    /// The reference exactly.
    Exact,
    /// Reference plus `e_k(t) = a_k cos Ω_k t + b_k sin Ω_k t` (rad).
    ErrorModel {
        /// `a_k` (rad).
        cos: [f64; 2],
        /// `b_k` (rad) (or the constant velocity error when the angle error is 0, rad/s).
        sin: [f64; 2],
        /// `Ω_k` (rad/s).
        omega: [f64; 2],
    },
    /// Samples of the integrated dynamics every `step` from the command's start.
    Sampled {
        /// Sample spacing (s).
        step: f64,
        /// Joint angles (rad).
        theta: Vec<[f64; 2]>,
        /// Joint velocities (rad/s).
        theta_dot: Vec<[f64; 2]>,
        /// Applied (clamped) joint torques (N·m).
        torque: Vec<[f64; 2]>,
        /// Samples at which a torque limit bound.
        saturated_steps: usize,
        /// Relative errors of the true arm's (m₁, m₂, m_b, d₁, d₂, d_b, σ₁, σ₂, σ_b).
        model_errors: [f64; 9],
    },
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

impl ArmMotion {
    /// Executed joint angles and velocities at time `t` (rad, rad/s).
    pub fn state_at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        match &self.kind {
            MotionKind::Exact => {
                let (q, w, _) = self.command.reference(t);
                (q, w)
            }
            MotionKind::ErrorModel { cos, sin, omega } => {
                let (q, w, _) = self.command.reference(t);
                let mut e = [0.0; 2];
                let mut de = [0.0; 2];
                for k in 0..2 {
                    if omega[k] > 0.0 {
                        let (s, c) = (omega[k] * t).sin_cos();
                        e[k] = cos[k] * c + sin[k] * s;
                        de[k] = omega[k] * (-cos[k] * s + sin[k] * c);
                    } else {
                        de[k] = sin[k];
                    }
                }
                (add(q, e), add(w, de))
            }
            MotionKind::Sampled {
                step,
                theta,
                theta_dot,
                ..
            } => {
                let start = self.command.start;
                if t <= start {
                    return (self.command.initial, [0.0; 2]);
                }
                let last = theta.len() - 1;
                let rel = (t - start) / step;
                if !rel.is_finite() || rel >= last as f64 {
                    // Coast from the last sample.
                    let dt = t - (start + last as f64 * step);
                    let w = theta_dot[last];
                    return ([theta[last][0] + w[0] * dt, theta[last][1] + w[1] * dt], w);
                }
                let k = rel.floor() as usize;
                let s = rel - k as f64;
                let h = *step;
                // Cubic Hermite interpolation of the tracking error e = θ − θ_r from (e, ė) at
                // both samples, added to the reference: the reference's kinks at its
                // acceleration switches are then exact, and the error is smooth.
                let t0 = start + k as f64 * h;
                let (r0, rd0, _) = self.command.reference(t0);
                let (r1, rd1, _) = self.command.reference(t0 + h);
                let (rt, rdt, _) = self.command.reference(t);
                let (h00, h10, h01, h11) = (
                    2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                    s.powi(3) - 2.0 * s * s + s,
                    -2.0 * s.powi(3) + 3.0 * s * s,
                    s.powi(3) - s * s,
                );
                let (d00, d10, d01, d11) = (
                    (6.0 * s * s - 6.0 * s) / h,
                    3.0 * s * s - 4.0 * s + 1.0,
                    (-6.0 * s * s + 6.0 * s) / h,
                    3.0 * s * s - 2.0 * s,
                );
                let mut q = [0.0; 2];
                let mut w = [0.0; 2];
                for j in 0..2 {
                    let (p0, p1) = (theta[k][j] - r0[j], theta[k + 1][j] - r1[j]);
                    let (m0, m1) = (theta_dot[k][j] - rd0[j], theta_dot[k + 1][j] - rd1[j]);
                    q[j] = rt[j] + h00 * p0 + h10 * h * m0 + h01 * p1 + h11 * h * m1;
                    w[j] = rdt[j] + d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1;
                }
                (q, w)
            }
        }
    }

    /// An upper bound of `|θ̇_k|` over the whole motion (rad/s), for continuous collision
    /// detection.
    pub fn max_joint_speed(&self) -> [f64; 2] {
        let reference = self.command.max_reference_speed(self.end);
        match &self.kind {
            MotionKind::Exact => reference,
            MotionKind::ErrorModel { cos, sin, omega } => {
                let mut m = reference;
                for k in 0..2 {
                    let amp = if omega[k] > 0.0 {
                        omega[k] * (cos[k].hypot(sin[k]))
                    } else {
                        sin[k].abs()
                    };
                    m[k] += amp;
                }
                m
            }
            MotionKind::Sampled { theta_dot, .. } => {
                let mut m = [0.0f64; 2];
                for w in theta_dot {
                    m[0] = m[0].max(w[0].abs());
                    m[1] = m[1].max(w[1].abs());
                }
                // Between samples the velocity can exceed the sampled maximum only by what one
                // step of the acceleration limit adds; the reference bound covers the coast.
                [m[0].max(reference[0]) * 1.01, m[1].max(reference[1]) * 1.01]
            }
        }
    }

    /// Whether the arm followed its command exactly.
    pub fn is_exact(&self) -> bool {
        matches!(self.kind, MotionKind::Exact)
    }
}

/// The true arm: the nominal one with its mass properties scaled by `1 + errors[i]`.
fn perturbed_arm(arm: &ArmParams, errors: &[f64; 9]) -> ArmParams {
    let mut a = arm.clone();
    a.m1 *= 1.0 + errors[0];
    a.m2 *= 1.0 + errors[1];
    a.mb *= 1.0 + errors[2];
    a.d1 *= 1.0 + errors[3];
    a.d2 *= 1.0 + errors[4];
    a.db *= 1.0 + errors[5];
    a.sigma1 *= 1.0 + errors[6];
    a.sigma2 *= 1.0 + errors[7];
    a.sigmab *= 1.0 + errors[8];
    a
}

fn v(a: [f64; 2]) -> Vector2<f64> {
    Vector2::new(a[0], a[1])
}

/// Execute `command` on `arm` until `end` (s) under `settings` with the errors scaled by
/// `noise` (0: exact), drawing the random errors from `rng`.
pub fn execute<R: rand::Rng + ?Sized>(
    arm: &ArmParams,
    gravity: f64,
    command: Command,
    end: f64,
    settings: &TrackingSettings,
    noise: f64,
    rng: &mut R,
) -> ArmMotion {
    let mode = if noise == 0.0 {
        TrackingMode::Exact
    } else {
        settings.mode
    };
    let kind = match mode {
        TrackingMode::Exact => MotionKind::Exact,
        TrackingMode::ErrorModel => {
            let mut cos = [0.0; 2];
            let mut sin = [0.0; 2];
            let mut omega = [0.0; 2];
            for k in 0..2 {
                let sigma = 0.5 * settings.angle_error[k] * noise;
                let sigma_v = 0.5 * settings.velocity_error[k] * noise;
                let (na, nb): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
                if sigma > 0.0 {
                    omega[k] = sigma_v / sigma;
                    cos[k] = sigma * na;
                    sin[k] = sigma * nb;
                } else {
                    sin[k] = sigma_v * nb;
                }
            }
            MotionKind::ErrorModel { cos, sin, omega }
        }
        TrackingMode::Dynamics => {
            let mut errors = [0.0; 9];
            for e in errors.iter_mut() {
                let n: f64 = rng.sample(StandardNormal);
                *e = (settings.model_error * noise * n)
                    .clamp(-MAX_RELATIVE_MODEL_ERROR, MAX_RELATIVE_MODEL_ERROR);
            }
            simulate_dynamics(arm, gravity, &command, end, settings, errors)
        }
    };
    ArmMotion { command, end, kind }
}

/// A reference's angles, velocities and accelerations (rad, rad/s, rad/s²), as
/// [`Command::reference`] gives them.
type Reference = ([f64; 2], [f64; 2], [f64; 2]);

/// The joint trigonometric values the rigid-body terms use, computed once per state.
struct JointTrig {
    /// `cos θ₂`.
    c2: f64,
    /// `sin θ₂`.
    s2: f64,
    /// `cos θ₁`.
    c1: f64,
    /// `cos(θ₁ + θ₂)`.
    c12: f64,
}

impl JointTrig {
    fn new(q: [f64; 2]) -> Self {
        let (s2, c2) = q[1].sin_cos();
        JointTrig {
            c2,
            s2,
            c1: q[0].cos(),
            c12: (q[0] + q[1]).cos(),
        }
    }
}

/// [`ArmParams::mass_matrix`], [`ArmParams::coriolis_torque`] and
/// [`ArmParams::gravity_torque`] with the arm's constant sums taken out and the joint
/// trigonometry shared ([`JointTrig`]): the same floating-point operations in the same order,
/// so bitwise the same values (test `rigid_body_terms_are_the_arms_bitwise`), at three
/// trigonometric calls per state for the model and the true arm together instead of eight.
struct RigidBodyTerms {
    /// `σ₁' + m l₁² + s`, the constant part of `M₁₁` (kg·m²).
    m11: f64,
    /// `s = σ₂ + σ_b` (kg·m²).
    s: f64,
    /// `l₁ d` (kg·m²).
    l1d: f64,
    /// `g (m₁ d₁ + (m₂ + m_b) l₁)` (N·m).
    g1: f64,
    /// `g d` (N·m).
    g2: f64,
}

impl RigidBodyTerms {
    fn new(arm: &ArmParams, gravity: f64) -> Self {
        let (sigma1_joint, s, d, m) = arm.inertia_sums();
        RigidBodyTerms {
            m11: sigma1_joint + m * arm.l1 * arm.l1 + s,
            s,
            l1d: arm.l1 * d,
            g1: gravity * (arm.m1 * arm.d1 + (arm.m2 + arm.mb) * arm.l1),
            g2: gravity * d,
        }
    }

    fn mass_matrix(&self, trig: &JointTrig) -> Matrix2<f64> {
        let c = self.l1d * trig.c2;
        Matrix2::new(self.m11 + 2.0 * c, self.s + c, self.s + c, self.s)
    }

    fn coriolis_torque(&self, trig: &JointTrig, w: [f64; 2]) -> [f64; 2] {
        let h = self.l1d * trig.s2;
        let [w1, w2] = w;
        [-h * (2.0 * w1 * w2 + w2 * w2), h * w1 * w1]
    }

    fn gravity_torque(&self, trig: &JointTrig) -> [f64; 2] {
        let g2 = self.g2 * trig.c12;
        [self.g1 * trig.c1 + g2, g2]
    }
}

/// The computed-torque controller of the `Dynamics` mode (module doc): PD feedback on the
/// reference through the model arm's rigid-body terms, plus the settled holding bias `b`,
/// clamped to the torque limits.
struct ComputedTorque<'a> {
    /// The commanded reference.
    command: &'a Command,
    /// The model arm's rigid-body terms (the hatted `M̂`, `Ĉ`, `Ĝ`).
    model: RigidBodyTerms,
    /// Proportional gains `K_p = ω_n²` (1/s²).
    kp: [f64; 2],
    /// Derivative gains `K_d = 2ω_n` (1/s).
    kd: [f64; 2],
    /// Torque limits per joint (N·m).
    limits: [f64; 2],
    /// Settled holding torque at θ⁰: the true gravity torque minus the model's (N·m).
    bias: [f64; 2],
}

impl<'a> ComputedTorque<'a> {
    /// The controller of `model` tracking `command`, with the bias that holds `truth` at θ⁰.
    fn new(
        model: &ArmParams,
        truth: &ArmParams,
        gravity: f64,
        command: &'a Command,
        settings: &TrackingSettings,
    ) -> Self {
        let g_true0 = truth.gravity_torque(command.initial, gravity);
        let g_model0 = model.gravity_torque(command.initial, gravity);
        ComputedTorque {
            command,
            model: RigidBodyTerms::new(model, gravity),
            kp: [
                settings.bandwidth[0] * settings.bandwidth[0],
                settings.bandwidth[1] * settings.bandwidth[1],
            ],
            kd: [2.0 * settings.bandwidth[0], 2.0 * settings.bandwidth[1]],
            limits: settings.torque_limits,
            bias: [g_true0[0] - g_model0[0], g_true0[1] - g_model0[1]],
        }
    }

    /// The clamped torque (N·m) at time `t` (s) in state `q` (rad), `w` (rad/s), and whether
    /// the clamp changed it.
    fn torque(&self, t: f64, q: [f64; 2], w: [f64; 2], trig: &JointTrig) -> ([f64; 2], bool) {
        self.torque_to(self.command.reference(t), q, w, trig)
    }

    /// [`ComputedTorque::torque`] with the reference `(θ_r, θ̇_r, θ̈_r)` (rad, rad/s, rad/s²)
    /// already evaluated, for stages that share a time.
    fn torque_to(
        &self,
        reference: Reference,
        q: [f64; 2],
        w: [f64; 2],
        trig: &JointTrig,
    ) -> ([f64; 2], bool) {
        let (kp, kd) = (self.kp, self.kd);
        let (qr, wr, ar) = reference;
        let a_cmd = v([
            ar[0] + kd[0] * (wr[0] - w[0]) + kp[0] * (qr[0] - q[0]),
            ar[1] + kd[1] * (wr[1] - w[1]) + kp[1] * (qr[1] - q[1]),
        ]);
        let tau = self.model.mass_matrix(trig) * a_cmd
            + v(self.model.coriolis_torque(trig, w))
            + v(self.model.gravity_torque(trig))
            + v(self.bias);
        let limits = self.limits;
        let clamped = [
            tau.x.clamp(-limits[0], limits[0]),
            tau.y.clamp(-limits[1], limits[1]),
        ];
        (clamped, clamped[0] != tau.x || clamped[1] != tau.y)
    }
}

/// The closed loop of the `Dynamics` mode: the true arm driven by the controller, integrated
/// by RK4 split at the reference's acceleration switches.
struct ClosedLoop<'a> {
    /// The controller (what the robot computes).
    controller: ComputedTorque<'a>,
    /// The true arm's rigid-body terms (what the joints obey).
    truth: RigidBodyTerms,
    /// Where the reference's acceleration jumps (s), ascending.
    switches: Vec<f64>,
}

/// `q + d s`, componentwise.
fn axpy(q: [f64; 2], d: [f64; 2], s: f64) -> [f64; 2] {
    [q[0] + d[0] * s, q[1] + d[1] * s]
}

impl ClosedLoop<'_> {
    /// The true arm's joint accelerations (rad/s²) under torque `tau` (N·m):
    /// `θ̈ = M(θ)⁻¹ (τ − C(θ, θ̇)θ̇ − G(θ))`, zero where `M` is singular.
    fn acceleration(&self, w: [f64; 2], tau: [f64; 2], trig: &JointTrig) -> [f64; 2] {
        let m: Matrix2<f64> = self.truth.mass_matrix(trig);
        let rhs =
            v(tau) - v(self.truth.coriolis_torque(trig, w)) - v(self.truth.gravity_torque(trig));
        let a = m
            .try_inverse()
            .map(|mi| mi * rhs)
            .unwrap_or_else(Vector2::zeros);
        [a.x, a.y]
    }

    /// The state's derivative `(θ̇, θ̈)` at time `t` (s) with the controller evaluated there
    /// (continuous control), `trig` being `q`'s.
    fn derivative_with(
        &self,
        t: f64,
        q: [f64; 2],
        w: [f64; 2],
        trig: &JointTrig,
    ) -> ([f64; 2], [f64; 2]) {
        let (tau, _) = self.controller.torque(t, q, w, trig);
        (w, self.acceleration(w, tau, trig))
    }

    /// [`ClosedLoop::derivative_with`] with `q`'s own trigonometry.
    fn derivative(&self, t: f64, q: [f64; 2], w: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        self.derivative_with(t, q, w, &JointTrig::new(q))
    }

    /// [`ClosedLoop::derivative`] with the reference at its time already evaluated.
    fn derivative_to(
        &self,
        reference: Reference,
        q: [f64; 2],
        w: [f64; 2],
    ) -> ([f64; 2], [f64; 2]) {
        let trig = JointTrig::new(q);
        let (tau, _) = self.controller.torque_to(reference, q, w, &trig);
        (w, self.acceleration(w, tau, &trig))
    }

    /// One classical RK4 step of length `h` (s) from time `t` on `(q, w)`, `trig` being `q`'s.
    /// The end stages are evaluated a hair inside the sub-step, so that at a switch each side
    /// sees its own phase of the reference (swing_state is right-continuous only in the
    /// coasting phase); a shift of 10⁻⁹ of a step changes nothing else measurably.
    fn rk4(&self, t: f64, q: &mut [f64; 2], w: &mut [f64; 2], h: f64, trig: &JointTrig) {
        let inside = h * 1e-9;
        let (k1q, k1w) = self.derivative_with(t + inside, *q, *w, trig);
        // The two midpoint stages share the reference at t + h/2.
        let mid = self.controller.command.reference(t + h / 2.0);
        let (k2q, k2w) = self.derivative_to(mid, axpy(*q, k1q, h / 2.0), axpy(*w, k1w, h / 2.0));
        let (k3q, k3w) = self.derivative_to(mid, axpy(*q, k2q, h / 2.0), axpy(*w, k2w, h / 2.0));
        let (k4q, k4w) = self.derivative(t + h - inside, axpy(*q, k3q, h), axpy(*w, k3w, h));
        for j in 0..2 {
            q[j] += h / 6.0 * (k1q[j] + 2.0 * k2q[j] + 2.0 * k3q[j] + k4q[j]);
            w[j] += h / 6.0 * (k1w[j] + 2.0 * k2w[j] + 2.0 * k3w[j] + k4w[j]);
        }
    }

    /// Advance `(q, w)` from `t` to `t_next` (s): one RK4 sub-step between consecutive
    /// acceleration switches inside the step, so that each integrates a smooth right-hand
    /// side. `trig0` is `q`'s trigonometry at `t` (the sample's, shared with the first stage).
    fn advance(&self, t: f64, t_next: f64, q: &mut [f64; 2], w: &mut [f64; 2], trig0: JointTrig) {
        // `switches` is sorted once, so the cuts inside this step come in order without a
        // per-step allocation.
        let cuts = self
            .switches
            .iter()
            .copied()
            .filter(|&c| c > t && c < t_next);
        let mut t0 = t;
        let mut first = Some(trig0);
        for c in cuts.chain(std::iter::once(t_next)) {
            let trig = first.take().unwrap_or_else(|| JointTrig::new(*q));
            self.rk4(t0, q, w, c - t0, &trig);
            t0 = c;
        }
    }
}

/// The sampled time series of the `Dynamics` mode, one entry per step from the start.
struct DynamicsSamples {
    /// Joint angles (rad).
    theta: Vec<[f64; 2]>,
    /// Joint velocities (rad/s).
    theta_dot: Vec<[f64; 2]>,
    /// Applied (clamped) torques (N·m).
    torque: Vec<[f64; 2]>,
    /// How many samples' torque was clamped.
    saturated_steps: usize,
}

impl DynamicsSamples {
    /// Room for `n` samples.
    fn with_capacity(n: usize) -> Self {
        DynamicsSamples {
            theta: Vec::with_capacity(n),
            theta_dot: Vec::with_capacity(n),
            torque: Vec::with_capacity(n),
            saturated_steps: 0,
        }
    }

    /// Record the state `(q, w)` and the torque `tau` applied there (`saturated`: clamped).
    fn push(&mut self, q: [f64; 2], w: [f64; 2], tau: [f64; 2], saturated: bool) {
        self.theta.push(q);
        self.theta_dot.push(w);
        self.torque.push(tau);
        if saturated {
            self.saturated_steps += 1;
        }
    }

    /// The motion of these samples, `step` (s) apart, of an arm with `model_errors`.
    fn into_motion(self, step: f64, model_errors: [f64; 9]) -> MotionKind {
        MotionKind::Sampled {
            step,
            theta: self.theta,
            theta_dot: self.theta_dot,
            torque: self.torque,
            saturated_steps: self.saturated_steps,
            model_errors,
        }
    }
}

/// Integrate the true arm under the controller (the `Dynamics` mode): from rest at θ⁰ at the
/// command's start, one sample per [`TrackingSettings::step`] until `end` (s), the true arm
/// being `model` with its mass properties scaled by `1 + model_errors[i]`.
pub fn simulate_dynamics(
    model: &ArmParams,
    gravity: f64,
    command: &Command,
    end: f64,
    settings: &TrackingSettings,
    model_errors: [f64; 9],
) -> MotionKind {
    let truth = perturbed_arm(model, &model_errors);
    let h = settings.step;
    let mut switches = command.switches();
    switches.sort_by(|a, b| a.total_cmp(b));
    let closed = ClosedLoop {
        controller: ComputedTorque::new(model, &truth, gravity, command, settings),
        truth: RigidBodyTerms::new(&truth, gravity),
        switches,
    };
    let steps = (((end - command.start) / h).ceil().max(1.0) as usize).min(1_000_000);
    let mut samples = DynamicsSamples::with_capacity(steps + 1);
    let mut q = command.initial;
    let mut w = [0.0; 2];
    let mut t = command.start;
    for k in 0..=steps {
        // The sample's trigonometry is also the first RK4 stage's (the same state).
        let trig0 = JointTrig::new(q);
        let (tau0, saturated) = closed.controller.torque(t, q, w, &trig0);
        samples.push(q, w, tau0, saturated);
        if k == steps {
            break;
        }
        let t_next = command.start + (k + 1) as f64 * h;
        closed.advance(t, t_next, &mut q, &mut w, trig0);
        t = t_next;
    }
    samples.into_motion(h, model_errors)
}

#[cfg(test)]
mod tests {
    use super::*;
    use batting::motion::{SwingProblem, VelocityLine};
    use rand::SeedableRng;

    fn hexagon_command() -> Command {
        let arm = ArmParams::default();
        let line = VelocityLine {
            lambda1: -4.769,
            lambda2: 0.0,
        };
        let swing = SwingProblem::new(&arm, [-0.052, 2.163], line, 0.3 - 0.0052);
        Command::swing(0.1, arm.initial_angles, swing.timing(-0.352).unwrap())
    }

    #[test]
    fn rigid_body_terms_are_the_arms_bitwise() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for about_com in [false, true] {
            let mut arm = ArmParams {
                sigma1_about_com: about_com,
                ..ArmParams::default()
            };
            let mut errors = [0.0; 9];
            for e in errors.iter_mut() {
                *e = 0.2 * (rng.random::<f64>() - 0.5);
            }
            arm = perturbed_arm(&arm, &errors);
            let terms = RigidBodyTerms::new(&arm, 9.81);
            for _ in 0..200 {
                let q = [
                    6.0 * rng.random::<f64>() - 3.0,
                    6.0 * rng.random::<f64>() - 3.0,
                ];
                let w = [
                    40.0 * rng.random::<f64>() - 20.0,
                    40.0 * rng.random::<f64>() - 20.0,
                ];
                let trig = JointTrig::new(q);
                assert_eq!(terms.mass_matrix(&trig), arm.mass_matrix(q[1]));
                assert_eq!(terms.coriolis_torque(&trig, w), arm.coriolis_torque(q, w));
                assert_eq!(terms.gravity_torque(&trig), arm.gravity_torque(q, 9.81));
            }
        }
    }

    #[test]
    fn dynamics_with_an_exact_model_track_the_reference() {
        let arm = ArmParams::default();
        let c = hexagon_command();
        let end = c.start + c.timing.tau + 0.05;
        let kind = simulate_dynamics(&arm, 9.8, &c, end, &TrackingSettings::default(), [0.0; 9]);
        let motion = ArmMotion {
            command: c.clone(),
            end,
            kind,
        };
        for k in 0..100 {
            let t = c.start + k as f64 * (end - c.start) / 99.0;
            let (q, w) = motion.state_at(t);
            let (qr, wr, _) = c.reference(t);
            for j in 0..2 {
                // Computed torque with the exact model: the error obeys ë + K_d ė + K_p e = 0
                // from rest, so it stays at the RK4 error (steps split at the switches).
                assert!((q[j] - qr[j]).abs() < 1e-10, "{t} {q:?} {qr:?}");
                assert!((w[j] - wr[j]).abs() < 1e-9, "{t} {w:?} {wr:?}");
            }
        }
    }

    #[test]
    fn dynamics_conserve_energy_without_torque() {
        // Sanity of the integration: the true arm's energy T + U changes by the work ∫τᵀθ̇ dt.
        let arm = ArmParams::default();
        let c = hexagon_command();
        let end = c.start + c.timing.tau;
        let s = TrackingSettings::default();
        let kind = simulate_dynamics(&arm, 9.8, &c, end, &s, [0.0; 9]);
        let MotionKind::Sampled {
            theta,
            theta_dot,
            torque,
            step,
            ..
        } = kind
        else {
            panic!()
        };
        let energy =
            |q: [f64; 2], w: [f64; 2]| arm.energy(q, w, 9.8, batting::arm::EnergyModel::Physical);
        let mut work = 0.0;
        for k in 0..theta.len() - 1 {
            let p0 = torque[k][0] * theta_dot[k][0] + torque[k][1] * theta_dot[k][1];
            let p1 =
                torque[k + 1][0] * theta_dot[k + 1][0] + torque[k + 1][1] * theta_dot[k + 1][1];
            work += 0.5 * (p0 + p1) * step;
        }
        let n = theta.len() - 1;
        let de = energy(theta[n], theta_dot[n]) - energy(theta[0], theta_dot[0]);
        assert!(
            (de - work).abs() < 2e-3 * (1.0 + work.abs()),
            "{de} vs {work}"
        );
    }

    #[test]
    fn model_error_produces_tracking_errors_that_scale_with_noise() {
        let arm = ArmParams::default();
        let c = hexagon_command();
        let end = c.start + c.timing.tau + 0.02;
        let s = TrackingSettings::default();
        let t_hit = c.start + c.timing.tau;
        let err = |noise: f64| {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
            let m = execute(&arm, 9.8, c.clone(), end, &s, noise, &mut rng);
            let (q, _) = m.state_at(t_hit);
            let (qr, _, _) = c.reference(t_hit);
            [(q[0] - qr[0]).abs(), (q[1] - qr[1]).abs()]
        };
        let (e1, e2) = (err(1.0), err(0.5));
        assert!(e1[0] + e1[1] > 1e-4, "{e1:?}");
        // Errors are nearly linear in the model error.
        for j in 0..2 {
            assert!((e2[j] / e1[j] - 0.5).abs() < 0.1, "{e1:?} {e2:?}");
        }
        assert_eq!(err(0.0), [0.0, 0.0]);
    }

    #[test]
    fn error_model_has_the_set_spread() {
        let arm = ArmParams::default();
        let c = hexagon_command();
        let s = TrackingSettings {
            mode: TrackingMode::ErrorModel,
            ..TrackingSettings::default()
        };
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        let n = 4000;
        let mut sum = [0.0; 4];
        for _ in 0..n {
            let m = execute(&arm, 9.8, c.clone(), 1.0, &s, 1.0, &mut rng);
            let (q, w) = m.state_at(0.4);
            let (qr, wr, _) = c.reference(0.4);
            sum[0] += (q[0] - qr[0]).powi(2);
            sum[1] += (q[1] - qr[1]).powi(2);
            sum[2] += (w[0] - wr[0]).powi(2);
            sum[3] += (w[1] - wr[1]).powi(2);
        }
        let want = [0.0013, 0.008, 0.006, 0.0325];
        for k in 0..4 {
            let sd = (sum[k] / n as f64).sqrt();
            assert!(
                (sd / want[k] - 1.0).abs() < 0.06,
                "{k}: {sd} vs {}",
                want[k]
            );
        }
    }
}
