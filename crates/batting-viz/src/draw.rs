//! Drawing primitives shared by the figures: axes with units, clipped lines and fills, the arm,
//! objects, markers, legends and colour bars.

use crate::geometry::{clip_polygon, clip_polyline, xy, Bounds};
use crate::style::{
    self, lighten, viridis, Style, AXIS_FONT, INK, LEGEND_FONT, TICK_FONT, TITLE_FONT,
};
use crate::VizError;
use batting::arm::ArmParams;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A 2D chart with f64 axes.
pub type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
/// A chart's plotting area, in data coordinates on both axes.
pub type PlotArea<DB> = DrawingArea<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// How a set of axes is laid out.
#[derive(Debug, Clone)]
pub struct AxesSpec<'s> {
    /// Panel title drawn above the plot, or empty.
    pub title: &'s str,
    /// x-axis description with unit.
    pub x_desc: &'s str,
    /// y-axis description with unit.
    pub y_desc: &'s str,
    /// Equal scale on both axes (plane plots): the bounds grow to the plot's pixel aspect.
    pub equal_aspect: bool,
    /// Height of the x label area (logical px).
    pub x_label_area: f64,
    /// Width of the y label area (logical px).
    pub y_label_area: f64,
    /// Outer margin (logical px).
    pub margin: f64,
    /// Free space kept above the data for a legend (logical px); 0 for none.
    pub headroom: f64,
    /// About how many tick labels per axis.
    pub ticks: usize,
}

impl Default for AxesSpec<'_> {
    fn default() -> Self {
        AxesSpec {
            title: "",
            x_desc: "x (m)",
            y_desc: "y (m)",
            equal_aspect: false,
            x_label_area: 62.0,
            y_label_area: 86.0,
            margin: 14.0,
            headroom: 0.0,
            ticks: 7,
        }
    }
}

/// A chart with its data bounds and the style it is drawn in.
pub struct Axes<'a, DB: DrawingBackend> {
    /// The plotters chart.
    pub chart: Chart2d<'a, DB>,
    /// The data range shown.
    pub bounds: Bounds,
    /// Sizes.
    pub style: Style,
}

/// Number of decimals that tell apart `ticks` tick labels over `range`.
fn tick_decimals(range: f64, ticks: usize) -> usize {
    let step = (range / ticks.max(2).saturating_sub(1) as f64)
        .abs()
        .max(1e-12);
    (-step.log10().floor()).max(0.0) as usize
}

/// A number for a tick label, with a typographic minus.
pub fn format_number(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string() // no "−0.0"
    } else {
        s
    };
    s.replace('-', "\u{2212}")
}

/// Title text above a panel; returns the area below it.
pub fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    style: &Style,
) -> Result<DrawingArea<DB, Shift>, VizError> {
    if title.is_empty() {
        return Ok(area.clone());
    }
    let h = style.px(TITLE_FONT * 1.6);
    let (top, rest) = area.split_vertically(h);
    let (w, _) = top.dim_in_pixel();
    let font = style
        .font(TITLE_FONT)
        .pos(Pos::new(HPos::Center, VPos::Center));
    top.draw(&Text::new(title.to_string(), (w as i32 / 2, h / 2), font))?;
    Ok(rest)
}

/// Equal-aspect axes for a view of the plane (x, y in m) holding `points`, padded by
/// `pad` of their extent, with room above them for a legend of `entries`.
pub fn plane_axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    points: &[(f64, f64)],
    pad: f64,
    entries: &[LegendEntry],
    style: &Style,
) -> Result<Axes<'a, DB>, VizError> {
    let bounds = Bounds::of(points.iter().copied())
        .map(|b| b.padded(pad, 0.3))
        .unwrap_or(Bounds {
            x0: -1.0,
            x1: 1.0,
            y0: -1.0,
            y1: 1.0,
        });
    let spec = AxesSpec {
        equal_aspect: true,
        headroom: legend_height(entries) + 20.0,
        ..AxesSpec::default()
    };
    axes(area, bounds, &spec, style)
}

