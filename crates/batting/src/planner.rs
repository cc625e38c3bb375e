//! Algorithm 1 with a known object state: scan hit times, find the feasible batting states at
//! each, and pick the minimum-energy one (paper Sec. III-E, IV).
//!
//! At a hit time the object's state follows from ballistic flight ([`crate::flight`]). Each
//! contact candidate on the boundary ([`crate::shapes::Patch`]) gives a contact point and
//! normal (eqs. (22)-(23)); inverse kinematics gives up to two poses (eq. (20)); the impact
//! model gives `n̂ᵀWn̂` at that pose; the task condition gives up to two speed changes `c`
//! and so the required normal batting velocity; the swing constraints give the feasible θ̇₁
//! intervals; the energy is minimised exactly on each. The boundary is sampled, then the
//! contact parameter is refined near the best samples (golden section) and at the ends of
//! every feasible range (bisection), to [`PlannerSettings::refine_tolerance`].

use crate::aero_task::{FlightModel, SpeedChangeFlight};
use crate::arm::{ArmParams, EnergyModel, Face, IkFailure, IkSolution};
use crate::energy::EnergyQuadratic;
use crate::error::{finite, finite2, non_negative, positive, BattingError};
use crate::flight::{closest_approach, Aerodynamics, ObjectState};
use crate::friction::{arm_impact_with_friction, FinalContact};
use crate::frictional_task::{point_swing, FrictionalPose};
use crate::impact::{
    arm_contact, arm_impact, arm_mobility, object_mobility, ImpactModel, ImpactObject,
    ImpactOutcome,
};
use crate::math::{
    golden_section_by, golden_section_max, golden_section_min, rotation, Point, Vec2,
};
use crate::motion::{
    displacement_possible_from, ArmStart, FeasibleSet, Interval, SweepOrder, SwingProblem,
    SwingSegment, SwingTiming, VelocityLine,
};
use crate::shapes::{BoundaryPoint, ObjectShape, Patch, SamplingDensity};
use crate::task::{normal_batting_velocity, task_root_set, TaskRoot};
use nalgebra::Matrix2;
use serde_json::{json, Value};

mod swing_bound;
mod task_bound;
pub mod warm;

pub use warm::Planner;

/// How far (m) outside the bat [`HitTime::quick_pose_rejection`]'s closed-form contact distance
/// must lie to reject a pose without IK: the closed form and IK's `a` differ by rounding only
/// (~1e-16 m for an arm of metres), so 1e-9 m keeps the rejection strictly conservative and the
/// stage counts exactly IK's.
const POSE_PREFILTER_SLACK: f64 = 1e-9;

/// Relative room (of the magnitudes summed) by which [`ScanFrame::rejection`]'s body-frame
/// `n̂ᵀp` and contact distances must clear a threshold: they differ from the world frame's
/// (and IK's) by a few roundings, ~1e-16 of the magnitudes, which `√(l₁² − (n̂ᵀp)²)` amplifies
/// to ~1e-11 m at most with `|n̂ᵀp|` this far inside `l₁`; so 1e-9 settles a stage only where
/// the world frame and IK settle it the same way.
const SCAN_FRAME_ROOM: f64 = 1e-9;

/// What the scan's body-frame rejection needs of one hit time ([`ScanFrame::rejection`]).
struct ScanFrame {
    /// `Rᵀo` (m): the object's centre rotated back into its own frame.
    origin: Vec2,
    /// `l₁²` (m²).
    l1_squared: f64,
    /// `|n̂ᵀp|` above this (m) fails (19) for certain, below `inside` it holds for certain.
    outside: f64,
    inside: f64,
    /// Contact distances `a` (m) at most `inner` or above `outer` fail (18) for certain.
    inner: f64,
    outer: f64,
    /// The face's sign flip of (16), `−face`.
    flip: f64,
}

impl ScanFrame {
    fn new(ctx: &HitTime, boundary: &BoundarySamples) -> Self {
        let arm = &ctx.problem.arm;
        let origin = ctx.rotation.transpose() * ctx.object.position;
        let margin = SCAN_FRAME_ROOM * (1.0 + origin.x.abs() + origin.y.abs() + boundary.extent);
        ScanFrame {
            origin,
            l1_squared: arm.l1 * arm.l1,
            outside: arm.l1 + margin,
            inside: arm.l1 - margin,
            inner: arm.l2 - POSE_PREFILTER_SLACK - margin,
            outer: arm.l2 + arm.lb + POSE_PREFILTER_SLACK + margin,
            flip: -arm.face().sign(),
        }
    }

    /// [`HitTime::quick_pose_rejection`] for both branches from the body frame, without the
    /// world contact: with `p = o + R p_b` and `n̂ = R n̂_b`, `n̂ᵀp = n̂_bᵀ(Rᵀo) + n̂_bᵀp_b` and
    /// `n̂⊥ᵀp = n̂_b⊥ᵀ(Rᵀo) + n̂_b⊥ᵀp_b`, two dot products per sample. The stages of both
    /// branches where (19) fails, or (18) fails for both, by more than the margin, so that they
    /// are exactly the stages IK gives; `None` where the world contact must decide.
    #[inline(always)]
    fn rejection(&self, b: &BoundarySample) -> Option<[Stage; 2]> {
        let (n, q) = (b.boundary.normal, self.origin);
        let np = n.x * q.x + n.y * q.y + b.along;
        let distance = np.abs();
        if distance > self.outside {
            return Some([Stage::Reachability; 2]);
        }
        if distance >= self.inside {
            return None;
        }
        let t = n.x * q.y - n.y * q.x + b.across;
        let reach = (self.l1_squared - np * np).sqrt();
        let off = |a: f64| a <= self.inner || a > self.outer;
        (off(self.flip * (t + reach)) && off(self.flip * (t - reach)))
            .then_some([Stage::BatExtent; 2])
    }
}

/// The chosen θ̇₁ is kept this far (rad/s) inside its feasible interval, so that every
/// constraint holds strictly despite rounding; 1e-9 rad/s changes the energy by < 1e-8 J.
pub const FEASIBILITY_MARGIN: f64 = 1e-9;

/// Planner settings. Defaults are documented per field.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerSettings {
    /// Impact model for planning: `Rigid` (default) or `Paper`.
    pub impact_model: ImpactModel,
    /// Energy that is minimised: `Physical` (default) or `Paper`.
    pub energy_model: EnergyModel,
    /// The post-impact flight the task condition aims: `Ballistic` (default, eq. (11)),
    /// `Drag` or `DragMagnus` with [`ObjectBody::aerodynamics`] ([`crate::aero_task`]).
    pub flight: FlightModel,
    /// Coulomb friction μ of the contact for `impact_model = Frictional` (default 0).
    pub friction: f64,
    /// Worst-case planning and transmission time τ_p (s), (30). Default 0.
    pub planning_latency: f64,
    /// Plan for this absolute hit time only (s). Default: scan.
    pub hit_time: Option<f64>,
    /// Step between scanned hit times (s). Default 0.01 (the paper's examples sit on it).
    pub hit_time_step: f64,
    /// Samples over a smooth boundary (ellipse, circle) before refinement. Default 96.
    pub boundary_samples: usize,
    /// Samples along each polygon edge. Default 6.
    pub edge_samples: usize,
    /// Normals per polygon vertex, inside its normal cone. Default 11 (Sec. V).
    pub normals_per_vertex: usize,
    /// "Reasonably large" (Algorithm 1 line 9): the first scanned hit time with at least this
    /// many feasible sampled states (a sampled contact whose pose has a non-empty θ̇₁ set;
    /// reachable poses do not count) is taken. Default 1: the earliest hit time at which the
    /// arm can bat at all, which leaves the most time after it for the object's flight to be
    /// seen. If no hit time reaches the threshold, the one with the most feasible states is.
    pub min_feasible_states: usize,
    /// Tolerance of the contact-parameter refinement (parameter units: rad for ellipses and
    /// vertices, edge fraction for edges). Default 1e-9.
    pub refine_tolerance: f64,
    /// How far past the planning time hit times are scanned at most (s). Default 3.
    pub scan_horizon: f64,
    /// Whether contacts inside polygon edges are planned (the bat flush with the edge).
    /// Default true. Such a contact is a line contact: with any relative rotation of bat and
    /// object one end vertex strikes first, so a simulated or real batting rarely realises
    /// the planned point (see the crate `batting-sim`); false plans on vertices only, as the paper's experiment did.
    pub edge_contacts: bool,
    /// What is optimised among the feasible states (issue 9): least energy (default, the
    /// paper's), greatest success probability, or least energy above a probability.
    pub objective: crate::uncertainty::Objective,
    /// The uncertainty the `probability` and `energy_within` objectives judge plans under.
    pub uncertainty: crate::uncertainty::Uncertainty,
    /// Wall-clock budget of one plan (µs). Default none (no limit). When it runs out, the best
    /// plan found so far is returned, marked [`Plan::budget_exhausted`], or no plan; a plan
    /// under a budget depends on the machine's speed, so results are no longer repeatable.
    pub budget_us: Option<f64>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            impact_model: ImpactModel::Rigid,
            energy_model: EnergyModel::Physical,
            flight: FlightModel::Ballistic,
            friction: 0.0,
            planning_latency: 0.0,
            hit_time: None,
            hit_time_step: 0.01,
            boundary_samples: 96,
            edge_samples: 6,
            normals_per_vertex: 11,
            min_feasible_states: 1,
            refine_tolerance: 1e-9,
            scan_horizon: 3.0,
            edge_contacts: true,
            objective: crate::uncertainty::Objective::Energy,
            uncertainty: crate::uncertainty::Uncertainty::default(),
            budget_us: None,
        }
    }
}

/// The smallest accepted [`PlannerSettings::refine_tolerance`]: about 10⁴ float spacings of a
/// contact parameter of order 1 (rad or edge fraction); a finer bracket cannot be resolved
/// and only spends iterations.
pub const MIN_REFINE_TOLERANCE: f64 = 1e-12;

/// The most hit times one plan scans (`scan_horizon / hit_time_step`): 10⁶ is already hours
/// of planning; more is a setting error, not a request.
pub const MAX_HIT_TIMES: usize = 1_000_000;

/// The most boundary samples per patch accepted for each of the sampling densities.
pub const MAX_SAMPLES: usize = 100_000;

impl PlannerSettings {
    /// Check every setting; errors name the field as `planner.<name>`. Called where settings
    /// are made ([`Problem::new`], scenario files), so that planning never sees a step of 0,
    /// a tolerance below float resolution or a NaN.
    pub fn validate(&self) -> Result<(), BattingError> {
        self.objective.validate()?;
        self.uncertainty.validate("uncertainty")?;
        if self.impact_model == ImpactModel::FreeBat {
            return Err(BattingError::field(
                "planner.impact_model",
                "the planner drives an arm: use \"rigid\" or \"paper\"",
            ));
        }
        non_negative("planner.friction", self.friction)?;
        if self.friction > 0.0 && self.impact_model != ImpactModel::Frictional {
            return Err(BattingError::field(
                "planner.friction",
                "applies to impact_model \"frictional\" only",
            ));
        }
        non_negative("planner.planning_latency", self.planning_latency)?;
        if let Some(h) = self.hit_time {
            finite("planner.hit_time", h)?;
        }
        positive("planner.hit_time_step", self.hit_time_step)?;
        positive("planner.scan_horizon", self.scan_horizon)?;
        positive("planner.refine_tolerance", self.refine_tolerance)?;
        if self.refine_tolerance < MIN_REFINE_TOLERANCE {
            return Err(BattingError::field(
                "planner.refine_tolerance",
                format!(
                    "must be at least {MIN_REFINE_TOLERANCE:e} (finer than a contact parameter can resolve), got {:e}",
                    self.refine_tolerance
                ),
            ));
        }
        for (name, v) in [
            ("planner.boundary_samples", self.boundary_samples),
            ("planner.edge_samples", self.edge_samples),
            ("planner.normals_per_vertex", self.normals_per_vertex),
        ] {
            if v == 0 || v > MAX_SAMPLES {
                return Err(BattingError::field(
                    name,
                    format!("must be in 1..={MAX_SAMPLES}, got {v}"),
                ));
            }
        }
        if let Some(b) = self.budget_us {
            positive("planner.budget_us", b)?;
        }
        if self.scan_horizon / self.hit_time_step > MAX_HIT_TIMES as f64 {
            return Err(BattingError::field(
                "planner.hit_time_step",
                "too small for the scan horizon (over 10⁶ hit times)",
            ));
        }
        Ok(())
    }
}

/// The end of a plan's time budget ([`PlannerSettings::budget_us`]), and whether it was met.
#[derive(Debug)]
struct Deadline {
    at: Option<std::time::Instant>,
    exhausted: std::cell::Cell<bool>,
}

impl Deadline {
    fn new(budget_us: Option<f64>) -> Self {
        let start = std::time::Instant::now();
        Deadline {
            at: budget_us.and_then(|b| {
                start.checked_add(std::time::Duration::from_secs_f64((b * 1e-6).min(1e9)))
            }),
            exhausted: std::cell::Cell::new(false),
        }
    }

    /// No budget.
    fn none() -> Self {
        Deadline {
            at: None,
            exhausted: std::cell::Cell::new(false),
        }
    }

    /// Whether the budget has run out (remembered once it has).
    fn expired(&self) -> bool {
        if self.exhausted.get() {
            return true;
        }
        let out = self.at.is_some_and(|at| std::time::Instant::now() >= at);
        self.exhausted.set(out);
        out
    }
}

/// A plan's reusable buffers: the boundary samples (fixed by the problem), every scanned hit
/// time's samples and the refinement's scratch. A [`warm::Planner`] keeps one between plans,
/// so that a warm plan allocates nothing; [`Problem::plan`] starts from an empty one.
#[derive(Debug, Clone, Default)]
pub(crate) struct Workspace {
    /// The boundary samples of the problem planned for (`None` until the first plan).
    boundary: Option<BoundarySamples>,
    /// The hit times in reach of the last plan, in scan order, with their samples.
    hits: Vec<HitRows>,
    /// The scan samples into these rows first: a hit time without a feasible sample leaves
    /// them here for the next one (its slot stays unsampled, to be sampled again only if the
    /// refinement reaches it), one with a feasible sample trades them for its slot's.
    scan: SampledRows,
    scratch: RefineScratch,
}

impl Workspace {
    /// Grow the buffers to what planning for an object in `state` at `now` can need: the
    /// boundary samples and a row of sample slots for every hit time at which the object is
    /// in reach (the most a plan samples), so that later plans of the same throw do not
    /// allocate.
    pub(crate) fn reserve(&mut self, problem: &Problem, state: &ObjectState, now: f64) {
        let boundary = self
            .boundary
            .get_or_insert_with(|| BoundarySamples::new(problem));
        let in_reach = problem
            .hit_time_iter(now)
            .filter(|&h| HitTime::new(problem, state, now, h).in_reach())
            .count();
        while self.hits.len() < in_reach {
            let mut hit = HitRows::default();
            hit.sampled.reserve_for(boundary);
            self.hits.push(hit);
        }
        self.scan.reserve_for(boundary);
    }
}

/// One hit time in reach and its samples.
#[derive(Debug, Clone, Default)]
struct HitRows {
    hit_time: f64,
    sampled: SampledRows,
    /// Whether `sampled` holds this hit time's scan (with the displacement prefilter).
    sampled_with_prefilter: bool,
    /// Whether the task-speed bound (planner/task_bound.rs) proved that this hit time has no
    /// feasible state: then it is neither sampled nor refined.
    proven_infeasible: bool,
}

impl HitRows {
    /// Sample this hit time for the scan into `scan`'s rows (with the displacement prefilter),
    /// adding the counts to `total`; the number of feasible samples. With one, the rows become
    /// this slot's (its old ones go to `scan`); without, they stay in `scan` for the next hit
    /// time and this slot is sampled again only if the refinement gets here (its counts read 0
    /// feasible, as sampled).
    fn take_scan(
        &mut self,
        ctx: &HitTime,
        boundary: &BoundarySamples,
        scan: &mut SampledRows,
        total: &mut StageCounts,
    ) -> usize {
        ctx.sample_rows_into(boundary, true, scan);
        total.merge(&scan.counts);
        let feasible = scan.counts.feasible();
        if feasible > 0 {
            std::mem::swap(&mut self.sampled, scan);
            self.sampled_with_prefilter = true;
        } else {
            self.sampled.counts = StageCounts::default();
        }
        feasible
    }
}

/// The object's state a plan starts from and the time (s) it holds at.
#[derive(Clone, Copy)]
struct PlanningInstant<'a> {
    state: &'a ObjectState,
    /// The time of `state` (s); planning starts then.
    now: f64,
}

/// The counts of one plan's search over hit times (the scan, then the refinement).
#[derive(Default)]
struct PlanSearch {
    /// Hit times looked at by the scan.
    scanned: usize,
    /// Hit times in reach: the workspace's `hits[..in_reach]`.
    in_reach: usize,
    /// Hit times in reach proven to have no feasible state before sampling (not sampled).
    proven: usize,
    /// Hit times sampled, then proven before their refinement.
    proven_after_sampling: usize,
    /// The stage counts of the scan's samples (of the refinement, for a fixed hit time).
    total: StageCounts,
    /// The hit time refined first (its index in `hits`) and whether its feasible samples met
    /// `min_feasible_states`.
    first: Option<(usize, bool)>,
}

/// What [`Problem::plan_core`] found: a plan (its feasible θ̇₁ intervals beside it) or why
/// there is none.
#[allow(clippy::large_enum_variant)] // boxing it would allocate on every plan
pub(crate) enum CoreOutcome {
    /// The plan, its feasible θ̇₁ intervals and its candidate's (IK branch, task root).
    Planned(Plan, FeasibleSet, Key),
    Infeasible(NoPlan),
}

/// An infeasible outcome before its summary is written.
pub(crate) struct NoPlan {
    pub(crate) reason: NoPlanReason,
    pub(crate) hit_times_scanned: usize,
    pub(crate) hit_times_in_reach: usize,
    pub(crate) hit_times_proven_infeasible: usize,
    pub(crate) hit_times_proven_after_sampling: usize,
    pub(crate) counts: StageCounts,
}

