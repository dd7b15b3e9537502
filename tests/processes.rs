//! Teach → plan → execute across separate `duet` processes on loopback TCP:
//! `duet planner`, `duet workcell run --config workcells/cell-b.toml` and
//! `duet edge replay recordings/showcase1.jsonl --speed 20`, with this test as the factory
//! system (a plain Zenoh session submitting the job and following the workcell's status).
//!
//! Two topologies: peers with explicit `--listen/--connect` on free ports, and a router
//! (this test's session in router mode, as `zenohd` would be) with every process a client
//! of it. Every child is killed on every exit path (a drop guard), and every wait has a
//! timeout.

#![allow(clippy::unwrap_used)]

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use duet_net::testing::within;
use duet_net::{LocalNet, Mode, NetConfig, Publisher, Session, Subscriber, free_port, get_one};
use duet_protocol::Key;
use duet_protocol::keys::patterns;
use duet_protocol::messages::{
    ExecutionState, ExecutionStatus, Job, JobState, JobStatus, ProblemMessage, ProblemRef,
};

const T: Duration = Duration::from_secs(20);
/// Planning and executing showcase 1 (debug build) and the children's start-up.
const LONG: Duration = Duration::from_secs(300);

/// The two topologies run one after the other (each starts three debug-built processes).
static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The running children; killed (and reaped) when dropped, whatever the test's outcome.
struct Children {
    dir: PathBuf,
    running: Vec<(String, Child)>,
}

impl Children {
    fn new(dir: &Path) -> Children {
        Children {
            dir: dir.to_path_buf(),
            running: Vec::new(),
        }
    }

    /// Starts `duet ARGS` in the workspace root, output to `<dir>/<name>.log`.
    fn spawn(&mut self, name: &str, args: &[String]) {
        let log = File::create(self.dir.join(format!("{name}.log"))).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_duet"))
            .args(args)
            .current_dir(root())
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap();
        self.running.push((name.to_string(), child));
    }

