//! Fig. 5: the feasible arm poses (θ₁, θ₂) over the flight, one curve per hit time coloured by
//! time (a), and the object at two chosen times with its contact segments and the arm in one
//! such pose (b).
//!
//! A pose is *feasible* here when its contact passes inverse kinematics (eqs. (16)-(21)), the
//! bat extent (18), the joint ranges, the swing-time bound and the task condition (13)-(14):
//! [`Stage::JointVelocity`] or beyond in [`HitTime::evaluate`]. The boundary is sampled much
//! more densely than the planner does.

use crate::draw::{self, ArmLook, AxesSpec, Glyph, LegendEntry, Marker};
use crate::geometry::{flight_path, world_outline, xy, Bounds};
use crate::style::{self, lighten, viridis, Style, LEGEND_FONT};
use crate::{Figure, VizError};
use batting::arm::ArmParams;
use batting::flight::ObjectState;
use batting::math::Vec2;
use batting::planner::{HitTime, Problem, Stage};
use batting::scenario::Scenario;
use batting::shapes::{ObjectShape, SamplingDensity};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Fig. 5 settings. Defaults are documented per field.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig5Settings {
    /// Samples over a smooth boundary (ellipse, circle). Default 3600 (0.1° steps: a pose's θ₁
    /// moves fast with the contact normal, eq. (20), so the feasible arcs are narrow).
    pub smooth_samples: usize,
    /// Samples along each polygon edge. Default 100.
    pub edge_samples: usize,
    /// Normals per polygon vertex. Default 600 (about 0.1° steps over a vertex's normal cone).
    pub vertex_samples: usize,
    /// The two hit times (s, absolute) drawn in panel (b). Default: the hit times a quarter and
    /// three quarters through those with feasible poses.
    pub highlight_times: Option<[f64; 2]>,
}

impl Default for Fig5Settings {
    fn default() -> Self {
        Fig5Settings {
            smooth_samples: 3600,
            edge_samples: 100,
            vertex_samples: 600,
            highlight_times: None,
        }
    }
}

/// Largest boundary sampling accepted per patch (the figure's cost grows linearly with it).
pub const MAX_SAMPLES: usize = 20_000;

/// Two poses on neighbouring boundary samples are joined by a line when they differ by less
/// than this in |Δθ₁| + |Δθ₂| (rad): larger steps are a jump between IK branches or a wrap of θ₁
/// by 2π, not a continuation of the curve.
pub const JOIN_THRESHOLD: f64 = 0.35;

/// One boundary sample whose pose is feasible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// Position of the sample along the boundary (0-based, counter-clockwise, cyclic).
    pub index: usize,
    /// Patch index.
    pub patch: usize,
    /// Contact parameter on the patch.
    pub parameter: f64,
    /// IK branch (0 for `α − β`, 1 for `α + β`, eq. (20)).
    pub branch: usize,
    /// Joint angles (rad).
    pub theta: [f64; 2],
    /// World contact point (m).
    pub point: Vec2,
    /// Contact normal, unit, bat into object.
    pub normal: Vec2,
    /// Distance of the contact from J₂ along link 2 (m).
    pub bat_distance: f64,
}

/// The feasible poses at one hit time.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSet {
    /// Absolute hit time (s).
    pub hit_time: f64,
    /// The object's state at the hit time.
    pub object: ObjectState,
    /// Number of boundary samples (for cyclic neighbours).
    pub samples: usize,
    /// The feasible poses, by boundary index then branch.
    pub poses: Vec<PoseSample>,
}

