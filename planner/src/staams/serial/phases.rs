//! One arm's occupancies at the grain of its travels' timed parts.
//!
//! A split travel's parts ([`crate::staams::PartTiming`]) may each be occupied only
//! within a window of shares of the travel's duration, and the windows overlap. Cut at every
//! window's ends, a travel is a chain of *phases*: within one, the same parts may be
//! occupied. A plan is valid only where no two parts of the arms clash while their windows
//! overlap in time ([`crate::staams::validate()`]), so two phases of the arms can be under way
//! at once only where none of their parts clash. A dwell and an unsplit travel are one phase
//! of one part.

use super::bits::bits;
use crate::staams::clash::Occupancy;
use crate::staams::instance::{ArmId, Instance, StationId};

/// Window ends closer than this are one.
const EPS: f64 = 1e-12;

/// What may be occupied in a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Active {
    /// These parts (bit `k`: part `k`; a dwell and an unsplit travel have the one part 0).
    Parts(u64),
    /// A travel of more parts than a mask holds, as one phase: only where every part of it
    /// clashes with every part of the other arm's occupancy are the two never at once.
    Whole,
}

/// One arm's occupancies, numbered: `0..n` a dwell at station `s`, then the phases of each
/// travel `f → t` (`f != t`) in path order.
#[derive(Debug, Clone)]
pub(super) struct Occs {
    /// Stations.
    pub(super) n: usize,
    /// `start[f * n + t]..start[f * n + t + 1]`: the phases of travel `f → t` (none where
    /// `f == t`), numbered from `n`.
    start: Vec<usize>,
    /// Per phase: its share of the travel's duration.
    len: Vec<f64>,
    /// Per phase: what may be occupied in it.
    active: Vec<Active>,
    /// Per phase: its travel `f * n + t`.
    travel: Vec<usize>,
    /// True where some travel has more than one phase.
    pub(super) split: bool,
}

impl Occs {
    /// Arm `a`'s occupancies.
    pub(super) fn new(inst: &Instance, a: ArmId) -> Occs {
        let n = inst.arms[a].stations.len();
        let mut o = Occs {
            n,
            start: Vec::with_capacity(n * n + 1),
            len: Vec::new(),
            active: Vec::new(),
            travel: Vec::new(),
            split: false,
        };
        for k in 0..n * n {
            o.start.push(n + o.len.len());
            let (f, t) = (k / n, k % n);
            if f == t {
                continue;
            }
            let parts = inst.clash.travel_parts(a, f, t);
            if parts.len() < 2 {
                o.push(k, 1.0, Active::Parts(1));
                continue;
            }
            if parts.len() > 64 {
                o.push(k, 1.0, Active::Whole);
                continue;
            }
            let mut ends: Vec<f64> = [0.0, 1.0]
                .into_iter()
                .chain(parts.iter().flat_map(|p| [p.from, p.to]))
                .map(|x| x.clamp(0.0, 1.0))
                .collect();
            ends.sort_by(f64::total_cmp);
            ends.dedup_by(|b, a| *b - *a <= EPS);
            for w in ends.windows(2) {
                let (b0, b1) = (w[0], w[1]);
                let mask = parts
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p.from < b1 - EPS && p.to > b0 + EPS)
                    .fold(0u64, |m, (i, _)| m | 1 << i);
                o.push(k, b1 - b0, Active::Parts(mask));
            }
            o.split |= o.len.len() - (o.start[k] - n) > 1;
        }
        o.start.push(n + o.len.len());
        o
    }

    fn push(&mut self, travel: usize, len: f64, active: Active) {
        self.len.push(len);
        self.active.push(active);
        self.travel.push(travel);
    }

    /// Occupancies in all.
    pub(super) fn count(&self) -> usize {
        self.n + self.len.len()
    }

    /// The first phase of travel `f → t`, if it is one.
    pub(super) fn first(&self, f: StationId, t: StationId) -> Option<usize> {
        let k = f * self.n + t;
        (f != t && self.start[k] < self.start[k + 1]).then_some(self.start[k])
    }

    /// The travel `(f, t)` of phase `i` (an occupancy from `n` on).
    pub(super) fn travel_of(&self, i: usize) -> (StationId, StationId) {
        let k = self.travel[i - self.n];
        (k / self.n, k % self.n)
    }

    /// The share of its travel's duration phase `i` takes.
    pub(super) fn share(&self, i: usize) -> f64 {
        self.len[i - self.n]
    }

    /// The phases of travel `f → t`.
    pub(super) fn phases(&self, f: StationId, t: StationId) -> std::ops::Range<usize> {
        let k = f * self.n + t;
        self.start[k]..self.start[k + 1]
    }

    /// The occupancy `i` is a phase of.
    pub(super) fn occupancy(&self, i: usize) -> Occupancy {
        if i < self.n {
            Occupancy::Dwell(i)
        } else {
            let (f, t) = self.travel_of(i);
            Occupancy::Travel(f, t)
        }
    }

    fn active(&self, i: usize) -> Active {
        if i < self.n {
            Active::Parts(1)
        } else {
            self.active[i - self.n]
        }
    }

    /// Whether `i` is in a region (per station): a dwell at one of its stations, or a phase
    /// of a travel from or to one.
    pub(super) fn inside(&self, region: &[bool], i: usize) -> bool {
        if i < self.n {
            region[i]
        } else {
            let (f, t) = self.travel_of(i);
            region[f] || region[t]
        }
    }

    /// The occupancies that can follow `i` (itself included): a dwell's first phases out of
    /// its station; a phase's next one, or after a travel's last, the dwell at its end and
    /// the first phases on from there.
    pub(super) fn next(&self, i: usize, out: &mut Vec<usize>) {
        out.clear();
        out.push(i);
        let from = if i < self.n {
            i
        } else {
            let (_, t) = self.travel_of(i);
            let k = self.travel[i - self.n];
            if i + 1 < self.start[k + 1] {
                out.push(i + 1);
                return;
            }
            out.push(t);
            t
        };
        for t in 0..self.n {
            if let Some(p) = self.first(from, t) {
                out.push(p);
            }
        }
    }
}

