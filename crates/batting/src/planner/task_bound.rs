//! A closed-form necessary condition for any feasible state at one hit time (issue 10 item 2):
//! when it fails, the hit time has no feasible batting state at any contact, so the planner
//! skips its refinement (the margin climbing between infeasible samples, the worst case's
//! cost) without changing any answer.
//!
//! Ballistic flight, frictionless impact. A valid task root (eq. (14), NOTES §2 item 4) sends
//! the centre of mass through the target `q = d − o_o` after a flight time `T > 0`, so its
//! post-impact velocity is `V⁺(T) = q/T + ½gT ŷ` (eq. (11)), its speed change `c = |D|` and
//! its normal `n̂ = D/|D|` with `D = V⁺(T) − V⁻` (eq. (10)). Eq. (9) gives
//! `v_bn⁻ = v_on⁻ + c m_o n̂ᵀWn̂/(1 + e)`, where `m_o n̂ᵀWn̂ ≥ 1` (the rigid arm's term
//! `J M⁻¹ Jᵀ` and the object's rotational term are positive semi-definite), and
//! `v_on⁻ = n̂ᵀ(V⁻ + ω r_o⊥) ≥ n̂ᵀV⁻ − |ω| r` (`r` the bounding radius, `|r_o| ≤ r`). The bat's
//! normal velocity is `v_bn⁻ = (J₁ᵀn̂) θ̇₁ + (J₂ᵀn̂) θ̇₂` with `|θ̇_k| ≤ ω_k` (Ω_k of (31)),
//! `|J₁ᵀn̂| = |p × n̂| ≤ min(|o_o × n̂| + r, l₁ + l₂ + l_b)` and `|J₂ᵀn̂| = a ≤ l₂ + l_b` (18).
//! So a feasible state at flight time `T` needs, multiplied by `|D|`,
//!
//! `G = (1 + e)(ω₁ min(|o_o × D| + r|D|, (l₁ + l₂ + l_b)|D|) + (ω₂(l₂ + l_b) + |ω| r)|D| − DᵀV⁻) − |D|² ≥ 0`
//!
//! and the reachability condition (19) `|n̂ᵀp| ≤ l₁` needs `R = (l₁ + r)|D| − |Dᵀo_o| ≥ 0`.
//! [`HitTime::task_speed_possible`] proves that no `T > 0` meets both, or gives up: the flight
//! times where `R < 0` are first taken out exactly (`R`'s sign is that of a product of two
//! quadratics in `T`, [`ReachFactors`]), then `G` and `R` are bounded from above on boxes of `D`
//! over intervals of the flight times left (branch and bound, capped).

use super::swing_bound::{inner_radius, NormalArc, SwingBound};
use super::HitTime;
use crate::aero_task::FlightModel;
use crate::impact::ImpactModel;
use crate::math::{cross, Vec2};
use crate::shapes::Patch;

/// Relative slack (of each condition's scale) by which an upper bound must be negative for an
/// interval to count as excluded: the bounds are evaluated in floating point (relative error
/// ~1e-15), and the task roots and swing limits the planner computes carry similar rounding,
/// so 1e-9 keeps the proof strictly conservative.
const BOUND_SLACK: f64 = 1e-9;

/// Cap on the intervals of flight time examined: the worst-case scenarios need a few dozen;
/// past the cap the condition gives up (proves nothing), so the planner searches as before.
const MAX_INTERVALS: usize = 256;

/// The longest parameter interval (rad) a sector is formed for: below π, an ellipse's or a
/// vertex's normals turn by less than π, so the arc between the end normals holds them all;
/// the planner asks about two sampling steps.
const MAX_SECTOR_PARAMETER: f64 = 1.5;

/// Flight times tried for a witness before the branch and bound (geometrically spaced over
/// the range): enough to find one quickly where the condition holds on a tenth of the range.
const WITNESS_GRID: usize = 12;

/// Relative width (of the flight time) by which the flight times excluded by (19) alone stop
/// short of a sign change of its factors: a factor vanishes there, so an interval ending there
/// could not be decided by its sign; the slivers left join the intervals searched. 1e-6 is far
/// above the roots' rounding and far below what the other bound can separate.
const SIGN_CHANGE_MARGIN: f64 = 1e-6;

/// The most intervals left after (19)'s exact exclusions: one more than the intervals between
/// its factors' four sign changes (at most five).
const MAX_REGIONS: usize = 6;

/// The witness grid's points tried first (0 the shortest flight): where the built-in throws
/// hit times that the condition keeps show their witness (paper-ellipse and paper-polygon at
/// 2 and 3, hexagon at 3), tried before the flight times where (19) fails are computed.
const WITNESS_FIRST: [usize; 2] = [2, 3];

/// Depth of the interval stack (a binary split per level): 2⁻⁴⁰ of the flight-time range is
/// far below anything the bounds can separate.
const MAX_DEPTH: usize = 40;