impl NoPlan {
    /// The report with its summary line.
    pub(crate) fn into_infeasibility(self, summary: String) -> Infeasibility {
        Infeasibility {
            summary,
            hit_times_scanned: self.hit_times_scanned,
            hit_times_in_reach: self.hit_times_in_reach,
            hit_times_proven_infeasible: self.hit_times_proven_infeasible,
            hit_times_proven_after_sampling: self.hit_times_proven_after_sampling,
            counts: self.counts,
        }
    }
}

/// Why a plan found no feasible state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum NoPlanReason {
    /// [`PlannerSettings::budget_us`] (µs) ran out first.
    BudgetExhausted(f64),
    /// No scanned hit time had the object in reach.
    NeverInReach,
    /// Hit times were in reach; the stage that removed the most candidates.
    NoFeasibleState(Stage),
    /// Every hit time in reach was proven to have no feasible state by the task-speed bound
    /// (planner/task_bound.rs), so none was sampled.
    ProvenInfeasible,
}

impl NoPlan {
    /// Write the one-line summary into `out` (cleared first; no allocation once it has room).
    pub(crate) fn write_summary(&self, out: &mut String) {
        use std::fmt::Write;
        out.clear();
        let n = self.hit_times_in_reach;
        let _ = match self.reason {
            NoPlanReason::BudgetExhausted(budget) => write!(
                out,
                "the planning budget of {budget} µs ran out before a feasible state was found ({n} hit times in reach searched)"
            ),
            NoPlanReason::NeverInReach => {
                write!(out, "the object never comes within the arm's reach")
            }
            NoPlanReason::ProvenInfeasible => write!(
                out,
                "no feasible batting state at any of {n} hit times in reach (each proven by the task-speed bound: the arm cannot give the object the speed change the target needs)"
            ),
            NoPlanReason::NoFeasibleState(stage) => write!(
                out,
                "no feasible batting state at any of {n} hit times in reach (most removed by {})",
                stage.key()
            ),
        };
    }
}

/// The flying object's body.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectBody {
    /// Boundary, in the body frame.
    pub shape: ObjectShape,
    /// Mass `m_o` (kg).
    pub mass: f64,
    /// Moment of inertia about the centre of mass `σ_o` (kg·m²).
    pub inertia: f64,
    /// The nominal (believed) drag constant `k` (1/m) and Magnus constant `k_M` of the object,
    /// used by [`PlannerSettings::flight`] `Drag` / `DragMagnus`. Default none.
    pub aerodynamics: Aerodynamics,
}

/// Everything but the throw: world, arm, object, target and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Gravitational acceleration along −y (m/s²).
    pub gravity: f64,
    /// Energetic coefficient of restitution `e ∈ [0, 1]`.
    pub restitution: f64,
    /// The point the centre of mass must pass through (m).
    pub target: Vec2,
    /// The arm.
    pub arm: ArmParams,
    /// The object.
    pub object: ObjectBody,
    /// Planner settings.
    pub settings: PlannerSettings,
    /// The arm's commanded state the next swing takes over from; it is carried to the time the
    /// plan takes effect, `now + τ_p`, by coasting ([`ArmStart::coast_to`]; exact when given
    /// at that time). `None` (default): at rest at [`ArmParams::initial_angles`].
    pub arm_start: Option<ArmStart>,
}

impl ObjectBody {
    /// Check the mass and inertia (positive, finite); errors name `object.<name>`.
    pub fn validate(&self) -> Result<(), BattingError> {
        positive("object.mass", self.mass)?;
        positive("object.inertia", self.inertia)?;
        non_negative("object.drag", self.aerodynamics.drag)?;
        finite("object.magnus", self.aerodynamics.magnus)?;
        Ok(())
    }
}

impl Problem {
    /// A validated problem: every field is checked ([`Problem::validate`]).
    pub fn new(
        gravity: f64,
        restitution: f64,
        target: Vec2,
        arm: ArmParams,
        object: ObjectBody,
        settings: PlannerSettings,
    ) -> Result<Problem, BattingError> {
        let problem = Problem {
            gravity,
            restitution,
            target,
            arm,
            object,
            settings,
            arm_start: None,
        };
        problem.validate()?;
        Ok(problem)
    }

    /// Check every field: gravity finite and non-negative, `e ∈ [0, 1]`, a finite target, the
    /// arm ([`ArmParams::validate`]), the object and the settings. The fields are public, so a
    /// problem changed after [`Problem::new`] can be checked again here. Planning assumes a
    /// validated problem; even so, every loop of the planner has an iteration cap.
    pub fn validate(&self) -> Result<(), BattingError> {
        non_negative("gravity", self.gravity)?;
        finite("restitution", self.restitution)?;
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(BattingError::field(
                "restitution",
                format!("must lie in [0, 1], got {}", self.restitution),
            ));
        }
        finite2("target", [self.target.x, self.target.y])?;
        self.arm.validate("arm")?;
        if let Some(start) = &self.arm_start {
            start.validate("arm_start", &self.arm)?;
        }
        self.object.validate()?;
        self.settings.validate()
    }

    /// Check a throw: its time and state must be finite (names `throw.<field>`).
    pub fn validate_throw(state: &ObjectState, now: f64) -> Result<(), BattingError> {
        finite("throw.time", now)?;
        finite2("throw.position", [state.position.x, state.position.y])?;
        finite2("throw.velocity", [state.velocity.x, state.velocity.y])?;
        finite("throw.angle", state.angle)?;
        finite("throw.angular_velocity", state.angular_velocity)?;
        Ok(())
    }
}

/// How far a contact candidate got through the constraints (in the order they are applied).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// `|n̂ᵀp| > l₁`, (19).
    Reachability,
    /// The contact is not on the bat, (18).
    BatExtent,
    /// The pose is outside Θ₁ × Θ₂.
    JointRange,
    /// A joint cannot cover its displacement in the time available (implied by (29)-(30)).
    SwingTime,
    /// No real root of the task equation, (13).
    TaskDiscriminant,
    /// No root with positive impulse (14) and positive flight time (NOTES §2 item 4).
    TaskDirection,
    /// No θ̇₁ satisfies the speed, acceleration and timing limits, (31).
    JointVelocity,
    /// A feasible state exists.
    Feasible,
}

impl Stage {
    /// Key used in the infeasibility report.
    pub fn key(self) -> &'static str {
        match self {
            Stage::Reachability => "reachability_19",
            Stage::BatExtent => "bat_extent_18",
            Stage::JointRange => "joint_range",
            Stage::SwingTime => "swing_time_29_30",
            Stage::TaskDiscriminant => "task_discriminant_13",
            Stage::TaskDirection => "task_direction_14",
            Stage::JointVelocity => "joint_velocity_31",
            Stage::Feasible => "feasible",
        }
    }

    /// All stages in order.
    pub const ALL: [Stage; 8] = [
        Stage::Reachability,
        Stage::BatExtent,
        Stage::JointRange,
        Stage::SwingTime,
        Stage::TaskDiscriminant,
        Stage::TaskDirection,
        Stage::JointVelocity,
        Stage::Feasible,
    ];
}

/// A contact candidate that passed the pose and task conditions at one hit time.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Index of the boundary patch.
    pub patch: usize,
    /// Contact parameter on the patch.
    pub parameter: f64,
    /// IK branch of eq. (20): 0 for `α − β`, 1 for `α + β`.
    pub branch: usize,
    /// Index of the task root in ascending `c` among the real roots.
    pub root: usize,
    /// World contact point `p` (m).
    pub point: Vec2,
    /// Contact normal `n̂`, unit, from the bat into the object.
    pub normal: Vec2,
    /// The pose.
    pub pose: IkSolution,
    /// `n̂ᵀWn̂` under the impact model (1/kg).
    pub normal_mobility: f64,
    /// The task root.
    pub task: TaskRoot,
    /// The required normal batting velocity `v_bn⁻` (m/s).
    pub normal_batting_velocity: f64,
    /// The swing problem at this pose.
    pub swing: SwingProblem,
    /// Feasible θ̇₁ intervals (rad/s), stored inline (a slice through `Deref`).
    pub intervals: FeasibleSet,
    /// Minimum-energy θ̇₁ and its energy (rad/s, J), if any interval is non-empty.
    pub optimum: Option<(f64, f64)>,
}

/// Counts of sampled (contact, IK branch) pairs by the stage at which they stopped.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StageCounts {
    /// Count per [`Stage`], in [`Stage::ALL`] order.
    pub counts: [usize; 8],
}

impl StageCounts {
    fn merge(&mut self, other: &StageCounts) {
        for (a, b) in self.counts.iter_mut().zip(other.counts.iter()) {
            *a += b;
        }
    }
    /// Feasible states (pose with a non-empty θ̇₁ set).
    pub fn feasible(&self) -> usize {
        self.counts[Stage::Feasible as usize]
    }
    /// As a JSON object keyed by [`Stage::key`].
    pub fn to_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for s in Stage::ALL {
            m.insert(s.key().to_string(), json!(self.counts[s as usize]));
        }
        Value::Object(m)
    }
}

/// The samples of one patch: each contact parameter with the candidates it gave.
pub type SampledPatch = Vec<(f64, Vec<Candidate>)>;

/// The body-frame boundary at every sample parameter of every patch: fixed for a plan, so it
/// is computed once and shared by all hit times (the samples cost a `sin_cos` each).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoundarySamples {
    /// Per patch (in [`Shape::patches`](crate::shapes::Shape::patches) order), each sample;
    /// empty for a patch not planned on.
    rows: Vec<Vec<BoundarySample>>,
    /// The largest `|n̂_bᵀp_b| + |n̂_b⊥ᵀp_b|` of any sample (m): the scale of the body-frame
    /// products in [`ScanFrame`]'s margin.
    extent: f64,
    /// Per joint, the directions `(unit(hi), unit(lo))` bounding the angles outside its range
    /// (the arc from `hi` counter-clockwise to `lo`), where that arc is narrower than π
    /// ([`SwingTimeTest`]); `None` otherwise.
    joint_arcs: [Option<(Vec2, Vec2)>; 2],
}

/// One boundary sample: its parameter, body-frame point and normal, and the two body-frame
/// products [`ScanFrame::rejection`] needs (fixed for a plan, like the point).
#[derive(Debug, Clone, Copy, PartialEq)]
struct BoundarySample {
    /// Contact parameter.
    s: f64,
    /// The body-frame boundary point at `s`.
    boundary: BoundaryPoint,
    /// `n̂_bᵀp_b` (m): the point along its own normal, body frame.
    along: f64,
    /// `n̂_b⊥ᵀp_b` (m): the point across its normal, body frame.
    across: f64,
}

impl BoundarySample {
    fn new(s: f64, boundary: BoundaryPoint) -> Self {
        let (p, n) = (boundary.point, boundary.normal);
        BoundarySample {
            s,
            boundary,
            along: n.dot(&p),
            across: crate::math::perp(n).dot(&p),
        }
    }
}

impl BoundarySamples {
    /// The samples of `problem`'s object at its sampling density.
    pub fn new(problem: &Problem) -> Self {
        let s = &problem.settings;
        let density = SamplingDensity {
            smooth: s.boundary_samples,
            per_edge: s.edge_samples,
            per_vertex: s.normals_per_vertex,
        };
        let rows = problem
            .object
            .shape
            .as_shape()
            .patches()
            .iter()
            .map(|patch| {
                if uses_patch(&problem.settings, patch) {
                    let samples = patch.samples(&density);
                    samples
                        .into_iter()
                        .map(|s| BoundarySample::new(s, patch.eval(s)))
                        .collect()
                } else {
                    Vec::new()
                }
            })
            .collect::<Vec<Vec<BoundarySample>>>();
        let extent = rows
            .iter()
            .flatten()
            .fold(0.0_f64, |m, b| m.max(b.along.abs() + b.across.abs()));
        let arm = &problem.arm;
        let arc = |[lo, hi]: [f64; 2]| {
            let width = hi - lo;
            (width > std::f64::consts::PI && width < std::f64::consts::TAU)
                .then(|| (crate::math::unit(hi), crate::math::unit(lo)))
        };
        BoundarySamples {
            rows,
            extent,
            joint_arcs: [arc(arm.theta1_range), arc(arm.theta2_range)],
        }
    }
}

/// Whether a patch takes part in planning ([`PlannerSettings::edge_contacts`]).
fn uses_patch(settings: &PlannerSettings, patch: &Patch) -> bool {
    settings.edge_contacts || !matches!(patch, Patch::Edge { .. })
}

/// One evaluated sample of a patch.
#[derive(Debug, Clone)]
struct Sample {
    /// Contact parameter.
    s: f64,
    /// The body-frame boundary point at `s`.
    boundary: BoundaryPoint,
    /// The furthest stage per IK branch.
    stages: [Stage; 2],
    /// The candidates that passed the task condition.
    candidates: Vec<Candidate>,
    /// Whether the candidates were evaluated with the displacement prefilter.
    prefiltered: bool,
}

impl Sample {
    /// Whether the prefilter dropped a pose here: evaluating without it gives more candidates.
    fn incomplete(&self) -> bool {
        self.prefiltered && self.stages.contains(&Stage::SwingTime)
    }
}

/// Room a warm planner reserves per sample for its candidates ([`Workspace::reserve`]): two IK
/// branches with two task roots each (the ballistic task's most), so that a sample slot never
/// grows in a warm plan. A cold plan reserves nothing (most samples have no candidate).
const CANDIDATES_PER_SAMPLE: usize = 4;

impl Default for Sample {
    fn default() -> Self {
        let zero = Vec2::zeros();
        Sample {
            s: 0.0,
            boundary: BoundaryPoint {
                point: zero,
                normal: zero,
            },
            stages: [Stage::Reachability; 2],
            candidates: Vec::new(),
            prefiltered: false,
        }
    }
}

/// The samples of one patch, with a slot before and after them for the ends of an open patch
/// (added by the refinement): the row is `slots[first..end]`. The slots and their candidate
/// vectors are reused from plan to plan ([`Workspace`]).
#[derive(Debug, Clone, Default)]
struct SampleRow {
    slots: Vec<Sample>,
    first: usize,
    end: usize,
    /// Whether the slots between the end slots hold the boundary samples' parameters and
    /// points already (the boundary is fixed for a [`Workspace`], and only the end slots are
    /// ever rewritten), so that a scan of a reused row writes only what a hit time changes.
    interior_set: bool,
}

impl SampleRow {
    /// The samples in use.
    fn active(&self) -> &[Sample] {
        &self.slots[self.first..self.end]
    }
}

/// The evaluated samples of every patch at one hit time (empty rows for unused patches).
#[derive(Debug, Clone, Default)]
struct SampledRows {
    rows: Vec<SampleRow>,
    counts: StageCounts,
}

impl SampledRows {
    /// [`SampledRows::shape_for`], every slot with room for [`CANDIDATES_PER_SAMPLE`]
    /// candidates (a warm planner's buffers).
    fn reserve_for(&mut self, boundary: &BoundarySamples) {
        self.shape_for(boundary);
        for x in self.rows.iter_mut().flat_map(|r| r.slots.iter_mut()) {
            if x.candidates.capacity() < CANDIDATES_PER_SAMPLE {
                x.candidates.reserve_exact(CANDIDATES_PER_SAMPLE);
            }
        }
    }

    /// Give every patch of `boundary` its row of slots (no-op when they are there already).
    fn shape_for(&mut self, boundary: &BoundarySamples) {
        self.rows
            .resize_with(boundary.rows.len(), SampleRow::default);
        for (row, out_row) in boundary.rows.iter().zip(self.rows.iter_mut()) {
            let n = row.len();
            if out_row.slots.len() != n + 2 {
                out_row.slots.resize_with(n + 2, Sample::default);
                out_row.interior_set = false;
            }
        }
    }
}

/// What is fixed at one hit time.
#[derive(Debug, Clone)]
pub struct HitTime<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// Absolute hit time (s).
    pub hit_time: f64,
    /// Object state at the hit time.
    pub object: ObjectState,
    /// `τ_max − τ_p` (s).
    pub time_available: f64,
    /// The arm's commanded state at `now + τ_p`, when a plan takes effect
    /// ([`Problem::arm_start`]).
    pub start: ArmStart,
    /// `R(angle)` of the object at the hit time.
    rotation: Matrix2<f64>,
    /// The launch velocities through the target under drag, built when first needed
    /// ([`crate::reach`]).
    reach: crate::reach::ReachCache,
    /// The order to sweep the cubic forms of the next feasible θ̇₁ set at this hit time in: the
    /// forms that cut the last one first ([`SwingProblem::feasible_set_ordered`]; only the
    /// work depends on it, not the set).
    form_hint: std::cell::Cell<SweepOrder>,
    /// Set by the scan (with the prefilter, from rest) while it samples: the closed forms by
    /// which [`HitTime::evaluate_branch`] finds a pose out of time before taking its angles.
    swing_time_test: std::cell::Cell<Option<SwingTimeTest>>,
}

/// The scan's test that a pose certainly passes the joint ranges and certainly fails the
/// displacement prefilter (from rest), from its link directions alone: each angle's direction
/// against its range's outside arc ([`BoundarySamples::joint_arcs`]; inside the range exactly
/// where it is strictly clockwise of `unit(hi)` or counter-clockwise of `unit(lo)`, the arc
/// being narrower than π), and the circular distance from the start angle above
/// [`max_displacement`](crate::motion::max_displacement) `M` where `cos` of it is below
/// `cos M`, each by [`SWING_TIME_ROOM`]. Then the stage is [`Stage::SwingTime`], as IK and the
/// prefilter give, without the two `atan2` of the angles.
#[derive(Debug, Clone, Copy)]
struct SwingTimeTest {
    joint_arcs: [(Vec2, Vec2); 2],
    /// `unit(θ_k⁰)`.
    start: [Vec2; 2],
    /// `cos M_k`, or −2 where `M_k ≥ π` (no direction is further).
    cos_reach: [f64; 2],
}

