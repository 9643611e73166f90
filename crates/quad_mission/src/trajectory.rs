//! Reference trajectories `t_gen -> (p_r, v_r, a_r)` (section 5, eqs. 37-39), in NED.
//!
//! Every trajectory is flown at constant speed along its path, is C1 (p_r and v_r
//! continuous) and has bounded acceleration (|a_r| <= speed^2 / smallest turn radius), so the
//! tracking error stays small at corners and the R_t guard of the automaton is not tripped by
//! the reference itself.
//!
//! - [`Trajectory::circle`]: loitering around a centre. At `t_gen = 0` the reference is at the
//!   north point of the circle (centre + radius along x) and moves towards the east, i.e.
//!   clockwise seen from above (x north, y east).
//! - [`Trajectory::lawnmower`]: surveillance of a rectangle by lanes parallel to x (north)
//!   spaced by `spacing` in y, joined by semicircles of radius `spacing / 2`. The lanes are
//!   flown from the `(min x, min y)` corner, the first lane northwards, stepping east. After
//!   the last lane the path closes back to the start smoothly with quarter turns of the same
//!   radius along the outside of the rectangle (one `spacing` beyond the west edge, and also
//!   beyond the east and south edges when the number of lanes is odd), so the pattern repeats
//!   forever as a closed loop: no stops, no reversals.
//! - [`Trajectory::waypoints_from_file`]: a polyline from a JSON file (format in
//!   [`WaypointFile`]), every corner rounded by a circular arc tangent to both legs.
//!
//! Open waypoint paths (`"loop": false`) are flown once: [`Trajectory::duration`] is then
//! `Some(length / speed)`, after which the reference stays at the last waypoint with zero
//! velocity; the automaton treats the end of an open path like `t_gen_end` (mission complete,
//! return to the pad), so the velocity step at the end is never tracked.

use std::path::Path as FsPath;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

quad_core::code_table! {
    /// Which reference the controller flies: the `trajectory` parameter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub enum TrajectoryKind ("trajectory") {
        /// A circle (`circle.*`), flown counter-clockwise seen from above.
        Circle = 0 => "circle",
        /// A lawnmower survey of a rectangle (`lawn.*`).
        Lawnmower = 1 => "lawnmower",
        /// The waypoints of `mission_file`.
        Waypoints = 2 => "waypoints",
        /// Hover over the pad at `z_traj`: the endurance test of the calibration.
        Hover = 3 => "hover",
    }
}

use super::error::MissionError;

type V3 = Vector3<f64>;

/// One sample of the reference: position, velocity and acceleration (NED).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RefPoint {
    /// p_r(t_gen), m.
    pub p: V3,
    /// v_r(t_gen), m/s.
    pub v: V3,
    /// a_r(t_gen), m/s^2.
    pub a: V3,
}

impl RefPoint {
    /// A point at rest.
    pub fn at_rest(p: V3) -> Self {
        RefPoint {
            p,
            v: V3::zeros(),
            a: V3::zeros(),
        }
    }
}

/// A piece of a path, parametrized by arc length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Segment {
    /// Straight line `start + s dir`, `0 <= s <= length`.
    Line {
        /// First point.
        start: V3,
        /// Unit direction.
        dir: V3,
        /// Length, m.
        length: f64,
    },
    /// Circular arc `center + radius (cos(s/r) e1 + sin(s/r) e2)`, `0 <= s <= radius angle`.
    Arc {
        /// Centre of the circle.
        center: V3,
        /// Unit vector from the centre to the first point.
        e1: V3,
        /// Unit tangent at the first point (orthogonal to `e1`).
        e2: V3,
        /// Radius, m.
        radius: f64,
        /// Swept angle, rad (> 0).
        angle: f64,
    },
}

impl Segment {
    /// Arc length of the segment.
    pub fn length(&self) -> f64 {
        match self {
            Segment::Line { length, .. } => *length,
            Segment::Arc { radius, angle, .. } => radius * angle,
        }
    }

    /// Sample at arc length `s` (clamped to the segment) when flown at `speed`.
    pub fn sample(&self, s: f64, speed: f64) -> RefPoint {
        let s = s.clamp(0.0, self.length());
        match self {
            Segment::Line { start, dir, .. } => RefPoint {
                p: start + dir * s,
                v: dir * speed,
                a: V3::zeros(),
            },
            Segment::Arc {
                center,
                e1,
                e2,
                radius,
                ..
            } => {
                let phi = s / radius;
                let (sin_phi, cos_phi) = phi.sin_cos();
                let radial = e1 * cos_phi + e2 * sin_phi;
                RefPoint {
                    p: center + radial * *radius,
                    v: (e2 * cos_phi - e1 * sin_phi) * speed,
                    a: -radial * (speed * speed / radius),
                }
            }
        }
    }
}

