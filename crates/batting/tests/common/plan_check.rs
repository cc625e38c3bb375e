//! Independent checks of a whole plan, and an independent brute-force minimum-energy search.
#![allow(dead_code)]
// `!(x > 0.0)` is deliberate: a NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![allow(clippy::needless_range_loop)]

use super::*;
use batting::impact::{arm_impact, ImpactObject};
use batting::planner::{Plan, Problem};
use batting::scenario::Scenario;
use batting::shapes::ObjectShape;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Tolerance for quantities the plan must reproduce exactly up to rounding (rad, s, m, J).
pub const EXACT: f64 = 1e-9;

/// The post-impact flight must pass through the target to this (m): the brief's 1e-9.
pub const TARGET_TOL: f64 = 1e-9;

/// Slack for the swing inequalities at the chosen state, which the planner keeps
/// `FEASIBILITY_MARGIN = 1e-9 rad/s` inside its interval: rounding of O(1) quantities.
pub const CONSTRAINT_SLACK: f64 = 1e-12;

/// How far outside an interval end the tightness check steps (rad/s): the brief's 1e-6.
pub const TIGHTNESS_STEP: f64 = 1e-6;

/// The plan may be at most this much above the brute-force minimum (J): the 1e-3.
pub const BRUTE_FORCE_TOL: f64 = 1e-3;

/// No random feasible state may have an energy below the plan's by more than this (J). The
/// planner refines the contact parameter to 1e-9 and keeps θ̇₁ 1e-9 rad/s inside its interval;
/// with energy slopes of O(1) J per unit that is ~1e-8 J.
pub const RANDOM_STATE_TOL: f64 = 1e-6;

/// The object state at `t` after the throw, from eq. (11) written out again.
pub fn object_at(s: &Scenario, hit_time: f64) -> (Vec2, f64, Vec2, f64) {
    let t = hit_time - s.throw_time;
    let g = s.problem.gravity;
    let o = s.throw.position + s.throw.velocity * t - Vec2::new(0.0, 0.5 * g * t * t);
    let v = s.throw.velocity - Vec2::new(0.0, g * t);
    (
        o,
        s.throw.angle + s.throw.angular_velocity * t,
        v,
        s.throw.angular_velocity,
    )
}

/// The swing problem of a plan, rebuilt from the plan's pose, contact and required `v_bn`.
pub fn plan_swing(s: &Scenario, plan: &Plan) -> Swing {
    let arm = &s.problem.arm;
    let j = jacobian(arm, plan.theta, plan.contact_point).transpose() * plan.contact_normal;
    Swing {
        delta: [
            plan.theta[0] - arm.initial_angles[0],
            plan.theta[1] - arm.initial_angles[1],
        ],
        lambda: [plan.normal_batting_velocity / j.y, -j.x / j.y],
        available: plan.hit_time - s.throw_time - s.problem.settings.planning_latency,
        omega: arm.velocity_limits,
        delta_max: arm.acceleration_limits,
    }
}

/// Whether `x` is a speed-limit end of the swing's feasible set when leaving it in direction
/// `dir` (±1): a speed is at its limit there and stepping out moves it past the limit.
pub fn is_speed_end(sw: &Swing, x: f64, dir: f64) -> bool {
    let joint1 = (x.abs() - sw.omega[0]).abs() <= 1e-9 && x * dir > 0.0;
    let w2 = sw.w2(x);
    let joint2 = (w2.abs() - sw.omega[1]).abs() <= 1e-9 * (1.0 + sw.lambda[1].abs())
        && w2 * sw.lambda[1] * dir > 0.0;
    joint1 || joint2
}

