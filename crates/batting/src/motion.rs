//! The bang-coast swing and its feasible joint velocities (paper Sec. III-D, as corrected in
//! NOTES §3, which replaces eqs. (26)-(31)), from an arm at rest or already moving.
//!
//! **Profile.** The swing takes over from the arm's state `(θ⁰, θ̇⁰)` ([`ArmStart`]) a time
//! `D = τ_max − τ_p` before the impact. Each joint first coasts at `θ̇_k⁰` (from rest: waits),
//! starts its swing a time `τ` before the impact, changes its speed at the constant
//! `θ̈_k = (θ̇_k − θ̇_k⁰)/τ_k` for `τ_k` seconds (accelerating or decelerating), then coasts at
//! `θ̇_k` until the impact. With the speed change `u_k = θ̇_k − θ̇_k⁰`, the displacement beyond
//! coasting `e_k = Δθ_k − θ̇_k⁰ D` (`Δθ_k = θ_k − θ_k⁰`) and `T_k = e_k/u_k`:
//! * (27′) `e_k = u_k (τ − τ_k/2)`; (26′) `e_k u_k > 0`, i.e. `T_k > 0`;
//! * `0 < τ_k ≤ τ`; (29) `τ_k ≥ |u_k|/δ_k`; (30) `τ ≤ D`; `|θ̇_k| ≤ ω_k`.
//!
//! From rest (`θ̇⁰ = 0`) this is NOTES §3 exactly: `u = θ̇`, `e = Δθ`, and every number below
//! is computed as it was before moving starts existed.
//!
//! Eliminating `τ = T₁ + τ₁/2` and `τ₂ = τ₁ + 2(T₁ − T₂)` leaves `L ≤ τ₁ ≤ U` with
//! `L = max{|u₁|/δ₁, |u₂|/δ₂ − 2(T₁ − T₂)}` and
//! `U = min{2T₁, 4T₂ − 2T₁, 2(D − T₁)}` (eq. (31) with Δθ, in the speed changes).
//!
//! On a feasible pose the impact fixes `v_bn⁻ = j₁θ̇₁ + j₂θ̇₂` (`j = Jᵀn̂`), so
//! `θ̇₂ = λ₁ + λ₂θ̇₁` (the corrected eq. (25), NOTES §2 item 7), i.e.
//! `u₂ = (λ₁ + λ₂θ̇₁⁰ − θ̇₂⁰) + λ₂u₁`, and every constraint is a function of θ̇₁ alone.
//! Multiplied by `|u₁||u₂| > 0` each `U_j − L_i ≥ 0` becomes a polynomial of degree ≤ 3 in
//! `u₁` (footnote 4); the feasible set is found **exactly** from the real roots of those
//! polynomials ([`SwingProblem::feasible_theta1_dot`]).
//!
//! **Joint range.** A joint already moving does not reverse: `θ̇_k θ̇_k⁰ ≥ 0` (part of the
//! speed constraint, [`Constraint::Speed1`]). Then every joint's motion is monotone between
//! `θ⁰` and `θ`, both in Θ, and the joint range needs no check of its own (NOTES §3). From
//! rest the condition is void.

use crate::arm::ArmParams;
use crate::error::{finite, BattingError};
use crate::math::poly_eval;
use serde::Serialize;

/// Relative excess of a start speed over its joint's limit accepted by [`ArmStart::validate`]:
/// a commanded state computed from a plan at the limit lands within rounding of it.
pub const START_SPEED_TOLERANCE: f64 = 1e-9;

/// The arm's commanded joint state from which a swing takes over (issue 10 item 3): at rest at
/// the initial pose before any swing, or part-way through the current plan's swing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArmStart {
    /// Joint angles θ⁰ (rad).
    pub theta: [f64; 2],
    /// Joint velocities θ̇⁰ (rad/s).
    pub theta_dot: [f64; 2],
    /// Absolute time of this state (s).
    pub time: f64,
}

impl ArmStart {
    /// The arm at rest at `theta` (rad) at `time` (s).
    pub fn at_rest(theta: [f64; 2], time: f64) -> Self {
        ArmStart {
            theta,
            theta_dot: [0.0; 2],
            time,
        }
    }

    /// Whether both joints are still (exactly: a start with any speed is a moving start).
    pub fn is_at_rest(&self) -> bool {
        self.theta_dot == [0.0; 2]
    }

    /// The state at `time` (s) if the joints coast at `θ̇⁰` from this one (exact for an arm
    /// at rest, and where `time` is this state's own).
    pub fn coast_to(&self, time: f64) -> Self {
        if self.is_at_rest() || time == self.time {
            return ArmStart { time, ..*self };
        }
        let dt = time - self.time;
        ArmStart {
            theta: [
                self.theta[0] + self.theta_dot[0] * dt,
                self.theta[1] + self.theta_dot[1] * dt,
            ],
            theta_dot: self.theta_dot,
            time,
        }
    }

