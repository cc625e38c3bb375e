//! The seeded throw generator: objects thrown by hand towards the arm from more than 3 m
//! away (Sec. V).
//!
//! Each quantity is drawn **uniformly** from its range (a range `[a, a]` fixes it): the release
//! point `(x, y)`, the release speed, the body angle and the spin. The **direction** (the
//! elevation of the release velocity above the horizontal; the throw goes towards −x, at the
//! arm, whose joint J₁ is the origin) is either drawn uniformly too
//! ([`Direction::Elevation`]), or, by default, **aimed** ([`Direction::AimPoint`]): a point is
//! drawn uniformly from a box in front of the arm, and the elevation is the lower of the two
//! whose *true* flight (with the world's drag) passes over that point: a thrower who aims at
//! the bat, as the paper's did, and misses by the spread of the box. If no elevation reaches the
//! point at the drawn speed the thrower throws as high at its x as the speed allows.
//!
//! The defaults are tuned so that most throws pass within the arm's reach (`l₁ + l₂ + l_b` =
//! 1.165 m from J₁) and most of those have a feasible plan, with or without drag; throws that
//! never come within reach are counted apart as "out of reach" (see [`crate::outcome`]).

use batting::error::{finite, BattingError};
use batting::flight::{ObjectState, QuadraticDrag};
use batting::math::Vec2;
use rand::RngExt;
use serde::Serialize;

/// How the direction of a throw is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Direction {
    /// Aim over a point drawn uniformly from the box `x × y` (m): the lower elevation whose true
    /// flight passes over it.
    AimPoint {
        /// Range of the aim point's x (m).
        x: [f64; 2],
        /// Range of the aim point's y (m).
        y: [f64; 2],
    },
    /// Elevation above the horizontal drawn uniformly from the range (rad).
    Elevation {
        /// Range of the elevation (rad), within (−π/2, π/2).
        range: [f64; 2],
    },
}

/// Ranges `[lo, hi]` of the release state, each drawn uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThrowSettings {
    /// Release x (m). Default `[3.0, 3.5]`: "from more than 3 m away" (Sec. V).
    pub release_x: [f64; 2],
    /// Release y (m). Default `[0.5, 1.0]`: a hand at chest to head height, J₁ at 0.
    pub release_y: [f64; 2],
    /// Release speed (m/s). Default `[6.0, 7.0]`: from 3 m, a ping-pong ball slower than about
    /// 5.5 m/s loses too much speed to drag to arrive at the bat's height.
    pub speed: [f64; 2],
    /// The direction. Default [`Direction::AimPoint`] over the box x ∈ [0.3, 0.8] m,
    /// y ∈ [0.3, 0.7] m, in front of the arm's resting bat and inside its reach, where the
    /// planner finds feasible batting states for most throws.
    pub direction: Direction,
    /// Body angle at release (rad). Default `[−π, π]`.
    pub angle: [f64; 2],
    /// Spin at release, counter-clockwise (rad/s). Default `[−10, 10]` (the ball's spin only
    /// turns its unseen orientation: the world has no Magnus force).
    pub spin: [f64; 2],
}

impl Default for ThrowSettings {
    fn default() -> Self {
        ThrowSettings {
            release_x: [3.0, 3.5],
            release_y: [0.5, 1.0],
            speed: [6.0, 7.0],
            direction: Direction::AimPoint {
                x: [0.3, 0.8],
                y: [0.3, 0.7],
            },
            angle: [-std::f64::consts::PI, std::f64::consts::PI],
            spin: [-10.0, 10.0],
        }
    }
}

fn closed_range(field: &str, r: [f64; 2]) -> Result<(), BattingError> {
    finite(&format!("{field}[0]"), r[0])?;
    finite(&format!("{field}[1]"), r[1])?;
    if r[0] > r[1] {
        return Err(BattingError::field(
            field,
            format!("must be a range [lo, hi] with lo ≤ hi, got {r:?}"),
        ));
    }
    Ok(())
}

