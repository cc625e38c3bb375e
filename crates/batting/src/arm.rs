//! The two-link arm with a bat (paper Sec. III-A, III-C, III-E and Table I).
//!
//! Joint angles: θ₁ is link 1's angle from the horizontal at J₁ (the origin), θ₂ is link 2's
//! angle relative to link 1 (eq. (15)). The bat is welded to link 2 and spans distances
//! `(l₂, l₂ + l_b]` from J₂ along `l̂₂` (eq. (18)).
//!
//! **Inertia conventions** (NOTES §0, §1.2, §2 items 8-10): Table I's σ₂ and σ_b are about
//! J₂ (σ_b = 0.0032 + m_b d_b² = 0.0704); σ₁ is used as given about J₁ (the `joint`
//! reading, which reproduces the polygon example), or about link 1's centre of mass when
//! [`ArmParams::sigma1_about_com`] is set (the parallel-axis-consistent reading).

use crate::error::{finite, non_negative, positive, range, BattingError};
use crate::math::{cross, perp, unit, wrap_angle, Vec2};
use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Which face of the bat strikes: the contact normal is `face · l̂₂⊥` (NOTES §0, §2 item 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Face {
    /// `n = −l̂₂⊥` (so `l̂₂ = n⊥`): the face used with `Θ₂ = [−0.9, 3.1]`.
    Minus,
    /// `n = +l̂₂⊥`: the face used with the mirrored `Θ₂ = [−3.1, 0.9]`.
    Plus,
}

impl Face {
    /// `−1` or `+1`.
    pub fn sign(self) -> f64 {
        match self {
            Face::Minus => -1.0,
            Face::Plus => 1.0,
        }
    }
}

/// Which kinetic energy is minimised (Sec. III-E).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EnergyModel {
    /// `T = ½ θ̇ᵀ M(θ) θ̇` with the rigid-body mass matrix (NOTES §2 item 11). Default.
    #[default]
    Physical,
    /// The printed `T₁ = ½σ₁θ̇₁²`, `T_i = ½σ_iθ̇₂² + ½m_i l₁²θ̇₁² + m_i d_i l₁ cos θ₂ (θ̇₁² + θ̇₁θ̇₂)`.
    Paper,
}

impl EnergyModel {
    /// The name used in files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            EnergyModel::Physical => "physical",
            EnergyModel::Paper => "paper",
        }
    }
}

/// Physical parameters and limits of the arm. Defaults are Table I (WAM joints 2 and 4).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmParams {
    /// Length of link 1, J₁ to J₂ (m).
    pub l1: f64,
    /// Length of link 2 up to the bat (m).
    pub l2: f64,
    /// Length of the bat (m).
    pub lb: f64,
    /// Distance from J₁ to link 1's centre of mass (m).
    pub d1: f64,
    /// Distance from J₂ to link 2's centre of mass (m).
    pub d2: f64,
    /// Distance from J₂ to the bat's centre of mass (m).
    pub db: f64,
    /// Mass of link 1 (kg).
    pub m1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Mass of the bat (kg).
    pub mb: f64,
    /// Moment of inertia of link 1 about J₁ (or about its COM, see `sigma1_about_com`) (kg·m²).
    pub sigma1: f64,
    /// Moment of inertia of link 2 about J₂ (kg·m²).
    pub sigma2: f64,
    /// Moment of inertia of the bat about J₂ (kg·m²).
    pub sigmab: f64,
    /// Read `sigma1` as about link 1's centre of mass ("com1", NOTES §5) instead of about J₁.
    pub sigma1_about_com: bool,
    /// Joint range Θ₁ (rad); angles are not wrapped (it reaches 3.571).
    pub theta1_range: [f64; 2],
    /// Joint range Θ₂ (rad), within (−π, π].
    pub theta2_range: [f64; 2],
    /// Joint speed limits: `θ̇_k ∈ [−ω_k, ω_k]` (rad/s), Ω₁ and Ω₂ of Table I.
    pub velocity_limits: [f64; 2],
    /// Joint acceleration limits δ_k: `θ̈_k ∈ [−δ_k, δ_k]` (rad/s²), Φ₁ and Φ₂ of Table I.
    pub acceleration_limits: [f64; 2],
    /// The pose the swing starts from, at rest (rad); NOTES §0 uses (0, 3).
    pub initial_angles: [f64; 2],
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            l1: 0.55,
            l2: 0.35,
            lb: 0.265,
            d1: 0.3426,
            d2: 0.1446,
            db: 0.4423,
            m1: 5.6772,
            m2: 1.0651,
            mb: 0.3433,
            sigma1: 0.2929,
            sigma2: 0.0412,
            sigmab: 0.0704,
            sigma1_about_com: false,
            theta1_range: [-0.429, 3.571],
            theta2_range: [-0.9, 3.1],
            velocity_limits: [0.85, 5.0],
            acceleration_limits: [8.0, 60.0],
            initial_angles: [0.0, 3.0],
        }
    }
}