/// A path made of lines and arcs, parametrized by arc length; closed (a loop) or open.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Path {
    segments: Vec<Segment>,
    /// Arc length at the start of each segment.
    starts: Vec<f64>,
    length: f64,
    closed: bool,
}

impl Path {
    fn from_segments(segments: Vec<Segment>, closed: bool) -> Self {
        let mut starts = Vec::with_capacity(segments.len());
        let mut s = 0.0;
        for seg in &segments {
            starts.push(s);
            s += seg.length();
        }
        Path {
            segments,
            starts,
            length: s,
            closed,
        }
    }

    /// The segments, in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Arc length at the start of each segment (same order as [`Path::segments`]).
    pub fn segment_starts(&self) -> &[f64] {
        &self.starts
    }

    /// Total length, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Whether the path is a loop.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Smallest arc radius of the path (infinity when it has no arc).
    pub fn min_radius(&self) -> f64 {
        self.segments
            .iter()
            .filter_map(|s| match s {
                Segment::Arc { radius, .. } => Some(*radius),
                Segment::Line { .. } => None,
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Sample at arc length `s` when flown at `speed`. A closed path wraps around; an open
    /// one stays at its end points (at rest) outside `[0, length]`.
    pub fn sample(&self, s: f64, speed: f64) -> RefPoint {
        let last = self.segments.len() - 1;
        let s = if self.closed {
            s.rem_euclid(self.length)
        } else if s >= self.length {
            let end = self.segments[last].sample(f64::INFINITY, speed);
            return RefPoint::at_rest(end.p);
        } else if s <= 0.0 {
            // Before the start only when t_gen < 0, which the automaton never produces.
            return self.segments[0].sample(0.0, speed);
        } else {
            s
        };
        let idx = self.starts.partition_point(|&st| st <= s).saturating_sub(1);
        let idx = idx.min(last);
        self.segments[idx].sample(s - self.starts[idx], speed)
    }

    /// A polyline through `points` with every corner replaced by a circular arc of radius
    /// `corner_radius` tangent to both legs. Where two corners share a leg too short for both
    /// tangent lengths, each corner gets at most half of the leg (its radius shrinks
    /// accordingly). Closed: the last point connects back to the first and that corner is
    /// rounded too; the path starts where the arc of the first corner ends. Collinear points
    /// are allowed; a reversal of direction (turn close to 180 degrees) is an error.
    pub fn rounded_polyline(
        points: &[V3],
        corner_radius: f64,
        closed: bool,
    ) -> Result<Path, String> {
        let n = points.len();
        if n < 2 {
            return Err(format!("need at least 2 points, got {n}"));
        }
        if closed && n < 3 {
            return Err(format!("a loop needs at least 3 points, got {n}"));
        }
        if !(corner_radius.is_finite() && corner_radius > 0.0) {
            return Err(format!(
                "corner radius must be finite and > 0, got {corner_radius}"
            ));
        }
        for (i, p) in points.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(format!("point {i} is not finite: {:?}", p.as_slice()));
            }
        }
        let n_legs = if closed { n } else { n - 1 };
        let mut dirs = Vec::with_capacity(n_legs);
        let mut lens = Vec::with_capacity(n_legs);
        for i in 0..n_legs {
            let d = points[(i + 1) % n] - points[i];
            let length = d.norm();
            if length < 1e-6 {
                return Err(format!(
                    "points {i} and {} coincide (degenerate segment)",
                    (i + 1) % n
                ));
            }
            dirs.push(d / length);
            lens.push(length);
        }
        // Corner at vertex i joins leg i-1 (incoming) and leg i (outgoing).
        // tangent[i] = distance from the vertex to the arc's tangent points.
        let mut tangent = vec![0.0; n];
        let mut radius = vec![0.0; n];
        let mut angle = vec![0.0; n];
        let corners: Vec<usize> = if closed {
            (0..n).collect()
        } else {
            (1..n - 1).collect()
        };
        for &i in &corners {
            let leg_in = (i + n_legs - 1) % n_legs;
            let leg_out = i % n_legs;
            let cos_turn = dirs[leg_in].dot(&dirs[leg_out]).clamp(-1.0, 1.0);
            let theta = cos_turn.acos();
            if theta > std::f64::consts::PI - 1e-3 {
                return Err(format!("the path reverses direction at point {i}"));
            }
            if theta < 1e-9 {
                continue;
            }
            let half_tan = (theta / 2.0).tan();
            let t = (corner_radius * half_tan)
                .min(0.5 * lens[leg_in])
                .min(0.5 * lens[leg_out]);
            tangent[i] = t;
            radius[i] = t / half_tan;
            angle[i] = theta;
        }
        let arc_at = |i: usize| -> Option<Segment> {
            if angle[i] == 0.0 {
                return None;
            }
            let leg_in = (i + n_legs - 1) % n_legs;
            let leg_out = i % n_legs;
            let d_in = dirs[leg_in];
            let d_out = dirs[leg_out];
            let normal = (d_out - d_in * d_out.dot(&d_in)).normalize();
            let t1 = points[i] - d_in * tangent[i];
            Some(Segment::Arc {
                center: t1 + normal * radius[i],
                e1: -normal,
                e2: d_in,
                radius: radius[i],
                angle: angle[i],
            })
        };
        let mut segs = Vec::new();
        for leg in 0..n_legs {
            let start = leg;
            let end = (leg + 1) % n;
            let len = lens[leg] - tangent[start] - tangent[end];
            if len > 1e-12 {
                segs.push(Segment::Line {
                    start: points[start] + dirs[leg] * tangent[start],
                    dir: dirs[leg],
                    length: len,
                });
            }
            let corner_at_end = closed || end < n - 1;
            if corner_at_end {
                if let Some(arc) = arc_at(end) {
                    segs.push(arc);
                }
            }
        }
        Ok(Path::from_segments(segs, closed))
    }
}

/// The JSON format of a waypoint mission file (`mission_file`):
///
/// ```json
/// { "waypoints": [[0.0, 0.0, -1.5], [4.0, 0.0, -1.5], [4.0, 3.0, -2.0]],
///   "corner_radius": 0.5,
///   "loop": true,
///   "speed": 0.5 }
/// ```
///
/// - `waypoints`: at least 2 points `[x, y, z]` in metres, NED (z <= 0: at or above the
///   ground; z = -1.5 is 1.5 m up). Consecutive points must differ; the path must not
///   reverse direction at a waypoint.
/// - `corner_radius` (optional, default 0.5 m, > 0): radius of the arc that rounds every
///   corner (reduced where the legs are too short, see [`Path::rounded_polyline`]).
/// - `loop` (optional, default true): close the polygon and repeat forever; false flies the
///   route once (the mission then completes, see the module documentation). A loop needs at
///   least 3 waypoints.
/// - `speed` (optional): overrides `v_traj`, m/s, > 0.
///
/// Unknown fields are an error (they are most likely typos).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointFile {
    /// Waypoints `[x, y, z]`, NED, m.
    pub waypoints: Vec<[f64; 3]>,
    /// Corner radius, m.
    #[serde(default = "default_corner_radius")]
    pub corner_radius: f64,
    /// Closed loop (repeat) or flown once.
    #[serde(default = "default_true", rename = "loop")]
    pub looped: bool,
    /// Optional speed override, m/s.
    #[serde(default)]
    pub speed: Option<f64>,
}

