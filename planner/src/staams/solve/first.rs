//! A solve's first plan, from every greedy construction, and where no plan is feasible,
//! what it misses.

use super::super::clash::Occupancy;
use super::super::decode::{Evaluation, evaluate};
use super::super::greedy::{Rule, construct};
use super::super::instance::Instance;

/// The best of the constructions' plans (each baseline's among them, so a solve's result
/// is never worse than theirs), feasible or not; where none could be timed, why.
pub(super) fn first_plan(inst: &Instance) -> Result<Evaluation, String> {
    let mut best: Option<Evaluation> = None;
    let mut reason = String::from("no arm sequence could be timed");
    // Every baseline's plan is a candidate, so the result is never worse than them.
    let order = super::super::explain::topo_order(inst).ok();
    let mut candidates = vec![
        super::super::timed::timed_construct(inst),
        order
            .as_deref()
            .and_then(|o| super::super::timed::timed_construct_in(inst, Some(o))),
        construct(inst, Rule::EarliestCompletion, None),
        construct(inst, Rule::Taught, None),
    ];
    for a in 0..inst.arms.len() {
        candidates.push(construct(inst, Rule::Taught, Some(&[a])));
        candidates.push(construct(inst, Rule::EarliestCompletion, Some(&[a])));
    }
    for seqs in candidates {
        let Some(seqs) = seqs else {
            continue;
        };
        match evaluate(inst, &seqs) {
            Ok(ev) => {
                if best.as_ref().is_none_or(|b| ev.cost() < b.cost()) {
                    best = Some(ev);
                }
            }
            Err(e) => reason = format!("{e:?}"),
        }
    }
    best.ok_or(reason)
}

/// Missed `max_gap`s of an evaluation, as text.
pub(super) fn missed(inst: &Instance, ev: &Evaluation) -> String {
    if ev.feasible() {
        return String::new();
    }
    let s = &ev.schedule;
    let n = inst.tasks.len();
    let mut st = vec![f64::INFINITY; n];
    let mut en = vec![f64::NEG_INFINITY; n];
    for e in &s.entries {
        st[e.task] = st[e.task].min(e.start);
        en[e.task] = en[e.task].max(e.end);
    }
    let mut reasons: Vec<String> = inst
        .precedences
        .iter()
        .filter_map(|p| {
            let g = p.max_gap?;
            let (fe, ts) = super::super::decode::gap_of(&st, &en, &p.first, &p.then);
            (ts - fe > g + 1e-6).then(|| {
                format!(
                    "constraint `{}` needs {:.2} s > max_gap {g} s",
                    p.label,
                    ts - fe
                )
            })
        })
        .collect();
    for (a, tl) in s.timelines.iter().enumerate() {
        for seg in tl {
            if let Occupancy::Travel(f, t) = seg.occupancy
                && inst.arms[a].travel(f, t) >= super::super::instance::UNUSABLE_TRAVEL
            {
                let at = |s: usize| {
                    inst.location_of(a, s)
                        .map_or("home".to_string(), |l| inst.locations[l].name.clone())
                };
                reasons.push(format!(
                    "arm `{}` must travel {} -> {} on a path that cannot be time-scaled",
                    inst.arms[a].name,
                    at(f),
                    at(t)
                ));
            }
        }
    }
    reasons.join("; ")
}
