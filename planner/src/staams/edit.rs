//! The local search's current decisions, edited in place by a move and put back by an
//! undo log when the move is dropped: a move touches a few visits, where a copy of the
//! plan per move (200 tasks: a fifth of the search's time) touched all of them. The edits
//! also keep the set of used storage slots, which a move that re-stations a visit needs.

use super::greedy::{LocationSet, pick_stations};
use super::instance::{ArmId, HOME, Instance, LocationId, StationId};
use super::schedule::{Sequences, Visit};

/// What undoes one edit.
#[derive(Debug, Clone)]
enum Undo {
    /// A visit was inserted here: remove it.
    Inserted(ArmId, usize),
    /// This visit was removed from here (its stations on the arm it was on): put it back.
    Removed(ArmId, usize, Visit),
    /// Two visits changed places.
    Exchanged((ArmId, usize), (ArmId, usize)),
    /// A run was reversed.
    Reversed(ArmId, usize, usize),
    /// These slots were given back: take them again.
    Freed(SlotList),
    /// These slots were taken: give them back.
    Took(SlotList),
    /// The visit here had these stations; the slots it took and freed.
    Restationed {
        at: (ArmId, usize),
        old: Visit,
        took: SlotList,
        freed: SlotList,
    },
}

/// The storage slots of one visit.
type SlotList = smallvec::SmallVec<[LocationId; 2]>;

/// Decisions under edit: the sequences, the storage slots they use, and the undo log of
/// the edits since the last [`Work::commit`].
#[derive(Debug, Clone)]
pub(super) struct Work {
    seqs: Sequences,
    used: LocationSet,
    log: Vec<Undo>,
    /// Per arm, what the edits since the last commit can have changed.
    spans: Vec<Span>,
}

/// Where an arm's sequence can differ from before its edits: visits before `lo` are the
/// same, and so are the last `keep` (counted from the end, whatever the new length).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Span {
    /// The first visit that can differ.
    pub lo: usize,
    /// How many visits at the end are the same.
    pub keep: usize,
}

impl Span {
    /// No edit.
    pub(super) const SAME: Span = Span {
        lo: usize::MAX,
        keep: usize::MAX,
    };

    /// Also changed: the visit `i` of an arm of `len` visits (the visits after it are
    /// the same and keep their distance from the end).
    fn touch(&mut self, i: usize, len: usize) {
        self.lo = self.lo.min(i);
        self.keep = self.keep.min(len.saturating_sub(i + 1));
    }
}

/// The storage slots among `stations` of arm `a`.
fn slots(inst: &Instance, a: ArmId, stations: &[StationId]) -> SlotList {
    stations
        .iter()
        .filter_map(|&s| inst.location_of(a, s))
        .filter(|&l| inst.locations[l].storage.is_some())
        .collect()
}

impl Work {
    /// Starts editing `seqs` (every visit stationed on its own arm).
    pub(super) fn new(inst: &Instance, seqs: Sequences) -> Work {
        let mut used = LocationSet::default();
        for (a, seq) in seqs.arms.iter().enumerate() {
            for v in seq {
                for l in slots(inst, a, &v.stations) {
                    used.insert(l);
                }
            }
        }
        let spans = vec![Span::SAME; seqs.arms.len()];
        Work {
            seqs,
            used,
            log: Vec::new(),
            spans,
        }
    }

    /// The decisions as edited.
    pub(super) fn seqs(&self) -> &Sequences {
        &self.seqs
    }

    /// The storage slots in use.
    #[cfg(test)]
    pub(super) fn used(&self) -> &LocationSet {
        &self.used
    }

    /// Per arm, where the edits since the last commit can have changed its sequence.
    pub(super) fn spans(&self) -> &[Span] {
        &self.spans
    }

    /// Keeps the edits so far.
    pub(super) fn commit(&mut self) {
        self.log.clear();
        self.spans.fill(Span::SAME);
    }

