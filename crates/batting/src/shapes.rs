//! Object boundaries (paper Sec. III-B, eqs. (22)-(23)): ellipse, polygon, circle.
//!
//! Every shape lives in its **body frame**, whose origin is the centre of mass (NOTES §0:
//! "the object's position means its centre of mass"). A flat bat can only touch the convex
//! hull of an object, so the boundary offered for contact is the hull, split into
//! [`Patch`]es: one-parameter families of (contact point, contact normal). Normals are the
//! **inward** unit normals of the object (they point from the bat into the object), as eq. (22)
//! gives for a counter-clockwise curve.

use crate::error::{finite2, positive, BattingError};
use crate::math::{cross, perp, unit, Vec2};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// A point of the boundary with its inward unit normal, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryPoint {
    /// Contact point relative to the centre of mass, body frame (m).
    pub point: Vec2,
    /// Inward unit normal at that point, body frame (unitless).
    pub normal: Vec2,
}

/// A one-parameter family of contacts on the boundary.
#[derive(Debug, Clone, PartialEq)]
pub enum Patch {
    /// The whole ellipse `γ(s) = (A cos s, B sin s)`, `s ∈ [0, 2π)` counter-clockwise (eq. (22)).
    /// A circle is the case `A = B`.
    EllipseArc {
        /// Semi-axes `(A, B)` along the body x and y axes (m).
        semi_axes: [f64; 2],
    },
    /// A hull edge from `from` to `to` (counter-clockwise): the point moves, the normal is
    /// the edge's; `s ∈ [0, 1]`.
    Edge {
        /// Start vertex, body frame (m).
        from: Vec2,
        /// End vertex, body frame (m).
        to: Vec2,
        /// The hull edge bridges a concavity (it is not an edge of the polygon): the bat then
        /// touches only its two end vertices, and a contact inside it is their resultant.
        bridges_notch: bool,
    },
    /// A hull vertex: the point is fixed and the normal sweeps the vertex's normal cone;
    /// `s` is the polar angle of the inward normal (rad), in `[start, end]`.
    Vertex {
        /// The vertex, body frame (m).
        point: Vec2,
        /// Polar angle of the inward normal of the incoming edge (rad).
        start: f64,
        /// Polar angle of the inward normal of the outgoing edge (rad), `start < end < start + π`.
        end: f64,
    },
}

/// How densely each kind of patch is sampled before refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingDensity {
    /// Samples over a whole smooth boundary (ellipse, circle).
    pub smooth: usize,
    /// Samples along each polygon edge.
    pub per_edge: usize,
    /// Normals per polygon vertex, strictly inside its normal cone (the paper's experiment used 11).
    pub per_vertex: usize,
}

impl Patch {
    /// The parameter range `(start, end)` and whether the patch is periodic (closes on itself).
    pub fn parameter_range(&self) -> (f64, f64, bool) {
        match self {
            Patch::EllipseArc { .. } => (0.0, TAU, true),
            Patch::Edge { .. } => (0.0, 1.0, false),
            Patch::Vertex { start, end, .. } => (*start, *end, false),
        }
    }

    /// The boundary point at parameter `s`.
    pub fn eval(&self, s: f64) -> BoundaryPoint {
        match self {
            Patch::EllipseArc { semi_axes: [a, b] } => {
                let (sin, cos) = s.sin_cos();
                let point = Vec2::new(a * cos, b * sin);
                // eq. (22): n = (−γ'_y, γ'_x)/‖γ'‖ with γ' = (−A sin s, B cos s).
                let normal = Vec2::new(-b * cos, -a * sin).normalize();
                BoundaryPoint { point, normal }
            }
            Patch::Edge { from, to, .. } => {
                let point = from + (to - from) * s;
                BoundaryPoint {
                    point,
                    normal: perp(to - from).normalize(),
                }
            }
            Patch::Vertex { point, .. } => BoundaryPoint {
                point: *point,
                normal: unit(s),
            },
        }
    }

