//! Local search over the decisions with a seeded RNG, on the moves of [`super::moves`]:
//! every neighbour is timed by the decoder (until its [`Floor`] shows it cannot come in
//! under the search's limit), accepted by simulated annealing, the best kept.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Sender, channel};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::decode::{Evaluation, evaluate_floored, evaluate_traced};
use super::edit::Work;
use super::floor::Floor;
use super::instance::Instance;
use super::moves::neighbour_in_place;

/// What a local search runs on and for how long.
#[derive(Clone, Copy)]
pub struct Search<'a> {
    /// The instance.
    pub inst: &'a Instance,
    /// Its metric closure ([`Instance::metric_closure`]; that of an instance with the same
    /// arms and durations will do): travel-only bounds on neighbours.
    pub closed: &'a Instance,
    /// When to stop.
    pub deadline: Instant,
    /// At most this many moves (per search), when set: a reproducible amount of work.
    pub move_limit: Option<u64>,
    /// The RNG seed.
    pub seed: u64,
    /// A lower bound: a feasible plan this short ends the search.
    pub stop_at: f64,
}

/// How much hotter the odd-numbered workers of [`improve_all`] anneal, up to
/// [`HOT_UP_TO`] tasks (session 31). One temperature does not suit every instance: the
/// generated boards of 12-25 tasks sit in deep basins at the cold one (14-task board 1:
/// 23.933 s after 0.2 s and still after 28 million moves, whatever the seed; a 22.200 s
/// plan exists), while the showcases' long storage trips want it cold (bench showcase 3
/// at 2 s: 88.00-88.56 s cold, 88.79-89.54 s with both workers three times as hot). So
/// the workers are a portfolio: even ones cold, odd ones this much hotter, and the best
/// plan of all is kept.
pub const HOT_HEAT: f64 = 5.0;
/// Up to this many tasks [`improve_all`]'s odd workers anneal hotter ([`HOT_HEAT`]):
/// 200-task boards were the same with and without (274.94 / 274.95 s, boards 1-3 x seeds
/// 0, 2 at 10 s), 50-task ones 0.2 % longer (boards 1-4 at 5 s).
pub const HOT_UP_TO: usize = 30;

/// Runs `workers` local searches from `start` at once, with seeds `seed`, `seed + 1`, …,
/// each with the whole deadline and move limit, and keeps the best (on a tie the lowest
/// seed's). Up to [`HOT_UP_TO`] tasks the odd-numbered ones anneal [`HOT_HEAT`] times
/// hotter. Each worker's new best feasible plans that are shorter than every plan reported
/// before reach `on_best` as they are found, on this thread, so a progress bar follows
/// whichever worker leads. All stop once one reaches `stop_at`. Each search is
/// deterministic under a move limit, so the result is too, on any number of cores (the
/// reports between its start and its result depend on how the workers interleave).
pub fn improve_all(
    search: &Search,
    start: Evaluation,
    workers: usize,
    on_best: &mut dyn FnMut(&Evaluation),
) -> (Evaluation, u64) {
    improve_all_from(search, start, None, workers, on_best)
}

