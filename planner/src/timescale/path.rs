//! A joint-space path through waypoints, smoothed by circular blends at the corners.
//!
//! The path is the waypoint polyline with each interior corner replaced by a circular arc
//! tangent to both segments (Kunz & Stilman 2012). It is parametrised by arc length `s`
//! (rad in joint space), so `‖q′(s)‖ = 1` everywhere; `q′` is continuous and `q″` is
//! piecewise continuous (zero on lines, `1/r` towards the centre on arcs), which is all
//! the time-scaling needs.
//!
//! **Tolerance.** Every blend stays inside the triangle of its corner and within
//! `tolerance` (Euclidean joint-space distance, rad) of the corner's waypoint, so the
//! smoothed path never leaves the `tolerance`-neighbourhood of the polyline that the
//! roadmap collision-checked. A blend never uses more than half of either adjacent
//! segment, so blends do not overlap. With `tolerance = 0`, or at a reversal (the path
//! doubling back), the corner is kept sharp and the motion stops there.
//!
//! Repeated waypoints (zero-length segments) are dropped, and so are waypoints on a
//! straight line between their neighbours; a single waypoint gives a zero-length path.

use super::TimescaleError;

/// Waypoints closer than this (rad) are merged.
const MERGE_DISTANCE: f64 = 1e-12;
/// Line pieces shorter than this (rad) are left out (rounding remainders between blends).
const MIN_LINE: f64 = 1e-9;
/// Corners turning by less than this (rad) are treated as straight.
const STRAIGHT_ANGLE: f64 = 1e-9;
/// Corners turning by more than `π −` this (rad) are reversals: kept sharp.
const REVERSAL_MARGIN: f64 = 1e-6;

/// One smooth piece of the path.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Piece {
    /// `q(s) = start + (s − s0)·dir`, `‖dir‖ = 1`.
    Line {
        /// Point at the piece's start.
        start: Vec<f64>,
        /// Unit direction.
        dir: Vec<f64>,
    },
    /// `q(θ) = centre + r(x cos θ + y sin θ)`, `θ = (s − s0)/r ∈ [0, angle]`.
    Arc {
        /// Centre of the circle.
        centre: Vec<f64>,
        /// Unit vector from the centre to the arc's start.
        x: Vec<f64>,
        /// Unit tangent at the arc's start (orthogonal to `x`).
        y: Vec<f64>,
        /// Radius (rad).
        r: f64,
    },
}

/// A piece with its place along the path.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Span {
    /// Arc length at the piece's start.
    pub s0: f64,
    /// Length of the piece.
    pub len: f64,
    /// The geometry.
    pub piece: Piece,
}

impl Span {
    /// True for a straight piece (`q″ = 0`).
    pub fn is_line(&self) -> bool {
        matches!(self.piece, Piece::Line { .. })
    }

    /// The arc's radius, `None` on a line.
    pub fn radius(&self) -> Option<f64> {
        match &self.piece {
            Piece::Line { .. } => None,
            Piece::Arc { r, .. } => Some(*r),
        }
    }

    /// `√(x_j² + y_j²)`: the amplitude of joint `j`'s sinusoids on an arc (0 on a line).
    pub fn arc_weight(&self, j: usize) -> f64 {
        match &self.piece {
            Piece::Line { .. } => 0.0,
            Piece::Arc { x, y, .. } => x[j].hypot(y[j]),
        }
    }
}

/// Position, first and second derivative with respect to arc length at one `s`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PathPoint {
    /// `q(s)`.
    pub q: Vec<f64>,
    /// `q′(s)`, unit length.
    pub dq: Vec<f64>,
    /// `q″(s)`.
    pub ddq: Vec<f64>,
}

/// A twice-differentiable (piecewise) joint path built from waypoints; see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPath {
    dof: usize,
    start: Vec<f64>,
    spans: Vec<Span>,
    /// Arc lengths where the path has a sharp corner (motion must stop there).
    stops: Vec<f64>,
    length: f64,
    tolerance: f64,
    /// Per corner point, its index among the waypoints given.
    kept: Vec<usize>,
    /// Per span, the first and last corner point of the segments it runs along.
    along: Vec<(usize, usize)>,
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn scaled(a: &[f64], k: f64) -> Vec<f64> {
    a.iter().map(|x| x * k).collect()
}