    /// The sample parameters used before refinement.
    pub fn samples(&self, density: &SamplingDensity) -> Vec<f64> {
        let (lo, hi, periodic) = self.parameter_range();
        let count = match self {
            Patch::EllipseArc { .. } => density.smooth,
            Patch::Edge { .. } => density.per_edge,
            Patch::Vertex { .. } => density.per_vertex,
        }
        .max(1);
        match self {
            // Vertex normals strictly inside the cone: the cone's edges belong to the edges.
            Patch::Vertex { .. } => (1..=count)
                .map(|k| lo + (hi - lo) * k as f64 / (count + 1) as f64)
                .collect(),
            _ if periodic => (0..count)
                .map(|k| lo + (hi - lo) * k as f64 / count as f64)
                .collect(),
            _ if count == 1 => vec![0.5 * (lo + hi)],
            _ => (0..count)
                .map(|k| lo + (hi - lo) * k as f64 / (count - 1) as f64)
                .collect(),
        }
    }
}

/// A planar rigid body's boundary, in its body frame (origin at the centre of mass).
pub trait Shape {
    /// The contact patches of the convex hull, counter-clockwise.
    fn patches(&self) -> &[Patch];
    /// Area of the body (m²).
    fn area(&self) -> f64;
    /// Moment of inertia per unit mass of the uniform body about its centre of mass (m²).
    fn unit_inertia(&self) -> f64;
    /// The hull point farthest along `direction` (body frame, any length > 0): the support map.
    fn support(&self, direction: Vec2) -> Vec2;
    /// Radius of the smallest circle about the centre of mass that holds the body (m).
    fn bounding_radius(&self) -> f64;
    /// The hull's vertices in the body frame (m), counter-clockwise; empty for a smooth body.
    fn vertices(&self) -> Vec<Vec2> {
        self.patches()
            .iter()
            .filter_map(|p| match p {
                Patch::Vertex { point, .. } => Some(*point),
                _ => None,
            })
            .collect()
    }
}

/// An ellipse with semi-axes along the body axes (the paper's Fig. 5-6 object).
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipse {
    /// Semi-axes `(A, B)` along body x and y (m).
    pub semi_axes: [f64; 2],
    patches: Vec<Patch>,
}

impl Ellipse {
    /// An ellipse with semi-axes `[A, B]` (m), both positive.
    pub fn new(semi_axes: [f64; 2]) -> Result<Self, BattingError> {
        positive("object.shape.semi_axes[0]", semi_axes[0])?;
        positive("object.shape.semi_axes[1]", semi_axes[1])?;
        Ok(Ellipse {
            semi_axes,
            patches: vec![Patch::EllipseArc { semi_axes }],
        })
    }
}

impl Shape for Ellipse {
    fn patches(&self) -> &[Patch] {
        &self.patches
    }
    fn area(&self) -> f64 {
        std::f64::consts::PI * self.semi_axes[0] * self.semi_axes[1]
    }
    fn unit_inertia(&self) -> f64 {
        // Uniform solid ellipse: σ = m(A² + B²)/4 (NOTES §1.2 reproduces σ_o = 3.55·10⁻⁵).
        (self.semi_axes[0].powi(2) + self.semi_axes[1].powi(2)) / 4.0
    }
    fn support(&self, direction: Vec2) -> Vec2 {
        let [a, b] = self.semi_axes;
        let scaled = Vec2::new(a * direction.x, b * direction.y);
        let norm = scaled.norm();
        if norm == 0.0 {
            return Vec2::new(a, 0.0);
        }
        Vec2::new(a * scaled.x / norm, b * scaled.y / norm)
    }
    fn bounding_radius(&self) -> f64 {
        self.semi_axes[0].max(self.semi_axes[1])
    }
}

/// A circle (a ball seen in the plane).
#[derive(Debug, Clone, PartialEq)]
pub struct Circle {
    /// Radius (m).
    pub radius: f64,
    patches: Vec<Patch>,
}

impl Circle {
    /// A circle of positive `radius` (m).
    pub fn new(radius: f64) -> Result<Self, BattingError> {
        positive("object.shape.radius", radius)?;
        Ok(Circle {
            radius,
            patches: vec![Patch::EllipseArc {
                semi_axes: [radius, radius],
            }],
        })
    }
}

impl Shape for Circle {
    fn patches(&self) -> &[Patch] {
        &self.patches
    }
    fn area(&self) -> f64 {
        std::f64::consts::PI * self.radius * self.radius
    }
    fn unit_inertia(&self) -> f64 {
        // Uniform disk: σ = m r²/2. (A hollow ball is 2/3 m r²: give `inertia` explicitly.)
        self.radius * self.radius / 2.0
    }
    fn support(&self, direction: Vec2) -> Vec2 {
        let norm = direction.norm();
        if norm == 0.0 {
            return Vec2::new(self.radius, 0.0);
        }
        direction * (self.radius / norm)
    }
    fn bounding_radius(&self) -> f64 {
        self.radius
    }
}