/// IK for the scan: `None` where [`SwingTimeTest::out_of_time`] settles the pose as out of time
/// before its angles are taken, else [`ArmParams::inverse_kinematics`]'s answer.
#[inline(never)]
fn scan_pose(
    arm: &ArmParams,
    at: &Contact,
    test: &SwingTimeTest,
) -> Option<Result<IkSolution, IkFailure>> {
    match arm.pose_directions(at.point, at.normal, at.branch) {
        Ok(d) if test.out_of_time(&d) => None,
        Ok(d) => Some(arm.pose_angles(d)),
        Err(e) => Some(Err(e)),
    }
}

/// Room (of unit vectors' cross and dot products, whose rounding is ~1e-16) by which
/// [`SwingTimeTest`] must be certain.
const SWING_TIME_ROOM: f64 = 1e-9;

impl SwingTimeTest {
    fn new(ctx: &HitTime, boundary: &BoundarySamples) -> Option<Self> {
        let [Some(arc1), Some(arc2)] = boundary.joint_arcs else {
            return None;
        };
        if !ctx.start.is_at_rest() {
            return None;
        }
        let arm = &ctx.problem.arm;
        let reach = |k: usize| {
            let m = crate::motion::max_displacement(
                ctx.time_available,
                arm.velocity_limits[k],
                arm.acceleration_limits[k],
            );
            if m < std::f64::consts::PI {
                m.cos()
            } else {
                -2.0
            }
        };
        Some(SwingTimeTest {
            joint_arcs: [arc1, arc2],
            start: ctx.start.theta.map(crate::math::unit),
            cos_reach: [reach(0), reach(1)],
        })
    }

    /// Whether the pose of `d` certainly lies in Θ₁ × Θ₂ and certainly cannot be reached from
    /// rest in time.
    #[inline(always)]
    fn out_of_time(&self, d: &crate::arm::PoseDirections) -> bool {
        use crate::math::cross;
        let w1 = d.l1_hat;
        // θ₂ is the angle from l̂₁ to l̂₂ (eq. (21)).
        let w2 = Vec2::new(w1.dot(&d.l2_hat), cross(w1, d.l2_hat));
        let inside = |(hi, lo): (Vec2, Vec2), w: Vec2| {
            cross(hi, w) < -SWING_TIME_ROOM || cross(w, lo) < -SWING_TIME_ROOM
        };
        inside(self.joint_arcs[0], w1)
            && inside(self.joint_arcs[1], w2)
            && (w1.dot(&self.start[0]) < self.cos_reach[0] - SWING_TIME_ROOM
                || w2.dot(&self.start[1]) < self.cos_reach[1] - SWING_TIME_ROOM)
    }
}

impl<'a> HitTime<'a> {
    /// The hit-time context for an object in `state` at time `now`, planning starting at `now`.
    pub fn new(problem: &'a Problem, state: &ObjectState, now: f64, hit_time: f64) -> Self {
        let object = state.after(hit_time - now, problem.gravity);
        let effect = now + problem.settings.planning_latency;
        let start = match &problem.arm_start {
            Some(start) => start.coast_to(effect),
            None => ArmStart::at_rest(problem.arm.initial_angles, effect),
        };
        HitTime {
            problem,
            hit_time,
            object,
            time_available: hit_time - now - problem.settings.planning_latency,
            start,
            rotation: rotation(object.angle),
            reach: crate::reach::ReachCache::default(),
            form_hint: std::cell::Cell::new(SweepOrder::default()),
            swing_time_test: std::cell::Cell::new(None),
        }
    }

    /// Whether a patch takes part in planning ([`PlannerSettings::edge_contacts`]).
    pub fn uses_patch(&self, patch: &Patch) -> bool {
        uses_patch(&self.problem.settings, patch)
    }

    /// World contact point and normal for a boundary parameter.
    pub fn contact(&self, patch: &Patch, s: f64) -> (Vec2, Vec2) {
        self.world(patch.eval(s))
    }

    /// A body-frame boundary point in the world at the hit time.
    fn world(&self, b: BoundaryPoint) -> (Vec2, Vec2) {
        (
            self.object.position + self.rotation * b.point,
            self.rotation * b.normal,
        )
    }

    /// Whether the object can touch the bat at all (a bounding-circle test).
    pub fn in_reach(&self) -> bool {
        let arm = &self.problem.arm;
        let reach =
            arm.l1 + arm.l2 + arm.lb + self.problem.object.shape.as_shape().bounding_radius();
        self.object.position.norm() <= reach && self.time_available > 0.0
    }

    /// Evaluate all IK branches and task roots at one contact parameter; returns the furthest
    /// stage per branch and the candidates that passed the task condition.
    pub fn evaluate(&self, patch_index: usize, s: f64) -> ([Stage; 2], Vec<Candidate>) {
        self.evaluate_with(patch_index, s, true)
    }

    /// As [`HitTime::evaluate`]; with `prefilter` false, poses that cannot cover their
    /// displacement in time still yield (infeasible) candidates, whose
    /// [`SwingProblem::margin`] then tells how far from feasible they are. The stages are the
    /// same either way.
    pub fn evaluate_with(
        &self,
        patch_index: usize,
        s: f64,
        prefilter: bool,
    ) -> ([Stage; 2], Vec<Candidate>) {
        let patch = &self.problem.object.shape.as_shape().patches()[patch_index];
        let mut out = Vec::new();
        let stages =
            self.evaluate_boundary_into(patch_index, s, patch.eval(s), prefilter, &mut out);
        (stages, out)
    }

    /// [`HitTime::evaluate_with`] at a boundary point already evaluated, the candidates
    /// written into `out` (cleared first; its capacity is reused).
    fn evaluate_boundary_into(
        &self,
        patch_index: usize,
        s: f64,
        boundary: BoundaryPoint,
        prefilter: bool,
        out: &mut Vec<Candidate>,
    ) -> [Stage; 2] {
        let contact = self.world(boundary);
        out.clear();
        let mut stages = [Stage::Reachability; 2];
        let rejected = self.quick_pose_rejection(contact.0, contact.1);
        for (branch, stage) in stages.iter_mut().enumerate() {
            if let Some(st) = rejected[branch] {
                *stage = st;
                continue;
            }
            let at = Contact {
                patch: patch_index,
                parameter: s,
                point: contact.0,
                normal: contact.1,
                branch,
            };
            *stage = self.evaluate_branch(&at, prefilter, None, &mut |c| out.push(c));
        }
        stages
    }

    /// The stage at which IK (eq. (20)) stops each branch for the contact `(p, n)`, when that
    /// is certain from closed forms shared by both branches: (19) `|n̂ᵀp| > l₁`, or (18) with
    /// the contact's distance along link 2 `a = f(t ± S)` (`t = n̂⊥ᵀp`, `S = l₁ sin β =
    /// √(l₁² − (n̂ᵀp)²)`, `f` the face's sign flip of (16); `+` for branch 0) outside the bat by
    /// more than [`POSE_PREFILTER_SLACK`]. `None` where IK must decide. Most samples stop here,
    /// so the scan skips IK for them.
    fn quick_pose_rejection(&self, p: Vec2, n: Vec2) -> [Option<Stage>; 2] {
        let arm = &self.problem.arm;
        let np = n.dot(&p); // as in `ArmParams::inverse_kinematics`
        if np.abs() > arm.l1 {
            return [Some(Stage::Reachability); 2];
        }
        let f = -arm.face().sign();
        let t = crate::math::perp(n).dot(&p);
        let reach = (arm.l1 * arm.l1 - np * np).max(0.0).sqrt();
        let off = |a: f64| {
            (a <= arm.l2 - POSE_PREFILTER_SLACK || a > arm.l2 + arm.lb + POSE_PREFILTER_SLACK)
                .then_some(Stage::BatExtent)
        };
        [off(f * (t + reach)), off(f * (t - reach))]
    }

    /// The frictional task condition at one pose ([`crate::frictional_task`]): one candidate
    /// (root index 0) at the minimum-energy feasible point of the traced root curves.
    fn frictional_candidates(
        &self,
        at: &Contact,
        pose: IkSolution,
        only_root: Option<usize>,
        advance: &mut dyn FnMut(Stage),
        sink: &mut dyn FnMut(Candidate),
    ) {
        let problem = self.problem;
        let (arm, body) = (&problem.arm, &problem.object);
        let (p, n) = (at.point, at.normal);
        let object = ImpactObject {
            mass: body.mass,
            inertia: body.inertia,
            position: self.object.position,
            velocity: self.object.velocity,
            angular_velocity: self.object.angular_velocity,
        };
        let (w, _) = arm_contact(arm, pose.theta, [0.0, 0.0], &object, p, ImpactModel::Rigid);
        let jacobian = arm.contact_jacobian(pose.theta, p);
        let fp = FrictionalPose {
            arm,
            theta: pose.theta,
            mobility: w,
            jacobian,
            object_point_velocity: object.point_velocity(p),
            normal: n,
            r_o: p - self.object.position,
            mass_inertia: (body.mass, body.inertia),
            before: (self.object.velocity, self.object.angular_velocity),
            restitution_friction: (problem.restitution, problem.settings.friction),
            q: problem.target - self.object.position,
            gravity: problem.gravity,
            flight: (problem.settings.flight, body.aerodynamics),
            time_available: self.time_available,
            start: self.start,
            energy_model: problem.settings.energy_model,
            reach: Some(&self.reach),
        };
        let sol = fp.solve();
        if !sol.has_roots {
            return;
        }
        advance(Stage::TaskDirection);
        if !sol.within_limits {
            return;
        }
        advance(Stage::JointVelocity);
        let Some(best) = sol.optimum else { return };
        if only_root.is_some_and(|r| r != 0) {
            return;
        }
        advance(Stage::Feasible);
        let td = best.theta_dot;
        sink(Candidate {
            patch: at.patch,
            parameter: at.parameter,
            branch: at.branch,
            root: 0,
            point: p,
            normal: n,
            pose,
            normal_mobility: n.dot(&(w * n)),
            task: best.task,
            normal_batting_velocity: n.dot(&(jacobian * nalgebra::Vector2::new(td[0], td[1]))),
            swing: point_swing(arm, &self.start, pose.theta, td, self.time_available),
            intervals: FeasibleSet::from_slice(&sol.intervals),
            optimum: Some((td[0], best.energy)),
        });
    }

    /// The task roots under a drag or drag-and-Magnus flight ([`crate::aero_task`]) for the
    /// contact `(p, n)` at `pose`: speed changes up to the most the joint-velocity limits allow,
    /// `c_max = (1 + e)(|J₁ᵀn̂| θ̇₁max + |J₂ᵀn̂| θ̇₂max − v_on⁻)/(m_o n̂ᵀWn̂)` (inverting eq. (9)).
    fn aero_roots(&self, p: Vec2, n: Vec2, pose: &IkSolution) -> Vec<TaskRoot> {
        let problem = self.problem;
        let (arm, body) = (&problem.arm, &problem.object);
        let r_o = p - self.object.position;
        let w = object_mobility(body.mass, body.inertia, r_o)
            + arm_mobility(arm, pose.theta, p, problem.settings.impact_model);
        let v_on =
            n.dot(&(self.object.velocity + crate::math::perp(r_o) * self.object.angular_velocity));
        let j = arm.contact_jacobian(pose.theta, p).transpose() * n;
        let v_bn_max = j.x.abs() * arm.velocity_limits[0] + j.y.abs() * arm.velocity_limits[1];
        let c_max = (1.0 + problem.restitution) * (v_bn_max - v_on) / (body.mass * n.dot(&(w * n)));
        let flight = SpeedChangeFlight {
            aero: problem.settings.flight.aerodynamics(&body.aerodynamics),
            gravity: problem.gravity,
            q: problem.target - self.object.position,
            velocity_before: self.object.velocity,
            spin_before: self.object.angular_velocity,
            normal: n,
            spin_per_speed: body.mass * crate::math::cross(r_o, n) / body.inertia,
        };
        flight.roots(c_max)
    }

    /// The candidate for `key = (IK branch, task root)` at a contact parameter, evaluated
    /// without the displacement prefilter; only that branch and root are computed.
    pub(crate) fn candidate(&self, patch: usize, s: f64, key: Key) -> Option<Candidate> {
        let (point, normal) =
            self.contact(&self.problem.object.shape.as_shape().patches()[patch], s);
        let at = Contact {
            patch,
            parameter: s,
            point,
            normal,
            branch: key.0,
        };
        let mut found = None;
        self.evaluate_branch(&at, false, Some(key.1), &mut |c| found = Some(c));
        found
    }

    /// One IK branch at one contact: the pose (IK, eq. (20)), the displacement prefilter, the
    /// task condition and the swing. Returns the furthest stage; each candidate that passed
    /// the task condition (only task root `only_root`, if given) goes to `sink`.
    fn evaluate_branch(
        &self,
        at: &Contact,
        prefilter: bool,
        only_root: Option<usize>,
        sink: &mut dyn FnMut(Candidate),
    ) -> Stage {
        let arm = &self.problem.arm;
        let pose = match self.swing_time_test.get().filter(|_| prefilter) {
            Some(test) => match scan_pose(arm, at, &test) {
                Some(pose) => pose,
                None => return Stage::SwingTime,
            },
            None => arm.inverse_kinematics(at.point, at.normal, at.branch),
        };
        let pose = match pose {
            Ok(pose) => pose,
            Err(IkFailure::Unreachable) => return Stage::Reachability,
            Err(IkFailure::OffBat) => return Stage::BatExtent,
            Err(IkFailure::JointRange) => return Stage::JointRange,
        };
        let delta_theta = [
            pose.theta[0] - self.start.theta[0],
            pose.theta[1] - self.start.theta[1],
        ];
        let in_time = displacement_possible_from(
            delta_theta,
            self.start.theta_dot,
            self.time_available,
            arm.velocity_limits,
            arm.acceleration_limits,
        );
        if !in_time && prefilter {
            return Stage::SwingTime;
        }
        let mut stage = Stage::SwingTime;
        let mut advance = |to: Stage| {
            if in_time {
                stage = stage.max(to);
            }
        };
        advance(Stage::TaskDiscriminant);
        self.candidates_at_pose(at, pose, only_root, &mut advance, sink);
        stage
    }

    /// The task condition and the swing at one pose (the impact model's part of planning):
    /// every valid task root gives a required normal batting velocity, a velocity line, the
    /// exact feasible θ̇₁ set and its minimum-energy state. `advance` records the stages met.
    fn candidates_at_pose(
        &self,
        at: &Contact,
        pose: IkSolution,
        only_root: Option<usize>,
        advance: &mut dyn FnMut(Stage),
        sink: &mut dyn FnMut(Candidate),
    ) {
        let problem = self.problem;
        // At μ = 0 the frictional impulse is `(1 + e)` times the compression impulse along n̂
        // for every contact velocity (`friction::frictional_impulse`), so the root set is the
        // rigid model's velocity line: the same exact roots and feasible set, not the traced
        // curves (`frictional_task` module doc). The plan's outcome is still the frictional one.
        if problem.settings.impact_model == ImpactModel::Frictional
            && problem.settings.friction > 0.0
        {
            return self.frictional_candidates(at, pose, only_root, advance, sink);
        }
        let arm = &problem.arm;
        let (p, n) = (at.point, at.normal);
        let (ballistic, aero);
        let roots: &[TaskRoot] = match problem.settings.flight {
            FlightModel::Ballistic => {
                ballistic = task_root_set(
                    self.object.velocity,
                    n,
                    problem.target - self.object.position,
                    problem.gravity,
                );
                ballistic.as_slice()
            }
            _ => {
                aero = self.aero_roots(p, n, &pose);
                &aero
            }
        };
        if roots.is_empty() {
            return;
        }
        advance(Stage::TaskDirection);
        let impact = self.pose_impact(p, n, &pose);
        let normal_mobility = impact.normal_mobility;
        for (root_index, root) in roots.iter().enumerate() {
            if only_root.is_some_and(|r| r != root_index) {
                continue;
            }
            if !root.is_valid() || normal_mobility <= 0.0 {
                continue;
            }
            advance(Stage::JointVelocity);
            let Some((v_bn, line)) = impact.velocity_line(problem, root) else {
                continue;
            };
            let swing =
                SwingProblem::from_start(arm, &self.start, pose.theta, line, self.time_available);
            let (set, cut_last) = swing.feasible_set_ordered(self.form_hint.get());
            self.form_hint.set(cut_last);
            let optimum = if set.is_empty() {
                None
            } else {
                let quadratic = EnergyQuadratic::new(
                    arm,
                    pose.theta,
                    line,
                    problem.gravity,
                    problem.settings.energy_model,
                );
                set.as_slice()
                    .iter()
                    .map(|iv| quadratic.minimize(*iv, FEASIBILITY_MARGIN))
                    .filter(|(x, _)| swing.is_feasible(*x))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
            };
            if optimum.is_some() {
                advance(Stage::Feasible);
            }
            sink(Candidate {
                patch: at.patch,
                parameter: at.parameter,
                branch: at.branch,
                root: root_index,
                point: p,
                normal: n,
                pose,
                normal_mobility,
                task: *root,
                normal_batting_velocity: v_bn,
                swing,
                intervals: set,
                optimum,
            });
        }
    }

    /// What the impact needs of a pose at the contact `(p, n)`: `n̂ᵀWn̂`, the object's normal
    /// velocity and the normal row of the contact Jacobian.
    fn pose_impact(&self, p: Vec2, n: Vec2, pose: &IkSolution) -> PoseImpact {
        let problem = self.problem;
        let r_o = p - self.object.position;
        let w = object_mobility(problem.object.mass, problem.object.inertia, r_o)
            + arm_mobility(&problem.arm, pose.theta, p, problem.settings.impact_model);
        PoseImpact {
            normal_mobility: n.dot(&(w * n)),
            object_normal_velocity: n.dot(
                &(self.object.velocity + crate::math::perp(r_o) * self.object.angular_velocity),
            ),
            jacobian_row: problem.arm.contact_jacobian(pose.theta, p).transpose() * n,
        }
    }

