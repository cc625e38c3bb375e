//! The task condition with Coulomb friction at the impact (issue 8 item 1): planner
//! `impact_model = "frictional"`, `friction = μ`.
//!
//! With friction the impulse depends on the whole relative contact velocity
//! `u = v_o⁻ − v_b⁻` (Stronge's trace, [`crate::friction::frictional_impulse`]), and
//! `v_b⁻ = J θ̇`, so at a pose the target condition is one equation in `(θ̇₁, θ̇₂)`, piecewise
//! smooth across the impulse phases (slide; slide then stick; slide then reversal; each split
//! by the end of compression).
//!
//! **How the roots are found, and why none is missed.** The trace is positively homogeneous
//! of degree one in `u`: every segment length (`−v_t/a_t`, `−v_n/a_n`, the restitution
//! quadratic whose target work scales with `|u|²`) scales with `|u|`, and every phase decision
//! (stick or reverse: `|W_tn/W_tt| ≤ μ`; `v_t = 0` relative to `|u|`) does not depend on it.
//! So along each direction `û(ψ) = −cos ψ n̂ + sin ψ t̂` of an approaching contact
//! (`ψ ∈ (−π/2, π/2)`), `u = ρ û` gives `I = ρ I₁(ψ)` and the outgoing velocity moves on the
//! ray `V⁺ = V⁻ + ρ I₁/m_o` (the spin on `ω⁺ = ω⁻ + ρ (r_o × I₁)/σ_o`): the frictionless
//! task condition with the normal replaced by the direction of `I₁(ψ)`. For the ballistic
//! flight that is the quadratic of eq. (13), solved in closed form (at most two roots per ψ);
//! for drag it is the ray's intersection with the hit time's curve of launch velocities
//! through the target ([`crate::reach`]; [`crate::aero_task::SpeedChangeFlight::roots`]
//! where no curve serves, e.g. under Magnus lift). Every root `(θ̇₁, θ̇₂)` has
//! some direction ψ and so lies on these rays: the root set is traced as curves
//! `θ̇(ψ) = J⁻¹(v_o⁻ − ρ(ψ) û(ψ))`, one per root index, with no bracketing in `θ̇` at all. Only
//! the ends of the feasible arcs are located numerically (bisection in ψ between samples of
//! opposite feasibility).
//!
//! **Why no feasible arc is missed (ballistic flight).** Runs of feasible samples give arcs
//! whose ends are bisected; everything else is searched by a branch-and-bound over ψ that
//! *proves* it infeasible ([`enclosure`]). The impulse per unit `|u|` has a closed form on
//! each phase piece (slide throughout; slip stopping in compression; slip stopping in
//! restitution; each side of ψ = 0), whose ends are at `ψ = 0, ±atan k₁, ±atan k₂` with
//! `k₁, k₂` from `W`, μ and e alone; so ψ is first cut there. On an interval of one piece,
//! interval arithmetic (outward-rounded) encloses `I₁(ψ)`, the task quadratic's roots in `ρ`
//! (per label: the ascending order of the real roots), kept to `0 < ρ ≤ ρ_max` and to a
//! forward flight, and so `θ̇(ψ) = J⁻¹(v_o⁻ − ρ û)` in a box; where the chain is smooth on
//! the whole interval the box is met with the mean-value form `θ̇(m) + θ̇′(Ψ)(Ψ − m)` (the
//! derivative by forward differentiation in interval arithmetic), which is what makes the
//! boxes tight near a boundary. A label is dropped from the interval when its box is empty
//! or some swing constraint ([`crate::motion::SwingProblem`]'s slacks, in interval
//! arithmetic) is negative on the whole box; otherwise the middle is evaluated, and a
//! feasible middle starts a new arc (its ends bisected, the rest of the interval searched
//! on); otherwise the interval is halved. **Guarantee:** every feasible ψ, for every root,
//! lies in a found arc or in an unproven leaf of width ≤ [`BRANCH_TOLERANCE`] (reported in
//! [`FrictionalSolution::search`]), up to the rounding of the pose's `f64` constants and of
//! libm's `sin`/`cos` (widened by a few ulps), and the trace's stick tolerance within 1e-12 of
//! ψ = 0; at most [`BRANCH_CAP`] enclosures per pose, intervals left at the cap reported
//! unproven. Leaves stay unproven only where the curve touches the feasible set's boundary:
//! at the ends of found arcs, and at tangencies (where the margin's maximum is within the
//! enclosure's width of zero). Found arcs may over-claim: a bisected end can jump an
//! infeasible gap inside a step, and an arc's θ̇₁ interval is the hull of its sampled and
//! end points. The unit tests check the closed-form impulse against the trace, the boxes
//! against points, and the coverage against dense scans (a random sweep where the older
//! margin-peak heuristic misses arcs).
//!
//! **Drag flights** have no closed-form roots to enclose: there arcs narrower than a ψ step
//! are searched by a heuristic, not a proof. At every infeasible sample whose margin is a
//! local maximum of the sampled margins (neighbours infeasible), and whose margin plus three
//! times the sampled rise towards it (at least 5 % of its size) reaches zero, each half-step
//! beside it is sub-sampled 16 times and the best sub-sample refined by golden section; a
//! feasible peak is an arc, its ends bisected towards the nearest infeasible samples. It can
//! miss an arc whose margin rises more than that bound inside the step, an arc between two
//! samples neither of which is a sampled local maximum, and an arc narrower than 1/16 of a
//! half step whose peak the golden section does not bracket.
//!
//! ψ is sampled over the directions the arm can produce at all: the angular span of the
//! parallelogram `v_o⁻ − J [−ω₁, ω₁] × [−ω₂, ω₂]` seen from `u = 0`.
//!
//! At μ = 0 the impulse is `(1 + e)` times the compression impulse along n̂ whatever `u_t`,
//! so the root set is the rigid model's velocity line (eq. (9)) and the planner uses the rigid
//! model's exact roots and feasible set instead of this tracing (`planner`,
//! `candidates_at_pose`): the μ = 0 frictional plan is the rigid plan.

use crate::aero_task::{FlightModel, SpeedChangeFlight};
use crate::arm::{ArmParams, EnergyModel};
use crate::flight::Aerodynamics;
use crate::friction::{frictional_impulse, FinalContact};
use crate::math::{bisect, cross, golden_section_min, perp, Vec2};
use crate::motion::{ArmStart, Interval, SwingProblem, VelocityLine};
use crate::reach::ReachCache;
use crate::task::{task_root_set, TaskRoot};
use nalgebra::{Matrix2, Vector2};

mod enclosure;
use enclosure::{Bounder, Enclosure};

