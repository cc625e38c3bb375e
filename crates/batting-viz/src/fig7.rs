//! Fig. 7: the whole batting in the plane: the arm at several times during the swing
//! ([`swing_state`] with the plan's timing from the initial pose), the object's outline at
//! regular times along its incoming and outgoing paths, both trajectories, the contact point,
//! the target, and an inset with the object in its body frame (the paper's inset).

use crate::draw::{self, ArmLook, AxesSpec, Corner, Glyph, LegendEntry, Marker};
use crate::fig6::arm_points;
use crate::geometry::{body_outline, flight_path, world_outline, xy, Bounds};
use crate::style::{self, lighten, Style, LEGEND_FONT};
use crate::{Figure, VizError};
use batting::arm::ArmParams;
use batting::flight::ObjectState;
use batting::math::Vec2;
use batting::motion::swing_state;
use batting::planner::{Plan, PlanOutcome};
use batting::scenario::Scenario;
use batting::shapes::ObjectShape;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Fig. 7 settings. Defaults are documented per field.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig7Settings {
    /// Arm poses drawn from the start of the swing to the impact, both included. Default 6.
    pub arm_poses: usize,
    /// Time between drawn object outlines (s). Default: a round step giving about 8 outlines
    /// before the impact.
    pub object_step: Option<f64>,
    /// Draw the inset with the object in its body frame. Default true.
    pub inset: bool,
}

impl Default for Fig7Settings {
    fn default() -> Self {
        Fig7Settings {
            arm_poses: 6,
            object_step: None,
            inset: true,
        }
    }
}

/// Width of Fig. 7 (logical px).
const FIG7_WIDTH: u32 = 1600;

/// Most outlines drawn per path (keeps a long flight readable and the file small).
pub const MAX_OUTLINES: usize = 60;

/// An arm pose during the swing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingPose {
    /// Absolute time (s).
    pub time: f64,
    /// Joint angles (rad).
    pub theta: [f64; 2],
}

/// The object at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectPose {
    /// Absolute time (s).
    pub time: f64,
    /// State.
    pub state: ObjectState,
}

/// The data of Fig. 7.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig7 {
    /// Scenario name.
    pub scenario: String,
    /// The arm.
    pub arm: ArmParams,
    /// The object's boundary.
    pub shape: ObjectShape,
    /// The target (m).
    pub target: Vec2,
    /// The plan.
    pub plan: Plan,
    /// Arm poses from the swing start to the impact.
    pub swing: Vec<SwingPose>,
    /// The object before the impact, from the throw.
    pub incoming: Vec<ObjectPose>,
    /// The object after the impact, up to the closest approach to the target.
    pub outgoing: Vec<ObjectPose>,
    /// Incoming centre-of-mass path (m).
    pub incoming_path: Vec<Vec2>,
    /// Outgoing centre-of-mass path (m), a little past the closest approach.
    pub outgoing_path: Vec<Vec2>,
    /// Time between outlines before the impact (s).
    pub object_step: f64,
    /// Time between outlines after the impact (s).
    pub outgoing_step: f64,
    /// Figure height (logical px), from the aspect of the scene.
    pub height: u32,
    /// Whether to draw the body-frame inset.
    pub inset: bool,
}

/// A round step near `span / count`: 1, 2 or 5 times a power of ten (s).
pub fn round_step(span: f64, count: f64) -> f64 {
    let raw = (span / count.max(1.0)).abs().max(1e-6);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw * 0.999)
        .unwrap_or(10.0 * p)
}

impl Fig7 {
    /// Plan the scenario and lay out the batting.
    pub fn compute(scenario: &Scenario, settings: &Fig7Settings) -> Result<Fig7, VizError> {
        if settings.arm_poses < 2 || settings.arm_poses > 50 {
            return Err(VizError::Settings(format!(
                "fig7 arm_poses must be in 2..=50, got {}",
                settings.arm_poses
            )));
        }
        let plan = planned(scenario)?;
        let problem = &scenario.problem;
        let g = problem.gravity;
        let arm = problem.arm.clone();
        let swing = swing_poses(&arm, &plan, settings.arm_poses);
        let before = plan.hit_time - scenario.throw_time;
        let after = (plan.arrival_time - plan.hit_time).max(0.0);
        let (step, outgoing_step) = object_steps(settings, before, after)?;
        let outgoing_state = ObjectState {
            position: plan.object_at_impact.position,
            angle: plan.object_at_impact.angle,
            velocity: plan.impact.object_velocity,
            angular_velocity: plan.impact.object_angular_velocity,
        };
        let incoming = incoming_poses(scenario, before, step);
        let outgoing = outgoing_poses(&outgoing_state, plan.hit_time, after, outgoing_step, g);
        let mut fig = Fig7 {
            scenario: scenario.name.clone(),
            arm,
            shape: problem.object.shape.clone(),
            target: problem.target,
            incoming_path: flight_path(&scenario.throw, g, before, 200),
            outgoing_path: flight_path(&outgoing_state, g, after * 1.08, 200),
            plan,
            swing,
            incoming,
            outgoing,
            object_step: step,
            outgoing_step,
            height: 1000,
            inset: settings.inset,
        };
        fig.height = fig.fitted_height();
        Ok(fig)
    }