/// The fixed inputs of the condition at one hit time.
struct TaskSpeedBound {
    /// `o_o`: the centre of mass at the hit time (m), the arm's base at the origin.
    position: Vec2,
    /// `V⁻` (m/s).
    velocity: Vec2,
    /// `|o_o|` (m).
    distance: f64,
    /// `|V⁻|` (m/s).
    speed: f64,
    /// `q`: the target relative to the centre of mass (m).
    q: Vec2,
    /// Gravity (m/s²), positive.
    gravity: f64,
    /// `1 + e`.
    one_plus_e: f64,
    /// `ω₁` (rad/s).
    omega1: f64,
    /// `l₁ + l₂ + l_b` (m): the longest lever of joint 1 on the bat.
    lever1: f64,
    /// `ω₂(l₂ + l_b)` (m/s): joint 2's most normal speed.
    speed2: f64,
    /// `|ω|`, the object's spin (rad/s).
    spin: f64,
    /// `m_o/(σ_o(1 + e))` (1/(m²·s⁰)): the rotational mobility's share in eq. (9).
    rotational: f64,
    /// The object's bounding radius `r` (m).
    radius: f64,
    /// `l₁ + r` (m): the most `|n̂ᵀo_o|` allowed by (19).
    reach: f64,
    /// The normals allowed, if restricted to a patch's parameter interval.
    sector: Option<Sector>,
}

/// `c₂T² + c₁T + c₀` in the flight time `T` (s).
#[derive(Debug, Clone, Copy)]
struct Quadratic {
    c2: f64,
    c1: f64,
    c0: f64,
}

impl Quadratic {
    fn at(&self, t: f64) -> f64 {
        (self.c2 * t + self.c1) * t + self.c0
    }

    /// The least and greatest value over `[a, b]`: the ends', and the vertex's where inside.
    fn range(&self, a: f64, b: f64) -> (f64, f64) {
        let (mut lo, mut hi) = ordered(self.at(a), self.at(b));
        let vertex = -self.c1 / (2.0 * self.c2); // NaN or ±∞ for a line: never inside
        if vertex > a && vertex < b {
            let v = self.at(vertex);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        (lo, hi)
    }

    /// The real roots (NaN where there is none): split points, not part of any proof.
    fn roots(&self) -> [f64; 2] {
        let (a, b, c) = (self.c2, self.c1, self.c0);
        if a == 0.0 {
            return [-c / b, f64::NAN];
        }
        let disc = b * b - 4.0 * a * c;
        if disc.is_nan() || disc < 0.0 {
            return [f64::NAN; 2];
        }
        // The stable form: no cancellation between −b and the root of the discriminant.
        let m = -0.5 * (b + disc.sqrt().copysign(b));
        [m / a, c / m]
    }
}

/// The reachability condition (19) along the flight, exactly: with `ô = o_o/|o_o|`,
/// `A = Dᵀô` and `B = ô × D`, `R = (l₁ + r)|D| − |Dᵀo_o| ≥ 0` is
/// `(|o_o|² − (l₁ + r)²)A² ≤ (l₁ + r)²B²`, which for `|o_o| > l₁ + r` is
/// `(B − κA)(B + κA) ≥ 0` with `κ = √(|o_o|² − (l₁ + r)²)/(l₁ + r)`. `T·A` and `T·B` are
/// quadratics in the flight time (`T·D = q − TV⁻ + ½gT²ŷ`), so each factor times `T` is one,
/// and its exact range on an interval decides the factor's sign there.
#[derive(Debug, Clone, Copy)]
struct ReachFactors {
    /// `T(B − κA)`.
    minus: Quadratic,
    /// `T(B + κA)`.
    plus: Quadratic,
    /// `T(|TB|'s coefficients + κ|TA|'s)`: the size of both factors' rounding.
    scale: Quadratic,
}

impl ReachFactors {
    /// The factors at one hit time, `None` where (19) holds at every flight time
    /// (`|o_o| ≤ l₁ + r`).
    fn new(bound: &TaskSpeedBound) -> Option<Self> {
        let TaskSpeedBound {
            position,
            velocity,
            distance: d,
            q,
            gravity,
            reach,
            ..
        } = *bound;
        if d.is_nan() || d <= reach * (1.0 + BOUND_SLACK) {
            return None;
        }
        let o = position / d;
        let kappa = ((d - reach) * (d + reach)).sqrt() / reach;
        let half_g = 0.5 * gravity;
        // T·A = (q − TV⁻ + ½gT²ŷ)ᵀô and T·B = ô × (q − TV⁻ + ½gT²ŷ).
        let a = [half_g * o.y, -velocity.dot(&o), q.dot(&o)];
        let b = [half_g * o.x, -cross(o, velocity), cross(o, q)];
        let combine = |sign: f64| Quadratic {
            c2: b[0] + sign * kappa * a[0],
            c1: b[1] + sign * kappa * a[1],
            c0: b[2] + sign * kappa * a[2],
        };
        let size = |k: usize| b[k].abs() + kappa * a[k].abs();
        Some(ReachFactors {
            minus: combine(-1.0),
            plus: combine(1.0),
            scale: Quadratic {
                c2: size(0),
                c1: size(1),
                c0: size(2),
            },
        })
    }