/// Why an inverse-kinematics branch has no pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkFailure {
    /// `|nᵀp| > l₁`: the reachability condition (19) fails.
    Unreachable,
    /// The contact is not on the bat: `a ∉ (l₂, l₂ + l_b]` (18).
    OffBat,
    /// The pose lies outside Θ₁ × Θ₂.
    JointRange,
}

/// The link directions and the contact's distance along link 2 of one IK branch, before any
/// angle is taken: the first, trigonometry-free half of [`ArmParams::inverse_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseDirections {
    /// `l̂₁` (unit) of eq. (20).
    pub l1_hat: Vec2,
    /// `l̂₂` (unit) of eq. (16).
    pub l2_hat: Vec2,
    /// Distance `a` of the contact from J₂ along link 2 (m), in `(l₂, l₂ + l_b]`.
    pub bat_distance: f64,
}

/// A pose that puts the bat's face on a contact point with the given normal (eqs. (16)-(18)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles (θ₁, θ₂) (rad), θ₁ in Θ₁ and θ₂ in Θ₂.
    pub theta: [f64; 2],
    /// Distance `a` of the contact from J₂ along link 2 (m), in `(l₂, l₂ + l_b]`.
    pub bat_distance: f64,
    /// The face that strikes.
    pub face: Face,
}

impl ArmParams {
    /// Check every parameter; `prefix` names the section in error messages (e.g. `arm`).
    pub fn validate(&self, prefix: &str) -> Result<(), BattingError> {
        let f = |name: &str| format!("{prefix}.{name}");
        for (name, v) in [("l1", self.l1), ("l2", self.l2), ("lb", self.lb)] {
            positive(&f(name), v)?;
        }
        for (name, v) in [("d1", self.d1), ("d2", self.d2), ("db", self.db)] {
            non_negative(&f(name), v)?;
        }
        for (name, v) in [("m1", self.m1), ("m2", self.m2), ("mb", self.mb)] {
            non_negative(&f(name), v)?;
        }
        for (name, v) in [
            ("sigma1", self.sigma1),
            ("sigma2", self.sigma2),
            ("sigmab", self.sigmab),
        ] {
            non_negative(&f(name), v)?;
        }
        range(&f("theta1_range"), self.theta1_range)?;
        range(&f("theta2_range"), self.theta2_range)?;
        if self.theta1_range[1] - self.theta1_range[0] >= TAU {
            return Err(BattingError::field(
                f("theta1_range"),
                "must be narrower than 2π",
            ));
        }
        let pi = std::f64::consts::PI;
        if self.theta2_range[0] < -pi || self.theta2_range[1] > pi {
            return Err(BattingError::field(
                f("theta2_range"),
                "must lie within [−π, π]",
            ));
        }
        for k in 0..2 {
            positive(
                &format!("{prefix}.velocity_limits[{k}]"),
                self.velocity_limits[k],
            )?;
            positive(
                &format!("{prefix}.acceleration_limits[{k}]"),
                self.acceleration_limits[k],
            )?;
            finite(
                &format!("{prefix}.initial_angles[{k}]"),
                self.initial_angles[k],
            )?;
        }
        let [t1, t2] = self.initial_angles;
        if t1 < self.theta1_range[0] || t1 > self.theta1_range[1] {
            return Err(BattingError::field(
                f("initial_angles"),
                "θ₁⁰ lies outside theta1_range",
            ));
        }
        if t2 < self.theta2_range[0] || t2 > self.theta2_range[1] {
            return Err(BattingError::field(
                f("initial_angles"),
                "θ₂⁰ lies outside theta2_range",
            ));
        }
        let m = self.mass_matrix(0.0);
        if m.determinant() <= 0.0 || self.sigma2 + self.sigmab <= 0.0 {
            return Err(BattingError::field(
                f("sigma1"),
                "the arm's mass matrix must be positive definite",
            ));
        }
        Ok(())
    }