    /// As tall as the scene needs at the figure's width (logical px), so that little of it is
    /// empty: 800 to 1500, 1000 without a scene.
    fn fitted_height(&self) -> u32 {
        match Bounds::of(self.scene_points()) {
            Some(b) => {
                let (w, h) = ((b.x1 - b.x0).max(1e-3), (b.y1 - b.y0).max(1e-3));
                let plot_w = FIG7_WIDTH as f64 - 150.0;
                let extra = 150.0 + draw::legend_height(&self.legend_entries()) + 20.0;
                (plot_w * h / w * 1.1 + extra).clamp(800.0, 1500.0) as u32
            }
            None => self.height,
        }
    }

    /// Every point the scene must show (m).
    fn scene_points(&self) -> Vec<(f64, f64)> {
        let mut pts: Vec<(f64, f64)> = self.incoming_path.iter().map(|p| xy(*p)).collect();
        pts.extend(self.outgoing_path.iter().map(|p| xy(*p)));
        for p in &self.swing {
            pts.extend(arm_points(&self.arm, p.theta));
        }
        for o in self.incoming.iter().chain(&self.outgoing) {
            pts.extend(world_outline(&self.shape, &o.state).into_iter().map(xy));
        }
        pts.push(xy(self.target));
        pts
    }

    fn legend_entries(&self) -> Vec<LegendEntry> {
        let plan = &self.plan;
        let first = self
            .swing
            .first()
            .map(|p| p.time)
            .unwrap_or(plan.motion_start_time);
        let pose_step = if self.swing.len() > 1 {
            plan.timing.tau / (self.swing.len() - 1) as f64
        } else {
            0.0
        };
        vec![
            LegendEntry::new(
                Glyph::Arm(lighten(style::LINK, 0.6), lighten(style::BAT, 0.6)),
                format!(
                    "arm every {:.3} s from the swing start, t = {:.3} s",
                    pose_step, first
                ),
            ),
            LegendEntry::new(
                Glyph::Arm(style::LINK, style::BAT),
                format!("arm at impact, t = {:.3} s", plan.hit_time),
            ),
            LegendEntry::new(
                Glyph::Patch(lighten(style::INCOMING, 0.75), style::INCOMING),
                format!("object before impact, every {} s", trim(self.object_step)),
            ),
            LegendEntry::new(
                Glyph::Patch(lighten(style::OUTGOING, 0.75), style::OUTGOING),
                format!("object after impact, every {} s", trim(self.outgoing_step)),
            ),
            LegendEntry::new(Glyph::Line(style::INCOMING, 2.5), "incoming trajectory"),
            LegendEntry::new(Glyph::Line(style::OUTGOING, 2.5), "outgoing trajectory"),
            LegendEntry::new(
                Glyph::Marker(Marker::Disc, style::INK, 4.0),
                "contact point",
            ),
            LegendEntry::new(
                Glyph::Marker(Marker::Cross, style::TARGET, 8.0),
                format!(
                    "target, reached at t = {:.3} s (miss {:.1e} m)",
                    plan.arrival_time, plan.miss_distance
                ),
            ),
        ]
    }
}

/// The scenario's plan, or why there is none.
fn planned(scenario: &Scenario) -> Result<Plan, VizError> {
    match scenario.plan() {
        PlanOutcome::Planned(p) => Ok(*p),
        PlanOutcome::Infeasible(inf) => Err(VizError::NoPlan {
            scenario: scenario.name.clone(),
            summary: inf.summary,
        }),
    }
}

/// `n` arm poses evenly in time from the swing's start to the impact (the plan's reference).
fn swing_poses(arm: &ArmParams, plan: &Plan, n: usize) -> Vec<SwingPose> {
    let tau = plan.timing.tau;
    (0..n)
        .map(|k| {
            let elapsed = tau * k as f64 / (n - 1) as f64;
            let (theta, _, _) = swing_state(arm.initial_angles, &plan.timing, elapsed);
            SwingPose {
                time: plan.motion_start_time + elapsed,
                theta,
            }
        })
        .collect()
}