/// An interval end is tight: feasible just inside, and a step of 1e-6 outside violates a
/// constraint (the speed constraint, when the end is a speed limit).
pub fn check_interval_tight(sw: &Swing, lo: f64, hi: f64) -> Result<(), String> {
    if !(lo <= hi) {
        return Err(format!("empty interval [{lo}, {hi}]"));
    }
    let inside_lo = if hi - lo > 2.0 * TIGHTNESS_STEP {
        lo + TIGHTNESS_STEP
    } else {
        0.5 * (lo + hi)
    };
    let inside_hi = if hi - lo > 2.0 * TIGHTNESS_STEP {
        hi - TIGHTNESS_STEP
    } else {
        0.5 * (lo + hi)
    };
    for x in [inside_lo, inside_hi] {
        let v = sw.violations(x);
        if !v.is_empty() {
            return Err(format!("θ̇₁ = {x} inside [{lo}, {hi}] violates {v:?}"));
        }
    }
    for (end, out, dir) in [
        (lo, lo - TIGHTNESS_STEP, -1.0),
        (hi, hi + TIGHTNESS_STEP, 1.0),
    ] {
        let v = sw.violations(out);
        if v.is_empty() {
            return Err(format!(
                "end {end} of [{lo}, {hi}] is not tight: {out} is feasible"
            ));
        }
        if is_speed_end(sw, end, dir) && !v.iter().any(|c| matches!(c, Violation::Speed(_))) {
            return Err(format!(
                "speed-limit end {end}: stepping out violates {v:?}, not a speed limit"
            ));
        }
    }
    Ok(())
}

/// The library's intervals agree with the feasibility of a dense grid of θ̇₁, except within
/// `1e-7` of an interval end.
pub fn check_intervals_dense(
    sw: &Swing,
    intervals: &[(f64, f64)],
    grid: usize,
) -> Result<(), String> {
    let (lo, hi) = (-sw.omega[0], sw.omega[0]);
    for k in 0..=grid {
        let x = lo + (hi - lo) * k as f64 / grid as f64;
        if intervals
            .iter()
            .any(|&(a, b)| (x - a).abs() < 1e-7 || (x - b).abs() < 1e-7)
        {
            continue;
        }
        let inside = intervals.iter().any(|&(a, b)| x >= a && x <= b);
        let feasible = sw.feasible(x);
        if inside != feasible {
            return Err(format!(
                "θ̇₁ = {x}: inside the intervals {inside}, feasible {feasible} ({:?}); intervals {intervals:?}",
                sw.violations(x)
            ));
        }
    }
    Ok(())
}

/// `got` equals `want` to `tol` (and is finite), else a failure naming `what`.
fn close(what: &str, got: f64, want: f64, tol: f64) -> Result<(), String> {
    if (got - want).abs() <= tol && got.is_finite() {
        Ok(())
    } else {
        Err(format!("{what}: got {got}, want {want} (tolerance {tol})"))
    }
}

/// The object at the hit time, eq. (11), written out again.
struct ObjectAtHit {
    /// Centre of mass (m).
    o: Vec2,
    /// Orientation (rad).
    angle: f64,
    /// Velocity (m/s).
    v: Vec2,
    /// Spin (rad/s).
    w: f64,
}

/// Check a plan against the physics, independently of the planner. Returns the first failure.
pub fn verify_plan(s: &Scenario, plan: &Plan) -> Result<(), String> {
    let obj = check_object_at_impact(s, plan)?;
    check_contact_on_boundary(&s.problem, plan, &obj)?;
    check_pose(&s.problem.arm, plan)?;
    let out = check_impact(&s.problem, plan, &obj)?;
    check_flight_to_target(&s.problem, plan, &obj, out.object_velocity)?;
    let sw = check_swing(s, plan)?;
    check_swing_profile(&s.problem.arm, plan)?;
    check_energy_and_intervals(&s.problem, plan, &sw)
}

/// The plan's object at impact is eq. (11)'s.
fn check_object_at_impact(s: &Scenario, plan: &Plan) -> Result<ObjectAtHit, String> {
    let (o, angle, v, w) = object_at(s, plan.hit_time);
    let oi = &plan.object_at_impact;
    close("object x", oi.position.x, o.x, EXACT)?;
    close("object y", oi.position.y, o.y, EXACT)?;
    close("object angle", oi.angle, angle, EXACT)?;
    close("object vx", oi.velocity.x, v.x, EXACT)?;
    close("object vy", oi.velocity.y, v.y, EXACT)?;
    close("object spin", oi.angular_velocity, w, EXACT)?;
    Ok(ObjectAtHit { o, angle, v, w })
}