    /// Whether (19) fails at every flight time of `[a, b]` (`0 < a ≤ b`): one factor is
    /// positive and the other negative throughout, each by the slack.
    fn excludes(&self, a: f64, b: f64) -> bool {
        let slack = BOUND_SLACK * self.scale.at(b);
        let (m_lo, m_hi) = self.minus.range(a, b);
        let (p_lo, p_hi) = self.plus.range(a, b);
        (m_lo > slack && p_hi < -slack) || (m_hi < -slack && p_lo > slack)
    }

    /// The flight times of `(lo, hi)` where a factor changes sign, sorted, in `out`; their
    /// count.
    fn sign_changes(&self, lo: f64, hi: f64, out: &mut [f64; 4]) -> usize {
        let mut n = 0;
        for t in self.minus.roots().into_iter().chain(self.plus.roots()) {
            if t > lo && t < hi {
                out[n] = t;
                n += 1;
            }
        }
        out[..n].sort_unstable_by(f64::total_cmp);
        n
    }
}

/// The contact normals `n̂` of a patch over a parameter interval: the arc from `from`
/// counter-clockwise to `to` (less than π), with `mid` between them.
#[derive(Debug, Clone, Copy)]
struct Sector {
    from: Vec2,
    to: Vec2,
    mid: Vec2,
}

impl Sector {
    /// Whether every point of the box with these corners has a direction outside the arc,
    /// by a separating half-plane through the origin (`D = c n̂` with `c > 0`, so `D` must
    /// lie in the arc's cone).
    fn excludes(&self, corners: &[Vec2; 4]) -> bool {
        let outside =
            |side: &dyn Fn(&Vec2) -> f64| corners.iter().all(|d| side(d) < -BOUND_SLACK * d.norm());
        outside(&|d| cross(self.from, *d))
            || outside(&|d| cross(*d, self.to))
            || outside(&|d| d.dot(&self.mid))
    }
}

/// Upper bounds of `G` and `R` over one interval of flight times, with their scales.
struct IntervalBound {
    g: f64,
    g_scale: f64,
    r: f64,
    r_scale: f64,
}

impl IntervalBound {
    /// An interval whose normals all lie outside the sector.
    const EXCLUDED: IntervalBound = IntervalBound {
        g: -1.0,
        g_scale: 0.0,
        r: -1.0,
        r_scale: 0.0,
    };

    /// Whether the interval provably has no feasible flight time.
    fn excluded(&self) -> bool {
        self.g < -BOUND_SLACK * self.g_scale || self.r < -BOUND_SLACK * self.r_scale
    }
}

impl TaskSpeedBound {
    /// The flight times `T` where `|D(T)|` can be small enough for `G ≥ 0`: `G ≥ 0` needs
    /// `|D| ≤ C = (1 + e)(ω₁ l + ω₂(l₂ + l_b) + |ω| r + |V⁻|)` (`l` joint 1's lever), so
    /// `|V⁺| ≤ S = C + |V⁻|`: `|q_x|/T ≤ S` and `gT/2 − |q_y|/T ≤ S`.
    fn flight_time_range(&self) -> (f64, f64) {
        let lever = (self.distance + self.radius).min(self.lever1);
        let v = self.speed;
        let c = self.one_plus_e * (self.omega1 * lever + self.speed2 + self.spin_gain(0.0) + v);
        let s = c + v;
        let lo = self.q.x.abs() / s;
        let hi = (s + (s * s + 2.0 * self.gravity * self.q.y.abs()).sqrt()) / self.gravity;
        (lo, hi)
    }