/// [`improve_all`] with the odd-numbered workers starting from `odd` where given.
pub fn improve_all_from(
    search: &Search,
    start: Evaluation,
    odd: Option<Evaluation>,
    workers: usize,
    on_best: &mut dyn FnMut(&Evaluation),
) -> (Evaluation, u64) {
    let stop = AtomicBool::new(false);
    // The least makespan sent to this thread so far, as bits: non-negative finite f64s
    // order as their bits do, so `fetch_min` keeps the least.
    let sent = AtomicU64::new(f64::INFINITY.to_bits());
    let run = |k: usize, tx: Sender<Evaluation>| {
        let mine = Search {
            seed: search.seed.wrapping_add(k as u64),
            ..*search
        };
        let heat = if k % 2 == 1 && search.inst.tasks.len() <= HOT_UP_TO {
            HOT_HEAT
        } else {
            1.0
        };
        let mut on = |ev: &Evaluation| {
            let bits = ev.schedule.makespan.max(0.0).to_bits();
            if sent.fetch_min(bits, Ordering::Relaxed) > bits {
                // The receiver only goes once every sender has been dropped.
                let _ = tx.send(ev.clone());
            }
        };
        let from = match &odd {
            Some(o) if k % 2 == 1 => o.clone(),
            _ => start.clone(),
        };
        let out = improve(&mine, from, Some(&stop), heat, &mut on);
        if out.0.feasible() && out.0.schedule.makespan <= search.stop_at + 1e-9 {
            stop.store(true, Ordering::Relaxed);
        }
        out
    };
    let results: Vec<(Evaluation, u64)> = std::thread::scope(|scope| {
        let (tx, rx) = channel();
        let handles: Vec<_> = (0..workers.max(1))
            .map(|k| {
                let tx = tx.clone();
                let run = &run;
                scope.spawn(move || run(k, tx))
            })
            .collect();
        drop(tx);
        // Two workers may send out of order (each after its own `fetch_min`): only a plan
        // shorter than the last reported one is reported.
        let mut last = f64::INFINITY;
        for ev in rx {
            if ev.schedule.makespan < last - 1e-9 {
                last = ev.schedule.makespan;
                on_best(&ev);
            }
        }
        let mut all = Vec::with_capacity(handles.len());
        for (k, h) in handles.into_iter().enumerate() {
            match h.join() {
                Ok(r) => all.push(r),
                // The first worker's panic is the caller's, as when it ran on this thread;
                // another's leaves its share out, and the others' plans stand.
                Err(e) if k == 0 => std::panic::resume_unwind(e),
                Err(_) => {}
            }
        }
        all
    });
    let moves = results.iter().map(|r| r.1).sum();
    let mut best: Option<Evaluation> = None;
    for (ev, _) in results {
        if best.as_ref().is_none_or(|b| ev.cost() < b.cost() - 1e-9) {
            best = Some(ev);
        }
    }
    (best.unwrap_or(start), moves)
}

