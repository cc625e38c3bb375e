//! Independent re-derivations used by the integration tests.
//!
//! Nothing here calls the library's physics: the mass matrix comes from the kinetic energy of
//! the three bodies (link 1, link 2, bat), the contact Jacobian from rigid-body kinematics, the
//! swing constraints from NOTES §3 written out again, the energy from Sec. III-E. The tests
//! compare the library against these.
#![allow(dead_code)]
// `!(x > 0.0)` is deliberate throughout: a NaN must count as a violated constraint.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Loops over the two joints read better indexed.
#![allow(clippy::needless_range_loop)]

pub mod plan_check;

use batting::arm::{ArmParams, EnergyModel};
use batting::impact::ImpactModel;
use batting::math::Vec2;
use nalgebra::{Matrix2, Vector2};

/// `v⊥`, counter-clockwise by π/2.
pub fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// Planar cross product.
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Unit vector at polar angle `t`.
pub fn unit(t: f64) -> Vec2 {
    Vec2::new(t.cos(), t.sin())
}

/// Counter-clockwise rotation by `t`.
pub fn rot(t: f64, v: Vec2) -> Vec2 {
    let (s, c) = t.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Joint 2 (m).
pub fn joint2(arm: &ArmParams, theta: [f64; 2]) -> Vec2 {
    unit(theta[0]) * arm.l1
}

/// The velocity of the point of link 2 (or the bat) at world point `p` (m/s): joint 1 turns
/// everything about the origin, joint 2 turns link 2 about J₂.
pub fn link2_point_velocity(
    arm: &ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    p: Vec2,
) -> Vec2 {
    perp(p) * theta_dot[0] + perp(p - joint2(arm, theta)) * theta_dot[1]
}

/// The contact Jacobian as two columns `∂v/∂θ̇_k`, from [`link2_point_velocity`].
pub fn jacobian(arm: &ArmParams, theta: [f64; 2], p: Vec2) -> Matrix2<f64> {
    let c1 = link2_point_velocity(arm, theta, [1.0, 0.0], p);
    let c2 = link2_point_velocity(arm, theta, [0.0, 1.0], p);
    Matrix2::new(c1.x, c2.x, c1.y, c2.y)
}

/// Kinetic energy of the arm from the three bodies (J). Link 1 turns about J₁ with inertia
/// σ₁ about J₁ (or σ₁ + m₁d₁² when σ₁ is about its COM). Link 2 and the bat: with `v` the
/// velocity of J₂ and `ω = θ̇₁ + θ̇₂`, `T = ½m|v|² + m v·(ω (d l̂₂)⊥) + ½σω²`, σ about J₂.
pub fn arm_kinetic_energy(arm: &ArmParams, theta: [f64; 2], theta_dot: [f64; 2]) -> f64 {
    let [w1, w2] = theta_dot;
    let sigma1_j1 = if arm.sigma1_about_com {
        arm.sigma1 + arm.m1 * arm.d1 * arm.d1
    } else {
        arm.sigma1
    };
    let l2_hat = unit(theta[0] + theta[1]);
    let v_j2 = perp(unit(theta[0])) * (arm.l1 * w1);
    let omega = w1 + w2;
    let body = |m: f64, d: f64, sigma: f64| {
        0.5 * m * v_j2.norm_squared()
            + m * v_j2.dot(&(perp(l2_hat * d) * omega))
            + 0.5 * sigma * omega * omega
    };
    0.5 * sigma1_j1 * w1 * w1 + body(arm.m2, arm.d2, arm.sigma2) + body(arm.mb, arm.db, arm.sigmab)
}

/// The mass matrix by polarisation of [`arm_kinetic_energy`] (kg·m²).
pub fn mass_matrix(arm: &ArmParams, theta: [f64; 2]) -> Matrix2<f64> {
    polarise(|w| arm_kinetic_energy(arm, theta, w))
}

/// The kinetic-energy matrix under `model` (kg·m²).
pub fn kinetic_matrix(arm: &ArmParams, theta: [f64; 2], model: EnergyModel) -> Matrix2<f64> {
    match model {
        EnergyModel::Physical => mass_matrix(arm, theta),
        EnergyModel::Paper => polarise(|w| printed_kinetic_energy(arm, theta, w)),
    }
}

/// The printed Sec. III-E kinetic energy (J): `T₁ = ½σ₁θ̇₁²`,
/// `T_i = ½σ_iθ̇₂² + ½m_i l₁²θ̇₁² + m_i d_i l₁ cos θ₂ (θ̇₁² + θ̇₁θ̇₂)`, i = 2, b.
pub fn printed_kinetic_energy(arm: &ArmParams, theta: [f64; 2], theta_dot: [f64; 2]) -> f64 {
    let [w1, w2] = theta_dot;
    let c = theta[1].cos();
    let ti = |m: f64, d: f64, s: f64| {
        0.5 * s * w2 * w2
            + 0.5 * m * arm.l1 * arm.l1 * w1 * w1
            + m * d * arm.l1 * c * (w1 * w1 + w1 * w2)
    };
    0.5 * arm.sigma1 * w1 * w1 + ti(arm.m2, arm.d2, arm.sigma2) + ti(arm.mb, arm.db, arm.sigmab)
}

/// Sec. III-E potential energy relative to J₁ (J).
pub fn potential_energy(arm: &ArmParams, theta: [f64; 2], g: f64) -> f64 {
    let (s1, s12) = (theta[0].sin(), (theta[0] + theta[1]).sin());
    arm.m1 * g * arm.d1 * s1
        + arm.m2 * g * (arm.l1 * s1 + arm.d2 * s12)
        + arm.mb * g * (arm.l1 * s1 + arm.db * s12)
}

/// Total energy under `model` (J).
pub fn energy(
    arm: &ArmParams,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    g: f64,
    model: EnergyModel,
) -> f64 {
    let t = match model {
        EnergyModel::Physical => arm_kinetic_energy(arm, theta, theta_dot),
        EnergyModel::Paper => printed_kinetic_energy(arm, theta, theta_dot),
    };
    t + potential_energy(arm, theta, g)
}

/// `W_object = 𝟙/m + r⊥r⊥ᵀ/σ` (1/kg), eq. (4).
pub fn body_mobility(mass: f64, inertia: f64, r: Vec2) -> Matrix2<f64> {
    let rp = perp(r);
    Matrix2::identity() / mass + rp * rp.transpose() / inertia
}

/// The arm's share of `W`: `J M⁻¹ Jᵀ` (rigid), or the printed Sec. III-C matrix (paper).
pub fn arm_share(arm: &ArmParams, theta: [f64; 2], p: Vec2, model: ImpactModel) -> Matrix2<f64> {
    match model {
        ImpactModel::Paper => {
            let l1h = unit(theta[0]);
            let l2h = unit(theta[0] + theta[1]);
            let a = l2h.dot(&(p - l1h * arm.l1));
            let s2 = arm.sigma2 + arm.m2 * arm.l1 * arm.l1;
            let sb = arm.sigmab + arm.mb * (l1h * arm.l1 + l2h * arm.db).norm_squared();
            let (l1p, l2p) = (perp(l1h), perp(l2h));
            l1p * (l1p * arm.l1 + l2p * a).transpose() * (arm.l1 / arm.sigma1)
                + l2p * l2p.transpose() * (a * a / (s2 + sb))
        }
        _ => {
            let j = jacobian(arm, theta, p);
            let m = mass_matrix(arm, theta);
            j * m.try_inverse().expect("mass matrix invertible") * j.transpose()
        }
    }
}

/// Joint-velocity change for impulse `i n` on the object (so `−i n` on the bat) (rad/s):
/// rigid `−M⁻¹Jᵀn i`; paper the printed `Δθ̇₁ = −(l₁/σ₁) l̂₁ × I`, `Δθ̇₂ = −a/(σ̄₂ + σ̄_b) l̂₂ × I`.
pub fn arm_delta(
    arm: &ArmParams,
    theta: [f64; 2],
    p: Vec2,
    n: Vec2,
    i: f64,
    model: ImpactModel,
) -> [f64; 2] {
    match model {
        ImpactModel::Paper => {
            let l1h = unit(theta[0]);
            let l2h = unit(theta[0] + theta[1]);
            let a = l2h.dot(&(p - l1h * arm.l1));
            let s2 = arm.sigma2 + arm.m2 * arm.l1 * arm.l1;
            let sb = arm.sigmab + arm.mb * (l1h * arm.l1 + l2h * arm.db).norm_squared();
            let imp = n * i;
            [
                -(arm.l1 / arm.sigma1) * cross(l1h, imp),
                -(a / (s2 + sb)) * cross(l2h, imp),
            ]
        }
        _ => {
            let j = jacobian(arm, theta, p);
            let m = mass_matrix(arm, theta);
            let d = -(m.try_inverse().expect("invertible") * j.transpose() * n * i);
            [d.x, d.y]
        }
    }
}

/// Composite Simpson rule with `steps` (even) intervals.
pub fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, steps: usize) -> f64 {
    let h = (b - a) / steps as f64;
    let mut s = f(a) + f(b);
    for k in 1..steps {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(a + h * k as f64);
    }
    s * h / 3.0
}