    /// Upper bounds of `G` and `R` for `T ∈ [a, b]` (`0 < a < b`), from the box of `D`:
    /// `V⁺_x = q_x/T` is monotone and `V⁺_y` has its exact range (below).
    #[inline(always)]
    fn bound(&self, a: f64, b: f64) -> IntervalBound {
        let (corners, dx, dy) = self.d_box(a, b);
        if self.sector.is_some_and(|s| s.excludes(&corners)) {
            return IntervalBound::EXCLUDED;
        }
        let max_norm = corners
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.norm_squared()))
            .sqrt();
        // The box's nearest point to the origin.
        let min_norm = Vec2::new(clamp_to(0.0, dx), clamp_to(0.0, dy)).norm();
        self.relaxed_bound(&corners, min_norm, max_norm)
    }

    /// The box of `D = V⁺(T) − V⁻` for `T ∈ [a, b]`: its corners and its ranges of `D_x`, `D_y`.
    #[inline(always)]
    fn d_box(&self, a: f64, b: f64) -> ([Vec2; 4], (f64, f64), (f64, f64)) {
        let (qx, qy, g) = (self.q.x, self.q.y, self.gravity);
        let (x_lo, x_hi) = ordered(qx / a, qx / b);
        // V⁺_y(T) = q_y/T + gT/2 is convex for q_y ≥ 0 (least at T* = √(2q_y/g)) and
        // increasing for q_y < 0: its range is that of the ends, and T* where inside.
        let vy = |t: f64| qy / t + 0.5 * g * t;
        let (mut y_lo, y_hi) = ordered(vy(a), vy(b));
        if qy > 0.0 {
            let t_min = (2.0 * qy / g).sqrt();
            if t_min > a && t_min < b {
                y_lo = y_lo.min(vy(t_min));
            }
        }
        let dx = (x_lo - self.velocity.x, x_hi - self.velocity.x);
        let dy = (y_lo - self.velocity.y, y_hi - self.velocity.y);
        let corners = [
            Vec2::new(dx.0, dy.0),
            Vec2::new(dx.0, dy.1),
            Vec2::new(dx.1, dy.0),
            Vec2::new(dx.1, dy.1),
        ];
        (corners, dx, dy)
    }

    /// The relaxed bounds of `G` and `R` (module docs) over a box of `D` with these corners and
    /// least and greatest `|D|`.
    #[inline(always)]
    fn relaxed_bound(&self, corners: &[Vec2; 4], min_norm: f64, max_norm: f64) -> IntervalBound {
        let (mut max_moment, mut min_along_v) = (0.0_f64, f64::INFINITY);
        let (mut along_x_lo, mut along_x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for d in corners {
            max_moment = max_moment.max(cross(self.position, *d).abs());
            min_along_v = min_along_v.min(d.dot(&self.velocity));
            let along_x = d.dot(&self.position);
            along_x_lo = along_x_lo.min(along_x);
            along_x_hi = along_x_hi.max(along_x);
        }
        // The least |Dᵀo_o| over the box: 0 where the linear form changes sign.
        let min_abs_along_x = along_x_lo.max(-along_x_hi).max(0.0);
        let joint1 =
            self.omega1 * (max_moment + self.radius * max_norm).min(self.lever1 * max_norm);
        let speed = joint1 + (self.speed2 + self.spin_gain(min_norm)) * max_norm - min_along_v;
        let g_scale = self.one_plus_e
            * (self.omega1 * self.lever1 * max_norm
                + (self.speed2 + self.spin * self.radius) * max_norm
                + self.speed * max_norm)
            + max_norm * max_norm;
        IntervalBound {
            g: self.one_plus_e * speed - min_norm * min_norm,
            g_scale,
            r: self.reach * max_norm - min_abs_along_x,
            r_scale: (self.reach + self.distance) * max_norm,
        }
    }

    /// Whether `T ∈ [a, b]` provably has no feasible flight time by the relaxed bounds or the
    /// arm's exact side `swing`.
    #[inline(never)]
    fn exactly_excluded(&self, swing: &SwingBound, a: f64, b: f64) -> bool {
        let (corners, dx, dy) = self.d_box(a, b);
        if self.sector.is_some_and(|s| s.excludes(&corners)) {
            return true;
        }
        let max_norm = corners
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.norm_squared()))
            .sqrt();
        let min_norm = Vec2::new(clamp_to(0.0, dx), clamp_to(0.0, dy)).norm();
        if self.relaxed_bound(&corners, min_norm, max_norm).excluded() {
            return true;
        }
        // Away from D = 0 only: there the normal's direction is defined.
        min_norm > 0.0
            && self
                .swing_condition(swing, &corners, min_norm, max_norm)
                .is_none_or(|b| b.excluded())
    }

    /// The speed condition with the arm's exact side ([`super::swing_bound`]) over a box of
    /// `D` away from the origin (its least and greatest `|D|` given), per unit `|D|`:
    /// `(1 + e)(v_bn⁻ + gain − n̂ᵀV⁻) − c ≥ 0`, bounded above; `None` where no pose exists.
    fn swing_condition(
        &self,
        swing: &SwingBound,
        corners: &[Vec2; 4],
        min_norm: f64,
        max_norm: f64,
    ) -> Option<IntervalBound> {
        let arc = NormalArc::of_box(corners);
        let v_bn = swing.most_normal_speed(&arc, self.position)?;
        let along_v = arc.dot_span(self.velocity).lo;
        let gain = self.spin_gain_within(min_norm, swing.spin_lever());
        let g = self.one_plus_e * (v_bn + gain - along_v) - min_norm;
        let g_scale = self.one_plus_e
            * (self.omega1 * self.lever1 + self.speed2 + self.spin * self.radius + self.speed)
            + max_norm;
        Some(IntervalBound {
            g,
            g_scale,
            r: 0.0,
            r_scale: 0.0,
        })
    }

    /// The most the object's spin can lower the required normal batting velocity for a speed
    /// change `c` (m/s): with the contact's lever `ℓ = |r_o × n̂| ≤ r`, eq. (9) needs
    /// `v_bn⁻ ≥ n̂ᵀV⁻ − |ω|ℓ + c(1 + m_oℓ²/σ_o)/(1 + e)` (the object's term of `n̂ᵀWn̂` is
    /// `1/m_o + ℓ²/σ_o`), so the spin gains at most `max over ℓ ∈ [0, r]` of
    /// `|ω|ℓ − kℓ²`, `k = c m_o/(σ_o(1 + e))`. Decreasing in `c`; `|ω| r` at `c = 0`.
    fn spin_gain(&self, c: f64) -> f64 {
        self.spin_gain_within(c, self.radius)
    }

    /// [`TaskSpeedBound::spin_gain`] with the lever at most `lever` (m) instead of `r`.
    fn spin_gain_within(&self, c: f64, lever: f64) -> f64 {
        let k = c * self.rotational;
        if k.is_nan() || k <= 0.0 {
            return self.spin * lever;
        }
        let best = self.spin / (2.0 * k);
        if best <= lever {
            self.spin * self.spin / (4.0 * k)
        } else {
            self.spin * lever - k * lever * lever
        }
    }

    /// Whether the flight time `t` meets both conditions (`G ≥ 0` and `R ≥ 0` at a point), and
    /// with the arm's exact side, that too (the bound of the one-point interval excludes
    /// nothing): then no interval holding `t` can be excluded.
    fn met_at(&self, t: f64) -> bool {
        let d = Vec2::new(self.q.x / t, self.q.y / t + 0.5 * self.gravity * t) - self.velocity;
        if let Some(s) = &self.sector {
            if cross(s.from, d) < 0.0 || cross(d, s.to) < 0.0 || d.dot(&s.mid) <= 0.0 {
                return false;
            }
        }
        let norm = d.norm();
        let joint1 = self.omega1
            * (cross(self.position, d).abs() + self.radius * norm).min(self.lever1 * norm);
        let g = self.one_plus_e
            * (joint1 + (self.speed2 + self.spin_gain(norm)) * norm - d.dot(&self.velocity))
            - norm * norm;
        let r = self.reach * norm - d.dot(&self.position).abs();
        g >= 0.0 && r >= 0.0
    }

    /// Whether some flight time may meet both conditions: false only when every interval of
    /// [`TaskSpeedBound::flight_time_range`] is excluded within [`MAX_INTERVALS`]. The flight
    /// times where (19) fails are excluded exactly first ([`ReachFactors`]); the rest are
    /// searched.
    fn possible(&self) -> bool {
        let (lo, hi) = self.flight_time_range();
        if !(lo.is_finite() && hi.is_finite()) {
            return true;
        }
        if lo >= hi {
            return false; // no flight time gives a speed change small enough
        }
        // Most hit times in reach that the condition cannot exclude show a witness on a coarse
        // grid of flight times: look there first, so that giving up is cheap; first at the
        // points where the built-in throws show one, then, past the flight times where (19)
        // provably fails (no witness there), at the others.
        let factor = (hi / lo).powf(1.0 / WITNESS_GRID as f64);
        let first = lo * factor.sqrt();
        let mut t = first;
        for k in 0..WITNESS_GRID {
            if WITNESS_FIRST.contains(&k) && self.met_at(t) {
                return true;
            }
            t *= factor;
        }
        let mut regions = [(0.0, 0.0); MAX_REGIONS];
        let n = self.open_regions(lo, hi, &mut regions);
        let regions = &regions[..n];
        let (mut t, mut r) = (first, 0);
        for k in 0..WITNESS_GRID {
            while r < n && regions[r].1 < t {
                r += 1;
            }
            if r == n {
                break;
            }
            if !WITNESS_FIRST.contains(&k) && t >= regions[r].0 && self.met_at(t) {
                return true;
            }
            t *= factor;
        }
        let mut examined = 0;
        regions.iter().any(|&(a, b)| {
            search(
                a,
                b,
                false,
                &mut examined,
                |a, b| self.bound(a, b).excluded(),
                |t| self.met_at(t),
            )
        })
    }

    /// The intervals of `[lo, hi]` left once the flight times where (19) provably fails are
    /// taken out ([`ReachFactors`]: between consecutive sign changes of its factors, less a
    /// [`SIGN_CHANGE_MARGIN`] at each), in order, into `out`; their count.
    fn open_regions(&self, lo: f64, hi: f64, out: &mut [(f64, f64); MAX_REGIONS]) -> usize {
        let factors = ReachFactors::new(self);
        let Some(reach) = &factors else {
            out[0] = (lo, hi);
            return 1;
        };
        let mut cuts = [0.0; 4];
        let n = reach.sign_changes(lo, hi, &mut cuts);
        let (mut count, mut start) = (0, lo);
        for i in 0..=n {
            let from = if i == 0 {
                lo
            } else {
                cuts[i - 1] * (1.0 + SIGN_CHANGE_MARGIN)
            };
            let to = if i == n {
                hi
            } else {
                cuts[i] * (1.0 - SIGN_CHANGE_MARGIN)
            };
            if from < to && reach.excludes(from, to) {
                if start < from {
                    out[count] = (start, from);
                    count += 1;
                }
                start = to;
            }
        }
        if start < hi {
            out[count] = (start, hi);
            count += 1;
        }
        count
    }

    /// As [`TaskSpeedBound::possible`] with the arm's exact side `swing` too. Its witnesses
    /// are rare and many hit times are excluded over the whole range at once: the range is
    /// bounded first, then split (no witness grid).
    fn possible_exactly(&self, swing: &SwingBound) -> bool {
        let (lo, hi) = self.flight_time_range();
        if !(lo.is_finite() && hi.is_finite()) {
            return true;
        }
        if lo >= hi || self.exactly_excluded(swing, lo, hi) {
            return false;
        }
        search(
            lo,
            hi,
            true,
            &mut 0,
            |a, b| self.exactly_excluded(swing, a, b),
            |t| !self.exactly_excluded(swing, t, t),
        )
    }
}

