//! JSON export of an instance for peer solvers (`bench/cpsat/`): stations per arm with
//! their locations, full travel matrices, per-action candidate stations and minimum
//! durations, precedences, and the dwell-versus-dwell clash pairs; with
//! [`export_travel_clashes`], the clashes of travels too (for small instances: their
//! number grows with the fourth power of the stations).

use serde_json::{Value, json};

use super::clash::Occupancy;
use super::instance::{Instance, UNUSABLE_TRAVEL};

/// The instance as a JSON document (see the module docs for the fields).
pub fn export_instance(inst: &Instance) -> Value {
    let arms: Vec<Value> = inst
        .arms
        .iter()
        .map(|a| {
            let n = a.stations.len();
            let travel: Vec<Vec<f64>> = (0..n)
                .map(|f| (0..n).map(|t| a.travel(f, t)).collect())
                .collect();
            json!({
                "name": a.name,
                "stations": a.stations.iter().map(|s| json!(s.location)).collect::<Vec<_>>(),
                "travel": travel,
            })
        })
        .collect();
    let tasks: Vec<Value> = inst
        .tasks
        .iter()
        .enumerate()
        .map(|(t, task)| {
            json!({
                "name": task.name,
                "arms": inst.capable_arms(t),
                "actions": task.actions.iter().enumerate().map(|(k, act)| json!({
                    "type": act.kind,
                    "duration": act.duration[0],
                    "stations": (0..inst.arms.len()).map(|a| inst.stations(t, a, k).to_vec()).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let mut clash = Vec::new();
    if inst.arms.len() == 2 {
        for s0 in 0..inst.arms[0].stations.len() {
            for s1 in 0..inst.arms[1].stations.len() {
                if inst.clashes(0, Occupancy::Dwell(s0), Occupancy::Dwell(s1)) {
                    clash.push(json!([s0, s1]));
                }
            }
        }
    }
    json!({
        "locations": inst.locations.iter().map(|l| json!({"name": l.name, "storage": l.storage})).collect::<Vec<_>>(),
        "arms": arms,
        "tasks": tasks,
        "precedences": inst.precedences.iter().map(|p| json!({
            "first": p.first, "then": p.then, "max_gap": p.max_gap, "label": p.label,
        })).collect::<Vec<_>>(),
        "dwell_clash": clash,
    })
}

/// The clashes of travels (every ordered pair of distinct stations of an arm with a usable
/// travel): `travel_dwell`, `[arm, from, to, station]` where arm `arm`'s travel `from → to`
/// clashes with the other arm dwelling at `station`, and `travel_travel`, `[from0, to0,
/// from1, to1]` where arm 0's travel clashes with arm 1's. Empty lists below two arms.
pub fn export_travel_clashes(inst: &Instance) -> Value {
    let mut dwell = Vec::new();
    let mut both = Vec::new();
    if inst.arms.len() == 2 {
        let travels = |a: usize| -> Vec<(usize, usize)> {
            let n = inst.arms[a].stations.len();
            (0..n)
                .flat_map(|f| (0..n).map(move |t| (f, t)))
                .filter(|&(f, t)| f != t && inst.arms[a].travel(f, t) < UNUSABLE_TRAVEL)
                .collect()
        };
        let tr = [travels(0), travels(1)];
        for (a, travels) in tr.iter().enumerate() {
            for &(f, t) in travels {
                for s in 0..inst.arms[1 - a].stations.len() {
                    if inst.clashes(a, Occupancy::Travel(f, t), Occupancy::Dwell(s)) {
                        dwell.push(json!([a, f, t, s]));
                    }
                }
            }
        }
        for &(f0, t0) in &tr[0] {
            for &(f1, t1) in &tr[1] {
                if inst.clashes(0, Occupancy::Travel(f0, t0), Occupancy::Travel(f1, t1)) {
                    both.push(json!([f0, t0, f1, t1]));
                }
            }
        }
    }
    json!({"travel_dwell": dwell, "travel_travel": both})
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::collections::BTreeSet;

    use super::{export_instance, export_travel_clashes};
    use crate::staams::{GeneratorConfig, Occupancy, generate};

    fn board() -> crate::staams::Generated {
        generate(&GeneratorConfig {
            tasks: 6,
            seed: 3,
            ..GeneratorConfig::default()
        })
        .unwrap()
    }

    /// The list `key` of `doc`, each entry's numbers as a vector.
    fn listed(doc: &serde_json::Value, key: &str) -> BTreeSet<Vec<usize>> {
        let ids = |v: &serde_json::Value| -> Vec<usize> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap() as usize)
                .collect()
        };
        doc[key].as_array().unwrap().iter().map(ids).collect()
    }

    /// The dwell clashes listed are exactly the oracle's, arm 0's station first.
    #[test]
    fn the_dwell_clashes_are_the_oracles() {
        let g = board();
        let inst = &g.instance;
        let doc = export_instance(inst);
        let listed = listed(&doc, "dwell_clash");
        let mut n = 0;
        for s0 in 0..inst.arms[0].stations.len() {
            for s1 in 0..inst.arms[1].stations.len() {
                let clash = inst.clashes(0, Occupancy::Dwell(s0), Occupancy::Dwell(s1));
                assert_eq!(listed.contains(&vec![s0, s1]), clash, "dwell {s0} / {s1}");
                n += usize::from(clash);
            }
        }
        assert!(n > 0, "the board has clashes to list");
        assert_eq!(listed.len(), n);
    }

    /// Each listed travel clash holds with the orientation the CP-SAT model reads (`[arm,
    /// from, to, station]`: that arm travels, the other dwells), and on the planar
    /// geometry a travel ends on the arm at its destination, so it clashes with every
    /// dwell the destination's dwell clashes with: the lists hold those too.
    #[test]
    fn the_travel_clashes_hold_as_the_peer_reads_them() {
        let g = board();
        let inst = &g.instance;
        let doc = export_travel_clashes(inst);
        let dwell = listed(&doc, "travel_dwell");
        for e in &dwell {
            let (a, f, t, s) = (e[0], e[1], e[2], e[3]);
            assert!(inst.clashes(a, Occupancy::Travel(f, t), Occupancy::Dwell(s)));
        }
        for e in listed(&doc, "travel_travel") {
            let (t0, t1) = (Occupancy::Travel(e[0], e[1]), Occupancy::Travel(e[2], e[3]));
            assert!(inst.clashes(0, t0, t1));
            assert!(inst.clashes(1, t1, t0));
        }
        let mut implied = 0;
        for a in 0..2 {
            let n = inst.arms[a].stations.len();
            for t in 1..n {
                for s in 0..inst.arms[1 - a].stations.len() {
                    if inst.clashes(a, Occupancy::Dwell(t), Occupancy::Dwell(s)) {
                        implied += 1;
                        assert!(
                            dwell.contains(&vec![a, 0, t, s]),
                            "arm {a} home -> {t} / {s}"
                        );
                    }
                }
            }
        }
        assert!(implied > 0);
    }
}
