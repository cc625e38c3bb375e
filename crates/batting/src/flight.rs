//! Flight under gravity: the paper's ballistic flight (eq. (11)), where the object's centre of
//! mass follows a parabola and the object spins at a constant rate (NOTES §0: rotation =
//! spin · t); quadratic air drag ([`QuadraticDrag`]); and drag with Magnus lift on a spinning
//! object ([`Aerodynamics`]).

use crate::math::{cubic_roots_in, Vec2};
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
    /// `max_step` (s). Without drag this is exactly [`ObjectState::after`]. The same
    /// integration as [`Aerodynamics::propagate`] with no Magnus lift.
    pub fn propagate(
        &self,
        state: &ObjectState,
        dt: f64,
        gravity: f64,
        max_step: f64,
    ) -> ObjectState {
        Aerodynamics::from(*self).propagate(state, dt, gravity, max_step)
    }

    /// The centre of mass's position (m) and velocity (m/s) after one step of `h` (s) from
    /// `position`, `velocity` without spin: bitwise those of
    /// `propagate(state, h, gravity, h)` (one Runge-Kutta step, or eq. (11) without drag),
    /// without the step count, the angle and the full state that a shooting loop does not
    /// use (test `centre_step_is_one_propagate_step_bitwise`).
    pub fn centre_step(
        &self,
        position: Vec2,
        velocity: Vec2,
        gravity: f64,
        h: f64,
    ) -> (Vec2, Vec2) {
        let aero = Aerodynamics::from(*self);
        if aero.drag == 0.0 || h.is_nan() || h < MIN_STEP {
            // propagate's own branches: eq. (11), no step, or (h below MIN_STEP, negative, or
            // NaN) a step count other than one.
            let state = ObjectState {
                position,
                angle: 0.0,
                velocity,
                angular_velocity: 0.0,
            };
            let next = aero.propagate(&state, h, gravity, h);
            return (next.position, next.velocity);
        }
        let step = aero.rk4_step(velocity, 0.0, gravity, h);
        (
            position + step.position_change,
            velocity + step.velocity_change,
        )
    }
}

/// Quadratic air drag and Magnus lift on a spinning object in the plane of flight:
///
/// `a = −k |v| v + k_M ω (−v_y, v_x) − g ŷ`
///
/// with `k` = [`Aerodynamics::drag`] (1/m) as in [`QuadraticDrag`], and `k_M` =
/// [`Aerodynamics::magnus`] (dimensionless) times the in-plane form of `ω × v` for a spin
/// `ω` (rad/s) about the axis normal to the plane. The spin is constant in flight (the air's
/// torque on it is neglected, as in NOTES §0), so the angle is `θ₀ + ω t`.
///
/// **Sign convention.** `ω` is counter-clockwise positive (the same as
/// [`ObjectState::angular_velocity`]), and the lift `k_M ω v⊥` with `v⊥ = (−v_y, v_x)` is `v`
/// turned a quarter turn counter-clockwise: with `k_M > 0` a counter-clockwise spin bends the
/// flight to the left of its direction of motion, a clockwise spin to the right. *Backspin*
/// (the object's top surface moving against the direction of flight: `ω > 0` for flight
/// towards +x, `ω < 0` towards −x) lifts the object (it flies longer and higher than the drag
/// parabola); *topspin* (`ω < 0` towards +x, `ω > 0` towards −x) makes it dip. The lift is
/// perpendicular to `v`, so it does no work: the mechanical energy `½|v|² + g y` (per unit
/// mass) changes only by the drag, at the rate `−k |v|³ ≤ 0`.
///
/// For a sphere of radius `r` and mass `m` with lift coefficient `C_L` (as defined by
/// `F = ½ ρ C_L A r |ω| |v|`), `k_M = ρ C_L A r / (2m)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aerodynamics {
    /// Quadratic drag constant `k` (1/m): `a = −k |v| v`; 0 disables drag.
    pub drag: f64,
    /// Magnus constant `k_M` (dimensionless): `a = k_M ω (−v_y, v_x)`; 0 disables the lift.
    pub magnus: f64,
}