    /// Check the state against `arm`: finite, the angles in Θ₁ × Θ₂ and the speeds within the
    /// limits (up to [`START_SPEED_TOLERANCE`]); errors name `{prefix}.<field>`.
    pub fn validate(&self, prefix: &str, arm: &ArmParams) -> Result<(), BattingError> {
        finite(&format!("{prefix}.time"), self.time)?;
        let ranges = [arm.theta1_range, arm.theta2_range];
        for (k, range) in ranges.iter().enumerate() {
            finite(&format!("{prefix}.theta[{k}]"), self.theta[k])?;
            finite(&format!("{prefix}.theta_dot[{k}]"), self.theta_dot[k])?;
            if self.theta[k] < range[0] || self.theta[k] > range[1] {
                return Err(BattingError::field(
                    format!("{prefix}.theta[{k}]"),
                    format!(
                        "θ{}⁰ = {} lies outside the joint range",
                        k + 1,
                        self.theta[k]
                    ),
                ));
            }
            let limit = arm.velocity_limits[k] * (1.0 + START_SPEED_TOLERANCE);
            if self.theta_dot[k].abs() > limit {
                return Err(BattingError::field(
                    format!("{prefix}.theta_dot[{k}]"),
                    format!(
                        "|θ̇{}⁰| = {} exceeds the speed limit {}",
                        k + 1,
                        self.theta_dot[k].abs(),
                        arm.velocity_limits[k]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The affine relation `θ̇₂ = λ₁ + λ₂ θ̇₁` imposed by the required normal batting velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VelocityLine {
    /// `λ₁` (rad/s).
    pub lambda1: f64,
    /// `λ₂` (unitless).
    pub lambda2: f64,
}

impl VelocityLine {
    /// From the contact Jacobian's normal row `j = Jᵀn̂` (m) and the required `v_bn⁻` (m/s):
    /// `λ₁ = v_bn/j₂`, `λ₂ = −j₁/j₂` (for face −1, `j₂ = −a`, giving NOTES §2 item 7).
    /// `None` if `j₂ = 0` (the contact at J₂, which (18) excludes).
    pub fn from_normal_jacobian(j: [f64; 2], normal_batting_velocity: f64) -> Option<Self> {
        (j[1] != 0.0).then(|| VelocityLine {
            lambda1: normal_batting_velocity / j[1],
            lambda2: -j[0] / j[1],
        })
    }

    /// `θ̇₂` for a given `θ̇₁` (rad/s).
    pub fn theta2_dot(&self, theta1_dot: f64) -> f64 {
        self.lambda1 + self.lambda2 * theta1_dot
    }
}

/// A closed interval of θ̇₁ (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Lower end (rad/s).
    pub lo: f64,
    /// Upper end (rad/s).
    pub hi: f64,
}

/// The swing timings chosen for a feasible state (NOTES §3, "Choice").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwingTiming {
    /// Total swing duration τ (s): the joints start `τ` before impact.
    pub tau: f64,
    /// Speed-change phase of joint 1, `τ₁ = (L + U)/2` (s).
    pub tau1: f64,
    /// Acceleration phase of joint 2, `τ₂ = τ₁ + 2(T₁ − T₂)` (s).
    pub tau2: f64,
    /// Joint accelerations `θ̈_k = (θ̇_k − θ̇_k⁰)/τ_k` (rad/s²) (Algorithm 1 line 14, NOTES §2
    /// item 13; from rest `θ̇_k/τ_k`).
    pub accelerations: [f64; 2],
    /// The bounds `(L, U)` on τ₁ of eq. (31) (s).
    pub tau1_bounds: [f64; 2],
}

/// One inequality of the swing, written `value ≥ 0` when satisfied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Constraint {
    /// `ω₁ − |θ̇₁| ≥ 0` (Ω₁), and `θ̇₁ sign(θ̇₁⁰) ≥ 0` from a moving start (no reversal).
    Speed1,
    /// `ω₂ − |θ̇₂| ≥ 0` (Ω₂), and `θ̇₂ sign(θ̇₂⁰) ≥ 0` from a moving start (no reversal).
    Speed2,
    /// `e₁u₁ > 0` (26′); from rest `Δθ₁θ̇₁ > 0`.
    Direction1,
    /// `e₂u₂ > 0` (26′); from rest `Δθ₂θ̇₂ > 0`.
    Direction2,
    /// `2T₁ − |θ̇₁|/δ₁ ≥ 0`: (29) with `τ₁ ≤ τ`.
    Accel1BeforeImpact,
    /// `4T₂ − 2T₁ − |θ̇₁|/δ₁ ≥ 0`: (29) with `τ₂ ≤ τ`.
    Accel1Joint2Done,
    /// `2(τ_max − τ_p − T₁) − |θ̇₁|/δ₁ ≥ 0`: (29) with (30).
    Accel1Latency,
    /// `2T₁ − (|θ̇₂|/δ₂ − 2(T₁ − T₂)) ≥ 0`: (29) for joint 2 with `τ₁ ≤ τ`.
    Accel2BeforeImpact,
    /// `4T₂ − 2T₁ − (|θ̇₂|/δ₂ − 2(T₁ − T₂)) ≥ 0`: (29) for joint 2 with `τ₂ ≤ τ`.
    Accel2Joint2Done,
    /// `2(τ_max − τ_p − T₁) − (|θ̇₂|/δ₂ − 2(T₁ − T₂)) ≥ 0`: (29) for joint 2 with (30).
    Accel2Latency,
}

impl Constraint {
    /// All constraints, in a fixed order.
    pub const ALL: [Constraint; 10] = [
        Constraint::Speed1,
        Constraint::Speed2,
        Constraint::Direction1,
        Constraint::Direction2,
        Constraint::Accel1BeforeImpact,
        Constraint::Accel1Joint2Done,
        Constraint::Accel1Latency,
        Constraint::Accel2BeforeImpact,
        Constraint::Accel2Joint2Done,
        Constraint::Accel2Latency,
    ];

    /// The inequality, as a plot label.
    pub fn label(self) -> &'static str {
        match self {
            Constraint::Speed1 => "|dθ1/dt| ≤ ω1",
            Constraint::Speed2 => "|dθ2/dt| ≤ ω2",
            Constraint::Direction1 => "Δθ1·dθ1/dt > 0",
            Constraint::Direction2 => "Δθ2·dθ2/dt > 0",
            Constraint::Accel1BeforeImpact => "|dθ1/dt|/δ1 ≤ 2T1",
            Constraint::Accel1Joint2Done => "|dθ1/dt|/δ1 ≤ 4T2 − 2T1",
            Constraint::Accel1Latency => "|dθ1/dt|/δ1 ≤ 2(τmax − τp − T1)",
            Constraint::Accel2BeforeImpact => "|dθ2/dt|/δ2 − 2(T1 − T2) ≤ 2T1",
            Constraint::Accel2Joint2Done => "|dθ2/dt|/δ2 − 2(T1 − T2) ≤ 4T2 − 2T1",
            Constraint::Accel2Latency => "|dθ2/dt|/δ2 − 2(T1 − T2) ≤ 2(τmax − τp − T1)",
        }
    }
}

/// The swing problem for one pose: what is fixed once the start state, the pose and the hit
/// time are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingProblem {
    /// `Δθ = θ − θ⁰` (rad): the hit pose less the start pose.
    pub delta_theta: [f64; 2],
    /// The joint velocities `θ̇⁰` the swing takes over with (rad/s); zero from rest.
    pub start_velocity: [f64; 2],
    /// `θ̇₂ = λ₁ + λ₂θ̇₁`.
    pub line: VelocityLine,
    /// `D = τ_max − τ_p`: from the start state to the impact, the longest swing allowed (s), (30).
    pub time_available: f64,
    /// `ω_k` (rad/s).
    pub velocity_limits: [f64; 2],
    /// `δ_k` (rad/s²).
    pub acceleration_limits: [f64; 2],
}

/// Grid points over `[−ω₁, ω₁]` in [`SwingProblem::margin`]: fine enough that the golden-section
/// polish around the best point starts in the right basin for the piecewise-smooth max-min.
pub const MARGIN_GRID: usize = 48;

/// Floor of the slack scales in [`SwingProblem::margin`] (rad, s): only keeps a zero
/// displacement or time from dividing by zero; far below any real swing's.
const SCALE_FLOOR: f64 = 1e-12;

/// Relative width (of ω₁) to which the margin's maximiser is polished: the margin only guides
/// the search, feasibility itself is decided exactly by [`SwingProblem::feasible_theta1_dot`].
const MARGIN_TOLERANCE: f64 = 1e-6;

/// Largest `|Δθ|` a joint can cover from rest in `time` (s) under speed limit `omega` and
/// acceleration limit `delta`, with the bang-coast profile: `v(τ − v/(2δ))` at
/// `v = min(ω, δτ)`. A cheap necessary condition used to skip hopeless poses.
pub fn max_displacement(time: f64, omega: f64, delta: f64) -> f64 {
    if time <= 0.0 {
        return 0.0;
    }
    let v = omega.min(delta * time);
    v * (time - v / (2.0 * delta))
}

/// Whether both joints can cover `delta_theta` (rad) from rest within `time` (s), under the
/// speed limits ω (rad/s) and acceleration limits δ (rad/s²): [`max_displacement`] per joint.
/// Necessary for any feasible swing, and needs no velocity line.
pub fn displacement_possible(
    delta_theta: [f64; 2],
    time: f64,
    velocity_limits: [f64; 2],
    acceleration_limits: [f64; 2],
) -> bool {
    displacement_possible_from(
        delta_theta,
        [0.0; 2],
        time,
        velocity_limits,
        acceleration_limits,
    )
}

/// [`displacement_possible`] from joints moving at `start_velocity` (rad/s): the displacement
/// beyond coasting, `e = Δθ − θ̇⁰ D`, must be within [`max_displacement`] with the speed
/// change left in its direction (`ω ∓ θ̇⁰`, or `|θ̇⁰|` towards a stop: no reversal).
/// Identical to [`displacement_possible`] for `start_velocity = 0`.
pub fn displacement_possible_from(
    delta_theta: [f64; 2],
    start_velocity: [f64; 2],
    time: f64,
    velocity_limits: [f64; 2],
    acceleration_limits: [f64; 2],
) -> bool {
    (0..2).all(|k| {
        let (v0, omega) = (start_velocity[k], velocity_limits[k]);
        let excess = delta_theta[k] - v0 * time;
        let headroom = match (excess >= 0.0, v0) {
            (true, v) if v < 0.0 => -v,
            (true, v) => omega - v,
            (false, v) if v > 0.0 => v,
            (false, v) => omega + v,
        };
        excess.abs() <= max_displacement(time, headroom, acceleration_limits[k])
    })
}

impl SwingProblem {
    /// A swing problem for `arm` and pose `theta`, from rest at the arm's initial angles.
    pub fn new(arm: &ArmParams, theta: [f64; 2], line: VelocityLine, time_available: f64) -> Self {
        let start = ArmStart::at_rest(arm.initial_angles, 0.0);
        Self::from_start(arm, &start, theta, line, time_available)
    }

    /// A swing problem for `arm` and pose `theta` taking over from `start` (its time is not
    /// read: `time_available` runs from it to the impact).
    pub fn from_start(
        arm: &ArmParams,
        start: &ArmStart,
        theta: [f64; 2],
        line: VelocityLine,
        time_available: f64,
    ) -> Self {
        SwingProblem {
            delta_theta: [theta[0] - start.theta[0], theta[1] - start.theta[1]],
            start_velocity: start.theta_dot,
            line,
            time_available,
            velocity_limits: arm.velocity_limits,
            acceleration_limits: arm.acceleration_limits,
        }
    }

    /// Whether both joints could possibly cover their displacement in the time available.
    pub fn displacement_possible(&self) -> bool {
        displacement_possible_from(
            self.delta_theta,
            self.start_velocity,
            self.time_available,
            self.velocity_limits,
            self.acceleration_limits,
        )
    }

    /// The displacement beyond coasting `e_k = Δθ_k − θ̇_k⁰ D` (rad); `Δθ` from rest.
    #[inline]
    fn excess(&self) -> [f64; 2] {
        let [v1, v2] = self.start_velocity;
        [
            self.delta_theta[0] - v1 * self.time_available,
            self.delta_theta[1] - v2 * self.time_available,
        ]
    }

    /// Value of one constraint at θ̇₁ (`≥ 0` when satisfied; units of the inequality: rad/s
    /// for speeds, rad²/s for directions, s for the rest).
    pub fn slack(&self, constraint: Constraint, theta1_dot: f64) -> f64 {
        self.slacks(theta1_dot)[constraint as usize]
    }

    /// Every constraint's value at θ̇₁, in [`Constraint::ALL`] order (NaN reads as −∞).
    #[inline]
    pub fn slacks(&self, theta1_dot: f64) -> [f64; 10] {
        self.raw_slacks(self.excess(), theta1_dot).map(|v| {
            if v.is_nan() {
                f64::NEG_INFINITY
            } else {
                v
            }
        })
    }

    /// The constraints' values at θ̇₁ given [`SwingProblem::excess`] (NaN where a speed change
    /// is zero).
    #[inline(always)]
    fn raw_slacks(&self, excess: [f64; 2], theta1_dot: f64) -> [f64; 10] {
        let w = [theta1_dot, self.line.theta2_dot(theta1_dot)];
        let [v1, v2] = self.start_velocity;
        let u = [w[0] - v1, w[1] - v2];
        let [e1, e2] = excess;
        let t1 = e1 / u[0];
        let t2 = e2 / u[1];
        let l1 = u[0].abs() / self.acceleration_limits[0];
        let l2 = u[1].abs() / self.acceleration_limits[1] - 2.0 * (t1 - t2);
        let u1 = 2.0 * t1;
        let u2 = 4.0 * t2 - 2.0 * t1;
        let u3 = 2.0 * (self.time_available - t1);
        [
            speed_slack(self.velocity_limits[0], w[0], v1),
            speed_slack(self.velocity_limits[1], w[1], v2),
            e1 * u[0],
            e2 * u[1],
            u1 - l1,
            u2 - l1,
            u3 - l1,
            u1 - l2,
            u2 - l2,
            u3 - l2,
        ]
    }

    /// The scales that make slacks dimensionless, so that constraints of different units
    /// compare: speeds over their limit, directions over `|e_k| ω_k`, times over the time
    /// available.
    fn slack_scales(&self) -> [f64; 10] {
        let time = self.time_available.abs().max(SCALE_FLOOR);
        let excess = self.excess();
        let mut scales = [time; 10];
        scales[Constraint::Speed1 as usize] = self.velocity_limits[0];
        scales[Constraint::Speed2 as usize] = self.velocity_limits[1];
        scales[Constraint::Direction1 as usize] =
            excess[0].abs().max(SCALE_FLOOR) * self.velocity_limits[0];
        scales[Constraint::Direction2 as usize] =
            excess[1].abs().max(SCALE_FLOOR) * self.velocity_limits[1];
        scales
    }

    /// The smallest slack made dimensionless ([`SwingProblem::slack_scales`]) at θ̇₁; a NaN
    /// anywhere (a zero speed change) reads as −∞, as in `slacks`. It runs ~70 times per
    /// [`SwingProblem::margin`], with the excess computed once.
    #[inline]
    fn min_normalized_slack(
        &self,
        excess: [f64; 2],
        inverse_scales: &[f64; 10],
        theta1_dot: f64,
    ) -> f64 {
        let values = self.raw_slacks(excess, theta1_dot);
        let mut min = f64::INFINITY;
        let mut nan = false;
        for (v, s) in values.iter().zip(inverse_scales) {
            let v = v * s;
            nan |= v.is_nan();
            min = min.min(v);
        }
        if nan {
            f64::NEG_INFINITY
        } else {
            min
        }
    }

    /// The feasibility margin: the largest, over θ̇₁ ∈ [−ω₁, ω₁], of the smallest normalised
    /// slack. Non-negative (up to the search's resolution) exactly when a feasible θ̇₁ exists,
    /// and continuous in the pose, so the planner can climb it to find feasible ranges of
    /// contacts narrower than its sampling step. A grid of [`MARGIN_GRID`] points, then golden
    /// section around the best.
    pub fn margin(&self) -> f64 {
        let inverse_scales = self.slack_scales().map(|s| 1.0 / s);
        let excess = self.excess();
        let score = |x: f64| self.min_normalized_slack(excess, &inverse_scales, x);
        let w1 = self.velocity_limits[0];
        let step = 2.0 * w1 / MARGIN_GRID as f64;
        let (mut best_x, mut best) = (0.0, f64::NEG_INFINITY);
        for k in 0..MARGIN_GRID {
            let x = -w1 + step * (k as f64 + 0.5);
            let v = score(x);
            if v > best {
                (best_x, best) = (x, v);
            }
        }
        let x = crate::math::golden_section_max(
            score,
            best_x - step,
            best_x + step,
            MARGIN_TOLERANCE * w1,
        );
        best.max(score(x))
    }

    /// Whether every constraint holds at θ̇₁ (the direction constraints strictly).
    pub fn is_feasible(&self, theta1_dot: f64) -> bool {
        let s = self.slacks(theta1_dot);
        s[2] > 0.0 && s[3] > 0.0 && s.iter().all(|&v| v >= 0.0)
    }

    /// The θ̇₁ interval on which the linear constraints (speed limits, no reversal, directions)
    /// hold, if any.
    fn linear_domain(&self) -> Option<(f64, f64)> {
        let [e1, e2] = self.excess();
        if e1 == 0.0 || e2 == 0.0 {
            return None; // a joint that must only coast: measure zero, not planned for
        }
        let [v1, v2] = self.start_velocity;
        let (lo, hi) = joint_velocity_range(self.velocity_limits[0], v1, e1);
        // θ̇₂ = λ₁ + λ₂θ̇₁ must lie in joint 2's range.
        let (y_lo, y_hi) = joint_velocity_range(self.velocity_limits[1], v2, e2);
        let (mut lo, mut hi) = (lo, hi);
        let VelocityLine { lambda1, lambda2 } = self.line;
        if lambda2 == 0.0 {
            if lambda1 < y_lo || lambda1 > y_hi {
                return None;
            }
        } else {
            let a = (y_lo - lambda1) / lambda2;
            let b = (y_hi - lambda1) / lambda2;
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
        (lo < hi).then_some((lo, hi))
    }

    /// The feasible set of θ̇₁ as a union of disjoint closed intervals, ascending (rad/s).
    ///
    /// Breakpoints are the exact real roots of the cubic forms of the (31) constraints (see the
    /// module docs) inside the linear domain; each piece between breakpoints is kept when the
    /// constraints hold at its midpoint. Isolated feasible points are dropped.
    pub fn feasible_theta1_dot(&self) -> Vec<Interval> {
        self.feasible_set().as_slice().to_vec()
    }

    /// [`SwingProblem::feasible_theta1_dot`] without heap allocation.
    pub fn feasible_set(&self) -> FeasibleSet {
        self.feasible_set_ordered(SweepOrder::default()).0
    }

    /// [`SwingProblem::feasible_set`], sweeping the cubic forms in `order`, with the order to
    /// sweep them in next time at a nearby pose: the form that emptied the candidate set, or
    /// else the last one that cut it, moved to the front (swept first, a form that bounds the
    /// set leaves the others' signs certain).
    ///
    /// The same set as [`SwingProblem::feasible_set_all_knots`] for every order (the same
    /// knots, bit for bit, and the same midpoint test of each piece between them), computed
    /// as a sweep: the candidate θ̇₁ set starts as the linear domain and each cubic form in
    /// turn keeps only where it is non-negative. A form whose sign is certain on a candidate
    /// interval ([`crate::math::cubic_sign_on`]) keeps or drops it whole; otherwise only its
    /// roots in monotone pieces that meet the candidate set are computed
    /// ([`crate::math::cubic_roots_in_where`]). Pieces outside the candidate set fail some
    /// form, so their midpoint test is skipped; an empty candidate set ends the sweep.
    pub fn feasible_set_ordered(&self, order: SweepOrder) -> (FeasibleSet, SweepOrder) {
        let mut out = FeasibleSet::default();
        let Some((lo, hi)) = self.linear_domain() else {
            return (out, order);
        };
        let mut knots = Knots {
            at: [0.0; MAX_KNOTS],
            len: 2,
        };
        knots.at[0] = lo;
        knots.at[1] = hi;
        let mut live = Candidates::new(lo, hi);
        // The forms are polynomials in u₁ = θ̇₁ − θ̇₁⁰; their roots shift back to θ̇₁.
        let v1 = self.start_velocity[0];
        let forms = self.cubic_forms();
        let mut cut_last = None;
        for &index in &order.0 {
            let index = usize::from(index) % CUBIC_FORMS;
            match live.sweep(&forms[index], v1, (lo, hi), &mut knots) {
                Sweep::Unchanged => {}
                Sweep::Cut => cut_last = Some(index),
                Sweep::Emptied => return (out, order.to_front(index)),
            }
        }
        let knots = &mut knots.at[..knots.len];
        knots.sort_unstable_by(|a, b| a.total_cmp(b));
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mid = 0.5 * (a + b);
            if b <= a || !live.contains(mid) || !self.is_feasible(mid) {
                continue;
            }
            out.extend_or_push(a, b);
        }
        (out, cut_last.map_or(order, |index| order.to_front(index)))
    }

    /// The feasible set from every knot: the linear domain's ends and all real roots of the
    /// six cubic forms, each piece between neighbouring knots kept when the constraints hold
    /// at its midpoint. The reference for [`SwingProblem::feasible_set`] (tests).
    #[doc(hidden)]
    pub fn feasible_set_all_knots(&self) -> FeasibleSet {
        let mut out = FeasibleSet::default();
        let Some((lo, hi)) = self.linear_domain() else {
            return out;
        };
        let mut knots = [0.0; MAX_KNOTS];
        knots[0] = lo;
        knots[1] = hi;
        let mut n = 2;
        // The forms are polynomials in u₁ = θ̇₁ − θ̇₁⁰; their roots shift back to θ̇₁.
        let v1 = self.start_velocity[0];
        for poly in self.cubic_forms() {
            for &r in crate::math::cubic_roots_in(poly, lo - v1, hi - v1).as_slice() {
                if n < MAX_KNOTS {
                    knots[n] = (r + v1).clamp(lo, hi);
                    n += 1;
                }
            }
        }
        let knots = &mut knots[..n];
        knots.sort_unstable_by(|a, b| a.total_cmp(b));
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b <= a || !self.is_feasible(0.5 * (a + b)) {
                continue;
            }
            out.extend_or_push(a, b);
        }
        out
    }

    /// The six (31) constraints `U_j − L_i ≥ 0` multiplied by `|u₁||u₂|`, as polynomials in
    /// `u₁ = θ̇₁ − θ̇₁⁰` (coefficients ascending, degree ≤ 3), with `u₂ = λ₁′ + λ₂u₁`,
    /// `λ₁′ = λ₁ + λ₂θ̇₁⁰ − θ̇₂⁰`. Valid on the linear domain, where the signs of u₁ and u₂ are
    /// those of e₁ and e₂. From rest, `u = θ̇` and `λ₁′ = λ₁`.
    fn cubic_forms(&self) -> [[f64; 4]; CUBIC_FORMS] {
        let [dt1, dt2] = self.excess();
        let (s1, s2) = (dt1.signum(), dt2.signum());
        let [d1, d2] = self.acceleration_limits;
        let [v1, v2] = self.start_velocity;
        let l2 = self.line.lambda2;
        let l1 = if v1 == 0.0 && v2 == 0.0 {
            self.line.lambda1
        } else {
            self.line.lambda1 + l2 * v1 - v2
        };
        let xy = [0.0, l1, l2, 0.0]; // u₁u₂
        let p = scale4(xy, s1 * s2); // |u₁||u₂|
        let t1p = scale4([l1, l2, 0.0, 0.0], dt1.abs() * s2); // T₁·P
        let t2p = scale4([0.0, 1.0, 0.0, 0.0], dt2.abs() * s1); // T₂·P
        let l1p = scale4([0.0, 0.0, l1, l2], s2 / d1); // |u₁|/δ₁ · P
        let l2p = add4(
            scale4([0.0, l1 * l1, 2.0 * l1 * l2, l2 * l2], s1 / d2), // |u₂|/δ₂ · P
            scale4(add4(t1p, scale4(t2p, -1.0)), -2.0),
        );
        let u1p = scale4(t1p, 2.0);
        let u2p = add4(scale4(t2p, 4.0), scale4(t1p, -2.0));
        let u3p = add4(scale4(p, 2.0 * self.time_available), scale4(t1p, -2.0));
        let sub = |u: [f64; 4], l: [f64; 4]| add4(u, scale4(l, -1.0));
        [
            sub(u1p, l1p),
            sub(u2p, l1p),
            sub(u3p, l1p),
            sub(u1p, l2p),
            sub(u2p, l2p),
            sub(u3p, l2p),
        ]
    }

    /// The timings for a feasible θ̇₁: `τ₁` at the midpoint of `[L, U]`, then τ and τ₂
    /// (NOTES §3). `None` if the state is infeasible.
    pub fn timing(&self, theta1_dot: f64) -> Option<SwingTiming> {
        if !self.is_feasible(theta1_dot) {
            return None;
        }
        let w = [theta1_dot, self.line.theta2_dot(theta1_dot)];
        let u = [w[0] - self.start_velocity[0], w[1] - self.start_velocity[1]];
        let [e1, e2] = self.excess();
        let (t1, t2) = (e1 / u[0], e2 / u[1]);
        let lower = (u[0].abs() / self.acceleration_limits[0])
            .max(u[1].abs() / self.acceleration_limits[1] - 2.0 * (t1 - t2));
        let upper = (2.0 * t1)
            .min(4.0 * t2 - 2.0 * t1)
            .min(2.0 * (self.time_available - t1));
        let tau1 = 0.5 * (lower + upper);
        let tau = t1 + 0.5 * tau1;
        let tau2 = tau1 + 2.0 * (t1 - t2);
        Some(SwingTiming {
            tau,
            tau1,
            tau2,
            accelerations: [u[0] / tau1, u[1] / tau2],
            tau1_bounds: [lower, upper],
        })
    }

    /// Value of polynomial-form constraint `index` at θ̇₁ (used by tests).
    #[doc(hidden)]
    pub fn cubic_form_value(&self, index: usize, theta1_dot: f64) -> f64 {
        poly_eval(
            &self.cubic_forms()[index],
            theta1_dot - self.start_velocity[0],
        )
    }
}

/// The speed constraint of one joint: `ω − |θ̇|`, and for a joint already moving (`θ̇⁰ ≠ 0`)
/// also `θ̇ sign(θ̇⁰)` (no reversal); rad/s.
#[inline(always)]
fn speed_slack(omega: f64, w: f64, v0: f64) -> f64 {
    let limit = omega - w.abs();
    if v0 == 0.0 {
        limit
    } else {
        limit.min(w * v0.signum())
    }
}

/// The joint velocities (rad/s) allowed by the speed limit `omega`, no reversal of a start
/// speed `v0` and the direction of the excess displacement `excess` (`θ̇ − θ̇⁰` of its sign).
fn joint_velocity_range(omega: f64, v0: f64, excess: f64) -> (f64, f64) {
    let (mut lo, mut hi) = if excess > 0.0 {
        ((-omega).max(v0), omega)
    } else {
        (-omega, omega.min(v0))
    };
    if v0 > 0.0 {
        lo = lo.max(0.0);
    } else if v0 < 0.0 {
        hi = hi.min(0.0);
    }
    (lo, hi)
}

/// The number of cubic forms of the (31) constraints ([`SwingProblem::cubic_forms`]).
const CUBIC_FORMS: usize = 6;

/// The order in which [`SwingProblem::feasible_set_ordered`] sweeps the six cubic forms (a
/// permutation of their indices); only the work depends on it, never the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepOrder(pub [u8; CUBIC_FORMS]);

impl Default for SweepOrder {
    fn default() -> Self {
        SweepOrder([0, 1, 2, 3, 4, 5])
    }
}

impl SweepOrder {
    /// This order with form `index` moved to the front, the others keeping their order.
    fn to_front(self, index: usize) -> SweepOrder {
        let mut next = self.0;
        if let Some(at) = next.iter().position(|&i| usize::from(i) == index) {
            next[..=at].rotate_right(1);
        }
        SweepOrder(next)
    }
}

/// The knots of [`SwingProblem::feasible_set`]: the linear domain's ends and the roots found.
struct Knots {
    at: [f64; MAX_KNOTS],
    len: usize,
}

/// What one form did to the candidate set in [`Candidates::sweep`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sweep {
    /// Non-negative on all of it (as far as its sign is certain).
    Unchanged,
    /// Removed part of it.
    Cut,
    /// Removed all of it.
    Emptied,
}

