//! Local search over the decisions with a seeded RNG: relocate (also to the other arm),
//! swap, reverse a run, move a block, change a station; every neighbour is timed by the
//! decoder (until its [`Floor`] shows it cannot come in under the search's limit), accepted
//! by simulated annealing, the best kept.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::decode::{Evaluation, evaluate_floored, evaluate_traced};
use super::floor::Floor;
use super::greedy::{LocationSet, pick_stations};
use super::instance::{ArmId, HOME, Instance, LocationId};
use super::schedule::{Sequences, Visit};

fn storage_used(inst: &Instance, seqs: &Sequences, skip: Option<(ArmId, usize)>) -> LocationSet {
    let mut used = LocationSet::default();
    for (a, seq) in seqs.arms.iter().enumerate() {
        for (i, v) in seq.iter().enumerate() {
            if skip == Some((a, i)) {
                continue;
            }
            for &s in &v.stations {
                if let Some(l) = inst.location_of(a, s)
                    && inst.locations[l].storage.is_some()
                {
                    used.insert(l);
                }
            }
        }
    }
    used
}

fn restation(
    inst: &Instance,
    seqs: &Sequences,
    a: ArmId,
    pos: usize,
    v: &Visit,
    skip: Option<(ArmId, usize)>,
) -> Option<Visit> {
    let from = if pos == 0 {
        HOME
    } else {
        *seqs.arms[a][pos - 1].stations.last()?
    };
    let used = storage_used(inst, seqs, skip);
    let (stations, _) = pick_stations(inst, v.task, a, from, &used)?;
    Some(Visit {
        task: v.task,
        stations,
    })
}

/// A position on arm `b` right after (or before) one of the visits nearest to `v`.
fn near_position(
    inst: &Instance,
    s: &Sequences,
    b: ArmId,
    v: &Visit,
    rng: &mut ChaCha8Rng,
) -> usize {
    let seq = &s.arms[b];
    if seq.is_empty() {
        return 0;
    }
    let arm = &inst.arms[b];
    let first = *inst.stations(v.task, b, 0).first().unwrap_or(&HOME);
    let mut near: Vec<(f64, usize)> = seq
        .iter()
        .enumerate()
        .map(|(i, w)| (arm.travel(*w.stations.last().unwrap_or(&HOME), first), i))
        .collect();
    let k = 4.min(near.len());
    near.select_nth_unstable_by(k - 1, |x, y| x.0.total_cmp(&y.0));
    let i = near[rng.random_range(0..k)].1;
    if rng.random_bool(0.5) { i + 1 } else { i }
}