    /// Takes back the edits since the last commit, latest first.
    pub(super) fn undo(&mut self) {
        self.spans.fill(Span::SAME);
        while let Some(u) = self.log.pop() {
            match u {
                Undo::Inserted(a, i) => {
                    self.seqs.arms[a].remove(i);
                }
                Undo::Removed(a, i, v) => self.seqs.arms[a].insert(i, v),
                Undo::Exchanged(x, y) => self.exchange_raw(x, y),
                Undo::Reversed(a, lo, hi) => self.seqs.arms[a][lo..=hi].reverse(),
                Undo::Freed(freed) => {
                    for l in freed {
                        self.used.insert(l);
                    }
                }
                Undo::Took(took) => {
                    for l in took {
                        self.used.remove(l);
                    }
                }
                Undo::Restationed {
                    at: (a, i),
                    old,
                    took,
                    freed,
                } => {
                    for l in took {
                        self.used.remove(l);
                    }
                    for l in freed {
                        self.used.insert(l);
                    }
                    self.seqs.arms[a][i] = old;
                }
            }
        }
    }

    /// Whether there are edits to undo.
    pub(super) fn edited(&self) -> bool {
        !self.log.is_empty()
    }

    /// Removes arm `a`'s visit `i` (to be put back elsewhere before the move ends); its
    /// storage slots stay as they are ([`Work::free`] gives them back).
    pub(super) fn remove(&mut self, a: ArmId, i: usize) -> Visit {
        let v = self.seqs.arms[a].remove(i);
        self.log.push(Undo::Removed(a, i, v.clone()));
        // What came after the removed visit is the same, from `i` on.
        let len = self.seqs.arms[a].len();
        self.spans[a].lo = self.spans[a].lo.min(i);
        self.spans[a].keep = self.spans[a].keep.min(len - i);
        v
    }

    /// Inserts `v` as arm `a`'s visit `i`.
    pub(super) fn insert(&mut self, a: ArmId, i: usize, v: Visit) {
        self.seqs.arms[a].insert(i, v);
        self.log.push(Undo::Inserted(a, i));
        self.spans[a].touch(i, self.seqs.arms[a].len());
    }

    fn exchange_raw(&mut self, (a, i): (ArmId, usize), (b, j): (ArmId, usize)) {
        if a == b {
            self.seqs.arms[a].swap(i, j);
        } else {
            let (lo, hi) = self.seqs.arms.split_at_mut(a.max(b));
            let (x, y) = if a < b {
                (&mut lo[a][i], &mut hi[0][j])
            } else {
                (&mut hi[0][i], &mut lo[b][j])
            };
            std::mem::swap(x, y);
        }
    }

    /// Swaps arm `a`'s visit `i` with arm `b`'s visit `j` (a visit that changes arms keeps
    /// its stations until it is re-stationed).
    pub(super) fn exchange(&mut self, x: (ArmId, usize), y: (ArmId, usize)) {
        self.exchange_raw(x, y);
        self.log.push(Undo::Exchanged(x, y));
        for (a, i) in [x, y] {
            self.spans[a].touch(i, self.seqs.arms[a].len());
        }
    }

    /// Reverses arm `a`'s visits `lo..=hi`.
    pub(super) fn reverse(&mut self, a: ArmId, lo: usize, hi: usize) {
        self.seqs.arms[a][lo..=hi].reverse();
        self.log.push(Undo::Reversed(a, lo, hi));
        let len = self.seqs.arms[a].len();
        self.spans[a].touch(lo, len);
        self.spans[a].touch(hi, len);
    }

    /// Gives back the storage slots of arm `a`'s visit `i`, whose stations are arm
    /// `from`'s, before it is re-stationed (or its slots taken again).
    pub(super) fn free(&mut self, inst: &Instance, a: ArmId, i: usize, from: ArmId) {
        let freed = slots(inst, from, &self.seqs.arms[a][i].stations);
        for &l in &freed {
            self.used.remove(l);
        }
        self.log.push(Undo::Freed(freed));
    }

    /// Takes the storage slots of arm `a`'s visit `i` (given back by [`Work::free`]) again.
    pub(super) fn take(&mut self, inst: &Instance, a: ArmId, i: usize) {
        let took = slots(inst, a, &self.seqs.arms[a][i].stations);
        for &l in &took {
            self.used.insert(l);
        }
        self.log.push(Undo::Took(took));
    }