/// The candidate θ̇₁ set of [`SwingProblem::feasible_set`]'s sweep: disjoint intervals,
/// ascending, on which every cubic form swept so far may be non-negative.
struct Candidates {
    items: [(f64, f64); MAX_KNOTS],
    len: usize,
}

/// How far (relative) a monotone piece may miss the candidate set and still have its root
/// computed in [`Candidates::sweep`]: the piece ends shift by `θ̇₁⁰` and back, a few
/// roundings; 1e-12 keeps the test conservative.
const PIECE_SLACK: f64 = 1e-12;

impl Candidates {
    fn new(lo: f64, hi: f64) -> Self {
        let mut items = [(0.0, 0.0); MAX_KNOTS];
        items[0] = (lo, hi);
        Candidates { items, len: 1 }
    }

    /// Whether `x` lies in a candidate interval.
    fn contains(&self, x: f64) -> bool {
        self.items[..self.len]
            .iter()
            .any(|&(a, b)| a <= x && x <= b)
    }

    /// Whether the θ̇₁ range `[a, b]` meets a candidate interval (up to [`PIECE_SLACK`]).
    fn meets(&self, a: f64, b: f64) -> bool {
        let slack = PIECE_SLACK * (1.0 + a.abs().max(b.abs()));
        self.items[..self.len]
            .iter()
            .any(|&(x, y)| a <= y + slack && b >= x - slack)
    }