    /// Waits (up to `limit`) for child `name` to exit; its exit status.
    async fn wait_exit(&mut self, name: &str, limit: Duration) -> std::process::ExitStatus {
        let deadline = Instant::now() + limit;
        loop {
            let (_, child) = self.running.iter_mut().find(|(n, _)| n == name).unwrap();
            if let Some(status) = child.try_wait().unwrap() {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "{name} still running after {limit:?}\n{}",
                self.logs()
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Every child's log, for a failure message.
    fn logs(&self) -> String {
        let mut out = String::new();
        for (name, _) in &self.running {
            let text =
                std::fs::read_to_string(self.dir.join(format!("{name}.log"))).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(30).collect();
            out += &format!("--- {name} (last lines)\n");
            for l in tail.into_iter().rev() {
                out += l;
                out += "\n";
            }
        }
        out
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        for (_, child) in &mut self.running {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// Network flags of each child and this test's own session.
struct Topology {
    planner: Vec<String>,
    workcell: Vec<String>,
    edge: Vec<String>,
}

/// Waits until a liveliness token matching `topic` is up.
async fn wait_alive(s: &Session, topic: String, children: &Children) {
    let deadline = Instant::now() + LONG;
    loop {
        let found = duet_net::alive(s, topic.clone(), Duration::from_secs(1))
            .await
            .unwrap_or_default();
        if !found.is_empty() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "no token on {topic}\n{}",
            children.logs()
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// The whole flow: planner and workcell up, the bench replays showcase 1, the factory
/// submits "plan session S for cell-b and execute", the workcell reports Done.
async fn teach_plan_execute(me: &Session, net: Topology, tag: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut children = Children::new(dir.path());
    let store = dir.path().join("planner.redb");
    let mut planner = strings(&["planner", "--store", store.to_str().unwrap()]);
    planner.extend(net.planner);
    children.spawn("planner", &planner);
    // the simulated arms run as a 10x time-lapse (real time made each test take minutes;
    // a late control tick is covered by the commands' preview, see duet_workcell::driver);
    // started plans are remembered in the state dir, as a deployed agent would
    let state = dir.path().join("workcell-state");
    let mut workcell = strings(&[
        "workcell",
        "run",
        "--config",
        "workcells/cell-b.toml",
        "--time-lapse",
        "10",
        "--state-dir",
        state.to_str().unwrap(),
    ]);
    workcell.extend(net.workcell);
    children.spawn("workcell", &workcell);
    wait_alive(me, patterns::all_planners_alive(), &children).await;
    wait_alive(
        me,
        Key::WorkcellAlive {
            cell: "cell-b".into(),
        }
        .to_string(),
        &children,
    )
    .await;

    let session = format!("proc-{tag}");
    let mut edge = strings(&[
        "edge",
        "replay",
        "recordings/showcase1.jsonl",
        "--speed",
        "20",
        "--session",
        &session,
        "--wait",
        "60",
    ]);
    edge.extend(net.edge);
    children.spawn("edge", &edge);
    let status = children.wait_exit("edge", LONG).await;
    assert!(
        status.success(),
        "edge replay: {status}\n{}",
        children.logs()
    );

    // the session's problem, as the planner stored it, is what the compiler makes of it
    let rec = duet_edge::read_recording(root().join("recordings/showcase1.jsonl")).unwrap();
    let expected = duet_planner::language::compile(&rec).unwrap();
    let deadline = Instant::now() + T;
    loop {
        let key = Key::Problem {
            id: session.clone(),
        };
        if let Ok(p) = get_one::<ProblemMessage>(me, &key, Duration::from_secs(2)).await {
            if p.problem == expected {
                break;
            }
        }
        assert!(
            Instant::now() < deadline,
            "problem {session} never complete\n{}",
            children.logs()
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // the factory: plan the stored problem for cell-b and execute it
    let job = format!("job-{tag}");
    let statuses = within(
        T,
        Subscriber::<ExecutionStatus>::declare(
            me,
            Key::WorkcellStatus {
                cell: "cell-b".into(),
            },
        ),
    )
    .await
    .unwrap();
    let job_statuses = within(
        T,
        Subscriber::<JobStatus>::declare(me, Key::JobStatus { id: job.clone() }),
    )
    .await
    .unwrap();
    let mut submit = within(
        T,
        Publisher::<Job>::declare(me, Key::JobSubmit { id: job.clone() }),
    )
    .await
    .unwrap();
    within(T, submit.wait_matched(T)).await.unwrap();
    within(
        T,
        submit.put(&Job {
            id: job.clone(),
            problem: ProblemRef::Stored(session.clone()),
            workcell: "cell-b".into(),
            time_limit: Some(10.0),
            execute: true,
            move_limit: None,
            node_limit: None,
        }),
    )
    .await
    .unwrap();
    let deadline = Instant::now() + LONG;
    let mut seen = Vec::new();
    let mut verifying = None;
    let done = loop {
        assert!(
            Instant::now() < deadline,
            "no Done for {job} after {LONG:?}: {seen:?}\n{}",
            children.logs()
        );
        while let Some(j) = job_statuses.try_recv() {
            assert_ne!(
                j.msg.state,
                JobState::Failed,
                "{:?}\n{}",
                j.msg,
                children.logs()
            );
        }
        let Ok(s) = statuses.recv_timeout(Duration::from_millis(500)).await else {
            continue;
        };
        if s.msg.plan != job {
            continue;
        }
        seen.push(s.msg.state);
        match s.msg.state {
            ExecutionState::Verifying => verifying = Some(Instant::now()),
            ExecutionState::Ready => {
                if let Some(v) = verifying {
                    eprintln!(
                        "{tag}: verification {:.2} s ({})",
                        v.elapsed().as_secs_f64(),
                        s.msg.message
                    );
                }
            }
            _ => {}
        }
        assert!(
            !matches!(
                s.msg.state,
                ExecutionState::Rejected | ExecutionState::Fault
            ),
            "{:?}\n{}",
            s.msg,
            children.logs()
        );
        if s.msg.state == ExecutionState::Done {
            break s.msg;
        }
    };
    assert!(
        seen.contains(&ExecutionState::Executing),
        "{seen:?} {done:?}"
    );
    eprintln!("{tag}: {job} {:?}: {}", done.state, done.message);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_processes_over_loopback_peers_teach_plan_and_execute() {
    let _one = ONE_AT_A_TIME.lock().await;
    let ports: Vec<u16> = (0..4).map(|_| free_port().unwrap()).collect();
    let flags = |listen: u16, connect: &[u16]| {
        let mut v = strings(&["--no-multicast-scouting", "--listen", &endpoint(listen)]);
        for c in connect {
            v.push("--connect".into());
            v.push(endpoint(*c));
        }
        v
    };
    // the planner listens; the others listen too (peers reach each other directly) and
    // connect to the planner
    let net = Topology {
        planner: flags(ports[0], &[]),
        workcell: flags(ports[1], &[ports[0]]),
        edge: flags(ports[2], &[ports[0]]),
    };
    let cfg = NetConfig::loopback(
        Mode::Peer,
        vec![endpoint(ports[3])],
        vec![endpoint(ports[0])],
    );
    let me = within(T, duet_net::open(&cfg)).await.unwrap();
    teach_plan_execute(&me, net, "peers").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_client_processes_through_a_router_teach_plan_and_execute() {
    let _one = ONE_AT_A_TIME.lock().await;
    // this test's hub session runs in router mode (what zenohd is); every process and the
    // factory session are its clients
    let router = within(T, LocalNet::start()).await.unwrap();
    let client = strings(&[
        "--mode",
        "client",
        "--no-multicast-scouting",
        "--connect",
        router.endpoint(),
    ]);
    let net = Topology {
        planner: client.clone(),
        workcell: client.clone(),
        edge: client,
    };
    let me = within(T, router.join()).await.unwrap();
    teach_plan_execute(&me, net, "router").await;
}