impl ThrowSettings {
    /// Check every range; the speed must be positive and the elevation within (−π/2, π/2).
    pub fn validate(&self) -> Result<(), BattingError> {
        closed_range("throws.release_x", self.release_x)?;
        closed_range("throws.release_y", self.release_y)?;
        closed_range("throws.speed", self.speed)?;
        closed_range("throws.angle", self.angle)?;
        closed_range("throws.spin", self.spin)?;
        if self.speed[0] <= 0.0 {
            return Err(BattingError::field(
                "throws.speed",
                "the release speed must be positive",
            ));
        }
        match self.direction {
            Direction::Elevation { range } => {
                closed_range("throws.direction.range", range)?;
                let half_pi = std::f64::consts::FRAC_PI_2;
                if range[0] <= -half_pi || range[1] >= half_pi {
                    return Err(BattingError::field(
                        "throws.direction.range",
                        "the elevation must lie within (−π/2, π/2)",
                    ));
                }
            }
            Direction::AimPoint { x, y } => {
                closed_range("throws.direction.x", x)?;
                closed_range("throws.direction.y", y)?;
                if x[1] >= self.release_x[0] {
                    return Err(BattingError::field(
                        "throws.direction.x",
                        "the aim point must lie on the arm's side of the release point (smaller x)",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Draw one release state in a world with `drag` and `gravity` (m/s², along −y).
    pub fn draw<R: rand::Rng + ?Sized>(
        &self,
        rng: &mut R,
        drag: QuadraticDrag,
        gravity: f64,
    ) -> ObjectState {
        let mut u = |r: [f64; 2]| {
            if r[0] == r[1] {
                r[0]
            } else {
                r[0] + (r[1] - r[0]) * rng.random::<f64>()
            }
        };
        let x = u(self.release_x);
        let y = u(self.release_y);
        let speed = u(self.speed);
        let (direction_a, direction_b) = match self.direction {
            Direction::Elevation { range } => (range, [0.0, 0.0]),
            Direction::AimPoint { x, y } => (x, y),
        };
        let (da, db) = (u(direction_a), u(direction_b));
        let angle = u(self.angle);
        let spin = u(self.spin);
        let release = Vec2::new(x, y);
        let elevation = match self.direction {
            Direction::Elevation { .. } => da,
            Direction::AimPoint { .. } => aim(release, speed, Vec2::new(da, db), drag, gravity),
        };
        ObjectState {
            position: release,
            angle,
            velocity: Vec2::new(-speed * elevation.cos(), speed * elevation.sin()),
            angular_velocity: spin,
        }
    }
}

/// Integration step of the aiming flights (s): the thrower's aim needs millimetres, and RK4
/// at 2 ms is far better than that.
const AIM_STEP: f64 = 2e-3;
/// Elevations scanned for the first that clears the aim point (rad), before bisection.
const AIM_SCAN: [f64; 2] = [-1.0, 1.4];
/// Scan spacing (rad).
const AIM_SCAN_STEP: f64 = 0.05;
/// Bisection steps on the elevation: 2.4 rad / 2⁴⁰ is far below any aim's precision.
const AIM_BISECTIONS: usize = 40;
/// The Illinois bracket of the clearing elevation is narrowed to this width (rad) before the
/// bisection is replayed: about the replay's last spacing (0.05 rad / 2⁴⁰ = 4.5·10⁻¹⁴), so
/// that only the last one or two replayed midpoints need a flight.
const AIM_BRACKET: f64 = 5e-14;
/// Most root-finding steps in a scan cell: the Illinois steps converge superlinearly on the
/// smooth miss (about 8 steps), every third step is a bisection, so 60 steps bracket any
/// cell to `0.05 / 2²⁰` at worst; a wider bracket only means more flights in the replay.
const AIM_MAX_STEPS: usize = 60;

/// What the flight at one elevation says about the aim point.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pass {
    /// It passes `x = target_x` at this height (m).
    At(f64),
    /// It is proven to pass below `floor` (or never to get there): it is already below
    /// `floor` and no longer rising, and under gravity and drag `v_y ≤ 0` stays so (the drag
    /// opposes `v_y` and cannot reverse it; at `v_y = 0` the acceleration is `−g`).
    Below,
    /// It never gets there within 3 s or before falling 10 m.
    Never,
}

/// What the drag-free bound may be above the integrated flight's height without the scan
/// misjudging it (m): the RK4 flights at [`AIM_STEP`] are accurate to far below a micrometre,
/// and their chords between steps lie below the concave flight path.
const AIM_DRAG_FREE_MARGIN: f64 = 1e-6;

/// Height of the drag-free parabola from `release` at `speed` and `elevation` at
/// `x = target_x` (m): an upper bound of the dragged flight's height there. Along the flight
/// `d²y/dx² = −g / v_x²` with or without drag (the drag is along `v`, so it cancels from
/// `a_y v_x − v_y a_x`), and the drag only slows `|v_x|`, so the dragged path bends down at
/// least as fast from the same start and slope.
fn drag_free_height(release: Vec2, speed: f64, elevation: f64, target_x: f64, gravity: f64) -> f64 {
    let vx = -speed * elevation.cos();
    let t = (target_x - release.x) / vx;
    release.y + speed * elevation.sin() * t - 0.5 * gravity * t * t
}

/// The flight from `release` at `speed` and `elevation` until it passes `x = target_x`;
/// stops early with [`Pass::Below`] once it is below `floor` (m) and not rising
/// (`floor = −∞`: never early).
fn height_over(
    release: Vec2,
    speed: f64,
    elevation: f64,
    target_x: f64,
    floor: f64,
    drag: QuadraticDrag,
    gravity: f64,
) -> Pass {
    // The centre alone, one `propagate` step at a time (`QuadraticDrag::centre_step`).
    let (mut p, mut v) = (
        release,
        Vec2::new(-speed * elevation.cos(), speed * elevation.sin()),
    );
    let steps = (3.0 / AIM_STEP) as usize;
    for _ in 0..steps {
        let (next_p, next_v) = drag.centre_step(p, v, gravity, AIM_STEP);
        if next_p.x <= target_x {
            let w = (p.x - target_x) / (p.x - next_p.x);
            return Pass::At(p.y + w * (next_p.y - p.y));
        }
        if next_p.y < release.y - 10.0 || next_v.x >= 0.0 {
            return Pass::Never;
        }
        if next_p.y < floor && next_v.y <= 0.0 {
            return Pass::Below;
        }
        (p, v) = (next_p, next_v);
    }
    Pass::Never
}

/// The lower elevation (rad) whose flight passes over `point`: the first cell of the scan
/// `AIM_SCAN` whose upper end clears the point, then the root of the height's miss in that
/// cell; if no scanned elevation clears it, the scanned elevation that comes highest.
fn aim(release: Vec2, speed: f64, point: Vec2, drag: QuadraticDrag, gravity: f64) -> f64 {
    let height = |e: f64, floor: f64| height_over(release, speed, e, point.x, floor, drag, gravity);
    let count = ((AIM_SCAN[1] - AIM_SCAN[0]) / AIM_SCAN_STEP).round() as usize;
    let mut below = None;
    for k in 0..=count {
        let e = AIM_SCAN[0] + k as f64 * AIM_SCAN_STEP;
        // The scan only asks whether the point is cleared: a throw whose drag-free parabola
        // passes below it is below it (see `drag_free_height`), and flights already below
        // it stop.
        if drag_free_height(release, speed, e, point.x, gravity) < point.y - AIM_DRAG_FREE_MARGIN {
            below = Some(e);
            continue;
        }
        match height(e, point.y) {
            Pass::At(h) if h >= point.y => {
                let Some(lo) = below else {
                    return e; // even the flattest throw clears the point
                };
                let full = |x: f64| height(x, f64::NEG_INFINITY);
                // This flight passed the point, so it never stopped early: `full(e)` is
                // bitwise `Pass::At(h)` (the floor only adds an early exit).
                let bracket = clearing_bracket(full, point.y, lo, e, Pass::At(h));
                return replay_bisection(full, point.y, lo, e, bracket);
            }
            _ => below = Some(e),
        }
    }
    // No scanned elevation clears the point: the one that comes highest, from full flights.
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in 0..=count {
        let e = AIM_SCAN[0] + k as f64 * AIM_SCAN_STEP;
        if let Pass::At(h) = height(e, f64::NEG_INFINITY) {
            if h > best.0 {
                best = (h, e);
            }
        }
    }
    best.1
}

/// A bracket `(l, h)` within `[lo, hi]`, at most [`AIM_BRACKET`] wide, of where the flight
/// starts to clear `y` (`h` clears it, `l` does not), where `hi` clears it and `lo` does not:
/// Illinois (modified regula falsi) steps on the miss `height − y` while both ends have a
/// height, a bisection every third step (and whenever an end has none). `at_hi` is
/// `height(hi)`, already flown by the caller.
fn clearing_bracket(
    height: impl Fn(f64) -> Pass,
    y: f64,
    lo: f64,
    hi: f64,
    at_hi: Pass,
) -> (f64, f64) {
    let miss = |p: Pass| match p {
        Pass::At(h) => Some(h - y),
        Pass::Below | Pass::Never => None,
    };
    let (mut lo, mut hi) = (lo, hi);
    let (mut f_lo, mut f_hi) = (miss(height(lo)), miss(at_hi));
    // Which end the last step kept: Illinois halves the kept end's miss when it repeats.
    let mut kept = 0i8;
    for step in 0..AIM_MAX_STEPS {
        if hi - lo <= AIM_BRACKET {
            break;
        }
        let secant = match (f_lo, f_hi) {
            (Some(a), Some(b)) if step % 3 != 2 && b > a => Some(hi - b * (hi - lo) / (b - a)),
            _ => None,
        };
        let mid = secant
            .filter(|m| *m > lo && *m < hi)
            .unwrap_or(0.5 * (lo + hi));
        let f_mid = miss(height(mid));
        if f_mid.is_some_and(|f| f >= 0.0) {
            hi = mid;
            f_hi = f_mid;
            if kept == -1 {
                f_lo = f_lo.map(|f| 0.5 * f);
            }
            kept = -1;
        } else {
            lo = mid;
            f_lo = f_mid;
            if kept == 1 {
                f_hi = f_hi.map(|f| 0.5 * f);
            }
            kept = 1;
        }
    }
    (lo, hi)
}

/// The 40 bisections of `[lo, hi]` on "the flight clears `y`", replayed from a `bracket`
/// of the clearing elevation: a midpoint at or above the bracket's clearing end clears, one at
/// or below its other end does not (the height rises through `y` once in the cell), and only
/// midpoints inside the bracket are flown. Bitwise the bisection's answer, from one or two
/// flights instead of 40.
fn replay_bisection(
    height: impl Fn(f64) -> Pass,
    y: f64,
    lo: f64,
    hi: f64,
    bracket: (f64, f64),
) -> f64 {
    let clears = |e: f64| {
        if e >= bracket.1 {
            true
        } else if e <= bracket.0 {
            false
        } else {
            matches!(height(e), Pass::At(h) if h >= y)
        }
    };
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..AIM_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if clears(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn draws_stay_in_their_ranges_and_repeat_for_a_seed() {
        let s = ThrowSettings::default();
        let mut a = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let mut b = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let drag = QuadraticDrag { coefficient: 0.131 };
        for _ in 0..200 {
            let t = s.draw(&mut a, drag, 9.8);
            assert_eq!(t, s.draw(&mut b, drag, 9.8));
            assert!(t.position.x >= 3.0 && t.position.x <= 3.5);
            let speed = t.velocity.norm();
            assert!((6.0 - 1e-12..=7.0 + 1e-12).contains(&speed));
            assert!(t.velocity.x < 0.0);
        }
    }

    #[test]
    fn aimed_throws_pass_over_their_aim_point_in_the_dragged_world() {
        for k in [0.0, 0.131] {
            let drag = QuadraticDrag { coefficient: k };
            let release = Vec2::new(3.2, 0.8);
            let point = Vec2::new(0.5, 0.45);
            let e = aim(release, 6.5, point, drag, 9.8);
            let flight = crate::world::Flight::simulate(
                ObjectState {
                    position: release,
                    angle: 0.0,
                    velocity: Vec2::new(-6.5 * e.cos(), 6.5 * e.sin()),
                    angular_velocity: 0.0,
                },
                0.0,
                drag,
                9.8,
                1e-4,
                -2.0,
                2.0,
            );
            let near = flight
                .states
                .iter()
                .map(|s| (s.position - point).norm())
                .fold(f64::INFINITY, f64::min);
            // Within the spacing of the check's samples (0.65 mm).
            assert!(near < 1e-3, "k = {k}: passes {near} m from the aim point");
        }
    }

    /// The former aim: the scan with full flights, then 40 bisections, each flown.
    fn bisected_aim(release: Vec2, speed: f64, point: Vec2, drag: QuadraticDrag, g: f64) -> f64 {
        let clears = |e: f64| {
            matches!(height_over(release, speed, e, point.x, f64::NEG_INFINITY, drag, g),
                Pass::At(h) if h >= point.y)
        };
        let count = ((AIM_SCAN[1] - AIM_SCAN[0]) / AIM_SCAN_STEP).round() as usize;
        let mut below = None;
        let mut best = (f64::NEG_INFINITY, 0.0);
        for k in 0..=count {
            let e = AIM_SCAN[0] + k as f64 * AIM_SCAN_STEP;
            if clears(e) {
                let Some(lo) = below else { return e };
                let (mut lo, mut hi) = (lo, e);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if clears(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return hi;
            }
            if let Pass::At(h) = height_over(release, speed, e, point.x, f64::NEG_INFINITY, drag, g)
            {
                if h > best.0 {
                    best = (h, e);
                }
            }
            below = Some(e);
        }
        best.1
    }

    #[test]
    fn the_drag_free_parabola_bounds_the_dragged_flight_from_above() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(23);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
        for _ in 0..200 {
            let release = Vec2::new(u(3.0, 3.5), u(0.5, 1.0));
            let (speed, e, x) = (u(4.0, 8.0), u(-1.0, 1.4), u(0.0, 1.0));
            let drag = QuadraticDrag {
                coefficient: u(0.0, 0.5),
            };
            let bound = drag_free_height(release, speed, e, x, 9.8);
            if let Pass::At(h) = height_over(release, speed, e, x, f64::NEG_INFINITY, drag, 9.8) {
                assert!(h <= bound + 1e-9, "{h} above the drag-free {bound}");
            }
        }
    }

    #[test]
    fn aim_is_the_bisected_aim() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(17);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
        for _ in 0..60 {
            let release = Vec2::new(u(3.0, 3.5), u(0.5, 1.0));
            // Aim points beyond the default box too, some out of reach at the speed.
            let point = Vec2::new(u(0.0, 1.0), u(0.0, 2.5));
            let speed = u(4.0, 8.0);
            let drag = QuadraticDrag {
                coefficient: u(0.0, 0.3),
            };
            let new = aim(release, speed, point, drag, 9.8);
            let old = bisected_aim(release, speed, point, drag, 9.8);
            assert!(
                (new - old).abs() < 1e-12,
                "{release:?} {point:?} {speed}: {new} vs {old}"
            );
        }
    }

    #[test]
    fn reversed_range_is_rejected() {
        let s = ThrowSettings {
            speed: [6.0, 5.0],
            ..ThrowSettings::default()
        };
        assert!(s.validate().is_err());
    }
}