/// Directions ψ sampled over their span: the curves are smooth between phase changes, and
/// feasibility ends and energy minima are then refined inside the steps.
pub const DIRECTION_SAMPLES: usize = 96;
/// Width in ψ (rad) to which feasibility ends and energy minima are refined: moves `θ̇` by
/// about 1e-11 rad/s.
pub const DIRECTION_TOLERANCE: f64 = 1e-12;
/// Keeps ψ this far (rad) from ±π/2, where the contact stops approaching.
const DIRECTION_EDGE: f64 = 1e-9;

/// A narrow arc's margin is searched where the middle sample's margin plus this many times
/// the sampled rise towards it reaches zero: the rise over half a step bounds the rise inside
/// the bracket when the slope varies by less than a factor of this size across it.
const NARROW_ARC_SAFETY: f64 = 3.0;
/// Least rise assumed, relative to the margin itself (a flat sampled margin can still peak).
const NARROW_ARC_FLOOR: f64 = 0.05;
/// Width in ψ (rad) to which a margin maximum is located: far below any arc's width worth a
/// plan, ~45 golden-section steps from one ψ step.
const NARROW_ARC_TOLERANCE: f64 = 1e-10;

/// Width in ψ (rad) below which the branch-and-bound stops halving an interval it could not
/// prove infeasible: an arc narrower than this moves `θ̇` by ~2e-5 rad/s (|dθ̇/dψ| ~ 20 rad/s
/// per rad), far below the arm's tracking; each factor 100 finer costs ~7 halvings wherever
/// the proof fails (arc ends, tangencies): 1e-8 costs ~20 % more instructions per plan.
pub const BRANCH_TOLERANCE: f64 = 1e-6;
/// The most enclosures per pose: ~40 levels of halving around each of a few dozen arc ends;
/// never reached in the tests; intervals left at the cap are reported unproven.
pub const BRANCH_CAP: usize = 20_000;

/// Sub-samples of each half-step searched for a margin peak: the margin is a minimum of
/// constraints, with kinks and (where the swing's switching structure changes) jumps, so it
/// need not be unimodal over a whole step.
const NARROW_ARC_SUBSTEPS: usize = 16;

/// A feasible arc.
#[derive(Debug, Clone, Copy)]
struct NarrowArc {
    /// Its θ̇₁ range (rad/s).
    interval: Interval,
    /// Its ψ range (rad).
    psi: [f64; 2],
    /// Its least-energy point.
    optimum: CurvePoint,
}

/// The impulse along one direction `û(ψ)` of the relative contact velocity, per unit `|u|`.
#[derive(Debug, Clone, Copy)]
struct ImpulseDirection {
    /// The direction ψ (rad).
    psi: f64,
    /// `û(ψ)` (unit).
    u_hat: Vec2,
    /// The impulse per unit `|u|` (kg).
    impulse: Vec2,
    /// `|I₁|/m_o`: the object's speed change per unit `|u|` (dimensionless).
    speed: f64,
    /// The direction of the object's velocity change (unit).
    d_hat: Vec2,
    /// How the contact ends.
    contact_end: FinalContact,
}

/// ψ of sample `j` (rad): the first point's (all points of a sample share it).
fn samples_psi(samples: &[Vec<CurvePoint>], j: usize) -> f64 {
    samples[j].first().map_or(f64::NAN, |p| p.psi)
}

/// Everything fixed at one pose for the frictional task condition.
#[derive(Debug, Clone, Copy)]
pub struct FrictionalPose<'a> {
    /// The arm.
    pub arm: &'a ArmParams,
    /// The pose (rad).
    pub theta: [f64; 2],
    /// `W = W_object + J M⁻¹ Jᵀ` (1/kg).
    pub mobility: Matrix2<f64>,
    /// Contact Jacobian `J` (m).
    pub jacobian: Matrix2<f64>,
    /// Object contact-point velocity `v_o⁻` (m/s).
    pub object_point_velocity: Vec2,
    /// Contact normal (unit, bat into object).
    pub normal: Vec2,
    /// Contact point relative to the object's centre of mass (m).
    pub r_o: Vec2,
    /// Object mass (kg) and inertia (kg·m²).
    pub mass_inertia: (f64, f64),
    /// Object velocity and spin before the impact (m/s, rad/s).
    pub before: (Vec2, f64),
    /// Energetic restitution and Coulomb friction.
    pub restitution_friction: (f64, f64),
    /// Target relative to the centre of mass (m).
    pub q: Vec2,
    /// Gravity along −y (m/s²).
    pub gravity: f64,
    /// The post-impact flight and the object's coefficients.
    pub flight: (FlightModel, Aerodynamics),
    /// `τ_max − τ_p` (s).
    pub time_available: f64,
    /// The arm's commanded state the swing takes over from.
    pub start: ArmStart,
    /// Energy model minimised.
    pub energy_model: EnergyModel,
    /// The hit time's curve of launch velocities through the target under drag
    /// ([`crate::reach`]); `None` searches each direction's roots on its own.
    pub reach: Option<&'a ReachCache>,
}

/// One point of a root curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Direction of `u` (rad).
    pub psi: f64,
    /// Root index at this direction (ascending speed).
    pub root: usize,
    /// Joint velocities (rad/s).
    pub theta_dot: [f64; 2],
    /// The task root: speed along the impulse direction, post-impact velocity, flight time.
    pub task: TaskRoot,
    /// How the contact ends.
    pub contact_end: FinalContact,
    /// Arm energy (J).
    pub energy: f64,
    /// Whether the swing constraints hold.
    pub feasible: bool,
    /// The least swing-constraint slack ([`SwingProblem::slacks`], mixed units: rad/s, rad²/s,
    /// s; only its sign and variation in ψ are used): `≥ 0` where the constraints hold.
    pub margin: f64,
}

/// The ψ range of one feasible arc, or of one leaf the branch-and-bound left unproven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcSpan {
    /// Root label ([`CurvePoint::root`]).
    pub root: usize,
    /// `[ψ_lo, ψ_hi]` (rad).
    pub psi: [f64; 2],
}

/// What the arc search proved (module doc, "Why no feasible arc is missed").
#[derive(Debug, Clone, PartialEq)]
pub struct ArcSearch {
    /// Whether the branch-and-bound ran (the ballistic flight): then every feasible ψ lies in
    /// a found arc or in an `unproven` leaf.
    pub guaranteed: bool,
    /// Leaves of width ≤ [`BRANCH_TOLERANCE`] (or left at [`BRANCH_CAP`]) where neither
    /// infeasibility was proven nor a feasible point found.
    pub unproven: Vec<ArcSpan>,
    /// Enclosures evaluated.
    pub boxes: usize,
}