fn default_corner_radius() -> f64 {
    0.5
}

fn default_true() -> bool {
    true
}

/// A reference trajectory, sampled at the generalized time `t_gen` (eq. 36).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Trajectory {
    /// A horizontal circle (loitering).
    Circle {
        /// Centre, x (north), m.
        center_x: f64,
        /// Centre, y (east), m.
        center_y: f64,
        /// Radius, m (> 0).
        radius: f64,
        /// Speed along the circle, m/s (> 0).
        speed: f64,
        /// Altitude as NED z, m (<= 0).
        z: f64,
    },
    /// Rectangle surveillance (see the module documentation for the pattern).
    Lawnmower {
        /// Rectangle corner, x, m.
        x0: f64,
        /// Rectangle corner, y, m.
        y0: f64,
        /// Opposite corner, x, m.
        x1: f64,
        /// Opposite corner, y, m.
        y1: f64,
        /// Lane spacing, m (> 0); turn radius = spacing / 2.
        spacing: f64,
        /// Speed, m/s.
        speed: f64,
        /// NED z, m.
        z: f64,
        /// The closed path built from the above.
        path: Path,
    },
    /// Hold one point: the endurance test of section 4 (hover until the thrust loss
    /// saturates) that calibrates eq. (44).
    Hover {
        /// The point, NED, m.
        p: V3,
    },
    /// A waypoint route with rounded corners.
    Waypoints {
        /// Where it came from (file name), for messages.
        source: String,
        /// Speed, m/s.
        speed: f64,
        /// The path.
        path: Path,
    },
}

