//! The branch and bound's memo of visited states: per state (tasks done, arm stations,
//! storage slots used) the time vectors it was reached with, shared by the search threads.

use std::collections::HashMap;
use std::hash::BuildHasher;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use foldhash::fast::FixedState;

use super::{EPS, StateKey};

/// Visited states and, per state, the time vectors it was reached with.
type Visited = HashMap<StateKey, Vec<Vec<f64>>, FixedState>;

/// The visited states' time vectors, in shards that threads lock one at a time.
pub(super) struct Memo {
    shards: Vec<Mutex<Visited>>,
    /// States held, over all shards.
    len: AtomicUsize,
}

/// Shards of a [`Memo`]: with two threads, a lock is almost never taken twice at once.
const SHARDS: usize = 64;
/// States a [`Memo`] holds at most (a few hundred MB); beyond, nothing is pruned by it.
const MEMO_CAP: usize = 2_000_000;

impl Memo {
    pub(super) fn new() -> Memo {
        Memo {
            shards: (0..SHARDS)
                .map(|_| Mutex::new(HashMap::with_hasher(FixedState::default())))
                .collect(),
            len: AtomicUsize::new(0),
        }
    }

    /// True when `key` has a time vector no later than `v` in every entry; otherwise
    /// records `v` (dropping the ones it dominates).
    pub(super) fn dominated(&self, key: &[u64], v: &[f64]) -> bool {
        let h = FixedState::default().hash_one(key) as usize;
        let mut shard = self.shards[h % SHARDS]
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(list) = shard.get_mut(key) {
            if list
                .iter()
                .any(|w| w.iter().zip(v).all(|(a, b)| *a <= *b + EPS))
            {
                return true;
            }
            list.retain(|w| !w.iter().zip(v).all(|(a, b)| *b <= *a + EPS));
            if list.len() < 16 {
                list.push(v.to_vec());
            }
        } else {
            shard.insert(key.to_vec(), vec![v.to_vec()]);
            self.len.fetch_add(1, Ordering::Relaxed);
        }
        false
    }

    pub(super) fn full(&self) -> bool {
        self.len.load(Ordering::Relaxed) >= MEMO_CAP
    }
}

/// Appends `v` as bits, 64 to a word.
pub(super) fn push_bits(out: &mut Vec<u64>, v: &[bool]) {
    let at = out.len();
    out.resize(at + v.len().div_ceil(64), 0);
    for (i, &x) in v.iter().enumerate() {
        if x {
            out[at + i / 64] |= 1 << (i % 64);
        }
    }
}
