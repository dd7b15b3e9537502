//! What one pick per storage slot adds to the load bound.

use super::super::instance::{Instance, LocationId, StationId, TaskId};

/// How much more than their least processing (`pmin`) the tasks that pick from a storage
/// need, because each slot serves one action: per storage, the least-cost assignment of
/// its tasks to distinct slots (Kuhn–Munkres, on each task's least processing and internal
/// travel from that slot, `from_first`) against the sum of each task's own best slot. The
/// tasks counted are those whose first action picks from one storage and whose other
/// actions use no storage. The hops between tasks are bounded apart from the stations a
/// task uses, so this adds to the Held–Karp travel bound. Costs are floored to
/// microseconds, so the excess never claims more than the real assignment.
pub(super) fn slot_excess(
    inst: &Instance,
    from_first: &[Vec<Vec<(StationId, f64)>>],
    pmin: &[f64],
) -> f64 {
    use std::collections::BTreeMap;
    const MICRO: f64 = 1e6;
    const FAR: i64 = 1 << 50;
    let storage_of = |l: LocationId| inst.locations.get(l).and_then(|x| x.storage.as_deref());
    // storage → its tasks, each with its least cost per slot
    type PerSlot = BTreeMap<LocationId, f64>;
    let mut groups: BTreeMap<&str, Vec<(TaskId, PerSlot)>> = BTreeMap::new();
    for (t, task) in inst.tasks.iter().enumerate() {
        let Some((first, rest)) = task.actions.split_first() else {
            continue;
        };
        let Some(name) = first.locations.first().and_then(|&l| storage_of(l)) else {
            continue;
        };
        if !first.locations.iter().all(|&l| storage_of(l) == Some(name))
            || rest
                .iter()
                .any(|a| a.locations.iter().any(|&l| storage_of(l).is_some()))
        {
            continue;
        }
        let mut per_slot = PerSlot::new();
        for (a, chains) in from_first[t].iter().enumerate() {
            if !inst.can_do(t, a) {
                continue;
            }
            for &(s0, c) in chains {
                if let Some(l) = inst.location_of(a, s0) {
                    let e = per_slot.entry(l).or_insert(f64::INFINITY);
                    *e = e.min(c);
                }
            }
        }
        groups.entry(name).or_default().push((t, per_slot));
    }
    let mut excess = 0.0;
    for tasks in groups.values() {
        let slots: Vec<LocationId> = tasks
            .iter()
            .flat_map(|(_, m)| m.keys().copied())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        if tasks.len() < 2 || tasks.len() > slots.len() {
            continue;
        }
        let weights: Vec<i64> = tasks
            .iter()
            .flat_map(|(_, m)| {
                slots.iter().map(move |l| match m.get(l) {
                    Some(&c) if c.is_finite() => (c * MICRO).floor() as i64,
                    _ => FAR,
                })
            })
            .collect();
        let Ok(matrix) = pathfinding::matrix::Matrix::from_vec(tasks.len(), slots.len(), weights)
        else {
            continue;
        };
        let (total, _) = pathfinding::kuhn_munkres::kuhn_munkres_min(&matrix);
        if total >= FAR {
            continue;
        }
        let own: f64 = tasks.iter().map(|(t, _)| pmin[*t]).sum();
        excess += (total as f64 / MICRO - own).max(0.0);
    }
    excess
}
