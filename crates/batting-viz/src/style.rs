//! Sizes, colours and fonts shared by every figure.
//!
//! Figures are laid out in *logical pixels*; [`Style::scale`] multiplies every size, so a PNG
//! is drawn at twice its size and averaged down (anti-aliasing), while an SVG is drawn at 1.

use crate::font::FONT_FAMILY;
use plotters::style::{FontDesc, FontFamily, FontStyle, IntoFont, RGBColor, ShapeStyle, TextStyle};

/// Tick labels (logical px).
pub const TICK_FONT: f64 = 22.0;
/// Axis descriptions (logical px).
pub const AXIS_FONT: f64 = 26.0;
/// Legend entries and annotations (logical px).
pub const LEGEND_FONT: f64 = 20.0;
/// Panel titles (logical px).
pub const TITLE_FONT: f64 = 27.0;

/// Incoming trajectory and object (the paper's Fig. 6b blue).
pub const INCOMING: RGBColor = RGBColor(31, 119, 180);
/// Outgoing trajectory and object (the paper's Fig. 6b green).
pub const OUTGOING: RGBColor = RGBColor(44, 160, 44);
/// The target.
pub const TARGET: RGBColor = RGBColor(214, 39, 40);
/// The optimum of Fig. 6a.
pub const OPTIMUM: RGBColor = RGBColor(0, 150, 60);
/// A non-optimal feasible state of Fig. 6a.
pub const NON_OPTIMAL: RGBColor = RGBColor(220, 30, 30);
/// The feasible region of Fig. 6a.
pub const FEASIBLE_FILL: RGBColor = RGBColor(168, 221, 168);
/// Arm links.
pub const LINK: RGBColor = RGBColor(90, 90, 90);
/// The bat.
pub const BAT: RGBColor = RGBColor(150, 85, 30);
/// Grid lines.
pub const GRID: RGBColor = RGBColor(225, 225, 225);
/// Text and axes.
pub const INK: RGBColor = RGBColor(0, 0, 0);
/// A quiet gray for context lines.
pub const QUIET: RGBColor = RGBColor(150, 150, 150);

/// Distinct colours for constraint curves (Tableau 10 without the colours used above).
pub const CATEGORICAL: [RGBColor; 7] = [
    RGBColor(255, 127, 14),
    RGBColor(31, 119, 180),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];

/// Drawing scale: logical pixels to device pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Device pixels per logical pixel (1 for SVG, 2 for the supersampled PNG).
    pub scale: f64,
}

impl Style {
    /// A length in device pixels.
    pub fn px(&self, logical: f64) -> i32 {
        (logical * self.scale).round() as i32
    }

    /// A length in device pixels, unsigned.
    pub fn upx(&self, logical: f64) -> u32 {
        self.px(logical).max(0) as u32
    }

    /// The bundled font at `size` logical pixels.
    pub fn font(&self, size: f64) -> TextStyle<'static> {
        let desc: FontDesc<'static> = (
            FontFamily::Name(FONT_FAMILY),
            size * self.scale,
            FontStyle::Normal,
        )
            .into_font();
        desc.color(&INK)
    }

    /// A stroke of `width` logical pixels.
    pub fn stroke(&self, color: RGBColor, width: f64) -> ShapeStyle {
        ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: self.upx(width).max(1),
        }
    }

    /// A fill.
    pub fn fill(&self, color: RGBColor) -> ShapeStyle {
        ShapeStyle {
            color: color.to_rgba(),
            filled: true,
            stroke_width: 0,
        }
    }

    /// A translucent fill with opacity `alpha` in `[0, 1]`.
    pub fn fill_alpha(&self, color: RGBColor, alpha: f64) -> ShapeStyle {
        ShapeStyle {
            color: color.mix(alpha),
            filled: true,
            stroke_width: 0,
        }
    }
}

use plotters::style::Color;

/// Viridis (matplotlib's perceptually uniform map), sampled at 9 control points.
const VIRIDIS: [(f64, f64, f64); 9] = [
    (68.0, 1.0, 84.0),
    (71.0, 44.0, 122.0),
    (59.0, 81.0, 139.0),
    (44.0, 113.0, 142.0),
    (33.0, 144.0, 141.0),
    (39.0, 173.0, 129.0),
    (92.0, 200.0, 99.0),
    (170.0, 220.0, 50.0),
    (253.0, 231.0, 37.0),
];

/// The viridis colour at `u ∈ [0, 1]` (clamped), linearly interpolated.
pub fn viridis(u: f64) -> RGBColor {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = u * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Lighten a colour towards white by `amount ∈ [0, 1]`.
pub fn lighten(c: RGBColor, amount: f64) -> RGBColor {
    let m = |v: u8| {
        (v as f64 + (255.0 - v as f64) * amount)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(m(c.0), m(c.1), m(c.2))
}