/// The time between outlines (s) before and after the impact: the user's step for both, else
/// round steps giving about 8 over the `before` (s) and 5 over the `after` (s).
fn object_steps(settings: &Fig7Settings, before: f64, after: f64) -> Result<(f64, f64), VizError> {
    match settings.object_step {
        Some(s) if s.is_finite() && s > 0.0 => Ok((s, s)),
        Some(s) => Err(VizError::Settings(format!(
            "fig7 object_step must be positive, got {s}"
        ))),
        None => Ok((round_step(before, 8.0), round_step(after, 5.0))),
    }
}

/// The thrown object every `step` (s) from the throw until just before the impact, `before`
/// (s) later.
fn incoming_poses(scenario: &Scenario, before: f64, step: f64) -> Vec<ObjectPose> {
    let g = scenario.problem.gravity;
    (0..MAX_OUTLINES)
        .map(|k| k as f64 * step)
        .take_while(|dt| *dt < before - 0.3 * step)
        .map(|dt| ObjectPose {
            time: scenario.throw_time + dt,
            state: scenario.throw.after(dt, g),
        })
        .collect()
}

/// The batted object (in `state` at `hit_time`, s) every `step` (s) after the impact up to
/// its closest approach, `after` (s) later.
fn outgoing_poses(
    state: &ObjectState,
    hit_time: f64,
    after: f64,
    step: f64,
    g: f64,
) -> Vec<ObjectPose> {
    (1..MAX_OUTLINES)
        .map(|k| k as f64 * step)
        .take_while(|dt| *dt <= after + 1e-9)
        .map(|dt| ObjectPose {
            time: hit_time + dt,
            state: state.after(dt, g),
        })
        .collect()
}

impl Figure for Fig7 {
    fn size(&self) -> (u32, u32) {
        (FIG7_WIDTH, self.height)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), VizError> {
        let area = draw::titled(
            root,
            &format!(
                "Batting the {} object of scenario {} to the target",
                self.shape.kind(),
                self.scenario
            ),
            style,
        )?;
        let pts = self.scene_points();
        let entries = self.legend_entries();
        let mut ax = draw::plane_axes(&area, &pts, 0.04, &entries, style)?;
        self.draw_flight(&mut ax)?;
        ax.base()?;
        self.draw_swing(&mut ax)?;
        self.draw_impact(&mut ax)?;
        self.label_first_outline(&mut ax)?;
        let corner = ax.free_corner(&entries, &pts, 10.0)?;
        draw::legend(&ax.plot_area(), &entries, corner, 10.0, style)?;
        if self.inset {
            let opposite = match corner {
                Corner::UpperLeft => Corner::UpperRight,
                Corner::UpperRight => Corner::UpperLeft,
                Corner::LowerLeft => Corner::LowerRight,
                Corner::LowerRight => Corner::LowerLeft,
            };
            self.draw_inset(&ax.plot_area(), opposite, style)?;
        }
        Ok(())
    }
}

impl Fig7 {
    /// The object's outline in `state` (m).
    fn outline_at(&self, state: &ObjectState) -> Vec<(f64, f64)> {
        world_outline(&self.shape, state)
            .into_iter()
            .map(xy)
            .collect()
    }

    /// Both centre-of-mass paths and the object's outlines along them, each in its colour.
    fn draw_flight<DB: DrawingBackend>(&self, ax: &mut draw::Axes<'_, DB>) -> Result<(), VizError> {
        let s = ax.style;
        let incoming_path: Vec<(f64, f64)> = self.incoming_path.iter().map(|p| xy(*p)).collect();
        let outgoing_path: Vec<(f64, f64)> = self.outgoing_path.iter().map(|p| xy(*p)).collect();
        ax.line(&incoming_path, s.stroke(style::INCOMING, 2.5))?;
        ax.line(&outgoing_path, s.stroke(style::OUTGOING, 2.5))?;
        for (poses, c) in [
            (&self.incoming, style::INCOMING),
            (&self.outgoing, style::OUTGOING),
        ] {
            for o in poses {
                ax.outline(
                    &self.outline_at(&o.state),
                    s.stroke(c, 1.3),
                    Some(s.fill(lighten(c, 0.75))),
                )?;
            }
        }
        Ok(())
    }

