//! Grounding on a real workcell (duet-robots): every used location's world pose, IK
//! solutions as stations (the roadmap's target vertices connected to home), travel times
//! from roadmap shortest paths, and the conservative [`VertexClash`] rule from the roadmaps'
//! collision table (a path clashes with a dwell or a path when any pair of their vertices
//! does). The oracle is kept in the grounding, so the plan can split travels into timed
//! parts once their time-scalings are known (`plan::split_travels`). A tool's
//! `capabilities` decide which arm may do which action type.

use std::collections::BTreeMap;
use std::sync::Arc;

use duet_protocol::{Pose, Problem};
use duet_robots::roadmap::VertexKind;
use duet_robots::{RoadmapOptions, Roadmaps, Target, TargetReach, Workcell, pose_from_isometry};

use super::clash::{ClashOracle, NoClash, RestClash, VertexClash};
use super::error::StaamsError;
use super::ground::StationLayout;
use super::ground_rest::RestOracle;
use super::instance::Instance;

/// A problem grounded on a workcell.
#[derive(Debug, Clone)]
pub struct CellGrounding {
    /// The instance.
    pub instance: Instance,
    /// Station numbering.
    pub layout: StationLayout,
    /// `station_vertex[arm][station]`: the roadmap vertex of each station.
    pub station_vertex: Vec<Vec<usize>>,
    /// The roadmaps used.
    pub roadmaps: Roadmaps,
    /// `world_from_tcp` of every used location.
    pub world_from_location: BTreeMap<String, Pose>,
    /// The instance's clash oracle when the cell has a collision table, kept so travels
    /// can be split into timed parts once their time-scalings are known.
    pub vertex_clash: Option<VertexClash>,
}

fn path_to(preds: &[Option<usize>], from: usize, to: usize) -> Vec<usize> {
    let mut v = vec![to];
    let mut at = to;
    while at != from {
        match preds.get(at).copied().flatten() {
            Some(p) => {
                v.push(p);
                at = p;
            }
            None => break,
        }
        if v.len() > preds.len() {
            break;
        }
    }
    v.reverse();
    v
}

/// Why each arm has no station at a location (targets are in layout location order).
fn unreachable_reasons(
    roadmaps: &Roadmaps,
    options: &RoadmapOptions,
) -> BTreeMap<(usize, usize), String> {
    let mut out = BTreeMap::new();
    for (a, rm) in roadmaps.roadmaps.iter().enumerate() {
        for t in 0..roadmaps.targets.len() {
            let ik = rm.target_ik.get(t).copied().unwrap_or_default();
            let why = match rm.reach(t) {
                TargetReach::Connected => continue,
                TargetReach::OutOfReach => {
                    "out of reach: no IK solution within the joint limits".to_string()
                }
                TargetReach::Colliding => format!(
                    "all {} IK solutions collide with the arm itself or the workcell",
                    ik.solutions
                ),
                TargetReach::NoPathFromHome => format!(
                    "IK solutions exist ({} collision-free) but no collision-free path from home found within {} samples",
                    ik.free, options.connect_samples
                ),
            };
            out.insert((a, t), why);
        }
    }
    out
}