fn axpy(p: &[f64], k: f64, d: &[f64]) -> Vec<f64> {
    p.iter().zip(d).map(|(x, y)| x + k * y).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl JointPath {
    /// Builds the blended path through `waypoints` (rad) with corner `tolerance` (rad).
    pub fn new(waypoints: Vec<Vec<f64>>, tolerance: f64) -> Result<Self, TimescaleError> {
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(TimescaleError::InvalidTolerance { tolerance });
        }
        let first = waypoints.first().ok_or(TimescaleError::NoWaypoints)?;
        let dof = first.len();
        for (index, w) in waypoints.iter().enumerate() {
            if w.len() != dof {
                return Err(TimescaleError::WaypointDimension {
                    index,
                    expected: dof,
                    found: w.len(),
                });
            }
            if let Some(joint) = w.iter().position(|x| !x.is_finite()) {
                return Err(TimescaleError::NonFiniteWaypoint { index, joint });
            }
        }
        let (pts, kept) = simplify(&waypoints);
        let mut path = Self {
            dof,
            start: pts[0].clone(),
            spans: Vec::new(),
            stops: Vec::new(),
            length: 0.0,
            tolerance,
            kept,
            along: Vec::new(),
        };
        path.build(&pts);
        Ok(path)
    }

    fn build(&mut self, pts: &[Vec<f64>]) {
        if pts.len() < 2 {
            return;
        }
        // Blend half-length `l` (distance from the corner to the tangent points) per corner.
        let n = pts.len();
        let seg_len: Vec<f64> = (0..n - 1)
            .map(|i| norm(&sub(&pts[i + 1], &pts[i])))
            .collect();
        let dirs: Vec<Vec<f64>> = (0..n - 1)
            .map(|i| scaled(&sub(&pts[i + 1], &pts[i]), 1.0 / seg_len[i]))
            .collect();
        let mut cursor = pts[0].clone();
        let mut s = 0.0;
        for i in 1..n {
            let y1 = &dirs[i - 1];
            // Blend at the corner pts[i] if it is interior.
            let blend = if i + 1 < n {
                let y2 = &dirs[i];
                let alpha = dot(y1, y2).clamp(-1.0, 1.0).acos();
                if alpha >= std::f64::consts::PI - REVERSAL_MARGIN || self.tolerance == 0.0 {
                    None
                } else {
                    let half = alpha / 2.0;
                    let l = (seg_len[i - 1] / 2.0)
                        .min(seg_len[i] / 2.0)
                        .min(self.tolerance * half.sin() / (1.0 - half.cos()));
                    Some((l, alpha, y2.clone()))
                }
            } else {
                None
            };
            let corner = &pts[i];
            let line_end = match &blend {
                Some((l, _, _)) => axpy(corner, -l, y1),
                None => corner.clone(),
            };
            let len = norm(&sub(&line_end, &cursor));
            // Two blends that each take half of a segment leave a rounding-sized line
            // between them; a span that short would stall the scaling's grid (b = 0 on
            // both of its ends), so it is dropped (the gap is below `MIN_LINE`).
            if len > MIN_LINE {
                self.spans.push(Span {
                    s0: s,
                    len,
                    piece: Piece::Line {
                        start: cursor.clone(),
                        dir: y1.clone(),
                    },
                });
                self.along.push((i - 1, i));
                s += len;
            }
            match blend {
                Some((l, alpha, y2)) => {
                    let half = alpha / 2.0;
                    let r = l / half.tan();
                    let bis = sub(&y2, y1);
                    let centre = axpy(corner, r / half.cos() / norm(&bis), &bis);
                    let rad = sub(&line_end, &centre);
                    let x = scaled(&rad, 1.0 / norm(&rad));
                    self.spans.push(Span {
                        s0: s,
                        len: r * alpha,
                        piece: Piece::Arc {
                            centre,
                            x,
                            y: y1.clone(),
                            r,
                        },
                    });
                    self.along.push((i - 1, i + 1));
                    s += r * alpha;
                    cursor = axpy(corner, l, &y2);
                }
                None => {
                    if i + 1 < n {
                        self.stops.push(s);
                    }
                    cursor = corner.clone();
                }
            }
        }
        self.length = s;
    }

    /// The first and last index (into the waypoints given to [`JointPath::new`]) of the
    /// waypoints whose polyline segments the arc-length interval `[s0, s1]` runs along:
    /// there the path stays within the corner tolerance of those segments.
    pub fn waypoints_along(&self, s0: f64, s1: f64) -> (usize, usize) {
        let last = self.kept.last().copied().unwrap_or(0);
        let mut out: Option<(usize, usize)> = None;
        for (span, &(a, b)) in self.spans.iter().zip(&self.along) {
            if span.s0 <= s1 && span.s0 + span.len >= s0 {
                let (ka, kb) = (self.kept[a], self.kept[b.min(self.kept.len() - 1)]);
                out = Some(out.map_or((ka, kb), |(x, y)| (x.min(ka), y.max(kb))));
            }
        }
        out.unwrap_or((0, last))
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Total arc length (rad in joint space); 0 for a single waypoint.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The corner tolerance the path was built with (rad).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Arc lengths of sharp corners, where any time-scaling must come to rest.
    pub fn stops(&self) -> &[f64] {
        &self.stops
    }

    /// Start and end arc length of every smooth piece, in order.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.spans.iter().map(|p| p.s0).collect();
        b.push(self.length);
        b
    }

    /// Position at arc length `s` (clamped to `[0, length]`).
    pub fn position(&self, s: f64) -> Vec<f64> {
        self.eval(s).q
    }

    /// The smooth pieces in order (for export and drawing).
    pub fn spans(&self) -> &[Span] {
        &self.spans
    }

    /// Index of the span containing `s` (the later one at a boundary).
    pub(crate) fn span_index(&self, s: f64) -> usize {
        let i = self.spans.partition_point(|p| p.s0 <= s);
        i.saturating_sub(1)
    }

    /// Evaluates at `s` (clamped), in the span containing it.
    pub(crate) fn eval(&self, s: f64) -> PathPoint {
        if self.spans.is_empty() {
            return PathPoint {
                q: self.start.clone(),
                dq: vec![0.0; self.dof],
                ddq: vec![0.0; self.dof],
            };
        }
        let s = s.clamp(0.0, self.length);
        self.eval_in(self.span_index(s), s)
    }

    /// Evaluates span `i` at `s` (extrapolated if `s` is outside it, for one-sided values).
    pub(crate) fn eval_in(&self, i: usize, s: f64) -> PathPoint {
        let span = &self.spans[i];
        let u = (s - span.s0).clamp(0.0, span.len);
        match &span.piece {
            Piece::Line { start, dir } => PathPoint {
                q: axpy(start, u, dir),
                dq: dir.clone(),
                ddq: vec![0.0; self.dof],
            },
            Piece::Arc { centre, x, y, r } => {
                let (sn, cs) = (u / r).sin_cos();
                let radial: Vec<f64> = x.iter().zip(y).map(|(a, b)| a * cs + b * sn).collect();
                PathPoint {
                    q: axpy(centre, *r, &radial),
                    dq: x.iter().zip(y).map(|(a, b)| -a * sn + b * cs).collect(),
                    ddq: scaled(&radial, -1.0 / r),
                }
            }
        }
    }
}

