//! Bench → planner fan-in on loopback: N bench sessions (clients of a local hub, as
//! separate processes would be) each publish `ToolPose` at R Hz for S seconds on their own
//! pose key; one planner session subscribes to every bench. Reports loss (by per-bench
//! `seq`) and the latency distribution (publish → decoded at the subscriber).
//!
//! ```text
//! cargo bench -p duet-net --bench fanin                 # 50 benches × 60 Hz × 10 s
//! cargo bench -p duet-net --bench fanin -- 50 60 30     # benches, rate (Hz), seconds
//! ```
//!
//! Not a criterion bench: the figure of merit is loss and tail latency under a sustained
//! load, not the time of a repeated call.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use duet_net::{LocalNet, NetError, Publisher, Subscriber};
use duet_protocol::keys::patterns;
use duet_protocol::messages::ToolPose;
use duet_protocol::{Key, Pose};

fn arg(i: usize, default: f64) -> f64 {
    std::env::args()
        .filter(|a| !a.starts_with("--"))
        .nth(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<(), NetError> {
    let benches = arg(1, 50.0) as usize;
    let rate = arg(2, 60.0);
    let seconds = arg(3, 10.0);
    let per_bench = (rate * seconds).round() as u64;
    let net = LocalNet::start().await?;
    let planner = net.join().await?;
    let sub = Subscriber::<ToolPose>::declare(&planner, patterns::all_benches()).await?;
    let epoch = Instant::now();

    let mut tasks = Vec::new();
    for b in 0..benches {
        let session = net.join().await?;
        let key = Key::BenchPose {
            bench: format!("bench-{b:02}"),
            device: "tool".into(),
        };
        let mut publisher = Publisher::<ToolPose>::declare(&session, key).await?;
        publisher.wait_matched(Duration::from_secs(10)).await?;
        tasks.push(tokio::spawn(async move {
            let period = Duration::from_secs_f64(1.0 / rate);
            // spread the benches over one period
            tokio::time::sleep(period.mul_f64(b as f64 / benches as f64)).await;
            let mut tick = tokio::time::interval(period);
            for seq in 0..per_bench {
                tick.tick().await;
                let msg = ToolPose {
                    session: format!("s-{b:02}"),
                    t: epoch.elapsed().as_secs_f64(),
                    device: "tool".into(),
                    parent: "bench".into(),
                    pose: Pose::from_xyz_yaw([0.5, 0.001 * seq as f64, 0.2], 0.0),
                    seq,
                };
                publisher.put(&msg).await?;
            }
            let _keep = session;
            Ok::<(), NetError>(())
        }));
    }

    let expected = per_bench * benches as u64;
    let mut latencies = Vec::with_capacity(expected as usize);
    let mut next_seq: BTreeMap<String, u64> = BTreeMap::new();
    let mut out_of_order = 0u64;
    let deadline = Duration::from_secs_f64(seconds + 5.0);
    while (latencies.len() as u64) < expected {
        match sub.recv_timeout(deadline).await {
            Ok(r) => {
                let now = epoch.elapsed().as_secs_f64();
                latencies.push((now - r.msg.t) * 1e3);
                let next = next_seq.entry(r.msg.session.clone()).or_insert(0);
                if r.msg.seq != *next {
                    out_of_order += 1;
                }
                *next = r.msg.seq + 1;
            }
            Err(_) => break,
        }
    }
    for t in tasks {
        if let Ok(Err(e)) = t.await {
            eprintln!("publisher failed: {e}");
        }
    }
    let received = latencies.len() as u64;
    latencies.sort_by(f64::total_cmp);
    println!(
        "fan-in: {benches} benches × {rate} Hz × {seconds} s on loopback (one hub, one planner session)"
    );
    println!(
        "  received {received}/{expected} poses, lost {} ({:.4} %), out of order {out_of_order}, undecodable {}",
        expected - received,
        100.0 * (expected - received) as f64 / expected.max(1) as f64,
        sub.decode_errors()
    );
    println!(
        "  latency ms: p50 {:.3}  p90 {:.3}  p99 {:.3}  p99.9 {:.3}  max {:.3}",
        percentile(&latencies, 0.50),
        percentile(&latencies, 0.90),
        percentile(&latencies, 0.99),
        percentile(&latencies, 0.999),
        latencies.last().copied().unwrap_or(f64::NAN)
    );
    Ok(())
}
