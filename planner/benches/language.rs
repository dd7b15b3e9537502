#![allow(clippy::unwrap_used, missing_docs)]
//! Teaching-language throughput.
//!
//! - `sentences`: 8 sentences of 15–25 words, tokenized, parsed (Earley) and compiled into a
//!   session that knows both bolt storages (each in a copy of that session, so every
//!   iteration does the same work).
//! - `parse_only`: tokenize + parse, no semantics (what `bench/nltk` measures for NLTK).
//! - `showcase4`: compiling the 3-minute showcase 4 recording (60 Hz poses) end to end.
//!
//! `cargo bench -p duet-planner --bench language`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use duet_planner::language::{Language, Session, compile, showcases::showcase, speech, tokenize};
use duet_protocol::Pose;

const SENTENCES: &str = include_str!("sentences.txt");

fn base_session() -> Session {
    let mut s = Session::new("bench");
    for (name, y) in [("small bolt storage", -0.3), ("big bolt storage", 0.3)] {
        let text = format!(
            "showing {name} corner here corner here location here location here location here"
        );
        let poses: Vec<Pose> = (0..5)
            .map(|i| Pose::from_translation([0.2 + 0.05 * i as f64, y, 0.0]))
            .collect();
        s.utterance_with_locations(&text, &poses).unwrap();
    }
    s
}

fn bench(c: &mut Criterion) {
    let sentences: Vec<(&str, Vec<Pose>)> = SENTENCES
        .lines()
        .map(|l| {
            let n = l.split_whitespace().filter(|w| *w == "here").count();
            (
                l,
                (0..n)
                    .map(|i| Pose::from_translation([0.5, 0.02 * i as f64, 0.0]))
                    .collect(),
            )
        })
        .collect();
    let base = base_session();
    for (s, poses) in &sentences {
        base.clone().utterance_with_locations(s, poses).unwrap();
    }
    let mut g = c.benchmark_group("language");
    g.throughput(Throughput::Elements(sentences.len() as u64));
    g.bench_function("sentences", |b| {
        b.iter(|| {
            for (s, poses) in &sentences {
                let mut session = base.clone();
                black_box(session.utterance_with_locations(s, poses).unwrap());
            }
        })
    });
    let lang = Language::builtin();
    g.bench_function("parse_only", |b| {
        b.iter(|| {
            for (s, _) in &sentences {
                black_box(lang.parse_text(s).unwrap());
            }
        })
    });
    g.bench_function("tokenize_only", |b| {
        b.iter(|| {
            for (s, _) in &sentences {
                let sp = speech(0.0, s, 0.3);
                black_box(tokenize(&lang, s, &sp.words, &[]).unwrap());
            }
        })
    });
    g.finish();
    let rec = showcase(4);
    let mut g = c.benchmark_group("recording");
    g.sample_size(20);
    g.bench_function("showcase4_3min", |b| {
        b.iter(|| black_box(compile(&rec).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