    /// Keep only where the form `poly` (in `u₁ = θ̇₁ − v1`, on the linear domain `[lo, hi]`)
    /// may be non-negative; its roots in the candidate set are appended to `knots` exactly as
    /// [`SwingProblem::feasible_set_all_knots`] computes them.
    fn sweep(
        &mut self,
        poly: &[f64; 4],
        v1: f64,
        (lo, hi): (f64, f64),
        knots: &mut Knots,
    ) -> Sweep {
        let signs = self.drop_negative(poly, v1);
        if self.len == 0 {
            return Sweep::Emptied;
        }
        if !signs.uncertain {
            return if signs.dropped {
                Sweep::Cut
            } else {
                Sweep::Unchanged
            };
        }
        let cuts = self.roots_in(poly, v1, (lo, hi), knots);
        let changed = self.split_at(poly, v1, &cuts.at[..cuts.len]) || signs.dropped;
        match (self.len, changed) {
            (0, _) => Sweep::Emptied,
            (_, true) => Sweep::Cut,
            _ => Sweep::Unchanged,
        }
    }

    /// Certain signs first: drop the candidates on which `poly` is certainly negative (a form
    /// positive on a candidate has no root there).
    fn drop_negative(&mut self, poly: &[f64; 4], v1: f64) -> SignPass {
        let mut uncertain = false;
        let mut kept = 0;
        for i in 0..self.len {
            let (a, b) = self.items[i];
            let sign = crate::math::cubic_sign_on(poly, a - v1, b - v1);
            if sign != Some(false) {
                self.items[kept] = (a, b);
                kept += 1;
                uncertain |= sign.is_none();
            }
        }
        let dropped = kept < self.len;
        self.len = kept;
        SignPass { dropped, uncertain }
    }