/// Whether arm 0 in occupancy `i` and arm 1 in `j` can be under way at once: the whole
/// occupancies do not clash, or no part that may be occupied in one clashes with one that
/// may be in the other. The answers of the oracle are kept per pair of whole occupancies
/// and per pair of their parts (a travel's phases share them), in tables of two bits an
/// answer, not hashed: a search asks millions of times.
pub(super) struct Compat<'a> {
    inst: &'a Instance,
    /// Per arm and occupancy: its whole occupancy (`n` dwells, then `n * n` travels) and
    /// what may be occupied in it.
    of: [Vec<(usize, Occupancy, Active)>; 2],
    /// Whole occupancies of arm 1.
    wholes: usize,
    /// `whole[w0 * wholes + w1]`: the oracle's answer ([`Answers`]).
    whole: Answers,
    /// Parts per whole occupancy in `part` (the most any travel has), where that table is
    /// kept (else 0).
    parts: usize,
    /// `part[(w0 * parts + k0) * wholes * parts + w1 * parts + k1]`, as `whole`.
    part: Answers,
}

/// Answers of the oracle, two bits each: not asked yet, or asked and whether they clash.
struct Answers(Vec<u64>);

impl Answers {
    fn new(n: usize) -> Answers {
        Answers(vec![0; n.div_ceil(32)])
    }

    /// Whether `x` clashes; the first time, `ask` says.
    fn get(&mut self, x: usize, ask: impl FnOnce() -> bool) -> bool {
        let (w, s) = (x >> 5, 2 * (x & 31));
        let v = self.0[w] >> s & 3;
        if v != 0 {
            return v == 2;
        }
        let clash = ask();
        self.0[w] |= (if clash { 2 } else { 1 }) << s;
        clash
    }
}

/// The largest part table kept (answers).
const PART_TABLE: usize = 1 << 27;