    /// The contact point and normal at `s` on `patch`, the pose of `key`'s IK branch
    /// (eqs. (20)-(21)) and `key`'s root of the task equation (13), or `None` where either
    /// does not exist: the first steps the existence-only predicates share.
    fn pose_and_root(
        &self,
        patch: usize,
        s: f64,
        key: Key,
    ) -> Option<(Vec2, Vec2, IkSolution, TaskRoot)> {
        let problem = self.problem;
        let (p, n) = self.contact(&problem.object.shape.as_shape().patches()[patch], s);
        let pose = problem.arm.inverse_kinematics(p, n, key.0).ok()?;
        let roots = task_root_set(
            self.object.velocity,
            n,
            problem.target - self.object.position,
            problem.gravity,
        );
        let root = *roots.as_slice().get(key.1)?;
        Some((p, n, pose, root))
    }

    /// Whether `key` has a candidate at the contact parameter `s` (the pose and the task
    /// condition hold, as [`HitTime::candidate`] would find, without its swing): an
    /// existence-only predicate for the bisection of where a key stops existing.
    fn key_exists(&self, patch: usize, s: f64, key: Key) -> bool {
        let problem = self.problem;
        if problem.settings.impact_model == ImpactModel::Frictional
            || problem.settings.flight != FlightModel::Ballistic
        {
            return self.candidate(patch, s, key).is_some();
        }
        let Some((p, n, pose, root)) = self.pose_and_root(patch, s, key) else {
            return false;
        };
        if !root.is_valid() {
            return false;
        }
        let impact = self.pose_impact(p, n, &pose);
        impact.normal_mobility > 0.0 && impact.velocity_line(problem, &root).is_some()
    }

    /// Where `key`'s IK branch has a pose at the contact parameter `s` (as
    /// [`ArmParams::inverse_kinematics`] decides, bit for bit), `Some` of its least slack: the
    /// reach (19) `l₁ − |n̂ᵀp|` and the contact's distance inside the bat (18) (m), and the joint
    /// angles' distances inside Θ₁ and Θ₂ (rad). It falls to zero, continuously, where the pose
    /// stops existing ([`RowRefiner::close_pose_end`]).
    fn pose_slack(&self, patch: usize, s: f64, key: Key) -> Option<f64> {
        let arm = &self.problem.arm;
        let (p, n) = self.contact(&self.problem.object.shape.as_shape().patches()[patch], s);
        let pose = arm
            .pose_angles(arm.pose_directions(p, n, key.0).ok()?)
            .ok()?;
        let a = pose.bat_distance;
        let [theta1, theta2] = pose.theta;
        let ([lo1, hi1], [lo2, hi2]) = (arm.theta1_range, arm.theta2_range);
        let slacks = [
            arm.l1 - n.dot(&p).abs(),
            a - arm.l2,
            arm.l2 + arm.lb - a,
            theta1 - lo1,
            hi1 - theta1,
            theta2 - lo2,
            hi2 - theta2,
        ];
        Some(slacks.into_iter().fold(f64::INFINITY, f64::min).max(0.0))
    }

    /// Whether `key` has a feasible state at the contact parameter `s`, as
    /// [`HitTime::candidate`]`(..).optimum.is_some()` would say, without building the
    /// candidate: an existence-only predicate for the search of a feasible range's end. Where
    /// feasible, `Some` of the widest θ̇₁ interval's width ([`feasible_width`], rad/s): a
    /// continuous slack that falls to zero where the range ends ([`RowRefiner::find_end`]).
    /// An interval of the θ̇₁ set whose two ends, each moved [`FEASIBILITY_MARGIN`] inward,
    /// are feasible holds the energy's minimiser between them (every constraint holds across
    /// a piece of the set), so the energy is built only where an interval is too narrow for
    /// that or an end fails.
    fn key_slack(&self, patch: usize, s: f64, key: Key) -> Option<f64> {
        self.key_slack_or_why(patch, s, key).ok()
    }

    /// [`HitTime::key_slack`], saying where infeasible whether the pose failed.
    fn key_slack_or_why(&self, patch: usize, s: f64, key: Key) -> Result<f64, NoSlack> {
        let problem = self.problem;
        if problem.settings.impact_model == ImpactModel::Frictional
            || problem.settings.flight != FlightModel::Ballistic
        {
            return self
                .candidate(patch, s, key)
                .filter(|c| c.optimum.is_some())
                .map(|c| feasible_width(&c.intervals))
                .ok_or(NoSlack::Infeasible);
        }
        let arm = &problem.arm;
        let (p, n) = self.contact(&problem.object.shape.as_shape().patches()[patch], s);
        let pose = arm
            .inverse_kinematics(p, n, key.0)
            .map_err(|_| NoSlack::NoPose)?;
        self.slack_at_pose(p, n, pose, key)
            .ok_or(NoSlack::Infeasible)
    }

    /// The rest of [`HitTime::key_slack`] at a pose of `key`'s IK branch.
    #[inline]
    fn slack_at_pose(&self, p: Vec2, n: Vec2, pose: IkSolution, key: Key) -> Option<f64> {
        let problem = self.problem;
        let arm = &problem.arm;
        let roots = task_root_set(
            self.object.velocity,
            n,
            problem.target - self.object.position,
            problem.gravity,
        );
        let root = *roots.as_slice().get(key.1)?;
        let impact = self.pose_impact(p, n, &pose);
        if !root.is_valid() || impact.normal_mobility <= 0.0 {
            return None;
        }
        let (_, line) = impact.velocity_line(problem, &root)?;
        let swing =
            SwingProblem::from_start(arm, &self.start, pose.theta, line, self.time_available);
        let (set, cut_last) = swing.feasible_set_ordered(self.form_hint.get());
        self.form_hint.set(cut_last);
        let m = FEASIBILITY_MARGIN;
        let clear = |iv: &Interval| {
            iv.hi - iv.lo > 2.0 * m && swing.is_feasible(iv.lo + m) && swing.is_feasible(iv.hi - m)
        };
        if set.is_empty() {
            return None;
        }
        let width = feasible_width(&set);
        if set.iter().any(clear) {
            return Some(width);
        }
        let quadratic = EnergyQuadratic::new(
            arm,
            pose.theta,
            line,
            problem.gravity,
            problem.settings.energy_model,
        );
        set.iter()
            .any(|iv| swing.is_feasible(quadratic.minimize(*iv, m).0))
            .then_some(width)
    }

    /// Evaluate every sample of every patch (from the plan's shared `boundary`) into `out`,
    /// reusing its rows, slots and candidate vectors.
    fn sample_rows_into(&self, boundary: &BoundarySamples, prefilter: bool, out: &mut SampledRows) {
        out.shape_for(boundary);
        let frame = ScanFrame::new(self, boundary);
        if prefilter {
            self.swing_time_test.set(SwingTimeTest::new(self, boundary));
        }
        let mut counts = [0; Stage::ALL.len()];
        for (pi, (row, out_row)) in boundary.rows.iter().zip(out.rows.iter_mut()).enumerate() {
            let n = row.len();
            out_row.first = 1;
            out_row.end = n + 1;
            let set = out_row.interior_set;
            for (b, x) in row.iter().zip(out_row.slots[1..n + 1].iter_mut()) {
                if !set {
                    x.s = b.s;
                    x.boundary = b.boundary;
                }
                x.prefiltered = prefilter;
                let stages = match frame.rejection(b) {
                    Some(stages) => {
                        x.candidates.clear();
                        stages
                    }
                    None => self.evaluate_boundary_into(
                        pi,
                        b.s,
                        b.boundary,
                        prefilter,
                        &mut x.candidates,
                    ),
                };
                x.stages = stages;
                counts[stages[0] as usize] += 1;
                counts[stages[1] as usize] += 1;
            }
            out_row.interior_set = true;
        }
        out.counts = StageCounts { counts };
        self.swing_time_test.set(None);
    }

    /// Sample every patch; returns the candidates per patch and sample, and the stage counts.
    pub fn sample(&self) -> (Vec<SampledPatch>, StageCounts) {
        let mut sampled = SampledRows::default();
        self.sample_rows_into(&BoundarySamples::new(self.problem), true, &mut sampled);
        let all = sampled
            .rows
            .into_iter()
            .map(|row| {
                let (first, end) = (row.first, row.end);
                row.slots
                    .into_iter()
                    .skip(first)
                    .take(end - first)
                    .map(|x| (x.s, x.candidates))
                    .collect()
            })
            .collect();
        (all, sampled.counts)
    }

    /// Sample, then refine; the minimum-energy feasible candidate and the stage counts.
    ///
    /// Per patch and per key (IK branch, task root), on top of the samples:
    /// * the ends of every run of feasible samples are found by bisection on the contact
    ///   parameter (the optimum usually sits at such an end), and the energy is minimised by
    ///   golden section around the run's best sample;
    /// * between infeasible samples, the feasibility margin ([`SwingProblem::margin`]) is
    ///   climbed by golden section where it peaks near zero, so feasible ranges narrower than
    ///   the sampling step are found too, then refined as above.
    ///
    /// A polygon's vertex cones are also evaluated at their ends.
    pub fn optimize(&self) -> (Option<Candidate>, StageCounts) {
        let mut sampled = SampledRows::default();
        self.sample_rows_into(&BoundarySamples::new(self.problem), false, &mut sampled);
        self.refine_rows(
            &mut sampled,
            &Deadline::none(),
            &mut RefineScratch::default(),
        )
    }

    /// [`HitTime::optimize`] from samples already evaluated (the scan's, at the same hit
    /// time): samples where the prefilter dropped a pose are evaluated again without it.
    fn refine_rows(
        &self,
        sampled: &mut SampledRows,
        deadline: &Deadline,
        scratch: &mut RefineScratch,
    ) -> (Option<Candidate>, StageCounts) {
        let patches = self.problem.object.shape.as_shape().patches();
        let mut best: Option<Candidate> = None;
        for (pi, patch) in patches.iter().enumerate() {
            if !self.uses_patch(patch) {
                continue;
            }
            let row = &mut sampled.rows[pi];
            let (first, end) = (row.first, row.end);
            for x in row.slots[first..end].iter_mut().filter(|x| x.incomplete()) {
                self.evaluate_boundary_into(pi, x.s, x.boundary, false, &mut x.candidates);
                x.prefiltered = false;
            }
            let (lo, hi, periodic) = patch.parameter_range();
            if !periodic && first < end {
                let end_sample = |slot: &mut Sample, s: f64| {
                    let boundary = patch.eval(s);
                    slot.stages =
                        self.evaluate_boundary_into(pi, s, boundary, false, &mut slot.candidates);
                    slot.s = s;
                    slot.boundary = boundary;
                    slot.prefiltered = false;
                };
                if first == 1 && row.slots[first].s > lo {
                    end_sample(&mut row.slots[0], lo);
                    row.first = 0;
                }
                if end + 1 == row.slots.len() && row.slots[end - 1].s < hi {
                    end_sample(&mut row.slots[end], hi);
                    row.end = end + 1;
                }
            }
            let RefineScratch { keys, values } = scratch;
            keys.clear();
            for c in row.active().iter().flat_map(|x| x.candidates.iter()) {
                if !keys.contains(&(c.branch, c.root)) {
                    keys.push((c.branch, c.root));
                }
            }
            keys.sort_unstable();
            let refiner = RowRefiner {
                ctx: self,
                patch: pi,
                row: row.active(),
                period: if periodic { Some(hi - lo) } else { None },
                tolerance: self.problem.settings.refine_tolerance,
                deadline,
                evaluated: Default::default(),
                undo: PoseUndo::default(),
            };
            for &key in keys.iter() {
                if deadline.expired() {
                    break;
                }
                refiner.refine(key, &mut best, values);
            }
        }
        (best, sampled.counts.clone())
    }
}

impl HitTime<'_> {
    /// The least-energy feasible state of `key` on `patch` near the parameter `s`, within
    /// `half_width` (clipped to an open patch's range): from `s` itself if it is feasible,
    /// else from the first feasible parameter met climbing the margin; then both ends of its
    /// feasible range by bisection and the energy's minimum between them (as the refinement).
    pub(crate) fn refine_near(
        &self,
        patch: usize,
        s: f64,
        key: Key,
        half_width: f64,
    ) -> Option<Candidate> {
        let p = self.problem.object.shape.as_shape().patches().get(patch)?;
        let (lo, hi, periodic) = p.parameter_range();
        let (a, b) = if periodic {
            (s - half_width, s + half_width)
        } else {
            ((s - half_width).max(lo), (s + half_width).min(hi))
        };
        let deadline = Deadline::none();
        let refiner = RowRefiner {
            ctx: self,
            patch,
            row: &[],
            period: None,
            tolerance: self.problem.settings.refine_tolerance,
            deadline: &deadline,
            evaluated: Default::default(),
            undo: PoseUndo::default(),
        };
        let found = match refiner.feasible(s, key) {
            Some(_) => s,
            None => refiner.climb_margin(key, a, b)?,
        };
        let mut best = None;
        refiner.refine_range(key, found, a, b, &mut best);
        best
    }

    /// The sampling step of a patch's parameter (its range over its sample count).
    pub(crate) fn sample_step(&self, patch: usize) -> f64 {
        let s = &self.problem.settings;
        let density = SamplingDensity {
            smooth: s.boundary_samples,
            per_edge: s.edge_samples,
            per_vertex: s.normals_per_vertex,
        };
        match self.problem.object.shape.as_shape().patches().get(patch) {
            Some(p) => {
                let (lo, hi, _) = p.parameter_range();
                let count = match p {
                    Patch::EllipseArc { .. } => density.smooth,
                    Patch::Edge { .. } => density.per_edge,
                    Patch::Vertex { .. } => density.per_vertex,
                };
                (hi - lo) / count.max(1) as f64
            }
            None => 0.0,
        }
    }
}

/// The refinement's reusable buffers: the keys of a row and one key's value per sample
/// (an infeasible sample's margin filled in when first needed, [`RowRefiner::margin_at`]).
#[derive(Debug, Clone, Default)]
struct RefineScratch {
    keys: Vec<Key>,
    values: Vec<KeyValue>,
}

/// The impact's quantities at one pose ([`HitTime::pose_impact`]).
struct PoseImpact {
    /// `n̂ᵀWn̂` (1/kg).
    normal_mobility: f64,
    /// `v_on⁻`, the object's contact-point velocity along `n̂` (m/s).
    object_normal_velocity: f64,
    /// `Jᵀn̂` (m).
    jacobian_row: Vec2,
}

impl PoseImpact {
    /// The required normal batting velocity of a task root (eq. (9)) and its velocity line
    /// (`None` where `j₂ = 0`).
    fn velocity_line(&self, problem: &Problem, root: &TaskRoot) -> Option<(f64, VelocityLine)> {
        let v_bn = normal_batting_velocity(
            self.object_normal_velocity,
            root.speed_change,
            problem.object.mass,
            self.normal_mobility,
            problem.restitution,
        );
        let j = self.jacobian_row;
        VelocityLine::from_normal_jacobian([j.x, j.y], v_bn).map(|line| (v_bn, line))
    }
}

/// Where a branch is evaluated: the contact and the IK branch.
struct Contact {
    patch: usize,
    parameter: f64,
    /// World contact point (m).
    point: Vec2,
    /// World contact normal, unit.
    normal: Vec2,
    /// IK branch of eq. (20).
    branch: usize,
}

/// A candidate's identity along a patch: (IK branch, task-root index).
pub(crate) type Key = (usize, usize);

/// What one key gives at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
enum KeyValue {
    /// No candidate: the pose or the task condition fails.
    Absent,
    /// A candidate without a feasible θ̇₁, with its feasibility margin (≤ 0).
    Infeasible(f64),
    /// A feasible candidate with its minimum energy (J).
    Feasible(f64),
}

/// A margin this far below zero at a peak (extrapolated) is not worth climbing: the margin is
/// dimensionless (slacks over their scale), and between samples it changes by a few hundredths
/// at most where feasible slivers hide (found on the regression cases of `tests/planner_properties.rs`).
const SLIVER_SEARCH_MARGIN: f64 = 0.05;

/// Cap on the halvings of one bisection of the contact parameter: 80 halvings shrink any
/// parameter bracket (at most 2π) below 1e-23, past [`MIN_REFINE_TOLERANCE`] and the float
/// spacing; the cap only guards unvalidated settings.
const MAX_BISECTIONS: usize = 80;

/// The margin given to "no candidate" while climbing: far below any real margin.
const ABSENT_MARGIN: f64 = -1e3;

/// A feasible range's end is resolved to this fraction of the refine tolerance: where the
/// least energy sits at an end (every built-in scenario), the energy's slope there is tens of
/// J/rad (paper-ellipse: 62 J/rad), so an end 1e-9 rad inside would cost up to 6e-8 J; to 1e-12
/// rad it costs under 1e-10 J. The secant steps of [`RowRefiner::find_end`] get there in a few
/// evaluations; only where they fail does it take ten more halvings than the tolerance.
const END_TOLERANCE_FACTOR: f64 = 1e-3;

/// Cap on the steps of one end search ([`RowRefiner::find_end`]): twice the bisection's
/// [`MAX_BISECTIONS`]; its steps move `near` most of the way to the end or halve the bracket
/// past it, a handful in all where the slack is smooth (the built-in scenarios: 5-12).
const MAX_END_STEPS: usize = 2 * MAX_BISECTIONS;

/// The first fraction of the secant's estimated distance to a range's end that
/// [`RowRefiner::find_end`] stops short of it: the estimate's error is second order in the
/// distance, so from a sampling step away a few per cent (paper-ellipse: 1 %) .
const INITIAL_SHORT_FRACTION: f64 = 1.0 / 16.0;

/// How many points [`RowRefiner::replay_at_end`] evaluated for real it remembers: those the
/// golden section meets within a tolerance of the end, two or three at a time.
const REPLAY_MEMORY: usize = 8;

/// The least such fraction: the estimate is exact to rounding only very near the end.
const MIN_SHORT_FRACTION: f64 = 1.0 / 1024.0;

/// The width (rad/s) of the widest interval of a feasible θ̇₁ set (0 for an empty set): the
/// slack whose zero is a feasible range's end in the contact parameter.
fn feasible_width(set: &FeasibleSet) -> f64 {
    set.iter().fold(0.0, |w, iv| w.max(iv.hi - iv.lo))
}

