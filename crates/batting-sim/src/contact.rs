//! The true contact: continuous collision detection between the moving bat and the moving,
//! rotating object.
//!
//! **The bat** is the segment of link 2 from `l₂` to `l₂ + l_b` beyond J₂ (eq. (18)), with a
//! half thickness `h` ([`ContactSettings::bat_half_thickness`], default 0: the flat line the
//! planner assumes), i.e. a capsule of radius `h` round the segment. Contacts with the rest of
//! the arm (link 1, link 2 short of the bat) are not modelled. **The object** is the convex
//! hull of its shape (what a flat bat can touch), placed at its centre of mass and rotated by
//! its angle.
//!
//! **Distance.** In the object's body frame the distance between the segment `[P₀, P₁]` and the
//! convex shape is the least of (a) the gap between the bat's line and the shape, measured with
//! the support map ([`Shape::support`]) in the direction of the line's normal, when the support
//! point projects inside the segment (a face contact), and (b) the distances of the two ends
//! to the shape (exact per shape: circle, ellipse by Eberly's root bracketing, polygon by its
//! edges). Overlap is tested exactly (disc, scaled disc, clipping against the hull's edges).
//!
//! **Continuous detection** by conservative advancement: from a separated state, time steps
//! forward by `(d − h) / V`, where `V` bounds the relative speed of any bat point and any object
//! point over the window (`|V_o| + |ω_o| r_o` plus `|θ̇₁|(l₁+l₂+l_b+h) + |θ̇₂|(l₂+l_b+h)`),
//! so the bodies cannot meet within a step; it stops when the gap is below
//! [`CONTACT_TOLERANCE`]. No contact can be skipped (the step never exceeds the time to
//! contact), and the contact time is exact to `CONTACT_TOLERANCE / v_n`.
//!
//! **Contact point and normal** come from the closest features: the point is the object's
//! closest point; the normal (unit, from the bat into the object) is the bat's face normal for
//! a face contact (an object point within [`END_TOLERANCE`] of a bat end counts as on the
//! face) and the object's inward surface normal at the point for a contact at an end of the
//! bat. A touch within [`TOUCH_SLACK`] is a touch, not an overlap. A polygon edge lying flush
//! on the bat (two hull vertices level within [`FLUSH_TOLERANCE`]) is a **line contact**,
//! reported by the two ends of its part over the bat ([`Contact::flush`]); the trial resolves
//! its impact as two simultaneous frictionless point contacts.

use batting::arm::ArmParams;
use batting::error::{non_negative, BattingError};
use batting::math::{perp, rotation, Vec2};
use batting::shapes::{ObjectShape, Shape};
use serde::Serialize;

/// The contact is declared when the gap falls below this (m): 1 nm, far below any physical
/// scale here and far above the rounding of positions of order 1 m (10⁻¹⁶ m).
pub const CONTACT_TOLERANCE: f64 = 1e-9;
/// The smallest conservative-advancement step (s): guards against stalling at a grazing
/// passage; a contact shallower than `V · MIN_STEP` (≈ 2·10⁻⁸ m at 20 m/s) could be missed.
pub const MIN_STEP: f64 = 1e-9;
/// Conservative advancement gives up after this many steps (a grazing passage needs ~ 100).
const MAX_ADVANCE_STEPS: usize = 100_000;
/// Bodies count as overlapping only when one penetrates the other by more than this (m), and
/// as touching (gap 0) within it: a tangent bat is a touch, not an overlap, despite rounding
/// (10⁻¹² m is 10⁴ times the rounding of coordinates of order 0.1 m).
pub const TOUCH_SLACK: f64 = 1e-12;
/// Two hull vertices within this of the same height above the bat's line (m) are an edge lying
/// flush on the bat: a line contact, reported by the two ends of the edge's part over the bat.
/// 0.1 µm: an edge planned flush touches at both ends at the same instant, but the advancement
/// stops a few 10⁻¹⁰ s early (gap ≤ [`CONTACT_TOLERANCE`]) when the slower-closing end is up to
/// a few nm from the bat; real surfaces are not flatter than this either.
pub const FLUSH_TOLERANCE: f64 = 1e-7;
/// See [`FLUSH_TOLERANCE`]: the along-bat tolerance for a face contact at a bat end (m);
/// 1 µm, far below any physical size and far above the advancement's last step.
pub const END_TOLERANCE: f64 = 1e-6;
/// Bisection steps to locate a touch inside a step that ended in overlap (a guard: with a true
/// speed bound the advancement never overshoots): 2⁻⁶⁰ of a step.
const OVERLAP_BISECTIONS: usize = 60;