    /// The roots of `poly` on `[lo, hi]` where they may meet a candidate, clamped to `[lo, hi]`,
    /// ascending; each is also appended to `knots` (while either has room).
    fn roots_in(&self, poly: &[f64; 4], v1: f64, (lo, hi): (f64, f64), knots: &mut Knots) -> Cuts {
        let roots = crate::math::cubic_roots_in_where(*poly, lo - v1, hi - v1, |a, b| {
            self.meets(a + v1, b + v1)
        });
        let mut cuts = Cuts {
            at: [0.0; MAX_KNOTS],
            len: 0,
        };
        for &r in roots.as_slice() {
            let x = (r + v1).clamp(lo, hi);
            if knots.len < MAX_KNOTS {
                knots.at[knots.len] = x;
                knots.len += 1;
                cuts.at[cuts.len] = x;
                cuts.len += 1;
            }
        }
        cuts
    }

    /// Split the candidates at the ascending `cuts`; keep the pieces where the form is ≥ 0 (or
    /// too close to zero to tell) at the midpoint. Returns whether a piece was removed.
    fn split_at(&mut self, poly: &[f64; 4], v1: f64, cuts: &[f64]) -> bool {
        let mut next = [(0.0, 0.0); MAX_KNOTS];
        let mut len = 0;
        let mut push = |a: f64, b: f64| match next[..len].last_mut() {
            Some(last) if last.1 == a => last.1 = b,
            _ if len < MAX_KNOTS => {
                next[len] = (a, b);
                len += 1;
            }
            _ => {}
        };
        let mut changed = false;
        for &(a, b) in &self.items[..self.len] {
            let mut start = a;
            for end in cuts
                .iter()
                .copied()
                .filter(|&r| r > a && r < b)
                .chain(std::iter::once(b))
            {
                let mid = 0.5 * (start + end);
                if crate::math::cubic_sign_on(poly, mid - v1, mid - v1) != Some(false) {
                    push(start, end);
                } else {
                    changed = true;
                }
                start = end;
            }
        }
        self.items[..len].copy_from_slice(&next[..len]);
        self.len = len;
        changed
    }
}

