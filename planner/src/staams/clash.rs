//! Arm-versus-arm clash oracles.
//!
//! At any instant each arm *occupies* either a station (dwelling there: working or waiting)
//! or the roadmap path between two stations (travelling). A [`ClashOracle`] says whether an
//! occupancy of arm 0 and one of arm 1 may not overlap in time. [`VertexClash`] is the
//! conservative rule used with roadmaps: two occupancies clash when any roadmap vertex of one
//! clashes with any vertex of the other in a vertex-level collision table. [`PlanarClash`] is
//! the synthetic 2-D geometry of the random-instance generator.

use super::instance::StationId;

/// What an arm occupies during an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Occupancy {
    /// Dwelling (working or waiting) at a station.
    Dwell(StationId),
    /// Travelling along the path from the first station to the second.
    Travel(StationId, StationId),
}

/// One timed part of a split travel: a run of its path's vertices and the share of the
/// travel's duration within which the arm is on them. Over a travel `[d, e]` the part is
/// occupied within `[d + from·(e − d), d + to·(e − d)]` only: the trajectory is one
/// time-scaling slowed uniformly to its slot, so the shares hold for any slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartTiming {
    /// Share of the duration at which the part may first be occupied, in `[0, 1]`.
    pub from: f64,
    /// Share of the duration after which it is left for good, in `[from, 1]`.
    pub to: f64,
}

/// Whether simultaneous occupancies of the two arms collide.
///
/// Answers are pure functions of the arguments: an [`super::Instance`] memoises
/// [`ClashOracle::clash`].
pub trait ClashOracle: Send + Sync {
    /// True when arm 0 occupying `arm0` and arm 1 occupying `arm1` at the same time collide.
    fn clash(&self, arm0: Occupancy, arm1: Occupancy) -> bool;

    /// The timed parts of arm `arm`'s travel `from -> to`, in path order; empty (the
    /// default): one part, the whole path for the whole travel.
    fn travel_parts(&self, _arm: usize, _from: StationId, _to: StationId) -> &[PartTiming] {
        &[]
    }

    /// Whether part `k0` of arm 0's occupancy and part `k1` of arm 1's clash (a dwell and
    /// an unsplit travel have the one part 0). Never true where [`ClashOracle::clash`] of
    /// the whole occupancies is false, and equal to it when both occupancies are one part
    /// (callers that know the whole answer skip the query then).
    fn clash_part(&self, arm0: Occupancy, _k0: usize, arm1: Occupancy, _k1: usize) -> bool {
        self.clash(arm0, arm1)
    }

    /// True when no two occupancies ever clash (the default: false). Searches use rules
    /// that hold only without clashes where this is true (the branch and bound's
    /// dominance of one partial plan by an earlier one).
    fn never(&self) -> bool {
        false
    }
}

/// Arms that never collide (also the oracle of single-arm instances).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoClash;

impl ClashOracle for NoClash {
    fn clash(&self, _: Occupancy, _: Occupancy) -> bool {
        false
    }

    fn never(&self) -> bool {
        true
    }
}

/// A fixed-width bit set over roadmap vertices.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Bits(Vec<u64>);

impl Bits {
    fn new(n: usize) -> Self {
        Bits(vec![0; n.div_ceil(64)])
    }
    fn set(&mut self, i: usize) {
        self.0[i / 64] |= 1 << (i % 64);
    }
    fn or(&mut self, other: &Bits) {
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a |= b;
        }
    }
    fn meets(&self, other: &Bits) -> bool {
        self.0.iter().zip(&other.0).any(|(a, b)| a & b != 0)
    }
}

