//! Printing plans: the JSON contract and a summary for people.

use batting::planner::{Infeasibility, Plan, PlanOutcome, Problem};
use batting::scenario::Scenario;
use std::fmt::Write;

/// `batting plan --json`.
pub fn plan_json(scenario: &Scenario, outcome: &PlanOutcome) -> String {
    serde_json::to_string_pretty(&scenario.outcome_json(outcome)).unwrap_or_default()
}

/// `batting plan`.
pub fn plan_text(scenario: &Scenario, outcome: &PlanOutcome) -> String {
    let mut s = String::new();
    let p = &scenario.problem;
    let _ = writeln!(
        s,
        "scenario {}: {} object, e = {}, target ({:.3}, {:.3}), impact model {}, energy model {}",
        scenario.name,
        p.object.shape.kind(),
        p.restitution,
        p.target.x,
        p.target.y,
        p.settings.impact_model.name(),
        p.settings.energy_model.name()
    );
    match outcome {
        PlanOutcome::Infeasible(inf) => infeasible_text(&mut s, inf),
        PlanOutcome::Planned(plan) => {
            planned_state_text(&mut s, plan);
            forecast_text(&mut s, p, plan);
            let _ = writeln!(
                s,
                "feasible states     {} at this hit time ({} hit times scanned)",
                plan.counts.feasible(),
                plan.hit_times_scanned
            );
        }
    }
    s
}

/// Why no plan exists: the summary and the candidates each constraint removed.
fn infeasible_text(s: &mut String, inf: &Infeasibility) {
    let _ = writeln!(s, "no feasible plan: {}", inf.summary);
    let _ = writeln!(
        s,
        "candidates removed per constraint (over {} hit times in reach):",
        inf.hit_times_in_reach
    );
    for st in batting::planner::Stage::ALL {
        let _ = writeln!(s, "  {:<22} {}", st.key(), inf.counts.counts[st as usize]);
    }
}

/// The plan's state: hit time, object and arm at impact, swing, contact, impact, arrival, energy.
fn planned_state_text(s: &mut String, plan: &Plan) {
    let o = &plan.object_at_impact;
    let i = &plan.impact;
    let _ = writeln!(
        s,
        "hit time            {:.4} s   (swing starts {:.4} s)",
        plan.hit_time, plan.motion_start_time
    );
    let _ = writeln!(
        s,
        "object at impact    position ({:.4}, {:.4}) m, angle {:.3} rad, velocity ({:.3}, {:.3}) m/s, spin {:.3} rad/s",
        o.position.x, o.position.y, o.angle, o.velocity.x, o.velocity.y, o.angular_velocity
    );
    let _ = writeln!(
        s,
        "arm at impact       θ = ({:.4}, {:.4}) rad, θ̇ = ({:.4}, {:.4}) rad/s",
        plan.theta[0], plan.theta[1], plan.theta_dot[0], plan.theta_dot[1]
    );
    let _ = writeln!(
        s,
        "swing               τ = {:.4} s, τ1 = {:.4} s, τ2 = {:.4} s, θ̈ = ({:.3}, {:.3}) rad/s²",
        plan.timing.tau,
        plan.timing.tau1,
        plan.timing.tau2,
        plan.timing.accelerations[0],
        plan.timing.accelerations[1]
    );
    let _ = writeln!(
        s,
        "contact             point ({:.4}, {:.4}) m, normal ({:.4}, {:.4}), a = {:.4} m, face {:+}",
        plan.contact_point.x,
        plan.contact_point.y,
        plan.contact_normal.x,
        plan.contact_normal.y,
        plan.bat_distance,
        plan.face.sign() as i32
    );
    let _ = writeln!(
        s,
        "impact              impulse {:.5} N·s, v_n {:.4} → {:.4} m/s",
        i.normal.impulse, i.normal.normal_velocity_before, i.normal.normal_velocity_after
    );
    let _ = writeln!(
        s,
        "object after        velocity ({:.4}, {:.4}) m/s, spin {:.3} rad/s",
        i.object_velocity.x, i.object_velocity.y, i.object_angular_velocity
    );
    if let Some(td) = i.arm_theta_dot {
        let _ = writeln!(
            s,
            "arm after           θ̇ = ({:.4}, {:.4}) rad/s",
            td[0], td[1]
        );
    }
    let _ = writeln!(
        s,
        "arrival             {:.4} s, closest approach {:.2e} m from the target",
        plan.arrival_time, plan.miss_distance
    );
    let _ = writeln!(
        s,
        "energy              {:.4} J ({})",
        plan.energy,
        plan.energy_model.name()
    );
}

/// The plan's success probability under the scenario's `[uncertainty]` (issue 9).
fn forecast_text(s: &mut String, p: &Problem, plan: &Plan) {
    match batting::uncertainty::forecast(p, plan, &p.settings.uncertainty) {
        Some(f) => {
            let c = &f.landing_covariance;
            let _ = writeln!(
                s,
                "success probability {:.3} (miss < {} m; contact on the bat {:.3}; landing std {:.3} m, {:.3} m along the principal axes)",
                f.success_probability,
                f.success_radius,
                f.hit_probability,
                c.symmetric_eigenvalues().max().max(0.0).sqrt(),
                c.symmetric_eigenvalues().min().max(0.0).sqrt(),
            );
        }
        None => {
            let _ = writeln!(
                s,
                "success probability 0 ({})",
                batting::uncertainty::FORECAST_FAILED
            );
        }
    }
}
