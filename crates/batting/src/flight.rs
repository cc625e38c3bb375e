//! Ballistic flight under gravity (paper eq. (11)): the object's centre of mass follows a
//! parabola and the object spins at a constant rate (NOTES §0: rotation = spin · t).

use crate::math::{poly_roots_in, Vec2};
use serde::{Deserialize, Serialize};

/// The planar state of the flying object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectState {
    /// Centre-of-mass position (m).
    pub position: Vec2,
    /// Rotation of the body frame from the world frame, counter-clockwise (rad).
    pub angle: f64,
    /// Centre-of-mass velocity (m/s).
    pub velocity: Vec2,
    /// Angular velocity, counter-clockwise (rad/s).
    pub angular_velocity: f64,
}

impl ObjectState {
    /// The state after flying `dt` seconds under gravity `gravity` (m/s², along −y), eq. (11).
    pub fn after(&self, dt: f64, gravity: f64) -> ObjectState {
        ObjectState {
            position: self.position + self.velocity * dt - Vec2::new(0.0, 0.5 * gravity * dt * dt),
            angle: self.angle + self.angular_velocity * dt,
            velocity: self.velocity - Vec2::new(0.0, gravity * dt),
            angular_velocity: self.angular_velocity,
        }
    }
}

/// Quadratic air drag, `a_drag = −k |V| V` on the centre of mass (the spin is left unchanged).
///
/// `k = ρ C_d A / (2m)` (1/m) with air density ρ, drag coefficient C_d, frontal area A and
/// mass m. For a ping-pong ball (ρ = 1.2 kg/m³, C_d = 0.47, r = 2 cm, m = 2.7 g)
/// `k = 0.131`, so at 5 m/s the drag is 3.3 m/s², about a third of g.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuadraticDrag {
    /// Drag constant `k` (1/m); 0 disables drag.
    pub coefficient: f64,
}

/// Sea-level air density (kg/m³).
pub const AIR_DENSITY: f64 = 1.2;

impl QuadraticDrag {
    /// No drag.
    pub const NONE: QuadraticDrag = QuadraticDrag { coefficient: 0.0 };

    /// From drag coefficient `cd`, frontal area `area` (m², the width seen by the flow times
    /// the object's thickness for a 2½D object) and `mass` (kg), in air of density `AIR_DENSITY`.
    pub fn from_body(cd: f64, area: f64, mass: f64) -> Self {
        QuadraticDrag {
            coefficient: AIR_DENSITY * cd * area / (2.0 * mass),
        }
    }

    /// Acceleration of the centre of mass at velocity `v` under gravity `g` (m/s²).
    pub fn acceleration(&self, v: Vec2, gravity: f64) -> Vec2 {
        -v * (self.coefficient * v.norm()) - Vec2::new(0.0, gravity)
    }

    /// The state after `dt` (s, may be negative) by classical Runge-Kutta with steps of at most
    /// `max_step` (s). Without drag this is exactly [`ObjectState::after`].
    pub fn propagate(
        &self,
        state: &ObjectState,
        dt: f64,
        gravity: f64,
        max_step: f64,
    ) -> ObjectState {
        if self.coefficient == 0.0 || dt == 0.0 {
            return state.after(dt, gravity);
        }
        let steps = (dt.abs() / max_step.max(1e-9)).ceil().max(1.0) as usize;
        let h = dt / steps as f64;
        let (mut p, mut v) = (state.position, state.velocity);
        for _ in 0..steps {
            // The acceleration depends on velocity only, so each stage needs only its velocity.
            let a1 = self.acceleration(v, gravity);
            let v2 = v + a1 * (h / 2.0);
            let a2 = self.acceleration(v2, gravity);
            let v3 = v + a2 * (h / 2.0);
            let a3 = self.acceleration(v3, gravity);
            let v4 = v + a3 * h;
            let a4 = self.acceleration(v4, gravity);
            p += (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
            v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        }
        ObjectState {
            position: p,
            angle: state.angle + state.angular_velocity * dt,
            velocity: v,
            angular_velocity: state.angular_velocity,
        }
    }
}

/// The closest approach of a ballistic centre of mass to a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Time after the start of the flight at which the distance is least (s).
    pub elapsed: f64,
    /// The least distance (m).
    pub distance: f64,
}