/// Build axes on `area` showing `bounds` (grown for equal aspect if asked) and draw the mesh.
pub fn axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    bounds: Bounds,
    spec: &AxesSpec,
    style: &Style,
) -> Result<Axes<'a, DB>, VizError> {
    let build = |b: &Bounds| {
        ChartBuilder::on(area)
            .margin(style.px(spec.margin))
            .margin_right(style.px(spec.margin * 2.0))
            .x_label_area_size(style.px(spec.x_label_area))
            .y_label_area_size(style.px(spec.y_label_area))
            .build_cartesian_2d(b.x0..b.x1, b.y0..b.y1)
    };
    let mut bounds = bounds;
    let proper = |a: f64, b: f64| b.partial_cmp(&a) == Some(std::cmp::Ordering::Greater);
    if !proper(bounds.x0, bounds.x1) || !proper(bounds.y0, bounds.y1) {
        bounds = bounds.padded(0.0, 1.0);
    }
    let mut chart = build(&bounds)?;
    if spec.headroom > 0.0 {
        let (_, h) = chart.plotting_area().dim_in_pixel();
        let f = (style.scale * spec.headroom / h.max(1) as f64).min(0.6);
        bounds.y1 = bounds.y0 + (bounds.y1 - bounds.y0) / (1.0 - f);
        chart = build(&bounds)?;
    }
    if spec.equal_aspect {
        let (w, h) = chart.plotting_area().dim_in_pixel();
        if w > 0 && h > 0 {
            bounds = bounds.with_aspect(w as f64 / h as f64);
            chart = build(&bounds)?;
        }
    }
    let (dx, dy) = (
        tick_decimals(bounds.x1 - bounds.x0, spec.ticks),
        tick_decimals(bounds.y1 - bounds.y0, spec.ticks),
    );
    let fx = move |v: &f64| format_number(*v, dx);
    let fy = move |v: &f64| format_number(*v, dy);
    let mut mesh = chart.configure_mesh();
    if !spec.x_desc.is_empty() {
        mesh.x_desc(spec.x_desc);
    }
    if !spec.y_desc.is_empty() {
        mesh.y_desc(spec.y_desc);
    }
    mesh.axis_desc_style(style.font(AXIS_FONT))
        .label_style(style.font(TICK_FONT))
        .bold_line_style(style.stroke(style::GRID, 1.0))
        .light_line_style(TRANSPARENT)
        .axis_style(style.stroke(INK, 1.5))
        .set_all_tick_mark_size(style.px(6.0))
        .x_labels(spec.ticks)
        .y_labels(spec.ticks)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .draw()?;
    Ok(Axes {
        chart,
        bounds,
        style: *style,
    })
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Marker {
    /// A diagonal cross ×.
    Cross,
    /// A filled disc with a dark rim.
    Disc,
    /// A ring.
    Ring,
    /// A filled square.
    Square,
}

/// How the arm is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLook {
    /// Colour of the links.
    pub link: RGBColor,
    /// Colour of the bat.
    pub bat: RGBColor,
    /// Link width (logical px); the bat is drawn 1.6 times wider.
    pub width: f64,
    /// Draw the joints as rings.
    pub joints: bool,
}

impl Default for ArmLook {
    fn default() -> Self {
        ArmLook {
            link: style::LINK,
            bat: style::BAT,
            width: 5.0,
            joints: true,
        }
    }
}

impl ArmLook {
    /// The same look, lightened towards white by `amount`.
    pub fn faded(&self, amount: f64) -> ArmLook {
        ArmLook {
            link: lighten(self.link, amount),
            bat: lighten(self.bat, amount),
            ..*self
        }
    }
}

impl<'a, DB: DrawingBackend> Axes<'a, DB> {
    /// A polyline, clipped to the visible range.
    pub fn line(&mut self, points: &[(f64, f64)], style: ShapeStyle) -> Result<(), VizError> {
        for piece in clip_polyline(points, &self.bounds) {
            self.chart
                .plotting_area()
                .draw(&PathElement::new(piece, style))?;
        }
        Ok(())
    }

