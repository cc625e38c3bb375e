//! Motion estimation: an extended Kalman filter over the flying object's state (Sec. V,
//! Algorithm 1 lines 2-3).
//!
//! The paper feeds each camera frame into "an Extended Kalman Filter that models air drag and
//! lens distortion, and outputs an estimate of the object's position, velocity, orientation,
//! and angular velocity" (Sec. V); planning starts "when the estimate of the object's motion
//! converges enough" (Algorithm 1, line 3). This is that filter.
//!
//! **State** `x = (x, y, v_x, v_y, θ, ω)` (m, m, m/s, m/s, rad, rad/s) at the capture time of
//! the last frame. The angle is kept *unwrapped* (continuous, like [`ObjectState::angle`]), so
//! a spinning object's estimate never jumps by 2π; only errors and innovations are wrapped.
//!
//! **Process model.** `ṗ = v`, `v̇ = −g ŷ − k|v|v` ([`QuadraticDrag`]), `θ̇ = ω`, `ω̇ = 0`, plus
//! continuous white acceleration noise on `v̇` and `ω̇` ([`EkfSettings`]). The mean is
//! integrated by the same classical Runge-Kutta scheme as [`QuadraticDrag::propagate`] in steps
//! of at most [`PROPAGATION_STEP`], and the transition matrix by the same scheme applied to
//! the variational equation `Φ̇ = A(v) Φ` with the analytic drag Jacobian
//! `∂(−k|v|v)/∂v = −k(|v| I + v vᵀ/|v|)`; that is exactly the Jacobian of the discrete step.
//!
//! **Measurement model.** The camera's distorted projection of the centre,
//! [`Camera::project`] with Jacobian [`Camera::project_jacobian`], with noise
//! `camera.settings.pixel_noise` per axis; and, when present and `track_angle` is set, the
//! body angle with noise `camera.settings.angle_noise`, its innovation wrapped to `(−π, π]`.
//!
//! **Initialisation** from the first [`EkfSettings::init_frames`] frames: a batch
//! Gauss-Newton fit of position and velocity at the last of them to their *pixels* through the
//! full model (drag and distortion included; started from a linear ballistic fit of the
//! unprojected points), whose covariance is the inverse of the Gauss-Newton information; and a
//! linear least-squares fit of angle and spin to the unwrapped angles (with a weak prior on the
//! spin, [`ANGULAR_VELOCITY_PRIOR_STD`]). Both are the honest covariances of those fits.
//!
//! **Round objects** (`track_angle = false`): the angle states are not observed; they stay at
//! 0 with a prior (std π and [`ANGULAR_VELOCITY_PRIOR_STD`]), uncorrelated with the rest, and
//! are left out of [`Ekf::nees`] (4 degrees of freedom) and [`Ekf::converged`].

use crate::camera::{Camera, Measurement};
use crate::error::{finite, non_negative, positive, BattingError};
use crate::flight::{ObjectState, QuadraticDrag};
use crate::math::{wrap_angle, Vec2};
use nalgebra::{Matrix2, Matrix4, SMatrix, SVector, Vector4};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The filter's state vector `(x, y, v_x, v_y, θ, ω)` (m, m, m/s, m/s, rad, rad/s).
pub type StateVector = SVector<f64, 6>;
/// The filter's 6×6 state covariance (units of the state's products).
pub type Covariance = SMatrix<f64, 6, 6>;

/// Index of the angle in the state vector.
const ANGLE: usize = 4;
/// Index of the angular velocity in the state vector.
const SPIN: usize = 5;

/// Largest Runge-Kutta step of the filter's propagation (s). With drag `k ≈ 0.13 /m` at 5 m/s
/// the local RK4 error is below 1e-13 m per 2.5 ms step, so a frame interval (6.7 ms) takes 3
/// steps and a 0.5 s prediction agrees with a 1e-4 s integration to about 1e-11 m.
pub const PROPAGATION_STEP: f64 = 2.5e-3;
/// Prior standard deviation of the spin before any angle is seen (rad/s): hand throws spin at
/// a few tens of rad/s at most (the paper's examples: 10 rad/s).
pub const ANGULAR_VELOCITY_PRIOR_STD: f64 = 100.0;
/// Prior standard deviation of an angle that is never measured (rad): no knowledge.
pub const UNKNOWN_ANGLE_STD: f64 = PI;
/// The filter never assumes less pixel noise than this (px), so that exact sensing
/// (`pixel_noise = 0`) keeps the innovation covariance invertible; 1e-3 px is 3 µm here.
pub const MIN_PIXEL_STD: f64 = 1e-3;
/// The filter never assumes less angle noise than this (rad), for the same reason.
pub const MIN_ANGLE_STD: f64 = 1e-6;
/// Gauss-Newton iterations of the initial fit: it starts within a few mm of the optimum and
/// converges quadratically, in 2-3 iterations; the rest is a guard.
const INIT_ITERATIONS: usize = 10;
/// The initial fit stops when its step is below this (m and m/s): far below the noise.
const INIT_STEP_TOLERANCE: f64 = 1e-12;

/// "The motion estimate converges enough" (Algorithm 1, line 3): every standard deviation is
/// at most its bound and at least `min_frames` frames have been used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Convergence {
    /// Largest standard deviation of each position coordinate (m). Default 0.003.
    pub max_position_std: f64,
    /// Largest standard deviation of each velocity coordinate (m/s). Default 0.03.
    pub max_velocity_std: f64,
    /// Largest standard deviation of the angle (rad), objects with orientation only. Default 0.03.
    pub max_angle_std: f64,
    /// Largest standard deviation of the angular velocity (rad/s), objects with orientation
    /// only. Default 0.3.
    pub max_angular_velocity_std: f64,
    /// Fewest frames used (initialisation frames included). Default 10.
    pub min_frames: usize,
}