impl PoseSet {
    /// Polylines of poses per IK branch, joined along the boundary (θ₁, θ₂ in rad).
    pub fn curves(&self) -> Vec<Vec<(f64, f64)>> {
        let mut out = Vec::new();
        for branch in 0..2 {
            let mine: Vec<&PoseSample> = self.poses.iter().filter(|p| p.branch == branch).collect();
            let mut current: Vec<(f64, f64)> = Vec::new();
            for (i, p) in mine.iter().enumerate() {
                let joined = i > 0 && neighbours(mine[i - 1], p, self.samples);
                if !joined && !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
                current.push((p.theta[0], p.theta[1]));
            }
            if !current.is_empty() {
                // Close the cycle: the last sample continues into the first.
                if let (Some(first), Some(last)) = (mine.first(), mine.last()) {
                    if mine.len() > 2 && neighbours(last, first, self.samples) {
                        if let Some(head) = out
                            .iter()
                            .position(|c| c.first() == Some(&(first.theta[0], first.theta[1])))
                        {
                            let mut head = out.remove(head);
                            current.append(&mut head);
                        } else {
                            current.push((first.theta[0], first.theta[1]));
                        }
                    }
                }
                out.push(current);
            }
        }
        out
    }

    /// The contact segments on the object: polylines of contact points (m) of neighbouring
    /// feasible samples (any branch).
    pub fn contact_segments(&self) -> Vec<Vec<(f64, f64)>> {
        let mut idx: Vec<(usize, Vec2)> = self.poses.iter().map(|p| (p.index, p.point)).collect();
        idx.dedup_by_key(|x| x.0);
        let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut current: Vec<(f64, f64)> = Vec::new();
        for (i, &(k, p)) in idx.iter().enumerate() {
            if i > 0 && idx[i - 1].0 + 1 != k && !current.is_empty() {
                out.push(std::mem::take(&mut current));
            }
            current.push(xy(p));
        }
        if !current.is_empty() {
            if let (Some(first), Some(last)) = (idx.first(), idx.last()) {
                if idx.len() > 2 && last.0 + 1 == self.samples && first.0 == 0 && !out.is_empty() {
                    let mut head = out.remove(0);
                    current.append(&mut head);
                }
            }
            out.push(current);
        }
        out
    }
}

fn neighbours(a: &PoseSample, b: &PoseSample, samples: usize) -> bool {
    let adjacent = b.index == a.index + 1 || (a.index + 1 == samples && b.index == 0);
    adjacent && (a.theta[0] - b.theta[0]).abs() + (a.theta[1] - b.theta[1]).abs() < JOIN_THRESHOLD
}

/// A hit time drawn in panel (b).
#[derive(Debug, Clone, PartialEq)]
pub struct Highlight {
    /// The poses at this hit time.
    pub set: PoseSet,
    /// The poses drawn as arms: every branch at one chosen boundary sample.
    pub drawn: Vec<PoseSample>,
}

/// The data of Fig. 5.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig5 {
    /// Scenario name.
    pub scenario: String,
    /// The arm.
    pub arm: ArmParams,
    /// The object's boundary.
    pub shape: ObjectShape,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// The throw state and its time (s).
    pub throw: (ObjectState, f64),
    /// Every scanned hit time while the object is in reach, with its feasible poses.
    pub sets: Vec<PoseSet>,
    /// The two highlighted hit times (fewer when there are no feasible poses).
    pub highlights: Vec<Highlight>,
}

impl Fig5 {
    /// Scan the flight and collect the feasible poses.
    pub fn compute(scenario: &Scenario, settings: &Fig5Settings) -> Result<Fig5, VizError> {
        let density = sampling_density(settings)?;
        let mut problem = scenario.problem.clone();
        problem.settings.hit_time = None; // Fig. 5 scans the whole flight
        let scan = PoseScan::new(&problem, scenario, &density);
        let sets = scan.flight();
        let chosen = match settings.highlight_times {
            Some(times) => scan.at_times(times)?,
            None => busiest_in_halves(&sets),
        };
        let highlights = chosen
            .into_iter()
            .map(|set| {
                let drawn = choose_drawn(&set);
                Highlight { set, drawn }
            })
            .collect();
        Ok(Fig5 {
            scenario: scenario.name.clone(),
            arm: problem.arm.clone(),
            shape: problem.object.shape.clone(),
            gravity: problem.gravity,
            throw: (scenario.throw, scenario.throw_time),
            sets,
            highlights,
        })
    }

