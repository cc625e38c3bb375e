//! The minimum-energy arm state (paper Sec. III-E).
//!
//! On a feasible pose, `θ̇₂ = λ₁ + λ₂θ̇₁`, so the total energy `E = T + U` is a quadratic in
//! θ̇₁. Its minimum over a closed interval is at the stationary point `η_c` when that lies
//! inside, else at an end. Under the physical energy (NOTES §2 item 11)
//! `η_c = −λ₁(M₁₂ + λ₂M₂₂)/(M₁₁ + 2λ₂M₁₂ + λ₂²M₂₂)`; under the printed energy the same
//! formula holds with the printed kinetic matrix, which need not be convex, so the minimum
//! is taken over the ends and the stationary point alike.

use crate::arm::{ArmParams, EnergyModel};
use crate::motion::{Interval, VelocityLine};

/// `E(θ̇₁) = c₀ + c₁θ̇₁ + c₂θ̇₁²` (J, J·s/rad, J·s²/rad²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyQuadratic {
    /// Constant term: potential energy plus `½K₂₂λ₁²` (J).
    pub c0: f64,
    /// Linear coefficient (J·s/rad).
    pub c1: f64,
    /// Quadratic coefficient (J·s²/rad²).
    pub c2: f64,
}

impl EnergyQuadratic {
    /// The energy along the velocity line at pose `theta`.
    pub fn new(
        arm: &ArmParams,
        theta: [f64; 2],
        line: VelocityLine,
        gravity: f64,
        model: EnergyModel,
    ) -> Self {
        let k = arm.kinetic_matrix(theta[1], model);
        let VelocityLine {
            lambda1: l1,
            lambda2: l2,
        } = line;
        EnergyQuadratic {
            c0: 0.5 * k[(1, 1)] * l1 * l1 + arm.potential_energy(theta, gravity),
            c1: k[(0, 1)] * l1 + k[(1, 1)] * l1 * l2,
            c2: 0.5 * (k[(0, 0)] + 2.0 * k[(0, 1)] * l2 + k[(1, 1)] * l2 * l2),
        }
    }

    /// `E(θ̇₁)` (J).
    pub fn eval(&self, theta1_dot: f64) -> f64 {
        self.c0 + theta1_dot * (self.c1 + theta1_dot * self.c2)
    }

    /// The stationary point `η_c = −c₁/(2c₂)` (rad/s), if the quadratic is not flat.
    pub fn stationary_point(&self) -> Option<f64> {
        (self.c2 != 0.0).then(|| -self.c1 / (2.0 * self.c2))
    }

    /// The minimiser and minimum over `interval`, shrunk inward by `margin` at each end
    /// (rad/s) so that the chosen state is strictly inside the feasible set.
    pub fn minimize(&self, interval: Interval, margin: f64) -> (f64, f64) {
        let (lo, hi) = if interval.hi - interval.lo > 2.0 * margin {
            (interval.lo + margin, interval.hi - margin)
        } else {
            let mid = 0.5 * (interval.lo + interval.hi);
            (mid, mid)
        };
        let mut best = (lo, self.eval(lo));
        let mut consider = |x: f64| {
            let e = self.eval(x);
            if e < best.1 {
                best = (x, e);
            }
        };
        consider(hi);
        if let Some(x) = self.stationary_point() {
            if x > lo && x < hi {
                consider(x);
            }
        }
        best
    }
}

/// The stationary point **as printed** in Sec. III-E, with σ̄_b in the kinetic energy of the
/// bat (rad/s). It is *not* the minimiser of the printed energy (NOTES §2 item 11); kept to
/// draw the paper's η_c curve in Fig. 6.
pub fn printed_eta_c(arm: &ArmParams, theta: [f64; 2], line: VelocityLine) -> f64 {
    let (l1h, l2h) = arm.link_directions(theta);
    let sigmab_bar = arm.sigmab + arm.mb * (l1h * arm.l1 + l2h * arm.db).norm_squared();
    let s = arm.sigma2 + sigmab_bar;
    let d = arm.m2 * arm.d2 + arm.mb * arm.db;
    let c = theta[1].cos();
    let VelocityLine {
        lambda1: l1,
        lambda2: l2,
    } = line;
    -(s * l1 * l2 + d * arm.l1 * l1 * c)
        / (arm.sigma1
            + s * l2 * l2
            + (arm.m2 + arm.mb) * arm.l1 * arm.l1
            + 2.0 * d * arm.l1 * c * (1.0 + l2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_matches_direct_energy() {
        let arm = ArmParams::default();
        let theta = [-0.286, 2.182];
        let line = VelocityLine {
            lambda1: -3.9,
            lambda2: -1.2,
        };
        for model in [EnergyModel::Physical, EnergyModel::Paper] {
            let q = EnergyQuadratic::new(&arm, theta, line, 9.8, model);
            for x in [-0.85, -0.3, 0.2] {
                let direct = arm.energy(theta, [x, line.theta2_dot(x)], 9.8, model);
                assert!((q.eval(x) - direct).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn physical_stationary_point_matches_notes_closed_form() {
        let arm = ArmParams::default();
        let theta = [-0.2, 2.1];
        let line = VelocityLine {
            lambda1: -3.0,
            lambda2: -1.5,
        };
        let m = arm.mass_matrix(theta[1]);
        let (l1, l2) = (line.lambda1, line.lambda2);
        let eta = -l1 * (m[(0, 1)] + l2 * m[(1, 1)])
            / (m[(0, 0)] + 2.0 * l2 * m[(0, 1)] + l2 * l2 * m[(1, 1)]);
        let q = EnergyQuadratic::new(&arm, theta, line, 9.8, EnergyModel::Physical);
        assert!((q.stationary_point().unwrap() - eta).abs() < 1e-12);
    }
}