/// The contact is on the boundary and the bat's line supports the object there.
fn check_contact_on_boundary(pr: &Problem, plan: &Plan, obj: &ObjectAtHit) -> Result<(), String> {
    let p = plan.contact_point;
    let n = plan.contact_normal;
    close("|n|", n.norm(), 1.0, 1e-12)?;
    let rb = rot(-obj.angle, p - obj.o);
    let nb = rot(-obj.angle, n);
    match &pr.object.shape {
        ObjectShape::Ellipse(e) => {
            let [a, b] = e.semi_axes;
            close(
                "contact on the ellipse",
                (rb.x / a).powi(2) + (rb.y / b).powi(2),
                1.0,
                1e-9,
            )?;
            let support = -((a * nb.x).powi(2) + (b * nb.y).powi(2)).sqrt();
            close("bat line supports the ellipse", nb.dot(&rb), support, 1e-9)?;
        }
        ObjectShape::Circle(c) => {
            close("contact on the circle", rb.norm(), c.radius, 1e-9)?;
            close("normal through the centre", nb.dot(&rb), -c.radius, 1e-9)?;
        }
        ObjectShape::Polygon(poly) => {
            let support = poly
                .vertices
                .iter()
                .map(|q| nb.dot(q))
                .fold(f64::INFINITY, f64::min);
            close("bat line supports the polygon", nb.dot(&rb), support, 1e-9)?;
            let k = poly.vertices.len();
            let on_edge = (0..k).any(|i| {
                let (a, b) = (poly.vertices[i], poly.vertices[(i + 1) % k]);
                let t = ((rb - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                (a + (b - a) * t - rb).norm() <= 1e-9
            });
            if !on_edge {
                return Err(format!("contact {rb:?} (body frame) is not on the polygon"));
            }
        }
    }
    Ok(())
}

/// The pose: (16)-(18), the ranges and the face.
fn check_pose(arm: &ArmParams, plan: &Plan) -> Result<(), String> {
    let p = plan.contact_point;
    let n = plan.contact_normal;
    let th = plan.theta;
    let l1h = unit(th[0]);
    let l2h = unit(th[0] + th[1]);
    close("(16) n·l̂₂", n.dot(&l2h), 0.0, 1e-12)?;
    close("(17) n·(p − J₂)", n.dot(&(p - l1h * arm.l1)), 0.0, 1e-12)?;
    let a = l2h.dot(&(p - l1h * arm.l1));
    if !(a > arm.l2 && a <= arm.l2 + arm.lb) {
        return Err(format!("(18): a = {a} is off the bat"));
    }
    close("bat_distance", plan.bat_distance, a, 1e-12)?;
    close(
        "face normal",
        (perp(l2h) * plan.face.sign() - n).norm(),
        0.0,
        1e-12,
    )?;
    for k in 0..2 {
        let r = [arm.theta1_range, arm.theta2_range][k];
        if th[k] < r[0] || th[k] > r[1] {
            return Err(format!("θ{} = {} outside {r:?}", k + 1, th[k]));
        }
    }
    Ok(())
}

/// The impact, recomputed under the same model, and its physics: an approaching contact,
/// `ΔV = I n/m`, and the required normal batting velocity from the speed change with `W`
/// built here. Returns the recomputed impact.
fn check_impact(
    pr: &Problem,
    plan: &Plan,
    obj: &ObjectAtHit,
) -> Result<batting::impact::ImpactOutcome, String> {
    let arm = &pr.arm;
    let (o, v, w) = (obj.o, obj.v, obj.w);
    let (p, n, th) = (plan.contact_point, plan.contact_normal, plan.theta);
    let object = ImpactObject {
        mass: pr.object.mass,
        inertia: pr.object.inertia,
        position: o,
        velocity: v,
        angular_velocity: w,
    };
    let model = pr.settings.impact_model;
    let out = arm_impact(
        arm,
        th,
        plan.theta_dot,
        &object,
        p,
        n,
        pr.restitution,
        model,
    );
    close(
        "impulse",
        plan.impact.normal.impulse,
        out.normal.impulse,
        1e-12,
    )?;
    if !(out.normal.normal_velocity_before < 0.0 && out.normal.impulse > 0.0) {
        return Err(format!(
            "not an impact: v_n⁻ = {}, I = {}",
            out.normal.normal_velocity_before, out.normal.impulse
        ));
    }
    close(
        "V⁺ x",
        plan.impact.object_velocity.x,
        out.object_velocity.x,
        1e-12,
    )?;
    close(
        "V⁺ y",
        plan.impact.object_velocity.y,
        out.object_velocity.y,
        1e-12,
    )?;
    let dv = out.object_velocity - v - n * (out.normal.impulse / pr.object.mass);
    close("ΔV = I n/m", dv.norm(), 0.0, 1e-12)?;
    let wmat =
        body_mobility(pr.object.mass, pr.object.inertia, p - o) + arm_share(arm, th, p, model);
    let nwn = n.dot(&(wmat * n));
    let c = (out.object_velocity - v).dot(&n);
    let von = n.dot(&(v + perp(p - o) * w));
    let vbn = von + c * pr.object.mass * nwn / (1.0 + pr.restitution);
    close("v_bn", plan.normal_batting_velocity, vbn, 1e-9)?;
    let vb = link2_point_velocity(arm, th, plan.theta_dot, p);
    close("n̂ᵀJθ̇ = v_bn", n.dot(&vb), vbn, 1e-9)?;
    Ok(out)
}

/// The flight from the impact with `velocity_after` (m/s) passes through the target, when
/// the plan says.
fn check_flight_to_target(
    pr: &Problem,
    plan: &Plan,
    obj: &ObjectAtHit,
    velocity_after: Vec2,
) -> Result<(), String> {
    let (t, miss) = miss_at_target_x(obj.o, velocity_after, pr.gravity, pr.target)
        .ok_or_else(|| "the object never reaches the target's x".to_string())?;
    close("miss at the target", miss, 0.0, TARGET_TOL)?;
    close("arrival time", plan.arrival_time, plan.hit_time + t, 1e-7)?;
    close(
        "reported miss distance",
        plan.miss_distance,
        0.0,
        TARGET_TOL,
    )
}

/// The swing (NOTES §3), re-derived: the state on the velocity line and feasible, the
/// timing's formulas, (27′), (29) and (30), and the start after planning. Returns the swing.
fn check_swing(s: &Scenario, plan: &Plan) -> Result<Swing, String> {
    let pr = &s.problem;
    let arm = &pr.arm;
    let th = plan.theta;
    let sw = plan_swing(s, plan);
    let td = plan.theta_dot;
    close("θ̇₂ on the velocity line", td[1], sw.w2(td[0]), 1e-9)?;
    let viol = sw.violations(td[0]);
    if !viol.is_empty() {
        return Err(format!("the chosen state violates {viol:?}"));
    }
    let tm = &plan.timing;
    let t1 = sw.delta[0] / td[0];
    let t2 = sw.delta[1] / td[1];
    let (lo, hi) = sw.tau1_window(td[0]);
    close("τ₁ = (L + U)/2", tm.tau1, 0.5 * (lo + hi), 1e-12)?;
    close("τ = T₁ + τ₁/2", tm.tau, t1 + 0.5 * tm.tau1, 1e-12)?;
    close(
        "τ₂ = τ₁ + 2(T₁ − T₂)",
        tm.tau2,
        tm.tau1 + 2.0 * (t1 - t2),
        1e-12,
    )?;
    close(
        "motion start",
        plan.motion_start_time,
        plan.hit_time - tm.tau,
        1e-12,
    )?;
    let taus = [tm.tau1, tm.tau2];
    for k in 0..2 {
        let acc = tm.accelerations[k];
        if !(taus[k] > 0.0 && taus[k] <= tm.tau + CONSTRAINT_SLACK) {
            return Err(format!(
                "τ{} = {} not in (0, τ = {}]",
                k + 1,
                taus[k],
                tm.tau
            ));
        }
        if acc.abs() > arm.acceleration_limits[k] * (1.0 + CONSTRAINT_SLACK) {
            return Err(format!(
                "(29): |θ̈{}| = {} > δ = {}",
                k + 1,
                acc.abs(),
                arm.acceleration_limits[k]
            ));
        }
        if td[k].abs() > arm.velocity_limits[k] + CONSTRAINT_SLACK {
            return Err(format!("|θ̇{}| = {} over its limit", k + 1, td[k].abs()));
        }
        close("θ̈_k τ_k = θ̇_k", acc * taus[k], td[k], 1e-9)?;
        // (27′) by integrating the bang-coast profile here.
        let reached = arm.initial_angles[k]
            + 0.5 * acc * taus[k] * taus[k]
            + acc * taus[k] * (tm.tau - taus[k]);
        close("(27′) displacement", reached, th[k], 1e-9)?;
    }
    if tm.tau > sw.available + CONSTRAINT_SLACK {
        return Err(format!(
            "(30): τ = {} > τ_max − τ_p = {}",
            tm.tau, sw.available
        ));
    }
    if plan.motion_start_time < s.throw_time + pr.settings.planning_latency - CONSTRAINT_SLACK {
        return Err("the swing starts before planning ends".into());
    }
    Ok(sw)
}

/// The library's profile reaches the pose and velocity at impact and stays in range.
fn check_swing_profile(arm: &ArmParams, plan: &Plan) -> Result<(), String> {
    let (th, td, tm) = (plan.theta, plan.theta_dot, &plan.timing);
    let (th_end, rate_end, _) = batting::motion::swing_state(arm.initial_angles, tm, tm.tau);
    for k in 0..2 {
        close("swing_state θ at impact", th_end[k], th[k], 1e-9)?;
        close("swing_state θ̇ at impact", rate_end[k], td[k], 1e-9)?;
    }
    for i in 0..=50 {
        let (q, _, _) =
            batting::motion::swing_state(arm.initial_angles, tm, tm.tau * i as f64 / 50.0);
        for k in 0..2 {
            let r = [arm.theta1_range, arm.theta2_range][k];
            if q[k] < r[0] - 1e-12 || q[k] > r[1] + 1e-12 {
                return Err(format!("the swing leaves joint range {k}: {q:?}"));
            }
        }
    }
    Ok(())
}

/// The energy, and the feasible intervals at this pose: tight, covering the chosen θ̇₁, and
/// agreeing with a dense grid.
fn check_energy_and_intervals(pr: &Problem, plan: &Plan, sw: &Swing) -> Result<(), String> {
    let td = plan.theta_dot;
    let e_ours = energy(
        &pr.arm,
        plan.theta,
        td,
        pr.gravity,
        pr.settings.energy_model,
    );
    close("energy", plan.energy, e_ours, 1e-9)?;
    let ivs: Vec<(f64, f64)> = plan
        .feasible_theta1_dot
        .iter()
        .map(|i| (i.lo, i.hi))
        .collect();
    if !ivs.iter().any(|&(a, b)| td[0] >= a && td[0] <= b) {
        return Err(format!("θ̇₁ = {} is outside its intervals {ivs:?}", td[0]));
    }
    for &(a, b) in &ivs {
        check_interval_tight(sw, a, b)?;
    }
    check_intervals_dense(sw, &ivs, 4000)
}

/// A state found by the search: energy (J), θ (rad), θ̇ (rad/s).
pub type State = (f64, [f64; 2], [f64; 2]);

/// The outcome of the brute-force search.
#[derive(Debug, Clone)]
pub struct BruteForce {
    /// Lowest energy found (J), with its θ and θ̇.
    pub best: Option<State>,
    /// Lowest energy among random feasible states (J).
    pub random_min: f64,
    /// Feasible (contact, pose, root) states found.
    pub feasible_states: usize,
    /// Random feasible states drawn.
    pub random_states: usize,
    /// Where the best was found: patch index and contact parameter.
    pub best_contact: Option<(usize, f64)>,
}

/// One contact of the brute-force search: our own IK, W, task roots, feasible θ̇₁ set and
/// exact minimisation on each feasible piece. Returns the best `(E, θ, θ̇)` at this contact and
/// adds random feasible states to `random`.
struct Search<'a> {
    s: &'a Scenario,
    problem: &'a Problem,
    o: Vec2,
    angle: f64,
    v: Vec2,
    w: f64,
    available: f64,
}

impl Search<'_> {
    fn contact(
        &self,
        pi: usize,
        sp: f64,
        per_interval: usize,
        rng: &mut Pcg64Mcg,
        random: &mut (f64, usize),
        feasible_states: &mut usize,
    ) -> Option<State> {
        let pr = self.problem;
        let arm = &pr.arm;
        let g = pr.gravity;
        let patch = &pr.object.shape.as_shape().patches()[pi];
        let bp = patch.eval(sp);
        let (o, v, w) = (self.o, self.v, self.w);
        let p = o + rot(self.angle, bp.point);
        let n = rot(self.angle, bp.normal);
        let q = pr.target - o;
        let mut best: Option<State> = None;
        for (theta, _a) in inverse_kinematics(arm, p, n, arm.face().sign()) {
            let wm = body_mobility(pr.object.mass, pr.object.inertia, p - o)
                + arm_share(arm, theta, p, pr.settings.impact_model);
            let nwn = n.dot(&(wm * n));
            if !(nwn > 0.0) {
                continue;
            }
            let von = n.dot(&(v + perp(p - o) * w));
            let j = jacobian(arm, theta, p).transpose() * n;
            let kmat = kinetic_matrix(arm, theta, pr.settings.energy_model);
            let u = potential_energy(arm, theta, g);
            for c in task_speed_changes(v, n, q, g) {
                if !(c > 0.0 && q.x / (v.x + c * n.x) > 0.0) {
                    continue;
                }
                let vbn = von + c * pr.object.mass * nwn / (1.0 + pr.restitution);
                let sw = Swing {
                    delta: [
                        theta[0] - arm.initial_angles[0],
                        theta[1] - arm.initial_angles[1],
                    ],
                    lambda: [vbn / j.y, -j.x / j.y],
                    available: self.available,
                    omega: arm.velocity_limits,
                    delta_max: arm.acceleration_limits,
                };
                let set = sw.feasible_set(400);
                if !set.is_empty() {
                    *feasible_states += 1;
                }
                for (a, b) in set {
                    let (x, en) = minimize_on_line(&kmat, sw.lambda, u, a, b);
                    if best.map(|bb| en < bb.0).unwrap_or(true) {
                        best = Some((en, theta, [x, sw.w2(x)]));
                    }
                    for _ in 0..per_interval {
                        let x = if b > a { rng.random_range(a..b) } else { a };
                        if sw.feasible(x) {
                            let en = energy(arm, theta, [x, sw.w2(x)], g, pr.settings.energy_model);
                            random.0 = random.0.min(en);
                            random.1 += 1;
                        }
                    }
                }
            }
        }
        let _ = self.s;
        best
    }
}