    /// The range of hit times with feasible poses (s), or of all scanned ones.
    pub fn time_range(&self) -> (f64, f64) {
        let with: Vec<f64> = self
            .sets
            .iter()
            .filter(|s| !s.poses.is_empty())
            .map(|s| s.hit_time)
            .collect();
        let all: Vec<f64> = self.sets.iter().map(|s| s.hit_time).collect();
        let v = if with.is_empty() { all } else { with };
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() {
            (lo, hi)
        } else {
            (self.throw.1, self.throw.1 + 1.0)
        }
    }

    fn color(&self, t: f64) -> RGBColor {
        let (lo, hi) = self.time_range();
        viridis(if hi > lo { (t - lo) / (hi - lo) } else { 0.5 })
    }
}

/// The boundary sampling of `settings`, each count checked to be in `1..=MAX_SAMPLES`.
fn sampling_density(settings: &Fig5Settings) -> Result<SamplingDensity, VizError> {
    for (name, v) in [
        ("smooth_samples", settings.smooth_samples),
        ("edge_samples", settings.edge_samples),
        ("vertex_samples", settings.vertex_samples),
    ] {
        if v == 0 || v > MAX_SAMPLES {
            return Err(VizError::Settings(format!(
                "fig5 {name} must be in 1..={MAX_SAMPLES}, got {v}"
            )));
        }
    }
    Ok(SamplingDensity {
        smooth: settings.smooth_samples,
        per_edge: settings.edge_samples,
        per_vertex: settings.vertex_samples,
    })
}

/// The scan of feasible poses: the problem, the throw and the boundary samples.
struct PoseScan<'a> {
    /// The problem, without a fixed hit time.
    problem: &'a Problem,
    /// The scenario (its throw state and time).
    scenario: &'a Scenario,
    /// Every boundary sample: (patch index, contact parameter), counter-clockwise.
    params: Vec<(usize, f64)>,
}

impl<'a> PoseScan<'a> {
    /// The boundary of `problem`'s object sampled at `density`.
    fn new(problem: &'a Problem, scenario: &'a Scenario, density: &SamplingDensity) -> Self {
        let patches = problem.object.shape.as_shape().patches();
        let params = patches
            .iter()
            .enumerate()
            .flat_map(|(i, p)| p.samples(density).into_iter().map(move |s| (i, s)))
            .collect();
        PoseScan {
            problem,
            scenario,
            params,
        }
    }

    /// The feasible poses at hit time `h` (s): every boundary sample's branches that reach
    /// [`Stage::JointVelocity`]; `None` when the object is out of reach then.
    fn set_at(&self, h: f64) -> Option<PoseSet> {
        let ctx = HitTime::new(
            self.problem,
            &self.scenario.throw,
            self.scenario.throw_time,
            h,
        );
        if !ctx.in_reach() {
            return None;
        }
        let mut poses = Vec::new();
        for (index, &(patch, s)) in self.params.iter().enumerate() {
            let (stages, candidates) = ctx.evaluate(patch, s);
            for (branch, stage) in stages.iter().enumerate() {
                if *stage < Stage::JointVelocity {
                    continue;
                }
                if let Some(c) = candidates.iter().find(|c| c.branch == branch) {
                    poses.push(PoseSample {
                        index,
                        patch,
                        parameter: s,
                        branch,
                        theta: c.pose.theta,
                        point: c.point,
                        normal: c.normal,
                        bat_distance: c.pose.bat_distance,
                    });
                }
            }
        }
        Some(PoseSet {
            hit_time: h,
            object: ctx.object,
            samples: self.params.len(),
            poses,
        })
    }

    /// Every planner hit time while the object is in reach, until it leaves reach for good.
    fn flight(&self) -> Vec<PoseSet> {
        let mut sets = Vec::new();
        for h in self.problem.hit_times(self.scenario.throw_time) {
            match self.set_at(h) {
                Some(set) => sets.push(set),
                None if !sets.is_empty() => break, // out of reach for good
                None => {}
            }
        }
        sets
    }