/// A position on arm `b` among the three where inserting `v` adds the least travel (on
/// arm `b`'s stations for `v`'s first and last actions, the nearest candidates when `v`
/// comes from the other arm).
fn cheap_position(
    inst: &Instance,
    s: &Sequences,
    b: ArmId,
    v: &Visit,
    own: bool,
    rng: &mut ChaCha8Rng,
) -> usize {
    let seq = &s.arms[b];
    let arm = &inst.arms[b];
    let last_action = v.stations.len().saturating_sub(1);
    let (first, last): (&[usize], &[usize]) = if own {
        (
            std::slice::from_ref(v.stations.first().unwrap_or(&HOME)),
            std::slice::from_ref(v.stations.last().unwrap_or(&HOME)),
        )
    } else {
        (
            inst.stations(v.task, b, 0),
            inst.stations(v.task, b, last_action),
        )
    };
    let into = |p: usize| {
        first
            .iter()
            .map(|&q| arm.travel(p, q))
            .fold(f64::INFINITY, f64::min)
    };
    let out_of = |q: usize| {
        last.iter()
            .map(|&p| arm.travel(p, q))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = [(f64::INFINITY, 0usize); 3];
    for j in 0..=seq.len() {
        let prev = if j == 0 {
            HOME
        } else {
            *seq[j - 1].stations.last().unwrap_or(&HOME)
        };
        let next = seq
            .get(j)
            .map_or(HOME, |w| *w.stations.first().unwrap_or(&HOME));
        let delta = into(prev) + out_of(next) - arm.travel(prev, next);
        if delta < best[2].0 {
            best[2] = (delta, j);
            best.sort_by(|x, y| x.0.total_cmp(&y.0));
        }
    }
    let k = best.iter().filter(|b| b.0.is_finite()).count().max(1);
    best[rng.random_range(0..k)].1
}

/// One random neighbour of `s` (None when the move does not apply).
pub(super) fn neighbour(inst: &Instance, s: &Sequences, rng: &mut ChaCha8Rng) -> Option<Sequences> {
    let na = s.arms.len();
    let total: usize = s.arms.iter().map(Vec::len).sum();
    if total == 0 {
        return None;
    }
    let pick = |rng: &mut ChaCha8Rng| {
        let mut k = rng.random_range(0..total);
        for (a, seq) in s.arms.iter().enumerate() {
            if k < seq.len() {
                return (a, k);
            }
            k -= seq.len();
        }
        (0, 0)
    };
    // A fifth of the moves (where there are `max_gap` constraints) keep a gap's two tasks
    // together: move them side by side, or swap them with another gap's two. 200-task
    // boards with 10 s gaps, 10 s: 275.6 s against 278.7 s with neither (boards 1-3 x
    // seeds 0-1, better on all six); 100 tasks -0.9 s, 50 tasks -0.3 s (three boards).
    if rng.random_bool(0.2)
        && let Some(n) = move_pair(inst, s, rng)
    {
        return Some(n);
    }
    let mut n = s.clone();
    match rng.random_range(0..10) {
        0..=3 => {
            // Relocate, possibly to the other arm.
            let (a, i) = pick(rng);
            let v = n.arms[a].remove(i);
            let b = if na == 2 && rng.random_bool(0.4) {
                1 - a
            } else {
                a
            };
            if !inst.can_do(v.task, b) {
                return None;
            }
            // Beyond 50 tasks half the targeted relocations go where they add the least
            // travel (200 tasks: −1.0 s after 10 s, better on six boards and seeds of six;
            // 50 tasks the same, 25 tasks +0.3 s, mean of six).
            let cheapest = if inst.tasks.len() > 50 { 4 } else { 0 };
            let j = match rng.random_range(0..10) {
                k if k < cheapest => cheap_position(inst, &n, b, &v, a == b, rng),
                0..=7 => near_position(inst, &n, b, &v, rng),
                _ => rng.random_range(0..=n.arms[b].len()),
            };
            n.arms[b].insert(j, v.clone());
            if b != a || rng.random_bool(0.3) {
                n.arms[b][j] = restation(inst, &n, b, j, &v, Some((b, j)))?;
            }
        }
        4..=5 => {
            // Swap two visits.
            let (a, i) = pick(rng);
            let (b, j) = pick(rng);
            if (a, i) == (b, j) {
                return None;
            }
            if a == b {
                n.arms[a].swap(i, j);
            } else {
                let (va, vb) = (n.arms[a][i].clone(), n.arms[b][j].clone());
                if !inst.can_do(va.task, b) || !inst.can_do(vb.task, a) {
                    return None;
                }
                n.arms[a][i] = vb.clone();
                n.arms[b][j] = va.clone();
                n.arms[a][i] = restation(inst, &n, a, i, &vb, Some((a, i)))?;
                n.arms[b][j] = restation(inst, &n, b, j, &va, Some((b, j)))?;
            }
        }
        6..=7 => {
            // Reverse a run on one arm.
            let (a, i) = pick(rng);
            let len = n.arms[a].len();
            let j = if rng.random_bool(0.8) {
                (i + rng.random_range(1..=8)).min(len - 1)
            } else {
                rng.random_range(0..len)
            };
            let (lo, hi) = (i.min(j), i.max(j));
            if hi == lo {
                return None;
            }
            n.arms[a][lo..=hi].reverse();
        }
        8 => {
            // Move a block of 2-3 within an arm.
            let (a, i) = pick(rng);
            let len = n.arms[a].len();
            let k = rng.random_range(2..=3).min(len - i);
            if k < 2 {
                return None;
            }
            let block: Vec<Visit> = n.arms[a].drain(i..i + k).collect();
            let j = rng.random_range(0..=n.arms[a].len());
            for (o, v) in block.into_iter().enumerate() {
                n.arms[a].insert(j + o, v);
            }
        }
        _ => {
            // Change one action's station.
            let (a, i) = pick(rng);
            let v = &n.arms[a][i];
            let k = rng.random_range(0..v.stations.len().max(1));
            let cands = inst.stations(v.task, a, k);
            if cands.len() < 2 {
                return None;
            }
            let st = cands[rng.random_range(0..cands.len())];
            let used = storage_used(inst, &n, Some((a, i)));
            let mine: Vec<LocationId> = v
                .stations
                .iter()
                .enumerate()
                .filter(|(kk, _)| *kk != k)
                .filter_map(|(_, &s)| inst.location_of(a, s))
                .collect();
            if let Some(l) = inst.location_of(a, st)
                && inst.locations[l].storage.is_some()
                && (used.contains(l) || mine.contains(&l))
            {
                return None;
            }
            n.arms[a][i].stations[k] = st;
        }
    }
    Some(n)
}

/// The arm and position of `task`'s visit.
fn position_of(n: &Sequences, task: usize) -> Option<(ArmId, usize)> {
    n.arms
        .iter()
        .enumerate()
        .find_map(|(a, seq)| seq.iter().position(|v| v.task == task).map(|i| (a, i)))
}

/// Moves two tasks of a `max_gap` constraint (one of `first`, one of `then`) next to each
/// other, to either arm: a relocation of one alone would mostly miss the gap.
fn move_pair(inst: &Instance, s: &Sequences, rng: &mut ChaCha8Rng) -> Option<Sequences> {
    let gaps = inst.precedences.iter().filter(|p| p.max_gap.is_some());
    let k = gaps.clone().count();
    if k == 0 {
        return None;
    }
    let draw = |rng: &mut ChaCha8Rng| {
        let p = gaps.clone().nth(rng.random_range(0..k))?;
        if p.first.is_empty() || p.then.is_empty() {
            return None;
        }
        Some((
            p.first[rng.random_range(0..p.first.len())],
            p.then[rng.random_range(0..p.then.len())],
        ))
    };
    let pair = draw(rng)?;
    if rng.random_bool(0.5) {
        let other = draw(rng)?;
        return swap_pairs(inst, s.clone(), pair, other);
    }
    move_pair_of(inst, s.clone(), pair, rng)
}

/// Swaps two `max_gap` pairs' tasks in place (`u1` with `u2`, `t1` with `t2`, each
/// re-stationed from its new predecessor): both routes keep their shape, and each gap's
/// two tasks stay as close in the sequences as the other gap's were.
fn swap_pairs(
    inst: &Instance,
    mut n: Sequences,
    (u1, t1): (usize, usize),
    (u2, t2): (usize, usize),
) -> Option<Sequences> {
    if u1 == u2 || t1 == t2 || u1 == t2 || u2 == t1 {
        return None;
    }
    for (x, y) in [(u1, u2), (t1, t2)] {
        let (ax, ix) = position_of(&n, x)?;
        let (ay, iy) = position_of(&n, y)?;
        if !inst.can_do(x, ay) || !inst.can_do(y, ax) {
            return None;
        }
        let (vx, vy) = (n.arms[ax][ix].clone(), n.arms[ay][iy].clone());
        n.arms[ax][ix] = vy.clone();
        n.arms[ay][iy] = vx.clone();
        n.arms[ax][ix] = restation(inst, &n, ax, ix, &vy, Some((ax, ix)))?;
        n.arms[ay][iy] = restation(inst, &n, ay, iy, &vx, Some((ay, iy)))?;
    }
    Some(n)
}

/// Moves task `u`, with `t` right after it, to a position on either arm.
fn move_pair_of(
    inst: &Instance,
    mut n: Sequences,
    (u, t): (usize, usize),
    rng: &mut ChaCha8Rng,
) -> Option<Sequences> {
    let (au, iu) = position_of(&n, u)?;
    let vu = n.arms[au].remove(iu);
    let (at, it) = position_of(&n, t)?;
    let vt = n.arms[at].remove(it);
    let b = if n.arms.len() == 2 && rng.random_bool(0.5) {
        1 - au
    } else {
        au
    };
    if !inst.can_do(u, b) || !inst.can_do(t, b) {
        return None;
    }
    let j = if rng.random_bool(0.5) {
        cheap_position(inst, &n, b, &vu, b == au, rng)
    } else {
        near_position(inst, &n, b, &vu, rng)
    };
    n.arms[b].insert(j, vu.clone());
    if b != au {
        n.arms[b][j] = restation(inst, &n, b, j, &vu, Some((b, j)))?;
    }
    n.arms[b].insert(j + 1, vt.clone());
    n.arms[b][j + 1] = restation(inst, &n, b, j + 1, &vt, Some((b, j + 1)))?;
    Some(n)
}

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

/// Runs `workers` local searches from `start` at once, with seeds `seed`, `seed + 1`, …,
/// each with the whole deadline and move limit, and keeps the best (on a tie the lowest
/// seed's). The first runs on this thread and reports its new best plans to `on_best`; the
/// others report theirs when they end. All stop once one reaches `stop_at`. Each search is
/// deterministic under a move limit, so the result is too, on any number of cores.
pub fn improve_all(
    search: &Search,
    start: Evaluation,
    workers: usize,
    on_best: &mut dyn FnMut(&Evaluation),
) -> (Evaluation, u64) {
    let stop = AtomicBool::new(false);
    let run = |k: usize, on: &mut dyn FnMut(&Evaluation)| {
        let mine = Search {
            seed: search.seed.wrapping_add(k as u64),
            ..*search
        };
        let out = improve(&mine, start.clone(), Some(&stop), on);
        if out.0.feasible() && out.0.schedule.makespan <= search.stop_at + 1e-9 {
            stop.store(true, Ordering::Relaxed);
        }
        out
    };
    let results: Vec<(Evaluation, u64)> = std::thread::scope(|scope| {
        let others: Vec<_> = (1..workers.max(1))
            .map(|k| scope.spawn(move || run(k, &mut |_| {})))
            .collect();
        let mut all = vec![run(0, on_best)];
        for h in others {
            // A worker that panicked leaves its share out; the others' plans stand.
            if let Ok(r) = h.join() {
                all.push(r);
            }
        }
        all
    });
    let moves = results.iter().map(|r| r.1).sum();
    let mut best: Option<Evaluation> = None;
    for (ev, _) in results {
        if best.as_ref().is_none_or(|b| ev.cost() < b.cost() - 1e-9) {
            if best.is_some() && ev.feasible() {
                on_best(&ev);
            }
            best = Some(ev);
        }
    }
    (best.unwrap_or(start), moves)
}

/// Improves `start` until the deadline (or until `stop` is set); calls `on_best` on every
/// new best feasible plan.
pub fn improve(
    search: &Search,
    start: Evaluation,
    stop: Option<&AtomicBool>,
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
    let t0 = scale * 0.002_f64.min(0.1 / inst.tasks.len().max(1) as f64);
    let begin = Instant::now();
    let span = deadline
        .saturating_duration_since(begin)
        .as_secs_f64()
        .max(1e-3);
    let mut iters = 0u64;
    let mut since_best = 0u64;
    let mut floor = Floor::default();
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
        let Some(n) = neighbour(inst, &cur.schedule.sequences, &mut rng) else {
            continue;
        };
        let limit = cur_cost + 6.0 * temp;
        // Neighbours longer on travel alone need no timing (three fifths of them over a
        // 10 s search of a 200-task board): their longest arm's busy time
        // on the metric closure (the decoder's timelines only add waits and detours home
        // to these travels). The rest are timed until an arm's free time plus what is left
        // of its sequence passes the limit.
        if floor.fill(closed, &n) > limit {
            continue;
        }
        let base = cur_trace.as_ref().map(|t| (&cur.schedule.sequences, t));
        let Ok((ev, trace)) = evaluate_floored(inst, &n, limit, base, Some(&floor)) else {
            continue;
        };
        let c = ev.cost();
        let accept =
            c <= cur_cost || rng.random_bool(((cur_cost - c) / temp).exp().clamp(0.0, 1.0));
        if accept {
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
    use std::collections::BTreeSet;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::{move_pair, move_pair_of, position_of, storage_used, swap_pairs};
    use crate::staams::{GeneratorConfig, Rule, Sequences, construct, generate};

    /// The pair move keeps every task once, puts the two tasks of a `max_gap` constraint
    /// next to each other (first before then) on an arm that can do both, and never uses
    /// a storage slot twice; the pair swap exchanges two pairs' places.
    #[test]
    fn the_pair_moves_keep_gap_pairs_together() {
        let g = generate(&GeneratorConfig {
            tasks: 40,
            seed: 3,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let inst = &g.instance;
        let pairs: Vec<(usize, usize)> = inst
            .precedences
            .iter()
            .filter(|p| p.max_gap.is_some())
            .map(|p| (p.first[0], p.then[0]))
            .collect();
        assert!(pairs.len() >= 5, "{} gap constraints", pairs.len());
        // Every task once, no storage slot twice.
        let sound = |s: &Sequences| {
            let tasks: BTreeSet<usize> = s.arms.iter().flatten().map(|v| v.task).collect();
            assert_eq!(tasks.len(), inst.tasks.len());
            assert_eq!(s.arms.iter().map(Vec::len).sum::<usize>(), inst.tasks.len());
            let slot_visits = s
                .arms
                .iter()
                .enumerate()
                .flat_map(|(a, seq)| seq.iter().map(move |v| (a, v)))
                .flat_map(|(a, v)| v.stations.iter().map(move |&st| (a, st)))
                .filter_map(|(a, st)| inst.location_of(a, st))
                .filter(|&l| inst.locations[l].storage.is_some())
                .count();
            assert_eq!(
                slot_visits,
                storage_used(inst, s, None).len(),
                "a storage slot used twice"
            );
        };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut cur = construct(inst, Rule::EarliestCompletion, None).unwrap();
        let mut moved = 0;
        for _ in 0..300 {
            let (u, t) = pairs[rng.random_range(0..pairs.len())];
            let Some(n) = move_pair_of(inst, cur.clone(), (u, t), &mut rng) else {
                continue;
            };
            moved += 1;
            sound(&n);
            let together = n.arms.iter().enumerate().any(|(a, seq)| {
                seq.windows(2).any(|w| w[0].task == u && w[1].task == t)
                    && inst.can_do(u, a)
                    && inst.can_do(t, a)
            });
            assert!(together, "tasks {u} and {t} not next to each other");
            cur = n;
        }
        assert!(moved > 100, "{moved} pair moves applied");
        // A swap of two pairs puts each task where the other pair's task was.
        let mut swapped = 0;
        for _ in 0..300 {
            let (p, q) = (
                pairs[rng.random_range(0..pairs.len())],
                pairs[rng.random_range(0..pairs.len())],
            );
            let Some(n) = swap_pairs(inst, cur.clone(), p, q) else {
                continue;
            };
            swapped += 1;
            for (x, y) in [(p.0, q.0), (p.1, q.1)] {
                assert_eq!(position_of(&n, x), position_of(&cur, y));
                assert_eq!(position_of(&n, y), position_of(&cur, x));
            }
            sound(&n);
            cur = n;
        }
        assert!(swapped > 100, "{swapped} pair swaps applied");
        // Drawn by the search: either some pair is moved or the move does not apply.
        assert!((0..50).any(|_| move_pair(inst, &cur, &mut rng).is_some()));
    }
}
