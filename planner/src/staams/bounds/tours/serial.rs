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
    pub(in crate::staams) fn serial_sum(&self) -> Option<f64> {
        let (Some(g0), Some(g1)) = (self.arms[0].column(HOME), self.arms[1].column(HOME)) else {
            return Some(f64::INFINITY);
        };
        let g = [g0, g1];
        let doable = |t: TaskId, a: ArmId| {
            self.places[t].bit[a] != 0 || self.places[t].gextra[a].is_finite()
        };
        // Each task's side: forced where one arm alone can do it.
        let mut free: Vec<TaskId> = Vec::new();
        let mut base = Parts::default();
        for t in 0..self.places.len() {
            match (doable(t, 0), doable(t, 1)) {
                (true, true) => free.push(t),
                (true, false) => base.put(&self.places[t], 0),
                (false, true) => base.put(&self.places[t], 1),
                (false, false) => return Some(f64::INFINITY),
            }
        }
        if free.len() > SERIAL_FREE {
            return None;
        }
        // A split: bit i set where free task i is on arm 0.
        let whole = |side: u64| -> f64 {
            let mut parts = base;
            for (i, &t) in free.iter().enumerate() {
                parts.put(&self.places[t], usize::from(side >> i & 1 == 0));
            }
            parts.sum(&g)
        };
        // Gray code from every free task on arm 1: one task changes arms per step. The
        // running extras drift by rounding, so the best split is worked out whole again
        // (its sum is then within a rounding of the least one: less a hair).
        let mut parts = base;
        for &t in &free {
            parts.put(&self.places[t], 1);
        }
        let mut side = 0u64;
        let mut best = (parts.sum(&g), side);
        for step in 1u64..1 << free.len() {
            let i = step.trailing_zeros() as usize;
            let p = &self.places[free[i]];
            let to = usize::from(side >> i & 1 == 1);
            side ^= 1 << i;
            parts.take(p, 1 - to);
            parts.put(p, to);
            let v = parts.sum(&g);
            if v < best.0 {
                best = (v, side);
            }
        }
        Some(if best.0.is_finite() {
            whole(best.1) - 1e-9
        } else {
            f64::INFINITY
        })
    }
}

/// Both arms' parts of a split: each table's set, what the tasks it leaves out add, and
/// how many tasks the arm has.
#[derive(Debug, Clone, Copy, Default)]
struct Parts {
    set: [usize; 2],
    extra: [f64; 2],
    count: [usize; 2],
}

impl Parts {
    /// Task `p` on arm `a`.
    fn put(&mut self, p: &Place, a: ArmId) {
        self.set[a] |= p.bit[a];
        self.extra[a] += p.gextra[a];
        self.count[a] += 1;
    }

    /// Task `p`, on arm `a`, off it.
    fn take(&mut self, p: &Place, a: ArmId) {
        self.set[a] &= !p.bit[a];
        self.extra[a] -= p.gextra[a];
        self.count[a] -= 1;
    }

    /// The two arms' tours from home (`g`: each table's home column), infinite where an
    /// arm has no task (both work in this case).
    fn sum(&self, g: &[&[f64]; 2]) -> f64 {
        if self.count.contains(&0) {
            return f64::INFINITY;
        }
        g[0][self.set[0]] + self.extra[0] + g[1][self.set[1]] + self.extra[1]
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

    /// On generated boards (far corners one arm's alone, bolts, orderings), full and
    /// narrow tables, the Gray code's sum is the least over every split where both arms
    /// have a task of the two tables' tours from home.
    #[test]
    fn the_serial_sum_is_the_least_over_every_split_where_both_work() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut forced = 0;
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
            for width in [n - 2, n] {
                let t =
                    Tours::serial_tables(&closed, &costs, width, &AtomicBool::new(false)).unwrap();
                let all = (1usize << n) - 1;
                let every = (1..all)
                    .map(|x| t.arm(0, x, HOME).0 + t.arm(1, all ^ x, HOME).0)
                    .fold(f64::INFINITY, f64::min);
                let got = t.serial_sum().unwrap();
                assert!(
                    (got - every).abs() < 1e-6 || (got.is_infinite() && every.is_infinite()),
                    "seed {seed} width {width}: {got} against {every}"
                );
            }
        }
        assert!(forced > 0, "no board had a task only one arm can do");
    }
}