    /// The poses at the user's two hit times (s), each after the throw and with a feasible
    /// pose.
    fn at_times(&self, times: [f64; 2]) -> Result<Vec<PoseSet>, VizError> {
        let throw_time = self.scenario.throw_time;
        let mut v = Vec::new();
        for t in times {
            if !t.is_finite() || t <= throw_time {
                return Err(VizError::Settings(format!(
                    "fig5 highlight time {t} must come after the throw time {throw_time}"
                )));
            }
            match self.set_at(t) {
                Some(set) if !set.poses.is_empty() => v.push(set),
                _ => {
                    return Err(VizError::Settings(format!(
                        "fig5: no feasible pose at hit time {t} s"
                    )))
                }
            }
        }
        Ok(v)
    }
}

/// The default highlights: in each half of the hit times with poses, the one with the most
/// poses (the earlier on a tie); none without feasible poses.
fn busiest_in_halves(sets: &[PoseSet]) -> Vec<PoseSet> {
    let with_poses: Vec<&PoseSet> = sets.iter().filter(|s| !s.poses.is_empty()).collect();
    let n = with_poses.len();
    let half = n.div_ceil(2);
    let mut picks: Vec<usize> = [(0, half), (half, n)]
        .into_iter()
        .filter(|(a, b)| b > a)
        .filter_map(|(a, b)| {
            (a..b).max_by_key(|&i| (with_poses[i].poses.len(), std::cmp::Reverse(i)))
        })
        .collect();
    picks.dedup();
    picks.into_iter().map(|i| with_poses[i].clone()).collect()
}

/// The boundary sample drawn as an arm: one reached by both branches if any (as the paper's
/// P₁ and P₂), else the middle feasible sample; all its poses.
fn choose_drawn(set: &PoseSet) -> Vec<PoseSample> {
    let mut indices: Vec<usize> = set.poses.iter().map(|p| p.index).collect();
    indices.dedup();
    let both: Vec<usize> = indices
        .iter()
        .copied()
        .filter(|&k| set.poses.iter().filter(|p| p.index == k).count() > 1)
        .collect();
    let pool = if both.is_empty() { &indices } else { &both };
    let Some(&k) = pool.get(pool.len() / 2) else {
        return Vec::new();
    };
    set.poses.iter().copied().filter(|p| p.index == k).collect()
}

impl Figure for Fig5 {
    fn size(&self) -> (u32, u32) {
        (2000, 820)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let (left, rest) = root.split_horizontally(style.px(860.0));
        let (left, bar) = left.split_horizontally(style.px(740.0));
        let (_, rest) = rest.split_horizontally(style.px(30.0));
        let (middle, zooms) = rest.split_horizontally(style.px(700.0));
        self.draw_poses(&left, style)?;
        let bar = draw::titled(&bar, " ", style)?;
        let (lo, hi) = self.time_range();
        draw::colorbar(&bar, lo, hi, "hit time (s)", style)?;
        self.draw_plane(&middle, style)?;
        self.draw_zooms(&zooms, style)
    }
}