/// Conservative clash rule from a vertex-level collision table between the arms' roadmaps.
///
/// Each station is a roadmap vertex; each travel is the vertex list of its roadmap path
/// (inclusive of both ends). Arm 0's occupancies are stored as the set of arm-1 vertices
/// they clash with, arm 1's as their own vertex sets, so a query is a few word ANDs.
///
/// With [`VertexClash::with_rest`], a dwelling arm counts unpadded (it does not move):
/// dwell-versus-travel uses the resting arm's exact shape against the travelling arm's
/// padded vertices, dwell-versus-dwell the exact shapes of both.
#[derive(Debug, Clone)]
pub struct VertexClash {
    n0: usize,
    n1: usize,
    /// arm 0: per dwell station, arm-1 vertices it clashes with.
    dwell0: Vec<Bits>,
    /// arm 0: per travel `from * n0 + to`, arm-1 vertices it clashes with.
    travel0: Vec<Bits>,
    /// arm 1: per dwell station, its vertex.
    dwell1: Vec<Bits>,
    /// arm 1: per travel, its vertices.
    travel1: Vec<Bits>,
    /// At-rest refinement, when known.
    rest: Option<Rest>,
    /// Split travels ([`VertexClash::split_travel`]), per arm and travel.
    parts: [Vec<TravelSplit>; 2],
    /// Per arm-0 vertex, the arm-1 vertices it clashes with (for splits).
    rows: Vec<Bits>,
    /// Arm 1's vertex count.
    vertices1: usize,
}

/// The parts of one travel: their timings and, per part, the bits a whole travel has
/// (arm 0: the arm-1 vertices it clashes with; arm 1: its own vertices).
#[derive(Debug, Clone, Default)]
struct TravelSplit {
    timing: Vec<PartTiming>,
    bits: Vec<Bits>,
}

/// The at-rest tables of [`VertexClash::with_rest`].
#[derive(Debug, Clone)]
struct Rest {
    /// `dwell_travel[s0 * n1² + f * n1 + t]`: arm 0 resting at `s0`, arm 1 on `f → t`.
    dwell_travel: Vec<bool>,
    /// `travel_dwell[(f * n0 + t) * n1 + s1]`: arm 0 on `f → t`, arm 1 resting at `s1`.
    travel_dwell: Vec<bool>,
    /// `both[s0 * n1 + s1]`: both arms resting at these stations collide.
    both: Vec<bool>,
}

/// Inputs of [`VertexClash::with_rest`]: sound clash predicates for a resting arm (exactly
/// at its station's configuration) against the other arm's dwell or travel.
pub struct RestClash<'a> {
    /// `dwell_travel(s0, f, t)`: arm 0 resting at its station `s0`, arm 1 travelling `f → t`.
    pub dwell_travel: &'a dyn Fn(StationId, StationId, StationId) -> bool,
    /// `travel_dwell(f, t, s1)`: arm 0 travelling `f → t`, arm 1 resting at its station `s1`.
    pub travel_dwell: &'a dyn Fn(StationId, StationId, StationId) -> bool,
    /// `both(s0, s1)`: both arms resting at these stations collide.
    pub both: &'a dyn Fn(StationId, StationId) -> bool,
}

/// Per arm-0 vertex, the arm-1 vertices it clashes with.
fn clash_rows(vertices: [usize; 2], clashing: &impl Fn(usize, usize) -> bool) -> Vec<Bits> {
    (0..vertices[0])
        .map(|v0| {
            let mut b = Bits::new(vertices[1]);
            for v1 in 0..vertices[1] {
                if clashing(v0, v1) {
                    b.set(v1);
                }
            }
            b
        })
        .collect()
}

/// The arm-1 vertices any of the arm-0 vertices `vs` clashes with.
fn row_union(rows: &[Bits], n1: usize, vs: &[usize]) -> Bits {
    let mut b = Bits::new(n1);
    for &v in vs {
        if let Some(r) = rows.get(v) {
            b.or(r);
        }
    }
    b
}

/// The arm-1 vertices `vs` as a set.
fn own(n1: usize, vs: &[usize]) -> Bits {
    let mut b = Bits::new(n1);
    for &v in vs {
        if v < n1 {
            b.set(v);
        }
    }
    b
}