/// One search for a feasible range's end ([`RowRefiner::find_end`]): the two innermost feasible
/// points with their slack, the nearest infeasible parameter and the step's state.
///
/// Each step is the secant's zero through the two feasible points nearest the end (regula
/// falsi on the feasible side, where the slack is known), kept a quarter tolerance inside
/// the bracket; a secant pointing past the known infeasible end steps a quarter tolerance
/// short of it instead, and a bracket that did not halve over two steps is halved.
#[derive(Debug, Clone, Copy)]
struct EndSearch {
    /// The feasible parameter nearest the end (rad or m, as the patch's parameter) and its
    /// slack (NaN where not known).
    near: (f64, f64),
    /// The feasible point met before `near`, once a step has been feasible.
    far: Option<(f64, f64)>,
    /// The infeasible parameter nearest the end.
    outside: f64,
    /// The fraction of the estimated distance to the end left short of it: a quarter as
    /// large after a feasible step, four times after a step past the end (at most a halving).
    short: f64,
    /// Whether the slack jumps rather than vanishing: then the end is bisected to the jump
    /// tolerance alone (no cheap steps lead closer).
    jumps: bool,
    /// Whether `near` moved from where the search started.
    moved: bool,
    /// Whether the key has a pose at `outside`, where known.
    outside_pose: Option<bool>,
}

impl EndSearch {
    fn new(near: (f64, f64), outside: f64) -> Self {
        EndSearch {
            near,
            far: None,
            outside,
            short: INITIAL_SHORT_FRACTION,
            jumps: false,
            moved: false,
            outside_pose: None,
        }
    }

    /// Whether the key has a pose at `outside`: known, or as `check` finds.
    fn outside_has_pose(&self, check: impl FnOnce(f64) -> bool) -> bool {
        self.outside_pose.unwrap_or_else(|| check(self.outside))
    }

    /// [`Self::update`] from a [`HitTime::key_slack_or_why`].
    fn update_why(&mut self, guess: f64, slack: Result<f64, NoSlack>) {
        self.update(guess, slack.ok());
        if let Err(why) = slack {
            self.outside_pose = Some(why != NoSlack::NoPose);
        }
    }

    /// The next parameter to evaluate, `None` once the bracket is within `tolerance` (or
    /// `jump_tolerance` where the slack jumps) or cannot be split.
    #[inline]
    fn guess(&mut self, tolerance: f64, jump_tolerance: f64) -> Option<f64> {
        let inside = self.near.0;
        let outside = self.outside;
        let width = (outside - inside).abs();
        let mid = 0.5 * (inside + outside);
        let enough = if self.jumps {
            jump_tolerance
        } else {
            tolerance
        };
        if width <= enough || mid == inside || mid == outside {
            return None;
        }
        let toward = (outside - inside).signum();
        // The estimated distance from `near` to the slack's zero (secant through the two
        // feasible points nearest the end; the slack must fall toward the end).
        let near = self.near;
        let remaining = self.far.and_then(|(s2, w2)| {
            let (s1, w1) = near;
            if !(w1.is_finite() && w2.is_finite()) {
                return None;
            }
            // A slack not falling toward the end jumps there (below).
            self.jumps |= w2 <= w1;
            (w2 > w1).then(|| w1 * (s1 - s2).abs() / (w2 - w1))
        });
        let guess = match remaining {
            // Within half the tolerance of the end: close the bracket there.
            Some(r) if r < 0.5 * tolerance => inside + 0.5 * tolerance * toward,
            // The slack does not vanish within the bracket: it jumps to infeasible here
            // (the key stops existing, or the set empties at once), so bisect.
            Some(r) if r >= width => {
                self.jumps = true;
                mid
            }
            Some(r) => inside + (1.0 - self.short) * r * toward,
            None => mid,
        };
        Some(
            if (guess - inside) * toward > 0.0 && (outside - guess) * toward > 0.0 {
                guess
            } else {
                mid
            },
        )
    }

    /// Take the slack found at `guess` (`None`: infeasible).
    #[inline]
    fn update(&mut self, guess: f64, slack: Option<f64>) {
        match slack {
            Some(w) => {
                self.far = Some(self.near);
                self.near = (guess, w);
                self.moved = true;
                self.short = (0.25 * self.short).max(MIN_SHORT_FRACTION);
            }
            None => {
                self.outside = guess;
                self.outside_pose = None;
                self.short = (4.0 * self.short).min(0.5);
            }
        }
    }

    /// Steps until the bracket is closed ([`Self::guess`]), at most [`MAX_END_STEPS`].
    fn run(
        &mut self,
        tolerance: f64,
        jump_tolerance: f64,
        mut slack: impl FnMut(f64) -> Option<f64>,
    ) {
        for _ in 0..MAX_END_STEPS {
            let Some(guess) = self.guess(tolerance, jump_tolerance) else {
                break;
            };
            self.update(guess, slack(guess));
        }
    }
}

/// A feasible range's end found by [`RowRefiner::find_end`].
struct RunEnd {
    /// The feasible parameter at the end (rad or m, as the patch's parameter) and its energy (J).
    inside: Point,
    /// The infeasible parameter next to it, within the end's tolerance.
    outside: f64,
    /// The candidate at `inside`.
    candidate: Option<Candidate>,
    /// Whether the pose's end decided it ([`EndMode::PoseFirst`]).
    by_pose: PoseEnd,
}

/// What the pose's end did for a search in [`EndMode::PoseFirst`] ([`RowRefiner::close_pose_end`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PoseEnd {
    /// Not used: the pose exists at the infeasible end, or the width never jumped.
    Unused,
    /// The range ends where the pose does: the swing is feasible there and at
    /// [`POSE_END_CHECKS`] between it and the feasible side.
    Found,
    /// The pose's end is not shown to be the range's: the end is to be found as in
    /// [`EndMode::Swing`].
    Doubtful,
}

/// Where between the pose's end and the search's innermost feasible point the swing must be
/// feasible too for the pose's end to be taken as the range's ([`PoseEnd::Found`]), as
/// fractions of that interval: a range whose swing ends before the pose's, with a sliver
/// feasible again at the pose's end (seen on hexagon lab throws), fails one of them.
const POSE_END_CHECKS: [f64; 3] = [0.25, 0.5, 0.75];

/// Why [`HitTime::key_slack`] found no feasible state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NoSlack {
    /// The key's IK branch has no pose ([`ArmParams::inverse_kinematics`]).
    NoPose,
    /// The pose exists; the task condition or the swing fails (or the model's full
    /// evaluation says infeasible).
    Infeasible,
}

/// A sample of a row as [`RowRefiner::refine`] meets it.
struct SampleAround {
    /// The sample's index in the row (a closed patch's indices wrap).
    j: isize,
    /// Its parameter (rad or m, as the patch's parameter).
    s: f64,
    /// The left and right neighbours' values for the key and their parameters (`None` past
    /// an open patch's end).
    neighbours: [(KeyValue, Option<f64>); 2],
}

/// How [`RowRefiner::find_end`] searches a feasible range's end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EndMode {
    /// Secant steps on the feasible set's width, bisecting where it jumps.
    Swing,
    /// As `Swing`, but where the width jumps and the pose fails at the infeasible end, the
    /// pose's end first, IK alone ([`RowRefiner::close_pose_end`]).
    PoseFirst,
}

/// A run's best sample and what the refinement knows around it ([`RowRefiner::replay_at_end`]).
struct RunAround<'c> {
    /// The sample's neighbours' parameters (the sample's own at an open patch's end).
    bracket: (f64, f64),
    /// The sample's parameter and energy (J).
    sample: Point,
    sample_candidate: Option<&'c Candidate>,
    /// Each side's feasible end of the bracket: a feasible neighbour, the run's end, or the
    /// sample (at an open patch's end), with its energy (J).
    sides: [Point; 2],
    /// Where a side is the run's end, the infeasible parameter next to it.
    outside: [Option<f64>; 2],
}

/// What [`RowRefiner::replay_at_end`] knows of the parameter line around one run: where it
/// is feasible, where infeasible, and the latest points evaluated for real.
struct ReplayLine<'q, 'r, 'a> {
    refiner: &'q RowRefiner<'r, 'a>,
    key: Key,
    /// The side (0 low, 1 high) whose end holds the run's least energy.
    side: usize,
    /// Feasible on `[lo_in, hi_in]` (the run's extent).
    lo_in: f64,
    hi_in: f64,
    /// Infeasible outside `[lo_out, hi_out]` (±∞ where a side is not a range's end).
    lo_out: f64,
    hi_out: f64,
    /// Points evaluated for real (parameter, energy J), the latest REPLAY_MEMORY of them, and
    /// how many were recorded in all.
    known: std::cell::RefCell<([(f64, f64); REPLAY_MEMORY], usize)>,
}

impl<'q, 'r, 'a> ReplayLine<'q, 'r, 'a> {
    /// The line around `run`, whose end on `side` the replay covers.
    fn new(refiner: &'q RowRefiner<'r, 'a>, key: Key, run: &RunAround, side: usize) -> Self {
        // Feasible on [lo_in, hi_in], infeasible outside [lo_out, hi_out].
        let bounds = |j: usize| match run.outside[j] {
            Some(out) => (run.sides[j].0, out),
            None => (
                run.sides[j].0,
                run.sides[j].0 + f64::INFINITY * if j == 0 { -1.0 } else { 1.0 },
            ),
        };
        let ((lo_in, lo_out), (hi_in, hi_out)) = (bounds(0), bounds(1));
        ReplayLine {
            refiner,
            key,
            side,
            lo_in,
            hi_in,
            lo_out,
            hi_out,
            known: std::cell::RefCell::new(([(f64::NAN, 0.0); REPLAY_MEMORY], 0_usize)),
        }
    }

    /// The energy (J, `+∞` infeasible) at `x`, evaluated unless remembered.
    fn real(&self, x: f64) -> f64 {
        let (points, count) = &mut *self.known.borrow_mut();
        if let Some(&(_, e)) = points.iter().find(|p| p.0 == x) {
            return e;
        }
        let e = energy_of(self.refiner.feasible(x, self.key).as_ref());
        points[*count % REPLAY_MEMORY] = (x, e);
        *count += 1;
        e
    }

    /// Whether `x` lies in the run.
    fn in_run(&self, x: f64) -> bool {
        x >= self.lo_in && x <= self.hi_in
    }

    /// Whether `key` is feasible at `x`: outside the run the section meets other feasible
    /// ranges as the refinement would, evaluated, the existence-only predicate first
    /// ([`HitTime::key_slack`]).
    fn feasible(&self, x: f64) -> bool {
        if self.in_run(x) {
            return true;
        }
        let cached = self.known.borrow().0.iter().find(|p| p.0 == x).map(|p| p.1);
        if let Some(e) = cached {
            return e.is_finite();
        }
        let refiner = self.refiner;
        if (x <= self.lo_out || x >= self.hi_out)
            && refiner.ctx.key_slack(refiner.patch, x, self.key).is_none()
        {
            let (points, count) = &mut *self.known.borrow_mut();
            points[*count % REPLAY_MEMORY] = (x, f64::INFINITY);
            *count += 1;
            return false;
        }
        self.real(x).is_finite()
    }

    /// The refinement's golden section of the energy over the sample's bracket, most of its
    /// comparisons decided without evaluating: its answer, and its evaluated points with their
    /// feasibility as it records them.
    fn section(&self, run: &RunAround) -> (f64, Evaluated) {
        let (key, tolerance) = (self.key, self.refiner.tolerance);
        let section = std::cell::RefCell::new(Evaluated::default());
        let seen = |x: f64| {
            let mut section = section.borrow_mut();
            if !section.at[..section.len].iter().any(|p| p.0 == x) {
                section.record(x, key, self.feasible(x).then_some(f64::NAN));
            }
        };
        let le = |c: f64, d: f64| {
            seen(c);
            seen(d);
            match (self.feasible(c), self.feasible(d)) {
                (false, false) | (true, false) => true,
                (false, true) => false,
                (true, true) if self.in_run(c) && self.in_run(d) => {
                    let decided = if self.side == 0 {
                        (d >= self.lo_in + tolerance).then_some(true)
                    } else {
                        (c <= self.hi_in - tolerance).then_some(false)
                    };
                    decided.unwrap_or_else(|| self.real(c) <= self.real(d))
                }
                (true, true) => self.real(c) <= self.real(d),
            }
        };
        let s_best = golden_section_by(le, run.bracket.0, run.bracket.1, tolerance);
        (s_best, section.into_inner())
    }

    /// The refinement's bisection of the end, from the tightest bracket the section's points
    /// give: the candidate at its feasible answer, if any.
    fn bisect_end(&self, run: &RunAround, section: &Evaluated) -> Option<Candidate> {
        let (key, tolerance) = (self.key, self.refiner.tolerance);
        let s_out = if self.side == 0 {
            run.bracket.0
        } else {
            run.bracket.1
        };
        let ((narrow_inside, _), mut out) = section.narrow(key, run.sample.0, s_out);
        let mut at_inside = run
            .sample_candidate
            .filter(|_| narrow_inside == run.sample.0)
            .cloned();
        let mut inside = narrow_inside;
        for _ in 0..MAX_BISECTIONS {
            let mid = 0.5 * (inside + out);
            if (out - inside).abs() <= tolerance || mid == inside || mid == out {
                break;
            }
            if self.feasible(mid) {
                inside = mid;
                at_inside = None;
            } else {
                out = mid;
            }
        }
        at_inside.or_else(|| self.refiner.feasible(inside, key))
    }
}

/// A candidate's least energy (J), `+∞` for none or an infeasible one.
fn energy_of(c: Option<&Candidate>) -> f64 {
    c.and_then(|c| c.optimum.map(|o| o.1))
        .unwrap_or(f64::INFINITY)
}

/// Refinement of the samples of one patch.
struct RowRefiner<'r, 'a> {
    ctx: &'r HitTime<'a>,
    patch: usize,
    row: &'r [Sample],
    /// The parameter period of a closed patch.
    period: Option<f64>,
    tolerance: f64,
    deadline: &'r Deadline,
    /// The parameters whose feasibility this refiner has evaluated, latest last.
    evaluated: std::cell::RefCell<Evaluated>,
    /// What a run's refinement needs to find its ends again ([`RowRefiner::refine_run`]).
    undo: PoseUndo,
}

/// The evaluated points as they were when a run's refinement began
/// ([`RowRefiner::refine_run`]): a mark, and the points themselves once an end search in
/// [`EndMode::PoseFirst`] leaves the refinement's way ([`RowRefiner::close_pose_end`]).
#[derive(Debug, Default)]
struct PoseUndo {
    mark: std::cell::Cell<Option<EvaluatedMark>>,
    saved: std::cell::RefCell<Option<Evaluated>>,
}

impl PoseUndo {
    /// Put the saved points back into `evaluated`.
    fn restore(&self, evaluated: &std::cell::RefCell<Evaluated>) {
        if let Some(saved) = self.saved.borrow_mut().take() {
            *evaluated.borrow_mut() = saved;
        }
    }
}

/// How many evaluated parameters a [`RowRefiner`] remembers: an end search and an energy
/// minimisation take ~10 each, so 64 hold a run's whole refinement.
const EVALUATED_CAPACITY: usize = 64;

/// What one evaluation of a key at a contact parameter found: `Some` of the feasible set's
/// width ([`feasible_width`], rad/s; NaN where not computed) where feasible, `None` where not.
type Slack = Option<f64>;

/// The contact parameters (with their key) whose feasibility was evaluated while refining one
/// patch, newest overwriting oldest: a search of a feasible range's end starts from the
/// tightest bracket they give ([`Evaluated::narrow`]).
#[derive(Debug, Clone, Copy)]
struct Evaluated {
    at: [(f64, Key, Slack); EVALUATED_CAPACITY],
    len: usize,
    next: usize,
    /// How many points were recorded in all.
    count: usize,
}

impl Default for Evaluated {
    fn default() -> Self {
        Evaluated {
            at: [(0.0, (0, 0), None); EVALUATED_CAPACITY],
            len: 0,
            next: 0,
            count: 0,
        }
    }
}

/// Where an [`Evaluated`] stood ([`Evaluated::mark`]).
#[derive(Debug, Clone, Copy)]
struct EvaluatedMark {
    len: usize,
    next: usize,
    count: usize,
}

impl Evaluated {
    fn record(&mut self, s: f64, key: Key, slack: Slack) {
        self.at[self.next] = (s, key, slack);
        self.next = (self.next + 1) % EVALUATED_CAPACITY;
        self.len = (self.len + 1).min(EVALUATED_CAPACITY);
        self.count += 1;
    }

    fn mark(&self) -> EvaluatedMark {
        EvaluatedMark {
            len: self.len,
            next: self.next,
            count: self.count,
        }
    }

    /// These points as they were at `mark`, if no point recorded since overwrote one then.
    fn at_mark(&self, mark: EvaluatedMark) -> Option<Evaluated> {
        (self.count - mark.count <= EVALUATED_CAPACITY - mark.len).then_some(Evaluated {
            at: self.at,
            len: mark.len,
            next: mark.next,
            count: mark.count,
        })
    }

    /// A bracket `(inside, outside)` within the given one, `key` feasible at the first and
    /// infeasible at the second: the nearest known infeasible parameter to `inside`, and the
    /// known feasible one nearest to it on `inside`'s side (with its slack, if known).
    fn narrow(&self, key: Key, inside: f64, outside: f64) -> ((f64, Slack), f64) {
        let toward = outside - inside;
        let distance = |s: f64| (s - inside) * toward.signum();
        let (mut out_at, mut out_s) = (toward.abs(), outside);
        for &(s, k, slack) in &self.at[..self.len] {
            let d = distance(s);
            if k == key && slack.is_none() && d > 0.0 && d < out_at {
                (out_at, out_s) = (d, s);
            }
        }
        let (mut in_at, mut in_s) = (0.0, (inside, None));
        for &(s, k, slack) in &self.at[..self.len] {
            let d = distance(s);
            if k == key && slack.is_some() && d > in_at && d < out_at {
                (in_at, in_s) = (d, (s, slack));
            }
        }
        (in_s, out_s)
    }
}

impl RowRefiner<'_, '_> {
    /// The parameter of sample `j`, which may lie outside the row for a closed patch (unwrapped).
    fn param(&self, j: isize) -> Option<f64> {
        let n = self.row.len() as isize;
        if (0..n).contains(&j) {
            return Some(self.row[j as usize].s);
        }
        let period = self.period?;
        let turns = j.div_euclid(n) as f64;
        Some(self.row[j.rem_euclid(n) as usize].s + turns * period)
    }