    /// The striking face, tied to the Θ₂ branch (NOTES §0): [`Face::Minus`] for a range centred
    /// at θ₂ ≥ 0 (Table I's `[−0.9, 3.1]`), [`Face::Plus`] for the mirrored `[−3.1, 0.9]`.
    pub fn face(&self) -> Face {
        if self.theta2_range[0] + self.theta2_range[1] >= 0.0 {
            Face::Minus
        } else {
            Face::Plus
        }
    }

    /// Unit vectors `l̂₁`, `l̂₂` along the links (eq. (15)).
    pub fn link_directions(&self, theta: [f64; 2]) -> (Vec2, Vec2) {
        (unit(theta[0]), unit(theta[0] + theta[1]))
    }

    /// Position of joint J₂, `l₁ l̂₁` (m).
    pub fn joint2(&self, theta: [f64; 2]) -> Vec2 {
        unit(theta[0]) * self.l1
    }

    /// Whether a contact at distance `a` (m) from J₂ along link 2 lies on the bat,
    /// `l₂ < a ≤ l₂ + l_b` (18).
    #[inline]
    pub fn on_bat(&self, a: f64) -> bool {
        a > self.l2 && a <= self.l2 + self.lb
    }

    /// The point at distance `a` from J₂ along link 2 (m).
    pub fn link2_point(&self, theta: [f64; 2], a: f64) -> Vec2 {
        let (l1_hat, l2_hat) = self.link_directions(theta);
        l1_hat * self.l1 + l2_hat * a
    }

    /// The ends of the bat, at `l₂` and `l₂ + l_b` from J₂ (m).
    pub fn bat_segment(&self, theta: [f64; 2]) -> (Vec2, Vec2) {
        (
            self.link2_point(theta, self.l2),
            self.link2_point(theta, self.l2 + self.lb),
        )
    }

    /// The striking face's outward normal (into the object), `face · l̂₂⊥`.
    pub fn face_normal(&self, theta: [f64; 2]) -> Vec2 {
        perp(unit(theta[0] + theta[1])) * self.face().sign()
    }

    /// Contact Jacobian at a world point `p` rigidly attached to link 2: `v = J θ̇` with
    /// `J = [p⊥, (p − J₂)⊥]`; on the bat this is eq. (24), `[l₁l̂₁⊥ + a l̂₂⊥, a l̂₂⊥]`.
    pub fn contact_jacobian(&self, theta: [f64; 2], p: Vec2) -> Matrix2<f64> {
        let c1 = perp(p);
        let c2 = perp(p - self.joint2(theta));
        Matrix2::new(c1.x, c2.x, c1.y, c2.y)
    }

    /// The mass-matrix sums `(σ₁ about joint 1 (kg·m²), σ₂ + σ_b (kg·m²), m₂d₂ + m_b d_b (kg·m),
    /// m₂ + m_b (kg))` of the links beyond joint 1.
    pub fn inertia_sums(&self) -> (f64, f64, f64, f64) {
        let s = self.sigma2 + self.sigmab;
        let d = self.m2 * self.d2 + self.mb * self.db;
        let m = self.m2 + self.mb;
        let sigma1_joint = if self.sigma1_about_com {
            self.sigma1 + self.m1 * self.d1 * self.d1
        } else {
            self.sigma1
        };
        (sigma1_joint, s, d, m)
    }

    /// The rigid-body mass matrix `M(θ)` (kg·m²), link 2 and the bat welded (NOTES §2 item 8):
    /// `M₁₁ = σ₁ + m l₁² + S + 2 l₁ D cos θ₂`, `M₁₂ = S + l₁ D cos θ₂`, `M₂₂ = S`, with
    /// `S = σ₂ + σ_b`, `D = m₂d₂ + m_b d_b`, `m = m₂ + m_b`.
    pub fn mass_matrix(&self, theta2: f64) -> Matrix2<f64> {
        let (s1, s, d, m) = self.inertia_sums();
        let c = self.l1 * d * theta2.cos();
        Matrix2::new(s1 + m * self.l1 * self.l1 + s + 2.0 * c, s + c, s + c, s)
    }