impl Default for Convergence {
    /// The bounds are what a hit needs about 0.45 s ahead (the paper's largest τ_max): a
    /// velocity error of 0.03 m/s moves the predicted centre by 1.4 cm, less than the ping-pong
    /// ball's radius; a spin error of 0.3 rad/s turns the hexagon by 0.14 rad, about one step
    /// of the paper's 11 normals per vertex cone. Positions (2 × the 1.5 mm per-frame noise) and
    /// angles (1.5 × the 0.02 rad noise) are met by the initial fit. `min_frames` 10 (67 ms at
    /// 150 Hz) keeps the initial 5-frame fit from declaring convergence alone. Measured with
    /// the default camera and filter (one throw, noise scale s): converged after 10 frames
    /// (round object) or 11 (with angle) at s = 1, 17 at s = 2, 23 at s = 3, 43 at s = 5;
    /// the paper planned after 33 frames.
    fn default() -> Self {
        Convergence {
            max_position_std: 0.003,
            max_velocity_std: 0.03,
            max_angle_std: 0.03,
            max_angular_velocity_std: 0.3,
            min_frames: 10,
        }
    }
}

/// Settings of the extended Kalman filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EkfSettings {
    /// Process noise on the acceleration (m/s²): continuous white noise whose average over one
    /// frame interval `Δt = 1/frame_rate` has this standard deviation per axis (spectral
    /// density `q = σ² Δt`). Default 0.5: covers a ±15 % error of the ping-pong ball's drag
    /// at 5 m/s (3.3 m/s²). 0 trusts the model exactly.
    pub acceleration_noise: f64,
    /// Process noise on the angular acceleration (rad/s²), in the same sense. Default 0.5.
    pub angular_acceleration_noise: f64,
    /// Frames used for the initial batch fit (≥ 2). Default 5 (33 ms at 150 Hz).
    pub init_frames: usize,
    /// The convergence test.
    pub convergence: Convergence,
}

impl Default for EkfSettings {
    fn default() -> Self {
        EkfSettings {
            acceleration_noise: 0.5,
            angular_acceleration_noise: 0.5,
            init_frames: 5,
            convergence: Convergence::default(),
        }
    }
}

/// The extended Kalman filter (see the module documentation).
#[derive(Debug, Clone)]
pub struct Ekf {
    settings: EkfSettings,
    camera: Camera,
    drag: QuadraticDrag,
    gravity: f64,
    track_angle: bool,
    /// Measurements kept until the initial fit (capacity `init_frames`, never reallocated).
    buffer: Vec<Measurement>,
    /// Mean and covariance once initialised.
    estimate: Option<(StateVector, Covariance)>,
    /// Capture time of the last accepted frame (s).
    time: f64,
    /// Frames accepted (count).
    frames: usize,
    /// Assumed pixel noise variance (px²).
    pixel_var: f64,
    /// Assumed angle noise variance (rad²).
    angle_var: f64,
    /// Spectral density of the acceleration noise (m²/s³).
    q_acceleration: f64,
    /// Spectral density of the angular acceleration noise (rad²/s³).
    q_angular: f64,
}

impl Ekf {
    /// A filter for frames from `camera` (whose noise settings it assumes), of an object under
    /// `drag` and `gravity` (m/s², along −y); `track_angle` for objects with an orientation
    /// marker.
    ///
    /// Errors: negative or non-finite noise, fewer than 2 `init_frames`, non-positive
    /// convergence bounds, non-finite gravity, negative or non-finite drag.
    pub fn new(
        settings: EkfSettings,
        camera: Camera,
        drag: QuadraticDrag,
        gravity: f64,
        track_angle: bool,
    ) -> Result<Ekf, BattingError> {
        non_negative("ekf.acceleration_noise", settings.acceleration_noise)?;
        non_negative(
            "ekf.angular_acceleration_noise",
            settings.angular_acceleration_noise,
        )?;
        if settings.init_frames < 2 {
            return Err(BattingError::field(
                "ekf.init_frames",
                format!(
                    "at least 2 frames are needed to fit a velocity, got {}",
                    settings.init_frames
                ),
            ));
        }
        let c = &settings.convergence;
        positive("ekf.convergence.max_position_std", c.max_position_std)?;
        positive("ekf.convergence.max_velocity_std", c.max_velocity_std)?;
        positive("ekf.convergence.max_angle_std", c.max_angle_std)?;
        positive(
            "ekf.convergence.max_angular_velocity_std",
            c.max_angular_velocity_std,
        )?;
        finite("gravity", gravity)?;
        non_negative("drag.coefficient", drag.coefficient)?;
        let frame_interval = 1.0 / camera.settings.frame_rate;
        let pixel_std = camera.settings.pixel_noise.max(MIN_PIXEL_STD);
        let angle_std = camera.settings.angle_noise.max(MIN_ANGLE_STD);
        Ok(Ekf {
            buffer: Vec::with_capacity(settings.init_frames),
            estimate: None,
            time: 0.0,
            frames: 0,
            pixel_var: pixel_std * pixel_std,
            angle_var: angle_std * angle_std,
            q_acceleration: settings.acceleration_noise.powi(2) * frame_interval,
            q_angular: settings.angular_acceleration_noise.powi(2) * frame_interval,
            settings,
            camera,
            drag,
            gravity,
            track_angle,
        })
    }

