//! Drawing geometry: outlines placed in the world, sampled flights, clipping and axis ranges.
//!
//! Nothing here is physics the library does not offer: flights are [`ObjectState::after`]
//! (eq. (11)), placements are `o + R(angle)·b` (NOTES §0), outlines are the shapes' own data.

use batting::flight::ObjectState;
use batting::math::{rotation, Vec2};
use batting::shapes::ObjectShape;
use std::f64::consts::TAU;

/// Points per smooth outline (ellipse, circle): enough for a visually smooth curve.
pub const OUTLINE_POINTS: usize = 96;

/// The object's outline in its body frame (m), counter-clockwise, not closed: the ellipse or
/// circle sampled, or the polygon's own (possibly non-convex) vertices about its centroid.
pub fn body_outline(shape: &ObjectShape) -> Vec<Vec2> {
    let smooth = |a: f64, b: f64| {
        (0..OUTLINE_POINTS)
            .map(|k| {
                let s = TAU * k as f64 / OUTLINE_POINTS as f64;
                Vec2::new(a * s.cos(), b * s.sin())
            })
            .collect()
    };
    match shape {
        ObjectShape::Ellipse(e) => smooth(e.semi_axes[0], e.semi_axes[1]),
        ObjectShape::Circle(c) => smooth(c.radius, c.radius),
        ObjectShape::Polygon(p) => p.vertices.clone(),
    }
}

/// The outline placed at `state` (world frame, m): `o + R(angle)·b` for each body point.
pub fn world_outline(shape: &ObjectShape, state: &ObjectState) -> Vec<Vec2> {
    let r = rotation(state.angle);
    body_outline(shape)
        .into_iter()
        .map(|b| state.position + r * b)
        .collect()
}

/// A body-frame point placed at `state` (m).
pub fn place(state: &ObjectState, body_point: Vec2) -> Vec2 {
    state.position + rotation(state.angle) * body_point
}

/// Centre-of-mass positions of a ballistic flight from `state` over `[0, duration]` (m),
/// `points` samples (eq. (11) through [`ObjectState::after`]).
pub fn flight_path(state: &ObjectState, gravity: f64, duration: f64, points: usize) -> Vec<Vec2> {
    let n = points.max(2);
    (0..n)
        .map(|k| {
            let t = duration.max(0.0) * k as f64 / (n - 1) as f64;
            state.after(t, gravity).position
        })
        .collect()
}

/// An axis-aligned box `[x0, x1] × [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Left (data units).
    pub x0: f64,
    /// Right (data units).
    pub x1: f64,
    /// Bottom (data units).
    pub y0: f64,
    /// Top (data units).
    pub y1: f64,
}

impl Bounds {
    /// The smallest box holding all `points`, or `None` if there are none (non-finite points are skipped).
    pub fn of(points: impl IntoIterator<Item = (f64, f64)>) -> Option<Bounds> {
        let mut b: Option<Bounds> = None;
        for (x, y) in points {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            b = Some(match b {
                None => Bounds {
                    x0: x,
                    x1: x,
                    y0: y,
                    y1: y,
                },
                Some(b) => Bounds {
                    x0: b.x0.min(x),
                    x1: b.x1.max(x),
                    y0: b.y0.min(y),
                    y1: b.y1.max(y),
                },
            });
        }
        b
    }