    /// The kinetic-energy matrix `K` with `T = ½ θ̇ᵀ K θ̇` under `model` (kg·m²). `Physical`
    /// is `M(θ)`; `Paper` is the printed Sec. III-E form, which uses θ̇₂² for the second link's
    /// and the bat's rotation where (θ̇₁ + θ̇₂)² is meant (NOTES §2 item 11).
    pub fn kinetic_matrix(&self, theta2: f64, model: EnergyModel) -> Matrix2<f64> {
        match model {
            EnergyModel::Physical => self.mass_matrix(theta2),
            EnergyModel::Paper => {
                let (_, s, d, m) = self.inertia_sums();
                let c = self.l1 * d * theta2.cos();
                Matrix2::new(self.sigma1 + m * self.l1 * self.l1 + 2.0 * c, c, c, s)
            }
        }
    }

    /// Kinetic energy of the arm and bat (J).
    pub fn kinetic_energy(&self, theta: [f64; 2], theta_dot: [f64; 2], model: EnergyModel) -> f64 {
        let k = self.kinetic_matrix(theta[1], model);
        let w = nalgebra::Vector2::new(theta_dot[0], theta_dot[1]);
        0.5 * w.dot(&(k * w))
    }

    /// Potential energy (J) relative to J₁'s height, Sec. III-E:
    /// `U = m₁gd₁ sin θ₁ + Σ_{i=2,b} m_i g (l₁ sin θ₁ + d_i sin(θ₁ + θ₂))`.
    pub fn potential_energy(&self, theta: [f64; 2], gravity: f64) -> f64 {
        let (s1, s12) = (theta[0].sin(), (theta[0] + theta[1]).sin());
        gravity
            * (self.m1 * self.d1 * s1
                + (self.m2 + self.mb) * self.l1 * s1
                + (self.m2 * self.d2 + self.mb * self.db) * s12)
    }

    /// Total mechanical energy `T + U` (J).
    pub fn energy(
        &self,
        theta: [f64; 2],
        theta_dot: [f64; 2],
        gravity: f64,
        model: EnergyModel,
    ) -> f64 {
        self.kinetic_energy(theta, theta_dot, model) + self.potential_energy(theta, gravity)
    }

    /// Gravity torques `G(θ) = ∂U/∂θ` (N·m).
    pub fn gravity_torque(&self, theta: [f64; 2], gravity: f64) -> [f64; 2] {
        let (c1, c12) = (theta[0].cos(), (theta[0] + theta[1]).cos());
        let d = self.m2 * self.d2 + self.mb * self.db;
        let g2 = gravity * d * c12;
        [
            gravity * (self.m1 * self.d1 + (self.m2 + self.mb) * self.l1) * c1 + g2,
            g2,
        ]
    }

    /// Coriolis and centrifugal torques `C(θ, θ̇) θ̇` (N·m) for `M(θ)`.
    pub fn coriolis_torque(&self, theta: [f64; 2], theta_dot: [f64; 2]) -> [f64; 2] {
        let (_, _, d, _) = self.inertia_sums();
        let h = self.l1 * d * theta[1].sin();
        let [w1, w2] = theta_dot;
        [-h * (2.0 * w1 * w2 + w2 * w2), h * w1 * w1]
    }

    /// Map θ₁ into Θ₁ by whole turns, if possible.
    fn theta1_in_range(&self, theta1: f64) -> Option<f64> {
        let [lo, hi] = self.theta1_range;
        let k = ((lo - theta1) / TAU).ceil();
        let t = theta1 + k * TAU;
        (t <= hi).then_some(t)
    }

    /// Inverse kinematics for one branch of eq. (20), `θ₁ = α ∓ β` (`branch` 0 takes `−β`,
    /// 1 takes `+β`), putting the striking face on the contact point `p` with inward object
    /// normal `n` (unit). θ₂ follows from the corrected eq. (21) (NOTES §2 item 5): `l̂₂ = n⊥`
    /// for face −1 and `−n⊥` for face +1, so `a = l̂₂ᵀ(p − J₂)` must lie in `(l₂, l₂ + l_b]`.
    pub fn inverse_kinematics(
        &self,
        p: Vec2,
        n: Vec2,
        branch: usize,
    ) -> Result<IkSolution, IkFailure> {
        self.pose_angles(self.pose_directions(p, n, branch)?)
    }

