//! The least sum of the two arms' tours over the splits where both work: where the arms
//! take turns, their busy times add up (`staams/serial`), and exact tours bound that sum
//! better than a Held–Karp bound on the hops does (showcase 2 at cell-b, split travels:
//! 47.85 s on its best way of counting, where the Held–Karp load says 42.95 s).

use super::super::super::instance::{ArmId, HOME, Instance, TaskId};
use super::{Costs, Place, Tours, likeliest};
use std::sync::atomic::AtomicBool;

/// At most this many tasks both arms can do: the sum visits every split of them (a Gray
/// code, one task moved per step: at most 2^24 steps, a few milliseconds a million).
const SERIAL_FREE: usize = 24;

/// The narrowest serial tables worth building: a task a table leaves out counts only what
/// it adds to any tour (bench showcase 2's serial sum: 45.15 s with 18 of its 20 tasks in
/// the tables, 48.20 s with all 20).
const SERIAL_NARROWEST: usize = 12;

impl Tours {
    /// The widest tables [`Tours::serial_tables`] builds on `inst` in an estimated
    /// `seconds` ([`Tours::build_seconds`]) and `bytes`, at most every task and
    /// [`super::TOURS_UP_TO`]; `None` where even the narrowest would not fit.
    pub(in crate::staams) fn serial_width(
        inst: &Instance,
        seconds: f64,
        bytes: f64,
    ) -> Option<usize> {
        let n = inst.tasks.len();
        if inst.arms.len() != 2 || n == 0 || n > 32 {
            return None;
        }
        let widest = n.min(super::TOURS_UP_TO);
        (n.min(SERIAL_NARROWEST)..=widest)
            .rev()
            .find(|&w| Tours::work_seconds(inst, w) <= seconds && Tours::bytes(inst, w) <= bytes)
    }

    /// Both arms' tables on `costs`, at most `width` tasks in one arm's table (the
    /// likeliest on its side, as [`Tours::with_width`] takes them; the instance's own
    /// travel decides which); `None` once `stop` is set, or beyond 32 tasks (a task's
    /// predecessors are a 32-bit set).
    pub(in crate::staams) fn serial_tables(
        inst: &Instance,
        costs: &dyn Costs,
        width: usize,
        stop: &AtomicBool,
    ) -> Option<Tours> {
        let n = inst.tasks.len();
        if inst.arms.len() != 2 || n == 0 || n > 32 {
            return None;
        }
        Tours::with_costs(inst, costs, [0, 1].map(|a| likeliest(inst, a, width)), stop)
    }