impl From<QuadraticDrag> for Aerodynamics {
    /// The same drag, without Magnus lift.
    fn from(d: QuadraticDrag) -> Self {
        Aerodynamics {
            drag: d.coefficient,
            magnus: 0.0,
        }
    }
}

impl Aerodynamics {
    /// Vacuum: the parabola of eq. (11).
    pub const NONE: Aerodynamics = Aerodynamics {
        drag: 0.0,
        magnus: 0.0,
    };

    /// The drag part alone.
    pub fn quadratic_drag(&self) -> QuadraticDrag {
        QuadraticDrag {
            coefficient: self.drag,
        }
    }

    /// Acceleration of the centre of mass (m/s²) at velocity `v` (m/s) and spin `omega`
    /// (rad/s, counter-clockwise) under gravity `gravity` (m/s², along −y).
    #[inline]
    pub fn acceleration(&self, v: Vec2, omega: f64, gravity: f64) -> Vec2 {
        -v * (self.drag * v.norm()) + Vec2::new(-v.y, v.x) * (self.magnus * omega)
            - Vec2::new(0.0, gravity)
    }

    /// The state after `dt` (s, may be negative) by classical Runge-Kutta with steps of at most
    /// `max_step` (s); the spin is constant and the angle turns by `ω dt`. With neither drag
    /// nor lift this is exactly [`ObjectState::after`].
    pub fn propagate(
        &self,
        state: &ObjectState,
        dt: f64,
        gravity: f64,
        max_step: f64,
    ) -> ObjectState {
        if (self.drag == 0.0 && self.magnus == 0.0) || dt == 0.0 {
            return state.after(dt, gravity);
        }
        let steps = (dt.abs() / max_step.max(MIN_STEP)).ceil().max(1.0) as usize;
        let h = dt / steps as f64;
        let omega = state.angular_velocity;
        let (mut p, mut v) = (state.position, state.velocity);
        for _ in 0..steps {
            let step = self.rk4_step(v, omega, gravity, h);
            p += step.position_change;
            v += step.velocity_change;
        }
        ObjectState {
            position: p,
            angle: state.angle + omega * dt,
            velocity: v,
            angular_velocity: omega,
        }
    }

    /// One classical Runge-Kutta step of `h` (s) of the centre of mass from velocity `v` (m/s)
    /// with spin `omega` (rad/s): the scheme of [`Aerodynamics::propagate`], with its stage
    /// velocities (which the estimator's transition matrix needs).
    pub(crate) fn rk4_step(&self, v: Vec2, omega: f64, gravity: f64, h: f64) -> Rk4Step {
        // The acceleration depends on velocity (and the constant spin) only, so each stage
        // needs only its velocity.
        let a1 = self.acceleration(v, omega, gravity);
        let v2 = v + a1 * (h / 2.0);
        let a2 = self.acceleration(v2, omega, gravity);
        let v3 = v + a2 * (h / 2.0);
        let a3 = self.acceleration(v3, omega, gravity);
        let v4 = v + a3 * h;
        let a4 = self.acceleration(v4, omega, gravity);
        Rk4Step {
            stage_velocities: [v, v2, v3, v4],
            position_change: (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0),
            velocity_change: (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
        }
    }
}

/// One Runge-Kutta step of the centre of mass ([`Aerodynamics::rk4_step`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rk4Step {
    /// The velocities at which the four stages evaluate the acceleration (m/s).
    pub stage_velocities: [Vec2; 4],
    /// The step's change of position (m).
    pub position_change: Vec2,
    /// The step's change of velocity (m/s).
    pub velocity_change: Vec2,
}

