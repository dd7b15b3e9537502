//! The local search's moves: relocate (also to the other arm), swap, reverse a run, move a
//! block, change a station, and moves that keep a `max_gap` constraint's two tasks together.
//! Each edits the current decisions in place ([`Work`]), so that a dropped neighbour costs
//! an undo of the few visits it touched instead of a copy of the plan.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::edit::Work;
#[cfg(test)]
use super::greedy::LocationSet;
use super::instance::{ArmId, HOME, Instance};
use super::schedule::{Sequences, Visit};

/// The storage slots `seqs` use, and whether none is used twice.
#[cfg(test)]
pub(super) fn storage_used(inst: &Instance, seqs: &Sequences) -> (LocationSet, bool) {
    let mut used = LocationSet::default();
    let mut unique = true;
    for (a, seq) in seqs.arms.iter().enumerate() {
        for v in seq {
            for &s in &v.stations {
                if let Some(l) = inst.location_of(a, s)
                    && inst.locations[l].storage.is_some()
                {
                    unique &= !used.contains(l);
                    used.insert(l);
                }
            }
        }
    }
    (used, unique)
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

/// One random neighbour of `s` (None when the move does not apply): a copy with
/// [`neighbour_in_place`] applied.
#[cfg(test)]
pub(super) fn neighbour(inst: &Instance, s: &Sequences, rng: &mut ChaCha8Rng) -> Option<Sequences> {
    let mut w = Work::new(inst, s.clone());
    neighbour_in_place(inst, &mut w, rng).then(|| w.seqs().clone())
}

/// Applies one random move to `w` (which has no edits yet), leaving its undo in `w`'s log;
/// false, with `w` as it was, when the move does not apply.
pub(super) fn neighbour_in_place(inst: &Instance, w: &mut Work, rng: &mut ChaCha8Rng) -> bool {
    debug_assert!(!w.edited());
    if w.seqs().arms.iter().all(Vec::is_empty) {
        return false;
    }
    // A fifth of the moves (where there are `max_gap` constraints) keep a gap's two tasks
    // together: move them side by side, or swap them with another gap's two. 200-task
    // boards with 10 s gaps, 10 s: 275.6 s against 278.7 s with neither (boards 1-3 x
    // seeds 0-1, better on all six); 100 tasks -0.9 s, 50 tasks -0.3 s (three boards).
    if rng.random_bool(0.2) {
        if move_pair(inst, w, rng).is_some() {
            return true;
        }
        w.undo();
    }
    if one_move(inst, w, rng).is_some() {
        return true;
    }
    w.undo();
    false
}

/// A visit drawn uniformly over both arms.
fn pick(w: &Work, rng: &mut ChaCha8Rng) -> (ArmId, usize) {
    let arms = &w.seqs().arms;
    let total: usize = arms.iter().map(Vec::len).sum();
    let mut k = rng.random_range(0..total);
    for (a, seq) in arms.iter().enumerate() {
        if k < seq.len() {
            return (a, k);
        }
        k -= seq.len();
    }
    (0, 0)
}

/// One of the plain moves; `None` when it does not apply (its edits so far are in `w`'s
/// log, for the caller to undo).
fn one_move(inst: &Instance, w: &mut Work, rng: &mut ChaCha8Rng) -> Option<()> {
    let na = w.seqs().arms.len();
    match rng.random_range(0..10) {
        0..=3 => {
            // Relocate, possibly to the other arm.
            let (a, i) = pick(w, rng);
            let v = w.remove(a, i);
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
            let s = w.seqs();
            let j = match rng.random_range(0..10) {
                k if k < cheapest => cheap_position(inst, s, b, &v, a == b, rng),
                0..=7 => near_position(inst, s, b, &v, rng),
                _ => rng.random_range(0..=s.arms[b].len()),
            };
            w.insert(b, j, v);
            if b != a || rng.random_bool(0.3) {
                w.free(inst, b, j, a);
                w.restation(inst, b, j)?;
            }
        }
        4..=5 => {
            // Swap two visits.
            let (a, i) = pick(w, rng);
            let (b, j) = pick(w, rng);
            if (a, i) == (b, j) {
                return None;
            }
            if a == b {
                w.exchange((a, i), (b, j));
            } else {
                let arms = &w.seqs().arms;
                if !inst.can_do(arms[a][i].task, b) || !inst.can_do(arms[b][j].task, a) {
                    return None;
                }
                swap_across(inst, w, (a, i), (b, j))?;
            }
        }
        6..=7 => {
            // Reverse a run on one arm.
            let (a, i) = pick(w, rng);
            let len = w.seqs().arms[a].len();
            let j = if rng.random_bool(0.8) {
                (i + rng.random_range(1..=8)).min(len - 1)
            } else {
                rng.random_range(0..len)
            };
            let (lo, hi) = (i.min(j), i.max(j));
            if hi == lo {
                return None;
            }
            w.reverse(a, lo, hi);
        }
        8 => {
            // Move a block of 2-3 within an arm.
            let (a, i) = pick(w, rng);
            let len = w.seqs().arms[a].len();
            let k = rng.random_range(2..=3).min(len - i);
            if k < 2 {
                return None;
            }
            let block: smallvec::SmallVec<[Visit; 3]> = (0..k).map(|_| w.remove(a, i)).collect();
            let j = rng.random_range(0..=w.seqs().arms[a].len());
            for (o, v) in block.into_iter().enumerate() {
                w.insert(a, j + o, v);
            }
        }
        _ => {
            // Change one action's station.
            let (a, i) = pick(w, rng);
            let v = &w.seqs().arms[a][i];
            let k = rng.random_range(0..v.stations.len().max(1));
            let cands = inst.stations(v.task, a, k);
            if cands.len() < 2 {
                return None;
            }
            let st = cands[rng.random_range(0..cands.len())];
            w.set_station(inst, a, i, k, st)?;
        }
    }
    Some(())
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
fn move_pair(inst: &Instance, w: &mut Work, rng: &mut ChaCha8Rng) -> Option<()> {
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
        return swap_pairs(inst, w, pair, other);
    }
    move_pair_of(inst, w, pair, rng)
}

/// Swaps two `max_gap` pairs' tasks in place (`u1` with `u2`, `t1` with `t2`, each
/// re-stationed from its new predecessor): both routes keep their shape, and each gap's
/// two tasks stay as close in the sequences as the other gap's were.
fn swap_pairs(
    inst: &Instance,
    w: &mut Work,
    (u1, t1): (usize, usize),
    (u2, t2): (usize, usize),
) -> Option<()> {
    if u1 == u2 || t1 == t2 || u1 == t2 || u2 == t1 {
        return None;
    }
    for (x, y) in [(u1, u2), (t1, t2)] {
        let (ax, ix) = position_of(w.seqs(), x)?;
        let (ay, iy) = position_of(w.seqs(), y)?;
        if !inst.can_do(x, ay) || !inst.can_do(y, ax) {
            return None;
        }
        swap_across(inst, w, (ax, ix), (ay, iy))?;
    }
    Some(())
}

/// Swaps two visits and re-stations both from their new predecessors; each may take the
/// other's storage slot (both give theirs back first).
fn swap_across(
    inst: &Instance,
    w: &mut Work,
    (a, i): (ArmId, usize),
    (b, j): (ArmId, usize),
) -> Option<()> {
    w.exchange((a, i), (b, j));
    w.free(inst, a, i, b);
    w.free(inst, b, j, a);
    w.restation(inst, a, i)?;
    w.restation(inst, b, j)
}

/// Moves task `u`, with `t` right after it, to a position on either arm.
fn move_pair_of(
    inst: &Instance,
    w: &mut Work,
    (u, t): (usize, usize),
    rng: &mut ChaCha8Rng,
) -> Option<()> {
    // Both give back their storage slots while they are out.
    let (au, iu) = position_of(w.seqs(), u)?;
    w.free(inst, au, iu, au);
    let vu = w.remove(au, iu);
    let (at, it) = position_of(w.seqs(), t)?;
    w.free(inst, at, it, at);
    let vt = w.remove(at, it);
    let b = if w.seqs().arms.len() == 2 && rng.random_bool(0.5) {
        1 - au
    } else {
        au
    };
    if !inst.can_do(u, b) || !inst.can_do(t, b) {
        return None;
    }
    let j = if rng.random_bool(0.5) {
        cheap_position(inst, w.seqs(), b, &vu, b == au, rng)
    } else {
        near_position(inst, w.seqs(), b, &vu, rng)
    };
    w.insert(b, j, vu);
    if b != au {
        w.restation(inst, b, j)?;
    } else {
        w.take(inst, b, j);
    }
    w.insert(b, j + 1, vt);
    w.restation(inst, b, j + 1)?;
    Some(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::collections::BTreeSet;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::{move_pair, move_pair_of, position_of, storage_used, swap_pairs};
    use crate::staams::edit::Work;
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
            let (used, unique) = storage_used(inst, s);
            assert!(unique, "a storage slot used twice");
            assert_eq!(slot_visits, used.len());
        };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut cur = construct(inst, Rule::EarliestCompletion, None).unwrap();
        let mut moved = 0;
        for _ in 0..300 {
            let (u, t) = pairs[rng.random_range(0..pairs.len())];
            let mut w = Work::new(inst, cur.clone());
            if move_pair_of(inst, &mut w, (u, t), &mut rng).is_none() {
                continue;
            }
            let n = w.seqs().clone();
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
            let mut w = Work::new(inst, cur.clone());
            if swap_pairs(inst, &mut w, p, q).is_none() {
                continue;
            }
            let n = w.seqs().clone();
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
        assert!((0..50).any(|_| {
            let mut w = Work::new(inst, cur.clone());
            move_pair(inst, &mut w, &mut rng).is_some()
        }));
    }
}