/// The swing limits of one pose (NOTES §3), written out again for the tests.
#[derive(Debug, Clone, Copy)]
pub struct Swing {
    /// `Δθ = θ − θ⁰` (rad).
    pub delta: [f64; 2],
    /// `θ̇₂ = λ₁ + λ₂θ̇₁`.
    pub lambda: [f64; 2],
    /// `τ_max − τ_p` (s).
    pub available: f64,
    /// `ω_k` (rad/s).
    pub omega: [f64; 2],
    /// `δ_k` (rad/s²).
    pub delta_max: [f64; 2],
}

/// Which constraint a state violates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Violation {
    /// `|θ̇_k| > ω_k`.
    Speed(usize),
    /// `Δθ_k θ̇_k ≤ 0` (26′): the joint would have to move away from its target.
    Direction(usize),
    /// No `τ₁` satisfies (27′), (29), `τ_k ≤ τ` and (30) together.
    Timing,
}

impl Swing {
    /// `θ̇₂` on the line.
    pub fn w2(&self, w1: f64) -> f64 {
        self.lambda[0] + self.lambda[1] * w1
    }

    /// The interval of `τ₁` allowed by the raw constraints, eliminated by hand: from (27′)
    /// `τ = T₁ + τ₁/2`, `τ₂ = τ₁ + 2(T₁ − T₂)`; then `τ₁ ≤ τ`, `τ₂ ≤ τ`, `τ ≤ τ_max − τ_p`,
    /// `τ₁ ≥ |θ̇₁|/δ₁`, `τ₂ ≥ |θ̇₂|/δ₂`, each linear in `τ₁`.
    pub fn tau1_window(&self, w1: f64) -> (f64, f64) {
        let w2 = self.w2(w1);
        let t1 = self.delta[0] / w1;
        let t2 = self.delta[1] / w2;
        let lower =
            (w1.abs() / self.delta_max[0]).max(w2.abs() / self.delta_max[1] - 2.0 * (t1 - t2));
        let upper = (2.0 * t1)
            .min(4.0 * t2 - 2.0 * t1)
            .min(2.0 * (self.available - t1));
        (lower, upper)
    }