/// Grounds `problem` on `cell` with roadmaps built by `options`.
pub fn ground_on_workcell(
    problem: &Problem,
    cell: &Workcell,
    options: &RoadmapOptions,
) -> Result<CellGrounding, StaamsError> {
    let names: Vec<&str> = cell.arms().iter().map(|a| a.name()).collect();
    let probe = StationLayout::new(problem, &names, |_, _| 0);
    let mut targets = Vec::new();
    let mut world_from_location = BTreeMap::new();
    for l in &probe.locations {
        let iso = cell
            .ground_location(problem, l)
            .map_err(|e| StaamsError::Grounding {
                location: l.clone(),
                reason: e.to_string(),
            })?;
        world_from_location.insert(l.clone(), pose_from_isometry(&iso));
        targets.push(Target {
            name: l.clone(),
            world_from_tcp: iso,
        });
    }
    let roadmaps = Roadmaps::build(cell, &targets, options);
    let index: BTreeMap<&str, usize> = probe
        .locations
        .iter()
        .enumerate()
        .map(|(i, l)| (l.as_str(), i))
        .collect();
    // Per arm: home vertex and, per location, the target vertices connected to home.
    let mut home = Vec::new();
    let mut reach: Vec<Vec<Vec<usize>>> = Vec::new();
    for rm in &roadmaps.roadmaps {
        let h = rm
            .kinds
            .iter()
            .position(|k| *k == VertexKind::Home)
            .unwrap_or(0);
        let comp = rm.components();
        home.push(h);
        reach.push(
            (0..targets.len())
                .map(|i| {
                    rm.target_vertices(i)
                        .into_iter()
                        .filter(|&v| comp.get(v) == comp.get(h))
                        .collect()
                })
                .collect(),
        );
    }
    let layout = StationLayout::new(problem, &names, |a, l| {
        index.get(l).map_or(0, |&i| reach[a][i].len())
    });
    let station_vertex: Vec<Vec<usize>> = layout
        .stations
        .iter()
        .enumerate()
        .map(|(a, st)| {
            st.iter()
                .map(|s| match s {
                    None => home[a],
                    Some((l, k)) => reach[a][index[l.as_str()]][*k],
                })
                .collect()
        })
        .collect();
    // Shortest paths between all stations of each arm.
    let mut times: Vec<Vec<Vec<f64>>> = Vec::new();
    let mut preds: Vec<Vec<Vec<Option<usize>>>> = Vec::new();
    for (a, rm) in roadmaps.roadmaps.iter().enumerate() {
        let mut ta = Vec::new();
        let mut pa = Vec::new();
        for &v in &station_vertex[a] {
            let (t, p) = rm.shortest_times_from(v);
            ta.push(station_vertex[a].iter().map(|&w| t[w]).collect());
            pa.push(p);
        }
        times.push(ta);
        preds.push(pa);
    }
    let mut vertex_clash = None;
    let clash: Arc<dyn ClashOracle> = match (&roadmaps.table, station_vertex.len()) {
        (Some(table), 2) => {
            let sv = &station_vertex;
            let path = |a: usize, f: usize, t: usize| path_to(&preds[a][f], sv[a][f], sv[a][t]);
            let (r0, r1) = (&roadmaps.roadmaps[0], &roadmaps.roadmaps[1]);
            // A resting arm needs no padding, a travel only its own path's (ground_rest).
            let rest = RestOracle::new(cell, &roadmaps, sv, &path);
            let dwell_travel = |s0: usize, f: usize, t: usize| rest.rest_vs_travel(0, s0, f, t);
            let travel_dwell = |f: usize, t: usize, s1: usize| rest.rest_vs_travel(1, s1, f, t);
            let both = |s0: usize, s1: usize| {
                cell.arms_collide(0, &r0.vertices[sv[0][s0]], 1, &r1.vertices[sv[1][s1]])
            };
            let vc = VertexClash::with_rest(
                [r0.vertices.len(), r1.vertices.len()],
                [&station_vertex[0], &station_vertex[1]],
                path,
                |u, v| table.clash(u, v),
                RestClash {
                    dwell_travel: &dwell_travel,
                    travel_dwell: &travel_dwell,
                    both: &both,
                },
            );
            vertex_clash = Some(vc.clone());
            Arc::new(vc)
        }
        _ => Arc::new(NoClash),
    };
    let capable = |a: usize, kind: &str, _: &str| {
        cell.arms()
            .get(a)
            .is_some_and(|arm| arm.tool().capabilities.contains(kind))
    };
    let travel = |a: usize, f: usize, t: usize| times[a][f][t];
    let mut instance = layout.build(problem, capable, travel, clash)?;
    instance.unreachable = unreachable_reasons(&roadmaps, options);
    Ok(CellGrounding {
        instance,
        layout,
        station_vertex,
        roadmaps,
        world_from_location,
        vertex_clash,
    })
}