impl Fig5 {
    /// (a): every scanned hit time's feasible poses in the (θ₁, θ₂) plane, coloured by time,
    /// the highlighted ones thick with the poses drawn in (b) marked.
    fn draw_poses<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let area = draw::titled(
            area,
            &format!("(a) feasible arm poses over the flight ({})", self.scenario),
            style,
        )?;
        let spec = AxesSpec {
            x_desc: "θ1 (rad)",
            y_desc: "θ2 (rad)",
            ..AxesSpec::default()
        };
        let mut ax = draw::axes(&area, self.pose_bounds(), &spec, style)?;
        self.draw_pose_curves(&mut ax)?;
        self.draw_highlighted_poses(&mut ax)?;
        if self.sets.iter().all(|s| s.poses.is_empty()) {
            let b = ax.bounds;
            ax.text(
                "no feasible pose at any hit time",
                (0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1)),
                (0.0, 0.0),
                Pos::new(HPos::Center, VPos::Center),
                LEGEND_FONT * 1.2,
                style::INK,
            )?;
        }
        let entries = vec![
            LegendEntry::new(Glyph::Line(viridis(0.5), 2.5), "poses at one hit time"),
            LegendEntry::new(Glyph::Line(style::INK, 5.0), "highlighted hit times"),
            LegendEntry::new(
                Glyph::Marker(Marker::Cross, style::INK, 8.0),
                "pose drawn in (b)",
            ),
        ];
        let pts: Vec<(f64, f64)> = self
            .sets
            .iter()
            .flat_map(|s| s.poses.iter().map(|p| (p.theta[0], p.theta[1])))
            .collect();
        ax.legend_avoiding(&entries, &pts)
    }

    /// The (θ₁, θ₂) range of panel (a) (rad): every feasible pose, padded, or the joint
    /// ranges when there is none.
    fn pose_bounds(&self) -> Bounds {
        let points = self
            .sets
            .iter()
            .chain(self.highlights.iter().map(|h| &h.set))
            .flat_map(|s| s.poses.iter().map(|p| (p.theta[0], p.theta[1])));
        match Bounds::of(points) {
            Some(b) => b.padded(0.08, 0.2),
            None => Bounds {
                x0: self.arm.theta1_range[0],
                x1: self.arm.theta1_range[1],
                y0: self.arm.theta2_range[0],
                y1: self.arm.theta2_range[1],
            },
        }
    }

    /// Every scanned hit time's pose curves in its colour (a lone pose as a dot).
    fn draw_pose_curves<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
    ) -> Result<(), VizError> {
        let s = ax.style;
        for set in &self.sets {
            let c = self.color(set.hit_time);
            for curve in set.curves() {
                if curve.len() == 1 {
                    ax.marker(curve[0], Marker::Disc, 2.0, c)?;
                } else {
                    ax.line(&curve, s.stroke(c, 2.5))?;
                }
            }
        }
        Ok(())
    }

    /// The highlighted hit times' curves, thick and rimmed, with the poses drawn in (b)
    /// crossed and the first labelled `Pk: t = …`.
    fn draw_highlighted_poses<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
    ) -> Result<(), VizError> {
        let s = ax.style;
        for (k, h) in self.highlights.iter().enumerate() {
            let c = self.color(h.set.hit_time);
            for curve in h.set.curves() {
                ax.line(&curve, s.stroke(style::INK, 7.0))?;
                ax.line(&curve, s.stroke(c, 4.0))?;
            }
            for (j, p) in h.drawn.iter().enumerate() {
                let q = (p.theta[0], p.theta[1]);
                ax.marker(q, Marker::Cross, 9.0, style::INK)?;
                if j == 0 {
                    ax.text(
                        &format!("P{}: t = {:.2} s", k + 1, h.set.hit_time),
                        q,
                        (12.0, -12.0),
                        Pos::new(HPos::Left, VPos::Bottom),
                        LEGEND_FONT,
                        style::INK,
                    )?;
                }
            }
        }
        Ok(())
    }

    /// (b): the highlighted objects in the plane with their contact segments and the arm in
    /// their drawn poses, over the centre of mass path.
    fn draw_plane<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let area = draw::titled(area, "(b) the object at the highlighted times", style)?;
        let (_, hi) = self.time_range();
        let path: Vec<(f64, f64)> = flight_path(
            &self.throw.0,
            self.gravity,
            (hi - self.throw.1).max(0.0),
            200,
        )
        .into_iter()
        .map(xy)
        .collect();
        let outlines: Vec<Vec<(f64, f64)>> = self
            .highlights
            .iter()
            .map(|h| {
                world_outline(&self.shape, &h.set.object)
                    .into_iter()
                    .map(xy)
                    .collect()
            })
            .collect();
        let pts = self.plane_extent(&outlines);
        let entries = self.plane_legend();
        let mut ax = draw::plane_axes(&area, &pts, 0.06, &entries, style)?;
        let s = *style;
        ax.dashed(&path, s.stroke(style::QUIET, 1.5), 7.0, 5.0)?;
        ax.base()?;
        if self.highlights.is_empty() {
            ax.arm(&self.arm, self.arm.initial_angles, &ArmLook::default())?;
        }
        self.draw_highlighted_plane(&mut ax, &outlines)?;
        let mut avoid = pts.clone();
        avoid.extend(path.iter().copied());
        ax.legend_avoiding(&entries, &avoid)
    }

    /// What panel (b) must show (m): J₁, the drawn arms and the objects' `outlines`; with
    /// nothing feasible, the arm at rest and the flight through the scanned times.
    fn plane_extent(&self, outlines: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
        let (lo, hi) = self.time_range();
        let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
        for h in &self.highlights {
            for p in &h.drawn {
                pts.extend(arm_points(&self.arm, p.theta));
            }
        }
        pts.extend(outlines.iter().flatten().copied());
        if self.highlights.is_empty() {
            let start = lo.max(self.throw.1);
            pts.extend(
                flight_path(
                    &self.throw.0.after(start - self.throw.1, self.gravity),
                    self.gravity,
                    hi - start,
                    100,
                )
                .into_iter()
                .map(xy),
            );
            pts.extend(arm_points(&self.arm, self.arm.initial_angles));
        }
        pts
    }

    /// Panel (b)'s legend: each highlighted object, the contact segment and the arm (or the
    /// arm at rest), and the path.
    fn plane_legend(&self) -> Vec<LegendEntry> {
        let mut entries = Vec::new();
        for (k, h) in self.highlights.iter().enumerate() {
            let c = self.color(h.set.hit_time);
            entries.push(LegendEntry::new(
                Glyph::Patch(lighten(c, 0.75), c),
                format!(
                    "P{}: object at t = {:.2} s, angle {:.2} rad",
                    k + 1,
                    h.set.hit_time,
                    h.set.object.angle
                ),
            ));
        }
        if !self.highlights.is_empty() {
            entries.push(LegendEntry::new(
                Glyph::Line(CONTACT, 6.0),
                "contact segment (feasible poses)",
            ));
            entries.push(LegendEntry::new(
                Glyph::Arm(style::LINK, style::BAT),
                "arm in a feasible pose",
            ));
        } else {
            entries.push(LegendEntry::new(
                Glyph::Arm(style::LINK, style::BAT),
                "arm at rest (no feasible pose)",
            ));
        }
        entries.push(LegendEntry::new(
            Glyph::Dashed(style::QUIET, 1.5),
            "centre of mass path",
        ));
        entries
    }

    /// Each highlighted object (its outline of `outlines`) filled in its colour, with its
    /// centre, the arm in its drawn poses (the later ones faded) and its contact segments.
    fn draw_highlighted_plane<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
        outlines: &[Vec<(f64, f64)>],
    ) -> Result<(), VizError> {
        let s = ax.style;
        for (h, outline) in self.highlights.iter().zip(outlines) {
            let c = self.color(h.set.hit_time);
            ax.outline(outline, s.stroke(c, 1.5), Some(s.fill(lighten(c, 0.75))))?;
            ax.marker(xy(h.set.object.position), Marker::Disc, 2.5, c)?;
            for (j, p) in h.drawn.iter().enumerate() {
                let look = if j == 0 {
                    ArmLook::default()
                } else {
                    ArmLook::default().faded(0.45)
                };
                ax.arm(&self.arm, p.theta, &look)?;
            }
            for seg in h.set.contact_segments() {
                draw_segment(ax, &seg, 7.0)?;
            }
        }
        Ok(())
    }

    /// (c): each highlighted object enlarged, with its contact segment and the bat.
    fn draw_zooms<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let area = draw::titled(area, "(c) contact segments, enlarged", style)?;
        let n = self.highlights.len().max(1);
        let cells = area.split_evenly((n, 1));
        let radius = self.shape.as_shape().bounding_radius();
        for (k, (hl, cell)) in self.highlights.iter().zip(cells.iter()).enumerate() {
            let c = self.color(hl.set.hit_time);
            let o = hl.set.object.position;
            let r = 1.35 * radius;
            let bounds = Bounds {
                x0: o.x - r,
                x1: o.x + r,
                y0: o.y - r,
                y1: o.y + r,
            };
            let title = format!("P{}: t = {:.2} s", k + 1, hl.set.hit_time);
            let cell = draw::titled(cell, &title, style)?;
            let spec = AxesSpec {
                equal_aspect: true,
                x_label_area: 56.0,
                y_label_area: 92.0,
                ..AxesSpec::default()
            };
            let mut ax = draw::axes(&cell, bounds, &spec, style)?;
            let s = *style;
            let outline: Vec<(f64, f64)> = world_outline(&self.shape, &hl.set.object)
                .into_iter()
                .map(xy)
                .collect();
            ax.outline(&outline, s.stroke(c, 1.5), Some(s.fill(lighten(c, 0.75))))?;
            ax.marker(xy(o), Marker::Disc, 3.0, c)?;
            for (j, p) in hl.drawn.iter().enumerate() {
                let (b0, b1) = self.arm.bat_segment(p.theta);
                let look = if j == 0 {
                    ArmLook::default()
                } else {
                    ArmLook::default().faded(0.45)
                };
                ax.line(
                    &[xy(self.arm.joint2(p.theta)), xy(b0)],
                    s.stroke(look.link, look.width),
                )?;
                ax.line(&[xy(b0), xy(b1)], s.stroke(look.bat, look.width * 1.6))?;
            }
            let segments = hl.set.contact_segments();
            for seg in &segments {
                draw_segment(&mut ax, seg, 10.0)?;
            }
            let length: f64 = segments.iter().map(|seg| polyline_length(seg)).sum();
            let b = ax.bounds;
            let note = if length < POINT_CONTACT {
                "contact at a vertex".to_string()
            } else {
                format!("contact arc {:.1} mm", 1000.0 * length)
            };
            ax.text(
                &note,
                (b.x0, b.y1),
                (8.0, 8.0),
                Pos::new(HPos::Left, VPos::Top),
                LEGEND_FONT,
                style::INK,
            )?;
        }
        Ok(())
    }
}