    /// The least over the splits of every task between the arms, each arm with at least
    /// one, of the two arms' tours from home through their parts and home (each table's
    /// entry plus what a task it leaves out adds to a tour from a station). Infinite where
    /// no split is feasible; `None` beyond [`SERIAL_FREE`] tasks that both arms can do.
    /// Each split also adds `extra(arm)` (`arm[t]`: the arm of task `t`; never negative,
    /// read only for a split below the best so far).
    pub(in crate::staams) fn serial_sum(&self, extra: &dyn Fn(&[ArmId]) -> f64) -> Option<f64> {
        let (Some(g0), Some(g1)) = (self.arms[0].column(HOME), self.arms[1].column(HOME)) else {
            return Some(f64::INFINITY);
        };
        let g = [g0, g1];
        let doable = |t: TaskId, a: ArmId| {
            self.places[t].bit[a] != 0 || self.places[t].gextra[a].is_finite()
        };
        // Each task's side: forced where one arm alone can do it. The tasks some table
        // leaves out are numbered for `Parts::loose`; `solo[a][i]` is what the tour of an
        // arm with no tabled task adds at least for loose task `i` over its `gextra`, were
        // `i` its only task left out.
        let mut free: Vec<TaskId> = Vec::new();
        let mut loose_bit = vec![0u32; self.places.len()];
        let mut solo: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (t, (place, lb)) in self.places.iter().zip(loose_bit.iter_mut()).enumerate() {
            if (0..2).any(|a| place.bit[a] == 0) && solo[0].len() < 32 {
                *lb = 1 << solo[0].len();
                for (a, s) in solo.iter_mut().enumerate() {
                    let x = self.arms[a].alone[t] - place.gextra[a];
                    s.push(if place.bit[a] == 0 && x.is_finite() {
                        x.max(0.0)
                    } else {
                        0.0
                    });
                }
            }
        }
        let mut base = Parts::default();
        for (t, (place, &lb)) in self.places.iter().zip(&loose_bit).enumerate() {
            match (doable(t, 0), doable(t, 1)) {
                (true, true) => free.push(t),
                (true, false) => base.put(place, lb, 0),
                (false, true) => base.put(place, lb, 1),
                (false, false) => return Some(f64::INFINITY),
            }
        }
        if free.len() > SERIAL_FREE {
            return None;
        }
        let solo = [solo[0].as_slice(), solo[1].as_slice()];
        // A split: bit i set where free task i is on arm 0.
        let mut arms: Vec<ArmId> = (0..self.places.len())
            .map(|t| usize::from(!doable(t, 0)))
            .collect();
        let mut with_extra = |side: u64, v: f64| -> f64 {
            for (i, &t) in free.iter().enumerate() {
                arms[t] = usize::from(side >> i & 1 == 0);
            }
            v + extra(&arms)
        };
        let whole = |side: u64| -> f64 {
            let mut parts = base;
            for (i, &t) in free.iter().enumerate() {
                parts.put(
                    &self.places[t],
                    loose_bit[t],
                    usize::from(side >> i & 1 == 0),
                );
            }
            parts.sum(&g, &solo)
        };
        // Gray code from every free task on arm 1: one task changes arms per step. The
        // running extras drift by rounding, so the best split is worked out whole again
        // (its sum is then within a rounding of the least one: less a hair).
        let mut parts = base;
        for &t in &free {
            parts.put(&self.places[t], loose_bit[t], 1);
        }
        let mut side = 0u64;
        let first = parts.sum(&g, &solo);
        let mut best = (with_extra(side, first), side);
        for step in 1u64..1 << free.len() {
            let i = step.trailing_zeros() as usize;
            let (p, l) = (&self.places[free[i]], loose_bit[free[i]]);
            let to = usize::from(side >> i & 1 == 1);
            side ^= 1 << i;
            parts.take(p, l, 1 - to);
            parts.put(p, l, to);
            // (what the turns add is never negative: only a split below the best so far
            // needs it)
            let v = parts.sum(&g, &solo);
            if v < best.0 {
                let v = with_extra(side, v);
                if v < best.0 {
                    best = (v, side);
                }
            }
        }
        Some(if best.0.is_finite() {
            let w = whole(best.1);
            with_extra(best.1, w) - 1e-9
        } else {
            f64::INFINITY
        })
    }
}

/// Both arms' parts of a split: each table's set, what the tasks it leaves out add, how
/// many tasks the arm has, and which of the tasks some table leaves out it has (bits of
/// [`Tours::serial_sum`]'s numbering).
#[derive(Debug, Clone, Copy, Default)]
struct Parts {
    set: [usize; 2],
    extra: [f64; 2],
    count: [usize; 2],
    loose: [u32; 2],
}

impl Parts {
    /// Task `p` (`loose`: its bit among the tasks some table leaves out, or 0) on arm `a`.
    fn put(&mut self, p: &Place, loose: u32, a: ArmId) {
        self.set[a] |= p.bit[a];
        self.extra[a] += p.gextra[a];
        self.count[a] += 1;
        self.loose[a] |= loose;
    }

    /// Task `p`, on arm `a`, off it.
    fn take(&mut self, p: &Place, loose: u32, a: ArmId) {
        self.set[a] &= !p.bit[a];
        self.extra[a] -= p.gextra[a];
        self.count[a] -= 1;
        self.loose[a] &= !loose;
    }