/// Improves `start` until the deadline (or until `stop` is set), annealing from `heat`
/// times the usual temperature; calls `on_best` on every new best feasible plan.
pub fn improve(
    search: &Search,
    start: Evaluation,
    stop: Option<&AtomicBool>,
    heat: f64,
    on_best: &mut dyn FnMut(&Evaluation),
) -> (Evaluation, u64) {
    let Search {
        inst,
        closed,
        deadline,
        move_limit,
        seed,
        stop_at,
    } = *search;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // The current plan's recorded decode: a neighbour's decode resumes at the first step
    // where they differ (same result, a third to a half of the work).
    let mut cur_trace = evaluate_traced(inst, &start.schedule.sequences, f64::INFINITY, None)
        .map(|(_, t)| t)
        .ok();
    let mut best_trace = cur_trace.clone();
    let mut best = start.clone();
    let mut cur = start;
    let mut cur_cost = cur.cost();
    let scale = best.schedule.makespan.max(1.0);
    // The temperature is on the scale of what one move changes: a share of the makespan on
    // small instances, one hop (the makespan over the tasks) beyond 50 tasks, where the
    // makespan's share would let the search wander (200 tasks: 283.9 s against 285.6 s
    // after 10 s, mean of six runs).
    let t0 = heat * scale * 0.002_f64.min(0.1 / inst.tasks.len().max(1) as f64);
    let begin = Instant::now();
    let span = deadline
        .saturating_duration_since(begin)
        .as_secs_f64()
        .max(1e-3);
    let mut iters = 0u64;
    let mut since_best = 0u64;
    let mut floor = Floor::default();
    let mut work = Work::new(inst, cur.schedule.sequences.clone());
    floor.fill(closed, work.seqs());
    loop {
        iters += 1;
        if move_limit.is_some_and(|m| iters > m) {
            break;
        }
        if move_limit.is_none() && iters % 64 == 0 && Instant::now() >= deadline {
            break;
        }
        if best.feasible() && best.schedule.makespan <= stop_at + 1e-9 {
            break;
        }
        if iters % 64 == 0 && stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            break;
        }
        let frac = match move_limit {
            Some(m) => iters as f64 / m.max(1) as f64,
            None => (begin.elapsed().as_secs_f64() / span).min(1.0),
        };
        let temp = t0 * (1.0 - frac).powi(2) + 1e-6 * scale;
        // The move edits `work` (equal to `cur`'s decisions); a dropped neighbour is undone.
        if !neighbour_in_place(inst, &mut work, &mut rng) {
            continue;
        }
        let limit = cur_cost + 6.0 * temp;
        // Neighbours longer on travel alone need no timing (three fifths of them over a
        // 10 s search of a 200-task board): their longest arm's busy time
        // on the metric closure (the decoder's timelines only add waits and detours home
        // to these travels). The rest are timed until an arm's free time plus what is left
        // of its sequence passes the limit.
        if floor.neighbour(closed, work.seqs(), work.spans()) > limit {
            work.undo();
            continue;
        }
        let base = cur_trace.as_ref().map(|t| (&cur.schedule.sequences, t));
        let Ok((ev, trace)) = evaluate_floored(inst, work.seqs(), limit, base, Some(&floor)) else {
            work.undo();
            continue;
        };
        let c = ev.cost();
        let accept =
            c <= cur_cost || rng.random_bool(((cur_cost - c) / temp).exp().clamp(0.0, 1.0));
        if !accept {
            work.undo();
        } else {
            work.commit();
            floor.fill(closed, work.seqs());
            let mut trace = trace;
            if let Some(old) = &cur_trace {
                trace.rebase(old);
            }
            cur = ev;
            cur_trace = Some(trace);
            cur_cost = c;
            if c < best.cost() - 1e-9 {
                best = cur.clone();
                best_trace.clone_from(&cur_trace);
                since_best = 0;
                if best.feasible() {
                    on_best(&best);
                }
            }
        }
        since_best += 1;
        if since_best > 20_000 {
            cur = best.clone();
            work = Work::new(inst, cur.schedule.sequences.clone());
            floor.fill(closed, work.seqs());
            cur_trace.clone_from(&best_trace);
            cur_cost = cur.cost();
            since_best = 0;
        }
    }
    (best, iters)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::time::{Duration, Instant};

    use super::{HOT_HEAT, Search, improve, improve_all};
    use crate::staams::{GeneratorConfig, Rule, construct, evaluate, generate};

    /// The workers' new best plans reach `on_best` as they are found, not only the first
    /// worker's: on 14-task board 1 the hot second worker leads, and each of its plans
    /// shorter than the cold worker's best is reported (before, only its last one was,
    /// when it ended). The reports fall, and the last is the result.
    #[test]
    fn every_workers_lead_reaches_the_progress_report_as_it_is_found() {
        let g = generate(&GeneratorConfig {
            tasks: 14,
            seed: 1,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let inst = &g.instance;
        let closed = inst.metric_closure();
        let start = evaluate(
            inst,
            &construct(inst, Rule::EarliestCompletion, None).unwrap(),
        )
        .unwrap();
        let search = Search {
            inst,
            closed: &closed,
            deadline: Instant::now() + Duration::from_secs(3600),
            move_limit: Some(6_000),
            seed: 7,
            stop_at: 0.0,
        };
        // Each worker alone, as `improve_all` runs it: the cold one, then the hot one.
        let alone = |k: u64, heat: f64| {
            let mut seen = Vec::new();
            let mine = Search {
                seed: search.seed + k,
                ..search
            };
            let (ev, _) = improve(&mine, start.clone(), None, heat, &mut |e| {
                seen.push(e.schedule.makespan);
            });
            (ev.schedule.makespan, seen)
        };
        let (cold, _) = alone(0, 1.0);
        let (hot, hot_seen) = alone(1, HOT_HEAT);
        let mut reported = Vec::new();
        let (ev, _) = improve_all(&search, start.clone(), 2, &mut |e| {
            reported.push(e.schedule.makespan);
        });
        assert!((ev.schedule.makespan - cold.min(hot)).abs() < 1e-9);
        assert!(reported.windows(2).all(|w| w[1] < w[0]), "{reported:?}");
        assert_eq!(reported.last().copied(), Some(ev.schedule.makespan));
        let leads: Vec<f64> = hot_seen.into_iter().filter(|&m| m < cold - 1e-9).collect();
        assert!(
            leads.len() >= 2,
            "the hot worker leads: {leads:?} below {cold}"
        );
        for m in &leads {
            assert!(
                reported.iter().any(|r| (r - m).abs() < 1e-9),
                "the hot worker's {m:.3} s (the cold one's best {cold:.3} s) was not \
                 reported: {reported:?}"
            );
        }
    }
}