/// Colour of contact segments (the paper draws them in the curve's colour; red reads better).
const CONTACT: RGBColor = RGBColor(230, 20, 60);

/// A contact segment: a thick red polyline with a dark rim, or a dot for a single point.
fn draw_segment<DB: DrawingBackend>(
    ax: &mut draw::Axes<DB>,
    seg: &[(f64, f64)],
    width: f64,
) -> Result<(), VizError> {
    let s = ax.style;
    if seg.len() == 1 || polyline_length(seg) < POINT_CONTACT {
        ax.marker(seg[0], Marker::Disc, width * 0.6, CONTACT)
    } else {
        ax.line(seg, s.stroke(style::INK, width + 3.0))?;
        ax.line(seg, s.stroke(CONTACT, width))
    }
}

/// A contact segment shorter than this (m) is drawn as a point: 0.05 mm is below a pixel at
/// any zoom used here (a polygon's vertex contacts have length 0 exactly).
const POINT_CONTACT: f64 = 5e-5;

/// Length of a polyline (m).
pub fn polyline_length(points: &[(f64, f64)]) -> f64 {
    points
        .windows(2)
        .map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt())
        .sum()
}

/// Points along the drawn arm (for keeping legends off it).
fn arm_points(arm: &ArmParams, theta: [f64; 2]) -> Vec<(f64, f64)> {
    let (_, b1) = arm.bat_segment(theta);
    let j2 = arm.joint2(theta);
    (0..=20)
        .flat_map(|k| {
            let u = k as f64 / 20.0;
            [xy(j2 * u), xy(j2 + (b1 - j2) * u)]
        })
        .collect()
}