    /// Grown by `fraction` of its size on every side, and to at least `min_size` per axis.
    pub fn padded(&self, fraction: f64, min_size: f64) -> Bounds {
        let w = (self.x1 - self.x0).max(min_size);
        let h = (self.y1 - self.y0).max(min_size);
        let (cx, cy) = (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1));
        Bounds {
            x0: cx - 0.5 * w - fraction * w,
            x1: cx + 0.5 * w + fraction * w,
            y0: cy - 0.5 * h - fraction * h,
            y1: cy + 0.5 * h + fraction * h,
        }
    }

    /// Grown about its centre so that `width/height` equals `aspect` (equal scale on both
    /// axes for a plot area of that pixel aspect).
    pub fn with_aspect(&self, aspect: f64) -> Bounds {
        let w = self.x1 - self.x0;
        let h = self.y1 - self.y0;
        let (cx, cy) = (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1));
        let (w, h) = if w / h < aspect {
            (h * aspect, h)
        } else {
            (w, w / aspect)
        };
        Bounds {
            x0: cx - 0.5 * w,
            x1: cx + 0.5 * w,
            y0: cy - 0.5 * h,
            y1: cy + 0.5 * h,
        }
    }

    /// Whether `(x, y)` lies inside (closed).
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Clip a polyline to `b` (Liang–Barsky per segment); returns the visible pieces.
pub fn clip_polyline(points: &[(f64, f64)], b: &Bounds) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        match clip_segment(w[0], w[1], b) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    if current.len() >= 2 {
                        out.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(p);
                }
                current.push(q);
                if q != w[1] {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

fn clip_segment(p: (f64, f64), q: (f64, f64), b: &Bounds) -> Option<((f64, f64), (f64, f64))> {
    if !(p.0.is_finite() && p.1.is_finite() && q.0.is_finite() && q.1.is_finite()) {
        return None;
    }
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (pk, qk) in [
        (-dx, p.0 - b.x0),
        (dx, b.x1 - p.0),
        (-dy, p.1 - b.y0),
        (dy, b.y1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (p.0 + t * dx, p.1 + t * dy);
    Some((
        if t0 == 0.0 { p } else { at(t0) },
        if t1 == 1.0 { q } else { at(t1) },
    ))
}

/// Clip a polygon to `b` (Sutherland–Hodgman); empty if nothing is visible.
pub fn clip_polygon(points: &[(f64, f64)], b: &Bounds) -> Vec<(f64, f64)> {
    type Inside = fn(&Bounds, (f64, f64)) -> bool;
    type Cross = fn(&Bounds, (f64, f64), (f64, f64)) -> (f64, f64);
    let edges: [(Inside, Cross); 4] = [
        (
            |b, p| p.0 >= b.x0,
            |b, p, q| {
                let t = (b.x0 - p.0) / (q.0 - p.0);
                (b.x0, p.1 + t * (q.1 - p.1))
            },
        ),
        (
            |b, p| p.0 <= b.x1,
            |b, p, q| {
                let t = (b.x1 - p.0) / (q.0 - p.0);
                (b.x1, p.1 + t * (q.1 - p.1))
            },
        ),
        (
            |b, p| p.1 >= b.y0,
            |b, p, q| {
                let t = (b.y0 - p.1) / (q.1 - p.1);
                (p.0 + t * (q.0 - p.0), b.y0)
            },
        ),
        (
            |b, p| p.1 <= b.y1,
            |b, p, q| {
                let t = (b.y1 - p.1) / (q.1 - p.1);
                (p.0 + t * (q.0 - p.0), b.y1)
            },
        ),
    ];
    let mut poly: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    for (inside, cross) in edges {
        if poly.is_empty() {
            break;
        }
        let input = std::mem::take(&mut poly);
        for i in 0..input.len() {
            let cur = input[i];
            let prev = input[(i + input.len() - 1) % input.len()];
            match (inside(b, cur), inside(b, prev)) {
                (true, true) => poly.push(cur),
                (true, false) => {
                    poly.push(cross(b, prev, cur));
                    poly.push(cur);
                }
                (false, true) => poly.push(cross(b, prev, cur)),
                (false, false) => {}
            }
        }
    }
    poly
}

/// Tuple form of a vector (m).
pub fn xy(v: Vec2) -> (f64, f64) {
    (v.x, v.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Bounds {
        Bounds {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        }
    }

    #[test]
    fn clipped_polyline_stays_inside_and_keeps_inner_points() {
        let line = [(-1.0, 0.5), (0.5, 0.5), (0.5, 2.0), (0.7, 0.2)];
        let pieces = clip_polyline(&line, &unit_box());
        assert_eq!(pieces.len(), 2);
        for piece in &pieces {
            for p in piece {
                assert!(unit_box().contains(*p), "{p:?}");
            }
        }
        assert_eq!(pieces[0], vec![(0.0, 0.5), (0.5, 0.5), (0.5, 1.0)]);
        assert_eq!(pieces[1].last(), Some(&(0.7, 0.2)));
    }

    #[test]
    fn clipped_square_has_the_overlap_area() {
        let area = |p: &[(f64, f64)]| {
            (0..p.len())
                .map(|i| {
                    let (a, b) = (p[i], p[(i + 1) % p.len()]);
                    a.0 * b.1 - a.1 * b.0
                })
                .sum::<f64>()
                / 2.0
        };
        let square = [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)];
        let clipped = clip_polygon(&square, &unit_box());
        assert!((area(&clipped) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn aspect_growth_keeps_the_box_inside() {
        let b = unit_box().with_aspect(2.0);
        assert!(((b.x1 - b.x0) / (b.y1 - b.y0) - 2.0).abs() < 1e-12);
        assert!(b.x0 <= 0.0 && b.x1 >= 1.0 && b.y0 <= 0.0 && b.y1 >= 1.0);
    }
}