    /// A dashed polyline (dash and gap in logical px), clipped.
    pub fn dashed(
        &mut self,
        points: &[(f64, f64)],
        style: ShapeStyle,
        dash: f64,
        gap: f64,
    ) -> Result<(), VizError> {
        let (d, g) = (self.style.px(dash).max(1), self.style.px(gap).max(1));
        for piece in clip_polyline(points, &self.bounds) {
            self.chart
                .plotting_area()
                .draw(&DashedPathElement::new(piece, d, g, style))?;
        }
        Ok(())
    }

    /// A filled polygon, clipped.
    pub fn fill(&mut self, points: &[(f64, f64)], style: ShapeStyle) -> Result<(), VizError> {
        let clipped = clip_polygon(points, &self.bounds);
        if clipped.len() >= 3 {
            self.chart
                .plotting_area()
                .draw(&Polygon::new(clipped, style))?;
        }
        Ok(())
    }

    /// A closed outline, optionally filled.
    pub fn outline(
        &mut self,
        points: &[(f64, f64)],
        stroke: ShapeStyle,
        fill: Option<ShapeStyle>,
    ) -> Result<(), VizError> {
        if let Some(f) = fill {
            self.fill(points, f)?;
        }
        let mut closed = points.to_vec();
        if let Some(&first) = points.first() {
            closed.push(first);
        }
        self.line(&closed, stroke)
    }

    /// A marker of `size` logical px at a data point (skipped if outside the range).
    pub fn marker(
        &mut self,
        p: (f64, f64),
        marker: Marker,
        size: f64,
        color: RGBColor,
    ) -> Result<(), VizError> {
        if !self.bounds.contains(p) {
            return Ok(());
        }
        let s = self.style;
        let r = s.px(size).max(1);
        let area = self.chart.plotting_area();
        match marker {
            Marker::Cross => area.draw(&Cross::new(p, r, s.stroke(color, size * 0.35)))?,
            Marker::Disc => {
                area.draw(&Circle::new(p, r, s.fill(color)))?;
                area.draw(&Circle::new(p, r, s.stroke(INK, 1.5)))?;
            }
            Marker::Ring => {
                area.draw(&Circle::new(p, r, s.fill(WHITE)))?;
                area.draw(&Circle::new(p, r, s.stroke(color, 2.0)))?;
            }
            Marker::Square => area.draw(&Rectangle::new(
                [p, p],
                ShapeStyle {
                    color: color.to_rgba(),
                    filled: true,
                    stroke_width: s.upx(size * 2.0),
                },
            ))?,
        }
        Ok(())
    }

    /// Text at a data point, offset by `(dx, dy)` logical px, anchored by `pos`, on a
    /// translucent white box so that it stays readable over lines.
    pub fn text(
        &mut self,
        text: &str,
        p: (f64, f64),
        offset: (f64, f64),
        pos: Pos,
        size: f64,
        color: RGBColor,
    ) -> Result<(), VizError> {
        if !self.bounds.contains(p) {
            return Ok(());
        }
        let s = self.style;
        let font = s.font(size).pos(pos).color(&color);
        let (dx, dy) = (s.px(offset.0), s.px(offset.1));
        let (w, h) = self.chart.plotting_area().estimate_text_size(text, &font)?;
        let (w, h) = (w as i32, h as i32);
        let x0 = match pos.h_pos {
            HPos::Left => dx,
            HPos::Center => dx - w / 2,
            HPos::Right => dx - w,
        };
        let y0 = match pos.v_pos {
            VPos::Top => dy,
            VPos::Center => dy - h / 2,
            VPos::Bottom => dy - h,
        };
        let pad = s.px(2.0);
        let halo = EmptyElement::at(p)
            + Rectangle::new(
                [(x0 - pad, y0 - pad), (x0 + w + pad, y0 + h + pad)],
                s.fill_alpha(WHITE, 0.8),
            );
        self.chart.plotting_area().draw(&halo)?;
        let element = EmptyElement::at(p) + Text::new(text.to_string(), (dx, dy), font);
        self.chart.plotting_area().draw(&element)?;
        Ok(())
    }