/// The complement in `span` of the ψ ranges `found` (ascending): the gaps the branch-and-bound
/// searches.
fn gaps(span: (f64, f64), found: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut start = span.0;
    let mut sorted = found.to_vec();
    sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
    for [a, b] in sorted {
        if a > start {
            out.push([start, a]);
        }
        start = start.max(b);
    }
    if span.1 > start {
        out.push([start, span.1]);
    }
    out
}

/// The root labels (0, 1) set in a bit mask.
fn labels(mask: u8) -> impl Iterator<Item = usize> {
    (0..2).filter(move |r| mask & (1 << r) != 0)
}

/// The branch-and-bound's first intervals: the elementary intervals of `span` between all
/// arc ends of `found` (per label) and the bounder's phase-piece boundaries, each with the
/// labels (bit mask) it is a gap of.
fn elementary_gaps(
    bounder: &Bounder,
    found: &[Vec<[f64; 2]>; 2],
    span: (f64, f64),
) -> Vec<([f64; 2], u8)> {
    let label_gaps = found.each_ref().map(|f| gaps(span, f));
    let mut cuts: Vec<f64> = vec![span.0, span.1];
    cuts.extend(label_gaps.iter().flatten().flatten());
    cuts.extend(bounder.boundaries(span.0, span.1));
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut stack = Vec::new();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mid = 0.5 * (a + b);
        let mask = (0..2)
            .filter(|&r| label_gaps[r].iter().any(|g| g[0] <= mid && mid <= g[1]))
            .fold(0u8, |m, r| m | (1 << r));
        if mask != 0 && b > a {
            stack.push(([a, b], mask));
        }
    }
    stack
}

/// The labels of `mask` left on `[a, b]` once those whose enclosure is empty or proves a
/// swing constraint violated on the whole box are dropped.
fn excluded_by_enclosure(bounder: &Bounder, [a, b]: [f64; 2], mut mask: u8) -> u8 {
    let boxes = bounder.refine(a, b, bounder.enclose(a, b));
    for root in labels(mask) {
        let excluded = match boxes[root] {
            Enclosure::Absent => true,
            Enclosure::Joint(w) => bounder.swing_excluded(w),
        };
        if excluded {
            mask &= !(1 << root);
        }
    }
    mask
}

impl ArcSearch {
    /// Record `psi` as an unproven leaf of every label of `mask`.
    fn leave_unproven(&mut self, psi: [f64; 2], mask: u8) {
        for root in labels(mask) {
            self.unproven.push(ArcSpan { root, psi });
        }
    }
}

/// The frictional task condition at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionalSolution {
    /// Feasible θ̇₁ ranges (rad/s): the projections of the feasible arcs.
    pub intervals: Vec<Interval>,
    /// The minimum-energy feasible point.
    pub optimum: Option<CurvePoint>,
    /// Whether any root exists at this pose.
    pub has_roots: bool,
    /// Whether any root is within the joint-velocity limits.
    pub within_limits: bool,
    /// The feasible arcs' ψ ranges, ascending.
    pub arcs: Vec<ArcSpan>,
    /// What the search proved.
    pub search: ArcSearch,
}

/// The swing problem from `start` through one joint-velocity point (a flat velocity line
/// through it: the constraints depend on the point only).
pub fn point_swing(
    arm: &ArmParams,
    start: &ArmStart,
    theta: [f64; 2],
    theta_dot: [f64; 2],
    time: f64,
) -> SwingProblem {
    let line = VelocityLine {
        lambda1: theta_dot[1],
        lambda2: 0.0,
    };
    SwingProblem::from_start(arm, start, theta, line, time)
}

