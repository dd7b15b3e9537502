//! Where a run that prunes below its incumbent would go next: how many of the subtrees it
//! pruned have their bound in each stretch between its level and the incumbent.

/// Stretches between a run's level and the incumbent.
const BINS: usize = 128;

/// The bounds of the subtrees a run pruned, by stretch of `[lo, hi)` (empty where the run
/// pruned at its incumbent: `lo` not below `hi`).
#[derive(Debug, Clone, Default)]
pub struct Above {
    lo: f64,
    hi: f64,
    counts: Vec<u64>,
}

impl Above {
    /// Counts over `[lo, hi)`; none where `hi` is not above `lo` (or either is infinite).
    pub(super) fn new(lo: f64, hi: f64) -> Above {
        let counts = if lo.is_finite() && hi.is_finite() && hi > lo {
            vec![0; BINS]
        } else {
            Vec::new()
        };
        Above { lo, hi, counts }
    }

    /// A pruned subtree whose bound is `v`.
    pub(super) fn add(&mut self, v: f64) {
        if self.counts.is_empty() || !(v >= self.lo && v < self.hi) {
            return;
        }
        let i = ((v - self.lo) / (self.hi - self.lo) * BINS as f64) as usize;
        if let Some(c) = self.counts.get_mut(i.min(BINS - 1)) {
            *c += 1;
        }
    }

    /// Another thread's counts over the same stretch.
    pub(super) fn merge(&mut self, other: &Above) {
        if self.counts.len() == other.counts.len() && self.lo == other.lo && self.hi == other.hi {
            for (c, o) in self.counts.iter_mut().zip(&other.counts) {
                *c += o;
            }
        }
    }

    /// The least level at which at least `need` of the pruned subtrees would be searched
    /// (the end of the stretch where the count reaches `need`); `None` where it is not
    /// reached below `hi`.
    pub(in crate::staams) fn reaching(&self, need: u64) -> Option<f64> {
        let mut sum = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            sum += c;
            if sum >= need.max(1) {
                return Some(self.lo + (i + 1) as f64 * (self.hi - self.lo) / BINS as f64);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::Above;

    #[test]
    fn the_level_that_reaches_a_count_is_the_end_of_its_stretch() {
        let mut a = Above::new(10.0, 11.28);
        for v in [10.005, 10.006, 10.5, 11.0, 11.28, 9.0, f64::INFINITY] {
            a.add(v);
        }
        // (11.28 and beyond, and below 10, are not counted)
        assert_eq!(a.reaching(1), Some(10.01));
        assert_eq!(a.reaching(2), Some(10.01));
        let r = a.reaching(3).unwrap_or(0.0);
        assert!((r - 10.51).abs() < 1e-9, "{r}");
        let r = a.reaching(4).unwrap_or(0.0);
        assert!((r - 11.01).abs() < 1e-9, "{r}");
        assert_eq!(a.reaching(5), None);
        let mut b = Above::new(10.0, 11.28);
        b.add(10.0);
        a.merge(&b);
        assert_eq!(a.reaching(1), Some(10.01));
        assert_eq!(a.reaching(5).map(|r| (r - 11.01).abs() < 1e-9), Some(true));
        assert_eq!(Above::new(1.0, f64::INFINITY).reaching(0), None);
        assert_eq!(Above::new(2.0, 2.0).reaching(0), None);
    }
}