/// Zoom levels around each promising sample, and sub-samples per level: each level narrows
/// the window by 50×, so five levels take a 3e-4 rad spacing below 1e-12.
const ZOOM_LEVELS: usize = 5;
const ZOOM_SAMPLES: usize = 100;

/// The search's running best: the lowest-energy state and where it was found.
struct Best {
    /// Lowest energy found (J), with its θ and θ̇.
    state: Option<State>,
    /// Its patch index and contact parameter.
    contact: Option<(usize, f64)>,
}

impl Best {
    /// Keep `r` (found at contact `at`) when it is lower than the best so far.
    fn offer(&mut self, r: Option<State>, at: (usize, f64)) {
        if let Some(r) = r {
            if self.state.map(|b| r.0 < b.0).unwrap_or(true) {
                self.state = Some(r);
                self.contact = Some(at);
            }
        }
    }
}

/// A contact parameter to zoom around: patch, parameter, half-width of the window, energy (J).
type Centre = (usize, f64, f64, f64);

/// The random part of the search: the generator and the random feasible states drawn.
struct Draws {
    /// The generator (seeded).
    rng: Pcg64Mcg,
    /// Lowest energy among random feasible states (J), and how many were drawn.
    random: (f64, usize),
    /// Feasible (contact, pose, root) states found.
    feasible_states: usize,
}