/// Settings of the contact model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactSettings {
    /// Half thickness of the bat round its centre line (m). Default 0 (the planner's flat bat).
    pub bat_half_thickness: f64,
}

impl Default for ContactSettings {
    fn default() -> Self {
        ContactSettings {
            bat_half_thickness: 0.0,
        }
    }
}

impl ContactSettings {
    /// Check the thickness (at most 5 cm).
    pub fn validate(&self) -> Result<(), BattingError> {
        non_negative("contact.bat_half_thickness", self.bat_half_thickness)?;
        if self.bat_half_thickness > 0.05 {
            return Err(BattingError::field(
                "contact.bat_half_thickness",
                "must be at most 0.05 m",
            ));
        }
        Ok(())
    }
}

/// Which part of the bat touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BatFeature {
    /// The striking face (normal along the arm's face normal), between the ends.
    Face,
    /// The other face, between the ends.
    BackFace,
    /// The far end, at `l₂ + l_b`.
    Tip,
    /// The near end, at `l₂`.
    Base,
}

impl BatFeature {
    /// The name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            BatFeature::Face => "face",
            BatFeature::BackFace => "back_face",
            BatFeature::Tip => "tip",
            BatFeature::Base => "base",
        }
    }
}

/// Closest features of a segment and a convex shape, in the shape's body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// Distance between them (m); 0 when they overlap.
    pub distance: f64,
    /// Whether they overlap.
    pub overlapping: bool,
    /// Parameter of the closest segment point, 0 at `P₀` and 1 at `P₁`.
    pub segment_parameter: f64,
    /// Closest point of the shape (m, body frame).
    pub object_point: Vec2,
    /// Unit normal from the segment into the shape at the closest points (body frame).
    pub normal: Vec2,
    /// Whether the closest segment point is an end (0 or 1) rather than interior.
    pub at_end: bool,
    /// A polygon edge flush on the segment: the two ends of the touching part (body frame).
    pub flush: Option<[Vec2; 2]>,
}

