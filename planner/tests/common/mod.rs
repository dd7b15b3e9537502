//! Helpers shared by the STAAMS test files: a brute-force upper bound and solver options.

#![allow(dead_code, clippy::unwrap_used)]

use std::time::Duration;

use duet_planner::staams::{Instance, Sequences, SolveOptions, Visit, evaluate, validate};

/// Every allocation, order and station choice, timed by the decoder: the least makespan.
/// That is the optimum where the decoder's timing of each decision is optimal (no clashes);
/// with clashes it is an upper bound on the optimum, which every lower bound must respect.
pub fn brute_force(inst: &Instance) -> Option<f64> {
    fn chains(inst: &Instance, t: usize, a: usize) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new()];
        for k in 0..inst.tasks[t].actions.len() {
            let mut next = Vec::new();
            for c in &out {
                for &s in inst.stations(t, a, k) {
                    let mut c2: Vec<usize> = c.clone();
                    c2.push(s);
                    next.push(c2);
                }
            }
            out = next;
        }
        out
    }
    fn rec(inst: &Instance, seqs: &mut Sequences, left: &mut Vec<usize>, best: &mut Option<f64>) {
        if left.is_empty() {
            if let Ok(ev) = evaluate(inst, seqs)
                && ev.feasible()
                && validate(inst, &ev.schedule).is_ok()
            {
                let m = ev.schedule.makespan;
                if best.is_none_or(|b| m < b) {
                    *best = Some(m);
                }
            }
            return;
        }
        for i in 0..left.len() {
            let t = left.remove(i);
            for a in 0..inst.arms.len() {
                if !inst.can_do(t, a) {
                    continue;
                }
                for c in chains(inst, t, a) {
                    seqs.arms[a].push(Visit {
                        task: t,
                        stations: c.into(),
                    });
                    rec(inst, seqs, left, best);
                    seqs.arms[a].pop();
                }
            }
            left.insert(i, t);
        }
    }
    let mut best = None;
    let mut seqs = Sequences::empty(inst.arms.len());
    let mut left: Vec<usize> = (0..inst.tasks.len()).collect();
    rec(inst, &mut seqs, &mut left, &mut best);
    best
}

/// Default options with a time limit of `secs`.
pub fn opts(secs: f64) -> SolveOptions {
    SolveOptions {
        time_limit: Duration::from_secs_f64(secs),
        ..SolveOptions::default()
    }
}