/// An independent minimum-energy search at one hit time: `samples` contact parameters spread
/// evenly over the object's hull patches, each evaluated by [`Search::contact`]; then dense
/// re-sampling (zooming, not bisection) around every sample that ends a feasible run and around
/// the best samples, since the optimum usually sits where a feasible range of contacts ends;
/// plus `samples/4` random contact parameters, and `per_interval` random θ̇₁ drawn in every
/// feasible piece at the uniform and the random contacts.
pub fn brute_force(
    s: &Scenario,
    problem: &Problem,
    hit_time: f64,
    samples: usize,
    per_interval: usize,
    seed: u64,
) -> BruteForce {
    let (o, angle, v, w) = object_at(s, hit_time);
    let search = Search {
        s,
        problem,
        o,
        angle,
        v,
        w,
        available: hit_time - s.throw_time - problem.settings.planning_latency,
    };
    let patches = problem.object.shape.as_shape().patches();
    let per_patch = (samples / patches.len()).max(1);
    let mut draws = Draws {
        rng: Pcg64Mcg::seed_from_u64(seed),
        random: (f64::INFINITY, 0usize),
        feasible_states: 0,
    };
    let mut best = Best {
        state: None,
        contact: None,
    };
    let mut centres: Vec<Centre> = Vec::new();
    for pi in 0..patches.len() {
        centres.extend(search.scan_patch(pi, per_patch, per_interval, &mut draws, &mut best));
    }
    for centre in centres {
        search.zoom(centre, &mut draws.rng, &mut best);
    }
    BruteForce {
        best: best.state,
        random_min: draws.random.0,
        feasible_states: draws.feasible_states,
        random_states: draws.random.1,
        best_contact: best.contact,
    }
}

