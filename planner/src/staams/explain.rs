//! Infeasibility explanations found before any search: an OVC no arm can do, a precedence
//! cycle, a storage with too few slots, a `max_gap` shorter than the fastest move between
//! the end of `first` and the start of `then`.

use std::collections::BTreeMap;

use super::error::StaamsError;
use super::instance::{Instance, TaskId};

/// Tasks in a topological order of the precedences (taught order among equals), or the
/// OVC names along a cycle.
pub fn topo_order(inst: &Instance) -> Result<Vec<TaskId>, StaamsError> {
    let n = inst.tasks.len();
    let mut indeg: Vec<usize> = (0..n).map(|t| inst.preds(t).len()).collect();
    let mut succ = vec![Vec::new(); n];
    for t in 0..n {
        for &p in inst.preds(t) {
            succ[p].push(t);
        }
    }
    let mut ready: std::collections::BTreeSet<TaskId> = (0..n).filter(|&t| indeg[t] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(t) = ready.pop_first() {
        order.push(t);
        for &s in &succ[t] {
            indeg[s] -= 1;
            if indeg[s] == 0 {
                ready.insert(s);
            }
        }
    }
    if order.len() == n {
        return Ok(order);
    }
    // Walk predecessors among the leftover tasks until one repeats.
    let left: Vec<bool> = (0..n).map(|t| indeg[t] > 0).collect();
    let mut path = Vec::new();
    let mut seen = vec![usize::MAX; n];
    let mut t = (0..n).find(|&t| left[t]).unwrap_or(0);
    while seen[t] == usize::MAX {
        seen[t] = path.len();
        path.push(t);
        t = inst
            .preds(t)
            .iter()
            .copied()
            .find(|&p| left[p])
            .unwrap_or(t);
    }
    let mut cycle: Vec<String> = path[seen[t]..]
        .iter()
        .rev()
        .map(|&t| inst.tasks[t].name.clone())
        .collect();
    cycle.push(cycle[0].clone());
    Err(StaamsError::PrecedenceCycle { cycle })
}

/// Checks what can be decided without search; the first problem found is the error.
pub fn check(inst: &Instance) -> Result<(), StaamsError> {
    for (t, task) in inst.tasks.iter().enumerate() {
        if inst.capable_arms(t).is_empty() {
            let reasons: Vec<String> = (0..inst.arms.len())
                .map(|a| {
                    let arm = &inst.arms[a].name;
                    if !task.arms.contains(&a) {
                        return format!("arm `{arm}` is not allowed (tool or `arms`)");
                    }
                    let unreachable: Vec<String> = task
                        .actions
                        .iter()
                        .enumerate()
                        .filter(|(k, _)| inst.stations(t, a, *k).is_empty())
                        .map(|(k, act)| {
                            let names: Vec<String> = act
                                .locations
                                .iter()
                                .map(|&l| {
                                    let name = &inst.locations[l].name;
                                    match inst.unreachable.get(&(a, l)) {
                                        Some(why) => format!("{name} ({why})"),
                                        None => name.clone(),
                                    }
                                })
                                .collect();
                            format!("action {k} ({}) at {}", act.kind, names.join("/"))
                        })
                        .collect();
                    format!("arm `{arm}` cannot reach {}", unreachable.join(", "))
                })
                .collect();
            return Err(StaamsError::NoArmForOvc {
                ovc: task.name.clone(),
                reason: reasons.join("; "),
            });
        }
    }
    topo_order(inst)?;
    // Storages: actions whose every candidate is a slot of one storage.
    let mut need: BTreeMap<&str, usize> = BTreeMap::new();
    let mut slots: BTreeMap<&str, usize> = BTreeMap::new();
    for l in &inst.locations {
        if let Some(s) = &l.storage {
            *slots.entry(s.as_str()).or_default() += 1;
        }
    }
    for task in &inst.tasks {
        for act in &task.actions {
            let st: Vec<Option<&str>> = act
                .locations
                .iter()
                .map(|&l| inst.locations[l].storage.as_deref())
                .collect();
            if let Some(Some(s)) = st.first()
                && st.iter().all(|x| *x == Some(*s))
            {
                *need.entry(s).or_default() += 1;
            }
        }
    }
    for (s, k) in need {
        let have = slots.get(s).copied().unwrap_or(0);
        if k > have {
            return Err(StaamsError::StorageExhausted {
                storage: s.to_string(),
                slots: have,
                needed: k,
            });
        }
    }
    // max_gap vs the fastest move between the end of `first` and the start of `then`,
    // only when both are single OVCs (a group's gap runs between its extreme members).
    for p in &inst.precedences {
        let (Some(g), [f], [t]) = (p.max_gap, p.first.as_slice(), p.then.as_slice()) else {
            continue;
        };
        let (f, t) = (*f, *t);
        let last = inst.tasks[f].actions.len().saturating_sub(1);
        let mut best = f64::INFINITY;
        let mut where_ = (String::new(), String::new());
        for a in inst.capable_arms(f) {
            for &sf in inst.stations(f, a, last) {
                for b in inst.capable_arms(t) {
                    for &st in inst.stations(t, b, 0) {
                        let d = if a == b {
                            inst.arms[a].travel(sf, st)
                        } else {
                            0.0
                        };
                        if d < best {
                            best = d;
                            let name = |arm, s| {
                                inst.location_of(arm, s)
                                    .map_or("home".to_string(), |l| inst.locations[l].name.clone())
                            };
                            where_ = (name(a, sf), name(b, st));
                        }
                    }
                }
            }
        }
        if best > g + 1e-9 {
            return Err(StaamsError::MaxGapTooShort {
                constraint: p.label.clone(),
                max_gap: g,
                needed: best,
                from: where_.0,
                to: where_.1,
            });
        }
    }
    Ok(())
}