impl VertexClash {
    /// Builds the oracle.
    ///
    /// - `vertices[a]`: number of roadmap vertices of arm `a`;
    /// - `station_vertex[a][s]`: the roadmap vertex of station `s` of arm `a`;
    /// - `path(a, from, to)`: the vertices of arm `a`'s roadmap path between two stations;
    /// - `clashing(v0, v1)`: the vertex-level collision table (arm-0 vertex, arm-1 vertex).
    pub fn new(
        vertices: [usize; 2],
        station_vertex: [&[usize]; 2],
        path: impl Fn(usize, StationId, StationId) -> Vec<usize>,
        clashing: impl Fn(usize, usize) -> bool,
    ) -> Self {
        let rows = clash_rows(vertices, &clashing);
        let (n0, n1) = (station_vertex[0].len(), station_vertex[1].len());
        let row_union = |vs: &[usize]| row_union(&rows, vertices[1], vs);
        let own = |vs: &[usize]| own(vertices[1], vs);
        let dwell0 = station_vertex[0].iter().map(|&v| row_union(&[v])).collect();
        let dwell1 = station_vertex[1].iter().map(|&v| own(&[v])).collect();
        let mut travel0 = Vec::with_capacity(n0 * n0);
        for f in 0..n0 {
            for t in 0..n0 {
                travel0.push(row_union(&path(0, f, t)));
            }
        }
        let mut travel1 = Vec::with_capacity(n1 * n1);
        for f in 0..n1 {
            for t in 0..n1 {
                travel1.push(own(&path(1, f, t)));
            }
        }
        VertexClash {
            n0,
            n1,
            dwell0,
            travel0,
            dwell1,
            travel1,
            rest: None,
            parts: [Vec::new(), Vec::new()],
            rows,
            vertices1: vertices[1],
        }
    }

    /// Splits arm `a`'s travel `from -> to` into timed parts: per part its timing and the
    /// roadmap vertices it runs along (together they must cover the travel's path and
    /// duration). A split with fewer than two parts leaves the travel whole.
    pub fn split_travel(
        &mut self,
        a: usize,
        from: StationId,
        to: StationId,
        parts: &[(PartTiming, Vec<usize>)],
    ) {
        let n = if a == 0 { self.n0 } else { self.n1 };
        if a > 1 || from >= n || to >= n || parts.len() < 2 {
            return;
        }
        if self.parts[a].len() != n * n {
            self.parts[a] = vec![TravelSplit::default(); n * n];
        }
        let n1 = self.vertices1;
        let split = TravelSplit {
            timing: parts.iter().map(|p| p.0).collect(),
            bits: parts
                .iter()
                .map(|(_, vs)| {
                    if a == 0 {
                        row_union(&self.rows, n1, vs)
                    } else {
                        own(n1, vs)
                    }
                })
                .collect(),
        };
        self.parts[a][from * n + to] = split;
    }

    /// The bits of part `k` of a split travel of arm `a`.
    fn part_bits(&self, a: usize, o: Occupancy, k: usize) -> Option<&Bits> {
        let Occupancy::Travel(f, t) = o else {
            return None;
        };
        let n = if a == 0 { self.n0 } else { self.n1 };
        self.parts[a]
            .get(f * n + t)
            .filter(|_| f < n && t < n)
            .and_then(|s| s.bits.get(k))
    }

    /// [`VertexClash::new`] refined by at-rest predicates (evaluated for every station
    /// and travel pair); `rest` must be sound.
    pub fn with_rest(
        vertices: [usize; 2],
        station_vertex: [&[usize]; 2],
        path: impl Fn(usize, StationId, StationId) -> Vec<usize>,
        clashing: impl Fn(usize, usize) -> bool,
        rest: RestClash<'_>,
    ) -> Self {
        let mut me = VertexClash::new(vertices, station_vertex, path, clashing);
        let (n0, n1) = (me.n0, me.n1);
        let dwell_travel = (0..n0 * n1 * n1)
            .map(|i| {
                let (s0, f, t) = (i / (n1 * n1), (i / n1) % n1, i % n1);
                f != t && (rest.dwell_travel)(s0, f, t)
            })
            .collect();
        let travel_dwell = (0..n0 * n0 * n1)
            .map(|i| {
                let (f, t, s1) = (i / (n0 * n1), (i / n1) % n0, i % n1);
                f != t && (rest.travel_dwell)(f, t, s1)
            })
            .collect();
        let both = (0..n0 * n1).map(|i| (rest.both)(i / n1, i % n1)).collect();
        me.rest = Some(Rest {
            dwell_travel,
            travel_dwell,
            both,
        });
        me
    }
}