    /// Index of sample `j` in the row (wrapped for a closed patch), if any.
    fn index(&self, j: isize) -> Option<usize> {
        let n = self.row.len() as isize;
        let index = if self.period.is_some() {
            j.rem_euclid(n)
        } else {
            j
        };
        (0..n).contains(&index).then_some(index as usize)
    }

    fn offer(c: Candidate, best: &mut Option<Candidate>) {
        let Some((_, e)) = c.optimum else { return };
        if best
            .as_ref()
            .and_then(|b| b.optimum)
            .is_none_or(|o| e < o.1)
        {
            *best = Some(c);
        }
    }

    fn feasible(&self, s: f64, key: Key) -> Option<Candidate> {
        let found = self
            .ctx
            .candidate(self.patch, s, key)
            .filter(|c| c.optimum.is_some());
        let slack = found.as_ref().map(|c| feasible_width(&c.intervals));
        self.evaluated.borrow_mut().record(s, key, slack);
        found
    }

    /// The end of a feasible range between a feasible `inside` and an infeasible `outside`
    /// parameter, from the tightest bracket already evaluated ([`Evaluated::narrow`]), to
    /// [`END_TOLERANCE_FACTOR`] of the tolerance, with its candidate and energy (`+∞` if the
    /// candidate is lost) and the infeasible parameter next to it. `at_inside` is the candidate
    /// at `inside` if the caller has it (a candidate is a function of the parameter and key, so
    /// it is not evaluated again).
    ///
    /// The feasible set's width ([`feasible_width`]) falls to zero at a swing's end, about
    /// linearly ([`EndSearch`]). Where it jumps instead and the pose itself fails at the
    /// bracket's infeasible end, the pose's end is found first, IK alone
    /// ([`Self::close_pose_end`]).
    fn find_end(
        &self,
        key: Key,
        inside: f64,
        outside: f64,
        at_inside: Option<Candidate>,
        mode: EndMode,
    ) -> RunEnd {
        let ((narrow_inside, narrow_slack), outside) =
            self.evaluated.borrow().narrow(key, inside, outside);
        let mut at_inside = at_inside.filter(|_| narrow_inside == inside);
        let slack_inside = at_inside
            .as_ref()
            .map(|c| feasible_width(&c.intervals))
            .or(narrow_slack);
        let mut search = EndSearch::new((narrow_inside, slack_inside.unwrap_or(f64::NAN)), outside);
        let tolerance = self.tolerance * END_TOLERANCE_FACTOR;
        let mut by_pose = PoseEnd::Unused;
        let mut pose_tried = mode == EndMode::Swing;
        for _ in 0..MAX_END_STEPS {
            let Some(guess) = search.guess(tolerance, self.tolerance) else {
                break;
            };
            if search.jumps && !pose_tried {
                pose_tried = true;
                by_pose = self.close_pose_end(key, &mut search, tolerance);
                match by_pose {
                    PoseEnd::Unused => {}
                    PoseEnd::Found => continue,
                    PoseEnd::Doubtful => {
                        return RunEnd {
                            inside: (search.near.0, f64::INFINITY),
                            outside: search.outside,
                            candidate: None,
                            by_pose,
                        }
                    }
                }
            }
            let slack = self.ctx.key_slack_or_why(self.patch, guess, key);
            self.evaluated.borrow_mut().record(guess, key, slack.ok());
            search.update_why(guess, slack);
        }
        if search.moved {
            at_inside = None;
        }
        let inside = search.near.0;
        let candidate = at_inside.or_else(|| self.feasible(inside, key));
        let energy = energy_of(candidate.as_ref());
        RunEnd {
            inside: (inside, energy),
            outside: search.outside,
            candidate,
            by_pose,
        }
    }

    /// Where `key`'s pose fails at the search's infeasible end (the range ends where IK does,
    /// (18)-(21), and the feasible set's width jumps there: a polygon's vertex cone), that end
    /// by an [`EndSearch`] on the pose's slack ([`HitTime::pose_slack`]), IK alone, to
    /// `tolerance`; then the swing at its inside point and at [`POSE_END_CHECKS`]: feasible at
    /// all, the search is closed there ([`PoseEnd::Found`]), else [`PoseEnd::Doubtful`].
    #[inline(never)]
    fn close_pose_end(&self, key: Key, search: &mut EndSearch, tolerance: f64) -> PoseEnd {
        let ctx = self.ctx;
        if search.outside_has_pose(|s| ctx.pose_slack(self.patch, s, key).is_some()) {
            return PoseEnd::Unused;
        }
        // From here the search leaves the refinement's way: keep what is needed to go back.
        let Some(mark) = self.undo.mark.get() else {
            return PoseEnd::Unused;
        };
        if self.undo.saved.borrow().is_none() {
            let Some(before) = self.evaluated.borrow().at_mark(mark) else {
                return PoseEnd::Unused;
            };
            *self.undo.saved.borrow_mut() = Some(before);
        }
        let Some(slack) = ctx.pose_slack(self.patch, search.near.0, key) else {
            return PoseEnd::Doubtful;
        };
        let mut pose = EndSearch::new((search.near.0, slack), search.outside);
        pose.run(tolerance, self.tolerance, |s| {
            let slack = ctx.pose_slack(self.patch, s, key);
            if slack.is_none() {
                // No pose, no candidate: infeasible for the later searches too.
                self.evaluated.borrow_mut().record(s, key, None);
            }
            slack
        });
        let end = pose.near.0;
        let feasible = |s: f64| {
            let slack = ctx.key_slack(self.patch, s, key);
            self.evaluated.borrow_mut().record(s, key, slack);
            slack
        };
        let inner = search.near.0;
        let Some(width) = pose.moved.then(|| feasible(end)).flatten() else {
            return PoseEnd::Doubtful;
        };
        if POSE_END_CHECKS
            .iter()
            .any(|f| feasible(end + f * (inner - end)).is_none())
        {
            return PoseEnd::Doubtful;
        }
        search.outside = pose.outside;
        search.update(end, Some(width));
        PoseEnd::Found
    }

    /// A feasible range found from one feasible parameter: both ends by [`Self::find_end`]
    /// towards the infeasible `a` and `b`, then the energy's minimum between the ends by
    /// golden section.
    fn refine_range(&self, key: Key, found: f64, a: f64, b: f64, best: &mut Option<Candidate>) {
        let at_found = self.feasible(found, key);
        if let Some(c) = &at_found {
            Self::offer(c.clone(), best);
        }
        let lo = self.find_end(key, found, a.min(b), at_found.clone(), EndMode::Swing);
        let hi = self.find_end(key, found, a.max(b), at_found, EndMode::Swing);
        let (lo_point, hi_point) = (lo.inside, hi.inside);
        for c in [lo.candidate, hi.candidate].into_iter().flatten() {
            Self::offer(c, best);
        }
        self.golden_energy(key, lo_point.0, hi_point.0, best);
    }

    /// Golden-section minimum of the energy on `[a, b]` (infeasible counts as +∞), offered:
    /// where [`Self::replay_at_end`] does not apply, the section evaluated in full.
    fn golden_energy(&self, key: Key, a: f64, b: f64, best: &mut Option<Candidate>) {
        if b <= a {
            return;
        }
        // The least-energy candidate met: the section's answer is one of its evaluated points,
        // usually this one, which then is not evaluated again.
        let mut least: Option<(f64, f64, Candidate)> = None;
        let energy = |s: f64| {
            let found = self.feasible(s, key);
            let e = energy_of(found.as_ref());
            if let Some(c) = found.filter(|_| least.as_ref().is_none_or(|l| e < l.1)) {
                least = Some((s, e, c));
            }
            e
        };
        let s_best = golden_section_min(energy, a, b, self.tolerance);
        let at_best = match least {
            Some((s, _, c)) if s == s_best => Some(c),
            _ => self.feasible(s_best, key),
        };
        if let Some(c) = at_best {
            Self::offer(c, best);
        }
    }

    /// Where the run's least energy is at one of its ends, the refinement's plan as a golden
    /// section of the energy over the sample's bracket followed by a bisection of that end (the
    /// planner's contract: the plan's numbers as that refinement gives them, energy to 1e-9 J),
    /// without evaluating most of their points: the end is known to [`END_TOLERANCE_FACTOR`] of
    /// the tolerance ([`Self::find_end`]), so a point's feasibility is known outside that
    /// sliver, and for a unimodal energy whose value a tolerance inside the end is above the
    /// end's, of two feasible points the one nearer the end is the lower unless both lie
    /// within that tolerance. Only the points not so decided, and the two answers, are
    /// evaluated. Offers both answers and returns the side (0 low, 1 high) it covered, or
    /// `None` where the least energy is not shown to be at exactly one end. Stages: the side
    /// ([`Self::replay_side`]), the section ([`ReplayLine::section`]), the end's bisection
    /// ([`ReplayLine::bisect_end`]).
    fn replay_at_end(
        &self,
        key: Key,
        run: &RunAround,
        best: &mut Option<Candidate>,
    ) -> Option<usize> {
        let k = self.replay_side(key, run)?;
        let line = ReplayLine::new(self, key, run, k);
        let (s_best, section) = line.section(run);
        if let Some(c) = self.feasible(s_best, key) {
            Self::offer(c, best);
        }
        if let Some(c) = line.bisect_end(run, &section) {
            Self::offer(c, best);
        }
        Some(k)
    }

    /// The side (0 low, 1 high) whose end the replay covers: the only side lower than the
    /// sample, a range's end, the energy a tolerance inside it not below the end's.
    fn replay_side(&self, key: Key, run: &RunAround) -> Option<usize> {
        let (s, e) = run.sample;
        // Exactly one side lower than the sample, and that side a range's end.
        let mut lower = (0..2).filter(|&k| run.sides[k].1 < e);
        let (Some(k), None) = (lower.next(), lower.next()) else {
            return None;
        };
        let end = run.sides[k];
        run.outside[k]?;
        let toward = (s - end.0).signum();
        let probe = end.0 + self.tolerance * toward;
        if (s - end.0).abs() <= self.tolerance
            || energy_of(self.feasible(probe, key).as_ref()) < end.1
        {
            return None;
        }
        Some(k)
    }

    /// The margin of sample `j` for `key`, computed on first use and kept in `values`
    /// (`Infeasible(NaN)` marks one not yet computed, [`classify_lazily`]).
    #[inline]
    fn margin_at(&self, key: Key, j: isize, values: &[std::cell::Cell<KeyValue>]) -> f64 {
        let Some(i) = self.index(j) else {
            return ABSENT_MARGIN;
        };
        match values[i].get() {
            KeyValue::Absent => ABSENT_MARGIN,
            KeyValue::Feasible(_) => 0.0,
            KeyValue::Infeasible(m) if !m.is_nan() => m,
            KeyValue::Infeasible(_) => self.compute_margin(key, i, values),
        }
    }

    /// The margin of sample `i` of the row for `key`, stored into `values[i]`.
    #[inline(never)]
    fn compute_margin(&self, key: Key, i: usize, values: &[std::cell::Cell<KeyValue>]) -> f64 {
        let c = self.row[i]
            .candidates
            .iter()
            .find(|c| (c.branch, c.root) == key);
        let m = match classify(c) {
            KeyValue::Infeasible(m) => m,
            KeyValue::Absent => ABSENT_MARGIN,
            KeyValue::Feasible(_) => 0.0,
        };
        values[i].set(KeyValue::Infeasible(m));
        m
    }

    /// Refine one key along the row; `values` is a reusable buffer.
    fn refine(&self, key: Key, best: &mut Option<Candidate>, values: &mut Vec<KeyValue>) {
        let n = self.row.len() as isize;
        // Classified once per sample; the margin (a few µs) only where a peak is looked for.
        values.clear();
        values.extend(
            self.row
                .iter()
                .map(|x| classify_lazily(x.candidates.iter().find(|c| (c.branch, c.root) == key))),
        );
        let values = std::cell::Cell::from_mut(&mut values[..]).as_slice_of_cells();
        let value_at = |j: isize| self.index(j).map_or(KeyValue::Absent, |i| values[i].get());
        for j in 0..n {
            if self.deadline.expired() {
                return;
            }
            let here = values[j as usize].get();
            let (Some(s), s_left, s_right) = (self.param(j), self.param(j - 1), self.param(j + 1))
            else {
                continue;
            };
            let at = SampleAround {
                j,
                s,
                neighbours: [(value_at(j - 1), s_left), (value_at(j + 1), s_right)],
            };
            match here {
                KeyValue::Feasible(e) => self.refine_run(key, &at, e, best),
                KeyValue::Infeasible(_) => {
                    if !self.refine_gap(key, &at, values, best) {
                        continue;
                    }
                }
                KeyValue::Absent => {}
            }
            // Where this key stops existing (IK or task condition), the other IK branch may
            // exist only in a sliver: at the reachability limit (19) the two branches of
            // eq. (20) merge. Look at every key just inside the existence boundary.
            if here != KeyValue::Absent {
                for (side, s_out) in at.neighbours {
                    if let (KeyValue::Absent, Some(s_out)) = (side, s_out) {
                        self.explore_existence_boundary(key, s, s_out, best);
                    }
                }
            }
        }
    }

    /// Each side of the bracket of feasible sample `at` (a feasible neighbour, the run's end
    /// found by [`Self::find_end`] in `mode`, or the sample itself at an open patch's end),
    /// with the run's ends found.
    fn run_sides(
        &self,
        key: Key,
        at: &SampleAround,
        e: f64,
        here: Option<&Candidate>,
        mode: EndMode,
    ) -> ([Point; 2], [Option<RunEnd>; 2]) {
        let mut sides = [(at.s, e); 2];
        let mut ends: [Option<RunEnd>; 2] = [None, None];
        for (k, (side, s_out)) in at.neighbours.into_iter().enumerate() {
            sides[k] = match (side, s_out) {
                (KeyValue::Feasible(f), Some(s_out)) => (s_out, f),
                (_, Some(s_out)) => {
                    let end = self.find_end(key, at.s, s_out, here.cloned(), mode);
                    let (inside, doubtful) = (end.inside, end.by_pose == PoseEnd::Doubtful);
                    ends[k] = Some(end);
                    if doubtful {
                        break; // found again in EndMode::Swing (Self::refine_run)
                    }
                    inside
                }
                (_, None) => (at.s, e),
            };
        }
        (sides, ends)
    }

    /// [`Self::run_sides`] again in [`EndMode::Swing`], from the evaluated points as they were
    /// before the first search ([`PoseUndo`]).
    #[cold]
    #[inline(never)]
    fn run_sides_again(
        &self,
        key: Key,
        at: &SampleAround,
        e: f64,
        here: Option<&Candidate>,
    ) -> ([Point; 2], [Option<RunEnd>; 2]) {
        self.undo.restore(&self.evaluated);
        self.run_sides(key, at, e, here, EndMode::Swing)
    }

    /// A feasible sample `at` of energy `e` (J): the ends of its feasible run and, where no
    /// feasible neighbour is lower, the energy's minimum between its neighbours
    /// ([`Self::replay_at_end`] or [`Self::golden_energy`]).
    ///
    /// Where the replay is tried, the ends are first found pose first ([`EndMode::PoseFirst`]):
    /// the replay's answer does not depend on where within its tolerance an end lies. If it
    /// does not apply after all and an end was found so, the ends are found again as the
    /// refinement always has ([`EndMode::Swing`], from the same evaluated points), because
    /// then an end's own candidate may be the answer.
    fn refine_run(&self, key: Key, at: &SampleAround, e: f64, best: &mut Option<Candidate>) {
        let s = at.s;
        let here = self.row[at.j as usize]
            .candidates
            .iter()
            .find(|c| (c.branch, c.root) == key);
        if let Some(c) = here {
            Self::offer(c.clone(), best);
        }
        let [(left, s_left), (right, s_right)] = at.neighbours;
        let better = |v: KeyValue| matches!(v, KeyValue::Feasible(f) if f < e);
        let replay = !better(left) && !better(right);
        // Whether the key's IK branch has no pose at a neighbour without a candidate (its
        // stage is (19), (18) or the joint ranges).
        let no_pose = |k: usize| {
            let j = at.j + if k == 0 { -1 } else { 1 };
            at.neighbours[k].0 == KeyValue::Absent
                && self.index(j).is_some_and(|i| {
                    matches!(
                        self.row[i].stages.get(key.0),
                        Some(Stage::Reachability | Stage::BatExtent | Stage::JointRange)
                    )
                })
        };
        let mode = if replay && (no_pose(0) || no_pose(1)) {
            EndMode::PoseFirst
        } else {
            EndMode::Swing
        };
        self.undo
            .mark
            .set((mode == EndMode::PoseFirst).then(|| self.evaluated.borrow().mark()));
        let (mut sides, mut ends) = self.run_sides(key, at, e, here, mode);
        self.undo.mark.set(None);
        // Only a search that left the refinement's way saved the points (a copy of them is
        // made only where needed).
        let mut diverged = self.undo.saved.borrow().is_some();
        let by_pose = |ends: &[Option<RunEnd>; 2], found: PoseEnd| {
            ends.iter().flatten().any(|end| end.by_pose == found)
        };
        if diverged && by_pose(&ends, PoseEnd::Doubtful) {
            diverged = false;
            (sides, ends) = self.run_sides_again(key, at, e, here);
        }
        let mut covered = None;
        if replay {
            let bracket = (s_left.unwrap_or(s), s_right.unwrap_or(s));
            let around = |sides: [Point; 2], ends: &[Option<RunEnd>; 2]| RunAround {
                bracket,
                sample: (s, e),
                sample_candidate: here,
                sides,
                outside: [0, 1].map(|k| ends[k].as_ref().map(|end| end.outside)),
            };
            covered = self.replay_at_end(key, &around(sides, &ends), best);
            if diverged && covered.is_none() && by_pose(&ends, PoseEnd::Found) {
                diverged = false;
                (sides, ends) = self.run_sides_again(key, at, e, here);
                covered = self.replay_at_end(key, &around(sides, &ends), best);
            }
            if covered.is_none() {
                self.golden_energy(key, bracket.0, bracket.1, best);
            }
        }
        if diverged {
            *self.undo.saved.borrow_mut() = None;
        }
        for (k, end) in ends.into_iter().enumerate() {
            if let Some(c) = end.and_then(|end| end.candidate) {
                if covered != Some(k) {
                    Self::offer(c, best);
                }
            }
        }
    }