    /// The corner of the plot where a legend box covers the fewest of `points` (data units).
    pub fn free_corner(
        &self,
        entries: &[LegendEntry],
        points: &[(f64, f64)],
        inset: f64,
    ) -> Result<Corner, VizError> {
        let area = self.plot_area();
        let (w, h) = legend_size(&area, entries, &self.style)?;
        let (aw, ah) = area.dim_in_pixel();
        let (aw, ah) = (aw as i32, ah as i32);
        let ((px0, _), (py0, _)) = {
            let (xr, yr) = self.chart.plotting_area().get_pixel_range();
            ((xr.start, xr.end), (yr.start, yr.end))
        };
        let i = self.style.px(inset);
        let mut best = (usize::MAX, Corner::UpperRight);
        for corner in [
            Corner::UpperRight,
            Corner::UpperLeft,
            Corner::LowerRight,
            Corner::LowerLeft,
        ] {
            let (x0, y0) = corner_origin(corner, (aw, ah), (w, h), i);
            let covered = points
                .iter()
                .filter(|p| self.bounds.contains(**p))
                .filter(|p| {
                    let (x, y) = self.chart.backend_coord(p);
                    let (x, y) = (x - px0, y - py0);
                    x >= x0 && x <= x0 + w && y >= y0 && y <= y0 + h
                })
                .count();
            if covered < best.0 {
                best = (covered, corner);
            }
        }
        Ok(best.1)
    }

    /// Draw a legend in the plot corner that hides the fewest of `points`.
    pub fn legend_avoiding(
        &self,
        entries: &[LegendEntry],
        points: &[(f64, f64)],
    ) -> Result<(), VizError> {
        let corner = self.free_corner(entries, points, 10.0)?;
        legend(&self.plot_area(), entries, corner, 10.0, &self.style)
    }

    /// The arm at joint angles `theta` (rad): links J₁–J₂–bat, the bat, the joints, the base.
    pub fn arm(
        &mut self,
        arm: &ArmParams,
        theta: [f64; 2],
        look: &ArmLook,
    ) -> Result<(), VizError> {
        let s = self.style;
        let j2 = xy(arm.joint2(theta));
        let link2_end = xy(arm.link2_point(theta, arm.l2));
        let (b0, b1) = arm.bat_segment(theta);
        self.line(
            &[(0.0, 0.0), j2, link2_end],
            s.stroke(look.link, look.width),
        )?;
        self.line(&[xy(b0), xy(b1)], s.stroke(look.bat, look.width * 1.6))?;
        if look.joints {
            for p in [(0.0, 0.0), j2] {
                self.marker(p, Marker::Ring, look.width * 0.9, look.link)?;
            }
        }
        Ok(())
    }

    /// The arm's base at J₁: a small filled square.
    pub fn base(&mut self) -> Result<(), VizError> {
        self.marker((0.0, 0.0), Marker::Square, 5.0, INK)
    }

    /// The pixel-coordinate area of the plot rectangle (for legends inside the plot).
    pub fn plot_area(&self) -> DrawingArea<DB, Shift> {
        self.chart.plotting_area().strip_coord_spec()
    }
}

/// What a legend entry shows beside its label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Glyph {
    /// A solid line (colour, width in logical px).
    Line(RGBColor, f64),
    /// A dashed line (colour, width in logical px).
    Dashed(RGBColor, f64),
    /// A marker (shape, colour, size in logical px).
    Marker(Marker, RGBColor, f64),
    /// A filled swatch (fill, edge).
    Patch(RGBColor, RGBColor),
    /// A short arm: link and bat colours.
    Arm(RGBColor, RGBColor),
}

/// One legend line.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    /// The glyph.
    pub glyph: Glyph,
    /// The label.
    pub label: String,
}

impl LegendEntry {
    /// An entry.
    pub fn new(glyph: Glyph, label: impl Into<String>) -> Self {
        LegendEntry {
            glyph,
            label: label.into(),
        }
    }
}

/// Where a legend box goes inside an area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Corner {
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
}