    /// Take one frame. Frames must arrive in capture order: one not later than the last
    /// accepted frame, or with a non-finite time or pixel, is ignored (a non-finite angle counts
    /// as absent). Before initialisation the frame is buffered (the fit runs once
    /// `init_frames` are in); afterwards the filter predicts to its capture time and updates.
    pub fn push(&mut self, m: &Measurement) {
        if !(m.time.is_finite() && m.pixel.iter().all(|v| v.is_finite())) {
            return;
        }
        if self.frames > 0 && m.time <= self.time {
            return;
        }
        let m = Measurement {
            angle: m.angle.filter(|a| a.is_finite()),
            ..*m
        };
        let previous = self.time;
        self.frames += 1;
        self.time = m.time;
        match self.estimate {
            None => {
                if self.buffer.len() == self.settings.init_frames {
                    self.buffer.remove(0);
                }
                self.buffer.push(m);
                if self.buffer.len() == self.settings.init_frames {
                    self.initialise();
                }
            }
            Some((x, p)) => {
                let (x, p) = self.propagate(&x, &p, m.time - previous);
                self.estimate = Some(self.update(x, p, &m));
            }
        }
    }

    /// Frames accepted so far (initialisation frames included).
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Whether the initial fit has been made.
    pub fn is_initialised(&self) -> bool {
        self.estimate.is_some()
    }

    /// Time of the current estimate: the capture time of the last accepted frame (s); 0 before
    /// any frame.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether the filter estimates the angle (the object has an orientation marker).
    pub fn track_angle(&self) -> bool {
        self.track_angle
    }

    /// The settings the filter was built with.
    pub fn settings(&self) -> &EkfSettings {
        &self.settings
    }

    /// The camera whose frames the filter takes.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The current estimate at [`Ekf::time`], once initialised.
    pub fn state(&self) -> Option<ObjectState> {
        self.estimate.map(|(x, _)| to_object_state(&x))
    }

    /// The current state vector `(x, y, v_x, v_y, θ, ω)`, once initialised.
    pub fn state_vector(&self) -> Option<StateVector> {
        self.estimate.map(|(x, _)| x)
    }

    /// The covariance of the current estimate, in the order `(x, y, v_x, v_y, θ, ω)`.
    pub fn covariance(&self) -> Option<Covariance> {
        self.estimate.map(|(_, p)| p)
    }

    /// The estimate propagated to time `t` (s; earlier or later) through the process model
    /// (drag included, process noise added for the elapsed time either way), without changing
    /// the filter. `None` before initialisation or for a non-finite `t`.
    pub fn predict(&self, t: f64) -> Option<(ObjectState, Covariance)> {
        let (x, p) = self.estimate?;
        if !t.is_finite() {
            return None;
        }
        let (x, p) = self.propagate(&x, &p, t - self.time);
        Some((to_object_state(&x), p))
    }

    /// "The motion estimate converges enough" (Algorithm 1, line 3): initialised, at least
    /// `convergence.min_frames` frames, and the standard deviations of both position and both
    /// velocity coordinates (and, when the angle is tracked, of angle and angular velocity)
    /// within their bounds.
    pub fn converged(&self) -> bool {
        let Some((_, p)) = self.estimate else {
            return false;
        };
        let c = &self.settings.convergence;
        let std = |i: usize| p[(i, i)].max(0.0).sqrt();
        self.frames >= c.min_frames
            && std(0) <= c.max_position_std
            && std(1) <= c.max_position_std
            && std(2) <= c.max_velocity_std
            && std(3) <= c.max_velocity_std
            && (!self.track_angle
                || (std(ANGLE) <= c.max_angle_std && std(SPIN) <= c.max_angular_velocity_std))
    }

    /// Degrees of freedom of [`Ekf::nees`]: 6, or 4 when the angle is not tracked.
    pub fn nees_dof(&self) -> usize {
        if self.track_angle {
            6
        } else {
            4
        }
    }

    /// Normalised estimation error squared `eᵀ P⁻¹ e` of the current estimate against the true
    /// state at [`Ekf::time`], the angle error wrapped to `(−π, π]`. Over the 6 states, or over
    /// the 4 translational ones when the angle is not tracked ([`Ekf::nees_dof`]). A consistent
    /// filter's NEES is χ²-distributed with that many degrees of freedom. `None` before
    /// initialisation or for a non-finite truth.
    pub fn nees(&self, truth: &ObjectState) -> Option<f64> {
        let (x, p) = self.estimate?;
        let mut e = x - to_vector(truth);
        e[ANGLE] = wrap_angle(e[ANGLE]);
        if !e.iter().all(|v| v.is_finite()) {
            return None;
        }
        let value = if self.track_angle {
            let chol = p.cholesky()?;
            e.dot(&chol.solve(&e))
        } else {
            let e4: Vector4<f64> = e.fixed_rows::<4>(0).into_owned();
            let p4: Matrix4<f64> = p.fixed_view::<4, 4>(0, 0).into_owned();
            let chol = p4.cholesky()?;
            e4.dot(&chol.solve(&e4))
        };
        value.is_finite().then_some(value)
    }

    // ---------------------------------------------------------------------------------------
    // Process model.

    /// `∂(−k|v|v)/∂v = −k(|v| I + v vᵀ/|v|)` (1/s); zero at rest (the drag is O(|v|²) there).
    fn drag_jacobian(&self, v: Vec2) -> Matrix2<f64> {
        let speed = v.norm();
        if self.drag.coefficient == 0.0 || speed == 0.0 {
            return Matrix2::zeros();
        }
        -(Matrix2::identity() * speed + v * v.transpose() / speed) * self.drag.coefficient
    }

    /// `A(v) Φ` for the translational variational equation, `A = [[0, I], [0, D(v)]]`.
    fn variational(&self, v: Vec2, phi: &Matrix4<f64>) -> Matrix4<f64> {
        let d = self.drag_jacobian(v);
        let mut out = Matrix4::zeros();
        out.fixed_view_mut::<2, 4>(0, 0)
            .copy_from(&phi.fixed_view::<2, 4>(2, 0));
        out.fixed_view_mut::<2, 4>(2, 0)
            .copy_from(&(d * phi.fixed_view::<2, 4>(2, 0)));
        out
    }