    /// Gives arm `a`'s visit `i`, whose slots are free ([`Work::free`]), the stations
    /// nearest its predecessor's last station, in free storage slots. `None` (and no
    /// change) when some action has no free station.
    pub(super) fn restation(&mut self, inst: &Instance, a: ArmId, i: usize) -> Option<()> {
        let prev = if i == 0 {
            HOME
        } else {
            *self.seqs.arms[a][i - 1].stations.last()?
        };
        let v = &self.seqs.arms[a][i];
        let (stations, _) = pick_stations(inst, v.task, a, prev, &self.used)?;
        let new = Visit {
            task: v.task,
            stations,
        };
        self.set(inst, a, i, new, SlotList::new());
        Some(())
    }

    /// Sets action `k` of arm `a`'s visit `i` to station `s`, unless `s` is a storage slot
    /// in use (by another visit or another action of this one): then `None`, no change.
    pub(super) fn set_station(
        &mut self,
        inst: &Instance,
        a: ArmId,
        i: usize,
        k: usize,
        s: StationId,
    ) -> Option<()> {
        let v = &self.seqs.arms[a][i];
        let old = *v.stations.get(k)?;
        if let Some(l) = inst.location_of(a, s)
            && inst.locations[l].storage.is_some()
            && self.used.contains(l)
            && inst.location_of(a, old) != Some(l)
        {
            return None;
        }
        let freed = slots(inst, a, &v.stations);
        for &l in &freed {
            self.used.remove(l);
        }
        let mut new = v.clone();
        new.stations[k] = s;
        self.set(inst, a, i, new, freed);
        Some(())
    }

    /// Replaces arm `a`'s visit `i` by `new` (stationed on `a`); the old visit's slots
    /// are given back, those given back here `freed`.
    fn set(&mut self, inst: &Instance, a: ArmId, i: usize, new: Visit, freed: SlotList) {
        let took = slots(inst, a, &new.stations);
        for &l in &took {
            self.used.insert(l);
        }
        let old = std::mem::replace(&mut self.seqs.arms[a][i], new);
        self.spans[a].touch(i, self.seqs.arms[a].len());
        self.log.push(Undo::Restationed {
            at: (a, i),
            old,
            took,
            freed,
        });
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::Work;
    use crate::staams::moves::{neighbour_in_place, storage_used};
    use crate::staams::{GeneratorConfig, Rule, construct, generate};

    /// Along a seeded walk of moves, each taken or undone at random: an undo gives back
    /// exactly the decisions and used slots from before the move, and the kept slot set is
    /// always that of the decisions (each slot used once).
    #[test]
    fn undone_moves_leave_nothing_behind_and_the_slot_set_stays_true() {
        let g = generate(&GeneratorConfig {
            tasks: 60,
            seed: 5,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let inst = &g.instance;
        let start = construct(inst, Rule::EarliestCompletion, None).unwrap();
        let mut work = Work::new(inst, start);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut applied, mut undone) = (0, 0);
        for step in 0..5000 {
            let before = work.seqs().clone();
            let used_before = work.used().clone();
            if !neighbour_in_place(inst, &mut work, &mut rng) {
                assert!(!work.edited());
                assert_eq!(work.seqs(), &before, "a move that did not apply left edits");
                continue;
            }
            applied += 1;
            for (a, (old, new)) in before.arms.iter().zip(&work.seqs().arms).enumerate() {
                let span = work.spans()[a];
                let lo = span.lo.min(old.len()).min(new.len());
                assert_eq!(old[..lo], new[..lo], "step {step} arm {a}: before {lo}");
                let keep = span.keep.min(old.len() - lo).min(new.len() - lo);
                assert_eq!(
                    old[old.len() - keep..],
                    new[new.len() - keep..],
                    "step {step} arm {a}: the last {keep}"
                );
                if old == new {
                    continue;
                }
                assert!(
                    span.lo < usize::MAX,
                    "step {step} arm {a}: a change not spanned"
                );
            }
            let (truth, unique) = storage_used(inst, work.seqs());
            assert!(unique, "step {step}: a storage slot used twice");
            assert_eq!(work.used(), &truth, "step {step}: slot set out of step");
            if step % 3 == 0 {
                work.undo();
                undone += 1;
                assert_eq!(work.seqs(), &before, "step {step}: undo");
                assert_eq!(work.used(), &used_before, "step {step}: undo of the slots");
            } else {
                work.commit();
            }
        }
        assert!(
            applied > 3000 && undone > 1000,
            "{applied} applied, {undone} undone"
        );
    }
}