impl Search<'_> {
    /// Patch `pi`: `per_patch` evenly spaced contacts, then `per_patch/4` random ones (each
    /// with `per_interval` random θ̇₁ per feasible piece); returns the centres to zoom around:
    /// every sample that ends a feasible run and the 8 best samples.
    fn scan_patch(
        &self,
        pi: usize,
        per_patch: usize,
        per_interval: usize,
        draws: &mut Draws,
        best: &mut Best,
    ) -> Vec<Centre> {
        let patch = &self.problem.object.shape.as_shape().patches()[pi];
        let (lo, hi, periodic) = patch.parameter_range();
        let h = (hi - lo) / per_patch as f64;
        let row: Vec<Option<State>> = (0..per_patch)
            .map(|k| {
                self.contact(
                    pi,
                    lo + h * (k as f64 + 0.5),
                    per_interval,
                    &mut draws.rng,
                    &mut draws.random,
                    &mut draws.feasible_states,
                )
            })
            .collect();
        let mut centres = Vec::new();
        for (k, r) in row.iter().enumerate() {
            let sp = lo + h * (k as f64 + 0.5);
            best.offer(*r, (pi, sp));
            let Some((e, ..)) = r else { continue };
            let neighbour = |j: isize| -> Option<bool> {
                if (0..per_patch as isize).contains(&j) {
                    Some(row[j as usize].is_some())
                } else if periodic {
                    Some(row[j.rem_euclid(per_patch as isize) as usize].is_some())
                } else {
                    None
                }
            };
            let ends_run = [-1isize, 1]
                .iter()
                .any(|&d| neighbour(k as isize + d) != Some(true));
            if ends_run {
                centres.push((pi, sp, h, *e));
            }
        }
        // Random contact parameters, with random θ̇₁ in their feasible pieces.
        for _ in 0..per_patch / 4 {
            let sp = draws.rng.random_range(lo..hi);
            let r = self.contact(
                pi,
                sp,
                per_interval,
                &mut draws.rng,
                &mut draws.random,
                &mut draws.feasible_states,
            );
            best.offer(r, (pi, sp));
        }
        let mut ranked: Vec<(usize, f64)> = row
            .iter()
            .enumerate()
            .filter_map(|(k, r)| r.map(|r| (k, r.0)))
            .collect();
        ranked.sort_by(|a, b| a.1.total_cmp(&b.1));
        for &(k, e) in ranked.iter().take(8) {
            centres.push((pi, lo + h * (k as f64 + 0.5), h, e));
        }
        centres
    }

    /// [`ZOOM_LEVELS`] levels of [`ZOOM_SAMPLES`] contacts around `centre`, each level
    /// centred on the previous level's best and 50× narrower; stops where a level finds
    /// nothing feasible.
    fn zoom(&self, (pi, mut centre, mut half, _): Centre, rng: &mut Pcg64Mcg, best: &mut Best) {
        let patch = &self.problem.object.shape.as_shape().patches()[pi];
        let (lo, hi, periodic) = patch.parameter_range();
        // Zoomed contacts draw no random states and are not counted.
        let mut dummy = (f64::INFINITY, 0usize);
        let mut dummy_count = 0;
        for _ in 0..ZOOM_LEVELS {
            let mut level_best: Option<(f64, f64)> = None;
            for k in 0..=ZOOM_SAMPLES {
                let mut sp = centre - half + 2.0 * half * k as f64 / ZOOM_SAMPLES as f64;
                if !periodic {
                    sp = sp.clamp(lo, hi);
                }
                let r = self.contact(pi, sp, 0, rng, &mut dummy, &mut dummy_count);
                best.offer(r, (pi, sp));
                if let Some((e, ..)) = r {
                    if level_best.map(|b| e < b.1).unwrap_or(true) {
                        level_best = Some((sp, e));
                    }
                }
            }
            let Some((sp, _)) = level_best else { break };
            centre = sp;
            half = 2.0 * half / ZOOM_SAMPLES as f64;
        }
    }
}
