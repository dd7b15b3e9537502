//! JSON export of an instance for peer solvers (`bench/cpsat/`): stations per arm with
//! their locations, full travel matrices, per-action candidate stations and minimum
//! durations, precedences, and the dwell-versus-dwell clash pairs.

use serde_json::{Value, json};

use super::clash::Occupancy;
use super::error::StaamsError;
use super::generate::Generated;
use super::instance::Instance;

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

/// A generated instance as JSON text.
pub fn export_json(g: &Generated) -> Result<String, StaamsError> {
    serde_json::to_string(&export_instance(&g.instance))
        .map_err(|e| StaamsError::Invalid(format!("JSON export: {e}")))
}