/// The branch and bound over flight times `[lo, hi]`: false when every interval is
/// `excluded` within [`MAX_INTERVALS`] (counted in `examined`, which may hold earlier
/// searches' intervals), true where a flight time is `met` (or past the cap).
/// `root_bounded`: `[lo, hi]` itself was already found not excluded.
#[inline(always)]
fn search(
    lo: f64,
    hi: f64,
    root_bounded: bool,
    examined: &mut usize,
    excluded: impl Fn(f64, f64) -> bool,
    met: impl Fn(f64) -> bool,
) -> bool {
    let mut stack = [(0.0, 0.0, 0usize); MAX_DEPTH + 1];
    stack[0] = (lo, hi, 0);
    let mut len = 1;
    let mut first = true;
    while len > 0 {
        len -= 1;
        let (a, b, depth) = stack[len];
        *examined += 1;
        if *examined > MAX_INTERVALS {
            return true;
        }
        if !(root_bounded && std::mem::take(&mut first)) && excluded(a, b) {
            continue;
        }
        // Split at the geometric mean: V⁺ varies like 1/T near the short flights.
        let mid = (a * b).sqrt();
        if depth >= MAX_DEPTH || met(mid) {
            return true; // a flight time meets both conditions: nothing to prove
        }
        stack[len] = (mid, b, depth + 1);
        stack[len + 1] = (a, mid, depth + 1);
        len += 2;
    }
    false
}