/// What [`Candidates::drop_negative`] did.
#[derive(Debug, Clone, Copy)]
struct SignPass {
    /// A candidate was dropped.
    dropped: bool,
    /// The form's sign was uncertain on a candidate kept.
    uncertain: bool,
}

/// A form's roots in the candidate set, clamped and ascending ([`Candidates::roots_in`]).
struct Cuts {
    at: [f64; MAX_KNOTS],
    len: usize,
}

fn add4(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

fn scale4(a: [f64; 4], s: f64) -> [f64; 4] {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s]
}

/// Breakpoints of the feasible set: the linear domain's two ends and at most three roots of
/// each of the six cubic forms.
const MAX_KNOTS: usize = 2 + 6 * 3;

/// The most disjoint intervals a feasible set can have: every other piece between breakpoints.
pub const MAX_INTERVALS: usize = MAX_KNOTS / 2;

/// A feasible θ̇₁ set of disjoint closed intervals, ascending, stored inline (no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibleSet {
    items: [Interval; MAX_INTERVALS],
    len: usize,
}

impl Default for FeasibleSet {
    fn default() -> Self {
        FeasibleSet {
            items: [Interval { lo: 0.0, hi: 0.0 }; MAX_INTERVALS],
            len: 0,
        }
    }
}

impl FeasibleSet {
    /// The intervals, ascending (rad/s).
    pub fn as_slice(&self) -> &[Interval] {
        &self.items[..self.len]
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// A set of at most [`MAX_INTERVALS`] intervals given ascending and disjoint (as the
    /// frictional task's, [`crate::frictional_task`]); intervals past the capacity are dropped,
    /// so the set never claims a θ̇₁ it was not given.
    pub fn from_slice(intervals: &[Interval]) -> Self {
        let mut out = FeasibleSet::default();
        for iv in intervals.iter().take(MAX_INTERVALS) {
            out.items[out.len] = *iv;
            out.len += 1;
        }
        out
    }

    /// Append `[a, b]`, merged into the last interval when it ends at `a`.
    fn extend_or_push(&mut self, a: f64, b: f64) {
        match self.items[..self.len].last_mut() {
            Some(last) if last.hi == a => last.hi = b,
            _ if self.len < MAX_INTERVALS => {
                self.items[self.len] = Interval { lo: a, hi: b };
                self.len += 1;
            }
            _ => {}
        }
    }
}

impl std::ops::Deref for FeasibleSet {
    type Target = [Interval];
    fn deref(&self) -> &[Interval] {
        self.as_slice()
    }
}

impl<'a> IntoIterator for &'a FeasibleSet {
    type Item = &'a Interval;
    type IntoIter = std::slice::Iter<'a, Interval>;
    fn into_iter(self) -> Self::IntoIter {
        self.as_slice().iter()
    }
}

/// The joint angles, velocities and accelerations of a bang-coast swing at `elapsed`
/// seconds after its start (rad, rad/s, rad/s²); before 0 the arm rests at `θ⁰`, and the
/// profile is extended past the impact by coasting.
pub fn swing_state(
    initial: [f64; 2],
    timing: &SwingTiming,
    elapsed: f64,
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    swing_state_from(initial, [0.0; 2], timing, elapsed)
}

/// [`swing_state`] for joints at `initial` (rad) moving at `initial_velocity` (rad/s) when
/// the speed change starts (`elapsed = 0`): before it they coast at `initial_velocity`, after
/// the impact at the hit velocity. Identical to [`swing_state`] for zero `initial_velocity`.
pub fn swing_state_from(
    initial: [f64; 2],
    initial_velocity: [f64; 2],
    timing: &SwingTiming,
    elapsed: f64,
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let mut theta = [0.0; 2];
    let mut rate = [0.0; 2];
    let mut accel = [0.0; 2];
    let taus = [timing.tau1, timing.tau2];
    let t = elapsed.max(0.0);
    let before = elapsed.min(0.0);
    for k in 0..2 {
        let (a, v0) = (timing.accelerations[k], initial_velocity[k]);
        theta[k] = initial[k] + v0 * before;
        if t <= taus[k] {
            theta[k] += v0 * t + 0.5 * a * t * t;
            rate[k] = v0 + a * t;
            if elapsed >= 0.0 {
                accel[k] = a;
            }
        } else {
            let v = v0 + a * taus[k];
            theta[k] += v0 * taus[k] + 0.5 * a * taus[k] * taus[k] + v * (t - taus[k]);
            rate[k] = v;
        }
    }
    (theta, rate, accel)
}

/// One commanded swing: from the arm's state `from` it coasts, changes speed at
/// `motion_start` with `timing`, and coasts on after the impact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwingSegment {
    /// The state the swing takes over from (its time is when the segment begins).
    pub from: ArmStart,
    /// When the speed change starts, `hit_time − τ` (s).
    pub motion_start: f64,
    /// The swing timings.
    pub timing: SwingTiming,
}