    /// The arm during the swing, thin and fading towards the impact (the pose at the impact
    /// is [`Fig7::draw_impact`]'s).
    fn draw_swing<DB: DrawingBackend>(&self, ax: &mut draw::Axes<'_, DB>) -> Result<(), VizError> {
        let n = self.swing.len();
        for (k, p) in self.swing.iter().enumerate() {
            if k + 1 == n {
                continue;
            }
            let fade = 0.75 - 0.45 * k as f64 / (n - 1).max(1) as f64;
            let look = ArmLook {
                width: 3.5,
                joints: false,
                ..ArmLook::default().faded(fade)
            };
            ax.arm(&self.arm, p.theta, &look)?;
        }
        Ok(())
    }

    /// The impact: the object there, the arm in the planned pose, the contact point; and the
    /// target.
    fn draw_impact<DB: DrawingBackend>(&self, ax: &mut draw::Axes<'_, DB>) -> Result<(), VizError> {
        let s = ax.style;
        let plan = &self.plan;
        ax.outline(
            &self.outline_at(&plan.object_at_impact),
            s.stroke(style::INK, 1.8),
            Some(s.fill(lighten(style::INCOMING, 0.5))),
        )?;
        ax.arm(&self.arm, plan.theta, &ArmLook::default())?;
        ax.marker(xy(plan.contact_point), Marker::Disc, 4.0, style::INK)?;
        ax.marker(xy(self.target), Marker::Cross, 10.0, style::TARGET)
    }

    /// The first outline's time, under it: the throws rise from there, so it is free.
    fn label_first_outline<DB: DrawingBackend>(
        &self,
        ax: &mut draw::Axes<'_, DB>,
    ) -> Result<(), VizError> {
        let Some(first) = self.incoming.first() else {
            return Ok(());
        };
        let bottom = self
            .outline_at(&first.state)
            .into_iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min);
        ax.text(
            &format!("t = {:.2} s", first.time),
            (first.state.position.x, bottom),
            (0.0, 8.0),
            Pos::new(HPos::Center, VPos::Top),
            LEGEND_FONT,
            style::INK,
        )
    }
}

/// A step in seconds without trailing zeros.
fn trim(v: f64) -> String {
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Size of the body-frame inset (logical px).
const INSET: f64 = 300.0;

impl Fig7 {
    /// The object in its body frame (zero rotation, centre of mass at the origin).
    fn draw_inset<DB: DrawingBackend>(
        &self,
        plot: &DrawingArea<DB, Shift>,
        corner: Corner,
        style: &Style,
    ) -> Result<(), VizError> {
        let (aw, ah) = plot.dim_in_pixel();
        let size = style.upx(INSET);
        let inset = style.px(10.0);
        let (x0, y0) = match corner {
            Corner::UpperLeft => (inset, inset),
            Corner::UpperRight => (aw as i32 - size as i32 - inset, inset),
            Corner::LowerLeft => (inset, ah as i32 - size as i32 - inset),
            Corner::LowerRight => (
                aw as i32 - size as i32 - inset,
                ah as i32 - size as i32 - inset,
            ),
        };
        let area = plot.clone().shrink((x0.max(0), y0.max(0)), (size, size));
        area.fill(&WHITE)?;
        area.draw(&Rectangle::new(
            [(0, 0), (size as i32 - 1, size as i32 - 1)],
            style.stroke(style::QUIET, 1.0),
        ))?;
        let small = Style {
            scale: style.scale * 0.8,
        };
        let area = draw::titled(&area, "body frame, x and y (m)", &small)?;
        let body: Vec<(f64, f64)> = body_outline(&self.shape).into_iter().map(xy).collect();
        let r = self.shape.as_shape().bounding_radius() * 1.3;
        let bounds = Bounds {
            x0: -r,
            x1: r,
            y0: -r,
            y1: r,
        };
        let spec = AxesSpec {
            title: "",
            x_desc: "",
            y_desc: "",
            equal_aspect: true,
            x_label_area: 34.0,
            y_label_area: 70.0,
            margin: 6.0,
            headroom: 0.0,
            ticks: 4,
        };
        let mut ax = draw::axes(&area, bounds, &spec, &small)?;
        let s = *style;
        let c = style::INCOMING;
        ax.outline(&body, s.stroke(c, 1.5), Some(s.fill(lighten(c, 0.7))))?;
        ax.line(&[(0.0, 0.0), (0.6 * r, 0.0)], s.stroke(style::INK, 1.5))?;
        ax.line(&[(0.0, 0.0), (0.0, 0.6 * r)], s.stroke(style::INK, 1.5))?;
        ax.marker((0.0, 0.0), Marker::Disc, 3.0, style::INK)?;
        ax.text(
            "centre of mass",
            (0.0, 0.0),
            (-5.0, 5.0),
            Pos::new(HPos::Right, VPos::Top),
            LEGEND_FONT * 0.8,
            style::INK,
        )?;
        Ok(())
    }
}