/// Drops repeated waypoints and waypoints on a straight line between their neighbours.
/// The corner points of the path through `waypoints`, with the index of each in
/// `waypoints`: near-duplicates merged, nearly straight corners dropped.
fn simplify(waypoints: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<usize>) {
    let mut pts: Vec<Vec<f64>> = Vec::with_capacity(waypoints.len());
    let mut idx: Vec<usize> = Vec::with_capacity(waypoints.len());
    for (i, w) in waypoints.iter().enumerate() {
        if pts.last().is_none_or(|p| norm(&sub(w, p)) > MERGE_DISTANCE) {
            pts.push(w.clone());
            idx.push(i);
        }
    }
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(pts.len());
    let mut kept: Vec<usize> = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        if i > 0 && i + 1 < pts.len() {
            let (Some(prev), next) = (out.last(), &pts[i + 1]) else {
                continue;
            };
            let a = sub(p, prev);
            let b = sub(next, p);
            // The chord between the unit directions is the turning angle, accurate when small.
            let chord = norm(&sub(
                &scaled(&a, 1.0 / norm(&a)),
                &scaled(&b, 1.0 / norm(&b)),
            ));
            if chord < STRAIGHT_ANGLE {
                continue;
            }
        }
        out.push(p.clone());
        kept.push(idx[i]);
    }
    // the last corner point stands for the waypoints merged into it
    if let Some(k) = kept.last_mut() {
        *k = waypoints.len() - 1;
    }
    (out, kept)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn dist_to_segment(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
        let ab = sub(b, a);
        let t = (dot(&sub(p, a), &ab) / dot(&ab, &ab)).clamp(0.0, 1.0);
        norm(&sub(p, &axpy(a, t, &ab)))
    }

    #[test]
    fn blend_stays_within_tolerance_and_is_tangent_continuous() {
        let w = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
        let tol = 0.05;
        let path = JointPath::new(w.clone(), tol).unwrap();
        assert_eq!(path.spans().len(), 3);
        assert!(path.stops().is_empty());
        let n = 400;
        let mut max_dev: f64 = 0.0;
        let mut prev = path.eval(0.0);
        for i in 0..=n {
            let s = path.length() * i as f64 / n as f64;
            let p = path.eval(s);
            let d = dist_to_segment(&p.q, &w[0], &w[1]).min(dist_to_segment(&p.q, &w[1], &w[2]));
            max_dev = max_dev.max(d);
            assert!((norm(&p.dq) - 1.0).abs() < 1e-12);
            assert!(norm(&sub(&p.dq, &prev.dq)) < 0.1, "tangent jumps at s={s}");
            prev = p;
        }
        assert!(max_dev <= tol + 1e-12, "deviation {max_dev}");
        // The arc's midpoint is exactly `tol` from the corner.
        let mid = path.spans()[1].s0 + path.spans()[1].len / 2.0;
        assert!((norm(&sub(&path.eval(mid).q, &w[1])) - tol).abs() < 1e-12);
        let end = path.eval(path.length()).q;
        assert!(norm(&sub(&end, &w[2])) < 1e-12);
    }

    #[test]
    fn zero_length_segments_and_collinear_points_are_dropped() {
        let w = vec![
            vec![0.0, 0.0],
            vec![0.0, 0.0],
            vec![0.5, 0.5],
            vec![1.0, 1.0],
            vec![1.0, 1.0],
        ];
        let path = JointPath::new(w, 0.1).unwrap();
        assert_eq!(path.spans().len(), 1);
        assert!((path.length() - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn single_waypoint_and_sharp_corners() {
        let single = JointPath::new(vec![vec![0.3, 0.2, 0.1]], 0.1).unwrap();
        assert_eq!(single.length(), 0.0);
        assert_eq!(single.position(1.0), vec![0.3, 0.2, 0.1]);
        let sharp = JointPath::new(vec![vec![0.0], vec![1.0], vec![0.0]], 0.1).unwrap();
        assert_eq!(sharp.stops(), &[1.0]);
        let no_blend =
            JointPath::new(vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]], 0.0).unwrap();
        assert_eq!(no_blend.stops(), &[1.0]);
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            JointPath::new(vec![], 0.1),
            Err(TimescaleError::NoWaypoints)
        );
        assert!(matches!(
            JointPath::new(vec![vec![0.0], vec![0.0, 1.0]], 0.1),
            Err(TimescaleError::WaypointDimension { index: 1, .. })
        ));
        assert!(matches!(
            JointPath::new(vec![vec![f64::NAN]], 0.1),
            Err(TimescaleError::NonFiniteWaypoint { index: 0, joint: 0 })
        ));
        assert!(matches!(
            JointPath::new(vec![vec![0.0]], -1.0),
            Err(TimescaleError::InvalidTolerance { .. })
        ));
    }
}
