//! At-rest clash predicates for a problem grounded on a workcell ([`VertexClash::with_rest`]).
//!
//! A dwelling arm does not move, so it needs no padding; the travelling arm's path is
//! covered by *path* padding: each vertex of the path grown by half of the path's own
//! edges at it (at most two), not by half of every roadmap edge at it as in the vertex
//! table. Sound by the table's argument (see `duet_robots::roadmap`): every configuration
//! on the path, corner blends included (they stay inside the corner's triangle of half
//! edges), is within half a path edge of one of the path's vertices. The table's padded
//! row (`duet_robots::roadmap::rest_clashes`) serves as a quick "clear" filter first.
//!
//! [`VertexClash::with_rest`]: super::clash::VertexClash::with_rest

use duet_robots::collision::PosedArm;
use duet_robots::roadmap::rest_clashes;
use duet_robots::{Roadmaps, Workcell};

use super::instance::StationId;

/// Path vertices of one travel, each with its per-body path padding.
type PaddedPath = Vec<(usize, Vec<f64>)>;

/// Precomputed poses, padded rows and path paddings of both arms.
pub(super) struct RestOracle {
    n: [usize; 2],
    /// Per arm, per travel `f * n + t`.
    paths: [Vec<PaddedPath>; 2],
    /// Per arm, per station: the other arm's vertices its resting shape clashes with
    /// when they carry their full vertex padding.
    rows: [Vec<Vec<bool>>; 2],
    /// Per arm, every roadmap vertex posed.
    posed: [Vec<PosedArm>; 2],
    /// Per arm, per station: the posed resting arm.
    resting: [Vec<PosedArm>; 2],
}

impl RestOracle {
    /// Builds the oracle; `path(arm, from, to)` is the roadmap path of a travel.
    pub(super) fn new(
        cell: &Workcell,
        roadmaps: &Roadmaps,
        station_vertex: &[Vec<usize>],
        path: &dyn Fn(usize, StationId, StationId) -> Vec<usize>,
    ) -> RestOracle {
        let rm = |a: usize| &roadmaps.roadmaps[a];
        let n = [station_vertex[0].len(), station_vertex[1].len()];
        let padded = |a: usize| -> Vec<PaddedPath> {
            let arm = &cell.arms()[a];
            let bodies = arm.dof() + 1;
            let mut out = Vec::with_capacity(n[a] * n[a]);
            for f in 0..n[a] {
                for t in 0..n[a] {
                    if f == t {
                        out.push(Vec::new());
                        continue;
                    }
                    let p = path(a, f, t);
                    let half = |i: usize, j: usize| -> Vec<f64> {
                        let (qi, qj) = (&rm(a).vertices[p[i]], &rm(a).vertices[p[j]]);
                        qj.iter().zip(qi).map(|(x, y)| (x - y) / 2.0).collect()
                    };
                    let mut vs = Vec::with_capacity(p.len());
                    for i in 0..p.len() {
                        let mut pads = vec![0.0; bodies];
                        let near = [i.checked_sub(1), (i + 1 < p.len()).then_some(i + 1)];
                        for j in near.into_iter().flatten() {
                            let h = half(i, j);
                            for (b, pad) in pads.iter_mut().enumerate() {
                                *pad = f64::max(*pad, arm.body_displacement_bound(b, &h));
                            }
                        }
                        vs.push((p[i], pads));
                    }
                    out.push(vs);
                }
            }
            out
        };
        let posed = |a: usize| -> Vec<PosedArm> {
            rm(a)
                .vertices
                .iter()
                .map(|q| cell.arms()[a].posed(q))
                .collect()
        };
        let rows = |a: usize| -> Vec<Vec<bool>> {
            station_vertex[a]
                .iter()
                .map(|&v| rest_clashes(cell, a, &rm(a).vertices[v], 1 - a, rm(1 - a)))
                .collect()
        };
        let posed_all = [posed(0), posed(1)];
        let resting = [0, 1].map(|a: usize| {
            station_vertex[a]
                .iter()
                .map(|&v| posed_all[a][v].clone())
                .collect()
        });
        RestOracle {
            n,
            paths: [padded(0), padded(1)],
            rows: [rows(0), rows(1)],
            posed: posed_all,
            resting,
        }
    }

    /// Whether arm `rest` resting at its station `s` and the other arm travelling `f → t`
    /// may touch.
    pub(super) fn rest_vs_travel(
        &self,
        rest: usize,
        s: StationId,
        f: StationId,
        t: StationId,
    ) -> bool {
        let moving = 1 - rest;
        let n = self.n[moving];
        let (Some(row), Some(path), Some(at)) = (
            self.rows[rest].get(s),
            self.paths[moving].get(f * n + t),
            self.resting[rest].get(s),
        ) else {
            return true;
        };
        path.iter().any(|(v, pads)| {
            row.get(*v).copied().unwrap_or(true)
                && at.clashes_with(&[], &self.posed[moving][*v], pads)
        })
    }
}