    /// One classical Runge-Kutta step of `h` (s) of the centre of mass, the same scheme as
    /// [`QuadraticDrag::propagate`], with the exact Jacobian `Φ = ∂(p', v')/∂(p, v)` of the step.
    fn rk4_step(&self, p: Vec2, v: Vec2, h: f64) -> (Vec2, Vec2, Matrix4<f64>) {
        let g = self.gravity;
        let id = Matrix4::identity();
        let a1 = self.drag.acceleration(v, g);
        let v2 = v + a1 * (h / 2.0);
        let a2 = self.drag.acceleration(v2, g);
        let v3 = v + a2 * (h / 2.0);
        let a3 = self.drag.acceleration(v3, g);
        let v4 = v + a3 * h;
        let a4 = self.drag.acceleration(v4, g);
        let p_next = p + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        let v_next = v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        let phi = if self.drag.coefficient == 0.0 {
            let mut phi = id;
            phi[(0, 2)] = h;
            phi[(1, 3)] = h;
            phi
        } else {
            let k1 = self.variational(v, &id);
            let k2 = self.variational(v2, &(id + k1 * (h / 2.0)));
            let k3 = self.variational(v3, &(id + k2 * (h / 2.0)));
            let k4 = self.variational(v4, &(id + k3 * h));
            id + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
        };
        (p_next, v_next, phi)
    }

    /// The number of steps and the step for an interval `dt` (s), as in
    /// [`QuadraticDrag::propagate`].
    fn steps(dt: f64) -> (usize, f64) {
        let n = (dt.abs() / PROPAGATION_STEP).ceil().max(1.0) as usize;
        (n, dt / n as f64)
    }

    /// Position, velocity and the transition matrix `∂(p(t+dt), v(t+dt))/∂(p(t), v(t))` over `dt`.
    fn flight(&self, mut p: Vec2, mut v: Vec2, dt: f64) -> (Vec2, Vec2, Matrix4<f64>) {
        let mut phi = Matrix4::identity();
        if dt == 0.0 {
            return (p, v, phi);
        }
        let (n, h) = Ekf::steps(dt);
        for _ in 0..n {
            let (p2, v2, step) = self.rk4_step(p, v, h);
            p = p2;
            v = v2;
            phi = step * phi;
        }
        (p, v, phi)
    }

    /// Mean and covariance after `dt` (s, either sign): `P ← F P Fᵀ + Q` per Runge-Kutta
    /// step, with the white-noise `Q` of each step's duration.
    fn propagate(&self, x: &StateVector, p: &Covariance, dt: f64) -> (StateVector, Covariance) {
        if dt == 0.0 {
            return (*x, *p);
        }
        let (n, h) = Ekf::steps(dt);
        let mut pos = Vec2::new(x[0], x[1]);
        let mut vel = Vec2::new(x[2], x[3]);
        let mut cov = *p;
        let mut f = Covariance::identity();
        f[(ANGLE, SPIN)] = h;
        let q = process_noise(h, self.q_acceleration, self.q_angular);
        for _ in 0..n {
            let (p2, v2, phi) = self.rk4_step(pos, vel, h);
            pos = p2;
            vel = v2;
            f.fixed_view_mut::<4, 4>(0, 0).copy_from(&phi);
            cov = f * cov * f.transpose() + q;
        }
        let mut out = *x;
        out[0] = pos.x;
        out[1] = pos.y;
        out[2] = vel.x;
        out[3] = vel.y;
        out[ANGLE] = x[ANGLE] + x[SPIN] * dt;
        (out, symmetrise(&cov))
    }

    // ---------------------------------------------------------------------------------------
    // Measurement update.