    /// [`ArmParams::inverse_kinematics`] up to its angles: (19), `l̂₁` of eq. (20), `l̂₂` of (16)
    /// and the contact distance of (18), the same numbers bit for bit.
    #[inline]
    pub fn pose_directions(
        &self,
        p: Vec2,
        n: Vec2,
        branch: usize,
    ) -> Result<PoseDirections, IkFailure> {
        let np = n.dot(&p);
        if np.abs() > self.l1 {
            return Err(IkFailure::Unreachable); // (19)
        }
        // (20) without trigonometry: with α the polar angle of the unit n and cos β = n̂ᵀp/l₁,
        // l̂₁ = unit(α ∓ β) = n cos β ∓ n⊥ sin β (sin β ≥ 0 for β = acos ∈ [0, π]).
        let cos_beta = (np / self.l1).clamp(-1.0, 1.0);
        let sin_beta = (1.0 - cos_beta * cos_beta).max(0.0).sqrt();
        let turn = if branch == 0 { -sin_beta } else { sin_beta };
        let l1_hat = n * cos_beta + perp(n) * turn;
        let face = self.face();
        let l2_hat = perp(n) * (-face.sign()); // (16) with the face's orientation
        let joint2 = l1_hat * self.l1;
        let a = l2_hat.dot(&(p - joint2)); // (18)
        if !self.on_bat(a) {
            return Err(IkFailure::OffBat);
        }
        Ok(PoseDirections {
            l1_hat,
            l2_hat,
            bat_distance: a,
        })
    }

    /// The rest of [`ArmParams::inverse_kinematics`]: the joint angles of `directions`
    /// (eqs. (20)-(21)), checked against Θ₁ × Θ₂.
    #[inline]
    pub fn pose_angles(&self, directions: PoseDirections) -> Result<IkSolution, IkFailure> {
        let PoseDirections {
            l1_hat,
            l2_hat,
            bat_distance: a,
        } = directions;
        let theta1_raw = l1_hat.y.atan2(l1_hat.x);
        let theta1 = self
            .theta1_in_range(theta1_raw)
            .ok_or(IkFailure::JointRange)?;
        // (21) corrected: the angle from l̂₁ to l̂₂, in (−π, π].
        let theta2 = wrap_angle(cross(l1_hat, l2_hat).atan2(l1_hat.dot(&l2_hat)));
        if theta2 < self.theta2_range[0] || theta2 > self.theta2_range[1] {
            return Err(IkFailure::JointRange);
        }
        Ok(IkSolution {
            theta: [theta1, theta2],
            bat_distance: a,
            face: self.face(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_solutions_satisfy_16_to_18() {
        let arm = ArmParams::default();
        let p = Vec2::new(0.408 - 0.05, 0.42);
        let n = Vec2::new(0.95, 0.3).normalize();
        let mut found = 0;
        for branch in 0..2 {
            if let Ok(s) = arm.inverse_kinematics(p, n, branch) {
                found += 1;
                let (l1h, l2h) = arm.link_directions(s.theta);
                assert!(n.dot(&l2h).abs() < 1e-12); // (16)
                assert!(n.dot(&(p - l1h * arm.l1)).abs() < 1e-12); // (17)
                let a = l2h.dot(&(p - l1h * arm.l1));
                assert!(a > arm.l2 && a <= arm.l2 + arm.lb); // (18)
                assert!((arm.face_normal(s.theta) - n).norm() < 1e-12);
            }
        }
        assert!(found >= 1);
    }

    #[test]
    fn polygon_arm_state_face_and_normal_match_notes_1_3() {
        // NOTES §1.3: at (0.219, 1.479) the face −1 normal is (0.9919, 0.1269).
        let arm = ArmParams::default();
        let n = arm.face_normal([0.219, 1.479]);
        assert!((n - Vec2::new(0.9919, 0.1269)).norm() < 2e-4);
        // IK from the printed contact and normal gives (0.2208, 1.4774); β is ill-conditioned
        // (cos β = 0.994), so 3-digit inputs move θ by ~2·10⁻³.
        let p = Vec2::new(0.4798, 0.5643);
        let printed_normal = Vec2::new(0.992, 0.127).normalize();
        let s = arm.inverse_kinematics(p, printed_normal, 1).unwrap();
        assert!(
            (s.theta[0] - 0.2208).abs() < 3e-3 && (s.theta[1] - 1.4774).abs() < 3e-3,
            "{:?}",
            s.theta
        );
        assert!((s.theta[0] - 0.219).abs() < 5e-3 && (s.theta[1] - 1.479).abs() < 5e-3);
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let arm = ArmParams::default();
        for k in 0..100 {
            let m = arm.mass_matrix(-3.1 + 0.062 * k as f64);
            assert_eq!(m[(0, 1)], m[(1, 0)]);
            assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0);
        }
    }
}
