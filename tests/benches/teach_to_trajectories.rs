//! Teach → trajectories: from the moment the planner receives a showcase's last utterance
//! to the moment every arm's trajectory for the target workcell is published, over real
//! Zenoh sessions on loopback (bench, planner service, factory system, workcell presence).
//!
//! Each iteration replays the showcase from the bench (fast, untimed), then times: the
//! planner compiling the last utterance, the factory seeing the final problem and
//! submitting the job "plan it for cell-b", the planner fetching the workcell's
//! description and detected frames, re-grounding, solving (STAAMS, time limit
//! `DUET_BENCH_TIME_LIMIT`, default 0.3 s), time-scaling and publishing the trajectories.
//!
//! `cargo bench -p duet-tests --bench teach_to_trajectories` (showcase 4 at cell-b; set
//! `DUET_BENCH_SHOWCASE=1` for another showcase). Goal (issue 7): under 1 s.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use duet_edge::agent::{ReplayOptions, replay};
use duet_net::{LocalNet, Session, Subscriber, put, serve};
use duet_planner::plan::{PlanOptions, StaamsPlanner};
use duet_planner::service::{PlannerService, ServiceOptions};
use duet_protocol::Key;
use duet_protocol::keys::patterns;
use duet_protocol::messages::{
    ArmTrajectory, DetectedFrames, Feedback, Job, ProblemMessage, ProblemRef, Utterance,
    WorkcellDescription,
};

const T: Duration = Duration::from_secs(60);

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

struct World {
    _net: LocalNet,
    bench: Session,
    factory: Session,
    _service: PlannerService,
    _presence: Vec<duet_net::Queryable>,
    _cell: Session,
    _store: tempfile::TempDir,
    arms: BTreeSet<String>,
}

async fn world(time_limit: f64) -> World {
    let net = LocalNet::start().await.unwrap();
    let bench = net.join().await.unwrap();
    let planner = net.join().await.unwrap();
    let factory = net.join().await.unwrap();
    let cell_s = net.join().await.unwrap();
    let store = tempfile::tempdir().unwrap();
    let mut so = ServiceOptions::new(store.path().join("p.redb"));
    so.default_time_limit = time_limit;
    let mut po = PlanOptions::default();
    po.solve.time_limit = Duration::from_secs_f64(time_limit);
    let service = PlannerService::start(&planner, so, Arc::new(StaamsPlanner { options: po }))
        .await
        .unwrap();
    // the workcell's presence (description + detected frames), without executing
    let cell = duet_workcell::load_cell(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../workcells/cell-b.toml"
    )))
    .unwrap();
    let arms = cell.arms.iter().map(|a| a.name.clone()).collect();
    let (desc, frames): (WorkcellDescription, DetectedFrames) =
        (cell.description(), cell.detected_frames());
    let dk = Key::WorkcellDescription {
        cell: cell.name.clone(),
    };
    let fk = Key::WorkcellFrames {
        cell: cell.name.clone(),
    };
    let (dk2, fk2) = (dk.clone(), fk.clone());
    let presence = vec![
        serve(&cell_s, &dk, move |_| Ok(vec![(dk2.clone(), desc.clone())]))
            .await
            .unwrap(),
        serve(&cell_s, &fk, move |_| {
            Ok(vec![(fk2.clone(), frames.clone())])
        })
        .await
        .unwrap(),
    ];
    World {
        _net: net,
        bench,
        factory,
        _service: service,
        _presence: presence,
        _cell: cell_s,
        _store: store,
        arms,
    }
}

/// One taught session; returns the time from the last utterance's arrival to the last
/// trajectory's arrival.
async fn once(w: &World, showcase: u32, iteration: usize, speed: f64) -> Duration {
    let rec = duet_planner::language::showcases::showcase(showcase);
    let bench = rec.header.as_ref().unwrap().bench.clone();
    let session = format!("{bench}-bench-{iteration}");
    let last_seq = rec
        .records
        .iter()
        .filter(|r| matches!(r, duet_protocol::Record::Speech(_)))
        .count() as u64
        - 1;
    let speech = Subscriber::<Utterance>::declare(
        &w.factory,
        Key::BenchSpeech {
            bench: bench.clone(),
        },
    )
    .await
    .unwrap();
    let feedback = Subscriber::<Feedback>::declare(
        &w.factory,
        Key::BenchFeedback {
            bench: bench.clone(),
        },
    )
    .await
    .unwrap();
    let problems = Subscriber::<ProblemMessage>::declare(
        &w.factory,
        Key::Problem {
            id: session.clone(),
        },
    )
    .await
    .unwrap();
    let trajectories =
        Subscriber::<ArmTrajectory>::declare(&w.factory, patterns::workcell_trajectories("cell-b"))
            .await
            .unwrap();
    let mut opts = ReplayOptions::new(&session);
    opts.speed = speed;
    let factory = async {
        // the last utterance arrives: the clock starts
        let t0 = loop {
            let u = speech.recv_timeout(T).await.unwrap().msg;
            if u.session == session && u.seq == last_seq {
                break Instant::now();
            }
        };
        loop {
            let f = feedback.recv_timeout(T).await.unwrap().msg;
            if f.session == session && f.seq == last_seq {
                assert!(f.error.is_none(), "{f:?}");
                break;
            }
        }
        // the problem with the last utterance follows its feedback
        let mut problem = problems.recv_timeout(T).await.unwrap().msg;
        while let Ok(p) = problems.recv_timeout(Duration::from_millis(1)).await {
            problem = p.msg;
        }
        let job = format!("{session}-job");
        put(
            &w.factory,
            &Key::JobSubmit { id: job.clone() },
            &Job {
                id: job.clone(),
                problem: ProblemRef::Inline(problem.problem),
                workcell: "cell-b".into(),
                time_limit: None,
                execute: false,
                move_limit: None,
                node_limit: None,
            },
        )
        .await
        .unwrap();
        let mut got = BTreeSet::new();
        while got != w.arms {
            let t = trajectories.recv_timeout(T).await.unwrap().msg;
            if t.plan == job {
                got.insert(t.arm);
            }
        }
        t0.elapsed()
    };
    let bench_side = async { replay(&w.bench, &rec, &opts, |_| {}).await.unwrap() };
    let (dt, _) = tokio::join!(factory, bench_side);
    dt
}

fn teach_to_trajectories(c: &mut Criterion) {
    let showcase: u32 = env_or("DUET_BENCH_SHOWCASE", 4);
    let time_limit: f64 = env_or("DUET_BENCH_TIME_LIMIT", 0.3);
    let speed: f64 = env_or("DUET_BENCH_SPEED", 100.0);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    let w = rt.block_on(world(time_limit));
    let mut iteration = 0;
    let mut g = c.benchmark_group("teach_to_trajectories");
    g.sample_size(10).measurement_time(Duration::from_secs(30));
    g.bench_function(format!("showcase{showcase}_cell-b"), |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                iteration += 1;
                total += rt.block_on(once(&w, showcase, iteration, speed));
            }
            total
        })
    });
    g.finish();
}

criterion_group!(benches, teach_to_trajectories);
criterion_main!(benches);
