//! Roadmaps, the collision table's soundness, and the cache.
mod common;

use duet_robots::roadmap::VertexKind;
use duet_robots::{RoadmapOptions, Roadmaps, Target, TargetReach, Workcell};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};

fn down(world_from_frame: &Isometry3<f64>, p: [f64; 3]) -> Isometry3<f64> {
    world_from_frame
        * Isometry3::from_parts(
            Vector3::new(p[0], p[1], p[2]).into(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
}

fn targets(cell: &Workcell) -> Vec<Target> {
    let wp = cell.frames()["workpiece"];
    let small = cell.frames()["small bolt storage"];
    vec![
        Target {
            name: "hole a".into(),
            world_from_tcp: down(&wp, [0.05, 0.05, 0.0]),
        },
        Target {
            name: "hole b".into(),
            world_from_tcp: down(&wp, [-0.05, -0.05, 0.0]),
        },
        Target {
            name: "small bolt".into(),
            world_from_tcp: down(&small, [0.0, 0.0, 0.0]),
        },
    ]
}

fn options() -> RoadmapOptions {
    RoadmapOptions {
        vertices_per_arm: 120,
        neighbors: 10,
        ..RoadmapOptions::default()
    }
}

#[test]
fn roadmaps_reach_targets_with_free_edges_and_travel_times() {
    let cell = common::bench();
    let t = targets(&cell);
    let r = Roadmaps::build(&cell, &t, &options());
    assert_eq!(r.roadmaps.len(), 2);
    for (i, m) in r.roadmaps.iter().enumerate() {
        let arm = &cell.arms()[i];
        assert_eq!(m.vertices.len(), 120);
        assert_eq!(m.kinds[0], VertexKind::Home);
        for q in &m.vertices {
            assert!(cell.config_free(i, q));
        }
        for &(u, v, time) in &m.edges {
            let (qu, qv) = (&m.vertices[u as usize], &m.vertices[v as usize]);
            assert!(cell.motion_free(i, qu, qv));
            let dq: Vec<f64> = qv.iter().zip(qu).map(|(a, b)| a - b).collect();
            assert!((time - arm.travel_time(&dq)).abs() < 1e-12);
            // Slowest joint at its speed limit is a lower bound.
            let lower = dq
                .iter()
                .zip(arm.limits())
                .map(|(d, l)| d.abs() / l.velocity)
                .fold(0.0, f64::max);
            assert!(time >= lower);
        }
        // Target vertices reach their poses; approach vertices sit 5 cm back along tool z.
        for (ti, target) in t.iter().enumerate() {
            for (k, kind) in m.kinds.iter().enumerate() {
                if let VertexKind::Target {
                    target: tt,
                    approach,
                } = kind
                {
                    if *tt != ti {
                        continue;
                    }
                    let tcp = arm.fk(&m.vertices[k]);
                    let want = if *approach {
                        target.world_from_tcp * nalgebra::Translation3::new(0.0, 0.0, -0.05)
                    } else {
                        target.world_from_tcp
                    };
                    assert!((tcp.translation.vector - want.translation.vector).norm() < 1e-7);
                }
            }
        }
    }
    // Both arms reach the holes; only the left arm reaches the left storage.
    assert!(!r.roadmaps[0].target_vertices(0).is_empty());
    assert!(!r.roadmaps[1].target_vertices(0).is_empty());
    assert!(!r.roadmaps[0].target_vertices(2).is_empty());
    assert!(r.roadmaps[1].target_vertices(2).is_empty());
    // A shortest path from home to a hole exists for the left arm and its time adds up.
    let m = &r.roadmaps[0];
    let goal = m.target_vertices(0)[0];
    let path = m.shortest_path(0, goal).expect("connected");
    assert_eq!(path.vertices.first(), Some(&0));
    assert_eq!(path.vertices.last(), Some(&goal));
    let sum: f64 = path
        .vertices
        .windows(2)
        .map(|w| {
            m.neighbors(w[0])
                .iter()
                .find(|(v, _)| *v as usize == w[1])
                .expect("edge")
                .1
        })
        .sum();
    assert!((sum - path.time).abs() < 1e-9);
    // Deterministic.
    let again = Roadmaps::build(&cell, &t, &options());
    assert_eq!(again, r);
}

#[test]
fn collision_table_is_sound_for_edges() {
    let cell = common::bench();
    let r = Roadmaps::build(&cell, &targets(&cell), &options());
    let table = r.table.as_ref().expect("two arms");
    let (ma, mb) = (&r.roadmaps[0], &r.roadmaps[1]);
    assert_eq!((table.rows(), table.cols()), (120, 120));
    let density = table.density();
    assert!(density > 0.0 && density < 0.9, "{density}");
    // Vertex pairs that actually collide are always marked.
    for u in 0..ma.vertices.len() {
        for v in 0..mb.vertices.len() {
            if cell.arms_collide(0, &ma.vertices[u], 1, &mb.vertices[v]) {
                assert!(table.clash(u, v));
            }
        }
    }
    // Random edge pairs whose four end vertices are pairwise clear never touch anywhere along
    // simultaneous traversal at any pair of parameters.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    for _ in 0..4000 {
        let ea = ma.edges[rng.random_range(0..ma.edges.len())];
        let eb = mb.edges[rng.random_range(0..mb.edges.len())];
        let pa = [ea.0 as usize, ea.1 as usize];
        let pb = [eb.0 as usize, eb.1 as usize];
        if table.paths_clash(&pa, &pb) {
            continue;
        }
        checked += 1;
        for _ in 0..20 {
            let (s, t): (f64, f64) = (rng.random(), rng.random());
            let qa: Vec<f64> = ma.vertices[pa[0]]
                .iter()
                .zip(&ma.vertices[pa[1]])
                .map(|(x, y)| x + s * (y - x))
                .collect();
            let qb: Vec<f64> = mb.vertices[pb[0]]
                .iter()
                .zip(&mb.vertices[pb[1]])
                .map(|(x, y)| x + t * (y - x))
                .collect();
            assert!(!cell.arms_collide(0, &qa, 1, &qb));
        }
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn cache_hits_on_the_same_inputs_and_misses_on_changed_ones() {
    let cell = common::bench();
    let t = targets(&cell);
    let dir = tempfile::tempdir().expect("tempdir");
    let small = RoadmapOptions {
        vertices_per_arm: 40,
        ..RoadmapOptions::default()
    };
    let (first, hit) = Roadmaps::build_cached(&cell, &t, &small, dir.path()).expect("builds");
    assert!(!hit);
    let (second, hit) = Roadmaps::build_cached(&cell, &t, &small, dir.path()).expect("loads");
    assert!(hit);
    assert_eq!(first, second);
    let file = Roadmaps::cache_path(dir.path(), &cell, &t, &small);
    assert!(file.exists());
    // Another seed, other targets or a corrupted file: rebuilt.
    let other = RoadmapOptions {
        seed: 8,
        ..small.clone()
    };
    assert!(
        !Roadmaps::build_cached(&cell, &t, &other, dir.path())
            .expect("builds")
            .1
    );
    assert!(
        !Roadmaps::build_cached(&cell, &t[..2], &small, dir.path())
            .expect("builds")
            .1
    );
    std::fs::write(&file, b"garbage").expect("write");
    let (rebuilt, hit) = Roadmaps::build_cached(&cell, &t, &small, dir.path()).expect("rebuilds");
    assert!(!hit);
    assert_eq!(rebuilt, first);
    // No temporary files left behind.
    let leftovers = std::fs::read_dir(dir.path())
        .expect("dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.file_name().to_string_lossy().contains(".tmp"))
        })
        .count();
    assert_eq!(leftovers, 0);
}

fn showcase_targets(cell: &Workcell, file: &str) -> Vec<Target> {
    let text = std::fs::read_to_string(common::root().join("robots/tests/data").join(file))
        .expect("problem file");
    let problem: duet_protocol::Problem = serde_json::from_str(&text).expect("problem JSON");
    problem
        .locations
        .keys()
        .map(|name| Target {
            name: name.clone(),
            world_from_tcp: cell.ground_location(&problem, name).expect("grounds"),
        })
        .collect()
}

/// Showcase 4 has 36 locations: their target vertices exceed what the chains' vertex budget
/// covers, and before the connection phase loc_32/loc_33 were in components without home.
#[test]
fn every_showcase_4_target_with_a_free_ik_solution_is_connected_to_home() {
    for cell in [common::bench(), common::cell_b()] {
        let t = showcase_targets(&cell, "showcase4-problem.json");
        assert_eq!(t.len(), 36);
        let options = RoadmapOptions::default();
        let r = Roadmaps::build(&cell, &t, &options);
        for (ai, m) in r.roadmaps.iter().enumerate() {
            assert!(m.unconnected.is_empty(), "{}: {:?}", m.arm, m.unconnected);
            let comps = m.components();
            for (ti, target) in t.iter().enumerate() {
                if m.target_ik[ti].free == 0 {
                    continue;
                }
                assert_eq!(
                    m.reach(ti),
                    TargetReach::Connected,
                    "{} {}",
                    m.arm,
                    target.name
                );
                let v = m.target_vertices(ti);
                assert!(v.iter().any(|&v| comps[v] == comps[0]), "{}", target.name);
            }
            // Every edge, connection edges included, is free and within the displacement
            // limit unless it is a forced (target-approach or chain) edge.
            let arm = &cell.arms()[ai];
            for &(u, v, _) in &m.edges {
                let (qu, qv) = (&m.vertices[u as usize], &m.vertices[v as usize]);
                assert!(cell.motion_free(ai, qu, qv));
                let dq: Vec<f64> = qv.iter().zip(qu).map(|(a, b)| a - b).collect();
                let sample = |w: u32| m.kinds[w as usize] == VertexKind::Sample;
                if u as usize >= options.vertices_per_arm || v as usize >= options.vertices_per_arm
                {
                    assert!(sample(u.max(v)));
                    assert!(arm.displacement_bound(&dq) <= options.max_edge_displacement + 1e-12);
                }
            }
        }
    }
}

#[test]
fn a_target_without_a_path_from_home_is_reported_as_such() {
    let cell = common::bench();
    let t = showcase_targets(&cell, "showcase4-problem.json");
    // No connection budget: the targets the chains do not cover stay apart.
    let options = RoadmapOptions {
        connect_samples: 0,
        ..RoadmapOptions::default()
    };
    let r = Roadmaps::build(&cell, &t, &options);
    let m = &r.roadmaps[0];
    assert!(!m.unconnected.is_empty());
    for &ti in &m.unconnected {
        assert!(m.target_ik[ti].free > 0);
        assert_eq!(m.reach(ti), TargetReach::NoPathFromHome);
    }
    // A pose far outside the workspace is out of reach, not unconnected.
    let far = Target {
        name: "far".into(),
        world_from_tcp: Isometry3::translation(5.0, 0.0, 0.0),
    };
    let r = Roadmaps::build(&cell, &[far], &options);
    assert_eq!(r.roadmaps[0].reach(0), TargetReach::OutOfReach);
}