impl ClashOracle for VertexClash {
    fn clash(&self, arm0: Occupancy, arm1: Occupancy) -> bool {
        if let Some(r) = &self.rest {
            let (n0, n1) = (self.n0, self.n1);
            let known = match (arm0, arm1) {
                (Occupancy::Dwell(s0), Occupancy::Dwell(s1)) if s0 < n0 && s1 < n1 => {
                    Some(r.both[s0 * n1 + s1])
                }
                (Occupancy::Dwell(s0), Occupancy::Travel(f, t))
                    if s0 < n0 && f < n1 && t < n1 && f != t =>
                {
                    Some(r.dwell_travel[s0 * n1 * n1 + f * n1 + t])
                }
                (Occupancy::Travel(f, t), Occupancy::Dwell(s1))
                    if f < n0 && t < n0 && s1 < n1 && f != t =>
                {
                    Some(r.travel_dwell[(f * n0 + t) * n1 + s1])
                }
                _ => None,
            };
            if let Some(k) = known {
                return k;
            }
        }
        let a = match arm0 {
            Occupancy::Dwell(s) => self.dwell0.get(s),
            Occupancy::Travel(f, t) => self.travel0.get(f * self.n0 + t),
        };
        let b = match arm1 {
            Occupancy::Dwell(s) => self.dwell1.get(s),
            Occupancy::Travel(f, t) => self.travel1.get(f * self.n1 + t),
        };
        match (a, b) {
            (Some(a), Some(b)) => a.meets(b),
            // Unknown stations: be conservative.
            _ => true,
        }
    }

    fn travel_parts(&self, arm: usize, from: StationId, to: StationId) -> &[PartTiming] {
        let n = if arm == 0 { self.n0 } else { self.n1 };
        if arm > 1 || from >= n || to >= n {
            return &[];
        }
        self.parts[arm]
            .get(from * n + to)
            .map_or(&[], |s| s.timing.as_slice())
    }

    fn clash_part(&self, arm0: Occupancy, k0: usize, arm1: Occupancy, k1: usize) -> bool {
        let (p0, p1) = (self.part_bits(0, arm0, k0), self.part_bits(1, arm1, k1));
        if p0.is_none() && p1.is_none() {
            return self.clash(arm0, arm1);
        }
        // Both answers are sound (the whole one may use the at-rest refinement), so both
        // must say clash.
        if !self.clash(arm0, arm1) {
            return false;
        }
        let a = p0.or(match arm0 {
            Occupancy::Dwell(s) => self.dwell0.get(s),
            Occupancy::Travel(f, t) => self.travel0.get(f * self.n0 + t),
        });
        let b = p1.or(match arm1 {
            Occupancy::Dwell(s) => self.dwell1.get(s),
            Occupancy::Travel(f, t) => self.travel1.get(f * self.n1 + t),
        });
        match (a, b) {
            (Some(a), Some(b)) => a.meets(b),
            _ => true,
        }
    }
}

/// Synthetic 2-D clash geometry: arm `a` is the segment from its base to its tool point.
/// A dwell occupies that segment; a travel from `p` to `q` occupies the triangle it sweeps
/// (approximated by its three sides). Two occupancies clash when they come closer than
/// `threshold` (an unknown station always clashes).
#[derive(Debug, Clone)]
pub struct PlanarClash {
    /// Base position per arm.
    pub bases: [[f64; 2]; 2],
    /// Station positions per arm (index = station id).
    pub points: [Vec<[f64; 2]>; 2],
    /// Minimum clearance.
    pub threshold: f64,
}