/// A simple polygon given by its vertices in any body frame and either orientation; stored
/// with the centroid (the centre of mass of the uniform lamina) as origin. Contacts are on
/// its convex hull (a flat bat cannot reach a reflex vertex, NOTES §1.2).
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Vertices relative to the centroid, counter-clockwise (m).
    pub vertices: Vec<Vec2>,
    /// Convex hull vertices relative to the centroid, counter-clockwise (m).
    pub hull: Vec<Vec2>,
    /// Centroid in the frame the vertices were given in (m).
    pub centroid_in_input_frame: Vec2,
    area: f64,
    unit_inertia: f64,
    patches: Vec<Patch>,
}

/// Two polygon vertices closer than this (relative to the polygon's size) are one vertex:
/// the edge between them has no direction. 1e-12 is far below any physical size.
const DEGENERATE_EDGE_RELATIVE: f64 = 1e-12;

impl Polygon {
    /// A uniform polygonal lamina from its vertices (m), in order (either orientation).
    ///
    /// Errors when there are fewer than 3 vertices, a vertex is not finite, two consecutive
    /// vertices coincide, edges cross (not simple), or the area is zero.
    pub fn new(vertices: &[[f64; 2]]) -> Result<Self, BattingError> {
        const FIELD: &str = "object.shape.vertices";
        if vertices.len() < 3 {
            return Err(BattingError::field(
                FIELD,
                format!(
                    "a polygon needs at least 3 vertices, got {}",
                    vertices.len()
                ),
            ));
        }
        let mut pts = Vec::with_capacity(vertices.len());
        for (i, v) in vertices.iter().enumerate() {
            finite2(&format!("{FIELD}[{i}]"), *v)?;
            pts.push(Vec2::new(v[0], v[1]));
        }
        let size = pts.iter().fold(0.0_f64, |m, p| m.max(p.norm())).max(1e-300);
        let n = pts.len();
        for i in 0..n {
            if (pts[(i + 1) % n] - pts[i]).norm() <= DEGENERATE_EDGE_RELATIVE * size {
                return Err(BattingError::field(
                    FIELD,
                    format!("vertices {i} and {} coincide", (i + 1) % n),
                ));
            }
        }
        for i in 0..n {
            for j in (i + 1)..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if !adjacent
                    && segments_intersect(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n])
                {
                    return Err(BattingError::field(
                        FIELD,
                        format!("the polygon is not simple: edges {i} and {j} cross"),
                    ));
                }
            }
        }
        let signed_area: f64 = (0..n).map(|i| cross(pts[i], pts[(i + 1) % n])).sum::<f64>() / 2.0;
        if signed_area.abs() <= DEGENERATE_EDGE_RELATIVE * size * size {
            return Err(BattingError::field(FIELD, "the polygon has zero area"));
        }
        if signed_area < 0.0 {
            pts.reverse();
        }
        let area = signed_area.abs();
        // Centroid and second moment of a uniform lamina (shoelace formulas).
        let mut centroid = Vec2::zeros();
        let mut second_moment = 0.0;
        for i in 0..n {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            let c = cross(p, q);
            centroid += (p + q) * c;
            second_moment += c * (p.norm_squared() + p.dot(&q) + q.norm_squared());
        }
        centroid /= 6.0 * area;
        let unit_inertia = second_moment / (12.0 * area) - centroid.norm_squared();
        let vertices: Vec<Vec2> = pts.iter().map(|p| p - centroid).collect();
        let hull = convex_hull(&vertices);
        let patches = hull_patches(&hull, &vertices);
        Ok(Polygon {
            vertices,
            hull,
            centroid_in_input_frame: centroid,
            area,
            unit_inertia,
            patches,
        })
    }

    /// A regular polygon with `sides` sides of length `side` (m), one vertex on the +x axis.
    pub fn regular(sides: usize, side: f64) -> Result<Self, BattingError> {
        positive("object.shape.side", side)?;
        if sides < 3 {
            return Err(BattingError::field("object.shape.sides", "at least 3"));
        }
        let circumradius = side / (2.0 * (std::f64::consts::PI / sides as f64).sin());
        let vertices: Vec<[f64; 2]> = (0..sides)
            .map(|k| {
                let u = unit(TAU * k as f64 / sides as f64) * circumradius;
                [u.x, u.y]
            })
            .collect();
        Polygon::new(&vertices)
    }
}

