//! The states the arms' tours have proved no better than the incumbent, for the branch
//! and bound to prune again without a split.
//!
//! The tours' bound ([`super::Search::tours_bound`]) reads only the tasks left, where
//! each arm stands and is free, and the time before which no task starts; it never falls
//! as an arm is free later or that time rises, and the incumbent only falls. So once it
//! reached the incumbent from a state, it does from every state with the same tasks left
//! and arm stations, no sooner on all three times: the same tasks done in another order,
//! a bolt's pick from another slot, a later start. At 19-20 tasks a split takes 0.1-1 ms;
//! on 19-20-task boards 1-3 the memo answers 13-32 % of them over the first 100 nodes and
//! 22-50 % over the first 2 000 (`STAAMS_NODES=K … staams_probe -- N K 100 0.06 0.4 2 10
//! 200000`); on 10- and 14-task boards it costs nothing measurable.

use std::collections::HashMap;

use super::super::instance::StationId;

/// At most this many states are kept (per thread; about 80 bytes each).
const CAP: usize = 1 << 18;
/// At most this many time vectors per set and stations (none no sooner than another).
const PER_KEY: usize = 8;

/// The tasks left (bits) and both arms' stations.
type Key = (usize, StationId, StationId);

/// The proved states: per key, the times (`[arm 0 free, arm 1 free, floor]`) from which
/// the tours reached the incumbent.
#[derive(Debug, Default)]
pub(super) struct TourProofs {
    map: HashMap<Key, Vec<[f64; 3]>>,
    kept: usize,
}

impl TourProofs {
    /// Whether a kept state proves `times` with the same key.
    pub(super) fn covers(&self, key: Key, times: [f64; 3]) -> bool {
        self.map
            .get(&key)
            .is_some_and(|v| v.iter().any(|e| (0..3).all(|i| e[i] <= times[i])))
    }

    /// Keeps a proved state (unless one kept proves it, or the memo is full), dropping
    /// those it proves.
    pub(super) fn add(&mut self, key: Key, times: [f64; 3]) {
        if self.kept >= CAP {
            return;
        }
        let v = self.map.entry(key).or_default();
        if v.iter().any(|e| (0..3).all(|i| e[i] <= times[i])) {
            return;
        }
        let before = v.len();
        v.retain(|e| !(0..3).all(|i| times[i] <= e[i]));
        self.kept -= before - v.len();
        if v.len() < PER_KEY {
            v.push(times);
            self.kept += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_proof_covers_the_states_no_sooner() {
        let mut p = TourProofs::default();
        let key = (0b1011, 3, 0);
        p.add(key, [5.0, 6.0, 4.0]);
        assert!(p.covers(key, [5.0, 6.0, 4.0]));
        assert!(p.covers(key, [5.5, 6.0, 4.5]));
        assert!(!p.covers(key, [4.9, 7.0, 5.0]), "arm 0 free sooner");
        assert!(!p.covers(key, [5.0, 6.0, 3.9]), "an earlier floor");
        assert!(
            !p.covers((0b1011, 4, 0), [9.0, 9.0, 9.0]),
            "another station"
        );
        // a state proved sooner replaces the ones it proves
        p.add(key, [4.0, 6.0, 4.0]);
        assert_eq!(p.map[&key].len(), 1);
        assert_eq!(p.kept, 1);
        p.add(key, [9.0, 1.0, 1.0]);
        assert!(p.covers(key, [9.0, 2.0, 1.0]) && p.covers(key, [4.0, 6.0, 4.0]));
        assert_eq!(p.kept, 2);
    }
}