    /// The two arms' tours from home (`g`: each table's home column), infinite where an
    /// arm has no task (both work in this case). An arm with tasks but none of its table
    /// makes a tour of one of them alone, which the others add their `gextra` to: the
    /// table's empty set (0) plus the `gextra`s, plus the most a loose task's own tour adds
    /// over its `gextra` (`solo[a]`).
    fn sum(&self, g: &[&[f64]; 2], solo: &[&[f64]; 2]) -> f64 {
        if self.count.contains(&0) {
            return f64::INFINITY;
        }
        let lone = |a: usize| -> f64 {
            if self.set[a] != 0 {
                return 0.0;
            }
            let mut bits = self.loose[a];
            let mut most: f64 = 0.0;
            while bits != 0 {
                most = most.max(solo[a][bits.trailing_zeros() as usize]);
                bits &= bits - 1;
            }
            most
        };
        g[0][self.set[0]] + self.extra[0] + lone(0) + g[1][self.set[1]] + self.extra[1] + lone(1)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::super::super::super::instance::StationId;
    use super::*;
    use crate::staams::{GeneratorConfig, generate};

    /// The instance's travels scaled by one factor (still metric) and each station's
    /// actions by a share of their own, as a serial way counts them.
    struct Scaled<'a> {
        inst: &'a Instance,
        travel: f64,
        dwell: [Vec<f64>; 2],
    }

    impl Costs for Scaled<'_> {
        fn travel(&self, a: ArmId, p: StationId, q: StationId) -> f64 {
            self.travel * self.inst.arms[a].travel(p, q)
        }

        fn duration(&self, t: TaskId, k: usize, a: ArmId, s: StationId) -> f64 {
            self.dwell[a][s] * self.inst.duration(t, k)
        }
    }

    /// On generated boards (far corners one arm's alone, bolts, orderings): with full
    /// tables the Gray code's sum is the least over every split where both arms have a
    /// task of the two tables' tours from home; with narrow ones it is at least that least
    /// on the narrow tables (each with what its tasks left out add) and at most the exact
    /// one, above it where an arm with no tabled task makes a tour of a left-out one alone.
    #[test]
    fn the_serial_sum_is_the_least_over_every_split_where_both_work() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut forced, mut alone) = (0, 0);
        for seed in 0..12u64 {
            let n = 5 + seed as usize % 4;
            let g = generate(&GeneratorConfig {
                tasks: n,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let closed = g.instance.metric_closure();
            let n = closed.tasks.len();
            forced += (0..n)
                .filter(|&t| closed.capable_arms(t).len() == 1)
                .count();
            let costs = Scaled {
                inst: &closed,
                travel: [0.5, 1.0][rng.random_range(0..2)],
                dwell: [0, 1].map(|a| {
                    (0..closed.arms[a].stations.len())
                        .map(|_| [0.0, 0.5, 1.0][rng.random_range(0..3)])
                        .collect()
                }),
            };
            let all = (1usize << n) - 1;
            let least = |t: &Tours| {
                (1..all)
                    .map(|x| t.arm(0, x, HOME).0 + t.arm(1, all ^ x, HOME).0)
                    .fold(f64::INFINITY, f64::min)
            };
            let full = Tours::serial_tables(&closed, &costs, n, &AtomicBool::new(false)).unwrap();
            let exact = least(&full);
            let got = full.serial_sum(&|_| 0.0).unwrap();
            assert!(
                (got - exact).abs() < 1e-6 || (got.is_infinite() && exact.is_infinite()),
                "seed {seed}, full tables: {got} against {exact}"
            );
            for width in [n - 3, n - 2] {
                let t =
                    Tours::serial_tables(&closed, &costs, width, &AtomicBool::new(false)).unwrap();
                let narrow = least(&t);
                let got = t.serial_sum(&|_| 0.0).unwrap();
                assert!(
                    got >= narrow - 1e-6 && (got <= exact + 1e-6 || exact.is_infinite()),
                    "seed {seed} width {width}: {got} against {narrow} and the exact {exact}"
                );
                alone += usize::from(got > narrow + 1e-6);
            }
        }
        assert!(alone > 0, "no narrow sum gained from a task's tour alone");
        assert!(forced > 0, "no board had a task only one arm can do");
    }
}