    /// Every violated constraint at `θ̇₁` (empty when feasible).
    pub fn violations(&self, w1: f64) -> Vec<Violation> {
        let w = [w1, self.w2(w1)];
        let mut out = Vec::new();
        for k in 0..2 {
            if w[k].abs() > self.omega[k] {
                out.push(Violation::Speed(k));
            }
            if !(self.delta[k] * w[k] > 0.0) {
                out.push(Violation::Direction(k));
            }
        }
        if out.iter().all(|v| !matches!(v, Violation::Direction(_))) {
            let (lo, hi) = self.tau1_window(w1);
            if !(lo <= hi) {
                out.push(Violation::Timing);
            }
        }
        out
    }

    /// Whether every constraint holds.
    pub fn feasible(&self, w1: f64) -> bool {
        self.violations(w1).is_empty()
    }

    /// The six (31) constraints `U_j − L_i ≥ 0` as functions of θ̇₁ (s).
    pub fn timing_slacks(&self, w1: f64) -> [f64; 6] {
        let w2 = self.w2(w1);
        let t1 = self.delta[0] / w1;
        let t2 = self.delta[1] / w2;
        let l = [
            w1.abs() / self.delta_max[0],
            w2.abs() / self.delta_max[1] - 2.0 * (t1 - t2),
        ];
        let u = [2.0 * t1, 4.0 * t2 - 2.0 * t1, 2.0 * (self.available - t1)];
        [
            u[0] - l[0],
            u[1] - l[0],
            u[2] - l[0],
            u[0] - l[1],
            u[1] - l[1],
            u[2] - l[1],
        ]
    }