fn check_speed(speed: f64, name: &str) -> Result<(), MissionError> {
    if speed.is_finite() && speed > 0.0 {
        Ok(())
    } else {
        Err(MissionError::param(
            name,
            format!("speed must be finite and > 0, got {speed}"),
        ))
    }
}

fn check_altitude(z: f64) -> Result<(), MissionError> {
    if z.is_finite() && z <= 0.0 {
        Ok(())
    } else {
        Err(MissionError::param(
            "z_traj",
            format!("must be finite and <= 0 (NED: above the ground), got {z}"),
        ))
    }
}

impl Trajectory {
    /// Hold `(x, y, z)` (NED, `z <= 0`).
    pub fn hover(x: f64, y: f64, z: f64) -> Result<Trajectory, MissionError> {
        check_altitude(z)?;
        if !(x.is_finite() && y.is_finite()) {
            return Err(MissionError::param(
                "pad.x",
                format!("the hover point must be finite, got ({x}, {y})"),
            ));
        }
        Ok(Trajectory::Hover {
            p: V3::new(x, y, z),
        })
    }

    /// A circle of `radius` around `(center_x, center_y)` at NED height `z`, flown at `speed`.
    pub fn circle(
        center_x: f64,
        center_y: f64,
        radius: f64,
        speed: f64,
        z: f64,
    ) -> Result<Self, MissionError> {
        if !(center_x.is_finite() && center_y.is_finite()) {
            return Err(MissionError::param(
                "circle.center",
                format!("must be finite, got ({center_x}, {center_y})"),
            ));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(MissionError::param(
                "circle.radius",
                format!("must be finite and > 0, got {radius}"),
            ));
        }
        check_speed(speed, "v_traj")?;
        check_altitude(z)?;
        Ok(Trajectory::Circle {
            center_x,
            center_y,
            radius,
            speed,
            z,
        })
    }

    /// Largest number of lawnmower lanes: the route is built at initialization, and a
    /// spacing absurdly small for its rectangle must be an error, not an allocation that
    /// aborts the master's process.
    pub const MAX_LAWN_LANES: usize = 100_000;

