//! The branch and bound's set-up: a [`Search`] at its root, and the station chains each
//! task can take.

use std::cell::RefCell;
use std::sync::Arc;

use super::super::bounds::Bounds;
use super::super::decode::Evaluation;
use super::super::instance::{ArmId, HOME, Instance, TaskId};
use super::super::leafbound::LegTables;
use super::super::schedule::{Sequences, Stations};
use super::visited::Memo;
use super::{Budget, Search};

impl<'a> Search<'a> {
    /// The search at its root: both arms at home, nothing done; `closed` is `inst`'s
    /// [`Instance::metric_closure`].
    pub(super) fn new(
        inst: &'a Instance,
        closed: &'a Instance,
        bounds: &'a Bounds,
        incumbent: Option<Evaluation>,
        budget: Budget,
        progress: &'a mut dyn FnMut(f64, f64),
    ) -> Self {
        let n = inst.tasks.len();
        let na = inst.arms.len();
        let ub = incumbent
            .as_ref()
            .map_or(f64::INFINITY, Evaluation::feasible_makespan);
        let pmin = bounds
            .proc_time
            .iter()
            .map(|r| r.iter().copied().fold(f64::INFINITY, f64::min))
            .collect();
        let mut gaps_into = vec![Vec::new(); n];
        for p in &inst.precedences {
            if let (Some(g), [f], [t]) = (p.max_gap, p.first.as_slice(), p.then.as_slice())
                && f != t
            {
                gaps_into[*t].push((*f, g));
            }
        }
        let all_chains = (0..n)
            .map(|t| (0..na).map(|a| station_chains(inst, t, a)).collect())
            .collect();
        let go = (0..na)
            .map(|a| {
                let arm = &closed.arms[a];
                (0..arm.stations.len())
                    .flat_map(|st| {
                        (0..n).map(move |t| {
                            bounds.from_first[t][a].iter().fold(
                                (f64::INFINITY, f64::INFINITY),
                                |(g, c), &(s0, pf)| {
                                    let d = arm.travel(st, s0);
                                    (g.min(d), c.min(d + pf))
                                },
                            )
                        })
                    })
                    .collect()
            })
            .collect();
        Search {
            inst,
            relax: closed,
            all_chains,
            go,
            b: bounds,
            pmin,
            station: vec![HOME; na],
            time: vec![0.0; na],
            end: vec![0.0; n],
            done: vec![false; n],
            used: vec![false; inst.locations.len()],
            seqs: Sequences::empty(na),
            best: incumbent,
            found: ub,
            ub,
            unresolved: f64::INFINITY,
            open_leaves: Vec::new(),
            open: f64::INFINITY,
            deadline: budget.deadline,
            node_limit: budget.nodes,
            timed_out: false,
            nodes: 0,
            prefix_cuts: 0,
            above: super::Above::default(),
            fronts: vec![None; inst.tasks.len() + 1],
            progress,
            seen: Arc::new(Memo::new()),
            gaps_into,
            cando: (0..n)
                .map(|t| (0..na).map(|a| inst.can_do(t, a)).collect())
                .collect(),
            legs: LegTables::new(inst),
            pio: if bounds.node_pi.len() == 2 * n {
                (0..n * n)
                    .map(|i| {
                        let (u, t) = (i / n, i % n);
                        bounds.io[u][t] + bounds.node_pi[2 * u + 1] + bounds.node_pi[2 * t]
                    })
                    .collect()
            } else {
                Vec::new()
            },
            scratch: RefCell::default(),
            proofs: RefCell::default(),
            shared_ub: None,
            split: None,
            // one working arm: the other stays home, so a clash is static and the relaxed
            // timings are the real ones
            dominance: inst.clash_oracle().never()
                || (0..na)
                    .filter(|&a| (0..n).any(|t| inst.can_do(t, a)))
                    .count()
                    <= 1,
            path: Vec::new(),
            jobs: Vec::new(),
            into: (0..na)
                .map(|a| {
                    (0..n)
                        .map(|t| {
                            let mut v: Vec<(f64, TaskId)> = (0..n)
                                .filter(|&u| bounds.edge[a][u][t].is_finite())
                                .map(|u| (bounds.edge[a][u][t], u))
                                .collect();
                            v.sort_by(|x, y| x.0.total_cmp(&y.0));
                            v
                        })
                        .collect()
                })
                .collect(),
        }
    }
}

/// Every station chain of task `t` on arm `a` (one station per action, in the order of the
/// actions' station lists) that uses no storage location twice, with the storage
/// locations it uses.
fn station_chains(inst: &Instance, t: TaskId, a: ArmId) -> Vec<(Stations, Stations)> {
    let mut out: Vec<(Stations, Stations)> = vec![(Stations::new(), Stations::new())];
    for k in 0..inst.tasks[t].actions.len() {
        let mut next = Vec::new();
        for (c, slots) in &out {
            for &s in inst.stations(t, a, k) {
                let slot = inst
                    .location_of(a, s)
                    .filter(|&l| inst.locations[l].storage.is_some());
                if let Some(l) = slot
                    && slots.contains(&l)
                {
                    continue;
                }
                let (mut c2, mut s2) = (c.clone(), slots.clone());
                c2.push(s);
                s2.extend(slot);
                next.push((c2, s2));
            }
        }
        out = next;
    }
    out
}
