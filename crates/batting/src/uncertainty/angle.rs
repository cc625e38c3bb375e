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

/// Nodes lighter than this (the outermost pair, `z = ±4.51`, weight 2.2e-5 each) are not
/// evaluated and count as neither hitting nor succeeding: a node adds `w · p` with `p ∈ [0, 1]`
/// to each probability, so leaving the pair out lowers the success and hit probabilities by at
/// most 4.5e-5, a twentieth of what 10⁶ throws resolve (1e-3), and saves two of the nine
/// dual-number flights. (Over 200 hexagon `paper` throws: success moved by at most 1.4e-5.)
const NEGLIGIBLE_NODE_WEIGHT: f64 = 1e-4;

/// Nodes lighter than this (`|z| ≥ 2.08`, weights 0.050 and below, 0.105 together) have their
/// probabilities integrated at [`Accuracy::Search`] under [`NodeRule::ByWeight`]: each node's
/// error is weighted by `w`, so 1e-5 at weight 0.105 adds about 1e-6 to the total, and the
/// nested bat integral is the forecast's largest cost. (Over 200 hexagon `paper` throws: success
/// moved by at most 3.5e-6 from the all-[`Accuracy::Report`] quadrature.)
const SEARCH_NODE_WEIGHT: f64 = 0.1;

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

/// How the nodes of [`NODES`] are integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeRule {
    /// Every node, each to the forecast's accuracy (a reported plan's forecast, `batting plan`).
    Every,
    /// Nodes below [`NEGLIGIBLE_NODE_WEIGHT`] left out, those below [`SEARCH_NODE_WEIGHT`] at
    /// [`Accuracy::Search`]: the probabilities within 5e-5 of [`NodeRule::Every`]'s (tested),
    /// for the forecasts of simulated trials, summarised over hundreds of throws.
    ByWeight,
}

/// The forecast over the object's angle for a plan whose contact is fixed in the body (a
/// polygon's), with the sources' covariance `sigma`. `None` when the contact follows the
/// bat's normal (an ellipse: its landing is smooth in the angle), or the angle is certain.
/// `at_zero` is [`linearise`](super::linearise)`(model)`, the caller's linearisation at no
/// perturbation: the node `z = 0` is that same linearisation (the planned vertex, `x0 = 0`), so
/// it is not flown again. The nodes are integrated by `rule`.
pub fn integrate_angle(
    problem: &Problem,
    plan: &Plan,
    (model, at_zero): (&ForwardModel, &Linearisation),
    sigma: &SMatrix<f64, SOURCES, SOURCES>,
    radius: f64,
    accuracy: Accuracy,
    rule: NodeRule,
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
        let by_weight = rule == NodeRule::ByWeight;
        if by_weight && w < NEGLIGIBLE_NODE_WEIGHT {
            continue; // counted as neither hitting nor succeeding: at most `w` off (see there)
        }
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
        let node_accuracy = if by_weight && w < SEARCH_NODE_WEIGHT {
            Accuracy::Search
        } else {
            accuracy
        };
        let (p, h) = mode_probabilities(
            &at,
            &x0,
            &conditional,
            &mean,
            &jac,
            &cov3,
            radius,
            node_accuracy,
        );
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
    use super::{integrate_angle, NodeRule, NEGLIGIBLE_NODE_WEIGHT, NODES, SEARCH_NODE_WEIGHT};
    use crate::planner::PlanOutcome;
    use crate::scenario::Scenario;
    use crate::uncertainty::{forward_model, linearise, Accuracy, Uncertainty};

    #[test]
    fn the_weighted_node_rule_is_within_its_bound_of_every_node_at_full_accuracy() {
        // The lab's hexagon with the EKF's angle and spin uncertainty at the hit (as in the
        // uncertainty tests): the left-out outer pair can only lower a probability, by at
        // most its weight; the light nodes at the search tolerance move it by about
        // weight × 1e-5. Both together stay within 2 × 2.2e-5 + 1e-5 of every node at
        // `Report`.
        let s = Scenario::builtin("hexagon").unwrap();
        let PlanOutcome::Planned(plan) = s.plan() else {
            panic!("the hexagon scenario plans");
        };
        let left_out: f64 = NODES
            .iter()
            .map(|(_, w)| w)
            .filter(|w| **w < NEGLIGIBLE_NODE_WEIGHT)
            .sum();
        let searched: f64 = NODES
            .iter()
            .map(|(_, w)| w)
            .filter(|w| **w < SEARCH_NODE_WEIGHT)
            .sum();
        assert!(left_out < 5e-5 && searched < 0.11, "{left_out} {searched}");
        for (angle_std, spin_std, rho) in [(0.12, 0.28, 0.9), (0.05, 0.3, 0.5), (0.3, 0.5, 0.95)] {
            let mut u = Uncertainty::default();
            u.object_covariance[(4, 4)] = angle_std * angle_std;
            u.object_covariance[(5, 5)] = spin_std * spin_std;
            u.object_covariance[(4, 5)] = rho * angle_std * spin_std;
            u.object_covariance[(5, 4)] = rho * angle_std * spin_std;
            let model = forward_model(&s.problem, &plan, &u.belief);
            let at_zero = linearise(&model).unwrap();
            let sigma = u.source_covariance();
            let (r, report) = (u.success_radius, Accuracy::Report);
            let at = (&model, &at_zero);
            let every = integrate_angle(&s.problem, &plan, at, &sigma, r, report, NodeRule::Every);
            let weighted =
                integrate_angle(&s.problem, &plan, at, &sigma, r, report, NodeRule::ByWeight);
            let (every, weighted) = (every.unwrap(), weighted.unwrap());
            for (full, cut) in [
                (every.success_probability, weighted.success_probability),
                (every.hit_probability, weighted.hit_probability),
            ] {
                println!("angle std {angle_std}: every node {full:.8}, weighted {cut:.8}");
                assert!(
                    cut <= full + 1e-5 && cut >= full - left_out - 1e-5,
                    "angle std {angle_std}: every node {full}, weighted {cut}"
                );
            }
        }
    }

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