impl SwingSegment {
    /// Commanded angles, velocities and accelerations at `t` (s) (rad, rad/s, rad/s²); before
    /// `from.time` the state extends back by coasting.
    pub fn state_at(&self, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let at_start = self.from.coast_to(self.motion_start);
        swing_state_from(
            at_start.theta,
            at_start.theta_dot,
            &self.timing,
            t - self.motion_start,
        )
    }
}

/// The commanded state at `t` (s) of a chain of swings, each taking over from its
/// predecessor's commanded state at its `from.time` (ascending): the last segment begun by
/// `t` rules (the first before any has begun).
pub fn chain_state_at(segments: &[SwingSegment], t: f64) -> Option<([f64; 2], [f64; 2], [f64; 2])> {
    let index = segments.iter().rposition(|s| s.from.time <= t).unwrap_or(0);
    segments.get(index).map(|s| s.state_at(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// NOTES §1.4: the left end of the feasible θ₁ range at hit time 0.39 is
    /// θ̇₁min(τ − |θ̇₁min|/(2δ₁)) = −0.28634 with θ̇₁min = −0.85, δ₁ = 8, τ = 0.39.
    #[test]
    fn fig6_left_end_is_the_joint1_displacement_limit() {
        let d = max_displacement(0.39, 0.85, 8.0);
        assert!((d - 0.28634).abs() < 1e-5);
    }

    /// NOTES §1.5: the hexagon's τ₁ = 0.2146 and τ₂ = 0.1594 from the printed state
    /// x = (−0.052, 2.163, −0.352, −4.769), τ_max = 0.3, τ_p = 5.2 ms, initial pose (0, 3).
    #[test]
    fn hexagon_experiment_timings_reproduce() {
        let arm = ArmParams::default();
        let theta = [-0.052, 2.163];
        let (w1, w2) = (-0.352, -4.769);
        // Any line through (w1, w2) will do for timing; use slope 0.
        let line = VelocityLine {
            lambda1: w2,
            lambda2: 0.0,
        };
        let swing = SwingProblem::new(&arm, theta, line, 0.3 - 0.0052);
        let t = swing.timing(w1).expect("feasible");
        assert!((t.tau1 - 0.2146).abs() < 5e-4, "tau1 = {}", t.tau1);
        assert!((t.tau2 - 0.1594).abs() < 5e-4, "tau2 = {}", t.tau2);
        assert!((t.tau1_bounds[0] - 0.13505).abs() < 1e-4);
        assert!((t.tau1_bounds[1] - 0.29415).abs() < 1e-4);
    }

    #[test]
    fn profile_reaches_pose_and_velocity_at_impact() {
        let arm = ArmParams::default();
        let line = VelocityLine {
            lambda1: -4.769,
            lambda2: 0.0,
        };
        let swing = SwingProblem::new(&arm, [-0.052, 2.163], line, 0.3);
        let t = swing.timing(-0.352).unwrap();
        let (theta, rate, _) = swing_state(arm.initial_angles, &t, t.tau);
        assert!((theta[0] + 0.052).abs() < 1e-12 && (theta[1] - 2.163).abs() < 1e-12);
        assert!((rate[0] + 0.352).abs() < 1e-12 && (rate[1] + 4.769).abs() < 1e-12);
    }
}