type Seg = ([f64; 2], [f64; 2]);

fn shape(base: [f64; 2], points: &[[f64; 2]], o: Occupancy) -> ([Seg; 3], usize) {
    let p = |s: usize| points.get(s).copied().unwrap_or([f64::NAN, f64::NAN]);
    match o {
        Occupancy::Dwell(s) => ([(base, p(s)); 3], 1),
        Occupancy::Travel(f, t) => ([(base, p(f)), (base, p(t)), (p(f), p(t))], 3),
    }
}

/// Distance between two 2-D segments (points are degenerate segments).
pub fn segment_distance(a: ([f64; 2], [f64; 2]), b: ([f64; 2], [f64; 2])) -> f64 {
    segment_distance2(a, b).sqrt()
}

/// The squared [`segment_distance`] (what the clash test compares, without the roots).
fn segment_distance2(a: ([f64; 2], [f64; 2]), b: ([f64; 2], [f64; 2])) -> f64 {
    fn point_seg2(p: [f64; 2], s: ([f64; 2], [f64; 2])) -> f64 {
        let d = [s.1[0] - s.0[0], s.1[1] - s.0[1]];
        let len2 = d[0] * d[0] + d[1] * d[1];
        let u = if len2 <= 0.0 {
            0.0
        } else {
            (((p[0] - s.0[0]) * d[0] + (p[1] - s.0[1]) * d[1]) / len2).clamp(0.0, 1.0)
        };
        let q = [s.0[0] + u * d[0], s.0[1] + u * d[1]];
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)
    }
    fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    }
    let (p1, p2, q1, q2) = (a.0, a.1, b.0, b.1);
    let d1 = cross(q1, q2, p1);
    let d2 = cross(q1, q2, p2);
    let d3 = cross(p1, p2, q1);
    let d4 = cross(p1, p2, q2);
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_seg2(p1, b)
        .min(point_seg2(p2, b))
        .min(point_seg2(q1, a))
        .min(point_seg2(q2, a))
}

/// The bounding box `[x_min, x_max, y_min, y_max]` of segments.
fn bbox(segs: &[Seg]) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for &(p, q) in segs {
        for v in [p, q] {
            b = [
                b[0].min(v[0]),
                b[1].max(v[0]),
                b[2].min(v[1]),
                b[3].max(v[1]),
            ];
        }
    }
    b
}

/// How far apart two boxes are along the farther axis (negative when they overlap): a
/// lower bound on the distance between anything inside them.
fn box_gap(a: [f64; 4], b: [f64; 4]) -> f64 {
    (a[0] - b[1])
        .max(b[0] - a[1])
        .max(a[2] - b[3])
        .max(b[2] - a[3])
}

impl ClashOracle for PlanarClash {
    fn clash(&self, arm0: Occupancy, arm1: Occupancy) -> bool {
        let (a, na) = shape(self.bases[0], &self.points[0], arm0);
        let (b, nb) = shape(self.bases[1], &self.points[1], arm1);
        let (a, b) = (&a[..na], &b[..nb]);
        let known = |s: &[Seg]| {
            s.iter()
                .all(|(p, q)| p.iter().chain(q.iter()).all(|v| v.is_finite()))
        };
        // An unknown station counts as a clash (its NaN point would vanish in the
        // distance's `min`s).
        if !(known(a) && known(b)) {
            return true;
        }
        // Boxes farther apart than the clearance: the segments in them are too (a cheap
        // exact filter, first for the whole shapes, then per pair).
        if box_gap(bbox(a), bbox(b)) >= self.threshold {
            return false;
        }
        let limit2 = self.threshold * self.threshold;
        for x in a {
            let bx = bbox(std::slice::from_ref(x));
            for y in b {
                if box_gap(bx, bbox(std::slice::from_ref(y))) >= self.threshold {
                    continue;
                }
                let d2 = segment_distance2(*x, *y);
                if d2.is_nan() || d2 < limit2 {
                    return true;
                }
            }
        }
        false
    }
}