    /// An infeasible sample `at` between infeasible neighbours: where its feasibility margin
    /// peaks near zero, the margin is climbed and a feasible range found is refined. Whether
    /// the margin was climbed (else the key's existence boundary is not looked at either).
    #[inline]
    fn refine_gap(
        &self,
        key: Key,
        at: &SampleAround,
        values: &[std::cell::Cell<KeyValue>],
        best: &mut Option<Candidate>,
    ) -> bool {
        let (j, s) = (at.j, at.s);
        let [(left, s_left), (right, s_right)] = at.neighbours;
        if matches!(left, KeyValue::Feasible(_)) || matches!(right, KeyValue::Feasible(_)) {
            return false; // the feasible neighbour's bisection covers this gap
        }
        let m = self.margin_at(key, j, values);
        let (ml, mr) = (
            self.margin_at(key, j - 1, values),
            self.margin_at(key, j + 1, values),
        );
        if m < ml || m < mr {
            return false; // not a peak of the margin
        }
        let peak = match (left, right) {
            (KeyValue::Infeasible(_), KeyValue::Infeasible(_)) => {
                let curvature = 2.0 * m - ml - mr;
                if curvature > 0.0 {
                    m + (mr - ml).powi(2) / (8.0 * curvature)
                } else {
                    m
                }
            }
            (KeyValue::Infeasible(_), _) => m + (m - ml).max(0.0),
            (_, KeyValue::Infeasible(_)) => m + (m - mr).max(0.0),
            _ => m,
        };
        if peak < -SLIVER_SEARCH_MARGIN {
            return false;
        }
        let (a, b) = (s_left.unwrap_or(s), s_right.unwrap_or(s));
        if let Some(found) = self.climb_margin(key, a, b) {
            self.refine_range(key, found, a, b, best);
        }
        true
    }

    /// Bisect where `key` stops existing between `inside` and `outside`, then refine every
    /// other key found there.
    fn explore_existence_boundary(
        &self,
        key: Key,
        mut inside: f64,
        mut outside: f64,
        best: &mut Option<Candidate>,
    ) {
        let start = inside;
        for _ in 0..MAX_BISECTIONS {
            let mid = 0.5 * (inside + outside);
            if (outside - inside).abs() <= self.tolerance || mid == inside || mid == outside {
                break;
            }
            if self.ctx.key_exists(self.patch, mid, key) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        // Every candidate there, branch by branch (as `evaluate_with`, without collecting).
        let patches = self.ctx.problem.object.shape.as_shape().patches();
        let (point, normal) = self.ctx.contact(&patches[self.patch], inside);
        for branch in 0..2 {
            let at = Contact {
                patch: self.patch,
                parameter: inside,
                point,
                normal,
                branch,
            };
            self.ctx.evaluate_branch(&at, false, None, &mut |c| {
                let other = (c.branch, c.root);
                if other == key {
                    return;
                }
                if c.optimum.is_some() {
                    self.refine_range(other, inside, start, outside, best);
                } else if let Some(found) =
                    self.climb_margin(other, start.min(inside), start.max(inside))
                {
                    self.refine_range(other, found, start, inside, best);
                }
            });
        }
    }

    /// Climb the feasibility margin on `[a, b]`; the first feasible parameter met, if any.
    fn climb_margin(&self, key: Key, a: f64, b: f64) -> Option<f64> {
        if b <= a || !self.ctx.task_speed_possible_on(self.patch, a, b) {
            return None;
        }
        let found = std::cell::Cell::new(None);
        let objective = |s: f64| {
            if found.get().is_some() {
                return 1.0;
            }
            match classify(self.ctx.candidate(self.patch, s, key).as_ref()) {
                KeyValue::Feasible(_) => {
                    found.set(Some(s));
                    1.0
                }
                KeyValue::Infeasible(m) => m,
                KeyValue::Absent => ABSENT_MARGIN,
            }
        };
        let s = golden_section_max(objective, a, b, self.tolerance.max(1e-6 * (b - a)));
        found.get().or_else(|| self.feasible(s, key).map(|_| s))
    }
}

/// As [`classify`], with an infeasible candidate's margin left as NaN (to be computed).
fn classify_lazily(c: Option<&Candidate>) -> KeyValue {
    match c {
        None => KeyValue::Absent,
        Some(c) => match c.optimum {
            Some((_, e)) => KeyValue::Feasible(e),
            None => KeyValue::Infeasible(f64::NAN),
        },
    }
}

fn classify(c: Option<&Candidate>) -> KeyValue {
    match c {
        None => KeyValue::Absent,
        Some(c) => match c.optimum {
            Some((_, e)) => KeyValue::Feasible(e),
            None => KeyValue::Infeasible(c.swing.margin().min(0.0)),
        },
    }
}

/// What a frictional plan adds (JSON keys `friction`, `tangential_impulse`, `contact_end`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedFriction {
    /// Coulomb μ planned with.
    pub friction: f64,
    /// Tangential impulse on the object along `t̂ = n̂⊥` (N·s).
    pub tangential_impulse: f64,
    /// How the contact ended: slide, stick or reversal.
    pub contact_end: FinalContact,
}

/// A complete batting plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Impact model used for planning.
    pub impact_model: ImpactModel,
    /// Energy model minimised.
    pub energy_model: EnergyModel,
    /// The post-impact flight aimed.
    pub flight: FlightModel,
    /// The frictional impact's extras (`impact_model = Frictional`).
    pub friction: Option<PlannedFriction>,
    /// Absolute hit time (s).
    pub hit_time: f64,
    /// When the joints start their speed change, `hit_time − τ` (s); from rest, when they
    /// start moving.
    pub motion_start_time: f64,
    /// The arm's commanded state the swing takes over from, at the time the plan takes effect
    /// (`now + τ_p`): at rest at the initial angles unless [`Problem::arm_start`] says otherwise.
    pub start: ArmStart,
    /// Swing timings.
    pub timing: SwingTiming,
    /// Joint angles just before impact (rad).
    pub theta: [f64; 2],
    /// Joint velocities just before impact (rad/s).
    pub theta_dot: [f64; 2],
    /// Object state just before impact.
    pub object_at_impact: ObjectState,
    /// Contact point (m).
    pub contact_point: Vec2,
    /// Contact normal, unit, bat into object.
    pub contact_normal: Vec2,
    /// Contact distance `a` from J₂ along link 2 (m).
    pub bat_distance: f64,
    /// Striking face.
    pub face: Face,
    /// Index of the boundary patch of the contact.
    pub contact_patch: usize,
    /// Contact parameter on that patch (rad for arcs and vertex normals, edge fraction for edges).
    pub contact_parameter: f64,
    /// Kind of the contact: `smooth` (ellipse, circle), `vertex`, `edge` (the bat flush with a
    /// polygon edge) or `notch_edge` (flush with a hull edge across a concavity: the bat touches
    /// its two end vertices, and the contact point is their resultant).
    pub contact_kind: &'static str,
    /// The impact computed from the planned state with the planning impact model.
    pub impact: ImpactOutcome,
    /// Absolute time of the centre of mass's closest approach to the target (s).
    pub arrival_time: f64,
    /// Closest approach distance to the target under the planning model (m).
    pub miss_distance: f64,
    /// Energy of the arm and bat just before impact under `energy_model` (J).
    pub energy: f64,
    /// Feasible θ̇₁ intervals at the chosen pose (rad/s).
    pub feasible_theta1_dot: Vec<Interval>,
    /// Required normal batting velocity `v_bn⁻` (m/s).
    pub normal_batting_velocity: f64,
    /// Stage counts at the chosen hit time.
    pub counts: StageCounts,
    /// Hit times scanned.
    pub hit_times_scanned: usize,
    /// Whether the chosen hit time met [`PlannerSettings::min_feasible_states`].
    pub threshold_met: bool,
    /// Under a [`PlannerSettings::budget_us`]: whether the budget ran out, so that this is the
    /// best plan found in time rather than the planner's optimum. `None` without a budget.
    pub budget_exhausted: Option<bool>,
}

/// Why there is no plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Infeasibility {
    /// One line for a person.
    pub summary: String,
    /// Hit times scanned.
    pub hit_times_scanned: usize,
    /// Hit times at which the object was within the arm's reach.
    pub hit_times_in_reach: usize,
    /// Hit times in reach that the task-speed bound (planner/task_bound.rs) proved to have no
    /// feasible state, so that they were not sampled.
    pub hit_times_proven_infeasible: usize,
    /// Hit times in reach that were sampled (and are counted in `counts`), had no feasible
    /// sample, and were then proven to have no feasible state by the exact swing bound
    /// (planner/swing_bound.rs), so that they were not refined.
    pub hit_times_proven_after_sampling: usize,
    /// Candidates removed per constraint, summed over the sampled hit times in reach (those
    /// in reach less those proven infeasible).
    pub counts: StageCounts,
}

/// The planner's answer: a plan, or why there is none (not an error).
#[derive(Debug, Clone, PartialEq)]
pub enum PlanOutcome {
    /// A feasible plan.
    Planned(Box<Plan>),
    /// No feasible plan.
    Infeasible(Infeasibility),
}

impl Problem {
    /// The hit times to try for an object in `state` at time `now` (s, absolute).
    pub fn hit_times(&self, now: f64) -> Vec<f64> {
        self.hit_time_iter(now).collect()
    }

    /// [`Problem::hit_times`] without collecting them.
    fn hit_time_iter(&self, now: f64) -> impl Iterator<Item = f64> {
        let s = &self.settings;
        let step = s.hit_time_step;
        let first = now + s.planning_latency;
        let count = if s.hit_time.is_some() {
            0
        } else {
            let count = (s.scan_horizon / step).floor();
            // Unvalidated settings (a step of 0, NaN) scan nothing or at most MAX_HIT_TIMES.
            if count >= 1.0 && step > 0.0 {
                count.min(MAX_HIT_TIMES as f64) as usize
            } else {
                0
            }
        };
        s.hit_time
            .into_iter()
            .chain((1..=count).map(move |k| first + k as f64 * step))
    }

    /// Run Algorithm 1 for an object known to be in `state` at time `now` (s); planning starts
    /// at `now` and takes `planning_latency`. Never inlined: `batting bench` counts its
    /// instructions by this symbol. Plans from scratch: [`crate::planner::warm::Planner`]
    /// keeps its buffers between plans and gives the same answer.
    #[inline(never)]
    pub fn plan(&self, state: &ObjectState, now: f64) -> PlanOutcome {
        if self.settings.objective != crate::uncertainty::Objective::Energy {
            let u = &self.settings.uncertainty;
            return crate::uncertainty::plan_with_objective(self, state, now, u);
        }
        match self.plan_core(state, now, &mut Workspace::default()) {
            CoreOutcome::Planned(mut plan, intervals, _) => {
                plan.feasible_theta1_dot = intervals.to_vec();
                PlanOutcome::Planned(Box::new(plan))
            }
            CoreOutcome::Infeasible(report) => {
                let mut summary = String::new();
                report.write_summary(&mut summary);
                PlanOutcome::Infeasible(report.into_infeasibility(summary))
            }
        }
    }

    /// Algorithm 1 with the least-energy objective in `ws`'s buffers: the scan, then the
    /// refinement of the chosen hit time (and, if it finds nothing, of every other in reach).
    /// Allocates only where `ws` has to grow. The plan comes without its feasible intervals
    /// (given beside it), so that the caller decides where they are stored.
    pub(crate) fn plan_core(
        &self,
        state: &ObjectState,
        now: f64,
        ws: &mut Workspace,
    ) -> CoreOutcome {
        let deadline = Deadline::new(self.settings.budget_us);
        if ws.boundary.is_none() {
            ws.boundary = Some(BoundarySamples::new(self));
        }
        // A row has at most one key per (IK branch, task root): as many as a sample's candidates.
        ws.scratch.keys.clear();
        ws.scratch.keys.reserve(CANDIDATES_PER_SAMPLE);
        let Workspace {
            boundary,
            hits,
            scan,
            scratch,
        } = ws;
        let Some(boundary) = boundary.as_ref() else {
            unreachable!("filled above")
        };
        let at = PlanningInstant { state, now };
        let mut search = self.scan_hit_times(at, &deadline, boundary, hits, scan);
        if let Some(planned) =
            self.refine_in_order(at, &deadline, boundary, hits, scratch, &mut search)
        {
            return planned;
        }
        CoreOutcome::Infeasible(self.no_plan(&deadline, search))
    }

    /// The scan (Algorithm 1's first pass): every hit time from `at.now` until the object
    /// leaves reach, or until one has at least `min_feasible_states` feasible samples. Hit
    /// times in reach fill `hits[..in_reach]`, each with its scan's samples (kept for the
    /// refinement) or proven to have no feasible state.
    fn scan_hit_times(
        &self,
        at: PlanningInstant,
        deadline: &Deadline,
        boundary: &BoundarySamples,
        hits: &mut Vec<HitRows>,
        scan: &mut SampledRows,
    ) -> PlanSearch {
        let fixed = self.settings.hit_time.is_some();
        let mut search = PlanSearch::default();
        let mut fallback: Option<(usize, usize)> = None; // (feasible, index in hits)
        for h in self.hit_time_iter(at.now) {
            if deadline.expired() {
                break;
            }
            search.scanned += 1;
            let ctx = HitTime::new(self, at.state, at.now, h);
            if !ctx.in_reach() {
                if search.in_reach > 0 {
                    break; // beyond reach for good: t_e passed (Algorithm 1 line 4)
                }
                continue;
            }
            if search.in_reach == hits.len() {
                hits.push(HitRows::default());
            }
            let index = search.in_reach;
            search.in_reach += 1;
            let slot = &mut hits[index];
            slot.hit_time = h;
            slot.sampled_with_prefilter = false;
            slot.proven_infeasible = false;
            if fixed {
                search.first = Some((0, true)); // the refinement counts its candidates
                return search;
            }
            // A hit time proven to have no feasible state at any contact (planner/task_bound.rs)
            // is not sampled: no sample there could be feasible, so the choice is unchanged.
            if !ctx.task_speed_possible() {
                slot.proven_infeasible = true;
                search.proven += 1;
                continue;
            }
            let feasible = slot.take_scan(&ctx, boundary, scan, &mut search.total);
            if feasible >= self.settings.min_feasible_states.max(1) {
                search.first = Some((index, true));
                return search;
            }
            if feasible > 0 && fallback.map(|(n, _)| feasible > n).unwrap_or(true) {
                fallback = Some((feasible, index));
            }
        }
        search.first = fallback.map(|(_, i)| (i, false));
        search
    }

    /// The refinement: the chosen hit time first; if its refinement finds nothing, or no
    /// sample was feasible anywhere, every hit time in reach in turn (feasible sets narrower
    /// than the sampling step are found only by the refinement's margin climbing). The first
    /// plan found, or `None` (then `search` counts the hit times proven before refinement).
    fn refine_in_order(
        &self,
        at: PlanningInstant,
        deadline: &Deadline,
        boundary: &BoundarySamples,
        hits: &mut [HitRows],
        scratch: &mut RefineScratch,
        search: &mut PlanSearch,
    ) -> Option<CoreOutcome> {
        let fixed = self.settings.hit_time.is_some();
        let first_index = search.first.map(|f| f.0);
        let order = search.first.into_iter().chain(
            (0..search.in_reach)
                .filter(move |i| Some(*i) != first_index)
                .map(|i| (i, false)),
        );
        for (index, threshold_met) in order {
            if deadline.expired() && Some(index) != first_index {
                break; // the chosen hit time still offers its feasible samples
            }
            let slot = &mut hits[index];
            // The scan already tested every hit time in reach for any feasible state at all.
            if slot.proven_infeasible {
                continue;
            }
            let ctx = HitTime::new(self, at.state, at.now, slot.hit_time);
            // Before refining a hit time without a feasible sample (the worst case's cost), the
            // costlier proof with the arm's exact side (planner/task_bound.rs): a hit time it
            // excludes has no feasible state at any contact, so refining it could find nothing.
            if !fixed && slot.sampled.counts.feasible() == 0 && !ctx.task_swing_possible() {
                slot.proven_infeasible = true;
                search.proven_after_sampling += 1;
                continue;
            }
            if !slot.sampled_with_prefilter {
                ctx.sample_rows_into(boundary, false, &mut slot.sampled);
            }
            let (best, counts) = ctx.refine_rows(&mut slot.sampled, deadline, scratch);
            if fixed {
                search.total = counts.clone();
            }
            let Some(c) = best else {
                continue;
            };
            if let Some(mut plan) = self.plan_at(&ctx, &c, counts, search.scanned, threshold_met) {
                if self.settings.budget_us.is_some() {
                    plan.budget_exhausted = Some(deadline.expired());
                }
                return Some(CoreOutcome::Planned(plan, c.intervals, (c.branch, c.root)));
            }
        }
        None
    }

    /// Why no plan was found, with the search's counts.
    fn no_plan(&self, deadline: &Deadline, search: PlanSearch) -> NoPlan {
        let reason = if deadline.expired() {
            NoPlanReason::BudgetExhausted(self.settings.budget_us.unwrap_or(0.0))
        } else if search.in_reach == 0 {
            NoPlanReason::NeverInReach
        } else if search.proven == search.in_reach {
            NoPlanReason::ProvenInfeasible
        } else {
            let worst = Stage::ALL[..7]
                .iter()
                .max_by_key(|s| search.total.counts[**s as usize])
                .copied()
                .unwrap_or(Stage::Reachability);
            NoPlanReason::NoFeasibleState(worst)
        };
        NoPlan {
            reason,
            hit_times_scanned: search.scanned,
            hit_times_in_reach: search.in_reach,
            hit_times_proven_infeasible: search.proven,
            hit_times_proven_after_sampling: search.proven_after_sampling,
            counts: search.total,
        }
    }