/// `(min, max)` of two numbers.
fn ordered(a: f64, b: f64) -> (f64, f64) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// The point of `[lo, hi]` nearest to `x`.
fn clamp_to(x: f64, (lo, hi): (f64, f64)) -> f64 {
    x.max(lo).min(hi)
}

impl HitTime<'_> {
    /// Whether a feasible batting state may exist at this hit time (module docs): `false`
    /// proves that none does, at any contact, branch and task root. Always `true` where the
    /// condition does not apply (drag flights, the frictional impact with μ > 0, the paper's
    /// arm mobility, whose `n̂ᵀWn̂` is not bounded below by `1/m_o`, no gravity or `q_x = 0`).
    pub(crate) fn task_speed_possible(&self) -> bool {
        self.task_bound(None).is_none_or(|b| b.possible())
    }

    /// As [`HitTime::task_speed_possible`] with the arm's exact side
    /// ([`super::swing_bound`]: the bat's exact distance, the joints' swing directions and
    /// displacements): proves more hit times infeasible, at several times the cost, so the
    /// planner asks it only before a refinement (which costs far more).
    pub(crate) fn task_swing_possible(&self) -> bool {
        let Some(bound) = self.task_bound(None) else {
            return true;
        };
        if self.time_available <= 0.0 {
            return bound.possible();
        }
        let problem = self.problem;
        let swing = SwingBound::new(
            &problem.arm,
            self.start,
            self.time_available,
            bound.radius,
            inner_radius(&problem.object.shape),
        );
        bound.possible_exactly(&swing)
    }

    /// As [`HitTime::task_speed_possible`] for the contacts of patch `patch` with parameters
    /// in `[a, b]` only (their normals span an arc: an ellipse's and a vertex's normals turn
    /// monotonically, by less than π over a parameter interval shorter than π; an edge's is
    /// fixed). `false` proves that no contact there has a feasible state.
    pub(crate) fn task_speed_possible_on(&self, patch: usize, a: f64, b: f64) -> bool {
        let Some(p) = self.problem.object.shape.as_shape().patches().get(patch) else {
            return true;
        };
        if !(b >= a && b - a < MAX_SECTOR_PARAMETER) {
            return true;
        }
        let (from, to) = (self.world(p.eval(a)).1, self.world(p.eval(b)).1);
        let mid = from + to;
        let sector = match p {
            Patch::Edge { .. } => Sector {
                from,
                to: from,
                mid: from,
            },
            _ if mid.norm() > 1e-3 => Sector { from, to, mid },
            _ => return true,
        };
        self.task_bound(Some(sector)).is_none_or(|b| b.possible())
    }

    /// The condition's inputs at this hit time, `None` where it does not apply.
    fn task_bound(&self, sector: Option<Sector>) -> Option<TaskSpeedBound> {
        let problem = self.problem;
        let s = &problem.settings;
        let rigid = match s.impact_model {
            ImpactModel::Rigid => true,
            ImpactModel::Frictional => s.friction == 0.0,
            ImpactModel::Paper | ImpactModel::FreeBat => false,
        };
        let q = problem.target - self.object.position;
        if !rigid || s.flight != FlightModel::Ballistic || problem.gravity <= 0.0 || q.x == 0.0 {
            return None;
        }
        let arm = &problem.arm;
        let radius = problem.object.shape.as_shape().bounding_radius();
        let reach = arm.l1 + radius;
        Some(TaskSpeedBound {
            position: self.object.position,
            velocity: self.object.velocity,
            distance: self.object.position.norm(),
            speed: self.object.velocity.norm(),
            q,
            gravity: problem.gravity,
            one_plus_e: 1.0 + problem.restitution,
            omega1: arm.velocity_limits[0],
            lever1: arm.l1 + arm.l2 + arm.lb,
            speed2: arm.velocity_limits[1] * (arm.l2 + arm.lb),
            spin: self.object.angular_velocity.abs(),
            rotational: problem.object.mass
                / (problem.object.inertia * (1.0 + problem.restitution)),
            radius,
            reach,
            sector,
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::planner::HitTime;
    use crate::scenario::{Scenario, BUILTINS};

    /// Brute-force contact parameters per patch for the checks below: far denser than the
    /// planner's 96 samples, so a feasible range the bound wrongly excluded would show.
    const DENSE: usize = 600;

    /// Every built-in throw with its target moved, to no feasible state (the `worst-*` cases of
    /// `batting bench`) and to targets that some hit times can just reach.
    fn throws() -> Vec<Scenario> {
        let mut out = Vec::new();
        for b in BUILTINS.iter() {
            for target in [[2.0, 5.0], [2.0, 3.0], [1.0, 2.5], [-1.0, 3.0], [2.5, 0.5]] {
                let mut s = Scenario::builtin(b.name).expect("built-in scenario");
                s.problem.target = crate::math::Vec2::new(target[0], target[1]);
                out.push(s);
            }
        }
        out
    }

    /// Whether any contact parameter in `[a, b]` of patch `pi` (`n` of them) has a feasible
    /// state, by evaluating every IK branch and task root without the prefilter.
    fn any_feasible(ctx: &HitTime, pi: usize, a: f64, b: f64, n: usize) -> bool {
        (0..=n).any(|k| {
            let s = a + (b - a) * k as f64 / n as f64;
            let (_, candidates) = ctx.evaluate_with(pi, s, false);
            candidates.iter().any(|c| c.optimum.is_some())
        })
    }

    /// Counts the in-reach hit times of `scenarios` that `possible` keeps and excludes, and
    /// asserts by a dense scan of every patch that no excluded one has a feasible state.
    fn check_exclusions(
        scenarios: Vec<Scenario>,
        possible: impl Fn(&HitTime) -> bool,
    ) -> (usize, usize) {
        let (mut excluded, mut kept) = (0, 0);
        for sc in scenarios {
            let problem = &sc.problem;
            for h in problem.hit_times(sc.throw_time) {
                let ctx = HitTime::new(problem, &sc.throw, sc.throw_time, h);
                if !ctx.in_reach() {
                    continue;
                }
                if possible(&ctx) {
                    kept += 1;
                    continue;
                }
                excluded += 1;
                for (pi, patch) in problem.object.shape.as_shape().patches().iter().enumerate() {
                    let (lo, hi, _) = patch.parameter_range();
                    assert!(
                        !any_feasible(&ctx, pi, lo, hi, DENSE),
                        "{}: hit time {h} excluded, yet patch {pi} has a feasible state",
                        sc.name
                    );
                }
            }
        }
        (excluded, kept)
    }

    #[test]
    fn a_hit_time_excluded_by_the_bound_has_no_feasible_state_by_brute_force() {
        let (excluded, kept) = check_exclusions(throws(), |ctx| ctx.task_speed_possible());
        assert!(
            excluded > 20 && kept > 20,
            "excluded {excluded}, kept {kept}"
        );
    }

    /// As [`throws`], with the built-in targets themselves and targets near them too, where
    /// many hit times have feasible states: the exact side must keep every one of them.
    fn throws_with_feasible_targets() -> Vec<Scenario> {
        let mut out = throws();
        for b in BUILTINS.iter() {
            let base = Scenario::builtin(b.name).expect("built-in scenario");
            for offset in [[0.0, 0.0], [0.3, 0.0], [0.0, 0.3], [-0.3, -0.2]] {
                let mut s = base.clone();
                s.problem.target =
                    base.problem.target + crate::math::Vec2::new(offset[0], offset[1]);
                out.push(s);
            }
        }
        out
    }

    #[test]
    fn a_hit_time_excluded_by_the_exact_side_has_no_feasible_state_by_brute_force() {
        // The exact side only adds exclusions to the relaxed condition's.
        let (excluded, kept) = check_exclusions(throws_with_feasible_targets(), |ctx| {
            ctx.task_swing_possible()
        });
        assert!(
            excluded > 100 && kept > 20,
            "excluded {excluded}, kept {kept}"
        );
    }

    #[test]
    fn a_parameter_interval_excluded_by_the_bound_has_no_feasible_state_by_brute_force() {
        let (mut excluded, mut kept) = (0, 0);
        for sc in throws() {
            let problem = &sc.problem;
            for h in problem.hit_times(sc.throw_time).into_iter().step_by(3) {
                let ctx = HitTime::new(problem, &sc.throw, sc.throw_time, h);
                if !ctx.in_reach() {
                    continue;
                }
                for (pi, patch) in problem.object.shape.as_shape().patches().iter().enumerate() {
                    let (lo, hi, _) = patch.parameter_range();
                    let width = 2.0 * ctx.sample_step(pi);
                    let mut a = lo;
                    while a < hi {
                        let b = (a + width).min(hi);
                        if ctx.task_speed_possible_on(pi, a, b) {
                            kept += 1;
                        } else {
                            excluded += 1;
                            assert!(
                                !any_feasible(&ctx, pi, a, b, 40),
                                "hit time {h}, patch {pi}: [{a}, {b}] excluded, yet feasible"
                            );
                        }
                        a += 0.5 * width;
                    }
                }
            }
        }
        assert!(
            excluded > 100 && kept > 100,
            "excluded {excluded}, kept {kept}"
        );
    }

    /// The flight times that (19)'s exact factors take out ([`super::ReachFactors`]) all fail
    /// (19) at a dense scan of points, `|Dᵀo_o| > (l₁ + r)|D|` evaluated directly; and they
    /// are most of the flight times where it fails (the exclusion is exact up to its margins).
    #[test]
    fn flight_times_taken_out_by_the_reach_factors_fail_reachability_pointwise() {
        const POINTS: usize = 3000;
        let (mut out, mut failing, mut kept_failing) = (0usize, 0usize, 0usize);
        for sc in throws_with_feasible_targets() {
            let problem = &sc.problem;
            for h in problem.hit_times(sc.throw_time) {
                let ctx = HitTime::new(problem, &sc.throw, sc.throw_time, h);
                let Some(bound) = ctx.task_bound(None).filter(|_| ctx.in_reach()) else {
                    continue;
                };
                let (lo, hi) = bound.flight_time_range();
                if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
                    continue;
                }
                let mut regions = [(0.0, 0.0); super::MAX_REGIONS];
                let n = bound.open_regions(lo, hi, &mut regions);
                for k in 0..=POINTS {
                    let t = (lo * (hi / lo).powf(k as f64 / POINTS as f64)).clamp(lo, hi);
                    let d = bound.q / t + crate::math::Vec2::new(0.0, 0.5 * bound.gravity * t)
                        - bound.velocity;
                    let margin = bound.reach * d.norm() - d.dot(&bound.position).abs();
                    let inside = regions[..n].iter().any(|&(a, b)| t >= a && t <= b);
                    if !inside {
                        out += 1;
                        assert!(
                            margin < 0.0,
                            "{}: hit time {h}, flight time {t} taken out, yet (19) holds \
                             (margin {margin})",
                            sc.name
                        );
                    }
                    if margin < -1e-6 * bound.reach * d.norm() {
                        failing += 1;
                        kept_failing += usize::from(inside);
                    }
                }
            }
        }
        assert!(out > 100_000, "only {out} flight times taken out");
        assert!(
            kept_failing * 100 < failing,
            "{kept_failing} of {failing} clearly failing flight times kept"
        );
    }

    #[test]
    fn the_chosen_hit_time_of_every_built_in_plan_is_kept() {
        for b in BUILTINS.iter() {
            let sc = Scenario::builtin(b.name).expect("built-in scenario");
            let crate::planner::PlanOutcome::Planned(plan) = sc.plan() else {
                panic!("{} has a plan", b.name);
            };
            let ctx = HitTime::new(&sc.problem, &sc.throw, sc.throw_time, plan.hit_time);
            assert!(ctx.task_speed_possible(), "{}", b.name);
            let s = plan.contact_parameter;
            assert!(ctx.task_speed_possible_on(plan.contact_patch, s - 1e-3, s + 1e-3));
        }
    }
}