    /// A lawnmower over the rectangle with corners `(x0, y0)`, `(x1, y1)`: lanes along x
    /// spaced by `spacing`, turn radius `spacing / 2`. Both sides must be at least `spacing`.
    #[allow(clippy::too_many_arguments)]
    pub fn lawnmower(
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        spacing: f64,
        speed: f64,
        z: f64,
    ) -> Result<Self, MissionError> {
        for (name, v) in [
            ("lawn.x0", x0),
            ("lawn.y0", y0),
            ("lawn.x1", x1),
            ("lawn.y1", y1),
        ] {
            if !v.is_finite() {
                return Err(MissionError::param(
                    name,
                    format!("must be finite, got {v}"),
                ));
            }
        }
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(MissionError::param(
                "lawn.spacing",
                format!("must be finite and > 0, got {spacing}"),
            ));
        }
        check_speed(speed, "v_traj")?;
        check_altitude(z)?;
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        if xb - xa < spacing {
            return Err(MissionError::param(
                "lawn.x1",
                format!(
                    "degenerate rectangle: |x1 - x0| = {} must be >= lawn.spacing = {spacing}",
                    xb - xa
                ),
            ));
        }
        if yb - ya < spacing {
            return Err(MissionError::param(
                "lawn.y1",
                format!(
                    "degenerate rectangle: |y1 - y0| = {} must be >= lawn.spacing = {spacing}",
                    yb - ya
                ),
            ));
        }
        let s = spacing;
        let lanes_f = ((yb - ya) / s + 1e-9).floor() + 1.0;
        if lanes_f > Self::MAX_LAWN_LANES as f64 {
            return Err(MissionError::param(
                "lawn.spacing",
                format!(
                    "{spacing} m over |y1 - y0| = {} m makes {lanes_f:.3e} lanes, more than the \
                     limit of {}",
                    yb - ya,
                    Self::MAX_LAWN_LANES
                ),
            ));
        }
        let lanes = lanes_f as usize;
        let mut pts: Vec<V3> = Vec::with_capacity(2 * lanes + 4);
        for k in 0..lanes {
            let y = ya + k as f64 * s;
            if k & 1 == 0 {
                pts.push(V3::new(xa, y, z));
                pts.push(V3::new(xb, y, z));
            } else {
                pts.push(V3::new(xb, y, z));
                pts.push(V3::new(xa, y, z));
            }
        }
        let y_last = ya + (lanes - 1) as f64 * s;
        pts.pop();
        if lanes & 1 == 0 {
            // The last lane ends on the west edge, heading south (-x): close along x = xa - s.
            pts.push(V3::new(xa - s, y_last, z));
            pts.push(V3::new(xa - s, ya, z));
        } else {
            // The last lane ends on the east edge: go round the outside (east, south, west).
            pts.push(V3::new(xb + s, y_last, z));
            pts.push(V3::new(xb + s, ya - s, z));
            pts.push(V3::new(xa - s, ya - s, z));
            pts.push(V3::new(xa - s, ya, z));
        }
        let path = Path::rounded_polyline(&pts, s / 2.0, true)
            .map_err(|m| MissionError::param("lawn.spacing", m))?;
        Ok(Trajectory::Lawnmower {
            x0,
            y0,
            x1,
            y1,
            spacing,
            speed,
            z,
            path,
        })
    }

    /// Largest waypoint coordinate, m: a route of 1000 km from the pad is far beyond any
    /// battery, and the path geometry (lengths, corner tangents) stays well inside f64.
    pub const MAX_WAYPOINT_COORDINATE: f64 = 1e6;

    /// A waypoint route from explicit points (NED), flown at `speed`; every coordinate
    /// finite and within [`Self::MAX_WAYPOINT_COORDINATE`].
    pub fn waypoints(
        points: &[V3],
        corner_radius: f64,
        looped: bool,
        speed: f64,
        source: &str,
    ) -> Result<Self, MissionError> {
        check_speed(speed, "v_traj")?;
        for (i, p) in points.iter().enumerate() {
            if !p
                .iter()
                .all(|c| c.is_finite() && c.abs() <= Self::MAX_WAYPOINT_COORDINATE)
            {
                return Err(MissionError::data(format!(
                    "{source}: waypoint {i} is ({}, {}, {}); coordinates must be finite and \
                     within +-{} m",
                    p.x,
                    p.y,
                    p.z,
                    Self::MAX_WAYPOINT_COORDINATE
                )));
            }
            if p.z > 0.0 {
                return Err(MissionError::data(format!(
                    "{source}: waypoint {i} has z = {} > 0, below the ground (NED, z down)",
                    p.z
                )));
            }
        }
        let path = Path::rounded_polyline(points, corner_radius, looped)
            .map_err(|m| MissionError::data(format!("{source}: {m}")))?;
        Ok(Trajectory::Waypoints {
            source: source.to_string(),
            speed,
            path,
        })
    }

    /// Parse a waypoint mission from JSON text (format: [`WaypointFile`]).
    pub fn waypoints_from_json(
        text: &str,
        default_speed: f64,
        source: &str,
    ) -> Result<Self, MissionError> {
        let file: WaypointFile = serde_json::from_str(text)
            .map_err(|e| MissionError::data(format!("{source}: malformed mission JSON: {e}")))?;
        let speed = file.speed.unwrap_or(default_speed);
        if !(speed.is_finite() && speed > 0.0) {
            return Err(MissionError::data(format!(
                "{source}: speed must be finite and > 0, got {speed}"
            )));
        }
        if file.waypoints.len() < 2 {
            return Err(MissionError::data(format!(
                "{source}: need at least 2 waypoints, got {}",
                file.waypoints.len()
            )));
        }
        let pts: Vec<V3> = file
            .waypoints
            .iter()
            .map(|w| V3::new(w[0], w[1], w[2]))
            .collect();
        Self::waypoints(&pts, file.corner_radius, file.looped, speed, source)
    }

    /// Load a waypoint mission from a JSON file (format: [`WaypointFile`]) that parameter
    /// `parameter` names, read by [`quad_core::files::read_parameter_file`]. Every error names
    /// the file.
    pub fn waypoints_from_file(
        parameter: &str,
        path: impl AsRef<FsPath>,
        default_speed: f64,
    ) -> Result<Self, MissionError> {
        let path = path.as_ref();
        let text = quad_core::files::read_parameter_file(parameter, path).map_err(|e| {
            MissionError::file(
                path,
                format!("cannot read mission file ({}): {}", e.parameter, e.reason),
            )
        })?;
        Self::waypoints_from_json(&text, default_speed, &path.display().to_string()).map_err(|e| {
            match e {
                MissionError::Data { message } => {
                    let prefix = format!("{}: ", path.display());
                    let message = message
                        .strip_prefix(&prefix)
                        .map(str::to_string)
                        .unwrap_or(message);
                    MissionError::file(path, message)
                }
                other => other,
            }
        })
    }

    /// Speed along the path, m/s.
    pub fn speed(&self) -> f64 {
        match self {
            Trajectory::Circle { speed, .. }
            | Trajectory::Lawnmower { speed, .. }
            | Trajectory::Waypoints { speed, .. } => *speed,
            Trajectory::Hover { .. } => 0.0,
        }
    }

    /// Length of one lap (or of the route), m.
    pub fn length(&self) -> f64 {
        match self {
            Trajectory::Circle { radius, .. } => 2.0 * std::f64::consts::PI * radius,
            Trajectory::Hover { .. } => 0.0,
            Trajectory::Lawnmower { path, .. } | Trajectory::Waypoints { path, .. } => {
                path.length()
            }
        }
    }

    /// Smallest turn radius: |a_r| never exceeds `speed^2 / min_turn_radius`.
    pub fn min_turn_radius(&self) -> f64 {
        match self {
            Trajectory::Circle { radius, .. } => *radius,
            Trajectory::Hover { .. } => f64::INFINITY,
            Trajectory::Lawnmower { path, .. } | Trajectory::Waypoints { path, .. } => {
                path.min_radius()
            }
        }
    }

    /// `Some(duration)` for a route flown once (open waypoint path), `None` for loops.
    pub fn duration(&self) -> Option<f64> {
        match self {
            Trajectory::Waypoints { path, speed, .. } if !path.is_closed() => {
                Some(path.length() / speed)
            }
            _ => None,
        }
    }

    /// The path, for the path-based kinds (None for the analytic circle).
    pub fn path(&self) -> Option<&Path> {
        match self {
            Trajectory::Circle { .. } | Trajectory::Hover { .. } => None,
            Trajectory::Lawnmower { path, .. } | Trajectory::Waypoints { path, .. } => Some(path),
        }
    }

    /// p_r, v_r, a_r at generalized time `t_gen`.
    pub fn sample(&self, t_gen: f64) -> RefPoint {
        match self {
            Trajectory::Circle {
                center_x,
                center_y,
                radius,
                speed,
                z,
            } => {
                let phi = speed * t_gen / radius;
                let (sin_phi, cos_phi) = phi.sin_cos();
                RefPoint {
                    p: V3::new(center_x + radius * cos_phi, center_y + radius * sin_phi, *z),
                    v: V3::new(-speed * sin_phi, speed * cos_phi, 0.0),
                    a: V3::new(cos_phi, sin_phi, 0.0) * (-speed * speed / radius),
                }
            }
            Trajectory::Lawnmower { path, speed, .. }
            | Trajectory::Waypoints { path, speed, .. } => path.sample(speed * t_gen, *speed),
            Trajectory::Hover { p } => RefPoint::at_rest(*p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Check C1 continuity at every segment boundary, speed == v, |a| bound, and that the
    /// numerical derivative of p matches v (and of v matches a) everywhere.
    fn check_smooth(tr: &Trajectory) {
        let v = tr.speed();
        let a_max = v * v / tr.min_turn_radius();
        // Boundaries in time.
        let mut bounds: Vec<f64> = match tr.path() {
            Some(p) => p.segment_starts().iter().map(|s| s / v).collect(),
            None => vec![0.0],
        };
        bounds.push(tr.length() / v);
        let closed = tr.duration().is_none();
        let dt = 1e-7;
        for &tb in &bounds {
            if !closed && (tb <= 0.0 || tb >= tr.length() / v) {
                continue;
            }
            let before = tr.sample(tb - dt);
            let after = tr.sample(tb + dt);
            assert!(
                (before.p - after.p).norm() < 4.0 * v * dt,
                "position jump {} at t = {tb}",
                (before.p - after.p).norm()
            );
            assert!(
                (before.v - after.v).norm() < 1e-5,
                "velocity jump {} at t = {tb}",
                (before.v - after.v).norm()
            );
        }
        let t_end = if closed {
            2.5 * tr.length() / v
        } else {
            tr.length() / v
        };
        let n = 20_000;
        let h = 1e-4;
        for k in 1..n {
            let t = t_end * k as f64 / n as f64;
            let r = tr.sample(t);
            assert!(
                (r.v.norm() - v).abs() < 1e-9,
                "speed {} at t = {t}",
                r.v.norm()
            );
            assert!(
                r.a.norm() <= a_max * (1.0 + 1e-9),
                "|a| {} > {a_max}",
                r.a.norm()
            );
            if !closed && t + h >= t_end {
                continue;
            }
            let r1 = tr.sample(t + h);
            let r0 = tr.sample(t - h);
            let dp = (r1.p - r0.p) / (2.0 * h);
            assert!((dp - r.v).norm() < 1e-3 * v.max(1.0), "dp/dt != v at {t}");
            // a is discontinuous (bounded jumps) at line/arc boundaries: only check the
            // jump is within the bound.
            let dv = (r1.v - r0.v) / (2.0 * h);
            assert!(
                dv.norm() <= a_max * 1.01 + 1e-6,
                "dv/dt {} at {t}",
                dv.norm()
            );
        }
    }

    #[test]
    fn circle_is_smooth_and_starts_north() {
        let c = Trajectory::circle(3.0, 1.0, 2.0, 0.5, -1.5).unwrap();
        check_smooth(&c);
        let r = c.sample(0.0);
        assert!((r.p - V3::new(5.0, 1.0, -1.5)).norm() < 1e-12);
        assert!((r.v - V3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
        assert!((r.a.norm() - 0.125).abs() < 1e-12);
        // One lap brings it back.
        let lap = c.length() / 0.5;
        assert!((c.sample(lap).p - r.p).norm() < 1e-9);
    }

    #[test]
    fn lawnmower_even_and_odd_lanes_are_smooth_closed_loops() {
        for (y1, lanes) in [(4.0, 4usize), (3.0, 3), (1.0, 2)] {
            let lm = Trajectory::lawnmower(1.0, 0.0, 6.0, y1, 1.0, 0.5, -1.5).unwrap();
            check_smooth(&lm);
            assert!((lm.min_turn_radius() - 0.5).abs() < 1e-12);
            let p = lm.path().unwrap();
            assert!(p.is_closed());
            // Loop closes: end == start.
            let end = p.sample(p.length() - 1e-12, 0.5);
            let start = p.sample(0.0, 0.5);
            assert!((end.p - start.p).norm() < 1e-6);
            // Every lane y is visited by a line heading +-x within [x0, x1].
            for k in 0..lanes {
                let y = k as f64;
                assert!(
                    p.segments().iter().any(|s| matches!(s,
                        Segment::Line { start, dir, .. }
                            if (start.y - y).abs() < 1e-9 && dir.x.abs() > 0.999)),
                    "lane {k} missing"
                );
            }
        }
    }

    #[test]
    fn lawnmower_validation() {
        assert!(Trajectory::lawnmower(0.0, 0.0, 5.0, 4.0, 0.0, 0.5, -1.5).is_err());
        assert!(Trajectory::lawnmower(0.0, 0.0, 5.0, 4.0, -1.0, 0.5, -1.5).is_err());
        let e = Trajectory::lawnmower(0.0, 0.0, 0.5, 4.0, 1.0, 0.5, -1.5).unwrap_err();
        assert!(e.to_string().contains("lawn.x1"), "{e}");
        let e = Trajectory::lawnmower(0.0, 0.0, 5.0, 0.0, 1.0, 0.5, -1.5).unwrap_err();
        assert!(e.to_string().contains("degenerate"), "{e}");
        assert!(Trajectory::lawnmower(0.0, 0.0, 5.0, 4.0, 1.0, 0.0, -1.5).is_err());
        // A spacing absurdly small for its rectangle is refused before anything is built.
        let e = Trajectory::lawnmower(0.0, 0.0, 1e6, 1e6, 1e-9, 0.5, -1.5).unwrap_err();
        assert!(
            e.to_string().contains("lawn.spacing") && e.to_string().contains("lanes"),
            "{e}"
        );
        assert!(Trajectory::lawnmower(0.0, 0.0, 1e6, 1e6, 1e-300, 0.5, -1.5).is_err());
        assert!(Trajectory::circle(0.0, 0.0, 0.0, 0.5, -1.5).is_err());
        assert!(Trajectory::circle(0.0, 0.0, f64::NAN, 0.5, -1.5).is_err());
        assert!(Trajectory::circle(0.0, 0.0, 1.0, 0.5, 1.0).is_err());
    }

    #[test]
    fn waypoint_loop_and_open_route() {
        let json = r#"{"waypoints": [[0,0,-1.5],[4,0,-1.5],[4,3,-2.0],[1,4,-1.5]],
                       "corner_radius": 0.6, "loop": true}"#;
        let tr = Trajectory::waypoints_from_json(json, 0.5, "test.json").unwrap();
        check_smooth(&tr);
        assert!(tr.duration().is_none());
        assert!(tr.min_turn_radius() <= 0.6 + 1e-12);

        let json = r#"{"waypoints": [[0,0,-1.5],[4,0,-1.5],[4,3,-1.5]], "loop": false,
                       "speed": 0.7}"#;
        let tr = Trajectory::waypoints_from_json(json, 0.5, "open.json").unwrap();
        check_smooth(&tr);
        assert_eq!(tr.speed(), 0.7);
        let d = tr.duration().unwrap();
        assert!((d * 0.7 - tr.length()).abs() < 1e-12);
        // Starts at the first waypoint, ends (at rest) at the last.
        assert!((tr.sample(0.0).p - V3::new(0.0, 0.0, -1.5)).norm() < 1e-12);
        let end = tr.sample(d + 5.0);
        assert!((end.p - V3::new(4.0, 3.0, -1.5)).norm() < 1e-9);
        assert_eq!(end.v, V3::zeros());
        // Short legs shrink the corner radius instead of failing.
        let json = r#"{"waypoints": [[0,0,-1],[1,0,-1],[1,0.2,-1],[2,0.2,-1]], "loop": false,
                       "corner_radius": 5}"#;
        let tr = Trajectory::waypoints_from_json(json, 0.5, "short.json").unwrap();
        check_smooth(&tr);
        assert!((tr.min_turn_radius() - 0.1).abs() < 1e-9);
    }

    #[test]
    fn waypoints_at_the_coordinate_limit_give_finite_samples() {
        // The largest route allowed, with an absurd corner radius: built, and every sample
        // finite (no NaN reaches the clamp of the arc length).
        let m = Trajectory::MAX_WAYPOINT_COORDINATE;
        let pts = [
            V3::new(m, m, -m),
            V3::new(-m, m, -m),
            V3::new(-m, -m, 0.0),
            V3::new(m, -m, -1.0),
        ];
        for radius in [0.5, 1e6, 1e300] {
            let Ok(tr) = Trajectory::waypoints(&pts, radius, true, 1e3, "edge") else {
                continue;
            };
            assert!(tr.length().is_finite());
            for k in 0..200 {
                let r = tr.sample(k as f64 * tr.length() / 1e3 / 100.0);
                assert!(
                    r.p.iter()
                        .chain(r.v.iter())
                        .chain(r.a.iter())
                        .all(|x| x.is_finite()),
                    "radius {radius}, sample {k}: {r:?}"
                );
            }
        }
    }

    #[test]
    fn waypoint_errors_name_file_and_problem() {
        let dir = std::env::temp_dir().join(format!("quadfmu_wp_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cases: &[(&str, &str)] = &[
            ("bad.json", "{ not json"),
            ("one.json", r#"{"waypoints": [[0,0,-1]]}"#),
            ("nan.json", r#"{"waypoints": [[0,0,-1],[1e400,0,-1]]}"#),
            (
                "dup.json",
                r#"{"waypoints": [[0,0,-1],[0,0,-1],[1,0,-1]], "loop": false}"#,
            ),
            (
                "rev.json",
                r#"{"waypoints": [[0,0,-1],[1,0,-1],[0,0,-1]], "loop": false}"#,
            ),
            (
                "typo.json",
                r#"{"waypoints": [[0,0,-1],[1,0,-1]], "corner_raduis": 1}"#,
            ),
            ("loop2.json", r#"{"waypoints": [[0,0,-1],[1,0,-1]]}"#),
            (
                "under.json",
                r#"{"waypoints": [[0,0,1],[1,0,-1]], "loop": false}"#,
            ),
            (
                "r0.json",
                r#"{"waypoints": [[0,0,-1],[1,0,-1]], "corner_radius": 0, "loop": false}"#,
            ),
            (
                "huge.json",
                r#"{"waypoints": [[1e308,0,-1],[-1e308,0,-1],[0,1e308,-1]]}"#,
            ),
            (
                "far.json",
                r#"{"waypoints": [[0,0,-1],[2e6,0,-1]], "loop": false}"#,
            ),
        ];
        let expect = [
            "malformed",
            "at least 2",
            "malformed",
            "coincide",
            "reverses",
            "corner_raduis",
            "at least 3",
            "below the ground",
            "corner radius",
            "within +-1000000 m",
            "waypoint 1 is (2000000, 0, -1)",
        ];
        for ((name, text), want) in cases.iter().zip(expect) {
            let path = dir.join(name);
            std::fs::write(&path, text).unwrap();
            let e = Trajectory::waypoints_from_file("mission_file", &path, 0.5).unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains(name), "{msg} should name {name}");
            assert!(msg.contains(want), "{msg} should contain {want}");
            assert!(
                !msg.contains(&format!("{name}: {}", path.display())),
                "{msg}"
            );
        }
        let e = Trajectory::waypoints_from_file("mission_file", dir.join("missing.json"), 0.5)
            .unwrap_err();
        assert!(e.to_string().contains("missing.json") && e.to_string().contains("cannot read"));
        // A good file loads.
        let good = dir.join("good.json");
        std::fs::write(&good, r#"{"waypoints": [[0,0,-1],[2,0,-1],[2,2,-1]]}"#).unwrap();
        assert!(Trajectory::waypoints_from_file("mission_file", &good, 0.5).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }
}
