//! A clash-aware lower bound for fixed arm sequences (a leaf of the branch and bound).
//!
//! Whatever the timing of given sequences, each action occupies its station for its
//! duration, consecutive actions of an arm are at least the closed travel time apart
//! ([`super::Instance::metric_closure`]), tasks wait for their predecessors, a single-task
//! `max_gap` caps the time between its two tasks, and two actions of the two arms at
//! stations whose dwells clash cannot overlap. Everything else (travel clashes, where an
//! arm waits) is relaxed. The least makespan of that relaxation is found by branching on
//! the clashing overlaps (either action first), with earliest starts from a longest-path
//! pass over the time lags; a positive cycle means no timing exists. The search stops at
//! `cap` nodes, the bound then being the least value of its open nodes.

use super::clash::Occupancy;
use super::instance::{HOME, Instance, StationId};
use super::schedule::Sequences;

const EPS: f64 = 1e-9;

struct Act {
    arm: usize,
    station: StationId,
    dur: f64,
}

struct Leaf {
    acts: Vec<Act>,
    /// `start[v] >= start[u] + lag`.
    edges: Vec<(usize, usize, f64)>,
    /// Earliest start per action (from home).
    release: Vec<f64>,
    /// Per action: closed travel home after it when it is its arm's last, else `None`.
    home: Vec<Option<f64>>,
    /// Pairs of actions (arm 0, arm 1) whose dwells clash.
    clashing: Vec<(usize, usize)>,
    nodes: usize,
    cap: usize,
}

impl Leaf {
    /// Earliest starts under `extra` lags, or `None` on a positive cycle.
    fn starts(&self, extra: &[(usize, usize, f64)]) -> Option<Vec<f64>> {
        let mut es = self.release.clone();
        for _round in 0..=self.acts.len() {
            let mut changed = false;
            for &(u, v, lag) in self.edges.iter().chain(extra) {
                if es[u] + lag > es[v] + EPS {
                    es[v] = es[u] + lag;
                    changed = true;
                }
            }
            if !changed {
                return Some(es);
            }
        }
        None
    }

    fn makespan(&self, es: &[f64]) -> f64 {
        self.home
            .iter()
            .enumerate()
            .filter_map(|(i, h)| h.map(|h| es[i] + self.acts[i].dur + h))
            .fold(0.0, f64::max)
    }

    fn search(&mut self, extra: &mut Vec<(usize, usize, f64)>, ub: f64) -> f64 {
        self.nodes += 1;
        let Some(es) = self.starts(extra) else {
            return f64::INFINITY;
        };
        let value = self.makespan(&es);
        if value >= ub - EPS || self.nodes >= self.cap {
            return value;
        }
        let overlap = self.clashing.iter().find(|&&(i, j)| {
            es[i] < es[j] + self.acts[j].dur - EPS && es[j] < es[i] + self.acts[i].dur - EPS
        });
        let Some(&(i, j)) = overlap else {
            return value;
        };
        let mut best = f64::INFINITY;
        for (a, b) in [(i, j), (j, i)] {
            extra.push((a, b, self.acts[a].dur));
            best = best.min(self.search(extra, ub.min(best)));
            extra.pop();
        }
        best.max(value)
    }
}

/// A lower bound on the makespan of every timing of `seqs` (see the module doc); `relax` is
/// `inst` with closed travel times. Values at or above `ub` are not refined further.
pub(super) fn leaf_bound(
    inst: &Instance,
    relax: &Instance,
    seqs: &Sequences,
    ub: f64,
    cap: usize,
) -> f64 {
    let n = inst.tasks.len();
    let mut acts = Vec::new();
    let mut edges = Vec::new();
    let mut release = Vec::new();
    let mut home = Vec::new();
    // [task] -> (first action, last action)
    let mut span = vec![(usize::MAX, usize::MAX); n];
    for (a, seq) in seqs.arms.iter().enumerate() {
        let arm = &relax.arms[a];
        let mut at = HOME;
        let mut prev: Option<usize> = None;
        for v in seq {
            for (k, &s) in v.stations.iter().enumerate() {
                let i = acts.len();
                acts.push(Act {
                    arm: a,
                    station: s,
                    dur: inst.duration(v.task, k),
                });
                release.push(if prev.is_none() {
                    arm.travel(HOME, s)
                } else {
                    0.0
                });
                home.push(None);
                if let Some(p) = prev {
                    edges.push((p, i, acts[p].dur + arm.travel(at, s)));
                }
                if k == 0 {
                    span[v.task].0 = i;
                }
                span[v.task].1 = i;
                prev = Some(i);
                at = s;
            }
        }
        if let Some(p) = prev {
            home[p] = Some(arm.travel(at, HOME));
        }
    }
    for t in 0..n {
        let (first, _) = span[t];
        if first == usize::MAX {
            continue;
        }
        for &p in inst.preds(t) {
            let (_, last) = span[p];
            if last != usize::MAX {
                edges.push((last, first, acts[last].dur));
            }
        }
    }
    for p in &inst.precedences {
        if let (Some(g), [f], [t]) = (p.max_gap, p.first.as_slice(), p.then.as_slice()) {
            let (last, first) = (span[*f].1, span[*t].0);
            if last != usize::MAX && first != usize::MAX {
                // start(t) <= end(f) + g
                edges.push((first, last, -(g + acts[last].dur)));
            }
        }
    }
    let mut clashing = Vec::new();
    if inst.arms.len() == 2 {
        for (i, x) in acts.iter().enumerate().filter(|(_, x)| x.arm == 0) {
            for (j, y) in acts.iter().enumerate().filter(|(_, y)| y.arm == 1) {
                if x.dur > 0.0
                    && y.dur > 0.0
                    && inst.clashes(0, Occupancy::Dwell(x.station), Occupancy::Dwell(y.station))
                {
                    clashing.push((i, j));
                }
            }
        }
    }
    let mut leaf = Leaf {
        acts,
        edges,
        release,
        home,
        clashing,
        nodes: 0,
        cap,
    };
    leaf.search(&mut Vec::new(), ub)
}