    /// The feasible θ̇₁ set, independent of the library's polynomial roots: knots at the ends
    /// of the linear constraints (speed limits, directions) and at every sign change of each
    /// (31) constraint function on a grid of `grid` cells, refined by bisection to 1e-14 rad/s;
    /// each piece between knots is kept when its midpoint is feasible. A constraint with two
    /// roots inside one grid cell could be missed, which can only make a brute-force minimum
    /// higher, never lower.
    pub fn feasible_set(&self, grid: usize) -> Vec<(f64, f64)> {
        let (lo, hi) = (-self.omega[0], self.omega[0]);
        let mut knots = vec![lo, hi, 0.0];
        if self.lambda[1] != 0.0 {
            for y in [0.0, self.omega[1], -self.omega[1]] {
                knots.push((y - self.lambda[0]) / self.lambda[1]);
            }
        }
        let xs: Vec<f64> = (0..=grid)
            .map(|k| lo + (hi - lo) * k as f64 / grid as f64)
            .collect();
        let vals: Vec<[f64; 6]> = xs.iter().map(|&x| self.timing_slacks(x)).collect();
        for i in 0..6 {
            for k in 1..xs.len() {
                let (fa, fb) = (vals[k - 1][i], vals[k][i]);
                if !(fa.is_finite() && fb.is_finite()) || (fa > 0.0) == (fb > 0.0) {
                    continue;
                }
                let (mut a, mut b) = (xs[k - 1], xs[k]);
                let sa = fa > 0.0;
                while b - a > 1e-14 {
                    let m = 0.5 * (a + b);
                    if (self.timing_slacks(m)[i] > 0.0) == sa {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                knots.push(a);
                knots.push(b);
            }
        }
        knots.retain(|x| x.is_finite() && *x >= lo && *x <= hi);
        knots.sort_by(|a, b| a.total_cmp(b));
        knots.dedup();
        let mut out: Vec<(f64, f64)> = Vec::new();
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b > a && self.feasible(0.5 * (a + b)) {
                match out.last_mut() {
                    Some(last) if last.1 == a => last.1 = b,
                    _ => out.push((a, b)),
                }
            }
        }
        // Shrink each end onto the last feasible point (knots are bracket ends).
        out.iter_mut()
            .map(|&mut (a, b)| {
                let a = if self.feasible(a) { a } else { a + 1e-13 };
                let b = if self.feasible(b) { b } else { b - 1e-13 };
                (a, b)
            })
            .filter(|(a, b)| a <= b)
            .collect()
    }
}

/// The kinetic-energy matrix of a quadratic form `t(θ̇)` by polarisation (kg·m²).
pub fn polarise(t: impl Fn([f64; 2]) -> f64) -> Matrix2<f64> {
    let m11 = 2.0 * t([1.0, 0.0]);
    let m22 = 2.0 * t([0.0, 1.0]);
    let m12 = t([1.0, 1.0]) - 0.5 * m11 - 0.5 * m22;
    Matrix2::new(m11, m12, m12, m22)
}

/// Exact minimum over `[a, b]` of `E(x) = ½ wᵀKw + u`, `w = (x, λ₁ + λ₂x)`: a quadratic in
/// `x`, so the minimum is at an end or at the stationary point. Returns `(θ̇₁, E)`.
pub fn minimize_on_line(k: &Matrix2<f64>, lambda: [f64; 2], u: f64, a: f64, b: f64) -> (f64, f64) {
    let e = |x: f64| {
        let w = Vector2::new(x, lambda[0] + lambda[1] * x);
        0.5 * w.dot(&(k * w)) + u
    };
    let c2 = 0.5 * (k[(0, 0)] + 2.0 * k[(0, 1)] * lambda[1] + k[(1, 1)] * lambda[1] * lambda[1]);
    let c1 = k[(0, 1)] * lambda[0] + k[(1, 1)] * lambda[0] * lambda[1];
    let mut best = if e(a) <= e(b) { (a, e(a)) } else { (b, e(b)) };
    if c2 > 0.0 {
        let x = -c1 / (2.0 * c2);
        if x > a && x < b && e(x) < best.1 {
            best = (x, e(x));
        }
    }
    best
}

/// An independent inverse kinematics (eqs. (16)-(20), corrected (21)): the poses putting the
/// striking face (`face` = ±1, normal `face·l̂₂⊥`) on `p` with normal `n`, in the arm's ranges.
pub fn inverse_kinematics(arm: &ArmParams, p: Vec2, n: Vec2, face: f64) -> Vec<([f64; 2], f64)> {
    let np = n.dot(&p);
    if np.abs() > arm.l1 {
        return Vec::new();
    }
    // n = face · l̂₂⊥ ⇒ l̂₂ = −face · n⊥.
    let l2h = perp(n) * (-face);
    let alpha = n.y.atan2(n.x);
    let beta = (np / arm.l1).acos();
    let mut out = Vec::new();
    for t1 in [alpha - beta, alpha + beta] {
        let a = l2h.dot(&(p - unit(t1) * arm.l1));
        if !(a > arm.l2 && a <= arm.l2 + arm.lb) {
            continue;
        }
        let mut theta1 = t1;
        while theta1 < arm.theta1_range[0] {
            theta1 += std::f64::consts::TAU;
        }
        while theta1 > arm.theta1_range[1] {
            theta1 -= std::f64::consts::TAU;
        }
        if theta1 < arm.theta1_range[0] {
            continue;
        }
        let mut theta2 = l2h.y.atan2(l2h.x) - t1;
        while theta2 > std::f64::consts::PI {
            theta2 -= std::f64::consts::TAU;
        }
        while theta2 <= -std::f64::consts::PI {
            theta2 += std::f64::consts::TAU;
        }
        if theta2 < arm.theta2_range[0] || theta2 > arm.theta2_range[1] {
            continue;
        }
        out.push(([theta1, theta2], a));
    }
    out
}

/// The real roots `c` of the task equation (12) with `V⁺ = V⁻ + c n̂`, by its own quadratic
/// in `c` (expanded again here from (12)): `q_y V_x² − V_x V_y q_x + ½ g q_x² = 0`.
pub fn task_speed_changes(v: Vec2, n: Vec2, q: Vec2, g: f64) -> Vec<f64> {
    // V_x = v_x + c n_x, V_y = v_y + c n_y.
    let a = q.y * n.x * n.x - n.x * n.y * q.x;
    let b = 2.0 * q.y * v.x * n.x - (v.x * n.y + n.x * v.y) * q.x;
    let c = q.y * v.x * v.x - v.x * v.y * q.x + 0.5 * g * q.x * q.x;
    if a.abs() < 1e-300 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let d = b * b - 4.0 * a * c;
    if d < 0.0 {
        return Vec::new();
    }
    let s = d.sqrt();
    let mut r = vec![(-b - s) / (2.0 * a), (-b + s) / (2.0 * a)];
    r.sort_by(|x, y| x.total_cmp(y));
    r
}

/// Height error (m) of a ballistic flight from `o` with velocity `v` when it reaches the
/// target's x; `None` if it never does in positive time.
pub fn miss_at_target_x(o: Vec2, v: Vec2, g: f64, d: Vec2) -> Option<(f64, f64)> {
    if v.x == 0.0 {
        return None;
    }
    let t = (d.x - o.x) / v.x;
    if !(t > 0.0) {
        return None;
    }
    let y = o.y + v.y * t - 0.5 * g * t * t;
    Some((t, y - d.y))
}

/// `Vector2` from an array.
pub fn v2(a: [f64; 2]) -> Vec2 {
    Vector2::new(a[0], a[1])
}