    pub(crate) fn build_plan(
        &self,
        ctx: &HitTime,
        c: Candidate,
        counts: StageCounts,
        scanned: usize,
        threshold_met: bool,
    ) -> Option<Plan> {
        let mut plan = self.plan_at(ctx, &c, counts, scanned, threshold_met)?;
        plan.feasible_theta1_dot = c.intervals.to_vec();
        Some(plan)
    }

    /// The plan of a candidate with an empty [`Plan::feasible_theta1_dot`] (so that building
    /// it allocates nothing); `None` if it is not a finite feasible plan.
    pub(crate) fn plan_at(
        &self,
        ctx: &HitTime,
        c: &Candidate,
        counts: StageCounts,
        scanned: usize,
        threshold_met: bool,
    ) -> Option<Plan> {
        let (theta1_dot, energy) = c.optimum?;
        let theta_dot = [theta1_dot, c.swing.line.theta2_dot(theta1_dot)];
        let timing = c.swing.timing(theta1_dot)?;
        let (impact, friction) = self.impact_at(ctx, c, theta_dot)?;
        let approach = self.approach_after(ctx, &impact, c.task.flight_time);
        // Absurd inputs (speeds of 1e200 m/s, say) can overflow; such a plan is not a plan.
        let numbers = [
            theta_dot[0],
            theta_dot[1],
            timing.tau,
            timing.tau1,
            timing.tau2,
            timing.accelerations[0],
            timing.accelerations[1],
            impact.normal.impulse,
            impact.object_velocity.x,
            impact.object_velocity.y,
            impact.object_angular_velocity,
            approach.elapsed,
            approach.distance,
            energy,
        ];
        if numbers.iter().any(|x| !x.is_finite()) {
            return None;
        }
        Some(Plan {
            impact_model: self.settings.impact_model,
            energy_model: self.settings.energy_model,
            flight: self.settings.flight,
            friction,
            hit_time: ctx.hit_time,
            motion_start_time: ctx.hit_time - timing.tau,
            start: ctx.start,
            timing,
            theta: c.pose.theta,
            theta_dot,
            object_at_impact: ctx.object,
            contact_point: c.point,
            contact_normal: c.normal,
            bat_distance: c.pose.bat_distance,
            face: c.pose.face,
            contact_patch: c.patch,
            contact_parameter: c.parameter,
            contact_kind: self.contact_kind(c.patch),
            impact,
            arrival_time: ctx.hit_time + approach.elapsed,
            miss_distance: approach.distance,
            energy,
            feasible_theta1_dot: Vec::new(),
            normal_batting_velocity: c.normal_batting_velocity,
            counts,
            hit_times_scanned: scanned,
            threshold_met,
            budget_exhausted: None,
        })
    }

    /// The impact of candidate `c` struck with joint velocities `theta_dot` (rad/s) under the
    /// planner's impact model, with the frictional impulse's record where friction is
    /// modelled; `None` where the frictional impact has no solution.
    fn impact_at(
        &self,
        ctx: &HitTime,
        c: &Candidate,
        theta_dot: [f64; 2],
    ) -> Option<(ImpactOutcome, Option<PlannedFriction>)> {
        let object = ImpactObject {
            mass: self.object.mass,
            inertia: self.object.inertia,
            position: ctx.object.position,
            velocity: ctx.object.velocity,
            angular_velocity: ctx.object.angular_velocity,
        };
        if self.settings.impact_model != ImpactModel::Frictional {
            let impact = arm_impact(
                &self.arm,
                c.pose.theta,
                theta_dot,
                &object,
                c.point,
                c.normal,
                self.restitution,
                self.settings.impact_model,
            );
            return Some((impact, None));
        }
        let (w, v_b) = arm_contact(
            &self.arm,
            c.pose.theta,
            theta_dot,
            &object,
            c.point,
            ImpactModel::Rigid,
        );
        let f = arm_impact_with_friction(
            &self.arm,
            c.pose.theta,
            theta_dot,
            &object,
            c.point,
            c.normal,
            self.restitution,
            self.settings.friction,
        )?;
        Some((
            f.as_impact_outcome(w, c.normal, v_b, self.restitution),
            Some(PlannedFriction {
                friction: self.settings.friction,
                tangential_impulse: f.impulse.tangential_impulse,
                contact_end: f.impulse.final_contact,
            }),
        ))
    }

    /// The object's closest approach to the target after `impact` under the planner's flight
    /// model, looked for over twice the task's flight time `flight_time` (s) plus a second.
    fn approach_after(
        &self,
        ctx: &HitTime,
        impact: &ImpactOutcome,
        flight_time: f64,
    ) -> crate::flight::Approach {
        let horizon = 2.0 * flight_time + 1.0;
        match self.settings.flight {
            FlightModel::Ballistic => closest_approach(
                ctx.object.position,
                impact.object_velocity,
                self.gravity,
                self.target,
                horizon,
            ),
            flight => crate::aero_task::closest_approach(
                &flight.aerodynamics(&self.object.aerodynamics),
                self.gravity,
                ctx.object.position,
                impact.object_velocity,
                impact.object_angular_velocity,
                self.target,
                horizon,
            ),
        }
    }

    /// The kind of contact patch `patch` of the object, as the plan's JSON names it.
    fn contact_kind(&self, patch: usize) -> &'static str {
        match self.object.shape.as_shape().patches().get(patch) {
            Some(Patch::Edge {
                bridges_notch: true,
                ..
            }) => "notch_edge",
            Some(Patch::Edge { .. }) => "edge",
            Some(Patch::Vertex { .. }) => "vertex",
            _ => "smooth",
        }
    }
}

fn v2(v: Vec2) -> Value {
    json!([v.x, v.y])
}

impl Plan {
    /// The commanded swing: from [`Plan::start`], coasting until `motion_start_time`, the
    /// speed change of `timing`, then coasting through the impact.
    pub fn segment(&self) -> SwingSegment {
        SwingSegment {
            from: self.start,
            motion_start: self.motion_start_time,
            timing: self.timing,
        }
    }

    /// The plan as the JSON contract of `batting plan --json` (plus extra fields).
    pub fn to_json(&self) -> Value {
        let mut j = self.contract_json();
        if let (Some(exhausted), Value::Object(m)) = (self.budget_exhausted, &mut j) {
            m.insert("budget_exhausted".into(), json!(exhausted));
        }
        // Keys beyond the paper's planner appear only when used, so that the default plan's
        // JSON stays byte-for-byte the same.
        if let Some(f) = &self.friction {
            j["friction"] = json!(f.friction);
            j["tangential_impulse"] = json!(f.tangential_impulse);
            j["contact_end"] = json!(f.contact_end);
        }
        if self.flight != FlightModel::Ballistic {
            j["flight"] = json!(self.flight.name());
        }
        j
    }

    fn contract_json(&self) -> Value {
        let i = &self.impact;
        json!({
            "status": "planned",
            "impact_model": self.impact_model.name(),
            "energy_model": self.energy_model.name(),
            "hit_time": self.hit_time,
            "motion_start_time": self.motion_start_time,
            "tau": self.timing.tau,
            "tau1": self.timing.tau1,
            "tau2": self.timing.tau2,
            "tau1_bounds": self.timing.tau1_bounds,
            "joint_accelerations": self.timing.accelerations,
            "arm_state": { "theta": self.theta, "theta_dot": self.theta_dot },
            "object_at_impact": {
                "position": v2(self.object_at_impact.position),
                "angle": self.object_at_impact.angle,
                "velocity": v2(self.object_at_impact.velocity),
                "angular_velocity": self.object_at_impact.angular_velocity,
            },
            "contact": {
                "point": v2(self.contact_point),
                "normal": v2(self.contact_normal),
                "bat_distance": self.bat_distance,
                "face": self.face.sign() as i32,
                "kind": self.contact_kind,
                "patch": self.contact_patch,
                "parameter": self.contact_parameter,
            },
            "impulse": i.normal.impulse,
            "compression_impulse": i.normal.compression_impulse,
            "max_energy": i.normal.max_energy,
            "normal_mobility": i.normal.normal_mobility,
            "normal_velocity_before": i.normal.normal_velocity_before,
            "normal_velocity_after": i.normal.normal_velocity_after,
            "normal_batting_velocity": self.normal_batting_velocity,
            "batting_velocity": v2(i.batting_velocity),
            "object_after": { "velocity": v2(i.object_velocity), "angular_velocity": i.object_angular_velocity },
            "arm_after": { "theta_dot": i.arm_theta_dot },
            "arrival_time": self.arrival_time,
            "miss_distance": self.miss_distance,
            "energy": self.energy,
            "feasible_theta1_dot": self.feasible_theta1_dot.iter().map(|iv| [iv.lo, iv.hi]).collect::<Vec<_>>(),
            "candidates": self.counts.to_json(),
            "hit_times_scanned": self.hit_times_scanned,
            "threshold_met": self.threshold_met,
        })
    }
}

impl Infeasibility {
    /// The JSON of an infeasible outcome.
    pub fn to_json(&self, problem: &Problem) -> Value {
        let mut reason = self.counts.to_json();
        if let Value::Object(m) = &mut reason {
            m.insert("summary".into(), json!(self.summary));
            m.insert("hit_times_scanned".into(), json!(self.hit_times_scanned));
            m.insert("hit_times_in_reach".into(), json!(self.hit_times_in_reach));
            m.insert(
                "hit_times_proven_infeasible".into(),
                json!(self.hit_times_proven_infeasible),
            );
            m.insert(
                "hit_times_proven_after_sampling".into(),
                json!(self.hit_times_proven_after_sampling),
            );
        }
        json!({
            "status": "infeasible",
            "impact_model": problem.settings.impact_model.name(),
            "energy_model": problem.settings.energy_model.name(),
            "reason": reason,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Scenario, BUILTINS};

    /// A deterministic sequence in [0, 1) (the crate has no `rand`).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The scan's body-frame rejection never settles a sample differently from the world-frame
    /// evaluation (quick rejection, then IK): wherever it gives stages, evaluating the sample
    /// in full, without the prefilter, gives the same stages and no candidate. Over every
    /// built-in scenario's boundary samples at random hit times, object angles and positions
    /// near the arm (where the thresholds are met), about 10⁵ samples.
    #[test]
    fn body_frame_rejection_agrees_with_the_full_evaluation() {
        let mut rng = Lcg(7);
        let (mut settled, mut checked) = (0, 0);
        for b in BUILTINS.iter() {
            let scenario = Scenario::builtin(b.name).unwrap();
            let problem = &scenario.problem;
            let boundary = BoundarySamples::new(problem);
            for _ in 0..300 {
                let h = scenario.throw_time + 0.2 + 0.5 * rng.next();
                let mut ctx = HitTime::new(problem, &scenario.throw, scenario.throw_time, h);
                // Anywhere the contacts reach the thresholds: the bat spans 0.35..0.615 m from
                // J₂, which is 0.55 m from J₁.
                let (r, phi) = (0.2 + 1.0 * rng.next(), std::f64::consts::TAU * rng.next());
                ctx.object.position = Vec2::new(r * phi.cos(), r * phi.sin());
                ctx.object.angle = std::f64::consts::TAU * rng.next();
                ctx.rotation = rotation(ctx.object.angle);
                let frame = ScanFrame::new(&ctx, &boundary);
                let mut out = Vec::new();
                for (pi, row) in boundary.rows.iter().enumerate() {
                    for x in row {
                        checked += 1;
                        let Some(stages) = frame.rejection(x) else {
                            continue;
                        };
                        settled += 1;
                        let full = ctx.evaluate_boundary_into(pi, x.s, x.boundary, false, &mut out);
                        assert_eq!(stages, full, "{} s = {}", b.name, x.s);
                        assert!(out.is_empty());
                    }
                }
            }
        }
        // Most samples are settled in the body frame, and not all (IK decides the rest).
        assert!(
            settled > checked / 2 && settled < checked,
            "{settled} of {checked}"
        );
    }

    /// A feasible range's end found by the secant steps ([`RowRefiner::find_end`]), in either
    /// [`EndMode`], brackets a change of feasibility within the tolerance (within
    /// [`END_TOLERANCE_FACTOR`] of it where the pose's end decided it), feasible inside and
    /// infeasible outside, and agrees with a plain bisection of the same bracket to the
    /// tolerance. Every feasible
    /// sample next to an infeasible one on every row of the built-in scenarios, at every hit
    /// time of their scans.
    #[test]
    fn range_ends_bracket_a_change_of_feasibility() {
        let (mut ends, mut by_pose) = (0, 0);
        for b in BUILTINS.iter() {
            let scenario = Scenario::builtin(b.name).unwrap();
            let problem = &scenario.problem;
            let boundary = BoundarySamples::new(problem);
            let tolerance = problem.settings.refine_tolerance;
            for h in problem.hit_times(scenario.throw_time) {
                let ctx = HitTime::new(problem, &scenario.throw, scenario.throw_time, h);
                let mut rows = SampledRows::default();
                ctx.sample_rows_into(&boundary, false, &mut rows);
                for ((pi, row), mode) in rows
                    .rows
                    .iter()
                    .enumerate()
                    .flat_map(|r| [(r, EndMode::Swing), (r, EndMode::PoseFirst)])
                {
                    let active = row.active();
                    let refiner = RowRefiner {
                        ctx: &ctx,
                        patch: pi,
                        row: active,
                        period: None,
                        tolerance,
                        deadline: &Deadline::none(),
                        evaluated: Default::default(),
                        undo: PoseUndo::default(),
                    };
                    for w in active.windows(2) {
                        for c in w[0].candidates.iter().filter(|c| c.optimum.is_some()) {
                            let key = (c.branch, c.root);
                            let next = w[1].candidates.iter().find(|o| (o.branch, o.root) == key);
                            if next.is_some_and(|o| o.optimum.is_some()) {
                                continue;
                            }
                            // As a run's refinement does: a mark to come back to.
                            refiner
                                .undo
                                .mark
                                .set(Some(refiner.evaluated.borrow().mark()));
                            let end = refiner.find_end(key, w[0].s, w[1].s, Some(c.clone()), mode);
                            refiner.undo.restore(&refiner.evaluated);
                            refiner.undo.mark.set(None);
                            let (inside, outside) = (end.inside.0, end.outside);
                            if end.by_pose == PoseEnd::Doubtful {
                                continue; // found again as EndMode::Swing by the refinement
                            }
                            // Found by the pose, the end is as close as a vanishing width's.
                            let close = if end.by_pose == PoseEnd::Found {
                                by_pose += 1;
                                tolerance * END_TOLERANCE_FACTOR
                            } else {
                                tolerance
                            };
                            assert!(ctx.key_slack(pi, inside, key).is_some(), "{}", b.name);
                            assert!(ctx.key_slack(pi, outside, key).is_none(), "{}", b.name);
                            assert!((outside - inside).abs() <= close, "{}", b.name);
                            assert!(end.candidate.is_some_and(|c| c.optimum.is_some()));
                            let lo = plain_bisection(&ctx, pi, key, (w[0].s, w[1].s), tolerance);
                            assert!(
                                (lo - inside).abs() <= 2.0 * tolerance,
                                "{}: bisection {lo} vs {inside}",
                                b.name
                            );
                            ends += 1;
                        }
                    }
                }
            }
        }
        eprintln!("{ends} ends checked, {by_pose} found by the pose");
        assert!(ends >= 10, "{ends} ends checked");
        // The polygon's vertex cones end where IK does.
        assert!(by_pose >= 2, "{by_pose} ends found by the pose");
    }

    /// Plain bisection of `key`'s feasibility on a sample `bracket` (feasible first) to a
    /// tenth of `tolerance`: its feasible end.
    fn plain_bisection(
        ctx: &HitTime,
        pi: usize,
        key: Key,
        bracket: (f64, f64),
        tolerance: f64,
    ) -> f64 {
        let (mut lo, mut hi) = bracket;
        while (hi - lo).abs() > 0.1 * tolerance {
            let mid = 0.5 * (lo + hi);
            if ctx.key_slack(pi, mid, key).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The scan's out-of-time test never settles a pose that IK and the displacement prefilter
    /// would not stop at the swing time: wherever `scan_pose` gives `None`, IK finds a pose in
    /// the joint ranges and `displacement_possible_from` rejects it; elsewhere it gives IK's
    /// answer bit for bit. Contacts at random on a disc around the arm, random normals and
    /// times available, from rest at the initial pose.
    #[test]
    fn out_of_time_test_agrees_with_ik_and_the_prefilter() {
        let mut rng = Lcg(11);
        let scenario = Scenario::builtin("paper-ellipse").unwrap();
        let problem = &scenario.problem;
        let arm = &problem.arm;
        let boundary = BoundarySamples::new(problem);
        let (mut settled, mut posed) = (0, 0);
        for _ in 0..200 {
            let h = scenario.throw_time + 0.05 + 0.6 * rng.next();
            let ctx = HitTime::new(problem, &scenario.throw, scenario.throw_time, h);
            let test = SwingTimeTest::new(&ctx, &boundary).expect("Table I ranges, from rest");
            for _ in 0..200 {
                let (r, phi) = (1.2 * rng.next(), std::f64::consts::TAU * rng.next());
                let psi = std::f64::consts::TAU * rng.next();
                let at = Contact {
                    patch: 0,
                    parameter: 0.0,
                    point: Vec2::new(r * phi.cos(), r * phi.sin()),
                    normal: Vec2::new(psi.cos(), psi.sin()),
                    branch: (rng.next() * 2.0) as usize,
                };
                let full = arm.inverse_kinematics(at.point, at.normal, at.branch);
                match scan_pose(arm, &at, &test) {
                    Some(pose) => assert_eq!(pose, full),
                    None => {
                        settled += 1;
                        let pose = full.expect("a pose in the joint ranges");
                        let delta = [
                            pose.theta[0] - ctx.start.theta[0],
                            pose.theta[1] - ctx.start.theta[1],
                        ];
                        assert!(!displacement_possible_from(
                            delta,
                            [0.0; 2],
                            ctx.time_available,
                            arm.velocity_limits,
                            arm.acceleration_limits,
                        ));
                    }
                }
                posed += usize::from(full.is_ok());
            }
        }
        assert!(settled > 0 && settled < posed, "{settled} of {posed} poses");
    }
}