impl FrictionalPose<'_> {
    fn tangent(&self) -> Vec2 {
        perp(self.normal)
    }

    /// `û(ψ)`.
    fn direction(&self, psi: f64) -> Vec2 {
        -self.normal * psi.cos() + self.tangent() * psi.sin()
    }

    /// The range of ψ the arm can produce (module doc).
    fn direction_span(&self) -> (f64, f64) {
        let w = self.arm.velocity_limits;
        let lim = std::f64::consts::FRAC_PI_2 - DIRECTION_EDGE;
        let corners = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)].map(|(a, b)| {
            self.object_point_velocity - self.jacobian * Vector2::new(a * w[0], b * w[1])
        });
        let (n, t) = (self.normal, self.tangent());
        let angles: Vec<f64> = corners
            .iter()
            .filter(|u| n.dot(u) < 0.0)
            .map(|u| t.dot(u).atan2(-n.dot(u)))
            .collect();
        // A parallelogram that reaches the non-approaching side spans up to ±π/2 there.
        let crosses = corners.iter().any(|u| n.dot(u) >= 0.0);
        if angles.is_empty() {
            return (0.0, 0.0);
        }
        let mut lo = angles.iter().copied().fold(f64::INFINITY, f64::min);
        let mut hi = angles.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if crosses {
            let side = |sign: f64| {
                corners
                    .iter()
                    .any(|u| n.dot(u) >= 0.0 && t.dot(u) * sign > 0.0)
            };
            if side(-1.0) {
                lo = -lim;
            }
            if side(1.0) {
                hi = lim;
            }
            if !side(-1.0) && !side(1.0) {
                (lo, hi) = (-lim, lim);
            }
        }
        (lo.max(-lim), hi.min(lim))
    }

    /// The roots along direction ψ, ascending in speed.
    pub fn points(&self, psi: f64) -> Vec<CurvePoint> {
        let Some(dir) = self.impulse_direction(psi) else {
            return Vec::new();
        };
        let roots = self.direction_roots(&dir);
        let Some(j_inv) = self.jacobian.try_inverse() else {
            return Vec::new();
        };
        roots
            .into_iter()
            .map(|(k, task)| self.curve_point(&dir, &j_inv, k, task))
            .collect()
    }

    /// The impulse per unit `|u|` along `û(ψ)` and the velocity change it gives the object;
    /// `None` where the trace has no end or the change vanishes.
    fn impulse_direction(&self, psi: f64) -> Option<ImpulseDirection> {
        let (e, mu) = self.restitution_friction;
        let (m, _) = self.mass_inertia;
        let u_hat = self.direction(psi);
        let f = frictional_impulse(&self.mobility, self.normal, u_hat, e, mu)?;
        let d = f.impulse / m; // velocity change per unit |u|
        let speed = d.norm();
        if speed.is_nan() || speed <= 0.0 {
            return None;
        }
        Some(ImpulseDirection {
            psi,
            u_hat,
            impulse: f.impulse,
            speed,
            d_hat: d / speed,
            contact_end: f.final_contact,
        })
    }

    /// The task roots along `dir`'s velocity-change ray, with their labels: ballistic roots
    /// keep their label in the ascending order of all real roots (valid or not), as the
    /// enclosures ([`enclosure`]) label them; drag roots are numbered as found.
    fn direction_roots(&self, dir: &ImpulseDirection) -> Vec<(usize, TaskRoot)> {
        let (v0, w0) = self.before;
        match self.flight.0 {
            FlightModel::Ballistic => task_root_set(v0, dir.d_hat, self.q, self.gravity)
                .as_slice()
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, r)| r.is_valid())
                .collect(),
            model => {
                let (_, sigma) = self.mass_inertia;
                let w = self.arm.velocity_limits;
                let j = self.jacobian;
                let rho_max = self.object_point_velocity.norm()
                    + j.column(0).norm() * w[0]
                    + j.column(1).norm() * w[1];
                let flight = SpeedChangeFlight {
                    aero: model.aerodynamics(&self.flight.1),
                    gravity: self.gravity,
                    q: self.q,
                    velocity_before: v0,
                    spin_before: w0,
                    normal: dir.d_hat,
                    spin_per_speed: cross(self.r_o, dir.impulse) / sigma / dir.speed,
                };
                match self.reach {
                    Some(cache) => cache.roots(&flight, rho_max * dir.speed),
                    None => flight.roots(rho_max * dir.speed),
                }
                .into_iter()
                .enumerate()
                .collect()
            }
        }
    }

    /// The curve point of root `k` (`task`) along `dir`: `θ̇ = J⁻¹(v_o⁻ − ρ û)` with its
    /// energy, feasibility and margin.
    fn curve_point(
        &self,
        dir: &ImpulseDirection,
        j_inv: &Matrix2<f64>,
        k: usize,
        task: TaskRoot,
    ) -> CurvePoint {
        let rho = task.speed_change / dir.speed;
        let v_b = self.object_point_velocity - dir.u_hat * rho;
        let td = j_inv * v_b;
        let theta_dot = [td.x, td.y];
        let swing = point_swing(
            self.arm,
            &self.start,
            self.theta,
            theta_dot,
            self.time_available,
        );
        CurvePoint {
            psi: dir.psi,
            root: k,
            theta_dot,
            task,
            contact_end: dir.contact_end,
            energy: self
                .arm
                .energy(self.theta, theta_dot, self.gravity, self.energy_model),
            feasible: swing.is_feasible(theta_dot[0]),
            margin: swing
                .slacks(theta_dot[0])
                .into_iter()
                .fold(f64::INFINITY, f64::min),
        }
    }

    fn point(&self, psi: f64, root: usize) -> Option<CurvePoint> {
        self.points(psi).into_iter().find(|p| p.root == root)
    }

    /// Trace the root curves, find the feasible arcs and the minimum-energy feasible point.
    pub fn solve(&self) -> FrictionalSolution {
        self.solve_sampled(DIRECTION_SAMPLES)
    }

    /// [`Self::solve`] with `n` direction steps.
    fn solve_sampled(&self, n: usize) -> FrictionalSolution {
        self.solve_with(n, Bounder::new(self).as_ref())
    }

    /// [`Self::solve_sampled`] with the enclosures of `bounder` (the branch-and-bound of the
    /// module doc), or the narrow-arc heuristic where there are none (drag flights).
    fn solve_with(&self, n: usize, bounder: Option<&Bounder>) -> FrictionalSolution {
        let (lo, hi) = self.direction_span();
        let samples: Vec<Vec<CurvePoint>> = (0..=n)
            .map(|i| self.points(lo + (hi - lo) * i as f64 / n as f64))
            .collect();
        let mut has_roots = samples.iter().any(|s| !s.is_empty());
        let mut within_limits = samples.iter().flatten().any(|p| {
            p.theta_dot[0].abs() <= self.arm.velocity_limits[0]
                && p.theta_dot[1].abs() <= self.arm.velocity_limits[1]
        });
        let mut intervals = Vec::new();
        let mut arcs = Vec::new();
        let mut search = ArcSearch {
            guaranteed: bounder.is_some(),
            unproven: Vec::new(),
            boxes: 0,
        };
        let mut optimum: Option<CurvePoint> = None;
        let mut found: [Vec<NarrowArc>; 2] = [Vec::new(), Vec::new()];
        for (root, found) in found.iter_mut().enumerate() {
            let at = |i: usize| samples[i].iter().find(|p| p.root == root).copied();
            let mut i = 0;
            while i <= n {
                let Some(p) = at(i).filter(|p| p.feasible) else {
                    i += 1;
                    continue;
                };
                // A run of feasible samples [i, k], its ends refined towards the neighbours.
                let mut k = i;
                while k < n && at(k + 1).is_some_and(|p| p.feasible) {
                    k += 1;
                }
                let left = self.arc_end(p, i.checked_sub(1).and_then(at));
                let right = self.arc_end(at(k).unwrap_or(p), if k < n { at(k + 1) } else { None });
                let run: Vec<CurvePoint> = std::iter::once(left)
                    .chain((i..=k).filter_map(at))
                    .chain(std::iter::once(right))
                    .collect();
                found.push(self.arc_of(&run, root));
                i = k + 1;
            }
        }
        let narrow: Vec<NarrowArc> = match bounder {
            Some(b) => {
                let spans = found
                    .each_ref()
                    .map(|f| f.iter().map(|a| a.psi).collect::<Vec<_>>());
                self.gap_search(b, &spans, (lo, hi), &mut search)
            }
            None => (0..2)
                .flat_map(|root| self.narrow_arcs(&samples, root))
                .collect(),
        };
        for arc in found.into_iter().flatten().chain(narrow) {
            intervals.push(arc.interval);
            arcs.push(ArcSpan {
                root: arc.optimum.root,
                psi: arc.psi,
            });
            if optimum.is_none_or(|o| arc.optimum.energy < o.energy) {
                optimum = Some(arc.optimum);
            }
        }
        // An arc found between the samples has roots within the limits.
        has_roots |= optimum.is_some();
        within_limits |= optimum.is_some();
        intervals.sort_by(|a, b| a.lo.total_cmp(&b.lo));
        arcs.sort_by(|a, b| a.psi[0].total_cmp(&b.psi[0]));
        FrictionalSolution {
            intervals,
            optimum,
            has_roots,
            within_limits,
            arcs,
            search,
        }
    }

    /// The arc of a feasible run (ψ-ordered points, its refined ends first and last): its θ̇₁
    /// range, its ψ range and its least-energy point.
    fn arc_of(&self, run: &[CurvePoint], root: usize) -> NarrowArc {
        let lo1 = run
            .iter()
            .map(|p| p.theta_dot[0])
            .fold(f64::INFINITY, f64::min);
        let hi1 = run
            .iter()
            .map(|p| p.theta_dot[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let psi_lo = run.iter().map(|p| p.psi).fold(f64::INFINITY, f64::min);
        let psi_hi = run.iter().map(|p| p.psi).fold(f64::NEG_INFINITY, f64::max);
        NarrowArc {
            interval: Interval { lo: lo1, hi: hi1 },
            psi: [psi_lo, psi_hi],
            optimum: self.arc_minimum(run, root).unwrap_or(run[0]),
        }
    }

    /// The branch-and-bound over `span` less each root label's `found` arcs (ψ ranges; module
    /// doc), both labels at once: each interval, split at the phase pieces, drops a label
    /// where its enclosure proves it holds no feasible point, else the label's middle point is
    /// evaluated (a feasible one starts a new arc, its ends bisected towards the interval's),
    /// else the interval is halved, down to [`BRANCH_TOLERANCE`]; unproven leaves are recorded
    /// in `search`.
    fn gap_search(
        &self,
        bounder: &Bounder,
        found: &[Vec<[f64; 2]>; 2],
        span: (f64, f64),
        search: &mut ArcSearch,
    ) -> Vec<NarrowArc> {
        let mut stack = elementary_gaps(bounder, found, span);
        let mut arcs = Vec::new();
        while let Some(([a, b], mask)) = stack.pop() {
            if search.boxes >= BRANCH_CAP {
                search.leave_unproven([a, b], mask);
                continue;
            }
            search.boxes += 1;
            let mask = excluded_by_enclosure(bounder, [a, b], mask);
            if mask == 0 {
                continue;
            }
            let mid = 0.5 * (a + b);
            let mask = self.arcs_at_middle([a, b], mask, &mut stack, &mut arcs);
            // The labels left are infeasible at the middle: halve.
            if mask == 0 {
                continue;
            }
            if b - a <= BRANCH_TOLERANCE || mid <= a || mid >= b {
                search.leave_unproven([a, b], mask);
                continue;
            }
            stack.push(([mid, b], mask));
            stack.push(([a, mid], mask));
        }
        arcs
    }

    /// The labels of `mask` whose point at the middle of `[a, b]` is feasible each start an
    /// arc (its ends bisected towards `a` and `b`; the rest of the interval pushed on `stack`
    /// for that label); returns the labels left.
    fn arcs_at_middle(
        &self,
        [a, b]: [f64; 2],
        mut mask: u8,
        stack: &mut Vec<([f64; 2], u8)>,
        arcs: &mut Vec<NarrowArc>,
    ) -> u8 {
        let mid = 0.5 * (a + b);
        for p in self.points(mid) {
            if mask & (1 << p.root) == 0 || !p.feasible {
                continue;
            }
            let left = self.feasibility_end(p, a);
            let right = self.feasibility_end(p, b);
            let arc = self.arc_of(&[left, p, right], p.root);
            let bit = 1 << p.root;
            if arc.psi[0] > a {
                stack.push(([a, arc.psi[0]], bit));
            }
            if arc.psi[1] < b {
                stack.push(([arc.psi[1], b], bit));
            }
            arcs.push(arc);
            mask &= !bit;
        }
        mask
    }

    /// The last feasible point from feasible `inside` towards ψ = `toward`: bisection in ψ;
    /// the point at `toward` itself if that is feasible.
    fn feasibility_end(&self, inside: CurvePoint, toward: f64) -> CurvePoint {
        let root = inside.root;
        if let Some(p) = self.point(toward, root).filter(|p| p.feasible) {
            return p;
        }
        let sign = if inside.psi < toward { 1.0 } else { -1.0 };
        let g = |psi: f64| {
            let v = if self.point(psi, root).is_some_and(|p| p.feasible) {
                1.0
            } else {
                -1.0
            };
            v * sign
        };
        let psi = bisect(g, inside.psi.min(toward), inside.psi.max(toward));
        for probe in [psi, psi - sign * DIRECTION_TOLERANCE] {
            if let Some(p) = self.point(probe, root).filter(|p| p.feasible) {
                return p;
            }
        }
        inside
    }

    /// Feasible arcs lying wholly between two infeasible samples (module doc): at every local
    /// maximum of the sampled margin whose bracket could reach zero, the margin is maximised
    /// in ψ by golden section; a feasible maximiser is an arc, its ends bisected towards the
    /// nearest infeasible samples.
    fn narrow_arcs(&self, samples: &[Vec<CurvePoint>], root: usize) -> Vec<NarrowArc> {
        let at = |i: usize| samples[i].iter().find(|p| p.root == root).copied();
        let margin = |i: usize| at(i).map_or(f64::NEG_INFINITY, |p| p.margin);
        let n = samples.len() - 1;
        let mut arcs = Vec::new();
        for i in 0..=n {
            let Some(mid) = at(i).filter(|p| !p.feasible && p.margin.is_finite()) else {
                continue;
            };
            let (left, right) = (i.checked_sub(1), (i < n).then_some(i + 1));
            let neighbours = [left, right].map(|j| j.map(|j| (at(j), margin(j))));
            // A feasible neighbour's arc is traced already; the bracket needs a local maximum.
            if neighbours
                .iter()
                .flatten()
                .any(|(p, m)| p.is_some_and(|p| p.feasible) || *m > mid.margin)
            {
                continue;
            }
            // Lipschitz estimate: inside the bracket the margin rises above the middle sample
            // by at most the sampled rise, times a safety factor.
            let rise = neighbours
                .iter()
                .flatten()
                .map(|(_, m)| if m.is_finite() { mid.margin - m } else { 0.0 })
                .fold(0.0, f64::max);
            if mid.margin + NARROW_ARC_SAFETY * rise.max(NARROW_ARC_FLOOR * mid.margin.abs()) < 0.0
            {
                continue;
            }
            let a = left.map_or(mid.psi, |j| {
                at(j).map_or(mid.psi, |_| samples_psi(samples, j))
            });
            let b = right.map_or(mid.psi, |j| {
                at(j).map_or(mid.psi, |_| samples_psi(samples, j))
            });
            // Either half may hold the peak: each is searched on its own.
            for (a, b) in [(a, mid.psi), (mid.psi, b)] {
                if b - a <= 0.0 {
                    continue;
                }
                let psi = self.margin_peak(root, a, b);
                let Some(top) = self.point(psi, root).filter(|p| p.feasible) else {
                    continue;
                };
                let before = if top.psi > mid.psi {
                    Some(mid)
                } else {
                    left.and_then(at)
                };
                let after = if top.psi < mid.psi {
                    Some(mid)
                } else {
                    right.and_then(at)
                };
                let run = [self.arc_end(top, before), top, self.arc_end(top, after)];
                arcs.push(self.arc_of(&run, root));
            }
        }
        arcs
    }

    /// Where the margin of root `root` peaks in `[a, b]`: the best of
    /// [`NARROW_ARC_SUBSTEPS`] sub-samples, refined by golden section between its neighbours.
    fn margin_peak(&self, root: usize, a: f64, b: f64) -> f64 {
        let m = NARROW_ARC_SUBSTEPS;
        let at = |j: usize| a + (b - a) * j as f64 / m as f64;
        let neg_margin = |psi: f64| self.point(psi, root).map_or(f64::INFINITY, |p| -p.margin);
        let best = (0..=m)
            .map(|j| (j, neg_margin(at(j))))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map_or(0, |(j, _)| j);
        golden_section_min(
            neg_margin,
            at(best.saturating_sub(1)),
            at((best + 1).min(m)),
            NARROW_ARC_TOLERANCE,
        )
    }

    /// The last feasible point between feasible `inside` and `outside` (a sample beyond the
    /// arc, or none at the span's edge), by bisection in ψ.
    fn arc_end(&self, inside: CurvePoint, outside: Option<CurvePoint>) -> CurvePoint {
        let Some(out) = outside else { return inside };
        let root = inside.root;
        let g = |psi: f64| {
            if self.point(psi, root).is_some_and(|p| p.feasible) {
                1.0
            } else {
                -1.0
            }
        };
        let mut best = inside;
        let psi = bisect(
            |psi| {
                let v = g(psi);
                v * if inside.psi < out.psi { 1.0 } else { -1.0 }
            },
            inside.psi.min(out.psi),
            inside.psi.max(out.psi),
        );
        // `bisect` ends within a float spacing of the change: step back to the feasible side.
        for probe in [psi, psi - (psi - inside.psi).signum() * DIRECTION_TOLERANCE] {
            if let Some(p) = self.point(probe, root).filter(|p| p.feasible) {
                best = p;
                break;
            }
        }
        best
    }

    /// The least energy on a feasible run (ψ-ordered points): golden section around the best
    /// point, kept inside the run's refined ends.
    fn arc_minimum(&self, run: &[CurvePoint], root: usize) -> Option<CurvePoint> {
        let (k, best) = run
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.energy.total_cmp(&b.1.energy))?;
        let a = run[k.saturating_sub(1)].psi;
        let b = run[(k + 1).min(run.len() - 1)].psi;
        let (a, b) = (a.min(b), a.max(b));
        let energy = |psi: f64| {
            self.point(psi, root)
                .filter(|p| p.feasible)
                .map_or(f64::INFINITY, |p| p.energy)
        };
        let psi = golden_section_min(energy, a, b, DIRECTION_TOLERANCE);
        let refined = self.point(psi, root).filter(|p| p.feasible);
        Some(match refined {
            Some(p) if p.energy < best.energy => p,
            _ => *best,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::impact::{arm_contact, ImpactModel, ImpactObject};
    use crate::task::task_roots;

    /// The Fig. 7 polygon's impact state (NOTES §1.3) as a frictional pose.
    fn pose(arm: &ArmParams, mu: f64) -> FrictionalPose<'_> {
        let theta = [0.219, 1.479];
        let object = ImpactObject {
            mass: 0.0175,
            inertia: 2.67e-5,
            position: Vec2::new(0.55, 0.58275),
            velocity: Vec2::new(-3.0, -2.91),
            angular_velocity: 10.0,
        };
        let n = arm.face_normal(theta);
        let p = arm.link2_point(theta, 0.5);
        let (w, _) = arm_contact(arm, theta, [0.0, 0.0], &object, p, ImpactModel::Rigid);
        FrictionalPose {
            arm,
            theta,
            mobility: w,
            jacobian: arm.contact_jacobian(theta, p),
            object_point_velocity: object.point_velocity(p),
            normal: n,
            r_o: p - object.position,
            mass_inertia: (object.mass, object.inertia),
            before: (object.velocity, object.angular_velocity),
            restitution_friction: (0.8, mu),
            q: Vec2::new(1.5, 0.1) - object.position,
            gravity: 9.8,
            flight: (FlightModel::Ballistic, Aerodynamics::NONE),
            time_available: 0.45,
            start: ArmStart::at_rest(arm.initial_angles, 0.0),
            energy_model: EnergyModel::Physical,
            reach: None,
        }
    }

    /// Height above the target where the ballistic flight after joint velocities `td` crosses
    /// the target's vertical (NaN if it never does): the residual the roots solve, computed
    /// directly from the impact, without the homogeneity the tracing relies on.
    fn residual(fp: &FrictionalPose, td: [f64; 2]) -> f64 {
        let v_b = fp.jacobian * Vector2::new(td[0], td[1]);
        let u = fp.object_point_velocity - v_b;
        let (e, mu) = fp.restitution_friction;
        let Some(f) = frictional_impulse(&fp.mobility, fp.normal, u, e, mu) else {
            return f64::NAN;
        };
        let v = fp.before.0 + f.impulse / fp.mass_inertia.0;
        let q = fp.q;
        if v.x * q.x <= 0.0 {
            return f64::NAN;
        }
        let t = q.x / v.x;
        v.y * t - 0.5 * fp.gravity * t * t - q.y
    }

    #[test]
    fn every_root_a_brute_force_scan_finds_lies_on_the_traced_curves() {
        // Joint speeds wide enough that this impact's roots lie inside them.
        let arm = ArmParams {
            velocity_limits: [15.0, 20.0],
            ..ArmParams::default()
        };
        for mu in [0.0, 0.1, 0.3] {
            let fp = pose(&arm, mu);
            let (lo, hi) = fp.direction_span();
            let traced: Vec<CurvePoint> = (0..=4000)
                .flat_map(|i| fp.points(lo + (hi - lo) * f64::from(i) / 4000.0))
                .collect();
            // Brute force: sign changes of the residual along θ̇₂ at fixed θ̇₁ values.
            let w = arm.velocity_limits;
            let mut found = 0;
            for i in 0..=20 {
                let t1 = -w[0] + 2.0 * w[0] * f64::from(i) / 20.0;
                let steps = 4000;
                let h = 2.0 * w[1] / f64::from(steps);
                let mut prev = residual(&fp, [t1, -w[1]]);
                for k in 1..=steps {
                    let t2 = -w[1] + h * f64::from(k);
                    let r = residual(&fp, [t1, t2]);
                    if prev.is_finite() && r.is_finite() && (prev > 0.0) != (r > 0.0) {
                        found += 1;
                        let near = traced.iter().any(|p| {
                            (p.theta_dot[0] - t1).abs() < 0.05 && (p.theta_dot[1] - t2).abs() < 0.05
                        });
                        assert!(near, "μ = {mu}: root near ({t1}, {t2}) not traced");
                    }
                    prev = r;
                }
            }
            assert!(found > 0, "μ = {mu}: the scan found no root");
        }
    }

    #[test]
    fn without_friction_the_curve_is_the_rigid_velocity_line() {
        // μ = 0: every traced point has the frictionless normal batting velocity of eq. (9).
        let arm = ArmParams::default();
        let fp = pose(&arm, 0.0);
        let n = fp.normal;
        let (m, _) = fp.mass_inertia;
        let c = task_roots(fp.before.0, n, fp.q, fp.gravity)
            .into_iter()
            .find(TaskRoot::is_valid)
            .unwrap()
            .speed_change;
        let v_on = n.dot(&fp.object_point_velocity);
        let v_bn = v_on + c * m * n.dot(&(fp.mobility * n)) / 1.8;
        let (lo, hi) = fp.direction_span();
        let mut checked = 0;
        for i in 0..=200 {
            for p in fp.points(lo + (hi - lo) * f64::from(i) / 200.0) {
                let v_b = fp.jacobian * Vector2::new(p.theta_dot[0], p.theta_dot[1]);
                assert!((n.dot(&v_b) - v_bn).abs() < 1e-9 * v_bn.abs().max(1.0));
                checked += 1;
            }
        }
        assert!(checked > 100);
    }

    /// A pose of the Fig. 7 impact with the throw's velocity scaled by `k` and turned by
    /// `turn` (rad), the arm starting at rest `d` (rad) from the hit pose, `τ` seconds before it.
    fn varied<'a>(
        arm: &'a ArmParams,
        mu: f64,
        k: f64,
        turn: f64,
        d: [f64; 2],
    ) -> FrictionalPose<'a> {
        let base = pose(arm, mu);
        let v = crate::math::rotation(turn) * base.before.0 * k;
        let object = ImpactObject {
            mass: base.mass_inertia.0,
            inertia: base.mass_inertia.1,
            position: Vec2::new(0.55, 0.58275),
            velocity: v,
            angular_velocity: base.before.1,
        };
        let p = object.position + base.r_o;
        FrictionalPose {
            object_point_velocity: object.point_velocity(p),
            before: (v, base.before.1),
            start: ArmStart::at_rest([base.theta[0] - d[0], base.theta[1] - d[1]], 0.0),
            ..base
        }
    }

    /// A deterministic uniform sequence in [0, 1) (no `rand` in this crate).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn the_closed_form_impulse_per_piece_is_the_trace() {
        // Every phase piece's closed form (enclosure module doc) against the trace itself.
        let arm = ArmParams::default();
        let mut pieces = std::collections::HashSet::new();
        for mu in [0.05, 0.1, 0.3, 0.6, 1.0, 2.0] {
            for e in [0.0, 0.5, 0.8, 1.0] {
                let fp = FrictionalPose {
                    restitution_friction: (e, mu),
                    ..pose(&arm, mu)
                };
                let b = Bounder::new(&fp).unwrap();
                for i in 1..4000 {
                    let psi = -1.55 + 3.1 * f64::from(i) / 4000.0;
                    let trace =
                        frictional_impulse(&fp.mobility, fp.normal, fp.direction(psi), e, mu);
                    let closed = b.impulse_at(psi);
                    match (trace, closed) {
                        (Some(t), Some((pn, pt))) => {
                            let scale = t.normal_impulse.abs().max(1e-3);
                            assert!(
                                (t.normal_impulse - pn).abs() < 1e-9 * scale
                                    && (t.tangential_impulse - pt).abs() < 1e-9 * scale,
                                "μ = {mu}, e = {e}, ψ = {psi}: trace ({}, {}) closed ({pn}, {pt})",
                                t.normal_impulse,
                                t.tangential_impulse
                            );
                            pieces.insert((t.final_contact, psi > 0.0));
                        }
                        (None, None) => {}
                        (t, c) => panic!("μ = {mu}, e = {e}, ψ = {psi}: {t:?} vs {c:?}"),
                    }
                }
            }
        }
        // Slide, stick and reversal on both sides were all compared.
        assert!(pieces.len() >= 5, "{pieces:?}");
    }

    #[test]
    fn enclosures_hold_every_point_of_their_interval() {
        // Random ψ intervals of random widths inside one phase piece: every root's θ̇ at 50 ψ
        // inside lies in its label's box, and a box proven infeasible holds no feasible point.
        let arm = ArmParams {
            velocity_limits: [30.0, 40.0],
            ..ArmParams::default()
        };
        let mut state = 7;
        let (mut checked, mut excluded) = (0, 0);
        for mu in [0.1, 0.35, 0.8] {
            for d in [[0.05, -2.0], [0.1, -1.5], [-0.05, -2.0]] {
                let fp = varied(&arm, mu, 1.0, 0.0, d);
                let b = Bounder::new(&fp).unwrap();
                let (lo, hi) = fp.direction_span();
                for _ in 0..300 {
                    let width = (hi - lo) * 10f64.powf(-4.0 * lcg(&mut state));
                    let a = lo + (hi - lo - width) * lcg(&mut state);
                    let cuts = b.boundaries(a, a + width);
                    let bb = cuts.first().copied().unwrap_or(a + width);
                    let boxes = b.refine(a, bb, b.enclose(a, bb));
                    for (root, enclosure) in boxes.iter().enumerate() {
                        let proven = match *enclosure {
                            Enclosure::Absent => true,
                            Enclosure::Joint(w) => b.swing_excluded(w),
                        };
                        excluded += usize::from(proven);
                        for j in 0..=50 {
                            let psi = a + (bb - a) * f64::from(j) / 50.0;
                            let Some(p) = fp.point(psi, root) else {
                                continue;
                            };
                            // Beyond the speed limits (ρ > ρ_max) enclosures are cut off.
                            let lim = arm.velocity_limits;
                            if p.theta_dot[0].abs() > lim[0] || p.theta_dot[1].abs() > lim[1] {
                                continue;
                            }
                            checked += 1;
                            assert!(
                                !(proven && p.feasible),
                                "μ = {mu}: feasible ψ = {psi} excluded"
                            );
                            let Enclosure::Joint(w) = *enclosure else {
                                panic!("μ = {mu}: root {root} at ψ = {psi} but enclosure absent");
                            };
                            for (k, wk) in w.iter().enumerate() {
                                let x = p.theta_dot[k];
                                let slack = 1e-9 * x.abs().max(1.0);
                                assert!(
                                    wk.lo - slack <= x && x <= wk.hi + slack,
                                    "μ = {mu}: θ̇{k} = {x} outside {wk:?} on [{a}, {bb}]"
                                );
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 10_000 && excluded > 100, "{checked} {excluded}");
    }

    /// Unproven leaves this many tolerances from an arc's end count as its edge: interval
    /// overestimation next to a boundary crossing leaves a few leaves there undecided.
    const ARC_END_LEAVES: f64 = 20.0;

    #[test]
    fn every_feasible_point_of_a_dense_scan_lies_in_a_found_arc() {
        // Coarse sampling (8 steps) makes arcs narrower than a step common; a dense scan of
        // 20 000 directions is the independent check, over frictions, throws (the Fig. 7
        // throw's speed scaled and turned) and starts at rest near the pose (offsets `d`, rad)
        // chosen so that some joint velocities are feasible. Each feasible scanned ψ must lie
        // in a found arc of its root (or an unproven leaf, of which there must be few), and
        // its θ̇₁ in a found interval.
        let arm = ArmParams {
            velocity_limits: [30.0, 40.0],
            ..ArmParams::default()
        };
        let (mut checked, mut between, mut unproven, mut isolated, mut boxes) = (0, 0, 0, 0, 0);
        for mu in [0.05, 0.1, 0.2, 0.35, 0.6, 1.0] {
            for (k, turn) in [(1.0, 0.0), (0.7, 0.2), (1.3, -0.15)] {
                for d in [
                    [0.05, -2.0],
                    [0.05, -2.5],
                    [0.1, -2.0],
                    [0.02, -2.0],
                    [-0.05, -2.0],
                    [0.1, -1.5],
                ] {
                    let fp = varied(&arm, mu, k, turn, d);
                    let coarse = 8;
                    let sol = fp.solve_sampled(coarse);
                    assert!(sol.search.guaranteed);
                    // Leaves at a found arc's end are where the arc's edge is; the others
                    // are tangencies the enclosures could not decide.
                    let at_arc_end = |l: &ArcSpan| {
                        sol.arcs.iter().any(|a| {
                            let near = ARC_END_LEAVES * BRANCH_TOLERANCE;
                            a.root == l.root
                                && ((a.psi[0] - l.psi[1]).abs() <= near
                                    || (l.psi[0] - a.psi[1]).abs() <= near)
                        })
                    };
                    unproven += sol.search.unproven.len();
                    isolated += sol
                        .search
                        .unproven
                        .iter()
                        .filter(|l| !at_arc_end(l))
                        .count();
                    boxes += sol.search.boxes;
                    let (lo, hi) = fp.direction_span();
                    let step = (hi - lo) / coarse as f64;
                    for i in 0..=20_000 {
                        let psi = lo + (hi - lo) * f64::from(i) / 20_000.0;
                        for p in fp.points(psi).into_iter().filter(|p| p.feasible) {
                            checked += 1;
                            let j = (((psi - lo) / step).floor() as usize).min(coarse - 1);
                            let sample = |j: usize| {
                                fp.point(lo + step * j as f64, p.root)
                                    .is_some_and(|s| s.feasible)
                            };
                            if !sample(j) && !sample(j + 1) {
                                between += 1;
                            }
                            let covers = |s: &ArcSpan| {
                                s.root == p.root && s.psi[0] <= psi && psi <= s.psi[1]
                            };
                            let in_arc = sol.arcs.iter().any(covers)
                                || sol.search.unproven.iter().any(covers);
                            assert!(
                                in_arc,
                                "μ = {mu}, k = {k}, d = {d:?}: feasible ψ = {psi} missed"
                            );
                            let t1 = p.theta_dot[0];
                            let inside = sol
                                .intervals
                                .iter()
                                .any(|r| r.lo - 1e-6 <= t1 && t1 <= r.hi + 1e-6);
                            assert!(
                                inside,
                                "μ = {mu}, k = {k}, d = {d:?}: θ̇₁ = {t1} at ψ = {psi} missed"
                            );
                        }
                    }
                }
            }
        }
        eprintln!(
            "checked {checked}, between infeasible samples {between}, unproven leaves {unproven} \
             ({isolated} not at an arc end), boxes {boxes}"
        );
        assert!(
            between > 0,
            "no arc between infeasible samples: the test checks nothing new"
        );
        assert!(
            isolated == 0,
            "{isolated} unproven leaves away from any arc end"
        );
    }

    #[test]
    fn a_random_sweep_finds_every_feasible_point_even_where_the_heuristic_missed() {
        // 3000 random throws, frictions, starts and times, sampled with only 2-3 ψ steps so
        // that arcs fall between samples: every feasible point of a 5000-direction scan lies
        // in a found arc (or an unproven leaf). The margin-peak heuristic of the drag flights
        // ([`FrictionalPose::narrow_arcs`]) on the same samples misses some: the sweep fails
        // if the branch-and-bound is replaced by it.
        let arm = ArmParams {
            velocity_limits: [30.0, 40.0],
            ..ArmParams::default()
        };
        let mut state = 11;
        let (mut feasible, mut heuristic_misses, mut cases_with_arcs) = (0, 0, 0);
        for case in 0..3000 {
            let mu = 0.05 + lcg(&mut state);
            let k = 0.6 + 0.8 * lcg(&mut state);
            let turn = -0.3 + 0.6 * lcg(&mut state);
            let d = [-0.1 + 0.25 * lcg(&mut state), -1.2 - 1.5 * lcg(&mut state)];
            let time = 0.3 + 0.3 * lcg(&mut state);
            let coarse = 2 + case % 2;
            let fp = FrictionalPose {
                time_available: time,
                ..varied(&arm, mu, k, turn, d)
            };
            let (lo, hi) = fp.direction_span();
            let scan: Vec<CurvePoint> = (0..=5000)
                .flat_map(|i| fp.points(lo + (hi - lo) * f64::from(i) / 5000.0))
                .filter(|p| p.feasible)
                .collect();
            if scan.is_empty() {
                continue;
            }
            cases_with_arcs += 1;
            let covers = |sol: &FrictionalSolution, p: &CurvePoint| {
                sol.arcs
                    .iter()
                    .chain(&sol.search.unproven)
                    .any(|s| s.root == p.root && s.psi[0] <= p.psi && p.psi <= s.psi[1])
            };
            let sol = fp.solve_sampled(coarse);
            let heuristic = fp.solve_with(coarse, None);
            for p in &scan {
                feasible += 1;
                assert!(
                    covers(&sol, p),
                    "case {case}: μ = {mu}, k = {k}, turn = {turn}, d = {d:?}, τ = {time}: \
                     feasible ψ = {} missed",
                    p.psi
                );
                heuristic_misses += usize::from(!covers(&heuristic, p));
            }
        }
        eprintln!(
            "{cases_with_arcs} cases with feasible points, {feasible} points, \
             the heuristic misses {heuristic_misses}"
        );
        assert!(cases_with_arcs > 50 && heuristic_misses > 0);
    }
}