    /// The EKF update with one frame (Joseph form); keeps the prediction if the update is not
    /// finite.
    fn update(&self, x: StateVector, p: Covariance, m: &Measurement) -> (StateVector, Covariance) {
        let pos = Vec2::new(x[0], x[1]);
        let innovation = m.pixel - self.camera.project(pos);
        let mut h = SMatrix::<f64, 2, 6>::zeros();
        h.fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&self.camera.project_jacobian(pos));
        let r = Matrix2::identity() * self.pixel_var;
        let s = h * p * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else {
            return (x, p);
        };
        let k = p * h.transpose() * s_inv;
        let ikh = Covariance::identity() - k * h;
        let mut x1 = x + k * innovation;
        let mut p1 = ikh * p * ikh.transpose() + k * r * k.transpose();
        if self.track_angle {
            if let Some(z) = m.angle {
                // Scalar update on θ: independent noise, so sequential = joint.
                let innovation = wrap_angle(z - x1[ANGLE]);
                let s = p1[(ANGLE, ANGLE)] + self.angle_var;
                let k = p1.column(ANGLE) / s;
                x1 += k * innovation;
                let mut ikh = Covariance::identity();
                for i in 0..6 {
                    ikh[(i, ANGLE)] -= k[i];
                }
                p1 = ikh * p1 * ikh.transpose() + k * k.transpose() * self.angle_var;
            }
        }
        let p1 = symmetrise(&p1);
        if x1.iter().all(|v| v.is_finite()) && p1.iter().all(|v| v.is_finite()) {
            (x1, p1)
        } else {
            (x, p)
        }
    }

    // ---------------------------------------------------------------------------------------
    // Initialisation.

    /// The batch fit of the buffered frames; on success the filter holds the estimate at the
    /// last frame's time and the buffer is emptied, otherwise the frames stay buffered (the
    /// oldest is dropped when the next arrives).
    fn initialise(&mut self) {
        let Some((x4, p4)) = self.fit_translation() else {
            return;
        };
        let (angle, p_angle) = self.fit_angle();
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<4>(0).copy_from(&x4);
        x[ANGLE] = angle[0];
        x[SPIN] = angle[1];
        let mut p = Covariance::zeros();
        p.fixed_view_mut::<4, 4>(0, 0).copy_from(&p4);
        p.fixed_view_mut::<2, 2>(ANGLE, ANGLE).copy_from(&p_angle);
        if x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite()) {
            self.estimate = Some((x, symmetrise(&p)));
            self.buffer.clear();
        }
    }

    /// Position and velocity at the last buffered frame, with covariance: Gauss-Newton on the
    /// pixels through drag and distortion, started from a ballistic fit of the unprojected
    /// points.
    fn fit_translation(&self) -> Option<(Vector4<f64>, Matrix4<f64>)> {
        let frames = &self.buffer;
        let t_ref = frames.last()?.time;
        // Linear start: w_i + ½gτ²ŷ = p + v τ per axis (no drag).
        let (mut s1, mut st, mut stt) = (0.0, 0.0, 0.0);
        let (mut sw, mut swt) = (Vec2::zeros(), Vec2::zeros());
        for m in frames.iter() {
            let tau = m.time - t_ref;
            let w = self.camera.unproject(m.pixel) + Vec2::new(0.0, 0.5 * self.gravity * tau * tau);
            s1 += 1.0;
            st += tau;
            stt += tau * tau;
            sw += w;
            swt += w * tau;
        }
        let det = s1 * stt - st * st;
        if det.is_nan() || det <= 0.0 {
            return None;
        }
        let p0 = (sw * stt - swt * st) / det;
        let v0 = (swt * s1 - sw * st) / det;
        let mut x4 = Vector4::new(p0.x, p0.y, v0.x, v0.y);
        let mut info = Matrix4::zeros();
        for iteration in 0..=INIT_ITERATIONS {
            // Walk back from the last frame, accumulating the transition matrix.
            info = Matrix4::zeros();
            let mut grad = Vector4::zeros();
            let mut pos = Vec2::new(x4[0], x4[1]);
            let mut vel = Vec2::new(x4[2], x4[3]);
            let mut phi = Matrix4::identity();
            let mut t = t_ref;
            for m in frames.iter().rev() {
                let (p2, v2, step) = self.flight(pos, vel, m.time - t);
                pos = p2;
                vel = v2;
                phi = step * phi;
                t = m.time;
                let residual = m.pixel - self.camera.project(pos);
                let h = self.camera.project_jacobian(pos) * phi.fixed_view::<2, 4>(0, 0);
                info += h.transpose() * h / self.pixel_var;
                grad += h.transpose() * residual / self.pixel_var;
            }
            if iteration == INIT_ITERATIONS {
                break;
            }
            let step = info.cholesky()?.solve(&grad);
            x4 += step;
            if !x4.iter().all(|v| v.is_finite()) {
                return None;
            }
            if step.norm() <= INIT_STEP_TOLERANCE {
                // One more pass would only refresh the information at the same point.
                break;
            }
        }
        let cov = info.cholesky()?.inverse();
        Some((x4, cov))
    }

    /// Angle and spin at the last buffered frame with covariance: linear least squares on the
    /// unwrapped angles (successive differences wrapped, so spins below π per frame interval,
    /// 471 rad/s at 150 Hz, unwrap correctly), with the spin prior; the priors alone when the
    /// angle is not tracked or never measured.
    fn fit_angle(&self) -> (nalgebra::Vector2<f64>, Matrix2<f64>) {
        let mut info = Matrix2::new(0.0, 0.0, 0.0, ANGULAR_VELOCITY_PRIOR_STD.powi(-2));
        let mut eta = nalgebra::Vector2::zeros();
        let mut seen = false;
        if self.track_angle {
            let t_ref = self.time;
            let mut previous: Option<(f64, f64)> = None; // (wrapped, unwrapped)
            for m in self.buffer.iter() {
                let Some(z) = m.angle else { continue };
                let unwrapped = match previous {
                    None => z,
                    Some((zw, zu)) => zu + wrap_angle(z - zw),
                };
                previous = Some((z, unwrapped));
                let a = nalgebra::Vector2::new(1.0, m.time - t_ref);
                info += a * a.transpose() / self.angle_var;
                eta += a * unwrapped / self.angle_var;
                seen = true;
            }
        }
        if !seen {
            info[(0, 0)] += UNKNOWN_ANGLE_STD.powi(-2);
        }
        match info.try_inverse() {
            Some(cov) => (cov * eta, symmetrise2(&cov)),
            None => (
                nalgebra::Vector2::zeros(),
                Matrix2::new(
                    UNKNOWN_ANGLE_STD.powi(2),
                    0.0,
                    0.0,
                    ANGULAR_VELOCITY_PRIOR_STD.powi(2),
                ),
            ),
        }
    }
}

/// White-noise process covariance over `h` (s, either sign): per axis
/// `q [[|h|³/3, h|h|/2], [h|h|/2, |h|]]` on (position, velocity) and likewise on (θ, ω).
fn process_noise(h: f64, q_acceleration: f64, q_angular: f64) -> Covariance {
    let a = h.abs();
    let (pp, pv, vv) = (a * a * a / 3.0, h * a / 2.0, a);
    let mut q = Covariance::zeros();
    for (i, j, density) in [
        (0, 2, q_acceleration),
        (1, 3, q_acceleration),
        (ANGLE, SPIN, q_angular),
    ] {
        q[(i, i)] = density * pp;
        q[(i, j)] = density * pv;
        q[(j, i)] = density * pv;
        q[(j, j)] = density * vv;
    }
    q
}

fn symmetrise(p: &Covariance) -> Covariance {
    (p + p.transpose()) * 0.5
}