/// Distance from point `q` to a convex shape, with the shape's closest point and the unit
/// normal from `q` into the shape (body frame). `None` when `q` is inside.
pub fn point_distance(shape: &ObjectShape, q: Vec2) -> Option<(f64, Vec2, Vec2)> {
    match shape {
        ObjectShape::Circle(c) => {
            let r = q.norm();
            if r <= c.radius {
                return None;
            }
            let dir = q / r;
            Some((r - c.radius, dir * c.radius, -dir))
        }
        ObjectShape::Ellipse(e) => {
            let [a, b] = e.semi_axes;
            if (q.x / a).powi(2) + (q.y / b).powi(2) <= 1.0 {
                return None;
            }
            let y = ellipse_closest_point(a, b, q);
            let d = (q - y).norm();
            // Inward normal at y: minus the gradient of x²/a² + y²/b².
            let n = -Vec2::new(y.x / (a * a), y.y / (b * b)).normalize();
            Some((d, y, n))
        }
        ObjectShape::Polygon(p) => {
            let hull = &p.hull;
            let n = hull.len();
            let inside = (0..n).all(|i| {
                let (a, b) = (hull[i], hull[(i + 1) % n]);
                batting::math::cross(b - a, q - a) >= 0.0
            });
            if inside {
                return None;
            }
            let mut best = (f64::INFINITY, hull[0], Vec2::new(1.0, 0.0));
            for i in 0..n {
                let (a, b) = (hull[i], hull[(i + 1) % n]);
                let ab = b - a;
                let s = ((q - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                let y = a + ab * s;
                let d = (q - y).norm();
                if d < best.0 {
                    let normal = if s > 0.0 && s < 1.0 {
                        // Edge interior: the edge's inward normal (hull is counter-clockwise).
                        perp(ab).normalize()
                    } else {
                        (y - q) / d
                    };
                    best = (d, y, normal);
                }
            }
            Some(best)
        }
    }
}

/// The point of the ellipse `x²/a² + y²/b² = 1` closest to an outside point `q` (body frame),
/// by Eberly's bisection on the Lagrange parameter ("Distance from a point to an ellipse").
fn ellipse_closest_point(a: f64, b: f64, q: Vec2) -> Vec2 {
    // Work in the first quadrant with e0 ≥ e1, then map back.
    let swap = b > a;
    let (e0, e1) = if swap { (b, a) } else { (a, b) };
    let (qx, qy) = if swap { (q.y, q.x) } else { (q.x, q.y) };
    let (y0, y1) = (qx.abs(), qy.abs());
    let (x0, x1) = if y1 > 0.0 {
        if y0 > 0.0 {
            let z0 = y0 / e0;
            let z1 = y1 / e1;
            let g = z0 * z0 + z1 * z1 - 1.0;
            if g != 0.0 {
                let r0 = (e0 / e1).powi(2);
                let s = ellipse_root(r0, z0, z1, g);
                (r0 * y0 / (s + r0), y1 / (s + 1.0))
            } else {
                (y0, y1)
            }
        } else {
            (0.0, e1)
        }
    } else {
        let numer0 = e0 * y0;
        let denom0 = e0 * e0 - e1 * e1;
        if numer0 < denom0 {
            let xde0 = numer0 / denom0;
            (e0 * xde0, e1 * (1.0 - xde0 * xde0).max(0.0).sqrt())
        } else {
            (e0, 0.0)
        }
    };
    let (x0, x1) = (x0.copysign(qx), x1.copysign(qy));
    if swap {
        Vec2::new(x1, x0)
    } else {
        Vec2::new(x0, x1)
    }
}

fn ellipse_root(r0: f64, z0: f64, z1: f64, g: f64) -> f64 {
    let n0 = r0 * z0;
    let mut s0 = z1 - 1.0;
    let mut s1 = if g < 0.0 { 0.0 } else { n0.hypot(z1) - 1.0 };
    let mut s = 0.0;
    for _ in 0..200 {
        s = 0.5 * (s0 + s1);
        if s == s0 || s == s1 {
            break;
        }
        let ratio0 = n0 / (s + r0);
        let ratio1 = z1 / (s + 1.0);
        let g = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
        if g > 0.0 {
            s0 = s;
        } else if g < 0.0 {
            s1 = s;
        } else {
            break;
        }
    }
    s
}

/// Whether the segment `[p0, p1]` (body frame) meets the convex shape.
pub fn segment_overlaps(shape: &ObjectShape, p0: Vec2, p1: Vec2) -> bool {
    let origin_distance = |a: Vec2, b: Vec2| {
        let ab = b - a;
        let len2 = ab.norm_squared();
        let s = if len2 > 0.0 {
            (-a.dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * s).norm()
    };
    match shape {
        ObjectShape::Circle(c) => origin_distance(p0, p1) < c.radius - TOUCH_SLACK,
        ObjectShape::Ellipse(e) => {
            let [a, b] = e.semi_axes;
            let scale = |p: Vec2| Vec2::new(p.x / a, p.y / b);
            origin_distance(scale(p0), scale(p1)) < 1.0 - TOUCH_SLACK / a.max(b)
        }
        ObjectShape::Polygon(p) => {
            // Cyrus-Beck clipping of the segment against the inner half-planes of the hull
            // shrunk by the slack.
            let hull = &p.hull;
            let n = hull.len();
            let d = p1 - p0;
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for i in 0..n {
                let (a, b) = (hull[i], hull[(i + 1) % n]);
                let inward = perp(b - a).normalize();
                let num = inward.dot(&(p0 - a)) - TOUCH_SLACK;
                let den = inward.dot(&d);
                if den == 0.0 {
                    if num <= 0.0 {
                        return false;
                    }
                } else {
                    let t = -num / den;
                    if den > 0.0 {
                        lo = lo.max(t);
                    } else {
                        hi = hi.min(t);
                    }
                    if lo >= hi {
                        return false;
                    }
                }
            }
            true
        }
    }
}

/// Closest features of the segment `[p0, p1]` and the shape, all in the body frame.
pub fn segment_proximity(shape: &ObjectShape, p0: Vec2, p1: Vec2) -> Proximity {
    let line = BatLine::new(p0, p1);
    if segment_overlaps(shape, p0, p1) {
        return line.overlap();
    }
    let mut best: Option<Proximity> = None;
    // A face candidate is offered first; an end replaces it only when nearer by more than the
    // slack (at a touch both are 0 up to rounding, and the face is the feature then).
    let mut offer = |p: Proximity| {
        if best
            .map(|b| p.distance < b.distance - TOUCH_SLACK)
            .unwrap_or(true)
        {
            best = Some(p);
        }
    };
    if let Some(face) = line.face_proximity(shape) {
        offer(face);
    }
    // The two ends.
    for (param, q) in [(0.0, p0), (1.0, p1)] {
        if let Some((d, y, normal)) = point_distance(shape, q) {
            offer(Proximity {
                distance: d,
                overlapping: false,
                segment_parameter: param,
                object_point: y,
                normal,
                at_end: true,
                flush: None,
            });
        }
    }
    best.unwrap_or(Proximity {
        distance: 0.0,
        overlapping: true,
        segment_parameter: 0.0,
        object_point: p0,
        normal: line.m,
        at_end: false,
        flush: None,
    })
}

/// The bat's segment `p0 → p1` in the object's frame: its direction and face normal.
struct BatLine {
    /// The segment's start (m).
    p0: Vec2,
    /// `p1 − p0` (m).
    axis: Vec2,
    /// The segment's length (m).
    len: f64,
    /// Unit direction along the segment.
    u: Vec2,
    /// Unit face normal `u⊥`.
    m: Vec2,
}

impl BatLine {
    fn new(p0: Vec2, p1: Vec2) -> Self {
        let axis = p1 - p0;
        let len = axis.norm();
        let u = if len > 0.0 {
            axis / len
        } else {
            Vec2::new(1.0, 0.0)
        };
        BatLine {
            p0,
            axis,
            len,
            u,
            m: perp(u),
        }
    }

    /// The segment parameter (0 at `p0`, 1 at `p1`) of `y`'s projection.
    fn parameter_of(&self, y: Vec2) -> f64 {
        if self.len > 0.0 {
            self.u.dot(&(y - self.p0)) / self.len
        } else {
            0.0
        }
    }

    /// Overlapping: the segment point nearest the centre and the face normal towards the
    /// centre (only used when a window starts in overlap).
    fn overlap(&self) -> Proximity {
        let s = if self.len > 0.0 {
            (-self.p0.dot(&self.u) / self.len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let side = if self.m.dot(&(-self.p0)) >= 0.0 {
            self.m
        } else {
            -self.m
        };
        Proximity {
            distance: 0.0,
            overlapping: true,
            segment_parameter: s,
            object_point: self.p0 + self.axis * s,
            normal: side,
            at_end: false,
            flush: None,
        }
    }

    /// The face candidate: the gap between the bat's line and the shape along ±m (a touch
    /// within the slack counts as gap 0), where the shape's support point projects within the
    /// segment, or within [`END_TOLERANCE`] of an end (then clamped to it); a polygon's edge
    /// flush on the bat gives a line contact over the edge's part over the bat.
    fn face_proximity(&self, shape: &ObjectShape) -> Option<Proximity> {
        let sh = shape.as_shape();
        let m = self.m;
        let c_line = m.dot(&self.p0);
        let s_minus = sh.support(-m);
        let s_plus = sh.support(m);
        let (lo, hi) = (m.dot(&s_minus), m.dot(&s_plus));
        let (gap, y, normal) = if c_line <= lo + TOUCH_SLACK {
            ((lo - c_line).max(0.0), s_minus, m)
        } else if c_line >= hi - TOUCH_SLACK {
            ((c_line - hi).max(0.0), s_plus, -m)
        } else {
            return None;
        };
        let slack = if self.len > 0.0 {
            END_TOLERANCE / self.len
        } else {
            0.0
        };
        let mut touch = Some((self.parameter_of(y), y))
            .filter(|(l, _)| (-slack..=1.0 + slack).contains(l))
            .map(|(l, y)| (l.clamp(0.0, 1.0), y));
        let mut flush_ends = None;
        if let ObjectShape::Polygon(poly) = shape {
            if let Some((mid, ends)) = self.flush_edge(&poly.hull, normal, y) {
                touch = Some(mid);
                flush_ends = Some(ends);
            }
        }
        touch.map(|(lambda, y)| Proximity {
            distance: gap,
            overlapping: false,
            segment_parameter: lambda,
            object_point: y,
            normal,
            at_end: false,
            flush: flush_ends,
        })
    }

    /// An edge of the hull flush with the face at the support point `y`: the middle of its
    /// part over the bat (parameter, point) and that part's two ends.
    fn flush_edge(&self, hull: &[Vec2], normal: Vec2, y: Vec2) -> Option<((f64, Vec2), [Vec2; 2])> {
        let level = normal.dot(&y);
        let flush: Vec<Vec2> = hull
            .iter()
            .copied()
            .filter(|v| (normal.dot(v) - level).abs() <= FLUSH_TOLERANCE)
            .collect();
        if flush.len() != 2 {
            return None;
        }
        let (l0, l1) = (self.parameter_of(flush[0]), self.parameter_of(flush[1]));
        let (a, b) = (l0.min(l1).max(0.0), l0.max(l1).min(1.0));
        if a > b || l0 == l1 {
            return None;
        }
        let at = |l: f64| flush[0] + (flush[1] - flush[0]) * ((l - l0) / (l1 - l0));
        let mid = 0.5 * (a + b);
        Some(((mid, at(mid)), [at(a), at(b)]))
    }
}

/// The bat and the object at one instant, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Joint angles (rad).
    pub theta: [f64; 2],
    /// Object centre of mass (m).
    pub object_position: Vec2,
    /// Object angle (rad).
    pub object_angle: f64,
}

/// World-frame closest features of the bat and the object at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldProximity {
    /// Distance between the bat's centre line and the object (m).
    pub distance: f64,
    /// Whether the centre line overlaps the object.
    pub overlapping: bool,
    /// Closest point of the object (m).
    pub object_point: Vec2,
    /// Unit normal from the bat into the object.
    pub normal: Vec2,
    /// Distance of the bat's closest point from J₂ along link 2 (m).
    pub bat_distance: f64,
    /// The bat's touching feature.
    pub feature: BatFeature,
    /// A polygon edge flush on the bat: the two ends of the touching part (m).
    pub flush: Option<[Vec2; 2]>,
}

/// Closest features of the bat and the object at a pose.
pub fn proximity(arm: &ArmParams, shape: &ObjectShape, pose: &Pose) -> WorldProximity {
    let (b0, b1) = arm.bat_segment(pose.theta);
    let r = rotation(pose.object_angle);
    let rt = r.transpose();
    let p0 = rt * (b0 - pose.object_position);
    let p1 = rt * (b1 - pose.object_position);
    let p = segment_proximity(shape, p0, p1);
    let normal = r * p.normal;
    let feature = if p.at_end {
        if p.segment_parameter == 0.0 {
            BatFeature::Base
        } else {
            BatFeature::Tip
        }
    } else if normal.dot(&arm.face_normal(pose.theta)) >= 0.0 {
        BatFeature::Face
    } else {
        BatFeature::BackFace
    };
    WorldProximity {
        distance: p.distance,
        overlapping: p.overlapping,
        object_point: pose.object_position + r * p.object_point,
        normal,
        bat_distance: arm.l2 + arm.lb * p.segment_parameter,
        feature,
        flush: p
            .flush
            .map(|[a, b]| [pose.object_position + r * a, pose.object_position + r * b]),
    }
}

/// The first contact found by [`first_contact`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Contact time (s).
    pub time: f64,
    /// Contact point on the object's surface (m).
    pub point: Vec2,
    /// Unit normal from the bat into the object.
    pub normal: Vec2,
    /// Distance of the contact from J₂ along link 2 (m).
    pub bat_distance: f64,
    /// The bat's touching feature.
    pub feature: BatFeature,
    /// A polygon edge flush on the bat (a line contact): the two ends of the touching part (m).
    /// `point` is then its middle; [`crate::trial`] resolves the impact at both ends.
    pub flush: Option<[Vec2; 2]>,
    /// The bodies already overlapped at the start of the window.
    pub initially_overlapping: bool,
    /// Conservative-advancement steps taken.
    pub steps: usize,
}

/// The first time in `[from, to]` at which the bat (half thickness `half_thickness`) touches
/// the object, by conservative advancement with relative-speed bound `speed_bound` (m/s).
/// `pose_at(t)` gives the arm and object at time `t`.
pub fn first_contact(
    arm: &ArmParams,
    shape: &ObjectShape,
    pose_at: impl Fn(f64) -> Pose,
    from: f64,
    to: f64,
    speed_bound: f64,
    half_thickness: f64,
) -> Option<Contact> {
    let speed = speed_bound.max(1e-6);
    let touching = |t: f64| {
        let p = proximity(arm, shape, &pose_at(t));
        let gap = p.distance - half_thickness;
        (p.overlapping || gap <= CONTACT_TOLERANCE, p, gap)
    };
    let contact = |t: f64, p: WorldProximity, initially: bool, steps: usize| Contact {
        time: t,
        point: p.object_point,
        normal: p.normal,
        bat_distance: p.bat_distance,
        feature: p.feature,
        flush: p.flush,
        initially_overlapping: initially,
        steps,
    };
    let mut t = from;
    let mut previous = from;
    let mut steps = 0;
    while t <= to && steps < MAX_ADVANCE_STEPS {
        let (touch, p, gap) = touching(t);
        if touch {
            if steps == 0 {
                return Some(contact(t, p, p.overlapping || gap < 0.0, 0));
            }
            if !p.overlapping {
                return Some(contact(t, p, false, steps));
            }
            // Overlap after a step (the speed bound was exceeded): bisect for the first touch.
            let (mut lo, mut hi) = (previous, t);
            for _ in 0..OVERLAP_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if touching(mid).0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let (_, p, _) = touching(hi);
            return Some(contact(hi, p, false, steps));
        }
        previous = t;
        t += (gap / speed).max(MIN_STEP);
        steps += 1;
    }
    None
}

/// Bound on the speed of any point of link 2 (with the bat's half thickness) given joint
/// speed bounds (m/s): `|θ̇₁|(l₁ + l₂ + l_b + h) + |θ̇₂|(l₂ + l_b + h)`.
pub fn bat_speed_bound(arm: &ArmParams, joint_speed: [f64; 2], half_thickness: f64) -> f64 {
    joint_speed[0].abs() * (arm.l1 + arm.l2 + arm.lb + half_thickness)
        + joint_speed[1].abs() * (arm.l2 + arm.lb + half_thickness)
}

/// Bound on the speed of any point of a body of bounding radius `radius` (m/s).
pub fn object_speed_bound(max_speed: f64, max_spin: f64, shape: &dyn Shape) -> f64 {
    max_speed + max_spin.abs() * shape.bounding_radius()
}

#[cfg(test)]
mod tests {
    use super::*;
    use batting::shapes::{Circle, Ellipse, Polygon};
    use proptest::prelude::*;

    fn shapes() -> Vec<ObjectShape> {
        vec![
            ObjectShape::Circle(Circle::new(0.02).unwrap()),
            ObjectShape::Ellipse(Ellipse::new([0.075, 0.05]).unwrap()),
            ObjectShape::Polygon(Polygon::regular(6, 0.052).unwrap()),
            ObjectShape::Polygon(
                Polygon::new(&[
                    [-0.07, 0.0],
                    [-0.05, 0.06],
                    [0.0, 0.08],
                    [0.06, 0.02],
                    [0.03, -0.04],
                    [-0.01, 0.0],
                ])
                .unwrap(),
            ),
        ]
    }

    /// Brute force: the distance from a segment to the shape's boundary, sampled densely
    /// (boundary points from the support map over many directions).
    fn brute_distance(shape: &ObjectShape, p0: Vec2, p1: Vec2) -> f64 {
        let sh = shape.as_shape();
        let mut best = f64::INFINITY;
        let boundary: Vec<Vec2> = match shape {
            ObjectShape::Polygon(p) => {
                let mut pts = Vec::new();
                let n = p.hull.len();
                for i in 0..n {
                    for k in 0..400 {
                        let s = k as f64 / 400.0;
                        pts.push(p.hull[i] + (p.hull[(i + 1) % n] - p.hull[i]) * s);
                    }
                }
                pts
            }
            _ => (0..4000)
                .map(|k| {
                    sh.support(batting::math::unit(
                        k as f64 * std::f64::consts::TAU / 4000.0,
                    ))
                })
                .collect(),
        };
        for y in boundary {
            let ab = p1 - p0;
            let s = ((y - p0).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            best = best.min((p0 + ab * s - y).norm());
        }
        best
    }

    proptest! {
        #[test]
        fn segment_distance_matches_dense_sampling(
            which in 0usize..4,
            x0 in -0.3f64..0.3, y0 in -0.3f64..0.3,
            angle in 0.0f64..6.3, length in 0.01f64..0.3,
        ) {
            let shape = &shapes()[which];
            let p0 = Vec2::new(x0, y0);
            let p1 = p0 + batting::math::unit(angle) * length;
            let p = segment_proximity(shape, p0, p1);
            if p.overlapping {
                // Overlap: some segment point is inside (brute distance to the boundary of a
                // crossing segment is 0, or the segment lies inside).
                prop_assert!(brute_distance(shape, p0, p1) < 2e-4 || point_distance(shape, p0).is_none());
            } else {
                let brute = brute_distance(shape, p0, p1);
                // Dense sampling overestimates by at most the sample spacing (≈ 1.2·10⁻⁴ m).
                prop_assert!(p.distance <= brute + 1e-12, "{} > {}", p.distance, brute);
                prop_assert!(brute - p.distance < 2e-4, "{} vs {}", p.distance, brute);
                // The reported points realise the distance.
                let q = p0 + (p1 - p0) * p.segment_parameter;
                prop_assert!(((q - p.object_point).norm() - p.distance).abs() < 1e-9);
                prop_assert!((p.normal.norm() - 1.0).abs() < 1e-12);
                prop_assert!(p.normal.dot(&(p.object_point - q)) >= -1e-12);
            }
        }
    }

    #[test]
    fn ellipse_closest_point_is_on_the_ellipse_and_normal_to_it() {
        let (a, b) = (0.075, 0.05);
        for k in 0..100 {
            let q = batting::math::unit(k as f64 * 0.37) * (0.08 + 0.002 * k as f64);
            let y = ellipse_closest_point(a, b, q);
            assert!(((y.x / a).powi(2) + (y.y / b).powi(2) - 1.0).abs() < 1e-12);
            // q − y is along the ellipse normal at y.
            let n = Vec2::new(y.x / (a * a), y.y / (b * b));
            assert!(batting::math::cross(n, q - y).abs() < 1e-9 * (q - y).norm() * n.norm());
        }
    }
}