impl<'a> Compat<'a> {
    /// The answers for the two arms' occupancies `occs`.
    pub(super) fn new(inst: &'a Instance, occs: &[Occs; 2]) -> Compat<'a> {
        let wholes = [0, 1].map(|a| occs[a].n + occs[a].n * occs[a].n);
        let parts = (0..2)
            .flat_map(|a| occs[a].active.iter())
            .map(|x| match x {
                Active::Parts(m) => 64 - m.leading_zeros() as usize,
                Active::Whole => 65,
            })
            .max()
            .unwrap_or(1)
            .max(1);
        let size = (wholes[0] * parts).saturating_mul(wholes[1] * parts);
        let (parts, part) = if parts <= 64 && size <= PART_TABLE {
            (parts, Answers::new(size))
        } else {
            (0, Answers::new(0))
        };
        let of = [0, 1].map(|a| {
            let o = &occs[a];
            (0..o.count())
                .map(|i| {
                    let w = if i < o.n { i } else { o.n + o.travel[i - o.n] };
                    (w, o.occupancy(i), o.active(i))
                })
                .collect()
        });
        Compat {
            inst,
            of,
            wholes: wholes[1],
            whole: Answers::new(wholes[0] * wholes[1]),
            parts,
            part,
        }
    }

    /// Whether arm 0 in `i` and arm 1 in `j` can be under way at once.
    pub(super) fn ok(&mut self, i: usize, j: usize) -> bool {
        let (w0, o0, a0) = self.of[0][i];
        let (w1, o1, a1) = self.of[1][j];
        let inst = self.inst;
        if !self
            .whole
            .get(w0 * self.wholes + w1, || inst.clashes(0, o0, o1))
        {
            return true;
        }
        match (a0, a1) {
            (Active::Parts(m0), Active::Parts(m1)) => {
                let (p, row) = (self.parts, self.wholes * self.parts);
                for k0 in bits(m0) {
                    for k1 in bits(m1) {
                        let ask = || inst.clashes_part(0, o0, k0, o1, k1);
                        let clash = if p == 0 {
                            ask()
                        } else {
                            self.part.get((w0 * p + k0) * row + w1 * p + k1, ask)
                        };
                        if clash {
                            return false;
                        }
                    }
                }
                true
            }
            _ => !inst.clashes_surely(0, o0, o1),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::staams::clash::{ClashOracle, PartTiming};
    use crate::staams::{ActionSpec, HOME, InstanceBuilder};

    /// Travels `0 → 1` of arm 0 in two parts (windows 0-60 % and 40-100 %); everything else
    /// whole. Part 1 of that travel clashes with arm 1 at its station 1, part 0 with nothing.
    struct Halves;

    const HALVES: [PartTiming; 2] = [
        PartTiming { from: 0.0, to: 0.6 },
        PartTiming { from: 0.4, to: 1.0 },
    ];

    impl ClashOracle for Halves {
        fn clash(&self, a: Occupancy, b: Occupancy) -> bool {
            a == Occupancy::Travel(HOME, 1) && b == Occupancy::Dwell(1)
        }

        fn travel_parts(&self, arm: usize, from: StationId, to: StationId) -> &[PartTiming] {
            if arm == 0 && (from, to) == (HOME, 1) {
                &HALVES
            } else {
                &[]
            }
        }

        fn clash_part(&self, a: Occupancy, ka: usize, b: Occupancy, _: usize) -> bool {
            self.clash(a, b) && ka == 1
        }
    }

    fn instance() -> Instance {
        let mut b = InstanceBuilder::new();
        let arms = [b.arm("left"), b.arm("right")];
        let l = b.location("loc_1", None);
        for a in arms {
            b.station(a, l);
        }
        b.task("o1", vec![], vec![ActionSpec::new("glue", None, vec![l])]);
        b.build(|_, _, _| 1.0, Arc::new(Halves)).unwrap()
    }

    #[test]
    fn a_split_travel_is_a_chain_of_phases_cut_at_every_window_end() {
        let inst = instance();
        let occs = [Occs::new(&inst, 0), Occs::new(&inst, 1)];
        assert!(occs[0].split && !occs[1].split);
        // Stations home and 1: dwells 0, 1; travel 0 → 1 in three phases, 1 → 0 in one.
        let out: Vec<usize> = occs[0].phases(HOME, 1).collect();
        assert_eq!(out, vec![2, 3, 4]);
        let shares: Vec<f64> = out.iter().map(|&i| occs[0].share(i)).collect();
        for (s, want) in shares.iter().zip([0.4, 0.2, 0.4]) {
            assert!((s - want).abs() < 1e-12, "{shares:?}");
        }
        assert_eq!(occs[0].phases(1, HOME).count(), 1);
        assert_eq!(occs[0].count(), 6);
        assert_eq!(occs[1].count(), 4);
        // Only part 0 may be occupied at first, both in the middle, part 1 at the end.
        assert_eq!(occs[0].active(2), Active::Parts(0b01));
        assert_eq!(occs[0].active(3), Active::Parts(0b11));
        assert_eq!(occs[0].active(4), Active::Parts(0b10));
        // A phase leads to the next; the last to the dwell at the end and the travels on.
        let mut next = Vec::new();
        occs[0].next(2, &mut next);
        assert_eq!(next, vec![2, 3]);
        occs[0].next(4, &mut next);
        assert_eq!(next, vec![4, 1, 5]);
        occs[0].next(HOME, &mut next);
        assert_eq!(next, vec![HOME, 2]);
        // Arm 1 dwelling at 1 can be there while arm 0 is on part 0 only.
        let d1 = 1;
        let mut c = Compat::new(&inst, &occs);
        for _ in 0..2 {
            // asked twice: the second answers come from the tables
            assert!(c.ok(2, d1));
            assert!(!c.ok(3, d1));
            assert!(!c.ok(4, d1));
            assert!(c.ok(5, d1));
        }
    }
}
