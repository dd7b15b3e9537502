//! Seeded random instances for tests and scale benchmarks: a board of glue points between
//! two arms, bolts (glue a point, then within `max_gap` pick a bolt from a storage and
//! place it there), ordering constraints between glue points. Geometry is 2-D: arm bases
//! at (±0.55, 0), homes at (±0.55, 0.15), board x ∈ [-0.4, 0.4], y ∈ [0.25, 0.75], reach
//! 1.0 m (far corners belong to one arm), two storages (slot grids around (±0.3, 0.08)). Travel =
//! 0.2 s + distance / 0.5 m/s (+0.15 s into or out of a second IK solution); clashes from
//! [`PlanarClash`] with 0.06 m clearance.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::clash::PlanarClash;
use super::error::StaamsError;
use super::instance::{ActionSpec, Instance, InstanceBuilder, LocationId, TaskId};

/// Generator settings.
#[derive(Debug, Clone)]
pub struct GeneratorConfig {
    /// Number of OVCs.
    pub tasks: usize,
    /// RNG seed.
    pub seed: u64,
    /// Share of OVCs that belong to a bolt (glue + pick-and-place pair).
    pub bolt_share: f64,
    /// Ordering constraints between glue points per OVC.
    pub order_share: f64,
    /// `max_gap` between a bolt's glue and its pick (s).
    pub max_gap: f64,
    /// IK solutions per reachable location and arm (1 or 2).
    pub ik_solutions: usize,
    /// Clearance below which arms clash (m).
    pub clearance: f64,
}

impl Default for GeneratorConfig {
    /// 20 OVCs, seed 0, 40 % bolts, 0.1 orderings per OVC, 10 s gap, 2 IK, 0.06 m.
    fn default() -> Self {
        GeneratorConfig {
            tasks: 20,
            seed: 0,
            bolt_share: 0.4,
            order_share: 0.1,
            max_gap: 10.0,
            ik_solutions: 2,
            clearance: 0.06,
        }
    }
}

/// A generated instance with its geometry.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The instance.
    pub instance: Instance,
    /// Position of each location.
    pub positions: Vec<[f64; 2]>,
    /// Station positions per arm.
    pub station_points: [Vec<[f64; 2]>; 2],
    /// Arm bases.
    pub bases: [[f64; 2]; 2],
}

const REACH: f64 = 1.0;

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Generates an instance.
pub fn generate(cfg: &GeneratorConfig) -> Result<Generated, StaamsError> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let bases = [[-0.55, 0.0], [0.55, 0.0]];
    let homes = [[-0.55, 0.15], [0.55, 0.15]];
    let mut b = InstanceBuilder::new();
    let arms = [b.arm("left"), b.arm("right")];
    let mut positions: Vec<[f64; 2]> = Vec::new();
    let mut loc = |b: &mut InstanceBuilder, name: String, storage: Option<&str>, p: [f64; 2]| {
        positions.push(p);
        b.location(&name, storage)
    };
    let bolts = ((cfg.tasks as f64 * cfg.bolt_share) / 2.0).round() as usize;
    let glues = cfg.tasks.saturating_sub(2 * bolts);
    let n_points = glues + bolts;
    let mut pts: Vec<[f64; 2]> = (0..n_points)
        .map(|_| [rng.random_range(-0.4..0.4), rng.random_range(0.25..0.75)])
        .collect();
    // Demonstrated order: a left-to-right sweep.
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let point_locs: Vec<LocationId> = pts
        .iter()
        .enumerate()
        .map(|(i, &p)| loc(&mut b, format!("loc_{}", i + 1), None, p))
        .collect();
    let storages = ["small bolt storage", "big bolt storage"];
    let mut slots: [Vec<LocationId>; 2] = [Vec::new(), Vec::new()];
    let per = bolts.div_ceil(2) + 2;
    for (k, name) in storages.iter().enumerate() {
        let x0 = if k == 0 { -0.3 } else { 0.3 };
        for j in 0..per {
            let (col, row) = ((j / 5) as f64, (j % 5) as f64);
            let p = [x0 + (col - 2.0) * 0.03, 0.02 + row * 0.03];
            let l = loc(
                &mut b,
                format!("{}_{}", name.replace(' ', "_"), j + 1),
                Some(name),
                p,
            );
            slots[k].push(l);
        }
    }
    // Stations.
    let mut station_points: [Vec<[f64; 2]>; 2] = [vec![homes[0]], vec![homes[1]]];
    let mut alt: [Vec<bool>; 2] = [vec![false], vec![false]];
    for a in 0..2 {
        for (l, &p) in positions.iter().enumerate() {
            if dist(bases[a], p) > REACH {
                continue;
            }
            for k in 0..cfg.ik_solutions.clamp(1, 2) {
                b.station(arms[a], l);
                station_points[a].push([p[0], p[1] + 0.01 * k as f64]);
                alt[a].push(k == 1);
            }
        }
    }
    // Tasks in demonstrated order: glue points, a bolt's pick-and-place right after its glue.
    let bolt_points: Vec<usize> = {
        let mut idx: Vec<usize> = (0..n_points).collect();
        for i in (1..idx.len()).rev() {
            let j = rng.random_range(0..=i);
            idx.swap(i, j);
        }
        idx.truncate(bolts);
        idx.sort_unstable();
        idx
    };
    let mut glue_tasks: Vec<TaskId> = Vec::new();
    let mut pairs: Vec<(TaskId, TaskId)> = Vec::new();
    let mut n = 0;
    for (i, &l) in point_locs.iter().enumerate() {
        n += 1;
        let g = b.task(
            &format!("o{n}"),
            vec![],
            vec![ActionSpec::new("glue", None, vec![l])],
        );
        if let Ok(k) = bolt_points.binary_search(&i) {
            n += 1;
            let st = k % 2;
            let pp = b.task(
                &format!("o{n}"),
                vec![],
                vec![
                    ActionSpec::new("pick", None, slots[st].clone()),
                    ActionSpec::new("place", None, vec![l]),
                ],
            );
            pairs.push((g, pp));
        } else {
            glue_tasks.push(g);
        }
    }
    for &(g, pp) in &pairs {
        b.precedence(vec![g], vec![pp], Some(cfg.max_gap));
    }
    let orders = (cfg.tasks as f64 * cfg.order_share).round() as usize;
    for k in 0..orders {
        if glue_tasks.len() < 3 {
            break;
        }
        let i = rng.random_range(0..glue_tasks.len() - 1);
        let j = rng.random_range(i + 1..glue_tasks.len());
        if k % 4 == 3 && j + 1 < glue_tasks.len() {
            b.precedence(
                vec![glue_tasks[i], glue_tasks[j]],
                vec![glue_tasks[j + 1]],
                None,
            );
        } else {
            b.precedence(vec![glue_tasks[i]], vec![glue_tasks[j]], None);
        }
    }
    let sp = station_points.clone();
    let travel = move |a: usize, f: usize, t: usize| {
        let flip = if alt[a][f] != alt[a][t] { 0.15 } else { 0.0 };
        0.2 + dist(sp[a][f], sp[a][t]) / 0.5 + flip
    };
    let clash = PlanarClash {
        bases,
        points: station_points.clone(),
        threshold: cfg.clearance,
    };
    let instance = b.build(travel, Arc::new(clash))?;
    Ok(Generated {
        instance,
        positions,
        station_points,
        bases,
    })
}