fn orientation(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    cross(b - a, c - a)
}

fn segments_intersect(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> bool {
    let d1 = orientation(q1, q2, p1);
    let d2 = orientation(q1, q2, p2);
    let d3 = orientation(p1, p2, q1);
    let d4 = orientation(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: Vec2, b: Vec2, p: Vec2, d: f64| {
        d == 0.0
            && p.x >= a.x.min(b.x)
            && p.x <= a.x.max(b.x)
            && p.y >= a.y.min(b.y)
            && p.y <= a.y.max(b.y)
    };
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

/// Andrew's monotone chain; counter-clockwise, collinear points dropped.
fn convex_hull(points: &[Vec2]) -> Vec<Vec2> {
    let mut pts = points.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut hull: Vec<Vec2> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && orientation(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn hull_patches(hull: &[Vec2], polygon: &[Vec2]) -> Vec<Patch> {
    let n_poly = polygon.len();
    let is_polygon_edge =
        |a: Vec2, b: Vec2| (0..n_poly).any(|k| polygon[k] == a && polygon[(k + 1) % n_poly] == b);
    let n = hull.len();
    let mut patches = Vec::with_capacity(2 * n);
    for i in 0..n {
        let prev = hull[(i + n - 1) % n];
        let here = hull[i];
        let next = hull[(i + 1) % n];
        let n_in = perp(here - prev).normalize();
        let n_out = perp(next - here).normalize();
        let start = n_in.y.atan2(n_in.x);
        let mut turn = cross(n_in, n_out).atan2(n_in.dot(&n_out));
        if turn <= 0.0 {
            turn += TAU;
        }
        patches.push(Patch::Vertex {
            point: here,
            start,
            end: start + turn,
        });
        patches.push(Patch::Edge {
            from: here,
            to: next,
            bridges_notch: !is_polygon_edge(here, next),
        });
    }
    patches
}

impl Shape for Polygon {
    fn patches(&self) -> &[Patch] {
        &self.patches
    }
    fn area(&self) -> f64 {
        self.area
    }
    fn unit_inertia(&self) -> f64 {
        self.unit_inertia
    }
    fn support(&self, direction: Vec2) -> Vec2 {
        *self
            .hull
            .iter()
            .max_by(|a, b| a.dot(&direction).total_cmp(&b.dot(&direction)))
            .unwrap_or(&self.hull[0])
    }
    fn bounding_radius(&self) -> f64 {
        self.hull.iter().fold(0.0, |m, p| m.max(p.norm()))
    }
}

/// The shape description of a scenario file: `{ kind = "ellipse", semi_axes = [a, b] }`,
/// `{ kind = "polygon", vertices = [[x, y], ...] }` or `{ kind = "circle", radius = r }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// An ellipse with semi-axes along body x and y (m).
    Ellipse {
        /// `[A, B]` (m).
        semi_axes: [f64; 2],
    },
    /// A simple polygon, vertices in any frame (its centroid becomes the centre of mass).
    Polygon {
        /// Vertices in order (m).
        vertices: Vec<[f64; 2]>,
    },
    /// A regular polygon with `sides` sides of length `side`.
    RegularPolygon {
        /// Number of sides.
        sides: usize,
        /// Side length (m).
        side: f64,
    },
    /// A circle.
    Circle {
        /// Radius (m).
        radius: f64,
    },
}

/// A validated shape, dispatching to its [`Shape`] implementation.
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectShape {
    /// See [`Ellipse`].
    Ellipse(Ellipse),
    /// See [`Polygon`].
    Polygon(Polygon),
    /// See [`Circle`].
    Circle(Circle),
}

impl ObjectShape {
    /// Validate a [`ShapeSpec`].
    pub fn from_spec(spec: &ShapeSpec) -> Result<Self, BattingError> {
        Ok(match spec {
            ShapeSpec::Ellipse { semi_axes } => ObjectShape::Ellipse(Ellipse::new(*semi_axes)?),
            ShapeSpec::Polygon { vertices } => ObjectShape::Polygon(Polygon::new(vertices)?),
            ShapeSpec::RegularPolygon { sides, side } => {
                ObjectShape::Polygon(Polygon::regular(*sides, *side)?)
            }
            ShapeSpec::Circle { radius } => ObjectShape::Circle(Circle::new(*radius)?),
        })
    }

    /// The shape as a trait object.
    pub fn as_shape(&self) -> &dyn Shape {
        match self {
            ObjectShape::Ellipse(s) => s,
            ObjectShape::Polygon(s) => s,
            ObjectShape::Circle(s) => s,
        }
    }

    /// A short name: `ellipse`, `polygon` or `circle`.
    pub fn kind(&self) -> &'static str {
        match self {
            ObjectShape::Ellipse(_) => "ellipse",
            ObjectShape::Polygon(_) => "polygon",
            ObjectShape::Circle(_) => "circle",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Footnote 6 of the paper.
    pub(crate) const FOOTNOTE6: [[f64; 2]; 6] = [
        [-0.07, 0.0],
        [-0.05, 0.06],
        [0.0, 0.08],
        [0.06, 0.02],
        [0.03, -0.04],
        [-0.01, 0.0],
    ];

    #[test]
    fn footnote6_polygon_mass_properties_match_notes_1_2() {
        let p = Polygon::new(&FOOTNOTE6).unwrap();
        assert!((p.centroid_in_input_frame.x + 0.002805).abs() < 1e-6);
        assert!((p.centroid_in_input_frame.y - 0.024715).abs() < 1e-6);
        // σ = 2.6719e-5 for m = 0.0175 (NOTES §1.2).
        assert!((p.unit_inertia() * 0.0175 - 2.6719e-5).abs() < 1e-9);
        // Non-convex: the reflex vertex (−0.01, 0) is not on the hull, and one hull edge
        // bridges the notch.
        assert_eq!(p.vertices.len(), 6);
        assert_eq!(p.hull.len(), 5);
        let bridges = p
            .patches()
            .iter()
            .filter(|q| {
                matches!(
                    q,
                    Patch::Edge {
                        bridges_notch: true,
                        ..
                    }
                )
            })
            .count();
        assert_eq!(bridges, 1);
    }

    #[test]
    fn ellipse_normal_is_inward_and_unit() {
        let e = Ellipse::new([0.075, 0.05]).unwrap();
        for k in 0..50 {
            let s = k as f64 * 0.13;
            let b = e.patches()[0].eval(s);
            assert!((b.normal.norm() - 1.0).abs() < 1e-12);
            assert!(b.normal.dot(&b.point) < 0.0, "normal must point inward");
        }
    }

    #[test]
    fn polygon_patch_normals_are_inward_and_continuous() {
        let p = Polygon::new(&FOOTNOTE6).unwrap();
        let density = SamplingDensity {
            smooth: 10,
            per_edge: 5,
            per_vertex: 11,
        };
        for patch in p.patches() {
            for s in patch.samples(&density) {
                let b = patch.eval(s);
                // Every hull point lies on the side the normal points away from.
                for v in &p.hull {
                    assert!(b.normal.dot(&(v - b.point)) >= -1e-12);
                }
            }
        }
    }

    #[test]
    fn bad_polygons_are_rejected() {
        let bowtie = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(Polygon::new(&bowtie).is_err());
        let flat = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(Polygon::new(&flat).is_err());
        assert!(Polygon::new(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        assert!(Polygon::new(&[[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]]).is_err());
    }

    #[test]
    fn regular_hexagon_inertia_is_five_twelfths_m_s_squared() {
        let h = Polygon::regular(6, 0.052).unwrap();
        assert!((h.unit_inertia() - 5.0 / 12.0 * 0.052 * 0.052).abs() < 1e-12);
    }

    #[test]
    fn support_points_are_extreme() {
        let e = Ellipse::new([0.075, 0.05]).unwrap();
        let d = Vec2::new(0.3, 0.8);
        let s = e.support(d);
        for k in 0..360 {
            let t = k as f64 * TAU / 360.0;
            let q = Vec2::new(0.075 * t.cos(), 0.05 * t.sin());
            assert!(q.dot(&d) <= s.dot(&d) + 1e-12);
        }
    }
}
