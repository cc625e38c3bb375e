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
    let distance_at = |t: f64| {
        (delta + velocity * t - Vec2::new(0.0, 0.5 * gravity * t * t)).norm()
    };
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
