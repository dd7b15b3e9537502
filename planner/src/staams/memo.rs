//! A memo of whole-occupancy clash answers, shared by every search on an instance.
//!
//! The decoder asks the oracle the same few thousand questions over and over (the
//! occupancies of one neighbourhood of plans); a geometric oracle answers each in tens of
//! nanoseconds, a memo hit costs one load. The memo is a direct-mapped table of atomic
//! words, each holding a question and its answer, so threads share it without locks: a
//! word is read and written whole, and a slot taken over by another question is a miss,
//! never a wrong answer. Oracles are pure functions of their arguments (the
//! [`super::ClashOracle`] contract), so memoising changes no answer.

use std::sync::atomic::{AtomicU64, Ordering};

use super::clash::Occupancy;

/// At most 2^18 slots (2 MiB): on 200-task boards the local search ran 1.46× faster
/// with it than without, 2^14 and 2^16 slots gave less and 2^20 no more.
const MAX_BITS: u32 = 18;

/// The memo (see the module docs).
pub(super) struct ClashMemo {
    slots: Box<[AtomicU64]>,
    bits: u32,
}

impl std::fmt::Debug for ClashMemo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClashMemo")
            .field("slots", &self.slots.len())
            .finish()
    }
}

/// An occupancy in 31 bits, when its stations are small enough (below 2^15 for a travel).
fn code(o: Occupancy) -> Option<u64> {
    const STATION: usize = 1 << 15;
    match o {
        Occupancy::Dwell(s) if s < 1 << 30 => Some((s as u64) << 1),
        Occupancy::Travel(f, t) if f < STATION && t < STATION => {
            Some((((f as u64) << 15 | t as u64) << 1) | 1)
        }
        _ => None,
    }
}

impl ClashMemo {
    /// An empty memo for arms with `stations` stations in all: eight slots per pair of
    /// stations, between 2^10 and 2^18 slots.
    pub(super) fn new(stations: usize) -> Self {
        let want = stations.saturating_mul(stations).saturating_mul(8);
        let bits = want
            .max(1)
            .next_power_of_two()
            .trailing_zeros()
            .clamp(10, MAX_BITS);
        ClashMemo {
            slots: (0..1usize << bits).map(|_| AtomicU64::new(0)).collect(),
            bits,
        }
    }

    /// The answer for arm 0 occupying `a` while arm 1 occupies `b`, from the memo or else
    /// from `ask` (then kept).
    pub(super) fn clash(&self, a: Occupancy, b: Occupancy, ask: impl FnOnce() -> bool) -> bool {
        let (Some(ca), Some(cb)) = (code(a), code(b)) else {
            return ask();
        };
        let key = ca << 31 | cb;
        let i = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - self.bits)) as usize;
        let Some(slot) = self.slots.get(i) else {
            return ask();
        };
        // A word: the question (62 bits), a bit that it is filled, the answer.
        let word = slot.load(Ordering::Relaxed);
        if word & 2 != 0 && word >> 2 == key {
            return word & 1 != 0;
        }
        let answer = ask();
        slot.store(key << 2 | 2 | u64::from(answer), Ordering::Relaxed);
        answer
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every question gets the oracle's answer, whether it is asked first, again, or after
    /// another question took its slot.
    #[test]
    fn the_memo_answers_what_the_oracle_answers() {
        let oracle = |a: Occupancy, b: Occupancy| {
            let n = |o| match o {
                Occupancy::Dwell(s) => s,
                Occupancy::Travel(f, t) => 3 * f + t,
            };
            (n(a) * 7 + n(b)) % 3 == 0
        };
        let occ = |k: usize| {
            if k % 2 == 0 {
                Occupancy::Dwell(k / 2)
            } else {
                Occupancy::Travel(k % 97, (k / 97) % 101)
            }
        };
        let memo = ClashMemo::new(64);
        let ask_all = |n: usize| {
            let mut asked = 0;
            for i in 0..n {
                for j in 0..n {
                    let (a, b) = (occ(i), occ(j));
                    let got = memo.clash(a, b, || {
                        asked += 1;
                        oracle(a, b)
                    });
                    assert_eq!(got, oracle(a, b), "{a:?} {b:?}");
                }
            }
            asked
        };
        // 3600 questions: asked once, then answered from the memo.
        assert_eq!(ask_all(60), 3600);
        assert!(ask_all(60) < 400, "repeated questions asked again");
        // 160000 questions in 32768 slots take slots over, and answers stay right.
        assert!(ask_all(400) > 100_000);
        ask_all(60);
        // Stations too large to encode go to the oracle.
        let big = Occupancy::Travel(1 << 16, 0);
        assert!(memo.clash(big, occ(0), || true));
        assert!(!memo.clash(big, occ(0), || false));
    }
}
