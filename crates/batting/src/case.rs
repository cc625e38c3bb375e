//! One impact case, as read by `batting impact --json` from standard input.
//!
//! ```json
//! { "impact_model": "rigid", "restitution": 0.8,
//!   "arm_state": { "theta": [0.219, 1.479], "theta_dot": [0.525, -4.884] },
//!   "object": { "mass": 0.0175, "inertia": 2.67e-5, "position": [0.55, 0.58275],
//!               "velocity": [-3.0, -2.91], "angular_velocity": 10.0 },
//!   "contact": { "point": [0.4798, 0.5643], "normal": [0.992, 0.127] } }
//! ```
//! `bat` (velocity, angular_velocity, mass, inertia, center) replaces `arm_state` for
//! `free_bat`. An optional `arm` table overrides Table I as in scenario files. The normal
//! is normalised; it must point from the bat into the object.

use crate::error::{finite, finite2, non_negative, positive, BattingError};
use crate::impact::{
    arm_impact, free_bat_impact, FreeBat, ImpactModel, ImpactObject, ImpactOutcome,
};
use crate::math::Vec2;
use crate::scenario::ArmSpec;
use serde::Deserialize;
use serde_json::{json, Value};

/// `arm_state`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmStateSpec {
    /// Joint angles (rad).
    pub theta: [f64; 2],
    /// Joint velocities (rad/s).
    pub theta_dot: [f64; 2],
}

/// `bat` (free bat only).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatSpec {
    /// Centre-of-mass velocity (m/s).
    pub velocity: [f64; 2],
    /// Angular velocity (rad/s).
    pub angular_velocity: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Inertia about its centre of mass (kg·m²).
    pub inertia: f64,
    /// Centre of mass (m).
    pub center: [f64; 2],
}

/// `object`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectCaseSpec {
    /// Mass (kg).
    pub mass: f64,
    /// Inertia about the centre of mass (kg·m²).
    pub inertia: f64,
    /// Centre of mass (m).
    pub position: [f64; 2],
    /// Velocity (m/s).
    pub velocity: [f64; 2],
    /// Angular velocity (rad/s).
    #[serde(default)]
    pub angular_velocity: f64,
}

/// `contact`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Contact point (m).
    pub point: [f64; 2],
    /// Contact normal, bat into object (normalised on reading).
    pub normal: [f64; 2],
}

/// The whole case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpactCase {
    /// `rigid`, `paper` or `free_bat`.
    pub impact_model: ImpactModel,
    /// Energetic restitution `e ∈ [0, 1]`.
    pub restitution: f64,
    /// The arm's state (arm models).
    pub arm_state: Option<ArmStateSpec>,
    /// Table I overrides (arm models).
    #[serde(default)]
    pub arm: ArmSpec,
    /// The free bat (free_bat).
    pub bat: Option<BatSpec>,
    /// The object.
    pub object: ObjectCaseSpec,
    /// The contact.
    pub contact: ContactSpec,
}

impl ImpactCase {
    /// Parse a case from JSON text.
    pub fn from_json(text: &str) -> Result<Self, BattingError> {
        serde_json::from_str(text).map_err(|e| BattingError::Parse(format!("JSON: {e}")))
    }

    /// Validate and compute the impact.
    pub fn solve(&self) -> Result<ImpactOutcome, BattingError> {
        let e = finite("restitution", self.restitution)?;
        if !(0.0..=1.0).contains(&e) {
            return Err(BattingError::field(
                "restitution",
                format!("must lie in [0, 1], got {e}"),
            ));
        }
        let o = &self.object;
        let object = ImpactObject {
            mass: positive("object.mass", o.mass)?,
            inertia: positive("object.inertia", o.inertia)?,
            position: v(finite2("object.position", o.position)?),
            velocity: v(finite2("object.velocity", o.velocity)?),
            angular_velocity: finite("object.angular_velocity", o.angular_velocity)?,
        };
        let p = v(finite2("contact.point", self.contact.point)?);
        let n = v(finite2("contact.normal", self.contact.normal)?);
        if n.norm() == 0.0 {
            return Err(BattingError::field("contact.normal", "must not be zero"));
        }
        let n = n.normalize();
        match self.impact_model {
            ImpactModel::FreeBat => {
                let b = self.bat.as_ref().ok_or_else(|| {
                    BattingError::Parse(
                        "missing field `bat` (required for impact_model \"free_bat\")".into(),
                    )
                })?;
                let bat = FreeBat {
                    velocity: v(finite2("bat.velocity", b.velocity)?),
                    angular_velocity: finite("bat.angular_velocity", b.angular_velocity)?,
                    mass: positive("bat.mass", b.mass)?,
                    inertia: positive("bat.inertia", b.inertia)?,
                    center: v(finite2("bat.center", b.center)?),
                };
                Ok(free_bat_impact(&bat, &object, p, n, e))
            }
            model => {
                let s = self.arm_state.as_ref().ok_or_else(|| {
                    BattingError::Parse(format!(
                        "missing field `arm_state` (required for impact_model \"{}\")",
                        model.name()
                    ))
                })?;
                let theta = finite2("arm_state.theta", s.theta)?;
                let theta_dot = finite2("arm_state.theta_dot", s.theta_dot)?;
                let arm = crate::scenario::arm_from_spec(&self.arm)?;
                non_negative("arm.sigma1", arm.sigma1)?;
                if model == ImpactModel::Paper && arm.sigma1 == 0.0 {
                    return Err(BattingError::field(
                        "arm.sigma1",
                        "the paper model divides by σ₁: must be positive",
                    ));
                }
                Ok(arm_impact(&arm, theta, theta_dot, &object, p, n, e, model))
            }
        }
    }
}

fn v(a: [f64; 2]) -> Vec2 {
    Vec2::new(a[0], a[1])
}

/// The JSON printed by `batting impact --json`.
pub fn outcome_json(model: ImpactModel, out: &ImpactOutcome) -> Value {
    let w = &out.mobility;
    let mut j = json!({
        "impact_model": model.name(),
        "impulse": out.normal.impulse,
        "compression_impulse": out.normal.compression_impulse,
        "max_energy": out.normal.max_energy,
        "released_energy": out.normal.released_energy,
        "normal_mobility": out.normal.normal_mobility,
        "W": [[w[(0, 0)], w[(0, 1)]], [w[(1, 0)], w[(1, 1)]]],
        "normal_velocity_before": out.normal.normal_velocity_before,
        "normal_velocity_after": out.normal.normal_velocity_after,
        "batting_velocity": [out.batting_velocity.x, out.batting_velocity.y],
        "object_after": {
            "velocity": [out.object_velocity.x, out.object_velocity.y],
            "angular_velocity": out.object_angular_velocity,
        },
    });
    if let Some(td) = out.arm_theta_dot {
        j["arm_after"] = json!({ "theta_dot": td });
    }
    if let Some((bv, bw)) = out.bat_after {
        j["bat_after"] = json!({ "velocity": [bv.x, bv.y], "angular_velocity": bw });
    }
    j
}