const GLYPH_WIDTH: f64 = 38.0;
const LEGEND_PAD: f64 = 8.0;
const LEGEND_ROW: f64 = LEGEND_FONT * 1.45;

/// The size of a legend box (device px).
pub fn legend_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    style: &Style,
) -> Result<(i32, i32), VizError> {
    let font = style.font(LEGEND_FONT);
    let mut text_w = 0;
    for e in entries {
        let (w, _) = area.estimate_text_size(&e.label, &font)?;
        text_w = text_w.max(w as i32);
    }
    let w = style.px(LEGEND_PAD * 3.0 + GLYPH_WIDTH) + text_w;
    let h = style.px(LEGEND_PAD * 2.0 + LEGEND_ROW * entries.len() as f64);
    Ok((w, h))
}

/// The height of a legend box of `entries` (logical px).
pub fn legend_height(entries: &[LegendEntry]) -> f64 {
    LEGEND_PAD * 2.0 + LEGEND_ROW * entries.len() as f64
}

/// Draw a legend box in a corner of `area` (inset by `inset` logical px).
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    corner: Corner,
    inset: f64,
    style: &Style,
) -> Result<(), VizError> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, h) = legend_size(area, entries, style)?;
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (aw as i32, ah as i32);
    let origin = corner_origin(corner, (aw, ah), (w, h), style.px(inset));
    legend_at(area, entries, origin, style)
}

fn corner_origin(corner: Corner, (aw, ah): (i32, i32), (w, h): (i32, i32), i: i32) -> (i32, i32) {
    match corner {
        Corner::UpperLeft => (i, i),
        Corner::UpperRight => (aw - w - i, i),
        Corner::LowerLeft => (i, ah - h - i),
        Corner::LowerRight => (aw - w - i, ah - h - i),
    }
}

/// Draw a legend box with its top-left corner at `(x0, y0)` device px of `area`.
pub fn legend_at<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    (x0, y0): (i32, i32),
    style: &Style,
) -> Result<(), VizError> {
    let (w, h) = legend_size(area, entries, style)?;
    let s = *style;
    legend_box(area, [(x0, y0), (x0 + w, y0 + h)], style)?;
    let font = s.font(LEGEND_FONT).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, e) in entries.iter().enumerate() {
        let slot = GlyphSlot::row(x0, y0, k, style);
        draw_glyph(area, e.glyph, &slot, style)?;
        area.draw(&Text::new(
            e.label.clone(),
            (slot.x1 + s.px(LEGEND_PAD), slot.cy),
            font.clone(),
        ))?;
    }
    Ok(())
}

/// The legend's box: white, nearly opaque, with a quiet frame, over `corners` (device px).
fn legend_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    corners: [(i32, i32); 2],
    style: &Style,
) -> Result<(), VizError> {
    let s = *style;
    area.draw(&Rectangle::new(corners, s.fill_alpha(WHITE, 0.92)))?;
    area.draw(&Rectangle::new(corners, s.stroke(style::QUIET, 1.0)))?;
    Ok(())
}

/// Where a legend row's glyph goes (device px).
struct GlyphSlot {
    /// Left end of the glyph.
    x0: i32,
    /// Right end of the glyph (the label starts a pad after it).
    x1: i32,
    /// Its middle.
    mid: i32,
    /// The row's vertical centre.
    cy: i32,
}

impl GlyphSlot {
    /// The glyph of row `k` of a legend whose box has its top-left corner at `(x0, y0)`.
    fn row(x0: i32, y0: i32, k: usize, style: &Style) -> GlyphSlot {
        let s = *style;
        let cy = y0 + s.px(LEGEND_PAD + LEGEND_ROW * (k as f64 + 0.5));
        let gx0 = x0 + s.px(LEGEND_PAD);
        let gx1 = gx0 + s.px(GLYPH_WIDTH);
        GlyphSlot {
            x0: gx0,
            x1: gx1,
            mid: (gx0 + gx1) / 2,
            cy,
        }
    }
}

