//! Clash queries of an [`Instance`]: whole occupancies, and the timed parts of split
//! travels ([`super::clash::PartTiming`]) with when each may be occupied.

use super::clash::Occupancy;
use super::instance::{ArmId, Instance};

/// The timed parts of an occupancy ([`Instance::windows`]): `(part, from, to)`.
pub type Windows = smallvec::SmallVec<[(usize, f64, f64); 4]>;

impl Instance {
    /// Whether the two arms' simultaneous occupancies clash (`a` is arm `arm_a`'s).
    pub fn clashes(&self, arm_a: ArmId, a: Occupancy, b: Occupancy) -> bool {
        if self.arms.len() < 2 {
            return false;
        }
        let (a0, a1) = if arm_a == 0 { (a, b) } else { (b, a) };
        self.memo.clash(a0, a1, || self.clash.clash(a0, a1))
    }

    /// Whether part `ka` of arm `arm_a`'s occupancy `a` and part `kb` of the other arm's
    /// `b` clash (see [`Instance::windows`] for the parts).
    pub fn clashes_part(
        &self,
        arm_a: ArmId,
        a: Occupancy,
        ka: usize,
        b: Occupancy,
        kb: usize,
    ) -> bool {
        if self.arms.len() < 2 {
            return false;
        }
        if arm_a == 0 {
            self.clash.clash_part(a, ka, b, kb)
        } else {
            self.clash.clash_part(b, kb, a, ka)
        }
    }

    /// The parts of arm `arm` occupying `o` over `[start, end]`, each as `(part, from,
    /// to)`: the time the part may be occupied. A dwell or an unsplit travel is one part
    /// over the whole interval; a split travel's parts together cover it.
    pub fn windows(&self, arm: ArmId, o: Occupancy, start: f64, end: f64) -> Windows {
        let parts = match o {
            Occupancy::Travel(f, t) => self.clash.travel_parts(arm, f, t),
            Occupancy::Dwell(_) => &[],
        };
        if parts.is_empty() {
            return smallvec::smallvec![(0, start, end)];
        }
        parts
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let d = end - start;
                (k, start + p.from * d, start + p.to * d)
            })
            .collect()
    }

    /// Whether the two occupancies can never overlap in time: every part of one clashes
    /// with every part of the other. The bounds use this; the decoder may overlap a split
    /// travel with an occupancy that only some of its parts clash with.
    pub fn clashes_surely(&self, arm_a: ArmId, a: Occupancy, b: Occupancy) -> bool {
        if self.arms.len() < 2 {
            return false;
        }
        let (a0, a1) = if arm_a == 0 { (a, b) } else { (b, a) };
        self.surely.clash(a0, a1, || {
            if !self.clashes(0, a0, a1) {
                return false;
            }
            let count = |arm: ArmId, o| match o {
                Occupancy::Travel(f, t) => self.clash.travel_parts(arm, f, t).len().max(1),
                Occupancy::Dwell(_) => 1,
            };
            let (n0, n1) = (count(0, a0), count(1, a1));
            (0..n0).all(|k0| (0..n1).all(|k1| self.clashes_part(0, a0, k0, a1, k1)))
        })
    }
}
