//! Encode + decode throughput of tool-pose messages (the 60 Hz hot path).
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use duet_protocol::{Pose, codec, messages::ToolPose};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let msg = ToolPose {
        session: "bench-a-0001".into(),
        t: 12.345,
        device: "tool".into(),
        parent: "bench".into(),
        pose: Pose {
            p: [0.61, 0.07, 0.05],
            q: [0.0, 0.0, 0.087, 0.996],
        },
        seq: 740,
    };
    let mut g = c.benchmark_group("tool_pose");
    g.throughput(Throughput::Elements(1));
    let mut buf = Vec::with_capacity(128);
    g.bench_function("encode+decode", |b| {
        b.iter(|| {
            buf.clear();
            codec::encode_into(black_box(&msg), &mut buf).expect("encode");
            let back: ToolPose = codec::decode(black_box(&buf)).expect("decode");
            black_box(back)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