/// Closest approach to `target` of the parabola starting at `position` with `velocity`,
/// over elapsed times `[0, horizon]` (s).
///
/// The squared distance has the derivative
/// `½g²t³ − (3/2)g v_y t² + (|v|² − gΔ_y)t + Δ·v` with `Δ = position − target`; its real roots
/// and the ends of the window are the candidates.
pub fn closest_approach(
    position: Vec2,
    velocity: Vec2,
    gravity: f64,
    target: Vec2,
    horizon: f64,
) -> Approach {
    let delta = position - target;
    let distance_at =
        |t: f64| (delta + velocity * t - Vec2::new(0.0, 0.5 * gravity * t * t)).norm();
    let derivative = [
        delta.dot(&velocity),
        velocity.norm_squared() - gravity * delta.y,
        -1.5 * gravity * velocity.y,
        0.5 * gravity * gravity,
    ];
    let mut best = Approach {
        elapsed: 0.0,
        distance: distance_at(0.0),
    };
    let candidates = poly_roots_in(&derivative, 0.0, horizon);
    for t in candidates.into_iter().chain(std::iter::once(horizon)) {
        let d = distance_at(t);
        if d < best.distance {
            best = Approach {
                elapsed: t,
                distance: d,
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_ellipse_positions_reproduce_notes_1_1() {
        let s0 = ObjectState {
            position: Vec2::new(1.5, 0.7),
            angle: 0.0,
            velocity: Vec2::new(-2.8, 1.2),
            angular_velocity: 10.0,
        };
        let s = s0.after(0.29, 9.8);
        assert!((s.position - Vec2::new(0.688, 0.636)).norm() < 6e-4);
        let s = s0.after(0.39, 9.8);
        assert!((s.position - Vec2::new(0.408, 0.423)).norm() < 6e-4);
        assert!((s.angle - 3.9).abs() < 1e-12);
    }

    #[test]
    fn pingpong_drag_is_a_third_of_g_at_5_m_s() {
        let area = std::f64::consts::PI * 0.02 * 0.02;
        let d = QuadraticDrag::from_body(0.47, area, 0.0027);
        let a = d.acceleration(Vec2::new(5.0, 0.0), 0.0).norm();
        assert!((a / 9.8 - 1.0 / 3.0).abs() < 0.02, "{a}");
    }

    #[test]
    fn drag_free_propagation_is_exact_and_drag_slows() {
        let s0 = ObjectState {
            position: Vec2::new(1.0, 0.5),
            angle: 0.2,
            velocity: Vec2::new(-3.0, 2.0),
            angular_velocity: 4.0,
        };
        let exact = s0.after(0.4, 9.8);
        let none = QuadraticDrag::NONE.propagate(&s0, 0.4, 9.8, 1e-3);
        assert_eq!(exact, none);
        let k = QuadraticDrag { coefficient: 0.13 };
        let dragged = k.propagate(&s0, 0.4, 9.8, 1e-3);
        assert!(dragged.velocity.norm() < exact.velocity.norm());
        // RK4 converges: halving the step changes the result by far less than a micrometre.
        let finer = k.propagate(&s0, 0.4, 9.8, 5e-4);
        assert!((finer.position - dragged.position).norm() < 1e-9);
    }

    #[test]
    fn closest_approach_of_a_hit_is_zero() {
        let p = Vec2::new(0.0, 0.0);
        let v = Vec2::new(3.0, 2.0);
        let t = 0.4;
        let target = p + v * t - Vec2::new(0.0, 0.5 * 9.8 * t * t);
        let a = closest_approach(p, v, 9.8, target, 5.0);
        assert!((a.elapsed - t).abs() < 1e-9);
        assert!(a.distance < 1e-9);
    }
}