/// Draw one legend glyph (a line, dash, marker, patch or arm) in its slot.
fn draw_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    glyph: Glyph,
    slot: &GlyphSlot,
    style: &Style,
) -> Result<(), VizError> {
    let s = *style;
    let (gx0, gx1, gm, cy) = (slot.x0, slot.x1, slot.mid, slot.cy);
    match glyph {
        Glyph::Line(c, wd) => area.draw(&PathElement::new(
            vec![(gx0, cy), (gx1, cy)],
            s.stroke(c, wd),
        ))?,
        Glyph::Dashed(c, wd) => area.draw(&DashedPathElement::new(
            vec![(gx0, cy), (gx1, cy)],
            s.px(7.0),
            s.px(4.0),
            s.stroke(c, wd),
        ))?,
        Glyph::Marker(m, c, size) => draw_marker_glyph(area, m, c, size, (gm, cy), style)?,
        Glyph::Patch(fill, edge) => {
            let hh = s.px(LEGEND_FONT * 0.45);
            let corners = [(gx0, cy - hh), (gx1, cy + hh)];
            area.draw(&Rectangle::new(corners, s.fill(fill)))?;
            area.draw(&Rectangle::new(corners, s.stroke(edge, 1.0)))?;
        }
        Glyph::Arm(link, bat) => {
            area.draw(&PathElement::new(
                vec![(gx0, cy), (gm, cy)],
                s.stroke(link, 4.0),
            ))?;
            area.draw(&PathElement::new(
                vec![(gm, cy), (gx1, cy)],
                s.stroke(bat, 6.0),
            ))?;
        }
    }
    Ok(())
}

/// A legend's marker glyph of `size` logical px centred at `centre` (device px).
fn draw_marker_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    marker: Marker,
    c: RGBColor,
    size: f64,
    centre: (i32, i32),
    style: &Style,
) -> Result<(), VizError> {
    let s = *style;
    let r = s.px(size).max(1);
    let (gm, cy) = centre;
    match marker {
        Marker::Cross => area.draw(&Cross::new((gm, cy), r, s.stroke(c, size * 0.35)))?,
        Marker::Disc => {
            area.draw(&Circle::new((gm, cy), r, s.fill(c)))?;
            area.draw(&Circle::new((gm, cy), r, s.stroke(INK, 1.5)))?;
        }
        Marker::Ring => {
            area.draw(&Circle::new((gm, cy), r, s.fill(WHITE)))?;
            area.draw(&Circle::new((gm, cy), r, s.stroke(c, 2.0)))?;
        }
        Marker::Square => area.draw(&Rectangle::new(
            [(gm - r, cy - r), (gm + r, cy + r)],
            s.fill(c),
        ))?,
    }
    Ok(())
}

/// A vertical viridis colour bar for values `[lo, hi]`, labelled on the right.
pub fn colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    desc: &str,
    style: &Style,
) -> Result<(), VizError> {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let decimals = tick_decimals(hi - lo, 6);
    let f = move |v: &f64| format_number(*v, decimals);
    let mut chart = ChartBuilder::on(area)
        .margin_top(style.px(14.0))
        .margin_bottom(style.px(14.0))
        .x_label_area_size(style.px(62.0))
        .right_y_label_area_size(style.px(92.0))
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    const STEPS: usize = 128;
    let plot = chart.plotting_area();
    for k in 0..STEPS {
        let a = lo + (hi - lo) * k as f64 / STEPS as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / STEPS as f64;
        let c = viridis((k as f64 + 0.5) / STEPS as f64);
        plot.draw(&Rectangle::new([(0.0, a), (1.0, b)], style.fill(c)))?;
    }
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(desc)
        .axis_desc_style(style.font(AXIS_FONT))
        .label_style(style.font(TICK_FONT))
        .axis_style(style.stroke(INK, 1.5))
        .set_all_tick_mark_size(style.px(6.0))
        .y_labels(6)
        .y_label_formatter(&f)
        .draw()?;
    chart.plotting_area().draw(&Rectangle::new(
        [(0.0, lo), (1.0, hi)],
        style.stroke(INK, 1.0),
    ))?;
    Ok(())
}