fn symmetrise2(p: &Matrix2<f64>) -> Matrix2<f64> {
    (p + p.transpose()) * 0.5
}

/// The state vector of an [`ObjectState`].
pub fn to_vector(s: &ObjectState) -> StateVector {
    StateVector::from([
        s.position.x,
        s.position.y,
        s.velocity.x,
        s.velocity.y,
        s.angle,
        s.angular_velocity,
    ])
}

/// The [`ObjectState`] of a state vector.
pub fn to_object_state(x: &StateVector) -> ObjectState {
    ObjectState {
        position: Vec2::new(x[0], x[1]),
        angle: x[ANGLE],
        velocity: Vec2::new(x[2], x[3]),
        angular_velocity: x[SPIN],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::CameraSettings;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    const G: f64 = 9.8;
    /// Step of the truth's integration (s): ten times finer than the filter's.
    const TRUTH_STEP: f64 = 2.5e-4;
    /// The ping-pong ball's drag (flight.rs): ρ C_d A / 2m with C_d 0.47, r 2 cm, m 2.7 g.
    fn pingpong() -> QuadraticDrag {
        QuadraticDrag::from_body(0.47, PI * 0.02 * 0.02, 0.0027)
    }

    /// Wilson-Hilferty: the χ²(k) quantile at the standard normal quantile `z` is about
    /// `k (1 − 2/(9k) + z √(2/(9k)))³`; relative error below 1e-3 for k ≥ 100, far less than
    /// the width of the intervals used here (k = 800-1200).
    fn chi2_quantile(k: f64, z: f64) -> f64 {
        let c = 2.0 / (9.0 * k);
        k * (1.0 - c + z * c.sqrt()).powi(3)
    }

    /// Two-sided 95 % interval of the average of `runs` independent χ²(dof) values.
    fn average_nees_bounds(dof: usize, runs: usize) -> (f64, f64) {
        const Z975: f64 = 1.959_963_985;
        let k = (dof * runs) as f64;
        (
            chi2_quantile(k, -Z975) / runs as f64,
            chi2_quantile(k, Z975) / runs as f64,
        )
    }

    /// A hand throw from about 3 m, towards the arm, with a random angle and spin.
    fn throw(rng: &mut Pcg64Mcg) -> ObjectState {
        ObjectState {
            position: Vec2::new(rng.random_range(3.0..3.4), rng.random_range(0.3..0.9)),
            angle: rng.random_range(-PI..PI),
            velocity: Vec2::new(rng.random_range(-5.5..-4.5), rng.random_range(2.0..3.0)),
            angular_velocity: rng.random_range(-30.0..30.0),
        }
    }

    /// The true states at `times` (ascending, from 0), integrated frame to frame from `s0`.
    fn trajectory(drag: QuadraticDrag, s0: &ObjectState, times: &[f64]) -> Vec<ObjectState> {
        let mut out = Vec::with_capacity(times.len());
        let (mut state, mut t0) = (*s0, 0.0);
        for &t in times {
            state = drag.propagate(&state, t - t0, G, TRUTH_STEP);
            t0 = t;
            out.push(state);
        }
        out
    }

    /// Run one throw through the filter; call `at(frame index, filter, truth)` after each frame.
    fn run(
        seed: u64,
        drag: QuadraticDrag,
        settings: EkfSettings,
        track_angle: bool,
        duration: f64,
        mut at: impl FnMut(usize, &Ekf, &ObjectState),
    ) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let camera = Camera::new(CameraSettings::default()).unwrap();
        let s0 = throw(&mut rng);
        let mut ekf = Ekf::new(settings, camera.clone(), drag, G, track_angle).unwrap();
        let times = camera.frame_times(0.0, duration);
        for (k, (&t, truth)) in times.iter().zip(trajectory(drag, &s0, &times)).enumerate() {
            let m = camera
                .observe(t, &truth, track_angle, 1.0, &mut rng)
                .expect("the test throws stay in the image");
            ekf.push(&m);
            at(k, &ekf, &truth);
        }
    }

    /// Average NEES over `runs` seeded throws at the given frame indices.
    fn average_nees(
        drag: QuadraticDrag,
        settings: EkfSettings,
        track_angle: bool,
        frames: &[usize],
        runs: u64,
    ) -> Vec<f64> {
        let mut sums = vec![0.0; frames.len()];
        for seed in 0..runs {
            run(seed, drag, settings, track_angle, 0.42, |k, ekf, truth| {
                if let Some(i) = frames.iter().position(|&f| f == k) {
                    sums[i] += ekf.nees(truth).unwrap();
                }
            });
        }
        sums.iter().map(|s| s / runs as f64).collect()
    }

    /// The model the filter assumes is the truth's exactly: no process noise.
    fn exact_model() -> EkfSettings {
        EkfSettings {
            acceleration_noise: 0.0,
            angular_acceleration_noise: 0.0,
            ..EkfSettings::default()
        }
    }

    const RUNS: u64 = 200;
    /// Frame 4 is the initial fit itself, then 20 and 60 frames (0.13 s, 0.4 s) in.
    const CHECK_FRAMES: [usize; 3] = [4, 20, 60];

    fn assert_nees_consistent(drag: QuadraticDrag, track_angle: bool) {
        let dof = if track_angle { 6 } else { 4 };
        let (lo, hi) = average_nees_bounds(dof, RUNS as usize);
        let nees = average_nees(drag, exact_model(), track_angle, &CHECK_FRAMES, RUNS);
        for (frame, value) in CHECK_FRAMES.iter().zip(&nees) {
            assert!(
                (lo..=hi).contains(value),
                "frame {frame}: average NEES {value:.3} outside [{lo:.3}, {hi:.3}] ({dof} dof)"
            );
        }
    }

    #[test]
    fn nees_is_within_chi2_bounds_with_drag() {
        assert_nees_consistent(pingpong(), true);
    }

    #[test]
    fn nees_is_within_chi2_bounds_without_drag() {
        assert_nees_consistent(QuadraticDrag::NONE, true);
    }

    #[test]
    fn nees_of_a_round_object_is_within_chi2_bounds_on_4_states() {
        assert_nees_consistent(pingpong(), false);
    }

    #[test]
    fn default_process_noise_is_conservative_never_overconfident() {
        // The truth has no process noise, so the default filter must be at or below the
        // upper bound (it assumes more uncertainty than there is).
        let (_, hi) = average_nees_bounds(6, RUNS as usize);
        let nees = average_nees(
            pingpong(),
            EkfSettings::default(),
            true,
            &CHECK_FRAMES,
            RUNS,
        );
        for v in nees {
            assert!(v <= hi, "{v} > {hi}");
        }
    }

    #[test]
    fn bounds_match_tabulated_chi2_quantiles() {
        // χ²(100): 2.5 % 74.222, 97.5 % 129.561 (standard tables).
        assert!((chi2_quantile(100.0, -1.959_963_985) - 74.222).abs() < 0.05);
        assert!((chi2_quantile(100.0, 1.959_963_985) - 129.561).abs() < 0.05);
    }

    #[test]
    fn spinning_object_is_tracked_across_plus_minus_pi_without_jumps() {
        let camera = Camera::new(CameraSettings::default()).unwrap();
        let drag = pingpong();
        // ±50 rad/s from ±2.5 rad: crosses ±π three times after the initial fit (0.027 s).
        for (angle, spin) in [(2.5, 50.0), (-2.5, -50.0)] {
            let s0 = ObjectState {
                position: Vec2::new(3.2, 0.5),
                angle,
                velocity: Vec2::new(-5.0, 2.5),
                angular_velocity: spin,
            };
            let mut rng = Pcg64Mcg::seed_from_u64(42);
            let mut ekf = Ekf::new(EkfSettings::default(), camera.clone(), drag, G, true).unwrap();
            let mut previous: Option<(f64, ObjectState)> = None;
            let mut crossings = 0;
            let times = camera.frame_times(0.0, 0.4);
            for (&t, truth) in times.iter().zip(trajectory(drag, &s0, &times)) {
                let m = camera.observe(t, &truth, true, 1.0, &mut rng).unwrap();
                ekf.push(&m);
                let Some(est) = ekf.state() else { continue };
                let p = ekf.covariance().unwrap();
                let error = wrap_angle(est.angle - truth.angle);
                assert!(
                    error.abs() < 4.0 * p[(ANGLE, ANGLE)].sqrt(),
                    "t {t}: {error}"
                );
                if let Some((t0, prev)) = previous {
                    // No jumps: consecutive estimates differ by the spin times the interval.
                    let expected = prev.angular_velocity * (t - t0);
                    assert!((est.angle - prev.angle - expected).abs() < 0.05, "t {t}");
                    if (wrap_angle(est.angle) - wrap_angle(prev.angle)).abs() > PI {
                        crossings += 1;
                    }
                }
                previous = Some((t, est));
            }
            assert_eq!(crossings, 3, "spin {spin}");
        }
    }

    #[test]
    fn converges_within_a_few_dozen_frames_and_is_then_within_a_few_std() {
        let mut worst = 0;
        for seed in 0..50 {
            let mut first: Option<usize> = None;
            run(
                seed,
                pingpong(),
                EkfSettings::default(),
                true,
                0.42,
                |k, ekf, truth| {
                    if first.is_none() && ekf.converged() {
                        first = Some(k + 1);
                        let x = ekf.state_vector().unwrap();
                        let p = ekf.covariance().unwrap();
                        let mut e = x - to_vector(truth);
                        e[ANGLE] = wrap_angle(e[ANGLE]);
                        for i in 0..6 {
                            let z = e[i] / p[(i, i)].sqrt();
                            assert!(z.abs() < 4.5, "seed {seed}, state {i}: {z:.2} std");
                        }
                    }
                },
            );
            let frames = first.expect("converges");
            assert!(frames >= EkfSettings::default().convergence.min_frames);
            worst = worst.max(frames);
        }
        // The paper planned after 33 frames; the default filter is ready well before.
        assert!(worst <= 20, "{worst} frames");
    }

    #[test]
    fn converges_within_the_flight_at_three_times_the_noise() {
        let camera = Camera::new(CameraSettings::default())
            .unwrap()
            .with_noise_scale(3.0)
            .unwrap();
        let drag = pingpong();
        for seed in 0..10 {
            let mut rng = Pcg64Mcg::seed_from_u64(seed);
            let s0 = throw(&mut rng);
            let mut ekf = Ekf::new(EkfSettings::default(), camera.clone(), drag, G, true).unwrap();
            let mut at = None;
            let times = camera.frame_times(0.0, 0.42);
            for (&t, truth) in times.iter().zip(trajectory(drag, &s0, &times)) {
                ekf.push(&camera.observe(t, &truth, true, 1.0, &mut rng).unwrap());
                if ekf.converged() {
                    at = Some(ekf.frames());
                    // Still consistent with the truth at the moment it is declared.
                    assert!(ekf.nees(&truth).unwrap() < 22.46, "χ²₆ 99.9 %");
                    break;
                }
            }
            // About 23 frames; 40 leaves room and is still within a 0.3 s window.
            assert!(at.is_some_and(|k| k <= 40), "seed {seed}: {at:?}");
        }
    }

    #[test]
    fn round_object_converges_without_an_angle() {
        let mut converged_at = None;
        run(
            7,
            pingpong(),
            EkfSettings::default(),
            false,
            0.42,
            |k, ekf, _| {
                if converged_at.is_none() && ekf.converged() {
                    converged_at = Some(k + 1);
                }
            },
        );
        assert!(converged_at.is_some_and(|k| k <= 20));
    }

    #[test]
    fn exact_sensing_recovers_the_true_state() {
        let camera = Camera::new(CameraSettings {
            pixel_noise: 0.0,
            angle_noise: 0.0,
            ..CameraSettings::default()
        })
        .unwrap();
        let drag = pingpong();
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let s0 = throw(&mut rng);
        let mut ekf = Ekf::new(exact_model(), camera.clone(), drag, G, true).unwrap();
        let times = camera.frame_times(0.0, 0.2);
        let path = trajectory(drag, &s0, &times);
        for (&t, truth) in times.iter().zip(&path) {
            ekf.push(&camera.observe(t, truth, true, 0.0, &mut rng).unwrap());
        }
        let e = ekf.state_vector().unwrap() - to_vector(path.last().unwrap());
        assert!(e.fixed_rows::<2>(0).norm() < 1e-7, "{e}");
        assert!(e.fixed_rows::<2>(2).norm() < 1e-5, "{e}");
        assert!(
            wrap_angle(e[ANGLE]).abs() < 1e-7 && e[SPIN].abs() < 1e-5,
            "{e}"
        );
    }

    #[test]
    fn propagation_matches_quadratic_drag_and_its_jacobian() {
        let camera = Camera::new(CameraSettings::default()).unwrap();
        let drag = pingpong();
        let ekf = Ekf::new(EkfSettings::default(), camera, drag, G, true).unwrap();
        let s = ObjectState {
            position: Vec2::new(3.0, 0.6),
            angle: 0.4,
            velocity: Vec2::new(-5.0, 2.4),
            angular_velocity: 12.0,
        };
        for dt in [1.0 / 150.0, 0.45, -0.03] {
            let (x, _) = ekf.propagate(&to_vector(&s), &Covariance::zeros(), dt);
            let reference = to_vector(&drag.propagate(&s, dt, G, 1e-4));
            assert!(
                (x - reference).norm() < 1e-10,
                "{dt}: {}",
                (x - reference).norm()
            );
            // Φ against central differences of the flight map.
            let (_, _, phi) = ekf.flight(s.position, s.velocity, dt);
            let h = 1e-6;
            for j in 0..4 {
                let mut plus = to_vector(&s);
                let mut minus = plus;
                plus[j] += h;
                minus[j] -= h;
                let fp = ekf.flight(Vec2::new(plus[0], plus[1]), Vec2::new(plus[2], plus[3]), dt);
                let fm = ekf.flight(
                    Vec2::new(minus[0], minus[1]),
                    Vec2::new(minus[2], minus[3]),
                    dt,
                );
                let d = Vector4::new(
                    fp.0.x - fm.0.x,
                    fp.0.y - fm.0.y,
                    fp.1.x - fm.1.x,
                    fp.1.y - fm.1.y,
                ) / (2.0 * h);
                for i in 0..4 {
                    assert!((phi[(i, j)] - d[i]).abs() < 1e-7, "{dt} Φ[{i},{j}]");
                }
            }
        }
    }

    #[test]
    fn prediction_leaves_the_filter_unchanged_and_grows_the_covariance() {
        let mut saw = false;
        run(
            3,
            pingpong(),
            EkfSettings::default(),
            true,
            0.2,
            |_, ekf, _| {
                let Some(state) = ekf.state() else { return };
                let (now, p_now) = ekf.predict(ekf.time()).unwrap();
                assert_eq!(now, state);
                assert_eq!(p_now, ekf.covariance().unwrap());
                let (_, later) = ekf.predict(ekf.time() + 0.4).unwrap();
                assert!(later[(0, 0)] > p_now[(0, 0)] && later[(1, 1)] > p_now[(1, 1)]);
                assert_eq!(ekf.state().unwrap(), state);
                saw = true;
            },
        );
        assert!(saw);
    }

    #[test]
    fn out_of_order_and_non_finite_frames_are_ignored() {
        let camera = Camera::new(CameraSettings::default()).unwrap();
        let mut ekf = Ekf::new(EkfSettings::default(), camera, pingpong(), G, true).unwrap();
        let m = Measurement {
            time: 0.1,
            available_at: 0.103,
            pixel: Vec2::new(1000.0, 500.0),
            angle: Some(0.1),
        };
        ekf.push(&m);
        ekf.push(&m);
        ekf.push(&Measurement { time: 0.05, ..m });
        ekf.push(&Measurement {
            time: 0.2,
            pixel: Vec2::new(f64::NAN, 1.0),
            ..m
        });
        assert_eq!(ekf.frames(), 1);
        assert!(!ekf.is_initialised() && ekf.state().is_none() && ekf.predict(1.0).is_none());
        assert!(!ekf.converged());
    }

    #[test]
    fn bad_settings_are_rejected() {
        let camera = Camera::new(CameraSettings::default()).unwrap();
        let ok = EkfSettings::default();
        let bad = [
            EkfSettings {
                acceleration_noise: -1.0,
                ..ok
            },
            EkfSettings {
                angular_acceleration_noise: f64::NAN,
                ..ok
            },
            EkfSettings {
                init_frames: 1,
                ..ok
            },
            EkfSettings {
                convergence: Convergence {
                    max_velocity_std: 0.0,
                    ..ok.convergence
                },
                ..ok
            },
        ];
        for s in bad {
            assert!(Ekf::new(s, camera.clone(), pingpong(), G, true).is_err());
        }
        assert!(Ekf::new(
            ok,
            camera.clone(),
            QuadraticDrag { coefficient: -0.1 },
            G,
            true
        )
        .is_err());
        assert!(Ekf::new(ok, camera, pingpong(), f64::NAN, true).is_err());
    }
}