/// The smallest Runge-Kutta step taken whatever `max_step` asks (s): a guard against a zero or
/// negative `max_step`, far below any step that matters (1 ns).
const MIN_STEP: f64 = 1e-9;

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
    // A cubic: its roots inline, without a heap allocation (the warm planner's).
    let candidates = cubic_roots_in(derivative, 0.0, horizon);
    for &t in candidates
        .as_slice()
        .iter()
        .chain(std::iter::once(&horizon))
    {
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
    fn centre_step_is_one_propagate_step_bitwise() {
        // Drag from none to strong, steps from below MIN_STEP to 10 ms, both signs.
        for (i, k) in [0.0, 0.05, 0.131, 0.8].into_iter().enumerate() {
            for (j, h) in [2e-3, 1e-2, 1e-10, -2e-3, 0.0].into_iter().enumerate() {
                let state = ObjectState {
                    position: Vec2::new(3.1 - 0.2 * i as f64, 0.7 + 0.1 * j as f64),
                    angle: 0.0,
                    velocity: Vec2::new(-6.3 + 0.7 * j as f64, 2.1 - 0.9 * i as f64),
                    angular_velocity: 0.0,
                };
                let drag = QuadraticDrag { coefficient: k };
                let full = drag.propagate(&state, h, 9.81, h);
                let (p, v) = drag.centre_step(state.position, state.velocity, 9.81, h);
                assert_eq!(
                    [p.x, p.y, v.x, v.y].map(f64::to_bits),
                    [
                        full.position.x,
                        full.position.y,
                        full.velocity.x,
                        full.velocity.y
                    ]
                    .map(f64::to_bits),
                    "k = {k}, h = {h}"
                );
            }
        }
    }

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

    /// A spinning throw towards the arm (−x), like the simulated ones.
    fn spinning_throw() -> ObjectState {
        ObjectState {
            position: Vec2::new(3.2, 0.6),
            angle: 0.3,
            velocity: Vec2::new(-5.0, 2.5),
            angular_velocity: 40.0,
        }
    }

    /// The ping-pong ball's drag and a Magnus constant of the size the table-tennis flight
    /// literature reports (a few thousandths).
    const PINGPONG: Aerodynamics = Aerodynamics {
        drag: 0.131,
        magnus: 0.005,
    };

    #[test]
    fn without_magnus_aerodynamics_is_quadratic_drag_exactly_whatever_the_spin() {
        for omega in [0.0, 40.0, -300.0] {
            let s0 = ObjectState {
                angular_velocity: omega,
                ..spinning_throw()
            };
            for k in [0.0, 0.131, 0.6] {
                let drag = QuadraticDrag { coefficient: k };
                let aero = Aerodynamics::from(drag);
                assert_eq!(aero.magnus, 0.0);
                assert_eq!(aero.quadratic_drag(), drag);
                for dt in [0.45, -0.03] {
                    assert_eq!(
                        aero.propagate(&s0, dt, 9.8, 1e-3),
                        drag.propagate(&s0, dt, 9.8, 1e-3)
                    );
                }
                let v = Vec2::new(-4.0, 1.5);
                assert_eq!(aero.acceleration(v, omega, 9.8), drag.acceleration(v, 9.8));
            }
        }
    }

    #[test]
    fn without_drag_and_magnus_aerodynamics_is_the_parabola_of_eq_11() {
        let s0 = spinning_throw();
        for dt in [0.0, 0.2, 0.45, -0.1] {
            assert_eq!(
                Aerodynamics::NONE.propagate(&s0, dt, 9.8, 1e-3),
                s0.after(dt, 9.8)
            );
        }
    }

    #[test]
    fn magnus_alone_without_gravity_turns_the_velocity_on_a_circle() {
        // Closed form: with k = g = 0 the velocity turns at the rate k_M ω at constant speed,
        // v(t) = R(k_M ω t) v₀, and the centre moves on a circle of radius |v₀| / (k_M ω).
        let aero = Aerodynamics {
            drag: 0.0,
            magnus: 0.01,
        };
        let s0 = spinning_throw();
        let rate = aero.magnus * s0.angular_velocity;
        for t in [0.1, 0.45, 1.0] {
            let s = aero.propagate(&s0, t, 0.0, 1e-3);
            let (sin, cos) = (rate * t).sin_cos();
            let v0 = s0.velocity;
            let v = Vec2::new(cos * v0.x - sin * v0.y, sin * v0.x + cos * v0.y);
            // ∫ R(rate τ) v₀ dτ = (1/rate) [[sin, cos − 1], [1 − cos, sin]] v₀.
            let p = s0.position
                + Vec2::new(
                    sin * v0.x + (cos - 1.0) * v0.y,
                    (1.0 - cos) * v0.x + sin * v0.y,
                ) / rate;
            assert!((s.velocity - v).norm() < 1e-12, "{t}");
            assert!((s.position - p).norm() < 1e-12, "{t}");
            assert_eq!(s.angle, s0.angle + s0.angular_velocity * t);
        }
        // Counter-clockwise spin bends a flight towards −x to its left, i.e. downwards: topspin.
        let s = aero.propagate(&s0, 0.1, 0.0, 1e-3);
        assert!(s.velocity.y < s0.velocity.y);
    }

    #[test]
    fn backspin_lifts_and_topspin_dips() {
        // Flight towards −x: backspin is clockwise (ω < 0).
        let base = ObjectState {
            velocity: Vec2::new(-5.0, 2.0),
            ..spinning_throw()
        };
        let fly = |omega: f64| {
            let s0 = ObjectState {
                angular_velocity: omega,
                ..base
            };
            PINGPONG.propagate(&s0, 0.4, 9.8, 1e-3).position.y
        };
        assert!(fly(-50.0) > fly(0.0) && fly(0.0) > fly(50.0));
    }

    #[test]
    fn agrees_with_many_small_midpoint_steps() {
        // An independent integrator: explicit midpoint (2nd order) with 10⁵ steps, whose
        // error (~h²) is below 1e-9 m here; RK4 at 2.5 ms has an error ~1e-11 m.
        const TOLERANCE: f64 = 1e-8;
        let s0 = spinning_throw();
        for aero in [
            PINGPONG,
            Aerodynamics {
                drag: 0.3,
                magnus: -0.02,
            },
        ] {
            let dt = 0.45;
            let n = 100_000;
            let h = dt / n as f64;
            let (mut p, mut v) = (s0.position, s0.velocity);
            let omega = s0.angular_velocity;
            for _ in 0..n {
                let vm = v + aero.acceleration(v, omega, 9.8) * (h / 2.0);
                p += vm * h;
                v += aero.acceleration(vm, omega, 9.8) * h;
            }
            let s = aero.propagate(&s0, dt, 9.8, 2.5e-3);
            assert!(
                (s.position - p).norm() < TOLERANCE,
                "{}",
                (s.position - p).norm()
            );
            assert!(
                (s.velocity - v).norm() < TOLERANCE,
                "{}",
                (s.velocity - v).norm()
            );
        }
    }

    #[test]
    fn mechanical_energy_never_grows() {
        // d/dt(½|v|² + g y) = −k|v|³: the lift does no work. RK4's own error on the lift's
        // rotation is dissipative (|R(iθ)| < 1), so the numerical energy may fall a little
        // even without drag but must never rise beyond rounding.
        const ROUNDING: f64 = 1e-12;
        let energy = |s: &ObjectState| 0.5 * s.velocity.norm_squared() + 9.8 * s.position.y;
        for aero in [
            PINGPONG,
            Aerodynamics {
                drag: 0.0,
                magnus: 0.05,
            },
            Aerodynamics {
                drag: 0.0,
                magnus: -0.05,
            },
        ] {
            for omega in [-200.0, -20.0, 0.0, 35.0, 300.0] {
                let mut s = ObjectState {
                    angular_velocity: omega,
                    ..spinning_throw()
                };
                for _ in 0..200 {
                    let next = aero.propagate(&s, 1.0 / 150.0, 9.8, 2.5e-3);
                    assert!(
                        energy(&next) <= energy(&s) + ROUNDING,
                        "{aero:?} ω {omega}: {} > {}",
                        energy(&next),
                        energy(&s)
                    );
                    s = next;
                }
            }
        }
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
