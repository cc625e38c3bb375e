//! The object's angle integrated, not linearised, for a polygon's contact (issue 9, the
//! hexagon's calibration).
//!
//! **Why.** A polygon meets the bat at a vertex fixed in its body, so the lever arm of the
//! impulse turns with the object's angle at the hit; the EKF's angle there is uncertain by
//! about 0.12 rad for the hexagon (its spin is tracked to ~0.3 rad/s over the half second to
//! the hit), over which the landing is far from linear. Over the lab's 1000 hexagon throws
//! under `paper`, the forward model at each throw's realised perturbation lands within 1 mm
//! (median) of the true landing, its linearisation 4-6 cm off, almost all from the angle
//! (example `forecast_truth`; README "Success probability").
//!
//! **How.** `P = E_δ[P(success | angle error δ)]` by Gauss-Hermite quadrature over
//! `δ ~ N(0, σ_θ²)` ([`NODES`]). At each node the other sources are taken conditional on the
//! angle (`x | δ ~ N(Σ_·θ δ/σ_θ², Σ − Σ_·θ Σ_θ· / σ_θ²)`: the spin, strongly correlated with
//! the angle in the EKF, moves with it), the forward model is linearised about that
//! conditional mean, and the contact's place on the bat and the disc are integrated as for
//! the linear forecast. Away from the planned angle the contact is the vertex the rotated
//! polygon presents to the bat (the support point against the bat's normal), so a rotation
//! past the planned vertex's normal cone changes the vertex as the world does.

use super::forward::{BodyContact, ForwardModel};
use super::{linearise_at, mode_probabilities, Accuracy, SOURCES};
use crate::math::{rotation, Vec2};
use crate::planner::{Plan, Problem};
use nalgebra::{Matrix2, SMatrix, SVector};

/// Gauss-Hermite nodes `z` and weights `w` for the standard normal (probabilists'), 9 nodes:
/// exact for polynomials of degree ≤ 17 (`Σ w = 1`, `Σ w z² = 1`, `Σ w z⁴ = 3`; tested).
pub const NODES: [(f64, f64); 9] = [
    (-4.512745863399783, 2.2345844007746607e-05),
    (-3.20542900285647, 0.0027891413212317692),
    (-2.07684797867783, 0.04991640676521782),
    (-1.0232556637891326, 0.24409750289493953),
    (0.0, 0.40634920634920635),
    (1.0232556637891326, 0.24409750289493953),
    (2.07684797867783, 0.04991640676521782),
    (3.20542900285647, 0.0027891413212317692),
    (4.512745863399783, 2.2345844007746607e-05),
];

/// Outputs `(m_x, m_y, a)` at a perturbation and their Jacobian there ([`linearise_at`]).
pub type Linearisation = (SVector<f64, 3>, SMatrix<f64, 3, SOURCES>);

/// Index of the object's angle among the sources.
const ANGLE: usize = 4;

/// What the angle quadrature gives.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleMixture {
    /// `P(miss < r)`, the contact on the bat included.
    pub success_probability: f64,
    /// `P(l₂ < a ≤ l₂ + l_b)`.
    pub hit_probability: f64,
    /// Covariance of the closest-approach point over the mixture of the nodes (m²).
    pub landing_covariance: Matrix2<f64>,
}

/// The polygon's vertices in the body frame (m); empty for an ellipse.
fn vertices(problem: &Problem) -> Vec<Vec2> {
    problem.object.shape.as_shape().vertices()
}

/// The vertex the object presents to the bat when turned `delta` from the planned angle: the
/// one nearest the bat along its normal into the object (`plan.contact_normal`).
fn support_vertex(vertices: &[Vec2], plan: &Plan, delta: f64) -> Option<Vec2> {
    let turn = rotation(plan.object_at_impact.angle + delta);
    vertices.iter().copied().min_by(|a, b| {
        let height = |v: &Vec2| plan.contact_normal.dot(&(turn * v));
        height(a).total_cmp(&height(b))
    })
}

/// The forecast over the object's angle for a plan whose contact is fixed in the body (a
/// polygon's), with the sources' covariance `sigma`. `None` when the contact follows the
/// bat's normal (an ellipse: its landing is smooth in the angle), or the angle is certain.
/// `at_zero` is [`linearise`](super::linearise)`(model)`, the caller's linearisation at no
/// perturbation: the node `z = 0` is that same linearisation (the planned vertex, `x0 = 0`), so
/// it is not flown again.
pub fn integrate_angle(
    problem: &Problem,
    plan: &Plan,
    model: &ForwardModel,
    at_zero: &Linearisation,
    sigma: &SMatrix<f64, SOURCES, SOURCES>,
    radius: f64,
    accuracy: Accuracy,
) -> Option<AngleMixture> {
    let var = sigma[(ANGLE, ANGLE)];
    let corners = vertices(problem);
    if !matches!(model.contact, BodyContact::Fixed(_)) || corners.is_empty() || var <= 0.0 {
        return None;
    }
    let column: SVector<f64, SOURCES> = sigma.column(ANGLE).into_owned();
    let conditional = sigma - column * column.transpose() / var;
    let (mut success, mut hit, mut weight) = (0.0, 0.0, 0.0);
    let mut moments = (Vec2::zeros(), Matrix2::<f64>::zeros());
    for (z, w) in NODES {
        let delta = z * var.sqrt();
        let x0: [f64; SOURCES] = std::array::from_fn(|k| column[k] * delta / var);
        let mut at = model.clone();
        if z != 0.0 {
            at.contact = BodyContact::Fixed(support_vertex(&corners, plan, delta)?);
        }
        let Some((mean, jac)) = (if z == 0.0 {
            Some(*at_zero)
        } else {
            linearise_at(&at, &x0)
        }) else {
            continue; // no impact at this angle: the node neither hits nor succeeds
        };
        let cov3 = jac * conditional * jac.transpose();
        let cov3 = (cov3 + cov3.transpose()) * 0.5;
        let (p, h) =
            mode_probabilities(&at, &x0, &conditional, &mean, &jac, &cov3, radius, accuracy);
        success += w * p;
        hit += w * h;
        weight += w;
        let m = Vec2::new(mean[0], mean[1]);
        moments.0 += m * w;
        moments.1 += (cov3.fixed_view::<2, 2>(0, 0) + m * m.transpose()) * w;
    }
    if weight <= 0.0 {
        return None;
    }
    let mean = moments.0 / weight;
    Some(AngleMixture {
        success_probability: success.clamp(0.0, 1.0),
        hit_probability: hit.clamp(0.0, 1.0),
        landing_covariance: moments.1 / weight - mean * mean.transpose(),
    })
}

#[cfg(test)]
mod tests {
    use super::NODES;

    #[test]
    fn nodes_integrate_the_normal_moments() {
        // E[z^(2k)] = (2k − 1)!! for the standard normal; odd moments vanish.
        let mut double_factorial = 1.0;
        for k in 0..=8 {
            if k > 0 {
                double_factorial *= (2 * k - 1) as f64;
            }
            let even: f64 = NODES.iter().map(|(z, w)| w * z.powi(2 * k)).sum();
            let odd: f64 = NODES.iter().map(|(z, w)| w * z.powi(2 * k + 1)).sum();
            assert!(
                (even / double_factorial - 1.0).abs() < 1e-12,
                "k = {k}: {even}"
            );
            assert!(odd.abs() < 1e-9 * double_factorial, "k = {k}: {odd}");
        }
    }
}
